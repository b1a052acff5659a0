//! Shen, Hedrick & Elkins: Kalker's linear forces saturated by the
//! Johnson-Vermeulen cubic.
//!
//! Z. Y. Shen, J. K. Hedrick, J. A. Elkins, "A comparison of alternative
//! creep force models for rail vehicle dynamic analysis", Proc. 8th IAVSD
//! Symposium, Cambridge MA, 1983 (Swets & Zeitlinger 1984), 591-605, with
//! P. J. Vermeulen & K. L. Johnson, J. Appl. Mech. 31 (1964) 338-340. From
//! the linear forces `T_lin` (module docs of [`super`]) and
//! `u = |T_lin| / (mu N)`:
//!
//! ```text
//! |T| = mu N (u - u^2/3 + u^3/27)   (u <= 3),     |T| = mu N   (u > 3),
//! ```
//!
//! in the direction of `T_lin`. The cubic is the same as the saturation of
//! the linear-element time domain (`simulate::nonlinear::saturation_factor`).

use super::CreepInput;
use crate::simulate::nonlinear::saturation_factor;

/// The Shen-Hedrick-Elkins law (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Shen;

impl Shen {
    /// `[T_x, T_y]` [N].
    pub fn forces(&self, c: &CreepInput) -> [f64; 2] {
        let l = c.linear();
        let u = l[0].hypot(l[1]) / (c.mu * c.normal_n);
        let s = saturation_factor(u);
        [l[0] * s, l[1] * s]
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::linear_and_saturated;
    use super::super::CreepLaw;
    use super::*;

    #[test]
    fn linear_at_small_creepage_and_mu_n_at_large() {
        // Small: 1 - u/3 with u ~ 1e-4: 3e-5 relative. Large: u = 3 and
        // beyond give exactly mu N.
        linear_and_saturated(&CreepLaw::Shen(Shen), 1e-3, 1e-12);
    }
}
