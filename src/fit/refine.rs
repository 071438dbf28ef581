//! Whether a richer model describes a fit's data materially better, and what the difference
//! does to the estimates.
//!
//! Two simplifications of the fitted model bias its parameters along exactly the directions the
//! parameters span, so that the residuals, and any interval built from them, cannot see it:
//! - **Too few acoustic modes.** The modal expansion converges slowly where a boundary is
//!   compliant or leaks (the bag face is met weakly, MODEL.md §10.6: like 1/N). A model with too
//!   few modes puts its first acoustic mode in the wrong place, and the bag compliance and the
//!   stern leakage make up for it.
//! - **A long-crested sea where the sea is short-crested.** The spreading lowers the seal gaps'
//!   σ that the leakage describing functions depend on, and the mean gap makes up for it
//!   (χ²/dof stays near 1: the silent case of the misfit study).
//!
//! Each check asks the model itself. At the optimum the residuals are recomputed with the richer
//! model (twice the modes; the ITTC's standard short-crested spreading, cos², `sea.spreading_s`
//! = 1, when the model's sea is long-crested, not calm and its spreading not free, and χ²/dof
//! is above [`SUSPECT_CHI2`]; with the sea estimated from the auto-spectra, each trial's sea is
//! re-estimated under cos² first, in [`super::sea::fit_with_sea`]), σ re-converged, and one
//! Gauss–Newton step on the optimum's Jacobian gives the shift δp of the estimates and
//! the χ² the richer model would reach. When it describes the data materially better (χ² lower
//! by more than [`MATERIAL_DROP`] of the fit's and by more than three standard deviations of a
//! χ² with the fit's degrees of freedom), the verdict says so, and δp δpᵀ joins the
//! misfit-aware covariance. With 1/N convergence the error left at N is about twice the change
//! from N to 2N (Richardson), so ±1.96 |δp| spans it; for the sea, δp is the step to the
//! alternative itself. When the richer model is no better (the data hold no more modes than the
//! model, or the sea is long-crested), nothing changes.

use nalgebra::{DMatrix, DVector};

use super::{converge_sigma, FitError, FitTrial, FreeParam, Problem};
use crate::craft::{Craft, MAX_N_MODES};

/// The share of the fit's χ² a richer model must save to count as materially better.
pub const MATERIAL_DROP: f64 = 0.05;

/// χ²/dof above which the short-crested alternative is tried: the top of what well-specified
/// trials give (0.6–1.3 over the bundled calibration set).
pub const SUSPECT_CHI2: f64 = 1.3;

/// The spreading exponent of the short-crested alternative: cos² (the ITTC's standard
/// short-crested sea).
pub const SHORT_CRESTED_S: f64 = 1.0;

/// What a richer model does at the optimum.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Refinement {
    /// The craft key the richer model changes (`cushion.n_modes`, `sea.spreading_s`).
    pub key: String,
    /// Its value in the fitted model (the first trial's craft).
    pub from: f64,
    /// Its value in the richer model.
    pub to: f64,
    /// χ²/dof of the fit.
    pub chi2_per_dof: f64,
    /// χ²/dof the richer model reaches after one Gauss–Newton step from the optimum.
    pub chi2_per_dof_refined: f64,
    /// The Gauss–Newton shift of each estimate to the richer model's optimum (the order of
    /// the free parameters) [parameter units].
    pub shift: Vec<f64>,
    /// Whether the richer model describes the data materially better: the fitted one is too
    /// simple for these data.
    pub material: bool,
}

impl Refinement {
    /// What a user does about a material one.
    pub fn advice(&self) -> &'static str {
        match self.key.as_str() {
            "cushion.n_modes" => "fit with more modes",
            "sea.spreading_s" => {
                "give the sea's spreading in the craft file or free sea.spreading_s"
            }
            _ => "refine the model",
        }
    }
}

/// The richer models worth trying for a fit of `free` over `trials`: each as (key, its value in
/// the first trial's craft, how to change a craft). The psd sub-fit of the sea (only `sea.*`
/// free) is not checked: its covariance serves the sea's uncertainty only.
fn candidates(
    trials: &[FitTrial],
    free: &[FreeParam],
    chi2_per_dof: f64,
) -> Vec<(&'static str, f64, f64)> {
    let mut out = Vec::new();
    if free.iter().all(|f| f.path.starts_with("sea.")) {
        return out;
    }
    let base = &trials[0].base;
    if trials.iter().all(|t| t.base.cushion.n_modes < MAX_N_MODES) {
        let n = base.cushion.n_modes;
        out.push(("cushion.n_modes", n as f64, (2 * n).min(MAX_N_MODES) as f64));
    }
    // with the sea estimated from the auto-spectra, the alternative needs its own sea estimate:
    // [`super::sea::fit_with_sea`] checks it after its rounds
    if trials.iter().all(|t| t.sea_map.is_none()) && suspect_sea(trials, free, chi2_per_dof) {
        out.push(("sea.spreading_s", 0.0, SHORT_CRESTED_S));
    }
    out
}

/// Whether the short-crested alternative is worth trying: every trial's model sea long-crested
/// and not calm, the spreading not free, and χ²/dof above [`SUSPECT_CHI2`] (a silent misfit
/// shows there first; below it the check is not worth its 24 headings per evaluation).
pub fn suspect_sea(trials: &[FitTrial], free: &[FreeParam], chi2_per_dof: f64) -> bool {
    chi2_per_dof > SUSPECT_CHI2
        && trials
            .iter()
            .all(|t| t.base.sea.hs > 0.0 && t.base.sea.spreading_s == 0.0)
        && !free.iter().any(|f| f.path == "sea.spreading_s")
}

/// The richer model of `craft` with `key` set to `to`.
pub fn refined(craft: &Craft, key: &str, to: f64) -> Craft {
    let mut c = craft.clone();
    match key {
        "cushion.n_modes" => c.cushion.n_modes = (to as usize).max(c.cushion.n_modes),
        "sea.spreading_s" => c.sea.spreading_s = to,
        _ => unreachable!("no refinement {key}"),
    }
    c
}

/// Every check at the optimum `p` of `trials` (residuals `r`, unscaled total Jacobian `jp`,
/// `dof` degrees of freedom).
pub fn check(
    trials: &[FitTrial],
    free: &[FreeParam],
    p: &[f64],
    jp: &DMatrix<f64>,
    r: &DVector<f64>,
    dof: usize,
) -> Result<Vec<Refinement>, FitError> {
    let chi2_per_dof = r.norm_squared() / dof as f64;
    let mut out = Vec::new();
    for (key, from, to) in candidates(trials, free, chi2_per_dof) {
        let richer: Vec<FitTrial> = trials
            .iter()
            .map(|t| FitTrial {
                base: refined(&t.base, key, to),
                // the jackknife's re-formed data are not needed here
                jackknife: Vec::new(),
                ..t.clone()
            })
            .collect();
        out.extend(compare(&richer, (key, from, to), free, p, jp, r, dof)?);
    }
    Ok(out)
}

/// The richer model's trials `richer` (`what`: the key, its value in the fitted model and in the
/// richer one) against the fit at `p` (residuals `r`, Jacobian `jp`); `None` when the two
/// give different numbers of residuals (a bin dropped by one only).
pub fn compare(
    richer: &[FitTrial],
    what: (&str, f64, f64),
    free: &[FreeParam],
    p: &[f64],
    jp: &DMatrix<f64>,
    r: &DVector<f64>,
    dof: usize,
) -> Result<Option<Refinement>, FitError> {
    let (key, from, to) = what;
    let mut warm = vec![None; richer.len()];
    let sigma = converge_sigma(richer, free, p, &mut warm)?;
    let problem = Problem::new(richer, free, sigma, p);
    let r2 = problem.residuals_at(p).ok_or_else(|| {
        FitError::Data(format!(
            "the model with {key} = {to} failed at the optimum: {}",
            problem.last_failure().unwrap_or_default()
        ))
    })?;
    if r2.len() != r.len() {
        return Ok(None);
    }
    let (shift, chi2_refined) = gauss_newton(jp, p, &r2)?;
    let chi2 = r.norm_squared();
    let drop = chi2 - chi2_refined;
    Ok(Some(Refinement {
        key: key.to_string(),
        from,
        to,
        chi2_per_dof: chi2 / dof as f64,
        chi2_per_dof_refined: chi2_refined / dof as f64,
        shift,
        material: drop > MATERIAL_DROP * chi2 && drop > 3.0 * (2.0 * dof as f64).sqrt(),
    }))
}

/// One Gauss–Newton step from `p` on the Jacobian `jp` towards the minimum of the residuals
/// `r2`: the shift [parameter units] and the χ² after it. The columns are scaled by |p| so that
/// they condition alike.
fn gauss_newton(
    jp: &DMatrix<f64>,
    p: &[f64],
    r2: &DVector<f64>,
) -> Result<(Vec<f64>, f64), FitError> {
    let scale: Vec<f64> = p.iter().map(|v| v.abs().max(1e-300)).collect();
    let js = DMatrix::from_fn(jp.nrows(), jp.ncols(), |i, c| jp[(i, c)] * scale[c]);
    let step = js
        .clone()
        .svd(true, true)
        .solve(&(-r2), 1e-12)
        .map_err(|e| FitError::Data(format!("a refinement check's step: {e}")))?;
    let shift = step.iter().zip(&scale).map(|(u, s)| u * s).collect();
    Ok((shift, (r2 + &js * &step).norm_squared()))
}

/// `honest` with each material refinement's shift added as a covariance δp δpᵀ.
pub fn widen(honest: DMatrix<f64>, checks: &[Refinement]) -> DMatrix<f64> {
    checks.iter().filter(|m| m.material).fold(honest, |h, m| {
        let d = DVector::from_column_slice(&m.shift);
        h + &d * d.transpose()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gauss_newton_step_recovers_a_linear_shift_and_widen_adds_only_material_ones() {
        // r(p) = J (p − p*) + e: from p, the step to the minimum of r2 = r(p) is p* − p
        let jp = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 2.0, 1.0, 1.0, 3.0, -1.0]);
        let p = [2.0, -1.0];
        let target = [2.5, -0.8];
        let d = DVector::from_column_slice(&[p[0] - target[0], p[1] - target[1]]);
        let r2 = &jp * d;
        let (shift, after) = gauss_newton(&jp, &p, &r2).unwrap();
        assert!((shift[0] - 0.5).abs() < 1e-12 && (shift[1] - 0.2).abs() < 1e-12);
        assert!(after < 1e-20);
        let m = |material| Refinement {
            key: "cushion.n_modes".into(),
            from: 6.0,
            to: 12.0,
            chi2_per_dof: 11.0,
            chi2_per_dof_refined: 3.0,
            shift: vec![0.5, 0.2],
            material,
        };
        let h = DMatrix::identity(2, 2);
        let w = widen(h.clone(), &[m(false), m(true)]);
        assert!((w[(0, 0)] - 1.25).abs() < 1e-12 && (w[(0, 1)] - 0.1).abs() < 1e-12);
        assert_eq!(widen(h.clone(), &[m(false)]), h);
    }
}
