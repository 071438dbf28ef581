//! The verification tests of MODEL.md §18, one test each.

use crate::common;

use cobble::craft::{set_number, Craft};
use cobble::model::lu::Solver;
use cobble::model::modes::{eigenvalues, F_REF_HZ};
use cobble::model::{mean_flow, Condition, Linearisation, Model, Output, AP, FP};
use num_complex::Complex64 as C;
use std::f64::consts::PI;

fn with(c: &Craft, changes: &[(&str, f64)]) -> Craft {
    changes.iter().fold(c.clone(), |c, (k, v)| {
        set_number(&c, k, *v).unwrap_or_else(|e| panic!("{k}: {e}"))
    })
}

/// A linearisation with no leakage at all (N_R = 0, Ā = 0).
fn lossless() -> Linearisation {
    Linearisation {
        sigma: [0.0; 2],
        z_m: [0.0; 2],
        n_r: [0.0; 2],
        a_bar: [0.0; 2],
        a_const: [0.0; 2],
        iterations: 0,
        history: vec![],
        imbalance_kg_s: 0.0,
        vent: cobble::model::rcs::VentState::NONE,
    }
}

fn converged(name: &str) -> (Craft, Model, Linearisation) {
    let c = common::craft(name);
    let m = Model::new(&c, &Condition::of_craft(&c));
    let lin = m.linearise(&c.solver, None).unwrap();
    (c, m, lin)
}

/// Eigenfrequencies (damped, Hz) of the positive-frequency roots, sorted.
fn root_freqs(m: &Model, lin: &Linearisation) -> Vec<f64> {
    let mut f: Vec<f64> = eigenvalues(m, &m.freeze(lin), F_REF_HZ)
        .into_iter()
        .filter(|s| s.im > 1e-6)
        .map(|s| s.im / (2.0 * PI))
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

fn nearest(v: &[f64], x: f64) -> f64 {
    *v.iter()
        .min_by(|a, b| (*a - x).abs().total_cmp(&(*b - x).abs()))
        .unwrap()
}

/// |p(L/2)| under a unit mass-flux source at the bow end (f[μ_j] = r_j(L/2), row form × s), with
/// the sidehull coefficients frozen at the §14 reference frequency, on `grid`; and its peaks.
fn bow_source_peaks(m: &Model, lin: &Linearisation, grid: &[f64]) -> Vec<f64> {
    let fz = m.freeze(lin);
    let mut sol = Solver::new(m.n_unknowns());
    let hy = m
        .hulls
        .coeffs(2.0 * PI * F_REF_HZ, m.consts.encounter.u_mps);
    let resp: Vec<f64> = grid
        .iter()
        .map(|&f| {
            let s = C::new(0.0, 2.0 * PI * f);
            m.assemble(&fz, s, &hy, None, &mut sol);
            for j in 0..=m.consts.n_modes {
                sol.b[2 + j] = s * m.consts.r(j, m.consts.l / 2.0);
            }
            sol.solve().unwrap();
            m.output(
                &Output::Pressure {
                    x: m.consts.l / 2.0,
                },
                &sol.b,
                &m.wave(f),
                false,
            )
            .norm()
        })
        .collect();
    (1..resp.len() - 1)
        .filter(|&i| resp[i] > resp[i - 1] && resp[i] > resp[i + 1])
        .map(|i| grid[i])
        .collect()
}

/// §18.1: with the hull contouring the wave and no pressure, every continuity row balances to
/// O(k²L²): for the craft as given and with its cushion centre moved off the CG (a non-zero x_c
/// exercises the pitch terms).
#[test]
fn r18_1_follow_the_wave_invariance() {
    for name in ["ses35_panel", "ses35_bag"] {
        let (c, m, lin) = converged(name);
        let moved = with(&c, &[("cushion.x_centre_from_cg", 1.3)]);
        let m2 = Model::new(&moved, &Condition::of_craft(&moved));
        assert!(m2.consts.x_c != m.consts.x_c, "{name}: x_c moved");
        for (label, model) in [("as given", &m), ("x_c moved", &m2)] {
            follow_the_wave_balances(model, &lin, &format!("{name}, {label}"));
        }
    }
}

/// Asserts the §18.1 balance of every continuity row of `m` for k = 3e-4, 3e-5, 3e-6 1/m: the
/// residual below 5 (kL)² and shrinking with k.
fn follow_the_wave_balances(m: &Model, lin: &Linearisation, name: &str) {
    let fz = m.freeze(lin);
    let n = m.n_unknowns();
    let mut sol = Solver::new(n);
    let mut last = f64::INFINITY;
    for k in [3e-4f64, 3e-5, 3e-6] {
        let w0 = (9.81 * k).sqrt();
        let we = m.consts.encounter.omega_e(w0);
        let wave = cobble::model::Wave::head(w0, we, 9.81);
        let hy = m.hulls.coeffs(we, m.consts.encounter.u_mps);
        m.assemble(
            &fz,
            C::new(0.0, we),
            &hy,
            Some((wave, C::new(0.0, 0.0), C::new(0.0, 0.0))),
            &mut sol,
        );
        let mut x = vec![C::new(0.0, 0.0); n];
        x[0] = C::new(1.0, -k * m.consts.x_c);
        x[1] = C::new(0.0, -k);
        let mut worst: f64 = 0.0;
        for r in 2..n {
            let ax: C = (0..n).map(|cc| sol.a[r * n + cc] * x[cc]).sum();
            let f = sol.b[r];
            let scale = f.norm().max(
                (0..n)
                    .map(|cc| (sol.a[r * n + cc] * x[cc]).norm())
                    .fold(0.0, f64::max),
            );
            if scale > 0.0 {
                worst = worst.max((ax - f).norm() / scale);
            }
        }
        let kl2 = (k * m.consts.l).powi(2);
        assert!(
            worst < 5.0 * kl2,
            "{name} k={k}: residual {worst:e} vs (kL)² {kl2:e}"
        );
        assert!(worst < last, "{name}: residual must shrink with k");
        last = worst;
    }
}

/// §18.2: a rigid, lossless cushion driven by a mass source at the bow end resonates at
/// j c/(2L).
#[test]
fn r18_2_rigid_lossless_modes() {
    let c = with(
        &common::craft("ses35_panel"),
        &[
            ("mass.mass", 1e15),
            ("mass.pitch_inertia", 1e18),
            ("fans.0.dq_dp", 0.0),
        ],
    );
    let m = Model::new(&c, &Condition::of_craft(&c));
    let df = 0.002;
    let grid: Vec<f64> = (1..=10_000).map(|i| i as f64 * df).collect();
    let peaks = bow_source_peaks(&m, &lossless(), &grid);
    for j in 1..=3 {
        let want = j as f64 * m.consts.c / (2.0 * m.consts.l);
        let got = nearest(&peaks, want);
        assert!((got - want).abs() <= df, "mode {j}: peak {got} vs {want}");
    }
}

/// §18.3: pitch excites only odd modes; heave excites no acoustic mode by volume.
#[test]
fn r18_3_parity() {
    let base = with(&common::craft("ses35_panel"), &[("fans.0.dq_dp", 0.0)]);
    for (clamp, drive, odd_only) in [
        ("mass.mass", 1usize, true),
        ("mass.pitch_inertia", 0, false),
    ] {
        let c = with(&base, &[(clamp, 1e18)]);
        let m = Model::new(&c, &Condition::of_craft(&c));
        let fz = m.freeze(&lossless());
        let mut sol = Solver::new(m.n_unknowns());
        let f = 4.3;
        let s = C::new(0.0, 2.0 * PI * f);
        let hy = m.hulls.coeffs(2.0 * PI * f, m.consts.encounter.u_mps);
        m.assemble(&fz, s, &hy, None, &mut sol);
        sol.b[drive] = C::new(1e6, 0.0);
        sol.solve().unwrap();
        let mu = |j: usize| sol.b[2 + j].norm();
        let big = (1..=m.consts.n_modes)
            .map(mu)
            .fold(0.0, f64::max)
            .max(mu(0));
        assert!(big > 0.0);
        for j in 1..=m.consts.n_modes {
            let responds = mu(j) > 1e-10 * big;
            if odd_only {
                assert_eq!(
                    responds,
                    j % 2 == 1,
                    "pitch drive, mode {j}: {}",
                    mu(j) / big
                );
            } else {
                assert!(!responds, "heave drive, mode {j}: {}", mu(j) / big);
            }
        }
    }
}

/// §18.4: the bag oracle. Hull clamped, leakage off, a constant compliance ∂V_c/∂p_c only:
/// the modal resonances converge with N to the roots of tan(κL) = −εκL.
#[test]
fn r18_4_bag_oracle() {
    let base = common::craft("ses35_bag");
    let c_air = {
        let m = Model::new(&base, &Condition::of_craft(&base));
        m.consts.v0 / (1.4 * (101325.0 + m.consts.p0))
    };
    let eps = 0.25;
    let mut mode1 = Vec::new();
    for n in [8, 24, 60] {
        let c = with(
            &base,
            &[
                ("mass.mass", 1e15),
                ("mass.pitch_inertia", 1e18),
                ("fans.0.dq_dp", 0.0),
                ("bag.dvc_dpc", eps * c_air),
                ("bag.dvc_dpb", 0.0),
                ("bag.dh_dpc", 0.0),
                ("bag.dh_dpb", 0.0),
                ("cushion.n_modes", n as f64),
            ],
        );
        let m = Model::new(&c, &Condition::of_craft(&c));
        let f = root_freqs(&m, &lossless());
        let (f1, f2) = (nearest(&f, 5.0), nearest(&f, 10.4));
        mode1.push(f1);
        let (want1, want2) = match n {
            8 => (5.033, 10.565),
            24 => (5.014, 10.472),
            _ => (5.008, 10.443),
        };
        assert!((f1 - want1).abs() < 0.002, "N={n}: mode 1 {f1} vs {want1}");
        assert!((f2 - want2).abs() < 0.004, "N={n}: mode 2 {f2} vs {want2}");
    }
    // converging from above towards the 1-D oracle root
    let c = 342.46;
    let l = 28.0;
    let g = |th: f64| th.tan() + eps * th;
    let (mut lo, mut hi) = (PI / 2.0 + 1e-9, PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let oracle = 0.5 * (lo + hi) * c / (2.0 * PI * l);
    assert!((oracle - 5.0036).abs() < 5e-4, "{oracle}");
    assert!(
        mode1.windows(2).all(|w| w[1] < w[0] && w[1] > oracle),
        "{mode1:?} → {oracle}"
    );
}

/// §18.5: the lossless panel mode-1 root equals √(ω1² + κ/(I55 + A55))/2π within 0.5 %.
#[test]
fn r18_5_pitch_coupling() {
    let c = with(&common::craft("ses35_panel"), &[("fans.0.dq_dp", 0.0)]);
    let m = Model::new(&c, &Condition::of_craft(&c));
    let k = &m.consts;
    let hy = m.hulls.coeffs(2.0 * PI * F_REF_HZ, k.encounter.u_mps);
    let kappa = 2.0 * k.rho0 * k.b * k.b * k.p0 / k.k1 * (2.0 * k.l * k.l / (PI * PI)).powi(2);
    assert!((kappa / 1.25e9 - 1.0).abs() < 0.01, "κ = {kappa:e}");
    let w1 = k.omega_j[1];
    let est = (w1 * w1 + kappa / (c.mass.pitch_inertia + hy.a[1][1])).sqrt() / (2.0 * PI);
    assert!((est - 6.334).abs() < 0.002, "{est}");
    let root = nearest(&root_freqs(&m, &lossless()), 6.3);
    assert!((root / est - 1.0).abs() < 0.005, "root {root} vs {est}");
}

/// §18.7: at the mean-flow balance with no vents and no bag flow, G_00 = ρ0(Q0/2 − p0 ∂Q/∂p).
#[test]
fn r18_7_k3_identity() {
    let (c, m, lin) = converged("ses35_panel");
    let fz = m.freeze(&lin);
    let k = &m.consts;
    let want = k.rho0 * (c.fans[0].q0 / 2.0 - k.p0 * c.fans[0].dq_dp);
    assert!(
        (fz.g[0] - want).abs() < 1e-10 * want,
        "{} vs {want}",
        fz.g[0]
    );
    assert!((mean_flow::k3(k, &lin) - 183.7).abs() < 0.05);
    assert!(lin.imbalance_kg_s == 0.0);
}

/// §18.8: model coherence is 1 and the cross-spectra obey S_yx = conj(S_xy),
/// |S_xy|² = S_xx S_yy.
#[test]
fn r18_8_model_spectra_are_single_input() {
    let (_, m, lin) = converged("ses35_bag");
    let f: Vec<f64> = (1..400).map(|i| i as f64 * 0.05).collect();
    let rao = m.rao(&lin, &f).unwrap();
    let hx = m.transfer(&rao, &Output::Pressure { x: -12.0 });
    let hy = m.transfer(&rao, &Output::Acceleration { x: 14.0 });
    let sxy = m.cross_spectrum(&rao, &hx, &hy, None, None);
    let syx = m.cross_spectrum(&rao, &hy, &hx, None, None);
    let sxx = m.cross_spectrum(&rao, &hx, &hx, None, None);
    let syy = m.cross_spectrum(&rao, &hy, &hy, None, None);
    let mut checked = 0;
    for i in 0..f.len() {
        assert!((syx[i] - sxy[i].conj()).norm() <= 1e-12 * sxy[i].norm());
        if sxx[i].re * syy[i].re < 1e-200 {
            continue; // the sea spectrum underflows at the lowest frequencies
        }
        checked += 1;
        let coh = sxy[i].norm_sqr() / (sxx[i].re * syy[i].re);
        assert!((coh - 1.0).abs() < 1e-10, "{coh}");
    }
    assert!(checked > 350, "{checked}");
}

/// §18.10: a lightly damped variant (N_R, Ā, ∂Q/∂p × 10⁻³): point-source |H| peaks at the
/// QEP roots (panel 1.826, 6.334, 12.236 Hz).
#[test]
fn r18_10_eigenvalues_against_frequency_response_peaks() {
    let (c, _, lin) = converged("ses35_panel");
    let c = with(&c, &[("fans.0.dq_dp", c.fans[0].dq_dp * 1e-3)]);
    let m = Model::new(&c, &Condition::of_craft(&c));
    let mut light = lin.clone();
    for e in [AP, FP] {
        light.n_r[e] *= 1e-3;
        light.a_bar[e] *= 1e-3;
    }
    let roots = root_freqs(&m, &light);
    let df = 0.002;
    let grid: Vec<f64> = (400..7000).map(|i| i as f64 * df).collect();
    let peaks = bow_source_peaks(&m, &light, &grid);
    for want in [1.826, 6.334, 12.236] {
        let r = nearest(&roots, want);
        let p = nearest(&peaks, want);
        assert!((r - want).abs() < 0.004, "root {r} vs {want}");
        assert!((p - r).abs() <= 2.0 * df, "peak {p} vs root {r}");
    }
}

/// §18.11: scaling any row by 10^{±6} changes no output beyond rounding.
#[test]
fn r18_11_row_scaling_independence() {
    let (_, m, lin) = converged("ses35_bag");
    let fz = m.freeze(&lin);
    let n = m.n_unknowns();
    let mut ws = m.workspace();
    let mut sol = Solver::new(n);
    for f in [0.5, 2.0, 5.0, 10.0, 17.0] {
        m.solve_at(&fz, f, &mut ws).unwrap();
        let reference = ws.sol.b.clone();
        for (row, scale) in [(0, 1e6), (1, 1e-6), (2, 1e6), (5, 1e-6), (n - 1, 1e6)] {
            let w = m.wave(f);
            let hy = m.hulls.coeffs(w.we, m.consts.encounter.u_mps);
            let (f3, f5) = m.hulls.excitation(w.we, w.w0, w.k, w.kx);
            m.assemble(&fz, C::new(0.0, w.we), &hy, Some((w, f3, f5)), &mut sol);
            for cc in 0..n {
                sol.a[row * n + cc] *= scale;
            }
            sol.b[row] *= scale;
            sol.solve().unwrap();
            let norm = reference.iter().map(|v| v.norm()).fold(0.0, f64::max);
            for (a, b) in sol.b.iter().zip(&reference) {
                assert!(
                    (a - b).norm() < 1e-9 * norm.max(b.norm()),
                    "f {f} row {row}"
                );
            }
        }
    }
}

/// A fan bandwidth is a first-order lag on the fan's conductance: far above the band the
/// response is the quasi-static fan's, and at the corner the fan term is exactly the
/// quasi-static one times 1/(1 + i) (checked on the fan's share of the assembled matrix).
#[test]
fn a_fan_bandwidth_is_a_first_order_lag_on_the_fan_conductance() {
    use cobble::model::lu::Solver;
    let c = common::craft("ses35_panel");
    let cond = Condition::of_craft(&c);
    let quasi = Model::new(&c, &cond);
    let lin = quasi.linearise(&c.solver, None).unwrap();
    let f = [1.0, 2.0, 5.0, 9.0];
    let base = quasi.rao(&lin, &f).unwrap();
    let lagged = |hz: f64| {
        let mut c = c.clone();
        c.fans[0].bandwidth_hz = Some(hz);
        Model::new(&c, &cond)
    };
    // far above the band: the quasi-static fan
    let wide = lagged(1e9).rao(&lin, &f).unwrap();
    for (a, b) in base.states.iter().zip(&wide.states) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).norm() <= 1e-8 * x.norm().max(1e-12), "{x} vs {y}");
        }
    }
    // at the corner: the continuity rows differ from the fan-free system by the fan term × 1/(1+i)
    let f_f = 2.0;
    let s = C::new(0.0, 2.0 * std::f64::consts::PI * f_f);
    let hy = quasi.hulls.coeffs(s.im, quasi.consts.encounter.u_mps);
    let n = quasi.n_unknowns();
    let assembled = |m: &Model, dq: f64| {
        let mut m = m.clone();
        m.consts.fans[0].2 = dq;
        let mut sol = Solver::new(n);
        m.assemble(&m.freeze(&lin), s, &hy, None, &mut sol);
        sol.a.clone()
    };
    let dq = quasi.consts.fans[0].2;
    let (q1, q0) = (assembled(&quasi, dq), assembled(&quasi, 0.0));
    let lag = lagged(f_f);
    let (l1, l0) = (assembled(&lag, dq), assembled(&lag, 0.0));
    let mut checked = 0;
    for i in 0..n * n {
        let quasi_term = q1[i] - q0[i];
        if quasi_term.norm() > 1e-9 * q1[i].norm().max(1.0) {
            let want = quasi_term / C::new(1.0, 1.0);
            let got = l1[i] - l0[i];
            assert!(
                (got - want).norm() <= 1e-9 * want.norm(),
                "{i}: {got} vs {want}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "{checked}");
    // and the response between: not the quasi-static one
    let mid = lagged(f_f).rao(&lin, &f).unwrap();
    let d = (mid.states[1][2] - base.states[1][2]).norm() / base.states[1][2].norm();
    assert!(d > 1e-3, "{d}");
}

/// The structured (diagonal + low-rank, Woodbury + Schur) solve equals the dense LU, for both
/// crafts, with the vent on (bias and feedback), and where it must decline (diagonal coupling).
#[test]
fn structured_solve_equals_dense_lu() {
    for (name, changes) in [
        ("ses35_bag", vec![]),
        ("ses35_panel", vec![]),
        (
            "ses35_bag",
            vec![("rcs.bias_area", 0.3), ("rcs.gain", 2e-5)],
        ),
    ] {
        let mut c = common::craft(name);
        if !changes.is_empty() {
            c.rcs.enabled = true;
        }
        let c = with(&c, &changes);
        let m = Model::new(&c, &Condition::of_craft(&c));
        let lin =
            cobble::model::mean_flow::close(&m.consts, c.mean_flow.closure, [0.05, 0.06]).unwrap();
        let fz = m.freeze(&lin);
        common::assert_structured_equals_dense(
            &m,
            &fz,
            &[0.05, 0.7, 1.9, 4.99, 6.1179, 10.3, 25.0, 39.0],
            1e-10,
            &format!("{name} {changes:?}"),
        );
    }
    // A fan with a bandwidth: its term in the low-rank factors takes the lag 1/(1 + s/ω_F).
    let mut c = common::craft("ses35_panel");
    c.fans[0].bandwidth_hz = Some(2.0);
    let m = Model::new(&c, &Condition::of_craft(&c));
    let lin = m.linearise(&c.solver, None).unwrap();
    common::assert_structured_equals_dense(
        &m,
        &m.freeze(&lin),
        &[0.05, 0.7, 1.9, 4.99, 6.1179, 10.3, 25.0, 39.0],
        1e-10,
        "ses35_panel, 2 Hz fan",
    );
    // Diagonal coupling: the structured solve declines, the dense one is used.
    let c = common::craft("ses35_panel");
    let mut c2 = c.clone();
    c2.cushion.modal_coupling = cobble::craft::ModalCoupling::Diagonal;
    let m = Model::new(&c2, &Condition::of_craft(&c2));
    let lin = m.linearise(&c2.solver, None).unwrap();
    let fz = m.freeze(&lin);
    let mut ws = m.workspace();
    let w = m.wave(5.0);
    let hy = m.hulls.coeffs(w.we, m.consts.encounter.u_mps);
    m.assemble(&fz, C::new(0.0, w.we), &hy, None, &mut ws.sol);
    assert!(!cobble::model::structured::solve(
        &m,
        &fz,
        C::new(0.0, w.we),
        &mut ws.sol,
        &mut ws.scratch
    ));
    // §6.6: the diagonal form gives a mode-1 root of 5.84 Hz (ζ 0.184) for the panel.
    let r = cobble::model::modes::resonances(&m, &fz, 14.0);
    let r1 = r
        .iter()
        .min_by(|a, b| (a.f_d_hz - 5.84).abs().total_cmp(&(b.f_d_hz - 5.84).abs()))
        .unwrap();
    assert!(
        (r1.f_d_hz - 5.84).abs() < 0.06 && (r1.zeta - 0.184).abs() < 0.015,
        "{r1:?}"
    );
}
