//! TDMS data types, property values, numeric decoding, timestamps and object paths.

/// Seconds from the TDMS epoch (1904-01-01 UTC) to the Unix epoch.
pub(super) const TDMS_TO_UNIX_S: i64 = 2_082_844_800;

/// A TDMS data type (NI's `tdsDataType`), as far as cobble reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum DataType {
    I8,
    I16,
    I32,
    I64,
    U8,
    U16,
    U32,
    U64,
    F32,
    F64,
    Bool,
    /// 16 bytes: u64 fractions of 2⁻⁶⁴ s, then i64 seconds since 1904 (in file order).
    Timestamp,
    /// Variable length; raw data is an offset table then UTF-8 bytes.
    String,
    /// A type cobble cannot decode (extended float, fixed point, complex, DAQmx raw): its code.
    Other(u32),
}

impl DataType {
    pub(super) fn from_code(code: u32) -> DataType {
        match code {
            1 => DataType::I8,
            2 => DataType::I16,
            3 => DataType::I32,
            4 => DataType::I64,
            5 => DataType::U8,
            6 => DataType::U16,
            7 => DataType::U32,
            8 => DataType::U64,
            9 | 0x19 => DataType::F32,
            10 | 0x1A => DataType::F64,
            0x20 => DataType::String,
            0x21 => DataType::Bool,
            0x44 => DataType::Timestamp,
            c => DataType::Other(c),
        }
    }

    /// Bytes per value; `None` for strings and types cobble does not size.
    pub(super) fn size(self) -> Option<u64> {
        Some(match self {
            DataType::I8 | DataType::U8 | DataType::Bool => 1,
            DataType::I16 | DataType::U16 => 2,
            DataType::I32 | DataType::U32 | DataType::F32 => 4,
            DataType::I64 | DataType::U64 | DataType::F64 => 8,
            DataType::Timestamp => 16,
            DataType::String | DataType::Other(_) => return None,
        })
    }

    pub(super) fn name(self) -> String {
        match self {
            DataType::Other(c) => format!("0x{c:x}"),
            DataType::Timestamp => "timestamp".into(),
            DataType::String => "string".into(),
            t => format!("{t:?}").to_ascii_lowercase(),
        }
    }
}

/// A property value, as far as cobble uses it.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Prop {
    Num(f64),
    Text(String),
}

impl Prop {
    pub(super) fn text(&self) -> String {
        match self {
            Prop::Num(x) => crate::units::short(*x),
            Prop::Text(s) => s.clone(),
        }
    }
    pub(super) fn num(&self) -> Option<f64> {
        match self {
            Prop::Num(x) => Some(*x),
            Prop::Text(s) => s.trim().parse().ok(),
        }
    }
}

/// Decodes one numeric value of type `t` from `b`.
pub(super) fn decode(t: DataType, b: &[u8], big: bool) -> f64 {
    macro_rules! num {
        ($ty:ty) => {{
            let a = b.try_into().expect("sized");
            (if big {
                <$ty>::from_be_bytes(a)
            } else {
                <$ty>::from_le_bytes(a)
            }) as f64
        }};
    }
    match t {
        DataType::I8 => b[0] as i8 as f64,
        DataType::U8 | DataType::Bool => b[0] as f64,
        DataType::I16 => num!(i16),
        DataType::U16 => num!(u16),
        DataType::I32 => num!(i32),
        DataType::U32 => num!(u32),
        DataType::I64 => num!(i64),
        DataType::U64 => num!(u64),
        DataType::F32 => num!(f32),
        DataType::F64 => num!(f64),
        DataType::Timestamp => {
            let (secs, frac) = timestamp_parts(b, big);
            secs as f64 + frac
        }
        DataType::String | DataType::Other(_) => f64::NAN,
    }
}

/// Seconds since 1904 and the fraction of a second of a 16-byte timestamp.
fn timestamp_parts(b: &[u8], big: bool) -> (i64, f64) {
    let (frac, secs) = if big {
        (
            u64::from_be_bytes(b[8..16].try_into().expect("8")),
            i64::from_be_bytes(b[0..8].try_into().expect("8")),
        )
    } else {
        (
            u64::from_le_bytes(b[0..8].try_into().expect("8")),
            i64::from_le_bytes(b[8..16].try_into().expect("8")),
        )
    };
    (secs, frac as f64 / 18_446_744_073_709_551_616.0)
}

/// A timestamp as ISO 8601 UTC with microseconds.
pub(super) fn timestamp_text(b: &[u8], big: bool) -> String {
    let (secs, frac) = timestamp_parts(b, big);
    let nanos = ((frac * 1e9) as u32).min(999_999_999);
    match chrono::DateTime::from_timestamp(secs.saturating_sub(TDMS_TO_UNIX_S), nanos) {
        Some(t) => t.to_rfc3339_opts(chrono::SecondsFormat::Micros, true),
        None => format!("{secs} s after 1904-01-01"),
    }
}

/// Splits an object path `/'group'/'channel'` into its names (`''` is a quote inside a name).
pub(super) fn split_path(path: &str) -> Option<Vec<String>> {
    if path == "/" {
        return Some(Vec::new());
    }
    let mut names = Vec::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '/' || chars.next() != Some('\'') {
            return None;
        }
        let mut name = String::new();
        loop {
            match chars.next()? {
                '\'' if chars.peek() == Some(&'\'') => {
                    chars.next();
                    name.push('\'');
                }
                '\'' => break,
                ch => name.push(ch),
            }
        }
        names.push(name);
    }
    (names.len() <= 2).then_some(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_paths() {
        assert_eq!(split_path("/"), Some(vec![]));
        assert_eq!(split_path("/'g'"), Some(vec!["g".into()]));
        assert_eq!(
            split_path("/'a''b'/'c d'"),
            Some(vec!["a'b".into(), "c d".into()])
        );
        assert_eq!(split_path("/g"), None);
        assert_eq!(split_path("/'g"), None);
        assert_eq!(split_path("/'a'/'b'/'c'"), None);
    }

    #[test]
    fn timestamps_are_utc() {
        // 2020-01-01T00:00:00.5Z
        let secs: i64 = 1_577_836_800 + TDMS_TO_UNIX_S;
        let mut b = Vec::new();
        b.extend_from_slice(&(1u64 << 63).to_le_bytes());
        b.extend_from_slice(&secs.to_le_bytes());
        assert_eq!(timestamp_text(&b, false), "2020-01-01T00:00:00.500000Z");
    }
}
