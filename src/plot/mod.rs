//! Figures: the thesis's Chapter 2 figures from trial logs ([`catalogue`], [`chapter2`]) and the
//! overlay of model on measurement ([`overlay`]), drawn by [`chart`] to PNG and SVG.
//!
//! Fed by `spectral` (measured spectra) and `model`/`synth` (model spectra); read by `report`.

pub mod catalogue;
pub mod chapter2;
pub mod chart;
pub mod overlay;

pub use chart::{render, Chart, DrawError};

use crate::spectral::CrossSpectra;

/// The estimator card printed under every figure: trial, window, nperseg, overlap, Δf and the
/// number of averages, so a figure is never separated from how it was made.
pub fn estimator_card(trial: &str, s: &CrossSpectra) -> Vec<String> {
    let c = &s.config;
    vec![
        format!("trial: {trial}"),
        format!(
            "Welch: {} window, nperseg {}, overlap {}, nfft {}, df {:.4} Hz, {} averages (edof {:.0}), detrend {}, fs {} Hz",
            c.window.name(),
            c.nperseg,
            c.noverlap(),
            c.nfft(),
            c.df_hz(),
            s.n_segments,
            s.edof,
            c.detrend.name(),
            c.fs_hz
        ),
    ]
}

/// Unwraps a phase sequence [deg] so that consecutive values differ by less than 180°.
pub fn unwrap_deg(p: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(p.len());
    let mut offset = 0.0;
    for (i, &v) in p.iter().enumerate() {
        if i > 0 {
            let prev = p[i - 1] + offset;
            let mut d = v + offset - prev;
            while d > 180.0 {
                offset -= 360.0;
                d -= 360.0;
            }
            while d < -180.0 {
                offset += 360.0;
                d += 360.0;
            }
        }
        out.push(v + offset);
    }
    out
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
    fn unwrap_follows_the_progression() {
        let p = [0.0, 90.0, 170.0, -170.0, -90.0, 0.0, 80.0];
        assert_eq!(
            unwrap_deg(&p),
            vec![0.0, 90.0, 170.0, 190.0, 270.0, 360.0, 440.0]
        );
        assert_eq!(nice_max(3.3), 4.0);
        assert_eq!(nice_max(0.011), 0.012);
    }
}
