//! The server under faults: a soak of 10^6 packets with loss, reordering, duplicates and
//! garbage (counters match what was injected; every command finite and inside the drive's
//! limits), the packet parser over arbitrary bytes, and the watchdog on a real socket (a silent
//! host brings the centrifuge back to the baseline within the limits while the output rate
//! holds; the host's return resumes cueing).

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use coham_core::{Cue, CueConfig, FilterKind, COLUMNS};
use coham_serve::engine::{Admitted, Counters, CycleInput, Gate, StartState, Stepper};
use coham_serve::server::{self, Clock, Options};
use coham_serve::wire::{self, InputPacket, FLAG_WATCHDOG, INPUT_LEN, OUTPUT_LEN};
use proptest::prelude::*;

/// splitmix64, for reproducible fault injection.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn within_limits(
    cfg: &CueConfig,
    o: &coham_core::CueOutput,
    prev_omega_dot: f64,
    dt_s: f64,
) -> Result<(), String> {
    if let Some(c) = COLUMNS.iter().find(|c| !(c.get)(o).is_finite()) {
        return Err(format!("non-finite {}", c.name));
    }
    let p = &cfg.platform;
    let r = |deg: f64| deg.to_radians() * (1.0 + 1e-9);
    let jerk = (o.omega_dot_centrifuge_rad_s2 - prev_omega_dot) / dt_s;
    let checks = [
        (
            o.cabin_rate_rad_s.abs() <= r(p.tilt_rate_max_deg_s),
            "tilt rate",
        ),
        (
            o.cabin_acc_rad_s2.abs() <= r(p.tilt_acc_max_deg_s2),
            "tilt acc",
        ),
        (
            o.omega_centrifuge_rad_s <= r(p.yaw_rate_max_deg_s),
            "yaw rate",
        ),
        (
            o.omega_dot_centrifuge_rad_s2.abs() <= r(p.yaw_acc_max_deg_s2),
            "yaw acc",
        ),
        (jerk.abs() <= r(p.yaw_jerk_max_deg_s3), "yaw jerk"),
    ];
    match checks.iter().find(|c| !c.0) {
        Some(c) => Err(c.1.to_string()),
        None => Ok(()),
    }
}

/// 10^6 packets of a G profile at full speed through the gate and the core, with 5 % lost,
/// reordering (a packet swapped with its successor), 5 % duplicated and 1 % garbage (random
/// bytes, a flipped bit, a wrong length): the counters are exactly what was injected.
#[test]
fn soak_of_a_million_faulty_packets() {
    let mut cfg = CueConfig::preset("nastar", FilterKind::CohamSmooth).unwrap();
    cfg.platform.yaw_jerk_max_deg_s3 = 200.0;
    let dt_s = 0.001;
    let mut stepper = Stepper::new(
        Cue::try_build(&cfg, dt_s).unwrap(),
        &cfg,
        StartState::Baseline,
        3.0,
    );
    let counters = Counters::default();
    let mut gate = Gate::default();
    let mut rng = Rng(42);
    let n: u32 = 1_000_000;
    let (mut lost, mut dup, mut garbage, mut late) = (0u64, 0u64, 0u64, 0u64);
    let mut held: Option<[u8; INPUT_LEN]> = None; // the packet delayed behind its successor
    let mut prev_omega_dot = 0.0;
    let feed = |bytes: &[u8], stepper: &mut Stepper, gate: &mut Gate, prev: &mut f64| {
        if let Some(Admitted::Sample { packet: p, .. }) = gate.admit(bytes, &counters) {
            let c = stepper
                .step(CycleInput::Sample(p), false, 0.0, &counters)
                .unwrap();
            within_limits(&cfg, &c.output, *prev, dt_s)
                .unwrap_or_else(|e| panic!("seq {}: {e}", p.seq));
            *prev = c.output.omega_dot_centrifuge_rad_s2;
        }
    };
    for seq in 1..=n {
        let t = f64::from(seq) * dt_s;
        let nz = 1.0
            + 4.0 * (0.5 - 0.5 * (t * 0.7).cos())
            + if rng.unit() < 1e-4 { f64::NAN } else { 0.0 };
        let mut b = [0u8; INPUT_LEN];
        wire::encode_input(
            &InputPacket {
                seq,
                flags: 0,
                t_s: t,
                nz_g: nz,
                stick_pitch_lbf: 10.0 * (t * 0.7).sin(),
            },
            &mut b,
        );
        let u = rng.unit();
        if u < 0.05 {
            lost += 1;
            continue;
        }
        if u < 0.06 {
            garbage += 1;
            match rng.next() % 3 {
                0 => b[(rng.next() % INPUT_LEN as u64) as usize] ^= 1 << (rng.next() % 8),
                1 => b.iter_mut().for_each(|x| *x = rng.next() as u8),
                _ => {
                    feed(
                        &b[..(rng.next() % INPUT_LEN as u64) as usize],
                        &mut stepper,
                        &mut gate,
                        &mut prev_omega_dot,
                    );
                    continue;
                }
            }
            feed(&b, &mut stepper, &mut gate, &mut prev_omega_dot);
            continue;
        }
        if u < 0.08 && held.is_none() {
            held = Some(b); // sent after the next one: arrives late, is dropped as out of order
            continue;
        }
        feed(&b, &mut stepper, &mut gate, &mut prev_omega_dot);
        if let Some(h) = held.take() {
            late += 1;
            feed(&h, &mut stepper, &mut gate, &mut prev_omega_dot);
        }
        if u > 0.95 {
            dup += 1;
            feed(&b, &mut stepper, &mut gate, &mut prev_omega_dot);
        }
    }
    let s = counters.snapshot();
    let sent_good = u64::from(n) - lost - garbage - u64::from(held.is_some());
    assert_eq!(s.malformed, garbage, "{s}");
    assert_eq!(s.duplicate, dup, "{s}");
    assert_eq!(s.out_of_order, late, "{s}");
    assert_eq!(s.valid, sent_good - late, "{s}");
    assert_eq!(s.cycles, s.valid);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    /// Any bytes: the parser never panics, and accepts only a well-framed packet whose
    /// checksum matches; the gate never steps on a refused one.
    #[test]
    fn parser_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        match wire::parse_input(&bytes) {
            Ok(p) => {
                let mut again = [0u8; INPUT_LEN];
                wire::encode_input(&p, &mut again);
                prop_assert_eq!(&again[..], &bytes[..], "accepted only as encoded");
            }
            Err(_) => {
                let c = Counters::default();
                prop_assert!(Gate::default().admit(&bytes, &c).is_none());
                prop_assert_eq!(c.snapshot().malformed, 1);
            }
        }
        let _ = wire::parse_output(&bytes);
    }

    /// Valid packets, some with one byte changed: accepted exactly when they are what
    /// `encode_input` writes (the accepting branch runs here, unlike with random bytes).
    #[test]
    fn parser_accepts_exactly_the_encoded_packets(seq in any::<u32>(), nz in any::<f64>(), stick in any::<f64>(),
                                                  change in proptest::option::of((0usize..INPUT_LEN, 1u8..=255))) {
        let mut b = [0u8; INPUT_LEN];
        wire::encode_input(&InputPacket { seq, flags: 0, t_s: 0.5, nz_g: nz, stick_pitch_lbf: stick }, &mut b);
        if let Some((i, x)) = change {
            b[i] ^= x;
        }
        match wire::parse_input(&b) {
            Ok(p) => {
                prop_assert!(change.is_none(), "a changed packet was accepted");
                prop_assert_eq!(p.seq, seq);
                prop_assert_eq!(p.nz_g.to_bits(), nz.to_bits());
            }
            Err(_) => prop_assert!(change.is_some(), "a valid packet was refused"),
        }
    }

    /// A valid packet with one bit flipped anywhere is refused.
    #[test]
    fn any_single_bit_flip_is_caught(seq in any::<u32>(), nz in -10.0f64..10.0, bit in 0usize..(INPUT_LEN * 8)) {
        let mut b = [0u8; INPUT_LEN];
        wire::encode_input(&InputPacket { seq, flags: 0, t_s: 1.0, nz_g: nz, stick_pitch_lbf: 0.0 }, &mut b);
        b[bit / 8] ^= 1 << (bit % 8);
        prop_assert!(wire::parse_input(&b).is_err());
    }
}

fn options(listen: &str, send: &str, clock: Clock, rate_hz: f64, watchdog_ms: f64) -> Options {
    let mut o = Options::new(
        listen.parse().unwrap(),
        send.parse().unwrap(),
        CueConfig::preset("desdemona", FilterKind::Coham).unwrap(),
    );
    o.clock = clock;
    o.rate_hz = rate_hz;
    o.watchdog_ms = watchdog_ms;
    o.record_flush = Duration::from_millis(100);
    o.command = "test".into();
    o
}

/// The internal clock on real sockets: 3 G for a second, then a silent host. The output keeps
/// its rate; after the watchdog time the flag is set and the arm returns to the 1.4 G baseline
/// within its limits; when the host returns, cueing resumes and the flag clears.
#[test]
fn watchdog_brings_a_silent_host_back_to_the_baseline() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let host = UdpSocket::bind("127.0.0.1:0").unwrap();
    let listen = {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        s.local_addr().unwrap()
    };
    let rate_hz = 200.0;
    let o = options(
        &listen.to_string(),
        &rx.local_addr().unwrap().to_string(),
        Clock::Internal,
        rate_hz,
        50.0,
    );
    let cfg = o.config;
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || server::run(&o, &stop))
    };
    std::thread::sleep(Duration::from_millis(200));
    let mut seq = 0u32;
    let mut send = |nz: f64| {
        seq += 1;
        let mut b = [0u8; INPUT_LEN];
        wire::encode_input(
            &InputPacket {
                seq,
                flags: 0,
                t_s: 0.0,
                nz_g: nz,
                stick_pitch_lbf: 0.0,
            },
            &mut b,
        );
        host.send_to(&b, listen).unwrap();
    };
    let mut outs = Vec::new();
    let mut buf = [0u8; OUTPUT_LEN];
    let mut collect =
        |until: Instant, outs: &mut Vec<(Instant, wire::OutputPacket)>, send: &mut dyn FnMut()| {
            while Instant::now() < until {
                send();
                std::thread::sleep(Duration::from_millis(5));
                while let Ok(n) = rx.recv(&mut buf) {
                    outs.push((Instant::now(), wire::parse_output(&buf[..n]).unwrap()));
                    rx.set_nonblocking(true).unwrap();
                }
                rx.set_nonblocking(false).unwrap();
            }
        };
    let t0 = Instant::now();
    collect(t0 + Duration::from_secs(2), &mut outs, &mut || send(3.0));
    let loud = outs.len();
    let t1 = Instant::now();
    collect(t1 + Duration::from_secs(6), &mut outs, &mut || {});
    let silent_from = loud;
    let t2 = Instant::now();
    collect(t2 + Duration::from_secs(2), &mut outs, &mut || send(1.0));
    stop.store(true, Ordering::Relaxed);
    let snap = server.join().unwrap().unwrap();

    let at_3g = &outs[loud - 1].1;
    assert!(
        (at_3g.g_sim_g - 3.0).abs() < 0.05 || at_3g.g_sim_g > 1.5,
        "cueing 3 G: {}",
        at_3g.g_sim_g
    );
    // The output rate holds through the silence (within 15 % on a shared machine).
    let silent: Vec<_> = outs[silent_from..]
        .iter()
        .filter(|(t, _)| *t < t2)
        .collect();
    let expected = 6.0 * rate_hz;
    assert!(
        silent.len() as f64 > 0.85 * expected,
        "{} packets in 6 s of silence (expected ~{expected})",
        silent.len()
    );
    assert!(
        silent
            .iter()
            .skip(20)
            .all(|(_, p)| p.status_flags & FLAG_WATCHDOG != 0),
        "watchdog flagged"
    );
    let end = &silent.last().unwrap().1;
    assert!(
        (end.g_sim_g - 1.4).abs() < 0.02,
        "back at the baseline: {} G",
        end.g_sim_g
    );
    assert!(
        end.status_flags & coham_core::flags::SAFE_RAMP != 0,
        "ramped to the safe state"
    );
    // Limits hold throughout (acceleration from the reported values).
    let dt = 1.0 / rate_hz;
    for w in outs.windows(2) {
        let (a, b) = (&w[0].1, &w[1].1);
        assert!(
            b.cabin_rate_rad_s.abs()
                <= cfg.platform.tilt_rate_max_deg_s.to_radians() * (1.0 + 1e-9)
        );
        assert!(
            b.cabin_acc_rad_s2.abs()
                <= cfg.platform.tilt_acc_max_deg_s2.to_radians() * (1.0 + 1e-9)
        );
        assert!(
            b.omega_dot_centrifuge_rad_s2.abs()
                <= cfg.platform.yaw_acc_max_deg_s2.to_radians() * (1.0 + 1e-9)
        );
        assert!(b.theta_cabin_rad.is_finite() && b.omega_centrifuge_rad_s.is_finite());
        if b.seq == a.seq.wrapping_add(1) {
            let acc = (b.cabin_rate_rad_s - a.cabin_rate_rad_s) / dt;
            assert!(
                acc.abs() <= cfg.platform.tilt_acc_max_deg_s2.to_radians() * (1.0 + 1e-6),
                "acc {acc}"
            );
        }
    }
    // The host is back: cueing resumes and the flag clears.
    let last = &outs.last().unwrap().1;
    assert_eq!(last.status_flags & FLAG_WATCHDOG, 0, "resumed");
    assert!(snap.watchdog_cycles as f64 > 0.8 * expected, "{snap}");
}

fn packet(seq: u32) -> [u8; INPUT_LEN] {
    let mut b = [0u8; INPUT_LEN];
    wire::encode_input(
        &InputPacket {
            seq,
            flags: 0,
            t_s: 0.0,
            nz_g: 1.0,
            stick_pitch_lbf: 0.0,
        },
        &mut b,
    );
    b
}

/// A host that restarts its counter at 1: after `RESYNC_AFTER` old packets in a row the gate
/// follows it, instead of dropping it for 2^31 packets.
#[test]
fn a_restarted_host_is_followed() {
    use coham_serve::engine::RESYNC_AFTER;
    let (mut gate, c) = (Gate::default(), Counters::default());
    let admitted: Vec<u32> = (1..=100)
        .chain(1..=20)
        .filter_map(|s| match gate.admit(&packet(s), &c) {
            Some(Admitted::Sample { packet, .. }) => Some(packet.seq),
            _ => None,
        })
        .collect();
    let k = RESYNC_AFTER;
    assert_eq!(admitted.len() as u32, 100 + 20 - (k - 1));
    assert_eq!(
        admitted[100], k,
        "the first sample after the restart that is taken"
    );
    let s = c.snapshot();
    assert_eq!((s.out_of_order, s.resyncs), (u64::from(k - 1), 1));
    // A single late packet does not resync.
    let (mut gate, c) = (Gate::default(), Counters::default());
    for s in [1, 2, 4, 3, 5] {
        gate.admit(&packet(s), &c);
    }
    assert_eq!(
        (
            c.snapshot().out_of_order,
            c.snapshot().resyncs,
            c.snapshot().valid
        ),
        (1, 0, 4)
    );
}

/// Options a server cannot honour are refused by name before anything is bound.
#[test]
fn impossible_options_are_refused() {
    let stop = AtomicBool::new(true);
    let o = options("127.0.0.1:0", "127.0.0.1:9", Clock::Internal, 100.0, 5.0);
    let e = server::run(&o, &stop).unwrap_err();
    assert!(
        e.contains("--watchdog-ms") && e.contains("two cycles"),
        "{e}"
    );
    let o = options("127.0.0.1:0", "127.0.0.1:9", Clock::Internal, 1e9, 100.0);
    assert!(server::run(&o, &stop).unwrap_err().contains("--rate-hz"));
    let o = options("127.0.0.1:0", "127.0.0.1:9", Clock::Internal, 100.0, 1e300);
    assert!(server::run(&o, &stop)
        .unwrap_err()
        .contains("--watchdog-ms"));
}
