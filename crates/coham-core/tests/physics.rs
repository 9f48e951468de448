//! Physics and property tests of the whole cueing path.

use coham_core::filters::FilterKind;
use coham_core::{
    flags, CohamConfig, CohamSmoothConfig, Cue, CueConfig, CueInput, CueState, PlatformConfig,
    PredictiveConfig, COLUMNS, DEG_PER_RAD, RAD_PER_DEG,
};
use proptest::prelude::*;

fn cue(filter: FilterKind, platform: PlatformConfig) -> Cue {
    Cue::try_build(
        &CueConfig {
            filter,
            platform,
            ..CueConfig::default()
        },
        0.01,
    )
    .unwrap()
}

#[test]
fn baseline_rm_44_4_deg_and_coham_49_4_deg_with_zero_rate() {
    // docs/physics.md §3: at the 1.4 G baseline RM sits at 44.42 deg and COHAM 5 deg beyond, 49.4 deg.
    for (filter, theta) in [(FilterKind::RocketMan, 44.415), (FilterKind::Coham, 49.415)] {
        let c = cue(filter, PlatformConfig::desdemona());
        let mut st = CueState::baseline(&c);
        for _ in 0..500 {
            let o = c.step(&mut st, CueInput::SAFE);
            assert!(
                (o.g_sim_g - 1.4).abs() < 1e-12,
                "level flight reads the 1.4 G baseline"
            );
            assert!(
                (o.theta_cabin_rad * DEG_PER_RAD - theta).abs() < 1e-3,
                "{filter:?}: {}",
                o.theta_cabin_rad * DEG_PER_RAD
            );
            assert_eq!(
                o.cabin_rate_rad_s, 0.0,
                "level flight gives zero cabin rate"
            );
            assert_eq!(o.coriolis_rad_s2, 0.0);
            assert_eq!(
                o.flags & !flags::CAZ_SATURATED,
                0,
                "no limit or fault flags in level flight"
            );
        }
    }
}

#[test]
fn coham_ends_5_deg_short_at_a_sustained_peak() {
    let c = cue(FilterKind::Coham, PlatformConfig::desdemona());
    let mut st = CueState::baseline(&c);
    let mut o = c.step(&mut st, CueInput::SAFE);
    for _ in 0..3000 {
        o = c.step(
            &mut st,
            CueInput {
                nz_g: 5.0,
                stick_pitch_lbf: 17.0,
            },
        ); // 5 G hold
    }
    assert!((o.g_act_g - 2.2).abs() < 1e-9);
    assert!(
        (o.mismatch_rad * DEG_PER_RAD + 5.0).abs() < 1e-6,
        "mismatch {}",
        o.mismatch_rad * DEG_PER_RAD
    );
}

#[test]
fn faults_are_held_then_ramped_to_the_safe_state() {
    let c = cue(FilterKind::Coham, PlatformConfig::desdemona());
    let pull = CueInput {
        nz_g: 5.0,
        stick_pitch_lbf: 17.0,
    };
    let mut st = CueState::trimmed(&c, pull);
    let before = c.step(&mut st, pull);
    let mut o = before;
    for k in 0..50 {
        o = c.step(
            &mut st,
            CueInput {
                nz_g: f64::NAN,
                stick_pitch_lbf: 17.0,
            },
        );
        assert!(o.flags & flags::INPUT_FAULT != 0);
        assert_eq!(
            o.flags & flags::SAFE_RAMP,
            0,
            "sample {k}: still holding within fault_hold_s"
        );
        // 1e-12 rad: the trimmed LP2 is a fixed point only to rounding.
        assert!(
            (o.theta_cabin_rad - before.theta_cabin_rad).abs() < 1e-12,
            "held"
        );
    }
    let mut last = o;
    for _ in 0..3000 {
        last = c.step(
            &mut st,
            CueInput {
                nz_g: f64::INFINITY,
                stick_pitch_lbf: f64::NAN,
            },
        );
        assert!(last.flags & flags::SAFE_RAMP != 0);
        assert!(last.cabin_rate_rad_s.abs() <= 90.0 * RAD_PER_DEG * (1.0 + 1e-12));
    }
    assert!(
        (last.g_sim_g - 1.4).abs() < 1e-9,
        "ramped to the baseline: {}",
        last.g_sim_g
    );
    let resumed = c.step(&mut st, pull);
    assert_eq!(
        resumed.flags & (flags::INPUT_FAULT | flags::SAFE_RAMP),
        0,
        "resumes on valid input"
    );
}

#[test]
fn config_errors_name_the_field() {
    let mut cfg = CueConfig::default();
    cfg.platform.arm_radius_m = -1.0;
    assert_eq!(
        Cue::try_build(&cfg, 0.01).unwrap_err().field(),
        "platform.arm_radius_m"
    );
    let mut cfg = CueConfig::default();
    cfg.coham.g_floor_g = 1.2;
    assert_eq!(
        Cue::try_build(&cfg, 0.01).unwrap_err().field(),
        "coham.g_floor_g"
    );
    let mut cfg = CueConfig::default();
    cfg.platform.tilt_rate_max_deg_s = f64::NAN;
    assert_eq!(
        Cue::try_build(&cfg, 0.01).unwrap_err().field(),
        "platform.tilt_rate_max_deg_s"
    );
    assert_eq!(
        Cue::try_build(&CueConfig::default(), 0.0)
            .unwrap_err()
            .field(),
        "dt_s"
    );
}

#[test]
fn sample_time_rules_apply_to_the_filter_that_runs() {
    // At 10 Hz the default predictive knots (0.1 s apart) are one sample apart: every filter
    // builds, and coarser sample times still build the filters that do not plan.
    for kind in FilterKind::ALL {
        let cfg = CueConfig {
            filter: *kind,
            ..CueConfig::default()
        };
        assert!(
            Cue::try_build(&cfg, 0.1).is_ok(),
            "{} at 10 Hz",
            kind.name()
        );
    }
    let at = |kind: FilterKind, dt: f64| {
        Cue::try_build(
            &CueConfig {
                filter: kind,
                ..CueConfig::default()
            },
            dt,
        )
    };
    assert!(at(FilterKind::RocketMan, 0.5).is_ok());
    assert_eq!(
        at(FilterKind::Predictive, 0.5).unwrap_err().field(),
        "predictive.knots"
    );
    // Knots more than 0.2 s apart (the tube is enforced at the knots) and iteration caps above
    // 100 are refused, whichever filter runs.
    let mut cfg = CueConfig::default();
    (cfg.predictive.horizon_s, cfg.predictive.knots) = (8.0, 4.0);
    assert_eq!(
        Cue::try_build(&cfg, 0.01).unwrap_err().field(),
        "predictive.knots"
    );
    let mut cfg = CueConfig::default();
    cfg.predictive.max_iterations = 1000.0;
    assert_eq!(
        Cue::try_build(&cfg, 0.01).unwrap_err().field(),
        "predictive.max_iterations"
    );
    cfg.predictive.max_iterations = 40.5;
    assert_eq!(
        Cue::try_build(&cfg, 0.01).unwrap_err().field(),
        "predictive.max_iterations"
    );
}

fn any_input() -> impl Strategy<Value = CueInput> {
    let wild = prop_oneof![
        8 => -6.0f64..13.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
    ];
    let stick =
        prop_oneof![8 => -120.0f64..120.0, 1 => Just(f64::NAN), 1 => Just(f64::NEG_INFINITY)];
    (wild, stick).prop_map(|(nz_g, stick_pitch_lbf)| CueInput {
        nz_g,
        stick_pitch_lbf,
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Any input, however bad: outputs finite and within the Desdemona limits; COHAM's deviation
    /// never beyond the CAZ.
    #[test]
    fn outputs_finite_and_within_limits(inputs in proptest::collection::vec(any_input(), 1..400),
                                        which in 0usize..4) {
        let p = PlatformConfig::desdemona();
        let filter = FilterKind::ALL[which];
        let c = cue(filter, p);
        let mut st = CueState::trimmed(&c, inputs[0]);
        for i in &inputs {
            let o = c.step(&mut st, *i);
            let fields: Vec<f64> = COLUMNS.iter().map(|c| (c.get)(&o)).collect();
            prop_assert!(fields.iter().all(|x| x.is_finite()), "non-finite output {:?}", o);
            // Limits, with 1e-9 relative slack for the final multiply by dt.
            prop_assert!(o.omega_centrifuge_rad_s <= p.yaw_rate_max_deg_s * RAD_PER_DEG * (1.0 + 1e-9));
            prop_assert!(o.omega_dot_centrifuge_rad_s2.abs() <= p.yaw_acc_max_deg_s2 * RAD_PER_DEG * (1.0 + 1e-9));
            prop_assert!(o.cabin_rate_rad_s.abs() <= p.tilt_rate_max_deg_s * RAD_PER_DEG * (1.0 + 1e-9));
            prop_assert!(o.cabin_acc_rad_s2.abs() <= p.tilt_acc_max_deg_s2 * RAD_PER_DEG * (1.0 + 1e-9));
            prop_assert!(o.u_cmd_rad.abs() <= 5.0 * RAD_PER_DEG * (1.0 + 1e-12) || filter != FilterKind::Coham);
        }
    }

    /// On an ideal platform the cabin is the filter's command, so the mismatch never leaves the CAZ.
    #[test]
    fn mismatch_never_beyond_caz_on_ideal_platform(inputs in proptest::collection::vec(any_input(), 1..400)) {
        let c = cue(FilterKind::Coham, PlatformConfig::ideal());
        let mut st = CueState::trimmed(&c, inputs[0]);
        for i in &inputs {
            let o = c.step(&mut st, *i);
            prop_assert!(o.mismatch_rad.abs() <= 5.0 * RAD_PER_DEG + 1e-12, "mismatch {}", o.mismatch_rad * DEG_PER_RAD);
        }
    }
}

/// Random parameters for every filter's section, drawn across (and a little beyond) their
/// accepted ranges: a draw the core refuses is discarded by the test, so what is tested is
/// exactly the set of configurations `try_build` accepts.
fn any_filter_params() -> impl Strategy<Value = (CohamConfig, CohamSmoothConfig, PredictiveConfig)>
{
    let coham = (0.0f64..1.5, 1.0f64..2.5, 0.2f64..2.5, 0.3f64..30.0).prop_map(|(f, l, z, w)| {
        CohamConfig {
            g_floor_g: l + f,
            g_low_g: l,
            lp2_damping: z,
            lp2_natural_freq_rad_s: w,
        }
    });
    let smooth = (
        coham.clone(),
        (
            0.02f64..1.0,
            0.5f64..60.0,
            0.0f64..1.5,
            0.0f64..0.6,
            0.0f64..0.6,
        ),
        (
            0.05f64..2.0,
            prop_oneof![Just(f64::INFINITY), 0.2f64..20.0],
            0.05f64..5.0,
            1.0f64..20.0,
        ),
    )
        .prop_map(|(coham, (w, fd, nm, gm, res), (lt, ra, rr, rf))| {
            let mut s = CohamSmoothConfig {
                coham,
                ..CohamSmoothConfig::default()
            };
            (s.soft_clamp_width_norm, s.deviation_filter_freq_rad_s) = (w, fd);
            (s.nominal_margin_deg, s.guard_margin_deg, s.acc_reserve_norm) = (nm, gm, res);
            (s.lead_threshold_g, s.return_after_s) = (lt, ra);
            (s.return_rate_deg_s, s.restore_factor) = (rr, rf);
            s
        });
    let predictive = (
        (2usize..=40, 0.02f64..0.21, 0.0f64..1.0),
        (
            0.3f64..110.0,
            0.05f64..11.0,
            0.0f64..5.0,
            0.005f64..1.0,
            0.005f64..1.0,
        ),
        (
            0.0f64..100.0,
            0.0f64..1e3,
            0.0f64..1.0,
            0.0f64..1.0,
            0.0f64..10.0,
        ),
        (0.0f64..1.0, 0.0f64..0.6, 1usize..=100),
    )
        .prop_map(
            |((m, h, rf), (wn, z, lead, ts, tn), (wr, wp, wa, wd, wt), (tm, res, it))| {
                let mut p = PredictiveConfig::default();
                (p.knots, p.horizon_s) = (m as f64, m as f64 * h);
                p.replan_s = 0.01 + rf * (h * (m as f64 - 1.0) - 0.01);
                (p.aircraft_natural_freq_rad_s, p.aircraft_damping) = (wn, z);
                (p.stick_lead_s, p.stick_rate_tau_s, p.nz_rate_tau_s) = (lead, ts, tn);
                (p.rate_weight, p.peak_weight, p.acc_weight) = (wr, wp, wa);
                (p.deviation_weight, p.terminal_weight) = (wd, wt);
                (p.tube_margin_deg, p.acc_reserve_norm, p.max_iterations) = (tm, res, it as f64);
                p
            },
        );
    (coham, smooth, predictive)
}

/// A random valid configuration: any preset, then its drive limits, tilt range, arm, CAZ table,
/// every filter's parameters and the sample time redrawn (limits finite or `inf`).
fn any_config() -> impl Strategy<Value = (CueConfig, f64)> {
    let limit = |lo: f64, hi: f64| prop_oneof![1 => Just(f64::INFINITY), 4 => lo..hi];
    (
        0usize..PlatformConfig::PRESETS.len(),
        0usize..4,
        (
            limit(10.0, 200.0),
            limit(10.0, 300.0),
            limit(5.0, 100.0),
            limit(20.0, 500.0),
        ),
        (-180.0f64..30.0, 20.0f64..200.0, 2.0f64..10.0),
        (2.0f64..8.0, 2.0f64..8.0),
        prop_oneof![Just(0.001), Just(0.01), Just(1.0 / 120.0), Just(0.02)],
        prop_oneof![1 => Just(None), 3 => any_filter_params().prop_map(Some)],
        (
            0usize..3,
            prop_oneof![1 => Just(f64::INFINITY), 4 => 0.5f64..200.0],
            prop_oneof![1 => Just(f64::INFINITY), 4 => 0.5f64..200.0],
        ),
    )
        .prop_map(
            |(
                preset,
                filter,
                (tr, ta, ya, yj),
                (tmin, span, r),
                (c1, c2),
                dt,
                params,
                (mode, fnz, fst),
            )| {
                let mut cfg =
                    CueConfig::preset(PlatformConfig::PRESETS[preset], FilterKind::ALL[filter])
                        .unwrap();
                let p = &mut cfg.platform;
                (p.tilt_rate_max_deg_s, p.tilt_acc_max_deg_s2) = (tr, ta);
                (p.yaw_acc_max_deg_s2, p.yaw_jerk_max_deg_s3) = (ya, yj);
                (p.tilt_min_deg, p.tilt_max_deg) = (tmin, (tmin + span).min(180.0));
                p.arm_radius_m = r;
                cfg.caz.table = coham_core::Table::try_new(&[1.0, 3.0], &[c1, c2], "caz").unwrap();
                if let Some((coham, smooth, predictive)) = params {
                    (cfg.coham, cfg.coham_smooth, cfg.predictive) = (coham, smooth, predictive);
                }
                cfg.conditioning = coham_core::ConditioningConfig {
                    mode: [
                        coham_core::ConditioningMode::Auto,
                        coham_core::ConditioningMode::On,
                        coham_core::ConditioningMode::Off,
                    ][mode],
                    nz_cutoff_hz: fnz,
                    stick_cutoff_hz: fst,
                };
                (cfg, dt)
            },
        )
}

/// The property both strategies test: finite outputs, and the drives never leave their limits.
fn keeps_every_limit(cfg: &CueConfig, dt: f64, inputs: &[CueInput]) -> Result<(), TestCaseError> {
    let c = Cue::try_build(cfg, dt);
    prop_assume!(c.is_ok(), "refused: {:?}", c.err());
    let c = c.unwrap();
    let p = cfg.platform;
    let slack = 1.0 + 1e-9;
    let mut st = CueState::trimmed(&c, inputs[0]);
    let mut omega_dot_prev = st.yaw.v;
    for i in inputs {
        let o = c.step(&mut st, *i);
        let fields: Vec<f64> = COLUMNS.iter().map(|c| (c.get)(&o)).collect();
        prop_assert!(
            fields.iter().all(|x| x.is_finite()),
            "non-finite output {:?}",
            o
        );
        let th = o.theta_cabin_rad * DEG_PER_RAD;
        prop_assert!(
            th >= p.tilt_min_deg - 1e-9 && th <= p.tilt_max_deg + 1e-9,
            "tilt {th}"
        );
        prop_assert!(o.cabin_rate_rad_s.abs() <= p.tilt_rate_max_deg_s * RAD_PER_DEG * slack);
        prop_assert!(
            o.cabin_acc_rad_s2.abs() <= p.tilt_acc_max_deg_s2 * RAD_PER_DEG * slack,
            "{}: tilt acc {} > {}",
            cfg.filter.name(),
            o.cabin_acc_rad_s2 * DEG_PER_RAD,
            p.tilt_acc_max_deg_s2
        );
        prop_assert!(o.omega_centrifuge_rad_s <= p.yaw_rate_max_deg_s * RAD_PER_DEG * slack);
        prop_assert!(
            o.omega_dot_centrifuge_rad_s2.abs() <= p.yaw_acc_max_deg_s2 * RAD_PER_DEG * slack
        );
        let jerk = (o.omega_dot_centrifuge_rad_s2 - omega_dot_prev) / dt;
        prop_assert!(
            jerk.abs() <= p.yaw_jerk_max_deg_s3 * RAD_PER_DEG * slack,
            "yaw jerk {}",
            jerk * DEG_PER_RAD
        );
        omega_dot_prev = o.omega_dot_centrifuge_rad_s2;
    }
    Ok(())
}

/// The number fields of the schema with their declared ranges, in schema order.
fn declared_numbers() -> Vec<(String, coham_core::ranges::Range)> {
    let mut out = Vec::new();
    coham_core::config::fields(|f| {
        if let coham_core::config::Field::Number(n) = f {
            out.push((format!("{}.{}", n.section, n.name), n.range));
        }
    });
    out
}

/// A value of `r` for a uniform draw `u` in [0, 1): its bounds (or their nearest accepted
/// neighbours) and `inf` where accepted at the ends, log-uniform inside over a wide positive
/// range, uniform otherwise; whole numbers rounded.
fn value_in(r: &coham_core::ranges::Range, u: f64) -> f64 {
    let lo = if r.min_inclusive {
        r.min
    } else {
        r.min + (r.min.abs() * 1e-12).max(1e-12)
    };
    let hi_finite = if r.max.is_finite() {
        r.max
    } else {
        lo.abs().max(1.0) * 1e3
    };
    let hi = if r.max_inclusive || !r.max.is_finite() {
        hi_finite
    } else {
        hi_finite - (hi_finite.abs() * 1e-12).max(1e-12)
    };
    let v = if u < 0.1 {
        lo
    } else if u >= 0.9 {
        if !r.inf_means.is_empty() && u >= 0.95 {
            f64::INFINITY
        } else {
            hi
        }
    } else {
        let t = (u - 0.1) / 0.8;
        if lo > 0.0 && hi / lo > 100.0 {
            (lo.ln() + t * (hi.ln() - lo.ln())).exp().clamp(lo, hi)
        } else {
            lo + t * (hi - lo)
        }
    };
    if r.whole && v.is_finite() {
        v.round().clamp(r.min, r.max)
    } else {
        v
    }
}

/// A configuration with one to six number fields, any of the schema's, redrawn from their
/// declared ranges (the others at their defaults), any filter, any sample time the core
/// accepts: every declaration drives it, so a new field is tested the day it is declared.
fn any_declared_config() -> impl Strategy<Value = (CueConfig, f64)> {
    let n = declared_numbers().len();
    (
        proptest::collection::vec((0..n, 0.0f64..1.0), 1..=6),
        0usize..FilterKind::ALL.len(),
        prop_oneof![Just(0.001), Just(0.01), Just(0.02), 0.0005f64..0.05],
    )
        .prop_map(|(draws, filter, dt)| {
            let fields = declared_numbers();
            let mut cfg = CueConfig {
                filter: FilterKind::ALL[filter],
                ..CueConfig::default()
            };
            for (i, u) in draws {
                let (name, range) = &fields[i];
                let v = value_in(range, u);
                coham_core::config::by_name(
                    &mut cfg,
                    name,
                    coham_core::config::Access::SetNumber(v),
                )
                .unwrap();
            }
            (cfg, dt)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Every valid configuration, every filter, any input: finite outputs, and the drives never
    /// leave their limits (tilt range, rate, acceleration; yaw rate, acceleration, jerk),
    /// including at the ends of the tilt range.
    #[test]
    fn every_valid_config_keeps_every_limit((cfg, dt) in any_config(),
                                           inputs in proptest::collection::vec(any_input(), 1..300)) {
        keeps_every_limit(&cfg, dt, &inputs)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, max_global_rejects: 4096, ..ProptestConfig::default() })]

    /// The same property over configurations drawn from the schema's declared ranges.
    #[test]
    fn every_declared_range_keeps_every_limit((cfg, dt) in any_declared_config(),
                                              inputs in proptest::collection::vec(any_input(), 1..200)) {
        keeps_every_limit(&cfg, dt, &inputs)?;
    }
}
