//! The statistical-linearisation iteration for a sea state (MODEL.md §9.2).
//!
//! σ_e starts at H_s/4 (or at a given nearby state, as a fit warm-starts it); each iteration
//! solves the mean-flow closure for σ, sets N_R and Ā, solves the system on the grid
//! [f_min, f_max] step Δf, integrates σ_new² = ∫|H_z,e|² S^{(f)} df, and relaxes
//! σ ← σ + λ(σ_new − σ) until max_e |σ_new − σ|/σ < tolerance. Not converging within the
//! iteration limit is an error carrying the history, never a silent result.

use super::mean_flow::close;
use super::system::{Linearisation, Model};
use super::ModelError;
use crate::craft::Solver as Settings;

/// The describing-function grid of `settings`: f_min, f_min + Δf, … ≤ f_max [Hz].
pub fn df_grid(settings: &Settings) -> Vec<f64> {
    let n = ((settings.f_max_hz - settings.f_min_hz) / settings.df_hz + 1e-9).floor() as usize;
    (0..=n)
        .map(|i| settings.f_min_hz + i as f64 * settings.df_hz)
        .collect()
}

impl Model {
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
        let k = &self.k;
        let hs = k.sea.hs;
        if hs == 0.0 {
            // Calm water: no wave-induced relative motion; the σ → 0 limits hold.
            return close(k, k.closure, [0.0, 0.0]);
        }
        let grid = df_grid(settings);
        let mut sigma = start.map_or([hs / 4.0; 2], |s| s.sigma);
        let mut history = Vec::new();
        for it in 1..=settings.max_iterations {
            let lin = close(k, k.closure, sigma)?;
            let rao = self.rao(&lin, &grid)?;
            let var = self.gap_variances(&rao);
            let new = [var[0].sqrt(), var[1].sqrt()];
            let change = (0..2)
                .map(|e| (new[e] - sigma[e]).abs() / sigma[e].max(1e-300))
                .fold(0.0, f64::max);
            for e in 0..2 {
                sigma[e] += settings.relaxation * (new[e] - sigma[e]);
            }
            history.push(sigma);
            if change < settings.df_tolerance {
                let mut lin = close(k, k.closure, sigma)?;
                lin.iterations = it;
                lin.history = history;
                return Ok(lin);
            }
        }
        Err(ModelError::NotConverged {
            iterations: settings.max_iterations,
            history,
        })
    }
}
