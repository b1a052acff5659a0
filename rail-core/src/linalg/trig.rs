//! `sin` and `cos` of a whole slice of arguments, in loops the compiler
//! vectorizes (no libm call per element).
//!
//! The response sweep needs `e^{-i w tau_i}` for every frequency and every
//! delayed input (`response::combine`): three to seven `sin_cos` calls per
//! grid point, which as libm calls cost as much as the whole modal sum once
//! that is vectorized. The method is fdlibm's (Sun Microsystems, 1993;
//! `e_rem_pio2.c`, `k_sin.c`, `k_cos.c`, as in FreeBSD's msun):
//!
//! * reduction `x = n pi/2 + r`, `|r| <= pi/4`, `n = round(2 x / pi)`, by
//!   Cody-Waite with pi/2 split into three 33-bit pieces (`PIO2_1`, `PIO2_2`,
//!   `PIO2_3`): for `|n| < 2^20` each `n PIO2_k` is exact and the first
//!   subtraction is exact (Sterbenz), so `r` is off by at most a few units
//!   of 1e-17 absolute;
//! * the fdlibm minimax polynomials for `sin r` and `cos r` on `[-pi/4, pi/4]`
//!   (error below one ulp with the reduction tail, which is dropped here:
//!   the absolute error of the result stays below 3e-16, checked in the tests);
//! * the quadrant `n mod 4` picks and signs the two.
//!
//! Arguments with `|x| >= REDUCTION_LIMIT` (where `n` would exceed 2^19)
//! or non-finite ones go to libm's `sin_cos`, element by element.
//!
//! The constants below are fdlibm's, copied as published, under its notice:
//! "Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//! Developed at SunPro, a Sun Microsystems, Inc. business. Permission to
//! use, copy, modify, and distribute this software is freely granted,
//! provided that this notice is preserved."

// The constants keep fdlibm's decimal text (more digits than an f64 holds)
// so that they can be compared with the source.
#![allow(clippy::excessive_precision)]

/// pi/2 = PIO2_1 + PIO2_2 + PIO2_3 + ...: the first 33 bits.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
/// The next 33 bits of pi/2.
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
/// The next 33 bits of pi/2.
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
/// The rest of pi/2 after `PIO2_3`.
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;

/// fdlibm `k_sin.c` coefficients.
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

/// fdlibm `k_cos.c` coefficients.
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// Arguments at or above this magnitude take libm's path: `2^19 pi/2`, so
/// that `|n| < 2^19 + 1` and every product `n PIO2_k` is exact.
pub const REDUCTION_LIMIT: f64 = 823_549.656_214_893_2;

/// Rounds to the nearest integer (ties to even) by the `1.5 * 2^52` shift,
/// valid for `|y| < 2^51`; the low bits of the shifted value's mantissa hold
/// `round(y) mod 2^k`.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// `sin(x[k])` into `sin[k]` and `cos(x[k])` into `cos[k]` for every k.
///
/// The three slices must have the same length (checked: a mismatch
/// panics, as slice indexing would; every caller in the crate passes equal lengths).
/// Absolute error below 3e-16 against the exact values (libm's is below
/// one ulp); see the module docs for the method.
pub fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    assert!(x.len() == sin.len() && x.len() == cos.len(), "sin_cos_slice: slice lengths differ");
    let mut far = false;
    for ((&xv, s), c) in x.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
        // Out-of-range and non-finite arguments give garbage here and are
        // redone below (`far`), keeping this loop branch-free.
        far |= !(xv.abs() < REDUCTION_LIMIT);
        let shifted = xv * std::f64::consts::FRAC_2_PI + SHIFT;
        let n = shifted - SHIFT;
        let q = shifted.to_bits();
        let r = ((xv - n * PIO2_1) - n * PIO2_2) - n * PIO2_3 - n * PIO2_3T;
        let z = r * r;
        // k_sin.c with the tail y = 0: r + r^3 (S1 + z (S2 + ... )).
        let v = z * r;
        let ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        let sr = r + v * (S1 + z * ps);
        // k_cos.c (FreeBSD form) with y = 0.
        let w2 = z * z;
        let pc = z * (C1 + z * (C2 + z * C3)) + w2 * w2 * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let one_hz = 1.0 - hz;
        let cr = one_hz + (((1.0 - one_hz) - hz) + z * pc);
        // Quadrant n mod 4: 0 (s, c), 1 (c, -s), 2 (-s, -c), 3 (-c, s).
        let swap = 0u64.wrapping_sub(q & 1);
        let (sb, cb) = (sr.to_bits(), cr.to_bits());
        let s_pick = (sb & !swap) | (cb & swap);
        let c_pick = (cb & !swap) | (sb & swap);
        let s_sign = (q & 2) << 62;
        let c_sign = (q.wrapping_add(1) & 2) << 62;
        *s = f64::from_bits(s_pick ^ s_sign);
        *c = f64::from_bits(c_pick ^ c_sign);
    }
    if far {
        for ((&xv, s), c) in x.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
            if !(xv.abs() < REDUCTION_LIMIT) {
                (*s, *c) = xv.sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against libm's `sin_cos` (below one ulp): on a dense set of
    /// arguments over +-1e5 rad, near multiples of pi/2 (where the
    /// reduction cancels), and small ones, the absolute difference stays
    /// below 3e-16 (measured: about 2.3e-16, two ulps of values near 1).
    /// Beyond the reduction limit and for NaN/inf the results are libm's own.
    #[test]
    fn matches_libm() {
        let mut x = Vec::new();
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            x.push((u - 0.5) * 2e5);
        }
        for k in -2000i32..2000 {
            let c = k as f64 * std::f64::consts::FRAC_PI_2;
            x.extend([c, c * (1.0 + 1e-15), c + 1e-9, c - 1e-12]);
        }
        // Arguments next to pi/4 and 3 pi/4 (the polynomials' range ends),
        // written as decimals on purpose.
        #[allow(clippy::approx_constant)]
        let near_ends = [0.785, 0.7854, 2.35619];
        x.extend([0.0, -0.0, 1e-300, 1e-8, -3e-5]);
        x.extend(near_ends);
        let far = [REDUCTION_LIMIT, -REDUCTION_LIMIT * 3.0, 1e12, f64::INFINITY, f64::NAN];
        x.extend(far);
        let mut s = vec![0.0; x.len()];
        let mut c = vec![0.0; x.len()];
        sin_cos_slice(&x, &mut s, &mut c);
        let mut worst = 0.0f64;
        for (k, &xv) in x.iter().enumerate() {
            let (ls, lc) = xv.sin_cos();
            if far.iter().any(|f| f.to_bits() == xv.to_bits()) {
                assert!(s[k].to_bits() == ls.to_bits() && c[k].to_bits() == lc.to_bits(), "{xv}");
                continue;
            }
            worst = worst.max((s[k] - ls).abs()).max((c[k] - lc).abs());
        }
        assert!(worst < 3e-16, "largest difference from libm {worst:e}");
    }
}
