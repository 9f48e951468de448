//! `coham._core`: thin PyO3 wrappers of `coham-core`. The per-sample loop runs here in Rust,
//! with the GIL released; Python converts units at the edges.
#![allow(missing_docs)] // PyO3 items are documented in python/coham/_core.pyi.

use coham_core::table::Table;
use coham_core::{
    flags, kinematics as kin, ConfigError, Cue, CueConfig, CueInput, CueOutput, CueState,
    FilterKind, PlatformConfig, TiltAxis,
};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// `CueOutput`'s f64 fields, in the order of `COLUMNS`.
fn output_values(o: &CueOutput) -> [f64; 20] {
    [
        o.g_demand_g,
        o.g_act_g,
        o.g_sim_g,
        o.omega_centrifuge_rad_s,
        o.omega_dot_centrifuge_rad_s2,
        o.theta_true_rad,
        o.theta_cmd_rad,
        o.theta_cabin_rad,
        o.mismatch_rad,
        o.cabin_rate_rad_s,
        o.cabin_acc_rad_s2,
        o.a_t_misalignment_rad,
        o.alpha_x_rad_s2,
        o.alpha_y_rad_s2,
        o.alpha_z_rad_s2,
        o.coriolis_rad_s2,
        o.g_lead_g,
        o.g_max_unf_g,
        o.g_max_filt_g,
        o.u_coham_rad,
    ]
}

fn config_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Reads fields from one section of the config dict, refusing unknown keys.
struct Section<'a, 'py> {
    name: &'static str,
    dict: &'a Bound<'py, PyDict>,
    seen: Vec<String>,
}

impl<'a, 'py> Section<'a, 'py> {
    fn new(name: &'static str, dict: &'a Bound<'py, PyDict>) -> Self {
        Section {
            name,
            dict,
            seen: Vec::new(),
        }
    }

    fn f64(&mut self, key: &str, target: &mut f64) -> PyResult<()> {
        self.seen.push(key.to_owned());
        if let Some(v) = self.dict.get_item(key)? {
            *target = v.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "config field `{}.{key}`: expected a number, got {}",
                    self.name,
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
        }
        Ok(())
    }

    fn vec(&mut self, key: &str) -> PyResult<Option<Vec<f64>>> {
        self.seen.push(key.to_owned());
        match self.dict.get_item(key)? {
            None => Ok(None),
            Some(v) => v.extract::<Vec<f64>>().map(Some).map_err(|_| {
                PyTypeError::new_err(format!(
                    "config field `{}.{key}`: expected a list of numbers",
                    self.name
                ))
            }),
        }
    }

    fn finish(self) -> PyResult<()> {
        for k in self.dict.keys() {
            let k: String = k.extract()?;
            if !self.seen.contains(&k) {
                return Err(PyKeyError::new_err(format!(
                    "config section `{}`: unknown field `{k}` (expected one of: {})",
                    self.name,
                    self.seen.join(", ")
                )));
            }
        }
        Ok(())
    }
}

fn sub_dict<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyDict>>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) => v.cast_into::<PyDict>().map(Some).map_err(|_| {
            PyTypeError::new_err(format!("config section `{key}`: expected a table (dict)"))
        }),
    }
}

fn table_from(
    d: &Bound<'_, PyDict>,
    section: &'static str,
    xk: &str,
    yk: &str,
    current: Table,
) -> PyResult<Table> {
    let Some(t) = sub_dict(d, section)? else {
        return Ok(current);
    };
    let mut s = Section::new(section, &t);
    let x = s.vec(xk)?.unwrap_or_else(|| current.xs().to_vec());
    let y = s.vec(yk)?.unwrap_or_else(|| current.ys().to_vec());
    s.finish()?;
    Table::try_new(&x, &y, section).map_err(config_error)
}

/// Build a `CueConfig` from the nested dict the Python `CueConfig.to_dict()` produces. Missing
/// fields keep the defaults of the named platform; unknown fields are refused.
fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<CueConfig> {
    let mut cfg = CueConfig::default();
    let known = [
        "filter",
        "platform",
        "g_scale",
        "stick_law",
        "coham",
        "input_limits",
    ];
    for k in d.keys() {
        let k: String = k.extract()?;
        if !known.contains(&k.as_str()) {
            return Err(PyKeyError::new_err(format!(
                "config: unknown section `{k}` (expected one of: {})",
                known.join(", ")
            )));
        }
    }
    if let Some(f) = d.get_item("filter")? {
        let name: String = f.extract()?;
        cfg.filter = FilterKind::from_name(&name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "config field `filter`: expected 'coham' or 'rocketman', got '{name}'"
            ))
        })?;
    }
    if let Some(p) = sub_dict(d, "platform")? {
        let mut s = Section::new("platform", &p);
        let c = &mut cfg.platform;
        s.f64("arm_radius_m", &mut c.arm_radius_m)?;
        s.f64("yaw_rate_max_deg_s", &mut c.yaw_rate_max_deg_s)?;
        s.f64("yaw_acc_max_deg_s2", &mut c.yaw_acc_max_deg_s2)?;
        s.f64("yaw_jerk_max_deg_s3", &mut c.yaw_jerk_max_deg_s3)?;
        s.f64("tilt_min_deg", &mut c.tilt_min_deg)?;
        s.f64("tilt_max_deg", &mut c.tilt_max_deg)?;
        s.f64("tilt_rate_max_deg_s", &mut c.tilt_rate_max_deg_s)?;
        s.f64("tilt_acc_max_deg_s2", &mut c.tilt_acc_max_deg_s2)?;
        s.seen.push("tilt_axis".into());
        if let Some(a) = p.get_item("tilt_axis")? {
            let a: String = a.extract()?;
            c.tilt_axis = match a.as_str() {
                "pitch" => TiltAxis::Pitch,
                "roll" => TiltAxis::Roll,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "config field `platform.tilt_axis`: expected 'pitch' or 'roll', got '{a}'"
                    )))
                }
            };
        }
        s.finish()?;
    }
    cfg.g_scale = table_from(d, "g_scale", "nz_g", "g_sim_g", cfg.g_scale)?;
    cfg.stick_law = table_from(
        d,
        "stick_law",
        "stick_pitch_lbf",
        "nz_incremental_g",
        cfg.stick_law,
    )?;
    if let Some(p) = sub_dict(d, "coham")? {
        let mut s = Section::new("coham", &p);
        let c = &mut cfg.coham;
        s.f64("caz_deg", &mut c.caz_deg)?;
        s.f64("g_floor_g", &mut c.g_floor_g)?;
        s.f64("g_low_g", &mut c.g_low_g)?;
        s.f64("lp2_damping", &mut c.lp2_damping)?;
        s.f64("lp2_natural_freq_rad_s", &mut c.lp2_natural_freq_rad_s)?;
        s.finish()?;
    }
    if let Some(p) = sub_dict(d, "input_limits")? {
        let mut s = Section::new("input_limits", &p);
        let c = &mut cfg.input_limits;
        s.f64("nz_min_g", &mut c.nz_min_g)?;
        s.f64("nz_max_g", &mut c.nz_max_g)?;
        s.f64("stick_pitch_abs_max_lbf", &mut c.stick_pitch_abs_max_lbf)?;
        s.f64("fault_hold_s", &mut c.fault_hold_s)?;
        s.finish()?;
    }
    Ok(cfg)
}

fn config_to_dict<'py>(py: Python<'py>, cfg: &CueConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("filter", cfg.filter.name())?;
    let p = PyDict::new(py);
    let c = &cfg.platform;
    p.set_item("arm_radius_m", c.arm_radius_m)?;
    p.set_item("yaw_rate_max_deg_s", c.yaw_rate_max_deg_s)?;
    p.set_item("yaw_acc_max_deg_s2", c.yaw_acc_max_deg_s2)?;
    p.set_item("yaw_jerk_max_deg_s3", c.yaw_jerk_max_deg_s3)?;
    p.set_item("tilt_min_deg", c.tilt_min_deg)?;
    p.set_item("tilt_max_deg", c.tilt_max_deg)?;
    p.set_item("tilt_rate_max_deg_s", c.tilt_rate_max_deg_s)?;
    p.set_item("tilt_acc_max_deg_s2", c.tilt_acc_max_deg_s2)?;
    p.set_item(
        "tilt_axis",
        match c.tilt_axis {
            TiltAxis::Pitch => "pitch",
            TiltAxis::Roll => "roll",
        },
    )?;
    d.set_item("platform", p)?;
    let g = PyDict::new(py);
    g.set_item("nz_g", PyList::new(py, cfg.g_scale.xs())?)?;
    g.set_item("g_sim_g", PyList::new(py, cfg.g_scale.ys())?)?;
    d.set_item("g_scale", g)?;
    let s = PyDict::new(py);
    s.set_item("stick_pitch_lbf", PyList::new(py, cfg.stick_law.xs())?)?;
    s.set_item("nz_incremental_g", PyList::new(py, cfg.stick_law.ys())?)?;
    d.set_item("stick_law", s)?;
    let k = PyDict::new(py);
    let c = &cfg.coham;
    k.set_item("caz_deg", c.caz_deg)?;
    k.set_item("g_floor_g", c.g_floor_g)?;
    k.set_item("g_low_g", c.g_low_g)?;
    k.set_item("lp2_damping", c.lp2_damping)?;
    k.set_item("lp2_natural_freq_rad_s", c.lp2_natural_freq_rad_s)?;
    d.set_item("coham", k)?;
    let l = PyDict::new(py);
    let c = &cfg.input_limits;
    l.set_item("nz_min_g", c.nz_min_g)?;
    l.set_item("nz_max_g", c.nz_max_g)?;
    l.set_item("stick_pitch_abs_max_lbf", c.stick_pitch_abs_max_lbf)?;
    l.set_item("fault_hold_s", c.fault_hold_s)?;
    d.set_item("input_limits", l)?;
    Ok(d)
}

fn build(config: &Bound<'_, PyDict>, dt_s: f64) -> PyResult<Cue> {
    Cue::try_build(&config_from_dict(config)?, dt_s).map_err(config_error)
}

/// The default configuration for a platform preset and filter, as a nested dict.
#[pyfunction]
#[pyo3(signature = (platform = "desdemona", filter = "coham"))]
fn default_config<'py>(
    py: Python<'py>,
    platform: &str,
    filter: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = PlatformConfig::preset(platform).ok_or_else(|| {
        PyValueError::new_err(format!(
            "platform: expected one of {:?}, got '{platform}'",
            PlatformConfig::PRESETS
        ))
    })?;
    let f = FilterKind::from_name(filter).ok_or_else(|| {
        PyValueError::new_err(format!(
            "filter: expected 'coham' or 'rocketman', got '{filter}'"
        ))
    })?;
    config_to_dict(
        py,
        &CueConfig {
            filter: f,
            platform: p,
            ..CueConfig::default()
        },
    )
}

/// Validate a config dict for `dt_s`; returns it completed with defaults, raises naming the field.
#[pyfunction]
fn validate_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    dt_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = config_from_dict(config)?;
    Cue::try_build(&cfg, dt_s).map_err(config_error)?;
    config_to_dict(py, &cfg)
}

/// Degrees per radian, for the output columns.
const DEG: f64 = coham_core::DEG_PER_RAD;

/// Output columns in final units (the CLI's names), in the order of `output_values`: (column,
/// scale). The conversion happens in the loop, so Python allocates nothing per column.
const COLUMNS: [(&str, f64); 20] = [
    ("g_demand_g", 1.0),
    ("g_act_g", 1.0),
    ("g_sim_g", 1.0),
    ("omega_centrifuge_rad_s", 1.0),
    ("omega_dot_centrifuge_rad_s2", 1.0),
    ("theta_true_deg", DEG),
    ("theta_cmd_deg", DEG),
    ("theta_cabin_deg", DEG),
    ("mismatch_deg", DEG),
    ("cabin_rate_deg_s", DEG),
    ("cabin_acc_deg_s2", DEG),
    ("a_t_misalignment_deg", DEG),
    ("alpha_x_deg_s2", DEG),
    ("alpha_y_deg_s2", DEG),
    ("alpha_z_deg_s2", DEG),
    ("coriolis_deg_s2", DEG),
    ("g_lead_g", 1.0),
    ("g_max_unf_g", 1.0),
    ("g_max_filt_g", 1.0),
    ("u_coham_deg", DEG),
];

/// Columns only COHAM produces (the last four of `COLUMNS`).
const N_COMMON: usize = 16;

/// Run the cueing over whole arrays (trimmed on the first sample). Returns the output columns
/// in the CLI's units and names (deg, G), COHAM's own columns only for COHAM, and `status_flags`.
#[pyfunction]
fn cue_columns<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    dt_s: f64,
    nz_g: PyReadonlyArray1<'py, f64>,
    stick_pitch_lbf: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let cue = build(config, dt_s)?;
    let nz = nz_g.as_slice()?;
    let stick = stick_pitch_lbf.as_slice()?;
    if nz.len() != stick.len() {
        return Err(PyValueError::new_err(format!(
            "nz_g and stick_pitch_lbf must have the same length, got {} and {}",
            nz.len(),
            stick.len()
        )));
    }
    let n = nz.len();
    let ncols = n_columns(cue.filter());
    let (cols, fl) = py.detach(|| {
        let mut cols: Vec<Vec<f64>> = (0..ncols).map(|_| Vec::with_capacity(n)).collect();
        let mut fl = Vec::with_capacity(n);
        if n > 0 {
            let mut st = CueState::trimmed(
                &cue,
                CueInput {
                    nz_g: nz[0],
                    stick_pitch_lbf: stick[0],
                },
            );
            for (&nz_g, &stick_pitch_lbf) in nz.iter().zip(stick) {
                let o = cue.step(
                    &mut st,
                    CueInput {
                        nz_g,
                        stick_pitch_lbf,
                    },
                );
                for ((c, v), &(_, scale)) in
                    cols.iter_mut().zip(output_values(&o)).zip(COLUMNS.iter())
                {
                    c.push(v * scale);
                }
                fl.push(o.flags);
            }
        }
        (cols, fl)
    });
    let d = PyDict::new(py);
    for (c, &(name, _)) in cols.into_iter().zip(COLUMNS.iter()) {
        d.set_item(name, c.into_pyarray(py))?;
    }
    d.set_item("status_flags", fl.into_pyarray(py))?;
    Ok(d)
}

/// Streaming cueing for step-by-step (real-time) use.
#[pyclass(module = "coham._core")]
struct Cueing {
    cue: Cue,
    state: CueState,
}

impl Cueing {
    fn ncols(&self) -> usize {
        n_columns(self.cue.filter())
    }
}

/// How many of `COLUMNS` a filter produces.
fn n_columns(filter: FilterKind) -> usize {
    if filter == FilterKind::Coham {
        COLUMNS.len()
    } else {
        N_COMMON
    }
}

#[pymethods]
impl Cueing {
    #[new]
    #[pyo3(signature = (config, dt_s, nz_g = 1.0, stick_pitch_lbf = 0.0))]
    fn new(
        config: &Bound<'_, PyDict>,
        dt_s: f64,
        nz_g: f64,
        stick_pitch_lbf: f64,
    ) -> PyResult<Self> {
        let cue = build(config, dt_s)?;
        let state = CueState::trimmed(
            &cue,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        Ok(Cueing { cue, state })
    }

    /// One sample; returns the output columns of `cue_columns` as floats, and `status_flags`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        nz_g: f64,
        stick_pitch_lbf: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let o = self.cue.step(
            &mut self.state,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        let d = PyDict::new(py);
        for (v, &(name, scale)) in output_values(&o).into_iter().zip(&COLUMNS[..self.ncols()]) {
            d.set_item(name, v * scale)?;
        }
        d.set_item("status_flags", o.flags)?;
        Ok(d)
    }

    /// Re-trim on a constant input.
    #[pyo3(signature = (nz_g = 1.0, stick_pitch_lbf = 0.0))]
    fn reset(&mut self, nz_g: f64, stick_pitch_lbf: f64) {
        self.state = CueState::trimmed(
            &self.cue,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
    }

    #[getter]
    fn dt_s(&self) -> f64 {
        self.cue.dt_s()
    }

    #[getter]
    fn filter(&self) -> &'static str {
        self.cue.filter().name()
    }
}

#[pyfunction]
fn omega_for_g_rad_s(g_level_g: f64, radius_m: f64) -> f64 {
    kin::omega_for_g_rad_s(g_level_g, radius_m)
}

#[pyfunction]
fn theta_true_from_g_rad(g_level_g: f64) -> f64 {
    kin::theta_true_from_g_rad(g_level_g)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    m.add_function(wrap_pyfunction!(cue_columns, m)?)?;
    m.add_function(wrap_pyfunction!(omega_for_g_rad_s, m)?)?;
    m.add_function(wrap_pyfunction!(theta_true_from_g_rad, m)?)?;
    m.add_class::<Cueing>()?;
    m.add(
        "OUTPUT_COLUMNS",
        COLUMNS.iter().map(|c| c.0).collect::<Vec<_>>(),
    )?;
    m.add("FLAG_NAMES", flags::NAMES.to_vec())?;
    m.add("PLATFORMS", PlatformConfig::PRESETS.to_vec())?;
    m.add("G0_M_S2", kin::G0_M_S2)?;
    Ok(())
}
