//! Time columns of date-and-time text (pandas' `DatetimeIndex` in `to_csv`, DAQ exports,
//! spreadsheets): ISO 8601 as `2026-06-12 10:15:00.010000`, with `T` or a space between date
//! and time, an optional fraction of a second and an optional zone (`Z`, `+02:00`).
//!
//! A time with a zone is taken in UTC; one without is taken as written (its zone unknown, as
//! pandas writes a naive index). Readers turn each into seconds after the record's first row
//! and keep the first row's time as the metadata `start_time`.

use chrono::{DateTime, NaiveDateTime};

/// The formats tried, naive first (pandas' default), then with a zone.
const NAIVE: [&str; 2] = ["%Y-%m-%d %H:%M:%S%.f", "%Y-%m-%dT%H:%M:%S%.f"];
const ZONED: [&str; 2] = ["%Y-%m-%d %H:%M:%S%.f%:z", "%Y-%m-%dT%H:%M:%S%.f%:z"];

/// A parsed time: nanoseconds since 1970-01-01 00:00 (UTC when `zoned`), and whether the text
/// gave a zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamp {
    /// Nanoseconds since the epoch.
    pub ns: i64,
    /// Whether the text gave a zone (`Z`, `+02:00`).
    pub zoned: bool,
}

impl Stamp {
    /// Parses `text`; `None` when it is not such a time (or lies outside 1677–2262, the range
    /// of nanoseconds in an i64, as pandas').
    pub fn parse(text: &str) -> Option<Stamp> {
        let t = text.trim();
        // a number is never a date: only text with a date's dashes is tried
        if t.len() < 19 || t.as_bytes().get(4) != Some(&b'-') {
            return None;
        }
        let z = t.strip_suffix('Z').or_else(|| t.strip_suffix('z'));
        if let Some(naive) = z {
            let ns = NAIVE
                .iter()
                .find_map(|f| NaiveDateTime::parse_from_str(naive, f).ok())?
                .and_utc()
                .timestamp_nanos_opt()?;
            return Some(Stamp { ns, zoned: true });
        }
        if let Some(dt) = NAIVE
            .iter()
            .find_map(|f| NaiveDateTime::parse_from_str(t, f).ok())
        {
            return Some(Stamp {
                ns: dt.and_utc().timestamp_nanos_opt()?,
                zoned: false,
            });
        }
        let dt = ZONED
            .iter()
            .find_map(|f| DateTime::parse_from_str(t, f).ok())?;
        Some(Stamp {
            ns: dt.timestamp_nanos_opt()?,
            zoned: true,
        })
    }

    /// Seconds after `first`.
    pub fn seconds_after(self, first: Stamp) -> f64 {
        // i128: the difference of two i64 may overflow one
        (self.ns as i128 - first.ns as i128) as f64 * 1e-9
    }

    /// The time as `start_time` keeps it: ISO 8601 with `T`, microseconds, `Z` when zoned.
    pub fn iso(self) -> String {
        let dt = DateTime::from_timestamp_nanos(self.ns);
        let text = dt.format("%Y-%m-%dT%H:%M:%S%.6f").to_string();
        if self.zoned {
            text + "Z"
        } else {
            text
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pandas_and_iso_spellings() {
        let a = Stamp::parse("2026-06-12 10:15:00.010000").unwrap();
        let b = Stamp::parse("2026-06-12T10:15:00.02").unwrap();
        assert!(!a.zoned);
        assert!((b.seconds_after(a) - 0.01).abs() < 1e-12);
        assert_eq!(a.iso(), "2026-06-12T10:15:00.010000");
        // 1 781 259 300 s after the epoch (2026-06-12 10:15 UTC), as `date -d` gives it
        assert_eq!(
            Stamp::parse("2026-06-12 10:15:00").unwrap().ns,
            1_781_259_300_000_000_000
        );
        let z = Stamp::parse("2026-06-12T10:15:00Z").unwrap();
        let plus2 = Stamp::parse("2026-06-12 12:15:00.000+02:00").unwrap();
        assert_eq!(z.ns, plus2.ns);
        assert!(z.zoned && plus2.zoned);
        assert_eq!(z.iso(), "2026-06-12T10:15:00.000000Z");
    }

    #[test]
    fn numbers_and_other_text_are_not_times() {
        for t in [
            "0.01",
            "1781259300",
            "",
            "2026-06-12",
            "12/06/2026 10:15:00",
            "2026-13-01 00:00:00",
        ] {
            assert_eq!(Stamp::parse(t), None, "{t}");
        }
        assert_eq!(
            Stamp::parse("2300-01-01 00:00:00"),
            None,
            "beyond i64 nanoseconds"
        );
    }
}
