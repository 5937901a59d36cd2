//! Households generated from the Housekeep data (the CoCo-TAMP paper's appendix I).
//!
//! A layout names R rooms and S surfaces per room. Generation from (layout, seed) picks
//! R distinct room types, S distinct receptacle types per room (each with objects that
//! may be placed on it), then `objects_per_surface` objects per surface sampled from
//! p(object | room, receptacle) — or uniformly from all object types in the
//! *randomized* mode of the CoCo-TAMP paper's figure 10. Object types are distinct within a
//! household, so the target is unambiguous. The target is one placed object and the
//! goal a different surface, both uniform. The geometry follows the authors' scenes:
//! 7.5 m × 12 m rooms on a 4 × 2 grid, surfaces 2.8 m × 0.7 m × 0.7 m at y offsets
//! ±1.25 m and ±3.75 m from the room's centre, two 0.07 m occluders standing near each
//! surface's ends, 7 cm objects in up to 8 slots per surface.

use crate::housekeep::{Housekeep, PlacementValues};
use rand::seq::{IndexedRandom, SliceRandom};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Rooms and surfaces per room.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    /// Number of rooms (at most 8, the grid).
    pub rooms: usize,
    /// Surfaces per room (at most 4).
    pub surfaces_per_room: usize,
}

impl Layout {
    /// The paper's six layouts, as rooms / total surfaces.
    pub const PAPER: [Layout; 6] = [
        Layout {
            rooms: 4,
            surfaces_per_room: 2,
        },
        Layout {
            rooms: 4,
            surfaces_per_room: 4,
        },
        Layout {
            rooms: 6,
            surfaces_per_room: 2,
        },
        Layout {
            rooms: 6,
            surfaces_per_room: 4,
        },
        Layout {
            rooms: 8,
            surfaces_per_room: 2,
        },
        Layout {
            rooms: 8,
            surfaces_per_room: 4,
        },
    ];

    /// Parses `R/T` (rooms / total surfaces, as the paper names layouts: `6/12`).
    pub fn parse(s: &str) -> Result<Layout, String> {
        let (r, t) = s
            .split_once('/')
            .ok_or_else(|| format!("layout `{s}`: expected ROOMS/SURFACES such as 6/12"))?;
        let r: usize = r
            .trim()
            .parse()
            .map_err(|_| format!("layout `{s}`: rooms must be a number"))?;
        let t: usize = t
            .trim()
            .parse()
            .map_err(|_| format!("layout `{s}`: surfaces must be a number"))?;
        if r == 0 || r > GRID.len() {
            return Err(format!(
                "layout `{s}`: 1 to {} rooms fit the grid",
                GRID.len()
            ));
        }
        if !t.is_multiple_of(r) || t / r == 0 || t / r > OFFSETS.len() {
            return Err(format!(
                "layout `{s}`: the surfaces must be 1 to {} per room, the same in every room",
                OFFSETS.len()
            ));
        }
        Ok(Layout {
            rooms: r,
            surfaces_per_room: t / r,
        })
    }
}

impl std::fmt::Display for Layout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.rooms, self.rooms * self.surfaces_per_room)
    }
}

/// How objects are placed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Placement {
    /// From the Housekeep placement probabilities.
    #[default]
    Commonsense,
    /// Uniformly at random over all object types (the CoCo-TAMP paper's figure 10).
    Randomized,
}

/// Where rooms, surfaces, occluders, objects and the robot's start are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Geometry {
    /// Rooms filled row by row on the 4 × 2 grid, each enclosed by walls with
    /// doorways ([`crate::Architecture`]); the robot starts in the first room.
    #[default]
    Realistic,
    /// The authors' scenes: rooms filled column by column (a product of x and y
    /// centres), no walls, the robot starting at the origin (the corner the middle
    /// rooms share), surfaces at y offsets −1.25, +1.25, +3.75, −3.75 m in that
    /// order, occluders 0.47 m either side of a surface's centre, objects in fixed
    /// slots filled in order.
    Paper,
}

impl Geometry {
    /// Whether this is the default geometry.
    pub fn is_realistic(&self) -> bool {
        *self == Geometry::Realistic
    }
}

/// Generation parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationParams {
    /// Rooms and surfaces.
    pub layout: Layout,
    /// Objects per surface (2 in the authors' code).
    pub objects_per_surface: usize,
    /// Placement mode.
    pub placement: Placement,
    /// Seed.
    pub seed: u64,
    /// How annotator scores become placement values (absent in files: min-max).
    #[serde(default, skip_serializing_if = "PlacementValues::is_min_max")]
    pub values: PlacementValues,
    /// Whether an object type may be placed more than once (instances are then
    /// named `<type>_<k>`; absent in files: no).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub duplicates: bool,
    /// The scene's geometry (absent in files: realistic).
    #[serde(default, skip_serializing_if = "Geometry::is_realistic")]
    pub geometry: Geometry,
}

impl GenerationParams {
    /// The authors' defaults for `layout` and `seed`: commonsense placement, two
    /// objects per surface.
    pub fn new(layout: Layout, seed: u64) -> Self {
        GenerationParams {
            layout,
            objects_per_surface: 2,
            placement: Placement::Commonsense,
            seed,
            values: PlacementValues::MinMax,
            duplicates: false,
            geometry: Geometry::Realistic,
        }
    }
}

/// The object type of an instance name: `apple_2` → `apple` (Housekeep's type
/// names never end in `_<digits>`).
pub fn class_of(name: &str) -> &str {
    match name.rsplit_once('_') {
        Some((class, k)) if !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()) => class,
        _ => name,
    }
}

/// Room centres on the 4 × 2 grid, filled row by row.
const GRID: [(f64, f64); 8] = [
    (-11.25, -6.0),
    (-3.75, -6.0),
    (3.75, -6.0),
    (11.25, -6.0),
    (-11.25, 6.0),
    (-3.75, 6.0),
    (3.75, 6.0),
    (11.25, 6.0),
];
/// Room centres of the authors' scenes: x ∈ {−11.25, −3.75, 3.75, 11.25} by
/// y ∈ {−6, 6}, filled column by column.
const PAPER_GRID: [(f64, f64); 8] = [
    (-11.25, -6.0),
    (-11.25, 6.0),
    (-3.75, -6.0),
    (-3.75, 6.0),
    (3.75, -6.0),
    (3.75, 6.0),
    (11.25, -6.0),
    (11.25, 6.0),
];
/// Surface y offsets from the room centre.
const OFFSETS: [f64; 4] = [-3.75, 3.75, -1.25, 1.25];
/// Surface y offsets of the authors' scenes, in order.
const PAPER_OFFSETS: [f64; 4] = [-1.25, 1.25, 3.75, -3.75];
/// Object slots of the authors' scenes (x, y from the surface's centre), in order.
const PAPER_SLOTS: [(f64, f64); SLOTS] = [
    (0.17, 0.17),
    (0.17, -0.17),
    (-0.17, 0.17),
    (-0.17, -0.17),
    (0.78, 0.17),
    (0.78, -0.17),
    (-0.78, 0.17),
    (-0.78, -0.17),
];
/// Distance of the authors' occluders from the surface's centre (2/3 of its depth).
const PAPER_OCCLUDER_DX: f64 = 2.0 * 0.7 / 3.0;
/// Room size (x, y), metres.
pub const ROOM_SIZE: (f64, f64) = (7.5, 12.0);
/// Surface size (x, y, height), metres.
pub const SURFACE_SIZE: (f64, f64, f64) = (2.8, 0.7, 0.7);
/// Occluder size (x, y, height), metres.
pub const OCCLUDER_SIZE: (f64, f64, f64) = (0.07, 0.7, 0.7);
/// Object edge, metres.
pub const OBJECT_SIZE: f64 = 0.07;
/// Placement slots per surface.
pub const SLOTS: usize = 8;

/// An axis-aligned box: centre and full extents.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Centre (x, y, z).
    pub center: [f64; 3],
    /// Full size (x, y, z).
    pub size: [f64; 3],
}

/// A placed object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedObject {
    /// Object type (also its name: types are distinct in a household).
    pub name: String,
    /// Its box.
    pub pose: Aabb,
}

/// A surface with its occluders and objects.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    /// Unique name, `<room>/<receptacle>`.
    pub name: String,
    /// Receptacle type.
    pub kind: String,
    /// The surface's box.
    pub body: Aabb,
    /// Occluders standing on it.
    pub occluders: Vec<Aabb>,
    /// Objects on it.
    pub objects: Vec<PlacedObject>,
}

/// A room.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Room {
    /// Room type (also its name: types are distinct in a household).
    pub name: String,
    /// Floor centre (x, y).
    pub center: [f64; 2],
    /// Floor size (x, y).
    pub size: [f64; 2],
    /// Surfaces.
    pub surfaces: Vec<Surface>,
}

/// A household: what the robot searches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Household {
    /// Schema version of this file format.
    pub schema: u32,
    /// How it was generated.
    pub params: GenerationParams,
    /// Rooms.
    pub rooms: Vec<Room>,
    /// The object to fetch.
    pub target: String,
    /// The surface to put it on (`<room>/<receptacle>`).
    pub goal_surface: String,
}

/// Why a household could not be generated.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cannot generate a {layout} household: {reason}")]
pub struct GenerationError {
    /// The layout asked for.
    pub layout: String,
    /// Why.
    pub reason: String,
}

impl Household {
    /// Generates a household from the shipped Housekeep data with the authors'
    /// defaults ([`GenerationParams::new`]).
    pub fn sample(layout: Layout, seed: u64) -> Result<Household, GenerationError> {
        Household::generate(&Housekeep::embedded(), &GenerationParams::new(layout, seed))
    }

    /// Generates a household.
    pub fn generate(
        data: &Housekeep,
        params: &GenerationParams,
    ) -> Result<Household, GenerationError> {
        let err = |reason: String| GenerationError {
            layout: params.layout.to_string(),
            reason,
        };
        let data = if data.values() == params.values {
            Cow::Borrowed(data)
        } else {
            Cow::Owned(data.clone().with_values(params.values))
        };
        let data = data.as_ref();
        let paper = params.geometry == Geometry::Paper;
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let room_types = choose_room_types(data, params, &mut rng).map_err(err)?;
        let all = match params.placement {
            Placement::Commonsense => Vec::new(),
            Placement::Randomized => data.objects(),
        };
        let mut used: Vec<String> = Vec::new();
        let mut rooms = Vec::new();
        for (ri, &room) in room_types.iter().enumerate() {
            let recs: Vec<&str> = stocked(data, room).collect();
            let chosen: Vec<&str> = recs
                .choose_multiple(&mut rng, params.layout.surfaces_per_room)
                .copied()
                .collect();
            let center = if paper { PAPER_GRID[ri] } else { GRID[ri] };
            let surfaces = chosen
                .iter()
                .enumerate()
                .map(|(si, &rec)| {
                    let dy = if paper {
                        PAPER_OFFSETS[si]
                    } else {
                        OFFSETS[si]
                    };
                    let body = Aabb {
                        center: [center.0, center.1 + dy, SURFACE_SIZE.2 / 2.0],
                        size: [SURFACE_SIZE.0, SURFACE_SIZE.1, SURFACE_SIZE.2],
                    };
                    let names = fill(data, params, &all, room, rec, &mut used, &mut rng);
                    let (occluders, objects) = if paper {
                        (paper_occluders(&body), paper_place(&body, names))
                    } else {
                        (occluders(&body), place(&body, names, &mut rng))
                    };
                    Surface {
                        name: format!("{room}/{rec}"),
                        kind: rec.to_string(),
                        occluders,
                        objects,
                        body,
                    }
                })
                .collect();
            rooms.push(Room {
                name: room.to_string(),
                center: [center.0, center.1],
                size: [ROOM_SIZE.0, ROOM_SIZE.1],
                surfaces,
            });
        }
        if params.duplicates {
            name_instances(&mut rooms);
        }
        let (target, goal) = choose_target_and_goal(&rooms, &mut rng).map_err(err)?;
        Ok(Household {
            schema: 1,
            params: params.clone(),
            target,
            goal_surface: goal,
            rooms,
        })
    }

    /// The household as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("households serialise")
    }

    /// Reads a household from JSON and checks it ([`crate::household_file::check`]).
    pub fn from_json(text: &str) -> Result<Household, crate::household_file::HouseholdFileError> {
        crate::household_file::read(text)
    }

    /// The floor the robot may drive on (min, max corners): the rooms' extent, or
    /// the whole 4 × 2 grid in the paper geometry (its start is the grid's centre,
    /// a corner of the rooms when there are four).
    pub fn floor(&self) -> ([f64; 2], [f64; 2]) {
        if self.params.geometry == Geometry::Paper {
            let (hx, hy) = (2.0 * ROOM_SIZE.0, ROOM_SIZE.1);
            return ([-hx, -hy], [hx, hy]);
        }
        let mut lo = [f64::MAX; 2];
        let mut hi = [f64::MIN; 2];
        for r in &self.rooms {
            for k in 0..2 {
                lo[k] = lo[k].min(r.center[k] - r.size[k] / 2.0);
                hi[k] = hi[k].max(r.center[k] + r.size[k] / 2.0);
            }
        }
        (lo, hi)
    }

    /// The surface called `name`.
    pub fn surface(&self, name: &str) -> Option<&Surface> {
        self.rooms
            .iter()
            .flat_map(|r| &r.surfaces)
            .find(|s| s.name == name)
    }

    /// Where the robot starts, facing +x: the centre of the first room (a free spot
    /// in every layout: the surfaces leave the room's centre line clear), or the
    /// origin in the paper geometry.
    pub fn start_config(&self) -> crate::robot::Config {
        if self.params.geometry == Geometry::Paper {
            return crate::robot::Config::new(0.0, 0.0, 0.0);
        }
        let c = self.rooms[0].center;
        crate::robot::Config::new(c[0], c[1], 0.0)
    }

    /// The target's object type.
    pub fn target_class(&self) -> &str {
        class_of(&self.target)
    }

    /// The surface an object is on.
    pub fn surface_of(&self, object: &str) -> Option<&Surface> {
        self.rooms
            .iter()
            .flat_map(|r| &r.surfaces)
            .find(|s| s.objects.iter().any(|o| o.name == object))
    }

    /// Where an object is: its room's index and its surface's index in that room (the
    /// order of the belief's rooms and surfaces).
    pub fn place_of(&self, object: &str) -> Option<(usize, usize)> {
        self.rooms.iter().enumerate().find_map(|(i, r)| {
            r.surfaces
                .iter()
                .position(|s| s.objects.iter().any(|o| o.name == object))
                .map(|j| (i, j))
        })
    }
}

/// The receptacles of `room` that Housekeep puts objects on.
fn stocked<'a>(data: &'a Housekeep, room: &'a str) -> impl Iterator<Item = &'a str> + 'a {
    data.receptacles(room)
        .filter(move |rec| !data.object_distribution(room, rec).is_empty())
}

/// The household's room types: a random choice among those with enough stocked
/// receptacles.
fn choose_room_types<'a>(
    data: &'a Housekeep,
    params: &GenerationParams,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<&'a str>, String> {
    let wanted = params.layout.surfaces_per_room;
    let candidates: Vec<&str> = data
        .rooms()
        .filter(|r| stocked(data, r).count() >= wanted)
        .collect();
    if candidates.len() < params.layout.rooms {
        return Err(format!(
            "only {} room types have {wanted} receptacles with objects",
            candidates.len()
        ));
    }
    Ok(candidates
        .choose_multiple(rng, params.layout.rooms)
        .copied()
        .collect())
}

/// The objects put on receptacle `rec` of `room`, none of them `used` before (they
/// are added to it): up to the surface's slots, by Housekeep's distribution there or
/// uniformly over `all` objects.
fn fill(
    data: &Housekeep,
    params: &GenerationParams,
    all: &[&str],
    room: &str,
    rec: &str,
    used: &mut Vec<String>,
    rng: &mut ChaCha8Rng,
) -> Vec<String> {
    let mut names = Vec::new();
    for _ in 0..params.objects_per_surface.min(SLOTS) {
        let pick = match params.placement {
            Placement::Commonsense => {
                let exclude: &[String] = if params.duplicates { &[] } else { used };
                sample_weighted(&data.object_distribution(room, rec), exclude, rng)
            }
            Placement::Randomized => all
                .iter()
                .filter(|o| params.duplicates || !used.iter().any(|u| u == *o))
                .copied()
                .collect::<Vec<_>>()
                .choose(rng)
                .map(|s| s.to_string()),
        };
        let Some(name) = pick else { break };
        used.push(name.clone());
        names.push(name);
    }
    names
}

/// The target, a random placed object, and the goal, a random surface other than
/// the target's.
fn choose_target_and_goal(
    rooms: &[Room],
    rng: &mut ChaCha8Rng,
) -> Result<(String, String), String> {
    let placed: Vec<(&str, &str)> = rooms
        .iter()
        .flat_map(|r| {
            r.surfaces.iter().flat_map(|s| {
                s.objects
                    .iter()
                    .map(move |o| (o.name.as_str(), s.name.as_str()))
            })
        })
        .collect();
    let &(target, home) = placed
        .choose(rng)
        .ok_or_else(|| "no object could be placed".to_string())?;
    let others: Vec<&str> = rooms
        .iter()
        .flat_map(|r| r.surfaces.iter().map(|s| s.name.as_str()))
        .filter(|s| *s != home)
        .collect();
    let goal = others
        .choose(rng)
        .ok_or_else(|| "a goal surface other than the target's is needed".to_string())?;
    Ok((target.to_string(), goal.to_string()))
}

/// Names every placed object `<type>_<k>`, k counting each type's instances from 1
/// in the order of rooms, surfaces and slots.
fn name_instances(rooms: &mut [Room]) {
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for o in rooms
        .iter_mut()
        .flat_map(|r| r.surfaces.iter_mut())
        .flat_map(|s| s.objects.iter_mut())
    {
        let k = counts.entry(o.name.clone()).or_default();
        *k += 1;
        o.name = format!("{}_{k}", o.name);
    }
}

/// Draws one object from a distribution, skipping those already used.
fn sample_weighted(dist: &[(&str, f64)], used: &[String], rng: &mut ChaCha8Rng) -> Option<String> {
    let free: Vec<(&str, f64)> = dist
        .iter()
        .filter(|(o, p)| *p > 0.0 && !used.iter().any(|u| u == o))
        .copied()
        .collect();
    let total: f64 = free.iter().map(|x| x.1).sum();
    if total <= 0.0 {
        return None;
    }
    let mut u = rng.random_range(0.0..total);
    for (o, p) in &free {
        if u < *p {
            return Some(o.to_string());
        }
        u -= p;
    }
    free.last().map(|x| x.0.to_string())
}

/// Two thin boxes standing near the surface's ends.
fn occluders(body: &Aabb) -> Vec<Aabb> {
    let top = body.center[2] + body.size[2] / 2.0;
    let dx = body.size[0] / 2.0 - 0.35;
    [-dx, dx]
        .iter()
        .map(|&d| Aabb {
            center: [
                body.center[0] + d,
                body.center[1],
                top + OCCLUDER_SIZE.2 / 2.0,
            ],
            size: [OCCLUDER_SIZE.0, OCCLUDER_SIZE.1, OCCLUDER_SIZE.2],
        })
        .collect()
}

/// The authors' two occluders, 0.47 m either side of the surface's centre.
fn paper_occluders(body: &Aabb) -> Vec<Aabb> {
    let top = body.center[2] + body.size[2] / 2.0;
    [-PAPER_OCCLUDER_DX, PAPER_OCCLUDER_DX]
        .iter()
        .map(|&d| Aabb {
            center: [
                body.center[0] + d,
                body.center[1],
                top + OCCLUDER_SIZE.2 / 2.0,
            ],
            size: [OCCLUDER_SIZE.0, OCCLUDER_SIZE.1, OCCLUDER_SIZE.2],
        })
        .collect()
}

/// Puts objects in the authors' slots, in order.
fn paper_place(body: &Aabb, names: Vec<String>) -> Vec<PlacedObject> {
    let top = body.center[2] + body.size[2] / 2.0;
    names
        .into_iter()
        .zip(PAPER_SLOTS)
        .map(|(name, (dx, dy))| PlacedObject {
            name,
            pose: Aabb {
                center: [
                    body.center[0] + dx,
                    body.center[1] + dy,
                    top + OBJECT_SIZE / 2.0,
                ],
                size: [OBJECT_SIZE; 3],
            },
        })
        .collect()
}

/// Puts objects in distinct slots along the surface.
fn place(body: &Aabb, names: Vec<String>, rng: &mut ChaCha8Rng) -> Vec<PlacedObject> {
    let mut slots: Vec<usize> = (0..SLOTS).collect();
    slots.shuffle(rng);
    let top = body.center[2] + body.size[2] / 2.0;
    let usable = body.size[0] - 0.2;
    names
        .into_iter()
        .zip(slots)
        .map(|(name, slot)| {
            let x = body.center[0] - usable / 2.0 + usable * (slot as f64 + 0.5) / SLOTS as f64;
            let y = body.center[1] + rng.random_range(-0.2..0.2);
            PlacedObject {
                name,
                pose: Aabb {
                    center: [x, y, top + OBJECT_SIZE / 2.0],
                    size: [OBJECT_SIZE; 3],
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(layout: &str, seed: u64, placement: Placement) -> GenerationParams {
        GenerationParams {
            placement,
            ..GenerationParams::new(Layout::parse(layout).unwrap(), seed)
        }
    }

    #[test]
    fn layouts_parse_as_the_paper_names_them() {
        assert_eq!(
            Layout::parse("6/12").unwrap(),
            Layout {
                rooms: 6,
                surfaces_per_room: 2
            }
        );
        assert_eq!(Layout::parse("8/32").unwrap().to_string(), "8/32");
        assert!(Layout::parse("9/18").is_err());
        assert!(Layout::parse("4/10").is_err());
        assert!(Layout::parse("six").is_err());
    }

    #[test]
    fn every_paper_layout_generates_with_distinct_types_and_a_valid_goal() {
        let data = Housekeep::embedded();
        for layout in Layout::PAPER {
            for seed in 0..5 {
                for placement in [Placement::Commonsense, Placement::Randomized] {
                    let h = Household::generate(
                        &data,
                        &GenerationParams {
                            placement,
                            ..GenerationParams::new(layout, seed)
                        },
                    )
                    .unwrap();
                    assert_eq!(h.rooms.len(), layout.rooms);
                    let mut rooms: Vec<&str> = h.rooms.iter().map(|r| r.name.as_str()).collect();
                    rooms.dedup();
                    assert_eq!(rooms.len(), layout.rooms);
                    let objects: Vec<&str> = h
                        .rooms
                        .iter()
                        .flat_map(|r| {
                            r.surfaces
                                .iter()
                                .flat_map(|s| s.objects.iter().map(|o| o.name.as_str()))
                        })
                        .collect();
                    let mut unique = objects.clone();
                    unique.sort_unstable();
                    unique.dedup();
                    assert_eq!(unique.len(), objects.len(), "object types are distinct");
                    assert!(h.surface_of(&h.target).is_some());
                    let (i, j) = h.place_of(&h.target).unwrap();
                    assert_eq!(
                        h.rooms[i].surfaces[j].name,
                        h.surface_of(&h.target).unwrap().name
                    );
                    assert_ne!(h.surface_of(&h.target).unwrap().name, h.goal_surface);
                    assert!(h.surface(&h.goal_surface).is_some());
                }
            }
        }
    }

    #[test]
    fn same_seed_same_household_and_json_round_trips() {
        let data = Housekeep::embedded();
        let a = Household::generate(&data, &params("6/12", 3, Placement::Commonsense)).unwrap();
        let b = Household::generate(&data, &params("6/12", 3, Placement::Commonsense)).unwrap();
        assert_eq!(a.to_json(), b.to_json());
        let c = Household::generate(&data, &params("6/12", 4, Placement::Commonsense)).unwrap();
        assert_ne!(a, c);
        assert_eq!(Household::from_json(&a.to_json()).unwrap(), a);
    }

    #[test]
    fn commonsense_placements_follow_the_placement_values() {
        let data = Housekeep::embedded();
        let (mut score_common, mut score_random) = (0.0, 0.0);
        for seed in 0..20 {
            for (placement, acc) in [
                (Placement::Commonsense, &mut score_common),
                (Placement::Randomized, &mut score_random),
            ] {
                let h = Household::generate(&data, &params("4/8", seed, placement)).unwrap();
                for r in &h.rooms {
                    for s in &r.surfaces {
                        for o in &s.objects {
                            *acc += data
                                .entry(&r.name, &s.kind, &o.name)
                                .map_or(0.0, |e| e.score as f64);
                        }
                    }
                }
            }
        }
        // Summed annotator scores of the placements: people agree with the commonsense
        // ones and disagree with random ones.
        assert!(
            score_common > 0.0 && score_random < score_common / 2.0,
            "{score_common} vs {score_random}"
        );
    }

    #[test]
    fn the_paper_geometry_places_rooms_surfaces_and_start_as_the_authors() {
        let data = Housekeep::embedded();
        let params = GenerationParams {
            geometry: Geometry::Paper,
            ..GenerationParams::new(Layout::parse("8/32").unwrap(), 2)
        };
        let h = Household::generate(&data, &params).unwrap();
        let centres: Vec<[f64; 2]> = h.rooms.iter().map(|r| r.center).collect();
        assert_eq!(centres[..3], [[-11.25, -6.0], [-11.25, 6.0], [-3.75, -6.0]]);
        let dy: Vec<f64> = h.rooms[0]
            .surfaces
            .iter()
            .map(|s| s.body.center[1] - h.rooms[0].center[1])
            .collect();
        assert_eq!(dy, [-1.25, 1.25, 3.75, -3.75]);
        let s = &h.rooms[0].surfaces[0];
        let dx: Vec<f64> = s
            .occluders
            .iter()
            .map(|o| o.center[0] - s.body.center[0])
            .collect();
        assert!((dx[1] - 0.7 * 2.0 / 3.0).abs() < 1e-12 && (dx[0] + dx[1]).abs() < 1e-12);
        let o = &s.objects[0].pose.center;
        assert!((o[0] - s.body.center[0] - 0.17).abs() < 1e-12);
        let q = h.start_config();
        assert_eq!((q.x, q.y), (0.0, 0.0));
        assert!(crate::Architecture::of(&h).walls.is_empty());
        // The JSON names the non-default parameters, and old files read as realistic.
        let json = h.to_json();
        assert!(json.contains("\"geometry\": \"paper\""));
        let old = Household::sample(Layout::parse("4/8").unwrap(), 1)
            .unwrap()
            .to_json();
        assert!(!old.contains("geometry") && !old.contains("values"));
    }

    #[test]
    fn duplicates_name_instances_by_type_and_positive_values_skip_disliked_objects() {
        let data = Housekeep::embedded();
        let mut twice = 0;
        for seed in 0..10 {
            let params = GenerationParams {
                duplicates: true,
                values: PlacementValues::Positive,
                ..GenerationParams::new(Layout::parse("8/32").unwrap(), seed)
            };
            let h = Household::generate(&data, &params).unwrap();
            let names: Vec<&str> = h
                .rooms
                .iter()
                .flat_map(|r| r.surfaces.iter().flat_map(|s| &s.objects))
                .map(|o| o.name.as_str())
                .collect();
            assert!(names.iter().all(|n| class_of(n) != *n), "{names:?}");
            twice += names.iter().filter(|n| n.ends_with("_2")).count();
            for r in &h.rooms {
                for s in &r.surfaces {
                    for o in &s.objects {
                        let e = data.entry(&r.name, &s.kind, class_of(&o.name)).unwrap();
                        assert!(e.score > 0, "{} on {}: {}", o.name, s.name, e.score);
                    }
                }
            }
            assert!(h.surface_of(&h.target).is_some());
            assert_eq!(h.target_class(), class_of(&h.target));
        }
        assert!(twice > 0, "some type is placed twice in ten houses");
        assert_eq!(class_of("apple_12"), "apple");
        assert_eq!(class_of("set-top_box"), "set-top_box");
        assert_eq!(class_of("box_"), "box_");
    }
}
