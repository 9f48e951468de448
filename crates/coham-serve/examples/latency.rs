//! `make bench-serve`: the live server on loopback, measured from a client as a host sees it.
//!
//! - lockstep: round-trip latency (send a sample, receive its command), back to back;
//! - internal clock at 100 Hz and 1 kHz: the output period's jitter (arrival interval minus
//!   the period) and the input-to-output latency (a sample's send to the first command that
//!   uses it: the zero-order hold adds up to one period by design).
//!
//! The server's clock thread and the measuring thread both ask for SCHED_FIFO (granted to
//! root). Prints p50 / p99 / max per measure. Usage: `cargo run --release -p coham-serve --example
//! latency -- [--seconds S]`.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use coham_core::{CueConfig, FilterKind};
use coham_serve::server::{self, Clock, Options};
use coham_serve::wire::{self, InputPacket, INPUT_LEN, OUTPUT_LEN};

fn free_addr() -> SocketAddr {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
}

fn start(
    clock: Clock,
    rate_hz: f64,
    filter: FilterKind,
) -> (
    SocketAddr,
    UdpSocket,
    Arc<AtomicBool>,
    std::thread::JoinHandle<()>,
) {
    let listen = free_addr();
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut o = Options::new(
        listen,
        client.local_addr().unwrap(),
        CueConfig::preset("desdemona", filter).unwrap(),
    );
    o.clock = clock;
    o.rate_hz = rate_hz;
    o.watchdog_ms = 200.0;
    o.realtime = true;
    let stop = Arc::new(AtomicBool::new(false));
    let h = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            server::run(&o, &stop).unwrap();
        })
    };
    std::thread::sleep(Duration::from_millis(200));
    (listen, client, stop, h)
}

fn packet(seq: u32, t: f64) -> [u8; INPUT_LEN] {
    let mut b = [0u8; INPUT_LEN];
    let nz = 1.0 + 2.0 * (1.0 - (t * 0.6).cos());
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
    b
}

fn percentiles(name: &str, mut us: Vec<f64>) {
    us.sort_by(f64::total_cmp);
    let p = |q: f64| us[((us.len() - 1) as f64 * q) as usize];
    println!(
        "{name:<44} n {:>7}  p50 {:>8.1} us  p99 {:>8.1} us  max {:>8.1} us",
        us.len(),
        p(0.5),
        p(0.99),
        us[us.len() - 1]
    );
}

fn lockstep(filter: FilterKind, n: u32) {
    let (listen, client, stop, h) = start(Clock::Input, 100.0, filter);
    client
        .set_read_timeout(Some(Duration::from_secs(1)))
        .unwrap();
    let mut buf = [0u8; OUTPUT_LEN];
    let mut rtt = Vec::with_capacity(n as usize);
    for seq in 1..=n {
        let b = packet(seq, f64::from(seq) * 0.01);
        let t0 = Instant::now();
        client.send_to(&b, listen).unwrap();
        loop {
            let k = client.recv(&mut buf).expect("an answer");
            if wire::parse_output(&buf[..k]).unwrap().in_seq == seq {
                break;
            }
        }
        rtt.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    percentiles(&format!("lockstep round trip, {}", filter.name()), rtt);
}

fn internal(rate_hz: f64, seconds: f64) {
    let (listen, client, stop, h) = start(Clock::Internal, rate_hz, FilterKind::Coham);
    client
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let sender = client.try_clone().unwrap();
    let period_us = 1e6 / rate_hz;
    // The host sends at its own 100 Hz, on its own thread, and notes when each sample left.
    let sent: Arc<std::sync::Mutex<Vec<Instant>>> = Arc::new(std::sync::Mutex::new(Vec::new()));
    let host_stop = Arc::new(AtomicBool::new(false));
    let host = {
        let (sent, host_stop) = (Arc::clone(&sent), Arc::clone(&host_stop));
        std::thread::spawn(move || {
            let t0 = Instant::now();
            let mut seq = 1u32;
            while !host_stop.load(Ordering::Relaxed) {
                let b = packet(seq, f64::from(seq) * 0.01);
                sent.lock().unwrap().push(Instant::now());
                sender.send_to(&b, listen).unwrap();
                seq += 1;
                let next = t0 + Duration::from_millis(10 * u64::from(seq - 1));
                if let Some(d) = next.checked_duration_since(Instant::now()) {
                    std::thread::sleep(d);
                }
            }
        })
    };
    let mut buf = [0u8; OUTPUT_LEN];
    let mut arrivals: Vec<(Instant, u32)> = Vec::with_capacity((seconds * rate_hz * 1.2) as usize);
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    while Instant::now() < until {
        if let Ok(k) = client.recv(&mut buf) {
            arrivals.push((
                Instant::now(),
                wire::parse_output(&buf[..k]).unwrap().in_seq,
            ));
        }
    }
    host_stop.store(true, Ordering::Relaxed);
    host.join().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    let jitter: Vec<f64> = arrivals
        .windows(2)
        .skip(10)
        .map(|w| ((w[1].0 - w[0].0).as_secs_f64() * 1e6 - period_us).abs())
        .collect();
    percentiles(
        &format!("internal {rate_hz:.0} Hz: |period - {period_us:.0} us|"),
        jitter,
    );
    let sent = sent.lock().unwrap();
    let mut first_use = std::collections::HashMap::new();
    for (t, s) in &arrivals {
        first_use.entry(*s).or_insert(*t);
    }
    let lat: Vec<f64> = first_use
        .iter()
        .filter_map(|(s, t)| {
            sent.get(*s as usize - 1)
                .map(|t0| (*t - *t0).as_secs_f64() * 1e6)
        })
        .collect();
    percentiles(
        &format!("internal {rate_hz:.0} Hz: input to first command"),
        lat,
    );
}

fn main() {
    // The measuring thread asks for the same real-time priority as the server's clock, so the
    // jitter is the pipeline's, not the measuring thread's scheduling.
    println!("measuring thread: {}", server::make_realtime());
    let args: Vec<String> = std::env::args().collect();
    let seconds = args
        .iter()
        .position(|a| a == "--seconds")
        .and_then(|i| args.get(i + 1))
        .map_or(10.0, |v| v.parse().expect("seconds"));
    println!("coham-serve on loopback ({seconds} s per internal-clock case)");
    lockstep(FilterKind::Coham, 20_000);
    lockstep(FilterKind::Predictive, 5_000);
    internal(100.0, seconds);
    internal(1000.0, seconds);
}
