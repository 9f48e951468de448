//! Live safety, on the engine without sockets (deterministic): a soft stop and a resume in the
//! middle of a pull, the start from a host already at 9 G, the watchdog's ramp, and the gate
//! against reordered bursts; for every filter, every drive limit and the absence of steps in
//! rate are checked sample by sample.

use coham_core::{Cue, CueConfig, CueOutput, FilterKind, RAD_PER_DEG};
use coham_serve::engine::{Admitted, Counters, CycleInput, Gate, StartState, Stepper};
use coham_serve::supervisor::at_rest;
use coham_serve::wire::{
    self, InputPacket, FLAG_RESUMING, FLAG_STOPPED, FLAG_STOPPING, FLAG_STOP_REQUEST,
    FLAG_WATCHDOG, INPUT_FLAG_STOP, INPUT_LEN,
};

const DT: f64 = 0.01;

/// Every drive limit, and no step in any rate, between two consecutive outputs. Relative
/// slack 1e-9: the followers clip in radians, the limits are given in degrees.
fn check_limits(cfg: &CueConfig, prev: &CueOutput, o: &CueOutput, k: usize) {
    let p = &cfg.platform;
    let lim = |deg: f64| deg * RAD_PER_DEG * (1.0 + 1e-9);
    let what = [
        (
            o.cabin_rate_rad_s.abs() <= lim(p.tilt_rate_max_deg_s),
            "tilt rate",
        ),
        (
            o.cabin_acc_rad_s2.abs() <= lim(p.tilt_acc_max_deg_s2),
            "tilt acc",
        ),
        (
            o.theta_cabin_rad >= p.tilt_min_deg * RAD_PER_DEG - 1e-12
                && o.theta_cabin_rad <= lim(p.tilt_max_deg),
            "tilt range",
        ),
        (
            o.omega_centrifuge_rad_s <= lim(p.yaw_rate_max_deg_s),
            "yaw rate",
        ),
        (
            o.omega_dot_centrifuge_rad_s2.abs() <= lim(p.yaw_acc_max_deg_s2),
            "yaw acc",
        ),
        (
            ((o.omega_dot_centrifuge_rad_s2 - prev.omega_dot_centrifuge_rad_s2) / DT).abs()
                <= lim(p.yaw_jerk_max_deg_s3),
            "yaw jerk",
        ),
        // No step in rate: each rate changes by at most one sample of its acceleration limit.
        (
            (o.cabin_rate_rad_s - prev.cabin_rate_rad_s).abs() <= lim(p.tilt_acc_max_deg_s2) * DT,
            "a step in the cabin rate",
        ),
        (
            (o.omega_centrifuge_rad_s - prev.omega_centrifuge_rad_s).abs()
                <= lim(p.yaw_acc_max_deg_s2) * DT,
            "a step in the arm rate",
        ),
        (
            (o.theta_cabin_rad - prev.theta_cabin_rad).abs() <= lim(p.tilt_rate_max_deg_s) * DT,
            "a step in the cabin angle",
        ),
    ];
    if let Some((_, name)) = what.iter().find(|c| !c.0) {
        panic!("{:?} sample {k}: {name}: {prev:?} -> {o:?}", cfg.filter);
    }
}

fn sample(seq: u32, nz_g: f64, stick_pitch_lbf: f64, flags: u32) -> InputPacket {
    InputPacket {
        seq,
        flags,
        t_s: f64::from(seq) * DT,
        nz_g,
        stick_pitch_lbf,
    }
}

/// A pull: 1 G for 2 s, a raised-cosine onset to 7 G over 2 s, held (with stick).
fn pull(t: f64) -> (f64, f64) {
    let s = ((t - 2.0) / 2.0).clamp(0.0, 1.0);
    let w = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
    (1.0 + 6.0 * w, 20.0 * w)
}

/// The G-level the platform holds for a constant input (capped by its arm-rate limit).
fn steady_g(cfg: &CueConfig, nz_g: f64, stick_pitch_lbf: f64) -> f64 {
    let cue = Cue::try_build(cfg, DT).unwrap();
    let input = coham_core::CueInput {
        nz_g,
        stick_pitch_lbf,
    };
    let mut st = coham_core::CueState::trimmed(&cue, input);
    cue.step(&mut st, input).g_sim_g
}

/// Drive a stepper through `inputs`, checking the limits each sample; returns the outputs.
fn drive(
    cfg: &CueConfig,
    stepper: &mut Stepper,
    inputs: impl Iterator<Item = (CycleInput, bool)>,
) -> Vec<(CueOutput, u32)> {
    let counters = Counters::default();
    let mut outs: Vec<(CueOutput, u32)> = Vec::new();
    for (k, (input, op)) in inputs.enumerate() {
        if let Some(c) = stepper.step(input, op, 0.0, &counters) {
            if let Some((prev, _)) = outs.last() {
                check_limits(cfg, prev, &c.output, k);
            }
            outs.push((c.output, c.packet.status_flags));
        }
    }
    outs
}

/// The largest arm jerk over `outs` [deg/s^3].
fn peak_jerk_deg_s3(outs: &[(CueOutput, u32)]) -> f64 {
    outs.windows(2)
        .map(|w| {
            ((w[1].0.omega_dot_centrifuge_rad_s2 - w[0].0.omega_dot_centrifuge_rad_s2) / DT)
                .abs()
                .to_degrees()
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_soft_stop_and_resume_mid_pull_keep_every_limit_and_have_no_step() {
    for filter in FilterKind::ALL {
        for platform in ["desdemona", "nastar"] {
            let cfg = CueConfig::preset(platform, *filter).unwrap();
            let cue = Cue::try_build(&cfg, DT).unwrap();
            let base = coham_core::CueState::baseline(&cue);
            let mut stepper = Stepper::new(cue, &cfg, StartState::Baseline, 3.0);
            // 5 s of the pull, the stop for 8 s (the host flies on), the release, 8 s more.
            let stop_at = 500;
            let release_at = 1300;
            let n = 2100;
            let inputs = (1..=n).map(|k| {
                let (nz, stick) = pull(f64::from(k) * DT);
                let flag = if (stop_at..release_at).contains(&k) {
                    INPUT_FLAG_STOP
                } else {
                    0
                };
                (CycleInput::Sample(sample(k, nz, stick, flag)), false)
            });
            let outs = drive(&cfg, &mut stepper, inputs);
            let at = |k: u32| outs[k as usize - 1];
            let name = format!("{platform} {}", filter.name());
            let g_pull = steady_g(&cfg, 7.0, 20.0); // 2.6 G on Desdemona (its arm-rate limit)
                                                    // Cueing the pull when the stop comes.
            assert!(
                (at(stop_at - 1).0.g_sim_g - g_pull).abs() < 0.1,
                "{name}: at the stop {:?}",
                at(stop_at - 1)
            );
            assert!(
                at(stop_at).1 & (FLAG_STOP_REQUEST | FLAG_STOPPING) != 0,
                "{name}"
            );
            // Stopped at the baseline, at rest, before the release.
            let stopped = at(release_at - 1);
            assert!(
                stopped.1 & FLAG_STOPPED != 0,
                "{name}: not stopped {:#x}",
                stopped.1
            );
            assert!(at_rest(&stopped.0, base.yaw.x), "{name}");
            assert!(
                (stopped.0.g_sim_g - 1.4).abs() < 0.01,
                "{name}: {} G",
                stopped.0.g_sim_g
            );
            // The first stopped sample comes within the ramp and the settling (3 s + 2 s).
            let first_stopped = outs.iter().position(|o| o.1 & FLAG_STOPPED != 0).unwrap() as u32;
            assert!(
                first_stopped + 1 - stop_at <= 500,
                "{name}: {first_stopped}"
            );
            // Resuming, then following the host again: the same commands as a cueing that
            // never stopped would give once the ramp and the filters' memory are past.
            assert!(at(release_at).1 & FLAG_RESUMING != 0, "{name}");
            let end = at(n);
            assert_eq!(
                end.1 & (FLAG_RESUMING | FLAG_STOPPING | FLAG_STOPPED),
                0,
                "{name}"
            );
            assert!(
                (end.0.g_sim_g - g_pull).abs() < 0.05,
                "{name}: back at the pull ({g_pull} G), {:?}",
                end.0
            );
            // The arm's acceleration has no step in the stop and the resume either (Desdemona
            // has no jerk limit: a stepped input would step it by up to 45 deg/s^2 in one
            // sample, 4500 deg/s^3): bounded by the ramp, well below that.
            let window = &outs[stop_at as usize - 1..];
            let jerk = peak_jerk_deg_s3(window);
            assert!(
                jerk < 0.05 * cfg.platform.yaw_acc_max_deg_s2 / DT,
                "{name}: {jerk} deg/s^3"
            );
        }
    }
}

#[test]
fn a_host_already_at_9_g_gets_no_step_at_the_start() {
    for filter in FilterKind::ALL {
        let cfg = CueConfig::preset("desdemona", *filter).unwrap();
        let cue = Cue::try_build(&cfg, DT).unwrap();
        let base = coham_core::CueState::baseline(&cue);
        let mut stepper = Stepper::new(cue, &cfg, StartState::Baseline, 3.0);
        let inputs = (1..=1000).map(|k| (CycleInput::Sample(sample(k, 9.0, 0.0, 0)), false));
        let outs = drive(&cfg, &mut stepper, inputs);
        // The first command is the baseline, moved at most one sample at the limits.
        let first = outs[0].0;
        let p = &cfg.platform;
        assert!(
            (first.omega_centrifuge_rad_s - base.yaw.x).abs()
                <= p.yaw_acc_max_deg_s2 * RAD_PER_DEG * DT * (1.0 + 1e-9),
            "{filter:?}: first arm rate {} (baseline {})",
            first.omega_centrifuge_rad_s,
            base.yaw.x
        );
        assert!(
            (first.theta_cabin_rad - base.tilt.x).abs()
                <= p.tilt_rate_max_deg_s * RAD_PER_DEG * DT * (1.0 + 1e-9),
            "{filter:?}"
        );
        assert!(
            outs[0].1 & FLAG_RESUMING != 0,
            "the start is the resume ramp"
        );
        let note = stepper.take_start_note().unwrap();
        assert!(note.ramped, "far from the start state: said");
        assert!(note.trim.0 > note.start.0 + 0.5, "{note:?}");
        // And it gets there: 9 G, or what the platform can reach of it, after the ramp.
        let end = outs.last().unwrap().0;
        let g = steady_g(&cfg, 9.0, 0.0);
        assert!(
            (end.g_sim_g - g).abs() < 0.01,
            "{filter:?}: {} of {g}",
            end.g_sim_g
        );
        assert!(
            peak_jerk_deg_s3(&outs) < 0.05 * p.yaw_acc_max_deg_s2 / DT,
            "{filter:?}"
        );
    }
}

#[test]
fn a_start_at_rest_and_a_start_near_the_baseline() {
    let cfg = CueConfig::preset("desdemona", FilterKind::Coham).unwrap();
    // From rest (the arm stopped), a host at 1 G: the arm spins up within its limits.
    let mut stepper = Stepper::new(
        Cue::try_build(&cfg, DT).unwrap(),
        &cfg,
        StartState::Drive {
            omega_centrifuge_rad_s: 0.0,
            theta_cabin_rad: 0.0,
        },
        3.0,
    );
    let outs = drive(
        &cfg,
        &mut stepper,
        (1..=3000).map(|k| (CycleInput::Sample(sample(k, 1.0, 0.0, 0)), false)),
    );
    assert!(outs[0].0.omega_centrifuge_rad_s < 0.01, "{:?}", outs[0].0);
    assert!((outs.last().unwrap().0.g_sim_g - 1.4).abs() < 0.01);
    // Near the start state (1 G, stick inside the breakout): trimmed as `coham cue` does, no
    // ramp, no note of a far start.
    let mut stepper = Stepper::new(
        Cue::try_build(&cfg, DT).unwrap(),
        &cfg,
        StartState::Baseline,
        3.0,
    );
    let c = stepper
        .step(
            CycleInput::Sample(sample(1, 1.0, 0.3, 0)),
            false,
            0.0,
            &Counters::default(),
        )
        .unwrap();
    assert_eq!(c.packet.status_flags & FLAG_RESUMING, 0);
    assert!(!stepper.take_start_note().unwrap().ramped);
    assert_eq!(
        (c.nz_g, c.stick_pitch_lbf),
        (1.0, 0.3),
        "the host's sample, untouched"
    );
}

#[test]
fn the_watchdog_uses_the_stop_ramp_and_an_operator_stop_holds_over_the_host() {
    let cfg = CueConfig::preset("nastar", FilterKind::CohamSmooth).unwrap();
    let cue = Cue::try_build(&cfg, DT).unwrap();
    let base = coham_core::CueState::baseline(&cue);
    let mut stepper = Stepper::new(cue, &cfg, StartState::Baseline, 2.0);
    // The pull for 6 s, the host silent for 6 s (watchdog cycles), the host back for 6 s of
    // which the first 4 s under an operator stop.
    let inputs = (1..=1800).map(|k| {
        let (nz, stick) = pull(f64::from(k.min(600)) * DT);
        match k {
            1..=600 => (CycleInput::Sample(sample(k, nz, stick, 0)), false),
            601..=1200 => (CycleInput::Watchdog { last_seq: 600 }, false),
            _ => (CycleInput::Sample(sample(k, nz, stick, 0)), k <= 1600),
        }
    });
    let outs = drive(&cfg, &mut stepper, inputs);
    let hold_end = 600 + 50; // fault_hold_s 0.5 s
    assert!(outs[hold_end - 2].1 & FLAG_WATCHDOG != 0);
    assert_eq!(
        outs[hold_end - 2].1 & coham_core::flags::SAFE_RAMP,
        0,
        "holding"
    );
    assert!(
        outs[hold_end].1 & coham_core::flags::SAFE_RAMP != 0,
        "then the ramp"
    );
    let silent_end = outs[1199];
    assert!(silent_end.1 & FLAG_STOPPED != 0 && at_rest(&silent_end.0, base.yaw.x));
    // The host is back, but the operator holds the stop: still stopped.
    assert!(outs[1590].1 & FLAG_STOPPED != 0 && outs[1590].1 & FLAG_WATCHDOG == 0);
    assert!(outs[1610].1 & FLAG_RESUMING != 0, "released");
    let g_pull = steady_g(&cfg, 7.0, 20.0);
    assert!(
        (outs[1799].0.g_sim_g - g_pull).abs() < 0.05,
        "cueing again ({g_pull} G): {:?}",
        outs[1799].0
    );
    // No step in the arm's acceleration: its largest change in a sample stays under a tenth of
    // a step to the limit. (The input conditioning's low-pass rings by a fraction of a percent at
    // the end of the ramp, so the arm, which has no jerk limit on NASTAR, arrives on its target
    // with a small residual acceleration: 5.6 % of a step here, 2.8 % without conditioning.)
    assert!(peak_jerk_deg_s3(&outs[600..]) < 0.1 * cfg.platform.yaw_acc_max_deg_s2 / DT);
}

/// splitmix64, for reproducible shuffles.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

fn bytes(seq: u32) -> [u8; INPUT_LEN] {
    let mut b = [0u8; INPUT_LEN];
    wire::encode_input(&sample(seq, 1.0, 0.0, 0), &mut b);
    b
}

/// The attack's finding: reordered bursts of 9 or more packets were taken for a host restart
/// (40 false resyncs in 300 shuffled windows). Now: 300 windows of 9 to 60 packets, each
/// shuffled, never resync, and the core is never stepped on an older sample.
#[test]
fn reordered_bursts_are_not_restarts() {
    let (mut gate, c) = (Gate::default(), Counters::default());
    let mut rng = Rng(21);
    let mut seq = 0u32;
    let mut last_admitted = 0u32;
    for _ in 0..300 {
        let len = 9 + (rng.next() % 52) as u32;
        let mut window: Vec<u32> = (seq + 1..=seq + len).collect();
        for i in (1..window.len()).rev() {
            window.swap(i, (rng.next() % (i as u64 + 1)) as usize);
        }
        for s in window {
            if let Some(Admitted::Sample { packet, .. }) = gate.admit(&bytes(s), &c) {
                assert!(packet.seq > last_admitted, "stepped on an older sample");
                last_admitted = packet.seq;
            }
        }
        seq += len;
    }
    let s = c.snapshot();
    assert_eq!(s.resyncs, 0, "{s}");
    assert_eq!(s.valid + s.out_of_order, u64::from(seq), "{s}");
    // A delayed block (packets 101-120 behind 121, in order) is late, not a restart.
    let (mut gate, c) = (Gate::default(), Counters::default());
    for s in (1..=100).chain([121]).chain(101..=120) {
        gate.admit(&bytes(s), &c);
    }
    assert_eq!((c.snapshot().resyncs, c.snapshot().out_of_order), (0, 20));
}
