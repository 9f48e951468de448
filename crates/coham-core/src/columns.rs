//! The output schema: [`CueOutput`] (SI units, `#[repr(C)]`, what the C ABI returns) and
//! [`COLUMNS`], the one table of its columns from which the Python batch columns, the streaming
//! dicts, the simulation's logged columns and the README's column list are derived. Each column
//! has its edge name (degrees and G, as files and plots show them), its unit, the scale from the
//! core's SI value, which filters produce it, and what it means.

use crate::filters::FilterKind;
use crate::DEG_PER_RAD;

/// One output sample, SI units. Rates and accelerations are backward differences over `dt_s`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C)]
pub struct CueOutput {
    /// Simulator G-level asked for by Calc Gact [G].
    pub g_demand_g: f64,
    /// Radial G-level the arm achieves, `sqrt(1 + (a_R/g)^2)` [G]: the paper's `G_act`.
    pub g_act_g: f64,
    /// Total G-level with tangential acceleration, `GIA / g` [G].
    pub g_sim_g: f64,
    /// Centrifuge yaw rate [rad/s].
    pub omega_centrifuge_rad_s: f64,
    /// Centrifuge yaw acceleration [rad/s^2].
    pub omega_dot_centrifuge_rad_s2: f64,
    /// True alignment angle `atan(a_R / g)` [rad].
    pub theta_true_rad: f64,
    /// Filter command before the tilt follower [rad].
    pub theta_cmd_rad: f64,
    /// Cabin tilt sent to the platform [rad].
    pub theta_cabin_rad: f64,
    /// `theta_cabin - theta_true` [rad].
    pub mismatch_rad: f64,
    /// Cabin tilt rate [rad/s].
    pub cabin_rate_rad_s: f64,
    /// Cabin tilt acceleration [rad/s^2].
    pub cabin_acc_rad_s2: f64,
    /// Misalignment from tangential acceleration [rad] (sideways for pitch tilt, fore-aft for roll).
    pub a_t_misalignment_rad: f64,
    /// Holly's head angular acceleration, x (tilt axis) [rad/s^2].
    pub alpha_x_rad_s2: f64,
    /// Holly's head angular acceleration, y [rad/s^2].
    pub alpha_y_rad_s2: f64,
    /// Holly's head angular acceleration, z [rad/s^2].
    pub alpha_z_rad_s2: f64,
    /// Cross-coupled product `Omega theta_dot` [rad/s^2].
    pub coriolis_rad_s2: f64,
    /// `G_lead` from the stick [G].
    pub g_lead_g: f64,
    /// COHAM family: `G_maxunf` [G] (others: `G_act`).
    pub g_max_unf_g: f64,
    /// COHAM family: `G_max` after LP2 [G] (others: `G_act`).
    pub g_max_filt_g: f64,
    /// The filter's commanded deviation `theta_cmd - theta_true` [rad] (COHAM: `U_COHAM`).
    pub u_cmd_rad: f64,
    /// CAZ half-width at `G_act` [rad].
    pub caz_rad: f64,
    /// Head angular velocity, x (forward) [rad/s] ([`crate::head`]).
    pub omega_head_x_rad_s: f64,
    /// Head angular velocity, y (left) [rad/s].
    pub omega_head_y_rad_s: f64,
    /// Head angular velocity, z (up) [rad/s].
    pub omega_head_z_rad_s: f64,
    /// Specific force at the head, x (forward) [m/s^2] (`(0, 0, +g)` at rest).
    pub f_head_x_m_s2: f64,
    /// Specific force at the head, y (left) [m/s^2].
    pub f_head_y_m_s2: f64,
    /// Specific force at the head, z (up) [m/s^2].
    pub f_head_z_m_s2: f64,
    /// Aircraft `Nz` as the cueing used it [G]: screened (the last valid sample during a fault,
    /// the safe one after the hold) and conditioned ([`crate::conditioning`]).
    pub nz_cued_g: f64,
    /// Pitch stick force as the cueing used it [lbf] (screened and conditioned).
    pub stick_pitch_cued_lbf: f64,
    /// [`crate::flags`] bits.
    pub flags: u32,
}

impl CueOutput {
    /// Every f64 field in declaration order: `values()[i]` is [`COLUMNS`]`[i]`'s value in SI
    /// units (tested), for writers that read many columns per sample without a call per column.
    #[inline]
    pub fn values(&self) -> [f64; 29] {
        [
            self.g_demand_g,
            self.g_act_g,
            self.g_sim_g,
            self.omega_centrifuge_rad_s,
            self.omega_dot_centrifuge_rad_s2,
            self.theta_true_rad,
            self.theta_cmd_rad,
            self.theta_cabin_rad,
            self.mismatch_rad,
            self.cabin_rate_rad_s,
            self.cabin_acc_rad_s2,
            self.a_t_misalignment_rad,
            self.alpha_x_rad_s2,
            self.alpha_y_rad_s2,
            self.alpha_z_rad_s2,
            self.coriolis_rad_s2,
            self.g_lead_g,
            self.g_max_unf_g,
            self.g_max_filt_g,
            self.u_cmd_rad,
            self.caz_rad,
            self.omega_head_x_rad_s,
            self.omega_head_y_rad_s,
            self.omega_head_z_rad_s,
            self.f_head_x_m_s2,
            self.f_head_y_m_s2,
            self.f_head_z_m_s2,
            self.nz_cued_g,
            self.stick_pitch_cued_lbf,
        ]
    }
}

/// One output column.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Edge name, with its unit suffix (what files, Python and plots call it).
    pub name: &'static str,
    /// The [`CueOutput`] field it comes from.
    pub field: &'static str,
    /// Unit of the edge value.
    pub unit: &'static str,
    /// Edge value = field value x this.
    pub scale: f64,
    /// Filters that produce it (bits [`FilterKind::bit`]).
    pub filters: u32,
    /// What it means.
    pub doc: &'static str,
    /// Read the field.
    pub get: fn(&CueOutput) -> f64,
}

impl Column {
    /// Does `filter` produce this column?
    pub const fn produced_by(&self, filter: FilterKind) -> bool {
        self.filters & filter.bit() != 0
    }
}

/// Every filter.
pub const ALL: u32 = u32::MAX;
/// The COHAM family (the filters with `G_maxunf` and `G_max`).
pub const COHAM_FAMILY: u32 = FilterKind::Coham.bit() | FilterKind::CohamSmooth.bit();

const DEG: f64 = DEG_PER_RAD;

macro_rules! col {
    ($name:literal, $field:ident, $unit:literal, $scale:expr, $filters:expr, $doc:literal) => {
        Column {
            name: $name,
            field: stringify!($field),
            unit: $unit,
            scale: $scale,
            filters: $filters,
            doc: $doc,
            get: |o: &CueOutput| o.$field,
        }
    };
}

/// The output columns, in file order (the input columns `t_s`, `nz_g`, `stick_pitch_lbf` come
/// first in files, `status_flags` last).
pub const COLUMNS: [Column; 29] = [
    col!(
        "g_demand_g",
        g_demand_g,
        "G",
        1.0,
        ALL,
        "simulator G asked for by Calc Gact"
    ),
    col!(
        "g_act_g",
        g_act_g,
        "G",
        1.0,
        ALL,
        "radial G the arm achieves, sqrt(1 + (a_R/g)^2): the paper's G_act"
    ),
    col!(
        "g_sim_g",
        g_sim_g,
        "G",
        1.0,
        ALL,
        "total G-level with tangential acceleration, GIA/g"
    ),
    col!(
        "omega_centrifuge_rad_s",
        omega_centrifuge_rad_s,
        "rad/s",
        1.0,
        ALL,
        "centrifuge yaw rate Omega"
    ),
    col!(
        "omega_dot_centrifuge_rad_s2",
        omega_dot_centrifuge_rad_s2,
        "rad/s^2",
        1.0,
        ALL,
        "centrifuge yaw acceleration dOmega/dt"
    ),
    col!(
        "theta_true_deg",
        theta_true_rad,
        "deg",
        DEG,
        ALL,
        "true alignment angle atan(a_R/g)"
    ),
    col!(
        "theta_cmd_deg",
        theta_cmd_rad,
        "deg",
        DEG,
        ALL,
        "the filter's command, before the tilt follower"
    ),
    col!(
        "theta_cabin_deg",
        theta_cabin_rad,
        "deg",
        DEG,
        ALL,
        "cabin tilt sent to the platform (within its limits)"
    ),
    col!(
        "mismatch_deg",
        mismatch_rad,
        "deg",
        DEG,
        ALL,
        "theta_cabin - theta_true (+ = tilted further than the GIA)"
    ),
    col!(
        "cabin_rate_deg_s",
        cabin_rate_rad_s,
        "deg/s",
        DEG,
        ALL,
        "cabin tilt rate"
    ),
    col!(
        "cabin_acc_deg_s2",
        cabin_acc_rad_s2,
        "deg/s^2",
        DEG,
        ALL,
        "cabin tilt acceleration"
    ),
    col!(
        "a_t_misalignment_deg",
        a_t_misalignment_rad,
        "deg",
        DEG,
        ALL,
        "atan(a_t / sqrt(a_R^2 + g^2)): sideways for pitch tilt, fore-aft for roll"
    ),
    col!(
        "alpha_x_deg_s2",
        alpha_x_rad_s2,
        "deg/s^2",
        DEG,
        ALL,
        "Holly's head angular acceleration about the tilt axis"
    ),
    col!(
        "alpha_y_deg_s2",
        alpha_y_rad_s2,
        "deg/s^2",
        DEG,
        ALL,
        "Holly's head angular acceleration, y"
    ),
    col!(
        "alpha_z_deg_s2",
        alpha_z_rad_s2,
        "deg/s^2",
        DEG,
        ALL,
        "Holly's head angular acceleration, z"
    ),
    col!(
        "coriolis_deg_s2",
        coriolis_rad_s2,
        "deg/s^2",
        DEG,
        ALL,
        "the cross-coupled product Omega*theta_dot (rad/s x deg/s)"
    ),
    col!(
        "g_lead_g",
        g_lead_g,
        "G",
        1.0,
        ALL,
        "G_lead: the simulator G the stick asks for"
    ),
    col!(
        "g_max_unf_g",
        g_max_unf_g,
        "G",
        1.0,
        COHAM_FAMILY,
        "COHAM's G_maxunf = max(G_act, G_lead, floor)"
    ),
    col!(
        "g_max_filt_g",
        g_max_filt_g,
        "G",
        1.0,
        COHAM_FAMILY,
        "COHAM's G_max = LP2(G_maxunf)"
    ),
    col!(
        "u_cmd_deg",
        u_cmd_rad,
        "deg",
        DEG,
        ALL,
        "the commanded deviation theta_cmd - theta_true (COHAM: U_COHAM)"
    ),
    col!(
        "caz_deg",
        caz_rad,
        "deg",
        DEG,
        ALL,
        "CAZ half-width at G_act"
    ),
    col!(
        "omega_head_x_rad_s",
        omega_head_x_rad_s,
        "rad/s",
        1.0,
        ALL,
        "head angular velocity, x (forward), in the rotating centrifuge (docs/physics.md §6)"
    ),
    col!(
        "omega_head_y_rad_s",
        omega_head_y_rad_s,
        "rad/s",
        1.0,
        ALL,
        "head angular velocity, y (left)"
    ),
    col!(
        "omega_head_z_rad_s",
        omega_head_z_rad_s,
        "rad/s",
        1.0,
        ALL,
        "head angular velocity, z (up)"
    ),
    col!(
        "f_head_x_m_s2",
        f_head_x_m_s2,
        "m/s^2",
        1.0,
        ALL,
        "specific force at the head, x (forward); (0, 0, +g) at rest"
    ),
    col!(
        "f_head_y_m_s2",
        f_head_y_m_s2,
        "m/s^2",
        1.0,
        ALL,
        "specific force at the head, y (left)"
    ),
    col!(
        "f_head_z_m_s2",
        f_head_z_m_s2,
        "m/s^2",
        1.0,
        ALL,
        "specific force at the head, z (up)"
    ),
    col!(
        "nz_cued_g",
        nz_cued_g,
        "G",
        1.0,
        ALL,
        "aircraft Nz as cued: screened (held during a fault) and conditioned"
    ),
    col!(
        "stick_pitch_cued_lbf",
        stick_pitch_cued_lbf,
        "lbf",
        1.0,
        ALL,
        "pitch stick force as cued: screened and conditioned"
    ),
];

/// The status column's name (the [`CueOutput::flags`] bits, see [`crate::flags`]).
pub const STATUS_COLUMN: &str = "status_flags";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_f64_field_has_one_column() {
        // CueOutput is N f64 fields then a u32 (padded to 8): the table must list each once.
        assert_eq!(core::mem::size_of::<CueOutput>(), 8 * COLUMNS.len() + 8);
        let mut o = CueOutput::default();
        // Distinct values per field: a column reading the wrong field would show.
        let fields: [&mut f64; 29] = [
            &mut o.g_demand_g,
            &mut o.g_act_g,
            &mut o.g_sim_g,
            &mut o.omega_centrifuge_rad_s,
            &mut o.omega_dot_centrifuge_rad_s2,
            &mut o.theta_true_rad,
            &mut o.theta_cmd_rad,
            &mut o.theta_cabin_rad,
            &mut o.mismatch_rad,
            &mut o.cabin_rate_rad_s,
            &mut o.cabin_acc_rad_s2,
            &mut o.a_t_misalignment_rad,
            &mut o.alpha_x_rad_s2,
            &mut o.alpha_y_rad_s2,
            &mut o.alpha_z_rad_s2,
            &mut o.coriolis_rad_s2,
            &mut o.g_lead_g,
            &mut o.g_max_unf_g,
            &mut o.g_max_filt_g,
            &mut o.u_cmd_rad,
            &mut o.caz_rad,
            &mut o.omega_head_x_rad_s,
            &mut o.omega_head_y_rad_s,
            &mut o.omega_head_z_rad_s,
            &mut o.f_head_x_m_s2,
            &mut o.f_head_y_m_s2,
            &mut o.f_head_z_m_s2,
            &mut o.nz_cued_g,
            &mut o.stick_pitch_cued_lbf,
        ];
        for (i, f) in fields.into_iter().enumerate() {
            *f = i as f64;
        }
        for (i, c) in COLUMNS.iter().enumerate() {
            assert_eq!(
                (c.get)(&o),
                i as f64,
                "column {} reads field {}",
                c.name,
                c.field
            );
            assert_eq!(o.values()[i], i as f64, "values()[{i}] is {}", c.field);
            let stem = c.name.rsplit_once('_').map(|x| x.0).unwrap_or(c.name);
            assert!(
                c.field.starts_with(stem.split("_deg").next().unwrap()),
                "{} vs {}",
                c.name,
                c.field
            );
        }
    }
}
