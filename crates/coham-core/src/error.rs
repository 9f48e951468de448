//! Configuration errors: small `Copy` values that name the field (with its unit) at fault.
//!
//! A leaf: the message, which also states the field's accepted range, is printed by
//! [`crate::config`], where every field is declared (`impl Display for ConfigError`).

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
