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

    /// The settings at a sample rate: `self` with `fs_hz` replaced and, when `segment_s` is
    /// given, nperseg the nearest whole number of samples to that duration (at least 1).
    pub fn at_rate(&self, fs_hz: f64, segment_s: Option<f64>) -> WelchConfig {
        WelchConfig {
            fs_hz,
            nperseg: segment_s.map_or(self.nperseg, |t| ((t * fs_hz).round() as usize).max(1)),
            ..self.clone()
        }
    }

    /// The one line printed under every figure and on every report page: the settings and,
    /// when given, the number of segments averaged and the equivalent degrees of freedom.
    /// Averaging and scaling are named only when they are not scipy's defaults (mean, density).
    pub fn card(&self, averages: Option<(usize, f64)>) -> Card<'_> {
        Card {
            config: self,
            averages,
        }
    }
}

/// The estimator a command is asked for beside cobble's defaults (`--nperseg` or
/// `--segment-s`, `--noverlap`, `--window`), the same on every command that estimates spectra
/// of a trial (`report`, `fit`, `figures overlay`): resolved at each trial's own rate by
/// [`Segmenting::config`], so one `--segment-s 20` gives 0.05 Hz bins at 100 Hz and at 200 Hz.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Segmenting {
    /// Samples per segment (default 512).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nperseg: Option<usize>,
    /// Segment length [s] instead of `nperseg`, rounded to whole samples at the trial's rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment_s: Option<f64>,
    /// Samples shared by consecutive segments (default nperseg / 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noverlap: Option<usize>,
    /// Segment window (default Hann).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<Window>,
}

impl Segmenting {
    /// Whether nothing is asked beyond the defaults.
    pub fn is_default(&self) -> bool {
        *self == Segmenting::default()
    }

    /// The Welch settings at `fs_hz` [Hz]: cobble's defaults ([`WelchConfig::new`]) with what
    /// is asked, validated ([`WelchConfig::validate`]).
    pub fn config(&self, fs_hz: f64) -> Result<WelchConfig, SpectralError> {
        if let (Some(_), Some(_)) = (self.nperseg, self.segment_s) {
            return Err(SpectralError::Config {
                detail: "give --nperseg or --segment-s, not both".into(),
            });
        }
        if let Some(t) = self.segment_s.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(SpectralError::Config {
                detail: format!("--segment-s {t} must be a positive duration in s"),
            });
        }
        let mut c = WelchConfig::new(fs_hz);
        if let Some(n) = self.nperseg {
            c.nperseg = n;
        }
        let c = WelchConfig {
            noverlap: self.noverlap,
            window: self.window.unwrap_or(c.window),
            ..c.at_rate(fs_hz, self.segment_s)
        };
        c.validate()?;
        Ok(c)
    }

    /// What was asked, as the options would be written (`--segment-s 20 --window hamming`);
    /// empty for the defaults. Shown beside the settings in force on cards and pages.
    pub fn asked(&self) -> String {
        let mut v = Vec::new();
        if let Some(n) = self.nperseg {
            v.push(format!("--nperseg {n}"));
        }
        if let Some(t) = self.segment_s {
            v.push(format!("--segment-s {}", crate::units::short(t)));
        }
        if let Some(n) = self.noverlap {
            v.push(format!("--noverlap {n}"));
        }
        if let Some(w) = self.window {
            v.push(format!("--window {w}"));
        }
        v.join(" ")
    }
}

/// [`WelchConfig::card`]: "Welch: hann window, nperseg 512, overlap 256, nfft 512, df 0.1953
/// Hz, 36 averages (edof 65), detrend constant, fs 100 Hz".
#[derive(Debug, Clone, Copy)]
pub struct Card<'a> {
    config: &'a WelchConfig,
    averages: Option<(usize, f64)>,
}

impl std::fmt::Display for Card<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let c = self.config;
        write!(
            f,
            "Welch: {} window, nperseg {}, overlap {}, nfft {}, df {:.4} Hz",
            c.window,
            c.nperseg,
            c.noverlap(),
            c.nfft(),
            c.df_hz()
        )?;
        if let Some((n, edof)) = self.averages {
            write!(f, ", {n} averages (edof {edof:.0})")?;
        }
        write!(f, ", detrend {}", c.detrend)?;
        if c.average != Average::Mean {
            write!(f, ", {} averaging", c.average)?;
        }
        if c.scaling != Scaling::Density {
            write!(f, ", {} scaling", c.scaling)?;
        }
        write!(f, ", fs {} Hz", crate::units::short(c.fs_hz))
    }
}

impl std::fmt::Display for WelchConfig {
    /// The settings' card without the averages ([`WelchConfig::card`]).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.card(None).fmt(f)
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

    /// The card names what it was made with; averaging and scaling only off scipy's defaults.
    #[test]
    fn the_card_says_how_an_estimate_was_made() {
        let c = WelchConfig::new(100.0);
        assert_eq!(
            c.card(Some((36, 65.2))).to_string(),
            "Welch: hann window, nperseg 512, overlap 256, nfft 512, df 0.1953 Hz, 36 averages (edof 65), detrend constant, fs 100 Hz"
        );
        let m = WelchConfig {
            average: Average::Median,
            scaling: Scaling::Spectrum,
            ..c.at_rate(50.0, Some(4.0))
        };
        assert_eq!(
            m.to_string(),
            "Welch: hann window, nperseg 200, overlap 100, nfft 200, df 0.2500 Hz, detrend constant, median averaging, spectrum scaling, fs 50 Hz"
        );
        assert_eq!(c.at_rate(100.0, Some(0.001)).nperseg, 1);
        assert_eq!(c.at_rate(20.0, None).nperseg, 512);
    }
}
