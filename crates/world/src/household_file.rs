//! Reading a household file: its JSON, then every value the world relies on
//! checked, so that a hand-edited or hostile file gets a clear error rather than a
//! panic, a hang or a huge allocation.

use crate::household::{Aabb, Household};

/// The schema version this code reads and writes.
pub const SCHEMA: u32 = 1;

/// The largest room side accepted, metres (the generator's rooms are 7.5 × 12).
pub const MAX_ROOM_SIDE: f64 = 100.0;

/// The most rooms, surfaces per room and objects per surface accepted.
pub const MAX_COUNT: usize = 64;

/// Why a household file was refused.
#[derive(Debug, thiserror::Error)]
pub enum HouseholdFileError {
    /// Not JSON of a household's shape.
    #[error("not a household file")]
    Json(#[from] serde_json::Error),
    /// JSON of the right shape with a value the world cannot use.
    #[error("invalid household: {0}")]
    Invalid(String),
}

/// Reads and checks a household file's text.
pub fn read(text: &str) -> Result<Household, HouseholdFileError> {
    let h: Household = serde_json::from_str(text)?;
    check(&h).map_err(HouseholdFileError::Invalid)?;
    Ok(h)
}

/// Checks what the world relies on: the schema, bounded counts, finite positive
/// sizes, rooms of bounded size, unique names, and a target and goal surface that
/// exist.
pub fn check(h: &Household) -> Result<(), String> {
    if h.schema != SCHEMA {
        return Err(format!(
            "schema {} (this version reads schema {SCHEMA})",
            h.schema
        ));
    }
    count("rooms", h.rooms.len())?;
    let mut names = std::collections::BTreeSet::new();
    for r in &h.rooms {
        let at = format!("room `{}`", r.name);
        finite(&at, "centre", &r.center)?;
        positive(&at, &r.size)?;
        if r.size.iter().any(|&s| s > MAX_ROOM_SIDE) {
            return Err(format!("{at}: a side over {MAX_ROOM_SIDE} m"));
        }
        count(&format!("{at}: surfaces"), r.surfaces.len())?;
        for s in &r.surfaces {
            let at = format!("surface `{}`", s.name);
            unique(&mut names, &s.name)?;
            aabb(&at, &s.body)?;
            if s.objects.len() > MAX_COUNT || s.occluders.len() > MAX_COUNT {
                return Err(format!("{at}: more than {MAX_COUNT} objects or occluders"));
            }
            for o in &s.occluders {
                aabb(&format!("{at}: an occluder"), o)?;
            }
            for o in &s.objects {
                unique(&mut names, &o.name)?;
                aabb(&format!("object `{}`", o.name), &o.pose)?;
            }
        }
    }
    let objects = h
        .rooms
        .iter()
        .flat_map(|r| &r.surfaces)
        .flat_map(|s| &s.objects);
    if !objects.clone().any(|o| o.name == h.target) {
        return Err(format!("the target `{}` is on no surface", h.target));
    }
    if !h
        .rooms
        .iter()
        .flat_map(|r| &r.surfaces)
        .any(|s| s.name == h.goal_surface)
    {
        return Err(format!(
            "the goal surface `{}` does not exist",
            h.goal_surface
        ));
    }
    Ok(())
}

fn count(what: &str, n: usize) -> Result<(), String> {
    match n {
        0 => Err(format!("{what}: none")),
        n if n > MAX_COUNT => Err(format!("{what}: {n}, more than {MAX_COUNT}")),
        _ => Ok(()),
    }
}

fn unique(names: &mut std::collections::BTreeSet<String>, name: &str) -> Result<(), String> {
    if names.insert(name.to_string()) {
        Ok(())
    } else {
        Err(format!("the name `{name}` is used twice"))
    }
}

fn finite(at: &str, what: &str, v: &[f64]) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite() && x.abs() <= 1e4) {
        Ok(())
    } else {
        Err(format!("{at}: the {what} is not finite or beyond 10 km"))
    }
}

fn positive(at: &str, size: &[f64]) -> Result<(), String> {
    finite(at, "size", size)?;
    if size.iter().all(|&s| s > 0.0) {
        Ok(())
    } else {
        Err(format!("{at}: a size that is not positive"))
    }
}

fn aabb(at: &str, b: &Aabb) -> Result<(), String> {
    finite(at, "centre", &b.center)?;
    positive(at, &b.size)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::household::Household;
    use crate::Layout;

    fn sample() -> Household {
        Household::sample(Layout::parse("2/4").unwrap(), 1).unwrap()
    }

    #[test]
    fn a_generated_household_reads_back() {
        let h = sample();
        assert_eq!(read(&h.to_json()).unwrap(), h);
    }

    #[test]
    fn hostile_values_are_refused_by_name() {
        type Edit = Box<dyn Fn(&mut Household)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|h| h.rooms.clear()), "rooms: none"),
            (
                Box::new(|h| h.rooms[0].size = [1e15, 1e15]),
                "not finite or beyond",
            ),
            (
                Box::new(|h| h.rooms[0].size = [1000.0, 1000.0]),
                "a side over 100",
            ),
            (Box::new(|h| h.rooms[0].size[0] = -1.0), "not positive"),
            (Box::new(|h| h.schema = 99), "schema 99"),
            (
                Box::new(|h| h.target = "nothing".into()),
                "target `nothing`",
            ),
            (
                Box::new(|h| h.goal_surface = "x/y".into()),
                "goal surface `x/y`",
            ),
            (Box::new(|h| h.rooms[0].surfaces.clear()), "surfaces: none"),
            (
                Box::new(|h| {
                    let s = h.rooms[0].surfaces[0].clone();
                    h.rooms[0].surfaces.push(s);
                }),
                "used twice",
            ),
        ];
        for (edit, why) in cases {
            let mut h = sample();
            edit(&mut h);
            let err = read(&h.to_json()).unwrap_err().to_string();
            assert!(err.contains(why), "{why}: {err}");
        }
        assert!(matches!(
            read("{\"rooms\": 3}"),
            Err(HouseholdFileError::Json(_))
        ));
    }
}
