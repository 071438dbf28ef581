//! `cobble fit`: calibrate craft parameters to a trial by relative transfer functions.

use std::path::PathBuf;

use crate::craft::{get_number, Craft};
use crate::fit::{fit_rtf, free_params, set_all, FitError, FitResult, RtfData};
use crate::ingest::TrialRef;
use crate::spectral::{estimate, Pairs, WelchConfig};

use super::figures::{condition_of, overlay, OverlayOptions};
use super::simulate::model_channels;
use super::Error;

/// What `cobble fit` is asked to do.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The trial.
    pub trial: TrialRef,
    /// The craft file (starting values, fixed parameters).
    pub craft: PathBuf,
    /// Free parameters by key path.
    pub free: Vec<String>,
    /// Bounds overriding the defaults [v/2, 2v].
    pub bounds: Vec<(String, f64, f64)>,
    /// Fit band [Hz].
    pub band: (f64, f64),
    /// Pairs (reference, channel); default every channel against `p_aft`.
    pub pairs: Option<Vec<(String, String)>>,
    /// Number of starts (the craft's values first, then spread over the bounds).
    pub starts: usize,
    /// Output folder (fitted.toml, fit.json, overlay figures).
    pub out: PathBuf,
}

/// The JSON written beside `fitted.toml`.
#[derive(Debug, serde::Serialize)]
struct FitReport<'a> {
    trial: Option<String>,
    craft: String,
    objective: &'static str,
    band_hz: (f64, f64),
    pairs: Vec<(String, String)>,
    #[serde(flatten)]
    result: &'a FitResult,
}

/// Runs the fit; returns the result and the files written.
pub fn run(opts: &FitOptions) -> Result<(FitResult, Vec<PathBuf>), Error> {
    let trial = opts.trial.load(None)?;
    let craft = Craft::load(&opts.craft)?;
    let free = free_params(&craft, &opts.free, &opts.bounds)?;
    if free.is_empty() {
        return Err(Error::Usage("--free names no parameter".into()));
    }
    let channels = model_channels(&craft, Some(&opts.trial))?;
    let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
    let idx = |n: &str| {
        names
            .iter()
            .position(|m| *m == n)
            .ok_or_else(|| FitError::MissingChannel {
                channel: n.to_string(),
                present: names.join(", "),
            })
    };
    let pairs: Vec<(String, String)> = match &opts.pairs {
        Some(p) => p.clone(),
        None => {
            idx("p_aft")?;
            names
                .iter()
                .filter(|n| **n != "p_aft")
                .map(|n| ("p_aft".to_string(), n.to_string()))
                .collect()
        }
    };
    let pair_idx: Vec<(usize, usize)> = pairs
        .iter()
        .map(|(x, y)| Ok((idx(x)?, idx(y)?)))
        .collect::<Result<_, FitError>>()?;
    let spectra = estimate(
        &trial,
        &WelchConfig::new(trial.fs_hz),
        &Pairs::Some(pair_idx.clone()),
    )?;
    let data = RtfData::new(&spectra, &pair_idx, opts.band)?;
    let cond = condition_of(&craft, &trial);
    let mut starts = vec![free
        .iter()
        .map(|f| {
            get_number(&craft, &f.path)
                .unwrap_or(0.5 * (f.lo + f.hi))
                .clamp(f.lo, f.hi)
        })
        .collect::<Vec<f64>>()];
    for s in 1..opts.starts.max(1) {
        let q = s as f64 / opts.starts.max(2) as f64;
        starts.push(
            free.iter()
                .enumerate()
                .map(|(i, f)| {
                    // alternate which side of the range each parameter starts on
                    let t = if (s + i) % 2 == 0 { q } else { 1.0 - q };
                    f.lo + (f.hi - f.lo) * (0.15 + 0.7 * t)
                })
                .collect(),
        );
    }
    let result = fit_rtf(&craft, cond, &free, &channels, &data, &starts, 3)?;
    let values: Vec<f64> = result.parameters.iter().map(|p| p.value).collect();
    let fitted = set_all(&craft, &free, &values)?;
    let toml_path = opts.out.join("fitted.toml");
    let json_path = opts.out.join("fit.json");
    let header = format!(
        "# Fitted by cobble {} to {} ({} objective, {}–{} Hz); free: {}\n",
        env!("CARGO_PKG_VERSION"),
        trial.source.display(),
        "rtf",
        opts.band.0,
        opts.band.1,
        opts.free.join(", ")
    );
    crate::atomic::write_atomic(&toml_path, |w| {
        std::io::Write::write_all(w, (header + &fitted.to_toml()).as_bytes())
    })?;
    let report = FitReport {
        trial: trial.metadata.name.clone(),
        craft: opts.craft.display().to_string(),
        objective: "rtf",
        band_hz: opts.band,
        pairs,
        result: &result,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| Error::Internal(e.to_string()))?;
    crate::atomic::write_atomic(&json_path, |w| {
        std::io::Write::write_all(w, json.as_bytes())
    })?;
    let mut files = vec![toml_path.clone(), json_path];
    files.extend(overlay(&OverlayOptions {
        trial: opts.trial.clone(),
        craft: opts.craft.clone(),
        params: Some(toml_path),
        x_max: opts.band.1,
        out: opts.out.clone(),
    })?);
    Ok((result, files))
}
