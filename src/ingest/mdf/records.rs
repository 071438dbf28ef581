//! Decoding one channel's value from a record: byte and bit offset, bit count, byte order.

/// How to pull one channel's value out of a record.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    pub kind: ValueKind,
    pub byte_offset: usize,
    pub bit_offset: u32,
    pub bits: u32,
    pub big_endian: bool,
    /// Bit position in the invalidation bytes, when the channel uses them.
    pub inval_bit: Option<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum ValueKind {
    Unsigned,
    Signed,
    Float,
}

impl Layout {
    /// The bytes of the record this channel needs.
    pub(super) fn span(&self) -> usize {
        self.byte_offset + (self.bit_offset as usize + self.bits as usize).div_ceil(8)
    }

    pub(super) fn read(&self, record: &[u8]) -> f64 {
        let n = (self.bit_offset as usize + self.bits as usize).div_ceil(8);
        let b = &record[self.byte_offset..self.byte_offset + n];
        if self.kind == ValueKind::Float && self.bit_offset == 0 {
            return match (self.bits, self.big_endian) {
                (32, false) => f32::from_le_bytes(b[..4].try_into().expect("4")) as f64,
                (32, true) => f32::from_be_bytes(b[..4].try_into().expect("4")) as f64,
                (64, false) => f64::from_le_bytes(b[..8].try_into().expect("8")),
                _ => f64::from_be_bytes(b[..8].try_into().expect("8")),
            };
        }
        let mut word: u128 = 0;
        if self.big_endian {
            for &x in b {
                word = (word << 8) | x as u128;
            }
        } else {
            for (i, &x) in b.iter().enumerate() {
                word |= (x as u128) << (8 * i);
            }
        }
        let word = (word >> self.bit_offset) & ((1u128 << self.bits) - 1);
        match self.kind {
            ValueKind::Signed if self.bits < 128 && word >> (self.bits - 1) & 1 == 1 => {
                (word as i128 - (1i128 << self.bits)) as f64
            }
            _ => word as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bit_fields() {
        // a 12-bit signed value at bit 4 of bytes [0x30, 0xff]: 0xff3 >> 0 → -13
        let l = Layout {
            kind: ValueKind::Signed,
            byte_offset: 0,
            bit_offset: 4,
            bits: 12,
            big_endian: false,
            inval_bit: None,
        };
        assert_eq!(l.read(&[0x30, 0xff]), -13.0);
        let u = Layout {
            kind: ValueKind::Unsigned,
            ..l.clone()
        };
        assert_eq!(u.read(&[0x30, 0xff]), 4083.0);
        let be = Layout {
            kind: ValueKind::Signed,
            byte_offset: 1,
            bit_offset: 0,
            bits: 16,
            big_endian: true,
            inval_bit: None,
        };
        assert_eq!(be.read(&[0, 0xff, 0xfe]), -2.0);
    }
}
