//! Ingest errors: one line each, with the file, the location and what was expected.

use std::path::PathBuf;

/// Where in a log a problem was found: a text line (CSV) or a sample/message index (Parquet,
/// MCAP). Displayed as `line 12` or `sample 12`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based physical line of a text file.
    Line(u64),
    /// 0-based sample (row) index.
    Sample(usize),
    /// 0-based message index of an MCAP topic.
    Message(usize),
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Sample(s) => write!(f, "sample {s}"),
            Location::Message(m) => write!(f, "message {m}"),
        }
    }
}

/// Everything that can be wrong with a trial log. Each message names the file first.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The extension names no format cobble reads.
    #[error("{}: unknown log format; expected .csv, .tsv, .txt, .parquet or .mcap", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// No header, no samples or no channels.
    #[error("{}: empty log: {what}", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
        /// What is missing.
        what: String,
    },
    /// A header line that cannot be understood.
    #[error("{}: {location}: bad header: {detail}", path.display())]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// What is wrong.
        detail: String,
    },
    /// No time column and no `--fs`.
    #[error("{}: no time column (expected one named time_s, t, time, timestamp or datetime, or a first column of dates and times) among: {columns}; give --fs HZ for a log without one", path.display())]
    NoTimeColumn {
        /// The file.
        path: PathBuf,
        /// Columns present.
        columns: String,
    },
    /// A cell of a date-and-time column that is not one.
    #[error("{}: {location}, time column '{column}': expected a date and time as the first row's (ISO 8601, e.g. 2026-06-12 10:15:00.010), found '{found}'", path.display())]
    BadTimestamp {
        /// The file.
        path: PathBuf,
        /// The line.
        location: Location,
        /// The column's name.
        column: String,
        /// The text found.
        found: String,
    },
    /// A cell that is not a number.
    #[error("{}: {location}, channel '{channel}': expected a number, found '{found}'", path.display())]
    BadNumber {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Column name.
        channel: String,
        /// The text found.
        found: String,
    },
    /// A NaN or infinite sample.
    #[error("{}: {location}, channel '{channel}': expected a finite sample, found {value}", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Column name.
        channel: String,
        /// The value (NaN, inf or -inf).
        value: f64,
    },
    /// A missing (null) value in a Parquet column or a missing key in an MCAP message.
    #[error("{}: {location}, channel '{channel}': value missing", path.display())]
    MissingValue {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Column name.
        channel: String,
    },
    /// A row with a different number of cells than the header.
    #[error("{}: {location}: expected {expected} cells as in the header, found {found}", path.display())]
    RaggedRow {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Header width.
        expected: usize,
        /// Row width.
        found: usize,
    },
    /// The same channel twice.
    #[error("{}: channel '{channel}' appears twice", path.display())]
    DuplicateChannel {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
    },
    /// A channel asked for that the log lacks.
    #[error(transparent)]
    MissingChannel(#[from] crate::trial::MissingChannel),
    /// A unit cobble does not know.
    #[error("{}: channel '{channel}': unknown unit '{unit}'; expected one of {accepted}", path.display(), accepted = crate::units::Unit::accepted_list())]
    UnknownUnit {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// The unit text.
        unit: String,
    },
    /// A channel the model has a role for (by its name) in a unit cobble does not convert.
    #[error("{}: channel '{channel}': unit '{unit}' is not one cobble converts, and the name makes it a {quantity}; expected {accepted} (or leave it out with --exclude, or --rename it)", path.display())]
    UnconvertedUnit {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// The unit text.
        unit: String,
        /// The quantity the name implies, in words.
        quantity: &'static str,
        /// The units accepted for it.
        accepted: String,
    },
    /// Two sources disagree on a channel's position.
    #[error("{}: channel '{channel}': the log gives position x_m = {in_log} m, the manifest {in_manifest} m; make them agree", path.display())]
    PositionConflict {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// Position in the log [m].
        in_log: f64,
        /// Position in the manifest [m].
        in_manifest: f64,
    },
    /// Two sources disagree on a channel's unit.
    #[error("{}: channel '{channel}': the log says unit {in_log}, the manifest says {in_manifest}; make them agree", path.display())]
    UnitConflict {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// Unit in the log.
        in_log: String,
        /// Unit in the manifest.
        in_manifest: String,
    },
    /// Time that does not increase.
    #[error("{}: {location}: time {t} s is not after the previous sample's {t_prev} s; expected strictly increasing time", path.display())]
    NonMonotonicTime {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Previous time.
        t_prev: f64,
        /// This time.
        t: f64,
    },
    /// Sample spacing off the median by more than 1 %.
    #[error("{}: {location}: sampling not uniform at t = {} s: step {} s against the median {} s (tolerance 1 %)", path.display(), crate::units::short(*t), crate::units::short(*dt), crate::units::short(*median_dt))]
    NonUniform {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Time of the offending sample.
        t: f64,
        /// The step into it.
        dt: f64,
        /// Median step.
        median_dt: f64,
    },
    /// Missing samples.
    #[error("{}: {location}: gap of {missing} samples at t = {} s (step {} s, median {} s); `spectra` and `info` take --gaps split to use the runs on either side", path.display(), crate::units::short(*t), crate::units::short(*dt), crate::units::short(*median_dt))]
    Gap {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Time after the gap.
        t: f64,
        /// The step across the gap.
        dt: f64,
        /// Median step.
        median_dt: f64,
        /// Roughly how many samples are missing.
        missing: u64,
    },
    /// Fewer than two samples: no sample rate.
    #[error("{}: {found} sample(s); expected at least 2 to know the sample rate", path.display())]
    TooShort {
        /// The file.
        path: PathBuf,
        /// How many samples.
        found: usize,
    },
    /// A sample rate that is not positive and finite.
    #[error("{}: sample rate {fs_hz} Hz; expected a positive number", path.display())]
    BadSampleRate {
        /// The file.
        path: PathBuf,
        /// The rate.
        fs_hz: f64,
    },
    /// A metadata value of the wrong form.
    #[error("{}: metadata '{key}' = '{value}': expected {expected}", path.display())]
    BadMetadata {
        /// The file.
        path: PathBuf,
        /// The metadata key.
        key: String,
        /// Its value as written.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// Channels of unequal length (MCAP per-sensor topics).
    #[error("{}: channel '{channel}' has {found} samples, expected {expected} as the others; channels must share one time base", path.display())]
    LengthMismatch {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// Its length.
        found: usize,
        /// The others' length.
        expected: usize,
    },
    /// Channels whose time bases differ (MCAP per-sensor topics).
    #[error("{}: channel '{channel}' starts at t = {t0} s or runs at {fs_hz} Hz, the others at t = {t0_ref} s and {fs_ref} Hz; channels must share one time base", path.display())]
    TimeBaseMismatch {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// Its start.
        t0: f64,
        /// Its rate.
        fs_hz: f64,
        /// Reference start.
        t0_ref: f64,
        /// Reference rate.
        fs_ref: f64,
    },
    /// A column that is not numeric (Parquet).
    #[error("{}: column '{channel}' has type {found}; expected a numeric column", path.display())]
    NotNumeric {
        /// The file.
        path: PathBuf,
        /// The column.
        channel: String,
        /// Its type.
        found: String,
    },
    /// A TDMS file whose segments do not add up, or that holds what cobble cannot decode.
    #[error("{}: TDMS segment {segment} (byte {offset}): {detail}", path.display())]
    Tdms {
        /// The file.
        path: PathBuf,
        /// 0-based segment number.
        segment: usize,
        /// Byte offset of the segment (or of its raw data) in the file.
        offset: u64,
        /// What is wrong and what was expected.
        detail: String,
    },
    /// An MDF4 file whose blocks do not add up, or that holds what cobble cannot decode.
    #[error("{}: MDF block at byte {offset}: {detail}", path.display())]
    Mdf {
        /// The file.
        path: PathBuf,
        /// Byte offset of the block in the file.
        offset: u64,
        /// What is wrong and what was expected.
        detail: String,
    },
    /// A group (TDMS group, MDF channel group) asked for that the file lacks.
    #[error("{}: no group '{group}'; groups: {available}", path.display())]
    NoSuchGroup {
        /// The file.
        path: PathBuf,
        /// The group asked for.
        group: String,
        /// The groups present.
        available: String,
    },
    /// A Parquet file that cannot be decoded.
    #[error("{}: corrupt Parquet: {detail}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        detail: String,
    },
    /// An MCAP file that is truncated or corrupt; nothing of it is used.
    #[error("{}: truncated or corrupt MCAP after {messages} messages: {detail}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Messages read before the damage.
        messages: usize,
        /// The reader's message.
        detail: String,
    },
    /// An MCAP message that is not what cobble expects.
    #[error("{}: topic '{topic}' {location}: {detail}", path.display())]
    McapMessage {
        /// The file.
        path: PathBuf,
        /// The MCAP topic.
        topic: String,
        /// Which message.
        location: Location,
        /// What is wrong.
        detail: String,
    },
    /// A prefilter that does not fit the channel or its sample rate.
    #[error("{}: channel '{channel}': {detail}", path.display())]
    BadPrefilter {
        /// The file.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// What is wrong and what was expected.
        detail: String,
    },
    /// A sample whose magnitude no physical channel reaches (and whose square would overflow
    /// the spectral sums).
    #[error("{}: {location}, channel '{channel}': sample {value:e} is outside ±{limit:e}; expected a physical value in the channel's unit", path.display(), limit = crate::ingest::MAX_ABS_SAMPLE)]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// Column name.
        channel: String,
        /// The value.
        value: f64,
    },
    /// Text that is not UTF-8 (a Latin-1 or UTF-16 export).
    #[error("{}: {location}: not UTF-8 text (byte 0x{byte:02x}); save the log as UTF-8", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The line, sample or message where it is.
        location: Location,
        /// The first byte that is not UTF-8.
        byte: u8,
    },
    /// Two columns that could both be the time column.
    #[error("{}: columns '{first}' and '{second}' could both be the time column; keep one (or rename the other)", path.display())]
    AmbiguousTime {
        /// The file.
        path: PathBuf,
        /// The first candidate.
        first: String,
        /// The second candidate.
        second: String,
    },
    /// A metadata key given twice with different values.
    #[error("{}: metadata '{key}' is given twice ('{first}', then '{second}'); keep one", path.display())]
    RepeatedKey {
        /// The file.
        path: PathBuf,
        /// The metadata key.
        key: String,
        /// First value.
        first: String,
        /// Second value.
        second: String,
    },
    /// A manifest that cannot be read.
    #[error("{}: bad manifest: {detail}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// A manifest entry that does not exist.
    #[error("{}: no trial named '{name}'; entries: {available}", path.display())]
    NoSuchEntry {
        /// The manifest.
        path: PathBuf,
        /// Name asked for.
        name: String,
        /// Names present.
        available: String,
    },
}

impl IngestError {
    /// Builds an [`IngestError::Io`].
    pub fn io(path: &std::path::Path, source: std::io::Error) -> IngestError {
        IngestError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
