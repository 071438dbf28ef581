//! Calibration: fitting craft parameters to a trial by the relative transfer functions
//! (MODEL.md §17), with Levenberg–Marquardt (the `levenberg-marquardt` crate) and honest
//! uncertainties. First version: the `rtf` objective only (see `issues` for what is open).
//!
//! Measured T_{y|x} = S_xy/S_xx against the model's, with both formed the way a Welch estimate
//! forms them: the model cross- and auto-spectra are averaged over each bin (MODEL.md §11.5)
//! before the ratio. Residuals are the real and imaginary parts of T_meas − T_model divided by
//! the Bendat–Piersol standard deviation |T|·√((1 − γ²)/(2γ²n_d)); bins whose coherence is below
//! the 95 % significance level are left out. Parameters are bounded by the map
//! p = lo + (hi − lo)(1 + tanh u)/2; the describing functions are frozen inside each LM run and
//! re-converged in an outer loop (MODEL.md §17.4). The covariance (JᵀJ)⁻¹ (residuals already
//! weighted) is scaled by the reduced χ².

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use num_complex::Complex64;

use crate::craft::{get_number, set_number, Craft};
use crate::model::spectra::ModelChannel;
use crate::model::{Condition, Linearisation, Model};
use crate::spectral::CrossSpectra;

/// A free parameter: a craft key path and its bounds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FreeParam {
    /// Key path, e.g. `bag.dvc_dpc`.
    pub path: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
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

/// The measured relative transfer functions T_{y|x} on the fit band.
#[derive(Debug, Clone)]
pub struct RtfData {
    /// Bin frequencies used [Hz].
    pub bins: Vec<f64>,
    /// (reference, other) indices into the model channels.
    pub pairs: Vec<(usize, usize)>,
    /// Measured T per pair and bin (NaN where the bin is excluded).
    pub t: Vec<Vec<Complex64>>,
    /// Standard deviation per real component, per pair and bin.
    pub sigma: Vec<Vec<f64>>,
    /// Frequency offsets of the model sub-grid around each bin [Hz] and their weights (the
    /// estimate's window kernel |W|², normalised).
    pub kernel: (Vec<f64>, Vec<f64>),
}

impl RtfData {
    /// T_{y|x} of `pairs` (indices of the spectra's channels) over [f_lo, f_hi].
    pub fn new(
        s: &CrossSpectra,
        pairs: &[(usize, usize)],
        band: (f64, f64),
    ) -> Result<RtfData, FitError> {
        let idx: Vec<usize> = (0..s.freqs_hz.len())
            .filter(|&k| (band.0..=band.1).contains(&s.freqs_hz[k]))
            .collect();
        let n_d = s.n_effective();
        let sig = s.coherence_significance(0.05);
        let mut t = Vec::new();
        let mut sigma = Vec::new();
        for &(x, y) in pairs {
            let h = s.h1(x, y).expect("estimated");
            let g = s.coherence(x, y).expect("estimated");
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
        let offsets = crate::spectral::bin_offsets(s.config.df_hz(), 2, 6);
        let weights = crate::spectral::spectral_weights(
            &s.config.window.periodic(s.config.nperseg),
            s.config.fs_hz,
            &offsets,
        );
        Ok(RtfData {
            bins: idx.iter().map(|&k| s.freqs_hz[k]).collect(),
            pairs: pairs.to_vec(),
            t,
            sigma,
            kernel: (offsets, weights),
        })
    }
}

/// The least-squares problem of an `rtf` fit.
pub struct RtfProblem<'a> {
    base: Craft,
    cond: Condition,
    free: Vec<FreeParam>,
    channels: &'a [ModelChannel],
    data: &'a RtfData,
    lin: Linearisation,
    u: DVector<f64>,
}

fn to_p(u: f64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * 0.5 * (1.0 + u.tanh())
}

fn to_u(p: f64, lo: f64, hi: f64) -> f64 {
    let z = (2.0 * (p - lo) / (hi - lo) - 1.0).clamp(-0.999_999, 0.999_999);
    z.atanh()
}

impl<'a> RtfProblem<'a> {
    /// A problem starting at parameter values `p0`.
    pub fn new(
        base: &Craft,
        cond: Condition,
        free: &[FreeParam],
        channels: &'a [ModelChannel],
        data: &'a RtfData,
        lin: Linearisation,
        p0: &[f64],
    ) -> RtfProblem<'a> {
        let u = DVector::from_iterator(
            free.len(),
            free.iter().zip(p0).map(|(f, &p)| to_u(p, f.lo, f.hi)),
        );
        RtfProblem {
            base: base.clone(),
            cond,
            free: free.to_vec(),
            channels,
            data,
            lin,
            u,
        }
    }

    /// Current parameter values.
    pub fn values(&self) -> Vec<f64> {
        self.free
            .iter()
            .zip(self.u.iter())
            .map(|(f, &u)| to_p(u, f.lo, f.hi))
            .collect()
    }

    /// The craft at parameter values `p`.
    pub fn craft_at(&self, p: &[f64]) -> Option<Craft> {
        let mut c = self.base.clone();
        for (f, &v) in self.free.iter().zip(p) {
            c = set_number(&c, &f.path, v).ok()?;
        }
        Some(c)
    }

    /// dp/du at the current point.
    pub fn dp_du(&self) -> Vec<f64> {
        self.free
            .iter()
            .zip(self.u.iter())
            .map(|(f, &u)| (f.hi - f.lo) * 0.5 * (1.0 - u.tanh().powi(2)))
            .collect()
    }

    fn residuals_at(&self, p: &[f64]) -> Option<DVector<f64>> {
        let craft = self.craft_at(p)?;
        let model = Model::new(&craft, &self.cond);
        let fz = model.freeze(&self.lin);
        let d = self.data;
        let (offs, wts) = &d.kernel;
        let m = offs.len();
        let grid: Vec<f64> = d
            .bins
            .iter()
            .flat_map(|&b| offs.iter().map(move |&o| (b + o).max(1e-3)))
            .collect();
        // Σ over the independent inputs (sea, seal flutter) of the kernel-weighted cross- and
        // auto-spectra, then the ratio: T as a Welch estimate of the multi-input process forms it.
        let np = d.pairs.len();
        let nb = d.bins.len();
        let mut sxy = vec![Complex64::new(0.0, 0.0); np * nb];
        let mut sxx = vec![0.0; np * nb];
        for (input, spec) in crate::model::excitation::excitations(&model, &craft.synth) {
            let rao = model.response(&fz, &grid, input).ok()?;
            let s: Vec<f64> = grid.iter().map(|&f| spec(f)).collect();
            let h: Vec<Vec<Complex64>> = self
                .channels
                .iter()
                .map(|c| model.transfer(&rao, &c.output))
                .collect();
            for (pi, &(x, y)) in d.pairs.iter().enumerate() {
                for k in 0..nb {
                    for (j, w) in wts.iter().enumerate() {
                        let i = k * m + j;
                        sxy[pi * nb + k] += h[x][i].conj() * h[y][i] * (s[i] * w);
                        sxx[pi * nb + k] += h[x][i].norm_sqr() * s[i] * w;
                    }
                }
            }
        }
        let mut out = Vec::new();
        for pi in 0..np {
            for k in 0..nb {
                let (tm, sd) = (d.t[pi][k], d.sigma[pi][k]);
                if !sd.is_finite() {
                    continue;
                }
                let xx = sxx[pi * nb + k];
                let t = if xx > 0.0 {
                    sxy[pi * nb + k] / xx
                } else {
                    Complex64::new(0.0, 0.0)
                };
                let r = (tm - t) / sd;
                out.push(r.re);
                out.push(r.im);
            }
        }
        Some(DVector::from_vec(out))
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for RtfProblem<'_> {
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

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = self.residuals()?;
        let mut j = DMatrix::zeros(r0.len(), self.free.len());
        for c in 0..self.free.len() {
            let h = 1e-5;
            let mut u = self.u.clone();
            u[c] += h;
            let p: Vec<f64> = self
                .free
                .iter()
                .zip(u.iter())
                .map(|(f, &v)| to_p(v, f.lo, f.hi))
                .collect();
            let r1 = self.residuals_at(&p)?;
            j.set_column(c, &((r1 - &r0) / h));
        }
        Some(j)
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Estimate {
    /// Key path.
    pub path: String,
    /// Fitted value.
    pub value: f64,
    /// Standard error (covariance scaled by the reduced χ²).
    pub std_error: f64,
    /// 95 % interval.
    pub ci95: (f64, f64),
    /// Whether the value sits within 0.1 % of a bound.
    pub at_bound: bool,
    /// Whether the data cannot determine it: a standard error above 50 % of the value (a
    /// direction of the scaled Jacobian with a vanishing singular value gets one).
    pub not_identifiable: bool,
}

/// The outcome of a fit.
#[derive(Debug, Clone, serde::Serialize)]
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
}

/// Fits `free` to `data` from each of `starts` (parameter vectors); the describing functions are
/// re-converged `outer` times at the current estimate.
pub fn fit_rtf(
    base: &Craft,
    cond: Condition,
    free: &[FreeParam],
    channels: &[ModelChannel],
    data: &RtfData,
    starts: &[Vec<f64>],
    outer: usize,
) -> Result<FitResult, FitError> {
    let mut best: Option<(f64, Vec<f64>, Linearisation)> = None;
    let mut chis = Vec::new();
    let mut evaluations = 0;
    let mut termination = String::new();
    for p0 in starts {
        let mut p = p0.clone();
        let mut lin: Option<Linearisation> = None;
        let mut chi2 = f64::INFINITY;
        for _ in 0..outer.max(1) {
            let craft = set_all(base, free, &p)?;
            let model = Model::new(&craft, &cond);
            let l = model.linearise(&craft.solver, lin.as_ref())?;
            let problem = RtfProblem::new(base, cond, free, channels, data, l.clone(), &p);
            let (problem, report) = LevenbergMarquardt::new()
                .with_patience(60)
                .minimize(problem);
            evaluations += report.number_of_evaluations;
            termination = format!("{:?}", report.termination);
            p = problem.values();
            chi2 = 2.0 * report.objective_function;
            lin = Some(l);
        }
        chis.push(chi2);
        if best.as_ref().is_none_or(|b| chi2 < b.0) {
            best = Some((chi2, p, lin.expect("at least one outer iteration")));
        }
    }
    let (chi2, p, lin) = best.ok_or_else(|| FitError::Data("no starts".into()))?;
    let problem = RtfProblem::new(base, cond, free, channels, data, lin, &p);
    let r = problem
        .residuals()
        .ok_or_else(|| FitError::Data("the model failed at the optimum".into()))?;
    let ju = problem
        .jacobian()
        .ok_or_else(|| FitError::Data("the model failed at the optimum".into()))?;
    let dp = problem.dp_du();
    let jp = DMatrix::from_fn(ju.nrows(), ju.ncols(), |i, c| ju[(i, c)] / dp[c]);
    let n = r.len();
    let k = free.len();
    let dof = n.saturating_sub(k).max(1);
    let red = r.norm_squared() / dof as f64;
    // Covariance in parameters scaled by |p|, with a whisper of ridge so that a direction the
    // data do not inform gets a huge variance (and the flag) instead of breaking the inverse.
    let scale: Vec<f64> = p.iter().map(|v| v.abs().max(1e-300)).collect();
    let scaled = DMatrix::from_fn(jp.nrows(), k, |i, c| jp[(i, c)] * scale[c]);
    let mut a = scaled.transpose() * &scaled;
    let ridge = 1e-12 * a.trace().max(1e-300) / k as f64;
    for c in 0..k {
        a[(c, c)] += ridge;
    }
    let cov = a
        .try_inverse()
        .map(|inv| DMatrix::from_fn(k, k, |i, j| inv[(i, j)] * red * scale[i] * scale[j]));
    let sv = scaled.svd(false, false).singular_values;
    let mut parameters = Vec::new();
    let mut correlation = vec![vec![f64::NAN; k]; k];
    for c in 0..k {
        let var = cov.as_ref().map_or(f64::INFINITY, |m| m[(c, c)]);
        let se = var.max(0.0).sqrt();
        let f = &free[c];
        parameters.push(Estimate {
            path: f.path.clone(),
            value: p[c],
            std_error: se,
            ci95: (p[c] - 1.96 * se, p[c] + 1.96 * se),
            at_bound: (p[c] - f.lo).abs() < 1e-3 * (f.hi - f.lo)
                || (f.hi - p[c]).abs() < 1e-3 * (f.hi - f.lo),
            not_identifiable: !se.is_finite() || se > 0.5 * p[c].abs(),
        });
        if let Some(m) = &cov {
            for d in 0..k {
                correlation[c][d] = m[(c, d)] / (m[(c, c)] * m[(d, d)]).sqrt();
            }
        }
    }
    let at_best = chis.iter().filter(|&&x| x <= chi2 * 1.001 + 1e-9).count();
    Ok(FitResult {
        parameters,
        correlation,
        singular_values: sv.iter().copied().collect(),
        chi2_per_dof: chi2 / dof as f64,
        n_residuals: n,
        evaluations,
        termination,
        starts: starts.len(),
        starts_at_best: at_best,
    })
}

/// The parameters a calibration frees when none are named: those MODEL.md §17.2 marks as
/// identifiable from relative transfer functions. Bag craft: the bag compliance ∂V_c/∂p_c, β∞
/// through ∂V_b/∂p_c, and the pitch inertia; panel craft: the pitch inertia and the stern gap
/// (through N_R = z_m/σ at the trial's sea state).
pub fn default_free(craft: &Craft) -> &'static [&'static str] {
    if craft.seal_type == "bag" {
        &["bag.dvc_dpc", "bag.dvb_dpc", "mass.pitch_inertia"]
    } else {
        &["mass.pitch_inertia", "seals.stern.mean_gap"]
    }
}

/// `base` with every free parameter set to `p`.
pub fn set_all(base: &Craft, free: &[FreeParam], p: &[f64]) -> Result<Craft, FitError> {
    let mut c = base.clone();
    for (f, &v) in free.iter().zip(p) {
        c = set_number(&c, &f.path, v).map_err(|_| FitError::UnknownParameter(f.path.clone()))?;
    }
    Ok(c)
}

/// Checks the free parameters against the craft and fills default bounds.
pub fn free_params(
    craft: &Craft,
    names: &[String],
    bounds: &[(String, f64, f64)],
) -> Result<Vec<FreeParam>, FitError> {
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
            })
        })
        .collect()
}
