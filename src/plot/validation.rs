//! The figure of a held-out trial (`fit --validate`): its normalised residuals against
//! frequency, one line per channel, with the levels a well-specified model keeps to.

use super::chart::{colors, Chart, Line};
use crate::fit::Prediction;
use plotters::style::RGBColor;

/// Line colours, one per channel (cycled).
const PALETTE: [RGBColor; 7] = [
    colors::BLUE,
    colors::RED,
    colors::GREEN,
    colors::ORANGE,
    RGBColor(120, 60, 160),
    RGBColor(0, 150, 160),
    RGBColor(90, 90, 90),
];

/// The chart of `p`: `objective` (`rtf` or `psd`) decides what the residual is (see
/// [`crate::fit::validate::ResidualCurve`]); `band` [Hz] is the fit band.
pub fn chart(p: &Prediction, objective: &str, band: (f64, f64)) -> Chart {
    let rtf = objective == "rtf";
    let lines: Vec<Line> = p
        .curves
        .iter()
        .zip(&p.channels)
        .enumerate()
        .map(|(i, (c, ch))| Line {
            label: format!("{} (χ²/dof {:.2})", c.label, ch.chi2_per_dof),
            x: c.freqs_hz.clone(),
            y: c.r.clone(),
            color: PALETTE[i % PALETTE.len()],
            secondary: false,
            dashed: false,
        })
        .collect();
    let top = lines
        .iter()
        .flat_map(|l| l.y.iter().map(|v| v.abs()))
        .filter(|v| v.is_finite())
        .fold(3.0, f64::max);
    let top = super::nice_max(top * 1.05);
    let (y_range, hlines, y_desc) = if rtf {
        (
            (0.0, top),
            vec![(1.0, "rms 1: within the data's noise".to_string())],
            "√((r_re² + r_im²)/2): |T_meas − T_model| per σ",
        )
    } else {
        (
            (-top, top),
            vec![
                (2.0, "±2: 95 % of a well-specified model's bins".to_string()),
                (-2.0, String::new()),
            ],
            "(ln S_meas − ln S_model)·√n_d",
        )
    };
    let mut card = vec![
        format!(
            "held-out trial {}: χ²/dof {:.2} over {} residuals ({}), {} objective, {}–{} Hz",
            p.trial,
            p.chi2_per_dof,
            p.n_residuals,
            if p.ok {
                "the fitted parameters carry over"
            } else {
                "gross misfit: the fitted parameters do not carry over"
            },
            objective,
            band.0,
            band.1
        ),
        "model: the fitted craft at the held-out trial's own condition; nothing fitted to these data"
            .into(),
    ];
    if let Some(s) = &p.sea {
        card.push(format!(
            "sea estimated from the held-out trial's auto-spectra: Hs {:.3} ± {:.3} m, Tp {:.2} ± {:.2} s",
            s.hs_m, s.hs_std_error_m, s.tp_s, s.tp_std_error_s
        ));
    }
    Chart {
        title: format!("Held-out trial {}: normalised residuals", p.trial),
        x_desc: "Frequency of encounter [Hz]".into(),
        y_desc: y_desc.into(),
        y2_desc: None,
        x_range: (0.0, band.1),
        y_range,
        y2_range: (0.0, 1.0),
        y2_step: None,
        lines,
        bands: vec![],
        hlines,
        alias_from: None,
        card,
        legend_low: false,
        markers: vec![],
        log_y: false,
    }
}
