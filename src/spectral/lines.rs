//! The mark of a self-excited oscillation in measured spectra: a line far above its
//! neighbourhood with its second harmonic beside it, coherent between two sensors. A linear
//! model driven by waves gives broad resonance peaks (a damping ratio of a few percent spreads
//! one over tenths of a hertz); a limit cycle (Chapter 5 of the thesis: seal flutter at zero
//! speed) gives a line a bin or two wide with harmonics, which no linear model describes.

use super::CrossSpectra;

/// How far above the median of its ±[`HALF_WINDOW`] bins a line stands (20 dB). The bundled
/// zero-speed trials' limit cycles stand 3,000–4,000× above; wave-driven resonances 2–10×.
pub const LINE_RATIO: f64 = 100.0;
/// How far above its neighbourhood the second harmonic stands (10 dB).
pub const HARMONIC_RATIO: f64 = 10.0;
/// The coherence between the two sensors at the line and at its harmonic.
pub const MIN_COHERENCE: f64 = 0.9;
/// Bins each side of a peak that make its neighbourhood.
pub const HALF_WINDOW: usize = 10;

/// A spectral line with a harmonic: a self-excited oscillation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SelfExcitedLine {
    /// The channel whose auto-spectrum shows it.
    pub channel: String,
    /// The line's frequency (its bin) [Hz].
    pub f_hz: f64,
    /// The second harmonic's bin [Hz].
    pub harmonic_hz: f64,
    /// The line over the median of its neighbourhood.
    pub line_ratio: f64,
    /// The coherence between `channel` and the second sensor at the line and the harmonic.
    pub coherence: (f64, f64),
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The ratio of bin `k` of `p` to the median of its ±HALF_WINDOW neighbours (the bin itself and
/// its two neighbours left out, so that a line two bins wide does not raise its own floor).
fn ratio_at(p: &[f64], k: usize) -> f64 {
    let lo = k.saturating_sub(HALF_WINDOW);
    let hi = (k + HALF_WINDOW + 1).min(p.len());
    let mut around: Vec<f64> = (lo..hi)
        .filter(|&i| i.abs_diff(k) > 1)
        .map(|i| p[i])
        .collect();
    if around.is_empty() {
        return 0.0;
    }
    let floor = median(&mut around);
    if floor > 0.0 {
        p[k] / floor
    } else {
        f64::INFINITY
    }
}

/// The self-excited line in the auto-spectrum of channel `x` within `band` [Hz], checked for
/// coherence against channel `y` (another pressure sensor), if there is one: `None` when the
/// strongest peak of the band is no such line.
pub fn self_excited_line(
    s: &CrossSpectra,
    x: usize,
    y: usize,
    band: (f64, f64),
) -> Option<SelfExcitedLine> {
    let p = s.auto(x);
    let f = &s.freqs_hz;
    let df = s.config.df_hz();
    let inside: Vec<usize> = (0..f.len())
        .filter(|&k| f[k] >= band.0 && f[k] <= band.1)
        .collect();
    let k = *inside.iter().max_by(|&&a, &&b| p[a].total_cmp(&p[b]))?;
    let line_ratio = ratio_at(&p, k);
    if line_ratio < LINE_RATIO {
        return None;
    }
    // the harmonic within 1.5 bins of twice the line (the line's own bin is ±df/2)
    let h = (0..f.len())
        .filter(|&i| (f[i] - 2.0 * f[k]).abs() <= 1.5 * df)
        .max_by(|&a, &b| p[a].total_cmp(&p[b]))?;
    if ratio_at(&p, h) < HARMONIC_RATIO {
        return None;
    }
    let coherence = s.coherence(x, y).map_or((1.0, 1.0), |g| (g[k], g[h]));
    if x != y && (coherence.0 < MIN_COHERENCE || coherence.1 < MIN_COHERENCE) {
        return None;
    }
    Some(SelfExcitedLine {
        channel: s.channels[x].name.clone(),
        f_hz: f[k],
        harmonic_hz: f[h],
        line_ratio,
        coherence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::{Pairs, Welch, WelchConfig};
    use crate::units::Quantity;

    /// Two sensors of `signal(t)` plus independent noise, 10 min at 100 Hz.
    fn spectra(signal: impl Fn(f64) -> f64) -> CrossSpectra {
        let fs = 100.0;
        let n = 60_000;
        let mut state = 7u64;
        let mut noise = move || {
            // xorshift, then the sum of 4 uniforms: roughly normal
            (0..4)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .sum::<f64>()
        };
        let rows: Vec<Vec<f64>> = (0..2)
            .map(|_| (0..n).map(|i| signal(i as f64 / fs) + noise()).collect())
            .collect();
        let ids = vec![
            crate::spectral::ChannelId::new("p_aft", Quantity::Pressure),
            crate::spectral::ChannelId::new("p_fwd", Quantity::Pressure),
        ];
        let mut w = Welch::new(WelchConfig::new(fs), ids, &Pairs::All).unwrap();
        let cols: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
        w.push(&cols).unwrap();
        w.finish().unwrap()
    }

    #[test]
    fn a_line_with_its_harmonic_is_found_and_a_resonance_is_not() {
        use std::f64::consts::TAU;
        // a limit cycle: a clipped sine at 1.75 Hz (odd and even harmonics from the asymmetry)
        let cycle = spectra(|t| {
            let v = 5.0 * (TAU * 1.75 * t).sin();
            v.min(3.0) + 0.5 * v.abs()
        });
        let line = self_excited_line(&cycle, 0, 1, (0.5, 12.0)).unwrap();
        assert!((line.f_hz - 1.75).abs() < 0.2, "{line:?}");
        assert!((line.harmonic_hz - 3.5).abs() < 0.3, "{line:?}");
        assert!(
            line.coherence.0 > 0.99 && line.coherence.1 > 0.9,
            "{line:?}"
        );
        // a pure sine has no harmonic: a line, but not a self-excited oscillation's mark
        let sine = spectra(|t| 5.0 * (TAU * 1.75 * t).sin());
        assert_eq!(self_excited_line(&sine, 0, 1, (0.5, 12.0)), None);
        // broadband noise: no line at all
        let flat = spectra(|_| 0.0);
        assert_eq!(self_excited_line(&flat, 0, 1, (0.5, 12.0)), None);
    }
}
