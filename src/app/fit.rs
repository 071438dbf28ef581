//! `cobble fit`: calibrate craft parameters to one trial, or jointly to several trials of one
//! craft (`--joint`), by relative transfer functions (`rtf`) or log auto-spectra (`psd`).

use std::path::{Path, PathBuf};

use crate::craft::{get_number, set_number, Craft};
use crate::fit::jackknife;
use crate::fit::noise::NoiseFloor;
use crate::fit::{
    expand_joint, fit, fit_with_sea, free_params, FitError, FitResult, FitTrial, FreeParam,
    Measured, Prediction, PsdData, RtfData, SeaEstimate,
};
use crate::ingest::TrialRef;
use crate::model::trial_condition::{Overrides, Source, Sourced, TrialCondition};
use crate::spectral::{BlockWelch, ChannelId, CrossSpectra, Pairs, SpectralError, Welch};

use super::craft_at_trial;
use super::figures::{draw_overlay, OverlayFigure, OverlayKind, OverlayOptions};
use super::Error;
use crate::model::channels::trial_channels;

/// The objective of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// Relative transfer functions (needs no wave data).
    Rtf,
    /// Log auto-spectra (sees the sea state).
    Psd,
}

const OBJECTIVES: &[(&str, Objective)] = &[("rtf", Objective::Rtf), ("psd", Objective::Psd)];

crate::choice_names!(Objective, OBJECTIVES);

/// What `cobble fit` is asked to do.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The trials (one, or several of one craft for a joint fit).
    pub trials: Vec<TrialRef>,
    /// The craft file (starting values, fixed parameters).
    pub craft: PathBuf,
    /// Free parameters by key path (`sea.*` ones are per trial in a joint fit); empty: the
    /// defaults of the craft's seal type ([`crate::fit::default_free`]).
    pub free: Vec<String>,
    /// Bounds overriding the defaults [v/2, 2v].
    pub bounds: Vec<(String, f64, f64)>,
    /// What is fitted: relative transfer functions (`rtf`) or auto-spectra (`psd`).
    pub objective: Objective,
    /// Fit band [Hz].
    pub band: (f64, f64),
    /// `rtf`: pairs (reference, channel), default every channel against `p_aft`; `psd`: the
    /// channels are the second of each pair, default every channel.
    pub pairs: Option<Vec<(String, String)>>,
    /// Number of starts (the craft's values first, then spread over the bounds).
    pub starts: usize,
    /// Speed and sea state ahead of the trials' metadata (which come ahead of the craft file).
    pub conditions: Overrides,
    /// `rtf`: estimate each trial's sea from its auto-spectra ([`crate::fit::sea`]) or hold it
    /// as given.
    pub sea: SeaMode,
    /// Held-out trials predicted with the fitted parameters ([`crate::fit::validate`]), at
    /// their own metadata's condition (the speed and sea options are the fitted trials').
    pub validate: Vec<TrialRef>,
    /// Output folder (fitted.toml, fit.json, overlay figures).
    pub out: PathBuf,
    /// How the logs are read (`--fs`, `--group`, `--gaps`, `--exclude`, `--rename`); channels
    /// the model has no output for are left out beside these, with a note.
    pub read: crate::ingest::ReadAs,
    /// The estimator of the fitted spectra (`--nperseg` or `--segment-s`, `--noverlap`,
    /// `--window`; cobble's defaults unless asked), at each trial's rate.
    pub estimator: crate::spectral::Segmenting,
}

impl FitOptions {
    /// Whether a free parameter is the sea state's level or period (`sea.hs`, `sea.tp`): the
    /// sea is then fitted, not estimated beside the fit. A free `sea.spreading_s` is not: the
    /// sub-fit still estimates H_s and T_p, at the spreading the fit is at.
    pub fn frees_sea(&self) -> bool {
        self.free.iter().any(|f| f == "sea.hs" || f == "sea.tp")
    }
}

/// How an `rtf` fit treats the sea state, which it is not free of (the describing functions
/// depend on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeaMode {
    /// A nuisance estimated from the auto-spectra, its uncertainty carried into the intervals
    /// (held where the condition is a stated calm, H_s = 0).
    Estimate,
    /// As given (option, trial metadata, craft file), taken as exact.
    Given,
}

const SEA_MODES: &[(&str, SeaMode)] = &[("estimate", SeaMode::Estimate), ("given", SeaMode::Given)];

crate::choice_names!(SeaMode, SEA_MODES);

/// The JSON written beside `fitted.toml`.
#[derive(Debug, serde::Serialize)]
struct FitReport<'a> {
    trials: Vec<String>,
    /// Each trial's speed and sea with where each value came from.
    conditions: Vec<TrialCondition>,
    /// The sea as estimated from each trial's auto-spectra (rtf with `--sea estimate`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    sea_estimates: Vec<SeaEstimate>,
    craft: String,
    objective: String,
    band_hz: (f64, f64),
    channels: Vec<String>,
    /// Per trial, the log's channels the model has no output for, left out of the fit.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    left_out: Vec<(String, Vec<String>)>,
    pairs: Vec<(String, String)>,
    /// Each trial's Welch settings in force (`--nperseg` or `--segment-s`, `--noverlap`,
    /// `--window` at its rate; cobble's defaults otherwise).
    estimators: Vec<(String, crate::spectral::WelchConfig)>,
    /// The craft file's weight check, when it fails ([`crate::craft::weight`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    weight_warning: Option<String>,
    #[serde(flatten)]
    result: &'a FitResult,
    /// Each trial's noise floor per channel: the craft file's, the data's bound, the one used.
    noise_floors: Vec<TrialFloors>,
    /// The held-out trials' predictions (`--validate`).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    validation: &'a [Prediction],
}

/// The noise floors of one trial in `fit.json`.
#[derive(Debug, serde::Serialize)]
struct TrialFloors {
    trial: String,
    channels: Vec<NoiseFloor>,
}

/// One trial made ready: the objective's data, the auto-spectra for the sea estimate (rtf
/// with the sea estimated, not a stated calm), the pairs and the condition.
struct Prepared {
    fit: FitTrial,
    sea: Option<FitTrial>,
    pairs: Vec<(String, String)>,
    condition: TrialCondition,
    noise: Vec<NoiseFloor>,
    /// The log's channels the model has no output for, left out.
    left_out: Vec<String>,
    /// The estimator of the trial's spectra, at its rate.
    welch: crate::spectral::WelchConfig,
    /// A self-excited oscillation in its spectra, if any.
    line: Option<crate::spectral::lines::SelfExcitedLine>,
}

impl std::fmt::Display for FitOutcome {
    /// What the CLI prints: each trial's condition, the estimates with both intervals and
    /// their flags, χ² and the misfit-aware settings, the held-out trials and the verdict.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::text::escape_controls as esc;
        let r = &self.result;
        if let Some(w) = &self.weight_warning {
            writeln!(f, "cobble: warning: {}", esc(w))?;
        }
        for (name, c) in &self.conditions {
            writeln!(f, "condition of {}: {c}", esc(name))?;
        }
        for (name, left) in &self.left_out {
            writeln!(
                f,
                "left out of {} (the model has no output for them): {}",
                esc(name),
                esc(&left.join(", "))
            )?;
        }
        for p in &r.parameters {
            writeln!(
                f,
                "{:<28} {:>13.6e} ± {:.2e} (95 %: {:.6e} … {:.6e}){}{}",
                p.path,
                p.value,
                p.std_error,
                p.ci95.0,
                p.ci95.1,
                if p.at_bound { "  AT BOUND" } else { "" },
                if p.not_identifiable {
                    "  NOT IDENTIFIABLE"
                } else {
                    ""
                }
            )?;
            writeln!(
                f,
                "{:<28} {:>13} ± {:.2e} (95 %: {:.6e} … {:.6e}) misfit-aware ({}{})",
                "",
                "",
                p.honest_std_error,
                p.honest_ci95.0,
                p.honest_ci95.1,
                p.honest_source(),
                if r.refinements.iter().any(|x| x.material) {
                    " + the richer model's shift"
                } else {
                    ""
                }
            )?;
            if !p.correlated_with.is_empty() {
                writeln!(
                    f,
                    "{:<28} correlated (|rho| > 0.95) with {}",
                    "",
                    p.correlated_with.join(", ")
                )?;
            }
        }
        writeln!(
            f,
            "chi2/dof {:.2}; misfit-aware: jackknife dof {} over time, {} over frequency bands, bandwidth {} bins, {}; {} of {} starts reached the best; wrote {} files to {}",
            r.chi2_per_dof,
            r.jackknife_dof,
            r.band_jackknife_dof,
            r.honest_bandwidth_bins,
            if r.discrepancy.variance > 0.0 {
                format!(
                    "model discrepancy variance {:.2} (residual units) over {:.1} bins",
                    r.discrepancy.variance,
                    r.discrepancy.length_bins()
                )
            } else {
                "no model discrepancy seen".to_string()
            },
            r.starts_at_best,
            r.starts,
            self.files().len(),
            self.fitted.parent().unwrap_or(Path::new(".")).display()
        )?;
        for (p, figure) in &self.validation {
            writeln!(
                f,
                "held-out {}: chi2/dof {:.2} over {} residuals{} ({})",
                esc(&p.trial),
                p.chi2_per_dof,
                p.n_residuals,
                if p.ok {
                    ""
                } else {
                    ": gross misfit, the fitted parameters do not carry over"
                },
                figure.png.display()
            )?;
            for c in &p.channels {
                writeln!(
                    f,
                    "  {:<20} chi2/dof {:.2} ({} residuals)",
                    match &c.reference {
                        Some(x) => format!("{}/{x}", c.channel),
                        None => c.channel.clone(),
                    },
                    c.chi2_per_dof,
                    c.n_residuals
                )?;
            }
        }
        if r.verdict.is_ok() {
            return writeln!(f, "verdict: ok");
        }
        writeln!(f, "verdict: fit unreliable:")?;
        for reason in r.verdict.reasons() {
            writeln!(f, "  - {reason}")?;
        }
        Ok(())
    }
}

/// Reads `tref` and forms its data at `craft` under `conditions`; `jackknife`: also the
/// delete-one block data of the misfit-aware interval.
fn prepare(
    opts: &FitOptions,
    craft: &Craft,
    tref: &TrialRef,
    conditions: &Overrides,
    jackknife: bool,
) -> Result<Prepared, Error> {
    // the log is read twice, block by block, and its samples are not kept: the first pass gives
    // its length (the jackknife's blocks) and rate, the second feeds the Welch sums
    // channels the model has no output for are left out (listed in the outcome and fit.json)
    let (how, left_out) = super::condition::modelled_read(craft, tref, &opts.read)?;
    let (trial, n, _) = super::scan(tref.open_stream(&how)?)?;
    let (base, condition) = craft_at_trial(craft, &trial, conditions, true)?;
    let channels = trial_channels(&base, &trial)?;
    let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
    // a channel the objective needs, named with the trial and its file when it is missing
    let which = tref.with_source(&trial.source);
    let idx = |n: &str| {
        names.iter().position(|m| *m == n).ok_or_else(|| {
            Error::Usage(format!(
                "{which}: {}",
                FitError::MissingChannel {
                    channel: n.to_string(),
                    present: names.join(", "),
                }
            ))
        })
    };
    let pairs: Vec<(String, String)> = match (&opts.pairs, opts.objective) {
        (Some(p), _) => p.clone(),
        (None, Objective::Rtf) => {
            idx("p_aft")?;
            names
                .iter()
                .filter(|n| **n != "p_aft")
                .map(|n| ("p_aft".to_string(), n.to_string()))
                .collect()
        }
        (None, Objective::Psd) => names
            .iter()
            .map(|n| (n.to_string(), n.to_string()))
            .collect(),
    };
    let pair_idx: Vec<(usize, usize)> = pairs
        .iter()
        .map(|(x, y)| Ok((idx(x)?, idx(y)?)))
        .collect::<Result<_, Error>>()?;
    // a pair given twice would count its residuals twice (and halve its intervals)
    if let Some(k) = (1..pair_idx.len()).find(|&k| pair_idx[..k].contains(&pair_idx[k])) {
        return Err(Error::Usage(format!(
            "--pairs {}:{} is given twice; give each pair once",
            pairs[k].0, pairs[k].1
        )));
    }
    let config = opts.estimator.config(trial.fs_hz)?;
    let which = Pairs::Some(pair_idx.clone());
    if n < config.nperseg {
        return Err(SpectralError::ShortTrial {
            path: trial.source.clone(),
            samples: n,
            nperseg: config.nperseg,
        }
        .into());
    }
    // the delete-one data of the block jackknife (none when a block's data cannot be formed)
    let blocks = if jackknife {
        jackknife::n_blocks(config.n_segments(n))
    } else {
        0
    };
    let calm = condition.hs_m.value == 0.0 && condition.hs_m.source != Source::CraftDefault;
    let sea_free = opts.frees_sea();
    let sea_estimated =
        opts.objective == Objective::Rtf && opts.sea == SeaMode::Estimate && !calm && !sea_free;
    let ids = ChannelId::of_trial(&trial);
    // the sea estimate fits every channel's auto-spectrum: the main sums carry them too
    let mut summed = pair_idx.clone();
    if sea_estimated {
        for i in 0..channels.len() {
            if !summed.contains(&(i, i)) {
                summed.push((i, i));
            }
        }
    }
    let mut welch = Welch::new(config.clone(), ids.clone(), &Pairs::Some(summed))?;
    let mut parts = BlockWelch::new(&trial.source, &config, ids, &which, n, blocks)?;
    super::second_pass(tref.open_stream(&how)?, n, |cols, first, starts| {
        welch.push_runs(cols, first, starts)?;
        parts.push_runs(cols, first, starts)?;
        Ok(())
    })?;
    let spectra = welch.finish()?;
    let line = self_excited(&spectra, opts.band);
    let measured = |s: &CrossSpectra| -> Result<Measured, FitError> {
        Ok(match opts.objective {
            Objective::Rtf => Measured::Rtf(RtfData::new(s, &pair_idx, opts.band)?),
            Objective::Psd => {
                let mut ch: Vec<usize> = Vec::new();
                for &(_, y) in &pair_idx {
                    if !ch.contains(&y) {
                        ch.push(y);
                    }
                }
                Measured::Psd(PsdData::new(s, &ch, opts.band)?)
            }
        })
    };
    let data = measured(&spectra)?;
    let noise = crate::fit::noise::floors(&spectra, &channels, &base, opts.band);
    let noise_psd: Vec<f64> = noise.iter().map(|n| n.used_psd).collect();
    let jack: Vec<Measured> = if blocks > 0 {
        jackknife::delete_one(&parts.finish()?)
            .iter()
            .map(measured)
            .collect::<Result<_, _>>()
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    let name = trial
        .metadata
        .name
        .clone()
        .unwrap_or_else(|| trial.source.display().to_string());
    let sea = if sea_estimated {
        let all: Vec<usize> = (0..channels.len()).collect();
        Some(FitTrial {
            name: name.clone(),
            data: Measured::Psd(PsdData::new(&spectra, &all, opts.band)?),
            channels: channels.clone(),
            base: base.clone(),
            fs_hz: trial.fs_hz,
            noise_psd: noise_psd.clone(),
            sea_map: None,
            jackknife: Vec::new(),
        })
    } else {
        None
    };
    Ok(Prepared {
        fit: FitTrial {
            name,
            data,
            channels,
            base,
            fs_hz: trial.fs_hz,
            noise_psd,
            sea_map: None,
            jackknife: jack,
        },
        sea,
        pairs,
        condition,
        noise,
        left_out,
        welch: config,
        line,
    })
}

/// The self-excited line ([`crate::spectral::lines`]) in the aft (else the first) pressure's
/// auto-spectrum, checked against the fore (else another) pressure, within `band`.
fn self_excited(
    s: &CrossSpectra,
    band: (f64, f64),
) -> Option<crate::spectral::lines::SelfExcitedLine> {
    let pressures: Vec<usize> = (0..s.channels.len())
        .filter(|&i| s.channels[i].name.starts_with("p_"))
        .collect();
    let by_name = |n: &str| pressures.iter().copied().find(|&i| s.channels[i].name == n);
    let x = by_name("p_aft").or(pressures.first().copied())?;
    let y = by_name("p_fwd")
        .filter(|&y| y != x)
        .or(pressures.iter().copied().find(|&i| i != x))
        .unwrap_or(x);
    crate::spectral::lines::self_excited_line(s, x, y, band)
}

/// Start vectors: the trial-condition craft values first, then points spread over the bounds.
fn starts(free: &[FreeParam], trials: &[FitTrial], n: usize) -> Vec<Vec<f64>> {
    let mut out = vec![free
        .iter()
        .map(|f| {
            let t = f.trial.unwrap_or(0);
            get_number(&trials[t].base, &f.path)
                .unwrap_or(0.5 * (f.lo + f.hi))
                .clamp(f.lo, f.hi)
        })
        .collect::<Vec<f64>>()];
    for s in 1..n.max(1) {
        let q = s as f64 / n.max(2) as f64;
        out.push(
            free.iter()
                .enumerate()
                .map(|(i, f)| {
                    // alternate which side of the range each parameter starts on
                    let t = if (s + i) % 2 == 0 { q } else { 1.0 - q };
                    f.lo + (f.hi - f.lo) * (0.15 + 0.7 * t)
                })
                .collect(),
        );
    }
    out
}

/// What a fit wrote.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// The estimates, intervals and diagnostics.
    pub result: FitResult,
    /// `fitted.toml`.
    pub fitted: PathBuf,
    /// `fit.json`.
    pub json: PathBuf,
    /// The auto-spectrum overlay figures (one trial only), per channel.
    pub overlays: Vec<OverlayFigure>,
    /// The transfer-function overlay figures (one trial, rtf objective), per channel.
    pub rtf_overlays: Vec<OverlayFigure>,
    /// Each trial's condition as the fit used it, with sources (an estimated sea included).
    pub conditions: Vec<(String, TrialCondition)>,
    /// The held-out trials' predictions and their residual figures (`--validate`).
    pub validation: Vec<(Prediction, OverlayFigure)>,
    /// Per trial, the log's channels the model has no output for, left out of the fit.
    pub left_out: Vec<(String, Vec<String>)>,
    /// The craft file's weight check ([`crate::craft::weight`]), when it fails.
    pub weight_warning: Option<String>,
}

impl super::Outcome for FitOutcome {
    /// 0 for an `ok` verdict, [`super::EXIT_FIT_UNRELIABLE`] otherwise (the files are written
    /// either way).
    fn exit_code(&self) -> u8 {
        if self.result.verdict.is_ok() {
            0
        } else {
            super::EXIT_FIT_UNRELIABLE
        }
    }
}

impl FitOutcome {
    /// Every file written.
    pub fn files(&self) -> Vec<&PathBuf> {
        let mut f = vec![&self.fitted, &self.json];
        let held_out = self.validation.iter().map(|(_, f)| f);
        for o in self
            .overlays
            .iter()
            .chain(&self.rtf_overlays)
            .chain(held_out)
        {
            f.push(&o.png);
            f.push(&o.svg);
        }
        f
    }
}

/// Runs the fit.
pub fn run(opts: &FitOptions) -> Result<FitOutcome, Error> {
    if opts.trials.is_empty() {
        return Err(Error::Usage("no trial to fit".into()));
    }
    if opts.starts == 0 {
        return Err(Error::Usage("--starts 0: expected at least 1 start".into()));
    }
    let (lo, hi) = opts.band;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(Error::Usage(format!(
            "--band {lo}:{hi}: expected 0 <= LO < HI, both finite (Hz)"
        )));
    }
    let all: Vec<&TrialRef> = opts.trials.iter().chain(&opts.validate).collect();
    for (i, t) in all.iter().enumerate() {
        let same = all[..i].iter().find(|u| {
            *u == t || {
                let (a, b) = (u.input_paths(), t.input_paths());
                a.last()
                    .zip(b.last())
                    .is_some_and(|(x, y)| crate::output::same_file(x, y))
            }
        });
        if let Some(u) = same {
            return Err(Error::Usage(if i >= opts.trials.len() {
                format!(
                    "trial {t} is given twice (also as {u}): a held-out trial must be one the fit does not see, and listed once"
                )
            } else {
                format!(
                    "trial {t} is given twice (also as {u}): a joint fit would count its data twice"
                )
            }));
        }
    }
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(all.iter().flat_map(|t| t.input_paths()));
    let mut folder = crate::output::OutputFolder::open(&opts.out, &inputs)?;
    folder.check(&["fitted.toml".into(), "fit.json".into()])?;
    let craft = Craft::load(&opts.craft)?;
    let free_names: Vec<String> = if opts.free.is_empty() {
        crate::fit::default_free(&craft)
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        opts.free.clone()
    };
    let free0 = free_params(&craft, &free_names, &opts.bounds)?;
    if free0.is_empty() {
        return Err(Error::Usage("--free names no parameter".into()));
    }
    let mut trials = Vec::new();
    let mut sea_data = Vec::new();
    let mut conditions = Vec::new();
    let mut pairs = Vec::new();
    let mut floors = Vec::new();
    let mut left_out = Vec::new();
    let mut estimators = Vec::new();
    let mut lines = Vec::new();
    for t in &opts.trials {
        let p = prepare(opts, &craft, t, &opts.conditions, true)?;
        if !p.left_out.is_empty() {
            left_out.push((p.fit.name.clone(), p.left_out.clone()));
        }
        estimators.push((p.fit.name.clone(), p.welch.clone()));
        if let Some(l) = &p.line {
            lines.push((p.fit.name.clone(), l.clone()));
        }
        floors.push(TrialFloors {
            trial: p.fit.name.clone(),
            channels: p.noise,
        });
        trials.push(p.fit);
        sea_data.push(p.sea);
        conditions.push(p.condition);
        pairs = p.pairs;
    }
    let free = expand_joint(&free0, trials.len());
    let starts = starts(&free, &trials, opts.starts);
    let (mut result, seas) = if sea_data.iter().any(Option::is_some) {
        fit_with_sea(&trials, &sea_data, &free, &starts, 3)?
    } else {
        (fit(&trials, &free, &starts, 3)?, vec![None; trials.len()])
    };
    // a fit that failed on a trial with a limit cycle says so: its cause, not more modes
    for (name, line) in lines {
        result.verdict.note_self_excited(&name, line);
    }
    for (c, s) in conditions.iter_mut().zip(&seas) {
        if let Some(s) = s {
            c.hs_m = Sourced {
                value: s.hs_m,
                source: Source::Estimated,
                std_error: Some(s.hs_std_error_m),
            };
            c.tp_s = Sourced {
                value: s.tp_s,
                source: Source::Estimated,
                std_error: Some(s.tp_std_error_s),
            };
        }
    }
    // fitted.toml: the craft file with the shared parameters (and, for one trial, its sea as
    // fitted or estimated)
    let mut fitted = craft.clone();
    for (f, e) in free.iter().zip(&result.parameters) {
        if f.trial.is_none() {
            fitted = set_number(&fitted, &f.path, e.value)
                .map_err(|_| FitError::UnknownParameter(f.path.clone()))?;
        }
    }
    let validation = opts
        .validate
        .iter()
        .map(|v| held_out(opts, &fitted, v))
        .collect::<Result<Vec<_>, _>>()?;
    if let [Some(s)] = seas.as_slice() {
        for (k, v) in [("sea.hs", s.hs_m), ("sea.tp", s.tp_s)] {
            fitted = set_number(&fitted, k, v).map_err(|e| {
                Error::Usage(format!(
                    "the estimated sea {k} = {v} does not fit the craft: {e}"
                ))
            })?;
        }
    }
    let toml_path = folder.file("fitted.toml")?;
    let json_path = folder.file("fit.json")?;
    let header = format!(
        "# Fitted by cobble {} to {} ({} objective, {}–{} Hz); free: {}\n# verdict: {}\n{}",
        env!("CARGO_PKG_VERSION"),
        trials
            .iter()
            .map(|t| t.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        opts.objective,
        opts.band.0,
        opts.band.1,
        free_names.join(", "),
        result.verdict,
        trials
            .iter()
            .zip(&conditions)
            .map(|(t, c)| format!("# condition of {}: {c}\n", t.name))
            .collect::<String>()
    );
    crate::atomic::write_atomic(&toml_path, |w| {
        std::io::Write::write_all(w, (header + &fitted.to_toml()).as_bytes())
    })?;
    let weight_warning = super::weight_warning(&craft, &opts.craft);
    let report = FitReport {
        trials: trials.iter().map(|t| t.name.clone()).collect(),
        conditions: conditions.clone(),
        sea_estimates: seas.iter().flatten().cloned().collect(),
        craft: opts.craft.display().to_string(),
        objective: opts.objective.to_string(),
        band_hz: opts.band,
        channels: trials[0].channels.iter().map(|c| c.name.clone()).collect(),
        left_out: left_out.clone(),
        estimators,
        weight_warning: weight_warning.clone(),
        pairs,
        result: &result,
        noise_floors: floors,
        validation: &validation,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| Error::Internal(e.to_string()))?;
    crate::atomic::write_atomic(&json_path, |w| {
        std::io::Write::write_all(w, json.as_bytes())
    })?;
    // one trial: the auto-spectra before and after (the model after at the fit's sea), and
    // for an rtf fit the transfer functions it fitted
    let draw = |kind| {
        draw_overlay(&OverlayOptions {
            trial: opts.trials[0].clone(),
            craft: opts.craft.clone(),
            params: Some(toml_path.clone()),
            conditions: opts.conditions,
            fit_condition: Some(conditions[0]),
            x_max: opts.band.1,
            kind,
            log: false,
            read: opts.read.clone(),
            estimator: opts.estimator.clone(),
            out: opts.out.clone(),
        })
    };
    let single = opts.trials.len() == 1;
    let overlays = if single {
        draw(OverlayKind::Psd)?
    } else {
        Vec::new()
    };
    let rtf_overlays = if single && opts.objective == Objective::Rtf {
        draw(OverlayKind::Rtf)?
    } else {
        Vec::new()
    };
    let validation = validation
        .into_iter()
        .map(|p| {
            let figure = validation_figure(&p, opts)?;
            Ok((p, figure))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(FitOutcome {
        validation,
        result,
        fitted: toml_path,
        json: json_path,
        overlays,
        rtf_overlays,
        conditions: trials
            .iter()
            .map(|t| t.name.clone())
            .zip(conditions)
            .collect(),
        left_out,
        weight_warning,
    })
}

/// The prediction of held-out trial `tref` by `fitted` (the craft file with the fitted shared
/// parameters), at the trial's own condition; its sea estimated from its auto-spectra when the
/// fit estimated or freed the sea of its own trials.
pub fn held_out(opts: &FitOptions, fitted: &Craft, tref: &TrialRef) -> Result<Prediction, Error> {
    let p = prepare(opts, fitted, tref, &Overrides::default(), false)?;
    let sea = match (&p.sea, opts.objective) {
        (Some(s), _) => Some(s),
        (None, Objective::Psd) if opts.frees_sea() => Some(&p.fit),
        _ => None,
    };
    crate::fit::validate::predict(&p.fit, sea).map_err(|e| {
        Error::Usage(format!(
            "held-out trial {tref}: cannot be predicted with the fitted parameters: {e}"
        ))
    })
}

/// The held-out trial's normalised residuals against frequency, `validate_<trial>.png/svg`.
fn validation_figure(p: &Prediction, opts: &FitOptions) -> Result<OverlayFigure, Error> {
    let chart = crate::plot::validation::chart(p, opts.objective.to_string().as_str(), opts.band);
    let stem = format!("validate_{}", crate::report::page_name(&p.trial));
    let png = opts.out.join(format!("{stem}.png"));
    let svg = opts.out.join(format!("{stem}.svg"));
    crate::plot::chart::render(&chart, &png)?;
    crate::plot::chart::render(&chart, &svg)?;
    Ok(OverlayFigure {
        channel: p.trial.clone(),
        png,
        svg,
    })
}
