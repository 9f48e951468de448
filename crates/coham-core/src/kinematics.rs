//! Centrifuge kinematics (paper, section "Background", Eqs. GIA, centripetal, theta_true).
//!
//! SI units throughout: m, s, rad, m/s^2. "G-level" is the GIA magnitude over standard gravity.

use libm::{acos, atan2, sqrt};

/// Standard gravity [m/s^2] (CGPM 1901).
pub const G0_M_S2: f64 = 9.80665;

/// Radial (centripetal) acceleration `a_R = Omega_c^2 R_c` [m/s^2] (paper Eq. centripetal).
#[inline]
pub fn radial_acc_m_s2(omega_rad_s: f64, radius_m: f64) -> f64 {
    omega_rad_s * omega_rad_s * radius_m
}

/// Tangential acceleration `a_t = dOmega_c/dt R_c` [m/s^2].
#[inline]
pub fn tangential_acc_m_s2(omega_dot_rad_s2: f64, radius_m: f64) -> f64 {
    omega_dot_rad_s2 * radius_m
}

/// Gravito-inertial acceleration magnitude `sqrt(a_t^2 + a_R^2 + g^2)` [m/s^2] (paper Eq. GIA).
#[inline]
pub fn gia_m_s2(a_t_m_s2: f64, a_r_m_s2: f64) -> f64 {
    sqrt(a_t_m_s2 * a_t_m_s2 + a_r_m_s2 * a_r_m_s2 + G0_M_S2 * G0_M_S2)
}

/// G-level `GIA / g` [G].
#[inline]
pub fn g_level_g(a_t_m_s2: f64, a_r_m_s2: f64) -> f64 {
    gia_m_s2(a_t_m_s2, a_r_m_s2) / G0_M_S2
}

/// Steady alignment angle `theta_true = atan(a_R / g)` [rad] (paper Eq. thtrue): the cabin tilt
/// that puts the GIA on the pilot's z axis in the plane of the arm. `a_t` does not enter: it acts
/// out of that plane (sideways in Rocket Man, fore-aft in the conventional orientation).
#[inline]
pub fn theta_true_rad(a_r_m_s2: f64) -> f64 {
    atan2(a_r_m_s2, G0_M_S2)
}

/// Alignment angle for a G-level when `a_t = 0`: `arccos(1 / G)` [rad]; 0 for `G <= 1`.
#[inline]
pub fn theta_true_from_g_rad(g_level_g: f64) -> f64 {
    if g_level_g <= 1.0 {
        0.0
    } else {
        acos(1.0 / g_level_g)
    }
}

/// Total tilt of the GIA from the vertical with `a_t` included, `arccos(g / GIA)` [rad].
#[inline]
pub fn gia_tilt_rad(a_t_m_s2: f64, a_r_m_s2: f64) -> f64 {
    acos(G0_M_S2 / gia_m_s2(a_t_m_s2, a_r_m_s2))
}

/// Radial-only G-level of a centrifuge at `omega_rad_s`: `sqrt(1 + (a_R/g)^2)` [G].
#[inline]
pub fn radial_g_level_g(omega_rad_s: f64, radius_m: f64) -> f64 {
    g_level_g(0.0, radial_acc_m_s2(omega_rad_s, radius_m))
}

/// Steady yaw rate that gives `g_level_g` at `radius_m` with `a_t = 0`:
/// `Omega = sqrt(g sqrt(G^2 - 1) / R)` [rad/s]; 0 for `G <= 1`.
#[inline]
pub fn omega_for_g_rad_s(g_level_g: f64, radius_m: f64) -> f64 {
    if g_level_g <= 1.0 {
        0.0
    } else {
        sqrt(G0_M_S2 * sqrt(g_level_g * g_level_g - 1.0) / radius_m)
    }
}

/// Misalignment caused by tangential acceleration, `atan(a_t / sqrt(a_R^2 + g^2))` [rad]:
/// sideways in Rocket Man (pitch alignment), fore-aft in the conventional (roll) orientation.
#[inline]
pub fn a_t_misalignment_rad(a_t_m_s2: f64, a_r_m_s2: f64) -> f64 {
    atan2(a_t_m_s2, sqrt(a_r_m_s2 * a_r_m_s2 + G0_M_S2 * G0_M_S2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DEG_PER_RAD;

    // docs/physics.md §1 check values at R_c = 4 m; tolerances are the rounding of the quoted digits.
    #[test]
    fn domain_check_values_at_4_m() {
        let cases = [(1.4, 44.42, 1.550), (2.0, 60.0, 2.061), (3.0, 70.53, 2.633)];
        for (g, theta_deg, omega) in cases {
            let w = omega_for_g_rad_s(g, 4.0);
            assert!((w - omega).abs() < 5e-4, "omega at {g} G: {w}");
            let th = theta_true_rad(radial_acc_m_s2(w, 4.0)) * DEG_PER_RAD;
            assert!((th - theta_deg).abs() < 5e-3, "theta at {g} G: {th}");
            let th_g = theta_true_from_g_rad(g) * DEG_PER_RAD;
            assert!(
                (th - th_g).abs() < 1e-9,
                "atan and arccos forms agree at {g} G"
            );
            assert!((radial_g_level_g(w, 4.0) - g).abs() < 1e-12);
        }
        // "yaw rates as high as 150 deg/s" at 3 G.
        assert!((omega_for_g_rad_s(3.0, 4.0) * DEG_PER_RAD - 150.9).abs() < 0.05);
    }

    #[test]
    fn tangential_acceleration_raises_g_but_not_pitch_alignment() {
        let a_r = radial_acc_m_s2(2.0, 4.0);
        let a_t = tangential_acc_m_s2(0.5, 4.0);
        assert!(g_level_g(a_t, a_r) > g_level_g(0.0, a_r));
        assert!(a_t_misalignment_rad(a_t, a_r) > 0.0);
        assert!(gia_tilt_rad(a_t, a_r) > theta_true_rad(a_r));
        assert_eq!(a_t_misalignment_rad(0.0, a_r), 0.0);
    }

    #[test]
    fn below_one_g_needs_no_rotation() {
        assert_eq!(omega_for_g_rad_s(0.8, 4.0), 0.0);
        assert_eq!(theta_true_from_g_rad(1.0), 0.0);
    }
}
