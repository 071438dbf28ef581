//! Batch reports: what a report holds per trial ([`TrialRecord`]), the trial analysis
//! ([`analysis`]: statistics, resonances, ISO 2631-1 comfort), the summary table ([`summary`]:
//! HTML, CSV, Parquet) and the static HTML pages ([`html`]). The batch itself (parallel trials,
//! progress, the temporary folder renamed into place) is the `report` command's.
//!
//! Fed by `ingest`, `spectral`, `fit` and `plot`; the last stage of the pipeline.

pub mod analysis;
pub mod html;
pub mod summary;

use std::io::Read;
use std::path::Path;

use sha2::{Digest, Sha256};

use crate::fit::Estimate;
use crate::spectral::WelchConfig;
use crate::trial::Metadata;

pub use analysis::Analysis;

/// An input file as the provenance records it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct InputFile {
    /// The path as given (resolved against the manifest's folder).
    pub path: String,
    /// SHA-256 of the contents, lower-case hex.
    pub sha256: String,
    /// Size [bytes].
    pub bytes: u64,
}

impl InputFile {
    /// Hashes `path`.
    pub fn of(path: &Path) -> std::io::Result<InputFile> {
        let mut f = std::fs::File::open(path)?;
        let mut h = Sha256::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut bytes = 0u64;
        loop {
            let n = f.read(&mut buf)?;
            if n == 0 {
                break;
            }
            h.update(&buf[..n]);
            bytes += n as u64;
        }
        let sha256 = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        Ok(InputFile {
            path: path.display().to_string(),
            sha256,
            bytes,
        })
    }
}

/// A figure of a trial page.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Figure {
    /// File name, relative to the trial's page.
    pub file: String,
    /// What it shows.
    pub caption: String,
}

/// The model's resonances (`cobble modes`) of a craft at a trial's condition, beside the
/// measured modes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ModelModes {
    /// Which craft: `craft file` or `fitted craft`, with the condition and its sources.
    pub source: String,
    /// The roots up to 20 Hz.
    pub roots: Vec<crate::model::modes::Root>,
}

/// The calibration of one trial, as the report shows it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FitSummary {
    /// Objective (`rtf`).
    pub objective: String,
    /// Fit band [Hz].
    pub band_hz: (f64, f64),
    /// The fitted parameters with their 95 % intervals and flags.
    pub parameters: Vec<Estimate>,
    /// Correlation matrix, in the order of `parameters`.
    pub correlation: Vec<Vec<f64>>,
    /// χ²/dof at the optimum.
    pub chi2_per_dof: f64,
    /// Starts tried and how many reached the best.
    pub starts: (usize, usize),
    /// `ok`, or why the fit cannot be trusted.
    pub verdict: crate::fit::Verdict,
    /// The speed and sea the fit used, with where each came from.
    pub condition: Option<crate::model::trial_condition::TrialCondition>,
    /// This trial predicted from the other trials of its craft in the manifest (none: no
    /// other calibrated trial of the craft with an `ok` verdict).
    pub leave_one_out: Option<LeaveOneOut>,
}

/// A leave-one-out prediction: the trial's data against the model of the craft with the
/// parameters pooled from the other trials' fits (inverse-variance weighted by their
/// misfit-aware standard errors), nothing fitted to this trial but its sea.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct LeaveOneOut {
    /// χ²/dof of this trial's residuals at the pooled parameters (none: the prediction
    /// failed, see `error`).
    pub chi2_per_dof: Option<f64>,
    /// Whether it holds (χ²/dof at most the gross-misfit threshold).
    pub ok: bool,
    /// The trials pooled.
    pub pooled_from: Vec<String>,
    /// The pooled values (key path, value).
    pub values: Vec<(String, f64)>,
    /// Why the prediction failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Everything a report holds about one trial. A failed trial keeps its name and the reason.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct TrialRecord {
    /// Manifest entry name.
    pub name: String,
    /// The folder of its page inside the report (a file-system safe form of the name).
    pub page: String,
    /// The log.
    pub log: Option<InputFile>,
    /// The craft file used for the model stages, if any.
    pub craft_file: Option<InputFile>,
    /// Metadata of the trial.
    pub metadata: Option<Metadata>,
    /// Sample rate [Hz].
    pub fs_hz: Option<f64>,
    /// Duration [s].
    pub duration_s: Option<f64>,
    /// Samples per channel.
    pub n_samples: Option<usize>,
    /// The Welch settings of the spectra and figures.
    pub welch: Option<WelchConfig>,
    /// Statistics, resonances, comfort.
    pub analysis: Option<Analysis>,
    /// The model's modes at the trial's condition: the craft file's and, after a fit, the
    /// fitted craft's.
    pub model_modes: Vec<ModelModes>,
    /// Why the model's modes are missing, when a craft was given.
    pub model_modes_note: Option<String>,
    /// Chapter 2-style figures.
    pub figures: Vec<Figure>,
    /// The calibration, when asked for and possible.
    pub fit: Option<FitSummary>,
    /// Why there is no calibration, when one was asked for.
    pub fit_note: Option<String>,
    /// Model-over-measurement figures after the fit.
    pub overlays: Vec<Figure>,
    /// Why the trial failed (the batch went on).
    pub error: Option<String>,
    /// Wall time of this trial [s].
    pub elapsed_s: f64,
}

impl TrialRecord {
    /// The record of the trial `name` (page folder `page`) before anything is known of it.
    pub fn new(name: &str, page: &str) -> TrialRecord {
        TrialRecord {
            name: name.to_string(),
            page: page.to_string(),
            log: None,
            craft_file: None,
            metadata: None,
            fs_hz: None,
            duration_s: None,
            n_samples: None,
            welch: None,
            analysis: None,
            model_modes: Vec::new(),
            model_modes_note: None,
            figures: Vec::new(),
            fit: None,
            fit_note: None,
            overlays: Vec::new(),
            error: None,
            elapsed_s: 0.0,
        }
    }

    /// `failed`, `fit unreliable: reasons` (a calibration whose verdict is not `ok`), or `ok`.
    pub fn status(&self) -> String {
        match (&self.error, &self.fit) {
            (Some(_), _) => "failed".into(),
            (None, Some(f)) if !f.verdict.is_ok() => f.verdict.to_string(),
            _ => "ok".into(),
        }
    }
}

/// The settings of a report run, recorded in `report.json` and on every page.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// The command line that made the report.
    pub command: String,
    /// Parallel jobs.
    pub jobs: usize,
    /// Whether trials were calibrated.
    pub fit: bool,
    /// Free parameters of the calibration (by seal type when not given).
    pub free: Option<Vec<String>>,
    /// Craft file forced for every trial, if any.
    pub craft: Option<String>,
    /// The estimator asked for (`--nperseg` or `--segment-s`, `--noverlap`, `--window`); what
    /// is not asked is cobble's default (Hann, 512 samples, half overlap, constant detrend,
    /// density). Each trial's settings in force are its record's `welch`.
    #[serde(default)]
    pub estimator: crate::spectral::Segmenting,
    /// Band of the resonance search [Hz].
    pub resonance_band_hz: (f64, f64),
    /// Fit band [Hz].
    pub fit_band_hz: (f64, f64),
    /// The share of the manifest this report holds (`shard 2/3`, `trials t4, t9`), when it
    /// is a part of a report (`report --shard`); none for a whole or merged report.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub share: Option<String>,
}

impl Settings {
    /// The settings that decide a report's numbers: all but the command, the job count and
    /// the share. Parts made with equal settings may be merged.
    pub fn same_analysis(&self, other: &Settings) -> bool {
        self.fit == other.fit
            && self.free == other.free
            && self.craft == other.craft
            && self.estimator == other.estimator
            && self.resonance_band_hz == other.resonance_band_hz
            && self.fit_band_hz == other.fit_band_hz
    }
}

/// A part of a merged report, as its provenance records it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MergedPart {
    /// The part's folder, as given to `--merge`.
    pub folder: String,
    /// Its share of the manifest.
    pub share: String,
    /// The command that made it.
    pub command: String,
    /// Trials in it.
    pub trials: usize,
}

/// Where a report came from.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// cobble's version.
    pub cobble_version: String,
    /// The git commit cobble was built from (with `-dirty` for uncommitted changes), if known.
    pub git_commit: Option<String>,
    /// The manifest.
    pub manifest: InputFile,
    /// The analysis settings every trial was analysed with.
    pub settings: Settings,
    /// When the report was made [s since 1970, UTC].
    pub created_unix_s: u64,
    /// The parts a merged report was made from (`report --merge`); empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<MergedPart>,
}

impl Provenance {
    /// Provenance for a run over `manifest` now.
    pub fn new(manifest: InputFile, settings: Settings) -> Provenance {
        let commit = env!("COBBLE_GIT_COMMIT");
        Provenance {
            cobble_version: env!("CARGO_PKG_VERSION").into(),
            git_commit: (!commit.is_empty()).then(|| commit.to_string()),
            manifest,
            settings,
            created_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            merged_from: Vec::new(),
        }
    }
}

/// The whole report as `report.json` holds it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Report {
    /// Where the report came from: build, inputs and their SHA-256, command.
    pub provenance: Provenance,
    /// Trials in manifest order.
    pub trials: Vec<TrialRecord>,
}

/// Names at the top of a report folder that a trial's folder may not take.
const RESERVED_PAGES: [&str; 8] = [
    "index.html",
    "report.json",
    "summary.csv",
    "summary.parquet",
    "summary",
    "part.cbor",
    "con",
    "nul",
];

/// The longest page name kept whole; longer names are cut and get a stable hash suffix.
const MAX_PAGE_NAME: usize = 64;

/// A file-system safe folder name for a trial: ASCII letters, digits, `-`, `_` and `.` kept,
/// anything else `_`; a leading dot too. A name a report file uses (`index.html`,
/// `report.json`, …) gets a `trial_` prefix; a name longer than 64 characters is cut to 55 and
/// given `-` and 8 hex digits of its SHA-256, so distinct long names stay distinct and stable.
pub fn page_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with('.') {
        s.insert(0, '_');
    }
    if RESERVED_PAGES.contains(&s.to_ascii_lowercase().as_str()) {
        s.insert_str(0, "trial_");
    }
    if s.len() > MAX_PAGE_NAME {
        let hash = Sha256::digest(name.as_bytes());
        let hex: String = hash[..4].iter().map(|b| format!("{b:02x}")).collect();
        s.truncate(MAX_PAGE_NAME - 9);
        s = format!("{s}-{hex}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_string() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("abc");
        std::fs::write(&p, b"abc").unwrap();
        let f = InputFile::of(&p).unwrap();
        // FIPS 180-2 example
        assert_eq!(
            f.sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(f.bytes, 3);
    }

    #[test]
    fn page_names_are_safe() {
        assert_eq!(page_name("bag 45kn/run#2"), "bag_45kn_run_2");
        assert_eq!(page_name("..x"), "_..x");
        assert_eq!(page_name("cal_bag_01"), "cal_bag_01");
        assert_eq!(page_name("index.html"), "trial_index.html");
        assert_eq!(page_name("Report.JSON"), "trial_Report.JSON");
        let long_a = "a".repeat(5000);
        let long_b = format!("{}b", "a".repeat(4999));
        let (pa, pb) = (page_name(&long_a), page_name(&long_b));
        assert_eq!(pa.len(), 64);
        assert_ne!(pa, pb);
        assert_eq!(pa, page_name(&long_a), "stable");
    }
}
