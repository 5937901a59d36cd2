//! What the episode viewer shows of a record: the household it was played in,
//! regenerated from the record's parameters, and the record's steps, track and
//! beliefs, as one JSON value the viewer's page reads.

use crate::{Error, Record};
use serde_json::{json, Value};
use world::{Architecture, Household, Housekeep};

/// The household a record was played in.
fn household(record: &Record) -> Result<Household, Error> {
    if let Some(name) = &record.scenario {
        return world::scenario::by_name(name)
            .ok_or_else(|| Error::Config(format!("unknown scenario {name}")));
    }
    Household::generate(&Housekeep::embedded(), &record.household)
        .map_err(|e| Error::Household(e.to_string()))
}

/// What the episode viewer (`cocotamp view`) needs of one record, as JSON: its
/// household regenerated (rooms, walls, surfaces with their objects, the extent and
/// an index of surfaces), label and summary, steps, track, initial belief and start.
pub fn replay_view(record: &Record) -> Result<Value, Error> {
    let h = household(record)?;
    let result = &record.result;
    let mut index = serde_json::Map::new();
    for (ri, r) in h.rooms.iter().enumerate() {
        for (si, s) in r.surfaces.iter().enumerate() {
            index.insert(s.name.clone(), json!([ri, si]));
        }
    }
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for r in &h.rooms {
        for k in 0..2 {
            lo[k] = lo[k].min(r.center[k] - r.size[k] / 2.0);
            hi[k] = hi[k].max(r.center[k] + r.size[k] / 2.0);
        }
    }
    let walls: Vec<Value> = Architecture::of(&h)
        .walls
        .iter()
        .map(|w| json!({"center": w.center, "size": w.size}))
        .collect();
    let start = h.start_config();
    let method = &record.method.name;
    let label = match &record.scenario {
        Some(s) => format!("{method}: scenario {s}"),
        None => format!("{method}: {} seed {}", h.params.layout, h.params.seed),
    };
    let summary = format!(
        "{}: {} detects, {} replans, planning {:.2} s, execution {:.0} s",
        if result.success { "success" } else { "failure" },
        result.detects,
        result.replans,
        result.planning_time,
        result.execution_time,
    );
    Ok(json!({
        "label": label,
        "summary": summary,
        "target": h.target,
        "goal_surface": h.goal_surface,
        "house": {
            "rooms": serde_json::to_value(&h.rooms).map_err(|e| Error::Household(e.to_string()))?,
            "walls": walls,
            "extent": [lo[0], lo[1], hi[0], hi[1]],
            "index": index,
        },
        "steps": result.steps,
        "track": result.track,
        "initial_belief": result.initial_belief,
        "start": [start.x, start.y, start.theta],
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse_method, play, BackendSpec, Request};

    #[test]
    fn a_played_record_gives_the_viewer_its_household_and_steps() {
        let r = Request {
            setup: agent::Setup::Realistic,
            layout: world::Layout::parse("2/4").unwrap(),
            seed: 1,
            episode_seed: 1,
            method: parse_method("baseline").unwrap(),
            max_replans: None,
            overrides: Default::default(),
            backend: BackendSpec::default(),
        };
        let line = play(&r).unwrap();
        let record = Record::parse(&line.to_string()).unwrap();
        let v = replay_view(&record).unwrap();
        assert_eq!(v["house"]["rooms"].as_array().unwrap().len(), 2);
        assert_eq!(v["house"]["index"].as_object().unwrap().len(), 4);
        assert_eq!(v["steps"], line["result"]["steps"]);
        assert_eq!(v["target"], line["target"]);
        assert!(v["summary"].as_str().unwrap().starts_with("success"));
        let e = v["house"]["extent"].as_array().unwrap();
        assert!(e[2].as_f64() > e[0].as_f64());
    }
}
