//! Calibration, figures and design studies end to end on small synthetic trials (the long statistical studies are in benches/).
//!
//! One test binary of four (cli, library, formats, studies; README "Tests"): one link of the
//! dependencies for all its modules, the helpers in `tests/common`.

#[path = "../common/mod.rs"]
mod common;

mod design;
mod figures;
mod fit;
mod fit_trust;
