//! `rail._rail`: the native part of the Python package `rail`, a thin layer
//! over rail-core's library API (the CLI is never run). Results come back
//! as dicts of numpy arrays with the variable names of the `--npz`/`--mat`
//! files (`rail_core::export::of`, docs/export.md); SI units, speeds in m/s.
//! Long computations run with the GIL released (`Python::detach`), so
//! Python threads (concurrent.futures, Dask's threaded scheduler) run them
//! in parallel.

use num_complex::Complex64;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};
use rail_core::assemble::Assembler;
use rail_core::export::{of, Arrays, Data};
use rail_core::model::{Model as IrModel, ModelError as IrError};
use rail_core::response::{self, Formula, GridSpec, InputGeometry, Method, Output, Spacing};
use rail_core::stability::{self, StabilityError};
use rail_core::statespace::{self, StateOutput};
use rail_core::study::{self, Sampling, Study, Vary};
use rail_core::track::TrackSpectrum;
use rail_core::{comfort, frf, modal, sensitivity};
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

impl From<StabilityError> for Fail {
    fn from(e: StabilityError) -> Fail {
        match e {
            StabilityError::Model(m) => Fail::Model(m),
            other => Fail::Rail(other.to_string()),
        }
    }
}

impl From<String> for Fail {
    fn from(e: String) -> Fail {
        Fail::Rail(e)
    }
}

/// `Fail::Rail` of any displayable error.
fn rail<E: std::fmt::Display>(e: E) -> Fail {
    Fail::Rail(e.to_string())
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

/// A set of arrays as a dict: real and complex arrays as numpy arrays,
/// scalars as float/complex/str, a list of names as a list of str.
fn to_dict<'py>(py: Python<'py>, arrays: &Arrays) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for a in &arrays.arrays {
        let v: Bound<'py, PyAny> = match (&a.data, a.shape.len()) {
            (Data::Real(x), 0) => x[0].into_pyobject(py)?.into_any(),
            (Data::Complex(z), 0) => z[0].into_pyobject(py)?.into_any(),
            (Data::Text(s), 0) => s[0].clone().into_pyobject(py)?.into_any(),
            (Data::Text(s), 1) => PyList::new(py, s)?.into_any(),
            (Data::Text(s), _) => {
                let np = py.import("numpy")?;
                np.call_method1("array", (PyList::new(py, s)?,))?
                    .call_method1("reshape", (PyTuple::new(py, &a.shape)?,))?
            }
            (Data::Real(x), _) => {
                let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
                ndarray(py, &bytes, "<f8", &a.shape)?
            }
            (Data::Complex(z), _) => {
                let bytes: Vec<u8> =
                    z.iter().flat_map(|c| [c.re.to_le_bytes(), c.im.to_le_bytes()]).flatten().collect();
                ndarray(py, &bytes, "<c16", &a.shape)?
            }
        };
        d.set_item(&a.name, v)?;
    }
    Ok(d)
}

/// The response options shared by `response`, `sweep` and `study`.
struct ResponseOptions {
    spectrum: TrackSpectrum,
    grid: GridSpec,
    formula: Formula,
    method: Method,
}

#[allow(clippy::too_many_arguments)]
fn response_options(
    psd: &str,
    f_min: f64,
    f_max: f64,
    points: usize,
    spacing: &str,
    refine: f64,
    formula: &str,
    method: &str,
) -> Res<ResponseOptions> {
    let spacing = match spacing.trim().to_ascii_lowercase().as_str() {
        "log" => Spacing::Log,
        "linear" | "lin" => Spacing::Linear,
        other => return Err(Fail::Rail(format!("spacing '{other}': expected 'log' or 'linear'"))),
    };
    let method = match method.trim().to_ascii_lowercase().as_str() {
        "modal" => Method::Modal,
        "dense" => Method::Dense,
        other => return Err(Fail::Rail(format!("method '{other}': expected 'modal' or 'dense'"))),
    };
    let grid = GridSpec { start_hz: f_min, stop_hz: f_max, points, spacing, refine };
    grid.base().map_err(rail)?;
    Ok(ResponseOptions {
        spectrum: TrackSpectrum::load(psd).map_err(|e| Fail::Rail(format!("psd '{psd}': {e}")))?,
        grid,
        formula: Formula::parse(formula).map_err(Fail::Rail)?,
        method,
    })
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

    /// The one resolver of the CLI: a declared name, a DOF, a point, or (None) the model's default.
    fn output(&self, spec: Option<&str>) -> Res<Output> {
        Output::resolve(self.ir(), &self.params, spec).map_err(rail)
    }

    fn stability_result(&self, speeds: Option<Vec<f64>>, tolerance: Option<f64>) -> Res<stability::StabilityResult> {
        let speeds = speeds.unwrap_or_else(default_speeds);
        let tol = tolerance.unwrap_or(stability::DEFAULT_SPEED_TOLERANCE);
        Ok(stability::root_locus(
            &self.asm,
            &self.params,
            &speeds,
            &stability::StabilityCriterion::with_speed_tolerance(tol),
            &mut |_, _| {},
        )?)
    }

    fn response_at(&self, o: &ResponseOptions, output: &Output, v: f64) -> Res<response::SpeedResponse> {
        let geometry = InputGeometry::from_model(self.ir(), &self.params).map_err(rail)?;
        let setup = response::ModelSetup {
            asm: &self.asm,
            params: &self.params,
            geometry: &geometry,
            output,
            excitation: &response::Excitation::alignment(o.spectrum.clone()),
            grid: o.grid,
            formula: o.formula,
            method: o.method,
        };
        response::analyze_model(&setup, v).map_err(rail)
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

    /// The system matrices at `speed` [m/s]: dict of `M`, `K_suspension`,
    /// `C_suspension`, `K_contact`, `C_contact`, `K`, `C`, `B`, `B_rate`
    /// (numpy arrays), `dofs`, `inputs`, `speed_m_s`, `model`.
    fn matrices<'py>(&self, py: Python<'py>, speed: f64) -> PyResult<Bound<'py, PyDict>> {
        let mats = self.asm.evaluate(&self.params, Some(speed)).map_err(Fail::from)?;
        to_dict(py, &of::matrices(self.ir(), &mats, speed))
    }

    /// Natural modes of (M, K_suspension): `frequency_hz`, `omega2`,
    /// `rigid`, `labels`, `shapes` (n_dofs x n_modes, mass-normalized).
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mats = self.asm.evaluate(&self.params, None).map_err(Fail::from)?;
        let lm = modal::labelled_modes(self.ir(), &self.params, &mats.m, &mats.k_susp).map_err(rail)?;
        to_dict(py, &of::natural_modes(self.ir(), &lm))
    }

    /// Damped modes at `speed` [m/s] (one per eigenvalue with Im >= 0,
    /// least damped first): `eigenvalue`, `frequency_hz`, `damping_ratio`,
    /// `neutral`, `labels`, `shapes` (n_modes x n_dofs, complex).
    fn damped<'py>(&self, py: Python<'py>, speed: f64) -> PyResult<Bound<'py, PyDict>> {
        let pt = py.detach(|| stability::analyse(&self.asm, &self.params, speed).map(|r| r.0)).map_err(Fail::from)?;
        to_dict(py, &of::damped(self.ir(), &pt))
    }

    /// Root locus over `speeds` [m/s] (default 20-400 km/h by 5 km/h) and
    /// the critical speed, bisected to `tolerance` [m/s] (default 0.001 km/h, `rail stability`'s):
    /// the arrays of `rail stability --npz` (docs/export.md; per speed the
    /// modes with Im >= 0, least damped first, NaN-padded), plus
    /// `unstable_intervals_m_s` (n_intervals x 2: onset, end; the onset is
    /// the lowest grid speed when already unstable there, the end NaN when
    /// still unstable at the highest) and `tracks`, the 2n eigenvalues
    /// followed from speed to speed as `rail stability --json` gives them
    /// (a dict: `speeds_m_s` (n_v), `eigenvalues_re`, `eigenvalues_im`
    /// [1/s], `frequency_hz` (Im/2 pi), `damping_ratio` (-Re/|lambda|),
    /// each n_v x 2n, and `labels`, one per branch: its label at the first
    /// speed).
    #[pyo3(signature = (speeds = None, tolerance = None))]
    fn stability<'py>(
        &self,
        py: Python<'py>,
        speeds: Option<Vec<f64>>,
        tolerance: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let r = py.detach(|| self.stability_result(speeds, tolerance))?;
        let d = to_dict(py, &of::stability(self.ir(), &r))?;
        let v0 = r.points.first().map_or(f64::NAN, |p| p.speed);
        let iv: Vec<f64> = r
            .intervals
            .iter()
            .flat_map(|i| [i.from.as_ref().map_or(v0, |c| c.speed), i.to.as_ref().map_or(f64::NAN, |c| c.speed)])
            .collect();
        let mut a = Arrays::new();
        a.push("unstable_intervals_m_s", vec![r.intervals.len(), 2], Data::Real(iv));
        let t = &r.tracks;
        let (nv, nb) = (t.values.len(), t.values.first().map_or(0, |row| row.len()));
        let map = |f: &dyn Fn(Complex64) -> f64| Data::Real(t.values.iter().flatten().map(|&l| f(l)).collect());
        let mut tracks = Arrays::new();
        tracks
            .vector("speeds_m_s", &r.points.iter().map(|p| p.speed).collect::<Vec<_>>())
            .push("eigenvalues_re", vec![nv, nb], map(&|l| l.re))
            .push("eigenvalues_im", vec![nv, nb], map(&|l| l.im))
            .push("frequency_hz", vec![nv, nb], map(&|l| l.im / (2.0 * std::f64::consts::PI)))
            .push("damping_ratio", vec![nv, nb], map(&|l| if l.norm() > 0.0 { -l.re / l.norm() } else { 0.0 }))
            .texts("labels", &t.labels);
        for (k, v) in to_dict(py, &a)?.iter() {
            d.set_item(k, v)?;
        }
        d.set_item("tracks", to_dict(py, &tracks)?)?;
        Ok(d)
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
        Ok(py.detach(|| self.stability_result(speeds, tolerance))?.critical_speed())
    }

    /// Receptance of `output` (`c.y`, or a point `c.y@X,Y,Z`) to the track
    /// input `input` (a name such as `w1.u`, or None for every input) at
    /// `speed` [m/s], at each frequency of `freqs` [Hz]: complex array
    /// (n_freqs,) or (n_freqs, n_inputs) [m (or rad) per m of input].
    #[pyo3(signature = (speed, output, freqs, input = None))]
    fn frf<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        output: &str,
        freqs: Vec<f64>,
        input: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.output(Some(output))?.dense(self.ir().ndof());
        let inputs = self.inputs();
        let cols: Vec<usize> = match input {
            None => (0..inputs.len()).collect(),
            Some(name) => vec![inputs.iter().position(|i| i == name).ok_or_else(|| {
                RailError::new_err(format!("no input '{name}'; expected one of {}", inputs.join(", ")))
            })?],
        };
        let h = py.detach(|| -> Res<Vec<Complex64>> {
            let mats = self.asm.evaluate(&self.params, Some(speed))?;
            let (cc, kk) = (mats.c(), mats.k());
            let cx = c.map(|x| Complex64::new(x, 0.0)).transpose();
            let mut out = Vec::with_capacity(freqs.len() * cols.len());
            for &f in &freqs {
                let h = frf::receptance(&mats.m, &cc, &kk, &mats.b, Some(&mats.b_rate), f).map_err(rail)?;
                let row = &cx * h;
                out.extend(cols.iter().map(|&j| row[(0, j)]));
            }
            Ok(out)
        })?;
        let shape = if input.is_some() { vec![freqs.len()] } else { vec![freqs.len(), cols.len()] };
        let bytes: Vec<u8> = h.iter().flat_map(|z| [z.re.to_le_bytes(), z.im.to_le_bytes()]).flatten().collect();
        ndarray(py, &bytes, "<c16", &shape)
    }

    /// Random response of `output` at `speed` [m/s] to the track spectrum
    /// `psd` (a name, e.g. `fra5-alignment`, or a CSV path), as `rail
    /// response`: `f_hz`, `input_psd`, `gain`, `displacement_psd`,
    /// `velocity_psd`, `acceleration_psd` (one-sided per Hz), the RMS
    /// values, `a_w_m_s2` (EN 12299 Wd or Wb by the output's axis) and
    /// `sperling_wz` (absent for an angular output).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (psd, speed, output = None, f_min = 0.1, f_max = 50.0, points = 2000, spacing = "log", refine = 1.0, formula = "exact", method = "modal"))]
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
    ) -> PyResult<Bound<'py, PyDict>> {
        let o = response_options(psd, f_min, f_max, points, spacing, refine, formula, method)?;
        let out = self.output(output)?;
        let r = py.detach(|| self.response_at(&o, &out, speed))?;
        let mut a = of::response(self.ir(), &out.name, out.unit(), &r);
        // Ride indices along the output's axis; none for an angle (comfort::RideAxis).
        if let Ok(axis) = comfort::RideAxis::of(out.direction) {
            let ri = comfort::ride_indices(axis, &r.psd.f_hz, &r.psd.acceleration());
            a.scalar("a_w_m_s2", ri.a_w).scalar("sperling_wz", ri.wz.unwrap_or(f64::NAN));
        }
        to_dict(py, &a)
    }

    /// RMS response and ride indices over `speeds` [m/s], as `rail sweep
    /// --npz`: `speeds_m_s`, `stable`, `rms_displacement`, `rms_velocity`,
    /// `rms_acceleration`, `a_w_m_s2`, `sperling_wz` (NaN where the vehicle
    /// is unstable, with the reason in `notes`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (psd, speeds, output = None, f_min = 0.1, f_max = 50.0, points = 2000, spacing = "log", refine = 1.0, formula = "exact", method = "modal"))]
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
    ) -> PyResult<Bound<'py, PyDict>> {
        let o = response_options(psd, f_min, f_max, points, spacing, refine, formula, method)?;
        let out = self.output(output)?;
        let rows = py.detach(|| {
            speeds
                .iter()
                .map(|&v| match self.response_at(&o, &out, v) {
                    Ok(r) => {
                        let ri = comfort::RideAxis::of(out.direction)
                            .ok()
                            .map(|axis| comfort::ride_indices(axis, &r.psd.f_hz, &r.psd.acceleration()));
                        let (aw, wz) = ri.map_or((f64::NAN, f64::NAN), |ri| (ri.a_w, ri.wz.unwrap_or(f64::NAN)));
                        ([r.rms.displacement, r.rms.velocity, r.rms.acceleration, aw, wz], String::new())
                    }
                    Err(Fail::Rail(m) | Fail::Model(IrError::General(m))) => ([f64::NAN; 5], m),
                    Err(Fail::Model(e)) => ([f64::NAN; 5], e.to_string()),
                })
                .collect::<Vec<_>>()
        });
        let mut a = Arrays::new();
        a.text("model", &self.ir().name)
            .text("output", &out.name)
            .text("output_unit", out.unit())
            .text("psd", o.spectrum.name());
        a.vector("speeds_m_s", &speeds);
        a.vector("stable", &rows.iter().map(|r| if r.1.is_empty() { 1.0 } else { 0.0 }).collect::<Vec<_>>());
        for (k, name) in
            ["rms_displacement", "rms_velocity", "rms_acceleration", "a_w_m_s2", "sperling_wz"].iter().enumerate()
        {
            a.vector(name, &rows.iter().map(|r| r.0[k]).collect::<Vec<_>>());
        }
        a.texts("notes", &rows.iter().map(|r| r.1.as_str()).collect::<Vec<_>>());
        to_dict(py, &a)
    }

    /// Exact parameter sensitivities (symbolic derivatives), as `rail
    /// sensitivity --json`. `of="modes"`: per flexible natural mode
    /// `frequency_hz`, `labels`, `derivative` and `normalized` (n_modes x
    /// n_parameters: df/dp and (p/f) df/dp). `of="critical_speed"`:
    /// `critical_speed_m_s`, `derivative` (dv/dp), `normalized`
    /// ((p/v) dv/dp), `d_re_lambda_dv`, `hunting_eigenvalue`. Both list
    /// `parameters` and their `units` (the columns).
    #[pyo3(signature = (of = "modes", speeds = None))]
    fn sensitivity<'py>(&self, py: Python<'py>, of: &str, speeds: Option<Vec<f64>>) -> PyResult<Bound<'py, PyDict>> {
        let a = match of.replace('-', "_").as_str() {
            "modes" => {
                let s = py.detach(|| sensitivity::frequency_sensitivities(&self.asm, &self.params)).map_err(rail)?;
                of::frequency_sensitivity(self.ir(), &s)
            }
            "critical_speed" => {
                let s = py.detach(|| -> Res<sensitivity::CriticalSpeedSensitivity> {
                    let r = self.stability_result(speeds, Some(stability::DEFAULT_SPEED_TOLERANCE * 1e-3))?;
                    sensitivity::critical_speed_sensitivities(&self.asm, &self.params, &r).map_err(rail)
                })?;
                of::critical_speed_sensitivity(self.ir(), &s)
            }
            other => return Err(RailError::new_err(format!("of='{other}': expected 'modes' or 'critical_speed'"))),
        };
        to_dict(py, &a)
    }

    /// State-space form at `speed` [m/s], as `rail statespace`: `A`, `B`,
    /// `B_rate`, `C`, `D`, `D_rate`, `B0`, `D0`, `states` (x = [q; q']),
    /// `inputs`, `outputs`. `outputs`: specs such as `c.y`,
    /// `vel(c.y)`, `acc(c.y@7.3,0,-0.5)`; default every DOF displacement.
    #[pyo3(signature = (speed, outputs = None))]
    fn statespace<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        outputs: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let outs: Vec<StateOutput> = outputs
            .unwrap_or_default()
            .iter()
            .map(|s| StateOutput::parse(self.ir(), &self.params, s).map_err(rail))
            .collect::<Res<_>>()?;
        let ss = statespace::state_space(&self.asm, &self.params, speed, &outs).map_err(rail)?;
        to_dict(py, &of::state_space(self.ir(), &ss))
    }

    /// Time-domain simulation on a synthesized track, as `rail simulate`
    /// (the same library job; no file is written): a track record of
    /// spectrum `psd` (a name or CSV path) over `length` [m] at `speed`
    /// [m/s], seed `seed` (same seed, same track), `amplitudes`
    /// `deterministic` (exact band RMS) or `rayleigh`, irregularity band
    /// `f_min`..`f_max` [Hz], sampled and stepped at `rate` [Hz]; `start`
    /// `periodic` (the exact steady state) or `rest`. `outputs`: a name
    /// or a list (declared outputs, DOFs `c.y`, points `c.y@X,Y,Z`);
    /// default the model's default output.
    ///
    /// `nonlinear=True`: the nonlinear wheel-rail contact (creep saturation
    /// with friction coefficient `mu`, required), integrated by Rosenbrock
    /// with `rtol`, `atol`; `contact_half_distance` [m] and `normal_load`
    /// [N] are numbers in SI, strings with a unit (`"63.8kN"`) or parameter
    /// names (defaults `l_0`, `N_w`); `flange_clearance` [m] with
    /// `flange_stiffness` [N/m] add the flange (numbers or strings with a
    /// unit). Nonlinear runs start at rest.
    ///
    /// Returns the arrays of `rail simulate --npz` (docs/export.md): `t_s`,
    /// `history` (n_samples x n_channels), `channels`, `units`, `rms`,
    /// `peak`, the inputs `u`, `du`, `inputs`, `lags_s`, `record_*`,
    /// `band_rms_m`, the comfort (`comfort_outputs`, `n_mv`, `a_p95_m_s2`,
    /// `comfort_blocks`, `sperling_wz`); plus one array per channel named
    /// as the CSV column (`c.y_displacement`, `c.y_velocity`,
    /// `c.y_acceleration`), `path`, and for nonlinear runs
    /// `nonlinear_steps`, `nonlinear_rejected`, `nonlinear_seconds`. Runs
    /// with the GIL released.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (speed, psd = "fra5-alignment", length = 2000.0, seed = 1, amplitudes = "deterministic", outputs = None, rate = 1000.0, f_min = 0.1, f_max = 50.0, start = "periodic", nonlinear = false, mu = None, contact_half_distance = None, normal_load = None, flange_clearance = None, flange_stiffness = None, rtol = 1e-4, atol = 1e-7))]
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
        let contact = nonlinear.then(|| simulation::Contact {
            mu,
            contact_half_distance: contact_half_distance.unwrap_or(Spec::Text("l_0".into())),
            normal_load: normal_load.unwrap_or(Spec::Text("N_w".into())),
            flange_clearance,
            flange_stiffness,
            rtol,
            atol,
        });
        let req = simulation::Request {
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
        let a = py.detach(|| simulation::run(&self.asm, &self.params, &req))?;
        to_dict(py, &a)
    }

    /// A parameter study on every core, as `rail study`: `vary` maps each
    /// parameter to a list of values or a string `"LO:HI:N"`; `of` is
    /// `critical_speed`, `modes` or `rms` (with `speed`, `psd`, `output`);
    /// `sample` is `grid`, `lhs` or `random` (`n` points, `seed`). Returns
    /// the tidy table as columns: each parameter, each quantity, `note`.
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
        let mut varies = Vec::new();
        for (k, v) in vary.iter() {
            let name: String = k.extract()?;
            let rhs = match v.extract::<String>() {
                Ok(s) => s,
                Err(_) => v.extract::<Vec<f64>>()?.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(","),
            };
            varies.push(Vary::parse(&format!("{name}={rhs}"), &self.asm).map_err(rail)?);
        }
        let sampling = match sample {
            "grid" => Sampling::Grid,
            "lhs" => Sampling::Lhs { n, seed },
            "random" => Sampling::Random { n, seed },
            other => return Err(RailError::new_err(format!("sample='{other}': expected 'grid', 'lhs' or 'random'"))),
        };
        let of = match of.replace('-', "_").as_str() {
            "critical_speed" => study::Of::CriticalSpeed {
                speeds: speeds.unwrap_or_else(default_speeds),
                tolerance: tolerance.unwrap_or(stability::DEFAULT_SPEED_TOLERANCE),
            },
            "modes" => study::Of::Modes,
            "rms" => {
                let o = response_options(psd, 0.1, 50.0, 2000, "log", 1.0, "exact", "modal")?;
                study::Of::Rms(Box::new(study::RmsSpec {
                    output: self.output(output)?.name,
                    spectrum: o.spectrum,
                    grid: o.grid,
                    formula: o.formula,
                    method: o.method,
                    speed: speed.ok_or_else(|| RailError::new_err("of='rms' needs speed= [m/s]"))?,
                }))
            }
            other => {
                return Err(RailError::new_err(format!("of='{other}': expected 'critical_speed', 'modes' or 'rms'")))
            }
        };
        let plan = study::plan(&varies, sampling).map_err(rail)?;
        let spec = Study { of, varies, base: self.overrides.clone(), gradient };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build().map_err(rail)?;
        let result = py.detach(|| pool.install(|| study::run(&self.asm, &spec, &plan, &|| {})));
        to_dict(py, &result.to_arrays())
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
