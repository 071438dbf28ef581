//! `cobble report`: the whole pipeline over every trial of a manifest, in parallel, into one
//! static report. A failing trial does not stop the batch; the report is written into a temporary
//! folder beside the target and renamed into place at the end, so an interrupted run never leaves
//! half a report where a good one was.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::craft::Craft;
use crate::ingest::stream::TrialStream;
use crate::ingest::{Manifest, ManifestEntry, TrialRef};
use crate::plot::catalogue::Kind;
use crate::plot::chapter2::{kind_chart, TrialSpectra};
use crate::report::analysis::{Analyser, RESONANCE_BAND_HZ};
use crate::report::{
    html, page_name, summary, Figure, FitSummary, InputFile, LeaveOneOut, Provenance, Report,
    Settings, TrialRecord,
};
use crate::spectral::WelchConfig;

use super::fit::FitOptions;
use super::Error;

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
}

/// How a report run went.
#[derive(Debug)]
pub struct ReportOutcome {
    /// Trials in the manifest.
    pub trials: usize,
    /// Failed trials with the reason.
    pub failed: Vec<(String, String)>,
    /// Calibrated trials whose fit verdict is not `ok`, with the verdict.
    pub unreliable: Vec<(String, String)>,
    /// The report folder.
    pub out: PathBuf,
}

/// The fit band of report calibrations [Hz].
const FIT_BAND_HZ: (f64, f64) = (0.5, 12.0);
/// Upper end of the report figures' frequency axis [Hz].
const FIGURE_FMAX_HZ: f64 = 12.0;

/// Runs the report.
pub fn run(opts: &ReportOptions) -> Result<ReportOutcome, Error> {
    let manifest = Manifest::load(&opts.manifest)?;
    if manifest.trials.is_empty() {
        return Err(Error::Usage(format!(
            "{}: the manifest lists no trials",
            opts.manifest.display()
        )));
    }
    let old_files = crate::output::check_report_folder(&opts.out)?;
    if let Some(c) = &opts.craft {
        Craft::load(c)?;
    }
    let manifest_file = InputFile::of(&opts.manifest)
        .map_err(|e| crate::ingest::IngestError::io(&opts.manifest, e))?;
    let tmp = crate::atomic::temp_dir_beside(&opts.out)?;
    let jobs = effective_jobs(opts.jobs, manifest.trials.len());
    let settings = Settings {
        command: opts.command.clone(),
        jobs,
        fit: opts.fit,
        free: opts.free.clone(),
        craft: opts.craft.as_ref().map(|c| c.display().to_string()),
        nperseg: WelchConfig::new(100.0).nperseg,
        resonance_band_hz: RESONANCE_BAND_HZ,
        fit_band_hz: FIT_BAND_HZ,
    };
    let pages = unique_pages(&manifest.trials);
    let n = manifest.trials.len();
    let progress = Progress::new(n);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::Internal(e.to_string()))?;
    let trials: Vec<TrialRecord> = pool.install(|| {
        manifest
            .trials
            .par_iter()
            .zip(pages.par_iter())
            .map(|(entry, page)| {
                let r = process(&manifest, entry, page, tmp.path(), opts);
                progress.done(&r);
                r
            })
            .collect()
    });
    progress.finish();
    let mut trials = trials;
    if opts.fit {
        pool.install(|| leave_one_out(&manifest, &mut trials, opts));
    }
    let report = Report {
        provenance: Provenance::new(manifest_file, settings),
        trials,
    };
    write_report(&report, tmp.path())?;
    crate::output::mark_report_folder(tmp.path())?;
    let dir = tmp.keep();
    if let Err(e) = crate::output::replace_report_folder(&dir, &opts.out, &old_files) {
        let _ = std::fs::remove_dir_all(&dir);
        return Err(e.into());
    }
    Ok(ReportOutcome {
        trials: n,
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
        out: opts.out.clone(),
    })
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

/// Folder names for the trial pages, unique even when two names sanitise alike.
fn unique_pages(entries: &[ManifestEntry]) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    entries
        .iter()
        .map(|e| {
            let base = page_name(&e.name);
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
    let json = serde_json::to_string_pretty(report).map_err(|e| Error::Internal(e.to_string()))?;
    write_text("report.json", &json)?;
    Ok(())
}

/// One trial through the pipeline; never fails: a failure is recorded in the trial's row.
fn process(
    manifest: &Manifest,
    entry: &ManifestEntry,
    page: &str,
    root: &Path,
    opts: &ReportOptions,
) -> TrialRecord {
    let t0 = Instant::now();
    let mut rec = TrialRecord {
        name: entry.name.clone(),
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
    };
    if let Err(e) = fill(manifest, entry, &root.join(page), opts, &mut rec) {
        rec.error = Some(e.to_string());
    }
    rec.elapsed_s = t0.elapsed().as_secs_f64();
    rec
}

fn fill(
    manifest: &Manifest,
    entry: &ManifestEntry,
    dir: &Path,
    opts: &ReportOptions,
    rec: &mut TrialRecord,
) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| crate::atomic::WriteError {
        path: dir.to_path_buf(),
        detail: e.to_string(),
    })?;
    // the log is read twice, block by block, and its samples are not kept (constant memory
    // whatever its length): the first pass validates it and gives its length, rate and
    // moments, which the analysis needs before its first sample
    let log = manifest.log_path(entry);
    let options = manifest.options(entry, None);
    let (trial, n, moments) = super::scan(TrialStream::open(&log, &options)?)?;
    rec.log = InputFile::of(&log).ok();
    rec.metadata = Some(trial.metadata.clone());
    rec.fs_hz = Some(trial.fs_hz);
    rec.duration_s = Some(n as f64 / trial.fs_hz);
    rec.n_samples = Some(n);
    let cfg = WelchConfig::new(trial.fs_hz);
    let mut analyser = Analyser::new(&trial, n, moments, &cfg)?;
    let mut stream = TrialStream::open(&log, &options)?;
    while let Some(block) = stream.next_block()? {
        let cols: Vec<&[f64]> = block.columns.iter().map(Vec::as_slice).collect();
        let starts: Vec<usize> = block.gaps.iter().map(|g| g.index).collect();
        analyser.push(&cols, block.first, &starts)?;
    }
    let (_, again) = stream.finish_head()?;
    if again != n {
        return Err(Error::Usage(format!(
            "{}: the log changed while it was read ({n} samples per channel, then {again})",
            log.display()
        )));
    }
    rec.welch = Some(cfg);
    let craft = craft_path(manifest, entry, opts);
    let band = super::sea_band(&trial, craft.as_deref());
    let (spectra, analysis) = analyser.finish(band)?;
    rec.analysis = Some(analysis);
    if let Some(c) = &craft {
        match Craft::load(c).map_err(|e| e.to_string()).and_then(|k| {
            let (k, cond) = super::craft_at_trial(&k, &trial, &Default::default(), false)
                .map_err(|e| e.to_string())?;
            super::model_modes(&k, format!("craft file at {cond}"), 20.0)
        }) {
            Ok(m) => rec.model_modes.push(m),
            Err(e) => rec.model_modes_note = Some(e),
        }
    }
    let ts = TrialSpectra { trial, spectra };
    rec.figures = figures(&ts, &entry.name, dir)?;
    if let Some(c) = &craft {
        rec.craft_file = InputFile::of(c).ok();
    }
    if !opts.fit {
        return Ok(());
    }
    let Some(craft) = craft else {
        rec.fit_note = Some(
            "not calibrated: the manifest entry names no craft_file and no --craft was given"
                .into(),
        );
        return Ok(());
    };
    let fit_opts = fit_options(manifest, entry, craft, opts, dir)?;
    let done = super::fit::run(&fit_opts).map_err(|e| match e {
        Error::Fit(f) => Error::Usage(format!("calibration: {f}")),
        other => other,
    })?;
    if let Some((_, cond)) = done.conditions.first() {
        match Craft::load(&done.fitted)
            .map_err(|e| e.to_string())
            .and_then(|k| cond.apply(&k))
            .and_then(|k| super::model_modes(&k, format!("fitted craft at {cond}"), 20.0))
        {
            Ok(m) => rec.model_modes.push(m),
            Err(e) => rec.model_modes_note = Some(e),
        }
    }
    let r = &done.result;
    rec.fit = Some(FitSummary {
        objective: "rtf".into(),
        band_hz: FIT_BAND_HZ,
        parameters: r.parameters.clone(),
        correlation: r.correlation.clone(),
        chi2_per_dof: r.chi2_per_dof,
        starts: (r.starts, r.starts_at_best),
        verdict: r.verdict.clone(),
        condition: done.conditions.first().map(|c| c.1),
        leave_one_out: None,
    });
    // only the SVGs go on the page; the PNGs stay beside them for reading offline
    let on_page = |o: &super::figures::OverlayFigure, caption: String| Figure {
        file: o
            .svg
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string(),
        caption,
    };
    for o in &done.rtf_overlays {
        rec.overlays.push(on_page(o, format!(
            "T {}/p_aft, the transfer function the rtf fit fits: measured (Bendat–Piersol 95 % band, bins left out for low coherence as crosses) and the model before and after the fit",
            o.channel
        )));
    }
    let after = done
        .conditions
        .first()
        .map_or_else(String::new, |c| c.1.to_string());
    for o in &done.overlays {
        rec.overlays.push(on_page(
            o,
            format!(
            "{}: measured (95 % interval) and the model before and after the fit (after: {after})",
            o.channel
        ),
        ));
    }
    Ok(())
}

/// The craft file of `entry`: the report's `--craft`, else the entry's own.
fn craft_path(manifest: &Manifest, entry: &ManifestEntry, opts: &ReportOptions) -> Option<PathBuf> {
    opts.craft
        .clone()
        .or_else(|| entry.craft_file.as_ref().map(|c| manifest.dir().join(c)))
}

/// The calibration of `entry` as the report runs it (rtf, the report's band, the sea
/// estimated, the seal type's default free parameters unless `--free`).
fn fit_options(
    manifest: &Manifest,
    entry: &ManifestEntry,
    craft: PathBuf,
    opts: &ReportOptions,
    dir: &Path,
) -> Result<FitOptions, Error> {
    let free = match &opts.free {
        Some(f) => f.clone(),
        None => {
            let c = Craft::load(&craft)?;
            crate::fit::default_free(&c)
                .iter()
                .map(|s| s.to_string())
                .collect()
        }
    };
    Ok(FitOptions {
        trials: vec![TrialRef::Entry {
            manifest: manifest.path.clone(),
            name: entry.name.clone(),
        }],
        craft,
        free,
        bounds: Vec::new(),
        objective: super::fit::Objective::Rtf,
        band: FIT_BAND_HZ,
        pairs: None,
        starts: 2,
        conditions: Default::default(),
        sea: super::fit::SeaMode::Estimate,
        validate: Vec::new(),
        out: dir.to_path_buf(),
    })
}

/// The trials pooled for a leave-one-out prediction and the pooled values (key path, value).
type Pooled = (Vec<String>, Vec<(String, f64)>);

/// The leave-one-out column: each calibrated trial predicted by the inverse-variance pooled
/// estimates of the other trials of the same craft file whose verdicts are `ok`.
fn leave_one_out(manifest: &Manifest, trials: &mut [TrialRecord], opts: &ReportOptions) {
    let crafts: Vec<Option<PathBuf>> = manifest
        .trials
        .iter()
        .map(|e| craft_path(manifest, e, opts))
        .collect();
    let pooled: Vec<Option<Pooled>> = (0..trials.len())
        .map(|i| {
            let fit = trials[i].fit.as_ref()?;
            let others: Vec<usize> = (0..trials.len())
                .filter(|&j| j != i && crafts[j].is_some() && crafts[j] == crafts[i])
                .filter(|&j| trials[j].fit.as_ref().is_some_and(|f| f.verdict.is_ok()))
                .collect();
            if others.is_empty() {
                return None;
            }
            let values = fit
                .parameters
                .iter()
                .map(|p| {
                    let (mut sw, mut swv) = (0.0, 0.0);
                    for &j in &others {
                        let e = trials[j]
                            .fit
                            .as_ref()?
                            .parameters
                            .iter()
                            .find(|e| e.path == p.path)?;
                        let w = e.honest_std_error.powi(-2);
                        if !w.is_finite() {
                            return None;
                        }
                        sw += w;
                        swv += w * e.value;
                    }
                    Some((p.path.clone(), swv / sw))
                })
                .collect::<Option<Vec<_>>>()?;
            Some((
                others.iter().map(|&j| trials[j].name.clone()).collect(),
                values,
            ))
        })
        .collect();
    trials
        .par_iter_mut()
        .zip(manifest.trials.par_iter().zip(crafts.par_iter()))
        .zip(pooled.into_par_iter())
        .for_each(|((rec, (entry, craft)), pooled)| {
            let (Some((from, values)), Some(craft), Some(fit)) = (pooled, craft, rec.fit.as_mut())
            else {
                return;
            };
            let predicted = (|| -> Result<crate::fit::Prediction, Error> {
                let mut c = Craft::load(craft)?;
                for (k, v) in &values {
                    c = crate::craft::set_number(&c, k, *v).map_err(|e| {
                        Error::Usage(format!("the pooled {k} = {v} does not fit the craft: {e}"))
                    })?;
                }
                let o = fit_options(manifest, entry, craft.clone(), opts, Path::new("."))?;
                super::fit::held_out(&o, &c, &o.trials[0])
            })();
            fit.leave_one_out = Some(match predicted {
                Ok(p) => LeaveOneOut {
                    chi2_per_dof: Some(p.chi2_per_dof),
                    ok: p.ok,
                    pooled_from: from,
                    values,
                    error: None,
                },
                Err(e) => LeaveOneOut {
                    chi2_per_dof: None,
                    ok: false,
                    pooled_from: from,
                    values,
                    error: Some(e.to_string()),
                },
            });
        });
}

/// The Chapter 2-style figures of one trial (SVG): every channel's auto-spectrum, and the
/// cross-spectrum and coherence of the aft pressure with the fore and the bag pressures.
fn figures(ts: &TrialSpectra, name: &str, dir: &Path) -> Result<Vec<Figure>, Error> {
    let mut kinds: Vec<(Kind<'_>, String, String)> = ts
        .trial
        .channels
        .iter()
        .map(|c| {
            (
                Kind::Psd(c.name.as_str()),
                format!("psd_{}", c.name),
                format!("Auto-spectrum of {}", c.name),
            )
        })
        .collect();
    for other in ["p_fwd", "p_bag"] {
        if ts.trial.channel(other).is_some() && ts.trial.channel("p_aft").is_some() {
            kinds.push((
                Kind::Cross("p_aft", other),
                format!("cross_p_aft_{other}"),
                format!("Cross-spectrum of p_aft and {other}: magnitude and phase"),
            ));
            kinds.push((
                Kind::Coherence("p_aft", other),
                format!("coherence_p_aft_{other}"),
                format!("Coherence of p_aft and {other}"),
            ));
        }
    }
    let mut out = Vec::new();
    for (kind, id, caption) in kinds {
        let chart = kind_chart(kind, format!("{caption} ({name})"), &id, FIGURE_FMAX_HZ, ts)
            .map_err(Error::Usage)?;
        let file = format!("{}.svg", page_name(&id));
        crate::plot::render(&chart, &dir.join(&file))?;
        out.push(Figure { file, caption });
    }
    Ok(out)
}

/// A progress bar on a terminal, plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    done: AtomicUsize,
    total: usize,
}

impl Progress {
    fn new(total: usize) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} trials, {elapsed} elapsed, ETA {eta} {msg}",
            ) {
                b.set_style(style);
            }
            b
        });
        Progress {
            bar,
            done: AtomicUsize::new(0),
            total,
        }
    }

    fn done(&self, r: &TrialRecord) {
        let k = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        match &self.bar {
            Some(b) => {
                b.set_message(r.name.clone());
                b.inc(1);
            }
            None => eprintln!(
                "[{k}/{}] {}: {} ({:.1} s)",
                self.total,
                r.name,
                r.error
                    .as_deref()
                    .map_or_else(|| r.status(), |e| format!("FAILED: {e}")),
                r.elapsed_s
            ),
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
