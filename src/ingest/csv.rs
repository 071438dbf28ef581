//! Delimited-text logs.
//!
//! A header row names the columns (`time_s`, `p_aft [mmWc]`, …); the delimiter is `,`, `;` or
//! tab, whichever the header uses most. Lines starting with `#` are comments anywhere in the
//! file; `# key: value` comments are metadata (see [`super::meta`]). Blank lines are skipped.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use super::error::{IngestError, Location};
use super::stream::{BlockSource, RawBlock, RawHead, BLOCK_ROWS};
use super::table::{bad_name, is_time_name, parse_unit, split_header, time_factor, RowLocations};
use super::timestamp::Stamp;

/// The first line that is neither blank nor a `#` comment (the header), however many comment
/// lines come first; `None` for a file of comments only.
fn first_content_line(path: &Path) -> Result<Option<String>, IngestError> {
    use std::io::BufRead;
    let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let mut r = BufReader::new(file);
    let mut line = Vec::new();
    loop {
        line.clear();
        let n = r
            .read_until(b'\n', &mut line)
            .map_err(|e| IngestError::io(path, e))?;
        if n == 0 {
            return Ok(None);
        }
        let text = String::from_utf8_lossy(&line);
        let t = text.trim();
        if !t.is_empty() && !t.starts_with('#') {
            return Ok(Some(t.to_string()));
        }
    }
}

/// The cells of the first data row after the header (comments and blank lines skipped), read
/// by a reader of its own so that the block reader is not moved; `None` when there is none or
/// it cannot be read (the block reader then says why).
fn first_data_row(path: &Path, delimiter: u8) -> Result<Option<Vec<String>>, IngestError> {
    let file = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .from_reader(BufReader::with_capacity(1 << 16, file));
    let mut record = csv::ByteRecord::new();
    let mut header_seen = false;
    while let Ok(true) = reader.read_byte_record(&mut record) {
        let first = record.get(0).unwrap_or(b"");
        if first.starts_with(b"#") || (record.len() == 1 && first.is_empty()) {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        return Ok(Some(
            record
                .iter()
                .map(|c| String::from_utf8_lossy(c).into_owned())
                .collect(),
        ));
    }
    Ok(None)
}

/// Picks the delimiter from the first non-comment line of `head`.
fn sniff_delimiter(head: &str) -> u8 {
    let line = head
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    let count = |c: char| line.matches(c).count();
    [(b',', count(',')), (b';', count(';')), (b'\t', count('\t'))]
        .into_iter()
        .max_by_key(|&(_, n)| n)
        .map_or(b',', |(d, _)| d)
}

/// Parses a metadata comment `# key: value` (also `# key = value`).
fn metadata_comment(text: &str) -> Option<(String, String)> {
    let body = text.trim_start().strip_prefix('#')?.trim();
    let (k, v) = body.split_once(':').or_else(|| body.split_once('='))?;
    let k = k.trim();
    (!k.is_empty() && !k.contains(' ')).then(|| (k.to_string(), v.trim().to_string()))
}

/// A CSV log being read block by block (after its header).
pub struct CsvBlocks {
    path: std::path::PathBuf,
    reader: csv::Reader<BufReader<File>>,
    record: csv::ByteRecord,
    delimiter: char,
    fields: Vec<Field>,
    names: Vec<String>,
    time_scale: f64,
    has_time: bool,
    /// The time column holds dates and times (ISO 8601), not numbers: its first row's, once
    /// read (`Some(None)` before).
    stamps: Option<Option<Stamp>>,
    /// The time column's name, for messages.
    time_name: String,
    /// Whether the first row's date and time becomes the metadata `start_time` (not when the
    /// header's metadata gives one).
    emit_start: bool,
    late: Vec<(String, String)>,
    rows_read: usize,
    /// The lines of the rows of the block being read.
    last_lines: Vec<u64>,
}

fn csv_error(path: &Path, e: csv::Error) -> IngestError {
    match e.kind() {
        csv::ErrorKind::Io(_) => match e.into_kind() {
            csv::ErrorKind::Io(ioe) => IngestError::io(path, ioe),
            _ => unreachable!("kind checked above"),
        },
        _ => IngestError::BadHeader {
            path: path.to_path_buf(),
            location: Location::Line(e.position().map_or(0, |p| p.line())),
            detail: e.to_string(),
        },
    }
}

/// Opens a CSV log: reads its metadata comments and header row.
pub fn open(path: &Path) -> Result<(RawHead, CsvBlocks), IngestError> {
    let io = |e| IngestError::io(path, e);
    let delimiter = sniff_delimiter(&first_content_line(path)?.unwrap_or_default());
    let file = File::open(path).map_err(io)?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .from_reader(BufReader::with_capacity(1 << 20, file));
    let mut pairs = Vec::new();
    let mut notes = Vec::new();
    let mut record = csv::ByteRecord::new();
    let d = delimiter as char;
    loop {
        let more = reader
            .read_byte_record(&mut record)
            .map_err(|e| csv_error(path, e))?;
        if !more {
            return Err(IngestError::Empty {
                path: path.to_path_buf(),
                what: "no header row".into(),
            });
        }
        let line = record.position().map_or(0, |p| p.line());
        if let Some(byte) = non_utf8(&record) {
            return Err(IngestError::NotUtf8 {
                path: path.to_path_buf(),
                location: Location::Line(line),
                byte,
            });
        }
        let first = record.get(0).unwrap_or(b"");
        if first.starts_with(b"#") {
            if let Some(kv) = metadata_comment(&comment_text(&record, d)) {
                pairs.push(kv);
            }
            continue;
        }
        if record.len() == 1 && first.is_empty() {
            continue;
        }
        let cells: Vec<String> = record
            .iter()
            .map(|c| String::from_utf8_lossy(c).into_owned())
            .collect();
        let mut time_idx: Option<usize> = None;
        let mut time_scale = 1.0;
        let mut fields = Vec::new();
        let mut heads = Vec::new();
        for (i, cell) in cells.iter().enumerate() {
            let (name, unit) = split_header(cell);
            if name.is_empty() && i == 0 && cells.len() > 1 {
                // pandas' to_csv writes its index as an unnamed first column
                notes.push("the unnamed first column (a table index) was ignored".to_string());
                fields.push(Field::Skip);
                continue;
            }
            if let Some(why) = bad_name(&name) {
                return Err(IngestError::BadHeader {
                    path: path.to_path_buf(),
                    location: Location::Line(line),
                    detail: format!("column {} {why}", i + 1),
                });
            }
            if unit.as_deref().is_some_and(str::is_empty) {
                return Err(IngestError::BadHeader {
                    path: path.to_path_buf(),
                    location: Location::Line(line),
                    detail: format!(
                        "column '{name}' has empty unit brackets; write the unit, or no brackets for the default"
                    ),
                });
            }
            if is_time_name(&name) {
                if let Some(t) = time_idx {
                    return Err(IngestError::AmbiguousTime {
                        path: path.to_path_buf(),
                        first: split_header(cells[t].as_str()).0,
                        second: name,
                    });
                }
                time_scale = time_factor(&name, unit.as_deref()).map_err(|detail| {
                    IngestError::BadHeader {
                        path: path.to_path_buf(),
                        location: Location::Line(line),
                        detail,
                    }
                })?;
                time_idx = Some(i);
                fields.push(Field::Time);
                continue;
            }
            let unit = unit.map(|u| parse_unit(path, &name, &u)).transpose()?;
            fields.push(Field::Channel(heads.len()));
            heads.push((name, unit));
        }
        // a time column of dates and times, or pandas' unnamed DatetimeIndex: seconds after
        // the first row, whose time is kept as `start_time`
        let mut stamps = None;
        let index_first = matches!(fields.first(), Some(Field::Skip));
        if time_idx.is_some() || index_first {
            let row = first_data_row(path, delimiter)?.unwrap_or_default();
            let cell = |i: usize| row.get(i).map(String::as_str).unwrap_or("");
            match time_idx {
                Some(t) if cell(t).parse::<f64>().is_err() && Stamp::parse(cell(t)).is_some() => {
                    if split_header(&cells[t]).1.is_some() {
                        return Err(IngestError::BadHeader {
                            path: path.to_path_buf(),
                            location: Location::Line(line),
                            detail: format!(
                                "time column '{}' holds dates and times but its header gives a unit; leave the brackets out",
                                split_header(&cells[t]).0
                            ),
                        });
                    }
                    time_scale = 1.0;
                    stamps = Some(None);
                }
                None if Stamp::parse(cell(0)).is_some() => {
                    fields[0] = Field::Time;
                    time_idx = Some(0);
                    time_scale = 1.0;
                    stamps = Some(None);
                    notes.retain(|n| !n.starts_with("the unnamed first column"));
                    notes.push(
                        "the unnamed first column (a table's date-and-time index) is the time"
                            .to_string(),
                    );
                }
                _ => {}
            }
        }
        let time_name = match time_idx {
            Some(0) if cells[0].trim().is_empty() => "index".to_string(),
            Some(t) => split_header(&cells[t]).0,
            None => String::new(),
        };
        let emit_start = !pairs.iter().any(|(k, _)| k == "start_time");
        let head = RawHead {
            path: path.to_path_buf(),
            heads: heads.clone(),
            has_time: time_idx.is_some(),
            time_base: None,
            pairs,
            notes,
        };
        let blocks = CsvBlocks {
            path: path.to_path_buf(),
            reader,
            record,
            delimiter: d,
            fields,
            names: heads.into_iter().map(|h| h.0).collect(),
            time_scale,
            has_time: time_idx.is_some(),
            stamps,
            time_name,
            emit_start,
            late: Vec::new(),
            rows_read: 0,
            last_lines: Vec::new(),
        };
        return Ok((head, blocks));
    }
}

fn comment_text(record: &csv::ByteRecord, d: char) -> String {
    record
        .iter()
        .map(String::from_utf8_lossy)
        .collect::<Vec<_>>()
        .join(&d.to_string())
}

impl BlockSource for CsvBlocks {
    fn leave_out(&mut self, columns: &[usize]) {
        for f in &mut self.fields {
            if matches!(f, Field::Channel(c) if columns.contains(c)) {
                *f = Field::Skip;
            }
        }
    }

    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let path = self.path.clone();
        let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(BLOCK_ROWS); self.names.len()];
        let mut time = Vec::with_capacity(if self.has_time { BLOCK_ROWS } else { 0 });
        self.last_lines.clear();
        while self.last_lines.len() < BLOCK_ROWS {
            let more = self
                .reader
                .read_byte_record(&mut self.record)
                .map_err(|e| csv_error(&path, e))?;
            if !more {
                break;
            }
            let record = &self.record;
            let line = record.position().map_or(0, |p| p.line());
            if let Some(byte) = non_utf8(record) {
                return Err(IngestError::NotUtf8 {
                    path,
                    location: Location::Line(line),
                    byte,
                });
            }
            let first = record.get(0).unwrap_or(b"");
            if first.starts_with(b"#") {
                if let Some(kv) = metadata_comment(&comment_text(record, self.delimiter)) {
                    self.late.push(kv);
                }
                continue;
            }
            if record.len() == 1 && first.is_empty() {
                continue;
            }
            if record.len() != self.fields.len() {
                return Err(IngestError::RaggedRow {
                    path,
                    location: Location::Line(line),
                    expected: self.fields.len(),
                    found: record.len(),
                });
            }
            self.last_lines.push(line);
            for (i, cell) in record.iter().enumerate() {
                let field = self.fields[i];
                if field == Field::Skip {
                    continue;
                }
                let name = || match field {
                    Field::Channel(c) => self.names[c].clone(),
                    _ => "time".to_string(),
                };
                if field == Field::Time {
                    if let Some(first) = &mut self.stamps {
                        let text = std::str::from_utf8(cell).unwrap_or("");
                        let Some(stamp) = Stamp::parse(text) else {
                            return Err(IngestError::BadTimestamp {
                                path,
                                location: Location::Line(line),
                                column: self.time_name.clone(),
                                found: crate::text::quote_input(text),
                            });
                        };
                        let t0 = *first.get_or_insert_with(|| {
                            if self.emit_start {
                                self.late.push(("start_time".into(), stamp.iso()));
                            }
                            stamp
                        });
                        time.push(stamp.seconds_after(t0));
                        continue;
                    }
                }
                let v = std::str::from_utf8(cell)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .ok_or_else(|| IngestError::BadNumber {
                        path: path.clone(),
                        location: Location::Line(line),
                        channel: name(),
                        found: crate::text::quote_input(&String::from_utf8_lossy(cell)),
                    })?;
                if !v.is_finite() {
                    return Err(IngestError::NonFinite {
                        path,
                        location: Location::Line(line),
                        channel: name(),
                        value: v,
                    });
                }
                match field {
                    Field::Channel(c) => columns[c].push(v),
                    Field::Time => time.push(v * self.time_scale),
                    Field::Skip => {}
                }
            }
        }
        if self.last_lines.is_empty() {
            if self.rows_read == 0 {
                return Err(IngestError::Empty {
                    path,
                    what: "a header but no data rows".into(),
                });
            }
            return Ok(None);
        }
        self.rows_read += self.last_lines.len();
        let contiguous = self.last_lines.windows(2).all(|w| w[1] == w[0] + 1);
        let rows = if contiguous {
            RowLocations::Contiguous {
                first: self.last_lines[0],
            }
        } else {
            RowLocations::Lines(self.last_lines.clone())
        };
        Ok(Some(RawBlock {
            time: self.has_time.then_some(time),
            columns,
            rows,
        }))
    }

    fn late_pairs(&mut self) -> Vec<(String, String)> {
        std::mem::take(&mut self.late)
    }
}

/// What a CSV field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Field {
    /// The time column.
    Time,
    /// The channel column with this index.
    Channel(usize),
    /// An ignored column (an unnamed index).
    Skip,
}

/// The first byte of `record` that is not part of valid UTF-8, if any.
fn non_utf8(record: &csv::ByteRecord) -> Option<u8> {
    record
        .iter()
        .find_map(|cell| match std::str::from_utf8(cell) {
            Ok(_) => None,
            Err(e) => Some(cell[e.valid_up_to()]),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delimiters_are_sniffed() {
        assert_eq!(sniff_delimiter("# a: b\ntime_s;p_aft;p_fwd\n"), b';');
        assert_eq!(sniff_delimiter("time_s\tp_aft\n"), b'\t');
        assert_eq!(sniff_delimiter("time_s,p_aft\n"), b',');
    }

    #[test]
    fn comments_carry_metadata() {
        assert_eq!(
            metadata_comment("# speed_kn: 45"),
            Some(("speed_kn".into(), "45".into()))
        );
        assert_eq!(
            metadata_comment("#notes: a: b"),
            Some(("notes".into(), "a: b".into()))
        );
        assert_eq!(metadata_comment("# just a remark"), None);
    }
}
