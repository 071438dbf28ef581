//! Streaming trial writers: CSV, Parquet and MCAP logs written block by block, so that a long
//! synthetic trial never has to be held in memory. Every sink writes to a temporary file beside
//! the target and renames it only in [`TrialSink::finish`]; a sink dropped unfinished leaves
//! nothing behind. The files read back through [`super::read_trial`] to the same trial.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};

use super::Format;
use crate::atomic::WriteError;
use crate::trial::{Metadata, PrefilterSpec};
use crate::units::Unit;

/// A channel of a log being written: its name, the unit its values are written in (samples
/// passed to the sink are SI), position and prefilter.
#[derive(Debug, Clone, PartialEq)]
pub struct SinkChannel {
    /// The channel's name.
    pub name: String,
    /// Unit of the written values.
    pub unit: Unit,
    /// Sensor position [m].
    pub x_m: Option<f64>,
    /// The channel's analog prefilter, when the log states one.
    pub prefilter: Option<PrefilterSpec>,
}

/// What a log says besides its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct LogHeader {
    /// Trial metadata.
    pub metadata: Metadata,
    /// Channels, in column order.
    pub channels: Vec<SinkChannel>,
    /// Sample rate [Hz].
    pub fs_hz: f64,
    /// Time of the first sample [s].
    pub t0_s: f64,
    /// Store Parquet sample columns as Float32: exact for values quantised to 24 bits or fewer
    /// in the log's unit (the synthetic A/D converter), half the size.
    pub float32: bool,
}

/// A log being written.
pub trait TrialSink {
    /// Appends the next samples of every channel (SI units, equal lengths).
    fn write_block(&mut self, columns: &[&[f64]]) -> Result<(), WriteError>;
    /// Completes the file and moves it into place.
    fn finish(self: Box<Self>) -> Result<(), WriteError>;
}

struct Target {
    path: PathBuf,
    tmp: crate::atomic::TempFile,
}

impl Target {
    fn new(path: &Path) -> Result<Target, WriteError> {
        Ok(Target {
            path: path.to_path_buf(),
            tmp: crate::atomic::temp_beside(path, ".tmp")?,
        })
    }

    fn err(&self, e: impl std::fmt::Display) -> WriteError {
        WriteError {
            path: self.path.clone(),
            detail: e.to_string(),
        }
    }

    fn persist(self) -> Result<(), WriteError> {
        self.tmp.persist(&self.path)
    }
}

/// Opens a sink for `path`, in the format its extension names.
pub fn create(path: &Path, header: &LogHeader) -> Result<Box<dyn TrialSink>, WriteError> {
    let format = Format::of(path).map_err(|e| WriteError {
        path: path.to_path_buf(),
        detail: e.to_string(),
    })?;
    Ok(match format {
        Format::Csv => Box::new(CsvSink::new(path, header)?),
        Format::Parquet => Box::new(ParquetSink::new(path, header)?),
        Format::Mcap => Box::new(McapSink::new(path, header)?),
        Format::Tdms | Format::Mdf4 => {
            return Err(WriteError {
                path: path.to_path_buf(),
                detail: "cobble reads TDMS and MDF4 but writes CSV, Parquet or MCAP logs; choose one of those extensions".into(),
            })
        }
    })
}

fn prefilter_text(p: &PrefilterSpec) -> String {
    format!("order={}, cutoff_hz={}", p.order, p.cutoff_hz)
}

struct CsvSink {
    target: Target,
    out: BufWriter<std::fs::File>,
    factors: Vec<f64>,
    fs: f64,
    t0: f64,
    n: usize,
    line: String,
}

impl CsvSink {
    fn new(path: &Path, h: &LogHeader) -> Result<CsvSink, WriteError> {
        let target = Target::new(path)?;
        let file = target.tmp.reopen().map_err(|e| target.err(e))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        let mut head = String::new();
        for (k, v) in super::meta::to_pairs(&h.metadata) {
            head.push_str(&format!("# {k}: {}\n", v.replace('\n', " ")));
        }
        let xs: Vec<String> = h
            .channels
            .iter()
            .filter_map(|c| c.x_m.map(|x| format!("{}={x}", c.name)))
            .collect();
        if !xs.is_empty() {
            head.push_str(&format!("# x_m: {}\n", xs.join(", ")));
        }
        for c in &h.channels {
            if let Some(p) = &c.prefilter {
                head.push_str(&format!("# {}.prefilter: {}\n", c.name, prefilter_text(p)));
            }
        }
        head.push_str("time_s");
        for c in &h.channels {
            head.push_str(&format!(",{} [{}]", c.name, c.unit.symbol()));
        }
        head.push('\n');
        out.write_all(head.as_bytes()).map_err(|e| target.err(e))?;
        Ok(CsvSink {
            factors: h.channels.iter().map(|c| c.unit.to_si_factor()).collect(),
            fs: h.fs_hz,
            t0: h.t0_s,
            n: 0,
            line: String::new(),
            out,
            target,
        })
    }
}

impl TrialSink for CsvSink {
    fn write_block(&mut self, columns: &[&[f64]]) -> Result<(), WriteError> {
        use std::fmt::Write as _;
        let len = columns.first().map_or(0, |c| c.len());
        for i in 0..len {
            self.line.clear();
            let _ = write!(self.line, "{:.6}", self.t0 + (self.n + i) as f64 / self.fs);
            for (c, f) in columns.iter().zip(&self.factors) {
                let _ = write!(self.line, ",{:e}", c[i] / f);
            }
            self.line.push('\n');
            self.out
                .write_all(self.line.as_bytes())
                .map_err(|e| self.target.err(e))?;
        }
        self.n += len;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), WriteError> {
        let me = *self;
        let target = me.target;
        me.out.into_inner().map_err(|e| target.err(e.error()))?;
        target.persist()
    }
}

struct ParquetSink {
    float32: bool,
    target: Target,
    writer: parquet::arrow::ArrowWriter<std::fs::File>,
    schema: Arc<Schema>,
    factors: Vec<f64>,
    fs: f64,
    t0: f64,
    n: usize,
}

impl ParquetSink {
    fn new(path: &Path, h: &LogHeader) -> Result<ParquetSink, WriteError> {
        use parquet::basic::{Compression, ZstdLevel};
        use parquet::file::metadata::KeyValue;
        let target = Target::new(path)?;
        let mut fields = vec![Field::new("time_s", DataType::Float64, false)];
        let sample_type = if h.float32 {
            DataType::Float32
        } else {
            DataType::Float64
        };
        for c in &h.channels {
            fields.push(Field::new(
                format!("{} [{}]", c.name, c.unit.symbol()),
                sample_type.clone(),
                false,
            ));
        }
        let schema = Arc::new(Schema::new(fields));
        let mut kv: Vec<KeyValue> = super::meta::to_pairs(&h.metadata)
            .into_iter()
            .map(|(k, v)| KeyValue::new(k, v))
            .collect();
        for c in &h.channels {
            if let Some(x) = c.x_m {
                kv.push(KeyValue::new(format!("{}.x_m", c.name), x.to_string()));
            }
            if let Some(p) = &c.prefilter {
                kv.push(KeyValue::new(
                    format!("{}.prefilter", c.name),
                    prefilter_text(p),
                ));
            }
        }
        let props = parquet::file::properties::WriterProperties::builder()
            .set_compression(Compression::ZSTD(
                ZstdLevel::try_new(9).map_err(|e| target.err(e))?,
            ))
            .set_key_value_metadata(Some(kv))
            // bounded row groups keep the writer's buffer independent of the duration
            .set_max_row_group_row_count(Some(1 << 18))
            .build();
        let file = target.tmp.reopen().map_err(|e| target.err(e))?;
        let writer = parquet::arrow::ArrowWriter::try_new(file, schema.clone(), Some(props))
            .map_err(|e| target.err(e))?;
        Ok(ParquetSink {
            float32: h.float32,
            factors: h.channels.iter().map(|c| c.unit.to_si_factor()).collect(),
            fs: h.fs_hz,
            t0: h.t0_s,
            n: 0,
            writer,
            schema,
            target,
        })
    }
}

impl TrialSink for ParquetSink {
    fn write_block(&mut self, columns: &[&[f64]]) -> Result<(), WriteError> {
        let len = columns.first().map_or(0, |c| c.len());
        let (n, fs, t0) = (self.n, self.fs, self.t0);
        let mut arrays: Vec<ArrayRef> = vec![Arc::new(Float64Array::from_iter_values(
            (0..len).map(|i| t0 + (n + i) as f64 / fs),
        ))];
        for (c, f) in columns.iter().zip(&self.factors) {
            if self.float32 {
                arrays.push(Arc::new(arrow_array::Float32Array::from_iter_values(
                    c.iter().map(|v| (v / f) as f32),
                )));
            } else {
                arrays.push(Arc::new(Float64Array::from_iter_values(
                    c.iter().map(|v| v / f),
                )));
            }
        }
        let batch =
            RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| self.target.err(e))?;
        self.writer.write(&batch).map_err(|e| self.target.err(e))?;
        self.n += len;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), WriteError> {
        let me = *self;
        let target = me.target;
        me.writer.close().map_err(|e| target.err(e))?;
        target.persist()
    }
}

struct McapSink {
    target: Target,
    writer: mcap::Writer<BufWriter<std::fs::File>>,
    channel_id: u16,
    names: Vec<String>,
    factors: Vec<f64>,
    fs: f64,
    t0: f64,
    n: usize,
    buf: String,
}

impl McapSink {
    fn new(path: &Path, h: &LogHeader) -> Result<McapSink, WriteError> {
        let target = Target::new(path)?;
        let file = target.tmp.reopen().map_err(|e| target.err(e))?;
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .library(concat!("cobble ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|e| target.err(e))?;
        let props: serde_json::Map<String, serde_json::Value> = std::iter::once("t")
            .chain(h.channels.iter().map(|c| c.name.as_str()))
            .map(|k| (k.to_string(), serde_json::json!({"type": "number"})))
            .collect();
        let schema = serde_json::json!({"type": "object", "properties": props}).to_string();
        let sid = w
            .add_schema("cobble.TrialSamples", "jsonschema", schema.as_bytes())
            .map_err(|e| target.err(e))?;
        let cid = w
            .add_channel(sid, "/trial/samples", "json", &BTreeMap::new())
            .map_err(|e| target.err(e))?;
        let meta: BTreeMap<String, String> =
            super::meta::to_pairs(&h.metadata).into_iter().collect();
        w.write_metadata(&mcap::records::Metadata {
            name: "trial".into(),
            metadata: meta,
        })
        .map_err(|e| target.err(e))?;
        let mut ch = BTreeMap::new();
        for c in &h.channels {
            ch.insert(format!("{}.unit", c.name), c.unit.symbol().to_string());
            if let Some(x) = c.x_m {
                ch.insert(format!("{}.x_m", c.name), x.to_string());
            }
            if let Some(p) = &c.prefilter {
                ch.insert(format!("{}.prefilter", c.name), prefilter_text(p));
            }
        }
        w.write_metadata(&mcap::records::Metadata {
            name: "channels".into(),
            metadata: ch,
        })
        .map_err(|e| target.err(e))?;
        Ok(McapSink {
            names: h.channels.iter().map(|c| c.name.clone()).collect(),
            factors: h.channels.iter().map(|c| c.unit.to_si_factor()).collect(),
            fs: h.fs_hz,
            t0: h.t0_s,
            n: 0,
            buf: String::new(),
            channel_id: cid,
            writer: w,
            target,
        })
    }
}

impl TrialSink for McapSink {
    fn write_block(&mut self, columns: &[&[f64]]) -> Result<(), WriteError> {
        use std::fmt::Write as _;
        let len = columns.first().map_or(0, |c| c.len());
        for i in 0..len {
            let t = self.t0 + (self.n + i) as f64 / self.fs;
            self.buf.clear();
            let _ = write!(self.buf, "{{\"t\":{t}");
            for ((c, f), name) in columns.iter().zip(&self.factors).zip(&self.names) {
                let _ = write!(self.buf, ",\"{name}\":{:e}", c[i] / f);
            }
            self.buf.push('}');
            let ns = (t.max(0.0) * 1e9).round() as u64;
            self.writer
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: self.channel_id,
                        sequence: (self.n + i) as u32,
                        log_time: ns,
                        publish_time: ns,
                    },
                    self.buf.as_bytes(),
                )
                .map_err(|e| self.target.err(e))?;
        }
        self.n += len;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), WriteError> {
        let mut me = *self;
        me.writer.finish().map_err(|e| me.target.err(e))?;
        drop(me.writer);
        me.target.persist()
    }
}
