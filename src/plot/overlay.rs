//! Overlay figures for calibration: a measured auto-spectrum with its χ² band, and the model
//! spectrum (prefilter applied, averaged over each Welch bin) before and after a fit.

use num_complex::Complex64;

use super::chart::{colors, Band, Chart, Line};
use super::{estimator_card, nice_max};
use crate::model::spectra::ModelChannel;
use crate::model::{Linearisation, Model, ModelError};
use crate::spectral::CrossSpectra;
use crate::units::Quantity;

/// The model auto-spectrum of `ch` averaged over each bin [f − Δf/2, f + Δf/2] (16 points), as
/// MODEL.md §11.5 asks before comparing with a Welch estimate.
pub fn model_psd_on_bins(
    model: &Model,
    lin: &Linearisation,
    ch: &ModelChannel,
    bins: &[f64],
    df: f64,
) -> Result<Vec<f64>, ModelError> {
    let sub = 16;
    let grid: Vec<f64> = bins
        .iter()
        .flat_map(|&b| {
            (0..sub).map(move |i| (b - 0.5 * df + (i as f64 + 0.5) * df / sub as f64).max(1e-3))
        })
        .collect();
    let raos = model.sea_raos(&model.freeze(lin), &grid)?;
    let p = (&ch.output, ch.prefilter.as_ref());
    let s: Vec<Complex64> = model.sea_cross_spectrum(&raos, p, p);
    Ok(s.chunks(sub)
        .map(|c| c.iter().map(|v| v.re).sum::<f64>() / sub as f64)
        .collect())
}

/// The overlay chart of channel `i` of `measured` with model curves (label, values on the bins);
/// `notes`: card lines under the estimator card (the synthetic-data note, the conditions).
pub fn chart(
    trial_name: &str,
    measured: &CrossSpectra,
    i: usize,
    x_max: f64,
    models: &[(String, Vec<f64>)],
    notes: &[String],
    log: bool,
) -> Chart {
    let n = measured.freqs_hz.iter().filter(|&&f| f <= x_max).count();
    let f = measured.freqs_hz[..n].to_vec();
    let q = measured.channels[i].quantity;
    let (scale, unit) = match q {
        Quantity::Pressure => (1.0 / crate::units::PA_PER_MMWC.powi(2), "(mmWc)²/Hz"),
        _ => (1.0, "(m/s²)²/Hz"),
    };
    let y: Vec<f64> = measured.auto(i)[..n].iter().map(|v| v * scale).collect();
    let (lo, hi) = measured.psd_interval_factors(0.95);
    let name = &measured.channels[i].name;
    let mut top = y.iter().copied().fold(0.0, f64::max) * hi;
    let mut lines = vec![Line {
        label: format!("measured {name}"),
        x: f.clone(),
        y: y.clone(),
        color: colors::BLUE,
        secondary: false,
        dashed: false,
    }];
    for (k, (label, m)) in models.iter().enumerate() {
        let my: Vec<f64> = m[..n].iter().map(|v| v * scale).collect();
        top = top.max(my.iter().copied().fold(0.0, f64::max));
        lines.push(Line {
            label: label.clone(),
            x: f.clone(),
            y: my,
            color: if k == 0 {
                colors::GREEN
            } else {
                colors::ORANGE
            },
            secondary: false,
            dashed: k == 0 && models.len() > 1,
        });
    }
    Chart {
        title: format!("{name}: measured and model auto-spectrum"),
        x_desc: "Frequency of encounter [Hz]".into(),
        y_desc: format!("S {name} [{unit}]"),
        y2_desc: None,
        x_range: (0.0, x_max),
        y_range: if log {
            let bottom = y
                .iter()
                .copied()
                .filter(|v| *v > 0.0)
                .fold(f64::INFINITY, f64::min)
                .max(top * 1e-6);
            (bottom * lo, top)
        } else {
            (0.0, nice_max(top * 1.05))
        },
        y2_range: (0.0, 1.0),
        legend_low: false,
        markers: vec![],
        log_y: log,
        y2_step: None,
        bands: vec![Band {
            x: f,
            lo: y.iter().map(|v| v * lo).collect(),
            hi: y.iter().map(|v| v * hi).collect(),
            color: colors::BLUE,
            label: "95 % χ² interval".into(),
        }],
        lines,
        hlines: vec![],
        alias_from: Some(0.8 * measured.config.fs_hz / 2.0),
        card: {
            let mut card = estimator_card(trial_name, measured);
            card.extend(notes.iter().cloned());
            card.push(
                "ripples on the model curve: the interference of wave pumping and seal leakage along the cushion, period ~(c_g+U)/L (docs/model.md)"
                    .into(),
            );
            card
        },
    }
}
