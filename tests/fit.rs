//! Calibration by relative transfer functions (issue 6, first part): on a synthetic trial with
//! known truth the rtf fit recovers the bag compliance, β∞ and the pitch inertia within 10 % from
//! starts 30–40 % off, inside its 95 % intervals. (Interval honesty over many seeds is still open.)

use cobble::craft::{set_number, Craft};
use cobble::fit::{fit_rtf, free_params, RtfData};
use cobble::ingest::{read_trial, IngestOptions};
use cobble::model::channels::{craft_channels, map_channels};
use cobble::model::Condition;
use cobble::spectral::{estimate, Pairs, WelchConfig};
use cobble::synth::{synthesise, SynthSpec};
use std::path::PathBuf;

#[test]
fn rtf_fit_recovers_the_bag_parameters() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let base = Craft::load(&root.join("trials/crafts/ses35_bag.toml")).unwrap();
    // truth: a stiffer bag, less bag-volume coupling, lighter in pitch; no seal flutter, so the
    // sea is the only input and T = H_y/H_x exactly
    let mut truth = base.clone();
    for (k, v) in [
        ("bag.dvc_dpc", 6.0e-4),
        ("bag.dvb_dpc", -1.5e-4),
        ("mass.pitch_inertia", 9.0e6),
        ("synth.flutter_area_rms.0", 0.0),
        ("synth.flutter_area_rms.1", 0.0),
    ] {
        truth = set_number(&truth, k, v).unwrap();
    }
    let channels = map_channels(&truth, &craft_channels(&truth)).unwrap();
    let cond = Condition::of_craft(&truth);
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("t.parquet");
    let spec = SynthSpec {
        craft: truth.clone(),
        condition: cond,
        channels: channels.clone(),
        duration_s: 600.0,
        seed: 11,
        extra: vec![],
        name: None,
    };
    synthesise(&spec, &log).unwrap();
    let trial = read_trial(&log, &IngestOptions::default()).unwrap();
    let s = estimate(&trial, &WelchConfig::new(trial.fs_hz), &Pairs::All).unwrap();
    let reference = trial.channel_index("p_aft").unwrap();
    let pairs: Vec<(usize, usize)> = (0..trial.channels.len())
        .filter(|&i| i != reference)
        .map(|i| (reference, i))
        .collect();
    let data = RtfData::new(&s, &pairs, (0.5, 12.0)).unwrap();
    let names: Vec<String> = ["bag.dvc_dpc", "bag.dvb_dpc", "mass.pitch_inertia"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let free = free_params(&base, &names, &[("bag.dvb_dpc".into(), -4e-4, -5e-5)]).unwrap();
    let starts = vec![
        vec![7.109e-4 * 1.3, -1.697e-4 * 1.4, 10.7e6 * 1.4],
        vec![4.5e-4, -0.9e-4, 6.0e6],
    ];
    let r = fit_rtf(&base, cond, &free, &channels, &data, &starts, 2).unwrap();
    for (e, want) in r.parameters.iter().zip([6.0e-4, -1.5e-4, 9.0e6]) {
        assert!(
            (e.value / want - 1.0).abs() < 0.10,
            "{}: {} vs {want}",
            e.path,
            e.value
        );
        assert!(!e.not_identifiable && !e.at_bound, "{}", e.path);
        assert!(
            e.ci95.0 <= want && want <= e.ci95.1,
            "{}: {want} outside {:?}",
            e.path,
            e.ci95
        );
        assert!(e.std_error.is_finite() && e.std_error > 0.0);
    }
    assert_eq!(r.starts_at_best, 2, "both starts reach the same optimum");
    assert!(r.chi2_per_dof.is_finite());
    assert_eq!(r.correlation.len(), 3);
}
