//! polars interop (cargo feature `polars`): DataFrame round trips and reading through polars
//! gives the same trial as cobble's own readers.
#![cfg(feature = "polars")]

use crate::common;

use cobble::frame;
use cobble::ingest::{read_trial, IngestOptions};
use common::data;

#[test]
fn trial_frame_round_trip() {
    let t = read_trial(&data("trial_reference.csv"), &IngestOptions::default()).unwrap();
    let df = frame::trial_to_frame(&t).unwrap();
    assert_eq!(df.height(), 2000);
    assert_eq!(df.width(), 5);
    let back = frame::frame_to_trial(&df, &t.source, &IngestOptions::default()).unwrap();
    assert_eq!(back.channel_names(), t.channel_names());
    for (a, b) in back.channels.iter().zip(&t.channels) {
        assert_eq!(a.samples, b.samples, "{}", a.name);
    }
    assert!((back.fs_hz - t.fs_hz).abs() < 1e-9);
}

#[test]
fn polars_reads_the_pyarrow_file_like_arrow_rs() {
    let p = data("pyarrow_trial.parquet");
    let ours = read_trial(&p, &IngestOptions::default()).unwrap();
    let via_polars = frame::read_trial(&p, &IngestOptions::default()).unwrap();
    for (a, b) in via_polars.channels.iter().zip(&ours.channels) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.source_unit, b.source_unit);
        assert_eq!(a.samples, b.samples);
    }
}

#[test]
fn spectra_frame_round_trip() {
    use cobble::spectral::{estimate, Pairs, WelchConfig};
    let t = read_trial(&data("trial_reference.csv"), &IngestOptions::default()).unwrap();
    let s = estimate(&t, &WelchConfig::new(t.fs_hz), &Pairs::All).unwrap();
    let rows = cobble::table::rows(&s, &s.pairs, None);
    let df = frame::spectra_to_frame(&rows).unwrap();
    assert_eq!(df.height(), rows.len());
    assert_eq!(frame::frame_to_spectra(&df).unwrap(), rows);
}
