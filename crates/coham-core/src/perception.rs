//! What the pilot perceives: the vestibular models that take the head's angular velocity
//! `omega` [rad/s] and specific force `f` [m/s^2] in head axes (x forward, y left, z up;
//! `f = (0, 0, +g)` at rest, see [`crate::head`]) and run per sample without allocating. Every
//! parameter and equation is traced in `docs/perception.md`.
//!
//! - [`LinearCanal`]: the semicircular canals of Telban & Cardullo (2005), linear, per axis,
//!   with Benson's thresholds ([`CANAL_THRESHOLD_DEG_S`]); `coham.perception.canal` runs it.
//! - [`Observer`]: the observer model of spatial orientation (Merfeld et al. 1993; Merfeld &
//!   Zupan 2002; parameters of Rader, Oman & Merfeld 2009): perceived angular velocity,
//!   perceived "up" (the gravity estimate) and perceived linear acceleration.
//! - [`Svc`]: the 6-DoF subjective-vertical-conflict sickness model, variant IN1 (Inoue, Liu &
//!   Wada 2023; Wada & Bos 2025), after the public MIT-licensed MATLAB reference
//!   `wachan459/6DoF-SVC_model-IN1_Vestibular` (Copyright (c) 2025 Takahiro Wada): conflict
//!   and the motion sickness incidence MSI [%]. Same states, equations and forward-Euler
//!   update as that reference; written anew here.
//!
//! Both integrate with forward Euler at `dt / n`, `n = ceil(dt / 0.01 s)`, so a slow run is
//! sub-stepped to at most 10 ms (the reference's step).

use libm::{atan2, ceil, sqrt};

use crate::kinematics::G0_M_S2;
use crate::ranges::Range;

/// Longest internal integration step [s] (the SVC reference's 0.01 s).
pub const MAX_SUBSTEP_S: f64 = 0.01;

type V3 = [f64; 3];

#[inline]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn scale(k: f64, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}
#[inline]
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn norm(a: V3) -> f64 {
    sqrt(dot(a, a))
}

crate::section! {
    /// The perception models' parameters (section `[perception]`), from their sources
    /// (docs/perception.md): the linear canals of Telban & Cardullo (2005) with Benson, Hutt &
    /// Brown's (1989) thresholds, the observer of Merfeld et al. with Rader, Oman & Merfeld's
    /// (2009) gains, and the SVC model IN1 of Inoue, Liu & Wada (2023) as its MIT-licensed
    /// reference sets it. They enter no cueing output, only what `coham perceive` computes.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct PerceptionConfig in ["perception"] {
        /// Linear canal: long time constant about the head's x (roll) axis (Telban & Cardullo 2005).
        canal_tau_roll_s: f64 = 6.1, number("s", Range::closed(0.1, 100.0));
        /// Linear canal: long time constant about y (pitch).
        canal_tau_pitch_s: f64 = 5.3, number("s", Range::closed(0.1, 100.0));
        /// Linear canal: long time constant about z (yaw).
        canal_tau_yaw_s: f64 = 10.2, number("s", Range::closed(0.1, 100.0));
        /// Linear canal: short time constant.
        canal_tau_short_s: f64 = 0.1, number("s", Range::closed(0.001, 10.0));
        /// Linear canal: adaptation time constant.
        canal_tau_adapt_s: f64 = 30.0, number("s", Range::closed(1.0, 10000.0));
        /// Detection threshold of perceived roll rate (Benson, Hutt & Brown 1989).
        canal_threshold_roll_deg_s: f64 = 2.04, number("deg/s", Range::closed(0.01, 100.0));
        /// Detection threshold of perceived pitch rate.
        canal_threshold_pitch_deg_s: f64 = 2.07, number("deg/s", Range::closed(0.01, 100.0));
        /// Detection threshold of perceived yaw rate.
        canal_threshold_yaw_deg_s: f64 = 1.5, number("deg/s", Range::closed(0.01, 100.0));
        /// Observer: canal long time constant (Rader, Oman & Merfeld 2009: 5.7 s).
        observer_tau_canal_s: f64 = 5.7, number("s", Range::closed(0.1, 100.0));
        /// Observer: canal adaptation time constant (80 s).
        observer_tau_adapt_s: f64 = 80.0, number("s", Range::closed(1.0, 10000.0));
        /// Observer: angular-velocity error gain K_omega (3).
        observer_k_omega: f64 = 3.0, number("-", Range::closed(0.0, 100.0));
        /// Observer: gravity-direction error gain on the gravity estimate K_f (2).
        observer_k_f: f64 = 2.0, number("-", Range::closed(0.0, 100.0));
        /// Observer: gravity-direction error gain on the angular-velocity estimate K_omega_f (2).
        observer_k_omega_f: f64 = 2.0, number("-", Range::closed(0.0, 100.0));
        /// Observer: linear-acceleration error gain K_a (-2; negative in Merfeld's GIF = g - a
        /// sign; below 1).
        observer_k_a: f64 = -2.0, number("-", Range::closed(-100.0, 1.0).max_excl());
        /// Observer: gravity magnitude of the internal model.
        observer_gravity_m_s2: f64 = G0_M_S2, number("m/s^2", Range::closed(1.0, 100.0));
        /// SVC: weight of the (true) linear acceleration in the internal GIF, Ka (0.1).
        svc_k_a: f64 = 0.1, number("-", Range::closed(0.0, 10.0));
        /// SVC: weight of the angular velocity in the internal model, Kw (0.1).
        svc_k_w: f64 = 0.1, number("-", Range::closed(0.0, 10.0));
        /// SVC: angular-velocity conflict gain, Kwc (10).
        svc_k_wc: f64 = 10.0, number("-", Range::closed(0.0, 1000.0));
        /// SVC: vertical-conflict integral gain, Kvc (5).
        svc_k_vc: f64 = 5.0, number("-", Range::closed(0.0, 1000.0));
        /// SVC: acceleration conflict gain, Kac (0.5).
        svc_k_ac: f64 = 0.5, number("-", Range::closed(0.0, 100.0));
        /// SVC: canal time constant, taud (7 s).
        svc_tau_d_s: f64 = 7.0, number("s", Range::closed(0.1, 100.0));
        /// SVC: canal adaptation time constant, taua (190 s).
        svc_tau_a_s: f64 = 190.0, number("s", Range::closed(1.0, 10000.0));
        /// SVC: gravity-estimation (subjective vertical) time constant, tau (2 s).
        svc_tau_s: f64 = 2.0, number("s", Range::closed(0.01, 100.0));
        /// SVC: MSI at saturated conflict, P (85 %).
        svc_p_pct: f64 = 85.0, number("%", Range::closed(0.0, 100.0));
        /// SVC: time constant of the MSI's second-order lag, tauI (720 s).
        svc_tau_i_s: f64 = 720.0, number("s", Range::closed(1.0, 100000.0));
        /// SVC: conflict at half saturation of the Hill function, b (0.5 m/s^2).
        svc_b_m_s2: f64 = 0.5, number("m/s^2", Range::closed(0.001, 100.0));
        /// SVC: gravity magnitude the true-gravity state is renormalised to.
        svc_gravity_m_s2: f64 = G0_M_S2, number("m/s^2", Range::closed(1.0, 100.0));
    }
}

impl PerceptionConfig {
    /// The observer's parameters.
    pub const fn observer(&self) -> ObserverParams {
        ObserverParams {
            tau_canal_s: self.observer_tau_canal_s,
            tau_adapt_s: self.observer_tau_adapt_s,
            k_omega: self.observer_k_omega,
            k_f: self.observer_k_f,
            k_omega_f: self.observer_k_omega_f,
            k_a: self.observer_k_a,
            gravity_m_s2: self.observer_gravity_m_s2,
        }
    }

    /// The SVC model's parameters.
    pub const fn svc(&self) -> SvcParams {
        SvcParams {
            k_a: self.svc_k_a,
            k_w: self.svc_k_w,
            k_wc: self.svc_k_wc,
            k_vc: self.svc_k_vc,
            k_ac: self.svc_k_ac,
            tau_d_s: self.svc_tau_d_s,
            tau_a_s: self.svc_tau_a_s,
            tau_s: self.svc_tau_s,
            p_pct: self.svc_p_pct,
            tau_i_s: self.svc_tau_i_s,
            b_m_s2: self.svc_b_m_s2,
            gravity_m_s2: self.svc_gravity_m_s2,
        }
    }
}

const P: PerceptionConfig = PerceptionConfig::DEFAULT;
/// Long time constants of the linear canals per head axis (x roll, y pitch, z yaw) [s]: the
/// `[perception]` defaults.
pub const CANAL_TAU_LONG_S: [f64; 3] = [P.canal_tau_roll_s, P.canal_tau_pitch_s, P.canal_tau_yaw_s];
/// Short time constant of the linear canals [s] (the default).
pub const CANAL_TAU_SHORT_S: f64 = P.canal_tau_short_s;
/// Adaptation time constant of the linear canals [s] (the default).
pub const CANAL_TAU_ADAPT_S: f64 = P.canal_tau_adapt_s;
/// Detection thresholds of perceived rotation per head axis (x roll, y pitch, z yaw) [deg/s]
/// (the defaults).
pub const CANAL_THRESHOLD_DEG_S: [f64; 3] = [
    P.canal_threshold_roll_deg_s,
    P.canal_threshold_pitch_deg_s,
    P.canal_threshold_yaw_deg_s,
];

/// One semicircular canal of Telban & Cardullo (2005), linear:
/// `omega_perceived / omega = tau_L tau_a s^2 / ((tau_L s + 1)(tau_S s + 1)(tau_a s + 1))`,
/// discretised by the bilinear (Tustin) transform at the sample time. It runs as the cascade
/// of its three first-order factors `tau_L s / (tau_L s + 1)`, `tau_a s / (tau_a s + 1)` and
/// `1 / (tau_S s + 1)`, each discretised alike (the bilinear transform of a product is the
/// product of the transforms, so this is the same filter as `scipy.signal.bilinear` of the
/// cubic run by `scipy.signal.lfilter`, and better conditioned: the cubic's direct form loses
/// about 7 digits at 1 kHz, where its three poles crowd at `z = 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearCanal {
    /// Per section `(b0, b1, a1)`: `y = b0 x + z`, `z' = b1 x - a1 y`.
    sections: [[f64; 3]; 3],
}

/// The state of a [`LinearCanal`]: one delay per section.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LinearCanalState {
    /// The sections' delays (transposed direct form II).
    pub z: [f64; 3],
}

impl LinearCanal {
    /// The canal with long, short and adaptation time constants [s] at sample time `dt_s` [s].
    /// With `s = K (1 - q) / (1 + q)`, `q = z^-1`, `K = 2 / dt`: `tau s / (tau s + 1)` is
    /// `c (1 - q) / (1 + a1 q)` and `1 / (tau s + 1)` is `d (1 + q) / (1 + a1 q)`, with
    /// `c = tau K / (tau K + 1)`, `d = 1 / (tau K + 1)`, `a1 = (1 - tau K) / (1 + tau K)`.
    pub fn new(tau_long_s: f64, tau_short_s: f64, tau_adapt_s: f64, dt_s: f64) -> Self {
        let k = 2.0 / dt_s;
        let high_pass = |tau: f64| {
            let tk = tau * k;
            let c = tk / (tk + 1.0);
            [c, -c, (1.0 - tk) / (1.0 + tk)]
        };
        let low_pass = |tau: f64| {
            let tk = tau * k;
            let d = 1.0 / (tk + 1.0);
            [d, d, (1.0 - tk) / (1.0 + tk)]
        };
        LinearCanal {
            sections: [
                high_pass(tau_long_s),
                high_pass(tau_adapt_s),
                low_pass(tau_short_s),
            ],
        }
    }

    /// The state settled on a constant input `x0` (a run that starts after the pilot has sat at
    /// its baseline long enough: the output is then 0 throughout for a constant input). The
    /// first high-pass holds the input; the sections after it see 0.
    pub fn adapted(&self, x0: f64) -> LinearCanalState {
        LinearCanalState {
            z: [-self.sections[0][0] * x0, 0.0, 0.0],
        }
    }

    /// One sample: the perceived angular velocity for the input `x` [rad/s].
    #[inline]
    pub fn step(&self, st: &mut LinearCanalState, x: f64) -> f64 {
        let mut u = x;
        for ([b0, b1, a1], z) in self.sections.iter().zip(st.z.iter_mut()) {
            let y = b0 * u + *z;
            *z = b1 * u - a1 * y;
            u = y;
        }
        u
    }
}

/// Number of forward-Euler sub-steps for a sample time (at least 1).
#[inline]
pub fn substeps(dt_s: f64) -> u32 {
    (ceil(dt_s / MAX_SUBSTEP_S - 1e-9) as u32).max(1)
}

/// Semicircular-canal dynamics with adaptation, per axis:
/// `y / u = s^2 / ((s + 1/tau_d)(s + 1/tau_a)) = tau_d s/(tau_d s + 1) * tau_a s/(tau_a s + 1)`,
/// in the reference's state form `x'' = -(1/tau_d + 1/tau_a) x' - x/(tau_d tau_a) - u`,
/// `y = (1/tau_d + 1/tau_a) x' + x/(tau_d tau_a) + u`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Canal {
    /// `x` per axis.
    pub x: V3,
    /// `x'` per axis.
    pub xd: V3,
}

impl Canal {
    /// Adapted to a constant input `u` (output 0).
    pub fn adapted(u: V3, tau_d_s: f64, tau_a_s: f64) -> Self {
        Canal {
            x: scale(-tau_d_s * tau_a_s, u),
            xd: [0.0; 3],
        }
    }
    /// The output for input `u` with the current state.
    #[inline]
    pub fn output(&self, u: V3, a: f64, b: f64) -> V3 {
        add(add(scale(a, self.xd), scale(b, self.x)), u)
    }
    /// `y - u`: the part of the output that is state.
    #[inline]
    fn state_part(&self, a: f64, b: f64) -> V3 {
        add(scale(a, self.xd), scale(b, self.x))
    }
    /// One Euler step of `h` seconds with input `u`.
    #[inline]
    fn advance(&mut self, u: V3, a: f64, b: f64, h: f64) {
        let xdd = sub(scale(-1.0, self.state_part(a, b)), u);
        self.x = add(self.x, scale(h, self.xd));
        self.xd = add(self.xd, scale(h, xdd));
    }
}

/// Observer-model parameters (Rader, Oman & Merfeld 2009, after Merfeld & Zupan 2002).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverParams {
    /// Canal long time constant [s] (5.7 s).
    pub tau_canal_s: f64,
    /// Canal adaptation time constant [s] (80 s).
    pub tau_adapt_s: f64,
    /// Angular-velocity error gain `K_omega` (3).
    pub k_omega: f64,
    /// Gravity-direction error gain on the gravity estimate `K_f` (2).
    pub k_f: f64,
    /// Gravity-direction error gain on the angular-velocity estimate `K_omega_f` (2).
    pub k_omega_f: f64,
    /// Linear-acceleration error gain `K_a` (-2; negative in Merfeld's GIF = g - a sign).
    pub k_a: f64,
    /// Gravity magnitude of the internal model [m/s^2].
    pub gravity_m_s2: f64,
}

impl Default for ObserverParams {
    /// The `[perception]` defaults ([`PerceptionConfig::DEFAULT`]).
    fn default() -> Self {
        PerceptionConfig::DEFAULT.observer()
    }
}

/// The observer's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverState {
    /// The canals (sensor).
    pub canal: Canal,
    /// The brain's internal model of the canals.
    pub canal_model: Canal,
    /// Perceived "up" (gravity estimate as a specific force) in head axes [m/s^2].
    pub g_hat: V3,
}

/// One sample of perception.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Perceived {
    /// Perceived angular velocity in head axes [rad/s].
    pub omega_rad_s: V3,
    /// Perceived "up" in head axes [m/s^2] (`(0, 0, g)` when feeling upright).
    pub up_m_s2: V3,
    /// Perceived linear acceleration in head axes [m/s^2].
    pub acc_m_s2: V3,
}

/// The observer model, built for a sample time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observer {
    p: ObserverParams,
    a: f64,
    b: f64,
    h: f64,
    n: u32,
    acc_gain: f64,
}

/// Rotation vector that turns `from` onto `to` (angle [rad] times unit axis).
#[inline]
fn rotation_vector(from: V3, to: V3) -> V3 {
    let c = cross(from, to);
    let s = norm(c);
    if s <= 1e-300 {
        return [0.0; 3];
    }
    scale(atan2(s, dot(from, to)) / s, c)
}

impl Observer {
    /// Build for the sample time `dt_s` (> 0).
    pub fn new(p: ObserverParams, dt_s: f64) -> Self {
        let n = substeps(dt_s);
        Observer {
            p,
            a: 1.0 / p.tau_canal_s + 1.0 / p.tau_adapt_s,
            b: 1.0 / (p.tau_canal_s * p.tau_adapt_s),
            h: dt_s / n as f64,
            n,
            // a_hat = -K_a e_a with e_a = f - (g_hat + a_hat), solved: -K_a/(1 - K_a) (f - g_hat).
            acc_gain: -p.k_a / (1.0 - p.k_a),
        }
    }

    /// Equilibrium for a constant input: canals adapted, nothing perceived to rotate, the
    /// perceived up along `f` (after a long time the brain takes the GIA for vertical).
    pub fn settled(&self, omega: V3, f: V3) -> ObserverState {
        let nf = norm(f);
        ObserverState {
            canal: Canal::adapted(omega, self.p.tau_canal_s, self.p.tau_adapt_s),
            canal_model: Canal::default(),
            g_hat: if nf > 0.0 {
                scale(self.p.gravity_m_s2 / nf, f)
            } else {
                [0.0, 0.0, self.p.gravity_m_s2]
            },
        }
    }

    /// What is perceived with the current state for input `(omega, f)` (no state change).
    #[inline]
    fn perceive(&self, st: &ObserverState, omega: V3, f: V3) -> (Perceived, V3) {
        let p = &self.p;
        let omega_s = st.canal.output(omega, self.a, self.b);
        let a_hat = scale(self.acc_gain, sub(f, st.g_hat));
        let f_hat = add(st.g_hat, a_hat);
        // e_f: rotation from the sensed GIF to the expected one (Merfeld & Zupan 2002).
        let e_f = rotation_vector(f, f_hat);
        // omega_hat = K_omega (omega_s - omega_hat_s) + K_omega_f e_f, with the internal canal
        // model's output omega_hat_s = omega_hat + (its state part): solved for omega_hat.
        let c_m = st.canal_model.state_part(self.a, self.b);
        let omega_hat = scale(
            1.0 / (1.0 + p.k_omega),
            add(scale(p.k_omega, sub(omega_s, c_m)), scale(p.k_omega_f, e_f)),
        );
        (
            Perceived {
                omega_rad_s: omega_hat,
                up_m_s2: st.g_hat,
                acc_m_s2: a_hat,
            },
            e_f,
        )
    }

    /// One sample: what is perceived at its start, then the state advanced over `dt_s`.
    #[inline]
    pub fn step(&self, st: &mut ObserverState, omega: V3, f: V3) -> Perceived {
        let (out, _) = self.perceive(st, omega, f);
        for _ in 0..self.n {
            let (q, e_f) = self.perceive(st, omega, f);
            // Gravity is fixed in space, so it turns in head axes at -omega_hat; K_f turns it
            // further towards the sensed GIF: g_hat' = -(omega_hat + K_f e_f) x g_hat.
            let rot = add(q.omega_rad_s, scale(self.p.k_f, e_f));
            let g_dot = scale(-1.0, cross(rot, st.g_hat));
            st.canal.advance(omega, self.a, self.b, self.h);
            st.canal_model
                .advance(q.omega_rad_s, self.a, self.b, self.h);
            let g = add(st.g_hat, scale(self.h, g_dot));
            let ng = norm(g);
            st.g_hat = if ng > 0.0 {
                scale(self.p.gravity_m_s2 / ng, g)
            } else {
                st.g_hat
            };
        }
        out
    }
}

/// 6-DoF SVC (IN1) parameters, as in the reference's `setSVCIN1Param.m` (Inoue et al. 2023).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SvcParams {
    /// `Ka`: weight of the (true) linear acceleration in the internal GIF (0.1).
    pub k_a: f64,
    /// `Kw`: weight of the angular velocity in the internal model (0.1).
    pub k_w: f64,
    /// `Kwc`: angular-velocity conflict gain (10).
    pub k_wc: f64,
    /// `Kvc`: vertical-conflict integral gain (5).
    pub k_vc: f64,
    /// `Kac`: acceleration conflict gain (0.5).
    pub k_ac: f64,
    /// `taud`: canal time constant [s] (7).
    pub tau_d_s: f64,
    /// `taua`: canal adaptation time constant [s] (190).
    pub tau_a_s: f64,
    /// `tau`: gravity-estimation (subjective vertical) time constant [s] (2).
    pub tau_s: f64,
    /// `P`: MSI at saturated conflict [%] (85).
    pub p_pct: f64,
    /// `tauI`: time constant of the MSI's second-order lag [s] (720).
    pub tau_i_s: f64,
    /// `b`: conflict at half saturation of the Hill function [m/s^2] (0.5).
    pub b_m_s2: f64,
    /// Gravity magnitude the true-gravity state is renormalised to [m/s^2] (the reference: 9.81).
    pub gravity_m_s2: f64,
}

impl Default for SvcParams {
    /// The `[perception]` defaults ([`PerceptionConfig::DEFAULT`]).
    fn default() -> Self {
        PerceptionConfig::DEFAULT.svc()
    }
}

/// The SVC model's 23 states, named as in the reference (`xstate(1:23)`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SvcState {
    /// Canals `x_scc`, `dotx_scc` (1:6).
    pub canal: Canal,
    /// Sensed vertical `v_s` (7:9) [m/s^2].
    pub v_s: V3,
    /// Subjective (expected) vertical `hv_s` (10:12) [m/s^2].
    pub hv_s: V3,
    /// Internal canal model state `x_hscc` (13:15).
    pub x_hscc: V3,
    /// Integral of the vertical conflict `x_vc` (16:18).
    pub x_vc: V3,
    /// True gravity (up) in head axes `g` (19:21) [m/s^2].
    pub g: V3,
    /// `dotMsi` (22) [%/s].
    pub msi_dot: f64,
    /// `Msi` (23) [%].
    pub msi: f64,
}

impl SvcState {
    /// The 23 states in the reference's order.
    pub fn to_array(&self) -> [f64; 23] {
        let mut x = [0.0; 23];
        let parts = [
            self.canal.x,
            self.canal.xd,
            self.v_s,
            self.hv_s,
            self.x_hscc,
            self.x_vc,
            self.g,
        ];
        for (i, p) in parts.iter().enumerate() {
            x[3 * i..3 * i + 3].copy_from_slice(p);
        }
        x[21] = self.msi_dot;
        x[22] = self.msi;
        x
    }
}

/// One SVC sample.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SvcOut {
    /// Vertical conflict `|v_s - hv_s|` [m/s^2].
    pub conflict_m_s2: f64,
    /// Motion sickness incidence [%].
    pub msi_pct: f64,
    /// Subjective vertical `hv_s` in head axes [m/s^2].
    pub hv_s: V3,
}

/// The 6-DoF SVC (IN1) model, built for a sample time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Svc {
    p: SvcParams,
    a: f64,
    b: f64,
    h: f64,
    n: u32,
}

impl Svc {
    /// Build for the sample time `dt_s` (> 0).
    pub fn new(p: SvcParams, dt_s: f64) -> Self {
        let n = substeps(dt_s);
        Svc {
            p,
            a: 1.0 / p.tau_d_s + 1.0 / p.tau_a_s,
            b: 1.0 / (p.tau_d_s * p.tau_a_s),
            h: dt_s / n as f64,
            n,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &SvcParams {
        &self.p
    }

    /// The equilibrium for a constant input `(omega, f)` with the true "up" `up` in head axes
    /// (the direction of `f` when not known: what the reference assumes), MSI 0. The reference
    /// finds it by running the constant input for 30 min; it is solved here in closed form
    /// (canals adapted, `v_s = hv_s = f`, `x_hscc = -Kw omega`,
    /// `x_vc = (f - Ka (f - g)) / Kvc`); for `omega` along `up` it is a fixed point of
    /// [`Svc::step`] (tested).
    pub fn settled(&self, omega: V3, f: V3, up: Option<V3>) -> SvcState {
        let p = &self.p;
        let dir = up.unwrap_or(f);
        let nd = norm(dir);
        let g = if nd > 0.0 {
            scale(p.gravity_m_s2 / nd, dir)
        } else {
            [0.0, 0.0, p.gravity_m_s2]
        };
        let a = sub(f, g);
        SvcState {
            canal: Canal::adapted(omega, p.tau_d_s, p.tau_a_s),
            v_s: f,
            hv_s: f,
            x_hscc: scale(-p.k_w, omega),
            x_vc: scale(1.0 / p.k_vc, sub(f, scale(p.k_a, a))),
            g,
            msi_dot: 0.0,
            msi: 0.0,
        }
    }

    /// One reference step (`sixdofSVC_IN1_public.m`) of `h` seconds.
    #[inline]
    fn euler(&self, x: &mut SvcState, omega: V3, f: V3, h: f64) {
        let p = &self.p;
        let a = sub(f, x.g);
        let omega_s = x.canal.output(omega, self.a, self.b);
        let a_s = sub(f, x.v_s);
        let hf = scale(
            1.0 / (1.0 + p.k_ac),
            add(
                add(scale(p.k_a, a), scale(p.k_vc, x.x_vc)),
                scale(p.k_ac, add(a_s, x.hv_s)),
            ),
        );
        let homega_s = scale(
            1.0 / (1.0 + p.k_wc),
            add(add(x.x_hscc, scale(p.k_w, omega)), scale(p.k_wc, omega_s)),
        );
        let c = norm(sub(x.v_s, x.hv_s)) / p.b_m_s2;
        let c2 = c * c;
        let x_h = c2 / (1.0 + c2);
        let dv_s = sub(scale(1.0 / p.tau_s, sub(f, x.v_s)), cross(omega_s, x.v_s));
        let dhv_s = sub(
            scale(1.0 / p.tau_s, sub(hf, x.hv_s)),
            cross(homega_s, x.hv_s),
        );
        let dx_hscc = scale(
            -1.0 / p.tau_d_s,
            add(
                x.x_hscc,
                add(scale(p.k_w, omega), scale(p.k_wc, sub(omega_s, homega_s))),
            ),
        );
        let dx_vc = sub(x.v_s, x.hv_s);
        let dg = scale(-1.0, cross(omega, x.g));
        let ddmsi =
            (-2.0 * p.tau_i_s * x.msi_dot - x.msi + p.p_pct * x_h) / (p.tau_i_s * p.tau_i_s);
        let dmsi = x.msi_dot;

        x.canal.advance(omega, self.a, self.b, h);
        x.v_s = add(x.v_s, scale(h, dv_s));
        x.hv_s = add(x.hv_s, scale(h, dhv_s));
        x.x_hscc = add(x.x_hscc, scale(h, dx_hscc));
        x.x_vc = add(x.x_vc, scale(h, dx_vc));
        let g = add(x.g, scale(h, dg));
        let ng = norm(g);
        if ng > 0.0 {
            x.g = scale(p.gravity_m_s2 / ng, g);
        }
        x.msi_dot += h * ddmsi;
        x.msi += h * dmsi;
    }

    /// One sample: the state advanced over `dt_s` with input `(omega, f)`, then the conflict
    /// and MSI of the new state (as the reference's test loop reports them).
    #[inline]
    pub fn step(&self, x: &mut SvcState, omega: V3, f: V3) -> SvcOut {
        for _ in 0..self.n {
            self.euler(x, omega, f, self.h);
        }
        SvcOut {
            conflict_m_s2: norm(sub(x.v_s, x.hv_s)),
            msi_pct: x.msi,
            hv_s: x.hv_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svc_settled_state_is_a_fixed_point() {
        let svc = Svc::new(SvcParams::default(), 0.01);
        // At rest, and steadily spinning about the true vertical with a tilted GIA.
        let cases = [
            ([0.0, 0.0, 0.0], [0.0, 0.0, G0_M_S2], None),
            (
                [-1.0, 0.0, 1.2],
                [0.0, 0.0, 15.0],
                Some([-9.0, 0.0, 1.2 * 9.0]),
            ),
        ];
        for (w, f, up) in cases {
            let x0 = svc.settled(w, f, up);
            let mut x = x0;
            for _ in 0..1000 {
                svc.step(&mut x, w, f);
            }
            let (a, b) = (x0.to_array(), x.to_array());
            for i in 0..23 {
                assert!(
                    (a[i] - b[i]).abs() < 1e-9,
                    "state {i}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
        }
    }

    #[test]
    fn observer_at_rest_stays_at_rest_and_settles_to_the_gia() {
        let obs = Observer::new(ObserverParams::default(), 0.01);
        let f = [G0_M_S2 * libm::sin(0.2), 0.0, G0_M_S2 * libm::cos(0.2)];
        let mut st = obs.settled([0.0; 3], f);
        for _ in 0..100 {
            let q = obs.step(&mut st, [0.0; 3], f);
            assert!(norm(q.omega_rad_s) < 1e-12);
            assert!(norm(q.acc_m_s2) < 1e-12);
        }
        assert!((norm(st.g_hat) - G0_M_S2).abs() < 1e-12);
    }

    #[test]
    fn substeps_cap_the_step_at_10_ms() {
        assert_eq!(substeps(0.001), 1);
        assert_eq!(substeps(0.01), 1);
        assert_eq!(substeps(0.02), 2);
        assert_eq!(substeps(1.0), 100);
    }
}
