//! A checked reader over the bytes of a binary block (TDMS metadata, MDF4 block data).
//!
//! Both binary readers decode fields through this one cursor, so that a field that runs past the
//! bytes a block holds is an error, never a zero or a panic. The cursor knows the byte order
//! (TDMS segments say theirs; MDF4 is little-endian) and reports a short read as a
//! [`Short`] that names the field; the reader turns it into its own error with the file, the
//! segment or block and the offset.

/// A field that ran past the end of the bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Short {
    /// The field being read ("the object count", "the conversion's parameter 3").
    pub what: String,
    /// Its offset in the bytes.
    pub at: usize,
    /// The bytes it needs.
    pub need: usize,
    /// The bytes left from its offset.
    pub left: usize,
}

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} needs {} bytes at byte {} but {} are left",
            self.what, self.need, self.at, self.left
        )
    }
}

/// A position in a byte slice, reading fixed-size fields in one byte order.
#[derive(Debug, Clone)]
pub struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    big_endian: bool,
}

macro_rules! field {
    ($name:ident, $at:ident, $ty:ty) => {
        /// The next field of this type (in the cursor's byte order).
        pub fn $name(&mut self, what: &str) -> Result<$ty, Short> {
            let b = self.array::<{ std::mem::size_of::<$ty>() }>(what)?;
            Ok(if self.big_endian {
                <$ty>::from_be_bytes(b)
            } else {
                <$ty>::from_le_bytes(b)
            })
        }
        /// The field of this type at byte `at`, without moving the cursor.
        pub fn $at(&self, at: usize, what: &str) -> Result<$ty, Short> {
            let mut c = self.clone();
            c.pos = at;
            c.$name(what)
        }
    };
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `bytes`.
    pub fn new(bytes: &'a [u8], big_endian: bool) -> Cursor<'a> {
        Cursor {
            bytes,
            pos: 0,
            big_endian,
        }
    }

    /// The bytes left.
    pub fn left(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], Short> {
        if self.pos > self.bytes.len() || self.left() < n {
            return Err(Short {
                what: what.to_string(),
                at: self.pos,
                need: n,
                left: self.left(),
            });
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], Short> {
        let b = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        Ok(a)
    }

    field!(u8, u8_at, u8);
    field!(u16, u16_at, u16);
    field!(u32, u32_at, u32);
    field!(u64, u64_at, u64);
    field!(f64, f64_at, f64);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_in_both_orders_and_short_reads_name_the_field() {
        let b = [1u8, 0, 0, 0, 0, 0, 0, 2];
        let mut le = Cursor::new(&b, false);
        assert_eq!(le.u32("a").unwrap(), 1);
        assert_eq!(le.u32("b").unwrap(), 0x0200_0000);
        let e = le.u8("c").unwrap_err();
        assert_eq!((e.at, e.need, e.left), (8, 1, 0));
        assert!(e.to_string().starts_with("c needs 1 bytes at byte 8"));
        let be = Cursor::new(&b, true);
        assert_eq!(be.u64_at(0, "x").unwrap(), 0x0100_0000_0000_0002);
        assert!(be.u64_at(1, "x").is_err());
        assert!(be.u16_at(usize::MAX, "x").is_err());
        assert_eq!(be.clone().u8("first").unwrap(), 1);
    }
}
