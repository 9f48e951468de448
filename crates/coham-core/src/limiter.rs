//! A follower that tracks a command within a range, a rate limit and an acceleration limit.
//!
//! Used for the centrifuge yaw rate (position = `Omega` [rad/s], rate = yaw acceleration,
//! acceleration = yaw jerk) and for the cabin tilt (position = angle [rad]).
//!
//! Law, per sample of length `dt`: with `e` the distance to the (range-clamped) command and
//! `v_ff` the command's own rate, the desired velocity is `v_ff` plus the fastest approach that can
//! still brake to zero relative speed exactly on the command in discrete time,
//! `w = -a dt + sqrt((a dt)^2 + 2 a |e_rel|)` (the positive root of `w^2 + 2 a dt w = 2 a e_rel`).
//! It is then clipped to the rate limit and to `v_prev +- a dt`. Consequences, tested below:
//! the command is reproduced exactly while its own rate and acceleration are within limits; a
//! step is approached at the limits and stopped on, without overshoot; the limits always hold.

use crate::error::{positive, positive_or_inf, ConfigError};
use libm::sqrt;

/// `x` clipped to `[lo, hi]` with plain comparisons (compiles to `maxsd`/`minsd`): the follower
/// only sees finite values, so IEEE `max`/`min` NaN handling would be wasted work per sample.
#[inline(always)]
pub(crate) fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x < lo { lo } else { x };
    if x > hi {
        hi
    } else {
        x
    }
}

/// Limits of one axis, in SI units of its "position" (rad or rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lowest position.
    pub min: f64,
    /// Highest position.
    pub max: f64,
    /// Largest |rate| (> 0, `inf` for none).
    pub rate_max: f64,
    /// Largest |acceleration| (> 0, `inf` for none).
    pub acc_max: f64,
}

/// Built follower coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limiter {
    limits: Limits,
    dt_s: f64,
    inv_dt: f64,
    acc_dt: f64,
    /// `1 / (2 a)` (0 without an acceleration limit).
    inv_two_acc: f64,
    /// Inside `[clear_lo, clear_hi]` the follower can stop before either end from any rate it
    /// may have (empty when the rate is unlimited).
    clear_lo: f64,
    clear_hi: f64,
}

/// Follower state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimiterState {
    /// Position.
    pub x: f64,
    /// Rate over the last sample.
    pub v: f64,
    /// Last (clamped) command, for the command's own rate.
    pub cmd_prev: f64,
}

/// One sample of the follower.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimiterOutput {
    /// Position reached.
    pub x: f64,
    /// Rate over the sample (backward difference).
    pub v: f64,
    /// Acceleration over the sample (backward difference of `v`).
    pub a: f64,
    /// The command was outside the range.
    pub range_limited: bool,
    /// The rate limit clipped the motion.
    pub rate_limited: bool,
    /// The acceleration limit clipped the motion.
    pub acc_limited: bool,
}

impl LimiterState {
    /// At rest on `x` (clamped into the range).
    pub fn at_rest(limiter: &Limiter, x: f64) -> Self {
        let x = limiter.clamp(x);
        LimiterState {
            x,
            v: 0.0,
            cmd_prev: x,
        }
    }
}

impl Limiter {
    /// Every coefficient, for a bitwise comparison (`-0.0` and `0.0` differ: they can give
    /// outputs that differ in the sign of a zero).
    pub(crate) fn coefficients(&self) -> [f64; 10] {
        let l = &self.limits;
        [
            l.min,
            l.max,
            l.rate_max,
            l.acc_max,
            self.dt_s,
            self.inv_dt,
            self.acc_dt,
            self.inv_two_acc,
            self.clear_lo,
            self.clear_hi,
        ]
    }

    /// Validate `limits` (names the fields with the given prefix-free names) and build for `dt_s`.
    pub fn try_build(
        limits: Limits,
        dt_s: f64,
        fields: [&'static str; 4],
    ) -> Result<Self, ConfigError> {
        let [f_min, f_max, f_rate, f_acc] = fields;
        let dt_s = positive(dt_s, "dt_s")?;
        if !limits.min.is_finite() {
            return Err(ConfigError::NonFinite(f_min));
        }
        if limits.max.is_nan() {
            return Err(ConfigError::NonFinite(f_max));
        }
        if !(limits.max > limits.min) {
            return Err(ConfigError::Inconsistent(f_max));
        }
        positive_or_inf(limits.rate_max, f_rate)?;
        positive_or_inf(limits.acc_max, f_acc)?;
        // Distance needed to stop from the rate limit (with a sample's travel to spare); NaN or
        // inf when the rate is unlimited, which leaves the clear zone empty.
        let r = limits.rate_max;
        let stop_margin = r * r * (0.5 / limits.acc_max) + 2.0 * r * dt_s;
        let stop_margin = if stop_margin.is_finite() {
            stop_margin
        } else {
            f64::INFINITY
        };
        Ok(Limiter {
            limits,
            dt_s,
            inv_dt: 1.0 / dt_s,
            acc_dt: limits.acc_max * dt_s,
            inv_two_acc: 0.5 / limits.acc_max,
            clear_lo: limits.min + stop_margin,
            clear_hi: limits.max - stop_margin,
        })
    }

    /// Can the follower, moving at `v` towards a range end `distance` away, still stop before it?
    /// (`v <= braking(distance)` without the square root: `v (v + 2 a dt) <= 2 a d`.)
    /// Divided by `2 a`, branch-free: `v^2 / (2 a) + v dt <= d` (`1 / (2 a)` is 0 without an
    /// acceleration limit).
    #[inline]
    fn can_stop(&self, v: f64, distance: f64) -> bool {
        let v = if v > 0.0 { v } else { 0.0 };
        v * (v * self.inv_two_acc + self.dt_s) <= distance
    }

    /// The largest speed [unit/s] towards a range end `distance` away from which the follower
    /// can still stop before it: `-a dt + sqrt((a dt)^2 + 2 a d)` (`d / dt` without an
    /// acceleration limit, 0 at or beyond the end).
    #[inline]
    fn braking(&self, distance: f64) -> f64 {
        if !(distance > 0.0) {
            0.0
        } else if self.limits.acc_max.is_finite() {
            -self.acc_dt + sqrt(self.acc_dt * self.acc_dt + 2.0 * self.limits.acc_max * distance)
        } else {
            distance * self.inv_dt
        }
    }

    /// The limits this follower enforces.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    #[inline]
    fn clamp(&self, x: f64) -> f64 {
        clip(x, self.limits.min, self.limits.max)
    }

    /// Follow `cmd` for one sample. `cmd` must be finite (the cueing validates its input).
    #[inline]
    pub fn step(&self, st: &mut LimiterState, cmd: f64) -> LimiterOutput {
        let Limits {
            rate_max, acc_max, ..
        } = self.limits;
        let cmd_c = self.clamp(cmd);
        let range_limited = cmd_c != cmd;
        let e = cmd_c - st.x;
        let v_req = e * self.inv_dt;
        // The fastest motion towards each end of the range from which the follower can still
        // stop inside it (the same discrete braking law): the range is a constraint the follower
        // plans for, so the acceleration limit holds up to the range's ends.
        let (d_up, d_down) = (self.limits.max - st.x, st.x - self.limits.min);
        // Fast path, identical to the general law below when the follower is on track
        // (x == previous command), the command's own rate and acceleration are feasible and
        // it can still stop before the end of the range it moves towards (always so far from
        // the ends: then no test).
        let clear = st.x >= self.clear_lo && st.x <= self.clear_hi;
        if st.x == st.cmd_prev
            && v_req.abs() <= rate_max
            && (v_req - st.v).abs() <= self.acc_dt
            && (clear || self.can_stop(v_req, d_up) && self.can_stop(-v_req, d_down))
        {
            let a = (v_req - st.v) * self.inv_dt;
            *st = LimiterState {
                x: cmd_c,
                v: v_req,
                cmd_prev: cmd_c,
            };
            return LimiterOutput {
                x: cmd_c,
                v: v_req,
                a,
                range_limited,
                rate_limited: false,
                acc_limited: false,
            };
        }
        let v_ff_raw = (cmd_c - st.cmd_prev) * self.inv_dt;
        let v_ff = clip(v_ff_raw, -rate_max, rate_max);
        // Error relative to the command's own motion over this sample; exactly 0 when tracking.
        let e_rel = if v_ff == v_ff_raw {
            st.cmd_prev - st.x
        } else {
            e - v_ff * self.dt_s
        };
        let one_step = e_rel.abs() * self.inv_dt;
        let w = if e_rel == 0.0 {
            0.0 // on track: skip the square root
        } else if acc_max.is_finite() {
            let braking =
                -self.acc_dt + sqrt(self.acc_dt * self.acc_dt + 2.0 * acc_max * e_rel.abs());
            braking.min(one_step)
        } else {
            one_step
        };
        let v_des = if e_rel >= 0.0 { v_ff + w } else { v_ff - w };
        let mut v_rate = clip(v_des, -rate_max, rate_max);
        // Brake ahead of the range's ends (the square roots only when one is near).
        if !self.can_stop(v_rate, d_up) {
            v_rate = self.braking(d_up);
        } else if !self.can_stop(-v_rate, d_down) {
            v_rate = -self.braking(d_down);
        }
        let rate_limited = v_rate != v_des;
        let v_lo = st.v - self.acc_dt;
        let v_hi = st.v + self.acc_dt;
        let mut v_new = clip(v_rate, v_lo, v_hi);
        let acc_limited = v_new != v_rate;
        let mut x_new = if v_new == v_req {
            cmd_c
        } else {
            st.x + v_new * self.dt_s
        };
        let x_clamped = self.clamp(x_new);
        if x_clamped != x_new {
            // Safety net for rounding only: the braking towards the range's ends keeps the
            // position inside it.
            x_new = x_clamped;
            v_new = (x_new - st.x) * self.inv_dt;
        }
        let a = (v_new - st.v) * self.inv_dt;
        st.x = x_new;
        st.v = v_new;
        st.cmd_prev = cmd_c;
        LimiterOutput {
            x: x_new,
            v: v_new,
            a,
            range_limited,
            rate_limited,
            acc_limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: [&str; 4] = ["min", "max", "rate", "acc"];

    fn lim(rate: f64, acc: f64) -> Limiter {
        Limiter::try_build(
            Limits {
                min: -10.0,
                max: 10.0,
                rate_max: rate,
                acc_max: acc,
            },
            0.01,
            F,
        )
        .unwrap()
    }

    #[test]
    fn tracks_a_feasible_command_exactly() {
        let l = lim(2.0, 5.0);
        let mut st = LimiterState::at_rest(&l, 0.0);
        for k in 0..500 {
            let t = k as f64 * 0.01;
            let cmd = 0.5 * (1.0 - libm::cos(t)); // starts at rest; rate <= 0.5, acc <= 0.5
            let out = l.step(&mut st, cmd);
            assert_eq!(out.x, cmd);
            assert!(!out.rate_limited && !out.acc_limited);
        }
    }

    #[test]
    fn step_is_approached_at_limits_and_stopped_on_without_overshoot() {
        let l = lim(2.0, 5.0);
        let mut st = LimiterState::at_rest(&l, 0.0);
        let mut max_x: f64 = 0.0;
        for _ in 0..400 {
            let out = l.step(&mut st, 3.0);
            max_x = max_x.max(out.x);
            assert!(out.v.abs() <= 2.0 + 1e-12);
            assert!(out.a.abs() <= 5.0 * (1.0 + 1e-9));
        }
        assert!(max_x <= 3.0, "overshoot to {max_x}");
        assert!(
            (st.x - 3.0).abs() < 1e-12 && st.v == 0.0,
            "settled at {} with v {}",
            st.x,
            st.v
        );
    }

    #[test]
    fn infinite_limits_follow_in_one_sample() {
        let l = lim(f64::INFINITY, f64::INFINITY);
        let mut st = LimiterState::at_rest(&l, 0.0);
        assert_eq!(l.step(&mut st, 4.0).x, 4.0);
        assert_eq!(l.step(&mut st, 12.0).x, 10.0, "clamped to the range");
    }

    #[test]
    fn brakes_ahead_of_the_range_limit_within_the_acceleration_limit() {
        // A command ramping past the range's end at the rate limit: the follower decelerates in
        // time and stops on the end, never exceeding the acceleration limit (it used to clamp
        // the position there and break it).
        let l = lim(2.0, 5.0);
        let mut st = LimiterState::at_rest(&l, 0.0);
        for k in 0..2000 {
            let out = l.step(&mut st, 0.02 * k as f64);
            assert!(out.x <= 10.0, "inside the range");
            assert!(
                out.a.abs() <= 5.0 * (1.0 + 1e-9),
                "step {k}: acceleration {}",
                out.a
            );
        }
        assert!(
            (st.x - 10.0).abs() < 1e-9 && st.v.abs() < 1e-9,
            "stopped on the end: {} {}",
            st.x,
            st.v
        );
    }

    #[test]
    fn refuses_inverted_range() {
        let bad = Limits {
            min: 1.0,
            max: 0.0,
            rate_max: 1.0,
            acc_max: 1.0,
        };
        assert_eq!(
            Limiter::try_build(bad, 0.01, F).unwrap_err(),
            ConfigError::Inconsistent("max")
        );
    }
}
