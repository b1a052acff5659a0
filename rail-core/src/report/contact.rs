//! The views of `rail contact` that are text: the terminal summary, the
//! CSV rows and the model-parameter lines, rendered from the report inside
//! [`crate::jobs::contact::Contact`] (lengths mm, as the profile files;
//! the JSON and arrays are the result itself, the plots
//! [`super::figures::contact`]).

use crate::inputs::profile::geometry::RollMode;
use crate::inputs::profile::read::ProfileOptions;
use crate::inputs::profile::report::{AmplitudeConicity, ContactReport};
use crate::inputs::profile::Profile;
use std::fmt::Write;
use std::path::PathBuf;

impl ContactReport {
    /// The nominal radii, `460` or `459 (left) / 460 (right)` mm.
    fn radii_text(&self) -> String {
        let r = self.geometry.nominal_radius();
        // `fmt`: the radius is stored in m and shown in mm, 476.00000000000006 otherwise.
        if r[0] == r[1] {
            fmt(r[0])
        } else {
            format!("{} (left) / {} (right)", fmt(r[0]), fmt(r[1]))
        }
    }

    fn setup_line(&self) -> String {
        let t = &self.request.track;
        let w = &self.request.wheelset;
        format!(
            "{} on {}: gauge {} mm at {} mm below the top of rail, rail inclination {}, flange-back distance {} mm, \
             r0 {} mm, roll {}",
            Self::pair_name(&self.wheels),
            Self::pair_name(&self.rails),
            fmt(t.gauge),
            fmt(t.gauge_height),
            slope_text(t.inclination.tan()),
            fmt(w.back_to_back),
            self.radii_text(),
            match self.request.roll {
                RollMode::Equilibrium => "solved (both wheels touch)",
                RollMode::Zero => "held at zero (EN 15302 Annex E convention)",
            }
        )
    }

    fn profile_lines(&self, o: &mut String) {
        let sides = [("left", &self.wheels[0], &self.rails[0]), ("right", &self.wheels[1], &self.rails[1])];
        let same = |a: &Profile, b: &Profile| a.source == b.source && a.name == b.name;
        if same(&self.wheels[0], &self.wheels[1]) {
            let _ = writeln!(o, "  wheel: {}", self.wheels[0].source);
        } else {
            for (n, w, _) in sides {
                let _ = writeln!(o, "  {n} wheel: {}", w.source);
            }
        }
        if same(&self.rails[0], &self.rails[1]) {
            let _ = writeln!(o, "  rail:  {}", self.rails[0].source);
        } else {
            for (n, _, r) in sides {
                let _ = writeln!(o, "  {n} rail: {}", r.source);
            }
        }
        let mut notes: Vec<&String> = Vec::new();
        for n in self.wheels.iter().chain(&self.rails).flat_map(|p| &p.notes).chain(&self.geometry.notes) {
            if !notes.contains(&n) {
                notes.push(n);
            }
        }
        for n in notes {
            let _ = writeln!(o, "  note: {n}");
        }
    }

    /// The summary for the terminal.
    pub fn text(&self, plots: &[PathBuf]) -> String {
        let mut o = String::new();
        let pl = self.geometry.placement();
        let _ = writeln!(o, "{}", self.setup_line());
        self.profile_lines(&mut o);
        if let Some(g) = pl.gauge_point_u {
            let _ = writeln!(
                o,
                "  placement: rail gauge point u = {:.3} mm -> rail origin at {:.3} mm, wheel origin at {:.3} mm from the centre",
                g[1], pl.rail_origin[1], pl.wheel_origin[1]
            );
        }
        let c0 = self.geometry.solve(0.0).ok();
        if let Some(c) = &c0 {
            let _ = writeln!(
                o,
                "  centred: contact on the wheel at u = {:.3} mm, on the rail at v = {:.3} mm, contact angle {:.5} rad",
                c.right.wheel_u, c.right.rail_v, c.right.contact_angle
            );
        }
        if self.sweep.jumps.is_empty() {
            let _ = writeln!(o, "  no contact-point jumps in +-{} mm", self.request.shift);
        }
        for j in &self.sweep.jumps {
            let (b, a) = (j.before.side(j.side), j.after.side(j.side));
            let _ = writeln!(
                o,
                "  jump of the {} contact at y = {:+.6} mm: wheel u {:.3} -> {:.3} mm, rail v {:.3} -> {:.3} mm, \
                 Delta r {:.4} -> {:.4} mm, contact angle {:.4} -> {:.4} rad",
                j.side.name(),
                j.y,
                b.wheel_u,
                a.wheel_u,
                b.rail_v,
                a.rail_v,
                j.before.delta_r(),
                j.after.delta_r(),
                b.contact_angle,
                a.contact_angle
            );
        }
        let _ =
            writeln!(o, "  equivalent conicity (EN 15302 integration / linear regression / harmonic linearisation):");
        let _ = writeln!(
            o,
            "  {:>8}  {:>10}  {:>10}  {:>10}  {:>12}",
            "A [mm]", "EN 15302", "regression", "harmonic", "L [m]"
        );
        for (a, c) in &self.conicity {
            match c {
                AmplitudeConicity::Computed(c) => {
                    let _ = writeln!(
                        o,
                        "  {:>8.2}  {:>10.4}  {:>10.4}  {:>10.4}  {:>12.2}",
                        a,
                        c.tan_gamma_e,
                        c.regression,
                        c.harmonic,
                        c.wavelength / 1000.0
                    );
                }
                AmplitudeConicity::NoOscillation { smallest_mm, .. } => {
                    let _ = writeln!(
                        o,
                        "  {a:>8.2}  no kinematic oscillation of this amplitude (the smallest is {smallest_mm:.3} mm; \
                         EN 15302 Annex E reports 0)"
                    );
                }
                AmplitudeConicity::Failed(e) => {
                    let _ = writeln!(o, "  {a:>8.2}  {e}");
                }
            }
        }
        match &self.parameters {
            Ok(p) => {
                let _ = writeln!(
                    o,
                    "  at {} mm: lambda_e {:.4}, sigma {:.4}, epsilon {:.4}, delta_0 {:.5} rad, k_grav/W {:.4} 1/m",
                    p.amplitude, p.conicity.tan_gamma_e, p.sigma, p.epsilon, p.delta_0, p.k_grav_per_load
                );
            }
            Err(e) => {
                let _ = writeln!(o, "  no model parameters: {e}");
            }
        }
        for f in plots {
            let _ = writeln!(o, "  wrote {}", f.display());
        }
        o
    }

    /// One row per shift (the jumps' two sides included), lengths mm, angles rad.
    pub fn csv(&self) -> String {
        let mut o = String::from(
            "y_mm,delta_r_mm,roll_rad,axle_z_mm,\
             wheel_u_left_mm,rail_v_left_mm,r_left_mm,contact_angle_left_rad,clearance_left_mm,\
             wheel_u_right_mm,rail_v_right_mm,r_right_mm,contact_angle_right_rad,clearance_right_mm\n",
        );
        // The CSV tables' shortest round-trip formatter (std's Display was a
        // tenth of the command); a missing clearance is an empty cell.
        let mut num = crate::report::csv::Num::default();
        for s in self.sweep.ordered_states() {
            let first = [s.y, s.delta_r(), s.roll, s.axle_z];
            let sides = [&s.left, &s.right]
                .map(|c| [c.wheel_u, c.rail_v, c.rolling_radius, c.contact_angle, c.clearance.unwrap_or(f64::NAN)]);
            for (i, x) in first.into_iter().chain(sides.into_iter().flatten()).enumerate() {
                if i > 0 {
                    o.push(',');
                }
                o.push_str(num.text(x));
            }
            o.push('\n');
        }
        o
    }

    /// Parameter lines for a model file (SI units), each with its source.
    pub fn toml(&self) -> String {
        let t = &self.request.track;
        let side = |i: usize| {
            let (w, r) = (&self.request.side_wheel[i], &self.request.side_rail[i]);
            let mut x = String::new();
            if let Some(w) = w {
                let _ = write!(x, " {} wheel {w}", ["left", "right"][i]);
            }
            if let Some(r) = r {
                let _ = write!(x, " {} rail {r}", ["left", "right"][i]);
            }
            x
        };
        let geo = format!(
            "rail contact {} {}{}{} (gauge {} mm at {} mm, rail inclination {}, flange-back distance {} mm, r0 {} mm, \
             roll {})",
            self.request.wheel,
            self.request.rail,
            side(0),
            side(1),
            fmt(t.gauge),
            fmt(t.gauge_height),
            slope_text(t.inclination.tan()),
            fmt(self.request.wheelset.back_to_back),
            self.radii_text(),
            self.request.roll.name()
        );
        let mut o = format!("# {}\n", self.setup_line());
        let p = match &self.parameters {
            Ok(p) => p,
            Err(e) => {
                let _ = writeln!(o, "# no parameters: {e} ({geo})");
                return o;
            }
        };
        let src = format!("{geo}, harmonic linearisation at {} mm amplitude", p.amplitude);
        let line = |name: &str, v: f64, unit: &str, desc: &str, s: &str| {
            format!(
                "{name} = {{ value = {}, unit = \"{unit}\", description = \"{desc}\", source = \"{}\" }}\n",
                fmt(v),
                s.replace('"', "'")
            )
        };
        o += &line(
            "lambda_e",
            p.conicity.tan_gamma_e,
            "-",
            &format!("equivalent conicity at {} mm amplitude", p.amplitude),
            &format!(
                "EN 15302 kinematic integration of Delta r(y) at {} mm amplitude, {geo}; linear regression {:.4}, harmonic {:.4}",
                p.amplitude,
                p.conicity.regression, p.conicity.harmonic
            ),
        );
        o += &line("sigma", p.sigma, "-", "wheelset roll coefficient, phi = -sigma y / l_0", &src);
        o += &line("epsilon", p.epsilon, "-", "contact-angle parameter, delta_R - delta_L = 2 epsilon y / l_0", &src);
        o += &line("delta_0", p.delta_0, "rad", "contact angle of the centred wheelset", &geo);
        o += &line(
            "k_grav_per_load",
            p.k_grav_per_load,
            "1/m",
            "gravitational stiffness per axle load, F_y / W = k y (virtual work on the axle rise)",
            &src,
        );
        o += &line("l_0", p.l0 / 1000.0, "m", "half distance between the nominal rolling circles", &geo);
        o += &line("r0", p.r0 / 1000.0, "m", "nominal rolling radius", &geo);
        let r = self.geometry.nominal_radius();
        let standard_wheelset = (self.request.wheelset.back_to_back
            - (t.gauge - rail_model::profile::model_function::GAUGE_MINUS_BACK_TO_BACK_MM))
            .abs()
            < 1e-9
            && (r[0] - 460.0).abs() < 1e-9
            && (r[1] - 460.0).abs() < 1e-9
            && (t.gauge_height - 14.0).abs() < 1e-9
            && self.request.side_wheel == [None, None]
            && self.request.side_rail == [None, None]
            && self.request.roll == RollMode::Equilibrium;
        if standard_wheelset && self.request.profile == ProfileOptions::default() {
            let _ = writeln!(
                o,
                "# or, computed when the model loads: lambda_e = {{ value = \"conicity('{}', '{}', {}, {}, {})\", unit = \"-\" }}",
                self.request.wheel,
                self.request.rail,
                fmt(t.gauge / 1000.0),
                ratio_text(t.inclination.tan()),
                fmt(p.amplitude / 1000.0)
            );
        }
        o
    }

    /// `s1002/uic60, 1435 mm, 1:40`: short enough for a plot title.
    pub fn short_label(&self) -> String {
        let t = &self.request.track;
        format!(
            "{}/{}, {} mm, {}",
            Self::pair_name(&self.wheels),
            Self::pair_name(&self.rails),
            t.gauge,
            slope_text(t.inclination.tan())
        )
    }
}

fn slope_text(x: f64) -> String {
    if x > 0.0 {
        format!("1:{}", (1000.0 / x).round() / 1000.0)
    } else {
        "none".into()
    }
}

/// `1/40` when the slope is one over a whole number, else the number.
fn ratio_text(x: f64) -> String {
    let n = 1.0 / x;
    if x > 0.0 && (n - n.round()).abs() < 1e-9 {
        format!("1/{}", n.round())
    } else {
        fmt(x)
    }
}

fn fmt(x: f64) -> String {
    let s = format!("{x:.6e}");
    let v: f64 = s.parse().unwrap_or(x);
    format!("{v}")
}
