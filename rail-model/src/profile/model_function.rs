//! The model-language function
//! `conicity(wheel, rail, gauge, inclination, amplitude)`, evaluated when a
//! model is loaded.
//!
//! ```text
//! lambda_e = { value = "conicity('s1002', 'uic60', 1.435, 1/40, 0.003)", unit = "-" }
//! ```
//!
//! * `wheel`, `rail`: built-in profile names ([`super::builtin_names`]) or
//!   profile files (SIMPACK `.prw`/`.prr`), relative to the model file;
//! * `gauge`: track gauge in m, measured 14 mm below the top of rail;
//! * `inclination`: rail inclination as a ratio (`1/40`, `1/20`);
//! * `amplitude`: wheelset amplitude in m.
//!
//! It returns the EN 15302 equivalent conicity (kinematic-motion
//! integration, [`super::conicity`]) of the symmetric pair. The wheelset is
//! the Manchester benchmark's apart from the gauge: flange-back distance
//! `gauge - 75 mm` (1435 - 1360 there, CONTACT `test_mbench.f90`), flange
//! back at the profile's own position or -70 mm, nominal radius 460 mm; the
//! conicity hardly depends on the radius (it enters only through the roll).
//! The number and all of this go into the parameter's source.

use super::conicity::{equivalent_conicity, DeltaR};
use super::geometry::{ContactGeometry, TrackGeometry, WheelsetGeometry};
use super::read::{load, ProfileOptions};
use super::ProfileKind;
use crate::symbolic::functions::{Code, DimRule, Eval, FuncSpec};
use std::path::Path;

/// `conicity(...)` in the expression language: five arguments, evaluated by
/// the model loader (through [`conicity`]) when the file is read, so the
/// expression and the generated code hold its number.
pub const CONICITY: FuncSpec = FuncSpec {
    name: "conicity",
    arity: 5,
    eval: Eval::LoadTime,
    derivative: None,
    code: Code::Folded,
    dims: DimRule::Number,
};

/// Flange-back distance below the gauge, mm: 1435 - 1360 for the Manchester
/// benchmark (CONTACT `test_mbench.f90`).
pub const GAUGE_MINUS_BACK_TO_BACK_MM: f64 = 75.0;

/// Evaluates `conicity(...)`: `(tan gamma_e, provenance)`. Errors are
/// messages for the argument list (the caller places them in the file).
pub fn conicity(
    wheel: &str,
    rail: &str,
    gauge_m: f64,
    inclination: f64,
    amplitude_m: f64,
    base: Option<&Path>,
) -> Result<(f64, String), String> {
    if !(gauge_m > 0.5 && gauge_m < 2.0) {
        return Err(format!("conicity: the gauge is in metres (e.g. 1.435), got {gauge_m}"));
    }
    if !(0.0..0.2).contains(&inclination) {
        return Err(format!("conicity: the rail inclination is a ratio such as 1/40, got {inclination}"));
    }
    if !(amplitude_m > 0.0 && amplitude_m < 0.02) {
        return Err(format!("conicity: the amplitude is in metres (e.g. 0.003 for 3 mm), got {amplitude_m}"));
    }
    let o = ProfileOptions::default();
    let w = load(wheel, base, Some(ProfileKind::Wheel), &o).map_err(|e| format!("conicity: {}", e.brief()))?;
    let r = load(rail, base, Some(ProfileKind::Rail), &o).map_err(|e| format!("conicity: {}", e.brief()))?;
    let gauge = gauge_m * 1000.0;
    let track = TrackGeometry { gauge, inclination: inclination.atan(), ..TrackGeometry::default() };
    let ws = WheelsetGeometry { back_to_back: gauge - GAUGE_MINUS_BACK_TO_BACK_MM, ..WheelsetGeometry::default() };
    let g = ContactGeometry::symmetric(&w, &r, &track, &ws).map_err(|e| format!("conicity: {e}"))?;
    let a = amplitude_m * 1000.0;
    let reach = a + 3.0;
    let n = 1201;
    let ys: Vec<f64> = (0..n).map(|i| -reach + 2.0 * reach * i as f64 / (n - 1) as f64).collect();
    let sw = g.sweep(&ys).map_err(|e| format!("conicity: {e}"))?;
    let dr = DeltaR::new(&sw.samples(|s| s.delta_r())).map_err(|e| format!("conicity: {e}"))?;
    let r0 = 0.5 * (g.nominal_radius()[0] + g.nominal_radius()[1]);
    let c = equivalent_conicity(&dr, r0, g.half_contact_spacing(), a).map_err(|e| format!("conicity: {e}"))?;
    let incl = if inclination > 0.0 {
        format!("1:{}", (1000.0 / inclination).round() / 1000.0)
    } else {
        "upright rails".into()
    };
    let prov = format!(
        "conicity('{wheel}', '{rail}', gauge {gauge} mm at 14 mm, {incl}, amplitude {a} mm) = {:.6}: EN 15302 \
         kinematic integration of Delta r(y) computed by rail from the profiles ({}; {}); flange-back distance {} mm \
         (gauge - 75 mm), wheel origins at +-{:.1} mm, r0 {r0} mm; regression {:.6}, harmonic {:.6}",
        c.tan_gamma_e,
        w.source,
        r.source,
        ws.back_to_back,
        g.half_contact_spacing(),
        c.regression,
        c.harmonic,
    );
    Ok((c.tan_gamma_e, prov))
}

#[cfg(test)]
mod tests {
    use crate::model::Model;
    use std::path::Path;

    const WHEELSET: &str = include_str!("../../../models/wheelset.toml");
    const OLD: &str = r#"lambda_e = { value = 0.05, unit = "-", description = "equivalent conicity", source = "new 1 in 20 coned tread (tan of the 1:20 taper); estimate for service, no IR worn-profile conicity found" }"#;

    fn with_lambda(value: &str) -> String {
        assert!(WHEELSET.contains(OLD));
        WHEELSET.replace(OLD, &format!("lambda_e = {{ value = \"{value}\", unit = \"-\" }}"))
    }

    #[test]
    fn conicity_is_evaluated_at_load_with_its_source() {
        let m = Model::from_str(&with_lambda("conicity('s1002', 'uic60', 1.435, 1/40, 0.003)"), "w.toml").unwrap();
        let p = m.parameters.iter().find(|p| p.name == "lambda_e").unwrap();
        // The value of the rail-core suite's Manchester test (0.1837 at 3 mm).
        let v = p.expr.as_num().unwrap();
        assert!((v - 0.1837).abs() < 5e-4, "{v}");
        let s = p.source.as_deref().unwrap();
        assert!(s.contains("EN 15302") && s.contains("MBench_S1002_v3.prw") && s.contains("1:40"), "{s}");
        // Files relative to the model's folder work too.
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
        let text = with_lambda("conicity('profiles/MBench_S1002_v3.prw', 'uic60', 1.435, 1/40, 0.003)");
        let m = Model::from_str_in(&text, "w.toml", Some(&dir)).unwrap();
        let q = m.parameters.iter().find(|p| p.name == "lambda_e").unwrap();
        assert!((q.expr.as_num().unwrap() - v).abs() < 1e-12);
    }

    #[test]
    fn bad_conicity_calls_point_at_the_arguments() {
        let err = |v: &str| Model::from_str(&with_lambda(v), "w.toml").unwrap_err().to_string();
        let e = err("conicity('s1003', 'uic60', 1.435, 1/40, 0.003)");
        assert!(e.starts_with("w.toml:") && e.contains("neither a file nor a built-in"), "{e}");
        let e = err("conicity('s1002', 'uic60', 1435, 1/40, 0.003)");
        assert!(e.contains("gauge is in metres"), "{e}");
        let e = err("conicity('s1002', 'uic60', 1.435, 1/40, m_w)");
        assert!(e.contains("must be constant numbers"), "{e}");
        let e = err("conicity(1.435, 'uic60', 1.435, 1/40, 0.003)");
        assert!(e.contains("quoted profile name"), "{e}");
        let e = err("conicity('s1002', 'uic60', 1.435)");
        assert!(e.contains("takes 5 argument(s), got 3"), "{e}");
        let e = err("2*'s1002'");
        assert!(e.contains("only be an argument of conicity"), "{e}");
        let e = err("conicity('uic60', 's1002', 1.435, 1/40, 0.003)");
        assert!(e.contains("is a rail profile"), "{e}");
    }
}
