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
//! Steps 2-4 run at `h / sub_steps`; the yaw follower is built for that step.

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
    wn_rad_s: f64,
    zeta: f64,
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
            wn_rad_s: p.wn_rad_s,
            zeta: p.zeta,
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
        let (wn, z, hs) = (self.wn_rad_s, self.zeta, self.sub_dt_s);
        let (mut nz, mut nz_rate) = (st.nz_g, st.nz_rate_g_s);
        let mut arm = yaw;
        let mut f = Forecast {
            theta_true_rad: [0.0; MAX_KNOTS],
            omega_rad_s: [0.0; MAX_KNOTS],
            g_act_g: [0.0; MAX_KNOTS],
            caz_rad: [0.0; MAX_KNOTS],
        };
        for j in 0..self.knots {
            for _ in 0..self.sub_steps {
                nz_rate += hs * (wn * wn * (nz_cmd - nz) - 2.0 * z * wn * nz_rate);
                nz += hs * nz_rate;
                let g = gscale::g_demand_g(&self.g_scale, nz);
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
