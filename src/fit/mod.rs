//! Calibration: fitting craft parameters to one or several trials (MODEL.md §17) by bounded
//! Levenberg–Marquardt (the `levenberg-marquardt` crate), with honest uncertainties.
//!
//! Objectives ([`data`]): `rtf` compares the measured relative transfer functions
//! T_{y|x} = S_xy/S_xx with the model's, both formed as a Welch estimate forms them (model cross-
//! and auto-spectra of every modelled input, sea and seal flutter, averaged over each bin with the
//! window kernel, MODEL.md §11.5, before the ratio); residuals are the real and imaginary parts
//! of the difference over the Bendat–Piersol standard deviation, bins below the coherence
//! significance left out. `psd` compares log auto-spectra (weight √n_d), which also sees the sea
//! state. A joint fit shares the craft parameters over several trials and gives each trial its
//! own `sea.*` parameters.
//!
//! Parameters are bounded by the map p = lo + (hi − lo)(1 + tanh u)/2. The gap rms σ is frozen
//! inside each LM run and re-converged in an outer loop (MODEL.md §17.4); the describing
//! functions themselves follow the parameters at the frozen σ. The covariance is the sandwich
//! (JᵀJ)⁻¹ M (JᵀJ)⁻¹ over the total-derivative Jacobian (σ re-converged), with M summing the
//! residual scores over all pairs of a bin and neighbouring bins (they share the reference's
//! error and the window kernel), each variance floored at the classical (JᵀJ)⁻¹·χ²/dof.

pub mod data;
pub mod jackknife;
pub mod noise;
pub mod problem;
pub mod sea;
pub mod sea_map;
pub mod validate;
pub mod verdict;

pub use data::{BinGrid, Measured, PsdData, RtfData};
pub use problem::{FitTrial, Problem};
pub use sea::{fit_with_sea, SeaEstimate};
pub use validate::Prediction;
pub use verdict::{Concern, Verdict};

use levenberg_marquardt::LevenbergMarquardt;
use nalgebra::DMatrix;

use crate::craft::{get_number, Craft};
use crate::model::{Condition, Model};

/// A free parameter: a craft key path, its bounds, and for per-trial parameters of a joint fit
/// (`sea.*`) the trial it belongs to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FreeParam {
    /// Key path, e.g. `bag.dvc_dpc`.
    pub path: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// The trial (index) of a per-trial parameter; none for shared ones.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trial: Option<usize>,
}
/// Errors of a fit setup.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// A parameter that is not a number of the craft.
    #[error("free parameter '{0}': no such number in the craft file")]
    UnknownParameter(String),
    /// Bounds that do not enclose anything.
    #[error("free parameter '{path}': bounds {lo}:{hi} must satisfy lo < hi")]
    BadBounds {
        /// Key.
        path: String,
        /// Lower.
        lo: f64,
        /// Upper.
        hi: f64,
    },
    /// A channel the objective needs is missing.
    #[error(
        "channel '{channel}' needed by the objective is not in the trial (present: {present})"
    )]
    MissingChannel {
        /// Needed channel.
        channel: String,
        /// Present channels.
        present: String,
    },
    /// Too little data.
    #[error("{0}")]
    Data(String),
    /// Fit settings that contradict each other (a parameter twice, a bound for no parameter).
    #[error("{0}")]
    Setup(String),
    /// The model failed.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
}

/// Default bounds of a parameter with value v: [v/2, 2v] (mirrored for negative v).
pub fn default_bounds(path: &str, v: f64) -> Result<(f64, f64), FitError> {
    if v > 0.0 {
        Ok((0.5 * v, 2.0 * v))
    } else if v < 0.0 {
        Ok((2.0 * v, 0.5 * v))
    } else {
        Err(FitError::BadBounds {
            path: path.into(),
            lo: 0.0,
            hi: 0.0,
        })
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Key path.
    pub path: String,
    /// Fitted value.
    pub value: f64,
    /// Standard error (covariance scaled by the reduced χ²).
    pub std_error: f64,
    /// 95 % interval.
    pub ci95: (f64, f64),
    /// The misfit-aware standard error ([`honest_covariance`]; never below `std_error`).
    pub honest_std_error: f64,
    /// The misfit-aware 95 % interval: the one reports show.
    pub honest_ci95: (f64, f64),
    /// Whether the value sits within 0.1 % of a bound.
    pub at_bound: bool,
    /// Whether the data cannot determine it: a standard error above 50 % of the value (a
    /// direction of the scaled Jacobian with a vanishing singular value gets one).
    pub not_identifiable: bool,
    /// Parameters it is correlated with beyond |ρ| = 0.95: the data fix a combination, not
    /// each (e.g. Q0 with c_n, the stern gap with H_s).
    pub correlated_with: Vec<String>,
}

/// The outcome of a fit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FitResult {
    /// Parameters.
    pub parameters: Vec<Estimate>,
    /// Correlation matrix.
    pub correlation: Vec<Vec<f64>>,
    /// Singular values of the Jacobian with columns scaled by |p|.
    pub singular_values: Vec<f64>,
    /// χ²/dof at the optimum.
    pub chi2_per_dof: f64,
    /// Residuals and degrees of freedom.
    pub n_residuals: usize,
    /// LM evaluations over all outer iterations and starts.
    pub evaluations: usize,
    /// Why the last LM run stopped.
    pub termination: String,
    /// Starts tried, and how many reached the best χ² (within 0.1 %).
    pub starts: usize,
    /// Starts that reached the best.
    pub starts_at_best: usize,
    /// `ok`, or why the fit cannot be trusted ([`verdict`]).
    pub verdict: Verdict,
    /// The Bartlett bandwidth of the misfit-aware covariance [bins] ([`honest_covariance`]).
    pub honest_bandwidth_bins: usize,
    /// The degrees of freedom of the block jackknife ([`jackknife`]; blocks − 1, added over
    /// trials), 0 when the records were too short for one.
    pub jackknife_dof: usize,
    /// The degrees of freedom of the delete-one-band jackknife over frequency
    /// ([`jackknife::band_covariance`]; bands − 1; 0 without one).
    pub band_jackknife_dof: usize,
}

/// The name of a parameter in results: its key path, with `@trial` for per-trial ones.
pub fn display_name(f: &FreeParam, trials: &[FitTrial]) -> String {
    match f.trial {
        Some(t) => format!("{}@{}", f.path, trials[t].name),
        None => f.path.clone(),
    }
}

/// Fits `free` to `trials` from each of `starts` (parameter vectors); σ is re-converged at most
/// `outer` times at the current estimate (fewer once the parameters stop moving).
pub fn fit(
    trials: &[FitTrial],
    free: &[FreeParam],
    starts: &[Vec<f64>],
    outer: usize,
) -> Result<FitResult, FitError> {
    if trials.is_empty() || free.is_empty() {
        return Err(FitError::Data("nothing to fit".into()));
    }
    let mut best: Option<(f64, Vec<f64>, Vec<[f64; 2]>)> = None;
    let mut chis = Vec::new();
    let mut evaluations = 0;
    let mut termination = String::new();
    let mut sigma: Vec<Option<[f64; 2]>> = vec![None; trials.len()];
    for p0 in starts {
        let mut p = p0.clone();
        let mut chi2 = f64::INFINITY;
        let mut frozen = Vec::new();
        for _ in 0..outer.max(1) {
            frozen = converge_sigma(trials, free, &p, &mut sigma)?;
            let problem = Problem::new(trials, free, frozen.clone(), &p);
            let (problem, report) = LevenbergMarquardt::new()
                .with_ftol(1e-7)
                .with_xtol(1e-7)
                .with_patience(40)
                .minimize(problem);
            evaluations += report.number_of_evaluations;
            termination = format!("{:?}", report.termination);
            let new = problem.values();
            let moved = new
                .iter()
                .zip(&p)
                .map(|(a, b)| ((a - b) / b.abs().max(1e-300)).abs())
                .fold(0.0, f64::max);
            p = new;
            chi2 = 2.0 * report.objective_function;
            if moved < 1e-3 {
                break;
            }
        }
        chis.push(chi2);
        if best.as_ref().is_none_or(|b| chi2 < b.0) {
            best = Some((chi2, p, frozen));
        }
    }
    let (chi2, p, frozen) = best.ok_or_else(|| FitError::Data("no starts".into()))?;
    let problem = Problem::new(trials, free, frozen, &p);
    let best = Best {
        p,
        chi2,
        evaluations,
        termination,
    };
    summarise(&problem, trials, free, best, &chis)
}

/// σ (AP, FP) of each trial converged at parameter values `p`, warm-started from `prev`.
fn converge_sigma(
    trials: &[FitTrial],
    free: &[FreeParam],
    p: &[f64],
    prev: &mut [Option<[f64; 2]>],
) -> Result<Vec<[f64; 2]>, FitError> {
    let mut out = Vec::new();
    for (t, trial) in trials.iter().enumerate() {
        let craft = problem::craft_of(trial, free, t, p).map_err(|e| {
            FitError::Data(format!("{}: a parameter cannot be set: {e}", trial.name))
        })?;
        let model = Model::new(&craft, &Condition::of_craft(&craft));
        let start = prev[t].and_then(|s| model.linearisation_at(s).ok());
        let lin = model.linearise(&craft.solver, start.as_ref())?;
        prev[t] = Some(lin.sigma);
        out.push(lin.sigma);
    }
    Ok(out)
}

/// The total-derivative Jacobian ∂r/∂p at `p`: central differences with steps of 1e-3 of the
/// value (or of the bound range near zero), large against the 1e-6 tolerance of σ, and σ
/// re-converged at every perturbed point, so that couplings through the describing functions
/// (the stern gap with H_s through z_m/σ) show in the covariance. In p itself, not through the
/// tanh map, whose slope vanishes at a bound.
fn total_jacobian(
    problem: &Problem<'_>,
    trials: &[FitTrial],
    free: &[FreeParam],
    p: &[f64],
    n_residuals: usize,
) -> Result<DMatrix<f64>, FitError> {
    let failed =
        |why: String| FitError::Data(format!("the model failed beside the optimum: {why}"));
    let mut jp = DMatrix::zeros(n_residuals, free.len());
    let mut warm: Vec<Option<[f64; 2]>> = problem.sigma.iter().map(|s| Some(*s)).collect();
    for (c, f) in free.iter().enumerate() {
        let h = 1e-3 * p[c].abs().max(1e-3 * (f.hi - f.lo));
        let mut side = |sign: f64| -> Result<nalgebra::DVector<f64>, FitError> {
            let mut q = p.to_vec();
            q[c] += sign * h;
            let sig = converge_sigma(trials, free, &q, &mut warm)?;
            let pr = Problem::new(trials, free, sig, &q);
            pr.residuals_at(&q)
                .ok_or_else(|| failed(pr.last_failure().unwrap_or_default()))
        };
        let (plus, minus) = (side(1.0)?, side(-1.0)?);
        jp.set_column(c, &((plus - minus) / (2.0 * h)));
    }
    Ok(jp)
}

/// Bins up to this far apart carry correlated residuals (the Hann kernel spans ±2 bins).
const LAG: usize = 3;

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
    r: &nalgebra::DVector<f64>,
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
    r: &nalgebra::DVector<f64>,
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
    r: &nalgebra::DVector<f64>,
    bins: &[(usize, usize)],
    bins_per_trial: &[usize],
) -> Vec<Vec<nalgebra::DVector<f64>>> {
    let k = scaled.ncols();
    let mut scores: Vec<Vec<nalgebra::DVector<f64>>> = bins_per_trial
        .iter()
        .map(|&nb| vec![nalgebra::DVector::<f64>::zeros(k); nb])
        .collect();
    for (i, &(t, bin)) in bins.iter().enumerate() {
        scores[t][bin] += scaled.row(i).transpose() * r[i];
    }
    scores
}

/// Andrews' (1991) plug-in bandwidth of the Bartlett kernel, 1.1447 (α n)^(1/3), from AR(1)
/// fits of each score component along the bins (ρ kept within ±0.97; at most half the bins).
fn andrews_bandwidth(scores: &[Vec<nalgebra::DVector<f64>>]) -> usize {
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
    r: &nalgebra::DVector<f64>,
    scores: &[Vec<nalgebra::DVector<f64>>],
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

/// The estimates with standard errors, 95 % intervals and flags (at a bound, not identifiable:
/// SE > 50 % or none; correlated beyond |ρ| 0.95 with…) from the covariance `cov` of `p` (and
/// the misfit-aware `honest` one), and the correlation matrix (NaN without a covariance).
pub fn estimates(
    free: &[FreeParam],
    names: &[String],
    p: &[f64],
    cov: Option<&DMatrix<f64>>,
    honest: Option<&DMatrix<f64>>,
) -> (Vec<Estimate>, Vec<Vec<f64>>) {
    let k = free.len();
    let mut correlation = vec![vec![f64::NAN; k]; k];
    if let Some(m) = cov {
        for c in 0..k {
            for d in 0..k {
                correlation[c][d] = m[(c, d)] / (m[(c, c)] * m[(d, d)]).sqrt();
            }
        }
    }
    let parameters = (0..k)
        .map(|c| {
            let var = cov.map_or(f64::INFINITY, |m| m[(c, c)]);
            let se = var.max(0.0).sqrt();
            let hse = honest.map_or(se, |m| m[(c, c)].max(0.0).sqrt()).max(se);
            let f = &free[c];
            Estimate {
                path: names[c].clone(),
                value: p[c],
                std_error: se,
                ci95: (p[c] - 1.96 * se, p[c] + 1.96 * se),
                honest_std_error: hse,
                honest_ci95: (p[c] - 1.96 * hse, p[c] + 1.96 * hse),
                at_bound: (p[c] - f.lo).abs() < 1e-3 * (f.hi - f.lo)
                    || (f.hi - p[c]).abs() < 1e-3 * (f.hi - f.lo),
                not_identifiable: !se.is_finite() || se > 0.5 * p[c].abs(),
                correlated_with: (0..k)
                    .filter(|&d| d != c && correlation[c][d].abs() > 0.95)
                    .map(|d| names[d].clone())
                    .collect(),
            }
        })
        .collect();
    (parameters, correlation)
}

/// How the best of the starts ended.
struct Best {
    p: Vec<f64>,
    chi2: f64,
    evaluations: usize,
    termination: String,
}

/// The fit's result at the best point: Jacobian, covariance, estimates.
fn summarise(
    problem: &Problem<'_>,
    trials: &[FitTrial],
    free: &[FreeParam],
    best: Best,
    chis: &[f64],
) -> Result<FitResult, FitError> {
    let p = &best.p;
    let (r, bins) = problem.residuals_with_bins(p).ok_or_else(|| {
        FitError::Data(format!(
            "the model failed at the optimum: {}",
            problem.last_failure().unwrap_or_default()
        ))
    })?;
    let jp = total_jacobian(problem, trials, free, p, r.len())?;
    let (n, k) = (r.len(), free.len());
    let dof = n.saturating_sub(k).max(1);
    let scale: Vec<f64> = p.iter().map(|v| v.abs().max(1e-300)).collect();
    let scaled = DMatrix::from_fn(n, k, |i, c| jp[(i, c)] * scale[c]);
    let per_trial: Vec<usize> = trials.iter().map(|t| t.data.grid().bins.len()).collect();
    let unscale = |c: DMatrix<f64>| DMatrix::from_fn(k, k, |i, j| c[(i, j)] * scale[i] * scale[j]);
    let cov = sandwich_covariance(&scaled, &r, &bins, &per_trial).map(unscale);
    let honest = honest_covariance(&scaled, &r, &bins, &per_trial);
    let bandwidth = honest.as_ref().map_or(LAG, |h| h.1);
    let jack = jackknife::covariance(problem, free, p, &jp, &r)?;
    let bands = jackknife::band_covariance(&scaled, &r, &bins, &per_trial)
        .map(|(m, dof)| (unscale(m), dof));
    let honest = honest.map(|h| {
        let hac = unscale(h.0);
        // per parameter the widest of the three, the jackknives' inflated by t(dof)/1.96 so
        // that ±1.96 of them is the t interval; correlations the sandwich's
        let t_sd = |j: &Option<(DMatrix<f64>, usize)>, c: usize| {
            j.as_ref().map_or(0.0, |(m, dof)| {
                m[(c, c)].max(0.0).sqrt() * jackknife::t975(*dof) / 1.96
            })
        };
        let sd: Vec<f64> = (0..k)
            .map(|c| {
                hac[(c, c)]
                    .max(0.0)
                    .sqrt()
                    .max(t_sd(&jack, c))
                    .max(t_sd(&bands, c))
            })
            .collect();
        DMatrix::from_fn(k, k, |i, j| {
            let rho = hac[(i, j)] / (hac[(i, i)] * hac[(j, j)]).sqrt();
            let rho = if i == j || !rho.is_finite() {
                f64::from(u8::from(i == j))
            } else {
                rho
            };
            rho * sd[i] * sd[j]
        })
    });
    let names: Vec<String> = free.iter().map(|f| display_name(f, trials)).collect();
    let (parameters, correlation) = estimates(free, &names, p, cov.as_ref(), honest.as_ref());
    let at_best = chis
        .iter()
        .filter(|&&x| x <= best.chi2 * 1.001 + 1e-9)
        .count();
    let chi2_per_dof = best.chi2 / dof as f64;
    let bases: Vec<&Craft> = trials.iter().map(|t| &t.base).collect();
    let verdict = verdict::judge(&parameters, free, &bases, chi2_per_dof);
    Ok(FitResult {
        parameters,
        correlation,
        singular_values: scaled
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect(),
        chi2_per_dof,
        n_residuals: n,
        evaluations: best.evaluations,
        termination: best.termination,
        starts: chis.len(),
        starts_at_best: at_best,
        verdict,
        honest_bandwidth_bins: bandwidth,
        jackknife_dof: jack.map_or(0, |j| j.1),
        band_jackknife_dof: bands.map_or(0, |j| j.1),
    })
}

/// The parameters a calibration frees when none are named: those MODEL.md §17.2 marks as
/// identifiable from relative transfer functions. Bag craft: the bag compliance ∂V_c/∂p_c, β∞
/// through ∂V_b/∂p_c, the stern leakage (its gap, at the trial's sea state) and the pitch
/// inertia; panel craft: the pitch inertia, the stern gap and the fan slope ∂Q/∂p.
pub fn default_free(craft: &Craft) -> &'static [&'static str] {
    if craft.seal_type == "bag" {
        &[
            "bag.dvc_dpc",
            "bag.dvb_dpc",
            "seals.stern.mean_gap",
            "mass.pitch_inertia",
        ]
    } else {
        &["mass.pitch_inertia", "seals.stern.mean_gap", "fans.0.dq_dp"]
    }
}

/// The parameters a fit can sensibly free for a craft of seal type `seal_type` (`bag` or
/// `panel`), with what the data see of each; the defaults ([`default_free`]) first. Any other
/// numeric craft key may still be freed.
pub fn free_choices(seal_type: &str) -> &'static [(&'static str, &'static str)] {
    if seal_type == "bag" {
        &[
            (
                "bag.dvc_dpc",
                "bag-face compliance: sets the first acoustic mode (default)",
            ),
            (
                "bag.dvb_dpc",
                "bag volume per cushion pressure, beta_inf: p_bag/p_aft (default)",
            ),
            (
                "seals.stern.mean_gap",
                "under-bag leakage at the trial's sea (default)",
            ),
            (
                "mass.pitch_inertia",
                "pitch at the acceleration stations (default)",
            ),
            (
                "seals.bow.constant_area",
                "bow leakage the relative motion does not modulate",
            ),
            ("bag.dh_dpc", "under-bag gap opened by cushion pressure"),
            (
                "bag.g_bag_fan",
                "bag fan slope: the bag/aft corner frequency",
            ),
            (
                "fans.0.dq_dp",
                "cushion fan slope: heave/uniform-pressure damping",
            ),
            (
                "seals.stern.discharge_coefficient",
                "correlated with the stern gap; hold one",
            ),
            ("sea.hs", "with --objective psd (per trial with --joint)"),
            ("sea.tp", "with --objective psd (per trial with --joint)"),
        ]
    } else {
        &[
            (
                "mass.pitch_inertia",
                "pitch at the acceleration stations (default)",
            ),
            (
                "seals.stern.mean_gap",
                "panel submergence: stern leakage at the trial's sea (default)",
            ),
            (
                "fans.0.dq_dp",
                "fan slope: heave/uniform-pressure damping (default)",
            ),
            (
                "seals.bow.constant_area",
                "bow leakage the relative motion does not modulate",
            ),
            (
                "seals.stern.discharge_coefficient",
                "correlated with the stern gap; hold one",
            ),
            (
                "fans.0.q0",
                "mean fan flow: correlated with the bow discharge coefficient",
            ),
            ("sea.hs", "with --objective psd (per trial with --joint)"),
            ("sea.tp", "with --objective psd (per trial with --joint)"),
        ]
    }
}

/// Checks the free parameters against the craft and fills default bounds.
pub fn free_params(
    craft: &Craft,
    names: &[String],
    bounds: &[(String, f64, f64)],
) -> Result<Vec<FreeParam>, FitError> {
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(FitError::Setup(format!(
                "free parameter '{n}' is named twice in --free"
            )));
        }
        if crate::craft::is_integer(craft, n) {
            return Err(FitError::Setup(format!(
                "free parameter '{n}' is a whole number (a count), which a fit cannot vary; hold it and fit a real-valued parameter"
            )));
        }
    }
    if let Some(b) = bounds.iter().find(|b| !names.contains(&b.0)) {
        return Err(FitError::Setup(format!(
            "--bound {}={}:{} names no free parameter (free: {})",
            b.0,
            b.1,
            b.2,
            names.join(", ")
        )));
    }
    names
        .iter()
        .map(|n| {
            let v = get_number(craft, n).ok_or_else(|| FitError::UnknownParameter(n.clone()))?;
            let (lo, hi) = match bounds.iter().find(|b| &b.0 == n) {
                Some(&(_, lo, hi)) => (lo, hi),
                None => default_bounds(n, v)?,
            };
            if !(lo < hi && lo.is_finite() && hi.is_finite()) {
                return Err(FitError::BadBounds {
                    path: n.clone(),
                    lo,
                    hi,
                });
            }
            Ok(FreeParam {
                path: n.clone(),
                lo,
                hi,
                trial: None,
            })
        })
        .collect()
}

/// The free parameters of a joint fit over `n_trials` trials: `sea.*` parameters are repeated
/// once per trial (each trial has its own sea), the rest are shared.
pub fn expand_joint(free: &[FreeParam], n_trials: usize) -> Vec<FreeParam> {
    let mut out = Vec::new();
    for f in free {
        if f.path.starts_with("sea.") && n_trials > 1 {
            for t in 0..n_trials {
                out.push(FreeParam {
                    trial: Some(t),
                    ..f.clone()
                });
            }
        } else {
            out.push(f.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// The keys a fit frees are all written through typed fields (no TOML round trip at each
    /// residual evaluation), for both reference crafts.
    #[test]
    fn the_keys_a_fit_frees_are_typed() {
        for name in ["ses35_bag.toml", "ses35_panel.toml"] {
            let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("trials/crafts")
                .join(name);
            let craft = Craft::load(&p).unwrap();
            for (path, _) in free_choices(&craft.seal_type) {
                assert!(
                    crate::craft::is_typed(&mut craft.clone(), path),
                    "{name}: {path}"
                );
            }
        }
    }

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

    #[test]
    fn estimates_flag_bounds_identifiability_and_correlation() {
        let free = |lo: f64, hi: f64| FreeParam {
            path: "x".into(),
            lo,
            hi,
            trial: None,
        };
        let fr = [free(0.0, 10.0), free(0.0, 10.0), free(1.0, 3.0)];
        let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let p = [2.0, 5.0, 1.0];
        // a and b correlated 0.99; c at its lower bound; b's SE 3 > 50 % of 5
        let sd = [0.1, 3.0, 0.01];
        let rho = |i: usize, j: usize| {
            if i == j {
                1.0
            } else if i + j == 1 {
                0.99
            } else {
                0.0
            }
        };
        let cov = DMatrix::from_fn(3, 3, |i, j| rho(i, j) * sd[i] * sd[j]);
        let (e, corr) = estimates(&fr, &names, &p, Some(&cov), None);
        assert!((e[0].std_error - 0.1).abs() < 1e-12);
        assert!((e[0].ci95.1 - (2.0 + 1.96 * 0.1)).abs() < 1e-12);
        assert_eq!(e[0].correlated_with, vec!["b".to_string()]);
        assert!(e[1].not_identifiable && !e[0].not_identifiable);
        assert!(e[2].at_bound && !e[0].at_bound);
        assert!((corr[0][1] - 0.99).abs() < 1e-12);
        let (none, corr) = estimates(&fr, &names, &p, None, None);
        assert!(none
            .iter()
            .all(|e| e.not_identifiable && e.std_error.is_infinite()));
        assert!(corr[0][1].is_nan());
    }
}
