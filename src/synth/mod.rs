//! Synthetic trial logs: the model as its own test double (MODEL.md; issue 4).
//!
//! 1. Inputs: the sea (a Gaussian process with the encounter wave spectrum) and, independent of
//!    it, broadband leakage-area variation at each seal ("seal flutter", `[synth]` of the craft
//!    file), so that coherence between channels falls below 1 where the physics says it should.
//! 2. Channels: every channel of the channel map through the model's complex transfer functions
//!    for every input, jointly, by FFT (overlap-save) filtering of seeded white noise on an
//!    internal time grid of at least 1 kHz ([`fir`]).
//! 3. Recording chain ([`chain`]): each channel's analog prefilter simulated in the time domain at
//!    the internal rate, sampled at the recorder's rate without further filtering (aliasing as
//!    in the real chain), then sensor noise and A/D quantisation.
//! 4. Output: streamed block by block to a CSV, Parquet or MCAP log with metadata (craft, speed,
//!    sea, seed, true parameters); pressures in mmWc as the thesis plots them.
//!
//! Same seed, same bytes: every random stream is a ChaCha8 stream of the seed.

pub mod chain;
pub mod expected;
pub mod fir;
pub mod nonlinear;

use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

use crate::craft::Craft;
use crate::ingest::sink::{self, LogHeader, SinkChannel};
use crate::model::excitation::excitations;
pub use crate::model::excitation::Excitation;
use crate::model::spectra::ModelChannel;
use crate::model::{Condition, Linearisation, Model, ModelError, Output};
use crate::trial::{Metadata, PrefilterSpec, SealType};
use crate::units::{Quantity, Unit};

use chain::{Adc, DiscreteFilter};
use fir::{ChannelFilters, OutputScratch, Plans};

/// Design length of the impulse responses at the internal rate (16.4 s at 1 kHz).
pub const FIR_TAPS: usize = 16384;

/// Which model makes the true signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// The frequency-domain model: every channel filtered from the noise by its transfer
    /// functions (the default).
    #[default]
    Linear,
    /// The nonlinear time-domain model driven by the same noise ([`nonlinear`]).
    Nonlinear,
}

const ENGINES: &[(&str, Engine)] = &[("linear", Engine::Linear), ("nonlinear", Engine::Nonlinear)];

crate::choice_names!(Engine, ENGINES);

/// What to synthesise.
#[derive(Debug, Clone)]
pub struct SynthSpec {
    /// The engine.
    pub engine: Engine,
    /// Largest time-domain step [s] (nonlinear engine; default from the fastest mode).
    pub max_dt_s: Option<f64>,
    /// The craft (with any `--set` changes applied).
    pub craft: Craft,
    /// Speed and sea.
    pub condition: Condition,
    /// Channels to record.
    pub channels: Vec<ModelChannel>,
    /// Duration [s].
    pub duration_s: f64,
    /// Seed of every random stream.
    pub seed: u64,
    /// Extra metadata (true parameters and the like), written as `key: value`.
    pub extra: Vec<(String, String)>,
    /// Trial name for the metadata.
    pub name: Option<String>,
}

/// The unit a channel is written in: pressures mmWc as the thesis plots them, otherwise SI.
pub fn log_unit(q: Quantity) -> Unit {
    match q {
        Quantity::Pressure => Unit::MmWc,
        Quantity::Acceleration => Unit::MPerS2,
        Quantity::Length => Unit::M,
        Quantity::Angle => Unit::Rad,
        Quantity::Time => Unit::S,
        Quantity::Dimensionless => Unit::One,
    }
}

/// The converged model and linearisation for `spec`.
pub fn linearised(spec: &SynthSpec) -> Result<(Model, Linearisation), ModelError> {
    let model = Model::new(&spec.craft, &spec.condition);
    let lin = model.linearise(&spec.craft.solver, None)?;
    Ok((model, lin))
}

struct ChannelState {
    filters: Option<ChannelFilters>,
    analog: Option<DiscreteFilter>,
    adc: Adc,
    noise: f64,
    rng: ChaCha8Rng,
    work: OutputScratch,
    internal: Vec<f64>,
    out: Vec<f64>,
}

/// Errors of synthesis.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The model cannot be evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The output cannot be written.
    #[error(transparent)]
    Write(#[from] crate::atomic::WriteError),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
}

/// Synthesises the trial and streams it to `path`; returns the linearisation used.
pub fn synthesise(spec: &SynthSpec, path: &std::path::Path) -> Result<Linearisation, SynthError> {
    let craft = &spec.craft;
    let set = &craft.synth;
    let fs_int = set.internal_rate_hz;
    let fs_out = craft.prefilter.sample_rate_hz;
    let dec = (fs_int / fs_out).round() as usize;
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0) {
        return Err(SynthError::Settings(format!(
            "duration {} s: expected a positive duration",
            spec.duration_s
        )));
    }
    let n_out = (spec.duration_s * fs_out).round() as usize;
    at_least_two(spec.duration_s, fs_out, n_out)?;
    let (model, lin) = linearised(spec)?;
    let fz = model.freeze(&lin);

    let inputs = excitations(&model, set);
    if inputs.is_empty() {
        return Err(SynthError::Settings(
            "nothing excites the craft: Hs = 0 and no seal flutter ([synth] flutter_area_rms)"
                .into(),
        ));
    }

    // Filter design on the N-point grid.
    let plans = Plans::new(FIR_TAPS);
    let n = FIR_TAPS;
    let f: Vec<f64> = (1..=n / 2).map(|k| k as f64 * fs_int / n as f64).collect();
    let mut designs: Vec<Vec<Vec<Complex64>>> = vec![Vec::new(); spec.channels.len()];
    for (input, s) in inputs.iter().filter(|_| spec.engine == Engine::Linear) {
        let rao = model.response(&fz, &f, *input)?;
        for (c, ch) in spec.channels.iter().enumerate() {
            let h = model.transfer(&rao, &ch.output);
            let mut g = vec![Complex64::new(0.0, 0.0); n / 2 + 1];
            for (k, (&fk, hk)) in f.iter().zip(&h).enumerate() {
                g[k + 1] = hk * (s(fk) * fs_int / 2.0).sqrt();
            }
            designs[c].push(plans.design(&g));
        }
    }

    // Channel states.
    let master = |stream: u64| {
        let mut r = ChaCha8Rng::seed_from_u64(spec.seed);
        r.set_stream(stream);
        r
    };
    let mut states: Vec<ChannelState> = spec
        .channels
        .iter()
        .zip(designs)
        .enumerate()
        .map(|(c, (ch, h))| {
            let q = ch.output.quantity();
            let (noise, adc) = match q {
                Quantity::Pressure => (
                    set.noise_pressure_pa,
                    Adc::new(
                        set.adc_bits,
                        set.range_pressure_mmwc,
                        crate::units::PA_PER_MMWC,
                    ),
                ),
                Quantity::Acceleration => (
                    set.noise_acceleration,
                    Adc::new(set.adc_bits, set.range_acceleration, 1.0),
                ),
                _ => (0.0, Adc::new(set.adc_bits, 16.0, 1.0)),
            };
            ChannelState {
                filters: (spec.engine == Engine::Linear).then_some(ChannelFilters { h }),
                analog: DiscreteFilter::new(ch.prefilter.as_ref(), 1.0 / fs_int),
                adc,
                noise,
                rng: master(1000 + c as u64),
                work: OutputScratch::new(&plans),
                internal: vec![0.0; n],
                out: Vec::with_capacity(n / dec + 2),
            }
        })
        .collect();

    let header = log_header(spec, &model, fs_out, log_unit, set.adc_bits <= 24);
    let plant = match spec.engine {
        Engine::Nonlinear => Some(crate::model::nonlinear::Plant::new(craft, &model, &lin)?),
        Engine::Linear => None,
    };
    let outputs: Vec<Output> = spec.channels.iter().map(|c| c.output).collect();
    let mut source = match &plant {
        Some(p) => {
            let extra = nonlinear::extra_wave_positions(p, &outputs);
            let drive = nonlinear::SeaDrive::new(&model, p, &inputs, &extra, spec.seed, fs_int, n);
            let t0 = drive.start_s();
            Some(nonlinear::TimeDomainSource::new(
                p,
                Box::new(drive),
                outputs.clone(),
                &extra,
                fs_int,
                t0,
                spec.max_dt_s,
            )?)
        }
        None => None,
    };
    let mut td_bufs: Vec<Vec<f64>> = vec![vec![0.0; n]; spec.channels.len()];
    let mut out = sink::create(path, &header)?;

    // White-noise inputs, overlap-save buffers [previous N | new N].
    let mut rngs: Vec<ChaCha8Rng> = (0..inputs.len()).map(|i| master(i as u64)).collect();
    let mut bufs: Vec<Vec<f64>> = vec![vec![0.0; 2 * n]; inputs.len()];
    for (b, r) in bufs.iter_mut().zip(rngs.iter_mut()) {
        for v in b[n..].iter_mut() {
            *v = r.sample(StandardNormal);
        }
    }
    let mut spectra: Vec<Vec<Complex64>> =
        vec![vec![Complex64::new(0.0, 0.0); n + 1]; inputs.len()];
    let mut fwd_scratch = vec![Complex64::new(0.0, 0.0); plans.forward_scratch_len()];
    let mut work = vec![0.0; 2 * n];
    let mut written = 0usize;
    let mut phase = 0usize; // internal samples since the last recorded one, mod `dec`
    let mut warmup = true; // the first block primes the analog filters and is not recorded
    while written < n_out {
        if let Some(src) = source.as_mut() {
            src.fill(&mut td_bufs)?;
            for (st, b) in states.iter_mut().zip(td_bufs.iter_mut()) {
                std::mem::swap(&mut st.internal, b);
            }
        } else {
            for ((b, r), s) in bufs.iter_mut().zip(rngs.iter_mut()).zip(spectra.iter_mut()) {
                b.copy_within(n.., 0);
                for v in b[n..].iter_mut() {
                    *v = r.sample(StandardNormal);
                }
                work.copy_from_slice(b);
                plans.forward(&mut work, s, &mut fwd_scratch);
            }
        }
        let start_phase = phase;
        states.par_iter_mut().for_each(|st| {
            if let Some(f) = &st.filters {
                plans.output(f, &spectra, &mut st.work, &mut st.internal);
            }
            if let Some(a) = st.analog.as_mut() {
                a.run(&mut st.internal);
            }
            st.out.clear();
            let mut p = start_phase;
            for &v in &st.internal {
                if p == 0 {
                    let noisy = v + st.noise * st.rng.sample::<f64, _>(StandardNormal);
                    st.out.push(st.adc.convert(noisy));
                }
                p = (p + 1) % dec;
            }
        });
        phase = (start_phase + n) % dec;
        if warmup {
            warmup = false;
            continue;
        }
        let take = (n_out - written).min(states[0].out.len());
        let cols: Vec<&[f64]> = states.iter().map(|s| &s.out[..take]).collect();
        out.write_block(&cols)?;
        written += take;
    }
    out.finish()?;
    Ok(lin)
}

/// The header of a log of `spec`'s channels at `fs` Hz, each written in `unit(quantity)`.
fn log_header(
    spec: &SynthSpec,
    model: &Model,
    fs: f64,
    unit: fn(Quantity) -> Unit,
    float32: bool,
) -> LogHeader {
    LogHeader {
        metadata: metadata(spec, model),
        channels: spec
            .channels
            .iter()
            .map(|c| SinkChannel {
                name: c.name.clone(),
                unit: unit(c.output.quantity()),
                x_m: match c.output {
                    Output::Pressure { x } | Output::Acceleration { x } | Output::Wave { x } => {
                        Some(x)
                    }
                    _ => None,
                },
                prefilter: c.prefilter.as_ref().map(|b| PrefilterSpec {
                    order: b.order(),
                    cutoff_hz: b.cutoff_hz(),
                }),
            })
            .collect(),
        fs_hz: fs,
        t0_s: 0.0,
        float32,
    }
}

/// The SI unit of a quantity (true-signal logs).
pub fn si_unit(q: Quantity) -> Unit {
    match q {
        Quantity::Pressure => Unit::Pa,
        other => log_unit(other),
    }
}

/// What [`simulate_log`] did.
#[derive(Debug, Clone)]
pub struct TimeDomainRun {
    /// The frequency-domain linearisation whose mean gaps the run used.
    pub lin: Linearisation,
    /// The integration step [s].
    pub step_s: f64,
    /// Samples written per channel.
    pub samples: usize,
}

/// A log of `n` samples (`duration_s` at `fs` Hz) must have two: one sample has no rate.
fn at_least_two(duration_s: f64, fs: f64, n: usize) -> Result<(), SynthError> {
    if n < 2 {
        return Err(SynthError::Settings(format!(
            "--duration-s {duration_s} at {fs} Hz gives {n} samples; expected at least 2 (a longer duration or a higher rate)"
        )));
    }
    Ok(())
}

/// Integrates the nonlinear time-domain model of `spec` (the sea and flutter of its craft from
/// the seeded noise, after a warm-up of one impulse-response length) and streams the channels'
/// true signals, sampled at `fs` Hz without a recording chain, to `path` in SI units.
pub fn simulate_log(
    spec: &SynthSpec,
    fs: f64,
    path: &std::path::Path,
) -> Result<TimeDomainRun, SynthError> {
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0) {
        return Err(SynthError::Settings(format!(
            "duration {} s: expected a positive duration",
            spec.duration_s
        )));
    }
    let n_out = (spec.duration_s * fs).round() as usize;
    at_least_two(spec.duration_s, fs, n_out)?;
    let craft = &spec.craft;
    let fs_int = craft.synth.internal_rate_hz;
    let (model, lin) = linearised(spec)?;
    let plant = crate::model::nonlinear::Plant::new(craft, &model, &lin)?;
    let outputs: Vec<Output> = spec.channels.iter().map(|c| c.output).collect();
    let extra = nonlinear::extra_wave_positions(&plant, &outputs);
    let inputs = excitations(&model, &craft.synth);
    let drive =
        nonlinear::SeaDrive::new(&model, &plant, &inputs, &extra, spec.seed, fs_int, FIR_TAPS);
    let t0 = drive.start_s();
    let mut src = nonlinear::TimeDomainSource::new(
        &plant,
        Box::new(drive),
        outputs,
        &extra,
        fs,
        t0,
        spec.max_dt_s,
    )?;
    src.skip_to(0.0)?;
    // true signals: no recording chain, so no prefilter to declare
    let mut header = log_header(spec, &model, fs, si_unit, false);
    header.channels.iter_mut().for_each(|c| c.prefilter = None);
    let mut out = sink::create(path, &header)?;
    let block = 4096usize;
    let mut bufs: Vec<Vec<f64>> = vec![Vec::new(); spec.channels.len()];
    let mut written = 0;
    while written < n_out {
        let take = block.min(n_out - written);
        bufs.iter_mut().for_each(|b| b.resize(take, 0.0));
        src.fill(&mut bufs)?;
        let cols: Vec<&[f64]> = bufs.iter().map(Vec::as_slice).collect();
        out.write_block(&cols)?;
        written += take;
    }
    out.finish()?;
    Ok(TimeDomainRun {
        lin,
        step_s: src.step_s(),
        samples: n_out,
    })
}

fn metadata(spec: &SynthSpec, model: &Model) -> Metadata {
    let c = &spec.craft;
    let mut extra = std::collections::BTreeMap::new();
    extra.insert("synthetic".into(), "true".into());
    extra.insert("engine".into(), spec.engine.to_string());
    extra.insert("seed".into(), spec.seed.to_string());
    extra.insert("tp_s".into(), model.consts.sea.tp.to_string());
    extra.insert(
        "spectrum".into(),
        format!("{:?}", model.consts.sea.kind).to_lowercase(),
    );
    if c.sea.spreading_s > 0.0 {
        // a short-crested sea (MODEL.md §11.7): the cos^{2s} exponent of its spreading
        extra.insert("spreading_s".into(), c.sea.spreading_s.to_string());
    }
    for (k, v) in &spec.extra {
        extra.insert(k.clone(), v.clone());
    }
    Metadata {
        name: spec.name.clone(),
        craft: Some(c.name.clone()),
        seal_type: SealType::parse(&c.seal_type),
        speed_kn: Some(model.consts.encounter.u_mps / crate::sea::MPS_PER_KNOT),
        heading_deg: Some(0.0),
        hs_m: Some(model.consts.sea.hs),
        p0_pa: Some(model.consts.p0),
        date: None,
        notes: Some(format!(
            "synthetic trial made by cobble {} from the {} model (seed {})",
            env!("CARGO_PKG_VERSION"),
            match spec.engine {
                Engine::Linear => "frequency-domain",
                Engine::Nonlinear => "nonlinear time-domain",
            },
            spec.seed
        )),
        extra,
    }
}
