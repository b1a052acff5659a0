//! One library function per command, each returning one result type that
//! every view renders: the CLI's text and `--json`, the `--npz`/`--mat`
//! arrays, the plots, the HTML report and the Python dicts.
//!
//! Layers point one way: model -> assembly -> analysis -> jobs ->
//! report/export -> CLI and Python. A result type derives
//! `serde::Serialize`, names its fields in SI units with the unit in the
//! name (`speed_m_s`, `frequency_hz`, `force_n`), carries what a view needs
//! (model name, provenance, notes, warnings: [`About`]) and is checked
//! finite when it is built ([`finish`]), so no view can write a NaN it did
//! not mean: a value that is legitimately missing is an `Option`.
//!
//! # The shape a command follows
//!
//! ```text
//! // rail-core/src/jobs/<command>.rs
//! #[derive(Clone, Debug, Serialize)]
//! pub struct Thing { #[serde(flatten)] pub about: About, pub speed_m_s: f64, ... }
//! pub fn run(asm: &Assembler, params: &[f64], req: &Request) -> Result<Thing, JobError> {
//!     ...; finish("thing", Thing { .. })
//! }
//! ```
//!
//! The views come for free: `report::json::print(&thing)` is `--json`,
//! `export::to_arrays(&thing)` gives the `--npz`/`--mat` arrays and the
//! Python dict (the rules of the mapping: [`crate::export::tree`]), and a
//! text or plot renderer reads the fields. Complex numbers are
//! [`C64`]; nested structs become `outer__inner` arrays.

pub mod analyze;
pub mod check;
pub mod codegen;
pub mod contact;
pub mod curving;
pub mod damped;
pub mod fit;
pub mod frf;
pub mod hunting;
pub mod matrices;
pub mod modes;
pub mod response;
pub mod sensitivity;
pub mod simulate;
pub mod stability;
pub mod statespace;
pub mod study;
pub mod sweep;
pub mod track;
pub mod whole_track;

pub use crate::export::{c64s, C64};

use crate::assemble::Assembler;
use crate::model::{Model, ModelError};
use serde::Serialize;

/// Why a job failed. Errors with a place in a model file stay
/// [`JobError::Model`] (the Python package raises them as `ModelError`
/// with file, line and column); the others keep their message chain.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The model or a parameter override is wrong.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A request that cannot be done as given (the message says what was expected).
    #[error("{0}")]
    Spec(String),
    /// A result holds a number that is not finite.
    #[error(
        "{what}: {path} = {value}: the result is not finite (the computation lost its precision at these inputs, \
         e.g. speeds near the limits of f64); no output is written"
    )]
    NonFinite {
        /// The command.
        what: &'static str,
        /// Where in the result (`modes[3].shape[2]`).
        path: String,
        /// The value found.
        value: f64,
    },
    /// Any other failure of an analysis, with its own message.
    #[error(transparent)]
    Analysis(Box<dyn std::error::Error + Send + Sync + 'static>),
}

/// An analysis error as a [`JobError`] (model errors keep their place).
pub fn analysis<E: std::error::Error + Send + Sync + 'static>(e: E) -> JobError {
    let any: Box<dyn std::error::Error + Send + Sync + 'static> = Box::new(e);
    JobError::Analysis(any)
}

macro_rules! from_analysis {
    ($($t:ty),*) => {$(
        impl From<$t> for JobError {
            fn from(e: $t) -> JobError {
                analysis(e)
            }
        }
    )*};
}
from_analysis!(
    crate::response::ResponseError,
    crate::modal::ModalError,
    crate::damped::DampedError,
    crate::sensitivity::SensitivityError,
    crate::statespace::StateSpaceError,
    crate::study::StudyError,
    crate::frf::FrfError,
    crate::export::ExportError,
    crate::track::TrackError,
    crate::comfort_time::ComfortError
);

impl From<crate::stability::StabilityError> for JobError {
    fn from(e: crate::stability::StabilityError) -> JobError {
        match e {
            crate::stability::StabilityError::Model(m) => JobError::Model(m),
            other => analysis(other),
        }
    }
}

impl From<crate::analysis::fit::FitError> for JobError {
    fn from(e: crate::analysis::fit::FitError) -> JobError {
        use crate::analysis::fit::FitError;
        match e {
            // A data-file error has its place in the data file.
            FitError::Model(m) | FitError::Data(m) => JobError::Model(m),
            FitError::Spec(s) => JobError::Spec(s),
            other => analysis(other),
        }
    }
}

impl From<crate::simulate::SimulationError> for JobError {
    fn from(e: crate::simulate::SimulationError) -> JobError {
        match e {
            crate::simulate::SimulationError::Model(m) => JobError::Model(m),
            other => analysis(other),
        }
    }
}

impl From<String> for JobError {
    fn from(m: String) -> JobError {
        JobError::Spec(m)
    }
}

/// What every result carries besides its numbers.
#[derive(Clone, Debug, Default, Serialize)]
pub struct About {
    /// The model's name.
    pub model: String,
    /// Where its file came from (a path, or `<builtin>/NAME.toml`).
    pub model_file: String,
    /// How each part of the result was obtained (methods, sources, defaults).
    pub provenance: Vec<String>,
    /// Remarks a reader needs (a changed default, an approximation in force).
    pub notes: Vec<String>,
    /// The model's own warnings and those of the job.
    pub warnings: Vec<String>,
}

impl About {
    /// The model's identity, its source and its warnings.
    pub fn of(model: &Model) -> About {
        let mut provenance = Vec::new();
        if let Some(s) = &model.source {
            provenance.push(format!("model: {s}"));
        }
        About {
            model: model.name.clone(),
            model_file: model.file.clone(),
            provenance,
            notes: Vec::new(),
            warnings: model.warnings.clone(),
        }
    }

    /// [`About::of`] for a linear analysis of `asm`'s model: with the note
    /// of how its nonlinear suspension elements enter the linear matrices
    /// ([`Assembler::linearization_note`], the `--linearize` rule), when
    /// the model has any.
    pub fn linear(asm: &Assembler) -> About {
        let about = About::of(&asm.model);
        match asm.linearization_note() {
            Some(n) => about.note(format!("linear analysis: {n}")),
            None => about,
        }
    }

    /// [`About::of`] for a time integration of the full element
    /// characteristics (`simulate --nonlinear`, `hunting`): says so when
    /// the model has nonlinear suspension elements, and which rule its
    /// linear part (the integrator's Jacobian and the static system) uses.
    pub fn full_characteristics(asm: &Assembler) -> About {
        let about = About::of(&asm.model);
        match asm.linearization_note() {
            Some(n) => about.note(format!(
                "time domain: the nonlinear suspension elements' full characteristics are integrated; their linear part: {n}"
            )),
            None => about,
        }
    }

    /// Adds a provenance entry.
    pub fn from_(mut self, what: impl Into<String>) -> About {
        self.provenance.push(what.into());
        self
    }

    /// Adds a note.
    pub fn note(mut self, what: impl Into<String>) -> About {
        self.notes.push(what.into());
        self
    }

    /// For the analyses that take the `[[wheelset]]` element's linear
    /// numbers: a note when the model's wheelsets also name profiles,
    /// which this analysis does not use (docs/model-format.md, "Profiles").
    pub fn linear_contact_of(self, model: &Model) -> About {
        let named = model.wheelsets.iter().filter(|e| e.profiles.is_some()).count();
        if named == 0 {
            return self;
        }
        self.note(format!(
            "the profiles of {named} of the {} wheelsets are not used here: this analysis takes the [[wheelset]] element's linear numbers; the profile contact is in rail curving, rail stability --radius, rail hunting and rail simulate --nonlinear",
            model.wheelsets.len()
        ))
    }
}

/// Checks that every number of `result` is finite and returns it; the
/// one construction check of every job (module documentation).
pub fn finish<T: Serialize>(what: &'static str, result: T) -> Result<T, JobError> {
    match crate::export::first_non_finite(&result)? {
        None => Ok(result),
        Some((path, value)) => Err(JobError::NonFinite { what, path, value }),
    }
}

/// A real matrix as rows (JSON `[[...], ...]`, an `r x c` array).
pub fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

/// `Some(x)` when `x` is finite: the legitimately missing values of a
/// result (an undefined index, a failed variant) are `None`, never NaN.
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

#[cfg(test)]
mod tests {
    /// No file under `analysis/` names the report layer (plots, files,
    /// text) or the jobs above it: layers point one way (module docs).
    #[test]
    fn layers_point_one_way() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/analysis");
        let forbidden = [
            "report::",
            "crate::plot",
            "crate::export",
            "crate::compare",
            "crate::jobs",
            "jobs::",
            "figures::",
            "serde_json::json!",
        ];
        let mut stack = vec![root];
        let mut seen = 0;
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).expect("analysis folder") {
                let path = entry.expect("entry").path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if path.extension().is_none_or(|x| x != "rs") {
                    continue;
                }
                seen += 1;
                let text = std::fs::read_to_string(&path).expect("read");
                for (k, line) in text.lines().enumerate() {
                    let code = line.split("//").next().unwrap_or("");
                    for f in forbidden {
                        assert!(!code.contains(f), "{}:{}: '{f}' in the analysis layer: {line}", path.display(), k + 1);
                    }
                }
            }
        }
        assert!(seen > 10, "found only {seen} files under src/analysis");
    }
}
