//! The short-crested sea of MODEL.md §11.7 (`sea.spreading_s` > 0): every heading of the
//! cos^{2s} spreading is an independent input of the model, the synthesis and the time domain.
//! Checked against the sea's m0, an independent spreading integral for the coherence of two
//! wave probes, the beam average written as an integral, the long-crested limit, a finer
//! heading quadrature, and synthetic records (linear and nonlinear engines) of such a sea.

use cobble::craft::Craft;
use cobble::model::consts::{Heading, HEADINGS};
use cobble::model::quadrature::trapezoid;
use cobble::model::{Condition, Input, Model, Output};
use cobble::sea::Spectrum;
use num_complex::Complex64 as C;
use std::f64::consts::PI;
use std::path::PathBuf;

fn craft(name: &str, s: f64) -> Craft {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut c = Craft::load(&root.join(format!("trials/crafts/{name}.toml"))).unwrap();
    c.sea.spreading_s = s;
    c
}

/// The model of `c` at speed `kn` [kn] and its converged linearisation.
fn model(c: &Craft, kn: f64) -> (Model, cobble::model::Linearisation) {
    let mut cond = Condition::of_craft(c);
    cond.u_mps = kn * cobble::sea::MPS_PER_KNOT;
    let m = Model::new(c, &cond);
    let lin = m.linearise(&c.solver, None).unwrap();
    (m, lin)
}

/// The sea-driven auto-spectrum of `out` on `f` (no prefilter).
fn psd(m: &Model, lin: &cobble::model::Linearisation, out: &Output, f: &[f64]) -> Vec<f64> {
    let raos = m.sea_raos(&m.freeze(lin), f).unwrap();
    m.sea_cross_spectrum(&raos, (out, None), (out, None))
        .iter()
        .map(|v| v.re)
        .collect()
}

/// Simpson's rule of `g` on [a, b] with `n` (even) intervals.
fn simpson(g: impl Fn(f64) -> C, a: f64, b: f64, n: usize) -> C {
    let h = (b - a) / n as f64;
    let mut s = g(a) + g(b);
    for i in 1..n {
        s += g(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * (h / 3.0)
}

#[test]
fn the_headings_share_the_seas_energy_and_a_probe_keeps_its_m0() {
    let mut last_mean = f64::INFINITY;
    for s in [0.5, 1.0, 4.0, 100.0, 1e4] {
        let enc = cobble::sea::Encounter {
            u_mps: 23.0,
            g: 9.81,
        };
        let h = Heading::quadrature(s, enc);
        assert_eq!(h.len(), HEADINGS);
        let total: f64 = h.iter().map(|h| h.weight).sum();
        assert!((total - 1.0).abs() < 1e-12, "s {s}: shares sum to {total}");
        // the encounter map of each heading is the head sea's at U cos β
        for x in &h {
            assert!((x.encounter.u_mps - 23.0 * x.beta.cos()).abs() < 1e-12);
        }
        // the weights are the spreading's density at the headings
        for x in &h {
            let d = x.beta.cos().powf(2.0 * s) / h[0].beta.cos().powf(2.0 * s);
            assert!((x.weight / h[0].weight - d).abs() < 1e-9);
        }
        // a narrower spreading comes from closer ahead: E|β| falls with s
        let mean_beta: f64 = h.iter().map(|x| x.beta * x.weight).sum();
        println!("s {s}: E|β| {:.2}°", mean_beta.to_degrees());
        assert!(mean_beta < last_mean, "s {s}: E|β| {mean_beta}");
        last_mean = mean_beta;
    }
    assert!(Heading::quadrature(
        0.0,
        cobble::sea::Encounter {
            u_mps: 1.0,
            g: 9.81
        }
    )
    .is_empty());
    // A centre-line wave probe has |H| = 1 from every heading, so its variance is the sea's m0
    // = H_s²/16 whatever the spreading and the speed (the encounter map keeps energy).
    // log-spaced 1 mHz … 1 kHz: the head sea's tail reaches far up in encounter frequency
    let f: Vec<f64> = (0..=60000)
        .map(|i| 1e-3 * 10f64.powf(i as f64 / 10000.0))
        .collect();
    for kn in [0.0, 45.0] {
        for s in [0.0, 1.0, 4.0] {
            let c = craft("ses35_bag", s);
            let (m, lin) = model(&c, kn);
            let v = trapezoid(&f, &psd(&m, &lin, &Output::Wave { x: 0.0 }, &f));
            let m0 = c.sea.hs.powi(2) / 16.0;
            assert!(
                (v / m0 - 1.0).abs() < 5e-3,
                "{kn} kn, s {s}: probe variance {v} against m0 {m0}"
            );
        }
    }
}

#[test]
fn two_probes_at_zero_speed_lose_coherence_as_the_spreading_integral_says() {
    // At U = 0 every heading meets the wave frequency itself, so for probes Δx apart on the
    // centre line γ² = |∫ D(β) e^{i k Δx cos β} dβ|², D = cos^{2s}β / ∫cos^{2s}, k = ω²/g.
    let s = 1.0;
    let c = craft("ses35_panel", s);
    let (m, lin) = model(&c, 0.0);
    let (a, b) = (Output::Wave { x: -6.0 }, Output::Wave { x: 6.0 });
    let f: Vec<f64> = (0..8).map(|i| 0.2 + 0.05 * i as f64).collect();
    let raos = m.sea_raos(&m.freeze(&lin), &f).unwrap();
    let sab = m.sea_cross_spectrum(&raos, (&a, None), (&b, None));
    let saa = m.sea_cross_spectrum(&raos, (&a, None), (&a, None));
    let sbb = m.sea_cross_spectrum(&raos, (&b, None), (&b, None));
    let norm = simpson(
        |t| C::new(t.cos().powf(2.0 * s), 0.0),
        -PI / 2.0,
        PI / 2.0,
        4000,
    )
    .re;
    let mut smallest: f64 = 1.0;
    for (i, &fi) in f.iter().enumerate() {
        let k = (2.0 * PI * fi).powi(2) / 9.81;
        let want = simpson(
            |t| C::from_polar(t.cos().powf(2.0 * s), k * 12.0 * t.cos()),
            -PI / 2.0,
            PI / 2.0,
            4000,
        ) / norm;
        let g2 = sab[i].norm_sqr() / (saa[i].re * sbb[i].re);
        assert!(
            (g2 - want.norm_sqr()).abs() < 1e-3,
            "{fi} Hz: coherence {g2} against {}",
            want.norm_sqr()
        );
        // and the phase of the cross-spectrum is that of the spreading integral
        assert!(
            (sab[i] / saa[i].re / want - 1.0).norm() < 2e-3,
            "{fi} Hz phase"
        );
        smallest = smallest.min(g2);
    }
    assert!(smallest < 0.8, "the probes stay coherent: {smallest}");
}

#[test]
fn the_beam_factor_is_the_elevation_averaged_over_the_cushion_beam() {
    let c = craft("ses35_bag", 2.0);
    let (m, _) = model(&c, 45.0);
    let b = m.consts.b;
    for i in [0, 7, 15, 23] {
        for f in [1.0, 4.0, 9.0] {
            let w = m.wave_of(Input::WaveFrom(i), f);
            let beta = m.consts.headings[i].beta;
            // (1/b) ∫_{−b/2}^{b/2} e^{i k y sin β} dy
            let avg = simpson(
                |y| C::from_polar(1.0, w.k * y * beta.sin()),
                -b / 2.0,
                b / 2.0,
                2000,
            ) / b;
            assert!(
                (avg.re - w.beam).abs() < 1e-7 && avg.im.abs() < 1e-9,
                "heading {i}, {f} Hz: beam average {avg} against {}",
                w.beam
            );
            assert!((w.kx - w.k * beta.cos()).abs() < 1e-12);
            // the heading's own encounter map: ω_e = ω0 + ω0² U cos β / g
            let u = m.consts.encounter.u_mps * beta.cos();
            assert!((w.w0 + w.w0 * w.w0 * u / 9.81 - 2.0 * PI * f).abs() < 1e-9);
        }
    }
    // the head sea is the long-crested wave
    let head = m.wave(3.0);
    assert_eq!((head.kx, head.beam, head.hull), (head.k, 1.0, 1.0));
}

/// The largest relative difference of the auto-spectra of every sensor over 1–12 Hz.
fn worst_difference(
    a: &Model,
    la: &cobble::model::Linearisation,
    b: &Model,
    lb: &cobble::model::Linearisation,
    c: &Craft,
) -> f64 {
    let f: Vec<f64> = (0..=110).map(|i| 1.0 + 0.1 * i as f64).collect();
    let channels =
        cobble::model::channels::map_channels(c, &cobble::model::channels::craft_channels(c))
            .unwrap();
    let mut worst: f64 = 0.0;
    for ch in &channels {
        let (sa, sb) = (psd(a, la, &ch.output, &f), psd(b, lb, &ch.output, &f));
        let top = sb.iter().copied().fold(0.0, f64::max);
        for (x, y) in sa.iter().zip(&sb) {
            // relative to the channel's level in the band (nodes have no relative error)
            worst = worst.max((x - y).abs() / y.max(1e-3 * top));
        }
    }
    worst
}

#[test]
fn a_narrow_spreading_tends_to_the_long_crested_sea() {
    for name in ["ses35_panel", "ses35_bag"] {
        let long = craft(name, 0.0);
        let (ml, ll) = model(&long, 45.0);
        let mut last = f64::INFINITY;
        for s in [1.0, 100.0, 1e4] {
            let (mut m, _) = model(&craft(name, 1.0), 45.0);
            m.consts.headings = Heading::quadrature(s, m.consts.encounter);
            let lin = m.linearise(&long.solver, None).unwrap();
            let d = worst_difference(&m, &lin, &ml, &ll, &long);
            println!("{name} s {s}: worst difference {d:.4}");
            assert!(
                d < last,
                "{name}: s {s} is no closer ({d}) than the wider sea ({last})"
            );
            last = d;
        }
        assert!(last < 0.01, "{name}: cos^20000 differs by {last}");
    }
}

#[test]
fn the_heading_quadrature_is_converged() {
    // 24 headings against 96: the spectra every consumer forms (auto-spectra of every sensor
    // over 1–12 Hz, at 45 kn and s = 1, the widest spreading the bundled trials use).
    for name in ["ses35_panel", "ses35_bag"] {
        let c = craft(name, 1.0);
        let (m, lin) = model(&c, 45.0);
        let (mut fine, _) = model(&c, 45.0);
        fine.consts.headings = Heading::quadrature_n(1.0, fine.consts.encounter, 96);
        let lf = fine.linearise(&c.solver, None).unwrap();
        let d = worst_difference(&m, &lin, &fine, &lf, &c);
        println!("{name}: 24 against 96 headings, worst difference {d:.4}");
        assert!(d < 0.05, "{name}: {d}");
    }
}

#[test]
fn the_spreading_lowers_the_seal_gap_sigma_and_the_high_frequency_response() {
    // A short-crested sea spreads the energy over headings whose encounter frequencies are lower
    // (U cos β) and whose pumping is averaged over the beam: less relative motion at the seals
    // and less response above the 2 Hz peak than the long-crested sea of the same H_s.
    for name in ["ses35_panel", "ses35_bag"] {
        let (_, l0) = model(&craft(name, 0.0), 45.0);
        let (_, l1) = model(&craft(name, 1.0), 45.0);
        for e in 0..2 {
            assert!(
                l1.sigma[e] < 0.9 * l0.sigma[e],
                "{name} seal {e}: σ {} against {}",
                l1.sigma[e],
                l0.sigma[e]
            );
        }
    }
}

fn synth_spec(c: &Craft, duration_s: f64, seed: u64) -> cobble::synth::SynthSpec {
    use cobble::model::channels::{craft_channels, map_channels};
    cobble::synth::SynthSpec {
        engine: Default::default(),
        max_dt_s: None,
        condition: Condition::of_craft(c),
        craft: c.clone(),
        channels: map_channels(c, &craft_channels(c)).unwrap(),
        duration_s,
        seed,
        extra: vec![],
        name: Some("short_crested".into()),
    }
}

/// A 10-minute synthetic record of the bag craft at 45 kn in a cos² sea against the expected
/// recorded spectra of the same multi-input model: auto-spectra inside their χ² 95 % interval at
/// ≥ 90 % of the 0.5–20 Hz bins, and the coherence, which the headings bring below 1, within 3σ
/// of the model's at ≥ 90 % of them. The synthesis draws the headings independently.
#[test]
fn a_short_crested_synthetic_record_agrees_with_its_model() {
    use cobble::spectral::{chi2_interval_factors, estimate, Pairs, WelchConfig, Window};
    let sp = synth_spec(&craft("ses35_bag", 1.0), 600.0, 11);
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sc.parquet");
    cobble::synth::synthesise(&sp, &log).unwrap();
    let trial = cobble::ingest::read_trial(&log, &Default::default()).unwrap();
    assert_eq!(
        trial.metadata.extra.get("spreading_s").map(String::as_str),
        Some("1")
    );
    let cfg = WelchConfig::new(100.0);
    let est = estimate(&trial, &cfg, &Pairs::All).unwrap();
    let exp = cobble::synth::expected::Expected::new(&sp).unwrap();
    let w = Window::Hann.periodic(cfg.nperseg);
    let idx: Vec<usize> = (0..est.freqs_hz.len())
        .filter(|&k| (0.5..=20.0).contains(&est.freqs_hz[k]))
        .collect();
    let bins: Vec<f64> = idx.iter().map(|&k| est.freqs_hz[k]).collect();
    let (lo, hi) = chi2_interval_factors(est.edof, 0.95);
    let n_d = est.n_effective();
    let want: Vec<Vec<C>> = (0..trial.channels.len())
        .map(|c| exp.welch(c, c, &bins, &w).unwrap())
        .collect();
    for (c, ch) in trial.channels.iter().enumerate() {
        let got = est.auto(c);
        let inside = idx
            .iter()
            .zip(&want[c])
            .filter(|(&k, s)| got[k] * lo <= s.re && s.re <= got[k] * hi)
            .count();
        let frac = inside as f64 / idx.len() as f64;
        assert!(frac >= 0.90, "{}: {:.1} % inside", ch.name, frac * 100.0);
    }
    let mut lowest: f64 = 1.0;
    for (x, y) in [(5, 3), (5, 4), (0, 2), (3, 0)] {
        let sxy = exp.welch(x, y, &bins, &w).unwrap();
        let coh = est.coherence(x, y).unwrap();
        let mut ok = 0;
        for (i, &k) in idx.iter().enumerate() {
            let g2 = (sxy[i].norm_sqr() / (want[x][i].re * want[y][i].re)).min(1.0);
            lowest = lowest.min(g2);
            let bias = (1.0 - g2).powi(2) / n_d;
            let sd = 2f64.sqrt() * g2.sqrt() * (1.0 - g2) / n_d.sqrt() + 1.0 / n_d;
            if (coh[k] - g2 - bias).abs() <= 3.0 * sd {
                ok += 1;
            }
        }
        let frac = ok as f64 / idx.len() as f64;
        let (nx, ny) = (&trial.channels[x].name, &trial.channels[y].name);
        assert!(
            frac >= 0.90,
            "{nx}/{ny}: coherence within 3σ at {:.1} %",
            frac * 100.0
        );
    }
    assert!(
        lowest < 0.5,
        "the model's coherence stays near 1 ({lowest})"
    );
}

/// The time-domain engine in a short-crested sea so low that no seal gap closes gives the
/// frequency-domain spectra (the same headings, the same beam and hull factors): each channel's
/// spectrum inside the χ² 95 % interval at ≥ 90 % of the 1–12 Hz bins of a 300 s run.
#[test]
fn small_short_crested_waves_give_the_frequency_domain_spectra_in_the_time_domain() {
    use cobble::model::channels::{craft_channels, map_channels};
    use cobble::spectral::{chi2_interval_factors, estimate, Pairs, WelchConfig};
    for name in ["ses35_panel", "ses35_bag"] {
        let mut c = craft(name, 1.0);
        c.synth.flutter_area_rms = [0.0, 0.0];
        let mut cond = Condition::of_craft(&c);
        cond.sea = Spectrum::pm(0.02, cond.sea.tp);
        let spec = cobble::synth::SynthSpec {
            engine: cobble::synth::Engine::Nonlinear,
            max_dt_s: None,
            craft: c.clone(),
            condition: cond,
            channels: map_channels(&c, &craft_channels(&c))
                .unwrap()
                .into_iter()
                .map(|mut ch| {
                    ch.prefilter = None;
                    ch
                })
                .collect(),
            duration_s: 300.0,
            seed: 5,
            extra: Vec::new(),
            name: None,
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("td.csv");
        cobble::synth::simulate_log(&spec, 400.0, &path).unwrap();
        let trial = cobble::ingest::read_trial(&path, &Default::default()).unwrap();
        let mut cfg = WelchConfig::new(trial.fs_hz);
        cfg.nperseg = 2048;
        let est = estimate(&trial, &cfg, &Pairs::AutoOnly).unwrap();
        let expected = cobble::synth::expected::Expected::new(&spec).unwrap();
        let (lo, hi) = chi2_interval_factors(est.edof, 0.95);
        let df = trial.fs_hz / cfg.nperseg as f64;
        let window = cfg.window.periodic(cfg.nperseg);
        let offs = cobble::spectral::bin_offsets(df, 4, 16);
        let weight = cobble::spectral::spectral_weights(&window, trial.fs_hz, &offs);
        for (i, ch) in spec.channels.iter().enumerate() {
            let (mut inside, mut total) = (0, 0);
            for (b, &f) in est.freqs_hz.iter().enumerate() {
                if !(1.0..=12.0).contains(&f) {
                    continue;
                }
                let fine: Vec<f64> = offs.iter().map(|d| (f + d).abs().max(1e-3)).collect();
                let s: f64 = expected
                    .analog(i, i, &fine)
                    .unwrap()
                    .iter()
                    .zip(&weight)
                    .map(|(v, w)| v.re * w)
                    .sum();
                let m = est.values[i][b].re;
                total += 1;
                if s >= lo * m && s <= hi * m {
                    inside += 1;
                }
            }
            let share = inside as f64 / total as f64;
            println!("{name} {}: {inside}/{total} bins inside", ch.name);
            assert!(share >= 0.9, "{name} {}: {share}", ch.name);
        }
    }
}

#[test]
fn the_headings_solved_on_one_assembly_equal_each_solved_alone() {
    for name in ["ses35_panel", "ses35_bag"] {
        let c = craft(name, 2.0);
        let (m, lin) = model(&c, 45.0);
        let fz = m.freeze(&lin);
        let f: Vec<f64> = (0..60).map(|i| 0.3 + 0.2 * i as f64).collect();
        let raos = m.sea_raos(&fz, &f).unwrap();
        assert_eq!(raos.len(), HEADINGS);
        for (i, rao) in raos.iter().enumerate() {
            assert_eq!(rao.input, Input::WaveFrom(i));
            let alone = m.response(&fz, &f, Input::WaveFrom(i)).unwrap();
            for (a, b) in rao.states.iter().zip(&alone.states) {
                for (x, y) in a.iter().zip(b) {
                    assert!((x - y).norm() <= 1e-10 * y.norm().max(1e-12), "{name} {i}");
                }
            }
        }
    }
}
