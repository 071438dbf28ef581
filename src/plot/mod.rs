//! Figures: the thesis's Chapter 2 figures from trial logs ([`catalogue`], [`chapter2`]) and the
//! overlay of model on measurement ([`overlay`]), drawn by [`chart`] to PNG and SVG.
//!
//! Fed by `spectral` (measured spectra) and `model`/`synth` (model spectra); read by `report`.

pub mod bifurcation;
pub mod catalogue;
pub mod chapter2;
pub mod chart;
pub mod glyphs;
pub mod heatmap;
pub mod linearisation;
pub mod overlay;
pub mod rtf_overlay;
pub mod stabilisation;
pub mod sweep;
pub mod validation;

pub use chart::{render, Chart, DrawError};

use crate::spectral::CrossSpectra;

/// The estimator card printed under every figure: trial, window, nperseg, overlap, Δf and the
/// number of averages, so a figure is never separated from how it was made.
pub fn estimator_card(trial: &str, s: &CrossSpectra) -> Vec<String> {
    vec![
        format!("trial: {trial}"),
        s.config.card(Some((s.n_segments, s.edof))).to_string(),
    ]
}

/// A "nice" upper axis limit at or above `v`.
pub fn nice_max(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let e = 10f64.powf(v.log10().floor());
    for m in [1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0] {
        if m * e >= v {
            return m * e;
        }
    }
    10.0 * e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_axis_limits() {
        assert_eq!(nice_max(3.3), 4.0);
        assert_eq!(nice_max(0.011), 0.012);
    }
}
