//! Constants derived from a craft and an operating condition (MODEL.md §1, §3, §4, §5).

use std::f64::consts::PI;

use crate::craft::{Craft, MeanGap};
use crate::sea::{Encounter, Spectrum, MPS_PER_KNOT};

/// Index of the stern (aft, AP) seal in per-seal arrays.
pub const AP: usize = 0;
/// Index of the bow (FP) seal in per-seal arrays.
pub const FP: usize = 1;

/// The operating condition a model is evaluated for: speed and sea.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// Forward speed U [m/s].
    pub u_mps: f64,
    /// The sea spectrum (H_s = 0 for calm water).
    pub sea: Spectrum,
}

impl Condition {
    /// The craft file's own speed and sea.
    pub fn of_craft(craft: &Craft) -> Condition {
        Condition {
            u_mps: craft.operation.speed_kn * MPS_PER_KNOT,
            sea: Spectrum::from_sea(&craft.sea),
        }
    }
}

/// Number of headings of the spreading quadrature over [0°, 90°) (MODEL.md §11.7).
///
/// The model is symmetric port–starboard (no roll, sensors on the centre line), so β and −β
/// give the same transfer functions and each heading carries both sides' share. 24 midpoints
/// of [0, β_max] (see [`Heading::quadrature_n`]); against 96 the auto-spectra of every sensor
/// over 1–12 Hz at 45 kn and s = 1 differ by at most 3 % (the panel craft; the bag 0.02 %),
/// and a narrow spreading reaches the long-crested limit (`tests/library/short_crested.rs`).
pub const HEADINGS: usize = 24;

/// One heading of a short-crested sea: the direction β the waves come from relative to the
/// bow (0 = head sea) [rad], its share of the wave energy (both sides, the shares summing to 1),
/// and the encounter map at U cos β.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    /// Relative heading β [rad], in [0, π/2).
    pub beta: f64,
    /// Share of the sea's energy from ±β.
    pub weight: f64,
    /// Encounter map ω_e = ω0 + ω0² U cos β / g.
    pub encounter: Encounter,
}

impl Heading {
    /// The [`HEADINGS`]-point quadrature of D(β) ∝ cos^{2s} β on (−π/2, π/2), folded onto
    /// [0, π/2). Empty when `s` is 0 (long-crested: the head sea alone).
    pub fn quadrature(s: f64, head: Encounter) -> Vec<Heading> {
        Heading::quadrature_n(s, head, HEADINGS)
    }

    /// [`Heading::quadrature`] with `n` midpoints of [0, β_max], β_max = min(π/2, the angle
    /// where cos^{2s} falls to 1e-8), weights D(β_i) normalised to sum to 1 (the sea's m0 is
    /// kept exactly). The range shrinks with a narrow spreading, so its few degrees are
    /// resolved and a large s tends to the head sea. The midpoint rule suits D: even at β = 0
    /// and, for s ≥ 1, flat where it ends.
    pub fn quadrature_n(s: f64, head: Encounter, n: usize) -> Vec<Heading> {
        if s <= 0.0 || n == 0 {
            return Vec::new();
        }
        let beta_max = (1e-8f64).powf(0.5 / s).acos().min(0.5 * PI);
        let db = beta_max / n as f64;
        let raw: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let beta = (i as f64 + 0.5) * db;
                (beta, beta.cos().powf(2.0 * s))
            })
            .collect();
        let total: f64 = raw.iter().map(|r| r.1).sum();
        raw.into_iter()
            .map(|(beta, d)| Heading {
                beta,
                weight: d / total,
                encounter: Encounter {
                    u_mps: head.u_mps * beta.cos(),
                    g: head.g,
                },
            })
            .collect()
    }
}

/// The bag constants of MODEL.md §10 (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct BagConsts {
    /// C_b = V_b0/(γ(p_a + p_b0)) [m³/Pa].
    pub c_b: f64,
    /// ∂V_b/∂p_b, ∂V_b/∂p_c, ∂V_c/∂p_c, ∂V_c/∂p_b [m³/Pa].
    pub dvb_dpb: f64,
    /// ∂V_b/∂p_c [m³/Pa].
    pub dvb_dpc: f64,
    /// ∂V_c/∂p_c [m³/Pa].
    pub dvc_dpc: f64,
    /// ∂V_c/∂p_b [m³/Pa].
    pub dvc_dpb: f64,
    /// ∂h/∂p_c [m/Pa].
    pub dh_dpc: f64,
    /// ∂h/∂p_b [m/Pa].
    pub dh_dpb: f64,
    /// G_bf + G_bl + G_cb [m³/(s Pa)].
    pub g_tot: f64,
    /// G_cb [m³/(s Pa)].
    pub g_cb: f64,
    /// Mean excess bag pressure p_b0 [Pa].
    pub p_b0: f64,
    /// A_bd [m²] and its CG-frame position x_g [m].
    pub deck_area: f64,
    /// x_g of the bag deck area [m].
    pub deck_xg: f64,
    /// A_ch [m²].
    pub face_area: f64,
}

impl BagConsts {
    /// β∞ = −∂V_b/∂p_c / (C_b + ∂V_b/∂p_b): bag/aft pressure ratio at high frequency.
    pub fn beta_inf(&self) -> f64 {
        -self.dvb_dpc / (self.c_b + self.dvb_dpb)
    }

    /// K_s = A_ch / (∂V_c/∂p_c) [Pa/m].
    pub fn k_s(&self) -> f64 {
        self.face_area / self.dvc_dpc
    }

    /// K_b = −A_ch / (∂V_c/∂p_b) [Pa/m].
    pub fn k_b(&self) -> f64 {
        -self.face_area / self.dvc_dpb
    }
}

/// Everything the equations need that does not depend on frequency or on the describing
/// functions.
#[derive(Debug, Clone, PartialEq)]
pub struct Consts {
    /// Cushion length L, beam b, height h0 [m].
    pub l: f64,
    /// Beam b [m].
    pub b: f64,
    /// x_c [m].
    pub x_c: f64,
    /// p0 [Pa].
    pub p0: f64,
    /// Air density at p_a, ρ_a [kg/m³].
    pub rho_a: f64,
    /// Cushion air density ρ0 [kg/m³].
    pub rho0: f64,
    /// Speed of sound c [m/s].
    pub c: f64,
    /// Cushion plan area A_c [m²].
    pub a_c: f64,
    /// Mean volume V0 [m³].
    pub v0: f64,
    /// K1 = p0 V0/c² [kg].
    pub k1: f64,
    /// K2,e = c_n,e √(2p0/ρ_a) per seal [m/s] (AP, FP).
    pub k2: [f64; 2],
    /// Seal positions x_e (AP = −L/2, FP = +L/2) [m].
    pub x_seal: [f64; 2],
    /// A_const,e as given (AP, FP) [m²].
    pub a_const: [f64; 2],
    /// Mean gaps as given; FP is `None` when solved by the balance.
    pub z_m_given: [Option<f64>; 2],
    /// Number of acoustic modes N.
    pub n_modes: usize,
    /// ω_j = jπc/L, j = 0…N [rad/s].
    pub omega_j: Vec<f64>,
    /// Fans: (x [m], Q0 [m³/s], ∂Q/∂p [m³/(s Pa)], the lag's corner 2π f_F [rad/s] when the fan
    /// has a bandwidth).
    pub fans: Vec<(f64, f64, f64, Option<f64>)>,
    /// The ride-control vent, when `[rcs]` is enabled (MODEL.md §5.5, [`super::rcs`]).
    pub rcs: Option<super::rcs::RcsConsts>,
    /// Extra modal damping ξ^x.
    pub xi_extra: f64,
    /// Bag constants, for a bag craft.
    pub bag: Option<BagConsts>,
    /// Head-sea encounter map.
    pub encounter: Encounter,
    /// Sea spectrum.
    pub sea: Spectrum,
    /// The headings of a short-crested sea (MODEL.md §11.7); empty for a long-crested one.
    pub headings: Vec<Heading>,
    /// Half the sidehulls' centre-line spacing y_h = (b + B_s)/2 [m] (§11.7).
    pub y_hull: f64,
    /// Whether the modal rows keep only their diagonal (MODEL.md §6.6).
    pub diagonal: bool,
    /// Mean-flow closure.
    pub closure: crate::craft::Closure,
}

impl Consts {
    /// The constants of `craft` at `cond`.
    pub fn new(craft: &Craft, cond: &Condition) -> Consts {
        let env = &craft.environment;
        let cu = &craft.cushion;
        let (pa, p0, gamma) = (env.p_atm, cu.p0, env.gamma_air);
        let rho0 = match env.c_air {
            Some(c) => gamma * (pa + p0) / (c * c),
            None => env.rho_air_atm * ((pa + p0) / pa).powf(1.0 / gamma),
        };
        let c = (gamma * (pa + p0) / rho0).sqrt();
        let (l, b) = (cu.length, cu.beam);
        let v0 = l * b * cu.height;
        let k2f = (2.0 * p0 / env.rho_air_atm).sqrt();
        let gap = |g: &MeanGap| match g {
            MeanGap::Value(v) => Some(*v),
            MeanGap::Keyword(_) => None,
        };
        let bag = craft.bag.as_ref().map(|bg| BagConsts {
            c_b: bg.volume / (gamma * (pa + bg.mean_pressure)),
            dvb_dpb: bg.dvb_dpb,
            dvb_dpc: bg.dvb_dpc,
            dvc_dpc: bg.dvc_dpc,
            dvc_dpb: bg.dvc_dpb,
            dh_dpc: bg.dh_dpc,
            dh_dpb: bg.dh_dpb,
            g_tot: bg.g_bag_fan + bg.g_bag_leak + bg.g_cushion_bag,
            g_cb: bg.g_cushion_bag,
            p_b0: bg.mean_pressure,
            deck_area: bg.deck_area,
            deck_xg: bg.x + cu.x_centre_from_cg,
            face_area: bg.face_area,
        });
        Consts {
            l,
            b,
            x_c: cu.x_centre_from_cg,
            p0,
            rho_a: env.rho_air_atm,
            rho0,
            c,
            a_c: l * b,
            v0,
            k1: p0 * v0 / (c * c),
            k2: [
                craft.seals.stern.discharge_coefficient * k2f,
                craft.seals.bow.discharge_coefficient * k2f,
            ],
            x_seal: [-l / 2.0, l / 2.0],
            a_const: [
                craft.seals.stern.constant_area,
                craft.seals.bow.constant_area,
            ],
            z_m_given: [
                gap(&craft.seals.stern.mean_gap),
                gap(&craft.seals.bow.mean_gap),
            ],
            n_modes: cu.n_modes,
            omega_j: (0..=cu.n_modes).map(|j| j as f64 * PI * c / l).collect(),
            fans: craft
                .fans
                .iter()
                .map(|f| (f.x, f.q0, f.dq_dp, f.bandwidth_hz.map(|h| 2.0 * PI * h)))
                .collect(),
            rcs: super::rcs::RcsConsts::of_craft(craft, env.rho_air_atm, gamma, pa),
            xi_extra: cu.extra_modal_damping,
            bag,
            encounter: Encounter {
                u_mps: cond.u_mps,
                g: env.g,
            },
            sea: cond.sea,
            headings: Heading::quadrature(
                craft.sea.spreading_s,
                Encounter {
                    u_mps: cond.u_mps,
                    g: env.g,
                },
            ),
            y_hull: 0.5 * (b + craft.sidehulls.beam),
            diagonal: cu.modal_coupling == crate::craft::ModalCoupling::Diagonal,
            closure: craft.mean_flow.closure,
        }
    }

    /// Mode shape r_j(x) = cos(jπ(x + L/2)/L).
    pub fn r(&self, j: usize, x: f64) -> f64 {
        (j as f64 * PI * (x + self.l / 2.0) / self.l).cos()
    }

    /// K1,j: K1 for j = 0, K1/2 for j ≥ 1 [kg].
    pub fn k1j(&self, j: usize) -> f64 {
        if j == 0 {
            self.k1
        } else {
            0.5 * self.k1
        }
    }

    /// I_j = ∫ r_j x dx: −2L²/(jπ)² for odd j, 0 for even j [m²].
    pub fn i_j(&self, j: usize) -> f64 {
        if j % 2 == 1 {
            -2.0 * self.l * self.l / (j as f64 * PI).powi(2)
        } else {
            0.0
        }
    }

    /// J_j(k) = ∫ r_j e^{ikx} dx (MODEL.md §5.2) [m], with the removable singularity at k = k_j.
    pub fn j_j(&self, j: usize, k: f64) -> num_complex::Complex64 {
        use num_complex::Complex64 as C;
        let l = self.l;
        if j == 0 {
            if k.abs() * l < 1e-8 {
                return C::new(l, 0.0);
            }
            return C::new(2.0 * (k * l / 2.0).sin() / k, 0.0);
        }
        let kj = j as f64 * PI / l;
        if (k - kj).abs() < 1e-6 * kj {
            // (L/2)(−i)^j
            let v = 0.5 * l;
            return match j % 4 {
                0 => C::new(v, 0.0),
                1 => C::new(0.0, -v),
                2 => C::new(-v, 0.0),
                _ => C::new(0.0, v),
            };
        }
        let d = k * k - kj * kj;
        if j % 2 == 1 {
            C::new(0.0, 2.0 * k * (k * l / 2.0).cos() / d)
        } else {
            C::new(2.0 * k * (k * l / 2.0).sin() / d, 0.0)
        }
    }

    /// ρ0 Σ Q0: the mean fan mass inflow [kg/s].
    pub fn fan_mass_flow(&self) -> f64 {
        self.rho0 * self.fans.iter().map(|f| f.1).sum::<f64>()
    }

    /// The vent's describing-function state at commanded-area rms `sigma_cmd` [m²]
    /// ([`super::rcs::VentState::NONE`] without a vent).
    pub fn vent_state(&self, sigma_cmd: f64) -> super::rcs::VentState {
        self.rcs
            .as_ref()
            .map_or(super::rcs::VentState::NONE, |r| r.state(sigma_cmd))
    }

    /// The cushion vent's mean outflow conductance ½ρ_a K2,R Ā_R and position, if there is a
    /// cushion vent [kg/s, m].
    pub fn cushion_vent(&self, vent: &super::rcs::VentState) -> Option<(f64, f64)> {
        self.rcs
            .as_ref()
            .filter(|r| r.location == crate::craft::VentLocation::Cushion)
            .map(|r| (0.5 * self.rho_a * r.k2 * vent.mean_area, r.x))
    }

    /// −ρ0 p0 Σ ∂Q/∂p: the fan part of K3 [kg/s] (its static value: a fan lag is 1 at s = 0).
    pub fn fan_k3(&self) -> f64 {
        -self.rho0 * self.p0 * self.fans.iter().map(|f| f.2).sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(
        f: impl Fn(f64) -> num_complex::Complex64,
        a: f64,
        b: f64,
        n: usize,
    ) -> num_complex::Complex64 {
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for i in 1..n {
            s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * (h / 3.0)
    }

    fn consts() -> Consts {
        let craft = crate::craft::Craft::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/trials/crafts/ses35_panel.toml"
        )))
        .unwrap();
        Consts::new(&craft, &Condition::of_craft(&craft))
    }

    #[test]
    fn derived_numbers_of_model_md_section_15() {
        let c = consts();
        assert!((c.rho0 - 1.26706).abs() < 1e-5, "{}", c.rho0);
        assert!((c.c - 342.60).abs() < 0.01, "{}", c.c);
        assert!((c.k1 - 16.002).abs() < 1e-3, "{}", c.k1);
        assert!((c.k2[FP] - 54.58).abs() < 0.01 && (c.k2[AP] - 89.47).abs() < 0.01);
        assert!((c.omega_j[1] / (2.0 * PI) - 6.12).abs() < 0.01);
    }

    #[test]
    fn wave_and_volume_integrals_against_quadrature() {
        use num_complex::Complex64 as C;
        let c = consts();
        let h = c.l / 2.0;
        for j in 0..6 {
            let ij = integrate(|x| C::new(c.r(j, x) * x, 0.0), -h, h, 4000);
            assert!((ij.re - c.i_j(j)).abs() < 1e-9 * c.l * c.l, "I_{j}");
            for k in [1e-9, 0.05, 0.3, j as f64 * PI / c.l, 1.7] {
                let num = integrate(|x| C::from_polar(c.r(j, x), k * x), -h, h, 20000);
                assert!(
                    (num - c.j_j(j, k)).norm() < 1e-8 * c.l,
                    "J_{j}({k}): {num} vs {}",
                    c.j_j(j, k)
                );
            }
        }
    }
}
