//! Step 2: real Schur form `H = Z T Z^T` of an upper Hessenberg matrix by
//! the Francis double-shift QR iteration.
//!
//! The algorithm is the implicit double-shift QR step of Golub & Van Loan,
//! *Matrix Computations*, 4th ed. (2013), §7.5.5 (Algorithm 7.5.1, 3 x 3
//! Householder reflectors chasing a bulge down the subdiagonal) inside the
//! deflating loop of §7.5.6 (Algorithm 7.5.2), with the safeguards that
//! LAPACK's small-matrix routine dlahqr adds (as its documentation
//! describes them; Anderson et al., *LAPACK Users' Guide*, 3rd ed., 1999):
//!
//! - **Deflation** by the criterion of Ahues & Tisseur (M. Ahues and
//!   F. Tisseur, "A new deflation criterion for the QR algorithm", LAPACK
//!   Working Note 122, 1997): a subdiagonal `h_{k,k-1}` is neglected when it
//!   is below `ulp (|h_{k-1,k-1}| + |h_kk|)` *and* the product of the
//!   off-diagonal pair is small against the diagonal difference,
//!   `min(|h_{k,k-1}|, |h_{k-1,k}|) max(...)/s <= ulp min(|h_kk|,
//!   |h_{k-1,k-1} - h_kk|) max(...)/s`. This deflates as early as the
//!   classical test where that is safe, and never when it would perturb a
//!   well-conditioned eigenvalue by more than about ulp.
//! - **Exceptional shifts**: after 10 iterations without a deflation the
//!   shifts come from `0.75 s + h_ii` and `-0.4375 s` with `s` the size of
//!   the two subdiagonal entries at the bottom (every 20) or the top (every
//!   other 10) of the active block (Wilkinson's ad hoc shifts, as in
//!   EISPACK hqr: Martin, Peters & Wilkinson, Numer. Math. 14, 1970). They
//!   break the cycles in which the standard Wilkinson double shift can be
//!   caught; the issue-9 wheelset on nalgebra's QR, which has none, is one.
//! - **Real shift pairs**: when the trailing 2 x 2 block has real
//!   eigenvalues, both shifts are set to the one nearer `h_ii`.
//! - **Starting row**: the bulge is introduced at the lowest row m of the
//!   active block below which two consecutive subdiagonal entries are small
//!   enough that the step's fill-in `h_{m,m-1} (|v_2| + |v_3|)` is below ulp
//!   times the diagonal there (GVL §7.5.6; EISPACK hqr).
//! - **Standardised 2 x 2 blocks**: a deflated 2 x 2 block is rotated into
//!   LAPACK dlanv2's standard form (equal diagonal and off-diagonals of
//!   opposite sign for a complex pair; upper triangular for real
//!   eigenvalues), so that the Schur form holds only genuine complex pairs
//!   in 2 x 2 blocks, which the eigenvector step relies on.
//! - An iteration cap of `iterations_per_eigenvalue * max(10, n)` per
//!   active block (dlahqr uses 30).
//!
//! Column-major storage as in [`super::hessenberg`].

use super::hessenberg::{hypot, reflector};
use num_complex::Complex64;

/// How many QR iterations one active block may take, per row of the
/// matrix, before the iteration is declared not convergent (dlahqr: 30).
pub const DEFAULT_ITERATIONS_PER_EIGENVALUE: usize = 30;

/// Iterations without a deflation between exceptional shifts (dlahqr: 10).
const EXCEPTIONAL_INTERVAL: usize = 10;

/// Wilkinson's exceptional-shift coefficients (EISPACK hqr, dlahqr).
pub(crate) const EXCEPTIONAL_DIAGONAL: f64 = 0.75;
pub(crate) const EXCEPTIONAL_OFF_DIAGONAL: f64 = -0.4375;

/// The QR iteration did not converge within the iteration cap; `index` is
/// the row of the active block's bottom (0-based) still not deflated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct NotConverged {
    pub index: usize,
    pub iterations: usize,
}

/// Standardised Schur factorisation of a real 2 x 2 matrix (LAPACK dlanv2's
/// contract): `[a b; c d] = [cs -sn; sn cs] [aa bb; cc dd] [cs sn; -sn cs]`
/// with either `cc = 0` (real eigenvalues `aa`, `dd`) or `aa = dd` and
/// `bb cc < 0` (eigenvalues `aa +- i sqrt(-bb cc)`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Standard2x2 {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub cs: f64,
    pub sn: f64,
}

impl Standard2x2 {
    /// The two eigenvalues; for a complex pair the one with `Im > 0` first.
    pub fn eigenvalues(&self) -> (Complex64, Complex64) {
        if self.c == 0.0 {
            (Complex64::new(self.a, 0.0), Complex64::new(self.d, 0.0))
        } else {
            let wi = self.b.abs().sqrt() * self.c.abs().sqrt();
            (Complex64::new(self.a, wi), Complex64::new(self.d, -wi))
        }
    }
}

/// The rotation that standardises `[a b; c d]` (see [`Standard2x2`]).
///
/// Real eigenvalues are computed as `d + z` and `d - bcmax bcmis / z` with
/// `z = p + sign(p) sqrt(p^2 + bc)`, `p = (a - d)/2`, which avoids the
/// cancellation of the textbook formula; otherwise a first rotation makes
/// the diagonal equal (angle from `tan 2 theta = (a - d)/(b + c)`), after
/// which the block is either a complex pair in standard form or, when `b`
/// and `c` have the same sign, is triangularised by a second rotation.
pub(crate) fn standardize(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> Standard2x2 {
    let eps = f64::EPSILON;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = p / scale * p + bcmax / scale * bcmis;
        if z >= 4.0 * eps {
            // Real eigenvalues.
            z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            a = d + z;
            d -= bcmax / z * bcmis;
            let tau = hypot(c, z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or almost equal real eigenvalues: make the diagonal equal.
            let sigma = b + c;
            let tau = hypot(sigma, temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
            // [aa bb; cc dd] = [a b; c d] [cs -sn; sn cs]
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            // [a b; c d] = [cs sn; -sn cs] [aa bb; cc dd]
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let mean = 0.5 * (a + d);
            a = mean;
            d = mean;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues: triangularise.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = mean + p;
                        d = mean - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    Standard2x2 { a, b, c, d, cs, sn }
}

/// Whether the subdiagonal `h_{k,k-1}` of the n x n column-major Hessenberg
/// `h` may be set to zero: below `smlnum`, or below `ulp (|h_{k-1,k-1}| +
/// |h_kk|)` (neighbouring subdiagonals when both are zero) and passing the
/// Ahues-Tisseur test (LAWN 122; module documentation).
#[inline(always)]
pub(crate) fn negligible(h: &[f64], n: usize, k: usize, smlnum: f64) -> bool {
    let at = |i: usize, j: usize| i + j * n;
    let ulp = f64::EPSILON;
    let hkk1 = h[at(k, k - 1)].abs();
    if hkk1 <= smlnum {
        return true;
    }
    let mut tst = h[at(k - 1, k - 1)].abs() + h[at(k, k)].abs();
    if tst == 0.0 {
        if k >= 2 {
            tst += h[at(k - 1, k - 2)].abs();
        }
        if k + 1 < n {
            tst += h[at(k + 1, k)].abs();
        }
    }
    if hkk1 <= ulp * tst {
        let hk1k = h[at(k - 1, k)].abs();
        let ab = hkk1.max(hk1k);
        let ba = hkk1.min(hk1k);
        let hkk = h[at(k, k)].abs();
        let diff = (h[at(k - 1, k - 1)] - h[at(k, k)]).abs();
        let aa = hkk.max(diff);
        let bb = hkk.min(diff);
        let s = aa + ab;
        if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
            return true;
        }
    }
    false
}

/// Francis double-shift QR on the n x n upper Hessenberg `h` (column-major).
///
/// With `want_t`, `h` is overwritten by the full quasi-triangular Schur form
/// T (standardised 2 x 2 blocks; entries below the subdiagonal zero);
/// otherwise only the diagonal blocks are meaningful. With `z` (n x n,
/// column-major, e.g. the Hessenberg Q), the transformations are
/// accumulated into it: on exit `A = Z T Z^T` when `z` held Q. Returns the
/// eigenvalues in Schur order, a complex pair as `(+Im, -Im)` in
/// consecutive positions.
#[allow(clippy::manual_is_multiple_of)]
#[inline(always)]
pub(crate) fn francis_qr(
    h: &mut [f64],
    n: usize,
    mut z: Option<&mut [f64]>,
    want_t: bool,
    iterations_per_eigenvalue: usize,
) -> Result<Vec<Complex64>, NotConverged> {
    debug_assert_eq!(h.len(), n * n);
    let mut w = vec![Complex64::new(0.0, 0.0); n];
    if n == 0 {
        return Ok(w);
    }
    if n == 1 {
        w[0] = Complex64::new(h[0], 0.0);
        return Ok(w);
    }
    let at = |i: usize, j: usize| i + j * n;
    // Entries below the subdiagonal are zero in exact arithmetic; clear them.
    for j in 0..n.saturating_sub(3) {
        h[at(j + 2, j)] = 0.0;
        h[at(j + 3, j)] = 0.0;
    }
    if n >= 3 {
        h[at(n - 1, n - 3)] = 0.0;
    }
    let ulp = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    let smlnum = safmin * (n as f64 / ulp);
    let itmax = iterations_per_eigenvalue.max(1) * n.max(10);
    // Rows/columns that a transformation must update: the whole matrix when
    // T is wanted, only the active block otherwise.
    let (mut i1, mut i2) = (0usize, n - 1);
    let mut kdefl = 0usize;
    // The active block is rows/columns l..=i; `i` moves up as it deflates.
    let mut i = n as isize - 1;
    let mut v = [0.0f64; 3];
    while i >= 0 {
        let iu = i as usize;
        let mut l = 0usize;
        let mut converged = false;
        let mut its = 0;
        while its <= itmax {
            // A single small subdiagonal splits the block.
            let mut k = iu;
            while k > l {
                if negligible(h, n, k, smlnum) {
                    break;
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[at(l, l - 1)] = 0.0;
            }
            if l + 1 >= iu {
                converged = true;
                break;
            }
            kdefl += 1;
            if !want_t {
                i1 = l;
                i2 = iu;
            }
            // Shifts: the eigenvalues of a 2 x 2 block. (`%` rather than
            // `is_multiple_of`, which needs a newer rustc than the MSRV 1.80.)
            let (h11, h12, h21, h22);
            if kdefl % (2 * EXCEPTIONAL_INTERVAL) == 0 {
                let s = h[at(iu, iu - 1)].abs() + h[at(iu - 1, iu - 2)].abs();
                h11 = EXCEPTIONAL_DIAGONAL * s + h[at(iu, iu)];
                h12 = EXCEPTIONAL_OFF_DIAGONAL * s;
                h21 = s;
                h22 = h11;
            } else if kdefl % EXCEPTIONAL_INTERVAL == 0 {
                let s = h[at(l + 1, l)].abs() + h[at(l + 2, l + 1)].abs();
                h11 = EXCEPTIONAL_DIAGONAL * s + h[at(l, l)];
                h12 = EXCEPTIONAL_OFF_DIAGONAL * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[at(iu - 1, iu - 1)];
                h21 = h[at(iu, iu - 1)];
                h12 = h[at(iu - 1, iu)];
                h22 = h[at(iu, iu)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                (rt1r, rt1i, rt2r, rt2i) = (0.0, 0.0, 0.0, 0.0);
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    // Real shifts: use the one nearer h22 twice.
                    let (r1, r2) = (tr + rtdisc, tr - rtdisc);
                    let r = if (r1 - h22).abs() <= (r2 - h22).abs() { r1 } else { r2 };
                    rt1r = r * s;
                    rt2r = rt1r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // Lowest start row m with negligible fill-in from the bulge.
            let mut m = iu - 2;
            loop {
                let h21s0 = h[at(m + 1, m)];
                let s = (h[at(m, m)] - rt2r).abs() + rt2i.abs() + h21s0.abs();
                let h21s = h21s0 / s;
                v[0] = h21s * h[at(m, m + 1)] + (h[at(m, m)] - rt1r) * ((h[at(m, m)] - rt2r) / s) - rt1i * (rt2i / s);
                v[1] = h21s * (h[at(m, m)] + h[at(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[at(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[at(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs() * (h[at(m - 1, m - 1)].abs() + h[at(m, m)].abs() + h[at(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // The double-shift step: chase the bulge from row m to the bottom.
            for k in m..iu {
                let nr = 3.min(iu - k + 1);
                if k > m {
                    for r in 0..nr {
                        v[r] = h[at(k + r, k - 1)];
                    }
                }
                let t1 = reflector(&mut v[..nr]);
                if k > m {
                    h[at(k, k - 1)] = v[0];
                    h[at(k + 1, k - 1)] = 0.0;
                    if k + 2 <= iu {
                        h[at(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // The step's first reflector leaves only h_{m,m-1}, scaled.
                    h[at(k, k - 1)] *= 1.0 - t1;
                }
                if t1 == 0.0 {
                    continue;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    // Rows k..k+2 of columns k..=i2: one chunk of n per column.
                    for c in h[at(k, k)..].chunks_mut(n).take(i2 + 1 - k) {
                        let sum = c[0] + v2 * c[1] + v3 * c[2];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                        c[2] -= sum * t3;
                    }
                    let last = (k + 3).min(iu);
                    apply3(h, n, k, i1, last + 1, [t1, t2, t3], v2, v3);
                    if let Some(z) = z.as_deref_mut() {
                        apply3(z, n, k, 0, n, [t1, t2, t3], v2, v3);
                    }
                } else {
                    for c in h[at(k, k)..].chunks_mut(n).take(i2 + 1 - k) {
                        let sum = c[0] + v2 * c[1];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                    }
                    apply2(h, n, k, i1, iu + 1, t1, t2, v2);
                    if let Some(z) = z.as_deref_mut() {
                        apply2(z, n, k, 0, n, t1, t2, v2);
                    }
                }
            }
            its += 1;
        }
        if !converged {
            return Err(NotConverged { index: iu, iterations: its });
        }
        if l == iu {
            w[iu] = Complex64::new(h[at(iu, iu)], 0.0);
        } else {
            // A 2 x 2 block at rows/columns i-1, i.
            let p = iu - 1;
            let st = standardize(h[at(p, p)], h[at(p, iu)], h[at(iu, p)], h[at(iu, iu)]);
            h[at(p, p)] = st.a;
            h[at(p, iu)] = st.b;
            h[at(iu, p)] = st.c;
            h[at(iu, iu)] = st.d;
            let (e1, e2) = st.eigenvalues();
            w[p] = e1;
            w[iu] = e2;
            if want_t {
                // Rows p, i of the columns right of the block.
                for j in iu + 1..=i2 {
                    let (x, y) = (h[at(p, j)], h[at(iu, j)]);
                    h[at(p, j)] = st.cs * x + st.sn * y;
                    h[at(iu, j)] = st.cs * y - st.sn * x;
                }
                // Columns p, i of the rows above the block.
                rotate_columns(h, n, p, i1, p, st.cs, st.sn);
            }
            if let Some(z) = z.as_deref_mut() {
                rotate_columns(z, n, p, 0, n, st.cs, st.sn);
            }
        }
        kdefl = 0;
        i = l as isize - 1;
    }
    Ok(w)
}

/// Columns k, k+1, k+2 (rows r0..r1) times the reflector `I - t1 u u^T`,
/// `u = [1, v2, v3]`, `t = [t1, t1 v2, t1 v3]`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn apply3(a: &mut [f64], n: usize, k: usize, r0: usize, r1: usize, t: [f64; 3], v2: f64, v3: f64) {
    let (left, right) = a.split_at_mut((k + 1) * n);
    let c0 = &mut left[k * n + r0..k * n + r1];
    let (c1, c2) = right.split_at_mut(n);
    let (c1, c2) = (&mut c1[r0..r1], &mut c2[r0..r1]);
    for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let sum = *x0 + v2 * *x1 + v3 * *x2;
        *x0 -= sum * t[0];
        *x1 -= sum * t[1];
        *x2 -= sum * t[2];
    }
}

/// Columns k, k+1 (rows r0..r1) times the reflector `I - t1 u u^T`, `u = [1, v2]`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn apply2(a: &mut [f64], n: usize, k: usize, r0: usize, r1: usize, t1: f64, t2: f64, v2: f64) {
    let (left, right) = a.split_at_mut((k + 1) * n);
    let c0 = &mut left[k * n + r0..k * n + r1];
    let c1 = &mut right[r0..r1];
    for (x0, x1) in c0.iter_mut().zip(c1.iter_mut()) {
        let sum = *x0 + v2 * *x1;
        *x0 -= sum * t1;
        *x1 -= sum * t2;
    }
}

/// Columns k, k+1 (rows r0..r1): `[x y] <- [x y] [cs -sn; sn cs]`, i.e.
/// `x' = cs x + sn y`, `y' = cs y - sn x`.
#[inline(always)]
pub(crate) fn rotate_columns(a: &mut [f64], n: usize, k: usize, r0: usize, r1: usize, cs: f64, sn: f64) {
    let (left, right) = a.split_at_mut((k + 1) * n);
    let c0 = &mut left[k * n + r0..k * n + r1];
    let c1 = &mut right[r0..r1];
    for (x, y) in c0.iter_mut().zip(c1.iter_mut()) {
        let (xv, yv) = (*x, *y);
        *x = cs * xv + sn * yv;
        *y = cs * yv - sn * xv;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard form's contract on representative blocks: the rotation
    /// reproduces the block, and the form is triangular or a standard pair
    /// (tolerance 8 eps relative to the block's size).
    #[test]
    fn standardize_contract() {
        let cases = [
            [1.0, 2.0, 3.0, 4.0],    // real, distinct
            [1.0, -2.0, 3.0, 1.5],   // complex
            [2.0, 1.0, 0.0, 2.0],    // already triangular
            [2.0, 0.0, 1.0, 3.0],    // b = 0: swap
            [1.0, 1e-9, -1e-9, 1.0], // tiny complex
            [5.0, 3.0, 3.0, 5.0],    // equal diagonal, real
            [0.0, 1.0, -4.0, 0.0],   // pure imaginary
        ];
        for [a, b, c, d] in cases {
            let st = standardize(a, b, c, d);
            let (cs, sn) = (st.cs, st.sn);
            // R^T [a b; c d] R with R = [cs -sn; sn cs] must equal [aa bb; cc dd].
            let r = [[cs, -sn], [sn, cs]];
            let m = [[a, b], [c, d]];
            let mut out = [[0.0; 2]; 2];
            for (i, row) in out.iter_mut().enumerate() {
                for (j, o) in row.iter_mut().enumerate() {
                    *o = (0..2)
                        .flat_map(|k| (0..2).map(move |l| (k, l)))
                        .map(|(k, l)| r[k][i] * m[k][l] * r[l][j])
                        .sum();
                }
            }
            let scale = a.abs() + b.abs() + c.abs() + d.abs();
            let tol = 8.0 * f64::EPSILON * scale;
            assert!(
                (out[0][0] - st.a).abs() <= tol && (out[0][1] - st.b).abs() <= tol,
                "{a} {b} {c} {d}: {st:?} vs {out:?}"
            );
            assert!(
                (out[1][0] - st.c).abs() <= tol && (out[1][1] - st.d).abs() <= tol,
                "{a} {b} {c} {d}: {st:?} vs {out:?}"
            );
            assert!(st.c == 0.0 || (st.a == st.d && st.b * st.c < 0.0), "{st:?}");
            assert!((cs * cs + sn * sn - 1.0).abs() < 4.0 * f64::EPSILON);
        }
    }

    /// A permutation-like cycle on which the unshifted and the Wilkinson
    /// double-shift QR stall (eigenvalues the 4th roots of unity, all of
    /// modulus 1: no shift separates them); the exceptional shifts resolve it.
    #[test]
    fn cyclic_matrix_converges() {
        let n = 4;
        let mut h = vec![0.0; n * n];
        for i in 1..n {
            h[i + (i - 1) * n] = 1.0;
        }
        h[(n - 1) * n] = 1.0;
        let w = francis_qr(&mut h, n, None, true, DEFAULT_ITERATIONS_PER_EIGENVALUE).expect("converges");
        let mut got: Vec<Complex64> = w;
        got.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        let want =
            [Complex64::new(-1.0, 0.0), Complex64::new(0.0, -1.0), Complex64::new(0.0, 1.0), Complex64::new(1.0, 0.0)];
        for (g, e) in got.iter().zip(want) {
            assert!((g - e).norm() < 1e-14, "{got:?}");
        }
    }
}
