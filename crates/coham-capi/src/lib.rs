//! C ABI of `coham-core` for simulator hosts. Conventions (after rustls-ffi):
//!
//! - The host allocates a `CohamCue` (fixed size, no heap) and calls `coham_cue_init` on it.
//! - Every function returns a `CohamResult`; outputs are written **only** on `COHAM_OK`.
//! - NULL pointers are refused with `COHAM_NULL_POINTER`; panics never cross the boundary.
//! - Bad samples (NaN, implausible) do not fail `coham_cue_step`: the core holds the last valid
//!   input, flags it, and ramps to the safe state if the fault lasts (see `flags` in the output).

use core::ffi::{c_char, CStr};
use core::mem::{align_of, size_of};
use std::panic::{catch_unwind, AssertUnwindSafe};

use coham_core::table::{Table, TABLE_MAX_POINTS};
use coham_core::{
    CohamConfig as CoreCohamConfig, Cue, CueConfig, CueInput, CueOutput, CueState, FilterKind,
    InputLimits, PlatformConfig, TiltAxis,
};

/// 64-bit words of opaque storage in a `CohamCue` .
pub const COHAM_CUE_WORDS: usize = 256;
/// Points a G-scaling or stick-law table can hold.
pub const COHAM_TABLE_MAX_POINTS: usize = 16;
/// Filter id: conventional Rocket Man cueing.
pub const COHAM_FILTER_ROCKETMAN: u32 = 0;
/// Filter id: COHAM.
pub const COHAM_FILTER_COHAM: u32 = 1;
/// Tilt axis id: pitch (Rocket Man orientation).
pub const COHAM_TILT_PITCH: u32 = 0;
/// Tilt axis id: roll (conventional orientation).
pub const COHAM_TILT_ROLL: u32 = 1;

const MAGIC: u64 = 0x434F_4841_4D5F_5631; // "COHAM_V1"
const _: () = assert!(COHAM_TABLE_MAX_POINTS == TABLE_MAX_POINTS);

/// Result of every call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CohamResult {
    /// Success; outputs were written.
    CohamOk = 0,
    /// A required pointer was NULL.
    CohamNullPointer = 1,
    /// The configuration was refused; the error buffer names the field.
    CohamInvalidConfig = 2,
    /// An argument other than the config was invalid (unknown preset or filter id).
    CohamInvalidArgument = 3,
    /// `coham_cue_step`/`reset` on a `CohamCue` that `coham_cue_init` did not set up.
    CohamNotInitialised = 4,
    /// An internal panic was caught (a bug: please report it).
    CohamPanic = 5,
}

/// Cueing configuration, in the units people write (deg, G, m, s); `INFINITY` means "no limit".
/// Fill it with `coham_config_default`, then change fields.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CohamConfig {
    /// `COHAM_FILTER_ROCKETMAN` or `COHAM_FILTER_COHAM`.
    pub filter: u32,
    /// Arm radius to the pilot's head [m].
    pub arm_radius_m: f64,
    /// Largest yaw rate [deg/s].
    pub yaw_rate_max_deg_s: f64,
    /// Largest yaw acceleration [deg/s^2].
    pub yaw_acc_max_deg_s2: f64,
    /// Largest yaw jerk [deg/s^3].
    pub yaw_jerk_max_deg_s3: f64,
    /// Lowest cabin tilt [deg].
    pub tilt_min_deg: f64,
    /// Highest cabin tilt [deg].
    pub tilt_max_deg: f64,
    /// Largest cabin tilt rate [deg/s].
    pub tilt_rate_max_deg_s: f64,
    /// Largest cabin tilt acceleration [deg/s^2].
    pub tilt_acc_max_deg_s2: f64,
    /// `COHAM_TILT_PITCH` or `COHAM_TILT_ROLL`.
    pub tilt_axis: u32,
    /// Points used in the Calc Gact table.
    pub g_scale_len: u32,
    /// Calc Gact x: aircraft Nz [G].
    pub g_scale_nz_g: [f64; COHAM_TABLE_MAX_POINTS],
    /// Calc Gact y: simulator G [G].
    pub g_scale_g_sim_g: [f64; COHAM_TABLE_MAX_POINTS],
    /// Points used in the stick-law table.
    pub stick_law_len: u32,
    /// Stick law x: pitch stick force [lbf], positive aft.
    pub stick_law_stick_pitch_lbf: [f64; COHAM_TABLE_MAX_POINTS],
    /// Stick law y: incremental Nz [G].
    pub stick_law_nz_incremental_g: [f64; COHAM_TABLE_MAX_POINTS],
    /// CAZ half-width [deg].
    pub caz_deg: f64,
    /// Floor of G_maxunf [G].
    pub g_floor_g: f64,
    /// Low end of the lookup [G].
    pub g_low_g: f64,
    /// LP2 damping [-].
    pub lp2_damping: f64,
    /// LP2 natural frequency [rad/s].
    pub lp2_natural_freq_rad_s: f64,
    /// Lowest plausible Nz [G].
    pub nz_min_g: f64,
    /// Highest plausible Nz [G].
    pub nz_max_g: f64,
    /// Largest plausible |stick| [lbf].
    pub stick_pitch_abs_max_lbf: f64,
    /// Fault bridging time before ramping to the safe state [s].
    pub fault_hold_s: f64,
}

/// One output sample, SI units (see `coham_core::CueOutput`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct CohamOutput {
    /// Simulator G asked for by Calc Gact [G].
    pub g_demand_g: f64,
    /// Radial G the arm achieves (the paper's G_act) [G].
    pub g_act_g: f64,
    /// Total G with tangential acceleration [G].
    pub g_sim_g: f64,
    /// Centrifuge yaw rate [rad/s].
    pub omega_centrifuge_rad_s: f64,
    /// Centrifuge yaw acceleration [rad/s^2].
    pub omega_dot_centrifuge_rad_s2: f64,
    /// True alignment angle [rad].
    pub theta_true_rad: f64,
    /// Filter command before the tilt limits [rad].
    pub theta_cmd_rad: f64,
    /// Cabin tilt command to send [rad].
    pub theta_cabin_rad: f64,
    /// Cabin minus true angle [rad].
    pub mismatch_rad: f64,
    /// Cabin tilt rate [rad/s].
    pub cabin_rate_rad_s: f64,
    /// Cabin tilt acceleration [rad/s^2].
    pub cabin_acc_rad_s2: f64,
    /// Misalignment from tangential acceleration [rad].
    pub a_t_misalignment_rad: f64,
    /// Holly head angular acceleration x [rad/s^2].
    pub alpha_x_rad_s2: f64,
    /// Holly head angular acceleration y [rad/s^2].
    pub alpha_y_rad_s2: f64,
    /// Holly head angular acceleration z [rad/s^2].
    pub alpha_z_rad_s2: f64,
    /// Omega * theta_dot [rad/s^2].
    pub coriolis_rad_s2: f64,
    /// G_lead [G].
    pub g_lead_g: f64,
    /// G_maxunf [G].
    pub g_max_unf_g: f64,
    /// G_max after LP2 [G].
    pub g_max_filt_g: f64,
    /// U_COHAM [rad].
    pub u_coham_rad: f64,
    /// Status bits (`coham_core::flags`).
    pub flags: u32,
}

/// Host-allocated cueing instance: opaque, fixed size, 8-byte aligned. Zero it or pass it to
/// `coham_cue_init` before any other call.
#[repr(C)]
pub struct CohamCue {
    /// Private storage: never read or write it.
    pub opaque: [u64; COHAM_CUE_WORDS],
}

#[repr(C)] // `magic` must sit at offset 0: `inner()` reads it through a raw `u64` pointer.
struct Inner {
    #[allow(dead_code)] // read through the raw pointer, never by name
    magic: u64,
    cue: Cue,
    state: CueState,
}

const _: () = assert!(size_of::<Inner>() <= COHAM_CUE_WORDS * 8 && align_of::<Inner>() <= 8);

fn to_c(o: &CueOutput) -> CohamOutput {
    CohamOutput {
        g_demand_g: o.g_demand_g,
        g_act_g: o.g_act_g,
        g_sim_g: o.g_sim_g,
        omega_centrifuge_rad_s: o.omega_centrifuge_rad_s,
        omega_dot_centrifuge_rad_s2: o.omega_dot_centrifuge_rad_s2,
        theta_true_rad: o.theta_true_rad,
        theta_cmd_rad: o.theta_cmd_rad,
        theta_cabin_rad: o.theta_cabin_rad,
        mismatch_rad: o.mismatch_rad,
        cabin_rate_rad_s: o.cabin_rate_rad_s,
        cabin_acc_rad_s2: o.cabin_acc_rad_s2,
        a_t_misalignment_rad: o.a_t_misalignment_rad,
        alpha_x_rad_s2: o.alpha_x_rad_s2,
        alpha_y_rad_s2: o.alpha_y_rad_s2,
        alpha_z_rad_s2: o.alpha_z_rad_s2,
        coriolis_rad_s2: o.coriolis_rad_s2,
        g_lead_g: o.g_lead_g,
        g_max_unf_g: o.g_max_unf_g,
        g_max_filt_g: o.g_max_filt_g,
        u_coham_rad: o.u_coham_rad,
        flags: o.flags,
    }
}

fn fill_table(
    t: &Table,
    len: &mut u32,
    x: &mut [f64; COHAM_TABLE_MAX_POINTS],
    y: &mut [f64; COHAM_TABLE_MAX_POINTS],
) {
    *len = t.xs().len() as u32;
    x.fill(0.0);
    y.fill(0.0);
    x[..t.xs().len()].copy_from_slice(t.xs());
    y[..t.ys().len()].copy_from_slice(t.ys());
}

fn from_core(c: &CueConfig) -> CohamConfig {
    let p = &c.platform;
    let mut out = CohamConfig {
        filter: c.filter as u32,
        arm_radius_m: p.arm_radius_m,
        yaw_rate_max_deg_s: p.yaw_rate_max_deg_s,
        yaw_acc_max_deg_s2: p.yaw_acc_max_deg_s2,
        yaw_jerk_max_deg_s3: p.yaw_jerk_max_deg_s3,
        tilt_min_deg: p.tilt_min_deg,
        tilt_max_deg: p.tilt_max_deg,
        tilt_rate_max_deg_s: p.tilt_rate_max_deg_s,
        tilt_acc_max_deg_s2: p.tilt_acc_max_deg_s2,
        tilt_axis: p.tilt_axis as u32,
        g_scale_len: 0,
        g_scale_nz_g: [0.0; COHAM_TABLE_MAX_POINTS],
        g_scale_g_sim_g: [0.0; COHAM_TABLE_MAX_POINTS],
        stick_law_len: 0,
        stick_law_stick_pitch_lbf: [0.0; COHAM_TABLE_MAX_POINTS],
        stick_law_nz_incremental_g: [0.0; COHAM_TABLE_MAX_POINTS],
        caz_deg: c.coham.caz_deg,
        g_floor_g: c.coham.g_floor_g,
        g_low_g: c.coham.g_low_g,
        lp2_damping: c.coham.lp2_damping,
        lp2_natural_freq_rad_s: c.coham.lp2_natural_freq_rad_s,
        nz_min_g: c.input_limits.nz_min_g,
        nz_max_g: c.input_limits.nz_max_g,
        stick_pitch_abs_max_lbf: c.input_limits.stick_pitch_abs_max_lbf,
        fault_hold_s: c.input_limits.fault_hold_s,
    };
    fill_table(
        &c.g_scale,
        &mut out.g_scale_len,
        &mut out.g_scale_nz_g,
        &mut out.g_scale_g_sim_g,
    );
    fill_table(
        &c.stick_law,
        &mut out.stick_law_len,
        &mut out.stick_law_stick_pitch_lbf,
        &mut out.stick_law_nz_incremental_g,
    );
    out
}

/// Convert a C config; `Err` carries the message naming the field.
fn to_core(c: &CohamConfig) -> Result<CueConfig, &'static str> {
    let filter = match c.filter {
        COHAM_FILTER_ROCKETMAN => FilterKind::RocketMan,
        COHAM_FILTER_COHAM => FilterKind::Coham,
        _ => return Err(
            "config field `filter`: expected COHAM_FILTER_ROCKETMAN (0) or COHAM_FILTER_COHAM (1)",
        ),
    };
    let tilt_axis =
        match c.tilt_axis {
            COHAM_TILT_PITCH => TiltAxis::Pitch,
            COHAM_TILT_ROLL => TiltAxis::Roll,
            _ => return Err(
                "config field `tilt_axis`: expected COHAM_TILT_PITCH (0) or COHAM_TILT_ROLL (1)",
            ),
        };
    let table = |len: u32, x: &[f64; 16], y: &[f64; 16], field: &'static str, msg: &'static str| {
        let n = len as usize;
        if n > COHAM_TABLE_MAX_POINTS {
            return Err(msg);
        }
        Table::try_new(&x[..n], &y[..n], field).map_err(|_| msg)
    };
    Ok(CueConfig {
        filter,
        platform: PlatformConfig {
            arm_radius_m: c.arm_radius_m,
            yaw_rate_max_deg_s: c.yaw_rate_max_deg_s,
            yaw_acc_max_deg_s2: c.yaw_acc_max_deg_s2,
            yaw_jerk_max_deg_s3: c.yaw_jerk_max_deg_s3,
            tilt_min_deg: c.tilt_min_deg,
            tilt_max_deg: c.tilt_max_deg,
            tilt_rate_max_deg_s: c.tilt_rate_max_deg_s,
            tilt_acc_max_deg_s2: c.tilt_acc_max_deg_s2,
            tilt_axis,
        },
        g_scale: table(c.g_scale_len, &c.g_scale_nz_g, &c.g_scale_g_sim_g, "g_scale",
            "config field `g_scale`: expected 2..16 finite points with strictly increasing nz_g")?,
        stick_law: table(c.stick_law_len, &c.stick_law_stick_pitch_lbf, &c.stick_law_nz_incremental_g, "stick_law",
            "config field `stick_law`: expected 2..16 finite points with strictly increasing stick_pitch_lbf")?,
        coham: CoreCohamConfig {
            caz_deg: c.caz_deg,
            g_floor_g: c.g_floor_g,
            g_low_g: c.g_low_g,
            lp2_damping: c.lp2_damping,
            lp2_natural_freq_rad_s: c.lp2_natural_freq_rad_s,
        },
        input_limits: InputLimits {
            nz_min_g: c.nz_min_g,
            nz_max_g: c.nz_max_g,
            stick_pitch_abs_max_lbf: c.stick_pitch_abs_max_lbf,
            fault_hold_s: c.fault_hold_s,
        },
    })
}

/// Copy `msg` into the host's buffer, NUL-terminated and truncated to fit; NULL buffer: no-op.
fn write_message(buf: *mut c_char, len: usize, msg: &str) {
    if buf.is_null() || len == 0 {
        return;
    }
    let n = msg.len().min(len - 1);
    // SAFETY: the host promises `buf` holds `len` bytes; we write at most `len`.
    unsafe {
        core::ptr::copy_nonoverlapping(msg.as_ptr().cast::<c_char>(), buf, n);
        *buf.add(n) = 0;
    }
}

fn guard(f: impl FnOnce() -> CohamResult) -> CohamResult {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(CohamResult::CohamPanic)
}

/// Fill `*out` with the defaults of a platform preset (`"desdemona"`, `"nastar"`, `"envihab"`,
/// `"dlr_longarm"` or `"ideal"`) and filter.
///
/// # Safety
/// `platform` must be NULL or a NUL-terminated string; `out` NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn coham_config_default(
    platform: *const c_char,
    filter: u32,
    out: *mut CohamConfig,
) -> CohamResult {
    guard(|| {
        if platform.is_null() || out.is_null() {
            return CohamResult::CohamNullPointer;
        }
        // SAFETY: checked non-NULL; the caller guarantees NUL termination.
        let name = unsafe { CStr::from_ptr(platform) }.to_str().unwrap_or("");
        let Some(p) = PlatformConfig::preset(name) else {
            return CohamResult::CohamInvalidArgument;
        };
        let f = match filter {
            COHAM_FILTER_ROCKETMAN => FilterKind::RocketMan,
            COHAM_FILTER_COHAM => FilterKind::Coham,
            _ => return CohamResult::CohamInvalidArgument,
        };
        let cfg = from_core(&CueConfig {
            filter: f,
            platform: p,
            ..CueConfig::default()
        });
        // SAFETY: checked non-NULL; the caller guarantees it is valid for writes.
        unsafe { out.write(cfg) };
        CohamResult::CohamOk
    })
}

/// Validate `*config`, build the cueing for sample time `dt_s` into `*cue`, trimmed on the
/// constant input (`nz_g`, `stick_pitch_lbf`). On `COHAM_INVALID_CONFIG`, `err` (if not NULL,
/// `err_len` bytes) receives a message naming the field; `*cue` is left untouched.
///
/// # Safety
/// `cue` must be NULL or valid for writes of a `CohamCue`; `config` NULL or valid for reads;
/// `err` NULL or valid for `err_len` bytes of writes.
#[no_mangle]
pub unsafe extern "C" fn coham_cue_init(
    cue: *mut CohamCue,
    config: *const CohamConfig,
    dt_s: f64,
    nz_g: f64,
    stick_pitch_lbf: f64,
    err: *mut c_char,
    err_len: usize,
) -> CohamResult {
    guard(|| {
        if cue.is_null() || config.is_null() {
            return CohamResult::CohamNullPointer;
        }
        // SAFETY: checked non-NULL; the caller guarantees validity for reads.
        let c = unsafe { &*config };
        let core_cfg = match to_core(c) {
            Ok(v) => v,
            Err(msg) => {
                write_message(err, err_len, msg);
                return CohamResult::CohamInvalidConfig;
            }
        };
        let built = match Cue::try_build(&core_cfg, dt_s) {
            Ok(v) => v,
            Err(e) => {
                let mut msg = [0u8; 160];
                let text = format_into(&mut msg, e);
                write_message(err, err_len, text);
                return CohamResult::CohamInvalidConfig;
            }
        };
        let state = CueState::trimmed(
            &built,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        // SAFETY: `CohamCue` is COHAM_CUE_WORDS u64s (8-aligned); `Inner` fits (const assert).
        unsafe {
            cue.cast::<Inner>().write(Inner {
                magic: MAGIC,
                cue: built,
                state,
            })
        };
        CohamResult::CohamOk
    })
}

fn format_into(buf: &mut [u8; 160], e: coham_core::ConfigError) -> &str {
    use std::io::Write;
    let mut cur = std::io::Cursor::new(&mut buf[..]);
    let _ = write!(cur, "{e}");
    let n = cur.position() as usize;
    core::str::from_utf8(&buf[..n]).unwrap_or("invalid config")
}

/// # Safety
/// `cue` must be NULL or point to a `CohamCue` that is zeroed or initialised.
unsafe fn inner<'a>(cue: *mut CohamCue) -> Result<&'a mut Inner, CohamResult> {
    if cue.is_null() {
        return Err(CohamResult::CohamNullPointer);
    }
    // SAFETY: 8-aligned storage of at least 8 bytes; reading the magic word first.
    let magic = unsafe { cue.cast::<u64>().read() };
    if magic != MAGIC {
        return Err(CohamResult::CohamNotInitialised);
    }
    // SAFETY: the magic word shows `coham_cue_init` wrote an `Inner` here.
    Ok(unsafe { &mut *cue.cast::<Inner>() })
}

/// One sample. Writes `*out` on success. Bad samples are held and flagged, not refused.
///
/// # Safety
/// `cue` as for `coham_cue_init`; `out` NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn coham_cue_step(
    cue: *mut CohamCue,
    nz_g: f64,
    stick_pitch_lbf: f64,
    out: *mut CohamOutput,
) -> CohamResult {
    guard(|| {
        if out.is_null() {
            return CohamResult::CohamNullPointer;
        }
        // SAFETY: forwarded contract.
        let inner = match unsafe { inner(cue) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let o = inner.cue.step(
            &mut inner.state,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        // SAFETY: checked non-NULL; the caller guarantees validity for writes.
        unsafe { out.write(to_c(&o)) };
        CohamResult::CohamOk
    })
}

/// Re-trim the cueing on a constant input.
///
/// # Safety
/// `cue` as for `coham_cue_init`.
#[no_mangle]
pub unsafe extern "C" fn coham_cue_reset(
    cue: *mut CohamCue,
    nz_g: f64,
    stick_pitch_lbf: f64,
) -> CohamResult {
    guard(|| {
        // SAFETY: forwarded contract.
        let inner = match unsafe { inner(cue) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        inner.state = CueState::trimmed(
            &inner.cue,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        CohamResult::CohamOk
    })
}

/// A static, NUL-terminated description of a result code.
#[no_mangle]
pub extern "C" fn coham_result_str(result: CohamResult) -> *const c_char {
    let s: &'static CStr = match result {
        CohamResult::CohamOk => c"ok",
        CohamResult::CohamNullPointer => c"a required pointer was NULL",
        CohamResult::CohamInvalidConfig => c"invalid configuration",
        CohamResult::CohamInvalidArgument => c"invalid argument",
        CohamResult::CohamNotInitialised => c"CohamCue not initialised: call coham_cue_init first",
        CohamResult::CohamPanic => c"internal error (panic caught)",
    };
    s.as_ptr()
}

/// The library version, NUL-terminated.
#[no_mangle]
pub extern "C" fn coham_version() -> *const c_char {
    const V: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    V.as_ptr().cast()
}
