//! A sea trial: equally sampled channels plus metadata, in SI units.
//!
//! `Trial` is what every reader in [`crate::ingest`] produces and what [`crate::spectral`] and the
//! later stages consume. Samples are SI (Pa, m/s², m, rad); the unit the log used is kept only
//! for reporting ([`Channel::source_unit`]).

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::units::{Quantity, Unit};

/// Standard channel names of an SES trial (vertical accelerations positive up, cushion excess
/// pressures fore/mid/aft, bag pressure). Other names are kept and analysed like any channel.
pub const STANDARD_CHANNELS: [&str; 9] = [
    "acc_bow",
    "acc_cg",
    "acc_stern",
    "p_fwd",
    "p_mid",
    "p_aft",
    "p_bag",
    "panel_angle",
    "wave",
];

/// The analog anti-alias prefilter of a channel's recording chain: a Butterworth low-pass.
///
/// Checked where it is read ([`PrefilterSpec::check`]): order 1 to [`PrefilterSpec::MAX_ORDER`],
/// cutoff finite and positive. Against the sample rate it is checked when the trial is built
/// ([`PrefilterSpec::check_against_rate`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, try_from = "RawPrefilterSpec")]
pub struct PrefilterSpec {
    /// Filter order (the thesis chain: 4).
    pub order: u32,
    /// −3 dB cutoff frequency in Hz (the thesis chain: 40 Hz).
    pub cutoff_hz: f64,
}

/// A prefilter as written in a manifest, before [`PrefilterSpec::check`].
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPrefilterSpec {
    order: i64,
    cutoff_hz: f64,
}

impl TryFrom<RawPrefilterSpec> for PrefilterSpec {
    type Error = String;
    fn try_from(r: RawPrefilterSpec) -> Result<Self, String> {
        let order = u32::try_from(r.order).map_err(|_| {
            format!(
                "prefilter order {} is not in 1..={}",
                r.order,
                PrefilterSpec::MAX_ORDER
            )
        })?;
        let spec = PrefilterSpec {
            order,
            cutoff_hz: r.cutoff_hz,
        };
        spec.check()?;
        Ok(spec)
    }
}

impl PrefilterSpec {
    /// The highest order accepted. Analog anti-alias filters of DAQs are 2nd to 8th order;
    /// beyond ~12 the response at the corner is numerically meaningless in double precision
    /// (|H|² spans more than the f64 range over one decade).
    pub const MAX_ORDER: u32 = 12;
    /// The highest cutoff accepted, as a multiple of the sample rate. A prefilter above this is
    /// flat over the whole recorded band (and more likely a unit mistake, kHz for Hz).
    pub const MAX_CUTOFF_PER_FS: f64 = 100.0;
    /// The lowest cutoff accepted, as a fraction of the sample rate: a corner this far below
    /// Nyquist would leave nothing but the filter's own roll-off to analyse.
    pub const MIN_CUTOFF_PER_FS: f64 = 1e-3;

    /// Checks the order and cutoff on their own: order in 1..=[`Self::MAX_ORDER`], cutoff
    /// finite and positive. The message says what was expected.
    pub fn check(&self) -> Result<(), String> {
        if !(1..=Self::MAX_ORDER).contains(&self.order) {
            return Err(format!(
                "prefilter order {} is not in 1..={}",
                self.order,
                Self::MAX_ORDER
            ));
        }
        if !(self.cutoff_hz.is_finite() && self.cutoff_hz > 0.0) {
            return Err(format!(
                "prefilter cutoff_hz {} is not a positive finite frequency",
                self.cutoff_hz
            ));
        }
        Ok(())
    }

    /// Checks the cutoff against the sample rate `fs_hz`: between
    /// [`Self::MIN_CUTOFF_PER_FS`] and [`Self::MAX_CUTOFF_PER_FS`] times the rate.
    pub fn check_against_rate(&self, fs_hz: f64) -> Result<(), String> {
        self.check()?;
        let lo = Self::MIN_CUTOFF_PER_FS * fs_hz;
        let hi = Self::MAX_CUTOFF_PER_FS * fs_hz;
        if !(lo..=hi).contains(&self.cutoff_hz) {
            return Err(format!(
                "prefilter cutoff_hz {} is outside {lo} … {hi} Hz ({} … {} × the {fs_hz} Hz sample rate)",
                self.cutoff_hz,
                Self::MIN_CUTOFF_PER_FS,
                Self::MAX_CUTOFF_PER_FS
            ));
        }
        Ok(())
    }

    /// The thesis recording chain: 4th order, 40 Hz [Steen 1993, §2.1].
    pub const THESIS: PrefilterSpec = PrefilterSpec {
        order: 4,
        cutoff_hz: 40.0,
    };

    /// Parses `order=4, cutoff_hz=40` (also `4, 40` or `4 40`).
    pub fn parse(text: &str) -> Option<PrefilterSpec> {
        let mut order = None;
        let mut cutoff = None;
        let parts: Vec<&str> = text
            .split([',', ' ', ';'])
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        for (i, part) in parts.iter().enumerate() {
            if let Some((k, v)) = part.split_once('=') {
                match k.trim() {
                    "order" => order = v.trim().parse::<u32>().ok(),
                    "cutoff_hz" | "cutoff" | "fc" => cutoff = v.trim().parse::<f64>().ok(),
                    _ => return None,
                }
            } else if i == 0 {
                order = part.parse::<u32>().ok();
            } else if i == 1 {
                cutoff = part.parse::<f64>().ok();
            } else {
                return None;
            }
        }
        let spec = PrefilterSpec {
            order: order?,
            cutoff_hz: cutoff?,
        };
        spec.check().is_ok().then_some(spec)
    }
}

/// One recorded channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Channel name, e.g. `p_aft`.
    pub name: String,
    /// The quantity, which fixes the SI unit of `samples`.
    pub quantity: Quantity,
    /// The unit the log used; samples were multiplied by its SI factor on reading.
    pub source_unit: Unit,
    /// Samples in SI units, one per sample instant of the trial.
    pub samples: Vec<f64>,
    /// Longitudinal sensor position from the cushion centre, positive forward [m].
    pub x_m: Option<f64>,
    /// Analog prefilter of the recording chain, if known.
    pub prefilter: Option<PrefilterSpec>,
}

impl Channel {
    /// The channel's description (name, quantity, unit, position, prefilter) with no samples.
    pub fn clone_without_samples(&self) -> Channel {
        Channel {
            name: self.name.clone(),
            quantity: self.quantity,
            source_unit: self.source_unit,
            samples: Vec::new(),
            x_m: self.x_m,
            prefilter: self.prefilter,
        }
    }

    /// The unit symbol of the samples: SI, or the log's own spelling for a unit cobble does
    /// not convert ([`Unit::Given`], samples kept as logged).
    pub fn unit(&self) -> &str {
        if self.source_unit.is_known() {
            self.quantity.si_symbol()
        } else {
            self.source_unit.symbol()
        }
    }
}

/// Aft seal type of the craft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SealType {
    /// Flexible bag aft seal.
    Bag,
    /// Rigid planing panel aft seal.
    Panel,
}

impl SealType {
    /// Parses `bag` or `panel` (case-insensitive).
    pub fn parse(text: &str) -> Option<SealType> {
        match text.trim().to_ascii_lowercase().as_str() {
            "bag" => Some(SealType::Bag),
            "panel" => Some(SealType::Panel),
            _ => None,
        }
    }
}

/// What was logged about the trial besides the samples. All optional: a log need not say.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Metadata {
    /// Trial name (manifest entry or file stem).
    pub name: Option<String>,
    /// Craft identifier, e.g. `ses35_bag`.
    pub craft: Option<String>,
    /// Aft seal type.
    pub seal_type: Option<SealType>,
    /// Craft speed [kn].
    pub speed_kn: Option<f64>,
    /// Heading relative to the waves [deg], 0 = head seas.
    pub heading_deg: Option<f64>,
    /// Estimated significant wave height [m] (visual in the thesis trials).
    pub hs_m: Option<f64>,
    /// Mean excess cushion pressure p0 [Pa].
    pub p0_pa: Option<f64>,
    /// Date of the trial, as written.
    pub date: Option<String>,
    /// Free-form notes.
    pub notes: Option<String>,
    /// Every other `key: value` the log carried, kept verbatim.
    pub extra: BTreeMap<String, String>,
}

impl Metadata {
    /// Whether the log is synthetic: `synthetic = true` in its metadata (what `cobble synth`
    /// writes) or notes that say so.
    pub fn is_synthetic(&self) -> bool {
        self.extra.get("synthetic").is_some_and(|v| v == "true")
            || self
                .notes
                .as_deref()
                .is_some_and(|n| n.to_ascii_lowercase().contains("synthetic"))
    }
}

/// A gap in a record: samples missing between two contiguous runs (a DAQ restart). Only a trial
/// read with `--gaps split` has any; its samples are the runs one after the other.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gap {
    /// Index of the first sample after the gap.
    pub index: usize,
    /// Time of that sample [s].
    pub t_s: f64,
    /// Length of the gap [s]: the step across it less one sample interval.
    pub missing_s: f64,
}

/// A trial: channels of equal length sampled at `fs_hz`, plus metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// Where the trial was read from.
    pub source: PathBuf,
    /// Sample rate [Hz], from the time column (or given).
    pub fs_hz: f64,
    /// Time of the first sample [s].
    pub t0_s: f64,
    /// The channels, in file order.
    pub channels: Vec<Channel>,
    /// Trial metadata.
    pub metadata: Metadata,
    /// Gaps between contiguous runs, in order (empty for a gap-free record).
    pub gaps: Vec<Gap>,
}

impl Trial {
    /// The contiguous runs of samples, as index ranges (one run without gaps).
    pub fn runs(&self) -> Vec<std::ops::Range<usize>> {
        let mut starts: Vec<usize> = vec![0];
        starts.extend(self.gaps.iter().map(|g| g.index));
        starts.push(self.n_samples());
        starts.windows(2).map(|w| w[0]..w[1]).collect()
    }

    /// The trial without its samples (its head: channels, rate, start, metadata, gaps).
    pub fn clone_without_samples(&self) -> Trial {
        Trial {
            channels: self
                .channels
                .iter()
                .map(Channel::clone_without_samples)
                .collect(),
            source: self.source.clone(),
            metadata: self.metadata.clone(),
            gaps: self.gaps.clone(),
            ..*self
        }
    }

    /// The record in blocks of at most `len` samples, as a streamed log hands them out: each
    /// block's first sample index and one slice per channel.
    pub fn blocks(&self, len: usize) -> impl Iterator<Item = (usize, Vec<&[f64]>)> + '_ {
        let n = self.n_samples();
        (0..n).step_by(len.max(1)).map(move |start| {
            let end = (start + len.max(1)).min(n);
            let cols = self
                .channels
                .iter()
                .map(|c| &c.samples[start..end])
                .collect();
            (start, cols)
        })
    }

    /// Number of samples per channel (0 for a trial without channels).
    pub fn n_samples(&self) -> usize {
        self.channels.first().map_or(0, |c| c.samples.len())
    }

    /// Duration [s] = samples / fs.
    pub fn duration_s(&self) -> f64 {
        self.n_samples() as f64 / self.fs_hz
    }

    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// Index of the channel called `name`.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }

    /// Channel names, in order.
    pub fn channel_names(&self) -> Vec<&str> {
        self.channels.iter().map(|c| c.name.as_str()).collect()
    }

    /// The trial restricted to the named channels, in the order given. Errors with the list of
    /// channels present when one is missing.
    pub fn select(&self, names: &[String]) -> Result<Trial, MissingChannel> {
        let mut channels = Vec::with_capacity(names.len());
        for n in names {
            match self.channel(n) {
                Some(c) => channels.push(c.clone()),
                None => {
                    return Err(MissingChannel {
                        path: self.source.clone(),
                        channel: n.clone(),
                        present: self.channel_names().join(", "),
                    })
                }
            }
        }
        Ok(Trial {
            source: self.source.clone(),
            fs_hz: self.fs_hz,
            t0_s: self.t0_s,
            channels,
            metadata: self.metadata.clone(),
            gaps: self.gaps.clone(),
        })
    }
}

/// A requested channel that the trial does not have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: channel '{channel}' not found; channels present: {present}", path.display())]
pub struct MissingChannel {
    /// The trial's file.
    pub path: PathBuf,
    /// The channel asked for.
    pub channel: String,
    /// The channels the trial has, comma-separated.
    pub present: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefilter_spec_forms() {
        let want = PrefilterSpec {
            order: 4,
            cutoff_hz: 40.0,
        };
        assert_eq!(PrefilterSpec::parse("order=4, cutoff_hz=40"), Some(want));
        assert_eq!(PrefilterSpec::parse("4, 40"), Some(want));
        assert_eq!(PrefilterSpec::parse("4 40.0"), Some(want));
        assert_eq!(PrefilterSpec::parse("order=0, cutoff_hz=40"), None);
        assert_eq!(PrefilterSpec::parse("order=4"), None);
        assert_eq!(PrefilterSpec::parse("q=4, cutoff_hz=40"), None);
    }

    #[test]
    fn select_reports_present_channels() {
        let t = Trial {
            source: "x.csv".into(),
            fs_hz: 100.0,
            t0_s: 0.0,
            channels: vec![Channel {
                name: "p_aft".into(),
                quantity: Quantity::Pressure,
                source_unit: Unit::Pa,
                samples: vec![0.0; 4],
                x_m: None,
                prefilter: None,
            }],
            metadata: Metadata::default(),
            gaps: Vec::new(),
        };
        let e = t.select(&["p_fwd".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.csv: channel 'p_fwd' not found; channels present: p_aft"
        );
        assert_eq!(t.select(&["p_aft".into()]).unwrap().n_samples(), 4);
    }
}
