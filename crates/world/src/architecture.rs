//! Walls and doorways. Every room is enclosed by walls; two rooms that share a side on
//! the grid share one wall with a doorway, so the robot can drive from any room to any
//! other (the grid is connected) but only through doorways. Doorways are off-centre
//! so that no straight line crosses the house: between rooms side by side they are
//! 5 m from the room's centre line, alternately toward +y and −y along the row;
//! between the two rows, 2.6 m toward +x, beyond the ends of the surfaces.

use crate::household::{Aabb, Household, Room};

/// Wall thickness, metres.
pub const WALL_THICKNESS: f64 = 0.1;
/// Wall height, metres (above the head camera, so rooms hide each other).
pub const WALL_HEIGHT: f64 = 2.2;
/// Doorway width, metres.
pub const DOORWAY_WIDTH: f64 = 1.2;
/// Offset of a doorway between rooms side by side from the rooms' centre line.
const SIDE_DOOR_OFFSET: f64 = 5.0;
/// Offset of a doorway between the rows from the rooms' centre line.
const ROW_DOOR_OFFSET: f64 = 2.6;

/// A gap in the wall between two rooms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Doorway {
    /// Indices of the two rooms it joins.
    pub rooms: (usize, usize),
    /// Centre of the gap on the floor.
    pub center: [f64; 2],
    /// Whether the wall runs along x (the doorway is crossed along y).
    pub along_x: bool,
}

/// The walls (as boxes) and doorways of a household.
#[derive(Clone, Debug, PartialEq)]
pub struct Architecture {
    /// Wall pieces.
    pub walls: Vec<Aabb>,
    /// Doorways.
    pub doorways: Vec<Doorway>,
}

const EPS: f64 = 1e-6;

impl Architecture {
    /// Walls and doorways of `h`'s rooms (none in the paper geometry).
    pub fn of(h: &Household) -> Architecture {
        let mut arch = Architecture {
            walls: Vec::new(),
            doorways: Vec::new(),
        };
        if h.params.geometry == crate::household::Geometry::Paper {
            return arch;
        }
        for (i, room) in h.rooms.iter().enumerate() {
            for side in Side::ALL {
                match neighbour(&h.rooms, i, side) {
                    Some(j) if j < i => {}
                    Some(j) => arch.add_shared(room, side, (i, j)),
                    None => arch.walls.push(solid(room, side)),
                }
            }
        }
        arch
    }

    /// The room whose floor contains `xy`, if any.
    pub fn room_at(h: &Household, xy: [f64; 2]) -> Option<usize> {
        h.rooms.iter().position(|r| {
            (xy[0] - r.center[0]).abs() <= r.size[0] / 2.0
                && (xy[1] - r.center[1]).abs() <= r.size[1] / 2.0
        })
    }

    fn add_shared(&mut self, room: &Room, side: Side, rooms: (usize, usize)) {
        let (a, b, fixed, along_x) = side.segment(room);
        let offset = if along_x {
            ROW_DOOR_OFFSET
        } else if rooms.0.is_multiple_of(2) {
            SIDE_DOOR_OFFSET
        } else {
            -SIDE_DOOR_OFFSET
        };
        let mid = (a + b) / 2.0 + offset;
        let (g0, g1) = (mid - DOORWAY_WIDTH / 2.0, mid + DOORWAY_WIDTH / 2.0);
        self.walls.push(piece(a, g0, fixed, along_x));
        self.walls.push(piece(g1, b, fixed, along_x));
        let center = if along_x { [mid, fixed] } else { [fixed, mid] };
        self.doorways.push(Doorway {
            rooms,
            center,
            along_x,
        });
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    West,
    East,
    South,
    North,
}

impl Side {
    const ALL: [Side; 4] = [Side::West, Side::East, Side::South, Side::North];

    /// The side as (start, end, fixed coordinate, runs along x).
    fn segment(self, r: &Room) -> (f64, f64, f64, bool) {
        let (hx, hy) = (r.size[0] / 2.0, r.size[1] / 2.0);
        let [cx, cy] = r.center;
        match self {
            Side::West => (cy - hy, cy + hy, cx - hx, false),
            Side::East => (cy - hy, cy + hy, cx + hx, false),
            Side::South => (cx - hx, cx + hx, cy - hy, true),
            Side::North => (cx - hx, cx + hx, cy + hy, true),
        }
    }
}

fn neighbour(rooms: &[Room], i: usize, side: Side) -> Option<usize> {
    let r = &rooms[i];
    let (dx, dy) = match side {
        Side::West => (-r.size[0], 0.0),
        Side::East => (r.size[0], 0.0),
        Side::South => (0.0, -r.size[1]),
        Side::North => (0.0, r.size[1]),
    };
    rooms.iter().position(|o| {
        (o.center[0] - r.center[0] - dx).abs() < EPS && (o.center[1] - r.center[1] - dy).abs() < EPS
    })
}

fn solid(room: &Room, side: Side) -> Aabb {
    let (a, b, fixed, along_x) = side.segment(room);
    piece(a, b, fixed, along_x)
}

/// A wall piece from `a` to `b` along one axis at `fixed` on the other; pieces overlap
/// by half a thickness at the corners so the enclosure has no cracks.
fn piece(a: f64, b: f64, fixed: f64, along_x: bool) -> Aabb {
    let len = b - a + WALL_THICKNESS;
    let mid = (a + b) / 2.0;
    let (center, size) = if along_x {
        ([mid, fixed], [len, WALL_THICKNESS])
    } else {
        ([fixed, mid], [WALL_THICKNESS, len])
    };
    Aabb {
        center: [center[0], center[1], WALL_HEIGHT / 2.0],
        size: [size[0], size[1], WALL_HEIGHT],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Layout;

    fn house(layout: &str) -> Household {
        Household::sample(Layout::parse(layout).unwrap(), 0).unwrap()
    }

    #[test]
    fn grid_neighbours_share_one_doorway() {
        let a = Architecture::of(&house("8/16"));
        // 4 × 2 grid: 3 + 3 horizontal and 4 vertical adjacencies.
        assert_eq!(a.doorways.len(), 10);
        // 8 rooms × 4 sides − 10 shared sides (each emitted once, as 2 pieces).
        assert_eq!(a.walls.len(), 32 - 2 * 10 + 2 * 10);
        let d = a.doorways.iter().find(|d| d.rooms == (0, 4)).unwrap();
        assert_eq!(d.center, [-11.25 + 2.6, 0.0]);
        assert!(d.along_x);
        let d = a.doorways.iter().find(|d| d.rooms == (1, 2)).unwrap();
        assert_eq!(d.center, [0.0, -6.0 - 5.0]);
        assert!(!d.along_x);
        let a6 = Architecture::of(&house("6/12"));
        assert_eq!(a6.doorways.len(), 3 + 1 + 2);
    }

    #[test]
    fn doorways_are_gaps_in_walls() {
        let h = house("4/8");
        let a = Architecture::of(&h);
        let inside = |w: &Aabb, p: [f64; 2]| {
            (p[0] - w.center[0]).abs() <= w.size[0] / 2.0
                && (p[1] - w.center[1]).abs() <= w.size[1] / 2.0
        };
        for d in &a.doorways {
            assert!(a.walls.iter().all(|w| !inside(w, d.center)));
            for sign in [-1.0, 1.0] {
                let off = if d.along_x {
                    [d.center[0] + sign * 0.75 * DOORWAY_WIDTH, d.center[1]]
                } else {
                    [d.center[0], d.center[1] + sign * 0.75 * DOORWAY_WIDTH]
                };
                assert!(a.walls.iter().any(|w| inside(w, off)), "{off:?}");
            }
        }
        assert_eq!(Architecture::room_at(&h, [-11.0, -6.0]), Some(0));
        assert_eq!(Architecture::room_at(&h, [100.0, 0.0]), None);
    }
}
