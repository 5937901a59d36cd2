//! Scripted households. [`appendix_k`] is the real-world experiment of the CoCo-TAMP
//! paper's appendix K: a living room with a coffee table and a bench, a kitchen with a table;
//! the apple on the kitchen table hidden behind a cracker box and a cereal box from
//! one side, a banana beside it in plain view, a screwdriver on the bench; the
//! goal is the apple on the coffee table.

use crate::household::{Aabb, Household, Layout, PlacedObject, Surface, OBJECT_SIZE};

/// The names of the scripted households.
pub const SCENARIOS: [&str; 1] = ["appendix-k"];

/// A scripted household by name.
pub fn by_name(name: &str) -> Option<Household> {
    match name {
        "appendix-k" => Some(appendix_k()),
        _ => None,
    }
}

/// An object of `size` standing on `top` at (x, y).
fn standing(name: &str, x: f64, y: f64, top: f64, size: [f64; 3]) -> PlacedObject {
    PlacedObject {
        name: name.into(),
        pose: Aabb {
            center: [x, y, top + size[2] / 2.0 + 1e-6],
            size,
        },
    }
}

/// The household of the CoCo-TAMP paper's appendix K (walls and surface places as a generated
/// two-room house).
pub fn appendix_k() -> Household {
    let mut h = Household::sample(Layout::parse("2/4").expect("a layout"), 0)
        .expect("two-room houses generate");
    // Furniture of a real apartment: about a metre long, so one look sees most of it.
    let rename = |s: &mut Surface, room: &str, kind: &str| {
        s.kind = kind.into();
        s.name = format!("{room}/{kind}");
        s.occluders.clear();
        s.objects.clear();
        let long = usize::from(s.body.size[1] > s.body.size[0]);
        s.body.size[long] = 1.2;
    };
    h.rooms[0].name = "living_room".into();
    h.rooms[1].name = "kitchen".into();
    rename(&mut h.rooms[0].surfaces[0], "living_room", "coffee_table");
    rename(&mut h.rooms[0].surfaces[1], "living_room", "bench");
    h.rooms[1].surfaces.truncate(1);
    rename(&mut h.rooms[1].surfaces[0], "kitchen", "table");
    let cube = [OBJECT_SIZE; 3];
    let bench = h.rooms[0].surfaces[1].body;
    let top = |b: &Aabb| b.center[2] + b.size[2] / 2.0;
    h.rooms[0].surfaces[1].objects.push(standing(
        "screwdriver",
        bench.center[0],
        bench.center[1],
        top(&bench),
        [0.2, 0.04, 0.04],
    ));
    let table = h.rooms[1].surfaces[0].body;
    let (cx, cy, t) = (table.center[0], table.center[1], top(&table));
    let (x, y) = (cx + 0.35, cy);
    let objects = &mut h.rooms[1].surfaces[0].objects;
    objects.push(standing("apple", x, y, t, cube));
    // The boxes stand side by side on the apple's −y side: it is hidden from there.
    objects.push(standing(
        "cracker_box",
        x - 0.085,
        y - 0.13,
        t,
        [0.18, 0.07, 0.3],
    ));
    objects.push(standing(
        "cereal_box",
        x + 0.085,
        y - 0.13,
        t,
        [0.18, 0.07, 0.32],
    ));
    objects.push(standing("banana", x - 0.5, y + 0.1, t, [0.18, 0.05, 0.04]));
    h.target = "apple".into();
    h.goal_surface = "living_room/coffee_table".into();
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HouseScene;

    #[test]
    fn the_apple_is_hidden_behind_the_boxes_and_seen_from_elsewhere() {
        let h = appendix_k();
        assert_eq!(h.surface_of("apple").unwrap().name, "kitchen/table");
        assert_eq!(h.surface_of("banana").unwrap().name, "kitchen/table");
        let scene = HouseScene::new(&h);
        let apple = h.surface_of("apple").unwrap().objects[0].pose.center;
        let support = scene.surface("kitchen/table");
        let look = |from: [f64; 3]| {
            let cam = geom::Camera::looking_at(from, apple);
            scene.sees_object(&cam, "apple", support)
        };
        assert!(
            !look([apple[0], apple[1] - 1.0, 1.35]),
            "hidden behind the boxes"
        );
        assert!(
            look([apple[0], apple[1] + 1.0, 1.35]),
            "seen from the other side"
        );
        assert!(
            look([apple[0] + 1.0, apple[1], 1.35]),
            "seen along the table"
        );
    }
}
