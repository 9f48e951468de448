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

use super::coham_smooth::{CohamSmooth, CohamSmoothState};
use super::guard::TubeGuard;
use super::{Filter, FilterInput, FilterOutput};
use crate::error::{finite, positive, ConfigError};
use crate::flags;
use crate::schema::{number, Visitor};
use crate::{CueConfig, DEG_PER_RAD, RAD_PER_DEG};
use forecast::{ForecastParams, ForecastState, Forecaster};
use qp::{Iterates, Outcome, Problem, Settings, Weights, Workspace, MAX_KNOTS};

/// Widest spacing of the knots [s].
const MAX_KNOT_SPACING_S: f64 = 0.2;
/// Largest solver iteration cap: a replan's time is about proportional to it (1000 iterations
/// at 24 knots took 5.5 ms on the 2-core development machine), so 100 stays well inside a
/// 10 ms sample.
const MAX_ITERATIONS: f64 = 100.0;

/// `predictive` parameters (section `[predictive]`; it also uses `[coham_smooth]` for its
/// preferred deviation, guard and fallback, and `[caz]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictiveConfig {
    /// Planning horizon [s].
    pub horizon_s: f64,
    /// Knots over the horizon (2 to 40, spaced between one sample and 0.2 s) [-].
    pub knots: f64,
    /// Time between replans [s] (at least one sample).
    pub replan_s: f64,
    /// Natural frequency of the aircraft's `Nz` response to the stick [rad/s].
    pub aircraft_natural_freq_rad_s: f64,
    /// Damping of that response [-].
    pub aircraft_damping: f64,
    /// How far ahead the stick's trend is extrapolated [s].
    pub stick_lead_s: f64,
    /// Time constant of the stick-rate filter [s].
    pub stick_rate_tau_s: f64,
    /// Time constant of the `Nz`-rate filter [s].
    pub nz_rate_tau_s: f64,
    /// Weight of the squared cross-coupled product `(Omega theta_dot)^2` [-].
    pub rate_weight: f64,
    /// Weight of its peak over the horizon [-].
    pub peak_weight: f64,
    /// Weight of the squared cabin acceleration [-].
    pub acc_weight: f64,
    /// Weight of the squared distance from the preferred deviation [-].
    pub deviation_weight: f64,
    /// The same at the end of the horizon [-].
    pub terminal_weight: f64,
    /// The plan keeps this far inside the CAZ [deg].
    pub tube_margin_deg: f64,
    /// Fraction of the tilt acceleration limit the plan leaves unused [-].
    pub acc_reserve_norm: f64,
    /// Solver iteration cap per replan (1 to 100) [-].
    pub max_iterations: f64,
}

impl Default for PredictiveConfig {
    /// The forecast's model as measured for the JSBSim F-16 (docs/filters.md); the weights, the
    /// margin and the reserve chosen by a search on the corpus of realistic logs
    /// (docs/filters.md, "How the defaults were chosen").
    fn default() -> Self {
        PredictiveConfig {
            horizon_s: 2.4,
            knots: 24.0,
            replan_s: 0.05,
            aircraft_natural_freq_rad_s: 4.0,
            aircraft_damping: 0.8,
            stick_lead_s: 0.5,
            stick_rate_tau_s: 0.2,
            nz_rate_tau_s: 0.05,
            rate_weight: 0.4,
            peak_weight: 1.2,
            acc_weight: 0.0002,
            deviation_weight: 13.0,
            terminal_weight: 24.0,
            tube_margin_deg: 0.1,
            acc_reserve_norm: 0.06,
            max_iterations: 40.0,
        }
    }
}

impl PredictiveConfig {
    /// The schema of section `[predictive]`.
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        const S: &str = "predictive";
        number(
            v,
            S,
            "horizon_s",
            "s",
            "Planning horizon.",
            &mut self.horizon_s,
        )?;
        number(
            v,
            S,
            "knots",
            "-",
            "Knots over the horizon (2-40; horizon_s / knots from one sample to 0.2 s).",
            &mut self.knots,
        )?;
        number(
            v,
            S,
            "replan_s",
            "s",
            "Time between replans (at least one sample).",
            &mut self.replan_s,
        )?;
        number(
            v,
            S,
            "aircraft_natural_freq_rad_s",
            "rad/s",
            "Natural frequency of the aircraft's Nz response to the stick (forecast model).",
            &mut self.aircraft_natural_freq_rad_s,
        )?;
        number(
            v,
            S,
            "aircraft_damping",
            "-",
            "Damping of the aircraft's Nz response (forecast model).",
            &mut self.aircraft_damping,
        )?;
        number(
            v,
            S,
            "stick_lead_s",
            "s",
            "How far ahead the stick's trend is extrapolated.",
            &mut self.stick_lead_s,
        )?;
        number(
            v,
            S,
            "stick_rate_tau_s",
            "s",
            "Time constant of the stick-rate filter.",
            &mut self.stick_rate_tau_s,
        )?;
        number(
            v,
            S,
            "nz_rate_tau_s",
            "s",
            "Time constant of the Nz-rate filter.",
            &mut self.nz_rate_tau_s,
        )?;
        number(
            v,
            S,
            "rate_weight",
            "-",
            "Weight of the squared cross-coupled product.",
            &mut self.rate_weight,
        )?;
        number(
            v,
            S,
            "peak_weight",
            "-",
            "Weight of the peak cross-coupled product over the horizon.",
            &mut self.peak_weight,
        )?;
        number(
            v,
            S,
            "acc_weight",
            "-",
            "Weight of the squared cabin acceleration.",
            &mut self.acc_weight,
        )?;
        number(
            v,
            S,
            "deviation_weight",
            "-",
            "Weight of the squared distance from the preferred (coham-smooth) deviation.",
            &mut self.deviation_weight,
        )?;
        number(
            v,
            S,
            "terminal_weight",
            "-",
            "Weight of that distance at the end of the horizon.",
            &mut self.terminal_weight,
        )?;
        number(
            v,
            S,
            "tube_margin_deg",
            "deg",
            "The plan keeps this far inside the CAZ.",
            &mut self.tube_margin_deg,
        )?;
        number(
            v,
            S,
            "acc_reserve_norm",
            "-",
            "Fraction of the tilt acceleration limit the plan leaves unused [0-1).",
            &mut self.acc_reserve_norm,
        )?;
        number(
            v,
            S,
            "max_iterations",
            "-",
            "Solver iteration cap per replan (1-100).",
            &mut self.max_iterations,
        )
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

    fn try_build(config: &CueConfig, dt_s: f64) -> Result<Self, ConfigError> {
        let c = &config.predictive;
        let smooth = CohamSmooth::try_build(config, dt_s)?;
        let horizon_s = positive(c.horizon_s, "predictive.horizon_s")?;
        if horizon_s > 10.0 {
            return Err(ConfigError::OutOfRange("predictive.horizon_s"));
        }
        let knots = finite(c.knots, "predictive.knots")?;
        if !(2.0..=MAX_KNOTS as f64).contains(&knots) || libm::trunc(knots) != knots {
            return Err(ConfigError::OutOfRange("predictive.knots"));
        }
        let knots = knots as usize;
        let h_s = horizon_s / knots as f64;
        // The tube holds at the knots only: between them the cabin's quadratic path departs
        // from the forecast by about |a - theta_true''| h^2 / 8, 0.1 deg at 0.2 s.
        if h_s > MAX_KNOT_SPACING_S {
            return Err(ConfigError::OutOfRange("predictive.knots"));
        }
        if h_s < dt_s * (1.0 - 1e-9) {
            return Err(ConfigError::Inconsistent("predictive.knots"));
        }
        let replan_s = positive(c.replan_s, "predictive.replan_s")?;
        if replan_s > h_s * (knots as f64 - 1.0) {
            return Err(ConfigError::OutOfRange("predictive.replan_s"));
        }
        let wn = positive(
            c.aircraft_natural_freq_rad_s,
            "predictive.aircraft_natural_freq_rad_s",
        )?;
        if wn > 100.0 {
            return Err(ConfigError::OutOfRange(
                "predictive.aircraft_natural_freq_rad_s",
            ));
        }
        let zeta = positive(c.aircraft_damping, "predictive.aircraft_damping")?;
        if zeta > 10.0 {
            return Err(ConfigError::OutOfRange("predictive.aircraft_damping"));
        }
        let lead = finite(c.stick_lead_s, "predictive.stick_lead_s")?;
        if !(0.0..=5.0).contains(&lead) {
            return Err(ConfigError::OutOfRange("predictive.stick_lead_s"));
        }
        let tau_stick = positive(c.stick_rate_tau_s, "predictive.stick_rate_tau_s")?;
        let tau_nz = positive(c.nz_rate_tau_s, "predictive.nz_rate_tau_s")?;
        let weight = |x: f64, field: &'static str| -> Result<f64, ConfigError> {
            if finite(x, field)? >= 0.0 && x <= 1e6 {
                Ok(x)
            } else {
                Err(ConfigError::OutOfRange(field))
            }
        };
        let weights = Weights {
            rate: weight(c.rate_weight, "predictive.rate_weight")?,
            peak: weight(c.peak_weight, "predictive.peak_weight")?,
            acc: weight(c.acc_weight, "predictive.acc_weight")?,
            deviation: weight(c.deviation_weight, "predictive.deviation_weight")?,
            terminal: weight(c.terminal_weight, "predictive.terminal_weight")?,
            tube_linear: TUBE_LINEAR,
            tube_quadratic: TUBE_QUADRATIC,
        };
        if weights.rate + weights.acc + weights.deviation == 0.0 {
            return Err(ConfigError::Inconsistent("predictive.rate_weight"));
        }
        let margin = finite(c.tube_margin_deg, "predictive.tube_margin_deg")?;
        if !(0.0..config.caz.min_half_width_deg()).contains(&margin) {
            return Err(ConfigError::OutOfRange("predictive.tube_margin_deg"));
        }
        let reserve = finite(c.acc_reserve_norm, "predictive.acc_reserve_norm")?;
        if !(0.0..0.95).contains(&reserve) {
            return Err(ConfigError::OutOfRange("predictive.acc_reserve_norm"));
        }
        let iters = finite(c.max_iterations, "predictive.max_iterations")?;
        if !(1.0..=MAX_ITERATIONS).contains(&iters) || libm::trunc(iters) != iters {
            return Err(ConfigError::OutOfRange("predictive.max_iterations"));
        }
        let p = &config.platform;
        let caz = config.caz.try_build()?;
        let forecaster = Forecaster::new(
            &ForecastParams {
                knots,
                h_s,
                wn_rad_s: wn,
                zeta,
                stick_lead_s: lead,
                nz_rate_tau_s: tau_nz,
                stick_rate_tau_s: tau_stick,
            },
            p,
            config.g_scale,
            config.stick_law,
            caz,
            dt_s,
        )?;
        let s = &config.coham_smooth;
        Ok(Predictive {
            smooth,
            guard: TubeGuard::new(
                p,
                s.guard_margin_deg,
                reserve,
                s.lead_threshold_g,
                false,
                super::guard::theta_range_of(config),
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
