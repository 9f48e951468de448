//! "Calc Gact": aircraft normal load factor `Nz` [G] -> simulator G-level `G_act` [G].
//!
//! The paper maps the F-16 model's 1-9 G onto Desdemona's 1.4-3 G "keeping the timing of the
//! onset". Default: linear from aircraft `[1, 9]` G to simulator `[1.4, 3.0]` G, clamped, so
//! anything below 1 G stays at the 1.4 G baseline. Any piecewise-linear [`Table`] may replace it.

use crate::ranges::Range;
use crate::schema::TableField;
use crate::table::Table;

/// Config field name of the G-scaling table.
pub const FIELD: &str = "g_scale";

/// Section `[g_scale]`: its two lists, their ranges and meaning.
pub const TABLE: TableField = TableField {
    section: FIELD,
    x_name: "nz_g",
    y_name: "g_sim_g",
    doc: "Calc Gact: aircraft Nz [G] -> simulator G [G] (clamped piecewise-linear).",
    x_range: Range::closed(-1000.0, 1000.0).named("g_scale.nz_g", "G"),
    y_range: Range::closed(1.0, 20.0).named("g_scale.g_sim_g", "G"),
};

/// The default Calc Gact table: `(nz_g, g_sim_g)` = `(1, 1.4)`, `(9, 3.0)`.
pub fn default_table() -> Table {
    Table::from_points([(1.0, 1.4), (9.0, 3.0)], FIELD)
}

/// The simulator G-level the aircraft's `nz_g` asks for, through `table` (clamped): what
/// the output calls `g_demand_g`. The arm's drive turns it into the `G_act` it achieves.
#[inline]
pub fn g_demand_g(table: &Table, nz_g: f64) -> f64 {
    table.eval(nz_g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_maps_the_papers_ranges() {
        let t = default_table();
        assert_eq!(g_demand_g(&t, 1.0), 1.4);
        assert_eq!(g_demand_g(&t, 9.0), 3.0);
        assert_eq!(g_demand_g(&t, 5.0), 2.2);
        assert_eq!(g_demand_g(&t, -2.0), 1.4, "below 1 G stays at the baseline");
        assert_eq!(
            g_demand_g(&t, 12.0),
            3.0,
            "clamped at the simulator maximum"
        );
    }
}
