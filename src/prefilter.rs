//! The analog anti-alias prefilter of the recording chain: a Butterworth low-pass.
//!
//! H(s) = ω_c^n / ∏_k (s − s_k), with the left-half-plane poles
//! s_k = ω_c·exp(iπ(2k + n − 1)/(2n)), k = 1…n, and ω_c = 2π f_c. Then |H(f)|² = 1/(1 + (f/f_c)^{2n}).
//! The thesis chain is 4th order at 40 Hz, sampled at 100 Hz [Steen 1993 §2.1; MODEL.md §13].
//!
//! Phase is the continuous (unwrapped) sum of the pole contributions, −180° at f_c for n = 4;
//! group delay τ_g(ω) = Σ_k −Re s_k / (Re s_k² + (ω − Im s_k)²) [s].
//!
//! Uses: [`apply_to_model`] makes a model spectrum look like a measured one (auto × |H|²,
//! cross × conj(H_x)·H_y); [`correct_measured`] undoes the filter on a measured spectrum, and
//! refuses frequencies above a fraction of Nyquist (default 0.8), where division by |H|² would
//! amplify aliased energy and noise rather than restore the signal.

use num_complex::Complex64;
use std::f64::consts::PI;

use crate::trial::PrefilterSpec;

/// Default highest frequency, as a fraction of Nyquist, at which measured spectra are corrected.
pub const DEFAULT_MAX_CORRECTION_FRACTION: f64 = 0.8;

/// An analog Butterworth low-pass of any order and cutoff.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    order: u32,
    cutoff_hz: f64,
    poles: Vec<Complex64>,
}

impl Butterworth {
    /// The filter of `order` ≥ 1 with −3 dB cutoff `cutoff_hz` > 0.
    ///
    /// # Panics
    /// If `order` is 0 or `cutoff_hz` is not positive and finite ([`PrefilterSpec::parse`]
    /// already guarantees both for specs read from logs).
    pub fn new(order: u32, cutoff_hz: f64) -> Butterworth {
        assert!(order >= 1, "Butterworth order must be at least 1");
        assert!(
            cutoff_hz.is_finite() && cutoff_hz > 0.0,
            "cutoff must be positive"
        );
        let wc = 2.0 * PI * cutoff_hz;
        let n = order as f64;
        let poles = (1..=order)
            .map(|k| Complex64::from_polar(wc, PI * (2.0 * k as f64 + n - 1.0) / (2.0 * n)))
            .collect();
        Butterworth {
            order,
            cutoff_hz,
            poles,
        }
    }

    /// The thesis recording chain: 4th order, 40 Hz.
    pub fn thesis() -> Butterworth {
        Butterworth::from_spec(PrefilterSpec::THESIS)
    }

    /// The filter a channel's spec describes.
    pub fn from_spec(spec: PrefilterSpec) -> Butterworth {
        Butterworth::new(spec.order, spec.cutoff_hz)
    }

    /// Order n.
    pub fn order(&self) -> u32 {
        self.order
    }

    /// Cutoff [Hz].
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// Poles [rad/s], in the left half plane.
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }

    /// Coefficients of the denominator ∏(s − s_k), highest power first, as scipy's `a`.
    pub fn denominator(&self) -> Vec<f64> {
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for p in &self.poles {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i] += ci;
                next[i + 1] -= ci * p;
            }
            c = next;
        }
        c.into_iter().map(|z| z.re).collect()
    }

    /// Complex response H(i 2π f).
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let s = Complex64::new(0.0, 2.0 * PI * f_hz);
        let wc_n = (2.0 * PI * self.cutoff_hz).powi(self.order as i32);
        let den = self
            .poles
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, p| acc * (s - p));
        wc_n / den
    }

    /// |H(f)|, computed from the closed form 1/√(1 + (f/f_c)^{2n}).
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.power_gain(f_hz).sqrt()
    }

    /// |H(f)|² = 1/(1 + (f/f_c)^{2n}).
    pub fn power_gain(&self, f_hz: f64) -> f64 {
        1.0 / (1.0 + (f_hz / self.cutoff_hz).powi(2 * self.order as i32))
    }

    /// Unwrapped phase [rad]: 0 at DC, −nπ/4 at f_c, → −nπ/2 as f → ∞.
    pub fn phase(&self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz;
        // arg 1/(iω − s_k) = −atan2(ω − Im s_k, −Re s_k); each term is continuous in ω.
        -self
            .poles
            .iter()
            .map(|p| (w - p.im).atan2(-p.re))
            .sum::<f64>()
            + self.poles.iter().map(|p| (-p.im).atan2(-p.re)).sum::<f64>()
    }

    /// Group delay τ_g = −dφ/dω [s].
    pub fn group_delay(&self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz;
        self.poles
            .iter()
            .map(|p| -p.re / (p.re * p.re + (w - p.im) * (w - p.im)))
            .sum()
    }
}

/// The filters of a set of channels; `None` means the channel is unfiltered (gain 1).
pub fn cross_gain(x: Option<&Butterworth>, y: Option<&Butterworth>, f_hz: f64) -> Complex64 {
    let h = |b: Option<&Butterworth>| b.map_or(Complex64::new(1.0, 0.0), |b| b.response(f_hz));
    h(x).conj() * h(y)
}

/// Applies the recording chain to a model (cross-)spectrum: S_xy · conj(H_x)·H_y at each `f_hz`
/// (|H|² for auto-spectra), in place.
pub fn apply_to_model(
    f_hz: &[f64],
    sxy: &mut [Complex64],
    x: Option<&Butterworth>,
    y: Option<&Butterworth>,
) {
    for (s, &f) in sxy.iter_mut().zip(f_hz) {
        *s *= cross_gain(x, y, f);
    }
}

/// A measured spectrum cannot be corrected there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("prefilter correction refused at {f_hz} Hz: above {fraction} × Nyquist ({limit_hz} Hz), where dividing by |H|² amplifies aliasing and noise; lower --fmax")]
pub struct CorrectionRefused {
    /// The frequency asked for [Hz].
    pub f_hz: f64,
    /// The highest frequency allowed [Hz].
    pub limit_hz: f64,
    /// The fraction of Nyquist in force.
    pub fraction: f64,
}

/// The highest frequency [Hz] at which [`correct_measured`] divides, for sample rate `fs_hz`.
pub fn correction_limit_hz(fs_hz: f64, fraction: f64) -> f64 {
    fraction * fs_hz / 2.0
}

/// Undoes the recording chain on a measured (cross-)spectrum: S_xy / (conj(H_x)·H_y), in place.
///
/// # Errors
/// [`CorrectionRefused`] if any frequency lies above `fraction` × Nyquist; nothing is changed
/// then. Truncate the spectrum first (`--fmax`).
pub fn correct_measured(
    f_hz: &[f64],
    sxy: &mut [Complex64],
    x: Option<&Butterworth>,
    y: Option<&Butterworth>,
    fs_hz: f64,
    fraction: f64,
) -> Result<(), CorrectionRefused> {
    let limit_hz = correction_limit_hz(fs_hz, fraction);
    if let Some(&f) = f_hz.iter().find(|&&f| f > limit_hz * (1.0 + 1e-12)) {
        return Err(CorrectionRefused {
            f_hz: f,
            limit_hz,
            fraction,
        });
    }
    for (s, &f) in sxy.iter_mut().zip(f_hz) {
        *s /= cross_gain(x, y, f);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn thesis_values_of_model_md_section_13() {
        let b = Butterworth::thesis();
        let a = b.denominator();
        let want = [1.0, 656.750178, 2.15660398e5, 4.14839325e7, 3.98987637e9];
        for (x, w) in a.iter().zip(want) {
            assert_relative_eq!(*x, w, max_relative = 1e-8);
        }
        assert_relative_eq!(b.group_delay(0.0) * 1e3, 10.397, epsilon = 5e-4);
        assert_relative_eq!(b.phase(40.0).to_degrees(), -180.0, epsilon = 1e-9);
        assert_relative_eq!(b.phase(50.0).to_degrees(), -224.141, epsilon = 1e-3);
        assert_relative_eq!(b.power_gain(40.0), 0.5, epsilon = 1e-15);
        assert_relative_eq!(b.response(50.0).norm(), 0.379036, epsilon = 1e-6);
        assert_relative_eq!(b.group_delay(40.0) * 1e3, 14.704, epsilon = 1e-3);
    }

    #[test]
    fn closed_form_magnitude_matches_the_pole_product() {
        for order in 1..=8 {
            let b = Butterworth::new(order, 12.5);
            for f in [0.0, 1.0, 12.5, 30.0, 200.0] {
                assert_relative_eq!(b.response(f).norm(), b.magnitude(f), max_relative = 1e-12);
                let ph = b.response(f).arg();
                let d = (b.phase(f) - ph).rem_euclid(2.0 * PI);
                assert!(d < 1e-9 || (2.0 * PI - d) < 1e-9, "order {order} f {f}");
            }
        }
    }

    #[test]
    fn group_delay_is_minus_phase_slope() {
        let b = Butterworth::thesis();
        for f in [3.0, 20.0, 41.0, 70.0] {
            let h = 1e-4;
            let slope = (b.phase(f + h) - b.phase(f - h)) / (2.0 * PI * 2.0 * h);
            assert_relative_eq!(-slope, b.group_delay(f), max_relative = 1e-6);
        }
    }

    #[test]
    fn model_and_correction_are_inverse_below_the_limit() {
        let b = Butterworth::thesis();
        let f: Vec<f64> = (0..=80).map(|i| i as f64 * 0.5).collect();
        let orig: Vec<Complex64> = f.iter().map(|&x| Complex64::new(1.0 + x, -x)).collect();
        let mut s = orig.clone();
        apply_to_model(&f, &mut s, Some(&b), Some(&b));
        assert_relative_eq!(s[80].re, orig[80].re * 0.5, max_relative = 1e-12);
        correct_measured(&f, &mut s, Some(&b), Some(&b), 100.0, 0.8).unwrap();
        for (a, o) in s.iter().zip(&orig) {
            assert_relative_eq!((a - o).norm(), 0.0, epsilon = 1e-9 * o.norm());
        }
        let mut s2 = orig.clone();
        s2.push(Complex64::new(1.0, 0.0));
        let mut f2 = f.clone();
        f2.push(40.5);
        let e = correct_measured(&f2, &mut s2, Some(&b), Some(&b), 100.0, 0.8).unwrap_err();
        assert_eq!(e.limit_hz, 40.0);
        assert_eq!(s2[..81], orig[..], "nothing changed on refusal");
    }

    #[test]
    fn cross_gain_of_equal_filters_has_no_phase() {
        let b = Butterworth::thesis();
        let g = cross_gain(Some(&b), Some(&b), 6.0);
        assert!(g.im.abs() < 1e-15);
        let g = cross_gain(None, Some(&b), 6.0);
        assert_relative_eq!(g.arg().to_degrees(), -22.529, epsilon = 1e-3);
    }
}
