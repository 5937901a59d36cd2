//! A study: which layouts, methods and problems, and the parameters every episode
//! shares; its expansion into jobs and deterministic shards.

use crate::{Error, Overrides};
use serde::{Deserialize, Serialize};

/// The paper's six layouts (rooms / surfaces).
pub const LAYOUTS: [&str; 6] = ["4/8", "4/16", "6/12", "6/24", "8/16", "8/32"];

/// The paper's six methods.
pub const METHODS: [&str; 6] = [
    "baseline",
    "co-model",
    "mcqa",
    "mcqa+co-model",
    "lgbu",
    "mcqa+lgbu",
];

/// A study. Every field reaches the results folder's `study.toml`; a folder's study
/// cannot change once episodes are recorded in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// A name for the tables.
    pub name: String,
    /// Layouts, as `ROOMS/SURFACES`.
    pub layouts: Vec<String>,
    /// Method names (the caller checks them).
    pub methods: Vec<String>,
    /// Problems (households) per layout.
    pub problems: u64,
    /// Households are seeds `seed`, `seed + 1`, … (default 0); every method sees the
    /// same ones.
    #[serde(default)]
    pub seed: u64,
    /// Added to a household's seed to make its episodes' seed (default 0: the same
    /// number), so that the same households can be rerun with other belief,
    /// sampler and detector draws.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub episode_seed: u64,
    /// Objects placed uniformly at random instead of by Housekeep (figure 10).
    #[serde(default)]
    pub randomized: bool,
    /// Replan cap per episode.
    #[serde(default = "default_replans")]
    pub max_replans: usize,
    /// The language model (a GGUF path, `server:URL[#model]`, or empty for the
    /// embedded default).
    #[serde(default)]
    pub llm: String,
    /// The co-location model's calibration: the sentence embedder and the cosine
    /// that maps to no co-location (absent: computed for the embedder when a method
    /// needs it, and written here).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colocation: Option<Colocation>,
    /// The setup (`realistic` or `paper`, the caller checks it): how households are
    /// generated and what episode parameters default to (absent: realistic).
    #[serde(default = "default_setup", skip_serializing_if = "is_realistic")]
    pub setup: String,
    /// Episode parameters changed from their defaults (`[episode]`, by the records'
    /// names, e.g. `[episode.belief] detect_cost_base = 10`).
    #[serde(default, skip_serializing_if = "Overrides::is_empty")]
    pub episode: Overrides,
}

/// The calibration of the co-location model for one sentence embedder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Colocation {
    /// The embedder's id.
    pub embedder: String,
    /// The cosine similarity that maps to co-location strength 0.
    pub offset: f64,
}

fn default_replans() -> usize {
    100
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

fn default_setup() -> String {
    "realistic".into()
}

fn is_realistic(s: &str) -> bool {
    s == "realistic"
}

impl Study {
    /// The paper's study: all six layouts, all six methods, 50 problems, in the
    /// paper setup with a cap of 300 replans.
    pub fn paper() -> Self {
        Study {
            name: "paper".into(),
            layouts: LAYOUTS.map(String::from).to_vec(),
            methods: METHODS.map(String::from).to_vec(),
            problems: 50,
            seed: 0,
            episode_seed: 0,
            randomized: false,
            max_replans: 300,
            llm: String::new(),
            colocation: None,
            setup: "paper".into(),
            episode: Overrides::default(),
        }
    }

    /// A preset by name: `paper`, `randomized` (figure 10: 6/12, uniform placements,
    /// 5 problems) or `llm-comparison` (figure 9: MCQA on 6/12, one run per model;
    /// the caller sets `llm`).
    pub fn preset(name: &str) -> Result<Self, Error> {
        let paper = Study::paper();
        match name {
            "paper" => Ok(paper),
            "randomized" => Ok(Study {
                name: "randomized".into(),
                layouts: vec!["6/12".into()],
                problems: 5,
                randomized: true,
                ..paper
            }),
            "llm-comparison" => Ok(Study {
                name: "llm-comparison".into(),
                layouts: vec!["6/12".into()],
                methods: vec!["mcqa".into()],
                ..paper
            }),
            other => Err(Error::Config(format!(
                "unknown preset `{other}`: expected paper, randomized or llm-comparison"
            ))),
        }
    }

    /// A study from a TOML file's text.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, Error> {
        toml::from_str(text).map_err(|e| Error::Config(format!("{file}: {e}")))
    }

    /// The study as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a study serialises")
    }

    /// Every job, in a fixed order: layout, then problem, then method.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for layout in &self.layouts {
            for k in 0..self.problems {
                for method in &self.methods {
                    jobs.push(Job {
                        layout: layout.clone(),
                        problem: self.seed + k,
                        method: method.clone(),
                    });
                }
            }
        }
        jobs
    }
}

/// One episode of a study: a household (layout and seed) under a method.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Job {
    /// Layout, `ROOMS/SURFACES`.
    pub layout: String,
    /// Household seed (also the episode's seed).
    pub problem: u64,
    /// Method name.
    pub method: String,
}

/// A deterministic slice of a study: job `i` belongs to shard `i mod count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` with 0 ≤ K < N.
    pub fn parse(s: &str) -> Result<Self, Error> {
        let bad = || Error::Config(format!("bad shard `{s}`: expected K/N with 0 <= K < N"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// This shard's jobs of `jobs`.
    pub fn select(&self, jobs: Vec<Job>) -> Vec<Job> {
        jobs.into_iter()
            .enumerate()
            .filter(|(i, _)| i % self.count == self.index)
            .map(|(_, j)| j)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_cover_every_layout_problem_and_method_once() {
        let mut s = Study::paper();
        s.problems = 3;
        let jobs = s.jobs();
        assert_eq!(jobs.len(), 6 * 3 * 6);
        let unique: std::collections::BTreeSet<&Job> = jobs.iter().collect();
        assert_eq!(unique.len(), jobs.len());
    }

    #[test]
    fn shards_partition_the_jobs() {
        let mut s = Study::paper();
        s.problems = 5;
        let all = s.jobs();
        let mut union = Vec::new();
        for k in 0..4 {
            let part = Shard::parse(&format!("{k}/4")).unwrap().select(all.clone());
            assert!(part.len() >= all.len() / 4);
            union.extend(part);
        }
        union.sort();
        let mut sorted = all.clone();
        sorted.sort();
        assert_eq!(union, sorted);
        assert!(Shard::parse("4/4").is_err());
        assert!(Shard::parse("1").is_err());
        assert!(Shard::parse("0/0").is_err());
    }

    #[test]
    fn studies_round_trip_through_toml_and_reject_unknown_keys() {
        let s = Study::preset("randomized").unwrap();
        assert_eq!(Study::from_toml(&s.to_toml(), "s.toml").unwrap(), s);
        let err = Study::from_toml(
            "name = \"x\"\nlayouts = []\nmethods = []\nproblems = 1\nseed = 0\nbogus = 1\n",
            "s.toml",
        )
        .unwrap_err();
        assert!(err.to_string().contains("s.toml"), "{err}");
        assert!(err.to_string().contains("bogus"), "{err}");
        // The optional keys take their defaults.
        let minimal = Study::from_toml(
            "name = \"x\"\nlayouts = [\"2/4\"]\nmethods = [\"baseline\"]\nproblems = 2\n",
            "s.toml",
        )
        .unwrap();
        assert_eq!(minimal.seed, 0);
        assert_eq!(minimal.max_replans, 100);
        assert!(!minimal.randomized);
        assert!(minimal.episode.is_empty());
        assert!(!minimal.to_toml().contains("episode"));
        assert_eq!(minimal.setup, "realistic");
        assert!(!minimal.to_toml().contains("setup"));
        assert!(Study::paper().to_toml().contains("setup = \"paper\""));
    }

    #[test]
    fn episode_overrides_reach_the_study_file_and_back() {
        let mut s = Study::paper();
        s.episode.set("belief.detect_cost_base=10").unwrap();
        s.episode.set("sim.robot.linear_speed=0.5").unwrap();
        let text = s.to_toml();
        assert!(text.contains("[episode.belief]"), "{text}");
        assert_eq!(Study::from_toml(&text, "s.toml").unwrap(), s);
        assert_ne!(s, Study::paper());
    }
}
