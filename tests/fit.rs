//! Calibration (issue 6) on synthetic trials with known truth: the rtf fit recovers what
//! MODEL.md §17.2 marks as identifiable on both crafts from starts ±50 % off, inside its 95 %
//! intervals; confounded pairs come back flagged; the psd fit recovers H_s; a joint fit shares
//! the craft and gives each trial its sea; the intervals hold the truth in ≥ 17 of 20 seeds; on a
//! noise-dominated trial the intervals grow and the estimates stay within them.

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
const BAG_TRUTH: [(&str, f64); 4] = [
    ("bag.dvc_dpc", 6.4e-4),
    ("bag.dvb_dpc", -1.9e-4),
    ("seals.stern.mean_gap", 0.036),
    ("mass.pitch_inertia", 9.6e6),
];

fn craft(name: &str) -> Craft {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    Craft::load(&root.join(format!("trials/crafts/{name}.toml"))).unwrap()
}

fn with(base: &Craft, sets: &[(&str, f64)]) -> Craft {
    let mut c = base.clone();
    for (k, v) in sets {
        c = set_number(&c, k, *v).unwrap();
    }
    c
}

/// A 120 s synthetic trial of `truth` (seal flutter, sensor noise and the 12-bit ADC of its
/// `[synth]` table included).
fn synth(dir: &Path, truth: &Craft, seed: u64, duration_s: f64) -> PathBuf {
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

struct Setup<'a> {
    objective: Objective,
    free: &'a [&'a str],
    bounds: Vec<(String, f64, f64)>,
    starts: usize,
}

/// Fits `logs` with `start` as the craft file (its free values are the first start).
fn fit(dir: &Path, logs: &[PathBuf], start: &Craft, s: &Setup) -> FitResult {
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
    })
    .unwrap();
    assert!(done.files().iter().all(|f| f.is_file()));
    done.result
}

fn est<'a>(r: &'a FitResult, path: &str) -> &'a Estimate {
    r.parameters.iter().find(|e| e.path == path).unwrap()
}

fn bounds(sets: &[(&str, f64)]) -> Vec<(String, f64, f64)> {
    sets.iter()
        .map(|&(k, v)| {
            let (a, b) = (v / 3.0, v * 3.0);
            (k.to_string(), a.min(b), a.max(b))
        })
        .collect()
}

/// Truth recovered within 10 % and inside the 95 % interval, with no flag.
fn assert_recovered(r: &FitResult, truth: &[(&str, f64)]) {
    for &(k, want) in truth {
        let e = est(r, k);
        assert!(
            (e.value / want - 1.0).abs() < 0.10,
            "{k}: {} vs {want}",
            e.value
        );
        assert!(
            e.ci95.0 <= want && want <= e.ci95.1,
            "{k}: {want} outside {:?}",
            e.ci95
        );
        assert!(
            !e.not_identifiable && !e.at_bound && e.correlated_with.is_empty(),
            "{k} flagged: {e:?}"
        );
    }
}

#[test]
fn rtf_recovers_the_identifiable_parameters_of_both_crafts_from_50_percent_off() {
    let dir = tempfile::tempdir().unwrap();
    let truth = BAG_TRUTH;
    let bag = with(&craft("ses35_bag"), &[("sea.hs", 0.3), ("sea.tp", 2.4)]);
    let log = synth(dir.path(), &with(&bag, &truth), 3, 120.0);
    let off: Vec<(&str, f64)> = truth
        .iter()
        .zip([1.5, 0.5, 1.5, 0.5])
        .map(|(&(k, v), m)| (k, v * m))
        .collect();
    let setup = Setup {
        objective: Objective::Rtf,
        free: &truth.map(|t| t.0),
        bounds: bounds(&truth),
        starts: 2,
    };
    let r = fit(dir.path(), &[log], &with(&bag, &off), &setup);
    assert_recovered(&r, &truth);
    assert!(r.chi2_per_dof < 2.0, "χ²/dof {}", r.chi2_per_dof);
    assert!(r.starts_at_best >= 1 && r.starts == 2);

    // panel: pitch inertia, the stern leakage (panel submergence), the fan slope
    let truth = [
        ("mass.pitch_inertia", 9.5e6),
        ("seals.stern.mean_gap", -0.08),
        ("fans.0.dq_dp", -0.012),
    ];
    let panel = with(&craft("ses35_panel"), &[("sea.hs", 0.3), ("sea.tp", 2.4)]);
    let log = synth(dir.path(), &with(&panel, &truth), 5, 120.0);
    let off: Vec<(&str, f64)> = truth
        .iter()
        .zip([0.5, 1.5, 1.5])
        .map(|(&(k, v), m)| (k, v * m))
        .collect();
    let setup = Setup {
        objective: Objective::Rtf,
        free: &truth.map(|t| t.0),
        bounds: bounds(&truth),
        starts: 2,
    };
    let r = fit(dir.path(), &[log], &with(&panel, &off), &setup);
    assert_recovered(&r, &truth);
}

#[test]
fn confounded_parameters_are_flagged_not_reported_with_confidence() {
    let dir = tempfile::tempdir().unwrap();
    let panel = with(&craft("ses35_panel"), &[("sea.hs", 0.3), ("sea.tp", 2.4)]);
    let log = synth(dir.path(), &panel, 7, 120.0);
    // relative transfer functions see the stern gap only through z_m/σ, and σ through H_s
    let setup = Setup {
        objective: Objective::Rtf,
        free: &["sea.hs", "seals.stern.mean_gap", "mass.pitch_inertia"],
        bounds: bounds(&[("sea.hs", 0.3), ("seals.stern.mean_gap", -0.1)]),
        starts: 1,
    };
    let start = with(&panel, &[("sea.hs", 0.2), ("seals.stern.mean_gap", -0.13)]);
    let r = fit(dir.path(), std::slice::from_ref(&log), &start, &setup);
    for (k, truth) in [("sea.hs", 0.3), ("seals.stern.mean_gap", -0.1)] {
        let e = est(&r, k);
        let confident_and_wrong = !(e.ci95.0 <= truth && truth <= e.ci95.1)
            && e.correlated_with.is_empty()
            && !e.not_identifiable;
        assert!(!confident_and_wrong, "{k}: {e:?}");
        assert!(
            !e.correlated_with.is_empty() || e.not_identifiable,
            "{k} not flagged: {e:?}"
        );
    }
    assert!(!est(&r, "mass.pitch_inertia").not_identifiable);

    // only the products K2·Ā are identifiable: the fan flow Q0 against the bow discharge
    // coefficient c_n (the bow gap balances the flow whatever c_n is)
    let setup = Setup {
        objective: Objective::Rtf,
        free: &["fans.0.q0", "seals.bow.discharge_coefficient"],
        bounds: bounds(&[
            ("fans.0.q0", 150.0),
            ("seals.bow.discharge_coefficient", 0.61),
        ]),
        starts: 1,
    };
    let start = with(
        &panel,
        &[
            ("fans.0.q0", 110.0),
            ("seals.bow.discharge_coefficient", 0.8),
        ],
    );
    let r = fit(dir.path(), &[log], &start, &setup);
    for (k, truth) in [
        ("fans.0.q0", 150.0),
        ("seals.bow.discharge_coefficient", 0.61),
    ] {
        let e = est(&r, k);
        let inside = e.ci95.0 <= truth && truth <= e.ci95.1;
        assert!(
            inside || !e.correlated_with.is_empty() || e.not_identifiable,
            "{k}: confident and wrong: {e:?}"
        );
    }
}

#[test]
fn psd_fit_recovers_the_sea_state_and_a_joint_fit_shares_the_craft() {
    let dir = tempfile::tempdir().unwrap();
    let bag = with(&craft("ses35_bag"), &[("sea.tp", 2.4)]);
    let truth = with(&bag, &[("sea.hs", 0.3)]);
    let log = synth(dir.path(), &truth, 11, 120.0);
    let setup = Setup {
        objective: Objective::Psd,
        free: &["sea.hs"],
        bounds: vec![("sea.hs".into(), 0.05, 1.0)],
        starts: 2,
    };
    // the first start is the log's own estimate (0.3 m); the best of the starts is reported
    let r = fit(dir.path(), std::slice::from_ref(&log), &bag, &setup);
    assert!(r.starts_at_best >= 1);
    let hs = est(&r, "sea.hs");
    assert!((hs.value / 0.3 - 1.0).abs() < 0.10, "Hs {}", hs.value);
    assert!(hs.ci95.0 <= 0.3 && 0.3 <= hs.ci95.1, "{hs:?}");

    // joint: two trials of one craft in different seas; the bag compliance is shared
    let truth_c = with(&bag, &[("bag.dvc_dpc", 6.2e-4)]);
    let logs = [
        synth(dir.path(), &with(&truth_c, &[("sea.hs", 0.2)]), 12, 120.0),
        synth(dir.path(), &with(&truth_c, &[("sea.hs", 0.4)]), 13, 120.0),
    ];
    let setup = Setup {
        objective: Objective::Psd,
        free: &["bag.dvc_dpc", "sea.hs"],
        bounds: vec![
            ("bag.dvc_dpc".into(), 3e-4, 1.5e-3),
            ("sea.hs".into(), 0.05, 1.0),
        ],
        starts: 1,
    };
    let start = with(&bag, &[("bag.dvc_dpc", 9.0e-4)]);
    let r = fit(dir.path(), &logs, &start, &setup);
    assert_eq!(r.parameters.len(), 3, "one shared, one sea per trial");
    let c = est(&r, "bag.dvc_dpc");
    assert!((c.value / 6.2e-4 - 1.0).abs() < 0.10, "{c:?}");
    for (name, want) in [("sea.hs@t12", 0.2), ("sea.hs@t13", 0.4)] {
        let e = est(&r, name);
        assert!((e.value / want - 1.0).abs() < 0.10, "{name}: {e:?}");
    }
    // fitted.toml carries the shared value (the seas stay per trial, in fit.json)
    let fitted = Craft::load(&dir.path().join("fit/fitted.toml")).unwrap();
    let v = cobble::craft::get_number(&fitted, "bag.dvc_dpc").unwrap();
    assert_eq!(v, c.value);
}

#[test]
fn intervals_hold_the_truth_in_at_least_17_of_20_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let truth = BAG_TRUTH;
    let bag = with(&craft("ses35_bag"), &[("sea.hs", 0.3), ("sea.tp", 2.4)]);
    let truth_craft = with(&bag, &truth);
    let setup = Setup {
        objective: Objective::Rtf,
        free: &truth.map(|t| t.0),
        bounds: bounds(&truth),
        starts: 1,
    };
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

#[test]
fn a_noise_dominated_trial_gets_wider_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let truth = BAG_TRUTH;
    let bag = with(&craft("ses35_bag"), &[("sea.hs", 0.3), ("sea.tp", 2.4)]);
    let clean = with(&bag, &truth);
    // sensor noise about as large as the signals (std 1.6–2.7 kPa, 2–3 m/s²): coherence low
    // over most of the band
    let noisy = with(
        &clean,
        &[
            ("synth.noise_pressure_pa", 2500.0),
            ("synth.noise_acceleration", 3.0),
        ],
    );
    let setup = Setup {
        objective: Objective::Rtf,
        free: &truth.map(|t| t.0),
        bounds: bounds(&truth),
        starts: 1,
    };
    let a = fit(
        dir.path(),
        &[synth(dir.path(), &clean, 21, 120.0)],
        &clean,
        &setup,
    );
    let b = fit(
        dir.path(),
        &[synth(dir.path(), &noisy, 21, 120.0)],
        &noisy,
        &setup,
    );
    assert!(
        b.n_residuals < a.n_residuals,
        "incoherent bins are left out"
    );
    for &(k, want) in &truth {
        let (ea, eb) = (est(&a, k), est(&b, k));
        eprintln!(
            "{k}: clean ±{:.3e}, noisy {:.4e} ±{:.3e}{}",
            ea.std_error,
            eb.value,
            eb.std_error,
            if eb.not_identifiable {
                " (not identifiable)"
            } else {
                ""
            }
        );
        assert!(
            eb.std_error > 3.0 * ea.std_error,
            "{k}: interval did not grow"
        );
        // no false precision: within 3 standard errors (one seed; 95 % intervals miss 1 in 20)
        let z = (eb.value - want) / eb.std_error;
        assert!(
            z.abs() < 3.0 || eb.not_identifiable || !eb.correlated_with.is_empty(),
            "{k}: false precision, z = {z:.1}: {eb:?}"
        );
    }
}
