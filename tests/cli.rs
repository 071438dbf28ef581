//! The `cobble` binary as a user runs it: outputs, exit codes, one-line errors, no half files.

mod common;

use assert_cmd::Command;
use predicates::prelude::*;

fn cobble() -> Command {
    Command::cargo_bin("cobble").unwrap()
}

const DEMO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/trials/trials.toml#demo_two_mode"
);

#[test]
fn info_describes_the_trial() {
    cobble()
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
    let assert = cobble()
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
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit"
    );
    assert_eq!(text.lines().count(), 1 + 28 * 257);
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
    cobble()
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
    cobble()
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
    cobble()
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
    let a = cobble()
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

    cobble()
        .args(["spectra", DEMO, "--channels", "p_nope", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "channel 'p_nope' not found; channels present: acc_bow",
        ));
    cobble()
        .args(["info", "missing.csv"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("missing.csv: cannot read"));
    cobble().args(["spectra", DEMO]).assert().code(2); // --out missing: usage
    cobble()
        .args(["spectra", DEMO, "--nperseg", "100000", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("shorter than one segment"));
}
