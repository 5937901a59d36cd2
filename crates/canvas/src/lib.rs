//! A small vector canvas that renders the same drawing to SVG (exact) and PNG
//! (rasterised, with an 8×8 bitmap font scaled to the text size). It is enough for
//! the project's figures: top-down renders of households, belief heat maps, bar and
//! line charts. Coordinates are pixels, origin top-left, y down.
//!
//! ```
//! use canvas::{Canvas, Color};
//! let mut c = Canvas::new(120, 80, Color::WHITE);
//! c.rect(10.0, 10.0, 50.0, 30.0, Some(Color::rgb(40, 90, 200)), None);
//! c.text(10.0, 60.0, 12.0, Color::BLACK, "table");
//! assert!(c.to_svg().contains("<rect"));
//! let png = c.to_png();
//! assert_eq!(&png[1..4], b"PNG");
//! ```

mod chart;
mod font;
mod raster;

pub use chart::{BarChart, Heatmap, LineChart, Series};
pub use font::text_width;

/// An RGBA colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
    /// Opacity, 255 = opaque.
    pub a: u8,
}

impl Color {
    /// White.
    pub const WHITE: Color = Color::rgb(255, 255, 255);
    /// Black.
    pub const BLACK: Color = Color::rgb(0, 0, 0);
    /// Mid grey.
    pub const GREY: Color = Color::rgb(150, 150, 150);

    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Color { r, g, b, a: 255 }
    }

    /// The same colour with opacity `a`.
    pub const fn alpha(self, a: u8) -> Self {
        Color { a, ..self }
    }

    /// A perceptually ordered ramp (dark blue → yellow) for `t` in [0, 1].
    pub fn ramp(t: f64) -> Self {
        let t = t.clamp(0.0, 1.0);
        let stops = [
            (68.0, 1.0, 84.0),
            (59.0, 82.0, 139.0),
            (33.0, 145.0, 140.0),
            (94.0, 201.0, 98.0),
            (253.0, 231.0, 37.0),
        ];
        let x = t * (stops.len() - 1) as f64;
        let i = (x.floor() as usize).min(stops.len() - 2);
        let f = x - i as f64;
        let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
        let (a, b) = (stops[i], stops[i + 1]);
        Color::rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }

    /// A categorical palette colour: twelve distinct ones (Tableau's ten, then navy
    /// and light orange), repeating after that.
    pub fn palette(i: usize) -> Self {
        const P: [(u8, u8, u8); 12] = [
            (31, 119, 180),
            (255, 127, 14),
            (44, 160, 44),
            (214, 39, 40),
            (148, 103, 189),
            (140, 86, 75),
            (227, 119, 194),
            (127, 127, 127),
            (188, 189, 34),
            (23, 190, 207),
            (0, 0, 128),
            (255, 187, 120),
        ];
        let (r, g, b) = P[i % P.len()];
        Color::rgb(r, g, b)
    }

    fn svg(self) -> String {
        format!("rgb({},{},{})", self.r, self.g, self.b)
    }

    fn svg_opacity(self) -> String {
        if self.a == 255 {
            String::new()
        } else {
            format!(" fill-opacity=\"{:.3}\"", self.a as f64 / 255.0)
        }
    }
}

/// Horizontal text alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at x.
    Start,
    /// Text is centred on x.
    Middle,
    /// Text ends at x.
    End,
}

#[derive(Clone, Debug)]
enum Shape {
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<Color>,
        stroke: Option<(Color, f64)>,
    },
    Line {
        x1: f64,
        y1: f64,
        x2: f64,
        y2: f64,
        color: Color,
        width: f64,
    },
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        fill: Color,
    },
    Polygon {
        points: Vec<(f64, f64)>,
        fill: Color,
    },
    Text {
        x: f64,
        y: f64,
        size: f64,
        color: Color,
        text: String,
        anchor: Anchor,
    },
}

/// A drawing.
#[derive(Clone, Debug)]
pub struct Canvas {
    width: u32,
    height: u32,
    background: Color,
    shapes: Vec<Shape>,
}

impl Canvas {
    /// An empty canvas.
    pub fn new(width: u32, height: u32, background: Color) -> Self {
        Canvas {
            width,
            height,
            background,
            shapes: Vec::new(),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// A rectangle with optional fill and optional (colour, width) outline.
    pub fn rect(
        &mut self,
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<Color>,
        stroke: Option<(Color, f64)>,
    ) {
        self.shapes.push(Shape::Rect {
            x,
            y,
            w,
            h,
            fill,
            stroke,
        });
    }

    /// A straight line.
    pub fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, color: Color, width: f64) {
        self.shapes.push(Shape::Line {
            x1,
            y1,
            x2,
            y2,
            color,
            width,
        });
    }

    /// A filled circle.
    pub fn circle(&mut self, cx: f64, cy: f64, r: f64, fill: Color) {
        self.shapes.push(Shape::Circle { cx, cy, r, fill });
    }

    /// A filled polygon.
    pub fn polygon(&mut self, points: Vec<(f64, f64)>, fill: Color) {
        self.shapes.push(Shape::Polygon { points, fill });
    }

    /// Text with its baseline-left corner at (x, y), `size` pixels tall.
    pub fn text(&mut self, x: f64, y: f64, size: f64, color: Color, text: &str) {
        self.text_anchored(x, y, size, color, text, Anchor::Start);
    }

    /// Text aligned at x.
    pub fn text_anchored(
        &mut self,
        x: f64,
        y: f64,
        size: f64,
        color: Color,
        text: &str,
        anchor: Anchor,
    ) {
        self.shapes.push(Shape::Text {
            x,
            y,
            size,
            color,
            text: text.to_string(),
            anchor,
        });
    }

    /// The drawing as an SVG document.
    pub fn to_svg(&self) -> String {
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"monospace\">\n<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"{}\"/>\n",
            self.background.svg(),
            w = self.width,
            h = self.height
        );
        for shape in &self.shapes {
            s.push_str(&svg_shape(shape));
            s.push('\n');
        }
        s.push_str("</svg>\n");
        s
    }

    /// The drawing as PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> Vec<u8> {
        raster::render(self)
    }

    /// Writes SVG or PNG by the path's extension (`.svg`; `.png` or none: PNG). Any
    /// other extension (`.jpg`) is refused, so that no file holds another format than
    /// its name says.
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        match format_of(path) {
            Ok(Format::Svg) => std::fs::write(path, self.to_svg()),
            Ok(Format::Png) => std::fs::write(path, self.to_png()),
            Err(e) => Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, e)),
        }
    }
}

/// An image format a [`Canvas`] is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PNG (8-bit RGB).
    Png,
    /// SVG.
    Svg,
}

/// The format `path`'s extension names (`.svg`; `.png` or none: PNG), or why no
/// format fits it.
pub fn format_of(path: &std::path::Path) -> Result<Format, String> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        None | Some("png") => Ok(Format::Png),
        Some(other) => Err(format!(
            "cannot draw a .{other} file: the formats are PNG (.png) and SVG (.svg)"
        )),
    }
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn svg_shape(shape: &Shape) -> String {
    match shape {
        Shape::Rect { x, y, w, h, fill, stroke } => {
            let fill_attr = match fill {
                Some(c) => format!("fill=\"{}\"{}", c.svg(), c.svg_opacity()),
                None => "fill=\"none\"".to_string(),
            };
            let stroke_attr = match stroke {
                Some((c, w)) => format!(" stroke=\"{}\" stroke-width=\"{w}\"", c.svg()),
                None => String::new(),
            };
            format!("<rect x=\"{x:.2}\" y=\"{y:.2}\" width=\"{w:.2}\" height=\"{h:.2}\" {fill_attr}{stroke_attr}/>")
        }
        Shape::Line { x1, y1, x2, y2, color, width } => format!(
            "<line x1=\"{x1:.2}\" y1=\"{y1:.2}\" x2=\"{x2:.2}\" y2=\"{y2:.2}\" stroke=\"{}\" stroke-width=\"{width}\"/>",
            color.svg()
        ),
        Shape::Circle { cx, cy, r, fill } => {
            format!("<circle cx=\"{cx:.2}\" cy=\"{cy:.2}\" r=\"{r:.2}\" fill=\"{}\"{}/>", fill.svg(), fill.svg_opacity())
        }
        Shape::Polygon { points, fill } => {
            let pts: Vec<String> = points.iter().map(|(x, y)| format!("{x:.2},{y:.2}")).collect();
            format!("<polygon points=\"{}\" fill=\"{}\"{}/>", pts.join(" "), fill.svg(), fill.svg_opacity())
        }
        Shape::Text { x, y, size, color, text, anchor } => {
            let a = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            format!(
                "<text x=\"{x:.2}\" y=\"{y:.2}\" font-size=\"{size}\" fill=\"{}\" text-anchor=\"{a}\">{}</text>",
                color.svg(),
                escape(text)
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_twelve_palette_colours_are_distinct_then_repeat() {
        let rgb = |i| {
            let c = Color::palette(i);
            (c.r, c.g, c.b)
        };
        let mut first: Vec<_> = (0..12).map(rgb).collect();
        first.sort_unstable();
        first.dedup();
        assert_eq!(first.len(), 12);
        assert_eq!(rgb(12), rgb(0));
    }

    #[test]
    fn svg_has_one_element_per_shape_and_escapes_text() {
        let mut c = Canvas::new(40, 30, Color::WHITE);
        c.rect(
            1.0,
            2.0,
            3.0,
            4.0,
            Some(Color::BLACK.alpha(51)),
            Some((Color::GREY, 2.0)),
        );
        c.line(0.0, 0.0, 40.0, 30.0, Color::BLACK, 1.5);
        c.circle(5.0, 5.0, 2.0, Color::palette(1));
        c.text_anchored(20.0, 10.0, 12.0, Color::BLACK, "a < b & c > d", Anchor::End);
        let svg = c.to_svg();
        assert!(
            svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"40\" height=\"30\"")
        );
        assert!(svg.trim_end().ends_with("</svg>"));
        for element in ["<rect", "<line", "<circle", "<text"] {
            assert!(svg.contains(element), "{element}: {svg}");
        }
        assert_eq!(
            svg.matches("<rect").count(),
            2,
            "background and the rectangle"
        );
        assert!(svg.contains("a &lt; b &amp; c &gt; d"), "{svg}");
        assert!(!svg.contains("a < b"));
    }
}
