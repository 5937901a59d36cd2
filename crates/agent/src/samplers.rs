//! The samplers behind the household streams, over the world crate: each a small
//! function of the scene, the robot and a seeded RNG, returning `None` when a draw
//! fails (the stream planner then asks again or moves on).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use world::household::OBJECT_SIZE;
use world::motion::BaseSpace;
use world::{Config, HouseScene, MotionParams, Path, RobotModel};

/// A head configuration: pan (relative to the base) and tilt, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Head {
    /// Pan, relative to the base heading.
    pub pan: f64,
    /// Tilt, positive up.
    pub tilt: f64,
}

/// Attempts per draw before a sampler reports failure.
const ATTEMPTS: usize = 50;

/// A free placement for a 7 cm cube on surface `name`: uniform on its top, inset by
/// half the cube, not touching occluders or other objects.
pub fn placement(scene: &HouseScene, name: &str, rng: &mut ChaCha8Rng) -> Option<[f64; 3]> {
    let support = scene.surface(name)?;
    let (lo, hi) = scene.scene.bounds(support);
    let h = OBJECT_SIZE / 2.0 + 0.01;
    (0..ATTEMPTS).find_map(|_| {
        let p = [
            rng.random_range(lo[0] + h..hi[0] - h),
            rng.random_range(lo[1] + h..hi[1] - h),
            hi[2] + OBJECT_SIZE / 2.0 + 1e-6,
        ];
        (!scene.scene.collides_box(p, [OBJECT_SIZE; 3], &[support])).then_some(p)
    })
}

/// A collision-free base configuration from which the gripper reaches `pose` (from the
/// surface's −y or +y side, facing it, the base somewhat left or right of the pose).
pub fn reach_config(
    scene: &HouseScene,
    model: &RobotModel,
    pose: [f64; 3],
    held: Option<[f64; 3]>,
    rng: &mut ChaCha8Rng,
) -> Option<Config> {
    (0..ATTEMPTS).find_map(|_| {
        let bearing = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let d = rng.random_range(model.reach.0..model.reach.1);
        let (x, y) = (pose[0] + d * bearing.cos(), pose[1] + d * bearing.sin());
        let facing = (pose[1] - y).atan2(pose[0] - x);
        let q = Config::new(x, y, facing + rng.random_range(-0.5..0.5));
        (model.reaches(&q, pose) && !scene.base_collides(model, &q, held)).then_some(q)
    })
}

/// A base path from `a` to `b` (RRT-Connect with `seed`).
pub fn base_motion(
    scene: &HouseScene,
    model: &RobotModel,
    params: &MotionParams,
    held: Option<[f64; 3]>,
    a: Config,
    b: Config,
    seed: u64,
) -> Option<Path> {
    BaseSpace {
        scene,
        model,
        held,
        params,
    }
    .plan(a, b, seed)
    .ok()
}

/// A base and head configuration from which `target` (resting on `support`) is in the
/// camera's view and not occluded: bearing uniform, distance U(0.5, 1.5) m, base
/// collision-free and facing the target, head aimed at it.
pub fn inverse_visibility(
    scene: &HouseScene,
    model: &RobotModel,
    target: [f64; 3],
    support: &str,
    held: Option<[f64; 3]>,
    rng: &mut ChaCha8Rng,
) -> Option<(Config, Head)> {
    let support = scene.surface(support)?;
    (0..ATTEMPTS).find_map(|_| {
        let bearing = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let d = rng.random_range(0.5..1.5);
        let (x, y) = (target[0] + d * bearing.cos(), target[1] + d * bearing.sin());
        let q = Config::new(x, y, (target[1] - y).atan2(target[0] - x));
        if scene.base_collides(model, &q, held) {
            return None;
        }
        let cam = geom::Camera::looking_at(model.camera_position(&q), target);
        scene.scene.visible(&cam, target, &[support]).then_some((
            q,
            Head {
                pan: world::robot::wrap(cam.pan - q.theta),
                tilt: cam.tilt,
            },
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use world::{Household, Layout};

    fn house() -> Household {
        Household::sample(Layout::parse("4/8").unwrap(), 3).unwrap()
    }

    #[test]
    fn placements_are_free_and_on_top() {
        let h = house();
        let scene = HouseScene::new(&h);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let s = &h.rooms[1].surfaces[0];
        for _ in 0..20 {
            let p = placement(&scene, &s.name, &mut rng).unwrap();
            let (lo, hi) = scene.scene.bounds(scene.surface(&s.name).unwrap());
            assert!(p[0] > lo[0] && p[0] < hi[0] && p[1] > lo[1] && p[1] < hi[1]);
            assert!((p[2] - (hi[2] + OBJECT_SIZE / 2.0)).abs() < 1e-3);
            assert!(!scene.scene.collides_box(
                p,
                [OBJECT_SIZE; 3],
                &[scene.surface(&s.name).unwrap()]
            ));
        }
    }

    #[test]
    fn reach_and_view_configurations_do_what_they_certify() {
        let h = house();
        let scene = HouseScene::new(&h);
        let model = RobotModel::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let s = &h.rooms[0].surfaces[0];
        // A free spot (an object's own centre would be hidden by the object).
        let target = placement(&scene, &s.name, &mut rng).unwrap();
        let q = reach_config(&scene, &model, target, None, &mut rng).unwrap();
        assert!(model.reaches(&q, target));
        assert!(!scene.base_collides(&model, &q, None));
        let (v, head) =
            inverse_visibility(&scene, &model, target, &s.name, None, &mut rng).unwrap();
        let d = (v.x - target[0]).hypot(v.y - target[1]);
        assert!((0.5..1.5).contains(&d));
        let mut cam = geom::Camera::looking_at(model.camera_position(&v), target);
        cam.pan = world::robot::wrap(v.theta + head.pan);
        cam.tilt = head.tilt;
        assert!(scene
            .scene
            .visible(&cam, target, &[scene.surface(&s.name).unwrap()]));
        let path = base_motion(
            &scene,
            &model,
            &MotionParams::default(),
            None,
            h.start_config(),
            v,
            0,
        )
        .unwrap();
        assert_eq!(path.configs.last(), Some(&v));
    }
}
