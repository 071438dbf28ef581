//! `cobble report --merge DIR… --out DIR`: one report from the partial reports of one manifest
//! (`--shard K/N` on several machines, or the tasks of a Dask run). The merged report is the
//! report of the whole manifest: the same records in manifest order, the same summary, and —
//! for calibrated reports — the leave-one-out column, which needs every trial's fit and so is
//! made here.

use std::path::{Path, PathBuf};

use crate::ingest::Manifest;
use crate::report::{InputFile, MergedPart, Provenance, Report, TrialRecord};

use super::share::{read_part, Part, Share};
use super::{effective_jobs, finish, loo, pool, unique_pages, write_report};
use super::{ReportOptions, ReportOutcome};
use crate::app::Error;

/// What `cobble report --merge` is asked to do.
#[derive(Debug, Clone)]
pub struct MergeOptions {
    /// The partial reports' folders.
    pub parts: Vec<PathBuf>,
    /// The merged report's folder (replaced as a whole at the end).
    pub out: PathBuf,
    /// Parallel jobs for the leave-one-out predictions (0: one per core).
    pub jobs: usize,
    /// The command line, for the provenance.
    pub command: String,
    /// Trials (manifest index, why) that no part holds because their task failed outside
    /// cobble (a Dask task that exhausted its retries): recorded as failed trials. Any other
    /// trial missing from the parts is an error.
    pub lost: Vec<(usize, String)>,
}

/// Merges the parts into one report.
pub fn merge(opts: &MergeOptions) -> Result<ReportOutcome, Error> {
    if opts.parts.is_empty() {
        return Err(Error::Usage(
            "--merge needs at least one part folder".into(),
        ));
    }
    check_out_apart_from_parts(&opts.out, &opts.parts)?;
    let parts: Vec<Part> = opts
        .parts
        .iter()
        .map(|d| read_part(d))
        .collect::<Result<_, _>>()?;
    check_same_report(&opts.parts, &parts)?;
    let names = parts[0].manifest_trials.clone();
    let n = names.len();
    // where each trial's record is: (part, position in it)
    let mut slot: Vec<Option<(usize, usize)>> = vec![None; n];
    for (p, part) in parts.iter().enumerate() {
        for (pos, &i) in part.indices.iter().enumerate() {
            if let Some((q, _)) = slot[i] {
                return Err(Error::Usage(format!(
                    "trial '{}' is in two parts, {} and {}: each trial must be in one part",
                    names[i],
                    opts.parts[q].display(),
                    opts.parts[p].display()
                )));
            }
            slot[i] = Some((p, pos));
        }
    }
    let lost = |i: usize| opts.lost.iter().find(|l| l.0 == i).map(|l| l.1.clone());
    let missing: Vec<&str> = (0..n)
        .filter(|&i| slot[i].is_none() && lost(i).is_none())
        .map(|i| names[i].as_str())
        .collect();
    if !missing.is_empty() {
        return Err(Error::Usage(format!(
            "{} of the manifest's {n} trials are in no part: {} (is a part's folder left out?)",
            missing.len(),
            crate::text::first_five(&missing)
        )));
    }
    let first = &parts[0].provenance;
    let mut settings = first.settings.clone();
    settings.command = opts.command.clone();
    settings.jobs = effective_jobs(opts.jobs, n);
    settings.share = None;
    let mut provenance = Provenance::new(first.manifest.clone(), settings);
    // a calibrated report's leave-one-out is made here: refuse before anything is copied when
    // it cannot be (the manifest moved or changed, another build)
    let loo_manifest = if provenance.settings.fit {
        if (&provenance.cobble_version, &provenance.git_commit)
            != (&first.cobble_version, &first.git_commit)
        {
            return Err(Error::Usage(format!(
                "the parts were made by cobble {} ({}) and this is {} ({}): the leave-one-out predictions made here would not be the parts' model; merge with the cobble that made them",
                first.cobble_version,
                first.git_commit.as_deref().unwrap_or("commit unknown"),
                provenance.cobble_version,
                provenance.git_commit.as_deref().unwrap_or("commit unknown")
            )));
        }
        Some(manifest_of(first)?)
    } else {
        None
    };
    let old_files = crate::output::check_report_folder(&opts.out)?;
    let tmp = crate::atomic::temp_dir_beside(&opts.out)?;
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let pages = unique_pages(&name_refs);
    // a part's records are data: each must be the manifest's trial at its index, on the page
    // the manifest's names give it (a plain folder name of that part), before anything is copied
    for (p, part) in parts.iter().enumerate() {
        for (pos, &i) in part.indices.iter().enumerate() {
            check_record(&opts.parts[p], &part.records[pos], &names[i], &pages[i])?;
        }
    }
    let mut trials = Vec::with_capacity(n);
    for i in 0..n {
        let rec = match slot[i] {
            Some((p, pos)) => {
                let rec = parts[p].records[pos].clone();
                copy_page(&opts.parts[p], &parts[p], &pages[i], tmp.path())?;
                rec
            }
            None => {
                let mut rec = TrialRecord::new(&names[i], &pages[i]);
                rec.error = lost(i);
                rec
            }
        };
        trials.push(rec);
    }
    if let Some(manifest) = loo_manifest {
        let s = &provenance.settings;
        let ropts = ReportOptions {
            manifest: manifest.path.clone(),
            out: opts.out.clone(),
            craft: s.craft.as_ref().map(PathBuf::from),
            fit: true,
            free: s.free.clone(),
            jobs: s.jobs,
            command: opts.command.clone(),
            share: Share::All,
            quiet: true,
            // the parts' channel selection beyond the manifest's is not recorded
            select: Default::default(),
            estimator: s.estimator.clone(),
        };
        pool(s.jobs)?.install(|| loo::leave_one_out(&manifest, &mut trials, &ropts));
    }
    // the numbers are the parts': their build, not the merging one
    provenance.cobble_version = first.cobble_version.clone();
    provenance.git_commit = first.git_commit.clone();
    provenance.merged_from = opts
        .parts
        .iter()
        .zip(&parts)
        .map(|(dir, p)| MergedPart {
            folder: dir.display().to_string(),
            share: p.provenance.settings.share.clone().unwrap_or_default(),
            command: p.provenance.settings.command.clone(),
            trials: p.records.len(),
        })
        .collect();
    let report = Report { provenance, trials };
    write_report(&report, tmp.path())?;
    finish(tmp, &opts.out, &old_files, &report)
}

/// Refuses an `--out` that is one of the parts, holds one, or lies inside one, with the paths
/// resolved (`parts/../P1` is `P1`, a symbolic link is its target) before they are compared.
fn check_out_apart_from_parts(out: &Path, parts: &[PathBuf]) -> Result<(), Error> {
    let out_real = resolved(out);
    for dir in parts {
        let part = resolved(dir);
        let why = if part == out_real {
            "the merged report cannot replace one of its parts"
        } else if part.starts_with(&out_real) {
            "the merged report's folder holds one of its parts, which replacing it would remove"
        } else if out_real.starts_with(&part) {
            "the merged report cannot be written inside one of its parts"
        } else {
            continue;
        };
        return Err(Error::Usage(format!(
            "{} (--out {}): {why}; choose another --out",
            dir.display(),
            out.display()
        )));
    }
    Ok(())
}

/// `path` made absolute with every symbolic link and `.`/`..` resolved, as far as it exists: the
/// longest existing ancestor canonicalised, the rest (not yet made) appended as written.
fn resolved(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(real) = cur.canonicalize() {
            let mut p = real;
            for c in rest.iter().rev() {
                p.push(c);
            }
            return p;
        }
        match (cur.parent(), cur.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                cur = parent;
            }
            _ => return abs,
        }
    }
}

/// Checks that a part's record is the manifest's trial `name` on its page `page`: a part file
/// edited by hand (indices reordered, a page that is an absolute path, `../x` or a link out of
/// the part) is refused before anything is copied.
fn check_record(dir: &Path, rec: &TrialRecord, name: &str, page: &str) -> Result<(), Error> {
    let bad = |why: String| {
        Error::Usage(format!(
            "{}: {why}; the part was changed after `cobble report --shard` wrote it",
            dir.join(super::share::PART_FILE).display()
        ))
    };
    if rec.name != name {
        return Err(bad(format!(
            "the record of manifest trial '{}' is named '{}'",
            crate::text::escape_controls(name),
            crate::text::escape_controls(&rec.name)
        )));
    }
    if rec.page != page {
        return Err(bad(format!(
            "trial '{}' has the page '{}', not its folder '{}'",
            crate::text::escape_controls(name),
            crate::text::escape_controls(&rec.page),
            crate::text::escape_controls(page)
        )));
    }
    let from = dir.join(page);
    if from
        .symlink_metadata()
        .is_ok_and(|m| m.file_type().is_symlink())
    {
        return Err(bad(format!(
            "trial '{}': its page folder {} is a symbolic link; a part's pages are its own folders",
            crate::text::escape_controls(name),
            from.display()
        )));
    }
    Ok(())
}

/// Two hex digests shown where they differ: the first 12 digits when those differ, else the
/// digits around the first difference (`…3fa9c1…`).
fn distinguishing(a: &str, b: &str) -> (String, String) {
    let first = a
        .chars()
        .zip(b.chars())
        .position(|(x, y)| x != y)
        .unwrap_or(0);
    if first < 12 {
        return (format!("{:.12}…", a), format!("{:.12}…", b));
    }
    let cut = |s: &str| {
        let part: String = s.chars().skip(first - 4).take(12).collect();
        format!("…{part}…")
    };
    (cut(a), cut(b))
}

/// Refuses parts that are not shares of one report: another manifest (by its hash), another
/// cobble build, or other analysis settings.
fn check_same_report(dirs: &[PathBuf], parts: &[Part]) -> Result<(), Error> {
    let (d0, p0) = (&dirs[0], &parts[0].provenance);
    for (d, part) in dirs.iter().zip(parts).skip(1) {
        let p = &part.provenance;
        let differ = |what: &str, a: &str, b: &str| {
            Error::Usage(format!(
                "{} and {} are not parts of one report: {what} differ ({a} and {b})",
                d0.display(),
                d.display()
            ))
        };
        if p.manifest.sha256 != p0.manifest.sha256 {
            let (a, b) = distinguishing(&p0.manifest.sha256, &p.manifest.sha256);
            let esc = crate::text::escape_controls;
            return Err(differ(
                "their manifests",
                &format!("{} SHA-256 {a}", esc(&p0.manifest.path)),
                &format!("{} SHA-256 {b}", esc(&p.manifest.path)),
            ));
        }
        if part.manifest_trials != parts[0].manifest_trials {
            return Err(differ(
                "their manifests' trial lists",
                &format!("{} trials", parts[0].manifest_trials.len()),
                &format!(
                    "{} trials, under the same manifest SHA-256: a part was edited",
                    part.manifest_trials.len()
                ),
            ));
        }
        if (&p.cobble_version, &p.git_commit) != (&p0.cobble_version, &p0.git_commit) {
            let build = |p: &Provenance| {
                format!(
                    "cobble {} {}",
                    p.cobble_version,
                    p.git_commit.as_deref().unwrap_or("(commit unknown)")
                )
            };
            return Err(differ("the cobble builds", &build(p0), &build(p)));
        }
        if !p.settings.same_analysis(&p0.settings) {
            return Err(differ(
                "the analysis settings (fit, free parameters, craft, bands)",
                &p0.settings.command,
                &p.settings.command,
            ));
        }
    }
    Ok(())
}

/// The manifest the parts were made from, for the leave-one-out predictions (which re-read
/// the logs): at the path the parts recorded, unchanged.
fn manifest_of(p: &Provenance) -> Result<Manifest, Error> {
    let path = Path::new(&p.manifest.path);
    let now = InputFile::of(path).map_err(|e| {
        Error::Usage(format!(
            "{}: the manifest of the parts cannot be read ({e}); the leave-one-out predictions of a calibrated report re-read its logs, so merge where the parts' paths resolve",
            path.display()
        ))
    })?;
    if now.sha256 != p.manifest.sha256 {
        return Err(Error::Usage(format!(
            "{}: the manifest changed since the parts were made (SHA-256 {:.12}…, the parts' {:.12}…)",
            path.display(),
            now.sha256,
            p.manifest.sha256
        )));
    }
    Ok(Manifest::load(path)?)
}

/// Copies the files of trial page `page` that part `part` (in `dir`) lists to `to`, each
/// checked first: a plain file (not a link) of the size and SHA-256 the part recorded.
fn copy_page(dir: &Path, part: &Part, page: &str, to: &Path) -> Result<(), Error> {
    let bad = |why: String| {
        Error::Usage(format!(
            "{}: {why}; the part was changed after `cobble report --shard` wrote it",
            dir.join(super::share::PART_FILE).display()
        ))
    };
    let prefix = format!("{page}/");
    for f in part.files.iter().filter(|f| f.path.starts_with(&prefix)) {
        let rel = Path::new(&f.path);
        if !rel
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)))
        {
            return Err(bad(format!(
                "it lists the file '{}', not a plain path inside its page",
                crate::text::escape_controls(&f.path)
            )));
        }
        let src = dir.join(rel);
        let meta = src.symlink_metadata();
        if !meta.as_ref().is_ok_and(|m| m.is_file()) {
            return Err(bad(format!(
                "{} is missing or not a plain file",
                crate::text::escape_controls(&src.display().to_string())
            )));
        }
        let now = InputFile::of(&src).map_err(|e| crate::atomic::WriteError::new(&src, e))?;
        if (now.bytes, &now.sha256) != (f.bytes, &f.sha256) {
            return Err(bad(format!(
                "{} has {} bytes (SHA-256 {:.12}…), the part recorded {} bytes ({:.12}…)",
                crate::text::escape_controls(&src.display().to_string()),
                now.bytes,
                now.sha256,
                f.bytes,
                f.sha256
            )));
        }
        let dst = to.join(rel);
        let err = |p: &Path, e: std::io::Error| crate::atomic::WriteError::new(p, e);
        if let Some(parent) = dst.parent() {
            std::fs::create_dir_all(parent).map_err(|e| err(parent, e))?;
        }
        std::fs::copy(&src, &dst).map_err(|e| err(&dst, e))?;
    }
    Ok(())
}
