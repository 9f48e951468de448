//! The forecast of the true alignment angle over the horizon, from what is known at the sample:
//!
//! 1. **The pilot's stick**, extrapolated: `stick(t + tau) = stick + stick_rate x stick_lead_s`,
//!    held over the horizon (the rate is a first-order-filtered backward difference). The stick
//!    leads `Nz` because the F-16's law commands `Nz`; its trend leads it further.
//! 2. **The aircraft's response** to the commanded `Nz = 1 + stick_law(stick)`: a second-order
//!    lag `Nz'' = wn^2 (Nz_cmd - Nz) - 2 zeta wn Nz'` from the measured `Nz` and its filtered rate
//!    (defaults wn 4 rad/s, zeta 0.8: `Nz` t63 ~0.45 s, as measured for the JSBSim F-16 with our
//!    Nz law; documented in `docs/`).
//! 3. **Calc Gact** (the configured table) and **the arm's drive**: the yaw follower of
//!    [`crate::limiter`] with the platform's yaw limits, stepped from its present state.
//! 4. `theta_true = atan(R Omega^2 / g)`, `G_act = sqrt(1 + (R Omega^2 / g)^2)` and the CAZ there.
//!
//! Steps 2-4 run at `h / sub_steps`; the yaw follower is built for that step. The lag is
//! stepped exactly (its transition matrix over a sub-step, with the command held), so it is
//! stable for every accepted `wn`, `zeta` and step.

use super::qp::MAX_KNOTS;
use crate::caz::Caz;
use crate::kinematics::G0_M_S2;
use crate::limiter::{Limiter, LimiterState};
use crate::platform::PlatformConfig;
use crate::table::Table;
use crate::{gscale, stick};
use libm::{atan, exp, sqrt};

/// Built forecaster.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forecaster {
    pub(super) knots: usize,
    pub(super) h_s: f64,
    sub_steps: usize,
    sub_dt_s: f64,
    /// Transition of `(Nz - Nz_cmd, Nz')` over one sub-step: `expm(A sub_dt_s)` with
    /// `A = [[0, 1], [-wn^2, -2 zeta wn]]`, row-major.
    lag: [[f64; 2]; 2],
    stick_lead_s: f64,
    /// Per-sample smoothing of the `Nz` and stick rates, `exp(-dt / tau)`.
    nz_decay: f64,
    stick_decay: f64,
    dt_s: f64,
    yaw: Limiter,
    g_scale: Table,
    stick_law: Table,
    caz: Caz,
    r_over_g_s2: f64,
    g_over_r_s2: f64,
}

/// What the forecaster keeps between samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForecastState {
    /// Last `Nz` [G] and its filtered rate [G/s].
    pub nz_g: f64,
    /// See `nz_g`.
    pub nz_rate_g_s: f64,
    /// Last stick force [lbf] and its filtered rate [lbf/s].
    pub stick_lbf: f64,
    /// See `stick_lbf`.
    pub stick_rate_lbf_s: f64,
}

/// The forecast at knots `j = 1..M`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forecast {
    /// True alignment angle [rad].
    pub theta_true_rad: [f64; MAX_KNOTS],
    /// Arm yaw rate [rad/s].
    pub omega_rad_s: [f64; MAX_KNOTS],
    /// `G_act` [G].
    pub g_act_g: [f64; MAX_KNOTS],
    /// CAZ half-width [rad].
    pub caz_rad: [f64; MAX_KNOTS],
}

/// Parameters of the forecaster, in the units of `[predictive]`.
pub(super) struct ForecastParams {
    pub knots: usize,
    pub h_s: f64,
    pub wn_rad_s: f64,
    pub zeta: f64,
    pub stick_lead_s: f64,
    pub nz_rate_tau_s: f64,
    pub stick_rate_tau_s: f64,
}

impl Forecaster {
    pub(super) fn new(
        p: &ForecastParams,
        platform: &PlatformConfig,
        g_scale: Table,
        stick_law: Table,
        caz: Caz,
        dt_s: f64,
    ) -> Result<Self, crate::ConfigError> {
        // Sub-steps of about 25 ms.
        let sub_steps = (libm::round(p.h_s / 0.025) as usize).clamp(1, 8);
        let sub_dt_s = p.h_s / sub_steps as f64;
        let yaw = platform.yaw_limiter(sub_dt_s)?;
        Ok(Forecaster {
            knots: p.knots,
            h_s: p.h_s,
            sub_steps,
            sub_dt_s,
            lag: expm2(
                [
                    [0.0, 1.0],
                    [-p.wn_rad_s * p.wn_rad_s, -2.0 * p.zeta * p.wn_rad_s],
                ],
                sub_dt_s,
            ),
            stick_lead_s: p.stick_lead_s,
            nz_decay: exp(-dt_s / p.nz_rate_tau_s),
            stick_decay: exp(-dt_s / p.stick_rate_tau_s),
            dt_s,
            yaw,
            g_scale,
            stick_law,
            caz,
            r_over_g_s2: platform.arm_radius_m / G0_M_S2,
            g_over_r_s2: G0_M_S2 / platform.arm_radius_m,
        })
    }

    /// At rest on a constant input.
    pub fn steady(&self, nz_g: f64, stick_pitch_lbf: f64) -> ForecastState {
        ForecastState {
            nz_g,
            nz_rate_g_s: 0.0,
            stick_lbf: stick_pitch_lbf,
            stick_rate_lbf_s: 0.0,
        }
    }

    /// Take in one (screened) sample.
    #[inline]
    pub fn update(&self, st: &mut ForecastState, nz_g: f64, stick_pitch_lbf: f64) {
        let nz_rate = (nz_g - st.nz_g) / self.dt_s;
        let stick_rate = (stick_pitch_lbf - st.stick_lbf) / self.dt_s;
        st.nz_rate_g_s = self.nz_decay * st.nz_rate_g_s + (1.0 - self.nz_decay) * nz_rate;
        st.stick_rate_lbf_s =
            self.stick_decay * st.stick_rate_lbf_s + (1.0 - self.stick_decay) * stick_rate;
        st.nz_g = nz_g;
        st.stick_lbf = stick_pitch_lbf;
    }

    /// The forecast from the present arm state `yaw`.
    pub fn forecast(&self, st: &ForecastState, yaw: LimiterState) -> Forecast {
        let stick_f = st.stick_lbf + st.stick_rate_lbf_s * self.stick_lead_s;
        let nz_cmd = stick::nz_command_g(&self.stick_law, stick_f);
        let l = &self.lag;
        let (mut err, mut nz_rate) = (st.nz_g - nz_cmd, st.nz_rate_g_s);
        let mut arm = yaw;
        let mut f = Forecast {
            theta_true_rad: [0.0; MAX_KNOTS],
            omega_rad_s: [0.0; MAX_KNOTS],
            g_act_g: [0.0; MAX_KNOTS],
            caz_rad: [0.0; MAX_KNOTS],
        };
        for j in 0..self.knots {
            for _ in 0..self.sub_steps {
                (err, nz_rate) = (
                    l[0][0] * err + l[0][1] * nz_rate,
                    l[1][0] * err + l[1][1] * nz_rate,
                );
                let g = gscale::g_demand_g(&self.g_scale, nz_cmd + err);
                let omega_cmd = sqrt(self.g_over_r_s2 * sqrt((g * g - 1.0).max(0.0)));
                self.yaw.step(&mut arm, omega_cmd);
            }
            let x = self.r_over_g_s2 * arm.x * arm.x;
            let g_act = sqrt(1.0 + x * x);
            f.theta_true_rad[j] = atan(x);
            f.omega_rad_s[j] = arm.x;
            f.g_act_g[j] = g_act;
            f.caz_rad[j] = self.caz.half_width_rad(g_act);
        }
        f
    }
}

/// `expm(a t)` of a 2x2 matrix: scaling and squaring of a 16-term Taylor series (the scaled
/// norm is at most 1/2, so the series is exact to rounding).
fn expm2(a: [[f64; 2]; 2], t_s: f64) -> [[f64; 2]; 2] {
    let mut norm = (a[0][0].abs() + a[0][1].abs()).max(a[1][0].abs() + a[1][1].abs()) * t_s;
    let (mut scale, mut squarings) = (t_s, 0);
    while norm > 0.5 && squarings < 64 {
        norm *= 0.5;
        scale *= 0.5;
        squarings += 1;
    }
    let m = [
        [a[0][0] * scale, a[0][1] * scale],
        [a[1][0] * scale, a[1][1] * scale],
    ];
    let mul = |x: [[f64; 2]; 2], y: [[f64; 2]; 2]| -> [[f64; 2]; 2] {
        core::array::from_fn(|i| core::array::from_fn(|j| x[i][0] * y[0][j] + x[i][1] * y[1][j]))
    };
    let mut e = [[1.0, 0.0], [0.0, 1.0]];
    let mut term = e;
    for k in 1..=16 {
        term = mul(term, m);
        let inv_k = 1.0 / k as f64;
        term = core::array::from_fn(|i| core::array::from_fn(|j| term[i][j] * inv_k));
        e = core::array::from_fn(|i| core::array::from_fn(|j| e[i][j] + term[i][j]));
    }
    for _ in 0..squarings {
        e = mul(e, e);
    }
    e
}

#[cfg(test)]
mod tests {
    use super::expm2;

    #[test]
    fn lag_transition_matches_the_closed_form() {
        // Underdamped: x'' = -wn^2 x - 2 z wn x', x(0) = 1, x'(0) = 0.
        let (wn, z, t) = (4.0f64, 0.8f64, 0.3f64);
        let e = expm2([[0.0, 1.0], [-wn * wn, -2.0 * z * wn]], t);
        let wd = wn * (1.0 - z * z).sqrt();
        let x = (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin());
        let v = -(-z * wn * t).exp() * wn * wn / wd * (wd * t).sin();
        assert!((e[0][0] - x).abs() < 1e-13, "{} vs {x}", e[0][0]);
        assert!((e[1][0] - v).abs() < 1e-12, "{} vs {v}", e[1][0]);
        // Stiff and long (where forward stepping blows up): decays, stays finite.
        let e = expm2([[0.0, 1.0], [-1e4, -2e3]], 5.0);
        assert!(
            e.iter().flatten().all(|x| x.is_finite() && x.abs() < 1e-6),
            "{e:?}"
        );
    }
}
