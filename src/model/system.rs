//! The linear system per frequency (MODEL.md §8), assembled in *polynomial row form*.
//!
//! Unknowns `x = [η3, η5, μ_0, μ_1 … μ_N, (μ_b)]`. The heave and pitch rows are as §8.2; every
//! projected-continuity row j is §8.2's row multiplied by s = iω (row scaling changes no
//! solution, §18.11), which turns K1,j(iω + ω_j²/(iω)) into K1,j(s² + ω_j²) and makes every
//! cushion entry a polynomial of degree ≤ 2 in s with real coefficients. The same assembly
//! serves the frequency response (s = iω, sidehull coefficients at ω) and the eigenvalue
//! analysis (sidehull coefficients frozen, entries read off as s²M + sC + K, §14).
//! The bag row (m³/s) is first order in s.

use num_complex::Complex64;

use super::consts::{Consts, AP, FP};
use super::hydro::{Coeffs, Hulls};
use super::lu::Solver;
use super::rcs::VentState;
use crate::craft::{RcsSignal, VentLocation};

type C = Complex64;

/// Index of μ_0 in the state `x = [η3, η5, μ_0 … μ_N, (μ_b)]`: μ_j is `x[MU0 + j]`.
pub const MU0: usize = 2;

/// The describing-function state the system is linearised about (MODEL.md §9.2, step 8).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Linearisation {
    /// rms relative gap σ_e (AP, FP) [m].
    pub sigma: [f64; 2],
    /// Mean relative gap z_m,e [m].
    pub z_m: [f64; 2],
    /// Describing-function gain N_R,e.
    pub n_r: [f64; 2],
    /// Mean leakage area Ā_e [m²].
    pub a_bar: [f64; 2],
    /// A_const,e in force (the `bow_constant_area` closure solves FP) [m²].
    pub a_const: [f64; 2],
    /// Iterations taken.
    pub iterations: usize,
    /// σ after each iteration (AP, FP) [m].
    pub history: Vec<[f64; 2]>,
    /// Mean mass balance inflow − outflow [kg/s] (0 for the solving closures).
    pub imbalance_kg_s: f64,
    /// The ride-control vent's describing-function state (saturation gain, mean area).
    pub vent: VentState,
}

/// What drives the system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Input {
    /// The incident wave (per metre of amplitude, crest at x = 0 at t = 0).
    Wave,
    /// A leakage-area variation at seal 0 (stern) or 1 (bow), per m² ("seal flutter").
    Leak(usize),
    /// The incident wave from heading `i` of a short-crested sea ([`super::consts::Heading`]),
    /// per metre of amplitude: one of the sea's independent inputs (MODEL.md §11.7).
    WaveFrom(usize),
}

impl Input {
    /// Whether the input is an incident wave (it then appears in the wave and gap outputs).
    pub fn is_wave(&self) -> bool {
        matches!(self, Input::Wave | Input::WaveFrom(_))
    }
}

/// The wave met at one encounter frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wave {
    /// Wave number k [1/m].
    pub k: f64,
    /// Wave frequency ω0 [rad/s].
    pub w0: f64,
    /// Encounter frequency ω_e [rad/s].
    pub we: f64,
    /// Wave number along the craft k cos β [1/m] (k in a head sea).
    pub kx: f64,
    /// Beam average of the elevation across the cushion, sinc(k b sin β/2) (1 in a head sea).
    pub beam: f64,
    /// Sidehull factor cos(k y_h sin β): the mean of e^{±i k y_h sin β} over the two hulls (1
    /// in a head sea).
    pub hull: f64,
}

impl Wave {
    /// The head-sea wave of wave frequency `w0` met at encounter frequency `we` [rad/s].
    pub fn head(w0: f64, we: f64, g: f64) -> Wave {
        let k = w0 * w0 / g;
        Wave {
            k,
            w0,
            we,
            kx: k,
            beam: 1.0,
            hull: 1.0,
        }
    }
}

/// The frequency-independent part of the matrix for one linearisation.
#[derive(Debug, Clone)]
pub struct Frozen {
    /// n_e = ρ_a K2,e b N_R,e [kg/(m s)].
    pub n_e: [f64; 2],
    /// G_jk [kg/s], (N+1)², row-major.
    pub g: Vec<f64>,
    /// Cushion-vent pressure feedback r_j(x_R) ρ_a K2,R g N_s p0 r_k(x_tap) [kg/s], (N+1)²,
    /// row-major; the louvre lag L(s) multiplies it at assembly.
    pub rcs: Vec<f64>,
    /// The vent's loop gain g N_s [m² per unit of the signal] (0: no feedback).
    pub vent_gain: f64,
    /// The bag vent's bias conductance G_v [m³/(s Pa)] (0 without one).
    pub vent_bag_g: f64,
    /// Index of the pressure-feedback term among the low-rank terms (its coefficient takes L(s)).
    pub lr_rcs: Option<usize>,
    /// The same couplings as low-rank factors G + rcs = Σ_t coef_t u_t w_tᵀ: `lr_u`, `lr_w` are
    /// (N+1) × r column-major, `lr_coef` the r coefficients [kg/s]; column 0 is the stern point
    /// (r_j = 1), where the bag terms join (see [`super::structured`]).
    pub lr_u: Vec<f64>,
    /// Row factors, (N+1) × r column-major.
    pub lr_w: Vec<f64>,
    /// Coefficients of the rank-one terms [kg/s].
    pub lr_coef: Vec<f64>,
    /// The fans with a bandwidth, kept out of `g`: (x_F [m], −ρ0 p0 ∂Q/∂p [kg/s], 2π f_F
    /// [rad/s]); at assembly each adds its term × 1/(1 + s/(2π f_F)) to the continuity rows.
    /// [`super::modes`] clears it to assemble the system without them (their lags are extra
    /// unknowns there).
    pub fan_lags: Vec<(f64, f64, f64)>,
    /// Index of each lagged fan's term among the low-rank terms, and its 2π f_F [rad/s].
    pub lr_fan_lags: Vec<(usize, f64)>,
}

/// A craft at an operating condition: the equations, without I/O.
#[derive(Debug, Clone)]
pub struct Model {
    /// Derived constants.
    pub consts: Consts,
    /// Sidehulls and rigid-body mass.
    pub hulls: Hulls,
    /// Evaluate the sidehull added mass, damping and restoring at this frequency [Hz] instead
    /// of the encounter frequency (`None`, the default): the frozen coefficients of the modal
    /// analysis and the time-domain model, for comparisons with them.
    pub hydro_frozen_hz: Option<f64>,
}

impl Model {
    /// Number of unknowns, 3 + N (+1 with a bag).
    pub fn n_unknowns(&self) -> usize {
        3 + self.consts.n_modes + usize::from(self.consts.bag.is_some())
    }

    /// Index of μ_j.
    pub fn i_mu(&self, j: usize) -> usize {
        MU0 + j
    }

    /// Index of μ_b (bag craft only).
    pub fn i_bag(&self) -> Option<usize> {
        self.consts.bag.as_ref().map(|_| 3 + self.consts.n_modes)
    }

    /// The wave at encounter frequency `f_hz`.
    pub fn wave(&self, f_hz: f64) -> Wave {
        let we = 2.0 * std::f64::consts::PI * f_hz;
        let w0 = self.consts.encounter.omega_0(we);
        Wave::head(w0, we, self.consts.encounter.g)
    }

    /// The wave that `input` brings at encounter frequency `f_hz`: the head sea, or the wave
    /// from heading i of a short-crested sea (ω0 from the encounter map at U cos β, k cos β
    /// along the craft, the beam and sidehull factors of MODEL.md §11.7).
    pub fn wave_of(&self, input: Input, f_hz: f64) -> Wave {
        let Input::WaveFrom(i) = input else {
            return self.wave(f_hz);
        };
        let h = &self.consts.headings[i];
        let we = 2.0 * std::f64::consts::PI * f_hz;
        let w0 = h.encounter.omega_0(we);
        let k = w0 * w0 / h.encounter.g;
        let (sin, cos) = h.beta.sin_cos();
        let u = 0.5 * k * self.consts.b * sin;
        Wave {
            k,
            w0,
            we,
            kx: k * cos,
            beam: if u.abs() < 1e-8 { 1.0 } else { u.sin() / u },
            hull: (k * self.consts.y_hull * sin).cos(),
        }
    }

    /// The sea's independent inputs: the head sea alone for a long-crested sea, one input per
    /// heading of a short-crested one; none in calm water.
    pub fn sea_inputs(&self) -> Vec<Input> {
        let k = &self.consts;
        if k.sea.hs <= 0.0 {
            Vec::new()
        } else if k.headings.is_empty() {
            vec![Input::Wave]
        } else {
            (0..k.headings.len()).map(Input::WaveFrom).collect()
        }
    }

    /// The one-sided encounter spectrum [m²/Hz] of sea input `input` at `f_hz`: S^{(f)}(f_e)
    /// for the head sea, S^{(f)}_β(f_e) times the heading's share for a heading; 0 for a
    /// leakage input.
    pub fn sea_spectrum(&self, input: Input, f_hz: f64) -> f64 {
        self.sea_share(input)
            .map_or(0.0, |(enc, share)| share * enc.s_fe(&self.consts.sea, f_hz))
    }

    /// The encounter map of sea input `input` and its share of the sea's energy: the head sea's
    /// and 1, or heading i's; `None` for a leakage input.
    pub fn sea_share(&self, input: Input) -> Option<(crate::sea::Encounter, f64)> {
        let k = &self.consts;
        match input {
            Input::Wave => Some((k.encounter, 1.0)),
            Input::WaveFrom(i) => Some((k.headings[i].encounter, k.headings[i].weight)),
            Input::Leak(_) => None,
        }
    }

    /// The frozen matrix part for `lin`.
    pub fn freeze(&self, lin: &Linearisation) -> Frozen {
        let k = &self.consts;
        let m = k.n_modes + 1;
        let mut g = vec![0.0; m * m];
        let mut rcs = vec![0.0; m * m];
        let rj: Vec<[f64; 2]> = (0..m)
            .map(|j| [k.r(j, k.x_seal[AP]), k.r(j, k.x_seal[FP])])
            .collect();
        let vent = k.rcs.as_ref();
        let cushion_bias = k.cushion_vent(&lin.vent);
        let vent_gain = vent.map_or(0.0, |r| r.gain * lin.vent.n_sat);
        // the cushion pressure feedback couples the modes (the other feedbacks do not)
        let pressure_fb = vent
            .filter(|r| r.location == VentLocation::Cushion && r.signal == RcsSignal::Pressure)
            .filter(|_| vent_gain != 0.0)
            .map(|r| (r.x, r.tap_x, k.rho_a * r.k2 * vent_gain * k.p0));
        for j in 0..m {
            for l in 0..m {
                let mut v = 0.0;
                for e in [AP, FP] {
                    v += 0.5 * k.rho_a * k.k2[e] * lin.a_bar[e] * rj[j][e] * rj[l][e];
                }
                if let Some((gv, x_r)) = cushion_bias {
                    v += gv * k.r(j, x_r) * k.r(l, x_r);
                }
                for &(xf, _, dq, lag) in &k.fans {
                    if lag.is_none() {
                        v -= k.rho0 * k.p0 * dq * k.r(j, xf) * k.r(l, xf);
                    }
                }
                g[j * m + l] = v;
                if let Some((x_r, x_tap, c)) = pressure_fb {
                    rcs[j * m + l] = k.r(j, x_r) * c * k.r(l, x_tap);
                }
            }
        }
        // Low-rank form: (point, point, coefficient) for each coupling term.
        let mut terms: Vec<(f64, f64, f64)> = vec![
            (
                k.x_seal[AP],
                k.x_seal[AP],
                0.5 * k.rho_a * k.k2[AP] * lin.a_bar[AP],
            ),
            (
                k.x_seal[FP],
                k.x_seal[FP],
                0.5 * k.rho_a * k.k2[FP] * lin.a_bar[FP],
            ),
        ];
        let mut lr_fan_lags = Vec::new();
        let mut fan_lags = Vec::new();
        for &(xf, _, dq, lag) in &k.fans {
            if dq != 0.0 {
                if let Some(w) = lag {
                    lr_fan_lags.push((terms.len(), w));
                    fan_lags.push((xf, -k.rho0 * k.p0 * dq, w));
                }
                terms.push((xf, xf, -k.rho0 * k.p0 * dq));
            }
        }
        if let Some((gv, x_r)) = cushion_bias.filter(|b| b.0 != 0.0) {
            terms.push((x_r, x_r, gv));
        }
        let mut lr_rcs = None;
        if let Some((x_r, x_tap, c)) = pressure_fb {
            lr_rcs = Some(terms.len());
            terms.push((x_r, x_tap, c));
        }
        let mut lr_u = Vec::with_capacity(m * terms.len());
        let mut lr_w = Vec::with_capacity(m * terms.len());
        for &(xu, xw, _) in &terms {
            lr_u.extend((0..m).map(|j| k.r(j, xu)));
            lr_w.extend((0..m).map(|j| k.r(j, xw)));
        }
        Frozen {
            n_e: [
                k.rho_a * k.k2[AP] * k.b * lin.n_r[AP],
                k.rho_a * k.k2[FP] * k.b * lin.n_r[FP],
            ],
            g,
            rcs,
            vent_gain,
            vent_bag_g: vent.map_or(0.0, |r| r.bag_conductance(&lin.vent)),
            lr_rcs,
            lr_u,
            lr_w,
            lr_coef: terms.iter().map(|t| t.2).collect(),
            fan_lags,
            lr_fan_lags,
        }
    }

    /// Fills `sol.a`, `sol.b` with the system at s, sidehull coefficients `hy`, and the wave
    /// forcing of `wave` (`None`: no wave forcing, b = 0).
    pub fn assemble(
        &self,
        fz: &Frozen,
        s: C,
        hy: &Coeffs,
        wave: Option<(Wave, C, C)>,
        sol: &mut Solver,
    ) {
        let k = &self.consts;
        let n = self.n_unknowns();
        debug_assert_eq!(sol.n(), n);
        sol.clear();
        let s2 = s * s;
        let h = &self.hulls;
        let (p0, b, l, xc) = (k.p0, k.b, k.l, k.x_c);
        let ib = self.i_bag();
        // Heave and pitch rows.
        *sol.at(0, 0) = s2 * (h.mass + hy.a[0][0]) + s * hy.b[0][0] + hy.c[0][0];
        *sol.at(0, 1) = s2 * hy.a[0][1] + s * hy.b[0][1] + hy.c[0][1];
        *sol.at(0, 2) = C::new(-k.a_c * p0, 0.0);
        *sol.at(1, 0) = s2 * hy.a[1][0] + s * hy.b[1][0] + hy.c[1][0];
        *sol.at(1, 1) = s2 * (h.inertia + hy.a[1][1]) + s * hy.b[1][1] + hy.c[1][1];
        *sol.at(1, 2) = C::new(xc * k.a_c * p0, 0.0);
        for j in 1..=k.n_modes {
            *sol.at(1, MU0 + j) = C::new(b * p0 * k.i_j(j), 0.0);
        }
        if let (Some(ib), Some(bag)) = (ib, &k.bag) {
            *sol.at(0, ib) = C::new(-bag.deck_area * p0, 0.0);
            *sol.at(1, ib) = C::new(bag.deck_xg * bag.deck_area * p0, 0.0);
        }
        // Continuity rows, multiplied by s.
        let m = k.n_modes + 1;
        let nap = fz.n_e[AP];
        let bag_cc = k.bag.as_ref().map_or(C::new(0.0, 0.0), |bag| {
            s * (nap * bag.dh_dpc * p0 + k.rho0 * p0 * (s * bag.dvc_dpc + bag.g_cb))
        });
        let lag = k.rcs.as_ref().map_or(C::new(1.0, 0.0), |r| r.lag(s));
        for j in 0..m {
            let r = MU0 + j;
            let rj = [k.r(j, k.x_seal[AP]), k.r(j, k.x_seal[FP])];
            let xi = if j == 0 { 0.0 } else { k.xi_extra };
            for c in 0..m {
                let mut v = s * (fz.g[j * m + c] + lag * fz.rcs[j * m + c]);
                if c == j {
                    v +=
                        k.k1j(j) * (s2 + k.omega_j[j] * k.omega_j[j] + 2.0 * xi * k.omega_j[j] * s);
                }
                // bag face at the stern, r_j^A = r_c^A = 1
                v += bag_cc;
                if k.diagonal && j >= 1 && c >= 1 && c != j {
                    v = C::new(0.0, 0.0);
                }
                *sol.at(r, MU0 + c) = v;
            }
            let heave_gain = fz.n_e[AP] * rj[AP] + fz.n_e[FP] * rj[FP];
            let pitch_gain = fz.n_e[AP] * (k.x_seal[AP] + xc) * rj[AP]
                + fz.n_e[FP] * (k.x_seal[FP] + xc) * rj[FP];
            let (vol3, vol5) = if j == 0 { (l, l * xc) } else { (0.0, k.i_j(j)) };
            *sol.at(r, 0) = s2 * (k.rho0 * b * vol3) + s * heave_gain;
            *sol.at(r, 1) = -s2 * (k.rho0 * b * vol5) - s * pitch_gain;
            if let (Some(ib), Some(bag)) = (ib, &k.bag) {
                *sol.at(r, ib) =
                    s * (nap * bag.dh_dpb * p0 + k.rho0 * p0 * (s * bag.dvc_dpb - bag.g_cb));
            }
        }
        // the lagged fans, kept out of G: their term × s/(1 + s/ω_F), with G's couplings
        for &(xf, coef, w) in &fz.fan_lags {
            let t = s * coef / (1.0 + s / w);
            for j in 0..m {
                for c in 0..m {
                    if !(k.diagonal && j >= 1 && c >= 1 && c != j) {
                        *sol.at(MU0 + j, MU0 + c) += t * (k.r(j, xf) * k.r(c, xf));
                    }
                }
            }
        }
        if let (Some(ib), Some(bag)) = (ib, &k.bag) {
            *sol.at(ib, ib) = p0 * (s * (bag.c_b + bag.dvb_dpb) + bag.g_tot + fz.vent_bag_g);
            for c in 0..m {
                *sol.at(ib, MU0 + c) = p0 * (s * bag.dvb_dpc - bag.g_cb);
            }
        }
        self.assemble_vent_feedback(fz, s, lag, sol);
        if let Some((w, f3, f5)) = wave {
            self.wave_rhs(fz, s, &w, (f3, f5), &mut sol.b);
        }
    }

    /// Writes the wave forcing of `w` at s into the right-hand side `b` (every other entry
    /// zero): the sidehull forces `f35` in the heave and pitch rows, and in each continuity row
    /// (× s) the pumping and the seals' elevation leakage. The matrix does not depend on the
    /// wave, so the headings of a short-crested sea share one assembled system.
    pub fn wave_rhs(&self, fz: &Frozen, s: C, w: &Wave, f35: (C, C), b: &mut [C]) {
        let k = &self.consts;
        b.iter_mut().for_each(|v| *v = C::new(0.0, 0.0));
        for j in 0..=k.n_modes {
            let rj = [k.r(j, k.x_seal[AP]), k.r(j, k.x_seal[FP])];
            let seal = fz.n_e[AP] * rj[AP] * C::from_polar(1.0, w.kx * k.x_seal[AP])
                + fz.n_e[FP] * rj[FP] * C::from_polar(1.0, w.kx * k.x_seal[FP]);
            b[MU0 + j] = s * w.beam * (s * k.rho0 * k.b * k.j_j(j, w.kx) + seal);
        }
        b[0] = f35.0;
        b[1] = f35.1;
    }

    /// The vent feedback other than the cushion pressure feedback (which is in `fz.rcs`): the
    /// motion signals of a cushion vent, in the continuity rows, and every signal of a bag vent,
    /// in the bag row (see [`super::rcs`]).
    fn assemble_vent_feedback(&self, fz: &Frozen, s: C, lag: C, sol: &mut Solver) {
        let k = &self.consts;
        let Some(r) = k.rcs.as_ref().filter(|_| fz.vent_gain != 0.0) else {
            return;
        };
        let g = lag * fz.vent_gain;
        // ΔA per unit of each unknown: the row of the signal times g L(s)
        let motion = |d: i32| {
            let sd = s.powi(d);
            [g * sd, -g * sd * (r.tap_x + k.x_c)]
        };
        match (r.location, self.i_bag()) {
            (VentLocation::Cushion, _) => {
                let dx = match r.signal {
                    RcsSignal::Pressure => return, // in fz.rcs
                    RcsSignal::Velocity => motion(1),
                    RcsSignal::Acceleration => motion(2),
                };
                for j in 0..=k.n_modes {
                    let w = s * (k.r(j, r.x) * k.rho_a * r.k2);
                    *sol.at(MU0 + j, 0) += w * dx[0];
                    *sol.at(MU0 + j, 1) += w * dx[1];
                }
            }
            (VentLocation::Bag, Some(ib)) => {
                let w = r.density_ratio * r.k2;
                match r.signal {
                    RcsSignal::Pressure => {
                        for c in 0..=k.n_modes {
                            *sol.at(ib, MU0 + c) += w * g * k.p0 * k.r(c, r.tap_x);
                        }
                    }
                    RcsSignal::Velocity | RcsSignal::Acceleration => {
                        let d = if r.signal == RcsSignal::Velocity {
                            1
                        } else {
                            2
                        };
                        let dx = motion(d);
                        *sol.at(ib, 0) += w * dx[0];
                        *sol.at(ib, 1) += w * dx[1];
                    }
                }
            }
            (VentLocation::Bag, None) => {}
        }
    }
}
