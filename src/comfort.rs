//! Whole-body vibration comfort after ISO 2631-1: the frequency weightings Wk (vertical, comfort),
//! Wd and Wf (motion sickness) as analog transfer functions (the ISO 8041 form: band-limiting
//! high- and low-pass, acceleration–velocity transition, upward step), applied to an
//! acceleration PSD: a_w² = ∫|W(f)|² S(f) df. Not as a digital filter: at fs = 100 Hz a digital
//! filter cannot represent the 100 Hz band limit of Wk.
//!
//! Fed by `spectral` (acceleration auto-spectra); read by `report`.

use num_complex::Complex64;
use std::f64::consts::{PI, SQRT_2};

/// An ISO 2631-1 frequency weighting: corner frequencies [Hz] and quality factors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighting {
    /// Name (`Wk`, `Wd`, `Wf`).
    pub name: &'static str,
    /// High-pass corner f1 [Hz].
    pub f1: f64,
    /// Low-pass corner f2 [Hz].
    pub f2: f64,
    /// Transition numerator corner f3 [Hz] (∞: none).
    pub f3: f64,
    /// Transition denominator corner f4 [Hz] and its Q.
    pub f4: f64,
    /// The quality factor of the f4 pole pair.
    pub q4: f64,
    /// Upward step numerator f5 [Hz] and Q5 (∞: no step).
    pub f5: f64,
    /// The quality factor of the f5 zero pair.
    pub q5: f64,
    /// Upward step denominator f6 [Hz] and Q6.
    pub f6: f64,
    /// The quality factor of the f6 pole pair.
    pub q6: f64,
}

/// Wk: vertical whole-body vibration, comfort (ISO 2631-1 Table A.1).
pub const WK: Weighting = Weighting {
    name: "Wk",
    f1: 0.4,
    f2: 100.0,
    f3: 12.5,
    f4: 12.5,
    q4: 0.63,
    f5: 2.37,
    q5: 0.91,
    f6: 3.35,
    q6: 0.91,
};
/// Wd: horizontal whole-body vibration.
pub const WD: Weighting = Weighting {
    name: "Wd",
    f1: 0.4,
    f2: 100.0,
    f3: 2.0,
    f4: 2.0,
    q4: 0.63,
    f5: f64::INFINITY,
    q5: 1.0,
    f6: f64::INFINITY,
    q6: 1.0,
};
/// Wf: vertical motion, motion sickness.
pub const WF: Weighting = Weighting {
    name: "Wf",
    f1: 0.08,
    f2: 0.63,
    f3: f64::INFINITY,
    f4: 0.25,
    q4: 0.86,
    f5: 0.0625,
    q5: 0.80,
    f6: 0.10,
    q6: 0.80,
};

impl Weighting {
    /// W(i 2π f), the product of the four stages.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let s = Complex64::new(0.0, 2.0 * PI * f_hz);
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2) = (w(self.f1), w(self.f2));
        let high = s * s / (s * s + SQRT_2 * w1 * s + w1 * w1);
        let low = w2 * w2 / (s * s + SQRT_2 * w2 * s + w2 * w2);
        let num3 = if self.f3.is_finite() {
            1.0 + s / w(self.f3)
        } else {
            Complex64::new(1.0, 0.0)
        };
        let w4 = w(self.f4);
        let trans = num3 / (1.0 + s / (self.q4 * w4) + s * s / (w4 * w4));
        let step = if self.f5.is_finite() {
            let (w5, w6) = (w(self.f5), w(self.f6));
            // (s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²): gain (f5/f6)² below the step, 1 above
            (s * s + w5 / self.q5 * s + w5 * w5) / (s * s + w6 / self.q6 * s + w6 * w6)
        } else {
            Complex64::new(1.0, 0.0)
        };
        high * low * trans * step
    }

    /// |W(f)|.
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.response(f_hz).norm()
    }

    /// The weighted rms a_w = √(∫|W|² S df) of an acceleration PSD `s` [(m/s²)²/Hz] on bins `f`
    /// [Hz] (rectangle rule on the Welch bins; the DC bin is skipped).
    pub fn weighted_rms(&self, f: &[f64], s: &[f64]) -> f64 {
        if f.len() < 2 {
            return 0.0;
        }
        let df = f[1] - f[0];
        f.iter()
            .zip(s)
            .skip(1)
            .map(|(&fk, &sk)| self.magnitude(fk).powi(2) * sk)
            .sum::<f64>()
            .sqrt()
            * df.sqrt()
    }
}

/// The motion sickness dose value MSDV = a_w(Wf)·√T [m/s^1.5] for a stationary record of `t_s`.
pub fn msdv(a_wf: f64, t_s: f64) -> f64 {
    a_wf * t_s.sqrt()
}

/// The ISO 2631-1 (Annex C) reaction to a weighted rms acceleration on public transport [m/s²].
/// The standard's bands overlap; the upper one is given where they do.
pub fn comfort_reaction(a_w: f64) -> &'static str {
    match a_w {
        x if x < 0.315 => "not uncomfortable",
        x if x < 0.63 => "a little uncomfortable",
        x if x < 1.0 => "fairly uncomfortable",
        x if x < 1.6 => "uncomfortable",
        x if x < 2.5 => "very uncomfortable",
        _ => "extremely uncomfortable",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wk_against_the_iso_table_values() {
        // ISO 2631-1 Table 3 gives the Wk factors (×1000) 482 at 1 Hz, 1054 at 6.3 Hz,
        // 531 at 2 Hz, 1036 at 8 Hz.
        for (f, want) in [(1.0, 0.482), (6.3, 1.054), (2.0, 0.531), (8.0, 1.036)] {
            let got = WK.magnitude(f);
            assert!(
                (got / want - 1.0).abs() < 0.01,
                "Wk({f}) = {got}, table {want}"
            );
        }
        // and the Wf factors 695 at 0.1 Hz, 1006 at 0.16 Hz, 619 at 0.315 Hz, 224 at 0.5 Hz
        for (f, want) in [(0.1, 0.695), (0.16, 1.006), (0.315, 0.619), (0.5, 0.224)] {
            let got = WF.magnitude(f);
            assert!(
                (got / want - 1.0).abs() < 0.01,
                "Wf({f}) = {got}, table {want}"
            );
        }
    }

    #[test]
    fn band_limits_and_weighted_rms() {
        assert!(WK.magnitude(0.05) < 0.02 && WK.magnitude(400.0) < 0.1);
        assert!((WD.magnitude(0.5) - 1.0).abs() < 0.15);
        // Wf peaks near 0.16–0.2 Hz and is small above 1 Hz
        assert!(WF.magnitude(0.16) > 0.9 && WF.magnitude(2.0) < 0.1);
        // a sine of 1 m/s² rms at 6.3 Hz: a_w = |Wk(6.3)| (PSD as one bin of width df)
        let df = 0.05;
        let f: Vec<f64> = (0..400).map(|k| k as f64 * df).collect();
        let mut s = vec![0.0; 400];
        s[126] = 1.0 / df; // 6.3 Hz
        assert!((WK.weighted_rms(&f, &s) - WK.magnitude(6.3)).abs() < 1e-12);
        assert_eq!(comfort_reaction(0.2), "not uncomfortable");
        assert_eq!(comfort_reaction(1.2), "uncomfortable");
        assert!((msdv(0.1, 3600.0) - 6.0).abs() < 1e-12);
    }
}
