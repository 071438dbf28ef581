//! Key-value metadata shared by all formats (`# key: value` CSV comments, Parquet file
//! metadata, the MCAP `trial` and `channels` records, manifest entries).
//!
//! Trial keys: `name`, `craft`, `seal_type` (bag|panel), `speed_kn`, `heading_deg`, `hs_m`,
//! `p0` (a number with an optional pressure unit, `470 mmWc`; bare numbers are Pa; also
//! `p0_pa`, `p0_mmwc`), `date`, `notes`, `fs_hz`, `prefilter` (`order=4, cutoff_hz=40`, for every
//! channel). Channel keys: `x_m` (`acc_bow=14, p_aft=-12`), and per channel `<name>.unit`,
//! `<name>.x_m`, `<name>.prefilter`. Anything else is kept verbatim in [`Metadata::extra`].

use std::collections::BTreeMap;
use std::path::Path;

use super::error::IngestError;
use crate::trial::{Metadata, PrefilterSpec, SealType};
use crate::units::{Quantity, Unit};

/// What is known about one channel besides its samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChannelInfo {
    /// Unit of the logged values.
    pub unit: Option<Unit>,
    /// Sensor position from the cushion centre, positive forward [m].
    pub x_m: Option<f64>,
    /// Analog prefilter.
    pub prefilter: Option<PrefilterSpec>,
}

/// Metadata parsed from key-value pairs.
#[derive(Debug, Clone, Default)]
pub struct ParsedMeta {
    /// Trial metadata.
    pub metadata: Metadata,
    /// Per-channel information.
    pub channels: BTreeMap<String, ChannelInfo>,
    /// Sample rate given in the metadata [Hz].
    pub fs_hz: Option<f64>,
    /// Trial-wide prefilter.
    pub prefilter: Option<PrefilterSpec>,
}

fn number(path: &Path, key: &str, value: &str) -> Result<f64, IngestError> {
    let x = value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| IngestError::BadMetadata {
            path: path.to_path_buf(),
            key: crate::text::quote_input(key),
            value: crate::text::quote_input(value),
            expected: "a finite number".into(),
        })?;
    check_range(key, x).map_err(|expected| IngestError::BadMetadata {
        path: path.to_path_buf(),
        key: crate::text::quote_input(key),
        value: crate::text::quote_input(value),
        expected,
    })?;
    Ok(x)
}

/// The physical range of a numeric metadata value, by key: `Err(what was expected)` when `x`
/// is outside it (or not finite). Shared by log metadata and manifest entries.
///
/// speed 0–100 kn, Hs 0–30 m, heading −360…360°, p0 and the sample rate positive. Keys without
/// a range need only be finite.
pub fn check_range(key: &str, x: f64) -> Result<(), String> {
    let (lo, hi, what) = match key {
        "speed_kn" => (0.0, 100.0, "a speed of 0 to 100 kn"),
        "hs_m" | "hs" => (0.0, 30.0, "a significant wave height of 0 to 30 m"),
        "heading_deg" | "heading" => (-360.0, 360.0, "a heading of -360 to 360 deg"),
        "p0" | "p0_pa" | "p0_mmwc" | "fs_hz" => (f64::MIN_POSITIVE, f64::MAX, "a positive number"),
        _ => (f64::MIN, f64::MAX, "a finite number"),
    };
    if x.is_finite() && (lo..=hi).contains(&x) {
        Ok(())
    } else {
        Err(what.to_string())
    }
}

/// Parses a pressure with an optional unit (`470 mmWc`, `4.6 kPa`, `4609`) into Pa.
pub fn pressure_pa(path: &Path, key: &str, value: &str) -> Result<f64, IngestError> {
    let v = value.trim();
    let split = v
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .unwrap_or(v.len());
    let (num, unit) = v.split_at(split);
    let bad = || IngestError::BadMetadata {
        path: path.to_path_buf(),
        key: crate::text::quote_input(key),
        value: crate::text::quote_input(value),
        expected: "a pressure such as '470 mmWc', '4.6 kPa' or '4609' (Pa)".into(),
    };
    let x: f64 = num.trim().parse().map_err(|_| bad())?;
    let unit = if unit.trim().is_empty() {
        Unit::Pa
    } else {
        Unit::parse(unit).ok_or_else(bad)?
    };
    if unit.quantity() != Quantity::Pressure || !x.is_finite() || x <= 0.0 {
        return Err(bad());
    }
    Ok(x * unit.to_si_factor())
}

fn prefilter(path: &Path, key: &str, value: &str) -> Result<PrefilterSpec, IngestError> {
    PrefilterSpec::parse(value).ok_or_else(|| IngestError::BadMetadata {
        path: path.to_path_buf(),
        key: crate::text::quote_input(key),
        value: crate::text::quote_input(value),
        expected: format!(
            "'order=N, cutoff_hz=F' with N in 1..={} and F a positive frequency",
            PrefilterSpec::MAX_ORDER
        ),
    })
}

/// Parses `pairs` (in order; later keys win) into trial and channel metadata.
pub fn parse_pairs<'a>(
    path: &Path,
    pairs: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Result<ParsedMeta, IngestError> {
    let mut out = ParsedMeta::default();
    let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
    for (key, value) in pairs {
        let key = key.trim();
        let value = value.trim();
        match seen.insert(key, value) {
            Some(first) if first != value => {
                return Err(IngestError::RepeatedKey {
                    path: path.to_path_buf(),
                    key: crate::text::quote_input(key),
                    first: crate::text::quote_input(first),
                    second: crate::text::quote_input(value),
                })
            }
            _ => {}
        }
        let m = &mut out.metadata;
        match key {
            "name" | "trial" => m.name = Some(value.into()),
            "craft" => m.craft = Some(value.into()),
            "seal_type" | "seal" => {
                m.seal_type =
                    Some(
                        SealType::parse(value).ok_or_else(|| IngestError::BadMetadata {
                            path: path.to_path_buf(),
                            key: crate::text::quote_input(key),
                            value: crate::text::quote_input(value),
                            expected: "bag or panel".into(),
                        })?,
                    )
            }
            "speed_kn" => m.speed_kn = Some(number(path, key, value)?),
            "heading_deg" | "heading" => m.heading_deg = Some(number(path, key, value)?),
            "hs_m" | "hs" => m.hs_m = Some(number(path, key, value)?),
            "p0" => m.p0_pa = Some(pressure_pa(path, key, value)?),
            "p0_pa" => m.p0_pa = Some(number(path, key, value)?),
            "p0_mmwc" => m.p0_pa = Some(number(path, key, value)? * crate::units::PA_PER_MMWC),
            "date" => m.date = Some(value.into()),
            "notes" => m.notes = Some(value.into()),
            "fs_hz" => out.fs_hz = Some(number(path, key, value)?),
            "prefilter" => out.prefilter = Some(prefilter(path, key, value)?),
            "x_m" => {
                for item in value.split([',', ';']).filter(|s| !s.trim().is_empty()) {
                    let (ch, x) = item
                        .split_once('=')
                        .ok_or_else(|| IngestError::BadMetadata {
                            path: path.to_path_buf(),
                            key: crate::text::quote_input(key),
                            value: crate::text::quote_input(value),
                            expected: "channel=position pairs such as 'acc_bow=14, p_aft=-12'"
                                .into(),
                        })?;
                    out.channels.entry(ch.trim().into()).or_default().x_m =
                        Some(number(path, key, x)?);
                }
            }
            _ => match key.rsplit_once('.') {
                Some((ch, "unit")) => {
                    let unit =
                        Unit::parse_or_given(value).ok_or_else(|| IngestError::UnknownUnit {
                            path: path.to_path_buf(),
                            channel: ch.into(),
                            unit: crate::text::quote_input(value),
                        })?;
                    out.channels.entry(ch.into()).or_default().unit = Some(unit);
                }
                Some((ch, "x_m")) => {
                    out.channels.entry(ch.into()).or_default().x_m = Some(number(path, key, value)?)
                }
                Some((ch, "prefilter")) => {
                    out.channels.entry(ch.into()).or_default().prefilter =
                        Some(prefilter(path, key, value)?)
                }
                _ => {
                    m.extra.insert(key.into(), value.into());
                }
            },
        }
    }
    Ok(out)
}

/// Writes trial metadata back to key-value pairs (the inverse of [`parse_pairs`] for the trial
/// keys), as the writers store it.
pub fn to_pairs(m: &Metadata) -> Vec<(String, String)> {
    let mut v = Vec::new();
    let mut put = |k: &str, s: Option<String>| {
        if let Some(s) = s {
            v.push((k.to_string(), s));
        }
    };
    put("name", m.name.clone());
    put("craft", m.craft.clone());
    put(
        "seal_type",
        m.seal_type.map(|s| match s {
            SealType::Bag => "bag".to_string(),
            SealType::Panel => "panel".to_string(),
        }),
    );
    put("speed_kn", m.speed_kn.map(|x| x.to_string()));
    put("heading_deg", m.heading_deg.map(|x| x.to_string()));
    put("hs_m", m.hs_m.map(|x| x.to_string()));
    put("p0_pa", m.p0_pa.map(|x| x.to_string()));
    put("date", m.date.clone());
    put("notes", m.notes.clone());
    for (k, val) in &m.extra {
        v.push((k.clone(), val.clone()));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_and_channel_keys() {
        let p = Path::new("a.csv");
        let m = parse_pairs(
            p,
            [
                ("craft", "ses35_bag"),
                ("seal_type", "Bag"),
                ("speed_kn", "45"),
                ("hs_m", "0.35"),
                ("p0", "470 mmWc"),
                ("x_m", "acc_bow=14, p_aft=-12"),
                ("p_bag.unit", "kPa"),
                ("prefilter", "order=4, cutoff_hz=40"),
                ("operator", "MARINTEK"),
            ],
        )
        .unwrap();
        assert_eq!(m.metadata.seal_type, Some(SealType::Bag));
        assert!((m.metadata.p0_pa.unwrap() - 470.0 * 9.80665).abs() < 1e-9);
        assert_eq!(m.channels["acc_bow"].x_m, Some(14.0));
        assert_eq!(m.channels["p_aft"].x_m, Some(-12.0));
        assert_eq!(m.channels["p_bag"].unit, Some(Unit::KPa));
        assert_eq!(m.prefilter, Some(PrefilterSpec::THESIS));
        assert_eq!(m.metadata.extra["operator"], "MARINTEK");
    }

    #[test]
    fn bad_values_name_the_key() {
        let p = Path::new("a.csv");
        let e = parse_pairs(p, [("speed_kn", "fast")]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.csv: metadata 'speed_kn' = 'fast': expected a finite number"
        );
        assert!(parse_pairs(p, [("p0", "470 m/s^2")]).is_err());
        assert!(parse_pairs(p, [("seal_type", "fingers")]).is_err());
        assert!(matches!(
            parse_pairs(p, [("p_aft.unit", "k[Pa]")]),
            Err(IngestError::UnknownUnit { .. })
        ));
    }

    #[test]
    fn pairs_round_trip() {
        let p = Path::new("a.csv");
        let m = parse_pairs(
            p,
            [("craft", "c"), ("speed_kn", "45.5"), ("p0_pa", "4609.1")],
        )
        .unwrap();
        let pairs = to_pairs(&m.metadata);
        let back = parse_pairs(p, pairs.iter().map(|(k, v)| (k.as_str(), v.as_str()))).unwrap();
        assert_eq!(back.metadata, m.metadata);
    }
}
