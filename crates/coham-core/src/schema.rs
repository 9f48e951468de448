//! The configuration schema: the one description of every config field, from which the Python
//! dataclasses, the PyO3 dict parsing, the C ABI's named setters and the TOML layout are derived.
//!
//! Each config struct lists its fields once, in a `visit` method, with their section, name, unit
//! and meaning. A [`Visitor`] then reads or writes them: the bindings implement visitors that
//! parse a Python dict or look up a dotted C name; [`CueConfig::visit`](crate::CueConfig::visit)
//! walks the whole configuration. Adding a field means adding one `visit` line next to it.
//!
//! Field names carry their unit suffix and are spelt the same everywhere (Rust, Python, TOML,
//! C): a field is addressed as `section.name`, e.g. `platform.tilt_acc_max_deg_s2`; the filter
//! choice lives in the top-level section `""` and is addressed as `filter`.

use crate::table::Table;

/// A number field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NumberField {
    /// TOML section (`"platform"`, `"coham"`, ...).
    pub section: &'static str,
    /// Field name with its unit suffix.
    pub name: &'static str,
    /// Unit as people write it (`"deg/s^2"`, `"G"`, `"-"`); `inf` means no limit where noted.
    pub unit: &'static str,
    /// What it means, in one sentence.
    pub doc: &'static str,
}

/// A piecewise-linear table field: a section of its own with an x list and a y list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableField {
    /// TOML section holding the two lists.
    pub section: &'static str,
    /// Name of the x list (unit suffix included).
    pub x_name: &'static str,
    /// Name of the y list (unit suffix included).
    pub y_name: &'static str,
    /// What it means.
    pub doc: &'static str,
}

/// A choice among named options, stored as the index of the option.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChoiceField {
    /// TOML section (`""` for the top level).
    pub section: &'static str,
    /// Field name.
    pub name: &'static str,
    /// The accepted names, in index order.
    pub options: &'static [&'static str],
    /// What it means.
    pub doc: &'static str,
}

/// Reads or writes the fields of a configuration. Each method gets the field's description and
/// mutable access to its value; a visitor that only reads leaves the value alone.
pub trait Visitor {
    /// The error a visitor may stop with (e.g. a type error while parsing a dict).
    type Error;
    /// A number field.
    fn number(&mut self, field: &NumberField, value: &mut f64) -> Result<(), Self::Error>;
    /// A table field.
    fn table(&mut self, field: &TableField, value: &mut Table) -> Result<(), Self::Error>;
    /// A choice field; `index` is an index into `field.options` and a visitor that writes it
    /// must keep it in range.
    fn choice(&mut self, field: &ChoiceField, index: &mut usize) -> Result<(), Self::Error>;
}

/// Shorthand used by the config structs' `visit` methods.
pub(crate) fn number<V: Visitor>(
    v: &mut V,
    section: &'static str,
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    value: &mut f64,
) -> Result<(), V::Error> {
    v.number(
        &NumberField {
            section,
            name,
            unit,
            doc,
        },
        value,
    )
}

/// One entry of the flattened schema, for listing (see [`fields`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    let mut cfg = crate::CueConfig::default();
    let Ok(()) = cfg.visit(&mut Lister(&mut f));
}

/// What [`by_name`] does with the field it finds.
#[derive(Clone, Copy, Debug)]
pub enum Access<'a> {
    /// Set a number field.
    SetNumber(f64),
    /// Read a number field (the value comes back from [`by_name`]).
    GetNumber,
    /// Set a choice field to the option of this name (`filter` also takes `rm`).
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
                    let option = if f.name == "filter" {
                        crate::FilterKind::from_name(option)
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
pub fn by_name(
    config: &mut crate::CueConfig,
    name: &str,
    access: Access<'_>,
) -> Result<f64, ByNameError> {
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
                assert!(!x.unit.is_empty() && !x.doc.is_empty(), "{s}.{name}");
            }
        });
        assert!(n > 20, "the schema lists every field ({n})");
    }
}
