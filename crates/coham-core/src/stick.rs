//! "Calc G-lead": F-16 pitch stick force [lbf, positive = aft/pull] -> commanded incremental
//! `Nz` [G], and from it `G_lead` through Calc Gact.
//!
//! The F-16 flight control law commands normal acceleration, so the stick leads `Nz` (~1 s in
//! the paper's recordings). The default stick law is **ours** (public models disagree; see
//! docs/physics.md §4, TP-1538 lineage): piecewise linear, aft 0 G at the 2 lbf breakout rising to
//! +8 G incremental at 32 lbf; forward 0 G at -1 lbf to -4 G incremental at -17 lbf; clamped to
//! +8/-4 G incremental. The same table drives the aircraft's control law (closed-loop simulation),
//! so cueing and aircraft can never disagree on what the stick commands.

use crate::gscale;
use crate::ranges::Range;
use crate::schema::TableField;
use crate::table::Table;

/// Config field name of the stick-law table.
pub const FIELD: &str = "stick_law";

/// Section `[stick_law]`: its two lists, their ranges and meaning.
pub const TABLE: TableField = TableField {
    section: FIELD,
    x_name: "stick_pitch_lbf",
    y_name: "nz_incremental_g",
    doc: "Calc G-lead's stick law: pitch stick [lbf, + aft] -> incremental Nz [G].",
    x_range: Range::closed(-1000.0, 1000.0).named("stick_law.stick_pitch_lbf", "lbf"),
    y_range: Range::closed(-20.0, 20.0).named("stick_law.nz_incremental_g", "G"),
};

/// The default stick law: `(stick_pitch_lbf, nz_incremental_g)`.
pub fn default_table() -> Table {
    Table::from_points([(-17.0, -4.0), (-1.0, 0.0), (2.0, 0.0), (32.0, 8.0)], FIELD)
}

/// Commanded incremental `Nz` [G] for a pitch stick force [lbf].
#[inline]
pub fn nz_incremental_g(stick_law: &Table, stick_pitch_lbf: f64) -> f64 {
    stick_law.eval(stick_pitch_lbf)
}

/// Commanded `Nz` [G] in level flight: `1 G + incremental`.
#[inline]
pub fn nz_command_g(stick_law: &Table, stick_pitch_lbf: f64) -> f64 {
    1.0 + nz_incremental_g(stick_law, stick_pitch_lbf)
}

/// `G_lead` [G]: the simulator G-level the stick asks for, through the same Calc Gact scaling.
#[inline]
pub fn g_lead_g(stick_law: &Table, g_scale: &Table, stick_pitch_lbf: f64) -> f64 {
    gscale::g_demand_g(g_scale, nz_command_g(stick_law, stick_pitch_lbf))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_law_breakouts_and_limits() {
        let s = default_table();
        assert_eq!(nz_incremental_g(&s, 0.0), 0.0);
        assert_eq!(nz_incremental_g(&s, 2.0), 0.0);
        assert_eq!(nz_incremental_g(&s, 17.0), 4.0);
        assert_eq!(nz_incremental_g(&s, 32.0), 8.0);
        assert_eq!(nz_incremental_g(&s, 60.0), 8.0, "+8 G incremental limit");
        assert_eq!(nz_incremental_g(&s, -1.0), 0.0);
        assert_eq!(nz_incremental_g(&s, -9.0), -2.0);
        assert_eq!(nz_incremental_g(&s, -40.0), -4.0, "-4 G incremental limit");
        let g = gscale::default_table();
        assert_eq!(
            g_lead_g(&s, &g, 32.0),
            3.0,
            "full aft stick = 9 G = simulator maximum"
        );
        assert_eq!(g_lead_g(&s, &g, 0.0), 1.4, "stick free = 1 G = baseline");
    }
}
