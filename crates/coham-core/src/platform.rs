//! Centrifuge platforms: arm radius, yaw and cabin-tilt limits, tilt axis; published presets.

use crate::error::{positive, ConfigError};
use crate::limiter::{Limiter, Limits};
use crate::ranges::Range;
use crate::schema::Choice;
use crate::RAD_PER_DEG;

const INF: f64 = f64::INFINITY;

/// Which cabin axis aligns the pilot with the GIA.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum TiltAxis {
    /// "Rocket Man": the pilot faces the centre and the cabin pitches; `a_t` acts sideways.
    Pitch = 0,
    /// Conventional: the pilot faces along the rotation and the cabin rolls; `a_t` acts fore-aft.
    Roll = 1,
}

impl Choice for TiltAxis {
    const NAMES: &'static [&'static str] = &["pitch", "roll"];
    fn index(self) -> usize {
        self as usize
    }
    fn from_index(index: usize) -> Option<Self> {
        [TiltAxis::Pitch, TiltAxis::Roll].get(index).copied()
    }
}

crate::section! {
    /// A centrifuge's geometry and drive limits, in the units people write. `inf` means no
    /// limit. The defaults are Desdemona's ([`PlatformConfig::desdemona`]).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct PlatformConfig in ["platform"] {
        /// Distance from the central axis to the cabin's tilt centre (the pilot's head when
        /// head_offset_m is 0).
        arm_radius_m: f64 = 4.0, number("m", Range::closed(0.1, 100.0));
        /// Offset of the pilot's head from the cabin's tilt centre along the cabin's vertical
        /// axis (+ = above); enters only the head-frame columns (omega_head_*, f_head_*).
        head_offset_m: f64 = 0.0, number("m", Range::closed(-3.0, 3.0));
        /// Largest central yaw rate (inf: no limit).
        yaw_rate_max_deg_s: f64 = 155.0, number("deg/s", Range::at_least(1.0).inf("no limit"));
        /// Largest central yaw acceleration (inf: no limit).
        yaw_acc_max_deg_s2: f64 = 45.0, number("deg/s^2", Range::at_least(0.1).inf("no limit"));
        /// Largest central yaw jerk (inf: no limit, when the drive has none documented).
        yaw_jerk_max_deg_s3: f64 = INF, number("deg/s^3", Range::at_least(0.1).inf("no limit"));
        /// Lowest cabin tilt angle.
        tilt_min_deg: f64 = -180.0, number("deg", Range::closed(-360.0, 360.0).max_excl().and("below tilt_max_deg"));
        /// Highest cabin tilt angle.
        tilt_max_deg: f64 = 180.0, number("deg", Range::closed(-360.0, 360.0).min_excl().and("above tilt_min_deg"));
        /// Largest cabin tilt rate (inf: no limit).
        tilt_rate_max_deg_s: f64 = 90.0, number("deg/s", Range::at_least(0.1).inf("no limit"));
        /// Largest cabin tilt acceleration (inf: no limit).
        tilt_acc_max_deg_s2: f64 = 90.0, number("deg/s^2", Range::at_least(0.1).inf("no limit"));
        /// The cabin axis that aligns the pilot: pitch (Rocket Man) or roll (conventional).
        tilt_axis: TiltAxis = TiltAxis::Pitch, choice;
    }
}

impl TiltAxis {
    /// Names in id order.
    pub const NAMES: &'static [&'static str] = <TiltAxis as Choice>::NAMES;
}

impl PlatformConfig {
    /// Desdemona (TNO/AMST, Soesterberg), the paper's simulator, in Rocket Man orientation.
    ///
    /// Measured/published: arm 4 m (paper), 0-3 G sustained, yaw rate "as high as 150 deg/s",
    /// gimbal with unlimited rotation (Wentink et al. ~2005). **Assumed** (no primary source
    /// found, docs/physics.md §2): yaw rate limit 155 deg/s, yaw acceleration 45 deg/s^2, cabin tilt
    /// rate 90 deg/s and acceleration 90 deg/s^2; no yaw jerk limit; tilt range +-180 deg.
    pub const fn desdemona() -> Self {
        Self::DEFAULT
    }

    /// An ideal platform with Desdemona's 4 m arm and no drive limits: the paper's algorithms as
    /// written, unaltered by hardware (used for the reference vectors).
    pub const fn ideal() -> Self {
        PlatformConfig {
            arm_radius_m: 4.0,
            head_offset_m: 0.0,
            yaw_rate_max_deg_s: f64::INFINITY,
            yaw_acc_max_deg_s2: f64::INFINITY,
            yaw_jerk_max_deg_s3: f64::INFINITY,
            tilt_min_deg: -180.0,
            tilt_max_deg: 180.0,
            tilt_rate_max_deg_s: f64::INFINITY,
            tilt_acc_max_deg_s2: f64::INFINITY,
            tilt_axis: TiltAxis::Pitch,
        }
    }

    /// NASTAR Phoenix STS-400 (Southampton, PA). Published: 7.6 m arm, 2-axis gimbal gondola,
    /// ~6 G training maximum (docs/physics.md §2). **Derived**: yaw-rate limit 160 deg/s, just above
    /// the 158 deg/s that 6 G needs at 7.6 m. **Assumed**: yaw acceleration 30 deg/s^2, gimbal
    /// rate 60 deg/s and acceleration 60 deg/s^2.
    pub const fn nastar() -> Self {
        PlatformConfig {
            arm_radius_m: 7.6,
            head_offset_m: 0.0,
            yaw_rate_max_deg_s: 160.0,
            yaw_acc_max_deg_s2: 30.0,
            yaw_jerk_max_deg_s3: f64::INFINITY,
            tilt_min_deg: -180.0,
            tilt_max_deg: 180.0,
            tilt_rate_max_deg_s: 60.0,
            tilt_acc_max_deg_s2: 60.0,
            tilt_axis: TiltAxis::Pitch,
        }
    }

    /// DLR :envihab short-arm centrifuge (Cologne). Published: 7.4 m arm, up to 6 G.
    /// **Derived**: yaw-rate limit 165 deg/s (6 G at 7.4 m needs 160). **Assumed**: yaw
    /// acceleration 30 deg/s^2; its gondolas swing passively, modelled as a tilt rate of
    /// 60 deg/s and acceleration of 60 deg/s^2.
    pub const fn envihab() -> Self {
        PlatformConfig {
            arm_radius_m: 7.4,
            head_offset_m: 0.0,
            yaw_rate_max_deg_s: 165.0,
            yaw_acc_max_deg_s2: 30.0,
            yaw_jerk_max_deg_s3: f64::INFINITY,
            tilt_min_deg: -180.0,
            tilt_max_deg: 180.0,
            tilt_rate_max_deg_s: 60.0,
            tilt_acc_max_deg_s2: 60.0,
            tilt_axis: TiltAxis::Pitch,
        }
    }

    /// DLR long-arm human centrifuge (Cologne). Published: 5 m arm, ~10 G, onset up to
    /// 0.4 G/s. **Derived**: yaw-rate limit 255 deg/s (10 G at 5 m needs 252). **Assumed**: yaw
    /// acceleration 20 deg/s^2 (consistent with its slow onset), tilt rate 45 deg/s and
    /// acceleration 45 deg/s^2.
    pub const fn dlr_longarm() -> Self {
        PlatformConfig {
            arm_radius_m: 5.0,
            head_offset_m: 0.0,
            yaw_rate_max_deg_s: 255.0,
            yaw_acc_max_deg_s2: 20.0,
            yaw_jerk_max_deg_s3: f64::INFINITY,
            tilt_min_deg: -180.0,
            tilt_max_deg: 180.0,
            tilt_rate_max_deg_s: 45.0,
            tilt_acc_max_deg_s2: 45.0,
            tilt_axis: TiltAxis::Pitch,
        }
    }

    /// Preset by name: one of [`PlatformConfig::PRESETS`].
    pub fn preset(name: &str) -> Option<Self> {
        match Self::preset_name(name)? {
            "desdemona" => Some(Self::desdemona()),
            "nastar" => Some(Self::nastar()),
            "envihab" => Some(Self::envihab()),
            "dlr_longarm" => Some(Self::dlr_longarm()),
            "ideal" => Some(Self::ideal()),
            _ => None,
        }
    }

    /// The canonical (lower-case) name of preset `name`, matched ignoring ASCII case
    /// (`"Desdemona"`, `"NASTAR"`), if there is one.
    pub fn preset_name(name: &str) -> Option<&'static str> {
        Self::PRESETS
            .iter()
            .copied()
            .find(|p| p.eq_ignore_ascii_case(name))
    }

    /// Names accepted by [`PlatformConfig::preset`] (in any case).
    pub const PRESETS: [&'static str; 5] =
        ["desdemona", "nastar", "envihab", "dlr_longarm", "ideal"];

    /// Build the yaw-rate follower (position `Omega` [rad/s]) and the cabin-tilt follower
    /// (position `theta` [rad]) for `dt_s`.
    pub fn try_build(&self, dt_s: f64) -> Result<(Limiter, Limiter), ConfigError> {
        positive(self.arm_radius_m, "platform.arm_radius_m")?;
        Ok((self.yaw_limiter(dt_s)?, self.tilt_limiter(dt_s, 1.0)?))
    }

    /// The yaw-rate follower for `dt_s`: position `Omega` [rad/s] in `[0, yaw_rate_max]`, rate
    /// limited by the yaw acceleration, acceleration by the yaw jerk.
    pub fn yaw_limiter(&self, dt_s: f64) -> Result<Limiter, ConfigError> {
        Limiter::try_build(
            Limits {
                min: 0.0,
                max: self.yaw_rate_max_deg_s * RAD_PER_DEG,
                rate_max: self.yaw_acc_max_deg_s2 * RAD_PER_DEG,
                acc_max: self.yaw_jerk_max_deg_s3 * RAD_PER_DEG,
            },
            dt_s,
            [
                "platform.yaw_rate_min",
                "platform.yaw_rate_max_deg_s",
                "platform.yaw_acc_max_deg_s2",
                "platform.yaw_jerk_max_deg_s3",
            ],
        )
    }

    /// The cabin-tilt follower for `dt_s` (position `theta` [rad]), its acceleration limit
    /// scaled by `acc_scale` (1 for the drive itself; less for a filter that keeps a reserve).
    pub fn tilt_limiter(&self, dt_s: f64, acc_scale: f64) -> Result<Limiter, ConfigError> {
        Limiter::try_build(
            Limits {
                min: self.tilt_min_deg * RAD_PER_DEG,
                max: self.tilt_max_deg * RAD_PER_DEG,
                rate_max: self.tilt_rate_max_deg_s * RAD_PER_DEG,
                acc_max: self.tilt_acc_max_deg_s2 * RAD_PER_DEG * acc_scale,
            },
            dt_s,
            [
                "platform.tilt_min_deg",
                "platform.tilt_max_deg",
                "platform.tilt_rate_max_deg_s",
                "platform.tilt_acc_max_deg_s2",
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::omega_for_g_rad_s;
    use crate::DEG_PER_RAD;

    #[test]
    fn presets_reach_their_published_g() {
        // (preset, published maximum G): the yaw-rate limit must allow it at the arm radius.
        for (p, g) in [
            ("desdemona", 3.0),
            ("nastar", 6.0),
            ("envihab", 6.0),
            ("dlr_longarm", 10.0),
        ] {
            let c = PlatformConfig::preset(p).unwrap();
            let needed = omega_for_g_rad_s(g, c.arm_radius_m) * DEG_PER_RAD;
            assert!(
                needed <= c.yaw_rate_max_deg_s,
                "{p}: {g} G needs {needed:.1} deg/s"
            );
            assert!(c.try_build(0.01).is_ok());
        }
        assert!(PlatformConfig::preset("hexapod").is_none());
    }
}
