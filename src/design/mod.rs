//! Design studies on a (calibrated) craft: how the model's state, roots and response move when a
//! craft parameter changes (`cobble sweep`, [`sweep`]), and the ride-control gain that minimises
//! a comfort objective under a stability constraint (`cobble rcs optimise`, [`optimise`]).
//!
//! Each grid point is the whole frequency-domain model: the describing functions converged for
//! the sea (warm-started from the neighbouring point), the roots of `cobble modes`, and the
//! response statistics of every sensor of the craft's `[sensors]` table integrated over the
//! craft's `[solver]` grid ([`evaluate`]). Pure functions of craft and condition; no I/O.
//! Fed by `craft`, `model`, `comfort`; read by `plot` and the `sweep`/`rcs` commands.

pub mod evaluate;
pub mod limit_cycles;
pub mod optimise;
pub mod sweep;

pub use evaluate::{evaluate, Evaluation, SensorStats};
pub use sweep::{Axis, SweepPoint};
