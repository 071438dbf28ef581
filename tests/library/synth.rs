//! Synthetic trials against the model (issue 4): a long record's Welch estimate agrees with the
//! expected recorded spectrum; the recording chain folds what it should; same seed, same bytes;
//! the bundled trials show the thesis's Chapter 2 signatures.

use crate::common;

use cobble::craft::Craft;
use cobble::ingest::{read_trial, IngestOptions, Manifest};
use cobble::model::channels::{craft_channels, map_channels};
use cobble::model::Condition;
use cobble::prefilter::Butterworth;
use cobble::spectral::{chi2_interval_factors, estimate, Pairs, WelchConfig, Window};
use cobble::synth::chain::DiscreteFilter;
use cobble::synth::expected::Expected;
use cobble::synth::{synthesise, SynthSpec};
use common::Gauss;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn spec(craft: &str, duration_s: f64, seed: u64) -> SynthSpec {
    let craft = Craft::load(&root().join(format!("trials/crafts/{craft}.toml"))).unwrap();
    let channels = map_channels(&craft, &craft_channels(&craft)).unwrap();
    SynthSpec {
        engine: Default::default(),
        max_dt_s: None,
        condition: Condition::of_craft(&craft),
        craft,
        channels,
        duration_s,
        seed,
        extra: vec![],
        name: Some("test".into()),
    }
}

/// A one-hour record of the bag craft at 45 kn against the expected recorded spectra:
/// auto-spectra inside their χ² 95 % interval at ≥ 90 % of bins in 0.5–20 Hz, cross-spectrum
/// phases within the Bendat–Piersol error, coherence close to the multi-input model's.
#[test]
fn a_long_record_agrees_with_the_model() {
    let sp = spec("ses35_bag", 3600.0, 7);
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("long.parquet");
    synthesise(&sp, &log).unwrap();
    let trial = read_trial(&log, &IngestOptions::default()).unwrap();
    assert_eq!(trial.n_samples(), 360_000);
    let cfg = WelchConfig::new(100.0);
    let est = estimate(&trial, &cfg, &Pairs::All).unwrap();
    let exp = Expected::new(&sp).unwrap();
    let w = Window::Hann.periodic(cfg.nperseg);
    let idx: Vec<usize> = (0..est.freqs_hz.len())
        .filter(|&k| (0.5..=20.0).contains(&est.freqs_hz[k]))
        .collect();
    let bins: Vec<f64> = idx.iter().map(|&k| est.freqs_hz[k]).collect();
    let (lo, hi) = chi2_interval_factors(est.edof, 0.95);
    let n_d = est.n_effective();
    for (c, ch) in trial.channels.iter().enumerate() {
        let want = exp.welch(c, c, &bins, &w).unwrap();
        let got = est.auto(c);
        let inside = idx
            .iter()
            .zip(&want)
            .filter(|(&k, s)| got[k] * lo <= s.re && s.re <= got[k] * hi)
            .count();
        let frac = inside as f64 / idx.len() as f64;
        assert!(
            frac >= 0.90,
            "{}: {:.1} % of bins inside the χ² interval",
            ch.name,
            frac * 100.0
        );
    }
    for (x, y) in [(5, 3), (5, 6), (5, 0), (3, 2)] {
        let want = exp.welch(x, y, &bins, &w).unwrap();
        let wx = exp.welch(x, x, &bins, &w).unwrap();
        let wy = exp.welch(y, y, &bins, &w).unwrap();
        let got = est.cross(x, y).unwrap();
        let coh = est.coherence(x, y).unwrap();
        let (mut ok_phase, mut n_phase, mut ok_coh) = (0, 0, 0);
        for (i, &k) in idx.iter().enumerate() {
            let g2 = (want[i].norm_sqr() / (wx[i].re * wy[i].re)).min(1.0);
            // Bendat–Piersol: std(phase) ≈ √((1 − γ²)/(2γ² n_d)); test at 2σ where γ² is significant
            if g2 > 0.2 {
                n_phase += 1;
                let sd = ((1.0 - g2) / (2.0 * g2 * n_d)).sqrt();
                let d = (got[k] / want[i]).arg().abs();
                if d <= 2.0 * sd.max(1e-3) {
                    ok_phase += 1;
                }
            }
            let bias = (1.0 - g2).powi(2) / n_d;
            let sd = (2.0f64).sqrt() * g2.sqrt() * (1.0 - g2) / n_d.sqrt() + 1.0 / n_d;
            if (coh[k] - g2 - bias).abs() <= 3.0 * sd {
                ok_coh += 1;
            }
        }
        let (fp, fc) = (
            ok_phase as f64 / n_phase as f64,
            ok_coh as f64 / idx.len() as f64,
        );
        let (nx, ny) = (&trial.channels[x].name, &trial.channels[y].name);
        assert!(
            n_phase > 50 && fp >= 0.90,
            "{nx}/{ny}: phase within 2σ at {:.1} % of {n_phase} bins",
            fp * 100.0
        );
        assert!(
            fc >= 0.90,
            "{nx}/{ny}: coherence within 3σ at {:.1} % of bins",
            fc * 100.0
        );
    }
}

/// For a white-noise channel the recorded 30–50 Hz spectrum is |H|² of the prefilter plus the
/// images folded from above Nyquist, computed analytically.
#[test]
fn the_recording_chain_folds_what_lies_above_nyquist() {
    let fs_int = 1000.0;
    let dec = 10;
    let b = Butterworth::thesis();
    let mut filt = DiscreteFilter::new(Some(&b), 1.0 / fs_int).unwrap();
    let mut g = Gauss::new(42);
    let n_out = 400_000;
    let mut rec = Vec::with_capacity(n_out);
    let mut block = vec![0.0; 10_000];
    while rec.len() < n_out {
        block.iter_mut().for_each(|v| *v = g.next());
        filt.run(&mut block);
        rec.extend(block.iter().step_by(dec));
    }
    rec.truncate(n_out);
    let trial = cobble::trial::Trial {
        source: "white".into(),
        fs_hz: 100.0,
        t0_s: 0.0,
        channels: vec![cobble::trial::Channel {
            name: "white".into(),
            quantity: cobble::units::Quantity::Dimensionless,
            source_unit: cobble::units::Unit::One,
            samples: rec,
            x_m: None,
            prefilter: None,
        }],
        metadata: Default::default(),
        gaps: Vec::new(),
    };
    let est = estimate(&trial, &WelchConfig::new(100.0), &Pairs::AutoOnly).unwrap();
    let (lo, hi) = chi2_interval_factors(est.edof, 0.95);
    let p = est.auto(0);
    let level = 2.0 / fs_int; // one-sided density of unit white noise at 1 kHz
    let mut inside = 0;
    let mut total = 0;
    let mut aliased_share = 0.0f64;
    for (k, &f) in est.freqs_hz.iter().enumerate() {
        if !(30.0..=49.0).contains(&f) {
            continue;
        }
        let direct = b.power_gain(f);
        let mut images = 0.0;
        for m in 1..=5 {
            for fi in [m as f64 * 100.0 - f, m as f64 * 100.0 + f] {
                if fi < fs_int / 2.0 {
                    images += b.power_gain(fi);
                }
            }
        }
        let want = level * (direct + images);
        aliased_share = aliased_share.max(images / (direct + images));
        total += 1;
        if p[k] * lo <= want && want <= p[k] * hi {
            inside += 1;
        }
        // without the images the estimate would be far below at the top of the band
        if f > 45.0 {
            assert!(
                p[k] * lo > level * direct,
                "{f} Hz: folded energy must show"
            );
        }
    }
    assert!(
        aliased_share > 0.4,
        "the band above 45 Hz is dominated by folded energy"
    );
    assert!(
        inside as f64 >= 0.9 * total as f64,
        "{inside} of {total} bins inside"
    );
}

#[test]
fn the_same_seed_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["csv", "parquet"] {
        let (a, b, c) = (
            dir.path().join(format!("a.{ext}")),
            dir.path().join(format!("b.{ext}")),
            dir.path().join(format!("c.{ext}")),
        );
        synthesise(&spec("ses35_panel", 30.0, 5), &a).unwrap();
        synthesise(&spec("ses35_panel", 30.0, 5), &b).unwrap();
        synthesise(&spec("ses35_panel", 30.0, 6), &c).unwrap();
        let (ra, rb, rc) = (
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            std::fs::read(&c).unwrap(),
        );
        assert_eq!(ra, rb, "{ext}: same seed, same bytes");
        assert_ne!(ra, rc, "{ext}: another seed, another record");
        let t = read_trial(&a, &IngestOptions::default()).unwrap();
        assert_eq!(t.n_samples(), 3000);
        assert_eq!(
            t.channel("p_aft").unwrap().source_unit,
            cobble::units::Unit::MmWc
        );
        assert_eq!(t.channel("p_aft").unwrap().x_m, Some(-12.0));
        assert_eq!(t.metadata.extra.get("seed").map(String::as_str), Some("5"));
    }
}

fn band_std(est: &cobble::spectral::CrossSpectra, c: usize, a: f64, b: f64) -> f64 {
    let p = est.auto(c);
    let df = est.config.df_hz();
    (est.freqs_hz
        .iter()
        .zip(&p)
        .filter(|(f, _)| (a..=b).contains(*f))
        .map(|(_, v)| v)
        .sum::<f64>()
        * df)
        .sqrt()
}

/// The bundled Chapter 2 stand-ins, read through the manifest, show the thesis's signatures.
#[test]
fn bundled_trials_show_the_chapter_2_signatures() {
    let m = Manifest::load(&root().join("trials/trials.toml")).unwrap();
    for (name, f1) in [("bag_45kn", 5.0), ("panel_45kn", 6.0)] {
        let t = m.load_trial(name, None).unwrap();
        let est = estimate(&t, &WelchConfig::new(t.fs_hz), &Pairs::All).unwrap();
        let i = |n: &str| t.channel_index(n).unwrap();
        let (aft, fwd, mid) = (i("p_aft"), i("p_fwd"), i("p_mid"));
        // fore/aft ≈ 180° and coherent around the first acoustic mode
        let s = est.cross(aft, fwd).unwrap();
        let g = est.coherence(aft, fwd).unwrap();
        let band: Vec<usize> = (0..s.len())
            .filter(|&k| (est.freqs_hz[k] - f1).abs() <= 0.5)
            .collect();
        let sum: num_complex::Complex64 = band.iter().map(|&k| s[k]).sum();
        let phase = sum.arg().to_degrees().rem_euclid(360.0);
        assert!(
            (phase - 180.0).abs() < 35.0,
            "{name}: fore/aft {phase}° at {f1} Hz"
        );
        let gmax = band.iter().map(|&k| g[k]).fold(0.0, f64::max);
        assert!(gmax > 0.9, "{name}: coherence {gmax} at the acoustic peak");
        // mid-cushion weak at the acoustic mode (a node)
        let (sa, sm, sf) = (
            band_std(&est, aft, f1 - 0.5, f1 + 0.5),
            band_std(&est, mid, f1 - 0.5, f1 + 0.5),
            band_std(&est, fwd, f1 - 0.5, f1 + 0.5),
        );
        assert!(sm / sa.max(sf) < 0.4, "{name}: mid/end {}", sm / sa.max(sf));
        // bow acceleration peaks at the acoustic mode (the strongest peak in 3.5–8 Hz)
        let acc = est.auto(i("acc_bow"));
        let kmax = (0..acc.len())
            .filter(|&k| (3.5..=8.0).contains(&est.freqs_hz[k]))
            .max_by(|&a, &b| acc[a].total_cmp(&acc[b]))
            .unwrap();
        assert!(
            (est.freqs_hz[kmax] - f1).abs() < 0.8,
            "{name}: bow-acc peak {}",
            est.freqs_hz[kmax]
        );
    }
    // the bag trial: heave/uniform peak near 2 Hz, fore/aft in phase there, bag/aft std ≈ 1.3
    let t = m.load_trial("bag_45kn", None).unwrap();
    let est = estimate(&t, &WelchConfig::new(t.fs_hz), &Pairs::All).unwrap();
    let i = |n: &str| t.channel_index(n).unwrap();
    let p = est.auto(i("p_aft"));
    let kmax = (0..p.len())
        .filter(|&k| (1.0..=3.2).contains(&est.freqs_hz[k]))
        .max_by(|&a, &b| p[a].total_cmp(&p[b]))
        .unwrap();
    assert!(
        (1.7..=2.3).contains(&est.freqs_hz[kmax]),
        "heave peak {}",
        est.freqs_hz[kmax]
    );
    let k2 = est.freqs_hz.iter().position(|&f| f >= 2.0).unwrap();
    let ph = est.cross(i("p_aft"), i("p_fwd")).unwrap()[k2]
        .arg()
        .to_degrees();
    assert!(ph.abs() < 20.0, "fore/aft at 2 Hz {ph}");
    assert!(est.coherence(i("p_aft"), i("p_fwd")).unwrap()[k2] > 0.9);
    let std = |n: &str| cobble::spectral::stats::moments(&t.channel(n).unwrap().samples).std;
    let r = std("p_bag") / std("p_aft");
    assert!((1.2..=1.45).contains(&r), "bag/aft std {r}");
    // the calibration entries carry their truth
    let e = m.entry("cal_bag_03").unwrap();
    let truth = e.truth.as_ref().unwrap();
    assert_eq!(truth["bag.dvc_dpc"].as_float(), Some(8.0e-4));
    assert_eq!(
        m.trials
            .iter()
            .filter(|t| t.name.starts_with("cal_"))
            .count(),
        20
    );
}
