//! NI TDMS logs (LabVIEW, DIAdem, DAQmx loggers), read without a third-party crate.
//!
//! A TDMS file is a chain of segments. Each has a 28-byte lead-in (tag `TDSm`, a table of
//! contents, the version, the length of the rest of the segment and of its metadata), then the
//! metadata (objects `/`, `/'group'`, `/'group'/'channel'` with their properties and raw-data
//! indices), then raw data: chunks holding every active channel's values, contiguous or
//! interleaved. Metadata is incremental: a segment may reuse the previous object list, append to
//! it, or say an object's index "matches the previous one"; properties accumulate.
//!
//! The reader makes two passes. The first walks the segment chain reading only lead-ins and
//! metadata, so it knows every group before choosing one. The second reads the chosen group's
//! channels from the raw data. What cobble takes from the file:
//! - **channels**: the numeric channels of one group (`--group NAME`; by default the only group,
//!   or the first with a channel cobble knows by name). String channels are left out with a note;
//!   a timestamp channel, or a channel named `time_s`/`t`/`time`, is the time column;
//! - **units**: the channel property `unit_string` (or `unit`);
//! - **rate**: the waveform properties `wf_increment` [s] and `wf_start_offset` [s] when there is
//!   no time column; every channel that gives them must agree; `wf_start_time` is kept as the
//!   metadata `start_time` (ISO 8601, UTC);
//! - **scaling**: NI's `NI_Scale[i]_…` properties of type Linear and Polynomial, chained by their
//!   input sources, when `NI_Scaling_Status` is not `scaled`; other scale types are an error;
//! - **metadata**: the file's and then the group's properties (the group's win), as the
//!   key-value metadata of every format; channel properties `x_m` and `prefilter`.
//!
//! DAQmx raw data (the format-changing and digital-line scalers) is refused with an error naming
//! the channel. A last segment whose length says "not closed" (LabVIEW stopped mid-write) is read
//! up to the last whole chunk, with a note; anything else that does not add up is an error.

mod raw;
mod scaling;
mod segments;
mod types;

use std::collections::HashMap;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use super::error::{IngestError, Location};
use super::stream::RawHead;
use super::table::{bad_name, choose_group, is_time_name, parse_unit, time_factor, RawColumn};
use super::timebase::TimeBase;
use raw::Pick;
pub use raw::TdmsBlocks;
use scaling::scaling;
use segments::{scan, Object, Scan};
use types::{DataType, Prop};

/// The largest `|wf_start_offset|` accepted [s]: a century.
const MAX_START_OFFSET_S: f64 = 3.2e9;
/// The sample intervals accepted from `wf_increment` [s]: 1 ns to a day.
const INCREMENT_S: (f64, f64) = (1e-9, 86_400.0);

/// The TDMS groups of a file, in order of appearance, with their channels.
fn groups(objects: &[Object]) -> Vec<(String, Vec<usize>)> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    let mut slot_of: HashMap<&str, usize> = HashMap::new();
    for (i, o) in objects.iter().enumerate() {
        let Some(g) = &o.group else { continue };
        let slot = *slot_of.entry(g.as_str()).or_insert_with(|| {
            out.push((g.clone(), Vec::new()));
            out.len() - 1
        });
        if o.channel.is_some() {
            out[slot].1.push(i);
        }
    }
    out
}

/// A waveform time base (`wf_increment`, `wf_start_offset`) checked for being one a DAQ writes.
fn waveform(path: &Path, channel: &str, inc: f64, t0: f64) -> Result<TimeBase, IngestError> {
    let bad = |key: &str, value: f64, expected: String| IngestError::BadMetadata {
        path: path.to_path_buf(),
        key: format!("{channel}.{key}"),
        value: value.to_string(),
        expected,
    };
    if !(inc.is_finite() && (INCREMENT_S.0..=INCREMENT_S.1).contains(&inc)) {
        return Err(bad(
            "wf_increment",
            inc,
            format!(
                "a sample interval from {} to {} s",
                INCREMENT_S.0, INCREMENT_S.1
            ),
        ));
    }
    if !(t0.is_finite() && t0.abs() <= MAX_START_OFFSET_S) {
        return Err(bad(
            "wf_start_offset",
            t0,
            format!("a start offset within ±{MAX_START_OFFSET_S:e} s"),
        ));
    }
    Ok(TimeBase {
        fs_hz: 1.0 / inc,
        t0_s: t0,
    })
}

/// Opens a TDMS log for reading block by block: the first pass (lead-ins and metadata) and
/// the choice of group and channels; the raw data is read by [`TdmsBlocks`].
pub fn open(path: &Path, group: Option<&str>) -> Result<(RawHead, TdmsBlocks), IngestError> {
    let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let len = file.metadata().map_err(|e| IngestError::io(path, e))?.len();
    let mut file = BufReader::with_capacity(1 << 16, file);
    let Scan {
        objects,
        segments,
        mut notes,
    } = scan(path, &mut file, len)?;
    let all = groups(&objects);
    let named: Vec<(String, Vec<String>)> = all
        .iter()
        .map(|(g, ch)| {
            let names = ch
                .iter()
                .filter_map(|&c| objects[c].channel.clone())
                .collect();
            (g.clone(), names)
        })
        .collect();
    let chosen = &all[choose_group(path, &named, group, "TDMS group", &mut notes)?];
    let root = objects.iter().find(|o| o.path == "/");
    let group_obj = objects
        .iter()
        .find(|o| o.group.as_deref() == Some(&chosen.0) && o.channel.is_none());

    // metadata: the file's properties, then the group's (which win)
    let mut pairs: Vec<(String, String)> = Vec::new();
    let mut pair_at: HashMap<String, usize> = HashMap::new();
    for o in [root, group_obj].into_iter().flatten() {
        for (k, v) in &o.props {
            if k.starts_with("NI_") {
                continue;
            }
            match pair_at.get(k) {
                Some(&i) => pairs[i].1 = v.text(),
                None => {
                    pair_at.insert(k.clone(), pairs.len());
                    pairs.push((k.clone(), v.text()));
                }
            }
        }
    }

    // where each of the group's channels has values: (segment, entry) in file order
    let mut occurrences: HashMap<usize, Vec<(usize, usize)>> =
        chosen.1.iter().map(|&c| (c, Vec::new())).collect();
    for (s, seg) in segments.iter().enumerate() {
        for (e, entry) in seg.layout.iter().enumerate() {
            if let Some(list) = occurrences.get_mut(&entry.object) {
                list.push((s, e));
            }
        }
    }

    // the channels to read and how
    let mut picks: Vec<Pick> = Vec::new();
    let mut columns: Vec<RawColumn> = Vec::new();
    let mut time_pick: Option<usize> = None;
    let mut time_scale = 1.0;
    let mut rate: Option<(TimeBase, String)> = None;
    for &c in &chosen.1 {
        let obj = &objects[c];
        let name = obj.channel.clone().expect("a channel");
        if let Some(why) = bad_name(&name) {
            return Err(IngestError::BadHeader {
                path: path.to_path_buf(),
                location: Location::Sample(0),
                detail: format!("channel {} {why}", crate::text::quote_input(&obj.path)),
            });
        }
        let occ = occurrences.remove(&c).unwrap_or_default();
        let mut types = occ.iter().map(|&(s, e)| segments[s].layout[e].index.dtype);
        let dtype = types.next();
        if let (Some(first), Some(other)) = (dtype, types.find(|&t| Some(t) != dtype)) {
            return Err(IngestError::NotNumeric {
                path: path.to_path_buf(),
                channel: name,
                found: format!(
                    "{} in one segment and {} in another",
                    first.name(),
                    other.name()
                ),
            });
        }
        if dtype == Some(DataType::String) {
            notes.push(format!("string channel '{name}' left out"));
            continue;
        }
        let unit_text = obj
            .prop("unit_string")
            .or_else(|| obj.prop("unit"))
            .map(Prop::text)
            .filter(|u| !u.trim().is_empty());
        if let Some(inc) = obj.prop("wf_increment") {
            let inc = inc.num().unwrap_or(f64::NAN);
            let t0 = obj
                .prop("wf_start_offset")
                .map_or(Some(0.0), Prop::num)
                .unwrap_or(f64::NAN);
            let tb = waveform(path, &name, inc, t0)?;
            match &rate {
                None => rate = Some((tb, name.clone())),
                Some((r, _))
                    if (tb.fs_hz - r.fs_hz).abs() > 1e-9 * r.fs_hz
                        || (tb.t0_s - r.t0_s).abs() > 1e-9 / r.fs_hz =>
                {
                    return Err(IngestError::TimeBaseMismatch {
                        path: path.to_path_buf(),
                        channel: name,
                        t0: tb.t0_s,
                        fs_hz: tb.fs_hz,
                        t0_ref: r.t0_s,
                        fs_ref: r.fs_hz,
                    })
                }
                Some(_) => {}
            }
            if let Some(start) = obj.prop("wf_start_time") {
                pairs.retain(|(k, _)| k != "start_time");
                pairs.push(("start_time".into(), start.text()));
            }
        }
        let is_time = is_time_name(&name) || dtype == Some(DataType::Timestamp);
        let mut pick = Pick::new(name.clone(), None);
        pick.dtype = dtype;
        pick.occurrences = occ;
        if is_time {
            if let Some(t) = time_pick {
                return Err(IngestError::AmbiguousTime {
                    path: path.to_path_buf(),
                    first: picks[t].name.clone(),
                    second: name,
                });
            }
            if dtype != Some(DataType::Timestamp) {
                time_scale = time_factor(&name, unit_text.as_deref()).map_err(|detail| {
                    IngestError::BadHeader {
                        path: path.to_path_buf(),
                        location: Location::Sample(0),
                        detail,
                    }
                })?;
            }
            time_pick = Some(picks.len());
            picks.push(pick);
            continue;
        }
        for (key, pair) in [("x_m", "x_m"), ("prefilter", "prefilter")] {
            if let Some(v) = obj.prop(key) {
                pairs.push((format!("{name}.{pair}"), v.text()));
            }
        }
        let unit = unit_text.map(|u| parse_unit(path, &name, &u)).transpose()?;
        let levels: Vec<&Object> = [Some(obj), group_obj, root].into_iter().flatten().collect();
        pick.scales = scaling(path, &name, &levels)?;
        pick.column = Some(columns.len());
        picks.push(pick);
        columns.push(RawColumn {
            name,
            unit,
            values: Vec::new(),
        });
    }

    // every picked channel's length from the raw-data indices (before any data is read); each
    // run's values × chunks is at most the file's bytes, so the sums cannot overflow
    let total = |p: &Pick| -> u64 {
        p.occurrences
            .iter()
            .map(|&(s, e)| segments[s].layout[e].index.values * segments[s].chunks)
            .sum()
    };
    let counts: Vec<u64> = picks.iter().map(total).collect();
    let reference = picks.iter().position(|p| p.column.is_some()).unwrap_or(0);
    if counts.iter().all(|&n| n == 0) || columns.is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: format!(
                "no samples in group '{}'",
                crate::text::quote_input(&chosen.0)
            ),
        });
    }
    if let Some(k) = (0..picks.len()).find(|&k| counts[k] != counts[reference]) {
        return Err(IngestError::LengthMismatch {
            path: path.to_path_buf(),
            channel: picks[k].name.clone(),
            found: counts[k] as usize,
            expected: counts[reference] as usize,
        });
    }
    let head = RawHead {
        path: path.to_path_buf(),
        heads: columns.iter().map(|c| (c.name.clone(), c.unit)).collect(),
        has_time: time_pick.is_some(),
        // beside a time channel too: the stream refuses the two when they disagree
        time_base: rate.map(|(tb, _)| tb),
        pairs,
        notes,
    };
    let blocks = TdmsBlocks {
        path: path.to_path_buf(),
        file: file.into_inner(),
        segments,
        picks,
        time_pick,
        time_scale,
        time_t0: None,
        n_columns: columns.len(),
        emitted: 0,
        rows: counts[reference] as usize,
    };
    Ok((head, blocks))
}
