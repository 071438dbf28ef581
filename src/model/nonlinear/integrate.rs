//! Fixed-step classical Runge–Kutta (RK4) integration of [`Plant::derivative`], the outputs of
//! the state, and the checks that stop a run that blew up.
//!
//! Why RK4 with a fixed step: the equations are non-stiff once the acoustic modes are resolved
//! (the fastest rate is ω_N of the highest retained mode; leakage, fan and bag relaxation rates
//! are one to two orders slower), outputs are wanted on a fixed grid, and a fixed step makes a
//! run reproducible bit for bit. The step is ≤ 1/ω_N ([`max_step`]), where RK4's amplitude
//! error per step on the highest mode is (ω_N h)⁶/144 ≈ 0.7 % and on the modes that matter
//! (≤ 12 Hz, ω h ≤ 0.08) below 10⁻⁸ per step. The max(0, ·) of the leakage area is a kink, not a
//! jump: the derivative is Lipschitz, so only a step that crosses it loses the fourth order
//! (its local error is O(h³)). Measured by step halving in waves that open and shut the panel's
//! stern gap twice per cycle: the largest error falls by 2^3.9, 2^3.9, 2^1.6, 2^1.7 per halving
//! from 1 ms to 1/16 ms (2.8 orders on average: fourth order while the smooth error dominates,
//! lower once the steps that cross the kink do).
//! A cushion pressure near vacuum (√p at p → 0, violent slamming) costs more order: such a run
//! is outside the model anyway.

use super::forcing::Drive;
use super::plant::{drive, Flows, Plant, HEAVE, HEAVE_RATE, MU, PITCH, PITCH_RATE};
use crate::model::{ModelError, Output};

/// The shortest step the time-domain model takes [s]: a craft whose fastest time constant is
/// shorter (a fan curve of −1 m³/s per Pa, a lag of nanoseconds) is stiff beyond an explicit
/// integrator, and a run would take 10⁶ steps per simulated second or more.
pub const MIN_STEP_S: f64 = 1e-6;

/// The linear rates of `plant` at rest in calm water: the largest |λ| and the largest Re λ of
/// the eigenvalues of its Jacobian ∂ẏ/∂y [1/s], by central differences of
/// [`Plant::derivative`]. |λ| is the fastest rate any state has (acoustic ω_N, the fan's and the
/// bag's relaxation, a controller lag); Re λ > 0 is a mean state that is itself unstable.
pub fn linear_rates(plant: &Plant) -> (f64, f64) {
    let y0 = plant.rest();
    let n = y0.len();
    let w = vec![0.0; plant.n_drive(0)];
    let mut jac = nalgebra::DMatrix::<f64>::zeros(n, n);
    let (mut up, mut down) = (vec![0.0; n], vec![0.0; n]);
    let mut y = y0.clone();
    for i in 0..n {
        let h = 1e-7 * y0[i].abs().max(1e-3);
        y[i] = y0[i] + h;
        plant.derivative(&y, &w, &mut up);
        y[i] = y0[i] - h;
        plant.derivative(&y, &w, &mut down);
        y[i] = y0[i];
        for r in 0..n {
            jac[(r, i)] = (up[r] - down[r]) / (2.0 * h);
        }
    }
    if jac.iter().any(|v| !v.is_finite()) {
        return (f64::INFINITY, f64::INFINITY);
    }
    let eig = jac.complex_eigenvalues();
    let fastest = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let largest_re = eig.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    (fastest, largest_re)
}

/// The largest step [s]: 1/ω_N of the highest acoustic mode, 1/|λ| of the fastest linear rate
/// of the craft ([`linear_rates`]: a steep fan, a fast lag), and at most 5 ms. At |hλ| ≤ 1 RK4
/// is well inside its stability region (|hλ| < 2.78 on the real axis) and accurate.
pub fn max_step(plant: &Plant) -> f64 {
    let w = plant.consts.omega_j.last().copied().unwrap_or(0.0);
    let mut h: f64 = 5e-3;
    if w > 0.0 {
        h = h.min(1.0 / w);
    }
    let (fastest, _) = linear_rates(plant);
    if fastest > 0.0 {
        h = h.min(1.0 / fastest);
    }
    h
}

/// [`max_step`], or an error naming the time constant when it is below [`MIN_STEP_S`] (the
/// integration would fail or take forever, whether the craft is stable or not).
pub fn checked_step(plant: &Plant) -> Result<f64, ModelError> {
    let h = max_step(plant);
    if h >= MIN_STEP_S {
        return Ok(h);
    }
    let (fastest, re) = linear_rates(plant);
    let state = if re < 0.0 {
        format!("every linear root is stable (largest Re s = {re:.3e} 1/s)")
    } else {
        format!("a linear root has Re s = {re:.3e} 1/s")
    };
    Err(ModelError::Unsupported(format!(
        "failed: step: the craft's fastest time constant is {:.3e} s (|s| = {fastest:.3e} 1/s; a steep fan curve or a fast lag), below the {MIN_STEP_S:e} s the time-domain model steps; {state}; use the frequency-domain model (simulate without --time-domain, roots)",
        1.0 / fastest
    )))
}

/// The step for outputs every `1/fs` s: the output interval divided into the fewest equal
/// steps no longer than `max` [s]; returns (step, steps per output).
pub fn step_for_rate(fs: f64, max: f64) -> (f64, usize) {
    let n = ((1.0 / fs) / max).ceil().max(1.0) as usize;
    (1.0 / (fs * n as f64), n)
}

/// An RK4 integrator of one plant under one drive.
pub struct Integrator<'a> {
    plant: &'a Plant,
    /// State and time.
    y: Vec<f64>,
    t: f64,
    dt: f64,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    w: Vec<f64>,
    /// k[0] holds f(t, y) for the current state.
    k1_valid: bool,
    flows: Flows,
    extra_x: Vec<f64>,
}

impl<'a> Integrator<'a> {
    /// Starts at state `y0`, time `t0` [s], step `dt` [s]; the drive carries ζ also at
    /// `extra_x` (for wave outputs away from the seals).
    pub fn new(plant: &'a Plant, y0: Vec<f64>, t0: f64, dt: f64, extra_x: &[f64]) -> Self {
        let n = y0.len();
        Integrator {
            plant,
            y: y0,
            t: t0,
            dt,
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            w: vec![0.0; plant.n_drive(extra_x.len())],
            k1_valid: false,
            flows: Flows::default(),
            extra_x: extra_x.to_vec(),
        }
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The current time [s].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The step [s].
    pub fn step_s(&self) -> f64 {
        self.dt
    }

    /// Evaluates f(t, y) at the current state (cached for the next step).
    pub fn refresh(&mut self, drive: &mut dyn Drive) -> Flows {
        if !self.k1_valid {
            drive.at(self.t, &mut self.w);
            self.flows = self.plant.derivative(&self.y, &self.w, &mut self.k[0]);
            self.k1_valid = true;
        }
        self.flows
    }

    /// One RK4 step; an error when the new state is not finite or leaves the model's range.
    pub fn step(&mut self, drive: &mut dyn Drive) -> Result<(), ModelError> {
        self.refresh(drive);
        let before = [self.y[HEAVE], self.y[PITCH], self.y[MU]];
        let (h, t) = (self.dt, self.t);
        let [k1, k2, k3, k4] = &mut self.k;
        let tmp = &mut self.tmp;
        let y = &mut self.y;
        let stage = |tmp: &mut [f64], y: &[f64], slope: &[f64], c: f64| {
            for ((t, y), s) in tmp.iter_mut().zip(y).zip(slope) {
                *t = y + c * s;
            }
        };
        stage(tmp, y, k1, 0.5 * h);
        drive.at(t + 0.5 * h, &mut self.w);
        self.plant.derivative(tmp, &self.w, k2);
        stage(tmp, y, k2, 0.5 * h);
        self.plant.derivative(tmp, &self.w, k3);
        stage(tmp, y, k3, h);
        drive.at(t + h, &mut self.w);
        self.plant.derivative(tmp, &self.w, k4);
        for (i, v) in y.iter_mut().enumerate() {
            *v += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.t = t + h;
        self.k1_valid = false;
        self.check(before)
    }

    /// Stops a run whose state is not finite, whose absolute cushion pressure is no longer
    /// positive, or whose motions are beyond any craft (|η3| > 100 m, |η5| > 1 rad), naming the
    /// time, the state one step earlier and the likely cause.
    fn check(&self, before: [f64; 3]) -> Result<(), ModelError> {
        let y = &self.y;
        let k = &self.plant.consts;
        let what = if y.iter().any(|v| !v.is_finite()) {
            Some("the state is no longer finite")
        } else if self.plant.p_atm() + k.p0 * (1.0 + y[MU]) <= 0.0 {
            Some("the cushion pressure fell below vacuum")
        } else if y[HEAVE].abs() > 100.0 || y[PITCH].abs() > 1.0 {
            Some("the motions grew beyond any craft")
        } else {
            None
        };
        let Some(what) = what else {
            return Ok(());
        };
        let limit = max_step(self.plant);
        let (_, re) = linear_rates(self.plant);
        let hint = if self.dt > limit * (1.0 + 1e-9) {
            format!(
                "the step {:.3e} s is longer than the fastest time constant of the craft ({limit:.3e} s: the highest acoustic mode, the fan, a lag): leave --dt-s out or lower it",
                self.dt
            )
        } else if re < 0.0 {
            format!(
                "every linear root of the mean state is stable (largest Re s = {re:.3e} 1/s), so the waves or the motions went beyond the model (the integration failed, not the craft's stability)"
            )
        } else {
            format!(
                "the craft is unstable at this condition (a linear root of the mean state has Re s = {re:.3e} 1/s)"
            )
        };
        let when = if self.t < 0.0 {
            " (in the warm-up before the record starts at 0 s)"
        } else {
            ""
        };
        Err(ModelError::Unstable {
            t_s: self.t,
            detail: format!(
                "{what}{when}; one step earlier: heave {:.4e} m, pitch {:.4e} rad, uniform pressure {:.4e} Pa; {hint}",
                before[0],
                before[1],
                k.p0 * before[2]
            ),
        })
    }

    /// The value of `out` at the current state [SI]; dynamic quantities about the mean state
    /// (pressures, gaps), as the frequency-domain outputs.
    pub fn output(&mut self, drive: &mut dyn Drive, out: &Output) -> f64 {
        let flows = self.refresh(drive);
        let p = self.plant;
        let y = &self.y;
        let dy = &self.k[0];
        match *out {
            Output::Pressure { x } => p.pressure_at(y, x),
            Output::BagPressure => p.bag_pressure(y),
            Output::Acceleration { x } => dy[HEAVE_RATE] - (x + p.consts.x_c) * dy[PITCH_RATE],
            Output::Heave => y[HEAVE],
            Output::Pitch => y[PITCH],
            Output::Gap(e) => flows.gap[e] - p.z_m[e],
            Output::Wave { x } => {
                // At a seal the drive's ζ is the beam average, the centre-line elevation only in
                // a long-crested sea (a short-crested one carries the probe among `extra_x`).
                let centre_line = !p.consts.headings.is_empty();
                if let Some(i) = self.extra_x.iter().position(|&e| e == x) {
                    self.w[drive::PUMP + p.n + 1 + i]
                } else if centre_line {
                    f64::NAN
                } else if x == p.consts.x_seal[0] {
                    self.w[drive::ZETA_AP]
                } else if x == p.consts.x_seal[1] {
                    self.w[drive::ZETA_FP]
                } else {
                    f64::NAN
                }
            }
        }
    }
}
