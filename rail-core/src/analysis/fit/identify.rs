//! Identifiability from the weighted, scaled sensitivity matrix
//! `J_ij = (d y_i / d p_j) s_j / sigma_i` (rows: measured values divided by
//! their standard deviations; columns: parameters in units of their scale
//! `s_j`, the parameter's magnitude at the point of evaluation (the start,
//! or the optimum), so a column is the change in sigmas per 100 % change
//! of the parameter; a parameter whose start is 0 keeps an absolute scale).
//!
//! With `J = U Sigma V^T`, a change `dx = sum_k a_k v_k` of the scaled
//! parameters moves the residuals by `sum_k a_k sigma_k u_k`: the data
//! determine the combination `v_k^T dx` with standard deviation `1 /
//! sigma_k` (linearized, measurement errors independent and Gaussian with
//! the stated sigmas). For relative scaling, `v_k^T dx = d ln(prod_j
//! p_j^(v_kj))`, so a singular vector names a power product of the
//! parameters: `k_px^1 l_p^2` for a yaw stiffness `2 k_px l_p^2`.
//!
//! A combination is *not determined* when `sigma_k <= RANK_TOLERANCE
//! sigma_1` (structurally: the data cannot see it at all) or when its 95 %
//! half-width `1.96 / sigma_k` exceeds `within` (default 1: 100 % of the
//! scale). The marginal standard deviation of parameter j (data only) is
//! `sqrt(sum_k v_kj^2 / sigma_k^2)`, infinite when a structurally null
//! direction has a component `|v_kj| > NULL_COMPONENT` on it.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// `sigma_k <= RANK_TOLERANCE sigma_1` is a null direction. The exact
/// derivatives are good to about 1e-12 relative (1e-10 where a `kalker_*`
/// partial is a central difference, sensitivity.rs), so a combination the
/// model cannot see comes out some 1e-10 sigma_1 at most; a real but weak
/// one a thousand times above that is still called "not determined" by
/// the interval test.
pub const RANK_TOLERANCE: f64 = 1e-8;

/// A parameter with a component above this on a null direction has no
/// finite variance.
pub const NULL_COMPONENT: f64 = 1e-3;

/// The 95 % two-sided quantile of the standard normal distribution.
pub const Z95: f64 = 1.959_963_984_540_054;

/// One singular direction of the scaled sensitivity matrix.
#[derive(Clone, Debug, Serialize)]
pub struct Combination {
    /// `sigma_k` [sigmas of the data per unit of scaled parameter].
    pub singular_value: f64,
    /// `1 / sigma_k`: the standard deviation of the combination, in units
    /// of the parameter scales (0.1 = 10 %); `None` for a null direction.
    pub std_dev_relative: Option<f64>,
    /// Whether the data determine it (module documentation).
    pub determined: bool,
    /// The unit singular vector `v_k`, one coefficient per parameter.
    pub coefficients: Vec<f64>,
    /// The combination in parameter terms, e.g. `k_px^1 * l_p^2` (module
    /// documentation).
    pub text: String,
}

/// The identifiability of a set of parameters from one sensitivity matrix.
#[derive(Clone, Debug, Serialize)]
pub struct Identifiability {
    /// Singular values, descending (one per parameter; zeros when there
    /// are fewer data than parameters).
    pub singular_values: Vec<f64>,
    /// The singular directions, in the same order.
    pub combinations: Vec<Combination>,
    /// Number of singular values above `RANK_TOLERANCE sigma_1`.
    pub rank: usize,
    /// `sigma_1 / sigma_min`, `None` when rank-deficient.
    pub condition_number: Option<f64>,
    /// Marginal standard deviation of each parameter from the data alone,
    /// in units of its scale; `None` when infinite (structurally
    /// unidentifiable).
    pub std_dev_relative: Vec<Option<f64>>,
    /// Whether each parameter is identified by the data alone: finite and
    /// with a 95 % half-width within the threshold.
    pub identified: Vec<bool>,
    /// The parameter correlation matrix (data only, pseudo-inverse on the
    /// determined directions); `None` for an entry of a parameter without
    /// finite variance.
    pub correlation: Vec<Vec<Option<f64>>>,
    /// The threshold on the 95 % half-width (relative to the scale) used.
    pub within: f64,
}

/// The full SVD of a `m x k` matrix: singular values (k of them,
/// descending, zero-padded) and the k x k orthogonal V.
pub fn full_svd(j: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let (m, k) = j.shape();
    // Pad with zero rows so that V is square even with fewer data than
    // parameters (the extra directions are exact null directions).
    let a = if m < k {
        let mut a = DMatrix::zeros(k, k);
        a.view_mut((0, 0), (m, k)).copy_from(j);
        a
    } else {
        j.clone()
    };
    let svd = a.svd(false, true);
    let vt = svd.v_t.unwrap_or_else(|| DMatrix::identity(k, k));
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let s: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    let v = DMatrix::from_fn(k, k, |r, c| vt[(order[c], r)]);
    (s, v)
}

/// The combination `v` in parameter terms: a power product when every
/// parameter is scaled relatively (`relative[j]`), else a weighted sum of
/// relative and absolute changes.
pub fn describe(v: &[f64], names: &[String], relative: &[bool], units: &[String]) -> String {
    let max = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    if max == 0.0 {
        return "(none)".into();
    }
    let mut idx: Vec<usize> = (0..v.len()).filter(|&j| v[j].abs() >= 0.05 * max).collect();
    idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let lead = idx[0];
    let sign = v[lead].signum();
    // The largest coefficient is 1, unless dividing by the smallest of the
    // substantial ones gives whole powers (a product like k l^2).
    let small = idx.iter().map(|&j| v[j].abs()).filter(|a| *a >= 0.25 * max).fold(max, f64::min);
    let whole = idx.iter().all(|&j| {
        let e = v[j] / small;
        (e - e.round()).abs() < 0.02
    });
    let reference = if whole { small } else { max };
    let fmt = |x: f64| {
        let r = (x * 100.0).round() / 100.0;
        if (r - r.round()).abs() < 1e-9 {
            format!("{}", r.round() as i64)
        } else {
            format!("{r:.2}")
        }
    };
    if idx.iter().all(|&j| relative[j]) {
        idx.iter()
            .map(|&j| {
                let e = sign * v[j] / reference;
                if (e - 1.0).abs() < 5e-3 {
                    names[j].clone()
                } else {
                    format!("{}^{}", names[j], fmt(e))
                }
            })
            .collect::<Vec<_>>()
            .join(" * ")
    } else {
        idx.iter()
            .map(|&j| {
                let e = sign * v[j] / reference;
                if relative[j] {
                    format!("{} d{}/{}", fmt(e), names[j], names[j])
                } else {
                    format!("{} d{} [{}]", fmt(e), names[j], units[j])
                }
            })
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

/// Identifiability of the parameters `names` from the scaled, weighted
/// sensitivity matrix `j` (data rows only), with the interval threshold
/// `within` (module documentation).
pub fn analyse(
    j: &DMatrix<f64>,
    names: &[String],
    relative: &[bool],
    units: &[String],
    within: f64,
) -> Identifiability {
    let k = j.ncols();
    let (s, v) = full_svd(j);
    let s1 = s.first().copied().unwrap_or(0.0);
    let null = |sk: f64| !(sk > RANK_TOLERANCE * s1) || s1 == 0.0;
    let rank = s.iter().filter(|&&x| !null(x)).count();
    let combinations: Vec<Combination> = (0..k)
        .map(|c| {
            let coeffs: Vec<f64> = (0..k).map(|r| v[(r, c)]).collect();
            let sd = (!null(s[c])).then(|| 1.0 / s[c]);
            Combination {
                singular_value: s[c],
                std_dev_relative: sd,
                determined: sd.is_some_and(|x| Z95 * x <= within),
                text: describe(&coeffs, names, relative, units),
                coefficients: coeffs,
            }
        })
        .collect();
    let std_dev_relative: Vec<Option<f64>> = (0..k)
        .map(|p| {
            let mut var = 0.0;
            for c in 0..k {
                if null(s[c]) {
                    if v[(p, c)].abs() > NULL_COMPONENT {
                        return None;
                    }
                } else {
                    var += (v[(p, c)] / s[c]).powi(2);
                }
            }
            Some(var.sqrt())
        })
        .collect();
    let identified = std_dev_relative.iter().map(|sd| sd.is_some_and(|x| Z95 * x <= within)).collect();
    let cov = range_covariance(&s, &v);
    let correlation = correlation(&cov, &std_dev_relative.iter().map(Option::is_some).collect::<Vec<_>>());
    Identifiability {
        condition_number: (rank == k && k > 0).then(|| s1 / s[k - 1]),
        singular_values: s,
        combinations,
        rank,
        std_dev_relative,
        identified,
        correlation,
        within,
    }
}

/// `V_r Sigma_r^-2 V_r^T`: the covariance `(J^T J)^+` on the directions
/// with singular values above `RANK_TOLERANCE sigma_1` (from [`full_svd`]).
pub fn range_covariance(s: &[f64], v: &DMatrix<f64>) -> DMatrix<f64> {
    let k = v.ncols();
    let s1 = s.first().copied().unwrap_or(0.0);
    let mut cov = DMatrix::zeros(k, k);
    for (c, &sc) in s.iter().enumerate().take(k) {
        if s1 > 0.0 && sc > RANK_TOLERANCE * s1 {
            let vc: DVector<f64> = v.column(c).into_owned();
            cov += &vc * vc.transpose() / (sc * sc);
        }
    }
    cov
}

/// The correlation matrix of a covariance, `None` where a parameter has
/// no finite variance (`finite[j]` false) or a zero one.
pub fn correlation(cov: &DMatrix<f64>, finite: &[bool]) -> Vec<Vec<Option<f64>>> {
    let k = cov.nrows();
    (0..k)
        .map(|a| {
            (0..k)
                .map(|b| {
                    let d = (cov[(a, a)] * cov[(b, b)]).sqrt();
                    (finite[a] && finite[b] && d > 0.0).then(|| (cov[(a, b)] / d).clamp(-1.0, 1.0))
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    /// y = a b^2 measured once: J row is (1, 2) in relative units; the
    /// determined combination is a b^2, the null one a^2 / b (orthogonal).
    #[test]
    fn product_pair_is_one_combination() {
        let j = DMatrix::from_row_slice(1, 2, &[10.0, 20.0]);
        let id = analyse(&j, &names(&["a", "b"]), &[true, true], &names(&["-", "-"]), 1.0);
        assert_eq!(id.rank, 1);
        assert!((id.singular_values[0] - 500f64.sqrt()).abs() < 1e-12);
        assert_eq!(id.combinations[0].text, "b^2 * a");
        assert!(id.combinations[0].determined && !id.combinations[1].determined);
        assert_eq!(id.combinations[1].text, "a^2 * b^-1");
        assert_eq!(id.std_dev_relative, vec![None, None]);
        assert_eq!(id.identified, vec![false, false]);
        assert!(id.correlation[0][1].is_none() && id.condition_number.is_none());
    }

    /// Independent parameters: sd = 1/|column|, correlation 0.
    #[test]
    fn independent_parameters() {
        let j = DMatrix::from_row_slice(3, 2, &[4.0, 0.0, 0.0, 0.5, 0.0, 0.0]);
        let id = analyse(&j, &names(&["a", "b"]), &[true, true], &names(&["-", "-"]), 1.0);
        assert_eq!(id.rank, 2);
        assert!((id.std_dev_relative[0].unwrap_or(0.0) - 0.25).abs() < 1e-12);
        assert!((id.std_dev_relative[1].unwrap_or(0.0) - 2.0).abs() < 1e-12);
        assert_eq!(id.identified, vec![true, false], "b's 95 % half-width is 392 %");
        assert!(id.correlation[0][1].unwrap_or(1.0).abs() < 1e-12);
        assert!((id.condition_number.unwrap_or(0.0) - 8.0).abs() < 1e-12);
    }
}
