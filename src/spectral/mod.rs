//! Spectral engine: [`WelchConfig`] → [`Welch`] accumulator → [`CrossSpectra`].
//!
//! Fed by [`crate::trial`]; read by the tidy table, the figures, the fit and the report.
//!
//! # Conventions (those of scipy.signal.welch / csd / coherence)
//! - Segments of `nperseg` samples step by `nperseg − noverlap`; only full segments are used
//!   (scipy's `welch` with its default `boundary=None, padded=False`).
//! - Each segment is detrended (`constant` by default), multiplied by the periodic window
//!   (`get_window(..., fftbins=True)`), zero-padded to `nfft`, and transformed by one real FFT.
//! - Cross spectrum **`Pxy = conj(X)·Y`**: phase arg Pxy > 0 means y leads x.
//! - Scaling `density`: × 1/(fs Σw²) [unit²/Hz]; `spectrum`: × 1/(Σw)² [unit²].
//! - One-sided: every bin doubled except DC and, for even `nfft`, Nyquist.
//! - Average `mean`, or `median` of the real and imaginary parts, divided by the median bias
//!   1 + Σ(1/(2i+1) − 1/(2i)) (scipy's `_median_bias`).
//! - Coherence γ² = |Pxy|²/(Pxx·Pyy) from the same averaged matrix: each channel is transformed
//!   once per segment, however many pairs it is in (scipy transforms it again for every call).

mod blocks;
mod ci;
mod config;
mod detrend;
pub mod lines;
mod result;
pub mod stats;
mod welch;
mod window;

pub use blocks::{estimate_blocks, BlockWelch};
pub use ci::{chi2_interval_factors, coherence_significance, welch_edof};
pub use config::{Average, Card, Scaling, Segmenting, WelchConfig};
pub use detrend::Detrend;
pub use result::{ChannelId, CrossSpectra};
pub use welch::{median_bias, pair_list, Pairs, Welch};
pub use window::{bin_offsets, spectral_weights, Window};

use crate::ingest::stream::BLOCK_ROWS;
use crate::trial::Trial;

/// Errors of the spectral engine.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectralError {
    /// Inconsistent settings.
    #[error("spectral settings: {detail}")]
    Config {
        /// What is wrong.
        detail: String,
    },
    /// A chunk that does not fit the accumulator.
    #[error("spectral input: {detail}")]
    Chunk {
        /// What is wrong.
        detail: String,
    },
    /// Fewer samples than one segment.
    #[error(
        "{samples} samples is shorter than one segment of nperseg = {nperseg}; lower --nperseg"
    )]
    TooShort {
        /// Samples fed.
        samples: usize,
        /// Segment length.
        nperseg: usize,
    },
    /// A trial shorter than one segment.
    #[error(
        "{}: {samples} samples is shorter than one segment of nperseg = {nperseg}; lower --nperseg", path.display()
    )]
    ShortTrial {
        /// The log.
        path: std::path::PathBuf,
        /// Samples in the trial.
        samples: usize,
        /// Segment length.
        nperseg: usize,
    },
    /// A trial split at gaps into runs each shorter than one segment.
    #[error(
        "{}: no run between the {gaps} gaps is as long as one segment of nperseg = {nperseg} (longest {longest} samples); lower --nperseg", path.display()
    )]
    ShortRuns {
        /// The log.
        path: std::path::PathBuf,
        /// The gaps.
        gaps: usize,
        /// The longest run [samples].
        longest: usize,
        /// Segment length.
        nperseg: usize,
    },
}

impl SpectralError {
    /// The error for a trial of `samples` samples that gave no segment: [`Self::ShortTrial`],
    /// or [`Self::ShortRuns`] when gaps (the first samples of the runs after them, `starts`)
    /// split it into runs too short.
    pub fn no_segment(
        path: &std::path::Path,
        samples: usize,
        starts: &[usize],
        nperseg: usize,
    ) -> SpectralError {
        if starts.is_empty() {
            return SpectralError::ShortTrial {
                path: path.to_path_buf(),
                samples,
                nperseg,
            };
        }
        let mut bounds = vec![0];
        bounds.extend(starts.iter().copied().filter(|&s| s <= samples));
        bounds.push(samples);
        let longest = bounds.windows(2).map(|w| w[1].saturating_sub(w[0])).max();
        SpectralError::ShortRuns {
            path: path.to_path_buf(),
            gaps: starts.len(),
            longest: longest.unwrap_or(0),
            nperseg,
        }
    }
}

/// Estimates the spectra of `trial` for the given pairs (channel indices of the trial). The
/// trial is fed to the accumulator in blocks, as a streaming reader would.
pub fn estimate(
    trial: &Trial,
    config: &WelchConfig,
    pairs: &Pairs,
) -> Result<CrossSpectra, SpectralError> {
    let ids = ChannelId::of_trial(trial);
    let n = trial.n_samples();
    if n < config.nperseg {
        return Err(SpectralError::ShortTrial {
            path: trial.source.clone(),
            samples: n,
            nperseg: config.nperseg,
        });
    }
    let mut w = Welch::new(config.clone(), ids, pairs)?;
    // a record split at its gaps: segments inside each run only
    let run_starts: Vec<usize> = trial.gaps.iter().map(|g| g.index).collect();
    for (start, chunk) in trial.blocks(BLOCK_ROWS) {
        w.push_runs(&chunk, start, &run_starts)?;
    }
    if w.n_segments() == 0 {
        return Err(SpectralError::ShortTrial {
            path: trial.source.clone(),
            samples: trial.runs().iter().map(|r| r.len()).max().unwrap_or(0),
            nperseg: config.nperseg,
        });
    }
    w.finish()
}
