//! `rail fit`: update a model's parameters from measured modes, receptances
//! or a measured critical speed (`rail_core::jobs::fit`, docs/fit.md), with
//! the identifiability report, the rewritten model and two plots
//! (`rail_core::report::figures::fit`).

use super::common::{linearized, load, parse_sets, print_json, ExportArgs};
use clap::Args;
use rail_core::analysis::fit::data::MeasuredData;
use rail_core::jobs::fit::{self, FitOptions, FitResult};
use std::path::{Path, PathBuf};

/// Arguments of `rail fit`.
#[derive(Args, Clone)]
pub struct FitArgs {
    /// Model file, or the name of a built-in model (emu17_paper, emu17).
    model: String,
    /// The measured-data file (TOML, docs/fit.md).
    #[arg(long)]
    data: PathBuf,
    /// The parameters to fit, comma-separated: k_px,J_cz,z_c.
    #[arg(long, required = true, value_delimiter = ',')]
    vary: Vec<String>,
    /// Bounds NAME=LO:HI, comma-separated or repeated; values as --set takes
    /// them (k_px=1e5:1e7, J_cz=2e5kg m^2:8e5kg m^2). Default: within a
    /// factor 100 of the start value.
    #[arg(long, value_delimiter = ',')]
    bounds: Vec<String>,
    /// Weight w of the prior: one residual w (p - p_start)/|p_start| per
    /// parameter, a Gaussian prior of relative standard deviation 1/w.
    #[arg(long)]
    prior_weight: Option<f64>,
    /// Override a parameter that is not fitted, NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// How nonlinear suspension elements enter the fitted linear model:
    /// `tangent` or `amplitude=5mm[,angle=2mrad][,frequency=1.5Hz]`
    /// (docs/suspension.md); the updated model is checked with the same rule.
    #[arg(long, default_value = "tangent", value_name = "RULE")]
    linearize: String,
    /// A parameter (or combination) counts as identified when its 95 %
    /// half-width is at most this share of its start value: 100%, 0.5.
    #[arg(long, default_value = "100%")]
    identified_within: String,
    /// Most Levenberg-Marquardt iterations.
    #[arg(long, default_value_t = 200)]
    max_iterations: usize,
    /// Profile the cost over this varied parameter (re-fitting the others).
    #[arg(long)]
    profile: Option<String>,
    /// Points of the profile.
    #[arg(long, default_value_t = 11)]
    profile_points: usize,
    /// Where to write the updated model (default: beside the model file,
    /// NAME.fitted.toml; out/fit/NAME.fitted.toml for a built-in model).
    #[arg(long)]
    write: Option<PathBuf>,
    /// Do not write the updated model.
    #[arg(long, conflicts_with = "write")]
    no_write: bool,
    /// Folder of the residual and singular-value plots (SVG).
    #[arg(long, default_value = "out/fit")]
    plots: PathBuf,
    /// Also write the plots as PNG.
    #[arg(long)]
    png: bool,
    /// Print the result as JSON instead of tables.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// `100%`, `50 %` or `0.5` -> 1.0, 0.5, 0.5.
fn share(s: &str) -> anyhow::Result<f64> {
    let t = s.trim();
    let x = match t.strip_suffix('%') {
        Some(n) => n.trim().parse::<f64>().map(|x| x / 100.0),
        None => t.parse::<f64>(),
    }
    .map_err(|_| anyhow::anyhow!("--identified-within '{s}': expected a share such as 100% or 0.5"))?;
    if !(x.is_finite() && x > 0.0) {
        anyhow::bail!("--identified-within '{s}': must be > 0");
    }
    Ok(x)
}

/// Runs `rail fit`.
pub fn run(a: &FitArgs) -> anyhow::Result<()> {
    let model = load(Some(&a.model))?;
    let overrides = parse_sets(&model, &a.set)?;
    let mut bounds = Vec::new();
    for b in &a.bounds {
        let (name, range) = b
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--bounds '{b}': expected NAME=LO:HI, e.g. k_px=1e5:1e7"))?;
        let (lo, hi) = range
            .split_once(':')
            .ok_or_else(|| anyhow::anyhow!("--bounds '{b}': expected NAME=LO:HI, e.g. k_px=1e5:1e7"))?;
        let name = name.trim();
        let v = |t: &str| model.parameter_value_of(name, t).map_err(|e| anyhow::anyhow!("--bounds '{b}': {e}"));
        bounds.push((name.to_string(), v(lo)?, v(hi)?));
    }
    let data = MeasuredData::from_path(&a.data)?;
    let asm = linearized(model, &a.linearize)?;
    let options = FitOptions {
        vary: a.vary.iter().map(|s| s.trim().to_string()).collect(),
        bounds,
        overrides,
        prior_weight: a.prior_weight,
        max_iterations: a.max_iterations,
        identified_within: share(&a.identified_within)?,
        profile: a.profile.clone(),
        profile_points: a.profile_points,
    };
    let start = std::time::Instant::now();
    let result = fit::run(&asm, &data, &options)?;
    eprintln!("fit in {:.3} s ({} evaluations)", start.elapsed().as_secs_f64(), result.evaluations);
    if !a.no_write {
        // Beside the model file by default, so that its relative references
        // (profiles of conicity(...), included vehicles) still resolve.
        let path = match &a.write {
            Some(p) => p.clone(),
            None => {
                let spec = Path::new(&a.model);
                match (spec.is_file(), spec.file_stem()) {
                    (true, Some(stem)) => spec.with_file_name(format!("{}.fitted.toml", stem.to_string_lossy())),
                    _ => PathBuf::from(format!("out/fit/{}.fitted.toml", asm.model.name)),
                }
            }
        };
        let updated = fit::updated_model(&asm, &data, &result)?;
        create_parent(&path)?;
        std::fs::write(&path, &updated.text).map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", path.display()))?;
        eprintln!(
            "wrote {} (reloaded: reproduces the fitted values to {:.1e} sigma)",
            path.display(),
            updated.reproduction_sigma
        );
        if let Err(e) = rail_core::model::Model::from_path(&path) {
            eprintln!(
                "warning: {} does not load from where it was written ({e}); its relative file references resolve against its folder: write it beside the original model",
                path.display()
            );
        }
    }
    for f in rail_core::report::figures::write_all(&a.plots, rail_core::report::figures::fit(&result), a.png)? {
        eprintln!("wrote {}", f.display());
    }
    a.export.write(&result)?;
    if a.json {
        return print_json(&result);
    }
    print!("{}", render(&result));
    Ok(())
}

fn create_parent(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("cannot create '{}': {e}", dir.display()))?;
    }
    Ok(())
}

/// `f(x)`, or `-` for a missing value.
fn opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map(f).unwrap_or_else(|| "-".into())
}

/// `f(x)`, or nothing for a missing value (an optional remark).
fn or_nothing(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map(f).unwrap_or_default()
}

/// The text view.
fn render(r: &FitResult) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "model {} fitted to {} ({})", r.about.model, r.data_file, r.data_name);
    let _ = writeln!(s, "data source: {}", r.data_source);
    let _ = writeln!(
        s,
        "{} measured values, {} parameters, {} degrees of freedom; {} after {} iterations ({} evaluations): {}",
        r.measured_values,
        r.parameters.len(),
        r.degrees_of_freedom,
        if r.converged { "converged" } else { "NOT converged" },
        r.iterations,
        r.evaluations,
        r.stop_reason
    );
    let _ = writeln!(
        s,
        "chi-square of the data {:.4e} -> {:.4e}{}{}",
        r.data_chi2_before,
        r.data_chi2_after,
        or_nothing(r.reduced_chi2_after, |x| format!(" ({x:.3} per degree of freedom)")),
        or_nothing(r.prior_weight, |w| format!("; prior weight {w} (relative prior sd {:.3})", 1.0 / w))
    );
    let _ = writeln!(s, "\nparameters (SI units; interval: 95 %, linearized)");
    let _ = writeln!(
        s,
        "  {:<12} {:<10} {:>13} {:>13} {:>9} {:>27}  status",
        "name", "unit", "start", "fitted", "change", "95 % interval"
    );
    for p in &r.parameters {
        let _ = writeln!(
            s,
            "  {:<12} {:<10} {:>13.6e} {:>13.6e} {:>9} {:>27}  {}",
            p.name,
            p.unit,
            p.start_value_si,
            p.fitted_value_si,
            opt(p.change_ratio, |c| format!("{:+.2} %", 100.0 * c)),
            opt(p.interval_95_si.map(|i| i[0]), |a| format!(
                "[{a:.4e}, {:.4e}]",
                p.interval_95_si.map(|i| i[1]).unwrap_or(a)
            )),
            p.status
        );
        if !p.moved_by.is_empty() {
            let by: Vec<String> = p.moved_by.iter().map(|m| format!("{} ({:.0} %)", m.name, 100.0 * m.share)).collect();
            let _ = writeln!(s, "  {:<12} moved by {}", "", by.join(", "));
        }
    }
    let names: Vec<&str> = r.parameters.iter().map(|p| p.name.as_str()).collect();
    let _ = writeln!(
        s,
        "\nidentifiability: singular values of the weighted sensitivity matrix (sigma per 100 % change of the combination)"
    );
    let _ =
        writeln!(s, "  {:>11} {:>11} {:>11}  {:<14} combination (at the optimum)", "before", "after", "sd after", "");
    for (b, c) in r.identifiability_before.singular_values.iter().zip(&r.identifiability_after.combinations) {
        let _ = writeln!(
            s,
            "  {:>11.4e} {:>11.4e} {:>11}  {:<14} {}",
            b,
            c.singular_value,
            opt(c.std_dev_relative, |x| format!("{:.2e}", x)),
            if c.determined { "determined" } else { "NOT determined" },
            c.text
        );
    }
    let _ = writeln!(s, "\ncorrelation of the parameters (after; - where a parameter has no finite variance)");
    let _ = writeln!(s, "  {:<12} {}", "", names.iter().map(|n| format!("{n:>9.9}")).collect::<Vec<_>>().join(" "));
    for (n, row) in names.iter().zip(&r.identifiability_after.correlation) {
        let cells: Vec<String> =
            row.iter().map(|c| opt(*c, |x| format!("{x:>+9.3}"))).map(|c| format!("{c:>9}")).collect();
        let _ = writeln!(s, "  {:<12} {}", n, cells.join(" "));
    }
    let _ = writeln!(s, "\nresiduals (normalized: in standard deviations of the measurement)");
    let _ = writeln!(
        s,
        "  {:<14} {:<30} {:>12} {:>12} {:>12} {:>9} {:>9}  {:<5} label",
        "measured", "quantity", "value", "before", "after", "r before", "r after", "unit"
    );
    for x in &r.residuals {
        let what = match x.at_frequency_hz {
            Some(f) => format!("{} @ {f} Hz", x.quantity.describe()),
            None => x.quantity.describe().to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<14} {:<30} {:>12.6} {:>12.6} {:>12.6} {:>+9.3} {:>+9.3}  {:<5} {}",
            x.name,
            what,
            x.measured,
            x.model_before,
            x.model_after,
            x.normalized_before,
            x.normalized_after,
            x.unit,
            x.label.as_deref().unwrap_or("")
        );
    }
    if !r.pairing_after.is_empty() {
        let _ = writeln!(s, "\nmode pairing (after; re-done at every evaluation)");
        for p in &r.pairing_after {
            let label = r.residuals.iter().find(|x| x.item == p.item).map(|x| x.name.as_str()).unwrap_or("?");
            let _ = writeln!(
                s,
                "  {:<14} -> model mode {:>3} {:>9.4} Hz{}  {}",
                label,
                p.mode,
                p.frequency_hz,
                or_nothing(p.mac, |m| format!("  MAC {m:.3}")),
                p.label
            );
        }
        if r.pairing_changes.is_empty() {
            let _ = writeln!(s, "  the pairing did not change during the fit");
        } else {
            let its: Vec<String> = r.pairing_changes.iter().map(|c| c.iteration.to_string()).collect();
            let _ = writeln!(s, "  the pairing changed after iteration(s) {} (see --json)", its.join(", "));
        }
    }
    if let Some(p) = &r.profile {
        let _ =
            writeln!(s, "\nprofile of {} [{}]: delta chi-square when the others are re-fitted", p.parameter, p.unit);
        for (v, c) in p.values_si.iter().zip(&p.delta_cost) {
            let _ = writeln!(s, "  {v:>14.6e} {:>12}", opt(*c, |x| format!("{x:.4}")));
        }
        let _ = writeln!(
            s,
            "  profile 95 % interval (delta chi-square <= 3.84): [{}, {}]",
            opt(p.interval_95_si[0], |x| format!("{x:.6e}")),
            opt(p.interval_95_si[1], |x| format!("{x:.6e}"))
        );
    }
    if !r.about.notes.is_empty() || !r.about.warnings.is_empty() {
        let _ = writeln!(s);
    }
    for n in &r.about.notes {
        let _ = writeln!(s, "note: {n}");
    }
    for w in &r.about.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}
