//! The least-squares problem of a fit over one or several trials: the model side of each
//! objective (kernel-averaged model spectra of every modelled input, the recorder's noise floor
//! and prefilters) and the weighted residuals, with the gap rms σ frozen per trial inside each
//! Levenberg–Marquardt run.

use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use num_complex::Complex64;

use super::data::{BinGrid, Measured};
use super::FreeParam;
use crate::craft::set_in_place;
use crate::craft::Craft;
use crate::model::spectra::ModelChannel;
use crate::model::{Condition, Frozen, Model, ModelError};
use crate::prefilter::cross_gain;

/// One trial of a fit: what was measured, the model channels, and the craft with this trial's
/// speed and sea state (the fixed parameters).
#[derive(Debug, Clone)]
pub struct FitTrial {
    /// Name (for per-trial parameters and messages).
    pub name: String,
    /// The measured side.
    pub data: Measured,
    /// Model channels, indexed as the data index them.
    pub channels: Vec<ModelChannel>,
    /// The craft at this trial's condition (`operation.speed_kn`, `sea.*`).
    pub base: Craft,
    /// Sample rate of the log [Hz].
    pub fs_hz: f64,
    /// The recorder's noise floor per channel [unit²/Hz], added to the model's auto-spectra
    /// ([`super::noise`]).
    pub noise_psd: Vec<f64>,
    /// The sea as a function of the free parameters, when it is estimated alongside
    /// ([`super::sea_map`]); none: the sea of `base`.
    pub sea_map: Option<super::sea_map::SeaMap>,
    /// The objective's data re-formed without each of the record's time blocks in turn, for
    /// the misfit-aware interval ([`super::jackknife`]); empty: no jackknife.
    pub jackknife: Vec<Measured>,
}

/// Kernel-averaged model spectra Σ_inputs ⟨conj(H_x) H_y S_input⟩ of `pairs` on the bins of
/// `grid`, with the prefilters applied and, on auto-spectra, the recorder's noise floor
/// `noise_psd` of each channel [unit²/Hz] ([`super::noise::floors`]).
pub fn model_spectra(
    model: &Model,
    fz: &Frozen,
    craft: &Craft,
    channels: &[ModelChannel],
    grid: &BinGrid,
    pairs: &[(usize, usize)],
    noise_psd: &[f64],
) -> Result<Vec<Vec<Complex64>>, ModelError> {
    let fine = grid.fine();
    let nb = grid.bins.len();
    let m = grid.weights.len();
    let mut used: Vec<usize> = pairs.iter().flat_map(|&(x, y)| [x, y]).collect();
    used.sort_unstable();
    used.dedup();
    let gains: Vec<Vec<Complex64>> = pairs
        .iter()
        .map(|&(x, y)| {
            fine.iter()
                .map(|&f| {
                    cross_gain(
                        channels[x].prefilter.as_ref(),
                        channels[y].prefilter.as_ref(),
                        f,
                    )
                })
                .collect()
        })
        .collect();
    let mut out = vec![vec![Complex64::new(0.0, 0.0); nb]; pairs.len()];
    // the sea's inputs solved together (one assembly per frequency for all headings)
    let sea = if model.sea_inputs().is_empty() {
        Vec::new()
    } else {
        model.sea_raos(fz, &fine)?
    };
    for (input, spec) in crate::model::excitation::excitations(model, &craft.synth) {
        let own;
        let rao = match input {
            crate::model::Input::WaveFrom(i) => &sea[i],
            crate::model::Input::Wave => &sea[0],
            crate::model::Input::Leak(_) => {
                own = model.response(fz, &fine, input)?;
                &own
            }
        };
        let s: Vec<f64> = fine.iter().map(|&f| spec(f)).collect();
        let mut h: Vec<Vec<Complex64>> = vec![Vec::new(); channels.len()];
        for &c in &used {
            h[c] = model.transfer(rao, &channels[c].output);
        }
        for (pi, &(x, y)) in pairs.iter().enumerate() {
            let g = &gains[pi];
            let fine_xy: Vec<Complex64> = (0..fine.len())
                .map(|i| h[x][i].conj() * h[y][i] * g[i] * s[i])
                .collect();
            for (k, v) in out[pi].iter_mut().enumerate() {
                let base = k * grid.per_bin;
                *v += (0..m)
                    .map(|j| fine_xy[base + j] * grid.weights[j])
                    .sum::<Complex64>();
            }
        }
    }
    for (pi, &(x, y)) in pairs.iter().enumerate() {
        if x == y {
            let floor = noise_psd[x];
            out[pi].iter_mut().for_each(|v| v.re += floor);
        }
    }
    Ok(out)
}

/// Weighted residuals of one trial at `craft` with the gap rms `sigma` frozen, appended to
/// `out`, and the fit-band bin each comes from appended to `bins` (residuals of one bin and of
/// nearby bins are correlated, which the covariance accounts for).
pub fn trial_residuals(
    trial: &FitTrial,
    craft: &Craft,
    sigma: [f64; 2],
    out: &mut Vec<f64>,
    bins: &mut Vec<usize>,
) -> Result<(), ModelError> {
    let model = Model::new(craft, &Condition::of_craft(craft));
    let lin = model.linearisation_at(sigma)?;
    let fz = model.freeze(&lin);
    let pairs = trial.data.pairs();
    let sp = model_spectra(
        &model,
        &fz,
        craft,
        &trial.channels,
        trial.data.grid(),
        &pairs,
        &trial.noise_psd,
    )?;
    match &trial.data {
        Measured::Rtf(d) => {
            for pi in 0..d.pairs.len() {
                let (sxy, sxx) = (&sp[2 * pi], &sp[2 * pi + 1]);
                for k in 0..d.grid.bins.len() {
                    let sd = d.sigma[pi][k];
                    if !sd.is_finite() {
                        continue;
                    }
                    let t = if sxx[k].re > 0.0 {
                        sxy[k] / sxx[k].re
                    } else {
                        Complex64::new(0.0, 0.0)
                    };
                    let r = (d.t[pi][k] - t) / sd;
                    out.extend([r.re, r.im]);
                    bins.extend([k, k]);
                }
            }
        }
        Measured::Psd(d) => {
            for (ci, row) in d.log_s.iter().enumerate() {
                for (k, &ls) in row.iter().enumerate() {
                    if !ls.is_finite() {
                        continue;
                    }
                    let s = sp[ci][k].re.max(1e-300);
                    out.push((ls - s.ln()) * d.weight);
                    bins.push(k);
                }
            }
        }
    }
    Ok(())
}

/// The parameter vector's map p = lo + (hi − lo)(1 + tanh u)/2, which keeps every step inside
/// the bounds.
pub fn to_p(u: f64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * 0.5 * (1.0 + u.tanh())
}

/// The inverse of [`to_p`] (clamped just inside the bounds).
pub fn to_u(p: f64, lo: f64, hi: f64) -> f64 {
    let z = (2.0 * (p - lo) / (hi - lo) - 1.0).clamp(-0.999_999, 0.999_999);
    z.atanh()
}

/// Residuals and the (trial, bin) each comes from.
pub type BinnedResiduals = (DVector<f64>, Vec<(usize, usize)>);

/// A fit over `trials` with σ frozen at `sigma` (one per trial).
pub struct Problem<'a> {
    /// The trials.
    pub trials: &'a [FitTrial],
    /// The free parameters (per-trial ones carry their trial).
    pub free: &'a [FreeParam],
    /// Frozen gap rms per trial.
    pub sigma: Vec<[f64; 2]>,
    u: DVector<f64>,
    /// Why the model last failed to give residuals (the solver only sees `None`).
    failure: std::sync::Mutex<Option<String>>,
}

impl<'a> Problem<'a> {
    /// A problem starting at parameter values `p0`.
    pub fn new(
        trials: &'a [FitTrial],
        free: &'a [FreeParam],
        sigma: Vec<[f64; 2]>,
        p0: &[f64],
    ) -> Problem<'a> {
        let u = DVector::from_iterator(
            free.len(),
            free.iter().zip(p0).map(|(f, &p)| to_u(p, f.lo, f.hi)),
        );
        Problem {
            trials,
            free,
            sigma,
            u,
            failure: std::sync::Mutex::new(None),
        }
    }

    /// Current parameter values.
    pub fn values(&self) -> Vec<f64> {
        self.values_of(&self.u)
    }

    fn values_of(&self, u: &DVector<f64>) -> Vec<f64> {
        self.free
            .iter()
            .zip(u.iter())
            .map(|(f, &u)| to_p(u, f.lo, f.hi))
            .collect()
    }

    /// Residuals at parameter values `p` (None when the model fails there).
    pub fn residuals_at(&self, p: &[f64]) -> Option<DVector<f64>> {
        self.residuals_with_bins(p).map(|(r, _)| r)
    }

    /// Residuals at `p` and, for each, its (trial, bin).
    pub fn residuals_with_bins(&self, p: &[f64]) -> Option<BinnedResiduals> {
        let mut out = Vec::new();
        let mut where_ = Vec::new();
        let mut bins = Vec::new();
        let fail = |why: String| {
            if let Ok(mut f) = self.failure.lock() {
                *f = Some(why);
            }
        };
        for (t, trial) in self.trials.iter().enumerate() {
            let craft = craft_of(trial, self.free, t, p)
                .map_err(|e| fail(format!("{}: {e}", trial.name)))
                .ok()?;
            bins.clear();
            trial_residuals(trial, &craft, self.sigma[t], &mut out, &mut bins)
                .map_err(|e| fail(format!("{}: {e}", trial.name)))
                .ok()?;
            where_.extend(bins.iter().map(|&k| (t, k)));
        }
        Some((DVector::from_vec(out), where_))
    }

    /// Why the model last failed to give residuals, if it did (a parameter the craft refuses,
    /// a mean flow with no balance), for the message of a failed fit.
    pub fn last_failure(&self) -> Option<String> {
        self.failure.lock().ok().and_then(|f| f.clone())
    }
}

/// The craft of trial `t` with the shared parameters and `t`'s own set to `p`; `Err` says which
/// value the craft refuses and why.
pub fn craft_of(
    trial: &FitTrial,
    free: &[FreeParam],
    t: usize,
    p: &[f64],
) -> Result<Craft, String> {
    // in place (no TOML round trip): this runs at every residual evaluation
    let mut c = trial.base.clone();
    for (f, &v) in free.iter().zip(p) {
        if f.trial.is_none_or(|k| k == t) {
            set_in_place(&mut c, &f.path, v)?;
        }
    }
    if let Some(map) = &trial.sea_map {
        let [hs, tp] = map.at(p);
        set_in_place(&mut c, "sea.hs", hs)?;
        set_in_place(&mut c, "sea.tp", tp)?;
    }
    Ok(c)
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.values())
    }

    /// Forward differences in u, the columns in parallel.
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        use rayon::prelude::*;
        let r0 = self.residuals()?;
        let h = 1e-5;
        let cols: Vec<Option<DVector<f64>>> = (0..self.free.len())
            .into_par_iter()
            .map(|c| {
                let mut u = self.u.clone();
                u[c] += h;
                let r1 = self.residuals_at(&self.values_of(&u))?;
                Some((r1 - &r0) / h)
            })
            .collect();
        let mut j = DMatrix::zeros(r0.len(), self.free.len());
        for (c, col) in cols.into_iter().enumerate() {
            j.set_column(c, &col?);
        }
        Some(j)
    }
}
