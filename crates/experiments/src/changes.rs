//! What a command line changes in a study: each key only where it is given, so that
//! a study file alone reproduces a run and a flag still overrides it.

use crate::{Error, Study};

/// The keys of a [`Study`] that a command line may change (`None`, `false` or empty:
/// keep the study's).
#[derive(Clone, Debug, Default)]
pub struct StudyChanges {
    /// A new name.
    pub name: Option<String>,
    /// Layouts, as `ROOMS/SURFACES`.
    pub layouts: Option<Vec<String>>,
    /// Method names.
    pub methods: Option<Vec<String>>,
    /// Problems (households) per layout.
    pub problems: Option<u64>,
    /// The first household's seed.
    pub seed: Option<u64>,
    /// Added to a household's seed for its episodes' seed.
    pub episode_seed: Option<u64>,
    /// Place objects uniformly at random (`false` keeps the study's choice).
    pub randomized: bool,
    /// The replan cap per episode.
    pub max_replans: Option<usize>,
    /// The setup's name.
    pub setup: Option<String>,
    /// Episode parameters, `PATH=VALUE` each.
    pub set: Vec<String>,
    /// The language model's description, where the command line chose one.
    pub llm: Option<String>,
}

impl StudyChanges {
    /// Whether these change what the study runs (and not only its name, cap or
    /// model): a study made so from the default one is named `custom`.
    pub fn change_the_jobs(&self) -> bool {
        self.layouts.is_some()
            || self.methods.is_some()
            || self.problems.is_some()
            || self.seed.is_some()
            || self.episode_seed.is_some()
            || self.randomized
            || self.setup.is_some()
            || !self.set.is_empty()
    }

    /// `study` with these changes; `default_llm` describes the model to record when
    /// neither the command line nor the study names one.
    pub fn apply(&self, mut s: Study, default_llm: &str) -> Result<Study, Error> {
        if let Some(n) = &self.name {
            s.name = n.clone();
        }
        for a in &self.set {
            s.episode.set(a)?;
        }
        s.layouts = self.layouts.clone().unwrap_or(s.layouts);
        s.methods = self.methods.clone().unwrap_or(s.methods);
        s.problems = self.problems.unwrap_or(s.problems);
        s.seed = self.seed.unwrap_or(s.seed);
        s.episode_seed = self.episode_seed.unwrap_or(s.episode_seed);
        s.randomized |= self.randomized;
        s.max_replans = self.max_replans.unwrap_or(s.max_replans);
        s.setup = self.setup.clone().unwrap_or(s.setup);
        match &self.llm {
            Some(llm) => s.llm = llm.clone(),
            None if s.llm.is_empty() => s.llm = default_llm.to_string(),
            None => {}
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_keys_given_change_and_the_study_files_model_stays() {
        let mut file = Study::paper();
        file.llm = "models/other.gguf".into();
        let none = StudyChanges::default();
        assert!(!none.change_the_jobs());
        let same = none.apply(file.clone(), "embedded default").unwrap();
        assert_eq!(
            toml::to_string(&same).unwrap(),
            toml::to_string(&file).unwrap()
        );
        let some = StudyChanges {
            problems: Some(3),
            seed: Some(50),
            setup: Some("paper".into()),
            set: vec!["belief.detect_cost_base=10".into()],
            ..StudyChanges::default()
        };
        assert!(some.change_the_jobs());
        let s = some.apply(file.clone(), "embedded default").unwrap();
        assert_eq!((s.problems, s.seed, s.setup.as_str()), (3, 50, "paper"));
        assert_eq!(
            (s.layouts, s.methods, s.llm),
            (file.layouts, file.methods, file.llm)
        );
        assert!(!s.episode.is_empty());
    }

    #[test]
    fn a_model_on_the_command_line_wins_and_an_empty_one_gets_the_default() {
        let chosen = StudyChanges {
            llm: Some("server:http://x/v1#m".into()),
            ..StudyChanges::default()
        };
        let mut file = Study::paper();
        file.llm = "models/other.gguf".into();
        assert_eq!(chosen.apply(file, "d").unwrap().llm, "server:http://x/v1#m");
        let mut blank = Study::paper();
        blank.llm.clear();
        assert_eq!(StudyChanges::default().apply(blank, "d").unwrap().llm, "d");
    }

    #[test]
    fn a_bad_episode_parameter_is_an_error() {
        let bad = StudyChanges {
            set: vec!["belief.detect_cost_base".into()],
            ..StudyChanges::default()
        };
        assert!(bad.apply(Study::paper(), "d").is_err());
    }
}
