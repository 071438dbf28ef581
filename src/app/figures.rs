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
            c = set_number(&c, key, v).map_err(|e| Error::Internal(e.to_string()))?;
        }
    }
    Ok(c)
}

/// Draws one overlay figure (PNG and SVG) per channel the model can produce; returns the files.
pub fn overlay(opts: &OverlayOptions) -> Result<Vec<PathBuf>, Error> {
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
    let mut curves: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); channels.len()];
    for (label, craft) in &crafts {
        let model = Model::new(craft, &Condition::of_craft(&craft_at_trial(craft, &trial)?));
        let lin = model.linearise(&craft.solver, None)?;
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
        let chart = overlay::chart(&name, &measured, i, opts.x_max, &curves[c]);
        for ext in ["png", "svg"] {
            let p = opts.out.join(format!("overlay_{}.{ext}", ch.name));
            render(&chart, &p)?;
            files.push(p);
        }
    }
    Ok(files)
}
