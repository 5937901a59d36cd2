//! Geometry of the household: a scene of axis-aligned boxes (walls, surfaces,
//! occluders, objects) with collision queries, ray casts and camera visibility. This is
//! the only crate that names parry's types; everything else sees plain arrays.
//!
//! ```
//! use geom::{Camera, Scene};
//! let mut scene = Scene::default();
//! let table = scene.add_box([0.0, 0.0, 0.35], [2.8, 0.7, 0.7]);
//! scene.add_box([0.0, 0.0, 1.05], [0.07, 0.7, 0.7]); // an occluder in the middle
//! let cam = Camera::looking_at([0.0, -1.5, 1.3], [0.0, 0.0, 0.7]);
//! assert!(scene.visible(&cam, [0.3, 0.0, 0.735], &[table]));
//! assert!(!scene.visible(&cam, [0.8, 0.0, 0.735], &[table])); // outside the 45° field
//! assert!(scene.collides_disc([0.0, 0.5], 0.35, (0.0, 1.5)));
//! ```

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::Cuboid;

/// Index of a body in a [`Scene`].
pub type BodyId = usize;

/// A scene of static boxes.
#[derive(Clone, Default)]
pub struct Scene {
    shapes: Vec<Cuboid>,
    poses: Vec<Pose>,
    /// (min, max) corners, for cheap rejection.
    bounds: Vec<([f64; 3], [f64; 3])>,
    /// Bodies taken out of the scene (a held object) are kept but ignored.
    active: Vec<bool>,
}

impl Scene {
    /// Adds a box by centre and full size; returns its id.
    pub fn add_box(&mut self, center: [f64; 3], size: [f64; 3]) -> BodyId {
        let half = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
        self.shapes
            .push(Cuboid::new(Vector::new(half[0], half[1], half[2])));
        self.poses.push(Pose::translation(0.0, 0.0, 0.0));
        self.bounds.push(([0.0; 3], [0.0; 3]));
        self.active.push(true);
        let id = self.shapes.len() - 1;
        self.set_center(id, center);
        id
    }

    /// Moves body `id` so that its centre is `center`.
    pub fn set_center(&mut self, id: BodyId, center: [f64; 3]) {
        let h = self.shapes[id].half_extents;
        self.poses[id] = Pose::translation(center[0], center[1], center[2]);
        self.bounds[id] = (
            [center[0] - h.x, center[1] - h.y, center[2] - h.z],
            [center[0] + h.x, center[1] + h.y, center[2] + h.z],
        );
    }

    /// Takes body `id` out of (false) or back into (true) every query.
    pub fn set_active(&mut self, id: BodyId, active: bool) {
        self.active[id] = active;
    }

    /// The (min, max) corners of body `id`.
    pub fn bounds(&self, id: BodyId) -> ([f64; 3], [f64; 3]) {
        self.bounds[id]
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether the scene is empty.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Whether a vertical cylinder (a robot footprint at `xy` with `radius`, spanning
    /// heights `z`) touches any body.
    pub fn collides_disc(&self, xy: [f64; 2], radius: f64, z: (f64, f64)) -> bool {
        self.bounds.iter().zip(&self.active).any(|((lo, hi), &on)| {
            if !on || z.1 < lo[2] || z.0 > hi[2] {
                return false;
            }
            let dx = (lo[0] - xy[0]).max(0.0).max(xy[0] - hi[0]);
            let dy = (lo[1] - xy[1]).max(0.0).max(xy[1] - hi[1]);
            dx * dx + dy * dy <= radius * radius
        })
    }

    /// Whether a box (centre, full size) overlaps any body other than `ignore`.
    pub fn collides_box(&self, center: [f64; 3], size: [f64; 3], ignore: &[BodyId]) -> bool {
        let q = Cuboid::new(Vector::new(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0));
        let qp = Pose::translation(center[0], center[1], center[2]);
        let (lo, hi) = (
            [
                center[0] - size[0] / 2.0,
                center[1] - size[1] / 2.0,
                center[2] - size[2] / 2.0,
            ],
            [
                center[0] + size[0] / 2.0,
                center[1] + size[1] / 2.0,
                center[2] + size[2] / 2.0,
            ],
        );
        (0..self.shapes.len())
            .filter(|&b| self.active[b] && !ignore.contains(&b))
            .filter(|&b| {
                let (blo, bhi) = &self.bounds[b];
                (0..3).all(|k| lo[k] <= bhi[k] && blo[k] <= hi[k])
            })
            .any(|b| {
                parry3d_f64::query::intersection_test(&qp, &q, &self.poses[b], &self.shapes[b])
                    .is_ok_and(|i| i.intersecting)
            })
    }

    /// The first body the segment `from → to` enters, with the fraction of the segment
    /// travelled, ignoring `ignore`.
    pub fn first_hit(
        &self,
        from: [f64; 3],
        to: [f64; 3],
        ignore: &[BodyId],
    ) -> Option<(BodyId, f64)> {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let ray = Ray::new(
            Vector::new(from[0], from[1], from[2]),
            Vector::new(d[0], d[1], d[2]),
        );
        let mut best: Option<(BodyId, f64)> = None;
        for b in 0..self.shapes.len() {
            if ignore.contains(&b)
                || !self.active[b]
                || !segment_meets_bounds(from, d, &self.bounds[b])
            {
                continue;
            }
            if let Some(t) = self.shapes[b].cast_ray(&self.poses[b], &ray, 1.0, true) {
                if best.is_none_or(|(_, bt)| t < bt) {
                    best = Some((b, t));
                }
            }
        }
        best
    }

    /// Whether `camera` sees `point`: inside its frustum, within range, and nothing but
    /// the bodies in `ignore` (the surface the point rests on, the object it is the
    /// centre of) between them.
    pub fn visible(&self, camera: &Camera, point: [f64; 3], ignore: &[BodyId]) -> bool {
        camera.in_view(point)
            && self
                .first_hit(camera.position, point, ignore)
                .is_none_or(|(_, t)| t >= 1.0 - 1e-9)
    }

    /// Visibility of many points at once (appended to `out`, one flag per point).
    pub fn visible_batch(
        &self,
        camera: &Camera,
        points: &[[f64; 3]],
        ignore: &[BodyId],
        out: &mut Vec<bool>,
    ) {
        let near: Vec<BodyId> = (0..self.len())
            .filter(|&b| {
                !ignore.contains(&b)
                    && self.active[b]
                    && box_distance(camera.position, &self.bounds[b]) <= camera.range
            })
            .collect();
        out.extend(points.iter().map(|&p| {
            camera.in_view(p) && !near.iter().any(|&b| self.blocks(b, camera.position, p))
        }));
    }

    fn blocks(&self, b: BodyId, from: [f64; 3], to: [f64; 3]) -> bool {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        if !segment_meets_bounds(from, d, &self.bounds[b]) {
            return false;
        }
        let ray = Ray::new(
            Vector::new(from[0], from[1], from[2]),
            Vector::new(d[0], d[1], d[2]),
        );
        self.shapes[b]
            .cast_ray(&self.poses[b], &ray, 1.0 - 1e-9, true)
            .is_some()
    }
}

/// Slab test of a segment against a box's bounds.
fn segment_meets_bounds(from: [f64; 3], d: [f64; 3], (lo, hi): &([f64; 3], [f64; 3])) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        if d[k].abs() < 1e-15 {
            if from[k] < lo[k] || from[k] > hi[k] {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo[k] - from[k]) / d[k], (hi[k] - from[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
        if t0 > t1 {
            return false;
        }
    }
    true
}

fn box_distance(p: [f64; 3], (lo, hi): &([f64; 3], [f64; 3])) -> f64 {
    (0..3)
        .map(|k| (lo[k] - p[k]).max(0.0).max(p[k] - hi[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A pinhole camera: position, pan (yaw) and tilt (pitch, negative looks down), field
/// of view and range. Defaults follow the PR2's Kinect: 45° × 34.5°, 2.5 m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Optical centre.
    pub position: [f64; 3],
    /// Yaw, radians, counter-clockwise from +x.
    pub pan: f64,
    /// Pitch, radians, positive up.
    pub tilt: f64,
    /// Horizontal field of view, radians.
    pub h_fov: f64,
    /// Vertical field of view, radians.
    pub v_fov: f64,
    /// Visibility range, metres.
    pub range: f64,
}

impl Camera {
    /// A camera at `position` aimed at `target`, with the default optics.
    pub fn looking_at(position: [f64; 3], target: [f64; 3]) -> Self {
        let d = [
            target[0] - position[0],
            target[1] - position[1],
            target[2] - position[2],
        ];
        Camera {
            position,
            pan: d[1].atan2(d[0]),
            tilt: d[2].atan2((d[0] * d[0] + d[1] * d[1]).sqrt()),
            h_fov: 45f64.to_radians(),
            v_fov: 34.5f64.to_radians(),
            range: 2.5,
        }
    }

    /// Whether `p` is inside the frustum and within range.
    pub fn in_view(&self, p: [f64; 3]) -> bool {
        let d = [
            p[0] - self.position[0],
            p[1] - self.position[1],
            p[2] - self.position[2],
        ];
        let dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if dist2 > self.range * self.range || dist2 < 1e-12 {
            return false;
        }
        // Camera axes: forward f, left l, up u.
        let (cp, sp, ct, st) = (
            self.pan.cos(),
            self.pan.sin(),
            self.tilt.cos(),
            self.tilt.sin(),
        );
        let f = [cp * ct, sp * ct, st];
        let l = [-sp, cp, 0.0];
        let u = [-cp * st, -sp * st, ct];
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        let (x, y, z) = (dot(f), dot(l), dot(u));
        x > 0.0
            && (y / x).abs() <= (self.h_fov / 2.0).tan()
            && (z / x).abs() <= (self.v_fov / 2.0).tan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::{prop_assert, prop_assert_eq};

    fn table_scene() -> (Scene, BodyId) {
        let mut s = Scene::default();
        let t = s.add_box([0.0, 0.0, 0.35], [2.8, 0.7, 0.7]);
        s.add_box([1.05, 0.0, 1.05], [0.07, 0.7, 0.7]);
        (s, t)
    }

    #[test]
    fn occluder_hides_what_is_behind_it() {
        let (s, t) = table_scene();
        let cam = Camera::looking_at([0.3, -1.6, 1.3], [0.6, 0.0, 0.7]);
        assert!(s.visible(&cam, [0.6, 0.0, 0.735], &[t]));
        assert!(
            !s.visible(&cam, [1.3, 0.2, 0.735], &[t]),
            "behind the occluder"
        );
        // A point on the top face: the surface itself blocks it unless it is named.
        assert!(!s.visible(&cam, [0.6, 0.0, 0.699], &[]));
        assert!(s.visible(&cam, [0.6, 0.0, 0.699], &[t]));
        let pts = [[0.6, 0.0, 0.735], [1.3, 0.2, 0.735], [5.0, 0.0, 0.735]];
        let mut out = Vec::new();
        s.visible_batch(&cam, &pts, &[t], &mut out);
        assert_eq!(out, vec![true, false, false]);
    }

    #[test]
    fn frustum_and_range() {
        let cam = Camera::looking_at([0.0, 0.0, 1.0], [1.0, 0.0, 1.0]);
        assert!(cam.in_view([2.0, 0.0, 1.0]));
        assert!(!cam.in_view([3.0, 0.0, 1.0]), "beyond 2.5 m");
        assert!(!cam.in_view([-1.0, 0.0, 1.0]), "behind");
        assert!(
            !cam.in_view([1.0, 1.0, 1.0]),
            "45 degrees to the side is outside a 45 degree field"
        );
        assert!(cam.in_view([1.0, 0.4, 1.0]));
    }

    #[test]
    fn footprint_and_box_collisions() {
        let (s, t) = table_scene();
        assert!(s.collides_disc([0.0, 0.6], 0.35, (0.0, 1.5)));
        assert!(!s.collides_disc([0.0, 0.8], 0.35, (0.0, 1.5)));
        assert!(s.collides_box([0.0, 0.0, 0.72], [0.1, 0.1, 0.1], &[]));
        assert!(!s.collides_box([0.0, 0.0, 0.72], [0.1, 0.1, 0.1], &[t]));
        assert!(
            !s.collides_box([0.0, 0.0, 0.8], [0.1, 0.1, 0.1], &[]),
            "resting above, not touching"
        );
    }

    #[test]
    fn moved_and_inactive_bodies() {
        let (mut s, t) = table_scene();
        let cube = s.add_box([0.0, 0.0, 0.735], [0.07, 0.07, 0.07]);
        assert!(s.collides_box([0.0, 0.0, 0.735], [0.02, 0.02, 0.02], &[t]));
        s.set_active(cube, false);
        assert!(!s.collides_box([0.0, 0.0, 0.735], [0.02, 0.02, 0.02], &[t]));
        s.set_active(cube, true);
        s.set_center(cube, [0.5, 0.0, 0.735]);
        assert!(!s.collides_box([0.0, 0.0, 0.735], [0.02, 0.02, 0.02], &[t]));
        assert!(s.collides_box([0.5, 0.0, 0.735], [0.02, 0.02, 0.02], &[t]));
        assert!((s.bounds(cube).0[0] - 0.465).abs() < 1e-12);
        let cam = Camera::looking_at([0.5, -1.5, 1.3], [0.5, 0.0, 0.7]);
        assert_eq!(
            s.first_hit(cam.position, [0.5, 0.0, 0.735], &[t])
                .map(|h| h.0),
            Some(cube)
        );
    }

    proptest::proptest! {
        #[test]
        fn collision_is_symmetric(x in -2.0..2.0f64, y in -2.0..2.0f64, w in 0.05..1.0f64) {
            let mut a = Scene::default();
            a.add_box([x, y, 0.5], [w, w, w]);
            let mut b = Scene::default();
            b.add_box([0.0, 0.0, 0.35], [2.8, 0.7, 0.7]);
            prop_assert_eq!(a.collides_box([0.0, 0.0, 0.35], [2.8, 0.7, 0.7], &[]), b.collides_box([x, y, 0.5], [w, w, w], &[]));
        }

        #[test]
        fn visibility_is_monotone_in_distance(d1 in 0.3..3.0f64, d2 in 0.3..3.0f64) {
            // Along the optical axis in free space, a nearer point is visible whenever a farther one is.
            let s = Scene::default();
            let cam = Camera::looking_at([0.0, 0.0, 1.0], [1.0, 0.0, 1.0]);
            let (near, far) = if d1 < d2 { (d1, d2) } else { (d2, d1) };
            if s.visible(&cam, [far, 0.0, 1.0], &[]) {
                prop_assert!(s.visible(&cam, [near, 0.0, 1.0], &[]));
            }
        }
    }
}
