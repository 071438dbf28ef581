//! The sea state as a nuisance of an `rtf` fit.
//!
//! Relative transfer functions cancel the wave spectrum's level, but not the sea state: the
//! describing functions of the seal leakage (gap rms σ, mean open areas, N_R) depend on H_s and
//! T_p, so an rtf fit at a wrong sea biases the craft parameters beyond their intervals. A sea
//! state is rarely measured on a trial (a visual H_s is ±0.05–0.1 m, T_p is often missing), so
//! cobble estimates it from the same trial's auto-spectra and carries its uncertainty into the
//! craft parameters:
//! 1. a `psd` sub-fit of `sea.hs` and `sea.tp` alone (craft parameters held) per trial, started
//!    at the trial's condition;
//! 2. the rtf fit at that sea; then the psd sub-fit again at the fitted craft and, when the sea
//!    moved by more than half its standard error, the rtf fit once more;
//! 3. the covariance of the craft parameters gains G Σ_s Gᵀ, with Σ_s the sea's covariance from
//!    the psd sub-fit and G = ∂p̂/∂s = −(JᵀJ)⁻¹ Jᵀ J_s the linearised sensitivity of the rtf
//!    estimates to the sea (J_s: the total-derivative Jacobian of the rtf residuals in the sea,
//!    σ re-converged).
//!
//! The two fits are not combined into one objective on purpose: the auto-spectra also see what
//! the rtf objective is free of (the wave spectrum's shape, short-crestedness), and letting them
//! pull on the craft parameters would bring that misfit in.
//!
//! A freed `sea.spreading_s` (a short-crested sea whose spreading nobody measured) is one of the
//! rtf fit's own parameters, not of the sub-fit: it reaches the rtf residuals through the
//! describing functions (the headings lower the seal-gap σ) and the multi-input H1, and the
//! sub-fit estimates H_s and T_p at the spreading the fit is at, so its uncertainty is in the
//! joint covariance like any craft parameter's.

use super::refine;
use nalgebra::DMatrix;

use super::{
    converge_sigma, estimates, fit, total_jacobian, verdict, FitError, FitResult, FitTrial,
    FreeParam, Problem,
};
use crate::craft::set_number;

pub use super::sea_map::{SeaMap, HS_BOUNDS_M, TP_BOUNDS_S};

/// The most sea-then-rtf rounds of the alternation.
const ROUNDS: usize = 8;

/// The sea state of one trial as estimated from its auto-spectra.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeaEstimate {
    /// The trial.
    pub trial: String,
    /// H_s [m].
    pub hs_m: f64,
    /// Its standard error [m].
    pub hs_std_error_m: f64,
    /// T_p [s].
    pub tp_s: f64,
    /// Its standard error [s].
    pub tp_std_error_s: f64,
    /// Correlation of the two.
    pub correlation: f64,
    /// χ²/dof of the psd sub-fit.
    pub chi2_per_dof: f64,
    /// Its verdict (`ok`, or why the sea estimate cannot be trusted).
    pub verdict: String,
}

/// The sea parameters of trial `t` (per trial in a joint fit).
fn sea_params(t: Option<usize>) -> [FreeParam; 2] {
    [("sea.hs", HS_BOUNDS_M), ("sea.tp", TP_BOUNDS_S)].map(|(path, (lo, hi))| FreeParam {
        path: path.into(),
        lo,
        hi,
        trial: t,
    })
}

/// The psd sub-fit of H_s and T_p of one trial, the craft (with its parameters as they stand)
/// in `psd.base`, started at the sea in the craft.
pub fn estimate(psd: &FitTrial) -> Result<(SeaEstimate, DMatrix<f64>), FitError> {
    let free = sea_params(None);
    let start: Vec<f64> = free
        .iter()
        .map(|f| {
            crate::craft::get_number(&psd.base, &f.path)
                .unwrap_or(0.5 * (f.lo + f.hi))
                .clamp(f.lo * 1.01, f.hi * 0.99)
        })
        .collect();
    let r = fit(std::slice::from_ref(psd), &free, &[start], 3)?;
    let (h, t) = (&r.parameters[0], &r.parameters[1]);
    let rho = r.correlation[0][1];
    let rho = if rho.is_finite() { rho } else { 0.0 };
    let cov = DMatrix::from_row_slice(
        2,
        2,
        &[
            h.std_error.powi(2),
            rho * h.std_error * t.std_error,
            rho * h.std_error * t.std_error,
            t.std_error.powi(2),
        ],
    );
    Ok((
        SeaEstimate {
            trial: psd.name.clone(),
            hs_m: h.value,
            hs_std_error_m: h.std_error,
            tp_s: t.value,
            tp_std_error_s: t.std_error,
            correlation: rho,
            chi2_per_dof: r.chi2_per_dof,
            verdict: r.verdict.to_string(),
        },
        cov,
    ))
}

/// The craft of `trial` with the sea `s` written in.
pub(super) fn with_sea(trial: &FitTrial, s: &SeaEstimate) -> Result<FitTrial, FitError> {
    let set = |c, k, v| {
        set_number(c, k, v).map_err(|e| FitError::Data(format!("{}: {k} = {v}: {e}", trial.name)))
    };
    let base = set(&trial.base, "sea.hs", s.hs_m)?;
    let base = set(&base, "sea.tp", s.tp_s)?;
    Ok(FitTrial {
        base,
        ..trial.clone()
    })
}

/// The psd residuals' total Jacobian of `ps` over the craft parameters `free` at `p` and its
/// own sea at `sea` (columns: k parameters, then H_s, T_p; unscaled).
fn psd_jacobian(
    ps: &FitTrial,
    free: &[FreeParam],
    p: &[f64],
    sea: [f64; 2],
) -> Result<DMatrix<f64>, FitError> {
    let mut local = free.to_vec();
    local.extend(sea_params(None));
    let mut q = p[..free.len()].to_vec();
    q.extend_from_slice(&sea);
    let one = std::slice::from_ref(ps);
    let sig = converge_sigma(one, &local, &q, &mut [None])?;
    let pr = Problem::new(one, &local, sig, &q);
    let n = pr
        .residuals_at(&q)
        .ok_or_else(|| FitError::Data(pr.last_failure().unwrap_or_default()))?
        .len();
    total_jacobian(&pr, one, &local, &q, n)
}

/// The sea of `ps` estimated at craft parameters `p` (the rtf trial `rt` carries the craft),
/// its covariance, its linear map around `p` and the psd Jacobian there ([`psd_jacobian`]).
fn sea_at(
    rt: &FitTrial,
    ps: &FitTrial,
    free: &[FreeParam],
    t: usize,
    p: &[f64],
) -> Result<(SeaEstimate, DMatrix<f64>, SeaMap, DMatrix<f64>), FitError> {
    let plain = FitTrial {
        sea_map: None,
        ..rt.clone()
    };
    let craft = super::problem::craft_of(&plain, free, t, p)
        .map_err(|e| FitError::Data(format!("{}: {e}", ps.name)))?;
    let at_p = FitTrial {
        base: craft,
        sea_map: None,
        ..ps.clone()
    };
    let (s, c) = estimate(&at_p)?;
    let k = free.len();
    let sea = [s.hs_m, s.tp_s];
    let kj = psd_jacobian(
        &FitTrial {
            base: plain.base.clone(),
            ..at_p.clone()
        },
        free,
        p,
        sea,
    )?;
    let (kp, ks) = (kj.columns(0, k), kj.columns(k, 2));
    let slope = (ks.transpose() * ks)
        .try_inverse()
        .map(|inv| -(inv * ks.transpose() * kp))
        .unwrap_or_else(|| DMatrix::zeros(2, k));
    let map = SeaMap {
        p0: p[..k].to_vec(),
        s0: sea,
        slope,
    };
    Ok((s, c, map, kj))
}

/// An rtf fit of `free` to `rtf` with each trial's sea estimated from `psd` (the same trials'
/// auto-spectra, same order; `None` holds that trial's sea as given, e.g. a stated calm) as the
/// module doc describes; the estimates' covariance includes the sea's uncertainty. Returns the
/// result and the sea of each trial (`None` where held).
pub fn fit_with_sea(
    rtf: &[FitTrial],
    psd: &[Option<FitTrial>],
    free: &[FreeParam],
    starts: &[Vec<f64>],
    outer: usize,
) -> Result<(FitResult, Vec<Option<SeaEstimate>>), FitError> {
    let mut trials: Vec<FitTrial> = rtf.to_vec();
    let mut seas = vec![None; psd.len()];
    let mut covs = vec![DMatrix::<f64>::zeros(2, 2); psd.len()];
    let mut jacobians = vec![None; psd.len()];
    let mut p = starts.first().cloned().unwrap_or_default();
    let mut result: Option<FitResult> = None;
    let mut first = (0, 0, 0);
    for round in 0..ROUNDS {
        // the sea at the current craft, and its map around it
        let mut moved = false;
        for (t, ps) in psd.iter().enumerate() {
            let Some(ps) = ps else { continue };
            let predicted = trials[t].sea_map.as_ref().map(|m| m.at(&p));
            let (s, c, map, kj) = sea_at(&rtf[t], ps, free, t, &p)?;
            jacobians[t] = Some(kj);
            if let Some([hs, tp]) = predicted {
                if (s.hs_m - hs).abs() > 0.5 * s.hs_std_error_m
                    || (s.tp_s - tp).abs() > 0.5 * s.tp_std_error_s
                {
                    moved = true;
                }
            }
            trials[t] = FitTrial {
                sea_map: Some(map),
                ..with_sea(&rtf[t], &s)?
            };
            seas[t] = Some(s);
            covs[t] = c;
        }
        if round > 0 && !moved {
            break;
        }
        let r = if round == 0 {
            fit(&trials, free, starts, outer)?
        } else {
            fit(&trials, free, std::slice::from_ref(&p), outer)?
        };
        if round == 0 {
            first = (0, r.starts, r.starts_at_best);
        }
        first.0 += r.evaluations;
        p = r.parameters.iter().map(|e| e.value).collect();
        result = Some(r);
    }
    let mut result = result.ok_or_else(|| FitError::Data("nothing to fit".into()))?;
    (result.evaluations, result.starts, result.starts_at_best) = first;
    // the short-crested alternative, with its own sea estimate (super::refine)
    if refine::suspect_sea(&trials, free, result.chi2_per_dof) {
        if let Some(m) = short_crested(rtf, psd, &trials, free, &p, &result)? {
            let bases: Vec<&crate::craft::Craft> = trials.iter().map(|t| &t.base).collect();
            apply_refinement(&mut result, m, free, &bases);
        }
    }
    // the sea where the last map put it, written in; the maps cleared for the covariance
    for (t, s) in seas.iter_mut().enumerate() {
        let (Some(s), Some(map)) = (s.as_mut(), trials[t].sea_map.take()) else {
            continue;
        };
        [s.hs_m, s.tp_s] = map.at(&p);
        trials[t] = with_sea(&rtf[t], s)?;
    }
    propagate(&mut result, &trials, &jacobians, free, &covs)?;
    Ok((result, seas))
}

/// Adds a refinement checked after the fit to `result`: a material one widens each
/// misfit-aware standard error by its shift (in quadrature) and joins the verdict (re-judged
/// over the craft `bases` of the trials).
fn apply_refinement(
    result: &mut FitResult,
    m: refine::Refinement,
    free: &[FreeParam],
    bases: &[&crate::craft::Craft],
) {
    if m.material {
        for (e, d) in result.parameters.iter_mut().zip(&m.shift) {
            e.honest_std_error = e.honest_std_error.hypot(*d);
            e.honest_ci95 = (
                e.value - 1.96 * e.honest_std_error,
                e.value + 1.96 * e.honest_std_error,
            );
        }
    }
    result.refinements.push(m);
    result.verdict = verdict::judge(
        &result.parameters,
        free,
        bases,
        result.chi2_per_dof,
        &result.refinements,
    );
}

/// The short-crested alternative ([`refine::SHORT_CRESTED_S`]) of the rtf fit `result` at `p`
/// over `trials` (the rtf trials with their sea maps): each trial's sea re-estimated from its
/// auto-spectra (`psd`) with the alternative's spreading, then compared at `p`.
fn short_crested(
    rtf: &[FitTrial],
    psd: &[Option<FitTrial>],
    trials: &[FitTrial],
    free: &[FreeParam],
    p: &[f64],
    result: &FitResult,
) -> Result<Option<refine::Refinement>, FitError> {
    let Some(jp) = result.jacobian.as_ref() else {
        return Ok(None);
    };
    let to = refine::SHORT_CRESTED_S;
    let mut richer = Vec::new();
    for (t, rt) in rtf.iter().enumerate() {
        let alt = FitTrial {
            base: refine::refined(&rt.base, "sea.spreading_s", to),
            sea_map: None,
            jackknife: Vec::new(),
            ..rt.clone()
        };
        richer.push(match &psd[t] {
            Some(ps) => {
                let craft = super::problem::craft_of(&alt, free, t, p)
                    .map_err(|e| FitError::Data(format!("{}: {e}", ps.name)))?;
                let (s, _) = estimate(&FitTrial {
                    base: craft,
                    sea_map: None,
                    ..ps.clone()
                })?;
                with_sea(&alt, &s)?
            }
            None => alt,
        });
    }
    let mut warm = vec![None; trials.len()];
    let sigma = converge_sigma(trials, free, p, &mut warm)?;
    let problem = Problem::new(trials, free, sigma, p);
    let r = problem
        .residuals_at(p)
        .ok_or_else(|| FitError::Data(problem.last_failure().unwrap_or_default()))?;
    let dof = r.len().saturating_sub(free.len()).max(1);
    refine::compare(&richer, ("sea.spreading_s", 0.0, to), free, p, jp, &r, dof)
}

/// The joint covariance of the craft parameters p and the seas s (module doc, step 3) written
/// into `result`'s intervals, flags and verdict (`psd_jacobians`: each estimated trial's psd
/// Jacobian over [p, its sea], [`psd_jacobian`]). The two fits solve the estimating equations
/// g_p = J_pᵀ r_rtf(p, s) = 0 and g_s = K_sᵀ r_psd(p, s) = 0; their sandwich covariance is
/// A⁻¹ B A⁻ᵀ with the Gauss–Newton A = [[J_pᵀJ_p, J_pᵀJ_s], [K_sᵀK_p, K_sᵀK_s]] and B the
/// covariance of the scores, block-diagonal from each fit's own covariance (B_p = A_pp C_p A_pp,
/// B_s = A_ss C_s A_ss). Without the cross-term K_p (auto-spectra free of p) the p-block is
/// C_p + G C_s Gᵀ with G = −A_pp⁻¹ J_pᵀ J_s; with it, a direction that both objectives leave
/// free (a fan flow, a discharge coefficient and H_s moving together) shows as a huge
/// variance instead of a confident wrong value. Everything in parameters scaled by |value|.
fn propagate(
    result: &mut FitResult,
    trials: &[FitTrial],
    psd_jacobians: &[Option<DMatrix<f64>>],
    free: &[FreeParam],
    sea_cov: &[DMatrix<f64>],
) -> Result<(), FitError> {
    let k = free.len();
    let per_trial = trials.len() > 1;
    let estimated: Vec<usize> = (0..trials.len())
        .filter(|&t| psd_jacobians[t].is_some())
        .collect();
    let m = 2 * estimated.len();
    let mut ext = free.to_vec();
    let mut p: Vec<f64> = result.parameters.iter().map(|e| e.value).collect();
    for &t in &estimated {
        for f in sea_params(per_trial.then_some(t)) {
            p.push(crate::craft::get_number(&trials[t].base, &f.path).unwrap_or(f64::NAN));
            ext.push(f);
        }
    }
    let scale: Vec<f64> = p.iter().map(|v| v.abs().max(1e-300)).collect();
    let scaled = |j: DMatrix<f64>| {
        let (r, c) = j.shape();
        DMatrix::from_fn(r, c, |i, c| j[(i, c)] * scale[c])
    };
    // rtf: J = [J_p J_s] over every trial
    let mut warm = vec![None; trials.len()];
    let sigma = converge_sigma(trials, &ext, &p, &mut warm)?;
    let problem = Problem::new(trials, &ext, sigma, &p);
    let j = scaled(total_jacobian(
        &problem,
        trials,
        &ext,
        &p,
        result.n_residuals,
    )?);
    // psd: per estimated trial, its rows over [p, own sea] placed at its sea's columns
    let mut a = DMatrix::<f64>::zeros(k + m, k + m);
    a.view_mut((0, 0), (k, k + m))
        .copy_from(&(j.columns(0, k).transpose() * &j));
    for (slot, &t) in estimated.iter().enumerate() {
        let Some(kt) = &psd_jacobians[t] else {
            continue;
        };
        let n = kt.nrows();
        let kt = DMatrix::from_fn(n, k + 2, |i, c| {
            let col = if c < k { c } else { k + 2 * slot + (c - k) };
            kt[(i, c)] * scale[col]
        });
        let ks = kt.columns(k, 2).into_owned();
        let row = ks.transpose() * &kt; // 2 × (k + 2)
        let r0 = k + 2 * slot;
        a.view_mut((r0, 0), (2, k)).copy_from(&row.columns(0, k));
        a.view_mut((r0, r0), (2, 2)).copy_from(&row.columns(k, 2));
    }
    let ridge = 1e-12 * a.diagonal().abs().sum().max(1e-300) / (k + m) as f64;
    let mut ar = a.clone();
    for c in 0..k + m {
        ar[(c, c)] += ridge;
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Ok(());
    }
    let Some(inv) = ar.try_inverse() else {
        return Ok(());
    };
    // B from each fit's own covariance (the statistical or the misfit-aware one of p), scaled
    let joint = |se: &dyn Fn(&super::Estimate) -> f64| -> Option<DMatrix<f64>> {
        let cov_p = DMatrix::from_fn(k, k, |i, c| {
            let (x, y) = (&result.parameters[i], &result.parameters[c]);
            let rho = if i == c {
                1.0
            } else {
                result.correlation[i][c]
            };
            rho * se(x) * se(y) / (scale[i] * scale[c])
        });
        let app = a.view((0, 0), (k, k)).into_owned();
        let mut b = DMatrix::<f64>::zeros(k + m, k + m);
        b.view_mut((0, 0), (k, k)).copy_from(&(&app * cov_p * &app));
        for (slot, &t) in estimated.iter().enumerate() {
            let r0 = k + 2 * slot;
            let c = DMatrix::from_fn(2, 2, |i, j| {
                sea_cov[t][(i, j)] / (scale[r0 + i] * scale[r0 + j])
            });
            let ass = a.view((r0, r0), (2, 2)).into_owned();
            b.view_mut((r0, r0), (2, 2)).copy_from(&(&ass * c * &ass));
        }
        let full = &inv * b * inv.transpose();
        let cov = DMatrix::from_fn(k, k, |i, c| full[(i, c)] * scale[i] * scale[c]);
        cov.iter().all(|v| v.is_finite()).then_some(cov)
    };
    let (Some(cov), Some(honest)) = (
        joint(&|e: &super::Estimate| e.std_error),
        joint(&|e: &super::Estimate| e.honest_std_error),
    ) else {
        return Ok(());
    };
    let names: Vec<String> = result.parameters.iter().map(|e| e.path.clone()).collect();
    let (mut parameters, correlation) = estimates(free, &names, &p[..k], Some(&cov), Some(&honest));
    for (e, old) in parameters.iter_mut().zip(&result.parameters) {
        e.honest_candidates = old.honest_candidates;
    }
    let bases: Vec<&crate::craft::Craft> = trials.iter().map(|t| &t.base).collect();
    result.verdict = verdict::judge(
        &parameters,
        free,
        &bases,
        result.chi2_per_dof,
        &result.refinements,
    );
    result.parameters = parameters;
    result.correlation = correlation;
    Ok(())
}
