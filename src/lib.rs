//! # cobble
//!
//! Analysis of full-scale sea trials of Surface Effect Ships (SES), after Steen (1993),
//! *Cobblestone Effect on SES*. The pipeline, one direction:
//!
//! ```text
//! ingest → trial → prefilter → spectral ─┐
//!                craft → sea → model ────┴→ fit → plot → (report)
//!                               model → synth → (trial logs)
//! ```
//!
//! - [`ingest`]: CSV, Parquet and MCAP logs and the trial manifest, validated, into a
//!   [`trial::Trial`] (SI units inside: Pa, m/s², m, rad); streaming writers.
//! - [`prefilter`]: the recording chain's analog Butterworth anti-alias filter.
//! - [`spectral`]: a Welch accumulator giving the whole cross-spectral matrix with scipy's
//!   conventions, coherence, χ² intervals, transfer-function estimates, channel statistics.
//! - [`table`]: the tidy spectra table (one row per frequency and channel pair), CSV or Parquet.
//! - [`craft`], [`sea`], [`model`]: the craft description, sea spectra and the frequency-domain
//!   SES model of MODEL.md (pure functions of craft, condition and frequency).
//! - [`synth`]: synthetic trial logs from the model and a simulated recording chain.
//! - [`plot`]: the thesis's Chapter 2 figures and model overlays (PNG, SVG).
//! - [`fit`]: calibration of craft parameters by relative transfer functions.
//! - [`comfort`]: ISO 2631-1 frequency weightings of acceleration spectra.
//! - [`app`]: the commands behind the `cobble` binary.

pub mod app;
pub mod atomic;
pub mod columns;
pub mod comfort;
pub mod craft;
pub mod design;
pub mod fit;
pub mod ingest;
pub mod modal;
pub mod model;
pub mod output;
pub mod plot;
pub mod prefilter;
pub mod report;
pub mod sea;
pub mod spectral;
pub mod synth;
pub mod table;
pub mod text;
pub mod trial;
pub mod units;

#[cfg(feature = "polars")]
pub mod frame;

pub use app::Error;

thread_local! {
    static FOREIGN: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f`, which calls into a third-party decoder that may panic on corrupt input, and turns
/// such a panic into `Err(message)`. Only for decoders of untrusted files (Parquet); a panic in
/// cobble's own code is a bug and must stay one.
pub fn catch_foreign<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    FOREIGN.with(|c| c.set(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    FOREIGN.with(|c| c.set(false));
    r.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic without a message".into())
    })
}

/// Whether the current thread is inside [`catch_foreign`] (the binary's panic hook then stays
/// quiet: the panic becomes an ordinary bad-input error).
pub fn foreign_panic_expected() -> bool {
    FOREIGN.with(|c| c.get())
}
