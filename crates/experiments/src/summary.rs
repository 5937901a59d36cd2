//! What a study's bookkeeping and its report read of an episode record, typed: the
//! job and the outcome's numbers. The full record is the application's (it knows the
//! robot and the models); these fields are the part every record has shared since
//! the first study, so a record of any age reads here, and a field of the wrong type
//! is an error rather than a silent gap in a table.

use crate::Job;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The study's view of one episode record.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The job it belongs to (absent in records not written by a study).
    #[serde(default)]
    pub job: Option<Job>,
    /// The outcome.
    #[serde(default)]
    pub result: Outcome,
    /// A prior's score read back from a report's `episodes.csv`, where it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_score: Option<PriorScore>,
}

/// An episode's outcome, as far as studies and reports need it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Whether the target reached its goal surface.
    #[serde(default)]
    pub success: bool,
    /// Replans (one per detect).
    #[serde(default)]
    pub replans: Option<f64>,
    /// Seconds of planning, summed over the replans.
    #[serde(default)]
    pub planning_time: Option<f64>,
    /// Seconds of simulated execution.
    #[serde(default)]
    pub execution_time: Option<f64>,
    /// Metres driven (records since session 18).
    #[serde(default)]
    pub base_distance: Option<f64>,
    /// The belief the episode started from (records since session 11).
    #[serde(default)]
    pub initial_belief: Option<InitialBelief>,
}

/// An initial belief: room weights and, per room, its surfaces' weights.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InitialBelief {
    /// bel(room).
    pub rooms: Vec<f64>,
    /// bel(surface | room), per room.
    pub surfaces: Vec<Vec<f64>>,
}

/// What an episode's initial belief said about where its target really was (a
/// report's `episodes.csv` keeps it, so a report of a report reads it back).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PriorScore {
    /// Belief in the target's room.
    pub room: f64,
    /// Belief in its surface, given the room.
    pub surface: f64,
    /// Rank of its surface among all surfaces by bel(room) · bel(surface | room), ties
    /// sharing the mean of their ranks (a uniform belief ranks it (N + 1) / 2).
    pub rank: f64,
    /// Surfaces in the house.
    pub surfaces: usize,
}

impl Summary {
    /// Reads the study's fields of a record; other fields are ignored.
    pub fn of(record: &Value) -> Result<Summary, serde_json::Error> {
        Summary::deserialize(record)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_record_reads_its_numbers_and_ignores_the_rest() {
        let r = json!({
            "job": {"layout": "4/8", "problem": 3, "method": "mcqa"},
            "episode": {"seed": 3},
            "result": {"success": true, "replans": 7, "planning_time": 0.5,
                       "execution_time": 90.0, "detects": 7,
                       "initial_belief": {"rooms": [0.5, 0.5], "surfaces": [[1.0], [0.2, 0.8]]}},
        });
        let s = Summary::of(&r).unwrap();
        assert_eq!(s.job.unwrap().problem, 3);
        assert!(s.result.success);
        assert_eq!(s.result.replans, Some(7.0));
        assert_eq!(s.result.base_distance, None);
        assert_eq!(s.result.initial_belief.unwrap().surfaces[1], vec![0.2, 0.8]);
    }

    #[test]
    fn a_field_of_the_wrong_type_is_an_error() {
        let bad = json!({"result": {"success": true, "replans": "seven"}});
        let e = Summary::of(&bad).unwrap_err().to_string();
        assert!(e.contains("invalid type"), "{e}");
        assert!(!Summary::of(&json!({})).unwrap().result.success);
    }
}
