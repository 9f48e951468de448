//! The pilot's head in the rotating centrifuge: angular velocity and specific force in head axes
//! (x forward, y left, z up), for either cabin orientation. See `docs/physics.md` §6 for the
//! frames and a diagram.
//!
//! Frames (all right-handed):
//!
//! - **arm frame A**, rotating with the arm at `Omega` about the vertical: `a_x` along the
//!   cabin's direction of travel, `a_y` towards the central axis, `a_z` up. The tilt centre
//!   is at `-R a_y` from the axis.
//! - **cabin frame K**: A rotated by `-theta` about `a_x`, so that a positive tilt `theta`
//!   leans the cabin's z axis towards the centre (towards the GIA):
//!   `k_z = sin(theta) a_y + cos(theta) a_z`, `k_y = cos(theta) a_y - sin(theta) a_z`.
//! - **head frame H**: roll orientation (conventional, pilot faces the direction of travel):
//!   H = K. Pitch orientation (Rocket Man, pilot faces the centre): `h_x = k_y`, `h_y = -k_x`,
//!   `h_z = k_z`. Either way the tilt axis is `a_x`: the pilot's roll axis (x) in roll
//!   orientation, the pitch axis (-y) in pitch orientation.
//!
//! Angular velocity (rigid body, the offset does not enter):
//! `omega_K = (-theta_dot, -Omega sin(theta), Omega cos(theta))`. Holly's frame (module
//! [`crate::holly`]) is K turned half a turn about z: `omega_Holly = (-omega_Kx, -omega_Ky,
//! omega_Kz)`, so Holly's `alpha` is the derivative of `omega_K` up to those signs.
//!
//! Specific force (accelerometer reading, `a - g_vec`; `(0, 0, +g)` at rest) at the head, which
//! sits `h` along `k_z` from the tilt centre, at radius `rho = R - h sin(theta)` from the axis.
//! With the rotating-frame acceleration `a = r'' + 2 w x r' + w' x r + w x (w x r)` (Goldstein,
//! Classical Mechanics, §4.10), in A:
//!
//! ```text
//! f_A = ( Omega_dot rho - 2 Omega h cos(theta) theta_dot,
//!         Omega^2 rho   + h (cos(theta) theta_ddot - sin(theta) theta_dot^2),
//!         g             - h (sin(theta) theta_ddot + cos(theta) theta_dot^2) )
//! ```
//!
//! and in K: `f_Kx = f_Ax`, `f_Ky = cos f_Ay - sin f_Az`, `f_Kz = sin f_Ay + cos f_Az`. With
//! `h = 0` and `theta = theta_true`, `f_Ky = 0`: the GIA is on the pilot's z axis.

use crate::kinematics::G0_M_S2;
use crate::platform::TiltAxis;
use libm::sincos;

/// Head angular velocity and specific force in head axes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HeadMotion {
    /// Angular velocity in head axes [rad/s] (x forward, y left, z up).
    pub omega_rad_s: [f64; 3],
    /// Specific force in head axes [m/s^2] (`(0, 0, +g)` at rest).
    pub f_m_s2: [f64; 3],
}

/// From cabin-frame components to head axes.
#[inline]
pub fn cabin_to_head(axis: TiltAxis, v: [f64; 3]) -> [f64; 3] {
    match axis {
        TiltAxis::Roll => v,
        TiltAxis::Pitch => [v[1], -v[0], v[2]],
    }
}

/// The head's motion for a cabin tilt `theta` (rate, acceleration) on an arm of radius
/// `radius_m` turning at `omega` (acceleration `omega_dot`), the head `head_offset_m` along the
/// cabin's z axis from the tilt centre.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn head_motion(
    axis: TiltAxis,
    radius_m: f64,
    head_offset_m: f64,
    theta_rad: f64,
    theta_dot_rad_s: f64,
    theta_ddot_rad_s2: f64,
    omega_rad_s: f64,
    omega_dot_rad_s2: f64,
) -> HeadMotion {
    let (s, c) = sincos(theta_rad);
    head_motion_sc(
        axis,
        radius_m,
        head_offset_m,
        s,
        c,
        theta_dot_rad_s,
        theta_ddot_rad_s2,
        omega_rad_s,
        omega_dot_rad_s2,
    )
}

/// [`head_motion`] from `sin(theta)` and `cos(theta)` already computed (the per-sample path
/// computes them once for this and for Holly's accelerations).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn head_motion_sc(
    axis: TiltAxis,
    radius_m: f64,
    head_offset_m: f64,
    s: f64,
    c: f64,
    theta_dot_rad_s: f64,
    theta_ddot_rad_s2: f64,
    omega_rad_s: f64,
    omega_dot_rad_s2: f64,
) -> HeadMotion {
    let h = head_offset_m;
    let w_k = [-theta_dot_rad_s, -omega_rad_s * s, omega_rad_s * c];
    let rho = radius_m - h * s;
    let td2 = theta_dot_rad_s * theta_dot_rad_s;
    let fa = [
        omega_dot_rad_s2 * rho - 2.0 * omega_rad_s * h * c * theta_dot_rad_s,
        omega_rad_s * omega_rad_s * rho + h * (c * theta_ddot_rad_s2 - s * td2),
        G0_M_S2 - h * (s * theta_ddot_rad_s2 + c * td2),
    ];
    let f_k = [fa[0], c * fa[1] - s * fa[2], s * fa[1] + c * fa[2]];
    HeadMotion {
        omega_rad_s: cabin_to_head(axis, w_k),
        f_m_s2: cabin_to_head(axis, f_k),
    }
}

/// The true vertical ("up") as a unit vector in head axes for a cabin tilt `theta_rad`
/// (in the cabin frame K it is `(0, -sin(theta), cos(theta))`).
#[inline]
pub fn up_in_head(axis: TiltAxis, theta_rad: f64) -> [f64; 3] {
    let (s, c) = sincos(theta_rad);
    cabin_to_head(axis, [0.0, -s, c])
}

/// Holly's `[alpha_x, alpha_y, alpha_z]` ([`crate::holly::head_angular_acc_rad_s2`]) in head
/// axes: the time derivative of [`HeadMotion::omega_rad_s`].
#[inline]
pub fn holly_to_head(axis: TiltAxis, alpha: [f64; 3]) -> [f64; 3] {
    cabin_to_head(axis, [-alpha[0], -alpha[1], alpha[2]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::holly::head_angular_acc_rad_s2;
    use crate::kinematics::{radial_acc_m_s2, theta_true_rad};
    use libm::{cos, sin};

    const AXES: [TiltAxis; 2] = [TiltAxis::Pitch, TiltAxis::Roll];

    #[test]
    fn holly_alpha_is_the_derivative_of_head_angular_velocity() {
        let th = |t: f64| 0.7 + 0.3 * sin(2.0 * t);
        let thd = |t: f64| 0.6 * cos(2.0 * t);
        let thdd = |t: f64| -1.2 * sin(2.0 * t);
        let om = |t: f64| 2.0 + 0.2 * sin(t);
        let omd = |t: f64| 0.2 * cos(t);
        for axis in AXES {
            let w = |t: f64| head_motion(axis, 4.0, 0.3, th(t), thd(t), 0.0, om(t), 0.0);
            for t in [0.3, 1.3, 2.9] {
                let h = 1e-5;
                let a = head_angular_acc_rad_s2(th(t), thd(t), thdd(t), om(t), omd(t));
                let a = holly_to_head(axis, a);
                for (i, ai) in a.iter().enumerate() {
                    let num = (w(t + h).omega_rad_s[i] - w(t - h).omega_rad_s[i]) / (2.0 * h);
                    assert!((ai - num).abs() < 1e-8, "{axis:?} axis {i}: {ai} vs {num}");
                }
            }
        }
    }

    #[test]
    fn aligned_cabin_puts_the_gia_on_head_z() {
        for axis in AXES {
            let omega = 2.0;
            let th = theta_true_rad(radial_acc_m_s2(omega, 4.0));
            let m = head_motion(axis, 4.0, 0.0, th, 0.0, 0.0, omega, 0.0);
            let f = m.f_m_s2;
            assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12, "{axis:?}: {f:?}");
            let gia = libm::hypot(radial_acc_m_s2(omega, 4.0), G0_M_S2);
            assert!((f[2] - gia).abs() < 1e-12);
            // Omega lies in the tilt plane: along -x (pitch: the pilot leans towards the centre,
            // which is ahead) or -y (roll: the centre is on the pilot's left).
            let w = m.omega_rad_s;
            match axis {
                TiltAxis::Pitch => assert!(w[0] < 0.0 && w[1] == 0.0),
                TiltAxis::Roll => assert!(w[1] < 0.0 && w[0] == 0.0),
            }
            assert!((libm::hypot(libm::hypot(w[0], w[1]), w[2]) - omega).abs() < 1e-12);
        }
    }

    #[test]
    fn at_rest_the_head_feels_one_g_up() {
        for axis in AXES {
            let m = head_motion(axis, 4.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
            assert_eq!(m.f_m_s2, [0.0, 0.0, G0_M_S2]);
            assert_eq!(m.omega_rad_s, [0.0, 0.0, 0.0]);
        }
    }

    #[test]
    fn orientation_decides_where_tangential_acceleration_acts() {
        // Spin-up at theta = 0: a_t = Omega_dot R is fore-aft in roll, sideways in pitch.
        let p = head_motion(TiltAxis::Pitch, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5);
        let r = head_motion(TiltAxis::Roll, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5);
        assert_eq!(r.f_m_s2[0], 2.0);
        assert_eq!(p.f_m_s2[1], -2.0);
        assert_eq!(p.f_m_s2[0], 0.0);
    }

    #[test]
    fn specific_force_matches_a_numerical_second_derivative_of_head_position() {
        // Inertial position of the head, differentiated twice numerically: an independent
        // check of the rotating-frame formula (Coriolis and Euler terms included).
        let (r, h) = (4.0, 0.6);
        let th = |t: f64| 0.5 + 0.4 * sin(1.7 * t);
        let om = |t: f64| 1.5 + 0.3 * sin(0.9 * t);
        // psi = integral of om: 1.5 t - (0.3/0.9) cos(0.9 t).
        let psi = |t: f64| 1.5 * t - 0.3 / 0.9 * cos(0.9 * t);
        let pos = |t: f64| {
            // In A: (0, -R + h sin th, h cos th); A's axes in the inertial frame at psi.
            let (ay, az) = (-r + h * sin(th(t)), h * cos(th(t)));
            let (sp, cp) = sincos(psi(t));
            // a_x = (cos psi, sin psi, 0), a_y = (-sin psi, cos psi, 0) (CCW rotation).
            [-sp * ay, cp * ay, az]
        };
        let t = 0.8;
        let dt = 1e-4;
        let acc: [f64; 3] = core::array::from_fn(|i| {
            (pos(t + dt)[i] - 2.0 * pos(t)[i] + pos(t - dt)[i]) / (dt * dt)
        });
        let f_inertial = [acc[0], acc[1], acc[2] + G0_M_S2];
        let (sp, cp) = sincos(psi(t));
        let f_a = [
            cp * f_inertial[0] + sp * f_inertial[1],
            -sp * f_inertial[0] + cp * f_inertial[1],
            f_inertial[2],
        ];
        let (s, c) = sincos(th(t));
        let f_k = [f_a[0], c * f_a[1] - s * f_a[2], s * f_a[1] + c * f_a[2]];
        let thd = 0.4 * 1.7 * cos(1.7 * t);
        let thdd = -0.4 * 1.7 * 1.7 * sin(1.7 * t);
        let omd = 0.3 * 0.9 * cos(0.9 * t);
        let m = head_motion(TiltAxis::Roll, r, h, th(t), thd, thdd, om(t), omd);
        for (i, fk) in f_k.iter().enumerate() {
            assert!(
                (m.f_m_s2[i] - fk).abs() < 1e-5,
                "{i}: {} vs {fk}",
                m.f_m_s2[i]
            );
        }
    }
}
