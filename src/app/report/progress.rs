//! Progress of a report run: a bar on a terminal, one line per trial otherwise.

use std::io::{IsTerminal, Write as _};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::report::TrialRecord;

/// A progress bar on a terminal, plain lines otherwise, or nothing when `quiet`.
pub(super) struct Progress {
    bar: Option<indicatif::ProgressBar>,
    done: AtomicUsize,
    total: usize,
    quiet: bool,
}

impl Progress {
    pub(super) fn new(total: usize, quiet: bool) -> Progress {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} trials, {elapsed} elapsed, ETA {eta} {msg}",
            ) {
                b.set_style(style);
            }
            b
        });
        Progress {
            bar,
            done: AtomicUsize::new(0),
            total,
            quiet,
        }
    }

    pub(super) fn done(&self, r: &TrialRecord) {
        let k = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => {
                b.set_message(r.name.clone());
                b.inc(1);
            }
            // a closed stderr (`cobble report … 2>&1 | head`) stops the progress lines, not
            // the report
            None => {
                let _ = writeln!(
                    std::io::stderr(),
                    "[{k}/{}] {}: {} ({:.1} s)",
                    self.total,
                    r.name,
                    r.error
                        .as_deref()
                        .map_or_else(|| r.status(), |e| format!("FAILED: {e}")),
                    r.elapsed_s
                );
            }
        }
    }

    pub(super) fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
