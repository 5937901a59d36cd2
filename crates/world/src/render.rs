//! Top-down drawings of a household, as in the CoCo-TAMP paper's figure 2: walls with doorways,
//! room floors labelled with their type, surfaces (blue) labelled, occluders (yellow),
//! objects (grey), the target (red), the goal surface (green outline), and optionally
//! the robot with its camera's field of view and a base path.

use crate::architecture::Architecture;
use crate::household::{Aabb, Household, Room};
use crate::motion::Path;
use crate::robot::{Config, RobotModel};
use canvas::{Anchor, Canvas, Color};

/// What to draw over the household.
#[derive(Clone, Debug, Default)]
pub struct Overlay<'a> {
    /// The robot: base configuration, camera pan (world frame, radians) and model.
    pub robot: Option<(Config, f64, &'a RobotModel)>,
    /// A base path.
    pub path: Option<&'a Path>,
    /// Where the robot stood at each detect, in order: numbered along the path.
    pub detects: &'a [[f64; 2]],
}

/// Pixels per metre.
const SCALE: f64 = 36.0;
const MARGIN: f64 = 30.0;
/// Text size of room and surface names, in pixels.
const LABEL: f64 = 10.0;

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
    render_with(h, &Overlay::default())
}

/// Draws `h` top-down with an overlay.
pub fn render_with(h: &Household, overlay: &Overlay) -> Canvas {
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
        draw_room(&mut c, &v, h, room);
    }
    for w in &Architecture::of(h).walls {
        v.rect(&mut c, w, Some(Color::rgb(60, 60, 60)), None);
    }
    if let Some(path) = overlay.path {
        draw_path(&mut c, &v, path);
    }
    if let Some((q, pan, model)) = overlay.robot {
        draw_robot(&mut c, &v, &q, pan, model);
    }
    // Names on a light ground, so that no path or robot hides them; the numbers of
    // the looks over them.
    for room in &h.rooms {
        draw_labels(&mut c, &v, h, room);
    }
    draw_detects(&mut c, &v, overlay.detects);
    c.text(
        MARGIN,
        ht as f64 - 8.0,
        11.0,
        Color::BLACK,
        &format!(
            "{} seed {}: fetch {} (red) to {} (green)",
            h.params.layout, h.params.seed, h.target, h.goal_surface
        ),
    );
    c
}

/// Draws a room's floor and its surfaces with their occluders and objects (the target
/// in red; the goal outlined in green).
fn draw_room(c: &mut Canvas, v: &View, h: &Household, room: &Room) {
    let floor = Aabb {
        center: [room.center[0], room.center[1], 0.0],
        size: [room.size[0], room.size[1], 0.0],
    };
    v.rect(c, &floor, Some(Color::rgb(245, 240, 230)), None);
    for s in &room.surfaces {
        let goal = s.name == h.goal_surface;
        let stroke = goal.then_some((Color::rgb(0, 170, 60), 4.0));
        v.rect(c, &s.body, Some(Color::rgb(90, 140, 220)), stroke);
        for o in &s.occluders {
            v.rect(c, o, Some(Color::rgb(240, 200, 40)), None);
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
            v.rect(c, &big, Some(color), None);
        }
    }
}

/// Writes a room's name and its surfaces' names (the goal's marked).
fn draw_labels(c: &mut Canvas, v: &View, h: &Household, room: &Room) {
    let (lx, ly) = v.px(room.center[0], room.center[1] + room.size[1] / 2.0 - 0.4);
    label(c, lx, ly, LABEL + 1.0, Color::BLACK, &room.name);
    for s in &room.surfaces {
        let (sx, sy) = v.px(
            s.body.center[0],
            s.body.center[1] - s.body.size[1] / 2.0 - 0.4,
        );
        let text = if s.name == h.goal_surface {
            format!("{} (goal)", s.kind)
        } else {
            s.kind.clone()
        };
        label(c, sx, sy, LABEL, Color::rgb(30, 60, 140), &text);
    }
}

/// Text centred at x on a translucent white ground.
fn label(c: &mut Canvas, x: f64, y: f64, size: f64, color: Color, text: &str) {
    let w = canvas::text_width(size, text);
    let ground = Color::WHITE.alpha(200);
    c.rect(
        x - w / 2.0 - 2.0,
        y - size * 0.8,
        w + 4.0,
        size + 1.0,
        Some(ground),
        None,
    );
    c.text_anchored(x, y, size, color, text, Anchor::Middle);
}

/// Numbers the places the robot looked from (1 = the first detect); looks from one
/// place share a label ("3,4").
fn draw_detects(c: &mut Canvas, v: &View, detects: &[[f64; 2]]) {
    let mut places: Vec<([f64; 2], Vec<usize>)> = Vec::new();
    for (k, p) in detects.iter().enumerate() {
        let near = places
            .iter_mut()
            .find(|(q, _)| (q[0] - p[0]).hypot(q[1] - p[1]) < 0.4);
        match near {
            Some((_, ks)) => ks.push(k + 1),
            None => places.push((*p, vec![k + 1])),
        }
    }
    let ink = Color::rgb(120, 20, 100);
    for (p, ks) in &places {
        let (x, y) = v.px(p[0], p[1]);
        c.circle(x, y, 4.0, ink);
        let text: Vec<String> = ks.iter().map(|k| k.to_string()).collect();
        let text = text.join(",");
        let w = canvas::text_width(9.0, &text);
        c.rect(
            x + 4.0,
            y - 16.0,
            w + 4.0,
            11.0,
            Some(Color::WHITE.alpha(215)),
            Some((ink, 1.0)),
        );
        c.text(x + 6.0, y - 7.5, 9.0, ink, &text);
    }
}

fn draw_path(c: &mut Canvas, v: &View, path: &Path) {
    let color = Color::rgb(200, 40, 160);
    for w in path.configs.windows(2) {
        let (x0, y0) = v.px(w[0].x, w[0].y);
        let (x1, y1) = v.px(w[1].x, w[1].y);
        c.line(x0, y0, x1, y1, color, 2.0);
    }
    for q in &path.configs {
        let (x, y) = v.px(q.x, q.y);
        c.circle(x, y, 2.5, color);
    }
}

fn draw_robot(c: &mut Canvas, v: &View, q: &Config, pan: f64, model: &RobotModel) {
    let (x, y) = v.px(q.x, q.y);
    // The camera's horizontal field of view, to its range.
    let half = 22.5f64.to_radians();
    let mut cone = vec![(x, y)];
    for i in 0..=8 {
        let a = pan - half + 2.0 * half * i as f64 / 8.0;
        cone.push(v.px(q.x + 2.5 * a.cos(), q.y + 2.5 * a.sin()));
    }
    cone.push((x, y));
    let orange = Color::rgb(240, 120, 20);
    for w in cone.windows(2) {
        c.line(w[0].0, w[0].1, w[1].0, w[1].1, orange, 1.5);
    }
    c.circle(x, y, model.radius * SCALE, Color::rgb(40, 40, 40));
    let (hx, hy) = v.px(
        q.x + model.radius * q.theta.cos(),
        q.y + model.radius * q.theta.sin(),
    );
    c.line(x, y, hx, hy, Color::WHITE, 2.0);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Layout;

    #[test]
    fn renders_every_paper_layout_at_the_expected_size() {
        for layout in Layout::PAPER {
            let h = Household::sample(layout, 1).unwrap();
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

    #[test]
    fn names_are_drawn_over_the_robot_and_looks_are_numbered_by_place() {
        let h = Household::sample(Layout::parse("2/4").unwrap(), 1).unwrap();
        let model = RobotModel::default();
        let goal = h.surface(&h.goal_surface).unwrap();
        // The robot right on the goal surface's label.
        let q = Config::new(
            goal.body.center[0],
            goal.body.center[1] - goal.body.size[1] / 2.0 - 0.4,
            0.0,
        );
        let looks = [[1.0, 1.0], [1.1, 1.05], [4.0, 2.0]];
        let overlay = Overlay {
            robot: Some((q, 0.0, &model)),
            path: None,
            detects: &looks,
        };
        let svg = render_with(&h, &overlay).to_svg();
        let robot = svg.find("<circle").expect("the robot");
        let label = svg.find("(goal)</text>").expect("the goal's label");
        assert!(label > robot, "the label is drawn after (over) the robot");
        assert!(
            svg.contains(">1,2</text>"),
            "two looks from one place share a label"
        );
        assert!(svg.contains(">3</text>"));
        assert!(
            svg.find(">3</text>").unwrap() > label,
            "numbers over the names"
        );
    }
}
