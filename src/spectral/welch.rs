//! The Welch accumulator: feed chunks of all channels, finish to the cross-spectral matrix.
//!
//! Per segment and channel: detrend, window, zero-pad to nfft, one real FFT. Then for every
//! requested pair (a, b) the product conj(X_a)·X_b is accumulated (or kept, for the median).
//! The plan, the segment buffers and the FFT scratch are made in [`Welch::new`]; the
//! per-segment loop allocates nothing (except, for `average = median`, the stored segment
//! estimates).

use std::sync::Arc;

use num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};

use super::result::{ChannelId, CrossSpectra};
use super::{Average, Scaling, SpectralError, WelchConfig};

/// Which channel pairs to estimate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pairs {
    /// Every channel with every channel (upper triangle with the diagonal).
    All,
    /// Only the auto-spectra.
    AutoOnly,
    /// The given (x, y) pairs; the auto-spectra of every channel named are added.
    Some(Vec<(usize, usize)>),
}

/// The streaming Welch estimator.
pub struct Welch {
    config: WelchConfig,
    channels: Vec<ChannelId>,
    pairs: Vec<(usize, usize)>,
    window: Vec<f64>,
    fft: Arc<dyn RealToComplex<f64>>,
    seg: Vec<f64>,
    spectra: Vec<Vec<Complex64>>,
    scratch: Vec<Complex64>,
    pending: Vec<Vec<f64>>,
    start: usize,
    sums: Vec<Vec<Complex64>>,
    per_segment: Vec<Vec<Complex64>>,
    n_segments: usize,
    n_samples: usize,
    /// Segments of each contiguous run (the current run last; see [`Welch::break_run`]).
    run_segments: Vec<usize>,
    /// Samples inside at least one segment.
    covered: usize,
}

/// The pair list a [`Pairs`] selection implies for `n` channels: autos first (in channel
/// order), then cross pairs in the order given (or the upper triangle, row by row).
pub fn pair_list(n: usize, pairs: &Pairs) -> Vec<(usize, usize)> {
    match pairs {
        Pairs::All => {
            let mut v: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
            for i in 0..n {
                for j in i + 1..n {
                    v.push((i, j));
                }
            }
            v
        }
        Pairs::AutoOnly => (0..n).map(|i| (i, i)).collect(),
        Pairs::Some(list) => {
            let mut used: Vec<usize> = list.iter().flat_map(|&(a, b)| [a, b]).collect();
            used.sort_unstable();
            used.dedup();
            let mut v: Vec<(usize, usize)> = used.into_iter().map(|i| (i, i)).collect();
            for &p in list {
                if p.0 != p.1 && !v.contains(&p) {
                    v.push(p);
                }
            }
            v
        }
    }
}

impl Welch {
    /// An accumulator for `channels` with the given settings and pairs.
    ///
    /// # Errors
    /// [`SpectralError::Config`] for inconsistent settings or a pair index out of range.
    pub fn new(
        config: WelchConfig,
        channels: Vec<ChannelId>,
        pairs: &Pairs,
    ) -> Result<Welch, SpectralError> {
        config.validate()?;
        let n = channels.len();
        if n == 0 {
            return Err(SpectralError::Config {
                detail: "no channels".into(),
            });
        }
        let pairs = pair_list(n, pairs);
        if pairs.len().saturating_mul(config.n_bins()) > super::config::MAX_PAIR_BINS {
            return Err(SpectralError::Config {
                detail: format!(
                    "{} channel pairs × {} frequency bins is more than {} sums; lower nfft or name fewer pairs",
                    pairs.len(),
                    config.n_bins(),
                    super::config::MAX_PAIR_BINS
                ),
            });
        }
        if let Some(&(a, b)) = pairs.iter().find(|&&(a, b)| a >= n || b >= n) {
            return Err(SpectralError::Config {
                detail: format!("pair ({a}, {b}) out of range for {n} channels"),
            });
        }
        let nfft = config.nfft();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nfft);
        let bins = config.n_bins();
        Ok(Welch {
            window: config.window.periodic(config.nperseg),
            seg: fft.make_input_vec(),
            spectra: vec![fft.make_output_vec(); n],
            scratch: fft.make_scratch_vec(),
            fft,
            pending: vec![Vec::with_capacity(2 * config.nperseg); n],
            start: 0,
            sums: vec![vec![Complex64::new(0.0, 0.0); bins]; pairs.len()],
            per_segment: vec![
                Vec::new();
                if config.average == Average::Median {
                    pairs.len()
                } else {
                    0
                }
            ],
            n_segments: 0,
            n_samples: 0,
            run_segments: vec![0],
            covered: 0,
            pairs,
            channels,
            config,
        })
    }

    /// Number of channels expected by [`Welch::push`].
    pub fn n_channels(&self) -> usize {
        self.channels.len()
    }

    /// Feeds the next `chunk[c]` samples of every channel c (equal lengths, SI units).
    ///
    /// # Errors
    /// [`SpectralError::Chunk`] if the number of channels or the chunk lengths differ.
    pub fn push(&mut self, chunk: &[&[f64]]) -> Result<(), SpectralError> {
        if chunk.len() != self.channels.len() {
            return Err(SpectralError::Chunk {
                detail: format!(
                    "expected {} channels, got {}",
                    self.channels.len(),
                    chunk.len()
                ),
            });
        }
        let len = chunk[0].len();
        if let Some((i, c)) = chunk.iter().enumerate().find(|(_, c)| c.len() != len) {
            return Err(SpectralError::Chunk {
                detail: format!(
                    "channel '{}' has {} samples in this chunk, '{}' has {len}",
                    self.channels[i].name,
                    c.len(),
                    self.channels[0].name
                ),
            });
        }
        let nperseg = self.config.nperseg;
        let step = self.config.step();
        // Bounded sub-blocks, so that a whole trial pushed as one chunk is never copied whole.
        const BLOCK: usize = 16384;
        let mut offset = 0;
        while offset < len {
            let take = BLOCK.min(len - offset);
            for (p, c) in self.pending.iter_mut().zip(chunk) {
                p.extend_from_slice(&c[offset..offset + take]);
            }
            offset += take;
            while self.pending[0].len() - self.start >= nperseg {
                self.process_segment();
                self.start += step;
            }
            let s = self.start;
            if s > 0 {
                for p in self.pending.iter_mut() {
                    p.drain(..s);
                }
                self.start = 0;
            }
        }
        self.n_samples += len;
        Ok(())
    }

    fn process_segment(&mut self) {
        let nperseg = self.config.nperseg;
        for (c, pending) in self.pending.iter().enumerate() {
            let seg = &mut self.seg;
            seg[..nperseg].copy_from_slice(&pending[self.start..self.start + nperseg]);
            self.config.detrend.apply(&mut seg[..nperseg]);
            for (x, w) in seg[..nperseg].iter_mut().zip(&self.window) {
                *x *= w;
            }
            seg[nperseg..].iter_mut().for_each(|x| *x = 0.0);
            self.fft
                .process_with_scratch(seg, &mut self.spectra[c], &mut self.scratch)
                .expect("buffers sized by the plan");
        }
        let median = self.config.average == Average::Median;
        for (p, &(a, b)) in self.pairs.iter().enumerate() {
            let (xa, xb) = (&self.spectra[a], &self.spectra[b]);
            if median {
                self.per_segment[p].extend(xa.iter().zip(xb).map(|(u, v)| u.conj() * v));
            } else {
                for ((s, u), v) in self.sums[p].iter_mut().zip(xa).zip(xb) {
                    *s += u.conj() * v;
                }
            }
        }
        let run = self.run_segments.last_mut().expect("a current run");
        self.covered += if *run == 0 {
            nperseg
        } else {
            self.config.step()
        };
        *run += 1;
        self.n_segments += 1;
    }

    /// Feeds `chunk` (as [`Welch::push`]) whose first sample is sample `first` of the record,
    /// ending the run before each sample index in `run_starts` (the gaps of a split record).
    ///
    /// # Errors
    /// As [`Welch::push`].
    pub fn push_runs(
        &mut self,
        chunk: &[&[f64]],
        first: usize,
        run_starts: &[usize],
    ) -> Result<(), SpectralError> {
        let len = chunk.first().map_or(0, |c| c.len());
        let mut at = 0;
        for &g in run_starts {
            let Some(cut) = g.checked_sub(first).filter(|&c| c < len) else {
                continue;
            };
            if cut > at {
                let part: Vec<&[f64]> = chunk.iter().map(|c| &c[at..cut]).collect();
                self.push(&part)?;
            }
            self.break_run();
            at = cut;
        }
        let part: Vec<&[f64]> = chunk.iter().map(|c| &c[at..]).collect();
        self.push(&part)
    }

    /// Sets the sample rate [Hz] the estimate is scaled with at [`Welch::finish`]: a streamed
    /// record's rate is known only at its end (the accumulated sums do not depend on it).
    pub fn set_fs_hz(&mut self, fs_hz: f64) {
        self.config.fs_hz = fs_hz;
    }

    /// Ends the current contiguous run (a gap in the record follows): the samples not yet in a
    /// segment are dropped, so that no segment spans the gap. The next [`Welch::push`] starts a
    /// new run.
    pub fn break_run(&mut self) {
        for p in self.pending.iter_mut() {
            p.clear();
        }
        self.start = 0;
        if self.run_segments.last().is_some_and(|&k| k > 0) {
            self.run_segments.push(0);
        }
    }

    /// The settings.
    pub fn config(&self) -> &WelchConfig {
        &self.config
    }

    /// Segments processed so far.
    pub fn n_segments(&self) -> usize {
        self.n_segments
    }

    /// Finishes the estimate.
    ///
    /// # Errors
    /// [`SpectralError::TooShort`] if fewer samples than one segment were fed.
    pub fn finish(self) -> Result<CrossSpectra, SpectralError> {
        let cfg = &self.config;
        if self.n_segments == 0 {
            return Err(SpectralError::TooShort {
                samples: self.n_samples,
                nperseg: cfg.nperseg,
            });
        }
        let nfft = cfg.nfft();
        let bins = cfg.n_bins();
        let base = match cfg.scaling {
            Scaling::Density => 1.0 / (cfg.fs_hz * self.window.iter().map(|w| w * w).sum::<f64>()),
            Scaling::Spectrum => 1.0 / self.window.iter().sum::<f64>().powi(2),
        };
        // One-sided: double every bin except DC and, for even nfft, Nyquist.
        let factor = |k: usize| {
            if k == 0 || (nfft.is_multiple_of(2) && k == bins - 1) {
                base
            } else {
                2.0 * base
            }
        };
        let k_seg = self.n_segments;
        let values: Vec<Vec<Complex64>> = match cfg.average {
            Average::Mean => self
                .sums
                .into_iter()
                .map(|s| {
                    s.into_iter()
                        .enumerate()
                        .map(|(k, v)| v * (factor(k) / k_seg as f64))
                        .collect()
                })
                .collect(),
            Average::Median => {
                let bias = median_bias(k_seg);
                self.per_segment
                    .iter()
                    .map(|segs| {
                        let mut re = vec![0.0; k_seg];
                        let mut im = vec![0.0; k_seg];
                        (0..bins)
                            .map(|k| {
                                for s in 0..k_seg {
                                    let v = segs[s * bins + k];
                                    re[s] = v.re;
                                    im[s] = v.im;
                                }
                                Complex64::new(median(&mut re), median(&mut im))
                                    * (factor(k) / bias)
                            })
                            .collect()
                    })
                    .collect()
            }
        };
        // runs are independent: their degrees of freedom add (one run: Welch's formula)
        let edof = self
            .run_segments
            .iter()
            .filter(|&&k| k > 0)
            .map(|&k| super::ci::welch_edof(&self.window, cfg.step(), k))
            .sum();
        let runs_used = self.run_segments.iter().filter(|&&k| k > 0).count();
        Ok(CrossSpectra {
            samples_used: self.covered,
            runs_used,
            freqs_hz: cfg.freqs_hz(),
            channels: self.channels,
            pairs: self.pairs,
            values,
            n_segments: k_seg,
            edof,
            config: self.config,
        })
    }
}

/// Median of `v` (mean of the two middle values for an even count), reordering `v`.
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let mid = n / 2;
    let (_, &mut hi, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    if n % 2 == 1 {
        hi
    } else {
        let lo = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}

/// The bias of the median of `n` exponentially distributed estimates relative to their mean:
/// 1 + Σ_{i=1}^{⌊(n−1)/2⌋} (1/(2i+1) − 1/(2i)), as scipy's `_median_bias`.
///
/// # References
/// Allen, B. et al. (2005). FINDCHIRP: an algorithm for detection of gravitational waves from
/// inspiraling compact binaries. arXiv gr-qc/0509116, Appendix B.
pub fn median_bias(n: usize) -> f64 {
    1.0 + (1..=(n.saturating_sub(1)) / 2)
        .map(|i| {
            let ii = 2.0 * i as f64;
            1.0 / (ii + 1.0) - 1.0 / ii
        })
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_bias_values() {
        assert_eq!(median_bias(1), 1.0);
        assert_eq!(median_bias(2), 1.0);
        assert!((median_bias(3) - (1.0 + 1.0 / 3.0 - 0.5)).abs() < 1e-15);
        // → ln 2 for many segments
        assert!((median_bias(100001) - std::f64::consts::LN_2).abs() < 1e-5);
    }

    #[test]
    fn median_even_and_odd() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }

    #[test]
    fn pair_lists() {
        assert_eq!(
            pair_list(3, &Pairs::All),
            vec![(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
        );
        assert_eq!(
            pair_list(4, &Pairs::Some(vec![(3, 1)])),
            vec![(1, 1), (3, 3), (3, 1)]
        );
    }
}
