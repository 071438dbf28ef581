//! Calibration a trial engineer can trust (issue 13, points 1–3): every fit ends with a verdict
//! (fit.json, the terminal, exit 4 when not `ok`, the report's status); the conditions say where
//! they came from and a trial with no speed is refused; the rtf fit estimates the sea from the
//! auto-spectra, so that a wrong sea no longer biases it beyond its intervals.

use assert_cmd::Command;
use predicates::prelude::*;

fn cobble() -> Command {
    Command::cargo_bin("cobble").unwrap()
}

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn path(rel: &str) -> String {
    format!("{ROOT}/{rel}")
}

fn fit_json(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap()
}

/// The manifest truth of a bundled trial.
fn truth(trial: &str, key: &str) -> f64 {
    let text = std::fs::read_to_string(path("trials/trials.toml")).unwrap();
    let m: toml::Value = toml::from_str(&text).unwrap();
    m["trial"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"].as_str() == Some(trial))
        .and_then(|t| t["truth"].get(key))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .unwrap_or_else(|| panic!("{trial}: no truth {key}"))
}

#[test]
fn a_fit_with_wrong_held_parameters_is_unreliable_exits_4_and_still_writes_its_files() {
    // only the compliance free: the held stern gap and pitch inertia are the craft file's,
    // not the trial's, so the model cannot describe the data
    let dir = tempfile::tempdir().unwrap();
    cobble()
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
    cobble()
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
            "cobble: trial panel_0kn_calm: fit unreliable: gross misfit",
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
    assert!(
        status("panel_0kn_calm").starts_with("fit unreliable: gross misfit"),
        "{csv}"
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
        let a = cobble()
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
    cobble()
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
    let run = |sea: &str| {
        let dir = tempfile::tempdir().unwrap();
        let a = cobble()
            .args(["fit", &path(&format!("trials/trials.toml#{trial}"))])
            .args(["--craft", &path("trials/crafts/ses35_panel.toml")])
            // twice the trial's H_s, 1.7 × its T_p
            .args(["--hs", "0.6", "--tp", "4.0", "--sea", sea, "--starts", "1"])
            .arg("--out")
            .arg(dir.path())
            .assert();
        let code = a.get_output().status.code();
        (code, fit_json(dir.path()))
    };
    let inside = |j: &serde_json::Value, key: &str| {
        let p = j["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["path"] == key)
            .unwrap();
        let (lo, hi) = (
            p["ci95"][0].as_f64().unwrap(),
            p["ci95"][1].as_f64().unwrap(),
        );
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
fn the_misfit_aware_intervals_hold_the_truth_over_the_bundled_calibration_set() {
    // every cal_* trial of both crafts, default free parameters, as `report --fit` runs them:
    // the trials hold nuisance parameters the fit does not free (the bow seal's constant area
    // varies from 0 to 0.3 m² against the craft file's 0) and carry their own sea
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    cobble()
        .args(["report", &path("trials/trials.toml"), "--fit", "--out"])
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
