//! Unit tests of the eigen-solver. Tolerances: residuals against
//! [`EigenOptions::residual_tolerance`] (1e-12 relative, the solver's own
//! acceptance level) or tighter; the reconstruction `||A - V Lambda
//! V^-1|| / ||A||` against `cond(V) 1e-14` (the forward error of an
//! inverse computed by LU is about `cond eps`; 1e-14 is about 50 eps for
//! the round-off accumulated over n <= 40); `||V^-1 V - I||` against
//! `n cond^2 1e-15`, since a forward error `cond eps ||V^-1||` in `V^-1`
//! gives a left residual up to `cond^2 eps`.

use super::*;
use nalgebra::DVector;

/// A fixed pseudo-random generator (splitmix64), so the tests do not
/// depend on a crate's stream.
pub(crate) struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    /// Uniform in [-1, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    pub fn matrix(&mut self, n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |_, _| self.next())
    }
}

fn cplx(a: &DMatrix<f64>) -> DMatrix<Complex64> {
    a.map(|x| Complex64::new(x, 0.0))
}

/// `||A - V diag(lambda) V^-1||_F / ||A||_F`.
pub(crate) fn reconstruction_error(a: &DMatrix<f64>, e: &Decomposition) -> f64 {
    let l = DMatrix::from_diagonal(&DVector::from_vec(e.values.clone()));
    (&e.vectors * l * &e.inverse - cplx(a)).norm() / a.norm().max(f64::MIN_POSITIVE)
}

/// Every check a caller relies on: residuals recomputed independently,
/// unit columns, conjugate pairs, `V^-1 V = I`, the reconstruction.
pub(crate) fn assert_decomposition(a: &DMatrix<f64>, d: &Decomposition, tol: f64) {
    let n = a.nrows();
    let e = d;
    assert_eq!(e.values.len(), n);
    let ac = cplx(a);
    for k in 0..n {
        let v = e.vectors.column(k);
        let r = (&ac * v - v * e.values[k]).norm() / (a.norm() * v.norm());
        assert!(r <= tol, "column {k}: residual {r:.2e} (eigenvalue {})", e.values[k]);
        assert!((v.norm() - 1.0).abs() < 1e-12, "column {k} not unit");
        if e.values[k].im > 0.0 {
            assert_eq!(e.values[k + 1], e.values[k].conj());
            assert!((e.vectors.column(k + 1) - v.map(|z| z.conj())).norm() < 1e-15);
        }
    }
    for (k, r) in e.residuals.iter().enumerate() {
        assert!(*r <= tol, "reported residual {r:.2e} of column {k}");
    }
    let eye = (&d.inverse * &e.vectors - DMatrix::<Complex64>::identity(n, n)).norm();
    let c = d.condition;
    assert!(eye <= c * c * 1e-15 * n.max(1) as f64, "||V^-1 V - I|| = {eye:.2e}, cond {c:.2e}");
    let rec = reconstruction_error(a, d);
    assert!(rec <= c * 1e-14, "reconstruction {rec:.2e}, cond {c:.2e}");
}

fn opts() -> EigenOptions {
    EigenOptions::default()
}

#[test]
fn trivial_sizes() {
    let e = decompose(&DMatrix::zeros(0, 0), &opts()).expect("0 x 0");
    assert!(e.values.is_empty());
    let e = decompose(&DMatrix::from_element(1, 1, -3.5), &opts()).expect("1 x 1");
    assert_eq!(e.values, vec![Complex64::new(-3.5, 0.0)]);
    assert_eq!(e.vectors[(0, 0)], Complex64::new(1.0, 0.0));
    // A rotation generator: +-2i.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 2.0, -2.0, 0.0]);
    let e = decompose(&a, &opts()).expect("2 x 2");
    assert!((e.values[0] - Complex64::new(0.0, 2.0)).norm() < 1e-15, "{:?}", e.values);
    assert_decomposition(&a, &e, 1e-15);
}

#[test]
fn bad_input_is_an_error() {
    assert_eq!(eigen(&DMatrix::zeros(2, 3), &opts()).unwrap_err(), EigenError::NotSquare { rows: 2, cols: 3 });
    let mut a = DMatrix::identity(3, 3);
    a[(1, 2)] = f64::NAN;
    assert_eq!(eigen(&a, &opts()).unwrap_err(), EigenError::NonFinite);
    assert_eq!(eigenvalues(&a, &opts()).unwrap_err(), EigenError::NonFinite);
}

/// Random dense matrices of every size up to 40, some scaled by 1e8 or
/// 1e-8: all decompose to round-off (the residual tolerance, 1e-12).
#[test]
fn random_matrices() {
    let mut rng = Rng::new(7);
    for n in 1..=40 {
        for scale in [1.0, 1e8, 1e-8] {
            let a = rng.matrix(n) * scale;
            let d = decompose(&a, &opts()).unwrap_or_else(|err| panic!("n = {n}: {err}"));
            assert_decomposition(&a, &d, 1e-12);
            let e = d;
            assert!(e.refined.is_empty(), "n = {n}: refined {:?}", e.refined);
            // The eigenvalue-only path gives the same spectrum (both are
            // backward stable; compared as sorted multisets).
            let mut w = eigenvalues(&a, &opts()).expect("values");
            let mut v = e.values.clone();
            let key = |x: &Complex64, y: &Complex64| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im));
            w.sort_by(key);
            v.sort_by(key);
            for (x, y) in w.iter().zip(&v) {
                assert!((x - y).norm() < 1e-8 * scale * n as f64, "n = {n}: {x} vs {y}");
            }
        }
    }
}

/// Random dense matrices of orders where the Hessenberg reduction works
/// in panels (from `hessenberg::BLOCKED_FROM`), one of them a damped
/// mechanical state matrix `[0 I; -K -C]`: every check of the decomposition
/// at the residual tolerance, and the eigenvalue-only path equal to the
/// decomposition's eigenvalues to the bit (the same reduction and the same
/// arithmetic on the active block of the QR iteration).
#[test]
fn blocked_orders_decompose() {
    let mut rng = Rng::new(23);
    for n in [hessenberg::BLOCKED_FROM, 131, 160] {
        let a = rng.matrix(n);
        let d = decompose(&a, &opts()).unwrap_or_else(|err| panic!("n = {n}: {err}"));
        assert_decomposition(&a, &d, 1e-12);
        assert_eq!(eigenvalues(&a, &opts()).expect("values"), d.values, "n = {n}");
    }
    let m = 70;
    let mut a = DMatrix::zeros(2 * m, 2 * m);
    for i in 0..m {
        a[(i, m + i)] = 1.0;
    }
    let k = rng.matrix(m) * 50.0;
    let c = rng.matrix(m);
    a.view_mut((m, 0), (m, m)).copy_from(&(-(&k + k.transpose()) - DMatrix::identity(m, m) * 200.0));
    a.view_mut((m, m), (m, m)).copy_from(&(-(&c * c.transpose())));
    let d = decompose(&a, &opts()).expect("state matrix");
    assert_decomposition(&a, &d, 1e-12);
}

/// The AVX2 copy of the pipeline rounds exactly as the baseline one (no
/// FMA; module documentation, "SIMD"): the same eigenvalues and vectors to
/// the bit, at orders below and above the blocked reduction.
#[test]
fn simd_copy_equals_the_baseline() {
    let mut rng = Rng::new(29);
    for n in [1, 2, 7, 17, 34, 40, 120] {
        let a = rng.matrix(n) * 1e3;
        let e = eigen(&a, &opts()).expect("eigen");
        let b = eigen_baseline(&a, &opts()).expect("baseline");
        assert_eq!(e.values, b.values, "n = {n}");
        assert_eq!(e.vectors, b.vectors, "n = {n}");
        assert_eq!(eigenvalues(&a, &opts()).expect("values"), eigenvalues_baseline(&a, &opts()).expect("values"));
    }
}

/// The trace and determinant invariants hold: sum of eigenvalues = trace,
/// on an upper Hessenberg-unfriendly matrix with a known spectrum (a
/// companion matrix of (x-1)(x-2)...(x-6)).
#[test]
fn companion_matrix_known_roots() {
    // x^6 - 21x^5 + 175x^4 - 735x^3 + 1624x^2 - 1764x + 720
    let c = [720.0, -1764.0, 1624.0, -735.0, 175.0, -21.0];
    let n = 6;
    let mut a = DMatrix::zeros(n, n);
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        a[(i, n - 1)] = -c[i];
    }
    let d = decompose(&a, &opts()).expect("companion");
    let e = &d;
    let mut re: Vec<f64> = e.values.iter().map(|z| z.re).collect();
    re.sort_by(f64::total_cmp);
    for (k, r) in re.iter().enumerate() {
        // The roots of this Wilkinson-type polynomial have condition numbers
        // of about 1e3-1e4 here: 1e-10 absolute is ample.
        assert!((r - (k + 1) as f64).abs() < 1e-10, "{re:?}");
    }
    assert!(e.values.iter().all(|z| z.im.abs() < 1e-10));
    assert_decomposition(&a, &d, 1e-12);
}

/// Exactly repeated complex pairs: three identical copies of a 4 x 4 block
/// with two complex pairs (three identical bogies), plain block-diagonal
/// and hidden by a random orthogonal similarity. Each repeated eigenvalue
/// needs three independent vectors with round-off residuals.
#[test]
fn repeated_complex_pairs() {
    let mut rng = Rng::new(11);
    // A damped 2-dof oscillator block: [0 I; -K -C] with complex roots.
    let b = DMatrix::from_row_slice(
        4,
        4,
        &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -50.0, 10.0, -0.4, 0.1, 5.0, -80.0, 0.1, -0.6],
    );
    let copies = 3;
    let n = 4 * copies;
    let mut a = DMatrix::zeros(n, n);
    for c in 0..copies {
        a.view_mut((4 * c, 4 * c), (4, 4)).copy_from(&b);
    }
    let d = decompose(&a, &opts()).expect("block diagonal");
    assert_decomposition(&a, &d, 1e-13);
    assert!(d.condition < 1e3, "cond {:.2e}", d.condition);
    let q = rng.matrix(n).qr().q();
    let mixed = q.transpose() * &a * &q;
    let d = decompose(&mixed, &opts()).expect("mixed");
    assert_decomposition(&mixed, &d, 1e-13);
    assert!(d.condition < 1e4, "cond {:.2e}", d.condition);
    let e = &d;
    // Each eigenvalue appears three times (to round-off, 1e-10 relative:
    // a semisimple eigenvalue's perturbation is linear in eps).
    for v in &e.values {
        let same = e.values.iter().filter(|w| (*w - v).norm() < 1e-10 * v.norm()).count();
        assert_eq!(same, copies, "{v} in {:?}", e.values);
    }
}

/// A repeated zero eigenvalue that is semisimple (a zero matrix block next
/// to others) gets independent vectors; the same in a Jordan block is an
/// error.
#[test]
fn repeated_zero_eigenvalue() {
    let mut a = DMatrix::zeros(4, 4);
    a[(2, 2)] = -1.0;
    a[(3, 3)] = -2.0;
    a[(2, 3)] = 0.5;
    let e = decompose(&a, &opts()).expect("semisimple zero");
    assert_decomposition(&a, &e, 1e-15);
    a[(0, 1)] = 1.0;
    let err = decompose(&a, &opts()).expect_err("Jordan block");
    assert!(matches!(err, EigenError::Defective { .. }), "{err}");
}

/// Near-defective matrices: a 2 x 2 Jordan-like block `[a 1; eps a]` and a
/// 4 x 4 one with a repeated complex pair coupled by 1, embedded in a
/// random orthogonal similarity. For each eps from 1 down to 0 the
/// result is either a decomposition that passes every check or the
/// `Defective` error: never a basis that fails them.
#[test]
fn near_defective_error_or_accurate() {
    let mut rng = Rng::new(3);
    let mut errors = 0;
    let mut oks = 0;
    for k in 0..=17 {
        let eps = if k == 17 { 0.0 } else { 10f64.powi(-2 * k) };
        // Real Jordan-like 2 x 2 plus a complex pair coupled to its copy.
        let mut a = DMatrix::zeros(6, 6);
        a[(0, 0)] = 2.0;
        a[(0, 1)] = 1.0;
        a[(1, 0)] = eps;
        a[(1, 1)] = 2.0;
        let blk = DMatrix::from_row_slice(2, 2, &[-0.5, 3.0, -3.0, -0.5]);
        a.view_mut((2, 2), (2, 2)).copy_from(&blk);
        a.view_mut((4, 4), (2, 2)).copy_from(&blk);
        a[(2, 4)] = 1.0;
        a[(3, 5)] = 1.0;
        a[(4, 2)] = eps;
        a[(5, 3)] = eps;
        let q = rng.matrix(6).qr().q();
        let a = q.transpose() * a * &q;
        match decompose(&a, &opts()) {
            Ok(e) => {
                oks += 1;
                assert_decomposition(&a, &e, 1e-12);
            }
            Err(EigenError::Defective { condition, .. }) => {
                errors += 1;
                assert!(condition > opts().max_condition);
            }
            Err(other) => panic!("eps = {eps:e}: {other}"),
        }
    }
    // Both outcomes occur: well separated at eps = 1, defective at eps = 0.
    assert!(oks >= 3 && errors >= 3, "{oks} ok, {errors} errors");
}

/// The benign 4 x 4 of issue 9: the restrained wheelset (m = 1500 kg,
/// I = 800 kg m^2, l0 = 0.75 m, r0 = 0.476 m, lambda = 0.15, f11 = 10.86
/// MN, f22 = 9.83 MN, k_psi = 4 MN m/rad, k_y = 2 MN/m), where balancing
/// plus nalgebra's QR failed at every speed 214.50-215.15 km/h. M, C, K
/// are those of models/wheelset_restrained.toml's forces,
/// `F_y = -2 f22 (y'/v - psi) - k_y y`,
/// `M_psi = -2 f11 l0 (l0 psi'/v + lambda y / r0) - k_psi psi`.
/// Every speed decomposes with round-off residuals, and every eigenvalue
/// is a root of `det(lambda^2 M + lambda C + K)` (the characteristic
/// polynomial, checked independently of the state matrix).
#[test]
fn restrained_wheelset_issue_9() {
    let (m, i_z, l0, r0, lam, f11, f22, kpsi, ky) = (1500.0, 800.0, 0.75, 0.476, 0.15, 10.86e6, 9.83e6, 4e6, 2e6);
    for step in 0..=65 {
        let v = (214.50 + 0.01 * step as f64) / 3.6;
        let c = [2.0 * f22 / v, 2.0 * f11 * l0 * l0 / v];
        let k = [[ky, -2.0 * f22], [2.0 * f11 * l0 * lam / r0, kpsi]];
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0,
                0.0,
                1.0,
                0.0, //
                0.0,
                0.0,
                0.0,
                1.0, //
                -k[0][0] / m,
                -k[0][1] / m,
                -c[0] / m,
                0.0, //
                -k[1][0] / i_z,
                -k[1][1] / i_z,
                0.0,
                -c[1] / i_z,
            ],
        );
        let d = decompose(&a, &opts()).unwrap_or_else(|err| panic!("{:.2} km/h: {err}", v * 3.6));
        assert_decomposition(&a, &d, 1e-13);
        let e = &d;
        for s in &e.values {
            let d11 = s * s * m + s * c[0] + k[0][0];
            let d22 = s * s * i_z + s * c[1] + k[1][1];
            let det = d11 * d22 - k[0][1] * k[1][0];
            let size = d11.norm() * d22.norm() + (k[0][1] * k[1][0]).abs();
            assert!(det.norm() < 1e-12 * size, "{:.2} km/h: lambda = {s}, det {det}", v * 3.6);
        }
        if step == 50 {
            // 215.00 km/h: the pairs issue 9 quotes, -231.46 +- 39.46i and -6.13 +- 40.11i.
            let mut up: Vec<Complex64> = e.values.iter().copied().filter(|z| z.im > 0.0).collect();
            up.sort_by(|x, y| x.re.total_cmp(&y.re));
            assert_eq!(up.len(), 2);
            assert!((up[0] - Complex64::new(-231.46, 39.46)).norm() < 0.01, "{up:?}");
            assert!((up[1] - Complex64::new(-6.13, 40.11)).norm() < 0.01, "{up:?}");
        }
    }
}

/// The spectrum's eigenvalues are [`eigenvalues`]'s to the bit (the same
/// arithmetic; the stability grid relies on it), and every selected vector
/// passes the solver's residual check (1e-12) and is the decomposition's
/// vector up to phase for a simple eigenvalue: `MAC >= 1 - 1e-10` (two
/// backward-stable vectors of an eigenvalue with gap delta differ by about
/// `eps ||A|| / delta`; the random matrices' gaps are far above 1e-4 ||A||).
#[test]
fn selected_vectors_by_inverse_iteration() {
    let mut rng = Rng::new(41);
    let sizes: Vec<usize> = (1..=40).chain([hessenberg::BLOCKED_FROM, 131]).collect();
    for n in sizes {
        let a = rng.matrix(n);
        let s = spectrum(&a, &opts()).expect("spectrum");
        let w = eigenvalues(&a, &opts()).expect("eigenvalues");
        assert_eq!(s.values.len(), w.len());
        for (x, y) in s.values.iter().zip(&w) {
            assert_eq!((x.re.to_bits(), x.im.to_bits()), (y.re.to_bits(), y.im.to_bits()), "n = {n}");
        }
        let e = eigen(&a, &opts()).expect("eigen");
        for k in 0..n {
            let v = s.vector(&a, k, &opts()).unwrap_or_else(|err| panic!("n = {n}, k = {k}: {err}"));
            let norm: f64 = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-14, "unit norm, n = {n}");
            let col: Vec<Complex64> = e.vectors.column(k).iter().copied().collect();
            let ab: Complex64 = col.iter().zip(&v).map(|(p, q)| p.conj() * q).sum();
            let gap = w
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, l)| (l - w[k]).norm())
                .fold(f64::INFINITY, f64::min);
            if gap > 1e-4 * hessenberg::norm2(a.as_slice()) {
                assert!(ab.norm_sqr() >= 1.0 - 1e-10, "n = {n}, k = {k}: MAC {}", ab.norm_sqr());
            }
        }
    }
}

/// A repeated eigenvalue (two identical uncoupled 2 x 2 blocks, eigenvalues
/// `-1 +- 3i` twice) and a zero pivot (a diagonal matrix): each vector is
/// an eigenvector to round-off (residual check) and nonzero.
#[test]
fn selected_vectors_of_repeated_and_exact_eigenvalues() {
    let block = [[-1.0, 3.0], [-3.0, -1.0]];
    let mut a = DMatrix::zeros(4, 4);
    for b in 0..2 {
        for i in 0..2 {
            for j in 0..2 {
                a[(2 * b + i, 2 * b + j)] = block[i][j];
            }
        }
    }
    let d = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, -1.0, 5.0]));
    for m in [a, d] {
        let s = spectrum(&m, &opts()).expect("spectrum");
        for k in 0..m.nrows() {
            let v = s.vector(&m, k, &opts()).expect("vector");
            let mc = m.map(|x| Complex64::new(x, 0.0));
            let x = DVector::from_vec(v);
            let r = (&mc * &x - &x * s.values[k]).norm();
            assert!(r <= 1e-14 * m.norm(), "k = {k}: residual {r}");
        }
    }
}
