//! The mean state: mean-flow balance and describing functions for given σ (MODEL.md §9.1).
//!
//! In steady operation the fan air leaves through the seals, the vent and the bag:
//! ρ0 ΣQ0 = ρ_a Σ K2,e Ā_e + ρ_a K2,R Ā_R + ρ0 Q_cb0, with Q_cb0 = 2 G_cb (p0 − p_b0) and Ā_R the
//! mean area of a cushion vent (A_R0 unless it saturates; a bag vent's air comes from the bag).
//! The `bow_gap` closure solves z_m,FP (Ā is monotone in z_m: dĀ/dz_m = bΦ > 0),
//! `bow_constant_area` solves A_const,FP, `none` reports the imbalance.

use super::consts::{Consts, AP, FP};
use super::leakage::{gain, mean_area, mean_opening};
use super::rcs::VentState;
use super::system::Linearisation;
use super::ModelError;
use crate::craft::Closure;

/// The linearisation at rms gaps `sigma` (AP, FP), with the mean state from the closure; a
/// saturating vent at its small-signal state (commanded rms 0).
pub fn close(k: &Consts, closure: Closure, sigma: [f64; 2]) -> Result<Linearisation, ModelError> {
    close_with(k, closure, sigma, k.vent_state(0.0))
}

/// [`close`] with the vent's describing-function state `vent` (its mean area leaves the cushion).
pub fn close_with(
    k: &Consts,
    closure: Closure,
    sigma: [f64; 2],
    vent: VentState,
) -> Result<Linearisation, ModelError> {
    let q_cb0 = k
        .bag
        .as_ref()
        .map_or(0.0, |b| 2.0 * b.g_cb * (k.p0 - b.p_b0));
    let z_ap = k.z_m_given[AP].expect("stern gap is a number (checked)");
    let a_ap = mean_area(k.a_const[AP], k.b, z_ap, sigma[AP]);
    let inflow = k.fan_mass_flow();
    let vent_out = k.cushion_vent(&vent).map_or(0.0, |(g, _)| 2.0 * g);
    let other_out = k.rho_a * k.k2[AP] * a_ap + vent_out + k.rho0 * q_cb0;
    let need_fp = (inflow - other_out) / (k.rho_a * k.k2[FP]);
    let (z_fp, a_const_fp, imbalance) = match closure {
        Closure::BowGap => {
            if need_fp <= k.a_const[FP] {
                return Err(ModelError::MeanFlow {
                    closure: "bow_gap".into(),
                    detail: format!(
                        "the bow must pass a mean leakage area of {need_fp:.4} m², no more than its constant area {:.4} m²: no gap balances the fan flow",
                        k.a_const[FP]
                    ),
                });
            }
            (solve_gap(k, need_fp, sigma[FP]), k.a_const[FP], 0.0)
        }
        Closure::BowConstantArea => {
            let z = k.z_m_given[FP].expect("numeric bow gap (checked)");
            let a = need_fp - k.b * mean_opening(z, sigma[FP]);
            if a < 0.0 {
                return Err(ModelError::MeanFlow {
                    closure: "bow_constant_area".into(),
                    detail: format!("the balance needs a negative bow constant area ({a:.4} m²)"),
                });
            }
            (z, a, 0.0)
        }
        Closure::None | Closure::SteenMean => {
            let z = k.z_m_given[FP].expect("numeric bow gap (checked)");
            let a_fp = mean_area(k.a_const[FP], k.b, z, sigma[FP]);
            (
                z,
                k.a_const[FP],
                inflow - other_out - k.rho_a * k.k2[FP] * a_fp,
            )
        }
    };
    let a_const = [k.a_const[AP], a_const_fp];
    let z_m = [z_ap, z_fp];
    Ok(Linearisation {
        sigma,
        z_m,
        n_r: [gain(z_m[AP], sigma[AP]), gain(z_m[FP], sigma[FP])],
        a_bar: [a_ap, mean_area(a_const[FP], k.b, z_m[FP], sigma[FP])],
        a_const,
        iterations: 0,
        history: Vec::new(),
        imbalance_kg_s: imbalance,
        vent,
    })
}

/// The z_m with Ā_FP(z_m, σ) = `need` (bisection on the monotone Ā; 1e-12 m).
fn solve_gap(k: &Consts, need: f64, sigma: f64) -> f64 {
    let f = |z: f64| mean_area(k.a_const[FP], k.b, z, sigma) - need;
    let mut hi = (need - k.a_const[FP]) / k.b + 1e-6;
    let mut lo = -1.0 - 10.0 * sigma;
    while f(lo) > 0.0 {
        lo *= 2.0;
    }
    while f(hi) < 0.0 {
        hi = 2.0 * hi + 1.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// K3 = ½ρ_a Σ K2,e Ā_e + ½ρ_a K2,R Ā_R − ρ0 p0 Σ ∂Q/∂p [kg/s]: the seal, vent and fan part
/// of G_00 (MODEL.md §6.2; bag terms excluded).
pub fn k3(k: &Consts, lin: &Linearisation) -> f64 {
    0.5 * k.rho_a * (k.k2[AP] * lin.a_bar[AP] + k.k2[FP] * lin.a_bar[FP])
        + k.cushion_vent(&lin.vent).map_or(0.0, |(g, _)| g)
        + k.fan_k3()
}

/// Modal damping ratios ξ_j = G_jj/(K1 ω_j) (+ ξ^x), j = 1…N (MODEL.md §6.4).
pub fn modal_damping(k: &Consts, lin: &Linearisation) -> Vec<f64> {
    (1..=k.n_modes)
        .map(|j| {
            let mut g = 0.0;
            for e in [AP, FP] {
                let r = k.r(j, k.x_seal[e]);
                g += 0.5 * k.rho_a * k.k2[e] * lin.a_bar[e] * r * r;
            }
            if let Some((gv, xr)) = k.cushion_vent(&lin.vent) {
                let rr = k.r(j, xr);
                g += gv * rr * rr;
            }
            for &(xf, _, dq, lag) in &k.fans {
                let r = k.r(j, xf);
                // a lagged fan's conductance at ω_j: its real part, 1/(1 + (ω_j/ω_F)²)
                let share = lag.map_or(1.0, |w| 1.0 / (1.0 + (k.omega_j[j] / w).powi(2)));
                g -= k.rho0 * k.p0 * dq * r * r * share;
            }
            g / (k.k1 * k.omega_j[j]) + k.xi_extra
        })
        .collect()
}
