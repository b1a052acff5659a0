//! Step 2 from [`MULTISHIFT_FROM`] on: the real Schur form `H = Z T Z^T`
//! of an upper Hessenberg matrix by the small-bulge multishift QR with
//! aggressive early deflation, the algorithm of LAPACK's dlaqr0
//! (K. Braman, R. Byers and R. Mathias, "The multishift QR algorithm.
//! Part I: Maintaining well-focused shifts and level 3 performance" and
//! "Part II: Aggressive early deflation", SIAM J. Matrix Anal. Appl. 23
//! (2002) 929-947 and 948-973), written from the papers and LAPACK's
//! documentation of dlaqr0, dlaqr3, dlaqr5 and iparmq.
//!
//! One iteration on the active block `ktop..=kbot`:
//!
//! 1. **Aggressive early deflation** ([`deflation_window`], Part II): the
//!    trailing `nw x nw` window is brought to Schur form `T = V^T W V` by
//!    the double-shift QR ([`super::schur::francis_qr`]). Its coupling to
//!    the rest of the block, the single entry `s = h_{kwtop,kwtop-1}`,
//!    becomes the "spike" `s V^T e_1`; an eigenvalue at the bottom of T
//!    whose spike entries are below `ulp` times its size (dlaqr3's test)
//!    is deflated. The others are the next shifts; the spike of those is
//!    reflected to `beta e_1` and their part of T returned to Hessenberg
//!    form, and V is applied to the rest of H and to Z by matrix products.
//! 2. **Multishift sweep** ([`sweep`], Part I): unless AED deflated more
//!    than [`NIBBLE`] % of the window, `ns` shifts drive `ns/2` 3 x 3
//!    bulges chased together down the block, [`BULGE_SPACING`] rows apart.
//!    The chain advances in slabs; a slab's reflectors are applied to the
//!    rows and columns of its diagonal window at once and accumulated in a
//!    small orthogonal U, which updates the far rows and columns of H and
//!    Z by `gemm` (level 3).
//!
//! Deflation in the middle of the block: before each iteration the block's
//! subdiagonal is scanned with the Ahues-Tisseur test of the double-shift
//! QR ([`super::schur::negligible`]), so a block splits where dlaqr5's
//! "vigilant" deflation would split it. Eigenvalues of a window are not
//! reordered: the deflation check runs from the bottom of T and stops at
//! the first eigenvalue that cannot be deflated (dlaqr3 moves it to the
//! top with dtrexc and goes on; that reordering is not written here).
//!
//! Exceptional shifts (dlaqr0): after every [`EXCEPTIONAL_SHIFTS`]
//! iterations without a deflation the shifts are Wilkinson's ad hoc ones
//! built from the bottom subdiagonals (coefficients as in
//! [`super::schur`]), and after [`EXCEPTIONAL_WINDOW`] such iterations the
//! window doubles.

use super::deflation::deflation_window;
use super::hessenberg::reflector;
use super::schur::{self, francis_qr, negligible, standardize, NotConverged};
use nalgebra::{DMatrixView, DMatrixViewMut};
use num_complex::Complex64;

/// Order from which [`multishift_qr`] uses the multishift QR; below it
/// the double-shift QR of [`super::schur`]. LAPACK's iparmq puts this
/// switch at NMIN = 75; measured here (release build, this machine, best
/// of 3 in one process, 24 Dec 2026) it sits higher. The whole `eigen`
/// (balancing to residuals) on the trains of benches/make_train.py at 100
/// km/h, multishift against double-shift: 136 states 12.4 against 6.3 ms,
/// 272: 69 against 55 ms, 544: 283 against 276 ms, 816: 816 against 865
/// ms. The QR with Schur vectors alone on dense random matrices: 300: 71
/// against 85 ms, 500: 226 against 391 ms. The trains are the matrices
/// that matter, so the switch sits between 544 and 816.
pub(crate) const MULTISHIFT_FROM: usize = 600;

/// Orders below which the algorithm itself hands over to the double-shift
/// QR (dlaqr0's NTINY = 15): its windows and bulge chains need room.
const TINY: usize = 15;

/// Skip the sweep and go straight to the next AED when AED deflated more
/// than this percentage of the window (iparmq's NIBBLE = 14).
const NIBBLE: usize = 14;

/// Iterations without deflation after which the window grows (dlaqr0's
/// KEXNW = 5).
const EXCEPTIONAL_WINDOW: usize = 5;

/// Iterations without deflation between exceptional shifts (dlaqr0's
/// KEXSH = 6).
const EXCEPTIONAL_SHIFTS: usize = 6;

/// Window size `3 ns / 2` instead of `ns` above this order (iparmq's
/// KNWSWP = 500).
const WINDOW_SWITCH: usize = 500;

/// Rows between consecutive bulges of a chain. Four (not dlaqr5's tighter
/// three) makes the bulges' reflectors touch disjoint entries at each
/// step, so they can be computed and applied in any order.
const BULGE_SPACING: usize = 4;

/// Number of simultaneous shifts for an active block of order `nh`:
/// iparmq's defaults (ISPEC = 15), an even number of at least 2.
#[inline(always)]
fn shift_count(nh: usize) -> usize {
    let ns = if nh < 30 {
        2
    } else if nh < 60 {
        4
    } else if nh < 150 {
        10
    } else if nh < 590 {
        let log2 = ((nh as f64).ln() / 2f64.ln()).round() as usize;
        10.max(nh / log2.max(1))
    } else if nh < 3000 {
        64
    } else if nh < 6000 {
        128
    } else {
        256
    };
    (ns - ns % 2).max(2)
}

/// Deflation window size for `ns` shifts (iparmq, ISPEC = 13).
#[inline(always)]
fn window_size(nh: usize, ns: usize) -> usize {
    if nh <= WINDOW_SWITCH {
        ns
    } else {
        3 * ns / 2
    }
}

/// Where each transformation goes: rows `i1..` of the columns above a
/// window and columns `..=i2` right of it (the whole matrix with T, only
/// the active block without), and Z if it is accumulated.
pub(super) struct Target<'a> {
    pub h: &'a mut [f64],
    pub n: usize,
    pub z: Option<&'a mut [f64]>,
    pub want_t: bool,
}

/// The QR of step 2 for the n x n upper Hessenberg `h` (column-major), the
/// same contract as [`francis_qr`]: [`small_bulge_qr`] from
/// [`MULTISHIFT_FROM`] on, [`francis_qr`] below (bit for bit as before).
#[inline(always)]
pub(crate) fn multishift_qr(
    h: &mut [f64],
    n: usize,
    z: Option<&mut [f64]>,
    want_t: bool,
    iterations_per_eigenvalue: usize,
) -> Result<Vec<Complex64>, NotConverged> {
    if n < MULTISHIFT_FROM {
        return francis_qr(h, n, z, want_t, iterations_per_eigenvalue);
    }
    small_bulge_qr(h, n, z, want_t, iterations_per_eigenvalue)
}

/// The small-bulge multishift QR with AED (module documentation) at any
/// order from [`TINY`] on ([`francis_qr`] below it); the contract of
/// [`francis_qr`]. The iteration cap is `iterations_per_eigenvalue *
/// max(10, n)` iterations (AED and sweep) in all, as dlaqr0's ITMAX.
// `%` rather than `is_multiple_of`, which needs a newer rustc than the MSRV 1.80.
#[allow(clippy::manual_is_multiple_of)]
#[inline(always)]
pub(crate) fn small_bulge_qr(
    h: &mut [f64],
    n: usize,
    z: Option<&mut [f64]>,
    want_t: bool,
    iterations_per_eigenvalue: usize,
) -> Result<Vec<Complex64>, NotConverged> {
    if n < TINY {
        return francis_qr(h, n, z, want_t, iterations_per_eigenvalue);
    }
    let at = |i: usize, j: usize| i + j * n;
    for j in 0..n - 2 {
        for i in j + 2..n {
            h[at(i, j)] = 0.0;
        }
    }
    let smlnum = f64::MIN_POSITIVE * (n as f64 / f64::EPSILON);
    // dlaqr0's bounds: windows up to (n-1)/3, shifts up to (n-3)/6.
    let nwmax = (n - 1) / 3;
    let nsmax = ((n - 3) / 6).max(2);
    let nsmax = nsmax - nsmax % 2;
    let nsr = shift_count(n).min(nsmax);
    let nwr = window_size(n, shift_count(n)).min(nwmax).max(2);
    let itmax = iterations_per_eigenvalue.max(1) * n.max(10);
    let mut w = vec![Complex64::new(0.0, 0.0); n];
    let mut tg = Target { h, n, z, want_t };
    let mut kbot = n as isize - 1;
    let mut ndfl = 1usize;
    let mut nw = nwr;
    let mut its = 0usize;
    while kbot >= 0 {
        let kb = kbot as usize;
        if its >= itmax {
            return Err(NotConverged { index: kb, iterations: its });
        }
        its += 1;
        // The active block: split at the lowest negligible subdiagonal.
        let mut ktop = kb;
        while ktop > 0 {
            if negligible(tg.h, n, ktop, smlnum) {
                tg.h[at(ktop, ktop - 1)] = 0.0;
                break;
            }
            ktop -= 1;
        }
        let nh = kb - ktop + 1;
        let nwupbd = nh.min(nwmax);
        nw = if ndfl < EXCEPTIONAL_WINDOW { nwupbd.min(nwr) } else { nwupbd.min(2 * nw) };
        if nw < nwmax {
            if nw + 1 >= nh {
                nw = nh;
            } else {
                // One more row when that puts a smaller subdiagonal on top.
                let kwtop = kb + 1 - nw;
                if kwtop >= ktop + 2 && tg.h[at(kwtop, kwtop - 1)].abs() > tg.h[at(kwtop - 1, kwtop - 2)].abs() {
                    nw += 1;
                }
            }
        }
        let (nd, aed_shifts) = deflation_window(&mut tg, ktop, kb, nw, iterations_per_eigenvalue, smlnum, &mut w);
        let kb_new = kb as isize - nd as isize;
        let sweep_now =
            nd == 0 || (100 * nd <= nw * NIBBLE && kb_new - ktop as isize + 1 > MULTISHIFT_FROM.min(nwmax) as isize);
        if sweep_now && kb_new >= ktop as isize + 2 {
            let kb2 = kb_new as usize;
            let ns = nsmax.min(nsr).min((kb2 - ktop).max(2));
            let ns = ns - ns % 2;
            let pairs = if ndfl % EXCEPTIONAL_SHIFTS == 0 {
                exceptional_shifts(tg.h, n, ktop, kb2, ns)
            } else {
                let mut shifts = aed_shifts;
                if shifts.len() <= ns / 2 {
                    shifts = trailing_eigenvalues(tg.h, n, ktop, kb2, ns, iterations_per_eigenvalue);
                }
                choose_shifts(&shifts, ns, tg.h[at(kb2, kb2)])
            };
            sweep(&mut tg, ktop, kb2, &pairs);
        }
        ndfl = if nd > 0 { 1 } else { ndfl + 1 };
        kbot = kb_new;
    }
    Ok(w)
}

/// The orthogonal `u` (order `hi - lo + 1`, column-major) of a similarity
/// already applied to rows and columns `lo..=hi` of H, applied to the rest
/// of the rows `lo..=hi` on the right of the window (`U^T H`, with T), to
/// the rows above it (`H U`: from row 0 with T, from `ktop` without), and
/// to the columns `lo..=hi` of Z (`Z U`), each one matrix product.
#[inline(always)]
pub(super) fn apply_outside(tg: &mut Target, ktop: usize, kbot: usize, lo: usize, hi: usize, u: &[f64]) {
    let n = tg.n;
    let k = hi - lo + 1;
    let uv = DMatrixView::from_slice(u, k, k);
    let i1 = if tg.want_t { 0 } else { ktop };
    let i2 = if tg.want_t { n - 1 } else { kbot };
    if hi < i2 {
        let m = i2 - hi;
        let far = {
            let hv = DMatrixView::from_slice_with_strides(tg.h, n, n, 1, n);
            hv.view((lo, hi + 1), (k, m)).clone_owned()
        };
        let mut hv = DMatrixViewMut::from_slice(tg.h, n, n);
        hv.view_mut((lo, hi + 1), (k, m)).gemm_tr(1.0, &uv, &far, 0.0);
    }
    if i1 < lo {
        let m = lo - i1;
        let far = DMatrixView::from_slice(tg.h, n, n).view((i1, lo), (m, k)).clone_owned();
        let mut hv = DMatrixViewMut::from_slice(tg.h, n, n);
        hv.view_mut((i1, lo), (m, k)).gemm(1.0, &far, &uv, 0.0);
    }
    if let Some(z) = tg.z.as_deref_mut() {
        let far = DMatrixView::from_slice(z, n, n).view((0, lo), (n, k)).clone_owned();
        let mut zv = DMatrixViewMut::from_slice(z, n, n);
        zv.view_mut((0, lo), (n, k)).gemm(1.0, &far, &uv, 0.0);
    }
}

/// Eigenvalues of the trailing `ns x ns` block of the active block, the
/// shifts when AED left too few (dlaqr0); the two of the trailing 2 x 2
/// block if that QR does not converge.
#[inline(always)]
fn trailing_eigenvalues(
    h: &[f64],
    n: usize,
    ktop: usize,
    kbot: usize,
    ns: usize,
    iterations_per_eigenvalue: usize,
) -> Vec<Complex64> {
    let at = |i: usize, j: usize| i + j * n;
    let ns = ns.min(kbot - ktop + 1);
    let ks = kbot + 1 - ns;
    let mut b = vec![0.0; ns * ns];
    for j in 0..ns {
        for i in 0..(j + 2).min(ns) {
            b[i + j * ns] = h[at(ks + i, ks + j)];
        }
    }
    if let Ok(values) = francis_qr(&mut b, ns, None, false, iterations_per_eigenvalue) {
        return values;
    }
    let p = kbot - 1;
    let st = standardize(h[at(p, p)], h[at(p, kbot)], h[at(kbot, p)], h[at(kbot, kbot)]);
    let (a, b) = st.eigenvalues();
    vec![a, b]
}

/// Wilkinson's exceptional shifts (dlaqr0): for each of the `ns/2`
/// trailing 2 x 2 positions, the eigenvalues of `[a ss; c ss a]` with `ss`
/// the two subdiagonals there, `a = 0.75 ss + h_ii`, `c = -0.4375`.
#[inline(always)]
fn exceptional_shifts(h: &[f64], n: usize, ktop: usize, kbot: usize, ns: usize) -> Vec<(Complex64, Complex64)> {
    let at = |i: usize, j: usize| i + j * n;
    let mut pairs = Vec::new();
    let mut i = kbot;
    while pairs.len() < ns / 2 && i > ktop {
        let mut ss = h[at(i, i - 1)].abs();
        if i >= ktop + 2 {
            ss += h[at(i - 1, i - 2)].abs();
        }
        let aa = schur::EXCEPTIONAL_DIAGONAL * ss + h[at(i, i)];
        let st = standardize(aa, ss, schur::EXCEPTIONAL_OFF_DIAGONAL * ss, aa);
        pairs.push(st.eigenvalues());
        if i < ktop + 2 {
            break;
        }
        i -= 2;
    }
    pairs
}

/// The shifts of one sweep from the candidates (eigenvalues in Schur order,
/// complex pairs adjacent): complex conjugate pairs stay together, real
/// shifts are paired in order, the pairs are sorted by decreasing modulus
/// and the last `ns/2` (the smallest) are used, as dlaqr0 does. Two real
/// shifts alone are replaced by the one nearer `h_kbot,kbot`, twice.
#[inline(always)]
fn choose_shifts(shifts: &[Complex64], ns: usize, hkk: f64) -> Vec<(Complex64, Complex64)> {
    let mut pairs = Vec::new();
    let mut real: Option<Complex64> = None;
    let mut k = 0;
    while k < shifts.len() {
        let s = shifts[k];
        if s.im != 0.0 && k + 1 < shifts.len() {
            pairs.push((s, shifts[k + 1]));
            k += 2;
            continue;
        }
        match real.take() {
            Some(r) => pairs.push((r, s)),
            None => real = Some(s),
        }
        k += 1;
    }
    let size = |p: &(Complex64, Complex64)| p.0.re.abs() + p.0.im.abs() + p.1.re.abs() + p.1.im.abs();
    pairs.sort_by(|a, b| size(b).total_cmp(&size(a)));
    let keep = (ns / 2).max(1).min(pairs.len());
    let mut pairs = pairs.split_off(pairs.len() - keep);
    if pairs.len() == 1 && pairs[0].0.im == 0.0 {
        let (a, b) = pairs[0];
        let r = if (a.re - hkk).abs() <= (b.re - hkk).abs() { a } else { b };
        pairs[0] = (r, r);
    }
    pairs
}

/// One multishift sweep: a chain of 3 x 3 bulges, one per shift pair,
/// introduced at `ktop` [`BULGE_SPACING`] rows apart and chased to `kbot`
/// (module documentation). Each bulge is the implicit double-shift step of
/// [`super::schur`] (GVL §7.5.5): the first reflector from the first column
/// of `(H - s_1 I)(H - s_2 I)`, the next ones from the bulge's column.
#[inline(always)]
fn sweep(tg: &mut Target, ktop: usize, kbot: usize, pairs: &[(Complex64, Complex64)]) {
    let nb = pairs.len();
    if nb == 0 || kbot < ktop + 2 {
        return;
    }
    let n = tg.n;
    let at = |i: usize, j: usize| i + j * n;
    // Bulge m's reflector at step s acts on rows/columns p..p+2 (p..p+1 at
    // the bottom), p = ktop + s - BULGE_SPACING m, for p in ktop..kbot.
    let last = (kbot - 1 - ktop) + BULGE_SPACING * (nb - 1);
    let position = |m: usize, s: usize| {
        let p = (ktop + s).checked_sub(BULGE_SPACING * m)?;
        (p >= ktop && p < kbot).then_some(p)
    };
    // A slab advances the chain by its own length: for a dense U that
    // balances the window's size against the reflectors it holds.
    let slab = (BULGE_SPACING * nb).max(8);
    let mut s0 = 0;
    while s0 <= last {
        let s1 = (s0 + slab).min(last + 1);
        let (mut lo, mut hi) = (usize::MAX, 0);
        for s in s0..s1 {
            for m in 0..nb {
                if let Some(p) = position(m, s) {
                    lo = lo.min(if p == ktop { ktop } else { p - 1 });
                    hi = hi.max((p + 3).min(kbot));
                }
            }
        }
        if lo > hi {
            s0 = s1;
            continue;
        }
        let k = hi - lo + 1;
        let mut u = vec![0.0; k * k];
        for i in 0..k {
            u[i + i * k] = 1.0;
        }
        for s in s0..s1 {
            for (m, &(a, b)) in pairs.iter().enumerate() {
                let Some(p) = position(m, s) else { continue };
                let h = &mut *tg.h;
                let nr = 3.min(kbot - p + 1);
                let mut v = [0.0f64; 3];
                if p == ktop {
                    // dlaqr1: a multiple of (H - a I)(H - b I) e_ktop.
                    let (h11, h21) = (h[at(p, p)], h[at(p + 1, p)]);
                    let sc = (h11 - b.re).abs() + b.im.abs() + h21.abs();
                    if sc == 0.0 {
                        continue;
                    }
                    let h21s = h21 / sc;
                    v[0] = h21s * h[at(p, p + 1)] + (h11 - a.re) * ((h11 - b.re) / sc) - a.im * (b.im / sc);
                    v[1] = h21s * (h11 + h[at(p + 1, p + 1)] - a.re - b.re);
                    v[2] = h21s * h[at(p + 2, p + 1)];
                } else {
                    for (r, x) in v.iter_mut().enumerate().take(nr) {
                        *x = h[at(p + r, p - 1)];
                    }
                }
                let tau = reflector(&mut v[..nr]);
                if p > ktop {
                    h[at(p, p - 1)] = v[0];
                    for r in 1..nr {
                        h[at(p + r, p - 1)] = 0.0;
                    }
                }
                if tau == 0.0 {
                    continue;
                }
                let r1 = (p + 3).min(kbot) + 1;
                let (v2, t2) = (v[1], tau * v[1]);
                if nr == 3 {
                    let (v3, t3) = (v[2], tau * v[2]);
                    // Left: rows p..p+2 of columns p..=hi; right: columns
                    // p..p+2 of rows lo..=min(p+3, kbot), and of U.
                    for c in h[at(p, p)..].chunks_mut(n).take(hi + 1 - p) {
                        let sum = c[0] + v2 * c[1] + v3 * c[2];
                        c[0] -= sum * tau;
                        c[1] -= sum * t2;
                        c[2] -= sum * t3;
                    }
                    schur::apply3(h, n, p, lo, r1, [tau, t2, t3], v2, v3);
                    schur::apply3(&mut u, k, p - lo, 0, k, [tau, t2, t3], v2, v3);
                } else {
                    for c in h[at(p, p)..].chunks_mut(n).take(hi + 1 - p) {
                        let sum = c[0] + v2 * c[1];
                        c[0] -= sum * tau;
                        c[1] -= sum * t2;
                    }
                    schur::apply2(h, n, p, lo, r1, tau, t2, v2);
                    schur::apply2(&mut u, k, p - lo, 0, k, tau, t2, v2);
                }
            }
        }
        apply_outside(tg, ktop, kbot, lo, hi, &u);
        s0 = s1;
    }
}

#[cfg(test)]
mod tests {
    //! Tolerances: a backward-stable Schur form has `||A Z - Z T|| / ||A||`
    //! and `||Z^T Z - I||` of a small multiple of `n eps` (Frobenius norms;
    //! both include the Hessenberg reduction's share); 4 n eps is about
    //! twice what the double-shift QR reaches on the same matrices
    //! (measured: 1.2e-13 = 2 n eps for `Z^T Z` at 272). Two backward-stable
    //! Schur forms are exact for matrices within `c n eps ||A||` of A, so
    //! by first-order perturbation theory each eigenvalue agrees within
    //! `kappa_i c n eps ||A||_F`, `kappa_i = ||w_i|| ||v_i||` its condition
    //! number from the eigenvector basis (`w_i` a row of `V^-1`); c = 8.
    use super::super::tests::Rng;
    use super::super::{balance, column_residuals, decompose, hessenberg, vectors, EigenOptions};
    use super::*;
    use nalgebra::DMatrix;

    type Qr = fn(&mut [f64], usize, Option<&mut [f64]>, bool, usize) -> Result<Vec<Complex64>, NotConverged>;

    /// Hessenberg reduction of `a`, then `qr` with Schur vectors.
    fn schur_form(a: &DMatrix<f64>, qr: Qr, per: usize) -> (Vec<f64>, Vec<f64>, Vec<Complex64>) {
        let n = a.nrows();
        let mut t = a.as_slice().to_vec();
        let mut z = hessenberg::reduce(&mut t, n, true).unwrap_or_default();
        let w = qr(&mut t, n, Some(&mut z), true, per).expect("converges");
        (t, z, w)
    }

    /// The Schur form's contract: residual, orthogonality, quasi-triangular
    /// T with standardised 2 x 2 blocks, eigenvalues those of the blocks.
    fn assert_schur(a: &DMatrix<f64>, t: &[f64], z: &[f64], w: &[Complex64]) {
        let n = a.nrows();
        let (tm, zm) = (DMatrix::from_column_slice(n, n, t), DMatrix::from_column_slice(n, n, z));
        let bound = 4.0 * n as f64 * f64::EPSILON;
        let res = (a * &zm - &zm * &tm).norm() / a.norm();
        let orth = (zm.transpose() * &zm - DMatrix::<f64>::identity(n, n)).norm();
        assert!(res <= bound && orth <= bound, "n {n}: residual {res:.2e}, orthogonality {orth:.2e}");
        let mut k = 0;
        while k < n {
            for i in k + 2..n {
                assert_eq!(tm[(i, k)], 0.0, "T({i},{k})");
            }
            if k + 1 < n && tm[(k + 1, k)] != 0.0 {
                let (a, b, c, d) = (tm[(k, k)], tm[(k, k + 1)], tm[(k + 1, k)], tm[(k + 1, k + 1)]);
                assert!(a == d && b * c < 0.0, "block {k}: {a} {b} {c} {d}");
                assert!(k + 2 >= n || tm[(k + 2, k + 1)] == 0.0, "two coupled blocks at {k}");
                let wi = b.abs().sqrt() * c.abs().sqrt();
                assert_eq!((w[k], w[k + 1]), (Complex64::new(a, wi), Complex64::new(d, -wi)));
                k += 2;
            } else {
                assert_eq!(w[k], Complex64::new(tm[(k, k)], 0.0));
                k += 1;
            }
        }
    }

    /// Every eigenvalue of the decomposition (double-shift QR below
    /// MULTISHIFT_FROM) has one of `w` within its condition-scaled bound.
    fn assert_same_eigenvalues(a: &DMatrix<f64>, w: &[Complex64]) {
        let n = a.nrows();
        let d = decompose(a, &EigenOptions::default()).expect("decomposes");
        for (k, lam) in d.values.iter().enumerate() {
            let kappa = d.inverse.row(k).norm() * d.vectors.column(k).norm();
            let tol = kappa * 8.0 * n as f64 * f64::EPSILON * a.norm();
            let near = w.iter().map(|x| (x - lam).norm()).fold(f64::INFINITY, f64::min);
            assert!(near <= tol, "eigenvalue {lam}: nearest {near:.2e} > {tol:.2e} (kappa {kappa:.1e})");
        }
    }

    #[test]
    fn random_matrices_of_orders_75_to_250() {
        let mut rng = Rng::new(21);
        for n in [75, 150, 250] {
            let a = rng.matrix(n);
            let (t, z, w) = schur_form(&a, small_bulge_qr, schur::DEFAULT_ITERATIONS_PER_EIGENVALUE);
            assert_schur(&a, &t, &z, &w);
            assert_same_eigenvalues(&a, &w);
        }
    }

    fn train_state(kmh: f64) -> DMatrix<f64> {
        use crate::assemble::Assembler;
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_x8.toml");
        let asm = Assembler::new(crate::model::Model::from_path(&path).expect("model")).expect("assembler");
        let p = asm.parameters(&[]).expect("parameters");
        let mats = asm.evaluate(&p, Some(kmh / 3.6)).expect("matrices");
        crate::damped::state_matrix(&mats.m, &mats.c(), &mats.k()).expect("A").0
    }

    /// The eight-coach train (272 states) at two speeds, balanced as
    /// `eigen` does: the Schur form's contract, the eigenvalues of the
    /// double-shift QR, and the eigenvectors from T and Z passing the
    /// solver's own residual check (1e-12). Eight identical coaches give
    /// clusters of eigenvalues within 1e-4 of their modulus; the QR
    /// converges on them within n iterations in all (a cap of
    /// `iterations_per_eigenvalue` = 1, a thirtieth of the default).
    #[test]
    fn eight_coach_train() {
        for kmh in [60.0, 200.0] {
            let mut b = train_state(kmh);
            let n = b.nrows();
            balance::balance(b.as_mut_slice(), n);
            let (t, z, w) = schur_form(&b, small_bulge_qr, 1);
            assert_schur(&b, &t, &z, &w);
            assert_same_eigenvalues(&b, &w);
            let mut sorted = w.clone();
            sorted.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
            let close = sorted.windows(2).filter(|p| (p[1] - p[0]).norm() <= 1e-4 * p[1].norm()).count();
            assert!(close >= 8, "{close} clustered pairs at {kmh} km/h");
            let x = vectors::schur_vectors(&t, n, &w);
            let vr = vectors::back_transform(&z, &x, &t, n);
            let pair_first: Vec<bool> = (0..n).map(|k| k + 1 < n && vectors::second_of_pair(&t, n, k + 1)).collect();
            let anorm = hessenberg::norm2(b.as_slice());
            let res = column_residuals(b.as_slice(), &vr, n, &w, &pair_first, anorm);
            let worst = res.iter().fold(0.0f64, |m, r| m.max(*r));
            assert!(worst <= 1e-12, "{kmh} km/h: worst eigenvector residual {worst:.2e}");
        }
    }

    /// [`small_bulge_qr`] compiled for AVX2 (as `eigen`'s copy).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn small_bulge_qr_avx2(
        h: &mut [f64],
        n: usize,
        z: Option<&mut [f64]>,
        want_t: bool,
        per: usize,
    ) -> Result<Vec<Complex64>, NotConverged> {
        small_bulge_qr(h, n, z, want_t, per)
    }

    /// Both compiled copies round alike (module documentation of `eigen`,
    /// "SIMD"): T, Z and the eigenvalues bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_copy_equals_the_baseline() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let a = Rng::new(8).matrix(120);
        let n = a.nrows();
        let (t, z, w) = schur_form(&a, small_bulge_qr, 30);
        let mut t2 = a.as_slice().to_vec();
        let mut z2 = hessenberg::reduce(&mut t2, n, true).unwrap_or_default();
        // SAFETY: the CPU supports AVX2 (checked above).
        let w2 = unsafe { small_bulge_qr_avx2(&mut t2, n, Some(&mut z2), true, 30) }.expect("converges");
        assert!(t == t2 && z == z2 && w == w2);
    }
}
