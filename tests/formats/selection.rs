//! Channels left out and renamed as they are read (issue 35): `--exclude`, `--rename` on the
//! command line and `exclude`, `rename` in a manifest's entry and `[defaults]`; a renamed
//! channel's metadata (`OLD.x_m`, `OLD.unit`) follows it, and a left-out channel is never
//! validated.

use crate::common;

/// A CSV as a DAQ writes it: a pressure under the DAQ's name with its position in a comment, a
/// heave channel and a GPS speed whose cells are not all numbers.
fn daq_csv(dir: &std::path::Path) -> std::path::PathBuf {
    let mut s = String::from(
        "# Dev1/ai0.x_m: -12\ntime_s,Dev1/ai0 [mmWc],acc_bow [g],heave [m],gps_status\n",
    );
    for i in 0..400 {
        let t = i as f64 * 0.01;
        let status = if i == 7 { "FIX?" } else { "1" };
        s.push_str(&format!(
            "{t},{},{},{},{status}\n",
            (t * 3.0).sin(),
            0.01 * (t * 5.0).cos(),
            0.02 * t.sin()
        ));
    }
    let p = dir.join("daq.csv");
    std::fs::write(&p, s).unwrap();
    p
}

fn info(args: &[&str]) -> (i32, String, String) {
    let o = common::cobble().arg("info").args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The channel rows of `info`'s table: (name, unit, x).
fn rows(stdout: &str) -> Vec<(String, String, String)> {
    stdout
        .lines()
        .skip_while(|l| !l.starts_with("channel"))
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() >= 4).then(|| (f[0].to_string(), f[1].to_string(), f[3].to_string()))
        })
        .collect()
}

#[test]
fn exclude_and_rename_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = daq_csv(dir.path());
    let log = log.to_str().unwrap();
    // as written, the bad status cell stops the read
    let (code, _, err) = info(&[log]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("gps_status"), "{err}");
    let (code, out, err) = info(&[
        log,
        "--exclude",
        "gps_status,heave",
        "--rename",
        "Dev1/ai0=p_aft",
    ]);
    assert_eq!(code, 0, "{err}");
    let r = rows(&out);
    let names: Vec<&str> = r.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(names, ["p_aft", "acc_bow"], "{out}");
    // the position the log gave under the old name follows the new one
    assert_eq!(r[0].2, "-12", "{out}");
    // the notes travel with the trial (its ingest_note)
    assert!(out.contains("channels renamed: Dev1/ai0 → p_aft"), "{out}");
    assert!(
        out.contains("channels left out as asked: heave, gps_status"),
        "{out}"
    );
    // a rename onto a channel the log has is a duplicate, named
    let (code, _, err) = info(&[log, "--exclude", "gps_status", "--rename", "heave=acc_bow"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("acc_bow"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // a malformed --rename
    let (code, _, err) = info(&[log, "--rename", "Dev1/ai0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("expected OLD=NEW"), "{err}");
}

#[test]
fn exclude_and_rename_in_a_manifest() {
    let dir = tempfile::tempdir().unwrap();
    daq_csv(dir.path());
    let m = dir.path().join("m.toml");
    std::fs::write(
        &m,
        "[defaults]\nexclude = [\"gps_status\", \"not_in_this_log\"]\nrename = { \"Dev1/ai0\" = \"p_fwd\" }\n\n\
         [[trial]]\nname = \"a\"\npath = \"daq.csv\"\nrename = { \"Dev1/ai0\" = \"p_aft\" }\n\n\
         [[trial]]\nname = \"b\"\npath = \"daq.csv\"\nexclude = [\"heave\"]\n",
    )
    .unwrap();
    let entry = |n: &str| format!("{}#{n}", m.display());
    let (code, out, err) = info(&[&entry("a")]);
    assert_eq!(code, 0, "{err}");
    let names: Vec<String> = rows(&out).into_iter().map(|r| r.0).collect();
    // the entry's rename wins over the defaults'; the defaults' exclude applies
    assert_eq!(names, ["p_aft", "acc_bow", "heave"], "{out}");
    let (code, out, err) = info(&[&entry("b")]);
    assert_eq!(code, 0, "{err}");
    let names: Vec<String> = rows(&out).into_iter().map(|r| r.0).collect();
    assert_eq!(names, ["p_fwd", "acc_bow"], "{out}");
    // and the command line adds to the manifest's
    let (code, out, err) = info(&[&entry("a"), "--exclude", "heave"]);
    assert_eq!(code, 0, "{err}");
    let names: Vec<String> = rows(&out).into_iter().map(|r| r.0).collect();
    assert_eq!(names, ["p_aft", "acc_bow"], "{out}");
}

/// Issue 35: `[defaults]` takes every per-trial key. Which wins: the entry, then the log's own
/// metadata, then `[defaults]`; a default `group` is ignored for a log without groups.
#[test]
fn manifest_defaults_take_every_trial_key_under_the_log_and_the_entry() {
    let dir = tempfile::tempdir().unwrap();
    let log = daq_csv(dir.path());
    // a second log that states its own speed
    let text = std::fs::read_to_string(&log).unwrap();
    std::fs::write(
        dir.path().join("own.csv"),
        format!("# speed_kn: 41\n{text}"),
    )
    .unwrap();
    let m = dir.path().join("m.toml");
    std::fs::write(
        &m,
        "[defaults]\nspeed_kn = 30\nhs_m = 0.4\nseal_type = \"bag\"\ngroup = \"Cushion\"\nexclude = [\"gps_status\"]\nextra = { campaign = \"dec26\" }\n\n\
         [[trial]]\nname = \"plain\"\npath = \"daq.csv\"\n\n\
         [[trial]]\nname = \"own\"\npath = \"own.csv\"\n\n\
         [[trial]]\nname = \"entry\"\npath = \"own.csv\"\nspeed_kn = 45\n",
    )
    .unwrap();
    let speed = |name: &str| {
        let (code, out, err) = info(&[&format!("{}#{name}", m.display())]);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(out.contains("seal       bag"), "{out}");
        assert!(out.contains("Hs (est.)  0.4 m"), "{out}");
        assert!(out.contains("campaign") && out.contains("dec26"), "{out}");
        out.lines()
            .find(|l| l.starts_with("speed"))
            .unwrap()
            .split_whitespace()
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_eq!(speed("plain"), "30");
    assert_eq!(speed("own"), "41");
    assert_eq!(speed("entry"), "45");
    // a default that is out of range is refused like an entry's
    std::fs::write(
        &m,
        "[defaults]\nspeed_kn = -3\n\n[[trial]]\nname = \"a\"\npath = \"daq.csv\"\n",
    )
    .unwrap();
    let (code, _, err) = info(&[&format!("{}#a", m.display())]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("[defaults]: speed_kn = -3"), "{err}");
}

/// A Parquet log's channel left out is never decoded: a text status column pyarrow wrote beside
/// the numbers stops the read until it is excluded.
#[test]
fn a_parquet_column_left_out_is_not_decoded() {
    use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
    use std::sync::Arc;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("log.parquet");
    let n = 64;
    let cols: Vec<(&str, ArrayRef)> = vec![
        (
            "time_s",
            Arc::new(Float64Array::from_iter_values(
                (0..n).map(|i| i as f64 * 0.01),
            )),
        ),
        (
            "p_aft",
            Arc::new(Float64Array::from_iter_values(
                (0..n).map(|i| (i % 7) as f64),
            )),
        ),
        (
            "gps_status",
            Arc::new(StringArray::from_iter_values((0..n).map(|i| {
                if i == 5 {
                    "FIX?"
                } else {
                    "1"
                }
            }))),
        ),
    ];
    let batch = RecordBatch::try_from_iter(cols).unwrap();
    let mut w = parquet::arrow::ArrowWriter::try_new(
        std::fs::File::create(&p).unwrap(),
        batch.schema(),
        None,
    )
    .unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let e = cobble::ingest::read_trial(&p, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("gps_status"), "{e}");
    let options = cobble::ingest::IngestOptions {
        select: cobble::ingest::Selection {
            exclude: vec!["gps_status".into()],
            ..Default::default()
        },
        ..Default::default()
    };
    let t = cobble::ingest::read_trial(&p, &options).unwrap();
    assert_eq!(t.channel_names(), ["p_aft"]);
    assert_eq!(t.n_samples(), n);
}
