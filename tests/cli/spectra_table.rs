//! The spectra table as a user reads it (issue #16): the optional statistics columns against
//! analytic results, output units, the settings travelling with the table, and the model's
//! table joining the measurement's on (x, y, freq_hz).

use crate::common;

use std::collections::HashMap;
use std::path::Path;

use cobble::table::{read, SpectraRow};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// White noise x (σ = 2 mmWc as p_aft) and y = x delayed by 3 samples (as p_fwd), 100 Hz, and a
/// white acceleration in g.
fn write_log(path: &Path, n: usize) {
    write_log_seeded(path, n, 5)
}

fn write_log_seeded(path: &Path, n: usize, seed: u64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let g = Normal::new(0.0, 1.0).unwrap();
    let x: Vec<f64> = (0..n + 3).map(|_| 2.0 * g.sample(&mut rng)).collect();
    let mut s = String::from("time_s,p_aft [mmWc],p_fwd [mmWc],acc_cg [g]\n");
    for i in 0..n {
        s.push_str(&format!(
            "{},{},{},{}\n",
            i as f64 / 100.0,
            x[i + 3],
            x[i],
            0.1 * g.sample(&mut rng)
        ));
    }
    std::fs::write(path, s).unwrap();
}

fn by_key(rows: &[SpectraRow]) -> HashMap<(String, String, String), &SpectraRow> {
    rows.iter()
        .map(|r| ((r.x.clone(), r.y.clone(), r.freq_hz.to_string()), r))
        .collect()
}

#[test]
fn statistics_columns_hold_what_they_say() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("w.csv");
    write_log(&log, 200_000);
    let out = dir.path().join("s.csv");
    common::cobble()
        .args(["spectra"])
        .arg(&log)
        .args(["--stats", "--nperseg", "256", "--out"])
        .arg(&out)
        .assert()
        .success();
    let rows = read(&out).unwrap();
    let autos: Vec<&SpectraRow> = rows
        .iter()
        .filter(|r| r.x == "p_aft" && r.y == "p_aft" && r.freq_hz > 0.0 && r.freq_hz < 50.0)
        .collect();
    // Welch's ν for Hann at 50 % overlap: 2K/(1 + 2·(1/6)²) ≈ 1.89 K, K = 1561 segments
    let dof = autos[0].dof.unwrap();
    let k = (200_000 - 128) / 128;
    assert!(
        (dof / (2.0 * k as f64 / (1.0 + 2.0 / 36.0)) - 1.0).abs() < 1e-3,
        "{dof}"
    );
    // cross rows carry no interval, but dof, phase and the significance level
    let cross: Vec<&SpectraRow> = rows
        .iter()
        .filter(|r| r.x == "p_aft" && r.y == "p_fwd")
        .collect();
    assert!(cross.iter().all(|r| r.ci_lo.is_none() && r.dof.is_some()));
    // p_fwd(t) = p_aft(t − τ), τ = 3/fs: the phase of conj(P_aft)·P_fwd is −360·f·τ,
    // unwrapped through its wraps (−432° at 40 Hz)
    let tau = 0.03;
    let rev: Vec<&SpectraRow> = rows
        .iter()
        .filter(|r| r.x == "p_aft" && r.y == "p_fwd" && r.freq_hz > 0.0 && r.freq_hz < 45.0)
        .collect();
    for r in &rev {
        let expected = -360.0 * r.freq_hz * tau;
        assert!(
            (r.phase_unwrapped_deg.unwrap() - expected).abs() < 1.0,
            "{} Hz: {} vs {expected}",
            r.freq_hz,
            r.phase_unwrapped_deg.unwrap()
        );
    }
    // the 95 % significance level of the coherence: 1 − 0.05^(1/(n_d − 1)) with the
    // effective number of segments n_d = edof/2
    let nd = dof / 2.0;
    let sig = 1.0 - 0.05f64.powf(1.0 / (nd - 1.0));
    assert!((cross[0].coherence_sig.unwrap() - sig).abs() < 1e-9);
}

#[test]
fn chi2_intervals_cover_the_true_level() {
    // 24 independent white-noise records: the χ² 95 % interval of p_aft's auto-spectrum holds
    // the true level 2σ²/fs (Pa²/Hz) in about 95 % of (record, bin) pairs; bins below 2 Hz,
    // where the per-segment detrend removes power, and the Nyquist bin are left out
    let dir = tempfile::tempdir().unwrap();
    let sigma_pa = 2.0 * 9.80665;
    let truth = 2.0 * sigma_pa * sigma_pa / 100.0;
    let (mut inside, mut total) = (0usize, 0usize);
    for seed in 0..24 {
        let log = dir.path().join(format!("w{seed}.csv"));
        let out = dir.path().join(format!("s{seed}.csv"));
        write_log_seeded(&log, 20_000, 100 + seed);
        common::cobble()
            .arg("spectra")
            .arg(&log)
            .args([
                "--stats",
                "--channels",
                "p_aft",
                "--nperseg",
                "256",
                "--out",
            ])
            .arg(&out)
            .assert()
            .success();
        for r in read(&out).unwrap() {
            if r.freq_hz > 2.0 && r.freq_hz < 50.0 {
                total += 1;
                inside += usize::from(r.ci_lo.unwrap() <= truth && truth <= r.ci_hi.unwrap());
            }
        }
    }
    let cover = inside as f64 / total as f64;
    assert!((0.92..=0.975).contains(&cover), "{cover} of {total}");
}

#[test]
fn output_units_and_settings_travel_with_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("w.csv");
    write_log(&log, 20_000);
    let si = dir.path().join("si.parquet");
    let th = dir.path().join("th.csv");
    common::cobble()
        .arg("spectra")
        .arg(&log)
        .arg("--out")
        .arg(&si)
        .assert()
        .success();
    common::cobble()
        .arg("spectra")
        .arg(&log)
        .args(["--unit", "mmWc", "--unit", "g", "--out"])
        .arg(&th)
        .assert()
        .success();
    let (a, b) = (read(&si).unwrap(), read(&th).unwrap());
    let bk = by_key(&b);
    for r in &a {
        let s = bk[&(r.x.clone(), r.y.clone(), r.freq_hz.to_string())];
        use cobble::units::Unit;
        let f = |n: &str| {
            if n.starts_with('p') {
                Unit::MmWc.to_si_factor()
            } else {
                Unit::G.to_si_factor()
            }
        };
        let scale = f(&r.x) * f(&r.y);
        assert!((s.pxy_abs * scale - r.pxy_abs).abs() <= 1e-12 * r.pxy_abs.max(1e-300));
        let unit = match (r.x.as_str(), r.y.as_str()) {
            ("acc_cg", "acc_cg") => "g^2/Hz",
            ("acc_cg", _) => "g*mmWc/Hz",
            (_, "acc_cg") => "mmWc*g/Hz",
            _ => "mmWc^2/Hz",
        };
        assert_eq!(s.unit, unit);
    }
    // the estimator settings and the trial: Parquet key-value metadata, CSV comment lines
    let file = std::fs::File::open(&si).unwrap();
    let meta = parquet::file::reader::SerializedFileReader::new(file).unwrap();
    let kv = parquet::file::reader::FileReader::metadata(&meta)
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap();
    let get = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
    assert_eq!(get("nperseg").as_deref(), Some("512"));
    assert_eq!(get("window").as_deref(), Some("hann"));
    assert_eq!(get("trial").as_deref(), Some("w"));
    let text = std::fs::read_to_string(&th).unwrap();
    assert!(text.starts_with("# trial: w\n"), "{}", &text[..200]);
    assert!(text.contains("# nperseg: 512\n"));
}

#[test]
fn simulate_like_a_trial_joins_its_spectra() {
    let dir = tempfile::tempdir().unwrap();
    let entry = format!("{ROOT}/trials/trials.toml#bag_45kn");
    let craft = format!("{ROOT}/trials/crafts/ses35_bag.toml");
    let (m, s) = (dir.path().join("model.csv"), dir.path().join("meas.csv"));
    common::cobble()
        .args(["spectra", &entry, "--out"])
        .arg(&s)
        .assert()
        .success();
    common::cobble()
        .args(["simulate", "--craft", &craft, "--like", &entry, "--out"])
        .arg(&m)
        .assert()
        .success();
    let (meas, model) = (read(&s).unwrap(), read(&m).unwrap());
    let mk = by_key(&model);
    let mut joined = 0;
    for r in meas.iter().filter(|r| r.freq_hz > 0.0) {
        let k = (r.x.clone(), r.y.clone(), r.freq_hz.to_string());
        let other = mk
            .get(&k)
            .unwrap_or_else(|| panic!("no model row for {k:?}"));
        assert_eq!(other.unit, r.unit);
        joined += 1;
    }
    assert_eq!(
        joined,
        model.len(),
        "every model row joins one measured row"
    );
    // the pair order is the same too
    let order = |rows: &[SpectraRow]| {
        let mut v: Vec<(String, String)> = Vec::new();
        for r in rows {
            let p = (r.x.clone(), r.y.clone());
            if v.last() != Some(&p) {
                v.push(p);
            }
        }
        v
    };
    assert_eq!(order(&meas), order(&model));
}
