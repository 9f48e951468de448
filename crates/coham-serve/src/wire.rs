//! Wire format v1 (little-endian; `docs/protocol.md`, C structs in `include/coham_wire.h`).
//!
//! Input, host -> server, 48 bytes:
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0 | 4 bytes | `magic` = ASCII "COHM" |
//! | 4 | u16 | `version` = 1 |
//! | 6 | u16 | `kind` = 1 |
//! | 8 | u32 | `seq` (the host's sample counter) |
//! | 12 | u32 | `flags`: bit 0 [`INPUT_FLAG_STOP`], the other bits 0 |
//! | 16 | f64 | `t_s` (host time) |
//! | 24 | f64 | `nz_g` |
//! | 32 | f64 | `stick_pitch_lbf` |
//! | 40 | u32 | `reserved` = 0 |
//! | 44 | u32 | `crc32` (IEEE, as zlib.crc32) of bytes 0-43 |
//!
//! Control, operator or host -> server, the same 48 bytes with `kind` = 3: `command` u32 at
//! 12 ([`Control`]), `omega_centrifuge_rad_s` f64 at 24 and `theta_cabin_rad` f64 at 32 (the
//! drive's state, for [`Control::StartState`]; 0 otherwise), 0 at 16 and 40.
//!
//! Both use room version 1 left: the input's `flags` word had to be 0 and a new `kind`; a v1
//! host that sends `flags` = 0 and no control packets sees no change.
//!
//! Output, server -> host/drive, 96 bytes: `magic` "COHC", `version` u16 = 1, `kind` u16 = 2,
//! `seq` u32 (server counter), `in_seq` u32 (the input sample used), `status_flags` u32 (the
//! core's flags, and the server's bits 16-23: [`FLAG_WATCHDOG`] ...), `reserved` u32, then eight
//! f64 from offset 24: `t_s` (server time since start), `theta_cabin_rad`, `cabin_rate_rad_s`,
//! `cabin_acc_rad_s2`, `omega_centrifuge_rad_s`, `omega_dot_centrifuge_rad_s2`, `mismatch_rad`,
//! `g_sim_g`; then `reserved` u32 at 88 and `crc32` u32 at 92, of bytes 0-91.

/// Input packet size [bytes].
pub const INPUT_LEN: usize = 48;
/// Output packet size [bytes].
pub const OUTPUT_LEN: usize = 96;
/// Input magic.
pub const INPUT_MAGIC: [u8; 4] = *b"COHM";
/// Output magic.
pub const OUTPUT_MAGIC: [u8; 4] = *b"COHC";
/// Protocol version.
pub const VERSION: u16 = 1;
/// Input kind.
pub const KIND_INPUT: u16 = 1;
/// Output kind.
pub const KIND_OUTPUT: u16 = 2;
/// Control kind.
pub const KIND_CONTROL: u16 = 3;
/// Input `flags` bit 0: the host asks for a soft stop (held while set; cleared: resume).
pub const INPUT_FLAG_STOP: u32 = 1 << 0;
/// The input `flags` bits this server knows; a packet with any other bit set is malformed.
pub const INPUT_FLAGS_KNOWN: u32 = INPUT_FLAG_STOP;

/// Status bit set by the server (not the core): no valid input for the watchdog time (internal
/// clock): a fault, handled as one (hold the last input, then the ramp to the safe state).
pub const FLAG_WATCHDOG: u32 = 1 << 16;
/// Server bit: lockstep: the host's `t_s` does not advance by the server's sample time (a host
/// at another rate, a jump, a clock that went back): a fault, handled as one.
pub const FLAG_TIME_FAULT: u32 = 1 << 17;
/// Server bit: a soft stop is requested (the input's stop flag, a control packet, SIGUSR1).
pub const FLAG_STOP_REQUEST: u32 = 1 << 18;
/// Server bit: ramping to the safe state (a stop, or a fault after its hold).
pub const FLAG_STOPPING: u32 = 1 << 19;
/// Server bit: the input is the safe one and the platform has settled at the baseline.
pub const FLAG_STOPPED: u32 = 1 << 20;
/// Server bit: ramping back into cueing (after a stop or a fault, and at the start).
pub const FLAG_RESUMING: u32 = 1 << 21;
/// Server bit: `--rate-hz auto`: the host's rate is not known yet; the start state is held.
pub const FLAG_RATE_LEARNING: u32 = 1 << 22;
/// Server bit: lockstep, during a time fault: no cycle was due by the server's clock when this
/// sample came, so this answer repeats the last command.
pub const FLAG_REPEAT: u32 = 1 << 23;
/// The server's bits, in bit order from 16, for hosts and logs.
pub const SERVER_FLAG_NAMES: [&str; 8] = [
    "watchdog",
    "time_fault",
    "stop_request",
    "stopping",
    "stopped",
    "resuming",
    "rate_learning",
    "repeat",
];

/// One input sample as it came off the wire.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputPacket {
    /// The host's sample counter.
    pub seq: u32,
    /// [`INPUT_FLAG_STOP`] or 0.
    pub flags: u32,
    /// Host time [s]: lockstep checks its steps against the sample time.
    pub t_s: f64,
    /// Aircraft normal load factor [G].
    pub nz_g: f64,
    /// Pitch stick force [lbf], + aft.
    pub stick_pitch_lbf: f64,
}

/// What a control packet asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Command 1: a soft stop (latched until [`Control::Release`]).
    Stop,
    /// Command 2: release a stop requested by [`Control::Stop`] or SIGUSR1.
    Release,
    /// Command 3: the drive's state, where the server starts from (before the first sample).
    StartState {
        /// Arm rate [rad/s].
        omega_centrifuge_rad_s: f64,
        /// Cabin tilt [rad].
        theta_cabin_rad: f64,
    },
}

impl Control {
    fn code(&self) -> u32 {
        match self {
            Control::Stop => 1,
            Control::Release => 2,
            Control::StartState { .. } => 3,
        }
    }
}

/// A datagram the server takes: an input sample or a control packet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Datagram {
    /// Kind 1.
    Input(InputPacket),
    /// Kind 3.
    Control(Control),
}

/// Why an input packet was dropped (counted, never answered).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Malformed {
    /// Not 48 bytes.
    Size,
    /// Not "COHM".
    Magic,
    /// Not version 1.
    Version,
    /// Not kind 1 (or 3), unknown flags or command, or non-zero reserved fields.
    Kind,
    /// The checksum does not match.
    Crc,
}

/// One output sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OutputPacket {
    /// Server counter.
    pub seq: u32,
    /// `seq` of the input sample used.
    pub in_seq: u32,
    /// The core's status flags, and the server's [`FLAG_WATCHDOG`].
    pub status_flags: u32,
    /// Server time since start [s].
    pub t_s: f64,
    /// Cabin tilt [rad].
    pub theta_cabin_rad: f64,
    /// Cabin tilt rate [rad/s].
    pub cabin_rate_rad_s: f64,
    /// Cabin tilt acceleration [rad/s^2].
    pub cabin_acc_rad_s2: f64,
    /// Arm rate [rad/s].
    pub omega_centrifuge_rad_s: f64,
    /// Arm acceleration [rad/s^2].
    pub omega_dot_centrifuge_rad_s2: f64,
    /// Cabin minus true alignment [rad].
    pub mismatch_rad: f64,
    /// Simulator G-level [G].
    pub g_sim_g: f64,
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn f64_at(b: &[u8], i: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    f64::from_le_bytes(a)
}

/// IEEE CRC-32 (zlib's `crc32`).
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// Parse and check an input packet. Values are not judged here (a NaN `nz_g` is a valid packet
/// that the core holds and flags); only the framing is.
pub fn parse_input(b: &[u8]) -> Result<InputPacket, Malformed> {
    match parse_datagram(b)? {
        Datagram::Input(p) => Ok(p),
        Datagram::Control(_) => Err(Malformed::Kind),
    }
}

/// Parse and check an input or a control packet (framing only, as [`parse_input`]).
pub fn parse_datagram(b: &[u8]) -> Result<Datagram, Malformed> {
    if b.len() != INPUT_LEN {
        return Err(Malformed::Size);
    }
    if b[0..4] != INPUT_MAGIC {
        return Err(Malformed::Magic);
    }
    if u16_at(b, 4) != VERSION {
        return Err(Malformed::Version);
    }
    let kind = u16_at(b, 6);
    let word = u32_at(b, 12);
    let known = match kind {
        KIND_INPUT => word & !INPUT_FLAGS_KNOWN == 0,
        KIND_CONTROL => (1..=3).contains(&word) && f64_at(b, 16).to_bits() == 0,
        _ => false,
    };
    if !known || u32_at(b, 40) != 0 {
        return Err(Malformed::Kind);
    }
    if crc32(&b[..44]) != u32_at(b, 44) {
        return Err(Malformed::Crc);
    }
    Ok(if kind == KIND_INPUT {
        Datagram::Input(InputPacket {
            seq: u32_at(b, 8),
            flags: word,
            t_s: f64_at(b, 16),
            nz_g: f64_at(b, 24),
            stick_pitch_lbf: f64_at(b, 32),
        })
    } else {
        Datagram::Control(match word {
            1 => Control::Stop,
            2 => Control::Release,
            _ => Control::StartState {
                omega_centrifuge_rad_s: f64_at(b, 24),
                theta_cabin_rad: f64_at(b, 32),
            },
        })
    })
}

/// Encode a control packet (for operators, hosts and tests).
pub fn encode_control(c: &Control, out: &mut [u8; INPUT_LEN]) {
    let (omega, theta) = match *c {
        Control::StartState {
            omega_centrifuge_rad_s,
            theta_cabin_rad,
        } => (omega_centrifuge_rad_s, theta_cabin_rad),
        _ => (0.0, 0.0),
    };
    out.fill(0);
    out[0..4].copy_from_slice(&INPUT_MAGIC);
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..8].copy_from_slice(&KIND_CONTROL.to_le_bytes());
    out[12..16].copy_from_slice(&c.code().to_le_bytes());
    out[24..32].copy_from_slice(&omega.to_le_bytes());
    out[32..40].copy_from_slice(&theta.to_le_bytes());
    let crc = crc32(&out[..44]);
    out[44..48].copy_from_slice(&crc.to_le_bytes());
}

/// Encode an input packet (for clients and tests).
pub fn encode_input(p: &InputPacket, out: &mut [u8; INPUT_LEN]) {
    out[0..4].copy_from_slice(&INPUT_MAGIC);
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..8].copy_from_slice(&KIND_INPUT.to_le_bytes());
    out[8..12].copy_from_slice(&p.seq.to_le_bytes());
    out[12..16].copy_from_slice(&p.flags.to_le_bytes());
    out[16..24].copy_from_slice(&p.t_s.to_le_bytes());
    out[24..32].copy_from_slice(&p.nz_g.to_le_bytes());
    out[32..40].copy_from_slice(&p.stick_pitch_lbf.to_le_bytes());
    out[40..44].copy_from_slice(&0u32.to_le_bytes());
    let crc = crc32(&out[..44]);
    out[44..48].copy_from_slice(&crc.to_le_bytes());
}

/// Encode an output packet.
pub fn encode_output(p: &OutputPacket, out: &mut [u8; OUTPUT_LEN]) {
    out[0..4].copy_from_slice(&OUTPUT_MAGIC);
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..8].copy_from_slice(&KIND_OUTPUT.to_le_bytes());
    out[8..12].copy_from_slice(&p.seq.to_le_bytes());
    out[12..16].copy_from_slice(&p.in_seq.to_le_bytes());
    out[16..20].copy_from_slice(&p.status_flags.to_le_bytes());
    out[20..24].copy_from_slice(&0u32.to_le_bytes());
    let values = [
        p.t_s,
        p.theta_cabin_rad,
        p.cabin_rate_rad_s,
        p.cabin_acc_rad_s2,
        p.omega_centrifuge_rad_s,
        p.omega_dot_centrifuge_rad_s2,
        p.mismatch_rad,
        p.g_sim_g,
    ];
    for (k, v) in values.iter().enumerate() {
        out[24 + 8 * k..32 + 8 * k].copy_from_slice(&v.to_le_bytes());
    }
    out[88..92].copy_from_slice(&0u32.to_le_bytes());
    let crc = crc32(&out[..92]);
    out[92..96].copy_from_slice(&crc.to_le_bytes());
}

/// Parse and check an output packet (for clients and tests).
pub fn parse_output(b: &[u8]) -> Result<OutputPacket, Malformed> {
    if b.len() != OUTPUT_LEN {
        return Err(Malformed::Size);
    }
    if b[0..4] != OUTPUT_MAGIC {
        return Err(Malformed::Magic);
    }
    if u16_at(b, 4) != VERSION {
        return Err(Malformed::Version);
    }
    if u16_at(b, 6) != KIND_OUTPUT {
        return Err(Malformed::Kind);
    }
    if crc32(&b[..92]) != u32_at(b, 92) {
        return Err(Malformed::Crc);
    }
    let f = |k: usize| f64_at(b, 24 + 8 * k);
    Ok(OutputPacket {
        seq: u32_at(b, 8),
        in_seq: u32_at(b, 12),
        status_flags: u32_at(b, 16),
        t_s: f(0),
        theta_cabin_rad: f(1),
        cabin_rate_rad_s: f(2),
        cabin_acc_rad_s2: f(3),
        omega_centrifuge_rad_s: f(4),
        omega_dot_centrifuge_rad_s2: f(5),
        mismatch_rad: f(6),
        g_sim_g: f(7),
    })
}

/// Is `seq` newer than `last`? Serial-number arithmetic (RFC 1982): newer when ahead by less
/// than half the counter's range, so a host's counter may wrap around.
pub fn is_newer(seq: u32, last: u32) -> bool {
    let d = seq.wrapping_sub(last);
    d != 0 && d < 1 << 31
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_is_zlibs() {
        // zlib.crc32(b"123456789") == 0xCBF43926, the standard check value.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn input_round_trip_and_each_defect() {
        let p = InputPacket {
            seq: 7,
            flags: 0,
            t_s: 1.25,
            nz_g: 3.5,
            stick_pitch_lbf: -2.0,
        };
        let mut b = [0u8; INPUT_LEN];
        encode_input(&p, &mut b);
        assert_eq!(parse_input(&b), Ok(p));
        assert_eq!(parse_input(&b[..47]), Err(Malformed::Size));
        for (offset, want) in [
            (0, Malformed::Magic),
            (4, Malformed::Version),
            (6, Malformed::Kind),
            (13, Malformed::Kind), // a flag this server does not know
            (40, Malformed::Kind),
            (30, Malformed::Crc),
            (45, Malformed::Crc),
        ] {
            let mut bad = b;
            bad[offset] ^= 0x01;
            assert_eq!(parse_input(&bad), Err(want), "byte {offset}");
        }
    }

    #[test]
    fn the_stop_flag_and_control_packets() {
        let mut b = [0u8; INPUT_LEN];
        let p = InputPacket {
            seq: 3,
            flags: INPUT_FLAG_STOP,
            t_s: 0.5,
            nz_g: 2.0,
            stick_pitch_lbf: 0.0,
        };
        encode_input(&p, &mut b);
        assert_eq!(parse_input(&b), Ok(p));
        let mut unknown = p;
        unknown.flags = 1 << 1;
        encode_input(&unknown, &mut b);
        assert_eq!(parse_input(&b), Err(Malformed::Kind), "an unknown flag");
        for c in [
            Control::Stop,
            Control::Release,
            Control::StartState {
                omega_centrifuge_rad_s: 1.5,
                theta_cabin_rad: -0.25,
            },
        ] {
            encode_control(&c, &mut b);
            assert_eq!(parse_datagram(&b), Ok(Datagram::Control(c)));
            assert_eq!(parse_input(&b), Err(Malformed::Kind), "not an input sample");
        }
        b[12] = 4; // an unknown command (the checksum no longer matters: refused first)
        assert_eq!(parse_datagram(&b), Err(Malformed::Kind));
    }

    #[test]
    fn sequence_numbers_wrap() {
        assert!(is_newer(1, 0));
        assert!(!is_newer(0, 0));
        assert!(!is_newer(0, 1));
        assert!(is_newer(0, u32::MAX), "wraps around");
        assert!(!is_newer(u32::MAX, 0));
    }
}
