//! Criterion benchmarks: one `Cue::step`, and a 1 kHz block (1 h = 3.6 M samples for Rocket Man
//! and COHAM; 10 min for coham-smooth and predictive), as ns/sample. Fixed, deterministic input: a
//! repeating 3-7 G pull pattern (no random numbers). Per-step latency percentiles (p99) are in
//! `crates/coham-capi/benches/latency.rs`.

use coham_core::{Cue, CueConfig, CueInput, CueOutput, CueState, FilterKind};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::hint::black_box;

fn pull_pattern(n: usize, dt_s: f64) -> Vec<CueInput> {
    (0..n)
        .map(|k| {
            let t = k as f64 * dt_s;
            let phase = (t % 20.0) / 20.0;
            let peak = 3.0 + 4.0 * ((t / 20.0) as usize % 2) as f64;
            let s = (phase * core::f64::consts::PI).sin().powi(4);
            CueInput {
                nz_g: 1.0 + (peak - 1.0) * s,
                stick_pitch_lbf: 2.0 + 3.5 * (peak - 1.0) * s,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let dt_s = 1e-3;
    for &filter in FilterKind::ALL {
        let cue = Cue::try_build(
            &CueConfig {
                filter,
                ..CueConfig::default()
            },
            dt_s,
        )
        .unwrap();
        let n = match filter {
            FilterKind::RocketMan | FilterKind::Coham => 3_600_000,
            _ => 600_000,
        };
        let inputs = pull_pattern(n, dt_s);

        let mut g = c.benchmark_group(format!("{}_step", filter.name()));
        g.throughput(Throughput::Elements(1));
        let mut st = CueState::baseline(&cue);
        let mut k = 0usize;
        g.bench_function("one_sample", |b| {
            b.iter(|| {
                k += 1;
                if k == inputs.len() {
                    k = 0;
                }
                black_box(cue.step(&mut st, black_box(inputs[k])))
            })
        });
        g.finish();

        let mut g = c.benchmark_group(format!("{}_block_1khz", filter.name()));
        g.throughput(Throughput::Elements(inputs.len() as u64));
        g.sample_size(10);
        let mut outputs = vec![CueOutput::default(); inputs.len()];
        g.bench_function(format!("{n}_samples"), |b| {
            b.iter_batched(
                || CueState::baseline(&cue),
                |mut st| {
                    cue.block(&mut st, black_box(&inputs), &mut outputs);
                    black_box(outputs[outputs.len() - 1])
                },
                BatchSize::SmallInput,
            )
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
