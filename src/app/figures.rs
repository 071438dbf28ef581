//! `cobble figures`: the Chapter 2 figures of a manifest, and model-over-measurement overlays.

use std::path::{Path, PathBuf};

use crate::craft::{set_number, Craft};
use crate::ingest::TrialRef;
use crate::model::{Condition, Model};
use crate::plot::{chapter2, overlay, render};
use crate::spectral::{estimate, Pairs, WelchConfig};

use super::simulate::trial_channels;
use super::Error;

/// Draws the Chapter 2 catalogue; returns the drawn ids and the skipped ones with reasons.
pub fn chapter2(manifest: &Path, out: &Path) -> Result<chapter2::Outcome, Error> {
    chapter2::run(manifest, out)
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

/// The craft at a trial's condition: its speed and estimated H_s (and `tp_s`) where the trial
/// gives them, else the craft's. `Condition::of_craft` of it is the trial's condition.
pub fn craft_at_trial(craft: &Craft, trial: &crate::trial::Trial) -> Result<Craft, Error> {
    let md = &trial.metadata;
    let mut c = craft.clone();
    let tp = md.extra.get("tp_s").and_then(|v| v.parse::<f64>().ok());
    for (key, v) in [
        ("operation.speed_kn", md.speed_kn),
        ("sea.hs", md.hs_m),
        ("sea.tp", tp),
    ] {
        if let Some(v) = v {
            c = set_number(&c, key, v).map_err(|e| {
                Error::Usage(format!(
                    "{}: the trial's condition {key} = {v} does not fit the craft: {e}",
                    trial.source.display()
                ))
            })?;
        }
    }
    Ok(c)
}

/// Draws one overlay figure (PNG and SVG) per channel the model can produce; returns the files.
pub fn overlay(opts: &OverlayOptions) -> Result<Vec<PathBuf>, Error> {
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
        for file in file_names(&ch.name) {
            let p = folder.file(&file)?;
            render(&chart, &p)?;
            files.push(p);
        }
    }
    Ok(files)
}
