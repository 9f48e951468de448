//! Status bits carried by every [`crate::CueOutput`], so a host can log what limited a sample.

/// The sample's input was non-finite or implausible; the last valid input was used instead.
pub const INPUT_FAULT: u32 = 1 << 0;
/// Input faults lasted longer than `fault_hold_s`: the cueing is driven towards the safe input
/// (level flight, stick free) and the platform ramps there within its limits.
pub const SAFE_RAMP: u32 = 1 << 1;
/// The centrifuge yaw-rate limit clipped the command.
pub const YAW_RATE_LIMIT: u32 = 1 << 2;
/// The centrifuge yaw-acceleration limit clipped the command.
pub const YAW_ACC_LIMIT: u32 = 1 << 3;
/// The centrifuge yaw-jerk limit clipped the command.
pub const YAW_JERK_LIMIT: u32 = 1 << 4;
/// The cabin tilt range clipped the command.
pub const TILT_RANGE_LIMIT: u32 = 1 << 5;
/// The cabin tilt-rate limit clipped the command.
pub const TILT_RATE_LIMIT: u32 = 1 << 6;
/// The cabin tilt-acceleration limit clipped the command.
pub const TILT_ACC_LIMIT: u32 = 1 << 7;
/// The COHAM family's lookup was saturated: the deviation sits at a CAZ bound.
pub const CAZ_SATURATED: u32 = 1 << 8;
/// `coham-smooth` / `predictive`: the braking envelope of the CAZ changed the command.
pub const TUBE_GUARD: u32 = 1 << 9;
/// `predictive`: the horizon solver did not converge; the filter used its fallback.
pub const FILTER_FALLBACK: u32 = 1 << 10;

/// The host's time stamp did not advance by the sample time (a host at another rate, a jump, a
/// clock that went back): the sample was handled as a bad input ([`crate::timecheck`]). Set
/// only by the entry points that take a time stamp (the C ABI's `coham_cue_step_at`, Python's
/// `Cueing.step(..., t_s=...)`), never by `Cue::step`. Not in [`NAMES`] (bits 11-13 come
/// first): its name is [`TIME_FAULT_NAME`].
pub const TIME_FAULT: u32 = 1 << 14;
/// The name of [`TIME_FAULT`] in logs.
pub const TIME_FAULT_NAME: &str = "time_fault";

/// Flag names in bit order, for hosts and logs.
pub const NAMES: [&str; 11] = [
    "input_fault",
    "safe_ramp",
    "yaw_rate_limit",
    "yaw_acc_limit",
    "yaw_jerk_limit",
    "tilt_range_limit",
    "tilt_rate_limit",
    "tilt_acc_limit",
    "caz_saturated",
    "tube_guard",
    "filter_fallback",
];
