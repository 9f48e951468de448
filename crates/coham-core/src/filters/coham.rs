//! COHAM, exactly as the paper's section "COHAM Building Blocks" specifies it:
//!
//! 1. `G_maxunf = max(G_act, G_lead, g_floor)` (floor 1.8 G);
//! 2. `G_max = LP2(G_maxunf)` (damping 1, natural frequency 1 rad/s);
//! 3. `U_COHAM = interp(G_act; [g_low, G_max] -> [+caz, -caz])`, clamped (g_low 1.4 G, CAZ 5 deg);
//! 4. `theta_COHAM = theta_true + U_COHAM`, so `|theta_COHAM - theta_true| <= caz` always.

use crate::error::{finite, positive, ConfigError};
use crate::lookup;
use crate::lowpass::{Lp2, Lp2Config, Lp2State};
use crate::RAD_PER_DEG;

/// COHAM parameters (paper defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamConfig {
    /// Half-width of the Coherent Alignment Zone [deg] (paper: 5).
    pub caz_deg: f64,
    /// Floor of `G_maxunf` [G] (paper: 1.8).
    pub g_floor_g: f64,
    /// Low end of the lookup's x-vector [G] (paper: 1.4, the baseline).
    pub g_low_g: f64,
    /// LP2 damping ratio [-] (paper: 1).
    pub lp2_damping: f64,
    /// LP2 natural frequency [rad/s] (paper: 1).
    pub lp2_natural_freq_rad_s: f64,
}

impl Default for CohamConfig {
    fn default() -> Self {
        CohamConfig {
            caz_deg: 5.0,
            g_floor_g: 1.8,
            g_low_g: 1.4,
            lp2_damping: 1.0,
            lp2_natural_freq_rad_s: 1.0,
        }
    }
}

/// Built COHAM coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coham {
    caz_rad: f64,
    g_floor_g: f64,
    g_low_g: f64,
    lp2: Lp2,
}

/// COHAM state: the LP2 on `G_maxunf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamState {
    /// LP2 state `[G_max, dG_max/dt]` [G, G/s].
    pub lp2: Lp2State,
}

/// One COHAM sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CohamOutput {
    /// Cabin command `theta_true + U_COHAM` [rad].
    pub theta_cmd_rad: f64,
    /// `max(G_act, G_lead, g_floor)` [G].
    pub g_max_unf_g: f64,
    /// `LP2(G_maxunf)` [G].
    pub g_max_filt_g: f64,
    /// Deviation from the true angle [rad], within `+-caz`.
    pub u_coham_rad: f64,
    /// The deviation sits on a CAZ bound.
    pub saturated: bool,
}

impl Coham {
    /// Validate and discretise for `dt_s`.
    pub fn try_build(config: &CohamConfig, dt_s: f64) -> Result<Self, ConfigError> {
        let caz_deg = positive(config.caz_deg, "caz_deg")?;
        if caz_deg > 45.0 {
            return Err(ConfigError::OutOfRange("caz_deg"));
        }
        let g_low_g = finite(config.g_low_g, "g_low_g")?;
        let g_floor_g = finite(config.g_floor_g, "g_floor_g")?;
        if !(g_floor_g > g_low_g) {
            return Err(ConfigError::Inconsistent("g_floor_g"));
        }
        let lp2 = Lp2::try_build(
            &Lp2Config {
                damping: config.lp2_damping,
                natural_freq_rad_s: config.lp2_natural_freq_rad_s,
            },
            dt_s,
        )?;
        Ok(Coham {
            caz_rad: caz_deg * RAD_PER_DEG,
            g_floor_g,
            g_low_g,
            lp2,
        })
    }

    /// `G_maxunf` for the given signals.
    #[inline]
    pub fn g_max_unf_g(&self, g_act_g: f64, g_lead_g: f64) -> f64 {
        let g = if g_lead_g > g_act_g {
            g_lead_g
        } else {
            g_act_g
        };
        if self.g_floor_g > g {
            self.g_floor_g
        } else {
            g
        }
    }

    /// Steady state for constant `G_act` and `G_lead`.
    pub fn steady(&self, g_act_g: f64, g_lead_g: f64) -> CohamState {
        CohamState {
            lp2: Lp2State::steady(self.g_max_unf_g(g_act_g, g_lead_g)),
        }
    }

    /// One sample.
    #[inline]
    pub fn step(
        &self,
        st: &mut CohamState,
        g_act_g: f64,
        g_lead_g: f64,
        theta_true_rad: f64,
    ) -> CohamOutput {
        let g_max_unf_g = self.g_max_unf_g(g_act_g, g_lead_g);
        let g_max_filt_g = self.lp2.step(&mut st.lp2, g_max_unf_g);
        let (u, saturated) =
            lookup::deviation_rad(g_act_g, self.g_low_g, g_max_filt_g, self.caz_rad);
        CohamOutput {
            theta_cmd_rad: theta_true_rad + u,
            g_max_unf_g,
            g_max_filt_g,
            u_coham_rad: u,
            saturated,
        }
    }
}

impl Coham {
    /// CAZ half-width [rad].
    pub fn caz_rad(&self) -> f64 {
        self.caz_rad
    }

    /// Low end of the lookup's x-vector [G].
    pub fn g_low_g(&self) -> f64 {
        self.g_low_g
    }
}
