//! The frequency-domain SES model of MODEL.md: heave, pitch, uniform pressure, N acoustic
//! modes, seal leakage by describing functions, a linearised fan, wave pumping, a ride-control
//! vent and the flexible-bag aft seal.
//!
//! [`Model`] (a [`crate::craft::Craft`] at a [`Condition`]) → [`Model::linearise`] (the
//! describing-function iteration, giving a [`Linearisation`]) → [`Model::rao`] (the state on a
//! frequency grid) → [`Model::transfer`] for any [`Output`], response spectra in
//! [`spectra`], resonances in [`modes`]. Pure functions of craft, condition and frequency: no
//! I/O here. Fed by `craft` and `sea`; read by `synth`, `fit`, `plot`, `report`.

pub mod channels;
pub mod consts;
pub mod excitation;
pub mod hydro;
mod iterate;
pub mod leakage;
pub mod lu;
pub mod mean_flow;
pub mod modes;
pub mod nonlinear;
pub mod quadrature;
pub mod rcs;
pub mod response;
mod solve;
pub mod spectra;
pub mod structured;
pub mod system;
pub mod trial_condition;

pub use consts::{Condition, Consts, AP, FP};
pub use iterate::df_grid;
pub use response::{Output, Rao};
pub use solve::Workspace;
pub use system::{Frozen, Input, Linearisation, Model, Wave};

use crate::craft::Craft;

/// Errors of the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The mean-flow closure has no physical solution.
    #[error("mean-flow closure '{closure}': {detail}")]
    MeanFlow {
        /// The closure.
        closure: String,
        /// Why it has none.
        detail: String,
    },
    /// The describing-function iteration did not converge.
    #[error("describing functions did not converge in {iterations} iterations; sigma (aft, bow) [m] over the last ones: {}", fmt_history(history))]
    NotConverged {
        /// Iterations run.
        iterations: usize,
        /// σ (AP, FP) after each iteration.
        history: Vec<[f64; 2]>,
    },
    /// A singular system at some frequency.
    #[error("singular system at {f_hz} Hz (pivot {column})")]
    Singular {
        /// Frequency [Hz].
        f_hz: f64,
        /// The column whose pivot vanished.
        column: usize,
    },
    /// A feature the chosen model does not cover.
    #[error("{0}")]
    Unsupported(String),
    /// The time-domain integration blew up or left the model's range.
    #[error("time-domain integration stopped at t = {t_s:.4} s: {detail}")]
    Unstable {
        /// Simulation time [s].
        t_s: f64,
        /// What happened and the state then.
        detail: String,
    },
    /// A channel the model cannot produce.
    #[error("channel '{channel}': {detail}")]
    Channel {
        /// Channel name.
        channel: String,
        /// Why the model cannot produce it.
        detail: String,
    },
}

fn fmt_history(h: &[[f64; 2]]) -> String {
    h.iter()
        .rev()
        .take(6)
        .rev()
        .map(|s| format!("({:.6}, {:.6})", s[0], s[1]))
        .collect::<Vec<_>>()
        .join(" ")
}

impl Model {
    /// The model of `craft` at `cond`.
    pub fn new(craft: &Craft, cond: &Condition) -> Model {
        Model {
            consts: Consts::new(craft, cond),
            hulls: hydro::Hulls::new(craft),
            hydro_frozen_hz: None,
        }
    }
}
