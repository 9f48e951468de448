//! The output schema: [`CueOutput`] (SI units, `#[repr(C)]`, what the C ABI returns) and
//! [`COLUMNS`], the one table of its columns from which the Python batch columns, the streaming
//! dicts, the simulation's logged columns and the README's column list are derived. Each column
//! has its edge name (degrees and G, as files and plots show them), its unit, the scale from the
//! core's SI value, which filters produce it, and what it means.

use crate::filters::FilterKind;
use crate::DEG_PER_RAD;

/// One output column.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Edge name, with its unit suffix (what files, Python and plots call it).
    pub name: &'static str,
    /// The [`CueOutput`] field it comes from.
    pub field: &'static str,
    /// Unit of the edge value.
    pub unit: &'static str,
    /// Unit of the [`CueOutput`] field (SI).
    pub si_unit: &'static str,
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

/// Declares the output columns once: [`CueOutput`]'s fields (and the C header's struct, which
/// `crates/coham-capi/tests/header.rs` writes from [`COLUMNS`]), [`CueOutput::values`],
/// [`COLUMNS`] and [`N_COLUMNS`], from one line per column:
/// `field [SI unit] => edge_name [edge unit] x scale, filters, "doc";`.
macro_rules! output_columns {
    ($($field:ident [$si:literal] => $name:ident [$unit:literal] x $scale:expr, $filters:expr,
        $doc:literal;)+) => {
        /// One output sample, SI units (`#[repr(C)]`: the C ABI's `CohamOutput`). Rates and
        /// accelerations are backward differences over `dt_s`. Its f64 fields are the columns of
        /// [`COLUMNS`], in order, then the status bits.
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        #[repr(C)]
        pub struct CueOutput {
            $(#[doc = $doc] pub $field: f64,)+
            /// [`crate::flags`] bits.
            pub flags: u32,
        }

        /// How many f64 columns [`CueOutput`] has.
        pub const N_COLUMNS: usize = [$(stringify!($field)),+].len();

        impl CueOutput {
            /// Every f64 field in declaration order: `values()[i]` is [`COLUMNS`]`[i]`'s value
            /// in SI units, for writers that read many columns per sample without a call per
            /// column.
            #[inline]
            pub fn values(&self) -> [f64; N_COLUMNS] {
                [$(self.$field),+]
            }
        }

        /// Every output column, in [`CueOutput`]'s field order.
        pub const COLUMNS: [Column; N_COLUMNS] = [$(Column {
            name: stringify!($name),
            field: stringify!($field),
            unit: $unit,
            si_unit: $si,
            scale: $scale,
            filters: $filters,
            doc: $doc,
            get: |o: &CueOutput| o.$field,
        }),+];
    };
}

output_columns! {
    g_demand_g ["G"] => g_demand_g ["G"] x 1.0, ALL,
        "simulator G asked for by Calc Gact";
    g_act_g ["G"] => g_act_g ["G"] x 1.0, ALL,
        "radial G the arm achieves, sqrt(1 + (a_R/g)^2): the paper's G_act";
    g_sim_g ["G"] => g_sim_g ["G"] x 1.0, ALL,
        "total G-level with tangential acceleration, GIA/g";
    omega_centrifuge_rad_s ["rad/s"] => omega_centrifuge_rad_s ["rad/s"] x 1.0, ALL,
        "centrifuge yaw rate Omega";
    omega_dot_centrifuge_rad_s2 ["rad/s^2"] => omega_dot_centrifuge_rad_s2 ["rad/s^2"] x 1.0, ALL,
        "centrifuge yaw acceleration dOmega/dt";
    theta_true_rad ["rad"] => theta_true_deg ["deg"] x DEG, ALL,
        "true alignment angle atan(a_R/g)";
    theta_cmd_rad ["rad"] => theta_cmd_deg ["deg"] x DEG, ALL,
        "the filter's command, before the tilt follower";
    theta_cabin_rad ["rad"] => theta_cabin_deg ["deg"] x DEG, ALL,
        "cabin tilt sent to the platform (within its limits)";
    mismatch_rad ["rad"] => mismatch_deg ["deg"] x DEG, ALL,
        "theta_cabin - theta_true (+ = tilted further than the GIA)";
    cabin_rate_rad_s ["rad/s"] => cabin_rate_deg_s ["deg/s"] x DEG, ALL,
        "cabin tilt rate";
    cabin_acc_rad_s2 ["rad/s^2"] => cabin_acc_deg_s2 ["deg/s^2"] x DEG, ALL,
        "cabin tilt acceleration";
    a_t_misalignment_rad ["rad"] => a_t_misalignment_deg ["deg"] x DEG, ALL,
        "atan(a_t / sqrt(a_R^2 + g^2)): sideways for pitch tilt, fore-aft for roll";
    alpha_x_rad_s2 ["rad/s^2"] => alpha_x_deg_s2 ["deg/s^2"] x DEG, ALL,
        "Holly's head angular acceleration about the tilt axis";
    alpha_y_rad_s2 ["rad/s^2"] => alpha_y_deg_s2 ["deg/s^2"] x DEG, ALL,
        "Holly's head angular acceleration, y";
    alpha_z_rad_s2 ["rad/s^2"] => alpha_z_deg_s2 ["deg/s^2"] x DEG, ALL,
        "Holly's head angular acceleration, z";
    coriolis_rad_s2 ["rad/s^2"] => coriolis_deg_s2 ["deg/s^2"] x DEG, ALL,
        "the cross-coupled product Omega*theta_dot (rad/s x deg/s)";
    g_lead_g ["G"] => g_lead_g ["G"] x 1.0, ALL,
        "G_lead: the simulator G the stick asks for";
    g_max_unf_g ["G"] => g_max_unf_g ["G"] x 1.0, COHAM_FAMILY,
        "COHAM's G_maxunf = max(G_act, G_lead, floor)";
    g_max_filt_g ["G"] => g_max_filt_g ["G"] x 1.0, COHAM_FAMILY,
        "COHAM's G_max = LP2(G_maxunf)";
    u_cmd_rad ["rad"] => u_cmd_deg ["deg"] x DEG, ALL,
        "the commanded deviation theta_cmd - theta_true (COHAM: U_COHAM)";
    caz_rad ["rad"] => caz_deg ["deg"] x DEG, ALL,
        "CAZ half-width at G_act";
    omega_head_x_rad_s ["rad/s"] => omega_head_x_rad_s ["rad/s"] x 1.0, ALL,
        "head angular velocity, x (forward), in the rotating centrifuge (docs/physics.md §6)";
    omega_head_y_rad_s ["rad/s"] => omega_head_y_rad_s ["rad/s"] x 1.0, ALL,
        "head angular velocity, y (left)";
    omega_head_z_rad_s ["rad/s"] => omega_head_z_rad_s ["rad/s"] x 1.0, ALL,
        "head angular velocity, z (up)";
    f_head_x_m_s2 ["m/s^2"] => f_head_x_m_s2 ["m/s^2"] x 1.0, ALL,
        "specific force at the head, x (forward); (0, 0, +g) at rest";
    f_head_y_m_s2 ["m/s^2"] => f_head_y_m_s2 ["m/s^2"] x 1.0, ALL,
        "specific force at the head, y (left)";
    f_head_z_m_s2 ["m/s^2"] => f_head_z_m_s2 ["m/s^2"] x 1.0, ALL,
        "specific force at the head, z (up)";
    nz_cued_g ["G"] => nz_cued_g ["G"] x 1.0, ALL,
        "aircraft Nz as cued: screened (held during a fault) and conditioned";
    stick_pitch_cued_lbf ["lbf"] => stick_pitch_cued_lbf ["lbf"] x 1.0, ALL,
        "pitch stick force as cued: screened and conditioned";
}

/// The status column's name (the [`CueOutput::flags`] bits, see [`crate::flags`]).
pub const STATUS_COLUMN: &str = "status_flags";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_f64_field_has_one_column_and_its_units() {
        // CueOutput is N f64 fields then a u32 (padded to 8): the table lists each once.
        assert_eq!(core::mem::size_of::<CueOutput>(), 8 * COLUMNS.len() + 8);
        for (i, c) in COLUMNS.iter().enumerate() {
            assert!(COLUMNS[..i]
                .iter()
                .all(|d| d.name != c.name && d.field != c.field));
            // The edge name is the field's with the edge unit's suffix, the scale the units'.
            let stem = c.name.rsplit_once('_').map(|x| x.0).unwrap_or(c.name);
            assert!(
                c.field.starts_with(stem.split("_deg").next().unwrap()),
                "{} vs {}",
                c.name,
                c.field
            );
            let expected = if c.unit.starts_with("deg") && c.si_unit.starts_with("rad") {
                DEG
            } else {
                1.0
            };
            assert_eq!(c.scale, expected, "{}", c.name);
            assert_eq!(
                c.unit.replace("deg", "rad"),
                c.si_unit.replace("deg", "rad")
            );
        }
        let o = CueOutput {
            mismatch_rad: 1.5,
            ..CueOutput::default()
        };
        let i = COLUMNS
            .iter()
            .position(|c| c.name == "mismatch_deg")
            .unwrap();
        assert_eq!((COLUMNS[i].get)(&o), 1.5);
        assert_eq!(o.values()[i], 1.5);
        assert_eq!(o.values().iter().filter(|v| **v != 0.0).count(), 1);
    }
}
