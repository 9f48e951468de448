//! A fixed run of 200 000 steps of one filter (1 kHz, Desdemona, the benchmark's pull pattern),
//! for deterministic instruction counts under `valgrind --tool=callgrind` (`make
//! bench-instructions`): a shared VM's timings spread +-10 %, instruction counts do not.
//! Usage: `steps FILTER` (a name of the filter registry); `steps --names` lists the names.

use coham_core::{Cue, CueConfig, CueInput, CueState, FilterKind};
use std::hint::black_box;
fn main() {
    let name = std::env::args().nth(1).unwrap();
    if name == "--names" {
        println!("{}", FilterKind::NAMES.join(" "));
        return;
    }
    let filter = FilterKind::from_name(&name).unwrap();
    let cue = Cue::try_build(
        &CueConfig {
            filter,
            ..CueConfig::default()
        },
        1e-3,
    )
    .unwrap();
    let mut st = CueState::baseline(&cue);
    let n = 200_000;
    let mut acc = 0.0;
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let phase = (t % 20.0) / 20.0;
        let peak = 3.0 + 4.0 * ((t / 20.0) as usize % 2) as f64;
        let s = (phase * core::f64::consts::PI).sin().powi(4);
        let o = cue.step(
            &mut st,
            black_box(CueInput {
                nz_g: 1.0 + (peak - 1.0) * s,
                stick_pitch_lbf: 2.0 + 3.5 * (peak - 1.0) * s,
            }),
        );
        acc += o.theta_cabin_rad;
    }
    println!("{acc}");
}
