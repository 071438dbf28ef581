//! `cobble figures`: the Chapter 2 figures of a manifest, and model-over-measurement overlays.

use std::path::{Path, PathBuf};

use crate::craft::Craft;
use crate::ingest::TrialRef;
use crate::model::{Condition, Model};
use crate::plot::{chapter2, overlay, render};
use crate::sea::{Spectrum, MPS_PER_KNOT};
use crate::spectral::{estimate, Pairs, WelchConfig};

use super::simulate::model_channels;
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

/// The condition of a trial: its speed and estimated H_s where it gives them, else the craft's.
pub fn condition_of(craft: &Craft, trial: &crate::trial::Trial) -> Condition {
    let md = &trial.metadata;
    let hs = md.hs_m.unwrap_or(craft.sea.hs);
    let tp = md
        .extra
        .get("tp_s")
        .and_then(|v| v.parse().ok())
        .unwrap_or(craft.sea.tp);
    Condition {
        u_mps: md.speed_kn.unwrap_or(craft.operation.speed_kn) * MPS_PER_KNOT,
        sea: match craft.sea.spectrum {
            crate::craft::SpectrumKind::Pm => Spectrum::pm(hs, tp),
            crate::craft::SpectrumKind::Jonswap => {
                Spectrum::jonswap(hs, tp, craft.sea.jonswap_gamma)
            }
        },
    }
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
    let channels = model_channels(&crafts[0].1, Some(&opts.trial))?;
    let mut curves: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); channels.len()];
    for (label, craft) in &crafts {
        let model = Model::new(craft, &condition_of(craft, &trial));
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
