//! The report in a real browser (issue 7): headless Chromium loads `index.html` with no console
//! errors, the table has one row per trial, sorting by a column works, and every trial page's
//! figures load. `.ci/run` installs Chromium and sets COBBLE_REQUIRE_BROWSER=1, so there the
//! test cannot be skipped; elsewhere it is skipped (with a message) when no Chromium is found.

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            std::env::var_os("PATH").and_then(|paths| {
                std::env::split_paths(&paths)
                    .map(|d| d.join(name))
                    .find(|p| p.is_file())
            })
        })
}

/// A page beside the report that opens index.html and each trial page in a frame and writes
/// what it found into its own DOM, which `--dump-dom` prints.
const CHECKER: &str = r#"<!DOCTYPE html><html><body><pre id="result">pending</pre>
<iframe id="f" width="1400" height="900"></iframe>
<script>
const frame = document.getElementById('f');
const out = {};
function load(url) {
  return new Promise((ok) => { frame.onload = () => ok(frame.contentDocument); frame.src = url; });
}
function images(doc) {
  const imgs = Array.from(doc.images);
  return Promise.all(imgs.map((i) => i.complete ? Promise.resolve() :
    new Promise((ok) => { i.onload = ok; i.onerror = ok; }))).then(() =>
    ({ total: imgs.length, broken: imgs.filter((i) => !(i.naturalWidth > 0)).map((i) => i.src) }));
}
(async () => {
  try {
    const doc = await load('index.html');
    const table = doc.getElementById('summary');
    out.rows = table.tBodies[0].rows.length;
    // every sortable heading names its body column (the first header row groups columns)
    const th = Array.from(table.tHead.querySelectorAll('th[data-col]'))
      .find((c) => c.textContent === 'speed [kn]');
    const col = Number(th.dataset.col);
    th.click();
    const speeds = Array.from(table.tBodies[0].rows).map((r) => r.cells[col].dataset.v)
      .filter((v) => v !== '').map(Number);
    out.sorted = speeds.every((v, i) => i === 0 || speeds[i - 1] <= v);
    const links = Array.from(table.querySelectorAll('tbody a')).map((a) => a.getAttribute('href'));
    out.pages = links.length;
    out.images = 0;
    out.broken = [];
    for (const l of links) {
      const page = await load(l);
      const r = await images(page);
      out.images += r.total;
      out.broken.push(...r.broken);
    }
  } catch (e) {
    out.error = String(e);
  }
  document.getElementById('result').textContent = 'RESULT ' + JSON.stringify(out);
})();
</script></body></html>"#;

fn field<'a>(json: &'a serde_json::Value, k: &str) -> &'a serde_json::Value {
    json.get(k)
        .unwrap_or_else(|| panic!("checker result lacks '{k}': {json}"))
}

#[test]
fn report_loads_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("COBBLE_REQUIRE_BROWSER").is_none(),
            "COBBLE_REQUIRE_BROWSER is set but no chromium is on PATH"
        );
        eprintln!("SKIPPED: no chromium on PATH (apt-get install chromium); .ci/run requires it");
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let status = Command::new(env!("CARGO_BIN_EXE_cobble"))
        .args(["report", "trials/trials.toml", "--out"])
        .arg(&out)
        .args(["--jobs", "2"])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    let n_trials = cobble::ingest::Manifest::load(&root.join("trials/trials.toml"))
        .unwrap()
        .trials
        .len();
    std::fs::write(out.join("check.html"), CHECKER).unwrap();
    let run = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-extensions",
            "--no-first-run",
            "--allow-file-access-from-files",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=60000",
            "--dump-dom",
        ])
        .arg(format!("file://{}", out.join("check.html").display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&run.stdout);
    let log = String::from_utf8_lossy(&run.stderr);
    let line = dom
        .lines()
        .find_map(|l| l.split_once("RESULT ").map(|x| x.1.to_string()))
        .unwrap_or_else(|| panic!("the checker did not finish:\n{dom}\n{log}"));
    let line = line.split("</pre>").next().unwrap().replace("&quot;", "\"");
    let json: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert!(json.get("error").is_none(), "{json}");
    assert_eq!(field(&json, "rows").as_u64().unwrap() as usize, n_trials);
    assert_eq!(field(&json, "pages").as_u64().unwrap() as usize, n_trials);
    assert_eq!(field(&json, "sorted"), &serde_json::Value::Bool(true));
    assert!(field(&json, "images").as_u64().unwrap() as usize >= 4 * n_trials);
    assert_eq!(field(&json, "broken"), &serde_json::json!([]));
    // console messages of the report's own pages (the checker logs nothing)
    let console: Vec<&str> = log
        .lines()
        .filter(|l| l.contains(":CONSOLE") && !l.contains("check.html"))
        .collect();
    assert!(console.is_empty(), "console messages: {console:?}");
}
