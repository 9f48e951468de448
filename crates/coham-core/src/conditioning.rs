//! Input conditioning: the stage between the input screening and Calc Gact that takes out of the
//! aircraft's `Nz` and the pilot's stick force what a cueing cannot use and a drive must not see.
//!
//! **What a recorded log carries.** A fighter's `Nz` sensor adds about 0.005-0.05 G of broadband
//! noise, and at high G and angle of attack the airframe buffets at 8-15 Hz; a stick-force
//! sensor adds a few tenths of a lbf of noise and the pilot's physiological tremor at 8-12 Hz.
//! The pilot's own G commands, and what an Nz-commanding aircraft does with them, lie below about
//! 1.5 Hz (the F-16 with our Nz law: `t63` about 0.45 s). Everything above that reaches the
//! centrifuge unfiltered without conditioning: the arm's yaw drive chases the noise at its
//! acceleration limit, so the true alignment angle's own acceleration switches sign every sample,
//! and the cabin, following it, sits at the tilt drive's acceleration limit on 15-94 % of the
//! samples of such a log (docs/corpus.md).
//!
//! **The design.** Each channel passes a fourth-order Butterworth low-pass (two biquad sections,
//! bilinear transform with the cut-off pre-warped, as `scipy.signal.butter(4, fc, fs=...)`).
//! Fourth order because a second-order low-pass passes white noise straight into its output's
//! second derivative (`s^2 H(s)` tends to `wn^2` at high frequency), and the second derivative of
//! `Nz` is what drives the cabin's acceleration; from third order on it is band-limited. At the
//! default 5 Hz the stage delays slow signals by `2.613 / w_a` = 83 ms (its group delay at DC,
//! `w_a = 2 fs tan(pi fc / fs)`) and attenuates 8 Hz buffet by 16 dB, 10 Hz by 24 dB and 15 Hz by
//! 38 dB (`|H(f)| = 1 / sqrt(1 + (tan(pi f / fs) / tan(pi fc / fs))^8)`). The delay is a delay of
//! the G cue, not a misalignment: the cabin aligns with the G the arm achieves. The alternatives
//! measured on the corpus (second-order Butterworth and critically damped, third order, Bessel,
//! other cut-offs, a stick-driven complementary estimator, a jerk-limited arm) are compared in
//! docs/conditioning.md.
//!
//! **Where it applies** (`conditioning.mode`): `auto` conditions `coham-smooth` and
//! `predictive` and leaves Rocket Man and COHAM as the paper wrote them ("paper mode", which the
//! golden cases reproduce); `on` conditions every filter, `off` none. During an input fault the
//! stage filters the held sample, and the ramp to the safe input passes through it too.
//!
//! A cut-off of `inf` leaves its channel unfiltered; a cut-off above 40 % of the sample rate is
//! lowered to it (the samples are too sparse to carry what it would remove), which
//! [`Conditioning::nz_cutoff_hz`] reports.

use crate::error::ConfigError;
use crate::filters::FilterKind;
use crate::ranges::Range;
use crate::schema::Choice;
use libm::tan;

/// Where the conditioning applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ConditioningMode {
    /// Every filter conditioned but the paper's ([`crate::filters::FilterInfo::paper`]: Rocket
    /// Man and COHAM run in paper mode): `coham-smooth` and `predictive`.
    Auto,
    /// Every filter conditioned.
    On,
    /// No filter conditioned.
    Off,
}

impl ConditioningMode {
    /// The names, in index order.
    pub const NAMES: &'static [&'static str] = <ConditioningMode as Choice>::NAMES;

    /// Is the stage active for `filter`?
    pub const fn applies_to(&self, filter: FilterKind) -> bool {
        match self {
            ConditioningMode::On => true,
            ConditioningMode::Off => false,
            // Every filter but the paper's (the registry's `paper`: they run as written).
            ConditioningMode::Auto => !filter.info().paper,
        }
    }
}

impl Choice for ConditioningMode {
    const NAMES: &'static [&'static str] = &["auto", "on", "off"];
    fn index(self) -> usize {
        self as usize
    }
    fn from_index(i: usize) -> Option<Self> {
        [
            ConditioningMode::Auto,
            ConditioningMode::On,
            ConditioningMode::Off,
        ]
        .get(i)
        .copied()
    }
}

crate::section! {
    /// Section `[conditioning]`. The defaults: `auto`, both channels at 5 Hz
    /// (docs/conditioning.md: the measured alternatives).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct ConditioningConfig in ["conditioning"] {
        /// Which filters are conditioned: auto (coham-smooth and predictive; Rocket Man and COHAM
        /// as the paper wrote them), on (all), off (none).
        mode: ConditioningMode = ConditioningMode::Auto, choice;
        /// Cut-off of the Nz channel's fourth-order Butterworth low-pass (inf: unfiltered).
        nz_cutoff_hz: f64 = 5.0, number("Hz", Range::at_least(CUTOFF_MIN_HZ).inf("unfiltered").and("lowered to 40 % of the sample rate"));
        /// Cut-off of the stick channel's fourth-order Butterworth low-pass (inf: unfiltered).
        stick_cutoff_hz: f64 = 5.0, number("Hz", Range::at_least(CUTOFF_MIN_HZ).inf("unfiltered").and("lowered to 40 % of the sample rate"));
    }
}

/// Lowest accepted cut-off [Hz]: below it the stage would delay the G cue by more than 0.8 s.
/// (No highest: a cut-off above 40 % of the sample rate is lowered to it.)
pub const CUTOFF_MIN_HZ: f64 = 0.5;
/// A cut-off is lowered to this fraction of the sample rate.
pub const CUTOFF_MAX_FRACTION_OF_RATE: f64 = 0.4;
/// Damping of the two sections of a fourth-order Butterworth low-pass: `sin(pi / 8)` and
/// `sin(3 pi / 8)` (its analog poles on the unit circle at 5/8 and 7/8 of pi).
const BUTTER4_DAMPING: [f64; 2] = [0.382_683_432_365_089_8, 0.923_879_532_511_286_7];

/// One biquad section `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`, transposed direct
/// form II.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// The identity.
    const IDENTITY: Biquad = Biquad {
        b: [1.0, 0.0, 0.0],
        a: [0.0, 0.0],
    };

    /// `w^2 / (s^2 + 2 zeta w s + w^2)` through the bilinear transform, `w` pre-warped so that
    /// `k = tan(pi fc / fs) = w / (2 fs)`.
    fn lowpass(k: f64, zeta: f64) -> Self {
        let k2 = k * k;
        let a0 = 1.0 + 2.0 * zeta * k + k2;
        let b0 = k2 / a0;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k2 - 1.0) / a0, (1.0 - 2.0 * zeta * k + k2) / a0],
        }
    }

    /// The state of this section settled on a constant input `u` (unit DC gain: output `u`).
    fn steady(&self, u: f64) -> [f64; 2] {
        // y = u; s1 = b1 u - a1 y + s2, s2 = b2 u - a2 y.
        let s2 = (self.b[2] - self.a[1]) * u;
        [(self.b[1] - self.a[0]) * u + s2, s2]
    }

    #[inline(always)]
    fn step(&self, s: &mut [f64; 2], u: f64) -> f64 {
        let y = self.b[0] * u + s[0];
        s[0] = self.b[1] * u - self.a[0] * y + s[1];
        s[1] = self.b[2] * u - self.a[1] * y;
        y
    }

    fn coefficients(&self) -> [f64; 5] {
        [self.b[0], self.b[1], self.b[2], self.a[0], self.a[1]]
    }
}

/// A fourth-order Butterworth low-pass (or the identity for a channel left unfiltered).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Butter4 {
    sections: [Biquad; 2],
    /// The cut-off it was built for [Hz] (`inf`: the identity).
    cutoff_hz: f64,
}

/// The state of a [`Butter4`]: two sections of two.
pub type Butter4State = [[f64; 2]; 2];

impl Butter4 {
    /// For cut-off `cutoff_hz` (`inf`: the identity) at sample time `dt_s`; the cut-off is
    /// lowered to [`CUTOFF_MAX_FRACTION_OF_RATE`] of the sample rate.
    fn new(cutoff_hz: f64, dt_s: f64) -> Self {
        if cutoff_hz == f64::INFINITY {
            return Butter4 {
                sections: [Biquad::IDENTITY; 2],
                cutoff_hz,
            };
        }
        let fc = cutoff_hz.min(CUTOFF_MAX_FRACTION_OF_RATE / dt_s);
        let k = tan(core::f64::consts::PI * fc * dt_s);
        Butter4 {
            sections: [
                Biquad::lowpass(k, BUTTER4_DAMPING[0]),
                Biquad::lowpass(k, BUTTER4_DAMPING[1]),
            ],
            cutoff_hz: fc,
        }
    }

    /// The cut-off applied [Hz] (`inf`: unfiltered).
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// The delay of slow signals [s]: the group delay at DC, `2 (zeta_1 + zeta_2) / w_a` with
    /// `w_a = 2 fs tan(pi fc / fs)` (the bilinear transform keeps the analog prototype's DC
    /// group delay); 0 when unfiltered.
    pub fn lag_s(&self, dt_s: f64) -> f64 {
        if self.cutoff_hz == f64::INFINITY {
            return 0.0;
        }
        let w_a = 2.0 / dt_s * tan(core::f64::consts::PI * self.cutoff_hz * dt_s);
        2.0 * (BUTTER4_DAMPING[0] + BUTTER4_DAMPING[1]) / w_a
    }

    fn steady(&self, u: f64) -> Butter4State {
        [self.sections[0].steady(u), self.sections[1].steady(u)]
    }

    /// One sample.
    #[inline]
    pub fn step(&self, s: &mut Butter4State, u: f64) -> f64 {
        let y = self.sections[0].step(&mut s[0], u);
        self.sections[1].step(&mut s[1], y)
    }

    fn coefficients(&self) -> [f64; 11] {
        let (a, b) = (
            self.sections[0].coefficients(),
            self.sections[1].coefficients(),
        );
        [
            a[0],
            a[1],
            a[2],
            a[3],
            a[4],
            b[0],
            b[1],
            b[2],
            b[3],
            b[4],
            self.cutoff_hz,
        ]
    }
}

/// The built stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    nz: Butter4,
    stick: Butter4,
    active: bool,
}

/// Its state: each channel's filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConditioningState {
    /// The `Nz` channel [G].
    pub nz: Butter4State,
    /// The stick channel [lbf].
    pub stick: Butter4State,
}

impl Conditioning {
    /// Validate `config` and build for `filter` at sample time `dt_s`.
    pub fn try_build(
        config: &ConditioningConfig,
        filter: FilterKind,
        dt_s: f64,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Conditioning {
            nz: Butter4::new(config.nz_cutoff_hz, dt_s),
            stick: Butter4::new(config.stick_cutoff_hz, dt_s),
            active: config.mode.applies_to(filter),
        })
    }

    /// Does the stage change the input (active, and at least one channel filtered)?
    pub fn is_active(&self) -> bool {
        self.active && (self.nz.cutoff_hz.is_finite() || self.stick.cutoff_hz.is_finite())
    }

    /// The `Nz` channel's filter.
    pub fn nz(&self) -> &Butter4 {
        &self.nz
    }

    /// The stick channel's filter.
    pub fn stick(&self) -> &Butter4 {
        &self.stick
    }

    /// Settled on a constant `(nz_g, stick_pitch_lbf)`.
    pub fn steady(&self, nz_g: f64, stick_pitch_lbf: f64) -> ConditioningState {
        ConditioningState {
            nz: self.nz.steady(nz_g),
            stick: self.stick.steady(stick_pitch_lbf),
        }
    }

    /// One sample: the conditioned `(nz_g, stick_pitch_lbf)` (the input itself when inactive).
    #[inline]
    pub fn step(&self, st: &mut ConditioningState, nz_g: f64, stick_pitch_lbf: f64) -> (f64, f64) {
        if !self.active {
            return (nz_g, stick_pitch_lbf);
        }
        (
            self.nz.step(&mut st.nz, nz_g),
            self.stick.step(&mut st.stick, stick_pitch_lbf),
        )
    }

    /// Every coefficient, for a bitwise comparison of two arms.
    pub(crate) fn coefficients(&self) -> [f64; 23] {
        let (n, s) = (self.nz.coefficients(), self.stick.coefficients());
        let mut out = [0.0; 23];
        out[..11].copy_from_slice(&n);
        out[11..22].copy_from_slice(&s);
        out[22] = if self.active { 1.0 } else { 0.0 };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn build(fc: f64, dt: f64) -> Butter4 {
        Butter4::new(fc, dt)
    }

    /// `|H(e^{j 2 pi f dt})|` of the built filter.
    fn gain(f: &Butter4, freq_hz: f64, dt: f64) -> f64 {
        let w = 2.0 * core::f64::consts::PI * freq_hz * dt;
        let mut g = 1.0;
        for s in &f.sections {
            // z^-1 = e^{-jw}
            let (c1, s1, c2, s2) = (
                libm::cos(w),
                -libm::sin(w),
                libm::cos(2.0 * w),
                -libm::sin(2.0 * w),
            );
            let (nr, ni) = (
                s.b[0] + s.b[1] * c1 + s.b[2] * c2,
                s.b[1] * s1 + s.b[2] * s2,
            );
            let (dr, di) = (1.0 + s.a[0] * c1 + s.a[1] * c2, s.a[0] * s1 + s.a[1] * s2);
            g *= libm::sqrt((nr * nr + ni * ni) / (dr * dr + di * di));
        }
        g
    }

    #[test]
    fn magnitude_is_the_prewarped_butterworth_closed_form() {
        // |H(f)| = 1 / sqrt(1 + (tan(pi f dt) / tan(pi fc dt))^8): the bilinear transform maps
        // the analog Butterworth onto the pre-warped frequency axis exactly.
        for (fc, dt) in [(5.0, 0.01), (5.0, 0.02), (2.0, 0.001), (20.0, 0.005)] {
            let f = build(fc, dt);
            for freq in [0.1, 1.0, fc, 8.0, 10.0, 15.0, 0.45 / dt] {
                let r = libm::tan(core::f64::consts::PI * freq * dt)
                    / libm::tan(core::f64::consts::PI * fc * dt);
                let exact = 1.0 / libm::sqrt(1.0 + libm::pow(r, 8.0));
                let g = gain(&f, freq, dt);
                // At small fc dt the poles sit near z = 1 and the response's denominator
                // loses digits to cancellation: 1e-10 absolute, 1e-8 relative.
                assert!(
                    (g - exact).abs() <= 1e-10 + 1e-8 * exact,
                    "fc {fc} dt {dt} f {freq}: {g} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn settles_with_unit_gain_and_starts_settled() {
        let f = build(5.0, 0.01);
        let mut s = f.steady(2.5);
        for _ in 0..1000 {
            let y = f.step(&mut s, 2.5);
            assert!((y - 2.5).abs() < 1e-12, "{y}");
        }
    }

    #[test]
    fn a_ramp_lags_by_the_stated_group_delay() {
        // A ramp of slope r settles to r (t - lag): the group delay at DC.
        for (fc, dt) in [(5.0, 0.01), (5.0, 0.02), (3.0, 0.001)] {
            let f = build(fc, dt);
            let mut s = f.steady(0.0);
            let r = 0.7;
            let n = (10.0 / dt) as usize;
            let mut y = 0.0;
            for k in 0..n {
                y = f.step(&mut s, r * k as f64 * dt);
            }
            let t_last = (n - 1) as f64 * dt;
            let lag = t_last - y / r;
            assert!(
                (lag - f.lag_s(dt)).abs() < 1e-9,
                "fc {fc} dt {dt}: {lag} vs {}",
                f.lag_s(dt)
            );
        }
        // The analog value at a high sample rate: 2.613 / (2 pi 5) = 83.2 ms.
        assert!((build(5.0, 1e-4).lag_s(1e-4) - 0.083_18).abs() < 1e-4);
    }

    #[test]
    fn cutoff_is_lowered_to_forty_percent_of_the_rate_and_inf_is_the_identity() {
        let f = build(50.0, 0.01);
        assert_eq!(f.cutoff_hz(), 40.0);
        let id = build(f64::INFINITY, 0.01);
        let mut s = id.steady(0.0);
        for u in [1.0, -3.0, 7.5] {
            assert_eq!(id.step(&mut s, u), u);
        }
        assert_eq!(id.lag_s(0.01), 0.0);
    }

    #[test]
    fn auto_conditions_only_the_new_filters() {
        let c = ConditioningConfig::default();
        for (k, on) in [
            (FilterKind::RocketMan, false),
            (FilterKind::Coham, false),
            (FilterKind::CohamSmooth, true),
            (FilterKind::Predictive, true),
        ] {
            let b = Conditioning::try_build(&c, k, 0.01).unwrap();
            assert_eq!(b.is_active(), on, "{k:?}");
        }
        let mut st = Conditioning::try_build(&c, FilterKind::Coham, 0.01)
            .unwrap()
            .steady(1.0, 0.0);
        let paper = Conditioning::try_build(&c, FilterKind::Coham, 0.01).unwrap();
        assert_eq!(
            paper.step(&mut st, 3.3, 7.0),
            (3.3, 7.0),
            "paper mode: untouched"
        );
    }

    #[test]
    fn refuses_cutoffs_outside_the_range_naming_the_field() {
        for (hz, err) in [
            (0.49, ConfigError::OutOfRange("conditioning.nz_cutoff_hz")),
            (-1.0, ConfigError::OutOfRange("conditioning.nz_cutoff_hz")),
            (
                f64::NEG_INFINITY,
                ConfigError::OutOfRange("conditioning.nz_cutoff_hz"),
            ),
            (
                f64::NAN,
                ConfigError::NonFinite("conditioning.nz_cutoff_hz"),
            ),
        ] {
            let c = ConditioningConfig {
                nz_cutoff_hz: hz,
                ..ConditioningConfig::default()
            };
            assert_eq!(
                Conditioning::try_build(&c, FilterKind::Predictive, 0.01).unwrap_err(),
                err
            );
        }
        for hz in [CUTOFF_MIN_HZ, 200.0, 1e300, f64::INFINITY] {
            let c = ConditioningConfig {
                stick_cutoff_hz: hz,
                ..ConditioningConfig::default()
            };
            assert!(Conditioning::try_build(&c, FilterKind::Predictive, 1e-5).is_ok());
            assert!(Conditioning::try_build(&c, FilterKind::Predictive, 1.0).is_ok());
        }
    }
}
