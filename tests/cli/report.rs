//! `cobble report` (issue 7): the batch over a manifest, its tables and pages, the comfort
//! figures against an independent evaluation of the ISO 2631-1 weighting, failures that do not
//! stop the batch, and the folder that is replaced only when the new report is complete.

use crate::common;

use std::path::{Path, PathBuf};

/// `cobble report MANIFEST --out OUT EXTRA…`.
fn report(manifest: &Path, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    common::cobble()
        .arg("report")
        .arg(manifest)
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
}

/// A manifest of bundled trials (absolute paths) plus extra entries.
fn manifest(dir: &Path, names: &[&str], extra: &str) -> PathBuf {
    common::bundled_manifest(dir, names, extra)
}

/// Every `src="…"` and `href="…"` of a page that points at a local file.
fn local_links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            let end = rest.find('"').unwrap();
            let link = &rest[..end];
            if !link.starts_with("http") && !link.starts_with('#') {
                out.push(link.to_string());
            }
        }
    }
    out
}

/// |W(f)|² of an ISO 2631-1 weighting in real arithmetic, written independently of
/// `cobble::comfort`: band limits |H|² = 1/(1 + (f/f_c)^{±4}), transition and upward step as
/// ratios of |second-order polynomials|², the step normalised to 1 above f6.
fn w2(f: f64, c: [f64; 9]) -> f64 {
    let [f1, f2, f3, f4, q4, f5, q5, f6, q6] = c;
    let hp = 1.0 / (1.0 + (f1 / f).powi(4));
    let lp = 1.0 / (1.0 + (f / f2).powi(4));
    let quad = |fc: f64, q: f64| (1.0 - (f / fc).powi(2)).powi(2) + (f / (q * fc)).powi(2);
    let trans = (1.0 + (f / f3).powi(2)) / quad(f4, q4);
    let step = quad(f5, q5) / quad(f6, q6) * (f5 / f6).powi(4);
    hp * lp * trans * step
}

const WK: [f64; 9] = [0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91];

#[test]
fn report_tables_pages_and_comfort() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), &["bag_45kn", "panel_45kn", "demo_two_mode"], "");
    let out = dir.path().join("report");
    report(&m, &out, &["--jobs", "2"]).success();
    // no temporary folder left beside the report
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(".cobble"))
        .collect();
    assert!(left.is_empty(), "{left:?}");

    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let body = &index[index.find("<tbody>").unwrap()..index.find("</tbody>").unwrap()];
    assert_eq!(body.matches("<tr").count(), 3, "one row per trial");
    assert!(
        !index.contains("http://") && !index.contains("https://"),
        "no network"
    );
    for page in ["index.html", "bag_45kn/index.html", "panel_45kn/index.html"] {
        let html = std::fs::read_to_string(out.join(page)).unwrap();
        let base = out.join(page).parent().unwrap().to_path_buf();
        for link in local_links(&html) {
            assert!(
                base.join(&link).is_file(),
                "{page}: {link} does not resolve"
            );
        }
        assert!(html.contains("SHA-256"), "{page}: provenance");
    }
    let bag_page = std::fs::read_to_string(out.join("bag_45kn/index.html")).unwrap();
    assert!(
        bag_page.matches("<img").count() >= 9,
        "Chapter 2-style figures"
    );

    // summary.csv and summary.parquet hold the same table
    let mut rdr = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let heads: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    let file = std::fs::File::open(out.join("summary.parquet")).unwrap();
    let reader =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let schema = reader.schema().clone();
    let n: usize = reader.build().unwrap().map(|b| b.unwrap().num_rows()).sum();
    assert_eq!(n, 3);
    let pq_names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    assert_eq!(pq_names, heads);
    let col = |row: &csv::StringRecord, name: &str| -> f64 {
        let i = heads.iter().position(|h| h == name).unwrap();
        row[i].parse().unwrap()
    };
    let bag = rows.iter().find(|r| &r[0] == "bag_45kn").unwrap();
    let panel = rows.iter().find(|r| &r[0] == "panel_45kn").unwrap();
    // the heave/uniform resonance near 2 Hz, the first acoustic mode near 5 (bag) and 5.5–6 Hz
    // (panel) with the ends in antiphase (MODEL.md §16 roots: bag 1.45/5.00, panel 1.50/5.95)
    let f1 = col(bag, "f1_hz");
    assert!((1.6..2.4).contains(&f1), "bag f1 {f1}");
    let f2 = col(bag, "f2_hz");
    assert!((4.0..5.6).contains(&f2), "bag f2 {f2}");
    let f2p = col(panel, "f2_hz");
    assert!((5.0..6.5).contains(&f2p) && f2p > f2, "panel f2 {f2p}");
    for r in [bag, panel] {
        let ph = col(r, "fore_aft_phase_deg");
        assert!(ph.abs() > 145.0, "fore/aft antiphase at f2: {ph}");
    }

    // report.json: comfort of acc_cg against the weighting evaluated independently here
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let t = json["trials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "bag_45kn")
        .unwrap();
    let comfort = t["analysis"]["comfort"].as_array().unwrap();
    let cg = comfort.iter().find(|c| c["station"] == "cg").unwrap();
    let trial = cobble::ingest::Manifest::load(&m)
        .unwrap()
        .load_trial("bag_45kn", None)
        .unwrap();
    let acc = trial.select(&["acc_cg".to_string()]).unwrap();
    let mut cfg = cobble::spectral::WelchConfig::new(100.0);
    cfg.nperseg = t["analysis"]["comfort_nperseg"].as_u64().unwrap() as usize;
    let s = cobble::spectral::estimate(&acc, &cfg, &cobble::spectral::Pairs::AutoOnly).unwrap();
    let p = s.auto(0);
    let df = s.config.df_hz();
    let a_wk: f64 = (1..p.len())
        .map(|k| w2(s.freqs_hz[k], WK) * p[k])
        .sum::<f64>()
        .mul_add(df, 0.0)
        .sqrt();
    let got = cg["a_wk"].as_f64().unwrap();
    assert!((got / a_wk - 1.0).abs() < 1e-9, "{got} vs {a_wk}");
    assert_eq!(col(bag, "acc_cg_wk_mps2"), got);
    assert!(got < cg["a_rms"].as_f64().unwrap(), "Wk attenuates 2 Hz");
    assert_eq!(
        cg["reaction"].as_str().unwrap(),
        cobble::comfort::comfort_reaction(got)
    );
    assert_eq!(
        json["provenance"]["cobble_version"],
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(
        t["log"]["sha256"].as_str().unwrap().len(),
        64,
        "input file hash"
    );
}

#[test]
fn failing_trials_are_listed_and_the_batch_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "time,p_aft\n0.00,1\n0.01,x\n").unwrap();
    let extra = format!(
        "\n[[trial]]\nname = \"missing\"\npath = \"nope.parquet\"\n\n[[trial]]\nname = \"broken\"\npath = \"{}\"\n",
        bad.display()
    );
    let out = dir.path().join("report");
    // a previous report (of another trial) is replaced only once the new one is complete,
    // and its files that the new one does not write are gone
    let m0 = manifest(dir.path(), &["bag_0kn_calm"], "");
    report(&m0, &out, &[]).success();
    assert!(out.join("bag_0kn_calm/index.html").is_file());
    let m = manifest(dir.path(), &["bag_45kn"], &extra);
    let a = report(&m, &out, &[]).code(3);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(
        err.contains("2 of 3 trials failed: missing, broken"),
        "{err}"
    );
    assert!(err.contains("nope.parquet"), "{err}");
    assert!(err.contains("line 3") && err.contains("p_aft"), "{err}");
    assert!(!out.join("bag_0kn_calm").exists());
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert_eq!(index.matches("<tr class=\"failed\"").count(), 2);
    assert!(out.join("bag_45kn/index.html").is_file());

    // a run that cannot start leaves the report as it was
    let before = std::fs::read_to_string(out.join("report.json")).unwrap();
    report(Path::new("no_such.toml"), &out, &[]).code(2);
    assert_eq!(
        std::fs::read_to_string(out.join("report.json")).unwrap(),
        before
    );
    // and a folder that is not a report is never replaced
    let other = dir.path().join("photos");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("keep.jpg"), "x").unwrap();
    let a = report(&m, &other, &[]).code(2);
    assert!(String::from_utf8_lossy(&a.get_output().stderr).contains("not a cobble report"));
    assert!(other.join("keep.jpg").is_file());
}

#[test]
fn fit_adds_the_calibration_to_the_summary_and_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(
        dir.path(),
        &["cal_bag_03", "cal_panel_02", "demo_two_mode"],
        "",
    );
    let out = dir.path().join("report");
    report(&m, &out, &["--fit"]).success();
    misfit_aware_intervals_hold_the_truth(&out, &["cal_bag_03", "cal_panel_02"]);
    let mut rdr = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let heads: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let col = |name: &str| heads.iter().position(|h| h == name).unwrap();
    let row = rows.iter().find(|r| &r[0] == "cal_bag_03").unwrap();
    // the bundled trial's truth (trials/trials.toml): bag compliance 8.0e-4, I55 1.18e7
    for (k, truth) in [("bag.dvc_dpc", 8.0e-4), ("mass.pitch_inertia", 1.18e7)] {
        let v: f64 = row[col(&format!("fit:{k}"))].parse().unwrap();
        let lo: f64 = row[col(&format!("fit:{k}:lo95"))].parse().unwrap();
        let hi: f64 = row[col(&format!("fit:{k}:hi95"))].parse().unwrap();
        assert!(
            (v / truth - 1.0).abs() < 0.10 && lo < v && v < hi,
            "{k}: {v}"
        );
    }
    let demo = rows.iter().find(|r| &r[0] == "demo_two_mode").unwrap();
    assert_eq!(
        &demo[col("status")],
        "ok",
        "no craft file: not fitted, not failed"
    );
    let page = std::fs::read_to_string(out.join("cal_bag_03/index.html")).unwrap();
    assert!(page.contains("<h2>Calibration</h2>") && page.contains("95 % interval"));
    assert!(page.contains("overlay_p_aft.svg"));
    for link in local_links(&page) {
        assert!(out.join("cal_bag_03").join(&link).is_file(), "{link}");
    }
    let demo_page = std::fs::read_to_string(out.join("demo_two_mode/index.html")).unwrap();
    assert!(demo_page.contains("not calibrated"));

    // the measured modes beside the model's, the craft file's and the fitted craft's: f2 is the
    // identified antiphase mode, within 5 % of the fitted craft's first acoustic root
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let t = json["trials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "cal_bag_03")
        .unwrap();
    let models = t["model_modes"].as_array().unwrap();
    assert_eq!(models.len(), 2);
    assert!(models[0]["source"]
        .as_str()
        .unwrap()
        .starts_with("craft file at speed 36 kn (trial metadata)"));
    assert!(models[1]["source"]
        .as_str()
        .unwrap()
        .starts_with("fitted craft at"));
    let f2 = &t["analysis"]["f2"];
    assert_eq!(f2["source"], "SSI mode");
    let (f, se) = (
        f2["freq_hz"].as_f64().unwrap(),
        f2["se_hz"].as_f64().unwrap(),
    );
    let root = models[1]["roots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["dominant"] == "mode 1")
        .unwrap()["f_n_hz"]
        .as_f64()
        .unwrap();
    assert!(
        (f / root - 1.0).abs() < 0.05 && se > 0.0 && se < 0.2,
        "f2 {f} ± {se}, model {root}"
    );
    assert_eq!(&row[col("f2_source")], "SSI mode");
    assert!(
        page.contains("The model&#39;s modes: fitted craft at")
            || page.contains("The model's modes: fitted craft at")
    );
    assert!(
        page.contains("(mode 1)"),
        "the nearest model mode of the measured f2"
    );
}

/// The trials `names` of the calibrated report in `out` (bundled calibration trials, with
/// nuisance parameters the fit holds wrong and their own sea): every verdict ok, and each
/// parameter's misfit-aware interval holds the statistical one and the manifest's truth (over the
/// whole bundled set, 60 intervals, that is a coverage of at least 90 %: benches/coverage.rs).
fn misfit_aware_intervals_hold_the_truth(out: &std::path::Path, names: &[&str]) {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    for name in names {
        let t = json["trials"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == *name)
            .unwrap();
        assert_eq!(t["fit"]["verdict"]["ok"], true, "{name}");
        let mut n = 0;
        for p in t["fit"]["parameters"].as_array().unwrap() {
            let key = p["path"].as_str().unwrap();
            let Some(want) = common::bundled_truth(name, key) else {
                continue; // held at the craft file's value in the manifest: no truth entry
            };
            let (lo, hi) = (
                p["ci95"][0].as_f64().unwrap(),
                p["ci95"][1].as_f64().unwrap(),
            );
            let (hlo, hhi) = (
                p["honest_ci95"][0].as_f64().unwrap(),
                p["honest_ci95"][1].as_f64().unwrap(),
            );
            assert!(
                hlo <= lo && hi <= hhi,
                "{name} {key}: [{hlo}, {hhi}] ⊉ [{lo}, {hi}]"
            );
            assert!(
                hlo <= want && want <= hhi,
                "{name} {key}: {want} outside [{hlo}, {hhi}]"
            );
            n += 1;
        }
        assert!(n >= 3, "{name}: {n} parameters with a truth");
    }
}
