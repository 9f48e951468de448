//! `coham._core`: thin PyO3 wrappers of `coham-core`. The per-sample loop runs here in Rust,
//! with the GIL released; Python converts nothing per sample. The config dict and the output
//! columns are both derived from the core's schemas (`coham_core::schema`, `COLUMNS`), so this
//! file lists no field and no column by hand.
#![allow(missing_docs)] // PyO3 items are documented in python/coham/_core.pyi.

use coham_core::config::{self, Field};
use coham_core::filters::predictive::qp;
use coham_core::filters::AnyFilterState;
use coham_core::perception as per;
use coham_core::schema::{ChoiceField, NumberField, TableField, Visitor};
use coham_core::table::Table;
use coham_core::{
    batch, columns, flags, kinematics as kin, ConfigError, Cue, CueConfig, CueInput, CueState,
    FilterKind, PlatformConfig, COLUMNS,
};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

mod csv;

fn config_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn dotted(section: &str, name: &str) -> String {
    if section.is_empty() {
        name.to_owned()
    } else {
        format!("{section}.{name}")
    }
}

/// Reads a nested config dict into a `CueConfig`: missing fields keep their current value,
/// wrong types and unknown options are refused naming the field.
struct FromDict<'a, 'py> {
    dict: &'a Bound<'py, PyDict>,
}

impl FromDict<'_, '_> {
    fn item(&self, section: &str, name: &str) -> PyResult<Option<Bound<'_, PyAny>>> {
        if section.is_empty() {
            return self.dict.get_item(name);
        }
        match self.dict.get_item(section)? {
            None => Ok(None),
            Some(s) => {
                let s = s.cast_into::<PyDict>().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "config section `{section}`: expected a table (dict)"
                    ))
                })?;
                s.get_item(name)
            }
        }
    }
}

impl Visitor for FromDict<'_, '_> {
    type Error = PyErr;
    fn number(&mut self, f: &NumberField, value: &mut f64) -> PyResult<()> {
        if let Some(v) = self.item(f.section, f.name)? {
            if v.is_instance_of::<pyo3::types::PyBool>() {
                return Err(PyTypeError::new_err(format!(
                    "config field `{}`: expected a number [{}], got a boolean",
                    dotted(f.section, f.name),
                    f.unit
                )));
            }
            *value = v.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "config field `{}`: expected a number [{}], got {}",
                    dotted(f.section, f.name),
                    f.unit,
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
        }
        Ok(())
    }
    fn table(&mut self, f: &TableField, value: &mut Table) -> PyResult<()> {
        let list = |name: &str| -> PyResult<Option<Vec<f64>>> {
            match self.item(f.section, name)? {
                None => Ok(None),
                Some(v) => v.extract::<Vec<f64>>().map(Some).map_err(|_| {
                    PyTypeError::new_err(format!(
                        "config field `{}.{name}`: expected a list of numbers",
                        f.section
                    ))
                }),
            }
        };
        let (x, y) = (list(f.x_name)?, list(f.y_name)?);
        if x.is_some() || y.is_some() {
            let x = x.unwrap_or_else(|| value.xs().to_vec());
            let y = y.unwrap_or_else(|| value.ys().to_vec());
            *value = Table::try_new(&x, &y, f.section).map_err(config_error)?;
        }
        Ok(())
    }
    fn choice(&mut self, f: &ChoiceField, index: &mut usize) -> PyResult<()> {
        if let Some(v) = self.item(f.section, f.name)? {
            let name: String = v.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "config field `{}`: expected one of {:?}",
                    dotted(f.section, f.name),
                    f.options
                ))
            })?;
            let is_filter = f.section.is_empty() && f.name == "filter";
            let name = if is_filter {
                FilterKind::from_name(&name)
                    .map(|k| k.name().to_owned())
                    .unwrap_or(name)
            } else {
                name
            };
            *index = f.options.iter().position(|o| *o == name).ok_or_else(|| {
                let options = if is_filter {
                    FilterKind::accepted().to_string()
                } else {
                    f.options.join(", ")
                };
                PyValueError::new_err(format!(
                    "config field `{}`: expected one of {options}, got '{name}'",
                    dotted(f.section, f.name),
                ))
            })?;
        }
        Ok(())
    }
}

/// The schema's sections and their keys, for refusing unknown keys by name.
fn known_keys() -> Vec<(&'static str, Vec<&'static str>)> {
    let mut out: Vec<(&'static str, Vec<&'static str>)> = Vec::new();
    let mut add = |section: &'static str, name: &'static str| match out
        .iter_mut()
        .find(|(s, _)| *s == section)
    {
        Some((_, keys)) => keys.push(name),
        None => out.push((section, vec![name])),
    };
    config::fields(|f| match f {
        Field::Number(n) => add(n.section, n.name),
        Field::Choice(c) => add(c.section, c.name),
        Field::Table(t) => {
            add(t.section, t.x_name);
            add(t.section, t.y_name)
        }
    });
    out
}

fn check_keys(d: &Bound<'_, PyDict>) -> PyResult<()> {
    let known = known_keys();
    let top: Vec<&str> = known
        .iter()
        .flat_map(|(s, keys)| if s.is_empty() { keys.clone() } else { vec![*s] })
        .collect();
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        if !top.contains(&k.as_str()) {
            return Err(PyKeyError::new_err(format!(
                "config: unknown section `{k}` (expected one of: {})",
                top.join(", ")
            )));
        }
        if let Some((section, keys)) = known.iter().find(|(s, _)| *s == k) {
            if let Ok(sub) = v.cast_into::<PyDict>() {
                for key in sub.keys() {
                    let key: String = key.extract()?;
                    if !keys.contains(&key.as_str()) {
                        return Err(PyKeyError::new_err(format!(
                            "config section `{section}`: unknown field `{key}` (expected one of: {})",
                            keys.join(", ")
                        )));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Build a `CueConfig` from a nested dict (as `CueConfig.to_dict()` gives): missing fields
/// keep the defaults of Desdemona; unknown sections and fields are refused.
fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<CueConfig> {
    check_keys(d)?;
    let mut cfg = CueConfig::default();
    cfg.visit(&mut FromDict { dict: d })?;
    Ok(cfg)
}

/// Writes a `CueConfig` into a nested dict.
struct ToDict<'py> {
    py: Python<'py>,
    dict: Bound<'py, PyDict>,
}

impl<'py> ToDict<'py> {
    fn section(&self, name: &str) -> PyResult<Bound<'py, PyDict>> {
        if name.is_empty() {
            return Ok(self.dict.clone());
        }
        match self.dict.get_item(name)? {
            Some(s) => Ok(s.cast_into::<PyDict>()?),
            None => {
                let s = PyDict::new(self.py);
                self.dict.set_item(name, &s)?;
                Ok(s)
            }
        }
    }
}

impl Visitor for ToDict<'_> {
    type Error = PyErr;
    fn number(&mut self, f: &NumberField, value: &mut f64) -> PyResult<()> {
        self.section(f.section)?.set_item(f.name, *value)
    }
    fn table(&mut self, f: &TableField, value: &mut Table) -> PyResult<()> {
        let s = self.section(f.section)?;
        s.set_item(f.x_name, PyList::new(self.py, value.xs())?)?;
        s.set_item(f.y_name, PyList::new(self.py, value.ys())?)
    }
    fn choice(&mut self, f: &ChoiceField, index: &mut usize) -> PyResult<()> {
        self.section(f.section)?.set_item(f.name, f.options[*index])
    }
}

fn config_to_dict<'py>(py: Python<'py>, cfg: &CueConfig) -> PyResult<Bound<'py, PyDict>> {
    let mut w = ToDict {
        py,
        dict: PyDict::new(py),
    };
    let mut copy = *cfg;
    copy.visit(&mut w)?;
    Ok(w.dict)
}

fn build(config: &Bound<'_, PyDict>, dt_s: f64) -> PyResult<Cue> {
    Cue::try_build(&config_from_dict(config)?, dt_s).map_err(config_error)
}

fn filter_kind(filter: &str) -> PyResult<FilterKind> {
    FilterKind::from_name(filter).ok_or_else(|| {
        PyValueError::new_err(format!(
            "filter: expected one of {}, got '{filter}'",
            FilterKind::accepted()
        ))
    })
}

/// The filter registry (`FilterKind::INFO`, in id order): one dict per filter with `id`,
/// `name`, `aliases`, `label`, `prefix`, `sections`, `conditions`, `paper`, `guaranteed`, `doc`.
#[pyfunction]
fn filters<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    FilterKind::INFO
        .iter()
        .map(|f| {
            let d = PyDict::new(py);
            d.set_item("id", f.kind as usize)?;
            d.set_item("name", f.name)?;
            d.set_item("aliases", f.aliases.to_vec())?;
            d.set_item("label", f.label)?;
            d.set_item("prefix", f.prefix)?;
            d.set_item("sections", f.sections.to_vec())?;
            d.set_item("conditions", f.conditions.to_vec())?;
            d.set_item("paper", f.paper)?;
            d.set_item("guaranteed", f.guaranteed)?;
            d.set_item("doc", f.doc)?;
            Ok(d)
        })
        .collect()
}

/// The registry's name of the filter `filter` names (a name or an alias: `rm` -> `rocketman`);
/// ValueError listing the accepted names and aliases otherwise.
#[pyfunction]
fn filter_name(filter: &str) -> PyResult<&'static str> {
    Ok(filter_kind(filter)?.name())
}

/// The default configuration for a platform preset and filter, as a nested dict.
#[pyfunction]
#[pyo3(signature = (platform = "desdemona", filter = "coham"))]
fn default_config<'py>(
    py: Python<'py>,
    platform: &str,
    filter: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = CueConfig::preset(platform, filter_kind(filter)?).ok_or_else(|| {
        PyValueError::new_err(format!(
            "platform: expected one of {}, got '{platform}'",
            PlatformConfig::PRESETS.join(", ")
        ))
    })?;
    config_to_dict(py, &cfg)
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

/// What the input conditioning does for `config` at `dt_s`: whether it is active for the
/// config's filter, each channel's cut-off as applied [Hz] (`inf`: unfiltered) and its delay of
/// slow signals [s].
#[pyfunction]
fn conditioning_info<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    dt_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cue = build(config, dt_s)?;
    let c = cue.conditioning();
    let d = PyDict::new(py);
    d.set_item("active", c.is_active())?;
    d.set_item("nz_cutoff_hz", c.nz().cutoff_hz())?;
    d.set_item("stick_cutoff_hz", c.stick().cutoff_hz())?;
    d.set_item("nz_lag_s", c.nz().lag_s(dt_s))?;
    d.set_item("stick_lag_s", c.stick().lag_s(dt_s))?;
    Ok(d)
}

/// A declared range as a dict (`field`, `unit`, `min`, `min_inclusive`, `max`, `max_inclusive`,
/// `inf_means`, `whole`, `and`, `text`).
fn range_dict<'py>(py: Python<'py>, r: &coham_core::ranges::Range) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("field", r.field)?;
    d.set_item("unit", r.unit)?;
    d.set_item("min", r.min)?;
    d.set_item("min_inclusive", r.min_inclusive)?;
    d.set_item("max", r.max)?;
    d.set_item("max_inclusive", r.max_inclusive)?;
    d.set_item("inf_means", r.inf_means)?;
    d.set_item("whole", r.whole)?;
    d.set_item("and", r.and)?;
    d.set_item("text", r.to_string())?;
    Ok(d)
}

/// Every declared range (the sample time's, then every field's in schema order), as dicts.
#[pyfunction]
fn config_ranges<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let mut all = Vec::new();
    coham_core::config::ranges(|r| all.push(*r));
    all.iter().map(|r| range_dict(py, r)).collect()
}

/// The config schema: one dict per field, in TOML order (`section`, `name`, `kind` = `number`
/// | `table` | `choice`, and `unit`, `doc`, `x_name`/`y_name`, `options` as they apply).
#[pyfunction]
fn config_schema<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    let mut err = None;
    config::fields(|f| {
        let d = PyDict::new(py);
        let r = (|| -> PyResult<()> {
            match f {
                Field::Number(n) => {
                    d.set_item("kind", "number")?;
                    d.set_item("section", n.section)?;
                    d.set_item("name", n.name)?;
                    d.set_item("unit", n.unit)?;
                    d.set_item("doc", n.doc.trim())?;
                    d.set_item("range", n.range.to_string())?;
                    d.set_item("bounds", range_dict(py, &n.range)?)?;
                }
                Field::Table(t) => {
                    d.set_item("kind", "table")?;
                    d.set_item("section", t.section)?;
                    d.set_item("name", t.section)?;
                    d.set_item("x_name", t.x_name)?;
                    d.set_item("y_name", t.y_name)?;
                    d.set_item("doc", t.doc)?;
                    let r = coham_core::config::table_range(t.section);
                    d.set_item("range", r.map(|r| r.to_string()))?;
                    d.set_item("x_bounds", range_dict(py, &t.x_range)?)?;
                    d.set_item("y_bounds", range_dict(py, &t.y_range)?)?;
                }
                Field::Choice(c) => {
                    d.set_item("kind", "choice")?;
                    d.set_item("section", c.section)?;
                    d.set_item("name", c.name)?;
                    d.set_item("options", c.options.to_vec())?;
                    d.set_item("doc", c.doc.trim())?;
                }
            }
            out.append(d)
        })();
        if let Err(e) = r {
            err.get_or_insert(e);
        }
    });
    match err {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// Output columns of `filter` in file order (without the input columns and `status_flags`).
#[pyfunction]
fn output_columns(filter: &str) -> PyResult<Vec<&'static str>> {
    let k = filter_kind(filter)?;
    Ok(columns_of(k).map(|c| c.name).collect())
}

/// The column table: one dict per column (`name`, `unit`, `doc`, `filters`).
#[pyfunction]
fn column_table<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for c in COLUMNS.iter() {
        let d = PyDict::new(py);
        d.set_item("name", c.name)?;
        d.set_item("unit", c.unit)?;
        d.set_item("doc", c.doc)?;
        let fs: Vec<&str> = FilterKind::ALL
            .iter()
            .filter(|k| c.produced_by(**k))
            .map(|k| k.name())
            .collect();
        d.set_item("filters", fs)?;
        out.append(d)?;
    }
    Ok(out)
}

fn columns_of(filter: FilterKind) -> impl Iterator<Item = &'static coham_core::Column> {
    COLUMNS.iter().filter(move |c| c.produced_by(filter))
}

/// Run the cueing over whole arrays, trimmed on the first sample or on `trim` (nz [G], stick
/// [lbf]: where a host's stream started). Returns the filter's output columns in edge units
/// (deg, G) and `status_flags`.
#[pyfunction]
#[pyo3(signature = (config, dt_s, nz_g, stick_pitch_lbf, trim = None))]
fn cue_columns<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    dt_s: f64,
    nz_g: PyReadonlyArray1<'py, f64>,
    stick_pitch_lbf: PyReadonlyArray1<'py, f64>,
    trim: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let cue = build(config, dt_s)?;
    let (nz, stick) = log_inputs(&nz_g, &stick_pitch_lbf)?;
    let cols = produced(&cue);
    let (data, fl) = py.detach(|| {
        let Some((&nz_0, &stick_0)) = nz.first().zip(stick.first()) else {
            return (cols.iter().map(|_| Vec::new()).collect(), Vec::new());
        };
        let (nz_0, stick_0) = trim.unwrap_or((nz_0, stick_0));
        let mut st = CueState::trimmed(
            &cue,
            CueInput {
                nz_g: nz_0,
                stick_pitch_lbf: stick_0,
            },
        );
        run_block(&cue, &mut st, nz, stick, &cols)
    });
    columns_dict(py, data, fl, &cols)
}

/// The output columns `cue`'s filter produces, with their index in [`CueOutput::values`].
fn produced(cue: &Cue) -> Vec<(usize, &'static coham_core::Column)> {
    COLUMNS
        .iter()
        .enumerate()
        .filter(|(_, c)| c.produced_by(cue.filter()))
        .collect()
}

/// Step `cue` over the samples from `st`: each of `cols` in edge units, and the status bits.
fn run_block(
    cue: &Cue,
    st: &mut CueState,
    nz: &[f64],
    stick: &[f64],
    cols: &[(usize, &coham_core::Column)],
) -> (Vec<Vec<f64>>, Vec<u32>) {
    let mut data: Vec<Vec<f64>> = cols.iter().map(|_| Vec::with_capacity(nz.len())).collect();
    let mut fl = Vec::with_capacity(nz.len());
    for (&nz_g, &stick_pitch_lbf) in nz.iter().zip(stick) {
        let o = cue.step(
            st,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        let v = o.values();
        for (d, &(j, c)) in data.iter_mut().zip(cols) {
            d.push(v[j] * c.scale);
        }
        fl.push(o.flags);
    }
    (data, fl)
}

/// The columns of [`run_block`] as a dict of arrays by column name, with `status_flags`.
fn columns_dict<'py>(
    py: Python<'py>,
    data: Vec<Vec<f64>>,
    fl: Vec<u32>,
    cols: &[(usize, &coham_core::Column)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (v, (_, c)) in data.into_iter().zip(cols) {
        d.set_item(c.name, v.into_pyarray(py))?;
    }
    d.set_item(columns::STATUS_COLUMN, fl.into_pyarray(py))?;
    Ok(d)
}

fn log_inputs<'a>(
    nz_g: &'a PyReadonlyArray1<'_, f64>,
    stick_pitch_lbf: &'a PyReadonlyArray1<'_, f64>,
) -> PyResult<(&'a [f64], &'a [f64])> {
    let (nz, stick) = (nz_g.as_slice()?, stick_pitch_lbf.as_slice()?);
    if nz.len() != stick.len() {
        return Err(PyValueError::new_err(format!(
            "nz_g and stick_pitch_lbf must have the same length, got {} and {}",
            nz.len(),
            stick.len()
        )));
    }
    Ok((nz, stick))
}

/// Many configurations over one log (`coham_core::batch`): the arm's half of each sample once
/// per distinct arm, each configuration's cabin half over it, only the `columns` asked for
/// (edge units) into arrays of shape (configurations, samples). Returns the columns (and
/// `status_flags` if asked for) and each configuration's arm group (the index of the first
/// configuration with the same arm).
#[pyfunction]
fn cue_batch<'py>(
    py: Python<'py>,
    configs: Vec<Bound<'py, PyDict>>,
    dt_s: f64,
    nz_g: PyReadonlyArray1<'py, f64>,
    stick_pitch_lbf: PyReadonlyArray1<'py, f64>,
    columns: Vec<String>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray1<usize>>)> {
    let cues = configs
        .iter()
        .enumerate()
        .map(|(i, c)| {
            build(c, dt_s).map_err(|e| PyValueError::new_err(format!("configs[{i}]: {e}")))
        })
        .collect::<PyResult<Vec<Cue>>>()?;
    let (nz, stick) = log_inputs(&nz_g, &stick_pitch_lbf)?;
    let mut cols: Vec<(usize, &'static coham_core::Column)> = Vec::with_capacity(columns.len());
    let mut want_flags = false;
    for name in &columns {
        if name == columns::STATUS_COLUMN {
            want_flags = true;
            continue;
        }
        let (j, c) = COLUMNS
            .iter()
            .enumerate()
            .find(|(_, c)| c.name == name)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "columns: '{name}' is not an output column (expected one of {}, {})",
                    COLUMNS
                        .iter()
                        .map(|c| c.name)
                        .collect::<Vec<_>>()
                        .join(", "),
                    columns::STATUS_COLUMN
                ))
            })?;
        if let Some((i, cue)) = cues
            .iter()
            .enumerate()
            .find(|(_, q)| !c.produced_by(q.filter()))
        {
            return Err(PyValueError::new_err(format!(
                "columns: '{name}' is not produced by filter {} (configs[{i}])",
                cue.filter().name()
            )));
        }
        cols.push((j, c));
    }
    if cues.is_empty() {
        return Err(PyValueError::new_err(
            "configs: expected at least one configuration",
        ));
    }
    let (n, m) = (nz.len(), cues.len());
    let (data, fl, groups) = py.detach(|| {
        let mut groups = vec![0usize; m];
        batch::arm_groups(&cues, &mut groups);
        let mut data: Vec<Vec<f64>> = cols.iter().map(|_| vec![0.0; m * n]).collect();
        let mut fl = vec![0u32; if want_flags { m * n } else { 0 }];
        let inputs: Vec<CueInput> = nz
            .iter()
            .zip(stick)
            .map(|(&nz_g, &stick_pitch_lbf)| CueInput {
                nz_g,
                stick_pitch_lbf,
            })
            .collect();
        let mut trace = vec![batch::rest_sample(&cues[0]); n];
        let measures = batch::Measures::for_columns(cols.iter().map(|&(_, c)| c));
        batch::run(&cues, &groups, &inputs, &mut trace, measures, |i, k, o| {
            let v = o.values();
            for (d, &(j, c)) in data.iter_mut().zip(&cols) {
                d[i * n + k] = v[j] * c.scale;
            }
            if want_flags {
                fl[i * n + k] = o.flags;
            }
        });
        (data, fl, groups)
    });
    let d = PyDict::new(py);
    for (v, (_, c)) in data.into_iter().zip(&cols) {
        d.set_item(c.name, v.into_pyarray(py).reshape([m, n])?)?;
    }
    if want_flags {
        d.set_item(columns::STATUS_COLUMN, fl.into_pyarray(py).reshape([m, n])?)?;
    }
    Ok((d, groups.into_pyarray(py)))
}

/// Streaming cueing for step-by-step (real-time) use.
#[pyclass(module = "coham._core")]
struct Cueing {
    cue: Cue,
    state: CueState,
    time: coham_core::timecheck::TimeCheck,
    time_state: coham_core::timecheck::TimeCheckState,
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
        Ok(Cueing {
            time: coham_core::timecheck::TimeCheck::new(
                cue.dt_s(),
                coham_core::timecheck::DEFAULT_TOLERANCE,
            ),
            cue,
            state,
            time_state: Default::default(),
        })
    }

    /// One sample; returns the output columns of `cue_columns` as floats, and `status_flags`.
    /// With `t_s` the stamp is checked against `dt_s` (as the C ABI's `coham_cue_step_at`): a
    /// time fault is handled as a bad input and flagged `time_fault`.
    #[pyo3(signature = (nz_g, stick_pitch_lbf, t_s = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        nz_g: f64,
        stick_pitch_lbf: f64,
        t_s: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let input = CueInput {
            nz_g,
            stick_pitch_lbf,
        };
        let o = self.cue.step_stamped(
            &mut self.state,
            &self.time,
            &mut self.time_state,
            t_s,
            input,
        );
        let d = PyDict::new(py);
        for c in columns_of(self.cue.filter()) {
            d.set_item(c.name, (c.get)(&o) * c.scale)?;
        }
        d.set_item(columns::STATUS_COLUMN, o.flags)?;
        Ok(d)
    }

    /// Samples `nz_g`, `stick_pitch_lbf` (equal lengths) in one call, from the state the last
    /// call left: the columns of `cue_columns` for them (as arrays) and `status_flags`. A log
    /// cued block by block gives `cue_columns`' values bit for bit (a run of 10^7 samples can
    /// then be written chunk by chunk instead of held whole).
    fn block<'py>(
        &mut self,
        py: Python<'py>,
        nz_g: PyReadonlyArray1<'py, f64>,
        stick_pitch_lbf: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (nz, stick) = log_inputs(&nz_g, &stick_pitch_lbf)?;
        let cols = produced(&self.cue);
        self.time_state = Default::default(); // no stamps: not checked
        let (cue, st) = (&self.cue, &mut self.state);
        let (data, fl) = py.detach(|| run_block(cue, st, nz, stick, &cols));
        columns_dict(py, data, fl, &cols)
    }

    /// Re-trim on a constant input (and forget the time check's reference and fault).
    #[pyo3(signature = (nz_g = 1.0, stick_pitch_lbf = 0.0))]
    fn reset(&mut self, nz_g: f64, stick_pitch_lbf: f64) {
        self.state = CueState::trimmed(
            &self.cue,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        self.time_state = Default::default();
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

fn problem_to_dict<'py>(
    py: Python<'py>,
    pb: &qp::Problem,
    it: Option<&qp::Iterates>,
    out: &qp::Outcome,
) -> PyResult<Bound<'py, PyDict>> {
    let m = pb.knots;
    let d = PyDict::new(py);
    d.set_item("knots", m)?;
    d.set_item("h_s", pb.h_s)?;
    d.set_item("e0_deg", pb.e0_deg)?;
    d.set_item("v0_deg_s", pb.v0_deg_s)?;
    d.set_item("dtheta_deg", pb.dtheta_deg[..m].to_vec())?;
    d.set_item("omega_rad_s", pb.omega_rad_s[..m].to_vec())?;
    d.set_item("caz_deg", pb.caz_deg[..m].to_vec())?;
    d.set_item("u_pref_deg", pb.u_pref_deg[..m].to_vec())?;
    d.set_item("acc_max_deg_s2", pb.acc_max_deg_s2)?;
    d.set_item("rate_max_deg_s", pb.rate_max_deg_s)?;
    let w = &pb.weights;
    let wd = PyDict::new(py);
    for (k, v) in [
        ("rate", w.rate),
        ("peak", w.peak),
        ("acc", w.acc),
        ("deviation", w.deviation),
        ("terminal", w.terminal),
        ("tube_linear", w.tube_linear),
        ("tube_quadratic", w.tube_quadratic),
    ] {
        wd.set_item(k, v)?;
    }
    d.set_item("weights", wd)?;
    if let Some(it) = it {
        d.set_item(
            "rate_step_deg_s",
            (0..m).map(|j| it.rate_step_deg_s(j)).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "deviation_deg",
            (0..m).map(|j| it.deviation_deg(j)).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "rate_deg_s",
            (0..m).map(|j| it.rate_deg_s(j)).collect::<Vec<_>>(),
        )?;
    }
    d.set_item("converged", out.converged)?;
    d.set_item("iterations", out.iterations)?;
    d.set_item("primal_residual", out.primal_residual)?;
    d.set_item("dual_residual", out.dual_residual)?;
    Ok(d)
}

/// Cue a log with `predictive` and return every `every`-th horizon problem it solved, with the
/// core solver's plan and outcome (for cross-checking the solver against another one).
#[pyfunction]
#[pyo3(signature = (config, dt_s, nz_g, stick_pitch_lbf, every = 1))]
fn predictive_trace<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    dt_s: f64,
    nz_g: PyReadonlyArray1<'py, f64>,
    stick_pitch_lbf: PyReadonlyArray1<'py, f64>,
    every: usize,
) -> PyResult<Bound<'py, PyList>> {
    let cue = build(config, dt_s)?;
    if cue.filter() != FilterKind::Predictive {
        return Err(PyValueError::new_err(
            "predictive_trace: the config must run `predictive`",
        ));
    }
    let (nz, stick) = (nz_g.as_slice()?, stick_pitch_lbf.as_slice()?);
    let out = PyList::empty(py);
    if nz.is_empty() || nz.len() != stick.len() {
        return Ok(out);
    }
    let mut st = CueState::trimmed(
        &cue,
        CueInput {
            nz_g: nz[0],
            stick_pitch_lbf: stick[0],
        },
    );
    let mut count = 0usize;
    for (&nz_g, &stick_pitch_lbf) in nz.iter().zip(stick) {
        cue.step(
            &mut st,
            CueInput {
                nz_g,
                stick_pitch_lbf,
            },
        );
        if let AnyFilterState::Predictive(ps) = &st.filter {
            if ps.replanned {
                if count % every.max(1) == 0 {
                    out.append(problem_to_dict(
                        py,
                        &ps.problem,
                        Some(&ps.iterates),
                        &ps.outcome,
                    )?)?;
                }
                count += 1;
            }
        }
    }
    Ok(out)
}

fn f64s(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    d.get_item(key)?
        .ok_or_else(|| PyKeyError::new_err(format!("problem: missing `{key}`")))?
        .extract()
}

/// Solve one horizon problem (a dict as `predictive_trace` gives) with the core's solver.
#[pyfunction]
#[pyo3(signature = (problem, max_iterations = 40, tolerance = 1e-9))]
fn solve_horizon<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyDict>,
    max_iterations: u32,
    tolerance: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let m: usize = problem
        .get_item("knots")?
        .ok_or_else(|| PyKeyError::new_err("problem: missing `knots`"))?
        .extract()?;
    if !(1..=qp::MAX_KNOTS).contains(&m) {
        return Err(PyValueError::new_err(format!(
            "problem: knots must be 1..{}",
            qp::MAX_KNOTS
        )));
    }
    let arr = |key: &str| -> PyResult<[f64; qp::MAX_KNOTS]> {
        let v: Vec<f64> = problem
            .get_item(key)?
            .ok_or_else(|| PyKeyError::new_err(format!("problem: missing `{key}`")))?
            .extract()?;
        if v.len() != m {
            return Err(PyValueError::new_err(format!(
                "problem: `{key}` must have {m} values"
            )));
        }
        let mut a = [0.0; qp::MAX_KNOTS];
        a[..m].copy_from_slice(&v);
        Ok(a)
    };
    let w: Bound<'py, PyDict> = problem
        .get_item("weights")?
        .ok_or_else(|| PyKeyError::new_err("problem: missing `weights`"))?
        .cast_into()?;
    let pb = qp::Problem {
        knots: m,
        h_s: f64s(problem, "h_s")?,
        e0_deg: f64s(problem, "e0_deg")?,
        v0_deg_s: f64s(problem, "v0_deg_s")?,
        dtheta_deg: arr("dtheta_deg")?,
        omega_rad_s: arr("omega_rad_s")?,
        caz_deg: arr("caz_deg")?,
        u_pref_deg: arr("u_pref_deg")?,
        acc_max_deg_s2: f64s(problem, "acc_max_deg_s2")?,
        rate_max_deg_s: f64s(problem, "rate_max_deg_s")?,
        weights: qp::Weights {
            rate: f64s(&w, "rate")?,
            peak: f64s(&w, "peak")?,
            acc: f64s(&w, "acc")?,
            deviation: f64s(&w, "deviation")?,
            terminal: f64s(&w, "terminal")?,
            tube_linear: f64s(&w, "tube_linear")?,
            tube_quadratic: f64s(&w, "tube_quadratic")?,
        },
    };
    let mut it = qp::Iterates::ZERO;
    let mut ws = qp::Workspace::new();
    let set = qp::Settings {
        max_iterations,
        tolerance,
    };
    let out = qp::solve(&pb, &set, &mut it, &mut ws);
    problem_to_dict(py, &pb, Some(&it), &out)
}

#[pyfunction]
fn omega_for_g_rad_s(g_level_g: f64, radius_m: f64) -> f64 {
    kin::omega_for_g_rad_s(g_level_g, radius_m)
}

#[pyfunction]
fn theta_true_from_g_rad(g_level_g: f64) -> f64 {
    kin::theta_true_from_g_rad(g_level_g)
}

/// Six same-length input columns (`omega_x..z`, `f_x..z`), named in errors as the core's
/// head-motion columns are.
fn motion_inputs<'a>(cols: [&'a PyReadonlyArray1<'_, f64>; 6]) -> PyResult<[&'a [f64]; 6]> {
    let names: Vec<&str> = COLUMNS
        .iter()
        .map(|c| c.name)
        .filter(|n| n.starts_with("omega_head_") || n.starts_with("f_head_"))
        .collect();
    debug_assert_eq!(names.len(), 6, "the core declares six head-motion columns");
    let mut out: [&[f64]; 6] = [&[]; 6];
    for (i, c) in cols.iter().enumerate() {
        out[i] = c.as_slice()?;
        if out[i].len() != out[0].len() {
            return Err(PyValueError::new_err(format!(
                "{} has {} samples, {} has {}",
                names[i],
                out[i].len(),
                names[0],
                out[0].len()
            )));
        }
        if let Some(j) = out[i].iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{}: non-finite value at sample {j}",
                names[i]
            )));
        }
    }
    Ok(out)
}

/// Overrides from a dict of numbers onto named parameters; unknown keys are refused by name.
fn set_params(params: Option<&Bound<'_, PyDict>>, fields: &mut [(&str, &mut f64)]) -> PyResult<()> {
    let Some(d) = params else { return Ok(()) };
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        let Some((_, slot)) = fields.iter_mut().find(|(n, _)| *n == k) else {
            let known: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
            return Err(PyKeyError::new_err(format!(
                "unknown parameter `{k}`; known: {}",
                known.join(", ")
            )));
        };
        let x: f64 = v.extract()?;
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!(
                "parameter `{k}` must be finite"
            )));
        }
        **slot = x;
    }
    Ok(())
}

fn check_dt(dt_s: f64) -> PyResult<()> {
    if dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0 {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "dt_s must be in (0, 1] s, got {dt_s}"
        )))
    }
}

fn put3<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    stem: &str,
    unit: &str,
    v: [Vec<f64>; 3],
) -> PyResult<()> {
    for (axis, col) in ["x", "y", "z"].iter().zip(v) {
        d.set_item(format!("{stem}_{axis}_{unit}"), col.into_pyarray(py))?;
    }
    Ok(())
}

/// A filtered signal and the filter's final delays.
type Filtered<'py> = (Bound<'py, PyArray1<f64>>, Vec<[f64; 2]>);

/// `scipy.signal.sosfilt(sos, x, zi=zi)` for a cascade of biquads (rows `[b0, b1, b2, a0, a1,
/// a2]`, `a0 = 1`), transposed direct form II as scipy runs it: the analysis filters of the run
/// summaries use it so that a command does not import `scipy.signal` (1.3 s) for one filter.
/// Returns `(y, zf)`, `zf` flattened row by row (two delays per section).
#[pyfunction]
fn sosfilt<'py>(
    py: Python<'py>,
    sos: Vec<[f64; 6]>,
    x: PyReadonlyArray1<'py, f64>,
    zi: Vec<[f64; 2]>,
) -> PyResult<Filtered<'py>> {
    if zi.len() != sos.len() {
        return Err(PyValueError::new_err(format!(
            "sosfilt: zi has {} sections, sos has {}",
            zi.len(),
            sos.len()
        )));
    }
    if let Some(i) = sos.iter().position(|r| r[3] != 1.0) {
        return Err(PyValueError::new_err(format!(
            "sosfilt: section {i}: expected a0 = 1"
        )));
    }
    let x = x.as_slice()?;
    let mut z = zi;
    let y = py.detach(|| {
        x.iter()
            .map(|&v| {
                let mut u = v;
                for (r, zz) in sos.iter().zip(z.iter_mut()) {
                    let y = r[0] * u + zz[0];
                    zz[0] = r[1] * u - r[4] * y + zz[1];
                    zz[1] = r[2] * u - r[5] * y;
                    u = y;
                }
                u
            })
            .collect::<Vec<f64>>()
    });
    Ok((y.into_pyarray(py), z))
}

/// `scipy.signal.filtfilt([1 - a], [1, -a], x, padtype="constant")` along each row of the
/// C-ordered `rows x n` samples `x` (flattened): a first-order low-pass run forward, then
/// backward, each started settled (`lfilter_zi`) on a constant extension of 6 samples at both
/// ends (scipy's default `padlen` for this filter), the extension then cut off.
#[pyfunction]
fn filtfilt_first_order<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    rows: usize,
    a: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let x = x.as_slice()?;
    if rows == 0 || x.len() % rows != 0 {
        return Err(PyValueError::new_err(format!(
            "filtfilt_first_order: {} samples do not make {rows} rows",
            x.len()
        )));
    }
    const PAD: usize = 6;
    let n = x.len() / rows;
    let b0 = 1.0 - a;
    let out = py.detach(|| {
        let mut out = Vec::with_capacity(x.len());
        let mut ext = vec![0.0; n + 2 * PAD];
        for row in x.chunks(n) {
            if n == 0 {
                continue;
            }
            ext[..PAD].fill(row[0]);
            ext[PAD..PAD + n].copy_from_slice(row);
            ext[PAD + n..].fill(row[n - 1]);
            // y = b0 x + z, z' = a y (transposed direct form II); settled: z = a x0.
            let mut z = a * ext[0];
            for v in ext.iter_mut() {
                let y = b0 * *v + z;
                z = a * y;
                *v = y;
            }
            let mut z = a * ext[ext.len() - 1];
            for v in ext.iter_mut().rev() {
                let y = b0 * *v + z;
                z = a * y;
                *v = y;
            }
            out.extend_from_slice(&ext[PAD..PAD + n]);
        }
        out
    });
    Ok(out.into_pyarray(py))
}

/// The linear canal of Telban & Cardullo (`perception::LinearCanal`) over an array of angular
/// velocity [rad/s] about one head axis; `adapted`: settled on the first sample.
#[pyfunction]
#[pyo3(signature = (omega_rad_s, dt_s, tau_long_s, tau_short_s = per::CANAL_TAU_SHORT_S, tau_adapt_s = per::CANAL_TAU_ADAPT_S, adapted = true))]
fn linear_canal<'py>(
    py: Python<'py>,
    omega_rad_s: PyReadonlyArray1<'py, f64>,
    dt_s: f64,
    tau_long_s: f64,
    tau_short_s: f64,
    tau_adapt_s: f64,
    adapted: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    check_dt(dt_s)?;
    for (name, tau) in [
        ("tau_long_s", tau_long_s),
        ("tau_short_s", tau_short_s),
        ("tau_adapt_s", tau_adapt_s),
    ] {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(PyValueError::new_err(format!(
                "{name}: expected a finite time constant > 0 s, got {tau}"
            )));
        }
    }
    let x = omega_rad_s.as_slice()?;
    let canal = per::LinearCanal::new(tau_long_s, tau_short_s, tau_adapt_s, dt_s);
    let y = py.detach(|| {
        let mut st = match (adapted, x.first()) {
            (true, Some(&x0)) => canal.adapted(x0),
            _ => per::LinearCanalState::default(),
        };
        x.iter()
            .map(|&v| canal.step(&mut st, v))
            .collect::<Vec<f64>>()
    });
    Ok(y.into_pyarray(py))
}

/// The cabin's and the head's motion for a cabin path (angle, rate, acceleration [rad, rad/s,
/// rad/s^2]) on an arm turning at `omega_rad_s` (`omega_dot_rad_s2`), computed by the core's own
/// functions (those of every cueing sample): Holly's `alpha_*_rad_s2`, `coriolis_rad_s2`, the
/// head-frame `omega_head_*_rad_s` and `f_head_*_m_s2`, Holly's cross-coupled (Coriolis) terms
/// alone in head axes `cross_coupled_head_*_rad_s2`, and the true vertical in head axes `up_*`.
#[pyfunction]
#[pyo3(signature = (theta_rad, theta_dot_rad_s, theta_ddot_rad_s2, omega_rad_s, omega_dot_rad_s2, radius_m, head_offset_m = 0.0, tilt_axis = "pitch"))]
#[allow(clippy::too_many_arguments)]
fn cabin_motion<'py>(
    py: Python<'py>,
    theta_rad: PyReadonlyArray1<'py, f64>,
    theta_dot_rad_s: PyReadonlyArray1<'py, f64>,
    theta_ddot_rad_s2: PyReadonlyArray1<'py, f64>,
    omega_rad_s: PyReadonlyArray1<'py, f64>,
    omega_dot_rad_s2: PyReadonlyArray1<'py, f64>,
    radius_m: f64,
    head_offset_m: f64,
    tilt_axis: &str,
) -> PyResult<Bound<'py, PyDict>> {
    use coham_core::{head, holly, TiltAxis};
    let axis = match tilt_axis {
        "pitch" => TiltAxis::Pitch,
        "roll" => TiltAxis::Roll,
        other => {
            return Err(PyValueError::new_err(format!(
                "platform.tilt_axis: expected pitch or roll, got {other:?}"
            )))
        }
    };
    let names = [
        "theta_rad",
        "theta_dot_rad_s",
        "theta_ddot_rad_s2",
        "omega_rad_s",
        "omega_dot_rad_s2",
    ];
    let cols = [
        theta_rad.as_slice()?,
        theta_dot_rad_s.as_slice()?,
        theta_ddot_rad_s2.as_slice()?,
        omega_rad_s.as_slice()?,
        omega_dot_rad_s2.as_slice()?,
    ];
    let n = cols[0].len();
    for (name, c) in names.iter().zip(cols) {
        if c.len() != n {
            return Err(PyValueError::new_err(format!(
                "{name} has {} samples, theta_rad has {n}",
                c.len()
            )));
        }
    }
    const KEYS: [&str; 16] = [
        "alpha_x_rad_s2",
        "alpha_y_rad_s2",
        "alpha_z_rad_s2",
        "coriolis_rad_s2",
        "omega_head_x_rad_s",
        "omega_head_y_rad_s",
        "omega_head_z_rad_s",
        "f_head_x_m_s2",
        "f_head_y_m_s2",
        "f_head_z_m_s2",
        "cross_coupled_head_x_rad_s2",
        "cross_coupled_head_y_rad_s2",
        "cross_coupled_head_z_rad_s2",
        "up_x",
        "up_y",
        "up_z",
    ];
    let out = py.detach(|| {
        let mut out: Vec<Vec<f64>> = (0..16).map(|_| Vec::with_capacity(n)).collect();
        for i in 0..n {
            let [th, thd, thdd, om, omd] = cols.map(|c| c[i]);
            let alpha = holly::head_angular_acc_rad_s2(th, thd, thdd, om, omd);
            let hm = head::head_motion(axis, radius_m, head_offset_m, th, thd, thdd, om, omd);
            let cc =
                head::holly_to_head(axis, holly::head_angular_acc_rad_s2(th, thd, 0.0, om, 0.0));
            let up = head::up_in_head(axis, th);
            let row = [
                alpha[0],
                alpha[1],
                alpha[2],
                holly::cross_coupling_rad_s2(om, thd),
                hm.omega_rad_s[0],
                hm.omega_rad_s[1],
                hm.omega_rad_s[2],
                hm.f_m_s2[0],
                hm.f_m_s2[1],
                hm.f_m_s2[2],
                cc[0],
                cc[1],
                cc[2],
                up[0],
                up[1],
                up[2],
            ];
            for (col, v) in out.iter_mut().zip(row) {
                col.push(v);
            }
        }
        out
    });
    let d = PyDict::new(py);
    for (key, col) in KEYS.iter().zip(out) {
        d.set_item(*key, col.into_pyarray(py))?;
    }
    Ok(d)
}

/// The observer model of spatial orientation over whole arrays, settled on the first sample.
#[pyfunction]
#[pyo3(signature = (dt_s, wx, wy, wz, fx, fy, fz, params = None))]
#[allow(clippy::too_many_arguments)]
fn observer_block<'py>(
    py: Python<'py>,
    dt_s: f64,
    wx: PyReadonlyArray1<'py, f64>,
    wy: PyReadonlyArray1<'py, f64>,
    wz: PyReadonlyArray1<'py, f64>,
    fx: PyReadonlyArray1<'py, f64>,
    fy: PyReadonlyArray1<'py, f64>,
    fz: PyReadonlyArray1<'py, f64>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    check_dt(dt_s)?;
    let [wx, wy, wz, fx, fy, fz] = motion_inputs([&wx, &wy, &wz, &fx, &fy, &fz])?;
    let mut p = per::ObserverParams::default();
    set_params(
        params,
        &mut [
            ("tau_canal_s", &mut p.tau_canal_s),
            ("tau_adapt_s", &mut p.tau_adapt_s),
            ("k_omega", &mut p.k_omega),
            ("k_f", &mut p.k_f),
            ("k_omega_f", &mut p.k_omega_f),
            ("k_a", &mut p.k_a),
            ("gravity_m_s2", &mut p.gravity_m_s2),
        ],
    )?;
    if !(p.tau_canal_s > 0.0
        && p.tau_adapt_s > 0.0
        && p.k_omega >= 0.0
        && p.k_a < 1.0
        && p.gravity_m_s2 > 0.0)
    {
        return Err(PyValueError::new_err(
            "observer parameters: tau_canal_s, tau_adapt_s, gravity_m_s2 > 0, k_omega >= 0, k_a < 1",
        ));
    }
    let n = wx.len();
    let obs = per::Observer::new(p, dt_s);
    let (w, up, acc) = py.detach(|| {
        let mk = || {
            [
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Vec::with_capacity(n),
            ]
        };
        let (mut w, mut up, mut acc) = (mk(), mk(), mk());
        if n > 0 {
            let mut st = obs.settled([wx[0], wy[0], wz[0]], [fx[0], fy[0], fz[0]]);
            for i in 0..n {
                let q = obs.step(&mut st, [wx[i], wy[i], wz[i]], [fx[i], fy[i], fz[i]]);
                for k in 0..3 {
                    w[k].push(q.omega_rad_s[k]);
                    up[k].push(q.up_m_s2[k]);
                    acc[k].push(q.acc_m_s2[k]);
                }
            }
        }
        (w, up, acc)
    });
    let d = PyDict::new(py);
    put3(py, &d, "omega_hat", "rad_s", w)?;
    put3(py, &d, "up_hat", "m_s2", up)?;
    put3(py, &d, "acc_hat", "m_s2", acc)?;
    Ok(d)
}

/// The 6-DoF SVC (IN1) sickness model over whole arrays, settled on the first sample (`up0`:
/// the true "up" in head axes there; the direction of `f` if not given).
#[pyfunction]
#[pyo3(signature = (dt_s, wx, wy, wz, fx, fy, fz, params = None, up0 = None))]
#[allow(clippy::too_many_arguments)]
fn svc_block<'py>(
    py: Python<'py>,
    dt_s: f64,
    wx: PyReadonlyArray1<'py, f64>,
    wy: PyReadonlyArray1<'py, f64>,
    wz: PyReadonlyArray1<'py, f64>,
    fx: PyReadonlyArray1<'py, f64>,
    fy: PyReadonlyArray1<'py, f64>,
    fz: PyReadonlyArray1<'py, f64>,
    params: Option<&Bound<'py, PyDict>>,
    up0: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyDict>> {
    check_dt(dt_s)?;
    let [wx, wy, wz, fx, fy, fz] = motion_inputs([&wx, &wy, &wz, &fx, &fy, &fz])?;
    let mut p = per::SvcParams::default();
    set_params(
        params,
        &mut [
            ("k_a", &mut p.k_a),
            ("k_w", &mut p.k_w),
            ("k_wc", &mut p.k_wc),
            ("k_vc", &mut p.k_vc),
            ("k_ac", &mut p.k_ac),
            ("tau_d_s", &mut p.tau_d_s),
            ("tau_a_s", &mut p.tau_a_s),
            ("tau_s", &mut p.tau_s),
            ("p_pct", &mut p.p_pct),
            ("tau_i_s", &mut p.tau_i_s),
            ("b_m_s2", &mut p.b_m_s2),
            ("gravity_m_s2", &mut p.gravity_m_s2),
        ],
    )?;
    if !(p.tau_d_s > 0.0
        && p.tau_a_s > 0.0
        && p.tau_s > 0.0
        && p.tau_i_s > 0.0
        && p.b_m_s2 > 0.0
        && p.k_vc > 0.0
        && p.gravity_m_s2 > 0.0)
    {
        return Err(PyValueError::new_err(
            "svc parameters: the time constants, b_m_s2, k_vc and gravity_m_s2 must be > 0",
        ));
    }
    let n = wx.len();
    let svc = per::Svc::new(p, dt_s);
    let (conflict, msi, hv) = py.detach(|| {
        let mut conflict = Vec::with_capacity(n);
        let mut msi = Vec::with_capacity(n);
        let mut hv = [
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        ];
        if n > 0 {
            let mut st = svc.settled([wx[0], wy[0], wz[0]], [fx[0], fy[0], fz[0]], up0);
            for i in 0..n {
                let o = svc.step(&mut st, [wx[i], wy[i], wz[i]], [fx[i], fy[i], fz[i]]);
                conflict.push(o.conflict_m_s2);
                msi.push(o.msi_pct);
                for (col, v) in hv.iter_mut().zip(o.hv_s) {
                    col.push(v);
                }
            }
        }
        (conflict, msi, hv)
    });
    let d = PyDict::new(py);
    d.set_item("conflict_m_s2", conflict.into_pyarray(py))?;
    d.set_item("msi_pct", msi.into_pyarray(py))?;
    put3(py, &d, "hv_s", "m_s2", hv)?;
    Ok(d)
}

/// CSV rows of numeric columns (equal lengths): floats exactly as `%.10g` prints them (NaN
/// empty, as pandas' `to_csv(float_format="%.10g")`), integers as integers; comma-separated,
/// one row per line, formatted on up to `threads` threads without the GIL.
#[pyfunction]
#[pyo3(signature = (columns, threads = 2))]
fn format_csv<'py>(
    py: Python<'py>,
    columns: &Bound<'py, PyList>,
    threads: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    enum Owned<'py> {
        F(PyReadonlyArray1<'py, f64>),
        U(PyReadonlyArray1<'py, u32>),
        I(PyReadonlyArray1<'py, i64>),
    }
    let mut owned = Vec::with_capacity(columns.len());
    for (k, c) in columns.iter().enumerate() {
        owned.push(if let Ok(a) = c.extract::<PyReadonlyArray1<f64>>() {
            Owned::F(a)
        } else if let Ok(a) = c.extract::<PyReadonlyArray1<u32>>() {
            Owned::U(a)
        } else if let Ok(a) = c.extract::<PyReadonlyArray1<i64>>() {
            Owned::I(a)
        } else {
            return Err(PyTypeError::new_err(format!(
                "format_csv: column {k}: expected a 1-D float64, uint32 or int64 array"
            )));
        });
    }
    let cols: Vec<csv::Col<'_>> = owned
        .iter()
        .map(|o| {
            Ok(match o {
                Owned::F(a) => csv::Col::F64(a.as_slice()?),
                Owned::U(a) => csv::Col::U32(a.as_slice()?),
                Owned::I(a) => csv::Col::I64(a.as_slice()?),
            })
        })
        .collect::<PyResult<_>>()?;
    if let Some(n) = cols.first().map(csv::Col::len) {
        if let Some(k) = cols.iter().position(|c| c.len() != n) {
            return Err(PyValueError::new_err(format!(
                "format_csv: column {k} has {} rows, column 0 has {n}",
                cols[k].len()
            )));
        }
    }
    let bytes = py.detach(|| csv::all_rows(&cols, threads));
    Ok(PyBytes::new(py, &bytes))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(format_csv, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(filters, m)?)?;
    m.add_function(wrap_pyfunction!(filter_name, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    m.add_function(wrap_pyfunction!(config_schema, m)?)?;
    m.add_function(wrap_pyfunction!(conditioning_info, m)?)?;
    m.add_function(wrap_pyfunction!(config_ranges, m)?)?;
    m.add_function(wrap_pyfunction!(output_columns, m)?)?;
    m.add_function(wrap_pyfunction!(column_table, m)?)?;
    m.add_function(wrap_pyfunction!(cue_columns, m)?)?;
    m.add_function(wrap_pyfunction!(cue_batch, m)?)?;
    m.add_function(wrap_pyfunction!(predictive_trace, m)?)?;
    m.add_function(wrap_pyfunction!(solve_horizon, m)?)?;
    m.add_function(wrap_pyfunction!(omega_for_g_rad_s, m)?)?;
    m.add_function(wrap_pyfunction!(theta_true_from_g_rad, m)?)?;
    m.add_function(wrap_pyfunction!(observer_block, m)?)?;
    m.add_function(wrap_pyfunction!(linear_canal, m)?)?;
    m.add_function(wrap_pyfunction!(sosfilt, m)?)?;
    m.add_function(wrap_pyfunction!(filtfilt_first_order, m)?)?;
    m.add_function(wrap_pyfunction!(cabin_motion, m)?)?;
    m.add("CANAL_TAU_LONG_S", per::CANAL_TAU_LONG_S.to_vec())?;
    m.add("CANAL_TAU_SHORT_S", per::CANAL_TAU_SHORT_S)?;
    m.add("CANAL_TAU_ADAPT_S", per::CANAL_TAU_ADAPT_S)?;
    m.add("CANAL_THRESHOLD_DEG_S", per::CANAL_THRESHOLD_DEG_S.to_vec())?;
    m.add_function(wrap_pyfunction!(svc_block, m)?)?;
    m.add_class::<Cueing>()?;
    m.add(
        "OUTPUT_COLUMNS",
        COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>(),
    )?;
    m.add("FLAG_NAMES", flags::NAMES.to_vec())?;
    m.add(
        "FLAGS",
        flags::ALL
            .iter()
            .map(|(mask, name)| (mask.trailing_zeros(), *name))
            .collect::<Vec<_>>(),
    )?;
    m.add("TIME_FAULT", flags::TIME_FAULT)?;
    m.add("TIME_FAULT_NAME", flags::TIME_FAULT_NAME)?;
    m.add("PLATFORMS", PlatformConfig::PRESETS.to_vec())?;
    m.add("FILTERS", FilterKind::NAMES.to_vec())?;
    m.add("FILTERS_ACCEPTED", FilterKind::accepted().to_string())?;
    m.add("G0_M_S2", kin::G0_M_S2)?;
    m.add("DT_MIN_S", coham_core::cue::DT_MIN_S)?;
    m.add("DT_MAX_S", coham_core::cue::DT_MAX_S)?;
    Ok(())
}
