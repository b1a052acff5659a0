//! Step 3: right eigenvectors from the real Schur form `A = Z T Z^T`.
//!
//! For the eigenvalue `lambda = T_kk` (or the pair of a 2 x 2 block at
//! rows k-1, k), the eigenvector of T is `x = [y; x_k; 0]` where `y`
//! solves the upper quasi-triangular system `(T_11 - lambda I) y = -T_12
//! x_k` by back-substitution, one 1 x 1 or 2 x 2 diagonal block at a time;
//! then `v = Z x`. This is the method of LAPACK's dtrevc as its
//! documentation describes it (Anderson et al., *LAPACK Users' Guide*, 3rd
//! ed., 1999; Golub & Van Loan, *Matrix Computations*, 4th ed., §7.6.4 on
//! eigenvectors of a (quasi-)triangular matrix): `O(k^2)` per eigenvalue,
//! `O(n^3)` for all of them, against `O(n^3)` *each* for inverse iteration.
//!
//! **Repeated and clustered eigenvalues.** When another diagonal block of
//! `T_11` has (nearly) the eigenvalue `lambda` itself, its pivot
//! `T_jj - lambda` is zero or tiny. Like dtrevc, any pivot smaller than
//! `smin` is replaced by `smin`; here `smin = max(eps ||T||_F, smlnum)`
//! (dtrevc scales by `|lambda|`; the norm of T makes the perturbation a
//! backward error of the size the QR iteration already committed, also for
//! a repeated zero eigenvalue). The computed x is then an exact
//! eigenvector of T plus a perturbation of relative size eps, so its
//! residual stays at round-off level. For a semisimple repeated eigenvalue
//! (two identical bogies give exactly repeated complex pairs) the coupling
//! `T_12` between the two equal blocks is itself of round-off size, so the
//! second vector has an O(1) component in its own block and is independent
//! of the first; for a defective eigenvalue it is not, and the two vectors
//! come out (nearly) parallel, which the condition check of V then reports.
//!
//! **Overflow.** Whenever a component exceeds `GROWTH_LIMIT` the whole
//! vector is rescaled; as every pivot is at least `eps ||T||`, a step grows
//! the vector by at most `n / eps`, far from overflow.
//!
//! The vectors are kept in LAPACK's real representation: a real eigenvalue
//! at k owns column k; a pair `wr +- i wi` (`wi > 0`) at k-1, k owns
//! columns k-1 (real part) and k (imaginary part) of the vector of
//! `wr + i wi`, whose conjugate belongs to `wr - i wi`. The matrix X of
//! these columns is upper block triangular (rows `0..=k` in column k).

use super::cabs;
use super::hessenberg::{axpy, norm2};
use num_complex::Complex64;

/// Components above this are rescaled (see the module documentation).
const GROWTH_LIMIT: f64 = 1e150;

/// Whether position k of a quasi-triangular T is the second row of a 2 x 2 block.
#[inline]
pub(crate) fn second_of_pair(t: &[f64], n: usize, k: usize) -> bool {
    k > 0 && t[k + (k - 1) * n] != 0.0
}

/// Solves the 2 x 2 complex system `m y = b` by Gaussian elimination with
/// complete pivoting; a pivot below `smin` is replaced by `smin` (the
/// whole matrix by `smin I` if every entry is that small), as LAPACK's
/// dlaln2 does for the eigenvector solves.
fn solve2(m: [[Complex64; 2]; 2], b: [Complex64; 2], smin: f64) -> [Complex64; 2] {
    let mut best = (0, 0, -1.0);
    for (i, row) in m.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            if cabs(*x) > best.2 {
                best = (i, j, cabs(*x));
            }
        }
    }
    let (ip, jp, big) = best;
    if big < smin {
        return [b[0] / smin, b[1] / smin];
    }
    let (iq, jq) = (1 - ip, 1 - jp);
    let p = m[ip][jp];
    let l = m[iq][jp] / p;
    let mut u22 = m[iq][jq] - l * m[ip][jq];
    if cabs(u22) < smin {
        u22 = Complex64::new(smin, 0.0);
    }
    let bq = b[iq] - l * b[ip];
    let mut y = [Complex64::new(0.0, 0.0); 2];
    y[jq] = bq / u22;
    y[jp] = (b[ip] - m[ip][jq] * y[jq]) / p;
    y
}

/// Rescales `re` (and `im`) when `|x| > GROWTH_LIMIT`.
#[inline]
fn guard(big: f64, re: &mut [f64], im: &mut [f64]) {
    if big > GROWTH_LIMIT {
        let s = 1.0 / big;
        re.iter_mut().for_each(|x| *x *= s);
        im.iter_mut().for_each(|x| *x *= s);
    }
}

/// Eigenvectors of the standardised quasi-triangular T (n x n,
/// column-major; the output of [`super::schur::francis_qr`]) in the real
/// representation X (column-major, upper block triangular).
#[inline(always)]
pub(crate) fn schur_vectors(t: &[f64], n: usize, values: &[Complex64]) -> Vec<f64> {
    let at = |i: usize, j: usize| i + j * n;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / f64::EPSILON);
    let smin = (f64::EPSILON * norm2(t)).max(smlnum);
    let mut x = vec![0.0; n * n];
    let mut re = vec![0.0; n];
    let mut im = vec![0.0; n];
    let mut k = 0;
    while k < n {
        let pair = k + 1 < n && second_of_pair(t, n, k + 1);
        let top = if pair { k + 1 } else { k };
        re[..=top].iter_mut().for_each(|v| *v = 0.0);
        im[..=top].iter_mut().for_each(|v| *v = 0.0);
        let lambda;
        let start; // the first row to solve for, plus one
        if !pair {
            lambda = Complex64::new(t[at(k, k)], 0.0);
            re[k] = 1.0;
            for j in 0..k {
                re[j] = -t[at(j, k)];
            }
            start = k;
        } else {
            lambda = values[k];
            let (b, c) = (t[at(k, k + 1)], t[at(k + 1, k)]);
            let wi = lambda.im;
            // (B - lambda I) x = 0 for the block B = [a b; c a]: x = [1, i wi/b]
            // or, better scaled when |c| > |b|, x = [i wi/c, 1].
            let (x0, x1) = if b.abs() >= c.abs() {
                (Complex64::new(1.0, 0.0), Complex64::new(0.0, wi / b))
            } else {
                (Complex64::new(0.0, wi / c), Complex64::new(1.0, 0.0))
            };
            re[k] = x0.re;
            im[k] = x0.im;
            re[k + 1] = x1.re;
            im[k + 1] = x1.im;
            for j in 0..k {
                let r = x0 * t[at(j, k)] + x1 * t[at(j, k + 1)];
                re[j] = -r.re;
                im[j] = -r.im;
            }
            start = k;
        }
        let complex = lambda.im != 0.0;
        let mut j = start;
        while j > 0 {
            let jj = j - 1;
            if jj > 0 && second_of_pair(t, n, jj) {
                let p = jj - 1;
                let m = [
                    [Complex64::new(t[at(p, p)], 0.0) - lambda, Complex64::new(t[at(p, jj)], 0.0)],
                    [Complex64::new(t[at(jj, p)], 0.0), Complex64::new(t[at(jj, jj)], 0.0) - lambda],
                ];
                let y = solve2(m, [Complex64::new(re[p], im[p]), Complex64::new(re[jj], im[jj])], smin);
                re[p] = y[0].re;
                im[p] = y[0].im;
                re[jj] = y[1].re;
                im[jj] = y[1].im;
                let big = cabs(y[0]).max(cabs(y[1]));
                guard(big, &mut re[..=top], &mut im[..=top]);
                let (y0, y1) = (Complex64::new(re[p], im[p]), Complex64::new(re[jj], im[jj]));
                let (cp, cj) = (&t[at(0, p)..at(p, p)], &t[at(0, jj)..at(p, jj)]);
                axpy(-y0.re, cp, &mut re[..p]);
                axpy(-y1.re, cj, &mut re[..p]);
                if complex || y0.im != 0.0 || y1.im != 0.0 {
                    axpy(-y0.im, cp, &mut im[..p]);
                    axpy(-y1.im, cj, &mut im[..p]);
                }
                j = p;
            } else {
                let mut piv = Complex64::new(t[at(jj, jj)], 0.0) - lambda;
                if cabs(piv) < smin {
                    piv = Complex64::new(smin, 0.0);
                }
                let y =
                    if complex { Complex64::new(re[jj], im[jj]) / piv } else { Complex64::new(re[jj] / piv.re, 0.0) };
                re[jj] = y.re;
                im[jj] = y.im;
                guard(cabs(y), &mut re[..=top], &mut im[..=top]);
                let (yr, yi) = (re[jj], im[jj]);
                let col = &t[at(0, jj)..at(jj, jj)];
                axpy(-yr, col, &mut re[..jj]);
                if complex {
                    axpy(-yi, col, &mut im[..jj]);
                }
                j = jj;
            }
        }
        x[at(0, k)..at(top + 1, k)].copy_from_slice(&re[..=top]);
        if pair {
            x[at(0, k + 1)..at(top + 1, k + 1)].copy_from_slice(&im[..=top]);
        }
        k = top + 1;
    }
    x
}

/// `V = Z X` for the upper block triangular X of [`schur_vectors`]
/// (column c of X has entries in rows `0..=top(c)` only): `n^3` flops; from
/// `hessenberg::BLOCKED_FROM` on one matrix product of `2 n^3` flops,
/// faster there than the triangular loop.
#[inline(always)]
pub(crate) fn back_transform(z: &[f64], x: &[f64], t: &[f64], n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n * n];
    if n >= super::hessenberg::BLOCKED_FROM {
        let mut out = nalgebra::DMatrixViewMut::from_slice(&mut v, n, n);
        out.gemm(1.0, &nalgebra::DMatrixView::from_slice(z, n, n), &nalgebra::DMatrixView::from_slice(x, n, n), 0.0);
        return v;
    }
    for c in 0..n {
        let top = if c + 1 < n && second_of_pair(t, n, c + 1) { c + 1 } else { c };
        let (out, xc) = (&mut v[c * n..(c + 1) * n], &x[c * n..c * n + top + 1]);
        for (j, &xj) in xc.iter().enumerate() {
            if xj != 0.0 {
                axpy(xj, &z[j * n..(j + 1) * n], out);
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The perturbed 2 x 2 solve: exact on a regular system, and bounded
    /// (|y| <= |b| / smin) on a singular one.
    #[test]
    fn solve2_regular_and_singular() {
        let c = |r: f64, i: f64| Complex64::new(r, i);
        let m = [[c(2.0, 1.0), c(1.0, 0.0)], [c(0.5, 0.0), c(3.0, -1.0)]];
        let y = [c(1.0, 2.0), c(-1.0, 0.5)];
        let b = [m[0][0] * y[0] + m[0][1] * y[1], m[1][0] * y[0] + m[1][1] * y[1]];
        let got = solve2(m, b, 1e-14);
        assert!((got[0] - y[0]).norm() < 1e-14 && (got[1] - y[1]).norm() < 1e-14, "{got:?}");
        let sing = [[c(1.0, 0.0), c(2.0, 0.0)], [c(2.0, 0.0), c(4.0, 0.0)]];
        let got = solve2(sing, [c(1.0, 0.0), c(2.0, 0.0)], 1e-10);
        assert!(got.iter().all(|z| z.norm().is_finite() && z.norm() <= 3.0 / 1e-10), "{got:?}");
    }
}
