//! Trial logs in: CSV, Parquet and MCAP readers, the trial manifest, and validation.
//!
//! Every reader turns its file into a [`RawTable`] (named numeric columns, an optional time
//! column, key-value metadata, each value already checked for being a finite number at a known
//! location). [`RawTable::into_trial`] then does what is common: the time base (uniform, no gaps,
//! monotonic), the units (header brackets, manifest, file metadata, defaults by name) and the
//! metadata. Errors are [`IngestError`]: one line each, naming the file, the line or sample, the
//! channel and what was expected.
//!
//! Fed by the file system; feeds [`crate::trial::Trial`] to `spectral` and everything after it.

mod csv;
mod cursor;
mod error;
pub mod manifest;
mod mcap;
mod mdf;
mod meta;
mod parquet;
mod select;
pub mod sink;
pub mod stream;
mod table;
mod tdms;
mod timebase;
pub mod timestamp;

pub use error::{IngestError, Location};
pub use manifest::{Manifest, ManifestEntry};
pub use meta::ChannelInfo;
pub use select::Selection;
pub use table::{
    parse_unit, split_header as split_header_cell, RawColumn, RawTable, RowLocations, TIME_COLUMNS,
};
pub use timebase::{validate_time, validate_time_runs, GapPolicy, TimeBase};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::trial::{Metadata, Trial};

/// The largest sample magnitude accepted, in the log's unit and in SI. No sensor reads this;
/// beyond it the squares summed by the spectral estimator would overflow f64.
pub const MAX_ABS_SAMPLE: f64 = 1e100;

/// How to read a log. Plain data with `Default`; set what you need.
#[derive(Debug, Clone, Default)]
pub struct IngestOptions {
    /// Sample rate [Hz] to assume when the log has no time column. Ignored when it has one.
    pub fs_hz: Option<f64>,
    /// Units, positions and prefilters per channel (from a manifest). An explicit unit here and
    /// a different one in the log's own header is an error, never a silent choice.
    pub channels: BTreeMap<String, ChannelInfo>,
    /// Metadata that overrides the log's own (from a manifest).
    pub metadata: Option<Metadata>,
    /// Metadata the log's own overrides (a manifest's `[defaults]`).
    pub metadata_defaults: Option<Metadata>,
    /// Trial-wide prefilter for channels that give none (from a manifest).
    pub prefilter: Option<crate::trial::PrefilterSpec>,
    /// The group to read from a file that holds several (a TDMS group, an MDF channel group);
    /// `None` takes the only one, or the first with a channel cobble knows by name.
    pub group: Option<String>,
    /// What a gap in the time column is: an error (default) or a split into runs.
    pub gaps: GapPolicy,
    /// Which channels to read and under which names (`--exclude`, `--rename`, a manifest's
    /// `exclude` and `rename`).
    pub select: Selection,
}

/// The log formats cobble reads, chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Delimited text (`.csv`, `.tsv`, `.txt`).
    Csv,
    /// Apache Parquet (`.parquet`, `.pq`).
    Parquet,
    /// MCAP with JSON messages (`.mcap`).
    Mcap,
    /// NI TDMS (`.tdms`).
    Tdms,
    /// ASAM MDF 4 (`.mf4`, `.mdf`).
    Mdf4,
}

impl Format {
    /// The format of `path` from its extension.
    pub fn of(path: &Path) -> Result<Format, IngestError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("csv" | "tsv" | "txt") => Ok(Format::Csv),
            Some("parquet" | "pq") => Ok(Format::Parquet),
            Some("mcap") => Ok(Format::Mcap),
            Some("tdms") => Ok(Format::Tdms),
            Some("mf4" | "mdf") => Ok(Format::Mdf4),
            _ => Err(IngestError::UnsupportedFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Reads the log at `path` into a validated [`Trial`].
///
/// # Errors
/// Any [`IngestError`]: unreadable or empty file, missing time column, a cell that is not a
/// finite number, duplicated channels, an unknown unit, time that is not monotonic, uniform or
/// gap-free, a truncated or corrupt MCAP.
pub fn read_trial(path: &Path, options: &IngestOptions) -> Result<Trial, IngestError> {
    stream::TrialStream::open(path, options)?.collect()
}

/// Reads the log at `path` into a [`RawTable`] without assembling a trial. `group` chooses the
/// group of a file that has several (TDMS, MDF4); other formats have one and refuse a name.
pub fn read_raw(path: &Path, group: Option<&str>) -> Result<RawTable, IngestError> {
    let (head, blocks) = open_blocks(path, group)?;
    stream::raw_table(head, blocks)
}

/// Opens the log at `path` (group `group` of a TDMS or MDF4 file) for reading block by block:
/// its header, and the reader of its rows.
pub fn open_blocks(
    path: &Path,
    group: Option<&str>,
) -> Result<(stream::RawHead, Box<dyn stream::BlockSource>), IngestError> {
    let format = Format::of(path)?;
    if let (Some(g), Format::Csv | Format::Parquet | Format::Mcap) = (group, format) {
        return Err(IngestError::NoSuchGroup {
            path: path.to_path_buf(),
            group: crate::text::quote_input(g),
            available: "none (only TDMS and MDF4 files have groups)".into(),
        });
    }
    fn boxed<B: stream::BlockSource + 'static>(
        (head, blocks): (stream::RawHead, B),
    ) -> (stream::RawHead, Box<dyn stream::BlockSource>) {
        (head, Box::new(blocks))
    }
    Ok(match format {
        Format::Csv => boxed(csv::open(path)?),
        Format::Parquet => boxed(parquet::open(path)?),
        Format::Mcap => boxed(mcap::open(path)?),
        Format::Tdms => boxed(tdms::open(path, group)?),
        Format::Mdf4 => boxed(mdf::open(path, group)?),
    })
}

/// Writes `trial` to `path` in the format its extension names, atomically, so that
/// [`read_trial`] gives the same trial back (to rounding of the unit conversion). `unit_of`
/// chooses the unit each channel is written in (see [`si_units`], [`thesis_units`]).
pub fn write_trial(
    trial: &Trial,
    path: &Path,
    unit_of: &dyn Fn(&crate::trial::Channel) -> crate::units::Unit,
) -> Result<(), crate::atomic::WriteError> {
    let header = sink::LogHeader {
        metadata: trial.metadata.clone(),
        channels: trial
            .channels
            .iter()
            .map(|c| sink::SinkChannel {
                name: c.name.clone(),
                unit: unit_of(c),
                x_m: c.x_m,
                prefilter: c.prefilter,
            })
            .collect(),
        fs_hz: trial.fs_hz,
        t0_s: trial.t0_s,
        float32: false,
    };
    let mut out = sink::create(path, &header)?;
    let n = trial.n_samples();
    let mut start = 0;
    while start < n {
        let end = (start + 65536).min(n);
        let cols: Vec<&[f64]> = trial
            .channels
            .iter()
            .map(|c| &c.samples[start..end])
            .collect();
        out.write_block(&cols)?;
        start = end;
    }
    out.finish()
}

/// Every channel in its SI unit (a unit cobble does not convert stays as logged).
pub fn si_units(c: &crate::trial::Channel) -> crate::units::Unit {
    if c.source_unit.is_known() {
        c.quantity.si_unit()
    } else {
        c.source_unit
    }
}

/// Pressures in mmWc, as the thesis plots them; everything else SI.
pub fn thesis_units(c: &crate::trial::Channel) -> crate::units::Unit {
    match c.quantity {
        crate::units::Quantity::Pressure => crate::units::Unit::MmWc,
        _ => si_units(c),
    }
}

/// How a command reads its trial beyond the file itself: `--fs`, `--group`, `--gaps`,
/// `--exclude`, `--rename`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadAs {
    /// Sample rate for logs without a time column [Hz].
    pub fs_hz: Option<f64>,
    /// The group of a TDMS or MDF4 log.
    pub group: Option<String>,
    /// What a gap in the time column is.
    pub gaps: GapPolicy,
    /// Channels to leave out and to rename (after a manifest entry's own).
    pub select: Selection,
}

/// What a command was given as its trial: a log file, or an entry of a manifest
/// (`trials/trials.toml#bag_45kn`).
#[derive(Debug, Clone, PartialEq)]
pub enum TrialRef {
    /// A log file.
    File(PathBuf),
    /// An entry of a trial manifest.
    Entry {
        /// The manifest file.
        manifest: PathBuf,
        /// The entry's name.
        name: String,
    },
}

impl std::fmt::Display for TrialRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrialRef::File(p) => write!(f, "{}", p.display()),
            TrialRef::Entry { manifest, name } => write!(f, "{}#{name}", manifest.display()),
        }
    }
}

impl TrialRef {
    /// Parses `PATH` or `MANIFEST.toml#NAME`. A `.toml` path without `#NAME` is a manifest
    /// with exactly one entry, or an error listing the entries. The name is everything after
    /// the first `.toml#`, so entry names may themselves hold `#` (`trials.toml#run#2`).
    pub fn parse(text: &str) -> TrialRef {
        match text.find(".toml#") {
            Some(i) if i + 6 < text.len() => TrialRef::Entry {
                manifest: PathBuf::from(&text[..i + 5]),
                name: text[i + 6..].to_string(),
            },
            _ => TrialRef::File(PathBuf::from(text)),
        }
    }

    /// The files this reference reads: the log, and the manifest when there is one (as far as
    /// they can be resolved without reading the log). Outputs are checked against them.
    pub fn input_paths(&self) -> Vec<PathBuf> {
        let manifest = match self {
            TrialRef::File(p) if p.extension().and_then(|e| e.to_str()) == Some("toml") => {
                Some((p.clone(), None))
            }
            TrialRef::File(p) => return vec![p.clone()],
            TrialRef::Entry { manifest, name } => Some((manifest.clone(), Some(name.as_str()))),
        };
        let Some((mpath, name)) = manifest else {
            return Vec::new();
        };
        let mut out = vec![mpath.clone()];
        if let Ok(m) = Manifest::load(&mpath) {
            let entry = match name {
                Some(n) => m.entry(n).ok(),
                None => m.single_entry().ok(),
            };
            if let Some(e) = entry {
                out.push(m.log_path(e));
            }
        }
        out
    }

    /// This reference with the log it resolved to, for messages: `m.toml#name (logs/x.csv)`,
    /// or the log's path alone when the reference is the log; control characters escaped.
    pub fn with_source(&self, source: &Path) -> String {
        let source = source.display().to_string();
        crate::text::escape_controls(&match self {
            TrialRef::Entry { .. } => format!("{self} ({source})"),
            TrialRef::File(_) => source,
        })
    }

    /// Loads the trial this reference names. `fs_hz` is the sample rate for logs without a time
    /// column (`--fs`).
    pub fn load(&self, fs_hz: Option<f64>) -> Result<Trial, IngestError> {
        self.load_as(&ReadAs {
            fs_hz,
            ..Default::default()
        })
    }

    /// [`TrialRef::load`] with the reading choices of `how` (for a manifest entry they override
    /// the entry's).
    pub fn load_as(&self, how: &ReadAs) -> Result<Trial, IngestError> {
        self.open_stream(how)?.collect()
    }

    /// Opens the trial this reference names as a [`stream::TrialStream`], to be read block by
    /// block in constant memory.
    pub fn open_stream(&self, how: &ReadAs) -> Result<stream::TrialStream, IngestError> {
        let ReadAs {
            fs_hz,
            group,
            gaps,
            select,
        } = how;
        let (fs_hz, group, gaps) = (*fs_hz, group.as_deref(), *gaps);
        let from_manifest = |m: &Manifest, entry: &ManifestEntry| {
            let mut options = m.options(entry, fs_hz);
            if let Some(g) = group {
                options.group = Some(g.to_string());
            }
            options.gaps = gaps;
            options.select = options.select.then(select);
            stream::TrialStream::open(&m.log_path(entry), &options)
        };
        match self {
            TrialRef::File(p) if p.extension().and_then(|e| e.to_str()) == Some("toml") => {
                let m = Manifest::load(p)?;
                from_manifest(&m, m.single_entry()?)
            }
            TrialRef::File(p) => stream::TrialStream::open(
                p,
                &IngestOptions {
                    fs_hz,
                    group: group.map(str::to_string),
                    gaps,
                    select: select.clone(),
                    ..Default::default()
                },
            ),
            TrialRef::Entry { manifest, name } => {
                let m = Manifest::load(manifest)?;
                from_manifest(&m, m.entry(name)?)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_refs() {
        assert_eq!(
            TrialRef::parse("trials/trials.toml#bag_45kn"),
            TrialRef::Entry {
                manifest: "trials/trials.toml".into(),
                name: "bag_45kn".into()
            }
        );
        assert_eq!(
            TrialRef::parse("logs/a#b.csv"),
            TrialRef::File("logs/a#b.csv".into())
        );
        assert_eq!(TrialRef::parse("x.csv"), TrialRef::File("x.csv".into()));
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(Format::of(Path::new("a.CSV")).unwrap(), Format::Csv);
        assert_eq!(Format::of(Path::new("a.parquet")).unwrap(), Format::Parquet);
        assert_eq!(Format::of(Path::new("a.mcap")).unwrap(), Format::Mcap);
        let e = Format::of(Path::new("a.xlsx")).unwrap_err();
        assert!(e.to_string().contains("a.xlsx"), "{e}");
    }
}
