//! The library against independent references: scipy's numbers, analytic results, MODEL.md's signatures, the import graph.
//!
//! One test binary of four (cli, library, formats, studies; README "Tests"): one link of the
//! dependencies for all its modules, the helpers in `tests/common`.

#[path = "../common/mod.rs"]
mod common;

mod craft;
mod layers;
mod modal;
mod model_properties;
mod model_signatures;
mod model_verification;
mod prefilter_scipy;
mod short_crested;
mod spectral_analytic;
mod spectral_scipy;
mod synth;
mod time_domain;
mod windows_scipy;
