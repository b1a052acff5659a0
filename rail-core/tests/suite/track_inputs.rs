//! The per-rail track inputs (issue 24): alignment, gauge, vertical profile
//! and cross-level as independent processes, each driving its own input
//! columns with the lags of the geometry.

use rail_core::assemble::Assembler;
use rail_core::model::{Model, TrackChannel};
use rail_core::response::{self, Excitation, Formula, GridSpec, InputGeometry, Method, ModelSetup, Output, Spacing};
use rail_core::track::TrackSpectrum;

/// A restrained wheelset (emu17's primary springs to ground) whose contact
/// is written rail by rail: each wheel's rolling radius and contact angle
/// follow its own rail, `rel_R = y - u - u_g/2`, `rel_L = y - u + u_g/2`,
/// with its own conicity `lam_R`, `lam_L`. Values for the test only, of
/// the coach's magnitude (models/emu17.toml).
fn per_rail_wheelset(lam_r: f64) -> (Assembler, Vec<f64>) {
    let text = format!(
        r#"
[model]
name = "per-rail wheelset"
[parameters]
m = {{ value = 1600, source = "test" }}
J = {{ value = 1000, source = "test" }}
lam_L = {{ value = 0.05, source = "test" }}
lam_R = {{ value = {lam_r}, source = "test" }}
l0 = {{ value = 0.874, source = "test" }}
r0 = {{ value = 0.476, source = "test" }}
W = {{ value = 1.27e5, source = "test" }}
f11 = {{ value = 8.0e6, source = "test" }}
f22 = {{ value = 7.0e6, source = "test" }}
ky = {{ value = 1.8e6, source = "test" }}
kpsi = {{ value = 4.0e6, source = "test" }}
[[body]]
name = "w"
mass = "m"
inertia = {{ yaw = "J" }}
dofs = ["y", "yaw"]
[[spring]]
bodies = ["w", "ground"]
direction = "y"
at = {{ x = 0 }}
k = "ky"
[[spring]]
bodies = ["w", "ground"]
direction = "yaw"
k = "kpsi"
[[contact]]
bodies = ["w"]
[contact.forces]
y = "-2*f22*(dy/v - psi) - W*(lam_R*(y - u - u_g/2) + lam_L*(y - u + u_g/2))/(2*l0)"
yaw = "-2*f11*l0*(l0*dpsi/v + (lam_R*(y - u - u_g/2) + lam_L*(y - u + u_g/2))/(2*r0))"
"#
    );
    let model = Model::from_str(&text, "per_rail.toml").unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).unwrap_or_else(|e| panic!("{e}"));
    let p = asm.parameters(&[]).unwrap_or_else(|e| panic!("{e}"));
    (asm, p)
}

fn run(asm: &Assembler, p: &[f64], excitation: &Excitation, out: &str) -> response::SpeedResponse {
    let geometry = InputGeometry::from_model(&asm.model, p).expect("geometry");
    let output = Output::parse(&asm.model, p, out).expect("output");
    let setup = ModelSetup {
        asm,
        params: p,
        geometry: &geometry,
        output: &output,
        excitation,
        grid: GridSpec { start_hz: 0.5, stop_hz: 20.0, points: 400, spacing: Spacing::Log, refine: 1.0 },
        formula: Formula::Exact,
        method: Method::Modal,
    };
    response::analyze_model(&setup, 20.0).unwrap_or_else(|e| panic!("{e}"))
}

/// A symmetric gauge irregularity excites no lateral motion of a symmetric
/// linear wheelset: the gauge terms of the two rails cancel (lam_L =
/// lam_R), so the gauge column of B is zero and the response to the gauge
/// process is exactly zero; with lam_R != lam_L (an asymmetric wheelset)
/// it is not, so the check can fail.
#[test]
fn symmetric_gauge_excites_no_lateral_motion() {
    let gauge = Excitation::new().with(TrackChannel::Gauge, TrackSpectrum::by_name("fra5-gauge").expect("s"));
    let (asm, p) = per_rail_wheelset(0.05);
    let names: Vec<&str> = asm.model.inputs.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["w.u", "w.u_g"]);
    let mats = asm.evaluate(&p, Some(20.0)).expect("matrices");
    assert_eq!((mats.b[(0, 1)], mats.b[(1, 1)]), (0.0, 0.0), "gauge column of a symmetric wheelset");
    for out in ["w.y", "w.yaw"] {
        let r = run(&asm, &p, &gauge, out);
        assert_eq!(r.rms.displacement, 0.0, "{out}");
        assert!(r.psd.displacement.iter().all(|x| *x == 0.0));
    }
    let (asm, p) = per_rail_wheelset(0.07);
    let r = run(&asm, &p, &gauge, "w.y");
    assert!(r.rms.displacement > 1e-5, "asymmetric wheelset: {}", r.rms.displacement);
}

/// Alignment and gauge are independent processes: the displacement PSD of
/// both is the sum of each alone, frequency by frequency (to round-off of
/// one addition, 1e-15), and the RMS^2 adds up to the quadrature of the
/// log-log rule (which is not linear in its integrand: 1e-3).
#[test]
fn alignment_and_gauge_responses_add() {
    let (asm, p) = per_rail_wheelset(0.07);
    let a = TrackSpectrum::by_name("fra5-alignment").expect("s");
    let g = TrackSpectrum::by_name("fra5-gauge").expect("s");
    let both = Excitation::alignment(a.clone()).with(TrackChannel::Gauge, g.clone());
    let ra = run(&asm, &p, &Excitation::alignment(a), "w.y");
    let rg = run(&asm, &p, &Excitation::new().with(TrackChannel::Gauge, g), "w.y");
    let rb = run(&asm, &p, &both, "w.y");
    assert_eq!(rb.psd.f_hz, ra.psd.f_hz);
    for ((b, a), g) in rb.psd.displacement.iter().zip(&ra.psd.displacement).zip(&rg.psd.displacement) {
        assert!((b - (a + g)).abs() <= 1e-15 * b, "{b} vs {a} + {g}");
    }
    let sum = ra.rms.displacement.powi(2) + rg.rms.displacement.powi(2);
    assert!((rb.rms.displacement.powi(2) / sum - 1.0).abs() < 1e-3);
    assert_eq!(rb.psd.processes.len(), 2);
    assert!(rg.rms.displacement > 0.05 * ra.rms.displacement, "the gauge matters here");
}

fn emu17_lv() -> (Assembler, Vec<f64>) {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_lv.toml");
    let model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).unwrap_or_else(|e| panic!("{e}"));
    let p = asm.parameters(&[]).unwrap_or_else(|e| panic!("{e}"));
    (asm, p)
}

/// The lateral and vertical coach: each wheelset sees alignment, vertical
/// profile and cross-level; the vertical profile drives the car body down
/// with the track at low frequency (the receptance sum over the four
/// wheelsets tends to 1: the whole vehicle follows a uniform settlement),
/// and the symmetric vehicle keeps lateral and vertical apart (alignment
/// gives no bounce, the vertical profile no lateral motion, to round-off:
/// 1e-9 of the response in its own direction).
#[test]
fn lateral_and_vertical_coach_inputs() {
    let (asm, p) = emu17_lv();
    let names: Vec<&str> = asm.model.inputs.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names.len(), 12);
    assert_eq!(&names[..3], ["w1.u", "w1.u_z", "w1.u_c"]);
    let v = 80.0 / 3.6;
    let sys = asm.system_at(&p, v).expect("system");
    let cz = Output::parse(&asm.model, &p, "c.z").expect("out").dense(asm.model.ndof());
    let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
    let vertical = geo.of_channel(TrackChannel::VerticalProfile);
    assert_eq!(vertical.len(), 4);
    let alpha = sys.receptances_dense(&cz, 1e-3).expect("receptance");
    let sum: num_complex::Complex64 = vertical.iter().map(|&i| alpha[i]).sum();
    assert!((sum.re - 1.0).abs() < 1e-4 && sum.im.abs() < 1e-3, "static settlement: {sum}");
    let lateral = Excitation::alignment(TrackSpectrum::by_name("fra5-alignment").expect("s"));
    let profile =
        Excitation::new().with(TrackChannel::VerticalProfile, TrackSpectrum::by_name("fra5-vertical").expect("s"));
    let (ly, lz) = (run(&asm, &p, &lateral, "c.y"), run(&asm, &p, &lateral, "c.z"));
    let (vy, vz) = (run(&asm, &p, &profile, "c.y"), run(&asm, &p, &profile, "c.z"));
    assert!(lz.rms.acceleration < 1e-9 * ly.rms.acceleration, "{} vs {}", lz.rms.acceleration, ly.rms.acceleration);
    assert!(vy.rms.acceleration < 1e-9 * vz.rms.acceleration, "{} vs {}", vy.rms.acceleration, vz.rms.acceleration);
    assert!(vz.rms.acceleration > 1e-3);
}

mod whole_track {
    use rail_core::analysis::curving::{self, vehicle::Vehicle, Conditions, Newton};
    use rail_core::assemble::Assembler;
    use rail_core::inputs::geometry::ElementSpec;
    use rail_core::simulate::whole_track::{run, Integration, WholeTrackJob, WholeTrackRun};
    use rail_core::track_file::{Irregularities, MeasuredRecord, Track};

    fn coach() -> (Assembler, Vec<f64>) {
        let model = rail_core::model::Model::from_str(rail_core::models::EMU17, "emu17.toml").expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("params");
        (asm, p)
    }

    fn go(asm: &Assembler, p: &[f64], veh: &Vehicle, track: &Track, v: f64, rate: f64) -> WholeTrackRun {
        let job = WholeTrackJob {
            asm,
            params: p,
            vehicle: veh,
            track,
            speed_m_s: v,
            rate_hz: rate,
            outputs: &["c.y".to_string(), "w1.y".to_string()],
            integration: Integration::Linear,
        };
        run(&job).unwrap_or_else(|e| panic!("{e}"))
    }

    const TRACK: &str = r#"
[track]
name = "test"
[[element]]
type = "straight"
length = "40m"
[[element]]
type = "transition"
length = "30m"
[[element]]
type = "curve"
radius = "600m"
direction = "left"
cant = "80mm"
length = "60m"
[[element]]
type = "transition"
length = "30m"
[irregularities]
class = "fra5"
seed = 3
longest_wavelength = "40m"
"#;

    /// A measured record that is the synthesized track written out
    /// (`track_record.csv`) gives the synthesized run: every output and
    /// wheel force to 1e-9 of its range (the records' harmonics are the
    /// FFT of the written samples: round-off only).
    #[test]
    fn measured_run_equals_the_synthesized_run() {
        let (asm, p) = coach();
        let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
        let base = veh.rail_head_distance_m().expect("base");
        let synth = Track::from_str(TRACK, "t.toml", None, base).expect("track");
        let a = go(&asm, &p, &veh, &synth, 15.0, 150.0);
        let csv = a.records.as_ref().expect("records").to_csv().expect("csv");
        let rec = MeasuredRecord::from_csv_str(&csv, "track_record.csv").expect("record");
        let measured = Track { irregularities: Irregularities::Measured(rec), ..synth.clone() };
        let b = go(&asm, &p, &veh, &measured, 15.0, 150.0);
        assert!(b.irregularities.contains("measured record"), "{}", b.irregularities);
        let close = |x: &[f64], y: &[f64], what: &str| {
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            let worst = x.iter().zip(y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(worst <= 1e-9 * scale, "{what}: {worst:e} of {scale:e}");
        };
        for (ca, cb) in a.channels.iter().zip(&b.channels) {
            let (n, x, y) = (&ca.channel, &ca.values, &cb.values);
            close(x, y, n);
        }
        for (wa, wb) in a.wheels.iter().zip(&b.wheels) {
            close(&wa.y_n, &wb.y_n, "Y");
            close(&wa.q_n, &wb.q_n, "Q");
        }
        assert!(a.channels[0].values.iter().any(|x| x.abs() > 1e-4), "the irregularities move the car");
    }

    /// Far into a long curve without irregularities the linear run settles
    /// on the steady-state curving equilibrium (the same equations, the
    /// transients decayed): the leading wheelset's and the car's lateral
    /// displacements within 1 % (the slowest transient left after 300 m).
    #[test]
    fn the_time_domain_settles_on_the_steady_state() {
        let (asm, p) = coach();
        let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
        let base = veh.rail_head_distance_m().expect("base");
        let (r, h, v) = (800.0, 0.06, 16.0);
        let design = rail_core::geometry::TrackDesign::new(
            &[ElementSpec::straight(20.0), ElementSpec::transition(60.0), ElementSpec::curve(400.0, r, true, h)],
            base,
        )
        .expect("design");
        let track = Track {
            name: "long curve".into(),
            source: None,
            design,
            irregularities: Irregularities::None,
            wavelengths_m: None,
            cant_base_given: true,
        };
        let run = go(&asm, &p, &veh, &track, v, 100.0);
        let eq = curving::solve(&veh, &Conditions::curve(r, true, h, base, v), None, &Newton::default()).expect("eq");
        let k = run.distance_m.iter().position(|d| *d >= 470.0).expect("sample in the curve");
        let w1 = asm.model.dof_index("w1.y").expect("dof");
        let cy = asm.model.dof_index("c.y").expect("dof");
        let get = |name: &str| run.channels.iter().find(|c| c.channel == name).map(|c| c.values[k]).expect("channel");
        for (name, dof) in [("w1.y_displacement", w1), ("c.y_displacement", cy)] {
            let (t, s) = (get(name), eq.q[dof]);
            assert!((t - s).abs() < 0.01 * s.abs(), "{name}: time domain {t} vs steady {s}");
        }
    }
}
