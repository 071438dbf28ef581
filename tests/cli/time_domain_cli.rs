//! The time-domain commands from the command line: `simulate --time-domain`, `synth --engine
//! nonlinear`, `limit-cycles`, and their bad-input paths (one line, exit 2, no output file).

use crate::common;

use predicates::prelude::*;

#[test]
fn simulate_time_domain_writes_a_log_in_si_units_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("td.parquet");
    common::cobble()
        .args([
            "simulate",
            "--time-domain",
            "--craft",
            &common::craft_arg("ses35_bag"),
        ])
        .args(["--duration-s", "20", "--seed", "3", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "nonlinear time-domain model, RK4 step",
        ));
    let trial = cobble::ingest::read_trial(&out, &Default::default()).unwrap();
    assert!((trial.fs_hz - 100.0).abs() < 1e-9);
    assert_eq!(trial.n_samples(), 2000);
    let names: Vec<&str> = trial.channels.iter().map(|c| c.name.as_str()).collect();
    assert!(names.contains(&"p_aft") && names.contains(&"p_bag") && names.contains(&"acc_bow"));
    let md = &trial.metadata;
    assert_eq!(
        md.extra.get("engine").map(String::as_str),
        Some("nonlinear")
    );
    assert_eq!(md.extra.get("seed").map(String::as_str), Some("3"));
    assert!(md
        .notes
        .as_deref()
        .unwrap_or("")
        .contains("nonlinear time-domain"));
    // a pressure of a few kPa rms, not mmWc: the log is in Pa
    let p = &trial.channels[names.iter().position(|n| *n == "p_aft").unwrap()];
    let rms = (p.samples.iter().map(|v| v * v).sum::<f64>() / p.samples.len() as f64).sqrt();
    assert!(rms > 500.0 && rms < 10_000.0, "{rms}");
}

#[test]
fn a_step_too_long_stops_with_one_line_naming_time_and_state() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("td.csv");
    let a = common::cobble()
        .args([
            "simulate",
            "--time-domain",
            "--craft",
            &common::craft_arg("ses35_bag"),
        ])
        .args(["--duration-s", "10", "--dt-s", "0.005", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    for part in [
        "time-domain integration stopped at t =",
        "heave",
        "uniform pressure",
        "--dt-s",
    ] {
        assert!(err.contains(part), "{part}: {err}");
    }
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no temporary left"
    );
}

#[test]
fn synth_with_the_nonlinear_engine_meets_the_same_waves_as_the_linear_one() {
    let dir = tempfile::tempdir().unwrap();
    let run = |engine: &str| {
        let out = dir.path().join(format!("{engine}.csv"));
        common::cobble()
            .args([
                "synth",
                "--craft",
                &common::craft_arg("ses35_bag"),
                "--engine",
                engine,
            ])
            .args(["--hs", "0.02", "--duration-s", "60", "--out"])
            .arg(&out)
            .assert()
            .success();
        cobble::ingest::read_trial(&out, &Default::default()).unwrap()
    };
    let (lin, nl) = (run("linear"), run("nonlinear"));
    assert_eq!(
        nl.metadata.extra.get("engine").map(String::as_str),
        Some("nonlinear")
    );
    for (a, b) in lin.channels.iter().zip(&nl.channels) {
        let n = a.samples.len() as f64;
        let (ma, mb) = (
            a.samples.iter().sum::<f64>() / n,
            b.samples.iter().sum::<f64>() / n,
        );
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for (x, y) in a.samples.iter().zip(&b.samples) {
            sab += (x - ma) * (y - mb);
            saa += (x - ma) * (x - ma);
            sbb += (y - mb) * (y - mb);
        }
        let corr = sab / (saa * sbb).sqrt();
        assert!(corr > 0.99, "{}: correlation {corr}", a.name);
        assert!(
            ((sbb / saa).sqrt() - 1.0).abs() < 0.01,
            "{}: std ratio",
            a.name
        );
    }
    common::cobble()
        .args([
            "synth",
            "--craft",
            &common::craft_arg("ses35_bag"),
            "--engine",
            "quadratic",
        ])
        .args(["--out"])
        .arg(dir.path().join("x.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("expected linear or nonlinear"));
}

#[test]
fn limit_cycles_writes_the_table_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lc");
    common::cobble()
        .args(["limit-cycles", "--craft", &common::craft_arg("ses35_panel")])
        .args(["--speed-kn", "0", "--hs", "0", "--duration-s", "40"])
        .args(["--sweep", "fans.0.dq_dp=-0.01:0.016:4", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "onset of instability: linear roots",
        ));
    let csv = std::fs::read_to_string(out.join("limit_cycles.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "value,max_re_root_per_s,root_freq_hz,outcome,amplitude_p_aft_pa,amplitude_heave_m,freq_hz,hb_amplitude_p_aft_pa,hb_freq_hz,growth_rate_per_s"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    // the first value is stable and decays, the last unstable and cycles
    assert_eq!(rows[0][3], "decays");
    assert!(rows[0][1].parse::<f64>().unwrap() < 0.0 && rows[0][4].is_empty());
    assert_eq!(rows[3][3], "limit_cycle");
    assert!(rows[3][1].parse::<f64>().unwrap() > 0.0);
    assert!(rows[3][4].parse::<f64>().unwrap() > 100.0);
    for f in ["limit_cycles.json", "limit_cycles.png", "limit_cycles.svg"] {
        assert!(out.join(f).metadata().unwrap().len() > 100, "{f}");
    }
    // a sea is refused: the perturbation is released in calm water
    common::cobble()
        .args([
            "limit-cycles",
            "--craft",
            &common::craft_arg("ses35_panel"),
            "--hs",
            "0.2",
        ])
        .args(["--sweep", "fans.0.dq_dp=-0.01:0.016:4", "--out"])
        .arg(dir.path().join("lc2"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("calm water"));
}

/// Issue 34, row 15: a steep fan curve is a fast time constant, and the step follows it; a
/// stable point decays instead of "diverging", and one too stiff for the integrator says
/// `failed: step` (exit 3, the batch's failures) instead of an outcome.
#[test]
fn limit_cycles_step_follows_the_fastest_time_constant() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::cobble()
        .args(["limit-cycles", "--craft", &common::craft_arg("ses35_panel")])
        .args([
            "--speed-kn",
            "0",
            "--sweep",
            "fans.0.dq_dp=-1:-0.1:4",
            "--out",
        ])
        .arg(dir.path().join("steep"))
        .assert()
        .success();
    let out = out.get_output();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<&str> = text.lines().filter(|l| l.contains("max Re(s)")).collect();
    assert_eq!(rows.len(), 4, "{text}");
    assert!(rows.iter().all(|r| r.ends_with("; decays")), "{text}");
    let craft = common::craft_arg("ses35_panel");
    let stiff = dir.path().join("stiff").display().to_string();
    let r = common::guarded::check(
        &[
            "limit-cycles",
            "--craft",
            &craft,
            "--speed-kn",
            "0",
            "--sweep",
            "fans.0.dq_dp=-1e6:-1e3:2",
            "--out",
            &stiff,
        ],
        3,
    );
    let all = format!("{}{}", r.stdout, r.stderr);
    assert_eq!(all.matches("failed: step").count(), 2, "{all}");
    assert!(!all.contains("diverges"), "{all}");
    assert!(all.contains("every linear root is stable"), "{all}");
}

/// Issue 34, rows 16 and 17: the same step rule in synth; sizes that give fewer than two
/// samples or more steps than the bound, and --dt-s where it does not apply, are exit 2 with
/// nothing written.
#[test]
fn time_domain_sizes_and_options_that_do_not_apply() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("steep.csv");
    common::cobble()
        .args([
            "synth",
            "--engine",
            "nonlinear",
            "--craft",
            &common::craft_arg("ses35_bag"),
        ])
        .args(["--duration-s", "10", "--set", "fans.0.dq_dp=-1", "--out"])
        .arg(&out)
        .assert()
        .success();
    let trial = cobble::ingest::read_trial(&out, &Default::default()).unwrap();
    assert!(trial.n_samples() > 100);
    let t = dir.path().join("t.csv");
    for (args, needle) in [
        (
            vec!["simulate", "--time-domain", "--duration-s", "1e-9"],
            "gives 0 samples; expected at least 2",
        ),
        (
            vec![
                "simulate",
                "--time-domain",
                "--fs",
                "1e-6",
                "--duration-s",
                "10",
            ],
            "gives 0 samples; expected at least 2",
        ),
        (
            vec!["simulate", "--time-domain", "--dt-s", "1e-12"],
            "--dt-s 0.000000000001: expected a time step from 1e-6 to 0.1 s",
        ),
        (
            vec![
                "synth",
                "--engine",
                "nonlinear",
                "--duration-s",
                "3e6",
                "--dt-s",
                "1e-4",
            ],
            "steps; expected at most 1e10",
        ),
        (
            vec!["synth", "--dt-s", "1e-3"],
            "it applies with --engine nonlinear",
        ),
        (vec!["simulate", "--dt-s", "1e-3"], "--time-domain"),
    ] {
        let craft = common::craft_arg("ses35_bag");
        let out = t.display().to_string();
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["--craft", craft.as_str(), "--out", out.as_str()]);
        let err = common::guarded::check(&all, 2).stderr;
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!t.exists(), "{args:?}");
    }
}
