//! The whole configuration of the cueing, in the units people write (deg, G, m, s), and its
//! schema (see [`crate::schema`]): one `visit` per section lists its fields once.
//!
//! TOML layout (every section optional): top-level `filter`, then `[platform]`, `[g_scale]`,
//! `[stick_law]`, `[caz]`, `[coham]`, `[coham_smooth]`, `[predictive]`, `[input_limits]`,
//! `[conditioning]`.

use crate::caz::CazConfig;
use crate::conditioning::ConditioningConfig;
use crate::filters::{CohamConfig, CohamSmoothConfig, FilterKind, PredictiveConfig};
use crate::platform::PlatformConfig;
use crate::schema::{number, ChoiceField, TableField, Visitor};
use crate::table::Table;
use crate::{gscale, stick};

/// What counts as a plausible input sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputLimits {
    /// Lowest plausible aircraft `Nz` [G].
    pub nz_min_g: f64,
    /// Highest plausible aircraft `Nz` [G].
    pub nz_max_g: f64,
    /// Largest plausible |pitch stick force| [lbf].
    pub stick_pitch_abs_max_lbf: f64,
    /// How long a fault is bridged by holding the last valid input before the cueing ramps to
    /// the safe input (1 G, stick free) [s].
    pub fault_hold_s: f64,
}

impl Default for InputLimits {
    /// `Nz` in [-5, 12] G (beyond any fighter's structural limits), |stick| <= 100 lbf (beyond the
    /// F-16's ~40 lbf full travel), hold 0.5 s. These are our choices, not the paper's.
    fn default() -> Self {
        InputLimits {
            nz_min_g: -5.0,
            nz_max_g: 12.0,
            stick_pitch_abs_max_lbf: 100.0,
            fault_hold_s: 0.5,
        }
    }
}

impl InputLimits {
    /// The schema of section `[input_limits]`.
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        const S: &str = "input_limits";
        number(
            v,
            S,
            "nz_min_g",
            "G",
            "Lowest plausible aircraft Nz.",
            &mut self.nz_min_g,
        )?;
        number(
            v,
            S,
            "nz_max_g",
            "G",
            "Highest plausible aircraft Nz.",
            &mut self.nz_max_g,
        )?;
        number(
            v,
            S,
            "stick_pitch_abs_max_lbf",
            "lbf",
            "Largest plausible |pitch stick force|.",
            &mut self.stick_pitch_abs_max_lbf,
        )?;
        number(v, S, "fault_hold_s", "s", "How long a bad input is bridged by the last valid one before the ramp to the safe state.", &mut self.fault_hold_s)
    }
}

/// Everything the cueing needs, in the units people write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CueConfig {
    /// Which filter runs.
    pub filter: FilterKind,
    /// The centrifuge.
    pub platform: PlatformConfig,
    /// Calc Gact: aircraft `Nz` [G] -> simulator G [G].
    pub g_scale: Table,
    /// Calc G-lead's stick law: pitch stick [lbf] -> incremental `Nz` [G].
    pub stick_law: Table,
    /// The Coherent Alignment Zone against G.
    pub caz: CazConfig,
    /// COHAM parameters (COHAM and `coham-smooth`).
    pub coham: CohamConfig,
    /// `coham-smooth` parameters.
    pub coham_smooth: CohamSmoothConfig,
    /// `predictive` parameters.
    pub predictive: PredictiveConfig,
    /// Input plausibility and fault handling.
    pub input_limits: InputLimits,
    /// Input conditioning (between the screening and Calc Gact).
    pub conditioning: ConditioningConfig,
}

impl Default for CueConfig {
    /// COHAM on Desdemona with the paper's parameters.
    fn default() -> Self {
        CueConfig {
            filter: FilterKind::Coham,
            platform: PlatformConfig::desdemona(),
            g_scale: gscale::default_table(),
            stick_law: stick::default_table(),
            caz: CazConfig::default(),
            coham: CohamConfig::default(),
            coham_smooth: CohamSmoothConfig::default(),
            predictive: PredictiveConfig::default(),
            input_limits: InputLimits::default(),
            conditioning: ConditioningConfig::default(),
        }
    }
}

impl CueConfig {
    /// The defaults of a platform preset (see [`PlatformConfig::PRESETS`]) running `filter`.
    pub fn preset(platform: &str, filter: FilterKind) -> Option<Self> {
        Some(CueConfig {
            filter,
            platform: PlatformConfig::preset(platform)?,
            ..CueConfig::default()
        })
    }

    /// Visit every field, section by section (the schema; see [`crate::schema`]).
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        let mut filter = self.filter as usize;
        v.choice(
            &ChoiceField {
                section: "",
                name: "filter",
                options: FilterKind::NAMES,
                doc: "The cueing filter.",
            },
            &mut filter,
        )?;
        self.filter = FilterKind::from_index(filter).unwrap_or(self.filter);
        self.platform.visit(v)?;
        v.table(
            &TableField {
                section: gscale::FIELD,
                x_name: "nz_g",
                y_name: "g_sim_g",
                doc: "Calc Gact: aircraft Nz [G] -> simulator G [G] (clamped piecewise-linear).",
            },
            &mut self.g_scale,
        )?;
        v.table(
            &TableField {
                section: stick::FIELD,
                x_name: "stick_pitch_lbf",
                y_name: "nz_incremental_g",
                doc: "Calc G-lead's stick law: pitch stick [lbf, + aft] -> incremental Nz [G].",
            },
            &mut self.stick_law,
        )?;
        self.caz.visit(v)?;
        self.coham.visit(v)?;
        self.coham_smooth.visit(v)?;
        self.predictive.visit(v)?;
        self.input_limits.visit(v)?;
        self.conditioning.visit(v)
    }
}
