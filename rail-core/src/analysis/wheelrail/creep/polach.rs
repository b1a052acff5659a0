//! Polach's method: the creep force of an elliptical contact in closed
//! form.
//!
//! O. Polach, "A fast wheel-rail forces calculation computer code",
//! Vehicle System Dynamics 33 (Suppl.) (1999) 728-739; the reduction
//! factors `k_A`, `k_S` of O. Polach, "Creep forces in simulations of
//! traction vehicles running on adhesion limit", Wear 258 (2005) 992-1000
//! (`k_A = k_S = 1` is the 1999 method). With the longitudinal and lateral
//! creepages `s_x = xi`, `s_y = eta` and the spin `psi = phi`:
//!
//! ```text
//! s_yC = s_y + psi a   if |s_y + psi a| > |s_y|,   else s_y;     s_C = sqrt(s_x^2 + s_yC^2)
//! c_jj = sqrt((C11 s_x / s)^2 + (C22 s_y / s)^2),   s = sqrt(s_x^2 + s_y^2)
//! eps  = (pi G a b c_jj / (4 Q mu)) s_C
//! F    = (2 Q mu / pi) (k_A eps / (1 + (k_A eps)^2) + atan(k_S eps))
//! T_x  = -F s_x / s_C,       T_y = -F s_y / s_C + F_yS
//! K_S  = 1 + 6.3 (1 - exp(-a/b))
//! eps_psi = (8/3) (G b sqrt(a b) / (Q mu)) C23 s_C / K_S
//! delta   = (eps_psi^2 - 1) / (eps_psi^2 + 1)
//! K_M  = eps_psi (delta^3/3 - delta^2/2 + 1/6) - sqrt((1 - delta^2)^3) / 3
//! F_yS = (9/16) a Q mu K_S K_M psi / s_C
//! ```
//!
//! `Q` the normal force. For small creepage `F -> G a b c_jj s_C` and
//! `F_yS -> -G (ab)^(3/2) C23 psi`: Kalker's linear theory; `eps_psi` is
//! written with `s_C` (not `psi a`), which is what makes the spin part
//! linear in `psi` there (the form as a function of `psi a` alone would be
//! dimensionally inconsistent in the paper's notation as restated here, and
//! the two coincide for pure spin). The signs follow this module's
//! convention (forces of the rail on the wheel, opposite the creepage).
//! The paper's text was not available here; the formulas follow its
//! published structure as restated in the secondary literature, and the
//! tests check the linear limit and the saturation at `mu Q`.

use super::CreepInput;
use std::f64::consts::PI;

/// Polach's method with the reduction factors of the 2005 extension
/// (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polach {
    /// Reduction factor `k_A` of the initial slope in the area of adhesion (1: Polach 1999).
    pub k_a: f64,
    /// Reduction factor `k_S` in the area of slip (1: Polach 1999).
    pub k_s: f64,
}

impl Default for Polach {
    /// `k_A = k_S = 1`: the 1999 method.
    fn default() -> Self {
        Polach { k_a: 1.0, k_s: 1.0 }
    }
}

impl Polach {
    /// `[T_x, T_y]` [N].
    pub fn forces(&self, c: &CreepInput) -> [f64; 2] {
        let (a, b, g, q, mu) = (c.a_m, c.b_m, c.shear_modulus_pa, c.normal_n, c.mu);
        let [sx, sy, psi] = c.creepage;
        let [c11, c22, c23] = c.kalker;
        let syc = if (sy + psi * a).abs() > sy.abs() { sy + psi * a } else { sy };
        // Roots of sums of squares, not hypot, and x sqrt(x) for x^(3/2):
        // libm's hypot and pow were a third of this law's cost (callgrind,
        // the nonlinear bench); creepages of at most ~1 square far from
        // overflow or underflow to matter.
        let sc = (sx * sx + syc * syc).sqrt();
        if sc == 0.0 {
            return [0.0, 0.0];
        }
        let s2 = sx * sx + sy * sy;
        let cjj = if s2 > 0.0 { (((c11 * sx).powi(2) + (c22 * sy).powi(2)) / s2).sqrt() } else { c22 };
        let qmu = q * mu;
        let eps = PI * g * a * b * cjj * sc / (4.0 * qmu);
        let ka = self.k_a * eps;
        let f = 2.0 * qmu / PI * (ka / (1.0 + ka * ka) + (self.k_s * eps).atan());
        let ks = 1.0 + 6.3 * (1.0 - (-a / b).exp());
        let eps_psi = 8.0 / 3.0 * g * b * (a * b).sqrt() / qmu * c23 * sc / ks;
        let e2 = eps_psi * eps_psi;
        let delta = (e2 - 1.0) / (e2 + 1.0);
        let d2 = delta * delta;
        let t = (1.0 - d2).max(0.0);
        let km = eps_psi * (d2 * delta / 3.0 - d2 / 2.0 + 1.0 / 6.0) - t * t.sqrt() / 3.0;
        let fys = 9.0 / 16.0 * a * qmu * ks * km * psi / sc;
        [-f * sx / sc, -f * sy / sc + fys]
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{contact_case, linear_and_saturated_combined};
    use super::super::CreepLaw;
    use super::*;

    #[test]
    fn linear_at_small_creepage_and_mu_n_at_large() {
        // Small: eps ~ 1e-4, F = G a b c s (1 - O(eps^2)). Combined xi and
        // eta: the resultant is along the creepage with c_jj, not Kalker's
        // C11 xi, C22 eta: 3 % here (C11/C22 = 1.05 at a/b = 2). Large:
        // atan(eps) -> pi/2 as 1 - 2/(pi eps); at s = 0.05 eps ~ 57: within 2 %.
        linear_and_saturated_combined(&CreepLaw::Polach(Polach::default()), 1e-6, 0.04, 2e-2);
    }

    #[test]
    fn spin_in_the_linear_range_is_kalkers() {
        // Combined small lateral creepage and spin: T_y = -f22 eta - f23 phi.
        let c = contact_case([0.0, 2e-7, 3e-5]);
        let (f, l) = (Polach::default().forces(&c), c.linear());
        assert!((f[1] - l[1]).abs() < 1e-4 * l[1].abs(), "{f:?} vs {l:?}");
    }
}
