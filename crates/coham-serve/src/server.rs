//! The server: sockets, the two clocks, the watchdog, the recorder, the reports.
//!
//! - `Clock::Input` (lockstep): one core step per new valid input sample, `dt = 1 / rate`;
//!   one output packet per step. A log streamed this way gives `coham cue`'s commands exactly.
//! - `Clock::Internal`: a dedicated thread steps the core at `rate` on absolute deadlines
//!   (`start + k / rate`; a cycle more than a period late skips the missed deadlines and counts
//!   an overrun), each cycle on the newest valid sample (zero-order hold). When no valid sample
//!   has arrived for `watchdog`, the core is fed a fault: it holds the last valid input for its
//!   `fault_hold_s`, then ramps to the safe state (1 G, stick free) within the drive's limits,
//!   flagged (`input_fault`, `safe_ramp`, and the server's `FLAG_WATCHDOG`); valid input
//!   resumes normal cueing, again within the limits.
//!
//! Per packet nothing is allocated: fixed buffers, a preallocated bounded queue to the
//! recorder (a full queue drops the row and counts it: the cycle never waits for the disk).

use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use coham_core::{Cue, CueConfig};

use crate::engine::Counters;
use crate::engine::{CycleInput, Gate, Snapshot, Stepper};
use crate::record::{self, Row};
use crate::wire::{self, InputPacket, INPUT_LEN, OUTPUT_LEN};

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
    /// Cycle rate [Hz]; the core's `dt = 1 / rate_hz`.
    pub rate_hz: f64,
    /// No valid input for this long is an input fault (internal clock) [ms].
    pub watchdog_ms: f64,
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
    /// Try SCHED_FIFO and mlockall for the clock thread (internal clock).
    pub realtime: bool,
    /// The command line, for the provenance record.
    pub command: String,
}

/// Rows the recorder queue holds before a cycle starts dropping them (10 s at 1 kHz).
const RECORD_QUEUE: usize = 10_000;

fn provenance(o: &Options, counters: Option<Snapshot>) -> String {
    use serde_json::json;
    let mut platform = crate::config::to_json(&o.config)["platform"].clone();
    platform["name"] = json!(o.platform);
    let mut doc = json!({
        "filter": o.config.filter.name(),
        "platform": platform,
        "config": crate::config::to_json(&o.config),
        "input": {"path": format!("udp://{}", o.listen), "sha256": null},
        "sample_rate_hz": o.rate_hz,
        "version": env!("CARGO_PKG_VERSION"),
        "git_revision": null,
        "command": o.command,
        "created_utc": record::utc_now_iso(),
        "serve": {
            "clock": if o.clock == Clock::Input { "input" } else { "internal" },
            "rate_hz": o.rate_hz,
            "watchdog_ms": o.watchdog_ms,
            "listen": o.listen.to_string(),
            "send": o.send.to_string(),
        },
    });
    if let Some(c) = counters {
        doc["serve"]["counters"] = json!({
            "cycles": c.cycles, "valid": c.valid, "malformed": c.malformed,
            "duplicate": c.duplicate, "out_of_order": c.out_of_order, "resyncs": c.resyncs,
            "watchdog_cycles": c.watchdog_cycles, "overruns": c.overruns,
            "record_dropped": c.record_dropped,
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
                // The recorder stopped (it reports why when joined): every row now is lost.
                if counters.record_dropped.fetch_add(1, Ordering::Relaxed) == 0 {
                    eprintln!("coham-serve: the recorder has stopped; rows are no longer recorded");
                }
            }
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

/// Run until `stop` is set; returns the final counters. Prints a line containing `listening`
/// on stderr once the socket is bound.
pub fn run(o: &Options, stop: &AtomicBool) -> Result<Snapshot, String> {
    if !(o.rate_hz.is_finite() && o.rate_hz > 0.0) {
        return Err(format!(
            "--rate-hz: expected a rate above 0 Hz, got {}",
            o.rate_hz
        ));
    }
    if !(1.0..=100_000.0).contains(&o.rate_hz) {
        return Err(format!(
            "--rate-hz: expected 1 to 100000 Hz (dt 1e-5 to 1 s), got {}",
            o.rate_hz
        ));
    }
    let dt_s = 1.0 / o.rate_hz;
    let cue = Cue::try_build(&o.config, dt_s).map_err(|e| format!("config: {e}"))?;
    // A watchdog shorter than two cycles fires between healthy samples; longer than a minute is
    // no watchdog (and beyond what a Duration holds for sure).
    let period_ms = 1e3 / o.rate_hz;
    if !(o.watchdog_ms.is_finite() && o.watchdog_ms >= 2.0 * period_ms && o.watchdog_ms <= 60e3) {
        return Err(format!(
            "--watchdog-ms: expected {:.3} to 60000 ms (at least two cycles at {} Hz), got {}",
            2.0 * period_ms,
            o.rate_hz,
            o.watchdog_ms
        ));
    }
    if !(1.0..=100_000.0).contains(&o.rate_hz) {
        return Err(format!(
            "--rate-hz: expected 1 to 100000 Hz, got {}",
            o.rate_hz
        ));
    }
    let sock = UdpSocket::bind(o.listen).map_err(|e| format!("--listen {}: {e}", o.listen))?;
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .map_err(|e| e.to_string())?;
    let counters = Arc::new(Counters::default());
    let (tx, recorder) = match &o.record {
        Some(path) => {
            record::write_atomic(&record::sidecar(path), &provenance(o, None))
                .map_err(|e| format!("--record {}: {e}", path.display()))?;
            let (tx, rx) = sync_channel::<Row>(RECORD_QUEUE);
            let (path, filter, flush) = (path.clone(), o.config.filter, o.record_flush);
            let h = thread::Builder::new()
                .name("coham-record".into())
                .spawn(move || record::run(&path, filter, rx, flush))
                .map_err(|e| e.to_string())?;
            (Some(tx), Some(h))
        }
        None => (None, None),
    };
    let bound = sock.local_addr().map_err(|e| e.to_string())?;
    eprintln!(
        "coham-serve: listening on {bound}, sending to {}, clock {}, {} Hz, filter {}, platform {}",
        o.send,
        if o.clock == Clock::Input {
            "input (lockstep)"
        } else {
            "internal"
        },
        o.rate_hz,
        o.config.filter.name(),
        o.platform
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
    match o.clock {
        Clock::Input => lockstep(o, &sock, cue, &counters, &tx, stop, dt_s, reporter)?,
        Clock::Internal => internal(o, &sock, cue, &counters, &tx, stop, start, reporter)?,
    }
    drop(tx);
    if let Some(h) = recorder {
        match h.join() {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => eprintln!("coham-serve: the record failed: {e}"),
            Err(_) => eprintln!("coham-serve: the recorder stopped unexpectedly"),
        }
    }
    let snap = counters.snapshot();
    if let Some(path) = &o.record {
        let _ = record::write_atomic(&record::sidecar(path), &provenance(o, Some(snap)));
    }
    eprintln!(
        "coham-serve: stopped after {:.1} s: {snap}",
        start.elapsed().as_secs_f64()
    );
    Ok(snap)
}

#[allow(clippy::too_many_arguments)]
fn lockstep(
    o: &Options,
    sock: &UdpSocket,
    cue: Cue,
    counters: &Counters,
    tx: &Option<SyncSender<Row>>,
    stop: &AtomicBool,
    dt_s: f64,
    mut report: impl FnMut(&mut Instant),
) -> Result<(), String> {
    let mut gate = Gate::default();
    let mut stepper = Stepper::new(cue);
    let mut buf = [0u8; 2048];
    let mut out = [0u8; OUTPUT_LEN];
    let mut n_steps: u64 = 0;
    let mut last_report = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        report(&mut last_report);
        let n = match sock.recv(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(_) => continue, // e.g. an ICMP error from an earlier send: not ours to stop on
        };
        let Some(p) = gate.admit(&buf[..n], counters) else {
            continue;
        };
        let t_s = n_steps as f64 * dt_s;
        if let Some(c) = stepper.step(CycleInput::Sample(p), t_s, counters) {
            wire::encode_output(&c.packet, &mut out);
            let _ = sock.send_to(&out, o.send);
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
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn internal(
    o: &Options,
    sock: &UdpSocket,
    cue: Cue,
    counters: &Arc<Counters>,
    tx: &Option<SyncSender<Row>>,
    stop: &AtomicBool,
    start: Instant,
    mut report: impl FnMut(&mut Instant),
) -> Result<(), String> {
    // The newest valid sample and when it arrived, handed from the receiver to the clock.
    let latest: Arc<Mutex<Option<(InputPacket, Instant)>>> = Arc::new(Mutex::new(None));
    let period = Duration::from_secs_f64(1.0 / o.rate_hz);
    let watchdog = Duration::from_secs_f64(o.watchdog_ms / 1e3);
    let send_sock = sock.try_clone().map_err(|e| e.to_string())?;
    let clock_stop = Arc::new(AtomicBool::new(false));
    let clock = {
        let (latest, counters, tx, clock_stop) = (
            Arc::clone(&latest),
            Arc::clone(counters),
            tx.clone(),
            Arc::clone(&clock_stop),
        );
        let (send, realtime) = (o.send, o.realtime);
        thread::Builder::new()
            .name("coham-clock".into())
            .spawn(move || {
                if realtime {
                    eprintln!("coham-serve: {}", make_realtime());
                }
                let mut stepper = Stepper::new(cue);
                let mut out = [0u8; OUTPUT_LEN];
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
                    let t_s = period.as_secs_f64() * k as f64;
                    k += 1;
                    // try_lock: this (possibly real-time) thread never waits for the
                    // receiver; if it holds the slot this instant, the previous sample is used.
                    if let Ok(g) = latest.try_lock() {
                        newest = *g;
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
                        CycleInput::Watchdog { .. } => f64::NAN,
                    };
                    if let Some(c) = stepper.step(input, t_s, &counters) {
                        wire::encode_output(&c.packet, &mut out);
                        let _ = send_sock.send_to(&out, send);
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
            })
            .map_err(|e| e.to_string())?
    };
    let mut gate = Gate::default();
    let mut buf = [0u8; 2048];
    let mut last_report = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        report(&mut last_report);
        let n = match sock.recv(&mut buf) {
            Ok(n) => n,
            Err(_) => continue,
        };
        if n != INPUT_LEN {
            counters.malformed.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        if let Some(p) = gate.admit(&buf[..n], counters) {
            *latest.lock().unwrap_or_else(|p| p.into_inner()) = Some((p, Instant::now()));
        }
    }
    clock_stop.store(true, Ordering::Relaxed);
    clock
        .join()
        .map_err(|_| "the clock thread stopped unexpectedly".to_string())
}
