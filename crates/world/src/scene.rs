//! A household as geometry: every wall, surface, occluder and object as a box in a
//! [`geom::Scene`], with the robot's footprint and held object checked against it.

use crate::architecture::Architecture;
use crate::household::{Aabb, Household, OBJECT_SIZE, SURFACE_SIZE};
use crate::robot::{Config, RobotModel};
use geom::{BodyId, Camera, Scene};
use std::collections::BTreeMap;

/// What a body of the scene is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Body {
    /// A wall piece.
    Wall,
    /// A surface, by name.
    Surface(String),
    /// An occluder standing on a surface.
    Occluder(String),
    /// An object, by name.
    Object(String),
}

/// The geometry of a household.
#[derive(Clone)]
pub struct HouseScene {
    /// Every body.
    pub scene: Scene,
    /// Walls and surfaces only: what the base footprint can hit (occluders and objects
    /// stand on surfaces).
    base: Scene,
    /// Walls and occluders: all that rises above the surfaces' objects, so all a held
    /// object carried above them can hit.
    tall: Scene,
    kinds: Vec<Body>,
    surfaces: BTreeMap<String, BodyId>,
    objects: BTreeMap<String, BodyId>,
    /// Walls and doorways.
    pub architecture: Architecture,
    /// Bounds of the floor (min, max).
    pub floor: ([f64; 2], [f64; 2]),
}

impl HouseScene {
    /// Builds the scene of `h`.
    pub fn new(h: &Household) -> HouseScene {
        let architecture = Architecture::of(h);
        let mut hs = HouseScene {
            scene: Scene::default(),
            base: Scene::default(),
            tall: Scene::default(),
            kinds: Vec::new(),
            surfaces: BTreeMap::new(),
            objects: BTreeMap::new(),
            floor: h.floor(),
            architecture: architecture.clone(),
        };
        for w in &architecture.walls {
            hs.add(w, Body::Wall);
            hs.base.add_box(w.center, w.size);
            hs.tall.add_box(w.center, w.size);
        }
        for s in h.rooms.iter().flat_map(|r| &r.surfaces) {
            let id = hs.add(&s.body, Body::Surface(s.name.clone()));
            hs.surfaces.insert(s.name.clone(), id);
            hs.base.add_box(s.body.center, s.body.size);
            for o in &s.occluders {
                hs.add(o, Body::Occluder(s.name.clone()));
                hs.tall.add_box(o.center, o.size);
            }
            for o in &s.objects {
                let id = hs.add(&o.pose, Body::Object(o.name.clone()));
                hs.objects.insert(o.name.clone(), id);
            }
        }
        hs
    }

    fn add(&mut self, b: &Aabb, kind: Body) -> BodyId {
        self.kinds.push(kind);
        self.scene.add_box(b.center, b.size)
    }

    /// What body `id` is.
    pub fn body(&self, id: BodyId) -> &Body {
        &self.kinds[id]
    }

    /// The body of surface `name`.
    pub fn surface(&self, name: &str) -> Option<BodyId> {
        self.surfaces.get(name).copied()
    }

    /// The body of object `name`.
    pub fn object(&self, name: &str) -> Option<BodyId> {
        self.objects.get(name).copied()
    }

    /// Objects by name.
    pub fn objects(&self) -> impl Iterator<Item = (&str, BodyId)> {
        self.objects.iter().map(|(n, &b)| (n.as_str(), b))
    }

    /// Whether the robot at `q` collides, with `held` (an object's full size) riding at
    /// the model's held offset.
    pub fn base_collides(&self, model: &RobotModel, q: &Config, held: Option<[f64; 3]>) -> bool {
        let out = q.x - model.radius < self.floor.0[0]
            || q.x + model.radius > self.floor.1[0]
            || q.y - model.radius < self.floor.0[1]
            || q.y + model.radius > self.floor.1[1];
        out || self
            .base
            .collides_disc([q.x, q.y], model.radius, (0.0, model.height))
            || held.is_some_and(|size| {
                // The cube may be turned: check its bounding square, conservatively.
                // Carried above the surfaces' objects, only walls and occluders can
                // be in the way; lower, everything is checked.
                let side = size[0].hypot(size[1]);
                let bottom = model.held_offset[2] - size[2] / 2.0;
                let scene = if bottom > SURFACE_SIZE.2 + OBJECT_SIZE + 1e-9 {
                    &self.tall
                } else {
                    &self.scene
                };
                scene.collides_box(q.transform(model.held_offset), [side, side, size[2]], &[])
            })
    }

    /// A base configuration beside surface `name`, facing it from its −y side
    /// (`side` < 0) or +y side, at x = `x`, `clearance` metres from its edge.
    pub fn approach(
        &self,
        model: &RobotModel,
        name: &str,
        x: f64,
        side: f64,
        clearance: f64,
    ) -> Option<Config> {
        let (lo, hi) = self.scene.bounds(self.surface(name)?);
        let d = model.radius + clearance;
        Some(if side < 0.0 {
            Config::new(x, lo[1] - d, std::f64::consts::FRAC_PI_2)
        } else {
            Config::new(x, hi[1] + d, -std::f64::consts::FRAC_PI_2)
        })
    }

    /// Whether `camera` sees the centre of object `name` (its own box and its
    /// supporting surface excepted).
    pub fn sees_object(&self, camera: &Camera, name: &str, support: Option<BodyId>) -> bool {
        let Some(id) = self.object(name) else {
            return false;
        };
        let (lo, hi) = self.scene.bounds(id);
        let c = [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0);
        let ignore: Vec<BodyId> = std::iter::once(id).chain(support).collect();
        self.scene.visible(camera, c, &ignore)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Layout;

    fn house() -> Household {
        Household::sample(Layout::parse("4/8").unwrap(), 2).unwrap()
    }

    #[test]
    fn footprint_meets_walls_and_surfaces_but_passes_doorways() {
        let h = house();
        let s = HouseScene::new(&h);
        let m = RobotModel::default();
        let c = h.rooms[0].center;
        assert!(!s.base_collides(&m, &Config::new(c[0], c[1], 0.0), None));
        let surf = &h.rooms[0].surfaces[0].body;
        assert!(s.base_collides(
            &m,
            &Config::new(surf.center[0], surf.center[1] + 0.5, 0.0),
            None
        ));
        let d = s.architecture.doorways[0].center;
        assert!(!s.base_collides(&m, &Config::new(d[0], d[1], 0.0), None));
        assert!(s.base_collides(&m, &Config::new(d[0], d[1] + 1.0, 0.0), None));
        assert!(
            s.base_collides(&m, &Config::new(-20.0, 0.0, 0.0), None),
            "off the floor"
        );
    }

    #[test]
    fn a_held_object_collides_where_the_base_does_not() {
        let h = house();
        let s = HouseScene::new(&h);
        let m = RobotModel::default();
        let surf = &h.rooms[0].surfaces[0];
        let occ = surf.occluders[0].center;
        // Stand beside the surface facing it, with the held object over the occluder.
        let y = surf.body.center[1] - surf.body.size[1] / 2.0 - m.radius - 0.05;
        let q = Config::new(occ[0], y, std::f64::consts::FRAC_PI_2);
        assert!(!s.base_collides(&m, &q, None));
        let held_y = q.transform(m.held_offset)[1];
        assert!(held_y > surf.body.center[1] - surf.body.size[1] / 2.0);
        assert!(s.base_collides(&m, &q, Some([0.07; 3])));
        let away = Config::new(occ[0], y, -std::f64::consts::FRAC_PI_2);
        assert!(!s.base_collides(&m, &away, Some([0.07; 3])));
    }

    #[test]
    fn objects_are_seen_unless_hidden() {
        let h = house();
        let s = HouseScene::new(&h);
        let surf = &h.rooms[0].surfaces[0];
        let o = &surf.objects[0];
        let eye = [o.pose.center[0], surf.body.center[1] - 1.2, 1.35];
        let cam = Camera::looking_at(eye, o.pose.center);
        assert!(s.sees_object(&cam, &o.name, s.surface(&surf.name)));
        // Walls hide the next room; its doorway does not.
        let d = s.architecture.doorways[0];
        assert!(!d.along_x, "rooms 0 and 1 share a wall along y");
        let wall_eye = [d.center[0] + 1.0, d.center[1] - 2.0, 1.35];
        let wall_point = [d.center[0] - 1.0, d.center[1] - 2.0, 1.0];
        assert!(!s
            .scene
            .visible(&Camera::looking_at(wall_eye, wall_point), wall_point, &[]));
        let door_eye = [d.center[0] + 1.0, d.center[1], 1.35];
        let door_point = [d.center[0] - 1.0, d.center[1], 1.0];
        assert!(s
            .scene
            .visible(&Camera::looking_at(door_eye, door_point), door_point, &[]));
    }
}
