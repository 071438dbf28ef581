//! What several commands are told about the craft: the operating condition's overrides
//! (`--speed-kn`, `--hs`, `--tp`, `--spectrum`), the `--set key=value` changes, and the model
//! channels of a craft or of a trial's sensors.

use crate::craft::{Craft, SpectrumKind};
use crate::ingest::{ReadAs, TrialRef};
use crate::model::channels::{craft_channels, has_output, map_channels, trial_channels};
use crate::model::spectra::ModelChannel;
use crate::model::Condition;
use crate::sea::{Spectrum, MPS_PER_KNOT};

use super::Error;

/// Operating-condition overrides of the craft file's own (`--speed-kn`, `--hs`, `--tp`,
/// `--spectrum`).
#[derive(Debug, Clone, Default)]
pub struct ConditionArgs {
    /// Speed [kn].
    pub speed_kn: Option<f64>,
    /// H_s [m].
    pub hs: Option<f64>,
    /// T_p [s].
    pub tp: Option<f64>,
    /// Spectrum family.
    pub spectrum: Option<SpectrumKind>,
}

impl ConditionArgs {
    /// The condition: the craft's, with the overrides applied.
    pub fn condition(&self, craft: &Craft) -> Result<Condition, Error> {
        let speed = self.speed_kn.unwrap_or(craft.operation.speed_kn);
        let hs = self.hs.unwrap_or(craft.sea.hs);
        let tp = self.tp.unwrap_or(craft.sea.tp);
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(Error::Usage(format!(
                "--speed-kn {speed}: expected a speed ≥ 0"
            )));
        }
        if !(hs.is_finite() && hs >= 0.0 && tp.is_finite() && tp > 0.0) {
            return Err(Error::Usage(format!(
                "--hs {hs} --tp {tp}: expected Hs ≥ 0 m and Tp > 0 s"
            )));
        }
        let sea = match self.spectrum.unwrap_or(craft.sea.spectrum) {
            SpectrumKind::Pm => Spectrum::pm(hs, tp),
            SpectrumKind::Jonswap => Spectrum::jonswap(hs, tp, craft.sea.jonswap_gamma),
        };
        Ok(Condition {
            u_mps: speed * MPS_PER_KNOT,
            sea,
        })
    }
}

/// The craft with `--set` changes applied; each change must name an existing number.
pub fn apply_sets(craft: &Craft, sets: &[(String, f64)]) -> Result<Craft, Error> {
    crate::craft::with_values(craft, sets).map_err(|e| Error::Usage(format!("--set {e}")))
}

/// The model channels for a craft and an optional trial (the trial's channels the model has
/// no output for left out).
pub fn model_channels(craft: &Craft, trial: Option<&TrialRef>) -> Result<Vec<ModelChannel>, Error> {
    match trial {
        None => Ok(map_channels(craft, &craft_channels(craft))?),
        Some(t) => {
            let (how, _) = modelled_read(craft, t, &ReadAs::default())?;
            Ok(trial_channels(craft, &t.load_as(&how)?)?)
        }
    }
}

/// The reading choices for comparing `tref` with the model of `craft`: `how` with the
/// channels the model has no output for ([`has_output`]: a motion unit's heave, a GPS speed, a
/// fan's rpm) left out, and their names, for the note that lists them. A log with no channel
/// the model describes is an error naming the trial, the file and the channels it has.
pub fn modelled_read(
    craft: &Craft,
    tref: &TrialRef,
    how: &ReadAs,
) -> Result<(ReadAs, Vec<String>), Error> {
    let stream = tref.open_stream(how)?;
    let names: Vec<String> = stream
        .head
        .channels
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let left: Vec<String> = names
        .iter()
        .filter(|n| !has_output(craft, n))
        .cloned()
        .collect();
    if left.len() == names.len() {
        let shown: Vec<&str> = names.iter().map(String::as_str).collect();
        return Err(Error::Usage(format!(
            "{}: no channel the model describes (acc_*, p_*, p_bag, wave); the log has {} (map DAQ names with --rename OLD=NEW or a manifest's rename)",
            tref.with_source(&stream.head.source),
            crate::text::first_five(&shown)
        )));
    }
    let mut how = how.clone();
    how.select.exclude.extend(left.iter().cloned());
    Ok((how, left))
}
