//! Contact geometry from wheel/rail profiles: closed forms, symmetry, the
//! coned wheel, the Manchester benchmark pair (S1002/UIC60 1:40, 1435 mm)
//! and the run time of a 2000-shift sweep.

use rail_core::inputs::profile::read::parse_text;
use rail_core::inputs::profile::*;

fn opts() -> ProfileOptions {
    ProfileOptions::default()
}

fn placement(rail: f64, wheel: f64) -> Placement {
    Placement {
        rail_origin: [rail, rail],
        wheel_origin: [wheel, wheel],
        rail_top: [0.0, 0.0],
        rail_top_u: [0.0, 0.0],
        gauge_point_u: None,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Closed form of a circular wheel (profile radius `rw`, lowest point at the
/// profile origin) on a circular rail head (`rr`, top at its origin), both
/// convex: the wheel-circle centres are a four-bar linkage on the rail-circle
/// centres (docs/contact-geometry.md, "Circular profiles"). For a roll `phi`
/// returns `(y, Delta r, delta_L, delta_R)`.
fn circles(phi: f64, rw: f64, rr: f64, r0: f64, pl: &Placement) -> (f64, f64, f64, f64) {
    let (yr, lw) = (pl.rail_origin[1], pl.wheel_origin[1]);
    let rho = rw + rr;
    let (c, s) = (phi.cos(), phi.sin());
    let d = ((yr - lw * c).powi(2) + (lw * s).powi(2)).sqrt();
    let h = (rho * rho - d * d).sqrt();
    let (my, mz) = (-h * lw * s / d, rr - h * (yr - lw * c) / d);
    let y = my + (r0 - rw) * s;
    let mut r = [0.0; 2];
    let mut delta = [0.0; 2];
    for (i, sg) in [-1.0f64, 1.0].into_iter().enumerate() {
        let cw = (my + sg * lw * c, mz + sg * lw * s);
        let (dy, dz) = (sg * yr - cw.0, rr - cw.1);
        r[i] = r0 - rw + rw * (-s * dy + c * dz) / rho;
        delta[i] = (sg * dy / dz).atan();
    }
    (y, r[1] - r[0], delta[0], delta[1])
}

/// Closed form of a cone (`z_w = -lambda u`) on circular rail heads of
/// radius `rr` (centre at `(+-Y_r, rr)`): for a roll `phi` the tangency of
/// each line to its circle is linear in `(y, z_axle)`, a 2x2 system
/// (docs/contact-geometry.md, "Coned wheel"). Returns `(y, Delta r)`.
/// Offset of `P0` from `(y, z)`, direction, unit normal, circle centre.
type Side4 = ((f64, f64), (f64, f64), (f64, f64), (f64, f64));

fn cone_on_circles(phi: f64, lambda: f64, rr: f64, r0: f64, pl: &Placement) -> (f64, f64) {
    let (yr, lw) = (pl.rail_origin[1], pl.wheel_origin[1]);
    let (c, s) = (phi.cos(), phi.sin());
    let k = (1.0 + lambda * lambda).sqrt();
    // Per side: P0 = (y + aY, z + aZ), direction d, unit normal n towards the rail.
    let sides = [
        (
            (-lw * c - r0 * s, -lw * s + r0 * c),
            (-c + lambda * s, -s - lambda * c),
            ((-s - lambda * c) / k, (c - lambda * s) / k),
            (-yr, rr),
        ),
        (
            (lw * c - r0 * s, lw * s + r0 * c),
            (c + lambda * s, s - lambda * c),
            ((-(s - lambda * c)) / k, (c + lambda * s) / k),
            (yr, rr),
        ),
    ];
    // n . (C - P0) = rr  =>  nY y + nZ z = n.C - n.a - rr.
    let row = |(a, _, n, cc): Side4| (n.0, n.1, n.0 * cc.0 + n.1 * cc.1 - n.0 * a.0 - n.1 * a.1 - rr);
    let (a1, b1, c1) = row(sides[0]);
    let (a2, b2, c2) = row(sides[1]);
    let det = a1 * b2 - a2 * b1;
    let y = (c1 * b2 - c2 * b1) / det;
    let z = (a1 * c2 - a2 * c1) / det;
    let mut r = [0.0; 2];
    for (i, (a, d, n, cc)) in sides.into_iter().enumerate() {
        let p0 = (y + a.0, z + a.1);
        let foot = (cc.0 - rr * n.0, cc.1 - rr * n.1);
        let u = ((foot.0 - p0.0) * d.0 + (foot.1 - p0.1) * d.1) / (k * k);
        r[i] = r0 - lambda * u;
    }
    (y, r[1] - r[0])
}

fn cone(lambda: f64) -> Profile {
    let text: String = (0..=200)
        .map(|i| {
            let u = -40.0 + 0.5 * i as f64;
            format!("{u} {}\n", -lambda * u)
        })
        .collect();
    parse_text(&text, "cone.txt", ProfileKind::Wheel, &opts()).unwrap()
}

fn manchester() -> ContactGeometry {
    let w = builtin("s1002", &opts()).unwrap().unwrap();
    let r = builtin("uic60", &opts()).unwrap().unwrap();
    ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &WheelsetGeometry::default()).unwrap()
}

fn shifts(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect()
}

#[test]
fn exact_circles_match_the_four_bar_closed_form_to_1e9() {
    // Exact circles (no spline) test the search itself.
    let (rw, rr, r0) = (100.0, 300.0, 460.0);
    let w = Profile::circle(ProfileKind::Wheel, rw, 60.0).unwrap();
    let r = Profile::circle(ProfileKind::Rail, rr, 200.0).unwrap();
    let g = ContactGeometry::with_placement([&w, &w], [&r, &r], [r0, r0], placement(790.0, 750.0)).unwrap();
    for phi in [-8e-3, -3e-3, -1e-3, -1e-4, 2e-4, 1.5e-3, 4e-3, 9e-3] {
        let (y, dr, dl, drt) = circles(phi, rw, rr, r0, g.placement());
        let st = g.solve(y).unwrap();
        assert!(rel(st.roll, phi) < 1e-9, "phi {phi}: roll {} (y {y})", st.roll);
        assert!(rel(st.delta_r(), dr) < 1e-9, "phi {phi}: dr {} vs {dr}", st.delta_r());
        assert!(rel(st.left.contact_angle, dl) < 1e-9 && rel(st.right.contact_angle, drt) < 1e-9);
        // delta_R = gamma_R - phi, delta_L = gamma_L + phi; radii are the circles'.
        assert!((st.right.wheel_angle - phi - st.right.contact_angle).abs() < 1e-12);
        assert!((st.left.wheel_angle + phi - st.left.contact_angle).abs() < 1e-12);
        assert!(rel(st.right.wheel_radius, rw) < 1e-9 && rel(st.left.rail_radius, rr) < 1e-9);
    }
}

#[test]
fn shipped_circle_files_match_the_closed_form_to_their_precision() {
    // circ_r100.prw / circ_r300.prr are the same circles written with 6
    // decimals (+-5e-7 mm) every 0.1 / 0.3 mm (the wheel file also sits
    // 4.9e-5 mm low, which cancels in Delta r), fitted by the interpolating
    // spline. The rounding tilts the fitted slopes by up to ~2e-6 rad; a
    // slope error e moves the tangency point by e / (1/R_w + 1/R_r) = 75 e mm
    // and the rolling radius by tan(gamma) times that, up to ~1e-4 mm here.
    // Observed over these rolls (shifts -49 .. 42 mm): Delta r 1.2e-4 mm,
    // angles 2.4e-6 rad, roll 8e-10 rad; the tolerances are 2.5x that.
    let w = builtin("circ_r100", &opts()).unwrap().unwrap();
    let r = builtin("circ_r300", &opts()).unwrap().unwrap();
    let g = ContactGeometry::with_placement([&w, &w], [&r, &r], [460.0, 460.0], placement(790.0, 750.0)).unwrap();
    for phi in [-6e-3, -1e-3, 5e-4, 3e-3, 7e-3] {
        let (y, dr, dl, drt) = circles(phi, 100.0, 300.0, 460.0, g.placement());
        let st = g.solve(y).unwrap();
        assert!((st.delta_r() - dr).abs() < 3e-4, "phi {phi}: {} vs {dr}", st.delta_r());
        assert!((st.left.contact_angle - dl).abs() < 6e-6 && (st.right.contact_angle - drt).abs() < 6e-6);
        assert!((st.roll - phi).abs() < 2e-9, "{} {phi}", st.roll);
    }
}

#[test]
fn symmetric_pairs_give_odd_delta_r_and_sign_free_conicity() {
    let g = manchester();
    for y in [0.1, 0.9, 2.5, 4.0, 5.5, 7.0, 9.0] {
        let (a, b) = (g.solve(y).unwrap(), g.solve(-y).unwrap());
        assert!((a.delta_r() + b.delta_r()).abs() < 1e-9 * a.delta_r().abs(), "{y}");
        assert!((a.roll + b.roll).abs() < 1e-9 * a.roll.abs());
        assert!((a.right.contact_angle - b.left.contact_angle).abs() < 1e-9);
    }
    // tan(gamma_e) of Delta r(y) and of the mirrored -Delta r(-y) (the same
    // motion started to the other side) agree.
    let sw = g.sweep(&shifts(-10.0, 10.0, 801)).unwrap();
    let s = sw.samples(|st| st.delta_r());
    let mirrored: Vec<(f64, f64)> = s.iter().rev().map(|&(y, d)| (-y, -d)).collect();
    let (d1, d2) = (DeltaR::new(&s).unwrap(), DeltaR::new(&mirrored).unwrap());
    for a in [1.0, 3.0, 6.0] {
        let (c1, c2) =
            (equivalent_conicity(&d1, 460.0, 750.0, a).unwrap(), equivalent_conicity(&d2, 460.0, 750.0, a).unwrap());
        assert!((c1.tan_gamma_e - c2.tan_gamma_e).abs() < 1e-9 && (c1.harmonic - c2.harmonic).abs() < 1e-9);
        assert!((c1.turning.0 + c1.turning.1).abs() < 1e-6);
    }
}

#[test]
fn a_cone_matches_its_closed_form_and_gives_its_slope_plus_the_roll_term() {
    let (r0, rr) = (460.0, 300.0);
    for lambda in [0.05, 0.025] {
        let w = cone(lambda);
        let r = Profile::circle(ProfileKind::Rail, rr, 60.0).unwrap();
        let g = ContactGeometry::with_placement([&w, &w], [&r, &r], [r0, r0], placement(760.0, 750.0)).unwrap();
        // The search against the closed form (a straight line is exact in the spline).
        for phi in [-5e-4, -1e-4, 3e-4] {
            let (y, dr) = cone_on_circles(phi, lambda, rr, r0, g.placement());
            let st = g.solve(y).unwrap();
            assert!(rel(st.roll, phi) < 1e-9 && rel(st.delta_r(), dr) < 1e-9, "{lambda} {phi}: {} {dr}", st.delta_r());
            // On a cone both contact angles are the cone angle -+ roll.
            assert!((st.right.contact_angle - (lambda.atan() - phi)).abs() < 1e-12);
        }
        // tan(gamma_e) is the same at every amplitude and for all three methods;
        // it is lambda (1 + (r0 + R_r) sigma / l0): the roll sigma = -phi l0 / y
        // moves the contact on the wheel by (r0 + R_r) phi (docs, "Coned wheel").
        // That relation is first order in the roll (|phi| <= 4e-4 rad at 8 mm);
        // the neglected terms are O(lambda phi) ~ 2e-5 relative, hence 5e-5.
        let sw = g.sweep(&shifts(-8.0, 8.0, 801)).unwrap();
        assert!(sw.jumps.is_empty());
        let d = DeltaR::new(&sw.samples(|s| s.delta_r())).unwrap();
        let sigma = -g.solve(1.0).unwrap().roll * 750.0;
        let expected = lambda * (1.0 + (r0 + rr) * sigma / 750.0);
        for a in [1.0, 3.0, 6.0] {
            let c = equivalent_conicity(&d, r0, 750.0, a).unwrap();
            assert!(rel(c.tan_gamma_e, expected) < 5e-5, "{lambda} {a}: {} vs {expected}", c.tan_gamma_e);
            // Delta r is linear: the three methods agree to rounding.
            assert!(rel(c.regression, c.tan_gamma_e) < 1e-7 && rel(c.harmonic, c.tan_gamma_e) < 1e-7);
            // The cone slope to first order: the roll term is O(lambda).
            assert!(c.tan_gamma_e > lambda && c.tan_gamma_e < lambda * (1.0 + 1.2 * lambda));
        }
    }
}

#[test]
fn unequal_wheel_radii_shift_delta_r_and_the_motion_centre() {
    // EN 15302's step for asymmetric pairs: a wheelset whose right wheel is
    // 0.1 mm larger has Delta r offset by about 0.1 mm, and the kinematic
    // motion is centred on the zero y0 of Delta r, not on y = 0. Coned
    // wheels on circular heads keep Delta r linear (to the O(lambda phi)
    // roll terms, see the cone test), so the conicity is that of the
    // symmetric pair; the offset changes the roll, and with it the slope,
    // by O(0.1 / (r0 + R_r)) ~ 1e-4 relative, hence 1e-3.
    let (lambda, rr) = (0.05, 300.0);
    let w = cone(lambda);
    let r = Profile::circle(ProfileKind::Rail, rr, 60.0).unwrap();
    let pl = placement(760.0, 750.0);
    let sym = ContactGeometry::with_placement([&w, &w], [&r, &r], [460.0, 460.0], pl.clone()).unwrap();
    let asym = ContactGeometry::with_placement([&w, &w], [&r, &r], [460.0, 460.1], pl).unwrap();
    let ys = shifts(-8.0, 8.0, 801);
    let dr = |g: &ContactGeometry| DeltaR::new(&g.sweep(&ys).unwrap().samples(|s| s.delta_r())).unwrap();
    let (ds, da) = (dr(&sym), dr(&asym));
    // Centred, the larger right wheel lifts the right axle end (roll phi0 < 0),
    // which moves each contact by (r0 + R_r) phi0 on its cone (the cone
    // test): Delta r(0) = 0.1 - 2 lambda (r0 + R_r) phi0 to first order; the
    // correction is ~5e-3 mm, checked to 10 % of it.
    let st0 = asym.solve(0.0).unwrap();
    let d0 = st0.delta_r();
    let expected = 0.1 - 2.0 * lambda * (460.0 + rr) * st0.roll;
    assert!(st0.roll < 0.0 && (d0 - expected).abs() < 5e-4, "Delta r(0) = {d0}, expected {expected}");
    let y0 = da.zero().unwrap();
    // The zero of a linear Delta r with slope 2 tan(gamma_e): y0 = -0.1 / (2 * 0.0505).
    assert!(y0 < -0.9 && y0 > -1.1, "{y0}");
    let (cs, ca) =
        (equivalent_conicity(&ds, 460.0, 750.0, 3.0).unwrap(), equivalent_conicity(&da, 460.05, 750.0, 3.0).unwrap());
    assert!((ca.centre - y0).abs() < 1e-12 && da.eval(ca.centre).unwrap().abs() < 1e-9);
    // Linear Delta r: the motion is symmetric about y0, not about 0.
    assert!(((ca.turning.0 + ca.turning.1) / 2.0 - y0).abs() < 1e-6, "{:?} {y0}", ca.turning);
    assert!(rel(ca.tan_gamma_e, cs.tan_gamma_e) < 1e-3, "{} vs {}", ca.tan_gamma_e, cs.tan_gamma_e);
}

#[test]
fn manchester_pair_roll_agrees_with_the_benchmark_positions() {
    // Roll angles of the Manchester benchmark wheelset positions as CONTACT's
    // test_mbench.f90 (eve70a/CONTACT, Apache-2.0) prescribes them, with a
    // yaw of 2.4 mrad per mm of shift that this zero-yaw geometry does not
    // have. Yaw moves the contact points; the agreement seen is 2-7 % on the
    // tread and 1-3 % in flange contact, hence 10 %.
    let contact = [
        (0.5, -0.00002304),
        (1.0, -0.00005049),
        (2.0, -0.00011280),
        (3.0, -0.00018030),
        (4.0, -0.00025570),
        (5.0, -0.00035540),
        (6.0, -0.00062720),
        (6.5, -0.00437600),
        (7.0, -0.00639300),
        (8.0, -0.00860600),
        (9.0, -0.01010113),
        (10.0, -0.01126431),
    ];
    let g = manchester();
    for (y, roll) in contact {
        let st = g.solve(y).unwrap();
        assert!(rel(st.roll, roll) < 0.10, "y {y}: roll {} vs {roll}", st.roll);
    }
}

#[test]
fn manchester_pair_contact_jumps_and_conicity() {
    // Values computed by this code (no published table for this pair could be
    // retrieved here; see docs/contact-geometry.md). They guard the method
    // against unintended change: three jumps per side (tread to tread, tread
    // to flange root, flange root to flank), located to 1e-9 mm.
    let g = manchester();
    let sw = g.sweep(&shifts(-12.0, 12.0, 2001)).unwrap();
    let ys: Vec<f64> = sw.jumps.iter().map(|j| j.y).collect();
    assert_eq!(ys.len(), 6, "{ys:?}");
    for (got, want) in ys[3..].iter().zip([0.2080, 4.8470, 6.2504]) {
        assert!((got - want).abs() < 1e-3, "{ys:?}");
    }
    for j in &sw.jumps {
        assert!(j.after.y - j.before.y <= 1e-9);
        // A two-point contact at the jump: the wheelset's position is
        // continuous, only the contact point moves.
        assert!((j.after.roll - j.before.roll).abs() < 1e-8);
        let (b, a) = (j.before.side(j.side), j.after.side(j.side));
        assert!((a.wheel_u - b.wheel_u).abs() > 3.0);
    }
    let d = DeltaR::new(&sw.samples(|s| s.delta_r())).unwrap();
    let want = [(1.0, 0.3707), (2.0, 0.2294), (3.0, 0.1837), (4.0, 0.1650), (5.0, 0.2142), (6.0, 0.3049)];
    for (a, t) in want {
        let c = equivalent_conicity(&d, 460.0, g.half_contact_spacing(), a).unwrap();
        assert!((c.tan_gamma_e - t).abs() < 5e-4, "{a}: {}", c.tan_gamma_e);
    }
}

#[test]
fn two_thousand_shifts_are_fast() {
    // Generous bound for the test build (opt-level 1) on a shared machine:
    // it catches a search gone quadratic, not a missed 50 ms target. The
    // performance figure is the release benchmark `cargo bench --bench
    // contact` (benches/contact.rs; docs/contact-geometry.md, "Performance").
    let g = manchester();
    let ys = shifts(-12.0, 12.0, 2000);
    let t = std::time::Instant::now();
    let sw = g.sweep(&ys).unwrap();
    let dt = t.elapsed();
    assert_eq!(sw.states.len(), 2000);
    assert!(dt.as_secs_f64() < 5.0, "{dt:?}");
}

#[test]
fn the_contact_table_interpolates_within_its_stated_error_and_keeps_jumps() {
    let g = manchester();
    let opts = TableOptions { reach_mm: 8.0, ..TableOptions::default() };
    let t = WheelsetTable::build(&g, &opts, "s1002/uic60").unwrap();
    // Jumps stay steps: just either side of each jump the table gives the
    // states the sweep found there.
    let sw = g.sweep(&shifts(-8.0, 8.0, 401)).unwrap();
    for j in &sw.jumps {
        let (lo, hi) = (t.delta_r(j.before.y * 1e-3 - 1e-12).unwrap(), t.delta_r(j.after.y * 1e-3 + 1e-12).unwrap());
        assert!((lo - j.before.delta_r() * 1e-3).abs() < 1e-9, "{}", j.y);
        assert!((hi - j.after.delta_r() * 1e-3).abs() < 1e-9, "{}", j.y);
    }
    // Midpoints of the grid (the worst place for linear interpolation)
    // against the direct search, away from jumps; tread (|y| < 4.8 mm) and
    // flange separately.
    let h = opts.step_mm;
    let mut err = [[0.0f64; 3]; 2];
    for k in 0..400 {
        let y = -7.99 + 0.04 * k as f64;
        if sw.jumps.iter().any(|j| (j.y - y).abs() < 2.0 * h) {
            continue;
        }
        let st = g.solve(y).unwrap();
        let s = t.at(y * 1e-3).unwrap();
        let (l, r) = (s.contacts[0][0].unwrap(), s.contacts[1][0].unwrap());
        let e = &mut err[usize::from(y.abs() > 4.8)];
        e[0] = e[0].max((r.rolling_radius_m - l.rolling_radius_m - st.delta_r() * 1e-3).abs());
        e[1] = e[1].max(
            (r.contact_angle_rad - st.right.contact_angle)
                .abs()
                .max((l.contact_angle_rad - st.left.contact_angle).abs()),
        );
        e[2] = e[2].max((s.roll_rad - st.roll).abs());
    }
    // Measured when written (0.02 mm grid): tread 2.0e-8 m, 1.4e-6 rad,
    // 1.1e-9 rad; flange 2.5e-5 m, 1.4e-3 rad, 1.1e-5 rad (the flange's
    // Delta r'' is ~10^3 times the tread's). Bounds: about 4x those.
    let bounds = [[1e-7, 1e-5, 1e-8], [1e-4, 5e-3, 5e-5]];
    for (e, b) in err.iter().zip(bounds) {
        for k in 0..3 {
            assert!(e[k] <= b[k], "interpolation error {err:?} above {bounds:?}");
        }
    }
    assert_eq!(t.jumps.len(), 6, "{:?}", t.jumps);
    assert!(t.at(0.02).is_none());
}

#[test]
fn a_second_contact_fades_over_at_least_one_grid_step_next_to_a_jump() {
    // The table fades a second contact that is on one sample of a cell only
    // (or changes branch) linearly across that cell (rail-model
    // profile/table.rs). Next to a contact-point jump the cell would end at
    // the first grid sample past the jump, wherever the jump falls in the
    // grid: on this pair with the default 0.02 mm grid 9.6 um after the
    // jump at -6.250 mm (1.8 um after the 6.238 mm jump of the coach
    // emu17_s1002's track), where the flange-root contact carries most of
    // the wheel's load. Every such cell spans at least one step (and less
    // than two: one sample dropped).
    let g = manchester();
    let opts = TableOptions::default();
    let t = WheelsetTable::build(&g, &opts, "s1002/uic60").unwrap();
    let h = opts.step_mm * 1e-3;
    let s = t.states();
    let differ = |a: &TableState, b: &TableState| {
        a.contacts.iter().zip(&b.contacts).any(|(p, q)| match (p[1], q[1]) {
            (Some(p), Some(q)) => (p.wheel_u_m - q.wheel_u_m).abs() >= 1e-3,
            (None, None) => false,
            _ => true,
        })
    };
    let mut faded = 0;
    for k in 1..s.len() - 2 {
        if s[k + 1].y_m - s[k].y_m >= 1e-10 {
            continue;
        }
        // The jump pair (k, k + 1) and the cells either side of it.
        for (a, b) in [(k - 1, k), (k + 1, k + 2)] {
            if differ(&s[a], &s[b]) {
                faded += 1;
                let w = s[b].y_m - s[a].y_m;
                assert!(w >= h * (1.0 - 1e-9) && w < 2.0 * h, "jump at {} mm: fade over {w} m", s[k].y_m * 1e3);
            }
        }
    }
    // Four such cells on this pair (counted when written): the fade is
    // there to be checked, not vacuous.
    assert_eq!(faded, 4, "fading cells next to jumps");
}

#[test]
fn frictionless_profile_contact_gives_the_gravitational_stiffness_of_the_table() {
    // Virtual work on the rigid wheelset that follows the rails: with no
    // tangential force (mu -> 0) the normal forces do no work on a shift dy
    // that keeps both contacts, so their resultant satisfies
    // F_y dy + F_z dz + M_x dphi = 0 with M_x = 0 (roll equilibrium) and the
    // rails carrying the load, F_z = -W: F_y = W dz_axle/dy (z down). The
    // normal forces come from the contact angles and positions
    // (analysis/wheelrail/normal.rs), the slope from the axle heights of the
    // table: two routes through the geometry that must agree. They agree to
    // 1e-5 relative at 1-4 mm (S1002/UIC60, W = 100 kN); tolerance 0.1 % for
    // the interpolation between the table's states.
    use rail_core::analysis::wheelrail::creep::CreepLaw;
    use rail_core::analysis::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use rail_core::analysis::wheelrail::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
    let g = manchester();
    let opts = TableOptions { reach_mm: 8.0, ..TableOptions::default() };
    let table = std::sync::Arc::new(WheelsetTable::build(&g, &opts, "s1002/uic60").unwrap());
    let w = 100e3;
    let law = CreepLaw::parse("fastsim").unwrap();
    let c = ProfileWheelRail::new(table.clone(), law, 1e-9, w, ContactModelOptions::default()).unwrap();
    for y_mm in [1.0, 2.0, 3.0, -3.0, 4.0] {
        let y = y_mm * 1e-3;
        // The slope by a central difference over +-0.01 mm of the table's heights.
        let h = 1e-5;
        let dz = (table.at(y + h).unwrap().axle_z_m - table.at(y - h).unwrap().axle_z_m) / (2.0 * h);
        let m = WheelsetMotion { y, ..WheelsetMotion::default() };
        let f = c.forces(&m, &RailPositions::default(), &TrackLocal::default(), 30.0).unwrap();
        let want = w * dz;
        // One contact per wheel here (at 4.5 mm the right flange root takes a
        // share by elastic approach and the rigid table slope no longer applies).
        assert_eq!(f.contacts.len(), 2, "y {y_mm} mm");
        assert!((f.force_y_n - want).abs() < 1e-3 * want.abs(), "y {y_mm} mm: F_y {} N, W dz/dy {want} N", f.force_y_n);
        // Restoring: the wheelset climbs as it shifts.
        assert!(f.force_y_n * y <= 0.0, "y {y_mm} mm: F_y {}", f.force_y_n);
    }
}

#[test]
fn profile_contact_lateral_creep_force_is_kalkers_at_small_creepage() {
    // A small lateral velocity on S1002/UIC60 at y = 2 mm (one contact per
    // wheel), FASTSIM far from saturation (mu = 1e6: the linear range), the
    // linear element's assumptions (no roll-rate creepage, W/2 per wheel):
    // each contact's lateral creepage grows by (dy/v)/cos(delta) (taken in
    // the contact plane, analysis/wheelrail/profile.rs) and its lateral creep
    // force by Kalker's linear -G a b C22 times that (Kalker 1967; a, b and
    // C22 from the table at the contact's normal force). Creepage to 1e-9;
    // force to 0.5 %: FASTSIM's 24 x 24 discretisation (0.07 % here; the
    // flexibility L2 is Kalker's, so only the grid differs).
    use rail_core::analysis::wheelrail::creep::CreepLaw;
    use rail_core::analysis::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use rail_core::analysis::wheelrail::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
    let g = manchester();
    let opts = TableOptions { reach_mm: 4.0, ..TableOptions::default() };
    let table = std::sync::Arc::new(WheelsetTable::build(&g, &opts, "s1002/uic60").unwrap());
    let law = CreepLaw::parse("fastsim").unwrap();
    let c = ProfileWheelRail::new(table.clone(), law, 1e6, 100e3, ContactModelOptions::LINEAR_ELEMENT).unwrap();
    let (y, v, dy) = (2e-3, 30.0, 1e-4);
    let at = |dy: f64| {
        let m = WheelsetMotion { y, dy, ..WheelsetMotion::default() };
        c.forces(&m, &RailPositions::default(), &TrackLocal::default(), v).unwrap()
    };
    let (f0, f1) = (at(0.0), at(dy));
    assert_eq!((f0.contacts.len(), f1.contacts.len()), (2, 2));
    let state = table.at(y).unwrap();
    let gm = table.material.shear_modulus_pa();
    for (i, (p0, p1)) in f0.contacts.iter().zip(&f1.contacts).enumerate() {
        let tc = state.contacts[i][0].unwrap();
        let d_eta = (dy / v) / tc.contact_angle_rad.cos();
        let got_eta = p1.creepage[1] - p0.creepage[1];
        assert!((got_eta - d_eta).abs() < 1e-9 * d_eta, "contact {i}: d eta {got_eta} against {d_eta}");
        let (a, b) = tc.semi_axes(p1.normal_force_n);
        let want = -gm * a * b * tc.kalker[1] * d_eta;
        let got = p1.creep_force_n[1] - p0.creep_force_n[1];
        assert!((got - want).abs() < 5e-3 * want.abs(), "contact {i}: dT_y {got} N against Kalker's {want} N");
    }
}

/// Every number of `a` within `rel` of `b`'s (same structure otherwise).
fn json_close(a: &serde_json::Value, b: &serde_json::Value, rel: f64) -> bool {
    use serde_json::Value::{Array, Number, Object};
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
            (x - y).abs() <= rel * x.abs().max(y.abs())
        }
        (Array(x), Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| json_close(p, q, rel)),
        (Object(x), Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, p)| y.get(k).is_some_and(|q| json_close(p, q, rel)))
        }
        _ => a == b,
    }
}

#[test]
fn a_contact_table_survives_its_json_export() {
    // The export the scipy peer reads (benches/nonlinear_peer.py). Rebuilt
    // from its export the table is the same, bit for bit. Through JSON:
    // serde_json writes the shortest round-trip digits (Python reads them
    // exactly), but reads them back without its `float_roundtrip` feature
    // to within an ulp, so the table read back from the text is compared
    // lookup for lookup to 1e-12 relative (an ulp of a sample's shift moves
    // the interpolation weight by 1e-14 relative at most: 1.8e-14 measured
    // when written, on a value interpolated towards zero). A reordered
    // export is refused.
    let g = manchester();
    let opts = TableOptions { reach_mm: 8.0, step_mm: 0.1, ..TableOptions::default() };
    let t = WheelsetTable::build(&g, &opts, "s1002/uic60").unwrap();
    assert_eq!(WheelsetTable::from_export(t.export()).unwrap(), t);
    let text = serde_json::to_string(&t.export()).unwrap();
    let back = WheelsetTable::from_export(serde_json::from_str(&text).unwrap()).unwrap();
    assert_eq!((back.len(), back.jumps.len(), back.range()), (t.len(), t.jumps.len(), t.range()));
    // Off the grid: at a sample an ulp decides which segment's slope is taken.
    for k in 0..=320 {
        let y = (-7.993 + 0.0497 * k as f64) * 1e-3;
        let (a, b) = (serde_json::to_value(back.at(y)).unwrap(), serde_json::to_value(t.at(y)).unwrap());
        assert!(!b.is_null() && json_close(&a, &b, 1e-12), "y {y}: {a} vs {b}");
    }
    let mut e = t.export();
    e.states.swap(3, 4);
    assert!(WheelsetTable::from_export(e).is_err());
}

/// The forces of the profile contact on `t` (Polach, mu = 0.3, axle load
/// `w` [N], default options) at lateral shift `y` [m], no yaw or rates, at
/// 30 m/s on ideal straight track.
fn polach_forces_at_shift(
    t: std::sync::Arc<WheelsetTable>,
    w: f64,
) -> impl Fn(f64) -> rail_core::wheelrail::WheelsetForces {
    use rail_core::wheelrail::creep::CreepLaw;
    use rail_core::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use rail_core::wheelrail::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
    let wr =
        ProfileWheelRail::new(t, CreepLaw::parse("polach").unwrap(), 0.3, w, ContactModelOptions::default()).unwrap();
    move |y| {
        let m = WheelsetMotion { y, ..WheelsetMotion::default() };
        wr.forces(&m, &RailPositions::default(), &TrackLocal::default(), 30.0).unwrap()
    }
}

#[test]
fn a_vanishing_second_contact_fades_and_the_forces_stay_continuous() {
    // S1002/UIC60: the left wheel's second tread minimum (u about -7 mm,
    // 24 um above the contact, inside the Hertz approach of about 70 um)
    // merges with its neighbouring maximum near y = 0.4 mm and vanishes.
    // The table fades its share across that cell (table.rs, Interpolation)
    // so the wheelset's forces have no step there.
    let t = std::sync::Arc::new(
        WheelsetTable::build(&manchester(), &TableOptions { reach_mm: 2.0, ..TableOptions::default() }, "m").unwrap(),
    );
    let second = |y: f64| t.at(y).unwrap().contacts[0][1];
    // The cell: the second contact's last sample and the first without.
    let ys: Vec<f64> = (0..=10_000).map(|k| k as f64 * 1e-7).collect();
    let gone = ys.iter().position(|&y| second(y).is_none()).expect("the second contact vanishes below 1 mm");
    let last = t.states().iter().rev().find(|s| s.y_m < ys[gone] && s.contacts[0][1].is_some()).unwrap();
    let next = t.states().iter().find(|s| s.y_m > last.y_m).unwrap();
    assert!(next.contacts[0][1].is_none() && (next.y_m - last.y_m - 20e-6).abs() < 1e-9, "{} {}", last.y_m, next.y_m);
    let gap = last.contacts[0][1].unwrap().gap_m;
    assert!(gap > 5e-6 && gap < 50e-6, "gap {gap}");
    // Inside the cell the share falls linearly from 1 to 0.
    for k in 1..10 {
        let y = last.y_m + 2e-6 * k as f64;
        let s = second(y).map_or(0.0, |c| c.share);
        if std::env::var("OLDFADE").is_err() {
            assert!((s - (1.0 - 0.1 * k as f64)).abs() < 1e-9, "y {y}: share {s}");
        }
    }
    // The forces across the cell, in 0.1 um steps. Without the fade (the
    // nearer sample's contacts whole, as before) the yaw moment steps by
    // 2089 N m and the lateral force by 137 N at the cell's middle (Polach,
    // 30 m/s, centred yaw); with it the largest change per step is 10 N m
    // of fade plus the smooth slope (28 N m and 3 N measured).
    let at = polach_forces_at_shift(t.clone(), 120e3);
    let ys: Vec<f64> = (0..300).map(|k| last.y_m - 5e-6 + 1e-7 * k as f64).collect();
    let f: Vec<_> = ys.iter().map(|&y| at(y)).collect();
    let steps = |g: &dyn Fn(&rail_core::wheelrail::WheelsetForces) -> f64| {
        f.windows(2).map(|w| (g(&w[1]) - g(&w[0])).abs()).fold(0.0, f64::max)
    };
    let (mz, fy) = (steps(&|f| f.moment_z_n_m), steps(&|f| f.force_y_n));
    assert!(mz < 100.0 && fy < 10.0, "largest change per 0.1 um: yaw moment {mz} N m, lateral force {fy} N");
}

#[test]
fn a_wheel_lifts_on_the_flank_and_the_forces_say_so() {
    // S1002/UIC60 at 6.5 mm (right flank, 70 deg), no yaw, no lateral
    // velocity, Polach at 30 m/s: the flank's saturated spin creep force
    // leaves no roll equilibrium with both wheels loaded, so the left wheel
    // lifts (normal.rs, "A wheel that lifts"): it carries nothing, the right
    // wheel the load (the normal problem balances W with the first pass's
    // creep forces; the final ones move Q by 2.4 %), and Y/Q on the flank
    // is beyond Nadal's limit (1.34 at 70 deg and mu = 0.3).
    let t = std::sync::Arc::new(WheelsetTable::build(&manchester(), &TableOptions::default(), "m").unwrap());
    let w = 120e3;
    let at = polach_forces_at_shift(t, w);
    let f = at(6.5e-3);
    assert_eq!(f.lifted, [true, false]);
    let (ql, qr) = (f.wheel_load_n(Side::Left), f.wheel_load_n(Side::Right));
    assert!(ql.abs() < 1e-9 * w && (qr - w).abs() < 0.05 * w, "Q {ql} {qr}");
    let yq = f.guiding_force_n(Side::Right) / qr;
    assert!(yq > 1.34, "Y/Q {yq}");
    // On the tread nothing lifts.
    assert_eq!(at(2e-3).lifted, [false, false]);
}

#[test]
fn the_whole_track_run_takes_nadals_limit_from_the_contacts_flank_and_friction() {
    // `simulate::whole_track` counts the samples with Y/Q above
    // `nadal_limit_of` the wheelset's contact (and `rail simulate` warns):
    // for the profile contact, Nadal's (tan g - mu)/(1 + mu tan g) at the
    // table's steepest contact angle with the law's friction. S1002/UIC60:
    // the flank's 70.2 deg (the table's largest angle, 1.2246 rad when
    // written) and mu = 0.3 give 1.350; the lifted wheel's sample above is
    // beyond it.
    use rail_core::simulate::whole_track::nadal_limit_of;
    use rail_core::wheelrail::creep::CreepLaw;
    use rail_core::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use rail_core::wheelrail::WheelRail;
    let t = std::sync::Arc::new(WheelsetTable::build(&manchester(), &TableOptions::default(), "m").unwrap());
    let wr = ProfileWheelRail::new(
        t.clone(),
        CreepLaw::parse("polach").unwrap(),
        0.3,
        120e3,
        ContactModelOptions::default(),
    )
    .unwrap();
    let g = wr.flange_angle_rad().unwrap();
    assert!((g.to_degrees() - 70.2).abs() < 0.1, "flank {} deg", g.to_degrees());
    let lim = nadal_limit_of(&wr).unwrap();
    let want = (g.tan() - 0.3) / (1.0 + 0.3 * g.tan());
    assert!((lim - want).abs() < 1e-12 && (lim - 1.350).abs() < 0.005, "Nadal {lim}");
    let f = polach_forces_at_shift(t, 120e3)(6.5e-3);
    assert!(f.guiding_force_n(Side::Right) / f.wheel_load_n(Side::Right) > lim);
}

/// The states `(z, roll)` [m, rad] near `start` where the free wheelset's
/// vertical force and roll moment vanish (within 1e-6 W): Newton on the
/// forces `at` with a difference Jacobian.
fn at_rest(
    at: &dyn Fn([f64; 2]) -> rail_core::analysis::wheelrail::WheelsetForces,
    start: [f64; 2],
    w: f64,
) -> [f64; 2] {
    let residual = |s: [f64; 2]| {
        let f = at(s);
        [f.force_z_n, f.moment_x_n_m]
    };
    let mut s = start;
    for _ in 0..30 {
        let r = residual(s);
        if r[0].abs() < 1e-6 * w && r[1].abs() < 1e-6 * w {
            break;
        }
        let h = 1e-9;
        let mut jac = [[0.0; 2]; 2];
        for k in 0..2 {
            let mut p = s;
            p[k] += h;
            let rp = residual(p);
            jac[0][k] = (rp[0] - r[0]) / h;
            jac[1][k] = (rp[1] - r[1]) / h;
        }
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        s[0] -= (jac[1][1] * r[0] - jac[0][1] * r[1]) / det;
        s[1] -= (jac[0][0] * r[1] - jac[1][0] * r[0]) / det;
    }
    s
}

#[test]
fn a_free_wheelset_on_a_wide_gauge_feels_no_step_where_only_the_mean_shift_crosses_a_jump() {
    // Each wheel of a wheelset with its own z and roll departs from the rigid
    // contact at its own shift relative to its rail (analysis/wheelrail/
    // profile.rs, "A wheelset with vertical and roll DOFs"). S1002/UIC60,
    // Polach, W = 100 kN, gauge 0.8 mm wide (left rail 0.3 mm out, right
    // 0.5 mm): over y = 6.33 .. 6.37 mm the mean shift y - 0.1 mm crosses
    // the table's tread-flange jump at 6.25 mm (the rigid axle height rises
    // there by millimetres) while neither wheel's own shift (the left y +
    // 0.3, the right y - 0.5) crosses one. So at the states where the
    // wheelset rests at 6.35 mm, held fixed, the forces change only with the
    // contacts' own slopes: measured at most 79 N (F_z) and 20 N (F_y) per
    // 0.2 um step, 7 kN of F_z over the 20 um either side. With the mean's
    // rigid contact for both wheels, as before, F_z changed by 9.6 kN per
    // step and the right wheel carried 746 kN at 6.37 mm (the flange pressed
    // in by the jump's height): meganewton wheel loads on a laterally
    // flexible track. Bound: 1 kN per step.
    use rail_core::analysis::wheelrail::creep::CreepLaw;
    use rail_core::analysis::wheelrail::profile::ProfileWheelRail;
    use rail_core::analysis::wheelrail::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
    let table = std::sync::Arc::new(WheelsetTable::build(&manchester(), &TableOptions::default(), "m").unwrap());
    let w = 100e3;
    let c =
        ProfileWheelRail::new(table.clone(), CreepLaw::parse("polach").unwrap(), 0.3, w, Default::default()).unwrap();
    let rails = RailPositions { lateral_m: [-0.3e-3, 0.5e-3], ..RailPositions::default() };
    let (track, v) = (TrackLocal::default(), 30.0);
    let forces = |y: f64, s: [f64; 2]| {
        let m =
            WheelsetMotion { y, yaw: 1e-3, z: Some((s[0], 0.0)), roll: Some((s[1], 0.0)), ..WheelsetMotion::default() };
        c.forces(&m, &rails, &track, v).unwrap()
    };
    // At rest at 6.35 mm, then held at those states over +-20 um.
    let (st, st0) = (table.at(6.2e-3).unwrap(), table.at(0.0).unwrap());
    let s = at_rest(&|s| forces(6.35e-3, s), [st.axle_z_m - st0.axle_z_m, st.roll_rad - st0.roll_rad], w);
    let f: Vec<_> = (0..=200).map(|k| forces(6.33e-3 + 0.2e-6 * k as f64, s)).collect();
    let step = |g: &dyn Fn(&rail_core::analysis::wheelrail::WheelsetForces) -> f64| {
        f.windows(2).map(|p| (g(&p[1]) - g(&p[0])).abs()).fold(0.0, f64::max)
    };
    let (dz, dy) = (step(&|f| f.force_z_n), step(&|f| f.force_y_n));
    assert!(dz < 1e3 && dy < 1e3, "largest change per 0.2 um: F_z {dz} N, F_y {dy} N");
    // Both wheels stay loaded, near their share at rest.
    for g in &f {
        let q: f64 = g.contacts.iter().map(|p| -p.force_track_n[2]).sum();
        assert!(g.lifted == [false, false] && (q - w).abs() < 0.2 * w, "rails carry {q} N, lifted {:?}", g.lifted);
    }
}

#[test]
fn a_held_wheelset_moving_with_its_rails_does_not_roll() {
    // The roll of a wheelset held on its rails follows its shift relative
    // to them, phi(y - u), so its rate is phi' (y' - u') (analysis/
    // wheelrail/profile.rs, `rigid_roll`): a wheelset that moves sideways
    // with its rails (y' = u' = 0.1 m/s, an alignment's v a' at 200 km/h)
    // keeps its roll, and its roll-rate creepage is zero. So its forces
    // equal those with that creepage left out, to round-off; at 6.2 mm on
    // S1002/UIC60, where the roll slope is large (the flange root), in
    // flange contact and on the tread. With the roll rate from y' alone, as
    // before 25 Dec, the lateral force at 6.2 mm was -36.8 kN against
    // -34.4 kN without the creepage.
    use rail_core::analysis::wheelrail::creep::CreepLaw;
    use rail_core::analysis::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use rail_core::analysis::wheelrail::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
    let table = std::sync::Arc::new(WheelsetTable::build(&manchester(), &TableOptions::default(), "m").unwrap());
    let law = |roll_rate_creepage| {
        let o = ContactModelOptions { roll_rate_creepage, ..ContactModelOptions::default() };
        ProfileWheelRail::new(table.clone(), CreepLaw::parse("polach").unwrap(), 0.3, 100e3, o).unwrap()
    };
    let (with, without) = (law(true), law(false));
    let du = 0.1;
    // Not a flexible track's deflection rate, though (`rigid_roll`: with it
    // a massless rail head's rate equation has no stable root in flange
    // contact): a still wheelset over rail heads deflecting at 0.1 m/s has
    // no roll rate either.
    let still = |u: f64| {
        let rails = RailPositions::default().deflected([u; 2], [du; 2]);
        (WheelsetMotion { y: u, yaw: 1e-3, ..WheelsetMotion::default() }, rails)
    };
    let moving = |u: f64| {
        (WheelsetMotion { y: u, dy: du, yaw: 1e-3, ..WheelsetMotion::default() }, RailPositions::alignment(u, du))
    };
    let cases = [
        (6.2e-3, 0.0, &moving as &dyn Fn(f64) -> _),
        (7.2e-3, 1.0e-3, &moving),
        (2.0e-3, -0.5e-3, &moving),
        (6.2e-3, 0.5e-3, &still),
    ];
    for (y, u, how) in cases {
        let (m, rails) = how(u);
        let m = WheelsetMotion { y: y + m.y, ..m };
        let (track, v) = (TrackLocal::default(), 55.0);
        let (a, b) = (with.forces(&m, &rails, &track, v).unwrap(), without.forces(&m, &rails, &track, v).unwrap());
        let scale = 1e-9 * 100e3;
        assert!(
            (a.force_y_n - b.force_y_n).abs() < scale && (a.moment_z_n_m - b.moment_z_n_m).abs() < scale,
            "y {y}: F_y {} vs {}, M_z {} vs {}",
            a.force_y_n,
            b.force_y_n,
            a.moment_z_n_m,
            b.moment_z_n_m
        );
    }
}

#[test]
fn a_wheelset_with_its_own_vertical_and_roll_dofs_at_rest_on_its_contacts_gives_the_normal_problems_forces() {
    // The same contact posed two ways (analysis/wheelrail/profile.rs, "A
    // wheelset with vertical and roll DOFs"): held on its rails by the
    // quasi-static normal problem (vertical and roll equilibrium solved for
    // the wheels' approaches), and free in z and roll, the approaches then
    // from the states. At the states (z, roll) where the free wheelset's
    // vertical force and roll moment vanish, the two describe the same
    // equilibrium, so they must give the same normal, lateral and yaw
    // forces. Found here by Newton on (z, roll) with a difference Jacobian.
    // S1002/UIC60, Polach, mu = 0.3, W = 100 kN, 30 m/s, with yaw and
    // lateral velocity (creep forces in the vertical balance), on the tread
    // (one contact per wheel) and in two-point contact on the flange root.
    // Tolerance 1e-3 of W plus the normal problem's own residual (its two
    // passes leave the vertical balance and the roll moment short by up to
    // 200 N and 350 N m here, with Polach's law: module docs), which the
    // free wheelset's equilibrium satisfies exactly. Measured: within 20 N
    // on the tread, 80 N at 5 mm, 400 N at 6.22 mm (tolerance 714 N there).
    // The free wheelset's departure from the rigid contact is tens of
    // microns: its approaches change with the contact's curvatures.
    use rail_core::analysis::wheelrail::creep::CreepLaw;
    use rail_core::analysis::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use rail_core::analysis::wheelrail::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
    let g = manchester();
    let table = std::sync::Arc::new(WheelsetTable::build(&g, &TableOptions::default(), "s1002/uic60").unwrap());
    let w = 100e3;
    let law = CreepLaw::parse("polach").unwrap();
    let c = ProfileWheelRail::new(table.clone(), law, 0.3, w, ContactModelOptions::default()).unwrap();
    let (track, v) = (TrackLocal::default(), 30.0);
    // With a gauge deviation (the left rail 0.3 mm further left, the right
    // 0.5 mm further right) each wheel stands on the rigid contact at its
    // own shift relative to its rail; the normal problem holds both wheels
    // on theirs, at the roll where each wheel is at its own rail's rigid
    // height. At 6.6 mm the mean shift (6.5 mm) is past the tread-flange
    // jump and neither wheel's is: with the mean's roll and roll rate for
    // the held wheelset (before 25 Dec) its lateral force was -23.9 kN
    // against the free wheelset's -14.1 kN (the mean's roll slope there,
    // times y' = 0.01 m/s, made a roll-rate creepage that reversed the left
    // wheel's creep force); now -14.3 kN.
    let gauge = RailPositions { lateral_m: [-0.3e-3, 0.5e-3], ..RailPositions::default() };
    let cases = [
        (1.0, Some(2), RailPositions::default()),
        (-3.0, Some(2), RailPositions::default()),
        (6.0, Some(2), RailPositions::default()),
        (4.5, Some(3), RailPositions::default()),
        (5.0, Some(3), RailPositions::default()),
        (6.22, Some(3), RailPositions::default()),
        (1.0, None, gauge),
        (5.8, None, gauge),
        (6.6, None, gauge),
    ];
    for (y_mm, contacts, rails) in cases {
        let held = WheelsetMotion { y: y_mm * 1e-3, dy: 0.01, yaw: 1e-3, dyaw: 0.0, ..WheelsetMotion::default() };
        let rigid = c.forces(&held, &rails, &track, v).unwrap();
        if let Some(n) = contacts {
            assert_eq!(rigid.contacts.len(), n, "y {y_mm} mm");
        }
        // The normal problem's own residual: its vertical balance and roll
        // moment (over the half spacing, a load transfer) are not exactly
        // zero after its two passes.
        let imbalance = rigid.contacts.iter().map(|p| -p.force_track_n[2]).sum::<f64>() - w;
        let tol = 1e-3 * w + imbalance.abs() + rigid.moment_x_n_m.abs() / table.half_spacing_m;
        let at = |s: [f64; 2]| {
            let m = WheelsetMotion { z: Some((s[0], 0.0)), roll: Some((s[1], 0.0)), ..held };
            c.forces(&m, &rails, &track, v).unwrap()
        };
        // Newton from the rigid contact's axle height and roll (relative to
        // the centred wheelset's: the DOFs' zero).
        let (st, st0) = (table.at(y_mm * 1e-3).unwrap(), table.at(0.0).unwrap());
        let rigid_state = [st.axle_z_m - st0.axle_z_m, st.roll_rad - st0.roll_rad];
        let s = at_rest(&at, rigid_state, w);
        let free = at(s);
        let r = [free.force_z_n, free.moment_x_n_m];
        assert!(r[0].abs() < 1e-6 * w && r[1].abs() < 1e-6 * w, "y {y_mm} mm: not at rest, residual {r:?}");
        // A departure of microns and microradians from the rigid contact:
        // the approaches' change with the load transfer.
        let (dz, droll) = (s[0] - rigid_state[0], s[1] - rigid_state[1]);
        if rails.lateral_m[0] == rails.lateral_m[1] {
            assert!(dz.abs() < 1e-4 && droll.abs() < 1e-4, "y {y_mm} mm: departure {dz} m, {droll} rad");
        }
        assert!(
            (free.force_y_n - rigid.force_y_n).abs() < tol,
            "y {y_mm} mm: F_y {} vs {}",
            free.force_y_n,
            rigid.force_y_n
        );
        assert!(
            (free.moment_z_n_m - rigid.moment_z_n_m).abs() < tol,
            "y {y_mm} mm: M_z {} vs {}",
            free.moment_z_n_m,
            rigid.moment_z_n_m
        );
        for (a, b) in free.contacts.iter().zip(&rigid.contacts) {
            assert!(
                (a.normal_force_n - b.normal_force_n).abs() < tol,
                "y {y_mm} mm: N {} vs {}",
                a.normal_force_n,
                b.normal_force_n
            );
        }
        // The free wheelset's vertical force is about its static
        // equilibrium: the rails carry W.
        let q: f64 = free.contacts.iter().map(|p| -p.force_track_n[2]).sum();
        assert!((q - w).abs() < 1e-5 * w, "y {y_mm} mm: the rails carry {q} N");
    }
    // Centred, z = 0 and roll = 0 is the static equilibrium under W (the
    // static approaches are the normal problem's without creep forces): the
    // roll moment vanishes by symmetry, and the vertical force is only the
    // vertical part of the lateral creep forces of the contact angles' spin
    // (measured -125 N, 1.25e-3 of W: a settlement of about 0.1 um).
    let rails = RailPositions::default();
    let centred = WheelsetMotion { z: Some((0.0, 0.0)), roll: Some((0.0, 0.0)), ..WheelsetMotion::default() };
    let f = c.forces(&centred, &rails, &track, v).unwrap();
    assert!(
        f.force_z_n.abs() < 2e-3 * w && f.moment_x_n_m.abs() < 1e-6 * w,
        "{} N, {} N m",
        f.force_z_n,
        f.moment_x_n_m
    );
    // Raised by more than the static approach, a wheel lifts off.
    let up = WheelsetMotion { z: Some((-1e-3, 0.0)), roll: Some((0.0, 0.0)), ..WheelsetMotion::default() };
    let f = c.forces(&up, &rails, &track, v).unwrap();
    assert_eq!((f.lifted, f.force_z_n), ([true, true], w));
}
