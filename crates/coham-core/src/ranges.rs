//! The accepted range of a configuration field, as data: its bounds, whether each is inclusive,
//! whether `inf` is accepted and what it means ("no limit", "never"), whether the value must be a
//! whole number, and, in words, any condition that relates it to another field.
//!
//! Each field's range is declared once, on the field's line in its section
//! ([`section!`](crate::section)); a table's two lists carry theirs in its
//! [`TableField`](crate::schema::TableField). Everything that states or checks a range reads it
//! there:
//!
//! - [`CueConfig::validate`](crate::CueConfig::validate), called first by
//!   [`Cue::try_build`](crate::Cue::try_build), refuses a value outside its range naming the field
//!   ([`ConfigError::OutOfRange`] or [`ConfigError::NonFinite`]); the blocks' `try_build`s check
//!   only the relations between fields;
//! - the error text (`(accepted: 0.1 to 100 m)`) is the [`Range`] printed;
//! - `coham._core.config_schema()` gives each field's bounds and text, from which Python's
//!   `schema_table()` and `docs/configuration.md` (`tools/gen_config_doc.py`) are made;
//! - `tests/ranges.rs` generates the both-sides test from it (every bound: the value at it
//!   accepted with every output finite, its neighbour by one ulp outside refused naming the field),
//!   the property tests draw every field inside it, and the C ABI fuzz draws each bound, its
//!   neighbours, 1e-300 and subnormals.
//!
//! Ranges are physical: a frequency has a sensible lowest value, not "above 0" (below 1e-155 rad/s
//! an LP2's `wn^2` underflows and its coefficients become NaN).
//!
//! Written `Range::closed(min, max)` or `Range::at_least(min)`, with `.min_excl()` /
//! `.max_excl()` for an open end, `.inf("no limit")` where `inf` is accepted, `.whole()` for a
//! count and `.and("...")` for a relation to another field (checked in its block's `try_build`).

use core::fmt;

use crate::error::ConfigError;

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
    /// `[min, max]`, its field named by the section's declaration.
    pub const fn closed(min: f64, max: f64) -> Self {
        Range::new("", "", min, max)
    }
    /// At least `min`, any finite value above it (add `.inf(...)` to accept `inf`).
    pub const fn at_least(min: f64) -> Self {
        Range::new("", "", min, INF)
    }
    /// The same range for the field `field` in `unit` (what a section's declaration fills in;
    /// the schema's `"-"` for a pure number is stated as no unit).
    pub const fn named(mut self, field: &'static str, unit: &'static str) -> Self {
        self.field = field;
        let dimensionless = unit.len() == 1 && unit.as_bytes()[0] == b'-';
        self.unit = if dimensionless { "" } else { unit };
        self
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

/// The sample time's accepted range (not a config field: the host chooses it).
pub const DT_S: Range = Range::new("dt_s", "s", 1e-5, 1.0);

/// A table's accepted values in words: the shared rule and each list's range
/// (`2-16 finite points, ...; nz_g -1000 to 1000 G; g_sim_g 1 to 20 G`).
#[derive(Clone, Copy, Debug)]
pub struct TableRange {
    /// The table's section.
    pub section: &'static str,
    /// The x list's range.
    pub x: Range,
    /// The y list's range.
    pub y: Range,
}

impl fmt::Display for TableRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(TABLE_RULE)?;
        for r in [&self.x, &self.y] {
            let name = &r.field[self.section.len() + 1..];
            write!(f, "; {name} {r}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
