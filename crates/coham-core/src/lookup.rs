//! The Dynamic Lookup Table (paper, section "Dynamic Lookup Table").
//!
//! x-vector `[g_low, G_max]` (G_max = filtered maximum G), y-vector `[+caz, -caz]`; the deviation
//! `U_COHAM = interp(G_act)` is clamped to the CAZ, so `|U_COHAM| <= caz` always.

/// Below this interval width [G] the table has collapsed and is treated as a step at `g_low`.
pub const MIN_WIDTH_G: f64 = 1e-9;

/// `U_COHAM` [rad]: `+caz` at or below `g_low`, `-caz` at or above `g_max`, linear between.
/// When `g_max <= g_low + MIN_WIDTH_G` the result is `+caz` for `g_act <= g_low`, else `-caz`.
/// Returns the deviation and whether it sits on a CAZ bound (saturated).
#[inline]
pub fn deviation_rad(g_act_g: f64, g_low_g: f64, g_max_g: f64, caz_rad: f64) -> (f64, bool) {
    let width = g_max_g - g_low_g;
    if !(width > MIN_WIDTH_G) {
        return (
            if g_act_g <= g_low_g {
                caz_rad
            } else {
                -caz_rad
            },
            true,
        );
    }
    // The reciprocal does not depend on G_act (LP2 output is known at the start of the sample),
    // so it leaves the critical path: a multiply instead of a divide after G_act.
    let f = (g_act_g - g_low_g) * (1.0 / width);
    if f <= 0.0 {
        (caz_rad, true)
    } else if f >= 1.0 {
        (-caz_rad, true)
    } else {
        (caz_rad - 2.0 * caz_rad * f, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_interval_onto_caz() {
        let caz = 5.0;
        assert_eq!(deviation_rad(1.4, 1.4, 1.8, caz), (5.0, true));
        assert_eq!(deviation_rad(1.0, 1.4, 1.8, caz), (5.0, true));
        assert!(
            deviation_rad(1.6, 1.4, 1.8, caz).0.abs() < 1e-12,
            "midpoint is 0 up to rounding"
        );
        assert_eq!(deviation_rad(2.5, 1.4, 1.8, caz), (-5.0, true));
    }

    #[test]
    fn collapsed_interval_is_a_defined_step() {
        assert_eq!(deviation_rad(1.3, 1.4, 1.4, 5.0), (5.0, true));
        assert_eq!(deviation_rad(1.5, 1.4, 1.4, 5.0), (-5.0, true));
        assert_eq!(deviation_rad(1.5, 1.4, 1.0, 5.0), (-5.0, true));
    }
}
