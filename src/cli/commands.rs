//! What each command prints and its exit code: the library's option structs built from the
//! arguments, the command run, its outcome shown (one function per command; `main.rs` only
//! dispatches).

use std::path::PathBuf;
use std::process::ExitCode;

use cobble::app::simulate::SimulateOptions;
use cobble::app::{self, spectra::Estimator, Error};
use cobble::ingest::{ReadAs, TrialRef};

use super::args::*;

/// `cobble info`: the trial summary on stdout.
pub fn info(a: InfoArgs) -> Result<ExitCode, Error> {
    let InfoArgs {
        trial,
        fs,
        group,
        gaps,
    } = a;
    let how = ReadAs {
        fs_hz: fs,
        group,
        gaps,
    };
    print!("{}", app::info::run(&TrialRef::parse(&trial), &how)?);
    Ok(ExitCode::SUCCESS)
}

/// `cobble spectra`: the table, and a JSON summary on stdout with `--json`.
pub fn spectra(a: SpectraArgs) -> Result<ExitCode, Error> {
    let opts = app::spectra::SpectraOptions {
        trial: TrialRef::parse(&a.trial),
        read: ReadAs {
            fs_hz: a.fs,
            group: a.group,
            gaps: a.gaps,
        },
        channels: a.channels,
        pairs: a.pairs,
        estimator: Estimator {
            window: a.window,
            nperseg: a.nperseg,
            segment_s: a.segment_s,
            noverlap: a.noverlap,
            nfft: a.nfft,
            detrend: a.detrend,
            scaling: a.scaling,
            average: a.average,
        },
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
    if !summary.gaps.is_empty() {
        let e = &summary.estimator;
        eprintln!(
            "split at {} gap(s): {} segments from {} of {} runs, {:.3} s of {:.3} s recorded used",
            summary.gaps.len(),
            e.n_segments,
            e.runs_used,
            summary.gaps.len() + 1,
            e.duration_used_s,
            summary.duration_s
        );
    }
    if let Some(t) = a.segment_s {
        let e = &summary.estimator;
        eprintln!(
            "--segment-s {t}: nperseg {} at {} Hz ({} s, df {} Hz)",
            e.nperseg,
            summary.fs_hz,
            e.nperseg as f64 / summary.fs_hz,
            e.df_hz
        );
    }
    if a.json {
        let text =
            serde_json::to_string_pretty(&summary).map_err(|e| Error::Internal(e.to_string()))?;
        println!("{text}");
    } else {
        eprintln!("wrote {} rows to {}", summary.rows, summary.out);
    }
    Ok(ExitCode::SUCCESS)
}

/// `cobble simulate`.
pub fn simulate(a: SimulateArgs) -> Result<ExitCode, Error> {
    if a.time_domain {
        let msg = app::synth::time_domain(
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
        eprintln!("{msg}");
        return Ok(ExitCode::SUCCESS);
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
    let (lin, rows) = app::simulate::run(&opts)?;
    eprintln!(
        "wrote {rows} rows to {}; describing functions converged in {} iterations (sigma stern {:.4} m, bow {:.4} m)",
        a.out.display(),
        lin.iterations,
        lin.sigma[0],
        lin.sigma[1]
    );
    Ok(ExitCode::SUCCESS)
}

/// `cobble figures linearisation`.
pub fn linearisation(
    craft: Vec<PathBuf>,
    duration_s: f64,
    out: PathBuf,
) -> Result<ExitCode, Error> {
    let o = app::figures::linearisation(&craft, duration_s, &out)?;
    for (name, rows) in &o.crafts {
        let ratios: Vec<String> = rows
            .iter()
            .map(|r| format!("{} m: {:.3}", r.hs_m, r.std_pu_td_pa / r.std_pu_df_pa))
            .collect();
        eprintln!(
            "{name}: std of the uniform pressure, time domain / describing functions: {}",
            ratios.join(", ")
        );
    }
    eprintln!(
        "wrote linearisation.csv and linearisation.png/.svg to {}",
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `cobble figures chapter2`: exit 3 when figures were skipped.
pub fn chapter2(manifest: PathBuf, out: PathBuf) -> Result<ExitCode, Error> {
    let o = app::figures::chapter2(&manifest, &out)?;
    eprintln!(
        "drew {} figures (PNG and SVG) and README.md in {}",
        o.drawn.len(),
        out.display()
    );
    for s in &o.surprises {
        eprintln!("cobble: warning: claim not as catalogued: {s}");
    }
    if !o.skipped.is_empty() {
        for (id, why) in &o.skipped {
            eprintln!(
                "cobble: skipped {id}: {}",
                cobble::text::escape_controls(why)
            );
        }
        eprintln!(
            "cobble: {} figure(s) skipped: {}",
            o.skipped.len(),
            o.skipped
                .iter()
                .map(|s| s.0.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}

/// What `cobble figures overlay` was given.
pub struct OverlayArgs {
    pub trial: String,
    pub craft: PathBuf,
    pub params: Option<PathBuf>,
    pub fmax: f64,
    pub conditions: cobble::model::trial_condition::Overrides,
    pub kind: app::figures::OverlayKind,
    pub log: bool,
    pub out: PathBuf,
}

/// `cobble figures overlay`.
pub fn overlay(a: OverlayArgs) -> Result<ExitCode, Error> {
    let OverlayArgs {
        trial,
        craft,
        params,
        fmax,
        conditions,
        kind,
        log,
        out,
    } = a;
    let files = app::figures::overlay(&app::figures::OverlayOptions {
        trial: TrialRef::parse(&trial),
        craft,
        params,
        conditions,
        fit_condition: None,
        kind,
        log,
        x_max: fmax,
        out: out.clone(),
    })?;
    eprintln!(
        "drew {} overlay files in {}",
        2 * files.len(),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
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
    })?;
    eprint!("{done}");
    Ok(ExitCode::from(done.exit_code()))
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
        })?,
        (None, None) => {
            return Err(Error::Usage(
                "report needs a MANIFEST.toml, or --merge DIR…".into(),
            ))
        }
    };
    eprint!("{o}");
    Ok(ExitCode::from(o.exit_code()))
}

/// `cobble synth`.
pub fn synth(a: SynthArgs) -> Result<ExitCode, Error> {
    let msg = app::synth::run(&app::synth::SynthOptions {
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
    eprintln!("{msg}");
    Ok(ExitCode::SUCCESS)
}

/// `cobble limit-cycles`: exit 3 when values failed.
pub fn limit_cycles(a: super::design::LimitCycleArgs) -> Result<ExitCode, Error> {
    let out = app::limit_cycles::run(&a.into())?;
    eprint!("{}", out.summary);
    Ok(failures("values", &out.failed))
}

/// Lists the points of a study that failed on stderr: exit 3 when there are any.
fn failures(what: &str, failed: &[(impl std::fmt::Display, String)]) -> ExitCode {
    if failed.is_empty() {
        return ExitCode::SUCCESS;
    }
    eprintln!("cobble: {} {what} failed:", failed.len());
    for (at, why) in failed {
        eprintln!("  {at}: {why}");
    }
    ExitCode::from(3)
}

/// `cobble sweep`: exit 3 when grid points failed.
pub fn sweep(a: super::design::SweepArgs) -> Result<ExitCode, Error> {
    let out = app::sweep::run(&a.into())?;
    eprint!("{}", out.summary);
    Ok(failures("grid points", &out.failed))
}

/// `cobble rcs optimise`: the optimum on stdout.
pub fn rcs_optimise(a: super::design::OptimiseArgs) -> Result<ExitCode, Error> {
    let out = app::rcs::run(&a.into())?;
    print!("{}", out.summary);
    Ok(ExitCode::SUCCESS)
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
    } = a;
    if let Some(t) = trial {
        let out = app::modes::measured(&app::modes::MeasuredOptions {
            trial: TrialRef::parse(&t),
            craft,
            condition: condition.into_args(),
            diagram,
            fmax_hz: fmax,
        })?;
        if json {
            let t =
                serde_json::to_string_pretty(&out).map_err(|e| Error::Internal(e.to_string()))?;
            println!("{t}");
        } else {
            print!("{out}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    let craft = craft.expect("clap requires --craft without --trial");
    let (text, roots) = app::simulate::modes(&craft, &condition.into_args(), fmax)?;
    if json {
        let t = serde_json::to_string_pretty(&roots).map_err(|e| Error::Internal(e.to_string()))?;
        println!("{t}");
    } else {
        print!("{text}");
    }
    Ok(ExitCode::SUCCESS)
}
