//! `cobble report --shard K/N` and `--merge` (issue 15): the parts of a report merged give the
//! report of the whole manifest (the same summary bytes, the same records, the leave-one-out
//! column of a calibrated report), the summary's Parquet dataset partitioned by craft, and the
//! parts that cannot make one report refused with what is wrong.

use crate::common;

use std::path::{Path, PathBuf};

/// `cobble report ARGS…`, asserted to exit with `code`; its stderr.
fn report(args: &[&str], code: i32) -> String {
    let a = common::cobble()
        .arg("report")
        .args(args)
        .assert()
        .code(code);
    String::from_utf8_lossy(&a.get_output().stderr).to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The trials of `report.json` without their wall times (which differ from run to run).
fn records(dir: &Path) -> serde_json::Value {
    let mut r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    for t in r["trials"].as_array_mut().unwrap() {
        t.as_object_mut().unwrap().remove("elapsed_s");
    }
    r["trials"].take()
}

/// Every file under `dir` (relative paths), sorted.
fn files(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().display().to_string());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// The `trial` column of a Parquet file.
fn trial_column(path: &Path) -> Vec<String> {
    use arrow_array::{Array, StringArray};
    let f = std::fs::File::open(path).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let mut out = Vec::new();
    for batch in reader {
        let batch = batch.unwrap();
        assert!(
            batch.schema().field_with_name("craft").is_err(),
            "{}: the partition column is in the folder name, not the file",
            path.display()
        );
        let col = batch.column_by_name("trial").unwrap();
        let col = col.as_any().downcast_ref::<StringArray>().unwrap();
        out.extend((0..col.len()).map(|i| col.value(i).to_string()));
    }
    out
}

/// A manifest of four bundled trials of three crafts plus a log that cannot be read.
fn mixed_manifest(dir: &Path) -> PathBuf {
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "time,p_aft\n0.00,1\n0.01,x\n").unwrap();
    let extra = format!(
        "\n[[trial]]\nname = \"broken\"\npath = \"{}\"\n",
        bad.display()
    );
    common::bundled_manifest(
        dir,
        &["bag_45kn", "bag_0kn_calm", "panel_45kn", "demo_two_mode"],
        &extra,
    )
}

#[test]
fn three_shards_merged_are_the_whole_report() {
    let dir = tempfile::tempdir().unwrap();
    let m = mixed_manifest(dir.path());
    let whole = dir.path().join("whole");
    let err = report(&[s(&m), "--out", s(&whole)], 3);
    assert!(err.contains("1 of 5 trials failed: broken"), "{err}");
    let part = |k: usize| dir.path().join(format!("part{k}"));
    for k in 1..=3 {
        let share = format!("{k}/3");
        // the failed trial (index 4) is in share 2: that part exits as a failing report does
        let code = if k == 2 { 3 } else { 0 };
        report(&[s(&m), "--out", s(&part(k)), "--shard", &share], code);
        let names: Vec<String> = records(&part(k))
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["name"].as_str().unwrap().to_string())
            .collect();
        // round robin: trial i is in share i mod 3 + 1
        let all = [
            "demo_two_mode",
            "bag_45kn",
            "bag_0kn_calm",
            "panel_45kn",
            "broken",
        ];
        let expect: Vec<&str> = (0..5).filter(|i| i % 3 == k - 1).map(|i| all[i]).collect();
        assert_eq!(names, expect, "share {k}");
        let index = std::fs::read_to_string(part(k).join("index.html")).unwrap();
        assert!(
            index.contains(&format!("a partial report: shard {k}/3")),
            "share {k}"
        );
    }
    // the parts in any order
    let merged = dir.path().join("merged");
    let err = report(
        &[
            "--merge",
            s(&part(3)),
            s(&part(1)),
            s(&part(2)),
            "--out",
            s(&merged),
        ],
        3,
    );
    assert!(err.contains("1 of 5 trials failed: broken"), "{err}");
    assert_eq!(
        std::fs::read(merged.join("summary.csv")).unwrap(),
        std::fs::read(whole.join("summary.csv")).unwrap(),
        "the merged summary is the whole report's, byte for byte"
    );
    assert_eq!(records(&merged), records(&whole));
    // the same files: pages, figures, summaries (the part files stay in the parts)
    let mut merged_files = files(&merged);
    merged_files.retain(|f| !f.ends_with(".cobble-report"));
    let mut whole_files = files(&whole);
    whole_files.retain(|f| !f.ends_with(".cobble-report"));
    assert_eq!(merged_files, whole_files);
    for f in &whole_files {
        if f.ends_with(".svg") {
            assert_eq!(
                std::fs::read(merged.join(f)).unwrap(),
                std::fs::read(whole.join(f)).unwrap(),
                "{f}"
            );
        }
    }
    let index = std::fs::read_to_string(merged.join("index.html")).unwrap();
    assert!(
        index.contains("merged from"),
        "the provenance names the parts"
    );
    assert_eq!(index.matches("<tr class=\"failed\"").count(), 1);

    // the dataset partitioned by craft holds every row of the summary once, each in its
    // craft's folder; the trial without a craft in Hive's default partition
    let summary = std::fs::read_to_string(whole.join("summary.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(summary.as_bytes());
    let heads: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let craft_col = heads.iter().position(|h| h == "craft").unwrap();
    let mut expect: Vec<(String, String)> = rdr
        .records()
        .map(|r| {
            let r = r.unwrap();
            let craft = if r[craft_col].is_empty() {
                "__HIVE_DEFAULT_PARTITION__".to_string()
            } else {
                r[craft_col].to_string()
            };
            (craft, r[0].to_string())
        })
        .collect();
    let mut got = Vec::new();
    for e in std::fs::read_dir(merged.join("summary")).unwrap() {
        let folder = e.unwrap().path();
        let name = folder.file_name().unwrap().to_str().unwrap().to_string();
        let craft = name.strip_prefix("craft=").unwrap().to_string();
        for t in trial_column(&folder.join("part-0.parquet")) {
            got.push((craft.clone(), t));
        }
    }
    expect.sort();
    got.sort();
    assert_eq!(got, expect);
    assert!(got.iter().any(|g| g.0 == "ses35_bag") && got.iter().any(|g| g.0 == "demo"));
}

#[test]
fn parts_that_do_not_make_one_report_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let m = mixed_manifest(dir.path());
    let part = |k: usize| dir.path().join(format!("part{k}"));
    for k in 1..=2 {
        let code = if k == 1 { 3 } else { 0 };
        report(
            &[s(&m), "--out", s(&part(k)), "--shard", &format!("{k}/2")],
            code,
        );
    }
    let out = dir.path().join("merged");
    // a share left out: the missing trials named
    let err = report(&["--merge", s(&part(1)), "--out", s(&out)], 2);
    assert!(
        err.contains("2 of the manifest's 5 trials are in no part: bag_45kn, panel_45kn"),
        "{err}"
    );
    // a share given twice
    let err = report(
        &[
            "--merge",
            s(&part(1)),
            s(&part(2)),
            s(&part(1)),
            "--out",
            s(&out),
        ],
        2,
    );
    assert!(
        err.contains("trial 'demo_two_mode' is in two parts"),
        "{err}"
    );
    // a part of another manifest
    let other_dir = dir.path().join("other");
    std::fs::create_dir_all(&other_dir).unwrap();
    let other = common::bundled_manifest(&other_dir, &["bag_45kn", "panel_45kn"], "");
    let foreign = dir.path().join("foreign");
    report(&[s(&other), "--out", s(&foreign), "--shard", "2/2"], 0);
    let err = report(&["--merge", s(&part(1)), s(&foreign), "--out", s(&out)], 2);
    assert!(
        err.contains("are not parts of one report: their manifests differ"),
        "{err}"
    );
    // a whole report is not a part
    let whole = dir.path().join("whole");
    report(&[s(&other), "--out", s(&whole)], 0);
    let err = report(&["--merge", s(&whole), "--out", s(&out)], 2);
    assert!(
        err.contains("not a part of a report (no part.cbor"),
        "{err}"
    );
    // a damaged part file
    let broken = dir.path().join("broken_part");
    report(&[s(&m), "--out", s(&broken), "--shard", "2/2"], 0);
    std::fs::write(broken.join("part.cbor"), b"\xa1\x00").unwrap();
    let err = report(&["--merge", s(&part(1)), s(&broken), "--out", s(&out)], 2);
    assert!(err.contains("part.cbor: not a readable part file"), "{err}");
    // the merged report may not replace a part
    let err = report(
        &["--merge", s(&part(1)), s(&part(2)), "--out", s(&part(2))],
        2,
    );
    assert!(err.contains("cannot replace one of its parts"), "{err}");
    assert!(part(2).join("part.cbor").is_file());
    // nothing was written by the refused merges
    assert!(!out.exists());
    // shards that do not exist, and --merge with a manifest
    for bad in ["0/2", "3/2", "2", "x/y"] {
        let err = report(&[s(&m), "--out", s(&out), "--shard", bad], 2);
        assert!(err.contains("expected K/N"), "{bad}: {err}");
    }
    report(&[s(&m), "--merge", s(&part(1)), "--out", s(&out)], 2);
    // and the good merge still works
    report(&["--merge", s(&part(2)), s(&part(1)), "--out", s(&out)], 3);
    assert!(out.join("index.html").is_file());
}

#[test]
fn calibrated_shards_merge_with_the_leave_one_out_of_the_whole() {
    let dir = tempfile::tempdir().unwrap();
    // two trials of one craft, one a part: each trial's leave-one-out pools the other's fit,
    // which is in the other part
    let m = common::bundled_manifest(dir.path(), &["cal_bag_01", "cal_bag_02"], "");
    let whole = dir.path().join("whole");
    report(&[s(&m), "--fit", "--out", s(&whole)], 0);
    let part = |k: usize| dir.path().join(format!("part{k}"));
    for k in 1..=2 {
        report(
            &[
                s(&m),
                "--fit",
                "--out",
                s(&part(k)),
                "--shard",
                &format!("{k}/2"),
            ],
            0,
        );
    }
    // a part cannot pool the other trials' fits: its pages say the column comes with the merge
    let page = std::fs::read_to_string(part(1).join("cal_bag_01/index.html")).unwrap();
    assert!(page.contains("made when the parts of this report are merged"));
    let merged = dir.path().join("merged");
    report(
        &["--merge", s(&part(1)), s(&part(2)), "--out", s(&merged)],
        0,
    );
    let summary = std::fs::read_to_string(merged.join("summary.csv")).unwrap();
    assert!(summary
        .lines()
        .next()
        .unwrap()
        .contains("fit:loo_chi2_per_dof"));
    assert_eq!(
        summary,
        std::fs::read_to_string(whole.join("summary.csv")).unwrap()
    );
    let (a, b) = (records(&merged), records(&whole));
    assert_eq!(a, b);
    for t in a.as_array().unwrap() {
        let loo = &t["fit"]["leave_one_out"];
        let other = if t["name"] == "cal_bag_01" {
            "cal_bag_02"
        } else {
            "cal_bag_01"
        };
        assert_eq!(loo["pooled_from"], serde_json::json!([other]), "{loo}");
        assert!(loo["chi2_per_dof"].as_f64().unwrap() > 0.0);
    }
    let page = std::fs::read_to_string(merged.join("cal_bag_01/index.html")).unwrap();
    assert!(
        page.contains("Leave-one-out: ")
            && page.contains("with the parameters pooled from cal_bag_02"),
        "the merged page carries the leave-one-out prediction"
    );
}

/// `part.cbor` of the part `dir` as a CBOR value, edited by `edit` and written back: a part
/// changed by hand, as issue 34 tried.
fn edit_part(dir: &Path, edit: impl FnOnce(&mut Vec<(ciborium::Value, ciborium::Value)>)) {
    let path = dir.join("part.cbor");
    let mut v: ciborium::Value =
        ciborium::from_reader(std::fs::File::open(&path).unwrap()).unwrap();
    edit(v.as_map_mut().expect("a part is a map"));
    let mut bytes = Vec::new();
    ciborium::into_writer(&v, &mut bytes).unwrap();
    std::fs::write(&path, bytes).unwrap();
}

/// The entry `key` of a CBOR map.
fn entry<'a>(
    map: &'a mut [(ciborium::Value, ciborium::Value)],
    key: &str,
) -> &'a mut ciborium::Value {
    &mut map
        .iter_mut()
        .find(|(k, _)| k.as_text() == Some(key))
        .unwrap_or_else(|| panic!("no {key}"))
        .1
}

/// Issue 34, rows 1–3: a part is data. A record whose page is an absolute path to a user's
/// folder or `../x`, a page folder that is a symbolic link out of the part, indices reordered so
/// that records land on other trials' names, and an `--out` that names a part through `..` are
/// refused with exit 2 before anything is written, and the user's files and the parts are
/// unchanged.
#[test]
fn a_part_edited_by_hand_cannot_write_outside_out_or_mislabel_trials() {
    let dir = tempfile::tempdir().unwrap();
    let m = common::bundled_manifest(dir.path(), &["demo_two_mode", "bag_45kn", "panel_45kn"], "");
    let victim = dir.path().join("victim");
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("data.txt"), "a user's data").unwrap();
    let fresh = |name: &str, shard: &str| {
        let p = dir.path().join(name);
        let _ = std::fs::remove_dir_all(&p);
        report(&[s(&m), "--out", s(&p), "--shard", shard], 0);
        p
    };
    let out = dir.path().join("merged");
    let p2 = fresh("p2", "2/2");
    let unchanged = |what: &str| {
        assert_eq!(
            std::fs::read_to_string(victim.join("data.txt")).unwrap(),
            "a user's data",
            "{what}"
        );
        assert_eq!(
            std::fs::read_dir(&victim).unwrap().count(),
            1,
            "{what}: nothing written in the user's folder"
        );
        assert!(!out.exists(), "{what}: no merged report");
    };
    let set_first_page = |page: String| {
        move |map: &mut Vec<(ciborium::Value, ciborium::Value)>| {
            let rec = &mut entry(map, "records").as_array_mut().unwrap()[0];
            *entry(rec.as_map_mut().unwrap(), "page") = ciborium::Value::Text(page);
        }
    };
    for page in [victim.display().to_string(), "../victim".to_string()] {
        let p1 = fresh("p1", "1/2");
        edit_part(&p1, set_first_page(page.clone()));
        let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
        assert!(err.contains("not its folder"), "{page}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        unchanged(&page);
    }
    // a page folder that is a link to the user's folder
    let p1 = fresh("p1", "1/2");
    let page = std::fs::read_dir(&p1)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.join("index.html").is_file())
        .expect("a trial page in the part");
    std::fs::remove_dir_all(&page).unwrap();
    std::os::unix::fs::symlink(&victim, &page).unwrap();
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
    assert!(err.contains("is a symbolic link"), "{err}");
    unchanged("a linked page");
    // records moved to other trials' indices
    let p1 = fresh("p1", "1/2");
    edit_part(&p1, |map| {
        let idx = entry(map, "indices").as_array_mut().unwrap();
        assert!(idx.len() >= 2, "part 1/2 of three trials holds two");
        idx.swap(0, 1);
    });
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
    assert!(err.contains("the record of manifest trial"), "{err}");
    unchanged("indices reordered");
    // --out naming a part through `..`
    let p1 = fresh("p1", "1/2");
    let sneaky = dir.path().join("victim/../p1");
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&sneaky)], 2);
    assert!(err.contains("cannot replace one of its parts"), "{err}");
    assert!(p1.join("part.cbor").is_file(), "the part is still a part");
    // an --out that holds a part, or lies inside one
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(dir.path())], 2);
    assert!(err.contains("holds one of its parts"), "{err}");
    let inside = p1.join("merged");
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&inside)], 2);
    assert!(err.contains("inside one of its parts"), "{err}");
    assert!(!inside.exists());
    unchanged("the sneaky outs");
    // and the untouched parts still merge
    report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 0);
    assert!(out.join("index.html").is_file());
}

/// Issue 34, rows 3 and 4: every file of a part's pages is checked against the size and hash
/// the part recorded; a part file that is empty, truncated or names a trial with control
/// characters gives one escaped line in words; two manifests whose hashes share their first
/// digits are told apart where they differ.
#[test]
fn part_files_are_checked_and_their_faults_said_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let m = common::bundled_manifest(dir.path(), &["demo_two_mode", "bag_45kn"], "");
    let out = dir.path().join("merged");
    let fresh = |name: &str, shard: &str| {
        let p = dir.path().join(name);
        let _ = std::fs::remove_dir_all(&p);
        report(&[s(&m), "--out", s(&p), "--shard", shard], 0);
        p
    };
    let p2 = fresh("p2", "2/2");
    let one_line = |err: &str| {
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!err.trim_end().chars().any(char::is_control), "{err:?}");
        assert!(!out.exists());
    };
    // a figure of a page replaced, and one deleted
    let p1 = fresh("p1", "1/2");
    let svg = files(&p1)
        .into_iter()
        .find(|f| f.ends_with(".svg") && f.contains('/'))
        .expect("a trial page's figure");
    std::fs::write(p1.join(&svg), "<svg/>").unwrap();
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
    assert!(err.contains("has 6 bytes"), "{err}");
    assert!(err.contains("the part recorded"), "{err}");
    one_line(&err);
    std::fs::remove_file(p1.join(&svg)).unwrap();
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
    assert!(err.contains("is missing or not a plain file"), "{err}");
    one_line(&err);
    // empty and truncated part files
    let p1 = fresh("p1", "1/2");
    let bytes = std::fs::read(p1.join("part.cbor")).unwrap();
    for cut in [0, bytes.len() / 2] {
        std::fs::write(p1.join("part.cbor"), &bytes[..cut]).unwrap();
        let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
        assert!(
            err.contains("it ends early (empty or truncated)"),
            "{cut}: {err}"
        );
        assert!(!err.contains("Io(") && !err.contains("kind:"), "{err}");
        one_line(&err);
    }
    // a record name with a line break and an escape
    let p1 = fresh("p1", "1/2");
    edit_part(&p1, |map| {
        let rec = &mut entry(map, "records").as_array_mut().unwrap()[0];
        *entry(rec.as_map_mut().unwrap(), "name") =
            ciborium::Value::Text("evil\n\u{1b}[2Jname".into());
    });
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
    assert!(err.contains("evil\\n\\u{1b}[2Jname"), "{err}");
    one_line(&err);
    // the same manifest name and hashes that agree in their first 12 digits
    let p1 = fresh("p1", "1/2");
    let sha = |p: &Path| -> String {
        let mut v: ciborium::Value =
            ciborium::from_reader(std::fs::File::open(p.join("part.cbor")).unwrap()).unwrap();
        let prov = entry(v.as_map_mut().unwrap(), "provenance")
            .as_map_mut()
            .unwrap();
        let man = entry(prov, "manifest").as_map_mut().unwrap();
        entry(man, "sha256").as_text().unwrap().to_string()
    };
    let real = sha(&p1);
    let mut fake: Vec<char> = real.chars().collect();
    fake[20] = if fake[20] == '0' { '1' } else { '0' };
    let fake: String = fake.into_iter().collect();
    edit_part(&p1, |map| {
        let prov = entry(map, "provenance").as_map_mut().unwrap();
        let man = entry(prov, "manifest").as_map_mut().unwrap();
        *entry(man, "sha256") = ciborium::Value::Text(fake.clone());
    });
    let err = report(&["--merge", s(&p1), s(&p2), "--out", s(&out)], 2);
    assert!(err.contains(&format!("…{}…", &fake[16..28])), "{err}");
    assert!(err.contains(&format!("…{}…", &real[16..28])), "{err}");
    one_line(&err);
}
