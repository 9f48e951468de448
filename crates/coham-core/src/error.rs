//! Configuration errors: small `Copy` values that name the field (with its unit) at fault.

use core::fmt;

/// Why a configuration was refused. Each variant carries the field name, unit suffix included,
/// as it is spelt in the Rust config, the Python dataclasses and the TOML files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// The field must be a finite number.
    NonFinite(&'static str),
    /// The field must be strictly positive (infinity allowed where noted).
    NonPositive(&'static str),
    /// The field is below its allowed minimum or above its maximum.
    OutOfRange(&'static str),
    /// Two fields are inconsistent (e.g. a minimum above a maximum); names the second one.
    Inconsistent(&'static str),
    /// A table needs at least two points and at most [`crate::table::TABLE_MAX_POINTS`].
    TableLength(&'static str),
    /// A table's x values must rise strictly.
    TableNotIncreasing(&'static str),
}

impl ConfigError {
    /// The field the error is about.
    pub const fn field(&self) -> &'static str {
        match *self {
            ConfigError::NonFinite(f)
            | ConfigError::NonPositive(f)
            | ConfigError::OutOfRange(f)
            | ConfigError::Inconsistent(f)
            | ConfigError::TableLength(f)
            | ConfigError::TableNotIncreasing(f) => f,
        }
    }

    /// What was expected of the field, in words.
    pub const fn expected(&self) -> &'static str {
        match *self {
            ConfigError::NonFinite(_) => "a finite number",
            ConfigError::NonPositive(_) => "a number greater than zero",
            ConfigError::OutOfRange(_) => "a value inside its documented range",
            ConfigError::Inconsistent(_) => "a value consistent with its paired minimum/maximum",
            ConfigError::TableLength(_) => "between 2 and 16 points",
            ConfigError::TableNotIncreasing(_) => "strictly increasing x values",
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "config field `{}`: expected {}",
            self.field(),
            self.expected()
        )?;
        match accepted_range(self.field()) {
            Some(range) => write!(f, " (accepted: {range})"),
            None => Ok(()),
        }
    }
}

/// The accepted range of every configuration field (and of the sample time `dt_s`), as stated
/// to users: in error messages, the README's configuration table and `config_schema()`. What
/// `Cue::try_build` accepts is this (every field has its range; each numeric bound is tested on
/// both sides in `tests/physics.rs`); the bounds keep every output finite (property-tested over
/// random configurations inside them, and fuzzed through the C ABI).
pub const RANGES: &[(&str, &str)] = &[
    ("dt_s", "1e-5 to 1 s"),
    ("platform.arm_radius_m", "0.1 to 100 m"),
    ("platform.head_offset_m", "-3 to 3 m"),
    ("platform.yaw_rate_max_deg_s", "> 0, or inf (no limit)"),
    ("platform.yaw_acc_max_deg_s2", "> 0, or inf (no limit)"),
    ("platform.yaw_jerk_max_deg_s3", "> 0, or inf (no limit)"),
    ("platform.tilt_min_deg", "finite, below tilt_max_deg"),
    ("platform.tilt_max_deg", "above tilt_min_deg"),
    ("platform.tilt_rate_max_deg_s", "> 0, or inf (no limit)"),
    ("platform.tilt_acc_max_deg_s2", "> 0, or inf (no limit)"),
    ("g_scale", "2-16 finite points, x rising strictly (finite slopes), |x| <= 1000, simulator G 1 to 20"),
    ("stick_law", "2-16 finite points, x rising strictly (finite slopes), |x| <= 1000, increments -20 to 20 G"),
    ("caz", "2-16 finite points, x rising strictly (finite slopes), half-widths above 0, at most 45 deg"),
    ("caz.half_width_deg", "above 0, at most 45 deg"),
    ("coham.g_floor_g", "above g_low_g, at most 20 G"),
    ("coham.g_low_g", "at least 1 G, below g_floor_g"),
    ("coham.lp2_damping", "above 0, at most 100"),
    ("coham.lp2_natural_freq_rad_s", "above 0, at most 1000 rad/s, and damping x frequency x dt_s <= 50"),
    ("coham_smooth.g_floor_g", "above g_low_g, at most 20 G"),
    ("coham_smooth.g_low_g", "at least 1 G, below g_floor_g"),
    ("coham_smooth.lp2_damping", "above 0, at most 100"),
    ("coham_smooth.lp2_natural_freq_rad_s", "above 0, at most 1000 rad/s, and damping x frequency x dt_s <= 50"),
    ("coham_smooth.soft_clamp_width_norm", "above 0, at most 1"),
    ("coham_smooth.deviation_filter_freq_rad_s", "above 0, at most 1000 rad/s, and frequency x dt_s <= 50"),
    ("coham_smooth.nominal_margin_deg", "0 or more, below the narrowest CAZ half-width"),
    ("coham_smooth.guard_margin_deg", "0 or more, below the narrowest CAZ half-width"),
    ("coham_smooth.acc_reserve_norm", "0 or more, below 0.95"),
    ("coham_smooth.lead_threshold_g", "above 0 G"),
    ("coham_smooth.return_after_s", "0 s or more, or inf (never)"),
    ("coham_smooth.return_rate_deg_s", "above 0 deg/s"),
    ("coham_smooth.restore_factor", "at least 1"),
    ("predictive.horizon_s", "above 0, at most 10 s, knots at most 0.2 s and at least dt_s apart"),
    ("predictive.knots", "a whole number 2 to 40, at most 0.2 s and at least dt_s apart"),
    ("predictive.replan_s", "above 0, at most the horizon less one knot spacing"),
    ("predictive.aircraft_natural_freq_rad_s", "above 0, at most 100 rad/s"),
    ("predictive.aircraft_damping", "above 0, at most 10"),
    ("predictive.stick_lead_s", "0 to 5 s"),
    ("predictive.stick_rate_tau_s", "above 0 s"),
    ("predictive.nz_rate_tau_s", "above 0 s"),
    ("predictive.rate_weight", "0 to 1e6; rate, acc and deviation weights not all 0"),
    ("predictive.peak_weight", "0 to 1e6"),
    ("predictive.acc_weight", "0 to 1e6"),
    ("predictive.deviation_weight", "0 to 1e6"),
    ("predictive.terminal_weight", "0 to 1e6"),
    ("predictive.tube_margin_deg", "0 or more, below the narrowest CAZ half-width"),
    ("predictive.acc_reserve_norm", "0 or more, below 0.95"),
    ("predictive.max_iterations", "a whole number 1 to 100"),
    ("input_limits.nz_min_g", "finite, below nz_max_g"),
    ("input_limits.nz_max_g", "finite, above nz_min_g"),
    ("input_limits.stick_pitch_abs_max_lbf", "above 0 lbf"),
    ("input_limits.fault_hold_s", "0 to 60 s"),
    ("conditioning.nz_cutoff_hz", "0.5 to 200 Hz, or inf (unfiltered); lowered to 40 % of the sample rate"),
    ("conditioning.stick_cutoff_hz", "0.5 to 200 Hz, or inf (unfiltered); lowered to 40 % of the sample rate"),
];

/// The accepted range of `field` (``section.name``, a table's section, or ``dt_s``), as stated
/// in [`RANGES`].
pub fn accepted_range(field: &str) -> Option<&'static str> {
    RANGES.iter().find(|(f, _)| *f == field).map(|(_, r)| *r)
}

/// Check that `value` is finite.
pub(crate) fn finite(value: f64, field: &'static str) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NonFinite(field))
    }
}

/// Check that `value` is finite and > 0.
pub(crate) fn positive(value: f64, field: &'static str) -> Result<f64, ConfigError> {
    if finite(value, field)? > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::NonPositive(field))
    }
}

/// Check that `value` is > 0, `+inf` meaning "no limit".
pub(crate) fn positive_or_inf(value: f64, field: &'static str) -> Result<f64, ConfigError> {
    if value.is_nan() {
        Err(ConfigError::NonFinite(field))
    } else if value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::NonPositive(field))
    }
}
