//! `cobble figures`: the Chapter 2 figures of a manifest, and model-over-measurement overlays.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::craft::Craft;
use crate::ingest::Manifest;
use crate::ingest::TrialRef;
use crate::model::{Condition, Model};
use crate::plot::catalogue::chapter2 as catalogue;
use crate::plot::chapter2::{chart, evaluate, is_synthetic, Outcome, TrialSpectra};
use crate::plot::{overlay, render};
use crate::spectral::{estimate, Pairs, WelchConfig};

use super::{craft_at_trial, Error};
use crate::model::channels::trial_channels;

/// Draws every catalogue figure of `manifest` into `out` (PNG and SVG) and writes
/// `out/README.md` with the thesis's statements and what the computed spectra show.
pub fn chapter2(manifest_path: &Path, out: &Path) -> Result<Outcome, Error> {
    let manifest = Manifest::load(manifest_path)?;
    let mut inputs = vec![manifest_path.to_path_buf()];
    inputs.extend(manifest.trials.iter().map(|e| manifest.log_path(e)));
    let mut folder = crate::output::OutputFolder::open(out, &inputs)?;
    let mut names = vec!["README.md".to_string()];
    for e in catalogue() {
        names.extend(["png", "svg"].map(|ext| format!("{}.{ext}", e.id)));
    }
    folder.check(&names)?;
    let mut cache: BTreeMap<&str, Result<TrialSpectra, String>> = BTreeMap::new();
    let mut outcome = Outcome::default();
    let mut readme = String::new();
    let synthetic: Vec<&str> = manifest
        .trials
        .iter()
        .filter(|e| is_synthetic(e))
        .map(|e| e.name.as_str())
        .collect();
    let source = if manifest.trials.iter().all(is_synthetic) {
        "from **synthetic** trials (made by cobble's model and a simulated recording chain; the thesis's recordings are not public)".to_string()
    } else if synthetic.is_empty() {
        "from recorded trials".to_string()
    } else {
        format!(
            "from recorded trials and the synthetic ones {}",
            synthetic.join(", ")
        )
    };
    let _ = writeln!(
        readme,
        "# Chapter 2 figures\n\nMade by `cobble figures chapter2 --manifest {} --out {}` {source}. Each figure is a PNG \
(for reading) and an SVG (for print). For every figure: what the thesis says about it, and what cobble's figure shows, \
read off the computed spectra. A claim marked *not reproduced* is one these trials do not show; the figure says so on \
its card. The test `tests/figures.rs` recomputes these values and checks them.\n",
        manifest_path.display(),
        out.display()
    );
    let _ = writeln!(
        readme,
        "| figure | trial | thesis says | cobble's figure shows |\n|---|---|---|---|"
    );
    for e in catalogue() {
        let ts = cache
            .entry(e.trial)
            .or_insert_with(|| TrialSpectra::load(&manifest, e.trial));
        let ts = match ts {
            Ok(t) => t,
            Err(msg) => {
                outcome.skipped.push((e.id.to_string(), msg.clone()));
                continue;
            }
        };
        let mut c = match chart(&e, ts) {
            Ok(c) => c,
            Err(msg) => {
                outcome.skipped.push((e.id.to_string(), msg));
                continue;
            }
        };
        let evaluated: Result<Vec<(bool, String)>, String> = e
            .claims
            .iter()
            .map(|(claim, _)| evaluate(&e, claim, ts))
            .collect();
        let evaluated = match evaluated {
            Ok(v) => v,
            Err(msg) => {
                outcome.skipped.push((e.id.to_string(), msg));
                continue;
            }
        };
        let missed: Vec<&str> = evaluated
            .iter()
            .filter(|(holds, _)| !holds)
            .map(|(_, m)| m.as_str())
            .collect();
        if !missed.is_empty() {
            c.card.push(format!(
                "not reproduced: the thesis shows {}; these data: {}",
                e.thesis_says,
                missed.join("; ")
            ));
        }
        for ext in ["png", "svg"] {
            render(&c, &folder.file(&format!("{}.{ext}", e.id))?)?;
        }
        let mut shows = Vec::new();
        for ((_, expected), (holds, measured)) in e.claims.iter().zip(evaluated) {
            let mark = match (holds, expected) {
                (true, true) => "✓",
                (false, false) => "✗ not reproduced",
                (true, false) => "✓ (unexpectedly)",
                (false, true) => "✗",
            };
            if holds != *expected {
                outcome.surprises.push(format!("{}: {measured}", e.id));
            }
            shows.push(format!("{measured} {mark}"));
        }
        let _ = writeln!(
            readme,
            "| [{id}]({id}.png) (thesis {t}) | `{trial}` | {says} | {shows} |",
            id = e.id,
            t = e.thesis,
            trial = e.trial,
            says = e.thesis_says,
            shows = shows.join("; ")
        );
        outcome.drawn.push(e.id.to_string());
    }
    if outcome.drawn.is_empty() {
        // nothing drawn: no README claiming figures
        return Ok(outcome);
    }
    crate::atomic::write_atomic(&folder.file("README.md")?, |w| {
        std::io::Write::write_all(w, readme.as_bytes())
    })?;
    Ok(outcome)
}

/// What `cobble figures overlay` is asked to do.
#[derive(Debug, Clone)]
pub struct OverlayOptions {
    /// The measured trial.
    pub trial: TrialRef,
    /// The craft before the fit.
    pub craft: PathBuf,
    /// The fitted craft (`fitted.toml`), if any.
    pub params: Option<PathBuf>,
    /// Highest frequency shown [Hz].
    pub x_max: f64,
    /// Output folder.
    pub out: PathBuf,
}

/// One channel's overlay figure, drawn twice.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlayFigure {
    /// The channel.
    pub channel: String,
    /// The PNG (for reading).
    pub png: PathBuf,
    /// The SVG (for pages and print).
    pub svg: PathBuf,
}

/// Draws one overlay figure (PNG and SVG) per channel the model can produce.
pub fn overlay(opts: &OverlayOptions) -> Result<Vec<OverlayFigure>, Error> {
    if !(opts.x_max.is_finite() && opts.x_max > 0.0) {
        return Err(Error::Usage(format!(
            "--fmax {}: expected a positive frequency in Hz",
            opts.x_max
        )));
    }
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.params.iter().cloned());
    inputs.extend(opts.trial.input_paths());
    let mut folder = crate::output::OutputFolder::open(&opts.out, &inputs)?;
    let trial = opts.trial.load(None)?;
    let name = trial
        .metadata
        .name
        .clone()
        .unwrap_or_else(|| "trial".into());
    let measured = estimate(&trial, &WelchConfig::new(trial.fs_hz), &Pairs::AutoOnly)?;
    let df = measured.config.df_hz();
    let n = measured
        .freqs_hz
        .iter()
        .filter(|&&f| f <= opts.x_max)
        .count();
    let bins: Vec<f64> = measured.freqs_hz[..n]
        .iter()
        .map(|&f| f.max(df / 4.0))
        .collect();
    let mut crafts = vec![("model".to_string(), Craft::load(&opts.craft)?)];
    if let Some(p) = &opts.params {
        crafts[0].0 = "model before fit".into();
        crafts.push(("model after fit".into(), Craft::load(p)?));
    }
    let channels = trial_channels(&crafts[0].1, &trial)?;
    let file_names = |ch: &str| ["png", "svg"].map(|ext| format!("overlay_{ch}.{ext}"));
    let names: Vec<String> = channels.iter().flat_map(|c| file_names(&c.name)).collect();
    folder.check(&names)?;
    let mut curves: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); channels.len()];
    for (label, craft) in &crafts {
        let model = Model::new(craft, &Condition::of_craft(&craft_at_trial(craft, &trial)?));
        let lin = model
            .linearise(&craft.solver, None)
            .map_err(|e| Error::Model(e).in_craft(&opts.craft))?;
        for (c, ch) in channels.iter().enumerate() {
            curves[c].push((
                label.clone(),
                overlay::model_psd_on_bins(&model, &lin, ch, &bins, df)?,
            ));
        }
    }
    let mut files = Vec::new();
    for (c, ch) in channels.iter().enumerate() {
        let i = trial
            .channel_index(&ch.name)
            .expect("channels come from the trial");
        let chart = overlay::chart(
            &name,
            &measured,
            i,
            opts.x_max,
            &curves[c],
            trial.metadata.is_synthetic(),
        );
        let [png, svg] = file_names(&ch.name).map(|f| folder.file(&f));
        let (png, svg) = (png?, svg?);
        render(&chart, &png)?;
        render(&chart, &svg)?;
        files.push(OverlayFigure {
            channel: ch.name.clone(),
            png,
            svg,
        });
    }
    Ok(files)
}
