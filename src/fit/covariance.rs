//! The covariance of a fit's estimates: the statistical one (a sandwich over the bins'
//! correlated residuals), and the misfit-aware one, per parameter the widest of a long-bandwidth
//! sandwich, two jackknives (over time blocks of the record and over frequency bands) and the
//! statistical one plus a model-discrepancy term (a correlated discrepancy estimated from the
//! residuals' autocorrelation beyond the window kernel's reach).

use nalgebra::{DMatrix, DVector};

use super::{jackknife, FitError, FreeParam, Problem};

/// Bins up to this far apart carry correlated residuals (the Hann kernel spans ±2 bins).
pub const LAG: usize = 3;

/// The covariance of the parameters scaled by `scale` (|p|), from the scaled Jacobian `scaled`
/// (rows: residuals `r` at (trial, bin) `bins`; `bins_per_trial` bins in each trial).
///
/// Sandwich (Newey–West) covariance A⁻¹ M A⁻¹ with A = JᵀJ (plus a whisper of ridge, so that a
/// direction the data do not inform gets a huge variance and the flag instead of breaking the
/// inverse). M sums the residual scores g_i = J_iᵀ r_i per trial and bin over every block (all
/// pairs share the reference channel's estimation error at a bin, so their residuals are
/// correlated), then over bins up to [`LAG`] apart with Bartlett weights. Counting every residual
/// as independent made the intervals too narrow by a factor of about 2 in a 20-seed study. The
/// variance of each parameter is the larger of the sandwich's and the classical χ²-scaled
/// (JᵀJ)⁻¹ one (the meat is itself estimated from ~100 bins and can come out low); the
/// correlations are the sandwich's. `None` when A cannot be inverted.
pub fn sandwich_covariance(
    scaled: &DMatrix<f64>,
    r: &DVector<f64>,
    bins: &[(usize, usize)],
    bins_per_trial: &[usize],
) -> Option<DMatrix<f64>> {
    let scores = bin_scores(scaled, r, bins, bins_per_trial);
    hac_covariance(scaled, r, &scores, LAG)
}

/// The misfit-aware covariance and its bandwidth [bins]: the same sandwich with the Bartlett
/// bandwidth chosen from the data (Andrews' AR(1) plug-in rule on the bin scores), never below
/// [`LAG`]. When the model is exactly the data's, the scores are correlated only over the
/// window kernel's few bins and the bandwidth stays near [`LAG`]; when it is not (a held
/// nuisance parameter that is wrong, a mechanism the model lacks), the residuals follow a
/// smooth discrepancy across frequency, neighbouring scores share it, and the long bandwidth
/// counts that discrepancy as the correlated error it is (a model-discrepancy variance in the
/// sense of Kennedy and O'Hagan, estimated from the residuals). It widens, never shifts, the
/// interval: a discrepancy that biases every bin alike cannot be seen from one trial.
pub fn honest_covariance(
    scaled: &DMatrix<f64>,
    r: &DVector<f64>,
    bins: &[(usize, usize)],
    bins_per_trial: &[usize],
) -> Option<(DMatrix<f64>, usize)> {
    let scores = bin_scores(scaled, r, bins, bins_per_trial);
    let lag = andrews_bandwidth(&scores).max(LAG);
    hac_covariance(scaled, r, &scores, lag).map(|c| (c, lag))
}

/// The residual scores g = Σ J_iᵀ r_i per trial and bin.
fn bin_scores(
    scaled: &DMatrix<f64>,
    r: &DVector<f64>,
    bins: &[(usize, usize)],
    bins_per_trial: &[usize],
) -> Vec<Vec<DVector<f64>>> {
    let k = scaled.ncols();
    let mut scores: Vec<Vec<DVector<f64>>> = bins_per_trial
        .iter()
        .map(|&nb| vec![DVector::<f64>::zeros(k); nb])
        .collect();
    for (i, &(t, bin)) in bins.iter().enumerate() {
        scores[t][bin] += scaled.row(i).transpose() * r[i];
    }
    scores
}

/// Andrews' (1991) plug-in bandwidth of the Bartlett kernel, 1.1447 (α n)^(1/3), from AR(1)
/// fits of each score component along the bins (ρ kept within ±0.97; at most half the bins).
fn andrews_bandwidth(scores: &[Vec<DVector<f64>>]) -> usize {
    let Some(k) = scores.iter().flatten().next().map(|g| g.len()) else {
        return 0;
    };
    let n = scores.iter().map(Vec::len).max().unwrap_or(0);
    let (mut num, mut den) = (0.0, 0.0);
    for c in 0..k {
        let (mut s01, mut s00, mut m) = (0.0, 0.0, 0usize);
        for by_bin in scores {
            for w in by_bin.windows(2) {
                s01 += w[0][c] * w[1][c];
                s00 += w[0][c] * w[0][c];
                m += 1;
            }
        }
        if s00 <= 0.0 || m == 0 {
            continue;
        }
        let rho = (s01 / s00).clamp(-0.97, 0.97);
        let var = (1.0 - rho * rho) * s00 / m as f64;
        let v2 = var * var;
        num += 4.0 * rho * rho * v2 / ((1.0 - rho).powi(6) * (1.0 + rho).powi(2));
        den += v2 / (1.0 - rho).powi(4);
    }
    if den <= 0.0 {
        return 0;
    }
    let l = 1.1447 * (num / den * n as f64).cbrt();
    (l.ceil() as usize).min(n / 2)
}

/// A⁻¹ M A⁻¹ with the Bartlett meat of bandwidth `lag` over `scores`, floored at the
/// χ²-scaled (JᵀJ)⁻¹ ([`sandwich_covariance`]).
fn hac_covariance(
    scaled: &DMatrix<f64>,
    r: &DVector<f64>,
    scores: &[Vec<DVector<f64>>],
    lag: usize,
) -> Option<DMatrix<f64>> {
    let (n, k) = (scaled.nrows(), scaled.ncols());
    let dof = n.saturating_sub(k).max(1);
    let red = r.norm_squared() / dof as f64;
    let mut a = scaled.transpose() * scaled;
    let ridge = 1e-12 * a.trace().max(1e-300) / k as f64;
    for c in 0..k {
        a[(c, c)] += ridge;
    }
    let mut meat = DMatrix::<f64>::zeros(k, k);
    for by_bin in scores {
        for (b, gb) in by_bin.iter().enumerate() {
            meat += gb * gb.transpose();
            for l in 1..=lag {
                if let Some(gl) = by_bin.get(b + l) {
                    let w = 1.0 - l as f64 / (lag + 1) as f64;
                    let cross = gb * gl.transpose();
                    meat += (&cross + cross.transpose()) * w;
                }
            }
        }
    }
    let small = n as f64 / dof as f64;
    a.try_inverse().map(|inv| {
        let sw = &inv * &meat * &inv * small;
        let f: Vec<f64> = (0..k)
            .map(|c| {
                let classic = inv[(c, c)] * red;
                (classic / sw[(c, c)]).max(1.0).sqrt()
            })
            .collect();
        DMatrix::from_fn(k, k, |i, j| sw[(i, j)] * f[i] * f[j])
    })
}

/// The model discrepancy the residuals show: an exponentially correlated process across the
/// bins of each residual series, δ with E[δ_b δ_b'] = σ_d² φ^|b − b'| (in units of the
/// residuals' standard errors).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Discrepancy {
    /// Its variance σ_d², in units of the residuals' standard errors squared (0: none seen).
    pub variance: f64,
    /// Its correlation from one bin to the next, φ.
    pub phi: f64,
}

impl Discrepancy {
    /// Its correlation length −1/ln φ [bins].
    pub fn length_bins(&self) -> f64 {
        if self.phi > 0.0 {
            -1.0 / self.phi.ln()
        } else {
            0.0
        }
    }
}

/// The residual series: consecutive residuals of one trial whose bins do not decrease (one
/// channel pair's, or one channel's, run over the fit band), each split into its components (the
/// real and imaginary parts of an rtf residual share a bin and come in that order). Returns per
/// series the rows, in bin order.
fn residual_series(bins: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut current: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
    let flush = |c: &mut [Vec<usize>; 2], out: &mut Vec<Vec<usize>>| {
        for v in c.iter_mut() {
            if !v.is_empty() {
                out.push(std::mem::take(v));
            }
        }
    };
    for (i, &(t, b)) in bins.iter().enumerate() {
        let restart = i > 0 && (bins[i - 1].0 != t || b < bins[i - 1].1);
        if restart {
            flush(&mut current, &mut out);
        }
        let second = i > 0 && !restart && bins[i - 1] == (t, b);
        current[usize::from(second)].push(i);
    }
    flush(&mut current, &mut out);
    out
}

/// The model discrepancy seen in residuals `r` at (trial, bin) `bins`: the autocorrelation of
/// the residuals along each series, pooled, at lags beyond [`LAG`] (where the estimation noise,
/// correlated only through the window kernel, has none) fitted by σ_d² φ^l (least squares on
/// its logarithm over the lags that are significant at 3σ of a white sequence, from
/// [`LAG`] + 1 on, at least three of them). None seen (variance 0) when fewer are significant.
pub fn discrepancy(r: &DVector<f64>, bins: &[(usize, usize)]) -> Discrepancy {
    let none = Discrepancy {
        variance: 0.0,
        phi: 0.0,
    };
    let series = residual_series(bins);
    let max_len = series.iter().map(Vec::len).max().unwrap_or(0);
    let max_lag = (max_len / 3).min(200);
    if max_lag <= LAG + 3 {
        return none;
    }
    let (mut sum, mut count) = (vec![0.0; max_lag + 1], vec![0usize; max_lag + 1]);
    for rows in &series {
        for (a, &i) in rows.iter().enumerate() {
            for &j in &rows[a..] {
                let l = bins[j].1 - bins[i].1;
                if l > max_lag {
                    break;
                }
                sum[l] += r[i] * r[j];
                count[l] += 1;
            }
        }
    }
    if count[0] == 0 || sum[0] <= 0.0 {
        return none;
    }
    let c0 = sum[0] / count[0] as f64;
    let mut pts = Vec::new();
    for l in LAG + 1..=max_lag {
        if count[l] < 10 {
            break;
        }
        let rho = sum[l] / count[l] as f64 / c0;
        if rho <= 3.0 / (count[l] as f64).sqrt() {
            break;
        }
        pts.push((l as f64, rho.ln(), count[l] as f64));
    }
    if pts.len() < 3 {
        return none;
    }
    // weighted least squares of ln ρ(l) = ln v + l ln φ
    let w: f64 = pts.iter().map(|p| p.2).sum();
    let (mx, my) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + p.0 * p.2 / w, a.1 + p.1 * p.2 / w)
    });
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| {
        (
            a.0 + p.2 * (p.0 - mx) * (p.1 - my),
            a.1 + p.2 * (p.0 - mx).powi(2),
        )
    });
    let phi = (sxy / sxx).exp().clamp(1e-3, 0.999);
    let variance = ((my - mx * phi.ln()).exp() * c0).min(c0);
    Discrepancy { variance, phi }
}

/// The covariance a discrepancy `d` of the residuals adds to the estimates: A⁻¹ M A⁻¹ with
/// M = Σ over the series of Σ_ij σ_d² φ^|b_i − b_j| J_iᵀ J_j. This is the Kennedy–O'Hagan
/// reading of a misfit: the discrepancy is a random function of frequency whose projection on
/// the parameters' directions is as large as the stationary covariance the residuals show
/// implies. That projection is what a bias is made of, and the residuals at the optimum cannot
/// show it (they are orthogonal to J), so unlike the sandwich and the jackknives this term sees a
/// discrepancy that pulls every band alike, at the price of assuming its size. None when A
/// cannot be inverted.
pub fn discrepancy_covariance(
    scaled: &DMatrix<f64>,
    bins: &[(usize, usize)],
    d: &Discrepancy,
) -> Option<DMatrix<f64>> {
    let k = scaled.ncols();
    let mut meat = DMatrix::<f64>::zeros(k, k);
    if d.variance > 0.0 {
        let cut = if d.phi > 0.0 {
            (1e-6f64.ln() / d.phi.ln()).ceil() as usize
        } else {
            0
        };
        for rows in residual_series(bins) {
            for (a, &i) in rows.iter().enumerate() {
                let ji = scaled.row(i).transpose();
                meat += &ji * ji.transpose() * d.variance;
                for &j in &rows[a + 1..] {
                    let l = bins[j].1 - bins[i].1;
                    if l > cut {
                        break;
                    }
                    let cross = &ji * scaled.row(j) * (d.variance * d.phi.powi(l as i32));
                    meat += &cross + cross.transpose();
                }
            }
        }
    }
    let mut a = scaled.transpose() * scaled;
    let ridge = 1e-12 * a.trace().max(1e-300) / k as f64;
    for c in 0..k {
        a[(c, c)] += ridge;
    }
    a.try_inverse().map(|inv| &inv * meat * &inv)
}

/// The covariances of a fit at its optimum, in the parameters' own units.
#[derive(Debug, Clone)]
pub struct Covariances {
    /// The statistical covariance ([`sandwich_covariance`]); none when JᵀJ is singular.
    pub statistical: Option<DMatrix<f64>>,
    /// The misfit-aware covariance ([`widest`] of [`honest_covariance`] and the jackknives).
    pub honest: Option<DMatrix<f64>>,
    /// The bandwidth of the misfit-aware sandwich [bins].
    pub bandwidth_bins: usize,
    /// Degrees of freedom of the block jackknife (0: none).
    pub jackknife_dof: usize,
    /// Degrees of freedom of the band jackknife (0: none).
    pub band_jackknife_dof: usize,
    /// Singular values of the Jacobian scaled by |p|.
    pub singular_values: Vec<f64>,
    /// The model discrepancy the residuals show ([`discrepancy`]).
    pub discrepancy: Discrepancy,
    /// Per parameter, the standard errors the misfit-aware one is the widest of (empty
    /// without a misfit-aware covariance).
    pub candidates: Vec<Candidates>,
}

/// Degrees of freedom given to the statistical-plus-discrepancy covariance in [`widest`]: many
/// (its t quantile is the normal one).
const DISCREPANCY_DOF: usize = 1000;

impl Covariances {
    /// At parameters `p` with the unscaled total Jacobian `jp` of the residuals `r` (at
    /// (trial, bin) `bins`; `per_trial` bins in each trial): the Jacobian is scaled by |p| so
    /// that parameters of any magnitude condition alike, and the results scaled back.
    pub fn at(
        problem: &Problem<'_>,
        free: &[FreeParam],
        p: &[f64],
        jp: &DMatrix<f64>,
        r: &DVector<f64>,
        bins: &[(usize, usize)],
        per_trial: &[usize],
    ) -> Result<Covariances, FitError> {
        let (n, k) = (r.len(), free.len());
        let scale: Vec<f64> = p.iter().map(|v| v.abs().max(1e-300)).collect();
        let scaled = DMatrix::from_fn(n, k, |i, c| jp[(i, c)] * scale[c]);
        let unscale =
            |c: DMatrix<f64>| DMatrix::from_fn(k, k, |i, j| c[(i, j)] * scale[i] * scale[j]);
        let statistical = sandwich_covariance(&scaled, r, bins, per_trial).map(unscale);
        let hac = honest_covariance(&scaled, r, bins, per_trial);
        let jack = jackknife::covariance(problem, free, p, jp, r)?;
        let bands = jackknife::band_covariance(&scaled, r, bins, per_trial)
            .map(|(m, dof)| (unscale(m), dof));
        // the statistical covariance plus the discrepancy's (no t inflation: its size is
        // assumed, not estimated from a few blocks); none when no discrepancy is seen (it
        // would be the statistical one, which the misfit-aware one never falls below anyway)
        let disc = discrepancy(r, bins);
        let with_disc = statistical
            .as_ref()
            .filter(|_| disc.variance > 0.0)
            .zip(discrepancy_covariance(&scaled, bins, &disc).map(unscale))
            .map(|(s, d)| (s + d, DISCREPANCY_DOF));
        let hac = hac.map(|(m, lag)| (unscale(m), lag));
        let candidates = hac.as_ref().map_or_else(Vec::new, |(h, _)| {
            Candidates::of(h, jack.as_ref(), bands.as_ref(), with_disc.as_ref())
        });
        Ok(Covariances {
            bandwidth_bins: hac.as_ref().map_or(LAG, |h| h.1),
            honest: hac.map(|(h, _)| widest(&h, &candidates)),
            candidates,
            discrepancy: disc,
            statistical,
            jackknife_dof: jack.map_or(0, |j| j.1),
            band_jackknife_dof: bands.map_or(0, |j| j.1),
            singular_values: scaled
                .svd(false, false)
                .singular_values
                .iter()
                .copied()
                .collect(),
        })
    }
}

/// The standard errors a parameter's misfit-aware one is the widest of ([`widest`]), each in
/// the parameter's units and, for a jackknife, through t₀.₉₇₅(dof)/1.96 so that ±1.96 of it is
/// the t interval; `None` where that estimate was not made. Before the sea's share
/// ([`crate::fit::sea`]) and a richer model's shift ([`crate::fit::refine`]) are added.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidates {
    /// The sandwich with the data's bandwidth ([`honest_covariance`]).
    pub sandwich: f64,
    /// The delete-one block jackknife over time ([`jackknife::covariance`]).
    pub block_jackknife: Option<f64>,
    /// The delete-one-band jackknife over frequency ([`jackknife::band_covariance`]).
    pub band_jackknife: Option<f64>,
    /// The statistical standard error with the residuals' discrepancy added ([`discrepancy`]);
    /// `None` when the residuals show none.
    pub discrepancy: Option<f64>,
}

impl Candidates {
    /// The candidates of each parameter from the sandwich `hac` and the (covariance, dof) of
    /// the block and band jackknives and of the statistical-plus-discrepancy covariance.
    pub fn of(
        hac: &DMatrix<f64>,
        block: Option<&(DMatrix<f64>, usize)>,
        band: Option<&(DMatrix<f64>, usize)>,
        discrepancy: Option<&(DMatrix<f64>, usize)>,
    ) -> Vec<Candidates> {
        let sd = |m: Option<&(DMatrix<f64>, usize)>, c: usize| {
            m.map(|(m, dof)| m[(c, c)].max(0.0).sqrt() * jackknife::t975(*dof) / 1.96)
        };
        (0..hac.nrows())
            .map(|c| Candidates {
                sandwich: hac[(c, c)].max(0.0).sqrt(),
                block_jackknife: sd(block, c),
                band_jackknife: sd(band, c),
                discrepancy: sd(discrepancy, c),
            })
            .collect()
    }

    /// The widest standard error and its name (`sandwich`, `block jackknife`, `band
    /// jackknife`, `discrepancy`; the earlier one of equals).
    pub fn widest(&self) -> (f64, &'static str) {
        [
            (self.block_jackknife, "block jackknife"),
            (self.band_jackknife, "band jackknife"),
            (self.discrepancy, "discrepancy"),
        ]
        .into_iter()
        .filter_map(|(v, name)| v.filter(|v| v.is_finite()).map(|v| (v, name)))
        .fold((self.sandwich, "sandwich"), |best, c| {
            if c.0 > best.0 {
                c
            } else {
                best
            }
        })
    }
}

/// The misfit-aware covariance: per parameter the widest of its `candidates`, with the
/// sandwich `hac`'s correlations (a non-finite one, from a zero variance, is 0).
pub fn widest(hac: &DMatrix<f64>, candidates: &[Candidates]) -> DMatrix<f64> {
    let k = hac.nrows();
    let sd: Vec<f64> = candidates.iter().map(|c| c.widest().0).collect();
    DMatrix::from_fn(k, k, |i, j| {
        let rho = hac[(i, j)] / (hac[(i, i)] * hac[(j, j)]).sqrt();
        let rho = if i == j || !rho.is_finite() {
            f64::from(u8::from(i == j))
        } else {
            rho
        };
        rho * sd[i] * sd[j]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A straight-line regression: the Jacobian X (n × 2), residuals of iid noise at the fit.
    fn regression(
        n: usize,
        repeat: usize,
        seed: u64,
    ) -> (DMatrix<f64>, DVector<f64>, Vec<(usize, usize)>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.3).unwrap();
        let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let e: Vec<f64> = (0..n).map(|_| noise.sample(&mut rng)).collect();
        // `repeat` rows per bin share the bin's error (the pairs of one reference channel)
        let rows = n * repeat;
        let j = DMatrix::from_fn(rows, 2, |i, c| if c == 0 { x[i / repeat] } else { 1.0 });
        let y = DVector::from_fn(rows, |i, _| 2.0 * x[i / repeat] + 1.0 + e[i / repeat]);
        let beta = (j.transpose() * &j).try_inverse().unwrap() * j.transpose() * &y;
        let r = &y - &j * beta;
        let bins = (0..rows).map(|i| (0, i / repeat)).collect();
        (j, r, bins)
    }

    fn classic(j: &DMatrix<f64>, r: &DVector<f64>) -> DMatrix<f64> {
        let dof = (j.nrows() - j.ncols()) as f64;
        (j.transpose() * j).try_inverse().unwrap() * (r.norm_squared() / dof)
    }

    #[test]
    fn sandwich_equals_the_classical_covariance_for_independent_residuals() {
        let (j, r, bins) = regression(4000, 1, 7);
        let sw = sandwich_covariance(&j, &r, &bins, &[4000]).unwrap();
        let cl = classic(&j, &r);
        for c in 0..2 {
            let ratio = sw[(c, c)] / cl[(c, c)];
            // never below the classical one (the floor), and close to it for iid residuals
            assert!((1.0 - 1e-12..1.15).contains(&ratio), "{c}: {ratio}");
        }
    }

    #[test]
    fn sandwich_counts_residuals_that_share_a_bin() {
        // four rows per bin with one error: the data hold n, not 4n, independent values, so
        // the variance is about four times the classical one that counts every row
        let (j, r, bins) = regression(2000, 4, 11);
        let sw = sandwich_covariance(&j, &r, &bins, &[2000]).unwrap();
        let cl = classic(&j, &r);
        for c in 0..2 {
            let ratio = sw[(c, c)] / cl[(c, c)];
            assert!((3.3..4.8).contains(&ratio), "{c}: {ratio}");
        }
    }

    /// The widest standard deviation per parameter, a jackknife's through t(dof)/1.96; the
    /// sandwich's correlation kept; the source named.
    #[test]
    fn widest_takes_each_parameters_widest_deviation_and_the_sandwichs_correlation() {
        // sandwich: sd 1 and 2, correlation 0.5
        let hac = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 4.0]);
        // a block jackknife wider for the first (sd 3), narrower for the second (sd 1)
        let jack = (DMatrix::from_row_slice(2, 2, &[9.0, 0.0, 0.0, 1.0]), 8);
        let c = Candidates::of(&hac, Some(&jack), None, None);
        let w = widest(&hac, &c);
        let t = jackknife::t975(8) / 1.96;
        assert!(t > 1.1);
        assert!((w[(0, 0)].sqrt() - 3.0 * t).abs() < 1e-12);
        assert!((w[(1, 1)].sqrt() - 2.0).abs() < 1e-12);
        assert_eq!(c[0].widest().1, "block jackknife");
        assert_eq!(c[1].widest().1, "sandwich");
        assert_eq!(c[1].band_jackknife, None);
        let rho = w[(0, 1)] / (w[(0, 0)] * w[(1, 1)]).sqrt();
        assert!((rho - 0.5).abs() < 1e-12 && (w[(0, 1)] - w[(1, 0)]).abs() < 1e-12);
        // no jackknife: the sandwich itself; a zero variance gives no NaN correlation
        assert_eq!(widest(&hac, &Candidates::of(&hac, None, None, None)), hac);
        let flat = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 4.0]);
        let w = widest(&flat, &Candidates::of(&flat, None, None, None));
        assert!(w.iter().all(|v| v.is_finite()));
        // a band jackknife and a discrepancy: the widest named, a NaN one ignored
        let band = (DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 25.0]), 1000);
        let nan = (
            DMatrix::from_row_slice(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]),
            1000,
        );
        let c = Candidates::of(&hac, None, Some(&band), Some(&nan));
        let (sd, from) = c[1].widest();
        assert!(
            (sd - 5.0).abs() < 1e-12 && from == "band jackknife",
            "{sd} {from}"
        );
        // t(1000) is the normal quantile: the band's 1 ties the sandwich's, which is named
        assert_eq!(c[0].widest().1, "sandwich");
    }

    /// An AR(1) sequence of `n` values with stationary variance `var` and lag-one correlation
    /// `phi`, plus white noise of unit variance.
    fn ar1_plus_white(n: usize, var: f64, phi: f64, seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let unit = Normal::new(0.0, 1.0).unwrap();
        let innov = (var * (1.0 - phi * phi)).sqrt();
        let mut x = unit.sample(&mut rng) * var.sqrt();
        (0..n)
            .map(|_| {
                x = phi * x + innov * unit.sample(&mut rng);
                x + unit.sample(&mut rng)
            })
            .collect()
    }

    #[test]
    fn white_residuals_show_no_discrepancy_and_a_smooth_one_is_measured() {
        // eight series of 400 bins (eight channel pairs of one trial)
        let bins: Vec<(usize, usize)> = (0..8).flat_map(|_| (0..400).map(|b| (0, b))).collect();
        for seed in 0..5 {
            let white = ar1_plus_white(3200, 0.0, 0.5, seed);
            let d = discrepancy(&DVector::from_vec(white), &bins);
            assert_eq!(d.variance, 0.0, "seed {seed}: {d:?}");
        }
        let mut got = Vec::new();
        for (s, seed) in (0..8).zip(10..) {
            let _ = s;
            let mut r = Vec::new();
            for p in 0..8 {
                r.extend(ar1_plus_white(400, 4.0, 0.9, seed * 10 + p));
            }
            got.push(discrepancy(&DVector::from_vec(r), &bins));
        }
        let mean_v = got.iter().map(|d| d.variance).sum::<f64>() / got.len() as f64;
        let mean_phi = got.iter().map(|d| d.phi).sum::<f64>() / got.len() as f64;
        assert!((3.0..5.0).contains(&mean_v), "variance {mean_v}");
        assert!((0.85..0.94).contains(&mean_phi), "phi {mean_phi}");
    }

    #[test]
    fn rtf_residuals_split_into_real_and_imaginary_series() {
        // two pairs, bins 0..3, (re, im) per bin, then a second trial
        let bins = vec![
            (0, 0),
            (0, 0),
            (0, 1),
            (0, 1),
            (0, 2),
            (0, 2),
            (0, 0),
            (0, 0),
            (0, 2),
            (0, 2),
            (1, 5),
            (1, 6),
        ];
        let s = residual_series(&bins);
        assert_eq!(
            s,
            vec![
                vec![0, 2, 4],
                vec![1, 3, 5],
                vec![6, 8],
                vec![7, 9],
                vec![10, 11]
            ]
        );
    }

    #[test]
    fn discrepancy_covariance_of_a_mean_is_the_exponential_kernels_sum() {
        // J = 1 (the mean of n bins): Var = σ²/n² Σ_ij φ^|i−j|
        //   = σ²/n² [n (1+φ)/(1−φ) − 2φ(1−φⁿ)/(1−φ)²]
        let n = 300;
        let (v, phi) = (2.5, 0.8);
        let j = DMatrix::from_element(n, 1, 1.0);
        let bins: Vec<(usize, usize)> = (0..n).map(|b| (0, b)).collect();
        let c = discrepancy_covariance(&j, &bins, &Discrepancy { variance: v, phi }).unwrap();
        let nf = n as f64;
        let want = v / (nf * nf)
            * (nf * (1.0 + phi) / (1.0 - phi)
                - 2.0 * phi * (1.0 - phi.powi(n as i32)) / (1.0 - phi).powi(2));
        assert!(
            (c[(0, 0)] / want - 1.0).abs() < 1e-6,
            "{} against {want}",
            c[(0, 0)]
        );
        // no discrepancy, no covariance
        let z = discrepancy_covariance(
            &j,
            &bins,
            &Discrepancy {
                variance: 0.0,
                phi: 0.0,
            },
        )
        .unwrap();
        assert_eq!(z[(0, 0)], 0.0);
    }
}
