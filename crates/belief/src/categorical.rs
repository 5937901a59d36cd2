//! Categorical distributions over named locations.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A normalised distribution over a fixed list of labels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Categorical {
    labels: Vec<String>,
    p: Vec<f64>,
}

/// Errors building or updating a distribution.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CategoricalError {
    /// No labels.
    #[error("a distribution needs at least one label")]
    Empty,
    /// Weights and labels differ in length.
    #[error("{0} weights for {1} labels")]
    Length(usize, usize),
    /// A weight is negative, infinite or NaN, or all are zero.
    #[error("weights must be finite, non-negative and not all zero")]
    BadWeights,
}

impl Categorical {
    /// The uniform distribution over `labels`.
    pub fn uniform(labels: Vec<String>) -> Result<Self, CategoricalError> {
        let n = labels.len();
        if n == 0 {
            return Err(CategoricalError::Empty);
        }
        Ok(Categorical {
            labels,
            p: vec![1.0 / n as f64; n],
        })
    }

    /// Normalised `weights`.
    pub fn from_weights(labels: Vec<String>, weights: Vec<f64>) -> Result<Self, CategoricalError> {
        if labels.is_empty() {
            return Err(CategoricalError::Empty);
        }
        if labels.len() != weights.len() {
            return Err(CategoricalError::Length(weights.len(), labels.len()));
        }
        let mut c = Categorical { labels, p: weights };
        c.normalize()?;
        Ok(c)
    }

    /// `p(o) ∝ max(w(o), floor)`: the paper's treatment of LLM letter probabilities.
    pub fn with_floor(
        labels: Vec<String>,
        weights: &[f64],
        floor: f64,
    ) -> Result<Self, CategoricalError> {
        Self::from_weights(labels, weights.iter().map(|&w| w.max(floor)).collect())
    }

    fn normalize(&mut self) -> Result<(), CategoricalError> {
        if self.p.iter().any(|&w| !w.is_finite() || w < 0.0) {
            return Err(CategoricalError::BadWeights);
        }
        let total: f64 = self.p.iter().sum();
        if total <= 0.0 {
            return Err(CategoricalError::BadWeights);
        }
        self.p.iter_mut().for_each(|w| *w /= total);
        Ok(())
    }

    /// Multiplies by a likelihood per label and renormalises (a Bayes update). A
    /// likelihood that is zero everywhere the belief has mass leaves it unchanged and
    /// returns an error.
    pub fn update(&mut self, likelihood: &[f64]) -> Result<(), CategoricalError> {
        if likelihood.len() != self.p.len() {
            return Err(CategoricalError::Length(likelihood.len(), self.p.len()));
        }
        let before = self.p.clone();
        for (p, l) in self.p.iter_mut().zip(likelihood) {
            *p *= l;
        }
        self.normalize().inspect_err(|_| self.p = before)
    }

    /// The labels.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The probabilities, in label order.
    pub fn probs(&self) -> &[f64] {
        &self.p
    }

    /// Probability of label index `i`.
    pub fn prob(&self, i: usize) -> f64 {
        self.p[i]
    }

    /// Index of a label.
    pub fn index_of(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    /// Number of labels.
    pub fn len(&self) -> usize {
        self.p.len()
    }

    /// Whether there are no labels (never true for a built distribution).
    pub fn is_empty(&self) -> bool {
        self.p.is_empty()
    }

    /// Shannon entropy in nats.
    pub fn entropy(&self) -> f64 {
        -self
            .p
            .iter()
            .filter(|&&p| p > 0.0)
            .map(|&p| p * p.ln())
            .sum::<f64>()
    }

    /// The most likely label's index (the first on ties).
    pub fn argmax(&self) -> usize {
        let mut best = 0;
        for (i, &p) in self.p.iter().enumerate() {
            if p > self.p[best] {
                best = i;
            }
        }
        best
    }

    /// Replaces the probabilities (normalised, with a floor), as an external update
    /// such as LGBU does.
    pub fn set(&mut self, weights: &[f64], floor: f64) -> Result<(), CategoricalError> {
        *self = Self::with_floor(self.labels.clone(), weights, floor)?;
        Ok(())
    }
}

impl fmt::Display for Categorical {
    /// `label=0.1234` pairs in label order, four decimals: stable across runs.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (l, p)) in self.labels.iter().zip(&self.p).enumerate() {
            if i > 0 {
                write!(f, " ")?;
            }
            write!(f, "{l}={p:.4}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("l{i}")).collect()
    }

    #[test]
    fn floors_and_normalises() {
        let c = Categorical::with_floor(labels(3), &[0.9, 0.0, 0.09], 0.01).unwrap();
        assert!((c.prob(0) - 0.9 / 1.0).abs() < 1e-12);
        assert!((c.prob(1) - 0.01).abs() < 1e-12);
        assert_eq!(c.to_string(), "l0=0.9000 l1=0.0100 l2=0.0900");
    }

    #[test]
    fn rejects_bad_weights_and_keeps_the_belief() {
        let mut c = Categorical::uniform(labels(2)).unwrap();
        assert!(c.update(&[0.0, 0.0]).is_err());
        assert_eq!(c.probs(), &[0.5, 0.5]);
        assert!(Categorical::from_weights(labels(2), vec![1.0, f64::NAN]).is_err());
        assert!(Categorical::uniform(vec![]).is_err());
    }

    #[test]
    fn entropy_of_uniform_is_ln_n() {
        let c = Categorical::uniform(labels(4)).unwrap();
        assert!((c.entropy() - 4f64.ln()).abs() < 1e-12);
    }
}
