//! The cueing filters: each turns what the arm does (and what the stick predicts) into a cabin
//! tilt command, between the yaw drive and the tilt drive of [`crate::Cue`].
//!
//! Every filter implements [`Filter`], in the style of the idsp blocks: plain-data config ->
//! `try_build(its section(s), &BuildContext)` (all validation and discretisation) ->
//! `step(&self, &mut State, &FilterInput) -> FilterOutput`, which cannot fail and does not
//! allocate, plus `steady` for a run that starts trimmed. A filter sees only its own section(s)
//! and the [`BuildContext`] (the sample time, the platform, the CAZ, the arm's two tables), never
//! the whole configuration. [`AnyFilter`] is the closed set the cueing can run, chosen at run
//! time by [`FilterKind`]; adding a filter means a module here, an entry in [`filter_set!`]'s
//! list and, if it has one, its config section in [`crate::CueConfig`] and [`Sections`]
//! (docs/extending.md, docs/extending-filters.md).
//!
//! **The filter registry.** [`filter_set!`]'s list is the one declaration of each filter: its
//! name and aliases, how figures and tables name it, its column prefix, the config sections of
//! its own that its build reads, the study conditions that name it, whether it is one of the
//! paper's algorithms as written, whether it states guarantees, and its doc
//! ([`FilterInfo`], [`FilterKind::INFO`]). The bindings expose it (`coham._core.filters()`), and
//! the Python package, the CLI, the sweeps, the experiment tools, the bound and the figures read
//! it instead of lists of their own.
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
    /// tuple of references when it is built on another filter): those its registry entry lists
    /// as `sections`, in that order.
    type Config<'a>;

    /// Validate its section(s) and build for the context (all single-field ranges are checked
    /// against their declarations; what `try_build` adds are the rules between fields).
    fn try_build(config: Self::Config<'_>, cx: &BuildContext<'_>) -> Result<Self, ConfigError>;

    /// Equilibrium for a constant input: the state, and the command at rest.
    fn steady(&self, input: &FilterInput) -> (Self::State, f64);

    /// One sample. Cannot fail, does not allocate, returns a finite command for finite input.
    fn step(&self, state: &mut Self::State, input: &FilterInput) -> FilterOutput;
}

/// One filter's entry in the registry: what the rest of the toolkit needs to know of it, declared
/// once in [`filter_set!`]'s list ([`FilterKind::INFO`], in id order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FilterInfo {
    /// The filter.
    pub kind: FilterKind,
    /// Its name, as config files, the CLI, provenance and the C ABI spell it.
    pub name: &'static str,
    /// Other names [`FilterKind::from_name`] accepts (`rm` for Rocket Man).
    pub aliases: &'static [&'static str],
    /// How figures, legends and tables name it.
    pub label: &'static str,
    /// Its column prefix where one table holds several filters' runs (`coham simulate`:
    /// `rm_theta_cabin_deg`), also its key in a simulation's summary.
    pub prefix: &'static str,
    /// The config sections of its own that its build reads (beyond those every filter's cue
    /// reads: a section no filter lists here, such as `[platform]` or `[caz]`, applies to every
    /// filter). A sweep crosses a field of such a section only with the filters that list it.
    pub sections: &'static [&'static str],
    /// The study conditions of `coham experiment` that name it (a round of condition `rm` is
    /// cued with Rocket Man); each condition names one filter.
    pub conditions: &'static [&'static str],
    /// One of the paper's algorithms as written: `conditioning.mode = "auto"` leaves its input
    /// unconditioned ("paper mode"; the golden cases reproduce the paper's numbers).
    pub paper: bool,
    /// It states guarantees on a limited platform (cabin inside the CAZ where Rocket Man can
    /// follow the arm, drive limits kept, no chatter), which `coham corpus score` checks.
    pub guaranteed: bool,
    /// What it does, in one sentence.
    pub doc: &'static str,
}

/// The names [`FilterKind::from_name`] accepts, for messages and help:
/// `rocketman (or rm), coham, coham-smooth, predictive`.
#[derive(Clone, Copy, Debug)]
pub struct AcceptedNames;

impl core::fmt::Display for AcceptedNames {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (i, info) in FilterKind::INFO.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(info.name)?;
            for (j, alias) in info.aliases.iter().enumerate() {
                f.write_str(if j == 0 { " (or " } else { ", " })?;
                f.write_str(alias)?;
            }
            if !info.aliases.is_empty() {
                f.write_str(")")?;
            }
        }
        Ok(())
    }
}

/// Declares [`FilterKind`] with its registry ([`FilterInfo`]), [`AnyFilter`] and
/// [`AnyFilterState`] from one list of entries
/// `Variant(Type) { name, aliases, label, prefix, sections, conditions, paper, guaranteed, doc }`,
/// so each filter is declared once. `sections` are fields of [`Sections`] (its own sections,
/// and those of a filter it is built on), in the order of its [`Filter::Config`]: the build is
/// handed exactly those.
macro_rules! filter_set {
    (@sections $s:ident, []) => { () };
    (@sections $s:ident, [$one:ident]) => { $s.$one };
    (@sections $s:ident, [$($sec:ident),+]) => { ($($s.$sec),+) };
    ($($variant:ident($ty:ty) {
        name: $name:literal,
        aliases: [$($alias:literal),* $(,)?],
        label: $label:literal,
        prefix: $prefix:literal,
        sections: [$($section:ident),* $(,)?],
        conditions: [$($condition:literal),* $(,)?],
        paper: $paper:literal,
        guaranteed: $guaranteed:literal,
        doc: $doc:literal $(,)?
    }),+ $(,)?) => {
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
            /// The registry: every filter's entry, in id order.
            pub const INFO: &'static [FilterInfo] = &[$(FilterInfo {
                kind: FilterKind::$variant,
                name: $name,
                aliases: &[$($alias),*],
                label: $label,
                prefix: $prefix,
                sections: &[$(stringify!($section)),*],
                conditions: &[$($condition),*],
                paper: $paper,
                guaranteed: $guaranteed,
                doc: $doc,
            }),+];

            /// This filter's entry in the registry.
            pub const fn info(&self) -> &'static FilterInfo {
                &Self::INFO[*self as usize]
            }

            /// The name [`FilterKind::from_name`] accepts.
            pub const fn name(&self) -> &'static str {
                Self::NAMES[*self as usize]
            }

            /// The filter with id `index`, if any.
            pub fn from_index(index: usize) -> Option<Self> {
                Self::ALL.get(index).copied()
            }

            /// Parse a name of [`FilterKind::NAMES`] or an alias of the registry (`"rm"` for
            /// Rocket Man), ignoring ASCII case (`"COHAM"`, `"RM"`): the one place a filter's
            /// name is resolved.
            pub fn from_name(name: &str) -> Option<Self> {
                Self::INFO
                    .iter()
                    .find(|i| {
                        i.name.eq_ignore_ascii_case(name)
                            || i.aliases.iter().any(|a| a.eq_ignore_ascii_case(name))
                    })
                    .map(|i| i.kind)
            }

            /// The accepted names and aliases, for messages (`rocketman (or rm), coham, ...`).
            pub const fn accepted() -> AcceptedNames {
                AcceptedNames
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
                        <$ty>::try_build(filter_set!(@sections sections, [$($section),*]), cx)?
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
    RocketMan(RocketMan) {
        name: "rocketman",
        aliases: ["rm"],
        label: "Rocket Man",
        prefix: "rm",
        sections: [],
        conditions: ["rm"],
        paper: true,
        guaranteed: false,
        doc: "Conventional cueing: the cabin follows the true alignment angle.",
    },
    Coham(Coham) {
        name: "coham",
        aliases: [],
        label: "COHAM",
        prefix: "coham",
        sections: [coham],
        conditions: ["coham"],
        paper: true,
        guaranteed: false,
        doc: "COHAM: lead, then lag, the true angle within the Coherent Alignment Zone (the paper).",
    },
    CohamSmooth(CohamSmooth) {
        name: "coham-smooth",
        aliases: [],
        label: "COHAM-smooth",
        prefix: "smooth",
        sections: [coham_smooth],
        conditions: ["smooth"],
        paper: false,
        guaranteed: true,
        doc: "COHAM with a smooth lookup and drive-aware shaping that keeps the cabin inside the CAZ.",
    },
    Predictive(Predictive) {
        name: "predictive",
        aliases: [],
        label: "predictive",
        prefix: "predictive",
        // Its own section, and coham-smooth's: it builds coham-smooth (its fallback and start)
        // and takes the tube guard's margin and lead threshold from it.
        sections: [predictive, coham_smooth],
        conditions: ["predictive"],
        paper: false,
        guaranteed: true,
        doc: "Receding-horizon optimisation of the cabin path on a forecast of the true angle.",
    },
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
        assert_eq!(FilterKind::from_name("RM"), Some(FilterKind::RocketMan));
        assert_eq!(
            FilterKind::from_name("COHAM-Smooth"),
            Some(FilterKind::CohamSmooth)
        );
        assert_eq!(
            FilterKind::from_name("Predictive"),
            Some(FilterKind::Predictive)
        );
        for info in FilterKind::INFO {
            assert!(
                !info.conditions.is_empty(),
                "{} has no study condition",
                info.name
            );
        }
        assert_eq!(FilterKind::from_name("washout"), None);
    }

    /// Every entry in id order; every name and alias resolves to its filter and is unique among
    /// all names and aliases; labels, prefixes and conditions are unique too.
    #[test]
    fn the_registry_round_trips_and_its_names_are_unique() {
        assert_eq!(FilterKind::INFO.len(), FilterKind::ALL.len());
        let mut spellings: [&str; 32] = [""; 32];
        let mut n = 0;
        for (i, info) in FilterKind::INFO.iter().enumerate() {
            assert_eq!(info.kind as usize, i);
            assert_eq!(info.kind.info(), info);
            assert_eq!(info.name, FilterKind::NAMES[i]);
            for s in core::iter::once(&info.name).chain(info.aliases) {
                assert_eq!(FilterKind::from_name(s), Some(info.kind), "{s}");
                assert!(!spellings[..n].contains(s), "{s} names two filters");
                spellings[n] = s;
                n += 1;
            }
            for other in &FilterKind::INFO[..i] {
                assert_ne!(info.label, other.label);
                assert_ne!(info.prefix, other.prefix);
                for c in info.conditions {
                    assert!(
                        !other.conditions.contains(c),
                        "condition {c} names two filters"
                    );
                }
            }
            assert!(!info.label.is_empty() && !info.doc.is_empty());
            // A prefix is an identifier (`rm_theta_cabin_deg`), not the start of another one.
            assert!(info
                .prefix
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b == b'_'));
        }
    }

    #[test]
    fn accepted_names_list_names_and_aliases() {
        struct Buf([u8; 128], usize);
        impl core::fmt::Write for Buf {
            fn write_str(&mut self, s: &str) -> core::fmt::Result {
                self.0[self.1..self.1 + s.len()].copy_from_slice(s.as_bytes());
                self.1 += s.len();
                Ok(())
            }
        }
        let mut b = Buf([0; 128], 0);
        core::fmt::write(&mut b, format_args!("{}", FilterKind::accepted())).unwrap();
        assert_eq!(
            core::str::from_utf8(&b.0[..b.1]).unwrap(),
            "rocketman (or rm), coham, coham-smooth, predictive"
        );
    }
}
