//! Search configurations as data, and the named presets.

use crate::engines::{EagerSearch, LazySearch};
use crate::heuristic::{CostType, Heuristic};
use crate::heuristics::{Blind, GoalCount, LandmarkCount, Relaxed, RelaxedKind};
use crate::search::SearchEngine;
use crate::successor::SuccessorGenerator;
use crate::task::Task;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A heuristic and how it sees costs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeuristicKind {
    /// 0 at goals, minimum cost elsewhere.
    Blind,
    /// Unsatisfied goals.
    GoalCount,
    /// h_max.
    Hmax,
    /// h_add.
    Add,
    /// h_FF.
    Ff,
    /// The landmark-count heuristic (LAMA), without preferred operators.
    Lmcount,
    /// The landmark-count heuristic with preferred operators (achievers of the
    /// landmarks to reach next).
    LmcountPref,
}

/// A search configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "engine", rename_all = "kebab-case")]
pub enum SearchConfig {
    /// Lazy best-first search.
    Lazy {
        /// Heuristics, used in alternation.
        heuristics: Vec<HeuristicKind>,
        /// Whether to keep preferred-operator queues.
        preferred: bool,
        /// `None`: greedy; `Some(w)`: g + w·h.
        weight: Option<i64>,
        /// How heuristics and keys see costs.
        cost_type: CostType,
    },
    /// Eager best-first search.
    Eager {
        /// Heuristics, used in alternation.
        heuristics: Vec<HeuristicKind>,
        /// Whether to keep preferred-operator queues.
        preferred: bool,
        /// `None`: greedy; `Some(w)`: g + w·h (A* for w = 1).
        weight: Option<i64>,
        /// How heuristics see costs.
        cost_type: CostType,
    },
}

/// Named configurations, with a one-line description each.
pub const PRESETS: &[(&str, &str)] = &[
    ("default", "LAMA's first iteration: lazy greedy best-first search alternating h_FF and landmark counts (with reasonable orders), h_FF's preferred operators, unit-cost heuristics (Fast Downward's `--alias lama-first`)"),
    ("lama-first", "the same as `default`"),
    ("ff", "lazy greedy best-first search with h_FF and preferred operators, unit-cost heuristic (Fast Downward's `lazy_greedy([ff()], preferred=[ff()])` with adapt_costs(one))"),
    ("lazy-ff", "lazy greedy best-first search with h_FF and preferred operators, real costs"),
    ("eager-ff", "eager greedy best-first search with h_FF and preferred operators"),
    ("lazy-add", "lazy greedy best-first search with h_add and h_FF alternating, preferred operators"),
    ("wastar-ff", "lazy weighted A* (w = 3) with h_FF and preferred operators"),
    ("astar-ff", "A* with h_FF (inadmissible, cost-sensitive; PDDLStream's default `ff-astar`)"),
    ("astar-hmax", "A* with h_max: optimal plans"),
    ("astar-blind", "A* with the blind heuristic: optimal plans, uninformed"),
    ("gbfs-goal-count", "eager greedy best-first search with the goal-count heuristic"),
];

impl SearchConfig {
    /// The preset called `name`.
    pub fn preset(name: &str) -> Option<SearchConfig> {
        use HeuristicKind::*;
        let lazy = |h: Vec<HeuristicKind>, w, c| SearchConfig::Lazy {
            heuristics: h,
            preferred: true,
            weight: w,
            cost_type: c,
        };
        let eager = |h: Vec<HeuristicKind>, p, w| SearchConfig::Eager {
            heuristics: h,
            preferred: p,
            weight: w,
            cost_type: CostType::Normal,
        };
        Some(match name {
            "default" | "lama-first" => lazy(vec![Ff, Lmcount], None, CostType::One),
            "ff" => lazy(vec![Ff], None, CostType::One),
            "lazy-ff" => lazy(vec![Ff], None, CostType::Normal),
            "eager-ff" => eager(vec![Ff], true, None),
            "lazy-add" => lazy(vec![Add, Ff], None, CostType::One),
            "wastar-ff" => lazy(vec![Ff], Some(3), CostType::Normal),
            "astar-ff" => eager(vec![Ff], false, Some(1)),
            "astar-hmax" => eager(vec![Hmax], false, Some(1)),
            "astar-blind" => eager(vec![Blind], false, Some(1)),
            "gbfs-goal-count" => eager(vec![GoalCount], false, None),
            _ => return None,
        })
    }

    /// Builds the engine for `task`.
    pub fn build(&self, task: Arc<Task>) -> Box<dyn SearchEngine> {
        self.build_bounded(task, None)
    }

    /// Builds the engine for `task`, pruning paths whose scaled cost reaches `bound`
    /// (lazy engines; an eager engine ignores the bound).
    pub fn build_bounded(
        &self,
        task: Arc<Task>,
        bound: Option<crate::task::Cost>,
    ) -> Box<dyn SearchEngine> {
        self.build_until(task, bound, None)
            .expect("no deadline to pass")
    }

    /// [`SearchConfig::build_bounded`], giving up (`None`) when `until` passes while
    /// a heuristic is set up (the landmarks are found).
    pub fn build_until(
        &self,
        task: Arc<Task>,
        bound: Option<crate::task::Cost>,
        until: Option<std::time::Instant>,
    ) -> Option<Box<dyn SearchEngine>> {
        let succ = Arc::new(SuccessorGenerator::new(&task));
        let (SearchConfig::Lazy {
            heuristics,
            preferred,
            weight,
            cost_type,
        }
        | SearchConfig::Eager {
            heuristics,
            preferred,
            weight,
            cost_type,
        }) = self;
        let hs = heuristics
            .iter()
            .map(|&k| make(k, &task, *cost_type, until))
            .collect::<Option<_>>()?;
        Some(match self {
            SearchConfig::Lazy { .. } => Box::new(
                LazySearch::new(task, succ, hs, *preferred, *weight, *cost_type, 1000)
                    .with_bound(bound),
            ),
            SearchConfig::Eager { .. } => {
                Box::new(EagerSearch::new(task, succ, hs, *preferred, *weight))
            }
        })
    }
}

/// Heuristic `kind` of `task`; `None` when `until` passed while it was set up.
fn make(
    kind: HeuristicKind,
    task: &Arc<Task>,
    cost_type: CostType,
    until: Option<std::time::Instant>,
) -> Option<Box<dyn Heuristic>> {
    let t = task.clone();
    let landmarks = |pref| LandmarkCount::new_until(t.clone(), cost_type, pref, until);
    Some(match kind {
        HeuristicKind::Blind => Box::new(Blind::new(t, cost_type)),
        HeuristicKind::GoalCount => Box::new(GoalCount::new(t)),
        HeuristicKind::Hmax => Box::new(Relaxed::new_until(t, RelaxedKind::Max, cost_type, until)?),
        HeuristicKind::Add => Box::new(Relaxed::new_until(t, RelaxedKind::Add, cost_type, until)?),
        HeuristicKind::Ff => Box::new(Relaxed::new_until(t, RelaxedKind::Ff, cost_type, until)?),
        HeuristicKind::Lmcount => Box::new(landmarks(false)?),
        HeuristicKind::LmcountPref => Box::new(landmarks(true)?),
    })
}

/// A search that [`SearchConfig::from_str`] cannot read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SearchConfigError {
    /// Neither a preset's name nor a JSON configuration.
    #[error("unknown search `{name}`: {hint}expected one of {known} or a JSON configuration")]
    Unknown {
        /// What was given.
        name: String,
        /// "did you mean …? ", or empty.
        hint: String,
        /// The presets' names, comma-separated.
        known: String,
    },
    /// A JSON configuration that does not describe a search.
    #[error("invalid JSON search configuration: {0}")]
    Json(#[from] serde_json::Error),
}

impl std::str::FromStr for SearchConfig {
    type Err = SearchConfigError;

    /// A preset's name ([`PRESETS`]) or a configuration in JSON (as serialised).
    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        if let Some(c) = SearchConfig::preset(spec) {
            return Ok(c);
        }
        if spec.trim_start().starts_with('{') {
            return Ok(serde_json::from_str(spec)?);
        }
        let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
        Err(SearchConfigError::Unknown {
            name: spec.to_string(),
            hint: pddl::spelling::did_you_mean(spec, &names),
            known: names.join(", "),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::{run, Budget, Exhausted, Status};
    use crate::testing::{names, TaskBuilder};

    #[test]
    fn a_search_is_read_from_a_preset_name_or_its_json() {
        let lama: SearchConfig = "lama-first".parse().unwrap();
        let json = serde_json::to_string(&lama).unwrap();
        let again: SearchConfig = json.parse().unwrap();
        assert_eq!(serde_json::to_string(&again).unwrap(), json);
        let e = "lama-frist"
            .parse::<SearchConfig>()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("did you mean `lama-first`?") && e.contains("astar-blind"),
            "{e}"
        );
        let e = "{\"Lazy\": 3}"
            .parse::<SearchConfig>()
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("invalid JSON search configuration"), "{e}");
    }

    #[test]
    fn a_deadline_that_passes_while_the_heuristics_are_set_up_gives_no_engine() {
        let passed = Some(std::time::Instant::now());
        for preset in ["lama-first", "ff"] {
            let c = SearchConfig::preset(preset).unwrap();
            assert!(
                c.build_until(shortcut(), None, passed).is_none(),
                "{preset}"
            );
            assert!(c.build_until(shortcut(), None, None).is_some(), "{preset}");
        }
        let blind = SearchConfig::preset("astar-blind").unwrap();
        assert!(
            blind.build_until(shortcut(), None, passed).is_some(),
            "the blind heuristic has no set-up to give up"
        );
    }

    /// A dear direct step (cost 10) or two cheap ones through `m` (cost 1 each).
    fn shortcut() -> Arc<Task> {
        let t = TaskBuilder::new(&["(a)", "(m)", "(g)"], &[])
            .op("(direct)", 10, &["(a)"], &["(g)"], &[])
            .op("(to-m)", 1, &["(a)"], &["(m)"], &[])
            .op("(m-g)", 1, &["(m)"], &["(g)"], &[])
            .init(&["(a)"])
            .goal(&["(g)"], &[])
            .build();
        Arc::new(t)
    }

    fn plan(preset: &str, task: &Arc<Task>, budget: &Budget) -> Result<Vec<String>, Status> {
        let mut engine = SearchConfig::preset(preset).unwrap().build(task.clone());
        match run(engine.as_mut(), budget) {
            Status::Solved(ops) => Ok(names(task, &ops)),
            other => Err(other),
        }
    }

    #[test]
    fn optimal_presets_find_the_cheap_plan_and_greedy_ones_the_short_one() {
        let t = shortcut();
        let cheap = ["(to-m)", "(m-g)"];
        for preset in [
            "astar-hmax",
            "astar-blind",
            "astar-ff",
            "lazy-ff",
            "wastar-ff",
        ] {
            assert_eq!(
                plan(preset, &t, &Budget::default()).unwrap(),
                cheap,
                "{preset}"
            );
        }
        // Goal count and LAMA's unit-cost heuristics see one step against two.
        for preset in ["gbfs-goal-count", "default", "ff"] {
            assert_eq!(
                plan(preset, &t, &Budget::default()).unwrap(),
                ["(direct)"],
                "{preset}"
            );
        }
    }

    #[test]
    fn an_expansion_budget_stops_the_search_and_an_exhausted_space_is_unsolvable() {
        let t = shortcut();
        let one = Budget {
            expansions: Some(1),
            ..Budget::default()
        };
        assert_eq!(
            plan("astar-blind", &t, &one),
            Err(Status::BudgetExhausted(Exhausted::Expansions))
        );
        let t = TaskBuilder::new(&["(a)", "(m)", "(g)"], &[])
            .op("(to-m)", 1, &["(a)"], &["(m)"], &["(a)"])
            .op("(back)", 1, &["(m)"], &["(a)"], &["(m)"])
            .init(&["(a)"])
            .goal(&["(g)"], &[])
            .build();
        let t = Arc::new(t);
        for preset in PRESETS.iter().map(|p| p.0) {
            assert_eq!(
                plan(preset, &t, &Budget::default()),
                Err(Status::Unsolvable),
                "{preset}"
            );
        }
    }

    #[test]
    fn every_preset_name_builds_and_unknown_names_do_not() {
        for (name, description) in PRESETS {
            assert!(SearchConfig::preset(name).is_some(), "{name}");
            assert!(!description.is_empty());
        }
        assert_eq!(
            SearchConfig::preset("lama-first"),
            SearchConfig::preset("default")
        );
        assert!(SearchConfig::preset("lama").is_none());
    }
}
