//! Figures (issue 5): the Chapter 2 catalogue's statements hold on the bundled trials as
//! catalogued; every entry renders a non-empty PNG and SVG; a missing channel skips a figure.

use crate::common;

use cobble::ingest::Manifest;
use cobble::plot::catalogue::chapter2;
use cobble::plot::chapter2::{chart, evaluate, TrialSpectra};
use predicates::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn manifest() -> Manifest {
    Manifest::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("trials/trials.toml")).unwrap()
}

#[test]
fn the_thesis_statements_hold_on_the_figure_data_as_catalogued() {
    let m = manifest();
    let mut cache: BTreeMap<&str, TrialSpectra> = BTreeMap::new();
    let entries = chapter2();
    assert_eq!(entries.len(), 26, "figures 2.3–2.28");
    let mut reproduced = 0;
    for e in &entries {
        let ts = cache
            .entry(e.trial)
            .or_insert_with(|| TrialSpectra::load(&m, e.trial).unwrap());
        assert!(
            !e.claims.is_empty(),
            "{}: every figure states something checkable",
            e.id
        );
        for (claim, expected) in &e.claims {
            let (holds, measured) = evaluate(e, claim, ts).unwrap();
            assert_eq!(holds, *expected, "{}: {claim:?}: {measured}", e.id);
            reproduced += usize::from(holds);
        }
    }
    assert!(reproduced >= 45, "{reproduced} statements reproduced");
    // The committed README lists every figure with what was measured.
    let readme = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("figures/README.md"),
    )
    .unwrap();
    for e in &entries {
        assert!(
            readme.contains(&format!("[{}]({}.png)", e.id, e.id)),
            "{} missing from figures/README.md",
            e.id
        );
    }
}

#[test]
fn every_catalogue_entry_renders_png_and_svg() {
    let m = manifest();
    let dir = tempfile::tempdir().unwrap();
    let mut cache: BTreeMap<&str, TrialSpectra> = BTreeMap::new();
    for e in chapter2() {
        let ts = cache
            .entry(e.trial)
            .or_insert_with(|| TrialSpectra::load(&m, e.trial).unwrap());
        let c = chart(&e, ts).unwrap();
        for ext in ["png", "svg"] {
            let p = dir.path().join(format!("{}.{ext}", e.id));
            cobble::plot::render(&c, &p).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert!(bytes.len() > 4_000, "{}.{ext}: {} bytes", e.id, bytes.len());
            if ext == "png" {
                assert_eq!(&bytes[1..4], b"PNG");
            } else {
                let text = String::from_utf8(bytes).unwrap();
                assert!(
                    text.contains("<svg") && text.contains("Frequency of encounter"),
                    "{}",
                    e.id
                );
                assert!(text.contains(&format!("Fig. {}", e.thesis)));
            }
        }
    }
}

#[test]
fn a_missing_channel_skips_its_figures_with_exit_3() {
    // A manifest whose bag trial lacks p_bag: figures 2.9, 2.12, 2.13 (and 2.16, 2.17 for the
    // zero-speed trial) are skipped, the others drawn.
    let dir = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("trials");
    let src = std::fs::read_to_string(root.join("trials.toml")).unwrap();
    let logs = root.join("logs");
    let text = src.replace("path = \"logs/", &format!("path = \"{}/", logs.display()));
    // strip p_bag from bag_45kn by pointing it at a copy without that column
    let t =
        cobble::ingest::read_trial(&logs.join("bag_45kn.parquet"), &Default::default()).unwrap();
    let keep: Vec<String> = t
        .channel_names()
        .iter()
        .filter(|n| **n != "p_bag")
        .map(|n| n.to_string())
        .collect();
    let no_bag = t.select(&keep).unwrap();
    let copy = dir.path().join("bag_45kn_no_bag.parquet");
    cobble::ingest::write_trial(&no_bag, &copy, &cobble::ingest::thesis_units).unwrap();
    let text = text.replace(
        &format!("{}/bag_45kn.parquet", logs.display()),
        &copy.display().to_string(),
    );
    let man = dir.path().join("trials.toml");
    std::fs::write(&man, text).unwrap();
    let out = dir.path().join("figs");
    common::cobble()
        .args(["figures", "chapter2", "--manifest"])
        .arg(&man)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(3)
        .stderr(predicate::str::contains(
            "skipped fig2_9: channel 'p_bag' not in trial 'bag_45kn'",
        ))
        .stderr(predicate::str::contains(
            "3 figure(s) skipped: fig2_9, fig2_12, fig2_13",
        ));
    assert!(out.join("fig2_8.png").exists() && !out.join("fig2_9.png").exists());
}

#[test]
fn overlay_draws_measured_and_model_for_each_channel() {
    let dir = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    common::cobble()
        .args(["figures", "overlay"])
        .arg(format!("{}/trials/trials.toml#bag_45kn", root.display()))
        .arg("--craft")
        .arg(root.join("trials/crafts/ses35_bag.toml"))
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    for ch in ["acc_bow", "p_aft", "p_bag"] {
        let svg = std::fs::read_to_string(dir.path().join(format!("overlay_{ch}.svg"))).unwrap();
        assert!(
            svg.contains("measured") && svg.contains("model") && svg.contains("χ²"),
            "{ch}"
        );
        assert!(
            std::fs::metadata(dir.path().join(format!("overlay_{ch}.png")))
                .unwrap()
                .len()
                > 10_000
        );
    }
}

/// The committed figures are what this build draws, byte for byte: `figures chapter2` on the
/// bundled manifest remakes every PNG and SVG in `figures/` (regenerate them with the command
/// in figures/README.md when a change moves them).
#[test]
fn the_committed_figures_reproduce_byte_for_byte() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    common::cobble()
        .args(["figures", "chapter2", "--manifest"])
        .arg(root.join("trials/trials.toml"))
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    let mut compared = 0;
    for e in chapter2() {
        for ext in ["png", "svg"] {
            let name = format!("{}.{ext}", e.id);
            let made = std::fs::read(dir.path().join(&name)).unwrap();
            let committed = std::fs::read(root.join("figures").join(&name)).unwrap();
            assert!(
                made == committed,
                "figures/{name} differs from what this build draws"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 52);
}
