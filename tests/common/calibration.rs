//! Calibration on synthetic trials with known truth, shared by the fit tests
//! (tests/studies/fit.rs) and the coverage study (benches/coverage.rs): a synthetic trial of a
//! craft, a fit of it through the library, the truths they use.

use cobble::app::fit::{run, FitOptions, Objective, SeaMode};
use cobble::craft::{set_number, Craft};
use cobble::fit::{Estimate, FitResult};
use cobble::ingest::TrialRef;
use cobble::model::channels::{craft_channels, map_channels};
use cobble::model::Condition;
use cobble::synth::{synthesise, SynthSpec};
use std::path::{Path, PathBuf};

/// The bag craft's truth in the synthetic tests: compliance, β∞ (through ∂V_b/∂p_c), the stern
/// leakage (its gap) and pitch inertia, all away from the craft file's values.
pub const BAG_TRUTH: [(&str, f64); 4] = [
    ("bag.dvc_dpc", 6.4e-4),
    ("bag.dvb_dpc", -1.9e-4),
    ("seals.stern.mean_gap", 0.036),
    ("mass.pitch_inertia", 9.6e6),
];

/// The keys of [`BAG_TRUTH`], the parameters its fits free.
pub const BAG_FREE: [&str; 4] = [
    BAG_TRUTH[0].0,
    BAG_TRUTH[1].0,
    BAG_TRUTH[2].0,
    BAG_TRUTH[3].0,
];

/// The bag reference craft in the synthetic tests' sea (H_s 0.3 m, T_p 2.4 s), the craft file's
/// values otherwise.
pub fn bag_in_test_sea() -> Craft {
    with(
        &super::craft("ses35_bag"),
        &[("sea.hs", 0.3), ("sea.tp", 2.4)],
    )
}

/// An rtf fit of the four [`BAG_TRUTH`] parameters, each bounded a third to three times its
/// truth, from `starts` starts.
pub fn bag_truth_setup(starts: usize) -> Setup<'static> {
    Setup {
        objective: Objective::Rtf,
        free: &BAG_FREE,
        bounds: bounds(&BAG_TRUTH),
        starts,
    }
}

/// `base` with each key of `sets` set to its value.
pub fn with(base: &Craft, sets: &[(&str, f64)]) -> Craft {
    let mut c = base.clone();
    for (k, v) in sets {
        c = set_number(&c, k, *v).unwrap();
    }
    c
}

/// A 120 s synthetic trial of `truth` (seal flutter, sensor noise and the 12-bit ADC of its
/// `[synth]` table included).
pub fn synth(dir: &Path, truth: &Craft, seed: u64, duration_s: f64) -> PathBuf {
    let log = dir.join(format!("t{seed}.parquet"));
    let spec = SynthSpec {
        engine: Default::default(),
        max_dt_s: None,
        craft: truth.clone(),
        condition: Condition::of_craft(truth),
        channels: map_channels(truth, &craft_channels(truth)).unwrap(),
        duration_s,
        seed,
        extra: vec![],
        name: Some(format!("t{seed}")),
    };
    synthesise(&spec, &log).unwrap();
    log
}

/// What a fit frees, within which bounds, from how many starts, by which objective.
pub struct Setup<'a> {
    pub objective: Objective,
    pub free: &'a [&'a str],
    pub bounds: Vec<(String, f64, f64)>,
    pub starts: usize,
}

/// Fits `logs` with `start` as the craft file (its free values are the first start).
pub fn fit(dir: &Path, logs: &[PathBuf], start: &Craft, s: &Setup) -> FitResult {
    let craft_file = dir.join("start.toml");
    std::fs::write(&craft_file, start.to_toml()).unwrap();
    let out = dir.join("fit");
    let done = run(&FitOptions {
        trials: logs.iter().map(|l| TrialRef::File(l.clone())).collect(),
        craft: craft_file,
        free: s.free.iter().map(|f| f.to_string()).collect(),
        bounds: s.bounds.clone(),
        objective: s.objective,
        band: (0.5, 12.0),
        pairs: None,
        starts: s.starts,
        conditions: Default::default(),
        sea: SeaMode::Estimate,
        validate: Vec::new(),
        out,
        read: Default::default(),
        estimator: Default::default(),
    })
    .unwrap();
    assert!(done.files().iter().all(|f| f.is_file()));
    done.result
}

/// The estimate of parameter `path`.
pub fn est<'a>(r: &'a FitResult, path: &str) -> &'a Estimate {
    r.parameters.iter().find(|e| e.path == path).unwrap()
}

/// Bounds a third and three times each value.
pub fn bounds(sets: &[(&str, f64)]) -> Vec<(String, f64, f64)> {
    sets.iter()
        .map(|&(k, v)| {
            let (a, b) = (v / 3.0, v * 3.0);
            (k.to_string(), a.min(b), a.max(b))
        })
        .collect()
}
