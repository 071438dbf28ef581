//! The coverage studies of the fit's intervals (issue 13; moved out of the test suite by issue
//! 40, which keeps their mechanics on two seeds in tests/studies/fit.rs): minutes of fits each,
//! statistical properties that need many trials. Prints what it measured and exits non-zero
//! when a property fails.
//!
//!     cargo bench --bench coverage            # both studies (about 6 min on 2 cores)
//!     cargo bench --bench coverage -- seeds   # 20 seeds of one synthetic bag trial
//!     cargo bench --bench coverage -- bundled # report --fit over the bundled calibration set
//!
//! `seeds`: 20 seeded 120 s trials of the bag craft at known truth, the four default
//! parameters fitted (rtf, the sea estimated): the statistical 95 % interval holds the truth in
//! at least 17 of 20 per parameter, the misfit-aware one as often and at most 3 × as wide, and
//! the block jackknife's variance (without its t) is about the sandwich's (0.5–1.8 each, mean
//! below 1.45). `bundled`: `cobble report trials/trials.toml --fit`, every `cal_*` trial of
//! both crafts (nuisance parameters held wrong, each trial its own sea): every verdict ok and
//! the misfit-aware intervals hold the truth in at least 90 % of the 60.

#[path = "../tests/common/mod.rs"]
mod common;

use common::calibration::{bag_in_test_sea, bag_truth_setup, est, fit, synth, with, BAG_TRUTH};

fn main() {
    let which: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let wants = |s: &str| which.is_empty() || which.iter().any(|w| w == s);
    if wants("seeds") {
        let t = std::time::Instant::now();
        seeds();
        eprintln!("seeds: {:.0} s", t.elapsed().as_secs_f64());
    }
    if wants("bundled") {
        let t = std::time::Instant::now();
        bundled();
        eprintln!("bundled: {:.0} s", t.elapsed().as_secs_f64());
    }
}

/// The manifest truth of a bundled trial.
fn truth(trial: &str, key: &str) -> f64 {
    common::bundled_truth(trial, key).unwrap_or_else(|| panic!("{trial}: no truth {key}"))
}

fn seeds() {
    let dir = tempfile::tempdir().unwrap();
    let truth = BAG_TRUTH;
    let bag = bag_in_test_sea();
    let truth_craft = with(&bag, &truth);
    let setup = bag_truth_setup(1);
    let mut inside = [0usize; 4];
    let mut honest_inside = [0usize; 4];
    let mut widest = [0.0f64; 4];
    let mut z2 = [0.0f64; 4];
    let mut z1 = [0.0f64; 4];
    // Σ of the block jackknife's variance (without its t) and of the sandwich's
    let (mut jack_var, mut sandwich_var) = ([0.0f64; 4], [0.0f64; 4]);
    for seed in 0..20 {
        let log = synth(dir.path(), &truth_craft, 1000 + seed, 120.0);
        let r = fit(dir.path(), &[log], &truth_craft, &setup);
        assert_eq!(r.jackknife_dof, 10, "a 120 s trial has 11 blocks");
        let t = cobble::fit::jackknife::t975(r.jackknife_dof) / 1.96;
        for (i, &(k, want)) in truth.iter().enumerate() {
            let e = est(&r, k);
            let c = e.honest_candidates.expect("the misfit-aware candidates");
            jack_var[i] += (c.block_jackknife.expect("a block jackknife") / t).powi(2);
            sandwich_var[i] += c.sandwich.powi(2);
            if e.ci95.0 <= want && want <= e.ci95.1 {
                inside[i] += 1;
            }
            if e.honest_ci95.0 <= want && want <= e.honest_ci95.1 {
                honest_inside[i] += 1;
            }
            widest[i] = widest[i].max(e.honest_std_error / e.std_error);
            z2[i] += ((e.value - want) / e.std_error).powi(2);
            z1[i] += (e.value - want) / e.std_error;
        }
    }
    for (i, &(k, _)) in truth.iter().enumerate() {
        eprintln!(
            "{k}: truth inside the 95 % interval {}/20 (misfit-aware {}/20, at most {:.2} × as wide), mean z {:.2}, mean z² {:.2}, block jackknife / sandwich variance {:.2}",
            inside[i],
            honest_inside[i],
            widest[i],
            z1[i] / 20.0,
            z2[i] / 20.0,
            jack_var[i] / sandwich_var[i]
        );
    }
    for (i, &(k, _)) in truth.iter().enumerate() {
        assert!(inside[i] >= 17, "{k}: {}/20", inside[i]);
        // the misfit-aware interval: never narrower, as good, and on these well-specified
        // trials no more than 3 × the statistical one (issue 13)
        assert!(honest_inside[i] >= inside[i], "{k}");
        assert!(widest[i] <= 3.0, "{k}: {:.2} × as wide", widest[i]);
        // where the model is the data's, the block jackknife estimates about the variance the
        // sandwich does (measured 0.9–1.5; the stern gap's sandwich is itself low, mean z² 1.5)
        let v = jack_var[i] / sandwich_var[i];
        assert!(
            (0.5..1.8).contains(&v),
            "{k}: block jackknife / sandwich {v:.2}"
        );
    }
    // blocks that each ran their own Welch lost the segments straddling their boundaries and
    // put these ratios 1.3–1.9 × higher (the compliance's at 2.1 in the misfit study's seeds)
    let mean = (0..4).map(|i| jack_var[i] / sandwich_var[i]).sum::<f64>() / 4.0;
    assert!(
        mean < 1.45,
        "block jackknife / sandwich variance, mean {mean:.2}"
    );
}

fn bundled() {
    // every cal_* trial of both crafts, default free parameters, as `report --fit` runs them:
    // the trials hold nuisance parameters the fit does not free (the bow seal's constant area
    // varies from 0 to 0.3 m² against the craft file's 0) and carry their own sea
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    common::cobble()
        .args([
            "report",
            &common::repo("trials/trials.toml").display().to_string(),
            "--fit",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let (mut n, mut statistical, mut honest) = (0, 0, 0);
    for t in report["trials"].as_array().unwrap() {
        let name = t["name"].as_str().unwrap();
        if !name.starts_with("cal_") {
            continue;
        }
        assert_eq!(t["fit"]["verdict"]["ok"], true, "{name}");
        for p in t["fit"]["parameters"].as_array().unwrap() {
            let key = p["path"].as_str().unwrap();
            if key == "bag.dvb_dpc" {
                continue; // held at the craft file's value in the manifest: no truth entry
            }
            let want = truth(name, key);
            let inside = |ci: &serde_json::Value| {
                ci[0].as_f64().unwrap() <= want && want <= ci[1].as_f64().unwrap()
            };
            n += 1;
            statistical += usize::from(inside(&p["ci95"]));
            honest += usize::from(inside(&p["honest_ci95"]));
        }
    }
    eprintln!("truth inside: statistical {statistical}/{n}, misfit-aware {honest}/{n}");
    assert_eq!(n, 60);
    assert!(honest as f64 >= 0.9 * n as f64, "{honest}/{n}");
    assert!(honest >= statistical);
}
