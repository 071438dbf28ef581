//! The recorder's noise floor the model adds to auto-spectra (the H1 bias of T_{y|x} and the
//! level of a psd fit where the response is small), checked against the data.
//!
//! The floor of the craft's `[synth]` table (sensor noise and A/D quantisation, white, added
//! after the prefilter) is what the craft file believes. The data bound it from above: every
//! auto-spectrum is the response plus the floor, so the floor cannot exceed the measured
//! spectrum anywhere. Between the fit band and 0.8 × Nyquist (above the response band, and where
//! aliasing has not yet folded the prefilter's skirt back), the smallest upper 95 % χ² limit of
//! the measured auto-spectrum over the bins is such a bound. The floor used is the smaller of
//! the two: a craft file that states too much noise is corrected by the data; one that states
//! too little cannot be, since the response of an SES cushion dominates every bin up to the
//! Nyquist frequency of a 100 Hz recorder (the bound is then far above either). The bound, the
//! craft value, the one used and the largest share of the measured auto-spectrum it makes in the
//! fit band go to `fit.json`, so the reader sees whether the floor matters at all.

use crate::craft::Craft;
use crate::model::spectra::ModelChannel;
use crate::spectral::CrossSpectra;

/// The noise floor of one channel.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NoiseFloor {
    /// The channel.
    pub channel: String,
    /// The floor of the craft's `[synth]` table [unit²/Hz].
    pub craft_psd: f64,
    /// The data's upper bound [unit²/Hz] (none: no bin between the fit band and 0.8 × Nyquist).
    pub data_bound_psd: Option<f64>,
    /// The band of the bound [Hz].
    pub bound_band_hz: (f64, f64),
    /// The floor the model adds: the smaller of the two [unit²/Hz].
    pub used_psd: f64,
    /// Where it came from: `craft file` or `data bound`.
    pub source: &'static str,
    /// The largest share used / measured auto-spectrum over the fit band's bins.
    pub max_share_in_band: f64,
}

/// The floors of `channels` (indexed as the spectra's channels), bounded by the auto-spectra of
/// `s`, for a fit over `band` [Hz].
pub fn floors(
    s: &CrossSpectra,
    channels: &[ModelChannel],
    craft: &Craft,
    band: (f64, f64),
) -> Vec<NoiseFloor> {
    let fs = s.config.fs_hz;
    let bound_band = (band.1, 0.4 * fs);
    let (_, hi) = s.psd_interval_factors(0.95);
    channels
        .iter()
        .enumerate()
        .map(|(c, ch)| {
            let craft_psd = craft.synth.noise_floor_psd(ch.output.quantity(), fs);
            let auto = if s.pairs.contains(&(c, c)) {
                s.auto(c)
            } else {
                Vec::new()
            };
            let data_bound_psd = s
                .freqs_hz
                .iter()
                .zip(&auto)
                .filter(|(f, _)| **f > bound_band.0 && **f <= bound_band.1)
                .map(|(_, v)| v * hi)
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))));
            let (used_psd, source) = match data_bound_psd {
                Some(b) if b < craft_psd => (b, "data bound"),
                _ => (craft_psd, "craft file"),
            };
            let max_share_in_band = s
                .freqs_hz
                .iter()
                .zip(&auto)
                .filter(|(f, v)| (band.0..=band.1).contains(*f) && **v > 0.0)
                .map(|(_, v)| used_psd / v)
                .fold(0.0, f64::max);
            NoiseFloor {
                channel: ch.name.clone(),
                craft_psd,
                data_bound_psd,
                bound_band_hz: bound_band,
                used_psd,
                source,
                max_share_in_band,
            }
        })
        .collect()
}
