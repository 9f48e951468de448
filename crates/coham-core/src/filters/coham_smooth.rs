//! `coham-smooth`: the paper's COHAM made fit for a rate- and acceleration-limited tilt drive.
//!
//! It keeps COHAM's structure (`G_maxunf`, LP2 -> `G_max`, a lookup from `[g_low, G_max]` onto
//! `[+caz, -caz]`) and changes three things:
//!
//! 1. **A C1 lookup.** The paper clamps the interpolation, which leaves corners in the cabin
//!    angle, hence acceleration spikes. Here the normalised lookup `x = 1 - 2 f`,
//!    `f = (G_act - g_low) / (G_max - g_low)`, goes through a C1 saturation: `s(x) = k x` for
//!    `|x| <= 1 - w`, `sign(x) (1 - k (1 - |x|)^2 / (2 w))` for `1 - w < |x| < 1`, `sign(x)`
//!    beyond, with `k = 2 / (2 - w)` so that `s` reaches `+-1` exactly at `x = +-1` (the
//!    baseline and the predicted peak, as in the paper) with zero slope.
//! 2. **Drive-aware shaping.** The filter plans the cabin's motion itself with the tilt drive's
//!    rate and acceleration limits, so the drive can follow the command exactly. Each sample
//!    it proposes the limit-respecting approach to the nominal command (the follower law of
//!    [`crate::limiter`] with part of the acceleration held in reserve), then keeps the next
//!    cabin state inside a braking envelope of the tube `|theta - theta_true| <= CAZ`: the cabin
//!    must be able to stop relative to the true angle, counting on the drive's acceleration less
//!    half the reserve (the other half covers the true angle's own acceleration), before
//!    it reaches a tube edge, should the true angle's rate change in the ways the arm can change it
//!    next: keep going, the arm stop accelerating, and, when the stick asks for more (or less) G
//!    than the arm gives, the arm accelerate at its full yaw acceleration up (or down). The true
//!    angle's rate is known exactly from the arm's state: `d theta_true/dt = theta'(Omega) dOmega/dt`,
//!    `theta'(Omega) = 2 k Omega / (1 + k^2 Omega^4)`, `k = R / g`.
//!    When the envelope cannot be met (a change faster than the tilt drive can follow), the
//!    shaping brakes as hard as the drive allows towards the tube and flags [`flags::TUBE_GUARD`].
//! 3. **A G-dependent CAZ** (the `[caz]` table at `G_act`, the paper's recommendation) and an
//!    optional **return to true alignment** in steady flight: after `return_after_s` with the arm
//!    at rest and the stick asking for the G the arm gives, the deviation decays towards zero at
//!    `return_rate_deg_s` (one of the paper's pilots noticed the tilt at the baseline); any change
//!    restores it at the same rate scaled by `restore_factor`. Off by default (`inf`).
//!
//! On an ideal platform (no tilt limits) the shaping is the identity and the filter is COHAM with
//! the C1 lookup, inside the CAZ by construction.

use super::coham::{Coham, CohamState};
use super::{Filter, FilterInput, FilterOutput};
use crate::error::{finite, positive, ConfigError};
use crate::flags;
use crate::kinematics::G0_M_S2;
use crate::limiter::{clip, Limiter, Limits};
use crate::schema::{number, Visitor};
use crate::{CueConfig, RAD_PER_DEG};
use libm::sqrt;

/// `coham-smooth` parameters (section `[coham_smooth]`; it also uses `[coham]` and `[caz]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamSmoothConfig {
    /// Width `w` of the C1 saturation of the normalised lookup [-] (0 < w <= 1).
    pub soft_clamp_width_norm: f64,
    /// The nominal deviation stays this far inside the CAZ [deg].
    pub nominal_margin_deg: f64,
    /// The braking envelope keeps the cabin this far inside the CAZ [deg].
    pub guard_margin_deg: f64,
    /// Fraction of the tilt acceleration limit not used to approach the nominal command, kept for
    /// the envelope [-] (0 <= r < 1).
    pub acc_reserve_norm: f64,
    /// `G_lead - G_act` beyond which the arm is expected to accelerate at its limit [G].
    pub lead_threshold_g: f64,
    /// Steady flight before the deviation returns to true alignment [s] (`inf`: never).
    pub return_after_s: f64,
    /// Rate of that return [deg/s] (the CAZ study tilted its subjects at 0.4 deg/s).
    pub return_rate_deg_s: f64,
    /// How much faster than the return the deviation is restored when flight is not steady [-].
    pub restore_factor: f64,
}

impl Default for CohamSmoothConfig {
    fn default() -> Self {
        CohamSmoothConfig {
            soft_clamp_width_norm: 0.3,
            nominal_margin_deg: 0.4,
            guard_margin_deg: 0.05,
            acc_reserve_norm: 0.15,
            lead_threshold_g: 0.05,
            return_after_s: f64::INFINITY,
            return_rate_deg_s: 0.3,
            restore_factor: 10.0,
        }
    }
}

impl CohamSmoothConfig {
    /// The schema of section `[coham_smooth]`.
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        const S: &str = "coham_smooth";
        number(
            v,
            S,
            "soft_clamp_width_norm",
            "-",
            "Width of the C1 saturation of the normalised lookup (0-1].",
            &mut self.soft_clamp_width_norm,
        )?;
        number(
            v,
            S,
            "nominal_margin_deg",
            "deg",
            "The nominal deviation stays this far inside the CAZ.",
            &mut self.nominal_margin_deg,
        )?;
        number(
            v,
            S,
            "guard_margin_deg",
            "deg",
            "The braking envelope keeps the cabin this far inside the CAZ.",
            &mut self.guard_margin_deg,
        )?;
        number(
            v,
            S,
            "acc_reserve_norm",
            "-",
            "Fraction of the tilt acceleration limit kept in reserve for the envelope [0-1).",
            &mut self.acc_reserve_norm,
        )?;
        number(
            v,
            S,
            "lead_threshold_g",
            "G",
            "G_lead - G_act beyond which the arm is expected to accelerate at its limit.",
            &mut self.lead_threshold_g,
        )?;
        number(
            v,
            S,
            "return_after_s",
            "s",
            "Steady flight before the deviation returns to true alignment (inf: never).",
            &mut self.return_after_s,
        )?;
        number(
            v,
            S,
            "return_rate_deg_s",
            "deg/s",
            "Rate of the return to true alignment.",
            &mut self.return_rate_deg_s,
        )?;
        number(
            v,
            S,
            "restore_factor",
            "-",
            "How much faster the deviation is restored than returned.",
            &mut self.restore_factor,
        )
    }
}

/// Built `coham-smooth`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamSmooth {
    coham: Coham,
    /// Slope `k` of the linear part of the C1 saturation, and `k / (2 w)`.
    sat_k: f64,
    sat_q: f64,
    sat_lin: f64,
    nominal_margin_rad: f64,
    guard_margin_rad: f64,
    /// Approach follower (tilt rate limit, acceleration limit less the reserve).
    approach: Limiter,
    /// Tilt limits [rad/s, rad/s^2] (`inf` on an ideal platform).
    rate_max: f64,
    acc_max: f64,
    /// Acceleration the braking envelope counts on [rad/s^2].
    acc_brake: f64,
    /// Yaw acceleration limit [rad/s^2].
    yaw_acc_max: f64,
    /// `R / g` [s^2].
    k_s2: f64,
    lead_threshold_g: f64,
    return_after_s: f64,
    /// Decay of the return factor per sample, and its restoring rise per sample [-].
    return_step: f64,
    restore_step: f64,
    dt_s: f64,
}

/// `coham-smooth` state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamSmoothState {
    /// COHAM's LP2.
    pub coham: CohamState,
    /// Time in steady flight so far [s].
    pub steady_s: f64,
    /// Fraction of the nominal deviation applied (1 = COHAM's, 0 = true alignment) [-].
    pub return_factor: f64,
    /// The previous nominal command [rad], for its own rate in the approach.
    pub nominal_prev_rad: f64,
}

impl CohamSmooth {
    /// The C1 saturation `s(x)` of the module docs.
    #[inline]
    fn saturate(&self, x: f64) -> f64 {
        let a = x.abs();
        let y = if a <= self.sat_lin {
            self.sat_k * a
        } else if a < 1.0 {
            1.0 - self.sat_q * (1.0 - a) * (1.0 - a)
        } else {
            1.0
        };
        if x < 0.0 {
            -y
        } else {
            y
        }
    }

    /// Normalised lookup in [-1, 1]: +1 at or below `g_low`, -1 at or above `G_max`.
    #[inline]
    fn lookup_norm(&self, g_act_g: f64, g_max_g: f64) -> f64 {
        let g_low = self.coham.g_low_g();
        let width = g_max_g - g_low;
        if !(width > crate::lookup::MIN_WIDTH_G) {
            return if g_act_g <= g_low { 1.0 } else { -1.0 };
        }
        self.saturate(1.0 - 2.0 * (g_act_g - g_low) / width)
    }

    /// `d theta_true / d Omega` [s] at `omega_rad_s`.
    #[inline]
    fn dtheta_domega_s(&self, omega_rad_s: f64) -> f64 {
        let x = self.k_s2 * omega_rad_s * omega_rad_s;
        2.0 * self.k_s2 * omega_rad_s / (1.0 + x * x)
    }

    /// Distance [rad] needed to stop a relative rate `s >= 0` [rad/s] with the braking
    /// acceleration, in discrete time (as the follower brakes): `s^2 / (2 a) + s dt`.
    #[cfg(test)]
    fn stop_distance(&self, s: f64) -> f64 {
        s * s / (2.0 * self.acc_brake) + s * self.dt_s
    }

    /// The largest `s >= 0` with `stop_distance(s) + s dt <= room` (`room >= 0`).
    #[inline]
    fn max_closing_rate(&self, room: f64) -> f64 {
        let (a, h) = (self.acc_brake, self.dt_s);
        // s^2 / (2a) + 2 h s - room = 0.
        a * (-2.0 * h + sqrt(4.0 * h * h + 2.0 * room / a))
    }

    /// Range of the next cabin rate [rad/s] that keeps the cabin inside the braking envelope of
    /// the tube `[theta_true - c, theta_true + c]`, given the lowest (`w_lo`) and highest
    /// (`w_hi`) rates the true angle may take next. May come out empty (`lo > hi`).
    fn envelope(&self, x0: f64, theta_true: f64, c: f64, w_lo: f64, w_hi: f64) -> (f64, f64) {
        let h = self.dt_s;
        // Upper edge: e1 + stop_distance(max(v1 - w_lo, 0)) <= c with e1 = x0 + v1 h - theta_true.
        let room_hi = c - (x0 + w_lo * h - theta_true);
        let hi = if room_hi >= 0.0 {
            w_lo + self.max_closing_rate(room_hi)
        } else {
            w_lo + room_hi / h // below w_lo: the cabin must move away from the edge now
        };
        // Lower edge, mirrored: e1 - stop_distance(max(w_hi - v1, 0)) >= -c.
        let room_lo = c + (x0 + w_hi * h - theta_true);
        let lo = if room_lo >= 0.0 {
            w_hi - self.max_closing_rate(room_lo)
        } else {
            w_hi - room_lo / h
        };
        (lo, hi)
    }
}

impl Filter for CohamSmooth {
    type State = CohamSmoothState;

    fn try_build(config: &CueConfig, dt_s: f64) -> Result<Self, ConfigError> {
        let c = &config.coham_smooth;
        let coham = Coham::try_build_section(&config.coham, dt_s)?;
        let w = positive(
            c.soft_clamp_width_norm,
            "coham_smooth.soft_clamp_width_norm",
        )?;
        if w > 1.0 {
            return Err(ConfigError::OutOfRange(
                "coham_smooth.soft_clamp_width_norm",
            ));
        }
        let nominal = finite(c.nominal_margin_deg, "coham_smooth.nominal_margin_deg")?;
        let guard = finite(c.guard_margin_deg, "coham_smooth.guard_margin_deg")?;
        // Margins must leave a tube: the CAZ table's narrowest half-width bounds them.
        let caz_min_deg = config.caz.min_half_width_deg();
        if !(nominal >= 0.0 && nominal < caz_min_deg) {
            return Err(ConfigError::OutOfRange("coham_smooth.nominal_margin_deg"));
        }
        if !(guard >= 0.0 && guard < caz_min_deg) {
            return Err(ConfigError::OutOfRange("coham_smooth.guard_margin_deg"));
        }
        let reserve = finite(c.acc_reserve_norm, "coham_smooth.acc_reserve_norm")?;
        if !(0.0..0.95).contains(&reserve) {
            return Err(ConfigError::OutOfRange("coham_smooth.acc_reserve_norm"));
        }
        let lead_threshold_g = positive(c.lead_threshold_g, "coham_smooth.lead_threshold_g")?;
        if c.return_after_s.is_nan() || !(c.return_after_s >= 0.0) {
            return Err(ConfigError::OutOfRange("coham_smooth.return_after_s"));
        }
        let return_rate = positive(c.return_rate_deg_s, "coham_smooth.return_rate_deg_s")?;
        let restore = positive(c.restore_factor, "coham_smooth.restore_factor")?;
        if restore < 1.0 {
            return Err(ConfigError::OutOfRange("coham_smooth.restore_factor"));
        }
        let p = &config.platform;
        let rate_max = p.tilt_rate_max_deg_s * RAD_PER_DEG;
        let acc_max = p.tilt_acc_max_deg_s2 * RAD_PER_DEG;
        let approach = Limiter::try_build(
            Limits {
                min: p.tilt_min_deg * RAD_PER_DEG,
                max: p.tilt_max_deg * RAD_PER_DEG,
                rate_max,
                acc_max: acc_max * (1.0 - reserve),
            },
            dt_s,
            [
                "platform.tilt_min_deg",
                "platform.tilt_max_deg",
                "platform.tilt_rate_max_deg_s",
                "platform.tilt_acc_max_deg_s2",
            ],
        )?;
        // The return factor moves the deviation at return_rate deg/s relative to the CAZ.
        let return_step = return_rate / caz_min_deg * dt_s;
        Ok(CohamSmooth {
            coham,
            sat_k: 2.0 / (2.0 - w),
            sat_q: 2.0 / (2.0 - w) / (2.0 * w),
            sat_lin: 1.0 - w,
            nominal_margin_rad: nominal * RAD_PER_DEG,
            guard_margin_rad: guard * RAD_PER_DEG,
            approach,
            rate_max,
            acc_max,
            acc_brake: acc_max * (1.0 - 0.5 * reserve),
            yaw_acc_max: p.yaw_acc_max_deg_s2 * RAD_PER_DEG,
            k_s2: p.arm_radius_m / G0_M_S2,
            lead_threshold_g,
            return_after_s: c.return_after_s,
            return_step: return_step.min(1.0),
            restore_step: (return_step * restore).min(1.0),
            dt_s,
        })
    }

    fn steady(&self, input: &FilterInput) -> (CohamSmoothState, f64) {
        let coham = self.coham.steady_state(input.g_act_g, input.g_lead_g);
        let c = input.caz_rad - self.nominal_margin_rad;
        let u = c * self.lookup_norm(input.g_act_g, coham.lp2.x[0]);
        let cmd = input.theta_true_rad + u;
        let st = CohamSmoothState {
            coham,
            steady_s: 0.0,
            return_factor: 1.0,
            nominal_prev_rad: cmd,
        };
        (st, cmd)
    }

    fn step(&self, st: &mut CohamSmoothState, input: &FilterInput) -> FilterOutput {
        let (g_max_unf_g, g_max_filt_g) = self.coham.g_max_g(&mut st.coham, input);
        let norm = self.lookup_norm(input.g_act_g, g_max_filt_g);
        let mut fl = ((norm.abs() >= 1.0) as u32) * flags::CAZ_SATURATED;

        // Return to true alignment in steady flight (off unless return_after_s is finite).
        let lead_g = input.g_lead_g - input.g_act_g;
        let steady = input.omega_dot_rad_s2 == 0.0 && lead_g.abs() < self.lead_threshold_g;
        st.steady_s = if steady { st.steady_s + self.dt_s } else { 0.0 };
        st.return_factor = if steady && st.steady_s >= self.return_after_s {
            (st.return_factor - self.return_step).max(0.0)
        } else {
            (st.return_factor + self.restore_step).min(1.0)
        };
        let c_nominal = input.caz_rad - self.nominal_margin_rad;
        let theta_nominal = input.theta_true_rad + c_nominal * norm * st.return_factor;
        let nominal_prev = core::mem::replace(&mut st.nominal_prev_rad, theta_nominal);
        let out = |theta_cmd_rad, flags| FilterOutput {
            theta_cmd_rad,
            g_max_unf_g,
            g_max_filt_g,
            flags,
        };
        if !(self.acc_max < f64::INFINITY) {
            return out(theta_nominal, fl); // ideal tilt drive: nothing to shape
        }

        // Approach the nominal command within the drive's limits, less the reserve.
        let cabin = input.cabin;
        let mut probe = cabin;
        probe.cmd_prev = nominal_prev;
        let proposed = self.approach.step(&mut probe, theta_nominal).v;

        // Rates the true angle may take next (see the module docs).
        let w_now = input.theta_true_rate_rad_s;
        let jump = self.dtheta_domega_s(input.omega_rad_s) * self.yaw_acc_max;
        let (mut w_lo, mut w_hi) = (w_now.min(0.0), w_now.max(0.0));
        if jump.is_finite() {
            if lead_g > self.lead_threshold_g {
                w_hi = w_hi.max(jump);
            } else if lead_g < -self.lead_threshold_g {
                w_lo = w_lo.min(-jump);
            }
        }
        let c_guard = input.caz_rad - self.guard_margin_rad;
        let (x0, th) = (cabin.x, input.theta_true_rad);
        let (mut lo, mut hi) = self.envelope(x0, th, c_guard, w_lo, w_hi);
        if lo > hi {
            // The anticipated changes cannot all be absorbed: guard against the present one.
            (lo, hi) = self.envelope(x0, th, c_guard, w_now, w_now);
            if lo > hi {
                let mid = 0.5 * (lo + hi);
                (lo, hi) = (mid, mid);
            }
        }
        // What the drive can do this sample (a hair inside, so the follower reproduces it).
        let acc_dt = self.acc_max * self.dt_s * (1.0 - 1e-9);
        let d_lo = (cabin.v - acc_dt).max(-self.rate_max);
        let d_hi = (cabin.v + acc_dt).min(self.rate_max);
        let v_safe = clip(proposed, lo, hi);
        let v_new = clip(v_safe, d_lo, d_hi);
        if v_new != proposed {
            fl |= flags::TUBE_GUARD;
        }
        let theta_cmd = if v_new == proposed {
            probe.x
        } else {
            x0 + v_new * self.dt_s
        };
        out(theta_cmd, fl)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn built() -> CohamSmooth {
        let cfg = CueConfig {
            filter: super::super::FilterKind::CohamSmooth,
            ..CueConfig::default()
        };
        CohamSmooth::try_build(&cfg, 0.01).unwrap()
    }

    #[test]
    fn saturation_is_c1_and_reaches_one_at_the_ends() {
        let f = built();
        assert_eq!(f.saturate(1.0), 1.0);
        assert_eq!(f.saturate(-1.0), -1.0);
        assert_eq!(f.saturate(3.0), 1.0);
        assert_eq!(f.saturate(0.0), 0.0);
        let h = 1e-7;
        for x in [
            -1.2, -1.0, -0.95, -0.7, -0.3, 0.2, 0.69, 0.7, 0.71, 0.9, 0.999, 1.0, 1.1,
        ] {
            let d_left = (f.saturate(x) - f.saturate(x - h)) / h;
            let d_right = (f.saturate(x + h) - f.saturate(x)) / h;
            assert!(
                (d_left - d_right).abs() < 1e-5,
                "slope jumps at {x}: {d_left} vs {d_right}"
            );
            assert!(f.saturate(x).abs() <= 1.0);
        }
    }

    #[test]
    fn envelope_brakes_before_the_edge() {
        let f = built();
        // Cabin at the true angle; true angle at rest: the cabin may approach an edge 2 deg away
        // only as fast as it can still stop on it.
        let c = 2.0 * RAD_PER_DEG;
        let (lo, hi) = f.envelope(0.0, 0.0, c, 0.0, 0.0);
        assert!(lo < 0.0 && hi > 0.0 && (lo + hi).abs() < 1e-12);
        assert!(f.stop_distance(hi) + hi * f.dt_s <= c * (1.0 + 1e-12));
        // Beyond the upper edge: the cabin must come back.
        let (_, hi) = f.envelope(c * 1.5, 0.0, c, 0.0, 0.0);
        assert!(hi < 0.0);
    }
}
