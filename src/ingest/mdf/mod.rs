//! ASAM MDF 4 logs (`.mf4`: MDF 4.0–4.2 from Vector, HBM, Dewesoft, IPEmotion, asammdf),
//! read without a third-party MDF crate.
//!
//! An MDF4 file is a graph of blocks (`##HD` header, `##DG` data groups, `##CG` channel groups,
//! `##CN` channels, `##CC` conversions, `##TX`/`##MD` text and XML, `##DT`/`##DL`/`##DZ`/`##HL`
//! data). Every block starts with a 24-byte header (id, length, link count) and its links. A
//! data group's records are stored in one data block or a list of them, plain or deflated
//! (optionally transposed). A *sorted* data group holds one channel group; an *unsorted* one holds
//! several, each record preceded by its group's record id.
//!
//! What cobble takes from the file:
//! - **channels**: the fixed-length numeric channels (integers of any bit count, IEEE floats)
//!   of one channel group (`--group NAME`, NAME being the group's acquisition name, or
//!   `group N` for a nameless group in file order; by default the only group, or the first with a
//!   channel cobble knows by name). Byte-array, string and variable-length channels are left out
//!   with a note;
//! - **time**: the group's master channel of sync type time (a virtual master from the record
//!   index through its conversion). A master of angle or distance is refused;
//! - **conversions**: identity, linear and rational; anything else (tables, formulas, text) is an
//!   error naming the channel;
//! - **units**: the channel's unit block, else its conversion's (text, or the `TX` of XML);
//! - **invalidation bits**: a sample marked invalid is an error naming the sample and channel;
//! - **metadata**: the `<e name="…">` properties of the header comment's `common_properties` as the
//!   key-value metadata of every format, the header's start time as `start_time`, and a channel
//!   comment's `x_m` and `prefilter` properties.
//!
//! A file the logger did not finalise (`UnFinMF`) is refused: its cycle counts and data lengths
//! cannot be trusted.
//!
//! The reader is in five parts: [`block`] (block headers, links and fields through the checked
//! cursor, chains), [`xml`] (comments), [`conversion`], [`records`] (a value out of a record)
//! and [`data`] (data blocks and lists, inflation, the records). Memory is bounded by a data
//! block piece and a block of rows, whatever the file claims, and the work is linear in the
//! blocks it has.

mod block;
mod conversion;
mod data;
mod records;
mod xml;

use std::collections::HashMap;
use std::path::Path;

use super::error::{IngestError, Location};
use super::stream::RawHead;
use super::table::{bad_name, choose_group, parse_unit, RawColumn};
use block::{Block, Mdf};
use conversion::{conversion, Conversion};
pub use data::MdfBlocks;
use data::{fragments, Pick};
use records::{Layout, ValueKind};
use xml::xml_properties;

/// One channel group of the file: where its records are and what they hold.
struct Group {
    name: String,
    dg: usize,
    cg: Block,
    channels: Vec<Block>,
}

/// Reads an MDF4 log into a [`RawTable`]: the channels of channel group `group` (its acquisition
/// name, or `group N`), or of the only group, or of the first with a channel cobble knows by
/// name.
pub fn open(path: &Path, group: Option<&str>) -> Result<(RawHead, MdfBlocks), IngestError> {
    let mut m = Mdf::open(path)?;
    let mut id = [0u8; 64];
    m.read_at(0, &mut id, "the identification block")?;
    if &id[0..8] == b"UnFinMF " {
        return Err(m.err(
            0,
            "an unfinalised MDF file (the logger did not close it); finalise it with the logger's tool or asammdf first",
        ));
    }
    if &id[0..8] != b"MDF     " {
        return Err(m.err(
            0,
            format!(
                "file id {}; expected 'MDF     ' (not an MDF file)",
                crate::text::quote_input(&String::from_utf8_lossy(&id[0..8]))
            ),
        ));
    }
    let version = u16::from_le_bytes([id[28], id[29]]);
    if !(400..500).contains(&version) {
        return Err(m.err(
            0,
            format!("MDF version {version}; expected 4.00 to 4.2x (MDF 3 is not read)"),
        ));
    }
    let hd = m.block(64, &[b"HD"])?;
    let mut pairs: Vec<(String, String)> = Vec::new();
    let mut notes = Vec::new();
    let (description, props) = xml_properties(&m.xml(hd.link(5))?);
    pairs.extend(props);
    if !description.is_empty() && !pairs.iter().any(|(k, _)| k == "notes") {
        pairs.push(("notes".into(), description));
    }
    let start_ns = hd.u64(0, "the start time")?;
    if start_ns != 0 {
        let t = chrono::DateTime::from_timestamp(
            (start_ns / 1_000_000_000) as i64,
            (start_ns % 1_000_000_000) as u32,
        );
        if let Some(t) = t {
            pairs.push((
                "start_time".into(),
                t.to_rfc3339_opts(chrono::SecondsFormat::Micros, true),
            ));
        }
    }

    // every channel group
    let mut groups: Vec<Group> = Vec::new();
    let dgs = m.chain(hd.link(0), b"DG", 0)?;
    for (d, dg) in dgs.iter().enumerate() {
        for cg in m.chain(dg.link(1), b"CG", 0)? {
            let name = m.text(cg.link(2))?;
            let channels = m.chain(cg.link(1), b"CN", 0)?;
            let name = if name.trim().is_empty() {
                format!("group {}", groups.len())
            } else {
                name
            };
            groups.push(Group {
                name,
                dg: d,
                cg,
                channels,
            });
        }
    }
    let mut names = Vec::with_capacity(groups.len());
    let mut channel_names: Vec<Vec<String>> = Vec::with_capacity(groups.len());
    for g in &groups {
        names.push(g.name.clone());
        let mut ch = Vec::new();
        for c in &g.channels {
            ch.push(m.text(c.link(2))?);
        }
        channel_names.push(ch);
    }
    let named: Vec<(String, Vec<String>)> = names.into_iter().zip(channel_names).collect();
    let chosen = choose_group(path, &named, group, "MDF channel group", &mut notes)?;
    let g = &groups[chosen];
    let dg = &dgs[g.dg];
    let cg_flags = g.cg.u16(16, "the channel group flags")?;
    if cg_flags & 1 != 0 {
        return Err(m.err(
            g.cg.offset,
            format!(
                "channel group '{}' holds variable-length signal data; expected fixed-length records",
                crate::text::quote_input(&g.name)
            ),
        ));
    }
    let record_id = g.cg.u64(0, "the record id")?;
    let cycles = g.cg.u64(8, "the cycle count")?;
    let data_bytes = g.cg.u32(24, "the data bytes")? as usize;
    let inval_bytes = g.cg.u32(28, "the invalidation bytes")? as usize;
    let record_len = data_bytes + inval_bytes;
    if record_len == 0 {
        return Err(m.err(
            g.cg.offset,
            format!(
                "channel group '{}' has records of 0 bytes; corrupt channel group",
                crate::text::quote_input(&g.name)
            ),
        ));
    }
    // the record count is a claim of the file: no more than its bytes could hold
    let rows_hint = cycles.min(m.len / record_len as u64) as usize;
    let id_size = dg.u8(0, "the record id size")? as usize;
    if ![0, 1, 2, 4, 8].contains(&id_size) {
        return Err(m.err(
            dg.offset,
            format!("record id size {id_size}; expected 0, 1, 2, 4 or 8"),
        ));
    }

    // the channels to read
    let mut picks: Vec<Pick> = Vec::new();
    let mut columns: Vec<RawColumn> = Vec::new();
    let mut time_pick: Option<usize> = None;
    let mut virtual_time: Option<Conversion> = None;
    for (c, name) in g.channels.iter().zip(&named[chosen].1) {
        let cn_type = c.u8(0, "the channel type")?;
        let sync = c.u8(1, "the sync type")?;
        let dtype = c.u8(2, "the data type")?;
        let bit_offset = c.u8(3, "the bit offset")? as u32;
        let byte_offset = c.u32(4, "the byte offset")? as usize;
        let bits = c.u32(8, "the bit count")?;
        let flags = c.u32(12, "the channel flags")?;
        let inval_pos = c.u32(16, "the invalidation bit")?;
        if let Some(why) = bad_name(name) {
            return Err(IngestError::BadHeader {
                path: path.to_path_buf(),
                location: Location::Sample(0),
                detail: format!("an MDF channel {why}"),
            });
        }
        let (conv, cc_unit) = conversion(&mut m, c.link(4), name)?;
        let is_master = cn_type == 2 || cn_type == 3;
        if is_master {
            if sync != 1 {
                let what = match sync {
                    2 => "angle",
                    3 => "distance",
                    4 => "index",
                    _ => "none",
                };
                return Err(m.err(
                    c.offset,
                    format!(
                        "the master channel '{}' of group '{}' is of sync type {what}; expected time",
                        crate::text::quote_input(name),
                        crate::text::quote_input(&g.name)
                    ),
                ));
            }
            if let Some(t) = time_pick {
                return Err(IngestError::AmbiguousTime {
                    path: path.to_path_buf(),
                    first: picks[t].name.clone(),
                    second: name.clone(),
                });
            }
        }
        if cn_type == 3 {
            virtual_time = Some(conv);
            continue;
        }
        if cn_type != 0 && cn_type != 2 {
            notes.push(format!(
                "MDF channel '{name}' of type {cn_type} (not fixed-length data) left out"
            ));
            continue;
        }
        let kind = match dtype {
            0 | 1 => ValueKind::Unsigned,
            2 | 3 => ValueKind::Signed,
            4 | 5 => ValueKind::Float,
            _ => {
                notes.push(format!(
                    "MDF channel '{name}' of data type {dtype} (not a number) left out"
                ));
                continue;
            }
        };
        let big_endian = matches!(dtype, 1 | 3 | 5);
        let shape_ok = match kind {
            ValueKind::Float => bit_offset == 0 && (bits == 32 || bits == 64),
            _ => (1..=64).contains(&bits) && (!big_endian || (bit_offset == 0 && bits % 8 == 0)),
        };
        if !shape_ok {
            return Err(m.err(
                c.offset,
                format!(
                    "channel '{}': {bits} bits at bit {bit_offset} of data type {dtype}; expected 32- or 64-bit floats or integers of 1 to 64 bits",
                    crate::text::quote_input(name)
                ),
            ));
        }
        let layout = Layout {
            kind,
            byte_offset,
            bit_offset,
            bits,
            big_endian,
            inval_bit: (flags & 0b10 != 0).then_some(inval_pos),
        };
        if layout.span() > data_bytes {
            return Err(m.err(
                c.offset,
                format!(
                    "channel '{}' reaches byte {} of {data_bytes}-byte records; corrupt channel",
                    crate::text::quote_input(name),
                    layout.span()
                ),
            ));
        }
        if let Some(bit) = layout.inval_bit {
            if bit as usize / 8 >= inval_bytes {
                return Err(m.err(
                    c.offset,
                    format!(
                        "channel '{}' has invalidation bit {bit} but the records have {inval_bytes} invalidation bytes",
                        crate::text::quote_input(name)
                    ),
                ));
            }
        }
        if flags & 1 != 0 {
            return Err(IngestError::MissingValue {
                path: path.to_path_buf(),
                location: Location::Sample(0),
                channel: format!("{name} (every value marked invalid)"),
            });
        }
        if is_master {
            time_pick = Some(picks.len());
            picks.push(Pick {
                name: name.clone(),
                column: None,
                skip: false,
                layout,
                conversion: conv,
                values: Vec::new(),
            });
            continue;
        }
        let unit_text = match m.text(c.link(6))? {
            u if !u.trim().is_empty() => u,
            _ => cc_unit,
        };
        let unit = Some(unit_text)
            .filter(|u| !u.trim().is_empty())
            .map(|u| parse_unit(path, name, u.trim()))
            .transpose()?;
        let (_, props) = xml_properties(&m.xml(c.link(7))?);
        for (k, v) in props {
            if k == "x_m" || k == "prefilter" {
                pairs.push((format!("{name}.{k}"), v));
            }
        }
        picks.push(Pick {
            name: name.clone(),
            column: Some(columns.len()),
            skip: false,
            layout,
            conversion: conv,
            values: Vec::new(),
        });
        columns.push(RawColumn {
            name: name.clone(),
            unit,
            values: Vec::new(),
        });
    }

    if columns.is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
            what: format!(
                "no numeric channels in group '{}'",
                crate::text::quote_input(&g.name)
            ),
        });
    }

    // where the records are, and the sizes of other groups' records in an unsorted group
    let fragments = fragments(&mut m, dg.link(2))?;
    let mut other_sizes: HashMap<u64, usize> = HashMap::new();
    if id_size > 0 {
        for (h, other) in groups.iter().enumerate() {
            if other.dg == g.dg && h != chosen {
                if other.cg.u16(16, "the channel group flags")? & 1 != 0 {
                    return Err(m.err(
                        other.cg.offset,
                        "an unsorted data group with variable-length records; sort the file first (asammdf or the logger's tool)",
                    ));
                }
                other_sizes.insert(
                    other.cg.u64(0, "the record id")?,
                    other.cg.u32(24, "the data bytes")? as usize
                        + other.cg.u32(28, "the invalidation bytes")? as usize,
                );
            }
        }
    }
    let head = RawHead {
        path: path.to_path_buf(),
        heads: columns.iter().map(|c| (c.name.clone(), c.unit)).collect(),
        has_time: time_pick.is_some() || virtual_time.is_some(),
        time_base: None,
        pairs,
        notes,
    };
    let blocks = MdfBlocks::new(
        m,
        g.name.clone(),
        g.cg.offset,
        cycles,
        record_id,
        (data_bytes, inval_bytes, id_size),
        other_sizes,
        picks,
        virtual_time,
        columns.len(),
        fragments,
        rows_hint,
    );
    Ok((head, blocks))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions() {
        assert_eq!(
            Conversion::Rational([0.0, 2.0, 1.0, 0.0, 0.0, 1.0]).apply(3.0),
            7.0
        );
        assert_eq!(Conversion::Linear { a0: 1.0, a1: 2.0 }.apply(3.0), 7.0);
    }
}
