//! Parquet logs (arrow-rs `parquet`).
//!
//! Columns are named as in CSV headers (`time_s`, `p_aft [mmWc]`); any integer or float column
//! type is accepted; nulls are errors naming the sample. The file's key-value metadata is the
//! trial metadata ([`super::meta`]). Read batch by batch into vectors reserved from the row
//! count, so memory is the samples plus one batch.

use arrow_array::{cast::AsArray, types, Array, ArrayRef};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::fs::File;
use std::path::Path;

use super::error::{IngestError, Location};
use super::stream::{BlockSource, RawBlock, RawHead, BLOCK_ROWS};
use super::table::{bad_name, is_time_name, parse_unit, split_header, time_factor, RowLocations};
use super::timestamp::Stamp;

fn corrupt(path: &Path, e: impl std::fmt::Display) -> IngestError {
    IngestError::Parquet {
        path: path.to_path_buf(),
        detail: e.to_string(),
    }
}

/// A null in `array` (whose first row is sample `offset`) as a missing value of `name`.
fn no_nulls(path: &Path, name: &str, array: &ArrayRef, offset: usize) -> Result<(), IngestError> {
    match (0..array.len()).find(|&i| array.is_null(i)) {
        Some(i) => Err(IngestError::MissingValue {
            path: path.to_path_buf(),
            location: Location::Sample(offset + i),
            channel: name.into(),
        }),
        None => Ok(()),
    }
}

/// Appends the values of `array` to `out` as f64, rejecting nulls and non-finite values.
fn extend_f64(
    path: &Path,
    name: &str,
    array: &ArrayRef,
    offset: usize,
    out: &mut Vec<f64>,
) -> Result<(), IngestError> {
    no_nulls(path, name, array, offset)?;
    let start = out.len();
    macro_rules! ext {
        ($t:ty) => {
            out.extend(
                array
                    .as_primitive::<$t>()
                    .values()
                    .iter()
                    .map(|&v| v as f64),
            )
        };
    }
    match array.data_type() {
        DataType::Float64 => {
            out.extend_from_slice(array.as_primitive::<types::Float64Type>().values())
        }
        DataType::Float32 => ext!(types::Float32Type),
        DataType::Int64 => ext!(types::Int64Type),
        DataType::Int32 => ext!(types::Int32Type),
        DataType::Int16 => ext!(types::Int16Type),
        DataType::Int8 => ext!(types::Int8Type),
        DataType::UInt64 => ext!(types::UInt64Type),
        DataType::UInt32 => ext!(types::UInt32Type),
        DataType::UInt16 => ext!(types::UInt16Type),
        DataType::UInt8 => ext!(types::UInt8Type),
        other => {
            return Err(IngestError::NotNumeric {
                path: path.to_path_buf(),
                channel: name.into(),
                found: other.to_string(),
            })
        }
    }
    if let Some(i) = out[start..].iter().position(|v| !v.is_finite()) {
        return Err(IngestError::NonFinite {
            path: path.to_path_buf(),
            location: Location::Sample(offset + i),
            channel: name.into(),
            value: out[start + i],
        });
    }
    Ok(())
}

/// The nanoseconds per count of an Arrow timestamp unit.
fn ns_per(unit: &arrow_schema::TimeUnit) -> i64 {
    match unit {
        arrow_schema::TimeUnit::Second => 1_000_000_000,
        arrow_schema::TimeUnit::Millisecond => 1_000_000,
        arrow_schema::TimeUnit::Microsecond => 1_000,
        arrow_schema::TimeUnit::Nanosecond => 1,
    }
}

/// Appends the seconds after `first` (set from the first value) of a timestamp column
/// (pandas' `DatetimeIndex`, any unit, with or without a zone).
fn extend_stamps(
    path: &Path,
    name: &str,
    array: &ArrayRef,
    offset: usize,
    first: &mut Option<Stamp>,
    out: &mut Vec<f64>,
) -> Result<(), IngestError> {
    no_nulls(path, name, array, offset)?;
    let DataType::Timestamp(unit, zone) = array.data_type() else {
        return Err(IngestError::NotNumeric {
            path: path.to_path_buf(),
            channel: name.into(),
            found: array.data_type().to_string(),
        });
    };
    let per = ns_per(unit);
    let values: &[i64] = match unit {
        arrow_schema::TimeUnit::Second => {
            array.as_primitive::<types::TimestampSecondType>().values()
        }
        arrow_schema::TimeUnit::Millisecond => array
            .as_primitive::<types::TimestampMillisecondType>()
            .values(),
        arrow_schema::TimeUnit::Microsecond => array
            .as_primitive::<types::TimestampMicrosecondType>()
            .values(),
        arrow_schema::TimeUnit::Nanosecond => array
            .as_primitive::<types::TimestampNanosecondType>()
            .values(),
    };
    for (i, &v) in values.iter().enumerate() {
        let Some(ns) = v.checked_mul(per) else {
            return Err(IngestError::BadNumber {
                path: path.to_path_buf(),
                location: Location::Sample(offset + i),
                channel: name.into(),
                found: format!("{v} {unit:?} since 1970, beyond the years 1677-2262"),
            });
        };
        let stamp = Stamp {
            ns,
            zoned: zone.is_some(),
        };
        let t0 = *first.get_or_insert(stamp);
        out.push(stamp.seconds_after(t0));
    }
    Ok(())
}

/// Checks the column chunks' byte ranges the footer claims (offsets and sizes not negative, and
/// inside the file) before any is read: the parquet crate asserts them and would panic on a
/// corrupt footer (found by fuzzing, fuzz/run.sh).
fn check_chunks(
    path: &Path,
    meta: &parquet::file::metadata::ParquetMetaData,
    file_len: u64,
) -> Result<(), IngestError> {
    for (g, rg) in meta.row_groups().iter().enumerate() {
        for c in rg.columns() {
            let start = c.dictionary_page_offset().unwrap_or(c.data_page_offset());
            let len = c.compressed_size();
            let fits = start >= 0
                && len >= 0
                && (start as u64)
                    .checked_add(len as u64)
                    .is_some_and(|end| end <= file_len);
            if !fits {
                return Err(IngestError::Parquet {
                    path: path.to_path_buf(),
                    detail: format!(
                        "corrupt footer: row group {g}, column '{}' claims bytes {start} + {len} of a {file_len}-byte file",
                        crate::text::quote_input(&c.column_path().string())
                    ),
                });
            }
        }
    }
    Ok(())
}

/// A Parquet log being read record batch by record batch.
pub struct ParquetBlocks {
    path: std::path::PathBuf,
    reader: parquet::arrow::arrow_reader::ParquetRecordBatchReader,
    /// Column of each field: a channel index, the time, or none.
    target: Vec<Option<usize>>,
    time_idx: Option<usize>,
    time_scale: f64,
    /// The time column is a timestamp column: its first value, once read.
    stamps: Option<Option<Stamp>>,
    /// Whether `start_time` is given: by the file's metadata, or handed out already.
    has_start: bool,
    names: Vec<String>,
    offset: usize,
    /// Rows the file claims, bounded by what its bytes could hold (a reservation hint).
    n_rows: usize,
}

/// Opens a Parquet log: reads its footer, schema and metadata.
///
/// The parquet crate asserts some invariants of the encoded pages instead of returning an error
/// (a variable-length integer over 10 bytes, found by fuzzing): a panic inside it, here or in
/// [`ParquetBlocks`]'s blocks, is caught and becomes a "corrupt Parquet" error naming the file,
/// not an internal error. The panic hook stays quiet meanwhile
/// ([`crate::foreign_panic_expected`]).
pub fn open(path: &Path) -> Result<(RawHead, ParquetBlocks), IngestError> {
    crate::catch_foreign(|| open_unguarded(path)).unwrap_or_else(|why| Err(gave_up(path, &why)))
}

fn gave_up(path: &Path, why: &str) -> IngestError {
    IngestError::Parquet {
        path: path.to_path_buf(),
        detail: format!(
            "the Parquet decoder gave up: {}",
            crate::text::quote_input(why)
        ),
    }
}

fn open_unguarded(path: &Path) -> Result<(RawHead, ParquetBlocks), IngestError> {
    let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| corrupt(path, e))?;
    let file_len = std::fs::metadata(path).map_or(0, |m| m.len());
    check_chunks(path, builder.metadata(), file_len)?;
    let meta = builder.metadata().file_metadata();
    // The row count is a claim of the file: reserve no more than its bytes could hold.
    let n_rows = usize::try_from(meta.num_rows())
        .unwrap_or(0)
        .min(usize::try_from(file_len.saturating_mul(8)).unwrap_or(usize::MAX))
        .min(1 << 24);
    let pairs: Vec<(String, String)> = meta
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|k| k.key != "ARROW:schema" && k.key != "pandas")
                .filter_map(|k| k.value.clone().map(|v| (k.key.clone(), v)))
                .collect()
        })
        .unwrap_or_default();
    let has_start = pairs.iter().any(|(k, _)| k == "start_time");
    let schema = builder.schema().clone();
    let mut time_idx = None;
    let mut time_scale = 1.0;
    let mut heads = Vec::new();
    let mut target: Vec<Option<usize>> = Vec::new();
    let mut notes = Vec::new();
    // pandas' DatetimeIndex: a timestamp column named as the index (`time`, or
    // `__index_level_0__` when unnamed); the first timestamp column of a time name wins
    let is_stamp = |f: &arrow_schema::Field| matches!(f.data_type(), DataType::Timestamp(..));
    let stamp_time = schema
        .fields()
        .iter()
        .position(|f| is_stamp(f) && is_time_name(&split_header(f.name()).0))
        .or_else(|| {
            let named_time = schema
                .fields()
                .iter()
                .any(|f| is_time_name(&split_header(f.name()).0));
            (!named_time)
                .then(|| {
                    schema
                        .fields()
                        .iter()
                        .position(|f| is_stamp(f) && f.name().starts_with("__index_level"))
                })
                .flatten()
        });
    for (i, field) in schema.fields().iter().enumerate() {
        let (name, unit) = split_header(field.name());
        if Some(i) == stamp_time {
            time_idx = Some(i);
            target.push(None);
            continue;
        }
        if name.starts_with("__index_level") {
            target.push(None);
            continue;
        }
        if is_stamp(field) {
            notes.push(format!(
                "column '{name}' of dates and times is not the time column; left out"
            ));
            target.push(None);
            continue;
        }
        if let Some(why) = bad_name(&name) {
            return Err(IngestError::BadHeader {
                path: path.to_path_buf(),
                location: Location::Sample(0),
                detail: format!("column {} {why}", i + 1),
            });
        }
        if is_time_name(&name) && stamp_time.is_none() {
            if let Some(t) = time_idx {
                return Err(IngestError::AmbiguousTime {
                    path: path.to_path_buf(),
                    first: split_header(schema.field(t).name()).0,
                    second: name,
                });
            }
        }
        let unit = unit.or_else(|| field.metadata().get("unit").cloned());
        if time_idx.is_none() && stamp_time.is_none() && is_time_name(&name) {
            time_scale =
                time_factor(&name, unit.as_deref()).map_err(|detail| IngestError::BadHeader {
                    path: path.to_path_buf(),
                    location: Location::Sample(0),
                    detail,
                })?;
            time_idx = Some(i);
            target.push(None);
            continue;
        }
        let unit = unit.map(|u| parse_unit(path, &name, &u)).transpose()?;
        target.push(Some(heads.len()));
        heads.push((name, unit));
    }
    let reader = builder
        .with_batch_size(BLOCK_ROWS)
        .build()
        .map_err(|e| corrupt(path, e))?;
    let head = RawHead {
        path: path.to_path_buf(),
        heads: heads.clone(),
        has_time: time_idx.is_some(),
        time_base: None,
        pairs,
        notes,
    };
    Ok((
        head,
        ParquetBlocks {
            path: path.to_path_buf(),
            reader,
            target,
            time_idx,
            time_scale,
            stamps: stamp_time.map(|_| None),
            has_start,
            names: heads.into_iter().map(|h| h.0).collect(),
            offset: 0,
            n_rows,
        },
    ))
}

impl ParquetBlocks {
    fn next_unguarded(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let path = self.path.clone();
        let Some(batch) = self.reader.next() else {
            if self.offset == 0 {
                return Err(IngestError::Empty {
                    path,
                    what: "no rows".into(),
                });
            }
            return Ok(None);
        };
        let batch = batch.map_err(|e| corrupt(&path, e))?;
        let mut columns: Vec<Vec<f64>> =
            vec![Vec::with_capacity(batch.num_rows()); self.names.len()];
        let mut time = Vec::new();
        for (i, array) in batch.columns().iter().enumerate() {
            match (
                self.target.get(i).copied().flatten(),
                Some(i) == self.time_idx,
            ) {
                (Some(c), _) => {
                    extend_f64(&path, &self.names[c], array, self.offset, &mut columns[c])?
                }
                (None, true) => match &mut self.stamps {
                    Some(first) => {
                        extend_stamps(&path, "time", array, self.offset, first, &mut time)?
                    }
                    None => {
                        extend_f64(&path, "time", array, self.offset, &mut time)?;
                        if self.time_scale != 1.0 {
                            time.iter_mut().for_each(|t| *t *= self.time_scale);
                        }
                    }
                },
                (None, false) => {}
            }
        }
        let rows = RowLocations::SamplesFrom(self.offset);
        self.offset += batch.num_rows();
        Ok(Some(RawBlock {
            time: self.time_idx.map(|_| time),
            columns,
            rows,
        }))
    }
}

impl BlockSource for ParquetBlocks {
    /// The next record batch. A panic of the decoder on corrupt pages becomes a "corrupt
    /// Parquet" error, as in [`read`].
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let path = self.path.clone();
        crate::catch_foreign(|| self.next_unguarded())
            .unwrap_or_else(|why| Err(gave_up(&path, &why)))
    }

    fn rows_hint(&self) -> Option<usize> {
        Some(self.n_rows)
    }

    /// The first timestamp as `start_time`, unless the file's metadata gives one (once).
    fn late_pairs(&mut self) -> Vec<(String, String)> {
        match self.stamps {
            Some(Some(first)) if !self.has_start => {
                self.has_start = true;
                vec![("start_time".into(), first.iso())]
            }
            _ => Vec::new(),
        }
    }

    /// Columns left out are not decoded (their values are never checked).
    fn leave_out(&mut self, columns: &[usize]) {
        for t in &mut self.target {
            if t.is_some_and(|c| columns.contains(&c)) {
                *t = None;
            }
        }
    }
}
