//! Every command the README shows runs when pasted (issue #16): the fenced `sh` blocks are read
//! from README.md, continuation lines joined, and each `cobble …` line run by `sh` from the
//! repository root with the built binary first on PATH. `cargo …` lines (the build and this
//! very test run) are left out. Outputs go to `out/` (ignored by git) and `figures/` (whose
//! committed files the run must reproduce byte for byte).
//!
//! It takes about 6 minutes on 2 cores (`report --fit` over the bundled set alone about 2), so
//! it is left out of README's test command and `.ci/run` runs it in a stage of its own:
//! `cargo test --release --test cli readme -- --ignored`.

use std::path::Path;

fn readme_commands() -> Vec<String> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in text.lines() {
        if line.starts_with("```") {
            in_sh = !in_sh && line.trim() == "```sh";
            continue;
        }
        if !in_sh {
            continue;
        }
        let l = line.trim();
        if let Some(head) = l.strip_suffix('\\') {
            pending.push_str(head);
            pending.push(' ');
            continue;
        }
        pending.push_str(l);
        let cmd = std::mem::take(&mut pending);
        if !cmd.trim().is_empty() {
            out.push(cmd);
        }
    }
    out
}

#[test]
#[ignore = "about 6 min: .ci/run runs it in its own stage (cargo test --release --test cli readme -- --ignored)"]
fn every_readme_command_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bin = assert_cmd::cargo::cargo_bin("cobble");
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let cmds = readme_commands();
    assert!(cmds.len() >= 15, "{cmds:?}");
    let figures_before = std::fs::read(root.join("figures/fig2_10.png")).unwrap();
    let mut ran = 0;
    for c in &cmds {
        assert!(!c.contains(" [-"), "optional arguments written inline: {c}");
        if c.starts_with("cargo ") {
            continue;
        }
        assert!(
            c.starts_with("cobble "),
            "a README command that is not cobble's: {c}"
        );
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg(c)
            .current_dir(root)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "README command failed ({:?}): {c}\n{}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 13);
    assert_eq!(
        std::fs::read(root.join("figures/fig2_10.png")).unwrap(),
        figures_before,
        "the committed figures reproduce byte for byte"
    );
}
