//! The operating condition of a trial (speed, sea state) and where each value came from: the
//! command line, the trial's metadata, an estimate from the data, or the craft file's defaults.
//! Every output that shows a model at a trial's condition says which (fit.json, the terminal,
//! figure captions), so that a craft-file default is never mistaken for a measurement.

use std::fmt;

use crate::craft::{set_number, Craft};
use crate::trial::Metadata;

/// Where a condition's value came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Given on the command line (or by the caller).
    Option,
    /// The trial's metadata (log header, manifest entry).
    Trial,
    /// Estimated from the trial's auto-spectra (a fit of the sea state).
    Estimated,
    /// The craft file's `[operation]` / `[sea]` defaults: nobody measured it.
    CraftDefault,
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Source::Option => "command line",
            Source::Trial => "trial metadata",
            Source::Estimated => "estimated from the auto-spectra",
            Source::CraftDefault => "craft file default",
        })
    }
}

/// A condition's value and its source.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sourced {
    /// The value (kn, m or s, by the field that holds it).
    pub value: f64,
    /// Where it came from.
    pub source: Source,
    /// Its standard uncertainty when estimated (same unit), else none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub std_error: Option<f64>,
}

impl Sourced {
    fn pick(option: Option<f64>, trial: Option<f64>, default: f64) -> Sourced {
        let (value, source) = match (option, trial) {
            (Some(v), _) => (v, Source::Option),
            (None, Some(v)) => (v, Source::Trial),
            (None, None) => (default, Source::CraftDefault),
        };
        Sourced {
            value,
            source,
            std_error: None,
        }
    }
}

/// Values given by the caller, ahead of the trial's metadata.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// Speed [kn].
    pub speed_kn: Option<f64>,
    /// Significant wave height H_s [m].
    pub hs_m: Option<f64>,
    /// Peak period T_p [s].
    pub tp_s: Option<f64>,
}

/// The condition of a trial with the source of each value.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialCondition {
    /// Speed [kn].
    pub speed_kn: Sourced,
    /// Significant wave height H_s [m].
    pub hs_m: Sourced,
    /// Peak period T_p [s].
    pub tp_s: Sourced,
}

impl TrialCondition {
    /// The overrides first, then the trial's metadata (`speed_kn`, `hs_m`, `tp_s`), then the
    /// craft file.
    pub fn of(craft: &Craft, md: &Metadata, overrides: &Overrides) -> TrialCondition {
        let tp = md
            .extra
            .get("tp_s")
            .and_then(|v| v.trim().parse::<f64>().ok());
        TrialCondition {
            speed_kn: Sourced::pick(overrides.speed_kn, md.speed_kn, craft.operation.speed_kn),
            hs_m: Sourced::pick(overrides.hs_m, md.hs_m, craft.sea.hs),
            tp_s: Sourced::pick(overrides.tp_s, tp, craft.sea.tp),
        }
    }

    /// The craft with this condition written into `operation.speed_kn`, `sea.hs`, `sea.tp`;
    /// the error says which value the craft refuses and where it came from.
    pub fn apply(&self, craft: &Craft) -> Result<Craft, String> {
        let mut c = craft.clone();
        for (key, v) in [
            ("operation.speed_kn", self.speed_kn),
            ("sea.hs", self.hs_m),
            ("sea.tp", self.tp_s),
        ] {
            if v.source != Source::CraftDefault {
                c = set_number(&c, key, v.value).map_err(|e| {
                    format!(
                        "the condition {key} = {} ({}) does not fit the craft: {}",
                        v.value,
                        v.source,
                        e.trim_start_matches("<craft>: ")
                    )
                })?;
            }
        }
        Ok(c)
    }

    /// The conditions that are craft-file defaults, by name (empty when all were given).
    pub fn defaults_used(&self) -> Vec<&'static str> {
        [
            ("speed", self.speed_kn),
            ("Hs", self.hs_m),
            ("Tp", self.tp_s),
        ]
        .into_iter()
        .filter(|(_, v)| v.source == Source::CraftDefault)
        .map(|(n, _)| n)
        .collect()
    }
}

impl fmt::Display for TrialCondition {
    /// `speed 45 kn (trial metadata), Hs 0.35 m (craft file default), Tp 2.7 s (…)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let one = |f: &mut fmt::Formatter<'_>, name: &str, v: &Sourced, unit: &str| {
            write!(f, "{name} {}", crate::text::decimal(v.value, 4))?;
            if let Some(se) = v.std_error {
                write!(f, " ± {}", crate::text::decimal(se, 4))?;
            }
            write!(f, " {unit} ({})", v.source)
        };
        one(f, "speed", &self.speed_kn, "kn")?;
        f.write_str(", ")?;
        one(f, "Hs", &self.hs_m, "m")?;
        f.write_str(", ")?;
        one(f, "Tp", &self.tp_s, "s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn craft() -> Craft {
        Craft::load(std::path::Path::new("trials/crafts/ses35_bag.toml")).unwrap()
    }

    #[test]
    fn option_before_trial_before_craft() {
        let c = craft();
        let mut md = Metadata {
            speed_kn: Some(30.0),
            ..Metadata::default()
        };
        md.extra.insert("tp_s".into(), "2.0".into());
        let o = Overrides {
            tp_s: Some(3.0),
            ..Overrides::default()
        };
        let t = TrialCondition::of(&c, &md, &o);
        assert_eq!(t.speed_kn.source, Source::Trial);
        assert_eq!(t.speed_kn.value, 30.0);
        assert_eq!(t.hs_m.source, Source::CraftDefault);
        assert_eq!(t.hs_m.value, c.sea.hs);
        assert_eq!((t.tp_s.value, t.tp_s.source), (3.0, Source::Option));
        assert_eq!(t.defaults_used(), vec!["Hs"]);
        let applied = t.apply(&c).unwrap();
        assert_eq!(applied.operation.speed_kn, 30.0);
        assert_eq!(applied.sea.tp, 3.0);
        assert!(
            t.to_string().contains("Hs 0.35 m (craft file default)"),
            "{t}"
        );
    }

    #[test]
    fn a_refused_value_names_its_source() {
        let c = craft();
        let md = Metadata {
            hs_m: Some(-0.35),
            ..Metadata::default()
        };
        let e = TrialCondition::of(&c, &md, &Overrides::default())
            .apply(&c)
            .unwrap_err();
        assert!(e.contains("sea.hs = -0.35 (trial metadata)"), "{e}");
    }
}
