//! Output targets that never destroy a user's files.
//!
//! Every command checks its `--out` before it computes anything:
//! - [`check_file`]: a file output has a known extension, its folder is (or can be made) a
//!   writable folder, it is not an existing folder, device, FIFO, socket or symbolic link, and it
//!   is not one of the command's inputs (same path, hard link or symbolic link);
//! - [`OutputFolder`]: a folder output (figures, fit results) may replace only files that cobble
//!   wrote there before, as listed in its marker [`FILES_MARKER`]; any other file of the same
//!   name is left alone and the command stops before computing;
//! - [`check_report_folder`] / [`replace_report_folder`]: a report folder is replaced as a whole,
//!   and only when everything in it is listed in its marker [`REPORT_MARKER`].
//!
//! The errors are [`OutputError`]: bad usage, exit code 2.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::atomic::{check_replaceable, parent_of, write_atomic, WriteError};

/// Marker of a report folder: the files (relative paths, one a line) that cobble wrote there.
pub const REPORT_MARKER: &str = ".cobble-report";
/// Marker of a figures or fit folder: the files cobble wrote there, one a line.
pub const FILES_MARKER: &str = ".cobble-files";

/// An output target cobble refuses, with the reason and the fix.
#[derive(Debug, thiserror::Error)]
#[error("{}: {detail}", path.display())]
pub struct OutputError {
    /// The target.
    pub path: PathBuf,
    /// What is wrong.
    pub detail: String,
}

fn refuse(path: &Path, detail: impl Into<String>) -> OutputError {
    OutputError {
        path: path.to_path_buf(),
        detail: detail.into(),
    }
}

impl From<WriteError> for OutputError {
    fn from(e: WriteError) -> OutputError {
        OutputError {
            path: e.path,
            detail: e.detail,
        }
    }
}

/// Whether `a` and `b` are the same file (same device and inode, so hard and symbolic links
/// count; elsewhere, the same canonical path).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => {
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                x.dev() == y.dev() && x.ino() == y.ino()
            }
            #[cfg(not(unix))]
            {
                let _ = (x, y);
                a.canonicalize().ok() == b.canonicalize().ok()
            }
        }
        _ => false,
    }
}

/// Refuses `out` when it is one of `inputs`.
fn check_not_input(out: &Path, inputs: &[PathBuf]) -> Result<(), OutputError> {
    if let Some(i) = inputs.iter().find(|i| same_file(out, i)) {
        return Err(refuse(
            out,
            format!(
                "is an input of this command ({}); choose another --out",
                i.display()
            ),
        ));
    }
    Ok(())
}

/// Checks that files can be made in `dir` or in the folder that would hold it: the nearest
/// existing ancestor is a folder and a file can be created there.
fn check_writable_folder(target: &Path, dir: &Path) -> Result<(), OutputError> {
    let mut d = dir.to_path_buf();
    loop {
        match d.symlink_metadata() {
            Ok(_) => break,
            Err(_) => match d.parent() {
                Some(p) if !p.as_os_str().is_empty() => d = p.to_path_buf(),
                _ => {
                    d = PathBuf::from(".");
                    break;
                }
            },
        }
    }
    if !d.is_dir() {
        return Err(refuse(
            target,
            format!("{} is not a folder; cannot write there", d.display()),
        ));
    }
    tempfile::tempfile_in(&d)
        .map_err(|e| refuse(target, format!("cannot write in {}: {e}", d.display())))?;
    Ok(())
}

/// Checks a file output before any computation: extension one of `extensions` (lower case,
/// without the dot), not an existing non-regular file, not an input, a writable folder.
pub fn check_file(out: &Path, extensions: &[&str], inputs: &[PathBuf]) -> Result<(), OutputError> {
    check_replaceable(out)?;
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        return Err(refuse(
            out,
            format!("unknown output format; expected {}", list.join(", ")),
        ));
    }
    check_not_input(out, inputs)?;
    check_writable_folder(out, &parent_of(out))
}

/// Reads a marker file: the relative paths it lists.
fn read_marker(path: &Path) -> Option<BTreeSet<String>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(
        text.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(str::to_string)
            .collect(),
    )
}

fn write_marker(path: &Path, what: &str, files: &BTreeSet<String>) -> Result<(), WriteError> {
    write_atomic(path, |w| {
        use std::io::Write;
        writeln!(
            w,
            "# {what} written by cobble {}; cobble replaces only the files listed here",
            env!("CARGO_PKG_VERSION")
        )?;
        for f in files {
            writeln!(w, "{f}")?;
        }
        Ok::<(), std::io::Error>(())
    })
}

/// A folder that a command writes files into (figures, fit results). It may replace only files
/// cobble wrote there before (listed in [`FILES_MARKER`]); it never deletes anything.
#[derive(Debug)]
pub struct OutputFolder {
    dir: PathBuf,
    /// Files cobble made here, before and during this run.
    listed: BTreeSet<String>,
    inputs: Vec<PathBuf>,
}

impl OutputFolder {
    /// Checks `dir` (not an existing file, symbolic link or device; writable) and reads its
    /// marker. Nothing is created yet.
    pub fn open(dir: &Path, inputs: &[PathBuf]) -> Result<OutputFolder, OutputError> {
        if let Ok(m) = dir.symlink_metadata() {
            if m.file_type().is_symlink() && !dir.is_dir() {
                return Err(refuse(
                    dir,
                    "is a symbolic link to something that is not a folder",
                ));
            }
            if !dir.is_dir() {
                return Err(refuse(
                    dir,
                    "exists and is not a folder; --out names a folder here",
                ));
            }
        }
        check_writable_folder(dir, dir)?;
        Ok(OutputFolder {
            dir: dir.to_path_buf(),
            listed: read_marker(&dir.join(FILES_MARKER)).unwrap_or_default(),
            inputs: inputs.to_vec(),
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Checks, before computing, that the files `names` may be written: each is absent, or a
    /// regular file cobble wrote here before, and none is an input.
    pub fn check(&self, names: &[String]) -> Result<(), OutputError> {
        for n in names {
            self.check_one(n)?;
        }
        Ok(())
    }

    fn check_one(&self, name: &str) -> Result<PathBuf, OutputError> {
        let p = self.dir.join(name);
        check_replaceable(&p)?;
        check_not_input(&p, &self.inputs)?;
        if p.exists() && !self.listed.contains(name) {
            return Err(refuse(
                &p,
                format!(
                    "exists and was not written by cobble (not listed in {}); move it or choose another --out",
                    self.dir.join(FILES_MARKER).display()
                ),
            ));
        }
        Ok(p)
    }

    /// The path to write file `name` at, after the same checks; the name is recorded for the
    /// marker.
    pub fn file(&mut self, name: &str) -> Result<PathBuf, OutputError> {
        let p = self.check_one(name)?;
        std::fs::create_dir_all(&self.dir).map_err(|e| refuse(&self.dir, e.to_string()))?;
        if self.listed.insert(name.to_string()) {
            // record before writing, so that an interrupted run leaves a listed file
            self.save()?;
        }
        Ok(p)
    }

    /// Writes the marker.
    pub fn save(&self) -> Result<(), OutputError> {
        write_marker(&self.dir.join(FILES_MARKER), "files", &self.listed)?;
        Ok(())
    }
}

/// Every file below `dir`, as paths relative to it with `/` separators; folders only as the
/// files they hold (an empty folder is listed as `name/`).
fn tree(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut out = Vec::new();
    let mut stack = vec![(dir.to_path_buf(), String::new())];
    while let Some((d, rel)) = stack.pop() {
        let mut any = false;
        for e in std::fs::read_dir(&d)? {
            let e = e?;
            any = true;
            let name = e.file_name().to_string_lossy().into_owned();
            let r = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            let ft = e.file_type()?;
            if ft.is_dir() {
                stack.push((e.path(), r));
            } else {
                out.push(r);
            }
        }
        if !any && !rel.is_empty() {
            out.push(format!("{rel}/"));
        }
    }
    out.sort();
    Ok(out)
}

/// Checks that `out` may be replaced by a new report: absent, an empty folder, or a folder
/// holding nothing but the files its [`REPORT_MARKER`] lists (an earlier cobble report).
/// Anything else is refused with what is there. Returns the files to delete after the new
/// report is in place.
pub fn check_report_folder(out: &Path) -> Result<Vec<String>, OutputError> {
    let Ok(meta) = out.symlink_metadata() else {
        return Ok(Vec::new());
    };
    if meta.file_type().is_symlink() {
        return Err(refuse(
            out,
            "is a symbolic link; give the folder itself, or another --out",
        ));
    }
    if !meta.is_dir() {
        return Err(refuse(
            out,
            "exists and is not a folder; choose another --out",
        ));
    }
    let files = tree(out).map_err(|e| refuse(out, format!("cannot list: {e}")))?;
    if files.is_empty() {
        return Ok(Vec::new());
    }
    let Some(listed) = read_marker(&out.join(REPORT_MARKER)) else {
        return Err(refuse(
            out,
            format!(
                "exists, is not empty and is not a cobble report (no {REPORT_MARKER} marker; it holds {}); choose another --out",
                sample(&files)
            ),
        ));
    };
    let foreign: Vec<String> = files
        .iter()
        .filter(|f| f.as_str() != REPORT_MARKER && !listed.contains(f.as_str()))
        .cloned()
        .collect();
    if !foreign.is_empty() {
        return Err(refuse(
            out,
            format!(
                "is a cobble report but also holds {} file(s) cobble did not write ({}); move them or choose another --out",
                foreign.len(),
                sample(&foreign)
            ),
        ));
    }
    Ok(files)
}

fn sample(files: &[String]) -> String {
    let mut s: Vec<&str> = files.iter().take(5).map(String::as_str).collect();
    if files.len() > 5 {
        s.push("…");
    }
    s.join(", ")
}

/// Writes the marker of a finished report folder `dir`: every file in it.
pub fn mark_report_folder(dir: &Path) -> Result<(), WriteError> {
    let files: BTreeSet<String> = tree(dir)
        .map_err(|e| WriteError::new(dir, e))?
        .into_iter()
        .filter(|f| f != REPORT_MARKER)
        .collect();
    write_marker(&dir.join(REPORT_MARKER), "report", &files)
}

/// Moves the finished report `new` to `out`. An earlier report there (checked by
/// [`check_report_folder`], which returned `old_files`) is moved aside first, and once the new
/// one is in place only its listed files are deleted, then the folders they leave empty.
pub fn replace_report_folder(
    new: &Path,
    out: &Path,
    old_files: &[String],
) -> Result<(), WriteError> {
    if !out.exists() {
        return std::fs::rename(new, out).map_err(|e| WriteError::new(out, e));
    }
    // re-check: the folder may have changed while the report was computed
    let now = check_report_folder(out).map_err(|e| WriteError::new(out, e.detail))?;
    if now
        .iter()
        .any(|f| !old_files.contains(f) && f != REPORT_MARKER)
    {
        return Err(WriteError::new(
            out,
            "changed while the report was made; the new report is not moved in",
        ));
    }
    let aside = new.with_extension("old");
    std::fs::rename(out, &aside).map_err(|e| WriteError::new(out, e))?;
    if let Err(e) = std::fs::rename(new, out) {
        let _ = std::fs::rename(&aside, out);
        return Err(WriteError::new(out, e));
    }
    for f in &now {
        let p = aside.join(f.trim_end_matches('/'));
        if f.ends_with('/') {
            let _ = std::fs::remove_dir(&p);
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
    remove_empty_dirs(&aside);
    Ok(())
}

/// Removes `dir` and the folders below it that are empty (never a file).
fn remove_empty_dirs(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                remove_empty_dirs(&e.path());
            }
        }
    }
    let _ = std::fs::remove_dir(dir);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_targets() {
        let d = tempfile::tempdir().unwrap();
        let input = d.path().join("log.csv");
        std::fs::write(&input, "t,a\n0,1\n").unwrap();
        let ins = vec![input.clone()];
        let e = check_file(&input, &["csv"], &ins).unwrap_err();
        assert!(e.detail.contains("is an input"), "{e}");
        let e = check_file(&d.path().join("x.json"), &["csv", "parquet"], &ins).unwrap_err();
        assert!(e.detail.contains("expected .csv, .parquet"), "{e}");
        assert!(check_file(&d.path().join("new/o.csv"), &["csv"], &ins).is_ok());
        let e = check_file(&input.join("o.csv"), &["csv"], &ins).unwrap_err();
        assert!(e.detail.contains("not a folder"), "{e}");
        #[cfg(unix)]
        {
            let hard = d.path().join("hard.csv");
            std::fs::hard_link(&input, &hard).unwrap();
            let e = check_file(&hard, &["csv"], &ins).unwrap_err();
            assert!(e.detail.contains("is an input"), "{e}");
            let e = check_file(Path::new("/proc/x.csv"), &["csv"], &[]);
            assert!(e.is_err());
        }
    }

    #[test]
    fn folders_replace_only_their_own_files() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("thesis.tex"), "mine").unwrap();
        let mut f = OutputFolder::open(d.path(), &[]).unwrap();
        assert!(f.check(&["README.md".into()]).is_ok());
        std::fs::write(f.file("README.md").unwrap(), "cobble").unwrap();
        let f = OutputFolder::open(d.path(), &[]).unwrap();
        assert!(f.check(&["README.md".into()]).is_ok(), "written by cobble");
        let e = f.check(&["thesis.tex".into()]).unwrap_err();
        assert!(e.detail.contains("not written by cobble"), "{e}");
    }

    #[test]
    fn report_folders() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("r");
        assert!(check_report_folder(&out).unwrap().is_empty());
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("report.json"), "{}").unwrap();
        std::fs::write(out.join("thesis.tex"), "x").unwrap();
        let e = check_report_folder(&out).unwrap_err();
        assert!(e.detail.contains("not a cobble report"), "{e}");
        std::fs::remove_file(out.join("thesis.tex")).unwrap();
        mark_report_folder(&out).unwrap();
        assert_eq!(
            check_report_folder(&out).unwrap(),
            vec![REPORT_MARKER.to_string(), "report.json".into()]
        );
        std::fs::create_dir(out.join("a")).unwrap();
        std::fs::write(out.join("a/user.txt"), "x").unwrap();
        let e = check_report_folder(&out).unwrap_err();
        assert!(e.detail.contains("a/user.txt"), "{e}");
    }
}
