//! Per-channel statistics: moments of the samples and the peaks of the auto-spectrum.

/// Moments of one channel's samples (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Moments {
    /// Mean, in the channel's SI unit.
    pub mean: f64,
    /// Standard deviation about the mean (population, ddof = 0 as numpy).
    pub std: f64,
    /// Root mean square (about zero).
    pub rms: f64,
    /// Smallest sample.
    pub min: f64,
    /// Largest sample.
    pub max: f64,
}

/// Moments of `x` (two passes, for accuracy with large means such as absolute pressures).
pub fn moments(x: &[f64]) -> Moments {
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    let ms = x.iter().map(|v| v * v).sum::<f64>() / n;
    Moments {
        mean,
        std: var.sqrt(),
        rms: ms.sqrt(),
        min: x.iter().copied().fold(f64::INFINITY, f64::min),
        max: x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// [`Moments`] accumulated block by block (a streamed record). Sums are taken about the first
/// sample, so a large mean (an absolute pressure) costs no precision in the variance.
#[derive(Debug, Clone, Copy, Default)]
pub struct MomentsAcc {
    n: usize,
    shift: f64,
    sum: f64,
    sum_sq: f64,
    sum_sq_zero: f64,
    min: f64,
    max: f64,
}

impl MomentsAcc {
    /// The moments of `x` accumulated as a stream would (the same numbers, bit for bit, as
    /// `x` pushed block by block).
    pub fn of(x: &[f64]) -> Moments {
        let mut a = MomentsAcc::default();
        a.push(x);
        a.moments()
    }

    /// Adds the samples `x`.
    pub fn push(&mut self, x: &[f64]) {
        if x.is_empty() {
            return;
        }
        if self.n == 0 {
            self.shift = x[0];
            self.min = f64::INFINITY;
            self.max = f64::NEG_INFINITY;
        }
        for &v in x {
            let d = v - self.shift;
            self.sum += d;
            self.sum_sq += d * d;
            self.sum_sq_zero += v * v;
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
        self.n += x.len();
    }

    /// The moments of everything pushed.
    pub fn moments(&self) -> Moments {
        let n = self.n.max(1) as f64;
        let d = self.sum / n;
        let var = (self.sum_sq / n - d * d).max(0.0);
        Moments {
            mean: self.shift + d,
            std: var.sqrt(),
            rms: (self.sum_sq_zero / n).sqrt(),
            min: if self.n == 0 { f64::INFINITY } else { self.min },
            max: if self.n == 0 {
                f64::NEG_INFINITY
            } else {
                self.max
            },
        }
    }
}

/// A peak of an auto-spectrum.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Peak {
    /// Frequency [Hz], refined by a parabola through the peak bin and its neighbours.
    pub freq_hz: f64,
    /// Spectral value at the peak bin.
    pub value: f64,
    /// Height above the higher of the two bases (as scipy.signal.peak_prominences).
    pub prominence: f64,
}

/// Peaks of spectrum `s` on bins `f`: local maxima (DC excluded) whose prominence is at least
/// half their height (they stand out by a factor 2 from the higher neighbouring trough) and whose
/// height is at least `min_rel` of the largest value; strongest first, at most `max_peaks`.
/// Welch noise makes many small local maxima; the prominence rule keeps the resonances.
pub fn peaks(f: &[f64], s: &[f64], min_rel: f64, max_peaks: usize) -> Vec<Peak> {
    let n = s.len();
    if n < 3 {
        return Vec::new();
    }
    let top = s.iter().copied().fold(0.0, f64::max);
    let mut out = Vec::new();
    for i in 1..n - 1 {
        if !(s[i] > s[i - 1] && s[i] >= s[i + 1]) || s[i] < min_rel * top {
            continue;
        }
        // Bases: the minimum between the peak and the nearest higher sample on each side.
        let mut left = s[i];
        let mut j = i;
        while j > 0 && s[j - 1] <= s[i] {
            j -= 1;
            left = left.min(s[j]);
        }
        let mut right = s[i];
        let mut j = i;
        while j + 1 < n && s[j + 1] <= s[i] {
            j += 1;
            right = right.min(s[j]);
        }
        let prominence = s[i] - left.max(right);
        if prominence < 0.5 * s[i] {
            continue;
        }
        let (a, b, c) = (s[i - 1], s[i], s[i + 1]);
        let d = a - 2.0 * b + c;
        let shift = if d < 0.0 { 0.5 * (a - c) / d } else { 0.0 };
        let df = f[i + 1] - f[i];
        out.push(Peak {
            freq_hz: f[i] + shift.clamp(-0.5, 0.5) * df,
            value: b,
            prominence,
        });
    }
    out.sort_by(|p, q| q.value.total_cmp(&p.value));
    out.truncate(max_peaks);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_moments_equal_two_pass_moments() {
        let x: Vec<f64> = (0..10_000)
            .map(|i| 4600.0 + 100.0 * (i as f64 * 0.37).sin())
            .collect();
        let mut acc = MomentsAcc::default();
        for c in x.chunks(777) {
            acc.push(c);
        }
        let (a, b) = (acc.moments(), moments(&x));
        assert!((a.mean - b.mean).abs() < 1e-12 * b.mean);
        assert!((a.std - b.std).abs() < 1e-10 * b.std, "{} {}", a.std, b.std);
        assert!((a.rms - b.rms).abs() < 1e-12 * b.rms);
        assert_eq!((a.min, a.max), (b.min, b.max));
    }

    #[test]
    fn moments_of_a_known_set() {
        let m = moments(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m.mean, 2.5);
        assert!((m.std - 1.25f64.sqrt()).abs() < 1e-15);
        assert!((m.rms - 7.5f64.sqrt()).abs() < 1e-15);
        assert_eq!((m.min, m.max), (1.0, 4.0));
    }

    #[test]
    fn two_resonances_are_found_and_ripples_ignored() {
        let f: Vec<f64> = (0..500).map(|i| i as f64 * 0.02).collect();
        let lor = |x: f64, f0: f64, w: f64| 1.0 / (1.0 + ((x - f0) / w).powi(2));
        let s: Vec<f64> = f
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                2.0 * lor(x, 2.0, 0.3)
                    + 5.0 * lor(x, 5.13, 0.4)
                    + if i % 2 == 0 { 0.01 } else { 0.0 }
            })
            .collect();
        let p = peaks(&f, &s, 0.01, 5);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!((p[0].freq_hz - 5.13).abs() < 0.01, "{p:?}");
        assert!((p[1].freq_hz - 2.0).abs() < 0.02, "{p:?}");
    }
}
