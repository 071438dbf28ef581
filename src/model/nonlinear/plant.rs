//! The time-domain equations of the craft: its constants ([`Plant`]) and the state derivative
//! ([`Plant::derivative`]). See the module documentation ([`super`]) for the state vector and
//! the equations in the order they are evaluated here.

use crate::craft::fan_curve::FanCurve;
use crate::craft::Craft;
use crate::model::consts::{Consts, AP, FP};
use crate::model::hydro::Coeffs;
use crate::model::modes::F_REF_HZ;
use crate::model::{Linearisation, Model, ModelError};

/// Index of η3, η5, η̇3, η̇5 in the state.
pub const HEAVE: usize = 0;
/// Index of η5 [rad].
pub const PITCH: usize = 1;
/// Index of η̇3 [m/s].
pub const HEAVE_RATE: usize = 2;
/// Index of η̇5 [rad/s].
pub const PITCH_RATE: usize = 3;
/// Index of μ_0; μ_j is `MU + j`.
pub const MU: usize = 4;

/// Layout of the external drive vector (see [`super::forcing`]): ζ at the stern and bow seals
/// [m], the water volume b∫ζ dx under the cushion [m³], the sidehull excitation F3 [N] and F5
/// [N m], the flutter area at each seal [m²], then b∫r_j ζ̇ dx for j = 0…N [m³/s], then ζ at
/// any extra wave positions [m].
pub mod drive {
    /// ζ at the stern seal.
    pub const ZETA_AP: usize = 0;
    /// ζ at the bow seal.
    pub const ZETA_FP: usize = 1;
    /// b∫ζ dx.
    pub const WATER_VOLUME: usize = 2;
    /// The sidehull wave excitation force F3 [N].
    pub const F3: usize = 3;
    /// The sidehull wave excitation moment F5 [N m].
    pub const F5: usize = 4;
    /// Flutter area at the stern seal; the bow's follows.
    pub const FLUTTER: usize = 5;
    /// b∫r_0 ζ̇ dx; mode j follows at `PUMP + j`.
    pub const PUMP: usize = 7;
}

/// One lift fan: r_k at its outlet, its curve, and when it has a bandwidth the corner 2π f_F of
/// its flow lag [rad/s] with the mass flow ρ0 Q(p0) it lags about [kg/s].
#[derive(Debug, Clone)]
struct FanTerm {
    r: Vec<f64>,
    curve: FanCurve,
    lag: Option<(f64, f64)>,
}

/// The bag's constants in the form the nonlinear bag row needs.
#[derive(Debug, Clone)]
struct BagTerm {
    /// V_b0 [m³], p_b0 [Pa].
    v_b0: f64,
    p_b0: f64,
    dvb_dpb: f64,
    dvb_dpc: f64,
    dvc_dpc: f64,
    dvc_dpb: f64,
    dh_dpc: f64,
    dh_dpb: f64,
    /// Bag fan: Q_bf = q_bf0 − G_bf (p_b − p_b0) [m³/s].
    q_bf0: f64,
    g_bf: f64,
    /// Bag leak orifice: Q_bl = c_bl sgn(p_b) √|p_b| [m³/(s √Pa)].
    c_bl: f64,
    /// Cushion→bag feed orifice: Q_cb = c_cb sgn(Δp) √|Δp| [m³/(s √Pa)].
    c_cb: f64,
    deck_area: f64,
    deck_xg: f64,
}

/// The craft's time-domain equations about its mean state.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The frequency-domain constants (same craft, same condition).
    pub consts: Consts,
    /// The number of acoustic modes (the craft's `cushion.n_modes`).
    pub n: usize,
    /// p_a [Pa], γ.
    p_atm: f64,
    gamma: f64,
    /// Mean relative gaps z_m,e [m] and constant areas A_const,e [m²] (AP, FP).
    pub z_m: [f64; 2],
    /// A_const,e [m²].
    pub a_const: [f64; 2],
    /// Orifice constant ρ_a c_n,e √(2/ρ_a) per seal: ṁ = κ A sgn p √|p| [kg/(s m² √Pa)].
    kappa: [f64; 2],
    fans: Vec<FanTerm>,
    bag: Option<BagTerm>,
    /// Hull mass matrix inverse, damping and restoring (frozen at [`F_REF_HZ`]).
    m_inv: [[f64; 2]; 2],
    /// Frozen sidehull coefficients.
    pub hydro: Coeffs,
    /// The rigid-body mass and pitch inertia [kg, kg m²].
    pub mass: [f64; 2],
    /// b p0 I_j, j = 0…N (the modes' pitch moment per μ_j) [N m].
    moment: Vec<f64>,
    /// (−1)^j.
    sign_fp: Vec<f64>,
    /// The sidehulls' low-frequency radiation damping ([`super::radiation`]).
    pub radiation: Option<super::radiation::LowFrequencyDamping>,
    /// The ride-control vent, when `[rcs]` is enabled.
    vent: Option<VentTerm>,
}

/// The ride-control vent as the nonlinear equations see it (`super::super::rcs` for the law):
/// area A_R = clamp(A_R0 + ΔA, 0, A_max), ΔA = g·y (or its first-order lag, a state), flow by
/// the orifice law at the vented volume's pressure.
#[derive(Debug, Clone)]
struct VentTerm {
    /// A bag vent (else a cushion vent).
    bag: bool,
    /// r_k at the vent and at the tap.
    r: Vec<f64>,
    tap_r: Vec<f64>,
    tap_x: f64,
    /// Orifice constant: ṁ = κ A sgn p √|p| for a cushion vent [kg/(s m² √Pa)]; for a bag vent the
    /// volume flow in bag-density volume, Q = κ A sgn p_b √|p_b| [m/(s √Pa)].
    kappa: f64,
    bias: f64,
    max: f64,
    gain: f64,
    signal: crate::craft::RcsSignal,
    omega_a: Option<f64>,
}

/// The pieces of one derivative evaluation that outputs and diagnostics read.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Flows {
    /// Relative gap z_e (AP, FP) [m].
    pub gap: [f64; 2],
    /// Leakage mass flow per seal [kg/s].
    pub leak: [f64; 2],
    /// Fan mass inflow, all fans [kg/s].
    pub fan: f64,
}

impl Plant {
    /// The equations of `model` (a craft at a condition) about the mean state of `lin` (its
    /// seal gaps and constant areas; the fan curves and the bag volume come from `craft`).
    pub fn new(craft: &Craft, model: &Model, lin: &Linearisation) -> Result<Plant, ModelError> {
        let k = model.consts.clone();
        let n = k.n_modes;
        let vent = k.rcs.as_ref().map(|r| VentTerm {
            bag: r.location == crate::craft::VentLocation::Bag && k.bag.is_some(),
            r: (0..=n).map(|j| k.r(j, r.x)).collect(),
            tap_r: (0..=n).map(|j| k.r(j, r.tap_x)).collect(),
            tap_x: r.tap_x,
            kappa: if r.location == crate::craft::VentLocation::Bag && k.bag.is_some() {
                r.density_ratio * r.k2 / r.p_vent.max(1e-9).sqrt()
            } else {
                k.rho_a * r.k2 / r.p_vent.max(1e-9).sqrt()
            },
            bias: r.bias_area,
            max: r.max_area.unwrap_or(f64::INFINITY),
            gain: r.gain,
            signal: r.signal,
            omega_a: r.omega_a,
        });
        let env = &craft.environment;
        let fans = craft
            .fans
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let curve = FanCurve::of_fan(f, k.p0)
                    .map_err(|e| ModelError::Unsupported(format!("fans.{i}.curve: {e}")))?;
                let m0 = k.rho0 * curve.eval(k.p0).0;
                Ok(FanTerm {
                    r: (0..=n).map(|j| k.r(j, f.x)).collect(),
                    lag: f.bandwidth_hz.map(|h| (2.0 * std::f64::consts::PI * h, m0)),
                    curve,
                })
            })
            .collect::<Result<Vec<_>, ModelError>>()?;
        let bag_vent_q0 = vent.as_ref().filter(|v| v.bag).map_or(0.0, |v| {
            v.kappa * v.bias.clamp(0.0, v.max) * k.bag.as_ref().map_or(0.0, |b| b.p_b0).sqrt()
        });
        let bag = k.bag.as_ref().zip(craft.bag.as_ref()).map(|(b, file)| {
            let q_bl0 = 2.0 * file.g_bag_leak * b.p_b0;
            let dp0 = k.p0 - b.p_b0;
            let q_cb0 = 2.0 * b.g_cb * dp0;
            BagTerm {
                v_b0: file.volume,
                p_b0: b.p_b0,
                dvb_dpb: b.dvb_dpb,
                dvb_dpc: b.dvb_dpc,
                dvc_dpc: b.dvc_dpc,
                dvc_dpb: b.dvc_dpb,
                dh_dpc: b.dh_dpc,
                dh_dpb: b.dh_dpb,
                q_bf0: q_bl0 - q_cb0 + bag_vent_q0,
                g_bf: file.g_bag_fan,
                c_bl: q_bl0 / b.p_b0.sqrt(),
                c_cb: 2.0 * b.g_cb * dp0.abs().sqrt(),
                deck_area: b.deck_area,
                deck_xg: b.deck_xg,
            }
        });
        let hydro = model
            .hulls
            .coeffs(2.0 * std::f64::consts::PI * F_REF_HZ, k.encounter.u_mps);
        let (m11, m12) = (model.hulls.mass + hydro.a[0][0], hydro.a[0][1]);
        let (m21, m22) = (hydro.a[1][0], model.hulls.inertia + hydro.a[1][1]);
        let det = m11 * m22 - m12 * m21;
        let kappa = [AP, FP].map(|e| k.rho_a * k.k2[e] / k.p0.sqrt());
        let radiation =
            super::radiation::LowFrequencyDamping::design(model, lin, &hydro, [m11, m22]);
        Ok(Plant {
            n,
            p_atm: env.p_atm,
            gamma: env.gamma_air,
            z_m: lin.z_m,
            a_const: lin.a_const,
            kappa,
            fans,
            bag,
            m_inv: [[m22 / det, -m12 / det], [-m21 / det, m11 / det]],
            hydro,
            mass: [model.hulls.mass, model.hulls.inertia],
            moment: (0..=n).map(|j| k.b * k.p0 * k.i_j(j)).collect(),
            sign_fp: (0..=n)
                .map(|j| if j % 2 == 0 { 1.0 } else { -1.0 })
                .collect(),
            radiation,
            vent,
            consts: k,
        })
    }

    /// The same craft with its cushion sealed: no fans, no seal leakage, no bag fan, leak or
    /// feed (the air-mass conservation check; MODEL.md has no such craft).
    pub fn sealed(&self) -> Plant {
        let mut p = self.clone();
        p.kappa = [0.0, 0.0];
        p.fans.clear();
        if let Some(b) = p.bag.as_mut() {
            b.q_bf0 = 0.0;
            b.g_bf = 0.0;
            b.c_bl = 0.0;
            b.c_cb = 0.0;
        }
        p
    }

    /// Ambient pressure p_a [Pa].
    pub fn p_atm(&self) -> f64 {
        self.p_atm
    }

    /// Length of the state vector: η3, η5, η̇3, η̇5, μ_0…μ_N, ψ_1…ψ_N (+ μ_b) (+ the four
    /// radiation-filter states x3, ẋ3, x5, ẋ5) (+ the louvre's lagged area) (+ per fan with a
    /// bandwidth, its delivered mass flow less ρ0 Q0).
    pub fn n_state(&self) -> usize {
        self.i_fan_lag() + self.fans.iter().filter(|f| f.lag.is_some()).count()
    }

    /// Index of the first fan-lag state (one per fan with a bandwidth, in the craft's fan order:
    /// its delivered mass flow less ρ0 Q0 [kg/s]).
    pub fn i_fan_lag(&self) -> usize {
        self.i_lag() + usize::from(self.vent.as_ref().is_some_and(|v| v.omega_a.is_some()))
    }

    /// Index of the louvre-lag state (the lagged commanded area ΔA [m²]).
    fn i_lag(&self) -> usize {
        self.i_rad() + if self.radiation.is_some() { 4 } else { 0 }
    }

    /// Index of the first radiation-filter state.
    fn i_rad(&self) -> usize {
        MU + 2 * self.n + 1 + usize::from(self.bag.is_some())
    }

    /// Index of ψ_j (j ≥ 1), the time integral of μ_j.
    pub fn i_psi(&self, j: usize) -> usize {
        MU + self.n + j
    }

    /// Index of μ_b, for a bag craft.
    pub fn i_bag(&self) -> Option<usize> {
        self.bag.as_ref().map(|_| MU + 2 * self.n + 1)
    }

    /// Length of the drive vector with `extra` wave positions.
    pub fn n_drive(&self, extra: usize) -> usize {
        drive::PUMP + self.n + 1 + extra
    }

    /// The dynamic cushion pressure at x, p0 Σ μ_j r_j(x) [Pa].
    pub fn pressure_at(&self, y: &[f64], x: f64) -> f64 {
        self.consts.p0
            * (0..=self.n)
                .map(|j| y[MU + j] * self.consts.r(j, x))
                .sum::<f64>()
    }

    /// The bag's dynamic pressure p0 μ_b [Pa] (0 without a bag).
    pub fn bag_pressure(&self, y: &[f64]) -> f64 {
        self.i_bag().map_or(0.0, |ib| self.consts.p0 * y[ib])
    }

    /// The state at rest in calm water: the mean state, with each ψ_j at the value that holds
    /// the steady flow from the fans to the seals (μ̇_j = 0).
    pub fn rest(&self) -> Vec<f64> {
        let mut y = vec![0.0; self.n_state()];
        let w = vec![0.0; self.n_drive(0)];
        let mut dy = vec![0.0; y.len()];
        self.evaluate(&y, &w, &mut dy, false);
        // with ψ = 0 the row right-hand side r_j is −(mean projected outflow); ψ_j cancels it
        for j in 1..=self.n {
            let wj = self.consts.omega_j[j];
            y[self.i_psi(j)] = dy[MU + j] / (self.consts.k1j(j) * wj * wj);
        }
        y
    }

    /// The air mass of the cushion ρ_u V_c and of the bag ρ_b V_b [kg] in state `y` with water
    /// volume `water` (b∫ζ dx) under the cushion.
    pub fn air_mass(&self, y: &[f64], water: f64) -> [f64; 2] {
        let (rho_u, v_c) = self.cushion_air(y, water);
        let bag = self.bag.as_ref().map_or(0.0, |b| {
            let p_b = b.p_b0 + self.consts.p0 * y[self.i_bag().expect("bag")];
            let p_ca = self.pressure_at(y, -self.consts.l / 2.0);
            let v_b = b.v_b0 + b.dvb_dpc * p_ca + b.dvb_dpb * (p_b - b.p_b0);
            self.density(p_b) * v_b
        });
        [rho_u * v_c, bag]
    }

    /// Air density at excess pressure `p`: ρ0 ((p_a + p)/(p_a + p0))^{1/γ} [kg/m³] (the
    /// adiabatic law of MODEL.md §3 through the cushion's mean state).
    fn density(&self, p: f64) -> f64 {
        self.consts.rho0 * ((self.p_atm + p) / (self.p_atm + self.consts.p0)).powf(1.0 / self.gamma)
    }

    /// (ρ_u, V_c): uniform density and cushion volume.
    fn cushion_air(&self, y: &[f64], water: f64) -> (f64, f64) {
        let k = &self.consts;
        let p_u = k.p0 * (1.0 + y[MU]);
        let mut v_c = k.v0 + k.b * k.l * (y[HEAVE] - k.x_c * y[PITCH]) - water;
        if let Some(b) = &self.bag {
            let p_ca = self.pressure_at(y, -k.l / 2.0);
            v_c += b.dvc_dpc * p_ca + b.dvc_dpb * k.p0 * y[self.i_bag().expect("bag")];
        }
        (self.density(p_u), v_c)
    }

    /// The state derivative `dy` = f(y, w) for drive `w` (layout [`drive`]); returns the flows
    /// and gaps it used. Allocation-free.
    pub fn derivative(&self, y: &[f64], w: &[f64], dy: &mut [f64]) -> Flows {
        self.evaluate(y, w, dy, true)
    }

    /// [`Plant::derivative`]; with `solve` false, `dy[MU + j]` and `dy[i_bag]` keep the row
    /// right-hand sides r_j, r_b instead of the solved rates.
    fn evaluate(&self, y: &[f64], w: &[f64], dy: &mut [f64], solve: bool) -> Flows {
        let k = &self.consts;
        let n = self.n;
        let p0 = k.p0;
        // 1. local excess pressures at the seals [Pa]
        let (mut sum_ap, mut sum_fp) = (0.0, 0.0);
        for j in 0..=n {
            sum_ap += y[MU + j];
            sum_fp += self.sign_fp[j] * y[MU + j];
        }
        let p_loc = [p0 * (1.0 + sum_ap), p0 * (1.0 + sum_fp)];
        let mu_b = self.i_bag().map_or(0.0, |ib| y[ib]);
        // 0. heave and pitch (they read only the state: the motions' accelerations come first, so
        //    an acceleration-fed vent can use them)
        let h = &self.hydro;
        let (x3, x5, v3, v5) = (y[HEAVE], y[PITCH], y[HEAVE_RATE], y[PITCH_RATE]);
        let mut f3 = w[drive::F3] + k.a_c * p0 * y[MU]
            - h.b[0][0] * v3
            - h.b[0][1] * v5
            - h.c[0][0] * x3
            - h.c[0][1] * x5;
        let mut f5 = w[drive::F5]
            - k.x_c * k.a_c * p0 * y[MU]
            - dot(&self.moment, &y[MU..=MU + n])
            - h.b[1][0] * v3
            - h.b[1][1] * v5
            - h.c[1][0] * x3
            - h.c[1][1] * x5;
        if let Some(b) = &self.bag {
            f3 += b.deck_area * p0 * mu_b;
            f5 -= b.deck_xg * b.deck_area * p0 * mu_b;
        }
        if let Some(rad) = &self.radiation {
            let i = self.i_rad();
            let z = super::radiation::ZETA_F;
            for (q, (eta, f)) in [(x3, &mut f3), (x5, &mut f5)].into_iter().enumerate() {
                let (x, v) = (y[i + 2 * q], y[i + 2 * q + 1]);
                let acc = rad.p * eta - 2.0 * z * rad.p * v - rad.p * rad.p * x;
                dy[i + 2 * q] = v;
                dy[i + 2 * q + 1] = acc;
                *f -= rad.r[q] * acc;
            }
        }
        dy[HEAVE] = v3;
        dy[PITCH] = v5;
        dy[HEAVE_RATE] = self.m_inv[0][0] * f3 + self.m_inv[0][1] * f5;
        dy[PITCH_RATE] = self.m_inv[1][0] * f3 + self.m_inv[1][1] * f5;
        // 2. relative gaps, leakage areas and orifice flows
        let mut gap = [0.0; 2];
        let mut leak = [0.0; 2];
        for e in [AP, FP] {
            let xe = k.x_seal[e];
            let mut z = self.z_m[e] + y[HEAVE] - (xe + k.x_c) * y[PITCH] - w[drive::ZETA_AP + e];
            if let (true, Some(b)) = (e == AP, &self.bag) {
                z += b.dh_dpc * (p_loc[AP] - p0) + b.dh_dpb * p0 * mu_b;
            }
            let area = (self.a_const[e] + k.b * z.max(0.0) + w[drive::FLUTTER + e]).max(0.0);
            gap[e] = z;
            leak[e] = self.kappa[e] * area * signed_sqrt(p_loc[e]);
        }
        // 3. fans: ρ0 Q(p) at each outlet
        let mut fan_total = 0.0;
        // 4. the right-hand sides of the continuity rows, without the bag-face rates
        let (rho_u, v_c) = self.cushion_air(y, w[drive::WATER_VOLUME]);
        let vol_rate = |j: usize| {
            // b∫r_j ṡ dx − b∫r_j ζ̇ dx
            let hull = if j == 0 {
                k.b * k.l * (y[HEAVE_RATE] - k.x_c * y[PITCH_RATE])
            } else {
                -k.b * k.i_j(j) * y[PITCH_RATE]
            };
            hull - w[drive::PUMP + j]
        };
        // cushion → bag feed (mass at cushion density)
        let (feed, bag_rhs) = match &self.bag {
            Some(b) => {
                let p_b = b.p_b0 + p0 * mu_b;
                let q_cb = b.c_cb * signed_sqrt(p_loc[AP] - p_b);
                let q_bf = b.q_bf0 - b.g_bf * (p_b - b.p_b0);
                let q_bl = b.c_bl * signed_sqrt(p_b);
                let m_cb = rho_u * q_cb;
                (m_cb, q_bf + m_cb / self.density(p_b) - q_bl)
            }
            None => (0.0, 0.0),
        };
        // the ride-control vent: its area from the fed-back signal, its orifice flow
        let mut bag_rhs = bag_rhs;
        let mut vent_out = 0.0;
        if let Some(v) = &self.vent {
            let sig = match v.signal {
                crate::craft::RcsSignal::Pressure => p0 * dot(&v.tap_r, &y[MU..=MU + n]),
                crate::craft::RcsSignal::Velocity => {
                    y[HEAVE_RATE] - (v.tap_x + k.x_c) * y[PITCH_RATE]
                }
                crate::craft::RcsSignal::Acceleration => {
                    dy[HEAVE_RATE] - (v.tap_x + k.x_c) * dy[PITCH_RATE]
                }
            };
            let command = v.gain * sig;
            let delta = match v.omega_a {
                Some(wa) => {
                    let i = self.i_lag();
                    dy[i] = wa * (command - y[i]);
                    y[i]
                }
                None => command,
            };
            let area = (v.bias + delta).clamp(0.0, v.max);
            if v.bag {
                bag_rhs -= v.kappa
                    * area
                    * signed_sqrt(self.bag.as_ref().map_or(0.0, |b| b.p_b0) + p0 * mu_b);
            } else {
                let p_r = p0 * (1.0 + dot(&v.r, &y[MU..=MU + n]));
                vent_out = v.kappa * area * signed_sqrt(p_r);
            }
        }
        // net projected outflow (mass): seals, feed at the stern, the vent, minus the fans (dy
        // holds it)
        for j in 0..=n {
            dy[MU + j] = leak[AP] + self.sign_fp[j] * leak[FP] + feed;
            if let Some(v) = self.vent.as_ref().filter(|v| !v.bag) {
                dy[MU + j] += v.r[j] * vent_out;
            }
        }
        let mut i_lag = self.i_fan_lag();
        for f in &self.fans {
            let p = p0 * (1.0 + dot(&f.r, &y[MU..=MU + n]));
            let mut m = k.rho0 * f.curve.eval(p).0;
            if let Some((w, m0)) = f.lag {
                // the delivered flow lags the curve: ẏ = ω_F (ρ0 Q(p) − ρ0 Q0 − y)
                dy[i_lag] = w * (m - m0 - y[i_lag]);
                m = m0 + y[i_lag];
                i_lag += 1;
            }
            fan_total += m;
            for j in 0..=n {
                dy[MU + j] -= f.r[j] * m;
            }
        }
        for j in 0..=n {
            let out = dy[MU + j];
            dy[MU + j] = if j == 0 {
                -out - rho_u * vol_rate(0)
            } else {
                let k1j = k.k1j(j);
                let wj = k.omega_j[j];
                -out - k.rho0 * vol_rate(j)
                    - k1j * (wj * wj * y[self.i_psi(j)] + 2.0 * k.xi_extra * wj * y[MU + j])
            };
        }
        let flows = Flows {
            gap,
            leak,
            fan: fan_total,
        };
        if !solve {
            if let Some(ib) = self.i_bag() {
                dy[ib] = bag_rhs;
            }
            return flows;
        }
        // 5. solve the rows for μ̇ (and μ̇_b): K_j μ̇_j + α_j S + β_j μ̇_b = rhs_j, S = Σ μ̇_k
        let p_abs = self.p_atm + p0 * (1.0 + y[MU]);
        let k0 = v_c * rho_u * p0 / (self.gamma * p_abs);
        let compliance = |j: usize| if j == 0 { k0 } else { k.k1j(j) };
        match (&self.bag, self.i_bag()) {
            (Some(b), Some(ib)) => {
                let p_b = b.p_b0 + p0 * mu_b;
                let v_b = b.v_b0 + b.dvb_dpc * (p_loc[AP] - p0) + b.dvb_dpb * (p_b - b.p_b0);
                let delta = p0 * (v_b / (self.gamma * (self.p_atm + p_b)) + b.dvb_dpb);
                let gam = p0 * b.dvb_dpc;
                let (mut num, mut den) = (0.0, 1.0);
                for j in 0..=n {
                    let rho = if j == 0 { rho_u } else { k.rho0 };
                    let (alpha, beta) = (rho * p0 * b.dvc_dpc, rho * p0 * b.dvc_dpb);
                    let kj = compliance(j);
                    let a = dy[MU + j] - beta * bag_rhs / delta;
                    let c = alpha - beta * gam / delta;
                    dy[MU + j] = a; // keep a_j; c_j is recomputed below
                    num += a / kj;
                    den += c / kj;
                }
                let s = num / den;
                for j in 0..=n {
                    let rho = if j == 0 { rho_u } else { k.rho0 };
                    let c = rho * p0 * b.dvc_dpc - rho * p0 * b.dvc_dpb * gam / delta;
                    dy[MU + j] = (dy[MU + j] - c * s) / compliance(j);
                }
                dy[ib] = (bag_rhs - gam * s) / delta;
            }
            _ => {
                for j in 0..=n {
                    dy[MU + j] /= compliance(j);
                }
            }
        }
        for j in 1..=n {
            dy[self.i_psi(j)] = y[MU + j];
        }
        flows
    }
}

/// sgn(p) √|p|: the orifice law both ways (air drawn in when the cushion is below ambient).
fn signed_sqrt(p: f64) -> f64 {
    p.signum() * p.abs().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}
