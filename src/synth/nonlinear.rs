//! The nonlinear engine behind `synth --engine nonlinear` and `simulate --time-domain`: the
//! random sea as a drive of [`crate::model::nonlinear`] ([`SeaDrive`]) and the integrated
//! craft as a source of channel samples ([`TimeDomainSource`]).
//!
//! The sea drive filters the same seeded white-noise streams as the linear synthesis
//! ([`super::fir`], stream i for excitation i of [`crate::model::excitation::excitations`]) with
//! the drive channels' transfer functions ([`crate::model::nonlinear::forcing::wave_transfer`]),
//! on the same internal grid and with the same time origin: with the same seed both engines
//! meet the same waves and the same seal flutter, sample for sample. Between grid points the
//! drive is interpolated by cubic Catmull–Rom (the sea is band-limited far below the internal
//! rate: at 1 kHz the interpolation error of a 10 Hz component is 4·10⁻⁷).

use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::fir::{ChannelFilters, OutputScratch, Plans};
use super::Excitation;
use crate::model::nonlinear::forcing::wave_transfer;
use crate::model::nonlinear::plant::drive;
use crate::model::nonlinear::{checked_step, step_for_rate, Drive, Integrator, Plant};
use crate::model::{Input, Model, ModelError, Output};

/// The random sea (and seal flutter) as a drive, streamed block by block.
pub struct SeaDrive {
    plans: Plans,
    /// Per drive channel: its filters and the inputs they act on (a channel that an input does
    /// not reach, e.g. a wave channel for the flutter, has no filter for it: less memory).
    filters: Vec<(ChannelFilters, Vec<usize>)>,
    rngs: Vec<ChaCha8Rng>,
    bufs: Vec<Vec<f64>>,
    spectra: Vec<Vec<Complex64>>,
    fwd_scratch: Vec<Complex64>,
    work: Vec<f64>,
    scratch: Vec<OutputScratch>,
    /// The input spectra one channel's filters act on (moved in and out, no copy).
    picked: Vec<Vec<Complex64>>,
    /// Per drive channel: the previous and the current block (2N samples).
    grid: Vec<Vec<f64>>,
    /// Global grid index of `grid[c][0]`.
    base: i64,
    fs: f64,
    /// Time of grid index 0 [s].
    t0: f64,
}

impl SeaDrive {
    /// The drive of `inputs` (the sea and the flutter of the craft's `[synth]`) on `plant`, with
    /// ζ also at `extra_x`, for `seed`, on a grid of `fs` Hz with impulse responses of `taps`
    /// samples. Grid time starts at −taps/fs (the linear synthesis' warm-up block).
    pub fn new(
        model: &Model,
        plant: &Plant,
        inputs: &[Excitation],
        extra_x: &[f64],
        seed: u64,
        fs: f64,
        taps: usize,
    ) -> SeaDrive {
        let plans = Plans::new(taps);
        let n = taps;
        let n_drive = plant.n_drive(extra_x.len());
        let f: Vec<f64> = (1..=n / 2).map(|k| k as f64 * fs / n as f64).collect();
        // Per input, per frequency: the drive channels' transfer functions (empty for flutter).
        let wave: Vec<Vec<Vec<Complex64>>> = inputs
            .iter()
            .map(|(input, _)| {
                if input.is_wave() {
                    f.iter()
                        .map(|&fk| wave_transfer(model, plant, extra_x, fk, *input))
                        .collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        let filters = (0..n_drive)
            .map(|c| {
                let mut h = Vec::new();
                let mut used = Vec::new();
                for (i, (input, s)) in inputs.iter().enumerate() {
                    let mut g = vec![Complex64::new(0.0, 0.0); n / 2 + 1];
                    for (k, &fk) in f.iter().enumerate() {
                        let t = match input {
                            Input::Wave | Input::WaveFrom(_) => wave[i][k][c],
                            Input::Leak(e) if c == drive::FLUTTER + e => Complex64::new(1.0, 0.0),
                            Input::Leak(_) => Complex64::new(0.0, 0.0),
                        };
                        g[k + 1] = t * (s(fk) * fs / 2.0).sqrt();
                    }
                    if g.iter().any(|v| v.norm() > 0.0) {
                        h.push(plans.design(&g));
                        used.push(i);
                    }
                }
                (ChannelFilters { h }, used)
            })
            .collect();
        let master = |stream: u64| {
            let mut r = ChaCha8Rng::seed_from_u64(seed);
            r.set_stream(stream);
            r
        };
        let mut rngs: Vec<ChaCha8Rng> = (0..inputs.len()).map(|i| master(i as u64)).collect();
        let mut bufs: Vec<Vec<f64>> = vec![vec![0.0; 2 * n]; inputs.len()];
        for (b, r) in bufs.iter_mut().zip(rngs.iter_mut()) {
            for v in b[n..].iter_mut() {
                *v = r.sample(StandardNormal);
            }
        }
        let scratch = (0..n_drive).map(|_| OutputScratch::new(&plans)).collect();
        let mut d = SeaDrive {
            spectra: vec![vec![Complex64::new(0.0, 0.0); n + 1]; inputs.len()],
            fwd_scratch: vec![Complex64::new(0.0, 0.0); plans.forward_scratch_len()],
            work: vec![0.0; 2 * n],
            picked: Vec::with_capacity(inputs.len()),
            grid: vec![vec![0.0; 2 * n]; n_drive],
            base: -2 * (n as i64),
            fs,
            t0: -(n as f64) / fs,
            plans,
            filters,
            rngs,
            bufs,
            scratch,
        };
        d.advance(); // the first block: grid indices 0 … N−1
        d
    }

    /// The time the drive starts at [s] (−taps/fs).
    pub fn start_s(&self) -> f64 {
        self.t0
    }

    /// Filters the next block of noise into the current half of the grid.
    fn advance(&mut self) {
        let n = self.plans.n;
        for ((b, r), s) in self
            .bufs
            .iter_mut()
            .zip(self.rngs.iter_mut())
            .zip(self.spectra.iter_mut())
        {
            b.copy_within(n.., 0);
            for v in b[n..].iter_mut() {
                *v = r.sample(StandardNormal);
            }
            self.work.copy_from_slice(b);
            self.plans.forward(&mut self.work, s, &mut self.fwd_scratch);
        }
        for ((g, (f, used)), w) in self
            .grid
            .iter_mut()
            .zip(&self.filters)
            .zip(self.scratch.iter_mut())
        {
            g.copy_within(n.., 0);
            if used.is_empty() {
                g[n..].iter_mut().for_each(|v| *v = 0.0);
            } else {
                self.picked.clear();
                self.picked
                    .extend(used.iter().map(|&i| std::mem::take(&mut self.spectra[i])));
                self.plans.output(f, &self.picked, w, &mut g[n..]);
                for (&i, v) in used.iter().zip(self.picked.drain(..)) {
                    self.spectra[i] = v;
                }
            }
        }
        self.base += n as i64;
    }
}

impl Drive for SeaDrive {
    fn at(&mut self, t: f64, w: &mut [f64]) {
        let n = self.plans.n as i64;
        let u = (t - self.t0) * self.fs;
        let i = u.floor() as i64;
        let frac = u - i as f64;
        while i + 2 >= self.base + 2 * n {
            self.advance();
        }
        let at = |g: &[f64], j: i64| {
            let idx = (j - self.base).clamp(0, 2 * n - 1) as usize;
            g[idx]
        };
        for (wc, g) in w.iter_mut().zip(&self.grid) {
            let (p0, p1, p2, p3) = (at(g, i - 1), at(g, i), at(g, i + 1), at(g, i + 2));
            // Catmull–Rom
            let t = frac;
            *wc = p1
                + 0.5
                    * t
                    * (p2 - p0
                        + t * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3
                            + t * (3.0 * (p1 - p2) + p3 - p0)));
        }
    }
}

/// The integrated craft as a source of channel samples at a fixed rate.
pub struct TimeDomainSource<'a> {
    integrator: Integrator<'a>,
    drive: Box<dyn Drive + 'a>,
    outputs: Vec<Output>,
    steps_per_sample: usize,
}

/// The wave positions `outputs` ask for that are not the seals' (the drive carries ζ there).
pub fn extra_wave_positions(plant: &Plant, outputs: &[Output]) -> Vec<f64> {
    let short_crested = !plant.consts.headings.is_empty();
    let mut x: Vec<f64> = outputs
        .iter()
        .filter_map(|o| match o {
            // The drive's ζ at a seal is the beam average the seal sees; a wave probe on the
            // centre line differs from it in a short-crested sea.
            Output::Wave { x } if !plant.consts.x_seal.contains(x) || short_crested => Some(*x),
            _ => None,
        })
        .collect();
    x.dedup();
    x
}

impl<'a> TimeDomainSource<'a> {
    /// Samples `outputs` every 1/`fs` s from time `t0`, integrating `plant` from rest under
    /// `drive` with steps of at most `max_dt` s (default: [`checked_step`], an error for a
    /// craft too stiff to integrate); `extra_x` as given to the drive.
    pub fn new(
        plant: &'a Plant,
        drive: Box<dyn Drive + 'a>,
        outputs: Vec<Output>,
        extra_x: &[f64],
        fs: f64,
        t0: f64,
        max_dt: Option<f64>,
    ) -> Result<TimeDomainSource<'a>, ModelError> {
        let max = match max_dt {
            Some(dt) => dt,
            None => checked_step(plant)?,
        };
        let (dt, steps) = step_for_rate(fs, max);
        Ok(TimeDomainSource {
            integrator: Integrator::new(plant, plant.rest(), t0, dt, extra_x),
            drive,
            outputs,
            steps_per_sample: steps,
        })
    }

    /// The integration step [s].
    pub fn step_s(&self) -> f64 {
        self.integrator.step_s()
    }

    /// Fills `out[c][i]` with output c at the next `out[0].len()` sample times.
    pub fn fill(&mut self, out: &mut [Vec<f64>]) -> Result<(), ModelError> {
        let n = out.first().map_or(0, Vec::len);
        for i in 0..n {
            for (col, o) in out.iter_mut().zip(&self.outputs) {
                col[i] = self.integrator.output(self.drive.as_mut(), o);
            }
            for _ in 0..self.steps_per_sample {
                self.integrator.step(self.drive.as_mut())?;
            }
        }
        Ok(())
    }

    /// Integrates without recording until `t` [s].
    pub fn skip_to(&mut self, t: f64) -> Result<(), ModelError> {
        let dt = self.integrator.step_s();
        while self.integrator.time() < t - 0.5 * dt {
            self.integrator.step(self.drive.as_mut())?;
        }
        Ok(())
    }
}

/// The time domain against the describing functions at one sea: std of the uniform pressure
/// p0 μ_0 and rms of each seal's relative gap, from each model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Linearised {
    /// H_s [m].
    pub hs_m: f64,
    /// std of the uniform pressure, time domain [Pa].
    pub std_pu_td_pa: f64,
    /// std of the uniform pressure, describing functions (frequency domain) [Pa].
    pub std_pu_df_pa: f64,
    /// rms of the relative gap z_e − mean, time domain (stern, bow) [m].
    pub sigma_td_m: [f64; 2],
    /// σ_e of the converged describing functions (stern, bow) [m].
    pub sigma_df_m: [f64; 2],
}

/// Runs the time-domain model of `craft` at `cond` under the sea alone (no flutter) for
/// `duration_s` after the warm-up, and compares it with the describing-function model of the
/// same sea (the frequency-domain model converged as `simulate` does).
///
/// What it finds (1800 s per sea, seeds 1–3; `tests/library/time_domain.rs`): the gap rms agree within
/// 2 % at every H_s. The std of p_u, time domain over describing functions, is 1.00 ± 0.01 at
/// H_s 0.1 m for both reference crafts, and at 1.5 m 0.85 (bag) and 0.98 (panel): the thesis's
/// over-prediction. The panel's path between differs: 1.04–1.05 at 0.5 m. Its stern panel is
/// immersed 0.10 m, so at moderate seas the stern gap opens only in short bursts on the wave
/// crests (P(open) ≈ 0.2). Our reading: the describing function keeps the part of that leakage correlated
/// with the gap (gain b·P(open)) and drops the rest, which in the time domain is an extra
/// source of cushion flow, so the time domain has more variance. Once both seals cross zero a
/// large share of the time, the over-prediction the thesis reports takes over. The bag craft's
/// stern gap is open in calm water (+0.03 m), so it is in and out of the water from low seas on.
/// A record of T s scatters the std by about 1/√(4BT) with B ≈ 1.5 Hz: 1 % at 1800 s, 2.4 % at
/// 300 s.
pub fn against_describing_functions(
    craft: &crate::craft::Craft,
    cond: &crate::model::Condition,
    duration_s: f64,
    seed: u64,
) -> Result<Linearised, ModelError> {
    use crate::model::nonlinear::plant::MU;
    let mut craft = craft.clone();
    craft.synth.flutter_area_rms = [0.0, 0.0];
    let model = Model::new(&craft, cond);
    let lin = model.linearise(&craft.solver, None)?;
    // the describing functions' std of p0 μ_0 over the solver grid
    let f = crate::model::df_grid(&craft.solver);
    let raos = model.sea_raos(&model.freeze(&lin), &f)?;
    let mut s = vec![0.0; f.len()];
    for rao in &raos {
        for ((v, x), &fk) in s.iter_mut().zip(&rao.states).zip(&f) {
            *v += (x[crate::model::system::MU0] * model.consts.p0).norm_sqr()
                * model.sea_spectrum(rao.input, fk);
        }
    }
    let std_pu_df_pa = crate::model::quadrature::trapezoid(&f, &s).sqrt();
    let plant = Plant::new(&craft, &model, &lin)?;
    let inputs = crate::model::excitation::excitations(&model, &craft.synth);
    let fs = craft.synth.internal_rate_hz;
    let mut drive = SeaDrive::new(&model, &plant, &inputs, &[], seed, fs, super::FIR_TAPS);
    let (dt, _) = step_for_rate(fs, checked_step(&plant)?);
    let mut it = Integrator::new(&plant, plant.rest(), drive.start_s(), dt, &[]);
    while it.time() < -0.5 * dt {
        it.step(&mut drive)?;
    }
    let (mut pu, mut gap) = (Welford::default(), [Welford::default(), Welford::default()]);
    while it.time() < duration_s {
        let flows = it.refresh(&mut drive);
        pu.push(plant.consts.p0 * it.state()[MU]);
        for (g, z) in gap.iter_mut().zip(flows.gap) {
            g.push(z);
        }
        it.step(&mut drive)?;
    }
    Ok(Linearised {
        hs_m: cond.sea.hs,
        std_pu_td_pa: pu.std(),
        std_pu_df_pa,
        sigma_td_m: [gap[0].std(), gap[1].std()],
        sigma_df_m: lin.sigma,
    })
}

/// Running mean and variance (Welford).
#[derive(Debug, Clone, Copy, Default)]
struct Welford {
    n: f64,
    mean: f64,
    m2: f64,
}

impl Welford {
    fn push(&mut self, x: f64) {
        self.n += 1.0;
        let d = x - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (x - self.mean);
    }

    fn std(&self) -> f64 {
        (self.m2 / self.n.max(1.0)).sqrt()
    }
}
