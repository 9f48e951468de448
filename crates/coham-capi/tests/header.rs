//! The committed `include/coham.h` must be what cbindgen generates from the current source.
//! `COHAM_BLESS=1 cargo test -p coham-capi --test header` (or `make header`) rewrites it.

use std::path::PathBuf;

#[test]
fn committed_header_matches_cbindgen() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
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
