//! The data-acquisition formats: TDMS (and MDF4) files written by the real client libraries
//! (nptdms, asammdf) and laid out byte by byte where those cannot write a layout
//! (tests/fixtures/generate_daq.py, each checked with the client's reader) read to the same
//! trial as the equivalent CSV; damaged and unsupported files are one-line errors with exit 2.

use crate::common;

use std::process::Command;

use cobble::ingest::{read_trial, IngestError, IngestOptions};
use cobble::trial::Trial;
use common::{assert_same, data};

fn read(name: &str) -> Result<Trial, IngestError> {
    read_trial(&data(&format!("daq/{name}")), &IngestOptions::default())
}

fn reference() -> Trial {
    read("daq_equivalent.csv").unwrap()
}

/// Everything [`assert_same`] checks, and the units the log states.
fn assert_equivalent(t: &Trial, what: &str) {
    let r = reference();
    assert_same(t, &r, what);
    for (a, b) in t.channels.iter().zip(&r.channels) {
        assert_eq!(a.source_unit, b.source_unit, "{what}: {} unit", a.name);
    }
}

#[test]
fn every_tdms_layout_reads_to_the_equivalent_csv() {
    let r = reference();
    assert_eq!(r.n_samples(), 2000);
    assert_eq!(r.t0_s, 12.5);
    assert_eq!(r.channels.len(), 7);
    for name in [
        "nptdms_segmented.tdms",
        "nptdms_time_channel.tdms",
        "nptdms_scaled.tdms",
        "raw_interleaved.tdms",
        "raw_incremental.tdms",
        "raw_bigendian.tdms",
    ] {
        let t = read(name).unwrap_or_else(|e| panic!("{e}"));
        assert_equivalent(&t, name);
    }
}

#[test]
fn tdms_properties_give_rate_start_units_positions_and_metadata() {
    let t = read("nptdms_segmented.tdms").unwrap();
    assert_eq!(t.fs_hz, 200.0, "1 / wf_increment exactly");
    assert_eq!(t.t0_s, 12.5, "wf_start_offset");
    let m = &t.metadata;
    assert_eq!(m.extra["start_time"], "1992-06-12T10:15:00.250000Z");
    assert_eq!(m.notes.as_deref(), Some("nptdms fixture"), "group property");
    assert!(
        m.extra["ingest_note"].contains("group 'Cushion' of 2"),
        "{:?}",
        m.extra
    );
    let p_bag = t.channel("p_bag").unwrap();
    assert_eq!(p_bag.source_unit.to_string(), "kPa");
    assert_eq!(p_bag.x_m, Some(-15.0));
    // a property added later without a new object list is kept
    let inc = read("raw_incremental.tdms").unwrap();
    assert!(!inc.metadata.extra.contains_key("ingest_note"), "one group");
}

#[test]
fn a_tdms_group_is_chosen_by_name_or_by_its_channels() {
    let path = data("daq/nptdms_segmented.tdms");
    let options = |g: &str| IngestOptions {
        group: Some(g.into()),
        ..Default::default()
    };
    let hk = read_trial(&path, &options("Housekeeping")).unwrap();
    assert_eq!(hk.channel_names(), ["fan_speed", "battery"]);
    assert_eq!(hk.fs_hz, 10.0);
    assert_eq!(hk.n_samples(), 100);
    let e = read_trial(&path, &options("Engine"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("nptdms_segmented.tdms") && e.contains("no group 'Engine'"),
        "{e}"
    );
    assert!(e.contains("groups: Housekeeping, Cushion"), "{e}");
    // a group name for a format without groups is refused, not ignored
    let e = read_trial(&data("daq/daq_equivalent.csv"), &options("Cushion")).unwrap_err();
    assert!(matches!(e, IngestError::NoSuchGroup { .. }), "{e}");
}

/// Runs `cobble info FILE`: (exit code, stderr).
fn info(name: &str) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cobble"))
        .args(["info", data(&format!("daq/{name}")).to_str().unwrap()])
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Asserts `cobble info` refuses each (file, expected text): exit 2, one line naming the file.
fn assert_refused(cases: &[(&str, &str)]) {
    for &(name, want) in cases {
        let (code, err) = info(name);
        assert_eq!(code, Some(2), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: one line: {err}");
        assert!(err.contains(name), "{name}: names the file: {err}");
        assert!(err.contains(want), "{name}: {err}");
    }
}

#[test]
fn damaged_and_unsupported_tdms_are_one_line_errors_with_exit_2() {
    assert_refused(&[
        (
            "bad_truncated.tdms",
            "TDMS segment 2 (byte 59734): the segment claims 28333 bytes after its lead-in but the file has 100; truncated segment",
        ),
        (
            "bad_tag.tdms",
            "TDMS segment 1 (byte 31373): lead-in tag TDSx; expected 'TDSm'",
        ),
        (
            "bad_raw_size.tdms",
            "112008 bytes of raw data is not a whole number of 112000-byte chunks; raw-data size mismatch",
        ),
        (
            "bad_length.tdms",
            "channel 'p_bag' has 1999 samples, expected 2000 as the others",
        ),
        (
            "bad_dtype.tdms",
            "channel /'Cushion'/'acc_bow' has data type 0x99; expected an integer, float, boolean, timestamp or string type",
        ),
        (
            "raw_daqmx.tdms",
            "channel /'Cushion'/'p_aft' holds DAQmx raw data (scaler index 0x00001269); unsupported",
        ),
    ]);
}

#[test]
fn every_mdf4_layout_reads_to_the_equivalent_csv() {
    for name in [
        "asammdf_sorted.mf4",
        "asammdf_deflate.mf4",
        "asammdf_transposed.mf4",
        "mdf_unsorted.mf4",
    ] {
        let t = read(name).unwrap_or_else(|e| panic!("{e}"));
        assert_equivalent(&t, name);
        let m = &t.metadata;
        assert_eq!(
            m.extra["start_time"], "1992-06-12T10:15:00.250000Z",
            "{name}"
        );
        assert_eq!(m.notes.as_deref(), Some("asammdf fixture"), "{name}");
        assert!(
            m.extra["ingest_note"].contains("channel group 'Cushion' of 2"),
            "{name}: {:?}",
            m.extra
        );
    }
}

#[test]
fn an_mdf4_channel_group_is_chosen_by_its_acquisition_name() {
    let options = |g: &str| IngestOptions {
        group: Some(g.into()),
        ..Default::default()
    };
    // sorted: one group per data group; the housekeeping group's battery is in volts, a unit
    // cobble does not convert: carried as asammdf wrote it, in every format
    let hk = read_trial(&data("daq/asammdf_sorted.mf4"), &options("Housekeeping")).unwrap();
    assert_eq!(hk.channel_names(), ["fan_speed", "battery"]);
    let battery = hk.channel("battery").unwrap();
    assert_eq!(battery.unit(), "V");
    assert!(battery.samples.iter().all(|&v| v == 24.0));
    // unsorted: the other group's records, picked out by record id, every tenth sample
    let hk = read_trial(&data("daq/mdf_unsorted.mf4"), &options("Housekeeping")).unwrap();
    let counts = &hk.channel("fan_counts").unwrap().samples;
    assert_eq!(counts.len(), 200);
    assert!(counts
        .iter()
        .enumerate()
        .all(|(i, &c)| c == (10 * i) as f64));
    let e = read_trial(&data("daq/mdf_unsorted.mf4"), &options("Engine"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("groups: Cushion, Housekeeping"), "{e}");
}

#[test]
fn damaged_and_unsupported_mdf4_are_one_line_errors_with_exit_2() {
    assert_refused(&[
        (
            "bad_mdf_truncated.mf4",
            "runs past the end of the 135296-byte file; truncated file",
        ),
        (
            "bad_mdf_block_id.mf4",
            "MDF block at byte 440: block id ##XX; expected ##CN",
        ),
        (
            "bad_mdf_unfinished.mf4",
            "an unfinalised MDF file (the logger did not close it)",
        ),
        (
            "bad_mdf_cycles.mf4",
            "channel group 'Cushion' says 2001 records, the data holds 2000; raw-data size mismatch",
        ),
        (
            "bad_mdf_conversion.mf4",
            "channel 'p_mid' has a conversion of type 3 (algebraic (a formula)); expected identity, linear or rational",
        ),
        ("bad_mdf_invalid.mf4", "sample 7, channel 'p_aft (marked invalid)'"),
        // found by fuzzing (fuzz/run.sh): a data block whose link count's byte size overflowed,
        // in a file (cut from an earlier bad_mdf_invalid.mf4) whose channel block is 4 bytes
        // short, which the reader now refuses first; the link count itself is built in
        // tests/formats/hostile_structure.rs
        (
            "fuzz_mdf_link_count.mf4",
            "MDF block at byte 1864: ##CN block with 68 data bytes and 8 links; expected at least 72 and 8",
        ),
    ]);
}

/// Logs longer than one block (70 000 samples; a streamed reader hands out blocks of about
/// 65 536 rows) come out in several consecutive blocks, each sample the generator's formula of
/// its index (p_aft = (7919 k mod 2001) − 1000, p_fwd = (104729 k mod 1999) − 999, mmWc), and
/// the whole-file read gives the same samples: TDMS segments, MDF4 deflated data blocks and
/// MCAP chunks with two topics interleaved.
#[test]
fn long_logs_stream_block_by_block_with_every_sample() {
    use cobble::ingest::stream::TrialStream;
    let formula = |name: &str, k: i64| -> f64 {
        let counts = match name {
            "p_aft" => (7919 * k) % 2001 - 1000,
            "p_fwd" => (104729 * k) % 1999 - 999,
            other => panic!("unexpected channel {other}"),
        };
        counts as f64 * cobble::units::PA_PER_MMWC
    };
    for name in [
        "long_segmented.tdms",
        "long_deflate.mf4",
        "long_sensors.mcap",
    ] {
        let path = data(&format!("daq/{name}"));
        let mut stream = TrialStream::open(&path, &IngestOptions::default()).unwrap();
        let names: Vec<String> = stream
            .head
            .channels
            .iter()
            .map(|c| c.name.clone())
            .collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(sorted, ["p_aft", "p_fwd"], "{name}");
        let mut columns = vec![Vec::new(); names.len()];
        let (mut blocks, mut next) = (0, 0);
        while let Some(b) = stream.next_block().unwrap() {
            assert_eq!(b.first, next, "{name}: blocks follow each other");
            next += b.len();
            blocks += 1;
            for (all, col) in columns.iter_mut().zip(b.columns) {
                all.extend(col);
            }
        }
        assert!(blocks >= 2, "{name}: {blocks} block(s)");
        let (head, n) = stream.finish_head().unwrap();
        assert_eq!(n, 70_000, "{name}");
        assert!(
            (head.fs_hz - 100.0).abs() < 1e-6,
            "{name}: {} Hz",
            head.fs_hz
        );
        for (c, values) in names.iter().zip(&columns) {
            for (k, &v) in values.iter().enumerate() {
                let want = formula(c, k as i64);
                assert!(
                    (v - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{name}: {c} sample {k}: {v}, expected {want}"
                );
            }
        }
        let whole = read(name).unwrap();
        for (ch, values) in whole.channels.iter().zip(&columns) {
            assert_eq!(&ch.samples, values, "{name}: {}", ch.name);
        }
    }
}

/// Logs as pandas writes them (tests/fixtures/generate_pandas.py): a DatetimeIndex is the time,
/// whether `to_csv` wrote it as text or `to_parquet` as timestamps with or without a zone, its
/// first row kept as `start_time`; a RangeIndex is row numbers, left out; the motion, GPS and
/// fan channels beside the usual seven are read in their units.
#[test]
fn pandas_frames_with_a_datetime_index_read_as_the_daq_log() {
    let reference = reference();
    let check = |t: &Trial, what: &str| {
        assert_eq!(t.n_samples(), reference.n_samples(), "{what}");
        assert!(
            (t.fs_hz - 200.0).abs() < 1e-9 * 200.0,
            "{what}: {}",
            t.fs_hz
        );
        for c in &reference.channels {
            assert_eq!(
                t.channel(&c.name).unwrap().samples,
                c.samples,
                "{what}: {}",
                c.name
            );
        }
        let pitch = t.channel("pitch").unwrap();
        assert_eq!(pitch.source_unit.symbol(), "deg");
        let peak = pitch.samples.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            (peak - 0.4f64.to_radians()).abs() < 1e-3 * 0.4f64.to_radians(),
            "{what}: {peak}"
        );
        assert_eq!(t.channel("gps_speed").unwrap().unit(), "kn");
        assert_eq!(t.channel("fan_rpm").unwrap().unit(), "rpm");
        assert_eq!(t.channel("heave").unwrap().unit(), "m");
    };
    for (name, zone) in [
        ("pandas_datetime.csv", ""),
        ("pandas_datetime_utc.parquet", "Z"),
        ("pandas_datetime_naive.parquet", ""),
    ] {
        let t = read(name).unwrap();
        check(&t, name);
        assert_eq!(t.t0_s, 0.0, "{name}");
        assert_eq!(
            t.metadata.extra["start_time"],
            format!("1992-06-12T10:15:00.250000{zone}"),
            "{name}"
        );
    }
    // the row numbers of a RangeIndex are not time: the rate is given, as for any log without
    let path = data("daq/pandas_range_index.csv");
    let e = read_trial(&path, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no time column") && e.contains("--fs"), "{e}");
    let t = read_trial(
        &path,
        &IngestOptions {
            fs_hz: Some(200.0),
            ..Default::default()
        },
    )
    .unwrap();
    check(&t, "range index");
    assert!(t.metadata.extra["ingest_note"].contains("unnamed first column"));
}

/// A date-and-time column that stops being one names the line and what was found; a bracketed
/// unit on it is refused.
#[test]
fn a_bad_timestamp_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("log.csv");
    let rows = |bad: &str| {
        format!("timestamp,p_aft\n2026-06-12 10:15:00.00,1\n2026-06-12 10:15:00.01,2\n{bad},3\n")
    };
    std::fs::write(&p, rows("2026-06-12 10:15:00.02")).unwrap();
    let t = read_trial(&p, &IngestOptions::default()).unwrap();
    assert!((t.fs_hz - 100.0).abs() < 1e-9);
    std::fs::write(&p, rows("0.02")).unwrap();
    let e = read_trial(&p, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 4") && e.contains("'timestamp'") && e.contains("'0.02'"),
        "{e}"
    );
    std::fs::write(
        &p,
        "time [s],p_aft\n2026-06-12 10:15:00.00,1\n2026-06-12 10:15:00.01,2\n",
    )
    .unwrap();
    let e = read_trial(&p, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("holds dates and times") && e.contains("unit"),
        "{e}"
    );
}
