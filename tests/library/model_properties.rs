//! Property tests of the model: bag stiffness and leakage move the first acoustic mode the
//! way the physics says (issue 3 acceptance).

use cobble::craft::{set_number, Craft};
use cobble::model::modes::resonances;
use cobble::model::{Condition, Linearisation, Model, AP, FP};
use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::OnceLock;

fn bag() -> &'static (Craft, Linearisation) {
    static CELL: OnceLock<(Craft, Linearisation)> = OnceLock::new();
    CELL.get_or_init(|| {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("trials/crafts/ses35_bag.toml");
        let c = Craft::load(&p).unwrap();
        let m = Model::new(&c, &Condition::of_craft(&c));
        let lin = m.linearise(&c.solver, None).unwrap();
        (c, lin)
    })
}

/// Mode-1 root (f_d, ζ) of the bag craft with the bag face compliances divided by `stiffness`
/// and the mean leakage areas multiplied by `leak`, about the reference linearisation.
fn mode1(stiffness: f64, leak: f64) -> (f64, f64) {
    let (c, lin) = bag();
    let b = c.bag.as_ref().unwrap();
    let c = set_number(c, "bag.dvc_dpc", b.dvc_dpc / stiffness).unwrap();
    let c = set_number(&c, "bag.dvc_dpb", b.dvc_dpb / stiffness).unwrap();
    let m = Model::new(&c, &Condition::of_craft(&c));
    let mut l = lin.clone();
    for e in [AP, FP] {
        l.a_bar[e] *= leak;
    }
    let r = resonances(&m, &m.freeze(&l), 9.0);
    // the one root between the heave–uniform root (≈ 1.5 Hz) and mode 2 (≈ 10.6 Hz)
    let r: Vec<_> = r
        .iter()
        .filter(|r| (3.0..8.5).contains(&r.f_d_hz))
        .collect();
    assert_eq!(r.len(), 1, "stiffness {stiffness}, leak {leak}: {r:?}");
    let r = r[0];
    (r.f_d_hz, r.zeta)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    #[test]
    fn stiffer_bag_moves_mode_1_up_towards_the_rigid_value(a in 0.3f64..6.0, b in 0.3f64..6.0) {
        prop_assume!((a - b).abs() > 0.05);
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let rigid = mode1(1e6, 1.0).0;
        let (f_lo, f_hi) = (mode1(lo, 1.0).0, mode1(hi, 1.0).0);
        prop_assert!(f_lo < f_hi, "stiffness {lo} → {f_lo} Hz, {hi} → {f_hi} Hz");
        prop_assert!(f_hi < rigid, "{f_hi} Hz must stay below the rigid-end {rigid} Hz");
    }

    #[test]
    fn more_mean_leakage_damps_mode_1_more(a in 0.3f64..2.0, b in 0.3f64..2.0) {
        prop_assume!((a - b).abs() > 0.05);
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let (z_lo, z_hi) = (mode1(1.0, lo).1, mode1(1.0, hi).1);
        prop_assert!(z_lo < z_hi, "leak ×{lo} → ζ {z_lo}, ×{hi} → ζ {z_hi}");
    }
}

#[test]
fn the_rigid_limit_is_the_rigid_wall_mode() {
    // With an infinitely stiff bag, mode 1 of the bag craft is the rigid-end acoustic mode raised
    // by pitch coupling (≈ 6.1–6.4 Hz), as for the panel craft.
    let f = mode1(1e6, 1.0).0;
    assert!((6.0..6.5).contains(&f), "{f}");
    let f_ref = mode1(1.0, 1.0).0;
    assert!((f_ref - 5.0).abs() < 0.05, "{f_ref}");
}

#[test]
fn the_ride_control_vent_adds_damping_and_is_off_at_zero() {
    let (c, lin) = bag();
    let base = Model::new(c, &Condition::of_craft(c));
    let r0 = resonances(&base, &base.freeze(lin), 9.0);
    let mut vent = c.clone();
    vent.rcs.enabled = true;
    vent.rcs.gain = 0.0;
    let off = Model::new(&vent, &Condition::of_craft(&vent));
    assert_eq!(
        resonances(&off, &off.freeze(lin), 9.0),
        r0,
        "enabled with zero area and gain changes nothing"
    );
    vent.rcs.gain = 5e-5; // m² of vent opened per Pa at the vent
    let on = Model::new(&vent, &Condition::of_craft(&vent));
    let r1 = resonances(&on, &on.freeze(lin), 9.0);
    let z = |r: &[cobble::model::modes::Root], lo: f64, hi: f64| {
        r.iter()
            .find(|x| (lo..hi).contains(&x.f_d_hz))
            .unwrap()
            .zeta
    };
    assert!(
        z(&r1, 1.0, 2.5) > z(&r0, 1.0, 2.5),
        "heave–uniform damping must rise"
    );
}

#[test]
fn non_convergence_is_an_error_with_the_history() {
    let (c, _) = bag();
    let mut c = c.clone();
    c.solver.max_iterations = 2;
    let m = Model::new(&c, &Condition::of_craft(&c));
    let e = m.linearise(&c.solver, None).unwrap_err();
    match &e {
        cobble::model::ModelError::NotConverged {
            iterations,
            history,
        } => {
            assert_eq!(*iterations, 2);
            assert_eq!(history.len(), 2);
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("did not converge in 2 iterations") && msg.contains("(0.0"),
        "{msg}"
    );
}
