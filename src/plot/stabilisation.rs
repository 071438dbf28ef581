//! The stabilisation diagram of an output-only identification ([`crate::modal`]): every pole
//! of every model order against its natural frequency, the stable ones marked, and the modes
//! the clustering kept as vertical lines with their frequency and damping.

use super::chart::{colors, Chart, Line, Markers};
use crate::modal::ModalId;

/// The chart of `id` for trial `trial`.
pub fn chart(id: &ModalId, trial: &str) -> Chart {
    let (mut sx, mut sy, mut ux, mut uy) = (vec![], vec![], vec![], vec![]);
    for p in &id.diagram {
        if p.stable {
            sx.push(p.f_n_hz);
            sy.push(p.order as f64);
        } else {
            ux.push(p.f_n_hz);
            uy.push(p.order as f64);
        }
    }
    let top = id.max_order as f64 + 2.0;
    let lines = id
        .modes
        .iter()
        .map(|m| Line {
            label: format!(
                "{:.2}{} Hz, ζ {:.3}{}",
                m.f_n_hz,
                m.f_n_se_hz.map_or(String::new(), |e| format!(" ± {e:.2}")),
                m.zeta,
                if m.notes.is_empty() {
                    ""
                } else {
                    " (see notes)"
                }
            ),
            x: vec![m.f_n_hz, m.f_n_hz],
            y: vec![0.0, top],
            color: if m.notes.is_empty() {
                colors::GREEN
            } else {
                colors::ORANGE
            },
            secondary: false,
            dashed: !m.notes.is_empty(),
        })
        .collect();
    let c = &id.config.criteria;
    Chart {
        title: format!("Stabilisation diagram ({trial})"),
        x_desc: "Undamped natural frequency [Hz]".into(),
        y_desc: "Model order".into(),
        y2_desc: None,
        x_range: (0.0, id.f_max_hz),
        y_range: (0.0, top),
        y2_range: (0.0, 1.0),
        y2_step: None,
        lines,
        bands: vec![],
        hlines: vec![],
        alias_from: None,
        card: vec![
            format!(
                "covariance-driven SSI of {} channels at {:.0} Hz, {} block rows; stable: within {:.0} % in frequency, {:.0} % in damping, MAC ≥ {:.2} of the previous order",
                id.channels.len(),
                id.rate_hz,
                id.block_rows,
                100.0 * c.df_rel,
                100.0 * c.dzeta_rel,
                c.mac_min
            ),
            format!(
                "modes: clusters with stable poles at ≥ {:.0} % of the orders; ± from a delete-one jackknife over {} stretches; dashed: a note limits the mode",
                100.0 * c.min_share,
                id.blocks
            ),
        ],
        legend_low: false,
        markers: vec![
            Markers {
                label: "pole".into(),
                x: ux,
                y: uy,
                color: colors::GREY,
            },
            Markers {
                label: "stable pole".into(),
                x: sx,
                y: sy,
                color: colors::BLUE,
            },
        ],
        log_y: false,
    }
}
