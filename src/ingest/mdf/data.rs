//! The records of an MDF4 channel group: where they are (data blocks, lists, deflated blocks)
//! and how they are read, block by block in bounded memory.
//!
//! A plain data block is read in pieces of 1 MiB; a deflated one (`##DZ`, zip type 0) is
//! inflated as a stream in pieces of the same size, so a 260 KB block that claims 256 MiB costs
//! 1 MiB; a transposed one (zip type 1) must be inflated whole to be turned back into records,
//! and is refused above [`MAX_TRANSPOSED_BYTES`]. Records are decoded only as far as the next
//! block of rows needs, and a block holds at most [`VALUE_BUDGET`] values over all channels,
//! so 500 one-bit channels in a one-byte record cost what 8 channels of 64 bits do.

use std::collections::{HashMap, HashSet};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};

use super::block::{Mdf, MAX_BLOCK_BYTES, MAX_LINKS};
use super::conversion::Conversion;
use super::records::Layout;
use crate::ingest::error::{IngestError, Location};
use crate::ingest::stream::{BlockSource, RawBlock, BLOCK_ROWS};
use crate::ingest::table::RowLocations;

/// The most bytes of a data block read (or inflated) at once.
const READ_PIECE: u64 = 1 << 20;
/// The largest transposed deflated block, which is inflated whole [bytes]. asammdf writes
/// blocks of at most 4 MiB; loggers a few MiB.
pub(super) const MAX_TRANSPOSED_BYTES: u64 = 64 << 20;
/// The most values (rows × channels) one block of rows holds.
const VALUE_BUDGET: usize = 1 << 21;
/// Data lists nested deeper than this are refused.
const MAX_LIST_DEPTH: usize = 4;

#[derive(Debug, Clone, Copy)]
pub(super) enum Zip {
    Deflate,
    Transposed(usize),
}

/// A piece of a data group's record stream: where its bytes are and how they are stored.
pub(super) struct Fragment {
    /// The block's offset (for errors).
    pub block: u64,
    /// The offset of its (stored) bytes.
    pub offset: u64,
    pub stored: u64,
    pub original: u64,
    pub zip: Option<Zip>,
}

/// The fragments of the record stream that starts at `offset` (a data block, a data list or a
/// header list), in order. Every block is visited once.
pub(super) fn fragments(m: &mut Mdf, offset: u64) -> Result<Vec<Fragment>, IngestError> {
    let mut out = Vec::new();
    let mut seen = HashSet::new();
    collect(m, offset, &mut out, &mut seen, 0)?;
    Ok(out)
}

fn collect(
    m: &mut Mdf,
    offset: u64,
    out: &mut Vec<Fragment>,
    seen: &mut HashSet<u64>,
    depth: usize,
) -> Result<(), IngestError> {
    if offset == 0 {
        return Ok(());
    }
    if !seen.insert(offset) {
        return Err(m.err(offset, "a data block listed twice; corrupt data list"));
    }
    if depth > MAX_LIST_DEPTH {
        return Err(m.err(
            offset,
            format!("data lists nested more than {MAX_LIST_DEPTH} deep; corrupt data"),
        ));
    }
    // the header only: data blocks are read when their records are
    let (id, length, n_links) = m.header(offset, &[b"DT", b"DV", b"DZ", b"DL", b"HL"])?;
    match &id {
        b"DT" | b"DV" => {
            let start = 24 + 8 * n_links;
            if offset.saturating_add(length) > m.len {
                return Err(m.err(
                    offset,
                    format!(
                        "data block of {length} bytes in a {}-byte file; truncated or corrupt data block",
                        m.len
                    ),
                ));
            }
            out.push(Fragment {
                block: offset,
                offset: offset + start,
                stored: length - start,
                original: length - start,
                zip: None,
            });
        }
        b"DZ" => {
            // the fixed part only (48 bytes): the deflated bytes are read as they inflate
            let start = 24 + 8 * n_links;
            if n_links > 0 || length < start + 24 {
                return Err(m.err(
                    offset,
                    format!("##DZ block of {length} bytes with {n_links} links; corrupt block"),
                ));
            }
            let mut fixed = [0u8; 24];
            m.read_at(offset + start, &mut fixed, "a ##DZ block")?;
            let c = crate::ingest::cursor::Cursor::new(&fixed, false);
            let field = |at: usize, what: &str| c.u64_at(at, what).expect("24 bytes");
            if !matches!(&fixed[0..2], b"DT" | b"DV") {
                return Err(m.err(offset, "a ##DZ block that does not hold ##DT data"));
            }
            let original = field(8, "the original length");
            let stored = field(16, "the stored length");
            if stored > length - start - 24 || offset.saturating_add(length) > m.len {
                return Err(m.err(
                    offset,
                    format!(
                        "##DZ block of {length} bytes says {stored} compressed bytes; truncated or corrupt block"
                    ),
                ));
            }
            let zip = match fixed[2] {
                0 => Zip::Deflate,
                1 => {
                    let cols = u32::from_le_bytes(fixed[4..8].try_into().expect("4")) as usize;
                    if original > MAX_TRANSPOSED_BYTES {
                        return Err(m.err(
                            offset,
                            format!(
                                "a transposed ##DZ block of {original} bytes; cobble inflates at most {MAX_TRANSPOSED_BYTES} at once (rewrite the file with smaller blocks, e.g. asammdf)"
                            ),
                        ));
                    }
                    Zip::Transposed(cols)
                }
                z => {
                    return Err(m.err(
                        offset,
                        format!(
                        "compression type {z}; expected 0 (deflate) or 1 (transposition + deflate)"
                    ),
                    ))
                }
            };
            if original > MAX_BLOCK_BYTES {
                return Err(m.err(
                    offset,
                    format!("##DZ block inflating to {original} bytes; expected at most {MAX_BLOCK_BYTES}"),
                ));
            }
            out.push(Fragment {
                block: offset,
                offset: offset + start + 24,
                stored,
                original,
                zip: Some(zip),
            });
        }
        b"HL" => {
            let b = m.block(offset, &[b"HL"])?;
            return collect(m, b.link(0), out, seen, depth + 1);
        }
        _ => {
            for l in m.chain(offset, b"DL", 0)? {
                let count = l.u32(4, "the data block count")? as u64;
                if count > MAX_LINKS || count as usize > l.links.len().saturating_sub(1) {
                    return Err(m.err(
                        l.offset,
                        format!(
                            "##DL block listing {count} data blocks with {} links; corrupt data list",
                            l.links.len().saturating_sub(1)
                        ),
                    ));
                }
                for i in 0..count as usize {
                    collect(m, l.link(1 + i), out, seen, depth + 1)?;
                }
            }
        }
    }
    Ok(())
}

/// A range of the file read through its own handle (so a deflate stream can pull from it while
/// the reader seeks elsewhere).
struct Span {
    file: File,
    pos: u64,
    end: u64,
}

impl Read for Span {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = (buf.len() as u64).min(self.end - self.pos) as usize;
        if n == 0 {
            return Ok(0);
        }
        self.file.seek(SeekFrom::Start(self.pos))?;
        let got = self.file.read(&mut buf[..n])?;
        self.pos += got as u64;
        Ok(got)
    }
}

/// The fragment being read.
enum Current {
    /// A plain data block: the bytes read so far.
    Plain { done: u64 },
    /// A deflated block inflating as a stream: the bytes it has given so far.
    Deflate {
        inflate: Box<flate2::read::ZlibDecoder<BufReader<Span>>>,
        done: u64,
    },
    /// A transposed block, inflated whole: the records handed on so far.
    Transposed {
        bytes: Vec<u8>,
        cols: usize,
        rows: usize,
        next_row: usize,
    },
}

/// A channel to read: its column (or the time), layout and conversion.
pub(super) struct Pick {
    pub name: String,
    pub column: Option<usize>,
    /// Left out by the caller: not decoded.
    pub skip: bool,
    pub layout: Layout,
    pub conversion: Conversion,
    pub values: Vec<f64>,
}

/// The records of an MDF4 channel group read data block by data block: the values are decoded,
/// converted and checked as they come and handed out in blocks of rows; the record count the
/// group states is checked at the end.
pub struct MdfBlocks {
    pub(super) m: Mdf,
    pub(super) group: String,
    pub(super) cg_offset: u64,
    pub(super) cycles: u64,
    pub(super) record_id: u64,
    pub(super) record_len: usize,
    pub(super) data_bytes: usize,
    pub(super) id_size: usize,
    /// Record sizes of the other channel groups of an unsorted data group, by record id.
    pub(super) other_sizes: HashMap<u64, usize>,
    pub(super) picks: Vec<Pick>,
    pub(super) virtual_time: Option<Conversion>,
    pub(super) n_columns: usize,
    pub(super) fragments: Vec<Fragment>,
    pub(super) next_fragment: usize,
    current: Option<Current>,
    /// Bytes read but not yet decoded (a record cut by a block boundary).
    pending: Vec<u8>,
    /// Records of the group decoded so far.
    sample: usize,
    emitted: usize,
    pub(super) data_start: u64,
    pub(super) rows_hint: usize,
    ended: bool,
}

impl MdfBlocks {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        m: Mdf,
        group: String,
        cg_offset: u64,
        cycles: u64,
        record_id: u64,
        (data_bytes, inval_bytes, id_size): (usize, usize, usize),
        other_sizes: HashMap<u64, usize>,
        picks: Vec<Pick>,
        virtual_time: Option<Conversion>,
        n_columns: usize,
        fragments: Vec<Fragment>,
        rows_hint: usize,
    ) -> MdfBlocks {
        MdfBlocks {
            data_start: fragments.first().map_or(0, |f| f.offset),
            m,
            group,
            cg_offset,
            cycles,
            record_id,
            record_len: data_bytes + inval_bytes,
            data_bytes,
            id_size,
            other_sizes,
            picks,
            virtual_time,
            n_columns,
            fragments,
            next_fragment: 0,
            current: None,
            pending: Vec::new(),
            sample: 0,
            emitted: 0,
            rows_hint,
            ended: false,
        }
    }

    /// Rows per block: [`BLOCK_ROWS`], fewer when many channels would pass the value budget.
    fn block_rows(&self) -> usize {
        (VALUE_BUDGET / self.picks.len().max(1)).clamp(64, BLOCK_ROWS)
    }

    /// Appends the next piece of the record stream to `pending`; false at its end.
    fn read_more(&mut self) -> Result<bool, IngestError> {
        loop {
            let Some(f) = self.fragments.get(self.next_fragment) else {
                return Ok(false);
            };
            let (block, offset, stored, original) = (f.block, f.offset, f.stored, f.original);
            let current = match self.current.take() {
                Some(c) => c,
                None => match f.zip {
                    None => Current::Plain { done: 0 },
                    Some(Zip::Deflate) => Current::Deflate {
                        inflate: Box::new(flate2::read::ZlibDecoder::new(BufReader::new(Span {
                            file: self.m.reopen()?,
                            pos: offset,
                            end: offset + stored,
                        }))),
                        done: 0,
                    },
                    Some(Zip::Transposed(cols)) => {
                        let mut raw = vec![0u8; stored as usize];
                        self.m.read_at(offset, &mut raw, "a data block")?;
                        let mut bytes = Vec::with_capacity(original as usize);
                        flate2::read::ZlibDecoder::new(&raw[..])
                            .take(original + 1)
                            .read_to_end(&mut bytes)
                            .map_err(|e| {
                                self.m
                                    .err(block, format!("##DZ data does not inflate: {e}"))
                            })?;
                        self.check_inflated(block, bytes.len() as u64, original)?;
                        let rows = bytes.len().checked_div(cols).unwrap_or(0);
                        Current::Transposed {
                            bytes,
                            cols,
                            rows,
                            next_row: 0,
                        }
                    }
                },
            };
            let start = self.pending.len();
            let finished = match current {
                Current::Plain { done } => {
                    let piece = (stored - done).min(READ_PIECE);
                    self.pending.resize(start + piece as usize, 0);
                    self.m
                        .read_at(offset + done, &mut self.pending[start..], "a data block")?;
                    let done = done + piece;
                    (done < stored).then_some(Current::Plain { done })
                }
                Current::Deflate { mut inflate, done } => {
                    // one byte more than the block claims shows a block that inflates to more
                    let want = (original + 1 - done).min(READ_PIECE);
                    let got = (&mut *inflate)
                        .take(want)
                        .read_to_end(&mut self.pending)
                        .map_err(|e| {
                            self.m
                                .err(block, format!("##DZ data does not inflate: {e}"))
                        })? as u64;
                    let done = done + got;
                    if done > original || got < want {
                        self.check_inflated(block, done, original)?;
                        None
                    } else {
                        Some(Current::Deflate { inflate, done })
                    }
                }
                Current::Transposed {
                    bytes,
                    cols,
                    rows,
                    next_row,
                } => {
                    let n = (READ_PIECE as usize / cols.max(1))
                        .max(1)
                        .min(rows - next_row);
                    self.pending.reserve(n * cols);
                    for r in next_row..next_row + n {
                        self.pending.extend((0..cols).map(|c| bytes[c * rows + r]));
                    }
                    if next_row + n < rows {
                        Some(Current::Transposed {
                            bytes,
                            cols,
                            rows,
                            next_row: next_row + n,
                        })
                    } else {
                        // the bytes after the last whole row are stored as they are
                        self.pending.extend_from_slice(&bytes[rows * cols..]);
                        None
                    }
                }
            };
            match finished {
                Some(c) => self.current = Some(c),
                None => self.next_fragment += 1,
            }
            if self.pending.len() > start || self.current.is_none() {
                return Ok(true);
            }
        }
    }

    fn check_inflated(&self, block: u64, got: u64, original: u64) -> Result<(), IngestError> {
        if got != original {
            let got = if got > original {
                format!("more than {original}")
            } else {
                got.to_string()
            };
            return Err(self.m.err(
                block,
                format!(
                    "##DZ data inflates to {got} bytes, the block says {original}; corrupt block"
                ),
            ));
        }
        Ok(())
    }

    /// Decodes whole records from `pending` until the next block of rows is full.
    fn decode(&mut self, rows: usize) -> Result<(), IngestError> {
        let mut at = 0usize;
        let id_size = self.id_size;
        while self.sample - self.emitted < rows {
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
                match self.other_sizes.get(&rid) {
                    Some(&s) => s,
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
                for p in self.picks.iter_mut().filter(|p| !p.skip) {
                    let l = &p.layout;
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
    fn leave_out(&mut self, columns: &[usize]) {
        for p in &mut self.picks {
            p.skip |= p.column.is_some_and(|c| columns.contains(&c));
        }
    }

    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let rows = self.block_rows();
        loop {
            self.decode(rows)?;
            if self.ended || self.sample - self.emitted >= rows {
                break;
            }
            if !self.read_more()? {
                // every whole record is decoded (the block is not full)
                self.check_end()?;
                self.ended = true;
            }
        }
        let ready = (self.sample - self.emitted).min(rows);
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
            // every pick holds exactly `ready` values: a block never holds more than one
            let v = std::mem::take(&mut p.values);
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
