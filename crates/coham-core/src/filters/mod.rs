//! The cueing filters: conventional "Rocket Man" and COHAM. Each turns the G-level the arm
//! produces into a cabin tilt command.

mod coham;
mod rocketman;

pub use coham::{Coham, CohamConfig, CohamOutput, CohamState};
pub use rocketman::rocket_man_rad;

/// Which filter the cueing runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum FilterKind {
    /// Conventional cueing: the cabin follows the true alignment angle.
    RocketMan = 0,
    /// COHAM: lead, then lag, the true angle within the Coherent Alignment Zone.
    Coham = 1,
}

impl FilterKind {
    /// Parse `"rocketman"` or `"coham"`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rocketman" => Some(FilterKind::RocketMan),
            "coham" => Some(FilterKind::Coham),
            _ => None,
        }
    }

    /// The name [`FilterKind::from_name`] accepts.
    pub const fn name(&self) -> &'static str {
        match self {
            FilterKind::RocketMan => "rocketman",
            FilterKind::Coham => "coham",
        }
    }
}
