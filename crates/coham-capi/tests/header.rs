//! The committed `include/coham.h` must be what cbindgen generates from the current source, with
//! the output struct written from the core's one declaration of the columns (`COLUMNS`: cbindgen
//! does not expand the macro that declares `CueOutput`).
//! `COHAM_BLESS=1 cargo test -p coham-capi --test header` (or `make header`) rewrites it.

use std::path::PathBuf;

/// `typedef struct CueOutput {...} CueOutput;` from `coham_core::COLUMNS`, in cbindgen's style.
fn output_struct() -> String {
    let mut out = String::from(
        "/*\n One output sample, SI units (the core's `CueOutput`, declared once with its columns in\n \
         coham-core's columns.rs). Rates and accelerations are backward differences over `dt_s`.\n */\n\
         typedef struct CueOutput {\n",
    );
    for c in coham_core::COLUMNS.iter() {
        let edge = if c.name == c.field {
            String::new()
        } else {
            format!("; column `{}` [{}]", c.name, c.unit)
        };
        out += &format!(
            "  /*\n   {} [{}]{edge}.\n   */\n  double {};\n",
            c.doc, c.si_unit, c.field
        );
    }
    out += "  /*\n   Status bits (coham-core's flags.rs; the README lists them).\n   */\n  uint32_t flags;\n} CueOutput;\n";
    out += "\n/*\n An X-macro over CueOutput's double fields, in order: `COHAM_OUTPUT_FIELDS(X)` expands to\n \
            `X(g_demand_g) X(g_act_g) ...` (a host's table of fields, without listing them).\n */\n\
            #define COHAM_OUTPUT_FIELDS(X)";
    for c in coham_core::COLUMNS.iter() {
        out += &format!(" \\\n  X({})", c.field);
    }
    out += "\n";
    out
}

#[test]
fn committed_header_matches_cbindgen() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    config.after_includes = Some(format!("\n{}", output_struct()));
    let bindings = cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen could not parse the crate");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let path = dir.join("include/coham.h");
    if std::env::var_os("COHAM_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/coham.h is stale: run `make header` and commit it"
    );
}
