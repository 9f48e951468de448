//! C ABI of `coham-core` for simulator hosts. Conventions (after rustls-ffi):
//!
//! - The host allocates a `CohamConfig` and a `CohamCue` (opaque, fixed size, no heap) and
//!   passes their size, so a host built against another version of the header is refused
//!   instead of read past the end.
//! - Config fields are set **by name**, exactly as in the TOML files and the Python API
//!   (`"platform.tilt_acc_max_deg_s2"`, `"caz"` for a table, `"filter"` for a choice): the names
//!   come from the core's schema, so this ABI never lists fields by hand and cannot drift.
//! - Every function returns a `CohamResult`; outputs are written **only** on `COHAM_OK`.
//! - NULL pointers are refused with `COHAM_NULL_POINTER`; panics never cross the boundary and
//!   are never printed: they come back as `COHAM_PANIC` only.
//! - Bad samples (NaN, implausible) do not fail `coham_cue_step`: the core holds the last valid
//!   input, flags it, and ramps to the safe state if the fault lasts (see `flags` in the output).

use core::ffi::{c_char, CStr};
use core::mem::{align_of, size_of};
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

use coham_core::config::{self, Access};
use coham_core::table::TABLE_MAX_POINTS;
use coham_core::timecheck::{TimeCheck, TimeCheckState, DEFAULT_TOLERANCE};
use coham_core::{flags, Cue, CueConfig, CueInput, CueState, FilterKind};

pub use coham_core::CueOutput;

/// 64-bit words of opaque storage in a `CohamCue`.
pub const COHAM_CUE_WORDS: usize = 4096;
/// 64-bit words of opaque storage in a `CohamConfig`.
pub const COHAM_CONFIG_WORDS: usize = 512;
/// Most points a table field (`"g_scale"`, `"stick_law"`, `"caz"`) can hold.
pub const COHAM_TABLE_MAX_POINTS: usize = 16;
/// Status bit of `coham_cue_step_at`: the time stamp did not advance by `dt_s` (1 % tolerance)
/// and the sample was handled as a bad input.
pub const COHAM_FLAG_TIME_FAULT: u32 = 1 << 14;
const _: () = assert!(COHAM_FLAG_TIME_FAULT == flags::TIME_FAULT);

const CUE_MAGIC: u64 = 0x434F_4841_4D43_5533; // "COHAMCU3" (with the time check)
const CONFIG_MAGIC: u64 = 0x434F_4841_4D43_4632; // "COHAMCF2"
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
    /// An argument was invalid: unknown preset, filter, field or option, a size too small, or a
    /// table with too many points.
    CohamInvalidArgument = 3,
    /// A `CohamCue` or `CohamConfig` used before its init call set it up.
    CohamNotInitialised = 4,
    /// An internal panic was caught (a bug: please report it).
    CohamPanic = 5,
}

/// Host-allocated configuration: opaque, fixed size, 8-byte aligned. Fill it with
/// `coham_config_default`, then change fields by name.
#[repr(C)]
pub struct CohamConfig {
    /// Private storage: never read or write it.
    pub opaque: [u64; COHAM_CONFIG_WORDS],
}

/// Host-allocated cueing instance: opaque, fixed size, 8-byte aligned.
#[repr(C)]
pub struct CohamCue {
    /// Private storage: never read or write it.
    pub opaque: [u64; COHAM_CUE_WORDS],
}

/// One output sample, SI units: the core's `CueOutput` itself (its fields are documented there
/// and in the README's column table; `flags` holds the status bits).
pub type CohamOutput = CueOutput;

#[repr(C)] // `magic` at offset 0: `inner_*` read it through a raw `u64` pointer.
struct CueInner {
    magic: u64,
    cue: Cue,
    state: CueState,
    time: TimeCheck,
    time_state: TimeCheckState,
}

#[repr(C)]
struct ConfigInner {
    magic: u64,
    config: CueConfig,
}

const _: () = assert!(size_of::<CueInner>() <= COHAM_CUE_WORDS * 8 && align_of::<CueInner>() <= 8);
const _: () =
    assert!(size_of::<ConfigInner>() <= COHAM_CONFIG_WORDS * 8 && align_of::<ConfigInner>() <= 8);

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

thread_local! {
    /// Whether this thread is inside a call of this library (the panic hook's filter).
    static IN_CALL: Cell<bool> = const { Cell::new(false) };
    /// Why this thread's last refused call of this library was refused (`coham_last_error`).
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Record why a call is refused (what `coham_last_error` gives back) and return `result`.
fn fail(result: CohamResult, msg: String) -> CohamResult {
    LAST_ERROR.with(|e| *e.borrow_mut() = msg);
    result
}

/// `" (did you mean `x`?)"` for the name of `candidates` closest to `name`, if one is close
/// (at most a third of its length edited), else `""`.
fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    coham_core::config::closest_name(name, candidates)
        .map_or_else(String::new, |c| format!(" (did you mean `{c}`?)"))
}

/// What a setter was asked to do, for its error.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Number,
    Choice,
    Table,
}

/// The message of a refused `coham_config_set*`: the field named, what was expected.
fn by_name_message(name: &str, kind: Kind, e: config::ByNameError) -> String {
    use coham_core::config::Field;
    let mut found: Option<(Kind, String)> = None;
    let mut names: Vec<(Kind, String)> = Vec::new();
    config::fields(|f| {
        let (k, dotted, want) = match f {
            Field::Number(n) => (
                Kind::Number,
                format!("{}.{}", n.section, n.name),
                format!("a number [{}]", n.unit),
            ),
            Field::Choice(c) => (
                Kind::Choice,
                if c.section.is_empty() {
                    c.name.to_string()
                } else {
                    format!("{}.{}", c.section, c.name)
                },
                format!("one of {}", c.options.join(", ")),
            ),
            Field::Table(t) => (
                Kind::Table,
                t.section.to_string(),
                format!(
                    "2 to {COHAM_TABLE_MAX_POINTS} points, {} rising strictly, every value finite and in range",
                    t.x_name
                ),
            ),
        };
        if dotted == name {
            found = Some((k, want));
        }
        names.push((k, dotted));
    });
    let setter = |k: Kind| match k {
        Kind::Number => "coham_config_set",
        Kind::Choice => "coham_config_set_choice",
        Kind::Table => "coham_config_set_table",
    };
    match (found, e) {
        (Some((k, want)), config::ByNameError::BadValue) if k == kind => {
            format!("config field `{name}`: expected {want}")
        }
        (Some((k, want)), _) if k != kind => format!(
            "config field `{name}` is not set by {} (it takes {want}: use {})",
            setter(kind),
            setter(k)
        ),
        (Some((_, want)), _) => format!("config field `{name}`: expected {want}"),
        (None, _) => {
            let same: Vec<&str> = names
                .iter()
                .filter(|(k, _)| *k == kind)
                .map(|(_, n)| n.as_str())
                .collect();
            let hint = did_you_mean(name, same.iter().copied());
            format!(
                "unknown config field `{name}`{hint}; {} takes {}",
                setter(kind),
                match kind {
                    Kind::Number => "a number field as section.name, e.g. `platform.arm_radius_m`",
                    Kind::Choice => "`filter` or `platform.tilt_axis`",
                    Kind::Table => "`g_scale`, `stick_law` or `caz`",
                }
            )
        }
    }
}

/// Copy into `buf` (`len` bytes, NUL-terminated, truncated to fit) why this thread's last
/// refused call of this library was refused: the field, preset, filter or option named and what
/// was expected (`coham_config_default` and the `coham_config_set*` setters record it;
/// `coham_cue_init` writes its own into its `err` buffer, and records it too). A call that
/// succeeds leaves the message as it was; `""` before any refusal. Returns the message's full
/// length in bytes (without the NUL), so a host can tell it was truncated; NULL `buf` or
/// `len` 0 writes nothing.
///
/// # Safety
/// `buf` NULL or valid for writes of `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn coham_last_error(buf: *mut c_char, len: usize) -> usize {
    LAST_ERROR.with(|e| {
        let e = e.borrow();
        write_message(buf, len, &e);
        e.len()
    })
}

/// Install, once per process, a panic hook that stays silent for panics raised inside this
/// library's calls (they are reported as `COHAM_PANIC` only: a library must not print on the
/// host's stderr) and hands every other panic to the hook that was there before.
fn install_quiet_hook() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_CALL.with(Cell::get) {
                previous(info);
            }
        }));
    });
}

/// Run one call of the ABI: a panic inside is caught, reported as `COHAM_PANIC`, and printed
/// nowhere.
fn guard(f: impl FnOnce() -> CohamResult) -> CohamResult {
    install_quiet_hook();
    let outer = IN_CALL.with(|c| c.replace(true));
    let result = catch_unwind(AssertUnwindSafe(f)).unwrap_or(CohamResult::CohamPanic);
    IN_CALL.with(|c| c.set(outer));
    result
}

/// A NUL-terminated string argument as UTF-8: `COHAM_NULL_POINTER` for NULL,
/// `COHAM_INVALID_ARGUMENT` for invalid UTF-8.
///
/// # Safety
/// `s` must be NULL or NUL-terminated.
unsafe fn arg_str<'a>(s: *const c_char) -> Result<&'a str, CohamResult> {
    if s.is_null() {
        return Err(CohamResult::CohamNullPointer);
    }
    // SAFETY: checked non-NULL; the caller guarantees NUL termination.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|_| CohamResult::CohamInvalidArgument)
}

/// # Safety
/// `cfg` must be NULL or point to a `CohamConfig` that is zeroed or initialised.
unsafe fn config_ref<'a>(cfg: *const CohamConfig) -> Result<&'a ConfigInner, CohamResult> {
    if cfg.is_null() {
        return Err(CohamResult::CohamNullPointer);
    }
    // SAFETY: 8-aligned storage of at least 8 bytes; the magic word is read first.
    if unsafe { cfg.cast::<u64>().read() } != CONFIG_MAGIC {
        return Err(CohamResult::CohamNotInitialised);
    }
    // SAFETY: the magic word shows `coham_config_default` wrote a `ConfigInner` here.
    Ok(unsafe { &*cfg.cast::<ConfigInner>() })
}

/// # Safety
/// As for [`config_ref`].
unsafe fn config_mut<'a>(cfg: *mut CohamConfig) -> Result<&'a mut ConfigInner, CohamResult> {
    // SAFETY: forwarded contract; mutable because the host passed a mutable pointer.
    unsafe { config_ref(cfg)? };
    Ok(unsafe { &mut *cfg.cast::<ConfigInner>() })
}

/// # Safety
/// `cue` must be NULL or point to a `CohamCue` that is zeroed or initialised.
unsafe fn cue_mut<'a>(cue: *mut CohamCue) -> Result<&'a mut CueInner, CohamResult> {
    if cue.is_null() {
        return Err(CohamResult::CohamNullPointer);
    }
    // SAFETY: 8-aligned storage of at least 8 bytes; reading the magic word first.
    if unsafe { cue.cast::<u64>().read() } != CUE_MAGIC {
        return Err(CohamResult::CohamNotInitialised);
    }
    // SAFETY: the magic word shows `coham_cue_init` wrote a `CueInner` here.
    Ok(unsafe { &mut *cue.cast::<CueInner>() })
}

/// Fill `*cfg` (of `cfg_size` bytes, i.e. `sizeof(CohamConfig)`) with the defaults of a
/// platform preset (`"desdemona"`, `"nastar"`, `"envihab"`, `"dlr_longarm"` or `"ideal"`)
/// running `filter` (`"rocketman"`, `"coham"`, `"coham-smooth"` or `"predictive"`).
///
/// # Safety
/// `platform` and `filter` must be NULL or NUL-terminated strings; `cfg` NULL or valid for
/// writes of `cfg_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn coham_config_default(
    cfg: *mut CohamConfig,
    cfg_size: usize,
    platform: *const c_char,
    filter: *const c_char,
) -> CohamResult {
    guard(|| {
        if cfg.is_null() || platform.is_null() || filter.is_null() {
            return CohamResult::CohamNullPointer;
        }
        if cfg_size < size_of::<ConfigInner>() {
            return fail(
                CohamResult::CohamInvalidArgument,
                "CohamConfig: cfg_size is smaller than this library needs (header from another version?)".into(),
            );
        }
        // SAFETY: checked non-NULL; the caller guarantees NUL termination.
        let (p, f) = match (unsafe { arg_str(platform) }, unsafe { arg_str(filter) }) {
            (Ok(p), Ok(f)) => (p, f),
            (Err(r), _) | (_, Err(r)) => {
                return fail(r, "platform, filter: expected UTF-8 strings".into())
            }
        };
        let Some(kind) = FilterKind::from_name(f) else {
            let hint = did_you_mean(
                &f.to_ascii_lowercase(),
                FilterKind::INFO
                    .iter()
                    .flat_map(|i| core::iter::once(i.name).chain(i.aliases.iter().copied())),
            );
            return fail(
                CohamResult::CohamInvalidArgument,
                format!(
                    "filter: unknown filter {f:?}{hint}; expected one of {}",
                    FilterKind::accepted()
                ),
            );
        };
        let Some(config) = CueConfig::preset(p, kind) else {
            let hint = did_you_mean(
                &p.to_ascii_lowercase(),
                coham_core::PlatformConfig::PRESETS.iter().copied(),
            );
            return fail(
                CohamResult::CohamInvalidArgument,
                format!(
                    "platform: unknown preset {p:?}{hint}; expected one of {}",
                    coham_core::PlatformConfig::PRESETS.join(", ")
                ),
            );
        };
        // SAFETY: checked non-NULL and large enough; `CohamConfig` is 8-aligned.
        unsafe {
            cfg.cast::<ConfigInner>().write(ConfigInner {
                magic: CONFIG_MAGIC,
                config,
            })
        };
        CohamResult::CohamOk
    })
}

/// Apply `access` to the field `name` of `config` (the core's [`config::by_name`]);
/// `COHAM_INVALID_ARGUMENT` for an unknown field or a bad value, with the message naming the
/// field for `coham_last_error`.
fn by_name(config: &mut CueConfig, name: &str, access: Access<'_>) -> Result<f64, CohamResult> {
    let kind = match access {
        Access::SetNumber(_) | Access::GetNumber => Kind::Number,
        Access::SetChoice(_) => Kind::Choice,
        Access::SetTable(..) => Kind::Table,
    };
    config::by_name(config, name, access).map_err(|e| {
        let mut msg = by_name_message(name, kind, e);
        if let (Access::SetChoice(o), config::ByNameError::BadValue) = (access, e) {
            msg.push_str(&format!(", got {o:?}"));
        }
        fail(CohamResult::CohamInvalidArgument, msg)
    })
}

/// Set the number field `field` (dotted, e.g. `"platform.tilt_acc_max_deg_s2"`, units in its
/// name; `INFINITY` means "no limit" where documented). Values are validated by
/// `coham_cue_init`; an unknown name gives `COHAM_INVALID_ARGUMENT`.
///
/// # Safety
/// `cfg` as for `coham_config_default` (after it); `field` NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn coham_config_set(
    cfg: *mut CohamConfig,
    field: *const c_char,
    value: f64,
) -> CohamResult {
    guard(|| {
        // SAFETY: forwarded contract.
        let inner = match unsafe { config_mut(cfg) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let name = match unsafe { arg_str(field) } {
            Ok(s) => s,
            Err(r) => return r,
        };
        match by_name(&mut inner.config, name, Access::SetNumber(value)) {
            Ok(_) => CohamResult::CohamOk,
            Err(r) => r,
        }
    })
}

/// Read the number field `field` into `*value`.
///
/// # Safety
/// `cfg` as for `coham_config_set`; `value` NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn coham_config_get(
    cfg: *const CohamConfig,
    field: *const c_char,
    value: *mut f64,
) -> CohamResult {
    guard(|| {
        if value.is_null() {
            return CohamResult::CohamNullPointer;
        }
        // SAFETY: forwarded contract.
        let inner = match unsafe { config_ref(cfg) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let name = match unsafe { arg_str(field) } {
            Ok(s) => s,
            Err(r) => return r,
        };
        let mut copy = inner.config;
        match by_name(&mut copy, name, Access::GetNumber) {
            Ok(x) => {
                // SAFETY: checked non-NULL; the caller guarantees validity for writes.
                unsafe { value.write(x) };
                CohamResult::CohamOk
            }
            Err(r) => r,
        }
    })
}

/// Set the choice field `field` (`"filter"` or `"platform.tilt_axis"`) to `option` (a filter
/// name, `"pitch"` or `"roll"`).
///
/// # Safety
/// `cfg` as for `coham_config_set`; `field` and `option` NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn coham_config_set_choice(
    cfg: *mut CohamConfig,
    field: *const c_char,
    option: *const c_char,
) -> CohamResult {
    guard(|| {
        // SAFETY: forwarded contract.
        let inner = match unsafe { config_mut(cfg) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let (name, opt) = match (unsafe { arg_str(field) }, unsafe { arg_str(option) }) {
            (Ok(n), Ok(o)) => (n, o),
            (Err(r), _) | (_, Err(r)) => return r,
        };
        match by_name(&mut inner.config, name, Access::SetChoice(opt)) {
            Ok(_) => CohamResult::CohamOk,
            Err(r) => r,
        }
    })
}

/// Set the table `table` (`"g_scale"`, `"stick_law"` or `"caz"`) to `n` points (`x` strictly
/// rising, 2 to `COHAM_TABLE_MAX_POINTS`, finite).
///
/// # Safety
/// `cfg` as for `coham_config_set`; `table` NULL or NUL-terminated; `x` and `y` NULL or valid
/// for reads of `n` doubles.
#[no_mangle]
pub unsafe extern "C" fn coham_config_set_table(
    cfg: *mut CohamConfig,
    table: *const c_char,
    x: *const f64,
    y: *const f64,
    n: usize,
) -> CohamResult {
    guard(|| {
        if x.is_null() || y.is_null() {
            return CohamResult::CohamNullPointer;
        }
        if n > COHAM_TABLE_MAX_POINTS {
            return fail(
                CohamResult::CohamInvalidArgument,
                format!("table: expected at most {COHAM_TABLE_MAX_POINTS} points, got {n}"),
            );
        }
        // SAFETY: forwarded contract.
        let inner = match unsafe { config_mut(cfg) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let name = match unsafe { arg_str(table) } {
            Ok(s) => s,
            Err(r) => return r,
        };
        // SAFETY: checked non-NULL; the caller guarantees `n` readable doubles.
        let (xs, ys) = unsafe {
            (
                core::slice::from_raw_parts(x, n),
                core::slice::from_raw_parts(y, n),
            )
        };
        match by_name(&mut inner.config, name, Access::SetTable(xs, ys)) {
            Ok(_) => CohamResult::CohamOk,
            Err(r) => r,
        }
    })
}

fn format_into(buf: &mut [u8; 192], e: coham_core::ConfigError) -> &str {
    use std::io::Write;
    let mut cur = std::io::Cursor::new(&mut buf[..]);
    let _ = write!(cur, "{e}");
    let n = cur.position() as usize;
    core::str::from_utf8(&buf[..n]).unwrap_or("invalid config")
}

/// Validate `*config`, build the cueing for sample time `dt_s` into `*cue` (of `cue_size` bytes,
/// i.e. `sizeof(CohamCue)`), trimmed on the constant input (`nz_g`, `stick_pitch_lbf`). On
/// `COHAM_INVALID_CONFIG`, `err` (if not NULL, `err_len` bytes) receives a message naming the
/// field; `*cue` is left untouched.
///
/// # Safety
/// `cue` must be NULL or valid for writes of `cue_size` bytes; `config` NULL or initialised by
/// `coham_config_default`; `err` NULL or valid for `err_len` bytes of writes.
#[no_mangle]
pub unsafe extern "C" fn coham_cue_init(
    cue: *mut CohamCue,
    cue_size: usize,
    config: *const CohamConfig,
    dt_s: f64,
    nz_g: f64,
    stick_pitch_lbf: f64,
    err: *mut c_char,
    err_len: usize,
) -> CohamResult {
    guard(|| {
        if cue.is_null() {
            return CohamResult::CohamNullPointer;
        }
        if cue_size < size_of::<CueInner>() {
            let msg = "CohamCue: cue_size is smaller than this library needs (header from another version?)";
            write_message(err, err_len, msg);
            return fail(CohamResult::CohamInvalidArgument, msg.into());
        }
        // SAFETY: forwarded contract.
        let cfg = match unsafe { config_ref(config) } {
            Ok(c) => c.config,
            Err(r) => return r,
        };
        let built = match Cue::try_build(&cfg, dt_s) {
            Ok(v) => v,
            Err(e) => {
                let mut msg = [0u8; 192];
                let text = format_into(&mut msg, e);
                write_message(err, err_len, text);
                return fail(CohamResult::CohamInvalidConfig, text.into());
            }
        };
        let state = CueState::trimmed(
            &built,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        // SAFETY: checked non-NULL and large enough; `CohamCue` is 8-aligned.
        unsafe {
            cue.cast::<CueInner>().write(CueInner {
                magic: CUE_MAGIC,
                time: TimeCheck::new(built.dt_s(), DEFAULT_TOLERANCE),
                cue: built,
                state,
                time_state: TimeCheckState::default(),
            })
        };
        CohamResult::CohamOk
    })
}

/// One sample with its time stamp `t_s` [s] (the host's simulation time): the stamp must
/// advance by the `dt_s` the cueing was built for, within 1 %. One that does not (a host at
/// another rate, a jump, a stamp equal to or before the last one, a non-finite one) is a time
/// fault: the sample is handled as a bad input (the last valid input held for
/// `input_limits.fault_hold_s`, then the ramp to the safe state) and `COHAM_FLAG_TIME_FAULT` is
/// set, until the stamps have advanced correctly for 1 s. The first stamp after init, reset or
/// a `coham_cue_step` without a stamp only sets the reference (and has no fault to carry).
/// Writes `*out` on success.
///
/// # Safety
/// `cue` as for `coham_cue_init` (after it); `out` NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn coham_cue_step_at(
    cue: *mut CohamCue,
    t_s: f64,
    nz_g: f64,
    stick_pitch_lbf: f64,
    out: *mut CohamOutput,
) -> CohamResult {
    guard(|| {
        if out.is_null() {
            return CohamResult::CohamNullPointer;
        }
        // SAFETY: forwarded contract.
        let inner = match unsafe { cue_mut(cue) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let input = CueInput {
            nz_g,
            stick_pitch_lbf,
        };
        let o = inner.cue.step_stamped(
            &mut inner.state,
            &inner.time,
            &mut inner.time_state,
            Some(t_s),
            input,
        );
        // SAFETY: checked non-NULL; the caller guarantees validity for writes.
        unsafe { out.write(o) };
        CohamResult::CohamOk
    })
}

/// One sample. Writes `*out` on success. Bad samples are held and flagged, not refused. (No
/// time stamp: nothing checks the host's rate; `coham_cue_step_at` does. A step without a
/// stamp forgets the time check's reference and any time fault: the next stamped step only
/// sets the reference.)
///
/// # Safety
/// `cue` as for `coham_cue_init` (after it); `out` NULL or valid for writes.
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
        let inner = match unsafe { cue_mut(cue) } {
            Ok(i) => i,
            Err(r) => return r,
        };
        let input = CueInput {
            nz_g,
            stick_pitch_lbf,
        };
        let o = inner.cue.step_stamped(
            &mut inner.state,
            &inner.time,
            &mut inner.time_state,
            None,
            input,
        );
        // SAFETY: checked non-NULL; the caller guarantees validity for writes.
        unsafe { out.write(o) };
        CohamResult::CohamOk
    })
}

/// Re-trim the cueing on a constant input (and forget the time check's reference and fault).
///
/// # Safety
/// `cue` as for `coham_cue_step`.
#[no_mangle]
pub unsafe extern "C" fn coham_cue_reset(
    cue: *mut CohamCue,
    nz_g: f64,
    stick_pitch_lbf: f64,
) -> CohamResult {
    guard(|| {
        // SAFETY: forwarded contract.
        let inner = match unsafe { cue_mut(cue) } {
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
        inner.time_state = TimeCheckState::default();
        CohamResult::CohamOk
    })
}

/// A static, NUL-terminated description of a result code (any integer: unknown codes get a
/// fixed string).
#[no_mangle]
pub extern "C" fn coham_result_str(result: u32) -> *const c_char {
    let s: &'static CStr = match result {
        0 => c"ok",
        1 => c"a required pointer was NULL",
        2 => c"invalid configuration",
        3 => c"invalid argument (unknown preset, filter, field or option, size too small, or bad table)",
        4 => c"not initialised: call coham_config_default / coham_cue_init first",
        5 => c"internal error (panic caught)",
        _ => c"unknown result code",
    };
    s.as_ptr()
}

/// The library version, NUL-terminated.
#[no_mangle]
pub extern "C" fn coham_version() -> *const c_char {
    const V: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    V.as_ptr().cast()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `coham_cue_step_at`: a host at the cueing's rate is never flagged; a 50 Hz host into a
    /// 100 Hz cueing is flagged from its second sample, held and then ramped to the safe state
    /// (the arm back at the 1.4 G baseline); a clock that restarts recovers after 1 s.
    #[test]
    fn stamped_steps_are_time_checked() {
        let mut cfg = std::mem::MaybeUninit::<CohamConfig>::zeroed();
        let mut cue = Box::new(std::mem::MaybeUninit::<CohamCue>::zeroed());
        let mut out = std::mem::MaybeUninit::<CohamOutput>::zeroed();
        let err = core::ptr::null_mut();
        // SAFETY: valid storage of the right sizes, NUL-terminated strings.
        unsafe {
            let cfg = cfg.as_mut_ptr();
            let cue = cue.as_mut_ptr();
            assert_eq!(
                coham_config_default(
                    cfg,
                    size_of::<CohamConfig>(),
                    c"desdemona".as_ptr(),
                    c"coham".as_ptr()
                ),
                CohamResult::CohamOk
            );
            assert_eq!(
                coham_cue_init(cue, size_of::<CohamCue>(), cfg, 0.01, 3.0, 0.0, err, 0),
                CohamResult::CohamOk
            );
            let outp = out.as_mut_ptr();
            let step = |t: f64| {
                assert_eq!(
                    coham_cue_step_at(cue, t, 3.0, 0.0, outp),
                    CohamResult::CohamOk
                );
                outp.read()
            };
            for k in 0..200 {
                assert_eq!(
                    step(0.01 * f64::from(k)).flags & COHAM_FLAG_TIME_FAULT,
                    0,
                    "sample {k}"
                );
            }
            // Now 50 Hz: flagged, held (input_fault), then the safe ramp to the baseline.
            let mut last = step(2.01); // 0.02 s after the last stamp, 1.99 s

            assert!(last.flags & COHAM_FLAG_TIME_FAULT != 0);
            for k in 1..1500 {
                last = step(2.01 + 0.02 * f64::from(k));
                assert!(
                    last.flags & COHAM_FLAG_TIME_FAULT != 0 && last.flags & flags::INPUT_FAULT != 0
                );
            }
            assert!(
                last.flags & flags::SAFE_RAMP != 0,
                "ramped to the safe state"
            );
            assert!(
                (last.g_sim_g - 1.4).abs() < 0.01,
                "at the baseline: {}",
                last.g_sim_g
            );
            // The host's clock restarts at 0 and runs at 100 Hz: flagged for 1 s, then cueing.
            let flagged: Vec<bool> = (0..150)
                .map(|k| step(0.01 * f64::from(k)).flags & COHAM_FLAG_TIME_FAULT != 0)
                .collect();
            assert!(
                flagged[..100].iter().all(|f| *f) && !flagged[100..].iter().any(|f| *f),
                "{flagged:?}"
            );
            // A step without a stamp forgets the reference: the next stamp is not judged.
            assert_eq!(coham_cue_step(cue, 3.0, 0.0, outp), CohamResult::CohamOk);
            assert_eq!(step(1000.0).flags & COHAM_FLAG_TIME_FAULT, 0);
            assert_eq!(
                coham_cue_step_at(cue, 1.0, 3.0, 0.0, core::ptr::null_mut()),
                CohamResult::CohamNullPointer
            );
        }
    }

    fn last_error() -> String {
        let mut buf = [0 as c_char; 256];
        // SAFETY: a buffer of its length.
        let n = unsafe { coham_last_error(buf.as_mut_ptr(), buf.len()) };
        // SAFETY: NUL-terminated by coham_last_error.
        let s = unsafe { CStr::from_ptr(buf.as_ptr()) }
            .to_str()
            .unwrap()
            .to_string();
        assert_eq!(n, s.len());
        s
    }

    /// A refused setter names the field (and what was expected) in `coham_last_error`.
    #[test]
    fn refused_setters_name_the_field() {
        let mut cfg = std::mem::MaybeUninit::<CohamConfig>::zeroed();
        let x = [1.0, 3.0];
        let y = [5.0, 5.0];
        // SAFETY: valid storage of the right size, NUL-terminated strings.
        unsafe {
            let cfg = cfg.as_mut_ptr();
            let size = size_of::<CohamConfig>();
            let r = coham_config_default(cfg, size, c"Desdemona".as_ptr(), c"cohm".as_ptr());
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(
                e.starts_with("filter: unknown filter \"cohm\" (did you mean `coham`?)"),
                "{e}"
            );
            let r = coham_config_default(cfg, size, c"desdemonaa".as_ptr(), c"COHAM".as_ptr());
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(
                e.contains("platform: unknown preset \"desdemonaa\" (did you mean `desdemona`?)"),
                "{e}"
            );
            let r = coham_config_default(cfg, size, c"NASTAR".as_ptr(), c"RM".as_ptr());
            assert_eq!(r, CohamResult::CohamOk, "presets and filters in any case");
            let r = coham_config_set(cfg, c"platform.arm_radius".as_ptr(), 4.0);
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(e.contains("unknown config field `platform.arm_radius` (did you mean `platform.arm_radius_m`?)"), "{e}");
            let r = coham_config_set(cfg, c"filter".as_ptr(), 1.0);
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(
                e.contains("`filter` is not set by coham_config_set")
                    && e.contains("coham_config_set_choice"),
                "{e}"
            );
            let r = coham_config_set_choice(cfg, c"platform.tilt_axis".as_ptr(), c"yaw".as_ptr());
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(
                e.contains("`platform.tilt_axis`: expected one of pitch, roll, got \"yaw\""),
                "{e}"
            );
            let r = coham_config_set_table(cfg, c"cazz".as_ptr(), x.as_ptr(), y.as_ptr(), 2);
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(
                e.contains("unknown config field `cazz` (did you mean `caz`?)"),
                "{e}"
            );
            let r = coham_config_set_table(cfg, c"caz".as_ptr(), y.as_ptr(), x.as_ptr(), 2);
            assert_eq!(r, CohamResult::CohamInvalidArgument);
            let e = last_error();
            assert!(
                e.contains("config field `caz`: expected 2 to 16 points, g_sim_g rising strictly"),
                "{e}"
            );
            // A success leaves the message alone; a NULL buffer writes nothing.
            assert_eq!(
                coham_config_set(cfg, c"platform.arm_radius_m".as_ptr(), 4.0),
                CohamResult::CohamOk
            );
            assert_eq!(coham_last_error(core::ptr::null_mut(), 0), e.len());
        }
    }

    /// Run in a child process (so its stderr can be read): a panic inside a call comes back as
    /// `COHAM_PANIC` and prints nothing; a panic outside the library still reaches the host's
    /// hook.
    #[test]
    fn panics_are_reported_not_printed() {
        if std::env::var_os("COHAM_PANIC_CHILD").is_some() {
            assert_eq!(guard(|| panic!("inside")), CohamResult::CohamPanic);
            assert_eq!(guard(|| CohamResult::CohamOk), CohamResult::CohamOk);
            let outside = std::panic::catch_unwind(|| panic!("outside-marker"));
            assert!(outside.is_err());
            return;
        }
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "tests::panics_are_reported_not_printed",
                "--exact",
                "--nocapture",
            ])
            .env("COHAM_PANIC_CHILD", "1")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "child failed: {stderr}");
        assert!(
            !stderr.contains("inside"),
            "a caught panic was printed: {stderr}"
        );
        assert!(
            stderr.contains("outside-marker"),
            "the host's hook was lost: {stderr}"
        );
    }
}
