//! Every reader gives the same trial for the same data; files written by other tools (pyarrow,
//! the Python mcap package) read correctly; cobble's writers round-trip; damage is reported.

use crate::common;

use cobble::ingest::{read_trial, thesis_units, write_trial, IngestError, IngestOptions, Location};
use cobble::trial::{PrefilterSpec, SealType, Trial};
use cobble::units::{Unit, PA_PER_MMWC};
use common::{assert_same, data};

fn read(name: &str) -> Trial {
    read_trial(&data(name), &IngestOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn csv_parquet_and_mcap_of_the_same_trial_agree() {
    let reference = read("trial_reference.csv");
    // What the fixture script wrote: p_aft in mmWc, p_bag in kPa, positions, metadata.
    assert_eq!(
        reference.channel_names(),
        ["acc_bow", "p_fwd", "p_aft", "p_bag"]
    );
    assert_eq!(reference.n_samples(), 2000);
    assert!((reference.fs_hz - 100.0).abs() < 1e-9);
    let p_aft = reference.channel("p_aft").unwrap();
    assert_eq!(p_aft.source_unit, Unit::MmWc);
    assert_eq!(p_aft.unit(), "Pa");
    assert_eq!(p_aft.x_m, Some(-12.0));
    // sample 10: 55 sin(2π·5·0.1) + 20 cos(2π·2·0.1) mmWc
    let t: f64 = 0.1;
    let want = (55.0 * (2.0 * std::f64::consts::PI * 5.0 * t).sin()
        + 20.0 * (2.0 * std::f64::consts::PI * 2.0 * t).cos())
        * PA_PER_MMWC;
    assert!((p_aft.samples[10] - want).abs() < 1e-9);
    let p_bag = reference.channel("p_bag").unwrap();
    assert_eq!(p_bag.source_unit, Unit::KPa);
    assert!((p_bag.samples[10] / p_aft.samples[10] - 1.3).abs() < 1e-9);
    assert_eq!(p_bag.prefilter, Some(PrefilterSpec::THESIS));
    let md = &reference.metadata;
    assert_eq!(md.seal_type, Some(SealType::Bag));
    assert_eq!(md.speed_kn, Some(45.0));
    assert!((md.p0_pa.unwrap() - 470.0 * PA_PER_MMWC).abs() < 1e-9);
    assert_eq!(md.date.as_deref(), Some("1992-06-18"));

    for name in [
        "pyarrow_trial.parquet",
        "py_samples_zstd.mcap",
        "py_samples_none.mcap",
        "py_sensors_lz4.mcap",
    ] {
        let t = read(name);
        if name == "py_sensors_lz4.mcap" {
            // the per-sensor file gives no prefilter record
            let mut r = reference.clone();
            r.channels[3].prefilter = None;
            assert_same(&t, &r, name);
        } else {
            assert_same(&t, &reference, name);
        }
    }
}

#[test]
fn writers_round_trip_in_every_format() {
    let reference = read("trial_reference.csv");
    let dir = tempfile::tempdir().unwrap();
    for ext in ["csv", "parquet", "mcap"] {
        let p = dir.path().join(format!("rt.{ext}"));
        write_trial(&reference, &p, &thesis_units).unwrap();
        let back = read_trial(&p, &IngestOptions::default()).unwrap();
        assert_same(&back, &reference, ext);
        assert_eq!(
            back.channel("p_aft").unwrap().source_unit,
            Unit::MmWc,
            "{ext}"
        );
    }
}

#[test]
fn damaged_mcap_is_an_error_never_partial_data() {
    for (name, needle) in [
        ("py_truncated.mcap", "ended in the middle"),
        ("py_bad_crc.mcap", "CRC"),
    ] {
        let e = read_trial(&data(name), &IngestOptions::default()).unwrap_err();
        assert!(matches!(e, IngestError::Mcap { .. }), "{name}: {e}");
        let msg = e.to_string();
        assert!(msg.contains(name) && msg.contains(needle), "{msg}");
        assert!(!msg.contains('\n'));
    }
    // Garbage with an .mcap name, and an empty file.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("junk.mcap");
    std::fs::write(&p, b"not an mcap file at all").unwrap();
    assert!(matches!(
        read_trial(&p, &IngestOptions::default()),
        Err(IngestError::Mcap { .. })
    ));
    std::fs::write(&p, b"").unwrap();
    assert!(read_trial(&p, &IngestOptions::default()).is_err());
}

/// Writes `text` to a temporary CSV and reads it.
fn csv(text: &str) -> Result<Trial, IngestError> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("log.csv");
    std::fs::write(&p, text).unwrap();
    read_trial(&p, &IngestOptions::default())
}

#[test]
fn csv_delimiters_comments_and_units() {
    let t = csv("# craft: x\ntime_s\tp_aft [kPa]\tacc_cg [g]\n0\t1\t1\n0.01\t2\t0\n# a comment mid-file\n0.02\t3\t0\n").unwrap();
    assert_eq!(
        t.channel("p_aft").unwrap().samples,
        vec![1000.0, 2000.0, 3000.0]
    );
    assert_eq!(t.channel("acc_cg").unwrap().samples[0], 9.80665);
    assert_eq!(t.metadata.craft.as_deref(), Some("x"));
    let t = csv("t,p_fwd\n0,1\n0.5,2\n").unwrap();
    assert!((t.fs_hz - 2.0).abs() < 1e-12);
}

/// A DAQ log carries channels cobble has no conversion for (GPS speed in knots, fan rpm, a
/// temperature): they are read as given, their spectra in their own units; common pressure and
/// acceleration units convert; a pressure channel logged in g is read with a note.
#[test]
fn units_cobble_does_not_convert_are_carried_as_given() {
    let t = csv(
        "time_s,p_aft [psi],acc_bow [ft/s^2],gps_speed [kn],fan_rpm [rpm],oil [degC],p_mid [g]\n\
                 0,1,1,40.5,1500,60,0.1\n0.01,2,2,40.6,1510,60,0.2\n0.02,1,1,40.4,1490,60,0.1\n",
    )
    .unwrap();
    let psi = 4.448_221_615_260_5 / (0.0254f64 * 0.0254); // lbf/in^2 from the pound-force
    assert!((t.channel("p_aft").unwrap().samples[1] - 2.0 * psi).abs() < 1e-6);
    assert!((t.channel("acc_bow").unwrap().samples[0] - 0.3048).abs() < 1e-15);
    let gps = t.channel("gps_speed").unwrap();
    assert_eq!(gps.samples, vec![40.5, 40.6, 40.4], "kept as logged");
    assert_eq!((gps.unit(), gps.source_unit.symbol()), ("kn", "kn"));
    assert_eq!(t.channel("fan_rpm").unwrap().unit(), "rpm");
    let note = &t.metadata.extra["ingest_note"];
    assert!(
        note.contains("channel 'p_mid' is in g, an acceleration, though its name says pressure"),
        "{note}"
    );
    // the spectra of a given-unit channel are in its own unit
    let ids = cobble::spectral::ChannelId::of_trial(&t);
    assert_eq!(ids[2].unit, "kn");
    assert_eq!(
        cobble::units::pair_unit(&ids[2].unit, &ids[3].unit, true),
        "kn*rpm/Hz"
    );
    // written back and read again, the given units survive
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("back.csv");
    write_trial(&t, &out, &cobble::ingest::si_units).unwrap();
    let back = read_trial(&out, &IngestOptions::default()).unwrap();
    assert_eq!(back.channel("gps_speed").unwrap().unit(), "kn");
    assert_eq!(back.channel("gps_speed").unwrap().samples, gps.samples);
}

/// A sensor position the log gives and the manifest contradicts is refused, like a unit.
#[test]
fn a_position_the_manifest_contradicts_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("log.csv");
    std::fs::write(&p, "# x_m: p_aft=-12\ntime_s,p_aft\n0,1\n0.01,2\n").unwrap();
    let mut o = IngestOptions::default();
    o.channels.entry("p_aft".into()).or_default().x_m = Some(-11.0);
    let e = read_trial(&p, &o).unwrap_err().to_string();
    assert!(e.contains("log.csv") && e.contains("'p_aft'"), "{e}");
    assert!(e.contains("x_m = -12 m, the manifest -11 m"), "{e}");
    o.channels.get_mut("p_aft").unwrap().x_m = Some(-12.0004);
    assert_eq!(
        read_trial(&p, &o).unwrap().channel("p_aft").unwrap().x_m,
        Some(-12.0004)
    );
}

#[test]
fn every_csv_error_names_file_location_and_channel() {
    let cases: Vec<(&str, &str, Vec<&str>)> = vec![
        ("", "empty", vec!["log.csv", "empty log"]),
        (
            "time_s,p_aft\n",
            "header only",
            vec!["log.csv", "no data rows"],
        ),
        (
            "p_aft,p_fwd\n1,2\n3,4\n",
            "no time",
            vec!["no time column", "p_aft, p_fwd", "--fs"],
        ),
        (
            "time_s,p_aft\n0,1\n0.01,abc\n",
            "non-numeric",
            vec!["line 3", "'p_aft'", "'abc'"],
        ),
        (
            "time_s,p_aft\n0,1\n0.01,NaN\n",
            "nan",
            vec!["line 3", "'p_aft'", "finite"],
        ),
        (
            "time_s,p_aft\n0,1\n0.01,inf\n",
            "inf",
            vec!["line 3", "'p_aft'"],
        ),
        (
            "time_s,p_aft,p_aft\n0,1,1\n0.01,2,2\n",
            "duplicate",
            vec!["'p_aft' appears twice"],
        ),
        (
            "time_s,p_aft\n0,1\n0.02,2\n0.01,3\n",
            "non-monotonic",
            vec!["line 4", "not after"],
        ),
        (
            "time_s,p_aft\n0,1\n0.01,1\n0.02,1\n0.0305,1\n0.04,1\n",
            "non-uniform",
            vec!["line 5", "not uniform", "1 %"],
        ),
        (
            "time_s,p_aft\n0,1\n0.01,1\n0.02,1\n0.05,1\n0.06,1\n",
            "gap",
            vec!["line 5", "gap of 2 samples"],
        ),
        (
            "time_s,p_aft [kn]\n0,1\n0.01,1\n",
            "a modelled channel in a unit cobble does not convert",
            vec![
                "'p_aft'",
                "unit 'kn' is not one cobble converts",
                "pressure",
                "psi",
                "--exclude",
            ],
        ),
        (
            "time_s,p_aft [a very long unit text]\n0,1\n0.01,1\n",
            "text that cannot be a unit",
            vec!["'p_aft'", "unknown unit 'a very long unit text'"],
        ),
        (
            "time_s,p_aft\n0,1\n0.01,1,7\n",
            "ragged",
            vec!["line 3", "expected 2 cells", "found 3"],
        ),
        ("time_s,p_aft\n0,1\n", "one sample", vec!["1 sample(s)"]),
        (
            "# speed_kn: fast\ntime_s,p_aft\n0,1\n0.01,1\n",
            "bad metadata",
            vec!["'speed_kn'", "'fast'"],
        ),
    ];
    for (text, what, needles) in cases {
        let e = csv(text).expect_err(what);
        let msg = e.to_string();
        assert!(!msg.contains('\n'), "{what}: one line: {msg}");
        assert!(msg.contains("log.csv"), "{what}: names the file: {msg}");
        for n in needles {
            assert!(msg.contains(n), "{what}: '{n}' not in: {msg}");
        }
    }
}

#[test]
fn a_log_without_time_reads_with_a_given_rate() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("notime.csv");
    std::fs::write(&p, "p_aft,p_fwd\n1,2\n3,4\n5,6\n").unwrap();
    let t = read_trial(
        &p,
        &IngestOptions {
            fs_hz: Some(100.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(t.fs_hz, 100.0);
    assert_eq!(t.n_samples(), 3);
}

#[test]
fn parquet_errors_name_sample_and_channel() {
    // A NaN in a Parquet column, written with cobble's writer from a doctored trial.
    let mut t = read("trial_reference.csv");
    t.channels[1].samples[17] = f64::NAN;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nan.parquet");
    write_trial(&t, &p, &thesis_units).unwrap();
    let e = read_trial(&p, &IngestOptions::default()).unwrap_err();
    assert!(
        matches!(&e, IngestError::NonFinite { location: Location::Sample(17), channel, .. } if channel == "p_fwd"),
        "{e}"
    );
    // Not Parquet at all.
    let q = dir.path().join("junk.parquet");
    std::fs::write(&q, b"PAR1 nonsense").unwrap();
    let e = read_trial(&q, &IngestOptions::default()).unwrap_err();
    assert!(matches!(e, IngestError::Parquet { .. }), "{e}");
}

#[test]
fn mcap_errors_name_topic_and_message() {
    let mut t = read("trial_reference.csv");
    t.channels[0].samples[5] = f64::INFINITY;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("inf.mcap");
    // JSON has no infinity: the writer emits `inf`, which is not JSON, and the reader says so.
    write_trial(&t, &p, &thesis_units).unwrap();
    let e = read_trial(&p, &IngestOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("/trial/samples") && msg.contains("message 5"),
        "{msg}"
    );
}
