//! `predictive` (work in progress in this commit: delegates to `coham-smooth`).

use super::coham_smooth::{CohamSmooth, CohamSmoothState};
use super::{Filter, FilterInput, FilterOutput};
use crate::error::ConfigError;
use crate::schema::{number, Visitor};
use crate::CueConfig;

/// `predictive` parameters (section `[predictive]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictiveConfig {
    /// Planning horizon [s].
    pub horizon_s: f64,
}

impl Default for PredictiveConfig {
    fn default() -> Self {
        PredictiveConfig { horizon_s: 2.4 }
    }
}

impl PredictiveConfig {
    /// The schema of section `[predictive]`.
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        number(
            v,
            "predictive",
            "horizon_s",
            "s",
            "Planning horizon.",
            &mut self.horizon_s,
        )
    }
}

/// Built `predictive`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Predictive {
    fallback: CohamSmooth,
}

/// `predictive` state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictiveState {
    fallback: CohamSmoothState,
}

impl Filter for Predictive {
    type State = PredictiveState;
    fn try_build(config: &CueConfig, dt_s: f64) -> Result<Self, ConfigError> {
        Ok(Predictive {
            fallback: CohamSmooth::try_build(config, dt_s)?,
        })
    }
    fn steady(&self, input: &FilterInput) -> (PredictiveState, f64) {
        let (s, c) = self.fallback.steady(input);
        (PredictiveState { fallback: s }, c)
    }
    fn step(&self, st: &mut PredictiveState, input: &FilterInput) -> FilterOutput {
        self.fallback.step(&mut st.fallback, input)
    }
}
