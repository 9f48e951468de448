//! `make bench-serve`: the live server's latency as a host meets it, UDP in to command out.
//!
//! For every filter, at 100 Hz and 1 kHz, idle and with the other core fully loaded by another
//! process: the real `coham-serve` binary (lockstep, `--realtime`) pinned to CPU 0 with the
//! host (this process, SCHED_FIFO), the load (a spinning child process) pinned to CPU 1. The
//! host sends each sample on its deadline (`k / rate`) with its time stamp and waits for the
//! command: the round trip (send to the command received: two loopback hops, the server's
//! cycle and both wake-ups) is the latency a host sees, and an upper bound of the server's own
//! "sample in to command out" (from its recv to its send), which the server reports at exit
//! and which is printed beside it. Overruns: answers later than one sample period (counted by
//! the server as `late`, and by the host). The load average is read before each case.
//!
//! Usage: `cargo build --release -p coham-serve --bins --examples && target/release/examples/latency
//! [--seconds-100 S] [--seconds-1000 S] [--filters a,b] [--load idle|loaded|both]
//! [--no-realtime]` (the last: the server without `--realtime`, the host still SCHED_FIFO).

use std::io::Read;
use std::net::{SocketAddr, UdpSocket};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use coham_core::FilterKind;
use coham_serve::server;
use coham_serve::wire::{self, InputPacket, INPUT_LEN, OUTPUT_LEN};

fn pin_to(cpu: usize) -> impl FnMut() -> std::io::Result<()> {
    move || {
        // SAFETY: sched_setaffinity on the calling (child, pre-exec) process with a valid set.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
        Ok(())
    }
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

fn free_addr() -> SocketAddr {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
}

/// A process spinning on CPU 1 (the "other core").
fn burner() -> Child {
    let mut c = Command::new("sh");
    c.args(["-c", "while :; do :; done"])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    // SAFETY: the closure only calls sched_setaffinity (async-signal-safe).
    unsafe { c.pre_exec(pin_to(1)) };
    c.spawn().expect("a load process")
}

struct Case {
    filter: FilterKind,
    rate_hz: f64,
    loaded: bool,
    seconds: f64,
    realtime: bool,
}

struct Result {
    load: String,
    rtt_us: Vec<f64>,
    lost: usize,
    late_host: usize,
    server: String,
}

fn pct(v: &[f64], q: f64) -> f64 {
    v[(((v.len() as f64) * q).ceil() as usize).clamp(1, v.len()) - 1]
}

fn run(case: &Case, exe: &std::path::Path) -> Result {
    let listen = free_addr();
    let host = UdpSocket::bind("127.0.0.1:0").unwrap();
    host.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut burn = case.loaded.then(burner);
    let load = load_average();
    let mut cmd = Command::new(exe);
    cmd.args([
        "--listen",
        &listen.to_string(),
        "--send",
        &host.local_addr().unwrap().to_string(),
        "--rate-hz",
        &case.rate_hz.to_string(),
        "--filter",
        case.filter.name(),
        "--report-s",
        "0",
    ])
    .args(case.realtime.then_some("--realtime"))
    .stderr(Stdio::piped());
    // SAFETY: as in `burner`.
    unsafe { cmd.pre_exec(pin_to(0)) };
    let mut server = cmd.spawn().expect("coham-serve");
    std::thread::sleep(Duration::from_millis(300));
    let period = Duration::from_secs_f64(1.0 / case.rate_hz);
    let n = (case.seconds * case.rate_hz) as u32;
    let mut rtt = Vec::with_capacity(n as usize);
    let (mut lost, mut late) = (0, 0);
    let mut buf = [0u8; OUTPUT_LEN];
    let t0 = Instant::now() + Duration::from_millis(50);
    for seq in 1..=n {
        let deadline = t0 + period.mul_f64(f64::from(seq));
        if let Some(d) = deadline.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        let t = f64::from(seq) / case.rate_hz;
        // A 1-7 G pull every 12 s, so the filters work (the predictive one replans).
        let phase = (t % 12.0) / 12.0;
        let nz = 1.0 + 6.0 * (0.5 - 0.5 * (2.0 * std::f64::consts::PI * phase).cos());
        let mut b = [0u8; INPUT_LEN];
        wire::encode_input(
            &InputPacket {
                seq,
                flags: 0,
                t_s: t,
                nz_g: nz,
                stick_pitch_lbf: 0.0,
            },
            &mut b,
        );
        let sent = Instant::now();
        host.send_to(&b, listen).unwrap();
        loop {
            match host.recv(&mut buf) {
                Ok(k) => {
                    if wire::parse_output(&buf[..k]).map(|o| o.in_seq) == Ok(seq) {
                        let dt = sent.elapsed();
                        late += usize::from(dt > period);
                        rtt.push(dt.as_secs_f64() * 1e6);
                        break;
                    }
                }
                Err(_) => {
                    lost += 1;
                    break;
                }
            }
        }
    }
    // SAFETY: signalling our own child.
    unsafe { libc::kill(server.id() as i32, libc::SIGTERM) };
    let mut err = String::new();
    server.stderr.take().unwrap().read_to_string(&mut err).ok();
    server.wait().ok();
    if let Some(b) = burn.as_mut() {
        b.kill().ok();
        b.wait().ok();
    }
    let lat = err
        .lines()
        .find(|l| l.contains("latency, sample in"))
        .and_then(|l| l.split(": ").nth(2))
        .map(|s| s.split("; FAA").next().unwrap_or(s).to_string())
        .unwrap_or_else(|| format!("(no report: {err})"));
    let late_server = err
        .lines()
        .find(|l| l.contains("stopped after"))
        .and_then(|l| l.split(" late ").nth(1))
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or("?")
        .to_string();
    let time_faults = err
        .lines()
        .find(|l| l.contains("stopped after"))
        .and_then(|l| l.split("time faults ").nth(1))
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or("?")
        .to_string();
    rtt.sort_by(f64::total_cmp);
    Result {
        load,
        rtt_us: rtt,
        lost,
        late_host: late,
        server: format!("{lat}; server late {late_server}, time faults {time_faults}"),
    }
}

fn main() {
    println!("host thread: {}", server::make_realtime());
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: f64| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |v| v.parse().expect("a number"))
    };
    let filters: Vec<FilterKind> = match args.iter().position(|a| a == "--filters") {
        Some(i) => args[i + 1]
            .split(',')
            .map(|f| FilterKind::from_name(f).expect("a filter"))
            .collect(),
        None => FilterKind::ALL.to_vec(),
    };
    let loads: Vec<bool> = match args.iter().position(|a| a == "--load") {
        Some(i) => match args[i + 1].as_str() {
            "idle" => vec![false],
            "loaded" => vec![true],
            _ => vec![false, true],
        },
        None => vec![false, true],
    };
    let exe = std::env::current_exe()
        .unwrap()
        .parent()
        .and_then(|p| p.parent())
        .map(|p| p.join("coham-serve"))
        .expect("target/release/coham-serve");
    println!(
        "| filter | rate | other core | load avg (1/5/15 min) | samples | round trip p50 / p99 / p99.9 / max [us] | late (> 1 period) | lost | server, sample in to command out |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for filter in &filters {
        for (rate_hz, seconds) in [
            (100.0, arg("--seconds-100", 30.0)),
            (1000.0, arg("--seconds-1000", 10.0)),
        ] {
            for &loaded in &loads {
                let c = Case {
                    filter: *filter,
                    rate_hz,
                    loaded,
                    seconds,
                    realtime: !args.iter().any(|a| a == "--no-realtime"),
                };
                let r = run(&c, &exe);
                let v = &r.rtt_us;
                println!(
                    "| {} | {} Hz | {} | {} | {} | {:.0} / {:.0} / {:.0} / {:.0} | {} | {} | {} |",
                    filter.name(),
                    rate_hz,
                    if loaded { "loaded" } else { "idle" },
                    r.load,
                    v.len(),
                    pct(v, 0.5),
                    pct(v, 0.99),
                    pct(v, 0.999),
                    v.last().copied().unwrap_or(f64::NAN),
                    r.late_host,
                    r.lost,
                    r.server
                );
            }
        }
    }
}
