//! # cobble
//!
//! Analysis of full-scale sea trials of Surface Effect Ships (SES), after Steen (1993),
//! *Cobblestone Effect on SES*. The pipeline, one direction:
//!
//! ```text
//! ingest → trial → prefilter → spectral → table
//! ```
//!
//! - [`ingest`]: CSV, Parquet and MCAP logs and the trial manifest, validated, into a
//!   [`trial::Trial`] (SI units inside: Pa, m/s², m, rad).
//! - [`prefilter`]: the recording chain's analog Butterworth anti-alias filter.
//! - [`spectral`]: a Welch accumulator giving the whole cross-spectral matrix with scipy's
//!   conventions, coherence, χ² intervals, transfer-function estimates, channel statistics.
//! - [`table`]: the tidy spectra table (one row per frequency and channel pair), CSV or Parquet.
//! - [`app`]: the commands behind the `cobble` binary.

pub mod app;
pub mod atomic;
pub mod comfort;
pub mod craft;
pub mod fit;
pub mod ingest;
pub mod model;
pub mod plot;
pub mod prefilter;
pub mod sea;
pub mod spectral;
pub mod synth;
pub mod table;
pub mod trial;
pub mod units;

#[cfg(feature = "polars")]
pub mod frame;

pub use app::Error;
