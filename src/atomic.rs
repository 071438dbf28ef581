//! No half-written output, and nothing left behind.
//!
//! Every file cobble writes goes to a temporary file in the target's folder first and is renamed
//! over the target only when complete ([`write_atomic`], [`temp_beside`]); a report is built in a
//! temporary folder ([`temp_dir_beside`]). Temporaries are registered while they live, so that
//! [`remove_registered`] (called from the SIGINT/SIGTERM handler the CLI installs) removes them
//! when the run is interrupted.
//!
//! A temporary's name carries the process id that made it, `.cobble-<pid>-XXXXXX<suffix>`, and
//! a temporary folder holds a marker file [`TEMP_DIR_MARKER`]. When cobble makes a temporary in
//! a folder it first removes that folder's stale temporaries of its own: those whose process is
//! gone and that are older than the current run. Nothing else is ever matched: no broad
//! pattern, no other folder.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// An output file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot write: {detail}", path.display())]
pub struct WriteError {
    /// The target.
    pub path: PathBuf,
    /// What failed.
    pub detail: String,
}

impl WriteError {
    /// A [`WriteError`] for `path` from anything displayable (an I/O error, a message).
    pub fn new(path: &Path, detail: impl std::fmt::Display) -> WriteError {
        WriteError {
            path: path.to_path_buf(),
            detail: detail.to_string(),
        }
    }
}

/// The marker file inside every temporary folder cobble makes.
pub const TEMP_DIR_MARKER: &str = ".cobble-temp";

/// Temporaries alive in this process, removed by [`remove_registered`] on a signal.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(p: &Path) {
    if let Ok(mut v) = LIVE.lock() {
        v.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut v) = LIVE.lock() {
        v.retain(|q| q != p);
    }
}

/// Removes every temporary file and folder this process has alive. Called from the signal
/// handler just before the process exits; safe to call at any time.
pub fn remove_registered() {
    remove_registered_where(|_| true);
}

fn remove_registered_where(pred: impl Fn(&Path) -> bool) {
    let paths: Vec<PathBuf> = match LIVE.lock() {
        Ok(mut v) => {
            let (hit, keep) = std::mem::take(&mut *v).into_iter().partition(|p| pred(p));
            *v = keep;
            hit
        }
        Err(_) => return,
    };
    for p in paths {
        if p.is_dir() {
            let _ = std::fs::remove_dir_all(&p);
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// Installs a SIGINT/SIGTERM/SIGHUP handler that removes this process's temporaries and exits
/// with 130 (the shell's code for an interrupted command). Called once by the CLI; a second
/// call (or a host that has its own handler) is ignored.
pub fn install_signal_cleanup() {
    let _ = run_start();
    let _ = ctrlc::set_handler(|| {
        remove_registered();
        let _ = writeln!(
            std::io::stderr(),
            "cobble: interrupted; temporary files removed"
        );
        std::process::exit(130);
    });
}

/// When this process started (the age limit of stale temporaries).
fn run_start() -> std::time::SystemTime {
    static START: std::sync::OnceLock<std::time::SystemTime> = std::sync::OnceLock::new();
    *START.get_or_init(std::time::SystemTime::now)
}

/// The process id in a cobble temporary's name `.cobble-<pid>-…` or `.cobble-report-<pid>-…`.
fn temp_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(".cobble-")?;
    let rest = rest.strip_prefix("report-").unwrap_or(rest);
    let (pid, tail) = rest.split_once('-')?;
    (!tail.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
        .then(|| pid.parse().ok())
        .flatten()
}

/// Whether process `pid` is running (Linux: its /proc entry). Elsewhere every process counts
/// as running, so nothing is removed.
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes the stale cobble temporaries directly in `dir`: named `.cobble-<pid>-…` (a folder
/// also holding [`TEMP_DIR_MARKER`]), their process gone, last modified before this run began.
/// Returns how many were removed.
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let start = run_start();
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temp_pid) else {
            continue;
        };
        let Ok(meta) = e.path().symlink_metadata() else {
            continue;
        };
        let old = meta.modified().is_ok_and(|m| m < start);
        if !old || alive(pid) {
            continue;
        }
        let ok = if meta.is_dir() {
            e.path().join(TEMP_DIR_MARKER).is_file() && std::fs::remove_dir_all(e.path()).is_ok()
        } else if meta.is_file() {
            std::fs::remove_file(e.path()).is_ok()
        } else {
            false
        };
        removed += usize::from(ok);
    }
    removed
}

/// The folder of `path` (`.` for a bare file name).
pub fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A temporary file beside its target, removed when dropped (or on a signal) unless persisted.
pub struct TempFile {
    inner: Option<tempfile::NamedTempFile>,
}

impl TempFile {
    /// The open file.
    pub fn as_file(&self) -> &std::fs::File {
        self.inner.as_ref().expect("live temporary").as_file()
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        self.inner.as_ref().expect("live temporary").path()
    }

    /// A second handle on the file.
    pub fn reopen(&self) -> std::io::Result<std::fs::File> {
        self.inner.as_ref().expect("live temporary").reopen()
    }

    /// Renames the file over `target` (readable permissions, synced first).
    pub fn persist(mut self, target: &Path) -> Result<(), WriteError> {
        let tmp = self.inner.take().expect("live temporary");
        make_readable(tmp.as_file());
        tmp.as_file()
            .sync_all()
            .map_err(|e| WriteError::new(target, e))?;
        let p = tmp.path().to_path_buf();
        let r = tmp.persist(target).map(|_| ()).map_err(|e| {
            let _ = std::fs::remove_file(&p);
            WriteError::new(target, e.error)
        });
        unregister(&p);
        r
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if let Some(t) = self.inner.take() {
            let p = t.path().to_path_buf();
            drop(t);
            unregister(&p);
        }
    }
}

/// Writes `path` atomically: `fill` writes into a temporary file beside it, which replaces
/// `path` only if `fill` succeeds. On failure the previous file (if any) is untouched and the
/// temporary file is removed. A `path` that exists and is not a regular file (a folder, a
/// device, a FIFO, a symbolic link) is never replaced.
pub fn write_atomic<F, E>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut BufWriter<&std::fs::File>) -> Result<(), E>,
    E: std::fmt::Display,
{
    let tmp = temp_beside(path, ".tmp")?;
    {
        let mut w = BufWriter::new(tmp.as_file());
        fill(&mut w).map_err(|e| WriteError::new(path, e))?;
        w.flush().map_err(|e| WriteError::new(path, e))?;
    }
    tmp.persist(path)
}

/// Refuses a target that exists and is not a regular file: it would be replaced by a rename.
pub fn check_replaceable(path: &Path) -> Result<(), WriteError> {
    match path.symlink_metadata() {
        Err(_) => Ok(()),
        Ok(m) if m.file_type().is_symlink() => Err(WriteError::new(
            path,
            "is a symbolic link; cobble replaces only regular files (give the link's target, or another path)",
        )),
        Ok(m) if m.is_dir() => Err(WriteError::new(path, "is a folder; expected a file")),
        Ok(m) if !m.is_file() => Err(WriteError::new(
            path,
            "is not a regular file (a device, FIFO or socket); cobble will not replace it",
        )),
        Ok(_) => Ok(()),
    }
}

/// A new temporary file in the folder of `path` (created if needed), named
/// `.cobble-<pid>-*suffix`, to be renamed over `path` once complete (a rename within one folder
/// is atomic). Stale temporaries of earlier, interrupted runs in that folder are removed first.
pub fn temp_beside(path: &Path, suffix: &str) -> Result<TempFile, WriteError> {
    check_replaceable(path)?;
    let dir = parent_of(path);
    std::fs::create_dir_all(&dir).map_err(|e| WriteError::new(path, e))?;
    remove_stale_temporaries(&dir);
    let t = tempfile::Builder::new()
        .prefix(&format!(".cobble-{}-", std::process::id()))
        .suffix(suffix)
        .tempfile_in(&dir)
        .map_err(|e| WriteError::new(path, e))?;
    register(t.path());
    Ok(TempFile { inner: Some(t) })
}

/// A temporary folder beside `path`, `.cobble-report-<pid>-*`, holding [`TEMP_DIR_MARKER`].
pub struct TempDir {
    path: Option<PathBuf>,
}

impl TempDir {
    /// Its path.
    pub fn path(&self) -> &Path {
        self.path.as_deref().expect("live temporary folder")
    }

    /// Keeps the folder (its marker removed) and returns its path: the caller renames it.
    pub fn keep(mut self) -> PathBuf {
        let p = self.path.take().expect("live temporary folder");
        let _ = std::fs::remove_file(p.join(TEMP_DIR_MARKER));
        make_dir_readable(&p);
        unregister(&p);
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            let _ = std::fs::remove_dir_all(&p);
            unregister(&p);
        }
    }
}

/// A new temporary folder beside `path` (see [`TempDir`]); stale ones are removed first.
pub fn temp_dir_beside(path: &Path) -> Result<TempDir, WriteError> {
    let dir = parent_of(path);
    std::fs::create_dir_all(&dir).map_err(|e| WriteError::new(&dir, e))?;
    remove_stale_temporaries(&dir);
    let t = tempfile::Builder::new()
        .prefix(&format!(".cobble-report-{}-", std::process::id()))
        .tempdir_in(&dir)
        .map_err(|e| WriteError::new(&dir, e))?;
    let p = t.keep();
    register(&p);
    let d = TempDir { path: Some(p) };
    std::fs::write(
        d.path().join(TEMP_DIR_MARKER),
        std::process::id().to_string(),
    )
    .map_err(|e| WriteError::new(d.path(), e))?;
    Ok(d)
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
        assert!(LIVE
            .lock()
            .unwrap()
            .iter()
            .all(|q| !q.starts_with(dir.path())));
    }

    #[test]
    fn non_regular_targets_are_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let e = write_atomic(&sub, |w| writeln!(w, "x")).unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(dir.path().join("real.csv"), &link).unwrap();
            let e = write_atomic(&link, |w| writeln!(w, "x")).unwrap_err();
            assert!(e.to_string().contains("symbolic link"), "{e}");
            assert!(link.symlink_metadata().unwrap().file_type().is_symlink());
        }
    }

    #[test]
    fn stale_temporaries_of_dead_processes_only() {
        let dir = tempfile::tempdir().unwrap();
        let _ = run_start();
        std::thread::sleep(std::time::Duration::from_millis(20));
        // pid 0 never names a user process; u32::MAX - 1 is above any pid_max.
        let dead = u32::MAX - 1;
        let stale = dir.path().join(format!(".cobble-{dead}-abc.tmp"));
        let stale_dir = dir.path().join(format!(".cobble-report-{dead}-abc"));
        let foreign_dir = dir.path().join(format!(".cobble-report-{dead}-xyz"));
        let mine = dir
            .path()
            .join(format!(".cobble-{}-abc.tmp", std::process::id()));
        let user = dir.path().join(".cobble-notes.txt");
        for p in [&stale, &mine, &user] {
            std::fs::write(p, "x").unwrap();
        }
        std::fs::create_dir(&stale_dir).unwrap();
        std::fs::write(stale_dir.join(TEMP_DIR_MARKER), "1").unwrap();
        std::fs::create_dir(&foreign_dir).unwrap();
        // everything made after this run began: nothing is old enough yet
        assert_eq!(remove_stale_temporaries(dir.path()), 0);
        let past = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
        for p in [&stale, &mine, &user] {
            std::fs::File::options()
                .write(true)
                .open(p)
                .unwrap()
                .set_modified(past)
                .unwrap();
        }
        for p in [&stale_dir, &foreign_dir] {
            std::fs::File::open(p).unwrap().set_modified(past).unwrap();
        }
        let expected = if cfg!(target_os = "linux") { 2 } else { 0 };
        assert_eq!(remove_stale_temporaries(dir.path()), expected);
        assert_eq!(stale.exists(), expected == 0);
        assert_eq!(stale_dir.exists(), expected == 0);
        assert!(mine.exists(), "this process's own temporary stays");
        assert!(
            user.exists(),
            "a user's file that merely starts with .cobble- stays"
        );
        assert!(foreign_dir.exists(), "a folder without the marker stays");
    }

    #[test]
    fn registered_temporaries_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let t = temp_beside(&dir.path().join("a.csv"), ".tmp").unwrap();
        let d = temp_dir_beside(&dir.path().join("rep")).unwrap();
        let (tp, dp) = (t.path().to_path_buf(), d.path().to_path_buf());
        assert!(tp.exists() && dp.join(TEMP_DIR_MARKER).exists());
        remove_registered_where(|p| p.starts_with(dir.path()));
        assert!(!tp.exists() && !dp.exists());
        drop((t, d));
    }
}
