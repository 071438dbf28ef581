//! Mutation fuzz of the CSV and MCAP readers through the binary (issue #11): 300 seeded mutants
//! of each format, including length-field mutations of MCAP records and chunks. Every run of
//! `cobble info MUTANT` must end with exit 0 or 2 (never a panic, an abort or a signal), within
//! 10 s and under 1 GiB of address space (`ulimit -v`: a larger allocation aborts the run,
//! which fails the test). The counts are printed.

use std::path::Path;
use std::time::{Duration, Instant};

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const MUTANTS: usize = 300;

/// Tokens a hostile or broken CSV holds.
const CSV_TOKENS: [&str; 16] = [
    "NaN",
    "inf",
    "-1.7e308",
    "1e309",
    "\"",
    "\"\"",
    "\n",
    "\r\n",
    ",",
    ";",
    "\t",
    "#",
    "\u{1b}[2J",
    "\u{0}",
    "[mmWc]",
    "time_s",
];

fn mutate_csv(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..5) {
        if b.is_empty() {
            break;
        }
        let i = rng.random_range(0..b.len());
        match rng.random_range(0..6) {
            0 => b[i] = rng.random(),
            1 => {
                let t = CSV_TOKENS[rng.random_range(0..CSV_TOKENS.len())].as_bytes();
                b.splice(i..i, t.iter().copied());
            }
            2 => {
                let j = (i + rng.random_range(1..200)).min(b.len());
                b.drain(i..j);
            }
            3 => b.truncate(i),
            4 => {
                // duplicate a run of lines
                let j = (i + rng.random_range(1..400)).min(b.len());
                let chunk = b[i..j].to_vec();
                b.splice(i..i, chunk);
            }
            _ => b[i] = b"0123456789.-e+,"[rng.random_range(0..15)],
        }
    }
    b
}

/// Offsets of the u64 length fields of an MCAP file's records, and of the size fields inside
/// its chunks (uncompressed size, records length).
fn mcap_length_fields(b: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut i = 8;
    while i + 9 <= b.len() {
        let op = b[i];
        let len = u64::from_le_bytes(b[i + 1..i + 9].try_into().unwrap());
        out.push(i + 1);
        if op == 0x06 && i + 9 + 36 <= b.len() {
            out.push(i + 9 + 16); // uncompressed_size
            let clen = u32::from_le_bytes(b[i + 9 + 28..i + 9 + 32].try_into().unwrap()) as usize;
            if i + 9 + 32 + clen + 8 <= b.len() {
                out.push(i + 9 + 32 + clen); // records length
            }
        }
        match (i as u64 + 9).checked_add(len) {
            Some(n) if (n as usize) <= b.len() && op != 0x02 => i = n as usize,
            _ => break,
        }
    }
    out
}

fn mutate_mcap(seed: &[u8], fields: &[usize], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..4) {
        match rng.random_range(0..5) {
            0 | 1 if !fields.is_empty() => {
                let f = fields[rng.random_range(0..fields.len())];
                if f + 8 > b.len() {
                    continue;
                }
                let v: u64 = match rng.random_range(0..5) {
                    0 => 1 << 62,
                    1 => 1 << 40,
                    2 => u64::MAX,
                    3 => 20_500_000_000,
                    _ => rng.random_range(0..1 << 20),
                };
                b[f..f + 8].copy_from_slice(&v.to_le_bytes());
            }
            2 => {
                let i = rng.random_range(0..b.len());
                b[i] ^= 1 << rng.random_range(0..8);
            }
            3 => {
                let i = rng.random_range(8..b.len());
                b.truncate(i);
            }
            _ => {
                let i = rng.random_range(0..b.len());
                let mut junk = vec![0u8; rng.random_range(1..64)];
                rng.fill_bytes(&mut junk);
                b.splice(i..i, junk);
            }
        }
    }
    b
}

#[derive(Default, Debug)]
struct Counts {
    ok: usize,
    bad_input: usize,
    other_exit: usize,
    panics: usize,
    signals: usize,
    slow: usize,
    slowest_s: f64,
}

fn run_all(files: &[std::path::PathBuf]) -> (Counts, Vec<String>) {
    let bin = assert_cmd::cargo::cargo_bin("cobble");
    let mut c = Counts::default();
    let mut failures = Vec::new();
    for f in files {
        let t0 = Instant::now();
        let out = assert_cmd::Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 1048576; exec \"$0\" info \"$1\"")
            .arg(&bin)
            .arg(f)
            .timeout(Duration::from_secs(10))
            .output()
            .unwrap();
        let dt = t0.elapsed().as_secs_f64();
        c.slowest_s = c.slowest_s.max(dt);
        let err = String::from_utf8_lossy(&out.stderr);
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if dt >= 10.0 {
            c.slow += 1;
            failures.push(format!("{name}: over 10 s"));
        }
        if err.contains("panicked") || err.contains("internal error") {
            c.panics += 1;
            failures.push(format!("{name}: {err}"));
        }
        match out.status.code() {
            Some(0) => c.ok += 1,
            Some(2) => {
                c.bad_input += 1;
                if err.lines().count() != 1 {
                    failures.push(format!("{name}: not one line: {err}"));
                }
            }
            Some(k) => {
                c.other_exit += 1;
                failures.push(format!("{name}: exit {k}: {err}"));
            }
            None => {
                c.signals += 1;
                failures.push(format!(
                    "{name}: killed by a signal (abort, or the 1 GiB limit): {err}"
                ));
            }
        }
    }
    (c, failures)
}

fn fuzz(kind: &str, seeds: &[&str], rng_seed: u64) {
    let dir = tempfile::tempdir().unwrap();
    let seeds: Vec<Vec<u8>> = seeds
        .iter()
        .map(|s| std::fs::read(Path::new(ROOT).join(s)).unwrap())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let mut files = Vec::new();
    for k in 0..MUTANTS {
        let seed = &seeds[k % seeds.len()];
        let b = match kind {
            "mcap" => mutate_mcap(seed, &mcap_length_fields(seed), &mut rng),
            "parquet" => mutate_mcap(seed, &[], &mut rng),
            _ => mutate_csv(seed, &mut rng),
        };
        let p = dir.path().join(format!("m{k:03}.{kind}"));
        std::fs::write(&p, b).unwrap();
        files.push(p);
    }
    let (c, failures) = run_all(&files);
    eprintln!("{kind} mutation fuzz, {MUTANTS} mutants: {c:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(c.ok + c.bad_input, MUTANTS);
}

#[test]
fn csv_mutants_never_crash() {
    fuzz("csv", &["tests/data/trial_reference.csv"], 11);
}

#[test]
fn mcap_mutants_never_crash() {
    fuzz(
        "mcap",
        &[
            "tests/data/py_samples_zstd.mcap",
            "tests/data/py_sensors_lz4.mcap",
            "tests/data/py_samples_none.mcap",
        ],
        12,
    );
}

#[test]
fn parquet_mutants_never_crash() {
    // byte flips, truncations and insertions (the page headers' sizes are thrift varints, so
    // flips reach them); the trial's row count is also a claim
    fuzz(
        "parquet",
        &[
            "tests/data/pq_snappy.parquet",
            "tests/data/pq_zstd.parquet",
            "tests/data/pyarrow_trial.parquet",
        ],
        13,
    );
}
