//! `rail track`: a track irregularity spectrum, its band RMS and a plot
//! (`rail_core::jobs::track`).

use super::common::print_json;
use anyhow::Context as _;
use clap::Args;
use rail_core::jobs::response::{load_psd, verified_note};
use rail_core::symbolic::parse_number;
use std::path::{Path, PathBuf};

#[derive(Args, Clone)]
pub struct TrackCmd {
    /// Spectrum name (e.g. fra5-alignment, german-low-gauge) or CSV path.
    name: String,
    /// Wavenumber band for the RMS, A:B in cycles/m (default 0.024:0.333,
    /// i.e. wavelengths 3-42 m; for a table, its whole range).
    #[arg(long)]
    band: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// SVG plot file (default out/track/NAME.svg).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Also write the plot(s) as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: super::common::ExportArgs,
}

pub(crate) fn parse_band(s: &str) -> anyhow::Result<(f64, f64)> {
    let (a, b) =
        s.split_once(':').ok_or_else(|| anyhow::anyhow!("band '{s}' must be A:B in cycles/m, e.g. 0.024:0.333"))?;
    let num = |t: &str| parse_number(t).map_err(|m| anyhow::anyhow!("band '{s}': {m} (cycles/m)"));
    Ok((num(a)?, num(b)?))
}

/// Runs `rail track`.
pub fn run(c: &TrackCmd) -> anyhow::Result<()> {
    let s = load_psd(&c.name)?;
    let band = c.band.as_deref().map(parse_band).transpose()?;
    let t = rail_core::jobs::track::run(&s, band)?;
    let stem: String =
        Path::new(&t.name).file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| "spectrum".into());
    let plot_path = c.plot.clone().unwrap_or_else(|| PathBuf::from("out/track").join(format!("{stem}.svg")));
    if let Some(dir) = plot_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
    }
    rail_core::report::figures::track(&t).write(&plot_path, c.png)?;
    c.export.write(&t)?;
    if c.json {
        return print_json(&t);
    }
    let [n1, n2] = t.band_cycles_per_m;
    println!("{}: {}", t.name, t.description);
    println!("  source: {}", t.source);
    println!("  {}", verified_note(&s));
    println!("  one-sided PSD S(n) [m^2/(cycle/m)], n [cycles/m]:");
    println!("  {:>12}  {:>12}  {:>12}", "n [1/m]", "lambda [m]", "S(n)");
    for (n, p) in t.wavenumber_cycles_per_m.iter().zip(&t.psd_m2_per_cycle_per_m).step_by(20) {
        println!("  {:>12.4e}  {:>12.3}  {:>12.4e}", n, 1.0 / n, p);
    }
    println!(
        "  RMS over {n1}-{n2} cycles/m (wavelengths {:.2}-{:.2} m): {:.3} mm",
        1.0 / n2,
        1.0 / n1,
        t.band_rms_m * 1e3
    );
    println!("  plot: {}", plot_path.display());
    Ok(())
}
