//! Undamped natural modes: the generalized symmetric eigenproblem
//! `K phi = omega^2 M phi` of (M, K_suspension), with mass-normalized shapes
//! (`Phi^T M Phi = I`), rigid-body detection and energy-based labels.
//!
//! Method: Cholesky `M = L L^T`, the standard problem
//! `(L^-1 K L^-T) x = omega^2 x` by symmetric QR (nalgebra `SymmetricEigen`),
//! then `phi = L^-T x`.

use crate::model::{DofKind, Model};
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, DimDiff, DimSub, OMatrix, OVector, SMatrix, U1};
use num_complex::Complex64;
use std::fmt;

/// A mode is rigid when `|omega^2| < RIGID_TOLERANCE * max |omega^2|`: with
/// f64 round-off near 1e-16 relative, a true zero eigenvalue comes out far
/// below this, while the threshold is still some 0.01 Hz for the coach. A
/// mode with `omega^2 <= -RIGID_TOLERANCE * max |omega^2|` is statically
/// unstable (a negative stiffness wins): it diverges as `e^{sqrt(-omega^2) t}`.
pub const RIGID_TOLERANCE: f64 = 1e-8;

/// Errors of the undamped modal analysis.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModalError {
    /// Cholesky of M failed: some active DOF has no positive mass or inertia.
    #[error(
        "the mass matrix is not positive definite (Cholesky failed): every active DOF needs a positive mass or inertia"
    )]
    MassNotPositiveDefinite,
    /// M and K differ in size (`M n x n`, `K m x m`: n, m).
    #[error("matrix sizes differ: M is {0}x{0}, K is {1}x{1}")]
    Size(usize, usize),
    /// K holds a NaN or infinity.
    #[error("the stiffness matrix holds a non-finite entry")]
    NonFinite,
}

/// Natural modes sorted by omega^2 (statically unstable ones first).
#[derive(Clone, Debug)]
pub struct NaturalModes {
    /// Eigenvalues omega^2 [rad^2/s^2]; rigid ones are set to exactly 0,
    /// statically unstable ones are negative.
    pub omega2: Vec<f64>,
    /// Columns are mass-normalized mode shapes, in the model's DOF order.
    pub shapes: DMatrix<f64>,
    /// Rigid-body modes (omega^2 = 0 within [`RIGID_TOLERANCE`]).
    pub rigid: Vec<bool>,
    /// Statically unstable modes (omega^2 < 0 beyond [`RIGID_TOLERANCE`]).
    pub unstable: Vec<bool>,
}

impl NaturalModes {
    /// Number of modes (= number of DOFs).
    pub fn len(&self) -> usize {
        self.omega2.len()
    }
    /// Whether there are no modes (a model without DOFs).
    pub fn is_empty(&self) -> bool {
        self.omega2.is_empty()
    }
    /// Natural frequency [Hz] of mode `i`; 0 for a rigid and for a
    /// statically unstable mode (see [`NaturalModes::imaginary_frequency_hz`]).
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.omega2[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }
    /// Natural frequencies `f = sqrt(omega^2) / 2 pi` [Hz] of all modes, ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.frequency_hz(i)).collect()
    }
    /// `sqrt(-omega^2) / 2 pi` [Hz] of a statically unstable mode (its
    /// frequency is `i` times this; the motion grows as `e^{2 pi f t}`),
    /// `None` for any other mode.
    pub fn imaginary_frequency_hz(&self, i: usize) -> Option<f64> {
        self.unstable[i].then(|| (-self.omega2[i]).sqrt() / (2.0 * std::f64::consts::PI))
    }
    /// Number of rigid-body modes.
    pub fn rigid_count(&self) -> usize {
        self.rigid.iter().filter(|r| **r).count()
    }
    /// Number of statically unstable modes.
    pub fn unstable_count(&self) -> usize {
        self.unstable.iter().filter(|r| **r).count()
    }
    /// Modes without a real natural frequency (rigid or statically
    /// unstable): those a comparison with published frequencies skips.
    pub fn without_frequency(&self) -> Vec<bool> {
        self.rigid.iter().zip(&self.unstable).map(|(r, u)| *r || *u).collect()
    }
}

/// Solves `K phi = omega^2 M phi` for symmetric K and symmetric positive
/// definite M (both are symmetrized first, to remove round-off asymmetry).
pub fn natural_modes(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<NaturalModes, ModalError> {
    let n = m.nrows();
    if k.nrows() != n || k.ncols() != n || m.ncols() != n {
        return Err(ModalError::Size(n, k.nrows()));
    }
    let (omega2, shapes, rigid, unstable) = modes_generic::<nalgebra::Dyn>(m, k)?;
    Ok(NaturalModes {
        omega2: omega2.iter().copied().collect(),
        shapes,
        rigid: rigid.iter().copied().collect(),
        unstable: unstable.iter().copied().collect(),
    })
}

/// Natural modes of a fixed-size model: the same computation as
/// [`natural_modes`], on the stack.
#[derive(Clone, Debug)]
pub struct FixedModes<const N: usize> {
    /// Eigenvalues omega^2 [rad^2/s^2], ascending; rigid ones exactly 0,
    /// statically unstable ones negative.
    pub omega2: [f64; N],
    /// Columns are mass-normalized mode shapes, in the model's DOF order.
    pub shapes: SMatrix<f64, N, N>,
    /// Whether each mode is a rigid-body mode (`|omega^2| < RIGID_TOLERANCE max |omega^2|`).
    pub rigid: [bool; N],
    /// Statically unstable modes (omega^2 < 0).
    pub unstable: [bool; N],
}

impl<const N: usize> FixedModes<N> {
    /// Natural frequency [Hz] of mode `i`.
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.omega2[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }
    /// Natural frequencies `f = sqrt(omega^2) / 2 pi` [Hz] of all modes, ascending.
    pub fn frequencies_hz(&self) -> [f64; N] {
        std::array::from_fn(|i| self.frequency_hz(i))
    }
}

/// [`natural_modes`] for statically sized matrices (no heap allocation).
pub fn natural_modes_fixed<const N: usize>(
    m: &SMatrix<f64, N, N>,
    k: &SMatrix<f64, N, N>,
) -> Result<FixedModes<N>, ModalError>
where
    Const<N>: DimSub<U1>,
    DefaultAllocator: Allocator<DimDiff<Const<N>, U1>>,
{
    let (omega2, shapes, rigid, unstable) = modes_generic::<Const<N>>(m, k)?;
    Ok(FixedModes {
        omega2: std::array::from_fn(|i| omega2[i]),
        shapes,
        rigid: std::array::from_fn(|i| rigid[i]),
        unstable: std::array::from_fn(|i| unstable[i]),
    })
}

/// omega^2 (ascending), mass-normalized shapes, rigid and unstable flags.
type ModeParts<D> = (OVector<f64, D>, OMatrix<f64, D, D>, OVector<bool, D>, OVector<bool, D>);

/// The one implementation behind [`natural_modes`] and
/// [`natural_modes_fixed`], generic over the nalgebra dimension.
fn modes_generic<D>(m: &OMatrix<f64, D, D>, k: &OMatrix<f64, D, D>) -> Result<ModeParts<D>, ModalError>
where
    D: Dim + DimSub<U1>,
    DefaultAllocator: Allocator<D, D> + Allocator<D> + Allocator<DimDiff<D, U1>>,
{
    if k.iter().any(|x| !x.is_finite()) {
        return Err(ModalError::NonFinite);
    }
    let (d, _) = m.shape_generic();
    let n = m.nrows();
    let ms = (m + m.transpose()) * 0.5;
    let ks = (k + k.transpose()) * 0.5;
    let chol = ms.cholesky().ok_or(ModalError::MassNotPositiveDefinite)?;
    let l = chol.l();
    // A = L^-1 K L^-T, by two triangular solves.
    let y = l.solve_lower_triangular(&ks).ok_or(ModalError::MassNotPositiveDefinite)?;
    let a = l.solve_lower_triangular(&y.transpose()).ok_or(ModalError::MassNotPositiveDefinite)?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: OVector<usize, D> = OVector::from_fn_generic(d, U1, |i, _| i);
    order.as_mut_slice().sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lt = l.transpose();
    let mut shapes: OMatrix<f64, D, D> = OMatrix::zeros_generic(d, d);
    let mut omega2: OVector<f64, D> = OVector::zeros_generic(d, U1);
    let mut rigid: OVector<bool, D> = OVector::from_element_generic(d, U1, false);
    let mut unstable: OVector<bool, D> = OVector::from_element_generic(d, U1, false);
    let max = eig.eigenvalues.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for c in 0..n {
        let i = order[c];
        let x = eig.eigenvectors.column(i).into_owned();
        let phi = lt.solve_upper_triangular(&x).unwrap_or(x);
        shapes.set_column(c, &phi);
        let w2 = eig.eigenvalues[i];
        let is_rigid = w2.abs() < RIGID_TOLERANCE * max;
        rigid[c] = is_rigid;
        unstable[c] = w2 < 0.0 && !is_rigid;
        omega2[c] = if is_rigid { 0.0 } else { w2 };
    }
    Ok((omega2, shapes, rigid, unstable))
}

/// Largest relative eigen residual `||K phi - omega^2 M phi|| / (||K|| ||phi||)`.
pub fn max_residual(m: &DMatrix<f64>, k: &DMatrix<f64>, modes: &NaturalModes) -> f64 {
    let kn = k.norm().max(f64::MIN_POSITIVE);
    (0..modes.len())
        .map(|i| {
            let phi = modes.shapes.column(i);
            let r = k * phi - m * phi * modes.omega2[i];
            r.norm() / (kn * phi.norm())
        })
        .fold(0.0, f64::max)
}

/// Kinetic-energy share of each DOF in mode shape `phi` (sums to 1), for a
/// diagonal or general M: `e_i = phi_i (M phi)_i / phi^T M phi`.
pub fn energy_fractions(m: &DMatrix<f64>, phi: &DVector<f64>) -> Vec<f64> {
    let mphi = m * phi;
    let total: f64 = phi.dot(&mphi);
    (0..phi.len()).map(|i| if total > 0.0 { (phi[i] * mphi[i] / total).max(0.0) } else { 0.0 }).collect()
}

/// A label from the DOFs that hold most of the kinetic energy: DOFs are
/// taken in decreasing share, each with at least 10 %, until 80 % is
/// covered (at most 4), and grouped by body: "car lateral + roll".
pub fn label_mode(model: &Model, m: &DMatrix<f64>, phi: &DVector<f64>) -> String {
    label_from_fractions(model, &energy_fractions(m, phi))
}

/// Kinetic-energy share of each DOF in a complex (damped) mode shape
/// `phi` (sums to 1): `e_i = Re(conj(phi_i) (M phi)_i) / phi^H M phi`,
/// which is `|phi_i|^2 m_ii / sum_j |phi_j|^2 m_jj` for a diagonal M. It is
/// the time-averaged share of the kinetic energy of the motion
/// `q(t) = Re(phi e^{lambda t})` for an oscillatory mode.
pub fn complex_energy_fractions(m: &DMatrix<f64>, phi: &DVector<Complex64>) -> Vec<f64> {
    // M phi with the real M as it is, skipping its zeros (a complex copy of
    // M per mode and the dense product were most of the labelling cost of a
    // 136-DOF train, whose M is block diagonal); the sums run in the same
    // order as the complex product did, and a zero adds nothing.
    let n = phi.len();
    let mut mphi = vec![Complex64::new(0.0, 0.0); n];
    for (j, p) in phi.iter().enumerate() {
        for (o, &mij) in mphi.iter_mut().zip(m.column(j).iter()) {
            if mij != 0.0 {
                *o += Complex64::new(mij * p.re, mij * p.im);
            }
        }
    }
    shares(phi.as_slice(), &mphi)
}

/// The kinetic-energy shares `Re(conj(phi_i) (M phi)_i) / phi^H M phi` of
/// a shape and its product with M ([`complex_energy_fractions`]).
fn shares(phi: &[Complex64], mphi: &[Complex64]) -> Vec<f64> {
    let total: f64 = phi.iter().zip(mphi).map(|(a, b)| (a.conj() * b).re).sum();
    phi.iter().zip(mphi).map(|(p, mp)| if total > 0.0 { ((p.conj() * mp).re / total).max(0.0) } else { 0.0 }).collect()
}

/// [`label_complex_mode`] of every shape of `shapes` at once: the products
/// `M phi` of all of them as two real matrix products (real and imaginary
/// parts; nalgebra's gemm), instead of one sparse loop per shape, which
/// was a tenth of a root locus of the eight-coach train. For a diagonal M
/// the products are the same to the bit.
pub fn label_complex_modes(model: &Model, m: &DMatrix<f64>, shapes: &[DVector<Complex64>]) -> Vec<String> {
    let (n, k) = (m.nrows(), shapes.len());
    let re = DMatrix::from_fn(n, k, |i, j| shapes[j][i].re);
    let im = DMatrix::from_fn(n, k, |i, j| shapes[j][i].im);
    let (mre, mim) = (m * &re, m * &im);
    (0..k)
        .map(|j| {
            let mphi: Vec<Complex64> = (0..n).map(|i| Complex64::new(mre[(i, j)], mim[(i, j)])).collect();
            label_from_fractions(model, &shares(shapes[j].as_slice(), &mphi))
        })
        .collect()
}

/// A label for a complex (damped) mode shape from its kinetic-energy
/// shares ([`complex_energy_fractions`]), with the rule of [`label_mode`].
pub fn label_complex_mode(model: &Model, m: &DMatrix<f64>, phi: &DVector<Complex64>) -> String {
    label_from_fractions(model, &complex_energy_fractions(m, phi))
}

/// The labelling rule shared by real and complex shapes: DOFs in
/// decreasing share `e`, each with at least 10 %, until 80 % is covered (at
/// most 4), grouped by body.
pub fn label_from_fractions(model: &Model, e: &[f64]) -> String {
    let mut idx: Vec<usize> = (0..e.len()).collect();
    idx.sort_by(|&a, &b| e[b].total_cmp(&e[a]));
    let mut chosen = Vec::new();
    let mut cum = 0.0;
    for &i in &idx {
        if chosen.len() >= 4 || (cum >= 0.8 && !chosen.is_empty()) || (e[i] < 0.1 && !chosen.is_empty()) {
            break;
        }
        chosen.push(i);
        cum += e[i];
    }
    let mut groups: Vec<(usize, Vec<DofKind>)> = Vec::new();
    for i in chosen {
        let d = model.dofs[i];
        match groups.iter_mut().find(|g| g.0 == d.body) {
            Some(g) => g.1.push(d.kind),
            None => groups.push((d.body, vec![d.kind])),
        }
    }
    groups
        .iter()
        .map(|(b, kinds)| {
            format!("{} {}", model.bodies[*b].label, kinds.iter().map(|k| k.word()).collect::<Vec<_>>().join(" + "))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Motions of the whole vehicle as one rigid body, in generalized
/// coordinates: translations along x, y, z and rotations about the frame
/// axes through the origin. Used to name rigid-body modes.
fn whole_vehicle_motions(model: &Model, params: &[f64]) -> Vec<(&'static str, DVector<f64>)> {
    let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
    let cg: Vec<[f64; 3]> = model
        .bodies
        .iter()
        .map(|b| {
            let c = |i: usize| b.cg[i].eval(&lookup).unwrap_or(0.0);
            [c(0), c(1), c(2)]
        })
        .collect();
    let names = [
        "whole-vehicle longitudinal translation",
        "whole-vehicle lateral translation",
        "whole-vehicle vertical translation",
        "whole-vehicle roll",
        "whole-vehicle pitch",
        "whole-vehicle yaw",
    ];
    let mut out = Vec::new();
    for (a, name) in names.iter().enumerate() {
        let mut q = DVector::zeros(model.ndof());
        for (i, d) in model.dofs.iter().enumerate() {
            let r = cg[d.body];
            // Unit whole-vehicle motion a: translation along a (a < 3) or
            // rotation about a - 3 about the origin, seen at this body's cg.
            q[i] = match (a < 3, d.kind.is_rotation()) {
                (true, false) => f64::from(u8::from(d.kind.axis() == a)),
                (true, true) => 0.0,
                (false, true) => f64::from(u8::from(d.kind.axis() == a - 3)),
                (false, false) => rail_model::kinematics::rotation_lever(a - 3, d.kind.axis(), &r).unwrap_or(0.0),
            };
        }
        if q.norm() > 0.0 {
            out.push((*name, q));
        }
    }
    out
}

/// Modes with labels, the rigid-body subspace re-expressed in named
/// whole-vehicle motions where those are free.
#[derive(Clone, Debug)]
pub struct LabelledModes {
    /// The natural modes (rigid subspace re-expressed where possible).
    pub modes: NaturalModes,
    /// One label per mode: its dominant DOFs by kinetic-energy share ([`label_from_fractions`]), or a named rigid-body motion.
    pub labels: Vec<String>,
}

impl fmt::Display for LabelledModes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for i in 0..self.modes.len() {
            match self.modes.imaginary_frequency_hz(i) {
                Some(fi) => writeln!(f, "{:>3}  {:>9.4}i Hz  {}", i + 1, fi, self.labels[i])?,
                None => writeln!(f, "{:>3}  {:>10.4} Hz  {}", i + 1, self.modes.frequency_hz(i), self.labels[i])?,
            }
        }
        Ok(())
    }
}

/// Natural modes of a model's (M, K_suspension) with labels.
///
/// Rigid-body modes share the eigenvalue 0, so any basis of their subspace
/// is a valid set of shapes. The basis returned puts first the
/// whole-vehicle rigid motions that cost no strain energy (named as such),
/// then M-orthonormal complements labelled by their energy ("mechanisms",
/// e.g. a bogie yawing with its wheelsets where nothing restrains it).
pub fn labelled_modes(
    model: &Model,
    params: &[f64],
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<LabelledModes, ModalError> {
    let mut modes = natural_modes(m, k)?;
    let n = modes.len();
    let rigid_idx: Vec<usize> = (0..n).filter(|&i| modes.rigid[i]).collect();
    let mut labels: Vec<String> = (0..n)
        .map(|i| {
            let l = label_mode(model, m, &modes.shapes.column(i).into_owned());
            if modes.unstable[i] {
                format!("statically unstable: {l}")
            } else {
                l
            }
        })
        .collect();
    if !rigid_idx.is_empty() {
        let z: Vec<DVector<f64>> = rigid_idx.iter().map(|&i| modes.shapes.column(i).into_owned()).collect();
        let mdot = |a: &DVector<f64>, b: &DVector<f64>| a.dot(&(m * b));
        let mut basis: Vec<(Option<&'static str>, DVector<f64>)> = Vec::new();
        let mut candidates: Vec<(Option<&'static str>, DVector<f64>)> =
            whole_vehicle_motions(model, params).into_iter().map(|(nme, q)| (Some(nme), q)).collect();
        candidates.extend(z.iter().map(|q| (None, q.clone())));
        for (name, q) in candidates {
            // Project onto the rigid subspace; keep named motions only if they lie in it.
            let mut p = DVector::zeros(n);
            for zi in &z {
                p += zi * mdot(zi, &q);
            }
            let qn = mdot(&q, &q).sqrt();
            if name.is_some() && (mdot(&(&p - &q), &(&p - &q)).sqrt() > 1e-6 * qn) {
                continue;
            }
            for (_, b) in &basis {
                p -= b * mdot(b, &p);
            }
            let pn = mdot(&p, &p).sqrt();
            if pn > 1e-6 * qn.max(f64::MIN_POSITIVE) && basis.len() < z.len() {
                basis.push((name, p / pn));
            }
        }
        for (slot, (name, q)) in rigid_idx.iter().zip(basis) {
            modes.shapes.set_column(*slot, &q);
            labels[*slot] = match name {
                Some(nme) => format!("rigid: {nme}"),
                None => format!("rigid: {} (mechanism)", label_mode(model, m, &q)),
            };
        }
    }
    Ok(LabelledModes { modes, labels })
}

/// Labels of the motions that neither stiffness nor damping resists: the
/// common null space of K and C (at one speed), found as the rigid modes of
/// `(M, K^T K / |K|^2 + C^T C / |C|^2)`. Such a motion (a mechanism, e.g.
/// the car body once the secondary lateral stiffness is set to 0) gives the
/// state matrix a defective double eigenvalue 0, on which eigenvector
/// solvers fail; this names it for the error message.
pub fn mechanisms(model: &Model, m: &DMatrix<f64>, k: &DMatrix<f64>, c: &DMatrix<f64>) -> Vec<String> {
    let gram = |x: &DMatrix<f64>| {
        let n2 = x.norm_squared();
        if n2 > 0.0 && n2.is_finite() {
            x.transpose() * x / n2
        } else {
            DMatrix::zeros(x.nrows(), x.ncols())
        }
    };
    let s = gram(k) + gram(c);
    match natural_modes(m, &s) {
        Ok(modes) if modes.rigid_count() < modes.len() => (0..modes.len())
            .filter(|&i| modes.rigid[i])
            .map(|i| label_mode(model, m, &modes.shapes.column(i).into_owned()))
            .collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn two_dof_chain_matches_closed_form() {
        // m1 = m2 = 1, k between them and to ground: omega^2 = k, 3k.
        let m = DMatrix::from_diagonal_element(2, 2, 1.0);
        let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]) * 4.0;
        let modes = natural_modes(&m, &k).expect("modes");
        assert_relative_eq!(modes.omega2[0], 4.0, max_relative = 1e-12);
        assert_relative_eq!(modes.omega2[1], 12.0, max_relative = 1e-12);
        assert!(max_residual(&m, &k, &modes) < 1e-14);
    }

    #[test]
    fn free_pair_has_one_rigid_mode() {
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 3.0]));
        let k = DMatrix::from_row_slice(2, 2, &[5.0, -5.0, -5.0, 5.0]);
        let modes = natural_modes(&m, &k).expect("modes");
        assert_eq!(modes.rigid, vec![true, false]);
        // omega^2 = k (1/m1 + 1/m2)
        assert_relative_eq!(modes.omega2[1], 5.0 * (0.5 + 1.0 / 3.0), max_relative = 1e-12);
    }

    /// A negative spring to ground: omega^2 = k/m < 0 is a statically
    /// unstable mode with the imaginary frequency sqrt(-k/m)/(2 pi), never
    /// rigid (issue 10: `omega2.max(0.0)` printed it as "0 (rigid)").
    #[test]
    fn negative_stiffness_is_statically_unstable_not_rigid() {
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 1.0]));
        let k = DMatrix::from_diagonal(&DVector::from_vec(vec![-8.0, 9.0]));
        let modes = natural_modes(&m, &k).expect("modes");
        assert_eq!(modes.rigid, vec![false, false]);
        assert_eq!(modes.unstable, vec![true, false]);
        assert_relative_eq!(modes.omega2[0], -4.0, max_relative = 1e-12);
        assert_eq!(modes.frequency_hz(0), 0.0);
        let fi = modes.imaginary_frequency_hz(0).expect("unstable");
        assert_relative_eq!(fi, 2.0 / (2.0 * std::f64::consts::PI), max_relative = 1e-12);
        assert_eq!(modes.imaginary_frequency_hz(1), None);
        assert_eq!(modes.without_frequency(), vec![true, false]);
    }

    #[test]
    fn indefinite_mass_is_an_error() {
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 0.0]));
        let k = DMatrix::identity(2, 2);
        assert_eq!(natural_modes(&m, &k).map(|_| ()), Err(ModalError::MassNotPositiveDefinite));
    }
}
