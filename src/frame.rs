//! polars interop (cargo feature `polars`): trials and spectra tables to and from `DataFrame`,
//! and reading any table polars reads as a trial.
//!
//! A trial frame has a `time_s` column and one Float64 column per channel in SI units, named
//! after the channel. Going back, columns may also be named `name [unit]`, and the frame goes
//! through the same validation as a log file ([`crate::ingest::RawTable::into_trial`]).

use std::path::Path;

use polars::prelude::*;

use crate::ingest::{IngestError, IngestOptions, RawColumn, RawTable};
use crate::table::SpectraRow;
use crate::trial::Trial;

fn polars_err(path: &Path, e: PolarsError) -> IngestError {
    IngestError::Parquet {
        path: path.to_path_buf(),
        detail: format!("polars: {e}"),
    }
}

/// The trial as a DataFrame: `time_s` plus one SI column per channel.
pub fn trial_to_frame(trial: &Trial) -> PolarsResult<DataFrame> {
    let dt = 1.0 / trial.fs_hz;
    let time: Vec<f64> = (0..trial.n_samples())
        .map(|i| trial.t0_s + i as f64 * dt)
        .collect();
    let mut cols = vec![Column::new("time_s".into(), time)];
    for c in &trial.channels {
        cols.push(Column::new(c.name.as_str().into(), c.samples.clone()));
    }
    DataFrame::new_infer_height(cols)
}

/// A DataFrame as a trial, validated like a log file. `source` names it in errors.
pub fn frame_to_trial(
    df: &DataFrame,
    source: &Path,
    options: &IngestOptions,
) -> Result<Trial, IngestError> {
    let mut time = None;
    let mut columns = Vec::new();
    for col in df.columns() {
        let (name, unit) = crate::ingest::split_header_cell(col.name().as_str());
        let values: Vec<f64> = col
            .cast(&DataType::Float64)
            .map_err(|e| polars_err(source, e))?
            .f64()
            .map_err(|e| polars_err(source, e))?
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.ok_or_else(|| IngestError::MissingValue {
                    path: source.to_path_buf(),
                    location: crate::ingest::Location::Sample(i),
                    channel: name.clone(),
                })
            })
            .collect::<Result<_, _>>()?;
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(IngestError::NonFinite {
                path: source.to_path_buf(),
                location: crate::ingest::Location::Sample(i),
                channel: name,
                value: values[i],
            });
        }
        if time.is_none() && crate::ingest::TIME_COLUMNS.contains(&name.as_str()) {
            time = Some(values);
            continue;
        }
        let unit = unit
            .map(|u| crate::ingest::parse_unit(source, &name, &u))
            .transpose()?;
        columns.push(RawColumn { name, unit, values });
    }
    RawTable {
        path: source.to_path_buf(),
        time_base: None,
        time,
        rows: crate::ingest::RowLocations::Samples,
        columns,
        pairs: Vec::new(),
        notes: Vec::new(),
    }
    .into_trial(options)
}

/// Reads any CSV or Parquet table with polars.
pub fn read_frame(path: &Path) -> Result<DataFrame, IngestError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let df = match ext.as_deref() {
        Some("parquet" | "pq") => {
            let file = std::fs::File::open(path).map_err(|e| IngestError::io(path, e))?;
            ParquetReader::new(file).finish()
        }
        _ => CsvReadOptions::default()
            .with_has_header(true)
            .with_parse_options(CsvParseOptions::default().with_comment_prefix(Some("#")))
            .try_into_reader_with_file_path(Some(path.to_path_buf()))
            .and_then(|r| r.finish()),
    };
    df.map_err(|e| polars_err(path, e))
}

/// Reads a table with polars and validates it as a trial.
pub fn read_trial(path: &Path, options: &IngestOptions) -> Result<Trial, IngestError> {
    frame_to_trial(&read_frame(path)?, path, options)
}

/// The tidy spectra table as a DataFrame (columns of [`crate::table::COLUMNS`]).
pub fn spectra_to_frame(rows: &[SpectraRow]) -> PolarsResult<DataFrame> {
    let s = |g: fn(&SpectraRow) -> &str| rows.iter().map(g).collect::<Vec<&str>>();
    let n = |g: fn(&SpectraRow) -> f64| rows.iter().map(g).collect::<Vec<f64>>();
    DataFrame::new_infer_height(vec![
        Column::new("x".into(), s(|r| &r.x)),
        Column::new("y".into(), s(|r| &r.y)),
        Column::new("freq_hz".into(), n(|r| r.freq_hz)),
        Column::new("pxy_re".into(), n(|r| r.pxy_re)),
        Column::new("pxy_im".into(), n(|r| r.pxy_im)),
        Column::new("pxy_abs".into(), n(|r| r.pxy_abs)),
        Column::new("pxy_deg".into(), n(|r| r.pxy_deg)),
        Column::new("coherence".into(), n(|r| r.coherence)),
        Column::new("unit".into(), s(|r| &r.unit)),
    ])
}

/// A DataFrame with the tidy columns back to rows.
pub fn frame_to_spectra(df: &DataFrame) -> PolarsResult<Vec<SpectraRow>> {
    let text = |name: &str| -> PolarsResult<Vec<String>> {
        Ok(df
            .column(name)?
            .str()?
            .iter()
            .map(|v| v.unwrap_or_default().to_string())
            .collect())
    };
    let num = |name: &str| -> PolarsResult<Vec<f64>> {
        Ok(df
            .column(name)?
            .cast(&DataType::Float64)?
            .f64()?
            .iter()
            .map(|v| v.unwrap_or(f64::NAN))
            .collect())
    };
    let (x, y, unit) = (text("x")?, text("y")?, text("unit")?);
    let (f, re, im, ab, deg, coh) = (
        num("freq_hz")?,
        num("pxy_re")?,
        num("pxy_im")?,
        num("pxy_abs")?,
        num("pxy_deg")?,
        num("coherence")?,
    );
    Ok((0..df.height())
        .map(|i| SpectraRow {
            x: x[i].clone(),
            y: y[i].clone(),
            freq_hz: f[i],
            pxy_re: re[i],
            pxy_im: im[i],
            pxy_abs: ab[i],
            pxy_deg: deg[i],
            coherence: coh[i],
            unit: unit[i].clone(),
            dof: None,
            ci_lo: None,
            ci_hi: None,
            phase_unwrapped_deg: None,
            coherence_sig: None,
        })
        .collect())
}
