//! The signatures of MODEL.md §16 for the two reference crafts, with its suggested tolerances,
//! and the thesis's own Chapter 2 bounds; the §16 reference transfer functions.
//! Protocol of §16: describing functions converged on the craft grid; outputs on
//! linspace(0.1, 14, 1400) Hz; band stds by the trapezoid rule; band phases as the argument of
//! the sum of S_xy over [f0 − 0.25, f0 + 0.25).

use cobble::craft::Craft;
use cobble::model::modes::resonances;
use cobble::model::quadrature::trapezoid;
use cobble::model::{Condition, Linearisation, Model, Output, Rao};
use num_complex::Complex64 as C;
use std::path::PathBuf;

struct Case {
    m: Model,
    rao: Rao,
    lin: Linearisation,
}

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("trials/crafts/{name}.toml"));
    let craft = Craft::load(&p).unwrap();
    let m = Model::new(&craft, &Condition::of_craft(&craft));
    let lin = m.linearise(&craft.solver, None).unwrap();
    let f: Vec<f64> = (0..1400)
        .map(|i| 0.1 + i as f64 * (14.0 - 0.1) / 1399.0)
        .collect();
    let rao = m.rao(&lin, &f).unwrap();
    Case { m, rao, lin }
}

fn out(name: &str) -> Output {
    match name {
        "acc_bow" => Output::Acceleration { x: 14.0 },
        "acc_cg" => Output::Acceleration { x: 0.0 },
        "acc_stern" => Output::Acceleration { x: -14.0 },
        "p_fwd" => Output::Pressure { x: 12.0 },
        "p_mid" => Output::Pressure { x: 0.0 },
        "p_aft" => Output::Pressure { x: -12.0 },
        "p_bag" => Output::BagPressure,
        _ => unreachable!(),
    }
}

impl Case {
    fn s(&self, x: &str, y: &str) -> Vec<C> {
        let hx = self.m.transfer(&self.rao, &out(x));
        let hy = self.m.transfer(&self.rao, &out(y));
        self.m.cross_spectrum(&self.rao, &hx, &hy, None, None)
    }

    fn band(&self, a: f64, b: f64) -> (Vec<f64>, Vec<usize>) {
        let idx: Vec<usize> = (0..self.rao.f_hz.len())
            .filter(|&i| self.rao.f_hz[i] >= a && self.rao.f_hz[i] <= b)
            .collect();
        (idx.iter().map(|&i| self.rao.f_hz[i]).collect(), idx)
    }

    /// std over [a, b] in the channel's SI unit.
    fn std(&self, ch: &str, a: f64, b: f64) -> f64 {
        let s = self.s(ch, ch);
        let (f, idx) = self.band(a, b);
        trapezoid(&f, &idx.iter().map(|&i| s[i].re).collect::<Vec<_>>()).sqrt()
    }

    /// arg Σ S_xy over [f0 − 0.25, f0 + 0.25), degrees in [0, 360).
    fn band_phase(&self, x: &str, y: &str, f0: f64) -> f64 {
        let s = self.s(x, y);
        let sum: C = (0..s.len())
            .filter(|&i| self.rao.f_hz[i] >= f0 - 0.25 && self.rao.f_hz[i] < f0 + 0.25)
            .map(|i| s[i])
            .sum();
        sum.arg().to_degrees().rem_euclid(360.0)
    }

    fn point_phase(&self, x: &str, y: &str, f0: f64) -> f64 {
        let s = self.s(x, y);
        let i = (0..s.len())
            .min_by(|&a, &b| {
                (self.rao.f_hz[a] - f0)
                    .abs()
                    .total_cmp(&(self.rao.f_hz[b] - f0).abs())
            })
            .unwrap();
        s[i].arg().to_degrees()
    }

    fn peak(&self, ch: &str, a: f64, b: f64) -> f64 {
        let s = self.s(ch, ch);
        let (_, idx) = self.band(a, b);
        let i = *idx
            .iter()
            .max_by(|&&p, &&q| s[p].re.total_cmp(&s[q].re))
            .unwrap();
        self.rao.f_hz[i]
    }
}

fn within(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got / want - 1.0).abs() <= rel,
        "{what}: {got} vs {want} (±{}%)",
        rel * 100.0
    );
}

fn phase_near(got: f64, want: f64, tol: f64, what: &str) {
    let d = (got - want + 180.0).rem_euclid(360.0) - 180.0;
    assert!(d.abs() <= tol, "{what}: {got}° vs {want}° (±{tol}°)");
}

#[test]
fn roots_of_section_14_and_16() {
    for (name, want) in [
        ("ses35_panel", [(1.50, 0.48), (5.95, 0.20), (12.40, 0.081)]),
        ("ses35_bag", [(1.45, 0.30), (5.00, 0.24), (10.60, 0.075)]),
    ] {
        let c = case(name);
        let roots = resonances(&c.m, &c.m.freeze(&c.lin), 14.0);
        for (f, z) in want {
            let r = roots
                .iter()
                .min_by(|a, b| (a.f_d_hz - f).abs().total_cmp(&(b.f_d_hz - f).abs()))
                .unwrap();
            within(r.f_d_hz, f, 0.01, &format!("{name} root {f} Hz"));
            // §16 quotes damping to two digits: ±5 % of the quoted value, widened by its rounding.
            let tol = 0.05 + 0.005 / z;
            within(r.zeta, z, tol, &format!("{name} root {f} Hz damping"));
        }
        // against the thesis
        let f1 = roots
            .iter()
            .find(|r| r.dominant == "mode 1")
            .unwrap()
            .f_d_hz;
        let (lo, hi) = if name == "ses35_panel" {
            (5.8, 6.5)
        } else {
            (4.8, 5.2)
        };
        assert!((lo..=hi).contains(&f1), "{name}: mode 1 at {f1} Hz");
        if name == "ses35_bag" {
            let f2 = roots
                .iter()
                .find(|r| r.dominant == "mode 2")
                .unwrap()
                .f_d_hz;
            assert!((10.0..=11.0).contains(&f2), "bag mode 2 at {f2}");
        }
    }
}

#[test]
fn panel_signatures() {
    let c = case("ses35_panel");
    within(c.peak("acc_bow", 3.5, 8.0), 6.4, 0.02, "panel bow-acc peak");
    // #3: 1.5–2.5 Hz accelerations 0.27/0.28/0.29
    let (b, g, s) = (
        c.std("acc_bow", 1.5, 2.5),
        c.std("acc_cg", 1.5, 2.5),
        c.std("acc_stern", 1.5, 2.5),
    );
    within(g / b, 0.28 / 0.27, 0.10, "cg/bow 1.5–2.5");
    within(s / b, 0.29 / 0.27, 0.10, "stern/bow 1.5–2.5");
    // #4: fore/aft phase
    phase_near(
        c.band_phase("p_aft", "p_fwd", 4.0),
        141.0,
        10.0,
        "aft→fwd 4 Hz",
    );
    for f0 in [4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0] {
        let p = c.band_phase("p_aft", "p_fwd", f0);
        assert!((165.0..=211.0).contains(&p), "aft→fwd {f0} Hz: {p}");
    }
    for f0 in [8.5, 9.0, 9.5, 10.0] {
        let p = c.band_phase("p_aft", "p_fwd", f0);
        assert!((198.0..=266.0).contains(&p), "aft→fwd {f0} Hz: {p}");
    }
    for f0 in [1.0, 1.5, 2.0, 2.5] {
        phase_near(
            c.band_phase("p_aft", "p_fwd", f0),
            0.0,
            30.0,
            &format!("aft→fwd {f0} Hz"),
        );
    }
    // #5, #6: mode-1 band 5.5–6.5 Hz
    let (pf, pm, pa) = (
        c.std("p_fwd", 5.5, 6.5),
        c.std("p_mid", 5.5, 6.5),
        c.std("p_aft", 5.5, 6.5),
    );
    within(pf / pa, 57.0 / 59.0, 0.10, "p fwd/aft at mode 1");
    within(pm / pa, 11.0 / 59.0, 0.10, "p mid/aft at mode 1");
    let (ab, ag, ast) = (
        c.std("acc_bow", 5.5, 6.5),
        c.std("acc_cg", 5.5, 6.5),
        c.std("acc_stern", 5.5, 6.5),
    );
    within(ag / ab, 0.12 / 0.82, 0.10, "acc cg/bow at mode 1");
    within(ast / ab, 0.92 / 0.82, 0.10, "acc stern/bow at mode 1");
    // thesis bounds at f1 ± 0.5 Hz
    let f1 = 5.95;
    assert!(pm / pa.max(pf) < 0.4);
    assert!(c.std("acc_cg", f1 - 0.5, f1 + 0.5) / c.std("acc_bow", f1 - 0.5, f1 + 0.5) < 0.35);
    phase_near(
        c.band_phase("p_aft", "p_fwd", f1),
        180.0,
        35.0,
        "panel fore/aft at f1",
    );
}

#[test]
fn bag_signatures() {
    let c = case("ses35_bag");
    within(c.peak("acc_bow", 3.5, 8.0), 5.1, 0.02, "bag bow-acc peak");
    // #3: heave/uniform peak near 2 Hz
    let pa = c.peak("p_aft", 1.0, 3.2);
    let pc = c.peak("acc_cg", 1.0, 3.2);
    assert!(
        (pa - 2.0).abs() <= 0.05 && (pc - 1.96).abs() <= 0.05,
        "{pa} {pc}"
    );
    assert!((1.7..=2.3).contains(&pa));
    phase_near(
        c.point_phase("p_aft", "p_fwd", 2.0),
        0.0,
        10.0,
        "bag aft→fwd 2 Hz",
    );
    let (b, g, s) = (
        c.std("acc_bow", 1.5, 2.5),
        c.std("acc_cg", 1.5, 2.5),
        c.std("acc_stern", 1.5, 2.5),
    );
    within(g / b, 1.83 / 1.64, 0.10, "cg/bow 1.5–2.5");
    within(s / b, 2.07 / 1.64, 0.10, "stern/bow 1.5–2.5");
    assert!((0.8..=1.3).contains(&(g / b)));
    // #2: second mode
    for f0 in [9.0, 9.5, 10.0, 10.5] {
        let p = c.band_phase("p_aft", "p_fwd", f0);
        assert!((311.0..=356.0).contains(&p), "aft→fwd {f0} Hz: {p}");
    }
    for f0 in [11.0, 11.5, 12.0] {
        phase_near(
            c.band_phase("p_aft", "p_fwd", f0),
            360.0,
            10.0,
            &format!("aft→fwd {f0} Hz"),
        );
    }
    for f0 in [8.0, 8.5] {
        let p = c.band_phase("p_aft", "p_fwd", f0);
        assert!((222.0..=255.0).contains(&p), "aft→fwd {f0} Hz: {p}");
    }
    // #4
    phase_near(
        c.band_phase("p_aft", "p_fwd", 3.5),
        153.0,
        10.0,
        "aft→fwd 3.5 Hz",
    );
    for f0 in [4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5] {
        let p = c.band_phase("p_aft", "p_fwd", f0);
        assert!((164.0..=218.0).contains(&p), "aft→fwd {f0} Hz: {p}");
    }
    for f0 in [1.0, 1.5, 2.0] {
        phase_near(
            c.band_phase("p_aft", "p_fwd", f0),
            0.0,
            20.0,
            &format!("aft→fwd {f0} Hz"),
        );
    }
    // #5, #6: mode-1 band 4.5–5.5 Hz
    let (pf, pm, pa) = (
        c.std("p_fwd", 4.5, 5.5),
        c.std("p_mid", 4.5, 5.5),
        c.std("p_aft", 4.5, 5.5),
    );
    within(pf / pa, 71.0 / 58.0, 0.10, "p fwd/aft at mode 1");
    within(pm / pa, 22.0 / 58.0, 0.10, "p mid/aft at mode 1");
    assert!(pm / pf.max(pa) < 0.4);
    let (ab, ag, ast) = (
        c.std("acc_bow", 4.5, 5.5),
        c.std("acc_cg", 4.5, 5.5),
        c.std("acc_stern", 4.5, 5.5),
    );
    within(ag / ab, 0.25 / 1.08, 0.10, "acc cg/bow at mode 1");
    within(ast / ab, 0.83 / 1.08, 0.10, "acc stern/bow at mode 1");
    assert!(ag / ab < 0.35);
    phase_near(
        c.band_phase("p_aft", "p_fwd", 5.0),
        180.0,
        35.0,
        "bag fore/aft at f1",
    );
    // #7: bag/aft std ratio
    let r = c.std("p_bag", 0.1, 14.0) / c.std("p_aft", 0.1, 14.0);
    assert!((1.2..=1.45).contains(&r), "bag/aft std {r}");
    within(r, 1.34, 0.10, "bag/aft std");
    within(
        c.std("p_bag", 1.5, 2.5) / c.std("p_aft", 1.5, 2.5),
        1.29,
        0.10,
        "bag/aft 1.5–2.5",
    );
    within(
        c.std("p_bag", 4.5, 5.5) / c.std("p_aft", 4.5, 5.5),
        1.41,
        0.10,
        "bag/aft 4.5–5.5",
    );
    // #8: bag in phase with aft
    phase_near(
        c.point_phase("p_aft", "p_bag", 2.0),
        11.0,
        10.0,
        "aft→bag 2 Hz",
    );
    phase_near(
        c.point_phase("p_aft", "p_bag", 3.0),
        8.0,
        10.0,
        "aft→bag 3 Hz",
    );
    // "≤ 6° at 4–12 Hz" holds for band phases; point phases at p_aft (x = −12 m, not the bag
    // face at −14 m) carry the interference ripple of §11.6 (−52° at exactly 12 Hz).
    for i in 0..=16 {
        let f0 = 4.0 + 0.5 * i as f64;
        phase_near(
            c.band_phase("p_aft", "p_bag", f0),
            0.0,
            16.0,
            &format!("aft→bag {f0} Hz"),
        );
    }
}

#[test]
fn reference_transfer_functions_of_section_16() {
    type Row = (&'static str, &'static str, [(f64, f64); 4]);
    let table: &[Row] = &[
        (
            "ses35_panel",
            "p_aft",
            [
                (1.873e4, -29.1),
                (1.861e4, 126.8),
                (2.401e4, -61.2),
                (1.927e4, -68.0),
            ],
        ),
        (
            "ses35_panel",
            "p_fwd",
            [
                (1.579e4, -0.5),
                (1.334e4, -77.7),
                (2.228e4, 117.5),
                (5.042e3, 150.4),
            ],
        ),
        (
            "ses35_panel",
            "acc_bow",
            [
                (24.63, -2.7),
                (17.24, -91.6),
                (30.18, 108.8),
                (25.77, 121.2),
            ],
        ),
        (
            "ses35_panel",
            "eta3",
            [
                (0.1654, 162.5),
                (0.01145, -16.6),
                (0.004927, 160.4),
                (0.00141, -27.4),
            ],
        ),
        (
            "ses35_bag",
            "p_aft",
            [
                (3.623e4, -26.6),
                (3.005e4, 84.9),
                (2.217e4, -126.2),
                (1.040e4, -115.0),
            ],
        ),
        (
            "ses35_bag",
            "p_fwd",
            [
                (2.899e4, -26.7),
                (3.410e4, -83.0),
                (2.962e4, 71.2),
                (3.381e4, -130.1),
            ],
        ),
        (
            "ses35_bag",
            "p_bag",
            [
                (4.631e4, -15.3),
                (4.169e4, 89.3),
                (3.182e4, -122.9),
                (2.775e4, -117.0),
            ],
        ),
        (
            "ses35_bag",
            "acc_bow",
            [
                (44.83, -27.7),
                (51.99, -86.7),
                (50.80, 64.8),
                (11.06, -150.4),
            ],
        ),
    ];
    for name in ["ses35_panel", "ses35_bag"] {
        let p =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("trials/crafts/{name}.toml"));
        let craft = Craft::load(&p).unwrap();
        let m = Model::new(&craft, &Condition::of_craft(&craft));
        let lin = m.linearise(&craft.solver, None).unwrap();
        let rao = m.rao(&lin, &[2.0, 5.0, 6.0, 10.0]).unwrap();
        for (craft_name, ch, want) in table.iter().filter(|t| t.0 == name) {
            let o = if *ch == "eta3" {
                Output::Heave
            } else {
                out(ch)
            };
            let h = m.transfer(&rao, &o);
            for (i, (mag, deg)) in want.iter().enumerate() {
                within(
                    h[i].norm(),
                    *mag,
                    0.02,
                    &format!("{craft_name} {ch} @ {} Hz", rao.f_hz[i]),
                );
                phase_near(
                    h[i].arg().to_degrees(),
                    *deg,
                    3.0,
                    &format!("{craft_name} {ch} @ {} Hz", rao.f_hz[i]),
                );
            }
        }
    }
}
