//! The model's channel map: which [`Output`] each named channel of a trial measures.
//!
//! `acc_*` → vertical acceleration at x; `p_bag` (or a `"bag"` sensor) → bag pressure; other
//! `p_*` → cushion pressure at x; `wave` → wave elevation at x (default 0). Positions come from
//! the trial (its `x_m`) and otherwise from the craft's `[sensors]` table (MODEL.md §15).

use super::response::Output;
use super::spectra::ModelChannel;
use super::ModelError;
use crate::craft::{Craft, SensorPos};
use crate::prefilter::Butterworth;
use crate::trial::PrefilterSpec;

/// A channel as a trial (or the craft's sensor table) names it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// The channel's name (a standard name such as `p_aft`, or the trial's).
    pub name: String,
    /// Position [m], if the trial gives one.
    pub x_m: Option<f64>,
    /// Prefilter, if the trial gives one.
    pub prefilter: Option<PrefilterSpec>,
}

/// The craft's default channel map: every sensor of its `[sensors]` table, standard order first.
pub fn craft_channels(craft: &Craft) -> Vec<ChannelSpec> {
    let mut names: Vec<&String> = craft.sensors.keys().collect();
    let rank = |n: &str| {
        crate::trial::STANDARD_CHANNELS
            .iter()
            .position(|s| *s == n)
            .unwrap_or(99)
    };
    names.sort_by_key(|n| (rank(n), (*n).clone()));
    names
        .into_iter()
        .map(|n| ChannelSpec {
            name: n.clone(),
            x_m: None,
            prefilter: None,
        })
        .collect()
}

/// Whether the model has an output for a channel of this name: `acc_*`, `p_*` (with `p_bag`),
/// `wave`, or a craft sensor that is the bag. A log's other channels (a motion unit's heave, a
/// GPS speed, a fan's rpm) are left out of a model comparison, not an error.
pub fn has_output(craft: &Craft, name: &str) -> bool {
    name.starts_with("acc_")
        || name.starts_with("p_")
        || name == "wave"
        || matches!(craft.sensors.get(name), Some(SensorPos::Keyword(k)) if k == "bag")
}

/// Maps channels to model outputs; a channel without a prefilter gets the craft's
/// `[prefilter]` (the recording chain).
pub fn map_channels(craft: &Craft, specs: &[ChannelSpec]) -> Result<Vec<ModelChannel>, ModelError> {
    let half = craft.cushion.length / 2.0;
    let default_pf = PrefilterSpec {
        order: craft.prefilter.order,
        cutoff_hz: craft.prefilter.cutoff_hz,
    };
    specs
        .iter()
        .map(|s| {
            let err = |detail: String| ModelError::Channel {
                channel: s.name.clone(),
                detail,
            };
            let sensor = craft.sensors.get(&s.name);
            let is_bag =
                s.name == "p_bag" || matches!(sensor, Some(SensorPos::Keyword(k)) if k == "bag");
            let x = s.x_m.or(match sensor {
                Some(SensorPos::At(x)) => Some(*x),
                _ => None,
            });
            let output = if is_bag {
                if craft.bag.is_none() {
                    return Err(err("bag pressure asked of a craft without a bag".into()));
                }
                Output::BagPressure
            } else if s.name.starts_with("acc_") {
                Output::Acceleration {
                    x: x.ok_or_else(|| {
                        err(
                            "no position: give x_m in the trial or a [sensors] entry in the craft"
                                .into(),
                        )
                    })?,
                }
            } else if s.name.starts_with("p_") {
                let x = x.ok_or_else(|| {
                    err(
                        "no position: give x_m in the trial or a [sensors] entry in the craft"
                            .into(),
                    )
                })?;
                if x.abs() > half * (1.0 + 1e-9) {
                    return Err(err(format!(
                        "pressure tap at x = {x} m lies outside the cushion (|x| ≤ {half})"
                    )));
                }
                Output::Pressure { x }
            } else if s.name == "wave" {
                Output::Wave {
                    x: x.unwrap_or(0.0),
                }
            } else {
                return Err(err(
                    "the model has no output for this channel (expected acc_*, p_*, p_bag or wave)"
                        .into(),
                ));
            };
            Ok(ModelChannel {
                name: s.name.clone(),
                output,
                prefilter: Some(Butterworth::from_spec(s.prefilter.unwrap_or(default_pf))),
            })
        })
        .collect()
}

/// The model channels of a loaded trial: its channel names, positions and prefilters.
pub fn trial_channels(
    craft: &Craft,
    trial: &crate::trial::Trial,
) -> Result<Vec<ModelChannel>, ModelError> {
    let specs: Vec<ChannelSpec> = trial
        .channels
        .iter()
        .map(|c| ChannelSpec {
            name: c.name.clone(),
            x_m: c.x_m,
            prefilter: c.prefilter,
        })
        .collect();
    map_channels(craft, &specs)
}
