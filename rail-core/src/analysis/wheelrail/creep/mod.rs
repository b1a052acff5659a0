//! Creep-force laws: the tangential force of one elliptical (Hertz)
//! contact from its creepages, one law per file.
//!
//! * [`fastsim`]: Kalker's simplified theory by the FASTSIM algorithm
//!   (Kalker 1982);
//! * [`polach`]: Polach's fast method (Polach 1999, with the reduction
//!   factors of Polach 2005);
//! * [`shen`]: Kalker's linear theory saturated by the Johnson-Vermeulen
//!   cubic (Shen, Hedrick & Elkins 1983);
//! * [`linear`]: Kalker's linear theory unsaturated (Kalker 1967), the
//!   linear element's law on the profiles' geometry (a check, not a law for
//!   limit cycles).
//!
//! # Frame and signs
//!
//! The contact frame of [`crate::analysis::wheelrail`]: `x'` the rolling
//! direction (forward), `y'` lateral in the contact plane, `z'` the contact
//! normal pointing into the rail. Creepages are those of the wheel
//! relative to the rail: longitudinal `xi` and lateral `eta` [-] (slip
//! velocity over the speed), spin `phi` [1/m] (the relative angular
//! velocity about `z'` over the speed). The forces returned are those of the
//! rail on the wheel, `[T_x', T_y']` [N]; at small creepage every law tends
//! to Kalker's linear theory
//!
//! ```text
//! T_x = -f11 xi,   T_y = -f22 eta - f23 phi,
//! f11 = G a b C11,  f22 = G a b C22,  f23 = G (a b)^(3/2) C23,
//! ```
//!
//! and at large creepage the resultant tends to `mu N` (tests in each file).

pub mod fastsim;
pub mod linear;
pub mod polach;
pub mod shen;

pub use fastsim::Fastsim;
pub use linear::KalkerLinear;
pub use polach::Polach;
pub use shen::Shen;

/// One contact as a creep law sees it (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CreepInput {
    /// Creepages `[xi, eta, phi]`: `[-, -, 1/m]` (module docs).
    pub creepage: [f64; 3],
    /// Semi-axis in the rolling direction `a` [m].
    pub a_m: f64,
    /// Semi-axis in the lateral direction `b` [m].
    pub b_m: f64,
    /// Normal force `N` [N] (>= 0).
    pub normal_n: f64,
    /// Friction coefficient `mu` [-].
    pub mu: f64,
    /// Shear modulus `G` [Pa].
    pub shear_modulus_pa: f64,
    /// Kalker's `C11, C22, C23` for this ellipse (Table E.3).
    pub kalker: [f64; 3],
}

impl CreepInput {
    /// Kalker's linear-theory coefficients `[f11, f22, f23]` [N, N, N m].
    pub fn coefficients(&self) -> [f64; 3] {
        let ab = self.a_m * self.b_m;
        let g = self.shear_modulus_pa;
        [g * ab * self.kalker[0], g * ab * self.kalker[1], g * ab * ab.sqrt() * self.kalker[2]]
    }

    /// Kalker's linear theory (module docs), `[T_x, T_y]` [N].
    pub fn linear(&self) -> [f64; 2] {
        let [f11, f22, f23] = self.coefficients();
        let [xi, eta, phi] = self.creepage;
        [-f11 * xi, -f22 * eta - f23 * phi]
    }
}

/// The creep law of a simulation (module docs): one of the three, chosen
/// by name (`rail_model::model::CREEP_LAW_NAMES`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CreepLaw {
    /// FASTSIM (Kalker 1982).
    Fastsim(Fastsim),
    /// Polach (1999, 2005).
    Polach(Polach),
    /// Shen-Hedrick-Elkins (1983).
    Shen(Shen),
    /// Kalker's linear theory, unsaturated (Kalker 1967).
    Linear(KalkerLinear),
}

impl CreepLaw {
    /// The law by name (one of `rail_model::model::CREEP_LAW_NAMES`, or
    /// `shen-hedrick-elkins`), with default settings.
    pub fn parse(name: &str) -> Result<CreepLaw, String> {
        match name.trim().to_ascii_lowercase().as_str() {
            "fastsim" => Ok(CreepLaw::Fastsim(Fastsim::default())),
            "polach" => Ok(CreepLaw::Polach(Polach::default())),
            "shen" | "shen-hedrick-elkins" => Ok(CreepLaw::Shen(Shen)),
            "linear" => Ok(CreepLaw::Linear(KalkerLinear)),
            other => {
                Err(format!("creep law '{other}': expected one of {}", rail_model::model::CREEP_LAW_NAMES.join(", ")))
            }
        }
    }

    /// The law's name and source for reports.
    pub fn name(&self) -> String {
        match self {
            CreepLaw::Fastsim(f) => format!(
                "FASTSIM (Kalker 1982), {}x{} elements, {} traction bound",
                f.strips,
                f.elements,
                match f.bound {
                    fastsim::TractionBound::Parabolic => "parabolic",
                    fastsim::TractionBound::Elliptic => "elliptical",
                }
            ),
            CreepLaw::Polach(p) if p.k_a == 1.0 && p.k_s == 1.0 => "Polach (1999)".into(),
            CreepLaw::Polach(p) => format!("Polach (2005), k_A = {}, k_S = {}", p.k_a, p.k_s),
            CreepLaw::Shen(_) => "Shen-Hedrick-Elkins (1983)".into(),
            CreepLaw::Linear(_) => "Kalker linear theory (1967), unsaturated".into(),
        }
    }

    /// `[T_x, T_y]` [N], the rail's force on the wheel (module docs).
    pub fn forces(&self, c: &CreepInput) -> [f64; 2] {
        if !(c.normal_n > 0.0 && c.a_m > 0.0 && c.b_m > 0.0) {
            return [0.0, 0.0];
        }
        match self {
            CreepLaw::Fastsim(f) => f.forces(c),
            CreepLaw::Polach(p) => p.forces(c),
            CreepLaw::Shen(s) => s.forces(c),
            CreepLaw::Linear(l) => l.forces(c),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn every_model_file_name_parses_and_others_are_refused() {
        for n in rail_model::model::CREEP_LAW_NAMES {
            assert!(CreepLaw::parse(n).is_ok(), "{n}");
        }
        let e = CreepLaw::parse("kalker").unwrap_err();
        assert!(e.contains("expected one of fastsim, polach, shen, linear"), "{e}");
    }

    /// CONTACT's FASTSIM example (eve70a/CONTACT examples/fastsim.inp,
    /// Apache-2.0): a = 8 mm, b = 4 mm, N = 82 kN, G = 82 GPa, nu = 0.28,
    /// mu = 0.3; Kalker's coefficients from this project's Table E.3
    /// interpolation at a/b = 2.
    pub(crate) fn contact_case(creepage: [f64; 3]) -> CreepInput {
        let k = rail_model::contact::kalker_coefficients(2.0, 0.28).expect("table");
        CreepInput {
            creepage,
            a_m: 8e-3,
            b_m: 4e-3,
            normal_n: 82e3,
            mu: 0.3,
            shear_modulus_pa: 82e9,
            kalker: [k.c11, k.c22, k.c23],
        }
    }

    /// Every law at small creepage is Kalker's linear theory (relative
    /// `tol`; for combined creepages `combined`: Polach's force follows the
    /// creepage direction, not Kalker's anisotropic coefficients), and at
    /// large creepage the resultant is `mu N` (within `sat`).
    pub(crate) fn linear_and_saturated(law: &CreepLaw, tol: f64, sat: f64) {
        linear_and_saturated_combined(law, tol, tol, sat)
    }

    pub(crate) fn linear_and_saturated_combined(law: &CreepLaw, tol: f64, combined: f64, sat: f64) {
        for dir in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.6, -0.8, 0.0]] {
            let small = contact_case([1e-7 * dir[0], 1e-7 * dir[1], 0.0]);
            let (f, l) = (law.forces(&small), small.linear());
            let t = if dir[0] != 0.0 && dir[1] != 0.0 { combined } else { tol };
            for k in 0..2 {
                assert!((f[k] - l[k]).abs() <= t * l[0].hypot(l[1]), "{} {dir:?}: {f:?} vs {l:?}", law.name());
            }
            let big = contact_case([0.05 * dir[0], 0.05 * dir[1], 0.0]);
            let f = law.forces(&big);
            let r = f[0].hypot(f[1]) / (big.mu * big.normal_n);
            assert!((r - 1.0).abs() <= sat, "{} {dir:?}: |T|/(mu N) = {r}", law.name());
            // Opposite to the creepage.
            assert!(f[0] * dir[0] <= 0.0 && f[1] * dir[1] <= 0.0, "{f:?}");
        }
        // Spin alone, small: T_y = -f23 phi.
        let small = contact_case([0.0, 0.0, 1e-6]);
        let (f, l) = (law.forces(&small), small.linear());
        assert!(
            (f[1] - l[1]).abs() <= tol * l[1].abs() && f[0].abs() <= tol * l[1].abs(),
            "{}: {f:?} vs {l:?}",
            law.name()
        );
    }
}
