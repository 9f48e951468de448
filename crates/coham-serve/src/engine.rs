//! What the server does with packets, without sockets or clocks (so it can be tested on its
//! own): the gate that admits an input sample (framing, checksum, sequence) and counts what it
//! drops, and the stepper that runs the core once per cycle, feeding it a fault when the
//! watchdog has fired. Nothing here allocates.

use std::sync::atomic::{AtomicU64, Ordering};

use coham_core::{Cue, CueInput, CueOutput, CueState};

use crate::wire::{self, InputPacket, Malformed, OutputPacket, FLAG_WATCHDOG};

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
        }
    }
}

impl core::fmt::Display for Snapshot {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "cycles {} | input valid {} malformed {} duplicate {} out-of-order {} resyncs {} | watchdog cycles {} | overruns {} | record rows dropped {}",
            self.cycles, self.valid, self.malformed, self.duplicate, self.out_of_order,
            self.resyncs, self.watchdog_cycles, self.overruns, self.record_dropped
        )
    }
}

/// Consecutive valid packets older than the last admitted one after which the gate takes the
/// host to have restarted its counter, and follows it (counted in `resyncs`).
pub const RESYNC_AFTER: u32 = 8;

/// Admits input samples: valid framing and a `seq` newer than the last admitted one. A host
/// that restarts (its counter back at 1) sends only "old" packets: after [`RESYNC_AFTER`] of
/// them in a row the gate follows the new counter.
#[derive(Debug, Default)]
pub struct Gate {
    last_seq: Option<u32>,
    old_in_a_row: u32,
}

impl Gate {
    /// The sample in `bytes` if it is to be used, counting every drop in `counters`.
    pub fn admit(&mut self, bytes: &[u8], counters: &Counters) -> Option<InputPacket> {
        let p = match wire::parse_input(bytes) {
            Ok(p) => p,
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
        if let Some(last) = self.last_seq {
            if p.seq == last {
                counters.duplicate.fetch_add(1, Ordering::Relaxed);
                return None;
            }
            if !wire::is_newer(p.seq, last) {
                self.old_in_a_row += 1;
                if self.old_in_a_row < RESYNC_AFTER {
                    counters.out_of_order.fetch_add(1, Ordering::Relaxed);
                    return None;
                }
                counters.resyncs.fetch_add(1, Ordering::Relaxed);
            }
        }
        self.old_in_a_row = 0;
        self.last_seq = Some(p.seq);
        counters.valid.fetch_add(1, Ordering::Relaxed);
        Some(p)
    }
}

/// The input of one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CycleInput {
    /// A valid sample (new, or the newest held).
    Sample(InputPacket),
    /// No valid input for the watchdog time: the core gets a fault (non-finite input), which it
    /// holds for `fault_hold_s` and then ramps to the safe state, flagged.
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

/// Runs the core once per cycle. The state is trimmed on the first sample, as `coham cue`
/// trims on a log's first row, so a log streamed in lockstep gives `coham cue`'s commands.
pub struct Stepper {
    cue: Cue,
    state: Option<CueState>,
    seq: u32,
}

impl Stepper {
    /// A stepper for a built cueing.
    pub fn new(cue: Cue) -> Self {
        Stepper {
            cue,
            state: None,
            seq: 0,
        }
    }

    /// Has a first valid sample arrived (before it there is nothing to command)?
    pub fn started(&self) -> bool {
        self.state.is_some()
    }

    /// Step the core once. Before the first sample a watchdog cycle is not stepped (`None`).
    pub fn step(&mut self, input: CycleInput, t_s: f64, counters: &Counters) -> Option<Cycle> {
        let (nz_g, stick_pitch_lbf, in_seq, watchdog) = match input {
            CycleInput::Sample(p) => (p.nz_g, p.stick_pitch_lbf, p.seq, false),
            CycleInput::Watchdog { last_seq } => (f64::NAN, f64::NAN, last_seq, true),
        };
        let cue_input = CueInput {
            nz_g,
            stick_pitch_lbf,
        };
        if self.state.is_none() {
            if watchdog {
                return None;
            }
            self.state = Some(CueState::trimmed(&self.cue, cue_input));
        }
        let st = self.state.as_mut().expect("trimmed above");
        let o = self.cue.step(st, cue_input);
        counters.cycles.fetch_add(1, Ordering::Relaxed);
        if watchdog {
            counters.watchdog_cycles.fetch_add(1, Ordering::Relaxed);
        }
        let packet = OutputPacket {
            seq: self.seq,
            in_seq,
            status_flags: o.flags | if watchdog { FLAG_WATCHDOG } else { 0 },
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
        Some(Cycle {
            output: o,
            packet,
            nz_g,
            stick_pitch_lbf,
        })
    }
}
