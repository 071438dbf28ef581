//! Cross-validation: how well a fitted craft predicts a trial the fit did not see.
//!
//! The held-out trial's objective data (the same objective, band and pairs as the fit) are
//! compared with the model of the fitted craft at the held-out trial's own condition. Nothing
//! of the craft is adjusted to the held-out data; only its sea state, which is a condition and
//! not a craft property, is estimated from the held-out trial's auto-spectra when the fit
//! estimated the sea of its own trials ([`super::sea`]). The normalised residuals are the
//! fit's own (Bendat–Piersol σ of T for `rtf`, √n_d of ln S for `psd`), so χ²/dof near 1 means
//! the held-out data agree with the fitted model to within their own noise, and above
//! [`super::verdict::GROSS_MISFIT_CHI2`] that the fitted parameters do not carry over.

use super::data::Measured;
use super::problem::{trial_residuals, FitTrial};
use super::sea::{self, SeaEstimate};
use super::FitError;
use crate::model::{Condition, Model};

/// χ²/dof of one channel (pair) of a held-out trial.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelChi2 {
    /// The channel (the second of the pair).
    pub channel: String,
    /// The reference channel of an `rtf` pair.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    /// χ²/dof over the channel's residuals.
    pub chi2_per_dof: f64,
    /// Its residuals (two per bin for `rtf`: real and imaginary part).
    pub n_residuals: usize,
}

/// The normalised residuals of one channel against frequency, for the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualCurve {
    /// Legend label (`acc_bow/p_aft`, or the channel).
    pub label: String,
    /// Bin frequencies [Hz] (kept bins only).
    pub freqs_hz: Vec<f64>,
    /// `rtf`: the rms of the real and imaginary residual, √((r_re² + r_im²)/2) ≥ 0; `psd`: the
    /// signed log residual (ln S_measured − ln S_model)·√n_d. Both have rms 1 under a
    /// well-specified model.
    pub r: Vec<f64>,
}

/// The prediction of one held-out trial.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Prediction {
    /// The held-out trial.
    pub trial: String,
    /// χ²/dof over all its residuals (dof: the residuals; no parameter was fitted to them).
    pub chi2_per_dof: f64,
    /// The number of residuals (real and imaginary parts over the bins of every pair).
    pub n_residuals: usize,
    /// Per channel (pair).
    pub channels: Vec<ChannelChi2>,
    /// The held-out trial's sea, when it was estimated from its auto-spectra.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sea: Option<SeaEstimate>,
    /// Whether the prediction holds: χ²/dof at most [`super::verdict::GROSS_MISFIT_CHI2`].
    pub ok: bool,
    /// Residual curves per channel (not serialised; the figure draws them).
    #[serde(skip)]
    pub curves: Vec<ResidualCurve>,
}

/// How many residuals each pair (`rtf`) or channel (`psd`) of `data` contributes, in the order
/// [`trial_residuals`] writes them.
fn residual_counts(data: &Measured) -> Vec<usize> {
    match data {
        Measured::Rtf(d) => d
            .sigma
            .iter()
            .map(|s| 2 * s.iter().filter(|v| v.is_finite()).count())
            .collect(),
        Measured::Psd(d) => d
            .log_s
            .iter()
            .map(|s| s.iter().filter(|v| v.is_finite()).count())
            .collect(),
    }
}

/// Predicts `trial` (its `base`: the fitted craft at the trial's condition). With `sea_data`
/// (the trial's auto-spectra on the same craft), the trial's H_s and T_p are first estimated
/// from them.
pub fn predict(trial: &FitTrial, sea_data: Option<&FitTrial>) -> Result<Prediction, FitError> {
    let (trial, sea) = match sea_data {
        Some(psd) => {
            let (s, _) = sea::estimate(psd)?;
            (sea::with_sea(trial, &s)?, Some(s))
        }
        None => (trial.clone(), None),
    };
    let craft = &trial.base;
    let model = Model::new(craft, &Condition::of_craft(craft));
    let lin = model.linearise(&craft.solver, None)?;
    let mut r = Vec::new();
    let mut bins = Vec::new();
    trial_residuals(&trial, craft, lin.sigma, &mut r, &mut bins)?;
    let names = |i: usize| trial.channels[i].name.clone();
    let groups: Vec<(String, Option<String>)> = match &trial.data {
        Measured::Rtf(d) => d
            .pairs
            .iter()
            .map(|&(x, y)| (names(y), Some(names(x))))
            .collect(),
        Measured::Psd(d) => d.channels.iter().map(|&c| (names(c), None)).collect(),
    };
    let grid = trial.data.grid();
    let rtf = matches!(trial.data, Measured::Rtf(_));
    let mut channels = Vec::new();
    let mut curves = Vec::new();
    let mut at = 0;
    for ((channel, reference), n) in groups.into_iter().zip(residual_counts(&trial.data)) {
        let part = &r[at..at + n];
        let part_bins = &bins[at..at + n];
        at += n;
        let chi2 = part.iter().map(|v| v * v).sum::<f64>();
        let label = match &reference {
            Some(x) => format!("{channel}/{x}"),
            None => channel.clone(),
        };
        let (freqs_hz, rr) = if rtf {
            part.chunks(2)
                .zip(part_bins.chunks(2))
                .map(|(v, k)| (grid.bins[k[0]], ((v[0] * v[0] + v[1] * v[1]) / 2.0).sqrt()))
                .unzip()
        } else {
            part.iter()
                .zip(part_bins)
                .map(|(v, &k)| (grid.bins[k], *v))
                .unzip()
        };
        curves.push(ResidualCurve {
            label,
            freqs_hz,
            r: rr,
        });
        channels.push(ChannelChi2 {
            channel,
            reference,
            chi2_per_dof: if n > 0 { chi2 / n as f64 } else { f64::NAN },
            n_residuals: n,
        });
    }
    let n = r.len();
    if n == 0 {
        return Err(FitError::Data(format!(
            "{}: no bin of the held-out trial can be compared",
            trial.name
        )));
    }
    let chi2_per_dof = r.iter().map(|v| v * v).sum::<f64>() / n as f64;
    Ok(Prediction {
        trial: trial.name.clone(),
        chi2_per_dof,
        n_residuals: n,
        channels,
        sea,
        ok: chi2_per_dof <= super::verdict::GROSS_MISFIT_CHI2,
        curves,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::data::{BinGrid, PsdData, RtfData};
    use num_complex::Complex64;

    fn grid(n: usize) -> BinGrid {
        BinGrid {
            bins: (0..n).map(|k| 1.0 + k as f64).collect(),
            df_hz: 1.0,
            per_bin: 1,
            half_width: 0,
            weights: vec![1.0],
        }
    }

    #[test]
    fn residual_counts_skip_left_out_bins() {
        let nan = f64::NAN;
        let rtf = Measured::Rtf(RtfData {
            grid: grid(3),
            pairs: vec![(0, 1), (0, 2)],
            t: vec![vec![Complex64::new(1.0, 0.0); 3]; 2],
            sigma: vec![vec![1.0, nan, 1.0], vec![nan, nan, 1.0]],
        });
        assert_eq!(residual_counts(&rtf), vec![4, 2]);
        let psd = Measured::Psd(PsdData {
            grid: grid(3),
            channels: vec![0, 1],
            log_s: vec![vec![0.0, 1.0, nan], vec![0.0; 3]],
            weight: 1.0,
        });
        assert_eq!(residual_counts(&psd), vec![2, 3]);
    }
}
