//! Head-centric angular accelerations under cabin tilt in a rotating centrifuge
//! (paper Eq. holly, after Holly 1996/2004), and the cross-coupled (Coriolis) term.
//!
//! `theta` is the tilt about the head x axis (the cabin tilt axis), `Omega` the centrifuge yaw
//! rate about the vertical. They are the time derivatives of the head-frame angular velocity
//! `[theta_dot, Omega sin(theta), Omega cos(theta)]`.

use libm::sincos;
#[cfg(test)]
use libm::{cos, sin};

/// `[alpha_x, alpha_y, alpha_z]` [rad/s^2]:
/// `alpha_x = theta_ddot`,
/// `alpha_y = Omega theta_dot cos(theta) + Omega_dot sin(theta)`,
/// `alpha_z = -Omega theta_dot sin(theta) + Omega_dot cos(theta)`.
#[inline]
pub fn head_angular_acc_rad_s2(
    theta_rad: f64,
    theta_dot_rad_s: f64,
    theta_ddot_rad_s2: f64,
    omega_rad_s: f64,
    omega_dot_rad_s2: f64,
) -> [f64; 3] {
    let (s, c) = sincos(theta_rad);
    head_angular_acc_sc_rad_s2(
        s,
        c,
        theta_dot_rad_s,
        theta_ddot_rad_s2,
        omega_rad_s,
        omega_dot_rad_s2,
    )
}

/// [`head_angular_acc_rad_s2`] from `sin(theta)` and `cos(theta)` already computed (the
/// per-sample path computes them once for this and for [`crate::head::head_motion_sc`]).
#[inline]
pub fn head_angular_acc_sc_rad_s2(
    s: f64,
    c: f64,
    theta_dot_rad_s: f64,
    theta_ddot_rad_s2: f64,
    omega_rad_s: f64,
    omega_dot_rad_s2: f64,
) -> [f64; 3] {
    let cross = omega_rad_s * theta_dot_rad_s;
    [
        theta_ddot_rad_s2,
        cross * c + omega_dot_rad_s2 * s,
        -cross * s + omega_dot_rad_s2 * c,
    ]
}

/// The cross-coupled product `Omega theta_dot` [rad/s^2]: the magnitude of the Coriolis terms of
/// `alpha_y` and `alpha_z` together.
#[inline]
pub fn cross_coupling_rad_s2(omega_rad_s: f64, theta_dot_rad_s: f64) -> f64 {
    omega_rad_s * theta_dot_rad_s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_derivative_of_head_angular_velocity() {
        // Differentiate w(t) = [th', W sin th, W cos th] numerically along a smooth trajectory.
        let th = |t: f64| 0.7 + 0.3 * sin(t);
        let thd = |t: f64| 0.3 * cos(t);
        let thdd = |t: f64| -0.3 * sin(t);
        let om = |t: f64| 2.0 + 0.2 * t;
        let w = |t: f64| [thd(t), om(t) * sin(th(t)), om(t) * cos(th(t))];
        let (t, h) = (1.3, 1e-5);
        let a = head_angular_acc_rad_s2(th(t), thd(t), thdd(t), om(t), 0.2);
        for (i, ai) in a.iter().enumerate() {
            let num = (w(t + h)[i] - w(t - h)[i]) / (2.0 * h);
            assert!((ai - num).abs() < 1e-8, "axis {i}: {ai} vs {num}");
        }
        let cross = cross_coupling_rad_s2(om(t), thd(t));
        let ay_coriolis = a[1] - 0.2 * sin(th(t));
        let az_coriolis = a[2] - 0.2 * cos(th(t));
        assert!((libm::hypot(ay_coriolis, az_coriolis) - cross.abs()).abs() < 1e-12);
    }
}
