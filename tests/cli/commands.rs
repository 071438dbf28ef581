//! The `cobble` binary as a user runs it: outputs, exit codes, one-line errors, no half files.

use crate::common;

use predicates::prelude::*;

const DEMO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/trials/trials.toml#demo_two_mode"
);

#[test]
fn info_describes_the_trial() {
    common::cobble()
        .args(["info", DEMO])
        .assert()
        .success()
        .stdout(predicate::str::contains("12000 at 100.000000 Hz"))
        .stdout(predicate::str::contains("p_aft"))
        .stdout(predicate::str::contains("mmWc"));
}

#[test]
fn spectra_writes_the_tidy_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let assert = common::cobble()
        .args(["spectra", DEMO, "--json", "--out"])
        .arg(&out)
        .assert()
        .success();
    let summary: serde_json::Value = serde_json::from_slice(&assert.get_output().stdout).unwrap();
    assert_eq!(summary["estimator"]["n_segments"], 45);
    assert_eq!(summary["rows"], 28 * 257);
    // The demo's resonances (2 and 5 Hz) are the peaks reported for p_aft.
    let peaks = &summary["channels"][5]["peaks"];
    let f0 = peaks[0]["freq_hz"].as_f64().unwrap();
    assert!((f0 - 5.0).abs() < 0.2, "{f0}");
    let text = std::fs::read_to_string(&out).unwrap();
    // the settings first, as `# key: value` lines, then the header and the rows
    let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
    assert_eq!(
        lines.next().unwrap(),
        "x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit"
    );
    assert_eq!(lines.count(), 28 * 257);
    assert!(text.contains("\n# nperseg: 512\n"), "{}", &text[..300]);
    let rows = cobble::table::read(&out).unwrap();
    let fa: Vec<_> = rows
        .iter()
        .filter(|r| r.x == "p_fwd" && r.y == "p_aft")
        .collect();
    assert_eq!(fa.len(), 257);
    assert_eq!(fa[0].unit, "Pa^2/Hz");
    // fore/aft at the 5 Hz mode: 180° apart and coherent
    let at5 = fa
        .iter()
        .min_by(|a, b| (a.freq_hz - 5.0).abs().total_cmp(&(b.freq_hz - 5.0).abs()))
        .unwrap();
    assert!(at5.pxy_deg.abs() > 160.0 && at5.coherence > 0.9, "{at5:?}");
    let cross_unit = rows
        .iter()
        .find(|r| r.x == "acc_bow" && r.y == "p_aft")
        .unwrap();
    assert_eq!(cross_unit.unit, "(m/s^2)*Pa/Hz");
}

#[test]
fn pairs_and_parquet_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.parquet");
    common::cobble()
        .args([
            "spectra",
            DEMO,
            "--pairs",
            "p_aft:p_fwd",
            "--nperseg",
            "256",
            "--fmax",
            "12",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let rows = cobble::table::read(&out).unwrap();
    let names: std::collections::BTreeSet<(String, String)> =
        rows.iter().map(|r| (r.x.clone(), r.y.clone())).collect();
    assert_eq!(names.len(), 3, "{names:?}");
    assert!(names.contains(&("p_aft".into(), "p_fwd".into())));
    assert!(rows.iter().all(|r| r.freq_hz <= 12.0));
}

#[test]
fn prefilter_correction_is_refused_near_nyquist() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.csv");
    common::cobble()
        .args([
            "spectra",
            DEMO,
            "--correct-prefilter",
            "--fmax",
            "45",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("refused").and(predicate::str::contains("40 Hz")));
    assert!(!out.exists(), "nothing written on refusal");
    common::cobble()
        .args([
            "spectra",
            DEMO,
            "--correct-prefilter",
            "--channels",
            "p_aft",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let rows = cobble::table::read(&out).unwrap();
    let top = rows.iter().map(|r| r.freq_hz).fold(0.0, f64::max);
    assert!(top <= 40.0 && top > 39.5, "{top}");
}

#[test]
fn bad_input_exits_2_with_one_line_and_keeps_the_old_output() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bad.csv");
    std::fs::write(&log, "time_s,p_aft\n0,1\n0.01,oops\n").unwrap();
    let out = dir.path().join("s.csv");
    std::fs::write(&out, "previous good result\n").unwrap();
    let a = common::cobble()
        .args(["spectra"])
        .arg(&log)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.csv: line 3, channel 'p_aft': expected a number, found 'oops'"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "previous good result\n"
    );

    common::cobble()
        .args(["spectra", DEMO, "--channels", "p_nope", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "channel 'p_nope' not found; channels present: acc_bow",
        ));
    common::cobble()
        .args(["info", "missing.csv"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("missing.csv: cannot read"));
    common::cobble().args(["spectra", DEMO]).assert().code(2); // --out missing: usage
    common::cobble()
        .args(["spectra", DEMO, "--nperseg", "100000", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("shorter than one segment"));
}

const BAG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/trials/crafts/ses35_bag.toml");
const PANEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/trials/crafts/ses35_panel.toml"
);

#[test]
fn simulate_writes_the_same_tidy_table_as_spectra() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim.csv");
    common::cobble()
        .args([
            "simulate", "--craft", BAG, "--fmin", "0.5", "--fmax", "12", "--df", "0.05", "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("describing functions converged"));
    let rows = cobble::table::read(&out).unwrap();
    let nf = 231; // 0.5, 0.55, … 12.0
    assert_eq!(rows.len(), 28 * nf, "7 sensors of the bag craft, all pairs");
    let auto: Vec<_> = rows
        .iter()
        .filter(|r| r.x == "p_aft" && r.y == "p_aft")
        .collect();
    assert_eq!(auto[0].unit, "Pa^2/Hz");
    // the spectral heave/uniform peak of the bag case lies in 1.7–2.3 Hz (MODEL.md §16)
    let low = auto
        .iter()
        .filter(|r| r.freq_hz <= 3.2)
        .max_by(|a, b| a.pxy_abs.total_cmp(&b.pxy_abs))
        .unwrap();
    assert!((1.7..=2.3).contains(&low.freq_hz), "{}", low.freq_hz);
    let fa = rows
        .iter()
        .find(|r| r.x == "p_fwd" && r.y == "p_aft" && (r.freq_hz - 5.0).abs() < 1e-9)
        .unwrap();
    assert!((fa.coherence - 1.0).abs() < 1e-12);
    assert!(fa.pxy_deg.abs() > 145.0, "{fa:?}");
}

#[test]
fn simulate_rao_and_channel_map_from_a_trial() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rao.csv");
    common::cobble()
        .args([
            "simulate", "--craft", BAG, "--trial", DEMO, "--rao", "--fmin", "2", "--fmax", "10",
            "--df", "4", "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "channel,freq_hz,re,im,abs,deg,unit");
    // the demo trial's 7 channels × 3 frequencies
    assert_eq!(text.lines().count(), 1 + 7 * 3);
    let p_aft_2 = text.lines().find(|l| l.starts_with("p_aft,2,")).unwrap();
    let abs: f64 = p_aft_2.split(',').nth(4).unwrap().parse().unwrap();
    assert!((abs / 3.623e4 - 1.0).abs() < 0.02, "{p_aft_2}");
    assert!(p_aft_2.ends_with(",Pa/m"));
    // the panel craft has no bag: a trial with p_bag cannot be modelled on it
    common::cobble()
        .args(["simulate", "--craft", PANEL, "--trial", DEMO, "--out"])
        .arg(dir.path().join("x.csv"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("channel 'p_bag'")
                .and(predicate::str::contains("without a bag")),
        );
}

#[test]
fn modes_lists_the_resonances_and_the_describing_functions() {
    common::cobble()
        .args(["modes", "--craft", BAG, "--fmax", "12"])
        .assert()
        .success()
        .stdout(predicate::str::contains("5.000").and(predicate::str::contains("mode 1")))
        .stdout(predicate::str::contains("10.601").and(predicate::str::contains("mode 2")))
        .stdout(predicate::str::contains("gain N_R"))
        .stdout(predicate::str::contains("beta_inf = 1.300"));
    let out = common::cobble()
        .args(["modes", "--craft", PANEL, "--json"])
        .assert()
        .success();
    let roots: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert!(roots
        .as_array()
        .unwrap()
        .iter()
        .any(|r| (r["f_d_hz"].as_f64().unwrap() - 5.95).abs() < 0.01));
}

/// A fan far up its stall side gives a real positive root (the mean state leaves without
/// oscillating): `modes` lists the real roots beside the resonances and flags it, which the
/// resonance table alone cannot show. The reference slope has none.
#[test]
fn modes_lists_the_real_roots_and_flags_a_positive_one() {
    // the real-roots line of `cobble modes` of `craft` at rest
    let real_roots_line = |craft: &std::path::Path| -> String {
        let out = common::cobble()
            .args(["modes", "--speed-kn", "0", "--hs", "0", "--craft"])
            .arg(craft)
            .assert()
            .success();
        let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
        text.lines()
            .find(|l| l.contains("real roots [1/s]"))
            .unwrap_or_else(|| panic!("{text}"))
            .to_string()
    };
    let line = real_roots_line(std::path::Path::new(PANEL));
    assert!(!line.contains("UNSTABLE"), "{line}");
    let dir = tempfile::tempdir().unwrap();
    let steep = std::fs::read_to_string(PANEL)
        .unwrap()
        .replace("dq_dp = -1.427603e-2 ", "dq_dp = 0.08 ");
    let p = dir.path().join("steep.toml");
    std::fs::write(&p, steep).unwrap();
    let line = real_roots_line(&p);
    let positive: Vec<f64> = line
        .split(':')
        .nth(1)
        .unwrap()
        .split("UNSTABLE")
        .next()
        .unwrap()
        .split(',')
        .filter_map(|v| v.trim().parse::<f64>().ok())
        .filter(|v| *v > 0.0)
        .collect();
    assert_eq!(positive.len(), 1, "{line}");
    assert!(line.contains("UNSTABLE"), "{line}");
}

#[test]
fn bad_craft_files_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(PANEL)
        .unwrap()
        .replace("length = 28.0 ", "length = 0.0 ");
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, text).unwrap();
    common::cobble()
        .args(["modes", "--craft"])
        .arg(&p)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "bad.toml: cushion.length = 0: must be positive",
        ));
    common::cobble()
        .args(["simulate", "--craft", PANEL, "--fmin", "0", "--out"])
        .arg(dir.path().join("o.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("fmin"));
}

#[test]
fn synth_writes_a_log_and_rejects_unknown_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    common::cobble()
        .args([
            "synth",
            "--craft",
            PANEL,
            "--duration-s",
            "20",
            "--seed",
            "3",
            "--set",
            "mass.pitch_inertia=9e6",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("wrote 20 s of 6 channels"));
    common::cobble()
        .args(["info"])
        .arg(&out)
        .assert()
        .success()
        .stdout(
            predicate::str::contains("2000 at 100.000000 Hz")
                .and(predicate::str::contains("truth.mass.pitch_inertia 9000000")),
        );
    common::cobble()
        .args(["synth", "--craft", PANEL, "--set", "mass.pitch=1", "--out"])
        .arg(dir.path().join("x.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--set mass.pitch=1: no craft parameter 'mass.pitch'",
        ));
    common::cobble()
        .args([
            "synth",
            "--craft",
            PANEL,
            "--hs",
            "0",
            "--set",
            "synth.flutter_area_rms.0=0",
            "--set",
            "synth.flutter_area_rms.1=0",
            "--out",
        ])
        .arg(dir.path().join("y.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("nothing excites the craft"));
    assert!(!dir.path().join("y.csv").exists());
}

const CAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/trials/trials.toml#cal_bag_03");

#[test]
fn fit_recovers_the_bag_stiffness_of_a_calibration_trial() {
    let dir = tempfile::tempdir().unwrap();
    common::cobble()
        .args(["fit", CAL, "--craft", BAG, "--starts", "1", "--out"])
        .arg(dir.path())
        .assert()
        .success()
        .stderr(predicate::str::contains("bag.dvc_dpc"))
        .stderr(predicate::str::contains("verdict: ok"));
    let fitted = cobble::craft::Craft::load(&dir.path().join("fitted.toml")).unwrap();
    let v = fitted.bag.unwrap().dvc_dpc;
    assert!(
        (v / 8.0e-4 - 1.0).abs() < 0.03,
        "fitted {v}, truth 8.0e-4 (manifest)"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("fit.json")).unwrap())
            .unwrap();
    assert_eq!(json["parameters"][0]["path"], "bag.dvc_dpc");
    assert!(json["parameters"][0]["std_error"].as_f64().unwrap() > 0.0);
    assert!(dir.path().join("overlay_p_aft.png").exists());
}

#[test]
fn fit_bad_input_exits_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (
            vec!["--free", "bag.nope"],
            "free parameter 'bag.nope': no such number in the craft file",
        ),
        (
            vec!["--free", "bag.dvc_dpc", "--bound", "bag.dvc_dpc=9e-4:1e-4"],
            "bounds 0.0009:0.0001 must satisfy lo < hi",
        ),
        (
            vec!["--free", "bag.dvc_dpc", "--pairs", "p_aft:p_nope"],
            "channel 'p_nope' needed by the objective is not in the trial",
        ),
    ] {
        let a = common::cobble()
            .args(["fit", CAL, "--craft", BAG])
            .args(&args)
            .arg("--out")
            .arg(dir.path())
            .assert()
            .code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(err.contains(needle) && err.lines().count() == 1, "{err}");
    }
}

#[test]
fn csv_leniency_time_names_units_and_a_pandas_index() {
    let dir = tempfile::tempdir().unwrap();
    let mut pandas = String::from(",Time [s],p_aft,acc_cg\n");
    let mut ms = String::from("T [ms],p_aft\n");
    for i in 0..1200 {
        let t = i as f64 / 100.0;
        pandas.push_str(&format!(
            "{i},{t},{},{}\n",
            (3.0 * t).sin(),
            (7.0 * t).cos()
        ));
        ms.push_str(&format!("{},{}\n", i * 10, (3.0 * t).sin()));
    }
    let p = dir.path().join("pandas.csv");
    let m = dir.path().join("ms.csv");
    std::fs::write(&p, pandas).unwrap();
    std::fs::write(&m, ms).unwrap();
    let out = common::cobble().arg("info").arg(&p).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(text.contains("1200 at 100.000000 Hz"), "{text}");
    assert!(
        text.contains("unnamed first column (a table index) was ignored"),
        "{text}"
    );
    assert!(!text.contains("\n  \n"), "{text}");
    let t = cobble::ingest::read_trial(&p, &Default::default()).unwrap();
    assert_eq!(t.channel_names(), vec!["p_aft", "acc_cg"]);
    let t = cobble::ingest::read_trial(&m, &Default::default()).unwrap();
    assert!(
        (t.fs_hz - 100.0).abs() < 1e-9,
        "ms converted to s: {}",
        t.fs_hz
    );
    std::fs::write(dir.path().join("bad.csv"), "time_s [ms],p_aft\n0,1\n10,2\n").unwrap();
    common::cobble()
        .arg("info")
        .arg(dir.path().join("bad.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "says seconds but its unit is [ms]",
        ));
}

#[test]
fn pairs_may_name_channels_outside_channels() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    common::cobble()
        .args([
            "spectra",
            DEMO,
            "--channels",
            "acc_cg,p_aft",
            "--pairs",
            "p_aft:p_fwd",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let rows = cobble::table::read(&out).unwrap();
    let mut pairs: Vec<(String, String)> =
        rows.iter().map(|r| (r.x.clone(), r.y.clone())).collect();
    pairs.dedup();
    let want = [
        ("acc_cg", "acc_cg"),
        ("p_aft", "p_aft"),
        ("p_fwd", "p_fwd"),
        ("p_aft", "p_fwd"),
    ];
    assert_eq!(
        pairs,
        want.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect::<Vec<_>>()
    );
}

#[test]
fn unknown_manifest_keys_name_the_valid_ones_on_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    std::fs::write(&m, "[[trial]]\nname = \"a\"\npath = \"a.csv\"\nx_m = 3\n").unwrap();
    let a = common::cobble()
        .arg("info")
        .arg(format!("{}#a", m.display()))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("line 4: unknown field `x_m`, expected one of `name`, `path`"),
        "{err}"
    );
    assert!(!err.contains("x_m = 3"), "no TOML snippet: {err}");
}

#[test]
fn chapter2_that_draws_nothing_writes_no_readme() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("other.toml");
    std::fs::write(
        &m,
        format!(
            "[[trial]]\nname = \"other\"\npath = \"{}/trials/demo_two_mode.csv\"\n",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .unwrap();
    let out = dir.path().join("f");
    common::cobble()
        .args(["figures", "chapter2", "--manifest"])
        .arg(&m)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(3);
    assert!(!out.join("README.md").exists());
}

#[test]
fn fit_without_free_takes_the_seal_type_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let help = common::cobble().args(["fit", "--help"]).assert().success();
    let text = String::from_utf8_lossy(&help.get_output().stdout).to_string();
    // the defaults are listed (and marked) per seal type; fit_trust.rs checks the whole list
    assert!(
        text.contains("bag craft:") && text.contains("panel craft:"),
        "{text}"
    );
    assert!(
        text.contains("fans.0.dq_dp") && text.contains("(default)"),
        "{text}"
    );
    let out = dir.path().join("fit");
    common::cobble()
        .args([
            "fit",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/trials/trials.toml#cal_panel_03"
            ),
            "--craft",
            PANEL,
            "--starts",
            "1",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    let names: Vec<&str> = json["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["path"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["mass.pitch_inertia", "seals.stern.mean_gap", "fans.0.dq_dp"]
    );
}

#[test]
fn segment_length_in_seconds_is_rounded_to_samples_and_printed() {
    let dir = tempfile::tempdir().unwrap();
    let log = concat!(env!("CARGO_MANIFEST_DIR"), "/trials/trials.toml#bag_45kn");
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let run = common::cobble()
        .args([
            "spectra",
            log,
            "--pairs",
            "p_aft:p_fwd",
            "--segment-s",
            "2.557",
        ])
        .arg("--out")
        .arg(&a)
        .assert()
        .success();
    let err = String::from_utf8(run.get_output().stderr.clone()).unwrap();
    assert!(err.contains("nperseg 256 at 100 Hz"), "{err}");
    common::cobble()
        .args(["spectra", log, "--pairs", "p_aft:p_fwd", "--nperseg", "256"])
        .arg("--out")
        .arg(&b)
        .assert()
        .success();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // one or the other
    common::cobble()
        .args([
            "spectra",
            log,
            "--segment-s",
            "2",
            "--nperseg",
            "256",
            "--out",
        ])
        .arg(dir.path().join("c.csv"))
        .assert()
        .code(2);
}

/// A reader that stops reading (`cobble … | head`) ends the output quietly: no "internal
/// error", exit 0, for a command printing to stdout (info, `spectra --json`, modes) and for
/// one printing its summary and progress on a closed stderr (report); the report is still
/// written whole.
#[test]
fn a_closed_pipe_is_not_an_internal_error() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let bin = assert_cmd::cargo::cargo_bin("cobble");
    let table = dir.path().join("s.csv");
    let runs: Vec<(Vec<String>, bool)> = vec![
        (
            vec!["info".into(), format!("{root}/trials/demo_two_mode.csv")],
            false,
        ),
        (
            vec![
                "spectra".into(),
                format!("{root}/trials/demo_two_mode.csv"),
                "--json".into(),
                "--out".into(),
                table.display().to_string(),
            ],
            false,
        ),
        (
            vec![
                "modes".into(),
                "--craft".into(),
                format!("{root}/trials/crafts/ses35_panel.toml"),
            ],
            false,
        ),
        (
            vec![
                "report".into(),
                format!("{root}/trials/trials.toml"),
                "--out".into(),
                dir.path().join("rep").display().to_string(),
            ],
            true,
        ),
    ];
    for (args, close_stderr) in runs {
        let mut cmd = std::process::Command::new(&bin);
        cmd.args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        let mut child = cmd.spawn().unwrap();
        // close the read end before the command writes anything
        drop(child.stdout.take());
        let err = if close_stderr {
            drop(child.stderr.take());
            String::new()
        } else {
            let mut s = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut s).unwrap();
            s
        };
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("internal error"), "{args:?}: {err}");
    }
    assert!(dir.path().join("rep/index.html").is_file());
    assert!(table.is_file());
}

/// Issue 34, rows 20 and 21: `rcs optimise` exits 4 when its verdict is not `ok` (as `fit`),
/// and refuses to vary a key that is not the ride-control system's.
#[test]
fn rcs_optimise_verdicts_and_keys() {
    let dir = tempfile::tempdir().unwrap();
    let craft = common::craft_arg("ses35_bag");
    let out = |name: &str| dir.path().join(name).display().to_string();
    let (bound, key) = (out("bound"), out("key"));
    let base = [
        "rcs",
        "optimise",
        "--craft",
        craft.as_str(),
        "--set",
        "rcs.x=-12",
        "--set",
        "rcs.bandwidth_hz=10",
        "--objective",
        "wk_rms:acc_bow",
    ];
    let mut args = base.to_vec();
    args.extend(["--vary", "rcs.gain=0:1e-4:3", "--out", bound.as_str()]);
    let text = common::guarded::check(&args, 4).stdout;
    assert!(
        text.contains("verdict: rcs.gain at a bound of its range"),
        "{text}"
    );
    assert!(dir.path().join("bound/rcs.toml").exists());
    let mut args = base.to_vec();
    args.extend(["--vary", "bag.dvc_dpc=1e-4:2e-4:3", "--out", key.as_str()]);
    let err = common::guarded::check(&args, 2).stderr;
    assert!(
        err.contains("--vary bag.dvc_dpc: rcs optimise varies the ride-control system's keys"),
        "{err}"
    );
    assert!(!dir.path().join("key/rcs.toml").exists());
}

/// A craft file whose mass its cushion and sidehulls cannot carry is still modelled, with a
/// warning that names the forces and the draft that would balance them; the reference craft
/// (4.8 % short, within 10 %) gets none.
#[test]
fn modes_warns_of_a_craft_whose_weight_nothing_carries() {
    let dir = tempfile::tempdir().unwrap();
    let bag = common::repo("trials/crafts/ses35_bag.toml");
    let text = std::fs::read_to_string(&bag).unwrap();
    let heavy = dir.path().join("heavy.toml");
    std::fs::write(&heavy, text.replace("mass = 140000.0 ", "mass = 190000.0 ")).unwrap();
    let run = |craft: &std::path::Path| {
        let a = common::cobble()
            .arg("modes")
            .arg("--craft")
            .arg(craft)
            .assert()
            .success();
        String::from_utf8_lossy(&a.get_output().stderr).to_string()
    };
    let warned = run(&heavy);
    assert!(
        warned.contains("warning: ")
            && warned.contains("heavy.toml")
            && warned.contains("weight 1864 kN is more than cushion lift 1032 kN")
            && warned.contains("balances it is 2.36 m"),
        "{warned}"
    );
    assert!(!run(&bag).contains("warning"));
}

/// A fit that fails on a zero-speed trial says why: its spectra hold a limit cycle (a line with
/// a coherent harmonic), so the advice points at `limit-cycles` and the time-domain model, not
/// at more modes.
#[test]
fn a_fit_to_a_limit_cycle_points_at_the_time_domain_model() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let a = common::cobble()
        .arg("fit")
        .arg(common::repo("trials/trials.toml").display().to_string() + "#bag_0kn_calm")
        .arg("--craft")
        .arg(common::repo("trials/crafts/ses35_bag.toml"))
        .args(["--starts", "1", "--out"])
        .arg(&out)
        .assert()
        .code(4);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(
        err.contains("bag_0kn_calm holds a self-excited oscillation"),
        "{err}"
    );
    assert!(
        err.contains("cobble limit-cycles") && err.contains("--time-domain"),
        "{err}"
    );
    assert!(!err.contains("fit with more modes"), "{err}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    let first = &j["verdict"]["concerns"][0];
    assert_eq!(first["kind"], "self_excited");
    let f = first["line"]["f_hz"].as_f64().unwrap();
    let h = first["line"]["harmonic_hz"].as_f64().unwrap();
    // the bundled trial's flutter: 1.73 Hz, its harmonic at twice that, within 1.5 bins
    assert!(
        (f - 1.73).abs() < 0.2 && (h - 2.0 * f).abs() < 0.3,
        "{first}"
    );
}
