//! The transfer-function overlay of a calibration: the measured relative transfer function
//! T_{y|x} = S_xy/S_xx (magnitude with its Bendat–Piersol 95 % band, phase) against the
//! model's, formed the way the `rtf` objective forms it (kernel-averaged model cross- and
//! auto-spectra of every modelled input, prefilters and noise floor, then the ratio), before and
//! after a fit. Bins the fit leaves out for low coherence are drawn as crosses.

use num_complex::Complex64;

use super::chart::{colors, Band, Chart, Line, Markers};
use super::{estimator_card, nice_max};
use crate::spectral::CrossSpectra;

/// The measured side of one pair on the fit bins.
#[derive(Debug, Clone)]
pub struct MeasuredRtf<'a> {
    /// Reference channel x.
    pub reference: &'a str,
    /// Response channel y.
    pub channel: &'a str,
    /// Unit of T (SI, y over x).
    pub unit: String,
    /// Bin frequencies [Hz].
    pub bins: &'a [f64],
    /// T per bin (NaN where left out).
    pub t: &'a [Complex64],
    /// Standard deviation of each real component per bin (NaN where left out).
    pub sigma: &'a [f64],
    /// |T| at the bins left out for low coherence (NaN elsewhere).
    pub dropped: Vec<f64>,
}

/// The chart of one pair: |T| on the left axis (log with `log`), the phase [deg] on the right.
/// `models`: (label, T per bin); `notes`: lines for the card (conditions).
pub fn chart(
    trial_name: &str,
    spectra: &CrossSpectra,
    m: &MeasuredRtf<'_>,
    models: &[(String, Vec<Complex64>)],
    notes: &[String],
    log: bool,
) -> Chart {
    let x_max = m.bins.last().copied().unwrap_or(1.0);
    let mag: Vec<f64> = m.t.iter().map(|v| v.norm()).collect();
    // phases unwrapped along frequency (no ±180° jumps), drawn on a common range below
    let unwrap = |t: &[Complex64]| -> Vec<f64> {
        let mut out = Vec::with_capacity(t.len());
        let mut last: Option<f64> = None;
        for v in t {
            let mut a = v.arg().to_degrees();
            if !a.is_finite() {
                out.push(f64::NAN);
                continue;
            }
            if let Some(l) = last {
                a += 360.0 * ((l - a) / 360.0).round();
            }
            last = Some(a);
            out.push(a);
        }
        out
    };
    let half: Vec<f64> = m.sigma.iter().map(|s| 1.96 * s).collect();
    let lo: Vec<f64> = mag
        .iter()
        .zip(&half)
        .map(|(a, h)| {
            if h.is_finite() {
                (a - h).max(a * 1e-3)
            } else {
                *a
            }
        })
        .collect();
    let hi: Vec<f64> = mag
        .iter()
        .zip(&half)
        .map(|(a, h)| if h.is_finite() { a + h } else { *a })
        .collect();
    let finite = |v: &[f64]| -> Vec<f64> { v.iter().copied().filter(|x| x.is_finite()).collect() };
    let mut all = finite(&hi);
    all.extend(finite(&m.dropped));
    for (_, t) in models {
        all.extend(t.iter().map(|v| v.norm()).filter(|v| v.is_finite()));
    }
    let top = all.iter().copied().fold(0.0, f64::max);
    let bottom = all
        .iter()
        .copied()
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let y_range = if log {
        (bottom.max(top * 1e-4), top)
    } else {
        (0.0, nice_max(top * 1.05))
    };
    let mut lines = vec![
        Line {
            label: format!("measured |T| {}/{}", m.channel, m.reference),
            x: m.bins.to_vec(),
            y: mag.clone(),
            color: colors::BLUE,
            secondary: false,
            dashed: false,
        },
        Line {
            label: "measured phase (dashed, right axis)".into(),
            x: m.bins.to_vec(),
            y: unwrap(m.t),
            color: colors::BLUE,
            secondary: true,
            dashed: true,
        },
    ];
    for (k, (label, t)) in models.iter().enumerate() {
        let color = if k == 0 {
            colors::GREEN
        } else {
            colors::ORANGE
        };
        lines.push(Line {
            label: format!("{label} |T|"),
            x: m.bins.to_vec(),
            y: t.iter().map(|v| v.norm()).collect(),
            color,
            secondary: false,
            dashed: false,
        });
        lines.push(Line {
            label: format!("{label} phase"),
            x: m.bins.to_vec(),
            y: unwrap(t),
            color,
            secondary: true,
            dashed: true,
        });
    }
    // the band over the bins the fit uses
    let keep = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(m.sigma)
            .filter(|(_, s)| s.is_finite())
            .map(|(x, _)| *x)
            .collect()
    };
    let phases: Vec<f64> = lines
        .iter()
        .filter(|l| l.secondary)
        .flat_map(|l| l.y.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    let p_lo = phases.iter().copied().fold(-180.0, f64::min);
    let p_hi = phases.iter().copied().fold(180.0, f64::max);
    let y2_range = ((p_lo / 90.0).floor() * 90.0, (p_hi / 90.0).ceil() * 90.0);
    let mut card = estimator_card(trial_name, spectra);
    card.push(
        "T = S_xy/S_xx (H1); band: ±1.96 Bendat–Piersol σ = |T|√((1−γ²)/(2γ²n_d)); model T formed as the rtf fit forms it (kernel-averaged spectra, prefilters, noise floor)"
            .into(),
    );
    card.extend(notes.iter().cloned());
    Chart {
        title: format!(
            "T {}/{}: measured and model transfer function",
            m.channel, m.reference
        ),
        x_desc: "Frequency of encounter [Hz]".into(),
        y_desc: format!("|T| [{}]", m.unit),
        y2_desc: Some("phase [deg] (dashed)".into()),
        x_range: (0.0, x_max),
        y_range,
        y2_range,
        y2_step: Some(90.0),
        lines,
        bands: vec![Band {
            x: keep(m.bins),
            lo: keep(&lo),
            hi: keep(&hi),
            color: colors::BLUE,
            label: "95 % interval of |T|".into(),
        }],
        hlines: vec![],
        alias_from: None,
        card,
        legend_low: false,
        markers: vec![Markers {
            label: "left out: coherence below significance".into(),
            x: m.bins.to_vec(),
            y: m.dropped.clone(),
            color: colors::GREY,
        }],
        log_y: log,
    }
}
