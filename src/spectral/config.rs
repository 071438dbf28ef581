//! Welch estimator settings, with scipy.signal's names and defaults.

use super::{Detrend, SpectralError, Window};

/// One-sided scaling of the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Power spectral density [unit²/Hz]: 1/(fs Σw²).
    Density,
    /// Power spectrum [unit²]: 1/(Σw)²; a sinusoid of amplitude A peaks at A²/2.
    Spectrum,
}

/// How segment estimates are averaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Average {
    /// Arithmetic mean (scipy's default).
    Mean,
    /// Median of the real and imaginary parts separately, divided by the median bias
    /// (scipy's convention); robust to transients. Keeps every segment's estimate in memory.
    Median,
}

/// The names of [`Scaling`] (the first for each value is the one cobble writes).
const NAMES_SCALING: &[(&str, Scaling)] = &[
    ("density", Scaling::Density),
    ("spectrum", Scaling::Spectrum),
];

crate::choice_names!(Scaling, NAMES_SCALING);

/// The names of [`Average`] (the first for each value is the one cobble writes).
const NAMES_AVERAGE: &[(&str, Average)] = &[("mean", Average::Mean), ("median", Average::Median)];

crate::choice_names!(Average, NAMES_AVERAGE);

/// The largest segment and FFT length [samples] (2^20: 3 h at 100 Hz; the accumulator holds
/// nfft/2 + 1 complex sums per channel pair).
pub const MAX_NFFT: usize = 1 << 20;

/// The most (channel pair × frequency bin) sums one estimate holds (2^25: 512 MiB).
pub const MAX_PAIR_BINS: usize = 1 << 25;

/// Welch settings. `noverlap` and `nfft` default as scipy (`nperseg / 2`, `nperseg`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WelchConfig {
    /// Sample rate [Hz].
    pub fs_hz: f64,
    /// Segment window.
    pub window: Window,
    /// Samples per segment.
    pub nperseg: usize,
    /// Samples shared by consecutive segments (`None`: nperseg / 2).
    pub noverlap: Option<usize>,
    /// FFT length ≥ nperseg, zero padded (`None`: nperseg).
    pub nfft: Option<usize>,
    /// Per-segment detrend.
    pub detrend: Detrend,
    /// Density or spectrum.
    pub scaling: Scaling,
    /// Mean or median.
    pub average: Average,
}

impl WelchConfig {
    /// scipy.signal.welch's defaults at `fs_hz`, with cobble's default segment of 512 samples.
    pub fn new(fs_hz: f64) -> WelchConfig {
        WelchConfig {
            fs_hz,
            window: Window::Hann,
            nperseg: 512,
            noverlap: None,
            nfft: None,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
            average: Average::Mean,
        }
    }

    /// The overlap in force [samples].
    pub fn noverlap(&self) -> usize {
        self.noverlap.unwrap_or(self.nperseg / 2)
    }

    /// The FFT length in force.
    pub fn nfft(&self) -> usize {
        self.nfft.unwrap_or(self.nperseg)
    }

    /// Segment step [samples] = nperseg − noverlap.
    pub fn step(&self) -> usize {
        self.nperseg - self.noverlap()
    }

    /// Number of one-sided bins, nfft/2 + 1.
    pub fn n_bins(&self) -> usize {
        self.nfft() / 2 + 1
    }

    /// Bin spacing Δf = fs / nfft [Hz].
    pub fn df_hz(&self) -> f64 {
        self.fs_hz / self.nfft() as f64
    }

    /// Bin frequencies k·Δf [Hz], k = 0…nfft/2.
    pub fn freqs_hz(&self) -> Vec<f64> {
        (0..self.n_bins())
            .map(|k| k as f64 * self.df_hz())
            .collect()
    }

    /// Full segments in `n` samples: ⌊(n − noverlap)/step⌋ (0 if n < nperseg).
    pub fn n_segments(&self, n: usize) -> usize {
        if n < self.nperseg {
            0
        } else {
            (n - self.nperseg) / self.step() + 1
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), SpectralError> {
        let bad = |what: String| Err(SpectralError::Config { detail: what });
        if !(self.fs_hz.is_finite() && self.fs_hz > 0.0) {
            return bad(format!("sample rate {} Hz must be positive", self.fs_hz));
        }
        if self.nperseg < 2 {
            return bad(format!("nperseg {} must be at least 2", self.nperseg));
        }
        if self.noverlap() >= self.nperseg {
            return bad(format!(
                "noverlap {} must be less than nperseg {}",
                self.noverlap(),
                self.nperseg
            ));
        }
        if self.nperseg > MAX_NFFT {
            return bad(format!(
                "nperseg {} is above the largest segment cobble takes, {MAX_NFFT} samples",
                self.nperseg
            ));
        }
        if self.nfft() > MAX_NFFT {
            return bad(format!(
                "nfft {} is above the largest FFT cobble takes, {MAX_NFFT} samples",
                self.nfft()
            ));
        }
        if self.nfft() < self.nperseg {
            return bad(format!(
                "nfft {} must be at least nperseg {}",
                self.nfft(),
                self.nperseg
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_quantities() {
        let mut c = WelchConfig::new(100.0);
        assert_eq!(c.noverlap(), 256);
        assert_eq!(c.n_bins(), 257);
        assert!((c.df_hz() - 0.1953125).abs() < 1e-15);
        assert_eq!(c.n_segments(12000), 45);
        assert_eq!(c.n_segments(511), 0);
        c.nfft = Some(1000);
        assert_eq!(c.n_bins(), 501);
        c.noverlap = Some(512);
        assert!(c.validate().is_err());
    }
}
