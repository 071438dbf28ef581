//! TDMS and MDF4 files laid out byte by byte, for inputs no client library writes (hostile
//! structure: scale chains, block chains, compression bombs) — small generators, so the tests
//! build what they need and nothing multi-megabyte is committed.

/// A TDMS property value.
#[derive(Clone)]
pub enum Val {
    Text(String),
    F64(f64),
    U32(u32),
}

/// A TDMS object of one segment's metadata: its path, its raw-data index (data type code and
/// values per chunk) and properties.
#[derive(Clone)]
pub struct Obj {
    pub path: String,
    pub index: Option<(u32, u64)>,
    pub props: Vec<(String, Val)>,
}

impl Obj {
    pub fn new(path: &str) -> Obj {
        Obj {
            path: path.to_string(),
            index: None,
            props: Vec::new(),
        }
    }
    pub fn data(mut self, dtype: u32, values: u64) -> Obj {
        self.index = Some((dtype, values));
        self
    }
    pub fn prop(mut self, key: &str, v: Val) -> Obj {
        self.props.push((key.to_string(), v));
        self
    }
}

/// TDMS data type codes.
pub const I16: u32 = 2;
pub const F64: u32 = 10;

fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend((s.len() as u32).to_le_bytes());
    out.extend(s.as_bytes());
}

/// One little-endian TDMS segment with a new object list, metadata and `raw` raw data.
pub fn tdms_segment(objects: &[Obj], raw: &[u8]) -> Vec<u8> {
    let mut meta = Vec::new();
    meta.extend((objects.len() as u32).to_le_bytes());
    for o in objects {
        put_str(&mut meta, &o.path);
        match o.index {
            None => meta.extend(0xFFFF_FFFFu32.to_le_bytes()),
            Some((dtype, values)) => {
                meta.extend(20u32.to_le_bytes());
                meta.extend(dtype.to_le_bytes());
                meta.extend(1u32.to_le_bytes());
                meta.extend(values.to_le_bytes());
            }
        }
        meta.extend((o.props.len() as u32).to_le_bytes());
        for (k, v) in &o.props {
            put_str(&mut meta, k);
            match v {
                Val::Text(s) => {
                    meta.extend(0x20u32.to_le_bytes());
                    put_str(&mut meta, s);
                }
                Val::F64(x) => {
                    meta.extend(10u32.to_le_bytes());
                    meta.extend(x.to_le_bytes());
                }
                Val::U32(x) => {
                    meta.extend(7u32.to_le_bytes());
                    meta.extend(x.to_le_bytes());
                }
            }
        }
    }
    let toc: u32 = (1 << 1) | (1 << 2) | if raw.is_empty() { 0 } else { 1 << 3 };
    let mut out = Vec::with_capacity(28 + meta.len() + raw.len());
    out.extend(b"TDSm");
    out.extend(toc.to_le_bytes());
    out.extend(4713u32.to_le_bytes());
    out.extend(((meta.len() + raw.len()) as u64).to_le_bytes());
    out.extend((meta.len() as u64).to_le_bytes());
    out.extend(meta);
    out.extend(raw);
    out
}

/// f64 values as little-endian bytes.
pub fn f64_bytes(v: impl IntoIterator<Item = f64>) -> Vec<u8> {
    v.into_iter().flat_map(f64::to_le_bytes).collect()
}

/// An MDF 4.10 file built block by block: each block is appended (8-byte aligned) and its
/// offset returned, so children are written before the blocks that link to them; the header
/// block sits at 64 and is linked last.
pub struct Mdf4 {
    pub bytes: Vec<u8>,
}

impl Default for Mdf4 {
    fn default() -> Self {
        Self::new()
    }
}

impl Mdf4 {
    pub fn new() -> Mdf4 {
        let mut id = vec![0u8; 64];
        id[0..8].copy_from_slice(b"MDF     ");
        id[8..16].copy_from_slice(b"4.10    ");
        id[16..24].copy_from_slice(b"cobble  ");
        id[28..30].copy_from_slice(&410u16.to_le_bytes());
        let mut m = Mdf4 { bytes: id };
        // the header: links (first DG, FH, CH, AT, EV, comment), 32 data bytes
        let hd = m.block("HD", &[0; 6], &[0; 32]);
        assert_eq!(hd, 64);
        m
    }

    /// Appends block `##id` with `links` and `data`; its offset.
    pub fn block(&mut self, id: &str, links: &[u64], data: &[u8]) -> u64 {
        while !self.bytes.len().is_multiple_of(8) {
            self.bytes.push(0);
        }
        let at = self.bytes.len() as u64;
        self.bytes.extend(b"##");
        self.bytes.extend(id.as_bytes());
        self.bytes.extend([0u8; 4]);
        let len = 24 + 8 * links.len() + data.len();
        self.bytes.extend((len as u64).to_le_bytes());
        self.bytes.extend((links.len() as u64).to_le_bytes());
        for l in links {
            self.bytes.extend(l.to_le_bytes());
        }
        self.bytes.extend(data);
        at
    }

    /// Sets link `i` of the block at `at`.
    pub fn link(&mut self, at: u64, i: usize, to: u64) {
        let p = at as usize + 24 + 8 * i;
        self.bytes[p..p + 8].copy_from_slice(&to.to_le_bytes());
    }

    pub fn text(&mut self, s: &str) -> u64 {
        let mut d = s.as_bytes().to_vec();
        d.push(0);
        self.block("TX", &[], &d)
    }

    /// A channel: type, sync, data type, bit offset, byte offset, bit count; named `name`.
    #[allow(clippy::too_many_arguments)]
    pub fn channel(
        &mut self,
        next: u64,
        name: &str,
        cn_type: u8,
        sync: u8,
        dtype: u8,
        bit_offset: u8,
        byte_offset: u32,
        bits: u32,
    ) -> u64 {
        let tx = self.text(name);
        let mut d = vec![cn_type, sync, dtype, bit_offset];
        d.extend(byte_offset.to_le_bytes());
        d.extend(bits.to_le_bytes());
        d.extend([0u8; 8]); // flags, invalidation bit position
        d.extend([0u8; 4]); // precision, reserved, attachment count
        d.extend([0u8; 48]); // value, limit and extended limit ranges
        self.block("CN", &[next, 0, tx, 0, 0, 0, 0, 0], &d)
    }

    /// A channel group: record id, cycles, data bytes; its first channel and name.
    pub fn group(
        &mut self,
        next: u64,
        first_cn: u64,
        name: &str,
        id: u64,
        cycles: u64,
        bytes: u32,
    ) -> u64 {
        let tx = if name.is_empty() { 0 } else { self.text(name) };
        let mut d = Vec::new();
        d.extend(id.to_le_bytes());
        d.extend(cycles.to_le_bytes());
        d.extend([0u8; 8]); // flags, path separator, reserved
        d.extend(bytes.to_le_bytes());
        d.extend(0u32.to_le_bytes());
        self.block("CG", &[next, first_cn, tx, 0, 0, 0], &d)
    }

    /// A data group: next, first channel group, data, with record ids of `id_size` bytes.
    pub fn data_group(&mut self, next: u64, first_cg: u64, data: u64, id_size: u8) -> u64 {
        let mut d = vec![id_size];
        d.extend([0u8; 7]);
        self.block("DG", &[next, first_cg, data, 0], &d)
    }

    /// A `##DZ` block (deflate, zip type 0) holding `records`.
    pub fn dz(&mut self, records: &[u8]) -> u64 {
        use std::io::Write;
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        z.write_all(records).unwrap();
        let packed = z.finish().unwrap();
        self.dz_claiming(records.len() as u64, &packed)
    }

    /// A `##DZ` block whose original length is `original`, holding deflated bytes `packed`.
    pub fn dz_claiming(&mut self, original: u64, packed: &[u8]) -> u64 {
        let mut d = b"DT".to_vec();
        d.extend([0u8, 0]);
        d.extend(0u32.to_le_bytes());
        d.extend(original.to_le_bytes());
        d.extend((packed.len() as u64).to_le_bytes());
        d.extend(packed);
        self.block("DZ", &[], &d)
    }

    /// Links the header to the first data group; the file's bytes.
    pub fn finish(mut self, first_dg: u64) -> Vec<u8> {
        self.link(64, 0, first_dg);
        self.bytes
    }
}

/// A sorted MDF4 file of one group `name`: an f64 master `time` at `fs_hz` and one f64 channel
/// `p_aft`, `n` records, in one `##DT` block.
pub fn mdf_simple(name: &str, n: usize, fs_hz: f64) -> Vec<u8> {
    let mut m = Mdf4::new();
    let p = m.channel(0, "p_aft", 0, 0, 4, 0, 8, 64);
    let t = m.channel(p, "time", 2, 1, 4, 0, 0, 64);
    let recs: Vec<u8> = (0..n)
        .flat_map(|i| {
            let mut r = (i as f64 / fs_hz).to_le_bytes().to_vec();
            r.extend((i as f64).sin().to_le_bytes());
            r
        })
        .collect();
    let dt = m.block("DT", &[], &recs);
    let cg = m.group(0, t, name, 0, n as u64, 16);
    let dg = m.data_group(0, cg, dt, 0);
    m.finish(dg)
}
