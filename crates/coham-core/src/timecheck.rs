//! Checking a host's time stamps against the sample time a cueing was built for.
//!
//! A cueing built for `dt_s` assumes every step is `dt_s` long; a host that runs at another
//! rate (50 Hz into a cueing built for 100 Hz) gets commands at the wrong speed, and nothing in
//! the samples themselves shows it. A host that gives each sample's time stamp lets the check
//! catch it: the stamp must advance by `samples * dt_s` (one sample per step; more when the
//! host's counter says samples were lost on the way) within a relative `tolerance`.
//!
//! Defined behaviours, one per [`TimeStep`]:
//!
//! - the first stamp (or the first after [`TimeCheckState::reset`]) sets the reference;
//! - a step within the tolerance is [`TimeStep::Ok`];
//! - a stamp that does not advance (equal, earlier, or not finite) is [`TimeStep::Backwards`]:
//!   a host clock that restarted, or stamps out of order;
//! - a step longer or shorter than the tolerance allows is [`TimeStep::Mismatch`]: a host at
//!   another rate, or a jump (a paused or skipped host);
//!
//! Each non-`Ok` step starts (or prolongs) a *time fault*, which lasts until the stamps have
//! advanced correctly for `recover_steps` steps in a row (about [`RECOVER_S`]). The reference
//! follows every finite stamp, so a host whose clock restarted (or jumped) and then runs at the
//! right rate recovers after `recover_steps`. What a time fault does to the cueing is the
//! caller's: the C ABI and the Python streaming class feed the core a bad sample (held, then the
//! ramp to the safe state) and set [`crate::flags::TIME_FAULT`]; the live server holds the last
//! input and ramps to the safe state on its own clock.

/// Default relative tolerance of a step: 1 % of the expected step. Sample clocks in `f64`
/// are exact to far better than that; a host at the wrong rate is off by tens of per cent.
pub const DEFAULT_TOLERANCE: f64 = 0.01;

/// How long the stamps must advance correctly for a time fault to end [s].
pub const RECOVER_S: f64 = 1.0;

/// What one stamp did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeStep {
    /// The first stamp: the reference is set, nothing to compare.
    First,
    /// The stamp advanced by the expected step, within the tolerance.
    Ok,
    /// The stamp did not advance (equal, earlier, or not finite).
    Backwards,
    /// The stamp advanced by more or less than the expected step allows.
    Mismatch,
}

/// The check's verdict on one stamp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeVerdict {
    /// What the stamp did.
    pub step: TimeStep,
    /// Is a time fault active after this stamp?
    pub fault: bool,
    /// The host's step per sample [s] (`(t - t_prev) / samples`; NaN for the first stamp).
    pub step_s: f64,
}

/// Coefficients of the check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeCheck {
    dt_s: f64,
    tolerance: f64,
    recover_steps: u32,
}

/// State of the check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeCheckState {
    /// The last finite stamp [s] (NaN: none yet).
    pub last_t_s: f64,
    /// Correct steps in a row since the last bad one.
    pub good_in_a_row: u32,
    /// Is a time fault active?
    pub fault: bool,
}

impl Default for TimeCheckState {
    fn default() -> Self {
        TimeCheckState {
            last_t_s: f64::NAN,
            good_in_a_row: 0,
            fault: false,
        }
    }
}

impl TimeCheckState {
    /// Forget the reference (the next stamp is [`TimeStep::First`]); a fault stays until the
    /// stamps have recovered.
    pub fn reset(&mut self) {
        self.last_t_s = f64::NAN;
    }
}

impl TimeCheck {
    /// A check for steps of `dt_s` within the relative `tolerance` (both finite and above 0;
    /// out-of-range values are clamped: `tolerance` to 1e-6..0.5).
    pub fn new(dt_s: f64, tolerance: f64) -> Self {
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            1.0
        };
        let tolerance = if tolerance.is_finite() {
            tolerance.clamp(1e-6, 0.5)
        } else {
            DEFAULT_TOLERANCE
        };
        let steps = libm::ceil(RECOVER_S / dt_s);
        TimeCheck {
            dt_s,
            tolerance,
            recover_steps: if steps >= 2.0 { steps as u32 } else { 2 },
        }
    }

    /// The expected step per sample [s].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The relative tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Correct steps in a row that end a time fault.
    pub fn recover_steps(&self) -> u32 {
        self.recover_steps
    }

    /// Check the stamp `t_s` of a sample `samples` after the previous one (1 for the next
    /// sample; a host's sequence difference when samples were lost; 0 is taken as 1).
    pub fn check(&self, st: &mut TimeCheckState, t_s: f64, samples: u32) -> TimeVerdict {
        let samples = f64::from(samples.max(1));
        let (step, step_s) = if !t_s.is_finite() {
            (TimeStep::Backwards, f64::NAN)
        } else if st.last_t_s.is_nan() {
            (TimeStep::First, f64::NAN)
        } else {
            let d = t_s - st.last_t_s;
            let expected = samples * self.dt_s;
            let step = if !(d > 0.0) {
                TimeStep::Backwards
            } else if (d - expected).abs() > self.tolerance * expected {
                TimeStep::Mismatch
            } else {
                TimeStep::Ok
            };
            (step, d / samples)
        };
        if t_s.is_finite() {
            st.last_t_s = t_s;
        }
        match step {
            TimeStep::First => {}
            TimeStep::Ok => {
                st.good_in_a_row = st.good_in_a_row.saturating_add(1);
                if st.good_in_a_row >= self.recover_steps {
                    st.fault = false;
                }
            }
            TimeStep::Backwards | TimeStep::Mismatch => {
                st.good_in_a_row = 0;
                st.fault = true;
            }
        }
        TimeVerdict {
            step,
            fault: st.fault,
            step_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(check: &TimeCheck, stamps: &[f64]) -> ([TimeStep; 64], [bool; 64]) {
        let mut st = TimeCheckState::default();
        let (mut steps, mut faults) = ([TimeStep::First; 64], [false; 64]);
        for (k, &t) in stamps.iter().enumerate() {
            let v = check.check(&mut st, t, 1);
            steps[k] = v.step;
            faults[k] = v.fault;
        }
        (steps, faults)
    }

    #[test]
    fn a_host_at_the_right_rate_passes() {
        let c = TimeCheck::new(0.01, DEFAULT_TOLERANCE);
        let stamps: [f64; 50] = core::array::from_fn(|k| 12.5 + 0.01 * k as f64);
        let (steps, faults) = run(&c, &stamps);
        assert_eq!(steps[0], TimeStep::First);
        assert!(steps[1..50].iter().all(|s| *s == TimeStep::Ok));
        assert!(!faults.iter().any(|f| *f));
    }

    #[test]
    fn a_host_at_half_the_rate_is_a_fault_with_its_step() {
        let c = TimeCheck::new(0.01, DEFAULT_TOLERANCE);
        let mut st = TimeCheckState::default();
        c.check(&mut st, 0.0, 1);
        let v = c.check(&mut st, 0.02, 1);
        assert_eq!(v.step, TimeStep::Mismatch);
        assert!(v.fault);
        assert!(
            (v.step_s - 0.02).abs() < 1e-15,
            "the host's step: {}",
            v.step_s
        );
        // Two samples lost on the way (the host's counter says so): not a mismatch.
        let v = c.check(&mut st, 0.05, 3);
        assert_eq!(v.step, TimeStep::Ok);
        assert!(v.fault, "the fault lasts until the stamps have recovered");
    }

    #[test]
    fn backwards_jumps_and_a_restarted_clock() {
        let c = TimeCheck::new(0.1, DEFAULT_TOLERANCE); // recovers after 10 good steps
        assert_eq!(c.recover_steps(), 10);
        let mut stamps = [0.0; 40];
        for (k, t) in stamps.iter_mut().enumerate() {
            *t = match k {
                0..=9 => 100.0 + 0.1 * k as f64,
                10 => 100.9,                // the same stamp again
                _ => 0.1 * (k - 11) as f64, // the host's clock restarted at 0
            };
        }
        let (steps, faults) = run(&c, &stamps);
        assert_eq!(steps[10], TimeStep::Backwards, "a repeated stamp");
        assert_eq!(steps[11], TimeStep::Backwards, "the restart");
        assert!(steps[12..40].iter().all(|s| *s == TimeStep::Ok));
        assert!(
            faults[10..21].iter().all(|f| *f),
            "held through 10 good steps"
        );
        assert!(
            !faults[21],
            "recovered after 10 good steps: {:?}",
            &faults[..24]
        );
        // A jump forward, and a non-finite stamp.
        let mut st = TimeCheckState::default();
        c.check(&mut st, 5.0, 1);
        assert_eq!(c.check(&mut st, 7.0, 1).step, TimeStep::Mismatch);
        assert_eq!(c.check(&mut st, f64::NAN, 1).step, TimeStep::Backwards);
        assert_eq!(st.last_t_s, 7.0, "a NaN stamp does not move the reference");
        assert_eq!(c.check(&mut st, 7.1, 1).step, TimeStep::Ok);
    }

    #[test]
    fn tolerance_edges() {
        let c = TimeCheck::new(0.01, 0.01);
        let mut st = TimeCheckState::default();
        c.check(&mut st, 0.0, 1);
        assert_eq!(c.check(&mut st, 0.010_09, 1).step, TimeStep::Ok);
        assert_eq!(c.check(&mut st, 0.020_29, 1).step, TimeStep::Mismatch);
        // Out-of-range arguments are clamped, not trusted.
        assert_eq!(
            TimeCheck::new(0.01, f64::NAN).tolerance(),
            DEFAULT_TOLERANCE
        );
        assert_eq!(TimeCheck::new(0.01, 5.0).tolerance(), 0.5);
        assert_eq!(TimeCheck::new(2.0, 0.01).recover_steps(), 2);
    }
}
