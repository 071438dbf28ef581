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

pub mod covariance;
pub mod data;
pub mod jackknife;
pub mod noise;
pub mod problem;
pub mod refine;
pub mod sea;
pub mod sea_map;
pub mod validate;
pub mod verdict;

pub use covariance::{honest_covariance, sandwich_covariance, Covariances};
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
        /// The key path.
        path: String,
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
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

/// Default bounds of a freed `sea.spreading_s` whatever the craft's value (0 there means a
/// long-crested sea): from a cos^0.5 spreading, wider than any wind sea's, to cos^100, within
/// a few percent of the long-crested sea's spectra at speed (`tests/library/short_crested.rs`).
pub const SPREADING_BOUNDS: (f64, f64) = (0.25, 50.0);

/// Default bounds of a parameter with value v: [v/2, 2v] (mirrored for negative v);
/// [`SPREADING_BOUNDS`] for `sea.spreading_s`.
pub fn default_bounds(path: &str, v: f64) -> Result<(f64, f64), FitError> {
    if path == "sea.spreading_s" {
        Ok(SPREADING_BOUNDS)
    } else if v > 0.0 {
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
    /// The standard errors the misfit-aware one is the widest of, which say where it came
    /// from ([`covariance::Candidates`]); none in a fit.json written before them.
    #[serde(default)]
    pub honest_candidates: Option<covariance::Candidates>,
    /// Whether the value sits within 0.1 % of a bound.
    pub at_bound: bool,
    /// Whether the data cannot determine it: a standard error above 50 % of the value (a
    /// direction of the scaled Jacobian with a vanishing singular value gets one).
    pub not_identifiable: bool,
    /// Parameters it is correlated with beyond |ρ| = 0.95: the data fix a combination, not
    /// each (e.g. Q0 with c_n, the stern gap with H_s).
    pub correlated_with: Vec<String>,
}

impl Estimate {
    /// Which estimate set the misfit-aware standard error ([`covariance::Candidates::widest`];
    /// `sandwich` when the candidates are not known).
    pub fn honest_source(&self) -> &'static str {
        self.honest_candidates.map_or("sandwich", |c| c.widest().1)
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FitResult {
    /// The estimate of each free parameter, in the order they were freed.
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
    /// The model discrepancy the residuals show, whose covariance joins the misfit-aware one
    /// ([`covariance::discrepancy`]; variance 0 when none is seen).
    pub discrepancy: covariance::Discrepancy,
    /// What the richer models do at the optimum ([`refine`]: twice the acoustic modes, a
    /// short-crested sea); empty in a fit.json written before the checks.
    #[serde(default)]
    pub refinements: Vec<refine::Refinement>,
    /// The unscaled total Jacobian of the residuals at the optimum, for the checks made after
    /// the fit ([`sea::fit_with_sea`]'s short-crested one); not written.
    #[serde(skip)]
    pub jacobian: Option<DMatrix<f64>>,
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
                honest_candidates: None,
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
    let per_trial: Vec<usize> = trials.iter().map(|t| t.data.grid().bins.len()).collect();
    let c = Covariances::at(problem, free, p, &jp, &r, &bins, &per_trial)?;
    let (n, k) = (r.len(), free.len());
    let dof = n.saturating_sub(k).max(1);
    let refinements = refine::check(trials, free, p, &jp, &r, dof)?;
    let honest = c.honest.map(|h| refine::widen(h, &refinements));
    let names: Vec<String> = free.iter().map(|f| display_name(f, trials)).collect();
    let (mut parameters, correlation) =
        estimates(free, &names, p, c.statistical.as_ref(), honest.as_ref());
    for (e, cand) in parameters.iter_mut().zip(&c.candidates) {
        e.honest_candidates = Some(*cand);
    }
    let at_best = chis
        .iter()
        .filter(|&&x| x <= best.chi2 * 1.001 + 1e-9)
        .count();
    let chi2_per_dof = best.chi2 / dof as f64;
    let bases: Vec<&Craft> = trials.iter().map(|t| &t.base).collect();
    let verdict = verdict::judge(&parameters, free, &bases, chi2_per_dof, &refinements);
    Ok(FitResult {
        parameters,
        correlation,
        singular_values: c.singular_values,
        chi2_per_dof,
        n_residuals: n,
        evaluations: best.evaluations,
        termination: best.termination,
        starts: chis.len(),
        starts_at_best: at_best,
        verdict,
        honest_bandwidth_bins: c.bandwidth_bins,
        jackknife_dof: c.jackknife_dof,
        band_jackknife_dof: c.band_jackknife_dof,
        discrepancy: c.discrepancy,
        refinements,
        jacobian: Some(jp),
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
            (
                "sea.spreading_s",
                "short-crested sea cos^2s (0.25…50); 24 headings: minutes, not seconds",
            ),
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
            (
                "sea.spreading_s",
                "short-crested sea cos^2s (0.25…50); 24 headings: minutes, not seconds",
            ),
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
