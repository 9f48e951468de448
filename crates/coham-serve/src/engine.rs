//! What the server does with packets, without sockets or clocks (so it can be tested on its
//! own): the gate that admits an input sample (framing, checksum, sequence) or a control
//! packet and counts what it drops, and the stepper that starts the core from the drive's state
//! and runs it once per cycle on the input the [`crate::supervisor`] chooses (the host's sample,
//! a stop, a fault). Nothing here allocates per packet.

use std::sync::atomic::{AtomicU64, Ordering};

use coham_core::kinematics as kin;
use coham_core::limiter::LimiterState;
use coham_core::{Cue, CueConfig, CueInput, CueOutput, CueState, RAD_PER_DEG};

use crate::supervisor::Supervisor;
use crate::wire::{
    self, Control, Datagram, InputPacket, Malformed, OutputPacket, FLAG_RATE_LEARNING, FLAG_REPEAT,
    FLAG_STOPPED, FLAG_STOP_REQUEST, FLAG_TIME_FAULT, FLAG_WATCHDOG, INPUT_FLAG_STOP,
};

/// Packet counters, shared between the receiving thread and the reporting one.
#[derive(Debug, Default)]
pub struct Counters {
    /// Valid new input samples admitted.
    pub valid: AtomicU64,
    /// Dropped: wrong size, magic, version, kind or checksum.
    pub malformed: AtomicU64,
    /// Dropped: the same `seq` as the last admitted sample.
    pub duplicate: AtomicU64,
    /// Dropped: a `seq` older than the last admitted sample.
    pub out_of_order: AtomicU64,
    /// The host restarted its counter: the gate followed it (see [`RESYNC_AFTER`]).
    pub resyncs: AtomicU64,
    /// Output cycles run (packets sent).
    pub cycles: AtomicU64,
    /// Cycles in which the watchdog fed the core a fault.
    pub watchdog_cycles: AtomicU64,
    /// Internal clock: deadlines skipped because a cycle started more than one period late.
    pub overruns: AtomicU64,
    /// Record rows dropped because the recorder fell behind (the cycle never waits for it).
    pub record_dropped: AtomicU64,
    /// Lockstep: samples whose time stamp did not advance by the sample time (each one).
    pub time_faults: AtomicU64,
    /// Cycles run during a time fault.
    pub time_fault_cycles: AtomicU64,
    /// Control packets taken (stop, release, start state).
    pub control: AtomicU64,
    /// Output packets the operating system refused to send.
    pub send_failed: AtomicU64,
    /// Lockstep: answers sent later than one sample time after their sample arrived.
    pub late: AtomicU64,
}

/// A plain copy of the counters at one moment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Snapshot {
    /// See [`Counters::valid`].
    pub valid: u64,
    /// See [`Counters::malformed`].
    pub malformed: u64,
    /// See [`Counters::duplicate`].
    pub duplicate: u64,
    /// See [`Counters::out_of_order`].
    pub out_of_order: u64,
    /// See [`Counters::resyncs`].
    pub resyncs: u64,
    /// See [`Counters::cycles`].
    pub cycles: u64,
    /// See [`Counters::watchdog_cycles`].
    pub watchdog_cycles: u64,
    /// See [`Counters::overruns`].
    pub overruns: u64,
    /// See [`Counters::record_dropped`].
    pub record_dropped: u64,
    /// See [`Counters::time_faults`].
    pub time_faults: u64,
    /// See [`Counters::time_fault_cycles`].
    pub time_fault_cycles: u64,
    /// See [`Counters::control`].
    pub control: u64,
    /// See [`Counters::send_failed`].
    pub send_failed: u64,
    /// See [`Counters::late`].
    pub late: u64,
}

impl Counters {
    /// The counters now.
    pub fn snapshot(&self) -> Snapshot {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        Snapshot {
            valid: g(&self.valid),
            malformed: g(&self.malformed),
            duplicate: g(&self.duplicate),
            out_of_order: g(&self.out_of_order),
            resyncs: g(&self.resyncs),
            cycles: g(&self.cycles),
            watchdog_cycles: g(&self.watchdog_cycles),
            overruns: g(&self.overruns),
            record_dropped: g(&self.record_dropped),
            time_faults: g(&self.time_faults),
            time_fault_cycles: g(&self.time_fault_cycles),
            control: g(&self.control),
            send_failed: g(&self.send_failed),
            late: g(&self.late),
        }
    }
}

impl core::fmt::Display for Snapshot {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "cycles {} | input valid {} malformed {} duplicate {} out-of-order {} resyncs {} control {} | time faults {} (cycles {}) | watchdog cycles {} | overruns {} late {} | send failed {} | record rows dropped {}",
            self.cycles, self.valid, self.malformed, self.duplicate, self.out_of_order,
            self.resyncs, self.control, self.time_faults, self.time_fault_cycles,
            self.watchdog_cycles, self.overruns, self.late, self.send_failed, self.record_dropped
        )
    }
}

/// Consecutive valid packets, far older than the last admitted one and each one more than the
/// one before, after which the gate takes the host to have restarted its counter, and follows it
/// (counted in `resyncs`).
pub const RESYNC_AFTER: u32 = 8;
/// Packets at most this far behind the last admitted one are late (reordered) packets, never
/// the start of a restart: a burst reordered within this window cannot resync the gate.
pub const REORDER_WINDOW: u32 = 64;

/// Admits input samples (valid framing and a `seq` newer than the last admitted one) and
/// control packets. A host that restarts (its counter back at 1) sends only "old" packets:
/// after [`RESYNC_AFTER`] of them that are consecutive (each one more than the one before) and
/// all more than [`REORDER_WINDOW`] behind, the gate follows the new counter. A reordered
/// burst is neither far behind nor consecutive, so it is dropped packet by packet instead.
/// (A host that restarts within its first [`REORDER_WINDOW`] packets loses at most that many
/// before its counter passes the old one.)
#[derive(Debug, Default)]
pub struct Gate {
    last_seq: Option<u32>,
    /// The run of far-behind consecutive packets: its last `seq` and its length.
    run: Option<(u32, u32)>,
}

/// What the gate lets through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Admitted {
    /// A new input sample, `samples` after the last admitted one (0: the first, or the first
    /// after a resync: no reference for the time check).
    Sample {
        /// The sample.
        packet: InputPacket,
        /// Samples since the last admitted one (the host's `seq` difference).
        samples: u32,
    },
    /// A control packet.
    Control(Control),
}

impl Gate {
    /// What in `bytes` is to be used, counting every drop in `counters`.
    pub fn admit(&mut self, bytes: &[u8], counters: &Counters) -> Option<Admitted> {
        let p = match wire::parse_datagram(bytes) {
            Ok(Datagram::Input(p)) => p,
            Ok(Datagram::Control(c)) => {
                counters.control.fetch_add(1, Ordering::Relaxed);
                return Some(Admitted::Control(c));
            }
            Err(
                Malformed::Size
                | Malformed::Magic
                | Malformed::Version
                | Malformed::Kind
                | Malformed::Crc,
            ) => {
                counters.malformed.fetch_add(1, Ordering::Relaxed);
                return None;
            }
        };
        let mut samples = 0;
        if let Some(last) = self.last_seq {
            if p.seq == last {
                counters.duplicate.fetch_add(1, Ordering::Relaxed);
                return None;
            }
            if wire::is_newer(p.seq, last) {
                samples = p.seq.wrapping_sub(last);
            } else {
                let far = last.wrapping_sub(p.seq) > REORDER_WINDOW;
                let len = match self.run {
                    Some((s, n)) if far && p.seq == s.wrapping_add(1) => n + 1,
                    _ => 1,
                };
                self.run = far.then_some((p.seq, len));
                if len < RESYNC_AFTER || !far {
                    counters.out_of_order.fetch_add(1, Ordering::Relaxed);
                    return None;
                }
                counters.resyncs.fetch_add(1, Ordering::Relaxed);
            }
        }
        self.run = None;
        self.last_seq = Some(p.seq);
        counters.valid.fetch_add(1, Ordering::Relaxed);
        Some(Admitted::Sample { packet: p, samples })
    }
}

/// The input of one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CycleInput {
    /// A valid sample (new, or the newest held).
    Sample(InputPacket),
    /// Lockstep: a sample whose time stamp is wrong (or a time fault not yet over): handled as
    /// a fault (the last good input held, then the ramp to the safe state).
    TimeFault(InputPacket),
    /// No valid input for the watchdog time: handled as a fault.
    Watchdog {
        /// `seq` of the last sample used.
        last_seq: u32,
    },
}

/// One cycle's result: the core's output, the packet sent, and the input used.
#[derive(Clone, Copy, Debug)]
pub struct Cycle {
    /// The core's full output.
    pub output: CueOutput,
    /// The output packet.
    pub packet: OutputPacket,
    /// The input the core was given.
    pub nz_g: f64,
    /// The stick input the core was given.
    pub stick_pitch_lbf: f64,
}

/// Where the drive is when the server starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartState {
    /// At the baseline: the arm at the safe input's G (1.4 G with the default scaling), the
    /// cabin at rest at its alignment: the core's `CueState::baseline`.
    Baseline,
    /// At rest at this arm rate and cabin angle (the filter settled at the baseline).
    Drive {
        /// Arm rate [rad/s].
        omega_centrifuge_rad_s: f64,
        /// Cabin tilt [rad].
        theta_cabin_rad: f64,
    },
}

impl StartState {
    /// The state the core starts from (before the first sample).
    pub fn state(&self, cue: &Cue) -> CueState {
        let mut st = CueState::baseline(cue);
        if let StartState::Drive {
            omega_centrifuge_rad_s: w,
            theta_cabin_rad: th,
        } = *self
        {
            st.yaw = LimiterState {
                x: w,
                v: 0.0,
                cmd_prev: w,
            };
            st.tilt = LimiterState {
                x: th,
                v: 0.0,
                cmd_prev: th,
            };
        }
        st
    }

    /// Is this a state the drive can be in (inside its ranges)? The error names the field.
    pub fn check(&self, config: &CueConfig) -> Result<(), String> {
        let StartState::Drive {
            omega_centrifuge_rad_s: w,
            theta_cabin_rad: th,
        } = *self
        else {
            return Ok(());
        };
        let p = &config.platform;
        let w_max = p.yaw_rate_max_deg_s * RAD_PER_DEG;
        if !(w.is_finite() && w >= 0.0 && w <= w_max) {
            return Err(format!(
                "start state: arm rate {} deg/s outside the drive's 0 to {} deg/s",
                crate::short(w.to_degrees()),
                crate::short(p.yaw_rate_max_deg_s)
            ));
        }
        let (lo, hi) = (p.tilt_min_deg * RAD_PER_DEG, p.tilt_max_deg * RAD_PER_DEG);
        if !(th.is_finite() && th >= lo && th <= hi) {
            return Err(format!(
                "start state: cabin angle {} deg outside the drive's {} to {} deg",
                crate::short(th.to_degrees()),
                crate::short(p.tilt_min_deg),
                crate::short(p.tilt_max_deg)
            ));
        }
        Ok(())
    }
}

/// How the cueing began, for the server to say (once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartNote {
    /// The first sample.
    pub first: CueInput,
    /// Arm rate and cabin angle of the drive's start state [rad/s, rad].
    pub start: (f64, f64),
    /// Arm rate and cabin angle the first sample is trimmed at [rad/s, rad].
    pub trim: (f64, f64),
    /// The sample was far from the start state: the server starts there and ramps in. (Near:
    /// within one sample's travel at the drive's limits, it starts trimmed on the sample, as
    /// `coham cue` trims on a log's first row.)
    pub ramped: bool,
}

/// Runs the core once per cycle, from the drive's start state, on the supervisor's input.
///
/// The start: if the first sample's trim (the equilibrium `coham cue` starts a log from) is
/// within one sample's travel at the drive's limits of the start state, the core starts trimmed
/// on it, exactly as `coham cue` does (so a log streamed in lockstep gives `cue`'s commands
/// bit for bit); otherwise it starts at the start state and ramps in with the resume ramp, and
/// [`Stepper::take_start_note`] says so.
pub struct Stepper {
    cue: Cue,
    state: Option<CueState>,
    sup: Option<Supervisor>,
    start: StartState,
    ramp_s: f64,
    fault_hold_s: f64,
    radius_m: f64,
    near_omega_rad_s: f64,
    near_theta_rad: f64,
    host_stop: bool,
    seq: u32,
    last: Option<OutputPacket>,
    note: Option<StartNote>,
}

impl Stepper {
    /// A stepper for a cueing built from `config`, starting at `start`, with ramps of `ramp_s`.
    pub fn new(cue: Cue, config: &CueConfig, start: StartState, ramp_s: f64) -> Self {
        let dt = cue.dt_s();
        let p = &config.platform;
        let r = RAD_PER_DEG;
        Stepper {
            cue,
            state: None,
            sup: None,
            start,
            ramp_s,
            fault_hold_s: config.input_limits.fault_hold_s,
            radius_m: p.arm_radius_m,
            near_omega_rad_s: (p.yaw_acc_max_deg_s2 * r * dt)
                .min(0.5 * p.yaw_jerk_max_deg_s3 * r * dt * dt),
            near_theta_rad: (p.tilt_rate_max_deg_s * r * dt)
                .min(0.5 * p.tilt_acc_max_deg_s2 * r * dt * dt),
            host_stop: false,
            seq: 0,
            last: None,
            note: None,
        }
    }

    /// Has a first valid sample arrived (before it there is nothing to command)?
    pub fn started(&self) -> bool {
        self.state.is_some()
    }

    /// Set the start state (a host's report of the drive); refused (false) once started.
    pub fn set_start(&mut self, start: StartState) -> bool {
        if self.started() {
            return false;
        }
        self.start = start;
        true
    }

    /// The start state (as configured, or as a host reported it).
    pub fn start_state(&self) -> StartState {
        self.start
    }

    /// How the cueing began, once (None before the start and after the first call).
    pub fn take_start_note(&mut self) -> Option<StartNote> {
        self.note.take()
    }

    /// The ramp position (1: cueing, 0: safe), once started.
    pub fn ramp_position(&self) -> Option<f64> {
        self.sup.as_ref().map(Supervisor::s)
    }

    fn begin(&mut self, first: CueInput) {
        let s0 = self.start.state(&self.cue);
        let trim = CueState::trimmed(&self.cue, first);
        let near = (trim.yaw.x - s0.yaw.x).abs() <= self.near_omega_rad_s
            && (trim.tilt.x - s0.tilt.x).abs() <= self.near_theta_rad;
        self.note = Some(StartNote {
            first,
            start: (s0.yaw.x, s0.tilt.x),
            trim: (trim.yaw.x, trim.tilt.x),
            ramped: !near,
        });
        let (state, s, anchor) = if near {
            (trim, 1.0, first)
        } else {
            (s0, 0.0, CueInput::SAFE)
        };
        self.state = Some(state);
        self.sup = Some(Supervisor::new(
            &self.cue,
            self.ramp_s,
            self.fault_hold_s,
            s,
            anchor,
        ));
    }

    /// Step the core once. `operator_stop`: a stop requested by the operator (SIGUSR1, a
    /// control packet). Before the first sample nothing is stepped (`None`).
    pub fn step(
        &mut self,
        input: CycleInput,
        operator_stop: bool,
        t_s: f64,
        counters: &Counters,
    ) -> Option<Cycle> {
        let (live, in_seq, fault) = match input {
            CycleInput::Sample(p) => {
                self.host_stop = p.flags & INPUT_FLAG_STOP != 0;
                (
                    Some(CueInput {
                        nz_g: p.nz_g,
                        stick_pitch_lbf: p.stick_pitch_lbf,
                    }),
                    p.seq,
                    0,
                )
            }
            CycleInput::TimeFault(p) => {
                self.host_stop = p.flags & INPUT_FLAG_STOP != 0;
                (None, p.seq, FLAG_TIME_FAULT)
            }
            CycleInput::Watchdog { last_seq } => (None, last_seq, FLAG_WATCHDOG),
        };
        if self.state.is_none() {
            self.begin(live?);
        }
        let (st, sup) = (self.state.as_mut()?, self.sup.as_mut()?);
        let d = sup.decide(&self.cue, live, self.host_stop || operator_stop, fault);
        let o = self.cue.step(st, d.input);
        let status = sup.finish(d.flags, &o) | o.flags;
        counters.cycles.fetch_add(1, Ordering::Relaxed);
        match fault {
            FLAG_WATCHDOG => counters.watchdog_cycles.fetch_add(1, Ordering::Relaxed),
            FLAG_TIME_FAULT => counters.time_fault_cycles.fetch_add(1, Ordering::Relaxed),
            _ => 0,
        };
        let packet = OutputPacket {
            seq: self.seq,
            in_seq,
            status_flags: status,
            t_s,
            theta_cabin_rad: o.theta_cabin_rad,
            cabin_rate_rad_s: o.cabin_rate_rad_s,
            cabin_acc_rad_s2: o.cabin_acc_rad_s2,
            omega_centrifuge_rad_s: o.omega_centrifuge_rad_s,
            omega_dot_centrifuge_rad_s2: o.omega_dot_centrifuge_rad_s2,
            mismatch_rad: o.mismatch_rad,
            g_sim_g: o.g_sim_g,
        };
        self.seq = self.seq.wrapping_add(1);
        self.last = Some(packet);
        Some(Cycle {
            output: o,
            packet,
            nz_g: d.input.nz_g,
            stick_pitch_lbf: d.input.stick_pitch_lbf,
        })
    }

    /// The last command again, as the answer to sample `in_seq` (flagged [`FLAG_REPEAT`]):
    /// lockstep during a time fault, when no cycle was due by the server's clock.
    pub fn repeat(&mut self, in_seq: u32) -> Option<OutputPacket> {
        let mut p = self.last?;
        p.seq = self.seq;
        p.in_seq = in_seq;
        p.status_flags |= FLAG_REPEAT;
        self.seq = self.seq.wrapping_add(1);
        Some(p)
    }

    /// `--rate-hz auto` before the rate is known: the start state, at rest, as the answer to
    /// `in_seq` (flagged [`FLAG_RATE_LEARNING`] and [`FLAG_STOPPED`]), from any cueing of the
    /// configuration (positions do not depend on the sample time).
    pub fn holding(&mut self, in_seq: u32, stop: bool) -> OutputPacket {
        let st = self.start.state(&self.cue);
        let a_r = kin::radial_acc_m_s2(st.yaw.x, self.radius_m);
        let theta_true = kin::theta_true_rad(a_r);
        let p = OutputPacket {
            seq: self.seq,
            in_seq,
            status_flags: FLAG_RATE_LEARNING
                | FLAG_STOPPED
                | if stop { FLAG_STOP_REQUEST } else { 0 },
            t_s: 0.0,
            theta_cabin_rad: st.tilt.x,
            cabin_rate_rad_s: 0.0,
            cabin_acc_rad_s2: 0.0,
            omega_centrifuge_rad_s: st.yaw.x,
            omega_dot_centrifuge_rad_s2: 0.0,
            mismatch_rad: st.tilt.x - theta_true,
            g_sim_g: kin::g_level_g(0.0, a_r),
        };
        self.seq = self.seq.wrapping_add(1);
        p
    }

    /// Carry the output counter over from another stepper (`--rate-hz auto` replaces the one
    /// that answered while learning).
    pub fn continue_from(&mut self, other: &Stepper) {
        self.seq = other.seq;
    }
}

/// Lockstep during a time fault: the host's time is not to be trusted, so the server steps by
/// its own clock. On each sample it runs the cycles that are due since the fault began (the
/// first faulty sample: one), at most [`MAX_CATCH_UP`]; none due: the answer repeats the last
/// command. A host slower than the server (50 Hz into 100 Hz) gets two cycles per sample, a
/// faster one a cycle every other sample, so the hold and the ramp to the safe state take
/// their time on the wall clock the drive lives on, whatever the host's rate.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pacer {
    /// Since when [s, the server's clock] and how many cycles run since.
    active: Option<(f64, u64)>,
}

/// The most cycles one sample runs during a time fault (a host that comes back after a pause
/// does not get the pause's cycles at once: the platform then moves slower than real time).
pub const MAX_CATCH_UP: u64 = 64;

impl Pacer {
    /// Cycles to run for a sample arriving at `now_s` (the server's clock [s]), a time fault
    /// active or not, at `dt_s` per cycle.
    pub fn due(&mut self, now_s: f64, fault: bool, dt_s: f64) -> u64 {
        if !fault {
            self.active = None;
            return 1;
        }
        let Some((origin, done)) = self.active.as_mut() else {
            self.active = Some((now_s, 0)); // the first faulty sample: one cycle
            return 1;
        };
        // 1e-9 of a cycle: a sample right on a cycle's edge counts it despite rounding.
        let total = ((now_s - *origin) / dt_s + 1e-9).floor().max(0.0) as u64;
        let n = total.saturating_sub(*done);
        *done = total; // past the cap the missed cycles are dropped, not owed
        n.min(MAX_CATCH_UP)
    }
}

/// Consistent steps in a row `--rate-hz auto` waits for before it takes the host's rate.
pub const LEARN_STEPS: u32 = 20;

/// `--rate-hz auto`: learns the host's sample time from its time stamps.
#[derive(Clone, Copy, Debug)]
pub struct RateLearner {
    tolerance: f64,
    /// The run: its first stamp, the samples it spans, its last stamp, its first step, steps.
    first_t_s: f64,
    samples: u64,
    last_t_s: f64,
    ref_step_s: f64,
    steps: u32,
}

/// What the learner knows after a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Learned {
    /// Not steady yet.
    Learning,
    /// The host's sample time [s] (snapped to `1 / N` Hz when within 0.1 % of it).
    Rate(f64),
    /// Steady, but outside 1 to 100 000 Hz [Hz].
    OutOfRange(f64),
}

impl RateLearner {
    /// A learner whose steps must agree within the relative `tolerance`.
    pub fn new(tolerance: f64) -> Self {
        RateLearner {
            tolerance,
            first_t_s: f64::NAN,
            samples: 0,
            last_t_s: f64::NAN,
            ref_step_s: f64::NAN,
            steps: 0,
        }
    }

    fn restart(&mut self, t_s: f64) {
        self.first_t_s = t_s;
        self.last_t_s = t_s;
        self.samples = 0;
        self.steps = 0;
    }

    /// Take the stamp of a sample `samples` after the previous one (0: no reference).
    pub fn feed(&mut self, t_s: f64, samples: u32) -> Learned {
        if !t_s.is_finite() || samples == 0 || self.last_t_s.is_nan() {
            self.restart(if t_s.is_finite() { t_s } else { f64::NAN });
            return Learned::Learning;
        }
        let step = (t_s - self.last_t_s) / f64::from(samples);
        if !(step > 0.0) {
            self.restart(t_s);
            return Learned::Learning;
        }
        if self.steps > 0 && (step - self.ref_step_s).abs() > self.tolerance * self.ref_step_s {
            // A new run from the previous stamp, with this step as its reference.
            self.first_t_s = self.last_t_s;
            self.samples = 0;
            self.steps = 0;
        }
        if self.steps == 0 {
            self.ref_step_s = step;
        }
        self.samples += u64::from(samples);
        self.steps += 1;
        self.last_t_s = t_s;
        if self.steps < LEARN_STEPS {
            return Learned::Learning;
        }
        let dt = (t_s - self.first_t_s) / self.samples as f64;
        let n = (1.0 / dt).round();
        let dt = if n >= 1.0 && (1.0 / n - dt).abs() <= 1e-3 * dt {
            1.0 / n
        } else {
            dt
        };
        if (coham_core::cue::DT_MIN_S..=coham_core::cue::DT_MAX_S).contains(&dt) {
            Learned::Rate(dt)
        } else {
            self.restart(t_s);
            Learned::OutOfRange(1.0 / dt)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pacer_steps_by_the_servers_clock() {
        let mut p = Pacer::default();
        assert_eq!(p.due(5.0, false, 0.01), 1, "no fault: one cycle per sample");
        // A 50 Hz host into 100 Hz: one cycle for the first faulty sample, then two each.
        let due: Vec<u64> = (0..5)
            .map(|k| p.due(10.0 + 0.02 * f64::from(k) + 1e-6, true, 0.01))
            .collect();
        assert_eq!(due, [1, 2, 2, 2, 2]);
        // A 200 Hz host: a cycle every other sample.
        let mut p = Pacer::default();
        let due: Vec<u64> = (0..6)
            .map(|k| p.due(1.0 + 0.005 * f64::from(k) + 1e-6, true, 0.01))
            .collect();
        assert_eq!(due.iter().sum::<u64>(), 3, "{due:?}");
        // After a 10 s pause: at most MAX_CATCH_UP, and the rest is not owed.
        assert_eq!(p.due(11.0, true, 0.01), MAX_CATCH_UP);
        assert_eq!(p.due(11.01, true, 0.01), 1);
    }

    #[test]
    fn the_learner_waits_for_a_steady_host() {
        let mut l = RateLearner::new(0.01);
        let mut got = Learned::Learning;
        let mut k = 0;
        // 5 jittery stamps, then steady 50 Hz.
        for t in [0.0, 0.013, 0.05, 0.051, 0.09] {
            assert_eq!(l.feed(t, 1), Learned::Learning);
            k += 1;
        }
        while got == Learned::Learning {
            got = l.feed(0.09 + 0.02 * f64::from(k - 4), 1);
            k += 1;
            assert!(k < 100);
        }
        assert_eq!(got, Learned::Rate(0.02), "snapped to 1/50 exactly");
        assert_eq!(k, 5 + LEARN_STEPS as i32 - 1 + 1, "20 steady steps");
        let mut l = RateLearner::new(0.01);
        l.feed(0.0, 0);
        let r = (1..=LEARN_STEPS)
            .map(|k| l.feed(2.0 * f64::from(k), 1))
            .last();
        assert_eq!(r, Some(Learned::OutOfRange(0.5)), "0.5 Hz");
    }
}
