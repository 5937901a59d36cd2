//! What a solve returns: the plan with per-action costs, or why there is none, with
//! statistics on every stream.

use crate::value::{ObjectId, ObjectTable};
use std::collections::BTreeMap;
use std::fmt;
use std::time::Duration;

/// One action of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Action name.
    pub action: String,
    /// Arguments.
    pub args: Vec<ObjectId>,
    /// This action's cost (every `increase` summed).
    pub cost: f64,
}

/// A plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Actions in order.
    pub steps: Vec<Step>,
    /// Total cost.
    pub cost: f64,
}

impl Plan {
    /// The plan in IPC syntax with costs, using object names.
    pub fn display(&self, objects: &ObjectTable) -> String {
        let mut s = String::new();
        for st in &self.steps {
            let args: Vec<&str> = st
                .args
                .iter()
                .map(|&o| objects.get(o).name.as_str())
                .collect();
            s.push_str(&format!(
                "({} {}) ; cost {}\n",
                st.action,
                args.join(" "),
                tidy(st.cost)
            ));
        }
        s.push_str(&format!("; total cost = {}\n", tidy(self.cost)));
        s
    }

    /// The values of the plan's arguments, one comment line each in order of first
    /// use (`; v25 = Conf(4)`): what the sampled objects stand for. A constant or
    /// initial value whose value prints as its own name is left out.
    pub fn values(&self, objects: &ObjectTable) -> String {
        let mut seen = std::collections::HashSet::new();
        let mut s = String::new();
        for &o in self.steps.iter().flat_map(|st| &st.args) {
            if !seen.insert(o) {
                continue;
            }
            let obj = objects.get(o);
            let shown = format!("{:?}", obj.value);
            if shown.trim_matches('"') != obj.name {
                s.push_str(&format!("; {} = {}\n", obj.name, shown));
            }
        }
        s
    }
}

/// A cost with at most four decimals and no trailing zeros.
fn tidy(x: f64) -> String {
    let s = format!("{x:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// How a solve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A plan whose every stream fact was certified by a real call.
    Solved(Plan),
    /// Every stream instance is exhausted and no plan exists.
    Infeasible,
    /// The complexity limit was reached.
    LevelLimit,
    /// The time limit was reached.
    Timeout,
}

/// Counters of a solve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    /// Complexity levels processed.
    pub levels: u32,
    /// Classical searches run.
    pub searches: u32,
    /// Time in classical search.
    pub search_time: Duration,
    /// Time spent calling streams on queued skeletons (the adaptive algorithm).
    pub sample_time: Duration,
    /// Skeletons (optimistic plans with their stream plans) queued by the adaptive
    /// algorithm.
    pub skeletons: u32,
    /// (calls, failed calls) per stream.
    pub calls: BTreeMap<String, (u32, u32)>,
    /// When no plan was found: the stream instance whose failure stopped the cheapest
    /// optimistic plan (the focused algorithm).
    pub blocked_by: Option<String>,
    /// Optimistic plans whose bound version failed the check on the real facts (the
    /// focused algorithm then searches again).
    pub rejected_bindings: u32,
    /// Stream errors and panics, with their inputs.
    pub errors: Vec<String>,
    /// Facts certified (initial ones included).
    pub facts: usize,
    /// Objects known.
    pub objects: usize,
    /// Goal literals the last search proved relaxed-unreachable (with optimistic
    /// stream outputs, for the focused algorithm).
    pub unreachable_goals: Vec<String>,
}

/// The result of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// How it ended.
    pub outcome: Outcome,
    /// Statistics.
    pub stats: Stats,
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} level(s), {} search(es) in {:.3}s, {} facts over {} objects",
            self.levels,
            self.searches,
            self.search_time.as_secs_f64(),
            self.facts,
            self.objects
        )?;
        if self.skeletons > 0 {
            writeln!(
                f,
                "  {} skeleton(s) queued, {:.3}s sampling them",
                self.skeletons,
                self.sample_time.as_secs_f64()
            )?;
        }
        if self.rejected_bindings > 0 {
            writeln!(
                f,
                "  {} bound plan(s) rejected on the real facts",
                self.rejected_bindings
            )?;
        }
        for (name, (calls, failed)) in &self.calls {
            writeln!(f, "  stream {name}: {calls} call(s), {failed} failed")?;
        }
        for e in &self.errors {
            writeln!(f, "  error: {e}")?;
        }
        if let Some(b) = &self.blocked_by {
            writeln!(f, "  {b}")?;
        }
        if !self.unreachable_goals.is_empty() {
            writeln!(
                f,
                "  relaxed-unreachable goals: {}",
                self.unreachable_goals.join(" ")
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Value;

    #[test]
    fn a_plan_shows_what_its_sampled_objects_stand_for() {
        let mut t = ObjectTable::default();
        let a = t.named("a", Value::new("a".to_string()));
        let q = t.intern(Value::new((3i64, 4i64)));
        let plan = Plan {
            steps: vec![
                Step {
                    action: "move".into(),
                    args: vec![q, a],
                    cost: 1.0,
                },
                Step {
                    action: "pick".into(),
                    args: vec![a, q],
                    cost: 2.5,
                },
            ],
            cost: 3.5,
        };
        assert_eq!(
            plan.display(&t),
            "(move v1 a) ; cost 1\n(pick a v1) ; cost 2.5\n; total cost = 3.5\n"
        );
        assert_eq!(plan.values(&t), "; v1 = (3, 4)\n");
    }
}
