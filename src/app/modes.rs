//! `cobble modes --trial`: the modes a trial's records show (output-only identification,
//! [`crate::modal`]), beside the model's at the trial's condition when a craft is given, and
//! the stabilisation diagram.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::condition::ConditionArgs;
use super::Error;
use crate::ingest::TrialRef;
use crate::modal::{Identifier, ModalId, SsiConfig};
use crate::model::trial_condition::Overrides;
use crate::report::analysis::sea_band_note;
use crate::report::ModelModes;

/// What `cobble modes --trial` was asked.
pub struct MeasuredOptions {
    /// The trial.
    pub trial: TrialRef,
    /// The craft whose roots go beside the measured modes.
    pub craft: Option<PathBuf>,
    /// Condition overrides ahead of the trial's metadata.
    pub condition: ConditionArgs,
    /// Where to draw the stabilisation diagram (PNG or SVG).
    pub diagram: Option<PathBuf>,
    /// Highest damped frequency of the model's roots listed [Hz].
    pub fmax_hz: f64,
    /// How the log is read (`--fs`, `--group`, `--gaps`, `--exclude`, `--rename`).
    pub read: crate::ingest::ReadAs,
}

/// What it found.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MeasuredOutcome {
    /// The trial's name.
    pub trial: String,
    /// The identification.
    pub identified: ModalId,
    /// The model's modes at the trial's condition.
    pub model: Option<ModelModes>,
    /// The band of the encounter wave spectrum the modes were checked against [Hz].
    pub sea_band_hz: Option<(f64, f64)>,
}

/// Runs the identification.
pub fn measured(opts: &MeasuredOptions) -> Result<MeasuredOutcome, Error> {
    if let Some(d) = &opts.diagram {
        let mut inputs = opts.trial.input_paths();
        inputs.extend(opts.craft.iter().cloned());
        crate::output::check_file(d, &["png", "svg"], &inputs)?;
    }
    // the log is read twice, block by block (constant memory): the first pass gives the
    // length and the moments the identification scales by, the second feeds it
    let how = opts.read.clone();
    let (trial, n, moments) = super::scan(opts.trial.open_stream(&how)?)?;
    let name = trial
        .metadata
        .name
        .clone()
        .unwrap_or_else(|| opts.trial.to_string());
    let refused =
        |e: crate::modal::ModalError| Error::Usage(format!("{}: {e}", trial.source.display()));
    let mut identifier =
        Identifier::new(&trial, n, &moments, &SsiConfig::default()).map_err(refused)?;
    super::second_pass(opts.trial.open_stream(&how)?, n, |cols, _, _| {
        identifier.push(cols);
        Ok(())
    })?;
    let mut identified = identifier.finish().map_err(refused)?;
    let craft = opts
        .craft
        .as_deref()
        .map(crate::craft::Craft::load)
        .transpose()?;
    let sea_band_hz = super::sea_band(&trial, opts.craft.as_deref());
    if let Some(b) = sea_band_hz {
        let note = sea_band_note(b);
        for m in identified.modes.iter_mut() {
            m.flag_band(b.0, b.1, &note);
        }
    }
    let model = match &craft {
        Some(c) => {
            let overrides = Overrides {
                speed_kn: opts.condition.speed_kn,
                hs_m: opts.condition.hs,
                tp_s: opts.condition.tp,
            };
            let (k, cond) = super::craft_at_trial(c, &trial, &overrides, false)?;
            Some(
                super::model_modes(&k, format!("craft file at {cond}"), opts.fmax_hz)
                    .map_err(|e| Error::Usage(format!("{}: {e}", path_of(&opts.craft))))?,
            )
        }
        None => None,
    };
    if let Some(d) = &opts.diagram {
        crate::plot::chart::render(&crate::plot::stabilisation::chart(&identified, &name), d)?;
    }
    Ok(MeasuredOutcome {
        trial: name,
        identified,
        model,
        sea_band_hz,
    })
}

fn path_of(p: &Option<PathBuf>) -> String {
    p.as_deref()
        .map_or(String::new(), |p: &Path| p.display().to_string())
}

impl super::Outcome for MeasuredOutcome {}

impl std::fmt::Display for MeasuredOutcome {
    /// The table of measured modes, each with its nearest model root, then the settings.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let id = &self.identified;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}: modes the records show (covariance-driven SSI of {} at {:.0} Hz, {} block rows, orders 2–{}, jackknife over {} stretches)",
            self.trial,
            id.channels.join(", "),
            id.rate_hz,
            id.block_rows,
            id.max_order,
            id.blocks
        );
        let _ = writeln!(
            s,
            "  f_n [Hz]   ±       zeta    ±      fwd/aft   poles  found  {}",
            if self.model.is_some() {
                "model f_n, zeta (dominant)"
            } else {
                ""
            }
        );
        if id.modes.is_empty() {
            let _ = writeln!(s, "  none: no pole stays through the model orders");
        }
        for m in &id.modes {
            let near = self.model.as_ref().and_then(|mm| {
                mm.roots
                    .iter()
                    .filter(|r| (r.f_n_hz - m.f_n_hz).abs() <= 0.15 * m.f_n_hz)
                    .min_by(|a, b| {
                        (a.f_n_hz - m.f_n_hz)
                            .abs()
                            .total_cmp(&(b.f_n_hz - m.f_n_hz).abs())
                    })
            });
            let opt = |v: Option<f64>| v.map_or("     –".to_string(), |v| format!("{v:6.3}"));
            let _ = writeln!(
                s,
                "  {:>8.3}  {}  {:>6.3}  {}  {:>7}   {:>5}  {:>2}/{:<2}  {}{}",
                m.f_n_hz,
                opt(m.f_n_se_hz),
                m.zeta,
                opt(m.zeta_se),
                m.fore_aft_phase_deg
                    .map_or("–".to_string(), |p| format!("{p:.0}°")),
                m.stable_poles,
                m.found_in,
                id.blocks,
                near.map_or(String::new(), |r| format!(
                    "{:.3}, {:.3} ({})",
                    r.f_n_hz, r.zeta, r.dominant
                )),
                if m.notes.is_empty() {
                    String::new()
                } else {
                    format!("  [{}]", m.notes.join("; "))
                }
            );
        }
        if let Some(mm) = &self.model {
            let _ = writeln!(s, "model: {}", mm.source);
        }
        f.write_str(&s)
    }
}
