//! The stability figures of `rail stability` (issue 9): every unstable
//! interval shaded on the damping and frequency plots, speeds marked along
//! the root-locus branches.

use rail_core::jobs::stability;
use rail_core::report::check::check_svg;
use rail_core::report::figures::{locus_marks, stability_figures};

/// wagon2 with the override of `eigen_models::two_unstable_intervals_on_the_wagon`
/// (k_px = 0.8 MN/m, lambda_e = 0.1) on 10:400:10 km/h has two unstable
/// intervals (72.9-86.0 km/h, and from 92.7 km/h on, asserted there): the
/// damping and the frequency plot each hold exactly one shaded band per
/// interval (the band rectangles carry ids `...-band-k`), the root locus
/// marks 100, 200 and 300 km/h (the round step for a 390 km/h span,
/// [`locus_marks`]) with text on the branches, and all three pass the layout
/// checks.
#[test]
fn every_unstable_interval_is_shaded() {
    let (asm, p, grid) = crate::util::wagon2_two_intervals();
    let req = stability::Request {
        speeds_m_s: grid,
        tolerance_m_s: rail_core::stability::DEFAULT_SPEED_TOLERANCE,
        shapes_at_m_s: Vec::new(),
    };
    let (r, _) = stability::run(&asm, &p, &req, &mut |_, _| {}).expect("sweep");
    assert_eq!(r.intervals.len(), 2, "{:?}", r.intervals);
    let figs = stability_figures(&r);
    for (stem, plot) in &figs {
        let svg = plot.to_svg().expect("svg");
        let found = check_svg(&svg).expect("parses");
        assert!(found.problems.is_empty(), "{stem}: {:#?}", found.problems);
        let bands = svg.matches("-band-").count();
        match *stem {
            "damping" | "frequency" => {
                assert_eq!(bands, 2, "{stem}: one shaded band per unstable interval");
                // Both bands are drawn: the first ends at the offset, so
                // neither covers the other.
                assert_eq!(plot.bands.len(), 2);
                let (a, b) = (&plot.bands[0], &plot.bands[1]);
                assert!(a.hi < b.lo && b.hi.is_infinite(), "{stem}: {:?} {:?}", (a.lo, a.hi), (b.lo, b.hi));
                assert!((a.lo - 72.9).abs() < 0.1 && (a.hi - 86.0).abs() < 0.1 && (b.lo - 92.7).abs() < 0.1);
            }
            "root_locus" => {
                assert_eq!(bands, 0);
                let labels: Vec<&str> = svg
                    .lines()
                    .filter(|l| l.contains(r#"class="point-label""#))
                    .filter_map(|l| l.rsplit_once("\">").and_then(|(_, t)| t.strip_suffix("</text>")))
                    .collect();
                for v in ["100", "200", "300"] {
                    assert!(labels.contains(&v), "root locus: no mark at {v} km/h in {labels:?}");
                }
                assert!(labels.iter().all(|t| ["100", "200", "300"].contains(t)), "{labels:?}");
            }
            other => panic!("unexpected figure {other}"),
        }
    }
}

/// The marked speeds: round multiples strictly inside the range, moved to
/// grid speeds, none at the ends (circle and triangle mark those).
#[test]
fn locus_marks_are_round_interior_grid_speeds() {
    let grid: Vec<f64> = (0..=76).map(|i| 20.0 + 5.0 * i as f64).collect(); // 20:400:5 km/h
    let at: Vec<f64> = locus_marks(&grid).iter().map(|&s| grid[s]).collect();
    assert_eq!(at, vec![100.0, 200.0, 300.0]);
    let coarse = [10.0, 37.0, 64.0, 91.0, 118.0];
    let at: Vec<f64> = locus_marks(&coarse).iter().map(|&s| coarse[s]).collect();
    // Step 20 for a 108 km/h span: 20, 40, 60, 80, 100 map to 10 (an end,
    // dropped), 37, 64, 91 and 91 again (kept once).
    assert_eq!(at, vec![37.0, 64.0, 91.0]);
    assert!(locus_marks(&[50.0, 60.0]).is_empty());
}
