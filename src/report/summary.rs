//! The summary table of a report: one row per trial, the same columns in `index.html`,
//! `summary.csv` and `summary.parquet` (for polars/pandas users).

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};

use super::TrialRecord;

/// A column's values, one per trial (`None`: not available for that trial).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Text.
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
    /// Values, one per trial.
    pub values: Values,
}

impl Column {
    fn in_group(mut self, group: &str) -> Column {
        self.group = group.into();
        self
    }

    fn decimals(mut self, d: usize) -> Column {
        self.decimals = Some(d);
        self
    }

    fn titled(mut self, t: &str) -> Column {
        self.title = t.into();
        self
    }
}

fn text(name: &str, heading: &str, v: Vec<Option<String>>) -> Column {
    Column {
        name: name.into(),
        heading: heading.into(),
        group: String::new(),
        decimals: None,
        title: String::new(),
        values: Values::Text(v),
    }
}

fn number(name: &str, heading: &str, v: Vec<Option<f64>>) -> Column {
    Column {
        name: name.into(),
        heading: heading.into(),
        group: String::new(),
        decimals: None,
        title: String::new(),
        values: Values::Number(v),
    }
}

/// The summary columns of `records`. Fitted parameters add three columns each (value and the
/// 95 % interval); the union over trials, in first-seen order.
pub fn columns(records: &[TrialRecord]) -> Vec<Column> {
    let md = |f: &dyn Fn(&TrialRecord) -> Option<f64>| records.iter().map(f).collect();
    let station = |st: &'static str, wk: bool| -> Vec<Option<f64>> {
        records
            .iter()
            .map(|r| {
                r.analysis.as_ref().and_then(|a| {
                    a.comfort
                        .iter()
                        .find(|c| c.station.as_deref() == Some(st))
                        .map(|c| if wk { c.a_wk } else { c.a_rms })
                })
            })
            .collect()
    };
    let resonance = |k: usize| -> Vec<Option<f64>> {
        records
            .iter()
            .map(|r| {
                r.analysis
                    .as_ref()
                    .and_then(|a| a.resonances_hz.get(k).copied())
            })
            .collect()
    };
    let mut cols = vec![
        text(
            "trial",
            "trial",
            records.iter().map(|r| Some(r.name.clone())).collect(),
        ),
        text(
            "status",
            "status",
            records
                .iter()
                .map(|r| Some(r.status().to_string()))
                .collect(),
        ),
        text(
            "craft",
            "craft",
            records
                .iter()
                .map(|r| r.metadata.as_ref().and_then(|m| m.craft.clone()))
                .collect(),
        ),
        text(
            "seal",
            "seal",
            records
                .iter()
                .map(|r| {
                    r.metadata.as_ref().and_then(|m| {
                        m.seal_type.map(|s| {
                            match s {
                                crate::trial::SealType::Bag => "bag",
                                crate::trial::SealType::Panel => "panel",
                            }
                            .to_string()
                        })
                    })
                })
                .collect(),
        ),
        number(
            "speed_kn",
            "speed [kn]",
            md(&|r| r.metadata.as_ref().and_then(|m| m.speed_kn)),
        )
        .in_group("condition")
        .decimals(0),
        number(
            "hs_m",
            "Hs [m]",
            md(&|r| r.metadata.as_ref().and_then(|m| m.hs_m)),
        )
        .in_group("condition")
        .decimals(2)
        .titled("significant wave height as the trial states it (an observer's estimate), not computed by cobble"),
        number(
            "p0_mmwc",
            "p0 [mmWc]",
            md(&|r| {
                r.metadata
                    .as_ref()
                    .and_then(|m| m.p0_pa)
                    .map(super::analysis::mmwc)
            }),
        )
        .in_group("condition")
        .decimals(0)
        .titled("mean cushion pressure as the trial states it"),
        number("duration_s", "duration [s]", md(&|r| r.duration_s))
            .in_group("condition")
            .decimals(0),
        number("acc_bow_rms_mps2", "bow", station("bow", false)),
        number("acc_cg_rms_mps2", "CG", station("cg", false)),
        number("acc_stern_rms_mps2", "stern", station("stern", false)),
        number("acc_bow_wk_mps2", "bow", station("bow", true)),
        number("acc_cg_wk_mps2", "CG", station("cg", true)),
        number("acc_stern_wk_mps2", "stern", station("stern", true)),
        number("f1_hz", "f1 [Hz]", resonance(0))
            .in_group("resonances")
            .decimals(2)
            .titled("heave/uniform-pressure resonance: peak of the in-phase fore/aft co-spectrum"),
        number("f2_hz", "f2 [Hz]", resonance(1))
            .in_group("resonances")
            .decimals(2)
            .titled("first acoustic resonance: peak of the antiphase fore/aft co-spectrum"),
        number(
            "fore_aft_phase_deg",
            "phase at f2 [°]",
            md(&|r| r.analysis.as_ref().and_then(|a| a.fore_aft_phase_deg)),
        )
        .in_group("resonances")
        .decimals(0)
        .titled("phase of S(p_aft, p_fwd) over ±0.25 Hz around f2"),
    ];
    for c in cols.iter_mut() {
        if c.name.starts_with("acc_") {
            let wk = c.name.contains("_wk_");
            c.group = if wk {
                "Wk-weighted rms [m/s²]".into()
            } else {
                "rms acceleration [m/s²]".into()
            };
            c.decimals = Some(2);
            c.title = if wk {
                "ISO 2631-1 Wk-weighted rms vertical acceleration".into()
            } else {
                "std of the vertical acceleration".into()
            };
        }
    }
    let mut params: Vec<String> = Vec::new();
    for r in records {
        for p in r.fit.iter().flat_map(|f| &f.parameters) {
            if !params.contains(&p.path) {
                params.push(p.path.clone());
            }
        }
    }
    for p in &params {
        let get = |k: usize| -> Vec<Option<f64>> {
            records
                .iter()
                .map(|r| {
                    r.fit
                        .as_ref()
                        .and_then(|f| f.parameters.iter().find(|e| &e.path == p))
                        .map(|e| [e.value, e.ci95.0, e.ci95.1][k])
                })
                .collect()
        };
        let short = p.rsplit('.').next().unwrap_or(p);
        cols.push(
            number(&format!("fit:{p}"), short, get(0))
                .in_group("fit: value, 95 % interval")
                .titled(&format!(
                    "{p}: fitted value; below it the 95 % interval relative to the value"
                )),
        );
        cols.push(number(&format!("fit:{p}:lo95"), "", get(1)));
        cols.push(number(&format!("fit:{p}:hi95"), "", get(2)));
    }
    cols.push(text(
        "error",
        "error",
        records.iter().map(|r| r.error.clone()).collect(),
    ));
    cols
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
