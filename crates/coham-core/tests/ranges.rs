//! Every declared range (`coham_core::config::ranges`: each field's, declared on its line) tested on both sides, generated from the
//! declarations: at each bound the value itself (or, for an open end, its neighbour one ulp
//! inside) is accepted and every output column of every filter stays finite, and the neighbour
//! one ulp outside is refused naming the field. Edge values (1e-300, subnormals, the largest
//! double, +-0, +-inf, NaN) are accepted with finite outputs or refused naming the field. The
//! declarations are also checked against the schema (every field has exactly one line, units
//! agree) and against the error text and the sample-time constants.

use coham_core::config::{self, Access, Field};
use coham_core::cue::{DT_MAX_S, DT_MIN_S};
use coham_core::filters::FilterKind;
use coham_core::ranges::Range;

/// Every declared range (the sample time's, every number field's, every table list's).
fn all_ranges() -> Vec<Range> {
    let mut out = Vec::new();
    config::ranges(|r| out.push(*r));
    out
}
use coham_core::{flags, Cue, CueConfig, CueInput, CueState, COLUMNS};

const DT_S: f64 = 0.01;

/// The next double above `x` (IEEE nextafter towards +inf; `f64::next_up` needs Rust 1.86).
fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1); // the smallest subnormal, from +0 and -0
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next double below `x`.
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The lists of a table field: (section, x_name, y_name).
fn tables() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut out = Vec::new();
    config::fields(|f| {
        if let Field::Table(t) = f {
            out.push((t.section, t.x_name, t.y_name));
        }
    });
    out
}

/// Set `field` (a number field, or one list of a table) to `value` in `cfg`: a table's list gets
/// `value` at its first point (a lower bound) or its last (an upper bound), so x keeps rising.
fn set(cfg: &mut CueConfig, field: &str, value: f64, upper: bool) {
    for (section, x_name, y_name) in tables() {
        let Some(name) = field
            .strip_prefix(section)
            .and_then(|n| n.strip_prefix('.'))
        else {
            continue;
        };
        let mut t = match section {
            "g_scale" => cfg.g_scale,
            "stick_law" => cfg.stick_law,
            _ => cfg.caz.table,
        };
        let (mut x, mut y) = (t.xs().to_vec(), t.ys().to_vec());
        let i = if upper { x.len() - 1 } else { 0 };
        if name == x_name {
            x[i] = value;
        } else {
            assert_eq!(name, y_name, "{field}");
            y[i] = value;
        }
        // Build the table unchecked by `Table::try_new` where the value breaks its own rules
        // (NaN): the range check must refuse it, whatever the table's constructor would say.
        if let Ok(nt) = coham_core::Table::try_new(&x, &y, section) {
            t = nt;
        } else {
            let r = config::by_name(cfg, section, Access::SetTable(&x, &y));
            assert!(r.is_err());
            // A list the table itself refuses (NaN, x no longer rising) is refused before any
            // range check: nothing more to set.
            return;
        }
        match section {
            "g_scale" => cfg.g_scale = t,
            "stick_law" => cfg.stick_law = t,
            _ => cfg.caz.table = t,
        }
        return;
    }
    config::by_name(cfg, field, Access::SetNumber(value))
        .unwrap_or_else(|e| panic!("{field}: {e:?}"));
}

/// The relations a bound's value needs from other fields to be accepted (each is a declared
/// `and` of the field's range): e.g. `coham.g_low_g` just below 20 G needs `g_floor_g` at 20.
fn context(field: &str, value: f64) -> CueConfig {
    let mut c = CueConfig::preset("desdemona", FilterKind::Predictive).unwrap();
    let p = &mut c.platform;
    match field {
        "platform.tilt_min_deg" if value > 0.0 => p.tilt_max_deg = 360.0,
        "platform.tilt_max_deg" if value < 0.0 => p.tilt_min_deg = -360.0,
        "coham.g_low_g" if value > 1.5 => c.coham.g_floor_g = 20.0,
        "coham.g_floor_g" if value < 1.5 => c.coham.g_low_g = 1.0,
        "coham_smooth.g_low_g" if value > 1.5 => c.coham_smooth.coham.g_floor_g = 20.0,
        "coham_smooth.g_floor_g" if value < 1.5 => c.coham_smooth.coham.g_low_g = 1.0,
        "input_limits.nz_min_g" if value > 0.0 => c.input_limits.nz_max_g = 50.0,
        "input_limits.nz_max_g" if value < 0.0 => c.input_limits.nz_min_g = -50.0,
        "predictive.horizon_s" if value < 1.0 => {
            (c.predictive.knots, c.predictive.replan_s) = (2.0, 0.01)
        }
        "predictive.horizon_s" if value > 4.0 => c.predictive.knots = 40.0,
        "predictive.knots" if value < 12.0 => c.predictive.horizon_s = 0.2 * value.max(1.0),
        // Margins up to 45 deg need a CAZ at least that wide; a narrow CAZ needs no margins.
        f if f.ends_with("_margin_deg") && value > 4.0 => set_caz(&mut c, 45.0),
        "caz.half_width_deg" if value < 1.0 => {
            c.coham_smooth.nominal_margin_deg = 0.0;
            c.coham_smooth.guard_margin_deg = 0.0;
            c.predictive.tube_margin_deg = 0.0;
        }
        _ => {}
    }
    c
}

fn set_caz(c: &mut CueConfig, half_width_deg: f64) {
    c.caz.table = coham_core::Table::try_new(&[1.0, 3.0], &[half_width_deg; 2], "caz").unwrap();
}

fn config(r: &Range, value: f64, upper: bool) -> CueConfig {
    let mut c = context(r.field, value);
    if r.field != "dt_s" {
        set(&mut c, r.field, value, upper);
    }
    c
}

/// Run `cfg` with every filter at `dt` over pulls with a fault; every column finite.
fn assert_finite_run(cfg: &CueConfig, dt: f64, what: &str) {
    for kind in FilterKind::ALL {
        let cfg = CueConfig {
            filter: *kind,
            ..*cfg
        };
        let c = Cue::try_build(&cfg, dt)
            .unwrap_or_else(|e| panic!("{what} ({}): refused: {e}", kind.name()));
        let first = CueInput {
            nz_g: 1.0,
            stick_pitch_lbf: 0.0,
        };
        let mut st = CueState::trimmed(&c, first);
        // 3 s at 100 Hz: two pulls to 7 G with the stick leading, a fault held and ramped.
        for k in 0..300 {
            let nz = match k {
                150..=155 => f64::NAN,
                _ => 1.0 + 6.0 * ((k as f64) * 0.05).sin().abs(),
            };
            let stick = 30.0 * ((k as f64) * 0.05).cos();
            let o = c.step(
                &mut st,
                CueInput {
                    nz_g: nz,
                    stick_pitch_lbf: stick,
                },
            );
            for col in COLUMNS {
                assert!(
                    (col.get)(&o).is_finite(),
                    "{what} ({}): {} non-finite at step {k}",
                    kind.name(),
                    col.name
                );
            }
            // Only predictive's solver may fall back (a low iteration cap); in the other
            // filters the flag means a non-finite command was held, the cabin frozen.
            assert!(
                *kind == FilterKind::Predictive || o.flags & flags::FILTER_FALLBACK == 0,
                "{what} ({}): filter fallback at step {k}",
                kind.name()
            );
        }
    }
}

fn accepted(r: &Range, value: f64, upper: bool) {
    let what = format!("{} = {value:e}", r.field);
    let cfg = config(r, value, upper);
    assert!(
        r.accepts(value),
        "{what}: the declaration itself refuses it"
    );
    if r.field == "dt_s" {
        return; // (the sample time: its own test below)
    }
    assert_finite_run(&cfg, DT_S, &what);
}

fn refused(r: &Range, value: f64, upper: bool) {
    assert!(
        !r.accepts(value),
        "{} = {value:e} is declared accepted",
        r.field
    );
    if r.field == "dt_s" {
        return;
    }
    let mut c = context(r.field, value);
    set(&mut c, r.field, value, upper);
    let e = Cue::try_build(&c, DT_S).expect_err(&format!("{} = {value:e} accepted", r.field));
    // A table refuses a value its own rules break (NaN) under the table's name.
    let table = r.field.split('.').next().unwrap();
    assert!(
        e.field() == r.field || e.field() == table,
        "{} = {value:e}: the error names {}",
        r.field,
        e.field()
    );
}

#[test]
fn every_declared_bound_holds_on_both_sides() {
    let mut bounds = 0;
    for r in &all_ranges() {
        // The lower bound.
        if r.min_inclusive {
            accepted(r, r.min, false);
            refused(r, next_down(r.min), false);
            if r.whole {
                refused(r, r.min - 1.0, false);
            }
        } else {
            refused(r, r.min, false);
            accepted(r, next_up(r.min), false);
        }
        // The upper bound (or `inf`).
        if r.max.is_finite() {
            if r.max_inclusive {
                accepted(r, r.max, true);
                refused(r, next_up(r.max), true);
                if r.whole {
                    refused(r, r.max + 1.0, true);
                    refused(r, r.max - 0.5, true);
                }
            } else {
                refused(r, r.max, true);
                accepted(r, next_down(r.max), true);
            }
        } else if r.inf_means.is_empty() {
            refused(r, f64::INFINITY, true);
        } else {
            accepted(r, f64::INFINITY, true);
        }
        bounds += 2;
    }
    assert!(bounds >= 100, "{bounds} bounds");
}

/// The values a careless or hostile config may hold: each is accepted with every output
/// finite, or refused naming the field (outside its declared range) or a field it relates to.
#[test]
fn edge_values_are_accepted_with_finite_outputs_or_refused_by_name() {
    let edges = [
        0.0,
        -0.0,
        1e-300,
        -1e-300,
        5e-324,
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 2.0,
        1e-155,
        1.0,
        f64::MAX,
        -f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for r in all_ranges().iter().filter(|r| r.field != "dt_s") {
        let is_list = tables()
            .iter()
            .any(|(s, _, _)| r.field.starts_with(&format!("{s}.")));
        for &v in &edges {
            // A table's list at its first and at its last point; a number once.
            for upper in [false, true].into_iter().take(if is_list { 2 } else { 1 }) {
                let c = config(r, v, upper);
                match Cue::try_build(&c, DT_S) {
                    Ok(_) => assert_finite_run(&c, DT_S, &format!("{} = {v:e}", r.field)),
                    Err(e) if !r.accepts(v) => {
                        let table = r.field.split('.').next().unwrap();
                        assert!(
                            e.field() == r.field || e.field() == table,
                            "{} = {v:e}: names {}",
                            r.field,
                            e.field()
                        );
                    }
                    Err(e) => {
                        // Inside the declared range but refused: only by a stated relation.
                        let named = config::find_range(e.field()).map_or("", |n| n.and);
                        assert!(
                            !r.and.is_empty() || !named.is_empty(),
                            "{} = {v:e} refused by {} with no relation declared",
                            r.field,
                            e.field()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn the_sample_time_bounds_hold_on_both_sides() {
    let r = config::find_range("dt_s").unwrap();
    assert_eq!((r.min, r.max), (DT_MIN_S, DT_MAX_S));
    let mut cfg = CueConfig::preset("desdemona", FilterKind::Coham).unwrap();
    // damping x frequency x dt = 50 at dt = 1 s: the LP2's discretisation at its edge too.
    cfg.coham.lp2_damping = 100.0;
    cfg.coham.lp2_natural_freq_rad_s = 0.5;
    cfg.coham_smooth.coham = cfg.coham;
    cfg.coham_smooth.deviation_filter_freq_rad_s = 0.5;
    assert_finite_run(&cfg, DT_MIN_S, "dt 1e-5 s");
    for kind in [
        FilterKind::RocketMan,
        FilterKind::Coham,
        FilterKind::CohamSmooth,
    ] {
        // (predictive's knots must be at least a sample apart: at dt = 1 s no horizon fits)
        let c = CueConfig {
            filter: kind,
            ..cfg
        };
        let cue = Cue::try_build(&c, DT_MAX_S).unwrap();
        let mut st = CueState::baseline(&cue);
        for _ in 0..50 {
            let o = cue.step(&mut st, CueInput::SAFE);
            assert!(COLUMNS.iter().all(|col| (col.get)(&o).is_finite()));
        }
    }
    for dt in [
        next_down(DT_MIN_S),
        next_up(DT_MAX_S),
        0.0,
        f64::NAN,
        f64::INFINITY,
    ] {
        assert_eq!(
            Cue::try_build(&cfg, dt).unwrap_err().field(),
            "dt_s",
            "dt {dt:e}"
        );
    }
}

/// Every number field and every table list has exactly one declaration, with the schema's unit;
/// every declaration is a field (or the sample time).
#[test]
fn the_declarations_cover_the_schema_once() {
    let mut names: Vec<(String, &str)> = vec![("dt_s".into(), "s")];
    config::fields(|f| match f {
        Field::Number(n) => names.push((format!("{}.{}", n.section, n.name), n.unit)),
        Field::Table(t) => {
            names.push((format!("{}.{}", t.section, t.x_name), ""));
            names.push((format!("{}.{}", t.section, t.y_name), ""));
        }
        Field::Choice(_) => {}
    });
    for (name, unit) in &names {
        let n = all_ranges().iter().filter(|r| r.field == name).count();
        assert_eq!(
            n, 1,
            "{name}: {n} declarations (declare it once, on its line in its section)"
        );
        let r = config::find_range(name).unwrap();
        let unit = if *unit == "-" { "" } else { unit };
        if !unit.is_empty() {
            assert_eq!(r.unit, unit, "{name}: the schema's unit");
        }
        if !r.inf_means.is_empty() {
            assert!(
                r.max == f64::INFINITY,
                "{name}: inf accepted but a finite maximum"
            );
        }
    }
    for r in &all_ranges() {
        assert!(
            names.iter().any(|(n, _)| n == r.field),
            "{} is no field",
            r.field
        );
    }
}

/// The error's range text is the declaration printed, for a number, a table list and a table.
#[test]
fn errors_state_the_declared_range() {
    let mut c = CueConfig::default();
    c.platform.arm_radius_m = 0.05;
    let e = Cue::try_build(&c, DT_S).unwrap_err();
    assert_eq!(
        e.to_string(),
        "config field `platform.arm_radius_m`: expected a value inside its documented range (accepted: 0.1 to 100 m)"
    );
    for r in all_ranges().iter().filter(|r| r.field != "dt_s") {
        let v = if r.min_inclusive {
            next_down(r.min)
        } else {
            r.min
        };
        let e = Cue::try_build(&config(r, v, false), DT_S).unwrap_err();
        if e.field() == r.field {
            assert!(
                e.to_string().ends_with(&format!("(accepted: {r})")),
                "{}: {e}",
                r.field
            );
        }
    }
    let t = coham_core::Table::try_new(&[1.0, 2.0], &[1.0, 2.0], "g_scale").unwrap();
    let e = coham_core::Table::try_new(&[2.0, 1.0], &[1.0, 2.0], "g_scale").unwrap_err();
    assert_eq!(t.xs().len(), 2);
    assert!(
        e.to_string().ends_with(&format!(
            "(accepted: {})",
            config::table_range("g_scale").unwrap()
        )),
        "{e}"
    );
}
