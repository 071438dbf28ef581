//! `cobble figures`: the Chapter 2 figures of a manifest, and model-over-measurement overlays.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::craft::Craft;
use crate::ingest::Manifest;
use crate::ingest::TrialRef;
use crate::model::{Condition, Model};
use crate::plot::catalogue::{chapter2 as catalogue, why_not};
use crate::plot::chapter2::{chart, evaluate, is_synthetic, TrialSpectra};
use crate::plot::{overlay, render};
use crate::spectral::{estimate, Pairs, WelchConfig};

use super::{craft_at_trial, Error};
use crate::model::channels::trial_channels;
use crate::model::trial_condition::{Overrides, TrialCondition};

/// What `cobble figures chapter2` drew.
#[derive(Debug, Default)]
pub struct Chapter2Outcome {
    /// Figures drawn (ids).
    pub drawn: Vec<String>,
    /// Figures skipped, with the reason.
    pub skipped: Vec<(String, String)>,
    /// Claims that did not come out as the catalogue expects.
    pub surprises: Vec<String>,
    /// The output folder.
    pub out: PathBuf,
}

impl std::fmt::Display for Chapter2Outcome {
    /// What was drawn, a warning per claim not as catalogued, each skipped figure and why.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "drew {} figures (PNG and SVG) and README.md in {}",
            self.drawn.len(),
            self.out.display()
        )?;
        for s in &self.surprises {
            writeln!(f, "cobble: warning: claim not as catalogued: {s}")?;
        }
        if self.skipped.is_empty() {
            return Ok(());
        }
        for (id, why) in &self.skipped {
            writeln!(
                f,
                "cobble: skipped {id}: {}",
                crate::text::escape_controls(why)
            )?;
        }
        let ids: Vec<&str> = self.skipped.iter().map(|s| s.0.as_str()).collect();
        writeln!(
            f,
            "cobble: {} figure(s) skipped: {}",
            self.skipped.len(),
            ids.join(", ")
        )
    }
}

impl super::Outcome for Chapter2Outcome {
    /// [`super::EXIT_BATCH_FAILURES`] when figures were skipped.
    fn exit_code(&self) -> u8 {
        super::batch_code(&self.skipped)
    }
}

/// Draws every catalogue figure of `manifest` into `out` (PNG and SVG) and writes
/// `out/README.md` with the thesis's statements and what the computed spectra show.
pub fn chapter2(manifest_path: &Path, out: &Path) -> Result<Chapter2Outcome, Error> {
    let manifest = Manifest::load(manifest_path)?;
    let mut inputs = vec![manifest_path.to_path_buf()];
    inputs.extend(manifest.trials.iter().map(|e| manifest.log_path(e)));
    let mut folder = crate::output::OutputFolder::open(out, &inputs)?;
    let mut names = vec!["README.md".to_string()];
    for e in catalogue() {
        names.extend(["png", "svg"].map(|ext| format!("{}.{ext}", e.id)));
    }
    folder.check(&names)?;
    let mut cache: BTreeMap<&str, Result<TrialSpectra, String>> = BTreeMap::new();
    let mut outcome = Chapter2Outcome {
        out: out.to_path_buf(),
        ..Default::default()
    };
    let mut readme = String::new();
    let synthetic: Vec<&str> = manifest
        .trials
        .iter()
        .filter(|e| is_synthetic(e))
        .map(|e| e.name.as_str())
        .collect();
    let source = if manifest.trials.iter().all(is_synthetic) {
        "from **synthetic** trials (made by cobble's model and a simulated recording chain; the thesis's recordings are not public)".to_string()
    } else if synthetic.is_empty() {
        "from recorded trials".to_string()
    } else {
        format!(
            "from recorded trials and the synthetic ones {}",
            synthetic.join(", ")
        )
    };
    let _ = writeln!(
        readme,
        "# Chapter 2 figures\n\nMade by `cobble figures chapter2 --manifest {} --out {}` {source}. Each figure is a PNG \
(for reading) and an SVG (for print). For every figure: what the thesis says about it, and what cobble's figure shows, \
read off the computed spectra. A claim marked *not reproduced* is one these trials do not show; the row and the figure's \
card say so, and why. The test `tests/studies/figures.rs` recomputes these values and checks them.\n",
        manifest_path.display(),
        out.display()
    );
    let _ = writeln!(
        readme,
        "| figure | trial | thesis says | cobble's figure shows |\n|---|---|---|---|"
    );
    for e in catalogue() {
        let ts = cache
            .entry(e.trial)
            .or_insert_with(|| TrialSpectra::load(&manifest, e.trial));
        let ts = match ts {
            Ok(t) => t,
            Err(msg) => {
                outcome.skipped.push((e.id.to_string(), msg.clone()));
                continue;
            }
        };
        let mut c = match chart(&e, ts) {
            Ok(c) => c,
            Err(msg) => {
                outcome.skipped.push((e.id.to_string(), msg));
                continue;
            }
        };
        let evaluated: Result<Vec<(bool, String)>, String> = e
            .claims
            .iter()
            .map(|(claim, _)| evaluate(&e, claim, ts))
            .collect();
        let evaluated = match evaluated {
            Ok(v) => v,
            Err(msg) => {
                outcome.skipped.push((e.id.to_string(), msg));
                continue;
            }
        };
        let missed: Vec<&str> = evaluated
            .iter()
            .filter(|(holds, _)| !holds)
            .map(|(_, m)| m.as_str())
            .collect();
        if !missed.is_empty() {
            // the thesis's words are in the title's README row; the card keeps to one line each
            c.card.push(format!(
                "not reproduced: these data show {}",
                missed.join("; ")
            ));
            if let Some(why) = why_not(e.id) {
                c.card.push(why.to_string());
            }
        }
        for ext in ["png", "svg"] {
            render(&c, &folder.file(&format!("{}.{ext}", e.id))?)?;
        }
        let mut shows = Vec::new();
        for ((_, expected), (holds, measured)) in e.claims.iter().zip(evaluated) {
            let mark = match (holds, expected) {
                (true, true) => "✓",
                (false, false) => "✗ not reproduced",
                (true, false) => "✓ (unexpectedly)",
                (false, true) => "✗",
            };
            if holds != *expected {
                outcome.surprises.push(format!("{}: {measured}", e.id));
            }
            shows.push(format!("{measured} {mark}"));
        }
        if let Some(why) = why_not(e.id) {
            shows.push(format!("*{why}*"));
        }
        let _ = writeln!(
            readme,
            "| [{id}]({id}.png) (thesis {t}) | `{trial}` | {says} | {shows} |",
            id = e.id,
            t = e.thesis,
            trial = e.trial,
            says = e.thesis_says,
            shows = shows.join("; ")
        );
        outcome.drawn.push(e.id.to_string());
    }
    if outcome.drawn.is_empty() {
        // nothing drawn: no README claiming figures
        return Ok(outcome);
    }
    crate::atomic::write_atomic(&folder.file("README.md")?, |w| {
        std::io::Write::write_all(w, readme.as_bytes())
    })?;
    Ok(outcome)
}

/// What `cobble figures overlay` is asked to do.
#[derive(Debug, Clone)]
pub struct OverlayOptions {
    /// The measured trial.
    pub trial: TrialRef,
    /// The craft before the fit.
    pub craft: PathBuf,
    /// The fitted craft (`fitted.toml`), if any.
    pub params: Option<PathBuf>,
    /// Speed and sea state ahead of the trial's metadata (which come ahead of the craft file).
    pub conditions: Overrides,
    /// The condition the fit used (an estimated sea), for the model after the fit; none: as
    /// the model before it.
    pub fit_condition: Option<TrialCondition>,
    /// Highest frequency shown [Hz].
    pub x_max: f64,
    /// Auto-spectra or transfer functions.
    pub kind: OverlayKind,
    /// A logarithmic spectral axis.
    pub log: bool,
    /// How the log is read (`--fs`, `--group`, `--gaps`, `--exclude`, `--rename`); channels the
    /// model has no output for are left out beside these.
    pub read: crate::ingest::ReadAs,
    /// The estimator of the measured spectra (cobble's defaults unless asked).
    pub estimator: crate::spectral::Segmenting,
    /// Output folder.
    pub out: PathBuf,
}

/// What an overlay compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OverlayKind {
    /// Auto-spectra with their χ² band (`overlay_CH.*`).
    Psd,
    /// Relative transfer functions T_{y|x} against `p_aft` with their Bendat–Piersol band, as
    /// the rtf objective fits them (`rtf_REF_CH.*`).
    Rtf,
}

const OVERLAY_KINDS: &[(&str, OverlayKind)] =
    &[("psd", OverlayKind::Psd), ("rtf", OverlayKind::Rtf)];

crate::choice_names!(OverlayKind, OVERLAY_KINDS);

/// One channel's overlay figure, drawn twice.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlayFigure {
    /// The channel.
    pub channel: String,
    /// The PNG (for reading).
    pub png: PathBuf,
    /// The SVG (for pages and print).
    pub svg: PathBuf,
}

/// What `cobble figures overlay` drew.
#[derive(Debug, Clone)]
pub struct OverlayOutcome {
    /// One figure per channel.
    pub figures: Vec<OverlayFigure>,
    /// The output folder.
    pub out: PathBuf,
}

impl std::fmt::Display for OverlayOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "drew {} overlay files in {}",
            2 * self.figures.len(),
            self.out.display()
        )
    }
}

impl super::Outcome for OverlayOutcome {}

/// Runs `cobble figures overlay` ([`draw_overlay`]).
pub fn overlay(opts: &OverlayOptions) -> Result<OverlayOutcome, Error> {
    Ok(OverlayOutcome {
        figures: draw_overlay(opts)?,
        out: opts.out.clone(),
    })
}

/// Draws one overlay figure (PNG and SVG) per channel the model can produce.
pub fn draw_overlay(opts: &OverlayOptions) -> Result<Vec<OverlayFigure>, Error> {
    if !(opts.x_max.is_finite() && opts.x_max > 0.0) {
        return Err(Error::Usage(format!(
            "--fmax {}: expected a positive frequency in Hz",
            opts.x_max
        )));
    }
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.params.iter().cloned());
    inputs.extend(opts.trial.input_paths());
    let mut folder = crate::output::OutputFolder::open(&opts.out, &inputs)?;
    // the log's channels the model has no output for are left out
    let model_craft = Craft::load(&opts.craft)?;
    let (how, _) = super::condition::modelled_read(&model_craft, &opts.trial, &opts.read)?;
    let trial = opts.trial.load_as(&how)?;
    let config = opts.estimator.config(trial.fs_hz)?;
    let name = trial
        .metadata
        .name
        .clone()
        .unwrap_or_else(|| "trial".into());
    let mut crafts = vec![("model".to_string(), Craft::load(&opts.craft)?)];
    if let Some(p) = &opts.params {
        crafts[0].0 = "model before fit".into();
        crafts.push(("model after fit".into(), Craft::load(p)?));
    }
    // each model at its condition: the options', the trial's, the craft's; after a fit, the
    // fit's (an estimated sea)
    let mut at = Vec::new();
    for (k, (label, craft)) in crafts.iter().enumerate() {
        let (c, cond) = match (k, &opts.fit_condition) {
            (1, Some(c)) => (
                c.apply(craft)
                    .map_err(|e| Error::Usage(format!("{}: {e}", trial.source.display())))?,
                *c,
            ),
            _ => craft_at_trial(craft, &trial, &opts.conditions, true)?,
        };
        at.push((
            label.clone(),
            craft.clone(),
            c,
            format!("{label} at {cond}"),
        ));
    }
    if opts.kind == OverlayKind::Rtf {
        return rtf_overlay(opts, &trial, &config, &name, &at, &mut folder);
    }
    let measured = estimate(&trial, &config, &Pairs::AutoOnly)?;
    let df = measured.config.df_hz();
    let n = measured
        .freqs_hz
        .iter()
        .filter(|&&f| f <= opts.x_max)
        .count();
    let bins: Vec<f64> = measured.freqs_hz[..n]
        .iter()
        .map(|&f| f.max(df / 4.0))
        .collect();
    let channels = trial_channels(&crafts[0].1, &trial)?;
    let file_names = |ch: &str| ["png", "svg"].map(|ext| format!("overlay_{ch}.{ext}"));
    let names: Vec<String> = channels.iter().flat_map(|c| file_names(&c.name)).collect();
    folder.check(&names)?;
    let mut curves: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); channels.len()];
    let mut notes: Vec<String> = Vec::new();
    if trial.metadata.is_synthetic() {
        notes.push(crate::plot::chapter2::SYNTHETIC_NOTE.into());
    }
    notes.extend(at.iter().map(|a| a.3.clone()));
    for (label, craft, at, _) in &at {
        let model = Model::new(craft, &Condition::of_craft(at));
        let lin = model
            .linearise(&craft.solver, None)
            .map_err(|e| Error::Model(e).in_craft(&opts.craft))?;
        for (c, ch) in channels.iter().enumerate() {
            curves[c].push((
                label.clone(),
                overlay::model_psd_on_bins(&model, &lin, ch, &bins, df)?,
            ));
        }
    }
    let mut files = Vec::new();
    for (c, ch) in channels.iter().enumerate() {
        let i = trial
            .channel_index(&ch.name)
            .expect("channels come from the trial");
        let chart = overlay::chart(
            &name, &measured, i, opts.x_max, &curves[c], &notes, opts.log,
        );
        let [png, svg] = file_names(&ch.name).map(|f| folder.file(&f));
        let (png, svg) = (png?, svg?);
        render(&chart, &png)?;
        render(&chart, &svg)?;
        files.push(OverlayFigure {
            channel: ch.name.clone(),
            png,
            svg,
        });
    }
    Ok(files)
}

/// The transfer-function overlays: every channel's T against `p_aft`, measured (with the
/// bins the rtf objective leaves out shown as such) and the models in `at`
/// (label, craft, craft at its condition, caption line).
fn rtf_overlay(
    opts: &OverlayOptions,
    trial: &crate::trial::Trial,
    config: &WelchConfig,
    name: &str,
    at: &[(String, Craft, Craft, String)],
    folder: &mut crate::output::OutputFolder,
) -> Result<Vec<OverlayFigure>, Error> {
    use crate::fit::{BinGrid, Measured, RtfData};
    let channels = trial_channels(&at[0].1, trial)?;
    let reference = "p_aft";
    let Some(x) = channels.iter().position(|c| c.name == reference) else {
        return Err(Error::Usage(format!(
            "{}: --kind rtf needs the reference channel {reference}",
            trial.source.display()
        )));
    };
    let ys: Vec<usize> = (0..channels.len()).filter(|&y| y != x).collect();
    let pairs: Vec<(usize, usize)> = ys.iter().map(|&y| (x, y)).collect();
    let file_names = |ch: &str| ["png", "svg"].map(|ext| format!("rtf_{reference}_{ch}.{ext}"));
    let names: Vec<String> = ys
        .iter()
        .flat_map(|&y| file_names(&channels[y].name))
        .collect();
    folder.check(&names)?;
    let spectra = estimate(trial, config, &Pairs::Some(pairs.clone()))?;
    let band = (0.5_f64.min(opts.x_max / 2.0), opts.x_max);
    let data = RtfData::new(&spectra, &pairs, band)?;
    let (_, idx) = BinGrid::new(&spectra, band);
    let wanted = Measured::Rtf(data.clone()).pairs();
    // the floor as the fit uses it: the craft file's, bounded by the data
    let noise_psd: Vec<f64> = crate::fit::noise::floors(&spectra, &channels, &at[0].1, band)
        .iter()
        .map(|n| n.used_psd)
        .collect();
    let mut models: Vec<Vec<(String, Vec<num_complex::Complex64>)>> = vec![Vec::new(); ys.len()];
    for (label, craft, at_cond, _) in at {
        let model = Model::new(craft, &Condition::of_craft(at_cond));
        let lin = model
            .linearise(&craft.solver, None)
            .map_err(|e| Error::Model(e).in_craft(&opts.craft))?;
        let fz = model.freeze(&lin);
        let sp = crate::fit::problem::model_spectra(
            &model, &fz, at_cond, &channels, &data.grid, &wanted, &noise_psd,
        )?;
        for (pi, row) in models.iter_mut().enumerate() {
            let (sxy, sxx) = (&sp[2 * pi], &sp[2 * pi + 1]);
            row.push((
                label.clone(),
                sxy.iter().zip(sxx).map(|(a, b)| a / b.re).collect(),
            ));
        }
    }
    let notes: Vec<String> = at.iter().map(|a| a.3.clone()).collect();
    let mut files = Vec::new();
    for (pi, &y) in ys.iter().enumerate() {
        let h = spectra.h1(x, y).unwrap_or_default();
        let dropped: Vec<f64> = idx
            .iter()
            .zip(&data.sigma[pi])
            .map(|(&k, s)| {
                if s.is_finite() {
                    f64::NAN
                } else {
                    h.get(k).map_or(f64::NAN, |v| v.norm())
                }
            })
            .collect();
        let ch = &channels[y].name;
        let unit = format!(
            "{}/{}",
            channels[y].output.quantity().si_symbol(),
            channels[x].output.quantity().si_symbol()
        );
        let m = crate::plot::rtf_overlay::MeasuredRtf {
            reference,
            channel: ch,
            unit,
            bins: &data.grid.bins,
            t: &data.t[pi],
            sigma: &data.sigma[pi],
            dropped,
        };
        let chart =
            crate::plot::rtf_overlay::chart(name, &spectra, &m, &models[pi], &notes, opts.log);
        let [png, svg] = file_names(ch).map(|f| folder.file(&f));
        let (png, svg) = (png?, svg?);
        render(&chart, &png)?;
        render(&chart, &svg)?;
        files.push(OverlayFigure {
            channel: ch.clone(),
            png,
            svg,
        });
    }
    Ok(files)
}

/// The significant wave heights of `cobble figures linearisation` [m].
pub const LINEARISATION_HS: [f64; 8] = [0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.25, 1.5];

/// What `figures linearisation` made: per craft, the comparison at each H_s.
#[derive(Debug, Clone)]
pub struct LinearisationOutcome {
    /// (craft name, rows by H_s).
    pub crafts: Vec<(String, Vec<crate::synth::nonlinear::Linearised>)>,
    /// The output folder.
    pub out: PathBuf,
}

impl std::fmt::Display for LinearisationOutcome {
    /// Per craft, the ratio of the uniform pressure's std at each H_s; the files written.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (name, rows) in &self.crafts {
            let ratios: Vec<String> = rows
                .iter()
                .map(|r| format!("{} m: {:.3}", r.hs_m, r.std_pu_td_pa / r.std_pu_df_pa))
                .collect();
            writeln!(
                f,
                "{name}: std of the uniform pressure, time domain / describing functions: {}",
                ratios.join(", ")
            )?;
        }
        writeln!(
            f,
            "wrote linearisation.csv and linearisation.png/.svg to {}",
            self.out.display()
        )
    }
}

impl super::Outcome for LinearisationOutcome {}

/// The time-domain model against the describing functions over [`LINEARISATION_HS`] for each
/// craft (its speed, T_p and spectrum; the sea alone, no flutter; `duration_s` per run): a table
/// (`linearisation.csv`) and the ratio figure (`linearisation.png`, `.svg`).
pub fn linearisation(
    crafts: &[PathBuf],
    duration_s: f64,
    out: &Path,
) -> Result<LinearisationOutcome, Error> {
    use rayon::prelude::*;
    if !(duration_s.is_finite() && (20.0..=3600.0).contains(&duration_s)) {
        return Err(Error::Usage(format!(
            "--duration-s {duration_s}: expected 20 to 3600 s"
        )));
    }
    let mut folder = crate::output::OutputFolder::open(out, crafts)?;
    let names = [
        "linearisation.csv",
        "linearisation.png",
        "linearisation.svg",
    ]
    .map(String::from);
    folder.check(&names)?;
    let mut result = Vec::new();
    for path in crafts {
        let craft = Craft::load(path)?;
        let rows: Result<Vec<_>, crate::model::ModelError> = LINEARISATION_HS
            .par_iter()
            .map(|&hs| {
                let mut cond = Condition::of_craft(&craft);
                let mut sea = craft.sea.clone();
                sea.hs = hs;
                cond.sea = crate::sea::Spectrum::from_sea(&sea);
                crate::synth::nonlinear::against_describing_functions(&craft, &cond, duration_s, 1)
            })
            .collect();
        result.push((
            craft.name.clone(),
            rows.map_err(|e| Error::Model(e).in_craft(path))?,
        ));
    }
    let mut csv = String::from(
        "craft,hs_m,std_pu_td_pa,std_pu_df_pa,ratio_pu,sigma_stern_td_m,sigma_stern_df_m,sigma_bow_td_m,sigma_bow_df_m\n",
    );
    for (name, rows) in &result {
        for r in rows {
            let _ = writeln!(
                csv,
                "{name},{},{},{},{},{},{},{},{}",
                r.hs_m,
                r.std_pu_td_pa,
                r.std_pu_df_pa,
                r.std_pu_td_pa / r.std_pu_df_pa,
                r.sigma_td_m[0],
                r.sigma_df_m[0],
                r.sigma_td_m[1],
                r.sigma_df_m[1]
            );
        }
    }
    let path = folder.file("linearisation.csv")?;
    crate::atomic::write_atomic(&path, |w| std::io::Write::write_all(w, csv.as_bytes()))?;
    let chart = crate::plot::linearisation::chart(&result, duration_s);
    for ext in ["png", "svg"] {
        let p = folder.file(&format!("linearisation.{ext}"))?;
        render(&chart, &p)?;
    }
    folder.save()?;
    Ok(LinearisationOutcome {
        crafts: result,
        out: out.to_path_buf(),
    })
}
