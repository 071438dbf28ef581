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
    let out_abs = std::path::absolute(&opts.out).unwrap_or_else(|_| opts.out.clone());
    for dir in &opts.parts {
        if std::path::absolute(dir).is_ok_and(|d| d == out_abs) {
            return Err(Error::Usage(format!(
                "{}: the merged report cannot replace one of its parts; choose another --out",
                dir.display()
            )));
        }
    }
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
    let mut trials = Vec::with_capacity(n);
    for i in 0..n {
        let rec = match slot[i] {
            Some((p, pos)) => {
                let rec = parts[p].records[pos].clone();
                let from = opts.parts[p].join(&rec.page);
                if from.is_dir() {
                    copy_tree(&from, &tmp.path().join(&rec.page))?;
                }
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
        if p.manifest.sha256 != p0.manifest.sha256
            || part.manifest_trials != parts[0].manifest_trials
        {
            return Err(differ(
                "their manifests",
                &format!("{} SHA-256 {:.12}…", p0.manifest.path, p0.manifest.sha256),
                &format!("{} SHA-256 {:.12}…", p.manifest.path, p.manifest.sha256),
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

/// Copies the folder `from` (files and folders only, as a report holds) to `to`.
fn copy_tree(from: &Path, to: &Path) -> Result<(), Error> {
    let err = |p: &Path, e: std::io::Error| crate::atomic::WriteError::new(p, e);
    std::fs::create_dir_all(to).map_err(|e| err(to, e))?;
    for entry in std::fs::read_dir(from).map_err(|e| err(from, e))? {
        let entry = entry.map_err(|e| err(from, e))?;
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        let kind = entry.file_type().map_err(|e| err(&src, e))?;
        if kind.is_dir() {
            copy_tree(&src, &dst)?;
        } else if kind.is_file() {
            std::fs::copy(&src, &dst).map_err(|e| err(&dst, e))?;
        }
    }
    Ok(())
}
