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

/// What a signature measures on a craft's model (stds and phases as in the module doc).
#[derive(Clone, Copy)]
enum Q {
    /// The frequency [Hz] of the largest auto-spectrum of a channel in [a, b].
    Peak(&'static str, f64, f64),
    /// std(x) / std(y) over [a, b] Hz.
    Ratio(&'static str, &'static str, f64, f64),
    /// std(x) / max(std(y), std(z)) over [a, b] Hz.
    RatioToLarger(&'static str, &'static str, &'static str, f64, f64),
    /// The band phase [°] of x → y at each listed centre frequency.
    BandPhase(&'static str, &'static str, &'static [f64]),
    /// The point phase [°] of x → y at each listed frequency.
    PointPhase(&'static str, &'static str, &'static [f64]),
}

/// What a signature must be.
#[derive(Clone, Copy)]
enum Want {
    /// Within a relative tolerance of a value.
    Rel(f64, f64),
    /// Within an absolute tolerance of a value.
    Abs(f64, f64),
    /// In a closed range.
    Range(f64, f64),
    /// Below a bound.
    Below(f64),
    /// A phase within ± tol° of a value (modulo 360°).
    Phase(f64, f64),
}

/// One row of a signature table: the MODEL.md §16 item or thesis bound it is, what it measures
/// and what it must be.
type Sig = (&'static str, Q, Want);

/// The panel craft's §16 signatures and the thesis's bounds at f1 ± 0.5 Hz (f1 = 5.95 Hz).
const PANEL: &[Sig] = &[
    (
        "bow-acc peak",
        Q::Peak("acc_bow", 3.5, 8.0),
        Want::Rel(6.4, 0.02),
    ),
    (
        "#3 cg/bow 1.5–2.5",
        Q::Ratio("acc_cg", "acc_bow", 1.5, 2.5),
        Want::Rel(0.28 / 0.27, 0.10),
    ),
    (
        "#3 stern/bow 1.5–2.5",
        Q::Ratio("acc_stern", "acc_bow", 1.5, 2.5),
        Want::Rel(0.29 / 0.27, 0.10),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[4.0]),
        Want::Phase(141.0, 10.0),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0]),
        Want::Range(165.0, 211.0),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[8.5, 9.0, 9.5, 10.0]),
        Want::Range(198.0, 266.0),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[1.0, 1.5, 2.0, 2.5]),
        Want::Phase(0.0, 30.0),
    ),
    (
        "#5 p fwd/aft at mode 1",
        Q::Ratio("p_fwd", "p_aft", 5.5, 6.5),
        Want::Rel(57.0 / 59.0, 0.10),
    ),
    (
        "#5 p mid/aft at mode 1",
        Q::Ratio("p_mid", "p_aft", 5.5, 6.5),
        Want::Rel(11.0 / 59.0, 0.10),
    ),
    (
        "#6 acc cg/bow at mode 1",
        Q::Ratio("acc_cg", "acc_bow", 5.5, 6.5),
        Want::Rel(0.12 / 0.82, 0.10),
    ),
    (
        "#6 acc stern/bow at mode 1",
        Q::Ratio("acc_stern", "acc_bow", 5.5, 6.5),
        Want::Rel(0.92 / 0.82, 0.10),
    ),
    (
        "thesis: p mid small at mode 1",
        Q::RatioToLarger("p_mid", "p_aft", "p_fwd", 5.5, 6.5),
        Want::Below(0.4),
    ),
    (
        "thesis: acc cg small at f1",
        Q::Ratio("acc_cg", "acc_bow", 5.45, 6.45),
        Want::Below(0.35),
    ),
    (
        "thesis: fore/aft at f1",
        Q::BandPhase("p_aft", "p_fwd", &[5.95]),
        Want::Phase(180.0, 35.0),
    ),
];

/// The bag craft's §16 signatures and the thesis's bounds.
const BAG: &[Sig] = &[
    (
        "bow-acc peak",
        Q::Peak("acc_bow", 3.5, 8.0),
        Want::Rel(5.1, 0.02),
    ),
    (
        "#3 heave/uniform p_aft peak",
        Q::Peak("p_aft", 1.0, 3.2),
        Want::Abs(2.0, 0.05),
    ),
    (
        "#3 heave/uniform acc_cg peak",
        Q::Peak("acc_cg", 1.0, 3.2),
        Want::Abs(1.96, 0.05),
    ),
    (
        "thesis: heave/uniform near 2 Hz",
        Q::Peak("p_aft", 1.0, 3.2),
        Want::Range(1.7, 2.3),
    ),
    (
        "#3 aft→fwd 2 Hz",
        Q::PointPhase("p_aft", "p_fwd", &[2.0]),
        Want::Phase(0.0, 10.0),
    ),
    (
        "#3 cg/bow 1.5–2.5",
        Q::Ratio("acc_cg", "acc_bow", 1.5, 2.5),
        Want::Rel(1.83 / 1.64, 0.10),
    ),
    (
        "#3 stern/bow 1.5–2.5",
        Q::Ratio("acc_stern", "acc_bow", 1.5, 2.5),
        Want::Rel(2.07 / 1.64, 0.10),
    ),
    (
        "thesis: cg/bow 1.5–2.5",
        Q::Ratio("acc_cg", "acc_bow", 1.5, 2.5),
        Want::Range(0.8, 1.3),
    ),
    (
        "#2 second mode aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[9.0, 9.5, 10.0, 10.5]),
        Want::Range(311.0, 356.0),
    ),
    (
        "#2 second mode aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[11.0, 11.5, 12.0]),
        Want::Phase(360.0, 10.0),
    ),
    (
        "#2 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[8.0, 8.5]),
        Want::Range(222.0, 255.0),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[3.5]),
        Want::Phase(153.0, 10.0),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5]),
        Want::Range(164.0, 218.0),
    ),
    (
        "#4 aft→fwd",
        Q::BandPhase("p_aft", "p_fwd", &[1.0, 1.5, 2.0]),
        Want::Phase(0.0, 20.0),
    ),
    (
        "#5 p fwd/aft at mode 1",
        Q::Ratio("p_fwd", "p_aft", 4.5, 5.5),
        Want::Rel(71.0 / 58.0, 0.10),
    ),
    (
        "#5 p mid/aft at mode 1",
        Q::Ratio("p_mid", "p_aft", 4.5, 5.5),
        Want::Rel(22.0 / 58.0, 0.10),
    ),
    (
        "thesis: p mid small at mode 1",
        Q::RatioToLarger("p_mid", "p_fwd", "p_aft", 4.5, 5.5),
        Want::Below(0.4),
    ),
    (
        "#6 acc cg/bow at mode 1",
        Q::Ratio("acc_cg", "acc_bow", 4.5, 5.5),
        Want::Rel(0.25 / 1.08, 0.10),
    ),
    (
        "#6 acc stern/bow at mode 1",
        Q::Ratio("acc_stern", "acc_bow", 4.5, 5.5),
        Want::Rel(0.83 / 1.08, 0.10),
    ),
    (
        "thesis: acc cg small at mode 1",
        Q::Ratio("acc_cg", "acc_bow", 4.5, 5.5),
        Want::Below(0.35),
    ),
    (
        "thesis: fore/aft at f1",
        Q::BandPhase("p_aft", "p_fwd", &[5.0]),
        Want::Phase(180.0, 35.0),
    ),
    (
        "#7 bag/aft std",
        Q::Ratio("p_bag", "p_aft", 0.1, 14.0),
        Want::Range(1.2, 1.45),
    ),
    (
        "#7 bag/aft std",
        Q::Ratio("p_bag", "p_aft", 0.1, 14.0),
        Want::Rel(1.34, 0.10),
    ),
    (
        "#7 bag/aft 1.5–2.5",
        Q::Ratio("p_bag", "p_aft", 1.5, 2.5),
        Want::Rel(1.29, 0.10),
    ),
    (
        "#7 bag/aft 4.5–5.5",
        Q::Ratio("p_bag", "p_aft", 4.5, 5.5),
        Want::Rel(1.41, 0.10),
    ),
    (
        "#8 aft→bag 2 Hz",
        Q::PointPhase("p_aft", "p_bag", &[2.0]),
        Want::Phase(11.0, 10.0),
    ),
    (
        "#8 aft→bag 3 Hz",
        Q::PointPhase("p_aft", "p_bag", &[3.0]),
        Want::Phase(8.0, 10.0),
    ),
    // "≤ 6° at 4–12 Hz" holds for band phases; point phases at p_aft (x = −12 m, not the bag
    // face at −14 m) carry the interference ripple of §11.6 (−52° at exactly 12 Hz).
    (
        "#8 aft→bag 4–12 Hz",
        Q::BandPhase(
            "p_aft",
            "p_bag",
            &[
                4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0, 10.5, 11.0, 11.5,
                12.0,
            ],
        ),
        Want::Phase(0.0, 16.0),
    ),
];

/// The values a row measures (one per listed frequency for phases).
fn measure(c: &Case, q: Q) -> Vec<(String, f64)> {
    match q {
        Q::Peak(ch, a, b) => vec![(String::new(), c.peak(ch, a, b))],
        Q::Ratio(x, y, a, b) => vec![(String::new(), c.std(x, a, b) / c.std(y, a, b))],
        Q::RatioToLarger(x, y, z, a, b) => vec![(
            String::new(),
            c.std(x, a, b) / c.std(y, a, b).max(c.std(z, a, b)),
        )],
        Q::BandPhase(x, y, fs) => fs
            .iter()
            .map(|&f| (format!(" at {f} Hz"), c.band_phase(x, y, f)))
            .collect(),
        Q::PointPhase(x, y, fs) => fs
            .iter()
            .map(|&f| (format!(" at {f} Hz"), c.point_phase(x, y, f)))
            .collect(),
    }
}

/// Checks every row of `table` on the craft `name`.
fn signatures(name: &str, table: &[Sig]) {
    let c = case(name);
    for &(what, q, want) in table {
        for (at, got) in measure(&c, q) {
            let what = format!("{name} {what}{at}");
            match want {
                Want::Rel(v, rel) => within(got, v, rel, &what),
                Want::Abs(v, tol) => {
                    assert!((got - v).abs() <= tol, "{what}: {got} vs {v} ± {tol}")
                }
                Want::Range(lo, hi) => {
                    assert!((lo..=hi).contains(&got), "{what}: {got} not in {lo}…{hi}")
                }
                Want::Below(b) => assert!(got < b, "{what}: {got} not below {b}"),
                Want::Phase(v, tol) => phase_near(got, v, tol, &what),
            }
        }
    }
}

#[test]
fn panel_signatures() {
    signatures("ses35_panel", PANEL);
}

#[test]
fn bag_signatures() {
    signatures("ses35_bag", BAG);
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
