//! MDF4 conversions (`##CC`) from a channel's stored value to its physical value.

use super::block::Mdf;
use crate::ingest::error::IngestError;

/// A conversion from the stored value to the physical one.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Conversion {
    Identity,
    /// phys = a1·raw + a0.
    Linear {
        a0: f64,
        a1: f64,
    },
    /// phys = (p1 x² + p2 x + p3) / (p4 x² + p5 x + p6).
    Rational([f64; 6]),
}

impl Conversion {
    pub(super) fn apply(&self, x: f64) -> f64 {
        match self {
            Conversion::Identity => x,
            Conversion::Linear { a0, a1 } => a1 * x + a0,
            Conversion::Rational(p) => {
                (p[0] * x * x + p[1] * x + p[2]) / (p[3] * x * x + p[4] * x + p[5])
            }
        }
    }
}

/// The conversion of block `offset` (0: identity).
pub(super) fn conversion(
    m: &mut Mdf,
    offset: u64,
    channel: &str,
) -> Result<(Conversion, String), IngestError> {
    if offset == 0 {
        return Ok((Conversion::Identity, String::new()));
    }
    let cc = m.block(offset, &[b"CC"])?;
    let unit = m.text(cc.link(1))?;
    let kind = cc.u8(0, "the conversion type")?;
    let count = cc.u16(6, "the parameter count")? as usize;
    let val = |i: usize| cc.f64(24 + 8 * i, &format!("conversion parameter {i}"));
    let conv = match (kind, count) {
        (0, _) => Conversion::Identity,
        (1, 2..) => Conversion::Linear {
            a0: val(0)?,
            a1: val(1)?,
        },
        (2, 6..) => Conversion::Rational([val(0)?, val(1)?, val(2)?, val(3)?, val(4)?, val(5)?]),
        (k, _) => {
            let name = match k {
                1 | 2 => "with too few parameters",
                3 => "algebraic (a formula)",
                4 | 5 => "a value table",
                6 => "a range table",
                7..=10 => "to text",
                11 => "text to text",
                12 => "a bit field to text",
                _ => "unknown",
            };
            return Err(m.err(
                offset,
                format!(
                    "channel '{}' has a conversion of type {k} ({name}); expected identity, linear or rational",
                    crate::text::quote_input(channel)
                ),
            ));
        }
    };
    Ok((conv, unit))
}
