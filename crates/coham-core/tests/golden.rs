//! Core against the independent numpy/scipy reference (`tools/gen_golden.py`).

mod common;

use coham_core::filters::FilterKind;
use coham_core::holly::head_angular_acc_rad_s2;
use coham_core::kinematics as kin;
use coham_core::lookup::deviation_rad;
use coham_core::lowpass::{Lp2, Lp2Config, Lp2State};
use coham_core::{
    gscale, stick, Cue, CueConfig, CueInput, CueState, PlatformConfig, COLUMNS, DEG_PER_RAD,
    RAD_PER_DEG,
};
use common::{assert_close, toml_numbers, Csv};

#[test]
fn omega_for_g_and_theta_true() {
    let c = Csv::read("omega_for_g.csv");
    for i in 0..c.rows {
        let (g, r) = (c.col("g_level_g")[i], c.col("radius_m")[i]);
        let w = kin::omega_for_g_rad_s(g, r);
        assert!(
            (w - c.col("omega_rad_s")[i]).abs() < 1e-12,
            "row {i}: omega"
        );
        let th = kin::theta_true_rad(kin::radial_acc_m_s2(w, r)) * DEG_PER_RAD;
        assert!(
            (th - c.col("theta_true_deg")[i]).abs() < 1e-10,
            "row {i}: theta"
        );
    }
}

#[test]
fn kinematics_grid_with_tangential_acceleration() {
    let c = Csv::read("kinematics_grid.csv");
    for i in 0..c.rows {
        let r = c.col("radius_m")[i];
        let a_r = kin::radial_acc_m_s2(c.col("omega_rad_s")[i], r);
        let a_t = kin::tangential_acc_m_s2(c.col("omega_dot_rad_s2")[i], r);
        assert!(
            (kin::g_level_g(a_t, a_r) - c.col("g_level_g")[i]).abs() < 1e-12,
            "row {i}: G"
        );
        assert!(
            (kin::theta_true_rad(a_r) * DEG_PER_RAD - c.col("theta_true_deg")[i]).abs() < 1e-10
        );
        let mis = kin::a_t_misalignment_rad(a_t, a_r) * DEG_PER_RAD;
        assert!(
            (mis - c.col("a_t_misalignment_deg")[i]).abs() < 1e-10,
            "row {i}: a_t misalignment"
        );
        // arccos near 1 loses digits: 1e-6 deg is the conditioning of acos at GIA ~ g.
        let tilt = kin::gia_tilt_rad(a_t, a_r) * DEG_PER_RAD;
        assert!(
            (tilt - c.col("gia_tilt_deg")[i]).abs() < 1e-6,
            "row {i}: GIA tilt"
        );
    }
}

#[test]
fn lp2_matches_scipy_cont2discrete_and_dlsim() {
    let c = Csv::read("lp2_step.csv");
    let cfg = toml_numbers("lp2_step.toml");
    for tag in ["0p5", "1", "2"] {
        let lp = Lp2::try_build(
            &Lp2Config {
                damping: cfg[&format!("zeta_{tag}.damping")],
                natural_freq_rad_s: 1.0,
            },
            cfg["dt_s"],
        )
        .unwrap();
        // The discretisation itself, against scipy's cont2discrete (written in the TOML).
        let want_ad = (0..4).map(|i| cfg[&format!("zeta_{tag}.ad.{i}")]);
        for (got, want) in lp.ad.iter().flatten().zip(want_ad) {
            assert!(
                (got - want).abs() < 1e-14,
                "zeta {tag}: Ad {got} vs scipy {want}"
            );
        }
        for (i, got) in lp.bd.iter().enumerate() {
            let want = cfg[&format!("zeta_{tag}.bd.{i}")];
            assert!(
                (got - want).abs() < 1e-14,
                "zeta {tag}: Bd {got} vs scipy {want}"
            );
        }
        let mut st = Lp2State::steady(0.0);
        let y: Vec<f64> = c.col("u").iter().map(|&u| lp.step(&mut st, u)).collect();
        // Same ZOH maths by two routes (closed-form 2x2 expm vs scipy's expm): 1e-12 of a unit step.
        assert_close(
            "lp2",
            &format!("y_zeta_{tag}"),
            c.col("t_s"),
            &y,
            c.col(&format!("y_zeta_{tag}")),
            1e-12,
        );
    }
}

#[test]
fn dynamic_lookup_and_stick_law() {
    let c = Csv::read("lookup.csv");
    for i in 0..c.rows {
        let (u, _) = deviation_rad(
            c.col("g_act_g")[i],
            1.4,
            c.col("g_max_g")[i],
            5.0 * RAD_PER_DEG,
        );
        assert!(
            (u * DEG_PER_RAD - c.col("u_coham_deg")[i]).abs() < 1e-12,
            "lookup row {i}"
        );
    }
    let s = Csv::read("stick_law.csv");
    let (law, scale) = (stick::default_table(), gscale::default_table());
    for i in 0..s.rows {
        let f = s.col("stick_pitch_lbf")[i];
        assert!((stick::nz_incremental_g(&law, f) - s.col("nz_incremental_g")[i]).abs() < 1e-12);
        assert!((stick::g_lead_g(&law, &scale, f) - s.col("g_lead_g")[i]).abs() < 1e-12);
    }
}

#[test]
fn holly_terms() {
    let c = Csv::read("holly.csv");
    for i in 0..c.rows {
        let a = head_angular_acc_rad_s2(
            c.col("theta_deg")[i] * RAD_PER_DEG,
            c.col("theta_dot_deg_s")[i] * RAD_PER_DEG,
            c.col("theta_ddot_deg_s2")[i] * RAD_PER_DEG,
            c.col("omega_rad_s")[i],
            c.col("omega_dot_rad_s2")[i],
        );
        for (k, name) in ["alpha_x_deg_s2", "alpha_y_deg_s2", "alpha_z_deg_s2"]
            .iter()
            .enumerate()
        {
            assert!(
                (a[k] * DEG_PER_RAD - c.col(name)[i]).abs() < 1e-10,
                "row {i}: {name}"
            );
        }
    }
}

/// Replays `cue_pulls[_<platform>]_<filter>.csv` through `filter` on the
/// `platform` preset at the time step of the case's `toml` file.
fn run_case(filter: FilterKind, platform: &str, toml: &str) -> (Csv, Vec<coham_core::CueOutput>) {
    let file = match platform {
        "ideal" => format!("cue_pulls_{}.csv", filter.name()),
        p => format!("cue_pulls_{p}_{}.csv", filter.name()),
    };
    let c = Csv::read(&file);
    let cfg = toml_numbers(toml);
    let mut config = CueConfig {
        filter,
        platform: PlatformConfig::preset(platform).unwrap(),
        ..CueConfig::default()
    };
    // The case's own `[coham]` and `[caz]` sections, where it has them, are its config.
    let c_ = &mut config.coham;
    for (key, field) in [
        ("coham.g_floor_g", &mut c_.g_floor_g),
        ("coham.g_low_g", &mut c_.g_low_g),
        ("coham.lp2_damping", &mut c_.lp2_damping),
        (
            "coham.lp2_natural_freq_rad_s",
            &mut c_.lp2_natural_freq_rad_s,
        ),
    ] {
        if let Some(&v) = cfg.get(key) {
            *field = v;
        }
    }
    if cfg.contains_key("caz.g_sim_g.0") {
        let n = (0..)
            .take_while(|i| cfg.contains_key(&format!("caz.g_sim_g.{i}")))
            .count();
        let x: Vec<f64> = (0..n).map(|i| cfg[&format!("caz.g_sim_g.{i}")]).collect();
        let y: Vec<f64> = (0..n)
            .map(|i| cfg[&format!("caz.half_width_deg.{i}")])
            .collect();
        config.caz.table = coham_core::Table::try_new(&x, &y, "caz").unwrap();
    }
    let cue = Cue::try_build(&config, cfg["dt_s"]).unwrap();
    let inputs: Vec<CueInput> = (0..c.rows)
        .map(|i| CueInput {
            nz_g: c.col("nz_g")[i],
            stick_pitch_lbf: c.col("stick_pitch_lbf")[i],
        })
        .collect();
    let mut st = CueState::trimmed(&cue, inputs[0]);
    let mut out = vec![coham_core::CueOutput::default(); inputs.len()];
    cue.block(&mut st, &inputs, &mut out);
    (c, out)
}

/// Each `(column, tolerance)`: the core's output, in the column's edge units (the core's own
/// column table), against the reference file's column of that name.
fn assert_columns(case: &str, c: &Csv, out: &[coham_core::CueOutput], checks: &[(&str, f64)]) {
    let t = c.col("t_s");
    for &(name, tol) in checks {
        let col = COLUMNS
            .iter()
            .find(|k| k.name == name)
            .unwrap_or_else(|| panic!("no output column {name}"));
        let got: Vec<f64> = out.iter().map(|o| (col.get)(o) * col.scale).collect();
        assert_close(case, name, t, &got, c.col(name), tol);
    }
}

#[test]
fn rocket_man_and_coham_match_reference_on_pull_sequence() {
    let tol = toml_numbers("cue_pulls.toml");
    for (filter, platform) in [
        (FilterKind::RocketMan, "ideal"),
        (FilterKind::Coham, "ideal"),
        (FilterKind::RocketMan, "desdemona"),
        (FilterKind::Coham, "desdemona"),
    ] {
        let (c, out) = run_case(filter, platform, "cue_pulls.toml");
        let case = &format!("{} on {platform}", filter.name());
        let (ta, tr, tq) = (
            tol["tolerance_deg"],
            tol["tolerance_deg_s"],
            tol["tolerance_deg_s2"],
        );
        let mut checks = vec![
            ("g_sim_g", 1e-12),
            ("omega_centrifuge_rad_s", 1e-12),
            ("theta_true_deg", ta),
            ("theta_cabin_deg", ta),
            ("mismatch_deg", ta),
            ("cabin_rate_deg_s", tr),
            ("cabin_acc_deg_s2", tq),
            ("alpha_x_deg_s2", tq),
            ("alpha_y_deg_s2", tq),
            ("alpha_z_deg_s2", tq),
            ("coriolis_deg_s2", tr),
        ];
        if filter == FilterKind::Coham {
            checks.extend([
                ("g_lead_g", 1e-12),
                ("g_max_unf_g", 1e-12),
                ("g_max_filt_g", 1e-12),
                ("u_cmd_deg", ta),
            ]);
        }
        assert_columns(case, &c, &out, &checks);
    }
}

/// coham-smooth (ideal, Desdemona) and predictive (Desdemona) against their independent Python
/// references (tools/reference_smooth.py; tools/reference_predictive.py, whose horizon problems
/// Clarabel solves). Each case must exercise what it tests: the guard on Desdemona.
#[test]
fn new_filters_match_their_references() {
    let cfg = toml_numbers("cue_pulls_new_filters.toml");
    for (filter, platform, prefix) in [
        (FilterKind::CohamSmooth, "ideal", "smooth"),
        (FilterKind::CohamSmooth, "desdemona", "smooth"),
        (FilterKind::Predictive, "desdemona", "predictive"),
    ] {
        let (c, out) = run_case(filter, platform, "cue_pulls_new_filters.toml");
        let case = &format!("{} on {platform}", filter.name());
        let (td, tr, ta) = (
            cfg[&format!("{prefix}_tolerance_deg")],
            cfg[&format!("{prefix}_tolerance_deg_s")],
            cfg[&format!("{prefix}_tolerance_deg_s2")],
        );
        assert_columns(
            case,
            &c,
            &out,
            &[
                ("theta_cmd_deg", td),
                ("theta_cabin_deg", td),
                ("mismatch_deg", td),
                ("cabin_rate_deg_s", tr),
                ("cabin_acc_deg_s2", ta),
                ("coriolis_deg_s2", tr),
            ],
        );
        if platform == "desdemona" {
            let guarded = out
                .iter()
                .filter(|o| o.flags & coham_core::flags::TUBE_GUARD != 0)
                .count();
            // predictive's plan keeps to the tube itself; its guard acts where the forecast is off.
            let least = if filter == FilterKind::Predictive {
                1
            } else {
                10
            };
            assert!(
                guarded >= least,
                "{case}: the case must exercise the tube guard ({guarded} samples)"
            );
        }
    }
}
