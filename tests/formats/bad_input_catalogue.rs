//! The bad-input catalogue (#17, point 7): every command that reads a log or a craft file is run
//! over a catalogue of broken ones. Each run must end as bad input — exit 2 with one line on
//! stderr naming the file — or, for the batch commands, exit 3 with the failures listed; never
//! exit 1 ("internal error", which is for bugs), never a signal, never a panic message.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn good_log() -> String {
    std::fs::read_to_string(Path::new(ROOT).join("trials/demo_two_mode.csv")).unwrap()
}

/// Broken logs: (file name, contents).
fn bad_logs() -> Vec<(&'static str, String)> {
    let good = good_log();
    let (head, body) = good.split_at(good.find("time_s").unwrap());
    let header_line = body.lines().next().unwrap().to_string();
    let rows: Vec<&str> = body.lines().skip(1).take(3000).collect();
    let with_meta = |extra: &str| format!("{extra}\n{head}{header_line}\n{}\n", rows.join("\n"));
    let with_row = |i: usize, row: &str| {
        let mut r: Vec<String> = rows.iter().map(|s| s.to_string()).collect();
        r[i] = row.to_string();
        format!("{head}{header_line}\n{}\n", r.join("\n"))
    };
    vec![
        ("empty.csv", String::new()),
        ("header_only.csv", format!("{head}{header_line}\n")),
        ("one_row.csv", format!("{head}{header_line}\n{}\n", rows[0])),
        ("text_sample.csv", with_row(1500, "15.00,abc,0,0,0,0,0,0")),
        ("nan_sample.csv", with_row(2999, "29.99,NaN,0,0,0,0,0,0")),
        ("huge_sample.csv", with_row(10, "0.10,1e300,0,0,0,0,0,0")),
        ("time_backwards.csv", with_row(20, "0.05,0,0,0,0,0,0,0")),
        ("short_row.csv", with_row(700, "7.00,0,0")),
        ("negative_hs.csv", with_meta("# hs_m: -0.35")),
        ("speed_text.csv", with_meta("# speed_kn: fast")),
        (
            "prefilter_order.csv",
            with_meta("# prefilter: order=99, cutoff_hz=40"),
        ),
        (
            "unknown_unit.csv",
            format!(
                "{head}{}\n{}\n",
                header_line.replace("p_aft [mmWc]", "p_aft [furlong]"),
                rows.join("\n")
            ),
        ),
        (
            "duplicate_channel.csv",
            format!(
                "{head}{}\n{}\n",
                header_line.replace("p_mid [mmWc]", "p_aft [mmWc]"),
                rows.join("\n")
            ),
        ),
        ("not_utf8.csv", format!("{head}\u{0}\u{1}{header_line}\n")),
    ]
}

/// Broken craft files: (file name, contents).
fn bad_crafts() -> Vec<(&'static str, String)> {
    let good =
        std::fs::read_to_string(Path::new(ROOT).join("trials/crafts/ses35_bag.toml")).unwrap();
    let panel =
        std::fs::read_to_string(Path::new(ROOT).join("trials/crafts/ses35_panel.toml")).unwrap();
    let set = |text: &str, from: &str, to: &str| {
        assert!(text.contains(from), "fixture changed: {from}");
        text.replacen(from, to, 1)
    };
    vec![
        ("empty.toml", String::new()),
        (
            "not_toml.toml",
            "schema = \"cobble-craft/1\"\n[cushion\n".into(),
        ),
        (
            "schema.toml",
            set(&good, "cobble-craft/1", "cobble-craft/9"),
        ),
        (
            "mass.toml",
            set(&good, "mass = 140000.0", "mass = -140000.0"),
        ),
        ("modes.toml", set(&good, "n_modes = 24", "n_modes = 0")),
        (
            "unknown_key.toml",
            set(&good, "[rcs]\n", "[rcs]\nlouvre_colour = 3.0\n"),
        ),
        (
            "rcs_limits.toml",
            set(&good, "bias_area = 0.0", "bias_area = 0.5\nmax_area = 0.1"),
        ),
        (
            "bag_vent_on_panel.toml",
            set(&panel, "[rcs]\n", "[rcs]\nlocation = \"bag\"\n"),
        ),
        ("tp.toml", set(&good, "tp = 2.7", "tp = 0.0")),
    ]
}

fn cobble(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cobble"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Asserts the run ended as bad input (or a batch with failures), naming `name`.
fn assert_bad_input(o: &std::process::Output, args: &[&str], name: &str, batch: bool) {
    let err = String::from_utf8_lossy(&o.stderr);
    let code = o.status.code();
    assert!(code.is_some(), "{args:?}: killed by a signal; {err}");
    assert_ne!(
        code,
        Some(1),
        "{args:?}: internal error for bad input: {err}"
    );
    assert!(
        !err.contains("internal error") && !err.contains("panicked"),
        "{args:?}: {err}"
    );
    if batch {
        assert!(
            code == Some(2) || code == Some(3),
            "{args:?}: exit {code:?}: {err}"
        );
    } else {
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    assert!(
        err.contains(name),
        "{args:?}: the message does not name {name}: {err}"
    );
}

#[test]
fn every_command_meets_bad_logs_as_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let craft = Path::new(ROOT).join("trials/crafts/ses35_bag.toml");
    let craft = craft.to_str().unwrap();
    let logs = bad_logs();
    let mut manifest = String::new();
    let mut runs = 0;
    for (name, text) in &logs {
        let p: PathBuf = d.join(name);
        std::fs::write(&p, text).unwrap();
        let lp = p.to_str().unwrap();
        manifest.push_str(&format!(
            "\n[[trial]]\nname = \"{}\"\npath = \"{name}\"\n",
            name.trim_end_matches(".csv")
        ));
        let out = d.join(format!("out_{name}"));
        let out = out.to_str().unwrap();
        let sim_out = format!("{out}.csv");
        let commands: Vec<Vec<&str>> = vec![
            vec!["info", lp],
            vec!["spectra", lp, "--out", &sim_out],
            vec!["figures", "overlay", lp, "--craft", craft, "--out", out],
            vec!["fit", lp, "--craft", craft, "--out", out],
            vec![
                "simulate", "--craft", craft, "--like", lp, "--out", &sim_out,
            ],
            vec!["synth", "--craft", craft, "--trial", lp, "--out", &sim_out],
        ];
        for args in commands {
            let o = cobble(&args, d);
            assert_bad_input(&o, &args, name, false);
            runs += 1;
        }
    }
    // the batch: every bad log in one manifest
    std::fs::write(d.join("trials.toml"), manifest).unwrap();
    let args = ["report", "trials.toml", "--out", "report"];
    let o = cobble(&args, d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    for (name, _) in &logs {
        assert!(
            err.contains(name.trim_end_matches(".csv")),
            "report does not list {name}: {err}"
        );
    }
    eprintln!(
        "{runs} runs over {} bad logs, and the report over all",
        logs.len()
    );
}

#[test]
fn every_command_meets_bad_craft_files_as_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = Path::new(ROOT).join("trials/demo_two_mode.csv");
    let log = log.to_str().unwrap();
    for (name, text) in bad_crafts() {
        let p = d.join(name);
        std::fs::write(&p, &text).unwrap();
        let cp = p.to_str().unwrap();
        let out = d.join(format!("out_{name}"));
        let out = out.to_str().unwrap();
        let file = format!("{out}.csv");
        let commands: Vec<Vec<&str>> = vec![
            vec!["simulate", "--craft", cp, "--out", &file],
            vec!["modes", "--craft", cp],
            vec!["synth", "--craft", cp, "--duration-s", "10", "--out", &file],
            vec![
                "sweep",
                "--craft",
                cp,
                "--vary",
                "mass.pitch_inertia=1e7:2e7:2",
                "--out",
                out,
            ],
            vec![
                "rcs",
                "optimise",
                "--craft",
                cp,
                "--vary",
                "rcs.gain=0:1e-4:3",
                "--out",
                out,
            ],
            vec!["fit", log, "--craft", cp, "--out", out],
            vec!["figures", "overlay", log, "--craft", cp, "--out", out],
        ];
        for args in commands {
            let o = cobble(&args, d);
            assert_bad_input(&o, &args, name, false);
        }
    }
}

/// Found by fuzzing (fuzz/run.sh, csv target): a quoted header cell or sample with a line
/// break made the library's message span several lines (the CLI escaped it, a library caller
/// would not have). Channel names with control characters are now refused, and every piece of
/// input quoted in a message is escaped and cut.
#[test]
fn fuzz_findings_messages_stay_on_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let long = "9".repeat(500);
    let cases = [
        (
            "name_break.csv",
            "time_s,\"p_a\nft\"\n0,1\n0.01,2\n".to_string(),
            "control character",
        ),
        (
            "cell_break.csv",
            "time_s,p_aft\n0,\"1\n2\"\n0.01,2\n".to_string(),
            "expected a number",
        ),
        (
            "cell_long.csv",
            format!("time_s,p_aft\n0,{long}x\n0.01,2\n"),
            "…",
        ),
        (
            "key_tab.csv",
            "# speed_kn: 1\t\n# speed_kn: 2\ntime_s,p_aft\n0,1\n".to_string(),
            "twice",
        ),
    ];
    for (name, text, needle) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let e = cobble::ingest::read_trial(&p, &Default::default())
            .unwrap_err()
            .to_string();
        assert!(!e.contains('\n') && !e.contains('\t'), "{name}: {e}");
        assert!(e.contains(needle) && e.contains(name), "{name}: {e}");
        assert!(e.chars().count() < 300, "{name}: {e}");
    }
}

/// Found by fuzzing (fuzz/run.sh, parquet target, from the pyarrow-written seeds): a footer
/// claiming a negative column-chunk length made the parquet crate panic, and cobble exit 1.
/// The input is the fuzzer's, kept as found.
#[test]
fn fuzz_findings_a_corrupt_parquet_footer_is_bad_input() {
    let p = Path::new(ROOT).join("tests/data/fuzz_parquet_negative_offset.parquet");
    let o = cobble(&["info", p.to_str().unwrap()], Path::new(ROOT));
    assert_bad_input(&o, &["info"], "fuzz_parquet_negative_offset.parquet", false);
    assert!(String::from_utf8_lossy(&o.stderr).contains("corrupt footer"));
}

/// Found by fuzzing (fuzz/run.sh, mcap target): an uncompressed chunk whose records run past its
/// claimed length. The mcap crate's reader overflows a subtraction there (a debug-assertion
/// panic in mcap 0.26); in release it wraps and the reader ends in an error, which must stay an
/// exit 2 naming the file. The input is the fuzzer's, kept as found.
#[test]
fn fuzz_findings_an_overlong_mcap_chunk_is_bad_input() {
    let p = Path::new(ROOT).join("tests/data/fuzz_mcap_chunk_overflow.mcap");
    let o = cobble(&["info", p.to_str().unwrap()], Path::new(ROOT));
    assert_bad_input(&o, &["info"], "fuzz_mcap_chunk_overflow.mcap", false);
}

/// Found by fuzzing (fuzz/run.sh, parquet target): a data page whose variable-length integer
/// runs over 10 bytes makes the parquet crate assert inside its decoder; the Parquet reader
/// catches that panic (`cobble::catch_foreign`) and reports a corrupt file, exit 2.
#[test]
fn fuzz_findings_a_corrupt_parquet_page_is_bad_input() {
    let p = Path::new(ROOT).join("tests/data/fuzz_parquet_vlq.parquet");
    let o = cobble(&["info", p.to_str().unwrap()], Path::new(ROOT));
    assert_bad_input(&o, &["info"], "fuzz_parquet_vlq.parquet", false);
    assert!(String::from_utf8_lossy(&o.stderr).contains("decoder gave up"));
}

/// Found by fuzzing (fuzz/run.sh ci in a fresh clone, mcap target): a chunk naming an unknown
/// compression (`l\n4`). Exit 2, the compression quoted on the same line.
#[test]
fn fuzz_findings_an_unknown_mcap_compression_is_bad_input() {
    let p = Path::new(ROOT).join("tests/data/fuzz_mcap_compression.mcap");
    let o = cobble(&["info", p.to_str().unwrap()], Path::new(ROOT));
    assert_bad_input(&o, &["info"], "fuzz_mcap_compression.mcap", false);
    // the library's message itself is one line (the decoder quoted the file's bytes)
    let e = cobble::ingest::read_trial(&p, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(!e.contains('\n') && e.contains("compression"), "{e}");
}
