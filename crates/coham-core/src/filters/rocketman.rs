//! Conventional "Rocket Man" cueing (paper, "Calc True Coordination"): cabin = `theta_true`.

/// The Rocket Man cabin command [rad]: the true alignment angle itself.
#[inline]
pub fn rocket_man_rad(theta_true_rad: f64) -> f64 {
    theta_true_rad
}
