//! COHAM, exactly as the paper's section "COHAM Building Blocks" specifies it:
//!
//! 1. `G_maxunf = max(G_act, G_lead, g_floor)` (floor 1.8 G);
//! 2. `G_max = LP2(G_maxunf)` (damping 1, natural frequency 1 rad/s);
//! 3. `U_COHAM = interp(G_act; [g_low, G_max] -> [+caz, -caz])`, clamped (g_low 1.4 G, CAZ 5 deg);
//! 4. `theta_COHAM = theta_true + U_COHAM`, so `|theta_COHAM - theta_true| <= caz` always.
//!
//! The CAZ half-width is the `[caz]` table at `G_act` (5 deg at every G by default: the paper's
//! value); a G-dependent table generalises the paper's static CAZ.

use super::BuildContext;
use super::{Filter, FilterInput, FilterOutput};
use crate::error::ConfigError;
use crate::flags;
use crate::lookup;
use crate::lowpass::{Lp2, Lp2Config, Lp2State};
use crate::ranges::Range;

crate::section! {
    /// COHAM parameters (paper defaults), section `[coham]`; `coham-smooth` has the same four in
    /// `[coham_smooth]`.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct CohamConfig in ["coham", "coham_smooth"] {
        /// Floor of G_maxunf (paper: 1.8).
        g_floor_g: f64 = 1.8, number("G", Range::closed(1.0, 20.0).min_excl().and("above g_low_g"));
        /// Low end of the lookup's x-vector (paper: 1.4, the baseline).
        g_low_g: f64 = 1.4, number("G", Range::closed(1.0, 20.0).max_excl().and("below g_floor_g"));
        /// LP2 damping ratio (paper: 1).
        lp2_damping: f64 = 1.0, number("-", Range::closed(0.05, 100.0));
        /// LP2 natural frequency (paper: 1).
        lp2_natural_freq_rad_s: f64 = 1.0, number("rad/s", Range::closed(0.01, 1000.0).and("damping x frequency x dt_s <= 50"));
    }
}

/// Built COHAM coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coham {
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

impl Coham {
    /// Validate the fields of `section` (`"coham"` or `"coham_smooth"`) and discretise LP2.
    pub fn try_build_section(
        config: &CohamConfig,
        section: &'static str,
        dt_s: f64,
    ) -> Result<Self, ConfigError> {
        config.validate_in(section)?;
        let name = |field| CohamConfig::dotted(section, field);
        let (g_floor_g, g_low_g) = (config.g_floor_g, config.g_low_g);
        if !(g_floor_g > g_low_g) {
            return Err(ConfigError::Inconsistent(name("g_floor_g")));
        }
        let lp2 = Lp2::try_build_named(
            &Lp2Config {
                damping: config.lp2_damping,
                natural_freq_rad_s: config.lp2_natural_freq_rad_s,
            },
            dt_s,
            [name("lp2_damping"), name("lp2_natural_freq_rad_s")],
        )?;
        Ok(Coham {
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

    /// Steady LP2 state for constant `G_act` and `G_lead`.
    pub fn steady_state(&self, g_act_g: f64, g_lead_g: f64) -> CohamState {
        CohamState {
            lp2: Lp2State::steady(self.g_max_unf_g(g_act_g, g_lead_g)),
        }
    }

    /// Advance LP2 one sample: returns `(G_maxunf, G_max)`; `G_max` is the LP2 output at the
    /// start of the sample (known before `G_act`, so the lookup's reciprocal is off the critical
    /// path).
    #[inline]
    pub fn g_max_g(&self, st: &mut CohamState, input: &FilterInput) -> (f64, f64) {
        let unf = self.g_max_unf_g(input.g_act_g, input.g_lead_g);
        (unf, self.lp2.step(&mut st.lp2, unf))
    }

    /// Low end of the lookup's x-vector [G].
    pub fn g_low_g(&self) -> f64 {
        self.g_low_g
    }
}

impl Filter for Coham {
    type State = CohamState;

    type Config<'a> = &'a CohamConfig;

    fn try_build(config: &CohamConfig, cx: &BuildContext<'_>) -> Result<Self, ConfigError> {
        Self::try_build_section(config, "coham", cx.dt_s)
    }

    fn steady(&self, input: &FilterInput) -> (CohamState, f64) {
        let st = self.steady_state(input.g_act_g, input.g_lead_g);
        let u = lookup::deviation_rad(input.g_act_g, self.g_low_g, st.lp2.x[0], input.caz_rad).0;
        (st, input.theta_true_rad + u)
    }

    #[inline]
    fn step(&self, st: &mut CohamState, input: &FilterInput) -> FilterOutput {
        let (g_max_unf_g, g_max_filt_g) = self.g_max_g(st, input);
        let (u, saturated) =
            lookup::deviation_rad(input.g_act_g, self.g_low_g, g_max_filt_g, input.caz_rad);
        FilterOutput {
            theta_cmd_rad: input.theta_true_rad + u,
            g_max_unf_g,
            g_max_filt_g,
            flags: (saturated as u32) * flags::CAZ_SATURATED,
        }
    }
}
