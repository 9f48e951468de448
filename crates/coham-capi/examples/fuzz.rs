//! Fuzzing campaign through the C ABI, as a simulator host would call it: random valid
//! configurations (every preset and filter, every number field redrawn around, and beyond, its
//! default, limits sometimes `inf`, any sample time the core accepts), random G profiles with
//! faults (NaN, inf, huge values, bursts), and after every step the checks a drive would make:
//! every output finite, tilt inside its range, tilt rate and acceleration, arm rate,
//! acceleration and jerk inside their limits. One configuration in four also has a field at an
//! edge value: a declared bound, its neighbours, 1e-300, a subnormal, the largest double, inf. Any violation prints the seed, configuration and
//! sample, and the run exits 1.
//!
//! `make fuzz` runs 10^8 steps; `make test` runs 10^6. Usage:
//! `cargo run --release -p coham-capi --example fuzz -- [--steps N] [--seed S] [--threads T]`.

use std::ffi::{c_char, CStr, CString};
use std::time::Instant;

use coham::*;
use coham_core::cue::{DT_MAX_S, DT_MIN_S};
use coham_core::COLUMNS;

/// splitmix64: small, fast, and good enough to draw test cases; seeds are reproducible.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    /// Log-uniform in [lo, hi] (both > 0).
    fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
}

const PRESETS: [&CStr; 5] = [
    c"desdemona",
    c"nastar",
    c"envihab",
    c"dlr_longarm",
    c"ideal",
];
/// Every filter of the core's registry, by name, in id order.
fn filter_names() -> Vec<CString> {
    coham_core::FilterKind::NAMES
        .iter()
        .map(|n| CString::new(*n).unwrap())
        .collect()
}

/// Every number field of the schema, addressed as the C ABI addresses it (`section.name`).
fn number_fields() -> Vec<CString> {
    let mut names = Vec::new();
    coham_core::config::fields(|f| {
        if let coham_core::config::Field::Number(n) = f {
            names.push(CString::new(format!("{}.{}", n.section, n.name)).unwrap());
        }
    });
    names
}

fn get(cfg: &CohamConfig, name: &CStr) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: `cfg` was filled by `coham_config_default`; names are NUL-terminated.
    let r = unsafe { coham_config_get(cfg, name.as_ptr(), &mut v) };
    assert_eq!(r, CohamResult::CohamOk, "{name:?}");
    v
}

fn set(cfg: &mut CohamConfig, name: &CStr, v: f64) {
    // SAFETY: as for `get`.
    let r = unsafe { coham_config_set(cfg, name.as_ptr(), v) };
    assert_eq!(r, CohamResult::CohamOk, "{name:?} = {v}");
}

/// Redraw a field around its default: within a factor of 4, or in a `wild` configuration
/// sometimes far outside, negative or zero (the core then mostly refuses the configuration and
/// the draw is discarded: what is tested is what `coham_cue_init` accepts); limits sometimes inf.
fn redraw(rng: &mut Rng, name: &str, default: f64, wild: bool) -> f64 {
    let is_limit = name.starts_with("platform.") && name.contains("_max_deg_s");
    if is_limit && rng.chance(0.15) {
        return f64::INFINITY;
    }
    let base = if default.is_finite() { default } else { 100.0 };
    // G thresholds keep their order (floor above low) only when drawn close to the default.
    let spread = if name.ends_with("_g") { 1.25 } else { 4.0 };
    let v = match if wild { rng.below(8) } else { 3 } {
        0 => -base,
        1 => base * rng.log_range(1e-6, 1e6),
        2 => 0.0,
        _ if base == 0.0 => rng.range(-1.0, 1.0),
        _ => base * rng.log_range(1.0 / spread, spread),
    };
    // Counts are whole numbers (a fraction is refused, and tested in the core's tests).
    let whole = name.ends_with(".knots") || name.ends_with(".max_iterations");
    if whole && !wild {
        v.round().max(1.0)
    } else {
        v
    }
}

/// The next double above `x` (IEEE nextafter towards +inf).
fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// An edge value of field `name`: one of its declared bounds (`coham_core::config::find_range`),
/// a neighbour one ulp either side, or a value a careless config may hold (1e-300, subnormals,
/// 1e-155, where an LP2's `wn^2` underflows, the largest double, +-0, +-inf).
fn edge(rng: &mut Rng, name: &str) -> f64 {
    let r = coham_core::config::find_range(name);
    let (lo, hi) = r.map_or((0.0, 1.0), |r| (r.min, r.max));
    let values = [
        lo,
        next_up(lo),
        -next_up(-lo),
        hi,
        next_up(hi),
        -next_up(-hi),
        1e-300,
        5e-324,
        f64::MIN_POSITIVE / 2.0,
        1e-155,
        f64::MAX,
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    values[rng.below(values.len())]
}

/// A random table of `n` points with increasing x (the core validates the rest).
fn redraw_table(rng: &mut Rng, x0: f64, x1: f64, y0: f64, y1: f64) -> (Vec<f64>, Vec<f64>) {
    let n = 2 + rng.below(6);
    let mut x: Vec<f64> = (0..n).map(|_| rng.range(x0, x1)).collect();
    x.sort_by(f64::total_cmp);
    let y = (0..n).map(|_| rng.range(y0, y1)).collect();
    (x, y)
}

struct Limits {
    tilt_min_rad: f64,
    tilt_max_rad: f64,
    tilt_rate_rad_s: f64,
    tilt_acc_rad_s2: f64,
    yaw_rate_rad_s: f64,
    yaw_acc_rad_s2: f64,
    yaw_jerk_rad_s3: f64,
}

impl Limits {
    fn of(cfg: &CohamConfig) -> Self {
        let r = |name: &CStr| get(cfg, name).to_radians();
        Limits {
            tilt_min_rad: r(c"platform.tilt_min_deg"),
            tilt_max_rad: r(c"platform.tilt_max_deg"),
            tilt_rate_rad_s: r(c"platform.tilt_rate_max_deg_s"),
            tilt_acc_rad_s2: r(c"platform.tilt_acc_max_deg_s2"),
            yaw_rate_rad_s: r(c"platform.yaw_rate_max_deg_s"),
            yaw_acc_rad_s2: r(c"platform.yaw_acc_max_deg_s2"),
            yaw_jerk_rad_s3: r(c"platform.yaw_jerk_max_deg_s3"),
        }
    }

    /// The first limit `o` breaks, if any (relative slack 1e-9 for the final multiply by dt).
    fn violation(&self, o: &CohamOutput, omega_dot_prev: f64, dt_s: f64) -> Option<String> {
        if let Some(c) = COLUMNS.iter().find(|c| !(c.get)(o).is_finite()) {
            return Some(format!("non-finite {}", c.name));
        }
        let s = 1.0 + 1e-9;
        let th = o.theta_cabin_rad;
        let eps = 1e-9f64.to_radians();
        let jerk = (o.omega_dot_centrifuge_rad_s2 - omega_dot_prev) / dt_s;
        let checks = [
            (
                th >= self.tilt_min_rad - eps && th <= self.tilt_max_rad + eps,
                "tilt range",
                th,
            ),
            (
                o.cabin_rate_rad_s.abs() <= self.tilt_rate_rad_s * s,
                "tilt rate",
                o.cabin_rate_rad_s,
            ),
            (
                o.cabin_acc_rad_s2.abs() <= self.tilt_acc_rad_s2 * s,
                "tilt acc",
                o.cabin_acc_rad_s2,
            ),
            (
                o.omega_centrifuge_rad_s <= self.yaw_rate_rad_s * s,
                "yaw rate",
                o.omega_centrifuge_rad_s,
            ),
            (
                o.omega_dot_centrifuge_rad_s2.abs() <= self.yaw_acc_rad_s2 * s,
                "yaw acc",
                o.omega_dot_centrifuge_rad_s2,
            ),
            (jerk.abs() <= self.yaw_jerk_rad_s3 * s, "yaw jerk", jerk),
        ];
        checks
            .iter()
            .find(|c| !c.0)
            .map(|c| format!("{} {:.6} (deg units)", c.1, c.2.to_degrees()))
    }
}

/// A G profile: onsets to random targets at random rates, holds, stick following the G with
/// noise, and faults (NaN, inf, huge values, bursts of them).
struct Profile {
    nz_g: f64,
    target_g: f64,
    rate_g_s: f64,
    hold_left_s: f64,
    fault_left: usize,
}

impl Profile {
    fn new() -> Self {
        Profile {
            nz_g: 1.0,
            target_g: 1.0,
            rate_g_s: 1.0,
            hold_left_s: 1.0,
            fault_left: 0,
        }
    }

    fn next(&mut self, rng: &mut Rng, dt_s: f64) -> (f64, f64) {
        self.hold_left_s -= dt_s;
        if self.hold_left_s <= 0.0 {
            self.target_g = if rng.chance(0.1) {
                rng.range(-3.0, 13.0)
            } else {
                rng.range(0.5, 9.0)
            };
            self.rate_g_s = rng.log_range(0.1, 20.0);
            self.hold_left_s = rng.log_range(0.05, 10.0);
        }
        let step = self.rate_g_s * dt_s;
        self.nz_g += (self.target_g - self.nz_g).clamp(-step, step);
        let stick = 8.0 * (self.target_g - 1.0) + rng.range(-2.0, 2.0);
        let nz = self.nz_g + rng.range(-0.02, 0.02);
        if self.fault_left == 0 && rng.chance(2e-4) {
            let longest = if rng.chance(0.5) { 3 } else { 2000 };
            self.fault_left = 1 + rng.below(longest);
        }
        if self.fault_left > 0 {
            self.fault_left -= 1;
            let bad = [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                1e300,
                -1e300,
                1e-310,
            ];
            let b = bad[rng.below(bad.len())];
            return if rng.chance(0.5) { (b, stick) } else { (nz, b) };
        }
        (nz, stick)
    }
}

#[derive(Default)]
struct Tally {
    configs_tried: u64,
    configs_accepted: u64,
    steps: u64,
    per_filter_steps: [u64; coham_core::FilterKind::ALL.len()],
    violations: u64,
}

fn campaign(seed: u64, steps: u64) -> Tally {
    let mut rng = Rng(seed);
    let fields = number_fields();
    let filters = filter_names();
    let mut t = Tally::default();
    let mut cfg = Box::new(CohamConfig {
        opaque: [0; COHAM_CONFIG_WORDS],
    });
    let mut cue = Box::new(CohamCue {
        opaque: [0; COHAM_CUE_WORDS],
    });
    let mut err = [0 as c_char; 256];
    while t.steps < steps {
        t.configs_tried += 1;
        let (p, f) = (rng.below(PRESETS.len()), rng.below(filters.len()));
        // SAFETY: valid pointers and sizes; NUL-terminated names.
        let r = unsafe {
            coham_config_default(
                &mut *cfg,
                size_of::<CohamConfig>(),
                PRESETS[p].as_ptr(),
                filters[f].as_ptr(),
            )
        };
        assert_eq!(r, CohamResult::CohamOk);
        let wild = rng.chance(0.2);
        for name in &fields {
            if rng.chance(0.35) {
                let v = redraw(&mut rng, name.to_str().unwrap(), get(&cfg, name), wild);
                set(&mut cfg, name, v);
            }
        }
        if rng.chance(0.5) {
            let mode = [c"auto", c"on", c"off"][rng.below(3)];
            // SAFETY: NUL-terminated names.
            let r = unsafe {
                coham_config_set_choice(&mut *cfg, c"conditioning.mode".as_ptr(), mode.as_ptr())
            };
            assert_eq!(r, CohamResult::CohamOk);
        }
        // One configuration in four has one or two fields at an edge value.
        if rng.chance(0.25) {
            for _ in 0..1 + rng.below(2) {
                let name = &fields[rng.below(fields.len())];
                set(&mut cfg, name, edge(&mut rng, name.to_str().unwrap()));
            }
        }
        if rng.chance(0.3) {
            let (x, y) = redraw_table(&mut rng, 0.5, 10.0, 0.5, 8.0);
            // SAFETY: `x` and `y` hold `x.len()` doubles.
            let _ = unsafe {
                coham_config_set_table(&mut *cfg, c"caz".as_ptr(), x.as_ptr(), y.as_ptr(), x.len())
            };
        }
        if rng.chance(0.2) {
            let (x, y) = redraw_table(&mut rng, -3.0, 12.0, -3.0, 12.0);
            // SAFETY: as above.
            let _ = unsafe {
                coham_config_set_table(
                    &mut *cfg,
                    c"g_scale".as_ptr(),
                    x.as_ptr(),
                    y.as_ptr(),
                    x.len(),
                )
            };
        }
        if rng.chance(0.3) {
            // SAFETY: NUL-terminated names.
            let axis = if rng.chance(0.5) { c"roll" } else { c"pitch" };
            let _ = unsafe {
                coham_config_set_choice(&mut *cfg, c"platform.tilt_axis".as_ptr(), axis.as_ptr())
            };
        }
        let dt_s = match rng.below(4) {
            0 => 0.01,
            1 => 0.001,
            _ => rng.log_range(DT_MIN_S, DT_MAX_S),
        };
        // SAFETY: valid pointers and sizes.
        let r = unsafe {
            coham_cue_init(
                &mut *cue,
                size_of::<CohamCue>(),
                &*cfg,
                dt_s,
                1.0,
                0.0,
                err.as_mut_ptr(),
                err.len(),
            )
        };
        if r == CohamResult::CohamInvalidConfig {
            continue;
        }
        assert_eq!(r, CohamResult::CohamOk, "init: {r:?}");
        t.configs_accepted += 1;
        let limits = Limits::of(&cfg);
        // About 60 s of flight, at most 40 000 steps per configuration, at least 10.
        let n = ((60.0 / dt_s) as u64)
            .clamp(10, 40_000)
            .min(steps - t.steps);
        let mut profile = Profile::new();
        let mut out = CohamOutput::default();
        let mut omega_dot_prev = 0.0;
        for i in 0..n {
            let (nz, stick) = profile.next(&mut rng, dt_s);
            // SAFETY: `cue` was initialised above.
            let r = unsafe { coham_cue_step(&mut *cue, nz, stick, &mut out) };
            assert_eq!(r, CohamResult::CohamOk, "step: {r:?}");
            if i == 0 {
                omega_dot_prev = out.omega_dot_centrifuge_rad_s2;
            }
            if let Some(what) = limits.violation(&out, omega_dot_prev, dt_s) {
                t.violations += 1;
                if t.violations <= 5 {
                    eprintln!(
                        "VIOLATION seed {seed} config #{} ({} on {}, dt {dt_s:e} s) step {i}: {what}; input nz {nz} stick {stick}",
                        t.configs_tried,
                        filters[f].to_str().unwrap(),
                        PRESETS[p].to_str().unwrap()
                    );
                    for name in &fields {
                        eprintln!("  {} = {}", name.to_str().unwrap(), get(&cfg, name));
                    }
                }
            }
            omega_dot_prev = out.omega_dot_centrifuge_rad_s2;
        }
        t.steps += n;
        t.per_filter_steps[f] += n;
    }
    t
}

fn arg(args: &[String], flag: &str, default: u64) -> u64 {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.replace('_', "").parse::<f64>().expect("a number") as u64)
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps = arg(&args, "--steps", 1_000_000);
    let seed = arg(&args, "--seed", 1);
    let threads = arg(
        &args,
        "--threads",
        std::thread::available_parallelism().map_or(1, |n| n.get() as u64),
    )
    .max(1);
    eprintln!("fuzz: {steps} steps through the C ABI, seed {seed}, {threads} thread(s)");
    let start = Instant::now();
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                let share = steps / threads + u64::from(k < steps % threads);
                s.spawn(move || campaign(seed.wrapping_mul(1_000_003).wrapping_add(k), share))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut total = Tally::default();
    for t in &tallies {
        total.configs_tried += t.configs_tried;
        total.configs_accepted += t.configs_accepted;
        total.steps += t.steps;
        total.violations += t.violations;
        for (k, n) in t.per_filter_steps.iter().enumerate() {
            total.per_filter_steps[k] += n;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let per_filter: Vec<String> = coham_core::FilterKind::NAMES
        .iter()
        .zip(total.per_filter_steps)
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
    println!(
        "fuzz: {} steps in {secs:.1} s ({:.2} M steps/s), {} of {} random configurations accepted; \
         steps per filter: {}; violations: {}",
        total.steps,
        total.steps as f64 / secs / 1e6,
        total.configs_accepted,
        total.configs_tried,
        per_filter.join(", "),
        total.violations
    );
    if total.violations > 0 {
        std::process::exit(1);
    }
}
