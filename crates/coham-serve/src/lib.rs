//! `coham serve`: the live cueing server a simulator host drives over UDP.
//!
//! - [`wire`]: wire format v1 (input 48 bytes, output 96 bytes, CRC-32), `docs/protocol.md`.
//! - [`engine`]: admitting packets (framing, checksum, sequence) and stepping the core.
//! - [`server`]: sockets, the lockstep and internal clocks, the watchdog, the reports.
//! - [`record`]: every cycle in `coham cue`'s run format, crash-safe.
//! - [`config`]: the same TOML configs as `coham cue`, read through the core's schema.

pub mod config;
pub mod engine;
pub mod record;
pub mod server;
pub mod wire;
