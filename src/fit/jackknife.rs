//! The misfit-aware ("honest") uncertainty of a fit: a delete-one block jackknife over time,
//! and one over frequency bands ([`band_covariance`]).
//!
//! The record is cut into B contiguous blocks (at most [`MAX_BLOCKS`], each with at least
//! [`MIN_SEGMENTS`] Welch segments), each holding its share of the whole estimate's segments
//! ([`crate::spectral::BlockWelch`]: pooled, the blocks are the whole estimate), and for each
//! block the data are re-formed from the other B − 1 (their segments pooled). The fit is
//! re-solved on each delete-one data set by one Gauss–Newton step from the optimum,
//! Δ_b = −(JᵀJ)⁻¹ Jᵀ (r_b − r̂), with the model side, its Jacobian J, the gap rms σ and the
//! residual weights held at the full fit's (the linearised jackknife). The jackknife
//! covariance (B − 1)/B Σ (Δ_b − Δ̄)(Δ_b − Δ̄)ᵀ is what the estimate actually scatters by over
//! independent stretches of the record, whatever the model gets wrong: it does not assume the
//! residuals are the model's noise, which the sandwich and the classical covariance do. Its
//! interval uses Student's t with B − 1 degrees of freedom (per trial, added over the trials of
//! a joint fit), as a variance from B pseudo-values must.
//!
//! Assumptions: blocks are long against the cushion's correlation times (seconds), so they
//! are nearly independent (neighbours share the half segment where their boundary segments
//! overlap, as all the estimate's segments do); the optimum moves little when one block is left out (the linear
//! step); a discrepancy that biases every block alike is invisible to any resampling of one
//! trial (the cross-validation and the verdict's χ² are for that).

use nalgebra::{DMatrix, DVector};

use super::data::Measured;
use super::{FitError, FitTrial, FreeParam, Problem};
use crate::spectral::CrossSpectra;

/// The most blocks of the jackknife: a 120 s record of 512-sample segments at 100 Hz (45
/// segments) gets 11 of about 13 s, each still several of the cushion's correlation times.
/// More blocks make the jackknife's variance less noisy (B − 1 degrees of freedom) and its t
/// quantile smaller (2.365 at 8 blocks, 2.228 at 11), so that on well-specified data the
/// misfit-aware interval stays near the statistical one.
pub const MAX_BLOCKS: usize = 16;
/// The fewest Welch segments in a block.
pub const MIN_SEGMENTS: usize = 4;
/// The fewest blocks for a jackknife at all (with fewer, the honest interval is the
/// statistical one).
pub const MIN_BLOCKS: usize = 4;

/// The number of blocks for a record of `n_segments` Welch segments: as many as fit
/// [`MIN_SEGMENTS`] each, at most [`MAX_BLOCKS`]; 0 when fewer than [`MIN_BLOCKS`] fit.
pub fn n_blocks(n_segments: usize) -> usize {
    let b = (n_segments / MIN_SEGMENTS).min(MAX_BLOCKS);
    if b >= MIN_BLOCKS {
        b
    } else {
        0
    }
}

/// The delete-one spectra of `blocks`: for each block, the other blocks pooled.
pub fn delete_one(blocks: &[CrossSpectra]) -> Vec<CrossSpectra> {
    (0..blocks.len())
        .filter_map(|b| {
            let others: Vec<&CrossSpectra> = blocks
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != b)
                .map(|(_, s)| s)
                .collect();
            CrossSpectra::pooled(&others)
        })
        .collect()
}

/// `full`'s data with the measured values of `other` (same objective and bins): weights and the
/// bins left out stay the full fit's, so that residuals stay comparable bin by bin. Where
/// `other` has no value at a bin the full data have, the full value is kept.
pub fn with_values_of(full: &Measured, other: &Measured) -> Measured {
    match (full, other) {
        (Measured::Rtf(f), Measured::Rtf(o)) => {
            let mut d = f.clone();
            for (pi, row) in d.t.iter_mut().enumerate() {
                for (k, v) in row.iter_mut().enumerate() {
                    let w = o.t.get(pi).and_then(|r| r.get(k)).copied();
                    if let Some(w) = w.filter(|w| w.re.is_finite() && w.im.is_finite()) {
                        if v.re.is_finite() {
                            *v = w;
                        }
                    }
                }
            }
            Measured::Rtf(d)
        }
        (Measured::Psd(f), Measured::Psd(o)) => {
            let mut d = f.clone();
            for (ci, row) in d.log_s.iter_mut().enumerate() {
                for (k, v) in row.iter_mut().enumerate() {
                    let w = o.log_s.get(ci).and_then(|r| r.get(k)).copied();
                    if let Some(w) = w.filter(|w| w.is_finite()) {
                        if v.is_finite() {
                            *v = w;
                        }
                    }
                }
            }
            Measured::Psd(d)
        }
        _ => full.clone(),
    }
}

/// Student's t quantile of 0.975 for `dof` degrees of freedom (1.96 beyond 30).
pub fn t975(dof: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::INFINITY,
        d if d <= 30 => T[d - 1],
        _ => 1.96,
    }
}

/// The jackknife covariance of the parameters (unscaled) at the optimum `p` of `problem` with
/// total Jacobian `j` and residuals `r`, and its degrees of freedom; `None` when no trial has
/// delete-one data (`FitTrial::jackknife`).
pub fn covariance(
    problem: &Problem<'_>,
    free: &[FreeParam],
    p: &[f64],
    j: &DMatrix<f64>,
    r: &DVector<f64>,
) -> Result<Option<(DMatrix<f64>, usize)>, FitError> {
    let trials = problem.trials;
    if trials.iter().all(|t| t.jackknife.is_empty()) {
        return Ok(None);
    }
    let k = free.len();
    let scale: Vec<f64> = p.iter().map(|v| v.abs().max(1e-300)).collect();
    let js = DMatrix::from_fn(j.nrows(), k, |i, c| j[(i, c)] * scale[c]);
    let mut a = js.transpose() * &js;
    let ridge = 1e-12 * a.trace().max(1e-300) / k as f64;
    for c in 0..k {
        a[(c, c)] += ridge;
    }
    let Some(inv) = a.try_inverse() else {
        return Ok(None);
    };
    let step = inv * js.transpose();
    let mut cov = DMatrix::<f64>::zeros(k, k);
    let mut dof = 0;
    for (t, trial) in trials.iter().enumerate() {
        let nb = trial.jackknife.len();
        if nb < MIN_BLOCKS {
            continue;
        }
        let mut deltas = Vec::with_capacity(nb);
        for data in &trial.jackknife {
            let mut swapped: Vec<FitTrial> = trials.to_vec();
            swapped[t] = FitTrial {
                data: with_values_of(&trial.data, data),
                jackknife: Vec::new(),
                ..trial.clone()
            };
            let pr = Problem::new(&swapped, free, problem.sigma.clone(), p);
            let rb = pr.residuals_at(p).ok_or_else(|| {
                FitError::Data(format!(
                    "the model failed in the jackknife: {}",
                    pr.last_failure().unwrap_or_default()
                ))
            })?;
            if rb.len() != r.len() {
                return Err(FitError::Data(
                    "jackknife: delete-one residuals do not match the fit's".into(),
                ));
            }
            deltas.push(-(&step * (rb - r)));
        }
        let mean = deltas
            .iter()
            .fold(DVector::<f64>::zeros(k), |acc, d| acc + d)
            / nb as f64;
        for d in &deltas {
            let e = d - &mean;
            cov += &e * e.transpose() * ((nb - 1) as f64 / nb as f64);
        }
        dof += nb - 1;
    }
    if dof == 0 {
        return Ok(None);
    }
    Ok(Some((
        DMatrix::from_fn(k, k, |i, c| cov[(i, c)] * scale[i] * scale[c]),
        dof,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_counts_and_t_quantiles() {
        // 120 s at 100 Hz, 512-sample segments: 45 segments, 11 blocks of 4 or more
        assert_eq!(n_blocks(45), 11);
        assert_eq!(n_blocks(100), MAX_BLOCKS);
        assert_eq!(n_blocks(20), 5);
        assert_eq!(n_blocks(15), 0);
        assert_eq!(t975(7), 2.365);
        assert_eq!(t975(100), 1.96);
        assert!(t975(0).is_infinite());
    }
}

/// Contiguous frequency bands of the band jackknife per trial.
pub const BANDS: usize = 10;

/// The delete-one-band jackknife covariance of the scaled parameters and its degrees of
/// freedom: the fit band of every trial cut into [`BANDS`] contiguous bands of bins, and for
/// each band g the optimum re-solved without its residuals by one Gauss–Newton step,
/// Δ_g = (JᵀJ − J_gᵀJ_g)⁻¹ J_gᵀ r_g (Jᵀr = 0 at the optimum); the covariance
/// (G − 1)/G Σ (Δ_g − Δ̄)(Δ_g − Δ̄)ᵀ.
///
/// Why, beside the jackknife over time: a discrepancy that biases every stretch of the record
/// alike (a mechanism the model lacks, a wrong held parameter) is invisible to resampling in
/// time, but it rarely pulls every part of the spectrum alike. Where the model is right, each
/// band informs the parameters consistently and this is one more estimate of the statistical
/// variance; where it is not, the bands disagree, and their scatter is the structural part of
/// the uncertainty. `None` with fewer than 4 bands or a singular reduced system.
pub fn band_covariance(
    scaled: &DMatrix<f64>,
    r: &DVector<f64>,
    bins: &[(usize, usize)],
    bins_per_trial: &[usize],
) -> Option<(DMatrix<f64>, usize)> {
    let (n, k) = (scaled.nrows(), scaled.ncols());
    let group = |&(t, b): &(usize, usize)| {
        let nb = bins_per_trial.get(t).copied().unwrap_or(1).max(1);
        t * BANDS + (b * BANDS / nb).min(BANDS - 1)
    };
    let n_groups = bins_per_trial.len() * BANDS;
    let mut a_g = vec![DMatrix::<f64>::zeros(k, k); n_groups];
    let mut g_g = vec![DVector::<f64>::zeros(k); n_groups];
    let mut used = vec![false; n_groups];
    for i in 0..n {
        let g = group(&bins[i]);
        let row = scaled.row(i).transpose();
        a_g[g] += &row * row.transpose();
        g_g[g] += &row * r[i];
        used[g] = true;
    }
    let a: DMatrix<f64> = a_g.iter().fold(DMatrix::zeros(k, k), |s, m| s + m);
    let ridge = 1e-12 * a.trace().max(1e-300) / k as f64;
    let deltas: Vec<DVector<f64>> = (0..n_groups)
        .filter(|&g| used[g])
        .map(|g| {
            let mut m = &a - &a_g[g];
            for c in 0..k {
                m[(c, c)] += ridge;
            }
            m.lu().solve(&g_g[g])
        })
        .collect::<Option<Vec<_>>>()?;
    let g = deltas.len();
    if g < MIN_BLOCKS {
        return None;
    }
    let mean = deltas.iter().fold(DVector::zeros(k), |s, d| s + d) / g as f64;
    let mut cov = DMatrix::<f64>::zeros(k, k);
    for d in &deltas {
        let e = d - &mean;
        cov += &e * e.transpose();
    }
    Some((cov * ((g - 1) as f64 / g as f64), g - 1))
}

#[cfg(test)]
mod band_tests {
    use super::*;

    /// A straight-line fit y = a + b x over 100 bins: with residuals that are pure noise the band
    /// jackknife's variance of the slope is near the classical σ²/Σ(x − x̄)²; with a parabola the
    /// line cannot follow, the bands disagree and it grows far beyond that.
    #[test]
    fn the_band_jackknife_sees_a_discrepancy_the_noise_does_not_explain() {
        let n = 100;
        let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let j = DMatrix::from_fn(n, 2, |i, c| if c == 0 { 1.0 } else { x[i] });
        let bins: Vec<(usize, usize)> = (0..n).map(|i| (0, i)).collect();
        let fit = |y: &DVector<f64>| {
            let jt = j.transpose();
            let p = (&jt * &j).lu().solve(&(&jt * y)).unwrap();
            y - &j * p
        };
        // deterministic pseudo-noise of unit variance
        let noise: Vec<f64> = (0..n)
            .map(|i| ((i * 7919 % 101) as f64 / 100.0 - 0.5) * 12f64.sqrt())
            .collect();
        let r = fit(&DVector::from_vec(noise.clone()));
        let (cov, dof) = band_covariance(&j, &r, &bins, &[n]).unwrap();
        assert_eq!(dof, BANDS - 1);
        let sxx: f64 = x.iter().map(|v| (v - 0.495).powi(2)).sum();
        let s2 = r.norm_squared() / (n - 2) as f64;
        let ratio = cov[(1, 1)] / (s2 / sxx);
        assert!((0.3..3.0).contains(&ratio), "noise: {ratio}");
        let curved = DVector::from_fn(n, |i, _| 20.0 * (x[i] - 0.5).powi(2) + noise[i]);
        let r = fit(&curved);
        let (cov2, _) = band_covariance(&j, &r, &bins, &[n]).unwrap();
        let s2c = r.norm_squared() / (n - 2) as f64;
        // the discrepancy inflates the scatter more than it inflates the residual variance
        assert!(
            cov2[(1, 1)] / (s2c / sxx) > 3.0,
            "{}",
            cov2[(1, 1)] / (s2c / sxx)
        );
    }
}
