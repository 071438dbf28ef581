//! The recording chain in the time domain: the analog Butterworth prefilter simulated at the
//! internal rate by exact discretisation, sampling at the recorder's rate with no further
//! filtering (so aliasing is what the real chain gives), sensor noise and A/D quantisation.
//!
//! The filter H(s) = Σ_k r_k/(s − p_k) (partial fractions over its distinct poles) is run in
//! modal form: x_k[n+1] = e^{p_k T} x_k[n] + (e^{p_k T} − 1)/p_k · u[n], y[n] = Re Σ_k r_k x_k[n],
//! which is the exact state-space discretisation for an input held over each internal step.

use num_complex::Complex64;

use crate::prefilter::Butterworth;

/// One channel's analog prefilter, discretised at step `T`.
#[derive(Debug, Clone)]
pub struct DiscreteFilter {
    a: Vec<Complex64>,
    b: Vec<Complex64>,
    r: Vec<Complex64>,
    x: Vec<Complex64>,
}

impl DiscreteFilter {
    /// The filter at internal step `dt_s` [s]; `None` passes the signal through.
    pub fn new(filter: Option<&Butterworth>, dt_s: f64) -> Option<DiscreteFilter> {
        let f = filter?;
        let p = f.poles();
        let wc_n = (2.0 * std::f64::consts::PI * f.cutoff_hz()).powi(f.order() as i32);
        let r: Vec<Complex64> = (0..p.len())
            .map(|k| {
                let den = (0..p.len())
                    .filter(|&j| j != k)
                    .fold(Complex64::new(1.0, 0.0), |acc, j| acc * (p[k] - p[j]));
                wc_n / den
            })
            .collect();
        let a: Vec<Complex64> = p.iter().map(|pk| (pk * dt_s).exp()).collect();
        let b = a.iter().zip(p).map(|(ak, pk)| (ak - 1.0) / pk).collect();
        Some(DiscreteFilter {
            x: vec![Complex64::new(0.0, 0.0); p.len()],
            a,
            b,
            r,
        })
    }

    /// Filters `u` in place (state carried across calls).
    pub fn run(&mut self, u: &mut [f64]) {
        for v in u.iter_mut() {
            let mut y = 0.0;
            for k in 0..self.x.len() {
                y += (self.r[k] * self.x[k]).re;
                self.x[k] = self.a[k] * self.x[k] + self.b[k] * *v;
            }
            *v = y;
        }
    }
}

/// The A/D converter of one channel: quantisation to `bits` over ±`range` (in the log's unit,
/// scaled to SI by `si_per_unit`) with clipping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// LSB [SI].
    pub lsb: f64,
    /// Full scale [SI].
    pub full_scale: f64,
}

impl Adc {
    /// An ADC of `bits` over ±`range` log units of `si_per_unit` SI each.
    pub fn new(bits: u32, range: f64, si_per_unit: f64) -> Adc {
        let lsb_units = 2.0 * range / 2f64.powi(bits as i32);
        Adc {
            lsb: lsb_units * si_per_unit,
            full_scale: range * si_per_unit,
        }
    }

    /// The converted value of `v` [SI].
    pub fn convert(&self, v: f64) -> f64 {
        ((v / self.lsb).round() * self.lsb).clamp(-self.full_scale, self.full_scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discrete_filter_has_the_analog_response_at_low_frequency() {
        // A 2 Hz sine at 1 kHz through the 40 Hz filter: amplitude |H(2)| ≈ 1 and phase
        // −7.49° (MODEL.md §13) plus the half-step delay of holding the input over each step.
        let dt = 1e-3;
        let b = Butterworth::thesis();
        let mut f = DiscreteFilter::new(Some(&b), dt).unwrap();
        let n = 5000;
        let w = 2.0 * std::f64::consts::PI * 2.0;
        let mut u: Vec<f64> = (0..n).map(|i| (w * i as f64 * dt).sin()).collect();
        f.run(&mut u);
        // least-squares fit of a sin + b cos over the last 2 s
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, &ui) in u.iter().enumerate().skip(3000) {
            let (s, c) = (w * i as f64 * dt).sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            ys += ui * s;
            yc += ui * c;
        }
        let det = ss * cc - sc * sc;
        let (a, bb) = ((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det);
        let amp = a.hypot(bb);
        let phase = bb.atan2(a).to_degrees();
        let delay = -360.0 * 2.0 * 0.5 * dt; // the hold: half an internal step
        assert!((amp - 1.0).abs() < 1e-3, "{amp}");
        assert!((phase - (-7.489 + delay)).abs() < 0.05, "{phase}");
    }

    #[test]
    fn adc_quantises_and_clips() {
        let adc = Adc::new(16, 1024.0, 9.80665);
        assert!((adc.lsb / 9.80665 - 1.0 / 32.0).abs() < 1e-15);
        assert_eq!(adc.convert(0.0), 0.0);
        let v = adc.convert(100.0);
        assert!((v - 100.0).abs() <= adc.lsb / 2.0);
        assert_eq!(adc.convert(1e9), 1024.0 * 9.80665);
    }
}
