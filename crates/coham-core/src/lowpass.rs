//! Second-order low-pass `wn^2 / (s^2 + 2 zeta wn s + wn^2)` ("LP2" in the paper; COHAM uses
//! damping 1, natural frequency 1 rad/s), discretised exactly with a zero-order hold.
//!
//! Realisation: `x = [y, dy/dt]`, `A = [[0, 1], [-wn^2, -2 zeta wn]]`, `B = [0, wn^2]`,
//! `C = [1, 0]`, `D = 0`; `Ad = expm(A dt)`, `Bd = A^-1 (Ad - I) B`. This is exactly what
//! `scipy.signal.cont2discrete((A, B, C, D), dt, method="zoh")` returns, and the step matches
//! `scipy.signal.dlsim`: `y[k] = C x[k]`, `x[k+1] = Ad x[k] + Bd u[k]`.

use crate::error::{positive, ConfigError};
use libm::{cos, cosh, exp, sin, sinh, sqrt};

/// LP2 configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lp2Config {
    /// Damping ratio `zeta` [-] (> 0).
    pub damping: f64,
    /// Natural frequency `wn` [rad/s] (> 0).
    pub natural_freq_rad_s: f64,
}

impl Default for Lp2Config {
    /// The paper's COHAM filter: damping 1, natural frequency 1 rad/s.
    fn default() -> Self {
        Lp2Config {
            damping: 1.0,
            natural_freq_rad_s: 1.0,
        }
    }
}

/// Discrete LP2 coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lp2 {
    /// `Ad`, row-major.
    pub ad: [[f64; 2]; 2],
    /// `Bd`.
    pub bd: [f64; 2],
}

/// LP2 state `[y, dy/dt]` in the filtered quantity's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lp2State {
    /// `[y, dy/dt]`.
    pub x: [f64; 2],
}

impl Lp2State {
    /// Steady state for a constant input `u` (unit DC gain): `[u, 0]`.
    pub fn steady(u: f64) -> Self {
        Lp2State { x: [u, 0.0] }
    }
}

/// `cosh(sqrt(z))` and `sinh(sqrt(z)) / sqrt(z)` for real `z` of either sign, smooth through 0.
fn cosh_sinhc(z: f64) -> (f64, f64) {
    if z.abs() < 1e-4 {
        // Taylor series; the next terms are below z^4/8! ~ 2.5e-21.
        let c = 1.0 + z / 2.0 + z * z / 24.0 + z * z * z / 720.0;
        let s = 1.0 + z / 6.0 + z * z / 120.0 + z * z * z / 5040.0;
        (c, s)
    } else if z > 0.0 {
        let q = sqrt(z);
        (cosh(q), sinh(q) / q)
    } else {
        let q = sqrt(-z);
        (cos(q), sin(q) / q)
    }
}

impl Lp2 {
    /// Discretise for sample time `dt_s` (errors name `[coham]`'s fields).
    pub fn try_build(config: &Lp2Config, dt_s: f64) -> Result<Self, ConfigError> {
        Self::try_build_named(
            config,
            dt_s,
            ["coham.lp2_damping", "coham.lp2_natural_freq_rad_s"],
        )
    }

    /// Discretise for `dt_s`; errors name `fields` (damping, natural frequency).
    pub fn try_build_named(
        config: &Lp2Config,
        dt_s: f64,
        fields: [&'static str; 2],
    ) -> Result<Self, ConfigError> {
        let [f_damping, f_freq] = fields;
        let zeta = positive(config.damping, f_damping)?;
        let wn = positive(config.natural_freq_rad_s, f_freq)?;
        let h = positive(dt_s, "dt_s")?;
        // Beyond these the discretisation's exponentials lose their meaning in f64 (cosh of
        // hundreds overflows); no low-pass of this kind needs them.
        if zeta > 100.0 {
            return Err(ConfigError::OutOfRange(f_damping));
        }
        if wn > 1.0e3 || zeta * wn * h > 50.0 {
            return Err(ConfigError::OutOfRange(f_freq));
        }
        // A = s I + M with s = trace/2 = -zeta wn, M^2 = (zeta^2 - 1) wn^2 I, so
        // expm(A h) = e^{s h} (cosh(q h) I + sinh(q h)/q M), q^2 = (zeta^2 - 1) wn^2.
        let s = -zeta * wn;
        let (c, sh) = cosh_sinhc((zeta * zeta - 1.0) * wn * wn * h * h);
        let m = [[zeta * wn, 1.0], [-wn * wn, -zeta * wn]];
        let e = exp(s * h);
        let ad = [
            [e * (c + h * sh * m[0][0]), e * h * sh * m[0][1]],
            [e * h * sh * m[1][0], e * (c + h * sh * m[1][1])],
        ];
        // Bd = A^-1 (Ad - I) B with B = [0, wn^2]; A^-1 = [[-2 zeta wn, -1], [wn^2, 0]] / wn^2.
        let (d0, d1) = (ad[0][1] * wn * wn, (ad[1][1] - 1.0) * wn * wn);
        let inv = [[-2.0 * zeta * wn / (wn * wn), -1.0 / (wn * wn)], [1.0, 0.0]];
        let bd = [
            inv[0][0] * d0 + inv[0][1] * d1,
            inv[1][0] * d0 + inv[1][1] * d1,
        ];
        Ok(Lp2 { ad, bd })
    }

    /// One sample: returns `y[k] = x[k][0]`, then advances the state with `u[k]`.
    #[inline]
    pub fn step(&self, state: &mut Lp2State, u: f64) -> f64 {
        let [y, yd] = state.x;
        state.x = [
            self.ad[0][0] * y + self.ad[0][1] * yd + self.bd[0] * u,
            self.ad[1][0] * y + self.ad[1][1] * yd + self.bd[1] * u,
        ];
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_dc_gain_and_steady_state_is_fixed_point() {
        for zeta in [0.3, 1.0, 1.0 + 1e-9, 2.5] {
            let f = Lp2::try_build(
                &Lp2Config {
                    damping: zeta,
                    natural_freq_rad_s: 2.0,
                },
                0.01,
            )
            .unwrap();
            let mut st = Lp2State::steady(1.8);
            for _ in 0..100 {
                let y = f.step(&mut st, 1.8);
                assert!((y - 1.8).abs() < 1e-12, "zeta {zeta}: {y}");
            }
        }
    }

    #[test]
    fn critically_damped_step_matches_closed_form() {
        // zeta = 1: y(t) = 1 - (1 + wn t) e^{-wn t}; the ZOH is exact for a step input.
        let f = Lp2::try_build(&Lp2Config::default(), 0.01).unwrap();
        let mut st = Lp2State::steady(0.0);
        for k in 0..1000 {
            let t = k as f64 * 0.01;
            let y = f.step(&mut st, 1.0);
            let exact = 1.0 - (1.0 + t) * exp(-t);
            assert!((y - exact).abs() < 1e-12, "t {t}: {y} vs {exact}");
        }
    }

    #[test]
    fn refuses_bad_parameters() {
        let bad = Lp2Config {
            damping: 0.0,
            natural_freq_rad_s: 1.0,
        };
        assert_eq!(
            Lp2::try_build(&bad, 0.01).unwrap_err(),
            ConfigError::NonPositive("coham.lp2_damping")
        );
        assert_eq!(
            Lp2::try_build(&Lp2Config::default(), f64::NAN).unwrap_err(),
            ConfigError::NonFinite("dt_s")
        );
    }
}
