//! Conventional "Rocket Man" cueing (paper, "Calc True Coordination"): cabin = `theta_true`.

use super::{Filter, FilterInput, FilterOutput};
use crate::error::ConfigError;
use crate::CueConfig;

/// Rocket Man: no parameters, no state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RocketMan;

impl Filter for RocketMan {
    type State = ();

    fn try_build(_config: &CueConfig, _dt_s: f64) -> Result<Self, ConfigError> {
        Ok(RocketMan)
    }

    fn steady(&self, input: &FilterInput) -> ((), f64) {
        ((), input.theta_true_rad)
    }

    #[inline]
    fn step(&self, _state: &mut (), input: &FilterInput) -> FilterOutput {
        FilterOutput::command(input.theta_true_rad, input, 0)
    }
}
