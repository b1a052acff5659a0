//! `rail._rail`: the native part of the Python package `rail`, a thin layer
//! over rail-core's jobs (`rail_core::jobs`, the same functions the CLI
//! calls; the CLI is never run). Each method converts its arguments to the
//! job's request, calls the job, and returns its result as a dict through
//! the one generic mapping of the result type (`rail_core::export::to_arrays`,
//! the `--npz`/`--mat` arrays): the keys are those of `--json`, a nested
//! struct a nested dict (`d["tracks"]["eigenvalue"]` is the array
//! `tracks__eigenvalue`), numbers as numpy arrays or floats, SI units.
//! Long computations run with the GIL released (`Python::detach`), so
//! Python threads (concurrent.futures, Dask's threaded scheduler) run them
//! in parallel.

use num_complex::Complex64;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};
use rail_core::assemble::Assembler;
use rail_core::export::{Arrays, Data, SEPARATOR};
use rail_core::jobs::{self, JobError};
use rail_core::model::{Model as IrModel, ModelError as IrError};
use rail_core::track::TrackSpectrum;
use std::sync::Arc;

mod contact;
mod simulation;

/// A number in SI units or a string (a quantity with a unit such as
/// `"1435mm"`, a slope `"1:40"`, or a parameter name, by what reads it).
#[derive(Clone, Debug, FromPyObject)]
enum Spec {
    /// A number, SI.
    Si(f64),
    /// A string, read by the option's parser.
    Text(String),
}

pyo3::create_exception!(
    rail,
    ModelError,
    PyValueError,
    "An error in a model file or a parameter. Attributes: `file`, `line`, `column` (1-based; None when the \
     error is not tied to a place in a file, e.g. an unknown parameter name) and `message` (without the place)."
);
pyo3::create_exception!(
    rail,
    RailError,
    PyRuntimeError,
    "An analysis that cannot be done (unstable system, singular matrix, bad grid, unknown output); the message \
     says what was expected."
);

/// Speeds of the default stability grid: 20 to 400 km/h by 5 km/h, as
/// `rail stability --speeds 20:400:5km/h`, in m/s.
fn default_speeds() -> Vec<f64> {
    (0..=76).map(|i| (20.0 + 5.0 * i as f64) / 3.6).collect()
}

/// A failure computed without the GIL, turned into a Python exception
/// once it is held again.
enum Fail {
    /// An error with a place in a model file (or a bad parameter).
    Model(IrError),
    /// Anything else.
    Rail(String),
}

impl From<IrError> for Fail {
    fn from(e: IrError) -> Fail {
        Fail::Model(e)
    }
}

impl From<JobError> for Fail {
    fn from(e: JobError) -> Fail {
        match e {
            JobError::Model(m) => Fail::Model(m),
            other => Fail::Rail(other.to_string()),
        }
    }
}

impl From<String> for Fail {
    fn from(e: String) -> Fail {
        Fail::Rail(e)
    }
}

impl From<Fail> for PyErr {
    fn from(f: Fail) -> PyErr {
        match f {
            Fail::Rail(m) => RailError::new_err(m),
            Fail::Model(e) => Python::attach(|py| {
                let err = ModelError::new_err(e.to_string());
                let v = err.value(py);
                let loc = e.location();
                let set = || -> PyResult<()> {
                    v.setattr("file", loc.map(|l| l.file.clone()))?;
                    v.setattr("line", loc.map(|l| l.line))?;
                    v.setattr("column", loc.map(|l| l.column))?;
                    v.setattr("message", e.message())
                };
                match set() {
                    Ok(()) => err,
                    Err(other) => other,
                }
            }),
        }
    }
}

type Res<T> = Result<T, Fail>;

/// A numpy array of `dtype` from little-endian bytes, reshaped.
fn ndarray<'py>(py: Python<'py>, bytes: &[u8], dtype: &str, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let np = py.import("numpy")?;
    let flat = np.call_method1("frombuffer", (PyBytes::new(py, bytes), dtype))?;
    flat.call_method1("reshape", (PyTuple::new(py, shape)?,))?.call_method0("copy")
}

/// One array as a Python value: real and complex arrays as numpy arrays,
/// scalars as float/complex/str, a list of names as a list of str.
fn value<'py>(py: Python<'py>, data: &Data, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(match (data, shape.len()) {
        (Data::Real(x), 0) => x[0].into_pyobject(py)?.into_any(),
        (Data::Complex(z), 0) => z[0].into_pyobject(py)?.into_any(),
        (Data::Text(s), 0) => s[0].clone().into_pyobject(py)?.into_any(),
        (Data::Text(s), 1) => PyList::new(py, s)?.into_any(),
        (Data::Text(s), _) => {
            let np = py.import("numpy")?;
            np.call_method1("array", (PyList::new(py, s)?,))?.call_method1("reshape", (PyTuple::new(py, shape)?,))?
        }
        (Data::Real(x), _) => {
            let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
            ndarray(py, &bytes, "<f8", shape)?
        }
        (Data::Complex(z), _) => {
            let bytes: Vec<u8> = z.iter().flat_map(|c| [c.re.to_le_bytes(), c.im.to_le_bytes()]).flatten().collect();
            ndarray(py, &bytes, "<c16", shape)?
        }
    })
}

/// A set of arrays as a dict, nested where a name holds the separator
/// (`tracks__eigenvalue` is `d["tracks"]["eigenvalue"]`).
fn arrays_dict<'py>(py: Python<'py>, arrays: &Arrays) -> PyResult<Bound<'py, PyDict>> {
    let top = PyDict::new(py);
    for a in &arrays.arrays {
        let mut parts: Vec<&str> = a.name.split(SEPARATOR).collect();
        let leaf = parts.pop().unwrap_or_default();
        let mut d = top.clone();
        for part in parts {
            let next = match d.get_item(part)? {
                Some(x) => x.cast_into::<PyDict>()?,
                None => {
                    let n = PyDict::new(py);
                    d.set_item(part, &n)?;
                    n
                }
            };
            d = next;
        }
        d.set_item(leaf, value(py, &a.data, &a.shape)?)?;
    }
    Ok(top)
}

/// A job's result as a dict (its `--npz` arrays, nested).
fn to_dict<'py, T: serde::Serialize>(py: Python<'py>, result: &T) -> PyResult<Bound<'py, PyDict>> {
    let arrays = rail_core::export::to_arrays(result).map_err(|e| RailError::new_err(e.to_string()))?;
    arrays_dict(py, &arrays)
}

/// A response request from the keyword arguments.
#[allow(clippy::too_many_arguments)]
fn response_request(
    psd: &str,
    output: Option<&str>,
    f_min: f64,
    f_max: f64,
    points: usize,
    spacing: &str,
    refine: f64,
    formula: &str,
    method: &str,
    input: &str,
) -> jobs::response::Request {
    jobs::response::Request {
        psd: Some(psd.to_string()),
        input: input.to_string(),
        output: output.map(str::to_string),
        formula: formula.to_string(),
        f_min_hz: f_min,
        f_max_hz: f_max,
        points,
        spacing: spacing.to_string(),
        refine,
        method: method.to_string(),
        // The per-channel spectra and further outputs of `rail response`
        // are not exposed in Python yet: the alignment (or gauge) alone.
        ..jobs::response::Request::default()
    }
}

/// A vehicle model: a TOML model file compiled once, with parameter
/// overrides. Immutable: `with_params` returns a new model that shares the
/// compiled matrices. Picklable (the file text and overrides are sent), so
/// process pools and Dask's distributed workers can receive it.
#[pyclass(module = "rail._rail", frozen)]
struct Model {
    asm: Arc<Assembler>,
    overrides: Vec<(String, f64)>,
    params: Vec<f64>,
}

impl Model {
    fn from_ir(model: IrModel, overrides: Vec<(String, f64)>) -> Res<Model> {
        let asm = Arc::new(Assembler::new(model)?);
        let params = asm.parameters(&overrides)?;
        Ok(Model { asm, overrides, params })
    }

    fn ir(&self) -> &IrModel {
        &self.asm.model
    }

    /// The model with every wheelset on profiles on the creep law `creep`
    /// (`rail hunting --creep`; `IrModel::set_creep_law`), or itself.
    fn with_creep(&self, creep: Option<&str>) -> Res<Arc<Assembler>> {
        match creep {
            None => Ok(self.asm.clone()),
            Some(c) => {
                let mut ir = self.ir().clone();
                ir.set_creep_law(c).map_err(|m| Fail::Rail(format!("creep='{c}': {m}")))?;
                Ok(Arc::new(Assembler::new(ir)?))
            }
        }
    }
}

#[pymethods]
impl Model {
    /// Loads a model file (a path) or a built-in model by name
    /// (`emu17_paper`, `emu17`). Raises `rail.ModelError` with the file,
    /// line and column of the first problem.
    #[staticmethod]
    fn load(path_or_builtin: &str) -> PyResult<Model> {
        Ok(Model::from_ir(rail_core::models::load(path_or_builtin).map_err(Fail::from)?, vec![])?)
    }

    /// A model from the text of a TOML model file; `file` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_toml(text: &str, file: &str) -> PyResult<Model> {
        Ok(Model::from_ir(IrModel::from_str(text, file).map_err(Fail::from)?, vec![])?)
    }

    /// Names of the built-in models.
    #[staticmethod]
    fn builtin() -> Vec<&'static str> {
        rail_core::models::BUILTIN.iter().map(|b| b.0).collect()
    }

    /// Pickle support: rebuilt from the file text, its name and the overrides.
    #[staticmethod]
    fn _restore(text: &str, file: &str, overrides: Vec<(String, f64)>) -> PyResult<Model> {
        Ok(Model::from_ir(IrModel::from_str(text, file).map_err(Fail::from)?, overrides)?)
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let restore = py.get_type::<Model>().getattr("_restore")?;
        let m = self.ir();
        let args = (m.source_text().to_string(), m.file.clone(), self.overrides.clone()).into_pyobject(py)?;
        Ok((restore, args))
    }

    fn __repr__(&self) -> String {
        let o: Vec<String> = self.overrides.iter().map(|(k, v)| format!("{k}={v}")).collect();
        format!(
            "rail.Model('{}', {} DOFs{})",
            self.ir().name,
            self.ir().ndof(),
            if o.is_empty() { String::new() } else { format!(", {}", o.join(", ")) }
        )
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.ir().name.clone()
    }

    /// The file the model was read from (or `<built-in NAME.toml>`).
    #[getter]
    fn file(&self) -> String {
        self.ir().file.clone()
    }

    /// The model's description, if it has one.
    #[getter]
    fn description(&self) -> Option<String> {
        self.ir().description.clone()
    }

    /// DOF names `body.dof` in matrix order.
    #[getter]
    fn dofs(&self) -> Vec<String> {
        self.ir().dof_names()
    }

    /// Track input names `body.u` in the column order of B.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.ir().inputs.iter().map(|i| i.name.clone()).collect()
    }

    /// Output specs accepted by `frf`, `response`, `statespace`: every DOF
    /// (`c.y`); a point of a body is `BODY.AXIS@X,Y,Z` [m] and
    /// `vel(...)`/`acc(...)` of either (state space only).
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.ir().dof_names()
    }

    /// Every parameter in file order: name -> dict(value [SI], unit (of
    /// the SI value), unit_as_written (the file's `unit`), description,
    /// source, expression as written, overridden: bool).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (p, v) in self.ir().parameters.iter().zip(&self.params) {
            let e = PyDict::new(py);
            e.set_item("value", v)?;
            e.set_item("unit", p.si_unit())?;
            e.set_item("unit_as_written", &p.unit)?;
            e.set_item("description", &p.description)?;
            e.set_item("source", &p.source)?;
            e.set_item("expression", &p.text)?;
            e.set_item("overridden", self.overrides.iter().any(|(n, _)| *n == p.name))?;
            d.set_item(&p.name, e)?;
        }
        Ok(d)
    }

    /// The overrides of this model, name -> value.
    #[getter]
    fn overrides(&self) -> Vec<(String, f64)> {
        self.overrides.clone()
    }

    /// A new model with parameters overridden, `with_params(k_px=1e6,
    /// lambda_e=0.2)` in SI units, or with a unit as a string,
    /// `with_params(k_px="500 kN/m")` (parsed as `--set` parses it, checked
    /// against the parameter's dimension); derived parameters follow. Unknown names
    /// raise `rail.ModelError` with a "did you mean" hint.
    #[pyo3(signature = (**params))]
    fn with_params(&self, params: Option<&Bound<'_, PyDict>>) -> PyResult<Model> {
        let mut overrides = self.overrides.clone();
        if let Some(p) = params {
            for (k, v) in p.iter() {
                let name: String = k.extract()?;
                // A string takes a unit ("500 kN/m"), parsed as `--set` parses it.
                let value: f64 = match v.extract::<String>() {
                    Ok(text) => self.ir().parse_override(&name, &text).map_err(Fail::from)?,
                    Err(_) => v.extract().map_err(|_| {
                        RailError::new_err(format!(
                            "{name}: expected a number in SI units or a string with a unit ('500 kN/m'), got {}",
                            v.repr().map(|r| r.to_string()).unwrap_or_default()
                        ))
                    })?,
                };
                overrides.retain(|(n, _)| *n != name);
                overrides.push((name, value));
            }
        }
        let params = self.asm.parameters(&overrides).map_err(Fail::from)?;
        Ok(Model { asm: self.asm.clone(), overrides, params })
    }

    /// The system matrices at `speed` [m/s], as `rail matrices --json`:
    /// `M`, `K_suspension`, `C_suspension`, `K_contact`, `C_contact`, `K`,
    /// `C`, `B`, `B_rate`, `dofs`, `inputs`, `speed_m_s`, `model`, ...
    fn matrices<'py>(&self, py: Python<'py>, speed: f64) -> PyResult<Bound<'py, PyDict>> {
        let r = jobs::matrices::run(&self.asm, &self.params, speed).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// Natural modes of (M, K_suspension), as `rail modes --json`: `modes`
    /// (a dict of per-mode arrays: `frequency_hz`, `omega2_rad2_s2`, `rigid`,
    /// `label`, `shape` (n_modes x n_dofs, mass-normalized), ...), `dofs`, ...
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = py.detach(|| jobs::modes::run(&self.asm, &self.params)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// Damped modes at `speed` [m/s], as `rail damped --json`: `modes` (per
    /// mode with Im >= 0, least damped first: `eigenvalue`, `frequency_hz`,
    /// `damping_ratio`, `neutral`, `label`, `shape` (n_modes x n_dofs, complex)).
    fn damped<'py>(&self, py: Python<'py>, speed: f64) -> PyResult<Bound<'py, PyDict>> {
        let r = py.detach(|| jobs::damped::run(&self.asm, &self.params, speed)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// Root locus over `speeds` [m/s] (default 20-400 km/h by 5 km/h) and
    /// the critical speed, bisected to `tolerance` [m/s] (default 0.001
    /// km/h), as `rail stability --json`: `speeds_m_s`, `critical_speed_m_s`
    /// (NaN when there is none), `hunting_mode`, `intervals`, `tracks`
    /// (`eigenvalue`: n_v x 2n complex, the branches followed from speed to
    /// speed; `label`), `least_damped`, `shapes_at` (the modes with shapes
    /// at `shapes_at` [m/s]), ...
    #[pyo3(signature = (speeds = None, tolerance = None, shapes_at = None))]
    fn stability<'py>(
        &self,
        py: Python<'py>,
        speeds: Option<Vec<f64>>,
        tolerance: Option<f64>,
        shapes_at: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let req = jobs::stability::Request {
            speeds_m_s: speeds.unwrap_or_else(default_speeds),
            tolerance_m_s: tolerance.unwrap_or(rail_core::stability::DEFAULT_SPEED_TOLERANCE),
            shapes_at_m_s: shapes_at.unwrap_or_default(),
        };
        let r =
            py.detach(|| jobs::stability::run(&self.asm, &self.params, &req, &mut |_, _| {})).map_err(Fail::from)?;
        to_dict(py, &r.0)
    }

    /// The linear critical (hunting) speed [m/s], or None when the model is
    /// stable on the whole grid or unstable from its lowest speed.
    #[pyo3(signature = (speeds = None, tolerance = None))]
    fn critical_speed(
        &self,
        py: Python<'_>,
        speeds: Option<Vec<f64>>,
        tolerance: Option<f64>,
    ) -> PyResult<Option<f64>> {
        // The critical speed alone (stability::critical_speed): the same
        // number as `stability()`, without the modes above the onset.
        let speeds = speeds.unwrap_or_else(default_speeds);
        let crit = rail_core::stability::StabilityCriterion::with_speed_tolerance(
            tolerance.unwrap_or(rail_core::stability::DEFAULT_SPEED_TOLERANCE),
        );
        let r = py
            .detach(|| rail_core::stability::critical_speed(&self.asm, &self.params, &speeds, &crit))
            .map_err(JobError::from)
            .map_err(Fail::from)?;
        Ok(r.speed())
    }

    /// Receptance of `output` (`c.y`, or a point `c.y@X,Y,Z`) to the track
    /// input `input` (a name such as `w1.u`, or None for every input) at
    /// `speed` [m/s], at each frequency of `freqs` [Hz], as `rail frf`:
    /// complex array (n_freqs,) or (n_freqs, n_inputs) [m (or rad) per m of input].
    #[pyo3(signature = (speed, output, freqs, input = None))]
    fn frf<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        output: &str,
        freqs: Vec<f64>,
        input: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inputs: Vec<String> = match input {
            Some(i) => vec![i.to_string()],
            None => self.ir().inputs.iter().map(|i| i.name.clone()).collect(),
        };
        let cols = py.detach(|| -> Res<Vec<Vec<Complex64>>> {
            inputs
                .iter()
                .map(|i| {
                    let req = jobs::frf::Request {
                        speed_m_s: speed,
                        input: i.clone(),
                        output: Some(output.to_string()),
                        band_hz: (0.0, 0.0, 0),
                        frequencies_hz: Some(freqs.clone()),
                    };
                    Ok(jobs::frf::run(&self.asm, &self.params, &req)?.h.iter().map(|z| z.0).collect())
                })
                .collect()
        })?;
        let n = freqs.len();
        let h: Vec<Complex64> = (0..n).flat_map(|k| cols.iter().map(move |c| c[k])).collect();
        let shape = if input.is_some() { vec![n] } else { vec![n, cols.len()] };
        value(py, &Data::Complex(h), &shape)
    }

    /// Random response of `output` at `speed` [m/s] to the track spectrum
    /// `psd` (a name, e.g. `fra5-alignment`, or a CSV path), as `rail
    /// response --json`: `f_hz`, `input_psd`, `gain`, `displacement_psd`,
    /// `velocity_psd`, `acceleration_psd` (one-sided per Hz), `rms_*`,
    /// `a_w_m_s2`, `sperling_wz` (NaN where undefined), ...
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (psd, speed, output = None, f_min = 0.1, f_max = 50.0, points = 2000, spacing = "log", refine = 1.0, formula = "exact", method = "modal", input = "alignment"))]
    fn response<'py>(
        &self,
        py: Python<'py>,
        psd: &str,
        speed: f64,
        output: Option<&str>,
        f_min: f64,
        f_max: f64,
        points: usize,
        spacing: &str,
        refine: f64,
        formula: &str,
        method: &str,
        input: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let req = response_request(psd, output, f_min, f_max, points, spacing, refine, formula, method, input);
        let r = py.detach(|| -> Res<jobs::response::Response> {
            let pr = jobs::response::Problem::new(&self.asm, &self.params, &req)?;
            Ok(jobs::response::run(&self.asm, &self.params, &pr, speed)?)
        })?;
        to_dict(py, &r)
    }

    /// RMS response and ride indices over `speeds` [m/s], as `rail sweep
    /// --json`: `speeds_m_s`, `stable`, `rms_displacement`, `rms_velocity`,
    /// `rms_acceleration`, `a_w_m_s2`, `sperling_wz` (NaN where the vehicle
    /// is unstable, with the reason in `message`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (psd, speeds, output = None, f_min = 0.1, f_max = 50.0, points = 2000, spacing = "log", refine = 1.0, formula = "exact", method = "modal", input = "alignment"))]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        psd: &str,
        speeds: Vec<f64>,
        output: Option<&str>,
        f_min: f64,
        f_max: f64,
        points: usize,
        spacing: &str,
        refine: f64,
        formula: &str,
        method: &str,
        input: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let req = response_request(psd, output, f_min, f_max, points, spacing, refine, formula, method, input);
        let r = py.detach(|| -> Res<jobs::sweep::Sweep> {
            let pr = jobs::response::Problem::new(&self.asm, &self.params, &req)?;
            Ok(jobs::sweep::run(&self.asm, &self.params, &pr, &speeds, &|| {})?)
        })?;
        to_dict(py, &r)
    }

    /// Exact parameter sensitivities (symbolic derivatives), as `rail
    /// sensitivity --json`. `of="modes"`: `modes` (per flexible natural mode:
    /// `frequency_hz`, `label`, `derivative` and `normalized`, n_modes x
    /// n_parameters). `of="critical_speed"`: `critical_speed_m_s`,
    /// `derivative`, `normalized`, `d_re_lambda_dv_per_m`, `hunting_eigenvalue`.
    /// Both list `parameters`, `units` and `values` (the columns).
    #[pyo3(signature = (of = "modes", speeds = None))]
    fn sensitivity<'py>(&self, py: Python<'py>, of: &str, speeds: Option<Vec<f64>>) -> PyResult<Bound<'py, PyDict>> {
        match of.replace('-', "_").as_str() {
            "modes" => {
                let r = py.detach(|| jobs::sensitivity::frequencies(&self.asm, &self.params)).map_err(Fail::from)?;
                to_dict(py, &r)
            }
            "critical_speed" => {
                let speeds = speeds.unwrap_or_else(default_speeds);
                let r = py
                    .detach(|| jobs::sensitivity::critical_speed(&self.asm, &self.params, &speeds))
                    .map_err(Fail::from)?;
                to_dict(py, &r)
            }
            other => Err(RailError::new_err(format!("of='{other}': expected 'modes' or 'critical_speed'"))),
        }
    }

    /// Model updating, as `rail fit MODEL --data DATA --vary ... --json`
    /// (docs/fit.md): weighted least squares of `vary` (parameter names) to
    /// the measured-data file `data` (path), with `bounds` {name: (lo, hi)}
    /// [SI], an optional prior weight, the identifiability before and after
    /// (`identifiability_before`/`_after`: singular values, combinations,
    /// correlations) and per-parameter 95 % intervals. The updated model
    /// file is not written (`rail fit` does that).
    #[pyo3(signature = (data, vary, bounds = None, prior_weight = None, max_iterations = 200, identified_within = 1.0))]
    #[allow(clippy::too_many_arguments)]
    fn fit<'py>(
        &self,
        py: Python<'py>,
        data: std::path::PathBuf,
        vary: Vec<String>,
        bounds: Option<std::collections::BTreeMap<String, (f64, f64)>>,
        prior_weight: Option<f64>,
        max_iterations: usize,
        identified_within: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let measured = rail_core::analysis::fit::data::MeasuredData::from_path(&data).map_err(Fail::from)?;
        let options = jobs::fit::FitOptions {
            vary,
            bounds: bounds.unwrap_or_default().into_iter().map(|(k, (lo, hi))| (k, lo, hi)).collect(),
            overrides: self.overrides.clone(),
            prior_weight,
            max_iterations,
            identified_within,
            profile: None,
            profile_points: 11,
        };
        let r = py.detach(|| jobs::fit::run(&self.asm, &measured, &options)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// State-space form at `speed` [m/s], as `rail statespace --json`: `A`,
    /// `B`, `B_rate`, `C`, `D`, `D_rate`, `B0`, `D0`, `states` (x = [q; q']),
    /// `inputs`, `outputs`. `outputs`: specs such as `c.y`, `vel(c.y)`,
    /// `acc(c.y@7.3,0,-0.5)`; default every DOF displacement.
    #[pyo3(signature = (speed, outputs = None))]
    fn statespace<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        outputs: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let r =
            jobs::statespace::run(&self.asm, &self.params, speed, &outputs.unwrap_or_default()).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// Time-domain simulation on a synthesized track, as `rail simulate
    /// --json` (the same job; no file is written): a track record of
    /// spectrum `psd` over `length` [m] at `speed` [m/s], seed `seed`,
    /// `amplitudes` `deterministic` or `rayleigh`, irregularity band
    /// `f_min`..`f_max` [Hz], sampled and stepped at `rate` [Hz]; `start`
    /// `periodic` or `rest`. `outputs`: a name or a list; default the
    /// model's default output. `nonlinear=True`: the nonlinear wheel-rail
    /// contact with friction `mu` (required), `rtol`, `atol`,
    /// `contact_half_distance` [m] and `normal_load` [N] (numbers, strings
    /// with a unit or parameter names; defaults `l_0`, `N_w`),
    /// `flange_clearance` [m] with `flange_stiffness` [N/m]. A model whose
    /// wheelsets name profiles runs as `rail simulate --nonlinear` runs it:
    /// the whole-track run on a straight track of `length` carrying the
    /// `psd` alignment, on the contact tables (friction `mu`, default 0.3;
    /// `creep`: the creep law instead of the model's, as `--creep`), and
    /// returns that run's result (`wheels`, `sum_y`, `channels`, ...).
    ///
    /// Returns `t_s`, `channels` (per channel: `output`, `quantity`, `unit`,
    /// `rms`, `peak`, `values` (n_channels x n_samples)), `inputs` (`name`,
    /// `lag_s`, `u_m`, `du_m_s`), `comfort`, `record_*`, `band_rms_m`,
    /// `path`, `nonlinear` (steps, ... for a nonlinear run). Runs with the
    /// GIL released.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (speed, psd = "fra5-alignment", length = 2000.0, seed = 1, amplitudes = "deterministic", outputs = None, rate = 1000.0, f_min = 0.1, f_max = 50.0, start = "periodic", nonlinear = false, mu = None, contact_half_distance = None, normal_load = None, flange_clearance = None, flange_stiffness = None, rtol = 1e-4, atol = 1e-7, creep = None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        psd: &str,
        length: f64,
        seed: u64,
        amplitudes: &str,
        outputs: Option<&Bound<'py, PyAny>>,
        rate: f64,
        f_min: f64,
        f_max: f64,
        start: &str,
        nonlinear: bool,
        mu: Option<f64>,
        contact_half_distance: Option<Spec>,
        normal_load: Option<Spec>,
        flange_clearance: Option<Spec>,
        flange_stiffness: Option<Spec>,
        rtol: f64,
        atol: f64,
        creep: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let outputs: Vec<String> = match outputs {
            None => vec![],
            Some(o) => match o.extract::<String>() {
                Ok(s) => vec![s],
                Err(_) => o.extract().map_err(|_| {
                    RailError::new_err("outputs: expected a string or a list of strings (c.y, c.y@7,0,-1.2, ...)")
                })?,
            },
        };
        if creep.is_some() && !nonlinear {
            return Err(RailError::new_err(
                "creep= chooses the creep law of the nonlinear profile contact: it needs nonlinear=True",
            ));
        }
        if nonlinear && jobs::hunting::has_profiles(&self.asm) {
            if start != "periodic" && start != "rest" {
                return Err(RailError::new_err(format!("start='{start}': expected 'periodic' or 'rest'")));
            }
            if flange_clearance.is_some() || flange_stiffness.is_some() {
                return Err(RailError::new_err(
                    "flange_clearance, flange_stiffness: a model on profiles takes its flange from the profiles",
                ));
            }
            let asm = self.with_creep(creep)?;
            let spectrum = jobs::response::load_psd(psd).map_err(Fail::from)?;
            let amplitudes = rail_core::inputs::synthesis::Amplitudes::parse(amplitudes).map_err(Fail::Rail)?;
            let integration = rail_core::simulate::whole_track::Integration::nonlinear_at_rate(rtol, atol, rate);
            let params = &self.params;
            let r = py
                .detach(|| -> Result<_, String> {
                    use rail_core::analysis::curving::vehicle::Vehicle;
                    let track = rail_core::track_file::Track::straight_alignment_at(
                        length,
                        spectrum,
                        seed,
                        amplitudes,
                        (f_min, f_max),
                        speed,
                    )
                    .map_err(|e| e.to_string())?;
                    let veh = Vehicle::linear(&asm, params, mu)?;
                    let job = rail_core::simulate::whole_track::WholeTrackJob {
                        asm: &asm,
                        params,
                        vehicle: &veh,
                        track: &track,
                        speed_m_s: speed,
                        rate_hz: rate,
                        outputs: &outputs,
                        integration,
                    };
                    jobs::whole_track::run(&job).map_err(|e| e.to_string())
                })
                .map_err(Fail::Rail)?;
            return to_dict(py, &r);
        }
        let contact = nonlinear.then(|| {
            simulation::contact(mu, contact_half_distance, normal_load, flange_clearance, flange_stiffness, rtol, atol)
        });
        let req = jobs::simulate::Request {
            psd: psd.to_string(),
            speed_m_s: speed,
            length_m: length,
            seed,
            amplitudes: amplitudes.to_string(),
            outputs,
            rate_hz: rate,
            band_hz: (f_min, f_max),
            start: start.to_string(),
            nonlinear: contact,
        };
        let r = py.detach(|| jobs::simulate::run_dynamic(&self.asm, &self.params, &req)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// The nonlinear critical speed by the ramp method, as `rail hunting
    /// --json`: the speed decreases from `start` to `end` [m/s] at
    /// `ramp_rate` [m/s per s] from a lateral `disturbance` [m] of the first
    /// wheelset; `points` (the bifurcation diagram: `t_s`, `speed_m_s`,
    /// `amplitude_m`, ...), `nonlinear_critical_speed_m_s`,
    /// `linear_critical_speed_m_s` (NaN where none). Contact options as in
    /// `simulate`.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (start, end, ramp_rate = 1.0 / 3.6, disturbance = 3e-3, window = 2.0, threshold = 0.1, mu = None, contact_half_distance = None, normal_load = None, flange_clearance = None, flange_stiffness = None, rtol = 1e-4, atol = 1e-7))]
    fn hunting<'py>(
        &self,
        py: Python<'py>,
        start: f64,
        end: f64,
        ramp_rate: f64,
        disturbance: f64,
        window: f64,
        threshold: f64,
        mu: Option<f64>,
        contact_half_distance: Option<Spec>,
        normal_load: Option<Spec>,
        flange_clearance: Option<Spec>,
        flange_stiffness: Option<Spec>,
        rtol: f64,
        atol: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ramp = rail_core::simulate::nonlinear::RampSpec {
            v_start: start,
            v_end: end,
            deceleration: ramp_rate,
            disturbance_m: disturbance,
            window_s: window,
            update_s: 0.05,
            threshold_fraction: threshold,
        };
        let contact =
            simulation::contact(mu, contact_half_distance, normal_load, flange_clearance, flange_stiffness, rtol, atol);
        let req = jobs::hunting::Request { ramp, contact, linear_step_m_s: 5.0 / 3.6 };
        let r = py.detach(|| jobs::hunting::run(&self.asm, &self.params, &req)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// The hunting bifurcation diagram by constant-speed continuation, as
    /// `rail hunting --method continuation --json` (the default there for a
    /// model whose wheelsets name profiles): speeds `low` to `high` [m/s] in
    /// steps of about `step`, `duration` [s] per speed, both branches,
    /// `nonlinear_critical_m_s`, `onset_m_s`, `character`, the linearised
    /// critical speeds. `mu`: friction of the wheel-rail laws (None: the
    /// profile default 0.3). `rail_mass`, `rail_stiffness`, `rail_damping`:
    /// a laterally flexible track (all three); `rail_vertical_stiffness`,
    /// `rail_vertical_damping` (and optionally `rail_vertical_mass`): a
    /// vertically flexible one, for wheelsets standing on their Hertz
    /// contacts (SI units per rail head or wheel, as the CLI's options).
    /// `creep`: the creep law of every wheelset on profiles instead of the
    /// model's (`"fastsim"`, `"polach"`, `"shen"`, `"linear"`; `--creep`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (low, high, step, duration = 12.0, window = 2.0, disturbance = 3e-3, small_disturbance = 2e-5, dead = 2e-6, refine = 2.0 / 3.6, mu = None, rtol = 1e-4, atol = 1e-7, rail_mass = None, rail_stiffness = None, rail_damping = None, rail_vertical_mass = None, rail_vertical_stiffness = None, rail_vertical_damping = None, creep = None))]
    fn hunting_continuation<'py>(
        &self,
        py: Python<'py>,
        low: f64,
        high: f64,
        step: f64,
        duration: f64,
        window: f64,
        disturbance: f64,
        small_disturbance: f64,
        dead: f64,
        refine: f64,
        mu: Option<f64>,
        rtol: f64,
        atol: f64,
        rail_mass: Option<f64>,
        rail_stiffness: Option<f64>,
        rail_damping: Option<f64>,
        rail_vertical_mass: Option<f64>,
        rail_vertical_stiffness: Option<f64>,
        rail_vertical_damping: Option<f64>,
        creep: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let grid = (low, high, step);
        let mut req =
            continuation_request(grid, duration, window, disturbance, small_disturbance, dead, refine, mu, rtol, atol)?;
        req.rail_support = rail_support(rail_mass, rail_stiffness, rail_damping)?;
        req.vertical_support = vertical_support(rail_vertical_mass, rail_vertical_stiffness, rail_vertical_damping)?;
        let asm = self.with_creep(creep)?;
        let r = py.detach(|| jobs::hunting::continuation(&asm, &self.params, &req)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// The speed-versus-conicity map, as `rail hunting --wheels ... --json`:
    /// the continuation (arguments as `hunting_continuation`) on each wheel
    /// profile of `wheels` (built-in names or files, relative to the working
    /// directory), each on both wheels of every wheelset that names
    /// profiles, with each pair's EN 15302 conicity at `amplitudes` [m].
    /// Returns `rows` (per wheel: `wheel`, `conicity`, `hunting`) and
    /// `amplitudes_m`.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (wheels, low, high, step, amplitudes = vec![3e-3], duration = 12.0, window = 2.0, disturbance = 3e-3, small_disturbance = 2e-5, dead = 2e-6, refine = 2.0 / 3.6, mu = None, rtol = 1e-4, atol = 1e-7, rail_mass = None, rail_stiffness = None, rail_damping = None, rail_vertical_mass = None, rail_vertical_stiffness = None, rail_vertical_damping = None, creep = None))]
    fn conicity_map<'py>(
        &self,
        py: Python<'py>,
        wheels: Vec<String>,
        low: f64,
        high: f64,
        step: f64,
        amplitudes: Vec<f64>,
        duration: f64,
        window: f64,
        disturbance: f64,
        small_disturbance: f64,
        dead: f64,
        refine: f64,
        mu: Option<f64>,
        rtol: f64,
        atol: f64,
        rail_mass: Option<f64>,
        rail_stiffness: Option<f64>,
        rail_damping: Option<f64>,
        rail_vertical_mass: Option<f64>,
        rail_vertical_stiffness: Option<f64>,
        rail_vertical_damping: Option<f64>,
        creep: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let grid = (low, high, step);
        let mut continuation =
            continuation_request(grid, duration, window, disturbance, small_disturbance, dead, refine, mu, rtol, atol)?;
        continuation.rail_support = rail_support(rail_mass, rail_stiffness, rail_damping)?;
        continuation.vertical_support =
            vertical_support(rail_vertical_mass, rail_vertical_stiffness, rail_vertical_damping)?;
        let req = jobs::hunting::ConicityMapRequest { continuation, wheels, base: None, amplitudes_m: amplitudes };
        let asm = self.with_creep(creep)?;
        let r = py.detach(|| jobs::hunting::conicity_map(&asm, &self.params, &req)).map_err(Fail::from)?;
        to_dict(py, &r)
    }

    /// A parameter study on every core, as `rail study --json`: `vary` maps
    /// each parameter to a list of values or a string `"LO:HI:N"`; `of` is
    /// `critical_speed`, `modes` or `rms` (with `speed`, `psd`, `output`);
    /// `sample` is `grid`, `lhs` or `random` (`n` points, `seed`). Returns
    /// the tidy table as columns: each parameter, each quantity (NaN where
    /// a variant has no result), `note`.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (vary, of = "critical_speed", sample = "grid", n = 100, seed = 1, speeds = None, tolerance = None, speed = None, psd = "fra5-alignment", output = None, gradient = false, jobs = 0))]
    fn study<'py>(
        &self,
        py: Python<'py>,
        vary: &Bound<'py, PyDict>,
        of: &str,
        sample: &str,
        n: usize,
        seed: u64,
        speeds: Option<Vec<f64>>,
        tolerance: Option<f64>,
        speed: Option<f64>,
        psd: &str,
        output: Option<&str>,
        gradient: bool,
        jobs: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut specs = Vec::new();
        for (k, v) in vary.iter() {
            let name: String = k.extract()?;
            let rhs = match v.extract::<String>() {
                Ok(s) => s,
                Err(_) => v.extract::<Vec<f64>>()?.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(","),
            };
            specs.push(format!("{name}={rhs}"));
        }
        let sampling = match sample {
            "grid" => rail_core::study::Sampling::Grid,
            "lhs" => rail_core::study::Sampling::Lhs { n, seed },
            "random" => rail_core::study::Sampling::Random { n, seed },
            other => return Err(RailError::new_err(format!("sample='{other}': expected 'grid', 'lhs' or 'random'"))),
        };
        let of = match of.replace('-', "_").as_str() {
            "critical_speed" => jobs::study::Quantity::CriticalSpeed {
                speeds_m_s: speeds.unwrap_or_else(default_speeds),
                tolerance_m_s: tolerance.unwrap_or(rail_core::stability::DEFAULT_SPEED_TOLERANCE),
            },
            "modes" => jobs::study::Quantity::Modes,
            "rms" => {
                let req = response_request(psd, output, 0.1, 50.0, 2000, "log", 1.0, "exact", "modal", "alignment");
                let pr = jobs::response::Problem::new(&self.asm, &self.params, &req).map_err(Fail::from)?;
                let v = speed.ok_or_else(|| RailError::new_err("of='rms' needs speed= [m/s]"))?;
                jobs::study::Quantity::Rms(Box::new(pr), v)
            }
            other => {
                return Err(RailError::new_err(format!("of='{other}': expected 'critical_speed', 'modes' or 'rms'")))
            }
        };
        let req =
            jobs::study::Request { vary: specs, of, sampling, base: self.overrides.clone(), gradient, threads: jobs };
        let r = py.detach(|| jobs::study::run(&self.asm, &req, &|| {})).map_err(Fail::from)?;
        to_dict(py, &r)
    }
}

/// A track irregularity spectrum (one-sided): `psd(n)` in m^2/(cycle/m) at
/// wavenumbers n [cycles/m], `temporal_psd(f, speed)` in m^2/Hz.
#[pyclass(module = "rail._rail", frozen)]
struct Track {
    spectrum: TrackSpectrum,
}

#[pymethods]
impl Track {
    /// The spectrum's name.
    #[getter]
    fn name(&self) -> String {
        self.spectrum.name().to_string()
    }
    /// What it describes.
    #[getter]
    fn description(&self) -> String {
        self.spectrum.description().to_string()
    }
    /// Where its constants come from.
    #[getter]
    fn source(&self) -> String {
        self.spectrum.source().to_string()
    }
    /// Whether the constants were checked against the cited source.
    #[getter]
    fn constants_verified(&self) -> bool {
        self.spectrum.constants_verified()
    }
    /// The wavenumber range of a tabulated spectrum [cycles/m], else None.
    #[getter]
    fn range_cycles(&self) -> Option<(f64, f64)> {
        self.spectrum.range_cycles()
    }
    /// S(n) [m^2/(cycle/m)] at each wavenumber n [cycles/m].
    fn psd(&self, n: Vec<f64>) -> PyResult<Vec<f64>> {
        n.iter().map(|&x| self.spectrum.psd_cycles(x).map_err(|e| RailError::new_err(e.to_string()))).collect()
    }
    /// Temporal PSD S_u(f) = S(f/v)/v [m^2/Hz] at frequencies f [Hz] and speed v [m/s].
    fn temporal_psd(&self, f: Vec<f64>, speed: f64) -> PyResult<Vec<f64>> {
        f.iter().map(|&x| self.spectrum.temporal_psd(x, speed).map_err(|e| RailError::new_err(e.to_string()))).collect()
    }
    /// RMS irregularity [m] over the wavenumber band n1..n2 [cycles/m].
    fn band_rms(&self, n1: f64, n2: f64) -> PyResult<f64> {
        self.spectrum.band_rms(n1, n2).map_err(|e| RailError::new_err(e.to_string()))
    }
    /// The spectrum tabulated as `rail track --json` gives it: 201
    /// wavenumbers over its range, its RMS over `n1`..`n2` [cycles/m]
    /// (default: a table's range, else 0.024-0.333).
    #[pyo3(signature = (n1 = None, n2 = None))]
    fn table<'py>(&self, py: Python<'py>, n1: Option<f64>, n2: Option<f64>) -> PyResult<Bound<'py, PyDict>> {
        let band = n1.zip(n2);
        let t = jobs::track::run(&self.spectrum, band).map_err(Fail::from)?;
        to_dict(py, &t)
    }
    fn __repr__(&self) -> String {
        format!("rail.Track('{}')", self.spectrum.name())
    }
}

/// A track irregularity spectrum by name (`rail.track_names()`) or CSV path.
#[pyfunction]
fn track(name: &str) -> PyResult<Track> {
    Ok(Track { spectrum: TrackSpectrum::load(name).map_err(|e| RailError::new_err(e.to_string()))? })
}

/// Names of the built-in track spectra.
#[pyfunction]
fn track_names() -> Vec<&'static str> {
    TrackSpectrum::names().to_vec()
}

/// The native module `rail._rail`; `rail/__init__.py` re-exports it.
#[pymodule]
fn _rail(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<Track>()?;
    m.add_function(wrap_pyfunction!(track, m)?)?;
    m.add_function(wrap_pyfunction!(track_names, m)?)?;
    m.add_function(wrap_pyfunction!(contact::contact, m)?)?;
    m.add_function(wrap_pyfunction!(contact::profile_names, m)?)?;
    m.add("ProfileError", m.py().get_type::<contact::ProfileError>())?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("RailError", m.py().get_type::<RailError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// The continuation request of `hunting_continuation` and `conicity_map`:
/// the speed grid `(low, high, step)` [m/s] and the run settings.
#[allow(clippy::too_many_arguments)]
fn continuation_request(
    (low, high, step): (f64, f64, f64),
    duration: f64,
    window: f64,
    disturbance: f64,
    small_disturbance: f64,
    dead: f64,
    refine: f64,
    mu: Option<f64>,
    rtol: f64,
    atol: f64,
) -> PyResult<jobs::hunting::ContinuationRequest> {
    use rail_core::simulate::continuation::ContinuationSpec;
    let d = ContinuationSpec::defaults(jobs::hunting::speed_grid(low, high, step).map_err(Fail::from)?);
    let spec = ContinuationSpec {
        duration_s: duration,
        window_s: window,
        disturbance_m: disturbance,
        small_disturbance_m: small_disturbance,
        dead_m: dead,
        refine_m_s: refine,
        integrator: rail_core::simulate::nonlinear::Rosenbrock23 { rtol, atol, ..d.integrator },
        ..d
    };
    Ok(jobs::hunting::ContinuationRequest { spec, mu, flange: None, rail_support: None, vertical_support: None })
}

/// The vertically flexible track of `rail hunting --rail-vertical-stiffness
/// --rail-vertical-damping [--rail-vertical-mass]` (SI: kg, N/m, N s/m per
/// wheel): stiffness and damping together, the mass optional (massless).
fn vertical_support(
    mass: Option<f64>,
    stiffness: Option<f64>,
    damping: Option<f64>,
) -> PyResult<Option<rail_core::wheelrail::VerticalSupport>> {
    rail_core::wheelrail::VerticalSupport::from_parts(mass, stiffness, damping).map_err(|e| {
        Fail::from(format!("rail_vertical_mass, rail_vertical_stiffness, rail_vertical_damping: {e}")).into()
    })
}

/// The laterally flexible track of `rail hunting --rail-mass --rail-stiffness
/// --rail-damping` (SI: kg, N/m, N s/m per rail head): all three or none.
fn rail_support(
    mass: Option<f64>,
    stiffness: Option<f64>,
    damping: Option<f64>,
) -> PyResult<Option<rail_core::wheelrail::RailSupport>> {
    rail_core::wheelrail::RailSupport::from_parts(mass, stiffness, damping)
        .map_err(|e| Fail::from(format!("rail_mass, rail_stiffness, rail_damping: {e}")).into())
}
