//! The nonlinear time-domain model (issue 12) against the frequency-domain model it must
//! reduce to: the rest state, air-mass conservation, free decay at the linear roots, small-wave
//! transfer functions, and the convergence order of the integration through the leakage kink.

use crate::common;

use std::f64::consts::PI;

use cobble::craft::Craft;
use cobble::model::lu::Solver;
use cobble::model::modes::{eigenvalues, F_REF_HZ};
use cobble::model::nonlinear::plant::{HEAVE, HEAVE_RATE, MU, PITCH, PITCH_RATE};
use cobble::model::nonlinear::{max_step, Calm, Integrator, Plant};
use cobble::model::{Condition, Linearisation, Model, Output};
use cobble::sea::Spectrum;
use num_complex::Complex64 as C;

/// The reference crafts, and the panel craft with a 2 Hz fan bandwidth (`fans.0.bandwidth_hz`:
/// an extra state in the time domain, a rational term in the frequency domain).
fn crafts_and_a_lagged_fan() -> Vec<(&'static str, Craft)> {
    let mut lagged = common::craft("ses35_panel");
    lagged.fans[0].bandwidth_hz = Some(2.0);
    vec![
        ("ses35_panel", common::craft("ses35_panel")),
        ("ses35_bag", common::craft("ses35_bag")),
        ("ses35_panel, 2 Hz fan", lagged),
    ]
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
        let c = common::craft(name);
        let (model, _, plant) = calm(&c, 45.0);
        let y = plant.rest();
        let mut dy = vec![0.0; y.len()];
        let w = vec![0.0; plant.n_drive(0)];
        let flows = plant.derivative(&y, &w, &mut dy);
        // the mean-flow balance of MODEL.md §9.1 holds in the nonlinear leakage and fan laws
        let inflow = model.consts.fan_mass_flow();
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
        let c = common::craft(name);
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
    for (name, c) in crafts_and_a_lagged_fan() {
        let (model, lin, plant) = calm(&c, 45.0);
        let fz = model.freeze(&lin);
        let hy = model
            .hulls
            .coeffs(2.0 * PI * F_REF_HZ, model.consts.encounter.u_mps);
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
            // a lagged fan's state: ρ0 ∂Q/∂p times its lagged outlet pressure
            let k = &model.consts;
            let mut i_fan = plant.i_fan_lag();
            for &(xf, _, dq, lag) in &k.fans {
                if let Some(w) = lag {
                    let p: C = (0..=k.n_modes).map(|j| v[2 + j] * k.r(j, xf)).sum();
                    y[i_fan] = (k.rho0 * dq * k.p0 * p / (1.0 + s / w)).re;
                    i_fan += 1;
                }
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

/// Runs the time-domain model of `c` (sea of the craft file with H_s = `hs`) for `duration` s
/// at 400 Hz (true signals are not anti-alias filtered: the rate keeps folding out of 1–12 Hz)
/// into a CSV and reads it back as a trial.
fn simulated_trial(
    c: &Craft,
    hs: f64,
    duration: f64,
    seed: u64,
) -> (cobble::trial::Trial, cobble::synth::SynthSpec) {
    use cobble::model::channels::{craft_channels, map_channels};
    use cobble::synth::{simulate_log, Engine, SynthSpec};
    let mut cond = Condition::of_craft(c);
    cond.sea = Spectrum::pm(hs, cond.sea.tp);
    let mut c = c.clone();
    c.synth.flutter_area_rms = [0.0, 0.0]; // the sea alone (flutter on a shut seal rectifies)
    let c = &c;
    let spec = SynthSpec {
        engine: Engine::Nonlinear,
        max_dt_s: None,
        craft: c.clone(),
        condition: cond,
        // true signals: no prefilter
        channels: map_channels(c, &craft_channels(c))
            .unwrap()
            .into_iter()
            .map(|mut ch| {
                ch.prefilter = None;
                ch
            })
            .collect(),
        duration_s: duration,
        seed,
        extra: Vec::new(),
        name: None,
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("td.csv");
    simulate_log(&spec, 400.0, &path).unwrap();
    let trial = cobble::ingest::read_trial(&path, &Default::default()).unwrap();
    (trial, spec)
}

/// Share of the 1–12 Hz Welch bins of each channel of a time-domain run at `hs` (each craft's
/// own T_p) in which the frequency-domain spectrum lies within the χ² 95 % interval.
/// Also the ratio time domain / frequency domain of the spectrum summed over each 1 Hz band
/// from 1 to 12 Hz.
fn spectra_within_chi2(hs: f64) -> Vec<(String, String, f64, Vec<f64>)> {
    let mut out = Vec::new();
    use cobble::spectral::{chi2_interval_factors, estimate, Pairs, WelchConfig};
    for name in ["ses35_panel", "ses35_bag"] {
        let c = common::craft(name);
        let (trial, spec) = simulated_trial(&c, hs, 300.0, 1);
        let mut cfg = WelchConfig::new(trial.fs_hz);
        cfg.nperseg = 2048;
        let est = estimate(&trial, &cfg, &Pairs::AutoOnly).unwrap();
        // the model with every input of the run (sea and seal flutter), no prefilter
        let expected = cobble::synth::expected::Expected::new(&spec).unwrap();
        let (lo, hi) = chi2_interval_factors(est.edof, 0.95);
        let df = trial.fs_hz / cfg.nperseg as f64;
        let window = cfg.window.periodic(cfg.nperseg);
        let offs = cobble::spectral::bin_offsets(df, 4, 16);
        let weight = cobble::spectral::spectral_weights(&window, trial.fs_hz, &offs);
        for (i, ch) in spec.channels.iter().enumerate() {
            assert_eq!(trial.channels[i].name, ch.name);
            let (mut inside, mut total) = (0, 0);
            let mut bands = [(0.0, 0.0); 11];
            for (b, &f) in est.freqs_hz.iter().enumerate() {
                if !(1.0..=12.0).contains(&f) {
                    continue;
                }
                // the model seen through the Hann window (its spectral weight over ±4 bins)
                let fine: Vec<f64> = offs.iter().map(|d| (f + d).abs().max(1e-3)).collect();
                let s: f64 = expected
                    .analog(i, i, &fine)
                    .unwrap()
                    .iter()
                    .zip(&weight)
                    .map(|(v, w)| v.re * w)
                    .sum();
                let m = est.values[i][b].re;
                let band = ((f - 1.0) as usize).min(10);
                bands[band].0 += m;
                bands[band].1 += s;
                total += 1;
                if s >= lo * m && s <= hi * m {
                    inside += 1;
                }
            }
            let share = inside as f64 / total as f64;
            println!(
                "{name} Hs {hs} {}: {inside}/{total} bins in the 95 % interval",
                ch.name
            );
            let ratios = bands.iter().map(|(t, f)| t / f).collect();
            out.push((name.to_string(), ch.name.clone(), share, ratios));
        }
    }
    out
}

#[test]
fn small_waves_give_the_frequency_domain_spectra() {
    // σ of the gaps ≈ 5 mm: no seal gap opens or closes
    for (craft, channel, share, _) in spectra_within_chi2(0.02) {
        assert!(share >= 0.9, "{craft} {channel}: {share}");
    }
}

#[test]
fn a_sea_where_the_gaps_shut_at_times_gives_the_frequency_domain_spectra() {
    // Hs 0.1 m: σ of the gaps ≈ 2.6 cm, so the bag's stern gap (3 cm mean) is shut about 12 % of
    // the time and the panel's bow gap never, its immersed stern seldom opens. Both crafts stay
    // inside the χ² interval in 79–93 % of the 1–12 Hz bins and within 20 % over every 1 Hz band
    // (measured: 0.86–1.20). The bag's largest are 5–9 Hz at the stern, where the Hs 0.2 m
    // test below finds the band shift growing.
    for (craft, channel, share, bands) in spectra_within_chi2(0.1) {
        println!("{craft} {channel}: {share:.3}, band ratios {bands:.3?}");
        assert!(share >= 0.75, "{craft} {channel}: {share}");
        assert!(
            bands.iter().all(|r| (0.8..=1.25).contains(r)),
            "{craft} {channel}: {bands:?}"
        );
    }
}

#[test]
fn moderate_seas_give_the_frequency_domain_spectra_for_the_panel_not_band_by_band_for_the_bag() {
    // Hs 0.2 m: the gaps (σ ≈ 5 cm) shut and open. The panel's spectra stay inside the χ²
    // interval in 84–89 % of the bins and within 20 % over every 1 Hz band from 2 to 8 Hz (heave
    // and the first acoustic mode). The bag's total std agrees (see the Hs test below), but its
    // stern gap (3 cm mean) is in and out of the water half the time and the time domain moves
    // energy between bands: 61–79 % of the bins inside, band ratios 0.9–1.7 (most at 5–8 Hz at
    // the stern); below 2 Hz the panel's time domain has up to 1.5× the small energy there —
    // difference and sum frequencies of the leakage nonlinearity, which a describing function
    // cannot make.
    for (craft, channel, share, bands) in spectra_within_chi2(0.2) {
        println!("{craft} {channel}: band ratios {bands:.3?}");
        if craft == "ses35_panel" {
            assert!(share >= 0.8, "{craft} {channel}: {share}");
            assert!(
                bands[1..7].iter().all(|r| (0.8..=1.2).contains(r)),
                "{craft} {channel}: {bands:?}"
            );
        } else {
            assert!(share >= 0.55, "{craft} {channel}: {share}");
            assert!(
                bands.iter().all(|r| (0.8..=1.8).contains(r)),
                "{craft} {channel}: {bands:?}"
            );
        }
    }
}

/// The complex amplitude at angular frequency `w` of `y` sampled every `dt` from `t0` over an
/// integer number of periods: (2/M) Σ y e^{−iωt}.
fn amplitude(y: &[f64], t0: f64, dt: f64, w: f64) -> C {
    let m = y.len() as f64;
    y.iter()
        .enumerate()
        .map(|(n, v)| C::from_polar(*v, -w * (t0 + n as f64 * dt)))
        .sum::<C>()
        * (2.0 / m)
}

#[test]
fn regular_small_waves_give_the_transfer_functions() {
    use cobble::model::nonlinear::Sines;
    let freqs = [1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0];
    for (name, c) in crafts_and_a_lagged_fan() {
        let (model, lin, plant) = calm(&c, 45.0);
        let waves: Vec<(f64, f64, f64)> = freqs
            .iter()
            .enumerate()
            .map(|(i, &f)| (1e-4, f, 0.7 * i as f64))
            .collect();
        let mut drive = Sines::new(&model, &plant, &waves, &[]);
        let dt = 1e-3;
        let mut it = Integrator::new(&plant, plant.rest(), 0.0, dt, &[]);
        // 20 s to settle, then 10 s: every component has an integer number of periods
        while it.time() < 20.0 - 0.5 * dt {
            it.step(&mut drive).unwrap();
        }
        let mut outs: Vec<(&str, Output)> = vec![
            ("p_aft", Output::Pressure { x: -12.0 }),
            ("p_fwd", Output::Pressure { x: 12.0 }),
            ("acc_bow", Output::Acceleration { x: 14.0 }),
            ("acc_cg", Output::Acceleration { x: 0.0 }),
        ];
        if plant.i_bag().is_some() {
            outs.push(("p_bag", Output::BagPressure));
        }
        let mut rec = vec![Vec::new(); outs.len()];
        let t0 = it.time();
        for _ in 0..10_000 {
            for (r, (_, o)) in rec.iter_mut().zip(&outs) {
                r.push(it.output(&mut drive, o));
            }
            it.step(&mut drive).unwrap();
        }
        let rao = model.rao(&lin, &freqs).unwrap();
        for ((label, o), r) in outs.iter().zip(&rec) {
            let h = model.transfer(&rao, o);
            for (q, &f) in freqs.iter().enumerate() {
                let got =
                    amplitude(r, t0, dt, 2.0 * PI * f) / C::from_polar(waves[q].0, waves[q].2);
                let want = h[q];
                let mag = got.norm() / want.norm() - 1.0;
                let deg = (got / want).arg().to_degrees();
                assert!(
                    mag.abs() < 0.01 && deg.abs() < 1.0,
                    "{name} {label} at {f} Hz: time domain {:.5e} @ {:.2}°, frequency domain {:.5e} @ {:.2}°",
                    got.norm(),
                    got.arg().to_degrees(),
                    want.norm(),
                    want.arg().to_degrees()
                );
            }
        }
    }
}

#[test]
fn step_halving_converges_through_the_leakage_kink() {
    use cobble::model::nonlinear::Sines;
    let c = common::craft("ses35_panel");
    let (model, _, plant) = calm(&c, 45.0);
    // waves that open the planing stern's gap (mean −0.10 m) for part of every cycle, with the
    // cushion staying above ambient (the orifice's √p is smooth there)
    let waves = [(0.06, 2.0, 0.0), (0.09, 5.3, 1.0)];
    // the heave [m] and uniform pressure [Pa] every millisecond over 3 s, and the share of the
    // time the stern gap is open
    let run = |dt: f64| {
        let mut drive = Sines::new(&model, &plant, &waves, &[]);
        let mut it = Integrator::new(&plant, plant.rest(), 0.0, dt, &[]);
        let per_ms = (1e-3 / dt).round() as usize;
        let (mut open, mut rec) = (0usize, Vec::new());
        for n in 0..3000 * per_ms {
            let f = it.refresh(&mut drive);
            if f.gap[0] > 0.0 {
                open += 1;
            }
            if n % per_ms == 0 {
                rec.push((it.state()[HEAVE], plant.consts.p0 * it.state()[MU]));
            }
            it.step(&mut drive).unwrap();
        }
        (rec, open as f64 / (3000 * per_ms) as f64)
    };
    let (reference, open) = run(1e-3 / 128.0);
    // the stern gap really opens and closes: the kink is crossed twice per wave cycle
    assert!(open > 0.05 && open < 0.95, "stern open {open:.2}");
    let err = |dt: f64| {
        let (rec, _) = run(dt);
        rec.iter().zip(&reference).fold(0.0f64, |m, (a, b)| {
            m.max(((a.0 - b.0) / 0.05).abs())
                .max(((a.1 - b.1) / 1000.0).abs())
        })
    };
    let dts = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    let e: Vec<f64> = dts.iter().map(|&dt| err(dt)).collect();
    let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let shown: Vec<String> = e.iter().map(|v| format!("{v:.2e}")).collect();
    println!("largest scaled errors against a 1/128 ms reference {shown:?}, orders {orders:.2?}");
    // each halving gains accuracy, and by ≥ 2.5 orders on average: the kink costs the
    // fourth order only at the steps that cross it, where the gain scatters (1.8 … 3.9 here)
    let mean = (e[0] / e[e.len() - 1]).log2() / (e.len() - 1) as f64;
    assert!(
        orders.iter().all(|&p| p > 1.0) && mean > 2.5,
        "orders {orders:?} (mean {mean:.2}) from errors {e:?}"
    );
}

/// `limit-cycles` of `c` over `axis` at zero speed in calm water: p_aft watched for 60 s, roots
/// up to 20 Hz.
fn sweep_at_rest(c: &Craft, axis: &cobble::design::Axis) -> cobble::design::limit_cycles::Study {
    use cobble::design::limit_cycles::{run, Watch};
    let calm_at_rest = |c: &Craft| {
        let mut cond = Condition::of_craft(c);
        cond.u_mps = 0.0;
        cond.sea = Spectrum::pm(0.0, cond.sea.tp);
        Ok(cond)
    };
    let watch = Watch {
        x_ref: -12.0,
        duration_s: 60.0,
        fmax_hz: 20.0,
    };
    run(c, &calm_at_rest, axis, &watch)
}

#[test]
fn an_unstable_fan_slope_grows_into_a_limit_cycle_at_the_linear_onset() {
    use cobble::design::Axis;
    use cobble::model::nonlinear::limit_cycle::Outcome;
    let c = common::craft("ses35_panel");
    let axis: Axis = "fans.0.dq_dp=-0.015:0.03:12".parse().unwrap();
    let study = sweep_at_rest(&c, &axis);
    for (v, p) in &study.points {
        let p = p.as_ref().unwrap();
        println!(
            "{v:+.4}: max Re {:+.3} /s at {:.2} Hz; growth {:+.3} /s; {} amp {:?} Pa heave {:?} m at {:?} Hz; hb {:?}",
            p.max_re_per_s, p.root_freq_hz, p.run.growth_per_s, p.run.outcome, p.run.amplitude_pa, p.run.amplitude_heave_m, p.run.freq_hz, p.hb
        );
    }
    println!(
        "onsets: linear {:?}, time domain {:?}",
        study.onset_linear, study.onset_time_domain
    );
    let mut unstable = 0;
    for (v, p) in &study.points {
        let p = p.as_ref().unwrap();
        if p.max_re_per_s < 0.0 {
            assert_eq!(p.run.outcome, Outcome::Decays, "{v}");
            assert!(p.hb.is_none(), "{v}");
            continue;
        }
        assert_ne!(p.run.outcome, Outcome::Decays, "{v}");
        unstable += 1;
        if unstable <= 2 {
            // just past the onset: a bounded periodic cycle at the heave–uniform root, where
            // harmonic balance puts it
            assert_eq!(p.run.outcome, Outcome::LimitCycle, "{v}");
            let (amp, f) = (p.run.amplitude_pa.unwrap(), p.run.freq_hz.unwrap());
            let (hb_amp, hb_f) = p.hb.unwrap();
            assert!(
                (hb_amp / amp - 1.0).abs() < 0.15,
                "{v}: {hb_amp} vs {amp} Pa"
            );
            assert!((hb_f / f - 1.0).abs() < 0.02, "{v}: {hb_f} vs {f} Hz");
            assert!(
                (f / p.root_freq_hz - 1.0).abs() < 0.05,
                "{v}: {f} vs root {}",
                p.root_freq_hz
            );
        }
    }
    assert!(unstable >= 2);
    let (lin, td) = (
        study.onset_linear.unwrap(),
        study.onset_time_domain.unwrap(),
    );
    assert!(
        (lin - td).abs() < 0.02 * (axis.hi - axis.lo),
        "onsets {lin} vs {td}"
    );
}

/// With a fan bandwidth (2 Hz), the stall-side slope no longer feeds the high acoustic modes:
/// every value whose linear roots (`modes`, the lag as an extra unknown) have a positive real
/// part grows into a bounded periodic oscillation, over the whole sweep, and the onset is where
/// the roots cross. (Quasi-static, the 18 Hz mode goes unstable from +0.023 and the oscillation
/// is irregular: the test above checks only the first values past the onset.)
#[test]
fn a_fan_with_a_bandwidth_cycles_wherever_a_root_is_unstable() {
    use cobble::design::Axis;
    use cobble::model::nonlinear::limit_cycle::Outcome;
    let mut c = common::craft("ses35_panel");
    c.fans[0].bandwidth_hz = Some(2.0);
    let axis: Axis = "fans.0.dq_dp=-0.015:0.03:12".parse().unwrap();
    let study = sweep_at_rest(&c, &axis);
    let mut unstable = 0;
    for (v, p) in &study.points {
        let p = p.as_ref().unwrap();
        println!(
            "{v:+.4}: max Re {:+.3} /s at {:.2} Hz; growth {:+.3} /s; {} amp {:?} Pa at {:?} Hz",
            p.max_re_per_s,
            p.root_freq_hz,
            p.run.growth_per_s,
            p.run.outcome,
            p.run.amplitude_pa,
            p.run.freq_hz
        );
        if p.max_re_per_s < 0.0 {
            assert_eq!(p.run.outcome, Outcome::Decays, "{v}");
            continue;
        }
        unstable += 1;
        assert_eq!(p.run.outcome, Outcome::LimitCycle, "{v}");
        // the unstable root is the heave–uniform one, and its growth rate is the time domain's
        assert!(
            (1.0..3.0).contains(&p.root_freq_hz),
            "{v}: {}",
            p.root_freq_hz
        );
        if unstable <= 3 {
            assert!(
                (p.run.growth_per_s / p.max_re_per_s - 1.0).abs() < 0.1,
                "{v}: growth {} vs root {}",
                p.run.growth_per_s,
                p.max_re_per_s
            );
        }
    }
    assert!(unstable >= 4, "{unstable}");
    let (lin, td) = (
        study.onset_linear.unwrap(),
        study.onset_time_domain.unwrap(),
    );
    println!("onsets: linear {lin}, time domain {td}");
    assert!(
        (lin - td).abs() < 0.02 * (axis.hi - axis.lo),
        "onsets {lin} vs {td}"
    );
    // the lag moves the onset up (the lagged conductance is smaller at the cycle's frequency)
    assert!(lin > 0.0125, "{lin}");
}

/// The describing functions against the time domain over H_s (thesis Chapter 5). Each point is
/// 1800 s: the std of a shorter record scatters by more than the panel's trend (2.4 % at 300 s,
/// where an earlier version of this test found "no trend").
#[test]
fn the_describing_functions_overpredict_the_uniform_pressure_in_high_seas() {
    use cobble::synth::nonlinear::against_describing_functions;
    let hs = [0.1, 0.5, 1.0, 1.5];
    for name in ["ses35_panel", "ses35_bag"] {
        let c = common::craft(name);
        let rows: Vec<_> = std::thread::scope(|s| {
            let runs: Vec<_> = hs
                .iter()
                .map(|&h| {
                    let c = &c;
                    s.spawn(move || {
                        let mut cond = Condition::of_craft(c);
                        cond.sea = Spectrum::pm(h, cond.sea.tp);
                        against_describing_functions(c, &cond, 1800.0, 1).unwrap()
                    })
                })
                .collect();
            runs.into_iter().map(|r| r.join().unwrap()).collect()
        });
        let mut ratios = Vec::new();
        for r in &rows {
            let ratio = r.std_pu_td_pa / r.std_pu_df_pa;
            println!(
                "{name} Hs {}: std p_u TD {:.1} DF {:.1} Pa (ratio {ratio:.3}); sigma stern {:.4}/{:.4}, bow {:.4}/{:.4} m",
                r.hs_m, r.std_pu_td_pa, r.std_pu_df_pa, r.sigma_td_m[0], r.sigma_df_m[0], r.sigma_td_m[1], r.sigma_df_m[1]
            );
            ratios.push(ratio);
            // both models agree on the rms of each seal gap
            for e in 0..2 {
                let q = r.sigma_td_m[e] / r.sigma_df_m[e];
                assert!(
                    (q - 1.0).abs() < 0.03,
                    "{name} Hs {}: gap {e} ratio {q}",
                    r.hs_m
                );
            }
        }
        // the thesis's finding for both crafts: equal in low seas (within the 1 % scatter of an
        // 1800 s std), over-predicted by the linearised leakage in high seas
        assert!((ratios[0] - 1.0).abs() < 0.025, "{name} {ratios:?}");
        assert!(ratios[3] < 0.99, "{name} {ratios:?}");
        let peak = ratios.iter().copied().fold(f64::MIN, f64::max);
        assert!(ratios[3] < peak - 0.04, "{name} {ratios:?}");
        if name == "ses35_bag" {
            // the bag's stern gap is open in calm water: the ratio falls from the start
            assert!(ratios.windows(2).all(|w| w[1] < w[0] + 0.01), "{ratios:?}");
            assert!(ratios[3] < 0.9, "{ratios:?}");
        } else {
            // the panel's immersed stern leaks in bursts at moderate seas: the time domain has
            // more variance there before the over-prediction takes over
            assert!(ratios[1] > ratios[0] + 0.02, "{ratios:?}");
        }
    }
}

/// std of channel `name` of a time-domain run of `c` (its own sea, no flutter), `duration` s.
fn td_std(c: &Craft, name: &str, duration: f64) -> f64 {
    let (trial, _) = simulated_trial(c, c.sea.hs, duration, 1);
    let ch = trial.channel(name).unwrap();
    let n = ch.samples.len() as f64;
    let m = ch.samples.iter().sum::<f64>() / n;
    (ch.samples.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt()
}

#[test]
fn the_optimised_ride_control_gives_the_predicted_improvement_in_the_time_domain() {
    use cobble::design::optimise::{optimise, Objective, Problem};
    use cobble::design::{evaluate, Axis};
    // the bag craft with a 20 Hz louvre at the aft pressure tap, fed back the pressure there;
    // a bias opening of 1 m² and a 2 m² louvre, so the area neither shuts nor runs away (the
    // frequency-domain model takes the clamp by its describing function, the time domain as it is)
    let mut c = common::craft("ses35_bag");
    c.rcs.enabled = true;
    c.rcs.x = -12.0;
    c.rcs.tap_x = Some(-12.0);
    c.rcs.bandwidth_hz = Some(20.0);
    c.rcs.bias_area = 1.0;
    c.rcs.max_area = Some(2.0);
    c.synth.flutter_area_rms = [0.0, 0.0];
    let condition = |c: &Craft| Ok::<_, String>(Condition::of_craft(c));
    let objective: Objective = "std:p_aft".parse().unwrap();
    let axes = vec![Axis {
        key: "rcs.gain".into(),
        lo: 0.0,
        hi: 1e-3,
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
    let g = opt.best.values[0];
    let with = cobble::craft::set_number(&c, "rcs.gain", g).unwrap();
    let fd = |c: &Craft| {
        evaluate(c, &Condition::of_craft(c), None, 20.0)
            .unwrap()
            .sensor("p_aft")
            .unwrap()
            .std
    };
    let predicted = 1.0 - fd(&with) / fd(&c);
    let td = 1.0 - td_std(&with, "p_aft", 300.0) / td_std(&c, "p_aft", 300.0);
    println!("gain {g:.3e}: predicted improvement {predicted:.3}, time domain {td:.3}");
    assert!(predicted > 0.1, "{predicted}");
    assert!(
        (td / predicted - 1.0).abs() < 0.15,
        "time domain {td} vs predicted {predicted}"
    );
}

/// The thesis's zero-speed panel trial pitched about a point near the stern (the bow
/// acceleration much larger than the stern's, in phase); the reference craft, fore–aft
/// symmetric with its cushion centre at the CG, cycles in heave. Moving the cushion centre
/// forward of the CG (x_c > 0) gives the uniform pressure a pitch moment, and the same
/// stall-side limit cycle pitches in phase with its heave, its node aft: the mechanism the
/// thesis's observation implies (figures/README.md, fig2_26).
#[test]
fn a_cushion_centre_forward_of_the_cg_pitches_the_zero_speed_cycle_about_a_point_aft() {
    use cobble::model::nonlinear::step_for_rate;
    let fs = 100.0;
    let mut ratios = Vec::new();
    for x_c in [0.0, 2.0, 5.0] {
        let mut c = common::craft("ses35_panel");
        cobble::craft::set_in_place(&mut c, "fans.0.dq_dp", 0.011).unwrap();
        cobble::craft::set_in_place(&mut c, "cushion.x_centre_from_cg", x_c).unwrap();
        let (_, _, plant) = calm(&c, 0.0);
        let (dt, per) = step_for_rate(fs, max_step(&plant));
        let mut y = plant.rest();
        y[MU] += 1e-3;
        let mut it = Integrator::new(&plant, y, 0.0, dt, &[]);
        let mut drive = Calm;
        // 100 s: the cycle has grown and settled; the last 20 s are measured
        let (mut bow, mut stern, mut pu) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..(100.0 * fs) as usize {
            if k >= (80.0 * fs) as usize {
                bow.push(it.output(&mut drive, &Output::Acceleration { x: 14.0 }));
                stern.push(it.output(&mut drive, &Output::Acceleration { x: -14.0 }));
                pu.push(it.state()[MU]);
            }
            for _ in 0..per {
                it.step(&mut drive).unwrap();
            }
        }
        let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
        let corr = bow.iter().zip(&stern).map(|(a, b)| a * b).sum::<f64>()
            / (bow.len() as f64 * rms(&bow) * rms(&stern));
        let r = rms(&stern) / rms(&bow);
        println!(
            "x_c {x_c} m: bow {:.3} m/s², stern/bow {r:.3}, correlation {corr:.3}, μ_u rms {:.4}",
            rms(&bow),
            rms(&pu)
        );
        // a cycle, not a decay, in every case; bow and stern in phase
        assert!(rms(&pu) > 0.01, "x_c {x_c}: μ_u rms {}", rms(&pu));
        assert!(corr > 0.9, "x_c {x_c}: correlation {corr}");
        ratios.push(r);
    }
    // symmetric: heave, bow and stern alike; forward: the stern moves less and less
    assert!((ratios[0] - 1.0).abs() < 0.1, "{ratios:?}");
    assert!(
        ratios[1] < 0.7 && ratios[2] < 0.4 && ratios[2] < ratios[1],
        "{ratios:?}"
    );
}
