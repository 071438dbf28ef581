//! The commands behind the `cobble` binary, as library functions with plain option structs.
//! `src/main.rs` only parses arguments into these structs and maps [`Error::exit_code`].
//!
//! Exit codes: 0 success, 2 bad input or usage, 1 internal error; 3 for batches that went on
//! past failures (decided by the batch commands); [`EXIT_FIT_UNRELIABLE`] (4) for a fit that
//! wrote its files but whose verdict is not `ok`.

pub mod condition;
pub mod figures;
pub mod fit;
pub mod info;
pub mod limit_cycles;
pub mod modes;
pub mod rcs;
pub mod report;
pub mod simulate;
pub mod spectra;
pub mod sweep;
pub mod synth;

use crate::atomic::WriteError;
use crate::model::trial_condition::{Overrides, Source, TrialCondition};

/// The exit code of `cobble fit` when the fit ran and wrote its files but its verdict is not
/// `ok` ([`crate::fit::verdict`]): a gross misfit, a parameter at a bound, an interval outside
/// physics, a parameter not identifiable, or correlated parameters.
pub const EXIT_FIT_UNRELIABLE: u8 = 4;

/// The exit code of a batch that went on past failures (report trials, sweep points, study
/// values, skipped figures).
pub const EXIT_BATCH_FAILURES: u8 = 3;

/// What a command did, as its user reads it: `Display` is the summary the CLI prints (on stderr,
/// or on stdout for the commands whose printout is their output), `exit_code` the process's
/// status when the command ran to its end (errors map through [`Error::exit_code`]).
pub trait Outcome: std::fmt::Display {
    /// 0, [`EXIT_BATCH_FAILURES`] or [`EXIT_FIT_UNRELIABLE`].
    fn exit_code(&self) -> u8 {
        0
    }
}

/// The failed points of a batch, one per line under a count ("cobble: 2 grid points failed:").
pub fn write_failures(
    f: &mut std::fmt::Formatter<'_>,
    what: &str,
    failed: &[(impl std::fmt::Display, String)],
) -> std::fmt::Result {
    if failed.is_empty() {
        return Ok(());
    }
    writeln!(f, "cobble: {} {what} failed:", failed.len())?;
    for (at, why) in failed {
        writeln!(f, "  {at}: {why}")?;
    }
    Ok(())
}

/// [`EXIT_BATCH_FAILURES`] when anything failed, else 0.
pub fn batch_code<T>(failed: &[T]) -> u8 {
    if failed.is_empty() {
        0
    } else {
        EXIT_BATCH_FAILURES
    }
}
use crate::ingest::IngestError;
use crate::prefilter::CorrectionRefused;
use crate::spectral::SpectralError;

/// The craft at a trial's condition (the overrides, then the trial's metadata, then the craft
/// file: [`TrialCondition::of`]) and that condition with its sources. With `need_speed`, a speed
/// that would come from the craft file's default is an error naming the trial: the model
/// depends on it too much to guess.
pub fn craft_at_trial(
    craft: &crate::craft::Craft,
    trial: &crate::trial::Trial,
    overrides: &Overrides,
    need_speed: bool,
) -> Result<(crate::craft::Craft, TrialCondition), Error> {
    let cond = TrialCondition::of(craft, &trial.metadata, overrides);
    if need_speed && cond.speed_kn.source == Source::CraftDefault {
        return Err(Error::Usage(format!(
            "{}: no speed: the trial's metadata has no speed_kn and no --speed-kn was given (the craft file's {} kn would be a guess)",
            trial.source.display(),
            cond.speed_kn.value
        )));
    }
    let c = cond
        .apply(craft)
        .map_err(|e| Error::Usage(format!("{}: {e}", trial.source.display())))?;
    Ok((c, cond))
}

/// Every error a command can end with. The message is one line.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad log or manifest.
    #[error(transparent)]
    Ingest(#[from] IngestError),
    /// Spectral settings that do not fit the data.
    #[error(transparent)]
    Spectral(#[from] SpectralError),
    /// A prefilter correction asked for where it is unsafe.
    #[error(transparent)]
    Prefilter(#[from] CorrectionRefused),
    /// A bad craft file.
    #[error(transparent)]
    Craft(#[from] crate::craft::CraftError),
    /// The model cannot be evaluated for this input.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// The model cannot be evaluated for this craft file.
    #[error("{}: {source}", craft.display())]
    CraftModel {
        /// The craft file.
        craft: std::path::PathBuf,
        /// What the model said.
        source: crate::model::ModelError,
    },
    /// An argument that makes no sense.
    #[error("{0}")]
    Usage(String),
    /// An output that could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// An output target cobble refuses (it would replace an input or a user's file).
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A fit that cannot be set up.
    #[error(transparent)]
    Fit(#[from] crate::fit::FitError),
    /// A figure that could not be drawn.
    #[error(transparent)]
    Draw(#[from] crate::plot::DrawError),
    /// A bug: something cobble should have prevented.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// Names the craft file in a model error (other errors already name their file).
    pub fn in_craft(self, craft: &std::path::Path) -> Error {
        match self {
            Error::Model(source) => Error::CraftModel {
                craft: craft.to_path_buf(),
                source,
            },
            other => other,
        }
    }

    /// The process exit code for this error: 2 for bad input, usage or an output that cannot
    /// be written (a full disk, a read-only folder), 1 for bugs.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Ingest(_)
            | Error::Spectral(_)
            | Error::Prefilter(_)
            | Error::Usage(_)
            | Error::Output(_)
            | Error::Write(_)
            | Error::Craft(_) => 2,
            Error::Fit(crate::fit::FitError::Model(_)) => 1,
            Error::Fit(_) => 2,
            Error::Model(crate::model::ModelError::Singular { .. })
            | Error::CraftModel {
                source: crate::model::ModelError::Singular { .. },
                ..
            } => 1,
            Error::Model(_) | Error::CraftModel { .. } => 2,
            Error::Draw(_) | Error::Internal(_) => 1,
        }
    }
}

/// The weight check of a craft as loaded from the file at `path` ([`crate::craft::weight`]),
/// when it fails: one line naming the file, for the terminal and `fit.json`.
pub fn weight_warning(craft: &crate::craft::Craft, path: &std::path::Path) -> Option<String> {
    crate::craft::weight::WeightBalance::of(craft)
        .warning()
        .map(|w| format!("{}: {w}", path.display()))
}

/// The half-power band of the encounter wave spectrum (≥ 50 % of its peak) at the trial's speed
/// and sea, where the sea's own spectral shape can pass for a resonance,
/// when its metadata give both (Tp from its `tp_s`, else from the craft file's sea); none for
/// calm water or an unknown sea.
pub fn sea_band(
    trial: &crate::trial::Trial,
    craft: Option<&std::path::Path>,
) -> Option<(f64, f64)> {
    let md = &trial.metadata;
    let u = md.speed_kn? * crate::sea::MPS_PER_KNOT;
    let hs = md.hs_m.filter(|&h| h > 0.0)?;
    let craft = craft.and_then(|p| crate::craft::Craft::load(p).ok());
    let tp = md
        .extra
        .get("tp_s")
        .and_then(|v| v.trim().parse::<f64>().ok())
        .or(craft.as_ref().map(|c| c.sea.tp))
        .filter(|&t| t > 0.0)?;
    let (sea, g) = match &craft {
        Some(c) => (
            crate::craft::SeaState {
                hs,
                tp,
                ..c.sea.clone()
            },
            c.environment.g,
        ),
        None => (
            crate::craft::SeaState {
                spectrum: crate::craft::SpectrumKind::Pm,
                hs,
                tp,
                jonswap_gamma: 3.3,
                spreading_s: 0.0,
            },
            9.81,
        ),
    };
    let enc = crate::sea::Encounter { u_mps: u, g };
    enc.band_hz(&crate::sea::Spectrum::from_sea(&sea), 0.5)
}

/// The resonances of `craft` (its condition already written in) up to `f_max_hz` (damped), as
/// `cobble modes` computes them.
pub fn model_modes(
    craft: &crate::craft::Craft,
    source: String,
    f_max_hz: f64,
) -> Result<crate::report::ModelModes, String> {
    let model = crate::model::Model::new(craft, &crate::model::Condition::of_craft(craft));
    let lin = model
        .linearise(&craft.solver, None)
        .map_err(|e| e.to_string())?;
    Ok(crate::report::ModelModes {
        source,
        roots: crate::model::modes::resonances(&model, &model.freeze(&lin), f_max_hz),
    })
}

/// The first pass over a log read twice (the analyses that must know the record's length, rate
/// or moments before its first sample): every block validated and counted, nothing kept.
/// Returns the head (channels; the whole record's rate, start, gaps and metadata; no samples),
/// the samples per channel and each channel's moments.
pub fn scan(
    mut stream: crate::ingest::stream::TrialStream,
) -> Result<
    (
        crate::trial::Trial,
        usize,
        Vec<crate::spectral::stats::Moments>,
    ),
    IngestError,
> {
    use crate::spectral::stats::MomentsAcc;
    let mut acc = vec![MomentsAcc::default(); stream.head.channels.len()];
    while let Some(block) = stream.next_block()? {
        for (a, col) in acc.iter_mut().zip(&block.columns) {
            a.push(col);
        }
    }
    let (head, n) = stream.finish_head()?;
    Ok((head, n, acc.iter().map(MomentsAcc::moments).collect()))
}

/// The second pass over a log whose first pass ([`scan`]) counted `n` samples per channel:
/// each block to `each` (its columns, the index of its first sample in the record, the record
/// indices of the gaps it starts), then an error if the log now has another length (it changed
/// while it was read).
pub fn second_pass(
    mut stream: crate::ingest::stream::TrialStream,
    n: usize,
    mut each: impl FnMut(&[&[f64]], usize, &[usize]) -> Result<(), Error>,
) -> Result<(), Error> {
    while let Some(block) = stream.next_block()? {
        let cols: Vec<&[f64]> = block.columns.iter().map(Vec::as_slice).collect();
        let starts: Vec<usize> = block.gaps.iter().map(|g| g.index).collect();
        each(&cols, block.first, &starts)?;
    }
    let source = stream.head.source.clone();
    let (_, again) = stream.finish_head()?;
    if again != n {
        return Err(Error::Usage(format!(
            "{}: the log changed while it was read ({n} samples per channel, then {again})",
            source.display()
        )));
    }
    Ok(())
}
