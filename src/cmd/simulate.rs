//! `rail simulate`: a model on a synthesized track in the time domain
//! (`rail_core::jobs::simulate`), linear or with the nonlinear wheel-rail
//! contact; the CSV, plots, JSON and arrays render its result.
//!
//! The built-in coaches are compiled in by `#[derive(RailModel)]`: for
//! them the matrices come from the generated code and the stepping runs on
//! fixed-size (`Const`) matrices; model files take the dynamic path.

use super::common::{load, parse_sets, print_json, ExportArgs, ModelArgs};
use clap::Args;
use rail_core::jobs::simulate::{self as job, Contact, Request, Simulation, Value};
use rail_core::nalgebra::{Const, Dyn};
use rail_core::response::System;
use rail_core::simulate::SimulationError;
use rail_core::system::{FixedSystem, RailModel};
use rail_core::units::{parse_length, parse_speed};
use std::path::PathBuf;

/// The seed paper's coach, compiled in.
#[derive(rail_derive::RailModel)]
#[rail(model = "models/emu17_paper.toml")]
pub struct Emu17Paper;

/// The complete coach, compiled in.
#[derive(rail_derive::RailModel)]
#[rail(model = "models/emu17.toml")]
pub struct Emu17;

/// The nonlinear contact's options, shared with `rail hunting`.
#[derive(Args, Clone)]
pub struct ContactArgs {
    /// Friction coefficient mu of the creep saturation (no default: it
    /// depends on the rail condition).
    #[arg(long)]
    pub(crate) mu: Option<f64>,
    /// Lateral half-distance of the contact points: a parameter name, or a
    /// length (0.75m, 750mm; a bare number is m) (the lever of the longitudinal creep forces in the
    /// model's yaw moment; emu17_paper uses l_b there).
    #[arg(long, default_value = "l_0")]
    pub(crate) contact_half_distance: String,
    /// Normal load per wheel: a parameter name, or a force (63.8kN; a bare
    /// number is N).
    #[arg(long, default_value = "N_w")]
    pub(crate) normal_load: String,
    /// Flangeway clearance [m, or with a unit: 9mm] (with --flange-stiffness: flange contact).
    #[arg(long, value_parser = super::common::metres)]
    pub(crate) flange_clearance: Option<f64>,
    /// Flange contact stiffness [N/m, or with a unit: 50kN/mm].
    #[arg(long, value_parser = super::common::newtons_per_metre)]
    pub(crate) flange_stiffness: Option<f64>,
    /// Flange angle for a whole-track --nonlinear run (70deg).
    #[arg(long)]
    pub(crate) flange_angle: Option<String>,
    /// Creep-force law of every wheelset on profiles, instead of the
    /// model's `creep`: fastsim, polach, shen (Shen-Hedrick-Elkins) or
    /// linear (for the profile contact's nonlinear runs: a whole-track or
    /// straight --nonlinear run, rail hunting's continuation).
    #[arg(long, value_name = "LAW")]
    pub(crate) creep: Option<String>,
    /// Relative tolerance of the Rosenbrock integrator.
    #[arg(long, default_value_t = 1e-4)]
    pub(crate) rtol: f64,
    /// Absolute tolerance on displacements [m, rad].
    #[arg(long, default_value_t = 1e-7)]
    pub(crate) atol: f64,
    /// Laterally flexible track (nonlinear runs of wheel-rail laws: a
    /// whole-track `--nonlinear` run, the continuation): the rail mass under
    /// each wheel moving with it (58.2kg; 0kg: a massless, first-order rail head), with --rail-stiffness and
    /// --rail-damping (docs/simulation.md, "Lateral track flexibility").
    #[arg(long, value_parser = kilograms)]
    pub(crate) rail_mass: Option<f64>,
    /// Lateral stiffness of each rail head to the ground (32.2MN/m).
    #[arg(long, value_parser = super::common::newtons_per_metre)]
    pub(crate) rail_stiffness: Option<f64>,
    /// Lateral damping of each rail head to the ground (80.5kN*s/m).
    #[arg(long, value_parser = newton_seconds_per_metre)]
    pub(crate) rail_damping: Option<f64>,
    /// Vertically flexible track under wheelsets with their own vertical
    /// and roll DOFs on profiles (a whole-track `--nonlinear` run, the
    /// continuation of `rail hunting`): the
    /// track's vertical stiffness under each wheel (64.2MN/m), with
    /// --rail-vertical-damping (docs/simulation.md, "Vertical track
    /// flexibility").
    #[arg(long, value_parser = super::common::newtons_per_metre)]
    pub(crate) rail_vertical_stiffness: Option<f64>,
    /// The track's vertical damping under each wheel (202kN*s/m).
    #[arg(long, value_parser = newton_seconds_per_metre)]
    pub(crate) rail_vertical_damping: Option<f64>,
    /// The rail's mass moving vertically with each wheel, with
    /// --rail-vertical-stiffness and --rail-vertical-damping (83.6kg, the
    /// UIC60 rail's; none or 0kg: a massless, first-order rail).
    #[arg(long, value_parser = kilograms)]
    pub(crate) rail_vertical_mass: Option<f64>,
}

fn kilograms(s: &str) -> Result<f64, String> {
    rail_core::units::parse_si(s, rail_core::units::Dimension::MASS, "mass")
}

fn newton_seconds_per_metre(s: &str) -> Result<f64, String> {
    rail_core::units::parse_si(s, rail_core::units::Dimension::DAMPING, "damping")
}

impl ContactArgs {
    /// The flexible track's rail support, if asked for: all three values or none.
    pub(crate) fn rail_support(&self) -> anyhow::Result<Option<rail_core::wheelrail::RailSupport>> {
        rail_core::wheelrail::RailSupport::from_parts(self.rail_mass, self.rail_stiffness, self.rail_damping)
            .map_err(|e| anyhow::anyhow!("--rail-mass, --rail-stiffness, --rail-damping: {e}"))
    }

    /// The vertically flexible track, if asked for: both values or none.
    pub(crate) fn vertical_support(&self) -> anyhow::Result<Option<rail_core::wheelrail::VerticalSupport>> {
        rail_core::wheelrail::VerticalSupport::from_parts(
            self.rail_vertical_mass,
            self.rail_vertical_stiffness,
            self.rail_vertical_damping,
        )
        .map_err(|e| anyhow::anyhow!("--rail-vertical-mass, --rail-vertical-stiffness, --rail-vertical-damping: {e}"))
    }

    /// `--creep`: every profile wheelset of `model` takes that law
    /// ([`rail_core::model::Model::set_creep_law`]).
    pub(crate) fn apply_creep(&self, model: &mut rail_core::model::Model) -> anyhow::Result<()> {
        super::common::apply_creep(model, self.creep.as_deref())
    }

    /// The library's contact options.
    pub(crate) fn contact(&self) -> Contact {
        Contact {
            mu: self.mu,
            contact_half_distance: Value::Text(self.contact_half_distance.clone()),
            normal_load: Value::Text(self.normal_load.clone()),
            flange_clearance: self.flange_clearance.map(Value::Si),
            flange_stiffness: self.flange_stiffness.map(Value::Si),
            rtol: self.rtol,
            atol: self.atol,
        }
    }
}

#[derive(Args, Clone)]
pub struct SimulateArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Track spectrum: a name (e.g. fra5-alignment) or a CSV path.
    #[arg(long, default_value = "fra5-alignment")]
    psd: String,
    /// Speed with a unit, e.g. 30km/h.
    #[arg(long, allow_hyphen_values = true)]
    speed: String,
    /// Track length with a unit, e.g. 2km or 500m.
    #[arg(long, default_value = "2km")]
    length: String,
    /// Seed of the synthesized track (same seed, same track).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// deterministic (exact band RMS) or rayleigh (Gaussian) amplitudes.
    #[arg(long, default_value = "deterministic")]
    amplitudes: String,
    /// Output: a declared [[output]] name, a DOF (c.y) or a point
    /// BODY.AXIS@X,Y,Z [m]; repeatable; default: the model's default output.
    #[arg(long = "output")]
    outputs: Vec<String>,
    /// Output (and step) rate [Hz].
    #[arg(long, default_value_t = 1000.0, value_parser = super::common::hz)]
    rate: f64,
    /// Lowest frequency of the irregularity [Hz] (wavenumber f/v).
    #[arg(long, default_value_t = 0.1, value_parser = super::common::hz)]
    f_min: f64,
    /// Highest frequency of the irregularity [Hz].
    #[arg(long, default_value_t = 50.0, value_parser = super::common::hz)]
    f_max: f64,
    /// periodic (the record's steady state, no transient) or rest.
    #[arg(long, default_value = "periodic")]
    start: String,
    /// Folder for simulation.csv and the SVG plots.
    #[arg(long, default_value = "out/simulate")]
    out: PathBuf,
    /// Do not write simulation.csv (the npz/mat files hold the same histories, in binary).
    #[arg(long)]
    no_csv: bool,
    /// Also write the plots as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    /// Print JSON (every history: large for long records; --npz is the compact form).
    #[arg(long)]
    json: bool,
    /// Nonlinear wheel-rail contact (creep saturation, optional flange).
    #[arg(long)]
    nonlinear: bool,
    #[command(flatten)]
    contact: ContactArgs,
    #[command(flatten)]
    export: ExportArgs,
    /// Over a whole track (--track FILE or --curve R ...; docs/track-file.md).
    #[command(flatten)]
    whole: super::whole_track::WholeTrackArgs,
}

fn print(r: &Simulation, files: &[PathBuf]) {
    let n = r.t_s.len();
    println!(
        "{}: {} samples at {:.4} ms, {:.1} s, {:.1} km/h; start: {}",
        r.path,
        n,
        r.step_s * 1e3,
        (n.max(1) - 1) as f64 * r.step_s,
        r.speed_m_s * 3.6,
        r.start
    );
    for note in &r.about.notes {
        println!("note: {note}");
    }
    println!(
        "track: period {:.1} m, record RMS {:.3} mm, band RMS of the spectrum {:.3} mm",
        r.record_period_m,
        r.record_rms_m * 1e3,
        r.band_rms_m * 1e3
    );
    let lags: Vec<String> = r.inputs.iter().map(|i| format!("{} {:.3} s", i.name, i.lag_s)).collect();
    println!("inputs, lag behind the leading wheelset: {}", lags.join(", "));
    println!("{:<28} {:>14} {:>14}  unit", "channel", "RMS", "peak");
    for c in &r.channels {
        println!("{:<28} {:>14.5e} {:>14.5e}  {}", format!("{} {}", c.output, c.quantity), c.rms, c.peak, c.unit);
    }
    for c in &r.comfort {
        let w = if c.axis == "z" { "Wb" } else { "Wd" };
        print!(
            "comfort {} ({}): a_P95^{w} = {:.4} m/s^2, N_MV ({} only) = {:.3} from {} blocks of 5 s",
            c.output, c.axis, c.a_p95_m_s2, c.axis, c.n_mv, c.blocks
        );
        if c.blocks < 60 {
            print!(" (EN 12299 evaluates 5-min sections: 60 blocks)");
        }
        match c.sperling_wz {
            Some(wz) => println!("; Sperling Wz = {wz:.3}"),
            None => println!(),
        }
    }
    if let Some(st) = &r.nonlinear {
        println!(
            "nonlinear: {} steps ({} rejected), {} LU, {} evaluations, {:.2} s",
            st.steps, st.rejected, st.lu, st.f_evals, st.seconds
        );
    }
    for f in files {
        println!("wrote {}", f.display());
    }
}

fn fixed_system<M: RailModel<17, 4>>(
    overrides: &[(String, f64)],
) -> anyhow::Result<impl Fn(f64) -> Result<System, SimulationError>> {
    let sets: Vec<(&str, f64)> = overrides.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let p = M::params_with(&sets)?;
    Ok(move |v: f64| {
        rail_core::model::Model::check_speed(v)?;
        Ok(FixedSystem::<17, 4>::assemble::<M>(&p, v).to_dynamic())
    })
}

impl SimulateArgs {
    /// The options a whole-track run shares with the synthesized-track one.
    fn whole_track_common(&self, v: f64) -> anyhow::Result<super::whole_track::Common<'_>> {
        let nonlinear = if self.nonlinear {
            let c = &self.contact;
            let flange = match (c.flange_clearance, c.flange_stiffness, &c.flange_angle) {
                (Some(cl), Some(k), Some(g)) => Some(rail_core::analysis::wheelrail::linear::LinearFlange {
                    clearance_m: cl,
                    angle_rad: rail_core::units::parse_si(g, rail_core::units::Dimension::NONE, "flange angle")
                        .map_err(anyhow::Error::msg)?,
                    stiffness_n_m: k,
                }),
                (None, None, None) => None,
                _ => anyhow::bail!(
                    "a whole-track --nonlinear flange needs --flange-clearance, --flange-stiffness and --flange-angle"
                ),
            };
            Some((
                c.mu,
                flange,
                rail_core::simulate::whole_track::Integration::nonlinear_at_rate(c.rtol, c.atol, self.rate),
            ))
        } else {
            None
        };
        let rail_support = self.contact.rail_support()?;
        if rail_support.is_some() && nonlinear.is_none() {
            anyhow::bail!("--rail-mass, --rail-stiffness and --rail-damping need --nonlinear (the linear runs take the rails as rigid)");
        }
        let vertical_support = self.contact.vertical_support()?;
        if vertical_support.is_some() && nonlinear.is_none() {
            anyhow::bail!("--rail-vertical-stiffness and --rail-vertical-damping need --nonlinear (the linear runs take the rails as rigid)");
        }
        Ok(super::whole_track::Common {
            speed_m_s: v,
            rate_hz: self.rate,
            outputs: &self.outputs,
            out: &self.out,
            png: self.png,
            seed: self.seed,
            nonlinear,
            rail_support,
            vertical_support,
            json: self.json,
            export: &self.export,
        })
    }
}

/// Writes `simulation.csv` (unless `--no-csv`) and the plots into the folder.
fn write_files(r: &Simulation, a: &SimulateArgs) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(&a.out).map_err(|e| anyhow::anyhow!("cannot create '{}': {e}", a.out.display()))?;
    let mut files = Vec::new();
    if !a.no_csv {
        let path = a.out.join("simulation.csv");
        let f = std::fs::File::create(&path).map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", path.display()))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
        rail_core::report::csv::simulation(r, &mut w)
            .and_then(|()| std::io::Write::flush(&mut w).map_err(|e| e.to_string()))
            .map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", path.display()))?;
        files.push(path);
    }
    files.extend(rail_core::report::figures::write_all(&a.out, rail_core::report::figures::simulation(r), a.png)?);
    Ok(files)
}

/// Runs `rail simulate`.
pub fn run(a: &SimulateArgs) -> anyhow::Result<()> {
    let spec = a.m.model.as_deref().unwrap_or("emu17_paper");
    let builtin =
        !std::path::Path::new(spec).exists() && matches!(spec.trim_end_matches(".toml"), "emu17_paper" | "emu17");
    let mut model = load(a.m.model.as_deref())?;
    if a.contact.creep.is_some() && !a.nonlinear {
        anyhow::bail!("--creep chooses the creep law of the nonlinear profile contact: it needs --nonlinear");
    }
    a.contact.apply_creep(&mut model)?;
    let sets = parse_sets(&model, &a.m.set)?;
    let asm = super::common::assembler(model, &a.m)?;
    let p = asm.parameters(&sets)?;
    let v = parse_speed(&a.speed).map_err(|e| anyhow::anyhow!("--speed: {e}"))?;
    if a.whole.active() {
        return super::whole_track::run(&asm, &p, &a.whole, &a.whole_track_common(v)?);
    }
    let length = parse_length(&a.length).map_err(|e| anyhow::anyhow!("--length: {e}"))?;
    if !(length > 0.0) {
        anyhow::bail!("--length {}: expected a track length > 0", a.length);
    }
    if a.nonlinear && asm.model.wheelsets.iter().any(|w| w.profiles.is_some()) {
        // The plain nonlinear run saturates the model's linear contact
        // expressions; a model with profiles runs on its contact tables.
        if a.start != "periodic" && a.start != "rest" {
            anyhow::bail!("--start {}: expected periodic or rest", a.start);
        }
        let spectrum = rail_core::jobs::response::load_psd(&a.psd)?;
        let amplitudes = rail_core::inputs::synthesis::Amplitudes::parse(&a.amplitudes).map_err(anyhow::Error::msg)?;
        return super::whole_track::straight(
            &asm,
            &p,
            length,
            spectrum,
            amplitudes,
            (a.f_min, a.f_max),
            &a.whole_track_common(v)?,
        );
    }
    if a.contact.rail_support()?.is_some() || a.contact.vertical_support()?.is_some() {
        anyhow::bail!(
            "--rail-mass, --rail-stiffness, --rail-damping, --rail-vertical-stiffness and --rail-vertical-damping need the wheelsets' wheel-rail laws: a model whose wheelsets name profiles, or --track/--curve"
        );
    }
    let req = Request {
        psd: a.psd.clone(),
        speed_m_s: v,
        length_m: length,
        seed: a.seed,
        amplitudes: a.amplitudes.clone(),
        outputs: a.outputs.clone(),
        rate_hz: a.rate,
        band_hz: (a.f_min, a.f_max),
        start: a.start.clone(),
        nonlinear: a.nonlinear.then(|| a.contact.contact()),
    };
    let r = match (builtin, asm.model.name.as_str()) {
        (true, "emu17_paper") => {
            let sys = fixed_system::<Emu17Paper>(&sets)?;
            job::run(&asm, &p, &req, &sys, "fixed, generated emu17_paper", Const::<34>, Const::<4>)?
        }
        (true, "emu17") => {
            let sys = fixed_system::<Emu17>(&sets)?;
            job::run(&asm, &p, &req, &sys, "fixed, generated emu17", Const::<34>, Const::<4>)?
        }
        _ => {
            let runtime =
                |v: f64| -> Result<System, SimulationError> { asm.system_at(&p, v).map_err(SimulationError::from) };
            job::run(&asm, &p, &req, &runtime, "dynamic", Dyn(asm.model.nstate()), Dyn(asm.model.ninput()))?
        }
    };
    a.export.write(&r)?;
    let files = write_files(&r, a)?;
    if a.json {
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
        return print_json(&r);
    }
    print(&r, &files);
    Ok(())
}
