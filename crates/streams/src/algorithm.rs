//! The stream algorithms by name, as PDDLStream's `solve(..., algorithm=...)` takes them.

use crate::{Options, Report, SolveError, StreamMap, StreamProblem};

/// A stream algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// Call every stream up to a complexity level, plan on real facts
    /// ([`crate::solve_incremental`]).
    Incremental,
    /// Plan with optimistic stream outputs, then evaluate the streams the plan needs
    /// ([`crate::solve_focused`]; PDDLStream's `focused` and `binding`).
    Focused,
    /// Focused, with a queue of candidate skeletons sampled between searches
    /// ([`crate::solve_adaptive`]).
    #[default]
    Adaptive,
}

impl Algorithm {
    /// Every algorithm, in the order of its names.
    pub const ALL: [Algorithm; 3] = [
        Algorithm::Adaptive,
        Algorithm::Focused,
        Algorithm::Incremental,
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Incremental => "incremental",
            Algorithm::Focused => "focused",
            Algorithm::Adaptive => "adaptive",
        }
    }

    /// Solves `problem` with it.
    pub fn solve(
        self,
        problem: &mut StreamProblem,
        map: &StreamMap,
        options: &Options,
    ) -> Result<Report, SolveError> {
        match self {
            Algorithm::Incremental => crate::solve_incremental(problem, map, options),
            Algorithm::Focused => crate::solve_focused(problem, map, options),
            Algorithm::Adaptive => crate::solve_adaptive(problem, map, options),
        }
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;

    /// Its name, or `binding` (PDDLStream's name for focused with bindings).
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "binding" => Ok(Algorithm::Focused),
            _ => Algorithm::ALL
                .into_iter()
                .find(|a| a.name() == s)
                .ok_or_else(|| {
                    format!("unknown algorithm {s:?}: expected 'adaptive', 'focused', 'binding' or 'incremental'")
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Algorithm;

    #[test]
    fn names_round_trip_and_binding_is_focused() {
        for a in Algorithm::ALL {
            assert_eq!(a.name().parse::<Algorithm>(), Ok(a));
        }
        assert_eq!("binding".parse::<Algorithm>(), Ok(Algorithm::Focused));
        assert!("astar"
            .parse::<Algorithm>()
            .unwrap_err()
            .contains("'incremental'"));
    }
}
