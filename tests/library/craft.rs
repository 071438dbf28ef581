//! Craft files: the reference crafts load; unknown keys, missing keys and non-physical values
//! are one-line errors naming the file and the key.

use cobble::craft::{get_number, set_number, Craft, CraftError};
use std::path::{Path, PathBuf};

fn crafts() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("trials/crafts")
}

fn reference(name: &str) -> String {
    std::fs::read_to_string(crafts().join(name)).unwrap()
}

#[test]
fn reference_crafts_load_and_stay_in_step_with_model_md() {
    let panel = Craft::load(&crafts().join("ses35_panel.toml")).unwrap();
    let bag = Craft::load(&crafts().join("ses35_bag.toml")).unwrap();
    assert!(!panel.has_bag() && bag.has_bag());
    assert_eq!(panel.cushion.length, 28.0);
    assert_eq!(bag.bag.as_ref().unwrap().dvc_dpc, 7.109e-4);
    // The project's copies are the shared reference crafts plus cobble's own [synth] table:
    // every model value equal, when ../shared is present.
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/model");
    for f in ["ses35_panel.toml", "ses35_bag.toml"] {
        if let Ok(s) = std::fs::read_to_string(shared.join(f)) {
            let theirs = Craft::parse(&s, Path::new(f)).unwrap();
            let mut ours = Craft::load(&crafts().join(f)).unwrap();
            ours.synth = theirs.synth.clone();
            assert_eq!(ours, theirs, "{f} differs from ../shared/model");
            assert!(
                reference(f).starts_with(&s),
                "{f}: the shared text first, then [synth]"
            );
        }
    }
}

fn parse(text: &str) -> Result<Craft, CraftError> {
    Craft::parse(text, Path::new("craft.toml"))
}

#[test]
fn unknown_and_missing_keys_are_named() {
    let text = reference("ses35_panel.toml").replace("beam = 8.0 ", "beam = 8.0\nbeem = 8.0 ");
    let e = parse(&text).unwrap_err().to_string();
    assert!(
        e.starts_with("craft.toml: ") && e.contains("beem") && !e.contains('\n'),
        "{e}"
    );
    let text = reference("ses35_panel.toml").replace("length = 28.0 ", "");
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.contains("missing field `length`"), "{e}");
}

#[test]
fn non_physical_values_are_rejected_with_the_reason() {
    let base = reference("ses35_bag.toml");
    for (from, to, key) in [
        ("length = 28.0 ", "length = -28.0 ", "cushion.length"),
        ("mass = 140000.0 ", "mass = 0.0 ", "mass.mass"),
        ("p0 = 4609.1255 ", "p0 = -1.0 ", "cushion.p0"),
        (
            "[seals.stern]            # leakage under the bag\nx = -14.0",
            "[seals.stern]\nx = -12.0",
            "seals.stern.x",
        ),
        ("face_area = 13.68", "face_area = 0.0", "bag.face_area"),
        ("p_fwd = 12.0", "p_fwd = 15.0", "sensors.p_fwd"),
        (
            "closure = \"bow_gap\"",
            "closure = \"none\"",
            "seals.bow.mean_gap",
        ),
        (
            "closure = \"bow_gap\"",
            "closure = \"steen_mean\"",
            "seals.bow.mean_gap",
        ),
        ("dq_dp = -1.427603e-2", "dq_dp = nan", "fans.0.dq_dp"),
        // a fan curve must be a function of p with two points or more, cover p0 and agree
        // with q0 and dq_dp there
        (
            "dq_dp = -1.427603e-2",
            "dq_dp = -1.427603e-2\ncurve = [[0.0, 200.0]]",
            "fans.0.curve",
        ),
        (
            "dq_dp = -1.427603e-2",
            "dq_dp = -1.427603e-2\ncurve = [[0.0, 200.0], [3000.0, 180.0], [3000.0, 170.0], [9000.0, 90.0]]",
            "fans.0.curve",
        ),
        (
            "dq_dp = -1.427603e-2",
            "dq_dp = -1.427603e-2\ncurve = [[0.0, 200.0], [3000.0, 180.0]]",
            "fans.0.curve",
        ),
        (
            "dq_dp = -1.427603e-2",
            "dq_dp = -1.427603e-2\ncurve = [[0.0, 230.0], [9000.0, 100.0]]",
            "fans.0.q0",
        ),
        // a fan bandwidth is a positive frequency
        (
            "dq_dp = -1.427603e-2",
            "dq_dp = -1.427603e-2\nbandwidth_hz = 0.0",
            "fans.0.bandwidth_hz",
        ),
        (
            "dq_dp = -1.427603e-2",
            "dq_dp = -1.427603e-2\nbandwidth_hz = -2.0",
            "fans.0.bandwidth_hz",
        ),
    ] {
        assert!(base.contains(from), "{from}");
        let e = parse(&base.replacen(from, to, 1)).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, CraftError::Invalid { .. }), "{msg}");
        assert!(msg.contains(key), "{key}: {msg}");
    }
}

#[test]
fn a_fan_curve_with_a_stall_side_loads_and_a_positive_slope_is_accepted() {
    let base = reference("ses35_bag.toml");
    // the straight line through (p0, Q0) with the file's slope, as points: loads unchanged
    let p0 = 4609.1255_f64;
    let (q0, s) = (150.0, -1.427603e-2);
    let line = format!(
        "dq_dp = -1.427603e-2\ncurve = [[{}, {}], [{}, {}]]",
        p0 - 2000.0,
        q0 - 2000.0 * s,
        p0 + 2000.0,
        q0 + 2000.0 * s
    );
    let c = parse(&base.replacen("dq_dp = -1.427603e-2", &line, 1)).unwrap();
    assert_eq!(c.fans[0].curve.as_ref().map(Vec::len), Some(2));
    let round = parse(&c.to_toml()).unwrap();
    assert_eq!(round, c);
    // a fan with a bandwidth
    let c = parse(&base.replacen(
        "dq_dp = -1.427603e-2",
        "dq_dp = -1.427603e-2\nbandwidth_hz = 2.5",
        1,
    ))
    .unwrap();
    assert_eq!(c.fans[0].bandwidth_hz, Some(2.5));
    // a fan on the rising (stall) side of its curve: positive slope at p0
    let c = parse(&base.replacen("dq_dp = -1.427603e-2", "dq_dp = 5.0e-3", 1)).unwrap();
    assert_eq!(c.fans[0].dq_dp, 5.0e-3);
}

#[test]
fn parameters_by_key_path() {
    let bag = parse(&reference("ses35_bag.toml")).unwrap();
    assert_eq!(get_number(&bag, "bag.dvc_dpc"), Some(7.109e-4));
    assert_eq!(get_number(&bag, "fans.0.q0"), Some(150.0));
    let b2 = set_number(&bag, "mass.pitch_inertia", 5e6).unwrap();
    assert_eq!(b2.mass.pitch_inertia, 5e6);
    assert!(set_number(&bag, "bag.nope", 1.0)
        .unwrap_err()
        .contains("no craft parameter"));
    assert!(set_number(&bag, "cushion.length", -1.0).is_err());
    let round = parse(&b2.to_toml()).unwrap();
    assert_eq!(round, b2);
}
