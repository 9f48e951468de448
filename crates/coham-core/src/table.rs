//! Fixed-capacity piecewise-linear table, clamped at both ends: the shape of "Calc Gact" and of
//! the stick law. No allocation: at most [`TABLE_MAX_POINTS`] points live inline.

use crate::error::{finite, ConfigError};

/// The most points a [`Table`] holds.
pub const TABLE_MAX_POINTS: usize = 16;

/// Are `a` and `b` the same, bit for bit (`-0.0` and `0.0` differ, as do NaNs of other bits)?
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A validated piecewise-linear function `y(x)`; outside `[x_first, x_last]` it holds the end
/// values (clamped interpolation, like `numpy.interp`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table {
    x: [f64; TABLE_MAX_POINTS],
    y: [f64; TABLE_MAX_POINTS],
    /// Slope of segment `i` (from point `i - 1` to `i`), precomputed so `eval` does not divide.
    slope: [f64; TABLE_MAX_POINTS],
    len: usize,
}

impl Table {
    /// The same table, bit for bit (`-0.0` and `0.0` differ)?
    pub(crate) fn same_bits(&self, other: &Table) -> bool {
        self.len == other.len
            && same_bits(&self.x, &other.x)
            && same_bits(&self.y, &other.y)
            && same_bits(&self.slope, &other.slope)
    }

    /// Build from `x` and `y` (same length, 2..=16 points, `x` strictly rising, all finite).
    /// `field` names the table in errors.
    pub fn try_new(x: &[f64], y: &[f64], field: &'static str) -> Result<Self, ConfigError> {
        if x.len() != y.len() || x.len() < 2 || x.len() > TABLE_MAX_POINTS {
            return Err(ConfigError::TableLength(field));
        }
        let mut table = Table {
            x: [0.0; TABLE_MAX_POINTS],
            y: [0.0; TABLE_MAX_POINTS],
            slope: [0.0; TABLE_MAX_POINTS],
            len: x.len(),
        };
        for i in 0..x.len() {
            table.x[i] = finite(x[i], field)?;
            table.y[i] = finite(y[i], field)?;
            if i > 0 {
                if x[i] <= x[i - 1] {
                    return Err(ConfigError::TableNotIncreasing(field));
                }
                table.slope[i] = (y[i] - y[i - 1]) / (x[i] - x[i - 1]);
                if !table.slope[i].is_finite() {
                    return Err(ConfigError::OutOfRange(field)); // x too close for its y step
                }
            }
        }
        Ok(table)
    }

    /// Like [`Table::try_new`] for a compile-time-known table; panics on a bad one (for defaults).
    pub(crate) fn from_points<const N: usize>(
        points: [(f64, f64); N],
        field: &'static str,
    ) -> Self {
        let mut x = [0.0; N];
        let mut y = [0.0; N];
        for (i, (px, py)) in points.iter().enumerate() {
            x[i] = *px;
            y[i] = *py;
        }
        match Table::try_new(&x, &y, field) {
            Ok(t) => t,
            Err(_) => panic!("invalid built-in table"),
        }
    }

    /// The x values.
    pub fn xs(&self) -> &[f64] {
        &self.x[..self.len]
    }

    /// The y values.
    pub fn ys(&self) -> &[f64] {
        &self.y[..self.len]
    }

    /// The smallest y value.
    pub fn y_min(&self) -> f64 {
        self.ys().iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The largest y value.
    pub fn y_max(&self) -> f64 {
        self.ys().iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// Evaluate with clamped linear interpolation. A NaN `x` yields the first y value (callers
    /// validate input first; this keeps the output finite regardless).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.len;
        if !(x > self.x[0]) {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let mut i = 1;
        while x > self.x[i] {
            i += 1;
        }
        self.y[i - 1] + self.slope[i] * (x - self.x[i - 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_clamps() {
        let t = Table::try_new(&[0.0, 1.0, 3.0], &[0.0, 10.0, 0.0], "t").unwrap();
        assert_eq!(t.eval(-1.0), 0.0);
        assert_eq!(t.eval(0.5), 5.0);
        assert_eq!(t.eval(2.0), 5.0);
        assert_eq!(t.eval(9.0), 0.0);
        assert_eq!(t.eval(f64::NAN), 0.0);
    }

    #[test]
    fn refuses_bad_tables_naming_the_field() {
        assert_eq!(
            Table::try_new(&[0.0], &[0.0], "g").unwrap_err(),
            ConfigError::TableLength("g")
        );
        assert_eq!(
            Table::try_new(&[0.0, 0.0], &[0.0, 1.0], "g").unwrap_err(),
            ConfigError::TableNotIncreasing("g")
        );
        assert_eq!(
            Table::try_new(&[0.0, f64::NAN], &[0.0, 1.0], "g").unwrap_err(),
            ConfigError::NonFinite("g")
        );
        // x values a subnormal apart: the slope overflows, so the table is refused.
        assert_eq!(
            Table::try_new(&[0.0, 5e-324], &[1.0, 40.0], "g").unwrap_err(),
            ConfigError::OutOfRange("g")
        );
        assert_eq!(
            Table::try_new(&[-1e300, 1e300], &[-1e300, 1e300], "g").map(|t| t.eval(0.0)),
            Ok(0.0)
        );
    }
}
