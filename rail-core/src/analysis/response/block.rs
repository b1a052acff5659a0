//! The per-frequency part of the modal response on a block of frequencies
//! at once, in structure-of-arrays form.
//!
//! A response sweep spends most of its time in `sum_r P_ri / (i w - lambda_r)`
//! for every (frequency, input) and in the phase factors
//! `e^{-i w tau_i}` of [`super::combine`]. Done one frequency at a time
//! (complex numbers, one libm `sin_cos` per delayed input) this is about
//! 680 ns per point on the coach (17 conjugate pairs, 4 inputs). Here the
//! frequencies are the inner, contiguous index: the real and imaginary
//! parts live in separate arrays per input, every inner loop runs over up
//! to [`BLOCK`] frequencies with one mode's constants, and the compiler
//! turns it into vector code (divisions included); on x86-64 CPUs with
//! AVX2 the same loops are also compiled 4-wide and picked at run time.
//! The arithmetic per (frequency, input) is the scalar formula's,
//! operation for operation (no fused multiply-adds), so the receptances are
//! bit for bit those of the former one-frequency code; the phase factors
//! come from [`crate::linalg::trig::sin_cos_slice`] (within 3e-16 of libm).

use super::{Formula, ModalTransfer};
use crate::linalg::trig::sin_cos_slice;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Frequencies per inner loop: the accumulators of four inputs and the
/// per-mode temporaries (about 10 arrays of 64 f64) stay in the L1 cache.
pub const BLOCK: usize = 64;

/// Receptances `alpha_i(f_k)` of one output on a list of frequencies,
/// input-major: the real and imaginary parts of input `i` are contiguous
/// over the frequencies (structure of arrays).
#[derive(Clone, Debug, Default)]
pub struct ReceptanceBlock {
    ninput: usize,
    nf: usize,
    re: Vec<f64>,
    im: Vec<f64>,
}

impl ReceptanceBlock {
    /// An empty block (no inputs, no frequencies).
    pub fn new() -> ReceptanceBlock {
        ReceptanceBlock::default()
    }

    /// Resizes to `ninput` inputs x `nf` frequencies, all zero (keeps the
    /// allocation).
    pub fn reset(&mut self, ninput: usize, nf: usize) {
        self.ninput = ninput;
        self.nf = nf;
        self.re.clear();
        self.re.resize(ninput * nf, 0.0);
        self.im.clear();
        self.im.resize(ninput * nf, 0.0);
    }

    /// Number of inputs.
    pub fn ninput(&self) -> usize {
        self.ninput
    }

    /// Number of frequencies.
    pub fn len(&self) -> usize {
        self.nf
    }

    /// `true` when the block holds no frequency.
    pub fn is_empty(&self) -> bool {
        self.nf == 0
    }

    /// `alpha_input(f_k)` [output unit per m of input].
    pub fn get(&self, input: usize, k: usize) -> Complex64 {
        let j = input * self.nf + k;
        Complex64::new(self.re[j], self.im[j])
    }

    /// Real parts of input `input`'s receptance over the frequencies.
    pub fn re(&self, input: usize) -> &[f64] {
        &self.re[input * self.nf..(input + 1) * self.nf]
    }

    /// Imaginary parts of input `input`'s receptance over the frequencies.
    pub fn im(&self, input: usize) -> &[f64] {
        &self.im[input * self.nf..(input + 1) * self.nf]
    }

    /// Stores the receptances of all inputs at frequency `k` (e.g. from the
    /// dense route); `alpha` has one entry per input.
    pub fn set(&mut self, k: usize, alpha: &[Complex64]) {
        assert!(alpha.len() == self.ninput && k < self.nf, "ReceptanceBlock::set: sizes");
        for (i, a) in alpha.iter().enumerate() {
            self.re[i * self.nf + k] = a.re;
            self.im[i * self.nf + k] = a.im;
        }
    }

    /// The receptances of the inputs `cols` (in that order) into `out`: the
    /// columns one irregularity process drives.
    pub fn select(&self, cols: &[usize], out: &mut ReceptanceBlock) {
        out.reset(cols.len(), self.nf);
        for (j, &i) in cols.iter().enumerate() {
            out.re[j * self.nf..(j + 1) * self.nf].copy_from_slice(self.re(i));
            out.im[j * self.nf..(j + 1) * self.nf].copy_from_slice(self.im(i));
        }
    }

    /// Adds a real direct feedthrough `d_i` to every input's receptance
    /// (outputs relative to the track); an empty `d` adds nothing.
    pub fn add_feedthrough(&mut self, d: &[f64]) {
        for (i, &di) in d.iter().enumerate().take(self.ninput) {
            for x in &mut self.re[i * self.nf..(i + 1) * self.nf] {
                *x += di;
            }
        }
    }

    /// Appends `S_x(f_k) / S_u(f_k)` for every frequency to `gain`: the
    /// receptances combined over the inputs with lags `tau` [s] by
    /// `formula` (module docs of [`super`]). `f_hz` are the block's
    /// frequencies [Hz], `tau` has one lag per input.
    ///
    /// Exact form: `|sum_i alpha_i e^{-i w tau_i}|^2`, the phase factors of
    /// a whole chunk of frequencies from one vectorized `sin_cos`
    /// ([`sin_cos_slice`]); an input with `tau_i = 0` (the leading one)
    /// needs none.
    pub fn gain(&self, f_hz: &[f64], tau: &[f64], formula: Formula, gain: &mut Vec<f64>) {
        assert!(f_hz.len() == self.nf && tau.len() == self.ninput, "ReceptanceBlock::gain: sizes");
        gain.reserve(self.nf);
        match formula {
            Formula::Exact => {
                const CHUNK: usize = 256;
                let mut x = [0.0; CHUNK];
                let (mut sn, mut cs) = ([0.0; CHUNK], [0.0; CHUNK]);
                let (mut sre, mut sim) = ([0.0; CHUNK], [0.0; CHUNK]);
                let mut k0 = 0;
                while k0 < self.nf {
                    let len = CHUNK.min(self.nf - k0);
                    let (sre, sim) = (&mut sre[..len], &mut sim[..len]);
                    sre.fill(0.0);
                    sim.fill(0.0);
                    for (i, &t) in tau.iter().enumerate() {
                        let are = &self.re(i)[k0..k0 + len];
                        let aim = &self.im(i)[k0..k0 + len];
                        if t == 0.0 {
                            for k in 0..len {
                                sre[k] += are[k];
                                sim[k] += aim[k];
                            }
                            continue;
                        }
                        for (xk, f) in x[..len].iter_mut().zip(&f_hz[k0..k0 + len]) {
                            *xk = -(2.0 * PI * f) * t;
                        }
                        sin_cos_slice(&x[..len], &mut sn[..len], &mut cs[..len]);
                        for k in 0..len {
                            sre[k] += are[k] * cs[k] - aim[k] * sn[k];
                            sim[k] += are[k] * sn[k] + aim[k] * cs[k];
                        }
                    }
                    gain.extend(sre.iter().zip(sim.iter()).map(|(r, i)| r * r + i * i));
                    k0 += len;
                }
            }
            Formula::Paper => {
                let ni = self.ninput;
                for (k, f) in f_hz.iter().enumerate() {
                    let w = 2.0 * PI * f;
                    let mut s = 0.0;
                    for i in 0..ni {
                        let ai = self.get(i, k);
                        s += ai.norm_sqr();
                        for j in i + 1..ni {
                            s += 2.0 * ai.norm() * self.get(j, k).norm() * (w * (tau[j] - tau[i])).cos();
                        }
                    }
                    gain.push(s);
                }
            }
        }
    }
}

/// The modal constants of a [`ModalTransfer`] in structure-of-arrays form,
/// one entry per mode group (a conjugate pair or a single mode, in the
/// order of `ModalTransfer::groups`); the coefficient arrays are
/// input-major, `[i * ngroups + g]`.
#[derive(Clone, Debug, Default)]
pub(super) struct ModalSoa {
    /// `-Re lambda` of the group's first mode.
    zr: Vec<f64>,
    /// `Im lambda` of the group's first mode.
    li: Vec<f64>,
    /// Whether the group is a conjugate pair.
    pair: Vec<bool>,
    /// `o_r p_ri` (direct form).
    p_re: Vec<f64>,
    p_im: Vec<f64>,
    /// `o_r p_ri lambda_r^2` (high-frequency form).
    p2_re: Vec<f64>,
    p2_im: Vec<f64>,
    /// `o_r p'_ri` (rate input); empty without B_rate.
    pr_re: Vec<f64>,
    pr_im: Vec<f64>,
}

impl ModalSoa {
    /// From the row-major (mode x input) coefficients of `mt`.
    pub(super) fn new(mt: &ModalTransfer) -> ModalSoa {
        let ni = mt.ninput;
        let ng = mt.groups.len();
        let mut s = ModalSoa::default();
        let split = |c: &[Complex64], re: &mut Vec<f64>, im: &mut Vec<f64>| {
            if c.is_empty() {
                return;
            }
            re.resize(ni * ng, 0.0);
            im.resize(ni * ng, 0.0);
            for (g, &(r, _)) in mt.groups.iter().enumerate() {
                for i in 0..ni {
                    re[i * ng + g] = c[r * ni + i].re;
                    im[i * ng + g] = c[r * ni + i].im;
                }
            }
        };
        split(&mt.part, &mut s.p_re, &mut s.p_im);
        split(&mt.part2, &mut s.p2_re, &mut s.p2_im);
        split(&mt.part_rate, &mut s.pr_re, &mut s.pr_im);
        for &(r, pair) in &mt.groups {
            s.zr.push(-mt.lambda[r].re);
            s.li.push(mt.lambda[r].im);
            s.pair.push(pair);
        }
        s
    }
}

impl ModalTransfer {
    /// Receptances `alpha_i(f_k)` of every input at every frequency of
    /// `f_hz` [Hz] into `out` (resized to inputs x frequencies): the modal
    /// sum of [`ModalTransfer::receptances`], with the same two exact forms
    /// and the same switch frequency, evaluated a block of frequencies at
    /// a time (module docs). This is the route of the response analyses.
    pub fn receptances_block(&self, f_hz: &[f64], out: &mut ReceptanceBlock) {
        out.reset(self.ninput, f_hz.len());
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.block_avx2(f_hz, out) };
            return;
        }
        self.block_generic(f_hz, out);
    }

    /// [`Self::block_generic`] compiled for AVX2 (4-wide vectors). No FMA:
    /// the results are bit for bit the baseline code's.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn block_avx2(&self, f_hz: &[f64], out: &mut ReceptanceBlock) {
        self.block_generic(f_hz, out);
    }

    /// Splits `f_hz` into runs of at most [`BLOCK`] frequencies on the same
    /// side of the switch frequency and evaluates each.
    #[inline(always)]
    fn block_generic(&self, f_hz: &[f64], out: &mut ReceptanceBlock) {
        let nf = f_hz.len();
        let mut w = [0.0; BLOCK];
        let mut tmp = [[0.0; BLOCK]; 4];
        let mut k0 = 0;
        while k0 < nf {
            let shifted = f_hz[k0] >= self.switch_hz;
            let mut len = 1;
            while len < BLOCK && k0 + len < nf && (f_hz[k0 + len] >= self.switch_hz) == shifted {
                len += 1;
            }
            for (wk, f) in w[..len].iter_mut().zip(&f_hz[k0..k0 + len]) {
                *wk = 2.0 * PI * f;
            }
            self.run(&w[..len], shifted, k0, out, &mut tmp);
            k0 += len;
        }
    }

    /// One run: the frequencies `w` [rad/s] (all on one side of the switch)
    /// are the block's frequencies `k0..k0 + w.len()`. Each line is the
    /// scalar formula of [`ModalTransfer::receptances`]' former one-point
    /// loop, in the same order.
    #[inline(always)]
    fn run(&self, w: &[f64], shifted: bool, k0: usize, out: &mut ReceptanceBlock, tmp: &mut [[f64; BLOCK]; 4]) {
        let s = &self.soa;
        let (ni, nf, ng, len) = (self.ninput, out.nf, s.zr.len(), w.len());
        let (cre, cim) = if shifted { (&s.p2_re, &s.p2_im) } else { (&s.p_re, &s.p_im) };
        let rate = !s.pr_re.is_empty();
        let [sx, dy, sy, dx] = tmp;
        let (sx, dy, sy, dx) = (&mut sx[..len], &mut dy[..len], &mut sy[..len], &mut dx[..len]);
        for g in 0..ng {
            let (zr, li) = (s.zr[g], s.li[g]);
            if s.pair[g] {
                // 1/(i w - lambda) = x1 + i y1 and 1/(i w - conj lambda) = x2 + i y2.
                for k in 0..len {
                    let zi = w[k] - li;
                    let d = 1.0 / (zr * zr + zi * zi);
                    let (x1, y1) = (zr * d, -zi * d);
                    let zi2 = w[k] + li;
                    let d2 = 1.0 / (zr * zr + zi2 * zi2);
                    let (x2, y2) = (zr * d2, -zi2 * d2);
                    sx[k] = x1 + x2;
                    dy[k] = y1 - y2;
                    sy[k] = y1 + y2;
                    dx[k] = x1 - x2;
                }
                for i in 0..ni {
                    let (pr, pi) = (cre[i * ng + g], cim[i * ng + g]);
                    let are = &mut out.re[i * nf + k0..i * nf + k0 + len];
                    let aim = &mut out.im[i * nf + k0..i * nf + k0 + len];
                    if rate {
                        let (qr, qi) = (s.pr_re[i * ng + g], s.pr_im[i * ng + g]);
                        for k in 0..len {
                            let (tr, ti) = (pr * sx[k] - pi * dy[k], pr * sy[k] + pi * dx[k]);
                            let (ur, ui) = (qr * sx[k] - qi * dy[k], qr * sy[k] + qi * dx[k]);
                            // pair_sum(p) + i w pair_sum(p'), with num-complex's
                            // product (0 + i w)(ur + i ui).
                            are[k] += tr + (0.0 * ur - w[k] * ui);
                            aim[k] += ti + (0.0 * ui + w[k] * ur);
                        }
                    } else {
                        for k in 0..len {
                            are[k] += pr * sx[k] - pi * dy[k];
                            aim[k] += pr * sy[k] + pi * dx[k];
                        }
                    }
                }
            } else {
                let (x1, y1) = (&mut *sx, &mut *sy);
                for k in 0..len {
                    let zi = w[k] - li;
                    let d = 1.0 / (zr * zr + zi * zi);
                    x1[k] = zr * d;
                    y1[k] = -zi * d;
                }
                for i in 0..ni {
                    let (pr, pi) = (cre[i * ng + g], cim[i * ng + g]);
                    let are = &mut out.re[i * nf + k0..i * nf + k0 + len];
                    let aim = &mut out.im[i * nf + k0..i * nf + k0 + len];
                    if rate {
                        let (qr, qi) = (s.pr_re[i * ng + g], s.pr_im[i * ng + g]);
                        for k in 0..len {
                            // (p + i w p') g.
                            let br = pr + (0.0 * qr - w[k] * qi);
                            let bi = pi + (0.0 * qi + w[k] * qr);
                            are[k] += br * x1[k] - bi * y1[k];
                            aim[k] += br * y1[k] + bi * x1[k];
                        }
                    } else {
                        for k in 0..len {
                            are[k] += pr * x1[k] - pi * y1[k];
                            aim[k] += pr * y1[k] + pi * x1[k];
                        }
                    }
                }
            }
        }
        if shifted {
            // (alpha + c^T M^-1 B e_i) / (i w)^2 with num-complex's inverse
            // of (i w)^2 = -w^2: -w^2 / w^4.
            for i in 0..ni {
                let d = self.direct[i];
                let are = &mut out.re[i * nf + k0..i * nf + k0 + len];
                let aim = &mut out.im[i * nf + k0..i * nf + k0 + len];
                for k in 0..len {
                    let w2 = w[k] * w[k];
                    let sr = -w2 / (w2 * w2);
                    are[k] = (are[k] + d) * sr;
                    aim[k] *= sr;
                }
            }
        }
    }
}
