//! The tidy spectra table: one row per (x, y, frequency).
//!
//! Columns `x, y, freq_hz, pxy_re, pxy_im, pxy_abs, pxy_deg, coherence, unit`. Auto-spectra are
//! the rows with x = y (imaginary part 0, coherence 1). Phases are degrees in (−180, 180],
//! `Pxy = conj(X)·Y`. The model (`cobble simulate`) writes the same layout, so measurement and
//! model overlay by joining on (x, y, freq_hz). CSV or Parquet, chosen by the extension.
//!
//! With [`TableOptions::stats`] five columns follow: `dof` (equivalent degrees of freedom of the
//! estimate), `ci_lo`, `ci_hi` (the χ² 95 % interval of an auto-spectrum; empty on cross rows),
//! `phase_unwrapped_deg` (the phase unwrapped along frequency, per pair) and `coherence_sig`
//! (the 95 % significance level of the coherence). [`TableOptions::units`] chooses output units
//! (mmWc, mbar, kPa, g …) per quantity. The estimator settings and the trial travel with the
//! table: as `# key: value` lines before the CSV header, as Parquet key-value metadata.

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
    /// Equivalent degrees of freedom (with [`TableOptions::stats`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dof: Option<f64>,
    /// Lower end of the χ² 95 % interval of an auto-spectrum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ci_lo: Option<f64>,
    /// Upper end of the χ² 95 % interval of an auto-spectrum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ci_hi: Option<f64>,
    /// Phase unwrapped along frequency [deg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_unwrapped_deg: Option<f64>,
    /// 95 % significance level of the coherence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coherence_sig: Option<f64>,
}

/// The optional columns, in order.
pub const STATS_COLUMNS: [&str; 5] = [
    "dof",
    "ci_lo",
    "ci_hi",
    "phase_unwrapped_deg",
    "coherence_sig",
];

/// What the table holds beyond the nine columns in SI.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TableOptions {
    /// Add the [`STATS_COLUMNS`].
    pub stats: bool,
    /// Output units: a channel whose quantity one of these measures is written in it (at most
    /// one per quantity); the rest in SI.
    pub units: Vec<crate::units::Unit>,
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
            dof: None,
            ci_lo: None,
            ci_hi: None,
            phase_unwrapped_deg: None,
            coherence_sig: None,
        }
    }

    fn optional(&self) -> [Option<f64>; 5] {
        [
            self.dof,
            self.ci_lo,
            self.ci_hi,
            self.phase_unwrapped_deg,
            self.coherence_sig,
        ]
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
    rows_with(spectra, pairs, fmax_hz, &TableOptions::default())
}

/// The unit channel `c` is written in under `units`, with its SI factor (a unit cobble does not
/// convert stays as logged).
fn output_unit(c: &crate::spectral::ChannelId, units: &[crate::units::Unit]) -> (String, f64) {
    let q = c.quantity;
    match units.iter().find(|u| u.is_known() && u.quantity() == q) {
        Some(u) if q != crate::units::Quantity::Dimensionless => {
            (u.symbol().to_string(), u.to_si_factor())
        }
        _ => (c.unit.clone(), 1.0),
    }
}

/// [`rows`] with the optional columns and output units of `opts`.
pub fn rows_with(
    spectra: &CrossSpectra,
    pairs: &[(usize, usize)],
    fmax_hz: Option<f64>,
    opts: &TableOptions,
) -> Vec<SpectraRow> {
    let f = &spectra.freqs_hz;
    let keep = f
        .iter()
        .filter(|&&x| fmax_hz.is_none_or(|m| x <= m * (1.0 + 1e-12)))
        .count();
    let density = spectra.config.scaling == crate::spectral::Scaling::Density;
    let (lo, hi) = spectra.psd_interval_factors(0.95);
    let sig = spectra.coherence_significance(0.05);
    let mut out = Vec::with_capacity(pairs.len() * keep);
    for &(x, y) in pairs {
        let s = spectra.cross(x, y).expect("pair estimated");
        let g = spectra.coherence(x, y).expect("pair estimated");
        let (cx, cy) = (&spectra.channels[x], &spectra.channels[y]);
        let (ux, fx) = output_unit(cx, &opts.units);
        let (uy, fy) = output_unit(cy, &opts.units);
        let unit = crate::units::pair_unit(&ux, &uy, density);
        let scale = 1.0 / (fx * fy);
        let mut unwrapped = 0.0f64;
        let mut prev: Option<f64> = None;
        for k in 0..keep {
            let mut r = SpectraRow::new(&cx.name, &cy.name, f[k], s[k] * scale, g[k], &unit);
            if opts.stats {
                let deg = r.pxy_deg;
                unwrapped = match prev {
                    None => deg,
                    Some(p) => unwrapped + wrap_deg(deg - p),
                };
                prev = Some(deg);
                r.dof = Some(spectra.edof);
                if x == y {
                    r.ci_lo = Some(r.pxy_abs * lo);
                    r.ci_hi = Some(r.pxy_abs * hi);
                }
                r.phase_unwrapped_deg = Some(unwrapped);
                r.coherence_sig = Some(sig);
            }
            out.push(r);
        }
    }
    out
}

/// An angle difference brought into (−180, 180] degrees.
fn wrap_deg(d: f64) -> f64 {
    let w = (d + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 {
        180.0
    } else {
        w
    }
}

/// The output extensions [`write`] knows (lower case, without the dot).
pub const EXTENSIONS: &[&str] = &["csv", "parquet", "pq"];

/// Writes rows as CSV (17 significant digits) or Parquet, by the extension of `path`,
/// atomically, with `meta` as `# key: value` lines before the CSV header or as Parquet
/// key-value metadata. A non-finite value is refused (nothing is written): the message names
/// the row.
pub fn write(
    path: &Path,
    rows: &[SpectraRow],
    meta: &[(String, String)],
) -> Result<(), WriteError> {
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
        .chain(r.optional().iter().flatten())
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
        Some("parquet" | "pq") => write_atomic(path, |w| write_parquet(rows, meta, w)),
        _ => write_atomic(path, |w| write_csv(rows, meta, w)),
    }
}

fn has_stats(rows: &[SpectraRow]) -> bool {
    rows.iter().any(|r| r.dof.is_some())
}

/// Writes rows as CSV to `w`, after `meta` as `# key: value` lines; names holding a delimiter,
/// a quote or a line break are quoted (RFC 4180).
pub fn write_csv(
    rows: &[SpectraRow],
    meta: &[(String, String)],
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    for (k, v) in meta {
        writeln!(w, "# {k}: {}", crate::text::escape_controls(v))?;
    }
    let stats = has_stats(rows);
    let mut out = csv::WriterBuilder::new().from_writer(w);
    let mut header: Vec<&str> = COLUMNS.to_vec();
    if stats {
        header.extend(STATS_COLUMNS);
    }
    out.write_record(&header)?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in rows {
        let mut rec = vec![
            r.x.clone(),
            r.y.clone(),
            r.freq_hz.to_string(),
            format!("{:e}", r.pxy_re),
            format!("{:e}", r.pxy_im),
            format!("{:e}", r.pxy_abs),
            r.pxy_deg.to_string(),
            r.coherence.to_string(),
            r.unit.clone(),
        ];
        if stats {
            rec.push(opt(r.dof));
            rec.push(r.ci_lo.map_or(String::new(), |x| format!("{x:e}")));
            rec.push(r.ci_hi.map_or(String::new(), |x| format!("{x:e}")));
            rec.push(opt(r.phase_unwrapped_deg));
            rec.push(opt(r.coherence_sig));
        }
        out.write_record(&rec)?;
    }
    out.flush()
}

/// The Arrow schema of the table.
pub fn schema() -> Arc<Schema> {
    schema_with(false)
}

/// The schema with the optional columns when `stats` (nullable: `ci_*` are empty on cross rows).
fn schema_with(stats: bool) -> Arc<Schema> {
    let f = |n: &str, t: DataType| Field::new(n, t, false);
    let mut fields = vec![
        f("x", DataType::Utf8),
        f("y", DataType::Utf8),
        f("freq_hz", DataType::Float64),
        f("pxy_re", DataType::Float64),
        f("pxy_im", DataType::Float64),
        f("pxy_abs", DataType::Float64),
        f("pxy_deg", DataType::Float64),
        f("coherence", DataType::Float64),
        f("unit", DataType::Utf8),
    ];
    if stats {
        fields.extend(
            STATS_COLUMNS
                .iter()
                .map(|n| Field::new(*n, DataType::Float64, true)),
        );
    }
    Arc::new(Schema::new(fields))
}

/// The rows as one Arrow record batch.
pub fn to_batch(rows: &[SpectraRow]) -> RecordBatch {
    let s = |g: fn(&SpectraRow) -> &str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(rows.iter().map(g)))
    };
    let n = |g: fn(&SpectraRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(g)))
    };
    let mut cols = vec![
        s(|r| &r.x),
        s(|r| &r.y),
        n(|r| r.freq_hz),
        n(|r| r.pxy_re),
        n(|r| r.pxy_im),
        n(|r| r.pxy_abs),
        n(|r| r.pxy_deg),
        n(|r| r.coherence),
        s(|r| &r.unit),
    ];
    let stats = has_stats(rows);
    if stats {
        for i in 0..STATS_COLUMNS.len() {
            cols.push(Arc::new(Float64Array::from_iter(
                rows.iter().map(|r| r.optional()[i]),
            )));
        }
    }
    RecordBatch::try_new(schema_with(stats), cols).expect("columns match the schema")
}

/// Writes rows as zstd Parquet to `w`.
pub fn write_parquet(
    rows: &[SpectraRow],
    meta: &[(String, String)],
    w: impl std::io::Write + Send,
) -> Result<(), parquet::errors::ParquetError> {
    let kv: Vec<parquet::file::metadata::KeyValue> = meta
        .iter()
        .map(|(k, v)| parquet::file::metadata::KeyValue::new(k.clone(), v.clone()))
        .collect();
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
        .set_key_value_metadata((!kv.is_empty()).then_some(kv))
        .build();
    let batch = to_batch(rows);
    let mut writer = parquet::arrow::ArrowWriter::try_new(w, batch.schema(), Some(props))?;
    writer.write(&batch)?;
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
            let optional: Vec<Option<Float64Array>> = STATS_COLUMNS
                .iter()
                .map(|n| {
                    b.column_by_name(n)
                        .and_then(|c| c.as_any().downcast_ref::<Float64Array>().cloned())
                })
                .collect();
            let opt = |i: usize, r: usize| {
                optional[i]
                    .as_ref()
                    .and_then(|a| (!arrow_array::Array::is_null(a, r)).then(|| a.value(r)))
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
                    dof: opt(0, r),
                    ci_lo: opt(1, r),
                    ci_hi: opt(2, r),
                    phase_unwrapped_deg: opt(3, r),
                    coherence_sig: opt(4, r),
                });
            }
        }
        Ok(out)
    } else {
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(|e| ctx(&e))?;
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
            write(&p, &rows, &[("nperseg".into(), "512".into())]).unwrap();
            assert_eq!(read(&p).unwrap(), rows, "{name}");
        }
        let mut with = rows.clone();
        with[0].dof = Some(89.5);
        with[0].ci_lo = Some(2.0);
        with[0].ci_hi = Some(3.3);
        with[0].phase_unwrapped_deg = Some(0.0);
        with[0].coherence_sig = Some(0.03);
        with[1].dof = Some(89.5);
        with[1].phase_unwrapped_deg = Some(179.9);
        with[1].coherence_sig = Some(0.03);
        for name in ["s.csv", "s.parquet"] {
            let p = dir.path().join(name);
            write(&p, &with, &[]).unwrap();
            assert_eq!(read(&p).unwrap(), with, "{name}");
        }
        assert!((rows[1].pxy_deg - (1e-3f64).atan2(-1.0).to_degrees()).abs() < 1e-12);
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn phase_wrapping() {
        assert_eq!(wrap_deg(350.0), -10.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
    }
}
