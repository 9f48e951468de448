//! Bit-exact snapshots of the golden cases: the FNV-1a 64 hash of every output column's bytes,
//! per case and filter, committed in `testdata/golden/snapshots.csv`. The golden tests compare
//! the core with independent references within stated tolerances; this compares it with its own
//! committed numbers exactly, so a change of any output bit is a visible diff.
//!
//! Each case is the 3/7/5 G pull sequence of `testdata/golden/cue_pulls_*.csv` (its `t_s`,
//! `nz_g` and `stick_pitch_lbf` columns) at 50 Hz, on the `ideal` and `desdemona` presets with
//! every filter at its defaults, trimmed on the first sample. Per column: `si` hashes the
//! core's `CueOutput` field (f64, little-endian; `status_flags`: u32), `edge` the column in edge
//! units (field x scale: what Python's `coham.cue` returns). The same file is checked through
//! the C ABI (`examples/c/replay.c`), the live server in lockstep and Python
//! (`tests/test_snapshots.py`).
//!
//! After a change of the numbers on purpose: `make snapshots` (`COHAM_BLESS=1` here) rewrites the
//! file; commit it with the reason (docs: README "Bit-exact snapshots").

mod common;

use std::fmt::Write as _;

use coham_core::filters::FilterKind;
use coham_core::{Cue, CueConfig, CueInput, CueState, COLUMNS};
use common::{golden_dir, Csv};

const FILE: &str = "snapshots.csv";
const PLATFORMS: [&str; 2] = ["ideal", "desdemona"];
const DT_S: f64 = 0.02;

/// FNV-1a, 64 bits, over `bytes`, continuing from `h` (start: [`FNV_OFFSET`]).
fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}

const FNV_OFFSET: u64 = 0xCBF2_9CE4_8422_2325;

fn hash_f64(values: impl Iterator<Item = f64>) -> u64 {
    values.fold(FNV_OFFSET, |h, v| fnv1a(h, &v.to_le_bytes()))
}

/// The inputs of the golden cases (every `cue_pulls_*.csv` holds the same three columns).
fn inputs() -> Vec<CueInput> {
    let c = Csv::read("cue_pulls_rocketman.csv");
    let d = Csv::read("cue_pulls_desdemona_predictive.csv");
    for name in ["t_s", "nz_g", "stick_pitch_lbf"] {
        assert_eq!(
            c.col(name),
            d.col(name),
            "{name}: the cases share their input"
        );
    }
    (0..c.rows)
        .map(|i| CueInput {
            nz_g: c.col("nz_g")[i],
            stick_pitch_lbf: c.col("stick_pitch_lbf")[i],
        })
        .collect()
}

/// The snapshot file's text, computed from the core now.
fn snapshot_text() -> String {
    let inputs = inputs();
    let mut s = String::from(
        "# Bit-exact snapshots of the golden cases (crates/coham-core/tests/snapshots.rs): FNV-1a 64\n\
         # of every output column's little-endian bytes; si = the core's field, edge = x scale.\n\
         # Regenerate after a change of numbers on purpose: make snapshots (and say why in the commit).\n\
         case,filter,column,field,samples,si_fnv1a64,edge_fnv1a64\n",
    );
    for platform in PLATFORMS {
        for kind in FilterKind::ALL {
            let cfg = CueConfig::preset(platform, *kind).unwrap();
            let cue = Cue::try_build(&cfg, DT_S).unwrap();
            let mut st = CueState::trimmed(&cue, inputs[0]);
            let mut out = vec![coham_core::CueOutput::default(); inputs.len()];
            cue.block(&mut st, &inputs, &mut out);
            let case = format!("cue_pulls_{platform}");
            for col in COLUMNS.iter().filter(|c| c.produced_by(*kind)) {
                let si = hash_f64(out.iter().map(|o| (col.get)(o)));
                let edge = hash_f64(out.iter().map(|o| (col.get)(o) * col.scale));
                writeln!(
                    s,
                    "{case},{},{},{},{},{si:016x},{edge:016x}",
                    kind.name(),
                    col.name,
                    col.field,
                    out.len()
                )
                .unwrap();
            }
            let flags = out
                .iter()
                .fold(FNV_OFFSET, |h, o| fnv1a(h, &o.flags.to_le_bytes()));
            writeln!(
                s,
                "{case},{},status_flags,flags,{},{flags:016x},{flags:016x}",
                kind.name(),
                out.len()
            )
            .unwrap();
        }
    }
    s
}

#[test]
fn outputs_are_bit_identical_to_the_committed_snapshots() {
    let path = golden_dir().join(FILE);
    let now = snapshot_text();
    if std::env::var_os("COHAM_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let committed = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (make snapshots writes it)", path.display()));
    let rows = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| !l.starts_with('#'))
            .map(str::to_owned)
            .collect()
    };
    let (want, got) = (rows(&committed), rows(&now));
    let changed: Vec<String> = got
        .iter()
        .filter(|l| !want.contains(l))
        .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(" "))
        .collect();
    let gone: Vec<&String> = want.iter().filter(|l| !got.contains(l)).collect();
    assert!(
        changed.is_empty() && gone.is_empty(),
        "outputs differ from testdata/golden/{FILE} in {} column(s): {}\n\
         (if the change is on purpose: make snapshots, and say why in the commit)",
        changed.len().max(gone.len()),
        changed.join("; ")
    );
}

#[test]
fn the_hash_is_fnv1a_64() {
    // The published FNV-1a 64 test vectors (Fowler, Noll, Vo: "FNV-1a", isthe.com/chongo/tech/comp/fnv).
    assert_eq!(fnv1a(FNV_OFFSET, b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a(FNV_OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a(FNV_OFFSET, b"foobar"), 0x8594_4171_f739_67e8);
}
