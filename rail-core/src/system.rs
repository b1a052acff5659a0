//! The system at one speed, [`System`], generic over its sizes: run-time
//! (`Dyn`) for the assembler's path, compile-time (`Const`, alias
//! [`FixedSystem`]) for generated models; the trait every
//! `#[derive(RailModel)]` type implements, and fixed-size solvers generic
//! over it.
//!
//! `N` is the number of DOFs, `NI` the number of track inputs. Equation of
//! motion, as in [`crate::assemble`]:
//!
//! ```text
//! M q'' + C(v) q' + K(v) q = B(v) u + B_rate(v) u'
//! ```
//!
//! with `C = C_susp + C_contact`, `K = K_susp + K_contact`, SI units, `v`
//! the running speed [m/s] (> 0 where creep terms enter, since they divide
//! by it). Matrices from different models have different types when their
//! sizes differ, so mixing them does not compile.

use crate::assemble::Matrices;
use crate::frf::FrfError;
use crate::modal::{self, FixedModes, ModalError};
use crate::model::ModelError;
use crate::response::ResponseError;
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, DimDiff, DimSub, Dyn, OMatrix, SMatrix, U1};
use num_complex::Complex64;

/// A model with compile-time sizes, generated from a model file by
/// `#[derive(RailModel)]` (see `rail_core::codegen`).
pub trait RailModel<const N: usize, const NI: usize> {
    /// All parameters, one `f64` field each; `Default` = the file's values.
    type Params: Default + Clone + std::fmt::Debug;
    /// The model's `[model] name`.
    const MODEL_NAME: &'static str;
    /// `body.dof` names in matrix order.
    const DOF_NAMES: [&'static str; N];
    /// `body.u` names in column order of B.
    const INPUT_NAMES: [&'static str; NI];
    /// Parameter names, in the order of `Model::parameters`.
    fn param_names() -> &'static [&'static str];
    /// The file's values with `--set` style overrides, derived parameters
    /// recomputed (same semantics and errors as the runtime path).
    fn params_with(overrides: &[(&str, f64)]) -> Result<Self::Params, ModelError>;
    /// Parameter values in the order of `Model::parameters` (the runtime path's vector).
    fn param_values(p: &Self::Params) -> Vec<f64>;
    /// M [kg, kg m^2].
    fn mass(p: &Self::Params) -> SMatrix<f64, N, N>;
    /// K_susp [N/m, N m/rad], symmetric.
    fn stiffness_suspension(p: &Self::Params) -> SMatrix<f64, N, N>;
    /// C_susp [N s/m, N m s/rad], symmetric.
    fn damping_suspension(p: &Self::Params) -> SMatrix<f64, N, N>;
    /// K_contact (creep, gravitational) at speed `v` [m/s].
    fn stiffness_contact(p: &Self::Params, v: f64) -> SMatrix<f64, N, N>;
    /// C_contact (creep, proportional to 1/v) at speed `v` [m/s].
    fn damping_contact(p: &Self::Params, v: f64) -> SMatrix<f64, N, N>;
    /// K = K_susp + K_contact at speed `v` [m/s].
    fn stiffness(p: &Self::Params, v: f64) -> SMatrix<f64, N, N>;
    /// C = C_susp + C_contact at speed `v` [m/s].
    fn damping(p: &Self::Params, v: f64) -> SMatrix<f64, N, N>;
    /// B [N/m per m of irregularity].
    fn input(p: &Self::Params, v: f64) -> SMatrix<f64, N, NI>;
    /// B_rate [N s/m per m of irregularity].
    fn input_rate(p: &Self::Params, v: f64) -> SMatrix<f64, N, NI>;

    // In-place variants: each writes only the structurally non-zero entries
    // of its matrix and leaves the others untouched, so the target must hold
    // zeros there (a fresh `SMatrix::zeros()` or an earlier output).
    /// In-place [`Self::mass`].
    fn mass_into(p: &Self::Params, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::stiffness_suspension`].
    fn stiffness_suspension_into(p: &Self::Params, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::damping_suspension`].
    fn damping_suspension_into(p: &Self::Params, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::stiffness_contact`].
    fn stiffness_contact_into(p: &Self::Params, v: f64, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::damping_contact`].
    fn damping_contact_into(p: &Self::Params, v: f64, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::stiffness`].
    fn stiffness_into(p: &Self::Params, v: f64, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::damping`].
    fn damping_into(p: &Self::Params, v: f64, m: &mut SMatrix<f64, N, N>);
    /// In-place [`Self::input`].
    fn input_into(p: &Self::Params, v: f64, m: &mut SMatrix<f64, N, NI>);
    /// In-place [`Self::input_rate`].
    fn input_rate_into(p: &Self::Params, v: f64, m: &mut SMatrix<f64, N, NI>);
}

/// Undamped natural modes of (M, K_susp) of a generated model: Cholesky
/// reduction then symmetric QR, as [`modal::natural_modes`], on the stack.
pub fn natural_modes<Mdl, const N: usize, const NI: usize>(p: &Mdl::Params) -> Result<FixedModes<N>, ModalError>
where
    Mdl: RailModel<N, NI>,
    Const<N>: DimSub<U1>,
    DefaultAllocator: Allocator<DimDiff<Const<N>, U1>>,
{
    modal::natural_modes_fixed(&Mdl::mass(p), &Mdl::stiffness_suspension(p))
}

/// The internal-state blocks and the linear equivalents of a model's
/// suspension elements, evaluated (the numeric form of
/// [`crate::assemble::InternalBlocks`]; docs/suspension.md):
///
/// ```text
/// M q'' + C q' + (K + K_qq) q + K_qz z = B u + B_rate u',    C_zz z' + K_zq q + K_zz z = 0,   K_zq = K_qz^T
/// ```
///
/// Empty (m = 0, no allocation) for a model without internal states.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Internal {
    /// K_qq (n x n; 0 x 0 when m = 0) [N/m, N m/rad].
    pub k_qq: DMatrix<f64>,
    /// K_qz (n x m) [N/m, N, N m].
    pub k_qz: DMatrix<f64>,
    /// K_zz (m x m) [N/m, N m/rad].
    pub k_zz: DMatrix<f64>,
    /// C_zz (m x m) [N s/m, N m s/rad], positive diagonal.
    pub c_zz: DMatrix<f64>,
    /// The linear equivalent (per element, before `count`) each entry of
    /// `Model::elements` entered the matrices with, `None` for a linear
    /// one; the time domain subtracts it again ([`crate::simulate::elements`]).
    pub equivalents: Vec<Option<f64>>,
}

impl Internal {
    /// Number of internal states m.
    pub fn len(&self) -> usize {
        self.k_zz.nrows()
    }

    /// Whether there are no internal states.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The internal states' contribution to the dynamic stiffness at
    /// circular frequency `w` [rad/s], eliminating z from `(K_zz + i w
    /// C_zz) z = -K_zq q`: `K_qq - K_qz (K_zz + i w C_zz)^-1 K_zq` (n x n);
    /// `None` when there are no internal states or the block is singular.
    /// For one Maxwell element `k g g^T - k^2 g g^T / (k + i w c) = g g^T
    /// k i w c / (k + i w c)`, its complex stiffness.
    pub fn dynamic_stiffness(&self, w: f64) -> Option<DMatrix<Complex64>> {
        if self.is_empty() {
            return None;
        }
        let c = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
        let zz =
            DMatrix::from_fn(self.len(), self.len(), |i, j| Complex64::new(self.k_zz[(i, j)], w * self.c_zz[(i, j)]));
        let kqz = c(&self.k_qz);
        let x = zz.lu().solve(&kqz.transpose())?;
        Some(c(&self.k_qq) - kqz * x)
    }
}

/// Matrices of `M q'' + C q' + K q = B u + B_rate u'` at one speed, with
/// `n` DOFs of dimension `N` and `ni` track inputs of dimension `NI`:
/// `System` (= `System<Dyn, Dyn>`, heap matrices) on the runtime path,
/// [`FixedSystem<N, NI>`] (`Const` sizes, stack matrices, no heap
/// allocation) for a generated model. One type, so the sizes are the only
/// difference between the two paths.
#[derive(Clone, Debug, PartialEq)]
pub struct System<N: Dim = Dyn, NI: Dim = Dyn>
where
    DefaultAllocator: Allocator<N, N> + Allocator<N, NI>,
{
    /// Mass matrix M [kg, kg m^2].
    pub m: OMatrix<f64, N, N>,
    /// Damping C = C_susp + C_contact(v) [N s/m, N m s/rad].
    pub c: OMatrix<f64, N, N>,
    /// Stiffness K = K_susp + K_contact(v) [N/m, N m/rad].
    pub k: OMatrix<f64, N, N>,
    /// Input matrix B [N/m per m of irregularity], one column per input.
    pub b: OMatrix<f64, N, NI>,
    /// Rate input matrix B_rate [N s/m per m of irregularity].
    pub b_rate: OMatrix<f64, N, NI>,
    /// The suspension elements' internal-state blocks and linear
    /// equivalents (empty for most models; always for a generated one).
    pub internal: Internal,
}

/// The system of a generated model with `N` DOFs and `NI` inputs at
/// compile-time sizes (the name generated code and users know).
pub type FixedSystem<const N: usize, const NI: usize> = System<Const<N>, Const<NI>>;

/// How a [`System`] of one size solves its receptance: nalgebra's LU
/// ([`crate::frf::receptance`]) at run-time sizes, the stack LU
/// [`receptance_fixed`] at compile-time sizes. Both evaluate the same
/// `Z(w)`, `B + i w B_rate` and finiteness check of [`crate::frf`].
pub trait ReceptanceSolver<NI: Dim>: Dim
where
    DefaultAllocator: Allocator<Self, Self> + Allocator<Self, NI>,
{
    /// `H(f) = (K - w^2 M + i w C)^-1 (B + i w B_rate)` of `sys` at `f_hz` [Hz].
    fn receptance(sys: &System<Self, NI>, f_hz: f64) -> Result<OMatrix<Complex64, Self, NI>, FrfError>;
}

impl ReceptanceSolver<Dyn> for Dyn {
    fn receptance(sys: &System, f_hz: f64) -> Result<DMatrix<Complex64>, FrfError> {
        crate::frf::receptance_internal(&sys.m, &sys.c, &sys.k, &sys.internal, &sys.b, Some(&sys.b_rate), f_hz)
    }
}

impl<const N: usize, const NI: usize> ReceptanceSolver<Const<NI>> for Const<N> {
    fn receptance(sys: &FixedSystem<N, NI>, f_hz: f64) -> Result<SMatrix<Complex64, N, NI>, FrfError> {
        receptance_fixed(&sys.m, &sys.c, &sys.k, &sys.b, &sys.b_rate, f_hz)
    }
}

impl<N: Dim, NI: Dim> System<N, NI>
where
    DefaultAllocator: Allocator<N, N> + Allocator<N, NI>,
{
    /// Number of DOFs n.
    pub fn ndof(&self) -> usize {
        self.m.nrows()
    }

    /// Number of track inputs (columns of B).
    pub fn ninput(&self) -> usize {
        self.b.ncols()
    }

    /// Number of first-order states `2n + m` (m internal states).
    pub fn nstate(&self) -> usize {
        2 * self.ndof() + self.internal.len()
    }

    /// Receptance `H(f) = (K - w^2 M + i w C)^-1 (B + i w B_rate)` [m or
    /// rad per m of input] at `f_hz` [Hz], by the size's [`ReceptanceSolver`].
    pub fn receptance(&self, f_hz: f64) -> Result<OMatrix<Complex64, N, NI>, FrfError>
    where
        N: ReceptanceSolver<NI>,
    {
        N::receptance(self, f_hz)
    }

    /// [`Self::receptance`] at each frequency [Hz].
    pub fn receptance_sweep(&self, f_hz: &[f64]) -> Result<Vec<OMatrix<Complex64, N, NI>>, FrfError>
    where
        N: ReceptanceSolver<NI>,
    {
        f_hz.iter().map(|&f| self.receptance(f)).collect()
    }
}

impl System {
    /// Checks the sizes: M, C, K n x n, B n x ni; a missing B_rate is zero.
    pub fn new(
        m: DMatrix<f64>,
        c: DMatrix<f64>,
        k: DMatrix<f64>,
        b: DMatrix<f64>,
        b_rate: Option<DMatrix<f64>>,
    ) -> Result<System, ResponseError> {
        let n = m.nrows();
        let ni = b.ncols();
        let square = |x: &DMatrix<f64>| x.nrows() == n && x.ncols() == n;
        if !(square(&m) && square(&c) && square(&k) && b.nrows() == n) {
            return Err(ResponseError::Dimension(format!("M, C, K must be {n}x{n} and B {n}xN")));
        }
        let b_rate = b_rate.unwrap_or_else(|| DMatrix::zeros(n, ni));
        if b_rate.nrows() != n || b_rate.ncols() != ni {
            return Err(ResponseError::Dimension(format!("B_rate must be {n}x{ni}")));
        }
        Ok(System { m, c, k, b, b_rate, internal: Internal::default() })
    }

    /// Totals `C = C_susp + C_contact` and `K = K_susp + K_contact` of evaluated matrices.
    pub fn from_matrices(mats: &Matrices) -> System {
        System {
            m: mats.m.clone(),
            c: mats.c(),
            k: mats.k(),
            b: mats.b.clone(),
            b_rate: mats.b_rate.clone(),
            internal: mats.internal.clone(),
        }
    }

    /// Receptances `alpha_i = c^T H e_i` at `f_hz` by one dense complex LU.
    pub fn receptances_dense(&self, c: &DVector<f64>, f_hz: f64) -> Result<Vec<Complex64>, ResponseError> {
        let h = self.receptance(f_hz)?;
        Ok((0..h.ncols()).map(|i| (0..h.nrows()).map(|j| h[(j, i)] * c[j]).sum()).collect())
    }

    /// One receptance over a frequency list: `alpha(f) = c^T H(f) e_input`
    /// [output unit per m of input], by one dense complex LU per frequency
    /// of that input column only.
    pub fn receptance_curve(
        &self,
        c: &DVector<f64>,
        input: usize,
        f_hz: &[f64],
    ) -> Result<Vec<Complex64>, ResponseError> {
        if input >= self.ninput() {
            return Err(ResponseError::Dimension(format!("input {input} of {}", self.ninput())));
        }
        let b = self.b.columns(input, 1).into_owned();
        let br = self.b_rate.columns(input, 1).into_owned();
        f_hz.iter()
            .map(|&f| {
                let h = crate::frf::receptance_internal(&self.m, &self.c, &self.k, &self.internal, &b, Some(&br), f)?;
                Ok((0..h.nrows()).map(|j| h[(j, 0)] * c[j]).sum())
            })
            .collect()
    }
}

impl<const N: usize, const NI: usize> System<Const<N>, Const<NI>> {
    /// Assembles every matrix of `Mdl` at speed `v` [m/s].
    pub fn assemble<Mdl: RailModel<N, NI>>(p: &Mdl::Params, v: f64) -> Self {
        System {
            m: Mdl::mass(p),
            c: Mdl::damping(p, v),
            k: Mdl::stiffness(p, v),
            b: Mdl::input(p, v),
            b_rate: Mdl::input_rate(p, v),
            internal: Internal::default(),
        }
    }

    /// Re-assembles in place at new parameters or speed `v` [m/s], writing
    /// only the structurally non-zero entries. `self` must come from
    /// [`Self::assemble`] with the same model `Mdl` (zeros elsewhere).
    pub fn update<Mdl: RailModel<N, NI>>(&mut self, p: &Mdl::Params, v: f64) {
        Mdl::mass_into(p, &mut self.m);
        Mdl::damping_into(p, v, &mut self.c);
        Mdl::stiffness_into(p, v, &mut self.k);
        Mdl::input_into(p, v, &mut self.b);
        Mdl::input_rate_into(p, v, &mut self.b_rate);
    }

    /// The same matrices on the heap, as the runtime path's [`System`]
    /// (for the solvers written for run-time sizes).
    pub fn to_dynamic(&self) -> System {
        let d = |m: &[f64], r: usize, c: usize| DMatrix::from_column_slice(r, c, m);
        System {
            m: d(self.m.as_slice(), N, N),
            c: d(self.c.as_slice(), N, N),
            k: d(self.k.as_slice(), N, N),
            b: d(self.b.as_slice(), N, NI),
            b_rate: d(self.b_rate.as_slice(), N, NI),
            internal: self.internal.clone(),
        }
    }
}

/// Receptance `H(f) = (K - w^2 M + i w C)^-1 (B + i w B_rate)` [m or rad
/// per m of input] at `f_hz` [Hz], `w = 2 pi f`, for statically sized
/// matrices: the same quantity as [`crate::frf::receptance`], through a complex LU
/// with partial pivoting written for compile-time sizes (row-major arrays
/// on the stack, loops the compiler can unroll, no allocation).
pub fn receptance_fixed<const N: usize, const NI: usize>(
    m: &SMatrix<f64, N, N>,
    c: &SMatrix<f64, N, N>,
    k: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, NI>,
    b_rate: &SMatrix<f64, N, NI>,
    f_hz: f64,
) -> Result<SMatrix<Complex64, N, NI>, FrfError> {
    let w = crate::frf::circular_frequency(f_hz)?;
    // The same Z(w) and B + i w B_rate as the dynamic path, copied into
    // row-major stack arrays for the elimination below.
    let z = crate::frf::dynamic_stiffness(m, c, k, w);
    let rhs = crate::frf::forcing(b, Some(b_rate), w);
    let zero = Complex64::new(0.0, 0.0);
    let mut a = [[zero; N]; N];
    let mut x = [[zero; NI]; N];
    for i in 0..N {
        for j in 0..N {
            a[i][j] = z[(i, j)];
        }
        for j in 0..NI {
            x[i][j] = rhs[(i, j)];
        }
    }
    let l1 = |z: Complex64| z.re.abs() + z.im.abs();
    for col in 0..N {
        let mut piv = col;
        let mut best = l1(a[col][col]);
        for (r, row) in a.iter().enumerate().skip(col + 1) {
            let v = l1(row[col]);
            if v > best {
                best = v;
                piv = r;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return Err(FrfError::Singular(f_hz));
        }
        a.swap(col, piv);
        x.swap(col, piv);
        let inv = a[col][col].inv();
        let (top, rest) = a.split_at_mut(col + 1);
        let (xtop, xrest) = x.split_at_mut(col + 1);
        let prow = &top[col];
        let xrow = &xtop[col];
        for (row, xr) in rest.iter_mut().zip(xrest.iter_mut()) {
            let f = row[col] * inv;
            for j in col + 1..N {
                row[j] -= f * prow[j];
            }
            for j in 0..NI {
                xr[j] -= f * xrow[j];
            }
        }
    }
    let mut h = SMatrix::<Complex64, N, NI>::zeros();
    for i in (0..N).rev() {
        let inv = a[i][i].inv();
        for j in 0..NI {
            let mut s = x[i][j];
            for (cix, aij) in a[i].iter().enumerate().skip(i + 1) {
                s -= aij * h[(cix, j)];
            }
            h[(i, j)] = s * inv;
        }
    }
    crate::frf::check_finite(h, f_hz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf;
    use nalgebra::DMatrix;

    /// 1-dof oscillator driven through a spring k_b: H = k_b / (k - w^2 m + i w c).
    #[test]
    fn one_dof_closed_form() {
        let (m, c, k, kb) = (10.0, 3.0, 4.0e3, 1.5e3);
        for f in [0.5, 3.18, 10.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let want = Complex64::new(kb, 0.0) / Complex64::new(k - w * w * m, w * c);
            let s = |x: f64| SMatrix::<f64, 1, 1>::new(x);
            let h = receptance_fixed(&s(m), &s(c), &s(k), &s(kb), &s(0.0), f).expect("solvable");
            assert!((h[(0, 0)] - want).norm() < 1e-14 * want.norm(), "f={f}");
        }
    }

    /// A 4-dof chain that needs pivoting (zero diagonal of K - w^2 M at the
    /// chosen frequency), against the dynamic nalgebra LU.
    #[test]
    fn matches_the_dynamic_lu_with_pivoting() {
        let m = SMatrix::<f64, 4, 4>::from_diagonal(&nalgebra::Vector4::new(1.0, 2.0, 1.5, 1.0));
        let f = 1.0;
        let w2 = (2.0 * std::f64::consts::PI * f).powi(2);
        // k11 = w^2 m11: the (0,0) entry of Z is purely imaginary and small.
        let k = SMatrix::<f64, 4, 4>::from_row_slice(&[
            w2, -50.0, 0.0, 0.0, -50.0, 400.0, -100.0, 0.0, 0.0, -100.0, 300.0, -80.0, 0.0, 0.0, -80.0, 200.0,
        ]);
        let c = SMatrix::<f64, 4, 4>::from_diagonal_element(1e-6);
        let b = SMatrix::<f64, 4, 2>::from_row_slice(&[1.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.5, 0.0]);
        let br = SMatrix::<f64, 4, 2>::from_row_slice(&[0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3]);
        let hf = receptance_fixed(&m, &c, &k, &b, &br, f).expect("fixed");
        let d = |x: &[f64], r: usize, cc: usize| DMatrix::from_column_slice(r, cc, x);
        let hd = frf::receptance(
            &d(m.as_slice(), 4, 4),
            &d(c.as_slice(), 4, 4),
            &d(k.as_slice(), 4, 4),
            &d(b.as_slice(), 4, 2),
            Some(&d(br.as_slice(), 4, 2)),
            f,
        )
        .expect("dynamic");
        let scale = hd.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for i in 0..4 {
            for j in 0..2 {
                assert!((hf[(i, j)] - hd[(i, j)]).norm() <= 1e-12 * scale, "{i},{j}: {} vs {}", hf[(i, j)], hd[(i, j)]);
            }
        }
    }

    #[test]
    fn singular_and_bad_frequency_are_errors() {
        let z = SMatrix::<f64, 2, 2>::zeros();
        let b = SMatrix::<f64, 2, 1>::new(1.0, 0.0);
        assert_eq!(receptance_fixed(&z, &z, &z, &b, &SMatrix::zeros(), 1.0).map(|_| ()), Err(FrfError::Singular(1.0)));
        assert_eq!(
            receptance_fixed(&z, &z, &z, &b, &SMatrix::zeros(), 0.0).map(|_| ()),
            Err(FrfError::BadFrequency(0.0))
        );
    }
}
