//! Bar charts (grouped, with error bars), line charts and heat maps on a [`Canvas`].

use crate::{Anchor, Canvas, Color};

/// One named series of values.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// One value per category (bars) or per x (lines). A value that is not finite
    /// (NaN) is missing: a bar chart marks its place with a grey `-`, a line chart
    /// leaves a gap.
    pub values: Vec<f64>,
    /// Optional symmetric error (e.g. a 95 % confidence half-width) per value; one
    /// that is not finite draws no whisker.
    pub errors: Option<Vec<f64>>,
}

/// A grouped bar chart.
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    /// Title.
    pub title: String,
    /// Category labels along x.
    pub categories: Vec<String>,
    /// Series, drawn side by side in each category.
    pub series: Vec<Series>,
    /// Label of the y axis.
    pub y_label: String,
    /// A value no whisker reaches below (0 for a quantity that cannot be negative,
    /// such as a time): an interval is cut there and drawn without its lower cap.
    pub floor: Option<f64>,
}

/// A line chart over shared x values.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Title.
    pub title: String,
    /// x values.
    pub x: Vec<f64>,
    /// Labels of the x values, drawn instead of numeric ticks when given (one per x).
    pub x_names: Vec<String>,
    /// Series over `x`.
    pub series: Vec<Series>,
    /// Axis labels.
    pub x_label: String,
    /// Axis labels.
    pub y_label: String,
}

/// A heat map of a grid of values over a rectangle, with optional outlined boxes.
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    /// Title.
    pub title: String,
    /// `cells[row][col]`, row 0 at the top.
    pub cells: Vec<Vec<f64>>,
    /// Boxes to outline, as fractions of the map (x0, y0, x1, y1 in [0, 1]) and a label.
    pub boxes: Vec<(f64, f64, f64, f64, String)>,
}

const MARGIN_L: f64 = 70.0;
const MARGIN_R: f64 = 20.0;
const MARGIN_T: f64 = 50.0;
const MARGIN_B: f64 = 60.0;
/// Text size of labels, ticks and legends, in pixels.
const TEXT: f64 = 11.0;
/// Text size of titles.
const TITLE: f64 = 13.0;

/// Round tick values covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + step * 1e-9 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v.abs() >= 1000.0 || v.fract() == 0.0 {
        format!("{v:.0}")
    } else if (v * 10.0).fract().abs() < 1e-9 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

struct Frame {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    lo: f64,
    hi: f64,
}

impl Frame {
    fn y(&self, v: f64) -> f64 {
        self.y1 - (v - self.lo) / (self.hi - self.lo).max(1e-12) * (self.y1 - self.y0)
    }
}

/// The plot area, leaving `right` pixels beside it (for the legend).
fn frame(c: &mut Canvas, title: &str, y_label: &str, (lo, hi): (f64, f64), right: f64) -> Frame {
    let (w, h) = (c.width() as f64, c.height() as f64);
    let f = Frame {
        x0: MARGIN_L,
        y0: MARGIN_T,
        x1: w - MARGIN_R - right,
        y1: h - MARGIN_B,
        lo,
        hi,
    };
    c.text_anchored(w / 2.0, 20.0, TITLE, Color::BLACK, title, Anchor::Middle);
    for t in ticks(lo, hi) {
        let y = f.y(t);
        c.line(f.x0, y, f.x1, y, Color::rgb(225, 225, 225), 1.0);
        c.text_anchored(
            f.x0 - 6.0,
            y + 4.0,
            TEXT,
            Color::BLACK,
            &fmt_tick(t),
            Anchor::End,
        );
    }
    c.line(f.x0, f.y0, f.x0, f.y1, Color::BLACK, 1.0);
    c.line(
        f.x0,
        f.y(lo.max(0.0).min(hi)),
        f.x1,
        f.y(lo.max(0.0).min(hi)),
        Color::BLACK,
        1.0,
    );
    c.text(8.0, MARGIN_T - 12.0, TEXT, Color::BLACK, y_label);
    f
}

/// The width the legend of `series` takes.
fn legend_width(series: &[Series]) -> f64 {
    let widest = series
        .iter()
        .map(|s| crate::font::text_width(TEXT, &s.label))
        .fold(0.0, f64::max);
    widest + 22.0
}

fn legend(c: &mut Canvas, series: &[Series], x: f64, y: f64) {
    c.rect(
        x - 4.0,
        y - 12.0,
        legend_width(series),
        series.len() as f64 * 16.0 + 6.0,
        Some(Color::WHITE.alpha(230)),
        Some((Color::GREY, 1.0)),
    );
    for (i, s) in series.iter().enumerate() {
        let yy = y + i as f64 * 16.0;
        c.rect(x, yy - 8.0, 10.0, 10.0, Some(Color::palette(i)), None);
        c.text(x + 14.0, yy + 1.0, TEXT, Color::BLACK, &s.label);
    }
}

fn range(series: &[Series], floor: Option<f64>) -> (f64, f64) {
    let mut lo: f64 = 0.0;
    let mut hi: f64 = 0.0;
    for s in series {
        for (i, v) in s.values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let e = s.errors.as_ref().map_or(0.0, |e| e[i]);
            let e = if e.is_finite() { e } else { 0.0 };
            lo = lo.min(floor.map_or(v - e, |f| (v - e).max(f)));
            hi = hi.max(v + e);
        }
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    // A margin at both ends, so that no whisker ends on the frame.
    let pad = 0.05 * (hi - lo);
    (if lo < 0.0 { lo - pad } else { lo }, hi + pad)
}

impl BarChart {
    /// Draws the chart.
    pub fn render(&self, width: u32, height: u32) -> Canvas {
        let mut c = Canvas::new(width, height, Color::WHITE);
        let (lo, hi) = range(&self.series, self.floor);
        let right = legend_width(&self.series) + 16.0;
        let f = frame(&mut c, &self.title, &self.y_label, (lo, hi), right);
        let n_cat = self.categories.len().max(1) as f64;
        let group = (f.x1 - f.x0) / n_cat;
        let bar = group * 0.8 / self.series.len().max(1) as f64;
        for (k, cat) in self.categories.iter().enumerate() {
            let gx = f.x0 + group * k as f64 + group * 0.1;
            for (i, s) in self.series.iter().enumerate() {
                let Some(&v) = s.values.get(k) else { continue };
                let x = gx + bar * i as f64;
                let base = f.y(0.0f64.clamp(lo, hi));
                if !v.is_finite() {
                    let (cx, grey) = (x + bar * 0.45, Color::GREY);
                    c.text_anchored(cx, base - 4.0, TEXT, grey, "-", Anchor::Middle);
                    continue;
                }
                let (ya, yb) = (base, f.y(v));
                c.rect(
                    x,
                    ya.min(yb),
                    bar * 0.9,
                    (ya - yb).abs(),
                    Some(Color::palette(i)),
                    None,
                );
                if let Some(e) = s.errors.as_ref().map(|e| e[k]).filter(|e| e.is_finite()) {
                    let cx = x + bar * 0.45;
                    let low = self.floor.map_or(v - e, |fl| (v - e).max(fl));
                    c.line(cx, f.y(low), cx, f.y(v + e), Color::BLACK, 1.5);
                    c.line(
                        cx - 3.0,
                        f.y(v + e),
                        cx + 3.0,
                        f.y(v + e),
                        Color::BLACK,
                        1.5,
                    );
                    if low == v - e {
                        c.line(cx - 3.0, f.y(low), cx + 3.0, f.y(low), Color::BLACK, 1.5);
                    }
                }
            }
            c.text_anchored(
                gx + group * 0.4,
                f.y1 + 16.0,
                TEXT,
                Color::BLACK,
                cat,
                Anchor::Middle,
            );
        }
        legend(&mut c, &self.series, f.x1 + 16.0, f.y0 + 6.0);
        c
    }
}

impl LineChart {
    /// Draws the chart.
    pub fn render(&self, width: u32, height: u32) -> Canvas {
        let mut c = Canvas::new(width, height, Color::WHITE);
        let (lo, hi) = range(&self.series, None);
        let right = legend_width(&self.series) + 16.0;
        let f = frame(&mut c, &self.title, &self.y_label, (lo, hi), right);
        let (xmin, xmax) = self
            .x
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        // One x value (a report of one layout): centre it rather than pin it to the
        // left edge.
        let (xmin, xmax) = if xmax - xmin < 1e-12 {
            (xmin - 1.0, xmax + 1.0)
        } else {
            (xmin, xmax)
        };
        let sx = |x: f64| f.x0 + (x - xmin) / (xmax - xmin) * (f.x1 - f.x0);
        let tick_labels: Vec<(f64, String)> = if self.x_names.len() == self.x.len() {
            self.x
                .iter()
                .copied()
                .zip(self.x_names.iter().cloned())
                .collect()
        } else {
            ticks(xmin, xmax)
                .into_iter()
                .map(|t| (t, fmt_tick(t)))
                .collect()
        };
        for (t, label) in tick_labels {
            c.text_anchored(
                sx(t),
                f.y1 + 16.0,
                TEXT,
                Color::BLACK,
                &label,
                Anchor::Middle,
            );
        }
        for (i, s) in self.series.iter().enumerate() {
            // Missing values leave gaps: lines join neighbours that are both there.
            let pts: Vec<Option<(f64, f64)>> = self
                .x
                .iter()
                .zip(&s.values)
                .map(|(&x, &v)| v.is_finite().then(|| (sx(x), f.y(v))))
                .collect();
            for p in pts.windows(2) {
                if let [Some(a), Some(b)] = p {
                    c.line(a.0, a.1, b.0, b.1, Color::palette(i), 2.0);
                }
            }
            for &(x, y) in pts.iter().flatten() {
                c.circle(x, y, 3.0, Color::palette(i));
            }
        }
        c.text_anchored(
            (f.x0 + f.x1) / 2.0,
            f.y1 + 36.0,
            TEXT,
            Color::BLACK,
            &self.x_label,
            Anchor::Middle,
        );
        legend(&mut c, &self.series, f.x1 + 16.0, f.y0 + 6.0);
        c
    }
}

impl Heatmap {
    /// Draws the map with a colour bar; values are scaled to the grid's maximum.
    pub fn render(&self, width: u32, height: u32) -> Canvas {
        let mut c = Canvas::new(width, height, Color::WHITE);
        for (i, line) in self.title.lines().enumerate() {
            c.text_anchored(
                width as f64 / 2.0,
                16.0 + 15.0 * i as f64,
                TITLE,
                Color::BLACK,
                line,
                Anchor::Middle,
            );
        }
        let rows = self.cells.len().max(1);
        let cols = self.cells.first().map_or(1, Vec::len).max(1);
        let (x0, y0) = (40.0, 40.0);
        let (w, h) = (width as f64 - 120.0, height as f64 - 80.0);
        let max = self
            .cells
            .iter()
            .flatten()
            .copied()
            .fold(0.0, f64::max)
            .max(1e-12);
        let (cw, ch) = (w / cols as f64, h / rows as f64);
        for (r, row) in self.cells.iter().enumerate() {
            for (k, &v) in row.iter().enumerate() {
                c.rect(
                    x0 + k as f64 * cw,
                    y0 + r as f64 * ch,
                    cw + 0.5,
                    ch + 0.5,
                    Some(Color::ramp(v / max)),
                    None,
                );
            }
        }
        for (bx0, by0, bx1, by1, label) in &self.boxes {
            let (px, py) = (x0 + bx0 * w, y0 + by0 * h);
            c.rect(
                px,
                py,
                (bx1 - bx0) * w,
                (by1 - by0) * h,
                None,
                Some((Color::rgb(255, 60, 60), 2.0)),
            );
            c.text(px + 2.0, py - 4.0, TEXT, Color::rgb(200, 0, 0), label);
        }
        for i in 0..50 {
            let t = i as f64 / 49.0;
            c.rect(
                width as f64 - 60.0,
                y0 + h * (1.0 - t) - h / 50.0,
                16.0,
                h / 50.0 + 1.0,
                Some(Color::ramp(t)),
                None,
            );
        }
        c.text(width as f64 - 40.0, y0 + 8.0, TEXT, Color::BLACK, "max");
        c.text(width as f64 - 40.0, y0 + h, TEXT, Color::BLACK, "0");
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(
            ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        let t = ticks(0.0, 4783.0);
        assert_eq!(t.first(), Some(&0.0));
        assert!(*t.last().unwrap() <= 4783.0 && t.len() <= 7);
    }

    #[test]
    fn missing_values_are_marked_or_left_out_never_drawn_as_numbers() {
        let s = Series {
            label: "a".into(),
            values: vec![1.0, f64::NAN, 3.0],
            errors: Some(vec![0.5, f64::NAN, f64::NAN]),
        };
        let bars = BarChart {
            title: "t".into(),
            categories: vec!["x".into(), "y".into(), "z".into()],
            series: vec![s.clone()],
            y_label: "v".into(),
            floor: None,
        };
        let svg = bars.render(300, 200).to_svg();
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
        assert_eq!(
            svg.matches(">-</text>").count(),
            1,
            "one missing bar marked"
        );
        let lines = LineChart {
            title: "t".into(),
            x: vec![0.0, 1.0, 2.0],
            x_names: Vec::new(),
            series: vec![s],
            x_label: "x".into(),
            y_label: "y".into(),
        };
        let svg = lines.render(300, 200).to_svg();
        assert!(!svg.contains("NaN"), "{svg}");
        assert_eq!(
            svg.matches("<circle").count(),
            2,
            "no point for the missing value"
        );
        assert_eq!(range(&lines.series, None), (0.0, 3.0 + 0.05 * 3.0));
    }

    #[test]
    fn a_floor_cuts_the_whiskers_of_a_quantity_that_cannot_be_negative() {
        let s = Series {
            label: "a".into(),
            values: vec![1.0, 4.0],
            errors: Some(vec![5.0, 1.0]),
        };
        assert_eq!(range(std::slice::from_ref(&s), None).0, -4.0 - 0.05 * 10.0);
        assert_eq!(
            range(std::slice::from_ref(&s), Some(0.0)),
            (0.0, 6.0 + 0.05 * 6.0)
        );
        let caps = |floor| {
            let bars = BarChart {
                title: "t".into(),
                categories: vec!["x".into(), "y".into()],
                series: vec![s.clone()],
                y_label: "v".into(),
                floor,
            };
            bars.render(300, 200).to_svg().matches("<line").count()
        };
        // Without the negative part of the axis and the cut whisker's lower cap.
        assert!(caps(None) > caps(Some(0.0)));
    }

    #[test]
    fn charts_render_to_the_requested_size() {
        let s = Series {
            label: "a".into(),
            values: vec![1.0, 2.0],
            errors: Some(vec![0.1, 0.2]),
        };
        let bars = BarChart {
            title: "t".into(),
            categories: vec!["x".into(), "y".into()],
            series: vec![s.clone()],
            y_label: "v".into(),
            floor: None,
        };
        let png = bars.render(300, 200).to_png();
        // PNG IHDR width and height, big-endian, at bytes 16..24.
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 300);
        assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 200);
        let line = LineChart {
            title: "t".into(),
            x_names: Vec::new(),
            x: vec![0.0, 1.0],
            series: vec![s],
            x_label: "x".into(),
            y_label: "y".into(),
        };
        assert!(line.render(300, 200).to_svg().contains("<line"));
    }

    #[test]
    fn a_single_x_value_is_drawn_in_the_middle() {
        let line = LineChart {
            title: "t".into(),
            x_names: vec!["4/8".into()],
            x: vec![0.0],
            series: vec![Series {
                label: "a".into(),
                values: vec![5.0],
                errors: None,
            }],
            x_label: "x".into(),
            y_label: "y".into(),
        };
        let svg = line.render(400, 200).to_svg();
        let cx: f64 = svg
            .split("<circle cx=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .expect("the point is drawn");
        assert!(cx > 100.0 && cx < 300.0, "x = {cx}");
    }
}
