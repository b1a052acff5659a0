//! `rail hunting`: the nonlinear critical speed by the ramp method and its
//! bifurcation diagram, beside the linear critical speed
//! (`rail_core::jobs::hunting`).

use super::common::{prepare_with, print_json, ExportArgs, ModelArgs};
use super::simulate::ContactArgs;
use clap::Args;
use rail_core::assemble::Assembler;
use rail_core::jobs::hunting::{self, ContinuationRequest, Request};
use rail_core::simulate::continuation::ContinuationSpec;
use rail_core::simulate::nonlinear::{RampSpec, Rosenbrock23};
use rail_core::units::parse_speed;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct HuntingArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// `ramp` (the model's linear contact with creep saturation, speed
    /// falling in one run) or `continuation` (the wheelsets' wheel-rail laws,
    /// profile contact tables included, at stepped constant speeds: the
    /// bifurcation diagram). Default: continuation for a model whose
    /// wheelsets name profiles, else ramp.
    #[arg(long)]
    method: Option<String>,
    /// Ramp: start speed (above the linear critical speed). Continuation:
    /// the highest speed of the grid.
    #[arg(long = "from")]
    from: String,
    /// Ramp: end speed. Continuation: the lowest speed of the grid.
    #[arg(long = "to")]
    to: String,
    /// Continuation: the grid step, with a unit.
    #[arg(long, default_value = "10km/h")]
    step: String,
    /// Continuation: run length at each speed [s].
    #[arg(long, default_value_t = 12.0)]
    duration: f64,
    /// Continuation: the up branch's disturbance of the leading wheelset
    /// [m]; small against the amplitude where the contact stops being
    /// linear (S1002/UIC60 1:40: a contact jump at 0.2 mm), so that the
    /// onset is the centred running's (the linearisation's) instability.
    #[arg(long, default_value_t = 2e-5)]
    small_disturbance: f64,
    /// Continuation: amplitude below which the motion has died [m].
    #[arg(long, default_value_t = 2e-6)]
    dead: f64,
    /// Continuation: bisect the nonlinear critical speed to this width, with a unit (0km/h: the grid's bracket).
    #[arg(long, default_value = "2km/h")]
    refine: String,
    /// Speed lost per second, with a unit (e.g. 1km/h).
    #[arg(long, default_value = "1km/h")]
    ramp_rate: String,
    /// Initial lateral displacement of the first wheelset [m] (ramp; the
    /// continuation's down branch).
    #[arg(long, default_value_t = 3e-3)]
    disturbance: f64,
    /// Amplitude window [s] (the continuation compares the last two).
    #[arg(long, default_value_t = 2.0)]
    window: f64,
    /// The limit cycle is dead below this fraction of the peak amplitude.
    #[arg(long, default_value_t = 0.1)]
    threshold: f64,
    /// Continuation on each of these wheel profiles (built-in names or
    /// files, comma-separated), each on both wheels of every wheelset that
    /// names profiles, read as the model's are: the speed-versus-conicity map
    /// (conicity_map.csv, conicity_map.svg). The rails, track, radii and
    /// creep law stay the model's.
    #[arg(long, value_delimiter = ',')]
    wheels: Vec<String>,
    /// The map's EN 15302 conicity amplitudes: a list (2mm,3mm) or a range
    /// START:STOP:STEP with a unit.
    #[arg(long, default_value = "3mm")]
    conicity_amplitudes: String,
    /// Folder for bifurcation.csv and bifurcation.svg.
    #[arg(long, default_value = "out/hunting")]
    out: PathBuf,
    /// Also write the plots as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    contact: ContactArgs,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail hunting`.
pub fn run(a: &HuntingArgs) -> anyhow::Result<()> {
    let (asm, p) = prepare_with(&a.m, |m| a.contact.apply_creep(m))?;
    if !a.wheels.is_empty() {
        if a.method.as_deref().is_some_and(|m| m != "continuation") {
            anyhow::bail!("--wheels runs the continuation on each wheel profile: --method ramp cannot take it");
        }
        return conicity_map(a, &asm, &p);
    }
    match a.method.as_deref() {
        None if hunting::has_profiles(&asm) => return continuation(a, &asm, &p),
        Some("continuation") => return continuation(a, &asm, &p),
        None | Some("ramp") => {}
        Some(m) => anyhow::bail!("--method {m}: expected ramp or continuation"),
    }
    if a.contact.creep.is_some() {
        anyhow::bail!("--creep chooses the creep law of the profile contact: it needs --method continuation (the ramp runs the linear contact expressions)");
    }
    if a.contact.vertical_support()?.is_some() {
        anyhow::bail!("--rail-vertical-stiffness and --rail-vertical-damping need --method continuation (the ramp runs the linear contact expressions on rigid rails)");
    }
    if a.contact.rail_support()?.is_some() {
        anyhow::bail!("--rail-mass, --rail-stiffness and --rail-damping need --method continuation (the ramp runs the linear contact expressions on rigid rails)");
    }
    let v0 = parse_speed(&a.from).map_err(|e| anyhow::anyhow!("--from: {e}"))?;
    let v1 = parse_speed(&a.to).map_err(|e| anyhow::anyhow!("--to: {e}"))?;
    let rate = parse_speed(&a.ramp_rate).map_err(|e| anyhow::anyhow!("--ramp-rate: {e}"))?;
    let ramp = RampSpec {
        v_start: v0,
        v_end: v1,
        deceleration: rate,
        disturbance_m: a.disturbance,
        window_s: a.window,
        update_s: 0.05,
        threshold_fraction: a.threshold,
    };
    let r = hunting::run(&asm, &p, &Request { ramp, contact: a.contact.contact(), linear_step_m_s: 5.0 / 3.6 })?;
    a.export.write(&r)?;
    let files = write_views(
        a,
        ("bifurcation.csv", rail_core::report::csv::bifurcation(&r)),
        ("bifurcation.svg", rail_core::report::figures::bifurcation(&r)),
    )?;
    if a.json {
        return print_json(&r);
    }
    println!(
        "model {}: ramp {:.1} -> {:.1} km/h at {:.2} km/h per s, mu = {}, contact half-distance {} m, normal load {} N{}",
        r.about.model,
        v0 * 3.6,
        v1 * 3.6,
        rate * 3.6,
        r.mu,
        r.contact_half_distance_m,
        r.normal_load_n,
        match (r.flange_clearance_m, r.flange_stiffness_n_m) {
            (Some(c), Some(k)) => format!(", flange: clearance {c} m, stiffness {k} N/m"),
            _ => ", no flange contact".into(),
        }
    );
    match r.linear_critical_speed_m_s {
        Some(v) => println!("linear critical speed: {:.1} km/h", v * 3.6),
        None => println!("linear critical speed: none between {:.1} and {:.1} km/h", v1 * 3.6, v0 * 3.6),
    }
    match r.nonlinear_critical_speed_m_s {
        Some(v) => println!(
            "nonlinear critical speed (ramp): {:.1} km/h (amplitude below {} x the peak {:.2} mm)",
            v * 3.6,
            a.threshold,
            r.peak_amplitude_m * 1e3
        ),
        None => println!(
            "nonlinear critical speed (ramp): not found (peak amplitude {:.3} mm; the limit cycle did not die on the ramp, or never formed)",
            r.peak_amplitude_m * 1e3
        ),
    }
    println!("integration: {} steps ({} rejected), {} LU, {:.2} s", r.steps, r.rejected, r.lu, r.seconds);
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// The continuation request of the arguments.
fn continuation_request(a: &HuntingArgs) -> anyhow::Result<ContinuationRequest> {
    let hi = parse_speed(&a.from).map_err(|e| anyhow::anyhow!("--from: {e}"))?;
    let lo = parse_speed(&a.to).map_err(|e| anyhow::anyhow!("--to: {e}"))?;
    let step = parse_speed(&a.step).map_err(|e| anyhow::anyhow!("--step: {e}"))?;
    let refine = parse_speed(&a.refine).map_err(|e| anyhow::anyhow!("--refine: {e}"))?;
    if hi < lo {
        anyhow::bail!(
            "--from {} is below --to {}: the continuation starts its down branch at --from, the grid's highest speed, \
             and ends at --to, the lowest (as the ramp falls from --from to --to)",
            a.from,
            a.to
        );
    }
    let speeds = hunting::speed_grid(lo, hi, step)
        .map_err(|e| anyhow::anyhow!("--to {}, --from {}, --step {}: {e}", a.to, a.from, a.step))?;
    let c = &a.contact;
    if c.flange_clearance.is_some() || c.flange_stiffness.is_some() || c.flange_angle.is_some() {
        anyhow::bail!(
            "--method continuation takes the flange from the profiles (or the model's [[wheelset]] flange), not --flange-*"
        );
    }
    let d = ContinuationSpec::defaults(speeds);
    let spec = ContinuationSpec {
        duration_s: a.duration,
        window_s: a.window,
        disturbance_m: a.disturbance,
        small_disturbance_m: a.small_disturbance,
        dead_m: a.dead,
        refine_m_s: refine,
        integrator: Rosenbrock23 { rtol: c.rtol, atol: c.atol, ..d.integrator },
        ..d
    };
    Ok(ContinuationRequest {
        spec,
        mu: c.mu,
        flange: None,
        rail_support: c.rail_support()?,
        vertical_support: c.vertical_support()?,
    })
}

/// `rail hunting --wheels`: the speed-versus-conicity map.
fn conicity_map(a: &HuntingArgs, asm: &Assembler, p: &[f64]) -> anyhow::Result<()> {
    let amplitudes_m: Vec<f64> = rail_core::units::parse_length_range(&a.conicity_amplitudes)
        .map_err(|e| anyhow::anyhow!("--conicity-amplitudes: {e}"))?;
    let req = hunting::ConicityMapRequest {
        continuation: continuation_request(a)?,
        wheels: a.wheels.clone(),
        base: None,
        amplitudes_m,
    };
    let r = hunting::conicity_map(asm, p, &req)?;
    a.export.write(&r)?;
    let files = write_views(
        a,
        ("conicity_map.csv", rail_core::report::csv::conicity_map(&r)),
        ("conicity_map.svg", rail_core::report::figures::conicity_map(&r)),
    )?;
    if a.json {
        return print_json(&r);
    }
    print!("{}", rail_core::report::hunting::conicity_map(&r));
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// `rail hunting --method continuation`.
fn continuation(a: &HuntingArgs, asm: &Assembler, p: &[f64]) -> anyhow::Result<()> {
    let req = continuation_request(a)?;
    let (lo, hi) = (req.spec.speeds_m_s[0], req.spec.speeds_m_s[req.spec.speeds_m_s.len() - 1]);
    let r = hunting::continuation(asm, p, &req)?;
    a.export.write(&r)?;
    let files = write_views(
        a,
        ("bifurcation.csv", rail_core::report::csv::bifurcation_continuation(&r)),
        ("bifurcation.svg", rail_core::report::figures::bifurcation_continuation(&r)),
    )?;
    if a.json {
        return print_json(&r);
    }
    println!(
        "model {}: constant-speed continuation on straight track, {:.1} .. {:.1} km/h, {} s per speed",
        r.about.model,
        lo * 3.6,
        hi * 3.6,
        r.duration_s
    );
    for l in &r.contact {
        println!("  contact {l}");
    }
    println!("  track support: {}", r.track_support);
    let row = |branch: &str, q: &rail_core::simulate::continuation::BranchPoint| {
        let amp: Vec<String> = q.amplitude_m.iter().map(|x| format!("{:.3}", x * 1e3)).collect();
        println!(
            "  {branch:>4} {:7.1} km/h  {:<12} {:>6}  amplitude [mm] {}{}{}",
            q.speed_m_s * 3.6,
            q.outcome.name(),
            q.frequency_hz.map(|f| format!("{f:.2} Hz")).unwrap_or_default(),
            amp.join(" "),
            if q.two_point_contact { "  two-point" } else { "" },
            if q.wheel_lift { "  wheel lift" } else { "" }
        )
    };
    for q in &r.diagram.down {
        row("down", q);
    }
    for q in &r.diagram.up {
        row("up", q);
    }
    let kmh = |v: Option<f64>| v.map(|v| format!("{:.1} km/h", v * 3.6)).unwrap_or_else(|| "not found".into());
    println!(
        "nonlinear critical speed (lowest stable limit cycle): {}{}",
        kmh(r.diagram.nonlinear_critical_m_s),
        r.diagram
            .nonlinear_bracket_m_s
            .map(|(l, h)| format!(" (dies between {:.1} and {:.1} km/h)", l * 3.6, h * 3.6))
            .unwrap_or_default()
    );
    println!("onset on the up branch (a small disturbance grows): {}", kmh(r.diagram.onset_m_s));
    println!(
        "linearised critical speed (the same laws about the centred running): {}",
        kmh(r.linearised_critical_speed_m_s)
    );
    println!("critical speed of the model's linear matrices: {}", kmh(r.linear_model_critical_speed_m_s));
    if let Some(ch) = r.diagram.character {
        println!("bifurcation: {ch}");
    }
    for w in &r.about.warnings {
        println!("warning: {w}");
    }
    println!("continuation: {:.2} s", r.seconds);
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// The CSV and the plot of one result in `--out` (and the PNG with
/// `--png`): the files written, for the "wrote" lines.
fn write_views(
    a: &HuntingArgs,
    (csv_name, csv_text): (&str, String),
    (svg_name, plot): (&str, rail_core::plot::Plot),
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(&a.out).map_err(|e| anyhow::anyhow!("cannot create '{}': {e}", a.out.display()))?;
    let csv = a.out.join(csv_name);
    std::fs::write(&csv, csv_text).map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", csv.display()))?;
    let mut files = vec![csv];
    files.extend(rail_core::report::figures::write_all(&a.out, vec![(svg_name.into(), plot)], a.png)?);
    Ok(files)
}
