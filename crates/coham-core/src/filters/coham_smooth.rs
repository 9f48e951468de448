//! `coham-smooth`: the paper's COHAM made fit for a rate- and acceleration-limited tilt drive.
//!
//! It keeps COHAM's structure (`G_maxunf`, LP2 -> `G_max`, a lookup from `[g_low, G_max]` onto
//! `[+caz, -caz]`), with its own parameters (section `[coham_smooth]`: the same four as
//! `[coham]`, with a faster LP2 by default, 4 rad/s: at the paper's 1 rad/s `G_max` lags the
//! 1-1.5 s onsets of our logs and the lookup saturates early), and changes three things:
//!
//! 1. **A C1 lookup.** The paper clamps the interpolation, which leaves corners in the cabin
//!    angle, hence acceleration spikes. Here the normalised lookup `x = 1 - 2 f`,
//!    `f = (G_act - g_low) / (G_max - g_low)`, goes through a C1 saturation: `s(x) = x` through
//!    the middle, and towards `G_max` a cubic Hermite landing over the last `w` of the range,
//!    `s = -(1 - w + w (t + t^2 - t^3))` with `t = (|x| - (1 - w)) / w`, which reaches -1 at
//!    `x = -1` with zero slope. Towards the baseline no landing is needed where `G_act` cannot
//!    fall below `g_low` (the G scaling's floor at or above it, as by default): `x` never passes
//!    1 there, and a landing would only flatten the lookup where gentle pulls live; where it
//!    can, the same landing is used. The deviation then passes a critically damped second-order
//!    low-pass (60 rad/s): its impulse response is non-negative, so it never leaves `[-c, c]`,
//!    and it takes the sample-to-sample steps out of the lookup's motion. (The input's tremor
//!    and noise are the input conditioning's, `crate::conditioning`.)
//! 2. **Drive-aware shaping.** The filter plans the cabin's motion itself with the tilt drive's
//!    rate and acceleration limits, so the drive can follow the command exactly. Each sample it
//!    proposes the limit-respecting approach to the nominal command (the follower law of
//!    [`crate::limiter`] with part of the acceleration held in reserve), then the
//!    [`TubeGuard`](super::guard::TubeGuard) keeps the next cabin state inside a braking envelope
//!    of the CAZ tube for the changes of the true angle's rate that the arm can make next (and no
//!    further than the true angle's range: it stops at the angle of the scaling's floor).
//! 3. **A G-dependent CAZ** (the `[caz]` table at `G_act`, the paper's recommendation) and an
//!    optional **return to true alignment** in steady flight: after `return_after_s` with the arm
//!    at rest and the stick asking for the G the arm gives, the deviation decays towards zero at
//!    `return_rate_deg_s` (one of the paper's pilots noticed the tilt at the baseline); any change
//!    restores it at the same rate scaled by `restore_factor`. Off by default (`inf`).
//!
//! On an ideal platform (no tilt limits) the shaping is the identity and the filter is COHAM with
//! the C1 lookup, inside the CAZ by construction. The defaults were chosen on the corpus of
//! realistic logs (docs/corpus.md, docs/filters.md: how).

use super::coham::{Coham, CohamConfig, CohamState};
use super::guard::TubeGuard;
use super::{BuildContext, Filter, FilterInput, FilterOutput};
use crate::error::ConfigError;
use crate::flags;
use crate::limiter::Limiter;
use crate::lowpass::{Lp2, Lp2Config, Lp2State};
use crate::ranges::Range;
use crate::RAD_PER_DEG;

crate::section! {
    /// `coham-smooth` parameters (section `[coham_smooth]`; the CAZ comes from `[caz]`).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct CohamSmoothConfig in ["coham_smooth"] {
        /// COHAM's four parameters for this filter (floor of G_maxunf, low end of the lookup,
        /// LP2 damping and natural frequency), with a faster LP2 by default.
        coham: CohamConfig = CohamConfig {
            lp2_natural_freq_rad_s: 4.0,
            ..CohamConfig::DEFAULT
        }, nested;
        /// Width of the C1 saturation of the normalised lookup (0-1].
        soft_clamp_width_norm: f64 = 0.5, number("-", Range::closed(0.01, 1.0));
        /// Natural frequency of the critically damped low-pass on the deviation.
        deviation_filter_freq_rad_s: f64 = 60.0, number("rad/s", Range::closed(0.1, 1000.0).and("frequency x dt_s <= 50"));
        /// The nominal deviation stays this far inside the CAZ.
        nominal_margin_deg: f64 = 0.3, number("deg", Range::closed(0.0, 45.0).max_excl().and("below the narrowest CAZ half-width"));
        /// The braking envelope keeps the cabin this far inside the CAZ.
        guard_margin_deg: f64 = 0.05, number("deg", Range::closed(0.0, 45.0).max_excl().and("below the narrowest CAZ half-width"));
        /// Fraction of the tilt acceleration limit kept in reserve for the envelope [0-1).
        acc_reserve_norm: f64 = 0.2, number("-", Range::closed(0.0, 0.95).max_excl());
        /// G_lead - G_act beyond which the arm is expected to accelerate at its limit.
        lead_threshold_g: f64 = 0.1, number("G", Range::closed(0.001, 10.0));
        /// Steady flight before the deviation returns to true alignment (inf: never).
        return_after_s: f64 = f64::INFINITY, number("s", Range::at_least(0.0).inf("never"));
        /// Rate of the return to true alignment (the CAZ study tilted its subjects at 0.4 deg/s).
        return_rate_deg_s: f64 = 0.3, number("deg/s", Range::closed(0.001, 100.0));
        /// How much faster the deviation is restored than returned.
        restore_factor: f64 = 10.0, number("-", Range::closed(1.0, 1000.0));
    }
}

/// Built `coham-smooth`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamSmooth {
    coham: Coham,
    /// Width of the C1 saturation's landing towards `G_max`, and towards the baseline (0 where
    /// `G_act` cannot fall below `g_low`).
    sat_w: f64,
    sat_w_low: f64,
    nominal_margin_rad: f64,
    /// Critically damped low-pass on the deviation.
    deviation_lp: Lp2,
    /// Approach follower (tilt rate limit, acceleration limit less the reserve).
    approach: Limiter,
    guard: TubeGuard,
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
    /// The deviation's low-pass `[U, dU/dt]` [rad, rad/s].
    pub deviation: Lp2State,
}

impl CohamSmooth {
    /// The C1 saturation `s(x)` of the module docs: slope 1 through 0; towards `G_max`
    /// (`x < 0`) a cubic landing over the last `w` that reaches -1 at `x = -1` with zero slope;
    /// towards the baseline (`x > 0`) the same landing only where `G_act` can fall below
    /// `g_low` (else `x` never passes 1 and the clamp there is never crossed).
    #[inline]
    fn saturate(&self, x: f64) -> f64 {
        let (a, w) = if x < 0.0 {
            (-x, self.sat_w)
        } else {
            (x, self.sat_w_low)
        };
        let y = if a <= 1.0 - w {
            a
        } else if a < 1.0 {
            // Hermite from (1 - w, 1 - w) with slope 1 to (1, 1) with slope 0, t in [0, 1].
            let t = (a - (1.0 - w)) / w;
            1.0 - w + w * (t + t * t - t * t * t)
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

    /// The nominal deviation from the true angle [rad] for `G_act` = `g_act_g`, the lookup's
    /// upper end `g_max_g`, the CAZ half-width `caz_rad` at `G_act`, and the state's return
    /// factor.
    #[inline]
    pub fn nominal_deviation_rad(
        &self,
        st: &CohamSmoothState,
        g_act_g: f64,
        g_max_g: f64,
        caz_rad: f64,
    ) -> f64 {
        (caz_rad - self.nominal_margin_rad) * self.lookup_norm(g_act_g, g_max_g) * st.return_factor
    }
}

impl Filter for CohamSmooth {
    type State = CohamSmoothState;

    type Config<'a> = &'a CohamSmoothConfig;

    fn try_build(c: &CohamSmoothConfig, cx: &BuildContext<'_>) -> Result<Self, ConfigError> {
        c.validate()?;
        let dt_s = cx.dt_s;
        let coham = Coham::try_build_section(&c.coham, "coham_smooth", dt_s)?;
        let (w, nominal, guard) = (
            c.soft_clamp_width_norm,
            c.nominal_margin_deg,
            c.guard_margin_deg,
        );
        // Margins must leave a tube: the CAZ table's narrowest half-width bounds them.
        let caz_min_deg = cx.caz.min_half_width_deg();
        if nominal >= caz_min_deg {
            return Err(ConfigError::OutOfRange("coham_smooth.nominal_margin_deg"));
        }
        if guard >= caz_min_deg {
            return Err(ConfigError::OutOfRange("coham_smooth.guard_margin_deg"));
        }
        let (reserve, lead_threshold_g) = (c.acc_reserve_norm, c.lead_threshold_g);
        let (return_rate, restore) = (c.return_rate_deg_s, c.restore_factor);
        let p = cx.platform;
        let approach = p.tilt_limiter(dt_s, 1.0 - reserve)?;
        // The return factor moves the baseline deviation (the narrowest CAZ less the nominal
        // margin) at return_rate deg/s.
        let return_step = return_rate / (caz_min_deg - nominal) * dt_s;
        let deviation_lp = Lp2::try_build_named(
            &Lp2Config {
                damping: 1.0,
                natural_freq_rad_s: c.deviation_filter_freq_rad_s,
            },
            dt_s,
            [
                "coham_smooth.deviation_filter_freq_rad_s",
                "coham_smooth.deviation_filter_freq_rad_s",
            ],
        )?;
        Ok(CohamSmooth {
            coham,
            deviation_lp,
            sat_w: w,
            // G_act below g_low only where the scaling's floor is (the landing is then needed).
            sat_w_low: if cx.g_scale.y_min() < c.coham.g_low_g {
                w
            } else {
                0.0
            },
            nominal_margin_rad: nominal * RAD_PER_DEG,
            approach,
            guard: TubeGuard::new(
                p,
                guard,
                reserve,
                lead_threshold_g,
                true,
                super::guard::theta_range_of(cx),
                dt_s,
            ),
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
            deviation: Lp2State::steady(u),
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
        let u = self.nominal_deviation_rad(st, input.g_act_g, g_max_filt_g, input.caz_rad);
        let theta_nominal = input.theta_true_rad + self.deviation_lp.step(&mut st.deviation, u);
        let nominal_prev = core::mem::replace(&mut st.nominal_prev_rad, theta_nominal);
        let out = |theta_cmd_rad, flags| FilterOutput {
            theta_cmd_rad,
            g_max_unf_g,
            g_max_filt_g,
            flags,
        };
        if !self.guard.is_active() {
            // No acceleration limit: nothing to shape, but the tube still holds (the low-passed
            // deviation can lag a CAZ table that narrows with G).
            let proposed = (theta_nominal - input.cabin.x) / self.dt_s;
            let (v, changed) = self.guard.clamp_rate(input, proposed);
            if changed {
                return out(input.cabin.x + v * self.dt_s, fl | flags::TUBE_GUARD);
            }
            return out(theta_nominal, fl);
        }
        // Approach the nominal command within the drive's limits, less the reserve, then guard.
        let mut probe = input.cabin;
        probe.cmd_prev = nominal_prev;
        let proposed = self.approach.step(&mut probe, theta_nominal);
        let (v, changed) = self.guard.clamp_rate(input, proposed.v);
        if changed {
            fl |= flags::TUBE_GUARD;
            return out(input.cabin.x + v * self.dt_s, fl);
        }
        out(proposed.x, fl)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn build(c: &CohamSmoothConfig) -> Result<CohamSmooth, ConfigError> {
        let cx = BuildContext {
            dt_s: 0.01,
            platform: &crate::platform::PlatformConfig::DEFAULT,
            caz: &crate::caz::CazConfig::default(),
            g_scale: &crate::gscale::default_table(),
            stick_law: &crate::stick::default_table(),
        };
        CohamSmooth::try_build(c, &cx)
    }

    fn built() -> CohamSmooth {
        build(&CohamSmoothConfig::DEFAULT).unwrap()
    }

    fn slope_jump(f: &CohamSmooth, x: f64) -> f64 {
        let h = 1e-7;
        let d_left = (f.saturate(x) - f.saturate(x - h)) / h;
        let d_right = (f.saturate(x + h) - f.saturate(x)) / h;
        (d_left - d_right).abs()
    }

    #[test]
    fn saturation_is_c1_where_it_is_crossed_and_reaches_one_at_the_ends() {
        let f = built();
        assert_eq!(f.saturate(1.0), 1.0);
        assert_eq!(f.saturate(-1.0), -1.0);
        assert_eq!(f.saturate(3.0), 1.0);
        assert_eq!(f.saturate(-3.0), -1.0);
        assert_eq!(f.saturate(0.0), 0.0);
        // Towards G_max: C1 through the landing (width 0.5 by default), zero slope at -1.
        for x in [
            -1.2, -1.0, -0.95, -0.7, -0.5, -0.49, -0.3, 0.0, 0.2, 0.7, 0.999,
        ] {
            assert!(slope_jump(&f, x) < 1e-5, "slope jumps at {x}");
            assert!(f.saturate(x).abs() <= 1.0);
        }
        assert!(
            ((f.saturate(-1.0 + 1e-6) + 1.0) / 1e-6).abs() < 1e-3,
            "flat at -1"
        );
        // Towards the baseline, with the default scaling (floor 1.4 G = g_low): the lookup is
        // linear all the way, so gentle pulls see its whole slope. Its clamp at x = 1 is never
        // crossed: G_act is never below g_low.
        for x in [0.1, 0.5, 0.9, 0.99, 1.0] {
            assert_eq!(f.saturate(x), x);
        }
        assert!(slope_jump(&f, 1.0) > 0.9);
    }

    #[test]
    fn with_a_baseline_below_g_low_the_baseline_end_lands_too() {
        let mut c = CohamSmoothConfig::DEFAULT;
        c.coham.g_low_g = 1.5;
        let f = build(&c).unwrap();
        for x in [0.3, 0.5, 0.51, 0.9, 1.0, 1.1] {
            assert!(slope_jump(&f, x) < 1e-5, "slope jumps at {x}");
        }
        assert_eq!(f.saturate(1.0), 1.0);
    }
}
