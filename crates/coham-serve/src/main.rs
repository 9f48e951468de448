//! `coham-serve` (also started by `coham serve`): see the crate docs and `docs/protocol.md`.

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use coham_serve::config;
use coham_serve::server::{self, Clock, Options};

const HELP: &str = "\
coham-serve: live motion cueing for a centrifuge, driven by a simulator host over UDP.

Usage: coham-serve [OPTIONS]

Options (defaults in brackets):
  --listen HOST:PORT     where input packets arrive [127.0.0.1:47800]
  --send HOST:PORT       where output packets go [127.0.0.1:47801]
  --clock input|internal lockstep with the host, or the server's own clock [input]
  --rate-hz HZ           cycle rate; the core's dt = 1 / rate [100]
  --watchdog-ms MS       internal clock: no valid input this long is an input fault [100]
  --filter F             rocketman (rm), coham, coham-smooth, predictive [coham, or the file's]
  --platform P           desdemona, nastar, envihab, dlr_longarm, ideal [desdemona, or the file's]
  --config FILE          TOML as for `coham cue --config`
  --record FILE.csv      every cycle in the run format, provenance in FILE.csv.json
  --record-flush-ms MS   record flush interval [200]
  --report-s S           counters on stderr every S seconds, 0 for exit only [10]
  --realtime             try SCHED_FIFO and mlockall for the clock thread
  -h, --help             this text
Wire format v1 and the watchdog: docs/protocol.md.";

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

fn addr(flag: &str, v: &str) -> Result<SocketAddr, String> {
    v.to_socket_addrs()
        .map_err(|e| format!("{flag}: expected HOST:PORT, got {v:?} ({e})"))?
        .next()
        .ok_or_else(|| format!("{flag}: {v:?} resolves to no address"))
}

fn number(flag: &str, v: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .map_err(|_| format!("{flag}: expected a number, got {v:?}"))
}

fn parse(args: &[String]) -> Result<Option<Options>, String> {
    let mut listen = "127.0.0.1:47800".to_string();
    let mut send = "127.0.0.1:47801".to_string();
    let (mut clock, mut rate_hz, mut watchdog_ms) = (Clock::Input, 100.0, 100.0);
    let (mut filter, mut platform, mut config_path, mut record) = (None, None, None, None);
    let (mut flush_ms, mut report_s, mut realtime) = (200.0, 10.0, false);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{a}: expects a value"))
        };
        match a.as_str() {
            "-h" | "--help" => return Ok(None),
            "--listen" => listen = value()?,
            "--send" => send = value()?,
            "--clock" => {
                clock = match value()?.as_str() {
                    "input" => Clock::Input,
                    "internal" => Clock::Internal,
                    other => {
                        return Err(format!(
                            "--clock: expected input or internal, got {other:?}"
                        ))
                    }
                }
            }
            "--rate-hz" => rate_hz = number(a, &value()?)?,
            "--watchdog-ms" => watchdog_ms = number(a, &value()?)?,
            "--filter" => filter = Some(value()?),
            "--platform" => platform = Some(value()?),
            "--config" => config_path = Some(PathBuf::from(value()?)),
            "--record" => record = Some(PathBuf::from(value()?)),
            "--record-flush-ms" => flush_ms = number(a, &value()?)?,
            "--report-s" => report_s = number(a, &value()?)?,
            "--realtime" => realtime = true,
            other => return Err(format!("unknown option {other:?} (see --help)")),
        }
    }
    let text = match &config_path {
        Some(p) => {
            Some(std::fs::read_to_string(p).map_err(|e| format!("--config {}: {e}", p.display()))?)
        }
        None => None,
    };
    let source = config_path
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    let resolved = config::resolve(
        text.as_deref().map(|t| (t, source.as_str())),
        platform.as_deref(),
        filter.as_deref(),
    )?;
    if let Some(r) = &record {
        if r.extension().and_then(|e| e.to_str()) != Some("csv") {
            return Err(format!("--record {}: expected a .csv file", r.display()));
        }
    }
    if !(flush_ms.is_finite() && flush_ms > 0.0 && flush_ms <= 60e3) {
        return Err(format!(
            "--record-flush-ms: expected above 0, at most 60000 ms, got {flush_ms}"
        ));
    }
    if !(report_s.is_finite() && (0.0..=86_400.0).contains(&report_s)) {
        return Err(format!(
            "--report-s: expected 0 (only at exit) to 86400 s, got {report_s}"
        ));
    }
    Ok(Some(Options {
        listen: addr("--listen", &listen)?,
        send: addr("--send", &send)?,
        clock,
        rate_hz,
        watchdog_ms,
        config: resolved.config,
        platform: resolved.platform,
        record,
        record_flush: Duration::from_secs_f64(flush_ms / 1e3),
        report_every: (report_s > 0.0).then(|| Duration::from_secs_f64(report_s)),
        realtime,
        command: std::env::args().collect::<Vec<_>>().join(" "),
    }))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opts = match parse(&args) {
        Ok(Some(o)) => o,
        Ok(None) => {
            println!("{HELP}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // SAFETY: installing a handler that only stores to an atomic.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    match server::run(&opts, &STOP) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
