//! predictive's horizon solver (`coham_core::filters::predictive::qp`, a Riccati interior point)
//! against the Clarabel crate (a general conic interior point, sparse LDL) on the same problems:
//! the horizon problems `predictive` solves while cueing a 10 min pull pattern at 120 Hz on
//! Desdemona's limits. Reports solve times (median, p99, max) and how far the two solutions are
//! apart (objective, plan). Run: `cargo run --release` in this folder (`make bench-solvers`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SupportedConeT, ZeroConeT,
};
use coham_core::filters::predictive::qp::{self, Iterates, Problem, Settings, Workspace};
use coham_core::filters::AnyFilterState;
use coham_core::{Cue, CueConfig, CueInput, CueState, FilterKind};
use std::time::Instant;

/// Pulls of 3-7 G every 12 s, 1.2 s onsets, the stick leading `Nz` by 0.3 s.
fn pull_pattern(n: usize, dt_s: f64) -> Vec<CueInput> {
    let ramp = |tt: f64| -> f64 {
        let x = ((tt % 12.0) - 1.0).clamp(0.0, 1.2) / 1.2;
        let y = ((tt % 12.0) - 5.0).clamp(0.0, 1.2) / 1.2;
        0.25 * (1.0 - (std::f64::consts::PI * x).cos()) * (1.0 + (std::f64::consts::PI * y).cos())
    };
    (0..n)
        .map(|k| {
            let t = k as f64 * dt_s;
            let peak = [3.0, 5.0, 7.0, 4.0][(t / 12.0) as usize % 4];
            CueInput {
                nz_g: 1.0 + (peak - 1.0) * ramp(t),
                stick_pitch_lbf: 2.0 + 3.75 * (peak - 1.0) * ramp(t + 0.3),
            }
        })
        .collect()
}

/// The objective at a plan (the tube slack at its optimum), as `tools/reference_predictive.py`.
fn objective(pb: &Problem, a: &[f64], e: &[f64], v: &[f64]) -> f64 {
    let (h, w, m) = (pb.h_s, pb.weights, pb.knots);
    let mut j_sum = 0.0;
    let mut peak = 0.0f64;
    for j in 0..m {
        let ov = pb.omega_rad_s[j] * v[j];
        let s = (e[j].abs() - pb.caz_deg[j]).max(0.0);
        j_sum += h * w.rate * ov * ov
            + w.acc / h * a[j] * a[j]
            + h * w.deviation * (e[j] - pb.u_pref_deg[j]).powi(2)
            + h * (w.tube_linear * s + w.tube_quadratic * s * s);
        peak = peak.max(ov.abs());
    }
    j_sum + w.terminal * (e[m - 1] - pb.u_pref_deg[m - 1]).powi(2) + w.peak * peak
}

/// Column-compressed matrix from triplets (duplicates summed).
fn csc(m: usize, n: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    t.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0usize; n + 1];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::<f64>::new());
    let mut last: Option<(usize, usize)> = None;
    for (r, c, v) in t {
        if last == Some((r, c)) {
            *nzval.last_mut().unwrap() += v;
            continue;
        }
        rowval.push(r);
        nzval.push(v);
        colptr[c + 1] += 1;
        last = Some((r, c));
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The textbook formulation (variables a, e, v, s, p) solved by Clarabel; returns the plan and
/// the solve time alone (setup excluded) [s].
fn clarabel_solve(pb: &Problem) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64, f64) {
    let (m, h, w) = (pb.knots, pb.h_s, pb.weights);
    let (ia, ie, iv, is, ip) = (0, m, 2 * m, 3 * m, 4 * m);
    let n = 4 * m + 1;
    let mut t = Vec::new();
    let mut b = Vec::new();
    for j in 0..m {
        let r = b.len();
        t.push((r, ie + j, 1.0));
        t.push((r, ia + j, -h / 2.0));
        let mut rhs = pb.dtheta_deg[j];
        if j > 0 {
            t.push((r, ie + j - 1, -1.0));
            t.push((r, iv + j - 1, -h));
        } else {
            rhs += pb.e0_deg + h * pb.v0_deg_s;
        }
        b.push(rhs);
        let r = b.len();
        t.push((r, iv + j, 1.0));
        t.push((r, ia + j, -1.0));
        if j > 0 {
            t.push((r, iv + j - 1, -1.0));
            b.push(0.0);
        } else {
            b.push(pb.v0_deg_s);
        }
    }
    let neq = b.len();
    let amax = pb.acc_max_deg_s2 * h;
    for j in 0..m {
        let om = pb.omega_rad_s[j];
        let c = pb.caz_deg[j];
        let rows: [(&[(usize, f64)], f64); 9] = [
            (&[(ia + j, 1.0)], amax),
            (&[(ia + j, -1.0)], amax),
            (&[(iv + j, 1.0)], pb.rate_max_deg_s),
            (&[(iv + j, -1.0)], pb.rate_max_deg_s),
            (&[(ie + j, 1.0), (is + j, -1.0)], c),
            (&[(ie + j, -1.0), (is + j, -1.0)], c),
            (&[(is + j, -1.0)], 0.0),
            (&[(iv + j, om), (ip, -1.0)], 0.0),
            (&[(iv + j, -om), (ip, -1.0)], 0.0),
        ];
        for (entries, rhs) in rows {
            let r = b.len();
            for &(col, v) in entries {
                t.push((r, col, v));
            }
            b.push(rhs);
        }
    }
    let a_mat = csc(b.len(), n, t);
    let mut pt = Vec::new();
    let mut q = vec![0.0; n];
    for j in 0..m {
        let om = pb.omega_rad_s[j];
        pt.push((iv + j, iv + j, 2.0 * h * w.rate * om * om));
        pt.push((ia + j, ia + j, 2.0 * w.acc / h));
        pt.push((
            ie + j,
            ie + j,
            2.0 * h * w.deviation + if j == m - 1 { 2.0 * w.terminal } else { 0.0 },
        ));
        pt.push((is + j, is + j, 2.0 * h * w.tube_quadratic));
        q[ie + j] = -2.0 * h * w.deviation * pb.u_pref_deg[j]
            - if j == m - 1 {
                2.0 * w.terminal * pb.u_pref_deg[j]
            } else {
                0.0
            };
        q[is + j] = h * w.tube_linear;
    }
    q[ip] = w.peak;
    let p_mat = csc(n, n, pt);
    let cones: [SupportedConeT<f64>; 2] = [ZeroConeT(neq), NonnegativeConeT(b.len() - neq)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let t_setup = Instant::now();
    let mut solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings).unwrap();
    let setup_s = t_setup.elapsed().as_secs_f64();
    let t0 = Instant::now();
    solver.solve();
    let solve_s = t0.elapsed().as_secs_f64();
    let x = &solver.solution.x;
    (
        x[ia..ia + m].to_vec(),
        x[ie..ie + m].to_vec(),
        x[iv..iv + m].to_vec(),
        solve_s,
        setup_s,
    )
}

fn pct(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let at = |q: f64| v[((v.len() as f64 - 1.0) * q) as usize];
    (at(0.5), at(0.99), *v.last().unwrap())
}

fn main() {
    let dt_s = 1.0 / 120.0;
    let config = CueConfig {
        filter: FilterKind::Predictive,
        ..CueConfig::default()
    };
    let cue = Cue::try_build(&config, dt_s).unwrap();
    let inputs = pull_pattern((600.0 / dt_s) as usize, dt_s);
    let mut st = CueState::trimmed(&cue, inputs[0]);
    let mut problems = Vec::new();
    for i in &inputs {
        cue.step(&mut st, *i);
        if let AnyFilterState::Predictive(ps) = &st.filter {
            if ps.replanned {
                problems.push(ps.problem);
            }
        }
    }
    let (mut t_core, mut t_clar, mut t_clar_setup) = (Vec::new(), Vec::new(), Vec::new());
    let (mut worst_obj, mut worst_e) = (0.0f64, 0.0f64);
    let mut iters = Vec::new();
    for pb in &problems {
        let mut it = Iterates::ZERO;
        let mut ws = Workspace::new();
        let t0 = Instant::now();
        let out = qp::solve(pb, &Settings::default(), &mut it, &mut ws);
        t_core.push(t0.elapsed().as_secs_f64());
        iters.push(out.iterations as f64);
        let (a, e, v, solve_s, setup_s) = clarabel_solve(pb);
        t_clar.push(solve_s);
        t_clar_setup.push(solve_s + setup_s);
        let m = pb.knots;
        let ours = objective(pb, &it.a[..m], &it.e[..m], &it.v[..m]);
        let theirs = objective(pb, &a, &e, &v);
        worst_obj = worst_obj.max((ours - theirs).abs() / theirs.abs().max(1.0));
        for j in 0..m {
            worst_e = worst_e.max((it.e[j] - e[j]).abs());
        }
    }
    let us = |(a, b, c): (f64, f64, f64)| (a * 1e6, b * 1e6, c * 1e6);
    let (c50, c99, cmax) = us(pct(t_core));
    let (k50, k99, kmax) = us(pct(t_clar));
    let (s50, s99, smax) = us(pct(t_clar_setup));
    let (i50, i99, imax) = pct(iters);
    println!(
        "{} horizon problems ({} knots) from 10 min of pulls at 120 Hz on Desdemona",
        problems.len(),
        problems[0].knots
    );
    println!("| solver | median [us] | p99 [us] | max [us] |");
    println!("|---|---|---|---|");
    println!("| core (Riccati interior point), {i50:.0} / {i99:.0} / {imax:.0} iterations | {c50:.1} | {c99:.1} | {cmax:.1} |");
    println!("| Clarabel 0.11, solve only | {k50:.1} | {k99:.1} | {kmax:.1} |");
    println!("| Clarabel 0.11, setup and solve | {s50:.1} | {s99:.1} | {smax:.1} |");
    println!("largest difference: objective {worst_obj:.2e} (relative), deviation plan {worst_e:.2e} deg");
}
