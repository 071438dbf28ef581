//! Calibration (issue 6) on synthetic trials with known truth: the rtf fit recovers what
//! MODEL.md §17.2 marks as identifiable on both crafts from starts ±50 % off, inside its 95 %
//! intervals; confounded pairs come back flagged; the psd fit recovers H_s; a joint fit shares
//! the craft and gives each trial its sea; the misfit-aware intervals widen the statistical ones
//! at most 3 × (their coverage over 20 seeds: benches/coverage.rs); on a noise-dominated trial the intervals grow and the estimates stay within them.

use crate::common;

use crate::common::calibration::{
    bag_in_test_sea, bag_truth_setup, bounds, est, fit, synth, with, Setup, BAG_TRUTH,
};
use cobble::app::fit::{FitOptions, Objective, SeaMode};
use cobble::craft::Craft;
use cobble::fit::FitResult;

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
    let bag = bag_in_test_sea();
    let log = synth(dir.path(), &with(&bag, &truth), 3, 120.0);
    let off: Vec<(&str, f64)> = truth
        .iter()
        .zip([1.5, 0.5, 1.5, 0.5])
        .map(|(&(k, v), m)| (k, v * m))
        .collect();
    let setup = bag_truth_setup(2);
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
    let panel = with(
        &common::craft("ses35_panel"),
        &[("sea.hs", 0.3), ("sea.tp", 2.4)],
    );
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
    let panel = with(
        &common::craft("ses35_panel"),
        &[("sea.hs", 0.3), ("sea.tp", 2.4)],
    );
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
    let bag = with(&common::craft("ses35_bag"), &[("sea.tp", 2.4)]);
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

/// The intervals on two seeds of the coverage study (benches/coverage.rs runs 20 and asserts
/// ≥ 17/20 inside and the block jackknife's variance near the sandwich's): each 120 s trial gets
/// the 11 blocks of its jackknife, every misfit-aware interval is at least the statistical one
/// and at most 3 × as wide, and both hold the truth on these seeds.
#[test]
fn misfit_aware_intervals_are_the_statistical_ones_widened_at_most_3_times() {
    let dir = tempfile::tempdir().unwrap();
    let truth = BAG_TRUTH;
    let bag = bag_in_test_sea();
    let truth_craft = with(&bag, &truth);
    let setup = bag_truth_setup(1);
    for seed in [1000, 1001] {
        let log = synth(dir.path(), &truth_craft, seed, 120.0);
        let r = fit(dir.path(), &[log], &truth_craft, &setup);
        assert_eq!(r.jackknife_dof, 10, "a 120 s trial has 11 blocks");
        for &(k, want) in &truth {
            let e = est(&r, k);
            let c = e.honest_candidates.expect("the misfit-aware candidates");
            assert!(c.block_jackknife.is_some(), "{k}: a block jackknife");
            let ratio = e.honest_std_error / e.std_error;
            assert!(
                (1.0..=3.0).contains(&ratio),
                "{seed} {k}: {ratio:.2} × as wide"
            );
            assert!(e.ci95.0 <= want && want <= e.ci95.1, "{seed} {k}: {e:?}");
            assert!(
                e.honest_ci95.0 <= e.ci95.0 && e.ci95.1 <= e.honest_ci95.1,
                "{seed} {k}: the misfit-aware interval holds the statistical one"
            );
        }
    }
}

#[test]
fn a_noise_dominated_trial_gets_wider_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let truth = BAG_TRUTH;
    let bag = bag_in_test_sea();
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
    let setup = bag_truth_setup(1);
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

/// A free `sea.spreading_s` is not a free sea: the sub-fit still estimates H_s and T_p beside
/// it (at the spreading the fit is at); a free `sea.hs` or `sea.tp` is the sea fitted.
#[test]
fn a_free_spreading_is_not_a_free_sea() {
    let options = |free: &[&str]| FitOptions {
        trials: vec![],
        craft: Default::default(),
        free: free.iter().map(|f| f.to_string()).collect(),
        bounds: vec![],
        objective: Objective::Rtf,
        band: (0.5, 12.0),
        pairs: None,
        starts: 1,
        conditions: Default::default(),
        sea: SeaMode::Estimate,
        validate: vec![],
        out: Default::default(),
        read: Default::default(),
        estimator: Default::default(),
    };
    assert!(!options(&["seals.stern.mean_gap", "sea.spreading_s"]).frees_sea());
    assert!(options(&["sea.hs"]).frees_sea());
    assert!(options(&["bag.dvc_dpc", "sea.tp"]).frees_sea());
}

/// Issue 35, item 1: a log as a DAQ writes it — its pressure channel under the DAQ's name and a
/// motion unit's heave and a GPS speed beside the cushion's channels — calibrates: the manifest's
/// `rename` maps the DAQ name, the channels the model has no output for are left out with a
/// note (terminal and fit.json), and the secret parameter is recovered as from the clean log.
/// With no channel the model describes, the refusal names the trial, the file and the channels.
#[test]
fn a_daq_log_with_channels_the_model_lacks_calibrates() {
    use cobble::units::{Quantity, Unit};
    let dir = tempfile::tempdir().unwrap();
    let clean = common::repo("trials/logs/cal_bag_03.parquet");
    let mut trial = cobble::ingest::read_trial(&clean, &Default::default()).unwrap();
    let n = trial.n_samples();
    let aft = trial
        .channels
        .iter()
        .position(|c| c.name == "p_aft")
        .unwrap();
    trial.channels[aft].name = "Dev1/ai0".into();
    let mut heave = trial.channels[aft].clone();
    heave.name = "heave".into();
    heave.quantity = Quantity::Length;
    heave.source_unit = Unit::M;
    heave.x_m = None;
    heave.samples = (0..n).map(|i| 0.05 * (i as f64 * 0.01).sin()).collect();
    let mut gps = heave.clone();
    gps.name = "gps_speed".into();
    gps.quantity = Quantity::Dimensionless;
    gps.source_unit = Unit::One;
    gps.samples = vec![36.0; n];
    trial.channels.push(heave);
    trial.channels.push(gps);
    let log = dir.path().join("daq.csv");
    cobble::ingest::write_trial(&trial, &log, &cobble::ingest::si_units).unwrap();
    let manifest = dir.path().join("m.toml");
    std::fs::write(
        &manifest,
        "[defaults]\nrename = { \"Dev1/ai0\" = \"p_aft\" }\n\n[[trial]]\nname = \"daq\"\npath = \"daq.csv\"\nseal_type = \"bag\"\nspeed_kn = 36\nhs_m = 0.30\n",
    )
    .unwrap();
    let out = dir.path().join("fit");
    let bag = common::craft_arg("ses35_bag");
    let r = common::cobble()
        .arg("fit")
        .arg(format!("{}#daq", manifest.display()))
        .args(["--craft", &bag, "--starts", "1", "--out"])
        .arg(&out)
        .assert()
        .success();
    let err = String::from_utf8_lossy(&r.get_output().stderr).into_owned();
    assert!(
        err.contains("left out of daq (the model has no output for them): heave, gps_speed"),
        "{err}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(
        json["left_out"][0][1],
        serde_json::json!(["heave", "gps_speed"])
    );
    assert!(json["channels"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c == "p_aft"));
    let v = cobble::craft::Craft::load(&out.join("fitted.toml"))
        .unwrap()
        .bag
        .unwrap()
        .dvc_dpc;
    assert!((v / 8.0e-4 - 1.0).abs() < 0.03, "fitted {v}, truth 8.0e-4");

    // nothing the model describes once the cushion's channels are excluded
    let r = common::cobble()
        .arg("fit")
        .arg(format!("{}#daq", manifest.display()))
        .args([
            "--craft",
            &bag,
            "--exclude",
            "p_aft,p_fwd,p_mid,p_bag,acc_bow,acc_cg,acc_stern,wave",
            "--out",
        ])
        .arg(dir.path().join("none"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&r.get_output().stderr).into_owned();
    assert!(err.contains("#daq (") && err.contains("daq.csv"), "{err}");
    assert!(
        err.contains("no channel the model describes") && err.contains("heave, gps_speed"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}
