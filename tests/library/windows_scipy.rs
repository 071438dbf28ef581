//! Every window cobble names equals scipy.signal.get_window (periodic, as scipy's spectral
//! functions take it) at the fixture's lengths, and passes scipy's window-correction check: a
//! 300 Hz sine of amplitude 20 sampled at 10 kHz gives a 'spectrum' peak of A²/2 (exactly for
//! the cosine sums, to the window's own image leakage, below 1e-3, for the others) and a
//! 'density' whose integral is A²/2 (to 1e-3 in the rms).

use crate::common;

use cobble::spectral::{estimate, Pairs, Scaling, WelchConfig, Window};
use cobble::trial::{Channel, Metadata, Trial};
use cobble::units::{Quantity, Unit};
use std::f64::consts::PI;

#[test]
fn every_window_equals_scipy_get_window() {
    let fixture = common::json("windows_scipy.json");
    let cases = fixture["cases"].as_array().unwrap();
    let mut names = std::collections::BTreeSet::new();
    for c in cases {
        let name = c["window"].as_str().unwrap();
        let n = c["n"].as_u64().unwrap() as usize;
        let want = common::floats(&c["w"]);
        let w: Window = name.parse().unwrap_or_else(|e| panic!("{name}: {e}"));
        let got = w.periodic(n);
        assert_eq!(got.len(), n, "{name} {n}");
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            assert!(
                (a - b).abs() < 1e-12,
                "{name} n={n} [{i}]: {a} vs scipy {b}"
            );
        }
        // the name cobble writes parses back to the same window
        assert_eq!(w.to_string().parse::<Window>(), Ok(w), "{name}");
        names.insert(name.split(':').next().unwrap().to_string());
    }
    for family in [
        "bartlett",
        "flattop",
        "kaiser",
        "gaussian",
        "cosine",
        "nuttall",
        "blackmanharris",
        "parzen",
        "bohman",
        "triang",
    ] {
        assert!(names.contains(family), "{family} not in the fixture");
    }
}

fn sine_trial(a: f64, f0: f64, fs: f64) -> Trial {
    Trial {
        source: "sine".into(),
        fs_hz: fs,
        t0_s: 0.0,
        channels: vec![Channel {
            name: "p".into(),
            quantity: Quantity::Pressure,
            source_unit: Unit::Pa,
            samples: (0..fs as usize)
                .map(|i| a * (2.0 * PI * f0 * i as f64 / fs).sin())
                .collect(),
            x_m: None,
            prefilter: None,
        }],
        metadata: Metadata::default(),
        gaps: Vec::new(),
    }
}

#[test]
fn window_correction_of_spectrum_and_density_as_scipy_checks_it() {
    let (a, fs, f0) = (20.0, 1e4, 300.0);
    let nperseg = (fs / 10.0) as usize;
    let bin = (f0 * nperseg as f64 / fs) as usize;
    let trial = sine_trial(a, f0, fs);
    for name in [
        "hann",
        "hamming",
        "blackman",
        "boxcar",
        "tukey:0.1",
        "bartlett",
        "triang",
        "flattop",
        "nuttall",
        "blackmanharris",
        "kaiser:8.6",
        "gaussian:100",
        "cosine",
        "parzen",
        "bohman",
    ] {
        let mut cfg = WelchConfig::new(fs);
        cfg.window = name.parse().unwrap();
        cfg.nperseg = nperseg;
        cfg.scaling = Scaling::Spectrum;
        let spec = estimate(&trial, &cfg, &Pairs::AutoOnly).unwrap().auto(0);
        let peak = spec[bin];
        // A²/2 exactly for the cosine sums, whose transforms vanish at whole bins; any other
        // window also lets in the sine's negative-frequency image at its transform 2·bin out:
        // the peak is A²/2·|1 − W(2 bin)/W(0)|² (W: the DFT of the window over the segment)
        let w = cfg.window.periodic(nperseg);
        let dft = |m: usize| -> (f64, f64) {
            w.iter().enumerate().fold((0.0, 0.0), |(re, im), (n, &v)| {
                let ph = -2.0 * PI * (m * n) as f64 / nperseg as f64;
                (re + v * ph.cos(), im + v * ph.sin())
            })
        };
        let (w0, _) = dft(0);
        let (wr, wi) = dft(2 * bin);
        let want = a * a / 2.0 * ((1.0 - wr / w0).powi(2) + (wi / w0).powi(2));
        assert!(
            (want / (a * a / 2.0) - 1.0).abs() < 1e-3,
            "{name}: image leakage {want}"
        );
        assert!(
            (peak / want - 1.0).abs() < 1e-9,
            "{name}: 'spectrum' peak {peak}, want {want}"
        );
        cfg.scaling = Scaling::Density;
        let dens = estimate(&trial, &cfg, &Pairs::AutoOnly).unwrap().auto(0);
        let df = cfg.df_hz();
        let integral: f64 = dens.windows(2).map(|p| 0.5 * (p[0] + p[1]) * df).sum();
        let rms = integral.sqrt();
        assert!(
            (rms / (a / 2f64.sqrt()) - 1.0).abs() < 1e-3,
            "{name}: rms from the density {rms}, want {}",
            a / 2f64.sqrt()
        );
    }
}

#[test]
fn parametric_windows_need_and_check_their_parameter() {
    for (text, want) in [
        ("kaiser", "kaiser:BETA"),
        ("gaussian", "gaussian:STD"),
        ("kaiser:-1", "beta of at least 0"),
        ("gaussian:0", "above 0"),
        ("tukey:1.5", "from 0 to 1"),
        ("kaiser:x", "expected"),
    ] {
        let e = text.parse::<Window>().unwrap_err();
        assert!(e.contains(want), "{text}: {e}");
    }
    assert_eq!("Kaiser=5".parse::<Window>(), Ok(Window::Kaiser(5.0)));
    let e = "hanning2".parse::<Window>().unwrap_err();
    assert!(e.contains("flattop") && e.contains("gaussian:STD"), "{e}");
}
