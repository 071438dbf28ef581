//! Physical units at the edges of cobble.
//!
//! Inside the library every sample is SI: pascal for pressure, m/s² for acceleration, metre for
//! length, radian for angle, second for time. Readers convert from the units a log declares
//! ([`Unit::parse`]); writers name the SI unit ([`Quantity::si_symbol`]). The plotting and report
//! stages convert back to the units the thesis uses (mmWc) only for display.

use std::fmt;

/// 1 mm of water column in pascal (conventional standard gravity, 1000 kg/m³).
pub const PA_PER_MMWC: f64 = 9.806_65;
/// Standard gravity in m/s², the unit `g` of accelerometer logs.
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// The physical quantity a channel carries. Decides the SI unit it is stored in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Pressure, stored in Pa.
    Pressure,
    /// Acceleration, stored in m/s².
    Acceleration,
    /// Length or displacement (wave elevation), stored in m.
    Length,
    /// Angle (panel angle), stored in rad.
    Angle,
    /// Time, stored in s.
    Time,
    /// A dimensionless or unknown quantity, stored as given.
    Dimensionless,
}

impl Quantity {
    /// The SI unit the quantity is stored in.
    pub fn si_unit(self) -> Unit {
        match self {
            Quantity::Pressure => Unit::Pa,
            Quantity::Acceleration => Unit::MPerS2,
            Quantity::Length => Unit::M,
            Quantity::Angle => Unit::Rad,
            Quantity::Time => Unit::S,
            Quantity::Dimensionless => Unit::One,
        }
    }

    /// The SI symbol the quantity is stored in, ASCII only so that it survives CSV tools.
    pub fn si_symbol(self) -> &'static str {
        match self {
            Quantity::Pressure => "Pa",
            Quantity::Acceleration => "m/s^2",
            Quantity::Length => "m",
            Quantity::Angle => "rad",
            Quantity::Time => "s",
            Quantity::Dimensionless => "1",
        }
    }

    /// The symbol as a factor in a product: compound symbols get parentheses (`(m/s^2)`).
    pub fn factor_symbol(self) -> String {
        let s = self.si_symbol();
        if s.contains('/') {
            format!("({s})")
        } else {
            s.to_string()
        }
    }
}

/// A unit accepted in trial logs. Each maps to one [`Quantity`] and a factor to SI.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// Pascal, the SI pressure.
    Pa,
    /// Kilopascal, 1000 Pa.
    KPa,
    /// Millibar, 100 Pa.
    MBar,
    /// Millimetre of water column, 9.80665 Pa.
    MmWc,
    /// m/s².
    MPerS2,
    /// Standard gravity, 9.80665 m/s².
    G,
    /// Metre.
    M,
    /// Millimetre (converted to m).
    Mm,
    /// Radian, the SI angle.
    Rad,
    /// Degree, π/180 rad.
    Deg,
    /// Second.
    S,
    /// Dimensionless (a ratio, a count).
    One,
    /// Bar, 10⁵ Pa.
    Bar,
    /// Pound-force per square inch, 6894.757 Pa.
    Psi,
    /// Inch of water column (conventional, 25.4 mm × 9.80665 Pa/mm), 249.089 Pa.
    InH2O,
    /// Foot per second squared, 0.3048 m/s².
    FtPerS2,
    /// Centimetre, 0.01 m.
    Cm,
    /// Millisecond, 0.001 s.
    Ms,
    /// A unit cobble does not convert (`kn`, `rpm`, `V`, `degC`, `%`), carried as the log spells
    /// it: the samples stay in it, its quantity is [`Quantity::Dimensionless`], its factor 1.
    Given(GivenUnit),
}

/// The spelling of a unit cobble does not convert: at most [`GivenUnit::MAX_LEN`] bytes of
/// printable text, held inline so that [`Unit`] stays `Copy`.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct GivenUnit {
    len: u8,
    bytes: [u8; GivenUnit::MAX_LEN],
}

impl GivenUnit {
    /// The longest spelling carried, in bytes (a unit longer than this is refused as unknown).
    pub const MAX_LEN: usize = 16;

    /// `text` as a given unit: `None` when it is empty, longer than [`Self::MAX_LEN`] bytes or
    /// holds a control character, a bracket, a comma or a quote (characters that would break
    /// the header `name [unit]` cobble writes it back into).
    pub fn new(text: &str) -> Option<GivenUnit> {
        let t = text.trim();
        let ok = |c: char| !c.is_control() && !matches!(c, '[' | ']' | ',' | '"' | '\\');
        if t.is_empty() || t.len() > Self::MAX_LEN || !t.chars().all(ok) {
            return None;
        }
        let mut bytes = [0u8; Self::MAX_LEN];
        bytes[..t.len()].copy_from_slice(t.as_bytes());
        Some(GivenUnit {
            len: t.len() as u8,
            bytes,
        })
    }

    /// The spelling as the log gave it (trimmed).
    pub fn as_str(&self) -> &str {
        // Built from a `&str` cut at its own end, so always UTF-8.
        std::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("")
    }
}

impl fmt::Debug for GivenUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl Unit {
    /// Every accepted unit, for error messages.
    pub const ALL: [Unit; 18] = [
        Unit::Pa,
        Unit::KPa,
        Unit::MBar,
        Unit::MmWc,
        Unit::MPerS2,
        Unit::G,
        Unit::M,
        Unit::Mm,
        Unit::Rad,
        Unit::Deg,
        Unit::S,
        Unit::One,
        Unit::Bar,
        Unit::Psi,
        Unit::InH2O,
        Unit::FtPerS2,
        Unit::Cm,
        Unit::Ms,
    ];

    /// Parses a unit as written in a header bracket or a metadata record. Case-insensitive for
    /// the pressure-of-water units (`mmWc`, `mmH2O`), exact otherwise; `m/s2`, `m/s^2`, `m/s²`
    /// are all m/s². Returns `None` for anything else (see [`Unit::parse_or_given`]).
    pub fn parse(text: &str) -> Option<Unit> {
        let t = text.trim();
        let lower = t.to_ascii_lowercase();
        Some(match lower.as_str() {
            "pa" => Unit::Pa,
            "kpa" => Unit::KPa,
            "mbar" | "hpa" => Unit::MBar,
            "mmwc" | "mmh2o" | "mm wc" | "mmwg" => Unit::MmWc,
            "m/s^2" | "m/s2" | "m/s²" | "m s^-2" | "m/s/s" => Unit::MPerS2,
            "g" => Unit::G,
            "m" => Unit::M,
            "mm" => Unit::Mm,
            "rad" => Unit::Rad,
            "deg" | "°" | "degree" | "degrees" => Unit::Deg,
            "s" => Unit::S,
            "1" | "-" | "" => Unit::One,
            "bar" => Unit::Bar,
            "psi" => Unit::Psi,
            "inh2o" | "in h2o" | "inwc" | "in wc" => Unit::InH2O,
            "ft/s^2" | "ft/s2" | "ft/s²" | "ft s^-2" => Unit::FtPerS2,
            "cm" => Unit::Cm,
            "ms" => Unit::Ms,
            _ => return None,
        })
    }

    /// [`Unit::parse`], or the text carried as a [`Unit::Given`] unit when cobble does not
    /// convert it (`kn`, `rpm`). `None` only for text that cannot be a unit's spelling (see
    /// [`GivenUnit::new`]).
    pub fn parse_or_given(text: &str) -> Option<Unit> {
        Unit::parse(text).or_else(|| GivenUnit::new(text).map(Unit::Given))
    }

    /// Whether cobble converts this unit to SI (false for [`Unit::Given`]).
    pub fn is_known(self) -> bool {
        !matches!(self, Unit::Given(_))
    }

    /// The quantity this unit measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Unit::Pa
            | Unit::KPa
            | Unit::MBar
            | Unit::MmWc
            | Unit::Bar
            | Unit::Psi
            | Unit::InH2O => Quantity::Pressure,
            Unit::MPerS2 | Unit::G | Unit::FtPerS2 => Quantity::Acceleration,
            Unit::M | Unit::Mm | Unit::Cm => Quantity::Length,
            Unit::Rad | Unit::Deg => Quantity::Angle,
            Unit::S | Unit::Ms => Quantity::Time,
            Unit::One | Unit::Given(_) => Quantity::Dimensionless,
        }
    }

    /// Multiply a value in this unit by this factor to get SI.
    pub fn to_si_factor(self) -> f64 {
        match self {
            Unit::Pa => 1.0,
            Unit::KPa => 1000.0,
            Unit::MBar => 100.0,
            Unit::MmWc => PA_PER_MMWC,
            Unit::MPerS2 => 1.0,
            Unit::G => STANDARD_GRAVITY,
            Unit::M => 1.0,
            Unit::Mm => 1e-3,
            Unit::Rad => 1.0,
            Unit::Deg => std::f64::consts::PI / 180.0,
            Unit::S => 1.0,
            Unit::One => 1.0,
            Unit::Bar => 1e5,
            // 1 lbf/in² = 0.45359237 kg × 9.80665 m/s² / (0.0254 m)², exact by definition.
            Unit::Psi => 0.453_592_37 * STANDARD_GRAVITY / (0.0254 * 0.0254),
            Unit::InH2O => 25.4 * PA_PER_MMWC,
            Unit::FtPerS2 => 0.3048,
            Unit::Cm => 0.01,
            Unit::Ms => 1e-3,
            Unit::Given(_) => 1.0,
        }
    }

    /// The canonical spelling, as cobble writes it (a given unit: as the log spelled it).
    pub fn symbol(&self) -> &str {
        match self {
            Unit::Pa => "Pa",
            Unit::KPa => "kPa",
            Unit::MBar => "mbar",
            Unit::MmWc => "mmWc",
            Unit::MPerS2 => "m/s^2",
            Unit::G => "g",
            Unit::M => "m",
            Unit::Mm => "mm",
            Unit::Rad => "rad",
            Unit::Deg => "deg",
            Unit::S => "s",
            Unit::One => "1",
            Unit::Bar => "bar",
            Unit::Psi => "psi",
            Unit::InH2O => "inH2O",
            Unit::FtPerS2 => "ft/s^2",
            Unit::Cm => "cm",
            Unit::Ms => "ms",
            Unit::Given(g) => g.as_str(),
        }
    }

    /// A comma-separated list of the accepted spellings, for error messages.
    pub fn accepted_list() -> String {
        Unit::ALL
            .iter()
            .map(|u| u.symbol())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// The unit a standard channel name implies when the log does not say
/// (`acc_*` → m/s², `p_*` → Pa, `panel_angle` → rad, `wave` → m). `None` for other names:
/// such channels are kept dimensionless unless the log gives a unit.
pub fn default_unit_for(channel: &str) -> Option<Unit> {
    if channel.starts_with("acc_") {
        Some(Unit::MPerS2)
    } else if channel.starts_with("p_") {
        Some(Unit::Pa)
    } else if channel == "panel_angle" {
        Some(Unit::Rad)
    } else if channel == "wave" {
        Some(Unit::M)
    } else {
        None
    }
}

/// The unit of a one-sided (cross-)spectrum of channels with quantities `x` and `y`,
/// e.g. `Pa^2/Hz` or `Pa*(m/s^2)/Hz`; `density` selects per-Hz (density) or power (spectrum)
/// scaling.
pub fn spectrum_unit(x: Quantity, y: Quantity, density: bool) -> String {
    pair_unit(x.si_symbol(), y.si_symbol(), density)
}

/// The unit of S_xy from the units its two channels are written in (`mmWc^2/Hz`,
/// `mmWc*g/Hz`; a dimensionless channel, `1`, contributes nothing: `1/Hz`, `(m/s^2)/Hz`).
pub fn pair_unit(ux: &str, uy: &str, density: bool) -> String {
    let f = |u: &str| {
        if u.contains('/') {
            format!("({u})")
        } else {
            u.to_string()
        }
    };
    let base = match (ux, uy) {
        ("1", "1") => "1".to_string(),
        ("1", u) | (u, "1") => f(u),
        (a, b) if a == b => format!("{}^2", f(a)),
        (a, b) => format!("{}*{}", f(a), f(b)),
    };
    match (density, base.as_str()) {
        (true, "1") => "1/Hz".to_string(),
        (true, _) => format!("{base}/Hz"),
        (false, _) => base,
    }
}

#[cfg(test)]
mod pair_unit_tests {
    #[test]
    fn pair_units() {
        use super::pair_unit;
        assert_eq!(pair_unit("Pa", "Pa", true), "Pa^2/Hz");
        assert_eq!(pair_unit("mmWc", "g", true), "mmWc*g/Hz");
        assert_eq!(pair_unit("1", "1", true), "1/Hz");
        assert_eq!(pair_unit("1", "m/s^2", false), "(m/s^2)");
        assert_eq!(pair_unit("m/s^2", "m/s^2", true), "(m/s^2)^2/Hz");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_to_si() {
        assert_eq!(Unit::parse("mmWc").unwrap().to_si_factor(), 9.80665);
        assert_eq!(Unit::parse("MMWC"), Some(Unit::MmWc));
        assert_eq!(Unit::parse("kPa").unwrap().to_si_factor(), 1000.0);
        assert_eq!(Unit::parse("mbar").unwrap().to_si_factor(), 100.0);
        assert_eq!(Unit::parse("g").unwrap().to_si_factor(), 9.80665);
        assert!((Unit::parse("deg").unwrap().to_si_factor() - 0.017453292519943295).abs() < 1e-18);
        assert_eq!(Unit::parse("m/s²"), Some(Unit::MPerS2));
        assert_eq!(Unit::parse("furlong"), None);
        // psi and inH2O against their definitions (NIST SP 811: 6.894757 kPa, 249.0889 Pa)
        assert!((Unit::Psi.to_si_factor() - 6894.757293168).abs() < 1e-6);
        assert!((Unit::InH2O.to_si_factor() - 249.088_91).abs() < 1e-5);
        assert_eq!(Unit::parse("BAR").unwrap().to_si_factor(), 1e5);
        assert_eq!(Unit::parse("ft/s2").unwrap().to_si_factor(), 0.3048);
    }

    #[test]
    fn units_cobble_does_not_convert_are_carried_as_given() {
        let kn = Unit::parse_or_given(" kn ").unwrap();
        assert!(!kn.is_known());
        assert_eq!(kn.symbol(), "kn");
        assert_eq!(kn.quantity(), Quantity::Dimensionless);
        assert_eq!(kn.to_si_factor(), 1.0);
        assert_eq!(Unit::parse_or_given("kPa"), Some(Unit::KPa));
        assert_eq!(Unit::parse_or_given("%").unwrap().symbol(), "%");
        assert_eq!(Unit::parse_or_given("degC").unwrap().symbol(), "degC");
        // not a unit's spelling: too long, a control character, a bracket
        assert_eq!(Unit::parse_or_given(&"x".repeat(17)), None);
        assert_eq!(Unit::parse_or_given("k\u{1b}n"), None);
        assert_eq!(Unit::parse_or_given("a]b"), None);
        // 16 bytes of multi-byte text are kept whole
        assert_eq!(Unit::parse_or_given("°C/ms²µ").unwrap().symbol(), "°C/ms²µ");
    }

    #[test]
    fn every_symbol_parses_back_to_itself() {
        for u in Unit::ALL {
            assert_eq!(Unit::parse(u.symbol()), Some(u), "{u}");
        }
    }

    #[test]
    fn defaults_by_name() {
        assert_eq!(default_unit_for("acc_bow"), Some(Unit::MPerS2));
        assert_eq!(default_unit_for("p_bag"), Some(Unit::Pa));
        assert_eq!(default_unit_for("panel_angle"), Some(Unit::Rad));
        assert_eq!(default_unit_for("wave"), Some(Unit::M));
        assert_eq!(default_unit_for("rpm"), None);
    }

    #[test]
    fn spectrum_units() {
        use Quantity::*;
        assert_eq!(spectrum_unit(Pressure, Pressure, true), "Pa^2/Hz");
        assert_eq!(
            spectrum_unit(Acceleration, Acceleration, true),
            "(m/s^2)^2/Hz"
        );
        assert_eq!(spectrum_unit(Pressure, Acceleration, false), "Pa*(m/s^2)");
    }
}

/// `x` rounded to 7 significant digits and printed in its shortest form (`0.11`, not
/// `0.10999999999999943`), for messages.
pub fn short(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    format!("{x:.6e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |v| v.to_string())
}

#[cfg(test)]
mod short_tests {
    #[test]
    fn short_numbers() {
        assert_eq!(super::short(0.10999999999999943), "0.11");
        assert_eq!(super::short(100.0), "100");
        assert_eq!(super::short(1.5e-9), "0.0000000015");
    }
}
