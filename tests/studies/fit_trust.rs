//! Calibration a trial engineer can trust (issue 13, points 1–3): every fit ends with a verdict
//! (fit.json, the terminal, exit 4 when not `ok`, the report's status); the conditions say where
//! they came from and a trial with no speed is refused; the rtf fit estimates the sea from the
//! auto-spectra, so that a wrong sea no longer biases it beyond its intervals.

use crate::common;

use predicates::prelude::*;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn path(rel: &str) -> String {
    format!("{ROOT}/{rel}")
}

fn fit_json(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap()
}

/// Parameter `key` of fit.json `j`.
fn parameter<'a>(j: &'a serde_json::Value, key: &str) -> &'a serde_json::Value {
    j["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["path"] == key)
        .unwrap_or_else(|| panic!("{key} not in {j}"))
}

/// The interval `which` (`ci95` or `honest_ci95`) of parameter `key` in fit.json `j`.
fn interval(j: &serde_json::Value, key: &str, which: &str) -> (f64, f64) {
    let p = parameter(j, key);
    (p[which][0].as_f64().unwrap(), p[which][1].as_f64().unwrap())
}

/// The manifest truth of a bundled trial.
fn truth(trial: &str, key: &str) -> f64 {
    common::bundled_truth(trial, key).unwrap_or_else(|| panic!("{trial}: no truth {key}"))
}

#[test]
fn a_fit_with_wrong_held_parameters_is_unreliable_exits_4_and_still_writes_its_files() {
    // only the compliance free: the held stern gap and pitch inertia are the craft file's,
    // not the trial's, so the model cannot describe the data
    let dir = tempfile::tempdir().unwrap();
    common::cobble()
        .args(["fit", &path("trials/trials.toml#cal_bag_03")])
        .args(["--craft", &path("trials/crafts/ses35_bag.toml")])
        .args(["--free", "bag.dvc_dpc", "--starts", "1", "--out"])
        .arg(dir.path())
        .assert()
        .code(4)
        .stderr(predicate::str::contains("verdict: fit unreliable:"))
        .stderr(predicate::str::contains("gross misfit"));
    let j = fit_json(dir.path());
    assert_eq!(j["verdict"]["ok"], false);
    assert_eq!(j["verdict"]["concerns"][0]["kind"], "gross_misfit");
    assert!(j["chi2_per_dof"].as_f64().unwrap() > 3.0);
    let toml = std::fs::read_to_string(dir.path().join("fitted.toml")).unwrap();
    assert!(
        toml.contains("# verdict: fit unreliable: gross misfit"),
        "{toml}"
    );
    assert!(dir.path().join("overlay_p_aft.svg").is_file());
}

#[test]
fn a_limit_cycle_fitted_with_the_linear_model_is_unreliable_in_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    common::cobble()
        .args([
            "report",
            &path("tests/data/trust_manifest.toml"),
            "--fit",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "cobble: trial panel_0kn_calm: fit unreliable: panel_0kn_calm holds a self-excited oscillation",
        ));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let status = |trial: &str| -> String {
        let line = csv
            .lines()
            .find(|l| l.starts_with(&format!("{trial},")))
            .unwrap();
        line.split(',').nth(1).unwrap().to_string()
    };
    assert_eq!(status("cal_panel_03"), "ok");
    // the cause first (its limit cycle), then the misfit it makes
    let limit_cycle = status("panel_0kn_calm");
    assert!(
        limit_cycle
            .starts_with("\"fit unreliable: panel_0kn_calm holds a self-excited oscillation"),
        "{csv}"
    );
    let row = csv
        .lines()
        .find(|l| l.starts_with("panel_0kn_calm,"))
        .unwrap();
    assert!(
        row.contains("gross misfit") && row.contains("cobble limit-cycles"),
        "{row}"
    );
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("class=\"t unreliable\""));
    let trial_page = out.join("panel_0kn_calm/index.html");
    let text = std::fs::read_to_string(trial_page).unwrap();
    assert!(text.contains("Verdict: <b>fit unreliable</b>"), "{text}");
    assert!(
        text.contains("Condition: speed 0 kn (trial metadata)"),
        "{text}"
    );
}

#[test]
fn a_trial_with_no_speed_is_refused_until_one_is_given_and_defaults_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let log = path("trials/demo_two_mode.csv");
    let bag = path("trials/crafts/ses35_bag.toml");
    for cmd in [
        vec!["fit", log.as_str(), "--craft", bag.as_str()],
        vec!["figures", "overlay", log.as_str(), "--craft", bag.as_str()],
    ] {
        let a = common::cobble()
            .args(&cmd)
            .arg("--out")
            .arg(dir.path().join("x"))
            .assert()
            .code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(
            err.contains("demo_two_mode.csv: no speed: the trial's metadata has no speed_kn and no --speed-kn was given")
                && err.lines().count() == 1,
            "{err}"
        );
        assert!(!dir.path().join("x").exists());
    }
    // given a speed, the overlay draws and its caption names every source
    let out = dir.path().join("o");
    common::cobble()
        .args([
            "figures",
            "overlay",
            &log,
            "--craft",
            &bag,
            "--speed-kn",
            "40",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let svg = std::fs::read_to_string(out.join("overlay_p_aft.svg")).unwrap();
    assert!(
        svg.contains("speed 40 kn (command line), Hs 0.35 m (craft file default), Tp 2.7 s (craft file default)"),
        "caption missing"
    );
}

#[test]
fn a_wrong_sea_biases_an_rtf_fit_that_holds_it_and_not_one_that_estimates_it() {
    let trial = "cal_panel_03";
    let keys = ["mass.pitch_inertia", "seals.stern.mean_gap", "fans.0.dq_dp"];
    let keep = tempfile::tempdir().unwrap();
    let est_dir = |j: &serde_json::Value| keep.path().join(j["sea_mode"].as_str().unwrap_or("x"));
    let run = |sea: &str| {
        let dir = keep.path().join(sea);
        let a = common::cobble()
            .args(["fit", &path(&format!("trials/trials.toml#{trial}"))])
            .args(["--craft", &path("trials/crafts/ses35_panel.toml")])
            // twice the trial's H_s, 1.7 × its T_p
            .args(["--hs", "0.6", "--tp", "4.0", "--sea", sea, "--starts", "1"])
            .arg("--out")
            .arg(&dir)
            .assert();
        let code = a.get_output().status.code();
        let mut j = fit_json(&dir);
        j["sea_mode"] = sea.into();
        (code, j)
    };
    let inside = |j: &serde_json::Value, key: &str| {
        let (lo, hi) = interval(j, key, "ci95");
        let t = truth(trial, key);
        lo <= t && t <= hi
    };
    let (code, held) = run("given");
    assert_eq!(code, Some(4), "the held wrong sea must not pass as ok");
    assert_eq!(held["conditions"][0]["hs_m"]["source"], "option");
    assert!(
        keys.iter().any(|k| !inside(&held, k)),
        "the wrong sea should bias some parameter beyond its interval: {held}"
    );
    let (code, est) = run("estimate");
    // the transfer functions it fitted are drawn, the model after the fit at the estimated sea
    let svg = std::fs::read_to_string(est_dir(&est).join("rtf_p_aft_acc_bow.svg")).unwrap();
    assert!(svg.contains("model after fit at speed 36 kn (trial metadata), Hs 0.30"));
    assert!(svg.contains("(estimated from the auto-spectra)"));
    assert!(
        svg.contains("model before fit at speed 36 kn (trial metadata), Hs 0.6 m (command line)")
    );
    assert_eq!(code, Some(0), "{}", est["verdict"]);
    for k in keys {
        assert!(inside(&est, k), "{k}: truth outside the interval: {est}");
    }
    let hs = &est["conditions"][0]["hs_m"];
    assert_eq!(hs["source"], "estimated");
    let (v, se) = (
        hs["value"].as_f64().unwrap(),
        hs["std_error"].as_f64().unwrap(),
    );
    assert!((v - 0.3).abs() < 0.03 && se > 0.0, "Hs {v} ± {se}");
    let tp = est["conditions"][0]["tp_s"]["value"].as_f64().unwrap();
    assert!((tp - truth(trial, "tp")).abs() < 0.1, "Tp {tp}");
}

#[test]
fn transfer_function_overlays_and_log_axes_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let trial = path("trials/trials.toml#cal_bag_03");
    let bag = path("trials/crafts/ses35_bag.toml");
    common::cobble()
        .args([
            "figures", "overlay", &trial, "--craft", &bag, "--kind", "rtf", "--log",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    for ch in ["p_fwd", "p_mid", "p_bag", "acc_bow", "acc_cg", "acc_stern"] {
        let svg = std::fs::read_to_string(out.join(format!("rtf_p_aft_{ch}.svg"))).unwrap();
        assert!(svg.contains(&format!("T {ch}/p_aft")), "{ch}");
        // decades on the magnitude axis, the phase axis in multiples of 90°
        let decades = ["1e-5", "1e-4", "1e-3", "1e-2", "1e-1", "1e0", "1e1"];
        let ticks = decades.iter().filter(|d| svg.contains(*d)).count();
        assert!(ticks >= 2, "{ch}: {ticks} decade ticks");
        assert!(svg.contains("phase [deg]"));
    }
    assert!(!out.join("overlay_p_aft.svg").exists());
    // a log with no channel the model describes: one line naming the file and its channels,
    // exit 2, nothing written
    let a = common::cobble()
        .args(["figures", "overlay", &path("tests/data/welch_input.csv")])
        .args([
            "--craft",
            &bag,
            "--speed-kn",
            "40",
            "--kind",
            "rtf",
            "--out",
        ])
        .arg(dir.path().join("n"))
        .assert()
        .code(2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("welch_input.csv: no channel the model describes")
            && err.contains("the log has x0, x1, x2")
            && err.lines().count() == 1,
        "{err}"
    );
    assert!(!dir.path().join("n").exists());
}

#[test]
fn held_out_trials_of_the_same_craft_are_predicted_and_a_different_craft_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let bag = path("trials/crafts/ses35_bag.toml");
    // a held-out trial of the craft the flagship trial was made with, at another speed and sea
    let same = dir.path().join("same_craft_40kn.parquet");
    common::cobble()
        .args(["synth", "--craft", &bag, "--speed-kn", "40", "--hs", "0.25"])
        .args(["--tp", "2.6", "--seed", "77", "--name", "same_craft_40kn"])
        .arg("--out")
        .arg(&same)
        .assert()
        .success();
    let out = dir.path().join("fit");
    let a = common::cobble()
        .args(["fit", &path("trials/trials.toml#bag_45kn"), "--craft", &bag])
        .arg("--validate")
        .arg(format!(
            "{},{}",
            same.display(),
            path("trials/trials.toml#cal_bag_04")
        ))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("held-out same_craft_40kn: chi2/dof"), "{err}");
    let j = fit_json(&out);
    let v = j["validation"].as_array().unwrap();
    assert_eq!(v.len(), 2);
    let chi2 = |k: usize| v[k]["chi2_per_dof"].as_f64().unwrap();
    // same craft: within the data's own noise, every channel; the sea estimated for it
    assert!(chi2(0) < 2.0 && v[0]["ok"] == true, "{}", chi2(0));
    let channels = v[0]["channels"].as_array().unwrap();
    assert_eq!(channels.len(), 6);
    for c in channels {
        assert!(c["chi2_per_dof"].as_f64().unwrap() < 3.0, "{c}");
        assert_eq!(c["reference"], "p_aft");
    }
    let hs = v[0]["sea"]["hs_m"].as_f64().unwrap();
    assert!((hs - 0.25).abs() < 0.03, "held-out Hs {hs}");
    // cal_bag_04 was made with another compliance, stern gap and bow area: gross misfit
    assert!(chi2(1) > 3.0 && v[1]["ok"] == false, "{}", chi2(1));
    assert!(chi2(1) > 3.0 * chi2(0));
    assert!(err.contains("held-out cal_bag_04") && err.contains("do not carry over"));
    for stem in ["validate_same_craft_40kn", "validate_cal_bag_04"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("normalised residuals") && svg.contains("acc_bow/p_aft"));
        assert!(out.join(format!("{stem}.png")).is_file());
    }
    // refused before anything is written, in one line: a held-out trial that is also fitted,
    // and a pair given twice (it would weigh its residuals twice)
    let twice = dir.path().join("twice");
    for (flag, value, says) in [
        (
            "--validate",
            path("trials/trials.toml#bag_45kn"),
            "held-out",
        ),
        (
            "--pairs",
            "p_aft:acc_bow,p_aft:p_bag,p_aft:acc_bow".to_string(),
            "p_aft:acc_bow is given twice",
        ),
    ] {
        let a = common::cobble()
            .args(["fit", &path("trials/trials.toml#bag_45kn"), "--craft", &bag])
            .args([flag, value.as_str()])
            .arg("--out")
            .arg(&twice)
            .assert()
            .code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(err.contains(says) && err.lines().count() == 1, "{err}");
        assert!(!twice.exists());
    }
}

#[test]
fn the_report_predicts_each_trial_from_the_other_trials_of_its_craft() {
    let dir = tempfile::tempdir().unwrap();
    let bag = path("trials/crafts/ses35_bag.toml");
    // a copy of the craft file: its trials form their own group
    let other = dir.path().join("ses35_bag_copy.toml");
    std::fs::copy(&bag, &other).unwrap();
    let synth = |name: &str, speed: &str, seed: &str, set: Option<&str>| {
        let mut c = common::cobble();
        c.args(["synth", "--craft", &bag, "--speed-kn", speed, "--hs", "0.3"])
            .args(["--tp", "2.6", "--seed", seed, "--name", name]);
        if let Some(s) = set {
            c.args(["--set", s]);
        }
        c.arg("--out")
            .arg(dir.path().join(format!("{name}.parquet")))
            .assert()
            .success();
    };
    synth("same_40kn", "40", "81", None);
    synth("copy_42kn", "42", "82", None);
    // made with a cushion compliance 1.7 times the craft file's
    synth("soft_38kn", "38", "83", Some("bag.dvc_dpc=1.2e-3"));
    let entry = |name: &str, path: &str, craft: &str, speed: u32| {
        format!(
            "[[trial]]\nname = \"{name}\"\npath = \"{path}\"\ncraft = \"ses35_bag\"\ncraft_file = \"{craft}\"\nseal_type = \"bag\"\nspeed_kn = {speed}\n\n"
        )
    };
    let manifest = dir.path().join("m.toml");
    std::fs::write(
        &manifest,
        "[defaults]\nprefilter = { order = 4, cutoff_hz = 40.0 }\n\n".to_string()
            + &entry("bag_45kn", &path("trials/logs/bag_45kn.parquet"), &bag, 45)
            + &entry("same_40kn", "same_40kn.parquet", &bag, 40)
            + &entry("copy_42kn", "copy_42kn.parquet", "ses35_bag_copy.toml", 42)
            + &entry("soft_38kn", "soft_38kn.parquet", "ses35_bag_copy.toml", 38),
    )
    .unwrap();
    let out = dir.path().join("r");
    common::cobble()
        .arg("report")
        .arg(&manifest)
        .arg("--fit")
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let t = |name: &str| {
        r["trials"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == name)
            .unwrap()["fit"]
            .clone()
    };
    let loo = |name: &str| t(name)["leave_one_out"]["chi2_per_dof"].as_f64().unwrap();
    // the flagship and a trial of the same craft predict each other within their noise
    for (a, b) in [("bag_45kn", "same_40kn"), ("same_40kn", "bag_45kn")] {
        assert_eq!(t(a)["leave_one_out"]["pooled_from"][0], b);
        assert!(loo(a) < 2.0, "{a} from {b}: {}", loo(a));
    }
    // the soft trial's own fit is fine, but the copy-craft trial does not predict it
    assert!(t("soft_38kn")["chi2_per_dof"].as_f64().unwrap() < 2.0);
    assert!(loo("soft_38kn") > 3.0, "{}", loo("soft_38kn"));
    assert!(loo("copy_42kn") > 3.0, "{}", loo("copy_42kn"));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary
        .lines()
        .next()
        .unwrap()
        .contains("fit:loo_chi2_per_dof"));
    let page = std::fs::read_to_string(out.join("soft_38kn/index.html")).unwrap();
    assert!(page.contains("Leave-one-out") && page.contains("do not carry over"));
}

#[test]
fn fit_help_lists_the_free_parameters_each_seal_type_informs_defaults_first() {
    let help = common::cobble().args(["fit", "--help"]).assert().success();
    let help = String::from_utf8(help.get_output().stdout.clone()).unwrap();
    for (seal, file) in [("bag", "ses35_bag"), ("panel", "ses35_panel")] {
        let p = path(&format!("trials/crafts/{file}.toml"));
        let craft = cobble::craft::Craft::load(std::path::Path::new(&p)).unwrap();
        assert_eq!(craft.seal_type, seal);
        let choices = cobble::fit::free_choices(seal);
        let defaults = cobble::fit::default_free(&craft);
        // the defaults lead the list, marked as such; every other entry is not a default
        for (k, (key, what)) in choices.iter().enumerate() {
            assert_eq!(k < defaults.len(), what.ends_with("(default)"), "{key}");
            if k < defaults.len() {
                assert_eq!(*key, defaults[k]);
            }
            // a real-valued key of the reference craft, listed in the help
            assert!(
                cobble::craft::get_number(&craft, key).is_some(),
                "{seal}: {key}"
            );
            assert!(!cobble::craft::is_integer(&craft, key), "{seal}: {key}");
            assert!(help.contains(key), "{key} not in the help");
        }
    }
    assert!(help.contains("panel craft:") && help.contains("bag craft:"));
}

#[test]
fn a_craft_file_that_overstates_the_noise_floor_is_corrected_by_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(path("trials/crafts/ses35_bag.toml")).unwrap();
    // ten times the accelerometer noise the trials were recorded with (0.01 m/s²)
    let noisy = text.replace("noise_acceleration = 0.01 ", "noise_acceleration = 0.1  ");
    assert_ne!(noisy, text);
    let craft = dir.path().join("noisy.toml");
    std::fs::write(&craft, noisy).unwrap();
    let out = dir.path().join("fit");
    common::cobble()
        .args(["fit", &path("trials/trials.toml#bag_45kn"), "--starts", "1"])
        .arg("--craft")
        .arg(&craft)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let j = fit_json(&out);
    let floors = j["noise_floors"][0]["channels"].as_array().unwrap();
    let f = |ch: &str| floors.iter().find(|c| c["channel"] == ch).unwrap().clone();
    // the floor the trials were made with: 2 (0.01² + (64/4096)²/12) / 100 Hz
    let floor = |noise: f64| 2.0 * (noise * noise + (64.0f64 / 4096.0).powi(2) / 12.0) / 100.0;
    let true_floor = floor(0.01);
    let cg = f("acc_cg");
    let stated = cg["craft_psd"].as_f64().unwrap();
    assert!((stated / floor(0.1) - 1.0).abs() < 1e-9, "{stated}");
    assert_eq!(cg["source"], "data bound");
    let used = cg["used_psd"].as_f64().unwrap();
    assert!(
        used >= 0.9 * true_floor && used < 3.0 * true_floor,
        "{used} vs {true_floor}"
    );
    // every used floor is at most the data's bound and the craft's value
    for c in floors {
        let used = c["used_psd"].as_f64().unwrap();
        assert!(used <= c["craft_psd"].as_f64().unwrap());
        if let Some(b) = c["data_bound_psd"].as_f64() {
            assert!(used <= b);
        }
    }
    assert!(j["chi2_per_dof"].as_f64().unwrap() < 1.5);
}

/// A short-crested trial (cos², s = 1) fitted with the craft file's long-crested model and
/// `sea.spreading_s` freed: the spreading is estimated beside the stern gap (the parameter a
/// spreading biases through the seal-gap σ when it is held long-crested), both intervals hold
/// the truth, and H_s is still estimated from the auto-spectra.
/// A short-crested trial (cos², s = 1): a freed spreading is estimated beside the craft
/// parameters and the fit is `ok`; with the spreading held long-crested the fit says the model is
/// too simple, whether the sea is estimated or given.
#[test]
fn a_short_crested_trial_is_described_by_a_freed_spreading_and_flagged_by_a_held_one() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("cos2.parquet");
    common::cobble()
        .args(["synth", "--craft", &path("trials/crafts/ses35_bag.toml")])
        .args([
            "--speed-kn",
            "40",
            "--hs",
            "0.3",
            "--tp",
            "2.6",
            "--seed",
            "1001",
        ])
        .args(["--set", "sea.spreading_s=1", "--name", "cos2", "--out"])
        .arg(&log)
        .assert()
        .success();
    let out = dir.path().join("fit");
    common::cobble()
        .arg("fit")
        .arg(&log)
        .args(["--craft", &path("trials/crafts/ses35_bag.toml")])
        .args([
            "--free",
            "seals.stern.mean_gap,sea.spreading_s",
            "--starts",
            "1",
        ])
        // the sea as synthesised: with it estimated the sub-fit runs again at every spreading
        // the fit tries, 5 × the time (benches/misfit_study.py's short_crested_free case fits
        // that way: 40/40 intervals hold the truth); that a free spreading leaves the sea
        // estimated is tests/studies/fit.rs::a_free_spreading_is_not_a_free_sea
        .args(["--sea", "given", "--hs", "0.3", "--tp", "2.6"])
        .arg("--out")
        .arg(&out)
        .assert()
        .code(0);
    let j = fit_json(&out);
    let holds = |key: &str, truth: f64| {
        let (lo, hi) = interval(&j, key, "honest_ci95");
        assert!(
            lo <= truth && truth <= hi,
            "{key}: {truth} outside {lo}…{hi}"
        );
        parameter(&j, key)["value"].as_f64().unwrap()
    };
    let s = holds("sea.spreading_s", 1.0);
    assert!((0.5..2.0).contains(&s), "spreading {s}");
    holds("seals.stern.mean_gap", 0.03);
    assert_eq!(j["conditions"][0]["hs_m"]["source"], "option");
    assert_eq!(j["verdict"]["ok"], true, "{}", j["verdict"]);

    // the craft file's long-crested model, the spreading held: the fit asks the ITTC's cos²,
    // finds it materially better, says so (exit 4) and carries the shift into the misfit-aware
    // intervals, with the sea estimated from the auto-spectra (the default) or given exactly
    for (name, sea) in [
        ("estimated", vec![]),
        (
            "given",
            vec!["--sea", "given", "--hs", "0.3", "--tp", "2.6"],
        ),
    ] {
        let out = dir.path().join(name);
        common::cobble()
            .arg("fit")
            .arg(&log)
            .args([
                "--craft",
                &path("trials/crafts/ses35_bag.toml"),
                "--starts",
                "1",
            ])
            .args(&sea)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(4);
        let j = fit_json(&out);
        let m = refinement(&j, "sea.spreading_s");
        assert_eq!(m["material"], true, "{name}: {m}");
        assert!(
            m["chi2_per_dof_refined"].as_f64().unwrap() < 0.7 * m["chi2_per_dof"].as_f64().unwrap(),
            "{name}: {m}"
        );
        assert!(j["verdict"]["concerns"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["kind"] == "too_simple" && c["key"] == "sea.spreading_s"));
        for (key, t) in BAG_TRUTHS {
            let (lo, hi) = interval(&j, key, "honest_ci95");
            assert!(
                lo <= t && t <= hi,
                "{name} sea, {key}: {t} outside {lo}…{hi}"
            );
        }
    }
}

/// The bag craft file's values of the four default free parameters: the truth of trials
/// synthesised from it.
const BAG_TRUTHS: [(&str, f64); 4] = [
    ("bag.dvc_dpc", 7.109e-4),
    ("bag.dvb_dpc", -1.697310e-4),
    ("seals.stern.mean_gap", 0.03),
    ("mass.pitch_inertia", 10.7e6),
];

/// A model with too few acoustic modes (6, on a trial synthesised with the craft's 24) puts its
/// first acoustic mode in the wrong place, and the bag compliance and the stern gap make up for
/// it: a bias no residual-based interval sees (the statistical interval of the compliance misses
/// the truth). The fit recomputes its residuals with twice the modes: the refined model
/// describes the data far better, so the verdict says the model is not converged, and the
/// misfit-aware intervals carry the shift and hold the truth. With the craft's own 24 modes the
/// refined model is no better, and nothing changes.
#[test]
fn a_model_with_too_few_modes_says_so_and_its_intervals_carry_the_truncation() {
    let dir = tempfile::tempdir().unwrap();
    let craft = path("trials/crafts/ses35_bag.toml");
    let log = dir.path().join("t.parquet");
    common::cobble()
        .args([
            "synth",
            "--craft",
            &craft,
            "--speed-kn",
            "40",
            "--hs",
            "0.3",
        ])
        .args(["--tp", "2.6", "--seed", "1001", "--name", "t", "--out"])
        .arg(&log)
        .assert()
        .success();
    let text = std::fs::read_to_string(&craft).unwrap();
    assert!(text.contains("n_modes = 24"));
    let six = dir.path().join("six.toml");
    std::fs::write(&six, text.replace("n_modes = 24", "n_modes = 6")).unwrap();
    let fit = |craft: &std::path::Path, out: &str, code: i32| {
        let out = dir.path().join(out);
        common::cobble()
            .arg("fit")
            .arg(&log)
            .arg("--craft")
            .arg(craft)
            .args(["--starts", "1", "--out"])
            .arg(&out)
            .assert()
            .code(code);
        fit_json(&out)
    };
    let j = fit(&six, "six", 4);
    let m = refinement(&j, "cushion.n_modes");
    assert_eq!(
        (m["from"].as_f64(), m["to"].as_f64()),
        (Some(6.0), Some(12.0))
    );
    assert_eq!(m["material"], true, "{m}");
    assert!(
        m["chi2_per_dof_refined"].as_f64().unwrap() < 0.5 * m["chi2_per_dof"].as_f64().unwrap()
    );
    assert!(j["verdict"]["concerns"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c["kind"] == "too_simple" && c["key"] == "cushion.n_modes"));
    // a wave-driven trial's misfit is not taken for a limit cycle
    assert!(!j["verdict"]["concerns"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c["kind"] == "self_excited"));
    let (lo, hi) = interval(&j, "bag.dvc_dpc", "ci95");
    assert!(!(lo..=hi).contains(&7.109e-4), "{lo}…{hi}");
    for (key, t) in BAG_TRUTHS {
        let (lo, hi) = interval(&j, key, "honest_ci95");
        assert!(lo <= t && t <= hi, "6 modes, {key}: {t} outside {lo}…{hi}");
    }
    let j = fit(std::path::Path::new(&craft), "own", 0);
    let m = refinement(&j, "cushion.n_modes");
    assert_eq!(m["material"], false, "{m}");
    assert!(
        m["chi2_per_dof_refined"].as_f64().unwrap() > 0.95 * m["chi2_per_dof"].as_f64().unwrap()
    );
    // χ²/dof near 1: the short-crested alternative is not even tried (it is for χ²/dof > 1.3)
    assert!(j["chi2_per_dof"].as_f64().unwrap() < 1.3);
    assert_eq!(j["refinements"].as_array().unwrap().len(), 1);
    assert_eq!(j["verdict"]["ok"], true, "{}", j["verdict"]);
}

/// The refinement check `key` of fit.json `j`.
fn refinement<'a>(j: &'a serde_json::Value, key: &str) -> &'a serde_json::Value {
    j["refinements"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["key"] == key)
        .unwrap_or_else(|| panic!("no refinement {key} in {}", j["refinements"]))
}
