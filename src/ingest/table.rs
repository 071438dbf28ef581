//! The format-independent middle of ingest: raw numeric columns to a validated [`Trial`].

use std::collections::HashSet;
use std::path::PathBuf;

use super::error::{IngestError, Location};
use super::meta::{parse_pairs, ChannelInfo};
use super::timebase::TimeBase;
use super::IngestOptions;
use crate::trial::{Channel, Metadata};
use crate::units::{default_unit_for, Quantity, Unit};

/// One numeric column as read, before unit conversion.
#[derive(Debug, Clone, PartialEq)]
pub struct RawColumn {
    /// Channel name (header text without the unit bracket).
    pub name: String,
    /// Unit declared next to the name in the log (`p_aft [mmWc]`), if any.
    pub unit: Option<Unit>,
    /// Values in the declared unit. Readers have already rejected non-numbers and NaN/Inf.
    pub values: Vec<f64>,
}

/// How to name the location of row `i` in error messages.
#[derive(Debug, Clone, PartialEq)]
pub enum RowLocations {
    /// Text rows on consecutive lines starting at `first` (1-based).
    Contiguous {
        /// Line of row 0.
        first: u64,
    },
    /// Text rows on the given lines (comments or blank lines in between).
    Lines(Vec<u64>),
    /// Sample indices (binary formats).
    Samples,
    /// Sample indices from this one on (a block of a streamed binary log).
    SamplesFrom(usize),
}

impl RowLocations {
    /// The location of row `i`.
    pub fn of(&self, i: usize) -> Location {
        match self {
            RowLocations::Contiguous { first } => Location::Line(first + i as u64),
            RowLocations::Lines(l) => Location::Line(l[i]),
            RowLocations::Samples => Location::Sample(i),
            RowLocations::SamplesFrom(first) => Location::Sample(first + i),
        }
    }
}

/// Everything a reader found in a log, not yet validated as a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct RawTable {
    /// The log file.
    pub path: PathBuf,
    /// Time column [s], if the log has one.
    pub time: Option<Vec<f64>>,
    /// The rate and start the file states without a time column (TDMS waveform properties),
    /// used when `time` is `None`.
    pub time_base: Option<TimeBase>,
    /// How to name rows in errors.
    pub rows: RowLocations,
    /// Channel columns.
    pub columns: Vec<RawColumn>,
    /// Key-value metadata in file order.
    pub pairs: Vec<(String, String)>,
    /// What the reader chose to leave out or reinterpret (an unnamed index column), kept in the
    /// trial's metadata as `ingest_note` so that `info` shows it.
    pub notes: Vec<String>,
}

/// Names accepted for the time column (any letter case), in order of preference.
pub const TIME_COLUMNS: [&str; 5] = ["time_s", "t", "time", "timestamp", "datetime"];

/// Whether a header name is a time column name (`time_s`, `t`, `time`, `timestamp`,
/// `datetime`, any letter case).
pub fn is_time_name(name: &str) -> bool {
    TIME_COLUMNS.iter().any(|t| t.eq_ignore_ascii_case(name))
}

/// The factor that turns a time column's values into seconds, from its header unit (`s`, `ms`,
/// `us`/`µs`, `min`); `Err` says what was expected. A name that says seconds (`time_s`) takes
/// only `s`.
pub fn time_factor(name: &str, unit: Option<&str>) -> Result<f64, String> {
    let Some(u) = unit else {
        return Ok(1.0);
    };
    let f = match u.trim() {
        "s" => 1.0,
        "ms" => 1e-3,
        "us" | "µs" | "μs" => 1e-6,
        "min" => 60.0,
        _ => {
            return Err(format!(
                "time column '{name}' in [{u}]: expected s, ms, us or min"
            ))
        }
    };
    if name.eq_ignore_ascii_case("time_s") && f != 1.0 {
        return Err(format!(
            "time column '{name}' says seconds but its unit is [{u}]; rename it or use [s]"
        ));
    }
    Ok(f)
}

/// Why a channel name cannot be used, if it cannot: empty, or holding a control character (a
/// line break inside a quoted header cell, a NUL), which no message or table could show on one
/// line.
pub fn bad_name(name: &str) -> Option<String> {
    if name.is_empty() {
        Some("has no name".into())
    } else if name.chars().any(char::is_control) {
        Some(format!(
            "has a name with a control character (a line break inside a quoted cell?): '{}'",
            crate::text::escape_controls(name)
        ))
    } else {
        None
    }
}

/// Splits a header cell `name [unit]` into the name and the unit text.
pub fn split_header(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim();
    if let (Some(open), true) = (cell.rfind('['), cell.ends_with(']')) {
        let name = cell[..open].trim().to_string();
        let unit = cell[open + 1..cell.len() - 1].trim().to_string();
        (name, Some(unit))
    } else {
        (cell.to_string(), None)
    }
}

/// Resolves a header unit text for `channel`: a unit cobble converts, or one it carries as given
/// ([`Unit::parse_or_given`]); an [`IngestError::UnknownUnit`] only for text that cannot be a
/// unit. Whether the channel may be in a unit cobble does not convert is decided in
/// [`resolve`], which knows the channel's role.
pub fn parse_unit(path: &std::path::Path, channel: &str, text: &str) -> Result<Unit, IngestError> {
    Unit::parse_or_given(text).ok_or_else(|| IngestError::UnknownUnit {
        path: path.to_path_buf(),
        channel: channel.to_string(),
        unit: crate::text::quote_input(text),
    })
}

fn merge_metadata(base: &mut Metadata, over: &Metadata) {
    macro_rules! take {
        ($($f:ident),*) => { $( if over.$f.is_some() { base.$f = over.$f.clone(); } )* };
    }
    take!(
        name,
        craft,
        seal_type,
        speed_kn,
        heading_deg,
        hs_m,
        p0_pa,
        date,
        notes
    );
    for (k, v) in &over.extra {
        base.extra.insert(k.clone(), v.clone());
    }
}

/// The group to read from a file with several (TDMS groups, MDF4 channel groups): `wanted` by
/// name, else the first with a channel cobble knows by name, else the first with any channel.
/// `groups` holds each group's name and channel names, in file order; `kind` names them in the
/// note ("TDMS group") that lists the others when there are several.
pub fn choose_group(
    path: &std::path::Path,
    groups: &[(String, Vec<String>)],
    wanted: Option<&str>,
    kind: &str,
    notes: &mut Vec<String>,
) -> Result<usize, IngestError> {
    // at most five names: a file may hold 10⁵ groups
    let list = || {
        let names: Vec<String> = groups
            .iter()
            .take(6)
            .map(|(n, _)| crate::text::quote_input(n))
            .collect();
        let mut s = names.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
        if groups.len() > 5 {
            s.push_str(&format!(" and {} more", groups.len() - 5));
        }
        s
    };
    // `group N` (0-based, file order) names a group whatever its name, as the generated names do
    let by_number = |g: &str| {
        g.strip_prefix("group ")
            .and_then(|n| n.trim().parse::<usize>().ok())
            .filter(|&n| n < groups.len())
    };
    let chosen = match wanted {
        Some(g) => groups
            .iter()
            .position(|(n, _)| n == g)
            .or_else(|| by_number(g))
            .ok_or_else(|| IngestError::NoSuchGroup {
                path: path.to_path_buf(),
                group: crate::text::quote_input(g),
                available: format!(
                    "{} (or group 0 to group {})",
                    list(),
                    groups.len().saturating_sub(1)
                ),
            })?,
        None => groups
            .iter()
            .position(|(_, ch)| ch.iter().any(|n| default_unit_for(n).is_some()))
            .or_else(|| groups.iter().position(|(_, ch)| !ch.is_empty()))
            .ok_or_else(|| IngestError::Empty {
                path: path.to_path_buf(),
                what: format!("no channels in any {kind}"),
            })?,
    };
    if groups.len() > 1 {
        notes.push(format!(
            "{kind} '{}' of {} ({}); choose another with --group",
            crate::text::quote_input(&groups[chosen].0),
            groups.len(),
            list()
        ));
    }
    Ok(chosen)
}

/// What a log's header and metadata say about its channels, resolved against the options
/// (manifest units, positions, prefilters, metadata): the part of validation that needs no
/// samples, shared by the whole-file and the streaming readers.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The channels with their units, positions and prefilters, without samples.
    pub channels: Vec<Channel>,
    /// The factor from each column's unit to SI.
    pub factors: Vec<f64>,
    /// The trial metadata (the log's, then the options').
    pub metadata: Metadata,
    /// The rate the options or the metadata give (`--fs`, `fs_hz`) [Hz].
    pub given_fs_hz: Option<f64>,
}

/// Resolves the columns `heads` (name, unit in the header) and the metadata `pairs` of the log
/// at `path`; `notes` go to the metadata as `ingest_note`.
pub fn resolve(
    path: &std::path::Path,
    heads: &[(String, Option<Unit>)],
    pairs: &[(String, String)],
    notes: &[String],
    options: &IngestOptions,
) -> Result<Resolved, IngestError> {
    let path_buf = || path.to_path_buf();
    let parsed = parse_pairs(path, pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())))?;
    if heads.is_empty() {
        return Err(IngestError::Empty {
            path: path_buf(),
            what: "no channel columns".into(),
        });
    }
    let mut seen = HashSet::new();
    for (name, _) in heads {
        if !seen.insert(name.as_str()) {
            return Err(IngestError::DuplicateChannel {
                path: path_buf(),
                channel: name.clone(),
            });
        }
    }
    let empty = ChannelInfo::default();
    let mut notes = notes.to_vec();
    let mut channels = Vec::with_capacity(heads.len());
    let mut factors = Vec::with_capacity(heads.len());
    for (name, header_unit) in heads {
        let from_manifest = options.channels.get(name).unwrap_or(&empty);
        let from_file = parsed.channels.get(name).unwrap_or(&empty);
        if let (Some(a), Some(b)) = (header_unit, from_file.unit) {
            if *a != b {
                return Err(IngestError::BadMetadata {
                    path: path_buf(),
                    key: format!("{name}.unit"),
                    value: b.to_string(),
                    expected: format!("the unit the header gives, {a} (make them agree)"),
                });
            }
        }
        let in_log = header_unit.or(from_file.unit);
        if let (Some(a), Some(b)) = (in_log, from_manifest.unit) {
            if a != b {
                return Err(IngestError::UnitConflict {
                    path: path_buf(),
                    channel: name.clone(),
                    in_log: a.to_string(),
                    in_manifest: b.to_string(),
                });
            }
        }
        let unit = in_log
            .or(from_manifest.unit)
            .or_else(|| default_unit_for(name))
            .unwrap_or(Unit::One);
        // A channel whose name gives it a role in the model (p_*, acc_*, wave, panel_angle)
        // must be in a unit cobble converts; any other channel may carry its own (kn, rpm).
        if let Some(implied) = default_unit_for(name) {
            let want = implied.quantity();
            if !unit.is_known() {
                return Err(IngestError::UnconvertedUnit {
                    path: path_buf(),
                    channel: name.clone(),
                    unit: crate::text::quote_input(unit.symbol()),
                    quantity: quantity_word(want),
                    accepted: units_of(want),
                });
            }
            if unit.quantity() != want && unit.quantity() != Quantity::Dimensionless {
                notes.push(format!(
                    "channel '{name}' is in {unit}, {} {}, though its name says {}",
                    article(unit.quantity()),
                    quantity_word(unit.quantity()),
                    quantity_word(want)
                ));
            }
        }
        let quantity: Quantity = unit.quantity();
        let prefilter = from_manifest
            .prefilter
            .or(options.prefilter)
            .or(from_file.prefilter)
            .or(parsed.prefilter);
        if let (Some(a), Some(b)) = (from_file.x_m, from_manifest.x_m) {
            // the same sensor written to 1 mm in one place and to more digits in the other
            if !(a.is_finite() && b.is_finite() && (a - b).abs() <= 1e-3) {
                return Err(IngestError::PositionConflict {
                    path: path_buf(),
                    channel: name.clone(),
                    in_log: a,
                    in_manifest: b,
                });
            }
        }
        let x_m = from_manifest.x_m.or(from_file.x_m);
        if let Some(x) = x_m.filter(|x| !x.is_finite()) {
            return Err(IngestError::BadMetadata {
                path: path_buf(),
                key: format!("{name}.x_m"),
                value: x.to_string(),
                expected: "a finite position in m".into(),
            });
        }
        factors.push(unit.to_si_factor());
        channels.push(Channel {
            x_m,
            prefilter,
            name: name.clone(),
            quantity,
            source_unit: unit,
            samples: Vec::new(),
        });
    }
    // Positions and prefilters may name channels the log lacks: that is a manifest shared
    // by logs with different channel sets, not an error.

    let mut metadata = match &options.metadata_defaults {
        Some(d) => {
            let mut m = d.clone();
            merge_metadata(&mut m, &parsed.metadata);
            m
        }
        None => parsed.metadata,
    };
    if let Some(over) = &options.metadata {
        merge_metadata(&mut metadata, over);
    }
    if metadata.name.is_none() {
        metadata.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    }
    if !notes.is_empty() {
        metadata
            .extra
            .insert("ingest_note".into(), notes.join("; "));
    }
    Ok(Resolved {
        channels,
        factors,
        metadata,
        given_fs_hz: options.fs_hz.or(parsed.fs_hz),
    })
}

/// A quantity in words, for messages.
fn quantity_word(q: Quantity) -> &'static str {
    match q {
        Quantity::Pressure => "pressure",
        Quantity::Acceleration => "acceleration",
        Quantity::Length => "length",
        Quantity::Angle => "angle",
        Quantity::Time => "time",
        Quantity::Dimensionless => "dimensionless",
    }
}

fn article(q: Quantity) -> &'static str {
    match q {
        Quantity::Acceleration | Quantity::Angle => "an",
        _ => "a",
    }
}

/// The units cobble converts for quantity `q`, comma-separated.
fn units_of(q: Quantity) -> String {
    Unit::ALL
        .iter()
        .filter(|u| u.quantity() == q)
        .map(|u| u.symbol())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The time base from what the file states (`stated`: its time column's or its waveform
/// properties' rate, and how to name it) and what is given (`--fs`, `fs_hz`): they must agree
/// within 1 %; a log with neither is an error listing its columns.
pub fn decide_rate(
    path: &std::path::Path,
    stated: Option<(TimeBase, &str)>,
    given: Option<f64>,
    heads: &[(String, Option<Unit>)],
) -> Result<TimeBase, IngestError> {
    match (stated, given) {
        (Some((tb, what)), Some(fs)) => {
            if !(fs.is_finite() && (fs - tb.fs_hz).abs() <= 0.01 * tb.fs_hz) {
                return Err(IngestError::BadMetadata {
                    path: path.to_path_buf(),
                    key: "fs_hz (or --fs)".into(),
                    value: fs.to_string(),
                    expected: format!(
                        "{what}, {} Hz (or leave it out)",
                        crate::units::short(tb.fs_hz)
                    ),
                });
            }
            Ok(tb)
        }
        (Some((tb, _)), None) => Ok(tb),
        (None, Some(fs)) => {
            if !(fs.is_finite() && fs > 0.0) {
                return Err(IngestError::BadSampleRate {
                    path: path.to_path_buf(),
                    fs_hz: fs,
                });
            }
            Ok(TimeBase {
                fs_hz: fs,
                t0_s: 0.0,
            })
        }
        (None, None) => Err(IngestError::NoTimeColumn {
            columns: heads
                .iter()
                .map(|c| c.0.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            path: path.to_path_buf(),
        }),
    }
}

/// Checks every channel's prefilter against the sample rate `fs_hz`.
pub fn check_prefilters(
    path: &std::path::Path,
    channels: &[Channel],
    fs_hz: f64,
) -> Result<(), IngestError> {
    for c in channels {
        if let Some(pf) = &c.prefilter {
            if let Err(detail) = pf.check_against_rate(fs_hz) {
                return Err(IngestError::BadPrefilter {
                    path: path.to_path_buf(),
                    channel: c.name.clone(),
                    detail,
                });
            }
        }
    }
    Ok(())
}

/// Converts `samples` of channel `name` to SI by `factor`, refusing a sample beyond
/// [`super::MAX_ABS_SAMPLE`] (named by `location`, with its value in the log's unit).
pub fn to_si(
    path: &std::path::Path,
    name: &str,
    samples: &mut [f64],
    factor: f64,
    location: &dyn Fn(usize) -> Location,
) -> Result<(), IngestError> {
    if factor != 1.0 {
        samples.iter_mut().for_each(|v| *v *= factor);
    }
    if let Some(i) = samples.iter().position(|v| v.abs() > super::MAX_ABS_SAMPLE) {
        return Err(IngestError::OutOfRange {
            path: path.to_path_buf(),
            location: location(i),
            channel: name.to_string(),
            value: samples[i] / factor,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(cols: Vec<RawColumn>, time: Option<Vec<f64>>) -> RawTable {
        RawTable {
            path: "t.csv".into(),
            time,
            time_base: None,
            rows: RowLocations::Contiguous { first: 2 },
            columns: cols,
            pairs: vec![],
            notes: vec![],
        }
    }

    fn col(name: &str, unit: Option<Unit>, v: &[f64]) -> RawColumn {
        RawColumn {
            name: name.into(),
            unit,
            values: v.to_vec(),
        }
    }

    #[test]
    fn header_cells() {
        assert_eq!(
            split_header(" p_aft [mmWc] "),
            ("p_aft".into(), Some("mmWc".into()))
        );
        assert_eq!(split_header("acc_bow"), ("acc_bow".into(), None));
    }

    #[test]
    fn units_convert_and_defaults_apply() {
        let t = table(
            vec![
                col("p_aft", Some(Unit::MmWc), &[1.0, 2.0]),
                col("acc_bow", Some(Unit::G), &[1.0, 0.0]),
                col("p_fwd", None, &[3.0, 4.0]),
                col("rpm", None, &[1.0, 1.0]),
            ],
            Some(vec![0.0, 0.01]),
        )
        .into_trial(&IngestOptions::default())
        .unwrap();
        assert_eq!(t.channels[0].samples, vec![9.80665, 19.6133]);
        assert_eq!(t.channels[0].unit(), "Pa");
        assert_eq!(t.channels[1].samples[0], 9.80665);
        assert_eq!(t.channels[2].source_unit, Unit::Pa);
        assert_eq!(t.channels[3].quantity, Quantity::Dimensionless);
        assert!((t.fs_hz - 100.0).abs() < 1e-9);
        assert_eq!(t.metadata.name.as_deref(), Some("t"));
    }

    #[test]
    fn manifest_unit_conflict_is_an_error() {
        let mut opts = IngestOptions::default();
        opts.channels.insert(
            "p_aft".into(),
            ChannelInfo {
                unit: Some(Unit::Pa),
                ..Default::default()
            },
        );
        let e = table(
            vec![col("p_aft", Some(Unit::MmWc), &[1.0, 2.0])],
            Some(vec![0.0, 0.01]),
        )
        .into_trial(&opts)
        .unwrap_err();
        assert!(matches!(e, IngestError::UnitConflict { .. }), "{e}");
    }

    #[test]
    fn duplicates_and_missing_time() {
        let e = table(
            vec![col("a", None, &[1.0, 2.0]), col("a", None, &[1.0, 2.0])],
            Some(vec![0.0, 0.01]),
        )
        .into_trial(&IngestOptions::default())
        .unwrap_err();
        assert_eq!(e.to_string(), "t.csv: channel 'a' appears twice");
        let e = table(vec![col("a", None, &[1.0, 2.0])], None)
            .into_trial(&IngestOptions::default())
            .unwrap_err();
        assert!(matches!(e, IngestError::NoTimeColumn { .. }), "{e}");
        let ok = table(vec![col("a", None, &[1.0, 2.0])], None)
            .into_trial(&IngestOptions {
                fs_hz: Some(50.0),
                ..Default::default()
            })
            .unwrap();
        assert_eq!(ok.fs_hz, 50.0);
    }
}
