//! `cobble synth`: a synthetic trial log from the model and the recording chain.

use std::path::PathBuf;

use crate::craft::{get_number, Craft};
use crate::ingest::TrialRef;
use crate::synth::{simulate_log, synthesise, Engine, SynthSpec};

use super::condition::{apply_sets, model_channels, ConditionArgs};
use super::Error;

/// What `cobble synth` is asked to do.
#[derive(Debug, Clone)]
pub struct SynthOptions {
    /// Craft file.
    pub craft: PathBuf,
    /// Condition overrides.
    pub condition: ConditionArgs,
    /// Duration [s].
    pub duration_s: f64,
    /// The random seed of the sea, the flutter and the sensor noise (same seed, same bytes).
    pub seed: u64,
    /// Craft parameters to change, `key.path = value`.
    pub set: Vec<(String, f64)>,
    /// Channels from this trial instead of the craft's sensors.
    pub channels_from: Option<TrialRef>,
    /// Trial name in the metadata.
    pub name: Option<String>,
    /// Output log (.csv, .parquet, .mcap).
    pub out: PathBuf,
    /// The model that makes the true signals.
    pub engine: Engine,
    /// Largest time-domain step [s] (nonlinear engine).
    pub max_dt_s: Option<f64>,
}

/// The longest record `synth` makes [s] (1000 h: streamed, so a bound on run time, not memory).
pub const MAX_DURATION_S: f64 = 3.6e6;
/// The most time-domain steps a given `--dt-s` may ask for (about three hours of RK4 steps).
pub const MAX_STEPS: f64 = 1e10;

/// The checked spec of `opts`: output extension, duration and step in range, craft loaded and
/// changed, condition and channels resolved.
fn spec_of(opts: &SynthOptions) -> Result<SynthSpec, Error> {
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.channels_from.iter().flat_map(TrialRef::input_paths));
    crate::output::check_file(
        &opts.out,
        &["csv", "tsv", "txt", "parquet", "pq", "mcap"],
        &inputs,
    )?;
    if !(opts.duration_s.is_finite() && opts.duration_s > 0.0 && opts.duration_s <= MAX_DURATION_S)
    {
        return Err(Error::Usage(format!(
            "--duration-s {}: expected a positive duration of at most {MAX_DURATION_S} s (1000 h)",
            opts.duration_s
        )));
    }
    if let Some(dt) = opts.max_dt_s {
        let min = crate::model::nonlinear::MIN_STEP_S;
        if !(dt.is_finite() && (min..=0.1).contains(&dt)) {
            return Err(Error::Usage(format!(
                "--dt-s {dt}: expected a time step from {min:e} to 0.1 s"
            )));
        }
        if opts.engine != Engine::Nonlinear {
            return Err(Error::Usage(format!(
                "--dt-s {dt}: the step of the nonlinear time-domain model; it applies with --engine nonlinear (or simulate --time-domain)"
            )));
        }
        if opts.duration_s / dt > MAX_STEPS {
            return Err(Error::Usage(format!(
                "--dt-s {dt} over --duration-s {} is {:.3e} steps; expected at most {MAX_STEPS:e} (a longer step or a shorter record)",
                opts.duration_s,
                opts.duration_s / dt
            )));
        }
    }
    let base = Craft::load(&opts.craft)?;
    let craft = apply_sets(&base, &opts.set)?;
    let condition = opts.condition.condition(&craft)?;
    let channels = model_channels(&craft, opts.channels_from.as_ref())?;
    let mut extra: Vec<(String, String)> = opts
        .set
        .iter()
        .map(|(k, _)| {
            (
                format!("truth.{k}"),
                get_number(&craft, k).map_or("?".into(), |v| v.to_string()),
            )
        })
        .collect();
    extra.push(("craft_file".into(), opts.craft.display().to_string()));
    Ok(SynthSpec {
        engine: opts.engine,
        max_dt_s: opts.max_dt_s,
        craft,
        condition,
        channels,
        duration_s: opts.duration_s,
        seed: opts.seed,
        extra,
        name: opts.name.clone(),
    })
}

fn synth_error(e: crate::synth::SynthError, craft: &std::path::Path) -> Error {
    match e {
        crate::synth::SynthError::Model(m) => Error::Model(m).in_craft(craft),
        crate::synth::SynthError::Write(w) => Error::Write(w),
        crate::synth::SynthError::Settings(s) => Error::Usage(s),
    }
}

/// What `cobble synth` (and `simulate --time-domain`) wrote: the log, its length and channels,
/// the engine and its state.
#[derive(Debug, Clone)]
pub struct SynthOutcome {
    /// The line for the terminal.
    pub summary: String,
}

impl SynthOutcome {
    fn wrote(summary: String) -> SynthOutcome {
        SynthOutcome { summary }
    }
}

impl std::fmt::Display for SynthOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{}", self.summary)
    }
}

impl super::Outcome for SynthOutcome {}

/// Runs `cobble simulate --time-domain`: the nonlinear model's true signals at `fs` Hz.
pub fn time_domain(opts: &SynthOptions, fs: f64) -> Result<SynthOutcome, Error> {
    if !(fs.is_finite() && fs > 0.0 && fs <= 1e5) {
        return Err(Error::Usage(format!(
            "--fs {fs}: expected a sample rate above 0 and at most 100000 Hz"
        )));
    }
    let spec = spec_of(opts)?;
    let run = simulate_log(&spec, fs, &opts.out).map_err(|e| synth_error(e, &opts.craft))?;
    Ok(SynthOutcome::wrote(format!(
        "wrote {} s of {} channels at {fs} Hz to {} (nonlinear time-domain model, RK4 step {:.3e} s; seal mean gaps from the describing functions: stern {:.4} m, bow {:.4} m)",
        opts.duration_s,
        spec.channels.len(),
        opts.out.display(),
        run.step_s,
        run.lin.z_m[0],
        run.lin.z_m[1]
    )))
}

/// Runs `cobble synth`.
pub fn run(opts: &SynthOptions) -> Result<SynthOutcome, Error> {
    let spec = spec_of(opts)?;
    let lin = synthesise(&spec, &opts.out).map_err(|e| synth_error(e, &opts.craft))?;
    Ok(SynthOutcome::wrote(format!(
        "wrote {} s of {} channels to {} ({} engine; describing functions: {} iterations, sigma stern {:.4} m, bow {:.4} m)",
        opts.duration_s,
        spec.channels.len(),
        opts.out.display(),
        opts.engine,
        lin.iterations,
        lin.sigma[0],
        lin.sigma[1]
    )))
}
