//! The Chapter 2 figures of one catalogue entry drawn from a trial's spectra, and the thesis's
//! statements checked on those spectra. The command that draws the whole catalogue and writes
//! `figures/README.md` belongs to the `figures chapter2` command.

use num_complex::Complex64;

use super::catalogue::{Claim, Entry, Kind};
use super::chart::{colors, Band, Chart, Line};
use super::{estimator_card, nice_max};
use crate::ingest::Manifest;
use crate::spectral::{estimate, CrossSpectra, Pairs, WelchConfig};
use crate::trial::Trial;
use crate::units::{Quantity, PA_PER_MMWC};

/// A trial and its spectra.
pub struct TrialSpectra {
    /// The trial.
    pub trial: Trial,
    /// Its spectra (all pairs, scipy's defaults with nperseg 512).
    pub spectra: CrossSpectra,
}

impl TrialSpectra {
    /// The spectra of `trial` (all pairs, scipy's defaults with nperseg 512).
    ///
    /// # Errors
    /// The trial is too short for the estimator.
    pub fn new(trial: Trial) -> Result<TrialSpectra, crate::spectral::SpectralError> {
        let spectra = estimate(&trial, &WelchConfig::new(trial.fs_hz), &Pairs::All)?;
        Ok(TrialSpectra { trial, spectra })
    }

    /// Reads the entry `name` of `manifest` and estimates its spectra; `Err` is the one-line
    /// message of the failure (reading or estimating).
    pub fn load(manifest: &Manifest, name: &str) -> Result<TrialSpectra, String> {
        let trial = manifest.load_trial(name, None).map_err(|e| e.to_string())?;
        TrialSpectra::new(trial).map_err(|e| e.to_string())
    }

    fn idx(&self, ch: &str) -> Result<usize, String> {
        self.trial.channel_index(ch).ok_or_else(|| {
            format!(
                "channel '{ch}' not in trial '{}'",
                self.trial.metadata.name.as_deref().unwrap_or("?")
            )
        })
    }

    fn band(&self, lo: f64, hi: f64) -> Vec<usize> {
        (0..self.spectra.freqs_hz.len())
            .filter(|&k| (lo..=hi).contains(&self.spectra.freqs_hz[k]))
            .collect()
    }

    fn band_std(&self, ch: usize, lo: f64, hi: f64) -> f64 {
        let p = self.spectra.auto(ch);
        (self.band(lo, hi).iter().map(|&k| p[k]).sum::<f64>() * self.spectra.config.df_hz()).sqrt()
    }
}

/// The channel pair a figure is about (for cross, coherence and phase claims).
fn pair<'a>(kind: &Kind<'a>) -> Option<(&'a str, &'a str)> {
    match *kind {
        Kind::Cross(x, y) | Kind::Coherence(x, y) | Kind::PsdPairPhase(x, y) => Some((x, y)),
        Kind::Psd(_) => None,
    }
}

/// Evaluates a claim on the trial's spectra: whether it holds, and what was measured.
pub fn evaluate(entry: &Entry, claim: &Claim, ts: &TrialSpectra) -> Result<(bool, String), String> {
    let s = &ts.spectra;
    let f = &s.freqs_hz;
    let pair_idx = || -> Result<(usize, usize), String> {
        let (x, y) = pair(&entry.kind).ok_or("claim needs a channel pair")?;
        Ok((ts.idx(x)?, ts.idx(y)?))
    };
    Ok(match *claim {
        Claim::PeakIn(ch, lo, hi) | Claim::DominantIn(ch, lo, hi) => {
            let mag: Vec<f64> = if ch == "cross" {
                let (x, y) = pair_idx()?;
                s.cross(x, y)
                    .expect("all pairs")
                    .iter()
                    .map(|v| v.norm())
                    .collect()
            } else {
                s.auto(ts.idx(ch)?)
            };
            if let Claim::DominantIn(..) = claim {
                let k = ts
                    .band(0.5, 10.0)
                    .into_iter()
                    .max_by(|&a, &b| mag[a].total_cmp(&mag[b]))
                    .ok_or("empty band")?;
                return Ok((
                    f[k] >= lo && f[k] <= hi,
                    format!("largest over 0.5–10 Hz at {:.2} Hz", f[k]),
                ));
            }
            let wide = ts.band(lo - 1.0, hi + 1.0);
            let (a, b) = (wide[0], *wide.last().ok_or("empty band")?);
            let mut best: Option<usize> = None;
            for k in a + 1..b {
                if !(f[k] >= lo && f[k] <= hi && mag[k] >= mag[k - 1] && mag[k] >= mag[k + 1]) {
                    continue;
                }
                let left = mag[a..=k].iter().copied().fold(f64::INFINITY, f64::min);
                let right = mag[k..=b].iter().copied().fold(f64::INFINITY, f64::min);
                if mag[k] >= 1.5 * left.max(right) && best.is_none_or(|j| mag[k] > mag[j]) {
                    best = Some(k);
                }
            }
            match best {
                Some(k) => (true, format!("peak at {:.2} Hz", f[k])),
                None => (
                    false,
                    format!("no peak standing 1.5× above its troughs in {lo}–{hi} Hz"),
                ),
            }
        }
        Claim::Phase(lo, hi, deg, tol) => {
            let (x, y) = pair_idx()?;
            let c = s.cross(x, y).expect("all pairs");
            let sum: Complex64 = ts.band(lo, hi).iter().map(|&k| c[k]).sum();
            let p = sum.arg().to_degrees().rem_euclid(360.0);
            let d = (p - deg + 180.0).rem_euclid(360.0) - 180.0;
            (d.abs() <= tol, format!("phase {p:.0}° over {lo}–{hi} Hz"))
        }
        Claim::CoherentIn(lo, hi, min) => {
            let (x, y) = pair_idx()?;
            let g = s.coherence(x, y).expect("all pairs");
            let m = ts.band(lo, hi).iter().map(|&k| g[k]).fold(0.0, f64::max);
            (m > min, format!("max γ² {m:.2} in {lo}–{hi} Hz"))
        }
        Claim::MeanCoherence(lo, hi, min) => {
            let (x, y) = pair_idx()?;
            let g = s.coherence(x, y).expect("all pairs");
            let b = ts.band(lo, hi);
            let m = b.iter().map(|&k| g[k]).sum::<f64>() / b.len().max(1) as f64;
            (m > min, format!("mean γ² {m:.2} over {lo}–{hi} Hz"))
        }
        Claim::WeakerThan(a, b, lo, hi, ratio) => {
            let r = ts.band_std(ts.idx(a)?, lo, hi) / ts.band_std(ts.idx(b)?, lo, hi);
            (r < ratio, format!("std {a}/{b} = {r:.2} over {lo}–{hi} Hz"))
        }
    })
}

/// The phase of S_xy averaged over 5 bins (complex sum, as MODEL.md §16 forms band phases),
/// unwrapped from the lowest frequency with energy; bins whose averaged |S| is below 1 % of the
/// largest are left out (their phase is noise). Averaging keeps the unwrapping from turning the
/// wrong way through bins of low coherence; a step of nearly half a turn (150°–210°) is taken
/// upward, as the thesis draws its 0° → 180° → 360° progressions.
fn smoothed_phase(v: &[Complex64], n: usize) -> Vec<f64> {
    let avg: Vec<Complex64> = (0..n)
        .map(|k| {
            let a = k.saturating_sub(2);
            let b = (k + 3).min(v.len());
            v[a..b].iter().sum::<Complex64>()
        })
        .collect();
    let top = avg.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut out = vec![f64::NAN; n];
    let mut last: Option<f64> = None;
    for (k, z) in avg.iter().enumerate() {
        if z.norm() < 0.01 * top {
            continue;
        }
        let mut p = z.arg().to_degrees();
        if let Some(prev) = last {
            while p - prev > 210.0 {
                p -= 360.0;
            }
            while p - prev <= -150.0 {
                p += 360.0;
            }
        }
        out[k] = p;
        last = Some(p);
    }
    // one convention for every figure: whole turns taken off so that the median phase lies in
    // [−90°, 270°) (an antiphase band reads +180°, an in-phase one 0°)
    let mut finite: Vec<f64> = out.iter().copied().filter(|p| p.is_finite()).collect();
    if !finite.is_empty() {
        finite.sort_by(f64::total_cmp);
        let median = finite[finite.len() / 2];
        let turns = ((median + 90.0) / 360.0).floor();
        out.iter_mut().for_each(|p| *p -= 360.0 * turns);
    }
    out
}

/// Room above the data for the legend box, as a factor on the largest value.
const HEADROOM: f64 = 1.45;

/// A phase axis fitted to the data in multiples of 90°, with one more quarter turn above (the
/// legend's room) and ticks at 90° (180° when that would give more than 10 ticks).
fn phase_range(phase: &[f64]) -> (f64, f64) {
    let (pmin, pmax) = phase
        .iter()
        .filter(|p| p.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &p| {
            (a.min(p), b.max(p))
        });
    if !pmin.is_finite() {
        return (-180.0, 360.0);
    }
    let lo = ((pmin - 10.0) / 90.0).floor() * 90.0;
    let hi = ((pmax + 10.0) / 90.0).ceil() * 90.0;
    (lo, hi + 90.0)
}

/// The tick step of a phase axis over `range`: 90°, or 180° beyond ten ticks.
fn phase_step(range: (f64, f64)) -> f64 {
    if (range.1 - range.0) / 90.0 > 10.0 {
        180.0
    } else {
        90.0
    }
}

/// How a channel is shown in a spectrum: pressures in mmWc (as the thesis plots them),
/// accelerations in m/s², other converted quantities in SI, a unit cobble does not convert as
/// logged. The factor from the channel's samples to the shown unit, and the unit.
fn shown(c: &crate::trial::Channel) -> (f64, String) {
    match c.quantity {
        Quantity::Pressure => (1.0 / PA_PER_MMWC, "mmWc".into()),
        Quantity::Acceleration => (1.0, "m/s²".into()),
        _ => (1.0, c.unit().to_string()),
    }
}

/// The display factor and unit of S_xy of channels `x` and `y` (`(mmWc)²/Hz`,
/// `mmWc·(m/s²)/Hz`, `(kn)²/Hz`; a dimensionless channel contributes nothing).
fn display(x: &crate::trial::Channel, y: &crate::trial::Channel) -> (f64, String) {
    let ((fx, ux), (fy, uy)) = (shown(x), shown(y));
    let paren = |u: &str| {
        if u.contains('/') {
            format!("({u})")
        } else {
            u.to_string()
        }
    };
    let unit = match (ux.as_str(), uy.as_str()) {
        ("1", "1") => "1/Hz".to_string(),
        ("1", u) | (u, "1") => format!("{}/Hz", paren(u)),
        (a, b) if a == b => format!("({a})²/Hz"),
        (a, b) => format!("{}·{}/Hz", paren(a), paren(b)),
    };
    (fx * fy, unit)
}

/// The chart of a catalogue entry.
pub fn chart(entry: &Entry, ts: &TrialSpectra) -> Result<Chart, String> {
    kind_chart(
        entry.kind,
        format!("Fig. {}: {}", entry.thesis, entry.caption),
        entry.id,
        entry.x_max,
        ts,
    )
}

/// A Chapter 2-style chart of any trial: `kind` of its channels, titled `title`, labelled `id` on
/// the estimator card, up to `x_max` Hz.
pub fn kind_chart(
    kind: Kind<'_>,
    title: String,
    id: &str,
    x_max: f64,
    ts: &TrialSpectra,
) -> Result<Chart, String> {
    let s = &ts.spectra;
    let n = s.freqs_hz.iter().filter(|&&f| f <= x_max + 1e-9).count();
    let f = s.freqs_hz[..n].to_vec();
    let nyq = s.config.fs_hz / 2.0;
    let mut c = Chart {
        title,
        x_desc: "Frequency of encounter [Hz]".into(),
        y_desc: String::new(),
        y2_desc: None,
        x_range: (0.0, x_max),
        y_range: (0.0, 1.0),
        y2_range: (0.0, 1.0),
        legend_low: false,
        markers: vec![],
        log_y: false,
        y2_step: Some(90.0),
        lines: vec![],
        bands: vec![],
        hlines: vec![],
        alias_from: Some(0.8 * nyq),
        card: estimator_card(ts.trial.metadata.name.as_deref().unwrap_or("?"), s),
    };
    c.card[0] = format!(
        "{} (cobble {}), {}",
        id,
        env!("CARGO_PKG_VERSION"),
        c.card[0]
    );
    if ts.trial.metadata.is_synthetic() {
        c.card.push(SYNTHETIC_NOTE.into());
    }
    let (lo, hi) = s.psd_interval_factors(0.95);
    match kind {
        Kind::Psd(ch) => {
            let i = ts.idx(ch)?;
            let c_i = &ts.trial.channels[i];
            let (scale, unit) = display(c_i, c_i);
            let y: Vec<f64> = s.auto(i)[..n].iter().map(|v| v * scale).collect();
            c.y_desc = format!("S {ch} [{unit}]");
            c.y_range = (
                0.0,
                nice_max(y.iter().copied().fold(0.0, f64::max) * hi * HEADROOM),
            );
            c.bands.push(Band {
                x: f.clone(),
                lo: y.iter().map(|v| v * lo).collect(),
                hi: y.iter().map(|v| v * hi).collect(),
                color: colors::BLUE,
                label: "95 % χ² interval".into(),
            });
            c.lines.push(Line {
                label: ch.into(),
                x: f,
                y,
                color: colors::BLUE,
                secondary: false,
                dashed: false,
            });
        }
        Kind::Cross(x, y) => {
            let (ix, iy) = (ts.idx(x)?, ts.idx(y)?);
            let (scale, unit) = display(&ts.trial.channels[ix], &ts.trial.channels[iy]);
            let v = s.cross(ix, iy).expect("all pairs");
            let mag: Vec<f64> = v[..n].iter().map(|z| z.norm() * scale).collect();
            let phase = smoothed_phase(&v, n);
            c.y_desc = format!("|S {x},{y}| [{unit}]");
            c.y2_desc = Some("Phase [deg]".into());
            c.y_range = (
                0.0,
                nice_max(mag.iter().copied().fold(0.0, f64::max) * HEADROOM),
            );
            c.y2_range = phase_range(&phase);
            c.y2_step = Some(phase_step(c.y2_range));
            c.lines.push(Line {
                label: "abs. value".into(),
                x: f.clone(),
                y: mag,
                color: colors::BLUE,
                secondary: false,
                dashed: false,
            });
            c.lines.push(Line {
                label: "phase angle (5-bin average, unwrapped)".into(),
                x: f,
                y: phase,
                color: colors::RED,
                secondary: true,
                dashed: true,
            });
        }
        Kind::Coherence(x, y) => {
            let (ix, iy) = (ts.idx(x)?, ts.idx(y)?);
            let g = s.coherence(ix, iy).expect("all pairs");
            c.y_desc = format!("Coherence γ² {x},{y}");
            c.y_range = (0.0, 1.0);
            c.legend_low = true;
            c.hlines
                .push((s.coherence_significance(0.05), "95 % significance".into()));
            c.lines.push(Line {
                label: "coherence".into(),
                x: f,
                y: g[..n].to_vec(),
                color: colors::BLUE,
                secondary: false,
                dashed: false,
            });
        }
        Kind::PsdPairPhase(a, b) => {
            let (ia, ib) = (ts.idx(a)?, ts.idx(b)?);
            let c_a = &ts.trial.channels[ia];
            let (scale, unit) = display(c_a, c_a);
            let ya: Vec<f64> = s.auto(ia)[..n].iter().map(|v| v * scale).collect();
            let yb: Vec<f64> = s.auto(ib)[..n].iter().map(|v| v * scale).collect();
            let v = s.cross(ia, ib).expect("all pairs");
            let phase = smoothed_phase(&v, n);
            c.y_desc = format!("S [{unit}]");
            c.y2_desc = Some(format!("Phase {a}→{b} [deg]"));
            let top = ya.iter().chain(&yb).copied().fold(0.0, f64::max);
            c.y_range = (0.0, nice_max(top * HEADROOM));
            c.y2_range = phase_range(&phase);
            c.y2_step = Some(phase_step(c.y2_range));
            c.lines.push(Line {
                label: format!("abs. value, {a}"),
                x: f.clone(),
                y: ya,
                color: colors::BLUE,
                secondary: false,
                dashed: false,
            });
            c.lines.push(Line {
                label: format!("abs. value, {b}"),
                x: f.clone(),
                y: yb,
                color: colors::GREEN,
                secondary: false,
                dashed: false,
            });
            c.lines.push(Line {
                label: "phase angle".into(),
                x: f,
                y: phase,
                color: colors::RED,
                secondary: true,
                dashed: true,
            });
        }
    }
    Ok(c)
}

/// The card line of a figure drawn from a synthetic trial.
pub const SYNTHETIC_NOTE: &str =
    "synthetic trial: cobble's model and a simulated recording chain (trials/README.md), not a recording";

/// Whether a manifest entry is a synthetic trial: it records its true parameters (`[truth]`) or
/// its notes say so.
pub fn is_synthetic(e: &crate::ingest::ManifestEntry) -> bool {
    e.truth.is_some()
        || e.notes
            .as_deref()
            .is_some_and(|n| n.to_ascii_lowercase().contains("synthetic"))
}

#[cfg(test)]
mod display_tests {
    use super::*;
    use crate::trial::Channel;
    use crate::units::Unit;

    fn ch(unit: Unit) -> Channel {
        Channel {
            name: "c".into(),
            quantity: unit.quantity(),
            source_unit: unit,
            samples: Vec::new(),
            x_m: None,
            prefilter: None,
        }
    }

    #[test]
    fn cross_spectra_name_both_channels_units() {
        let (p, a) = (ch(Unit::Pa), ch(Unit::G));
        let (f, u) = display(&p, &p);
        assert_eq!(u, "(mmWc)²/Hz");
        assert!((f - 1.0 / (PA_PER_MMWC * PA_PER_MMWC)).abs() < 1e-18);
        let (f, u) = display(&p, &a);
        assert_eq!(u, "mmWc·(m/s²)/Hz");
        assert!((f - 1.0 / PA_PER_MMWC).abs() < 1e-15);
        let kn = ch(Unit::parse_or_given("kn").unwrap());
        assert_eq!(display(&kn, &kn).1, "(kn)²/Hz");
        assert_eq!(display(&ch(Unit::One), &a).1, "(m/s²)/Hz");
    }
}
