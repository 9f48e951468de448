//! The server's configuration: the same TOML files as `coham cue --config` (top-level `preset`
//! and `filter`, then sections `[platform]`, `[caz]`, ...), read through the core's schema by
//! name, so no field is listed here. Precedence, as everywhere in coham: explicit command-line
//! options > the file's fields > the preset the file names > Desdemona.

use coham_core::config::{self, Access, Field};
use coham_core::{CueConfig, FilterKind, PlatformConfig};

/// A resolved configuration and the platform preset it started from.
#[derive(Clone, Copy, Debug)]
pub struct Resolved {
    /// The configuration the server runs.
    pub config: CueConfig,
    /// Name of the platform preset it is based on.
    pub platform: &'static str,
}

/// `" (did you mean x?)"` naming the candidate closest to `name` when it is close (at most a
/// third of its length edited), else `""`; as `coham cue`'s messages suggest one.
fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    coham_core::config::closest_name(name, candidates)
        .map_or_else(String::new, |c| format!(" (did you mean {c}?)"))
}

/// The field names of section `section` (for a suggestion).
fn section_fields(section: &str) -> Vec<&'static str> {
    let mut out = Vec::new();
    config::fields(|f| match f {
        Field::Number(n) if n.section == section => out.push(n.name),
        Field::Choice(c) if c.section == section => out.push(c.name),
        _ => {}
    });
    out
}

fn preset_name(name: &str) -> Result<&'static str, String> {
    // Any case (`Desdemona`, `NASTAR`), as `coham cue` takes it; the canonical name is kept.
    PlatformConfig::preset_name(name).ok_or_else(|| {
        format!(
            "unknown platform preset {name:?}{}; expected one of {}",
            did_you_mean(name, PlatformConfig::PRESETS),
            PlatformConfig::PRESETS.join(", ")
        )
    })
}

fn filter_kind(name: &str) -> Result<FilterKind, String> {
    FilterKind::from_name(name).ok_or_else(|| {
        let names = FilterKind::INFO
            .iter()
            .flat_map(|i| core::iter::once(i.name).chain(i.aliases.iter().copied()));
        format!(
            "unknown filter {name:?}{}; expected one of {}",
            did_you_mean(name, names),
            FilterKind::accepted()
        )
    })
}

fn number(v: &toml::Value, field: &str) -> Result<f64, String> {
    match v {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        other => Err(format!("{field}: expected a number, got {other}")),
    }
}

fn numbers(v: &toml::Value, field: &str) -> Result<Vec<f64>, String> {
    match v {
        toml::Value::Array(a) => a.iter().map(|x| number(x, field)).collect(),
        other => Err(format!("{field}: expected a list of numbers, got {other}")),
    }
}

/// What a dotted name outside a table is, for a value of the wrong type: `Some("a number")` for
/// a number field, `Some("one of OPTIONS")` for a choice field, `None` for no field.
fn expected_of(dotted: &str) -> Option<String> {
    let mut out = None;
    config::fields(|f| match f {
        Field::Number(n) if format!("{}.{}", n.section, n.name) == dotted => {
            out = Some(format!("a number [{}]", n.unit));
        }
        Field::Choice(c)
            if !c.section.is_empty() && format!("{}.{}", c.section, c.name) == dotted =>
        {
            out = Some(format!("one of {}", c.options.join(", ")));
        }
        _ => {}
    });
    out
}

/// The table fields: section -> (x list name, y list name).
fn table_fields() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut out = Vec::new();
    config::fields(|f| {
        if let Field::Table(t) = f {
            out.push((t.section, t.x_name, t.y_name));
        }
    });
    out
}

/// Resolve a configuration from an optional TOML text (`source` names it in errors) and the
/// command line's `--platform` and `--filter` (which win over the file).
pub fn resolve(
    toml_text: Option<(&str, &str)>,
    cli_platform: Option<&str>,
    cli_filter: Option<&str>,
) -> Result<Resolved, String> {
    let doc: toml::Table = match toml_text {
        Some((text, source)) => text
            .parse::<toml::Table>()
            .map_err(|e| format!("{source}: not valid TOML: {e}"))?,
        None => toml::Table::new(),
    };
    let source = toml_text.map_or("config", |(_, s)| s);
    let file_preset = match doc.get("preset") {
        Some(toml::Value::String(s)) => Some(s.as_str()),
        Some(other) => return Err(format!("{source}: preset: expected a string, got {other}")),
        None => None,
    };
    let platform = preset_name(cli_platform.or(file_preset).unwrap_or("desdemona"))?;
    let file_filter = match doc.get("filter") {
        Some(toml::Value::String(s)) => Some(s.as_str()),
        Some(other) => return Err(format!("{source}: filter: expected a string, got {other}")),
        None => None,
    };
    let filter = filter_kind(file_filter.unwrap_or("coham"))?;
    let mut config = CueConfig::preset(platform, filter).expect("a known preset");
    let tables = table_fields();
    for (key, value) in &doc {
        if key == "preset" || key == "filter" {
            continue;
        }
        let toml::Value::Table(section) = value else {
            return Err(format!(
                "{source}: unknown top-level key {key:?}; expected preset, filter or a [section]"
            ));
        };
        if key == "columns" {
            continue; // how `coham cue` reads a log's headers: nothing to do with live input
        }
        if let Some(&(sec, x_name, y_name)) = tables.iter().find(|t| t.0 == key) {
            let get = |n: &str| {
                section
                    .get(n)
                    .ok_or_else(|| format!("{source}: [{sec}] needs both {x_name} and {y_name}"))
                    .and_then(|v| numbers(v, &format!("{source}: {sec}.{n}")))
            };
            if let Some(extra) = section.keys().find(|k| *k != x_name && *k != y_name) {
                return Err(format!(
                    "{source}: unknown field {sec}.{extra}; expected {x_name}, {y_name}"
                ));
            }
            let (x, y) = (get(x_name)?, get(y_name)?);
            if x.len() != y.len() {
                return Err(format!(
                    "{source}: [{sec}]: {x_name} and {y_name} differ in length ({x_name} has {}, {y_name} has {}); expected one {y_name} value per {x_name} value",
                    x.len(),
                    y.len()
                ));
            }
            config::by_name(&mut config, sec, Access::SetTable(&x, &y)).map_err(|_| {
                format!(
                    "{source}: [{sec}]: expected 2-16 points with {x_name} rising strictly (got {} points)",
                    x.len()
                )
            })?;
            continue;
        }
        for (name, v) in section {
            let dotted = format!("{key}.{name}");
            let access = match v {
                toml::Value::String(s) => Access::SetChoice(s.as_str()),
                other => Access::SetNumber(number(other, &format!("{source}: {dotted}"))?),
            };
            config::by_name(&mut config, &dotted, access).map_err(|e| match e {
                config::ByNameError::UnknownField => match expected_of(&dotted) {
                    // The field exists, but the value is of another type (a string for a
                    // number, a number for a choice).
                    Some(want) => format!(
                        "{source}: {dotted}: wrong type: expected {want}, got {} {v}",
                        v.type_str()
                    ),
                    None => format!(
                        "{source}: unknown field {dotted}{}",
                        did_you_mean(name, section_fields(key))
                    ),
                },
                config::ByNameError::BadValue => {
                    format!("{source}: {dotted}: not one of its options ({v})")
                }
            })?;
        }
    }
    if let Some(f) = cli_filter {
        config.filter = filter_kind(f)?;
    }
    Ok(Resolved { config, platform })
}

/// The configuration as a JSON object in the TOML layout (sections, lists for tables), for the
/// provenance record: what `coham.config.CueConfig.to_dict()` gives for the same config.
pub fn to_json(config: &CueConfig) -> serde_json::Value {
    use serde_json::{json, Map, Value};
    struct Dump(Map<String, Value>);
    fn number(x: f64) -> Value {
        if x.is_finite() {
            json!(x)
        } else {
            json!(if x > 0.0 { "inf" } else { "-inf" })
        }
    }
    impl coham_core::schema::Visitor for Dump {
        type Error = core::convert::Infallible;
        fn number(
            &mut self,
            f: &coham_core::schema::NumberField,
            v: &mut f64,
        ) -> Result<(), Self::Error> {
            let sec = self.0.entry(f.section).or_insert_with(|| json!({}));
            sec[f.name] = number(*v);
            Ok(())
        }
        fn table(
            &mut self,
            f: &coham_core::schema::TableField,
            t: &mut coham_core::Table,
        ) -> Result<(), Self::Error> {
            self.0.insert(
                f.section.into(),
                json!({ f.x_name: t.xs(), f.y_name: t.ys() }),
            );
            Ok(())
        }
        fn choice(
            &mut self,
            f: &coham_core::schema::ChoiceField,
            i: &mut usize,
        ) -> Result<(), Self::Error> {
            let v = json!(f.options[*i]);
            if f.section.is_empty() {
                self.0.insert(f.name.into(), v);
            } else {
                let sec = self.0.entry(f.section).or_insert_with(|| json!({}));
                sec[f.name] = v;
            }
            Ok(())
        }
    }
    let mut d = Dump(Map::new());
    let mut c = *config;
    let Ok(()) = c.visit(&mut d);
    Value::Object(d.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_cli_over_file_over_preset() {
        let text = "preset = \"nastar\"\nfilter = \"rocketman\"\n[platform]\ntilt_acc_max_deg_s2 = 50.0\n[caz]\ng_sim_g = [1.0, 3.0]\nhalf_width_deg = [4, 3.5]\n";
        let r = resolve(Some((text, "f.toml")), None, None).unwrap();
        assert_eq!(r.platform, "nastar");
        assert_eq!(r.config.filter, FilterKind::RocketMan);
        assert_eq!(r.config.platform.tilt_acc_max_deg_s2, 50.0);
        assert_eq!(
            r.config.platform.arm_radius_m,
            PlatformConfig::nastar().arm_radius_m
        );
        assert_eq!(r.config.caz.table.ys(), &[4.0, 3.5]);
        let r = resolve(Some((text, "f.toml")), Some("desdemona"), Some("coham")).unwrap();
        assert_eq!(r.platform, "desdemona");
        assert_eq!(r.config.filter, FilterKind::Coham);
        assert_eq!(
            r.config.platform.tilt_acc_max_deg_s2, 50.0,
            "the file's field over the preset"
        );
        assert_eq!(
            r.config.platform.arm_radius_m,
            PlatformConfig::desdemona().arm_radius_m
        );
    }

    #[test]
    fn presets_and_filters_in_any_case() {
        let r = resolve(
            Some(("preset = \"NASTAR\"\nfilter = \"COHAM-Smooth\"\n", "f.toml")),
            None,
            None,
        )
        .unwrap();
        assert_eq!(r.platform, "nastar");
        assert_eq!(r.config.filter, FilterKind::CohamSmooth);
        let r = resolve(None, Some("Desdemona"), Some("RM")).unwrap();
        assert_eq!(r.platform, "desdemona");
        assert_eq!(r.config.filter, FilterKind::RocketMan);
    }

    #[test]
    fn errors_name_the_field() {
        let e = resolve(Some(("[platform]\nradius = 3\n", "f.toml")), None, None).unwrap_err();
        assert!(e.contains("unknown field platform.radius"), "{e}");
        let e = resolve(Some(("[platform]\narm_radius = 3\n", "f.toml")), None, None).unwrap_err();
        assert!(
            e.contains("unknown field platform.arm_radius (did you mean arm_radius_m?)"),
            "{e}"
        );
        let e = resolve(None, Some("desdemonaa"), Some("coham")).unwrap_err();
        assert!(e.contains("(did you mean desdemona?)"), "{e}");
        let e = resolve(None, None, Some("cohm")).unwrap_err();
        assert!(e.contains("(did you mean coham?)"), "{e}");
        let e = resolve(
            Some(("[platform]\narm_radius_m = \"x\"\n", "f.toml")),
            None,
            None,
        )
        .unwrap_err();
        assert!(e.contains("platform.arm_radius_m"), "{e}");
        assert!(e.contains("wrong type: expected a number"), "{e}");
        assert!(!e.contains("unknown field"), "{e}");
        let e = resolve(Some(("[platform]\ntilt_axis = 3\n", "f.toml")), None, None).unwrap_err();
        assert!(
            e.contains("platform.tilt_axis: wrong type: expected one of pitch, roll"),
            "{e}"
        );
        let e = resolve(
            Some((
                "[caz]\ng_sim_g = [1.0, 3.0]\nhalf_width_deg = [5.0, 5.0, 4.0]\n",
                "f.toml",
            )),
            None,
            None,
        )
        .unwrap_err();
        assert!(e.contains("g_sim_g has 2, half_width_deg has 3"), "{e}");
        let e = resolve(None, Some("centrifuge_x"), None).unwrap_err();
        assert!(e.contains("desdemona, nastar"), "{e}");
        let e = resolve(
            Some(("[caz]\ng_sim_g = [1.0]\nhalf_width_deg = [5.0]\n", "f.toml")),
            None,
            None,
        )
        .unwrap_err();
        assert!(e.contains("[caz]"), "{e}");
    }
}
