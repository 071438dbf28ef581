//! One trial of a report through the pipeline: read (twice, streamed), analysed, figures drawn,
//! optionally calibrated. A failure is kept in the trial's record; the batch goes on.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::craft::Craft;
use crate::ingest::stream::TrialStream;
use crate::ingest::{Manifest, ManifestEntry, TrialRef};
use crate::plot::catalogue::Kind;
use crate::plot::chapter2::{kind_chart, TrialSpectra};
use crate::report::analysis::Analyser;
use crate::report::{page_name, Figure, FitSummary, InputFile, TrialRecord};

use super::{ReportOptions, FIGURE_FMAX_HZ, FIT_BAND_HZ};
use crate::app::fit::FitOptions;
use crate::app::Error;

/// One trial through the pipeline; never fails: a failure is recorded in the trial's row.
pub(super) fn process(
    manifest: &Manifest,
    entry: &ManifestEntry,
    page: &str,
    root: &Path,
    opts: &ReportOptions,
) -> TrialRecord {
    let t0 = Instant::now();
    let mut rec = TrialRecord::new(&entry.name, page);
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
    let mut options = manifest.options(entry, None);
    options.select = options.select.then(&opts.select);
    let (trial, n, moments) = crate::app::scan(TrialStream::open(&log, &options)?)?;
    rec.log = InputFile::of(&log).ok();
    rec.metadata = Some(trial.metadata.clone());
    rec.fs_hz = Some(trial.fs_hz);
    rec.duration_s = Some(n as f64 / trial.fs_hz);
    rec.n_samples = Some(n);
    let cfg = opts.estimator.config(trial.fs_hz)?;
    let mut analyser = Analyser::new(&trial, n, moments, &cfg)?;
    crate::app::second_pass(
        TrialStream::open(&log, &options)?,
        n,
        |cols, first, starts| Ok(analyser.push(cols, first, starts)?),
    )?;
    rec.welch = Some(cfg);
    let craft = craft_path(manifest, entry, opts);
    let band = crate::app::sea_band(&trial, craft.as_deref());
    let (spectra, analysis) = analyser.finish(band)?;
    rec.analysis = Some(analysis);
    if let Some(c) = &craft {
        match Craft::load(c).map_err(|e| e.to_string()).and_then(|k| {
            let (k, cond) = crate::app::craft_at_trial(&k, &trial, &Default::default(), false)
                .map_err(|e| e.to_string())?;
            crate::app::model_modes(&k, format!("craft file at {cond}"), 20.0)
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
    let done = crate::app::fit::run(&fit_opts).map_err(|e| match e {
        Error::Fit(f) => Error::Usage(format!("calibration: {f}")),
        other => other,
    })?;
    if let Some((_, cond)) = done.conditions.first() {
        match Craft::load(&done.fitted)
            .map_err(|e| e.to_string())
            .and_then(|k| cond.apply(&k))
            .and_then(|k| crate::app::model_modes(&k, format!("fitted craft at {cond}"), 20.0))
        {
            Ok(m) => rec.model_modes.push(m),
            Err(e) => rec.model_modes_note = Some(e),
        }
    }
    if let Some((_, left)) = done.left_out.first() {
        rec.fit_note = Some(format!(
            "Left out of the calibration (the model has no output for them): {}.",
            left.join(", ")
        ));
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
    let on_page = |o: &crate::app::figures::OverlayFigure, caption: String| Figure {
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
pub(super) fn craft_path(
    manifest: &Manifest,
    entry: &ManifestEntry,
    opts: &ReportOptions,
) -> Option<PathBuf> {
    opts.craft.clone().or_else(|| manifest.craft_file(entry))
}

/// The calibration of `entry` as the report runs it (rtf, the report's band, the sea
/// estimated, the seal type's default free parameters unless `--free`).
pub(super) fn fit_options(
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
        objective: crate::app::fit::Objective::Rtf,
        band: FIT_BAND_HZ,
        pairs: None,
        starts: 2,
        conditions: Default::default(),
        sea: crate::app::fit::SeaMode::Estimate,
        validate: Vec::new(),
        out: dir.to_path_buf(),
        read: crate::ingest::ReadAs {
            select: opts.select.clone(),
            ..Default::default()
        },
        estimator: opts.estimator.clone(),
    })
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
