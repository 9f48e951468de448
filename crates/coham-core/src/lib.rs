//! # coham-core
//!
//! The real-time blocks of centrifuge motion cueing, after Mkhoyan et al., "Mitigating Coriolis
//! Effects in Centrifuge Simulators Through Allowing Small, Unperceived G-Vector Misalignments".
//!
//! The crate follows the paper's block diagram (figure "COHAM scheme"):
//!
//! | paper block                 | module                         |
//! |-----------------------------|--------------------------------|
//! | Calc Gact                   | [`gscale`]                     |
//! | Calc G-lead                 | [`stick`]                      |
//! | Calc True Coordination      | [`kinematics`]                 |
//! | LP2                         | [`lowpass`]                    |
//! | Dynamic Lookup Table        | [`lookup`]                     |
//! | CAZ                         | [`caz`]                        |
//! | Rocket Man / COHAM / newer  | [`filters`]                    |
//! | centrifuge drives           | [`platform`], [`limiter`]      |
//! | Coriolis measures (Holly)   | [`holly`]                      |
//! | head-frame motion           | [`head`]                       |
//! | vestibular perception, SVC  | [`perception`]                 |
//! | the whole per-sample path   | [`cue`]                        |
//! | config and output schemas   | [`config`], [`schema`], [`columns`] |
//!
//! Every block splits configuration (plain data, in the units people write: deg, G, m, s) from
//! coefficients (built once by `try_build(dt_s)`, SI and radians) and state. `step` cannot fail
//! and does not allocate; bad input is held and flagged, never propagated.
#![no_std]
#![forbid(unsafe_code)]

pub mod batch;
pub mod caz;
pub mod columns;
pub mod conditioning;
pub mod config;
pub mod cue;
pub mod error;
pub mod filters;
pub mod flags;
pub mod gscale;
pub mod head;
pub mod holly;
pub mod kinematics;
pub mod limiter;
pub mod lookup;
pub mod lowpass;
pub mod perception;
pub mod platform;
pub mod ranges;
pub mod schema;
pub mod stick;
pub mod table;
pub mod timecheck;

pub use columns::{Column, CueOutput, COLUMNS};
pub use conditioning::{ConditioningConfig, ConditioningMode};
pub use config::{CueConfig, InputLimits};
pub use cue::{ArmSample, Cue, CueInput, CueState};
pub use error::ConfigError;
pub use filters::{CohamConfig, CohamSmoothConfig};
pub use filters::{FilterInfo, FilterKind, PredictiveConfig};
pub use platform::{PlatformConfig, TiltAxis};
pub use table::Table;

/// Degrees per radian.
pub const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;
/// Radians per degree.
pub const RAD_PER_DEG: f64 = core::f64::consts::PI / 180.0;
