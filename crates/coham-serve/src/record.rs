//! `--record FILE.csv`: every cycle in `coham cue`'s run format (the log's columns, the filter's
//! output columns in their edge units, `status_flags`), plus the server's columns (`in_seq`,
//! `host_t_s` and the packet counters), with the provenance record as the JSON sidecar
//! `FILE.csv.json` that `coham summary`, `compare` and `report` read.
//!
//! Crash-safe: rows are written on the recorder's own thread (a cycle never waits for the disk;
//! a full queue drops the row and counts it) and handed to the operating system in whole lines,
//! one `write` per flush interval, so a SIGKILL loses at most the last interval and never leaves
//! a torn line; the sidecar is written by rename, at the start and again at exit with the final
//! counters.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use coham_core::{FilterKind, COLUMNS};

use crate::engine::{Cycle, Snapshot};

/// One recorded cycle.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Server time since start [s].
    pub t_s: f64,
    /// The host's time stamp of the sample used [s].
    pub host_t_s: f64,
    /// The cycle.
    pub cycle: Cycle,
    /// The counters after it.
    pub counters: Snapshot,
}

/// The server's columns after the run format's.
const SERVER_COLUMNS: [&str; 14] = [
    "in_seq",
    "host_t_s",
    "cycles",
    "packets_valid",
    "packets_malformed",
    "packets_duplicate",
    "packets_out_of_order",
    "resyncs",
    "watchdog_cycles",
    "overruns",
    "record_rows_dropped",
    "time_faults",
    "time_fault_cycles",
    "send_failed",
];

/// The CSV header for `filter`.
pub fn header(filter: FilterKind) -> String {
    let mut h = String::from("t_s,nz_g,stick_pitch_lbf");
    for c in COLUMNS.iter().filter(|c| c.produced_by(filter)) {
        h.push(',');
        h.push_str(c.name);
    }
    h.push_str(",status_flags");
    for c in SERVER_COLUMNS {
        h.push(',');
        h.push_str(c);
    }
    h.push('\n');
    h
}

fn push_row(buf: &mut Vec<u8>, filter: FilterKind, r: &Row) {
    // `{}` prints the shortest decimal that reads back as the same f64: the record is exact.
    let o = &r.cycle.output;
    let _ = write!(
        buf,
        "{},{},{}",
        r.t_s, r.cycle.nz_g, r.cycle.stick_pitch_lbf
    );
    for c in COLUMNS.iter().filter(|c| c.produced_by(filter)) {
        let _ = write!(buf, ",{}", (c.get)(o) * c.scale);
    }
    let n = &r.counters;
    let _ = writeln!(
        buf,
        ",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.cycle.packet.status_flags,
        r.cycle.packet.in_seq,
        r.host_t_s,
        n.cycles,
        n.valid,
        n.malformed,
        n.duplicate,
        n.out_of_order,
        n.resyncs,
        n.watchdog_cycles,
        n.overruns,
        n.record_dropped,
        n.time_faults,
        n.time_fault_cycles,
        n.send_failed
    );
}

/// An I/O error as the operator should read it: a full disk and a file-size limit (`ulimit -f`,
/// systemd's `LimitFSIZE`: `coham-serve` ignores SIGXFSZ, so the write fails with EFBIG instead
/// of the signal killing the server) are named.
pub fn describe(e: &std::io::Error) -> String {
    match e.raw_os_error() {
        Some(libc::ENOSPC) => format!("{e} (the disk is full)"),
        Some(libc::EFBIG) => {
            format!("{e} (the file-size limit: ulimit -f, or LimitFSIZE in systemd)")
        }
        Some(libc::EDQUOT) => format!("{e} (the disk quota)"),
        _ => e.to_string(),
    }
}

/// Write `text` to `path` by a temporary file renamed into place.
pub fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp",
        path.file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("record")
    ));
    {
        let mut f = File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// The provenance sidecar's path: `FILE.csv.json`.
pub fn sidecar(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// UTC now as ISO 8601 (`2026-12-14T20:05:22+00:00`), from the civil calendar algorithm of
/// H. Hinnant ("chrono-Compatible Low-Level Date Algorithms").
pub fn utc_now_iso() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}+00:00",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Run the recorder until the sending side hangs up: rows from `rx` into `path`, flushed every
/// `flush` (and when 1 MiB is pending). Returns the rows written.
pub fn run(
    path: &Path,
    filter: FilterKind,
    rx: Receiver<Row>,
    flush: Duration,
) -> std::io::Result<u64> {
    let mut file = File::create(path)?;
    file.write_all(header(filter).as_bytes())?;
    let mut buf: Vec<u8> = Vec::with_capacity(1 << 20);
    let mut last_flush = Instant::now();
    let mut rows = 0u64;
    loop {
        let done = match rx.recv_timeout(flush) {
            Ok(r) => {
                push_row(&mut buf, filter, &r);
                rows += 1;
                false
            }
            Err(RecvTimeoutError::Timeout) => false,
            Err(RecvTimeoutError::Disconnected) => true,
        };
        if done || buf.len() >= 1 << 20 || last_flush.elapsed() >= flush {
            file.write_all(&buf)?; // whole lines only
            buf.clear();
            last_flush = Instant::now();
        }
        if done {
            file.sync_data()?;
            return Ok(rows);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates() {
        let s = utc_now_iso();
        assert_eq!(s.len(), 25, "{s}");
        assert!(s.starts_with("20") && s.ends_with("+00:00"), "{s}");
    }
}
