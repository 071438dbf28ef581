//! The second pass over a TDMS file: the chosen channels' raw data, block by block.
//!
//! Each picked channel has its own cursor over the runs of values it has in the file (one run
//! per segment chunk that holds it), so a block of rows is the next values of every channel
//! wherever they are: a file that writes every channel in every chunk, one that writes each in
//! its own segments, and one single segment of 10⁸ values are all read in constant memory
//! (a block per channel plus a read window per channel) and linear time. A window is one read of
//! the file covering the next values (and, in small chunks, the neighbouring channels' values
//! too), so small chunks do not cost a system call per value run.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};

use super::scaling::Scale;
use super::segments::{At, Segment};
use super::types::{decode, DataType};
use crate::ingest::error::{IngestError, Location};
use crate::ingest::stream::{BlockSource, RawBlock, BLOCK_ROWS};
use crate::ingest::table::RowLocations;

/// The bytes all the channels' read windows may hold together.
const WINDOW_BUDGET: u64 = 16 << 20;
/// The most values (rows × channels) one block of rows holds.
const VALUE_BUDGET: usize = 1 << 21;
/// The fewest rows of a block (the stream takes the reference time step from the first).
const MIN_ROWS: usize = 64;

/// Fills `buf` from `pos` of the file; its end inside them is a truncated segment.
fn read_at(file: &mut File, pos: u64, buf: &mut [u8], at: &At) -> Result<(), IngestError> {
    file.seek(SeekFrom::Start(pos))
        .and_then(|_| file.read_exact(buf))
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                at.err("the file ends inside the raw data; truncated segment")
            } else {
                IngestError::io(at.path, e)
            }
        })
}

/// A picked channel: its object, its column (none for the time channel), type, NI scaling, and
/// where its next value is.
pub(super) struct Pick {
    pub name: String,
    pub column: Option<usize>,
    /// Left out by the caller: not read.
    skip: bool,
    pub dtype: Option<DataType>,
    pub scales: Vec<Scale>,
    /// (segment, entry of its layout) for each segment that holds this channel's values.
    pub occurrences: Vec<(usize, usize)>,
    next: usize,
    chunk: u64,
    value: u64,
    window_pos: u64,
    window: Vec<u8>,
}

impl Pick {
    pub(super) fn new(name: String, column: Option<usize>) -> Pick {
        Pick {
            name,
            column,
            skip: false,
            dtype: None,
            scales: Vec::new(),
            occurrences: Vec::new(),
            next: 0,
            chunk: 0,
            value: 0,
            window_pos: 0,
            window: Vec::new(),
        }
    }

    /// The channel's next `want` values (fewer at the end of its data).
    fn read(
        &mut self,
        want: usize,
        file: &mut File,
        segments: &[Segment],
        at: &At,
        window: u64,
    ) -> Result<Vec<f64>, IngestError> {
        let mut out = Vec::with_capacity(want);
        while out.len() < want {
            let Some(&(s, e)) = self.occurrences.get(self.next) else {
                break;
            };
            let seg = &segments[s];
            let entry = seg.layout[e];
            if self.chunk >= seg.chunks {
                self.next += 1;
                self.chunk = 0;
                self.value = 0;
                continue;
            }
            if self.value >= entry.index.values {
                self.chunk += 1;
                self.value = 0;
                continue;
            }
            let size = entry.index.dtype.size().expect("a fixed-size channel");
            // no more values than a window holds (at least one): an interleaved row may be long
            let n = ((want - out.len()) as u64)
                .min(entry.index.values - self.value)
                .min((window / entry.stride.max(1)).max(1));
            let pos = seg.data_pos
                + self.chunk * seg.chunk_bytes
                + entry.offset
                + self.value * entry.stride;
            let span = (n - 1) * entry.stride + size;
            let end = self.window_pos + self.window.len() as u64;
            if pos < self.window_pos || pos + span > end {
                let data_end = seg.data_pos + seg.chunks * seg.chunk_bytes;
                let len = span.max(window.min(data_end - pos));
                self.window.resize(len as usize, 0);
                let at = At {
                    path: at.path,
                    segment: seg.index,
                    offset: seg.data_pos,
                };
                read_at(file, pos, &mut self.window, &at)?;
                self.window_pos = pos;
            }
            let base = (pos - self.window_pos) as usize;
            let (stride, size) = (entry.stride as usize, size as usize);
            out.extend((0..n as usize).map(|r| {
                let b = &self.window[base + r * stride..base + r * stride + size];
                decode(entry.index.dtype, b, seg.big_endian)
            }));
            self.value += n;
        }
        Ok(out)
    }
}

/// The raw data of a TDMS group, handed out in blocks of aligned rows, each value checked,
/// scaled and (for the time channel) converted to seconds.
pub struct TdmsBlocks {
    pub(super) path: std::path::PathBuf,
    pub(super) file: File,
    pub(super) segments: Vec<Segment>,
    pub(super) picks: Vec<Pick>,
    pub(super) time_pick: Option<usize>,
    /// The factor from the time channel's unit to seconds.
    pub(super) time_scale: f64,
    /// The first timestamp (a timestamp time channel counts from it).
    pub(super) time_t0: Option<f64>,
    pub(super) n_columns: usize,
    pub(super) emitted: usize,
    /// The rows every picked channel holds (checked equal before the first is read).
    pub(super) rows: usize,
}

impl TdmsBlocks {
    /// Checks and scales the values `v` of pick `k`, which start at sample `first`.
    fn finish(&mut self, k: usize, v: &mut [f64], first: usize) -> Result<(), IngestError> {
        let p = &self.picks[k];
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(IngestError::NonFinite {
                path: self.path.clone(),
                location: Location::Sample(first + i),
                channel: p.name.clone(),
                value: v[i],
            });
        }
        if !p.scales.is_empty() {
            for x in v.iter_mut() {
                *x = p.scales.iter().fold(*x, |y, s| s.apply(y));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(IngestError::NonFinite {
                    path: self.path.clone(),
                    location: Location::Sample(first + i),
                    channel: format!("{} (after its NI scaling)", p.name),
                    value: v[i],
                });
            }
        }
        if Some(k) == self.time_pick {
            if p.dtype == Some(DataType::Timestamp) {
                let t0 = *self
                    .time_t0
                    .get_or_insert(v.first().copied().unwrap_or(0.0));
                v.iter_mut().for_each(|x| *x -= t0);
            } else if self.time_scale != 1.0 {
                v.iter_mut().for_each(|x| *x *= self.time_scale);
            }
        }
        Ok(())
    }
}

impl BlockSource for TdmsBlocks {
    fn leave_out(&mut self, columns: &[usize]) {
        for p in &mut self.picks {
            p.skip |= p.column.is_some_and(|c| columns.contains(&c));
        }
    }

    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let per_block = (VALUE_BUDGET / self.picks.len().max(1)).clamp(MIN_ROWS, BLOCK_ROWS);
        let ready = (self.rows - self.emitted).min(per_block);
        if ready == 0 {
            return Ok(None);
        }
        // a window per channel, together within the budget (a channel's read is its span
        // when that is more)
        let window = (WINDOW_BUDGET / self.picks.len().max(1) as u64).min(1 << 20);
        let mut columns = vec![Vec::new(); self.n_columns];
        let mut time = None;
        let first = self.emitted;
        for k in 0..self.picks.len() {
            if self.picks[k].skip {
                continue;
            }
            let at = At {
                path: &self.path,
                segment: 0,
                offset: 0,
            };
            let mut v = self.picks[k].read(ready, &mut self.file, &self.segments, &at, window)?;
            if v.len() != ready {
                // the counts were checked equal from the indices: only a bug gets here
                return Err(at.err(format!(
                    "channel '{}' ends after {} values, the indices say {}",
                    crate::text::quote_input(&self.picks[k].name),
                    first + v.len(),
                    self.rows
                )));
            }
            self.finish(k, &mut v, first)?;
            match self.picks[k].column {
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
        Some(self.rows)
    }
}
