//! Ride-control vents (MODEL.md §5.5 extended): the feedback law, the louvre's lag and its
//! saturation.
//!
//! A louvre of area A_R(t) = clamp(A_R0 + ΔA_c(t), 0, A_max) lets air out of the cushion at x_R
//! (or out of the bag). Its outflow is the orifice law of the seals, linearised about the mean
//! area Ā_R: ṁ_R = ρ_a K2,R [ΔA_R + ½ Ā_R μ(x_R)], K2,R = c_n,R √(2 p/ρ_a) with p the excess
//! pressure of the vented volume (p0, or p_b0 for the bag). The command is a feedback
//!
//! ```text
//!     ΔÂ_c(s) = g · L(s) · ŷ(s),   L(s) = 1 / (1 + s/ω_a),   ω_a = 2π f_a (louvre bandwidth)
//! ```
//!
//! with ŷ one linear output of the state: the cushion pressure at the tap,
//! p0 Σ_k r_k(x_t) μ̂_k [Pa]; or the vertical velocity s·(η̂3 − (x_t + x_c) η̂5) [m/s] (an
//! integrated accelerometer); or the acceleration s²·(η̂3 − (x_t + x_c) η̂5) [m/s²]. A positive
//! gain opens the vent as the signal rises. Without a bandwidth L = 1.
//!
//! **Saturation.** The louvre cannot close below zero or open beyond A_max. With the commanded
//! area Gaussian, of mean A_R0 and rms σ_c (σ_c² = ∫|g L H_y|² S df), the random-input
//! describing function of the clamp (Booton's gain, as for the seal gaps, MODEL.md §5.4) is
//!
//! ```text
//!     N_s = Φ((A_max − A_R0)/σ_c) − Φ(−A_R0/σ_c)                 (the chance of being unsaturated)
//!     Ā_R = A_R0 N_s + σ_c [φ(−A_R0/σ_c) − φ((A_max − A_R0)/σ_c)] + A_max [1 − Φ((A_max − A_R0)/σ_c)]
//! ```
//!
//! so the loop gain becomes g·N_s ≤ g, and the mean area Ā_R (which enters the mean flow and the
//! bias conductance) moves. σ_c joins the seals' σ in the describing-function iteration
//! (`super::iterate`). Without `max_area` the vent is MODEL.md's linear one (N_s = 1,
//! Ā_R = A_R0), whose area variation is not limited.
//!
//! **The bag vent.** An outlet of the bag volume (MODEL.md §10.5): the bias opening adds the
//! conductance G_v = (ρ_a/ρ_b) K2,R Ā_R/(2 p_b0) [m³/(s Pa)] beside G_bl, and the commanded
//! area the outflow (ρ_a/ρ_b) K2,R ΔA_R to the bag continuity. The bag's mean flow is taken as
//! held by its fan (p_b0 stays the craft file's), as MODEL.md does for G_bl.
//!
//! In the system (row form, every continuity row × s; see `super::system`) the cushion vent adds
//! s·r_j(x_R) ρ_a K2,R g L(s) × (the row of ŷ) to row j; the bag vent adds (ρ_a/ρ_b) K2,R g L(s)
//! × (the row of ŷ) to the bag row. Roots with a lag or a motion signal are found from the
//! system augmented by the vent area as an unknown (`super::modes`).

use num_complex::Complex64;

use super::leakage::{big_phi, phi};
use crate::craft::{Craft, RcsSignal, VentLocation};

type C = Complex64;

/// The vent as the equations see it (present only when `[rcs] enabled`).
#[derive(Debug, Clone, PartialEq)]
pub struct RcsConsts {
    /// Cushion or bag vent.
    pub location: VentLocation,
    /// Vent position x_R [m] (cushion vent).
    pub x: f64,
    /// Bias area A_R0 [m²].
    pub bias_area: f64,
    /// K2,R = c_n,R √(2p/ρ_a) [m/s], p the vented volume's excess pressure.
    pub k2: f64,
    /// ρ_a/ρ_b for the bag vent (the bag continuity is in bag-density volume), else 1.
    pub density_ratio: f64,
    /// Mean excess pressure of the vented volume [Pa] (p0 or p_b0).
    pub p_vent: f64,
    /// Feedback gain g [m² per unit of the signal].
    pub gain: f64,
    /// The signal fed back.
    pub signal: RcsSignal,
    /// Where the signal is measured [m].
    pub tap_x: f64,
    /// Louvre bandwidth ω_a [rad/s]; `None`: ideal.
    pub omega_a: Option<f64>,
    /// Largest area A_max [m²]; `None`: no saturation.
    pub max_area: Option<f64>,
}

/// The vent's describing-function state: what the saturation leaves of the gain and the mean
/// area, for the commanded-area rms σ_c.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VentState {
    /// rms of the commanded area variation σ_c [m²] (0 when not iterated).
    pub sigma_cmd: f64,
    /// Saturation gain N_s (1: unsaturated).
    pub n_sat: f64,
    /// Mean vent area Ā_R [m²].
    pub mean_area: f64,
}

impl VentState {
    /// No vent.
    pub const NONE: VentState = VentState {
        sigma_cmd: 0.0,
        n_sat: 1.0,
        mean_area: 0.0,
    };
}

impl RcsConsts {
    /// The vent of `craft`, or `None` when `[rcs]` is disabled.
    pub fn of_craft(craft: &Craft, rho_a: f64, gamma: f64, p_atm: f64) -> Option<RcsConsts> {
        let r = &craft.rcs;
        if !r.enabled {
            return None;
        }
        let (p_vent, density_ratio) = match (r.location, &craft.bag) {
            (VentLocation::Bag, Some(bag)) => {
                let p_b = bag.mean_pressure;
                // ρ_b/ρ_a by the adiabatic law, as the cushion's ρ0 (MODEL.md §3)
                (p_b, ((p_atm + p_b) / p_atm).powf(-1.0 / gamma))
            }
            _ => (craft.cushion.p0, 1.0),
        };
        Some(RcsConsts {
            location: r.location,
            x: r.x,
            bias_area: r.bias_area,
            k2: r.discharge_coefficient * (2.0 * p_vent.max(0.0) / rho_a).sqrt(),
            density_ratio,
            p_vent,
            gain: r.gain,
            signal: r.signal,
            tap_x: r.tap_x.unwrap_or(r.x),
            omega_a: r.bandwidth_hz.map(|f| 2.0 * std::f64::consts::PI * f),
            max_area: r.max_area,
        })
    }

    /// The louvre lag L(s) = 1/(1 + s/ω_a) (1 for an ideal louvre).
    pub fn lag(&self, s: C) -> C {
        match self.omega_a {
            Some(w) => C::new(1.0, 0.0) / (C::new(1.0, 0.0) + s / w),
            None => C::new(1.0, 0.0),
        }
    }

    /// Whether the louvre saturates (a `max_area` is given).
    pub fn saturates(&self) -> bool {
        self.max_area.is_some()
    }

    /// The describing-function state for the commanded-area rms `sigma_cmd` [m²].
    pub fn state(&self, sigma_cmd: f64) -> VentState {
        let a0 = self.bias_area;
        let Some(amax) = self.max_area else {
            return VentState {
                sigma_cmd,
                n_sat: 1.0,
                mean_area: a0,
            };
        };
        if sigma_cmd < 1e-15 * amax {
            // σ → 0: the clamp's slope at the bias (½ on a bound, as the seals' H(0) = ½)
            let n = if a0 > 0.0 && a0 < amax {
                1.0
            } else if a0 == 0.0 || a0 == amax {
                0.5
            } else {
                0.0
            };
            return VentState {
                sigma_cmd,
                n_sat: n,
                mean_area: a0.clamp(0.0, amax),
            };
        }
        let (lo, hi) = (-a0 / sigma_cmd, (amax - a0) / sigma_cmd);
        let n_sat = big_phi(hi) - big_phi(lo);
        let mean_area = a0 * n_sat + sigma_cmd * (phi(lo) - phi(hi)) + amax * (1.0 - big_phi(hi));
        VentState {
            sigma_cmd,
            n_sat,
            mean_area,
        }
    }

    /// The bias conductance of a bag vent G_v = (ρ_a/ρ_b) K2,R Ā_R/(2 p_b0) [m³/(s Pa)] (0 for a
    /// cushion vent, whose bias term sits in G_jk).
    pub fn bag_conductance(&self, vent: &VentState) -> f64 {
        match self.location {
            VentLocation::Bag if self.p_vent > 0.0 => {
                self.density_ratio * self.k2 * vent.mean_area / (2.0 * self.p_vent)
            }
            _ => 0.0,
        }
    }
}

impl super::Model {
    /// The vent's feedback signal ŷ per unit of the input on the grid of `rao` (Pa, m/s or
    /// m/s² per metre of wave); zeros without a vent.
    pub fn vent_signal(&self, rao: &super::Rao) -> Vec<C> {
        use super::Output;
        let Some(r) = &self.consts.rcs else {
            return vec![C::new(0.0, 0.0); rao.f_hz.len()];
        };
        match r.signal {
            RcsSignal::Pressure => self.transfer(rao, &Output::Pressure { x: r.tap_x }),
            RcsSignal::Acceleration => self.transfer(rao, &Output::Acceleration { x: r.tap_x }),
            RcsSignal::Velocity => self
                .transfer(rao, &Output::Acceleration { x: r.tap_x })
                .into_iter()
                .zip(&rao.waves)
                .map(|(a, w)| a / C::new(0.0, w.we))
                .collect(),
        }
    }

    /// The commanded vent area g L(iω) ŷ per unit of the input on the grid of `rao` [m²/m]: what
    /// the louvre is asked to open, before its saturation.
    pub fn vent_command(&self, rao: &super::Rao) -> Vec<C> {
        let Some(r) = &self.consts.rcs else {
            return vec![C::new(0.0, 0.0); rao.f_hz.len()];
        };
        self.vent_signal(rao)
            .into_iter()
            .zip(&rao.waves)
            .map(|(y, w)| y * r.lag(C::new(0.0, w.we)) * r.gain)
            .collect()
    }

    /// σ_c² = ∫|g L H_y|² S^{(f)} df on the grid of `rao` (trapezoid) [m⁴].
    pub fn vent_command_variance(&self, rao: &super::Rao) -> f64 {
        let y: Vec<f64> = self
            .vent_command(rao)
            .iter()
            .zip(&rao.f_hz)
            .map(|(h, &f)| h.norm_sqr() * self.sea_spectrum(rao.input, f))
            .collect();
        super::quadrature::trapezoid(&rao.f_hz, &y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vent(a0: f64, amax: Option<f64>) -> RcsConsts {
        RcsConsts {
            location: VentLocation::Cushion,
            x: 0.0,
            bias_area: a0,
            k2: 50.0,
            density_ratio: 1.0,
            p_vent: 3000.0,
            gain: 1e-5,
            signal: RcsSignal::Pressure,
            tap_x: 0.0,
            omega_a: None,
            max_area: amax,
        }
    }

    /// The clamp's mean and Booton gain against a direct quadrature of the Gaussian.
    #[test]
    fn saturation_describing_function_against_quadrature() {
        for (a0, amax, s) in [
            (0.2, 0.5, 0.1),
            (0.0, 0.4, 0.3),
            (0.45, 0.5, 0.2),
            (0.1, 1.0, 2.0),
        ] {
            let v = vent(a0, Some(amax));
            let st = v.state(s);
            let (mut mean, mut slope, mut cov) = (0.0, 0.0, 0.0);
            let n = 200_000;
            let h = 16.0 / n as f64;
            for i in 0..n {
                let u = -8.0 + (i as f64 + 0.5) * h;
                let w = phi(u) * h;
                let a = a0 + s * u;
                mean += a.clamp(0.0, amax) * w;
                slope += if a > 0.0 && a < amax { w } else { 0.0 };
                cov += (a.clamp(0.0, amax)) * (s * u) * w;
            }
            assert!(
                (st.mean_area - mean).abs() < 1e-7,
                "{a0} {amax} {s}: mean {} vs {mean}",
                st.mean_area
            );
            assert!(
                (st.n_sat - slope).abs() < 1e-5,
                "gain {} vs {slope}",
                st.n_sat
            );
            // Booton: the gain equals E[x f(x)]/σ² for Gaussian x (Price's theorem)
            assert!(
                (st.n_sat - cov / (s * s)).abs() < 1e-5,
                "gain {} vs cov {}",
                st.n_sat,
                cov / (s * s)
            );
        }
    }

    #[test]
    fn no_limit_no_saturation_and_small_sigma_limits() {
        let st = vent(0.2, None).state(10.0);
        assert_eq!((st.n_sat, st.mean_area), (1.0, 0.2));
        assert_eq!(vent(0.2, Some(0.5)).state(0.0).n_sat, 1.0);
        assert_eq!(vent(0.0, Some(0.5)).state(0.0).n_sat, 0.5);
        // tiny σ converges to the limits
        assert!((vent(0.2, Some(0.5)).state(1e-6).n_sat - 1.0).abs() < 1e-12);
        assert!((vent(0.0, Some(0.5)).state(1e-6).n_sat - 0.5).abs() < 1e-9);
    }

    #[test]
    fn lag_is_first_order() {
        let mut v = vent(0.0, None);
        assert_eq!(v.lag(C::new(0.0, 30.0)), C::new(1.0, 0.0));
        v.omega_a = Some(10.0);
        let l = v.lag(C::new(0.0, 10.0));
        assert!((l.norm() - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((l.arg().to_degrees() + 45.0).abs() < 1e-9);
    }
}
