//! Top-down drawings of a household, as in the seed's figure 2: room floors labelled
//! with their type, surfaces (blue) labelled, occluders (yellow), objects (grey), the
//! target (red) and the goal surface (green outline).

use crate::household::{Aabb, Household};
use canvas::{Anchor, Canvas, Color};

/// Pixels per metre.
const SCALE: f64 = 36.0;
const MARGIN: f64 = 30.0;

struct View {
    min_x: f64,
    max_y: f64,
}

impl View {
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            MARGIN + (x - self.min_x) * SCALE,
            MARGIN + (self.max_y - y) * SCALE,
        )
    }

    fn rect(&self, c: &mut Canvas, b: &Aabb, fill: Option<Color>, stroke: Option<(Color, f64)>) {
        let (x0, y0) = self.px(b.center[0] - b.size[0] / 2.0, b.center[1] + b.size[1] / 2.0);
        c.rect(x0, y0, b.size[0] * SCALE, b.size[1] * SCALE, fill, stroke);
    }
}

/// Draws `h` top-down.
pub fn render(h: &Household) -> Canvas {
    let xs = h
        .rooms
        .iter()
        .flat_map(|r| [r.center[0] - r.size[0] / 2.0, r.center[0] + r.size[0] / 2.0]);
    let ys = h
        .rooms
        .iter()
        .flat_map(|r| [r.center[1] - r.size[1] / 2.0, r.center[1] + r.size[1] / 2.0]);
    let (min_x, max_x) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let (min_y, max_y) = ys.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
    let w = ((max_x - min_x) * SCALE + 2.0 * MARGIN) as u32;
    let ht = ((max_y - min_y) * SCALE + 2.0 * MARGIN + 20.0) as u32;
    let mut c = Canvas::new(w, ht, Color::WHITE);
    let v = View { min_x, max_y };
    for room in &h.rooms {
        let floor = Aabb {
            center: [room.center[0], room.center[1], 0.0],
            size: [room.size[0], room.size[1], 0.0],
        };
        v.rect(
            &mut c,
            &floor,
            Some(Color::rgb(245, 240, 230)),
            Some((Color::rgb(60, 60, 60), 3.0)),
        );
        let (lx, ly) = v.px(room.center[0], room.center[1] + room.size[1] / 2.0 - 0.4);
        c.text_anchored(lx, ly, 8.0, Color::BLACK, &room.name, Anchor::Middle);
        for s in &room.surfaces {
            let goal = s.name == h.goal_surface;
            let stroke = if goal {
                Some((Color::rgb(0, 170, 60), 4.0))
            } else {
                None
            };
            v.rect(&mut c, &s.body, Some(Color::rgb(90, 140, 220)), stroke);
            for o in &s.occluders {
                v.rect(&mut c, o, Some(Color::rgb(240, 200, 40)), None);
            }
            for o in &s.objects {
                let color = if o.name == h.target {
                    Color::rgb(220, 30, 30)
                } else {
                    Color::rgb(110, 110, 110)
                };
                let big = Aabb {
                    center: o.pose.center,
                    size: [0.18, 0.18, 0.0],
                };
                v.rect(&mut c, &big, Some(color), None);
            }
            let (sx, sy) = v.px(
                s.body.center[0],
                s.body.center[1] - s.body.size[1] / 2.0 - 0.35,
            );
            let label = if goal {
                format!("{} (goal)", s.kind)
            } else {
                s.kind.clone()
            };
            c.text_anchored(sx, sy, 8.0, Color::rgb(30, 60, 140), &label, Anchor::Middle);
        }
    }
    c.text(
        MARGIN,
        ht as f64 - 8.0,
        8.0,
        Color::BLACK,
        &format!(
            "{} seed {}: fetch {} (red) to {} (green)",
            h.params.layout, h.params.seed, h.target, h.goal_surface
        ),
    );
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GenerationParams, Housekeep, Layout, Placement};

    #[test]
    fn renders_every_paper_layout_at_the_expected_size() {
        let data = Housekeep::embedded();
        for layout in Layout::PAPER {
            let h = Household::generate(
                &data,
                &GenerationParams {
                    layout,
                    objects_per_surface: 2,
                    placement: Placement::Commonsense,
                    seed: 1,
                },
            )
            .unwrap();
            let c = render(&h);
            let png = c.to_png();
            assert_eq!(&png[1..4], b"PNG");
            assert_eq!(
                u32::from_be_bytes(png[16..20].try_into().unwrap()),
                c.width()
            );
            assert_eq!(
                u32::from_be_bytes(png[20..24].try_into().unwrap()),
                c.height()
            );
            let width = if layout.rooms >= 4 {
                4.0 * 7.5
            } else {
                layout.rooms as f64 * 7.5
            };
            assert_eq!(c.width(), (width * SCALE + 2.0 * MARGIN) as u32);
            assert!(c.to_svg().contains(&h.target));
        }
    }
}
