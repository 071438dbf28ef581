//! The same read and estimator options on every command that reads a log (issue 35 item 3):
//! `fit` reads a TDMS group split at a gap exactly as the same data in CSV, and `report
//! --segment-s` changes every spectrum, the resonance columns and the card that names it.

use crate::builders::{f64_bytes, tdms_segment, Obj, Val, F64};
use crate::common;

use std::path::Path;

const CRAFT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/trials/crafts/ses35_bag.toml");

/// A calibration trial (2 min at 100 Hz) with `missing` samples cut out at `at` (a DAQ restart): its channels'
/// names, SI units, the kept sample indices and the channels' kept values.
struct Gapped {
    names: Vec<String>,
    units: Vec<String>,
    fs: f64,
    kept: Vec<usize>,
    values: Vec<Vec<f64>>,
}

fn gapped(at: usize, missing: usize) -> Gapped {
    let entry = common::repo("trials/trials.toml#cal_bag_03");
    let t = cobble::ingest::TrialRef::parse(entry.to_str().unwrap())
        .load(None)
        .unwrap();
    let n = t.n_samples();
    let kept: Vec<usize> = (0..n).filter(|i| !(at..at + missing).contains(i)).collect();
    Gapped {
        names: t.channel_names().iter().map(|s| s.to_string()).collect(),
        units: t.channels.iter().map(|c| c.unit().to_string()).collect(),
        fs: t.fs_hz,
        values: t
            .channels
            .iter()
            .map(|c| kept.iter().map(|&i| c.samples[i]).collect())
            .collect(),
        kept,
    }
}

/// The trial's condition, as both files state it.
const META: [(&str, &str); 5] = [
    ("seal_type", "bag"),
    ("speed_kn", "36"),
    ("hs_m", "0.3"),
    ("heading_deg", "0"),
    ("p0_mmwc", "470"),
];

fn write_csv(g: &Gapped, path: &Path) {
    let mut s = String::new();
    for (k, v) in META {
        s.push_str(&format!("# {k}: {v}\n"));
    }
    s.push_str("# prefilter: order=4, cutoff_hz=40\ntime_s");
    for (n, u) in g.names.iter().zip(&g.units) {
        s.push_str(&format!(",{n} [{u}]"));
    }
    s.push('\n');
    for (row, &i) in g.kept.iter().enumerate() {
        s.push_str(&format!("{}", i as f64 / g.fs));
        for c in &g.values {
            s.push_str(&format!(",{}", c[row]));
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

/// The same data as a DAQ writes it: a housekeeping group first (fan rpm, a unit cobble does
/// not convert), then the cushion group with its time channel, units as channel properties.
fn write_tdms(g: &Gapped, path: &Path) {
    let m = g.kept.len() as u64;
    let mut root = Obj::new("/");
    for (k, v) in META {
        root = root.prop(k, Val::Text(v.into()));
    }
    let mut objs = vec![
        root,
        Obj::new("/'Housekeeping'"),
        Obj::new("/'Housekeeping'/'fan'")
            .data(F64, 50)
            .prop("unit_string", Val::Text("rpm".into())),
        Obj::new("/'Cushion'"),
        Obj::new("/'Cushion'/'time_s'")
            .data(F64, m)
            .prop("unit_string", Val::Text("s".into())),
    ];
    let mut raw = f64_bytes((0..50).map(|i| 1500.0 + i as f64));
    raw.extend(f64_bytes(g.kept.iter().map(|&i| i as f64 / g.fs)));
    for ((n, u), c) in g.names.iter().zip(&g.units).zip(&g.values) {
        objs.push(
            Obj::new(&format!("/'Cushion'/'{n}'"))
                .data(F64, m)
                .prop("unit_string", Val::Text(u.clone()))
                .prop("prefilter", Val::Text("order=4, cutoff_hz=40".into())),
        );
        raw.extend(f64_bytes(c.iter().copied()));
    }
    std::fs::write(path, tdms_segment(&objs, &raw)).unwrap();
}

fn fit_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap()
}

#[test]
fn fit_reads_a_tdms_group_split_at_a_gap_as_the_same_data_in_csv() {
    let dir = tempfile::tempdir().unwrap();
    let g = gapped(6_000, 300);
    let (csv, tdms) = (dir.path().join("run.csv"), dir.path().join("run.tdms"));
    write_csv(&g, &csv);
    write_tdms(&g, &tdms);
    let fit = |log: &Path, out: &str, extra: &[&str]| {
        common::cobble()
            .arg("fit")
            .arg(log)
            .args([
                "--craft",
                CRAFT,
                "--starts",
                "1",
                "--segment-s",
                "10",
                "--out",
            ])
            .arg(dir.path().join(out))
            .args(extra)
            .assert()
    };
    // the gap is an error until the fit is told to split there, naming file and place
    let refused = fit(&tdms, "no", &["--group", "Cushion"]).code(2);
    let msg = String::from_utf8_lossy(&refused.get_output().stderr).to_string();
    assert!(msg.contains("run.tdms") && msg.contains("gap"), "{msg}");
    // the first group holds nothing the model describes: asked for, it is refused by name
    let refused = fit(&tdms, "hk", &["--group", "Housekeeping", "--gaps", "split"]).code(2);
    let msg = String::from_utf8_lossy(&refused.get_output().stderr).to_string();
    assert!(msg.contains("run.tdms") && msg.contains("fan"), "{msg}");
    fit(&csv, "a", &["--gaps", "split"]).success();
    fit(&tdms, "b", &["--group", "Cushion", "--gaps", "split"]).success();
    let (a, b) = (
        fit_json(&dir.path().join("a")),
        fit_json(&dir.path().join("b")),
    );
    // the estimator asked for, at the trial's rate: 10 s segments
    assert_eq!(a["estimators"][0][1]["nperseg"], 1000);
    assert_eq!(b["estimators"][0][1]["nperseg"], 1000);
    let (pa, pb) = (
        a["parameters"].as_array().unwrap(),
        b["parameters"].as_array().unwrap(),
    );
    assert!(!pa.is_empty());
    assert_eq!(pa.len(), pb.len());
    for (x, y) in pa.iter().zip(pb) {
        assert_eq!(x["path"], y["path"]);
        for key in ["value", "std_error", "honest_std_error"] {
            let (u, v) = (x[key].as_f64().unwrap(), y[key].as_f64().unwrap());
            assert!(
                (u - v).abs() <= 1e-9 * u.abs().max(1e-300),
                "{key}: {u} vs {v}"
            );
        }
    }
    assert_eq!(a["verdict"], b["verdict"]);
    assert_eq!(a["chi2_per_dof"], b["chi2_per_dof"]);
}

#[test]
fn report_segment_s_changes_every_spectrum_and_the_card_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let m = common::bundled_manifest(dir.path(), &["bag_45kn"], "");
    let run = |out: &str, extra: &[&str]| {
        common::cobble()
            .arg("report")
            .arg(&m)
            .arg("--out")
            .arg(dir.path().join(out))
            .args(["--jobs", "1"])
            .args(extra)
            .assert()
            .success();
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(out).join("report.json")).unwrap(),
        )
        .unwrap();
        let summary = std::fs::read_to_string(dir.path().join(out).join("summary.csv")).unwrap();
        let page =
            std::fs::read_to_string(dir.path().join(out).join("bag_45kn/index.html")).unwrap();
        (json, summary, page)
    };
    let (j0, s0, p0) = run("default", &[]);
    let (j1, s1, p1) = run("long", &["--segment-s", "20"]);
    let fs = j1["trials"][0]["fs_hz"].as_f64().unwrap();
    assert_eq!(j0["trials"][0]["welch"]["nperseg"], 512);
    assert_eq!(
        j1["trials"][0]["welch"]["nperseg"].as_f64().unwrap(),
        (20.0 * fs).round()
    );
    assert_eq!(j1["provenance"]["settings"]["estimator"]["segment_s"], 20.0);
    // the card under the page's figures names the settings in force and what was asked
    assert!(
        p0.contains("nperseg 512") && p0.contains("(cobble's defaults)"),
        "{p0}"
    );
    assert!(p1.contains(&format!("nperseg {}", (20.0 * fs).round())));
    assert!(p1.contains("as asked: <code>--segment-s 20</code>"));
    // the resonance columns of summary.csv come from the finer bins
    let column = |s: &str, name: &str| -> String {
        let mut lines = s.lines().filter(|l| !l.starts_with('#'));
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let k = head.iter().position(|h| *h == name).unwrap();
        lines.next().unwrap().split(',').nth(k).unwrap().to_string()
    };
    for col in ["f1_se_hz", "f2_se_hz"] {
        let (a, b) = (column(&s0, col), column(&s1, col));
        assert_ne!(a, b, "{col} unchanged by --segment-s");
    }
    // and every figure's spectrum has the finer grid's points
    let points = |p: &str| p.matches(',').count();
    let dir0 = dir.path().join("default/bag_45kn");
    for f in std::fs::read_dir(&dir0).unwrap() {
        let name = f.unwrap().file_name().into_string().unwrap();
        if name.starts_with("psd_") {
            let a = std::fs::read_to_string(dir0.join(&name)).unwrap();
            let b = std::fs::read_to_string(dir.path().join("long/bag_45kn").join(&name)).unwrap();
            assert!(
                points(&b) > points(&a),
                "{name}: the finer grid draws more points"
            );
        }
    }
}
