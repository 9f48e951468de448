//! The cueing filters: each turns what the arm does (and what the stick predicts) into a cabin
//! tilt command, between the yaw drive and the tilt drive of [`crate::Cue`].
//!
//! Every filter implements [`Filter`], in the style of the idsp blocks: plain-data config ->
//! `try_build(its section(s), &BuildContext)` (all validation and discretisation) ->
//! `step(&self, &mut State, &FilterInput) -> FilterOutput`, which cannot fail and does not
//! allocate, plus `steady` for a run that starts trimmed. A filter sees only its own section(s)
//! and the [`BuildContext`] (the sample time, the platform, the CAZ, the arm's two tables), never
//! the whole configuration. [`AnyFilter`] is the closed set the cueing can run, chosen at run
//! time by [`FilterKind`]; adding a filter means a module here, a line in [`filter_set!`]'s list
//! and, if it has one, its config section in [`crate::CueConfig`] and [`Sections`]
//! (docs/extending.md).
//!
//! | filter | module | what it does |
//! |---|---|---|
//! | `rocketman` | [`rocketman`] | conventional cueing: the cabin follows the true angle |
//! | `coham` | [`coham`] | the paper's COHAM, exactly as written |
//! | `coham-smooth` | [`coham_smooth`] | COHAM made fit for a limited platform |
//! | `predictive` | [`predictive`] | receding-horizon optimisation on a forecast of the true angle |

pub mod coham;
pub mod coham_smooth;
pub mod guard;
pub mod predictive;
pub mod rocketman;

pub use coham::{Coham, CohamConfig, CohamState};
pub use coham_smooth::{CohamSmooth, CohamSmoothConfig, CohamSmoothState};
pub use predictive::{Predictive, PredictiveConfig, PredictiveState};
pub use rocketman::RocketMan;

use crate::caz::CazConfig;
use crate::error::ConfigError;
use crate::limiter::LimiterState;
use crate::platform::PlatformConfig;
use crate::schema::Choice;
use crate::table::Table;

/// What a filter is built with besides its own section(s): the sample time, the platform it
/// drives, the CAZ and the two tables of the arm's half (a filter with a forecast replays them).
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a> {
    /// Sample time [s].
    pub dt_s: f64,
    /// The centrifuge (the tilt drive's limits, the arm's radius and yaw limits).
    pub platform: &'a PlatformConfig,
    /// The CAZ table.
    pub caz: &'a CazConfig,
    /// Calc Gact's table.
    pub g_scale: &'a Table,
    /// Calc G-lead's stick law.
    pub stick_law: &'a Table,
}

/// The filters' own config sections; each filter's line in [`filter_set!`] names the ones it is
/// built from (what [`crate::CueConfig::filter_sections`] hands over).
#[derive(Clone, Copy, Debug)]
pub struct Sections<'a> {
    /// `[coham]`.
    pub coham: &'a CohamConfig,
    /// `[coham_smooth]`.
    pub coham_smooth: &'a CohamSmoothConfig,
    /// `[predictive]`.
    pub predictive: &'a PredictiveConfig,
}

/// What a filter sees each sample, SI units. Everything here is known exactly at the sample:
/// the screened input, the arm's state after its own drive stepped, and the cabin's state
/// before this sample's tilt step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterInput {
    /// Screened aircraft `Nz` [G] (the last valid sample during a fault).
    pub nz_g: f64,
    /// Screened pitch stick force [lbf], positive aft.
    pub stick_pitch_lbf: f64,
    /// Simulator G asked for by Calc Gact [G].
    pub g_demand_g: f64,
    /// Radial G the arm achieves [G] (the paper's `G_act`).
    pub g_act_g: f64,
    /// `G_lead` from the stick [G].
    pub g_lead_g: f64,
    /// Arm yaw rate `Omega` [rad/s].
    pub omega_rad_s: f64,
    /// Arm yaw acceleration [rad/s^2].
    pub omega_dot_rad_s2: f64,
    /// True alignment angle `atan(a_R / g)` [rad].
    pub theta_true_rad: f64,
    /// CAZ half-width at `G_act` [rad].
    pub caz_rad: f64,
    /// The yaw follower's state after this sample (`x` = `Omega`, `v` = `dOmega/dt`).
    pub yaw: LimiterState,
    /// The tilt follower's state before this sample (`x` = cabin angle [rad], `v` = rate).
    pub cabin: LimiterState,
}

/// What a filter returns each sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterOutput {
    /// Cabin tilt command for the tilt drive [rad].
    pub theta_cmd_rad: f64,
    /// COHAM family: `G_maxunf` [G] (others: `G_act`).
    pub g_max_unf_g: f64,
    /// COHAM family: `G_max` after LP2 [G] (others: `G_act`).
    pub g_max_filt_g: f64,
    /// [`crate::flags`] bits the filter raises.
    pub flags: u32,
}

impl FilterOutput {
    /// A command with no COHAM diagnostics (they read `G_act`).
    pub fn command(theta_cmd_rad: f64, input: &FilterInput, flags: u32) -> Self {
        FilterOutput {
            theta_cmd_rad,
            g_max_unf_g: input.g_act_g,
            g_max_filt_g: input.g_act_g,
            flags,
        }
    }
}

/// A cueing filter: built once for a sample time, stepped once per sample.
pub trait Filter: Sized {
    /// Its state, with physical meaning, copied into and out of [`crate::CueState`].
    type State: Copy;

    /// The config section(s) it is built from (`()` for none, a reference to its section, or a
    /// tuple of references when it is built on another filter).
    type Config<'a>;

    /// Validate its section(s) and build for the context (all single-field ranges are checked
    /// against their declarations; what `try_build` adds are the rules between fields).
    fn try_build(config: Self::Config<'_>, cx: &BuildContext<'_>) -> Result<Self, ConfigError>;

    /// Equilibrium for a constant input: the state, and the command at rest.
    fn steady(&self, input: &FilterInput) -> (Self::State, f64);

    /// One sample. Cannot fail, does not allocate, returns a finite command for finite input.
    fn step(&self, state: &mut Self::State, input: &FilterInput) -> FilterOutput;
}

/// Declares [`FilterKind`], [`AnyFilter`] and [`AnyFilterState`] from one list of
/// `Variant(Type, "name", [sections], "doc")`, so the set of filters is written once; `sections`
/// are the fields of [`Sections`] the filter is built from, in the order of its
/// [`Filter::Config`].
macro_rules! filter_set {
    (@sections $s:ident, []) => { () };
    (@sections $s:ident, [$one:ident]) => { $s.$one };
    (@sections $s:ident, [$($sec:ident),+]) => { ($($s.$sec),+) };
    ($($variant:ident($ty:ty, $name:literal, [$($sec:ident),*], $doc:literal)),+ $(,)?) => {
        /// Which filter the cueing runs.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(u8)]
        pub enum FilterKind {
            $(#[doc = $doc] $variant,)+
        }

        impl FilterKind {
            /// Every filter, in id order (the id is the index; it is also the C ABI's id).
            pub const ALL: &'static [FilterKind] = &[$(FilterKind::$variant),+];
            /// Their names, in id order.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The name [`FilterKind::from_name`] accepts.
            pub const fn name(&self) -> &'static str {
                Self::NAMES[*self as usize]
            }

            /// The filter with id `index`, if any.
            pub fn from_index(index: usize) -> Option<Self> {
                Self::ALL.get(index).copied()
            }

            /// Parse a name of [`FilterKind::NAMES`], or `"rm"` for Rocket Man.
            pub fn from_name(name: &str) -> Option<Self> {
                if name == "rm" {
                    return Some(FilterKind::RocketMan);
                }
                Self::NAMES.iter().position(|n| *n == name).and_then(Self::from_index)
            }

            /// This filter's bit in a filter mask (see [`crate::columns::Column::filters`]).
            pub const fn bit(&self) -> u32 {
                1 << (*self as u32)
            }
        }

        impl Choice for FilterKind {
            const NAMES: &'static [&'static str] = &[$($name),+];
            fn index(self) -> usize {
                self as usize
            }
            fn from_index(index: usize) -> Option<Self> {
                FilterKind::from_index(index)
            }
        }

        /// A built filter of any kind. (As large as the largest filter: no heap in the core, so
        /// no boxing; a host allocates one fixed-size instance.)
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(clippy::large_enum_variant)]
        pub enum AnyFilter {
            $(#[doc = $doc] $variant($ty),)+
        }

        /// The state of an [`AnyFilter`] (as large as the largest filter's, see above).
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(clippy::large_enum_variant)]
        pub enum AnyFilterState {
            $(#[doc = $doc] $variant(<$ty as Filter>::State),)+
        }

        impl AnyFilter {
            /// Build the filter `kind` from its sections and the context.
            pub fn try_build(
                kind: FilterKind,
                sections: &Sections<'_>,
                cx: &BuildContext<'_>,
            ) -> Result<Self, ConfigError> {
                Ok(match kind {
                    $(FilterKind::$variant => AnyFilter::$variant(
                        <$ty>::try_build(filter_set!(@sections sections, [$($sec),*]), cx)?
                    ),)+
                })
            }

            /// Which filter this is.
            pub const fn kind(&self) -> FilterKind {
                match self {
                    $(AnyFilter::$variant(_) => FilterKind::$variant,)+
                }
            }

            /// Equilibrium state and command for a constant input.
            pub fn steady(&self, input: &FilterInput) -> (AnyFilterState, f64) {
                match self {
                    $(AnyFilter::$variant(f) => {
                        let (s, cmd) = f.steady(input);
                        (AnyFilterState::$variant(s), cmd)
                    })+
                }
            }

            /// One sample. A state of another kind (a host mixing up instances) is replaced by
            /// this filter's equilibrium first, so the step still cannot fail.
            #[inline]
            pub fn step(&self, state: &mut AnyFilterState, input: &FilterInput) -> FilterOutput {
                match (self, &mut *state) {
                    $((AnyFilter::$variant(f), AnyFilterState::$variant(s)) => f.step(s, input),)+
                    _ => {
                        *state = self.steady(input).0;
                        self.step(state, input)
                    }
                }
            }
        }
    };
}

filter_set! {
    RocketMan(RocketMan, "rocketman", [], "Conventional cueing: the cabin follows the true alignment angle."),
    Coham(Coham, "coham", [coham], "COHAM: lead, then lag, the true angle within the Coherent Alignment Zone (the paper)."),
    CohamSmooth(CohamSmooth, "coham-smooth", [coham_smooth], "COHAM with a smooth lookup and drive-aware shaping that keeps the cabin inside the CAZ."),
    Predictive(Predictive, "predictive", [predictive, coham_smooth], "Receding-horizon optimisation of the cabin path on a forecast of the true angle."),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for (i, k) in FilterKind::ALL.iter().enumerate() {
            assert_eq!(*k as usize, i);
            assert_eq!(FilterKind::from_name(k.name()), Some(*k));
        }
        assert_eq!(FilterKind::from_name("rm"), Some(FilterKind::RocketMan));
        assert_eq!(FilterKind::from_name("washout"), None);
    }
}
