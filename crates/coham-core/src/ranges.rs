//! The accepted range of every configuration field, declared once, as data.
//!
//! [`RANGES`] holds one line per number field (and per list of a table, and the sample time
//! `dt_s`): its bounds, whether each is inclusive, whether `inf` is accepted and what it means
//! ("no limit", "never"), whether the value must be a whole number, and, in words, any condition
//! that relates it to another field. Everything that states or checks a range reads this table:
//!
//! - [`validate`], called first by [`Cue::try_build`](crate::Cue::try_build), refuses a value
//!   outside its range naming the field ([`ConfigError::OutOfRange`] or
//!   [`ConfigError::NonFinite`]); the blocks' own `try_build` checks come after it: the
//!   relations between fields, and their older single-field checks, now a second line that is
//!   never looser than the declaration (the generated test would find it);
//! - the error text (`(accepted: 0.1 to 100 m)`) is this table's [`Range`] printed;
//! - `coham._core.config_schema()` gives each field's bounds and text, from which Python's
//!   `schema_table()` and `docs/configuration.md` (`tools/gen_config_doc.py`) are made;
//! - `tests/ranges.rs` generates the both-sides test from it (every bound: the value at it
//!   accepted with every output finite, its neighbour by one ulp outside refused naming the field),
//!   and the C ABI fuzz draws each bound, its neighbours, 1e-300 and subnormals.
//!
//! Ranges are physical: a frequency has a sensible lowest value, not "above 0" (below 1e-155 rad/s
//! an LP2's `wn^2` underflows and its coefficients become NaN).
//!
//! **Adding a field**: add its `visit` line in its section (see [`crate::schema`]) and one line
//! here, e.g. `Range::new("section.name_unit", "unit", min, max)`, with `.min_excl()` /
//! `.max_excl()` for an open end, `.inf("no limit")` where `inf` is accepted, `.whole()` for a
//! count and `.and("...")` for a relation to another field (checked in its `try_build`). A test
//! fails while a schema field has no line here.

use core::fmt;

use crate::config::CueConfig;
use crate::error::ConfigError;
use crate::schema::{ChoiceField, NumberField, TableField, Visitor};
use crate::table::Table;

const INF: f64 = f64::INFINITY;

/// The accepted range of one field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The field's dotted name (`section.name`, `section.x_name` for a table's list, `dt_s`).
    pub field: &'static str,
    /// The unit as people write it (`""` for a pure number).
    pub unit: &'static str,
    /// Lowest accepted value (or the exclusive lower bound).
    pub min: f64,
    /// Whether `min` itself is accepted.
    pub min_inclusive: bool,
    /// Highest accepted value (or the exclusive upper bound); `inf` with `inf_means` empty: any
    /// finite value above `min`.
    pub max: f64,
    /// Whether `max` itself is accepted.
    pub max_inclusive: bool,
    /// What `inf` means where it is accepted (`"no limit"`, `"never"`); empty: refused.
    pub inf_means: &'static str,
    /// The value must be a whole number (a count).
    pub whole: bool,
    /// A condition relating the field to others, in words (checked by the block's `try_build`).
    pub and: &'static str,
}

impl Range {
    /// The closed range `[min, max]` of `field` in `unit`.
    pub const fn new(field: &'static str, unit: &'static str, min: f64, max: f64) -> Self {
        Range {
            field,
            unit,
            min,
            min_inclusive: true,
            max,
            max_inclusive: true,
            inf_means: "",
            whole: false,
            and: "",
        }
    }
    /// `min` itself refused.
    pub const fn min_excl(mut self) -> Self {
        self.min_inclusive = false;
        self
    }
    /// `max` itself refused.
    pub const fn max_excl(mut self) -> Self {
        self.max_inclusive = false;
        self
    }
    /// `inf` accepted, meaning `meaning` (`max` must be `inf`).
    pub const fn inf(mut self, meaning: &'static str) -> Self {
        self.inf_means = meaning;
        self
    }
    /// A whole number.
    pub const fn whole(mut self) -> Self {
        self.whole = true;
        self
    }
    /// A relation to other fields, in words.
    pub const fn and(mut self, relation: &'static str) -> Self {
        self.and = relation;
        self
    }

    /// Whether `value` lies in the range (the relations aside).
    pub fn accepts(&self, value: f64) -> bool {
        if value.is_nan() {
            return false;
        }
        if value == INF {
            return !self.inf_means.is_empty();
        }
        let above = if self.min_inclusive {
            value >= self.min
        } else {
            value > self.min
        };
        let below = if self.max == INF {
            value.is_finite()
        } else if self.max_inclusive {
            value <= self.max
        } else {
            value < self.max
        };
        above && below && (!self.whole || libm::trunc(value) == value)
    }

    /// Check `value`, naming the field: NaN and a refused `inf` are [`ConfigError::NonFinite`],
    /// anything else outside the range [`ConfigError::OutOfRange`].
    pub fn check(&self, value: f64) -> Result<f64, ConfigError> {
        if self.accepts(value) {
            Ok(value)
        } else if value.is_nan() || (value.is_infinite() && self.inf_means.is_empty()) {
            Err(ConfigError::NonFinite(self.field))
        } else {
            Err(ConfigError::OutOfRange(self.field))
        }
    }
}

/// A number as people write it: `100`, `0.95`, `1e-5`, `1e6`.
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = libm::fabs(self.0);
        if a != 0.0 && !(1e-3..1e5).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

impl fmt::Display for Range {
    /// The range in words, as errors and docs state it: `0.1 to 100 m`,
    /// `at least 1 deg/s, or inf (no limit)`, `above 0, at most 45 deg`, `a whole number 2 to 40`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sp = if self.unit.is_empty() { "" } else { " " };
        let u = self.unit;
        if self.whole {
            f.write_str("a whole number ")?;
        }
        let lo = if self.min_inclusive {
            "at least"
        } else {
            "above"
        };
        if self.max == INF {
            write!(f, "{lo} {}{sp}{u}", Num(self.min))?;
            if !self.inf_means.is_empty() {
                write!(f, ", or inf ({})", self.inf_means)?;
            }
        } else if self.min_inclusive && self.max_inclusive {
            write!(f, "{} to {}{sp}{u}", Num(self.min), Num(self.max))?;
        } else {
            let hi = if self.max_inclusive {
                "at most"
            } else {
                "below"
            };
            write!(f, "{lo} {}, {hi} {}{sp}{u}", Num(self.min), Num(self.max))?;
        }
        if !self.and.is_empty() {
            write!(f, "; {}", self.and)?;
        }
        Ok(())
    }
}

/// The rule every table shares (`Table::try_new`), in words.
pub const TABLE_RULE: &str = "2-16 finite points, x rising strictly (finite slopes)";

/// Every field's accepted range: one line per field (see the module's documentation).
#[rustfmt::skip]
pub const RANGES: &[Range] = &[
    Range::new("dt_s", "s", 1e-5, 1.0),
    Range::new("platform.arm_radius_m", "m", 0.1, 100.0),
    Range::new("platform.head_offset_m", "m", -3.0, 3.0),
    Range::new("platform.yaw_rate_max_deg_s", "deg/s", 1.0, INF).inf("no limit"),
    Range::new("platform.yaw_acc_max_deg_s2", "deg/s^2", 0.1, INF).inf("no limit"),
    Range::new("platform.yaw_jerk_max_deg_s3", "deg/s^3", 0.1, INF).inf("no limit"),
    Range::new("platform.tilt_min_deg", "deg", -360.0, 360.0).max_excl().and("below tilt_max_deg"),
    Range::new("platform.tilt_max_deg", "deg", -360.0, 360.0).min_excl().and("above tilt_min_deg"),
    Range::new("platform.tilt_rate_max_deg_s", "deg/s", 0.1, INF).inf("no limit"),
    Range::new("platform.tilt_acc_max_deg_s2", "deg/s^2", 0.1, INF).inf("no limit"),
    Range::new("g_scale.nz_g", "G", -1000.0, 1000.0),
    Range::new("g_scale.g_sim_g", "G", 1.0, 20.0),
    Range::new("stick_law.stick_pitch_lbf", "lbf", -1000.0, 1000.0),
    Range::new("stick_law.nz_incremental_g", "G", -20.0, 20.0),
    Range::new("caz.g_sim_g", "G", 0.0, 20.0),
    Range::new("caz.half_width_deg", "deg", 0.1, 45.0),
    Range::new("coham.g_floor_g", "G", 1.0, 20.0).min_excl().and("above g_low_g"),
    Range::new("coham.g_low_g", "G", 1.0, 20.0).max_excl().and("below g_floor_g"),
    Range::new("coham.lp2_damping", "", 0.05, 100.0),
    Range::new("coham.lp2_natural_freq_rad_s", "rad/s", 0.01, 1000.0).and("damping x frequency x dt_s <= 50"),
    Range::new("coham_smooth.g_floor_g", "G", 1.0, 20.0).min_excl().and("above g_low_g"),
    Range::new("coham_smooth.g_low_g", "G", 1.0, 20.0).max_excl().and("below g_floor_g"),
    Range::new("coham_smooth.lp2_damping", "", 0.05, 100.0),
    Range::new("coham_smooth.lp2_natural_freq_rad_s", "rad/s", 0.01, 1000.0).and("damping x frequency x dt_s <= 50"),
    Range::new("coham_smooth.soft_clamp_width_norm", "", 0.01, 1.0),
    Range::new("coham_smooth.deviation_filter_freq_rad_s", "rad/s", 0.1, 1000.0).and("frequency x dt_s <= 50"),
    Range::new("coham_smooth.nominal_margin_deg", "deg", 0.0, 45.0).max_excl().and("below the narrowest CAZ half-width"),
    Range::new("coham_smooth.guard_margin_deg", "deg", 0.0, 45.0).max_excl().and("below the narrowest CAZ half-width"),
    Range::new("coham_smooth.acc_reserve_norm", "", 0.0, 0.95).max_excl(),
    Range::new("coham_smooth.lead_threshold_g", "G", 0.001, 10.0),
    Range::new("coham_smooth.return_after_s", "s", 0.0, INF).inf("never"),
    Range::new("coham_smooth.return_rate_deg_s", "deg/s", 0.001, 100.0),
    Range::new("coham_smooth.restore_factor", "", 1.0, 1000.0),
    Range::new("predictive.horizon_s", "s", 0.1, 8.0).and("knots at most 0.2 s and at least dt_s apart"),
    Range::new("predictive.knots", "", 2.0, 40.0).whole().and("at most 0.2 s and at least dt_s apart"),
    Range::new("predictive.replan_s", "s", 0.001, INF).and("at most the horizon less one knot spacing"),
    Range::new("predictive.aircraft_natural_freq_rad_s", "rad/s", 0.1, 100.0),
    Range::new("predictive.aircraft_damping", "", 0.05, 10.0),
    Range::new("predictive.stick_lead_s", "s", 0.0, 5.0),
    Range::new("predictive.stick_rate_tau_s", "s", 0.001, 10.0),
    Range::new("predictive.nz_rate_tau_s", "s", 0.001, 10.0),
    Range::new("predictive.rate_weight", "", 0.0, 1e6).and("rate, acc and deviation weights not all 0"),
    Range::new("predictive.peak_weight", "", 0.0, 1e6),
    Range::new("predictive.acc_weight", "", 0.0, 1e6),
    Range::new("predictive.deviation_weight", "", 0.0, 1e6),
    Range::new("predictive.terminal_weight", "", 0.0, 1e6),
    Range::new("predictive.tube_margin_deg", "deg", 0.0, 45.0).max_excl().and("below the narrowest CAZ half-width"),
    Range::new("predictive.acc_reserve_norm", "", 0.0, 0.95).max_excl(),
    Range::new("predictive.max_iterations", "", 1.0, 100.0).whole(),
    Range::new("input_limits.nz_min_g", "G", -50.0, 50.0).max_excl().and("below nz_max_g"),
    Range::new("input_limits.nz_max_g", "G", -50.0, 50.0).min_excl().and("above nz_min_g"),
    Range::new("input_limits.stick_pitch_abs_max_lbf", "lbf", 1.0, 1000.0),
    Range::new("input_limits.fault_hold_s", "s", 0.0, 60.0),
    Range::new("conditioning.nz_cutoff_hz", "Hz", 0.5, INF).inf("unfiltered").and("lowered to 40 % of the sample rate"),
    Range::new("conditioning.stick_cutoff_hz", "Hz", 0.5, INF).inf("unfiltered").and("lowered to 40 % of the sample rate"),
];

/// The declared range of `field` (a dotted name as in [`RANGES`]).
pub fn find(field: &str) -> Option<&'static Range> {
    RANGES.iter().find(|r| r.field == field)
}

fn dotted_eq(r: &Range, section: &str, name: &str) -> bool {
    let f = r.field.as_bytes();
    f.len() == section.len() + 1 + name.len()
        && r.field.starts_with(section)
        && f[section.len()] == b'.'
        && r.field.ends_with(name)
}

fn find_in(section: &str, name: &str) -> Option<&'static Range> {
    RANGES.iter().find(|r| dotted_eq(r, section, name))
}

/// A table's accepted values in words: the shared rule and each list's range
/// (`2-16 finite points, ...; nz_g -1000 to 1000 G; g_sim_g 1 to 20 G`).
#[derive(Clone, Copy, Debug)]
pub struct TableRange {
    /// The table's section.
    pub section: &'static str,
    /// The x list's range.
    pub x: Option<&'static Range>,
    /// The y list's range.
    pub y: Option<&'static Range>,
}

impl fmt::Display for TableRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(TABLE_RULE)?;
        for r in [self.x, self.y].into_iter().flatten() {
            let name = &r.field[self.section.len() + 1..];
            write!(f, "; {name} {r}")?;
        }
        Ok(())
    }
}

/// The accepted values of the table in section `section`, if it is one.
pub fn table(section: &str) -> Option<TableRange> {
    let mut out = None;
    crate::schema::fields(|f| {
        if let crate::schema::Field::Table(t) = f {
            if t.section == section {
                out = Some(TableRange {
                    section: t.section,
                    x: find_in(t.section, t.x_name),
                    y: find_in(t.section, t.y_name),
                });
            }
        }
    });
    out
}

struct Validate;

impl Visitor for Validate {
    type Error = ConfigError;
    fn number(&mut self, f: &NumberField, value: &mut f64) -> Result<(), ConfigError> {
        match find_in(f.section, f.name) {
            Some(r) => r.check(*value).map(|_| ()),
            None => Ok(()), // every field has a line (a test); none to check here
        }
    }
    fn table(&mut self, f: &TableField, value: &mut Table) -> Result<(), ConfigError> {
        for (r, values) in [
            (find_in(f.section, f.x_name), value.xs()),
            (find_in(f.section, f.y_name), value.ys()),
        ] {
            if let Some(r) = r {
                for &v in values {
                    r.check(v)?;
                }
            }
        }
        Ok(())
    }
    fn choice(&mut self, _: &ChoiceField, _: &mut usize) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// Check every field of `config` against its declared range, in schema order; the first field
/// outside its range is named. (Relations between fields are the blocks' `try_build`s' to check.)
pub fn validate(config: &CueConfig) -> Result<(), ConfigError> {
    let mut copy = *config;
    copy.visit(&mut Validate)
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::format;

    #[test]
    fn ranges_print_as_people_write_them() {
        let t = |field: &str| format!("{}", find(field).unwrap());
        assert_eq!(t("platform.arm_radius_m"), "0.1 to 100 m");
        assert_eq!(t("dt_s"), "1e-5 to 1 s");
        assert_eq!(
            t("platform.yaw_rate_max_deg_s"),
            "at least 1 deg/s, or inf (no limit)"
        );
        assert_eq!(t("coham_smooth.acc_reserve_norm"), "at least 0, below 0.95");
        assert_eq!(
            t("predictive.knots"),
            "a whole number 2 to 40; at most 0.2 s and at least dt_s apart"
        );
        assert_eq!(
            t("predictive.replan_s"),
            "at least 0.001 s; at most the horizon less one knot spacing"
        );
        assert_eq!(
            t("predictive.rate_weight"),
            "0 to 1e6; rate, acc and deviation weights not all 0"
        );
        assert_eq!(
            format!("{}", table("g_scale").unwrap()),
            "2-16 finite points, x rising strictly (finite slopes); nz_g -1000 to 1000 G; g_sim_g 1 to 20 G"
        );
    }

    #[test]
    fn accepts_follows_each_bound_kind() {
        let r = Range::new("x", "", 0.0, 1.0).min_excl();
        assert!(!r.accepts(0.0) && r.accepts(f64::MIN_POSITIVE) && r.accepts(1.0));
        assert!(!r.accepts(1.0 + f64::EPSILON) && !r.accepts(f64::NAN));
        let r = Range::new("x", "", 1.0, INF).inf("no limit");
        assert!(r.accepts(INF) && r.accepts(f64::MAX) && !r.accepts(0.999));
        let r = Range::new("x", "", 1.0, INF);
        assert!(!r.accepts(INF) && r.accepts(f64::MAX));
        let r = Range::new("x", "", 1.0, 3.0).whole();
        assert!(r.accepts(2.0) && !r.accepts(2.5));
        assert_eq!(r.check(f64::NAN), Err(ConfigError::NonFinite("x")));
        assert_eq!(r.check(4.0), Err(ConfigError::OutOfRange("x")));
    }
}
