//! Welch / csd / coherence parity with scipy.signal (fixture tests/data/welch_scipy.json, made
//! by tests/fixtures/generate.py from tests/data/welch_input.csv): 1e-9 relative to the maximum.

use crate::common;

use cobble::ingest::{read_trial, IngestOptions};
use cobble::spectral::{estimate, Average, Detrend, Pairs, Scaling, WelchConfig, Window};
use common::{data, floats, json, rel_err_of_max};

fn config(case: &serde_json::Value, fs: f64) -> WelchConfig {
    WelchConfig {
        fs_hz: fs,
        window: case["window"].as_str().unwrap().parse::<Window>().unwrap(),
        nperseg: case["nperseg"].as_u64().unwrap() as usize,
        noverlap: case["noverlap"].as_u64().map(|v| v as usize),
        nfft: case["nfft"].as_u64().map(|v| v as usize),
        detrend: case["detrend"]
            .as_str()
            .unwrap()
            .parse::<Detrend>()
            .unwrap(),
        scaling: case["scaling"]
            .as_str()
            .unwrap()
            .parse::<Scaling>()
            .unwrap(),
        average: case["average"]
            .as_str()
            .unwrap()
            .parse::<Average>()
            .unwrap(),
    }
}

#[test]
fn welch_csd_coherence_match_scipy() {
    let fx = json("welch_scipy.json");
    let trial = read_trial(&data("welch_input.csv"), &IngestOptions::default()).unwrap();
    assert_eq!(trial.n_samples(), 3000);
    let fs = fx["fs_hz"].as_f64().unwrap();
    assert!((trial.fs_hz - fs).abs() < 1e-9);
    let mut checked = 0;
    for case in fx["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let cfg = config(case, fs);
        let s = estimate(&trial, &cfg, &Pairs::All).unwrap();
        let f = floats(&case["f_hz"]);
        assert!(
            rel_err_of_max(&s.freqs_hz, &f) < 1e-12,
            "{name}: frequencies"
        );
        for (i, want) in case["auto"].as_array().unwrap().iter().enumerate() {
            let e = rel_err_of_max(&s.auto(i), &floats(want));
            assert!(e < 1e-9, "{name}: Pxx of x{i}: {e:e}");
            checked += 1;
        }
        for c in case["cross"].as_array().unwrap() {
            let (x, y) = (
                c["x"].as_u64().unwrap() as usize,
                c["y"].as_u64().unwrap() as usize,
            );
            let got = s.cross(x, y).unwrap();
            let (re, im) = (floats(&c["re"]), floats(&c["im"]));
            let scale = re
                .iter()
                .zip(&im)
                .fold(0.0f64, |m, (a, b)| m.max(a.hypot(*b)));
            let err = got
                .iter()
                .zip(re.iter().zip(&im))
                .fold(0.0f64, |m, (g, (a, b))| m.max((g.re - a).hypot(g.im - b)));
            assert!(
                err / scale < 1e-9,
                "{name}: Pxy x{x} x{y}: {:e}",
                err / scale
            );
            // The reversed pair is the conjugate.
            let back = s.cross(y, x).unwrap();
            assert!(back.iter().zip(&got).all(|(b, g)| *b == g.conj()));
            if let Some(g) = c.get("coherence") {
                let e = rel_err_of_max(&s.coherence(x, y).unwrap(), &floats(g));
                assert!(e < 1e-9, "{name}: coherence x{x} x{y}: {e:e}");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 8 * 6);
}
