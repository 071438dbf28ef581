//! The binary run as a child under a hang guard, with its peak RSS (wait4): the checks every
//! hostile input gets (issue 34): the exit code, one line on stderr for a refusal, no raw
//! control character on stdout or stderr, peak RSS under 256 MB.

#![allow(dead_code)] // each test binary uses a part

use std::io::Read;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The guard: a run longer than this is a hang.
const GUARD: Duration = Duration::from_secs(60);
/// The most a run may take [KiB of peak RSS].
const MAX_RSS_KIB: i64 = 256 * 1024;

pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
    pub rss_kib: i64,
}

/// Runs cobble with `args`, killed after [`GUARD`]: its exit code (minus the signal when one
/// ended it), output and peak RSS. The child is reaped by `wait4` (for its rusage), not by
/// `Child::wait`.
#[allow(clippy::zombie_processes)]
pub fn run(args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cobble"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = r.read_to_end(&mut b);
            b
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let done = Arc::new(AtomicBool::new(false));
    let guard = {
        let done = done.clone();
        std::thread::spawn(move || {
            let start = Instant::now();
            while !done.load(Ordering::SeqCst) {
                if start.elapsed() > GUARD {
                    // SAFETY: signalling our own child, which wait4 has not reaped yet
                    unsafe { libc::kill(pid, libc::SIGKILL) };
                    return true;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            false
        })
    };
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value for wait4 to fill
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: pid is our child; status and usage are valid for writes
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    done.store(true, Ordering::SeqCst);
    assert_eq!(r, pid, "wait4 failed");
    assert!(
        !guard.join().unwrap(),
        "cobble {args:?} ran past the {GUARD:?} hang guard"
    );
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -libc::WTERMSIG(status)
    };
    Run {
        code,
        stdout: String::from_utf8_lossy(&out.join().unwrap()).into_owned(),
        stderr: String::from_utf8_lossy(&err.join().unwrap()).into_owned(),
        rss_kib: usage.ru_maxrss,
    }
}

/// Runs `args` and asserts the exit code and the rules every run keeps: one line on stderr for
/// a refusal (exit 2), no raw control character on either stream, a peak RSS under 256 MB.
pub fn check(args: &[&str], code: i32) -> Run {
    let r = run(args);
    let what = format!("cobble {args:?}");
    assert_eq!(
        r.code, code,
        "{what}: exit {} (stderr: {})",
        r.code, r.stderr
    );
    if code == 2 {
        assert_eq!(r.stderr.lines().count(), 1, "{what}: {}", r.stderr);
    }
    for (name, s) in [("stdout", &r.stdout), ("stderr", &r.stderr)] {
        assert!(
            !s.chars().any(|c| c.is_control() && c != '\n'),
            "{what}: a raw control character on {name}: {s:?}"
        );
    }
    assert!(
        r.rss_kib > 1024 && r.rss_kib < MAX_RSS_KIB,
        "{what}: peak RSS {} MiB",
        r.rss_kib / 1024
    );
    r
}
