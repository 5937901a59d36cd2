//! Methods as data: where the initial belief comes from, whether co-detections move
//! it, whether a language model rewrites it after each look.

use serde::{Deserialize, Serialize};

/// Where the initial belief comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PriorSource {
    /// Uniform over rooms and surfaces.
    Uniform,
    /// The language model's answers, read the backend's default way (`auto`): letter
    /// MCQA for servers and embedded models of 500 MB or more, cloze for smaller ones.
    Llm,
    /// The language model's answers, read by cloze: each option's likelihood as the
    /// end of a sentence ("… a toaster in the kitchen is usually found on the counter.").
    LlmCloze,
    /// The Housekeep placement probabilities: an upper bound, not a method.
    Oracle,
    /// The household generator's own odds: each surface weighted by the chance that
    /// one of its draws picks the target's class, its room by the sum (uniform for
    /// randomized placements). What any prior could know here; not a method.
    Posterior,
}

/// A method: data, not a code path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Method {
    /// Its name in the paper's tables.
    pub name: String,
    /// Initial belief.
    pub prior: PriorSource,
    /// Whether co-detections update the belief.
    pub colocation: bool,
    /// Whether the language model updates the room and surface beliefs after each look
    /// (LGBU, the CoCo-TAMP paper's appendix J) instead of Bayes' rule.
    #[serde(default)]
    pub lgbu: bool,
}

impl Method {
    /// Whether the method asks a language model anything.
    pub fn needs_llm(&self) -> bool {
        self.llm_prior() || self.colocation || self.lgbu
    }

    /// Whether the initial belief comes from the language model.
    pub fn llm_prior(&self) -> bool {
        matches!(self.prior, PriorSource::Llm | PriorSource::LlmCloze)
    }
}

/// The methods `--method` accepts.
pub fn methods() -> Vec<Method> {
    let m = |name: &str, prior, colocation, lgbu| Method {
        name: name.into(),
        prior,
        colocation,
        lgbu,
    };
    vec![
        m("baseline", PriorSource::Uniform, false, false),
        m("co-model", PriorSource::Uniform, true, false),
        m("mcqa", PriorSource::Llm, false, false),
        m("mcqa+co-model", PriorSource::Llm, true, false),
        m("lgbu", PriorSource::Uniform, false, true),
        m("mcqa+lgbu", PriorSource::Llm, false, true),
        m("cloze", PriorSource::LlmCloze, false, false),
        m("cloze+co-model", PriorSource::LlmCloze, true, false),
        m("cloze+lgbu", PriorSource::LlmCloze, false, true),
        m("oracle", PriorSource::Oracle, false, false),
        m("oracle+co-model", PriorSource::Oracle, true, false),
        m("oracle-posterior", PriorSource::Posterior, false, false),
    ]
}

/// The method called `s`, or a message with the closest name and all of them.
pub fn parse_method(s: &str) -> Result<Method, String> {
    let all = methods();
    all.iter().find(|m| m.name == s).cloned().ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|m| m.name.as_str()).collect();
        let hint = pddl::spelling::closest(s, &names)
            .map(|n| format!("did you mean `{n}`? "))
            .unwrap_or_default();
        format!(
            "unknown method `{s}`: {hint}expected one of {}",
            names.join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_method_gets_the_closest_name() {
        let err = parse_method("mcqa+comodel").unwrap_err();
        assert!(err.contains("did you mean `mcqa+co-model`?"), "{err}");
        let far = parse_method("dijkstra").unwrap_err();
        assert!(!far.contains("did you mean"), "{far}");
        assert_eq!(parse_method("oracle").unwrap().name, "oracle");
    }
}
