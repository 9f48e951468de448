//! The filter registry's `sections` are what each filter's build reads, checked by perturbation:
//! for every filter and every number field of every filter's own section (a section some
//! registry entry lists), the field is moved to another accepted value and the filter run over
//! pulls with the stick leading and a fault. A field of a section the filter does not list
//! leaves every output column bit-identical; in each section it lists, some field changes them.
//! (A sweep relies on this: it crosses a field only with the filters that list its section.)

use coham_core::config::{self, Access, Field};
use coham_core::filters::FilterKind;
use coham_core::{Cue, CueConfig, CueInput, CueState, COLUMNS};

const DT_S: f64 = 0.01;

/// Every output column of `cfg` over 6 s of pulls, as bits.
fn outputs(cfg: &CueConfig) -> Option<Vec<u64>> {
    let c = Cue::try_build(cfg, DT_S).ok()?;
    let mut st = CueState::trimmed(
        &c,
        CueInput {
            nz_g: 1.0,
            stick_pitch_lbf: 0.0,
        },
    );
    let mut out = Vec::new();
    for k in 0..600 {
        let t = k as f64 * DT_S;
        let nz = match k {
            400..=405 => f64::NAN,
            _ => 1.0 + 6.0 * (t * 1.3).sin().abs(),
        };
        let o = c.step(
            &mut st,
            CueInput {
                nz_g: nz,
                stick_pitch_lbf: 30.0 * (t * 1.3).cos(),
            },
        );
        out.extend(COLUMNS.iter().map(|col| (col.get)(&o).to_bits()));
    }
    Some(out)
}

/// The number fields of `section`, dotted.
fn fields_of(section: &str) -> Vec<String> {
    let mut out = Vec::new();
    config::fields(|f| {
        if let Field::Number(x) = f {
            if x.section == section {
                out.push(format!("{}.{}", x.section, x.name));
            }
        }
    });
    out
}

/// `cfg` with `field` moved to another value the core accepts, if one of a few tries is.
fn perturbed(cfg: &CueConfig, field: &str) -> Option<CueConfig> {
    let mut probe = *cfg;
    let v = config::by_name(&mut probe, field, Access::GetNumber).unwrap();
    let tries: &[f64] = if v.is_finite() && v != 0.0 {
        &[1.25, 0.8, 2.0, 0.5]
    } else {
        &[]
    };
    let values = tries.iter().map(|m| v * m).chain(
        [1.0, 0.1, 0.5, 5.0]
            .into_iter()
            .filter(|_| !v.is_finite() || v == 0.0),
    );
    for value in values {
        let mut c = *cfg;
        if config::by_name(&mut c, field, Access::SetNumber(value)).is_ok()
            && Cue::try_build(&c, DT_S).is_ok()
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn each_filter_reads_the_sections_it_lists_and_no_other_filters_section() {
    let mut own: Vec<&str> = Vec::new();
    for info in FilterKind::INFO {
        for s in info.sections {
            if !own.contains(s) {
                own.push(s);
            }
        }
    }
    assert!(own.len() >= 3, "{own:?}");
    for platform in ["desdemona", "ideal"] {
        for info in FilterKind::INFO {
            let base = CueConfig::preset(platform, info.kind).unwrap();
            let reference = outputs(&base).unwrap();
            for section in &own {
                let (mut tried, mut changed) = (0, Vec::new());
                for field in fields_of(section) {
                    let Some(cfg) = perturbed(&base, &field) else {
                        continue;
                    };
                    tried += 1;
                    if outputs(&cfg).unwrap() != reference {
                        changed.push(field);
                    }
                }
                assert!(tried > 0, "[{section}]: no field could be moved");
                let lists = info.sections.contains(section);
                if lists {
                    // On the ideal platform the shaping is the identity: a section may then
                    // matter only through fields that act on a limited drive.
                    assert!(
                        !changed.is_empty() || platform == "ideal",
                        "{} lists [{section}] but none of its fields changes its run on {platform}",
                        info.name
                    );
                } else {
                    assert!(
                        changed.is_empty(),
                        "{} does not list [{section}], yet {changed:?} change its run on {platform}: \
                         add the section to its registry entry",
                        info.name
                    );
                }
            }
        }
    }
}
