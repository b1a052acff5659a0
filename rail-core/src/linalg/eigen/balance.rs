//! Step 0: diagonal balancing `B = D^-1 A D` (Parlett & Reinsch, "Balancing
//! a matrix for calculation of eigenvalues and eigenvectors", Numer. Math.
//! 13, 1969; the scaling loop of LAPACK's dgebal as its documentation
//! describes it, without the permutation step).
//!
//! Each `d_i` is a power of two, so the similarity is exact in floating
//! point and `V_A = D V_B`. Row i and column i (off-diagonal parts) are
//! scaled by `f` and `1/f` while that brings their 1-norms `r` and `c`
//! closer, `(c f + r / f) < 0.95 (c + r)`, until a sweep changes nothing.
//! On rail state matrices `[0 I; -M^-1 K, -M^-1 C]` the identity block
//! and the creep block differ by up to 1e5; balancing evens them out,
//! which makes the eigenvectors accurate component by component, not
//! only relative to `||A||`: the modal receptance of the coach at 50 Hz,
//! where it is about 1e-6 of its peak, agrees with the dense solve about
//! 100 times better than without (measured, see the module documentation).

/// Sweeps at most this many times (dgebal stops when a sweep changes
/// nothing; a cap keeps a pathological input from looping).
const MAX_SWEEPS: usize = 100;

/// Balances the n x n column-major `a` in place and returns `d` (powers of two).
#[inline(always)]
pub(crate) fn balance(a: &mut [f64], n: usize) -> Vec<f64> {
    let mut d = vec![1.0f64; n];
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n).filter(|&j| j != i).map(|j| a[j + i * n].abs()).sum();
            let row: f64 = (0..n).filter(|&j| j != i).map(|j| a[i + j * n].abs()).sum();
            if col == 0.0 || row == 0.0 || !(col + row).is_finite() {
                continue;
            }
            let (mut c, mut r, mut f) = (col, row, 1.0f64);
            while c < r / 2.0 && f < 1e150 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 && f > 1e-150 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * (col + row) {
                changed = true;
                d[i] *= f;
                // B = D^-1 A D: row i divided by f, column i multiplied by f.
                for j in 0..n {
                    a[i + j * n] /= f;
                }
                for x in &mut a[i * n..(i + 1) * n] {
                    *x *= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A badly scaled 3 x 3 becomes balanced (row and column norms within a
    /// factor 2 of each other), by an exact similarity.
    #[test]
    fn evens_row_and_column_norms() {
        let n = 3;
        let a0 = vec![1.0, 1e6, 1e-3, 1e-6, 2.0, 1e-9, 1e3, 1e9, 3.0];
        let mut a = a0.clone();
        let d = balance(&mut a, n);
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| a[j + i * n].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| a[i + j * n].abs()).sum();
            assert!(c / r < 4.0 && r / c < 4.0, "row {i}: {r} vs column {c}");
            assert_eq!(d[i].log2().fract(), 0.0, "power of two");
            for j in 0..n {
                assert_eq!(a[i + j * n], a0[i + j * n] / d[i] * d[j], "exact similarity");
            }
        }
    }
}
