//! Wheel–rail normal contact (Hertz) and Kalker's linear creep coefficients.
//!
//! The physics is self-contained (std only); the last section registers
//! the creep coefficients as functions of the model language
//! ([`crate::symbolic::functions`]). It provides
//!
//! 1. [`hertz_contact`] / [`hertz_from_curvatures`]: the Hertz elliptical
//!    contact of a wheel on a rail, with the eccentricity obtained by
//!    *solving* the Hertz equation in the complete elliptic integrals
//!    `K(e)`, `E(e)` (computed by the arithmetic–geometric mean), not by a
//!    lookup table of Hertz's `m`, `n` coefficients;
//! 2. [`kalker_coefficients`]: Kalker's linear-theory coefficients `C11`,
//!    `C22`, `C23` interpolated in Kalker's Table E.3;
//! 3. [`creep_coefficients`] and the expression-level functions
//!    [`kalker_f11`], [`kalker_f22`], [`kalker_f23`] giving the dimensional
//!    creep coefficients `f11`, `f22` \[N\] and `f23` \[N m\].
//!
//! # Units and axes
//!
//! SI throughout: forces in N, lengths in m, moduli and pressures in Pa,
//! curvatures in 1/m. `x` is the rolling (longitudinal) direction, `y` the
//! lateral direction in the tangent plane, `z` the contact normal. The
//! contact-ellipse semi-axis `a` lies along `x`, `b` along `y`. Either may
//! be the larger one.
//!
//! # Geometry (Johnson 1985, §4.1)
//!
//! Relative curvatures (wheel and rail principal axes assumed aligned, i.e.
//! zero yaw angle; rail longitudinal radius infinite):
//!
//! ```text
//! A = 1/(2 r_w)                 (rolling direction, wheel rolling radius r_w)
//! B = (1/R_w + 1/R_r) / 2       (lateral, wheel transverse radius R_w,
//!                                rail head transverse radius R_r)
//! ```
//!
//! Radii are positive for a surface convex towards the other body.
//! `R_w = f64::INFINITY` is a coned / cylindrical tread; a hollow (concave)
//! worn tread has `R_w < 0` and is accepted as long as `B > 0`, i.e.
//! `|R_w| > R_r`. When `|R_w|` approaches `R_r` the contact becomes
//! conformal and Hertz theory (half-space assumption) loses validity; this
//! module does not detect that.
//!
//! # Hertz theory (Johnson 1985, §4.2; Kalker 1990, App. E)
//!
//! Same material for both bodies, contact modulus
//! `E* = E / (2 (1 − ν²))` (from `1/E* = (1−ν1²)/E1 + (1−ν2²)/E2`).
//! Let `A' = min(A, B)`, `B' = max(A, B)`; the major semi-axis `α` lies in
//! the direction of the *smaller* curvature `A'`, the minor semi-axis
//! `β = k α`, `k = β/α ≤ 1`, eccentricity `e = √(1 − k²)`. With the
//! complete elliptic integrals of parameter `m = e²`
//!
//! ```text
//! K(e) = ∫0^{π/2} dφ / √(1 − e² sin²φ),   E(e) = ∫0^{π/2} √(1 − e² sin²φ) dφ
//! ```
//!
//! Johnson's relations for the ellipse
//! `A' = (p0/E*) (β/(e² α²)) (K − E)`,
//! `B' = (p0/E*) (β/(e² α²)) ((α/β)² E − K)` and the load
//! `N = (2/3) π α β p0` give
//!
//! ```text
//! B'/A' = (E/k² − K) / (K − E)                        (solved for k)
//! α³    = 3 N (K − E) / (2 π e² A' E*)
//! β     = k α
//! p0    = 3 N / (2 π α β)
//! δ     = p0 β K / E*  = 3 N K / (2 π α E*)          (approach)
//! ```
//!
//! The ratio equation appears in the same form,
//! `A/B = (K − E)/((1/k²) E − K)` with `k = b/a`, in Table 9-4 (p. 448)
//! of the book chapter "9 Contact Stresses" viewed at
//! <https://www.yumpu.com/en/document/view/11396479/9-contact-stresses/35>
//! (believed to be Pilkey, *Formulas for Stress, Strain, and Structural
//! Matrices*; attribution not verified). For `A' = B' = 1/(2R)` the
//! formulas reduce to Johnson's circular contact `a³ = 3 N R/(4 E*)`,
//! `δ = a²/R`, `p0 = 3N/(2π a²)`, which the tests check.
//!
//! Numerics: `(K − E)/e²` is evaluated without cancellation from the AGM
//! sequence (Abramowitz & Stegun 17.6: `K = π/(2 a_N)`,
//! `E = K (1 − Σ 2^{n−1} c_n²)`, `c_0² = m`, `c_{n+1} = c_n²/(4 a_{n+1})`),
//! so `E/(k² D) − 1 = B'/A'` with `D = (K − E)/e²` is accurate down to the
//! circular case `k = 1`. It is solved by bisection in `ln k`; the
//! left-hand side decreases strictly from +∞ (k → 0) to 1 (k = 1).
//!
//! # Kalker linear theory (Kalker 1967; Kalker 1990, Table E.3)
//!
//! ```text
//! G   = E / (2 (1 + ν))
//! f11 = G a b C11             [N]     longitudinal creep coefficient
//! f22 = G a b C22             [N]     lateral creep coefficient
//! f23 = G (a b)^{3/2} C23     [N m]   lateral/spin creep coefficient
//! ```
//!
//! with Kalker's linear creep law (Kalker 1990; Iwnicki 2006, ch. on
//! wheel–rail contact) `Fx = −f11 ξ`, `Fy = −f22 η − f23 φ`,
//! `Mz = f23 η − f33 φ`, where `ξ`, `η` are longitudinal and lateral
//! creepages and `φ` the spin creepage \[1/m\]. The signs of the creepages
//! and forces depend on the author's axis convention; this module returns
//! the (positive) coefficients only and leaves the signs to the model.
//!
//! `C_ij` depend on `g = min(a/b, b/a)` and ν. Interpolation (the rule
//! specified for this project as Kalker's; the book text itself was not
//! re-checked here): linear in `g` within a branch (rows with `a/b = g`
//! for `a/b ≤ 1`, rows with `b/a = g` for `a/b > 1`; both branches share
//! the circular row `g = 1`), and linear in ν between the columns ν = 0,
//! 0.25, 0.5. `g < 0.1` (a/b outside 0.1..10) is an error, never an
//! extrapolation. Note that the `linrol` routine of a public Fortran
//! `m_hertz` module (apparently from Vollebregt's CONTACT code) instead
//! interpolates `1/C` quadratically in ν; at ν = 0.3, a/b = 1 that gives
//! C11 = 4.300 against 4.336 here (0.8 %), C22 and C23 differ by ≈ 0.1 %.
//!
//! **f33 (spin) is deliberately absent.** Kalker's linear theory also has
//! a spin coefficient `C33`, but the table supplied for this module, and
//! the copies of Table E.3 that could be checked (the `linrol` table
//! above), hold only `C11`, `C22`, `C23`; no citable source of the `C33`
//! numbers was found, so no unverified numbers are embedded here.
//!
//! # Sources
//!
//! * K. L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985,
//!   ch. 4 (§4.1 geometry, §4.2 Hertz theory).
//! * J. J. Kalker, *Three-Dimensional Elastic Bodies in Rolling Contact*,
//!   Kluwer, Dordrecht, 1990 (Solid Mechanics and its Applications 2),
//!   Appendix E, Table E.3.
//! * J. J. Kalker, *On the rolling contact of two elastic bodies in the
//!   presence of dry friction*, PhD thesis, TH Delft, 1967.
//! * S. Iwnicki (ed.), *Handbook of Railway Vehicle Dynamics*, CRC Press,
//!   2006 (2nd ed. 2020 with M. Spiryagin, C. Cole, T. McSweeney).
//! * M. Abramowitz, I. A. Stegun, *Handbook of Mathematical Functions*,
//!   NBS 1964, §17.6 (AGM), Table 17.1.
//! * "9 Contact Stresses", Table 9-4 (see above; attribution to Pilkey,
//!   *Formulas for Stress, Strain, and Structural Matrices*, unverified).
//! * J. A. Greenwood, "Formulas for moderately elliptical Hertzian
//!   contacts", J. Tribol. 107 (1985) 501–504 (starting guess only).

use crate::symbolic::functions::{Code, DimRule, Eval, FuncSpec};
use crate::units::Dimension;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

/// Why a contact quantity could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// An input is NaN or infinite where a finite value is required.
    #[error("non-finite input: {quantity} {symbol} = {value} must be finite")]
    NonFinite {
        /// Human-readable name, e.g. "rail head radius".
        quantity: &'static str,
        /// Symbol used in messages, e.g. "R_r".
        symbol: &'static str,
        /// The offending value.
        value: f64,
    },
    /// An input that must be strictly positive is not.
    #[error("non-physical {context}: {quantity} {symbol} = {value} {unit} must be positive")]
    NotPositive {
        /// "contact geometry", "load" or "material".
        context: &'static str,
        /// Human-readable name.
        quantity: &'static str,
        /// Symbol used in messages.
        symbol: &'static str,
        /// The offending value.
        value: f64,
        /// Unit of the value, e.g. "m".
        unit: &'static str,
    },
    /// The wheel transverse radius is zero (infinite curvature).
    #[error(
        "non-physical contact geometry: wheel transverse profile radius R_w = 0 m (use infinity for a coned or cylindrical tread)"
    )]
    ZeroWheelTransverseRadius,
    /// Poisson ratio outside `[0, 0.5)`.
    #[error("Poisson ratio nu = {nu} outside [0, 0.5)")]
    PoissonOutOfRange {
        /// The offending value.
        nu: f64,
    },
    /// The lateral curvature sum `(1/R_w + 1/R_r)/2` is not positive
    /// (a concave wheel tread tighter than the rail head).
    #[error(
        "non-physical contact geometry: lateral curvature sum (1/R_w + 1/R_r)/2 = {sum} 1/m must be positive (R_w = {r_wt} m, R_r = {r_r} m; a concave wheel profile must be flatter than the rail head)"
    )]
    LateralCurvatureNotPositive {
        /// Wheel transverse radius R_w \[m\].
        r_wt: f64,
        /// Rail head transverse radius R_r \[m\].
        r_r: f64,
        /// The curvature sum B \[1/m\].
        sum: f64,
    },
    /// The semi-axis ratio lies outside Kalker's table (0.1 ≤ a/b ≤ 10).
    #[error("contact ellipse ratio a/b = {a_over_b} outside Kalker's table (0.1..10)")]
    OutsideKalkerTable {
        /// The ratio a/b of the contact ellipse.
        a_over_b: f64,
    },
    /// Elliptic-integral parameter outside `[0, 1)`.
    #[error("elliptic-integral parameter m = {m} outside [0, 1)")]
    EllipticParameterOutOfRange {
        /// The parameter m = k².
        m: f64,
    },
    /// The eccentricity equation could not be bracketed (only for
    /// absurd curvature ratios, ≳ 1e200).
    #[error("Hertz eccentricity equation could not be solved for curvature ratio {ratio}")]
    EccentricityNotFound {
        /// Curvature ratio max(A,B)/min(A,B).
        ratio: f64,
    },
}

// ---------------------------------------------------------------------------
// Input validation
// ---------------------------------------------------------------------------

fn require_positive(
    value: f64,
    context: &'static str,
    quantity: &'static str,
    symbol: &'static str,
    unit: &'static str,
) -> Result<f64, ContactError> {
    if !value.is_finite() {
        return Err(ContactError::NonFinite { quantity, symbol, value });
    }
    if value <= 0.0 {
        return Err(ContactError::NotPositive { context, quantity, symbol, value, unit });
    }
    Ok(value)
}

fn require_poisson(nu: f64) -> Result<f64, ContactError> {
    if !nu.is_finite() {
        return Err(ContactError::NonFinite { quantity: "Poisson ratio", symbol: "nu", value: nu });
    }
    if !(0.0..0.5).contains(&nu) {
        return Err(ContactError::PoissonOutOfRange { nu });
    }
    Ok(nu)
}

// ---------------------------------------------------------------------------
// Complete elliptic integrals (AGM)
// ---------------------------------------------------------------------------

/// `(K, E, D)` for complementary modulus `kc = √(1 − m)` ∈ (0, 1], where
/// `D = (K − E)/m` (with its limit π/4 at m = 0), computed from the AGM
/// (A&S 17.6.1–17.6.4) without subtractive cancellation.
fn elliptic_kc(kc: f64) -> (f64, f64, f64) {
    // m = 1 − kc² computed as (1 − kc)(1 + kc) to keep accuracy near kc = 1.
    let m = (1.0 - kc) * (1.0 + kc);
    let mut a = 1.0_f64;
    let mut g = kc;
    // c_n² / m, starting with c_0² / m = 1; weight 2^{n−1}.
    let mut c2_over_m = 1.0_f64;
    let mut c2 = m; // c_n²
    let mut weight = 0.5_f64;
    let mut sum = weight * c2_over_m;
    for _ in 0..64 {
        let a_next = 0.5 * (a + g);
        let g_next = (a * g).sqrt();
        // c_{n+1} = c_n² / (4 a_{n+1})  ⇒  c_{n+1}² = c_n⁴ / (16 a_{n+1}²)
        let factor = c2 / (16.0 * a_next * a_next);
        c2_over_m *= factor;
        c2 *= factor;
        weight *= 2.0;
        sum += weight * c2_over_m;
        a = a_next;
        g = g_next;
        if weight * c2_over_m <= 1e-17 * sum && (a - g).abs() <= 1e-16 * a {
            break;
        }
    }
    let k = PI / (2.0 * a);
    let d = k * sum;
    let e = k - m * d;
    (k, e, d)
}

/// Complete elliptic integrals of the first and second kind, `(K(m), E(m))`.
///
/// Parameter convention of Abramowitz & Stegun §17.2: `m = k² = sin²α`,
/// `K(m) = ∫0^{π/2} (1 − m sin²φ)^{−1/2} dφ`,
/// `E(m) = ∫0^{π/2} (1 − m sin²φ)^{1/2} dφ`. (Johnson writes `K(e)`,
/// `E(e)` with the eccentricity `e = √m` as the modulus.) Valid for
/// `0 ≤ m < 1`; computed by the arithmetic–geometric mean (A&S 17.6).
pub fn elliptic_k_e(m: f64) -> Result<(f64, f64), ContactError> {
    if !m.is_finite() || !(0.0..1.0).contains(&m) {
        return Err(ContactError::EllipticParameterOutOfRange { m });
    }
    let (k, e, _) = elliptic_kc((1.0 - m).sqrt());
    Ok((k, e))
}

// ---------------------------------------------------------------------------
// Hertz contact
// ---------------------------------------------------------------------------

/// Result of a Hertz normal-contact calculation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzContact {
    /// Semi-axis in the rolling direction x \[m\].
    pub a: f64,
    /// Semi-axis in the lateral direction y \[m\].
    pub b: f64,
    /// Eccentricity `e = √(1 − (minor/major)²)` \[-\], 0 for a circle.
    pub eccentricity: f64,
    /// Maximum contact pressure `p0 = 3N/(2π a b)` \[Pa\].
    pub p0: f64,
    /// Elastic approach of distant points of the two bodies `δ` \[m\].
    pub approach: f64,
    /// Relative curvature in the rolling direction `A` \[1/m\].
    pub curvature_a: f64,
    /// Relative curvature in the lateral direction `B` \[1/m\].
    pub curvature_b: f64,
    /// Contact modulus `E* = E/(2(1 − ν²))` \[Pa\].
    pub contact_modulus: f64,
}

impl HertzContact {
    /// Semi-axis ratio a/b \[-\] (rolling over lateral).
    pub fn a_over_b(&self) -> f64 {
        self.a / self.b
    }
}

/// Hertz contact from the two relative curvatures.
///
/// * `n` – normal load \[N\], > 0
/// * `curv_a` – relative curvature `A` in the rolling direction \[1/m\], > 0
/// * `curv_b` – relative curvature `B` in the lateral direction \[1/m\], > 0
/// * `e` – Young's modulus of both bodies \[Pa\], > 0
/// * `nu` – Poisson ratio of both bodies, 0 ≤ ν < 0.5
///
/// See the module documentation for the equations.
pub fn hertz_from_curvatures(n: f64, curv_a: f64, curv_b: f64, e: f64, nu: f64) -> Result<HertzContact, ContactError> {
    let n = require_positive(n, "load", "normal load", "N", "N")?;
    let curv_a = require_positive(curv_a, "contact geometry", "rolling-direction curvature sum", "A", "1/m")?;
    let curv_b = require_positive(curv_b, "contact geometry", "lateral curvature sum", "B", "1/m")?;
    let e_mod = require_positive(e, "material", "Young's modulus", "E", "Pa")?;
    let nu = require_poisson(nu)?;

    let e_star = e_mod / (2.0 * (1.0 - nu * nu));
    let (c_small, c_large) = if curv_a <= curv_b { (curv_a, curv_b) } else { (curv_b, curv_a) };
    let ratio = c_large / c_small;

    let k = solve_axis_ratio(ratio)?;
    let (k_int, _e_int, d) = elliptic_kc(k);

    let major = (3.0 * n * d / (2.0 * PI * c_small * e_star)).cbrt();
    let minor = k * major;
    let p0 = 3.0 * n / (2.0 * PI * major * minor);
    let approach = 3.0 * n * k_int / (2.0 * PI * major * e_star);
    let eccentricity = ((1.0 - k) * (1.0 + k)).sqrt();

    // The major axis lies along the direction of the smaller curvature.
    let (a, b) = if curv_a <= curv_b { (major, minor) } else { (minor, major) };
    Ok(HertzContact {
        a,
        b,
        eccentricity,
        p0,
        approach,
        curvature_a: curv_a,
        curvature_b: curv_b,
        contact_modulus: e_star,
    })
}

/// Solve `E/(k² D) − 1 = ratio` for the semi-axis ratio `k = minor/major`.
fn solve_axis_ratio(ratio: f64) -> Result<f64, ContactError> {
    let f = |k: f64| {
        let (_, e_int, d) = elliptic_kc(k);
        e_int / (k * k * d) - 1.0
    };
    if ratio <= 1.0 {
        return Ok(1.0);
    }
    // Greenwood (1985): a/b ≈ (B/A)^{2/3} as a starting guess; bracket below.
    let mut hi = 1.0_f64;
    let mut lo = (ratio.powf(-2.0 / 3.0) * 0.5).min(0.5);
    let mut tries = 0;
    while f(lo) < ratio {
        hi = lo;
        lo *= 0.25;
        tries += 1;
        if tries > 500 || lo < 1e-150 {
            return Err(ContactError::EccentricityNotFound { ratio });
        }
    }
    // Bisection in ln k (f is strictly decreasing in k).
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if f(mid) > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi / lo - 1.0 < 1e-15 {
            break;
        }
    }
    Ok((lo * hi).sqrt())
}

/// Hertz contact of a wheel on a rail (both of the same elastic material).
///
/// * `n` – normal load on the wheel \[N\], > 0
/// * `r_w` – wheel rolling radius \[m\], > 0
/// * `r_wt` – wheel transverse profile radius `R_w` \[m\]; `f64::INFINITY`
///   for a coned/cylindrical tread, negative for a concave (hollow worn)
///   tread; must not be 0 or NaN
/// * `r_r` – rail head transverse (crown) radius `R_r` \[m\], > 0
/// * `e` – Young's modulus \[Pa\], > 0
/// * `nu` – Poisson ratio, 0 ≤ ν < 0.5
///
/// Curvatures `A = 1/(2 r_w)`, `B = (1/R_w + 1/R_r)/2` (rail longitudinal
/// radius infinite, zero yaw); `B` must be positive.
pub fn hertz_contact(n: f64, r_w: f64, r_wt: f64, r_r: f64, e: f64, nu: f64) -> Result<HertzContact, ContactError> {
    let n = require_positive(n, "load", "normal load", "N", "N")?;
    let r_w = require_positive(r_w, "contact geometry", "wheel rolling radius", "r_w", "m")?;
    if r_wt.is_nan() {
        return Err(ContactError::NonFinite {
            quantity: "wheel transverse profile radius",
            symbol: "R_w",
            value: r_wt,
        });
    }
    if r_wt == 0.0 {
        return Err(ContactError::ZeroWheelTransverseRadius);
    }
    let r_r = require_positive(r_r, "contact geometry", "rail head radius", "R_r", "m")?;
    let e = require_positive(e, "material", "Young's modulus", "E", "Pa")?;
    let nu = require_poisson(nu)?;

    let curv_a = 0.5 / r_w;
    let curv_b = 0.5 * (1.0 / r_wt + 1.0 / r_r);
    if curv_b.is_nan() || curv_b <= 0.0 {
        return Err(ContactError::LateralCurvatureNotPositive { r_wt, r_r, sum: curv_b });
    }
    hertz_from_curvatures(n, curv_a, curv_b, e, nu)
}

// ---------------------------------------------------------------------------
// Kalker's Table E.3
// ---------------------------------------------------------------------------

/// One row of Kalker's Table E.3: `[g, C11(ν=0, 0.25, 0.5),
/// C22(ν=0, 0.25, 0.5), C23(ν=0, 0.25, 0.5)]`.
type KalkerRow = [f64; 10];

/// Kalker's Table E.3, branch `a/b ≤ 1` (rows with `a/b = g`), ordered by
/// increasing `g`.
///
/// Source: J. J. Kalker, *Three-Dimensional Elastic Bodies in Rolling
/// Contact*, Kluwer 1990, Appendix E, Table E.3 (coefficients of the linear
/// theory of rolling contact for elliptical contact areas). Columns
/// ν = 0, 0.25, 0.5 for each of C11, C22, C23.
// 3.14 (C22, g = 0.5, ν = 0.5) is Kalker's number, not π.
#[allow(clippy::approx_constant)]
pub const KALKER_E3_A_LE_B: [KalkerRow; 10] = [
    [0.1, 2.51, 3.31, 4.85, 2.51, 2.52, 2.53, 0.334, 0.473, 0.731],
    [0.2, 2.59, 3.37, 4.81, 2.59, 2.63, 2.66, 0.483, 0.603, 0.809],
    [0.3, 2.68, 3.44, 4.80, 2.68, 2.75, 2.81, 0.607, 0.715, 0.889],
    [0.4, 2.78, 3.53, 4.82, 2.78, 2.88, 2.98, 0.720, 0.823, 0.977],
    [0.5, 2.88, 3.62, 4.83, 2.88, 3.01, 3.14, 0.827, 0.929, 1.07],
    [0.6, 2.98, 3.72, 4.91, 2.98, 3.14, 3.31, 0.930, 1.03, 1.18],
    [0.7, 3.09, 3.81, 4.97, 3.09, 3.28, 3.48, 1.03, 1.14, 1.29],
    // C23(ν=0.25) = 1.25 as supplied; some public copies read 1.15, which
    // breaks the monotone trend 1.14 → 1.25 → 1.36 and is taken as a typo.
    [0.8, 3.19, 3.91, 5.05, 3.19, 3.41, 3.65, 1.13, 1.25, 1.40],
    [0.9, 3.29, 4.01, 5.12, 3.29, 3.54, 3.82, 1.23, 1.36, 1.51],
    [1.0, 3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63],
];

/// Kalker's Table E.3, branch `a/b > 1` (rows with `b/a = g`, i.e.
/// a/b = 10, 5, 3.333, 2.5, 2, 1.667, 1.429, 1.25, 1.111), ordered by
/// increasing `g`; the last row `g = 1` is the circular row shared with
/// [`KALKER_E3_A_LE_B`]. Same source and column layout.
// 3.14 (C22, g = 0.5, ν = 0.5) is Kalker's number, not π.
#[allow(clippy::approx_constant)]
pub const KALKER_E3_A_GT_B: [KalkerRow; 10] = [
    [0.1, 10.7, 11.7, 12.9, 10.7, 12.8, 16.0, 12.2, 14.6, 18.0],
    [0.2, 6.96, 7.78, 8.82, 6.96, 8.14, 9.79, 5.72, 6.63, 7.89],
    [0.3, 5.57, 6.34, 7.34, 5.57, 6.40, 7.51, 3.79, 4.32, 5.01],
    [0.4, 4.84, 5.57, 6.57, 4.84, 5.48, 6.31, 2.88, 3.24, 3.70],
    [0.5, 4.37, 5.10, 6.11, 4.37, 4.90, 5.56, 2.35, 2.62, 2.96],
    [0.6, 4.06, 4.78, 5.80, 4.06, 4.50, 5.04, 2.01, 2.23, 2.50],
    [0.7, 3.82, 4.54, 5.58, 3.82, 4.21, 4.67, 1.76, 1.95, 2.18],
    [0.8, 3.65, 4.36, 5.42, 3.65, 3.99, 4.39, 1.58, 1.75, 1.94],
    [0.9, 3.51, 4.22, 5.30, 3.51, 3.81, 4.16, 1.44, 1.59, 1.77],
    [1.0, 3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63],
];

/// Kalker's dimensionless linear-theory coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalkerCoefficients {
    /// Longitudinal coefficient C11 \[-\].
    pub c11: f64,
    /// Lateral coefficient C22 \[-\].
    pub c22: f64,
    /// Lateral/spin coupling coefficient C23 \[-\].
    pub c23: f64,
}

/// Kalker's `C11`, `C22`, `C23` for semi-axis ratio `a/b` (a rolling,
/// b lateral) and Poisson ratio ν.
///
/// Bilinear interpolation in Kalker's Table E.3: linear in
/// `g = min(a/b, b/a)` within the branch (`a/b ≤ 1` or `a/b > 1`) and
/// linear in ν between the columns 0, 0.25, 0.5. Errors if `a/b` is
/// outside 0.1..10 (no extrapolation) or ν outside [0, 0.5).
pub fn kalker_coefficients(a_over_b: f64, nu: f64) -> Result<KalkerCoefficients, ContactError> {
    if !a_over_b.is_finite() {
        return Err(ContactError::NonFinite { quantity: "contact ellipse ratio", symbol: "a/b", value: a_over_b });
    }
    if a_over_b <= 0.0 {
        return Err(ContactError::OutsideKalkerTable { a_over_b });
    }
    let nu = require_poisson(nu)?;
    let (table, g) = if a_over_b <= 1.0 { (&KALKER_E3_A_LE_B, a_over_b) } else { (&KALKER_E3_A_GT_B, 1.0 / a_over_b) };
    // Tolerate round-off of a/b = 10 or 0.1 computed in floating point.
    const G_MIN: f64 = 0.1;
    if g < G_MIN * (1.0 - 1e-12) {
        return Err(ContactError::OutsideKalkerTable { a_over_b });
    }
    let g = g.clamp(G_MIN, 1.0);

    // Row interval [i, i+1] with g_i <= g <= g_{i+1}.
    let mut i = 0;
    while i + 2 < table.len() && g > table[i + 1][0] {
        i += 1;
    }
    let (r0, r1) = (&table[i], &table[i + 1]);
    let tg = (g - r0[0]) / (r1[0] - r0[0]);

    // Column interval in nu.
    let (j, tn) = if nu <= 0.25 { (0, nu / 0.25) } else { (1, (nu - 0.25) / 0.25) };
    let value = |coef: usize| {
        let col = 1 + 3 * coef + j;
        let at = |row: &KalkerRow| row[col] + tn * (row[col + 1] - row[col]);
        at(r0) + tg * (at(r1) - at(r0))
    };
    Ok(KalkerCoefficients { c11: value(0), c22: value(1), c23: value(2) })
}

// ---------------------------------------------------------------------------
// Dimensional creep coefficients
// ---------------------------------------------------------------------------

/// Kalker's linear creep coefficients with the contact they were computed
/// from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepCoefficients {
    /// Longitudinal creep coefficient `f11 = G a b C11` \[N\].
    pub f11: f64,
    /// Lateral creep coefficient `f22 = G a b C22` \[N\].
    pub f22: f64,
    /// Lateral/spin creep coefficient `f23 = G (a b)^{3/2} C23` \[N m\].
    pub f23: f64,
    /// Shear modulus `G = E/(2(1 + ν))` \[Pa\].
    pub shear_modulus: f64,
    /// Kalker's dimensionless coefficients used.
    pub kalker: KalkerCoefficients,
    /// The Hertz contact used.
    pub hertz: HertzContact,
}

/// Hertz contact plus Kalker's linear creep coefficients for a wheel on a
/// rail. Arguments as in [`hertz_contact`].
pub fn creep_coefficients(
    n: f64,
    r_w: f64,
    r_wt: f64,
    r_r: f64,
    e: f64,
    nu: f64,
) -> Result<CreepCoefficients, ContactError> {
    let hertz = hertz_contact(n, r_w, r_wt, r_r, e, nu)?;
    let kalker = kalker_coefficients(hertz.a_over_b(), nu)?;
    let g = e / (2.0 * (1.0 + nu));
    let ab = hertz.a * hertz.b;
    Ok(CreepCoefficients {
        f11: g * ab * kalker.c11,
        f22: g * ab * kalker.c22,
        f23: g * ab * ab.sqrt() * kalker.c23,
        shear_modulus: g,
        kalker,
        hertz,
    })
}

/// Kalker longitudinal creep coefficient `f11` \[N\].
///
/// `n` normal load \[N\], `r_w` wheel rolling radius \[m\], `r_wt` wheel
/// transverse profile radius \[m\] (`f64::INFINITY` for a coned tread,
/// negative if concave), `r_r` rail head transverse radius \[m\], `e` Young's
/// modulus \[Pa\], `nu` Poisson ratio. See [`creep_coefficients`].
pub fn kalker_f11(n: f64, r_w: f64, r_wt: f64, r_r: f64, e: f64, nu: f64) -> Result<f64, ContactError> {
    creep_coefficients(n, r_w, r_wt, r_r, e, nu).map(|c| c.f11)
}

/// Kalker lateral creep coefficient `f22` \[N\]. Arguments as [`kalker_f11`].
pub fn kalker_f22(n: f64, r_w: f64, r_wt: f64, r_r: f64, e: f64, nu: f64) -> Result<f64, ContactError> {
    creep_coefficients(n, r_w, r_wt, r_r, e, nu).map(|c| c.f22)
}

/// Kalker lateral/spin creep coefficient `f23` \[N m\]. Arguments as
/// [`kalker_f11`].
pub fn kalker_f23(n: f64, r_w: f64, r_wt: f64, r_r: f64, e: f64, nu: f64) -> Result<f64, ContactError> {
    creep_coefficients(n, r_w, r_wt, r_r, e, nu).map(|c| c.f23)
}

/// Linearised normal contact stiffness of one wheel on its rail \[N/m\]:
/// `k = dN/d(delta) = 3 N / (2 delta)`, with `delta` the Hertz elastic
/// approach at the load `n` ([`hertz_contact`]; `delta` grows as `N^(2/3)`,
/// Johnson 1985 eq. 4.22). Arguments as [`kalker_f11`].
pub fn hertz_stiffness(n: f64, r_w: f64, r_wt: f64, r_r: f64, e: f64, nu: f64) -> Result<f64, ContactError> {
    let h = hertz_contact(n, r_w, r_wt, r_r, e, nu)?;
    Ok(1.5 * n / h.approach)
}

// ---------------------------------------------------------------------------
// The creep coefficients as functions of the model language
// ---------------------------------------------------------------------------

/// The dimensions of the arguments of Kalker's creep coefficients, with
/// what each is: normal load [N], wheel rolling radius, wheel and rail
/// transverse radii [m], Young's modulus [Pa], Poisson's ratio [1].
const KALKER_ARGS: [(Dimension, &str); 6] = [
    (Dimension::FORCE, "the normal load"),
    (Dimension::LENGTH, "the rolling radius"),
    (Dimension::LENGTH, "the wheel's transverse radius"),
    (Dimension::LENGTH, "the rail's transverse radius"),
    (Dimension::new(1, -1, -2), "Young's modulus"),
    (Dimension::NONE, "Poisson's ratio"),
];

/// One of [`kalker_f11`], [`kalker_f22`], [`kalker_f23`] registered in the
/// expression language under its own name: six arguments in its order,
/// `ContactError`s as messages, generated as a call of the same function.
const fn kalker_spec(
    name: &'static str,
    eval: fn(&[f64]) -> Result<f64, String>,
    path: &'static str,
    result: Dimension,
) -> FuncSpec {
    FuncSpec {
        name,
        arity: 6,
        eval: Eval::Fallible(eval),
        derivative: None,
        code: Code::Fallible(path),
        dims: DimRule::Args { args: &KALKER_ARGS, result },
    }
}

/// `kalker_f11(N, r_w, R_w, R_r, E, nu)` [N] in the expression language.
pub const KALKER_F11: FuncSpec = kalker_spec(
    "kalker_f11",
    |a| kalker_f11(a[0], a[1], a[2], a[3], a[4], a[5]).map_err(|e| e.to_string()),
    "contact::kalker_f11",
    Dimension::FORCE,
);
/// `kalker_f22(N, r_w, R_w, R_r, E, nu)` [N] in the expression language.
pub const KALKER_F22: FuncSpec = kalker_spec(
    "kalker_f22",
    |a| kalker_f22(a[0], a[1], a[2], a[3], a[4], a[5]).map_err(|e| e.to_string()),
    "contact::kalker_f22",
    Dimension::FORCE,
);
/// `kalker_f23(N, r_w, R_w, R_r, E, nu)` [N m] in the expression language.
pub const KALKER_F23: FuncSpec = kalker_spec(
    "kalker_f23",
    |a| kalker_f23(a[0], a[1], a[2], a[3], a[4], a[5]).map_err(|e| e.to_string()),
    "contact::kalker_f23",
    Dimension::MOMENT,
);

/// `hertz_stiffness(N, r_w, R_w, R_r, E, nu)` [N/m] in the expression language.
pub const HERTZ_STIFFNESS: FuncSpec = kalker_spec(
    "hertz_stiffness",
    |a| hertz_stiffness(a[0], a[1], a[2], a[3], a[4], a[5]).map_err(|e| e.to_string()),
    "contact::hertz_stiffness",
    Dimension::STIFFNESS,
);

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    /// The linearised Hertz stiffness is dN/d(delta): a central difference of
    /// the approach over +-1e-4 of the load (the coach's wheel, 63.7 kN) within
    /// 1e-7 (the difference's truncation error, (1e-4)^2 / 6 of the curvature).
    #[test]
    fn hertz_stiffness_is_the_derivative_of_the_load() {
        let (n, r, rr) = (63_743.225, 0.476, 0.3);
        let k = hertz_stiffness(n, r, f64::INFINITY, rr, STEEL_E, STEEL_NU).expect("k");
        let d = |n: f64| hertz_contact(n, r, f64::INFINITY, rr, STEEL_E, STEEL_NU).expect("hertz").approach;
        let e = 1e-4 * n;
        let fd = 2.0 * e / (d(n + e) - d(n - e));
        assert!((k / fd - 1.0).abs() < 1e-7, "{k} vs {fd}");
        assert!(k > 5e8 && k < 5e9, "{k} N/m");
    }

    use super::*;

    /// |actual − expected| ≤ rel · |expected|
    fn assert_rel(actual: f64, expected: f64, rel: f64, what: &str) {
        let err = (actual - expected).abs();
        assert!(
            err <= rel * expected.abs(),
            "{what}: got {actual}, expected {expected} (rel. error {:.3e} > {rel:.1e})",
            err / expected.abs()
        );
    }

    const STEEL_E: f64 = 2.1e11; // EN 1993-1-1 §3.2.6
    const STEEL_NU: f64 = 0.3; // EN 1993-1-1 §3.2.6

    // --- elliptic integrals ------------------------------------------------

    #[test]
    fn elliptic_integrals_at_zero() {
        // K(0) = E(0) = π/2 exactly (A&S 17.3.11, 17.3.12). Tolerance: a few ulp.
        let (k, e) = elliptic_k_e(0.0).expect("m = 0 is valid");
        assert_rel(k, PI / 2.0, 1e-15, "K(0)");
        assert_rel(e, PI / 2.0, 1e-15, "E(0)");
    }

    #[test]
    fn elliptic_integrals_tabulated() {
        // A&S Table 17.1, parameter convention m = k² = sin²α:
        //   α = 45° (m = 0.5): K = 1.8540746773, E = 1.3506438810
        //   α = 60° (m = 0.75): K = 2.1565156475, E = 1.2110560276
        // Table values carry 10 significant digits: tolerance 1e-9 relative.
        let (k, e) = elliptic_k_e(0.5).expect("valid");
        assert_rel(k, 1.854_074_677_3, 1e-9, "K(0.5)");
        assert_rel(e, 1.350_643_881_0, 1e-9, "E(0.5)");
        let (k, e) = elliptic_k_e(0.75).expect("valid");
        assert_rel(k, 2.156_515_647_5, 1e-9, "K(0.75)");
        assert_rel(e, 1.211_056_027_6, 1e-9, "E(0.75)");
    }

    #[test]
    fn elliptic_difference_has_no_cancellation() {
        // D = (K − E)/m → π/4 (1 + 3m/8 + ...) for small m (series of
        // A&S 17.3.11/17.3.12). At m = 1e-10 the next term is < 1e-10.
        let kc = (1.0_f64 - 1e-10).sqrt();
        let (_, _, d) = elliptic_kc(kc);
        assert_rel(d, PI / 4.0, 1e-9, "D(m→0)");
    }

    #[test]
    fn elliptic_parameter_out_of_range() {
        assert!(elliptic_k_e(1.0).is_err());
        assert!(elliptic_k_e(-0.1).is_err());
        assert!(elliptic_k_e(f64::NAN).is_err());
    }

    // --- Hertz -------------------------------------------------------------

    #[test]
    fn hertz_sphere_on_flat_matches_closed_form() {
        // Johnson (1985) §4.2, solids of revolution: a = (3 N R / (4 E*))^{1/3},
        // δ = a²/R, p0 = 3N/(2π a²), with A = B = 1/(2R).
        // The elliptic solver must reproduce the closed form to round-off:
        // tolerance 1e-12 relative.
        let (n, r) = (1000.0, 0.02);
        let c = hertz_from_curvatures(n, 0.5 / r, 0.5 / r, STEEL_E, STEEL_NU).expect("valid");
        let e_star = STEEL_E / (2.0 * (1.0 - STEEL_NU * STEEL_NU));
        let a_exact = (3.0 * n * r / (4.0 * e_star)).cbrt();
        assert_rel(c.a, a_exact, 1e-12, "a");
        assert_rel(c.b, a_exact, 1e-12, "b");
        assert_rel(c.approach, a_exact * a_exact / r, 1e-12, "approach");
        assert_rel(c.p0, 3.0 * n / (2.0 * PI * a_exact * a_exact), 1e-12, "p0");
        assert!(c.eccentricity.abs() < 1e-12);
    }

    #[test]
    fn hertz_wheel_on_crossing_equal_radii_is_circular() {
        // Wheel r_w = 0.5 m with infinite transverse radius on a rail head of
        // R_r = 0.5 m gives A = B = 1 m⁻¹: circular contact with R = 0.5 m
        // (Johnson §4.2 closed form as above). Tolerance 1e-12.
        let n = 50_000.0;
        let c = hertz_contact(n, 0.5, f64::INFINITY, 0.5, STEEL_E, STEEL_NU).expect("valid");
        let e_star = STEEL_E / (2.0 * (1.0 - STEEL_NU * STEEL_NU));
        let a_exact = (3.0 * n * 0.5 / (4.0 * e_star)).cbrt();
        assert_rel(c.a, a_exact, 1e-12, "a");
        assert_rel(c.b, a_exact, 1e-12, "b");
    }

    #[test]
    fn hertz_ratio_equation_against_tabulated_integrals() {
        // Independent check of the eccentricity solve: for k = b/a = 0.5
        // (m = e² = 0.75, modular angle 60°) A&S Table 17.1 gives
        // K = 2.1565156475, E = 1.2110560276, hence by the Hertz relation
        // (Johnson §4.2; Table 9-4 of the "9 Contact Stresses" chapter)  B/A = (E/k² − K)/(K − E).
        // Solving the inverse problem must return k = 0.5. The tabulated
        // integrals have 10 digits, the ratio loses ~1 digit: tolerance 1e-8.
        let (kk, ee) = (2.156_515_647_5, 1.211_056_027_6);
        let k = 0.5;
        let ratio = (ee / (k * k) - kk) / (kk - ee);
        // A along x (smaller curvature) => a is the major axis.
        let c = hertz_from_curvatures(1.0e4, 1.0, ratio, STEEL_E, STEEL_NU).expect("valid");
        assert_rel(c.b / c.a, 0.5, 1e-8, "b/a");
        assert_rel(c.eccentricity, 0.75_f64.sqrt(), 1e-8, "e");
        // Semi-axis from Johnson's A-relation with the tabulated integrals:
        // a³ = 3 N (K − E) / (2π e² A E*).
        let e_star = STEEL_E / (2.0 * (1.0 - STEEL_NU * STEEL_NU));
        let a3 = 3.0 * 1.0e4 * (kk - ee) / (2.0 * PI * 0.75 * 1.0 * e_star);
        assert_rel(c.a, a3.cbrt(), 1e-8, "a");
        // Same geometry rotated by 90°: axes swap.
        let r = hertz_from_curvatures(1.0e4, ratio, 1.0, STEEL_E, STEEL_NU).expect("valid");
        assert_rel(r.a / r.b, 0.5, 1e-8, "a/b rotated");
        assert_rel(r.b, c.a, 1e-12, "major axis rotated");
    }

    #[test]
    fn hertz_greenwood_asymptote() {
        // Greenwood (1985, J. Tribol. 107:501) asymptotic estimate
        // a/b ≈ (B/A)^{2/3} (major over minor). It is only an estimate
        // (no accuracy is claimed in the abstract); 5 % is a loose sanity
        // bound for 1 < B/A ≤ 10 (the exact solution deviates by 0.02 % at
        // B/A = 1.5 and 3.1 % at B/A = 10), not an accuracy claim.
        for &ratio in &[1.5, 2.0, 5.0, 10.0] {
            let c = hertz_from_curvatures(1.0e4, 1.0, ratio, STEEL_E, STEEL_NU).expect("valid");
            assert_rel(c.a / c.b, ratio.powf(2.0 / 3.0), 0.05, "Greenwood a/b");
        }
    }

    #[test]
    fn hertz_satisfies_load_balance() {
        // p0 = 3N/(2π a b) ⇔ N = (2/3) π a b p0 (Johnson §4.2), round-off only.
        let n = 63_743.225;
        let c = hertz_contact(n, 0.476, f64::INFINITY, 0.3, STEEL_E, STEEL_NU).expect("valid");
        assert_rel(2.0 / 3.0 * PI * c.a * c.b * c.p0, n, 1e-13, "load");
    }

    #[test]
    fn hertz_concave_wheel_accepted_when_curvature_positive() {
        // Hollow tread R_w = −1.0 m on R_r = 0.3 m: B = (−1 + 3.333)/2 > 0.
        let c = hertz_contact(50_000.0, 0.46, -1.0, 0.3, STEEL_E, STEEL_NU).expect("valid");
        let flat = hertz_contact(50_000.0, 0.46, f64::INFINITY, 0.3, STEEL_E, STEEL_NU).expect("valid");
        // Smaller lateral curvature ⇒ wider lateral semi-axis.
        assert!(c.b > flat.b);
    }

    // --- Hertz error cases ---------------------------------------------------

    #[test]
    fn hertz_error_cases() {
        // negative rail radius
        let err = hertz_contact(5e4, 0.46, f64::INFINITY, -0.3, STEEL_E, STEEL_NU).expect_err("negative R_r");
        assert_eq!(err.to_string(), "non-physical contact geometry: rail head radius R_r = -0.3 m must be positive");
        // negative rolling radius
        assert!(matches!(
            hertz_contact(5e4, -0.46, f64::INFINITY, 0.3, STEEL_E, STEEL_NU),
            Err(ContactError::NotPositive { symbol: "r_w", .. })
        ));
        // nu = 0.5 and nu = 0.6
        let err = hertz_contact(5e4, 0.46, f64::INFINITY, 0.3, STEEL_E, 0.5).expect_err("nu");
        assert_eq!(err, ContactError::PoissonOutOfRange { nu: 0.5 });
        let err = hertz_contact(5e4, 0.46, f64::INFINITY, 0.3, STEEL_E, 0.6).expect_err("nu");
        assert_eq!(err.to_string(), "Poisson ratio nu = 0.6 outside [0, 0.5)");
        assert!(hertz_contact(5e4, 0.46, f64::INFINITY, 0.3, STEEL_E, -0.1).is_err());
        // N <= 0
        for n in [0.0, -1.0] {
            assert!(matches!(
                hertz_contact(n, 0.46, f64::INFINITY, 0.3, STEEL_E, STEEL_NU),
                Err(ContactError::NotPositive { symbol: "N", .. })
            ));
        }
        // non-finite inputs
        assert!(matches!(
            hertz_contact(f64::NAN, 0.46, f64::INFINITY, 0.3, STEEL_E, STEEL_NU),
            Err(ContactError::NonFinite { .. })
        ));
        assert!(hertz_contact(5e4, 0.46, f64::NAN, 0.3, STEEL_E, STEEL_NU).is_err());
        assert!(hertz_contact(5e4, 0.46, f64::INFINITY, f64::INFINITY, STEEL_E, STEEL_NU).is_err());
        assert!(hertz_contact(5e4, 0.46, f64::INFINITY, 0.3, 0.0, STEEL_NU).is_err());
        // R_w = 0
        assert_eq!(hertz_contact(5e4, 0.46, 0.0, 0.3, STEEL_E, STEEL_NU), Err(ContactError::ZeroWheelTransverseRadius));
        // concave wheel tighter than the rail: B < 0
        assert!(matches!(
            hertz_contact(5e4, 0.46, -0.2, 0.3, STEEL_E, STEEL_NU),
            Err(ContactError::LateralCurvatureNotPositive { .. })
        ));
        // exactly conformal: B = 0
        assert!(matches!(
            hertz_contact(5e4, 0.46, -0.3, 0.3, STEEL_E, STEEL_NU),
            Err(ContactError::LateralCurvatureNotPositive { .. })
        ));
    }

    // --- Kalker table --------------------------------------------------------

    #[test]
    fn kalker_table_circular_nu_025() {
        // Kalker (1990) Table E.3, a/b = 1, ν = 0.25: C11 = 4.12, C22 = 3.67,
        // C23 = 1.47. Table lookup, no interpolation: tolerance 1e-12.
        let c = kalker_coefficients(1.0, 0.25).expect("valid");
        assert_rel(c.c11, 4.12, 1e-12, "C11");
        assert_rel(c.c22, 3.67, 1e-12, "C22");
        assert_rel(c.c23, 1.47, 1e-12, "C23");
    }

    #[test]
    fn kalker_table_nodes_both_branches() {
        // Kalker Table E.3 nodes (ν = 0.5 itself is rejected, so the
        // ν = 0 and 0.25 columns are used):
        // a/b = 10 (g = 0.1, a > b), ν = 0: C11 = 10.7, C22 = 10.7, C23 = 12.2;
        // a/b = 0.1, ν = 0.25: C11 = 3.31, C22 = 2.52, C23 = 0.473;
        // a/b = 2 (g = 0.5, a > b), ν = 0.25: 5.10, 4.90, 2.62. Tolerance 1e-12.
        let c = kalker_coefficients(10.0, 0.0).expect("valid");
        assert_rel(c.c11, 10.7, 1e-12, "C11 a/b=10");
        assert_rel(c.c22, 10.7, 1e-12, "C22 a/b=10");
        assert_rel(c.c23, 12.2, 1e-12, "C23 a/b=10");
        let c = kalker_coefficients(0.1, 0.25).expect("valid");
        assert_rel(c.c11, 3.31, 1e-12, "C11 a/b=0.1");
        assert_rel(c.c22, 2.52, 1e-12, "C22 a/b=0.1");
        assert_rel(c.c23, 0.473, 1e-12, "C23 a/b=0.1");
        let c = kalker_coefficients(2.0, 0.25).expect("valid");
        assert_rel(c.c11, 5.10, 1e-12, "C11 a/b=2");
        assert_rel(c.c22, 4.90, 1e-12, "C22 a/b=2");
        assert_rel(c.c23, 2.62, 1e-12, "C23 a/b=2");
    }

    #[test]
    fn kalker_interpolated_points_match_hand_interpolation() {
        // Hand interpolation in Table E.3 (linear in g, then in ν):
        //
        // (1) a/b = 0.45 (g = 0.45, a ≤ b), ν = 0.3 (1/5 of the way 0.25 → 0.5)
        //   C11: g=0.4 row 3.53|4.82, g=0.5 row 3.62|4.83 → 3.575|4.825
        //        → 3.575 + 0.2·1.25 = 3.825
        //   C22: 2.88|2.98, 3.01|3.14 → 2.945|3.06 → 2.945 + 0.2·0.115 = 2.968
        //   C23: 0.823|0.977, 0.929|1.07 → 0.876|1.0235 → 0.876 + 0.2·0.1475 = 0.9055
        //
        // (2) a/b = 4/3 (g = 0.75, a > b), ν = 0.1 (2/5 of the way 0 → 0.25)
        //   C11: b/a=0.7 row 3.82|4.54, 0.8 row 3.65|4.36 → 3.735|4.45 → 4.021
        //   C22: 3.82|4.21, 3.65|3.99 → 3.735|4.10 → 3.881
        //   C23: 1.76|1.95, 1.58|1.75 → 1.67|1.85 → 1.742
        //
        // Only round-off separates the two: tolerance 1e-12.
        let c = kalker_coefficients(0.45, 0.3).expect("valid");
        assert_rel(c.c11, 3.825, 1e-12, "C11 (1)");
        assert_rel(c.c22, 2.968, 1e-12, "C22 (1)");
        assert_rel(c.c23, 0.9055, 1e-12, "C23 (1)");
        let c = kalker_coefficients(4.0 / 3.0, 0.1).expect("valid");
        assert_rel(c.c11, 4.021, 1e-12, "C11 (2)");
        assert_rel(c.c22, 3.881, 1e-12, "C22 (2)");
        assert_rel(c.c23, 1.742, 1e-12, "C23 (2)");
    }

    #[test]
    fn kalker_continuous_across_circular_row() {
        // Both branches share the a/b = 1 row; the interpolant must be
        // continuous there (round-off tolerance 1e-9 for a 1e-9 step).
        let lo = kalker_coefficients(1.0 - 1e-9, 0.3).expect("valid");
        let hi = kalker_coefficients(1.0 + 1e-9, 0.3).expect("valid");
        assert_rel(lo.c11, hi.c11, 1e-8, "C11");
        assert_rel(lo.c22, hi.c22, 1e-8, "C22");
        assert_rel(lo.c23, hi.c23, 1e-8, "C23");
    }

    #[test]
    fn kalker_table_error_cases() {
        let err = kalker_coefficients(0.05, 0.25).expect_err("g < 0.1");
        assert_eq!(err.to_string(), "contact ellipse ratio a/b = 0.05 outside Kalker's table (0.1..10)");
        assert!(matches!(kalker_coefficients(10.5, 0.25), Err(ContactError::OutsideKalkerTable { .. })));
        assert!(kalker_coefficients(0.0, 0.25).is_err());
        assert!(kalker_coefficients(-1.0, 0.25).is_err());
        assert!(kalker_coefficients(f64::NAN, 0.25).is_err());
        assert!(kalker_coefficients(1.0, 0.5).is_err());
    }

    // --- creep coefficients --------------------------------------------------

    #[test]
    fn creep_coefficients_scale_as_defined() {
        // f11 = G a b C11, f22 = G a b C22, f23 = G (ab)^{3/2} C23 (Kalker 1990):
        // recompute from the returned pieces; round-off tolerance 1e-14.
        let c = creep_coefficients(63_743.225, 0.476, f64::INFINITY, 0.3, STEEL_E, STEEL_NU).expect("valid");
        let g = STEEL_E / (2.0 * (1.0 + STEEL_NU));
        let ab = c.hertz.a * c.hertz.b;
        assert_rel(c.f11, g * ab * c.kalker.c11, 1e-14, "f11");
        assert_rel(c.f22, g * ab * c.kalker.c22, 1e-14, "f22");
        assert_rel(c.f23, g * ab.powf(1.5) * c.kalker.c23, 1e-14, "f23");
        let f11 = kalker_f11(63_743.225, 0.476, f64::INFINITY, 0.3, STEEL_E, STEEL_NU);
        assert_eq!(f11, Ok(c.f11));
    }

    #[test]
    fn creep_functions_report_errors() {
        assert!(kalker_f11(-1.0, 0.476, f64::INFINITY, 0.3, STEEL_E, STEEL_NU).is_err());
        assert!(kalker_f22(6e4, 0.476, f64::INFINITY, -0.3, STEEL_E, STEEL_NU).is_err());
        assert!(kalker_f23(6e4, 0.476, f64::INFINITY, 0.3, STEEL_E, 0.5).is_err());
        // Very flat rail head: a/b < 0.1 → outside Kalker's table, an error.
        let err = kalker_f22(6e4, 0.476, f64::INFINITY, 1.0e3, STEEL_E, STEEL_NU).expect_err("outside table");
        assert!(matches!(err, ContactError::OutsideKalkerTable { .. }));
    }

    #[test]
    fn reference_coach_regression() {
        // Reference coach (IR AC/EMU/T), inputs documented in
        // docs/theory-contact.md: N = 13 t · 9.80665 / 2, r_w = 0.476 m,
        // coned tread (R_w = ∞), 60E1 rail crown R_r = 0.300 m,
        // E = 2.1e11 Pa, ν = 0.3 (EN 1993-1-1 §3.2.6).
        // Expected numbers are a REGRESSION record of this module's own
        // output (no independent published value exists); tolerance 1e-6.
        let n = 13_000.0 * 9.806_65 / 2.0;
        let c = creep_coefficients(n, 0.476, f64::INFINITY, 0.3, STEEL_E, STEEL_NU).expect("valid");
        assert_rel(c.hertz.a, COACH_A, 1e-6, "a");
        assert_rel(c.hertz.b, COACH_B, 1e-6, "b");
        assert_rel(c.f11, COACH_F11, 1e-6, "f11");
        assert_rel(c.f22, COACH_F22, 1e-6, "f22");
        assert_rel(c.f23, COACH_F23, 1e-6, "f23");
    }

    // Regression values (see `reference_coach_regression`).
    const COACH_A: f64 = 6.266_943_873e-3; // m
    const COACH_B: f64 = 4.608_179_441e-3; // m
    const COACH_F11: f64 = 1.092_997_243e7; // N
    const COACH_F22: f64 = 9.843_524_924e6; // N
    const COACH_F23: f64 = 2.409_905_850e4; // N m
}
