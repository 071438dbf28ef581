//! The Butterworth prefilter against scipy.signal.butter(..., analog=True) + freqs
//! (fixture tests/data/prefilter_scipy.json, made by tests/fixtures/generate.py).

use crate::common;

use cobble::prefilter::Butterworth;
use common::{floats, json, rel_err_of_max};

#[test]
fn butterworth_matches_scipy_to_1e9() {
    let fx = json("prefilter_scipy.json");
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases
        .iter()
        .any(|c| c["name"] == "butter4_lowpass_40hz_analog"));
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let b = Butterworth::new(
            c["order"].as_u64().unwrap() as u32,
            c["cutoff_hz"].as_f64().unwrap(),
        );
        let f = floats(&c["f_hz"]);
        let a = b.denominator();
        assert!(
            rel_err_of_max(&a, &floats(&c["a"])) < 1e-12,
            "{name}: denominator"
        );
        let mut poles: Vec<(f64, f64)> = b.poles().iter().map(|p| (p.re, p.im)).collect();
        let mut want: Vec<(f64, f64)> = floats(&c["poles_re"])
            .into_iter()
            .zip(floats(&c["poles_im"]))
            .collect();
        let key = |p: &(f64, f64)| (p.1 * 1e6).round() as i64;
        poles.sort_by_key(key);
        want.sort_by_key(key);
        for (p, w) in poles.iter().zip(&want) {
            assert!(
                (p.0 - w.0).abs() < 1e-9 * w.0.abs().max(1.0)
                    && (p.1 - w.1).abs() < 1e-9 * w.0.hypot(w.1),
                "{name}: poles"
            );
        }
        let re: Vec<f64> = f.iter().map(|&x| b.response(x).re).collect();
        let im: Vec<f64> = f.iter().map(|&x| b.response(x).im).collect();
        let mag: Vec<f64> = f.iter().map(|&x| b.magnitude(x)).collect();
        let ph: Vec<f64> = f.iter().map(|&x| b.phase(x)).collect();
        let gd: Vec<f64> = f.iter().map(|&x| b.group_delay(x)).collect();
        assert!(
            rel_err_of_max(&re, &floats(&c["h_re"])) < 1e-9,
            "{name}: Re H"
        );
        assert!(
            rel_err_of_max(&im, &floats(&c["h_im"])) < 1e-9,
            "{name}: Im H"
        );
        assert!(
            rel_err_of_max(&mag, &floats(&c["mag"])) < 1e-9,
            "{name}: |H|"
        );
        assert!(
            rel_err_of_max(&ph, &floats(&c["phase_rad"])) < 1e-9,
            "{name}: phase"
        );
        assert!(
            rel_err_of_max(&gd, &floats(&c["group_delay_s"])) < 1e-9,
            "{name}: group delay"
        );
    }
}
