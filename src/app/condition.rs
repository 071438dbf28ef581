//! What several commands are told about the craft: the operating condition's overrides
//! (`--speed-kn`, `--hs`, `--tp`, `--spectrum`), the `--set key=value` changes, and the model
//! channels of a craft or of a trial's sensors.

use crate::craft::{Craft, SpectrumKind};
use crate::ingest::TrialRef;
use crate::model::channels::{craft_channels, map_channels, trial_channels};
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

/// The model channels for a craft and an optional trial.
pub fn model_channels(craft: &Craft, trial: Option<&TrialRef>) -> Result<Vec<ModelChannel>, Error> {
    match trial {
        None => Ok(map_channels(craft, &craft_channels(craft))?),
        Some(t) => Ok(trial_channels(craft, &t.load(None)?)?),
    }
}
