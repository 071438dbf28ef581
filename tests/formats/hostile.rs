//! Hostile input: every case of issue #11's table as a regression test.
//!
//! Each test makes its files in a fresh sandbox folder (the code below is the script that makes
//! them; the compressed Parquet files come from `tests/fixtures/generate.py`, written by pyarrow),
//! runs the `cobble` binary, and asserts the exit code, that no panic or "internal error" was
//! printed, that an error is one line, that no file of the user's changed (SHA-256 before and
//! after) and that no cobble temporary is left behind.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use sha2::{Digest, Sha256};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A folder of user files, and the cobble runs made in it.
struct Sandbox {
    dir: tempfile::TempDir,
}

/// What a run printed and returned.
struct Run {
    code: Option<i32>,
    stderr: String,
    stdout: String,
}

impl Sandbox {
    fn new() -> Sandbox {
        let s = Sandbox {
            dir: tempfile::tempdir().unwrap(),
        };
        s.write("log.csv", &csv_log(2000, ","));
        for c in ["ses35_bag.toml", "ses35_panel.toml"] {
            std::fs::copy(Path::new(ROOT).join("trials/crafts").join(c), s.path(c)).unwrap();
        }
        s
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join(rel)
    }

    fn write(&self, rel: &str, text: &str) -> PathBuf {
        self.write_bytes(rel, text.as_bytes())
    }

    fn write_bytes(&self, rel: &str, bytes: &[u8]) -> PathBuf {
        let p = self.path(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, bytes).unwrap();
        p
    }

    /// SHA-256 of every regular file below the sandbox.
    fn snapshot(&self) -> BTreeMap<PathBuf, String> {
        let mut out = BTreeMap::new();
        let mut stack = vec![self.dir.path().to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let t = e.file_type().unwrap();
                if t.is_dir() {
                    stack.push(e.path());
                } else if t.is_file() {
                    let h = Sha256::digest(std::fs::read(e.path()).unwrap());
                    let hex: String = h.iter().map(|b| format!("{b:02x}")).collect();
                    out.insert(e.path(), hex);
                }
            }
        }
        out
    }

    /// Temporaries of cobble left anywhere in the sandbox.
    fn temporaries(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        let mut stack = vec![self.dir.path().to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with(".cobble-")
                    && name != ".cobble-files"
                    && name != ".cobble-report"
                {
                    out.push(e.path());
                }
                if e.file_type().unwrap().is_dir() {
                    stack.push(e.path());
                }
            }
        }
        out
    }

    /// Runs cobble in the sandbox; asserts no panic, no internal error, no temporary left, and
    /// that every file present before is unchanged unless it is one of `outputs`.
    fn run_changing(&self, args: &[&str], outputs: &[&str]) -> Run {
        let before = self.snapshot();
        let o: Output = common::cobble()
            .current_dir(self.dir.path())
            .args(args)
            .output()
            .unwrap();
        let r = Run {
            code: o.status.code(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        };
        assert!(
            !r.stderr.contains("panicked") && !r.stderr.contains("internal error"),
            "{args:?}: {}",
            r.stderr
        );
        assert_ne!(
            r.code,
            Some(1),
            "{args:?}: exit 1 is for bugs: {}",
            r.stderr
        );
        assert!(
            r.code.is_some(),
            "{args:?}: killed by a signal: {}",
            r.stderr
        );
        let after = self.snapshot();
        for (p, h) in &before {
            let allowed = outputs.iter().any(|o| p.starts_with(self.path(o)));
            if !allowed {
                assert_eq!(
                    after.get(p),
                    Some(h),
                    "{args:?} changed or removed {}",
                    p.display()
                );
            }
        }
        let left = self.temporaries();
        assert!(left.is_empty(), "{args:?} left {left:?}");
        r
    }

    fn run(&self, args: &[&str]) -> Run {
        self.run_changing(args, &[])
    }

    /// Runs and expects exit 2 with a one-line message containing `needle`.
    fn fails(&self, args: &[&str], needle: &str) -> String {
        let r = self.run(args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        let lines: Vec<&str> = r.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: not one line: {}", r.stderr);
        assert!(lines[0].starts_with("cobble: "), "{}", r.stderr);
        assert!(
            r.stderr.contains(needle),
            "{args:?}: expected '{needle}' in: {}",
            r.stderr
        );
        r.stderr
    }
}

/// A valid CSV log: time_s and three channels, `n` samples at 100 Hz.
fn csv_log(n: usize, delim: &str) -> String {
    let mut s = format!("time_s{d}p_aft{d}p_fwd{d}acc_cg\n", d = delim);
    for i in 0..n {
        let t = i as f64 / 100.0;
        let a = (2.0 * std::f64::consts::PI * 2.0 * t).sin() * 100.0 + (i % 7) as f64;
        let b = (2.0 * std::f64::consts::PI * 5.0 * t).cos() * 50.0 + (i % 5) as f64;
        let c = (2.0 * std::f64::consts::PI * 3.0 * t).sin() + 0.1 * (i % 3) as f64;
        s.push_str(&format!("{t}{d}{a}{d}{b}{d}{c}\n", d = delim));
    }
    s
}

/// A manifest over `log.csv` with extra TOML lines in the entry.
fn manifest(sb: &Sandbox, entry_extra: &str, defaults: &str) -> PathBuf {
    sb.write(
        "m.toml",
        &format!("{defaults}\n[[trial]]\nname = \"a\"\npath = \"log.csv\"\n{entry_extra}\n"),
    )
}

// ---------------------------------------------------------------------------------------------
// 1. outputs never destroy inputs or foreign files

#[test]
fn row01_report_replaces_only_its_own_files() {
    let sb = Sandbox::new();
    manifest(&sb, "", "");
    sb.write("d/report.json", "{}");
    sb.write("d/thesis.tex", "my thesis");
    sb.fails(&["report", "m.toml", "--out", "d"], "not a cobble report");
    // the folder holding the manifest and the logs
    sb.fails(&["report", "m.toml", "--out", "."], "not a cobble report");
    // a real report is replaced; a user's file inside it stops the next run
    let r = sb.run_changing(&["report", "m.toml", "--out", "r"], &["r"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(sb.path("r/index.html").is_file() && sb.path("r/.cobble-report").is_file());
    let r = sb.run_changing(&["report", "m.toml", "--out", "r"], &["r"]);
    assert_eq!(
        r.code,
        Some(0),
        "an earlier report is replaced: {}",
        r.stderr
    );
    sb.write("r/a/notes.txt", "mine");
    sb.fails(
        &["report", "m.toml", "--out", "r"],
        "also holds 1 file(s) cobble did not write (a/notes.txt)",
    );
    assert_eq!(
        std::fs::read_to_string(sb.path("r/a/notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn row01_figure_and_fit_folders_keep_foreign_files() {
    let sb = Sandbox::new();
    sb.write("f/README.md", "my notes");
    let m = Path::new(ROOT).join("trials/trials.toml");
    sb.fails(
        &[
            "figures",
            "chapter2",
            "--manifest",
            m.to_str().unwrap(),
            "--out",
            "f",
        ],
        "was not written by cobble",
    );
    sb.write("fit/fit.json", "mine");
    sb.fails(
        &[
            "fit",
            "log.csv",
            "--craft",
            "ses35_bag.toml",
            "--free",
            "bag.dvc_dpc",
            "--out",
            "fit",
        ],
        "was not written by cobble",
    );
}

#[test]
fn row02_output_may_not_be_an_input() {
    let sb = Sandbox::new();
    sb.fails(&["spectra", "log.csv", "--out", "log.csv"], "is an input");
    std::fs::hard_link(sb.path("log.csv"), sb.path("hard.csv")).unwrap();
    sb.fails(&["spectra", "log.csv", "--out", "hard.csv"], "is an input");
    manifest(&sb, "", "");
    sb.fails(&["spectra", "m.toml#a", "--out", "hard.csv"], "is an input");
    sb.fails(
        &[
            "simulate",
            "--craft",
            "ses35_bag.toml",
            "--trial",
            "log.csv",
            "--out",
            "log.csv",
        ],
        "is an input",
    );
    sb.fails(
        &[
            "synth",
            "--craft",
            "ses35_bag.toml",
            "--duration-s",
            "5",
            "--out",
            "log.csv",
            "--trial",
            "log.csv",
        ],
        "is an input",
    );
}

#[cfg(unix)]
#[test]
fn row03_devices_fifos_and_links_are_never_replaced() {
    let sb = Sandbox::new();
    std::os::unix::fs::symlink("/dev/null", sb.path("null.csv")).unwrap();
    sb.fails(
        &["spectra", "log.csv", "--out", "null.csv"],
        "symbolic link",
    );
    assert!(sb
        .path("null.csv")
        .symlink_metadata()
        .unwrap()
        .file_type()
        .is_symlink());
    std::os::unix::fs::symlink(sb.path("log.csv"), sb.path("link.csv")).unwrap();
    sb.fails(
        &["spectra", "log.csv", "--out", "link.csv"],
        "symbolic link",
    );
    let ok = std::process::Command::new("mkfifo")
        .arg(sb.path("fifo.csv"))
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        sb.fails(
            &["spectra", "log.csv", "--out", "fifo.csv"],
            "not a regular file",
        );
        use std::os::unix::fs::FileTypeExt;
        assert!(sb
            .path("fifo.csv")
            .metadata()
            .unwrap()
            .file_type()
            .is_fifo());
    }
    sb.fails(
        &["spectra", "log.csv", "--out", "/dev/null"],
        "not a regular file",
    );
    sb.fails(
        &["spectra", "log.csv", "--out", "/proc/x.csv"],
        "cannot write in /proc",
    );
}

// ---------------------------------------------------------------------------------------------
// 3. prefilters checked where they are read

#[test]
fn row04_bad_manifest_prefilters() {
    let sb = Sandbox::new();
    for (entry, defaults) in [
        ("prefilter = { order = 0, cutoff_hz = 40 }", ""),
        ("prefilter = { order = 4, cutoff_hz = 0 }", ""),
        ("prefilter = { order = 4, cutoff_hz = -3 }", ""),
        ("prefilter = { order = 4, cutoff_hz = nan }", ""),
        ("", "[defaults]\nprefilter = { order = -1, cutoff_hz = 40 }"),
        (
            "[trial.channels.p_aft]\nprefilter = { order = 4, cutoff_hz = inf }",
            "",
        ),
        ("prefilter = { order = 4, cutoff_hz = 40000 }", ""),
    ] {
        manifest(&sb, entry, defaults);
        let e = sb.fails(&["info", "m.toml#a"], "prefilter");
        assert!(e.contains("m.toml") || e.contains("log.csv"), "{e}");
        sb.fails(
            &[
                "spectra",
                "m.toml#a",
                "--correct-prefilter",
                "--out",
                "s.csv",
            ],
            "prefilter",
        );
        sb.fails(
            &[
                "simulate",
                "--craft",
                "ses35_bag.toml",
                "--trial",
                "m.toml#a",
                "--out",
                "s.csv",
            ],
            "prefilter",
        );
    }
    // a report over a manifest whose one entry is bad still fails that trial, not the batch
    sb.write(
        "m2.toml",
        "[[trial]]\nname = \"a\"\npath = \"log.csv\"\n[[trial]]\nname = \"b\"\npath = \"nolog.csv\"\n",
    );
    let r = sb.run_changing(&["report", "m2.toml", "--out", "r"], &["r"]);
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(r.stderr.contains("trial b failed"), "{}", r.stderr);
}

#[test]
fn row05_prefilter_order_beyond_the_limit() {
    let sb = Sandbox::new();
    let mut text = String::from("# prefilter: order=100, cutoff_hz=40\n");
    text.push_str(&csv_log(1000, ","));
    sb.write("hi.csv", &text);
    sb.fails(
        &["spectra", "hi.csv", "--correct-prefilter", "--out", "s.csv"],
        "metadata 'prefilter' = 'order=100",
    );
    sb.fails(
        &[
            "simulate",
            "--craft",
            "ses35_bag.toml",
            "--trial",
            "hi.csv",
            "--out",
            "s.csv",
        ],
        "N in 1..=12",
    );
    assert!(!sb.path("s.csv").exists());
}

// ---------------------------------------------------------------------------------------------
// 2. sizes bounded before they are allocated

#[test]
fn row06_sizes_from_options_and_crafts() {
    let sb = Sandbox::new();
    for n in ["1000000000000", "18446744073709551615"] {
        sb.fails(
            &["spectra", "log.csv", "--nperseg", n, "--out", "s.csv"],
            "",
        );
    }
    sb.fails(
        &[
            "spectra",
            "log.csv",
            "--nperseg",
            "256",
            "--nfft",
            "100000000000",
            "--out",
            "s.csv",
        ],
        "nfft 100000000000 is above the largest FFT",
    );
    let bag = std::fs::read_to_string(sb.path("ses35_bag.toml")).unwrap();
    for (from, to, needle) in [
        ("n_modes = 24", "n_modes = 1000000", "cushion.n_modes"),
        (
            "n_modes = 24",
            "n_modes = 9223372036854775807",
            "cushion.n_modes",
        ),
        ("n_modes = 24", "n_modes = 5000", "cushion.n_modes"),
    ] {
        sb.write("big.toml", &bag.replace(from, to));
        sb.fails(&["modes", "--craft", "big.toml"], needle);
    }
    let solver = if bag.contains("[solver]") {
        bag.replacen("df_hz = ", "df_hz = 1e-9 #", 1)
    } else {
        format!("{bag}\n[solver]\ndf_hz = 1e-9\n")
    };
    sb.write("fine.toml", &solver);
    sb.fails(&["modes", "--craft", "fine.toml"], "solver.df_hz");
    sb.fails(
        &[
            "synth",
            "--craft",
            "ses35_bag.toml",
            "--set",
            "cushion.n_modes=1000000",
            "--out",
            "x.csv",
        ],
        "cushion.n_modes",
    );
    sb.fails(
        &[
            "simulate",
            "--craft",
            "ses35_bag.toml",
            "--df",
            "1e-9",
            "--out",
            "s.csv",
        ],
        "at most 200000",
    );
    sb.fails(
        &[
            "synth",
            "--craft",
            "ses35_bag.toml",
            "--duration-s",
            "1e12",
            "--out",
            "x.csv",
        ],
        "--duration-s",
    );
}

/// The records of an MCAP file: (offset of the opcode, opcode, body length).
fn mcap_records(b: &[u8]) -> Vec<(usize, u8, u64)> {
    let mut out = Vec::new();
    let mut i = 8;
    while i + 9 <= b.len() {
        let op = b[i];
        let len = u64::from_le_bytes(b[i + 1..i + 9].try_into().unwrap());
        out.push((i, op, len));
        let next = (i as u64 + 9).saturating_add(len);
        if next as usize > b.len() || op == 0x02 {
            break;
        }
        i = next as usize;
    }
    out
}

#[test]
fn row07_mcap_length_fields_are_claims() {
    let sb = Sandbox::new();
    let good = std::fs::read(Path::new(ROOT).join("tests/data/py_samples_zstd.mcap")).unwrap();
    let recs = mcap_records(&good);
    let chunk = recs.iter().find(|r| r.1 == 0x06).expect("a chunk record");
    // the chunk's uncompressed_size: opcode, length, start, end, then uncompressed_size
    let mut huge_chunk = good.clone();
    huge_chunk[chunk.0 + 9 + 16..chunk.0 + 9 + 24].copy_from_slice(&(1u64 << 62).to_le_bytes());
    sb.write_bytes("chunk.mcap", &huge_chunk);
    sb.fails(&["info", "chunk.mcap"], "chunk.mcap");
    for len in [1u64 << 63, 1u64 << 40, 20_500_000_000] {
        let mut b = good.clone();
        let first = recs[0];
        b[first.0 + 1..first.0 + 9].copy_from_slice(&len.to_le_bytes());
        sb.write_bytes("rec.mcap", &b);
        sb.fails(&["info", "rec.mcap"], "rec.mcap");
    }
}

#[test]
fn row08_jobs_are_capped_at_the_trials() {
    let sb = Sandbox::new();
    manifest(&sb, "", "");
    let r = sb.run_changing(
        &["report", "m.toml", "--out", "r", "--jobs", "100000"],
        &["r"],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sb.path("r/report.json")).unwrap()).unwrap();
    assert_eq!(json["provenance"]["settings"]["jobs"], 1);
}

// ---------------------------------------------------------------------------------------------
// 4. interruption leaves nothing behind

#[cfg(unix)]
#[test]
fn row09_signals_remove_temporaries_and_stale_ones_go() {
    let sb = Sandbox::new();
    for sig in ["-INT", "-TERM"] {
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("cobble"))
            .current_dir(sb.path(""))
            .args([
                "synth",
                "--craft",
                "ses35_bag.toml",
                "--duration-s",
                "36000",
                "--out",
                "long.parquet",
            ])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // wait until the temporary exists, then interrupt
        let t0 = std::time::Instant::now();
        while sb.temporaries().is_empty() && t0.elapsed().as_secs() < 60 {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        assert!(!sb.temporaries().is_empty(), "synth made no temporary");
        std::process::Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "{sig}");
        assert!(
            sb.temporaries().is_empty(),
            "{sig}: left {:?}",
            sb.temporaries()
        );
        assert!(!sb.path("long.parquet").exists());
    }
    // a stale temporary of a dead process, older than the run, is removed by the next run
    // that writes in its folder; a user's file of a similar name is not
    let stale = sb.write(&format!(".cobble-{}-Zx9.tmp", u32::MAX - 1), "half");
    let user = sb.write(".cobble-mine.txt", "user");
    let past = std::time::SystemTime::now() - std::time::Duration::from_secs(600);
    for p in [&stale, &user] {
        std::fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(past)
            .unwrap();
    }
    let before = sb.snapshot();
    let out = common::cobble()
        .current_dir(sb.path(""))
        .args(["spectra", "log.csv", "--out", "s.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(!stale.exists(), "stale temporary removed");
    assert_eq!(sb.snapshot().get(&user), before.get(&user));
}

// ---------------------------------------------------------------------------------------------
// 5. names are data

#[test]
fn row10_trial_names_that_are_file_names() {
    let sb = Sandbox::new();
    let long = "x".repeat(5000);
    let mut m = String::new();
    for name in [
        "index.html",
        "report.json",
        "summary.csv",
        long.as_str(),
        "a/../../b",
    ] {
        m.push_str(&format!(
            "[[trial]]\nname = \"{name}\"\npath = \"log.csv\"\n"
        ));
    }
    sb.write("m.toml", &m);
    let r = sb.run_changing(&["report", "m.toml", "--out", "r"], &["r"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sb.path("r/report.json")).unwrap()).unwrap();
    let pages: Vec<String> = json["trials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["page"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(pages.len(), 5);
    for p in &pages {
        assert!(sb.path("r").join(p).join("index.html").is_file(), "{p}");
        assert!(p.len() <= 64 && !p.contains('/'), "{p}");
    }
    assert!(sb.path("r/index.html").is_file() && sb.path("r/summary.csv").is_file());
}

#[test]
fn row11_chapter2_skips_a_missing_channel_and_exits_3() {
    let sb = Sandbox::new();
    // bag_45kn without p_aft: its figures are skipped, the rest of the catalogue's trials are
    // absent from this manifest (skipped too); README.md still written
    let text = csv_log(3000, ",").replace("p_aft", "p_mid");
    sb.write("nopaft.csv", &text);
    sb.write(
        "m.toml",
        "[[trial]]\nname = \"bag_45kn\"\npath = \"nopaft.csv\"\n",
    );
    let r = sb.run_changing(
        &["figures", "chapter2", "--manifest", "m.toml", "--out", "f"],
        &["f"],
    );
    assert_eq!(r.code, Some(3), "{}", r.stderr);
    assert!(r.stderr.contains("p_aft"), "{}", r.stderr);
    assert!(sb.path("f/README.md").is_file());
}

#[test]
fn row12_csv_output_quotes_names() {
    let sb = Sandbox::new();
    let text = csv_log(1200, ",").replacen("p_fwd", "\"p_aft, fore\"", 1);
    sb.write("q.csv", &text);
    let r = sb.run_changing(&["spectra", "q.csv", "--out", "s.csv"], &["s.csv"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let mut rd = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(sb.path("s.csv"))
        .unwrap();
    assert_eq!(rd.headers().unwrap().len(), 9);
    let mut named = 0;
    for rec in rd.records() {
        let rec = rec.unwrap();
        assert_eq!(rec.len(), 9);
        named += usize::from(&rec[0] == "p_aft, fore" || &rec[1] == "p_aft, fore");
    }
    assert!(named > 0);
}

#[test]
fn row13_samples_near_the_f64_limit() {
    let sb = Sandbox::new();
    // line 7 (sample 5) holds 1.7e308 in p_aft
    let lines: Vec<String> = csv_log(1000, ",")
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 6 {
                let cells: Vec<&str> = l.split(',').collect();
                format!("{},1.7e308,{},{}", cells[0], cells[2], cells[3])
            } else {
                l.to_string()
            }
        })
        .collect();
    sb.write("huge.csv", &(lines.join("\n") + "\n"));
    sb.fails(
        &["info", "huge.csv"],
        "huge.csv: line 7, channel 'p_aft': sample 1.7e308 is outside",
    );
    sb.fails(&["spectra", "huge.csv", "--out", "s.csv"], "outside");
    assert!(!sb.path("s.csv").exists());
}

#[test]
fn row14_long_comment_blocks_before_the_header() {
    let sb = Sandbox::new();
    let mut text = String::new();
    while text.len() < 70 * 1024 {
        text.push_str("# a long comment line from the acquisition system, repeated; many times\n");
    }
    text.push_str(&csv_log(1200, ";"));
    sb.write("long.csv", &text);
    let r = sb.run(&["info", "long.csv"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("p_aft"), "{}", r.stdout);
}

#[test]
fn row15_frequencies_and_rates_from_options() {
    let sb = Sandbox::new();
    for fmax in ["NaN", "-1", "0", "inf"] {
        sb.fails(
            &[
                "spectra",
                "log.csv",
                &format!("--fmax={fmax}"),
                "--out",
                "s.csv",
            ],
            "--fmax",
        );
    }
    for fs in ["0", "nan", "-5"] {
        sb.fails(&["info", "log.csv", &format!("--fs={fs}")], "--fs");
    }
    sb.fails(
        &["info", "log.csv", "--fs", "50"],
        "the rate of the time column, 100 Hz",
    );
    assert_eq!(sb.run(&["info", "log.csv", "--fs", "100"]).code, Some(0));
    sb.fails(
        &[
            "figures",
            "overlay",
            "log.csv",
            "--craft",
            "ses35_bag.toml",
            "--fmax=-5",
            "--out",
            "o",
        ],
        "--fmax",
    );
}

#[test]
fn row16_fit_arguments_that_contradict() {
    let sb = Sandbox::new();
    let fit = |extra: &[&str]| {
        let mut a = vec![
            "fit",
            "log.csv",
            "--craft",
            "ses35_bag.toml",
            "--out",
            "fit",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let call = |v: Vec<String>, needle: &str| {
        let a: Vec<&str> = v.iter().map(String::as_str).collect();
        sb.fails(&a, needle);
    };
    call(fit(&["--free", "bag.dvc_dpc,bag.dvc_dpc"]), "named twice");
    call(
        fit(&["--free", "bag.dvc_dpc", "--bound", "nosuch=1:2"]),
        "names no free parameter",
    );
    call(
        fit(&["--free", "bag.dvc_dpc", "--starts", "0"]),
        "--starts 0",
    );
    let mut joint = fit(&["--free", "bag.dvc_dpc", "--joint"]);
    joint.insert(2, "log.csv".into());
    call(joint, "given twice");
    std::fs::hard_link(sb.path("log.csv"), sb.path("same.csv")).unwrap();
    let mut joint = fit(&["--free", "bag.dvc_dpc", "--joint"]);
    joint.insert(2, "same.csv".into());
    call(joint, "given twice");
}

#[test]
fn row17_nan_in_manifests_and_missing_crafts() {
    let sb = Sandbox::new();
    manifest(&sb, "hs_m = nan", "");
    sb.fails(&["info", "m.toml#a"], "hs_m");
    manifest(&sb, "hs_m = -0.35", "");
    sb.fails(&["info", "m.toml#a"], "hs_m");
    manifest(&sb, "speed_kn = inf", "");
    sb.fails(&["info", "m.toml#a"], "speed_kn");
    manifest(&sb, "[trial.channels.p_aft]\nx_m = nan", "");
    sb.fails(&["info", "m.toml#a"], "x_m");
    manifest(&sb, "", "");
    sb.fails(
        &["report", "m.toml", "--craft", "nosuch.toml", "--out", "r"],
        "nosuch.toml",
    );
    assert!(!sb.path("r").exists());
    // the same checks on a log's own metadata
    sb.write("neg.csv", &format!("# hs_m: -0.35\n{}", csv_log(1200, ",")));
    sb.fails(&["info", "neg.csv"], "neg.csv: metadata 'hs_m'");
    sb.fails(
        &[
            "figures",
            "overlay",
            "neg.csv",
            "--craft",
            "ses35_bag.toml",
            "--out",
            "o",
        ],
        "neg.csv",
    );
}

#[test]
fn row18_ambiguous_headers_and_metadata() {
    let sb = Sandbox::new();
    // give every row an extra leading cell so the widths match
    let body: Vec<String> = csv_log(600, ",")
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("t,{l}")
            } else {
                format!("{},{l}", l.split(',').next().unwrap())
            }
        })
        .collect();
    sb.write("tt.csv", &(body.join("\n") + "\n"));
    sb.fails(
        &["info", "tt.csv"],
        "columns 't' and 'time_s' could both be the time column",
    );
    sb.write(
        "eu.csv",
        &csv_log(600, ",").replacen("p_aft", "p_aft []", 1),
    );
    sb.fails(&["info", "eu.csv"], "empty unit brackets");
    sb.write(
        "rk.csv",
        &format!("# speed_kn: 45\n# speed_kn: 40\n{}", csv_log(600, ",")),
    );
    sb.fails(&["info", "rk.csv"], "metadata 'speed_kn' is given twice");
    sb.write(
        "uc.csv",
        &format!(
            "# p_aft.unit: mmWc\n{}",
            csv_log(600, ",").replacen("p_aft", "p_aft [Pa]", 1)
        ),
    );
    sb.fails(&["info", "uc.csv"], "p_aft.unit");
}

/// An MCAP file from the `mcap` crate with one JSON topic and the given message bodies.
fn mcap_file(topic: &str, messages: &[String]) -> Vec<u8> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(&mut buf)
            .unwrap();
        let sid = w.add_schema("s", "jsonschema", b"{}").unwrap();
        let cid = w
            .add_channel(sid, topic, "json", &std::collections::BTreeMap::new())
            .unwrap();
        for (i, m) in messages.iter().enumerate() {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: cid,
                    sequence: i as u32,
                    log_time: i as u64 * 10_000_000,
                    publish_time: i as u64 * 10_000_000,
                },
                m.as_bytes(),
            )
            .unwrap();
        }
        w.finish().unwrap();
    }
    buf.into_inner()
}

#[test]
fn row19_names_in_binary_formats() {
    let sb = Sandbox::new();
    let pq = Path::new(ROOT).join("tests/data/pq_empty_name.parquet");
    let e = sb.fails(&["info", pq.to_str().unwrap()], "has no name");
    assert!(e.contains("pq_empty_name.parquet"), "{e}");
    let msgs: Vec<String> = (0..50)
        .map(|i| format!("{{\"t\": {}, \"value\": {i}}}", i as f64 / 100.0))
        .collect();
    sb.write_bytes("empty_topic.mcap", &mcap_file("/sensors/", &msgs));
    sb.fails(&["info", "empty_topic.mcap"], "topic '/sensors/'");
    let dup: Vec<String> = (0..50)
        .map(|i| {
            format!(
                "{{\"t\": {}, \"p_aft\": 1, \"p_aft\": {i}}}",
                i as f64 / 100.0
            )
        })
        .collect();
    sb.write_bytes("dup.mcap", &mcap_file("/trial/samples", &dup));
    sb.fails(&["info", "dup.mcap"], "key 'p_aft' appears twice");
}

#[test]
fn row20_entry_names_with_hash_or_empty() {
    let sb = Sandbox::new();
    sb.write(
        "m.toml",
        "[[trial]]\nname = \"run#2\"\npath = \"log.csv\"\n",
    );
    let r = sb.run(&["info", "m.toml#run#2"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("run#2"), "{}", r.stdout);
    sb.write("e.toml", "[[trial]]\nname = \"\"\npath = \"log.csv\"\n");
    sb.fails(&["info", "e.toml"], "expected a non-empty name");
}

#[test]
fn row21_every_parquet_codec_reads() {
    let sb = Sandbox::new();
    let data = Path::new(ROOT).join("tests/data");
    let reference = sb.run(&["info", data.join("pq_snappy.parquet").to_str().unwrap()]);
    assert_eq!(reference.code, Some(0), "{}", reference.stderr);
    for codec in ["gzip", "lz4", "brotli", "zstd"] {
        let p = data.join(format!("pq_{codec}.parquet"));
        let r = sb.run(&["info", p.to_str().unwrap()]);
        assert_eq!(r.code, Some(0), "{codec}: {}", r.stderr);
        // the same channels and statistics as the snappy file (the file name differs)
        let strip = |s: &str| {
            s.lines()
                .filter(|l| !l.contains("pq_"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(strip(&r.stdout), strip(&reference.stdout), "{codec}");
    }
}

#[test]
fn row22_user_errors_about_outputs_exit_2_before_computing() {
    let sb = Sandbox::new();
    std::fs::create_dir(sb.path("dir")).unwrap();
    sb.fails(&["spectra", "log.csv", "--out", "dir"], "is a folder");
    sb.fails(
        &[
            "synth",
            "--craft",
            "ses35_bag.toml",
            "--duration-s",
            "3600",
            "--out",
            "x.json",
        ],
        "expected .csv",
    );
    sb.write("file", "mine");
    sb.fails(
        &[
            "fit",
            "log.csv",
            "--craft",
            "ses35_bag.toml",
            "--free",
            "bag.dvc_dpc",
            "--out",
            "file",
        ],
        "not a folder",
    );
    sb.fails(
        &["spectra", "log.csv", "--out", "/proc/cobble/s.csv"],
        "cannot write",
    );
}

#[test]
fn row23_messages_name_the_file() {
    let sb = Sandbox::new();
    sb.write("short.csv", &csv_log(100, ","));
    sb.fails(
        &["spectra", "short.csv", "--out", "s.csv"],
        "short.csv: 100 samples is shorter",
    );
    let bag = std::fs::read_to_string(sb.path("ses35_bag.toml")).unwrap();
    let hs = bag
        .lines()
        .find(|l| l.trim_start().starts_with("hs ") || l.trim_start().starts_with("hs="))
        .expect("the craft has an hs line")
        .to_string();
    sb.write("hs.toml", &bag.replacen(&hs, "hs = 100.0", 1));
    sb.fails(&["modes", "--craft", "hs.toml"], "hs.toml");
    let base = [
        "fit",
        "log.csv",
        "--craft",
        "ses35_bag.toml",
        "--out",
        "fit",
        "--free",
    ];
    let mut a = base.to_vec();
    a.extend(["bag.dvc_dpc", "--band", "12:0.5"]);
    sb.fails(&a, "--band 12:0.5");
    let mut a = base.to_vec();
    a.extend(["bag.dvc_dpc", "--band", "nan:5"]);
    sb.fails(&a, "not a finite number");
    let mut a = base.to_vec();
    a.push("cushion.n_modes");
    sb.fails(&a, "'cushion.n_modes' is a whole number");
}

#[test]
fn row24_mcap_time_errors_name_file_once_and_the_channel() {
    let sb = Sandbox::new();
    let back: Vec<String> = (0..50)
        .map(|i| {
            let t = if i == 20 { 0.1 } else { i as f64 / 100.0 };
            format!("{{\"t\": {t}, \"p_aft\": {i}}}")
        })
        .collect();
    sb.write_bytes("back.mcap", &mcap_file("/trial/samples", &back));
    let e = sb.fails(&["info", "back.mcap"], "topic '/trial/samples' message 20");
    assert_eq!(e.matches("back.mcap").count(), 1, "{e}");
    let one = vec!["{\"t\": 0.0, \"value\": 1}".to_string()];
    sb.write_bytes("one.mcap", &mcap_file("/sensors/p_aft", &one));
    sb.fails(&["info", "one.mcap"], "topic '/sensors/p_aft'");
}

#[test]
fn row25_text_that_is_not_clean_utf8() {
    let sb = Sandbox::new();
    let mut latin1 = b"# notes: caf\xe9\n".to_vec();
    latin1.extend_from_slice(csv_log(600, ",").as_bytes());
    sb.write_bytes("latin1.csv", &latin1);
    sb.fails(
        &["info", "latin1.csv"],
        "latin1.csv: line 1: not UTF-8 text (byte 0xe9)",
    );
    sb.write(
        "quote.csv",
        &csv_log(600, ",").replacen("\n0.5,", "\n\"0.5,", 1),
    );
    sb.fails(&["info", "quote.csv"], "quote.csv");
    let esc = csv_log(600, ",").replacen("\n0.5,", "\n\u{1b}[2J\u{1b}[31mboom,", 1);
    sb.write("esc.csv", &esc);
    let e = sb.fails(&["info", "esc.csv"], "\\u{1b}[2J");
    assert!(!e.contains('\u{1b}'), "raw escape echoed");
    let nl = csv_log(600, ",").replacen("\n0.5,", "\n\"0.\n5\",", 1);
    sb.write("nl.csv", &nl);
    sb.fails(&["info", "nl.csv"], "nl.csv");
}
