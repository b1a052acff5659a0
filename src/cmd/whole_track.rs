//! `rail simulate --track FILE` / `--curve R ...`: a model over a whole
//! track in the time domain (`rail_core::simulate::whole_track`,
//! docs/curving.md section 9, docs/track-file.md): design geometry and
//! irregularities, the wheel forces as time histories, section statistics.

use super::common::{print_json, ExportArgs};
use clap::Args;
use rail_core::analysis::curving::vehicle::{laws_of, linear_laws_of, Vehicle};
use rail_core::analysis::wheelrail::linear::LinearFlange;
use rail_core::assemble::Assembler;
use rail_core::simulate::whole_track::{Integration, WholeTrackJob};
use rail_core::track_file::{Irregularities, ShortCurve, SynthChannel, Track, SHORT_CURVE_M, SHORT_STRAIGHT_M};
use rail_core::units::parse_length;
use std::path::{Path, PathBuf};

/// The track of a whole-track run: a file or the short form of one curve.
#[derive(Args, Clone)]
pub struct WholeTrackArgs {
    /// Run over this track file (docs/track-file.md).
    #[arg(long, conflicts_with = "curve")]
    pub(crate) track: Option<PathBuf>,
    /// Short form: one curve of this radius (300m), with transitions and straights.
    #[arg(long)]
    pub(crate) curve: Option<String>,
    /// Cant of the short-form curve (150mm).
    #[arg(long, default_value = "0mm", requires = "curve")]
    pub(crate) cant: String,
    /// Transition length of the short-form curve (60m; 0m for none).
    #[arg(long, default_value = "0m", requires = "curve")]
    pub(crate) transition: String,
    /// Length of the short form's circular curve (default 200 m).
    #[arg(long, requires = "curve")]
    pub(crate) curve_length: Option<String>,
    /// Straight before and after the short-form curve (default 100 m).
    #[arg(long, requires = "curve")]
    pub(crate) straight: Option<String>,
    /// The short-form curve turns left.
    #[arg(long, requires = "curve")]
    pub(crate) left: bool,
    /// The cant base (default: the track file's, else the model's 2 l_0).
    #[arg(long)]
    pub(crate) cant_base: Option<String>,
    /// Irregularities of the short form: all four spectra of a class (fra5,
    /// fra6), seeds --seed .. --seed + 3; none by default.
    #[arg(long, requires = "curve")]
    pub(crate) track_class: Option<String>,
}

impl WholeTrackArgs {
    /// Whether a whole-track run was asked for.
    pub(crate) fn active(&self) -> bool {
        self.track.is_some() || self.curve.is_some()
    }
}

/// What the whole-track run takes from `rail simulate`'s options.
pub(crate) struct Common<'a> {
    pub(crate) speed_m_s: f64,
    pub(crate) rate_hz: f64,
    pub(crate) outputs: &'a [String],
    pub(crate) out: &'a Path,
    pub(crate) png: bool,
    pub(crate) seed: u64,
    /// `Some`: nonlinear, with the creep saturation friction and flange.
    pub(crate) nonlinear: Option<(Option<f64>, Option<LinearFlange>, Integration)>,
    /// A laterally flexible track (nonlinear runs only).
    pub(crate) rail_support: Option<rail_core::wheelrail::RailSupport>,
    /// The vertically flexible track, if any.
    pub(crate) vertical_support: Option<rail_core::wheelrail::VerticalSupport>,
    pub(crate) json: bool,
    pub(crate) export: &'a ExportArgs,
}

/// The vehicle with its wheel-rail laws and how to integrate.
fn vehicle(asm: &Assembler, p: &[f64], c: &Common) -> anyhow::Result<(Integration, Vehicle)> {
    let model = &asm.model;
    let (integration, veh) = match &c.nonlinear {
        // The linear run's force histories use the linear element as it is.
        None => (Integration::Linear, linear_laws_of(model, p)),
        Some((mu, flange, integ)) => (*integ, laws_of(model, p, *mu, *flange)),
    };
    let v = Vehicle::new(asm, p, veh.map_err(anyhow::Error::msg)?).map_err(anyhow::Error::msg)?;
    let v = v.with_rail_support(c.rail_support).map_err(anyhow::Error::msg)?;
    Ok((integration, v.with_vertical_support(c.vertical_support).map_err(anyhow::Error::msg)?))
}

/// `rail simulate --nonlinear` of a model whose wheelsets name profiles,
/// without `--track`/`--curve`: the whole-track run on a straight track of
/// `length_m` whose two rails carry the alignment `spectrum` (the plain
/// run's `--psd`), synthesized with `seed`, cut to the band's wavelengths
/// at the speed within 3-70 m, so the profile contact tables drive the run.
pub(crate) fn straight(
    asm: &Assembler,
    p: &[f64],
    length_m: f64,
    spectrum: rail_core::track::TrackSpectrum,
    amplitudes: rail_core::inputs::synthesis::Amplitudes,
    band_hz: (f64, f64),
    c: &Common,
) -> anyhow::Result<()> {
    let (integration, veh) = vehicle(asm, p, c)?;
    let track = Track::straight_alignment_at(length_m, spectrum, c.seed, amplitudes, band_hz, c.speed_m_s)?;
    run_on(asm, p, &veh, integration, &track, c)
}

/// Runs the whole-track simulation.
pub(crate) fn run(asm: &Assembler, p: &[f64], a: &WholeTrackArgs, c: &Common) -> anyhow::Result<()> {
    let base_given = a.cant_base.as_deref().map(parse_length).transpose().map_err(anyhow::Error::msg)?;
    let (integration, veh) = vehicle(asm, p, c)?;
    let default_base = base_given.or(veh.rail_head_distance_m()).unwrap_or(1.5);
    let track = match (&a.track, &a.curve) {
        (Some(path), _) => {
            let t = Track::from_path(path, default_base)?;
            match base_given {
                Some(b) if !t.cant_base_given => t.with_cant_base(b)?,
                _ => t,
            }
        }
        (None, Some(r)) => {
            let len = |s: &Option<String>, d: f64| -> anyhow::Result<f64> {
                Ok(s.as_deref().map(parse_length).transpose().map_err(anyhow::Error::msg)?.unwrap_or(d))
            };
            let short = ShortCurve {
                radius_m: parse_length(r).map_err(anyhow::Error::msg)?,
                right: !a.left,
                cant_m: parse_length(&a.cant).map_err(anyhow::Error::msg)?,
                transition_m: parse_length(&a.transition).map_err(anyhow::Error::msg)?,
                curve_m: len(&a.curve_length, SHORT_CURVE_M)?,
                straight_m: len(&a.straight, SHORT_STRAIGHT_M)?,
            };
            let irr = match &a.track_class {
                None => Irregularities::None,
                Some(class) => {
                    let e = rail_core::response::Excitation::class(class)?;
                    Irregularities::Synthesized {
                        channels: e
                            .processes()
                            .iter()
                            .enumerate()
                            .map(|(k, (channel, spectrum))| SynthChannel {
                                channel: *channel,
                                spectrum: spectrum.clone(),
                                seed: c.seed + k as u64,
                            })
                            .collect(),
                        amplitudes: rail_core::inputs::synthesis::Amplitudes::Deterministic,
                    }
                }
            };
            let mut t = short.track(default_base, irr)?;
            if a.track_class.is_some() {
                t.wavelengths_m = Some(rail_core::track_file::DEFAULT_WAVELENGTHS_M);
            }
            t
        }
        (None, None) => anyhow::bail!("give --track FILE or --curve R"),
    };
    run_on(asm, p, &veh, integration, &track, c)
}

/// The run over `track` and its views.
fn run_on(
    asm: &Assembler,
    p: &[f64],
    veh: &Vehicle,
    integration: Integration,
    track: &Track,
    c: &Common,
) -> anyhow::Result<()> {
    let job = WholeTrackJob {
        asm,
        params: p,
        vehicle: veh,
        track,
        speed_m_s: c.speed_m_s,
        rate_hz: c.rate_hz,
        outputs: c.outputs,
        integration,
    };
    let r = rail_core::jobs::whole_track::run(&job)?;
    c.export.write(&r)?;
    let files = rail_core::report::whole_track::write_files(&r, c.out, c.png)?;
    if c.json {
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
        print_json(&r)?;
    } else {
        print!("{}", rail_core::report::whole_track::text(&r));
        for f in files {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}
