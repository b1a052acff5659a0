//! Random response to track irregularities (seed paper eqs 8-10, Figs 5-10).
//!
//! # Model
//!
//! Equation of motion with the track input (paper eq. 8):
//!
//! ```text
//! M q'' + C(v) q' + K(v) q = B u(t) + B_rate u'(t)
//! ```
//!
//! with one input `u_i` per wheelset (the model's `inputs`, e.g. `w1.u`).
//! Every wheelset runs over the same irregularity, delayed:
//! `u_i(t) = u(t - tau_i)`, `tau_i = d_i / v`, where `d_i >= 0` is the
//! distance of wheelset i behind the leading one, taken from the model's
//! geometry (the x of each input's body; x points in the direction of
//! travel, so the leading wheelset is the one with the largest x).
//!
//! # Response PSD
//!
//! All PSDs are **one-sided**, per Hz: `sigma^2 = integral_0^inf S(f) df`.
//! For an output `x = c^T q` (a DOF, or a point on a body) with receptances
//! `alpha_i(f) = c^T H(f) e_i`, `H = (K - w^2 M + i w C)^-1 (B + i w B_rate)`
//! (`frf`), the input PSD `S_u(f)` (the temporal track PSD at speed v, see
//! `track::TrackSpectrum::temporal_psd`) gives
//!
//! ```text
//! exact:  S_x(f) = | sum_i alpha_i(f) e^{-i 2 pi f tau_i} |^2  S_u(f)
//! paper:  S_x(f) = { sum_i |alpha_i|^2
//!                  + 2 sum_{i<j} |alpha_i| |alpha_j| cos(2 pi f (tau_j - tau_i)) } S_u(f)   (eqs 9, 10)
//! ```
//!
//! The paper's form (eq. 9 with the phase angles of eq. 10) adds magnitudes
//! and so drops the receptances' own phases: the two agree only when all
//! `alpha_i` have the same phase at each frequency. Velocity and acceleration
//! PSDs are `w^2 S_x` and `w^4 S_x`, `w = 2 pi f`.
//!
//! # Two routes to the receptances
//!
//! * dense: one complex LU of the n x n dynamic stiffness per frequency
//!   ([`crate::frf::receptance`]);
//! * modal: `A = V diag(lambda) V^-1` of the first-order system once per
//!   speed ([`crate::damped::eigen`]; `x = [q; q'; z]` with the internal
//!   states of the suspension elements, whose rows B does not enter); then
//!   `alpha_i(w) = sum_r o_r (p_ri + i w p'_ri) / (i w - lambda_r)` with
//!   `o_r = c^T V_q[:, r]` (displacement rows of V), `p_ri = (V^-1)_r G e_i`,
//!   `p'_ri = (V^-1)_r G_rate e_i`, `G = [0; M^-1 B]`,
//!   `G_rate = [0; M^-1 B_rate]`: O(modes x inputs) per frequency.
//!
//! Both are kept: the modal route is the fast one, the dense route is the
//! cross-check (tests require 1e-9 relative agreement) and the fallback
//! when the state matrix has no eigenvector basis.

use crate::assemble::{input_positions, Assembler};
use crate::damped::{self, DampedError, Decomposition};
use crate::frf;
pub use crate::linalg::quadrature::{integrate, trapezoid};
use crate::model::{Model, ModelError};
use crate::stability::StabilityCriterion;
use crate::track::TrackSpectrum;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use std::f64::consts::PI;

mod block;
pub use block::{ReceptanceBlock, BLOCK};

/// Errors of the response computations. Every message says what was
/// expected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ResponseError {
    /// The frequency grid is invalid (message says what was expected).
    #[error("frequency grid: {0}")]
    Grid(String),
    /// An output specification that does not name a DOF or a point of a body.
    #[error("output '{spec}': {message}")]
    Output {
        /// The output specification as given (a DOF name or `body.axis@x,y,z`).
        spec: String,
        /// What is wrong with it.
        message: String,
    },
    /// The speed [m/s] is not finite and > 0.
    #[error("speed must be finite and > 0, got {0} m/s")]
    Speed(f64),
    /// The track spectrum cannot be evaluated at a grid frequency.
    #[error("track spectrum '{name}' at {speed_m_s:.3} m/s: {message}")]
    Track {
        /// The spectrum's name.
        name: String,
        /// The running speed [m/s].
        speed_m_s: f64,
        /// The spectrum's error, with the wavenumber it was asked for.
        message: String,
    },
    /// Some damped mode has `zeta <= 0`: the vehicle hunts, so no stationary response exists.
    #[error(
        "the vehicle is not asymptotically stable at {speed_m_s:.3} m/s ({:.1} km/h): mode at {frequency_hz:.3} Hz has damping ratio {damping_ratio:.3e}, not above the neutral tolerance {:.0e} of the stability criterion (rail stability's), which tells a damped mode from a neutral or growing one; a stationary random response does not exist (hunting above the critical speed)",
        speed_m_s * 3.6,
        crate::stability::NEUTRAL_TOLERANCE
    )]
    Unstable {
        /// The running speed [m/s].
        speed_m_s: f64,
        /// Damped frequency of the first mode found with zeta <= 0 [Hz].
        frequency_hz: f64,
        /// That mode's damping ratio zeta [-].
        damping_ratio: f64,
    },
    /// The dense receptance route failed.
    #[error("receptance: {0}")]
    Frf(#[from] frf::FrfError),
    /// The damped-mode decomposition failed.
    #[error("damped modes: {0}")]
    Damped(#[from] DampedError),
    /// The model cannot be evaluated at a speed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The model has no track inputs.
    #[error("model '{0}' has no track inputs (no contact term uses u)")]
    NoInputs(String),
    /// An input body's x position is not finite.
    #[error("the x position of input {0}'s body is not finite")]
    InputPosition(String),
    /// Matrix or vector sizes do not match.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A response RMS left the f64 range.
    #[error(
        "the RMS {quantity} over {:e}-{:e} Hz at {speed_m_s:.3} m/s is {value}: the integral left the f64 range; narrow the band",
        band_hz.0, band_hz.1
    )]
    NonFinite {
        /// `displacement`, `velocity` or `acceleration`.
        quantity: &'static str,
        /// The value computed.
        value: f64,
        /// The speed [m/s].
        speed_m_s: f64,
        /// The frequency band [Hz].
        band_hz: (f64, f64),
    },
}

/// The frequency band a response may span [Hz]: 1e-4 to 1e4 Hz. Below,
/// rigid-body modes make the displacement PSD grow as f^-4 times a track
/// PSD growing as f^-2, so the RMS over a band starting near 0 diverges;
/// above, w^4 in the acceleration PSD leaves the range of any vehicle
/// mode (ride comfort ends at 80 Hz, EN 12299 / ISO 2631-1).
pub const BAND_LIMITS_HZ: (f64, f64) = (1e-4, 1e4);

/// The largest distance of a point output from the model origin [m]: 10 km,
/// far beyond any vehicle or trainset.
pub const MAX_POINT_DISTANCE_M: f64 = 1e4;

/// How the input PSD is combined over the wheelsets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Formula {
    /// `|sum_i alpha_i e^{-i w tau_i}|^2 S_u`: the exact multi-input result.
    Exact,
    /// The seed paper's eq (9): magnitudes combined with `cos(w (tau_j - tau_i))`.
    Paper,
}

impl Formula {
    /// Parses `exact` or `paper` (case-insensitive).
    pub fn parse(s: &str) -> Result<Formula, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "exact" => Ok(Formula::Exact),
            "paper" => Ok(Formula::Paper),
            _ => Err(format!("unknown formula '{s}': expected 'exact' or 'paper'")),
        }
    }
    /// Name for reports: `exact` or `paper eq (9)`.
    pub fn name(self) -> &'static str {
        match self {
            Formula::Exact => "exact",
            Formula::Paper => "paper eq (9)",
        }
    }
}

/// Which route computes the receptances.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Modal superposition of the first-order system (fast).
    Modal,
    /// One dense complex LU per frequency (baseline, cross-check).
    Dense,
}

pub use super::output::Output;

// ---------------------------------------------------------------------------
// Geometry: time lags
// ---------------------------------------------------------------------------

/// Where each input acts along the vehicle, from the model geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct InputGeometry {
    /// Input names `body.u`, in column order of B.
    pub names: Vec<String>,
    /// x of each input's body [m] (model frame, x = direction of travel).
    pub x: Vec<f64>,
    /// Index of the leading input (largest x).
    pub lead: usize,
    /// Distance of each input behind the leading one [m] (>= 0).
    pub behind: Vec<f64>,
}

impl InputGeometry {
    /// From the model's input bodies' cg x [m] at the parameter values `params`; `Err` when the model has no track input.
    pub fn from_model(model: &Model, params: &[f64]) -> Result<InputGeometry, ResponseError> {
        let x = input_positions(model, params)?;
        if x.is_empty() {
            return Err(ResponseError::NoInputs(model.name.clone()));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(ResponseError::InputPosition(model.inputs[i].name.clone()));
        }
        let names = model.inputs.iter().map(|i| i.name.clone()).collect();
        Ok(Self::from_positions(names, x))
    }

    /// From explicit positions (e.g. for a hand-built system).
    pub fn from_positions(names: Vec<String>, x: Vec<f64>) -> InputGeometry {
        let mut lead = 0;
        for (i, &xi) in x.iter().enumerate() {
            if xi > x[lead] {
                lead = i;
            }
        }
        let behind = x.iter().map(|&xi| x[lead] - xi).collect();
        InputGeometry { names, x, lead, behind }
    }

    /// Time lags `tau_i = d_i / v` [s] at speed `v` [m/s].
    pub fn lags(&self, v: f64) -> Vec<f64> {
        self.behind.iter().map(|d| d / v).collect()
    }
}

// ---------------------------------------------------------------------------
// Frequency grids
// ---------------------------------------------------------------------------

/// Point spacing of a frequency grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spacing {
    /// Logarithmic spacing (equal ratios between points).
    Log,
    /// Linear spacing (equal steps in Hz).
    Linear,
}

/// A frequency grid `[start, stop]` Hz with `points` base points, optionally
/// refined near lightly damped modes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    /// Lowest frequency [Hz] (> 0).
    pub start_hz: f64,
    /// Highest frequency [Hz] (> `start_hz`).
    pub stop_hz: f64,
    /// Number of base points, before refinement.
    pub points: usize,
    /// Spacing of the base points.
    pub spacing: Spacing,
    /// Refinement density (1.0 = default; 0 = no refinement): see
    /// [`refine_grid`].
    pub refine: f64,
}

impl GridSpec {
    /// The analysis default: 0.1-50 Hz, 2000 log-spaced points, refined.
    pub fn default_analysis() -> GridSpec {
        GridSpec { start_hz: 0.1, stop_hz: 50.0, points: 2000, spacing: Spacing::Log, refine: 1.0 }
    }

    /// The base grid (no refinement). Errors: start <= 0 (rigid-body modes
    /// make f = 0 singular), stop <= start, a band outside
    /// [`BAND_LIMITS_HZ`], fewer than 2 points.
    pub fn base(&self) -> Result<Vec<f64>, ResponseError> {
        let (a, b, n) = (self.start_hz, self.stop_hz, self.points);
        let (lo, hi) = BAND_LIMITS_HZ;
        if !(a.is_finite() && a > 0.0) {
            return Err(ResponseError::Grid(format!(
                "the start frequency must be finite and > 0 Hz, got {a}: f = 0 is singular for models with rigid-body modes (and a track PSD ~ 1/n^2 is not integrable there)"
            )));
        }
        if a < lo {
            return Err(ResponseError::Grid(format!(
                "the start frequency {a:e} Hz is below {lo:e} Hz: the displacement RMS of a vehicle with rigid-body modes diverges towards f = 0"
            )));
        }
        if !(b.is_finite() && b > a) {
            return Err(ResponseError::Grid(format!(
                "the stop frequency must be finite and > the start ({a} Hz), got {b}"
            )));
        }
        if b > hi {
            return Err(ResponseError::Grid(format!(
                "the stop frequency {b:e} Hz is above {hi:e} Hz, beyond every mode of a vehicle model (ride comfort ends at 80 Hz)"
            )));
        }
        if !(2..=10_000_000).contains(&n) {
            return Err(ResponseError::Grid(format!("the number of points must be between 2 and 1e7, got {n}")));
        }
        if !(self.refine.is_finite() && self.refine >= 0.0 && self.refine <= 1000.0) {
            return Err(ResponseError::Grid(format!(
                "the refinement density must be in [0, 1000], got {}",
                self.refine
            )));
        }
        let last = (n - 1) as f64;
        Ok((0..n)
            .map(|i| {
                let t = i as f64 / last;
                match self.spacing {
                    Spacing::Log => a * (b / a).powf(t),
                    Spacing::Linear => a + (b - a) * t,
                }
            })
            .collect())
    }
}

/// Inserts points around each lightly damped mode so that the RMS
/// integral of a resonance peak converges.
///
/// For a mode with eigenvalue `lambda = -sigma + i w_d` the peak of
/// `|alpha|^2` is close to a Lorentzian in f centred on `f_d = w_d / 2 pi`
/// with half-power half-width `h = sigma / 2 pi` (= zeta f_n). Points are
/// placed at `f_d + h a sinh(k s)` with `a = 5 / density`, `s = 0.05`,
/// `k = -K..K`, `a sinh(K s) >= 60`: spacing `a s h = zeta f_n / 4` at the
/// peak (density 1), growing geometrically (5 % per point) to 60
/// half-widths on either side, where the base grid takes over. Modes with
/// zeta >= 0.5 (no sharp peak), real eigenvalues and peaks outside
/// `[start, stop]` get no points.
pub fn refine_grid(base: &[f64], eigenvalues: &[Complex64], density: f64) -> Vec<f64> {
    let mut f: Vec<f64> = base.to_vec();
    if density > 0.0 && !base.is_empty() {
        let (lo, hi) = (base[0], base[base.len() - 1]);
        let s = 0.05;
        let a = 5.0 / density;
        let kmax = ((60.0 / a).asinh() / s).ceil() as i64;
        for l in eigenvalues {
            if l.im <= 0.0 {
                continue;
            }
            let zeta = -l.re / l.norm();
            if !(zeta > 0.0 && zeta < 0.5) {
                continue;
            }
            let fd = l.im / (2.0 * PI);
            let h = -l.re / (2.0 * PI);
            if fd < lo || fd > hi {
                continue;
            }
            for k in -kmax..=kmax {
                let x = fd + h * a * (k as f64 * s).sinh();
                if x > lo && x < hi {
                    f.push(x);
                }
            }
        }
    }
    f.sort_by(|a, b| a.total_cmp(b));
    f.dedup_by(|a, b| (*a - *b).abs() <= GRID_MERGE_REL * b.abs());
    f
}

/// Grid points closer than this relative distance are one point: the
/// refinement's finest spacing is `0.05 * 5 / density` half-power
/// bandwidths, `0.25 zeta f` at density 1 (2.5e-7 f at zeta = 1e-6), so
/// merging below 1e-9 f loses no resolution, and a PSD table has no
/// near-duplicate frequencies (a base point and a refinement point 1e-13 Hz
/// apart were two rows).
pub const GRID_MERGE_REL: f64 = 1e-9;

// ---------------------------------------------------------------------------
// The system at one speed
// ---------------------------------------------------------------------------

/// The system at one speed (its one home is [`crate::system`]).
pub use crate::system::System;

/// The modal form of one output's receptances at one speed.
#[derive(Clone, Debug)]
pub struct ModalTransfer {
    /// Eigenvalues of the state matrix [1/s].
    pub lambda: Vec<Complex64>,
    /// `o_r = c^T V_q[:, r]`.
    out: Vec<Complex64>,
    /// `o_r p_ri`, row-major r x inputs.
    part: Vec<Complex64>,
    /// `o_r p'_ri`, row-major; empty when B_rate = 0.
    part_rate: Vec<Complex64>,
    /// `o_r p_ri lambda_r^2`, row-major (high-frequency form).
    part2: Vec<Complex64>,
    /// `c^T M^-1 B e_i` (high-frequency form).
    direct: Vec<f64>,
    /// `max_i |o_r p_ri|` and `|lambda_r|^2` (round-off estimates).
    pmax: Vec<f64>,
    lam2: Vec<f64>,
    dmax: f64,
    /// Above this frequency [Hz] the high-frequency form is used.
    switch_hz: f64,
    ninput: usize,
    /// The modes as `(first mode, pair)`: a conjugate pair (modes r, r + 1
    /// with conjugate eigenvalues and participations, bit for bit, as the
    /// decomposition gives them), summed together in
    /// [`ModalTransfer::receptances`], or a single mode.
    groups: Vec<(usize, bool)>,
    /// The same constants in structure-of-arrays form, for
    /// [`ModalTransfer::receptances_block`].
    soa: block::ModalSoa,
}

impl ModalTransfer {
    /// Precomputes the modal participations of output `c` from an eigen
    /// decomposition of the system's state matrix.
    pub fn new(sys: &System, c: &DVector<f64>, dec: &Decomposition) -> Result<ModalTransfer, ResponseError> {
        let n = sys.ndof();
        let ni = sys.ninput();
        if c.len() != n || dec.values.len() != sys.nstate() {
            return Err(ResponseError::Dimension(format!(
                "output has {} entries, system {n} DOFs, decomposition {}",
                c.len(),
                dec.values.len()
            )));
        }
        let minv = sys.m.clone().lu().try_inverse().ok_or(ResponseError::Damped(DampedError::SingularMass))?;
        let g = &minv * &sys.b; // n x ni, the lower half of G
        let has_rate = sys.b_rate.iter().any(|x| *x != 0.0);
        let gr = &minv * &sys.b_rate;
        let nm = sys.nstate();
        let mut out = vec![Complex64::new(0.0, 0.0); nm];
        let mut part = vec![Complex64::new(0.0, 0.0); nm * ni];
        let mut part_rate = if has_rate { vec![Complex64::new(0.0, 0.0); nm * ni] } else { Vec::new() };
        for r in 0..nm {
            let o: Complex64 = (0..n).map(|j| dec.vectors[(j, r)] * c[j]).sum();
            out[r] = o;
            for i in 0..ni {
                let p: Complex64 = (0..n).map(|j| dec.inverse[(r, n + j)] * g[(j, i)]).sum();
                part[r * ni + i] = o * p;
                if has_rate {
                    let pr: Complex64 = (0..n).map(|j| dec.inverse[(r, n + j)] * gr[(j, i)]).sum();
                    part_rate[r * ni + i] = o * pr;
                }
            }
        }
        let part2: Vec<Complex64> = (0..nm * ni).map(|k| part[k] * dec.values[k / ni] * dec.values[k / ni]).collect();
        let direct: Vec<f64> = (0..ni).map(|i| (0..n).map(|j| c[j] * g[(j, i)]).sum()).collect();
        let pmax = (0..nm).map(|r| part[r * ni..(r + 1) * ni].iter().map(|z| z.norm()).fold(0.0, f64::max)).collect();
        let lam2 = dec.values.iter().map(|l| l.norm_sqr()).collect();
        let dmax = direct.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let mut mt = ModalTransfer {
            lambda: dec.values.clone(),
            out,
            part,
            part_rate,
            part2,
            direct,
            pmax,
            lam2,
            dmax,
            switch_hz: f64::INFINITY,
            ninput: ni,
            groups: Vec::new(),
            soa: block::ModalSoa::default(),
        };
        mt.groups = mode_groups(&mt);
        mt.soa = block::ModalSoa::new(&mt);
        if mt.part_rate.is_empty() {
            // The round-off estimates of the two forms cross once (the
            // direct one falls as 1/w, the other as 1/w^2 above the modes):
            // locate the crossing by bisection in log f.
            let (mut lo, mut hi) = (1e-4f64, 1e5f64);
            if mt.prefer_shifted(lo) {
                mt.switch_hz = 0.0;
            } else if mt.prefer_shifted(hi) {
                for _ in 0..60 {
                    let mid = (lo * hi).sqrt();
                    if mt.prefer_shifted(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                mt.switch_hz = hi;
            }
        }
        Ok(mt)
    }

    /// Round-off estimate comparison: `true` when the high-frequency form
    /// is the more accurate at `f_hz`.
    fn prefer_shifted(&self, f_hz: f64) -> bool {
        let w = 2.0 * PI * f_hz;
        let iw = Complex64::new(0.0, w);
        let (mut e_direct, mut e_shift) = (0.0, self.dmax);
        for (r, l) in self.lambda.iter().enumerate() {
            // |i w - lambda| by the plain formula (libm's hypot is slow and
            // the magnitudes are far from overflow): a round-off estimate.
            let gi = 1.0 / (iw - l).norm_sqr().sqrt();
            e_direct += self.pmax[r] * gi;
            e_shift += self.pmax[r] * self.lam2[r] * gi;
        }
        e_shift / (w * w) < e_direct
    }

    /// Number of inputs.
    pub fn ninput(&self) -> usize {
        self.ninput
    }

    /// `c^T V_q[:, r]` of each mode.
    pub fn output_shape(&self) -> &[Complex64] {
        &self.out
    }

    /// Receptances `alpha_i(f)` into `alpha` (length = inputs).
    ///
    /// Two exact rearrangements of the same modal sum are available, and
    /// the one with the smaller round-off estimate is used at each
    /// frequency: the direct `sum_r P_ri / (i w - lambda_r)`, and (no
    /// B_rate) the high-frequency form from
    /// `1/(iw - l) = 1/(iw) + l/(iw)^2 + l^2/((iw)^2 (iw - l))` with the
    /// exact sums `sum_r P_ri = c^T [I 0] G e_i = 0` and
    /// `sum_r P_ri lambda_r = c^T M^-1 B e_i`:
    /// `alpha_i = (c^T M^-1 B e_i + sum_r P_ri lambda_r^2 / (iw - lambda_r)) / (iw)^2`,
    /// which avoids the cancellation of the direct sum above the modes. The
    /// switch frequency is located once, in [`ModalTransfer::new`].
    ///
    /// A conjugate pair `(lambda, conj lambda)` with participations `(P,
    /// conj P)` is summed as one term: with `g1 = 1/(iw - lambda) = x1 + i
    /// y1` and `g2 = 1/(iw - conj lambda) = x2 + i y2`, `P g1 + conj(P) g2 =
    /// Re P (x1 + x2) - Im P (y1 - y2) + i (Re P (y1 + y2) + Im P (x1 -
    /// x2))`, half the multiplications of the two complex products (the
    /// per-frequency loop is most of a response sweep).
    ///
    /// One frequency of [`ModalTransfer::receptances_block`] (the sweep's
    /// route, a block of frequencies at once), which it calls.
    pub fn receptances(&self, f_hz: f64, alpha: &mut [Complex64]) {
        let mut blk = ReceptanceBlock::new();
        self.receptances_block(&[f_hz], &mut blk);
        for (i, a) in alpha.iter_mut().enumerate().take(self.ninput) {
            *a = blk.get(i, 0);
        }
    }
}

/// The modes of `mt` as `(first mode, pair)`: a pair when the next mode's
/// eigenvalue and participations (all three coefficient sets) are exact
/// conjugates of this one's, else a single mode.
fn mode_groups(mt: &ModalTransfer) -> Vec<(usize, bool)> {
    let (nm, ni) = (mt.lambda.len(), mt.ninput);
    let conj_rows =
        |c: &[Complex64], r: usize| c.is_empty() || (0..ni).all(|i| c[(r + 1) * ni + i] == c[r * ni + i].conj());
    let mut groups = Vec::with_capacity(nm);
    let mut r = 0;
    while r < nm {
        let l = mt.lambda[r];
        let pair = r + 1 < nm
            && l.im > 0.0
            && mt.lambda[r + 1] == l.conj()
            && conj_rows(&mt.part, r)
            && conj_rows(&mt.part2, r)
            && conj_rows(&mt.part_rate, r);
        groups.push((r, pair));
        r += if pair { 2 } else { 1 };
    }
    groups
}

/// Eigen decomposition `A = V diag(lambda) V^-1` of the state matrix of
/// `M q'' + C q' + K q` ([`damped::state_matrix`], [`damped::eigen`]):
/// the once-per-speed step of the modal route.
pub fn decompose(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Decomposition, ResponseError> {
    let (a, _) = damped::state_matrix(m, c, k)?;
    Ok(damped::eigen(&a)?)
}

/// [`decompose`] of a system with its internal states
/// ([`damped::state_matrix_with`]).
pub fn decompose_system(sys: &System) -> Result<Decomposition, ResponseError> {
    let (a, _) = damped::state_matrix_with(&sys.m, &sys.c, &sys.k, &sys.internal)?;
    Ok(damped::eigen(&a)?)
}

/// `S_x(f) / S_u(f)` from the receptances and the lags (see module docs):
/// one frequency of [`ReceptanceBlock::gain`], which it calls.
pub fn combine(alpha: &[Complex64], tau: &[f64], f_hz: f64, formula: Formula) -> f64 {
    let mut blk = ReceptanceBlock::new();
    blk.reset(alpha.len(), 1);
    blk.set(0, alpha);
    let mut g = Vec::with_capacity(1);
    blk.gain(&[f_hz], tau, formula, &mut g);
    g[0]
}

/// Damped-mode summary of a decomposition: (frequency Hz, damping ratio),
/// one per complex pair (Im > 0) and per real eigenvalue.
pub fn mode_table(values: &[Complex64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let mag = l.norm();
            (l.im / (2.0 * PI), if mag > 0.0 { -l.re / mag } else { 0.0 })
        })
        .collect()
}

/// Refuses a system with a mode that is unstable or undamped (other than
/// a rigid-body zero): its stationary random response does not exist. The
/// rule is [`StabilityCriterion::undamped_or_unstable`] with the default
/// criterion, the same one `rail stability` uses.
pub fn check_stable(values: &[Complex64], v: f64) -> Result<(), ResponseError> {
    match StabilityCriterion::default().undamped_or_unstable(values) {
        None => Ok(()),
        Some(l) => Err(ResponseError::Unstable {
            speed_m_s: v,
            frequency_hz: l.im.abs() / (2.0 * PI),
            damping_ratio: -l.re / l.norm(),
        }),
    }
}

/// Eigenvalues of the state matrix (no eigenvectors).
pub fn state_eigenvalues(sys: &System) -> Result<Vec<Complex64>, ResponseError> {
    let (a, _) = damped::state_matrix_with(&sys.m, &sys.c, &sys.k, &sys.internal)?;
    Ok(damped::eigenvalues(&a)?)
}

// ---------------------------------------------------------------------------
// Response PSDs
// ---------------------------------------------------------------------------

/// Response PSDs of one output on a frequency grid (one-sided, per Hz).
#[derive(Clone, Debug)]
pub struct ResponsePsd {
    /// Grid frequencies [Hz], ascending.
    pub f_hz: Vec<f64>,
    /// Input (track) temporal PSD `S_u` [m^2/Hz].
    pub input: Vec<f64>,
    /// `|combined receptance|^2` [(unit/m)^2]: `S_x / S_u`.
    pub gain: Vec<f64>,
    /// Displacement PSD `S_x` [unit^2/Hz] (unit = m or rad).
    pub displacement: Vec<f64>,
}

impl ResponsePsd {
    /// Velocity PSD `w^2 S_x` [unit^2/s^2/Hz].
    pub fn velocity(&self) -> Vec<f64> {
        self.f_hz.iter().zip(&self.displacement).map(|(f, s)| (2.0 * PI * f).powi(2) * s).collect()
    }
    /// Acceleration PSD `w^4 S_x` [unit^2/s^4/Hz].
    pub fn acceleration(&self) -> Vec<f64> {
        self.f_hz.iter().zip(&self.displacement).map(|(f, s)| (2.0 * PI * f).powi(4) * s).collect()
    }
    /// RMS over the grid's band ([`integrate`]): displacement,
    /// velocity, acceleration.
    pub fn rms(&self) -> Rms {
        Rms {
            displacement: integrate(&self.f_hz, &self.displacement).sqrt(),
            velocity: integrate(&self.f_hz, &self.velocity()).sqrt(),
            acceleration: integrate(&self.f_hz, &self.acceleration()).sqrt(),
            band_hz: (self.f_hz.first().copied().unwrap_or(0.0), self.f_hz.last().copied().unwrap_or(0.0)),
        }
    }
}

/// RMS values over a band [SI: m (or rad), m/s, m/s^2].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rms {
    /// RMS displacement [m or rad].
    pub displacement: f64,
    /// RMS velocity [m/s or rad/s].
    pub velocity: f64,
    /// RMS acceleration [m/s^2 or rad/s^2].
    pub acceleration: f64,
    /// The band integrated over, (first, last) grid frequency [Hz].
    pub band_hz: (f64, f64),
}

/// Standard gravity [m/s^2] for accelerations in g.
pub const G: f64 = 9.80665;

/// One response analysis: a model at one speed, one output, one spectrum.
#[derive(Clone, Debug)]
pub struct SpeedResponse {
    /// Running speed v [m/s].
    pub speed_m_s: f64,
    /// The output's response PSDs.
    pub psd: ResponsePsd,
    /// RMS values over the grid's band.
    pub rms: Rms,
    /// (frequency Hz, damping ratio) of the damped modes at this speed.
    pub modes: Vec<(f64, f64)>,
    /// The route actually used (modal unless the decomposition failed).
    pub method: Method,
    /// Time lag `tau_i = d_i / v` [s] of each input behind the leading one.
    pub lags_s: Vec<f64>,
}

/// Everything [`analyze_speed`] needs besides the speed.
pub struct Setup<'a> {
    /// The system matrices at a speed [m/s] (e.g. [`crate::assemble::Assembler`] evaluated there).
    pub system_at: &'a dyn Fn(f64) -> Result<System, ResponseError>,
    /// Where each input acts, for the time lags.
    pub geometry: &'a InputGeometry,
    /// Output row c: the response is `x = c^T q + d^T u` (n entries).
    pub output: &'a DVector<f64>,
    /// The output's direct feedthrough `d` of the track inputs (one entry
    /// per input; empty for none): outputs relative to the track.
    pub feedthrough: &'a [f64],
    /// The track irregularity spectrum.
    pub spectrum: &'a TrackSpectrum,
    /// The frequency grid.
    pub grid: GridSpec,
    /// How the inputs' contributions are combined.
    pub formula: Formula,
    /// Which route computes the receptances (modal falls back to dense).
    pub method: Method,
}

/// Temporal input PSD on a grid, with a clear error when a grid frequency
/// maps outside a tabulated spectrum.
pub fn input_psd(spectrum: &TrackSpectrum, f: &[f64], v: f64) -> Result<Vec<f64>, ResponseError> {
    f.iter()
        .map(|&fi| {
            spectrum.temporal_psd(fi, v).map_err(|e| ResponseError::Track {
                name: spectrum.name().to_string(),
                speed_m_s: v,
                message: format!("{e} (f = {fi:.4} Hz maps to n = f/v = {:.4} cycles/m; narrow the frequency band or extend the table)", fi / v),
            })
        })
        .collect()
}

/// The response of one output at speed `v` [m/s]: decomposes the state
/// matrix once (stability check, grid refinement, modal route), builds the
/// grid, and evaluates the PSDs and RMS values.
pub fn analyze_speed(setup: &Setup, v: f64) -> Result<SpeedResponse, ResponseError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(ResponseError::Speed(v));
    }
    let sys = (setup.system_at)(v)?;
    if setup.output.len() != sys.ndof()
        || setup.geometry.behind.len() != sys.ninput()
        || !(setup.feedthrough.is_empty() || setup.feedthrough.len() == sys.ninput())
    {
        return Err(ResponseError::Dimension("output or geometry does not match the system".into()));
    }
    let dec = decompose_system(&sys);
    let base = setup.grid.base()?;
    let tau = setup.geometry.lags(v);
    let (values, method, modal) = match (&dec, setup.method) {
        (Ok(d), Method::Modal) => (d.values.clone(), Method::Modal, Some(ModalTransfer::new(&sys, setup.output, d)?)),
        (Ok(d), Method::Dense) => (d.values.clone(), Method::Dense, None),
        // No eigenvector basis (e.g. a defective rigid-body pair): take the
        // eigenvalues from the real Schur form for the stability check and
        // the grid, and the receptances from the dense route.
        (Err(_), _) => (state_eigenvalues(&sys)?, Method::Dense, None),
    };
    check_stable(&values, v)?;
    let f = refine_grid(&base, &values, setup.grid.refine);
    let input = input_psd(setup.spectrum, &f, v)?;
    // A chunk of the grid at a time: the receptance block stays small
    // (a 1e7-point grid would otherwise hold 2 x inputs x 1e7 values).
    const CHUNK: usize = 4096;
    let mut blk = ReceptanceBlock::new();
    let mut gain = Vec::with_capacity(f.len());
    for fc in f.chunks(CHUNK) {
        match &modal {
            Some(mt) => mt.receptances_block(fc, &mut blk),
            None => {
                blk.reset(sys.ninput(), fc.len());
                for (k, &fi) in fc.iter().enumerate() {
                    blk.set(k, &sys.receptances_dense(setup.output, fi)?);
                }
            }
        }
        blk.add_feedthrough(setup.feedthrough);
        blk.gain(fc, &tau, setup.formula, &mut gain);
    }
    let displacement = gain.iter().zip(&input).map(|(g, s)| g * s).collect();
    let psd = ResponsePsd { f_hz: f, input, gain, displacement };
    let rms = psd.rms();
    for (quantity, value) in
        [("displacement", rms.displacement), ("velocity", rms.velocity), ("acceleration", rms.acceleration)]
    {
        if !value.is_finite() {
            return Err(ResponseError::NonFinite { quantity, value, speed_m_s: v, band_hz: rms.band_hz });
        }
    }
    Ok(SpeedResponse { speed_m_s: v, psd, rms, modes: mode_table(&values), method, lags_s: tau })
}

/// A response problem over an assembled model: what [`analyze_model`]
/// needs besides the speed (the model-level form of [`Setup`]).
#[derive(Clone, Copy)]
pub struct ModelSetup<'a> {
    /// The compiled model.
    pub asm: &'a Assembler,
    /// Parameter values, in the order of `Model::parameters`.
    pub params: &'a [f64],
    /// Input positions and lags.
    pub geometry: &'a InputGeometry,
    /// The response output `x = c^T q`.
    pub output: &'a Output,
    /// The track irregularity spectrum fed into every input.
    pub spectrum: &'a TrackSpectrum,
    /// Frequency grid.
    pub grid: GridSpec,
    /// Exact or the paper's combination over the inputs.
    pub formula: Formula,
    /// Modal or dense receptances.
    pub method: Method,
}

/// The response of a model at speed `v` [m/s]: its matrices evaluated at
/// each speed asked for, then [`analyze_speed`].
pub fn analyze_model(s: &ModelSetup, v: f64) -> Result<SpeedResponse, ResponseError> {
    let sys_at = |v: f64| s.asm.system_at(s.params, v).map_err(ResponseError::from);
    let c = s.output.dense(s.asm.model.ndof());
    let d = s.output.dense_inputs(s.asm.model.ninput());
    let setup = Setup {
        system_at: &sys_at,
        geometry: s.geometry,
        output: &c,
        feedthrough: &d,
        spectrum: s.spectrum,
        grid: s.grid,
        formula: s.formula,
        method: s.method,
    };
    analyze_speed(&setup, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refinement point within 1e-13 Hz of a base point is merged; one
    /// 1e-6 relative away is kept.
    #[test]
    fn refined_grid_has_no_near_duplicates() {
        let base = vec![1.0, 2.0, 3.0];
        // A mode at exactly 2 Hz + 1e-13 with zeta 1e-3: its centre point is a near-duplicate.
        let fd = 2.0 + 1e-13;
        let w = 2.0 * PI * fd;
        let zeta: f64 = 1e-3;
        let l = Complex64::new(-zeta * w / (1.0 - zeta * zeta).sqrt(), w);
        let f = refine_grid(&base, &[l], 1.0);
        for pair in f.windows(2) {
            assert!(pair[1] - pair[0] > GRID_MERGE_REL * pair[1], "{pair:?}");
        }
        assert!(f.len() > base.len() + 10);
        let kept = refine_grid(&[1.0, 1.0 + 1e-6, 2.0], &[], 0.0);
        assert_eq!(kept.len(), 3);
    }

    fn one(x: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, x)
    }

    fn white(name: &str, s0: f64) -> TrackSpectrum {
        // A flat table over a wide band: S(n) = s0 v (so S_u(f) = s0 at v).
        TrackSpectrum::tabulated(name, &[(1e-6, s0), (1e6, s0)], crate::track::WavenumberUnit::CyclesPerMetre)
            .expect("table")
    }

    /// 1-dof force-driven oscillator `m q'' + c q' + k q = b u`, u white
    /// with one-sided PSD G0 [per Hz]. Closed forms (e.g. Newland, Random
    /// Vibrations, ch. 7; Crandall & Mark): with the two-sided density S_w
    /// per rad/s, `sigma_q^2 = pi S_w b^2 / (k c)` and
    /// `sigma_q'^2 = pi S_w b^2 / (m c)`; one-sided per Hz `G0 = 4 pi S_w`,
    /// so `sigma_q^2 = G0 b^2 / (4 k c)`, `sigma_q'^2 = G0 b^2 / (4 m c)`.
    /// f_n = 2 Hz, zeta = 0.005 (half-power half-width 0.01 Hz), default
    /// 2000-point log grid over 2e-3..2e3 Hz. Left out below 2e-3 Hz: about
    /// 4 c f1 / k = 6e-6 of the variance; above 2e3 Hz < 1e-10. The
    /// refined grid's quadrature error is about 1e-4 (measured; it comes
    /// from the 5 %-per-point growth of the refined spacing), so the
    /// tolerance is 3e-4. Without refinement the same base grid (spacing
    /// 0.7 % = 1.4 half-widths at the peak) is off by about 1 %.
    #[test]
    fn one_dof_white_noise_rms_closed_form() {
        let (m, k, zeta, b, g0) = (3.0, 3.0 * (2.0 * PI * 2.0f64).powi(2), 0.005, 5.0e3, 1.0e-6);
        let c = 2.0 * zeta * (k * m).sqrt();
        let sys = System::new(one(m), one(c), one(k), one(b), None).expect("sys");
        let geo = InputGeometry::from_positions(vec!["u".into()], vec![0.0]);
        let spec = white("white", g0);
        let out = DVector::from_element(1, 1.0);
        let sys_at = |_v: f64| Ok(sys.clone());
        let grid = GridSpec { start_hz: 2e-3, stop_hz: 2e3, points: 2000, spacing: Spacing::Log, refine: 1.0 };
        let setup = Setup {
            system_at: &sys_at,
            geometry: &geo,
            output: &out,
            feedthrough: &[],
            spectrum: &spec,
            grid,
            formula: Formula::Exact,
            method: Method::Modal,
        };
        let r = analyze_speed(&setup, 1.0).expect("response");
        assert_eq!(r.method, Method::Modal);
        let want_q = (g0 * b * b / (4.0 * k * c)).sqrt();
        let want_v = (g0 * b * b / (4.0 * m * c)).sqrt();
        assert!((r.rms.displacement / want_q - 1.0).abs() < 3e-4, "q rms {} vs {}", r.rms.displacement, want_q);
        assert!((r.rms.velocity / want_v - 1.0).abs() < 3e-4, "v rms {} vs {}", r.rms.velocity, want_v);
        let coarse = Setup { grid: GridSpec { refine: 0.0, ..grid }, ..setup };
        let rc = analyze_speed(&coarse, 1.0).expect("coarse");
        assert!(
            (rc.rms.displacement / want_q - 1.0).abs() > 5e-3,
            "unrefined error {}",
            rc.rms.displacement / want_q - 1.0
        );
        // The dense route gives the same RMS.
        let dense = Setup { method: Method::Dense, ..setup };
        let rd = analyze_speed(&dense, 1.0).expect("dense");
        assert!((rd.rms.displacement / r.rms.displacement - 1.0).abs() < 1e-9);
    }

    /// Two inputs: identical in-phase receptances (two identical
    /// oscillators, output their sum) make eq (9) exact; different
    /// oscillators (phases differ) make it differ, while the exact form
    /// still matches |H1 e^{-iw tau1} + H2 e^{-iw tau2}|^2 by hand.
    #[test]
    fn exact_and_paper_formulas() {
        let h = |m: f64, c: f64, k: f64, b: f64, f: f64| {
            let w = 2.0 * PI * f;
            Complex64::new(b, 0.0) / Complex64::new(k - w * w * m, w * c)
        };
        let tau = [0.0, 0.37];
        let mk = |k2: f64| {
            let m = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 2.0]));
            let c = DMatrix::from_diagonal(&DVector::from_vec(vec![1.5, 1.5]));
            let k = DMatrix::from_diagonal(&DVector::from_vec(vec![800.0, k2]));
            let b = DMatrix::from_diagonal(&DVector::from_vec(vec![100.0, 100.0]));
            System::new(m, c, k, b, None).expect("sys")
        };
        let sum = DVector::from_vec(vec![1.0, 1.0]);
        for (k2, same) in [(800.0, true), (2000.0, false)] {
            let sys = mk(k2);
            let (a, _) = damped::state_matrix(&sys.m, &sys.c, &sys.k).expect("A");
            let dec = damped::eigen(&a).expect("eigen");
            let mt = ModalTransfer::new(&sys, &sum, &dec).expect("modal");
            let mut alpha = vec![Complex64::new(0.0, 0.0); 2];
            let mut max_rel_diff = 0.0f64;
            for f in [0.5, 2.0, 3.18, 4.0, 5.03, 7.0] {
                mt.receptances(f, &mut alpha);
                let (h1, h2) = (h(2.0, 1.5, 800.0, 100.0, f), h(2.0, 1.5, k2, 100.0, f));
                assert!((alpha[0] - h1).norm() < 1e-9 * h1.norm() && (alpha[1] - h2).norm() < 1e-9 * h2.norm());
                let w = 2.0 * PI * f;
                let by_hand = (h1 * Complex64::cis(-w * tau[0]) + h2 * Complex64::cis(-w * tau[1])).norm_sqr();
                let ex = combine(&alpha, &tau, f, Formula::Exact);
                let pa = combine(&alpha, &tau, f, Formula::Paper);
                assert!((ex - by_hand).abs() < 1e-9 * by_hand.max(1e-300));
                let paper_by_hand =
                    h1.norm_sqr() + h2.norm_sqr() + 2.0 * h1.norm() * h2.norm() * (w * (tau[1] - tau[0])).cos();
                assert!((pa - paper_by_hand).abs() < 1e-9 * h1.norm_sqr());
                max_rel_diff = max_rel_diff.max((ex - pa).abs() / (h1.norm_sqr() + h2.norm_sqr()));
            }
            if same {
                assert!(max_rel_diff < 1e-9, "identical in-phase receptances: formulas agree, diff {max_rel_diff}");
            } else {
                assert!(max_rel_diff > 0.1, "different phases: formulas differ, diff {max_rel_diff}");
            }
        }
    }

    use crate::test_models::coach;

    /// The former one-frequency modal loop, kept as the reference of
    /// [`ModalTransfer::receptances_block`].
    fn reference_receptances(mt: &ModalTransfer, f_hz: f64, alpha: &mut [Complex64]) {
        let w = 2.0 * PI * f_hz;
        let iw = Complex64::new(0.0, w);
        for a in alpha.iter_mut() {
            *a = Complex64::new(0.0, 0.0);
        }
        let ni = mt.ninput;
        let shifted = f_hz >= mt.switch_hz;
        let coef = if shifted { &mt.part2 } else { &mt.part };
        let rate = !mt.part_rate.is_empty();
        for &(r, pair) in &mt.groups {
            let l = mt.lambda[r];
            // 1 / (i w - lambda) with one division.
            let (zr, zi) = (-l.re, w - l.im);
            let d = 1.0 / (zr * zr + zi * zi);
            let (x1, y1) = (zr * d, -zi * d);
            let row = &coef[r * ni..(r + 1) * ni];
            if pair {
                // The conjugate: i w - conj(lambda) = -Re + i (w + Im).
                let zi2 = w + l.im;
                let d2 = 1.0 / (zr * zr + zi2 * zi2);
                let (x2, y2) = (zr * d2, -zi2 * d2);
                let (sx, dy, sy, dx) = (x1 + x2, y1 - y2, y1 + y2, x1 - x2);
                let pair_sum = |p: &Complex64| Complex64::new(p.re * sx - p.im * dy, p.re * sy + p.im * dx);
                if rate {
                    let rrow = &mt.part_rate[r * ni..(r + 1) * ni];
                    for ((a, p), pr) in alpha.iter_mut().zip(row).zip(rrow) {
                        *a += pair_sum(p) + iw * pair_sum(pr);
                    }
                } else {
                    for (a, p) in alpha.iter_mut().zip(row) {
                        *a += pair_sum(p);
                    }
                }
            } else {
                let g = Complex64::new(x1, y1);
                if rate {
                    let rrow = &mt.part_rate[r * ni..(r + 1) * ni];
                    for ((a, p), pr) in alpha.iter_mut().zip(row).zip(rrow) {
                        *a += (p + iw * pr) * g;
                    }
                } else {
                    for (a, p) in alpha.iter_mut().zip(row) {
                        *a += p * g;
                    }
                }
            }
        }
        if shifted {
            let s = (iw * iw).inv();
            for (a, d) in alpha.iter_mut().zip(&mt.direct) {
                *a = (*a + d) * s;
            }
        }
    }

    /// The former one-frequency `combine` (libm `sin_cos`), the reference of
    /// [`ReceptanceBlock::gain`].
    fn reference_combine(alpha: &[Complex64], tau: &[f64], f_hz: f64, formula: Formula) -> f64 {
        let w = 2.0 * PI * f_hz;
        match formula {
            Formula::Exact => {
                let mut s = Complex64::new(0.0, 0.0);
                for (a, t) in alpha.iter().zip(tau) {
                    if *t == 0.0 {
                        s += a;
                    } else {
                        let (sn, cs) = (-w * t).sin_cos();
                        s += a * Complex64::new(cs, sn);
                    }
                }
                s.norm_sqr()
            }
            Formula::Paper => {
                let mut s = 0.0;
                for i in 0..alpha.len() {
                    s += alpha[i].norm_sqr();
                    for j in i + 1..alpha.len() {
                        s += 2.0 * alpha[i].norm() * alpha[j].norm() * (w * (tau[j] - tau[i])).cos();
                    }
                }
                s
            }
        }
    }

    /// The block route gives the former one-frequency loop's receptances
    /// bit for bit (same operations in the same order, no FMA), on both
    /// sides of the switch to the high-frequency form, with conjugate pairs
    /// and real modes, with and without B_rate, on a sorted and a shuffled
    /// grid. The combined gain uses a vectorized `sin_cos` (absolute error
    /// below 3e-16, `linalg::trig`): it agrees with the libm one to 1e-14
    /// relative to `(sum_i |alpha_i|)^2`, the scale of the sum's terms
    /// (a few ulps of each term; measured below 1e-15).
    #[test]
    fn block_route_equals_the_one_frequency_loop() {
        let (asm, p) = coach();
        let o = Output::parse(&asm.model, &p, "c.y@7.315,0,-0.497").expect("output").dense(17);
        let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
        let mut cases = Vec::new();
        for kmh in [10.0, 70.0] {
            let sys = asm.system_at(&p, kmh / 3.6).expect("mats");
            let no_rate = System { b_rate: DMatrix::zeros(17, 4), ..sys.clone() };
            cases.push((sys, o.clone(), geo.lags(kmh / 3.6)));
            cases.push((no_rate, o.clone(), geo.lags(kmh / 3.6)));
        }
        // Two overdamped DOFs (four real eigenvalues) and one light one.
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 1.0, 3.0]));
        let c = DMatrix::from_row_slice(3, 3, &[90.0, -10.0, 0.0, -10.0, 60.0, 0.0, 0.0, 0.0, 0.5]);
        let k = DMatrix::from_row_slice(3, 3, &[300.0, -50.0, 0.0, -50.0, 200.0, -20.0, 0.0, -20.0, 900.0]);
        let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 2.0, 5.0, 1.0]);
        let br = DMatrix::from_row_slice(3, 2, &[0.0, 0.3, 0.1, 0.0, 0.0, 0.2]);
        let sum = DVector::from_vec(vec![1.0, -0.5, 2.0]);
        for rate in [None, Some(br)] {
            let sys = System::new(m.clone(), c.clone(), k.clone(), b.clone(), rate).expect("sys");
            cases.push((sys, sum.clone(), vec![0.0, 0.41]));
        }
        let mut grid = GridSpec { start_hz: 0.01, stop_hz: 5000.0, points: 3001, spacing: Spacing::Log, refine: 0.0 }
            .base()
            .expect("grid");
        let mut shuffled = grid.clone();
        shuffled.reverse();
        shuffled.rotate_left(1234);
        grid.extend(shuffled);
        let mut singles = 0;
        let mut worst_gain = 0.0f64;
        for (sys, out, tau) in &cases {
            let (a, _) = damped::state_matrix(&sys.m, &sys.c, &sys.k).expect("A");
            let dec = damped::eigen(&a).expect("eigen");
            let mt = ModalTransfer::new(sys, out, &dec).expect("modal");
            singles += mt.groups.iter().filter(|g| !g.1).count();
            let mut blk = ReceptanceBlock::new();
            mt.receptances_block(&grid, &mut blk);
            let mut gain = Vec::new();
            blk.gain(&grid, tau, Formula::Exact, &mut gain);
            let mut alpha = vec![Complex64::new(0.0, 0.0); sys.ninput()];
            let mut shifted = 0;
            for (kf, &f) in grid.iter().enumerate() {
                reference_receptances(&mt, f, &mut alpha);
                shifted += usize::from(f >= mt.switch_hz);
                for (i, a) in alpha.iter().enumerate() {
                    let b = blk.get(i, kf);
                    assert!(
                        a.re.to_bits() == b.re.to_bits() && a.im.to_bits() == b.im.to_bits(),
                        "{f} Hz input {i}: {a} vs {b}"
                    );
                }
                let scale = alpha.iter().map(|a| a.norm()).sum::<f64>().powi(2);
                let want = reference_combine(&alpha, tau, f, Formula::Exact);
                worst_gain = worst_gain.max((gain[kf] - want).abs() / scale);
                let paper = reference_combine(&alpha, tau, f, Formula::Paper);
                assert_eq!(combine(&alpha, tau, f, Formula::Paper).to_bits(), paper.to_bits());
            }
            // Both forms are exercised when there is no B_rate.
            if mt.part_rate.is_empty() {
                assert!(shifted > 0 && shifted < grid.len(), "switch at {} Hz", mt.switch_hz);
            }
        }
        assert!(singles >= 4, "real modes exercised: {singles}");
        assert!(worst_gain < 1e-14, "gain vs libm sin_cos: {worst_gain:e}");
    }

    /// Modal and dense receptances of the coach agree to 1e-9 relative
    /// (relative to the largest of the four at that frequency), at 30 and
    /// 100 km/h, from 0.1 to 10 Hz including the car-body modes; above, to
    /// 1e-5. There the receptance is 1e-4-1e-6 of its peak and the modal sum
    /// cancels: the eigenvectors of `linalg::eigen` (trevc-style, balanced)
    /// give 2e-9 at 20 Hz and 1e-6 at 50 Hz (measured at 30 km/h), the
    /// former inverse-iteration vectors (one complex LU per eigenvalue, 4x
    /// slower) gave below 1e-9. Relative to the peak that is below 1e-12.
    #[test]
    fn modal_matches_dense_on_the_coach() {
        let (asm, p) = coach();
        for out in ["c.y", "c.y@7.315,0,-0.497", "w1.yaw"] {
            let o = Output::parse(&asm.model, &p, out).expect("output").dense(17);
            for kmh in [30.0, 100.0] {
                let v = kmh / 3.6;
                let sys = asm.system_at(&p, v).expect("mats");
                let (a, _) = damped::state_matrix(&sys.m, &sys.c, &sys.k).expect("A");
                let dec = damped::eigen(&a).expect("eigen");
                let mt = ModalTransfer::new(&sys, &o, &dec).expect("modal");
                let mut alpha = vec![Complex64::new(0.0, 0.0); 4];
                for f in [0.1, 0.5, 0.83, 1.0, 1.27, 3.0, 5.9, 9.1, 20.0, 50.0] {
                    mt.receptances(f, &mut alpha);
                    let dense = sys.receptances_dense(&o, f).expect("dense");
                    let scale = dense.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    let tol = if f <= 10.0 { 1e-9 } else { 1e-5 };
                    for (x, y) in alpha.iter().zip(&dense) {
                        assert!((x - y).norm() <= tol * scale, "{out} {kmh} km/h {f} Hz: modal {x} dense {y}");
                    }
                }
            }
        }
    }

    /// Output points: the lateral displacement of a point is
    /// y + psi (x - x_cg) - phi (z - z_cg).
    #[test]
    fn point_output_kinematics() {
        let (asm, p) = coach();
        let m = &asm.model;
        let o = Output::parse(m, &p, "c.y@7.315,0,-0.497").expect("point");
        let get =
            |n: &str| o.coeffs.iter().find(|(i, _)| *i == m.dof_index(n).expect("dof")).map(|x| x.1).unwrap_or(0.0);
        // car cg at z = -h_c
        let h_c = p[m.parameter_index("h_c").expect("h_c")];
        assert_eq!(get("c.y"), 1.0);
        assert!((get("c.yaw") - 7.315).abs() < 1e-12);
        assert!((get("c.roll") - (-(-0.497 + h_c))).abs() < 1e-12);
        assert!(Output::parse(m, &p, "c.q").is_err());
        assert!(Output::parse(m, &p, "c.yaw@1,2,3").is_err());
        assert!(Output::parse(m, &p, "c.y@1,2").is_err());
        assert!(Output::parse(m, &p, "zz.y@1,2,3").is_err());
    }

    /// Grids refuse f = 0 and bad ranges.
    #[test]
    fn grid_errors() {
        let g = GridSpec { start_hz: 0.0, ..GridSpec::default_analysis() };
        assert!(g.base().unwrap_err().to_string().contains("f = 0 is singular"));
        assert!(GridSpec { stop_hz: 0.05, ..GridSpec::default_analysis() }.base().is_err());
        assert!(GridSpec { points: 1, ..GridSpec::default_analysis() }.base().is_err());
        let lin = GridSpec { start_hz: 1.0, stop_hz: 3.0, points: 3, spacing: Spacing::Linear, refine: 0.0 }
            .base()
            .expect("lin");
        assert_eq!(lin, vec![1.0, 2.0, 3.0]);
    }
    /// Grid convergence on the coach (FRA class 5 alignment, 30 km/h and
    /// 70 km/h, the highest stable speed of the 10 km/h steps, car cg): doubling the base grid and the refinement density
    /// changes the displacement and acceleration RMS by < 0.5 %.
    #[test]
    fn rms_converges_when_the_grid_is_doubled() {
        let (asm, p) = coach();
        let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
        let out = Output::parse(&asm.model, &p, "c.y").expect("out").dense(17);
        let spec = TrackSpectrum::by_name("fra5-alignment").expect("spectrum");
        let sys_at = |v: f64| asm.system_at(&p, v).map_err(ResponseError::from);
        for kmh in [30.0, 70.0] {
            let mut rms = Vec::new();
            for (n, d) in [(1000, 1.0), (2000, 2.0)] {
                let grid = GridSpec { points: n, refine: d, ..GridSpec::default_analysis() };
                let setup = Setup {
                    system_at: &sys_at,
                    geometry: &geo,
                    output: &out,
                    feedthrough: &[],
                    spectrum: &spec,
                    grid,
                    formula: Formula::Exact,
                    method: Method::Modal,
                };
                rms.push(analyze_speed(&setup, kmh / 3.6).expect("response").rms);
            }
            let dd = (rms[1].displacement / rms[0].displacement - 1.0).abs();
            let da = (rms[1].acceleration / rms[0].acceleration - 1.0).abs();
            assert!(dd < 5e-3 && da < 5e-3, "{kmh} km/h: displacement {dd:.2e}, acceleration {da:.2e}");
        }
    }
    /// Above the critical speed there is no stationary response: a clear
    /// error, not numbers. The coach as printed (no suspension dampers) is
    /// stable at 70 km/h and unstable at 100 km/h (car-body hunting near
    /// 1 Hz), so the critical speed lies between.
    #[test]
    fn unstable_speed_is_an_error() {
        let (asm, p) = coach();
        let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
        let out = Output::parse(&asm.model, &p, "c.y").expect("out").dense(17);
        let spec = TrackSpectrum::by_name("fra5-alignment").expect("spectrum");
        let sys_at = |v: f64| asm.system_at(&p, v).map_err(ResponseError::from);
        let setup = Setup {
            system_at: &sys_at,
            geometry: &geo,
            output: &out,
            feedthrough: &[],
            spectrum: &spec,
            grid: GridSpec::default_analysis(),
            formula: Formula::Exact,
            method: Method::Modal,
        };
        let e = analyze_speed(&setup, 100.0 / 3.6).expect_err("unstable");
        assert!(
            matches!(e, ResponseError::Unstable { .. }) && e.to_string().contains("not asymptotically stable"),
            "{e}"
        );
        assert!(matches!(analyze_speed(&setup, 0.0), Err(ResponseError::Speed(_))));
        assert!(analyze_speed(&setup, 70.0 / 3.6).is_ok());
    }
    /// Why eq (9) is exact at the car cg of emu17_paper: eliminating the
    /// four identical wheelsets (coupled to the frame only through y_w)
    /// leaves the frame with one complex scalar times a real coupling
    /// pattern; in that pattern and in eqs (1)-(3) bogie yaw is decoupled
    /// from bogie y and roll (primary springs at +-l_b cancel, the
    /// secondary acts at the bogie centre), and the frame is fore-aft
    /// symmetric, so all four car-cg receptances are equal. Car yaw breaks
    /// this: at the car end the receptances differ in phase.
    #[test]
    fn car_cg_receptances_coincide_in_the_paper_model() {
        let (asm, p) = coach();
        let sys = asm.system_at(&p, 30.0 / 3.6).expect("mats");
        let cg = Output::parse(&asm.model, &p, "c.y").expect("out").dense(17);
        let end = Output::parse(&asm.model, &p, "c.y@8.763,0,-1.2871").expect("out").dense(17);
        let mut max_end = 0.0f64;
        for f in [0.3, 0.9, 1.3, 4.0, 9.0] {
            let a = sys.receptances_dense(&cg, f).expect("dense");
            for x in &a[1..] {
                assert!((x - a[0]).norm() < 1e-9 * a[0].norm(), "{f} Hz: {a:?}");
            }
            let b = sys.receptances_dense(&end, f).expect("dense");
            let spread = b.iter().map(|x| (x - b[0]).norm() / b[0].norm()).fold(0.0, f64::max);
            max_end = max_end.max(spread);
        }
        assert!(max_end > 0.1, "at the car end the receptances differ: {max_end}");
    }
    /// A free mass (`m q'' = b u`: a defective double zero eigenvalue, no
    /// eigenvector basis) falls back to the dense route and still gives
    /// `integral_f1^f2 G0 b^2 / (m^2 w^4) df = G0 b^2 (f1^-3 - f2^-3) / (3 m^2 (2 pi)^4)`;
    /// the log grid with power-law intervals integrates f^-4 exactly, so
    /// 1e-9.
    #[test]
    fn rigid_body_falls_back_to_dense() {
        let (m, b, g0, f1, f2) = (2.0, 3.0, 1e-4, 0.5, 20.0);
        let sys = System::new(one(m), one(0.0), one(0.0), one(b), None).expect("sys");
        let geo = InputGeometry::from_positions(vec!["u".into()], vec![0.0]);
        let spec = white("white", g0);
        let out = DVector::from_element(1, 1.0);
        let sys_at = |_v: f64| Ok(sys.clone());
        let grid = GridSpec { start_hz: f1, stop_hz: f2, points: 50, spacing: Spacing::Log, refine: 1.0 };
        let setup = Setup {
            system_at: &sys_at,
            geometry: &geo,
            output: &out,
            feedthrough: &[],
            spectrum: &spec,
            grid,
            formula: Formula::Exact,
            method: Method::Modal,
        };
        let r = analyze_speed(&setup, 1.0).expect("response");
        assert_eq!(r.method, Method::Dense);
        let want = (g0 * b * b * (f1.powi(-3) - f2.powi(-3)) / (3.0 * m * m * (2.0 * PI).powi(4))).sqrt();
        assert!((r.rms.displacement / want - 1.0).abs() < 1e-9, "{} vs {want}", r.rms.displacement);
    }
}
