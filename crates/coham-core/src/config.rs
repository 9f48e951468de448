//! The whole configuration of the cueing, in the units people write (deg, G, m, s): the
//! sections, each declared once in its block's module (see [`crate::schema`]), gathered here;
//! the walk over all of them, lookups by name, the range check of the whole, and the error
//! messages that state a field's range.
//!
//! TOML layout (every section optional): top-level `filter`, then `[platform]`, `[g_scale]`,
//! `[stick_law]`, `[caz]`, `[coham]`, `[coham_smooth]`, `[predictive]`, `[input_limits]`,
//! `[conditioning]`, `[perception]`.

use core::fmt;

use crate::caz::CazConfig;
use crate::conditioning::ConditioningConfig;
use crate::error::ConfigError;
use crate::filters::{
    BuildContext, CohamConfig, CohamSmoothConfig, FilterKind, PredictiveConfig, Sections,
};
use crate::perception::PerceptionConfig;
use crate::platform::PlatformConfig;
use crate::ranges::{Range, TableRange, DT_S};
use crate::schema::{self, ChoiceField, NumberField, TableField, Validate, Visitor};
use crate::table::Table;
use crate::{gscale, stick};

crate::section! {
    /// What counts as a plausible input sample. The defaults: `Nz` in [-5, 12] G (beyond any
    /// fighter's structural limits), |stick| <= 100 lbf (beyond the F-16's ~40 lbf full travel),
    /// hold 0.5 s. These are our choices, not the paper's.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct InputLimits in ["input_limits"] {
        /// Lowest plausible aircraft Nz.
        nz_min_g: f64 = -5.0, number("G", Range::closed(-50.0, 50.0).max_excl().and("below nz_max_g"));
        /// Highest plausible aircraft Nz.
        nz_max_g: f64 = 12.0, number("G", Range::closed(-50.0, 50.0).min_excl().and("above nz_min_g"));
        /// Largest plausible |pitch stick force|.
        stick_pitch_abs_max_lbf: f64 = 100.0, number("lbf", Range::closed(1.0, 1000.0));
        /// How long a bad input is bridged by the last valid one before the ramp to the safe
        /// state (1 G, stick free).
        fault_hold_s: f64 = 0.5, number("s", Range::closed(0.0, 60.0));
    }
}

/// Everything the cueing needs, in the units people write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CueConfig {
    /// Which filter runs.
    pub filter: FilterKind,
    /// The centrifuge.
    pub platform: PlatformConfig,
    /// Calc Gact: aircraft `Nz` [G] -> simulator G [G].
    pub g_scale: Table,
    /// Calc G-lead's stick law: pitch stick [lbf] -> incremental `Nz` [G].
    pub stick_law: Table,
    /// The Coherent Alignment Zone against G.
    pub caz: CazConfig,
    /// COHAM parameters (COHAM and `coham-smooth`).
    pub coham: CohamConfig,
    /// `coham-smooth` parameters.
    pub coham_smooth: CohamSmoothConfig,
    /// `predictive` parameters.
    pub predictive: PredictiveConfig,
    /// Input plausibility and fault handling.
    pub input_limits: InputLimits,
    /// Input conditioning (between the screening and Calc Gact).
    pub conditioning: ConditioningConfig,
    /// The perception models' parameters (no cueing output depends on them).
    pub perception: PerceptionConfig,
}

impl Default for CueConfig {
    /// COHAM on Desdemona with the paper's parameters.
    fn default() -> Self {
        CueConfig {
            filter: FilterKind::Coham,
            platform: PlatformConfig::desdemona(),
            g_scale: gscale::default_table(),
            stick_law: stick::default_table(),
            caz: CazConfig::default(),
            coham: CohamConfig::default(),
            coham_smooth: CohamSmoothConfig::default(),
            predictive: PredictiveConfig::default(),
            input_limits: InputLimits::default(),
            conditioning: ConditioningConfig::default(),
            perception: PerceptionConfig::DEFAULT,
        }
    }
}

impl CueConfig {
    /// The defaults of a platform preset (see [`PlatformConfig::PRESETS`]) running `filter`.
    pub fn preset(platform: &str, filter: FilterKind) -> Option<Self> {
        Some(CueConfig {
            filter,
            platform: PlatformConfig::preset(platform)?,
            ..CueConfig::default()
        })
    }

    /// Visit every field, section by section (the schema; see [`crate::schema`]).
    pub fn visit<V: Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
        schema::choice(v, "", "filter", "The cueing filter.", &mut self.filter)?;
        self.platform.visit(v)?;
        v.table(&gscale::TABLE, &mut self.g_scale)?;
        v.table(&stick::TABLE, &mut self.stick_law)?;
        self.caz.visit(v)?;
        self.coham.visit(v)?;
        self.coham_smooth.visit(v)?;
        self.predictive.visit(v)?;
        self.input_limits.visit(v)?;
        self.conditioning.visit(v)?;
        self.perception.visit(v)
    }

    /// The filters' own sections, for [`AnyFilter::try_build`](crate::filters::AnyFilter::try_build).
    pub fn filter_sections(&self) -> Sections<'_> {
        Sections {
            coham: &self.coham,
            coham_smooth: &self.coham_smooth,
            predictive: &self.predictive,
        }
    }

    /// What a filter is built with besides its own sections, at sample time `dt_s`.
    pub fn build_context(&self, dt_s: f64) -> BuildContext<'_> {
        BuildContext {
            dt_s,
            platform: &self.platform,
            caz: &self.caz,
            g_scale: &self.g_scale,
            stick_law: &self.stick_law,
        }
    }

    /// Check every field against its declared range, in schema order; the first field outside
    /// its range is named. (Relations between fields are the blocks' `try_build`s' to check.)
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut copy = *self;
        copy.visit(&mut Validate)
    }
}

/// One entry of the flattened schema, for listing (see [`fields`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Field {
    /// A number.
    Number(NumberField),
    /// A table.
    Table(TableField),
    /// A choice.
    Choice(ChoiceField),
}

/// Calls `f` on every field of the schema, in order (sections in TOML order).
pub fn fields(mut f: impl FnMut(Field)) {
    struct Lister<F>(F);
    impl<F: FnMut(Field)> Visitor for Lister<F> {
        type Error = core::convert::Infallible;
        fn number(&mut self, field: &NumberField, _: &mut f64) -> Result<(), Self::Error> {
            (self.0)(Field::Number(*field));
            Ok(())
        }
        fn table(&mut self, field: &TableField, _: &mut Table) -> Result<(), Self::Error> {
            (self.0)(Field::Table(*field));
            Ok(())
        }
        fn choice(&mut self, field: &ChoiceField, _: &mut usize) -> Result<(), Self::Error> {
            (self.0)(Field::Choice(*field));
            Ok(())
        }
    }
    let mut cfg = CueConfig::default();
    let Ok(()) = cfg.visit(&mut Lister(&mut f));
}

/// Calls `f` on every declared range: the sample time's, then every number field's and every
/// table list's, in schema order.
pub fn ranges(mut f: impl FnMut(&Range)) {
    f(&DT_S);
    fields(|field| match field {
        Field::Number(n) => f(&n.range),
        Field::Table(t) => {
            f(&t.x_range);
            f(&t.y_range);
        }
        Field::Choice(_) => {}
    });
}

/// The declared range of `field` (a dotted name: `platform.arm_radius_m`, a table's list
/// `g_scale.nz_g`, or `dt_s`).
pub fn find_range(field: &str) -> Option<Range> {
    let mut out = None;
    ranges(|r| {
        if out.is_none() && r.field == field {
            out = Some(*r);
        }
    });
    out
}

/// The accepted values of the table in section `section`, if it is one.
pub fn table_range(section: &str) -> Option<TableRange> {
    let mut out = None;
    fields(|f| {
        if let Field::Table(t) = f {
            if t.section == section {
                out = Some(TableRange {
                    section: t.section,
                    x: t.x_range,
                    y: t.y_range,
                });
            }
        }
    });
    out
}

impl fmt::Display for ConfigError {
    /// `config field `platform.arm_radius_m`: expected a value inside its documented range
    /// (accepted: 0.1 to 100 m)`: the field, what was expected, and its declared range (a
    /// table's: its rule and its lists' ranges).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "config field `{}`: expected {}",
            self.field(),
            self.expected()
        )?;
        if let Some(range) = find_range(self.field()) {
            write!(f, " (accepted: {range})")
        } else if let Some(table) = table_range(self.field()) {
            write!(f, " (accepted: {table})")
        } else {
            Ok(())
        }
    }
}

/// The longest name [`closest_name`] compares (bytes); longer names are never suggested.
const NAME_MAX: usize = 64;

/// Levenshtein distance between two names of at most 64 bytes (`usize::MAX` for a longer one),
/// without allocating.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() > NAME_MAX || b.len() > NAME_MAX {
        return usize::MAX;
    }
    let mut row = [0usize; NAME_MAX + 1];
    for (j, r) in row.iter_mut().enumerate().take(b.len() + 1) {
        *r = j;
    }
    for (i, &ca) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (row[j] + 1).min(cur + 1).min(prev + usize::from(ca != cb));
            prev = cur;
        }
    }
    row[b.len()]
}

/// The candidate closest to `name` (ASCII case ignored), if it is close: at most a third of its
/// length edited. What "did you mean" suggests in the C ABI's and the live server's messages
/// (Python's use `difflib`).
pub fn closest_name<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let mut lower = [0u8; NAME_MAX];
    let n = name.len().min(NAME_MAX);
    for (l, c) in lower.iter_mut().zip(name.bytes()) {
        *l = c.to_ascii_lowercase();
    }
    let name = core::str::from_utf8(&lower[..n]).unwrap_or(name);
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= c.len().max(3) / 3)
        .min()
        .map(|(_, c)| c)
}

/// What [`by_name`] does with the field it finds.
#[derive(Clone, Copy, Debug)]
pub enum Access<'a> {
    /// Set a number field.
    SetNumber(f64),
    /// Read a number field (the value comes back from [`by_name`]).
    GetNumber,
    /// Set a choice field to the option of this name (`filter` also takes its aliases).
    SetChoice(&'a str),
    /// Set a table from its x and y lists.
    SetTable(&'a [f64], &'a [f64]),
}

/// Why [`by_name`] refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ByNameError {
    /// No field of that name (or of that kind).
    UnknownField,
    /// The field exists, but the value does not fit it (unknown option, bad table).
    BadValue,
}

struct ByName<'a> {
    name: &'a str,
    access: Access<'a>,
    got: f64,
    found: bool,
}

fn dotted_eq(section: &str, name: &str, dotted: &str) -> bool {
    if section.is_empty() {
        return dotted == name;
    }
    dotted.len() == section.len() + 1 + name.len()
        && dotted.starts_with(section)
        && dotted.as_bytes()[section.len()] == b'.'
        && dotted.ends_with(name)
}

impl Visitor for ByName<'_> {
    type Error = ByNameError;
    fn number(&mut self, f: &NumberField, value: &mut f64) -> Result<(), ByNameError> {
        if dotted_eq(f.section, f.name, self.name) {
            self.found = true;
            match self.access {
                Access::SetNumber(v) => *value = v,
                Access::GetNumber => self.got = *value,
                _ => return Err(ByNameError::UnknownField),
            }
        }
        Ok(())
    }
    fn table(&mut self, f: &TableField, value: &mut Table) -> Result<(), ByNameError> {
        if f.section == self.name {
            self.found = true;
            match self.access {
                Access::SetTable(x, y) => {
                    *value = Table::try_new(x, y, f.section).map_err(|_| ByNameError::BadValue)?
                }
                _ => return Err(ByNameError::UnknownField),
            }
        }
        Ok(())
    }
    fn choice(&mut self, f: &ChoiceField, index: &mut usize) -> Result<(), ByNameError> {
        if dotted_eq(f.section, f.name, self.name) {
            self.found = true;
            match self.access {
                Access::SetChoice(option) => {
                    let option = if f.section.is_empty() && f.name == "filter" {
                        FilterKind::from_name(option)
                            .map(|k| k.name())
                            .unwrap_or(option)
                    } else {
                        option
                    };
                    *index = f
                        .options
                        .iter()
                        .position(|o| *o == option)
                        .ok_or(ByNameError::BadValue)?
                }
                _ => return Err(ByNameError::UnknownField),
            }
        }
        Ok(())
    }
}

/// Read or write one field of `config` by its name as the TOML files spell it
/// (`"platform.tilt_acc_max_deg_s2"`, a table's section `"caz"`, `"filter"`): what the C ABI's
/// setters and the live server's config reader use, so no field is listed by hand anywhere.
/// `config` changes only on success; a number read comes back as `Ok(value)` (0 otherwise).
pub fn by_name(config: &mut CueConfig, name: &str, access: Access<'_>) -> Result<f64, ByNameError> {
    let mut v = ByName {
        name,
        access,
        got: 0.0,
        found: false,
    };
    let mut copy = *config;
    copy.visit(&mut v)?;
    if !v.found {
        return Err(ByNameError::UnknownField);
    }
    *config = copy;
    Ok(v.got)
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::format;

    fn find(field: &str) -> Option<Range> {
        find_range(field)
    }

    fn table(section: &str) -> Option<TableRange> {
        table_range(section)
    }

    #[test]
    fn ranges_print_as_people_write_them() {
        let t = |field: &str| format!("{}", find(field).unwrap());
        assert_eq!(t("platform.arm_radius_m"), "0.1 to 100 m");
        assert_eq!(t("dt_s"), "1e-5 to 1 s");
        assert_eq!(
            t("platform.yaw_rate_max_deg_s"),
            "at least 1 deg/s, or inf (no limit)"
        );
        assert_eq!(t("coham_smooth.acc_reserve_norm"), "at least 0, below 0.95");
        assert_eq!(
            t("predictive.knots"),
            "a whole number 2 to 40; at most 0.2 s and at least dt_s apart"
        );
        assert_eq!(
            t("predictive.replan_s"),
            "at least 0.001 s; at most the horizon less one knot spacing"
        );
        assert_eq!(
            t("predictive.rate_weight"),
            "0 to 1e6; rate, acc and deviation weights not all 0"
        );
        assert_eq!(
            format!("{}", table("g_scale").unwrap()),
            "2-16 finite points, x rising strictly (finite slopes); nz_g -1000 to 1000 G; g_sim_g 1 to 20 G"
        );
    }

    #[test]
    fn the_closest_name_is_suggested_only_when_close() {
        assert_eq!(edit_distance("arm_radius", "arm_radius_m"), 2);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        let names = ["arm_radius_m", "head_offset_m", "tilt_min_deg"];
        assert_eq!(closest_name("ARM_RADIUS", names), Some("arm_radius_m"));
        assert_eq!(closest_name("yaw", names), None);
        assert_eq!(edit_distance(&"x".repeat(65), "x"), usize::MAX);
    }

    #[test]
    fn names_are_unique_and_carry_units() {
        let mut names: [(&str, &str); 128] = [("", ""); 128];
        let mut n = 0;
        fields(|f| {
            let (s, name) = match f {
                Field::Number(x) => (x.section, x.name),
                Field::Table(x) => (x.section, x.x_name),
                Field::Choice(x) => (x.section, x.name),
            };
            for (ps, pn) in &names[..n] {
                assert!(!(*ps == s && *pn == name), "duplicate field {s}.{name}");
            }
            names[n] = (s, name);
            n += 1;
            if let Field::Number(x) = f {
                assert!(!x.unit.is_empty() && !x.doc.trim().is_empty(), "{s}.{name}");
                let unit = if x.unit == "-" { "" } else { x.unit };
                assert_eq!(x.range.unit, unit, "{s}.{name}");
                assert_eq!(x.range.field, format!("{s}.{name}"));
            }
        });
        assert!(n > 20, "the schema lists every field ({n})");
    }

    /// Every section a filter lists is a section of the schema (and holds numbers).
    #[test]
    fn listed_sections_are_schema_sections() {
        for info in FilterKind::INFO {
            for section in info.sections {
                let mut found = false;
                fields(|f| {
                    if let Field::Number(x) = f {
                        found |= x.section == *section;
                    }
                });
                assert!(found, "{}: no section [{section}] in the schema", info.name);
            }
        }
    }
}
