//! The server: sockets, the two clocks, the time check, the watchdog, the recorder, the reports.
//!
//! - `Clock::Input` (lockstep): one core step per new valid input sample, `dt = 1 / rate`;
//!   one output packet per sample. Each sample's `t_s` must advance by `dt` per sample (the
//!   host's `seq` difference counts lost samples) within `time_tolerance`: a step that does not
//!   (another rate, a jump, a clock that went back) is a time fault, handled as a bad input:
//!   the last good input is held for `fault_hold_s`, then the platform ramps to the safe state,
//!   stepped by the server's own clock while the host's cannot be trusted ([`Pacer`]); once the
//!   stamps have advanced correctly for a second, cueing resumes through the resume ramp. With
//!   `--rate-hz auto` the server learns `dt` from the first steady stamps and holds the start
//!   state until then. A log streamed at the right rate gives `coham cue`'s commands exactly.
//! - `Clock::Internal`: a dedicated thread steps the core at `rate` on absolute deadlines
//!   (`start + k / rate`; a cycle more than a period late skips the missed deadlines and counts
//!   an overrun), each cycle on the newest valid sample (zero-order hold). When no valid sample
//!   has arrived for `watchdog`, the cycle is a fault: the last input is held for
//!   `fault_hold_s`, then the platform ramps to the safe state (1.4 G baseline, true alignment)
//!   with the stop ramp, flagged (`input_fault`, `safe_ramp`, `FLAG_WATCHDOG`); valid input
//!   resumes cueing through the resume ramp.
//!
//! Either clock: a soft stop (the input's stop flag, a control packet, SIGUSR1 in `main`) ramps
//! to the safe state and holds it; its release ramps back into cueing ([`crate::supervisor`]).
//! The core starts from the drive's state ([`StartState`], configured or reported by the host
//! in a control packet before the first sample), never from a trim of a far first sample.
//!
//! Per packet nothing is allocated: fixed buffers, a preallocated bounded queue to the
//! recorder (a full queue drops the row and counts it: the cycle never waits for the disk).

use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use coham_core::timecheck::{TimeCheck, TimeCheckState, TimeStep};
use coham_core::{Cue, CueConfig};

use crate::engine::{
    Admitted, Counters, CycleInput, Gate, Learned, Pacer, RateLearner, Snapshot, StartNote,
    StartState, Stepper,
};
use crate::latency::{Latency, LatencySummary};
use crate::record::{self, Row};
use crate::short;
use crate::supervisor::RAMP_RANGE_S;
use crate::wire::{self, Control, InputPacket, OutputPacket, INPUT_FLAG_STOP, OUTPUT_LEN};

/// Which clock steps the core.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// One step per new valid input sample (lockstep with the host).
    Input,
    /// The server's own monotonic clock at the rate.
    Internal,
}

/// Everything the server needs.
#[derive(Clone, Debug)]
pub struct Options {
    /// Address to receive input on.
    pub listen: SocketAddr,
    /// Address to send output to.
    pub send: SocketAddr,
    /// Which clock steps the core.
    pub clock: Clock,
    /// Cycle rate [Hz]; the core's `dt = 1 / rate_hz` (ignored with `rate_auto`).
    pub rate_hz: f64,
    /// Lockstep: learn the rate from the host's time stamps (`--rate-hz auto`).
    pub rate_auto: bool,
    /// Lockstep: the relative tolerance of a time stamp's step.
    pub time_tolerance: f64,
    /// No valid input for this long is an input fault (internal clock) [ms].
    pub watchdog_ms: f64,
    /// Ramp time of a stop, a resume and the start [s].
    pub ramp_s: f64,
    /// Where the drive is when the server starts.
    pub start: StartState,
    /// The configuration to run.
    pub config: CueConfig,
    /// The platform preset's name (for the record's provenance).
    pub platform: &'static str,
    /// Where to record every cycle (CSV in the run format), if anywhere.
    pub record: Option<PathBuf>,
    /// Record flush interval.
    pub record_flush: Duration,
    /// Counters on stderr every this often (`None`: only at exit).
    pub report_every: Option<Duration>,
    /// Try SCHED_FIFO and mlockall for the thread that steps the core (the clock thread, or
    /// the receiving thread in lockstep).
    pub realtime: bool,
    /// The command line, for the provenance record.
    pub command: String,
}

impl Options {
    /// Defaults as `coham-serve` has them, for `config` (Desdemona, COHAM unless changed),
    /// receiving on `listen` and sending to `send`.
    pub fn new(listen: SocketAddr, send: SocketAddr, config: CueConfig) -> Self {
        Options {
            listen,
            send,
            clock: Clock::Input,
            rate_hz: 100.0,
            rate_auto: false,
            time_tolerance: coham_core::timecheck::DEFAULT_TOLERANCE,
            watchdog_ms: 100.0,
            ramp_s: crate::supervisor::DEFAULT_RAMP_S,
            start: StartState::Baseline,
            config,
            platform: "desdemona",
            record: None,
            record_flush: Duration::from_millis(200),
            report_every: None,
            realtime: false,
            command: String::new(),
        }
    }
}

/// Rows the recorder queue holds before a cycle starts dropping them (10 s at 1 kHz).
const RECORD_QUEUE: usize = 10_000;

/// Where the server tells the drive, or why it cannot: port 0, "any address" and broadcast are
/// refused (a packet sent there reaches no drive, or every host), and so are an address of
/// another family than `listen` (the commands leave from the listening socket) and one the
/// system has no route to.
pub fn check_send(listen: SocketAddr, addr: SocketAddr) -> Result<(), String> {
    if listen.is_ipv4() != addr.is_ipv4() {
        return Err(format!(
            "--send {addr}: not the address family of --listen {listen} (the commands are sent \
             from the listening socket)"
        ));
    }
    let what = match addr.ip() {
        _ if addr.port() == 0 => Some("port 0 is no port to send to"),
        ip if ip.is_unspecified() => {
            Some("0.0.0.0 / :: means 'any address' (for --listen); name the drive's host")
        }
        IpAddr::V4(v4) if v4.is_broadcast() => {
            Some("a broadcast address; the commands go to one drive controller")
        }
        _ => None,
    };
    if let Some(why) = what {
        return Err(format!("--send {addr}: {why}"));
    }
    // connect() checks the route and (IPv4) refuses a subnet's broadcast address.
    let probe = UdpSocket::bind(match addr {
        SocketAddr::V4(_) => "0.0.0.0:0",
        SocketAddr::V6(_) => "[::]:0",
    })
    .map_err(|e| format!("--send {addr}: {e}"))?;
    probe
        .connect(addr)
        .map_err(|e| format!("--send {addr}: cannot send there ({e})"))
}

fn provenance(
    o: &Options,
    rate_hz: Option<f64>,
    counters: Option<Snapshot>,
    latency: Option<LatencySummary>,
) -> String {
    use serde_json::json;
    let mut platform = crate::config::to_json(&o.config)["platform"].clone();
    platform["name"] = json!(o.platform);
    let start = match o.start {
        StartState::Baseline => json!("baseline"),
        StartState::Drive {
            omega_centrifuge_rad_s,
            theta_cabin_rad,
        } => json!({
            "omega_centrifuge_rad_s": omega_centrifuge_rad_s,
            "theta_cabin_rad": theta_cabin_rad,
        }),
    };
    let mut doc = json!({
        "filter": o.config.filter.name(),
        "platform": platform,
        "config": crate::config::to_json(&o.config),
        "input": {"path": format!("udp://{}", o.listen), "sha256": null},
        "sample_rate_hz": rate_hz,
        "version": env!("CARGO_PKG_VERSION"),
        "git_revision": null,
        "command": o.command,
        "created_utc": record::utc_now_iso(),
        "serve": {
            "clock": if o.clock == Clock::Input { "input" } else { "internal" },
            "rate_hz": rate_hz,
            "rate_auto": o.rate_auto,
            "time_tolerance": o.time_tolerance,
            "watchdog_ms": o.watchdog_ms,
            "ramp_s": o.ramp_s,
            "start": start,
            "listen": o.listen.to_string(),
            "send": o.send.to_string(),
        },
    });
    if let Some(c) = counters {
        doc["serve"]["counters"] = json!({
            "cycles": c.cycles, "valid": c.valid, "malformed": c.malformed,
            "duplicate": c.duplicate, "out_of_order": c.out_of_order, "resyncs": c.resyncs,
            "control": c.control, "time_faults": c.time_faults,
            "time_fault_cycles": c.time_fault_cycles, "watchdog_cycles": c.watchdog_cycles,
            "overruns": c.overruns, "late": c.late, "send_failed": c.send_failed,
            "record_dropped": c.record_dropped,
        });
    }
    if let Some(l) = latency.filter(|l| l.n > 0) {
        doc["serve"]["latency_us"] = json!({
            "n": l.n, "p50": l.p50_us, "p99": l.p99_us, "p99.9": l.p999_us, "max": l.max_us,
        });
    }
    serde_json::to_string_pretty(&doc).unwrap_or_default()
}

fn send_row(tx: &Option<SyncSender<Row>>, row: Row, counters: &Counters) {
    if let Some(tx) = tx {
        match tx.try_send(row) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                counters.record_dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => {
                // The recorder stopped (and said why): every row now is lost.
                if counters.record_dropped.fetch_add(1, Ordering::Relaxed) == 0 {
                    eprintln!("coham-serve: the recorder has stopped; rows are no longer recorded");
                }
            }
        }
    }
}

/// Send one output packet; a failure is counted (and said once), never fatal.
pub(crate) fn send_packet(sock: &UdpSocket, p: &OutputPacket, to: SocketAddr, counters: &Counters) {
    let mut out = [0u8; OUTPUT_LEN];
    wire::encode_output(p, &mut out);
    if let Err(e) = sock.send_to(&out, to) {
        if counters.send_failed.fetch_add(1, Ordering::Relaxed) == 0 {
            eprintln!(
                "coham-serve: sending to {to} failed: {e} (each failure is counted in 'send failed')"
            );
        }
    }
}

/// Try to make the calling thread real-time: SCHED_FIFO at priority 50 and all memory locked.
/// Returns what happened, for the log (it needs CAP_SYS_NICE / CAP_IPC_LOCK or root).
pub fn make_realtime() -> String {
    // SAFETY: plain libc calls with valid arguments; failure is reported, not fatal.
    let (fifo, lock) = unsafe {
        let param = libc::sched_param { sched_priority: 50 };
        (
            libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) == 0,
            libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0,
        )
    };
    format!(
        "real-time: SCHED_FIFO {}, mlockall {}",
        if fifo {
            "on"
        } else {
            "refused (needs CAP_SYS_NICE)"
        },
        if lock {
            "on"
        } else {
            "refused (needs CAP_IPC_LOCK)"
        }
    )
}

/// Check the options a server cannot honour, naming the option; nothing is bound before.
pub fn check(o: &Options) -> Result<(), String> {
    if o.rate_auto {
        if o.clock != Clock::Input {
            return Err(
                "--rate-hz auto: only with --clock input (the internal clock needs a rate)".into(),
            );
        }
    } else if !(o.rate_hz.is_finite() && (1.0..=100_000.0).contains(&o.rate_hz)) {
        return Err(format!(
            "--rate-hz: expected 1 to 100000 Hz (or auto), got {}",
            short(o.rate_hz)
        ));
    }
    if !(o.time_tolerance.is_finite() && (1e-4..=0.2).contains(&o.time_tolerance)) {
        return Err(format!(
            "--time-tolerance-pct: expected 0.01 to 20 %, got {}",
            short(o.time_tolerance * 100.0)
        ));
    }
    if !(o.ramp_s.is_finite() && (RAMP_RANGE_S.0..=RAMP_RANGE_S.1).contains(&o.ramp_s)) {
        return Err(format!(
            "--ramp-s: expected {} to {} s, got {}",
            RAMP_RANGE_S.0,
            RAMP_RANGE_S.1,
            short(o.ramp_s)
        ));
    }
    // A watchdog shorter than two cycles fires between healthy samples; longer than a minute is
    // no watchdog (and beyond what a Duration holds for sure).
    if o.clock == Clock::Internal {
        let period_ms = 1e3 / o.rate_hz;
        if !(o.watchdog_ms.is_finite() && o.watchdog_ms >= 2.0 * period_ms && o.watchdog_ms <= 60e3)
        {
            return Err(format!(
                "--watchdog-ms: expected {} to 60000 ms (at least two cycles at {} Hz), got {}",
                short(2.0 * period_ms),
                short(o.rate_hz),
                short(o.watchdog_ms)
            ));
        }
    } else if !(o.watchdog_ms.is_finite() && o.watchdog_ms > 0.0 && o.watchdog_ms <= 60e3) {
        return Err(format!(
            "--watchdog-ms: expected above 0, at most 60000 ms, got {}",
            short(o.watchdog_ms)
        ));
    }
    o.start.check(&o.config)?;
    check_send(o.listen, o.send)
}

/// Run until `stop` is set; returns the final counters. Prints a line containing `listening`
/// on stderr once the socket is bound. See [`run_controlled`].
pub fn run(o: &Options, stop: &AtomicBool) -> Result<Snapshot, String> {
    run_controlled(o, stop, &AtomicBool::new(false))
}

/// [`run`] with the operator's stop latch `hold` (SIGUSR1 sets it, SIGUSR2 clears it; control
/// packets set and clear it too): while it is set the platform ramps to the safe state and
/// holds there.
pub fn run_controlled(
    o: &Options,
    stop: &AtomicBool,
    hold: &AtomicBool,
) -> Result<Snapshot, String> {
    check(o)?;
    // The cueing at the configured rate (with auto, one to validate the configuration and to
    // answer from while the rate is learnt: positions at rest do not depend on the rate).
    let dt_s = if o.rate_auto { 0.01 } else { 1.0 / o.rate_hz };
    let cue = Cue::try_build(&o.config, dt_s).map_err(|e| format!("config: {e}"))?;
    let sock = UdpSocket::bind(o.listen).map_err(|e| format!("--listen {}: {e}", o.listen))?;
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .map_err(|e| e.to_string())?;
    let counters = Arc::new(Counters::default());
    let initial_rate = (!o.rate_auto).then_some(o.rate_hz);
    let (tx, recorder) = match &o.record {
        Some(path) => {
            record::write_atomic(
                &record::sidecar(path),
                &provenance(o, initial_rate, None, None),
            )
            .map_err(|e| format!("--record {}: {e}", path.display()))?;
            let (tx, rx) = sync_channel::<Row>(RECORD_QUEUE);
            let (path, filter, flush) = (path.clone(), o.config.filter, o.record_flush);
            let h = thread::Builder::new()
                .name("coham-record".into())
                .spawn(move || {
                    let r = record::run(&path, filter, rx, flush);
                    if let Err(e) = &r {
                        eprintln!(
                            "coham-serve: the record {} stopped: {}; cueing goes on",
                            path.display(),
                            record::describe(e)
                        );
                    }
                    r
                })
                .map_err(|e| e.to_string())?;
            (Some(tx), Some(h))
        }
        None => (None, None),
    };
    let bound = sock.local_addr().map_err(|e| e.to_string())?;
    eprintln!(
        "coham-serve: listening on {bound}, sending to {}, clock {}, {}, filter {}, platform {}, ramp {} s",
        o.send,
        if o.clock == Clock::Input {
            "input (lockstep)"
        } else {
            "internal"
        },
        if o.rate_auto {
            "rate auto (learnt from the host's t_s)".to_string()
        } else {
            format!("{} Hz", short(o.rate_hz))
        },
        o.config.filter.name(),
        o.platform,
        short(o.ramp_s)
    );
    let start = Instant::now();
    let reporter = {
        let (counters, every) = (Arc::clone(&counters), o.report_every);
        move |last: &mut Instant| {
            if let Some(every) = every {
                if last.elapsed() >= every {
                    eprintln!("coham-serve: {}", counters.snapshot());
                    *last = Instant::now();
                }
            }
        }
    };
    let (rate_hz, latency) = match o.clock {
        Clock::Input => lockstep(o, &sock, cue, &counters, &tx, stop, hold, start, reporter)?,
        Clock::Internal => (
            Some(o.rate_hz),
            internal(o, &sock, cue, &counters, &tx, stop, hold, start, reporter)?,
        ),
    };
    drop(tx);
    if let Some(h) = recorder {
        if h.join().is_err() {
            eprintln!("coham-serve: the recorder stopped unexpectedly");
        }
    }
    let snap = counters.snapshot();
    if let Some(path) = &o.record {
        let _ = record::write_atomic(
            &record::sidecar(path),
            &provenance(o, rate_hz, Some(snap), Some(latency)),
        );
    }
    eprintln!(
        "coham-serve: stopped after {:.1} s: {snap}",
        start.elapsed().as_secs_f64()
    );
    eprintln!(
        "coham-serve: latency, {}: {latency}",
        if o.clock == Clock::Input {
            "sample in to command out"
        } else {
            "cycle deadline to command out"
        }
    );
    Ok(snap)
}

/// Say how the cueing began (once): a first sample far from the drive's start state.
fn say_start(note: Option<StartNote>, ramp_s: f64) {
    let Some(n) = note else { return };
    if n.ramped {
        eprintln!(
            "coham-serve: the first sample ({} G, stick {} lbf) is far from the drive's start \
             state (arm {} deg/s, cabin {} deg; that sample's trim: arm {} deg/s, cabin {} deg): \
             starting from the drive's state and ramping in over {} s",
            short(n.first.nz_g),
            short(n.first.stick_pitch_lbf),
            short(n.start.0.to_degrees()),
            short(n.start.1.to_degrees()),
            short(n.trim.0.to_degrees()),
            short(n.trim.1.to_degrees()),
            short(ramp_s)
        );
    }
}

/// Take a control packet: the stop latch, or the drive's start state before the first sample.
fn take_control(c: Control, stepper: &mut Stepper, config: &CueConfig, hold: &AtomicBool) {
    match c {
        Control::Stop => hold.store(true, Ordering::Relaxed),
        Control::Release => hold.store(false, Ordering::Relaxed),
        Control::StartState {
            omega_centrifuge_rad_s,
            theta_cabin_rad,
        } => {
            let s = StartState::Drive {
                omega_centrifuge_rad_s,
                theta_cabin_rad,
            };
            match s.check(config) {
                Err(e) => eprintln!("coham-serve: control packet refused: {e}"),
                Ok(()) if stepper.set_start(s) => {}
                Ok(()) => eprintln!(
                    "coham-serve: control packet: a start state after the start is ignored"
                ),
            }
        }
    }
}

/// The time-fault messages, each said once.
#[derive(Default)]
struct TimeSaid {
    mismatch: bool,
    backwards: bool,
    rate_range: bool,
}

fn say_time_fault(said: &mut TimeSaid, step: TimeStep, p: &InputPacket, step_s: f64, dt_s: f64) {
    let rate = 1.0 / dt_s;
    let consequence = "handled as a bad input: the last good input is held, then the platform \
                       ramps to the safe state; cueing resumes after 1 s of correct time stamps";
    match step {
        TimeStep::Mismatch if !said.mismatch => {
            said.mismatch = true;
            let host_hz = 1.0 / step_s;
            eprintln!(
                "coham-serve: time fault at sample {}: the host's t_s advanced {} s per sample \
                 (a host at {} Hz), but this server steps {} s (--rate-hz {}); {consequence}. \
                 Fix: if the host runs at {} Hz, restart with --rate-hz {} (or --rate-hz auto), \
                 or send at {} Hz; a single jump (a paused host) needs nothing",
                p.seq,
                short(step_s),
                short(host_hz),
                short(dt_s),
                short(rate),
                short(host_hz),
                short(host_hz.round().max(1.0)),
                short(rate)
            );
        }
        TimeStep::Backwards if !said.backwards => {
            said.backwards = true;
            eprintln!(
                "coham-serve: time fault at sample {}: the host's t_s did not advance (now {} s; \
                 a host clock that restarted, or stamps out of order); {consequence}. Fix: stamp \
                 each sample with the simulation time, one sample time ({} s) apart",
                p.seq,
                short(p.t_s),
                short(dt_s)
            );
        }
        _ => {}
    }
}

#[allow(clippy::too_many_arguments)]
fn lockstep(
    o: &Options,
    sock: &UdpSocket,
    cue: Cue,
    counters: &Counters,
    tx: &Option<SyncSender<Row>>,
    stop: &AtomicBool,
    hold: &AtomicBool,
    start: Instant,
    mut report: impl FnMut(&mut Instant),
) -> Result<(Option<f64>, LatencySummary), String> {
    if o.realtime {
        eprintln!("coham-serve: {}", make_realtime()); // this thread is the lockstep's clock
    }
    let mut gate = Gate::default();
    let mut stepper = Stepper::new(cue, &o.config, o.start, o.ramp_s);
    let mut learner = o.rate_auto.then(|| RateLearner::new(o.time_tolerance));
    let mut dt_s = if o.rate_auto {
        f64::NAN
    } else {
        1.0 / o.rate_hz
    };
    let mut tc = TimeCheck::new(dt_s, o.time_tolerance);
    let mut tcs = TimeCheckState::default();
    let mut pacer = Pacer::default();
    let mut said = TimeSaid::default();
    let mut latency = Latency::default();
    let mut buf = [0u8; 2048];
    let mut n_steps: u64 = 0;
    let mut last_report = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        report(&mut last_report);
        let n = match sock.recv(&mut buf) {
            Ok(n) => n,
            Err(_) => continue, // a timeout, or an ICMP error from an earlier send
        };
        let arrived = Instant::now();
        let (p, samples) = match gate.admit(&buf[..n], counters) {
            None => continue,
            Some(Admitted::Control(c)) => {
                take_control(c, &mut stepper, &o.config, hold);
                continue;
            }
            Some(Admitted::Sample { packet, samples }) => (packet, samples),
        };
        let operator_stop = hold.load(Ordering::Relaxed);
        if let Some(l) = learner.as_mut() {
            match l.feed(p.t_s, samples) {
                Learned::Rate(dt) => {
                    let c = Cue::try_build(&o.config, dt).map_err(|e| format!("config: {e}"))?;
                    let mut s = Stepper::new(c, &o.config, stepper.start_state(), o.ramp_s);
                    s.continue_from(&stepper);
                    stepper = s;
                    dt_s = dt;
                    tc = TimeCheck::new(dt, o.time_tolerance);
                    learner = None;
                    eprintln!(
                        "coham-serve: the host's rate is {} Hz (dt {} s, from {} steady time \
                         stamps): cueing",
                        short(1.0 / dt),
                        short(dt),
                        crate::engine::LEARN_STEPS
                    );
                }
                Learned::OutOfRange(hz) => {
                    if !said.rate_range {
                        said.rate_range = true;
                        eprintln!(
                            "coham-serve: --rate-hz auto: the host's stamps say {} Hz, outside 1 \
                             to 100000 Hz; still holding the start state",
                            short(hz)
                        );
                    }
                    let stop_req = operator_stop || p.flags & INPUT_FLAG_STOP != 0;
                    send_packet(sock, &stepper.holding(p.seq, stop_req), o.send, counters);
                    continue;
                }
                Learned::Learning => {
                    let stop_req = operator_stop || p.flags & INPUT_FLAG_STOP != 0;
                    send_packet(sock, &stepper.holding(p.seq, stop_req), o.send, counters);
                    continue;
                }
            }
        }
        if samples == 0 {
            tcs.reset(); // the first sample, or a host that restarted its counter
        }
        let v = tc.check(&mut tcs, p.t_s, samples);
        if matches!(v.step, TimeStep::Backwards | TimeStep::Mismatch) {
            counters.time_faults.fetch_add(1, Ordering::Relaxed);
            say_time_fault(&mut said, v.step, &p, v.step_s, dt_s);
        }
        let due = pacer.due(start.elapsed().as_secs_f64(), v.fault, dt_s);
        let input = if v.fault {
            CycleInput::TimeFault(p)
        } else {
            CycleInput::Sample(p)
        };
        let mut answer = None;
        for _ in 0..due {
            let t_s = n_steps as f64 * dt_s;
            let Some(c) = stepper.step(input, operator_stop, t_s, counters) else {
                break;
            };
            say_start(stepper.take_start_note(), o.ramp_s);
            send_row(
                tx,
                Row {
                    t_s,
                    host_t_s: p.t_s,
                    cycle: c,
                    counters: counters.snapshot(),
                },
                counters,
            );
            n_steps += 1;
            answer = Some(c.packet);
        }
        let answer = match answer {
            Some(a) => Some(a),
            None => stepper.repeat(p.seq),
        };
        if let Some(a) = answer {
            send_packet(sock, &a, o.send, counters);
            let took = arrived.elapsed();
            latency.record(took);
            if took.as_secs_f64() > dt_s {
                counters.late.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    Ok(((dt_s.is_finite()).then(|| 1.0 / dt_s), latency.summary()))
}

#[allow(clippy::too_many_arguments)]
fn internal(
    o: &Options,
    sock: &UdpSocket,
    cue: Cue,
    counters: &Arc<Counters>,
    tx: &Option<SyncSender<Row>>,
    stop: &AtomicBool,
    hold: &AtomicBool,
    start: Instant,
    mut report: impl FnMut(&mut Instant),
) -> Result<LatencySummary, String> {
    // The newest valid sample and when it arrived, handed from the receiver to the clock; and
    // a start state reported by the host before the first sample.
    let latest: Arc<Mutex<Option<(InputPacket, Instant)>>> = Arc::new(Mutex::new(None));
    let start_state: Arc<Mutex<Option<StartState>>> = Arc::new(Mutex::new(None));
    let operator_stop = Arc::new(AtomicBool::new(hold.load(Ordering::Relaxed)));
    let period = Duration::from_secs_f64(1.0 / o.rate_hz);
    let watchdog = Duration::from_secs_f64(o.watchdog_ms / 1e3);
    let send_sock = sock.try_clone().map_err(|e| e.to_string())?;
    let clock_stop = Arc::new(AtomicBool::new(false));
    let clock = {
        let (latest, start_state, counters, tx, clock_stop, operator_stop) = (
            Arc::clone(&latest),
            Arc::clone(&start_state),
            Arc::clone(counters),
            tx.clone(),
            Arc::clone(&clock_stop),
            Arc::clone(&operator_stop),
        );
        let (send, realtime, config, first_start, ramp_s) =
            (o.send, o.realtime, o.config, o.start, o.ramp_s);
        thread::Builder::new()
            .name("coham-clock".into())
            .spawn(move || {
                if realtime {
                    eprintln!("coham-serve: {}", make_realtime());
                }
                let mut stepper = Stepper::new(cue, &config, first_start, ramp_s);
                let mut latency = Latency::default();
                let mut k: u64 = 1;
                let mut last_seq = 0u32;
                let mut newest: Option<(InputPacket, Instant)> = None;
                while !clock_stop.load(Ordering::Relaxed) {
                    let deadline = start + period.mul_f64(k as f64);
                    let now = Instant::now();
                    if deadline > now {
                        thread::sleep(deadline - now);
                    } else if now - deadline > period {
                        // Late by more than a period: skip the missed deadlines.
                        let missed = ((now - deadline).as_secs_f64() / period.as_secs_f64()) as u64;
                        counters.overruns.fetch_add(missed, Ordering::Relaxed);
                        k += missed;
                    }
                    let deadline = start + period.mul_f64(k as f64);
                    let t_s = period.as_secs_f64() * k as f64;
                    k += 1;
                    // try_lock: this (possibly real-time) thread never waits for the
                    // receiver; if it holds the slot this instant, the previous sample is used.
                    if let Ok(g) = latest.try_lock() {
                        newest = *g;
                    }
                    if !stepper.started() {
                        if let Ok(mut g) = start_state.try_lock() {
                            if let Some(s) = g.take() {
                                stepper.set_start(s);
                            }
                        }
                    }
                    let input = match newest {
                        Some((p, at)) if at.elapsed() <= watchdog => {
                            last_seq = p.seq;
                            CycleInput::Sample(p)
                        }
                        Some(_) => CycleInput::Watchdog { last_seq },
                        None => continue, // nothing to command before the first sample
                    };
                    let host_t_s = match input {
                        CycleInput::Sample(p) => p.t_s,
                        _ => f64::NAN,
                    };
                    let op = operator_stop.load(Ordering::Relaxed);
                    if let Some(c) = stepper.step(input, op, t_s, &counters) {
                        send_packet(&send_sock, &c.packet, send, &counters);
                        latency.record(deadline.elapsed());
                        say_start(stepper.take_start_note(), ramp_s);
                        send_row(
                            &tx,
                            Row {
                                t_s,
                                host_t_s,
                                cycle: c,
                                counters: counters.snapshot(),
                            },
                            &counters,
                        );
                    }
                }
                latency.summary()
            })
            .map_err(|e| e.to_string())?
    };
    let mut gate = Gate::default();
    let mut buf = [0u8; 2048];
    let mut last_report = Instant::now();
    let mut started_at: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        report(&mut last_report);
        operator_stop.store(hold.load(Ordering::Relaxed), Ordering::Relaxed);
        let n = match sock.recv(&mut buf) {
            Ok(n) => n,
            Err(_) => continue,
        };
        match gate.admit(&buf[..n], counters) {
            Some(Admitted::Sample { packet, .. }) => {
                started_at.get_or_insert_with(Instant::now);
                *latest.lock().unwrap_or_else(|p| p.into_inner()) = Some((packet, Instant::now()));
            }
            Some(Admitted::Control(c)) => match c {
                Control::Stop => hold.store(true, Ordering::Relaxed),
                Control::Release => hold.store(false, Ordering::Relaxed),
                Control::StartState {
                    omega_centrifuge_rad_s,
                    theta_cabin_rad,
                } => {
                    let s = StartState::Drive {
                        omega_centrifuge_rad_s,
                        theta_cabin_rad,
                    };
                    if let Err(e) = s.check(&o.config) {
                        eprintln!("coham-serve: control packet refused: {e}");
                    } else if started_at.is_some() {
                        eprintln!(
                            "coham-serve: control packet: a start state after the start is ignored"
                        );
                    } else {
                        *start_state.lock().unwrap_or_else(|p| p.into_inner()) = Some(s);
                    }
                }
            },
            None => {}
        }
        operator_stop.store(hold.load(Ordering::Relaxed), Ordering::Relaxed);
    }
    clock_stop.store(true, Ordering::Relaxed);
    clock
        .join()
        .map_err(|_| "the clock thread stopped unexpectedly".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unusable_send_addresses_are_refused() {
        let l: SocketAddr = "127.0.0.1:47800".parse().unwrap();
        for (send, why) in [
            ("127.0.0.1:0", "port 0"),
            ("0.0.0.0:9", "any address"),
            ("255.255.255.255:9", "broadcast"),
            ("[::1]:9", "address family"),
        ] {
            let e = check_send(l, send.parse().unwrap()).unwrap_err();
            assert!(e.contains(why) && e.starts_with("--send"), "{send}: {e}");
        }
        assert_eq!(check_send(l, "127.0.0.1:9".parse().unwrap()), Ok(()));
    }

    /// A send the system refuses is counted, said once, and does not stop the server.
    #[test]
    fn send_failures_are_counted() {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let counters = Counters::default();
        let to: SocketAddr = "[::1]:9".parse().unwrap(); // another family: every send fails
        for _ in 0..3 {
            send_packet(&sock, &OutputPacket::default(), to, &counters);
        }
        assert_eq!(counters.snapshot().send_failed, 3);
    }
}
