//! The Coherent Alignment Zone (CAZ): how far the cabin may be from true alignment without the
//! pilot perceiving it. The paper uses a static 5 deg (from an earlier tilt-detection study:
//! thresholds about 5 deg in pitch, 4 deg in roll) and recommends a G-dependent zone; here it is
//! a piecewise-linear table of the half-width against the simulator G-level, clamped at its
//! ends, evaluated at `G_act`. The default is 5 deg at every G, the paper's CAZ.

use crate::error::ConfigError;
use crate::ranges::Range;
use crate::schema::{TableField, Validate, Visitor};
use crate::table::Table;
use crate::RAD_PER_DEG;

/// Config field name of the CAZ table.
pub const FIELD: &str = "caz";

/// Section `[caz]`: its two lists, their ranges and meaning.
pub const TABLE: TableField = TableField {
    section: FIELD,
    x_name: "g_sim_g",
    y_name: "half_width_deg",
    doc: "CAZ half-width [deg] against the simulator G-level [G] (clamped piecewise-linear).",
    x_range: Range::closed(0.0, 20.0).named("caz.g_sim_g", "G"),
    y_range: Range::closed(0.1, HALF_WIDTH_MAX_DEG).named("caz.half_width_deg", "deg"),
};

/// The CAZ table (section `[caz]`): `g_sim_g` [G] -> `half_width_deg` [deg].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CazConfig {
    /// Half-width against the simulator G-level.
    pub table: Table,
}

impl Default for CazConfig {
    /// 5 deg at every G (the paper's static CAZ).
    fn default() -> Self {
        CazConfig {
            table: Table::from_points([(1.0, 5.0), (3.0, 5.0)], FIELD),
        }
    }
}

/// Largest accepted half-width [deg]: beyond it "unperceived" has no meaning.
pub const HALF_WIDTH_MAX_DEG: f64 = 45.0;

impl CazConfig {
    /// The schema of section `[caz]`.
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        v.table(&TABLE, &mut self.table)
    }

    /// The narrowest half-width of the table [deg].
    pub fn min_half_width_deg(&self) -> f64 {
        self.table.ys().iter().fold(f64::INFINITY, |m, &y| m.min(y))
    }

    /// Validate (every point inside [`TABLE`]'s ranges) and convert to radians.
    pub fn try_build(&self) -> Result<Caz, ConfigError> {
        let mut copy = *self;
        copy.visit(&mut Validate)?;
        let ys = self.table.ys();
        let mut rad = [0.0; crate::table::TABLE_MAX_POINTS];
        for (r, &y) in rad.iter_mut().zip(ys) {
            *r = y * RAD_PER_DEG;
        }
        let table = Table::try_new(self.table.xs(), &rad[..ys.len()], "caz.half_width_deg")?;
        let first = table.ys()[0];
        Ok(Caz {
            table,
            constant: table.ys().iter().all(|&y| y == first).then_some(first),
        })
    }
}

/// The built CAZ, in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caz {
    table: Table,
    /// The half-width when the table is flat (the paper's static CAZ): no lookup per sample.
    constant: Option<f64>,
}

impl Caz {
    /// Half-width [rad] at the simulator G-level `g_sim_g`.
    #[inline]
    pub fn half_width_rad(&self, g_sim_g: f64) -> f64 {
        match self.constant {
            Some(c) => c,
            None => self.table.eval(g_sim_g),
        }
    }
}
