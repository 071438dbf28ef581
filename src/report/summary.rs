//! The summary table of a report: one row per trial, the same columns in `index.html`,
//! `summary.csv` and `summary.parquet` (for polars/pandas users).

use super::TrialRecord;
use crate::columns::{number, text};
pub use crate::columns::{to_batch, write_csv, write_parquet, Column, Values};

/// The folder of the rows whose craft is not known, as Hive names it.
pub const NO_CRAFT_PARTITION: &str = "__HIVE_DEFAULT_PARTITION__";

/// The summary split by craft for a Hive-partitioned dataset (`summary/craft=<name>/`, the
/// layout DuckDB, Spark, polars and pyarrow read as one table with `craft` restored from the
/// folder names): each partition's folder name and its rows without the `craft` column, in
/// order of first appearance. A craft name is percent-encoded (RFC 3986 unreserved characters
/// kept), so any name makes one safe folder and reads back unchanged.
pub fn by_craft(cols: &[Column]) -> Vec<(String, Vec<Column>)> {
    let Some(craft) = cols.iter().find(|c| c.name == "craft") else {
        return Vec::new();
    };
    let Values::Text(names) = &craft.values else {
        return Vec::new();
    };
    let mut parts: Vec<(Option<&str>, Vec<usize>)> = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let n = n.as_deref().filter(|s| !s.is_empty());
        match parts.iter_mut().find(|p| p.0 == n) {
            Some(p) => p.1.push(i),
            None => parts.push((n, vec![i])),
        }
    }
    parts
        .into_iter()
        .map(|(name, rows)| {
            let dir = format!(
                "craft={}",
                name.map_or_else(|| NO_CRAFT_PARTITION.to_string(), percent_encode)
            );
            let cols = cols
                .iter()
                .filter(|c| c.name != "craft")
                .map(|c| c.rows(&rows))
                .collect();
            (dir, cols)
        })
        .collect()
}

/// `text` with every byte outside RFC 3986's unreserved set (`A–Z a–z 0–9 - . _ ~`) as `%XX`.
fn percent_encode(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for b in text.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    if s == "." || s == ".." {
        // a dot name would not make a folder of its own
        s = s.replace('.', "%2E");
    }
    s
}

/// The summary columns of `records`. Fitted parameters add three columns each (value and the
/// 95 % interval); the union over trials, in first-seen order.
pub fn columns(records: &[TrialRecord]) -> Vec<Column> {
    let md = |f: &dyn Fn(&TrialRecord) -> Option<f64>| records.iter().map(f).collect();
    let station = |st: &'static str, wk: bool| -> Vec<Option<f64>> {
        records
            .iter()
            .map(|r| {
                r.analysis.as_ref().and_then(|a| {
                    a.comfort
                        .iter()
                        .find(|c| c.station.as_deref() == Some(st))
                        .map(|c| if wk { c.a_wk } else { c.a_rms })
                })
            })
            .collect()
    };
    let res = |k: usize, r: &TrialRecord| {
        r.analysis
            .as_ref()
            .and_then(|a| if k == 0 { a.f1.clone() } else { a.f2.clone() })
    };
    let resonance = |k: usize| -> Vec<Option<f64>> {
        records
            .iter()
            .map(|r| res(k, r).map(|x| x.freq_hz))
            .collect()
    };
    let resonance_se = |k: usize| -> Vec<Option<f64>> {
        records
            .iter()
            .map(|r| res(k, r).map(|x| x.se_hz).filter(|v| v.is_finite()))
            .collect()
    };
    let resonance_source = |k: usize| -> Vec<Option<String>> {
        records
            .iter()
            .map(|r| {
                res(k, r).map(|x| {
                    if x.notes.is_empty() {
                        x.source
                    } else {
                        format!("{} ({})", x.source, x.notes.join("; "))
                    }
                })
            })
            .collect()
    };
    let mut cols = vec![
        text(
            "trial",
            "trial",
            records.iter().map(|r| Some(r.name.clone())).collect(),
        ),
        text(
            "status",
            "status",
            records
                .iter()
                .map(|r| Some(r.status()))
                .collect(),
        ),
        text(
            "craft",
            "craft",
            records
                .iter()
                .map(|r| r.metadata.as_ref().and_then(|m| m.craft.clone()))
                .collect(),
        ),
        text(
            "seal",
            "seal",
            records
                .iter()
                .map(|r| {
                    r.metadata.as_ref().and_then(|m| {
                        m.seal_type.map(|s| {
                            match s {
                                crate::trial::SealType::Bag => "bag",
                                crate::trial::SealType::Panel => "panel",
                            }
                            .to_string()
                        })
                    })
                })
                .collect(),
        ),
        number(
            "speed_kn",
            "speed [kn]",
            md(&|r| r.metadata.as_ref().and_then(|m| m.speed_kn)),
        )
        .in_group("condition")
        .decimals(0),
        number(
            "hs_m",
            "Hs [m]",
            md(&|r| r.metadata.as_ref().and_then(|m| m.hs_m)),
        )
        .in_group("condition")
        .decimals(2)
        .titled("significant wave height as the trial states it (an observer's estimate), not computed by cobble"),
        number(
            "p0_mmwc",
            "p0 [mmWc]",
            md(&|r| {
                r.metadata
                    .as_ref()
                    .and_then(|m| m.p0_pa)
                    .map(super::analysis::mmwc)
            }),
        )
        .in_group("condition")
        .decimals(0)
        .titled("mean cushion pressure as the trial states it"),
        number("duration_s", "duration [s]", md(&|r| r.duration_s))
            .in_group("condition")
            .decimals(0),
        number("acc_bow_rms_mps2", "bow", station("bow", false)),
        number("acc_cg_rms_mps2", "CG", station("cg", false)),
        number("acc_stern_rms_mps2", "stern", station("stern", false)),
        number("acc_bow_wk_mps2", "bow", station("bow", true)),
        number("acc_cg_wk_mps2", "CG", station("cg", true)),
        number("acc_stern_wk_mps2", "stern", station("stern", true)),
        number("f1_hz", "f1 [Hz]", resonance(0))
            .in_group("resonances")
            .decimals(2)
            .titled("heave/uniform-pressure resonance: the identified mode (SSI), else the peak of the in-phase fore/aft co-spectrum"),
        number("f1_se_hz", "± [Hz]", resonance_se(0))
            .in_group("resonances")
            .decimals(2)
            .titled("standard error of f1: jackknife for a mode, half a bin for a peak"),
        text("f1_source", "f1 from", resonance_source(0))
            .in_group("resonances")
            .titled("where f1 came from, and what limits it"),
        number("f2_hz", "f2 [Hz]", resonance(1))
            .in_group("resonances")
            .decimals(2)
            .titled("first acoustic resonance: the identified antiphase mode (SSI), else the peak of the antiphase fore/aft co-spectrum"),
        number("f2_se_hz", "± [Hz]", resonance_se(1))
            .in_group("resonances")
            .decimals(2)
            .titled("standard error of f2"),
        text("f2_source", "f2 from", resonance_source(1))
            .in_group("resonances")
            .titled("where f2 came from, and what limits it"),
        number(
            "fore_aft_phase_deg",
            "phase at f2 [°]",
            md(&|r| r.analysis.as_ref().and_then(|a| a.fore_aft_phase_deg)),
        )
        .in_group("resonances")
        .decimals(0)
        .titled("phase of S(p_aft, p_fwd) over ±0.25 Hz around f2"),
    ];
    for c in cols.iter_mut() {
        if c.name.starts_with("acc_") {
            let wk = c.name.contains("_wk_");
            c.group = if wk {
                "Wk-weighted rms [m/s²]".into()
            } else {
                "rms acceleration [m/s²]".into()
            };
            c.decimals = Some(2);
            c.title = if wk {
                "ISO 2631-1 Wk-weighted rms vertical acceleration".into()
            } else {
                "std of the vertical acceleration".into()
            };
        }
    }
    let mut params: Vec<String> = Vec::new();
    for r in records {
        for p in r.fit.iter().flat_map(|f| &f.parameters) {
            if !params.contains(&p.path) {
                params.push(p.path.clone());
            }
        }
    }
    for p in &params {
        let get = |k: usize| -> Vec<Option<f64>> {
            records
                .iter()
                .map(|r| {
                    r.fit
                        .as_ref()
                        .and_then(|f| f.parameters.iter().find(|e| &e.path == p))
                        .map(|e| [e.value, e.honest_ci95.0, e.honest_ci95.1][k])
                })
                .collect()
        };
        let short = p.rsplit('.').next().unwrap_or(p);
        cols.push(
            number(&format!("fit:{p}"), short, get(0))
                .in_group("fit: value, 95 % interval")
                .titled(&format!(
                    "{p}: fitted value; below it the misfit-aware 95 % interval relative to the value"
                )),
        );
        cols.push(number(&format!("fit:{p}:lo95"), "", get(1)));
        cols.push(number(&format!("fit:{p}:hi95"), "", get(2)));
    }
    if records.iter().any(|r| r.fit.is_some()) {
        let chi2 = |loo: bool| -> Vec<Option<f64>> {
            records
                .iter()
                .map(|r| {
                    let f = r.fit.as_ref()?;
                    if loo {
                        f.leave_one_out.as_ref()?.chi2_per_dof
                    } else {
                        Some(f.chi2_per_dof)
                    }
                })
                .collect()
        };
        cols.push(
            number("fit:chi2_per_dof", "fit", chi2(false))
                .in_group("χ²/dof")
                .decimals(2)
                .titled("χ²/dof of the trial's own fit"),
        );
        cols.push(
            number("fit:loo_chi2_per_dof", "leave-one-out", chi2(true))
                .in_group("χ²/dof")
                .decimals(2)
                .titled("χ²/dof of the trial predicted by the pooled fits of the other trials of its craft (nothing fitted to it but its sea); above 3: the parameters do not carry over"),
        );
    }
    cols.push(text(
        "error",
        "error",
        records.iter().map(|r| r.error.clone()).collect(),
    ));
    cols
}
