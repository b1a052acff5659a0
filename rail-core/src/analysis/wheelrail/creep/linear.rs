//! Kalker's linear theory, unsaturated: the tangential force of the
//! contact's linear coefficients (module docs of [`super`]),
//!
//! ```text
//! T_x = -f11 xi,   T_y = -f22 eta - f23 phi,
//! ```
//!
//! J. J. Kalker, "On the rolling contact of two elastic bodies in the
//! presence of dry friction", thesis, Delft 1967; coefficients from Table
//! E.3 (Kalker, Three-dimensional elastic bodies in rolling contact,
//! Kluwer 1990). The law the linear `[[wheelset]]` element is written in,
//! so the profile contact with it poses the element's problem on the
//! profiles' geometry (the small-amplitude check of
//! docs/contact-geometry.md). It ignores `mu`: in flange contact or at large
//! creepage its forces exceed `mu N` without bound, which is why it is a
//! check and a linearisation, not a law for limit cycles.

use super::CreepInput;

/// Kalker's linear theory (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KalkerLinear;

impl KalkerLinear {
    /// `[T_x, T_y]` [N].
    pub fn forces(&self, c: &CreepInput) -> [f64; 2] {
        c.linear()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::contact_case;
    use super::super::CreepLaw;
    use super::*;

    #[test]
    fn is_kalkers_coefficients_at_any_creepage() {
        // Exactly -f11 xi and -f22 eta - f23 phi, f = G a b C (Kalker
        // 1990 Table E.3 at a/b = 2), also far beyond saturation.
        for cr in [[1e-7, 0.0, 0.0], [0.0, -2e-3, 0.0], [0.05, 0.03, 0.4]] {
            let c = contact_case(cr);
            let f = CreepLaw::Linear(KalkerLinear).forces(&c);
            let g = 82e9 * 8e-3 * 4e-3;
            let want =
                [-g * c.kalker[0] * cr[0], -g * c.kalker[1] * cr[1] - g * (32e-6f64).sqrt() * c.kalker[2] * cr[2]];
            for k in 0..2 {
                assert!((f[k] - want[k]).abs() <= 1e-12 * want[k].abs().max(1.0), "{cr:?}: {f:?} vs {want:?}");
            }
        }
    }
}
