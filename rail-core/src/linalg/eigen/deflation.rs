//! Aggressive early deflation (AED) for [`super::multishift`]: K. Braman,
//! R. Byers and R. Mathias, "The multishift QR algorithm. Part II:
//! Aggressive early deflation", SIAM J. Matrix Anal. Appl. 23 (2002)
//! 948-973, in the form of LAPACK's dlaqr3 (as its documentation describes
//! it), with the reordering of the window's Schur form by swaps of
//! adjacent diagonal blocks (dtrexc / dlaexc; Bai & Demmel 1993).

use super::hessenberg::{self, reflector};
use super::multishift::{apply_outside, Target};
use super::schur::{self, francis_qr, standardize, Standard2x2};
use nalgebra::{DMatrix, DMatrixView};
use num_complex::Complex64;

/// Aggressive early deflation on the trailing `nw x nw` window of the
/// active block `ktop..=kbot` (dlaqr3's method; module documentation).
/// Returns how many eigenvalues were deflated (stored in `w` at their rows)
/// and the window's other eigenvalues, the candidate shifts. If the
/// window's QR does not converge, nothing is deflated and there are no
/// candidate shifts (H is unchanged).
#[inline(always)]
pub(super) fn deflation_window(
    tg: &mut Target<'_>,
    ktop: usize,
    kbot: usize,
    nw: usize,
    iterations_per_eigenvalue: usize,
    smlnum: f64,
    w: &mut [Complex64],
) -> (usize, Vec<Complex64>) {
    let n = tg.n;
    let at = |i: usize, j: usize| i + j * n;
    let jw = nw.min(kbot - ktop + 1);
    let kwtop = kbot + 1 - jw;
    let s = if kwtop == ktop { 0.0 } else { tg.h[at(kwtop, kwtop - 1)] };
    let mut t = vec![0.0; jw * jw];
    for j in 0..jw {
        for i in 0..(j + 2).min(jw) {
            t[i + j * jw] = tg.h[at(kwtop + i, kwtop + j)];
        }
    }
    let mut v = vec![0.0; jw * jw];
    for i in 0..jw {
        v[i + i * jw] = 1.0;
    }
    let Ok(_) = francis_qr(&mut t, jw, Some(&mut v), true, iterations_per_eigenvalue) else {
        return (0, Vec::new());
    };
    // dlaqr3's test, from the bottom of T: the spike entries of a 1 x 1
    // block (a 2 x 2 block) below ulp |t_kk| (ulp (|t_kk| + sqrt|t_{k,k-1}|
    // sqrt|t_{k-1,k}|)), or smlnum; |s| stands in for a zero block. A block
    // that fails is moved to the top of the untested part (`ilst`) and the
    // next one below tested; if a move is refused, the rest is kept.
    let ulp = f64::EPSILON;
    let mut kept = jw;
    let mut ilst = 0;
    while ilst < kept {
        let k = kept - 1;
        let size = block_ending_at(&t, jw, k);
        let tt = |i: usize, j: usize| t[i + j * jw];
        let spike = |j: usize| (s * v[j * jw]).abs();
        let (bsize, biggest) = if size == 2 {
            (tt(k, k).abs() + tt(k, k - 1).abs().sqrt() * tt(k - 1, k).abs().sqrt(), spike(k).max(spike(k - 1)))
        } else {
            (tt(k, k).abs(), spike(k))
        };
        let bsize = if bsize == 0.0 { s.abs() } else { bsize };
        if biggest <= smlnum.max(ulp * bsize) {
            kept -= size;
            continue;
        }
        let start = kept - size;
        if start == ilst {
            ilst += size;
            continue;
        }
        match move_block_up(&mut t, &mut v, jw, start, size, ilst) {
            Some(moved) => ilst += moved,
            None => break,
        }
    }
    let nd = jw - kept;
    if nd == 0 {
        return (0, eigenvalues_of(&t, jw, 0, jw));
    }
    let deflated = eigenvalues_of(&t, jw, kept, jw);
    w[kwtop + kept..=kbot].copy_from_slice(&deflated);
    let shifts = eigenvalues_of(&t, jw, 0, kept);
    if kept > 1 && s != 0.0 {
        // Reflect the kept part of the spike to beta e_1 ...
        let mut u: Vec<f64> = (0..kept).map(|j| s * v[j * jw]).collect();
        let tau = reflector(&mut u);
        u[0] = 1.0;
        if tau != 0.0 {
            // ... from the left on rows 0..kept (all columns), from the
            // right on columns 0..kept of T (rows 0..kept; below is zero)
            // and of V.
            for j in 0..jw {
                let c = &mut t[j * jw..j * jw + kept];
                let d = tau * hessenberg::dot(&u, c);
                hessenberg::axpy(-d, &u, c);
            }
            reflect_columns(&mut t, jw, kept, kept, &u, tau);
            reflect_columns(&mut v, jw, jw, kept, &u, tau);
        }
        // ... and return the kept block to Hessenberg form.
        if kept > 2 {
            let mut b = vec![0.0; kept * kept];
            for j in 0..kept {
                b[j * kept..(j + 1) * kept].copy_from_slice(&t[j * jw..j * jw + kept]);
            }
            let q = hessenberg::reduce(&mut b, kept, true).unwrap_or_default();
            for j in 0..kept {
                t[j * jw..j * jw + kept].copy_from_slice(&b[j * kept..(j + 1) * kept]);
            }
            let qv = DMatrixView::from_slice(&q, kept, kept);
            if kept < jw {
                let right = DMatrix::from_fn(kept, jw - kept, |i, j| t[i + (kept + j) * jw]);
                let mut out = DMatrix::<f64>::zeros(kept, jw - kept);
                out.gemm_tr(1.0, &qv, &right, 0.0);
                for j in 0..jw - kept {
                    for i in 0..kept {
                        t[i + (kept + j) * jw] = out[(i, j)];
                    }
                }
            }
            let left = DMatrix::from_column_slice(jw, kept, &v[..jw * kept]);
            let mut out = DMatrix::<f64>::zeros(jw, kept);
            out.gemm(1.0, &left, &qv, 0.0);
            v[..jw * kept].copy_from_slice(out.as_slice());
        }
    }
    // Copy T back (zero below the subdiagonal) with the new spike entry.
    if kwtop > 0 {
        tg.h[at(kwtop, kwtop - 1)] = s * v[0];
    }
    for j in 0..jw {
        for i in 0..jw {
            tg.h[at(kwtop + i, kwtop + j)] = if i <= j + 1 { t[i + j * jw] } else { 0.0 };
        }
    }
    apply_outside(tg, ktop, kbot, kwtop, kbot, &v);
    (nd, shifts)
}

/// Columns `0..ncols` (rows `0..nrows`) of the column-major `a` (leading
/// dimension `ld`) times `I - tau u u^T`.
#[inline(always)]
fn reflect_columns(a: &mut [f64], ld: usize, nrows: usize, ncols: usize, u: &[f64], tau: f64) {
    let mut y = vec![0.0; nrows];
    for (j, &uj) in u.iter().enumerate().take(ncols) {
        hessenberg::axpy(uj, &a[j * ld..j * ld + nrows], &mut y);
    }
    for (j, &uj) in u.iter().enumerate().take(ncols) {
        hessenberg::axpy(-tau * uj, &y, &mut a[j * ld..j * ld + nrows]);
    }
}

/// The eigenvalues of rows `from..to` of the quasi-triangular T (order
/// `m`, standardised blocks), in order, a pair as `(+Im, -Im)`.
#[inline(always)]
fn eigenvalues_of(t: &[f64], m: usize, from: usize, to: usize) -> Vec<Complex64> {
    let mut out = Vec::with_capacity(to - from);
    let mut j = from;
    while j < to {
        let size = if j + 1 < to && t[j + 1 + j * m] != 0.0 { 2 } else { 1 };
        let e = block_eigenvalues(t, m, j, size);
        out.extend_from_slice(&e[..size]);
        j += size;
    }
    out
}

/// The eigenvalues of the standardised diagonal block of T (order `m`,
/// column-major) starting at row `j`, of order `size`.
#[inline(always)]
fn block_eigenvalues(t: &[f64], m: usize, j: usize, size: usize) -> [Complex64; 2] {
    if size == 1 {
        let x = Complex64::new(t[j + j * m], 0.0);
        return [x, x];
    }
    let (a, b, c, d) = (t[j + j * m], t[j + (j + 1) * m], t[j + 1 + j * m], t[j + 1 + (j + 1) * m]);
    let st = Standard2x2 { a, b, c, d, cs: 1.0, sn: 0.0 };
    let (e1, e2) = st.eigenvalues();
    [e1, e2]
}

/// Order (1 or 2) of the diagonal block of T that ends at row `e`.
#[inline(always)]
fn block_ending_at(t: &[f64], m: usize, e: usize) -> usize {
    if e > 0 && t[e + (e - 1) * m] != 0.0 {
        2
    } else {
        1
    }
}

/// Moves the diagonal block of T (order `m`) starting at row `from` up to
/// row `to` by swaps with the block above (LAPACK dtrexc's method),
/// accumulating the rotations into V (order `m`). Returns the order of the
/// moved block at `to`, or `None` if a swap was refused or a 2 x 2 block
/// split into two real eigenvalues on the way (T and V are then a valid
/// Schur form with the block part-way).
#[inline(always)]
fn move_block_up(t: &mut [f64], v: &mut [f64], m: usize, from: usize, size: usize, to: usize) -> Option<usize> {
    let mut here = from;
    while here > to {
        let above = block_ending_at(t, m, here - 1);
        let start = here - above;
        if !swap_blocks(t, v, m, start, above, size) {
            return None;
        }
        if size == 2 && t[start + 1 + start * m] == 0.0 {
            return None;
        }
        here = start;
    }
    Some(size)
}

/// Swaps the adjacent diagonal blocks `T11` (rows `j..j+p`) and `T22` (rows
/// `j+p..j+p+q`), `p, q` in {1, 2}, of the quasi-triangular T (order `m`)
/// by an orthogonal similarity accumulated into V: the method of Z. Bai and
/// J. W. Demmel, "On swapping diagonal blocks in real Schur form", Linear
/// Algebra Appl. 186 (1993) 73-95, as LAPACK's dlaexc documents it. The
/// Sylvester equation `T11 X - X T22 = T12` gives the invariant subspace
/// `[-X; I]` of T22's eigenvalues, whose QR factor Q makes `Q^T D Q`
/// block upper triangular with the blocks exchanged. The swap is refused
/// (nothing changed, `false`) when the exchanged form's lower-left block
/// exceeds `10 ulp max|D|` (dlaexc's threshold) or X is not finite; 2 x 2
/// blocks are re-standardised after it.
// Index loops over the 4 x 4 (at most) blocks read as the formulas do.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn swap_blocks(t: &mut [f64], v: &mut [f64], m: usize, j: usize, p: usize, q: usize) -> bool {
    let k = p + q;
    let at = |i: usize, c: usize| i + c * m;
    // D = T(j..j+k, j..j+k), row-major k x k copy.
    let mut d = [[0.0f64; 4]; 4];
    let mut dnorm = 0.0f64;
    for (r, row) in d.iter_mut().enumerate().take(k) {
        for (c, x) in row.iter_mut().enumerate().take(k) {
            *x = t[at(j + r, j + c)];
            dnorm = dnorm.max(x.abs());
        }
    }
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE / ulp;
    // Kronecker form of the Sylvester equation, unknown X[a][b] at a + b p.
    let np = p * q;
    let mut a = [[0.0f64; 4]; 4];
    let mut x = [0.0f64; 4];
    for b in 0..q {
        for r in 0..p {
            let row = r + b * p;
            x[row] = d[r][p + b];
            for c in 0..p {
                a[row][c + b * p] += d[r][c];
            }
            for e in 0..q {
                a[row][r + e * p] -= d[p + e][p + b];
            }
        }
    }
    // Gaussian elimination with complete pivoting; a tiny pivot is raised
    // to max(ulp max|A|, smlnum), as dlasy2 does (the swap is then checked
    // by the threshold below).
    let amax = a.iter().flatten().fold(0.0f64, |s, y| s.max(y.abs()));
    let smin = (ulp * amax).max(smlnum);
    let mut colp = [0usize, 1, 2, 3];
    for s in 0..np {
        let (mut pr, mut pc, mut big) = (s, s, -1.0);
        for (r, row) in a.iter().enumerate().take(np).skip(s) {
            for (c, y) in row.iter().enumerate().take(np).skip(s) {
                if y.abs() > big {
                    (pr, pc, big) = (r, c, y.abs());
                }
            }
        }
        a.swap(s, pr);
        x.swap(s, pr);
        if pc != s {
            for row in a.iter_mut() {
                row.swap(s, pc);
            }
            colp.swap(s, pc);
        }
        if a[s][s].abs() < smin {
            a[s][s] = smin;
        }
        for r in s + 1..np {
            let f = a[r][s] / a[s][s];
            for c in s..np {
                a[r][c] -= f * a[s][c];
            }
            x[r] -= f * x[s];
        }
    }
    let mut y = [0.0f64; 4];
    for s in (0..np).rev() {
        let mut acc = x[s];
        for c in s + 1..np {
            acc -= a[s][c] * y[c];
        }
        y[s] = acc / a[s][s];
    }
    let mut xs = [0.0f64; 4];
    for s in 0..np {
        xs[colp[s]] = y[s];
    }
    if xs.iter().any(|z| !z.is_finite()) {
        return false;
    }
    // Q = H_0 ... H_{q-1}: Householder QR of G = [-X; I] (k x q).
    let mut g = [[0.0f64; 2]; 4];
    for c in 0..q {
        for r in 0..p {
            g[r][c] = -xs[r + c * p];
        }
        g[p + c][c] = 1.0;
    }
    let mut qm = [[0.0f64; 4]; 4];
    for (i, row) in qm.iter_mut().enumerate().take(k) {
        row[i] = 1.0;
    }
    for c in 0..q {
        let mut u: Vec<f64> = (c..k).map(|r| g[r][c]).collect();
        let tau = reflector(&mut u);
        u[0] = 1.0;
        if tau == 0.0 {
            continue;
        }
        for cc in c + 1..q {
            let s: f64 = (c..k).map(|r| u[r - c] * g[r][cc]).sum();
            for r in c..k {
                g[r][cc] -= tau * s * u[r - c];
            }
        }
        for row in qm.iter_mut().take(k) {
            let s: f64 = (c..k).map(|r| row[r] * u[r - c]).sum();
            for r in c..k {
                row[r] -= tau * s * u[r - c];
            }
        }
    }
    // Test Q^T D Q before touching T.
    let mut qd = [[0.0f64; 4]; 4];
    for r in 0..k {
        for c in 0..k {
            qd[r][c] = (0..k).map(|l| qm[l][r] * d[l][c]).sum();
        }
    }
    let mut dq = [[0.0f64; 4]; 4];
    for r in 0..k {
        for c in 0..k {
            dq[r][c] = (0..k).map(|l| qd[r][l] * qm[l][c]).sum();
        }
    }
    let thresh = (10.0 * ulp * dnorm).max(smlnum);
    let lower = (q..k).flat_map(|r| (0..q).map(move |c| (r, c))).fold(0.0f64, |s, (r, c)| s.max(dq[r][c].abs()));
    if !(lower <= thresh) {
        return false;
    }
    // Rows j..j+k of T (columns j..m) by Q^T; columns j..j+k (rows 0..j+k)
    // of T and all of V by Q.
    let mut tmp = [0.0f64; 4];
    for c in j..m {
        for (r, out) in tmp.iter_mut().enumerate().take(k) {
            *out = (0..k).map(|l| qm[l][r] * t[at(j + l, c)]).sum();
        }
        for r in 0..k {
            t[at(j + r, c)] = tmp[r];
        }
    }
    right_multiply(t, m, j + k, j, k, &qm);
    right_multiply(v, m, m, j, k, &qm);
    for r in q..k {
        for c in 0..q {
            t[at(j + r, j + c)] = 0.0;
        }
    }
    for (start, size) in [(j, q), (j + q, p)] {
        if size == 2 {
            restandardize(t, v, m, start);
        }
    }
    true
}

/// Columns `j..j+k` of rows `0..rows` of the column-major `a` (order `m`)
/// times the k x k `q` (row-major).
#[inline(always)]
fn right_multiply(a: &mut [f64], m: usize, rows: usize, j: usize, k: usize, q: &[[f64; 4]; 4]) {
    let mut tmp = [0.0f64; 4];
    for r in 0..rows {
        for (c, out) in tmp.iter_mut().enumerate().take(k) {
            *out = (0..k).map(|l| a[r + (j + l) * m] * q[l][c]).sum();
        }
        for c in 0..k {
            a[r + (j + c) * m] = tmp[c];
        }
    }
}

/// Rotates the 2 x 2 diagonal block of T at row `p` into standard form
/// ([`standardize`]), the rest of T and V along.
#[inline(always)]
fn restandardize(t: &mut [f64], v: &mut [f64], m: usize, p: usize) {
    let at = |i: usize, c: usize| i + c * m;
    let q = p + 1;
    let st = standardize(t[at(p, p)], t[at(p, q)], t[at(q, p)], t[at(q, q)]);
    t[at(p, p)] = st.a;
    t[at(p, q)] = st.b;
    t[at(q, p)] = st.c;
    t[at(q, q)] = st.d;
    for c in q + 1..m {
        let (x, y) = (t[at(p, c)], t[at(q, c)]);
        t[at(p, c)] = st.cs * x + st.sn * y;
        t[at(q, c)] = st.cs * y - st.sn * x;
    }
    schur::rotate_columns(t, m, p, 0, p, st.cs, st.sn);
    schur::rotate_columns(v, m, p, 0, m, st.cs, st.sn);
}
