//! The `cobble` command line: parses arguments into the library's option structs and calls
//! [`cobble::app`]. No analysis happens here.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use cobble::app::simulate::{ConditionArgs, SimulateOptions};
use cobble::app::{self, spectra::Estimator, Error};
use cobble::craft::SpectrumKind;
use cobble::ingest::TrialRef;
use cobble::spectral::{Average, Detrend, Scaling, Window};

mod cli;

/// Analysis of full-scale sea trials of Surface Effect Ships (the cobblestone effect).
#[derive(Debug, Parser)]
#[command(
    name = "cobble",
    version,
    about,
    after_help = "\
Exit codes: 0 success; 2 bad input, usage or an output that cannot be written; 1 internal error
(a bug); 3 a batch finished with failures; 130 interrupted (temporary files removed).
A TRIAL is a log file (.csv, .parquet, .mcap) or a manifest entry, trials/trials.toml#NAME."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a trial's channels, units, sample rate, duration and metadata.
    Info {
        /// Log file or MANIFEST.toml#NAME.
        #[arg(value_name = "TRIAL")]
        trial: String,
        /// Sample rate for logs without a time column.
        #[arg(long, value_name = "HZ", value_parser = parse_positive)]
        fs: Option<f64>,
    },
    /// Auto- and cross-spectra and coherence of a trial, as a tidy table.
    ///
    /// Writes one row per (x, y, frequency) with columns
    /// x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit (auto-spectra are the rows with
    /// x = y). Pxy = conj(X)·Y, as scipy.signal.csd. CSV or Parquet by the extension of --out.
    Spectra(SpectraArgs),
    /// Model spectra (or transfer functions) of a craft, in the same tidy table as `spectra`.
    ///
    /// Converges the seal-leakage describing functions for the sea state, then writes
    /// S_xy = conj(H_x)·H_y·S_wave for every channel pair with each channel's prefilter applied
    /// (x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit; the model's coherence is 1
    /// where it has energy and 0 where it has none).
    /// Channels: those of --trial (names, positions, prefilters), else the craft's [sensors].
    Simulate(SimulateArgs),
    /// A synthetic trial log from the model and a simulation of the recording chain.
    ///
    /// The sea and the seal flutter drive every channel of the craft's [sensors] (or of
    /// --trial) jointly through the model's transfer functions on a 1 kHz grid; each channel then
    /// passes its analog prefilter, is sampled at the recorder's rate with no further filtering,
    /// and gets sensor noise and A/D quantisation. Same seed, same bytes.
    Synth(SynthArgs),
    /// Figures: the thesis's Chapter 2 set from a manifest, or model-over-measurement overlays.
    #[command(subcommand)]
    Figures(FiguresCommand),
    /// Calibrate craft parameters to a trial (or several, --joint).
    ///
    /// rtf: fits T_{y|x} = S_xy/S_xx (every channel against p_aft by default) with the model's,
    /// weighted by the Bendat–Piersol variance; psd: fits log auto-spectra (weight √n_d), which
    /// also see the sea state. Bounded Levenberg–Marquardt from several starts. Writes fitted.toml (usable by simulate), fit.json (values, standard errors, 95 %
    /// intervals, correlations, singular values, flags) and overlay figures.
    Fit(FitArgs),
    /// A report over every trial of a manifest: statistics, comfort, figures, optional fits.
    ///
    /// Writes index.html (sortable summary table), one page per trial, summary.csv,
    /// summary.parquet and report.json (versions, input SHA-256, settings). The folder is built
    /// beside --out and renamed into place at the end. Exit 3 when some trials failed.
    Report(ReportArgs),
    /// The model over a grid of one or two craft keys: describing functions, roots, response
    /// statistics (pressure std, Wk/Wf-weighted acceleration rms), leakage flows, fan power.
    ///
    /// Each point converges the describing functions (warm-started from the previous point).
    /// Writes sweep.csv and sweep.parquet (one row per point), sweep_roots.csv (one row per point
    /// and resonance), sweep.json (settings and where each condition came from) and figures:
    /// each statistic against the key, or maps over two keys. Exit 3 when some points failed.
    Sweep(cli::design::SweepArgs),
    /// Ride-control design on a craft.
    #[command(subcommand)]
    Rcs(cli::design::RcsCommand),
    /// Resonances of the coupled linear system and the converged describing-function state.
    Modes {
        /// Craft file (cobble-craft/1 TOML).
        #[arg(long, value_name = "CRAFT.toml")]
        craft: PathBuf,
        #[command(flatten)]
        condition: ConditionFlags,
        /// Highest damped frequency listed.
        #[arg(long, value_name = "HZ", default_value_t = 20.0, value_parser = parse_positive)]
        fmax: f64,
        /// Print JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Subcommand)]
enum FiguresCommand {
    /// Draw figures 2.3–2.28 (PNG and SVG) and a README with the thesis's statements checked.
    ///
    /// A figure whose channel is missing from its trial is skipped with a warning; the exit
    /// code is then 3 and the skipped figures are listed.
    Chapter2 {
        /// Trial manifest whose entries the catalogue names (bag_45kn, panel_45kn, …).
        #[arg(
            long,
            value_name = "MANIFEST.toml",
            default_value = "trials/trials.toml"
        )]
        manifest: PathBuf,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Measured auto-spectra with their χ² band and the model's (prefilter applied, bin
    /// averaged), before and after a fit.
    Overlay {
        /// Log file or MANIFEST.toml#NAME.
        #[arg(value_name = "TRIAL")]
        trial: String,
        /// Craft file (the model before a fit).
        #[arg(long, value_name = "CRAFT.toml")]
        craft: PathBuf,
        /// Fitted craft file (fitted.toml), drawn as the model after the fit.
        #[arg(long, value_name = "FIT.toml")]
        params: Option<PathBuf>,
        /// Highest frequency shown.
        #[arg(long, value_name = "HZ", default_value_t = 12.0, value_parser = parse_positive)]
        fmax: f64,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct ConditionFlags {
    /// Speed (default: the craft file's [operation]).
    #[arg(long, value_name = "KN", value_parser = parse_non_negative)]
    speed_kn: Option<f64>,
    /// Significant wave height (default: the craft file's [sea]); 0 for calm water.
    #[arg(long, value_name = "M", value_parser = parse_non_negative)]
    hs: Option<f64>,
    /// Peak period (default: the craft file's [sea]).
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    tp: Option<f64>,
    /// Sea spectrum: pm (Pierson–Moskowitz/ITTC) or jonswap.
    #[arg(long, value_parser = parse_spectrum)]
    spectrum: Option<SpectrumKind>,
}

impl ConditionFlags {
    pub(crate) fn into_args(self) -> ConditionArgs {
        ConditionArgs {
            speed_kn: self.speed_kn,
            hs: self.hs,
            tp: self.tp,
            spectrum: self.spectrum,
        }
    }
}

#[derive(Debug, Args)]
struct SimulateArgs {
    /// Craft file (cobble-craft/1 TOML).
    #[arg(long, value_name = "CRAFT.toml")]
    craft: PathBuf,
    /// Take channels, positions and prefilters from this trial (log or MANIFEST.toml#NAME).
    #[arg(
        long,
        value_name = "TRIAL",
        visible_alias = "channels-from",
        conflicts_with = "like"
    )]
    trial: Option<String>,
    /// Like --trial, and on the frequency bins `cobble spectra TRIAL` writes (0 Hz left out),
    /// in its pair order, so that the two tables join on (x, y, freq_hz).
    #[arg(long, value_name = "TRIAL")]
    like: Option<String>,
    /// With --like: the nperseg of the spectra to match.
    #[arg(long, value_name = "SAMPLES", default_value_t = 512, requires = "like")]
    nperseg: usize,
    #[command(flatten)]
    condition: ConditionFlags,
    /// Lowest encounter frequency.
    #[arg(long, value_name = "HZ", default_value_t = 0.1, value_parser = parse_positive)]
    fmin: f64,
    /// Highest encounter frequency (default: 20 Hz; with --like, the trial's Nyquist frequency).
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    fmax: Option<f64>,
    /// Frequency step.
    #[arg(long, value_name = "HZ", default_value_t = 0.01, value_parser = parse_positive)]
    df: f64,
    /// Write transfer functions per metre of wave (channel,freq_hz,re,im,abs,deg,unit).
    #[arg(long)]
    rao: bool,
    /// Output table, .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct SynthArgs {
    /// Craft file (cobble-craft/1 TOML).
    #[arg(long, value_name = "CRAFT.toml")]
    craft: PathBuf,
    #[command(flatten)]
    condition: ConditionFlags,
    /// Duration of the record.
    #[arg(long, value_name = "S", default_value_t = 120.0, value_parser = parse_positive)]
    duration_s: f64,
    /// Seed of every random stream.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Change a craft parameter by its key path, e.g. --set bag.dvc_dpc=6e-4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    set: Vec<(String, f64)>,
    /// Take channels, positions and prefilters from this trial.
    #[arg(long, value_name = "TRIAL")]
    trial: Option<String>,
    /// Trial name written in the metadata.
    #[arg(long)]
    name: Option<String>,
    /// Output log: .csv, .parquet or .mcap.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct ReportArgs {
    /// Trial manifest (trials.toml).
    #[arg(value_name = "MANIFEST.toml")]
    manifest: PathBuf,
    /// Report folder (replaced as a whole; must be absent, empty or an earlier report).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Craft file for every trial (default: each entry's craft_file).
    #[arg(long, value_name = "CRAFT.toml")]
    craft: Option<PathBuf>,
    /// Calibrate every trial that has a craft file (rtf objective, 2 starts).
    #[arg(long)]
    fit: bool,
    /// Free parameters of --fit, comma-separated (default by seal type).
    #[arg(long, value_name = "KEY,…", value_delimiter = ',', requires = "fit")]
    free: Option<Vec<String>>,
    /// Trials processed in parallel (0: one per core; never more than the trials).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
}

#[derive(Debug, Args)]
struct FitArgs {
    /// Log file or MANIFEST.toml#NAME (several with --joint).
    #[arg(value_name = "TRIAL", required = true, num_args = 1..)]
    trials: Vec<String>,
    /// Fit several trials of one craft together: craft parameters shared, `sea.*` per trial.
    #[arg(long)]
    joint: bool,
    /// Craft file (starting values and fixed parameters).
    #[arg(long, value_name = "CRAFT.toml")]
    craft: PathBuf,
    /// Free parameters by key path, comma-separated (e.g. bag.dvc_dpc,mass.pitch_inertia).
    ///
    /// Without --free, the defaults by seal type (what `report --fit` frees): a bag craft
    /// bag.dvc_dpc, bag.dvb_dpc, seals.stern.mean_gap, mass.pitch_inertia; a panel craft
    /// mass.pitch_inertia, seals.stern.mean_gap, fans.0.dq_dp. Any numeric craft key works;
    /// sea.hs and sea.tp (objective psd) fit the sea state, one per trial with --joint.
    #[arg(long, value_name = "KEY,…", value_delimiter = ',')]
    free: Vec<String>,
    /// Bounds NAME=LO:HI (default: half and twice the craft value).
    #[arg(long = "bound", value_name = "NAME=LO:HI", value_parser = parse_bound)]
    bounds: Vec<(String, f64, f64)>,
    /// Objective: rtf (relative transfer functions, no wave data needed) or psd (log
    /// auto-spectra, which also fit the sea state: free sea.hs, sea.tp).
    #[arg(long, default_value = "rtf", value_parser = ["rtf", "psd"])]
    objective: String,
    /// Fit band LO:HI.
    #[arg(long, value_name = "LO:HI", default_value = "0.5:12", value_parser = parse_band)]
    band: (f64, f64),
    /// Pairs X:Y (reference first), comma-separated (default: every channel against p_aft).
    #[arg(long, value_name = "X:Y,…", value_delimiter = ',', value_parser = parse_pair)]
    pairs: Option<Vec<(String, String)>>,
    /// Number of starts.
    #[arg(long, default_value_t = 3)]
    starts: usize,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// A finite number > 0 (a rate, a frequency, a duration).
pub(crate) fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a positive finite number, found '{s}'")),
    }
}

/// A finite number ≥ 0 (a speed, a wave height).
fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("expected a finite number ≥ 0, found '{s}'")),
    }
}

fn parse_bound(s: &str) -> Result<(String, f64, f64), String> {
    let (k, r) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=LO:HI, found '{s}'"))?;
    let (lo, hi) = parse_band(r)?;
    Ok((k.to_string(), lo, hi))
}

fn parse_band(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("expected LO:HI, found '{s}'"))?;
    let p = |x: &str| match x.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{x}' is not a finite number")),
    };
    Ok((p(a)?, p(b)?))
}

pub(crate) fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("expected KEY=VALUE, found '{s}'"))?;
    let v: f64 = v
        .trim()
        .parse()
        .ok()
        .filter(|x: &f64| x.is_finite())
        .ok_or_else(|| format!("'{v}' in --set {s} is not a finite number"))?;
    Ok((k.trim().to_string(), v))
}

fn parse_spectrum(s: &str) -> Result<SpectrumKind, String> {
    match s.to_ascii_lowercase().as_str() {
        "pm" | "ittc" | "pierson-moskowitz" => Ok(SpectrumKind::Pm),
        "jonswap" => Ok(SpectrumKind::Jonswap),
        _ => Err(format!("expected pm or jonswap, found '{s}'")),
    }
}

#[derive(Debug, Args)]
struct SpectraArgs {
    /// Log file or MANIFEST.toml#NAME.
    #[arg(value_name = "TRIAL")]
    trial: String,
    /// Channels to analyse, comma-separated (default: all).
    #[arg(long, value_name = "A,B,…", value_delimiter = ',')]
    channels: Option<Vec<String>>,
    /// Cross pairs x:y, comma-separated (default: every pair of the channels).
    #[arg(long, value_name = "X:Y,…", value_delimiter = ',', value_parser = parse_pair)]
    pairs: Option<Vec<(String, String)>>,
    /// Samples per segment.
    #[arg(long, value_name = "SAMPLES", default_value_t = 512)]
    nperseg: usize,
    /// Overlap between segments (default: nperseg/2).
    #[arg(long, value_name = "SAMPLES")]
    noverlap: Option<usize>,
    /// FFT length ≥ nperseg, zero-padded (default: nperseg).
    #[arg(long, value_name = "SAMPLES")]
    nfft: Option<usize>,
    /// Window: hann, hamming, blackman, boxcar, tukey or tukey:ALPHA.
    #[arg(long, default_value = "hann", value_parser = parse_window)]
    window: Window,
    /// Per-segment detrend: constant, linear or none.
    #[arg(long, default_value = "constant", value_parser = parse_detrend)]
    detrend: Detrend,
    /// density (unit²/Hz) or spectrum (unit²).
    #[arg(long, default_value = "density", value_parser = parse_scaling)]
    scaling: Scaling,
    /// Segment average: mean or median (scipy's median bias applied).
    #[arg(long, default_value = "mean", value_parser = parse_average)]
    average: Average,
    /// Divide out each channel's analog prefilter (thesis chain, 4th order 40 Hz, when the log
    /// gives none); refused above 0.8 × Nyquist.
    #[arg(long)]
    correct_prefilter: bool,
    /// Highest frequency written.
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    fmax: Option<f64>,
    /// Sample rate for logs without a time column.
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    fs: Option<f64>,
    /// Print a JSON summary (per-channel statistics and spectral peaks) to stdout.
    #[arg(long)]
    json: bool,
    /// Add the columns dof, ci_lo, ci_hi (χ² 95 % interval of auto-spectra), phase_unwrapped_deg
    /// and coherence_sig (95 % significance level of the coherence).
    #[arg(long)]
    stats: bool,
    /// Write channels of this unit's quantity in it (repeatable: --unit mmWc --unit g); others
    /// in SI. Pa, kPa, mbar, mmWc, m/s^2, g, m, mm, rad, deg.
    #[arg(long = "unit", value_name = "UNIT", value_parser = parse_unit)]
    units: Vec<cobble::units::Unit>,
    /// Output table, .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

fn parse_unit(s: &str) -> Result<cobble::units::Unit, String> {
    cobble::units::Unit::parse(s).ok_or_else(|| {
        format!(
            "unknown unit '{s}'; expected one of {}",
            cobble::units::Unit::accepted_list()
        )
    })
}

fn parse_pair(s: &str) -> Result<(String, String), String> {
    match s.split_once(':') {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(format!("expected X:Y, found '{s}'")),
    }
}

fn parse_window(s: &str) -> Result<Window, String> {
    Window::parse(s).ok_or_else(|| {
        format!(
            "unknown window '{s}'; expected hann, hamming, blackman, boxcar, tukey or tukey:ALPHA"
        )
    })
}

fn parse_detrend(s: &str) -> Result<Detrend, String> {
    Detrend::parse(s).ok_or_else(|| format!("expected constant, linear or none, found '{s}'"))
}

fn parse_scaling(s: &str) -> Result<Scaling, String> {
    Scaling::parse(s).ok_or_else(|| format!("expected density or spectrum, found '{s}'"))
}

fn parse_average(s: &str) -> Result<Average, String> {
    Average::parse(s).ok_or_else(|| format!("expected mean or median, found '{s}'"))
}

fn run(cli: Cli) -> Result<ExitCode, Error> {
    match cli.command {
        Command::Info { trial, fs } => {
            print!("{}", app::info::run(&TrialRef::parse(&trial), fs)?);
        }
        Command::Spectra(a) => {
            let opts = app::spectra::SpectraOptions {
                trial: TrialRef::parse(&a.trial),
                fs_hz: a.fs,
                channels: a.channels,
                pairs: a.pairs,
                estimator: Estimator {
                    window: a.window,
                    nperseg: a.nperseg,
                    noverlap: a.noverlap,
                    nfft: a.nfft,
                    detrend: a.detrend,
                    scaling: a.scaling,
                    average: a.average,
                },
                correct_prefilter: a.correct_prefilter,
                correction_fraction: cobble::prefilter::DEFAULT_MAX_CORRECTION_FRACTION,
                fmax_hz: a.fmax,
                table: cobble::table::TableOptions {
                    stats: a.stats,
                    units: a.units,
                },
                out: a.out,
            };
            let summary = app::spectra::run(&opts)?;
            if a.json {
                let text = serde_json::to_string_pretty(&summary)
                    .map_err(|e| Error::Internal(e.to_string()))?;
                println!("{text}");
            } else {
                eprintln!("wrote {} rows to {}", summary.rows, summary.out);
            }
        }
        Command::Simulate(a) => {
            let like = a.like.is_some();
            let opts = SimulateOptions {
                craft: a.craft,
                channels_from: a.trial.or(a.like).as_deref().map(TrialRef::parse),
                condition: a.condition.into_args(),
                grid: (
                    a.fmin,
                    a.fmax.unwrap_or(if like { f64::INFINITY } else { 20.0 }),
                    a.df,
                ),
                like_nperseg: like.then_some(a.nperseg),
                rao: a.rao,
                out: a.out.clone(),
            };
            let (lin, rows) = app::simulate::run(&opts)?;
            eprintln!(
                "wrote {rows} rows to {}; describing functions converged in {} iterations (sigma stern {:.4} m, bow {:.4} m)",
                a.out.display(),
                lin.iterations,
                lin.sigma[0],
                lin.sigma[1]
            );
        }
        Command::Figures(FiguresCommand::Chapter2 { manifest, out }) => {
            let o = app::figures::chapter2(&manifest, &out)?;
            eprintln!(
                "drew {} figures (PNG and SVG) and README.md in {}",
                o.drawn.len(),
                out.display()
            );
            for s in &o.surprises {
                eprintln!("cobble: warning: claim not as catalogued: {s}");
            }
            if !o.skipped.is_empty() {
                for (id, why) in &o.skipped {
                    eprintln!(
                        "cobble: skipped {id}: {}",
                        cobble::text::escape_controls(why)
                    );
                }
                eprintln!(
                    "cobble: {} figure(s) skipped: {}",
                    o.skipped.len(),
                    o.skipped
                        .iter()
                        .map(|s| s.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                return Ok(ExitCode::from(3));
            }
        }
        Command::Figures(FiguresCommand::Overlay {
            trial,
            craft,
            params,
            fmax,
            out,
        }) => {
            let files = app::figures::overlay(&app::figures::OverlayOptions {
                trial: TrialRef::parse(&trial),
                craft,
                params,
                x_max: fmax,
                out: out.clone(),
            })?;
            eprintln!(
                "drew {} overlay files in {}",
                2 * files.len(),
                out.display()
            );
        }
        Command::Fit(a) => {
            if a.trials.len() > 1 && !a.joint {
                return Err(Error::Usage(format!(
                    "{} trials given: fit one, or several together with --joint",
                    a.trials.len()
                )));
            }
            let done = app::fit::run(&app::fit::FitOptions {
                trials: a.trials.iter().map(|t| TrialRef::parse(t)).collect(),
                craft: a.craft,
                free: a.free,
                bounds: a.bounds,
                objective: app::fit::Objective::parse(&a.objective)
                    .ok_or_else(|| Error::Usage(format!("unknown objective '{}'", a.objective)))?,
                band: a.band,
                pairs: a.pairs,
                starts: a.starts,
                out: a.out.clone(),
            })?;
            let r = &done.result;
            for p in &r.parameters {
                eprintln!(
                    "{:<28} {:>13.6e} ± {:.2e} (95 %: {:.6e} … {:.6e}){}{}",
                    p.path,
                    p.value,
                    p.std_error,
                    p.ci95.0,
                    p.ci95.1,
                    if p.at_bound { "  AT BOUND" } else { "" },
                    if p.not_identifiable {
                        "  NOT IDENTIFIABLE"
                    } else {
                        ""
                    }
                );
                if !p.correlated_with.is_empty() {
                    eprintln!(
                        "{:<28} correlated (|rho| > 0.95) with {}",
                        "",
                        p.correlated_with.join(", ")
                    );
                }
            }
            eprintln!(
                "chi2/dof {:.2}; {} of {} starts reached the best; wrote {} files to {}",
                r.chi2_per_dof,
                r.starts_at_best,
                r.starts,
                done.files().len(),
                a.out.display()
            );
        }
        Command::Report(a) => {
            let command = std::env::args().collect::<Vec<_>>().join(" ");
            let o = app::report::run(&app::report::ReportOptions {
                manifest: a.manifest,
                out: a.out,
                craft: a.craft,
                fit: a.fit,
                free: a.free,
                jobs: a.jobs,
                command,
            })?;
            eprintln!(
                "report of {} trials in {}",
                o.trials,
                o.out.join("index.html").display()
            );
            if !o.failed.is_empty() {
                for (name, why) in &o.failed {
                    eprintln!(
                        "cobble: trial {} failed: {}",
                        cobble::text::escape_controls(name),
                        cobble::text::escape_controls(why)
                    );
                }
                eprintln!(
                    "cobble: {} of {} trials failed: {}",
                    o.failed.len(),
                    o.trials,
                    o.failed
                        .iter()
                        .map(|f| f.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                return Ok(ExitCode::from(3));
            }
        }
        Command::Synth(a) => {
            let msg = app::synth::run(&app::synth::SynthOptions {
                craft: a.craft,
                condition: a.condition.into_args(),
                duration_s: a.duration_s,
                seed: a.seed,
                set: a.set,
                channels_from: a.trial.as_deref().map(TrialRef::parse),
                name: a.name,
                out: a.out,
            })?;
            eprintln!("{msg}");
        }
        Command::Sweep(a) => {
            let out = app::sweep::run(&a.into())?;
            eprint!("{}", out.summary);
            if !out.failed.is_empty() {
                eprintln!("cobble: {} grid points failed:", out.failed.len());
                for (at, why) in &out.failed {
                    eprintln!("  {at}: {why}");
                }
                return Ok(ExitCode::from(3));
            }
        }
        Command::Rcs(cli::design::RcsCommand::Optimise(a)) => {
            let out = app::rcs::run(&a.into())?;
            print!("{}", out.summary);
        }
        Command::Modes {
            craft,
            condition,
            fmax,
            json,
        } => {
            let (text, roots) = app::simulate::modes(&craft, &condition.into_args(), fmax)?;
            if json {
                let t = serde_json::to_string_pretty(&roots)
                    .map_err(|e| Error::Internal(e.to_string()))?;
                println!("{t}");
            } else {
                print!("{text}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if e.use_stderr() => {
            // one line, as every other error: clap's first line without its "error: " label
            let text = e.render().to_string();
            let parts: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| {
                    !l.is_empty()
                        && !l.starts_with("Usage:")
                        && !l.starts_with("For more information")
                })
                .map(|l| l.strip_prefix("error: ").unwrap_or(l))
                .collect();
            eprintln!(
                "cobble: {} (see --help)",
                cobble::text::escape_controls(&parts.join(" "))
            );
            return ExitCode::from(2);
        }
        Err(e) => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    // An interrupted run removes its temporary files and folders, then exits 130.
    cobble::atomic::install_signal_cleanup();
    // A panic is a bug, never the user's fault: report it as an internal error (exit 1).
    std::panic::set_hook(Box::new(|info| {
        eprintln!("cobble: internal error (please report): {info}");
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("cobble: {}", cobble::text::escape_controls(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn verify_cli() {
        Cli::command().debug_assert();
    }

    #[test]
    fn spectra_flags_parse() {
        let c = Cli::try_parse_from([
            "cobble",
            "spectra",
            "a.csv",
            "--pairs",
            "p_aft:p_fwd,p_aft:p_bag",
            "--window",
            "tukey:0.25",
            "--nperseg",
            "256",
            "--out",
            "o.csv",
        ])
        .unwrap();
        let Command::Spectra(a) = c.command else {
            panic!()
        };
        assert_eq!(a.pairs.unwrap()[1], ("p_aft".into(), "p_bag".into()));
        assert_eq!(a.window, Window::Tukey(0.25));
        assert_eq!(a.nperseg, 256);
        assert!(Cli::try_parse_from([
            "cobble", "spectra", "a.csv", "--pairs", "p_aft", "--out", "o"
        ])
        .is_err());
        assert!(Cli::try_parse_from([
            "cobble", "spectra", "a.csv", "--window", "kaiser", "--out", "o"
        ])
        .is_err());
    }
}
