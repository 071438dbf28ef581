//! ASAM MDF 4 logs (`.mf4`: MDF 4.0–4.2 from Vector, HBM, Dewesoft, IPEmotion, asammdf),
//! read without a third-party MDF crate.
//!
//! An MDF4 file is a graph of blocks (`##HD` header, `##DG` data groups, `##CG` channel groups,
//! `##CN` channels, `##CC` conversions, `##TX`/`##MD` text and XML, `##DT`/`##DL`/`##DZ`/`##HL`
//! data). Every block starts with a 24-byte header (id, length, link count) and its links. A
//! data group's records are stored in one data block or a list of them, plain or deflated
//! (optionally transposed). A *sorted* data group holds one channel group; an *unsorted* one holds
//! several, each record preceded by its group's record id.
//!
//! What cobble takes from the file:
//! - **channels**: the fixed-length numeric channels (integers of any bit count, IEEE floats)
//!   of one channel group (`--group NAME`, NAME being the group's acquisition name, or
//!   `group N` for a nameless group in file order; by default the only group, or the first with a
//!   channel cobble knows by name). Byte-array, string and variable-length channels are left out
//!   with a note;
//! - **time**: the group's master channel of sync type time (a virtual master from the record
//!   index through its conversion). A master of angle or distance is refused;
//! - **conversions**: identity, linear and rational; anything else (tables, formulas, text) is an
//!   error naming the channel;
//! - **units**: the channel's unit block, else its conversion's (text, or the `TX` of XML);
//! - **invalidation bits**: a sample marked invalid is an error naming the sample and channel;
//! - **metadata**: the `<e name="…">` properties of the header comment's `common_properties` as the
//!   key-value metadata of every format, the header's start time as `start_time`, and a channel
//!   comment's `x_m` and `prefilter` properties.
//!
//! A file the logger did not finalise (`UnFinMF`) is refused: its cycle counts and data lengths
//! cannot be trusted.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::error::{IngestError, Location};
use super::stream::{BlockSource, RawBlock, RawHead, BLOCK_ROWS};
use super::table::{bad_name, choose_group, parse_unit, RawColumn, RowLocations};

/// The largest block (and decompressed data block) cobble reads [bytes]; loggers write blocks
/// of a few MiB.
const MAX_BLOCK_BYTES: u64 = 256 << 20;
/// The most links a block may claim.
const MAX_LINKS: u64 = 1 << 20;
/// The longest chain of blocks (data groups, channels, list blocks) followed.
const MAX_CHAIN: usize = 1 << 20;

/// A block: its id, its links and its data bytes.
#[derive(Debug, Clone)]
struct Block {
    offset: u64,
    id: [u8; 2],
    links: Vec<u64>,
    data: Vec<u8>,
}

impl Block {
    fn link(&self, i: usize) -> u64 {
        self.links.get(i).copied().unwrap_or(0)
    }
    fn u8(&self, at: usize) -> u8 {
        self.data.get(at).copied().unwrap_or(0)
    }
    fn u16(&self, at: usize) -> u16 {
        self.bytes::<2>(at).map_or(0, u16::from_le_bytes)
    }
    fn u32(&self, at: usize) -> u32 {
        self.bytes::<4>(at).map_or(0, u32::from_le_bytes)
    }
    fn u64(&self, at: usize) -> u64 {
        self.bytes::<8>(at).map_or(0, u64::from_le_bytes)
    }
    fn f64(&self, at: usize) -> f64 {
        self.bytes::<8>(at).map_or(0.0, f64::from_le_bytes)
    }
    fn bytes<const N: usize>(&self, at: usize) -> Option<[u8; N]> {
        self.data
            .get(at..at + N)
            .map(|b| b.try_into().expect("N bytes"))
    }
}

/// The file and how to name it in errors.
struct Mdf {
    path: PathBuf,
    file: BufReader<File>,
    len: u64,
}

impl Mdf {
    fn err(&self, offset: u64, detail: impl Into<String>) -> IngestError {
        IngestError::Mdf {
            path: self.path.clone(),
            offset,
            detail: detail.into(),
        }
    }

    fn read_at(&mut self, offset: u64, buf: &mut [u8], what: &str) -> Result<(), IngestError> {
        if offset
            .checked_add(buf.len() as u64)
            .is_none_or(|e| e > self.len)
        {
            return Err(self.err(
                offset,
                format!(
                    "{what} of {} bytes runs past the end of the {}-byte file; truncated file",
                    buf.len(),
                    self.len
                ),
            ));
        }
        self.file
            .seek(SeekFrom::Start(offset))
            .and_then(|_| self.file.read_exact(buf))
            .map_err(|e| IngestError::io(&self.path, e))
    }

    /// The block at `offset`, which must have one of the ids `want` (`b"DG"`, …).
    fn block(&mut self, offset: u64, want: &[&[u8; 2]]) -> Result<Block, IngestError> {
        let mut head = [0u8; 24];
        self.read_at(offset, &mut head, "a block header")?;
        let names = || {
            want.iter()
                .map(|w| format!("##{}", String::from_utf8_lossy(&w[..])))
                .collect::<Vec<_>>()
                .join(" or ")
        };
        if &head[0..2] != b"##" || !want.iter().any(|w| head[2..4] == w[..]) {
            return Err(self.err(
                offset,
                format!(
                    "block id {}; expected {}",
                    crate::text::quote_input(&String::from_utf8_lossy(&head[0..4])),
                    names()
                ),
            ));
        }
        let length = u64::from_le_bytes(head[8..16].try_into().expect("8"));
        let n_links = u64::from_le_bytes(head[16..24].try_into().expect("8"));
        if n_links > MAX_LINKS || length > MAX_BLOCK_BYTES || length < 24 + 8 * n_links {
            return Err(self.err(
                offset,
                format!("block of {length} bytes with {n_links} links; corrupt block header"),
            ));
        }
        let mut body = vec![0u8; (length - 24) as usize];
        self.read_at(offset + 24, &mut body, "a block")?;
        let links = body[..8 * n_links as usize]
            .chunks_exact(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8")))
            .collect();
        let data = body.split_off(8 * n_links as usize);
        Ok(Block {
            offset,
            id: [head[2], head[3]],
            links,
            data,
        })
    }

    /// The text of a `##TX` block, or of an `##MD` block's XML (its top-level `TX`); empty for 0.
    fn text(&mut self, offset: u64) -> Result<String, IngestError> {
        let (is_xml, s) = self.text_block(offset)?;
        Ok(if is_xml { xml_properties(&s).0 } else { s })
    }

    /// The raw XML of an `##MD` block (or the text of a `##TX` block).
    fn xml(&mut self, offset: u64) -> Result<String, IngestError> {
        Ok(self.text_block(offset)?.1)
    }

    /// Whether the block at `offset` is `##MD` (XML), and its text up to the first NUL.
    fn text_block(&mut self, offset: u64) -> Result<(bool, String), IngestError> {
        if offset == 0 {
            return Ok((false, String::new()));
        }
        let b = self.block(offset, &[b"TX", b"MD"])?;
        let end = b.data.iter().position(|&c| c == 0).unwrap_or(b.data.len());
        let s = String::from_utf8(b.data[..end].to_vec())
            .map_err(|_| self.err(offset, "text block that is not UTF-8"))?;
        Ok((&b.id == b"MD", s))
    }

    /// Follows a chain of blocks through link `next` from `first`.
    fn chain(&mut self, first: u64, id: &[u8; 2], next: usize) -> Result<Vec<Block>, IngestError> {
        let mut out = Vec::new();
        let mut at = first;
        while at != 0 {
            if out.len() >= MAX_CHAIN || out.iter().any(|b: &Block| b.offset == at) {
                return Err(self.err(at, "a chain of blocks that loops"));
            }
            let b = self.block(at, &[id])?;
            at = b.link(next);
            out.push(b);
        }
        Ok(out)
    }

    /// The pieces of a data group's record stream, in order: (offset of the data, its length,
    /// how it is stored).
    fn fragments(&mut self, offset: u64) -> Result<Vec<Fragment>, IngestError> {
        let mut out = Vec::new();
        let mut seen = std::collections::HashSet::new();
        self.collect_fragments(offset, &mut out, &mut seen, 0)?;
        Ok(out)
    }

    fn collect_fragments(
        &mut self,
        offset: u64,
        out: &mut Vec<Fragment>,
        seen: &mut std::collections::HashSet<u64>,
        depth: usize,
    ) -> Result<(), IngestError> {
        if offset == 0 {
            return Ok(());
        }
        if !seen.insert(offset) {
            return Err(self.err(offset, "a data block listed twice; corrupt data list"));
        }
        if depth > 4 {
            return Err(self.err(offset, "data lists nested more than 4 deep; corrupt data"));
        }
        // the header only: data blocks are read when their records are
        let mut head = [0u8; 24];
        self.read_at(offset, &mut head, "a block header")?;
        let id = [head[2], head[3]];
        let length = u64::from_le_bytes(head[8..16].try_into().expect("8"));
        let n_links = u64::from_le_bytes(head[16..24].try_into().expect("8"));
        match &id {
            b"DT" | b"DV" if &head[0..2] == b"##" => {
                // n_links is a claim of the file: bounded before it is multiplied
                if n_links > MAX_LINKS {
                    return Err(self.err(
                        offset,
                        format!("data block with {n_links} links; corrupt block header"),
                    ));
                }
                let start = 24 + 8 * n_links;
                if length < start || offset.saturating_add(length) > self.len {
                    return Err(self.err(
                        offset,
                        format!("data block of {length} bytes in a {}-byte file; truncated or corrupt data block", self.len),
                    ));
                }
                out.push(Fragment {
                    offset: offset + start,
                    stored: length - start,
                    original: length - start,
                    zip: None,
                });
            }
            b"DZ" if &head[0..2] == b"##" => {
                let b = self.block(offset, &[b"DZ"])?;
                if !matches!(b.data.get(0..2), Some(b"DT") | Some(b"DV")) {
                    return Err(self.err(offset, "a ##DZ block that does not hold ##DT data"));
                }
                let original = b.u64(8);
                let stored = b.u64(16);
                if original > MAX_BLOCK_BYTES || stored.saturating_add(24) > b.data.len() as u64 {
                    return Err(self.err(
                        offset,
                        format!(
                            "##DZ block of {stored} compressed bytes for {original}; corrupt block"
                        ),
                    ));
                }
                let zip = match b.u8(2) {
                    0 => Zip::Deflate,
                    1 => Zip::Transposed(b.u32(4) as usize),
                    z => {
                        return Err(self.err(
                            offset,
                            format!("compression type {z}; expected 0 (deflate) or 1 (transposition + deflate)"),
                        ))
                    }
                };
                out.push(Fragment {
                    offset: offset + 48,
                    stored,
                    original,
                    zip: Some(zip),
                });
            }
            _ => {
                let b = self.block(offset, &[b"DL", b"HL"])?;
                if &b.id == b"HL" {
                    return self.collect_fragments(b.link(0), out, seen, depth + 1);
                }
                for l in self.chain(offset, b"DL", 0)? {
                    let count = l.u32(4) as usize;
                    for i in 0..count.min(l.links.len().saturating_sub(1)) {
                        self.collect_fragments(l.link(1 + i), out, seen, depth + 1)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The bytes of a fragment, decompressed.
    fn fragment_bytes(&mut self, f: &Fragment) -> Result<Vec<u8>, IngestError> {
        let mut raw = vec![0u8; f.stored as usize];
        self.read_at(f.offset, &mut raw, "a data block")?;
        let Some(zip) = f.zip else {
            return Ok(raw);
        };
        let mut out = Vec::with_capacity(f.original as usize);
        flate2::read::ZlibDecoder::new(&raw[..])
            .take(f.original + 1)
            .read_to_end(&mut out)
            .map_err(|e| self.err(f.offset - 48, format!("##DZ data does not inflate: {e}")))?;
        if out.len() as u64 != f.original {
            return Err(self.err(
                f.offset - 48,
                format!(
                    "##DZ data inflates to {} bytes, the block says {}; corrupt block",
                    out.len(),
                    f.original
                ),
            ));
        }
        if let Zip::Transposed(cols) = zip {
            if let Some(rows) = out.len().checked_div(cols) {
                let body = rows * cols;
                let mut t = vec![0u8; out.len()];
                for c in 0..cols {
                    for r in 0..rows {
                        t[r * cols + c] = out[c * rows + r];
                    }
                }
                t[body..].copy_from_slice(&out[body..]);
                out = t;
            }
        }
        Ok(out)
    }
}

#[derive(Debug, Clone, Copy)]
enum Zip {
    Deflate,
    Transposed(usize),
}

struct Fragment {
    offset: u64,
    stored: u64,
    original: u64,
    zip: Option<Zip>,
}

/// The top-level `TX` text of an MDF XML comment and its `<e name="…">` properties.
fn xml_properties(xml: &str) -> (String, Vec<(String, String)>) {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut depth = 0usize;
    let mut tx: Option<String> = None;
    let mut in_tx = false;
    let mut prop: Option<(String, String)> = None;
    let mut props = Vec::new();
    let push =
        |in_tx: bool, prop: &mut Option<(String, String)>, tx: &mut Option<String>, s: &str| {
            if let Some((_, v)) = prop {
                v.push_str(s);
            } else if in_tx {
                tx.get_or_insert_with(String::new).push_str(s);
            }
        };
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                depth += 1;
                match e.name().as_ref() {
                    b"TX" if depth == 2 => in_tx = true,
                    b"e" => {
                        let name = e
                            .try_get_attribute("name")
                            .ok()
                            .flatten()
                            .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()));
                        prop = name.map(|n| (n, String::new()));
                    }
                    _ => {}
                }
            }
            Ok(Event::End(e)) => {
                match e.name().as_ref() {
                    b"TX" if depth == 2 => in_tx = false,
                    b"e" => props.extend(prop.take().map(|(k, v)| (k, v.trim().to_string()))),
                    _ => {}
                }
                depth = depth.saturating_sub(1);
            }
            Ok(Event::Text(t)) => {
                if let Ok(s) = t.decode() {
                    push(in_tx, &mut prop, &mut tx, &s);
                }
            }
            Ok(Event::CData(t)) => {
                if let Ok(s) = t.decode() {
                    push(in_tx, &mut prop, &mut tx, &s);
                }
            }
            Ok(Event::GeneralRef(r)) => {
                let c = r
                    .resolve_char_ref()
                    .ok()
                    .flatten()
                    .map(String::from)
                    .or_else(|| {
                        r.decode().ok().and_then(|n| {
                            quick_xml::escape::resolve_predefined_entity(&n).map(str::to_string)
                        })
                    });
                if let Some(c) = c {
                    push(in_tx, &mut prop, &mut tx, &c);
                }
            }
            Ok(Event::Eof) | Err(_) => break,
            _ => {}
        }
    }
    // not XML at all: the text itself
    let tx = tx.unwrap_or_else(|| {
        if xml.trim_start().starts_with('<') {
            String::new()
        } else {
            xml.to_string()
        }
    });
    (tx.trim().to_string(), props)
}

/// A conversion from the stored value to the physical one.
#[derive(Debug, Clone, PartialEq)]
enum Conversion {
    Identity,
    /// phys = a1·raw + a0.
    Linear {
        a0: f64,
        a1: f64,
    },
    /// phys = (p1 x² + p2 x + p3) / (p4 x² + p5 x + p6).
    Rational([f64; 6]),
}

impl Conversion {
    fn apply(&self, x: f64) -> f64 {
        match self {
            Conversion::Identity => x,
            Conversion::Linear { a0, a1 } => a1 * x + a0,
            Conversion::Rational(p) => {
                (p[0] * x * x + p[1] * x + p[2]) / (p[3] * x * x + p[4] * x + p[5])
            }
        }
    }
}

/// How to pull one channel's value out of a record.
#[derive(Debug, Clone)]
struct Layout {
    kind: ValueKind,
    byte_offset: usize,
    bit_offset: u32,
    bits: u32,
    big_endian: bool,
    /// Bit position in the invalidation bytes, when the channel uses them.
    inval_bit: Option<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum ValueKind {
    Unsigned,
    Signed,
    Float,
}

impl Layout {
    /// The bytes of the record this channel needs.
    fn span(&self) -> usize {
        self.byte_offset + (self.bit_offset as usize + self.bits as usize).div_ceil(8)
    }

    fn read(&self, record: &[u8]) -> f64 {
        let n = (self.bit_offset as usize + self.bits as usize).div_ceil(8);
        let b = &record[self.byte_offset..self.byte_offset + n];
        if self.kind == ValueKind::Float && self.bit_offset == 0 {
            return match (self.bits, self.big_endian) {
                (32, false) => f32::from_le_bytes(b[..4].try_into().expect("4")) as f64,
                (32, true) => f32::from_be_bytes(b[..4].try_into().expect("4")) as f64,
                (64, false) => f64::from_le_bytes(b[..8].try_into().expect("8")),
                _ => f64::from_be_bytes(b[..8].try_into().expect("8")),
            };
        }
        let mut word: u128 = 0;
        if self.big_endian {
            for &x in b {
                word = (word << 8) | x as u128;
            }
        } else {
            for (i, &x) in b.iter().enumerate() {
                word |= (x as u128) << (8 * i);
            }
        }
        let word = (word >> self.bit_offset) & ((1u128 << self.bits) - 1);
        match self.kind {
            ValueKind::Signed if self.bits < 128 && word >> (self.bits - 1) & 1 == 1 => {
                (word as i128 - (1i128 << self.bits)) as f64
            }
            _ => word as f64,
        }
    }
}

/// A channel to read: its column (or the time), layout and conversion.
struct Pick {
    name: String,
    column: Option<usize>,
    layout: Option<Layout>,
    conversion: Conversion,
    values: Vec<f64>,
}

/// One channel group of the file: where its records are and what they hold.
struct Group {
    name: String,
    dg: Block,
    cg: Block,
    channels: Vec<Block>,
}

/// The conversion of block `offset` (0: identity).
fn conversion(
    m: &mut Mdf,
    offset: u64,
    channel: &str,
) -> Result<(Conversion, String), IngestError> {
    if offset == 0 {
        return Ok((Conversion::Identity, String::new()));
    }
    let cc = m.block(offset, &[b"CC"])?;
    let unit = m.text(cc.link(1))?;
    let kind = cc.u8(0);
    let count = cc.u16(6) as usize;
    let val = |i: usize| cc.f64(24 + 8 * i);
    let conv = match (kind, count) {
        (0, _) => Conversion::Identity,
        (1, 2..) => Conversion::Linear {
            a0: val(0),
            a1: val(1),
        },
        (2, 6..) => Conversion::Rational([val(0), val(1), val(2), val(3), val(4), val(5)]),
        (k, _) => {
            let name = match k {
                1 | 2 => "with too few parameters",
                3 => "algebraic (a formula)",
                4 | 5 => "a value table",
                6 => "a range table",
                7..=10 => "to text",
                11 => "text to text",
                12 => "a bit field to text",
                _ => "unknown",
            };
            return Err(m.err(
                offset,
                format!(
                    "channel '{}' has a conversion of type {k} ({name}); expected identity, linear or rational",
                    crate::text::quote_input(channel)
                ),
            ));
        }
    };
    Ok((conv, unit))
}

/// Reads an MDF4 log into a [`RawTable`]: the channels of channel group `group` (its acquisition
/// name, or `group N`), or of the only group, or of the first with a channel cobble knows by
/// name.
pub fn open(path: &Path, group: Option<&str>) -> Result<(RawHead, MdfBlocks), IngestError> {
    let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let len = file.metadata().map_err(|e| IngestError::io(path, e))?.len();
    let mut m = Mdf {
        path: path.to_path_buf(),
        file: BufReader::with_capacity(1 << 16, file),
        len,
    };
    let mut id = [0u8; 64];
    m.read_at(0, &mut id, "the identification block")?;
    if &id[0..8] == b"UnFinMF " {
        return Err(m.err(
            0,
            "an unfinalised MDF file (the logger did not close it); finalise it with the logger's tool or asammdf first",
        ));
    }
    if &id[0..8] != b"MDF     " {
        return Err(m.err(
            0,
            format!(
                "file id {}; expected 'MDF     ' (not an MDF file)",
                crate::text::quote_input(&String::from_utf8_lossy(&id[0..8]))
            ),
        ));
    }
    let version = u16::from_le_bytes([id[28], id[29]]);
    if !(400..500).contains(&version) {
        return Err(m.err(
            0,
            format!("MDF version {version}; expected 4.00 to 4.2x (MDF 3 is not read)"),
        ));
    }
    let hd = m.block(64, &[b"HD"])?;
    let mut pairs: Vec<(String, String)> = Vec::new();
    let mut notes = Vec::new();
    let (description, props) = xml_properties(&m.xml(hd.link(5))?);
    pairs.extend(props);
    if !description.is_empty() && !pairs.iter().any(|(k, _)| k == "notes") {
        pairs.push(("notes".into(), description));
    }
    let start_ns = hd.u64(0);
    if start_ns != 0 {
        let t = chrono::DateTime::from_timestamp(
            (start_ns / 1_000_000_000) as i64,
            (start_ns % 1_000_000_000) as u32,
        );
        if let Some(t) = t {
            pairs.push((
                "start_time".into(),
                t.to_rfc3339_opts(chrono::SecondsFormat::Micros, true),
            ));
        }
    }

    // every channel group
    let mut groups: Vec<Group> = Vec::new();
    for dg in m.chain(hd.link(0), b"DG", 0)? {
        for cg in m.chain(dg.link(1), b"CG", 0)? {
            let name = m.text(cg.link(2))?;
            let channels = m.chain(cg.link(1), b"CN", 0)?;
            let name = if name.trim().is_empty() {
                format!("group {}", groups.len())
            } else {
                name
            };
            groups.push(Group {
                name,
                dg: dg.clone(),
                cg,
                channels,
            });
        }
    }
    let mut names = Vec::with_capacity(groups.len());
    let mut channel_names: Vec<Vec<String>> = Vec::with_capacity(groups.len());
    for g in &groups {
        names.push(g.name.clone());
        let mut ch = Vec::new();
        for c in &g.channels {
            ch.push(m.text(c.link(2))?);
        }
        channel_names.push(ch);
    }
    let named: Vec<(String, Vec<String>)> = names.into_iter().zip(channel_names).collect();
    let chosen = choose_group(path, &named, group, "MDF channel group", &mut notes)?;
    let g = &groups[chosen];
    let cg_flags = g.cg.u16(16);
    if cg_flags & 1 != 0 {
        return Err(m.err(
            g.cg.offset,
            format!(
                "channel group '{}' holds variable-length signal data; expected fixed-length records",
                crate::text::quote_input(&g.name)
            ),
        ));
    }
    let record_id = g.cg.u64(0);
    let cycles = g.cg.u64(8);
    let data_bytes = g.cg.u32(24) as usize;
    let inval_bytes = g.cg.u32(28) as usize;
    let record_len = data_bytes + inval_bytes;
    if record_len == 0 {
        return Err(m.err(
            g.cg.offset,
            format!(
                "channel group '{}' has records of 0 bytes; corrupt channel group",
                crate::text::quote_input(&g.name)
            ),
        ));
    }
    // the record count is a claim of the file: no more than its bytes could hold
    let rows_hint = cycles.min(len / record_len as u64) as usize;
    let id_size = g.dg.data.first().copied().unwrap_or(0) as usize;
    if ![0, 1, 2, 4, 8].contains(&id_size) {
        return Err(m.err(
            g.dg.offset,
            format!("record id size {id_size}; expected 0, 1, 2, 4 or 8"),
        ));
    }

    // the channels to read
    let mut picks: Vec<Pick> = Vec::new();
    let mut columns: Vec<RawColumn> = Vec::new();
    let mut time_pick: Option<usize> = None;
    let mut virtual_time: Option<Conversion> = None;
    for (c, name) in g.channels.iter().zip(&named[chosen].1) {
        let cn_type = c.u8(0);
        let sync = c.u8(1);
        let dtype = c.u8(2);
        let bit_offset = c.u8(3) as u32;
        let byte_offset = c.u32(4) as usize;
        let bits = c.u32(8);
        let flags = c.u32(12);
        let inval_pos = c.u32(16);
        if let Some(why) = bad_name(name) {
            return Err(IngestError::BadHeader {
                path: path.to_path_buf(),
                location: Location::Sample(0),
                detail: format!("an MDF channel {why}"),
            });
        }
        let (conv, cc_unit) = conversion(&mut m, c.link(4), name)?;
        let is_master = cn_type == 2 || cn_type == 3;
        if is_master {
            if sync != 1 {
                let what = match sync {
                    2 => "angle",
                    3 => "distance",
                    4 => "index",
                    _ => "none",
                };
                return Err(m.err(
                    c.offset,
                    format!(
                        "the master channel '{}' of group '{}' is of sync type {what}; expected time",
                        crate::text::quote_input(name),
                        crate::text::quote_input(&g.name)
                    ),
                ));
            }
            if let Some(t) = time_pick {
                return Err(IngestError::AmbiguousTime {
                    path: path.to_path_buf(),
                    first: picks[t].name.clone(),
                    second: name.clone(),
                });
            }
        }
        if cn_type == 3 {
            virtual_time = Some(conv);
            continue;
        }
        if cn_type != 0 && cn_type != 2 {
            notes.push(format!(
                "MDF channel '{name}' of type {cn_type} (not fixed-length data) left out"
            ));
            continue;
        }
        let kind = match dtype {
            0 | 1 => ValueKind::Unsigned,
            2 | 3 => ValueKind::Signed,
            4 | 5 => ValueKind::Float,
            _ => {
                notes.push(format!(
                    "MDF channel '{name}' of data type {dtype} (not a number) left out"
                ));
                continue;
            }
        };
        let big_endian = matches!(dtype, 1 | 3 | 5);
        let shape_ok = match kind {
            ValueKind::Float => bit_offset == 0 && (bits == 32 || bits == 64),
            _ => (1..=64).contains(&bits) && (!big_endian || (bit_offset == 0 && bits % 8 == 0)),
        };
        if !shape_ok {
            return Err(m.err(
                c.offset,
                format!(
                    "channel '{}': {bits} bits at bit {bit_offset} of data type {dtype}; expected 32- or 64-bit floats or integers of 1 to 64 bits",
                    crate::text::quote_input(name)
                ),
            ));
        }
        let layout = Layout {
            kind,
            byte_offset,
            bit_offset,
            bits,
            big_endian,
            inval_bit: (flags & 0b10 != 0).then_some(inval_pos),
        };
        if layout.span() > data_bytes {
            return Err(m.err(
                c.offset,
                format!(
                    "channel '{}' reaches byte {} of {data_bytes}-byte records; corrupt channel",
                    crate::text::quote_input(name),
                    layout.span()
                ),
            ));
        }
        if let Some(bit) = layout.inval_bit {
            if bit as usize / 8 >= inval_bytes {
                return Err(m.err(
                    c.offset,
                    format!(
                        "channel '{}' has invalidation bit {bit} but the records have {inval_bytes} invalidation bytes",
                        crate::text::quote_input(name)
                    ),
                ));
            }
        }
        if flags & 1 != 0 {
            return Err(IngestError::MissingValue {
                path: path.to_path_buf(),
                location: Location::Sample(0),
                channel: format!("{name} (every value marked invalid)"),
            });
        }
        if is_master {
            time_pick = Some(picks.len());
            picks.push(Pick {
                name: name.clone(),
                column: None,
                layout: Some(layout),
                conversion: conv,
                values: Vec::new(),
            });
            continue;
        }
        let unit_text = match m.text(c.link(6))? {
            u if !u.trim().is_empty() => u,
            _ => cc_unit,
        };
        let unit = Some(unit_text)
            .filter(|u| !u.trim().is_empty())
            .map(|u| parse_unit(path, name, u.trim()))
            .transpose()?;
        let (_, props) = xml_properties(&m.xml(c.link(7))?);
        for (k, v) in props {
            if k == "x_m" || k == "prefilter" {
                pairs.push((format!("{name}.{k}"), v));
            }
        }
        picks.push(Pick {
            name: name.clone(),
            column: Some(columns.len()),
            layout: Some(layout),
            conversion: conv,
            values: Vec::new(),
        });
        columns.push(RawColumn {
            name: name.clone(),
            unit,
            values: Vec::new(),
        });
    }

    if columns.is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: format!(
                "no numeric channels in group '{}'",
                crate::text::quote_input(&g.name)
            ),
        });
    }

    // where the records are, and the sizes of other groups' records in an unsorted group
    let fragments = m.fragments(g.dg.link(2))?;
    let mut other_sizes: Vec<(u64, usize)> = Vec::new();
    if id_size > 0 {
        for (h, other) in groups.iter().enumerate() {
            if other.dg.offset == g.dg.offset && h != chosen {
                if other.cg.u16(16) & 1 != 0 {
                    return Err(m.err(
                        other.cg.offset,
                        "an unsorted data group with variable-length records; sort the file first (asammdf or the logger's tool)",
                    ));
                }
                other_sizes.push((
                    other.cg.u64(0),
                    other.cg.u32(24) as usize + other.cg.u32(28) as usize,
                ));
            }
        }
    }
    let head = RawHead {
        path: path.to_path_buf(),
        heads: columns.iter().map(|c| (c.name.clone(), c.unit)).collect(),
        has_time: time_pick.is_some() || virtual_time.is_some(),
        time_base: None,
        pairs,
        notes,
    };
    let blocks = MdfBlocks {
        data_start: fragments.first().map_or(0, |f| f.offset),
        m,
        group: g.name.clone(),
        cg_offset: g.cg.offset,
        cycles,
        record_id,
        record_len,
        data_bytes,
        id_size,
        other_sizes,
        picks,
        virtual_time,
        n_columns: columns.len(),
        fragments,
        next_fragment: 0,
        fragment_pos: 0,
        pending: Vec::new(),
        sample: 0,
        emitted: 0,
        rows_hint,
        ended: false,
    };
    Ok((head, blocks))
}

/// The most bytes of a plain data block read at once.
const READ_PIECE: u64 = 1 << 20;

/// The records of an MDF4 channel group read data block by data block (a plain block in
/// pieces of 1 MiB, a deflated one whole): the values are decoded, converted and checked as
/// they come and handed out in blocks of rows; the record count the group states is checked
/// at the end.
pub struct MdfBlocks {
    m: Mdf,
    group: String,
    cg_offset: u64,
    cycles: u64,
    record_id: u64,
    record_len: usize,
    data_bytes: usize,
    id_size: usize,
    other_sizes: Vec<(u64, usize)>,
    picks: Vec<Pick>,
    virtual_time: Option<Conversion>,
    n_columns: usize,
    fragments: Vec<Fragment>,
    next_fragment: usize,
    /// Bytes of the current (plain) fragment read so far.
    fragment_pos: u64,
    /// Bytes read but not yet decoded (a record cut by a block boundary).
    pending: Vec<u8>,
    /// Records of the group decoded so far.
    sample: usize,
    emitted: usize,
    data_start: u64,
    rows_hint: usize,
    ended: bool,
}

impl MdfBlocks {
    /// Reads the next piece of data and decodes its whole records; false at the end.
    fn read_more(&mut self) -> Result<bool, IngestError> {
        let Some(f) = self.fragments.get(self.next_fragment) else {
            return Ok(false);
        };
        if f.zip.is_some() {
            let bytes = self.m.fragment_bytes(f)?;
            self.pending.extend_from_slice(&bytes);
            self.next_fragment += 1;
        } else {
            let piece = (f.stored - self.fragment_pos).min(READ_PIECE);
            let start = self.pending.len();
            self.pending.resize(start + piece as usize, 0);
            let offset = f.offset + self.fragment_pos;
            self.m
                .read_at(offset, &mut self.pending[start..], "a data block")?;
            self.fragment_pos += piece;
            if self.fragment_pos >= f.stored {
                self.next_fragment += 1;
                self.fragment_pos = 0;
            }
        }
        self.decode()?;
        Ok(true)
    }

    /// Decodes the whole records in `pending`.
    fn decode(&mut self) -> Result<(), IngestError> {
        let mut at = 0usize;
        let id_size = self.id_size;
        loop {
            let rest = &self.pending[at..];
            let (rid, body) = if id_size > 0 {
                if rest.len() < id_size {
                    break;
                }
                let mut v = 0u64;
                for (i, &b) in rest[..id_size].iter().enumerate() {
                    v |= (b as u64) << (8 * i);
                }
                (v, id_size)
            } else {
                (self.record_id, 0)
            };
            let size = if rid == self.record_id {
                self.record_len
            } else {
                match self.other_sizes.iter().find(|(r, _)| *r == rid) {
                    Some((_, s)) => *s,
                    None => {
                        return Err(self.m.err(
                            self.data_start,
                            format!(
                                "record id {rid} after {} records of group '{}' matches no channel group; corrupt data",
                                self.sample,
                                crate::text::quote_input(&self.group)
                            ),
                        ))
                    }
                }
            };
            if rest.len() < body + size {
                break;
            }
            if rid == self.record_id {
                let record = &rest[body..body + size];
                for p in &mut self.picks {
                    let Some(l) = &p.layout else { continue };
                    if let Some(bit) = l.inval_bit {
                        let byte = record[self.data_bytes + bit as usize / 8];
                        if byte >> (bit % 8) & 1 == 1 {
                            return Err(IngestError::MissingValue {
                                path: self.m.path.clone(),
                                location: Location::Sample(self.sample),
                                channel: format!("{} (marked invalid)", p.name),
                            });
                        }
                    }
                    let v = p.conversion.apply(l.read(record));
                    if !v.is_finite() {
                        return Err(IngestError::NonFinite {
                            path: self.m.path.clone(),
                            location: Location::Sample(self.sample),
                            channel: p.name.clone(),
                            value: v,
                        });
                    }
                    p.values.push(v);
                }
                self.sample += 1;
            }
            at += body + size;
        }
        self.pending.drain(..at);
        Ok(())
    }

    /// The checks once every data block has been read.
    fn check_end(&self) -> Result<(), IngestError> {
        if !self.pending.is_empty() {
            return Err(self.m.err(
                self.data_start,
                format!(
                    "the data ends {} bytes into a record after {} records; truncated data block",
                    self.pending.len(),
                    self.sample
                ),
            ));
        }
        if self.cycles != self.sample as u64 {
            return Err(self.m.err(
                self.cg_offset,
                format!(
                    "channel group '{}' says {} records, the data holds {}; raw-data size mismatch",
                    crate::text::quote_input(&self.group),
                    self.cycles,
                    self.sample
                ),
            ));
        }
        Ok(())
    }
}

impl BlockSource for MdfBlocks {
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        while !self.ended && self.sample - self.emitted < BLOCK_ROWS {
            if !self.read_more()? {
                self.check_end()?;
                self.ended = true;
            }
        }
        let ready = (self.sample - self.emitted).min(BLOCK_ROWS);
        if ready == 0 {
            return Ok(None);
        }
        let first = self.emitted;
        let mut columns = vec![Vec::new(); self.n_columns];
        let mut time = self
            .virtual_time
            .as_ref()
            .map(|c| (first..first + ready).map(|i| c.apply(i as f64)).collect());
        for p in &mut self.picks {
            let rest = p.values.split_off(ready);
            let v = std::mem::replace(&mut p.values, rest);
            match p.column {
                Some(c) => columns[c] = v,
                None => time = Some(v),
            }
        }
        self.emitted += ready;
        Ok(Some(RawBlock {
            time,
            columns,
            rows: RowLocations::SamplesFrom(first),
        }))
    }

    fn rows_hint(&self) -> Option<usize> {
        Some(self.rows_hint)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_comments() {
        let (tx, props) = xml_properties(
            "<HDcomment><TX>sea trial &amp; more</TX><common_properties><e name=\"speed_kn\">45</e><e name=\"craft\" type=\"string\">ses35</e></common_properties></HDcomment>",
        );
        assert_eq!(tx, "sea trial & more");
        assert_eq!(
            props,
            vec![
                ("speed_kn".to_string(), "45".to_string()),
                ("craft".to_string(), "ses35".to_string())
            ]
        );
        assert_eq!(xml_properties("plain text").0, "plain text");
    }

    #[test]
    fn bit_fields() {
        // a 12-bit signed value at bit 4 of bytes [0x30, 0xff]: 0xff3 >> 0 → -13
        let l = Layout {
            kind: ValueKind::Signed,
            byte_offset: 0,
            bit_offset: 4,
            bits: 12,
            big_endian: false,
            inval_bit: None,
        };
        assert_eq!(l.read(&[0x30, 0xff]), -13.0);
        let u = Layout {
            kind: ValueKind::Unsigned,
            ..l.clone()
        };
        assert_eq!(u.read(&[0x30, 0xff]), 4083.0);
        let be = Layout {
            kind: ValueKind::Signed,
            byte_offset: 1,
            bit_offset: 0,
            bits: 16,
            big_endian: true,
            inval_bit: None,
        };
        assert_eq!(be.read(&[0, 0xff, 0xfe]), -2.0);
        assert_eq!(
            Conversion::Rational([0.0, 2.0, 1.0, 0.0, 0.0, 1.0]).apply(3.0),
            7.0
        );
    }
}
