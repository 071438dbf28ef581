//! MDF4 blocks: the 24-byte header, the links and the data, each field read through the checked
//! cursor; the file they come from, read at offsets that are checked against its length.
//!
//! A block's length and link count are claims of the file: they are bounded before anything is
//! allocated, and a block shorter than its type's fixed part (ASAM MDF 4.2, §6) is an error
//! naming the block, so no field is ever read as zero past a block's end. Chains of blocks are
//! followed with a set of the offsets visited, in linear time.

use std::collections::HashSet;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::ingest::cursor::{Cursor, Short};
use crate::ingest::error::IngestError;

/// The largest block (and decompressed data block) cobble reads [bytes]; loggers write blocks
/// of a few MiB.
pub(super) const MAX_BLOCK_BYTES: u64 = 256 << 20;
/// The most links a block may claim.
pub(super) const MAX_LINKS: u64 = 1 << 20;
/// The longest chain of blocks (data groups, channels, list blocks) followed.
const MAX_CHAIN: usize = 1 << 20;

/// The fixed part of each block type cobble reads: (id, data bytes, links).
const FIXED: [(&[u8; 2], usize, usize); 9] = [
    (b"HD", 32, 6),
    (b"DG", 8, 4),
    (b"CG", 32, 6),
    (b"CN", 72, 8),
    (b"CC", 24, 4),
    (b"DZ", 24, 0),
    (b"DL", 8, 1),
    (b"HL", 8, 1),
    (b"TX", 0, 0),
];

/// A block: its id, its links and its data bytes.
#[derive(Debug, Clone)]
pub(super) struct Block {
    pub offset: u64,
    pub id: [u8; 2],
    pub links: Vec<u64>,
    pub data: Vec<u8>,
    path: Arc<Path>,
}

macro_rules! field {
    ($name:ident, $at:ident, $ty:ty) => {
        /// The field of this type at byte `at` of the block's data.
        pub(super) fn $name(&self, at: usize, what: &str) -> Result<$ty, IngestError> {
            Cursor::new(&self.data, false)
                .$at(at, what)
                .map_err(|s| self.short(s))
        }
    };
}

impl Block {
    /// Link `i`, 0 (none) when the block has fewer links.
    pub(super) fn link(&self, i: usize) -> u64 {
        self.links.get(i).copied().unwrap_or(0)
    }

    fn short(&self, s: Short) -> IngestError {
        IngestError::Mdf {
            path: self.path.to_path_buf(),
            offset: self.offset,
            detail: format!(
                "##{} block: {s}; truncated or corrupt block",
                String::from_utf8_lossy(&self.id)
            ),
        }
    }

    field!(u8, u8_at, u8);
    field!(u16, u16_at, u16);
    field!(u32, u32_at, u32);
    field!(u64, u64_at, u64);
    field!(f64, f64_at, f64);
}

/// The file and how to name it in errors.
pub(super) struct Mdf {
    pub path: PathBuf,
    shared: Arc<Path>,
    file: BufReader<File>,
    pub len: u64,
}

impl Mdf {
    pub(super) fn open(path: &Path) -> Result<Mdf, IngestError> {
        let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
        let len = file.metadata().map_err(|e| IngestError::io(path, e))?.len();
        Ok(Mdf {
            path: path.to_path_buf(),
            shared: Arc::from(path),
            file: BufReader::with_capacity(1 << 16, file),
            len,
        })
    }

    /// Another handle on the file, for a reader of its own (a deflated data block).
    pub(super) fn reopen(&self) -> Result<File, IngestError> {
        self.file
            .get_ref()
            .try_clone()
            .map_err(|e| IngestError::io(&self.path, e))
    }

    pub(super) fn err(&self, offset: u64, detail: impl Into<String>) -> IngestError {
        IngestError::Mdf {
            path: self.path.clone(),
            offset,
            detail: detail.into(),
        }
    }

    /// Fills `buf` from `offset`; a range past the end of the file is a truncated file.
    pub(super) fn read_at(
        &mut self,
        offset: u64,
        buf: &mut [u8],
        what: &str,
    ) -> Result<(), IngestError> {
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

    /// The header at `offset`: its id (after `##`), length and link count, checked for being
    /// a block header of one of the ids `want`, with the link count bounded.
    pub(super) fn header(
        &mut self,
        offset: u64,
        want: &[&[u8; 2]],
    ) -> Result<([u8; 2], u64, u64), IngestError> {
        let mut head = [0u8; 24];
        self.read_at(offset, &mut head, "a block header")?;
        if &head[0..2] != b"##" || !want.iter().any(|w| head[2..4] == w[..]) {
            let names = want
                .iter()
                .map(|w| format!("##{}", String::from_utf8_lossy(&w[..])))
                .collect::<Vec<_>>()
                .join(" or ");
            return Err(self.err(
                offset,
                format!(
                    "block id {}; expected {names}",
                    crate::text::quote_input(&String::from_utf8_lossy(&head[0..4]))
                ),
            ));
        }
        let c = Cursor::new(&head, false);
        let length = c.u64_at(8, "the block length").expect("24 bytes");
        let n_links = c.u64_at(16, "the link count").expect("24 bytes");
        if n_links > MAX_LINKS || length < 24 + 8 * n_links {
            return Err(self.err(
                offset,
                format!("block of {length} bytes with {n_links} links; corrupt block header"),
            ));
        }
        Ok(([head[2], head[3]], length, n_links))
    }

    /// The block at `offset`, which must have one of the ids `want` (`b"DG"`, …) and at least
    /// its type's fixed data and links.
    pub(super) fn block(&mut self, offset: u64, want: &[&[u8; 2]]) -> Result<Block, IngestError> {
        let (id, length, n_links) = self.header(offset, want)?;
        if length > MAX_BLOCK_BYTES {
            return Err(self.err(
                offset,
                format!("block of {length} bytes; expected at most {MAX_BLOCK_BYTES}"),
            ));
        }
        let mut body = vec![0u8; (length - 24) as usize];
        self.read_at(offset + 24, &mut body, "a block")?;
        let links = body[..8 * n_links as usize]
            .chunks_exact(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8")))
            .collect::<Vec<_>>();
        let data = body.split_off(8 * n_links as usize);
        if let Some(&(_, bytes, n)) = FIXED.iter().find(|(f, _, _)| **f == id) {
            if data.len() < bytes || links.len() < n {
                return Err(self.err(
                    offset,
                    format!(
                        "##{} block with {} data bytes and {} links; expected at least {bytes} and {n}; truncated or corrupt block",
                        String::from_utf8_lossy(&id),
                        data.len(),
                        links.len()
                    ),
                ));
            }
        }
        Ok(Block {
            offset,
            id,
            links,
            data,
            path: self.shared.clone(),
        })
    }

    /// The text of a `##TX` block, or of an `##MD` block's XML (its top-level `TX`); empty for 0.
    pub(super) fn text(&mut self, offset: u64) -> Result<String, IngestError> {
        let (is_xml, s) = self.text_block(offset)?;
        Ok(if is_xml {
            super::xml::xml_properties(&s).0
        } else {
            s
        })
    }

    /// The raw XML of an `##MD` block (or the text of a `##TX` block).
    pub(super) fn xml(&mut self, offset: u64) -> Result<String, IngestError> {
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
    pub(super) fn chain(
        &mut self,
        first: u64,
        id: &[u8; 2],
        next: usize,
    ) -> Result<Vec<Block>, IngestError> {
        let mut out = Vec::new();
        let mut seen = HashSet::new();
        let mut at = first;
        while at != 0 {
            if !seen.insert(at) {
                return Err(self.err(at, "a chain of blocks that loops"));
            }
            if out.len() >= MAX_CHAIN {
                return Err(self.err(
                    at,
                    format!("a chain of more than {MAX_CHAIN} blocks; expected fewer"),
                ));
            }
            let b = self.block(at, &[id])?;
            at = b.link(next);
            out.push(b);
        }
        Ok(out)
    }
}
