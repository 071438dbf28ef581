//! What each command prints and its exit code: the library's option structs built from the
//! arguments, the command run, its outcome shown (one function per command; `main.rs` only
//! dispatches).

use std::io::Write as _;
use std::process::ExitCode;

use cobble::app::simulate::SimulateOptions;
use cobble::app::{self, Error};
use cobble::ingest::TrialRef;

use super::args::*;

/// Prints `o` on stderr (a command whose output is its files) and gives its exit code. A closed
/// stderr is no reason to fail a command whose files are written.
fn shown(o: &impl app::Outcome) -> ExitCode {
    let _ = write!(std::io::stderr(), "{o}");
    ExitCode::from(o.exit_code())
}

/// Writes `text` on stdout. A reader that stopped reading (`cobble … | head`) ends the output
/// quietly, as it does for any Unix tool; any other failure (a full disk behind a redirection)
/// is an output that cannot be written (exit 2).
fn print_out(text: &str) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Error::Usage(format!(
            "cannot write to standard output: {e}"
        ))),
        _ => Ok(()),
    }
}

/// Prints the outcome `o` on stdout (a command whose printout is its output) and gives its exit
/// code.
fn printed(o: &impl app::Outcome) -> Result<ExitCode, Error> {
    print_out(&o.to_string())?;
    Ok(ExitCode::from(o.exit_code()))
}

/// `value` as pretty JSON on stdout.
fn print_json(value: &impl serde::Serialize) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Internal(e.to_string()))?;
    print_out(&format!("{text}\n"))
}

/// `cobble info`: the trial summary on stdout.
pub fn info(a: InfoArgs) -> Result<ExitCode, Error> {
    let InfoArgs { trial, read } = a;
    printed(&app::info::run(&TrialRef::parse(&trial), &read.read_as())?)
}

/// `cobble spectra`: the table, and a JSON summary on stdout with `--json`.
pub fn spectra(a: SpectraArgs) -> Result<ExitCode, Error> {
    let opts = app::spectra::SpectraOptions {
        trial: TrialRef::parse(&a.trial),
        read: a.read.read_as(),
        channels: a.channels,
        pairs: a.pairs,
        estimator: cobble::spectral::WelchConfig {
            // the trial's rate, set when the log is read
            fs_hz: f64::NAN,
            window: a.window,
            nperseg: a.nperseg,
            noverlap: a.noverlap,
            nfft: a.nfft,
            detrend: a.detrend,
            scaling: a.scaling,
            average: a.average,
        },
        segment_s: a.segment_s,
        correct_prefilter: a.correct_prefilter,
        correction_fraction: cobble::prefilter::DEFAULT_MAX_CORRECTION_FRACTION,
        fmax_hz: a.fmax,
        table: cobble::table::TableOptions {
            stats: a.stats,
            units: a.units,
        },
        out: a.out,
    };
    let summary = app::spectra::run(&opts)?;
    if a.json {
        print_json(&summary)?;
    }
    Ok(shown(&summary))
}

/// `cobble simulate`.
pub fn simulate(a: SimulateArgs) -> Result<ExitCode, Error> {
    if a.time_domain {
        let o = app::synth::time_domain(
            &app::synth::SynthOptions {
                craft: a.craft,
                condition: a.condition.into_args(),
                duration_s: a.duration_s,
                seed: a.seed,
                set: a.set,
                channels_from: a.trial.as_deref().map(TrialRef::parse),
                name: None,
                out: a.out,
                engine: cobble::synth::Engine::Nonlinear,
                max_dt_s: a.dt_s,
            },
            a.fs,
        )?;
        return Ok(shown(&o));
    }
    let like = a.like.is_some();
    let opts = SimulateOptions {
        craft: a.craft,
        channels_from: a.trial.or(a.like).as_deref().map(TrialRef::parse),
        condition: a.condition.into_args(),
        grid: (
            a.fmin,
            a.fmax.unwrap_or(if like { f64::INFINITY } else { 20.0 }),
            a.df,
        ),
        like_nperseg: like.then_some(a.nperseg),
        rao: a.rao,
        set: a.set,
        out: a.out.clone(),
    };
    Ok(shown(&app::simulate::run(&opts)?))
}

/// `cobble figures …`: the subcommand's outcome.
pub fn figures(f: FiguresCommand) -> Result<ExitCode, Error> {
    match f {
        FiguresCommand::Chapter2 { manifest, out } => {
            Ok(shown(&app::figures::chapter2(&manifest, &out)?))
        }
        FiguresCommand::Overlay {
            trial,
            craft,
            params,
            fmax,
            condition,
            kind,
            log,
            read,
            estimator,
            out,
        } => {
            let o = app::figures::overlay(&app::figures::OverlayOptions {
                trial: TrialRef::parse(&trial),
                craft,
                params,
                conditions: condition.into(),
                fit_condition: None,
                kind,
                log,
                x_max: fmax,
                read: read.read_as(),
                estimator: estimator.segmenting(),
                out,
            })?;
            Ok(shown(&o))
        }
        FiguresCommand::Linearisation {
            craft,
            duration_s,
            out,
        } => Ok(shown(&app::figures::linearisation(
            &craft, duration_s, &out,
        )?)),
    }
}

/// `cobble fit`: the estimates table on stderr.
pub fn fit(a: FitArgs) -> Result<ExitCode, Error> {
    if a.trials.len() > 1 && !a.joint {
        return Err(Error::Usage(format!(
            "{} trials given: fit one, or several together with --joint",
            a.trials.len()
        )));
    }
    let done = app::fit::run(&app::fit::FitOptions {
        trials: a.trials.iter().map(|t| TrialRef::parse(t)).collect(),
        craft: a.craft,
        free: a.free,
        bounds: a.bounds,
        objective: a.objective,
        band: a.band,
        pairs: a.pairs,
        starts: a.starts,
        conditions: a.condition.into(),
        sea: a.sea,
        validate: a.validate.iter().map(|t| TrialRef::parse(t)).collect(),
        out: a.out.clone(),
        read: a.read.read_as(),
        estimator: a.estimator.segmenting(),
    })?;
    Ok(shown(&done))
}

/// `cobble report`: exit 3 when trials failed.
pub fn report(a: ReportArgs) -> Result<ExitCode, Error> {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let o = match (a.merge, a.manifest) {
        (Some(parts), _) => app::report::merge::merge(&app::report::merge::MergeOptions {
            parts,
            out: a.out,
            jobs: a.jobs,
            command,
            lost: Vec::new(),
        })?,
        (None, Some(manifest)) => app::report::run(&app::report::ReportOptions {
            manifest,
            out: a.out,
            craft: a.craft,
            fit: a.fit,
            free: a.free,
            jobs: a.jobs,
            command,
            share: a
                .shard
                .map_or(app::report::Share::All, app::report::Share::Shard),
            quiet: false,
            select: a.select.selection(),
            estimator: a.estimator.segmenting(),
        })?,
        (None, None) => {
            return Err(Error::Usage(
                "report needs a MANIFEST.toml, or --merge DIR…".into(),
            ))
        }
    };
    Ok(shown(&o))
}

/// `cobble synth`.
pub fn synth(a: SynthArgs) -> Result<ExitCode, Error> {
    let o = app::synth::run(&app::synth::SynthOptions {
        craft: a.craft,
        condition: a.condition.into_args(),
        duration_s: a.duration_s,
        seed: a.seed,
        set: a.set,
        channels_from: a.trial.as_deref().map(TrialRef::parse),
        name: a.name,
        out: a.out,
        engine: a.engine,
        max_dt_s: a.dt_s,
    })?;
    Ok(shown(&o))
}

/// `cobble limit-cycles`: exit 3 when values failed.
pub fn limit_cycles(a: super::design::LimitCycleArgs) -> Result<ExitCode, Error> {
    Ok(shown(&app::limit_cycles::run(&a.into())?))
}

/// `cobble sweep`: exit 3 when grid points failed.
pub fn sweep(a: super::design::SweepArgs) -> Result<ExitCode, Error> {
    Ok(shown(&app::sweep::run(&a.into())?))
}

/// `cobble rcs optimise`: the optimum on stdout.
pub fn rcs_optimise(a: super::design::OptimiseArgs) -> Result<ExitCode, Error> {
    printed(&app::rcs::run(&a.into())?)
}

/// `cobble modes`: the roots on stdout, as a table or JSON.
pub fn modes(a: ModesArgs) -> Result<ExitCode, Error> {
    let ModesArgs {
        craft,
        trial,
        diagram,
        condition,
        fmax,
        json,
        read,
    } = a;
    if let Some(t) = trial {
        let o = app::modes::measured(&app::modes::MeasuredOptions {
            trial: TrialRef::parse(&t),
            craft,
            condition: condition.into_args(),
            diagram,
            fmax_hz: fmax,
            read: read.read_as(),
        })?;
        if json {
            print_json(&o)?;
            return Ok(ExitCode::from(app::Outcome::exit_code(&o)));
        }
        return printed(&o);
    }
    let craft = craft.expect("clap requires --craft without --trial");
    let o = app::simulate::modes(&craft, &condition.into_args(), fmax)?;
    if let Some(w) = &o.weight_warning {
        let _ = writeln!(std::io::stderr(), "cobble: warning: {w}");
    }
    if json {
        print_json(&o.roots)?;
        return Ok(ExitCode::from(app::Outcome::exit_code(&o)));
    }
    printed(&o)
}
