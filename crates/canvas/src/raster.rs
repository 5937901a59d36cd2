//! Rasterisation of a [`Canvas`] into RGB pixels and PNG encoding.

use crate::{Anchor, Canvas, Color, Shape};

struct Pixels {
    w: usize,
    h: usize,
    data: Vec<u8>,
}

impl Pixels {
    fn blend(&mut self, x: i64, y: i64, c: Color) {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            return;
        }
        let i = (y as usize * self.w + x as usize) * 3;
        let a = c.a as u32;
        for (k, v) in [c.r, c.g, c.b].into_iter().enumerate() {
            let old = self.data[i + k] as u32;
            self.data[i + k] = ((v as u32 * a + old * (255 - a)) / 255) as u8;
        }
    }

    fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Color) {
        let (xa, xb) = (x0.min(x1).round() as i64, x0.max(x1).round() as i64);
        let (ya, yb) = (y0.min(y1).round() as i64, y0.max(y1).round() as i64);
        for y in ya.max(0)..yb.min(self.h as i64) {
            for x in xa.max(0)..xb.min(self.w as i64) {
                self.blend(x, y, c);
            }
        }
    }

    fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, c: Color, width: f64) {
        let len = ((x2 - x1).powi(2) + (y2 - y1).powi(2)).sqrt();
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        // At least 0.75 px so that a thin line on a pixel boundary keeps its pixels.
        let r = (width / 2.0).max(0.75);
        let mut last = (i64::MIN, i64::MIN);
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let (x, y) = (x1 + (x2 - x1) * t, y1 + (y2 - y1) * t);
            let key = (x.round() as i64, y.round() as i64);
            if key == last {
                continue;
            }
            last = key;
            self.disc(x, y, r, c);
        }
    }

    fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Color) {
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                // Strict, so pixels merely tangent to the disc are not painted: along a
                // line they would come and go with the stamps' sub-pixel positions.
                if dx * dx + dy * dy < r * r - 1e-9 {
                    self.blend(x, y, c);
                }
            }
        }
    }

    fn polygon(&mut self, pts: &[(f64, f64)], c: Color) {
        if pts.len() < 3 {
            return;
        }
        let ymin = pts
            .iter()
            .map(|p| p.1)
            .fold(f64::MAX, f64::min)
            .floor()
            .max(0.0) as i64;
        let ymax = pts
            .iter()
            .map(|p| p.1)
            .fold(f64::MIN, f64::max)
            .ceil()
            .min(self.h as f64) as i64;
        for y in ymin..ymax {
            let yc = y as f64 + 0.5;
            let mut xs: Vec<f64> = Vec::new();
            for i in 0..pts.len() {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                if (a.1 <= yc && b.1 > yc) || (b.1 <= yc && a.1 > yc) {
                    xs.push(a.0 + (yc - a.1) / (b.1 - a.1) * (b.0 - a.0));
                }
            }
            xs.sort_by(|a, b| a.total_cmp(b));
            for pair in xs.chunks(2) {
                if let [l, r] = pair {
                    for x in (l.round() as i64)..(r.round() as i64) {
                        self.blend(x, y, c);
                    }
                }
            }
        }
    }

    fn text(&mut self, x: f64, y: f64, size: f64, c: Color, text: &str, anchor: Anchor) {
        let width = crate::font::text_width(size, text);
        let x0 = match anchor {
            Anchor::Start => x,
            Anchor::Middle => x - width / 2.0,
            Anchor::End => x - width,
        };
        crate::font::rasterize(x0, y, size, text, |px, py, cov| {
            let a = (f32::from(c.a) * cov.clamp(0.0, 1.0)).round() as u8;
            self.blend(px, py, Color { a, ..c });
        });
    }
}

/// Renders and encodes as PNG.
pub fn render(canvas: &Canvas) -> Vec<u8> {
    let (w, h) = (canvas.width as usize, canvas.height as usize);
    let bg = canvas.background;
    let mut px = Pixels {
        w,
        h,
        data: [bg.r, bg.g, bg.b].repeat(w * h),
    };
    for shape in &canvas.shapes {
        match shape {
            Shape::Rect {
                x,
                y,
                w,
                h,
                fill,
                stroke,
            } => {
                if let Some(c) = fill {
                    px.fill_rect(*x, *y, x + w, y + h, *c);
                }
                if let Some((c, sw)) = stroke {
                    let pts = [(*x, *y), (x + w, *y), (x + w, y + h), (*x, y + h), (*x, *y)];
                    for p in pts.windows(2) {
                        px.line(p[0].0, p[0].1, p[1].0, p[1].1, *c, *sw);
                    }
                }
            }
            Shape::Line {
                x1,
                y1,
                x2,
                y2,
                color,
                width,
            } => px.line(*x1, *y1, *x2, *y2, *color, *width),
            Shape::Circle { cx, cy, r, fill } => px.disc(*cx, *cy, *r, *fill),
            Shape::Polygon { points, fill } => px.polygon(points, *fill),
            Shape::Text {
                x,
                y,
                size,
                color,
                text,
                anchor,
            } => px.text(*x, *y, *size, *color, text, *anchor),
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().expect("writing to memory");
        writer
            .write_image_data(&px.data)
            .expect("writing to memory");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn white(w: usize, h: usize) -> Pixels {
        Pixels {
            w,
            h,
            data: vec![255; w * h * 3],
        }
    }

    fn painted(px: &Pixels) -> Vec<(usize, usize)> {
        (0..px.h)
            .flat_map(|y| (0..px.w).map(move |x| (x, y)))
            .filter(|&(x, y)| px.data[(y * px.w + x) * 3..][..3] != [255, 255, 255])
            .collect()
    }

    #[test]
    fn a_rectangle_covers_its_pixels_and_is_clipped_at_the_edges() {
        let mut px = white(6, 4);
        px.fill_rect(4.0, 2.0, 1.0, 3.0, Color::BLACK);
        assert_eq!(painted(&px), [(1, 2), (2, 2), (3, 2)]);
        let mut px = white(6, 4);
        px.fill_rect(-5.0, -5.0, 100.0, 1.0, Color::BLACK);
        assert_eq!(painted(&px).len(), 6);
    }

    #[test]
    fn translucent_colours_blend_with_what_is_below() {
        let mut px = white(1, 1);
        px.blend(0, 0, Color::rgb(0, 0, 255).alpha(128));
        assert_eq!(px.data, [127, 127, 255]);
        px.blend(5, 0, Color::BLACK);
        px.blend(0, -1, Color::BLACK);
        assert_eq!(px.data, [127, 127, 255], "outside the image: nothing");
    }

    #[test]
    fn a_triangle_fills_about_its_area_on_its_side_of_the_diagonal() {
        let mut px = white(12, 12);
        px.polygon(&[(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)], Color::BLACK);
        let p = painted(&px);
        assert!((45..=60).contains(&p.len()), "{}", p.len());
        assert!(p.contains(&(1, 1)) && p.contains(&(0, 9)) && p.contains(&(9, 0)));
        assert!(p.iter().all(|&(x, y)| x + y <= 10), "{p:?}");
        let mut px = white(4, 4);
        px.polygon(&[(0.0, 0.0), (3.0, 3.0)], Color::BLACK);
        assert!(painted(&px).is_empty(), "two points are no polygon");
    }

    #[test]
    fn text_is_set_above_its_baseline_and_placed_by_its_anchor() {
        let w = crate::font::text_width(12.0, "HI");
        let cells = 2..(2 + w.ceil() as usize + 1);
        for (anchor, x) in [
            (Anchor::Start, 2.0),
            (Anchor::End, 2.0 + w),
            (Anchor::Middle, 2.0 + w / 2.0),
        ] {
            let mut px = white(40, 14);
            px.text(x, 12.0, 12.0, Color::BLACK, "HI", anchor);
            let p = painted(&px);
            assert!(!p.is_empty());
            assert!(
                p.iter()
                    .all(|&(x, y)| cells.contains(&x) && (1..13).contains(&y)),
                "{anchor:?}: {p:?}"
            );
        }
    }

    #[test]
    fn the_png_decodes_to_the_canvas_size_and_pixels() {
        let mut c = Canvas::new(5, 3, Color::WHITE);
        c.rect(0.0, 0.0, 2.0, 3.0, Some(Color::rgb(10, 20, 30)), None);
        let bytes = render(&c);
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.width, info.height, info.color_type),
            (5, 3, png::ColorType::Rgb)
        );
        assert_eq!(buf[..3], [10, 20, 30]);
        assert_eq!(buf[6..9], [255, 255, 255]);
    }
}
