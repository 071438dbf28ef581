//! Limit cycles over one craft key (`cobble limit-cycles`): at each value, the linear stability
//! (the largest real part among the roots of `cobble modes`), the time-domain outcome of a small
//! perturbation released in calm water ([`crate::model::nonlinear::limit_cycle`]) and the
//! harmonic-balance prediction of the cycle ([`crate::model::nonlinear::harmonic`]); and where
//! the linear roots and the time domain put the onset of instability.

use rayon::prelude::*;

use super::sweep::Axis;
use crate::craft::{set_number, Craft};
use num_complex::Complex64;

use crate::model::modes::{eigenvalues, without_structural_root, F_REF_HZ};
use crate::model::nonlinear::harmonic::predict;
use crate::model::nonlinear::limit_cycle::{free_run, FreeRun};
use crate::model::nonlinear::Plant;
use crate::model::{Condition, Model, ModelError};

/// The perturbation released: μ_0 = 0.002 (0.2 % of p0 in uniform pressure).
pub const PERTURBATION_MU0: f64 = 0.002;

/// One value of the swept key.
#[derive(Debug, Clone, PartialEq)]
pub struct CyclePoint {
    /// The key's value.
    pub value: f64,
    /// Largest real part of the linear roots [1/s], and that root's frequency [Hz].
    pub max_re_per_s: f64,
    /// Frequency of the root with the largest real part [Hz].
    pub root_freq_hz: f64,
    /// The largest real part among the roots with |s| ≥ 2π·1 Hz (the cushion dynamics, as
    /// `cobble sweep`'s stability band) [1/s]: the onset is read from it, so that a slow
    /// rigid-body root below 1 Hz does not bend the interpolation.
    pub max_re_band_per_s: f64,
    /// What the time domain did.
    pub run: FreeRun,
    /// Harmonic balance: amplitude as std (peak/√2) of the pressure at the reference point
    /// [Pa] and frequency [Hz]; `None` where no cycle is predicted.
    pub hb: Option<(f64, f64)>,
}

/// The study: every value's point (or why the model failed there) and the onsets.
#[derive(Debug, Clone)]
pub struct Study {
    /// Per value: the point, or the model's error.
    pub points: Vec<(f64, Result<CyclePoint, String>)>,
    /// Where the largest real part of the linear roots of the cushion band (≥ 1 Hz) crosses zero
    /// (linear interpolation between values), if it does.
    pub onset_linear: Option<f64>,
    /// Where the time domain's initial growth rate crosses zero, if it does.
    pub onset_time_domain: Option<f64>,
}

/// What a study looks at: the pressure at `x_ref` [m], for `duration_s` s, the roots up to
/// `fmax_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Watch {
    /// Cushion position of the pressure watched (the craft's p_aft sensor) [m].
    pub x_ref: f64,
    /// Time-domain duration (≥ 40 s) [s].
    pub duration_s: f64,
    /// Roots considered up to |s|/2π ≤ this [Hz]: the highest acoustic modes, kept for the
    /// convergence of the boundary pressures (MODEL.md §4), see the quasi-static fan curve
    /// up to 100 Hz and more, where no real fan follows it.
    pub fmax_hz: f64,
}

/// The largest real part among the roots `eig` (of `cobble modes`, structural root removed)
/// with 2π`fmin_hz` ≤ |s| ≤ 2π`fmax_hz`, and that root's frequency [1/s, Hz].
pub fn max_real_part(eig: &[Complex64], fmin_hz: f64, fmax_hz: f64) -> (f64, f64) {
    let two_pi = 2.0 * std::f64::consts::PI;
    eig.iter()
        .filter(|s| s.re.is_finite() && s.im >= 0.0)
        .filter(|s| (two_pi * fmin_hz..=two_pi * fmax_hz).contains(&s.norm()))
        .map(|s| (s.re, s.im / two_pi))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NAN, f64::NAN))
}

/// One point: `craft` at `cond`, as `watch` says.
pub fn point(
    craft: &Craft,
    cond: &Condition,
    watch: &Watch,
    value: f64,
) -> Result<CyclePoint, ModelError> {
    let model = Model::new(craft, cond);
    let lin = model.linearise(&craft.solver, None)?;
    let eig = without_structural_root(eigenvalues(&model, &model.freeze(&lin), F_REF_HZ));
    let (max_re_per_s, root_freq_hz) = max_real_part(&eig, 0.0, watch.fmax_hz);
    let (max_re_band_per_s, _) =
        max_real_part(&eig, crate::design::evaluate::F_BAND_HZ, watch.fmax_hz);
    let (x_ref, duration_s) = (watch.x_ref, watch.duration_s);
    let plant = Plant::new(craft, &model, &lin)?;
    let run = free_run(&plant, x_ref, PERTURBATION_MU0, duration_s)?;
    let hb = predict(craft, &model, &lin, x_ref, watch.fmax_hz)?
        .map(|p| (p.amplitude_pa / std::f64::consts::SQRT_2, p.freq_hz));
    Ok(CyclePoint {
        value,
        max_re_per_s,
        root_freq_hz,
        max_re_band_per_s,
        run,
        hb,
    })
}

/// Where a piecewise-linear (x, y) first crosses zero.
pub fn zero_crossing(pts: &[(f64, f64)]) -> Option<f64> {
    pts.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        (y0.is_finite() && y1.is_finite() && y0 * y1 <= 0.0 && y0 != y1)
            .then(|| x0 + (x1 - x0) * y0 / (y0 - y1))
    })
}

/// Runs the study of `axis` on `craft` (parallel over values).
pub fn run(
    craft: &Craft,
    condition: &(dyn Fn(&Craft) -> Result<Condition, String> + Sync),
    axis: &Axis,
    watch: &Watch,
) -> Study {
    let points: Vec<(f64, Result<CyclePoint, String>)> = axis
        .values()
        .into_par_iter()
        .map(|v| {
            let r = set_number(craft, &axis.key, v).and_then(|c| {
                let cond = condition(&c)?;
                point(&c, &cond, watch, v).map_err(|e| e.to_string())
            });
            (v, r)
        })
        .collect();
    let ok: Vec<&CyclePoint> = points.iter().filter_map(|p| p.1.as_ref().ok()).collect();
    let lin: Vec<(f64, f64)> = ok.iter().map(|p| (p.value, p.max_re_band_per_s)).collect();
    let td: Vec<(f64, f64)> = ok.iter().map(|p| (p.value, p.run.growth_per_s)).collect();
    Study {
        onset_linear: zero_crossing(&lin),
        onset_time_domain: zero_crossing(&td),
        points,
    }
}
