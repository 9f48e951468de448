//! Per-step latency of every filter, through the Rust core and through the C ABI
//! (`coham_cue_step`), at 100 Hz and 1 kHz: p50, p99, p99.9 and max over a 10 min canyon-like
//! pull pattern, each step timed on its own (`std::time::Instant`, ~20 ns resolution here).
//! The p99 of `predictive` is its replanning step: it replans every 50 ms.
//!
//! Run: `cargo bench -p coham-capi --bench latency` (`make bench-latency`).

use coham::{
    coham_config_default, coham_config_set_choice, coham_cue_init, coham_cue_step, CohamConfig,
    CohamCue, CohamOutput, CohamResult,
};
use coham_core::{Cue, CueConfig, CueInput, CueState, FilterKind};
use std::ffi::CString;
use std::hint::black_box;
use std::time::Instant;

fn pull_pattern(n: usize, dt_s: f64) -> Vec<CueInput> {
    // Pulls of 3-7 G every 12 s with 1.2 s onsets, the stick leading Nz by ~0.3 s.
    (0..n)
        .map(|k| {
            let t = k as f64 * dt_s;
            let cycle = (t / 12.0) as usize;
            let peak = [3.0, 5.0, 7.0, 4.0][cycle % 4];
            let ramp = |tt: f64| -> f64 {
                let x = ((tt % 12.0) - 1.0).clamp(0.0, 1.2) / 1.2;
                let y = (((tt % 12.0) - 5.0).clamp(0.0, 1.2)) / 1.2;
                0.5 * (1.0 - (core::f64::consts::PI * x).cos())
                    * 0.5
                    * (1.0 + (core::f64::consts::PI * y).cos())
            };
            let shape_stick = ramp(t + 0.3);
            CueInput {
                nz_g: 1.0 + (peak - 1.0) * ramp(t),
                stick_pitch_lbf: 2.0 + 3.75 * (peak - 1.0) * shape_stick,
            }
        })
        .collect()
}

fn percentiles(mut ns: Vec<u64>) -> [f64; 4] {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() as f64 - 1.0) * q) as usize] as f64 / 1e3;
    [
        at(0.5),
        at(0.99),
        at(0.999),
        *ns.last().unwrap() as f64 / 1e3,
    ]
}

fn main() {
    println!("| filter | rate | path | p50 [us] | p99 [us] | p99.9 [us] | max [us] |");
    println!("|---|---|---|---|---|---|---|");
    for &filter in FilterKind::ALL {
        for dt_s in [0.01, 0.001] {
            let n = (600.0 / dt_s) as usize;
            let inputs = pull_pattern(n, dt_s);
            // Core.
            let cue = Cue::try_build(
                &CueConfig {
                    filter,
                    ..CueConfig::default()
                },
                dt_s,
            )
            .unwrap();
            let mut st = CueState::trimmed(&cue, inputs[0]);
            let mut ns = Vec::with_capacity(n);
            for i in &inputs {
                let t0 = Instant::now();
                black_box(cue.step(&mut st, black_box(*i)));
                ns.push(t0.elapsed().as_nanos() as u64);
            }
            let p = percentiles(ns);
            let hz = (1.0 / dt_s).round();
            println!(
                "| {} | {hz} Hz | core | {:.2} | {:.2} | {:.2} | {:.1} |",
                filter.name(),
                p[0],
                p[1],
                p[2],
                p[3]
            );
            // C ABI.
            let mut cfg: Box<CohamConfig> = Box::new(unsafe { std::mem::zeroed() });
            let mut c: Box<CohamCue> = Box::new(unsafe { std::mem::zeroed() });
            let (plat, name) = (
                CString::new("desdemona").unwrap(),
                CString::new(filter.name()).unwrap(),
            );
            let field = CString::new("filter").unwrap();
            unsafe {
                assert_eq!(
                    coham_config_default(
                        &mut *cfg,
                        std::mem::size_of::<CohamConfig>(),
                        plat.as_ptr(),
                        name.as_ptr()
                    ),
                    CohamResult::CohamOk
                );
                assert_eq!(
                    coham_config_set_choice(&mut *cfg, field.as_ptr(), name.as_ptr()),
                    CohamResult::CohamOk
                );
                let r = coham_cue_init(
                    &mut *c,
                    std::mem::size_of::<CohamCue>(),
                    &*cfg,
                    dt_s,
                    inputs[0].nz_g,
                    inputs[0].stick_pitch_lbf,
                    std::ptr::null_mut(),
                    0,
                );
                assert_eq!(r, CohamResult::CohamOk);
            }
            let mut out = CohamOutput::default();
            let mut ns = Vec::with_capacity(n);
            for i in &inputs {
                let t0 = Instant::now();
                let r = unsafe {
                    coham_cue_step(
                        &mut *c,
                        black_box(i.nz_g),
                        black_box(i.stick_pitch_lbf),
                        &mut out,
                    )
                };
                ns.push(t0.elapsed().as_nanos() as u64);
                assert_eq!(r, CohamResult::CohamOk);
            }
            black_box(out);
            let p = percentiles(ns);
            println!(
                "| {} | {hz} Hz | C ABI | {:.2} | {:.2} | {:.2} | {:.1} |",
                filter.name(),
                p[0],
                p[1],
                p[2],
                p[3]
            );
        }
    }
}
