//! Records with gaps (a DAQ restart): refused by default with the gap named; with
//! `--gaps split` the Welch estimate is made over the contiguous runs only, equal to the pooled
//! Welch sums of the runs estimated one by one.

use std::io::Write;
use std::process::Command;

use cobble::ingest::{read_trial, GapPolicy, IngestOptions};
use cobble::spectral::{estimate, CrossSpectra, Pairs, WelchConfig};
use rand::{Rng, SeedableRng};

/// Three runs of 1700, 2300 and 1250 samples at 100 Hz, with 4.0 s and 0.5 s missing between
/// them; two channels.
fn runs() -> Vec<(f64, Vec<[f64; 2]>)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut t0 = 3.0;
    let mut out = Vec::new();
    for (n, gap) in [(1700usize, 4.0), (2300, 0.5), (1250, 0.0)] {
        let rows = (0..n)
            .map(|i| {
                let t = t0 + i as f64 / 100.0;
                let a = (2.0 * std::f64::consts::PI * 2.0 * t).sin() + rng.random::<f64>() - 0.5;
                [a, 0.6 * a + rng.random::<f64>() - 0.5]
            })
            .collect();
        out.push((t0, rows));
        t0 += n as f64 / 100.0 + gap;
    }
    out
}

fn write_csv(path: &std::path::Path, runs: &[(f64, Vec<[f64; 2]>)]) {
    let mut f = std::fs::File::create(path).unwrap();
    writeln!(f, "time_s,p_aft [Pa],acc_cg [m/s^2]").unwrap();
    for (t0, rows) in runs {
        for (i, r) in rows.iter().enumerate() {
            writeln!(f, "{},{:e},{:e}", t0 + i as f64 / 100.0, r[0], r[1]).unwrap();
        }
    }
}

fn split() -> IngestOptions {
    IngestOptions {
        gaps: GapPolicy::Split,
        ..Default::default()
    }
}

#[test]
fn split_spectra_equal_the_pooled_welch_sums_of_the_runs() {
    let dir = tempfile::tempdir().unwrap();
    let all = runs();
    let gapped = dir.path().join("gapped.csv");
    write_csv(&gapped, &all);

    // default: the first gap is an error naming its line and time
    let e = read_trial(&gapped, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 1702: gap of 400 samples at t = 24 s"),
        "{e}"
    );
    assert!(e.contains("--gaps split"), "{e}");

    let trial = read_trial(&gapped, &split()).unwrap();
    assert_eq!(trial.gaps.len(), 2);
    assert_eq!(trial.gaps[0].index, 1700);
    assert_eq!(trial.gaps[1].index, 4000);
    assert!((trial.gaps[0].missing_s - 4.0).abs() < 1e-9);
    assert!(
        (trial.fs_hz - 100.0).abs() < 1e-9,
        "the runs' rate: {}",
        trial.fs_hz
    );
    assert_eq!(trial.runs(), vec![0..1700, 1700..4000, 4000..5250]);

    let mut cfg = WelchConfig::new(100.0);
    cfg.nperseg = 256;
    let joint = estimate(&trial, &cfg, &Pairs::All).unwrap();
    // each run on its own, then pooled by segment count
    let parts: Vec<CrossSpectra> = all
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let p = dir.path().join(format!("run{k}.csv"));
            write_csv(&p, std::slice::from_ref(r));
            estimate(
                &read_trial(&p, &IngestOptions::default()).unwrap(),
                &cfg,
                &Pairs::All,
            )
            .unwrap()
        })
        .collect();
    let pooled = CrossSpectra::pooled(&parts.iter().collect::<Vec<_>>()).unwrap();
    // 1700, 2300, 1250 samples: 12, 16 and 8 segments of 256 with step 128
    assert_eq!(
        parts.iter().map(|p| p.n_segments).collect::<Vec<_>>(),
        [12, 16, 8]
    );
    assert_eq!(joint.n_segments, 36);
    assert_eq!(joint.runs_used, 3);
    assert_eq!(joint.samples_used, pooled.samples_used);
    assert_eq!(
        joint.samples_used,
        (11 * 128 + 256) + (15 * 128 + 256) + (7 * 128 + 256)
    );
    assert!((joint.edof - pooled.edof).abs() < 1e-9 * pooled.edof);
    let mut worst = 0.0f64;
    for (a, b) in joint.values.iter().zip(&pooled.values) {
        let scale = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (x, y) in a.iter().zip(b) {
            worst = worst.max((x - y).norm() / scale);
        }
    }
    assert!(worst < 1e-12, "split vs pooled runs: {worst:e}");

    // the same samples treated as one record (segments across the gaps) differ
    let mut glued = trial.clone();
    glued.gaps.clear();
    let across = estimate(&glued, &cfg, &Pairs::All).unwrap();
    assert_eq!(across.n_segments, 40);
    let d = (across.values[0][10] - joint.values[0][10]).norm() / joint.values[0][10].norm();
    assert!(
        d > 1e-3,
        "segments across the gaps should change the estimate: {d:e}"
    );
}

#[test]
fn spectra_gaps_split_reports_segments_runs_and_duration() {
    let dir = tempfile::tempdir().unwrap();
    let gapped = dir.path().join("gapped.csv");
    write_csv(&gapped, &runs());
    let out = dir.path().join("s.csv");
    let run = |gaps: &str| {
        Command::new(env!("CARGO_BIN_EXE_cobble"))
            .args(["spectra", gapped.to_str().unwrap(), "--nperseg", "256"])
            .args(["--gaps", gaps, "--json", "--out", out.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let refused = run("error");
    assert_eq!(refused.status.code(), Some(2));
    assert!(!out.exists(), "no output for a refused log");
    let ok = run("split");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    assert_eq!(j["estimator"]["n_segments"], 36);
    assert_eq!(j["estimator"]["runs_used"], 3);
    let used = j["estimator"]["duration_used_s"].as_f64().unwrap();
    // 1664 + 2176 + 1152 samples inside segments, of 5250
    assert!((used - 49.92).abs() < 1e-9, "{used}");
    assert_eq!(j["gaps"].as_array().unwrap().len(), 2);
    let err = String::from_utf8_lossy(&ok.stderr);
    assert!(
        err.contains("split at 2 gap(s): 36 segments from 3 of 3 runs"),
        "{err}"
    );
    // the table's metadata carries the same
    let table = std::fs::read_to_string(&out).unwrap();
    assert!(table.contains("# runs_used: 3"), "{}", &table[..400]);
}
