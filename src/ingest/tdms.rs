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

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use super::error::{IngestError, Location};
use super::stream::{BlockSource, RawBlock, RawHead, BLOCK_ROWS};
use super::table::{
    bad_name, choose_group, is_time_name, parse_unit, time_factor, RawColumn, RowLocations,
};
use super::timebase::TimeBase;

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
/// Seconds from the TDMS epoch (1904-01-01 UTC) to the Unix epoch.
const TDMS_TO_UNIX_S: i64 = 2_082_844_800;
/// The largest metadata block cobble reads [bytes]; real files have kilobytes.
const MAX_METADATA_BYTES: u64 = 64 << 20;

/// A TDMS data type (NI's `tdsDataType`), as far as cobble reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataType {
    I8,
    I16,
    I32,
    I64,
    U8,
    U16,
    U32,
    U64,
    F32,
    F64,
    Bool,
    /// 16 bytes: u64 fractions of 2⁻⁶⁴ s, then i64 seconds since 1904 (in file order).
    Timestamp,
    /// Variable length; raw data is an offset table then UTF-8 bytes.
    String,
    /// A type cobble cannot decode (extended float, fixed point, complex, DAQmx raw): its code.
    Other(u32),
}

impl DataType {
    fn from_code(code: u32) -> DataType {
        match code {
            1 => DataType::I8,
            2 => DataType::I16,
            3 => DataType::I32,
            4 => DataType::I64,
            5 => DataType::U8,
            6 => DataType::U16,
            7 => DataType::U32,
            8 => DataType::U64,
            9 | 0x19 => DataType::F32,
            10 | 0x1A => DataType::F64,
            0x20 => DataType::String,
            0x21 => DataType::Bool,
            0x44 => DataType::Timestamp,
            c => DataType::Other(c),
        }
    }

    /// Bytes per value; `None` for strings and types cobble does not size.
    fn size(self) -> Option<u64> {
        Some(match self {
            DataType::I8 | DataType::U8 | DataType::Bool => 1,
            DataType::I16 | DataType::U16 => 2,
            DataType::I32 | DataType::U32 | DataType::F32 => 4,
            DataType::I64 | DataType::U64 | DataType::F64 => 8,
            DataType::Timestamp => 16,
            DataType::String | DataType::Other(_) => return None,
        })
    }

    fn name(self) -> String {
        match self {
            DataType::Other(c) => format!("0x{c:x}"),
            DataType::Timestamp => "timestamp".into(),
            DataType::String => "string".into(),
            t => format!("{t:?}").to_ascii_lowercase(),
        }
    }
}

/// A property value, as far as cobble uses it.
#[derive(Debug, Clone, PartialEq)]
enum Prop {
    Num(f64),
    Text(String),
}

impl Prop {
    fn text(&self) -> String {
        match self {
            Prop::Num(x) => crate::units::short(*x),
            Prop::Text(s) => s.clone(),
        }
    }
    fn num(&self) -> Option<f64> {
        match self {
            Prop::Num(x) => Some(*x),
            Prop::Text(s) => s.trim().parse().ok(),
        }
    }
}

/// What a segment says about one object's raw data.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RawIndex {
    dtype: DataType,
    values: u64,
    /// Bytes per chunk (for strings the stated total).
    bytes: u64,
}

/// A TDMS object: the file, a group or a channel.
#[derive(Debug, Default)]
struct Object {
    path: String,
    group: Option<String>,
    channel: Option<String>,
    props: Vec<(String, Prop)>,
    /// The raw-data index it had last.
    last_index: Option<RawIndex>,
}

impl Object {
    fn prop(&self, key: &str) -> Option<&Prop> {
        self.props.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
    fn set(&mut self, key: String, value: Prop) {
        match self.props.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = value,
            None => self.props.push((key, value)),
        }
    }
}

/// The raw data of one segment: where it starts, how many chunks, and what each holds.
#[derive(Debug)]
struct Segment {
    index: usize,
    data_pos: u64,
    chunks: u64,
    interleaved: bool,
    big_endian: bool,
    /// (object, its index) in chunk order.
    layout: Vec<(usize, RawIndex)>,
}

/// A reading position for errors: segment number and byte offset.
struct At<'a> {
    path: &'a Path,
    segment: usize,
    offset: u64,
}

impl At<'_> {
    fn err(&self, detail: impl Into<String>) -> IngestError {
        IngestError::Tdms {
            path: self.path.to_path_buf(),
            segment: self.segment,
            offset: self.offset,
            detail: detail.into(),
        }
    }
}

/// A cursor over a segment's metadata bytes.
struct Meta<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
}

impl<'a> Meta<'a> {
    fn take(&mut self, n: usize, at: &At, what: &str) -> Result<&'a [u8], IngestError> {
        if self.bytes.len() - self.pos < n {
            return Err(at.err(format!(
                "metadata ends inside {what} ({} of {} bytes left); truncated or corrupt segment",
                self.bytes.len() - self.pos,
                n
            )));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u32(&mut self, at: &At, what: &str) -> Result<u32, IngestError> {
        let b: [u8; 4] = self.take(4, at, what)?.try_into().expect("4 bytes");
        Ok(if self.big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }
    fn u64(&mut self, at: &At, what: &str) -> Result<u64, IngestError> {
        let b: [u8; 8] = self.take(8, at, what)?.try_into().expect("8 bytes");
        Ok(if self.big {
            u64::from_be_bytes(b)
        } else {
            u64::from_le_bytes(b)
        })
    }
    fn string(&mut self, at: &At, what: &str) -> Result<String, IngestError> {
        let n = self.u32(at, what)? as usize;
        let b = self.take(n, at, what)?;
        String::from_utf8(b.to_vec()).map_err(|_| at.err(format!("{what} is not UTF-8")))
    }
    /// A property value of type `code`.
    fn value(&mut self, code: u32, at: &At, what: &str) -> Result<Prop, IngestError> {
        let dtype = DataType::from_code(code);
        Ok(match dtype {
            DataType::String => Prop::Text(self.string(at, what)?),
            DataType::Timestamp => {
                let b = self.take(16, at, what)?;
                Prop::Text(timestamp_text(b, self.big))
            }
            DataType::Other(c) => {
                return Err(at.err(format!(
                    "{what} has data type 0x{c:x}; expected a number, string, boolean or timestamp"
                )))
            }
            t => {
                let size = t.size().expect("numeric") as usize;
                let b = self.take(size, at, what)?;
                Prop::Num(decode(t, b, self.big))
            }
        })
    }
}

/// Decodes one numeric value of type `t` from `b`.
fn decode(t: DataType, b: &[u8], big: bool) -> f64 {
    macro_rules! num {
        ($ty:ty) => {{
            let a = b.try_into().expect("sized");
            (if big {
                <$ty>::from_be_bytes(a)
            } else {
                <$ty>::from_le_bytes(a)
            }) as f64
        }};
    }
    match t {
        DataType::I8 => b[0] as i8 as f64,
        DataType::U8 | DataType::Bool => b[0] as f64,
        DataType::I16 => num!(i16),
        DataType::U16 => num!(u16),
        DataType::I32 => num!(i32),
        DataType::U32 => num!(u32),
        DataType::I64 => num!(i64),
        DataType::U64 => num!(u64),
        DataType::F32 => num!(f32),
        DataType::F64 => num!(f64),
        DataType::Timestamp => {
            let (secs, frac) = timestamp_parts(b, big);
            secs as f64 + frac
        }
        DataType::String | DataType::Other(_) => f64::NAN,
    }
}

/// Seconds since 1904 and the fraction of a second of a 16-byte timestamp.
fn timestamp_parts(b: &[u8], big: bool) -> (i64, f64) {
    let (frac, secs) = if big {
        (
            u64::from_be_bytes(b[8..16].try_into().expect("8")),
            i64::from_be_bytes(b[0..8].try_into().expect("8")),
        )
    } else {
        (
            u64::from_le_bytes(b[0..8].try_into().expect("8")),
            i64::from_le_bytes(b[8..16].try_into().expect("8")),
        )
    };
    (secs, frac as f64 / 18_446_744_073_709_551_616.0)
}

/// A timestamp as ISO 8601 UTC with microseconds.
fn timestamp_text(b: &[u8], big: bool) -> String {
    let (secs, frac) = timestamp_parts(b, big);
    let nanos = ((frac * 1e9) as u32).min(999_999_999);
    match chrono::DateTime::from_timestamp(secs.saturating_sub(TDMS_TO_UNIX_S), nanos) {
        Some(t) => t.to_rfc3339_opts(chrono::SecondsFormat::Micros, true),
        None => format!("{secs} s after 1904-01-01"),
    }
}

/// Splits an object path `/'group'/'channel'` into its names (`''` is a quote inside a name).
fn split_path(path: &str) -> Option<Vec<String>> {
    if path == "/" {
        return Some(Vec::new());
    }
    let mut names = Vec::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '/' || chars.next() != Some('\'') {
            return None;
        }
        let mut name = String::new();
        loop {
            match chars.next()? {
                '\'' if chars.peek() == Some(&'\'') => {
                    chars.next();
                    name.push('\'');
                }
                '\'' => break,
                ch => name.push(ch),
            }
        }
        names.push(name);
    }
    (names.len() <= 2).then_some(names)
}

/// Everything the first pass learns: the objects and the raw-data layout of every segment.
struct Scan {
    objects: Vec<Object>,
    segments: Vec<Segment>,
    notes: Vec<String>,
}

fn read_exact_at(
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

/// The first pass: lead-ins and metadata of every segment.
fn scan(path: &Path, file: &mut BufReader<File>, len: u64) -> Result<Scan, IngestError> {
    let mut objects: Vec<Object> = Vec::new();
    let mut by_path: BTreeMap<String, usize> = BTreeMap::new();
    let mut segments = Vec::new();
    let mut notes = Vec::new();
    // the active object list: (object, its index in this segment)
    let mut active: Vec<(usize, Option<RawIndex>)> = Vec::new();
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
        let word = |r: std::ops::Range<usize>| -> u64 {
            let b = &lead[r];
            match (b.len(), big) {
                (4, false) => u32::from_le_bytes(b.try_into().expect("4")) as u64,
                (4, true) => u32::from_be_bytes(b.try_into().expect("4")) as u64,
                (_, false) => u64::from_le_bytes(b.try_into().expect("8")),
                (_, true) => u64::from_be_bytes(b.try_into().expect("8")),
            }
        };
        let version = word(8..12);
        if version != 4712 && version != 4713 {
            return Err(at.err(format!("version {version}; expected 4712 or 4713")));
        }
        let next = word(12..20);
        let meta_len = word(20..28);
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
            let mut m = Meta {
                bytes: &buf,
                pos: 0,
                big,
            };
            if toc & TOC_NEW_OBJ_LIST != 0 {
                active.clear();
            }
            let count = m.u32(&at, "the object count")?;
            for _ in 0..count {
                let opath = m.string(&at, "an object path")?;
                let names = split_path(&opath).ok_or_else(|| {
                    at.err(format!(
                        "object path {}; expected /'group' or /'group'/'channel'",
                        crate::text::quote_input(&opath)
                    ))
                })?;
                let id = *by_path.entry(opath.clone()).or_insert_with(|| {
                    objects.push(Object {
                        path: opath.clone(),
                        group: names.first().cloned(),
                        channel: names.get(1).cloned(),
                        ..Default::default()
                    });
                    objects.len() - 1
                });
                let what = format!("the raw-data index of {}", crate::text::quote_input(&opath));
                let header = m.u32(&at, &what)?;
                let index = match header {
                    INDEX_NO_DATA => None,
                    INDEX_MATCHES_PREVIOUS => Some(objects[id].last_index.ok_or_else(|| {
                        at.err(format!(
                            "{} says its raw-data index matches the previous segment's, but it had none",
                            crate::text::quote_input(&opath)
                        ))
                    })?),
                    h if INDEX_DAQMX.contains(&h) => {
                        // the scaler list that follows is not decoded: nothing after it in this
                        // metadata can be located, and the channel cannot be read anyway
                        return Err(at.err(format!(
                            "channel {} holds DAQmx raw data (scaler index 0x{header:08x}); unsupported: export it from LabVIEW/DIAdem as scaled TDMS",
                            crate::text::quote_input(&opath)
                        )));
                    }
                    _ => {
                        let code = m.u32(&at, &what)?;
                        let dim = m.u32(&at, &what)?;
                        let values = m.u64(&at, &what)?;
                        let dtype = DataType::from_code(code);
                        if code == 0xFFFF_FFFF {
                            return Err(at.err(format!(
                                "channel {} holds DAQmx raw data; unsupported: export it from LabVIEW/DIAdem as scaled TDMS",
                                crate::text::quote_input(&opath)
                            )));
                        }
                        if dim != 1 {
                            return Err(at.err(format!(
                                "{} has array dimension {dim}; expected 1",
                                crate::text::quote_input(&opath)
                            )));
                        }
                        let bytes = match dtype {
                            DataType::String => m.u64(&at, &what)?,
                            t => match t.size() {
                                Some(s) => values.checked_mul(s).ok_or_else(|| {
                                    at.err(format!("{what}: {values} values overflow"))
                                })?,
                                None => {
                                    return Err(at.err(format!(
                                        "channel {} has data type {}; expected an integer, float, boolean, timestamp or string type",
                                        crate::text::quote_input(&opath),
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
                match active.iter_mut().find(|(o, _)| *o == id) {
                    Some(slot) => slot.1 = index,
                    None => active.push((id, index)),
                }
                let n_props = m.u32(&at, "a property count")?;
                for _ in 0..n_props {
                    let key = m.string(&at, "a property name")?;
                    let code = m.u32(&at, "a property type")?;
                    let what = format!(
                        "property {} of {}",
                        crate::text::quote_input(&key),
                        crate::text::quote_input(&opath)
                    );
                    let value = m.value(code, &at, &what)?;
                    objects[id].set(key, value);
                }
            }
        }
        if toc & TOC_DAQMX_RAW_DATA != 0 {
            return Err(
                at.err("DAQmx raw data; unsupported: export it from LabVIEW/DIAdem as scaled TDMS")
            );
        }
        if toc & TOC_RAW_DATA != 0 {
            let layout: Vec<(usize, RawIndex)> = active
                .iter()
                .filter_map(|&(o, ix)| ix.filter(|i| i.bytes > 0).map(|i| (o, i)))
                .collect();
            let chunk = layout
                .iter()
                .try_fold(0u64, |acc, (_, i)| acc.checked_add(i.bytes))
                .ok_or_else(|| at.err("the channels' raw-data sizes overflow"))?;
            let raw = end - body - meta_len;
            if let Some(chunks) = raw.checked_div(chunk) {
                let interleaved = toc & TOC_INTERLEAVED != 0;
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
                if interleaved && layout.iter().any(|(_, i)| i.dtype.size().is_none()) {
                    return Err(at.err(
                        "interleaved raw data with a string channel; expected fixed-size types",
                    ));
                }
                if chunks > 0 && interleaved {
                    let n = layout[0].1.values;
                    if layout.iter().any(|(_, i)| i.values != n) {
                        return Err(at.err("interleaved channels with different value counts; raw-data size mismatch"));
                    }
                }
                segments.push(Segment {
                    index: seg,
                    data_pos: body + meta_len,
                    chunks,
                    interleaved,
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

/// A chain of NI scales applied to raw values.
#[derive(Debug, Clone)]
enum Scale {
    Linear { slope: f64, intercept: f64 },
    Polynomial(Vec<f64>),
}

impl Scale {
    fn apply(&self, x: f64) -> f64 {
        match self {
            Scale::Linear { slope, intercept } => slope * x + intercept,
            Scale::Polynomial(c) => c.iter().rev().fold(0.0, |acc, &a| acc * x + a),
        }
    }
}

/// The NI scaling of a channel from its (or its group's, or the file's) properties: the scales
/// from the raw value to the last one, in the order to apply them.
fn scaling(path: &Path, channel: &str, levels: &[&Object]) -> Result<Vec<Scale>, IngestError> {
    let Some(obj) = levels.iter().find(|o| {
        o.props
            .iter()
            .any(|(k, _)| k.starts_with("NI_Scale[") || k == "NI_Number_Of_Scales")
    }) else {
        return Ok(Vec::new());
    };
    let bad = |detail: String| IngestError::BadMetadata {
        path: path.to_path_buf(),
        key: format!("{channel}: NI scaling"),
        value: String::new(),
        expected: detail,
    };
    if obj
        .prop("NI_Scaling_Status")
        .is_some_and(|s| s.text().eq_ignore_ascii_case("scaled"))
    {
        return Ok(Vec::new());
    }
    let count = match obj.prop("NI_Number_Of_Scales").and_then(Prop::num) {
        Some(n) => n as usize,
        None => obj
            .props
            .iter()
            .filter_map(|(k, _)| {
                k.strip_prefix("NI_Scale[")
                    .and_then(|r| r.split_once(']'))
                    .and_then(|(i, _)| i.parse::<usize>().ok())
            })
            .max()
            .map_or(0, |m| m + 1),
    };
    if count == 0 {
        return Ok(Vec::new());
    }
    let get = |i: usize, key: &str| obj.prop(&format!("NI_Scale[{i}]_{key}"));
    let mut chain = Vec::new();
    let mut i = count - 1;
    for _ in 0..=count {
        let kind = get(i, "Scale_Type").map(Prop::text).ok_or_else(|| {
            bad(format!(
                "NI_Scale[{i}]_Scale_Type (a DAQmx scaler without its properties is unsupported)"
            ))
        })?;
        let num = |key: &str| {
            get(i, key).and_then(Prop::num).ok_or_else(|| {
                bad(format!(
                    "a number in NI_Scale[{i}]_{key} for the {kind} scale"
                ))
            })
        };
        let (scale, source_key) = match kind.as_str() {
            "Linear" => (
                Scale::Linear {
                    slope: num("Linear_Slope")?,
                    intercept: num("Linear_Y_Intercept")?,
                },
                "Linear_Input_Source",
            ),
            "Polynomial" => {
                let n = num("Polynomial_Coefficients_Size")? as usize;
                let c = (0..n)
                    .map(|j| num(&format!("Polynomial_Coefficients[{j}]")))
                    .collect::<Result<Vec<_>, _>>()?;
                (Scale::Polynomial(c), "Polynomial_Input_Source")
            }
            other => {
                return Err(bad(format!(
                    "scale type Linear or Polynomial, found '{}' in NI_Scale[{i}]; export the channel scaled",
                    crate::text::quote_input(other)
                )))
            }
        };
        chain.push(scale);
        match get(i, source_key).and_then(Prop::num) {
            Some(s) if s >= 0.0 && (s as usize) < count && s as u64 != 0xFFFF_FFFF => {
                i = s as usize
            }
            _ => {
                chain.reverse();
                return Ok(chain);
            }
        }
    }
    Err(bad(
        "NI scales whose input sources end in raw data, not a loop".into(),
    ))
}

/// The TDMS groups of a file, in order of appearance, with their channels.
fn groups(objects: &[Object]) -> Vec<(String, Vec<usize>)> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let Some(g) = &o.group else { continue };
        let slot = match out.iter().position(|(n, _)| n == g) {
            Some(p) => p,
            None => {
                out.push((g.clone(), Vec::new()));
                out.len() - 1
            }
        };
        if o.channel.is_some() {
            out[slot].1.push(i);
        }
    }
    out
}

/// Opens a TDMS log for reading block by block: the first pass (lead-ins and metadata) and
/// the choice of group and channels; the raw data is read by [`TdmsBlocks`], chunk by chunk.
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
    for o in [root, group_obj].into_iter().flatten() {
        for (k, v) in &o.props {
            if k.starts_with("NI_") {
                continue;
            }
            let v = v.text();
            match pairs.iter_mut().find(|(pk, _)| pk == k) {
                Some(slot) => slot.1 = v,
                None => pairs.push((k.clone(), v)),
            }
        }
    }

    // the channels to read and how
    let mut picks: Vec<Pick> = Vec::new();
    let mut columns: Vec<RawColumn> = Vec::new();
    let mut time_pick: Option<usize> = None;
    let mut time_scale = 1.0;
    let mut rate: Option<(f64, f64, String)> = None;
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
        let dtype = segments
            .iter()
            .flat_map(|s| s.layout.iter())
            .find(|(o, _)| *o == c)
            .map(|(_, i)| i.dtype);
        if let Some(first) = dtype {
            if let Some((_, other)) = segments
                .iter()
                .flat_map(|s| s.layout.iter())
                .find(|(o, i)| *o == c && i.dtype != first)
            {
                return Err(IngestError::NotNumeric {
                    path: path.to_path_buf(),
                    channel: name,
                    found: format!(
                        "{} in one segment and {} in another",
                        first.name(),
                        other.dtype.name()
                    ),
                });
            }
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
        let is_time = is_time_name(&name) || dtype == Some(DataType::Timestamp);
        if is_time {
            if let Some(t) = time_pick {
                return Err(IngestError::AmbiguousTime {
                    path: path.to_path_buf(),
                    first: objects[picks[t].object].channel.clone().unwrap_or_default(),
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
            picks.push(Pick {
                object: c,
                column: None,
                dtype,
                scales: Vec::new(),
                pending: Vec::new(),
                decoded: 0,
            });
            continue;
        }
        if let Some(inc) = obj.prop("wf_increment").and_then(Prop::num) {
            let t0 = obj
                .prop("wf_start_offset")
                .and_then(Prop::num)
                .unwrap_or(0.0);
            match &rate {
                None => rate = Some((inc, t0, name.clone())),
                Some((i0, s0, _))
                    if (inc - i0).abs() > 1e-9 * i0.abs()
                        || (t0 - s0).abs() > 1e-9 * i0.abs().max(1e-12) =>
                {
                    return Err(IngestError::TimeBaseMismatch {
                        path: path.to_path_buf(),
                        channel: name,
                        t0,
                        fs_hz: 1.0 / inc,
                        t0_ref: *s0,
                        fs_ref: 1.0 / i0,
                    })
                }
                Some(_) => {}
            }
            if let Some(start) = obj.prop("wf_start_time") {
                pairs.retain(|(k, _)| k != "start_time");
                pairs.push(("start_time".into(), start.text()));
            }
        }
        for (key, pair) in [("x_m", "x_m"), ("prefilter", "prefilter")] {
            if let Some(v) = obj.prop(key) {
                pairs.push((format!("{name}.{pair}"), v.text()));
            }
        }
        let unit = unit_text.map(|u| parse_unit(path, &name, &u)).transpose()?;
        let levels: Vec<&Object> = [Some(obj), group_obj, root].into_iter().flatten().collect();
        let scales = scaling(path, &name, &levels)?;
        picks.push(Pick {
            object: c,
            column: Some(columns.len()),
            dtype,
            scales,
            pending: Vec::new(),
            decoded: 0,
        });
        columns.push(RawColumn {
            name,
            unit,
            values: Vec::new(),
        });
    }

    // every picked channel's length from the raw-data indices (before any data is read)
    let total = |object: usize| -> usize {
        segments
            .iter()
            .map(|s| {
                s.layout
                    .iter()
                    .filter(|(o, _)| *o == object)
                    .map(|(_, i)| i.values * s.chunks)
                    .sum::<u64>()
            })
            .sum::<u64>() as usize
    };
    let counts: Vec<usize> = picks.iter().map(|p| total(p.object)).collect();
    let channel_name = |p: &Pick| objects[p.object].channel.clone().unwrap_or_default();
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
            channel: channel_name(&picks[k]),
            found: counts[k],
            expected: counts[reference],
        });
    }
    let time_base = match (time_pick, rate) {
        (None, Some((inc, t0, name))) => {
            if !(inc.is_finite() && inc > 0.0) {
                return Err(IngestError::BadMetadata {
                    path: path.to_path_buf(),
                    key: format!("{name}.wf_increment"),
                    value: inc.to_string(),
                    expected: "a positive sample interval in s".into(),
                });
            }
            Some(TimeBase {
                fs_hz: 1.0 / inc,
                t0_s: t0,
            })
        }
        _ => None,
    };
    let mut by_object: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, p) in picks.iter().enumerate() {
        by_object.insert(p.object, i);
    }
    let names = picks.iter().map(channel_name).collect();
    let head = RawHead {
        path: path.to_path_buf(),
        heads: columns.iter().map(|c| (c.name.clone(), c.unit)).collect(),
        has_time: time_pick.is_some(),
        time_base,
        pairs,
        notes,
    };
    let blocks = TdmsBlocks {
        path: path.to_path_buf(),
        file,
        segments,
        picks,
        names,
        by_object,
        time_pick,
        time_scale,
        time_t0: None,
        n_columns: columns.len(),
        next_segment: 0,
        next_chunk: 0,
        emitted: 0,
        rows: counts[reference],
        buf: Vec::new(),
    };
    Ok((head, blocks))
}

/// A picked channel: its object, its column (none for the time channel), type, NI scaling, and
/// the values decoded but not yet handed out.
struct Pick {
    object: usize,
    column: Option<usize>,
    dtype: Option<DataType>,
    scales: Vec<Scale>,
    pending: Vec<f64>,
    /// Values decoded so far (the sample index of the next one).
    decoded: usize,
}

/// The raw data of a TDMS group read chunk by chunk: each chunk's values of the picked
/// channels are decoded, checked and scaled, and handed out in blocks of aligned rows. Memory
/// is one block plus one chunk (more only when a file writes its channels in separate
/// segments, which the rows wait for).
pub struct TdmsBlocks {
    path: std::path::PathBuf,
    file: BufReader<File>,
    segments: Vec<Segment>,
    picks: Vec<Pick>,
    names: Vec<String>,
    by_object: BTreeMap<usize, usize>,
    time_pick: Option<usize>,
    time_scale: f64,
    /// The first timestamp (a timestamp time channel counts from it).
    time_t0: Option<f64>,
    n_columns: usize,
    next_segment: usize,
    next_chunk: u64,
    emitted: usize,
    rows: usize,
    buf: Vec<u8>,
}

impl TdmsBlocks {
    /// Decodes the next chunk into the picks' pending values; false when there is none.
    fn read_chunk(&mut self) -> Result<bool, IngestError> {
        let Some(s) = self.segments.get(self.next_segment) else {
            return Ok(false);
        };
        if self.next_chunk >= s.chunks {
            self.next_segment += 1;
            self.next_chunk = 0;
            return Ok(true);
        }
        let path = self.path.as_path();
        let at = At {
            path,
            segment: s.index,
            offset: s.data_pos,
        };
        let chunk: u64 = s.layout.iter().map(|(_, i)| i.bytes).sum();
        let base = s.data_pos + self.next_chunk * chunk;
        let start: Vec<usize> = self.picks.iter().map(|p| p.pending.len()).collect();
        if s.interleaved {
            let n = s.layout[0].1.values as usize;
            let stride: usize = s
                .layout
                .iter()
                .map(|(_, i)| i.dtype.size().expect("fixed") as usize)
                .sum();
            self.buf.resize(chunk as usize, 0);
            read_exact_at(&mut self.file, base, &mut self.buf, &at, "the raw data")?;
            let mut off = 0usize;
            for (o, ix) in &s.layout {
                let size = ix.dtype.size().expect("fixed") as usize;
                if let Some(&p) = self.by_object.get(o) {
                    let v = &mut self.picks[p].pending;
                    v.reserve(n);
                    for r in 0..n {
                        let b = &self.buf[r * stride + off..r * stride + off + size];
                        v.push(decode(ix.dtype, b, s.big_endian));
                    }
                }
                off += size;
            }
        } else {
            let mut off = base;
            for (o, ix) in &s.layout {
                if let Some(&p) = self.by_object.get(o) {
                    if ix.dtype != DataType::String {
                        let size = ix.dtype.size().expect("fixed") as usize;
                        self.buf.resize(ix.bytes as usize, 0);
                        read_exact_at(&mut self.file, off, &mut self.buf, &at, "the raw data")?;
                        let big = s.big_endian;
                        self.picks[p].pending.extend(
                            self.buf
                                .chunks_exact(size)
                                .map(|b| decode(ix.dtype, b, big)),
                        );
                    }
                }
                off += ix.bytes;
            }
        }
        self.next_chunk += 1;
        // check and scale what the chunk added
        for (k, p) in self.picks.iter_mut().enumerate() {
            let new = &mut p.pending[start[k]..];
            let name = &self.names[k];
            if let Some(i) = new.iter().position(|v| !v.is_finite()) {
                return Err(IngestError::NonFinite {
                    path: self.path.clone(),
                    location: Location::Sample(p.decoded + i),
                    channel: name.clone(),
                    value: new[i],
                });
            }
            if !p.scales.is_empty() {
                for v in new.iter_mut() {
                    *v = p.scales.iter().fold(*v, |x, s| s.apply(x));
                }
                if let Some(i) = new.iter().position(|v| !v.is_finite()) {
                    return Err(IngestError::NonFinite {
                        path: self.path.clone(),
                        location: Location::Sample(p.decoded + i),
                        channel: format!("{name} (after its NI scaling)"),
                        value: new[i],
                    });
                }
            }
            if Some(k) == self.time_pick {
                if p.dtype == Some(DataType::Timestamp) {
                    let t0 = *self
                        .time_t0
                        .get_or_insert(new.first().copied().unwrap_or(0.0));
                    new.iter_mut().for_each(|x| *x -= t0);
                } else if self.time_scale != 1.0 {
                    new.iter_mut().for_each(|x| *x *= self.time_scale);
                }
            }
            p.decoded += new.len();
        }
        Ok(true)
    }
}

impl BlockSource for TdmsBlocks {
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        loop {
            let ready = self
                .picks
                .iter()
                .map(|p| p.pending.len())
                .min()
                .unwrap_or(0);
            let more = ready < BLOCK_ROWS && self.read_chunk()?;
            if more {
                continue;
            }
            if ready == 0 {
                return Ok(None);
            }
            let ready = ready.min(BLOCK_ROWS);
            let mut columns = vec![Vec::new(); self.n_columns];
            let mut time = None;
            for p in &mut self.picks {
                let rest = p.pending.split_off(ready);
                let v = std::mem::replace(&mut p.pending, rest);
                match p.column {
                    Some(c) => columns[c] = v,
                    None => time = Some(v),
                }
            }
            let first = self.emitted;
            self.emitted += ready;
            return Ok(Some(RawBlock {
                time,
                columns,
                rows: RowLocations::SamplesFrom(first),
            }));
        }
    }

    fn rows_hint(&self) -> Option<usize> {
        Some(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_paths() {
        assert_eq!(split_path("/"), Some(vec![]));
        assert_eq!(split_path("/'g'"), Some(vec!["g".into()]));
        assert_eq!(
            split_path("/'a''b'/'c d'"),
            Some(vec!["a'b".into(), "c d".into()])
        );
        assert_eq!(split_path("/g"), None);
        assert_eq!(split_path("/'g"), None);
        assert_eq!(split_path("/'a'/'b'/'c'"), None);
    }

    #[test]
    fn scales_chain_in_order() {
        let mut o = Object::default();
        for (k, v) in [
            ("NI_Number_Of_Scales", Prop::Num(2.0)),
            ("NI_Scale[0]_Scale_Type", Prop::Text("Linear".into())),
            ("NI_Scale[0]_Linear_Slope", Prop::Num(2.0)),
            ("NI_Scale[0]_Linear_Y_Intercept", Prop::Num(1.0)),
            ("NI_Scale[0]_Linear_Input_Source", Prop::Num(4294967295.0)),
            ("NI_Scale[1]_Scale_Type", Prop::Text("Polynomial".into())),
            ("NI_Scale[1]_Polynomial_Coefficients_Size", Prop::Num(3.0)),
            ("NI_Scale[1]_Polynomial_Coefficients[0]", Prop::Num(0.5)),
            ("NI_Scale[1]_Polynomial_Coefficients[1]", Prop::Num(0.0)),
            ("NI_Scale[1]_Polynomial_Coefficients[2]", Prop::Num(1.0)),
            ("NI_Scale[1]_Polynomial_Input_Source", Prop::Num(0.0)),
        ] {
            o.set(k.into(), v);
        }
        let chain = scaling(Path::new("x.tdms"), "c", &[&o]).unwrap();
        // raw 3 -> linear 7 -> 0.5 + 49
        let y = chain.iter().fold(3.0, |x, s| s.apply(x));
        assert_eq!(y, 49.5);
        o.set("NI_Scaling_Status".into(), Prop::Text("scaled".into()));
        assert!(scaling(Path::new("x.tdms"), "c", &[&o]).unwrap().is_empty());
    }

    #[test]
    fn timestamps_are_utc() {
        // 2020-01-01T00:00:00.5Z
        let secs: i64 = 1_577_836_800 + TDMS_TO_UNIX_S;
        let mut b = Vec::new();
        b.extend_from_slice(&(1u64 << 63).to_le_bytes());
        b.extend_from_slice(&secs.to_le_bytes());
        assert_eq!(timestamp_text(&b, false), "2020-01-01T00:00:00.500000Z");
    }
}
