//! Delimited-text logs.
//!
//! A header row names the columns (`time_s`, `p_aft [mmWc]`, …); the delimiter is `,`, `;` or
//! tab, whichever the header uses most. Lines starting with `#` are comments anywhere in the
//! file; `# key: value` comments are metadata (see [`super::meta`]). Blank lines are skipped.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use super::error::{IngestError, Location};
use super::table::{
    bad_name, is_time_name, parse_unit, split_header, time_factor, RawColumn, RawTable,
    RowLocations,
};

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

/// Reads a CSV log into a [`RawTable`].
pub fn read(path: &Path) -> Result<RawTable, IngestError> {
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
    let mut header: Option<Vec<String>> = None;
    let mut time_idx: Option<usize> = None;
    let mut columns: Vec<RawColumn> = Vec::new();
    let mut col_of_field: Vec<Field> = Vec::new();
    let mut notes = Vec::new();
    let mut time_scale = 1.0;
    let mut time = Vec::new();
    let mut lines: Vec<u64> = Vec::new();
    let mut contiguous = true;
    let mut record = csv::ByteRecord::new();
    let d = delimiter as char;
    loop {
        let more = reader
            .read_byte_record(&mut record)
            .map_err(|e| match e.kind() {
                csv::ErrorKind::Io(_) => match e.into_kind() {
                    csv::ErrorKind::Io(ioe) => IngestError::io(path, ioe),
                    _ => unreachable!("kind checked above"),
                },
                _ => IngestError::BadHeader {
                    path: path.to_path_buf(),
                    location: Location::Line(e.position().map_or(0, |p| p.line())),
                    detail: e.to_string(),
                },
            })?;
        if !more {
            break;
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
            let text = record
                .iter()
                .map(String::from_utf8_lossy)
                .collect::<Vec<_>>()
                .join(&d.to_string());
            if let Some(kv) = metadata_comment(&text) {
                pairs.push(kv);
            }
            if header.is_some() {
                contiguous = false;
            }
            continue;
        }
        if record.len() == 1 && first.is_empty() {
            continue;
        }
        let Some(h) = &header else {
            let cells: Vec<String> = record
                .iter()
                .map(|c| String::from_utf8_lossy(c).into_owned())
                .collect();
            for (i, cell) in cells.iter().enumerate() {
                let (name, unit) = split_header(cell);
                if name.is_empty() && i == 0 && cells.len() > 1 {
                    // pandas' to_csv writes its index as an unnamed first column
                    notes.push("the unnamed first column (a table index) was ignored".to_string());
                    col_of_field.push(Field::Skip);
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
                }
                if time_idx.is_none() && is_time_name(&name) {
                    time_scale = time_factor(&name, unit.as_deref()).map_err(|detail| {
                        IngestError::BadHeader {
                            path: path.to_path_buf(),
                            location: Location::Line(line),
                            detail,
                        }
                    })?;
                    time_idx = Some(i);
                    col_of_field.push(Field::Time);
                    continue;
                }
                let unit = unit.map(|u| parse_unit(path, &name, &u)).transpose()?;
                col_of_field.push(Field::Channel(columns.len()));
                columns.push(RawColumn {
                    name,
                    unit,
                    values: Vec::new(),
                });
            }
            header = Some(cells);
            continue;
        };
        if record.len() != h.len() {
            return Err(IngestError::RaggedRow {
                path: path.to_path_buf(),
                location: Location::Line(line),
                expected: h.len(),
                found: record.len(),
            });
        }
        if let Some(&last) = lines.last() {
            if line != last + 1 {
                contiguous = false;
            }
        }
        lines.push(line);
        for (i, cell) in record.iter().enumerate() {
            let name = || match col_of_field[i] {
                Field::Channel(c) => columns[c].name.clone(),
                _ => "time".to_string(),
            };
            if col_of_field[i] == Field::Skip {
                continue;
            }
            let v = std::str::from_utf8(cell)
                .ok()
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| IngestError::BadNumber {
                    path: path.to_path_buf(),
                    location: Location::Line(line),
                    channel: name(),
                    found: crate::text::quote_input(&String::from_utf8_lossy(cell)),
                })?;
            if !v.is_finite() {
                return Err(IngestError::NonFinite {
                    path: path.to_path_buf(),
                    location: Location::Line(line),
                    channel: name(),
                    value: v,
                });
            }
            match col_of_field[i] {
                Field::Channel(c) => columns[c].values.push(v),
                Field::Time => time.push(v * time_scale),
                Field::Skip => {}
            }
        }
    }
    if header.is_none() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: "no header row".into(),
        });
    }
    if lines.is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: "a header but no data rows".into(),
        });
    }
    let rows = if contiguous {
        RowLocations::Contiguous { first: lines[0] }
    } else {
        RowLocations::Lines(lines)
    };
    Ok(RawTable {
        path: path.to_path_buf(),
        time_base: None,
        time: time_idx.map(|_| time),
        rows,
        columns,
        pairs,
        notes,
    })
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
