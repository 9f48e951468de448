//! `coham serve`: the live cueing server a simulator host drives over UDP.
//!
//! - [`wire`]: wire format v1 (input 48 bytes, control 48 bytes, output 96 bytes, CRC-32),
//!   `docs/protocol.md`.
//! - [`engine`]: admitting packets (framing, checksum, sequence), the start, stepping the core.
//! - [`supervisor`]: the soft stop, the resume and the fault ramp (the state machine).
//! - [`server`]: sockets, the lockstep and internal clocks, the time check, the watchdog, the
//!   reports.
//! - [`latency`]: the in-to-out latency histogram the server keeps and reports.
//! - [`record`]: every cycle in `coham cue`'s run format, crash-safe.
//! - [`config`]: the same TOML configs as `coham cue`, read through the core's schema.

pub mod config;
pub mod engine;
pub mod latency;
pub mod record;
pub mod server;
pub mod supervisor;
pub mod wire;

/// A number for a message, short whatever its size: `1e-300`, never three hundred digits;
/// at most six decimals otherwise.
pub fn short(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x != 0.0 && !(1e-4..1e9).contains(&x.abs()) {
        return format!("{x:e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn short_numbers() {
        assert_eq!(super::short(1e-300), "1e-300");
        assert_eq!(super::short(-2.5e12), "-2.5e12");
        assert_eq!(super::short(100.0), "100");
        assert_eq!(super::short(0.01), "0.01");
        assert_eq!(super::short(1.0 / 3.0), "0.333333");
        assert_eq!(super::short(0.0), "0");
        assert_eq!(super::short(f64::NAN), "NaN");
    }
}
