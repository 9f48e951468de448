//! `coham-serve` (also started by `coham serve`): see the crate docs and `docs/protocol.md`.

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use coham_serve::config;
use coham_serve::engine::StartState;
use coham_serve::server::{self, Clock, Options};
use coham_serve::short;
use coham_serve::supervisor::DEFAULT_RAMP_S;

const HELP: &str = "\
coham-serve: live motion cueing for a centrifuge, driven by a simulator host over UDP.

Usage: coham-serve [OPTIONS]

Options (defaults in brackets):
  --listen HOST:PORT     where input packets arrive [127.0.0.1:47800]
  --send HOST:PORT       where output packets go [127.0.0.1:47801]
  --clock input|internal lockstep with the host, or the server's own clock [input]
  --rate-hz HZ|auto      cycle rate; the core's dt = 1 / rate; auto (lockstep): learnt
                         from the host's t_s, the start state held until it is steady [100]
  --time-tolerance-pct P lockstep: a t_s step more than P % off the sample time is a time
                         fault (held, then the ramp to the safe state) [1]
  --watchdog-ms MS       internal clock: no valid input this long is an input fault [100]
  --ramp-s S             soft stop, resume, start and fault ramps, 1 to 5 s [3]
  --start STATE          the drive's state at the start: baseline, rest, or
                         ARM_DEG_S,CABIN_DEG (a host may report it in a control packet) [baseline]
  --filter F             rocketman (or rm), coham, coham-smooth, predictive [coham, or the file's]
  --platform P           desdemona, nastar, envihab, dlr_longarm, ideal [desdemona, or the file's]
  --config FILE          TOML as for `coham cue --config`
  --record FILE.csv      every cycle in the run format, provenance in FILE.csv.json
  --record-flush-ms MS   record flush interval [200]
  --report-s S           counters on stderr every S seconds, 0 for exit only [10]
  --realtime             try SCHED_FIFO and mlockall for the thread that steps the core
  --print-config         print the resolved configuration (JSON, the TOML layout) and exit
  -h, --help             this text
Signals: SIGINT/SIGTERM end the server; SIGUSR1 requests a soft stop (the platform ramps to
the safe state and holds), SIGUSR2 releases it (ramps back into cueing).
Wire format v1, the state machine and the watchdog: docs/protocol.md.";

static STOP: AtomicBool = AtomicBool::new(false);
static HOLD: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(sig: libc::c_int) {
    match sig {
        libc::SIGUSR1 => HOLD.store(true, Ordering::Relaxed),
        libc::SIGUSR2 => HOLD.store(false, Ordering::Relaxed),
        _ => STOP.store(true, Ordering::Relaxed),
    }
}

fn addr(flag: &str, v: &str) -> Result<SocketAddr, String> {
    v.to_socket_addrs()
        .map_err(|e| format!("{flag}: expected HOST:PORT, got {v:?} ({e})"))?
        .next()
        .ok_or_else(|| format!("{flag}: {v:?} resolves to no address"))
}

fn number(flag: &str, v: &str) -> Result<f64, String> {
    if v.len() > 40 {
        return Err(format!(
            "{flag}: expected a number, got {} characters",
            v.len()
        ));
    }
    v.trim()
        .parse::<f64>()
        .map_err(|_| format!("{flag}: expected a number, got {v:?}"))
}

fn start_state(v: &str) -> Result<StartState, String> {
    match v {
        "baseline" => Ok(StartState::Baseline),
        "rest" => Ok(StartState::Drive {
            omega_centrifuge_rad_s: 0.0,
            theta_cabin_rad: 0.0,
        }),
        _ => {
            let parts: Vec<&str> = v.split(',').collect();
            let [w, th] = parts[..] else {
                return Err(format!(
                    "--start: expected baseline, rest or ARM_DEG_S,CABIN_DEG, got {v:?}"
                ));
            };
            Ok(StartState::Drive {
                omega_centrifuge_rad_s: number("--start (arm rate)", w)?.to_radians(),
                theta_cabin_rad: number("--start (cabin angle)", th)?.to_radians(),
            })
        }
    }
}

fn parse(args: &[String]) -> Result<Option<Options>, String> {
    let mut listen = "127.0.0.1:47800".to_string();
    let mut send = "127.0.0.1:47801".to_string();
    let (mut clock, mut rate_hz, mut watchdog_ms) = (Clock::Input, 100.0, 100.0);
    let (mut rate_auto, mut tolerance_pct, mut ramp_s) = (false, 1.0, DEFAULT_RAMP_S);
    let mut start = StartState::Baseline;
    let (mut filter, mut platform, mut config_path, mut record) = (None, None, None, None);
    let (mut flush_ms, mut report_s, mut realtime) = (200.0, 10.0, false);
    let mut print_config = false;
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
            "--rate-hz" => match value()?.as_str() {
                "auto" => rate_auto = true,
                v => {
                    rate_hz = number(a, v)?;
                    rate_auto = false;
                }
            },
            "--time-tolerance-pct" => tolerance_pct = number(a, &value()?)?,
            "--ramp-s" => ramp_s = number(a, &value()?)?,
            "--start" => start = start_state(&value()?)?,
            "--watchdog-ms" => watchdog_ms = number(a, &value()?)?,
            "--filter" => filter = Some(value()?),
            "--platform" => platform = Some(value()?),
            "--config" => config_path = Some(PathBuf::from(value()?)),
            "--record" => record = Some(PathBuf::from(value()?)),
            "--record-flush-ms" => flush_ms = number(a, &value()?)?,
            "--report-s" => report_s = number(a, &value()?)?,
            "--realtime" => realtime = true,
            "--print-config" => print_config = true,
            other => {
                let shown: String = other.chars().take(60).collect();
                return Err(format!("unknown option {shown:?} (see --help)"));
            }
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
    if print_config {
        // What the server would run, validated as it would be (the core's ranges and relations
        // at the cycle rate), in the layout of `coham.config.CueConfig.to_dict()`.
        coham_core::Cue::try_build(&resolved.config, 1.0 / rate_hz).map_err(|e| e.to_string())?;
        println!(
            "{}",
            serde_json::json!({
                "platform": resolved.platform,
                "config": config::to_json(&resolved.config),
            })
        );
        std::process::exit(0);
    }
    if let Some(r) = &record {
        if r.extension().and_then(|e| e.to_str()) != Some("csv") {
            return Err(format!("--record {}: expected a .csv file", r.display()));
        }
    }
    if !(flush_ms.is_finite() && flush_ms > 0.0 && flush_ms <= 60e3) {
        return Err(format!(
            "--record-flush-ms: expected above 0, at most 60000 ms, got {}",
            short(flush_ms)
        ));
    }
    if !(report_s.is_finite() && (0.0..=86_400.0).contains(&report_s)) {
        return Err(format!(
            "--report-s: expected 0 (only at exit) to 86400 s, got {}",
            short(report_s)
        ));
    }
    Ok(Some(Options {
        listen: addr("--listen", &listen)?,
        send: addr("--send", &send)?,
        clock,
        rate_hz,
        rate_auto,
        time_tolerance: tolerance_pct / 100.0,
        watchdog_ms,
        ramp_s,
        start,
        config: resolved.config,
        platform: resolved.platform,
        record,
        record_flush: Duration::from_secs_f64(flush_ms / 1e3),
        report_every: (report_s > 0.0).then(|| Duration::from_secs_f64(report_s)),
        realtime,
        command: std::env::args_os()
            .map(|a| a.to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(" "),
    }))
}

/// The arguments as UTF-8, or an error naming the first that is not (shown lossily).
fn utf8_args() -> Result<Vec<String>, String> {
    std::env::args_os()
        .skip(1)
        .enumerate()
        .map(|(k, a)| {
            a.into_string().map_err(|a| {
                format!(
                    "argument {} is not valid UTF-8: {:?}",
                    k + 1,
                    a.to_string_lossy()
                )
            })
        })
        .collect()
}

fn main() -> ExitCode {
    let args = match utf8_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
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
    // SAFETY: installing a handler that only stores to atomics, and ignoring SIGXFSZ: a record
    // past the file-size limit then fails with EFBIG, which the recorder reports (as ENOSPC),
    // instead of the signal killing the server mid-run.
    unsafe {
        for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGUSR1, libc::SIGUSR2] {
            libc::signal(sig, on_signal as *const () as libc::sighandler_t);
        }
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    match server::run_controlled(&opts, &STOP, &HOLD) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::HELP;
    use coham_core::{FilterKind, PlatformConfig};

    /// The help's lists are the core's: the filter registry's names and aliases, the presets.
    #[test]
    fn help_lists_the_registry_s_filters_and_the_presets() {
        assert!(
            HELP.contains(&format!(
                "--filter F             {} [",
                FilterKind::accepted()
            )),
            "--filter in HELP: write the registry's names and aliases ({})",
            FilterKind::accepted()
        );
        assert!(HELP.contains(&format!(
            "--platform P           {} [",
            PlatformConfig::PRESETS.join(", ")
        )));
    }
}
