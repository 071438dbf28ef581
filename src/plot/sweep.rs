//! Figures of a design sweep: each statistic against the swept value (one key), or a
//! filled-contour map over the two keys.

use super::chart::{colors, Chart, Line};
use super::heatmap::Heatmap;
use super::nice_max;
use crate::design::{Axis, Evaluation, SweepPoint};
use crate::units::Quantity;

/// Reads one statistic off an evaluation (`None`: not defined there).
pub type Getter = Box<dyn Fn(&Evaluation) -> Option<f64>>;

/// A statistic of a sweep point, with its figure label and unit.
pub struct Stat {
    /// Label in the legend / colour bar.
    pub label: String,
    /// File-name stem.
    pub stem: String,
    /// The value at a point.
    pub get: Getter,
}

/// Colours of successive lines.
const PALETTE: [plotters::style::RGBColor; 6] = [
    colors::BLUE,
    colors::RED,
    colors::GREEN,
    colors::ORANGE,
    plotters::style::RGBColor(120, 60, 160),
    colors::GREY,
];

fn sensor_stat(
    name: &str,
    what: &str,
    get: fn(&crate::design::SensorStats) -> Option<f64>,
) -> Stat {
    let n = name.to_string();
    Stat {
        label: format!("{what} {name}"),
        stem: format!("{name}_{}", what.replace(' ', "_")),
        get: Box::new(move |e: &Evaluation| e.sensor(&n).and_then(get)),
    }
}

/// The figure groups of a one-key sweep: (file stem, title, y label, statistics).
pub fn groups(first: &Evaluation) -> Vec<(String, String, String, Vec<Stat>)> {
    let mut p = Vec::new();
    let mut a = Vec::new();
    for s in &first.sensors {
        match s.quantity {
            Quantity::Pressure => p.push(sensor_stat(&s.name, "std", |s| Some(s.std))),
            Quantity::Acceleration => {
                a.push(sensor_stat(&s.name, "Wk rms", |s| s.wk_rms));
            }
            _ => {}
        }
    }
    let roots = vec![
        Stat {
            label: "smallest damping ratio".into(),
            stem: "min_damping".into(),
            get: Box::new(|e: &Evaluation| Some(e.min_damping()).filter(|z| z.is_finite())),
        },
        Stat {
            label: "heave–uniform root".into(),
            stem: "heave_zeta".into(),
            get: Box::new(|e: &Evaluation| e.heave_root().map(|r| r.zeta)),
        },
        Stat {
            label: "acoustic mode 1 root".into(),
            stem: "mode1_zeta".into(),
            get: Box::new(|e: &Evaluation| e.root("mode 1").map(|r| r.zeta)),
        },
    ];
    let flows = vec![
        Stat {
            label: "stern seal".into(),
            stem: "leak_stern".into(),
            get: Box::new(|e: &Evaluation| Some(e.leak_m3s[0])),
        },
        Stat {
            label: "bow seal".into(),
            stem: "leak_bow".into(),
            get: Box::new(|e: &Evaluation| Some(e.leak_m3s[1])),
        },
        Stat {
            label: "ride-control vent".into(),
            stem: "vent".into(),
            get: Box::new(|e: &Evaluation| Some(e.vent_flow_m3s)),
        },
    ];
    let mut out = Vec::new();
    if !p.is_empty() {
        out.push((
            "sweep_pressure".into(),
            "Cushion pressure: standard deviation".into(),
            "std [Pa]".into(),
            p,
        ));
    }
    if !a.is_empty() {
        out.push((
            "sweep_comfort".into(),
            "Vertical acceleration: ISO 2631-1 Wk-weighted rms".into(),
            "a_w [m/s²]".into(),
            a,
        ));
    }
    out.push((
        "sweep_damping".into(),
        "Damping ratios of the resonances".into(),
        "damping ratio ζ".into(),
        roots,
    ));
    out.push((
        "sweep_flow".into(),
        "Mean leakage flow".into(),
        "flow [m³/s]".into(),
        flows,
    ));
    out
}

/// The chart of statistics `stats` against the one swept key.
pub fn line_chart(
    axis: &Axis,
    points: &[SweepPoint],
    title: &str,
    y_desc: &str,
    stats: &[Stat],
    card: Vec<String>,
) -> Chart {
    let x: Vec<f64> = points.iter().map(|p| p.values[0]).collect();
    let lines: Vec<Line> = stats
        .iter()
        .enumerate()
        .map(|(i, s)| Line {
            label: s.label.clone(),
            x: x.clone(),
            y: points
                .iter()
                .map(|p| p.outcome.as_ref().ok().and_then(&s.get).unwrap_or(f64::NAN))
                .collect(),
            color: PALETTE[i % PALETTE.len()],
            secondary: false,
            dashed: false,
        })
        .collect();
    let ymax = lines
        .iter()
        .flat_map(|l| l.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let ymin = lines
        .iter()
        .flat_map(|l| l.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::min);
    Chart {
        title: title.into(),
        x_desc: axis.key.clone(),
        y_desc: y_desc.into(),
        y2_desc: None,
        x_range: (axis.lo, axis.hi),
        y_range: (
            if ymin < 0.0 { -nice_max(-ymin) } else { 0.0 },
            nice_max(ymax.max(1e-30)),
        ),
        y2_range: (0.0, 1.0),
        y2_step: None,
        lines,
        bands: vec![],
        hlines: vec![],
        alias_from: None,
        card,
        legend_low: false,
        markers: vec![],
        log_y: false,
    }
}

/// The map of statistic `stat` over the two swept keys.
pub fn map(axes: &[Axis], points: &[SweepPoint], stat: &Stat, card: Vec<String>) -> Heatmap {
    let (xa, ya) = (&axes[0], &axes[1]);
    let z: Vec<Vec<Option<f64>>> = (0..xa.n)
        .map(|i| {
            (0..ya.n)
                .map(|j| {
                    points[i * ya.n + j]
                        .outcome
                        .as_ref()
                        .ok()
                        .and_then(&stat.get)
                        .filter(|v| v.is_finite())
                })
                .collect()
        })
        .collect();
    Heatmap {
        title: stat.label.clone(),
        x_desc: xa.key.clone(),
        y_desc: ya.key.clone(),
        z_desc: stat.label.clone(),
        x: xa.values(),
        y: ya.values(),
        z,
        card,
    }
}
