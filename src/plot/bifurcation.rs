//! The bifurcation figure of `cobble limit-cycles`: the limit-cycle amplitude against the swept
//! key (time domain, and harmonic balance), with the largest real part of the linear roots on
//! the right axis.

use super::chart::{colors, Chart, Line};
use super::nice_max;
use crate::design::limit_cycles::Study;
use crate::design::Axis;

/// The chart of `study` over `axis`.
pub fn chart(axis: &Axis, study: &Study, card: Vec<String>) -> Chart {
    let ok: Vec<_> = study
        .points
        .iter()
        .filter_map(|(_, p)| p.as_ref().ok())
        .collect();
    let x: Vec<f64> = ok.iter().map(|p| p.value).collect();
    let td: Vec<f64> = ok
        .iter()
        .map(|p| p.run.amplitude_pa.unwrap_or(0.0))
        .collect();
    let hb: Vec<f64> = ok.iter().map(|p| p.hb.map_or(0.0, |h| h.0)).collect();
    let re: Vec<f64> = ok.iter().map(|p| p.max_re_per_s).collect();
    let ymax = td.iter().chain(&hb).copied().fold(0.0, f64::max);
    let (rlo, rhi) = re
        .iter()
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |a, v| (a.0.min(*v), a.1.max(*v)));
    let span = nice_max((rhi - rlo).max(1e-3));
    Chart {
        title: format!("Limit cycles against {}", axis.key),
        x_desc: axis.key.clone(),
        y_desc: "std of the pressure at the reference tap [Pa] (0: none)".into(),
        y2_desc: Some("largest real part of the roots [1/s]".into()),
        x_range: (axis.lo, axis.hi),
        y_range: (0.0, nice_max(ymax.max(1.0))),
        y2_range: (rlo.min(0.0) - 0.05 * span, rhi.max(0.0) + 0.05 * span),
        y2_step: None,
        lines: vec![
            Line {
                label: "time domain: limit-cycle std".into(),
                x: x.clone(),
                y: td,
                color: colors::BLUE,
                secondary: false,
                dashed: false,
            },
            Line {
                label: "harmonic balance".into(),
                x: x.clone(),
                y: hb,
                color: colors::ORANGE,
                secondary: false,
                dashed: true,
            },
            Line {
                label: "largest Re(s) of the linear roots (right)".into(),
                x: x.clone(),
                y: re,
                color: colors::GREY,
                secondary: true,
                dashed: false,
            },
            Line {
                label: String::new(),
                x: vec![axis.lo, axis.hi],
                y: vec![0.0, 0.0],
                color: colors::GREY,
                secondary: true,
                dashed: true,
            },
        ],
        bands: vec![],
        hlines: vec![],
        alias_from: None,
        card,
        legend_low: false,
        markers: vec![],
        log_y: false,
    }
}
