//! Tables of named columns (text or numbers, missing values allowed) written as CSV and
//! Parquet: the report's summary, the sweep's table. Column names carry their unit as a suffix
//! (`acc_bow_rms_mps2`), so a table is self-describing in pandas, polars or DuckDB.

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};

/// A column's values, one per row (`None`: not available for that row).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Text (a missing value is `None`).
    Text(Vec<Option<String>>),
    /// Numbers, in the unit the column name gives.
    Number(Vec<Option<f64>>),
}

/// A column: a machine name (with its unit as a suffix), a heading for people, and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name in the CSV/Parquet files, e.g. `acc_bow_rms_mps2`.
    pub name: String,
    /// Heading in the HTML table, e.g. `bow`, under its group.
    pub heading: String,
    /// The heading over a run of columns in the HTML table (`rms acceleration [m/s²]`); empty
    /// for a column on its own.
    pub group: String,
    /// Decimals shown in the HTML table (`None`: four significant digits).
    pub decimals: Option<usize>,
    /// What the column holds, as the heading's tooltip.
    pub title: String,
    /// Values, one per row.
    pub values: Values,
}

impl Column {
    /// The column with only the rows `rows` (in that order).
    pub fn rows(&self, rows: &[usize]) -> Column {
        let values = match &self.values {
            Values::Text(v) => Values::Text(rows.iter().map(|&i| v[i].clone()).collect()),
            Values::Number(v) => Values::Number(rows.iter().map(|&i| v[i]).collect()),
        };
        Column {
            values,
            ..self.clone()
        }
    }

    pub fn in_group(mut self, group: &str) -> Column {
        self.group = group.into();
        self
    }

    pub fn decimals(mut self, d: usize) -> Column {
        self.decimals = Some(d);
        self
    }

    pub fn titled(mut self, t: &str) -> Column {
        self.title = t.into();
        self
    }
}

fn column(name: &str, heading: &str, values: Values) -> Column {
    Column {
        name: name.into(),
        heading: heading.into(),
        group: String::new(),
        decimals: None,
        title: String::new(),
        values,
    }
}

/// A text column.
pub fn text(name: &str, heading: &str, v: Vec<Option<String>>) -> Column {
    column(name, heading, Values::Text(v))
}

/// A number column.
pub fn number(name: &str, heading: &str, v: Vec<Option<f64>>) -> Column {
    column(name, heading, Values::Number(v))
}

/// Writes the columns as CSV (empty fields for missing values; numbers in Rust's shortest
/// round-trip form).
pub fn write_csv<W: std::io::Write>(cols: &[Column], w: W) -> Result<(), csv::Error> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record(cols.iter().map(|c| c.name.as_str()))?;
    let n = cols.first().map_or(0, |c| match &c.values {
        Values::Text(v) => v.len(),
        Values::Number(v) => v.len(),
    });
    for i in 0..n {
        out.write_record(cols.iter().map(|c| match &c.values {
            Values::Text(v) => v[i].clone().unwrap_or_default(),
            Values::Number(v) => v[i].map(|x| x.to_string()).unwrap_or_default(),
        }))?;
    }
    out.flush()?;
    Ok(())
}

/// The columns as one Arrow batch (Utf8 and Float64, nullable).
pub fn to_batch(cols: &[Column]) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let fields: Vec<Field> = cols
        .iter()
        .map(|c| {
            let t = match c.values {
                Values::Text(_) => DataType::Utf8,
                Values::Number(_) => DataType::Float64,
            };
            Field::new(&c.name, t, true)
        })
        .collect();
    let arrays: Vec<ArrayRef> = cols
        .iter()
        .map(|c| -> ArrayRef {
            match &c.values {
                Values::Text(v) => Arc::new(StringArray::from(v.clone())),
                Values::Number(v) => Arc::new(Float64Array::from(v.clone())),
            }
        })
        .collect();
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
}

/// Writes the columns as Parquet (zstd).
pub fn write_parquet<W: std::io::Write + Send>(
    cols: &[Column],
    w: W,
) -> Result<(), parquet::errors::ParquetError> {
    let batch = to_batch(cols)?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
        .build();
    let mut writer = parquet::arrow::ArrowWriter::try_new(w, batch.schema(), Some(props))?;
    writer.write(&batch)?;
    writer.close()?;
    Ok(())
}
