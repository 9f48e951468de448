//! Conventional "Rocket Man" cueing (paper, "Calc True Coordination"): cabin = `theta_true`.

use super::{BuildContext, Filter, FilterInput, FilterOutput};
use crate::error::ConfigError;

/// Rocket Man: no parameters, no state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RocketMan;

impl Filter for RocketMan {
    type State = ();

    type Config<'a> = ();

    fn try_build(_config: (), _cx: &BuildContext<'_>) -> Result<Self, ConfigError> {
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
