//! The configuration schema: how a config section declares its fields once, and the visitors
//! that read or write them.
//!
//! A section is declared by [`section!`](crate::section): one line per field, carrying its name
//! (unit suffix included), type, default, unit, accepted range and doc. From that one line come
//! the struct and its field's doc, `DEFAULT` and `Default`, the section's `visit` (the walk every
//! binding uses: Python's dict parsing and `config_schema()`, the C ABI's and the live server's
//! named access, TOML), the range check whose error names `section.field` and states the range,
//! the range text in errors and in `docs/configuration.md`, and the property tests' strategies
//! (`tests/physics.rs` draws every field from its declared range). Adding a field means one line
//! in its section and its use in the block (docs/extending.md).
//!
//! Field names carry their unit suffix and are spelt the same everywhere (Rust, Python, TOML,
//! C): a field is addressed as `section.name`, e.g. `platform.tilt_acc_max_deg_s2`; the filter
//! choice lives in the top-level section `""` and is addressed as `filter`. The walk over the
//! whole configuration, and lookups by name, are [`crate::config`]'s.

use crate::error::ConfigError;
use crate::ranges::Range;
use crate::table::Table;

/// A number field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NumberField {
    /// TOML section (`"platform"`, `"coham"`, ...).
    pub section: &'static str,
    /// Field name with its unit suffix.
    pub name: &'static str,
    /// Unit as people write it (`"deg/s^2"`, `"G"`, `"-"`); `inf` means no limit where noted.
    pub unit: &'static str,
    /// What it means, in one sentence.
    pub doc: &'static str,
    /// Its accepted range (named `section.name`).
    pub range: Range,
}

/// A piecewise-linear table field: a section of its own with an x list and a y list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableField {
    /// TOML section holding the two lists.
    pub section: &'static str,
    /// Name of the x list (unit suffix included).
    pub x_name: &'static str,
    /// Name of the y list (unit suffix included).
    pub y_name: &'static str,
    /// What it means.
    pub doc: &'static str,
    /// The accepted range of every x value (named `section.x_name`).
    pub x_range: Range,
    /// The accepted range of every y value (named `section.y_name`).
    pub y_range: Range,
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

/// A closed set of named options (an enum a choice field holds).
pub trait Choice: Copy + Sized {
    /// The names, in index order.
    const NAMES: &'static [&'static str];
    /// This option's index into [`Choice::NAMES`].
    fn index(self) -> usize;
    /// The option at `index`, if any.
    fn from_index(index: usize) -> Option<Self>;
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

/// Visit a choice field holding a [`Choice`] (what [`section!`](crate::section) expands to).
pub fn choice<V: Visitor, C: Choice>(
    v: &mut V,
    section: &'static str,
    name: &'static str,
    doc: &'static str,
    value: &mut C,
) -> Result<(), V::Error> {
    let mut index = value.index();
    v.choice(
        &ChoiceField {
            section,
            name,
            options: C::NAMES,
            doc,
        },
        &mut index,
    )?;
    *value = C::from_index(index).unwrap_or(*value);
    Ok(())
}

/// The visitor that checks every field against its declared range: the first field outside it
/// is named ([`ConfigError::OutOfRange`], or [`ConfigError::NonFinite`] for NaN and a refused
/// `inf`). Relations between fields are the blocks' `try_build`s' to check.
pub struct Validate;

impl Visitor for Validate {
    type Error = ConfigError;
    fn number(&mut self, f: &NumberField, value: &mut f64) -> Result<(), ConfigError> {
        f.range.check(*value).map(|_| ())
    }
    fn table(&mut self, f: &TableField, value: &mut Table) -> Result<(), ConfigError> {
        for (r, values) in [(&f.x_range, value.xs()), (&f.y_range, value.ys())] {
            for &v in values {
                r.check(v)?;
            }
        }
        Ok(())
    }
    fn choice(&mut self, _: &ChoiceField, _: &mut usize) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// The visitor that finds the declared dotted name (`'static`, for errors) of a number field.
pub struct FindName<'a> {
    /// The field's name within its section.
    pub name: &'a str,
    /// The dotted name found (`""` until then).
    pub dotted: &'static str,
}

impl Visitor for FindName<'_> {
    type Error = core::convert::Infallible;
    fn number(&mut self, f: &NumberField, _: &mut f64) -> Result<(), Self::Error> {
        if f.name == self.name {
            self.dotted = f.range.field;
        }
        Ok(())
    }
    fn table(&mut self, _: &TableField, _: &mut Table) -> Result<(), Self::Error> {
        Ok(())
    }
    fn choice(&mut self, _: &ChoiceField, _: &mut usize) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Declares a config section once: the struct, its defaults, its schema walk and its range
/// check, from one line per field.
///
/// ```text
/// section! {
///     /// The struct's doc.
///     #[derive(Clone, Copy, Debug, PartialEq)]
///     pub struct InputLimits in ["input_limits"] {
///         /// Lowest plausible aircraft Nz.
///         nz_min_g: f64 = -5.0, number("G", Range::closed(-50.0, 50.0).max_excl().and("below nz_max_g"));
///         /// Which filters are conditioned.
///         mode: ConditioningMode = ConditioningMode::Auto, choice;
///         /// COHAM's four fields, inside this section.
///         coham: CohamConfig = CohamConfig::DEFAULT, nested;
///     }
/// }
/// ```
///
/// Each field is `name: type = default, kind;` under its doc comment (which becomes the struct
/// field's doc and the schema's doc, one sentence or more). The kinds:
///
/// - `number(unit, range)`: an `f64` with its unit as people write it and its accepted
///   [`Range`] (the field's dotted name is filled in);
/// - `choice`: a [`Choice`] enum;
/// - `nested`: another section's struct whose fields live in this section (it must list this
///   section among its own).
///
/// A struct may be declared `in ["a", "b"]`: the same fields in two sections (COHAM's four in
/// `[coham]` and in `[coham_smooth]`); `visit` walks the first, `visit_in` the one named.
///
/// It generates `SECTIONS`, `DEFAULT` (the defaults, `const`), `Default`, `visit`, `visit_in`,
/// `validate` / `validate_in` (every field against its range, in declaration order) and `dotted`
/// (a field's declared dotted name, for a relation's error).
#[macro_export]
macro_rules! section {
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $sections:tt {
            $(
                $(#[doc = $doc:literal])+
                $field:ident : $ty:ty = $default:expr , $kind:ident $( ( $($arg:tt)* ) )? ;
            )*
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[doc = $doc])+ pub $field: $ty, )*
        }

        impl $name {
            /// The sections this struct's fields live in (the first is its own).
            pub const SECTIONS: &'static [&'static str] = &$crate::section!(@list $sections);
            /// The declared defaults.
            pub const DEFAULT: Self = $name { $( $field: $default, )* };

            /// The schema of this struct's own section (see [`crate::schema`]).
            pub fn visit<V: $crate::schema::Visitor>(&mut self, v: &mut V) -> Result<(), V::Error> {
                self.visit_in(v, Self::SECTIONS[0])
            }

            /// The schema of these fields in `section` (one of [`Self::SECTIONS`]; another name
            /// is taken as the first).
            #[allow(unused_variables)]
            pub fn visit_in<V: $crate::schema::Visitor>(
                &mut self,
                v: &mut V,
                section: &'static str,
            ) -> Result<(), V::Error> {
                let which = Self::SECTIONS.iter().position(|s| *s == section).unwrap_or(0);
                let section = Self::SECTIONS[which];
                $(
                    $crate::section!(@visit $kind $( ($($arg)*) )?; v, section, which, $sections,
                        self.$field, $field, concat!($($doc),+));
                )*
                Ok(())
            }

            /// Every field of this section inside its declared range (the first outside it is
            /// named); the relations between fields are the block's `try_build`'s.
            pub fn validate(&self) -> Result<(), $crate::error::ConfigError> {
                self.validate_in(Self::SECTIONS[0])
            }

            /// The dotted name of number field `name` in `section` (`"coham_smooth.g_low_g"`), as
            /// declared, for errors (`""` if there is none).
            pub fn dotted(section: &'static str, name: &str) -> &'static str {
                let mut find = $crate::schema::FindName { name, dotted: "" };
                let mut copy = Self::DEFAULT;
                let Ok(()) = copy.visit_in(&mut find, section);
                find.dotted
            }

            /// [`Self::validate`], the fields named as in `section`.
            pub fn validate_in(&self, section: &'static str) -> Result<(), $crate::error::ConfigError> {
                let mut copy = *self;
                copy.visit_in(&mut $crate::schema::Validate, section)
            }
        }

        impl Default for $name {
            /// The declared defaults ([`Self::DEFAULT`]).
            fn default() -> Self {
                Self::DEFAULT
            }
        }
    };
    (@list [$($s:literal),+ $(,)?]) => { [$($s),+] };
    (@visit number ($unit:literal, $range:expr); $v:ident, $section:ident, $which:ident,
        $sections:tt, $value:expr, $field:ident, $doc:expr) => {{
        const FIELDS: &[$crate::schema::NumberField] =
            &$crate::section!(@numbers $sections, $field, $unit, $range, $doc);
        $v.number(&FIELDS[$which], &mut $value)?;
    }};
    (@numbers [$($s:literal),+ $(,)?], $field:ident, $unit:literal, $range:expr, $doc:expr) => {
        [$($crate::schema::NumberField {
            section: $s,
            name: stringify!($field),
            unit: $unit,
            doc: $doc,
            range: $range.named(concat!($s, ".", stringify!($field)), $unit),
        }),+]
    };
    (@visit choice; $v:ident, $section:ident, $which:ident, $sections:tt, $value:expr,
        $field:ident, $doc:expr) => {
        $crate::schema::choice($v, $section, stringify!($field), $doc, &mut $value)?;
    };
    (@visit nested; $v:ident, $section:ident, $which:ident, $sections:tt, $value:expr,
        $field:ident, $doc:expr) => {
        $value.visit_in($v, $section)?;
    };
}
