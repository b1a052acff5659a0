//! Step 1: orthogonal reduction to upper Hessenberg form, `A = Q H Q^T`.
//!
//! Householder reflectors `P_k = I - tau_k u_k u_k^T` (`u_k[0] = 1`) zero
//! column k below its subdiagonal, applied from both sides; Golub & Van
//! Loan, *Matrix Computations*, 4th ed. (2013), §7.4.3, Algorithm 7.4.2
//! (about `10/3 n^3` flops). Both sides are applied together as one rank-2
//! update (`two_sided`), which reads the trailing columns twice per
//! reflector instead of three times: the reduction streams the whole
//! matrix per reflector, and at 272 x 272 (an 8-coach train) it no
//! longer fits in the cache. `Q = P_0 P_1 ... P_{n-3}` is accumulated
//! backwards (right-most reflector first), which touches only the trailing
//! block that each reflector changes (`4/3 n^3` flops; the same order as
//! LAPACK's dorghr, GVL §5.1.6).
//!
//! Matrices are dense column-major slices (`a[i + j n]`, nalgebra's
//! layout), so that every inner loop runs down a contiguous column.

/// A Householder reflector `P = I - tau u u^T` with `u[0] = 1`, chosen so
/// that `P x = beta e_1`. On entry `x` is the vector; on exit `x[0] = beta`
/// and `x[1..]` holds `u[1..]`. Returns `tau` (0 when `x[1..]` is already
/// zero, i.e. `P = I`). GVL §5.1.2-5.1.3; the sign of `beta` is opposite to
/// `x[0]`'s so that `x[0] - beta` does not cancel.
#[inline(always)]
pub(crate) fn reflector(x: &mut [f64]) -> f64 {
    let (alpha, tail) = match x.split_first_mut() {
        Some((a, t)) => (a, t),
        None => return 0.0,
    };
    let mut xnorm = norm2(tail);
    if xnorm == 0.0 {
        return 0.0;
    }
    let mut beta = -hypot(*alpha, xnorm).copysign(*alpha);
    // A tiny beta would make 1/(alpha - beta) overflow: scale the vector up
    // by 1/safmin (exact powers of two are not needed, the scaling is undone
    // on beta only) until beta is representable with full precision.
    let safmin = f64::MIN_POSITIVE / f64::EPSILON;
    let mut rescaled = 0;
    while beta.abs() < safmin && rescaled < 20 {
        rescaled += 1;
        for t in tail.iter_mut() {
            *t /= safmin;
        }
        *alpha /= safmin;
        xnorm /= safmin;
        beta = -hypot(*alpha, xnorm).copysign(*alpha);
    }
    let tau = (beta - *alpha) / beta;
    let scale = 1.0 / (*alpha - beta);
    for t in tail.iter_mut() {
        *t *= scale;
    }
    for _ in 0..rescaled {
        beta *= safmin;
    }
    *alpha = beta;
    tau
}

/// Squares below this or above `1 / SMALL_SQUARE` may have lost precision
/// to underflow or overflowed: [`norm2`] and [`hypot`] then rescale.
const SMALL_SQUARE: f64 = f64::MIN_POSITIVE / f64::EPSILON;

/// `sqrt(a^2 + b^2)`: the plain formula when the squares are safely in
/// range (libm's hypot is several times slower and this is on the QR's
/// inner path), otherwise `f64::hypot`.
#[inline]
pub(crate) fn hypot(a: f64, b: f64) -> f64 {
    let s = a * a + b * b;
    if s > SMALL_SQUARE && s < 1.0 / SMALL_SQUARE {
        s.sqrt()
    } else {
        a.hypot(b)
    }
}

/// Euclidean norm without overflow or underflow for any finite entries
/// (the plain sum of squares when it is safely in range).
#[inline(always)]
pub(crate) fn norm2(x: &[f64]) -> f64 {
    let s: f64 = x.iter().map(|v| v * v).sum();
    if s > SMALL_SQUARE && s < 1.0 / SMALL_SQUARE {
        return s.sqrt();
    }
    let big = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    let s: f64 = x.iter().map(|v| (v / big) * (v / big)).sum();
    big * s.sqrt()
}

/// Columns per panel of the blocked reduction ([`reduce`]).
const PANEL: usize = 32;

/// Order from which [`reduce`] works in panels: below it the matrix stays
/// in the cache and one reflector at a time is as fast (measured: at 68 x 68
/// the blocked reduction is no faster, at 136 and 272 it is 2-3 times).
pub(crate) const BLOCKED_FROM: usize = 100;

/// A Householder reflector `I - tau u u^T` acting on rows `k+1..n`.
pub(crate) type Reflector = (Vec<f64>, f64);

/// Reduces the n x n column-major matrix `a` in place to upper Hessenberg
/// form `H = Q^T A Q` (entries below the subdiagonal set to zero). With
/// `want_q`, returns the orthogonal `Q` (column-major); otherwise `None`.
///
/// From [`BLOCKED_FROM`] on, the columns are reduced in panels of
/// [`PANEL`] ([`panel`], the blocked algorithm of LAPACK's dgehrd/dlahr2 as
/// G. Quintana-Ortí and R. van de Geijn describe it, "Improving the
/// performance of reduction to Hessenberg form", ACM TOMS 32, 2006): the
/// panel's reflectors are applied to the rest of the matrix at once as
/// `Q_p = I - V T V^T`, by matrix products (nalgebra's `gemm`, i.e.
/// matrixmultiply), and Q is accumulated by the same blocks. The
/// reflectors are the same as one at a time in exact arithmetic; the
/// rounding differs (tested: `Q H Q^T = A` to the same backward error).
#[inline(always)]
pub(crate) fn reduce(a: &mut [f64], n: usize, want_q: bool) -> Option<Vec<f64>> {
    let reflectors = reflect(a, n);
    want_q.then(|| accumulate(&reflectors, n))
}

/// [`reduce`] without Q: `a` overwritten by H, and the reflectors
/// `P_0 .. P_{n-3}` returned, `Q = P_0 P_1 ... P_{n-3}` ([`apply_q`]).
#[inline(always)]
pub(crate) fn reflect(a: &mut [f64], n: usize) -> Vec<Reflector> {
    debug_assert_eq!(a.len(), n * n);
    // Reflector k acts on rows/columns k+1..n; keep u_k (length n-k-1) and tau_k.
    let mut reflectors: Vec<Reflector> = Vec::with_capacity(n.saturating_sub(2));
    let mut k0 = 0;
    if n >= BLOCKED_FROM {
        while k0 + 2 * PANEL < n {
            panel(a, n, k0, PANEL, &mut reflectors);
            k0 += PANEL;
        }
    }
    let mut w = vec![0.0; n];
    let mut y = vec![0.0; n];
    for k in k0..n.saturating_sub(2) {
        let m = n - k - 1;
        let col = &mut a[k * n + k + 1..(k + 1) * n];
        let tau = reflector(col);
        let mut u = Vec::with_capacity(m);
        u.push(1.0);
        u.extend_from_slice(&col[1..]);
        for t in col[1..].iter_mut() {
            *t = 0.0;
        }
        if tau != 0.0 {
            two_sided(a, n, k, &u, tau, &mut w, &mut y);
        }
        reflectors.push((u, tau));
    }
    reflectors
}

/// `Q = P_0 P_1 ... P_{n-3}` of the reflectors of [`reflect`] (column-major).
#[inline(always)]
fn accumulate(reflectors: &[Reflector], n: usize) -> Vec<f64> {
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = 1.0;
    }
    if n >= BLOCKED_FROM {
        accumulate_blocked(&mut q, n, reflectors);
        return q;
    }
    for (k, (u, tau)) in reflectors.iter().enumerate().rev() {
        if *tau == 0.0 {
            continue;
        }
        // Q[k+1.., k+1..] = P_k Q[k+1.., k+1..]; the columns j <= k are still e_j.
        for j in k + 1..n {
            let c = &mut q[j * n + k + 1..(j + 1) * n];
            let s = tau * dot(u, c);
            axpy(-s, u, c);
        }
    }
    q
}

/// `x = Q y` for a complex vector, Q the product of the reflectors of
/// [`reflect`] (`O(n^2)`: each `P_k = I - tau u u^T` applied in turn, the
/// last first).
pub(crate) fn apply_q(reflectors: &[Reflector], y: &mut [num_complex::Complex64]) {
    for (k, (u, tau)) in reflectors.iter().enumerate().rev() {
        if *tau == 0.0 {
            continue;
        }
        let c = &mut y[k + 1..];
        let mut s = num_complex::Complex64::new(0.0, 0.0);
        for (ui, ci) in u.iter().zip(c.iter()) {
            s += ci * *ui;
        }
        s *= *tau;
        for (ui, ci) in u.iter().zip(c.iter_mut()) {
            *ci -= s * *ui;
        }
    }
}

/// The triangular factor T of a block of reflectors, `H_0 H_1 ... H_{nb-1}
/// = I - V T V^T` (LAPACK's dlarft, forward and columnwise): `T_jj =
/// tau_j`, `T[..j, j] = -tau_j T[..j, ..j] (V[:, ..j]^T v_j)`. `v` is m x nb
/// column-major; `t` (nb x nb, column-major) is overwritten.
fn triangular_factor(v: &[f64], m: usize, nb: usize, taus: &[f64], t: &mut [f64]) {
    t.iter_mut().for_each(|x| *x = 0.0);
    let mut s = vec![0.0; nb];
    for j in 0..nb {
        let vj = &v[j * m..(j + 1) * m];
        for (l, sl) in s.iter_mut().enumerate().take(j) {
            *sl = dot(&v[l * m..(l + 1) * m], vj);
        }
        for r in 0..j {
            let mut acc = 0.0;
            for l in r..j {
                acc += t[r + l * nb] * s[l];
            }
            t[r + j * nb] = -taus[j] * acc;
        }
        t[j + j * nb] = taus[j];
    }
}

/// One panel of the blocked reduction: columns `k..k+nb` reduced with their
/// reflectors applied to the whole matrix (see [`reduce`]).
///
/// Column i = k + j is first brought up to date with the panel's earlier
/// reflectors, from the right `b -= Y V[i, ..j]^T` (with `Y = A V T`, A the
/// matrix at the start of the panel) and from the left `b -= V T^T V^T b`;
/// then its reflector is formed and `Y[:, j] = tau (A v_j - Y[:, ..j]
/// (V^T v_j))` (a product with the columns right of i, still those of the
/// panel's start). After the panel, the columns right of it are updated by
/// `A <- (I - V T^T V^T) (A - Y V^T)` as matrix products.
#[inline(always)]
fn panel(a: &mut [f64], n: usize, k: usize, nb: usize, reflectors: &mut Vec<Reflector>) {
    use nalgebra::{DMatrixView, DMatrixViewMut};
    let mut v = vec![0.0; n * nb];
    let mut t = vec![0.0; nb * nb];
    let mut y = vec![0.0; n * nb];
    let mut b = vec![0.0; n];
    let mut w = vec![0.0; nb];
    for j in 0..nb {
        let i = k + j;
        b.copy_from_slice(&a[i * n..(i + 1) * n]);
        for l in 0..j {
            let vil = v[i + l * n];
            if vil != 0.0 {
                axpy(-vil, &y[l * n..(l + 1) * n], &mut b);
            }
        }
        if j > 0 {
            for (l, wl) in w.iter_mut().enumerate().take(j) {
                *wl = dot(&v[l * n + k + 1..(l + 1) * n], &b[k + 1..]);
            }
            // w <- T^T w (T upper triangular), from the last entry down.
            for l in (0..j).rev() {
                let mut acc = 0.0;
                for m in 0..=l {
                    acc += t[m + l * nb] * w[m];
                }
                w[l] = acc;
            }
            for (l, &wl) in w.iter().enumerate().take(j) {
                axpy(-wl, &v[l * n + k + 1..(l + 1) * n], &mut b[k + 1..]);
            }
        }
        let tau = reflector(&mut b[i + 1..]);
        {
            let vj = &mut v[j * n..(j + 1) * n];
            vj[i + 1] = 1.0;
            vj[i + 2..].copy_from_slice(&b[i + 2..]);
        }
        b[i + 2..].iter_mut().for_each(|x| *x = 0.0);
        a[i * n..(i + 1) * n].copy_from_slice(&b);
        let (before, rest) = v.split_at(j * n);
        let vj = &rest[..n];
        reflectors.push((vj[i + 1..].to_vec(), tau));
        // s = V[:, ..j]^T v_j; y_j = tau (A v_j - Y[:, ..j] s).
        for (l, wl) in w.iter_mut().enumerate().take(j) {
            *wl = dot(&before[l * n + i + 1..(l + 1) * n], &vj[i + 1..]);
        }
        let (ydone, yrest) = y.split_at_mut(j * n);
        let yj = &mut yrest[..n];
        yj.iter_mut().for_each(|x| *x = 0.0);
        for c in i + 1..n {
            if vj[c] != 0.0 {
                axpy(vj[c], &a[c * n..(c + 1) * n], yj);
            }
        }
        for (l, &wl) in w.iter().enumerate().take(j) {
            axpy(-wl, &ydone[l * n..(l + 1) * n], yj);
        }
        yj.iter_mut().for_each(|x| *x *= tau);
        for r in 0..j {
            let mut acc = 0.0;
            for l in r..j {
                acc += t[r + l * nb] * w[l];
            }
            t[r + j * nb] = -tau * acc;
        }
        t[j + j * nb] = tau;
    }
    let c0 = k + nb;
    let m2 = n - c0;
    if m2 == 0 {
        return;
    }
    let yv = DMatrixView::from_slice(&y, n, nb);
    // Transposed operands are copied (nb rows each): nalgebra's small-size
    // gemm path does not take every stride.
    let v2t = DMatrixView::from_slice_with_strides(&v[c0..], m2, nb, 1, n).transpose();
    let mut am = DMatrixViewMut::from_slice(a, n, n);
    am.view_mut((0, c0), (n, m2)).gemm(-1.0, &yv, &v2t, 1.0);
    // Left: rows k+1.. of columns c0..: W = V1^T A_sub, W <- T^T W, A_sub -= V1 W.
    let m1 = n - k - 1;
    let v1 = DMatrixView::from_slice_with_strides(&v[k + 1..], m1, nb, 1, n);
    let v1t = v1.transpose();
    let mut wm = nalgebra::DMatrix::<f64>::zeros(nb, m2);
    wm.gemm(1.0, &v1t, &am.view((k + 1, c0), (m1, m2)), 0.0);
    let tt = DMatrixView::from_slice(&t, nb, nb).transpose();
    let mut w2 = nalgebra::DMatrix::<f64>::zeros(nb, m2);
    w2.gemm(1.0, &tt, &wm, 0.0);
    am.view_mut((k + 1, c0), (m1, m2)).gemm(-1.0, &v1, &w2, 1.0);
}

/// `Q = P_0 P_1 ... P_{n-3}` accumulated backwards by blocks of [`PANEL`]
/// reflectors, each applied as `I - V T V^T` to the trailing block of Q by
/// matrix products (LAPACK's dorghr/dorgqr order).
fn accumulate_blocked(q: &mut [f64], n: usize, reflectors: &[Reflector]) {
    use nalgebra::{DMatrixView, DMatrixViewMut};
    let total = reflectors.len();
    let mut starts: Vec<usize> = (0..total).step_by(PANEL).collect();
    starts.reverse();
    for k in starts {
        let nb = PANEL.min(total - k);
        let m = n - k - 1;
        let mut v = vec![0.0; m * nb];
        let mut taus = vec![0.0; nb];
        for j in 0..nb {
            let (u, tau) = &reflectors[k + j];
            v[j * m + j..(j + 1) * m].copy_from_slice(u);
            taus[j] = *tau;
        }
        let mut t = vec![0.0; nb * nb];
        triangular_factor(&v, m, nb, &taus, &mut t);
        let vv = DMatrixView::from_slice(&v, m, nb);
        let vt = vv.transpose();
        let tv = DMatrixView::from_slice(&t, nb, nb);
        let mut qm = DMatrixViewMut::from_slice(q, n, n);
        let mut sub = qm.view_mut((k + 1, k + 1), (m, m));
        let mut w = nalgebra::DMatrix::<f64>::zeros(nb, m);
        w.gemm(1.0, &vt, &sub, 0.0);
        let mut tw = nalgebra::DMatrix::<f64>::zeros(nb, m);
        tw.gemm(1.0, &tv, &w, 0.0);
        sub.gemm(-1.0, &vv, &tw, 1.0);
    }
}

/// `A <- P A P` for the reflector `P = I - tau u u^T` acting on rows and
/// columns `k+1..n` (`u` of length `m = n - k - 1`), as one rank-2 update
/// from two passes over the trailing columns instead of three: with `y =
/// A^T u` (rows `k+1..` of each column), `w = A u` (all rows) and `s = u^T
/// A u`,
///
/// ```text
/// P A P = A - u (tau y)^T - (tau w - tau^2 s u) u^T,
/// ```
///
/// an exact rewrite of `(I - tau u u^T) A (I - tau u u^T)` (the form of
/// LAPACK's symmetric dsytd2/dsyr2, used here for the non-symmetric
/// product). Column k is left alone: the caller has already set it to
/// `beta e_1`, which P maps to itself on rows `k+1..`, and P does not
/// touch it from the right. `w` and `y` are scratch vectors of length n.
#[inline(always)]
fn two_sided(a: &mut [f64], n: usize, k: usize, u: &[f64], tau: f64, w: &mut [f64], y: &mut [f64]) {
    let lo = k + 1;
    let w = &mut w[..n];
    w.iter_mut().for_each(|x| *x = 0.0);
    // Pass 1: y_j = u . A[lo.., j] and w += u_j A[:, j], one read of each column.
    for (jj, &uj) in u.iter().enumerate() {
        let c = &a[(lo + jj) * n..(lo + jj + 1) * n];
        y[jj] = dot(u, &c[lo..]);
        axpy(uj, c, w);
    }
    let s: f64 = dot(u, &y[..u.len()]);
    // w' = tau w - tau^2 s u (u lives on rows lo..).
    w.iter_mut().for_each(|x| *x *= tau);
    axpy(-tau * tau * s, u, &mut w[lo..]);
    // Pass 2: A[:, j] -= w' u_j, and A[lo.., j] -= tau y_j u.
    for (jj, &uj) in u.iter().enumerate() {
        let c = &mut a[(lo + jj) * n..(lo + jj + 1) * n];
        let zj = tau * y[jj];
        let (top, bottom) = c.split_at_mut(lo);
        axpy(-uj, &w[..lo], top);
        for ((x, &wi), &ui) in bottom.iter_mut().zip(&w[lo..]).zip(u) {
            *x -= wi * uj + ui * zj;
        }
    }
}

/// `x . y` over the common length.
#[inline]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// `y += alpha x` over the common length.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(a: &[f64], n: usize, i: usize, j: usize) -> f64 {
        a[i + j * n]
    }

    /// `Q H Q^T` reproduces A, `Q^T Q = I` and H is Hessenberg, on a fixed
    /// pseudo-random 7 x 7 matrix (tolerance: 50 n eps relative, a
    /// backward-stable reduction's error).
    #[test]
    fn reduction_reconstructs() {
        let n = 7;
        let a: Vec<f64> = (0..n * n).map(|i| ((i as f64 * 0.754_877_666).fract() - 0.5) * 10.0).collect();
        let mut h = a.clone();
        let q = reduce(&mut h, n, true).expect("q");
        let anorm = norm2(&a);
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(at(&h, n, i, j), 0.0);
            }
        }
        for i in 0..n {
            for j in 0..n {
                let qhq: f64 = (0..n)
                    .flat_map(|k| (0..n).map(move |l| (k, l)))
                    .map(|(k, l)| at(&q, n, i, k) * at(&h, n, k, l) * at(&q, n, j, l))
                    .sum();
                assert!((qhq - at(&a, n, i, j)).abs() < 50.0 * n as f64 * f64::EPSILON * anorm);
                let qtq: f64 = (0..n).map(|k| at(&q, n, k, i) * at(&q, n, k, j)).sum();
                assert!((qtq - if i == j { 1.0 } else { 0.0 }).abs() < 50.0 * n as f64 * f64::EPSILON);
            }
        }
    }

    /// The blocked reduction (orders from [`BLOCKED_FROM`]) on a 150 x 150
    /// pseudo-random matrix: H Hessenberg and the same with and without Q,
    /// `Q^T Q = I`, `Q H Q^T = A` and the trace kept, to a backward-stable
    /// reduction's error (50 n eps relative, as above, in the Frobenius norm).
    #[test]
    fn blocked_reduction_reconstructs() {
        let n = 150;
        assert!(n >= BLOCKED_FROM);
        let a: Vec<f64> = (0..n * n).map(|i| ((i as f64 * 0.754_877_666).fract() - 0.5) * 10.0).collect();
        let mut h = a.clone();
        let q = reduce(&mut h, n, true).expect("q");
        let mut h2 = a.clone();
        assert!(reduce(&mut h2, n, false).is_none());
        assert_eq!(h, h2, "the same H with and without Q");
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(at(&h, n, i, j), 0.0);
            }
        }
        let qm = nalgebra::DMatrix::from_column_slice(n, n, &q);
        let hm = nalgebra::DMatrix::from_column_slice(n, n, &h);
        let am = nalgebra::DMatrix::from_column_slice(n, n, &a);
        let tol = 50.0 * n as f64 * f64::EPSILON;
        let eye = nalgebra::DMatrix::<f64>::identity(n, n);
        assert!((qm.transpose() * &qm - eye).norm() < tol * (n as f64).sqrt());
        assert!((&qm * &hm * qm.transpose() - &am).norm() < tol * am.norm());
        let trace = |m: &[f64]| (0..n).map(|i| m[i + i * n]).sum::<f64>();
        assert!((trace(&h) - trace(&a)).abs() < tol * am.norm());
    }

    /// The reflector maps x to beta e_1 with |beta| = ||x||, sign opposite
    /// to x[0]; also for entries near the underflow threshold.
    #[test]
    fn reflector_maps_to_e1() {
        for scale in [1.0, 1e-300, 1e300] {
            let x0 = [3.0 * scale, 4.0 * scale, 12.0 * scale];
            let mut x = x0;
            let tau = reflector(&mut x);
            assert!((x[0] + 13.0 * scale).abs() <= 1e-15 * 13.0 * scale, "beta {} at scale {scale}", x[0]);
            let u = [1.0, x[1], x[2]];
            let s = tau * dot(&u, &x0);
            let px: Vec<f64> = (0..3).map(|i| x0[i] - s * u[i]).collect();
            assert!((px[0] - x[0]).abs() <= 1e-15 * 13.0 * scale);
            assert!(px[1].abs() <= 1e-15 * 13.0 * scale && px[2].abs() <= 1e-15 * 13.0 * scale);
        }
    }
}
