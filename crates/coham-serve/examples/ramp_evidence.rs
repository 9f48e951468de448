//! `make bench-ramp`: the evidence the soft stop's ramp is chosen on (`docs/protocol.md`, "Why
//! this ramp"). A stop from a sustained pull and a resume into one, for every filter on each
//! platform preset, with the input stepped to the safe one (what the core's own fault handling
//! does after its hold), ramped linearly, or ramped with the smooth weight `3 s^2 - 2 s^3`
//! (the server's), over 1-5 s. Printed per case: the largest change of cabin rate in one sample
//! as a fraction of what the tilt-acceleration limit allows (<= 1: no step in rate), the peak
//! arm jerk, the share of samples at an acceleration or jerk limit, the peak |mismatch|, the
//! peak cross-coupling |Omega theta_dot| and the time to settle at the baseline.
//! Usage: `cargo run --release -p coham-serve --example ramp_evidence [-- --csv]`.

use coham_core::{flags, Cue, CueConfig, CueInput, CueState, FilterKind, RAD_PER_DEG};
use coham_serve::supervisor::{at_rest, weight};

#[derive(Clone, Copy, PartialEq)]
enum Shape {
    Step,
    Linear,
    Smooth,
}

struct Measure {
    rate_step: f64,
    jerk_deg_s3: f64,
    at_limit: f64,
    mismatch_deg: f64,
    coriolis_deg_s2: f64,
    settle_s: f64,
}

/// Drive `cue` from `from` to `to` (inputs) with `shape` over `ramp_s`, starting trimmed on
/// `from`, for 30 s after the ramp begins.
fn run(cfg: &CueConfig, from: CueInput, to: CueInput, shape: Shape, ramp_s: f64) -> Measure {
    let dt = 0.01;
    let cue = Cue::try_build(cfg, dt).unwrap();
    let mut st = CueState::trimmed(&cue, from);
    let target = CueState::trimmed(&cue, to);
    let acc_dt = cfg.platform.tilt_acc_max_deg_s2 * RAD_PER_DEG * dt;
    let (mut prev_rate, mut prev_wdot) = (0.0, 0.0);
    let mut m = Measure {
        rate_step: 0.0,
        jerk_deg_s3: 0.0,
        at_limit: 0.0,
        mismatch_deg: 0.0,
        coriolis_deg_s2: 0.0,
        settle_s: f64::NAN,
    };
    let n = 3000;
    let mut limited = 0;
    for k in 0..n {
        let s = (f64::from(k + 1) * dt / ramp_s).min(1.0);
        let w = match shape {
            Shape::Step => 1.0,
            Shape::Linear => s,
            Shape::Smooth => weight(s),
        };
        let input = CueInput {
            nz_g: from.nz_g + w * (to.nz_g - from.nz_g),
            stick_pitch_lbf: from.stick_pitch_lbf + w * (to.stick_pitch_lbf - from.stick_pitch_lbf),
        };
        let o = cue.step(&mut st, input);
        m.rate_step = m
            .rate_step
            .max((o.cabin_rate_rad_s - prev_rate).abs() / acc_dt);
        m.jerk_deg_s3 = m.jerk_deg_s3.max(
            ((o.omega_dot_centrifuge_rad_s2 - prev_wdot) / dt)
                .abs()
                .to_degrees(),
        );
        (prev_rate, prev_wdot) = (o.cabin_rate_rad_s, o.omega_dot_centrifuge_rad_s2);
        if o.flags & (flags::TILT_ACC_LIMIT | flags::YAW_ACC_LIMIT | flags::YAW_JERK_LIMIT) != 0 {
            limited += 1;
        }
        m.mismatch_deg = m.mismatch_deg.max(o.mismatch_rad.abs().to_degrees());
        m.coriolis_deg_s2 = m.coriolis_deg_s2.max(o.coriolis_rad_s2.abs().to_degrees());
        let settled = at_rest(&o, target.yaw.x);
        if settled && m.settle_s.is_nan() && s >= 1.0 {
            m.settle_s = f64::from(k + 1) * dt;
        } else if !settled {
            m.settle_s = f64::NAN;
        }
    }
    m.at_limit = f64::from(limited) / f64::from(n);
    m
}

fn main() {
    let csv = std::env::args().any(|a| a == "--csv");
    let safe = CueInput::SAFE;
    let pull = CueInput {
        nz_g: 7.0,
        stick_pitch_lbf: 20.0,
    };
    if csv {
        println!("platform,filter,case,shape,ramp_s,rate_step,jerk_deg_s3,at_limit,mismatch_deg,coriolis_deg_s2,settle_s");
    } else {
        println!(
            "{:<11} {:<13} {:<6} {:<7} {:>5} | {:>9} {:>10} {:>8} {:>9} {:>10} {:>8}",
            "platform",
            "filter",
            "case",
            "shape",
            "ramp",
            "rate step",
            "jerk deg/s3",
            "at limit",
            "mismatch",
            "coriolis",
            "settle s"
        );
    }
    for platform in ["desdemona", "nastar"] {
        for filter in FilterKind::ALL {
            let cfg = CueConfig::preset(platform, *filter).unwrap();
            for (case, from, to) in [("stop", pull, safe), ("resume", safe, pull)] {
                for (shape, name) in [
                    (Shape::Step, "step"),
                    (Shape::Linear, "linear"),
                    (Shape::Smooth, "smooth"),
                ] {
                    for ramp_s in [1.0, 2.0, 3.0, 5.0] {
                        if shape == Shape::Step && ramp_s > 1.0 {
                            continue;
                        }
                        let m = run(&cfg, from, to, shape, ramp_s);
                        let ramp = if shape == Shape::Step { 0.0 } else { ramp_s };
                        if csv {
                            println!(
                                "{platform},{},{case},{name},{ramp},{:.3},{:.1},{:.3},{:.2},{:.2},{:.2}",
                                filter.name(), m.rate_step, m.jerk_deg_s3, m.at_limit,
                                m.mismatch_deg, m.coriolis_deg_s2, m.settle_s
                            );
                        } else {
                            println!(
                                "{platform:<11} {:<13} {case:<6} {name:<7} {ramp:>5.0} | {:>9.3} {:>10.1} {:>8.3} {:>9.2} {:>10.2} {:>8.2}",
                                filter.name(), m.rate_step, m.jerk_deg_s3, m.at_limit,
                                m.mismatch_deg, m.coriolis_deg_s2, m.settle_s
                            );
                        }
                    }
                }
            }
        }
    }
}
