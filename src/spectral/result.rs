//! The finished estimate: the cross-spectral matrix and the quantities derived from it.
//! `auto`, `cross`, `coherence` and `h1` are thin views over the one matrix.

use num_complex::Complex64;

use super::WelchConfig;
use crate::units::Quantity;

/// A channel as the spectral engine knows it: a name and a quantity (for units).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelId {
    /// Channel name.
    pub name: String,
    /// Physical quantity (SI unit of the samples).
    pub quantity: Quantity,
    /// The unit of the samples: the quantity's SI symbol, or the log's spelling of a unit
    /// cobble does not convert (`kn`, `rpm`).
    pub unit: String,
}

impl ChannelId {
    /// A channel of `quantity`, its samples in the quantity's SI unit.
    pub fn new(name: impl Into<String>, quantity: Quantity) -> ChannelId {
        ChannelId {
            name: name.into(),
            quantity,
            unit: quantity.si_symbol().to_string(),
        }
    }

    /// The ids of a trial's channels, in order (its samples are not looked at: a streamed
    /// record's head will do).
    pub fn of_trial(trial: &crate::trial::Trial) -> Vec<ChannelId> {
        trial
            .channels
            .iter()
            .map(|c| ChannelId {
                name: c.name.clone(),
                quantity: c.quantity,
                unit: c.unit().to_string(),
            })
            .collect()
    }
}

/// Auto- and cross-spectra of a set of channels, one-sided, `Pxy = conj(X)·Y`.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    /// Bin frequencies [Hz].
    pub freqs_hz: Vec<f64>,
    /// The channels, indexed by the pairs.
    pub channels: Vec<ChannelId>,
    /// Estimated (x, y) pairs; every channel's auto pair (i, i) is among them.
    pub pairs: Vec<(usize, usize)>,
    /// `values[p][k]`: S_xy of pair p at bin k [unit_x·unit_y/Hz for density scaling].
    pub values: Vec<Vec<Complex64>>,
    /// Number of averaged segments K.
    pub n_segments: usize,
    /// Samples inside at least one segment (the record's length used).
    pub samples_used: usize,
    /// Contiguous runs of the record that gave at least one segment (1 without gaps).
    pub runs_used: usize,
    /// Equivalent degrees of freedom ν of each auto-spectral estimate (Welch 1967).
    pub edof: f64,
    /// The settings used.
    pub config: WelchConfig,
}

impl CrossSpectra {
    /// The estimate over the segments of all `parts` together (estimates of one set of pairs
    /// and settings, e.g. time blocks of one log): values averaged with their segment counts
    /// as weights, segments and degrees of freedom added. `None` for no parts or parts that do
    /// not match.
    pub fn pooled(parts: &[&CrossSpectra]) -> Option<CrossSpectra> {
        let first = *parts.first()?;
        if parts.iter().any(|p| {
            p.pairs != first.pairs
                || p.freqs_hz.len() != first.freqs_hz.len()
                || p.config != first.config
        }) {
            return None;
        }
        let total: usize = parts.iter().map(|p| p.n_segments).sum();
        if total == 0 {
            return None;
        }
        let values = (0..first.values.len())
            .map(|pi| {
                (0..first.freqs_hz.len())
                    .map(|k| {
                        parts
                            .iter()
                            .map(|p| p.values[pi][k] * p.n_segments as f64)
                            .sum::<Complex64>()
                            / total as f64
                    })
                    .collect()
            })
            .collect();
        Some(CrossSpectra {
            values,
            n_segments: total,
            samples_used: parts.iter().map(|p| p.samples_used).sum(),
            runs_used: parts.iter().map(|p| p.runs_used).sum(),
            edof: parts.iter().map(|p| p.edof).sum(),
            ..first.clone()
        })
    }

    /// Index of channel `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }

    /// S_xy for channel indices (x, y): the stored pair, or the conjugate of (y, x).
    pub fn cross(&self, x: usize, y: usize) -> Option<Vec<Complex64>> {
        if let Some(p) = self.pairs.iter().position(|&q| q == (x, y)) {
            return Some(self.values[p].clone());
        }
        let p = self.pairs.iter().position(|&q| q == (y, x))?;
        Some(self.values[p].iter().map(|v| v.conj()).collect())
    }

    /// S_xx of channel `i` (real).
    ///
    /// # Panics
    /// If `i` is not a channel index.
    pub fn auto(&self, i: usize) -> Vec<f64> {
        let p = self
            .pairs
            .iter()
            .position(|&q| q == (i, i))
            .expect("every channel has its auto pair");
        self.values[p].iter().map(|v| v.re).collect()
    }

    /// Coherence γ²_xy = |S_xy|² / (S_xx S_yy) ∈ [0, 1] (0 where either auto-spectrum is 0).
    pub fn coherence(&self, x: usize, y: usize) -> Option<Vec<f64>> {
        let sxy = self.cross(x, y)?;
        let (sxx, syy) = (self.auto(x), self.auto(y));
        Some(
            sxy.iter()
                .zip(sxx.iter().zip(&syy))
                .map(|(s, (a, b))| {
                    let d = a * b;
                    if d > 0.0 {
                        (s.norm_sqr() / d).min(1.0)
                    } else {
                        0.0
                    }
                })
                .collect(),
        )
    }

    /// Transfer function estimate H1 = S_xy / S_xx (y per unit x).
    pub fn h1(&self, x: usize, y: usize) -> Option<Vec<Complex64>> {
        let sxy = self.cross(x, y)?;
        let sxx = self.auto(x);
        Some(
            sxy.iter()
                .zip(&sxx)
                .map(|(s, &a)| {
                    if a > 0.0 {
                        s / a
                    } else {
                        Complex64::new(f64::NAN, f64::NAN)
                    }
                })
                .collect(),
        )
    }

    /// Effective number of independent averages n_d = ν/2.
    pub fn n_effective(&self) -> f64 {
        self.edof / 2.0
    }

    /// Coherence below which an estimate is not significant at level `alpha` (0.05 for 95 %):
    /// 1 − α^{1/(n_d − 1)} with n_d the effective number of averages.
    pub fn coherence_significance(&self, alpha: f64) -> f64 {
        super::ci::coherence_significance(self.n_effective(), alpha)
    }

    /// χ² confidence interval (lower, upper factors) of the auto-spectra at `level` (0.95):
    /// S·ν/χ²_{ν,1−α/2} … S·ν/χ²_{ν,α/2}. Multiply an estimate by the factors.
    pub fn psd_interval_factors(&self, level: f64) -> (f64, f64) {
        super::ci::chi2_interval_factors(self.edof, level)
    }

    /// The unit of pair (x, y)'s values, e.g. `Pa^2/Hz`.
    pub fn unit(&self, x: usize, y: usize) -> String {
        crate::units::pair_unit(
            &self.channels[x].unit,
            &self.channels[y].unit,
            self.config.scaling == super::Scaling::Density,
        )
    }
}
