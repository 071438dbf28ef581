//! Shared by the reader targets: the input written to a file of the format's extension (the
//! readers open paths, as the commands do), then read as a trial. The contract checked: the
//! reader returns a trial or a typed error whose message is one line; it never panics (a
//! panic aborts the fuzzer, which records the input), and libFuzzer's -rss_limit_mb and
//! -timeout catch unbounded allocation and hangs.
//!
//! The test suite includes this file (tests/formats/fuzz_seeds.rs) and runs every seed of
//! `fuzz/run.sh` through these same functions, so the contract is checked on every commit
//! without a second, instrumented build.

#![allow(dead_code)] // each target uses a part

use std::io::Write;
use std::path::PathBuf;

/// A per-process scratch file with extension `ext` (in /dev/shm when there is one).
pub fn scratch(ext: &str) -> PathBuf {
    let dir = if std::path::Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    dir.join(format!("cobble-fuzz-{}.{ext}", std::process::id()))
}

/// libFuzzer's hook aborts on every panic; a panic of a third-party decoder that cobble catches
/// (`cobble::catch_foreign`, the Parquet reader) is an ordinary bad-input error, so the hook is
/// wrapped to let those unwind. Any other panic still aborts (and is a finding).
fn let_foreign_panics_unwind() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let fuzzer_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !cobble::foreign_panic_expected() {
                fuzzer_hook(info);
            }
        }));
    });
}

/// Writes `data` to the scratch file and reads it as a trial (time column, or 100 Hz).
pub fn read_as(ext: &str, data: &[u8]) {
    let_foreign_panics_unwind();
    let path = scratch(ext);
    {
        let mut f = std::fs::File::create(&path).expect("scratch file");
        f.write_all(data).expect("scratch write");
    }
    let options = cobble::ingest::IngestOptions {
        fs_hz: Some(100.0),
        ..Default::default()
    };
    match cobble::ingest::read_trial(&path, &options) {
        Ok(trial) => {
            for c in &trial.channels {
                assert!(
                    c.samples.iter().all(|v| v.is_finite()),
                    "non-finite sample kept"
                );
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "multi-line error: {msg}");
        }
    }
}

/// The manifest target: a manifest whose logs do not exist must be an error naming them, one
/// line, never a panic.
pub fn manifest(data: &[u8]) {
    let path = scratch("toml");
    std::fs::write(&path, data).expect("scratch write");
    if let Err(e) = cobble::ingest::Manifest::load(&path) {
        assert!(!e.to_string().contains('\n'), "multi-line error: {e}");
    }
}

/// The craft target: a craft file that passes the parser's physical checks must build a model
/// and find its mean state or fail with a model error, never panic.
pub fn craft(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match cobble::craft::Craft::parse(text, std::path::Path::new("fuzz.toml")) {
        Ok(craft) => {
            let cond = cobble::model::Condition::of_craft(&craft);
            let model = cobble::model::Model::new(&craft, &cond);
            // a bounded check: the mean state only (the full iteration is the model's tests')
            let _ = model.linearisation_at([0.05, 0.05]);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
}
