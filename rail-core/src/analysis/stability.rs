//! Hunting stability: damped modes versus speed (root locus) and the
//! linear critical speed.
//!
//! At each speed v [m/s] the first-order system `x' = A(v) x`,
//!
//! ```text
//! x = [q; q'],   A(v) = [0 I; -M^-1 K(v)  -M^-1 C(v)],
//! K(v) = K_susp + K_contact(v),   C(v) = C_susp + C_contact(v),
//! ```
//!
//! (with the suspension elements' internal states z, `x = [q; q'; z]` and
//! A is [`damped::state_matrix_with`]'s (2n + m) square; the modes' shapes
//! are the first n rows either way),
//!
//! is decomposed by [`crate::linalg::eigen`] (the one eigen-solver: Francis
//! QR with LAPACK-grade safeguards, back-substituted eigenvectors). Creep makes C_contact
//! proportional to 1/v and K_contact non-symmetric. A motion
//! `x(t) = Re(phi e^{lambda t})` grows when `Re(lambda) > 0`; each
//! eigenvalue `lambda = sigma + i omega` is reported with its damped
//! frequency `omega / 2 pi` [Hz] and damping ratio `zeta = -sigma/|lambda|`
//! (negative: unstable).
//!
//! **Criterion.** The model is unstable at v when some eigenvalue that is
//! not *neutral* has `Re(lambda) > 0`. An eigenvalue is neutral when its
//! damping ratio is zero to round-off, `|Re(lambda)| <= NEUTRAL_TOLERANCE
//! |lambda|`, or when it is a rigid-body root, `|lambda| <= NEUTRAL_TOLERANCE
//! max|lambda|` (max over all 2n eigenvalues at that speed). Exactly
//! undamped modes (a model with no dampers can have zeta = 0 in exact
//! arithmetic) and rigid-body modes come out of the eigensolver with a real
//! part of round-off size, about 1e-16 of `max|lambda|` times the
//! eigenvalue's condition number, which must not count as an instability.
//! (A threshold on `|Re|` relative to `max|lambda|` alone, as first
//! proposed, hides real instabilities at low speed: there the creep
//! damping makes `max|lambda|` ~ 2 f22/(m v) ~ 1e4 1/s, and the free
//! wheelset's Klingel mode, growing at 1e-5 1/s at 4 km/h, fell under it.)
//! The criterion and every tolerance of the search live in one struct,
//! [`StabilityCriterion`]; [`root_locus`] is the one critical-speed routine
//! (used by `rail stability`, `analyze`, `sensitivity`, and the response
//! commands' stability check uses the same criterion).
//!
//! **Unstable intervals.** Every change of the verdict between neighbouring
//! grid speeds is bisected: stable to unstable is an onset, unstable to
//! stable an offset. The bisection follows the mode that is unstable at the
//! unstable end by its real part (the eigenvalue nearest the previous one),
//! so the crossing `Re(lambda) = 0` is found to the speed tolerance rather
//! than to the neutrality band; the next speed is chosen by a safeguarded
//! regula falsi on that real part (Anderson-Björck variant, `bisect`),
//! which needs about 2-7 eigenvalue computations where halving needs 15;
//! it stops when the bracket is narrower than
//! `max(speed_tolerance, ulps_floor eps v)` or after `max_bisections`
//! steps, whichever comes first, so no tolerance can make it loop. The
//! midpoint of the final bracket is reported. The critical speed is the
//! first onset; the hunting mode at an onset is the crossing mode at the
//! unstable end of its bracket. A model unstable at the lowest grid speed
//! has an interval open to the left (no onset on the grid), and one still
//! unstable at the top an interval open to the right.
//!
//! **Tracked modes.** The 2n eigenvalues are followed from one grid speed
//! to the next ([`Tracks`]), from `lambda_pred`, the linear extrapolation
//! of each branch from the two previous speeds ([`track_plan`]). Where the
//! nearest eigenvalue is at least 1 / [`CONTINUITY_RATIO`] times nearer
//! than the nearest one outside its [`CLUSTER`] (nearly repeated
//! eigenvalues, within 1e-4 of |lambda|) and the cluster is not wanted by
//! more branches than it has members, eigenvalue continuity assigns the
//! branch. Otherwise the score of eigenvalue j is `MAC(u_b, u_j) (1 -
//! |lambda_pred,b - lambda_j| / (|lambda_pred,b| + |lambda_j|))`, with `u`
//! the displacement part of the eigenvector, MAC the modal assurance
//! criterion `|u_b^H u_j|^2 / (|u_b|^2 |u_j|^2)`, over the 8 eigenvalues of
//! highest closeness; the eigenvalue factor separates a mode from its
//! conjugate (whose MAC is near 1 for a nearly real shape). Pairs are
//! assigned greedily by decreasing score, continuity first; equal scores
//! go to the lower branch index, then to the lower eigenvalue index, so the
//! result is deterministic ([`assign_branches`]).
//!
//! The grid keeps eigenvalues only ([`crate::linalg::eigen::spectrum`]); a
//! shape the tracking needs comes from inverse iteration on the kept
//! Hessenberg form, `O(n^2)` per vector, and a speed is decomposed with
//! every vector when the checks need more than [`FULL_FROM`] of them, when
//! a branch finds no eigenvalue of its own, or when the chunk before needed
//! it ([`root_locus`]; docs/stability.md, "Tracked modes"). A coarse grid
//! is so tracked by shapes throughout, a fine one mostly by continuity.

use crate::assemble::{Assembler, Matrices};
use crate::damped::{self, DampedError, Decomposition};
use crate::linalg::eigen::{cabs, newton_eigenpair, spectrum, EigenOptions, Eigenpair, Spectrum, NEWTON_STEPS};
use crate::modal;
use crate::model::ModelError;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use rayon::prelude::*;

/// Relative tolerance of the neutrality test (module documentation): an
/// eigenvalue is neutral when `|Re(lambda)| <= 1e-9 |lambda|` (|zeta| <= 1e-9)
/// or `|lambda| <= 1e-9 max|lambda|` (rigid). Round-off in the eigenvalues
/// is near 1e-16 `max|lambda|` times a condition number, so 1e-9 leaves a
/// wide margin unless a mode is some 1e6 times slower than the fastest one.
/// The tolerance only decides whether a grid speed counts as unstable; the
/// bisection then follows the sign of the hunting mode's real part.
pub const NEUTRAL_TOLERANCE: f64 = 1e-9;

/// Default width of the final bisection bracket: 0.001 km/h, in m/s, so
/// that the critical speed printed to 0.1 km/h does not depend on the grid
/// (each halving costs one eigenvalue computation).
pub const DEFAULT_SPEED_TOLERANCE: f64 = 0.001 / 3.6;

/// The one stability criterion and the tolerances of the critical-speed
/// search (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityCriterion {
    /// [`NEUTRAL_TOLERANCE`]: `|zeta|` (or `|lambda| / max|lambda|`) at or
    /// below which an eigenvalue is neutral, not unstable.
    pub neutral_tolerance: f64,
    /// The bisection stops when the bracket is this narrow [m/s] (default
    /// [`DEFAULT_SPEED_TOLERANCE`], 0.001 km/h) ...
    pub speed_tolerance: f64,
    /// ... or narrower than `ulps_floor eps v` (default 4: a bracket of a few
    /// ulps of the speed cannot be halved meaningfully) ...
    pub ulps_floor: f64,
    /// ... or after this many halvings (default 200; 64 already shrink any
    /// grid step below an ulp).
    pub max_bisections: usize,
}

impl Default for StabilityCriterion {
    fn default() -> Self {
        StabilityCriterion {
            neutral_tolerance: NEUTRAL_TOLERANCE,
            speed_tolerance: DEFAULT_SPEED_TOLERANCE,
            ulps_floor: 4.0,
            max_bisections: 200,
        }
    }
}

/// `max|lambda|` over a spectrum [1/s], the scale of the rigid-mode test.
pub fn spectral_scale(values: &[Complex64]) -> f64 {
    values.iter().map(|l| l.norm()).fold(0.0, f64::max)
}

impl StabilityCriterion {
    /// The default criterion with the bracket width `speed_tolerance` [m/s].
    pub fn with_speed_tolerance(speed_tolerance: f64) -> StabilityCriterion {
        StabilityCriterion { speed_tolerance, ..StabilityCriterion::default() }
    }

    /// Checks the tolerances: finite and > 0.
    pub fn check(&self) -> Result<(), StabilityError> {
        if !(self.speed_tolerance.is_finite() && self.speed_tolerance > 0.0) {
            return Err(StabilityError::BadTolerance(self.speed_tolerance));
        }
        if !(self.neutral_tolerance.is_finite() && self.neutral_tolerance >= 0.0) {
            return Err(StabilityError::BadTolerance(self.neutral_tolerance));
        }
        Ok(())
    }

    /// Undamped to round-off, `|Re| <= tol |lambda|`, or rigid, `|lambda| <=
    /// tol scale` (`scale` = [`spectral_scale`] of the whole spectrum).
    pub fn is_neutral(&self, l: Complex64, scale: f64) -> bool {
        let mag = l.norm();
        l.re.abs() <= self.neutral_tolerance * mag || mag <= self.neutral_tolerance * scale
    }

    /// Rigid: `|lambda| <= tol scale`.
    pub fn is_rigid(&self, l: Complex64, scale: f64) -> bool {
        l.norm() <= self.neutral_tolerance * scale
    }

    /// Unstable: some non-neutral eigenvalue has `Re(lambda) > 0`.
    pub fn unstable(&self, values: &[Complex64]) -> bool {
        let scale = spectral_scale(values);
        values.iter().any(|&l| l.re > 0.0 && !self.is_neutral(l, scale))
    }

    /// Index of the non-neutral eigenvalue with the largest real part.
    pub fn least_stable(&self, values: &[Complex64]) -> Option<usize> {
        let scale = spectral_scale(values);
        values
            .iter()
            .enumerate()
            .filter(|(_, l)| !self.is_neutral(**l, scale))
            .max_by(|a, b| a.1.re.total_cmp(&b.1.re))
            .map(|(i, _)| i)
    }

    /// The stationary random response needs every non-rigid mode damped:
    /// the first eigenvalue that is unstable or neutral but not rigid, if
    /// any (an undamped mode has an unbounded receptance at its frequency).
    pub fn undamped_or_unstable(&self, values: &[Complex64]) -> Option<Complex64> {
        let scale = spectral_scale(values);
        values.iter().copied().filter(|&l| !self.is_rigid(l, scale)).find(|&l| l.re > 0.0 || self.is_neutral(l, scale))
    }

    /// Whether a bracket `[lo, hi]` is narrow enough to stop.
    fn narrow(&self, lo: f64, hi: f64) -> bool {
        let w = (hi - lo).abs();
        w <= self.speed_tolerance || w <= self.ulps_floor * f64::EPSILON * lo.abs().max(hi.abs())
    }
}

/// Why a stability sweep failed.
#[derive(Debug, thiserror::Error)]
pub enum StabilityError {
    /// The model could not be evaluated.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The damped modes at one speed failed.
    #[error("damped modes at {speed:.4} m/s ({:.2} km/h): {source}", speed * 3.6)]
    Damped {
        /// Speed [m/s].
        speed: f64,
        /// The cause.
        source: DampedError,
    },
    /// A critical speed was asked of a model without creep.
    #[error(
        "model '{0}' has no creep terms (no contact force depends on the speed v), so it has no hunting critical speed; \
         add a [[contact]] with creep forces, e.g. -2*f22*(dy/v - psi)"
    )]
    NoCreep(String),
    /// No speeds given.
    #[error("the speed grid is empty")]
    EmptyGrid,
    /// A speed that is not finite and positive [m/s].
    #[error("speed {0} m/s in the grid: every speed must be finite and > 0 (the creep terms divide by v)")]
    BadSpeed(f64),
    /// A tolerance that is not finite and positive.
    #[error("the speed tolerance must be finite and > 0, got {0} m/s")]
    BadTolerance(f64),
}

/// One eigenvalue of A(v) with `Im(lambda) >= 0` (a complex pair is
/// reported once), with its displacement shape and a label.
#[derive(Clone, Debug)]
pub struct Mode {
    /// `lambda = sigma + i omega` [1/s].
    pub eigenvalue: Complex64,
    /// Damped frequency `omega / 2 pi` [Hz]; 0 for a real eigenvalue.
    pub frequency_hz: f64,
    /// `zeta = -sigma / |lambda|` [-]; negative when unstable.
    pub damping_ratio: f64,
    /// Dominant DOFs by kinetic-energy share of the complex shape
    /// ([`modal::label_complex_mode`]).
    pub label: String,
    /// Displacement part of the right eigenvector (n entries, unit 2-norm,
    /// largest entry real and positive), in the model's DOF order.
    pub shape: DVector<Complex64>,
    /// Neutral by [`StabilityCriterion::is_neutral`] (undamped or rigid).
    pub neutral: bool,
    /// Index of this eigenvalue in the decomposition's `values`.
    pub index: usize,
}

/// The modes at one speed.
#[derive(Clone, Debug)]
pub struct SpeedPoint {
    /// Speed [m/s].
    pub speed: f64,
    /// Modes sorted by damping ratio, least damped first.
    pub modes: Vec<Mode>,
    /// `max|lambda|` over all 2n eigenvalues [1/s], the scale of the
    /// rigid-mode test.
    pub scale: f64,
}

/// What the criterion reads of a mode or a root: its eigenvalue and
/// whether it is neutral.
trait Eigenvalued {
    fn value(&self) -> Complex64;
    fn is_neutral(&self) -> bool;
}

impl Eigenvalued for Mode {
    fn value(&self) -> Complex64 {
        self.eigenvalue
    }
    fn is_neutral(&self) -> bool {
        self.neutral
    }
}

impl Eigenvalued for Root {
    fn value(&self) -> Complex64 {
        self.eigenvalue
    }
    fn is_neutral(&self) -> bool {
        self.neutral
    }
}

/// The non-neutral item with the largest real part, if any is not neutral.
fn least_stable_of<T: Eigenvalued>(items: &[T]) -> Option<&T> {
    items.iter().filter(|m| !m.is_neutral()).max_by(|a, b| a.value().re.total_cmp(&b.value().re))
}

impl SpeedPoint {
    /// Whether some non-neutral eigenvalue is growing (`Re > 0`).
    pub fn unstable(&self) -> bool {
        self.max_real() > 0.0
    }
    /// The non-neutral mode with the largest real part (the least stable
    /// one), if any mode is not neutral.
    pub fn least_stable(&self) -> Option<&Mode> {
        least_stable_of(&self.modes)
    }
    /// Largest real part over the non-neutral modes [1/s] (`-inf` if all are neutral).
    pub fn max_real(&self) -> f64 {
        self.least_stable().map(|m| m.eigenvalue.re).unwrap_or(f64::NEG_INFINITY)
    }
}

/// One eigenvalue of A(v) with `Im(lambda) >= 0` on the speed grid, without
/// a shape (the grid keeps eigenvalues only; module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Root {
    /// `lambda = sigma + i omega` [1/s].
    pub eigenvalue: Complex64,
    /// Damped frequency `omega / 2 pi` [Hz]; 0 for a real eigenvalue.
    pub frequency_hz: f64,
    /// `zeta = -sigma / |lambda|` [-]; negative when unstable.
    pub damping_ratio: f64,
    /// Neutral by [`StabilityCriterion::is_neutral`] (undamped or rigid).
    pub neutral: bool,
    /// Index of this eigenvalue in the spectrum's `values`.
    pub index: usize,
}

/// The eigenvalues at one grid speed, and the two least damped
/// oscillatory modes with their shapes and labels.
#[derive(Clone, Debug)]
pub struct GridSpeed {
    /// Speed [m/s].
    pub speed: f64,
    /// Every eigenvalue with `Im >= 0`, sorted by damping ratio, least damped first.
    pub roots: Vec<Root>,
    /// The two least damped non-neutral modes with `Im > 0` (fewer if the
    /// spectrum has fewer), least damped first, with shape and label.
    pub least_damped: Vec<Mode>,
    /// `max|lambda|` over all eigenvalues [1/s], the scale of the
    /// rigid-mode test.
    pub scale: f64,
}

impl GridSpeed {
    /// Whether some non-neutral eigenvalue is growing (`Re > 0`).
    pub fn unstable(&self) -> bool {
        self.max_real() > 0.0
    }
    /// The non-neutral eigenvalue with the largest real part, if any is not neutral.
    pub fn least_stable(&self) -> Option<&Root> {
        least_stable_of(&self.roots)
    }
    /// Largest real part over the non-neutral eigenvalues [1/s] (`-inf` if all are neutral).
    pub fn max_real(&self) -> f64 {
        self.least_stable().map(|r| r.eigenvalue.re).unwrap_or(f64::NEG_INFINITY)
    }
}

/// The state matrix A(v) of the model at speed `v` [m/s] and its matrices.
fn state_at(asm: &Assembler, params: &[f64], v: f64) -> Result<(DMatrix<f64>, Matrices), StabilityError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(StabilityError::BadSpeed(v));
    }
    let mats = asm.evaluate(params, Some(v))?;
    let (a, _) = state_matrix(&mats).map(|a| (a, ())).map_err(|e| StabilityError::Damped { speed: v, source: e })?;
    Ok((a, mats))
}

/// The labelled modes (Im >= 0) of a spectrum and its right eigenvectors.
fn point(
    asm: &Assembler,
    mats: &Matrices,
    v: f64,
    crit: &StabilityCriterion,
    values: &[Complex64],
    vectors: &DMatrix<Complex64>,
) -> SpeedPoint {
    let scale = spectral_scale(values);
    let damped = damped::modes_of(values, vectors, mats.m.nrows());
    let shapes: Vec<DVector<Complex64>> = damped.iter().map(|(_, dm)| dm.shape.clone()).collect();
    let labels = modal::label_complex_modes(&asm.model, &mats.m, &shapes);
    let mut modes: Vec<Mode> = damped
        .into_iter()
        .zip(labels)
        .map(|((i, dm), label)| Mode {
            eigenvalue: dm.eigenvalue,
            frequency_hz: dm.frequency_hz,
            damping_ratio: dm.damping_ratio,
            label,
            neutral: crit.is_neutral(dm.eigenvalue, scale),
            shape: dm.shape,
            index: i,
        })
        .collect();
    modes.sort_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio));
    SpeedPoint { speed: v, modes, scale }
}

/// Every damped mode at speed `v` [m/s] (right eigenvectors only: a
/// defective state matrix is no error here), with the eigen-decomposition
/// and the matrices. For any model, with or without creep.
pub fn modes_at(
    asm: &Assembler,
    params: &[f64],
    v: f64,
    crit: &StabilityCriterion,
) -> Result<(SpeedPoint, damped::Eigen, Matrices), StabilityError> {
    let (a, mats) = state_at(asm, params, v)?;
    let e = damped::right_eigen(&a).map_err(|e| StabilityError::Damped { speed: v, source: e })?;
    Ok((point(asm, &mats, v, crit, &e.values, &e.vectors), e, mats))
}

/// Damped modes at speed `v` [m/s] with the full decomposition (left
/// eigenvectors, `V^-1`) and the matrices, for sensitivities.
pub fn analyse(
    asm: &Assembler,
    params: &[f64],
    v: f64,
) -> Result<(SpeedPoint, Decomposition, Matrices), StabilityError> {
    let (a, mats) = state_at(asm, params, v)?;
    let dec = damped::eigen(&a).map_err(|e| StabilityError::Damped { speed: v, source: e })?;
    let p = point(asm, &mats, v, &StabilityCriterion::default(), &dec.values, &dec.vectors);
    Ok((p, dec, mats))
}

/// What the sweep found (the first unstable interval).
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Stable below, unstable above `speed` [m/s], known to within
    /// `bracket` (the final bisection interval).
    Critical {
        /// Midpoint of the final bracket [m/s].
        speed: f64,
        /// The final bracket [m/s].
        bracket: (f64, f64),
    },
    /// Stable at every speed of the grid, up to this one [m/s].
    StableUpTo(f64),
    /// Already unstable at the lowest speed of the grid [m/s].
    UnstableFrom(f64),
}

/// One end of an unstable interval found by bisection.
#[derive(Clone, Debug)]
pub struct Crossing {
    /// Midpoint of the final bracket [m/s].
    pub speed: f64,
    /// The final bracket [m/s], ascending.
    pub bracket: (f64, f64),
    /// The crossing mode at the unstable end of the bracket.
    pub mode: Mode,
    /// The unstable end of the bracket [m/s], where `mode` was computed.
    pub mode_speed: f64,
    /// How the bracket was narrowed: by following the crossing mode, or by
    /// the fallback (and why).
    pub narrowing: Narrowing,
}

/// A speed range in which the model is unstable.
#[derive(Clone, Debug)]
pub struct UnstableInterval {
    /// The onset; `None` when already unstable at the lowest grid speed.
    pub from: Option<Crossing>,
    /// Where it is stable again; `None` when still unstable at the highest.
    pub to: Option<Crossing>,
}

/// The 2n eigenvalues followed from speed to speed (module documentation).
#[derive(Clone, Debug, Default)]
pub struct Tracks {
    /// `values[s][b]`: branch b at grid speed s [1/s].
    pub values: Vec<Vec<Complex64>>,
    /// One label per branch: its label at the first grid speed.
    pub labels: Vec<String>,
    /// Branch assignments (one branch, one step) that were ambiguous by
    /// eigenvalue continuity and decided by the MAC of the shapes
    /// (module documentation).
    pub shape_checks: usize,
    /// Grid speeds at which every eigenvector was computed for the
    /// tracking (more than [`FULL_FROM`] of the branches ambiguous in one
    /// step, or an inverse-iteration vector failed its residual check).
    pub full_decompositions: usize,
}

/// Root locus over a speed grid, the unstable intervals and the critical speed.
#[derive(Clone, Debug)]
pub struct StabilityResult {
    /// One point per grid speed, ascending.
    pub points: Vec<GridSpeed>,
    /// Every unstable interval, ascending.
    pub intervals: Vec<UnstableInterval>,
    /// The first interval summarised.
    pub verdict: Verdict,
    /// The hunting mode: at the unstable end of the first onset's bracket
    /// for `Critical`, at the lowest speed for `UnstableFrom`.
    pub hunting: Option<Mode>,
    /// The speed at which `hunting` was computed [m/s].
    pub hunting_speed: Option<f64>,
    /// The tracked eigenvalues on the grid.
    pub tracks: Tracks,
    /// The criterion and tolerances used.
    pub criterion: StabilityCriterion,
}

impl StabilityResult {
    /// Critical speed [m/s] (the first onset), if the sweep found one.
    pub fn critical_speed(&self) -> Option<f64> {
        match self.verdict {
            Verdict::Critical { speed, .. } => Some(speed),
            _ => None,
        }
    }
    /// Width of the final bisection bracket asked for [m/s].
    pub fn speed_tolerance(&self) -> f64 {
        self.criterion.speed_tolerance
    }
    /// Every crossing (onsets and offsets), in ascending speed.
    pub fn crossings(&self) -> impl Iterator<Item = &Crossing> {
        self.intervals.iter().flat_map(|i| i.from.iter().chain(i.to.iter()))
    }
    /// Crossings whose bracket was narrowed by the fallback
    /// ([`Narrowing::Fallback`]) rather than by following the crossing mode.
    pub fn fallbacks(&self) -> usize {
        self.crossings().filter(|c| matches!(c.narrowing, Narrowing::Fallback { .. })).count()
    }
}

/// Refuses a model without creep where a critical speed is required (its
/// damped modes do not depend on v; `root_locus` accepts it and reports them).
pub fn require_creep(model: &crate::model::Model) -> Result<(), StabilityError> {
    if model.has_creep() {
        Ok(())
    } else {
        Err(StabilityError::NoCreep(model.name.clone()))
    }
}

/// Checks a speed grid [m/s]: non-empty, every speed finite and > 0.
/// Returns it sorted ascending without duplicates.
pub fn check_grid(speeds: &[f64]) -> Result<Vec<f64>, StabilityError> {
    if speeds.is_empty() {
        return Err(StabilityError::EmptyGrid);
    }
    if let Some(&v) = speeds.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(StabilityError::BadSpeed(v));
    }
    let mut s = speeds.to_vec();
    s.sort_by(f64::total_cmp);
    s.dedup();
    Ok(s)
}

/// The eigenvalue of `values` nearest to `target` (for following a mode
/// between nearby speeds or parameter values).
pub fn nearest_eigenvalue(values: &[Complex64], target: Complex64) -> Option<usize> {
    values.iter().enumerate().min_by(|a, b| (a.1 - target).norm().total_cmp(&(b.1 - target).norm())).map(|(i, _)| i)
}

/// Index of the eigenvalue a crossing follows: the non-neutral one with
/// `Im >= 0` of largest real part (the first in `values` on ties).
fn crossing_mode(crit: &StabilityCriterion, values: &[Complex64]) -> Option<usize> {
    let scale = spectral_scale(values);
    let mut best: Option<usize> = None;
    for (i, l) in values.iter().enumerate() {
        if l.im < 0.0 || crit.is_neutral(*l, scale) {
            continue;
        }
        if best.is_none_or(|b| l.re > values[b].re) {
            best = Some(i);
        }
    }
    best
}

/// How one crossing was narrowed (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub enum Narrowing {
    /// The crossing mode was followed by Newton's method on its eigenpair
    /// ([`crate::linalg::eigen::newton_eigenpair`]) and the final bracket
    /// checked by eigenvalue computations at its ends.
    Tracked {
        /// Newton steps taken (LU factorisations of the shifted state matrix).
        newton_steps: usize,
        /// Eigenvalue computations of the check (0-2: an end that is still
        /// a grid speed is already known).
        decompositions: usize,
    },
    /// Following the mode failed or was ambiguous, so the bracket was
    /// narrowed with all eigenvalues at every step (the bisection by
    /// decompositions).
    Fallback {
        /// Why the mode could not be followed.
        reason: String,
        /// Eigenvalue computations spent by the fallback.
        decompositions: usize,
    },
}

/// A narrowed bracket: its ends, the crossing mode's eigenvalue (from the
/// eigenvalue computation) at the unstable end, and how it was narrowed.
struct Narrowed {
    stable: f64,
    unstable: f64,
    track: Complex64,
    narrowing: Narrowing,
}

/// Narrows a bracket between a stable and an unstable speed to the
/// crossing (module documentation): the crossing mode of the eigenvalues
/// `unstable_values` at `unstable` is followed by Newton's method on its
/// eigenpair ([`follow`]); when that fails or is ambiguous, by eigenvalue
/// computations at every step ([`bisect`]). `stable_values` are the
/// eigenvalues at `stable`. Both the root locus and [`critical_speed`] call
/// this with the same values, so they give the same crossing to the bit.
fn narrow(
    asm: &Assembler,
    params: &[f64],
    crit: &StabilityCriterion,
    (stable, unstable): (f64, f64),
    stable_values: &[Complex64],
    unstable_values: &[Complex64],
) -> Result<Narrowed, StabilityError> {
    let track = match crossing_mode(crit, unstable_values) {
        Some(i) => unstable_values[i],
        None => crit.least_stable(unstable_values).map(|i| unstable_values[i]).unwrap_or_default(),
    };
    match follow(asm, params, crit, (stable, unstable), track, stable_values, unstable_values)? {
        Ok(n) => Ok(n),
        Err(reason) => bisect(asm, params, crit, stable, unstable, track, stable_values, reason),
    }
}

/// The next speed of a bracket `[stable, unstable]` (either order): regula
/// falsi on g with the Anderson-Björck safeguards of [`bisect`], or the
/// midpoint; `None` when the midpoint is no longer representable between
/// the ends.
fn next_speed(
    crit: &StabilityCriterion,
    stable: f64,
    unstable: f64,
    g: Option<(f64, f64)>,
    slow: usize,
) -> Option<f64> {
    let width = (unstable - stable).abs();
    let mid = 0.5 * (stable + unstable);
    if mid == stable || mid == unstable {
        return None;
    }
    let mut x = mid;
    if let (Some((gs, gu)), true) = (g, slow < 4) {
        let rf = stable + (unstable - stable) * (gs / (gs - gu));
        let target = crit.speed_tolerance.max(crit.ulps_floor * f64::EPSILON * stable.abs().max(unstable.abs()));
        let inset = (0.499 * target).min(0.25 * width);
        let (lo, hi) = (stable.min(unstable) + inset, stable.max(unstable) - inset);
        if rf.is_finite() && lo < hi {
            x = rf.clamp(lo, hi);
        }
    }
    if x == stable || x == unstable {
        x = mid;
    }
    Some(x)
}

/// The distance from `values[k]` to the nearest other eigenvalue of `values`.
fn gap(values: &[Complex64], k: usize) -> f64 {
    values
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != k)
        .map(|(_, l)| (l - values[k]).norm())
        .fold(f64::INFINITY, f64::min)
}

/// How far a Newton eigenvalue may lie from the decomposition's: 1e-6 of
/// `|lambda| + 1e-3 max|lambda|`. Both are backward stable to about 1e-12
/// `||A||_F` (the residual tolerance), which moves an eigenvalue of
/// condition number kappa by kappa times that; 1e-6 leaves room for kappa
/// up to 1e4-1e6 and still tells one eigenvalue from its neighbours.
fn matches(newton: Complex64, qr: Complex64, values: &[Complex64]) -> bool {
    (newton - qr).norm() <= 1e-6 * (newton.norm() + 1e-3 * spectral_scale(values))
}

/// The eigenvalues of A(v) (no vectors).
fn eigenvalues_at(asm: &Assembler, params: &[f64], v: f64) -> Result<Vec<Complex64>, StabilityError> {
    let (a, _) = state_at(asm, params, v)?;
    damped::eigenvalues(&a).map_err(|e| StabilityError::Damped { speed: v, source: e })
}

/// Newton's method on the crossing mode's eigenpair at speed `v` from the
/// eigenvalue `shift` and the vector `start` ([`newton_eigenpair`]); the
/// steps are added to `steps`. `Ok(Err(reason))` when it did not converge.
fn pair_at(
    asm: &Assembler,
    params: &[f64],
    v: f64,
    shift: Complex64,
    start: Option<&[Complex64]>,
    steps: &mut usize,
) -> Result<Result<Eigenpair, String>, StabilityError> {
    let (a, _) = state_at(asm, params, v)?;
    let tol = EigenOptions::default().residual_tolerance;
    Ok(match newton_eigenpair(&a, asm.model.ndof(), shift, start, tol) {
        Ok(p) => {
            *steps += p.steps;
            Ok(p)
        }
        Err(e) => {
            *steps += NEWTON_STEPS;
            Err(format!("at {:.4} km/h: {e}", v * 3.6))
        }
    })
}

/// The bracket narrowed by following the crossing mode with Newton's
/// method (module documentation): the eigenvector at the unstable end by
/// inverse iteration from `track`, then at each new speed one Newton solve
/// from the eigenvalue interpolated between the ends and the eigenvector
/// of the nearer end, the next speed by [`next_speed`]. The mode is
/// ambiguous when Newton lands farther from the prediction than half the
/// gap between the crossing mode and its nearest neighbour at the grid
/// ends. The final bracket is checked by eigenvalue computations: stable at
/// its stable end, the followed eigenvalue present with `Re > 0` at its
/// unstable end. `Ok(Err(reason))` asks for the fallback.
fn follow(
    asm: &Assembler,
    params: &[f64],
    crit: &StabilityCriterion,
    (stable, unstable): (f64, f64),
    track: Complex64,
    stable_values: &[Complex64],
    unstable_values: &[Complex64],
) -> Result<Result<Narrowed, String>, StabilityError> {
    let mut steps = 0;
    let kmh = |v: f64| v * 3.6;
    let pu = match pair_at(asm, params, unstable, track, None, &mut steps)? {
        Ok(p) => p,
        Err(r) => return Ok(Err(format!("the crossing mode's eigenvector {r}"))),
    };
    if !matches(pu.value, track, unstable_values) {
        return Ok(Err(format!(
            "inverse iteration from {track} at {:.4} km/h reached another eigenvalue, {}",
            kmh(unstable),
            pu.value
        )));
    }
    let ti = nearest_eigenvalue(unstable_values, track).unwrap_or(0);
    let si = nearest_eigenvalue(stable_values, track);
    let gap = gap(unstable_values, ti).min(si.map_or(f64::INFINITY, |i| gap(stable_values, i)));
    let (mut s, mut u) = (stable, unstable);
    let mut lam_s: Option<Complex64> = si.map(|i| stable_values[i]);
    let mut g_stable: Option<f64> = lam_s.map(|l| l.re).filter(|g| *g <= 0.0);
    let (mut lam_u, mut x_u) = (pu.value, pu.vector);
    let mut x_s: Option<Vec<Complex64>> = None;
    let mut g_unstable = lam_u.re;
    let mut last_unstable: Option<bool> = None;
    let (mut halvings, mut slow) = (0, 0);
    while !crit.narrow(s, u) && halvings < crit.max_bisections {
        halvings += 1;
        let width = (u - s).abs();
        let Some(x) = next_speed(crit, s, u, g_stable.map(|gs| (gs, g_unstable)), slow) else { break };
        let pred = match lam_s {
            Some(ls) => ls + (lam_u - ls) * ((x - s) / (u - s)),
            None => lam_u,
        };
        let start = match &x_s {
            Some(xs) if (x - s).abs() < (x - u).abs() => xs.as_slice(),
            _ => x_u.as_slice(),
        };
        let p = match pair_at(asm, params, x, pred, Some(start), &mut steps)? {
            Ok(p) => p,
            Err(r) => return Ok(Err(format!("the crossing mode {r}"))),
        };
        if (p.value - pred).norm() > 0.5 * gap {
            return Ok(Err(format!(
                "the crossing mode is ambiguous at {:.4} km/h: Newton reached {}, {:.2e} 1/s from the predicted {pred}, \
                 more than half the gap to its nearest neighbour ({:.2e} 1/s)",
                kmh(x),
                p.value,
                (p.value - pred).norm(),
                gap
            )));
        }
        let f = p.value;
        if f.re > 0.0 {
            if last_unstable == Some(true) {
                g_stable = g_stable.map(|g| g * anderson_bjorck(f.re, g_unstable));
            }
            u = x;
            lam_u = f;
            x_u = p.vector;
            g_unstable = f.re;
            last_unstable = Some(true);
        } else {
            if last_unstable == Some(false) {
                g_unstable *= match g_stable {
                    Some(old) => anderson_bjorck(f.re, old),
                    None => 0.5,
                };
            }
            s = x;
            lam_s = Some(f);
            x_s = Some(p.vector);
            g_stable = Some(f.re);
            last_unstable = Some(false);
        }
        slow = if (u - s).abs() <= 0.5 * width { 0 } else { slow + 1 };
    }
    let mut decompositions = 0;
    if s != stable {
        let vs = eigenvalues_at(asm, params, s)?;
        decompositions += 1;
        if crit.unstable(&vs) {
            return Ok(Err(format!(
                "another mode is unstable at the stable end of the final bracket, {:.4} km/h",
                kmh(s)
            )));
        }
    }
    let track = if u != unstable {
        let vu = eigenvalues_at(asm, params, u)?;
        decompositions += 1;
        match nearest_eigenvalue(&vu, lam_u).map(|j| vu[j]) {
            Some(l) if matches(lam_u, l, &vu) && l.re > 0.0 => l,
            other => {
                return Ok(Err(format!(
                    "the eigenvalues at the unstable end of the final bracket, {:.4} km/h, do not confirm the followed \
                     one {lam_u} (nearest: {other:?})",
                    kmh(u)
                )))
            }
        }
    } else {
        track
    };
    Ok(Ok(Narrowed {
        stable: s,
        unstable: u,
        track,
        narrowing: Narrowing::Tracked { newton_steps: steps, decompositions },
    }))
}

/// The fallback of [`narrow`]: the bracket narrowed by eigenvalue
/// computations at every step, following the mode that is unstable at
/// `unstable` (starting with `track`) by the nearest eigenvalue;
/// `stable_values` are the eigenvalues at `stable`.
///
/// The followed mode's real part `g(v)` is smooth in v and changes sign in
/// the bracket, so the next speed is regula falsi with the Anderson-Björck
/// modification (N. Anderson and Å. Björck, BIT 13, 1973: when the same
/// end is replaced twice in a row, the value kept at the other end is
/// scaled by `1 - g_new / g_replaced`, or halved if that is not positive),
/// which converges superlinearly instead of gaining one bit per eigenvalue
/// computation. For a 20 km/h grid step and the default 0.001 km/h (15
/// halvings) it takes 2 computations when g is linear, 4-7 on average for
/// model functions `g` whose slope varies by up to a factor of ten over
/// the bracket (simulated). It stays a bracketing method, with two
/// safeguards: the point is kept at least half the target width inside
/// the bracket (so the step that lands next to the crossing also closes
/// the bracket), and a plain halving is taken after four steps in a row
/// that did not halve the bracket, while g is unknown at the stable end,
/// or when the instability moved to another mode. [`follow`] takes its
/// speeds by the same rule ([`next_speed`]).
#[allow(clippy::too_many_arguments)]
fn bisect(
    asm: &Assembler,
    params: &[f64],
    crit: &StabilityCriterion,
    mut stable: f64,
    mut unstable: f64,
    mut track: Complex64,
    stable_values: &[Complex64],
    reason: String,
) -> Result<Narrowed, StabilityError> {
    let mut halvings = 0;
    let mut decompositions = 0;
    // g at the two ends (Illinois-scaled); at the stable end from the
    // eigenvalues computed there, `None` until known.
    let mut g_unstable = track.re;
    let mut g_stable: Option<f64> =
        nearest_eigenvalue(stable_values, track).map(|i| stable_values[i].re).filter(|g| *g <= 0.0);
    // Which end the last step moved (true: the unstable one), and how many
    // steps in a row did not halve the bracket.
    let mut last_unstable: Option<bool> = None;
    let mut slow = 0;
    while !crit.narrow(stable, unstable) && halvings < crit.max_bisections {
        halvings += 1;
        let width = (unstable - stable).abs();
        let Some(x) = next_speed(crit, stable, unstable, g_stable.map(|gs| (gs, g_unstable)), slow) else { break };
        let values = eigenvalues_at(asm, params, x)?;
        decompositions += 1;
        let followed = nearest_eigenvalue(&values, track).map(|i| values[i]);
        match followed {
            Some(f) if f.re > 0.0 => {
                if last_unstable == Some(true) {
                    g_stable = g_stable.map(|g| g * anderson_bjorck(f.re, g_unstable));
                }
                unstable = x;
                track = f;
                g_unstable = f.re;
                last_unstable = Some(true);
            }
            _ if crit.unstable(&values) => {
                // Another mode is unstable here: follow it, bisect until
                // its g is known at both ends.
                unstable = x;
                if let Some(i) = crit.least_stable(&values) {
                    track = values[i];
                }
                g_unstable = track.re;
                g_stable = None;
                last_unstable = Some(true);
            }
            _ => {
                let g = followed.map(|f| f.re);
                if last_unstable == Some(false) {
                    g_unstable *= match (g, g_stable) {
                        (Some(g), Some(old)) => anderson_bjorck(g, old),
                        _ => 0.5,
                    };
                }
                stable = x;
                g_stable = g;
                last_unstable = Some(false);
            }
        }
        slow = if (unstable - stable).abs() <= 0.5 * width { 0 } else { slow + 1 };
    }
    Ok(Narrowed { stable, unstable, track, narrowing: Narrowing::Fallback { reason, decompositions } })
}

/// The crossing of a bracket with its hunting mode (the full decomposition
/// with vectors and labels at the unstable end of the final bracket).
fn crossing(
    asm: &Assembler,
    params: &[f64],
    crit: &StabilityCriterion,
    ends: (f64, f64),
    stable_values: &[Complex64],
    unstable_values: &[Complex64],
) -> Result<Crossing, StabilityError> {
    let nr = narrow(asm, params, crit, ends, stable_values, unstable_values)?;
    let (p, _, _) = modes_at(asm, params, nr.unstable, crit)?;
    let track = nr.track;
    let mode = p
        .modes
        .iter()
        .min_by(|a, b| {
            let d = |m: &Mode| (m.eigenvalue - track).norm().min((m.eigenvalue.conj() - track).norm());
            d(a).total_cmp(&d(b))
        })
        .cloned()
        .ok_or(StabilityError::EmptyGrid)?;
    let bracket = (nr.stable.min(nr.unstable), nr.stable.max(nr.unstable));
    Ok(Crossing {
        speed: 0.5 * (bracket.0 + bracket.1),
        bracket,
        mode,
        mode_speed: nr.unstable,
        narrowing: nr.narrowing,
    })
}

/// The Anderson-Björck factor for the value kept at a bracket end when the
/// other end was replaced twice in a row: `1 - g_new / g_old`, or 1/2 when
/// that is not positive (or not a number).
fn anderson_bjorck(g_new: f64, g_old: f64) -> f64 {
    let m = 1.0 - g_new / g_old;
    if m > 0.0 {
        m
    } else {
        0.5
    }
}

/// `MAC(a, b) = |a^H b|^2 / (|a|^2 |b|^2)` of two displacement shapes.
fn mac(a: &[Complex64], b: &[Complex64]) -> f64 {
    let ab: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        ab.norm_sqr() / (aa * bb)
    }
}

/// Candidates per ambiguous branch whose MAC is computed: the nearest in
/// predicted eigenvalue (the MAC of all pairs costs `4 n^3` and dominated
/// the sweep of an 8-coach train).
const CANDIDATES: usize = 8;

/// Eigenvalue continuity alone assigns a branch when its nearest
/// eigenvalue is at most this fraction of the distance to the nearest
/// other (distinct) one (module documentation).
pub const CONTINUITY_RATIO: f64 = 0.25;

/// When the shape checks of one step need more distinct eigenvectors at a
/// speed than this fraction of its eigenvalues, all of them are computed
/// there (one full decomposition) instead of one inverse iteration each:
/// at 68-272 states one vector costs 1/30-1/50 of the eigenvalues, the
/// full decomposition 2.1-2.6 times them (benches/eigen.rs, `eigen_trains`).
pub const FULL_FROM: f64 = 0.25;

/// Eigenvalues closer than this, relative to `|lambda|`, form one cluster
/// (module documentation): the nearly repeated modes of identical coaches,
/// bogies and wheelsets. Within a cluster, branches are assigned by
/// eigenvalue continuity alone, which moves a tracked damping ratio by at
/// most this much against an assignment by shapes.
pub const CLUSTER: f64 = 1e-4;

/// The closeness of a predicted eigenvalue `p` and an eigenvalue `w`,
/// `1 - |p - w| / (|p| + |w|)` (1 when both are 0), given their moduli.
fn closeness(p: Complex64, w: Complex64, p_abs: f64, w_abs: f64) -> f64 {
    let den = p_abs + w_abs;
    if den > 0.0 {
        1.0 - cabs(p - w) / den
    } else {
        1.0
    }
}

/// The [`CANDIDATES`] eigenvalues of highest closeness to `p` (ties to the
/// lower index), in that order.
fn candidates(p: Complex64, values: &[Complex64], value_abs: &[f64]) -> Vec<usize> {
    let pa = cabs(p);
    let mut near: Vec<(f64, usize)> =
        values.iter().zip(value_abs).enumerate().map(|(j, (&w, &wa))| (closeness(p, w, pa, wa), j)).collect();
    let by_closeness = |x: &(f64, usize), y: &(f64, usize)| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1));
    let k = CANDIDATES.min(near.len());
    if k == 0 {
        return Vec::new();
    }
    if k < near.len() {
        near.select_nth_unstable_by(k - 1, by_closeness);
    }
    near.truncate(k);
    near.sort_by(by_closeness);
    near.into_iter().map(|(_, j)| j).collect()
}

/// Every branch scored by shape against its [`candidates`]: the tracking
/// when every vector of both speeds is known.
pub fn by_shape(pred: &[Complex64], values: &[Complex64]) -> Vec<Continuation> {
    let value_abs: Vec<f64> = values.iter().map(|&z| cabs(z)).collect();
    pred.iter().map(|&p| Continuation::Shapes(candidates(p, values, &value_abs))).collect()
}

/// How one branch is continued to the next speed ([`track_plan`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Continuation {
    /// By eigenvalue continuity: one of these eigenvalues (the cluster of
    /// the nearest to the prediction), the nearest first.
    Continuity(Vec<usize>),
    /// Ambiguous: these candidates, scored by shape (MAC) and closeness.
    Shapes(Vec<usize>),
}

/// How each branch is continued (module documentation). A branch is
/// ambiguous when the nearest eigenvalue to its prediction `pred[b]` is
/// not [`CONTINUITY_RATIO`] times nearer than the nearest one outside its
/// [`CLUSTER`], or when more branches than the cluster has members want
/// that cluster; its candidates are then its [`candidates`].
pub fn track_plan(pred: &[Complex64], values: &[Complex64]) -> Vec<Continuation> {
    let value_abs: Vec<f64> = values.iter().map(|&z| cabs(z)).collect();
    let tied = |i: usize, j: usize| cabs(values[i] - values[j]) <= CLUSTER * value_abs[i].max(value_abs[j]);
    // The lowest index of each eigenvalue's cluster.
    let rep: Vec<usize> = (0..values.len()).map(|j| (0..=j).find(|&i| tied(i, j)).unwrap_or(j)).collect();
    let mut copies = vec![0usize; values.len()];
    for &r in &rep {
        copies[r] += 1;
    }
    let mut wanted = vec![0usize; values.len()];
    let mut nearest = vec![usize::MAX; pred.len()];
    let mut dist: Vec<Vec<f64>> = Vec::with_capacity(pred.len());
    let mut clear = vec![false; pred.len()];
    for (b, &p) in pred.iter().enumerate() {
        let d: Vec<f64> = values.iter().map(|&w| cabs(p - w)).collect();
        if let Some(j1) = (0..values.len()).min_by(|&x, &y| d[x].total_cmp(&d[y]).then(x.cmp(&y))) {
            let d2 = (0..values.len()).filter(|&j| rep[j] != rep[j1]).map(|j| d[j]).fold(f64::INFINITY, f64::min);
            clear[b] = d[j1] <= CONTINUITY_RATIO * d2;
            nearest[b] = j1;
            wanted[rep[j1]] += 1;
        }
        dist.push(d);
    }
    (0..pred.len())
        .map(|b| {
            let j1 = nearest[b];
            let d = &dist[b];
            let by_distance = |x: &usize, y: &usize| d[*x].total_cmp(&d[*y]).then(x.cmp(y));
            if j1 != usize::MAX && clear[b] && wanted[rep[j1]] <= copies[rep[j1]] {
                let mut c: Vec<usize> = (0..values.len()).filter(|&j| rep[j] == rep[j1]).collect();
                c.sort_by(by_distance);
                return Continuation::Continuity(c);
            }
            Continuation::Shapes(candidates(pred[b], values, &value_abs))
        })
        .collect()
}

/// Assigns the eigenvalues `values` of the next speed to the branches,
/// whose predicted eigenvalues are `pred`, by the `plan` of [`track_plan`]
/// (module documentation). A branch continued by continuity scores the
/// members of its cluster by `1 + closeness`, ahead of every other pair; an
/// ambiguous one scores its candidates by `mac(b, j)` times the closeness.
/// The pairs are taken greedily by decreasing score; equal scores go to the
/// lower branch index, then to the lower eigenvalue index. A branch left
/// without one (all taken) gets the closest remaining eigenvalue. Returns,
/// per branch, the index into `values`, and how many branches were left
/// without a pair.
pub fn assign_branches<E>(
    pred: &[Complex64],
    values: &[Complex64],
    plan: &[Continuation],
    mac: &mut dyn FnMut(usize, usize) -> Result<f64, E>,
) -> Result<(Vec<usize>, usize), E> {
    let nb = pred.len();
    // |lambda| once per eigenvalue and the fast modulus: libm's hypot in
    // the all-pairs closeness was 4 % of a fine grid on a 272-state train.
    let pred_abs: Vec<f64> = pred.iter().map(|&z| cabs(z)).collect();
    let value_abs: Vec<f64> = values.iter().map(|&z| cabs(z)).collect();
    let closeness = |b: usize, j: usize| closeness(pred[b], values[j], pred_abs[b], value_abs[j]);
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(nb * 2);
    for (b, how) in plan.iter().enumerate().take(nb) {
        match how {
            Continuation::Shapes(list) => {
                for &j in list {
                    pairs.push((mac(b, j)? * closeness(b, j), b, j));
                }
            }
            Continuation::Continuity(list) => pairs.extend(list.iter().map(|&j| (1.0 + closeness(b, j), b, j))),
        }
    }
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut out = vec![usize::MAX; nb];
    let mut taken = vec![false; values.len()];
    for (_, b, j) in pairs {
        if out[b] == usize::MAX && !taken[j] {
            out[b] = j;
            taken[j] = true;
        }
    }
    let mut left = 0;
    for (b, slot) in out.iter_mut().enumerate() {
        if *slot == usize::MAX {
            left += 1;
            let j = (0..values.len())
                .filter(|&j| !taken[j])
                .max_by(|&x, &y| closeness(b, x).total_cmp(&closeness(b, y)).then(y.cmp(&x)));
            if let Some(j) = j {
                *slot = j;
                taken[j] = true;
            }
        }
    }
    Ok((out, left))
}

/// Displacement parts (first n rows) of the columns of V.
fn shapes(vectors: &DMatrix<Complex64>, n: usize) -> Vec<Vec<Complex64>> {
    vectors.column_iter().map(|c| c.rows(0, n).iter().copied().collect()).collect()
}

/// The eigenvectors of one grid speed, computed as the tracking asks for
/// them: by inverse iteration on the kept Hessenberg form, or all at once
/// by the full decomposition (the first speed, many ambiguous branches, or
/// a vector that failed its residual check).
struct GridShapes {
    speed: f64,
    n: usize,
    a: DMatrix<f64>,
    spectrum: Option<Spectrum>,
    cache: std::collections::HashMap<usize, Vec<Complex64>>,
    full: Option<Vec<Vec<Complex64>>>,
    /// Whether `full` was computed for the tracking (not for the first speed).
    computed_full: bool,
}

impl GridShapes {
    /// Every shape by the full decomposition, if not yet.
    fn make_full(&mut self) -> Result<(), StabilityError> {
        if self.full.is_none() {
            let e =
                damped::right_eigen(&self.a).map_err(|e| StabilityError::Damped { speed: self.speed, source: e })?;
            self.full = Some(shapes(&e.vectors, self.n));
            self.computed_full = true;
        }
        Ok(())
    }

    /// The displacement part of eigenvector `k` (not normalised: the MAC
    /// does not need it).
    fn shape(&mut self, k: usize) -> Result<&[Complex64], StabilityError> {
        if self.full.is_none() && !self.cache.contains_key(&k) {
            let v = match &self.spectrum {
                Some(sp) => sp.vector(&self.a, k, &EigenOptions::default()).ok(),
                None => None,
            };
            match v {
                Some(v) => {
                    self.cache.insert(k, v[..self.n].to_vec());
                }
                None => self.make_full()?,
            }
        }
        match &self.full {
            Some(f) => Ok(&f[k]),
            None => Ok(&self.cache[&k]),
        }
    }
}

/// One grid speed of the root locus: its eigenvalues (in Schur order), the
/// two least damped modes, the source of further shapes and, at the first
/// speed, the label of every eigenvalue and the least stable mode.
struct GridPoint {
    point: GridSpeed,
    values: Vec<Complex64>,
    shapes: GridShapes,
    first: Option<(Vec<String>, Option<Mode>)>,
}

/// The roots of a spectrum (`Im >= 0`, least damped first), as
/// [`damped::modes_of`] orders and computes them.
fn roots(values: &[Complex64], crit: &StabilityCriterion, scale: f64) -> Vec<Root> {
    let mut roots: Vec<Root> = values
        .iter()
        .enumerate()
        .filter(|(_, l)| l.im >= 0.0)
        .map(|(index, &l)| {
            let (frequency_hz, damping_ratio) = damped::frequency_and_damping(l);
            Root { eigenvalue: l, frequency_hz, damping_ratio, neutral: crit.is_neutral(l, scale), index }
        })
        .collect();
    roots.sort_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio));
    roots
}

/// How many modes per grid speed carry a shape and a label.
const LEAST_DAMPED: usize = 2;

fn grid_point(
    asm: &Assembler,
    params: &[f64],
    v: f64,
    crit: &StabilityCriterion,
    first: bool,
    full: bool,
) -> Result<GridPoint, StabilityError> {
    let n = asm.model.ndof();
    let (a, mats) = state_at(asm, params, v)?;
    let damped_err = |e: damped::DampedError| StabilityError::Damped { speed: v, source: e };
    // Every vector: at the first speed for the branches' labels, else
    // because the tracking needs most of them (root_locus).
    let (values, spectrum, all) = if first || full {
        let e = damped::right_eigen(&a).map_err(damped_err)?;
        (e.values, None, Some(shapes(&e.vectors, n)))
    } else {
        let sp = spectrum(&a, &EigenOptions::default()).map_err(|e| damped_err(e.into()))?;
        (sp.values.clone(), Some(sp), None)
    };
    let scale = spectral_scale(&values);
    let roots = roots(&values, crit, scale);
    // The displacement part (at least) of the right eigenvector of
    // eigenvalue k: from the decomposition, or by inverse iteration on the
    // spectrum's Hessenberg form.
    let vector = |k: usize, all: &Option<Vec<Vec<Complex64>>>| -> Option<Vec<Complex64>> {
        match (all, &spectrum) {
            (Some(all), _) => Some(all[k].clone()),
            (None, Some(sp)) => sp.vector(&a, k, &EigenOptions::default()).ok(),
            (None, None) => None,
        }
    };
    let mut chosen: Vec<&Root> =
        roots.iter().filter(|m| !m.neutral && m.eigenvalue.im > 0.0).take(LEAST_DAMPED).collect();
    let first_stable = if first { least_stable_of(&roots) } else { None };
    chosen.extend(first_stable);
    let mut vectors = Vec::with_capacity(chosen.len());
    for r in &chosen {
        match vector(r.index, &all) {
            Some(x) => vectors.push(x),
            None => {
                // A vector that failed its residual check: the full decomposition's.
                let e = damped::right_eigen(&a).map_err(damped_err)?;
                vectors = chosen.iter().map(|r| e.vectors.column(r.index).iter().copied().collect()).collect();
                break;
            }
        }
    }
    let sh: Vec<DVector<Complex64>> = vectors.iter().map(|x| damped::displacement_shape(x, n)).collect();
    let labels = modal::label_complex_modes(&asm.model, &mats.m, &sh);
    let mut modes: Vec<Mode> = chosen
        .iter()
        .zip(sh)
        .zip(labels)
        .map(|((r, shape), label)| Mode {
            eigenvalue: r.eigenvalue,
            frequency_hz: r.frequency_hz,
            damping_ratio: r.damping_ratio,
            label,
            shape,
            neutral: r.neutral,
            index: r.index,
        })
        .collect();
    let first = if first {
        let least_stable = first_stable.and(modes.pop());
        let sh: Vec<DVector<Complex64>> = all.iter().flatten().map(|s| DVector::from_column_slice(s)).collect();
        Some((modal::label_complex_modes(&asm.model, &mats.m, &sh), least_stable))
    } else {
        None
    };
    let shapes = GridShapes {
        speed: v,
        n,
        a,
        computed_full: all.is_some() && first.is_none(),
        spectrum,
        cache: Default::default(),
        full: all,
    };
    Ok(GridPoint { point: GridSpeed { speed: v, roots, least_damped: modes, scale }, values, shapes, first })
}

/// Damped modes on a speed grid [m/s], every unstable interval and the
/// critical speed, by the criterion `crit` (module documentation). Any
/// model, with or without creep (without, A does not depend on v). The
/// grid speeds are computed in parallel on rayon's current pool, in
/// chunks of a few speeds per thread (eigenvalues only, and the shapes of
/// the two least damped modes); the tracking then runs through them in
/// order, computing the shapes it needs, and the crossings are narrowed in
/// parallel. `progress` is called after each chunk with (done, total).
pub fn root_locus(
    asm: &Assembler,
    params: &[f64],
    speeds: &[f64],
    crit: &StabilityCriterion,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<StabilityResult, StabilityError> {
    crit.check()?;
    let grid = check_grid(speeds)?;
    let mut points = Vec::with_capacity(grid.len());
    let mut values: Vec<Vec<Complex64>> = Vec::with_capacity(grid.len());
    let mut tracks = Tracks::default();
    // The previous speed's shapes and, per branch, its eigenvalue's index there.
    let mut prev: Option<GridShapes> = None;
    let mut prev_index: Vec<usize> = Vec::new();
    let mut least_stable_first: Option<Mode> = None;
    let chunk = (4 * rayon::current_num_threads()).max(8);
    // Whether the chunk's speeds are decomposed with every eigenvector: when
    // most steps of the previous chunk needed them (a coarse grid).
    let mut full = false;
    // Chunks: the first speed alone, then two speeds decomposed in full (the
    // first step with a linear prediction checks continuity against the
    // shapes and decides how the next chunk is decomposed), then `chunk`
    // speeds at a time.
    let mut bounds = vec![0, 1.min(grid.len()), 3.min(grid.len())];
    while bounds[bounds.len() - 1] < grid.len() {
        let last = bounds[bounds.len() - 1];
        bounds.push((last + chunk).min(grid.len()));
    }
    bounds.dedup();
    for range in bounds.windows(2) {
        let (start, block) = (range[0], &grid[range[0]..range[1]]);
        let done: Vec<Result<GridPoint, StabilityError>> = block
            .par_iter()
            .enumerate()
            .map(|(k, &v)| grid_point(asm, params, v, crit, start + k == 0, full || start == 1))
            .collect();
        // Steps of this chunk with a linear prediction, and how many of them
        // needed every vector at one of their speeds.
        let (mut steps, mut over_cap, mut disagree) = (0, 0, 0);
        for (k, gp) in done.into_iter().enumerate() {
            let s = start + k;
            let v = grid[s];
            let GridPoint { point, values: w, mut shapes, first } = gp?;
            if let Some((labels, least_stable)) = first {
                // Branch order: by |lambda|, then +Im before -Im.
                let mut order: Vec<usize> = (0..w.len()).collect();
                order.sort_by(|&i, &j| {
                    let (a, b) = (w[i], w[j]);
                    a.norm().total_cmp(&b.norm()).then(b.im.total_cmp(&a.im)).then(i.cmp(&j))
                });
                tracks.labels = order.iter().map(|&i| labels.get(i).cloned().unwrap_or_default()).collect();
                tracks.values.push(order.iter().map(|&i| w[i]).collect());
                prev_index = order;
                least_stable_first = least_stable;
            } else {
                let last = &tracks.values[s - 1];
                let pred: Vec<Complex64> = if s >= 2 {
                    let before = &tracks.values[s - 2];
                    let r = (v - grid[s - 1]) / (grid[s - 1] - grid[s - 2]);
                    last.iter().zip(before).map(|(l, b)| l + (l - b) * r).collect()
                } else {
                    last.clone()
                };
                let mut plan = track_plan(&pred, &w);
                // Distinct shapes the checks need at the two speeds.
                let mut need_prev: Vec<usize> = Vec::new();
                let mut need: Vec<usize> = Vec::new();
                for (b, c) in plan.iter().enumerate() {
                    if let Continuation::Shapes(list) = c {
                        need_prev.push(prev_index[b]);
                        need.extend_from_slice(list);
                    }
                }
                need_prev.sort_unstable();
                need_prev.dedup();
                need.sort_unstable();
                need.dedup();
                let before = prev.as_mut().ok_or(StabilityError::EmptyGrid)?;
                let cap = FULL_FROM * w.len() as f64;
                if s >= 2 {
                    steps += 1;
                    if need_prev.len() as f64 > cap || need.len() as f64 > cap {
                        over_cap += 1;
                    }
                }
                if need_prev.len() as f64 > cap {
                    before.make_full()?;
                }
                if need.len() as f64 > cap {
                    shapes.make_full()?;
                }
                let both_full = before.full.is_some() && shapes.full.is_some();
                let mut score = |b: usize, j: usize| -> Result<f64, StabilityError> {
                    let u = before.shape(prev_index[b])?;
                    Ok(mac(u, shapes.shape(j)?))
                };
                let idx = if both_full {
                    // Every shape known: each branch scored by shape. At the
                    // chunk's last step, would continuity have assigned it
                    // alike (beyond a cluster)? If not, the next chunk is
                    // decomposed in full.
                    let shaped = by_shape(&pred, &w);
                    let idx = assign_branches(&pred, &w, &shaped, &mut score)?.0;
                    if s >= 2 && s + 1 == range[1] {
                        let cont = assign_branches(&pred, &w, &plan, &mut score)?.0;
                        let same = |i: usize, j: usize| cabs(w[i] - w[j]) <= CLUSTER * cabs(w[i]).max(cabs(w[j]));
                        if cont.iter().zip(&idx).any(|(&i, &j)| !same(i, j)) {
                            disagree += 1;
                        }
                    }
                    plan = shaped;
                    idx
                } else {
                    let (idx, left) = assign_branches(&pred, &w, &plan, &mut score)?;
                    if left == 0 {
                        idx
                    } else {
                        // A branch found no eigenvalue of its own: the step
                        // again with every shape.
                        before.make_full()?;
                        shapes.make_full()?;
                        plan = by_shape(&pred, &w);
                        let mut score = |b: usize, j: usize| -> Result<f64, StabilityError> {
                            let u = before.shape(prev_index[b])?;
                            Ok(mac(u, shapes.shape(j)?))
                        };
                        assign_branches(&pred, &w, &plan, &mut score)?.0
                    }
                };
                tracks.shape_checks += plan.iter().filter(|c| matches!(c, Continuation::Shapes(_))).count();
                tracks.values.push(idx.iter().map(|&j| w[j]).collect());
                prev_index = idx;
            }
            if let Some(old) = prev.replace(shapes) {
                tracks.full_decompositions += old.computed_full as usize;
            }
            points.push(point);
            values.push(w);
        }
        if steps > 0 {
            full = 2 * over_cap >= steps || disagree > 0;
        }
        progress(points.len(), grid.len());
    }
    if let Some(last) = prev {
        tracks.full_decompositions += last.computed_full as usize;
    }
    // Every change of the verdict between neighbouring grid speeds.
    let unstable: Vec<bool> = values.iter().map(|w| crit.unstable(w)).collect();
    let changes: Vec<usize> = (1..grid.len()).filter(|&s| unstable[s] != unstable[s - 1]).collect();
    let crossings: Vec<Result<Crossing, StabilityError>> = changes
        .par_iter()
        .map(|&s| {
            let (st, un) = if unstable[s] { (s - 1, s) } else { (s, s - 1) };
            crossing(asm, params, crit, (grid[st], grid[un]), &values[st], &values[un])
        })
        .collect();
    let mut intervals: Vec<UnstableInterval> = Vec::new();
    if unstable[0] {
        intervals.push(UnstableInterval { from: None, to: None });
    }
    for (&s, c) in changes.iter().zip(crossings) {
        let c = c?;
        if unstable[s] {
            intervals.push(UnstableInterval { from: Some(c), to: None });
        } else if let Some(last) = intervals.last_mut() {
            last.to = Some(c);
        }
    }
    let (verdict, hunting, hunting_speed) = match intervals.first() {
        None => (Verdict::StableUpTo(grid[grid.len() - 1]), None, None),
        Some(UnstableInterval { from: None, .. }) => {
            (Verdict::UnstableFrom(grid[0]), least_stable_first, Some(grid[0]))
        }
        Some(UnstableInterval { from: Some(c), .. }) => {
            (Verdict::Critical { speed: c.speed, bracket: c.bracket }, Some(c.mode.clone()), Some(c.mode_speed))
        }
    };
    Ok(StabilityResult { points, intervals, verdict, hunting, hunting_speed, tracks, criterion: crit.clone() })
}

/// The first onset of instability on a grid ([`critical_speed`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalSpeed {
    /// The verdict, as [`StabilityResult::verdict`] of the same grid.
    pub verdict: Verdict,
    /// The crossing mode's eigenvalue (`Im >= 0`) at the unstable end of
    /// the final bracket for `Critical`; the least stable one at the lowest
    /// speed for `UnstableFrom` [1/s].
    pub hunting_eigenvalue: Option<Complex64>,
    /// The speed of `hunting_eigenvalue` [m/s].
    pub hunting_speed: Option<f64>,
    /// How the onset's bracket was narrowed (`Critical` only).
    pub narrowing: Option<Narrowing>,
    /// Grid speeds whose eigenvalues were computed (the lowest up to the
    /// first unstable one).
    pub grid_speeds: usize,
}

impl CriticalSpeed {
    /// The critical speed [m/s], if the grid has an onset.
    pub fn speed(&self) -> Option<f64> {
        match self.verdict {
            Verdict::Critical { speed, .. } => Some(speed),
            _ => None,
        }
    }
    /// Damped frequency of the hunting mode, `Im(lambda) / 2 pi` [Hz].
    pub fn hunting_frequency_hz(&self) -> Option<f64> {
        self.hunting_eigenvalue.map(|l| l.im.abs() / (2.0 * std::f64::consts::PI))
    }
}

/// The critical speed alone, at the cost of the crossing (module
/// documentation): the grid speeds in ascending order with eigenvalues only,
/// up to the first unstable one, then that bracket narrowed as
/// [`root_locus`] narrows it. No eigenvectors on the grid, no labels, no
/// tracking, and nothing above the onset. The verdict, the critical speed
/// and the hunting frequency are those of [`root_locus`] on the same grid,
/// to the bit (the eigenvalue-only QR gives the same eigenvalues as the
/// decomposition with vectors: the same arithmetic on the active block;
/// tested), except where the root locus fails at a speed this never
/// computes.
pub fn critical_speed(
    asm: &Assembler,
    params: &[f64],
    speeds: &[f64],
    crit: &StabilityCriterion,
) -> Result<CriticalSpeed, StabilityError> {
    crit.check()?;
    let grid = check_grid(speeds)?;
    let mut prev: Option<(f64, Vec<Complex64>)> = None;
    for (s, &v) in grid.iter().enumerate() {
        let values = eigenvalues_at(asm, params, v)?;
        if !crit.unstable(&values) {
            prev = Some((v, values));
            continue;
        }
        let grid_speeds = s + 1;
        let Some((vs, stable_values)) = prev else {
            let hunting = crossing_mode(crit, &values).map(|i| values[i]);
            return Ok(CriticalSpeed {
                verdict: Verdict::UnstableFrom(v),
                hunting_eigenvalue: hunting,
                hunting_speed: Some(v),
                narrowing: None,
                grid_speeds,
            });
        };
        let nr = narrow(asm, params, crit, (vs, v), &stable_values, &values)?;
        let bracket = (nr.stable.min(nr.unstable), nr.stable.max(nr.unstable));
        let h = nr.track;
        return Ok(CriticalSpeed {
            verdict: Verdict::Critical { speed: 0.5 * (bracket.0 + bracket.1), bracket },
            hunting_eigenvalue: Some(if h.im < 0.0 { h.conj() } else { h }),
            hunting_speed: Some(nr.unstable),
            narrowing: Some(nr.narrowing),
            grid_speeds,
        });
    }
    Ok(CriticalSpeed {
        verdict: Verdict::StableUpTo(grid[grid.len() - 1]),
        hunting_eigenvalue: None,
        hunting_speed: None,
        narrowing: None,
        grid_speeds: grid.len(),
    })
}

/// `A(v)` of a set of matrices, internal states included (the stability
/// module's state construction; [`damped::state_matrix_with`]).
pub fn state_matrix(mats: &Matrices) -> Result<DMatrix<f64>, DampedError> {
    damped::state_matrix_with(&mats.m, &mats.c(), &mats.k(), &mats.internal).map(|(a, _)| a)
}
