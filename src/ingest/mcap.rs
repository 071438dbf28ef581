//! MCAP logs with JSON-encoded messages (the `mcap` crate's sans-io linear reader).
//!
//! Two layouts, which may be mixed:
//! - **samples topic** (e.g. `/trial/samples`): each message is `{"t": s, "<channel>": value, …}`
//!   and carries every channel of that topic;
//! - **sensor topics** `/sensors/<channel>`: each message is `{"t": s, "value": v}`.
//!
//! `t` is seconds; a message without it uses its log time. Metadata records named `trial` carry
//! the trial metadata, a record named `channels` the keys `<channel>.unit`, `<channel>.x_m` and
//! `<channel>.prefilter`; channel-record metadata `unit`/`units` also give a sensor's unit.
//! Chunks may be zstd, lz4 or uncompressed. Chunk CRCs are checked *before* a chunk's messages
//! are used, and any damage (a bad CRC, a failed decompression, a file cut short) is an error:
//! a trial is never built from part of a file.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::error::{IngestError, Location};
use super::stream::{BlockSource, RawBlock, RawHead, BLOCK_ROWS};
use super::table::{parse_unit, RowLocations};
use super::timebase::{median_step, TimeBase, TimeChecker};
use super::GapPolicy;

/// One topic being read: its pending time stamps and channel values (read, not yet handed
/// out), the messages decoded so far and the check of its time base.
struct Stream {
    topic: String,
    time: Vec<f64>,
    /// For a sensor topic, one entry named after the sensor, read from `value`.
    channels: Vec<(String, Vec<f64>)>,
    sensor: Option<String>,
    unit: Option<String>,
    /// Messages decoded so far (the index of the next one).
    count: usize,
    /// Messages the first pass counted.
    total: usize,
    checker: Option<TimeChecker>,
}

/// The largest record, and the largest decompressed chunk, cobble reads [bytes] (256 MiB;
/// loggers write chunks of a few MiB).
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// A JSON object that refuses a key given twice (serde_json keeps the last silently).
struct UniqueObject(serde_json::Map<String, serde_json::Value>);

impl<'de> serde::Deserialize<'de> for UniqueObject {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = UniqueObject;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<UniqueObject, A::Error> {
                let mut m = serde_json::Map::new();
                while let Some((k, v)) = a.next_entry::<String, serde_json::Value>()? {
                    if m.contains_key(&k) {
                        return Err(serde::de::Error::custom(format!("key '{k}' appears twice")));
                    }
                    m.insert(k, v);
                }
                Ok(UniqueObject(m))
            }
        }
        d.deserialize_map(V)
    }
}

/// An MCAP file read record by record.
struct Walker {
    path: PathBuf,
    source: BufReader<File>,
    reader: LinearReader,
    /// Messages seen (for errors).
    messages: usize,
}

impl Walker {
    fn open(path: &Path) -> Result<Walker, IngestError> {
        let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
        // Lengths in the file are claims: no record, and no chunk once decompressed, may exceed
        // MAX_RECORD_BYTES, so a damaged length field cannot make the reader allocate more.
        let options = LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD_BYTES)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true);
        Ok(Walker {
            path: path.to_path_buf(),
            source: BufReader::with_capacity(1 << 20, file),
            reader: LinearReader::new_with_options(options),
            messages: 0,
        })
    }

    /// The damage error after the messages seen (the decoder's message quotes the file's
    /// bytes, a compression name: kept on one line).
    fn damaged(&self, detail: String) -> IngestError {
        IngestError::Mcap {
            path: self.path.clone(),
            messages: self.messages,
            detail: crate::text::escape_controls(&detail),
        }
    }

    /// The next record, `None` at the end of the file.
    fn next_record(&mut self) -> Result<Option<Record<'static>>, IngestError> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Err(e) => {
                    let detail = e.to_string();
                    return Err(self.damaged(detail));
                }
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let n = loop {
                        match self.source.read(self.reader.insert(need)) {
                            Ok(n) => break n,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                            Err(e) => return Err(IngestError::io(&self.path, e)),
                        }
                    };
                    self.reader.notify_read(n);
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    let parsed = mcap::parse_record(opcode, data).map(Record::into_owned);
                    return match parsed {
                        Ok(r) => {
                            if matches!(r, Record::Message { .. }) {
                                self.messages += 1;
                            }
                            Ok(Some(r))
                        }
                        Err(e) => {
                            let detail = e.to_string();
                            Err(self.damaged(detail))
                        }
                    };
                }
            }
        }
        Ok(None)
    }
}

/// Opens an MCAP log for reading block by block. A first pass over the records gathers the
/// channels, the metadata (wherever it is in the file), each topic's message count and the
/// channels of each samples topic (its first message), and checks every chunk; the messages
/// are then read by [`McapBlocks`].
pub fn open(path: &Path) -> Result<(RawHead, McapBlocks), IngestError> {
    let mut walker = Walker::open(path)?;
    let mut streams: BTreeMap<u16, Stream> = BTreeMap::new();
    let mut skipped: BTreeSet<u16> = BTreeSet::new();
    let mut pairs: Vec<(String, String)> = Vec::new();
    let mut channel_pairs: Vec<(String, String)> = Vec::new();
    while let Some(record) = walker.next_record()? {
        match record {
            Record::Channel(ch) => {
                if ch.message_encoding != "json" {
                    skipped.insert(ch.id);
                    continue;
                }
                let sensor = ch.topic.strip_prefix("/sensors/").map(str::to_string);
                if sensor
                    .as_deref()
                    .is_some_and(|n| n.contains('/') || super::table::bad_name(n).is_some())
                {
                    return Err(IngestError::McapMessage {
                        path: path.to_path_buf(),
                        topic: ch.topic.clone(),
                        location: Location::Message(0),
                        detail: "expected a sensor topic /sensors/<channel> with a channel name"
                            .into(),
                    });
                }
                let unit = ch
                    .metadata
                    .get("unit")
                    .or_else(|| ch.metadata.get("units"))
                    .cloned();
                streams.entry(ch.id).or_insert(Stream {
                    topic: ch.topic.clone(),
                    time: Vec::new(),
                    channels: sensor.iter().map(|s| (s.clone(), Vec::new())).collect(),
                    sensor,
                    unit,
                    count: 0,
                    total: 0,
                    checker: None,
                });
            }
            Record::Message { header, data } => {
                if skipped.contains(&header.channel_id) {
                    continue;
                }
                let Some(stream) = streams.get_mut(&header.channel_id) else {
                    walker.messages -= 1;
                    return Err(walker.damaged(format!(
                        "message for unknown channel id {}",
                        header.channel_id
                    )));
                };
                if stream.total == 0 {
                    // the channels of a samples topic: those of its first message
                    push_message(path, stream, header.log_time, &data)?;
                    stream.time.clear();
                    stream.channels.iter_mut().for_each(|c| c.1.clear());
                    stream.count = 0;
                }
                stream.total += 1;
            }
            Record::Metadata(m) => {
                let target = match m.name.as_str() {
                    "trial" => &mut pairs,
                    "channels" => &mut channel_pairs,
                    _ => continue,
                };
                target.extend(m.metadata);
            }
            _ => {}
        }
    }
    let streams: BTreeMap<u16, Stream> = streams.into_iter().filter(|(_, s)| s.total > 0).collect();
    let Some(first) = streams.values().next() else {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: "no JSON messages".into(),
        });
    };
    let n = first.total;
    let mut heads = Vec::new();
    for s in streams.values() {
        if s.total != n {
            return Err(IngestError::LengthMismatch {
                path: path.to_path_buf(),
                channel: s.channels.first().map(|c| c.0.clone()).unwrap_or_default(),
                found: s.total,
                expected: n,
            });
        }
        let unit = match (&s.sensor, &s.unit) {
            (Some(sensor), Some(u)) => Some(parse_unit(path, sensor, u)?),
            _ => None,
        };
        heads.extend(s.channels.iter().map(|(name, _)| (name.clone(), unit)));
    }
    pairs.extend(channel_pairs);
    let head = RawHead {
        path: path.to_path_buf(),
        heads,
        has_time: true,
        time_base: None,
        pairs,
        notes: Vec::new(),
    };
    let blocks = McapBlocks {
        walker: Walker::open(path)?,
        streams,
        skipped,
        rows: n,
        emitted: 0,
        ended: false,
    };
    Ok((head, blocks))
}

/// The messages of an MCAP log read record by record (chunk by chunk, each checked before its
/// messages are used) and handed out in blocks of rows: row i holds message i of every topic.
/// Each topic's time base is checked as it comes and compared with the first topic's at the
/// end.
pub struct McapBlocks {
    walker: Walker,
    streams: BTreeMap<u16, Stream>,
    skipped: BTreeSet<u16>,
    rows: usize,
    emitted: usize,
    ended: bool,
}

impl McapBlocks {
    /// Reads the next record into the topics' pending values; false at the end of the file.
    fn read_record(&mut self) -> Result<bool, IngestError> {
        let Some(record) = self.walker.next_record()? else {
            return Ok(false);
        };
        if let Record::Message { header, data } = record {
            if self.skipped.contains(&header.channel_id) {
                return Ok(true);
            }
            if let Some(stream) = self.streams.get_mut(&header.channel_id) {
                push_message(&self.walker.path, stream, header.log_time, &data)?;
            }
        }
        Ok(true)
    }

    /// The first topic's time base, compared with every other topic's (at the end).
    fn check_time_bases(&mut self) -> Result<(), IngestError> {
        let path = self.walker.path.clone();
        let mut reference: Option<TimeBase> = None;
        for s in self.streams.values_mut() {
            let Some(checker) = s.checker.take() else {
                continue;
            };
            let (tb, _) = checker
                .finish()
                .map_err(|e| topic_error(&path, &s.topic, e))?;
            let name = s.channels.first().map(|c| c.0.clone()).unwrap_or_default();
            match reference {
                None => reference = Some(tb),
                Some(r) => {
                    if (tb.t0_s - r.t0_s).abs() > 0.5 / r.fs_hz
                        || (tb.fs_hz - r.fs_hz).abs() > 1e-6 * r.fs_hz
                    {
                        return Err(IngestError::TimeBaseMismatch {
                            path,
                            channel: name,
                            t0: tb.t0_s,
                            fs_hz: tb.fs_hz,
                            t0_ref: r.t0_s,
                            fs_ref: r.fs_hz,
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

impl BlockSource for McapBlocks {
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let ready = |s: &BTreeMap<u16, Stream>| s.values().map(|t| t.time.len()).min().unwrap_or(0);
        while !self.ended && ready(&self.streams) < BLOCK_ROWS {
            if !self.read_record()? {
                self.ended = true;
            }
        }
        let n = ready(&self.streams).min(BLOCK_ROWS);
        if n == 0 {
            self.check_time_bases()?;
            return Ok(None);
        }
        let first = self.emitted;
        let path = self.walker.path.clone();
        let mut time = None;
        let mut columns = Vec::new();
        for s in self.streams.values_mut() {
            let rest = s.time.split_off(n);
            let t = std::mem::replace(&mut s.time, rest);
            let at = |i: usize| Location::Message(first + i);
            let checker = match &mut s.checker {
                Some(c) => c,
                None => {
                    let median =
                        median_step(&path, &t, &at).map_err(|e| topic_error(&path, &s.topic, e))?;
                    s.checker
                        .insert(TimeChecker::new(&path, GapPolicy::Error, median))
                }
            };
            checker
                .feed(&t, &at)
                .map_err(|e| topic_error(&path, &s.topic, e))?;
            if time.is_none() {
                time = Some(t);
            }
            for (_, values) in s.channels.iter_mut() {
                let rest = values.split_off(n);
                columns.push(std::mem::replace(values, rest));
            }
        }
        self.emitted += n;
        Ok(Some(RawBlock {
            time,
            columns,
            rows: RowLocations::SamplesFrom(first),
        }))
    }

    fn rows_hint(&self) -> Option<usize> {
        Some(self.rows)
    }
}

/// A time-base error of one topic as an error naming the topic (the message is the time-base
/// error without its leading file name).
fn topic_error(path: &Path, topic: &str, e: IngestError) -> IngestError {
    let text = e.to_string();
    let prefix = format!("{}: ", path.display());
    let detail = text.strip_prefix(&prefix).unwrap_or(&text).to_string();
    let location = match &e {
        IngestError::NonMonotonicTime { location, .. }
        | IngestError::NonUniform { location, .. }
        | IngestError::Gap { location, .. } => *location,
        _ => Location::Message(0),
    };
    let detail = match location {
        Location::Message(_) => detail
            .split_once(": ")
            .map_or(detail.clone(), |(_, rest)| rest.to_string()),
        _ => detail,
    };
    IngestError::McapMessage {
        path: path.to_path_buf(),
        topic: topic.to_string(),
        location,
        detail,
    }
}

/// Decodes one JSON message into `stream`.
fn push_message(
    path: &Path,
    stream: &mut Stream,
    log_time_ns: u64,
    data: &[u8],
) -> Result<(), IngestError> {
    let index = stream.count;
    let bad = |detail: String| IngestError::McapMessage {
        path: path.to_path_buf(),
        topic: crate::text::escape_controls(&stream.topic),
        location: Location::Message(index),
        detail: crate::text::escape_controls(&detail),
    };
    let UniqueObject(obj) =
        serde_json::from_slice(data).map_err(|e| bad(format!("expected a JSON object: {e}")))?;
    let t = match obj.get("t") {
        Some(v) => v
            .as_f64()
            .ok_or_else(|| bad(format!("expected a number for 't', found {v}")))?,
        None => log_time_ns as f64 * 1e-9,
    };
    let number = |key: &str, channel: &str| -> Result<f64, IngestError> {
        match obj.get(key) {
            None | Some(serde_json::Value::Null) => Err(IngestError::MissingValue {
                path: path.to_path_buf(),
                location: Location::Message(index),
                channel: channel.to_string(),
            }),
            Some(v) => {
                let x = v.as_f64().ok_or_else(|| IngestError::BadNumber {
                    path: path.to_path_buf(),
                    location: Location::Message(index),
                    channel: channel.to_string(),
                    found: crate::text::quote_input(&v.to_string()),
                })?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(IngestError::NonFinite {
                        path: path.to_path_buf(),
                        location: Location::Message(index),
                        channel: channel.to_string(),
                        value: x,
                    })
                }
            }
        }
    };
    if let Some(sensor) = &stream.sensor {
        let v = number("value", sensor)?;
        stream.channels[0].1.push(v);
    } else {
        if index == 0 {
            stream.channels = obj
                .keys()
                .filter(|k| k.as_str() != "t")
                .map(|k| (k.clone(), Vec::new()))
                .collect();
        } else if obj.len() != stream.channels.len() + usize::from(obj.contains_key("t")) {
            let extra: Vec<&String> = obj
                .keys()
                .filter(|k| k.as_str() != "t" && !stream.channels.iter().any(|(n, _)| n == *k))
                .collect();
            if let Some(k) = extra.first() {
                return Err(bad(format!(
                    "channel '{k}' not in the first message; every message must carry the same channels"
                )));
            }
        }
        for (name, values) in stream.channels.iter_mut() {
            values.push(number(name, name)?);
        }
    }
    stream.time.push(t);
    stream.count += 1;
    Ok(())
}
