//! The soft stop, the resume, the start and the fault ramp: what the server feeds the core.
//!
//! The core is never changed: the supervisor only chooses its *input*, blending the safe input
//! ([`CueInput::SAFE`], level flight, stick free: the 1.4 G baseline at true alignment) with the
//! source (the host's sample, or the input held at the moment a stop or a fault began):
//!
//! `input = SAFE + w(s) (source - SAFE)`, `w(s) = 3 s^2 - 2 s^3`,
//!
//! where the ramp position `s` moves from 1 (cueing) to 0 (safe) or back by `dt / ramp_s` per
//! cycle. `w` has zero slope at both ends, so the input starts and ends each ramp without a
//! kink; `s` is continuous, so a stop in the middle of a resume (or a fault in the middle of a
//! stop) turns the ramp round without a step. At `s = 1` the host's sample is passed through
//! untouched (bit for bit what `coham cue` would be given), at `s = 0` the input is exactly the
//! safe one. Every command still leaves the core through its drive followers, so whatever the
//! input does, every drive limit holds and the commanded rates change by at most one sample of
//! the acceleration limit: the ramp adds gentleness, the followers keep the guarantee.
//!
//! States (`docs/protocol.md`, "The state machine"): running (`s = 1`, following the host),
//! stopping (`s` falling), stopped (`s = 0` and the platform settled at the baseline), resuming
//! (`s` rising, following the host), fault (the watchdog or a time fault: the held input for
//! `fault_hold_s`, then the stop ramp; when the fault ends, the resume ramp).

use coham_core::{flags, Cue, CueInput, CueOutput, CueState};

use crate::wire::{FLAG_RESUMING, FLAG_STOPPED, FLAG_STOPPING, FLAG_STOP_REQUEST};

/// Default ramp time of a stop, a resume and the start [s]: see `docs/protocol.md` for the
/// measurements it is chosen from.
pub const DEFAULT_RAMP_S: f64 = 3.0;
/// Accepted ramp times [s] (rig builders ask for 1-5 s).
pub const RAMP_RANGE_S: (f64, f64) = (1.0, 5.0);

/// How close to rest at the baseline the platform must be for "stopped": the arm rate within
/// 1e-3 rad/s (0.06 deg/s) of the baseline's, the arm's acceleration, the cabin's rate and
/// acceleration within 1e-3 (rad/s^2, rad/s, rad/s^2). A drive resolves less than that. The
/// cabin's angle is not compared: `predictive` comes to rest anywhere inside its CAZ tube (0.15
/// deg from its trimmed baseline after a stop from 7 G on Desdemona), every filter within it.
pub const SETTLED: f64 = 1e-3;

/// Is the platform at rest with the arm at `omega_rad_s` (see [`SETTLED`])?
pub fn at_rest(out: &CueOutput, omega_rad_s: f64) -> bool {
    (out.omega_centrifuge_rad_s - omega_rad_s).abs() <= SETTLED
        && out.omega_dot_centrifuge_rad_s2.abs() <= SETTLED
        && out.cabin_rate_rad_s.abs() <= SETTLED
        && out.cabin_acc_rad_s2.abs() <= SETTLED
}

/// The smooth ramp weight: 0 at 0, 1 at 1, zero slope at both.
#[inline]
pub fn weight(s: f64) -> f64 {
    s * s * (3.0 - 2.0 * s)
}

/// `SAFE + w(s) (source - SAFE)`; exactly `source` at `s >= 1` and exactly `SAFE` at `s <= 0`.
#[inline]
pub fn blend(source: CueInput, s: f64) -> CueInput {
    if s >= 1.0 {
        source
    } else if s <= 0.0 {
        CueInput::SAFE
    } else {
        let w = weight(s);
        let safe = CueInput::SAFE;
        CueInput {
            nz_g: safe.nz_g + w * (source.nz_g - safe.nz_g),
            stick_pitch_lbf: safe.stick_pitch_lbf
                + w * (source.stick_pitch_lbf - safe.stick_pitch_lbf),
        }
    }
}

/// The state machine's states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Following the host (`s = 1`).
    Running,
    /// Ramping to the safe state.
    Stopping,
    /// At the safe state, settled.
    Stopped,
    /// Ramping back into cueing.
    Resuming,
    /// The watchdog or a time fault (holding, then ramping to the safe state).
    Fault,
}

/// The supervisor's state and coefficients.
#[derive(Clone, Copy, Debug)]
pub struct Supervisor {
    ds: f64,
    hold_cycles: u32,
    s: f64,
    anchor: CueInput,
    hold_left: u32,
    in_fault: bool,
    rising: bool,
    baseline_omega_rad_s: f64,
}

/// The supervisor's decision for one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// What the core is given.
    pub input: CueInput,
    /// Status bits so far (the server's and `input_fault` / `safe_ramp` for a server fault);
    /// [`Supervisor::finish`] completes them from the core's output.
    pub flags: u32,
}

impl Supervisor {
    /// A supervisor for a cueing at `dt_s` with ramps of `ramp_s` and a fault hold of
    /// `fault_hold_s` (the core's `input_limits.fault_hold_s`), at ramp position `s` (1:
    /// running, 0: at the safe state), holding `anchor` for a stop or a fault.
    pub fn new(cue: &Cue, ramp_s: f64, fault_hold_s: f64, s: f64, anchor: CueInput) -> Self {
        let dt_s = cue.dt_s();
        let base = CueState::baseline(cue);
        Supervisor {
            ds: dt_s / ramp_s,
            hold_cycles: libm_ceil(fault_hold_s / dt_s),
            s: s.clamp(0.0, 1.0),
            anchor: if cue.is_valid(&anchor) {
                anchor
            } else {
                CueInput::SAFE
            },
            hold_left: 0,
            in_fault: false,
            rising: false,
            baseline_omega_rad_s: base.yaw.x,
        }
    }

    /// The ramp position (1: cueing, 0: safe).
    pub fn s(&self) -> f64 {
        self.s
    }

    /// The input for one cycle: `live` is the host's sample (None when it is not to be used:
    /// the watchdog fired or its time is wrong), `stop` whether a soft stop is requested,
    /// `fault` the server's fault bits (0: none).
    pub fn decide(
        &mut self,
        cue: &Cue,
        live: Option<CueInput>,
        stop: bool,
        fault: u32,
    ) -> Decision {
        let mut fl = if stop { FLAG_STOP_REQUEST } else { 0 };
        let source;
        match (fault, live) {
            (0, Some(l)) if !stop => {
                self.in_fault = false;
                if cue.is_valid(&l) {
                    self.anchor = l; // what a stop or a fault holds from here
                }
                source = l;
                self.s = (self.s + self.ds).min(1.0);
                self.rising = true;
                if self.s < 1.0 {
                    fl |= FLAG_RESUMING;
                }
            }
            (0, _) => {
                // A stop (or, defensively, no sample without a fault: hold and stop too).
                self.in_fault = false;
                source = self.anchor;
                self.s = (self.s - self.ds).max(0.0);
                self.rising = false;
                fl |= FLAG_STOPPING;
            }
            (f, _) => {
                fl |= f | flags::INPUT_FAULT;
                if !self.in_fault {
                    self.in_fault = true;
                    self.hold_left = self.hold_cycles;
                }
                source = self.anchor;
                self.rising = false;
                if self.hold_left > 0 {
                    self.hold_left -= 1;
                } else {
                    fl |= flags::SAFE_RAMP | FLAG_STOPPING;
                    self.s = (self.s - self.ds).max(0.0);
                }
            }
        }
        Decision {
            input: blend(source, self.s),
            flags: fl,
        }
    }

    /// Complete the status bits with the core's output: `stopping` becomes `stopped` once the
    /// input is the safe one and the platform has settled at the baseline.
    pub fn finish(&self, decision_flags: u32, out: &CueOutput) -> u32 {
        if decision_flags & FLAG_STOPPING != 0
            && self.s <= 0.0
            && at_rest(out, self.baseline_omega_rad_s)
        {
            (decision_flags & !FLAG_STOPPING) | FLAG_STOPPED
        } else {
            decision_flags
        }
    }

    /// The state machine's state after a cycle with these (finished) status bits.
    pub fn phase(&self, status: u32) -> Phase {
        if status & (crate::wire::FLAG_WATCHDOG | crate::wire::FLAG_TIME_FAULT) != 0 {
            Phase::Fault
        } else if status & FLAG_STOPPED != 0 {
            Phase::Stopped
        } else if status & FLAG_STOPPING != 0 {
            Phase::Stopping
        } else if status & FLAG_RESUMING != 0 || (self.rising && self.s < 1.0) {
            Phase::Resuming
        } else {
            Phase::Running
        }
    }
}

fn libm_ceil(x: f64) -> u32 {
    if x.is_finite() && x > 0.0 {
        x.ceil().min(f64::from(u32::MAX)) as u32
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coham_core::{CueConfig, FilterKind};

    #[test]
    fn the_blend_is_exact_at_its_ends_and_smooth_between() {
        let src = CueInput {
            nz_g: 8.7,
            stick_pitch_lbf: -3.3,
        };
        assert_eq!(blend(src, 1.0), src, "bit for bit the host's sample");
        assert_eq!(blend(src, 0.0), CueInput::SAFE);
        assert_eq!(weight(0.5), 0.5);
        // Zero slope at both ends: the first and last steps of a 300-cycle ramp move the
        // input by about 3/300^2 of the way (a linear ramp would move 1/300).
        let ds = 1.0 / 300.0;
        assert!(weight(ds) < 4.0 * ds * ds && 1.0 - weight(1.0 - ds) < 4.0 * ds * ds);
    }

    #[test]
    fn stop_resume_and_fault_move_s_continuously() {
        let cfg = CueConfig::preset("desdemona", FilterKind::Coham).unwrap();
        let cue = Cue::try_build(&cfg, 0.01).unwrap();
        let live = CueInput {
            nz_g: 5.0,
            stick_pitch_lbf: 10.0,
        };
        let mut sup = Supervisor::new(&cue, 1.0, 0.5, 1.0, live);
        let d = sup.decide(&cue, Some(live), false, 0);
        assert_eq!((d.input, d.flags), (live, 0), "running: untouched");
        // Stop: 100 cycles of 1/100 to the safe input.
        let mut last = live.nz_g;
        for k in 0..100 {
            let d = sup.decide(&cue, Some(live), true, 0);
            assert!(d.input.nz_g <= last, "cycle {k}: monotone");
            last = d.input.nz_g;
            assert_eq!(d.flags, FLAG_STOP_REQUEST | FLAG_STOPPING);
        }
        assert_eq!(sup.s(), 0.0);
        assert_eq!(last, 1.0);
        // Release halfway through a resume, then stop again: s turns without a jump.
        for _ in 0..50 {
            sup.decide(&cue, Some(live), false, 0);
        }
        assert!((sup.s() - 0.5).abs() < 1e-9);
        let before = blend(live, sup.s()).nz_g;
        let d = sup.decide(&cue, Some(live), true, 0);
        // At most one cycle at the ramp's steepest slope (w' = 1.5 at s = 0.5) over 4 G.
        assert!(
            (d.input.nz_g - before).abs() <= 1.5 * 0.01 * 4.0 + 1e-12,
            "no jump on turning"
        );
        // A fault: the input held for the hold (50 cycles), then the ramp with safe_ramp.
        let mut sup = Supervisor::new(&cue, 1.0, 0.5, 1.0, live);
        for k in 0..50 {
            let d = sup.decide(&cue, None, false, crate::wire::FLAG_WATCHDOG);
            assert_eq!(d.input, live, "cycle {k}: held");
            assert_eq!(d.flags & flags::SAFE_RAMP, 0);
        }
        let d = sup.decide(&cue, None, false, crate::wire::FLAG_WATCHDOG);
        assert!(d.input.nz_g < live.nz_g && d.flags & flags::SAFE_RAMP != 0);
        assert_eq!(sup.phase(d.flags), Phase::Fault);
    }
}
