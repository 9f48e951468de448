#![allow(missing_docs)]
//! Shared helpers for the golden tests: read `testdata/golden` CSV and TOML without extra crates.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::PathBuf;

pub fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../testdata/golden")
}

/// Columns of a golden CSV by header name.
pub struct Csv {
    pub cols: HashMap<String, Vec<f64>>,
    pub rows: usize,
}

impl Csv {
    pub fn read(name: &str) -> Csv {
        let path = golden_dir().join(name);
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_owned)
            .collect();
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
        let mut rows = 0;
        for (i, line) in lines.enumerate() {
            for (j, field) in line.split(',').enumerate() {
                let v = field
                    .parse()
                    .unwrap_or_else(|_| panic!("{name} row {}: column {}", i + 2, header[j]));
                data[j].push(v);
            }
            rows += 1;
        }
        Csv {
            cols: header.into_iter().zip(data).collect(),
            rows,
        }
    }

    pub fn col(&self, name: &str) -> &[f64] {
        self.cols
            .get(name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// `key = number` entries of a flat TOML file (sections prefix their keys as `section.key`).
pub fn toml_numbers(name: &str) -> HashMap<String, f64> {
    let text = std::fs::read_to_string(golden_dir().join(name)).unwrap();
    let mut section = String::new();
    let mut out = HashMap::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line.trim_matches(|c| c == '[' || c == ']').to_owned() + ".";
        } else if let Some((k, v)) = line.split_once('=') {
            let (k, v) = (k.trim(), v.trim());
            if let Ok(x) = v.parse::<f64>() {
                out.insert(format!("{section}{k}"), x);
            } else if let Some(list) = v.strip_prefix('[').and_then(|v| v.strip_suffix(']')) {
                // A list of numbers: `key.0`, `key.1`, ...; anything else in it is a test error.
                for (i, x) in list.split(',').enumerate() {
                    let x = x.trim().parse::<f64>().unwrap_or_else(|_| {
                        panic!("{name}: {section}{k}[{i}] is not a number: {x:?}")
                    });
                    out.insert(format!("{section}{k}.{i}"), x);
                }
            }
        }
    }
    out
}

/// Assert `got` matches `want` within `tol`; on failure name the worst row and its time.
pub fn assert_close(case: &str, column: &str, t: &[f64], got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{case}: {column} length");
    let (mut worst, mut at) = (0.0f64, 0usize);
    for i in 0..got.len() {
        let e = (got[i] - want[i]).abs();
        if !(e <= worst) {
            worst = e;
            at = i;
        }
    }
    assert!(
        worst <= tol,
        "{case}: column {column} differs by {worst:e} (> {tol:e}) at row {at}, t = {} s: core {} vs reference {}",
        t[at], got[at], want[at]
    );
}
