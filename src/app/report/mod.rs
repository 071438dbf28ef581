//! `cobble report`: the whole pipeline over every trial of a manifest, in parallel, into one
//! static report. A failing trial does not stop the batch; the report is written into a temporary
//! folder beside the target and renamed into place at the end, so an interrupted run never leaves
//! half a report where a good one was.
//!
//! A report may also be made in parts on several machines: `--shard K/N` (or, from Python, a
//! list of trials) makes a partial report of a deterministic share of the manifest with the
//! records it holds in `part.cbor` ([`share`]); `--merge` makes one report of the parts
//! ([`merge`]), equal to the report of the whole manifest.

mod loo;
pub mod merge;
mod progress;
pub mod share;
mod trial;

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::craft::Craft;
use crate::ingest::Manifest;
use crate::report::analysis::RESONANCE_BAND_HZ;
use crate::report::{
    html, page_name, summary, InputFile, Provenance, Report, Settings, TrialRecord,
};

use super::Error;
use progress::Progress;
pub use share::{Shard, Share};

/// What `cobble report` is asked to do.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The trial manifest.
    pub manifest: PathBuf,
    /// The report folder (replaced as a whole at the end).
    pub out: PathBuf,
    /// A craft file for every trial (default: each entry's `craft_file`).
    pub craft: Option<PathBuf>,
    /// Calibrate each trial that has a craft file.
    pub fit: bool,
    /// Free parameters of the calibration (default by seal type, [`crate::fit::default_free`]).
    pub free: Option<Vec<String>>,
    /// Parallel jobs (0: one per core).
    pub jobs: usize,
    /// The command line, for the provenance.
    pub command: String,
    /// The trials to process: all, or a share for a partial report.
    pub share: Share,
    /// No progress on stderr (a task of a larger batch, whose driver shows the progress).
    pub quiet: bool,
    /// Channels every trial leaves out and renames, after the manifest's `exclude` and
    /// `rename` (`--exclude`, `--rename`).
    pub select: crate::ingest::Selection,
    /// The estimator of every trial's spectra, figures, resonances and fit (`--nperseg` or
    /// `--segment-s`, `--noverlap`, `--window`), at each trial's rate.
    pub estimator: crate::spectral::Segmenting,
}

/// How a report run went.
#[derive(Debug)]
pub struct ReportOutcome {
    /// Trials in the report.
    pub trials: usize,
    /// Failed trials with the reason.
    pub failed: Vec<(String, String)>,
    /// Calibrated trials whose fit verdict is not `ok`, with the verdict.
    pub unreliable: Vec<(String, String)>,
    /// The report folder.
    pub out: PathBuf,
}

impl super::Outcome for ReportOutcome {
    /// [`super::EXIT_BATCH_FAILURES`] when a trial failed (the batch went on), else 0.
    fn exit_code(&self) -> u8 {
        super::batch_code(&self.failed)
    }
}

impl std::fmt::Display for ReportOutcome {
    /// What the CLI prints at the end of a run: where the report is, each unreliable fit, each
    /// failed trial with its reason and the list of failures (control characters of names and
    /// reasons escaped).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::text::escape_controls as esc;
        writeln!(
            f,
            "report of {} trials in {}",
            self.trials,
            self.out.join("index.html").display()
        )?;
        for (name, verdict) in &self.unreliable {
            writeln!(f, "cobble: trial {}: {}", esc(name), esc(verdict))?;
        }
        if self.failed.is_empty() {
            return Ok(());
        }
        for (name, why) in &self.failed {
            writeln!(f, "cobble: trial {} failed: {}", esc(name), esc(why))?;
        }
        let names: Vec<&str> = self.failed.iter().map(|f| f.0.as_str()).collect();
        writeln!(
            f,
            "cobble: {} of {} trials failed: {}",
            self.failed.len(),
            self.trials,
            names.join(", ")
        )
    }
}

/// The fit band of report calibrations [Hz].
const FIT_BAND_HZ: (f64, f64) = (0.5, 12.0);
/// Upper end of the report figures' frequency axis [Hz].
const FIGURE_FMAX_HZ: f64 = 12.0;

/// Runs the report (of the whole manifest, or of a share of it).
pub fn run(opts: &ReportOptions) -> Result<ReportOutcome, Error> {
    let manifest = Manifest::load(&opts.manifest)?;
    if manifest.trials.is_empty() {
        return Err(Error::Usage(format!(
            "{}: the manifest lists no trials",
            opts.manifest.display()
        )));
    }
    let picked = opts.share.pick(&manifest)?;
    let old_files = crate::output::check_report_folder(&opts.out)?;
    if let Some(c) = &opts.craft {
        Craft::load(c)?;
    }
    let manifest_file = InputFile::of(&opts.manifest)
        .map_err(|e| crate::ingest::IngestError::io(&opts.manifest, e))?;
    let tmp = crate::atomic::temp_dir_beside(&opts.out)?;
    let jobs = effective_jobs(opts.jobs, picked.len());
    let settings = Settings {
        command: opts.command.clone(),
        jobs,
        fit: opts.fit,
        free: opts.free.clone(),
        craft: opts.craft.as_ref().map(|c| c.display().to_string()),
        estimator: opts.estimator.clone(),
        resonance_band_hz: RESONANCE_BAND_HZ,
        fit_band_hz: FIT_BAND_HZ,
        share: opts.share.label(&manifest),
    };
    let names: Vec<&str> = manifest.trials.iter().map(|e| e.name.as_str()).collect();
    let pages = unique_pages(&names);
    let progress = Progress::new(picked.len(), opts.quiet);
    let pool = pool(jobs)?;
    let mut trials: Vec<TrialRecord> = pool.install(|| {
        picked
            .par_iter()
            .map(|&i| {
                let entry = &manifest.trials[i];
                let r = trial::process(&manifest, entry, &pages[i], tmp.path(), opts);
                progress.done(&r);
                r
            })
            .collect()
    });
    progress.finish();
    let whole = matches!(opts.share, Share::All);
    if opts.fit && whole {
        pool.install(|| loo::leave_one_out(&manifest, &mut trials, opts));
    }
    let report = Report {
        provenance: Provenance::new(manifest_file, settings),
        trials,
    };
    write_report(&report, tmp.path())?;
    if !whole {
        share::write_part(&report, &manifest, &picked, tmp.path())?;
    }
    finish(tmp, &opts.out, &old_files, &report)
}

/// Marks the finished report in `tmp`, moves it to `out` in place of what was there (the
/// files `old_files` of an earlier report) and says how the run went.
fn finish(
    tmp: crate::atomic::TempDir,
    out: &Path,
    old_files: &[String],
    report: &Report,
) -> Result<ReportOutcome, Error> {
    crate::output::mark_report_folder(tmp.path())?;
    let dir = tmp.keep();
    if let Err(e) = crate::output::replace_report_folder(&dir, out, old_files) {
        let _ = std::fs::remove_dir_all(&dir);
        return Err(e.into());
    }
    Ok(ReportOutcome {
        trials: report.trials.len(),
        failed: report
            .trials
            .iter()
            .filter_map(|t| t.error.clone().map(|e| (t.name.clone(), e)))
            .collect(),
        unreliable: report
            .trials
            .iter()
            .filter_map(|t| t.fit.as_ref().map(|f| (t, f)))
            .filter(|(_, f)| !f.verdict.is_ok())
            .map(|(t, f)| (t.name.clone(), f.verdict.to_string()))
            .collect(),
        out: out.to_path_buf(),
    })
}

/// A thread pool of `jobs` workers.
fn pool(jobs: usize) -> Result<rayon::ThreadPool, Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::Internal(e.to_string()))
}

/// The worker count: `jobs` (0: one per core), never more than the trials.
fn effective_jobs(jobs: usize, trials: usize) -> usize {
    let jobs = if jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        jobs
    };
    jobs.clamp(1, trials.max(1))
}

/// Folder names for the trial pages of the manifest's trials `names`, unique even when two
/// names sanitise alike. A shard names its pages from the whole manifest, so every trial's
/// page has the same folder in a part and in the whole report.
fn unique_pages(names: &[&str]) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    names
        .iter()
        .map(|name| {
            let base = page_name(name);
            let mut p = base.clone();
            let mut k = 2;
            while !seen.insert(p.clone()) {
                p = format!("{base}-{k}");
                k += 1;
            }
            p
        })
        .collect()
}

fn write_report(report: &Report, dir: &Path) -> Result<(), Error> {
    let cols = summary::columns(&report.trials);
    let write_text = |name: &str, text: &str| {
        crate::atomic::write_atomic(&dir.join(name), |w| {
            std::io::Write::write_all(w, text.as_bytes())
        })
    };
    for t in &report.trials {
        let page = html::trial_page(t, &report.provenance);
        write_text(&format!("{}/index.html", t.page), &page)?;
    }
    write_text("index.html", &html::index(report, &cols))?;
    crate::atomic::write_atomic(&dir.join("summary.csv"), |w| summary::write_csv(&cols, w))?;
    crate::atomic::write_atomic(&dir.join("summary.parquet"), |w| {
        summary::write_parquet(&cols, w)
    })?;
    // the same rows as a dataset partitioned by craft, for DuckDB, Spark, polars, pyarrow
    for (part, cols) in summary::by_craft(&cols) {
        let folder = dir.join("summary").join(part);
        std::fs::create_dir_all(&folder).map_err(|e| crate::atomic::WriteError::new(&folder, e))?;
        let path = folder.join("part-0.parquet");
        crate::atomic::write_atomic(&path, |w| summary::write_parquet(&cols, w))?;
    }
    let json = serde_json::to_string_pretty(report).map_err(|e| Error::Internal(e.to_string()))?;
    write_text("report.json", &json)?;
    Ok(())
}
