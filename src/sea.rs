//! Sea spectra and the head-sea encounter-frequency map (MODEL.md §2.4, §11.2, §12).
//!
//! Spectra are one-sided in the wave (earth-frame) circular frequency ω0 [rad/s], in m²·s/rad,
//! with m0 = ∫S dω0 = H_s²/16. In head seas the encounter frequency is
//! ω_e = ω0 + ω0² U/g, monotonic in ω0, with inverse
//! ω0(ω_e) = g/(2U)·(√(1 + 4Uω_e/g) − 1) and Jacobian dω_e/dω0 = 1 + 2ω0U/g.
//! The encounter spectrum per Hz of encounter frequency is
//! S^{(f)}(f_e) = 2π S(ω0)/(1 + 2ω0U/g) [m²/Hz], which preserves the variance.

use std::f64::consts::PI;

use crate::craft::{SeaState, SpectrumKind};

/// Knots to m/s.
pub const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;

/// A wave spectrum: Pierson–Moskowitz (γ = 1 and no peak factor) or JONSWAP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spectrum {
    /// The spectrum family (Pierson–Moskowitz or JONSWAP).
    pub kind: SpectrumKind,
    /// H_s [m].
    pub hs: f64,
    /// T_p [s].
    pub tp: f64,
    /// JONSWAP peak enhancement γ (unused for PM).
    pub gamma: f64,
    /// m0 of the unnormalised JONSWAP shape relative to PM (1 for PM).
    norm: f64,
}

impl Spectrum {
    /// Pierson–Moskowitz / ITTC / Bretschneider two-parameter spectrum.
    pub fn pm(hs: f64, tp: f64) -> Spectrum {
        Spectrum {
            kind: SpectrumKind::Pm,
            hs,
            tp,
            gamma: 1.0,
            norm: 1.0,
        }
    }

    /// JONSWAP with peak enhancement γ, renormalised so that m0 = H_s²/16 exactly.
    pub fn jonswap(hs: f64, tp: f64, gamma: f64) -> Spectrum {
        Spectrum {
            kind: SpectrumKind::Jonswap,
            hs,
            tp,
            gamma,
            norm: jonswap_norm(gamma),
        }
    }

    /// The spectrum of a craft file's `[sea]` table.
    pub fn from_sea(sea: &SeaState) -> Spectrum {
        match sea.spectrum {
            SpectrumKind::Pm => Spectrum::pm(sea.hs, sea.tp),
            SpectrumKind::Jonswap => Spectrum::jonswap(sea.hs, sea.tp, sea.jonswap_gamma),
        }
    }

    /// S(ω0) [m²·s/rad].
    ///
    /// PM: (5/16) H_s² ω_p⁴ ω^−5 exp(−(5/4)(ω_p/ω)⁴). JONSWAP: the PM shape times
    /// γ^exp(−(ω−ω_p)²/(2σ²ω_p²)) (σ = 0.07 below ω_p, 0.09 above), scaled so that its m0 is
    /// H_s²/16 exactly (the usual 1 − 0.287 ln γ factor is good to 0.3 % only).
    pub fn s_omega(&self, w: f64) -> f64 {
        match self.kind {
            SpectrumKind::Pm => pm(self.hs, self.tp, w),
            SpectrumKind::Jonswap => {
                pm(self.hs, self.tp, w) * peak_enhancement(self.gamma, 2.0 * PI / self.tp, w)
                    / self.norm
            }
        }
    }
}

fn pm(hs: f64, tp: f64, w: f64) -> f64 {
    if w <= 0.0 || hs == 0.0 {
        return 0.0;
    }
    let wp = 2.0 * PI / tp;
    let r = wp / w;
    5.0 / 16.0 * hs * hs * wp.powi(4) * w.powi(-5) * (-1.25 * r.powi(4)).exp()
}

fn peak_enhancement(gamma: f64, wp: f64, w: f64) -> f64 {
    let sigma = if w <= wp { 0.07 } else { 0.09 };
    gamma.powf((-(w - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp())
}

/// ∫ PM·γ^… dω / ∫ PM dω, independent of H_s and T_p (the shape scales with ω_p), by
/// quadrature in u = ω/ω_p.
fn jonswap_norm(gamma: f64) -> f64 {
    // PM with ω_p = 1 and m0 = 1 is pm(4, 2π, u). The enhancement differs from 1 only near the
    // peak (< 1e-300 outside 0.3 < u < 3), so m0 = 1 + ∫ PM (γ^r − 1) du over that band, by
    // Simpson's rule: no tail truncation error.
    let n = 4000;
    let (a, b) = (0.3, 3.0);
    let h = (b - a) / n as f64;
    let f = |u: f64| pm(4.0, 2.0 * PI, u) * (peak_enhancement(gamma, 1.0, u) - 1.0);
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    1.0 + s * h / 3.0
}

/// Head-sea encounter map at speed `u_mps` [m/s] and gravity `g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounter {
    /// Speed U [m/s].
    pub u_mps: f64,
    /// Gravity [m/s²].
    pub g: f64,
}

impl Encounter {
    /// ω_e(ω0) = ω0 + ω0² U/g.
    pub fn omega_e(&self, w0: f64) -> f64 {
        w0 + w0 * w0 * self.u_mps / self.g
    }

    /// ω0(ω_e), the inverse (exact at U = 0: ω0 = ω_e).
    pub fn omega_0(&self, we: f64) -> f64 {
        if self.u_mps == 0.0 {
            return we;
        }
        let a = 4.0 * self.u_mps * we / self.g;
        // g/(2U)(√(1+a) − 1) = g/(2U) · a/(√(1+a) + 1), stable for small a.
        self.g / (2.0 * self.u_mps) * a / ((1.0 + a).sqrt() + 1.0)
    }

    /// dω_e/dω0 = 1 + 2ω0U/g.
    pub fn jacobian(&self, w0: f64) -> f64 {
        1.0 + 2.0 * w0 * self.u_mps / self.g
    }

    /// Deep-water wave number k = ω0²/g of the wave met at encounter frequency `f_e` [1/m].
    pub fn wave_number(&self, fe_hz: f64) -> f64 {
        let w0 = self.omega_0(2.0 * PI * fe_hz);
        w0 * w0 / self.g
    }

    /// The encounter spectrum per Hz, S^{(f)}(f_e) = 2π S(ω0)/(1 + 2ω0U/g) [m²/Hz].
    pub fn s_fe(&self, spectrum: &Spectrum, fe_hz: f64) -> f64 {
        let w0 = self.omega_0(2.0 * PI * fe_hz);
        2.0 * PI * spectrum.s_omega(w0) / self.jacobian(w0)
    }

    /// The encounter frequencies [Hz] where the encounter spectrum of `spectrum` reaches at
    /// least `share` of its peak (scanned 0.01–30 Hz in 0.005 Hz steps); none for a calm sea.
    /// Where a response peak, or a pole an output-only identification finds, may be the sea's
    /// rather than the craft's.
    pub fn band_hz(&self, spectrum: &Spectrum, share: f64) -> Option<(f64, f64)> {
        let f: Vec<f64> = (2..=6000).map(|k| k as f64 * 0.005).collect();
        let v: Vec<f64> = f.iter().map(|&x| self.s_fe(spectrum, x)).collect();
        let top = v.iter().copied().fold(0.0, f64::max);
        if top <= 0.0 || !top.is_finite() {
            return None;
        }
        let lo = v.iter().position(|&x| x >= share * top)?;
        let hi = v.iter().rposition(|&x| x >= share * top)?;
        Some((f[lo], f[hi]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_encounter_band_holds_the_encounter_peak_and_moves_up_with_speed() {
        let sp = Spectrum::pm(0.35, 2.7);
        let still = Encounter {
            u_mps: 0.0,
            g: 9.81,
        };
        let (lo, hi) = still.band_hz(&sp, 0.1).unwrap();
        // PM: S(ω)/S(ω_p) = x⁻⁵ exp(1.25 (1 − x⁻⁴)) ≥ 0.1 for x = ω/ω_p in [0.695, 2.0]
        let fp = 1.0 / 2.7;
        assert!(
            (lo / fp - 0.695).abs() < 0.02 && (hi / fp - 2.0).abs() < 0.03,
            "{lo} {hi}"
        );
        let fast = Encounter {
            u_mps: 23.15,
            g: 9.81,
        };
        let (lo2, hi2) = fast.band_hz(&sp, 0.1).unwrap();
        assert!(lo2 > 2.0 * lo && hi2 > 3.0 * hi, "{lo2} {hi2}");
        assert!(fast.band_hz(&Spectrum::pm(0.0, 2.7), 0.1).is_none());
    }

    fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for i in 1..n {
            s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    #[test]
    fn spectra_integrate_to_hs2_over_16() {
        for (hs, tp) in [(0.35, 2.7), (0.2, 2.0), (1.5, 6.0)] {
            let m0 = hs * hs / 16.0;
            let wp = 2.0 * PI / tp;
            for s in [
                Spectrum::pm(hs, tp),
                Spectrum::jonswap(hs, tp, 3.3),
                Spectrum::jonswap(hs, tp, 1.0),
                Spectrum::jonswap(hs, tp, 7.0),
            ] {
                // The tail ∝ ω^-5 beyond 60 ω_p holds m0·(1.25/4)·60^-4 ≈ 2.4e-8 of it.
                let got = integrate(|w| s.s_omega(w), 0.05 * wp, 60.0 * wp, 400_000);
                assert!((got / m0 - 1.0).abs() < 1e-6, "{s:?}: {got} vs {m0}");
            }
        }
    }

    #[test]
    fn encounter_map_and_model_md_numbers() {
        let e = Encounter {
            u_mps: 45.0 * MPS_PER_KNOT,
            g: 9.81,
        };
        for (fe, w0, lambda, jac) in [
            (2.0, 2.11, 13.9, 10.9),
            (5.0, 3.44, 5.2, 17.3),
            (6.0, 3.79, 4.3, 18.9),
            (10.0, 4.95, 2.5, 24.4),
        ] {
            let w = e.omega_0(2.0 * PI * fe);
            assert!((w - w0).abs() < 0.006, "{fe}: {w}");
            assert!((2.0 * PI * 9.81 / (w * w) - lambda).abs() < 0.06, "{fe}");
            assert!((e.jacobian(w) - jac).abs() < 0.06, "{fe}");
            assert!((e.omega_e(w) - 2.0 * PI * fe).abs() < 1e-9);
        }
    }

    #[test]
    fn encounter_spectrum_preserves_variance() {
        let s = Spectrum::pm(0.35, 2.7);
        for u in [0.0, 10.0, 23.15] {
            let e = Encounter { u_mps: u, g: 9.81 };
            let v = integrate(|f| e.s_fe(&s, f), 1e-4, 400.0, 800_000);
            assert!(
                (v / (0.35f64.powi(2) / 16.0) - 1.0).abs() < 1e-4,
                "U {u}: {v}"
            );
        }
    }
}
