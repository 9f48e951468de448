//! Status bits carried by every [`crate::CueOutput`], so a host can log what limited a sample.

/// Declares the status bits once: each bit's constant, name and doc, and [`ALL`].
macro_rules! status_flags {
    ($($(#[doc = $doc:literal])+ $bit:literal $name:ident $text:literal;)+) => {
        $($(#[doc = $doc])+ pub const $name: u32 = 1 << $bit;)+
        /// Every status bit the core sets, `(mask, name)`, in bit order.
        pub const ALL: &[(u32, &str)] = &[$((1 << $bit, $text)),+];
    };
}

status_flags! {
    /// The sample's input was non-finite or implausible; the last valid input was used instead.
    0 INPUT_FAULT "input_fault";
    /// Input faults lasted longer than `fault_hold_s`: the cueing is driven towards the safe
    /// input (level flight, stick free) and the platform ramps there within its limits.
    1 SAFE_RAMP "safe_ramp";
    /// The centrifuge yaw-rate limit clipped the command.
    2 YAW_RATE_LIMIT "yaw_rate_limit";
    /// The centrifuge yaw-acceleration limit clipped the command.
    3 YAW_ACC_LIMIT "yaw_acc_limit";
    /// The centrifuge yaw-jerk limit clipped the command.
    4 YAW_JERK_LIMIT "yaw_jerk_limit";
    /// The cabin tilt range clipped the command.
    5 TILT_RANGE_LIMIT "tilt_range_limit";
    /// The cabin tilt-rate limit clipped the command.
    6 TILT_RATE_LIMIT "tilt_rate_limit";
    /// The cabin tilt-acceleration limit clipped the command.
    7 TILT_ACC_LIMIT "tilt_acc_limit";
    /// The COHAM family's lookup was saturated: the deviation sits at a CAZ bound.
    8 CAZ_SATURATED "caz_saturated";
    /// `coham-smooth` / `predictive`: the braking envelope of the CAZ changed the command.
    9 TUBE_GUARD "tube_guard";
    /// `predictive`: the horizon solver did not converge; the filter used its fallback.
    10 FILTER_FALLBACK "filter_fallback";
    /// The host's time stamp did not advance by the sample time (a host at another rate, a
    /// jump, a clock that went back): the sample was handled as a bad input
    /// ([`crate::timecheck`]). Set only by the entry points that take a time stamp (the C ABI's
    /// `coham_cue_step_at`, Python's `Cueing.step(..., t_s=...)`), never by `Cue::step`.
    14 TIME_FAULT "time_fault";
}

/// The names of bits 0-10, in bit order (bits 11-13 are unused; [`TIME_FAULT`] is bit 14, named
/// [`TIME_FAULT_NAME`]): what hosts that index names by bit read. Taken from [`ALL`].
pub const NAMES: [&str; 11] = {
    let mut out = [""; 11];
    let mut i = 0;
    while i < 11 {
        assert!(ALL[i].0 == 1 << i, "bits 0-10 are contiguous");
        out[i] = ALL[i].1;
        i += 1;
    }
    out
};

/// The name of [`TIME_FAULT`] in logs (from [`ALL`]).
pub const TIME_FAULT_NAME: &str = ALL[11].1;
const _: () = assert!(ALL[11].0 == TIME_FAULT);
