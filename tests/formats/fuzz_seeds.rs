//! Every seed `fuzz/run.sh` gives the fuzz targets, run once through the targets' own contract
//! (fuzz/fuzz_targets/common.rs, included here): a reader returns a trial whose samples are
//! all finite or a one-line error, and never panics. This is the replay `.ci/run` used to build
//! the instrumented targets for (`fuzz/run.sh replay`); the exploratory budgets stay manual
//! (fuzz/README.md), and `.ci/run` checks that the targets still build.

#[path = "../../fuzz/fuzz_targets/common.rs"]
mod fuzz_common;

use crate::common;

/// The first `n` bytes of a fixture (run.sh seeds the fuzzer with short heads of the long ones).
fn head(rel: &str, n: usize) -> Vec<u8> {
    let mut b = std::fs::read(common::repo(rel)).unwrap();
    b.truncate(n);
    b
}

/// The first `n` lines of a fixture.
fn head_lines(rel: &str, n: usize) -> Vec<u8> {
    let text = std::fs::read_to_string(common::repo(rel)).unwrap();
    let mut out = String::new();
    for l in text.lines().take(n) {
        out.push_str(l);
        out.push('\n');
    }
    out.into_bytes()
}

/// Every file of `dir` (repository-relative) whose name starts with `prefix` and ends with
/// `suffix`.
fn files(dir: &str, prefix: &str, suffix: &str) -> Vec<Vec<u8>> {
    let mut names: Vec<_> = std::fs::read_dir(common::repo(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with(prefix) && n.ends_with(suffix)
        })
        .collect();
    names.sort();
    assert!(!names.is_empty(), "no {prefix}*{suffix} in {dir}");
    names
        .into_iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect()
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(common::repo(rel)).unwrap()
}

#[test]
fn every_fuzz_seed_meets_the_targets_contract() {
    let mut n = 0;
    let csv = [
        head("tests/data/trial_reference.csv", 4000),
        head_lines("trials/demo_two_mode.csv", 40),
        read("tests/data/welch_input.csv"),
    ];
    for s in &csv {
        fuzz_common::read_as("csv", s);
        n += 1;
    }
    let mut parquet = files("tests/data", "pq_", ".parquet");
    parquet.push(read("tests/data/pyarrow_trial.parquet"));
    for s in &parquet {
        fuzz_common::read_as("parquet", s);
        n += 1;
    }
    for s in &files("tests/data", "py_", ".mcap") {
        fuzz_common::read_as("mcap", s);
        n += 1;
    }
    fuzz_common::manifest(&read("trials/trials.toml"));
    n += 1;
    for s in &files("trials/crafts", "", ".toml") {
        fuzz_common::craft(s);
        n += 1;
    }
    let mut tdms = vec![
        read("tests/data/daq/raw_daqmx.tdms"),
        read("tests/data/daq/bad_dtype.tdms"),
    ];
    for f in [
        "nptdms_segmented",
        "raw_interleaved",
        "raw_incremental",
        "raw_bigendian",
    ] {
        tdms.push(head(&format!("tests/data/daq/{f}.tdms"), 3000));
    }
    for s in &tdms {
        fuzz_common::read_as("tdms", s);
        n += 1;
    }
    for f in ["bad_mdf_conversion", "asammdf_transposed"] {
        fuzz_common::read_as("mf4", &read(&format!("tests/data/daq/{f}.mf4")));
        n += 1;
    }
    // the structured seeds (tests/fixtures/structured_seeds.py)
    let structured = files("tests/data/fuzz", "", ".tdms");
    assert!(structured.len() >= 6);
    for s in &structured {
        fuzz_common::read_as("tdms", s);
        n += 1;
    }
    let structured = files("tests/data/fuzz", "", ".mf4");
    assert!(structured.len() >= 6);
    for s in &structured {
        fuzz_common::read_as("mf4", s);
        n += 1;
    }
    assert!(n >= 37, "{n} seeds");
}
