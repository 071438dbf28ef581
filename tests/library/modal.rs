//! Output-only modal identification (cobble::modal, SSI-COV) against the model's own roots:
//! synthetic calm-water records of both reference crafts, driven by the seal flutter alone
//! (broadband, as SSI assumes), identified with the default settings. Issue 13 point 7:
//! natural frequency within 2 %, damping ratio within 20 %.

use crate::common;

use std::path::PathBuf;

use cobble::craft::Craft;
use cobble::ingest::{read_trial, IngestOptions};
use cobble::modal::{identify, SsiConfig};
use cobble::model::channels::{craft_channels, map_channels};
use cobble::model::modes::resonances;
use cobble::model::{Condition, Model};
use cobble::synth::{synthesise, SynthSpec};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The craft file `trials/crafts/<name>.toml` and a synthetic calm-water record of it at its own
/// speed (`duration_s` of seal flutter alone, seeded), read back as a trial; the temporary
/// folder holding the log.
fn calm_trial(
    craft_name: &str,
    duration_s: f64,
    seed: u64,
) -> (Craft, Condition, cobble::trial::Trial, tempfile::TempDir) {
    let craft = Craft::load(&root().join(format!("trials/crafts/{craft_name}.toml"))).unwrap();
    let mut condition = Condition::of_craft(&craft);
    condition.sea.hs = 0.0;
    let spec = SynthSpec {
        engine: Default::default(),
        max_dt_s: None,
        condition,
        channels: map_channels(&craft, &craft_channels(&craft)).unwrap(),
        craft: craft.clone(),
        duration_s,
        seed,
        extra: vec![],
        name: Some("calm".into()),
    };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("calm.parquet");
    synthesise(&spec, &log).unwrap();
    let trial = read_trial(&log, &IngestOptions::default()).unwrap();
    (craft, condition, trial, dir)
}

/// A calm-water record of `craft` at its own speed, identified, beside the model's roots.
fn check(craft_name: &str, duration_s: f64, seed: u64) {
    let (craft, condition, trial, _dir) = calm_trial(craft_name, duration_s, seed);
    let id = identify(&trial, &SsiConfig::default()).unwrap();

    let model = Model::new(&craft, &condition);
    let lin = model.linearise(&craft.solver, None).unwrap();
    let roots = resonances(&model, &model.freeze(&lin), id.f_max_hz);
    let wanted: Vec<_> = roots
        .iter()
        .filter(|r| r.f_d_hz > 1.0 && r.f_n_hz < 0.9 * id.f_max_hz)
        .collect();
    assert!(wanted.len() >= 3, "{craft_name}: roots {roots:?}");
    for r in wanted {
        let m = id
            .modes
            .iter()
            .min_by(|a, b| {
                (a.f_n_hz - r.f_n_hz)
                    .abs()
                    .total_cmp(&(b.f_n_hz - r.f_n_hz).abs())
            })
            .unwrap_or_else(|| panic!("{craft_name}: no mode identified"));
        let df = (m.f_n_hz - r.f_n_hz).abs() / r.f_n_hz;
        let dz = (m.zeta - r.zeta).abs() / r.zeta;
        println!(
            "{craft_name} {}: model {:.3} Hz ζ {:.3}; identified {:.3} ± {:.3} Hz ζ {:.3} ± {:.3}",
            r.dominant,
            r.f_n_hz,
            r.zeta,
            m.f_n_hz,
            m.f_n_se_hz.unwrap_or(f64::NAN),
            m.zeta,
            m.zeta_se.unwrap_or(f64::NAN)
        );
        assert!(
            df < 0.02,
            "{craft_name} {}: frequency off by {:.1} %",
            r.dominant,
            100.0 * df
        );
        assert!(
            dz < 0.20,
            "{craft_name} {}: damping off by {:.0} %",
            r.dominant,
            100.0 * dz
        );
        let se = m.f_n_se_hz.expect("an uncertainty");
        assert!(se > 0.0 && se < 0.05 * r.f_n_hz, "{craft_name}: se {se}");
        assert!(m.notes.is_empty(), "{:?}", m.notes);
        // the odd acoustic mode moves fore and aft in antiphase, the others in phase
        let anti = m.antiphase().expect("p_fwd and p_aft are recorded");
        assert_eq!(
            anti,
            r.dominant == "mode 1",
            "{craft_name} {}: {:?}",
            r.dominant,
            m.fore_aft_phase_deg
        );
    }
}

#[test]
fn the_bag_crafts_modes_are_those_of_the_model() {
    check("ses35_bag", 1800.0, 3);
}

#[test]
fn the_panel_crafts_modes_are_those_of_the_model() {
    check("ses35_panel", 1800.0, 4);
}

/// The report takes f2 from an identified antiphase mode when the record shows one, with the
/// jackknife error, and says so; a wave-driven record without one falls back to the co-spectrum
/// peak with half a bin as its error.
#[test]
fn the_report_takes_f2_from_the_identified_mode_or_says_it_is_a_peak() {
    use cobble::report::analysis::analyse;
    use cobble::spectral::WelchConfig;
    let (_, _, trial, _dir) = calm_trial("ses35_bag", 900.0, 5);
    let (_, a) = analyse(&trial, &WelchConfig::new(trial.fs_hz), None).unwrap();
    let f2 = a.f2.expect("f2");
    assert_eq!(f2.source, "SSI mode");
    assert!((f2.freq_hz - 5.10).abs() < 0.1, "{}", f2.freq_hz);
    assert!(f2.se_hz > 0.0 && f2.se_hz < 0.2 && f2.zeta.is_some());

    let bag = read_trial(
        &root().join("trials/logs/bag_45kn.parquet"),
        &IngestOptions::default(),
    )
    .unwrap();
    let (_, a) = analyse(&bag, &WelchConfig::new(bag.fs_hz), Some((1.5, 2.5))).unwrap();
    let f2 = a.f2.expect("f2");
    assert_eq!(f2.source, "co-spectrum peak");
    assert!((f2.se_hz - 0.5 * 100.0 / 512.0).abs() < 1e-12);
    assert!(f2.coherence.is_some_and(|g| g > 0.5));
    let f1 = a.f1.expect("f1");
    assert!(
        f1.notes
            .iter()
            .any(|n| n.contains("encounter wave spectrum")),
        "{:?}",
        f1.notes
    );
    // the lightly damped second acoustic mode is found even in waves
    let m = a.modal.expect("an identification");
    assert!(m
        .modes
        .iter()
        .any(|x| (x.f_n_hz - 10.6).abs() < 0.2 && x.antiphase() == Some(false)));
}

/// `cobble modes --trial`: the JSON names the modes with their errors and the model's roots at
/// the trial's condition; the diagram is written; a record too short to identify is a bad-input
/// error naming the file, and no diagram is left.
#[test]
fn modes_of_a_trial_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("stab.svg");
    let out = common::cobble()
        .current_dir(root())
        .args([
            "modes",
            "--trial",
            "trials/trials.toml#cal_bag_03",
            "--craft",
            "trials/crafts/ses35_bag.toml",
            "--diagram",
        ])
        .arg(&svg)
        .arg("--json")
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let modes = v["identified"]["modes"].as_array().unwrap();
    let acoustic = modes
        .iter()
        .find(|m| m["fore_aft_phase_deg"].as_f64().unwrap().abs() > 90.0)
        .expect("an antiphase mode");
    let f = acoustic["f_n_hz"].as_f64().unwrap();
    assert!((4.8..5.6).contains(&f), "{f}");
    assert!(acoustic["f_n_se_hz"].as_f64().unwrap() > 0.0);
    assert_eq!(v["trial"], "cal_bag_03");
    assert!(v["model"]["source"]
        .as_str()
        .unwrap()
        .contains("speed 36 kn (trial metadata)"));
    assert!(v["model"]["roots"].as_array().unwrap().len() >= 4);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("Stabilisation diagram"));

    // 20 s of the bundled demo log: too short for the lags and the jackknife
    let short = dir.path().join("short.csv");
    let demo = std::fs::read_to_string(root().join("trials/demo_two_mode.csv")).unwrap();
    let lines: Vec<&str> = demo.lines().collect();
    let head = lines.iter().take_while(|l| l.starts_with('#')).count() + 1;
    std::fs::write(&short, lines[..head + 2000].join("\n") + "\n").unwrap();
    let png = dir.path().join("never.png");
    let out = common::cobble()
        .args(["modes", "--trial"])
        .arg(&short)
        .arg("--diagram")
        .arg(&png)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains("short.csv") && err.contains("needs at least"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!png.exists());
    common::cobble()
        .args([
            "modes",
            "--diagram",
            "x.png",
            "--craft",
            "trials/crafts/ses35_bag.toml",
        ])
        .current_dir(root())
        .assert()
        .code(2);
}
