//! Logs read block by block, in constant memory whatever their length.
//!
//! A [`TrialStream`] opens a log, resolves its channels and metadata (the same
//! [`super::table::resolve`] as a whole-file read), checks its time base from the first block
//! (the reference step is the median step of that block) and then hands out blocks of at most
//! [`BLOCK_ROWS`] samples per channel, in SI units, each validated as it is read: a bad cell late
//! in a file is the same one-line error, naming its line or sample, as in a whole-file read, and
//! it comes before a command writes anything. Every format is read block by block: CSV rows,
//! Parquet record batches, MCAP chunks (after a first pass over the records for the channels
//! and metadata), TDMS segments and chunks, MDF4 data blocks.
//!
//! [`super::read_trial`] is a stream collected; `spectra`, `info`, `report` and `fit` consume
//! the blocks without keeping them (`report` and `fit` read a log twice: the first pass gives
//! the length, rate and moments their estimates need before the first sample).

use std::path::{Path, PathBuf};

use super::error::IngestError;
use super::table::{check_prefilters, decide_rate, resolve, to_si, RawTable, RowLocations};
use super::timebase::{median_step, TimeBase, TimeChecker};
use super::IngestOptions;
use crate::trial::{Gap, Trial};
use crate::units::Unit;

/// Samples per channel in one block.
pub const BLOCK_ROWS: usize = 1 << 16;

/// What a block reader knows before its first row.
#[derive(Debug, Clone)]
pub struct RawHead {
    /// The log file.
    pub path: PathBuf,
    /// Channel columns: name and the unit the header gives.
    pub heads: Vec<(String, Option<Unit>)>,
    /// Whether the blocks carry a time column.
    pub has_time: bool,
    /// The rate and start the file states without a time column (TDMS waveform properties).
    pub time_base: Option<TimeBase>,
    /// Key-value metadata read so far.
    pub pairs: Vec<(String, String)>,
    /// What the reader left out or reinterpreted.
    pub notes: Vec<String>,
}

/// A block of rows as read: time [s] and channel values in the log's units.
#[derive(Debug, Clone)]
pub struct RawBlock {
    /// Time of each row [s], when the log has a time column.
    pub time: Option<Vec<f64>>,
    /// One vector per channel column, equal lengths.
    pub columns: Vec<Vec<f64>>,
    /// How to name row `i` of this block in errors.
    pub rows: RowLocations,
}

/// A reader that hands out a log's rows block by block.
pub trait BlockSource {
    /// The next block, `None` at the end.
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError>;
    /// Metadata found after the first row (CSV comments between data rows), at the end.
    fn late_pairs(&mut self) -> Vec<(String, String)> {
        Vec::new()
    }
    /// The rows the file says it holds, if it says (a reservation hint, never trusted beyond
    /// what its bytes could hold).
    fn rows_hint(&self) -> Option<usize> {
        None
    }
    /// Channel columns (indices into the head's) the caller drops: a reader may leave them
    /// empty instead of decoding and checking them, so a channel left out is never validated
    /// (a GPS status column of text, a NaN while a sensor had no fix).
    fn leave_out(&mut self, _columns: &[usize]) {}
}

impl<B: BlockSource + ?Sized> BlockSource for Box<B> {
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        (**self).next_block()
    }
    fn late_pairs(&mut self) -> Vec<(String, String)> {
        (**self).late_pairs()
    }
    fn rows_hint(&self) -> Option<usize> {
        (**self).rows_hint()
    }
    fn leave_out(&mut self, columns: &[usize]) {
        (**self).leave_out(columns)
    }
}

/// A whole-file table handed out as one block.
struct WholeTable(Option<RawBlock>);

impl BlockSource for WholeTable {
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        Ok(self.0.take())
    }
}

/// A block in SI units, validated.
#[derive(Debug, Clone)]
pub struct SiBlock {
    /// One vector per channel, equal lengths.
    pub columns: Vec<Vec<f64>>,
    /// Index of the block's first sample in the record.
    pub first: usize,
    /// Gaps before samples of this block (indices in the record, `--gaps split`).
    pub gaps: Vec<Gap>,
}

impl SiBlock {
    /// Samples per channel.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }
    /// Whether the block holds no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What is known once a stream has been read to its end.
#[derive(Debug, Clone)]
pub struct StreamEnd {
    /// The time base over the whole record (the rate of the runs).
    pub time_base: TimeBase,
    /// Samples per channel.
    pub n_samples: usize,
    /// Gaps (`--gaps split`).
    pub gaps: Vec<Gap>,
    /// The trial metadata, with any found after the first row.
    pub metadata: crate::trial::Metadata,
}

/// A log being read block by block.
pub struct TrialStream {
    /// The trial without samples: channels (names, units, positions, prefilters), the rate
    /// from the first block (the final one is in [`StreamEnd`]), start and metadata.
    pub head: Trial,
    source: Box<dyn BlockSource>,
    factors: Vec<f64>,
    checker: Option<TimeChecker>,
    first: Option<RawBlock>,
    n: usize,
    gaps_seen: usize,
    pairs: Vec<(String, String)>,
    notes: Vec<String>,
    heads: Vec<(String, Option<Unit>)>,
    options: IngestOptions,
}

/// A whole-file table as a head and a one-block source.
pub fn whole(raw: RawTable) -> (RawHead, Box<dyn BlockSource>) {
    let RawTable {
        path,
        time,
        time_base,
        rows,
        columns,
        pairs,
        notes,
    } = raw;
    let head = RawHead {
        path,
        heads: columns.iter().map(|c| (c.name.clone(), c.unit)).collect(),
        has_time: time.is_some(),
        time_base,
        pairs,
        notes,
    };
    let block = RawBlock {
        time,
        columns: columns.into_iter().map(|c| c.values).collect(),
        rows,
    };
    (head, Box::new(WholeTable(Some(block))))
}

/// Reads every block of `source` into a [`RawTable`] (the inverse of [`whole`]): what
/// [`super::read_raw`] gives for the formats read block by block.
pub fn raw_table(head: RawHead, mut source: impl BlockSource) -> Result<RawTable, IngestError> {
    let hint = source.rows_hint().unwrap_or(0);
    let mut columns: Vec<super::RawColumn> = head
        .heads
        .iter()
        .map(|(name, unit)| super::RawColumn {
            name: name.clone(),
            unit: *unit,
            values: Vec::with_capacity(hint),
        })
        .collect();
    let mut time = Vec::with_capacity(if head.has_time { hint } else { 0 });
    let mut lines: Option<Vec<u64>> = None;
    while let Some(b) = source.next_block()? {
        let n = b.columns.first().map_or(0, Vec::len);
        match b.rows {
            RowLocations::Contiguous { first } => lines
                .get_or_insert_with(Vec::new)
                .extend(first..first + n as u64),
            RowLocations::Lines(l) => lines.get_or_insert_with(Vec::new).extend(l),
            RowLocations::Samples | RowLocations::SamplesFrom(_) => {}
        }
        for (c, v) in columns.iter_mut().zip(b.columns) {
            c.values.extend(v);
        }
        time.extend(b.time.unwrap_or_default());
    }
    let rows = match lines {
        None => RowLocations::Samples,
        Some(l) if l.windows(2).all(|w| w[1] == w[0] + 1) => RowLocations::Contiguous {
            first: l.first().copied().unwrap_or(1),
        },
        Some(l) => RowLocations::Lines(l),
    };
    let mut pairs = head.pairs;
    pairs.extend(source.late_pairs());
    Ok(RawTable {
        path: head.path,
        time: head.has_time.then_some(time),
        time_base: head.time_base,
        rows,
        columns,
        pairs,
        notes: head.notes,
    })
}

impl TrialStream {
    /// Opens the log at `path`: reads its header, metadata and first block.
    pub fn open(path: &Path, options: &IngestOptions) -> Result<TrialStream, IngestError> {
        let (head, source) = super::open_blocks(path, options.group.as_deref())?;
        let (head, source) = options.select.apply(head, source)?;
        TrialStream::start(head, source, options)
    }

    /// A stream over a table already read (the polars frames).
    pub fn from_table(raw: RawTable, options: &IngestOptions) -> Result<TrialStream, IngestError> {
        let (head, source) = whole(raw);
        let (head, source) = options.select.apply(head, source)?;
        TrialStream::start(head, source, options)
    }

    fn start(
        head: RawHead,
        mut source: Box<dyn BlockSource>,
        options: &IngestOptions,
    ) -> Result<TrialStream, IngestError> {
        let RawHead {
            path,
            heads,
            has_time,
            time_base,
            pairs,
            notes,
        } = head;
        let resolved = resolve(&path, &heads, &pairs, &notes, options)?;
        let first = source.next_block()?;
        let Some(first) = first.filter(|b| b.columns.first().is_some_and(|c| !c.is_empty())) else {
            return Err(IngestError::Empty {
                path,
                what: "no samples".into(),
            });
        };
        let mut checker = None;
        let stated = match (&first.time, time_base) {
            (Some(t), declared) if has_time => {
                let median = median_step(&path, t, &|i| first.rows.of(i))?;
                if let Some(tb) = declared {
                    // a time column beside waveform properties: the two must agree
                    if ((1.0 / median) - tb.fs_hz).abs() > 0.01 * tb.fs_hz {
                        return Err(IngestError::BadMetadata {
                            path,
                            key: "wf_increment".into(),
                            value: crate::units::short(1.0 / tb.fs_hz),
                            expected: format!(
                                "the step of the time column, {} s (or no waveform properties)",
                                crate::units::short(median)
                            ),
                        });
                    }
                }
                checker = Some(TimeChecker::new(&path, options.gaps, median));
                Some((
                    TimeBase {
                        fs_hz: 1.0 / median,
                        t0_s: t[0],
                    },
                    "the rate of the time column",
                ))
            }
            (_, Some(tb)) => Some((tb, "the rate the file's waveform properties give")),
            _ => None,
        };
        let tb = decide_rate(&path, stated, resolved.given_fs_hz, &heads)?;
        check_prefilters(&path, &resolved.channels, tb.fs_hz)?;
        Ok(TrialStream {
            head: Trial {
                source: path,
                fs_hz: tb.fs_hz,
                t0_s: tb.t0_s,
                channels: resolved.channels,
                metadata: resolved.metadata,
                gaps: Vec::new(),
            },
            source,
            factors: resolved.factors,
            checker,
            first: Some(first),
            n: 0,
            gaps_seen: 0,
            pairs,
            notes,
            heads,
            options: options.clone(),
        })
    }

    /// The next block in SI units, validated; `None` at the end.
    pub fn next_block(&mut self) -> Result<Option<SiBlock>, IngestError> {
        let block = match self.first.take() {
            Some(b) => b,
            None => match self.source.next_block()? {
                Some(b) => b,
                None => return Ok(None),
            },
        };
        let path = self.head.source.clone();
        let n = block.columns.first().map_or(0, Vec::len);
        for (c, col) in block.columns.iter().enumerate() {
            if col.len() != n {
                return Err(IngestError::LengthMismatch {
                    path,
                    channel: self.head.channels[c].name.clone(),
                    found: self.n + col.len(),
                    expected: self.n + n,
                });
            }
        }
        let mut gaps = Vec::new();
        if let (Some(checker), Some(t)) = (&mut self.checker, &block.time) {
            checker.feed(t, &|i| block.rows.of(i))?;
            let all = checker.gaps();
            gaps = all[self.gaps_seen..].to_vec();
            self.gaps_seen = all.len();
        }
        let mut columns = block.columns;
        for ((col, ch), &factor) in columns
            .iter_mut()
            .zip(&self.head.channels)
            .zip(&self.factors)
        {
            to_si(&path, &ch.name, col, factor, &|i| block.rows.of(i))?;
        }
        let first = self.n;
        self.n += n;
        Ok(Some(SiBlock {
            columns,
            first,
            gaps,
        }))
    }

    /// Ends the stream (after the last block): the time base over the whole record, the gaps,
    /// and the metadata with any given after the first row. Channel metadata (units, positions,
    /// prefilters) after the first row cannot be applied to blocks already handed out: it is an
    /// error naming the channel.
    pub fn finish(mut self) -> Result<StreamEnd, IngestError> {
        let (end, again) = self.end()?;
        if let Some(again) = again {
            for (a, b) in again.channels.iter().zip(&self.head.channels) {
                if a.source_unit != b.source_unit || a.x_m != b.x_m || a.prefilter != b.prefilter {
                    return Err(IngestError::BadMetadata {
                        path: self.head.source.clone(),
                        key: format!("{}.unit, .x_m or .prefilter", a.name),
                        value: "given below the first data row".into(),
                        expected: "channel metadata above the header row (a streamed log applies it from the first row)".into(),
                    });
                }
            }
        }
        Ok(end)
    }

    /// [`TrialStream::finish`] applied to the head: the trial without samples, with the whole
    /// record's rate, start, gaps and metadata, and its number of samples per channel.
    pub fn finish_head(self) -> Result<(Trial, usize), IngestError> {
        let mut head = self.head.clone();
        let end = self.finish()?;
        check_prefilters(&head.source, &head.channels, end.time_base.fs_hz)?;
        head.fs_hz = end.time_base.fs_hz;
        head.t0_s = end.time_base.t0_s;
        head.gaps = end.gaps;
        head.metadata = end.metadata;
        Ok((head, end.n_samples))
    }

    /// The end of the stream, and the channels resolved again when metadata came after the
    /// first row.
    fn end(&mut self) -> Result<(StreamEnd, Option<super::table::Resolved>), IngestError> {
        let path = self.head.source.clone();
        let late = self.source.late_pairs();
        let mut metadata = self.head.metadata.clone();
        let mut again = None;
        if !late.is_empty() {
            let mut pairs = self.pairs.clone();
            pairs.extend(late);
            let r = resolve(&path, &self.heads, &pairs, &self.notes, &self.options)?;
            metadata = r.metadata.clone();
            again = Some(r);
        }
        // a time column: the rate over its runs; otherwise the rate decided at the start
        // (waveform properties or --fs)
        let (time_base, gaps) = match self.checker.take() {
            Some(c) => c.finish()?,
            None => (
                TimeBase {
                    fs_hz: self.head.fs_hz,
                    t0_s: self.head.t0_s,
                },
                Vec::new(),
            ),
        };
        Ok((
            StreamEnd {
                time_base,
                n_samples: self.n,
                gaps,
                metadata,
            },
            again,
        ))
    }

    /// Reads every block into a [`Trial`]. Channel metadata found after the first row (CSV
    /// comments between data rows) applies to the whole record.
    pub fn collect(mut self) -> Result<Trial, IngestError> {
        let hint = self.source.rows_hint().unwrap_or(0);
        let mut samples: Vec<Vec<f64>> = vec![Vec::new(); self.head.channels.len()];
        while let Some(b) = self.next_block()? {
            for (all, col) in samples.iter_mut().zip(b.columns) {
                if b.first == 0 && hint > col.len() {
                    // the whole record reserved once: no doubling copies
                    all.reserve_exact(hint);
                }
                if all.capacity() == 0 {
                    *all = col;
                } else {
                    all.extend_from_slice(&col);
                }
            }
        }
        let mut channels = std::mem::take(&mut self.head.channels);
        for (ch, s) in channels.iter_mut().zip(samples) {
            ch.samples = s;
        }
        let (end, again) = self.end()?;
        if let Some(again) = again {
            for ((ch, new), (&old_f, &new_f)) in channels
                .iter_mut()
                .zip(again.channels)
                .zip(self.factors.iter().zip(&again.factors))
            {
                if new_f != old_f {
                    let r = new_f / old_f;
                    ch.samples.iter_mut().for_each(|v| *v *= r);
                }
                let samples = std::mem::take(&mut ch.samples);
                *ch = crate::trial::Channel { samples, ..new };
            }
        }
        check_prefilters(&self.head.source, &channels, end.time_base.fs_hz)?;
        let mut trial = self.head;
        trial.channels = channels;
        trial.fs_hz = end.time_base.fs_hz;
        trial.t0_s = end.time_base.t0_s;
        trial.gaps = end.gaps;
        trial.metadata = end.metadata;
        Ok(trial)
    }
}

impl RawTable {
    /// Validates the table and converts it to a [`Trial`] in SI units.
    pub fn into_trial(self, options: &IngestOptions) -> Result<Trial, IngestError> {
        // one block: the time check's reference step is the median of the whole column
        TrialStream::from_table(self, options)?.collect()
    }
}
