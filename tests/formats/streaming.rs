//! Logs of any length in constant memory (issue 14 point 4): the streamed reader hands out the
//! same samples as a whole-file read, block by block, so the Welch estimate is the same; a bad
//! cell late in a long log is the same one-line error, exit 2, with no output left; metadata a
//! streamed log gives too late is refused rather than misapplied.

use std::io::Write;
use std::process::Command;

use cobble::ingest::stream::{TrialStream, BLOCK_ROWS};
use cobble::ingest::{read_trial, GapPolicy, IngestOptions};
use cobble::spectral::{estimate, ChannelId, Pairs, Welch, WelchConfig};

/// A two-channel CSV of `n` rows at 50 Hz; row `bad` (0-based), if any, holds `oops`; a 3 s gap
/// before row `gap`, if any.
fn long_csv(path: &std::path::Path, n: usize, bad: Option<usize>, gap: Option<usize>) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "# speed_kn: 40").unwrap();
    writeln!(f, "time_s,p_aft [mmWc],acc_cg").unwrap();
    for i in 0..n {
        let t = i as f64 / 50.0
            + if gap.is_some_and(|g| i >= g) {
                3.0
            } else {
                0.0
            };
        let a = (i as f64 * 0.731).sin() + 0.3 * (i as f64 * 0.0123).cos();
        let b = 0.5 * a + (i as f64 * 1.7).sin();
        if Some(i) == bad {
            writeln!(f, "{t},oops,{b}").unwrap();
        } else {
            writeln!(f, "{t},{a},{b}").unwrap();
        }
    }
}

#[test]
fn a_streamed_log_gives_the_whole_file_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.csv");
    let n = 2 * BLOCK_ROWS + 12_345;
    // the gap falls inside the second block
    long_csv(&path, n, None, Some(BLOCK_ROWS + 777));
    let options = IngestOptions {
        gaps: GapPolicy::Split,
        ..Default::default()
    };
    let whole = read_trial(&path, &options).unwrap();
    assert_eq!(whole.n_samples(), n);
    assert_eq!(whole.gaps.len(), 1);
    let mut cfg = WelchConfig::new(50.0);
    cfg.nperseg = 1024;
    let reference = estimate(&whole, &cfg, &Pairs::All).unwrap();

    let mut stream = TrialStream::open(&path, &options).unwrap();
    let ids = ChannelId::of_trial(&stream.head);
    let mut welch = Welch::new(cfg.clone(), ids, &Pairs::All).unwrap();
    let mut blocks = 0;
    while let Some(b) = stream.next_block().unwrap() {
        assert!(b.len() <= BLOCK_ROWS);
        let cols: Vec<&[f64]> = b.columns.iter().map(Vec::as_slice).collect();
        let starts: Vec<usize> = b.gaps.iter().map(|g| g.index).collect();
        welch.push_runs(&cols, b.first, &starts).unwrap();
        blocks += 1;
    }
    assert_eq!(blocks, 3);
    let end = stream.finish().unwrap();
    assert_eq!(end.n_samples, n);
    assert_eq!(end.gaps, whole.gaps);
    assert_eq!(
        end.time_base.fs_hz, whole.fs_hz,
        "the same rate, to the bit"
    );
    assert_eq!(end.metadata.speed_kn, Some(40.0));
    welch.set_fs_hz(end.time_base.fs_hz);
    let streamed = welch.finish().unwrap();
    assert_eq!(streamed.n_segments, reference.n_segments);
    assert_eq!(streamed.values, reference.values, "bit for bit");
}

#[test]
fn a_bad_cell_late_in_a_long_log_is_an_error_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("late.csv");
    let bad = 2 * BLOCK_ROWS + 100;
    long_csv(&path, 2 * BLOCK_ROWS + 5000, Some(bad), None);
    let out = dir.path().join("spectra.csv");
    let run = Command::new(env!("CARGO_BIN_EXE_cobble"))
        .args([
            "spectra",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    // two metadata and header lines, then row `bad` on line bad + 3
    let want = format!("late.csv: line {}, channel 'p_aft'", bad + 3);
    assert!(err.contains(&want), "{err}");
    assert!(!out.exists(), "no output for a refused log");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".cobble-"))
        .collect();
    assert!(leftovers.is_empty(), "temporaries left: {leftovers:?}");
}

#[test]
fn channel_metadata_below_the_data_applies_when_read_whole_and_is_refused_when_streamed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("late_unit.csv");
    std::fs::write(
        &path,
        "time_s,p_aft\n0,1\n0.01,2\n# p_aft.unit: mmWc\n0.02,3\n0.03,4\n",
    )
    .unwrap();
    let whole = read_trial(&path, &IngestOptions::default()).unwrap();
    let p = &whole.channel("p_aft").unwrap().samples;
    assert!(
        (p[0] - 9.80665).abs() < 1e-12,
        "mmWc applied to the whole record: {p:?}"
    );
    let mut stream = TrialStream::open(&path, &IngestOptions::default()).unwrap();
    while stream.next_block().unwrap().is_some() {}
    let e = stream.finish().unwrap_err().to_string();
    assert!(
        e.contains("late_unit.csv") && e.contains("p_aft.unit"),
        "{e}"
    );
    assert!(e.contains("above the header row"), "{e}");
}

/// `cobble report` reads a long log twice, block by block (the first pass gives the length,
/// rate and moments), and its analysis (channel moments, peaks, the SSI modes, f1/f2, comfort)
/// is the one of the whole record analysed in memory, value for value.
#[test]
fn a_streamed_report_gives_the_whole_record_analysis() {
    use cobble::report::analysis::analyse;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.csv");
    long_csv(&path, 2 * BLOCK_ROWS + 12_345, None, None);
    let manifest = dir.path().join("trials.toml");
    std::fs::write(
        &manifest,
        "[[trial]]\nname = \"long\"\npath = \"long.csv\"\n",
    )
    .unwrap();
    let out = dir.path().join("report");
    let status = Command::new(env!("CARGO_BIN_EXE_cobble"))
        .args([
            "report",
            manifest.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let record = &json["trials"][0];
    assert_eq!(record["n_samples"], 2 * BLOCK_ROWS + 12_345);

    let whole = read_trial(&path, &IngestOptions::default()).unwrap();
    let (_, analysis) = analyse(&whole, &WelchConfig::new(whole.fs_hz), None).unwrap();
    let expected = serde_json::to_value(&analysis).unwrap();
    assert!(
        analysis.modal.is_some(),
        "the record is long enough to identify: {:?}",
        analysis.modal_note
    );
    assert!(!analysis.comfort.is_empty(), "acc_cg has comfort figures");
    // bit for bit (serde_json reads floats back exactly: its float_roundtrip feature)
    let mut diffs = Vec::new();
    diff(&record["analysis"], &expected, "", &mut diffs);
    assert!(
        diffs.is_empty(),
        "{} differences: {:?}",
        diffs.len(),
        &diffs[..diffs.len().min(8)]
    );
}

/// The paths where `a` and `b` differ.
fn diff(a: &serde_json::Value, b: &serde_json::Value, at: &str, out: &mut Vec<String>) {
    match (a, b) {
        (serde_json::Value::Number(x), serde_json::Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if x != y {
                out.push(format!("{at}: {x} vs {y}"));
            }
        }
        (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
            if x.len() != y.len() {
                out.push(format!("{at}: {} vs {} keys", x.len(), y.len()));
            }
            for (k, v) in x {
                diff(v, &y[k], &format!("{at}.{k}"), out);
            }
        }
        (serde_json::Value::Array(x), serde_json::Value::Array(y)) => {
            if x.len() != y.len() {
                out.push(format!("{at}: {} vs {} elements", x.len(), y.len()));
            }
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                diff(v, w, &format!("{at}[{i}]"), out);
            }
        }
        _ if a != b => out.push(format!("{at}: {a} vs {b}")),
        _ => {}
    }
}
