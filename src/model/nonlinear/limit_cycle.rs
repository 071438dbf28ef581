//! The time-domain outcome of a small perturbation released in calm water: it decays, grows
//! into a bounded periodic oscillation (a limit cycle), or diverges; with the amplitudes, the
//! frequency and the initial growth rate.

use super::forcing::Calm;
use super::integrate::{checked_step, linear_rates, step_for_rate, Integrator};
use super::plant::{Plant, HEAVE, MU};
use crate::model::{ModelError, Output};

/// How a released perturbation ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The oscillation dies out: its rms over the last 20 s is over 2 % below that of the 20 s
    /// before and below that of the released perturbation (its first second), or negligible.
    Decays,
    /// A bounded periodic oscillation: the rms over the last 20 s within 2 % of the 20 s before.
    LimitCycle,
    /// Bounded but not periodic: the rms changes by more than 2 % between the last two 20 s
    /// windows while staying above that of the released perturbation (an irregular, possibly
    /// chaotic oscillation; an outcome the three of the issue did not name).
    Irregular,
    /// Still growing at the end, settled far from the mean state (mean pressure off by more
    /// than 5 % of p0), or blown up from a mean state with an unstable linear root (a blow-up
    /// from a stable one is the integrator's failure, an error, not this outcome).
    Diverges,
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            Outcome::Decays => "decays",
            Outcome::LimitCycle => "limit_cycle",
            Outcome::Irregular => "irregular",
            Outcome::Diverges => "diverges",
        })
    }
}

/// The result of [`free_run`].
#[derive(Debug, Clone, PartialEq)]
pub struct FreeRun {
    /// The outcome.
    pub outcome: Outcome,
    /// std of the dynamic pressure at the reference point over the last 20 s [Pa] (`None`
    /// when it decays or diverges).
    pub amplitude_pa: Option<f64>,
    /// std of the heave over the last 20 s [m] (as `amplitude_pa`).
    pub amplitude_heave_m: Option<f64>,
    /// Frequency of the oscillation over the last 20 s, from its zero crossings [Hz].
    pub freq_hz: Option<f64>,
    /// Growth rate of the rms in the first seconds, while it is below 2 % of p0 [1/s]
    /// (the time-domain counterpart of the largest real part of the linear roots).
    pub growth_per_s: f64,
}

/// The rms sampling rate of [`free_run`] [Hz].
const FS: f64 = 100.0;

/// Releases the mean state perturbed by `mu0` (uniform pressure, dimensionless) in calm water
/// and integrates `duration_s` (≥ 40 s; longer, up to five times, while the oscillation still
/// grows), watching the pressure at cushion position `x_ref`.
///
/// # Errors
/// `failed: step` ([`ModelError::Unsupported`]) when the craft is too stiff for the
/// integrator ([`checked_step`]) or the integration blew up although every linear root of the
/// mean state is stable: the integrator failed, so no outcome can be told.
pub fn free_run(
    plant: &Plant,
    x_ref: f64,
    mu0: f64,
    duration_s: f64,
) -> Result<FreeRun, ModelError> {
    let (dt, per) = step_for_rate(FS, checked_step(plant)?);
    let mut y = plant.rest();
    y[MU] += mu0;
    let mut it = Integrator::new(plant, y, 0.0, dt, &[]);
    let mut drive = Calm;
    let n = (duration_s * FS).round() as usize;
    let (mut p, mut h) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut blew_up = false;
    let last = (20.0 * FS) as usize;
    // integrate the duration, then on in 20 s pieces while the oscillation is still growing
    // (slow growth just past the onset), up to five times the duration
    // a mean pressure far from p0, and larger than the oscillation about it: the mean state
    // itself was unstable (a real root) and the craft went to another equilibrium. A large
    // cycle rectified by the orifice law shifts its own mean (by about a tenth of its rms) and
    // stays a cycle.
    let left = |mean: f64, rms: f64| mean.abs() > 0.05 * plant.consts.p0 && mean.abs() > rms;
    let mut target = n;
    loop {
        while p.len() < target && !blew_up {
            p.push(it.output(&mut drive, &Output::Pressure { x: x_ref }));
            h.push(it.state()[HEAVE]);
            for _ in 0..per {
                if it.step(&mut drive).is_err() {
                    blew_up = true;
                    break;
                }
            }
        }
        if blew_up || p.len() < 2 * last || target >= 5 * n {
            break;
        }
        let (a_prev, a_last) = (
            rms_of(&p[p.len() - 2 * last..p.len() - last]),
            rms_of(&p[p.len() - last..]),
        );
        let mean = p[p.len() - last..].iter().sum::<f64>() / last as f64;
        if a_last > 1.02 * a_prev && !left(mean, a_last) {
            target += last;
        } else {
            break;
        }
    }
    // initial growth: the least-squares slope of log-rms over 1 s windows from 1 s to 15 s,
    // while the rms stays below 2 % of p0 (the linear regime; at least the first two windows)
    let win = FS as usize;
    let all: Vec<(f64, f64)> = (1..15)
        .filter_map(|w| {
            let seg = p.get(w * win..(w + 1) * win)?;
            let r = rms_of(seg);
            (r > 0.0).then_some((w as f64 + 0.5, r))
        })
        .collect();
    let small = all
        .iter()
        .take_while(|(_, r)| *r < 0.02 * plant.consts.p0)
        .count()
        .max(2)
        .min(all.len());
    let pts: Vec<(f64, f64)> = all[..small].iter().map(|(t, r)| (*t, r.ln())).collect();
    let growth_per_s = slope(&pts);
    if blew_up {
        let (_, re) = linear_rates(plant);
        if re < 0.0 {
            return Err(ModelError::Unsupported(format!(
                "failed: step: the integration blew up at t = {:.2} s (step {dt:.3e} s) although every linear root of the mean state is stable (largest Re s = {re:.3e} 1/s)",
                it.time()
            )));
        }
    }
    if blew_up || p.len() < 2 * last {
        return Ok(FreeRun {
            outcome: Outcome::Diverges,
            amplitude_pa: None,
            amplitude_heave_m: None,
            freq_hz: None,
            growth_per_s,
        });
    }
    let (a_prev, a_last) = (
        rms_of(&p[p.len() - 2 * last..p.len() - last]),
        rms_of(&p[p.len() - last..]),
    );
    let negligible = a_last < 1e-6 * plant.consts.p0;
    let tail = &p[p.len() - last..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let elsewhere = left(mean, a_last);
    let a_start = rms_of(&p[(FS as usize)..(2 * FS as usize)]);
    let outcome = if elsewhere {
        Outcome::Diverges
    } else if negligible || (a_last < 0.98 * a_prev && a_last < a_start) {
        Outcome::Decays
    } else if (a_last / a_prev - 1.0).abs() <= 0.02 {
        Outcome::LimitCycle
    } else if a_last > 1.02 * a_prev {
        Outcome::Diverges
    } else {
        Outcome::Irregular
    };
    let freq = peak_frequency(tail, FS);
    let cycle = outcome == Outcome::LimitCycle;
    Ok(FreeRun {
        outcome,
        amplitude_pa: cycle.then_some(a_last),
        amplitude_heave_m: cycle.then(|| rms_of(&h[h.len() - last..])),
        freq_hz: cycle.then_some(freq),
        growth_per_s,
    })
}

/// rms about the mean.
fn rms_of(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The frequency of the largest Fourier amplitude of `v` (sampled at `fs`) between 0.1 Hz and
/// fs/4, on a 0.005 Hz grid refined by a parabola through the peak [Hz].
fn peak_frequency(v: &[f64], fs: f64) -> f64 {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let amp = |f: f64| {
        let w = 2.0 * std::f64::consts::PI * f / fs;
        let (mut re, mut im) = (0.0, 0.0);
        for (n, x) in v.iter().enumerate() {
            let (sn, cs) = (w * n as f64).sin_cos();
            re += (x - m) * cs;
            im -= (x - m) * sn;
        }
        re * re + im * im
    };
    let df = 0.005;
    let grid: Vec<f64> = (0..)
        .map(|i| 0.1 + i as f64 * df)
        .take_while(|&f| f <= fs / 4.0)
        .collect();
    let a: Vec<f64> = grid.iter().map(|&f| amp(f)).collect();
    let k = (0..a.len())
        .max_by(|&i, &j| a[i].total_cmp(&a[j]))
        .unwrap_or(0);
    if k == 0 || k + 1 >= a.len() {
        return grid.get(k).copied().unwrap_or(f64::NAN);
    }
    let (y0, y1, y2) = (a[k - 1], a[k], a[k + 1]);
    let d = y0 - 2.0 * y1 + y2;
    grid[k]
        + if d != 0.0 {
            0.5 * df * (y0 - y2) / d
        } else {
            0.0
        }
}

/// Least-squares slope of (x, y) points (0 for fewer than two).
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return 0.0;
    }
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx) * (p.0 - mx))
    });
    num / den
}
