//! The statistical-linearisation figure: the std of the uniform pressure from the nonlinear
//! time-domain model over that of the describing-function model, against H_s, per craft, with
//! the seals' gap rms ratios.

use super::chart::{colors, Chart, Line};
use crate::synth::nonlinear::Linearised;

/// The chart of `crafts` (name, rows by H_s), each time-domain run `duration_s` long.
pub fn chart(crafts: &[(String, Vec<Linearised>)], duration_s: f64) -> Chart {
    let palette = [colors::BLUE, colors::RED, colors::GREEN, colors::ORANGE];
    let mut lines = Vec::new();
    let mut hmax: f64 = 0.0;
    for (i, (name, rows)) in crafts.iter().enumerate() {
        let x: Vec<f64> = rows.iter().map(|r| r.hs_m).collect();
        hmax = x.iter().copied().fold(hmax, f64::max);
        let color = palette[i % palette.len()];
        lines.push(Line {
            label: format!("{name}: std of the uniform pressure"),
            x: x.clone(),
            y: rows
                .iter()
                .map(|r| r.std_pu_td_pa / r.std_pu_df_pa)
                .collect(),
            color,
            secondary: false,
            dashed: false,
        });
        lines.push(Line {
            label: format!("{name}: rms of the stern and bow gaps (dashed)"),
            x: x.clone(),
            y: rows
                .iter()
                .map(|r| r.sigma_td_m[0] / r.sigma_df_m[0])
                .collect(),
            color,
            secondary: false,
            dashed: true,
        });
        lines.push(Line {
            label: String::new(),
            x,
            y: rows
                .iter()
                .map(|r| r.sigma_td_m[1] / r.sigma_df_m[1])
                .collect(),
            color,
            secondary: false,
            dashed: true,
        });
    }
    Chart {
        title: "Nonlinear time domain over describing functions".into(),
        x_desc: "significant wave height Hs [m]".into(),
        y_desc: "ratio time domain / describing functions".into(),
        y2_desc: None,
        x_range: (0.0, (hmax * 1.05).max(0.1)),
        y_range: (0.7, 1.2),
        y2_range: (0.0, 1.0),
        y2_step: None,
        lines,
        bands: vec![],
        hlines: vec![(1.0, "equal".into())],
        alias_from: None,
        card: vec![
            format!(
                "each point: {duration_s} s of the time-domain model (seed 1, sea alone, no flutter) against the frequency-domain model converged for the same sea"
            ),
            format!(
                "craft file's speed, Tp and spectrum; Hs varied; the same mean seal gaps in both models; a std scatters by about {:.1} % (1/sqrt(4 B T), B = 1.5 Hz)",
                100.0 / (4.0 * 1.5 * duration_s).sqrt()
            ),
        ],
        legend_low: true,
        markers: vec![],
        log_y: false,
    }
}
