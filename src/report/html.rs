//! The report's static HTML: `index.html` (the summary table, sortable by a few lines of plain
//! JavaScript) and one page per trial. Self-contained: inline CSS, figures as SVG files beside the
//! page, no network.

use std::fmt::Write as _;

use super::summary::{Column, Values};
use super::{Provenance, Report, TrialRecord};

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:1.2em 1.5em;color:#222;max-width:110em}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:.86em;margin:.5em 0}
th,td{border:1px solid #ccc;padding:.25em .45em;text-align:right;white-space:nowrap}
th{background:#eef2f7;cursor:default;white-space:normal;vertical-align:bottom}td.t,th.t{text-align:left}
th.g{text-align:center;background:#e2e8f0}
#summary{font-size:.78em}#summary td small{display:block;color:#666;font-size:.85em}
#summary th:first-child,#summary td:first-child{position:sticky;left:0;background:#fff;z-index:1}
#summary th:first-child{background:#eef2f7}
table.sortable th[data-col]{cursor:pointer}table.sortable th[data-col]:hover{background:#dde6f0}
th[data-dir=asc]::after{content:' \\25B2'}th[data-dir=desc]::after{content:' \\25BC'}
tr.failed td{background:#fdecea}td.failed{color:#b00020;font-weight:bold}td.unreliable{color:#8a4b00;font-weight:bold}.verdict.unreliable{border-left:4px solid #c77700;background:#fff4e5;padding:.2em .8em}.verdict.ok{color:#1b5e20}
.card{font-size:.82em;color:#555;background:#f7f7f7;padding:.6em 1em;border-left:3px solid #99a}
figure{display:block;margin:.8em 0;max-width:1000px}
figure img{width:100%;border:1px solid #ddd}figcaption{font-size:.85em}
figure a{cursor:zoom-in}
.wide{overflow-x:auto}.flag{color:#b00020}.note{color:#555}";

const SORT_JS: &str = "for (const table of document.querySelectorAll('table.sortable')) {
  const heads = Array.from(table.tHead.querySelectorAll('th[data-col]'));
  for (const th of heads) {
    const i = Number(th.dataset.col);
    th.addEventListener('click', () => {
      const asc = th.dataset.dir !== 'asc';
      for (const h of heads) delete h.dataset.dir;
      th.dataset.dir = asc ? 'asc' : 'desc';
      const key = (row) => {
        const c = row.cells[i];
        if (c.dataset.v === undefined) return c.textContent.trim().toLowerCase();
        return c.dataset.v === '' ? null : Number(c.dataset.v);
      };
      const body = table.tBodies[0];
      const rows = Array.from(body.rows);
      rows.sort((a, b) => {
        const x = key(a), y = key(b);
        if (x === null || y === null) return (x === null) - (y === null);
        const d = typeof x === 'number' ? x - y : x.localeCompare(y);
        return asc ? d : -d;
      });
      for (const r of rows) body.appendChild(r);
    });
  }
}";

/// Escapes text for HTML element content and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// A number for people: four significant digits, exponent form outside 1e-3..1e6.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{v:.3e}");
    }
    let digits = if a == 0.0 {
        0
    } else {
        (3 - a.log10().floor() as i32).clamp(0, 6) as usize
    };
    format!("{v:.digits$}")
}

fn head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
<title>{}</title><style>{STYLE}</style></head><body>\n",
        esc(title)
    )
}

/// The estimator of a report in words: what was asked, the rest cobble's defaults.
fn estimator_words(e: &crate::spectral::Segmenting) -> String {
    let d = crate::spectral::WelchConfig::new(1.0);
    let asked = e.asked();
    let segment = match (e.nperseg, e.segment_s) {
        (_, Some(t)) => format!("segments of {} s", crate::units::short(t)),
        (Some(n), None) => format!("nperseg {n}"),
        (None, None) => format!("nperseg {}", d.nperseg),
    };
    let overlap = e
        .noverlap
        .map_or("50 % overlap".to_string(), |n| format!("overlap {n}"));
    let window = e.window.unwrap_or(d.window);
    if asked.is_empty() {
        format!("{segment} ({window}, {overlap}; cobble's defaults)")
    } else {
        format!("{segment} ({window}, {overlap}; asked: {asked})")
    }
}

fn provenance_card(p: &Provenance, extra: &[(String, String)]) -> String {
    let mut s = String::from("<h2>Provenance</h2><div class=\"card\">");
    let _ = write!(
        s,
        "cobble {} · commit {} · manifest <code>{}</code> SHA-256 <code>{}</code><br>command: <code>{}</code><br>\
settings: Welch {} (constant detrend, density), resonances searched {}–{} Hz, \
jobs {}, fit {}{}",
        esc(&p.cobble_version),
        esc(p.git_commit.as_deref().unwrap_or("unknown")),
        esc(&p.manifest.path),
        p.manifest.sha256,
        esc(&p.settings.command),
        esc(&estimator_words(&p.settings.estimator)),
        p.settings.resonance_band_hz.0,
        p.settings.resonance_band_hz.1,
        p.settings.jobs,
        if p.settings.fit {
            format!(
                "on ({}–{} Hz)",
                p.settings.fit_band_hz.0, p.settings.fit_band_hz.1
            )
        } else {
            "off".into()
        },
        p.settings
            .craft
            .as_ref()
            .map(|c| format!(", craft <code>{}</code>", esc(c)))
            .unwrap_or_default()
    );
    if let Some(share) = &p.settings.share {
        let _ = write!(
            s,
            "<br>a partial report: {} of the manifest (join the parts with <code>cobble report --merge</code>)",
            esc(share)
        );
    }
    for m in &p.merged_from {
        let _ = write!(
            s,
            "<br>merged from <code>{}</code>: {}, {} trials, made by <code>{}</code>",
            esc(&m.folder),
            esc(&m.share),
            m.trials,
            esc(&m.command)
        );
    }
    for (k, v) in extra {
        let _ = write!(s, "<br>{}: <code>{}</code>", esc(k), esc(v));
    }
    s.push_str("</div>\n");
    s
}

/// `index.html`: the summary table of every trial and the list of failures.
pub fn index(report: &Report, cols: &[Column]) -> String {
    let n = report.trials.len();
    let failed: Vec<&TrialRecord> = report.trials.iter().filter(|t| t.error.is_some()).collect();
    let mut s = head("cobble report");
    let _ = writeln!(
        s,
        "<h1>cobble report</h1><p>{n} trials, {} analysed, {} failed. Click a column heading to sort. \
Accelerations are the std of the vertical fluctuation; Wk is the ISO 2631-1 comfort weighting; \
f1 and f2 are the heave/uniform-pressure and the first acoustic resonance: the modes an output-only \
identification (SSI) finds with the cushion ends in phase and in antiphase, with their jackknife errors, else the peaks \
of the in-phase and the antiphase part of the fore/aft pressure co-spectrum (± half a bin); the f1/f2 from columns say \
which, and what limits it. The phase is that of S(p_aft, p_fwd) over ±0.25 Hz around f2.</p>",
        n - failed.len(),
        failed.len()
    );
    s.push_str("<div class=\"wide\"><table class=\"sortable\" id=\"summary\"><thead><tr>");
    // the intervals go under their values; a column with no value at all (no failures: the
    // error column) and the record length (on each trial page) stay out of the page's table
    let empty = |c: &Column| match &c.values {
        Values::Text(v) => v.iter().all(Option::is_none),
        Values::Number(v) => v.iter().all(Option::is_none),
    };
    let shown: Vec<&Column> = cols
        .iter()
        .filter(|c| !c.name.ends_with(":lo95") && !c.name.ends_with(":hi95"))
        .filter(|c| c.name != "duration_s" && !empty(c))
        .collect();
    // the group row: a column without a group spans both rows
    let mut k = 0;
    while k < shown.len() {
        let g = &shown[k].group;
        let run = shown[k..].iter().take_while(|c| &c.group == g).count();
        if g.is_empty() {
            for (j, c) in shown[k..k + run].iter().enumerate() {
                let _ = write!(
                    s,
                    "<th rowspan=\"2\" data-col=\"{}\"{}>{}</th>",
                    k + j,
                    head_attrs(c),
                    esc(&c.heading)
                );
            }
        } else {
            let _ = write!(s, "<th class=\"g\" colspan=\"{run}\">{}</th>", esc(g));
        }
        k += run;
    }
    s.push_str("</tr><tr>");
    for (j, c) in shown
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.group.is_empty())
    {
        let _ = write!(
            s,
            "<th data-col=\"{j}\"{}>{}</th>",
            head_attrs(c),
            esc(&c.heading)
        );
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    let find = |name: &str| cols.iter().find(|c| c.name == name);
    for (i, t) in report.trials.iter().enumerate() {
        let _ = write!(
            s,
            "<tr{}>",
            if t.error.is_some() {
                " class=\"failed\""
            } else {
                ""
            }
        );
        for c in &shown {
            match &c.values {
                Values::Text(v) => {
                    let text = v[i].as_deref().unwrap_or("");
                    if c.name == "trial" {
                        let _ = write!(
                            s,
                            "<td class=\"t\"><a href=\"{}/index.html\">{}</a></td>",
                            esc(&t.page),
                            esc(text)
                        );
                    } else if c.name == "status" && t.error.is_some() {
                        let _ = write!(s, "<td class=\"t failed\">{}</td>", esc(text));
                    } else if c.name == "status" && text != "ok" {
                        let _ = write!(s, "<td class=\"t unreliable\">{}</td>", esc(text));
                    } else {
                        let _ = write!(s, "<td class=\"t\">{}</td>", esc(text));
                    }
                }
                Values::Number(v) => {
                    let raw = v[i].map(|x| x.to_string()).unwrap_or_default();
                    let fmt = |x: f64| match c.decimals {
                        Some(d) => format!("{x:.d$}"),
                        None => num(x),
                    };
                    let mut shown = v[i].map(fmt).unwrap_or_default();
                    if let (Some(lo), Some(hi)) = (
                        find(&format!("{}:lo95", c.name)),
                        find(&format!("{}:hi95", c.name)),
                    ) {
                        if let (Values::Number(lo), Values::Number(hi)) = (&lo.values, &hi.values) {
                            if let (Some(x), Some(a), Some(b)) = (v[i], lo[i], hi[i]) {
                                shown = format!("{}<small>{}</small>", sig3(x), interval(x, a, b));
                            }
                        }
                    }
                    let _ = write!(s, "<td data-v=\"{raw}\">{shown}</td>");
                }
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody></table></div>\n");
    if !failed.is_empty() {
        s.push_str("<h2>Failed trials</h2><ul>");
        for t in &failed {
            let _ = write!(
                s,
                "<li><b>{}</b>: {}</li>",
                esc(&t.name),
                esc(t.error.as_deref().unwrap_or(""))
            );
        }
        s.push_str("</ul>\n");
    }
    s.push_str("<p>Machine-readable: <a href=\"summary.csv\">summary.csv</a>, <a href=\"summary.parquet\">summary.parquet</a>, <a href=\"report.json\">report.json</a>; the folder <code>summary/</code> holds the summary as a Parquet dataset partitioned by craft (Hive layout).</p>\n");
    s.push_str(&provenance_card(&report.provenance, &[]));
    let _ = write!(s, "<script>\n{SORT_JS}\n</script>\n</body></html>\n");
    s
}

/// Three significant digits, exponent form outside 0.01–1e4.
fn sig3(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        num(v)
    }
}

/// A 95 % interval [a, b] around `x`, compactly: relative to `x` (`−0.6 % +0.7 %`) when that is
/// meaningful, else the two ends.
fn interval(x: f64, a: f64, b: f64) -> String {
    if x != 0.0 && (b - a).abs() < 2.0 * x.abs() {
        let lo = 100.0 * (a - x) / x.abs();
        let hi = 100.0 * (b - x) / x.abs();
        format!("{lo:+.1} % {hi:+.1} %")
    } else {
        format!("{} … {}", sig3(a), sig3(b))
    }
}

/// The class and tooltip of a heading cell.
fn head_attrs(c: &Column) -> String {
    let mut a = String::new();
    if matches!(c.values, Values::Text(_)) {
        a.push_str(" class=\"t\"");
    }
    if !c.title.is_empty() {
        let _ = write!(a, " title=\"{}\"", esc(&c.title));
    }
    a
}

fn row(cells: &[String]) -> String {
    let mut s = String::from("<tr>");
    for (i, c) in cells.iter().enumerate() {
        let _ = write!(
            s,
            "<td{}>{c}</td>",
            if i == 0 { " class=\"t\"" } else { "" }
        );
    }
    s.push_str("</tr>");
    s
}

fn table(heads: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>");
    if heads.iter().any(|h| !h.is_empty()) {
        s.push_str("<thead><tr>");
        for (i, h) in heads.iter().enumerate() {
            let _ = write!(
                s,
                "<th{}>{}</th>",
                if i == 0 { " class=\"t\"" } else { "" },
                esc(h)
            );
        }
        s.push_str("</tr></thead>");
    }
    s.push_str("<tbody>");
    for r in rows {
        s.push_str(&row(r));
    }
    s.push_str("</tbody></table>\n");
    s
}

fn opt(v: Option<f64>) -> String {
    v.map(num).unwrap_or_else(|| "–".into())
}

/// The page of one trial (written to `<page>/index.html`).
pub fn trial_page(t: &TrialRecord, p: &Provenance) -> String {
    let mut s = head(&format!("{} · cobble report", t.name));
    let _ = writeln!(
        s,
        "<p><a href=\"../index.html\">← all trials</a></p><h1>{}</h1>",
        esc(&t.name)
    );
    if let Some(e) = &t.error {
        let _ = writeln!(
            s,
            "<p class=\"flag\"><b>This trial failed:</b> {}</p>",
            esc(e)
        );
    }
    if let Some(m) = &t.metadata {
        s.push_str("<h2>Trial</h2>");
        let mut rows = vec![
            vec!["craft".into(), esc(m.craft.as_deref().unwrap_or("–"))],
            vec![
                "seal".into(),
                m.seal_type
                    .map_or("–".into(), |x| format!("{x:?}").to_lowercase()),
            ],
            vec!["speed [kn]".into(), opt(m.speed_kn)],
            vec!["heading [deg] (0 = head seas)".into(), opt(m.heading_deg)],
            vec!["Hs as stated by the trial [m]".into(), opt(m.hs_m)],
            vec!["p0 [mmWc]".into(), opt(m.p0_pa.map(super::analysis::mmwc))],
            vec!["date".into(), esc(m.date.as_deref().unwrap_or("–"))],
            vec!["notes".into(), esc(m.notes.as_deref().unwrap_or("–"))],
            vec!["duration [s]".into(), opt(t.duration_s)],
            vec!["sample rate [Hz]".into(), opt(t.fs_hz)],
            vec![
                "samples per channel".into(),
                t.n_samples.map_or("–".into(), |n| n.to_string()),
            ],
        ];
        if m.is_synthetic() {
            rows.push(vec![
                "origin".into(),
                "<b>synthetic trial</b>: made by cobble's model and a simulated recording chain, not a recording".into(),
            ]);
        }
        s.push_str(&table(&["", ""], &rows));
        let (truth, other): (Vec<_>, Vec<_>) = m
            .extra
            .iter()
            .filter(|(k, _)| k.as_str() != "synthetic")
            .partition(|(k, _)| k.starts_with("truth."));
        if !truth.is_empty() {
            s.push_str(
                "<h3>True parameters of the synthetic trial</h3><p class=\"note\">The values the trial was made with (a fit should find them).</p>",
            );
            let rows: Vec<Vec<String>> = truth
                .iter()
                .map(|(k, v)| vec![esc(k.trim_start_matches("truth.")), esc(v)])
                .collect();
            s.push_str(&table(&["parameter", "value"], &rows));
        }
        if !other.is_empty() {
            s.push_str("<h3>Other metadata of the log</h3>");
            let rows: Vec<Vec<String>> = other.iter().map(|(k, v)| vec![esc(k), esc(v)]).collect();
            s.push_str(&table(&["key", "value"], &rows));
        }
    }
    if let Some(a) = &t.analysis {
        s.push_str("<h2>Channels</h2>");
        let rows: Vec<Vec<String>> = a
            .channels
            .iter()
            .map(|c| {
                let peaks = c
                    .peaks
                    .iter()
                    .map(|q| match q.coherence {
                        Some(g) => format!("{:.2} Hz (γ² {:.2})", q.freq_hz, g),
                        None => format!("{:.2} Hz", q.freq_hz),
                    })
                    .collect::<Vec<_>>()
                    .join(", ");
                // mean and std in the unit the log used (what the user wrote), std also in SI
                let factor =
                    crate::units::Unit::parse(&c.source_unit).map_or(1.0, |u| u.to_si_factor());
                vec![
                    esc(&c.name),
                    opt(c.x_m),
                    format!("{} {}", num(c.mean / factor), esc(&c.source_unit)),
                    format!("{} {}", num(c.std_source_unit), esc(&c.source_unit)),
                    format!("{} {}", num(c.std), esc(&c.unit)),
                    peaks,
                ]
            })
            .collect();
        s.push_str(&table(
            &[
                "channel",
                "x [m]",
                "mean (log unit)",
                "std (log unit)",
                "std (SI)",
                "peaks 0.5–12 Hz (coherence with the reference)",
            ],
            &rows,
        ));
        let _ = writeln!(
            s,
            "<p>Reference channel: <b>{}</b>. Fore/aft phase of S(p_aft, p_fwd) at f2: {}.</p>",
            esc(a.reference.as_deref().unwrap_or("none")),
            a.fore_aft_phase_deg
                .map_or("–".into(), |d| format!("{d:.0}°"))
        );
        s.push_str(&resonances_section(
            a,
            &t.model_modes,
            t.model_modes_note.as_deref(),
        ));
        if !a.comfort.is_empty() {
            s.push_str("<h2>Comfort (ISO 2631-1)</h2>");
            let rows: Vec<Vec<String>> = a
                .comfort
                .iter()
                .map(|c| {
                    vec![
                        esc(&c.channel),
                        esc(c.station.as_deref().unwrap_or("–")),
                        num(c.a_rms),
                        num(c.a_wk),
                        esc(&c.reaction),
                        num(c.a_wf),
                        num(c.msdv),
                    ]
                })
                .collect();
            s.push_str(&table(
                &[
                    "accelerometer",
                    "station",
                    "rms [m/s²]",
                    "Wk rms [m/s²]",
                    "comfort reaction (Wk)",
                    "Wf rms [m/s²]",
                    "MSDV over the trial [m/s^1.5]",
                ],
                &rows,
            ));
            let _ = writeln!(
                s,
                "<p class=\"note\">Weighted rms a_w = √∫|W(f)|²S(f) df from Welch spectra with {}-sample segments; \
W from the ISO 2631-1 analog transfer functions. MSDV = a_w(Wf)·√T for the trial's duration.</p>",
                a.comfort_nperseg
            );
        }
    }
    if !t.figures.is_empty() {
        s.push_str("<h2>Spectra</h2>");
        for f in &t.figures {
            let _ = write!(
                s,
                "<figure><a href=\"{0}\" target=\"_blank\" title=\"open full size\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1} (click to open full size)</figcaption></figure>",
                esc(&f.file),
                esc(&f.caption)
            );
        }
        s.push('\n');
    }
    if let Some(fit) = &t.fit {
        let _ = write!(
            s,
            "<h2>Calibration</h2><p>Objective {} over {}–{} Hz; χ²/dof {:.2}; {} of {} starts reached the best.{}</p>{}",
            esc(&fit.objective),
            fit.band_hz.0,
            fit.band_hz.1,
            fit.chi2_per_dof,
            fit.starts.1,
            fit.starts.0,
            fit.condition
                .map_or_else(String::new, |c| format!(" Condition: {}.", esc(&c.to_string()))),
            verdict_html(&fit.verdict)
        );
        if fit.leave_one_out.is_none() && p.settings.share.is_some() {
            s.push_str("<p>Leave-one-out: made when the parts of this report are merged (it needs the other trials' fits).</p>");
        }
        if let Some(l) = &fit.leave_one_out {
            let values = l
                .values
                .iter()
                .map(|(k, v)| format!("<code>{}</code> {}", esc(k), num(*v)))
                .collect::<Vec<_>>()
                .join(", ");
            let _ = write!(
                s,
                "<p>Leave-one-out: {} with the parameters pooled from {} ({values}; inverse-variance weighted by their misfit-aware standard errors, the sea estimated from this trial).</p>",
                match (l.chi2_per_dof, &l.error) {
                    (Some(c), _) if l.ok => format!("χ²/dof {c:.2}"),
                    (Some(c), _) => format!(
                        "<span class=\"flag\">χ²/dof {c:.2}: the other trials' parameters do not carry over to this one</span>"
                    ),
                    (None, e) => format!(
                        "<span class=\"flag\">not predicted: {}</span>",
                        esc(e.as_deref().unwrap_or(""))
                    ),
                },
                esc(&l.pooled_from.join(", "))
            );
        }
        let rows: Vec<Vec<String>> = fit
            .parameters
            .iter()
            .map(|e| {
                let mut flags = Vec::new();
                if e.not_identifiable {
                    flags.push("not identifiable");
                }
                if e.at_bound {
                    flags.push("at a bound");
                }
                vec![
                    format!("<code>{}</code>", esc(&e.path)),
                    num(e.value),
                    num(e.honest_std_error),
                    format!("[{}, {}]", num(e.honest_ci95.0), num(e.honest_ci95.1)),
                    format!("[{}, {}]", num(e.ci95.0), num(e.ci95.1)),
                    format!("<span class=\"flag\">{}</span>", flags.join(", ")),
                ]
            })
            .collect();
        s.push_str(&table(
            &[
                "parameter",
                "value",
                "std error (misfit-aware)",
                "95 % interval (misfit-aware)",
                "95 % interval (statistical)",
                "flags",
            ],
            &rows,
        ));
        s.push_str("<p class=\"note\">The misfit-aware interval widens the statistical one by the residuals' correlation across frequency (a model discrepancy, cobble's fit module); it is the one the summary table shows.</p>");
        if let Some(n) = &t.fit_note {
            let _ = write!(s, "<p class=\"note\">{}</p>", esc(n));
        }
    } else if let Some(n) = &t.fit_note {
        let _ = write!(s, "<h2>Calibration</h2><p class=\"note\">{}</p>", esc(n));
    }
    if !t.overlays.is_empty() {
        s.push_str("<h2>Model over measurement</h2>");
        for f in &t.overlays {
            let _ = write!(
                s,
                "<figure><a href=\"{0}\" target=\"_blank\" title=\"open full size\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1} (click to open full size)</figcaption></figure>",
                esc(&f.file),
                esc(&f.caption)
            );
        }
        s.push('\n');
    }
    if let Some(w) = &t.welch {
        let asked = p.settings.estimator.asked();
        let _ = writeln!(
            s,
            "<h2>Estimator</h2><div class=\"card\">{}{}</div>",
            esc(&w.to_string()),
            if asked.is_empty() {
                " (cobble's defaults)".to_string()
            } else {
                format!(" (as asked: <code>{}</code>)", esc(&asked))
            }
        );
    }
    let mut extra = Vec::new();
    if let Some(l) = &t.log {
        extra.push(("log".into(), format!("{} SHA-256 {}", l.path, l.sha256)));
    }
    if let Some(c) = &t.craft_file {
        extra.push((
            "craft file".into(),
            format!("{} SHA-256 {}", c.path, c.sha256),
        ));
    }
    s.push_str(&provenance_card(p, &extra));
    s.push_str("</body></html>\n");
    s
}

/// The verdict of a calibration: a line for `ok`, else the reasons as a list.
fn verdict_html(v: &crate::fit::Verdict) -> String {
    if v.is_ok() {
        return "<p class=\"verdict ok\">Verdict: ok.</p>".into();
    }
    let items: String = v
        .reasons()
        .iter()
        .map(|r| format!("<li>{}</li>", esc(r)))
        .collect();
    format!("<div class=\"verdict unreliable\"><p>Verdict: <b>fit unreliable</b>; the values below are not a calibration:</p><ul>{items}</ul></div>")
}

/// f1/f2 with their source, and the table of the modes the record shows.
fn resonances_section(
    a: &crate::report::analysis::Analysis,
    models: &[crate::report::ModelModes],
    models_note: Option<&str>,
) -> String {
    // the nearest root (in f_n, within 15 %) of the last model shown: the fitted craft's when
    // there is one
    let nearest = |f: f64| {
        models.last().and_then(|m| {
            m.roots
                .iter()
                .filter(|r| (r.f_n_hz - f).abs() <= 0.15 * f)
                .min_by(|x, y| (x.f_n_hz - f).abs().total_cmp(&(y.f_n_hz - f).abs()))
                .map(|r| format!("{:.3} Hz, ζ {:.3} ({})", r.f_n_hz, r.zeta, r.dominant))
        })
    };
    let mut s = String::from("<h2>Resonances and measured modes</h2>");
    let line = |name: &str, r: &Option<crate::report::analysis::Resonance>| match r {
        None => format!("<li>{name}: none found</li>"),
        Some(r) => format!(
            "<li>{name} = <b>{:.2} ± {}</b> Hz{} from the {}{}{}</li>",
            r.freq_hz,
            if r.se_hz.is_finite() {
                format!("{:.2}", r.se_hz)
            } else {
                "?".into()
            },
            r.zeta.map_or(String::new(), |z| format!(
                ", ζ = {z:.3}{}",
                r.zeta_se.map_or(String::new(), |e| format!(" ± {e:.3}"))
            )),
            esc(&r.source),
            r.coherence
                .map_or(String::new(), |g| format!(" (fore/aft γ² = {g:.2})")),
            if r.notes.is_empty() {
                String::new()
            } else {
                format!(
                    " <span class=\"flag\">— {}</span>",
                    esc(&r.notes.join("; "))
                )
            }
        ),
    };
    let _ = write!(
        s,
        "<ul>{}{}</ul>",
        line("f1 (heave/uniform pressure)", &a.f1),
        line("f2 (first acoustic mode)", &a.f2)
    );
    match (&a.modal, &a.modal_note) {
        (Some(m), _) => {
            if m.modes.is_empty() {
                s.push_str("<p>The identification found no mode that stays through the model orders: in waves the response follows the encounter spectrum rather than the craft's modes, and a record of a few minutes rarely shows the heavily damped ones (ζ ≈ 0.25); broadband noise without a resonance has no mode to find.</p>");
            } else {
                let rows: Vec<Vec<String>> = m
                    .modes
                    .iter()
                    .map(|x| {
                        vec![
                            format!("{:.3}", x.f_n_hz),
                            x.f_n_se_hz.map_or("–".into(), |v| format!("{v:.3}")),
                            format!("{:.3}", x.zeta),
                            x.zeta_se.map_or("–".into(), |v| format!("{v:.3}")),
                            x.fore_aft_phase_deg
                                .map_or("–".into(), |v| format!("{v:.0}°")),
                            {
                                // pressures on one line, accelerations on the next
                                let part = |acc: bool| {
                                    x.shape
                                        .iter()
                                        .filter(|c| c.channel.starts_with("acc") == acc)
                                        .map(|c| {
                                            esc(&format!(
                                                "{} {:.2}∠{:.0}°",
                                                c.channel, c.amplitude, c.phase_deg
                                            ))
                                        })
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                };
                                [part(false), part(true)]
                                    .into_iter()
                                    .filter(|v| !v.is_empty())
                                    .collect::<Vec<_>>()
                                    .join("<br>")
                            },
                            format!("{} / {} of {}", x.stable_poles, x.found_in, m.blocks),
                            esc(&nearest(x.f_n_hz).unwrap_or_else(|| "–".into())),
                            esc(&x.notes.join("; ")),
                        ]
                    })
                    .collect();
                s.push_str(&table(
                    &[
                        "f_n [Hz]",
                        "±",
                        "ζ",
                        "±",
                        "p_fwd vs p_aft",
                        "shape (magnitude rel. to the largest of its quantity, phase rel. to the reference)",
                        "stable poles / replicates",
                        "nearest model mode",
                        "notes",
                    ],
                    &rows,
                ));
                s = s.replacen("<table", "<div class=\"wide\"><table", 1);
                if let Some(i) = s.rfind("</table>") {
                    s.insert_str(i + "</table>".len(), "</div>");
                }
            }
            let _ = write!(
                s,
                "<p class=\"note\">Covariance-driven stochastic subspace identification of {} (each scaled to unit variance) at {:.0} Hz, {} block rows, orders 2–{}; a pole is stable when the previous order has one within {:.0} % in frequency, {:.0} % in damping and MAC ≥ {:.2}, a mode needs stable poles at {:.0} % of the orders; errors from a delete-one jackknife over {} stretches of the record. SSI assumes broadband excitation: a mode inside the sea's encounter band may be the sea's.</p>",
                esc(&m.channels.join(", ")),
                m.rate_hz,
                m.block_rows,
                m.max_order,
                100.0 * m.config.criteria.df_rel,
                100.0 * m.config.criteria.dzeta_rel,
                m.config.criteria.mac_min,
                100.0 * m.config.criteria.min_share,
                m.blocks
            );
        }
        (None, Some(note)) => {
            let _ = write!(s, "<p>No modal identification: {}.</p>", esc(note));
        }
        (None, None) => {}
    }
    for m in models {
        let rows: Vec<Vec<String>> = m
            .roots
            .iter()
            .map(|r| {
                vec![
                    format!("{:.3}", r.f_n_hz),
                    format!("{:.3}", r.f_d_hz),
                    format!("{:.3}", r.zeta),
                    format!(
                        "{} ({:.2}), {} ({:.2})",
                        esc(&r.dominant),
                        r.share,
                        esc(&r.second.0),
                        r.second.1
                    ),
                ]
            })
            .collect();
        let _ = write!(s, "<h3>The model's modes: {}</h3>", esc(&m.source));
        s.push_str(&table(
            &["f_n [Hz]", "f_d [Hz]", "ζ", "dominant (share), next"],
            &rows,
        ));
    }
    if let Some(n) = models_note {
        let _ = write!(s, "<p>No model modes: {}.</p>", esc(n));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(num(2.04567), "2.046");
        assert_eq!(num(204.567), "204.6");
        assert_eq!(num(7.1e-4), "7.100e-4");
        assert_eq!(num(0.0), "0");
    }
}
