//! The nonlinear time-domain model (issue 12) against the frequency-domain model it must
//! reduce to: the rest state, air-mass conservation, free decay at the linear roots, small-wave
//! transfer functions, and the convergence order of the integration through the leakage kink.

mod common;

use std::f64::consts::PI;

use cobble::craft::Craft;
use cobble::model::lu::Solver;
use cobble::model::modes::{eigenvalues, F_REF_HZ};
use cobble::model::nonlinear::plant::{HEAVE, HEAVE_RATE, MU, PITCH, PITCH_RATE};
use cobble::model::nonlinear::{max_step, Calm, Integrator, Plant};
use cobble::model::{Condition, Linearisation, Model, Output};
use cobble::sea::Spectrum;
use num_complex::Complex64 as C;

fn craft(name: &str) -> Craft {
    Craft::load(&common::repo(&format!("trials/crafts/{name}.toml"))).unwrap()
}

/// The craft at speed `kn` [kn] in calm water: model, linearisation (σ = 0), plant.
fn calm(c: &Craft, kn: f64) -> (Model, Linearisation, Plant) {
    let mut cond = Condition::of_craft(c);
    cond.u_mps = kn * cobble::sea::MPS_PER_KNOT;
    cond.sea = Spectrum::pm(0.0, cond.sea.tp);
    let model = Model::new(c, &cond);
    let lin = model.linearise(&c.solver, None).unwrap();
    let plant = Plant::new(c, &model, &lin).unwrap();
    (model, lin, plant)
}

#[test]
fn rest_is_an_equilibrium_of_the_nonlinear_equations() {
    for name in ["ses35_panel", "ses35_bag"] {
        let c = craft(name);
        let (model, _, plant) = calm(&c, 45.0);
        let y = plant.rest();
        let mut dy = vec![0.0; y.len()];
        let w = vec![0.0; plant.n_drive(0)];
        let flows = plant.derivative(&y, &w, &mut dy);
        // the mean-flow balance of MODEL.md §9.1 holds in the nonlinear leakage and fan laws
        let inflow = model.k.fan_mass_flow();
        let out = flows.leak[0] + flows.leak[1];
        assert!(
            (inflow - out).abs() < 1e-9 * inflow,
            "{name}: {inflow} vs {out}"
        );
        assert!((flows.fan - inflow).abs() < 1e-9 * inflow);
        let worst = dy.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst < 1e-9, "{name}: largest derivative at rest {worst}");
    }
}

#[test]
fn a_sealed_cushion_conserves_its_air_mass() {
    for name in ["ses35_panel", "ses35_bag"] {
        let c = craft(name);
        let (_, _, plant) = calm(&c, 0.0);
        let sealed = plant.sealed();
        let mut y0 = sealed.rest();
        y0[HEAVE] = 0.05;
        y0[PITCH] = 0.01;
        y0[MU] = 0.08;
        y0[MU + 1] = 0.03;
        let m0 = sealed.air_mass(&y0, 0.0);
        let mut it = Integrator::new(&sealed, y0, 0.0, max_step(&sealed), &[]);
        let mut drive = Calm;
        let mut worst = [0.0f64; 2];
        while it.time() < 60.0 {
            it.step(&mut drive).unwrap();
            let m = sealed.air_mass(it.state(), 0.0);
            for i in 0..2 {
                if m0[i] > 0.0 {
                    worst[i] = worst[i].max(((m[i] - m0[i]) / m0[i]).abs());
                }
            }
        }
        // the pressure really oscillated: the check is not of a state at rest
        assert!(it.state()[MU].abs() > 1e-4 || it.state()[HEAVE].abs() > 1e-4);
        println!(
            "{name}: air mass change {:.2e} / {:.2e}",
            worst[0], worst[1]
        );
        assert!(
            worst[0] < 1e-9 && worst[1] < 1e-9,
            "{name}: relative air-mass change cushion {:.2e}, bag {:.2e}",
            worst[0],
            worst[1]
        );
    }
}

/// Single damped sinusoid through equally spaced samples: the root s of the two-term linear
/// prediction y[n+1] = a y[n] + b y[n−1] (least squares).
fn prony_root(y: &[f64], dt: f64) -> C {
    let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for n in 1..y.len() - 1 {
        let (u, v, t) = (y[n], y[n - 1], y[n + 1]);
        s11 += u * u;
        s12 += u * v;
        s22 += v * v;
        r1 += u * t;
        r2 += v * t;
    }
    let det = s11 * s22 - s12 * s12;
    let a = (r1 * s22 - r2 * s12) / det;
    let b = (s11 * r2 - s12 * r1) / det;
    // z² − a z − b = 0
    let disc = C::new(a * a + 4.0 * b, 0.0).sqrt();
    let z = (C::new(a, 0.0) + disc) / 2.0;
    let z = if z.im < 0.0 { z.conj() } else { z };
    z.ln() / dt
}

#[test]
fn a_released_mode_rings_at_the_linear_root() {
    for name in ["ses35_panel", "ses35_bag"] {
        let c = craft(name);
        let (model, lin, plant) = calm(&c, 45.0);
        let fz = model.freeze(&lin);
        let hy = model
            .hulls
            .coeffs(2.0 * PI * F_REF_HZ, model.k.encounter.u_mps);
        let roots = eigenvalues(&model, &fz, F_REF_HZ);
        // the heave–uniform root (lowest oscillatory) and acoustic mode 1 (near 5–6 Hz)
        let mut osc: Vec<C> = roots
            .iter()
            .copied()
            .filter(|s| s.im > 2.0 * PI * 0.5 && s.im < 2.0 * PI * 8.0)
            .collect();
        osc.sort_by(|a, b| a.im.total_cmp(&b.im));
        assert!(osc.len() >= 2, "{name}: {osc:?}");
        for s in [osc[0], osc[osc.len() - 1]] {
            // the eigenvector: P(s') v = 1 a hair off the root
            let n = model.n_unknowns();
            let mut sol = Solver::new(n);
            model.assemble(&fz, s * (1.0 + 1e-10), &hy, None, &mut sol);
            sol.b.iter_mut().for_each(|v| *v = C::new(1.0, 0.0));
            sol.solve().unwrap();
            let v: Vec<C> = sol.b.clone();
            // scale to a small perturbation: |μ_0| or |μ_1| = 1e-4
            let big = v[2..].iter().fold(0.0f64, |m, x| m.max(x.norm()));
            let v: Vec<C> = v.iter().map(|x| x * (1e-4 / big)).collect();
            let mut y = plant.rest();
            y[HEAVE] = v[0].re;
            y[PITCH] = v[1].re;
            y[HEAVE_RATE] = (s * v[0]).re;
            y[PITCH_RATE] = (s * v[1]).re;
            for j in 0..=plant.n {
                y[MU + j] = v[2 + j].re;
                if j >= 1 {
                    y[plant.i_psi(j)] += (v[2 + j] / s).re;
                }
            }
            if let Some(ib) = plant.i_bag() {
                y[ib] = v[n - 1].re;
            }
            let dt = max_step(&plant);
            let mut it = Integrator::new(&plant, y, 0.0, dt, &[]);
            let mut drive = Calm;
            // record p_aft over three periods or until it has decayed by 10⁴
            let period = 2.0 * PI / s.im;
            let span = (3.0 * period).min(9.2 / -s.re);
            let mut rec = Vec::new();
            while it.time() < span {
                rec.push(it.output(&mut drive, &Output::Pressure { x: -12.0 }));
                it.step(&mut drive).unwrap();
            }
            let got = prony_root(&rec, dt);
            let (f_lin, z_lin) = (s.im / (2.0 * PI), -s.re / s.norm());
            let (f_td, z_td) = (got.im / (2.0 * PI), -got.re / got.norm());
            println!(
                "{name}: linear {f_lin:.5} Hz ζ {z_lin:.5}, time domain {f_td:.5} Hz ζ {z_td:.5}"
            );
            assert!(
                (f_td / f_lin - 1.0).abs() < 0.01 && (z_td / z_lin - 1.0).abs() < 0.01,
                "{name}: linear {f_lin:.4} Hz ζ {z_lin:.4}, time domain {f_td:.4} Hz ζ {z_td:.4}"
            );
        }
    }
}
