//! The measured side of a fit: relative transfer functions (`rtf`) or log auto-spectra (`psd`)
//! on the fit band, with their statistical weights, and the Welch bins the model is averaged over.

use num_complex::Complex64;

use super::FitError;
use crate::spectral::CrossSpectra;

/// The Welch bins of the fit band and the estimate's window kernel: the model is evaluated on a
/// uniform sub-grid of `per_bin` points per bin spacing and averaged over ±`half_width` bins with
/// the weights |W|² (MODEL.md §11.5). Adjacent bins share sub-grid points.
#[derive(Debug, Clone)]
pub struct BinGrid {
    /// Bin frequencies [Hz], consecutive Welch bins.
    pub bins: Vec<f64>,
    /// Bin spacing [Hz].
    pub df_hz: f64,
    /// Sub-grid points per bin spacing.
    pub per_bin: usize,
    /// Kernel half width [bins].
    pub half_width: usize,
    /// Kernel weights on the offsets −half_width·df … +half_width·df, normalised to sum 1.
    pub weights: Vec<f64>,
}

impl BinGrid {
    /// The grid of the bins of `s` in `band`, and their indices into `s`.
    pub fn new(s: &CrossSpectra, band: (f64, f64)) -> (BinGrid, Vec<usize>) {
        let (half_width, per_bin) = (2, 6);
        let df = s.config.df_hz();
        let offsets = crate::spectral::bin_offsets(df, half_width, per_bin);
        let weights = crate::spectral::spectral_weights(
            &s.config.window.periodic(s.config.nperseg),
            s.config.fs_hz,
            &offsets,
        );
        let idx: Vec<usize> = (0..s.freqs_hz.len())
            .filter(|&k| (band.0..=band.1).contains(&s.freqs_hz[k]))
            .collect();
        let grid = BinGrid {
            bins: idx.iter().map(|&k| s.freqs_hz[k]).collect(),
            df_hz: df,
            per_bin,
            half_width,
            weights,
        };
        (grid, idx)
    }

    /// The shared sub-grid [Hz] (kept above 1 mHz: the model needs f > 0). Bin k's kernel is
    /// `fine[k·per_bin .. k·per_bin + weights.len()]`.
    pub fn fine(&self) -> Vec<f64> {
        let Some(&first) = self.bins.first() else {
            return Vec::new();
        };
        let n = (self.bins.len() - 1) * self.per_bin + self.weights.len();
        let start = first - (self.half_width as f64) * self.df_hz;
        (0..n)
            .map(|i| (start + i as f64 * self.df_hz / self.per_bin as f64).max(1e-3))
            .collect()
    }
}

/// The measured relative transfer functions T_{y|x} = S_xy/S_xx on the fit band.
#[derive(Debug, Clone)]
pub struct RtfData {
    /// Bins and kernel.
    pub grid: BinGrid,
    /// (reference, other) indices into the model channels.
    pub pairs: Vec<(usize, usize)>,
    /// Measured T per pair and bin (NaN where the bin is excluded).
    pub t: Vec<Vec<Complex64>>,
    /// Standard deviation of each real component, per pair and bin: the Bendat–Piersol
    /// |T|·√((1 − γ²)/(2γ²n_d)).
    pub sigma: Vec<Vec<f64>>,
}

impl RtfData {
    /// T_{y|x} of `pairs` (indices of the spectra's channels) over [f_lo, f_hi]; bins whose
    /// coherence is below the 95 % significance level are left out.
    pub fn new(
        s: &CrossSpectra,
        pairs: &[(usize, usize)],
        band: (f64, f64),
    ) -> Result<RtfData, FitError> {
        let (grid, idx) = BinGrid::new(s, band);
        let n_d = s.n_effective();
        let sig = s.coherence_significance(0.05);
        let mut t = Vec::new();
        let mut sigma = Vec::new();
        for &(x, y) in pairs {
            let h = s
                .h1(x, y)
                .ok_or_else(|| FitError::Data("pair not estimated".into()))?;
            let g = s
                .coherence(x, y)
                .ok_or_else(|| FitError::Data("pair not estimated".into()))?;
            let mut tv = Vec::with_capacity(idx.len());
            let mut sv = Vec::with_capacity(idx.len());
            for &k in &idx {
                if g[k] > sig && g[k] < 1.0 {
                    tv.push(h[k]);
                    sv.push(h[k].norm() * ((1.0 - g[k]) / (2.0 * g[k] * n_d)).sqrt());
                } else {
                    tv.push(Complex64::new(f64::NAN, f64::NAN));
                    sv.push(f64::NAN);
                }
            }
            t.push(tv);
            sigma.push(sv);
        }
        let used: usize = sigma
            .iter()
            .map(|v| v.iter().filter(|x| x.is_finite()).count())
            .sum();
        if used < 10 {
            return Err(FitError::Data(format!(
                "only {used} bins with significant coherence in {}–{} Hz",
                band.0, band.1
            )));
        }
        Ok(RtfData {
            grid,
            pairs: pairs.to_vec(),
            t,
            sigma,
        })
    }
}

/// Measured auto-spectra on the fit band, compared in logarithm: var(ln Ŝ) ≈ 1/n_d.
#[derive(Debug, Clone)]
pub struct PsdData {
    /// Bins and kernel.
    pub grid: BinGrid,
    /// Channels (indices into the model channels).
    pub channels: Vec<usize>,
    /// ln S per channel and bin (NaN where S ≤ 0).
    pub log_s: Vec<Vec<f64>>,
    /// √n_d: the weight of every log residual.
    pub weight: f64,
}

impl PsdData {
    /// ln S of `channels` over [f_lo, f_hi].
    pub fn new(
        s: &CrossSpectra,
        channels: &[usize],
        band: (f64, f64),
    ) -> Result<PsdData, FitError> {
        let (grid, idx) = BinGrid::new(s, band);
        if grid.bins.len() < 5 {
            return Err(FitError::Data(format!(
                "only {} bins in {}–{} Hz",
                grid.bins.len(),
                band.0,
                band.1
            )));
        }
        let log_s = channels
            .iter()
            .map(|&c| {
                let p = s.auto(c);
                idx.iter()
                    .map(|&k| if p[k] > 0.0 { p[k].ln() } else { f64::NAN })
                    .collect()
            })
            .collect();
        Ok(PsdData {
            grid,
            channels: channels.to_vec(),
            log_s,
            weight: s.n_effective().sqrt(),
        })
    }
}

/// What one trial contributes to a fit.
#[derive(Debug, Clone)]
pub enum Measured {
    /// Relative transfer functions.
    Rtf(RtfData),
    /// Log auto-spectra.
    Psd(PsdData),
}

impl Measured {
    /// The bins and kernel.
    pub fn grid(&self) -> &BinGrid {
        match self {
            Measured::Rtf(d) => &d.grid,
            Measured::Psd(d) => &d.grid,
        }
    }

    /// The model (cross-)spectra this objective needs, as channel pairs.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        match self {
            Measured::Rtf(d) => d
                .pairs
                .iter()
                .flat_map(|&(x, y)| [(x, y), (x, x)])
                .collect(),
            Measured::Psd(d) => d.channels.iter().map(|&c| (c, c)).collect(),
        }
    }

    /// The objective's name.
    pub fn name(&self) -> &'static str {
        match self {
            Measured::Rtf(_) => "rtf",
            Measured::Psd(_) => "psd",
        }
    }
}
