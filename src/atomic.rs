//! No half-written output: every file cobble writes goes to a temporary file in the target's
//! folder first and is renamed over the target only when complete.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// An output file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot write: {detail}", path.display())]
pub struct WriteError {
    /// The target.
    pub path: PathBuf,
    /// What failed.
    pub detail: String,
}

/// Writes `path` atomically: `fill` writes into a temporary file beside it, which replaces
/// `path` only if `fill` succeeds. On failure the previous file (if any) is untouched and the
/// temporary file is removed.
pub fn write_atomic<F, E>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut BufWriter<&std::fs::File>) -> Result<(), E>,
    E: std::fmt::Display,
{
    let err = |detail: String| WriteError {
        path: path.to_path_buf(),
        detail,
    };
    let tmp = temp_beside(path, ".tmp")?;
    {
        let mut w = BufWriter::new(tmp.as_file());
        fill(&mut w).map_err(|e| err(e.to_string()))?;
        w.flush().map_err(|e| err(e.to_string()))?;
    }
    make_readable(tmp.as_file());
    tmp.as_file().sync_all().map_err(|e| err(e.to_string()))?;
    tmp.persist(path).map_err(|e| err(e.error.to_string()))?;
    Ok(())
}

/// A new temporary file in the folder of `path` (created if needed), named `.cobble-*suffix`,
/// to be renamed over `path` once complete (a rename within one folder is atomic).
pub fn temp_beside(path: &Path, suffix: &str) -> Result<tempfile::NamedTempFile, WriteError> {
    let err = |e: std::io::Error| WriteError {
        path: path.to_path_buf(),
        detail: e.to_string(),
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(err)?;
    tempfile::Builder::new()
        .prefix(".cobble-")
        .suffix(suffix)
        .tempfile_in(&dir)
        .map_err(err)
}

/// Gives a temporary file the usual permissions of an output (rw-r--r--): temporary files are
/// created private, which an output renamed into place should not stay.
pub fn make_readable(file: &std::fs::File) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = file.set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    #[cfg(not(unix))]
    let _ = file;
}

/// Gives a temporary folder the usual permissions of an output folder (rwxr-xr-x).
pub fn make_dir_readable(dir: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755));
    }
    #[cfg(not(unix))]
    let _ = dir;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        write_atomic(&p, |w| writeln!(w, "good")).unwrap();
        let r = write_atomic(&p, |w| {
            writeln!(w, "half").unwrap();
            Err::<(), _>("disk full")
        });
        assert!(r
            .unwrap_err()
            .to_string()
            .ends_with("cannot write: disk full"));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "good\n");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "temporary file removed");
    }
}
