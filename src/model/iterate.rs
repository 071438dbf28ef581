//! The statistical-linearisation iteration for a sea state (MODEL.md §9.2).
//!
//! σ_e starts at H_s/4 (or at a given nearby state, as a fit warm-starts it). Each iteration
//! solves the mean-flow closure for σ, sets N_R and Ā, solves the system on the grid
//! [f_min, f_max] step Δf, and integrates σ_new² = ∫|H_z,e|² S^{(f)} df (trapezoid). It stops when
//! max_e |σ_new − σ|/σ < tolerance — MODEL.md's criterion, so the converged state satisfies the
//! fixed point to the same tolerance however σ was updated.
//!
//! The update differs from MODEL.md's plain relaxation σ ← σ + λ(σ_new − σ) only in speed: each
//! component takes a secant step on the residual r = σ_new − σ once two residuals are known
//! (the map σ → σ_new is close to constant, so the secant lands in 2–3 iterations where
//! λ = 0.6 needs 12–14), falling back to the relaxation with the craft's λ whenever the secant
//! slope is not that of a contraction. The iteration first runs on a 4× coarser grid to a
//! looser tolerance (MODEL.md §9.2: the iteration may run on a coarser grid), then finishes on
//! the full grid with the slopes learnt there. Not converging within the iteration limit is an error carrying the history.
//!
//! A saturating ride-control louvre (`[rcs] max_area`) adds a third unknown of the same fixed
//! point: the rms σ_c of the commanded vent area, from which its describing function (gain N_s,
//! mean area Ā_R; `super::rcs`) follows; it is updated and tested like the seals' σ.

use super::mean_flow::{close, close_with};
use super::system::{Linearisation, Model};
use super::ModelError;
use crate::craft::Solver as Settings;

/// The describing-function grid of `settings`: f_min, f_min + Δf, … ≤ f_max [Hz].
pub fn df_grid(settings: &Settings) -> Vec<f64> {
    grid_with_step(settings, settings.df_hz)
}

fn grid_with_step(settings: &Settings, df: f64) -> Vec<f64> {
    let n = ((settings.f_max_hz - settings.f_min_hz) / df + 1e-9).floor() as usize;
    (0..=n).map(|i| settings.f_min_hz + i as f64 * df).collect()
}

/// Per-component secant/relaxation updater of a fixed-point iteration σ = F(σ): the seals'
/// σ (AP, FP) and the vent's commanded-area rms σ_c.
struct Updater {
    relaxation: f64,
    last: Option<([f64; 3], [f64; 3])>,
    slope: [Option<f64>; 3],
}

impl Updater {
    /// The next σ from σ and its residual r = F(σ) − σ.
    fn step(&mut self, sigma: [f64; 3], r: [f64; 3]) -> [f64; 3] {
        let mut next = sigma;
        for e in 0..3 {
            if let Some((s0, r0)) = self.last {
                let ds = sigma[e] - s0[e];
                if ds.abs() > 1e-12 * sigma[e].abs() {
                    self.slope[e] = Some((r[e] - r0[e]) / ds);
                }
            }
            // A contraction F' ∈ (−1, 0.8] has residual slope F' − 1 ∈ (−2, −0.2].
            let step = match self.slope[e] {
                Some(s) if (-2.0..=-0.2).contains(&s) => -r[e] / s,
                _ => self.relaxation * r[e],
            };
            next[e] = (sigma[e] + step).max(0.05 * sigma[e]).max(0.0);
        }
        self.last = Some((sigma, r));
        next
    }
}

impl Model {
    /// The describing functions of this model's parameters at a given σ (AP, FP) [m], without
    /// iterating σ: the mean-flow closure solved and N_R, Ā evaluated at z_m/σ. A fit freezes σ
    /// inside each Levenberg–Marquardt run (MODEL.md §17.4), so parameters that act through the
    /// describing functions (gaps, leakage areas, fan flow) still move the residuals.
    ///
    /// # Errors
    /// [`ModelError::MeanFlow`] if the closure has no solution.
    pub fn linearisation_at(&self, sigma: [f64; 2]) -> Result<Linearisation, ModelError> {
        close(&self.consts, self.consts.closure, sigma)
    }

    /// Converges the describing functions for the model's sea state. `start` warm-starts σ.
    ///
    /// # Errors
    /// [`ModelError::MeanFlow`] if the mean-flow closure has no solution, and
    /// [`ModelError::NotConverged`] (with the σ history) if the tolerance is not reached.
    pub fn linearise(
        &self,
        settings: &Settings,
        start: Option<&Linearisation>,
    ) -> Result<Linearisation, ModelError> {
        let k = &self.consts;
        let hs = k.sea.hs;
        if hs == 0.0 {
            // Calm water: no wave-induced relative motion; the σ → 0 limits hold.
            return close(k, k.closure, [0.0, 0.0]);
        }
        let saturates = k
            .rcs
            .as_ref()
            .is_some_and(|r| r.saturates() && r.gain != 0.0);
        let mut sigma = start.map_or([hs / 4.0, hs / 4.0, 0.0], |s| {
            [s.sigma[0], s.sigma[1], s.vent.sigma_cmd]
        });
        if !saturates {
            sigma[2] = 0.0;
        }
        let mut history = Vec::new();
        let mut iterations = 0;
        let phases = [
            (
                grid_with_step(settings, 4.0 * settings.df_hz),
                (1e3 * settings.df_tolerance).min(1e-3),
            ),
            (df_grid(settings), settings.df_tolerance),
        ];
        // The secant slopes carry over from the coarse to the fine grid (the map hardly changes).
        let mut up = Updater {
            relaxation: settings.relaxation,
            last: None,
            slope: [None; 3],
        };
        let lin_at = |s: [f64; 3]| close_with(k, k.closure, [s[0], s[1]], k.vent_state(s[2]));
        for (grid, tol) in phases {
            up.last = None;
            loop {
                if iterations >= settings.max_iterations {
                    return Err(ModelError::NotConverged {
                        iterations,
                        history,
                    });
                }
                iterations += 1;
                let lin = lin_at(sigma)?;
                // Summed over the sea's independent inputs (the headings of a short-crested sea).
                let raos = self.sea_raos(&self.freeze(&lin), &grid)?;
                let mut var = [0.0; 3];
                for rao in &raos {
                    let g = self.gap_variances(rao);
                    var[0] += g[0];
                    var[1] += g[1];
                    if saturates {
                        var[2] += self.vent_command_variance(rao);
                    }
                }
                let new = [var[0].sqrt(), var[1].sqrt(), var[2].sqrt()];
                let r = [new[0] - sigma[0], new[1] - sigma[1], new[2] - sigma[2]];
                let change = (0..3)
                    .filter(|&e| e < 2 || saturates)
                    .map(|e| r[e].abs() / sigma[e].max(1e-300))
                    .fold(0.0, f64::max);
                if change < tol {
                    // Converged on this grid: keep σ_new, the better estimate of the fixed point.
                    sigma = new;
                    history.push([sigma[0], sigma[1]]);
                    break;
                }
                sigma = up.step(sigma, r);
                history.push([sigma[0], sigma[1]]);
            }
        }
        let mut lin = lin_at(sigma)?;
        lin.iterations = iterations;
        lin.history = history;
        Ok(lin)
    }
}
