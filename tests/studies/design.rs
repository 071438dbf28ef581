//! Design studies (#18): `cobble sweep`, the extended ride-control vent and `cobble rcs optimise`.
//!
//! The vent's physics is checked against independent facts: a root of the augmented eigenproblem
//! makes the frequency-response matrix singular there; the structured solve equals the dense LU;
//! the shift-and-invert roots equal the companion-form roots where both apply; a bag vent's bias
//! opening is a bag leak G_bl; zero gain is no vent. The design commands are checked for the
//! properties the issue lists (monotone root, ignored key, optimum against a brute-force sweep).

use crate::common;

use std::path::Path;

use cobble::craft::{set_number, Craft, RcsSignal, VentLocation};
use cobble::design::optimise::{optimise, Objective, Problem};
use cobble::design::{evaluate, Axis};
use cobble::model::lu::Solver;
use cobble::model::modes::{companion, eigenvalues, polynomial, F_REF_HZ};
use cobble::model::{Condition, Model};
use nalgebra::DMatrix;
use num_complex::Complex64 as C;

/// The bag craft with a vent at the aft pressure tap (collocated pressure feedback).
fn aft_vent(gain: f64, bandwidth_hz: Option<f64>) -> Craft {
    let mut c = common::craft("ses35_bag");
    c.rcs.enabled = true;
    c.rcs.x = -12.0;
    c.rcs.tap_x = Some(-12.0);
    c.rcs.gain = gain;
    c.rcs.bandwidth_hz = bandwidth_hz;
    c
}

fn cond(c: &Craft) -> Condition {
    Condition::of_craft(c)
}

/// Vent variants that exercise every branch of the assembly.
fn variants() -> Vec<(String, Craft)> {
    let mut out = Vec::new();
    for (label, signal, loc, bw, tap) in [
        (
            "pressure, lag",
            RcsSignal::Pressure,
            VentLocation::Cushion,
            Some(8.0),
            -12.0,
        ),
        (
            "pressure, non-collocated",
            RcsSignal::Pressure,
            VentLocation::Cushion,
            None,
            6.0,
        ),
        (
            "velocity, lag",
            RcsSignal::Velocity,
            VentLocation::Cushion,
            Some(5.0),
            14.0,
        ),
        (
            "acceleration, lag",
            RcsSignal::Acceleration,
            VentLocation::Cushion,
            Some(5.0),
            14.0,
        ),
        (
            "acceleration, ideal",
            RcsSignal::Acceleration,
            VentLocation::Cushion,
            None,
            0.0,
        ),
        (
            "bag, pressure, lag",
            RcsSignal::Pressure,
            VentLocation::Bag,
            Some(6.0),
            -12.0,
        ),
        (
            "bag, velocity",
            RcsSignal::Velocity,
            VentLocation::Bag,
            None,
            -14.0,
        ),
    ] {
        let mut c = common::craft("ses35_bag");
        c.rcs.enabled = true;
        c.rcs.signal = signal;
        c.rcs.location = loc;
        c.rcs.bandwidth_hz = bw;
        c.rcs.tap_x = Some(tap);
        c.rcs.bias_area = 0.05;
        c.rcs.gain = match signal {
            RcsSignal::Pressure => 2e-4,
            RcsSignal::Velocity => 0.3,
            RcsSignal::Acceleration => 0.03,
        };
        out.push((label.to_string(), c));
    }
    out
}

#[test]
fn structured_solve_equals_dense_lu_for_every_vent() {
    for (label, c) in variants() {
        let m = Model::new(&c, &cond(&c));
        let lin = m.linearise(&c.solver, None).unwrap();
        let fz = m.freeze(&lin);
        common::assert_structured_equals_dense(
            &m,
            &fz,
            &[0.3, 1.7, 4.9, 7.3, 12.0, 31.0],
            1e-9,
            &label,
        );
    }
}

/// σ_min/σ_max of the assembled P(s) (sidehull coefficients frozen at F_REF_HZ).
fn conditioning(m: &Model, fz: &cobble::model::Frozen, s: C) -> f64 {
    let hy = m.hulls.coeffs(
        2.0 * std::f64::consts::PI * F_REF_HZ,
        m.consts.encounter.u_mps,
    );
    let n = m.n_unknowns();
    let mut sol = Solver::new(n);
    m.assemble(fz, s, &hy, None, &mut sol);
    // equilibrate rows so that the units of the rows do not decide the singular values
    let a = DMatrix::from_fn(n, n, |r, c| sol.a[r * n + c]);
    let a = DMatrix::from_fn(n, n, |r, c| {
        let row = (0..n).map(|k| a[(r, k)].norm()).fold(0.0, f64::max);
        a[(r, c)] / row
    });
    let sv = a.singular_values();
    sv.min() / sv.max()
}

#[test]
fn every_root_of_the_augmented_system_is_a_pole_of_the_frequency_response() {
    for (label, c) in variants() {
        let m = Model::new(&c, &cond(&c));
        let lin = m.linearise(&c.solver, None).unwrap();
        let fz = m.freeze(&lin);
        let roots: Vec<C> = eigenvalues(&m, &fz, F_REF_HZ)
            .into_iter()
            .filter(|s| s.im > 1.0 && s.im < 2.0 * std::f64::consts::PI * 40.0)
            .collect();
        assert!(roots.len() >= 4, "{label}: {roots:?}");
        for s in roots {
            let at = conditioning(&m, &fz, s);
            let off = conditioning(&m, &fz, s + C::new(0.0, 0.02 * s.norm()));
            assert!(
                at < 1e-7 && at < 1e-4 * off,
                "{label}: root {s} gives σmin/σmax {at:e} (beside it {off:e})"
            );
        }
    }
}

#[test]
fn shift_and_invert_roots_equal_the_companion_roots_for_an_ideal_pressure_vent() {
    // Pressure feedback through an ideal louvre is still polynomial: the old companion path
    // applies and must agree with the augmented generalised problem.
    let c = aft_vent(6e-4, None);
    let m = Model::new(&c, &cond(&c));
    let lin = m.linearise(&c.solver, None).unwrap();
    let fz = m.freeze(&lin);
    let hy = m.hulls.coeffs(
        2.0 * std::f64::consts::PI * F_REF_HZ,
        m.consts.encounter.u_mps,
    );
    let (mm, cc, kk) = polynomial(&m, &fz, &hy);
    let mut a = companion(&mm, &cc, &kk, m.i_bag());
    cobble::model::modes::balance(&mut a);
    let mut old: Vec<C> = a
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|s| s.im > 1.0)
        .collect();
    let mut new: Vec<C> = eigenvalues(&m, &fz, F_REF_HZ)
        .into_iter()
        .filter(|s| s.im > 1.0)
        .collect();
    old.sort_by(|a, b| a.im.total_cmp(&b.im));
    new.sort_by(|a, b| a.im.total_cmp(&b.im));
    assert_eq!(old.len(), new.len());
    for (a, b) in old.iter().zip(&new) {
        assert!((a - b).norm() < 1e-7 * a.norm(), "{a} vs {b}");
    }
}

#[test]
fn zero_gain_equals_no_vent_for_every_signal_and_lag() {
    let base = common::craft("ses35_bag");
    let e0 = evaluate(&base, &cond(&base), None, 20.0).unwrap();
    for (label, mut c) in variants() {
        c.rcs.gain = 0.0;
        c.rcs.bias_area = 0.0;
        let e = evaluate(&c, &cond(&c), None, 20.0).unwrap();
        for (a, b) in e.sensors.iter().zip(&e0.sensors) {
            assert!((a.std - b.std).abs() <= 1e-12 * b.std, "{label} {}", a.name);
        }
        assert_eq!(e.roots.len(), e0.roots.len(), "{label}");
        for (a, b) in e.roots.iter().zip(&e0.roots) {
            assert!(
                (a.f_d_hz - b.f_d_hz).abs() < 1e-9 && (a.zeta - b.zeta).abs() < 1e-9,
                "{label}"
            );
        }
    }
}

#[test]
fn a_bag_vent_bias_is_a_bag_leak() {
    // An open bag vent of area A passes (ρa/ρb) K2 A/(2 p_b0) m³/(s Pa): the same as raising
    // the bag's leak conductance G_bl by that much (MODEL.md §10.5).
    let mut vent = common::craft("ses35_bag");
    vent.rcs.enabled = true;
    vent.rcs.location = VentLocation::Bag;
    vent.rcs.bias_area = 0.08;
    let bag = vent.bag.clone().unwrap();
    let (pa, gamma, rho_a) = (
        vent.environment.p_atm,
        vent.environment.gamma_air,
        vent.environment.rho_air_atm,
    );
    let ratio = ((pa + bag.mean_pressure) / pa).powf(-1.0 / gamma);
    let k2 = vent.rcs.discharge_coefficient * (2.0 * bag.mean_pressure / rho_a).sqrt();
    let mut leak = common::craft("ses35_bag");
    leak.bag.as_mut().unwrap().g_bag_leak += ratio * k2 * 0.08 / (2.0 * bag.mean_pressure);
    let (a, b) = (
        evaluate(&vent, &cond(&vent), None, 20.0).unwrap(),
        evaluate(&leak, &cond(&leak), None, 20.0).unwrap(),
    );
    for (x, y) in a.sensors.iter().zip(&b.sensors) {
        assert!(
            (x.std - y.std).abs() <= 1e-9 * y.std,
            "{}: {} vs {}",
            x.name,
            x.std,
            y.std
        );
    }
    let p0 = evaluate(&common::craft("ses35_bag"), &cond(&vent), None, 20.0).unwrap();
    assert!(a.sensor("p_bag").unwrap().std < p0.sensor("p_bag").unwrap().std);
}

#[test]
fn pressure_feedback_at_the_aft_tap_damps_until_the_lag_bites() {
    // A 10 Hz louvre at the aft tap: std(p_aft) falls with the gain throughout; the damping of
    // acoustic mode 1 (~5 Hz) rises monotonically up to a gain beyond which the louvre's phase
    // lag makes it worse.
    let gains: Vec<f64> = (0..=16).map(|i| i as f64 * 2.5e-4).collect();
    let mut std = Vec::new();
    let mut zeta = Vec::new();
    let mut last = None;
    for &g in &gains {
        let c = aft_vent(g, Some(10.0));
        let e = evaluate(&c, &cond(&c), last.as_ref(), 20.0).unwrap();
        std.push(e.sensor("p_aft").unwrap().std);
        zeta.push(e.root("mode 1").map(|r| r.zeta).unwrap_or(f64::NAN));
        last = Some(e.lin.clone());
    }
    assert!(std.windows(2).all(|w| w[1] < w[0]), "std(p_aft) {std:?}");
    let peak = (0..zeta.len())
        .filter(|&i| zeta[i].is_finite())
        .max_by(|&a, &b| zeta[a].total_cmp(&zeta[b]))
        .unwrap();
    assert!(
        peak > 1 && peak < gains.len() - 2,
        "peak at {peak}: {zeta:?}"
    );
    assert!(zeta[..=peak].windows(2).all(|w| w[1] > w[0]), "{zeta:?}");
    assert!(
        zeta[peak + 1] < zeta[peak] && zeta[peak + 2] < zeta[peak + 1],
        "{zeta:?}"
    );
    // an ideal louvre keeps adding damping over the same range (collocated: passive)
    let ideal: Vec<f64> = gains[..=peak]
        .iter()
        .map(|&g| {
            let c = aft_vent(g, None);
            let e = evaluate(&c, &cond(&c), None, 20.0).unwrap();
            e.root("mode 1").unwrap().zeta
        })
        .collect();
    assert!(ideal.windows(2).all(|w| w[1] > w[0]), "{ideal:?}");
}

#[test]
fn a_saturating_louvre_improves_less_as_its_describing_function_says() {
    let gain = 1e-3;
    let at = |max_area: Option<f64>, g: f64| {
        let mut c = aft_vent(g, Some(10.0));
        c.rcs.bias_area = 0.3;
        c.rcs.max_area = max_area;
        evaluate(&c, &cond(&c), None, 20.0).unwrap()
    };
    let off = at(None, 0.0).sensor("p_aft").unwrap().std;
    let linear = at(None, gain).sensor("p_aft").unwrap().std;
    let mut prev = off;
    for amax in [0.35, 0.45, 0.6, 1.0] {
        let e = at(Some(amax), gain);
        let s = e.sensor("p_aft").unwrap().std;
        let n = e.lin.vent.n_sat;
        assert!(n > 0.0 && n < 1.0, "{amax}: N_s {n}");
        // less improvement than the unlimited louvre, more as the limit widens
        assert!(
            s > linear && s < prev,
            "A_max {amax}: std {s}, unlimited {linear}, previous {prev}"
        );
        prev = s;
        // the commanded rms σ_c is the fixed point: recomputed from the converged response
        let rao = e
            .model
            .rao(
                &e.lin,
                &cobble::model::df_grid(&common::craft("ses35_bag").solver),
            )
            .unwrap();
        let sc = e.model.vent_command_variance(&rao).sqrt();
        assert!(
            (sc - e.lin.vent.sigma_cmd).abs() < 1e-4 * sc,
            "σ_c {sc} vs {}",
            e.lin.vent.sigma_cmd
        );
    }
}

#[test]
fn the_optimiser_finds_the_brute_force_gain() {
    let c = aft_vent(0.0, Some(20.0));
    let condition = |c: &Craft| Ok::<_, String>(Condition::of_craft(c));
    let objective: Objective = "wk_rms:acc_bow".parse().unwrap();
    let axes = vec![Axis {
        key: "rcs.gain".into(),
        lo: 0.0,
        hi: 2e-3,
        n: 11,
    }];
    let opt = optimise(&Problem {
        craft: &c,
        condition: &condition,
        axes: &axes,
        objective: &objective,
        constraints: &[],
        f_max_hz: 20.0,
    })
    .unwrap();
    // brute force over the whole range on a 5e-5 grid, then on a 5e-6 grid over the two coarse
    // steps either side of the coarse best (the objective is smooth in the gain; 81
    // evaluations, not the 401 of a fine grid everywhere)
    let mut best = (f64::INFINITY, 0.0);
    let mut last = None;
    let mut scan = |gains: &mut dyn Iterator<Item = f64>, best: &mut (f64, f64)| {
        for g in gains {
            let cc = set_number(&c, "rcs.gain", g).unwrap();
            let e = evaluate(&cc, &cond(&cc), last.as_ref(), 20.0).unwrap();
            let v = e.sensor("acc_bow").unwrap().wk_rms.unwrap();
            if v < best.0 {
                *best = (v, g);
            }
            last = Some(e.lin.clone());
        }
    };
    scan(&mut (0..=40).map(|i| i as f64 * 5e-5), &mut best);
    let centre = best.1;
    scan(
        &mut (-20..=20)
            .map(|i| centre + i as f64 * 5e-6)
            .filter(|g| (0.0..=2e-3).contains(g)),
        &mut best,
    );
    let g = opt.best.values[0];
    assert!(
        (g - best.1).abs() <= 0.05 * best.1,
        "optimiser {g}, brute force {}",
        best.1
    );
    assert!(opt.best.objective.unwrap() <= best.0 * (1.0 + 1e-4));
    assert!(opt.at_bound.is_empty());
}

fn sweep_csv(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            h.iter()
                .zip(rec.unwrap().iter())
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn sweep_of_the_bag_compliance_moves_the_first_acoustic_root_monotonically() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let st = common::cobble()
        .args(["sweep", "--craft", "trials/crafts/ses35_bag.toml", "--vary"])
        .arg("bag.dvc_dpc=2e-4:8e-4:7")
        .arg("--out")
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let rows = sweep_csv(&out);
    assert_eq!(rows.len(), 7);
    let f: Vec<f64> = rows
        .iter()
        .map(|r| r["mode1_f_hz"].parse().unwrap())
        .collect();
    assert!(f.windows(2).all(|w| w[1] < w[0]), "{f:?}");
    // each row is the model at that value: the same as `cobble modes` of the changed craft
    let c = set_number(&common::craft("ses35_bag"), "bag.dvc_dpc", 5e-4).unwrap();
    let e = evaluate(&c, &cond(&c), None, 20.0).unwrap();
    let mid: f64 = rows[3]["mode1_f_hz"].parse().unwrap();
    assert!(
        (mid - e.root("mode 1").unwrap().f_d_hz).abs() < 1e-6,
        "{mid}"
    );
    for name in [
        "sweep.parquet",
        "sweep_roots.csv",
        "sweep.json",
        "sweep_damping.png",
        "sweep_comfort.svg",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    // two keys: a map per statistic
    let out2 = dir.path().join("s2");
    let st = common::cobble()
        .args(["sweep", "--craft", "trials/crafts/ses35_panel.toml"])
        .args([
            "--vary",
            "seals.bow.constant_area=0.2:0.6:3",
            "--vary",
            "mass.mass=1.2e5:1.5e5:3",
        ])
        .arg("--out")
        .arg(&out2)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert_eq!(sweep_csv(&out2).len(), 9);
    assert!(out2.join("sweep_map_min_damping.png").is_file());
}

#[test]
fn a_key_the_model_ignores_gives_constant_outputs() {
    // The sweep's statistics are the true signals: the recording chain's prefilter is not in them.
    let c = common::craft("ses35_panel");
    let axes = vec!["prefilter.cutoff_hz=20:60:3".parse::<Axis>().unwrap()];
    let grid = cobble::design::sweep::crafts(&c, &axes).unwrap();
    let condition = |c: &Craft| Ok::<_, String>(Condition::of_craft(c));
    let pts = cobble::design::sweep::run(&grid, &condition, 20.0, &|_| {});
    let e0 = pts[0].outcome.as_ref().unwrap();
    for p in &pts[1..] {
        let e = p.outcome.as_ref().unwrap();
        for (a, b) in e.sensors.iter().zip(&e0.sensors) {
            assert!(
                (a.std - b.std).abs() <= 1e-9 * b.std,
                "{} at {:?}",
                a.name,
                p.values
            );
        }
        assert!((e.min_damping() - e0.min_damping()).abs() < 1e-9);
        assert!((e.leak_m3s[1] - e0.leak_m3s[1]).abs() < 1e-9);
    }
}

#[test]
fn bad_design_input_is_a_one_line_error_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["sweep", "--vary", "bag.nope=1:2:3"],
            "no craft parameter 'bag.nope'",
        ),
        (
            vec!["sweep", "--vary", "bag.dvc_dpc=5e-4:1e-4:3"],
            "LO must be below HI",
        ),
        (
            vec!["sweep", "--vary", "bag.dvc_dpc=1e-4:5e-4:1"],
            "N must be at least 2",
        ),
        (
            vec!["sweep", "--vary", "mean_flow.closure=0:1:3"],
            "not a number",
        ),
        (
            vec!["sweep", "--vary", "cushion.n_modes=4:9:4"],
            "whole number",
        ),
        (
            vec!["sweep", "--vary", "bag.dvc_dpc=-1e-4:5e-4:3"],
            "bag.dvc_dpc",
        ),
        (
            vec!["sweep", "--vary", "sea.hs=0.1:0.5:3", "--hs", "0.3"],
            "drop one",
        ),
        (
            vec![
                "rcs",
                "optimise",
                "--objective",
                "wk_rms:acc_nose",
                "--vary",
                "rcs.gain=0:1e-3:5",
            ],
            "no sensor 'acc_nose'",
        ),
        (
            vec![
                "rcs",
                "optimise",
                "--objective",
                "wk_rms:p_aft",
                "--vary",
                "rcs.gain=0:1e-3:5",
            ],
            "accelerometer",
        ),
        (
            vec![
                "rcs",
                "optimise",
                "--constraint",
                "min_damping=2",
                "--vary",
                "rcs.gain=0:1e-3:5",
            ],
            "min_damping=ZETA",
        ),
    ];
    for (args, expect) in cases {
        let o = common::cobble()
            .args(&args[..])
            .args(["--craft", "trials/crafts/ses35_bag.toml", "--out"])
            .arg(&out)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left output");
    }
}
