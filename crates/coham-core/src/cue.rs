//! The whole per-sample path from stick and `Nz` to cabin command, as in the paper's diagram:
//!
//! ```text
//! nz_g ──screen, condition──Calc Gact──> G_demand ──yaw follower──> Omega ──> G_act, theta_true ─┐
//! stick_pitch_lbf ──screen, condition──Calc G-lead──> G_lead ──────────> filter (any kind) ───┴─>
//!     theta_cmd ──tilt follower──> theta_cabin ──> mismatch, Holly, Omega·theta_dot
//! ```
//!
//! "screen" holds implausible samples and ramps to the safe input after a long fault;
//! "condition" is [`crate::conditioning`] (the low-passes of the input).
//!
//! The cabin aligns with the G-level the arm actually produces (`G_act` from the achieved
//! `Omega`); with an unlimited arm this is exactly the paper's `G_act`. The filter is any
//! [`crate::filters::Filter`]; commands leave the core only through the platform's followers,
//! so they are always within the platform's limits.

use libm::ceil;

pub use crate::columns::CueOutput;
pub use crate::config::{CueConfig, InputLimits};

use crate::caz::Caz;
use crate::conditioning::{Conditioning, ConditioningState};
use crate::error::{positive, ConfigError};
use crate::filters::{AnyFilter, AnyFilterState, FilterInput, FilterKind};
use crate::flags;
use crate::head;
use crate::holly;
use crate::kinematics as kin;
use crate::limiter::{Limiter, LimiterState};
use crate::platform::TiltAxis;
use crate::table::Table;
use crate::timecheck::{TimeCheck, TimeCheckState};
use crate::{gscale, stick};

/// Shortest accepted sample time [s] (100 kHz): below it the per-sample differences lose their
/// digits in f64 ([`crate::ranges::DT_S`]'s lower end).
pub const DT_MIN_S: f64 = crate::ranges::DT_S.min;
/// Longest accepted sample time [s] (1 Hz): cueing slower than that is not cueing
/// ([`crate::ranges::DT_S`]'s upper end).
pub const DT_MAX_S: f64 = crate::ranges::DT_S.max;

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

/// The arm's half of one sample ([`Cue::arm_step`]): everything up to the filter that does not
/// depend on the cabin. SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmSample {
    /// The input as cued: screened (the last valid one during a fault, the safe one after the
    /// hold), then conditioned ([`crate::conditioning`]).
    pub input: CueInput,
    /// Fault and yaw-drive [`crate::flags`] bits.
    pub flags: u32,
    /// Simulator G asked for by Calc Gact [G].
    pub g_demand_g: f64,
    /// Radial G the arm achieves [G] (the paper's `G_act`).
    pub g_act_g: f64,
    /// `G_lead` from the stick [G].
    pub g_lead_g: f64,
    /// True alignment angle `atan(a_R / g)` [rad].
    pub theta_true_rad: f64,
    /// Total G-level with the tangential acceleration, `GIA / g` [G].
    pub g_sim_g: f64,
    /// Misalignment from the tangential acceleration [rad].
    pub a_t_misalignment_rad: f64,
    /// The yaw follower after this sample (`x` = `Omega` [rad/s], `v` = `dOmega/dt` [rad/s^2]).
    pub yaw: LimiterState,
}

/// `1 / g` [s^2/m].
const INV_G0: f64 = 1.0 / kin::G0_M_S2;

/// `flag` if `cond`, else 0 (branch-free).
#[inline]
fn bit(cond: bool, flag: u32) -> u32 {
    (cond as u32) * flag
}

/// Built cueing: all discretisation done, `step` only multiplies and adds (and, for
/// `predictive`, solves its small horizon problem).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cue {
    filter: AnyFilter,
    tilt_axis: TiltAxis,
    radius_m: f64,
    head_offset_m: f64,
    /// `g / R` [1/s^2], for the yaw rate of a G-level without a division per sample.
    g_over_r_s2: f64,
    /// `R / g` [s^2], for `theta_true` and its rate.
    r_over_g_s2: f64,
    g_scale: Table,
    stick_law: Table,
    caz: Caz,
    yaw: Limiter,
    tilt: Limiter,
    input_limits: InputLimits,
    fault_hold_samples: u32,
    conditioning: Conditioning,
    dt_s: f64,
}

/// Cueing state. Start it with [`CueState::trimmed`] so a run begins in equilibrium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CueState {
    /// Yaw follower (`Omega` [rad/s]).
    pub yaw: LimiterState,
    /// Tilt follower (`theta_cabin` [rad]).
    pub tilt: LimiterState,
    /// The filter's own state.
    pub filter: AnyFilterState,
    /// Last valid input, held through faults.
    pub last_valid: CueInput,
    /// Consecutive faulty samples.
    pub fault_samples: u32,
    /// The input conditioning's filters.
    pub conditioning: ConditioningState,
}

impl Cue {
    /// Validate `config` and build for the sample time `dt_s`.
    pub fn try_build(config: &CueConfig, dt_s: f64) -> Result<Self, ConfigError> {
        let dt_s = positive(dt_s, "dt_s")?;
        if !(DT_MIN_S..=DT_MAX_S).contains(&dt_s) {
            return Err(ConfigError::OutOfRange("dt_s"));
        }
        // Every field inside its declared range first; what follows, here and in the blocks'
        // `try_build`s, are the relations between fields.
        config.validate()?;
        let p = &config.platform;
        let (yaw, tilt) = p.try_build(dt_s)?;
        let caz = config.caz.try_build()?;
        let sections = config.filter_sections();
        // Every filter's section is validated, not only the running one's, so a config that
        // is accepted is accepted for any filter it is later switched to. The others are built
        // at a sample time of at most 10 ms: what depends on the sample time (predictive's knots
        // at least one sample apart) is a matter for the filter that runs at it.
        for kind in FilterKind::ALL {
            if *kind != config.filter {
                AnyFilter::try_build(*kind, &sections, &config.build_context(dt_s.min(0.01)))?;
            }
        }
        let filter = AnyFilter::try_build(config.filter, &sections, &config.build_context(dt_s))?;
        let conditioning = Conditioning::try_build(&config.conditioning, config.filter, dt_s)?;
        let il = config.input_limits;
        if !(il.nz_max_g > il.nz_min_g) {
            return Err(ConfigError::Inconsistent("input_limits.nz_max_g"));
        }
        Ok(Cue {
            filter,
            tilt_axis: config.platform.tilt_axis,
            radius_m: p.arm_radius_m,
            head_offset_m: p.head_offset_m,
            g_over_r_s2: kin::G0_M_S2 / p.arm_radius_m,
            r_over_g_s2: p.arm_radius_m / kin::G0_M_S2,
            g_scale: config.g_scale,
            stick_law: config.stick_law,
            caz,
            yaw,
            tilt,
            input_limits: il,
            fault_hold_samples: ceil(il.fault_hold_s / dt_s) as u32,
            conditioning,
            dt_s,
        })
    }

    /// The sample time this cueing was built for [s].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The filter this cueing runs.
    pub fn filter(&self) -> FilterKind {
        self.filter.kind()
    }

    /// The cabin axis that aligns the pilot.
    pub fn tilt_axis(&self) -> TiltAxis {
        self.tilt_axis
    }

    /// The input conditioning this cueing runs (its cut-offs, lag and whether it is active).
    pub fn conditioning(&self) -> &Conditioning {
        &self.conditioning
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

    /// `G_act`, `theta_true` [rad] and `|(a_R, g)|` [m/s^2] of the arm's state (paper Eqs.
    /// GIA, centripetal, thtrue), fused to share one square root: |(a_R, g)| = hypot;
    /// G_act = hypot/g; theta_true = atan(a_R/g).
    #[inline]
    fn arm_kinematics(&self, yaw: LimiterState) -> (f64, f64, f64) {
        let omega = yaw.x;
        let a_r_over_g = self.r_over_g_s2 * omega * omega;
        let hyp_over_g = libm::sqrt(a_r_over_g * a_r_over_g + 1.0);
        (
            hyp_over_g,
            libm::atan(a_r_over_g),
            hyp_over_g * kin::G0_M_S2,
        )
    }

    /// The filter's view of a sample: the arm after its drive, the cabin state before.
    #[inline]
    fn filter_input(&self, arm: &ArmSample, cabin: LimiterState) -> FilterInput {
        FilterInput {
            nz_g: arm.input.nz_g,
            stick_pitch_lbf: arm.input.stick_pitch_lbf,
            g_demand_g: arm.g_demand_g,
            g_act_g: arm.g_act_g,
            g_lead_g: arm.g_lead_g,
            omega_rad_s: arm.yaw.x,
            omega_dot_rad_s2: arm.yaw.v,
            theta_true_rad: arm.theta_true_rad,
            caz_rad: self.caz.half_width_rad(arm.g_act_g),
            yaw: arm.yaw,
            cabin,
        }
    }

    /// One sample. Cannot fail, does not allocate, never returns a non-finite value.
    #[inline]
    pub fn step(&self, st: &mut CueState, input: CueInput) -> CueOutput {
        let arm = self.arm_step(st, input);
        self.cabin_step::<true>(st, &arm)
    }

    /// One sample with the host's time stamp `t_s` checked by `time` (what the C ABI's
    /// `coham_cue_step_at` and Python's `Cueing.step(..., t_s=...)` run): a stamp that does not
    /// advance by the sample time is a time fault, handled as a bad input (held, then the ramp
    /// to the safe state) and flagged [`flags::TIME_FAULT`]. Without a stamp (`None`) nothing
    /// is checked and the check's reference is forgotten (the next stamp only sets it).
    pub fn step_stamped(
        &self,
        st: &mut CueState,
        time: &TimeCheck,
        time_state: &mut TimeCheckState,
        t_s: Option<f64>,
        input: CueInput,
    ) -> CueOutput {
        let fault = match t_s {
            Some(t) => time.check(time_state, t, 1).fault,
            None => {
                *time_state = TimeCheckState::default();
                false
            }
        };
        let input = if fault {
            CueInput {
                nz_g: f64::NAN,
                stick_pitch_lbf: f64::NAN,
            }
        } else {
            input
        };
        let mut o = self.step(st, input);
        if fault {
            o.flags |= flags::TIME_FAULT;
        }
        o
    }

    /// The arm's half of a sample: the input screened and conditioned, Calc Gact, the yaw
    /// drive, and what follows from the arm alone (`G_act`, `theta_true`, `G_lead`, `G_sim`).
    /// Advances only the arm's part of `st` (`yaw`, `last_valid`, `fault_samples`,
    /// `conditioning`). Configurations whose arms are
    /// equal ([`Cue::same_arm`]) get the same [`ArmSample`]s from the same inputs, so a batch
    /// computes them once ([`crate::batch`]).
    #[inline]
    pub fn arm_step(&self, st: &mut CueState, input: CueInput) -> ArmSample {
        let (screened, mut fl) = self.screen(st, input);
        let (nz_g, stick_pitch_lbf) = self.conditioning.step(
            &mut st.conditioning,
            screened.nz_g,
            screened.stick_pitch_lbf,
        );
        let input = CueInput {
            nz_g,
            stick_pitch_lbf,
        };

        // Calc Gact and the centrifuge drive: Omega = sqrt(g/R sqrt(G^2 - 1)).
        let g_demand_g = gscale::g_demand_g(&self.g_scale, input.nz_g);
        let omega_cmd =
            libm::sqrt(self.g_over_r_s2 * libm::sqrt((g_demand_g * g_demand_g - 1.0).max(0.0)));
        let yaw = self.yaw.step(&mut st.yaw, omega_cmd);
        fl |= bit(yaw.range_limited, flags::YAW_RATE_LIMIT)
            | bit(yaw.rate_limited, flags::YAW_ACC_LIMIT)
            | bit(yaw.acc_limited, flags::YAW_JERK_LIMIT);
        self.arm_sample(input, fl, g_demand_g, st.yaw)
    }

    /// What follows from the arm alone, for the screened `input` and the yaw follower's state
    /// `yaw` (after its step, or at rest for a trim).
    #[inline]
    fn arm_sample(
        &self,
        input: CueInput,
        fl: u32,
        g_demand_g: f64,
        yaw: LimiterState,
    ) -> ArmSample {
        let (g_act_g, theta_true_rad, hyp_m_s2) = self.arm_kinematics(yaw);
        let a_t = kin::tangential_acc_m_s2(yaw.v, self.radius_m);
        ArmSample {
            input,
            flags: fl,
            g_demand_g,
            g_act_g,
            g_lead_g: stick::g_lead_g(&self.stick_law, &self.g_scale, input.stick_pitch_lbf),
            theta_true_rad,
            g_sim_g: libm::sqrt(a_t * a_t + hyp_m_s2 * hyp_m_s2) * INV_G0,
            // a_t = 0 whenever the arm is not accelerating: skip the arctangent then.
            a_t_misalignment_rad: if a_t == 0.0 {
                0.0
            } else {
                libm::atan(a_t / hyp_m_s2)
            },
            yaw,
        }
    }

    /// The cabin's half of a sample on the arm's half `arm`: the filter, the tilt drive and the
    /// measures of what it does. With `HEAD = false` Holly's accelerations and the head-frame
    /// columns are not computed (they read NaN): for a batch that writes none of them.
    #[inline]
    pub(crate) fn cabin_step<const HEAD: bool>(
        &self,
        st: &mut CueState,
        arm: &ArmSample,
    ) -> CueOutput {
        let fi = self.filter_input(arm, st.tilt);
        let mut fl = arm.flags;
        let mut f = self.filter.step(&mut st.filter, &fi);
        fl |= f.flags;
        // No filter gives a non-finite command; were one to, the cabin holds where it is (the
        // follower brakes to it within its limits) rather than its state being poisoned.
        if !f.theta_cmd_rad.is_finite() {
            f.theta_cmd_rad = st.tilt.x;
            fl |= flags::FILTER_FALLBACK;
        }
        let tilt = self.tilt.step(&mut st.tilt, f.theta_cmd_rad);
        fl |= bit(tilt.range_limited, flags::TILT_RANGE_LIMIT)
            | bit(tilt.rate_limited, flags::TILT_RATE_LIMIT)
            | bit(tilt.acc_limited, flags::TILT_ACC_LIMIT);
        let (omega, omega_dot) = (fi.omega_rad_s, fi.omega_dot_rad_s2);
        let ([ax, ay, az], [wx, wy, wz], [fx, fy, fz]) = if HEAD {
            // One sin/cos of the cabin angle for Holly's accelerations and the head's motion.
            let (s, c) = libm::sincos(tilt.x);
            let alpha = holly::head_angular_acc_sc_rad_s2(s, c, tilt.v, tilt.a, omega, omega_dot);
            let hm = head::head_motion_sc(
                self.tilt_axis,
                self.radius_m,
                self.head_offset_m,
                s,
                c,
                tilt.v,
                tilt.a,
                omega,
                omega_dot,
            );
            (alpha, hm.omega_rad_s, hm.f_m_s2)
        } else {
            ([f64::NAN; 3], [f64::NAN; 3], [f64::NAN; 3])
        };
        CueOutput {
            g_demand_g: arm.g_demand_g,
            g_act_g: fi.g_act_g,
            g_sim_g: arm.g_sim_g,
            omega_centrifuge_rad_s: omega,
            omega_dot_centrifuge_rad_s2: omega_dot,
            theta_true_rad: fi.theta_true_rad,
            theta_cmd_rad: f.theta_cmd_rad,
            theta_cabin_rad: tilt.x,
            mismatch_rad: tilt.x - fi.theta_true_rad,
            cabin_rate_rad_s: tilt.v,
            cabin_acc_rad_s2: tilt.a,
            a_t_misalignment_rad: arm.a_t_misalignment_rad,
            alpha_x_rad_s2: ax,
            alpha_y_rad_s2: ay,
            alpha_z_rad_s2: az,
            coriolis_rad_s2: holly::cross_coupling_rad_s2(omega, tilt.v),
            g_lead_g: fi.g_lead_g,
            g_max_unf_g: f.g_max_unf_g,
            g_max_filt_g: f.g_max_filt_g,
            u_cmd_rad: f.theta_cmd_rad - fi.theta_true_rad,
            caz_rad: fi.caz_rad,
            omega_head_x_rad_s: wx,
            omega_head_y_rad_s: wy,
            omega_head_z_rad_s: wz,
            f_head_x_m_s2: fx,
            f_head_y_m_s2: fy,
            f_head_z_m_s2: fz,
            nz_cued_g: arm.input.nz_g,
            stick_pitch_cued_lbf: arm.input.stick_pitch_lbf,
            flags: fl,
        }
    }

    /// Do `self` and `other` drive the arm alike: the same sample time, radius, G scaling,
    /// stick law, yaw drive, input screening and input conditioning, bit for bit? Then the same inputs give them the
    /// same [`ArmSample`]s, whatever their filters, CAZ or cabin drives. (These are every
    /// coefficient [`Cue::arm_step`] reads.)
    pub fn same_arm(&self, other: &Cue) -> bool {
        let il = |c: &Cue| {
            let l = c.input_limits;
            [
                c.dt_s,
                c.radius_m,
                c.g_over_r_s2,
                c.r_over_g_s2,
                l.nz_min_g,
                l.nz_max_g,
                l.stick_pitch_abs_max_lbf,
                l.fault_hold_s,
            ]
        };
        crate::table::same_bits(&il(self), &il(other))
            && self.fault_hold_samples == other.fault_hold_samples
            && self.g_scale.same_bits(&other.g_scale)
            && self.stick_law.same_bits(&other.stick_law)
            && crate::table::same_bits(&self.yaw.coefficients(), &other.yaw.coefficients())
            && crate::table::same_bits(
                &self.conditioning.coefficients(),
                &other.conditioning.coefficients(),
            )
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
    /// yaw rate for its G-level, the filter settled, cabin at rest on its command.
    pub fn trimmed(cue: &Cue, input: CueInput) -> Self {
        let input = if cue.is_valid(&input) {
            input
        } else {
            CueInput::SAFE
        };
        let g_demand_g = gscale::g_demand_g(&cue.g_scale, input.nz_g);
        let yaw = LimiterState::at_rest(&cue.yaw, kin::omega_for_g_rad_s(g_demand_g, cue.radius_m));
        let rest = LimiterState::at_rest(&cue.tilt, 0.0);
        let arm = cue.arm_sample(input, 0, g_demand_g, yaw);
        let fi = cue.filter_input(&arm, rest);
        let (filter, theta_cmd) = cue.filter.steady(&fi);
        CueState {
            yaw,
            tilt: LimiterState::at_rest(&cue.tilt, theta_cmd),
            filter,
            last_valid: input,
            fault_samples: 0,
            conditioning: cue.conditioning.steady(input.nz_g, input.stick_pitch_lbf),
        }
    }

    /// Equilibrium at level flight, stick free (the 1.4 G baseline with the default scaling).
    pub fn baseline(cue: &Cue) -> Self {
        Self::trimmed(cue, CueInput::SAFE)
    }
}
