//! The tidy spectra table: one row per (x, y, frequency).
//!
//! Columns `x, y, freq_hz, pxy_re, pxy_im, pxy_abs, pxy_deg, coherence, unit`. Auto-spectra are
//! the rows with x = y (imaginary part 0, coherence 1). Phases are degrees in (−180, 180],
//! `Pxy = conj(X)·Y`. The model (`cobble simulate`) writes the same layout, so measurement and
//! model overlay by joining on (x, y, freq_hz). CSV or Parquet, chosen by the extension.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use num_complex::Complex64;

use crate::atomic::{write_atomic, WriteError};
use crate::spectral::CrossSpectra;

/// Column names, in order.
pub const COLUMNS: [&str; 9] = [
    "x",
    "y",
    "freq_hz",
    "pxy_re",
    "pxy_im",
    "pxy_abs",
    "pxy_deg",
    "coherence",
    "unit",
];

/// One row of the tidy table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpectraRow {
    /// First channel.
    pub x: String,
    /// Second channel.
    pub y: String,
    /// Frequency [Hz].
    pub freq_hz: f64,
    /// Re S_xy.
    pub pxy_re: f64,
    /// Im S_xy.
    pub pxy_im: f64,
    /// |S_xy|.
    pub pxy_abs: f64,
    /// arg S_xy [deg], (−180, 180].
    pub pxy_deg: f64,
    /// Coherence γ²_xy.
    pub coherence: f64,
    /// Unit of S_xy, e.g. `Pa^2/Hz`.
    pub unit: String,
}

impl SpectraRow {
    /// A row from a complex value.
    pub fn new(
        x: &str,
        y: &str,
        freq_hz: f64,
        s: Complex64,
        coherence: f64,
        unit: &str,
    ) -> SpectraRow {
        SpectraRow {
            x: x.into(),
            y: y.into(),
            freq_hz,
            pxy_re: s.re,
            pxy_im: s.im,
            pxy_abs: s.norm(),
            pxy_deg: s.arg().to_degrees(),
            coherence,
            unit: unit.into(),
        }
    }

    /// S_xy as a complex number.
    pub fn value(&self) -> Complex64 {
        Complex64::new(self.pxy_re, self.pxy_im)
    }
}

/// The rows of `spectra` for the given (x, y) channel-index pairs, bins with f ≤ `fmax_hz`.
pub fn rows(
    spectra: &CrossSpectra,
    pairs: &[(usize, usize)],
    fmax_hz: Option<f64>,
) -> Vec<SpectraRow> {
    let f = &spectra.freqs_hz;
    let keep = f
        .iter()
        .filter(|&&x| fmax_hz.is_none_or(|m| x <= m * (1.0 + 1e-12)))
        .count();
    let mut out = Vec::with_capacity(pairs.len() * keep);
    for &(x, y) in pairs {
        let s = spectra.cross(x, y).expect("pair estimated");
        let g = spectra.coherence(x, y).expect("pair estimated");
        let unit = spectra.unit(x, y);
        let (nx, ny) = (&spectra.channels[x].name, &spectra.channels[y].name);
        for k in 0..keep {
            out.push(SpectraRow::new(nx, ny, f[k], s[k], g[k], &unit));
        }
    }
    out
}

/// The output extensions [`write`] knows (lower case, without the dot).
pub const EXTENSIONS: &[&str] = &["csv", "parquet", "pq"];

/// Writes rows as CSV (17 significant digits) or Parquet, by the extension of `path`,
/// atomically. A non-finite value is refused (nothing is written): the message names the row.
pub fn write(path: &Path, rows: &[SpectraRow]) -> Result<(), WriteError> {
    if let Some(r) = rows.iter().find(|r| {
        ![
            r.freq_hz,
            r.pxy_re,
            r.pxy_im,
            r.pxy_abs,
            r.pxy_deg,
            r.coherence,
        ]
        .iter()
        .all(|v| v.is_finite())
    }) {
        return Err(WriteError::new(
            path,
            format!(
                "refused: the row ({}, {}, {} Hz) holds a non-finite value (S = {} + {}i, coherence {}); nothing written",
                r.x, r.y, r.freq_hz, r.pxy_re, r.pxy_im, r.coherence
            ),
        ));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("parquet" | "pq") => write_atomic(path, |w| write_parquet(rows, w)),
        _ => write_atomic(path, |w| write_csv(rows, w)),
    }
}

/// Writes rows as CSV to `w`; names holding a delimiter, a quote or a line break are quoted
/// (RFC 4180).
pub fn write_csv(rows: &[SpectraRow], w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut out = csv::WriterBuilder::new().from_writer(w);
    out.write_record(COLUMNS)?;
    for r in rows {
        out.write_record([
            r.x.as_str(),
            r.y.as_str(),
            &r.freq_hz.to_string(),
            &format!("{:e}", r.pxy_re),
            &format!("{:e}", r.pxy_im),
            &format!("{:e}", r.pxy_abs),
            &r.pxy_deg.to_string(),
            &r.coherence.to_string(),
            r.unit.as_str(),
        ])?;
    }
    out.flush()
}

/// The Arrow schema of the table.
pub fn schema() -> Arc<Schema> {
    let f = |n: &str, t: DataType| Field::new(n, t, false);
    Arc::new(Schema::new(vec![
        f("x", DataType::Utf8),
        f("y", DataType::Utf8),
        f("freq_hz", DataType::Float64),
        f("pxy_re", DataType::Float64),
        f("pxy_im", DataType::Float64),
        f("pxy_abs", DataType::Float64),
        f("pxy_deg", DataType::Float64),
        f("coherence", DataType::Float64),
        f("unit", DataType::Utf8),
    ]))
}

/// The rows as one Arrow record batch.
pub fn to_batch(rows: &[SpectraRow]) -> RecordBatch {
    let s = |g: fn(&SpectraRow) -> &str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(rows.iter().map(g)))
    };
    let n = |g: fn(&SpectraRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(g)))
    };
    RecordBatch::try_new(
        schema(),
        vec![
            s(|r| &r.x),
            s(|r| &r.y),
            n(|r| r.freq_hz),
            n(|r| r.pxy_re),
            n(|r| r.pxy_im),
            n(|r| r.pxy_abs),
            n(|r| r.pxy_deg),
            n(|r| r.coherence),
            s(|r| &r.unit),
        ],
    )
    .expect("columns match the schema")
}

/// Writes rows as zstd Parquet to `w`.
pub fn write_parquet(
    rows: &[SpectraRow],
    w: impl std::io::Write + Send,
) -> Result<(), parquet::errors::ParquetError> {
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
        .build();
    let mut writer = parquet::arrow::ArrowWriter::try_new(w, schema(), Some(props))?;
    writer.write(&to_batch(rows))?;
    writer.close()?;
    Ok(())
}

/// Reads a tidy table written by [`write`] (CSV or Parquet).
pub fn read(path: &Path) -> Result<Vec<SpectraRow>, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let ctx = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    if matches!(ext.as_deref(), Some("parquet" | "pq")) {
        let file = std::fs::File::open(path).map_err(|e| ctx(&e))?;
        let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
            .and_then(|b| b.build())
            .map_err(|e| ctx(&e))?;
        let mut out = Vec::new();
        for batch in reader {
            let b = batch.map_err(|e| ctx(&e))?;
            let col = |i: usize| b.column(i).clone();
            let str_at = |i: usize, r: usize| -> Result<String, String> {
                col(i)
                    .as_any()
                    .downcast_ref::<StringArray>()
                    .map(|a| a.value(r).to_string())
                    .ok_or_else(|| ctx(&format!("column {} is not text", COLUMNS[i])))
            };
            let num_at = |i: usize, r: usize| -> Result<f64, String> {
                col(i)
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .map(|a| a.value(r))
                    .ok_or_else(|| ctx(&format!("column {} is not Float64", COLUMNS[i])))
            };
            for r in 0..b.num_rows() {
                out.push(SpectraRow {
                    x: str_at(0, r)?,
                    y: str_at(1, r)?,
                    freq_hz: num_at(2, r)?,
                    pxy_re: num_at(3, r)?,
                    pxy_im: num_at(4, r)?,
                    pxy_abs: num_at(5, r)?,
                    pxy_deg: num_at(6, r)?,
                    coherence: num_at(7, r)?,
                    unit: str_at(8, r)?,
                });
            }
        }
        Ok(out)
    } else {
        let mut rdr = csv::Reader::from_path(path).map_err(|e| ctx(&e))?;
        rdr.deserialize().map(|r| r.map_err(|e| ctx(&e))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_parquet_round_trip() {
        let rows = vec![
            SpectraRow::new(
                "p_aft",
                "p_aft",
                0.0,
                Complex64::new(2.5, 0.0),
                1.0,
                "Pa^2/Hz",
            ),
            SpectraRow::new(
                "p_aft",
                "p_fwd",
                0.195,
                Complex64::new(-1.0, 1e-3),
                0.5,
                "Pa^2/Hz",
            ),
        ];
        let dir = tempfile::tempdir().unwrap();
        for name in ["t.csv", "t.parquet"] {
            let p = dir.path().join(name);
            write(&p, &rows).unwrap();
            assert_eq!(read(&p).unwrap(), rows, "{name}");
        }
        assert!((rows[1].pxy_deg - (1e-3f64).atan2(-1.0).to_degrees()).abs() < 1e-12);
    }
}
