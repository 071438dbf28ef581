//! The trial manifest (`trials/trials.toml`): a directory of logs made self-describing.
//!
//! ```toml
//! [defaults]                       # optional, for every entry
//! prefilter = { order = 4, cutoff_hz = 40.0 }
//!
//! [[trial]]
//! name = "bag_45kn"                # what `MANIFEST.toml#bag_45kn` selects
//! path = "bag_45kn.parquet"        # relative to the manifest's folder
//! craft = "ses35_bag"
//! seal_type = "bag"
//! speed_kn = 45.0
//! heading_deg = 0.0
//! hs_m = 0.35
//! p0_mmwc = 470.0                  # or p0_pa
//! date = "1992-06"
//! notes = "synthetic stand-in"
//! [trial.channels.p_aft]
//! unit = "mmWc"
//! x_m = -12.0
//! ```
//! Unknown keys are errors; `[trial.extra]` (strings) and `[trial.truth]` (any TOML) are kept for
//! later stages (the synthetic trials record their true parameters there).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::error::IngestError;
use super::meta::ChannelInfo;
use super::{read_trial, IngestOptions, Selection};
use crate::trial::{Metadata, PrefilterSpec, SealType, Trial};
use crate::units::{Unit, PA_PER_MMWC};

/// A channel's entry in the manifest.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ManifestChannel {
    /// Unit of the logged values (`mmWc`, `g`, …).
    pub unit: Option<String>,
    /// Sensor position from the cushion centre, positive forward [m].
    pub x_m: Option<f64>,
    /// Analog prefilter.
    pub prefilter: Option<PrefilterSpec>,
}

/// Settings shared by every entry.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ManifestDefaults {
    /// Prefilter for channels that give none.
    pub prefilter: Option<PrefilterSpec>,
    /// Channel information shared by all entries.
    #[serde(default)]
    pub channels: BTreeMap<String, ManifestChannel>,
    /// Channels every trial leaves out (a name a log lacks is ignored).
    #[serde(default)]
    pub exclude: Vec<String>,
    /// Channel names in the logs → names cobble uses (`"Dev1/ai0" = "p_aft"`).
    #[serde(default)]
    pub rename: BTreeMap<String, String>,
    /// Craft identifier of every trial that names none.
    pub craft: Option<String>,
    /// Craft file of every trial that names none, relative to the manifest's folder.
    pub craft_file: Option<PathBuf>,
    /// `bag` or `panel`.
    pub seal_type: Option<String>,
    /// Speed [kn].
    pub speed_kn: Option<f64>,
    /// Heading [deg].
    pub heading_deg: Option<f64>,
    /// Significant wave height [m].
    pub hs_m: Option<f64>,
    /// Mean cushion pressure [Pa].
    pub p0_pa: Option<f64>,
    /// Mean cushion pressure [mmWc].
    pub p0_mmwc: Option<f64>,
    /// Date, as written.
    pub date: Option<String>,
    /// Notes.
    pub notes: Option<String>,
    /// Sample rate for logs without a time column [Hz].
    pub fs_hz: Option<f64>,
    /// The group of every TDMS or MDF4 log (ignored for the formats without groups).
    pub group: Option<String>,
    /// Free-form string metadata.
    #[serde(default)]
    pub extra: BTreeMap<String, String>,
}

/// One trial in the manifest.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ManifestEntry {
    /// Unique name.
    pub name: String,
    /// Log file, relative to the manifest's folder.
    pub path: PathBuf,
    /// Craft identifier.
    pub craft: Option<String>,
    /// Craft file for the model stages, relative to the manifest's folder.
    pub craft_file: Option<PathBuf>,
    /// `bag` or `panel`.
    pub seal_type: Option<String>,
    /// Speed [kn].
    pub speed_kn: Option<f64>,
    /// Heading [deg], 0 = head seas.
    pub heading_deg: Option<f64>,
    /// Estimated significant wave height [m].
    pub hs_m: Option<f64>,
    /// Mean cushion pressure [Pa].
    pub p0_pa: Option<f64>,
    /// Mean cushion pressure [mmWc].
    pub p0_mmwc: Option<f64>,
    /// Date, as written.
    pub date: Option<String>,
    /// Free-text notes on the trial (shown on its report page).
    pub notes: Option<String>,
    /// Sample rate for logs without a time column [Hz].
    pub fs_hz: Option<f64>,
    /// The group to read from a TDMS or MDF4 log with several.
    pub group: Option<String>,
    /// Prefilter for every channel of this trial.
    pub prefilter: Option<PrefilterSpec>,
    /// Channel units, positions, prefilters.
    #[serde(default)]
    pub channels: BTreeMap<String, ManifestChannel>,
    /// Channels this trial leaves out (beside `[defaults]`' `exclude`).
    #[serde(default)]
    pub exclude: Vec<String>,
    /// Channel names in the log → names cobble uses (over `[defaults]`' `rename`).
    #[serde(default)]
    pub rename: BTreeMap<String, String>,
    /// Free-form string metadata.
    #[serde(default)]
    pub extra: BTreeMap<String, String>,
    /// True model parameters of a synthetic trial (any TOML), for scoring fits.
    pub truth: Option<toml::Table>,
}

/// A parsed manifest.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Where the manifest was read from (set by [`Manifest::load`]).
    #[serde(skip)]
    pub path: PathBuf,
    /// Shared settings.
    #[serde(default)]
    pub defaults: ManifestDefaults,
    /// The trials.
    #[serde(default, rename = "trial")]
    pub trials: Vec<ManifestEntry>,
}

/// The trial keys `[defaults]` and an entry share, borrowed from either: checked and turned
/// into metadata by one piece of code.
struct TrialKeys<'a> {
    craft: &'a Option<String>,
    seal_type: &'a Option<String>,
    speed_kn: Option<f64>,
    heading_deg: Option<f64>,
    hs_m: Option<f64>,
    p0_pa: Option<f64>,
    p0_mmwc: Option<f64>,
    date: &'a Option<String>,
    notes: &'a Option<String>,
    fs_hz: Option<f64>,
    extra: &'a BTreeMap<String, String>,
}

macro_rules! trial_keys {
    ($t:expr) => {
        TrialKeys {
            craft: &$t.craft,
            seal_type: &$t.seal_type,
            speed_kn: $t.speed_kn,
            heading_deg: $t.heading_deg,
            hs_m: $t.hs_m,
            p0_pa: $t.p0_pa,
            p0_mmwc: $t.p0_mmwc,
            date: &$t.date,
            notes: &$t.notes,
            fs_hz: $t.fs_hz,
            extra: &$t.extra,
        }
    };
}

impl TrialKeys<'_> {
    /// The numbers in range, the seal type known, one mean pressure; `whose` names them in the
    /// message (`[defaults]`, `trial 'bag_45kn'`).
    fn check(&self, whose: &str) -> Result<(), String> {
        let numbers = [
            ("speed_kn", self.speed_kn),
            ("heading_deg", self.heading_deg),
            ("hs_m", self.hs_m),
            ("p0_pa", self.p0_pa),
            ("p0_mmwc", self.p0_mmwc),
            ("fs_hz", self.fs_hz),
        ];
        for (key, x) in numbers {
            if let Some(x) = x {
                super::meta::check_range(key, x)
                    .map_err(|expected| format!("{whose}: {key} = {x}: expected {expected}"))?;
            }
        }
        if let Some(s) = self.seal_type {
            SealType::parse(s)
                .ok_or_else(|| format!("{whose}: seal_type '{s}': expected bag or panel"))?;
        }
        if self.p0_pa.is_some() && self.p0_mmwc.is_some() {
            return Err(format!("{whose}: give p0_pa or p0_mmwc, not both"));
        }
        Ok(())
    }

    /// The metadata these keys give, under trial name `name`.
    fn metadata(&self, name: Option<String>) -> Metadata {
        Metadata {
            name,
            craft: self.craft.clone(),
            seal_type: self.seal_type.as_deref().and_then(SealType::parse),
            speed_kn: self.speed_kn,
            heading_deg: self.heading_deg,
            hs_m: self.hs_m,
            p0_pa: self.p0_pa.or(self.p0_mmwc.map(|p| p * PA_PER_MMWC)),
            date: self.date.clone(),
            notes: self.notes.clone(),
            extra: self.extra.clone(),
        }
    }
}

impl Manifest {
    /// Reads and checks a manifest: names unique, units and seal types known.
    pub fn load(path: &Path) -> Result<Manifest, IngestError> {
        let text = std::fs::read_to_string(path).map_err(|e| IngestError::io(path, e))?;
        let mut m: Manifest = toml::from_str(&text).map_err(|e| IngestError::Manifest {
            path: path.to_path_buf(),
            detail: crate::text::toml_error(&text, &e),
        })?;
        m.path = path.to_path_buf();
        let bad = |detail: String| IngestError::Manifest {
            path: path.to_path_buf(),
            detail,
        };
        trial_keys!(m.defaults).check("[defaults]").map_err(bad)?;
        let mut names = std::collections::HashSet::new();
        for t in &m.trials {
            if t.name.trim().is_empty() || t.name.chars().any(char::is_control) {
                return Err(bad(format!(
                    "trial name {:?}: expected a non-empty name without control characters",
                    t.name
                )));
            }
            trial_keys!(t)
                .check(&format!("trial '{}'", t.name))
                .map_err(bad)?;
            for (ch, c) in t.channels.iter().chain(&m.defaults.channels) {
                if let Some(x) = c.x_m.filter(|x| !x.is_finite()) {
                    return Err(bad(format!(
                        "trial '{}', channel '{ch}': x_m = {x}: expected a finite position in m",
                        t.name
                    )));
                }
            }
            if !names.insert(t.name.as_str()) {
                return Err(bad(format!("trial name '{}' appears twice", t.name)));
            }
            for (ch, c) in t.channels.iter().chain(&m.defaults.channels) {
                if let Some(u) = &c.unit {
                    Unit::parse_or_given(u).ok_or_else(|| {
                        bad(format!(
                            "trial '{}', channel '{ch}': unknown unit '{u}'; expected one of {}",
                            t.name,
                            Unit::accepted_list()
                        ))
                    })?;
                }
            }
        }
        Ok(m)
    }

    /// The folder relative paths are resolved against.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }

    /// The entry called `name`.
    pub fn entry(&self, name: &str) -> Result<&ManifestEntry, IngestError> {
        self.trials
            .iter()
            .find(|t| t.name == name)
            .ok_or_else(|| IngestError::NoSuchEntry {
                path: self.path.clone(),
                name: name.into(),
                available: self.names().join(", "),
            })
    }

    /// The only entry, or an error listing them.
    pub fn single_entry(&self) -> Result<&ManifestEntry, IngestError> {
        match self.trials.as_slice() {
            [one] => Ok(one),
            _ => Err(IngestError::Manifest {
                path: self.path.clone(),
                detail: format!(
                    "{} trials; name one as {}#NAME (entries: {})",
                    self.trials.len(),
                    self.path.display(),
                    self.names().join(", ")
                ),
            }),
        }
    }

    /// Entry names in order.
    pub fn names(&self) -> Vec<&str> {
        self.trials.iter().map(|t| t.name.as_str()).collect()
    }

    /// The craft file of an entry (its own, else `[defaults]`'), resolved against the
    /// manifest's folder.
    pub fn craft_file(&self, entry: &ManifestEntry) -> Option<PathBuf> {
        entry
            .craft_file
            .as_ref()
            .or(self.defaults.craft_file.as_ref())
            .map(|c| self.dir().join(c))
    }

    /// The log path of an entry, resolved against the manifest's folder.
    pub fn log_path(&self, entry: &ManifestEntry) -> PathBuf {
        self.dir().join(&entry.path)
    }

    /// The ingest options an entry implies (units, positions, prefilters, metadata).
    pub fn options(&self, entry: &ManifestEntry, fs_hz: Option<f64>) -> IngestOptions {
        let mut channels = BTreeMap::new();
        for (name, c) in self.defaults.channels.iter().chain(&entry.channels) {
            let info: &mut ChannelInfo = channels.entry(name.clone()).or_default();
            if let Some(u) = c.unit.as_deref().and_then(Unit::parse_or_given) {
                info.unit = Some(u);
            }
            if c.x_m.is_some() {
                info.x_m = c.x_m;
            }
            if c.prefilter.is_some() {
                info.prefilter = c.prefilter;
            }
        }
        let d = &self.defaults;
        // [defaults] come under the log's own metadata (the entry's over both)
        let defaults = trial_keys!(d).metadata(None);
        let has_groups = matches!(
            super::Format::of(&entry.path),
            Ok(super::Format::Tdms | super::Format::Mdf4)
        );
        let metadata = trial_keys!(entry).metadata(Some(entry.name.clone()));
        IngestOptions {
            fs_hz: fs_hz.or(entry.fs_hz).or(d.fs_hz),
            channels,
            metadata: Some(metadata),
            metadata_defaults: Some(defaults),
            prefilter: entry.prefilter.or(self.defaults.prefilter),
            // a default group applies to the logs that have groups; an entry's is its own
            group: entry
                .group
                .clone()
                .or_else(|| d.group.clone().filter(|_| has_groups)),
            gaps: Default::default(),
            select: Selection {
                keep: Vec::new(),
                exclude: self.defaults.exclude.clone(),
                rename: self.defaults.rename.clone().into_iter().collect(),
            }
            .then(&Selection {
                keep: Vec::new(),
                exclude: entry.exclude.clone(),
                rename: entry.rename.clone().into_iter().collect(),
            }),
        }
    }

    /// Reads the trial of entry `name`.
    pub fn load_trial(&self, name: &str, fs_hz: Option<f64>) -> Result<Trial, IngestError> {
        let entry = self.entry(name)?;
        read_trial(&self.log_path(entry), &self.options(entry, fs_hz))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Manifest, IngestError> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trials.toml");
        std::fs::write(&p, text).unwrap();
        Manifest::load(&p)
    }

    #[test]
    fn entries_and_options() {
        let m = parse(
            r#"
[defaults]
prefilter = { order = 4, cutoff_hz = 40.0 }
[[trial]]
name = "a"
path = "a.csv"
seal_type = "bag"
p0_mmwc = 470.0
[trial.channels.p_aft]
unit = "mmWc"
x_m = -12.0
"#,
        )
        .unwrap();
        let e = m.entry("a").unwrap();
        let o = m.options(e, None);
        assert_eq!(o.channels["p_aft"].unit, Some(Unit::MmWc));
        assert_eq!(o.channels["p_aft"].x_m, Some(-12.0));
        assert_eq!(o.prefilter, Some(PrefilterSpec::THESIS));
        let md = o.metadata.unwrap();
        assert!((md.p0_pa.unwrap() - 4609.1255).abs() < 1e-9);
        assert_eq!(md.seal_type, Some(SealType::Bag));
        let err = m.entry("b").unwrap_err().to_string();
        assert!(err.ends_with("no trial named 'b'; entries: a"), "{err}");
    }

    #[test]
    fn unknown_keys_and_units_are_errors() {
        let e = parse("[[trial]]\nname='a'\npath='a.csv'\nspeed=4\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `speed`"), "{e}");
        let e = parse("[[trial]]\nname='a'\npath='a.csv'\n[trial.channels.p_aft]\nunit='[kPa]'\n")
            .unwrap_err();
        assert!(e.to_string().contains("unknown unit '[kPa]'"), "{e}");
        let e = parse("[[trial]]\nname='a'\npath='a.csv'\n[[trial]]\nname='a'\npath='b.csv'\n")
            .unwrap_err();
        assert!(e.to_string().contains("appears twice"), "{e}");
    }
}
