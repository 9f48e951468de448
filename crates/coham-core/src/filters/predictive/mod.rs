//! `predictive`: receding-horizon optimisation of the cabin path on a forecast of the true angle.
//!
//! Every `replan_s` the filter forecasts the true alignment angle over `horizon_s` (see
//! [`forecast`]: the stick and its trend, an aircraft response model, Calc Gact and the arm's
//! own drive), then plans the cabin's motion over that horizon by solving a small convex problem
//! (see [`qp`]): stay inside the CAZ tube around the forecast, within the tilt drive's rate and
//! acceleration limits, starting from the cabin's present state, while minimising the peak and
//! the sum of squares of the cross-coupled product `Omega theta_dot`, the acceleration, and the
//! distance from `coham-smooth`'s preferred deviation (COHAM's lead at low G, lag at high G,
//! which positions the cabin for what lies beyond the horizon). Between replans the cabin follows
//! the plan, whose piecewise-constant accelerations the drive reproduces exactly.
//!
//! The forecast is wrong whenever the pilot does something new, so every command also passes
//! `coham-smooth`'s [`TubeGuard`](super::guard::TubeGuard). When the solver has not converged
//! within `max_iterations` the filter keeps the last plan while it still covers the next replan,
//! else it takes `coham-smooth`'s command, and flags [`crate::flags::FILTER_FALLBACK`].
//!
//! Fixed memory (the plan and the solver's iterates live in [`PredictiveState`], the scratch on
//! the stack), bounded time per step (the iteration cap), no allocation.

pub mod forecast;
pub mod qp;

use super::coham_smooth::{CohamSmooth, CohamSmoothConfig, CohamSmoothState};
use super::guard::TubeGuard;
use super::{BuildContext, Filter, FilterInput, FilterOutput};
use crate::error::ConfigError;
use crate::flags;
use crate::ranges::Range;
use crate::{DEG_PER_RAD, RAD_PER_DEG};
use forecast::{ForecastParams, ForecastState, Forecaster};
use qp::{Iterates, Outcome, Problem, Settings, Weights, Workspace, MAX_KNOTS};

/// Widest spacing of the knots [s].
const MAX_KNOT_SPACING_S: f64 = 0.2;
/// Largest solver iteration cap: a replan's time is about proportional to it (1000 iterations
/// at 24 knots took 5.5 ms on the 2-core development machine), so 100 stays well inside a
/// 10 ms sample.
const MAX_ITERATIONS: f64 = 100.0;

crate::section! {
    /// `predictive` parameters (section `[predictive]`; it is built on `coham-smooth`, whose
    /// section `[coham_smooth]` gives its preferred deviation, guard and fallback, and uses
    /// `[caz]`). The forecast's model as measured for the JSBSim F-16 (docs/filters.md); the
    /// weights, the margin and the reserve chosen by a search on the corpus of realistic logs
    /// (docs/filters.md, "How the defaults were chosen").
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct PredictiveConfig in ["predictive"] {
        /// Planning horizon.
        horizon_s: f64 = 2.4, number("s", Range::closed(0.1, 8.0).and("knots at most 0.2 s and at least dt_s apart"));
        /// Knots over the horizon (2-40; horizon_s / knots from one sample to 0.2 s).
        knots: f64 = 24.0, number("-", Range::closed(2.0, 40.0).whole().and("at most 0.2 s and at least dt_s apart"));
        /// Time between replans (at least one sample).
        replan_s: f64 = 0.05, number("s", Range::at_least(0.001).and("at most the horizon less one knot spacing"));
        /// Natural frequency of the aircraft's Nz response to the stick (forecast model).
        aircraft_natural_freq_rad_s: f64 = 4.0, number("rad/s", Range::closed(0.1, 100.0));
        /// Damping of the aircraft's Nz response (forecast model).
        aircraft_damping: f64 = 0.8, number("-", Range::closed(0.05, 10.0));
        /// How far ahead the stick's trend is extrapolated.
        stick_lead_s: f64 = 0.5, number("s", Range::closed(0.0, 5.0));
        /// Time constant of the stick-rate filter.
        stick_rate_tau_s: f64 = 0.2, number("s", Range::closed(0.001, 10.0));
        /// Time constant of the Nz-rate filter.
        nz_rate_tau_s: f64 = 0.05, number("s", Range::closed(0.001, 10.0));
        /// Weight of the squared cross-coupled product.
        rate_weight: f64 = 0.4, number("-", Range::closed(0.0, 1e6).and("rate, acc and deviation weights not all 0"));
        /// Weight of the peak cross-coupled product over the horizon.
        peak_weight: f64 = 1.2, number("-", Range::closed(0.0, 1e6));
        /// Weight of the squared cabin acceleration.
        acc_weight: f64 = 0.0002, number("-", Range::closed(0.0, 1e6));
        /// Weight of the squared distance from the preferred (coham-smooth) deviation.
        deviation_weight: f64 = 13.0, number("-", Range::closed(0.0, 1e6));
        /// Weight of that distance at the end of the horizon.
        terminal_weight: f64 = 24.0, number("-", Range::closed(0.0, 1e6));
        /// The plan keeps this far inside the CAZ.
        tube_margin_deg: f64 = 0.1, number("deg", Range::closed(0.0, 45.0).max_excl().and("below the narrowest CAZ half-width"));
        /// Fraction of the tilt acceleration limit the plan leaves unused [0-1).
        acc_reserve_norm: f64 = 0.06, number("-", Range::closed(0.0, 0.95).max_excl());
        /// Solver iteration cap per replan (1-100).
        max_iterations: f64 = 40.0, number("-", Range::closed(1.0, MAX_ITERATIONS).whole());
    }
}

/// Near-hard tube: the plan's penalty per degree (and per degree squared) outside the CAZ.
const TUBE_LINEAR: f64 = 5e4;
const TUBE_QUADRATIC: f64 = 1e4;
/// Limits the plan uses on an ideal (unlimited) tilt drive [deg/s, deg/s^2].
const IDEAL_RATE_DEG_S: f64 = 1e3;
const IDEAL_ACC_DEG_S2: f64 = 1e4;

/// Built `predictive`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Predictive {
    smooth: CohamSmooth,
    guard: TubeGuard,
    forecaster: Forecaster,
    settings: Settings,
    weights: Weights,
    tube_margin_deg: f64,
    acc_max_deg_s2: f64,
    rate_max_deg_s: f64,
    replan_every: u32,
    dt_s: f64,
}

/// The plan being followed: anchored at the cabin's state when it was made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Cabin angle [rad] and rate [rad/s] at the anchor.
    pub x0_rad: f64,
    /// See `x0_rad`.
    pub v0_rad_s: f64,
    /// Acceleration on each knot interval [rad/s^2].
    pub acc_rad_s2: [f64; MAX_KNOTS],
    /// Samples since the anchor.
    pub age: u32,
    /// False until a first plan exists (or after the fallback gave up on the last one).
    pub valid: bool,
}

/// `predictive` state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictiveState {
    /// `coham-smooth`'s state (preferred deviation, guard, fallback).
    pub smooth: CohamSmoothState,
    /// The forecaster's filters.
    pub forecast: ForecastState,
    /// The solver's iterates (warm start).
    pub iterates: Iterates,
    /// The plan being followed.
    pub plan: Plan,
    /// Samples until the next replan.
    pub until_replan: u32,
    /// The last horizon problem and the solver's outcome on it (for diagnostics and the
    /// cross-check against another solver).
    pub problem: Problem,
    /// See `problem`.
    pub outcome: Outcome,
    /// This sample replanned.
    pub replanned: bool,
    /// The cabin's rate over the sample before the last [rad/s] (with the last one, its last
    /// acceleration).
    pub cabin_rate_prev_rad_s: f64,
}

impl Predictive {
    /// The plan's cabin angle [rad] `tau` seconds after its anchor.
    fn plan_angle_rad(&self, plan: &Plan, tau: f64) -> f64 {
        let h = self.forecaster.h_s;
        let (mut x, mut v, mut t) = (plan.x0_rad, plan.v0_rad_s, 0.0);
        let last = self.forecaster.knots - 1;
        let mut j = 0;
        while j < last && t + h <= tau {
            let a = plan.acc_rad_s2[j];
            x += v * h + 0.5 * a * h * h;
            v += a * h;
            t += h;
            j += 1;
        }
        let r = tau - t;
        x + v * r + 0.5 * plan.acc_rad_s2[j] * r * r
    }

    /// Forecast and solve; returns the new plan and whether the solver converged.
    ///
    /// The plan starts at this sample's time `t_k`, where the forecast starts too. The cabin's
    /// state is known at `t_{k-1}` (its position, and its rate as a backward difference, i.e. at
    /// `t_{k-1} - dt/2`); its last acceleration `a_p` carries it to `t_k`: `x0 = x + (v + a_p dt)
    /// dt`, `v0 = v + 3/2 a_p dt`. The follower then reproduces the plan's accelerations from the
    /// first sample on (the first one averaged with `a_p`).
    fn replan(&self, st: &mut PredictiveState, input: &FilterInput, a_p: f64) -> (Plan, bool) {
        let f = self.forecaster.forecast(&st.forecast, input.yaw);
        let m = self.forecaster.knots;
        let dt = self.dt_s;
        let x0 = input.cabin.x + (input.cabin.v + a_p * dt) * dt;
        let v0 = input.cabin.v + 1.5 * a_p * dt;
        let mut pb = Problem {
            knots: m,
            h_s: self.forecaster.h_s,
            e0_deg: (x0 - input.theta_true_rad) * DEG_PER_RAD,
            v0_deg_s: v0 * DEG_PER_RAD,
            dtheta_deg: [0.0; MAX_KNOTS],
            omega_rad_s: f.omega_rad_s,
            caz_deg: [0.0; MAX_KNOTS],
            u_pref_deg: [0.0; MAX_KNOTS],
            acc_max_deg_s2: self.acc_max_deg_s2,
            rate_max_deg_s: self.rate_max_deg_s,
            weights: self.weights,
        };
        let mut prev = input.theta_true_rad;
        // The lookup's upper end: coham-smooth's G_max for the next sample.
        let g_max_g = st.smooth.coham.lp2.x[0];
        for j in 0..m {
            pb.dtheta_deg[j] = (prev - f.theta_true_rad[j]) * DEG_PER_RAD;
            prev = f.theta_true_rad[j];
            pb.caz_deg[j] = (f.caz_rad[j] * DEG_PER_RAD - self.tube_margin_deg).max(0.05);
            pb.u_pref_deg[j] =
                self.smooth
                    .nominal_deviation_rad(&st.smooth, f.g_act_g[j], g_max_g, f.caz_rad[j])
                    * DEG_PER_RAD;
        }
        let mut ws = Workspace::new();
        let out = qp::solve(&pb, &self.settings, &mut st.iterates, &mut ws);
        st.problem = pb;
        st.outcome = out;
        let mut plan = Plan {
            x0_rad: x0,
            v0_rad_s: v0,
            acc_rad_s2: [0.0; MAX_KNOTS],
            age: 0,
            valid: true,
        };
        let h = self.forecaster.h_s;
        for j in 0..m {
            let a = st.iterates.rate_step_deg_s(j) / h * RAD_PER_DEG;
            plan.acc_rad_s2[j] = a.clamp(
                -self.acc_max_deg_s2 * RAD_PER_DEG,
                self.acc_max_deg_s2 * RAD_PER_DEG,
            );
        }
        let finite_plan = plan.acc_rad_s2[..m].iter().all(|a| a.is_finite());
        if !finite_plan {
            st.iterates = Iterates::ZERO; // never warm-start from a broken solve
        }
        (plan, out.converged && finite_plan)
    }
}

impl Filter for Predictive {
    type State = PredictiveState;

    type Config<'a> = (&'a PredictiveConfig, &'a CohamSmoothConfig);

    fn try_build(
        (c, s): (&PredictiveConfig, &CohamSmoothConfig),
        cx: &BuildContext<'_>,
    ) -> Result<Self, ConfigError> {
        c.validate()?;
        let dt_s = cx.dt_s;
        let smooth = CohamSmooth::try_build(s, cx)?;
        let knots = c.knots as usize;
        let h_s = c.horizon_s / knots as f64;
        // The tube holds at the knots only: between them the cabin's quadratic path departs
        // from the forecast by about |a - theta_true''| h^2 / 8, 0.1 deg at 0.2 s.
        if h_s > MAX_KNOT_SPACING_S {
            return Err(ConfigError::OutOfRange("predictive.knots"));
        }
        if h_s < dt_s * (1.0 - 1e-9) {
            return Err(ConfigError::Inconsistent("predictive.knots"));
        }
        if c.replan_s > h_s * (knots as f64 - 1.0) {
            return Err(ConfigError::OutOfRange("predictive.replan_s"));
        }
        let weights = Weights {
            rate: c.rate_weight,
            peak: c.peak_weight,
            acc: c.acc_weight,
            deviation: c.deviation_weight,
            terminal: c.terminal_weight,
            tube_linear: TUBE_LINEAR,
            tube_quadratic: TUBE_QUADRATIC,
        };
        if weights.rate + weights.acc + weights.deviation == 0.0 {
            return Err(ConfigError::Inconsistent("predictive.rate_weight"));
        }
        let margin = c.tube_margin_deg;
        if margin >= cx.caz.min_half_width_deg() {
            return Err(ConfigError::OutOfRange("predictive.tube_margin_deg"));
        }
        let (reserve, iters, replan_s) = (c.acc_reserve_norm, c.max_iterations, c.replan_s);
        let p = cx.platform;
        let caz = cx.caz.try_build()?;
        let forecaster = Forecaster::new(
            &ForecastParams {
                knots,
                h_s,
                wn_rad_s: c.aircraft_natural_freq_rad_s,
                zeta: c.aircraft_damping,
                stick_lead_s: c.stick_lead_s,
                nz_rate_tau_s: c.nz_rate_tau_s,
                stick_rate_tau_s: c.stick_rate_tau_s,
            },
            p,
            *cx.g_scale,
            *cx.stick_law,
            caz,
            dt_s,
        )?;
        Ok(Predictive {
            smooth,
            guard: TubeGuard::new(
                p,
                s.guard_margin_deg,
                reserve,
                s.lead_threshold_g,
                false,
                super::guard::theta_range_of(cx),
                dt_s,
            ),
            forecaster,
            settings: Settings {
                max_iterations: iters as u32,
                ..Settings::default()
            },
            weights,
            tube_margin_deg: margin,
            acc_max_deg_s2: (p.tilt_acc_max_deg_s2 * (1.0 - reserve)).min(IDEAL_ACC_DEG_S2),
            rate_max_deg_s: p.tilt_rate_max_deg_s.min(IDEAL_RATE_DEG_S),
            replan_every: (libm::round(replan_s / dt_s) as u32).max(1),
            dt_s,
        })
    }

    fn steady(&self, input: &FilterInput) -> (PredictiveState, f64) {
        let (smooth, cmd) = self.smooth.steady(input);
        let st = PredictiveState {
            smooth,
            forecast: self.forecaster.steady(input.nz_g, input.stick_pitch_lbf),
            iterates: Iterates::ZERO,
            plan: Plan {
                x0_rad: cmd,
                v0_rad_s: 0.0,
                acc_rad_s2: [0.0; MAX_KNOTS],
                age: 0,
                valid: true,
            },
            until_replan: 0,
            problem: Problem::EMPTY,
            outcome: Outcome::NONE,
            replanned: false,
            cabin_rate_prev_rad_s: 0.0,
        };
        (st, cmd)
    }

    fn step(&self, st: &mut PredictiveState, input: &FilterInput) -> FilterOutput {
        // coham-smooth runs alongside: its LP2 gives the preferred deviation, its command the
        // fallback.
        let fallback = self.smooth.step(&mut st.smooth, input);
        self.forecaster
            .update(&mut st.forecast, input.nz_g, input.stick_pitch_lbf);
        let mut fl = 0;
        st.replanned = st.until_replan == 0;
        let cabin_acc = (input.cabin.v - st.cabin_rate_prev_rad_s) / self.dt_s;
        st.cabin_rate_prev_rad_s = input.cabin.v;
        if st.replanned {
            st.until_replan = self.replan_every;
            let (plan, ok) = self.replan(st, input, cabin_acc);
            if ok {
                st.plan = plan;
            } else {
                fl |= flags::FILTER_FALLBACK;
                // Keep the last plan while it still covers the next replan, else give it up.
                let horizon = self.forecaster.h_s * (self.forecaster.knots - 1) as f64;
                let needed = (st.plan.age + self.replan_every) as f64 * self.dt_s;
                st.plan.valid &= needed <= horizon;
            }
        }
        st.until_replan -= 1;
        let out = |theta_cmd_rad, flags| FilterOutput {
            theta_cmd_rad,
            g_max_unf_g: input.g_act_g,
            g_max_filt_g: input.g_act_g,
            flags,
        };
        if !st.plan.valid {
            return out(
                fallback.theta_cmd_rad,
                fl | fallback.flags | flags::FILTER_FALLBACK,
            );
        }
        let target = self.plan_angle_rad(&st.plan, st.plan.age as f64 * self.dt_s);
        st.plan.age += 1;
        let proposed = (target - input.cabin.x) / self.dt_s;
        let (v, changed) = self.guard.clamp_rate(input, proposed);
        if changed {
            fl |= flags::TUBE_GUARD;
            return out(input.cabin.x + v * self.dt_s, fl);
        }
        out(target, fl)
    }
}
