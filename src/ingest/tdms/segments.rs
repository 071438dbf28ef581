//! The first pass over a TDMS file: every segment's lead-in and metadata, the objects with their
//! properties, and where each segment's raw data lies.
//!
//! Nothing a lead-in or a metadata block says is trusted before it is checked against the bytes
//! there: a segment's length against the file, the metadata's against the segment, a raw-data
//! index's size against the raw data. Work is linear in the file's size: objects are found by
//! path in a map, the active object list by object, and a segment that reuses the previous
//! object list shares its layout instead of copying it.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

use super::types::{decode, split_path, timestamp_text, DataType, Prop};
use crate::ingest::cursor::{Cursor, Short};
use crate::ingest::error::IngestError;

/// Table-of-contents flags of a segment's lead-in.
const TOC_META_DATA: u32 = 1 << 1;
const TOC_NEW_OBJ_LIST: u32 = 1 << 2;
const TOC_RAW_DATA: u32 = 1 << 3;
const TOC_INTERLEAVED: u32 = 1 << 5;
const TOC_BIG_ENDIAN: u32 = 1 << 6;
const TOC_DAQMX_RAW_DATA: u32 = 1 << 7;

/// Raw-data index headers with a meaning of their own.
const INDEX_NO_DATA: u32 = 0xFFFF_FFFF;
const INDEX_MATCHES_PREVIOUS: u32 = 0;
/// DAQmx scaler indices: format changing, digital line (as written), and the digital-line code
/// NI's format description gives.
const INDEX_DAQMX: [u32; 3] = [0x0000_1269, 0x0000_126A, 0x0000_1369];

/// The length of a lead-in [bytes].
const LEAD_IN: u64 = 28;
/// The largest metadata block cobble reads [bytes]; real files have kilobytes.
const MAX_METADATA_BYTES: u64 = 64 << 20;

/// What a segment says about one object's raw data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RawIndex {
    pub dtype: DataType,
    pub values: u64,
    /// Bytes per chunk (for strings the stated total).
    pub bytes: u64,
}

/// A TDMS object: the file, a group or a channel.
#[derive(Debug, Default, Clone)]
pub(super) struct Object {
    pub path: String,
    pub group: Option<String>,
    pub channel: Option<String>,
    pub props: Vec<(String, Prop)>,
    /// Where each property is in `props`.
    slots: HashMap<String, usize>,
    /// The raw-data index it had last.
    last_index: Option<RawIndex>,
}

impl Object {
    pub(super) fn prop(&self, key: &str) -> Option<&Prop> {
        self.slots.get(key).map(|&i| &self.props[i].1)
    }
    pub(super) fn set(&mut self, key: String, value: Prop) {
        match self.slots.get(&key) {
            Some(&i) => self.props[i].1 = value,
            None => {
                self.slots.insert(key.clone(), self.props.len());
                self.props.push((key, value));
            }
        }
    }
}

/// One object's values in every chunk of a segment.
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    pub object: usize,
    pub index: RawIndex,
    /// The byte of the chunk where its first value is.
    pub offset: u64,
    /// Bytes from one of its values to the next (its size; a row's size when interleaved).
    pub stride: u64,
}

/// The raw data of one segment: where it starts, how many chunks, and what each holds.
#[derive(Debug)]
pub(super) struct Segment {
    pub index: usize,
    pub data_pos: u64,
    pub chunks: u64,
    pub chunk_bytes: u64,
    pub big_endian: bool,
    /// The objects with values, in chunk order (shared with the segments that reuse it).
    pub layout: Arc<Vec<Entry>>,
}

/// A reading position for errors: segment number and byte offset.
pub(super) struct At<'a> {
    pub path: &'a Path,
    pub segment: usize,
    pub offset: u64,
}

impl At<'_> {
    pub(super) fn err(&self, detail: impl Into<String>) -> IngestError {
        IngestError::Tdms {
            path: self.path.to_path_buf(),
            segment: self.segment,
            offset: self.offset,
            detail: detail.into(),
        }
    }
    fn short(&self, s: Short) -> IngestError {
        self.err(format!(
            "metadata ends inside {} ({} of {} bytes left); truncated or corrupt segment",
            s.what, s.left, s.need
        ))
    }
}

/// The metadata of a segment, read through the checked cursor.
struct Meta<'a, 'p> {
    c: Cursor<'a>,
    at: &'a At<'p>,
    big: bool,
}

impl Meta<'_, '_> {
    fn u32(&mut self, what: &str) -> Result<u32, IngestError> {
        self.c.u32(what).map_err(|s| self.at.short(s))
    }
    fn u64(&mut self, what: &str) -> Result<u64, IngestError> {
        self.c.u64(what).map_err(|s| self.at.short(s))
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], IngestError> {
        self.c.take(n, what).map_err(|s| self.at.short(s))
    }
    fn string(&mut self, what: &str) -> Result<String, IngestError> {
        let n = self.u32(what)? as usize;
        let b = self.take(n, what)?;
        String::from_utf8(b.to_vec()).map_err(|_| self.at.err(format!("{what} is not UTF-8")))
    }
    /// A property value of type `code`.
    fn value(&mut self, code: u32, what: &str) -> Result<Prop, IngestError> {
        let dtype = DataType::from_code(code);
        let big = self.big;
        Ok(match dtype {
            DataType::String => Prop::Text(self.string(what)?),
            DataType::Timestamp => Prop::Text(timestamp_text(self.take(16, what)?, big)),
            DataType::Other(c) => {
                return Err(self.at.err(format!(
                    "{what} has data type 0x{c:x}; expected a number, string, boolean or timestamp"
                )))
            }
            t => {
                let size = t.size().expect("numeric") as usize;
                Prop::Num(decode(t, self.take(size, what)?, big))
            }
        })
    }
}

/// Everything the first pass learns: the objects and the raw-data layout of every segment.
pub(super) struct Scan {
    pub objects: Vec<Object>,
    pub segments: Vec<Segment>,
    pub notes: Vec<String>,
}

/// Reads `buf.len()` bytes at `pos`; the end of the file inside them is a truncated segment.
pub(super) fn read_exact_at(
    file: &mut BufReader<File>,
    pos: u64,
    buf: &mut [u8],
    at: &At,
    what: &str,
) -> Result<(), IngestError> {
    file.seek(SeekFrom::Start(pos))
        .map_err(|e| IngestError::io(at.path, e))?;
    file.read_exact(buf).map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            at.err(format!("the file ends inside {what}; truncated segment"))
        } else {
            IngestError::io(at.path, e)
        }
    })
}

/// The active object list of the segment being read: objects in order with their index here.
#[derive(Default)]
struct Active {
    list: Vec<(usize, Option<RawIndex>)>,
    position: HashMap<usize, usize>,
    /// The layout the list gave last, while the list is unchanged.
    layout: Option<Arc<Vec<Entry>>>,
}

impl Active {
    fn clear(&mut self) {
        self.list.clear();
        self.position.clear();
        self.layout = None;
    }
    fn set(&mut self, object: usize, index: Option<RawIndex>) {
        self.layout = None;
        match self.position.get(&object) {
            Some(&p) => self.list[p].1 = index,
            None => {
                self.position.insert(object, self.list.len());
                self.list.push((object, index));
            }
        }
    }
}

/// The first pass: lead-ins and metadata of every segment.
pub(super) fn scan(path: &Path, file: &mut BufReader<File>, len: u64) -> Result<Scan, IngestError> {
    let mut objects: Vec<Object> = Vec::new();
    let mut by_path: HashMap<String, usize> = HashMap::new();
    let mut segments = Vec::new();
    let mut notes = Vec::new();
    let mut active = Active::default();
    let mut pos = 0u64;
    let mut seg = 0usize;
    while pos < len {
        let at = At {
            path,
            segment: seg,
            offset: pos,
        };
        let mut lead = [0u8; LEAD_IN as usize];
        read_exact_at(file, pos, &mut lead, &at, "the lead-in")?;
        if &lead[0..4] != b"TDSm" {
            return Err(at.err(format!(
                "lead-in tag {}; expected 'TDSm' (a TDMS index file is .tdms_index; or not a TDMS file)",
                crate::text::quote_input(&String::from_utf8_lossy(&lead[0..4]))
            )));
        }
        let toc = u32::from_le_bytes(lead[4..8].try_into().expect("4"));
        let big = toc & TOC_BIG_ENDIAN != 0;
        let c = Cursor::new(&lead, big);
        let short = |s: Short| at.err(format!("lead-in: {s}"));
        let version = c.u32_at(8, "the version").map_err(short)?;
        if version != 4712 && version != 4713 {
            return Err(at.err(format!("version {version}; expected 4712 or 4713")));
        }
        let next = c.u64_at(12, "the segment length").map_err(short)?;
        let meta_len = c.u64_at(20, "the metadata length").map_err(short)?;
        let body = pos + LEAD_IN;
        let unclosed = next == u64::MAX;
        let end = if unclosed {
            len
        } else {
            body.checked_add(next)
                .filter(|&e| e <= len)
                .ok_or_else(|| {
                    at.err(format!(
                        "the segment claims {next} bytes after its lead-in but the file has {}; truncated segment",
                        len - body
                    ))
                })?
        };
        if meta_len > end - body {
            return Err(at.err(format!(
                "metadata of {meta_len} bytes does not fit the segment's {} bytes",
                end - body
            )));
        }
        if toc & TOC_META_DATA != 0 {
            if meta_len > MAX_METADATA_BYTES {
                return Err(at.err(format!(
                    "metadata of {meta_len} bytes; expected at most {MAX_METADATA_BYTES}"
                )));
            }
            let mut buf = vec![0u8; meta_len as usize];
            read_exact_at(file, body, &mut buf, &at, "the metadata")?;
            if toc & TOC_NEW_OBJ_LIST != 0 {
                active.clear();
            }
            let mut m = Meta {
                c: Cursor::new(&buf, big),
                at: &at,
                big,
            };
            read_objects(&mut m, &mut objects, &mut by_path, &mut active)?;
        }
        if toc & TOC_DAQMX_RAW_DATA != 0 {
            return Err(
                at.err("DAQmx raw data; unsupported: export it from LabVIEW/DIAdem as scaled TDMS")
            );
        }
        if toc & TOC_RAW_DATA != 0 {
            let interleaved = toc & TOC_INTERLEAVED != 0;
            let layout = match &active.layout {
                Some(l) => l.clone(),
                None => {
                    let l = Arc::new(layout_of(&active.list, interleaved, &at)?);
                    active.layout = Some(l.clone());
                    l
                }
            };
            let chunk: u64 = if interleaved {
                layout.first().map_or(0, |e| e.stride * e.index.values)
            } else {
                layout.last().map_or(0, |e| e.offset + e.index.bytes)
            };
            let raw = end - body - meta_len;
            if let Some(chunks) = raw.checked_div(chunk) {
                if !raw.is_multiple_of(chunk) {
                    if !unclosed {
                        return Err(at.err(format!(
                            "{raw} bytes of raw data is not a whole number of {chunk}-byte chunks; raw-data size mismatch"
                        )));
                    }
                    notes.push(format!(
                        "the last segment was not closed (the logger stopped mid-write): {} bytes after its last whole chunk left out",
                        raw % chunk
                    ));
                } else if unclosed {
                    notes.push("the last segment was not closed (the logger stopped mid-write); its whole chunks are read".into());
                }
                segments.push(Segment {
                    index: seg,
                    data_pos: body + meta_len,
                    chunks,
                    chunk_bytes: chunk,
                    big_endian: big,
                    layout,
                });
            } else if raw != 0 {
                return Err(at.err(format!(
                    "{raw} bytes of raw data but no channel has values in this segment; raw-data size mismatch"
                )));
            }
        }
        if unclosed {
            break;
        }
        pos = end;
        seg += 1;
    }
    if segments.is_empty() && objects.is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: "no TDMS segments".into(),
        });
    }
    Ok(Scan {
        objects,
        segments,
        notes,
    })
}

/// The objects of one metadata block: their raw-data indices and properties.
fn read_objects(
    m: &mut Meta,
    objects: &mut Vec<Object>,
    by_path: &mut HashMap<String, usize>,
    active: &mut Active,
) -> Result<(), IngestError> {
    let at = m.at;
    let count = m.u32("the object count")?;
    for _ in 0..count {
        let opath = m.string("an object path")?;
        let names = split_path(&opath).ok_or_else(|| {
            at.err(format!(
                "object path {}; expected /'group' or /'group'/'channel'",
                crate::text::quote_input(&opath)
            ))
        })?;
        let id = match by_path.get(&opath) {
            Some(&id) => id,
            None => {
                objects.push(Object {
                    path: opath.clone(),
                    group: names.first().cloned(),
                    channel: names.get(1).cloned(),
                    ..Default::default()
                });
                by_path.insert(opath.clone(), objects.len() - 1);
                objects.len() - 1
            }
        };
        let quoted = crate::text::quote_input(&opath);
        let what = format!("the raw-data index of {quoted}");
        let header = m.u32(&what)?;
        let index = match header {
            INDEX_NO_DATA => None,
            INDEX_MATCHES_PREVIOUS => Some(objects[id].last_index.ok_or_else(|| {
                at.err(format!(
                    "{quoted} says its raw-data index matches the previous segment's, but it had none"
                ))
            })?),
            h if INDEX_DAQMX.contains(&h) => {
                // the scaler list that follows is not decoded: nothing after it in this
                // metadata can be located, and the channel cannot be read anyway
                return Err(at.err(format!(
                    "channel {quoted} holds DAQmx raw data (scaler index 0x{header:08x}); unsupported: export it from LabVIEW/DIAdem as scaled TDMS"
                )));
            }
            _ => {
                let code = m.u32(&what)?;
                let dim = m.u32(&what)?;
                let values = m.u64(&what)?;
                let dtype = DataType::from_code(code);
                if code == 0xFFFF_FFFF {
                    return Err(at.err(format!(
                        "channel {quoted} holds DAQmx raw data; unsupported: export it from LabVIEW/DIAdem as scaled TDMS"
                    )));
                }
                if dim != 1 {
                    return Err(at.err(format!("{quoted} has array dimension {dim}; expected 1")));
                }
                let bytes = match dtype {
                    DataType::String => m.u64(&what)?,
                    t => match t.size() {
                        Some(s) => values
                            .checked_mul(s)
                            .ok_or_else(|| at.err(format!("{what}: {values} values overflow")))?,
                        None => {
                            return Err(at.err(format!(
                                "channel {quoted} has data type {}; expected an integer, float, boolean, timestamp or string type",
                                t.name()
                            )))
                        }
                    },
                };
                Some(RawIndex {
                    dtype,
                    values,
                    bytes,
                })
            }
        };
        if let Some(ix) = index {
            objects[id].last_index = Some(ix);
        }
        active.set(id, index);
        let n_props = m.u32("a property count")?;
        for _ in 0..n_props {
            let key = m.string("a property name")?;
            let code = m.u32("a property type")?;
            let what = format!("property {} of {quoted}", crate::text::quote_input(&key));
            let value = m.value(code, &what)?;
            objects[id].set(key, value);
        }
    }
    Ok(())
}

/// The layout of a chunk from the active object list: each object with values, where its first
/// value is and the stride between its values.
fn layout_of(
    list: &[(usize, Option<RawIndex>)],
    interleaved: bool,
    at: &At,
) -> Result<Vec<Entry>, IngestError> {
    let with_data = list
        .iter()
        .filter_map(|&(o, ix)| ix.filter(|i| i.bytes > 0).map(|i| (o, i)));
    let mut out = Vec::new();
    let mut offset = 0u64;
    for (object, index) in with_data {
        let size = index.dtype.size();
        let step = if interleaved {
            size.ok_or_else(|| {
                at.err("interleaved raw data with a string channel; expected fixed-size types")
            })?
        } else {
            index.bytes
        };
        out.push(Entry {
            object,
            index,
            offset,
            stride: size.unwrap_or(0),
        });
        offset = offset
            .checked_add(step)
            .ok_or_else(|| at.err("the channels' raw-data sizes overflow"))?;
    }
    if interleaved {
        if let Some(first) = out.first() {
            let n = first.index.values;
            if out.iter().any(|e| e.index.values != n) {
                return Err(at.err(
                    "interleaved channels with different value counts; raw-data size mismatch",
                ));
            }
            if offset.checked_mul(n).is_none() {
                return Err(at.err("the channels' raw-data sizes overflow"));
            }
        }
        for e in &mut out {
            e.stride = offset;
        }
    }
    Ok(out)
}
