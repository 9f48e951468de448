//! The tube guard shared by `coham-smooth` and `predictive`: it keeps the next cabin state inside
//! a braking envelope of the CAZ tube `|theta - theta_true| <= c`, with the tilt drive's own
//! rate and acceleration limits.
//!
//! Each sample a filter proposes the cabin's next rate `v1` (the command is then `x0 + v1 dt`,
//! which the drive can follow exactly). The guard narrows `v1` to the range from which the cabin
//! could still stop, relative to the true angle, before it reaches a tube edge, should the true
//! angle's rate change next in the ways the arm can change it:
//!
//! - keep its present rate `w = d theta_true/dt = theta'(Omega) dOmega/dt` (known exactly from the
//!   arm's state; `theta'(Omega) = 2 k Omega / (1 + k^2 Omega^4)`, `k = R / g`);
//! - stop (the arm stops accelerating: `w -> 0`);
//! - when the stick asks for more G than the arm gives (`G_lead - G_act` above a threshold), rise
//!   at the arm's full yaw acceleration, `w -> theta'(Omega) dOmega/dt_max`; when it asks for
//!   less, fall at it.
//!
//! Stopping distance at relative rate `s` in discrete time, as the followers brake:
//! `d(s) = s^2 / (2 a_b) + s dt`, with `a_b` the drive's acceleration less half the reserve the
//! filter keeps (the other half covers the true angle's own acceleration). The upper edge gives
//! `e1 + d(max(v1 - w_lo, 0)) + ... <= c`, the lower edge the mirror with `w_hi`; both are
//! solved for `v1` in closed form. When the anticipated changes cannot all be absorbed (a change
//! faster than the tilt drive can follow), the guard keeps only the present rate; when even that
//! cannot be met, it takes the middle of the (inverted) range, i.e. brakes as hard as the drive
//! allows towards the tube. Every sample it changes is flagged [`crate::flags::TUBE_GUARD`].

use super::FilterInput;
use crate::kinematics::G0_M_S2;
use crate::limiter::clip;
use crate::platform::PlatformConfig;
use crate::RAD_PER_DEG;
use libm::sqrt;

/// Built guard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubeGuard {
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
    margin_rad: f64,
    anticipate: bool,
    /// The range the true angle can reach [rad]: from the lowest simulator G the scaling can
    /// ask for to the highest the arm can give.
    theta_lo_rad: f64,
    theta_hi_rad: f64,
    dt_s: f64,
}

/// The range of the true alignment angle a configuration can produce [rad]: from the G scaling's
/// lowest simulator G to its highest, on the configured arm ([`theta_range_rad`]).
pub fn theta_range_of(cx: &super::BuildContext<'_>) -> (f64, f64) {
    let p = cx.platform;
    theta_range_rad(
        cx.g_scale.y_min(),
        cx.g_scale.y_max(),
        p.arm_radius_m,
        p.yaw_rate_max_deg_s * RAD_PER_DEG,
    )
}

/// The range `[theta_lo, theta_hi]` [rad] of the true alignment angle for simulator G-levels in
/// `[g_lo, g_hi]` [G] on an arm of radius `radius_m` whose yaw rate is at most
/// `yaw_rate_max_rad_s`: `theta = atan(sqrt(G^2 - 1))`, capped at `atan(R Omega_max^2 / g)`.
pub fn theta_range_rad(g_lo: f64, g_hi: f64, radius_m: f64, yaw_rate_max_rad_s: f64) -> (f64, f64) {
    let theta = |g: f64| libm::atan(libm::sqrt((g * g - 1.0).max(0.0)));
    let cap = libm::atan(radius_m * yaw_rate_max_rad_s * yaw_rate_max_rad_s / G0_M_S2);
    (theta(g_lo).min(cap), theta(g_hi).min(cap))
}

impl TubeGuard {
    /// For `platform`, keeping the cabin `margin_deg` inside the CAZ; `acc_reserve_norm` is the
    /// fraction of the tilt acceleration the filter does not use to approach its command;
    /// `anticipate`: also guard against the arm stopping, and against the jumps the stick
    /// announces (a filter without a forecast of its own); else only against the true angle
    /// keeping its present rate (a filter that plans on a forecast). `theta_range_rad` is the
    /// range the true angle can reach ([`theta_range_rad`]): no anticipated motion of the true
    /// angle passes it (the arm cannot go below the G the scaling's floor asks for).
    pub fn new(
        platform: &PlatformConfig,
        margin_deg: f64,
        acc_reserve_norm: f64,
        lead_threshold_g: f64,
        anticipate: bool,
        theta_range_rad: (f64, f64),
        dt_s: f64,
    ) -> Self {
        let acc_max = platform.tilt_acc_max_deg_s2 * RAD_PER_DEG;
        TubeGuard {
            rate_max: platform.tilt_rate_max_deg_s * RAD_PER_DEG,
            acc_max,
            acc_brake: acc_max * (1.0 - 0.5 * acc_reserve_norm),
            yaw_acc_max: platform.yaw_acc_max_deg_s2 * RAD_PER_DEG,
            k_s2: platform.arm_radius_m / G0_M_S2,
            lead_threshold_g,
            margin_rad: margin_deg * RAD_PER_DEG,
            anticipate,
            theta_lo_rad: theta_range_rad.0,
            theta_hi_rad: theta_range_rad.1,
            dt_s,
        }
    }

    /// Does the tilt drive have limits to guard (false on an ideal platform)?
    pub fn is_active(&self) -> bool {
        self.acc_max < f64::INFINITY
    }

    /// `d theta_true / d Omega` [s] at `omega_rad_s`.
    #[inline]
    pub fn dtheta_domega_s(&self, omega_rad_s: f64) -> f64 {
        let x = self.k_s2 * omega_rad_s * omega_rad_s;
        2.0 * self.k_s2 * omega_rad_s / (1.0 + x * x)
    }

    /// Distance [rad] to stop a relative rate `s >= 0` [rad/s]: `s^2 / (2 a_b) + s dt`.
    #[cfg(test)]
    fn stop_distance(&self, s: f64) -> f64 {
        s * s / (2.0 * self.acc_brake) + s * self.dt_s
    }

    /// The largest `s >= 0` with `d(s) + s dt <= room` (`room >= 0`).
    #[inline]
    fn max_closing_rate(&self, room: f64) -> f64 {
        let (a, h) = (self.acc_brake, self.dt_s);
        // s^2 / (2a) + 2 h s - room = 0.
        a * (-2.0 * h + sqrt(4.0 * h * h + 2.0 * room / a))
    }

    /// The largest closing rate `s >= 0` towards an edge `room >= 0` away that closes in at
    /// `|w|` for at most `t_stop` more seconds and then stands still (the true angle reaching the
    /// end of its range). The cabin brakes towards the edge's motion at `a`, so the gap is
    /// `room - s t + a t^2 / 2` while the edge moves. If the cabin would match the edge's rate
    /// first (`s / a <= t_stop`) the bound is [`TubeGuard::max_closing_rate`]'s; else the edge
    /// stops first, and it suffices that the gap is still open then,
    /// `room - s (t_stop + 2 dt) + a t_stop^2 / 2 >= 0`, with the cabin then moving away from
    /// the resting edge (`s - a t_stop <= |w|`); where that does not hold, the first bound.
    #[inline]
    fn max_closing_rate_until(&self, room: f64, w_abs: f64, t_stop: f64) -> f64 {
        let s1 = self.max_closing_rate(room);
        let (a, h) = (self.acc_brake, self.dt_s);
        if !(t_stop * a < s1) {
            return s1;
        }
        let s2 = (room + 0.5 * a * t_stop * t_stop) / (t_stop + 2.0 * h);
        if s2 >= a * t_stop && s2 <= w_abs + a * t_stop {
            s2.max(s1)
        } else {
            s1
        }
    }

    /// Range of the next cabin rate [rad/s] inside the braking envelope of the tube
    /// `[theta_true - c, theta_true + c]` for true-angle rates in `[w_lo, w_hi]`, the true angle
    /// stopping at the end of its range; may come out empty (`lo > hi`).
    fn envelope(&self, x0: f64, theta_true: f64, c: f64, w_lo: f64, w_hi: f64) -> (f64, f64) {
        let h = self.dt_s;
        // How long a falling (rising) true angle can keep its rate before it reaches the
        // lowest (highest) angle the arm can give.
        let t_floor = if w_lo < 0.0 {
            ((theta_true - self.theta_lo_rad) / -w_lo).max(0.0)
        } else {
            f64::INFINITY
        };
        let t_ceiling = if w_hi > 0.0 {
            ((self.theta_hi_rad - theta_true) / w_hi).max(0.0)
        } else {
            f64::INFINITY
        };
        // Upper edge: e1 + d(max(v1 - w_lo, 0)) <= c with e1 = x0 + v1 h - theta_true.
        let room_hi = c - (x0 + w_lo * h - theta_true);
        let hi = if room_hi >= 0.0 {
            w_lo + self.max_closing_rate_until(room_hi, -w_lo, t_floor)
        } else {
            w_lo + room_hi / h // below w_lo: the cabin must move away from the edge now
        };
        // Lower edge, mirrored: e1 - d(max(w_hi - v1, 0)) >= -c.
        let room_lo = c + (x0 + w_hi * h - theta_true);
        let lo = if room_lo >= 0.0 {
            w_hi - self.max_closing_rate_until(room_lo, w_hi, t_ceiling)
        } else {
            w_hi - room_lo / h
        };
        (lo, hi)
    }

    /// The rate to command instead of `proposed` [rad/s], and whether the guard changed it. On an
    /// ideal platform (no tilt limits) it only keeps the next cabin angle inside the tube.
    pub fn clamp_rate(&self, input: &FilterInput, proposed: f64) -> (f64, bool) {
        if !self.is_active() {
            let c = input.caz_rad - self.margin_rad;
            let lo = (input.theta_true_rad - c - input.cabin.x) / self.dt_s;
            let hi = (input.theta_true_rad + c - input.cabin.x) / self.dt_s;
            let v = clip(proposed, lo, hi);
            return (v, v != proposed);
        }
        // d theta_true/dt = theta'(Omega) dOmega/dt, exact from the arm's state.
        let slope = self.dtheta_domega_s(input.omega_rad_s);
        let w_now = slope * input.omega_dot_rad_s2;
        let jump = slope * self.yaw_acc_max;
        let (mut w_lo, mut w_hi) = if self.anticipate {
            (w_now.min(0.0), w_now.max(0.0))
        } else {
            (w_now, w_now)
        };
        if self.anticipate && jump.is_finite() {
            let lead_g = input.g_lead_g - input.g_act_g;
            if lead_g > self.lead_threshold_g {
                w_hi = w_hi.max(jump);
            } else if lead_g < -self.lead_threshold_g {
                w_lo = w_lo.min(-jump);
            }
        }
        let c = input.caz_rad - self.margin_rad;
        let (x0, th) = (input.cabin.x, input.theta_true_rad);
        let (mut lo, mut hi) = self.envelope(x0, th, c, w_lo, w_hi);
        if lo > hi {
            (lo, hi) = self.envelope(x0, th, c, w_now, w_now);
            if lo > hi {
                let mid = 0.5 * (lo + hi);
                (lo, hi) = (mid, mid);
            }
        }
        // What the drive can do this sample (a hair inside, so the follower reproduces it).
        let acc_dt = self.acc_max * self.dt_s * (1.0 - 1e-9);
        let d_lo = (input.cabin.v - acc_dt).max(-self.rate_max);
        let d_hi = (input.cabin.v + acc_dt).min(self.rate_max);
        let v = clip(clip(proposed, lo, hi), d_lo, d_hi);
        (v, v != proposed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_brakes_before_the_edge() {
        let g = TubeGuard::new(
            &PlatformConfig::desdemona(),
            0.0,
            0.0,
            0.05,
            true,
            (-1.0, 2.0),
            0.01,
        );
        // Cabin on the true angle, true angle at rest: the cabin may approach an edge 2 deg away
        // only as fast as it can still stop on it.
        let c = 2.0 * RAD_PER_DEG;
        let (lo, hi) = g.envelope(0.0, 0.0, c, 0.0, 0.0);
        assert!(lo < 0.0 && hi > 0.0 && (lo + hi).abs() < 1e-12);
        assert!(g.stop_distance(hi) + hi * g.dt_s <= c * (1.0 + 1e-12));
        // Beyond the upper edge: the cabin must come back.
        let (_, hi) = g.envelope(c * 1.5, 0.0, c, 0.0, 0.0);
        assert!(hi < 0.0);
    }
}
