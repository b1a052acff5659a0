//! Arrays out to the files engineers load in their own tools: NumPy `.npz`
//! ([`npy`]) and MATLAB level-5 `.mat` ([`mat`]).
//!
//! A command collects its results as named [`Array`]s (row-major, C order,
//! SI units) in an [`Arrays`] set and writes the set in one format. Both
//! writers follow the published format descriptions and need no crate:
//!
//! * NPY 1.0: NumPy Enhancement Proposal 1, "A simple file format for NumPy
//!   arrays" (the `numpy.lib.format` documentation); NPZ is a ZIP archive
//!   of one `NAME.npy` per array, stored uncompressed as `numpy.savez`
//!   writes it (PKWARE APPNOTE.TXT, sections 4.3 and 4.4).
//! * MAT level 5: MathWorks, "MAT-File Format", chapter 1 ("Level 5
//!   MAT-File Format"): a 128-byte header, then one `miMATRIX` element per
//!   variable. Doubles are `mxDOUBLE_CLASS` (complex flag for complex
//!   arrays), text is `mxCHAR_CLASS` in UTF-16, lists of names are cell
//!   arrays of char rows.
//!
//! Conventions shared by both formats (docs/export.md lists every
//! command's variables): a 1-D array of length n is an `(n,)` array in
//! NumPy and an n x 1 column in MATLAB; a scalar is `()` / 1 x 1; a list of
//! names is a `<U` string array / a cell column; a missing value (e.g. no
//! critical speed) is NaN.

pub mod mat;
pub mod npy;
pub mod tree;

pub use tree::{c64s, first_non_finite, to_arrays, C64, SEPARATOR};

use nalgebra::DMatrix;
use num_complex::Complex64;
use std::path::Path;

/// The values of one array, in row-major (C) order.
#[derive(Clone, Debug, PartialEq)]
pub enum Data {
    /// IEEE double.
    Real(Vec<f64>),
    /// Complex double.
    Complex(Vec<Complex64>),
    /// Unicode strings (names, labels).
    Text(Vec<String>),
}

impl Data {
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            Data::Real(v) => v.len(),
            Data::Complex(v) => v.len(),
            Data::Text(v) => v.len(),
        }
    }

    /// Whether the array holds no element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named N-dimensional array.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Variable name: a letter, then letters, digits or `_` (at most 63, the
    /// MATLAB limit), so that it is a valid name in MATLAB and Python.
    pub name: String,
    /// Dimensions; `[]` for a scalar, `[n]` for a vector.
    pub shape: Vec<usize>,
    /// The values, row-major; `shape.iter().product()` of them.
    pub data: Data,
}

/// Errors of the writers; every message says what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A name that is not a valid MATLAB/Python identifier, or used twice.
    #[error("array name '{0}': {1}")]
    Name(String, String),
    /// The data length does not match the shape.
    #[error("array '{name}': shape {shape:?} needs {want} values, got {got}")]
    Shape {
        /// The array's name.
        name: String,
        /// Its declared shape.
        shape: Vec<usize>,
        /// The product of the shape.
        want: usize,
        /// The number of values given.
        got: usize,
    },
    /// An array or file too large for the format (MAT level 5 element sizes
    /// are 32-bit, ZIP without ZIP64 is limited to 4 GiB).
    #[error("{0}")]
    TooLarge(String),
    /// A value that has no array form (a sequence mixing strings and
    /// numbers, raw bytes, a top level that is not a struct).
    #[error("arrays of a result: {0}")]
    Value(String),
    /// The file could not be written.
    #[error("cannot write '{path}': {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

/// An ordered set of named arrays: what one command writes to one file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Arrays {
    /// In the order they were added (the order in the file).
    pub arrays: Vec<Array>,
}

impl Arrays {
    /// An empty set.
    pub fn new() -> Arrays {
        Arrays::default()
    }

    /// Adds an array with an explicit shape (row-major data).
    pub fn push(&mut self, name: &str, shape: Vec<usize>, data: Data) -> &mut Self {
        self.arrays.push(Array { name: name.to_string(), shape, data });
        self
    }

    /// A real scalar (NaN for a missing value).
    pub fn scalar(&mut self, name: &str, x: f64) -> &mut Self {
        self.push(name, vec![], Data::Real(vec![x]))
    }

    /// A real vector.
    pub fn vector(&mut self, name: &str, x: &[f64]) -> &mut Self {
        self.push(name, vec![x.len()], Data::Real(x.to_vec()))
    }

    /// A complex vector.
    pub fn complex_vector(&mut self, name: &str, x: &[Complex64]) -> &mut Self {
        self.push(name, vec![x.len()], Data::Complex(x.to_vec()))
    }

    /// A real matrix (nalgebra stores column-major; written row-major here).
    pub fn matrix(&mut self, name: &str, m: &DMatrix<f64>) -> &mut Self {
        let data = (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect();
        self.push(name, vec![m.nrows(), m.ncols()], Data::Real(data))
    }

    /// A complex matrix.
    pub fn complex_matrix(&mut self, name: &str, m: &DMatrix<Complex64>) -> &mut Self {
        let data = (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect();
        self.push(name, vec![m.nrows(), m.ncols()], Data::Complex(data))
    }

    /// One string (a scalar string in NumPy, a char row in MATLAB).
    pub fn text(&mut self, name: &str, s: &str) -> &mut Self {
        self.push(name, vec![], Data::Text(vec![s.to_string()]))
    }

    /// A list of strings (a `<U` vector in NumPy, a cell column in MATLAB).
    pub fn texts<S: AsRef<str>>(&mut self, name: &str, s: &[S]) -> &mut Self {
        self.push(name, vec![s.len()], Data::Text(s.iter().map(|x| x.as_ref().to_string()).collect()))
    }

    /// The array called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&Array> {
        self.arrays.iter().find(|a| a.name == name)
    }

    /// Checks every name (identifier, unique) and every shape.
    pub fn validate(&self) -> Result<(), ExportError> {
        for (k, a) in self.arrays.iter().enumerate() {
            check_name(&a.name)?;
            if self.arrays[..k].iter().any(|b| b.name == a.name) {
                return Err(ExportError::Name(a.name.clone(), "used twice in one file".into()));
            }
            let want: usize = a.shape.iter().product();
            if want != a.data.len() {
                return Err(ExportError::Shape {
                    name: a.name.clone(),
                    shape: a.shape.clone(),
                    want,
                    got: a.data.len(),
                });
            }
        }
        Ok(())
    }

    /// The set as the bytes of a file in `format`.
    pub fn to_bytes(&self, format: Format) -> Result<Vec<u8>, ExportError> {
        match format {
            Format::Npz => npy::npz_bytes(self),
            Format::Mat => mat::mat_bytes(self),
        }
    }

    /// Writes the set to `path` in `format` (the parent folder is created).
    pub fn write(&self, path: &Path, format: Format) -> Result<(), ExportError> {
        let io = |e: std::io::Error| ExportError::Io { path: path.display().to_string(), message: e.to_string() };
        // Checked before the file is created: a refused set leaves no file.
        self.validate()?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        match format {
            Format::Npz => {
                let file = std::fs::File::create(path).map_err(io)?;
                let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
                let done = npy::write_npz(self, &mut w, &io).and_then(|()| std::io::Write::flush(&mut w).map_err(io));
                if done.is_err() {
                    // No partial archive (one over 4 GiB is refused midway).
                    drop(w);
                    let _ = std::fs::remove_file(path);
                }
                done
            }
            Format::Mat => std::fs::write(path, mat::mat_bytes(self)?).map_err(io),
        }
    }
}

/// A file format of [`Arrays::write`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// NumPy `.npz` (ZIP of `.npy`, stored).
    Npz,
    /// MATLAB level 5 `.mat` (readable by MATLAB, Octave, `scipy.io.loadmat`).
    Mat,
}

/// A valid variable name: ASCII letter first, then letters, digits or `_`,
/// at most 63 characters (MATLAB's `namelengthmax`).
fn check_name(name: &str) -> Result<(), ExportError> {
    let bad = |why: &str| Err(ExportError::Name(name.to_string(), why.to_string()));
    let mut chars = name.chars();
    match chars.next() {
        None => return bad("empty"),
        Some(c) if !c.is_ascii_alphabetic() => return bad("must start with an ASCII letter"),
        _ => {}
    }
    if !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return bad("only ASCII letters, digits and '_' are allowed");
    }
    if name.len() > 63 {
        return bad("longer than 63 characters (MATLAB's limit)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_shapes_are_checked() {
        let mut a = Arrays::new();
        a.vector("x", &[1.0, 2.0]);
        assert!(a.validate().is_ok());
        a.vector("x", &[3.0]);
        assert!(a.validate().unwrap_err().to_string().contains("used twice"));
        let mut b = Arrays::new();
        b.scalar("1x", 0.0);
        assert!(b.validate().unwrap_err().to_string().contains("start with"));
        let mut c = Arrays::new();
        c.push("m", vec![2, 2], Data::Real(vec![1.0; 3]));
        assert!(matches!(c.validate(), Err(ExportError::Shape { want: 4, got: 3, .. })));
    }

    #[test]
    fn matrices_are_stored_row_major() {
        let m = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut a = Arrays::new();
        a.matrix("m", &m);
        assert_eq!(a.arrays[0].shape, vec![2, 3]);
        assert_eq!(a.arrays[0].data, Data::Real(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
    }
}
