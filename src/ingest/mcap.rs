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

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::error::{IngestError, Location};
use super::table::{parse_unit, RawColumn, RawTable, RowLocations};
use super::timebase::validate_time;

/// The samples of one topic: its time stamps and its channels' values.
struct Stream {
    topic: String,
    time: Vec<f64>,
    /// For a sensor topic, one entry named after the sensor, read from `value`.
    channels: Vec<(String, Vec<f64>)>,
    sensor: Option<String>,
    unit: Option<String>,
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

/// Reads an MCAP log into a [`RawTable`].
pub fn read(path: &Path) -> Result<RawTable, IngestError> {
    let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let mut source = BufReader::with_capacity(1 << 20, file);
    // Lengths in the file are claims: no record, and no chunk once decompressed, may exceed
    // MAX_RECORD_BYTES, so a damaged length field cannot make the reader allocate more.
    let options = LinearReaderOptions::default()
        .with_record_length_limit(MAX_RECORD_BYTES)
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut streams: BTreeMap<u16, Stream> = BTreeMap::new();
    let mut skipped: BTreeMap<u16, String> = BTreeMap::new();
    let mut pairs: Vec<(String, String)> = Vec::new();
    let mut channel_pairs: Vec<(String, String)> = Vec::new();
    let mut messages = 0usize;
    // the decoder's message quotes the file's bytes (a compression name): keep it on one line
    let damaged = |messages: usize, detail: String| IngestError::Mcap {
        path: path.to_path_buf(),
        messages,
        detail: crate::text::escape_controls(&detail),
    };
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| damaged(messages, e.to_string()))? {
            LinearReadEvent::ReadRequest(need) => {
                let n = loop {
                    match source.read(reader.insert(need)) {
                        Ok(n) => break n,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => return Err(IngestError::io(path, e)),
                    }
                };
                reader.notify_read(n);
            }
            LinearReadEvent::Record { data, opcode } => {
                let record = mcap::parse_record(opcode, data)
                    .map_err(|e| damaged(messages, e.to_string()))?;
                match record {
                    Record::Channel(ch) => {
                        if ch.message_encoding != "json" {
                            skipped.insert(ch.id, ch.topic.clone());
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
                                detail:
                                    "expected a sensor topic /sensors/<channel> with a channel name"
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
                        });
                    }
                    Record::Message { header, data } => {
                        if skipped.contains_key(&header.channel_id) {
                            continue;
                        }
                        let Some(stream) = streams.get_mut(&header.channel_id) else {
                            return Err(damaged(
                                messages,
                                format!("message for unknown channel id {}", header.channel_id),
                            ));
                        };
                        push_message(path, stream, header.log_time, &data)?;
                        messages += 1;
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
        }
    }
    assemble(path, streams, pairs, channel_pairs)
}

/// Decodes one JSON message into `stream`.
fn push_message(
    path: &Path,
    stream: &mut Stream,
    log_time_ns: u64,
    data: &[u8],
) -> Result<(), IngestError> {
    let index = stream.time.len();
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
    Ok(())
}

/// Checks that the streams share one time base and flattens them into a table.
fn assemble(
    path: &Path,
    streams: BTreeMap<u16, Stream>,
    mut pairs: Vec<(String, String)>,
    channel_pairs: Vec<(String, String)>,
) -> Result<RawTable, IngestError> {
    let streams: Vec<Stream> = streams
        .into_values()
        .filter(|s| !s.time.is_empty())
        .collect();
    if streams.is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: "no JSON messages".into(),
        });
    }
    let mut reference: Option<(usize, f64, f64)> = None;
    let mut columns = Vec::new();
    let mut time = None;
    for s in streams {
        let tb = validate_time(path, &s.time, &|i| Location::Message(i)).map_err(|e| {
            // name the topic; the message is the time-base error without its leading file name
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
                topic: s.topic.clone(),
                location,
                detail,
            }
        })?;
        let name = s.channels.first().map(|c| c.0.clone()).unwrap_or_default();
        match reference {
            None => reference = Some((s.time.len(), tb.t0_s, tb.fs_hz)),
            Some((n, t0, fs)) => {
                if s.time.len() != n {
                    return Err(IngestError::LengthMismatch {
                        path: path.to_path_buf(),
                        channel: name,
                        found: s.time.len(),
                        expected: n,
                    });
                }
                if (tb.t0_s - t0).abs() > 0.5 / fs || (tb.fs_hz - fs).abs() > 1e-6 * fs {
                    return Err(IngestError::TimeBaseMismatch {
                        path: path.to_path_buf(),
                        channel: name,
                        t0: tb.t0_s,
                        fs_hz: tb.fs_hz,
                        t0_ref: t0,
                        fs_ref: fs,
                    });
                }
            }
        }
        let unit = match (&s.sensor, &s.unit) {
            (Some(sensor), Some(u)) => Some(parse_unit(path, sensor, u)?),
            _ => None,
        };
        if time.is_none() {
            time = Some(s.time);
        }
        for (name, values) in s.channels {
            columns.push(RawColumn { name, unit, values });
        }
    }
    pairs.extend(channel_pairs);
    Ok(RawTable {
        path: path.to_path_buf(),
        time_base: None,
        time,
        rows: RowLocations::Samples,
        columns,
        pairs,
        notes: Vec::new(),
    })
}
