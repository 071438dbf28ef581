//! Shares of a manifest for partial reports (`report --shard K/N`, or a list of trials from
//! Python's Dask front end), and the part file a partial report leaves for `report --merge`.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use crate::ingest::Manifest;
use crate::report::{InputFile, Provenance, Report, TrialRecord};

use super::super::Error;

/// The file of a partial report that `--merge` reads: its provenance and trial records.
pub const PART_FILE: &str = "part.cbor";

/// The layout of [`Part`]; a part of another layout is refused, not misread.
const PART_FORMAT: u32 = 2;

/// `K/N`: the K-th of N shares of a manifest (1 ≤ K ≤ N). Trial i of the manifest (0-based, in
/// manifest order) is in share (i mod N) + 1: round robin rather than N runs of consecutive
/// trials, so that a manifest listed by date (where record lengths, and so run times, drift
/// with the date) gives N shares of about equal work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which share, 1-based.
    pub k: usize,
    /// Of how many.
    pub n: usize,
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("expected K/N with 1 <= K <= N (e.g. 2/3), got '{s}'");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// Which trials of the manifest a report run processes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Share {
    /// Every trial: a whole report.
    #[default]
    All,
    /// A [`Shard`] of them: a partial report.
    Shard(Shard),
    /// These trials (0-based manifest indices): a partial report.
    Trials(Vec<usize>),
}

impl Share {
    /// The manifest indices of the share's trials, in manifest order.
    pub fn pick(&self, manifest: &Manifest) -> Result<Vec<usize>, Error> {
        let n = manifest.trials.len();
        match self {
            Share::All => Ok((0..n).collect()),
            Share::Shard(s) => Ok((0..n).filter(|i| i % s.n == s.k - 1).collect()),
            Share::Trials(list) => {
                let mut picked = list.clone();
                picked.sort_unstable();
                if let Some(&i) = picked.iter().find(|&&i| i >= n) {
                    return Err(Error::Usage(format!(
                        "{}: trial index {i} is outside the manifest's {n} trials (0..{})",
                        manifest.path.display(),
                        n.saturating_sub(1)
                    )));
                }
                if let Some(w) = picked.windows(2).find(|w| w[0] == w[1]) {
                    return Err(Error::Usage(format!(
                        "{}: trial index {} is asked for twice",
                        manifest.path.display(),
                        w[0]
                    )));
                }
                Ok(picked)
            }
        }
    }

    /// How the report's provenance names the share (none for the whole manifest).
    pub fn label(&self, manifest: &Manifest) -> Option<String> {
        match self {
            Share::All => None,
            Share::Shard(s) => Some(format!("shard {s}")),
            Share::Trials(list) => {
                let names: Vec<&str> = list
                    .iter()
                    .filter_map(|&i| manifest.trials.get(i).map(|e| e.name.as_str()))
                    .collect();
                Some(format!("trials {}", crate::text::first_five(&names)))
            }
        }
    }
}

/// What a partial report leaves for `--merge`, in CBOR: the records exactly as the run made
/// them. CBOR rather than JSON because the records hold numbers JSON cannot (a standard error
/// that is NaN or infinite), and every f64 must come back bit for bit, so that a merged report
/// equals the whole one.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Part {
    /// [`PART_FORMAT`].
    pub format: u32,
    /// The partial report's provenance (manifest hash, settings, share, build).
    pub provenance: Provenance,
    /// The names of all the manifest's trials, in order.
    pub manifest_trials: Vec<String>,
    /// The manifest indices of the trials of this part, in the order of `records`.
    pub indices: Vec<usize>,
    /// The trials' records.
    pub records: Vec<TrialRecord>,
    /// Every file of the trials' pages: its path relative to the part (`page/file`, `/`
    /// separators), size and SHA-256. A merge copies these and only these, after checking
    /// each against what is there.
    pub files: Vec<InputFile>,
}

/// Appends the files under `dir/rel` (a page folder cobble just wrote; none when it has no
/// page), sorted, with their sizes and hashes.
fn list_files(dir: &Path, rel: &str, out: &mut Vec<InputFile>) -> Result<(), Error> {
    let at = dir.join(rel);
    let err = |e: std::io::Error| crate::atomic::WriteError::new(&at, e);
    let Ok(meta) = at.symlink_metadata() else {
        return Ok(());
    };
    if meta.is_file() {
        let mut f = InputFile::of(&at).map_err(err)?;
        f.path = rel.to_string();
        out.push(f);
    } else if meta.is_dir() {
        let mut names: Vec<String> = std::fs::read_dir(&at)
            .map_err(err)?
            .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect::<Result<_, _>>()
            .map_err(err)?;
        names.sort();
        for n in names {
            list_files(dir, &format!("{rel}/{n}"), out)?;
        }
    }
    Ok(())
}

/// Writes the part file of `report` (the trials `picked` of `manifest`) into `dir`.
pub(super) fn write_part(
    report: &Report,
    manifest: &Manifest,
    picked: &[usize],
    dir: &Path,
) -> Result<(), Error> {
    let mut files = Vec::new();
    for rec in &report.trials {
        list_files(dir, &rec.page, &mut files)?;
    }
    let part = Part {
        format: PART_FORMAT,
        provenance: report.provenance.clone(),
        manifest_trials: manifest.trials.iter().map(|e| e.name.clone()).collect(),
        indices: picked.to_vec(),
        records: report.trials.clone(),
        files,
    };
    crate::atomic::write_atomic(&dir.join(PART_FILE), |w| ciborium::into_writer(&part, w))?;
    Ok(())
}

/// What is wrong with a part file that does not decode, in words.
fn cbor_error(e: &ciborium::de::Error<std::io::Error>) -> String {
    use ciborium::de::Error as E;
    match e {
        E::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "it ends early (empty or truncated)".into()
        }
        E::Io(io) => format!("it cannot be read ({io})"),
        E::Syntax(at) => format!("byte {at} is not CBOR"),
        E::Semantic(at, what) => match at {
            Some(at) => format!("at byte {at}, {}", crate::text::quote_input(what)),
            None => crate::text::quote_input(what),
        },
        E::RecursionLimitExceeded => "it is nested deeper than a part file is".into(),
    }
}

/// Reads the part file of the partial report in `dir`.
pub fn read_part(dir: &Path) -> Result<Part, Error> {
    let path = dir.join(PART_FILE);
    let bad = |why: String| Error::Usage(format!("{}: {why}", path.display()));
    let file = std::fs::File::open(&path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            Error::Usage(format!(
                "{}: not a part of a report (no {PART_FILE}; parts are made by `cobble report --shard K/N`)",
                dir.display()
            ))
        } else {
            bad(format!("cannot read: {e}"))
        }
    })?;
    let part: Part = ciborium::from_reader(std::io::BufReader::new(file))
        .map_err(|e| bad(format!("not a readable part file: {}", cbor_error(&e))))?;
    if part.format != PART_FORMAT {
        return Err(bad(format!(
            "part format {} (this cobble reads format {PART_FORMAT}); merge with the cobble that made it",
            part.format
        )));
    }
    let n = part.manifest_trials.len();
    if part.indices.len() != part.records.len() || part.indices.iter().any(|&i| i >= n) {
        return Err(bad(format!(
            "inconsistent: {} indices for {} records of a {n}-trial manifest",
            part.indices.len(),
            part.records.len()
        )));
    }
    Ok(part)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { k: 2, n: 3 }));
        assert_eq!(" 1 / 1 ".parse::<Shard>(), Ok(Shard { k: 1, n: 1 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(Shard { k: 2, n: 3 }.to_string(), "2/3");
    }
}
