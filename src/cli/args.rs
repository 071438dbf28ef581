//! The argument structs of `cobble`'s commands and their value parsers (clap derive).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use cobble::app::condition::ConditionArgs;
use cobble::craft::SpectrumKind;
use cobble::spectral::{Average, Detrend, Scaling, Window};
use cobble::synth::Engine;

/// `cobble info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Log file or MANIFEST.toml#NAME.
    #[arg(value_name = "TRIAL")]
    pub trial: String,
    #[command(flatten)]
    pub read: ReadFlags,
}

/// How a log is read: the same flags on every command that reads one.
#[derive(Debug, Args, Clone)]
pub struct ReadFlags {
    /// Sample rate for logs without a time column.
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    pub fs: Option<f64>,
    /// The group to read from a TDMS or MDF4 log with several (default: the only one, or the
    /// first with a channel cobble knows by name, such as p_aft or acc_bow).
    #[arg(long, value_name = "NAME")]
    pub group: Option<String>,
    /// What a gap in the time column (a DAQ restart) is: `error` (default, naming it) or `split`
    /// (the record's contiguous runs, no Welch segment spanning a gap).
    #[arg(long, value_name = "error|split", default_value = "error", value_parser = parse_gaps)]
    pub gaps: cobble::ingest::GapPolicy,
    #[command(flatten)]
    pub select: SelectFlags,
}

impl ReadFlags {
    /// The library's reading choices.
    pub fn read_as(self) -> cobble::ingest::ReadAs {
        cobble::ingest::ReadAs {
            fs_hz: self.fs,
            group: self.group,
            gaps: self.gaps,
            select: self.select.selection(),
        }
    }
}

/// The estimator of a command that estimates a trial's spectra on its way (report, fit,
/// figures overlay): the same flags as `spectra`'s, cobble's defaults (Hann, 512 samples, half
/// overlap) for what is not given.
#[derive(Debug, Args, Clone, Default)]
pub struct EstimatorFlags {
    /// Samples per segment (default 512).
    #[arg(long, value_name = "SAMPLES")]
    pub nperseg: Option<usize>,
    /// Segment length in seconds instead of --nperseg, rounded to whole samples at each trial's
    /// rate (the bin spacing is 1/SECONDS).
    #[arg(long, value_name = "SECONDS", conflicts_with = "nperseg", value_parser = parse_positive)]
    pub segment_s: Option<f64>,
    /// Overlap between segments (default: nperseg/2).
    #[arg(long, value_name = "SAMPLES")]
    pub noverlap: Option<usize>,
    /// Window, scipy's names as for `spectra` (default hann).
    #[arg(long, value_parser = parse_window)]
    pub window: Option<Window>,
}

impl EstimatorFlags {
    /// The library's estimator choice.
    pub fn segmenting(self) -> cobble::spectral::Segmenting {
        cobble::spectral::Segmenting {
            nperseg: self.nperseg,
            segment_s: self.segment_s,
            noverlap: self.noverlap,
            window: self.window,
        }
    }
}

/// Which channels to read and under which names.
#[derive(Debug, Args, Clone, Default)]
pub struct SelectFlags {
    /// Channels to leave out, comma-separated (repeatable); a name a log lacks is ignored.
    #[arg(long, value_name = "NAME,…", value_delimiter = ',')]
    pub exclude: Vec<String>,
    /// Read the log's channel OLD as NEW (repeatable), e.g. --rename Dev1/ai0=p_aft.
    #[arg(long, value_name = "OLD=NEW", value_parser = parse_rename)]
    pub rename: Vec<(String, String)>,
}

impl SelectFlags {
    /// The library's channel selection.
    pub fn selection(self) -> cobble::ingest::Selection {
        cobble::ingest::Selection {
            keep: Vec::new(),
            exclude: self.exclude,
            rename: self.rename,
        }
    }
}

/// `OLD=NEW` of `--rename`: two names.
fn parse_rename(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() => {
            Ok((a.trim().to_string(), b.trim().to_string()))
        }
        _ => Err(format!("'{s}': expected OLD=NEW, two channel names")),
    }
}

/// `cobble modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// Craft file (cobble-craft/1 TOML): its roots at its own condition, or with --trial at the
    /// trial's.
    #[arg(long, value_name = "CRAFT.toml", required_unless_present = "trial")]
    pub craft: Option<PathBuf>,
    /// Identify the modes this trial's records show instead (log or MANIFEST.toml#NAME):
    /// covariance-driven stochastic subspace identification of its pressures and accelerations,
    /// frequencies and damping ratios with jackknife errors, shapes, and with --craft the model's
    /// nearest root beside each.
    #[arg(long, value_name = "TRIAL")]
    pub trial: Option<String>,
    /// With --trial: draw the stabilisation diagram to this PNG or SVG.
    #[arg(long, value_name = "FILE", requires = "trial")]
    pub diagram: Option<PathBuf>,
    #[command(flatten)]
    pub condition: ConditionFlags,
    /// Highest damped frequency listed.
    #[arg(long, value_name = "HZ", default_value_t = 20.0, value_parser = parse_positive)]
    pub fmax: f64,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub read: ReadFlags,
}

// parsed once per run: the size of the overlay's variant (its read and estimator flags) is of no
// consequence
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum FiguresCommand {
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
        #[command(flatten)]
        condition: TrialConditionFlags,
        /// psd: auto-spectra with their χ² band (overlay_CH.*); rtf: transfer functions
        /// T_{y|x} against p_aft, magnitude with the Bendat–Piersol band and phase, the bins an
        /// rtf fit leaves out for low coherence as crosses (rtf_p_aft_CH.*).
        #[arg(long, default_value = "psd", value_parser = parse_overlay_kind)]
        kind: cobble::app::figures::OverlayKind,
        /// A logarithmic spectral (magnitude) axis.
        #[arg(long)]
        log: bool,
        #[command(flatten)]
        read: ReadFlags,
        #[command(flatten)]
        estimator: EstimatorFlags,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// The nonlinear time-domain model against the describing functions over Hs 0.1–1.5 m:
    /// std of the uniform pressure and rms of the seal gaps, their ratio per craft.
    ///
    /// Writes linearisation.csv and linearisation.png/.svg.
    Linearisation {
        /// Craft files (default: the two reference crafts).
        #[arg(
            long,
            value_name = "CRAFT.toml",
            default_values = ["trials/crafts/ses35_panel.toml", "trials/crafts/ses35_bag.toml"]
        )]
        craft: Vec<PathBuf>,
        /// Time-domain record per sea state. The std of a record of T s scatters by about
        /// 1/√(4BT) (B ≈ 1.5 Hz, the uniform pressure's equivalent bandwidth): 1 % at the
        /// default (measured over 3 seeds: 0.9 %), 2.4 % at 300 s, which hides the panel craft's
        /// few-percent trend.
        #[arg(long, value_name = "S", default_value_t = 1800.0, value_parser = parse_positive)]
        duration_s: f64,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// The condition of a measured trial: each flag ahead of the trial's metadata, which comes
/// ahead of the craft file; where each value came from is printed and recorded.
#[derive(Debug, Args, Clone, Copy)]
pub struct TrialConditionFlags {
    /// Speed (default: the trial's metadata; required when the trial has none).
    #[arg(long, value_name = "KN", value_parser = parse_non_negative)]
    pub speed_kn: Option<f64>,
    /// Significant wave height (default: the trial's metadata, else the craft file's [sea]).
    #[arg(long, value_name = "M", value_parser = parse_non_negative)]
    pub hs: Option<f64>,
    /// Peak period (default: the trial's metadata tp_s, else the craft file's [sea]).
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub tp: Option<f64>,
}

impl From<TrialConditionFlags> for cobble::model::trial_condition::Overrides {
    fn from(f: TrialConditionFlags) -> Self {
        Self {
            speed_kn: f.speed_kn,
            hs_m: f.hs,
            tp_s: f.tp,
        }
    }
}

#[derive(Debug, Args)]
pub struct ConditionFlags {
    /// Speed (default: the craft file's [operation]).
    #[arg(long, value_name = "KN", value_parser = parse_non_negative)]
    pub speed_kn: Option<f64>,
    /// Significant wave height (default: the craft file's [sea]); 0 for calm water.
    #[arg(long, value_name = "M", value_parser = parse_non_negative)]
    pub hs: Option<f64>,
    /// Peak period (default: the craft file's [sea]).
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub tp: Option<f64>,
    /// Sea spectrum: pm (Pierson–Moskowitz/ITTC) or jonswap.
    #[arg(long, value_parser = parse_spectrum)]
    pub spectrum: Option<SpectrumKind>,
}

impl ConditionFlags {
    pub fn into_args(self) -> ConditionArgs {
        ConditionArgs {
            speed_kn: self.speed_kn,
            hs: self.hs,
            tp: self.tp,
            spectrum: self.spectrum,
        }
    }
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Craft file (cobble-craft/1 TOML).
    #[arg(long, value_name = "CRAFT.toml")]
    pub craft: PathBuf,
    /// Take channels, positions and prefilters from this trial (log or MANIFEST.toml#NAME).
    #[arg(
        long,
        value_name = "TRIAL",
        visible_alias = "channels-from",
        conflicts_with = "like"
    )]
    pub trial: Option<String>,
    /// Like --trial, and on the frequency bins `cobble spectra TRIAL` writes (0 Hz left out),
    /// in its pair order, so that the two tables join on (x, y, freq_hz).
    #[arg(long, value_name = "TRIAL")]
    pub like: Option<String>,
    /// With --like: the nperseg of the spectra to match.
    #[arg(long, value_name = "SAMPLES", default_value_t = 512, requires = "like")]
    pub nperseg: usize,
    #[command(flatten)]
    pub condition: ConditionFlags,
    /// Lowest encounter frequency.
    #[arg(long, value_name = "HZ", default_value_t = 0.1, value_parser = parse_positive)]
    pub fmin: f64,
    /// Highest encounter frequency (default: 20 Hz; with --like, the trial's Nyquist frequency).
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    pub fmax: Option<f64>,
    /// Frequency step.
    #[arg(long, value_name = "HZ", default_value_t = 0.01, value_parser = parse_positive)]
    pub df: f64,
    /// Write transfer functions per metre of wave (channel,freq_hz,re,im,abs,deg,unit).
    #[arg(long)]
    pub rao: bool,
    /// Integrate the nonlinear time-domain model instead and write the sensors' true signals
    /// as a trial log (.csv, .parquet or .mcap; SI units).
    #[arg(long, conflicts_with_all = ["rao", "like"])]
    pub time_domain: bool,
    /// With --time-domain: duration of the record.
    #[arg(long, value_name = "S", default_value_t = 120.0, value_parser = parse_positive, requires = "time_domain")]
    pub duration_s: f64,
    /// With --time-domain: seed of the sea and flutter realisation (the same as synth's).
    #[arg(long, default_value_t = 1, requires = "time_domain")]
    pub seed: u64,
    /// With --time-domain: sample rate of the log.
    #[arg(long, value_name = "HZ", default_value_t = 100.0, value_parser = parse_positive, requires = "time_domain")]
    pub fs: f64,
    /// With --time-domain: largest integration step (default: 1/|s| of the fastest linear rate,
    /// at most 1/ω of the highest acoustic mode).
    #[arg(long, value_name = "S", value_parser = parse_positive, requires = "time_domain")]
    pub dt_s: Option<f64>,
    /// Change a craft parameter by its key path (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    /// Output table, .csv or .parquet (a log with --time-domain).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Craft file (cobble-craft/1 TOML).
    #[arg(long, value_name = "CRAFT.toml")]
    pub craft: PathBuf,
    #[command(flatten)]
    pub condition: ConditionFlags,
    /// Duration of the record.
    #[arg(long, value_name = "S", default_value_t = 120.0, value_parser = parse_positive)]
    pub duration_s: f64,
    /// Seed of every random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Change a craft parameter by its key path, e.g. --set bag.dvc_dpc=6e-4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    /// Take channels, positions and prefilters from this trial.
    #[arg(long, value_name = "TRIAL")]
    pub trial: Option<String>,
    /// Trial name written in the metadata.
    #[arg(long)]
    pub name: Option<String>,
    /// The model behind the recording chain: linear (frequency domain) or nonlinear (time domain).
    #[arg(long, default_value = "linear", value_parser = parse_engine)]
    pub engine: Engine,
    /// With --engine nonlinear: largest integration step.
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub dt_s: Option<f64>,
    /// Output log: .csv, .parquet or .mcap.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Trial manifest (trials.toml).
    #[arg(value_name = "MANIFEST.toml", required_unless_present = "merge")]
    pub manifest: Option<PathBuf>,
    /// Report folder (replaced as a whole; must be absent, empty or an earlier report).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Craft file for every trial (default: each entry's craft_file).
    #[arg(long, value_name = "CRAFT.toml")]
    pub craft: Option<PathBuf>,
    /// Calibrate every trial that has a craft file (rtf objective, 2 starts).
    #[arg(long)]
    pub fit: bool,
    /// Free parameters of --fit, comma-separated (default by seal type).
    #[arg(long, value_name = "KEY,…", value_delimiter = ',', requires = "fit")]
    pub free: Option<Vec<String>>,
    /// Trials processed in parallel (0: one per core; never more than the trials).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// A partial report of share K of N (trial i of the manifest is in share i mod N + 1),
    /// for array jobs; join the N parts with --merge.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    pub shard: Option<cobble::app::report::Shard>,
    /// Merge the partial reports (made by --shard) in these folders into one report.
    #[arg(
        long,
        value_name = "DIR",
        num_args = 1..,
        conflicts_with_all = ["manifest", "craft", "fit", "nperseg", "segment_s", "noverlap", "window"]
    )]
    pub merge: Option<Vec<PathBuf>>,
    /// Channels every trial leaves out and renames (after the manifest's own).
    #[command(flatten)]
    pub select: SelectFlags,
    /// The estimator of every trial's spectra, its figures, resonances and fit.
    #[command(flatten)]
    pub estimator: EstimatorFlags,
}

#[derive(Debug, Args)]
pub struct FitArgs {
    /// Log file or MANIFEST.toml#NAME (several with --joint).
    #[arg(value_name = "TRIAL", required = true, num_args = 1..)]
    pub trials: Vec<String>,
    /// Fit several trials of one craft together: craft parameters shared, `sea.*` per trial.
    #[arg(long)]
    pub joint: bool,
    /// Craft file (starting values and fixed parameters).
    #[arg(long, value_name = "CRAFT.toml")]
    pub craft: PathBuf,
    /// Free parameters by key path, comma-separated (default: the seal type's, as `report --fit`).
    #[arg(long, value_name = "KEY,…", value_delimiter = ',', long_help = free_help())]
    pub free: Vec<String>,
    /// Bounds NAME=LO:HI (default: half and twice the craft value).
    #[arg(long = "bound", value_name = "NAME=LO:HI", value_parser = parse_bound)]
    pub bounds: Vec<(String, f64, f64)>,
    /// Objective: rtf (relative transfer functions, no wave data needed) or psd (log
    /// auto-spectra, which also fit the sea state: free sea.hs, sea.tp).
    #[arg(long, default_value = "rtf", value_parser = parse_objective)]
    pub objective: cobble::app::fit::Objective,
    /// Fit band LO:HI.
    #[arg(long, value_name = "LO:HI", default_value = "0.5:12", value_parser = parse_band)]
    pub band: (f64, f64),
    /// Pairs X:Y (reference first), comma-separated (default: every channel against p_aft).
    #[arg(long, value_name = "X:Y,…", value_delimiter = ',', value_parser = parse_pair)]
    pub pairs: Option<Vec<(String, String)>>,
    /// Number of starts.
    #[arg(long, default_value_t = 3)]
    pub starts: usize,
    #[command(flatten)]
    pub condition: TrialConditionFlags,
    /// rtf: the sea state, which the describing functions depend on. estimate: a psd sub-fit of
    /// sea.hs and sea.tp to the trial's auto-spectra, its uncertainty carried into the
    /// intervals (a stated calm, Hs 0, is held); given: the condition as given, taken as exact.
    #[arg(long, default_value = "estimate", value_parser = parse_sea_mode)]
    pub sea: cobble::app::fit::SeaMode,
    /// Held-out trials (log files or MANIFEST.toml#NAME, comma-separated): each is predicted
    /// with the fitted parameters at its own metadata's speed and sea (the sea estimated from
    /// its auto-spectra when the fit estimates it), and its χ²/dof per channel goes to the
    /// terminal, fit.json and validate_TRIAL.png/svg. Nothing is fitted to them.
    #[arg(long, value_name = "TRIAL,…", value_delimiter = ',')]
    pub validate: Vec<String>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub read: ReadFlags,
    #[command(flatten)]
    pub estimator: EstimatorFlags,
}

/// The long help of `fit --free`: the sensible free parameters of each seal type
/// ([`cobble::fit::free_choices`]), the defaults marked.
fn free_help() -> String {
    let mut s = String::from(
        "Free parameters by key path, comma-separated (e.g. bag.dvc_dpc,mass.pitch_inertia). \
Without --free, the defaults of the craft's seal type, which `report --fit` frees too. Any numeric \
craft key works; these are the ones the data inform:\n",
    );
    for seal in ["bag", "panel"] {
        s.push_str(&format!("\n{seal} craft:\n"));
        for (key, what) in cobble::fit::free_choices(seal) {
            s.push_str(&format!("  {key:<34} {what}\n"));
        }
    }
    s
}

/// A finite number > 0 (a rate, a frequency, a duration).
pub fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a positive finite number, found '{s}'")),
    }
}

/// A finite number ≥ 0 (a speed, a wave height).
pub fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("expected a finite number ≥ 0, found '{s}'")),
    }
}

pub fn parse_bound(s: &str) -> Result<(String, f64, f64), String> {
    let (k, r) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=LO:HI, found '{s}'"))?;
    let (lo, hi) = parse_band(r)?;
    Ok((k.to_string(), lo, hi))
}

pub fn parse_band(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("expected LO:HI, found '{s}'"))?;
    let p = |x: &str| match x.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{x}' is not a finite number")),
    };
    Ok((p(a)?, p(b)?))
}

pub fn parse_set(s: &str) -> Result<(String, f64), String> {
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

pub fn parse_spectrum(s: &str) -> Result<SpectrumKind, String> {
    match s.to_ascii_lowercase().as_str() {
        "pm" | "ittc" | "pierson-moskowitz" => Ok(SpectrumKind::Pm),
        "jonswap" => Ok(SpectrumKind::Jonswap),
        _ => Err(format!("expected pm or jonswap, found '{s}'")),
    }
}

#[derive(Debug, Args)]
pub struct SpectraArgs {
    /// Log file or MANIFEST.toml#NAME.
    #[arg(value_name = "TRIAL")]
    pub trial: String,
    /// Channels to analyse, comma-separated (default: all).
    #[arg(long, value_name = "A,B,…", value_delimiter = ',')]
    pub channels: Option<Vec<String>>,
    /// Cross pairs x:y, comma-separated (default: every pair of the channels).
    #[arg(long, value_name = "X:Y,…", value_delimiter = ',', value_parser = parse_pair)]
    pub pairs: Option<Vec<(String, String)>>,
    /// Samples per segment.
    #[arg(long, value_name = "SAMPLES", default_value_t = 512)]
    pub nperseg: usize,
    /// Segment length in seconds instead of --nperseg: rounded to whole samples at the log's
    /// rate, the result printed (the bin spacing is 1/SECONDS).
    #[arg(long, value_name = "SECONDS", conflicts_with = "nperseg", value_parser = parse_positive)]
    pub segment_s: Option<f64>,
    /// Overlap between segments (default: nperseg/2).
    #[arg(long, value_name = "SAMPLES")]
    pub noverlap: Option<usize>,
    /// FFT length ≥ nperseg, zero-padded (default: nperseg).
    #[arg(long, value_name = "SAMPLES")]
    pub nfft: Option<usize>,
    /// Window, scipy's names (periodic, as scipy's spectral functions): hann, hamming, blackman,
    /// boxcar, tukey[:ALPHA], bartlett, triang, flattop, nuttall, blackmanharris, kaiser:BETA,
    /// gaussian:STD (samples), cosine, parzen, bohman.
    #[arg(long, default_value = "hann", value_parser = parse_window)]
    pub window: Window,
    /// Per-segment detrend: constant, linear or none.
    #[arg(long, default_value = "constant", value_parser = parse_detrend)]
    pub detrend: Detrend,
    /// density (unit²/Hz) or spectrum (unit²).
    #[arg(long, default_value = "density", value_parser = parse_scaling)]
    pub scaling: Scaling,
    /// Segment average: mean or median (scipy's median bias applied).
    #[arg(long, default_value = "mean", value_parser = parse_average)]
    pub average: Average,
    /// Divide out each channel's analog prefilter (thesis chain, 4th order 40 Hz, when the log
    /// gives none); refused above 0.8 × Nyquist.
    #[arg(long)]
    pub correct_prefilter: bool,
    /// Highest frequency written.
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    pub fmax: Option<f64>,
    #[command(flatten)]
    pub read: ReadFlags,
    /// Print a JSON summary (per-channel statistics and spectral peaks) to stdout.
    #[arg(long)]
    pub json: bool,
    /// Add the columns dof, ci_lo, ci_hi (χ² 95 % interval of auto-spectra), phase_unwrapped_deg
    /// and coherence_sig (95 % significance level of the coherence).
    #[arg(long)]
    pub stats: bool,
    /// Write channels of this unit's quantity in it (repeatable: --unit mmWc --unit g); others
    /// in SI. Pa, kPa, mbar, mmWc, m/s^2, g, m, mm, rad, deg.
    #[arg(long = "unit", value_name = "UNIT", value_parser = parse_unit)]
    pub units: Vec<cobble::units::Unit>,
    /// Output table, .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

pub fn parse_unit(s: &str) -> Result<cobble::units::Unit, String> {
    cobble::units::Unit::parse(s).ok_or_else(|| {
        format!(
            "unknown unit '{s}'; expected one of {}",
            cobble::units::Unit::accepted_list()
        )
    })
}

pub fn parse_pair(s: &str) -> Result<(String, String), String> {
    match s.split_once(':') {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(format!("expected X:Y, found '{s}'")),
    }
}

pub fn parse_window(s: &str) -> Result<Window, String> {
    s.parse()
}

pub fn parse_gaps(s: &str) -> Result<cobble::ingest::GapPolicy, String> {
    s.parse()
}

pub fn parse_detrend(s: &str) -> Result<Detrend, String> {
    s.parse()
}

pub fn parse_scaling(s: &str) -> Result<Scaling, String> {
    s.parse()
}

pub fn parse_average(s: &str) -> Result<Average, String> {
    s.parse()
}

pub fn parse_overlay_kind(s: &str) -> Result<cobble::app::figures::OverlayKind, String> {
    s.parse()
}

pub fn parse_sea_mode(s: &str) -> Result<cobble::app::fit::SeaMode, String> {
    s.parse()
}

pub fn parse_objective(s: &str) -> Result<cobble::app::fit::Objective, String> {
    s.parse()
}

pub fn parse_engine(s: &str) -> Result<Engine, String> {
    s.parse()
}
