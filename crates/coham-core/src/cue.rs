//! The whole per-sample path from stick and `Nz` to cabin command, as in the paper's diagram:
//!
//! ```text
//! nz_g ──Calc Gact──> G_demand ──yaw limiter──> Omega, dOmega/dt ──> G_act, theta_true ─┐
//! stick_pitch_lbf ──Calc G-lead──> G_lead ──────────────────────────> filter (RM|COHAM) ─┴─>
//!     theta_cmd ──tilt limiter──> theta_cabin ──> mismatch, Holly, Omega·theta_dot
//! ```
//!
//! The cabin aligns with the G-level the arm actually produces (`G_act` from the achieved
//! `Omega`); with an unlimited arm this is exactly the paper's `G_act`. Commands leave the core
//! only through the platform's followers, so they are always within the platform's limits.

use libm::ceil;

use crate::error::{finite, positive, ConfigError};
use crate::filters::{Coham, CohamConfig, CohamState, FilterKind};
use crate::flags;
use crate::holly;
use crate::kinematics as kin;
use crate::limiter::{Limiter, LimiterState};
use crate::platform::{PlatformConfig, TiltAxis};
use crate::table::Table;
use crate::{gscale, lookup, stick};

/// What counts as a plausible input sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputLimits {
    /// Lowest plausible aircraft `Nz` [G].
    pub nz_min_g: f64,
    /// Highest plausible aircraft `Nz` [G].
    pub nz_max_g: f64,
    /// Largest plausible |pitch stick force| [lbf].
    pub stick_pitch_abs_max_lbf: f64,
    /// How long a fault is bridged by holding the last valid input before the cueing ramps to
    /// the safe input (1 G, stick free) [s].
    pub fault_hold_s: f64,
}

impl Default for InputLimits {
    /// `Nz` in [-5, 12] G (beyond any fighter's structural limits), |stick| <= 100 lbf (beyond the
    /// F-16's ~40 lbf full travel), hold 0.5 s. These are our choices, not the paper's.
    fn default() -> Self {
        InputLimits {
            nz_min_g: -5.0,
            nz_max_g: 12.0,
            stick_pitch_abs_max_lbf: 100.0,
            fault_hold_s: 0.5,
        }
    }
}

/// Everything the cueing needs, in the units people write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CueConfig {
    /// Rocket Man or COHAM.
    pub filter: FilterKind,
    /// The centrifuge.
    pub platform: PlatformConfig,
    /// Calc Gact: aircraft `Nz` [G] -> simulator G [G].
    pub g_scale: Table,
    /// Calc G-lead's stick law: pitch stick [lbf] -> incremental `Nz` [G].
    pub stick_law: Table,
    /// COHAM parameters (unused by Rocket Man).
    pub coham: CohamConfig,
    /// Input plausibility and fault handling.
    pub input_limits: InputLimits,
}

impl Default for CueConfig {
    /// COHAM on Desdemona with the paper's parameters.
    fn default() -> Self {
        CueConfig {
            filter: FilterKind::Coham,
            platform: PlatformConfig::desdemona(),
            g_scale: gscale::default_table(),
            stick_law: stick::default_table(),
            coham: CohamConfig::default(),
            input_limits: InputLimits::default(),
        }
    }
}

/// One input sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CueInput {
    /// Aircraft normal load factor [G] (+1 in level flight).
    pub nz_g: f64,
    /// Pitch stick force [lbf], positive = aft (pull).
    pub stick_pitch_lbf: f64,
}

impl CueInput {
    /// Level flight, stick free: where the cueing goes when its input fails.
    pub const SAFE: CueInput = CueInput {
        nz_g: 1.0,
        stick_pitch_lbf: 0.0,
    };
}

/// One output sample, SI units. Rates and accelerations are backward differences over `dt_s`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C)]
pub struct CueOutput {
    /// Simulator G-level asked for by Calc Gact [G].
    pub g_demand_g: f64,
    /// Radial G-level the arm achieves, `sqrt(1 + (a_R/g)^2)` [G]: the paper's `G_act`.
    pub g_act_g: f64,
    /// Total G-level with tangential acceleration, `GIA / g` [G].
    pub g_sim_g: f64,
    /// Centrifuge yaw rate [rad/s].
    pub omega_centrifuge_rad_s: f64,
    /// Centrifuge yaw acceleration [rad/s^2].
    pub omega_dot_centrifuge_rad_s2: f64,
    /// True alignment angle `atan(a_R / g)` [rad].
    pub theta_true_rad: f64,
    /// Filter command before the tilt follower [rad].
    pub theta_cmd_rad: f64,
    /// Cabin tilt sent to the platform [rad].
    pub theta_cabin_rad: f64,
    /// `theta_cabin - theta_true` [rad].
    pub mismatch_rad: f64,
    /// Cabin tilt rate [rad/s].
    pub cabin_rate_rad_s: f64,
    /// Cabin tilt acceleration [rad/s^2].
    pub cabin_acc_rad_s2: f64,
    /// Misalignment from tangential acceleration [rad] (sideways for pitch tilt, fore-aft for roll).
    pub a_t_misalignment_rad: f64,
    /// Holly's head angular acceleration, x (tilt axis) [rad/s^2].
    pub alpha_x_rad_s2: f64,
    /// Holly's head angular acceleration, y [rad/s^2].
    pub alpha_y_rad_s2: f64,
    /// Holly's head angular acceleration, z [rad/s^2].
    pub alpha_z_rad_s2: f64,
    /// Cross-coupled product `Omega theta_dot` [rad/s^2].
    pub coriolis_rad_s2: f64,
    /// `G_lead` from the stick [G].
    pub g_lead_g: f64,
    /// COHAM `G_maxunf` [G] (Rocket Man: `G_act`).
    pub g_max_unf_g: f64,
    /// COHAM `G_max` after LP2 [G] (Rocket Man: `G_act`).
    pub g_max_filt_g: f64,
    /// COHAM deviation `U_COHAM` [rad] (Rocket Man: 0).
    pub u_coham_rad: f64,
    /// [`crate::flags`] bits.
    pub flags: u32,
}

/// `1 / g` [s^2/m].
const INV_G0: f64 = 1.0 / kin::G0_M_S2;

/// `flag` if `cond`, else 0 (branch-free).
#[inline]
fn bit(cond: bool, flag: u32) -> u32 {
    (cond as u32) * flag
}

/// Built cueing: all discretisation done, `step` only multiplies and adds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cue {
    filter: FilterKind,
    tilt_axis: TiltAxis,
    radius_m: f64,
    /// `g / R` [1/s^2], for the yaw rate of a G-level without a division per sample.
    g_over_r_s2: f64,
    g_scale: Table,
    stick_law: Table,
    coham: Coham,
    yaw: Limiter,
    tilt: Limiter,
    input_limits: InputLimits,
    fault_hold_samples: u32,
    dt_s: f64,
}

/// Cueing state. Start it with [`CueState::trimmed`] so a run begins in equilibrium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CueState {
    /// Yaw follower (`Omega` [rad/s]).
    pub yaw: LimiterState,
    /// Tilt follower (`theta_cabin` [rad]).
    pub tilt: LimiterState,
    /// COHAM's LP2.
    pub coham: CohamState,
    /// Last valid input, held through faults.
    pub last_valid: CueInput,
    /// Consecutive faulty samples.
    pub fault_samples: u32,
}

impl Cue {
    /// Validate `config` and build for the sample time `dt_s`.
    pub fn try_build(config: &CueConfig, dt_s: f64) -> Result<Self, ConfigError> {
        let dt_s = positive(dt_s, "dt_s")?;
        let (yaw, tilt) = config.platform.try_build(dt_s)?;
        let coham = Coham::try_build(&config.coham, dt_s)?;
        let il = config.input_limits;
        finite(il.nz_min_g, "nz_min_g")?;
        if !(finite(il.nz_max_g, "nz_max_g")? > il.nz_min_g) {
            return Err(ConfigError::Inconsistent("nz_max_g"));
        }
        positive(il.stick_pitch_abs_max_lbf, "stick_pitch_abs_max_lbf")?;
        if !(finite(il.fault_hold_s, "fault_hold_s")? >= 0.0) || il.fault_hold_s > 60.0 {
            return Err(ConfigError::OutOfRange("fault_hold_s"));
        }
        Ok(Cue {
            filter: config.filter,
            tilt_axis: config.platform.tilt_axis,
            radius_m: config.platform.arm_radius_m,
            g_over_r_s2: kin::G0_M_S2 / config.platform.arm_radius_m,
            g_scale: config.g_scale,
            stick_law: config.stick_law,
            coham,
            yaw,
            tilt,
            input_limits: il,
            fault_hold_samples: ceil(il.fault_hold_s / dt_s) as u32,
            dt_s,
        })
    }

    /// The sample time this cueing was built for [s].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The filter this cueing runs.
    pub fn filter(&self) -> FilterKind {
        self.filter
    }

    /// The cabin axis that aligns the pilot.
    pub fn tilt_axis(&self) -> TiltAxis {
        self.tilt_axis
    }

    /// Is this sample plausible?
    #[inline]
    pub fn is_valid(&self, input: &CueInput) -> bool {
        let il = &self.input_limits;
        input.nz_g >= il.nz_min_g
            && input.nz_g <= il.nz_max_g
            && input.stick_pitch_lbf.abs() <= il.stick_pitch_abs_max_lbf
    }

    /// Replace a bad sample by the last valid one, or by the safe input once the fault has lasted
    /// longer than `fault_hold_s`; returns the sample to use and the fault flags.
    #[inline]
    fn screen(&self, st: &mut CueState, input: CueInput) -> (CueInput, u32) {
        // NaN fails every comparison in `is_valid`, so it is caught here too.
        if self.is_valid(&input) {
            st.last_valid = input;
            st.fault_samples = 0;
            (input, 0)
        } else {
            st.fault_samples = st.fault_samples.saturating_add(1);
            if st.fault_samples > self.fault_hold_samples {
                (CueInput::SAFE, flags::INPUT_FAULT | flags::SAFE_RAMP)
            } else {
                (st.last_valid, flags::INPUT_FAULT)
            }
        }
    }

    /// One sample. Cannot fail, does not allocate, never returns a non-finite value.
    #[inline]
    pub fn step(&self, st: &mut CueState, input: CueInput) -> CueOutput {
        let (input, mut fl) = self.screen(st, input);
        let r = self.radius_m;

        // Calc Gact and the centrifuge drive. The kinematics are those of `kinematics` (paper
        // Eqs. GIA, centripetal, thtrue), fused to share one square root and avoid divisions:
        // Omega = sqrt(g/R sqrt(G^2 - 1)); |(a_R, g)| = hypot; G_act = hypot/g;
        // G_sim = |(a_t, a_R, g)|/g; theta_true = atan(a_R/g); a_t misalignment = atan(a_t/hypot).
        let g_demand_g = gscale::g_act_g(&self.g_scale, input.nz_g);
        let omega_cmd =
            libm::sqrt(self.g_over_r_s2 * libm::sqrt((g_demand_g * g_demand_g - 1.0).max(0.0)));
        let yaw = self.yaw.step(&mut st.yaw, omega_cmd);
        fl |= bit(yaw.range_limited, flags::YAW_RATE_LIMIT)
            | bit(yaw.rate_limited, flags::YAW_ACC_LIMIT)
            | bit(yaw.acc_limited, flags::YAW_JERK_LIMIT);
        let (omega, omega_dot) = (yaw.x, yaw.v);
        let a_r = kin::radial_acc_m_s2(omega, r);
        let a_t = kin::tangential_acc_m_s2(omega_dot, r);
        let hyp_m_s2 = libm::sqrt(a_r * a_r + kin::G0_M_S2 * kin::G0_M_S2);
        let g_act_g = hyp_m_s2 * INV_G0;
        let theta_true = libm::atan(a_r * INV_G0);

        // Calc G-lead and the filter.
        let g_lead_g = stick::g_lead_g(&self.stick_law, &self.g_scale, input.stick_pitch_lbf);
        let (theta_cmd, g_max_unf_g, g_max_filt_g, u) = match self.filter {
            FilterKind::RocketMan => (
                crate::filters::rocket_man_rad(theta_true),
                g_act_g,
                g_act_g,
                0.0,
            ),
            FilterKind::Coham => {
                let c = self
                    .coham
                    .step(&mut st.coham, g_act_g, g_lead_g, theta_true);
                fl |= bit(c.saturated, flags::CAZ_SATURATED);
                (
                    c.theta_cmd_rad,
                    c.g_max_unf_g,
                    c.g_max_filt_g,
                    c.u_coham_rad,
                )
            }
        };

        // The cabin drive and the measures of what it does.
        let tilt = self.tilt.step(&mut st.tilt, theta_cmd);
        fl |= bit(tilt.range_limited, flags::TILT_RANGE_LIMIT)
            | bit(tilt.rate_limited, flags::TILT_RATE_LIMIT)
            | bit(tilt.acc_limited, flags::TILT_ACC_LIMIT);
        let [ax, ay, az] = holly::head_angular_acc_rad_s2(tilt.x, tilt.v, tilt.a, omega, omega_dot);
        let g_sim_g = libm::sqrt(a_t * a_t + hyp_m_s2 * hyp_m_s2) * INV_G0;
        CueOutput {
            g_demand_g,
            g_act_g,
            g_sim_g,
            omega_centrifuge_rad_s: omega,
            omega_dot_centrifuge_rad_s2: omega_dot,
            theta_true_rad: theta_true,
            theta_cmd_rad: theta_cmd,
            theta_cabin_rad: tilt.x,
            mismatch_rad: tilt.x - theta_true,
            cabin_rate_rad_s: tilt.v,
            cabin_acc_rad_s2: tilt.a,
            // a_t = 0 whenever the arm is not accelerating: skip the arctangent then.
            a_t_misalignment_rad: if a_t == 0.0 {
                0.0
            } else {
                libm::atan(a_t / hyp_m_s2)
            },
            alpha_x_rad_s2: ax,
            alpha_y_rad_s2: ay,
            alpha_z_rad_s2: az,
            coriolis_rad_s2: holly::cross_coupling_rad_s2(omega, tilt.v),
            g_lead_g,
            g_max_unf_g,
            g_max_filt_g,
            u_coham_rad: u,
            flags: fl,
        }
    }

    /// Run a block of samples. Processes `min(inputs.len(), outputs.len())` samples.
    pub fn block(&self, st: &mut CueState, inputs: &[CueInput], outputs: &mut [CueOutput]) {
        for (i, o) in inputs.iter().zip(outputs.iter_mut()) {
            *o = self.step(st, *i);
        }
    }
}

impl CueState {
    /// Equilibrium for a constant `input` (the safe input if `input` is implausible): arm at the
    /// yaw rate for its G-level, COHAM's LP2 settled, cabin at rest on its command.
    pub fn trimmed(cue: &Cue, input: CueInput) -> Self {
        let input = if cue.is_valid(&input) {
            input
        } else {
            CueInput::SAFE
        };
        let g_demand_g = gscale::g_act_g(&cue.g_scale, input.nz_g);
        let yaw = LimiterState::at_rest(&cue.yaw, kin::omega_for_g_rad_s(g_demand_g, cue.radius_m));
        let a_r = kin::radial_acc_m_s2(yaw.x, cue.radius_m);
        let g_act_g = kin::g_level_g(0.0, a_r);
        let theta_true = kin::theta_true_rad(a_r);
        let g_lead_g = stick::g_lead_g(&cue.stick_law, &cue.g_scale, input.stick_pitch_lbf);
        let coham = cue.coham.steady(g_act_g, g_lead_g);
        let theta_cmd = match cue.filter {
            FilterKind::RocketMan => theta_true,
            FilterKind::Coham => {
                let c = &cue.coham;
                let caz = c.caz_rad();
                theta_true + lookup::deviation_rad(g_act_g, c.g_low_g(), coham.lp2.x[0], caz).0
            }
        };
        CueState {
            yaw,
            tilt: LimiterState::at_rest(&cue.tilt, theta_cmd),
            coham,
            last_valid: input,
            fault_samples: 0,
        }
    }

    /// Equilibrium at level flight, stick free (the 1.4 G baseline with the default scaling).
    pub fn baseline(cue: &Cue) -> Self {
        Self::trimmed(cue, CueInput::SAFE)
    }
}
