//! Text view of the speed-versus-conicity map of `rail hunting --wheels`
//! ([`crate::jobs::hunting::ConicityMap`]; its CSV is
//! [`super::csv::conicity_map`], its plot [`super::figures::conicity_map`]).

use crate::jobs::hunting::ConicityMap;
use std::fmt::Write as _;

/// One line per wheel profile: conicity per amplitude, then the
/// continuation's speeds and character; warnings last.
pub fn conicity_map(r: &ConicityMap) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "model {}: speed-versus-conicity map, {} wheel profiles", r.about.model, r.rows.len());
    for p in &r.about.provenance {
        let _ = writeln!(o, "  {p}");
    }
    let kmh = |v: Option<f64>| v.map(|v| format!("{:.1}", v * 3.6)).unwrap_or_else(|| "-".into());
    let mut head = format!("  {:<24}", "wheel");
    for a in &r.amplitudes_m {
        let _ = write!(head, " {:>9}", format!("λe {}mm", super::csv::display(a * 1e3)));
    }
    let _ = writeln!(head, " {:>11} {:>8} {:>11} {:>8}  character", "nonlin km/h", "onset", "linearised", "matrices");
    o.push_str(&head);
    for row in &r.rows {
        let mut l = format!("  {:<24}", row.wheel);
        for c in &row.conicity {
            let cell = match (c.en15302, c.no_oscillation) {
                (Some(x), _) => format!("{x:.4}"),
                (None, true) => "no osc.".into(),
                (None, false) => "-".into(),
            };
            let _ = write!(l, " {cell:>9}");
        }
        let h = &row.hunting;
        let _ = writeln!(
            l,
            " {:>11} {:>8} {:>11} {:>8}  {}",
            kmh(h.diagram.nonlinear_critical_m_s),
            kmh(h.diagram.onset_m_s),
            kmh(h.linearised_critical_speed_m_s),
            kmh(h.linear_model_critical_speed_m_s),
            h.diagram.character.unwrap_or("-")
        );
        o.push_str(&l);
    }
    let _ = writeln!(
        o,
        "  (nonlin: lowest speed of a stable limit cycle on the down branch; onset: the up branch's small disturbance grows; \
         linearised: the same laws about the centred running; matrices: the model's linear numbers, the same for every wheel)"
    );
    for w in &r.about.warnings {
        let _ = writeln!(o, "warning: {w}");
    }
    let _ = writeln!(o, "map: {:.2} s", r.seconds);
    o
}
