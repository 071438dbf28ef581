//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

pub mod calibration;
pub mod guarded;

/// Path of a committed fixture in tests/data.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A committed JSON fixture.
pub fn json(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(data(name)).expect("fixture present");
    serde_json::from_str(&text).expect("fixture is JSON")
}

/// A JSON array of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Largest |a − b| over max |b|: the tolerance measure of the scipy parity tests.
pub fn rel_err_of_max(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "lengths differ");
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 {
        err
    } else {
        err / scale
    }
}

/// Seeded standard normal variates (rand's ChaCha8 and rand_distr's `StandardNormal`, the
/// crate's own dependencies), so tests are deterministic.
pub struct Gauss(rand_chacha::ChaCha8Rng);

impl Gauss {
    pub fn new(seed: u64) -> Gauss {
        Gauss(rand::SeedableRng::seed_from_u64(seed))
    }

    pub fn next(&mut self) -> f64 {
        rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut self.0)
    }

    pub fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

/// Asserts that the structured solve (`Model::solve_at`) equals the dense LU of the assembled
/// wave-forced system at each of `freqs` [Hz], to `tol` relative to the state's largest entry.
pub fn assert_structured_equals_dense(
    m: &cobble::model::Model,
    fz: &cobble::model::Frozen,
    freqs: &[f64],
    tol: f64,
    label: &str,
) {
    let mut ws = m.workspace();
    let mut dense = cobble::model::lu::Solver::new(m.n_unknowns());
    for &f in freqs {
        let w = m.wave(f);
        let hy = m.hulls.coeffs(w.we, m.consts.encounter.u_mps);
        let (f3, f5) = m.hulls.excitation(w.we, w.w0, w.k, w.kx);
        let s = num_complex::Complex64::new(0.0, w.we);
        m.assemble(fz, s, &hy, Some((w, f3, f5)), &mut dense);
        dense.solve().unwrap();
        m.solve_at(fz, f, &mut ws).unwrap();
        let norm = dense.b.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (a, b) in ws.sol.b.iter().zip(&dense.b) {
            assert!(
                (a - b).norm() <= tol * norm,
                "{label} at {f} Hz: {a} vs {b}"
            );
        }
    }
}

/// Path of a file in the repository.
pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Asserts two trials hold the same channels (names, quantities, positions, prefilters, samples to
/// 1e-12 of the largest), rate, start and trial metadata: what every reader must agree on.
pub fn assert_same(a: &cobble::trial::Trial, b: &cobble::trial::Trial, what: &str) {
    assert_eq!(a.channel_names(), b.channel_names(), "{what}: channels");
    assert!((a.fs_hz - b.fs_hz).abs() < 1e-9 * a.fs_hz, "{what}: fs");
    assert!((a.t0_s - b.t0_s).abs() < 1e-12, "{what}: t0");
    for (x, y) in a.channels.iter().zip(&b.channels) {
        assert_eq!(x.quantity, y.quantity, "{what}: {}", x.name);
        assert_eq!(x.x_m, y.x_m, "{what}: {} position", x.name);
        assert_eq!(x.prefilter, y.prefilter, "{what}: {} prefilter", x.name);
        assert_eq!(x.samples.len(), y.samples.len());
        let scale = y.samples.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (u, v) in x.samples.iter().zip(&y.samples) {
            assert!(
                (u - v).abs() <= 1e-12 * scale,
                "{what}: {} {u} vs {v}",
                x.name
            );
        }
    }
    let (ma, mb) = (&a.metadata, &b.metadata);
    assert_eq!(ma.craft, mb.craft, "{what}");
    assert_eq!(ma.seal_type, mb.seal_type, "{what}");
    assert_eq!(ma.speed_kn, mb.speed_kn, "{what}");
    assert_eq!(ma.hs_m, mb.hs_m, "{what}");
    assert!(
        (ma.p0_pa.unwrap() - mb.p0_pa.unwrap()).abs() < 1e-9,
        "{what}"
    );
}

/// A manifest `dir/trials.toml` of the bundled trials `names` (in the bundled manifest's order,
/// paths made absolute) followed by the text `extra` (more `[[trial]]` entries).
pub fn bundled_manifest(dir: &std::path::Path, names: &[&str], extra: &str) -> PathBuf {
    let bundled = std::fs::read_to_string(repo("trials/trials.toml")).unwrap();
    let table: toml::Table = toml::from_str(&bundled).unwrap();
    let mut text = String::from("[defaults]\nprefilter = { order = 4, cutoff_hz = 40.0 }\n");
    for t in table["trial"].as_array().unwrap() {
        let mut t = t.as_table().unwrap().clone();
        if !names.contains(&t["name"].as_str().unwrap()) {
            continue;
        }
        for key in ["path", "craft_file"] {
            if let Some(p) = t.get(key).and_then(|v| v.as_str()) {
                let abs = repo("trials").join(p);
                t.insert(key.into(), toml::Value::String(abs.display().to_string()));
            }
        }
        text.push_str("\n[[trial]]\n");
        text.push_str(
            &toml::to_string(&t)
                .unwrap()
                .replace("[truth]", "[trial.truth]"),
        );
    }
    text.push_str(extra);
    let p = dir.join("trials.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The `cobble` binary built for these tests, as an `assert_cmd` command with the hang guard:
/// a run that has not ended after [`HANG_GUARD`] is killed and fails its test (a guard against
/// a hang, not a timing).
pub fn cobble() -> assert_cmd::Command {
    let mut c = assert_cmd::Command::new(env!("CARGO_BIN_EXE_cobble"));
    c.timeout(HANG_GUARD);
    c
}

/// How long one run of the binary may take before it is taken for a hang: the slowest runs in
/// the suite (a calibrated report over a few trials) take under a minute, the coverage bench's
/// `report --fit` over the bundled set about 3 to 6 minutes.
pub const HANG_GUARD: std::time::Duration = std::time::Duration::from_secs(600);

/// Path of the reference craft `name` (`trials/crafts/NAME.toml`).
pub fn craft_path(name: &str) -> PathBuf {
    repo(&format!("trials/crafts/{name}.toml"))
}

/// The reference craft `name`, loaded.
pub fn craft(name: &str) -> cobble::craft::Craft {
    cobble::craft::Craft::load(&craft_path(name)).unwrap()
}

/// The path of the reference craft `name` as a command-line argument.
pub fn craft_arg(name: &str) -> String {
    craft_path(name).display().to_string()
}

/// The truth `key` of the bundled trial `trial` (its `[trial.truth]` table in
/// trials/trials.toml), if the manifest gives one.
pub fn bundled_truth(trial: &str, key: &str) -> Option<f64> {
    let text = std::fs::read_to_string(repo("trials/trials.toml")).unwrap();
    let m: toml::Value = toml::from_str(&text).unwrap();
    m["trial"]
        .as_array()?
        .iter()
        .find(|t| t["name"].as_str() == Some(trial))
        .and_then(|t| t.get("truth")?.get(key))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
}
