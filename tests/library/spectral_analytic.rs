//! Physical invariants of the Welch engine, independent of scipy.

use crate::common;

use cobble::spectral::{
    estimate, pair_list, Average, ChannelId, Pairs, Scaling, Welch, WelchConfig, Window,
};
use cobble::trial::{Channel, Metadata, Trial};
use cobble::units::{Quantity, Unit};
use common::Gauss;
use num_complex::Complex64;
use std::f64::consts::PI;

fn trial(fs: f64, chans: Vec<(&str, Vec<f64>)>) -> Trial {
    Trial {
        source: "mem".into(),
        fs_hz: fs,
        t0_s: 0.0,
        channels: chans
            .into_iter()
            .map(|(n, s)| Channel {
                name: n.into(),
                quantity: Quantity::Pressure,
                source_unit: Unit::Pa,
                samples: s,
                x_m: None,
                prefilter: None,
            })
            .collect(),
        metadata: Metadata::default(),
        gaps: Vec::new(),
    }
}

#[test]
fn parseval_integral_of_density_is_the_variance() {
    // Broadband (low-passed) noise: ∫PSD df over the one-sided band equals the variance
    // (to the statistical scatter of the estimate, which for 3·10⁵ samples is ≪ 1 %).
    let mut g = Gauss::new(7);
    let e = g.vec(300_000);
    let x: Vec<f64> = e
        .windows(3)
        .map(|w| w[0] + 0.5 * w[1] - 0.25 * w[2])
        .collect();
    let var = {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
    };
    for window in [
        Window::Hann,
        Window::Hamming,
        Window::Boxcar,
        Window::Tukey(0.3),
    ] {
        let mut cfg = WelchConfig::new(100.0);
        cfg.window = window;
        let s = estimate(
            &trial(100.0, vec![("p", x.clone())]),
            &cfg,
            &Pairs::AutoOnly,
        )
        .unwrap();
        let integral: f64 = s.auto(0).iter().sum::<f64>() * cfg.df_hz();
        assert!(
            (integral / var - 1.0).abs() < 0.01,
            "{window:?}: {integral} vs {var}"
        );
    }
}

#[test]
fn sinusoid_amplitude_from_spectrum_scaling() {
    // A sine of amplitude A at a bin centre gives a 'spectrum' peak A²/2 for any window, and the
    // 'density' integrated over the peak gives the mean square A²/2.
    let fs = 100.0;
    let nperseg = 512;
    let f0 = 40.0 * fs / nperseg as f64; // bin 40
    let a = 3.0;
    let x: Vec<f64> = (0..20_000)
        .map(|i| a * (2.0 * PI * f0 * i as f64 / fs).sin())
        .collect();
    for window in [
        Window::Hann,
        Window::Hamming,
        Window::Blackman,
        Window::Boxcar,
    ] {
        let mut cfg = WelchConfig::new(fs);
        cfg.window = window;
        cfg.scaling = Scaling::Spectrum;
        let s = estimate(&trial(fs, vec![("p", x.clone())]), &cfg, &Pairs::AutoOnly).unwrap();
        let p = s.auto(0);
        assert!(
            (p[40] / (a * a / 2.0) - 1.0).abs() < 1e-9,
            "{window:?}: {}",
            p[40]
        );
        cfg.scaling = Scaling::Density;
        let d = estimate(&trial(fs, vec![("p", x.clone())]), &cfg, &Pairs::AutoOnly).unwrap();
        let ms: f64 = d.auto(0)[30..51].iter().sum::<f64>() * cfg.df_hz();
        assert!((ms / (a * a / 2.0) - 1.0).abs() < 1e-6, "{window:?}: {ms}");
    }
}

#[test]
fn white_noise_density_is_two_sigma_squared_over_fs() {
    let mut g = Gauss::new(11);
    let sigma = 0.7;
    let x: Vec<f64> = g.vec(400_000).into_iter().map(|v| sigma * v).collect();
    let s = estimate(
        &trial(100.0, vec![("p", x)]),
        &WelchConfig::new(100.0),
        &Pairs::AutoOnly,
    )
    .unwrap();
    let p = s.auto(0);
    let mean: f64 = p[5..250].iter().sum::<f64>() / 245.0;
    let want = 2.0 * sigma * sigma / 100.0;
    assert!((mean / want - 1.0).abs() < 0.01, "{mean} vs {want}");
    // and the χ² interval of each bin holds the truth about 95 % of the time
    let (lo, hi) = s.psd_interval_factors(0.95);
    let inside = p[5..250]
        .iter()
        .filter(|&&v| v * lo <= want && want <= v * hi)
        .count();
    let frac = inside as f64 / 245.0;
    assert!(frac > 0.90, "coverage {frac}");
}

#[test]
fn h1_recovers_a_known_filter() {
    // y[n] = 0.8 x[n] − 0.5 x[n−2] + noise: H(f) = 0.8 − 0.5 e^{−i4πf/fs}.
    let fs = 100.0;
    let mut g = Gauss::new(3);
    let x = g.vec(200_000);
    let y: Vec<f64> = (0..x.len())
        .map(|n| 0.8 * x[n] - if n >= 2 { 0.5 * x[n - 2] } else { 0.0 } + 0.05 * g.next())
        .collect();
    let s = estimate(
        &trial(fs, vec![("x", x), ("y", y)]),
        &WelchConfig::new(fs),
        &Pairs::All,
    )
    .unwrap();
    let h = s.h1(0, 1).unwrap();
    for (k, &f) in s.freqs_hz.iter().enumerate().skip(2).step_by(16) {
        let want = Complex64::new(0.8, 0.0) - 0.5 * Complex64::from_polar(1.0, -4.0 * PI * f / fs);
        assert!((h[k] - want).norm() < 0.02, "f {f}: {} vs {want}", h[k]);
    }
}

#[test]
fn coherence_of_independent_noise_stays_under_the_significance_level() {
    let mut g = Gauss::new(5);
    let (x, y) = (g.vec(60_000), g.vec(60_000));
    let s = estimate(
        &trial(100.0, vec![("x", x), ("y", y)]),
        &WelchConfig::new(100.0),
        &Pairs::All,
    )
    .unwrap();
    let level = s.coherence_significance(0.05);
    let c = s.coherence(0, 1).unwrap();
    let over =
        c[1..c.len() - 1].iter().filter(|&&v| v > level).count() as f64 / (c.len() - 2) as f64;
    assert!(
        over < 0.10,
        "{:.1} % of bins above the 95 % level",
        over * 100.0
    );
    // Identical and negated inputs are fully coherent.
    let x2 = g.vec(20_000);
    let neg: Vec<f64> = x2.iter().map(|v| -2.0 * v).collect();
    let s = estimate(
        &trial(100.0, vec![("x", x2), ("y", neg)]),
        &WelchConfig::new(100.0),
        &Pairs::All,
    )
    .unwrap();
    assert!(s.coherence(0, 1).unwrap()[1..256]
        .iter()
        .all(|&v| (v - 1.0).abs() < 1e-12));
}

#[test]
fn streaming_in_any_chunk_size_equals_one_shot() {
    let mut g = Gauss::new(9);
    let chans: Vec<Vec<f64>> = (0..3).map(|_| g.vec(7_001)).collect();
    let ids: Vec<ChannelId> = (0..3)
        .map(|i| ChannelId::new(format!("c{i}"), Quantity::Pressure))
        .collect();
    for average in [Average::Mean, Average::Median] {
        let mut cfg = WelchConfig::new(100.0);
        cfg.nperseg = 300;
        cfg.noverlap = Some(120);
        cfg.average = average;
        let mut reference = None;
        for chunk in [7_001, 1, 7, 4096] {
            let mut w = Welch::new(cfg.clone(), ids.clone(), &Pairs::All).unwrap();
            let mut start = 0;
            while start < 7_001 {
                let end = (start + chunk).min(7_001);
                let c: Vec<&[f64]> = chans.iter().map(|v| &v[start..end]).collect();
                w.push(&c).unwrap();
                start = end;
            }
            let s = w.finish().unwrap();
            assert_eq!(s.n_segments, cfg.n_segments(7_001));
            match &reference {
                None => reference = Some(s),
                Some(r) => {
                    for (a, b) in s.values.iter().zip(&r.values) {
                        for (u, v) in a.iter().zip(b) {
                            assert!(
                                (u - v).norm() <= 1e-12 * v.norm().max(1e-300),
                                "chunk {chunk}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn matrix_path_equals_per_pair_path() {
    let mut g = Gauss::new(21);
    let chans: Vec<(&str, Vec<f64>)> =
        vec![("a", g.vec(5000)), ("b", g.vec(5000)), ("c", g.vec(5000))];
    let t = trial(100.0, chans);
    let cfg = WelchConfig::new(100.0);
    let all = estimate(&t, &cfg, &Pairs::All).unwrap();
    assert_eq!(all.pairs, pair_list(3, &Pairs::All));
    for (x, y) in [(0, 1), (2, 0), (1, 2)] {
        let one = estimate(&t, &cfg, &Pairs::Some(vec![(x, y)])).unwrap();
        assert_eq!(one.cross(x, y).unwrap(), all.cross(x, y).unwrap());
        assert_eq!(one.coherence(x, y).unwrap(), all.coherence(x, y).unwrap());
    }
}

#[test]
fn too_short_is_an_error_not_a_guess() {
    let t = trial(100.0, vec![("a", vec![0.0; 100])]);
    let e = estimate(&t, &WelchConfig::new(100.0), &Pairs::All).unwrap_err();
    assert_eq!(
        e.to_string(),
        "mem: 100 samples is shorter than one segment of nperseg = 512; lower --nperseg"
    );
}

#[test]
fn pooled_time_blocks_are_the_whole_estimate() {
    // the blocks share out the whole record's overlapping segments (none lost at a block
    // boundary, none counted twice, whatever the record's length): pooling them (the block
    // jackknife's delete-none case) is the whole estimate
    let mut g = Gauss::new(11);
    let n = 8 * 1024 + 300;
    let (a, b) = (g.vec(n), g.vec(n));
    let y: Vec<f64> = a.iter().zip(&b).map(|(a, b)| 0.5 * a + b).collect();
    let t = trial(100.0, vec![("x", a), ("y", y)]);
    let mut cfg = WelchConfig::new(100.0);
    cfg.nperseg = 256;
    let whole = estimate(&t, &cfg, &Pairs::All).unwrap();
    assert_eq!(whole.n_segments, (n - 256) / 128 + 1);
    let blocks = cobble::spectral::estimate_blocks(&t, &cfg, &Pairs::All, 4).unwrap();
    let counts: Vec<usize> = blocks.iter().map(|s| s.n_segments).collect();
    assert_eq!(counts, [16, 16, 16, 17]);
    let pooled =
        cobble::spectral::CrossSpectra::pooled(&blocks.iter().collect::<Vec<_>>()).unwrap();
    assert_eq!(pooled.n_segments, whole.n_segments);
    for (p, w) in pooled.values.iter().zip(&whole.values) {
        for (u, v) in p.iter().zip(w) {
            assert!((u - v).norm() <= 1e-12 * v.norm().max(1e-300), "{u} vs {v}");
        }
    }
    // leaving a block out pools the other three
    let others = cobble::fit::jackknife::delete_one(&blocks);
    assert_eq!(others.len(), 4);
    assert_eq!(others[0].n_segments, 49);
    // more blocks than segments is an error, not empty blocks
    assert!(cobble::spectral::estimate_blocks(&t, &cfg, &Pairs::All, 70).is_err());
}
