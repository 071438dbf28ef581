//! `cobble sweep`: the model over a grid of one or two craft keys, as tables and figures.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::condition::ConditionArgs;
use super::Error;
use crate::columns::{number, text, Column};
use crate::craft::Craft;
use crate::design::sweep::{crafts, run as run_grid};
use crate::design::{Axis, SweepPoint};
use crate::units::Quantity;

/// What `cobble sweep` is asked to do.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Craft file.
    pub craft: PathBuf,
    /// Parameter values to apply first (a fit's `fitted.toml`, or a partial TOML of keys).
    pub params: Option<PathBuf>,
    /// `--set KEY=VALUE` changes, after the parameters.
    pub sets: Vec<(String, f64)>,
    /// Condition overrides.
    pub condition: ConditionArgs,
    /// The swept keys (one or two).
    pub axes: Vec<Axis>,
    /// Highest resonance frequency listed [Hz].
    pub fmax_hz: f64,
    /// Output folder.
    pub out: PathBuf,
    /// Show a progress bar on the terminal.
    pub progress: bool,
}

/// What a sweep produced: the terminal summary and the points that failed.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// Lines for the terminal.
    pub summary: String,
    /// Grid points the model failed at: (values, reason).
    pub failed: Vec<(String, String)>,
}

impl std::fmt::Display for SweepOutcome {
    /// The summary, then the failed points.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.summary)?;
        super::write_failures(f, "grid points", &self.failed)
    }
}

impl super::Outcome for SweepOutcome {
    /// [`super::EXIT_BATCH_FAILURES`] when some failed.
    fn exit_code(&self) -> u8 {
        super::batch_code(&self.failed)
    }
}

/// The craft of `opts`: the file, its `--params`, its `--set` changes; and notes on where
/// values came from.
pub fn study_craft(
    craft_path: &Path,
    params: Option<&Path>,
    sets: &[(String, f64)],
    notes: &mut Vec<String>,
) -> Result<Craft, Error> {
    let mut craft = Craft::load(craft_path)?;
    if let Some(p) = params {
        let text = std::fs::read_to_string(p)
            .map_err(|e| Error::Usage(format!("{}: cannot read --params: {e}", p.display())))?;
        let v: toml::Value = toml::from_str(&text).map_err(|e| {
            Error::Usage(format!(
                "{}: {}",
                p.display(),
                crate::text::toml_error(&text, &e)
            ))
        })?;
        let leaves: Vec<(String, f64)> = crate::craft::numeric_leaves(&v)
            .into_iter()
            .filter(|(k, _)| k != "schema")
            .collect();
        if leaves.is_empty() {
            return Err(Error::Usage(format!(
                "{}: --params holds no numeric craft key",
                p.display()
            )));
        }
        let changed = leaves
            .iter()
            .filter(|(k, v)| crate::craft::get_number(&craft, k) != Some(*v))
            .count();
        craft = crate::craft::with_values(&craft, &leaves)
            .map_err(|e| Error::Usage(format!("{}: {e}", p.display())))?;
        notes.push(format!(
            "parameters from {} ({changed} of {} numeric keys differ from the craft file)",
            p.display(),
            leaves.len()
        ));
    }
    if !sets.is_empty() {
        craft = crate::craft::with_values(&craft, sets)
            .map_err(|e| Error::Usage(format!("--set {e}")))?;
        let list: Vec<String> = sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
        notes.push(format!("--set {}", list.join(", ")));
    }
    Ok(craft)
}

/// Refuses a swept key that an option also sets (the option would silently win or lose).
pub fn check_condition_keys(axes: &[Axis], cond: &ConditionArgs) -> Result<(), Error> {
    for a in axes {
        let clash = match a.key.as_str() {
            "operation.speed_kn" => cond.speed_kn.is_some().then_some("--speed-kn"),
            "sea.hs" => cond.hs.is_some().then_some("--hs"),
            "sea.tp" => cond.tp.is_some().then_some("--tp"),
            _ => None,
        };
        if let Some(opt) = clash {
            return Err(Error::Usage(format!(
                "--vary {a} and {opt} set the same value; drop one"
            )));
        }
    }
    Ok(())
}

/// Turns on a disabled `[rcs]` when a swept key is an `rcs.` key (else the sweep would show
/// nothing), with a note.
pub fn enable_rcs_for(craft: &mut Craft, keys: &[&str], notes: &mut Vec<String>) {
    if !craft.rcs.enabled && keys.iter().any(|k| k.starts_with("rcs.")) {
        craft.rcs.enabled = true;
        notes.push(
            "[rcs] enabled = false in the craft file: the vent is enabled for the study".into(),
        );
    }
}

/// Where the condition of a study comes from, for the card and the JSON.
pub fn condition_notes(craft: &Craft, cond: &ConditionArgs, axes: &[Axis]) -> Vec<String> {
    let swept = |k: &str| axes.iter().any(|a| a.key == k);
    let src = |given: Option<f64>, key: &str, value: f64, unit: &str| match given {
        Some(v) => format!("{v} {unit} (option)"),
        None if swept(key) => "swept".into(),
        None => format!("{value} {unit} (craft file {key})"),
    };
    vec![format!(
        "speed {}, Hs {}, Tp {}, spectrum {}",
        src(
            cond.speed_kn,
            "operation.speed_kn",
            craft.operation.speed_kn,
            "kn"
        ),
        src(cond.hs, "sea.hs", craft.sea.hs, "m"),
        src(cond.tp, "sea.tp", craft.sea.tp, "s"),
        match cond.spectrum.unwrap_or(craft.sea.spectrum) {
            crate::craft::SpectrumKind::Pm => "pm",
            crate::craft::SpectrumKind::Jonswap => "jonswap",
        }
    )]
}

/// The files a sweep writes.
fn file_names(axes: &[Axis], first: Option<&crate::design::Evaluation>) -> Vec<String> {
    let mut names: Vec<String> = [
        "sweep.csv",
        "sweep.parquet",
        "sweep_roots.csv",
        "sweep.json",
    ]
    .map(String::from)
    .to_vec();
    if let Some(ev) = first {
        for stem in figure_stems(axes, ev) {
            names.push(format!("{stem}.png"));
            names.push(format!("{stem}.svg"));
        }
    }
    names
}

fn figure_stems(axes: &[Axis], ev: &crate::design::Evaluation) -> Vec<String> {
    let groups = crate::plot::sweep::groups(ev);
    if axes.len() == 1 {
        groups.into_iter().map(|g| g.0).collect()
    } else {
        map_stats(ev)
            .into_iter()
            .map(|s| format!("sweep_map_{}", s.stem))
            .collect()
    }
}

/// The statistics mapped over a two-key grid: every pressure std, every Wk rms, the smallest
/// damping ratio.
fn map_stats(ev: &crate::design::Evaluation) -> Vec<crate::plot::sweep::Stat> {
    crate::plot::sweep::groups(ev)
        .into_iter()
        .flat_map(|g| {
            let keep_all = g.0 == "sweep_pressure" || g.0 == "sweep_comfort";
            g.3.into_iter()
                .filter(move |s| keep_all || s.stem == "min_damping")
        })
        .collect()
}

/// Runs `cobble sweep`.
pub fn run(opts: &SweepOptions) -> Result<SweepOutcome, Error> {
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.params.clone());
    let mut folder = crate::output::OutputFolder::open(&opts.out, &inputs)?;
    folder.check(&file_names(&opts.axes, None))?;
    let mut notes = Vec::new();
    let mut craft = study_craft(&opts.craft, opts.params.as_deref(), &opts.sets, &mut notes)?;
    let keys: Vec<&str> = opts.axes.iter().map(|a| a.key.as_str()).collect();
    enable_rcs_for(&mut craft, &keys, &mut notes);
    check_condition_keys(&opts.axes, &opts.condition)?;
    let grid = crafts(&craft, &opts.axes).map_err(Error::Usage)?;
    let cond_args = opts.condition.clone();
    let condition = move |c: &Craft| cond_args.condition(c).map_err(|e| e.to_string());
    let bar = opts.progress.then(|| {
        let b = indicatif::ProgressBar::new(grid.len() as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("sweep {bar:30} {pos}/{len} {eta}")
        {
            b.set_style(style);
        }
        b
    });
    let progress = |i: usize| {
        if let Some(b) = &bar {
            b.set_position(i as u64);
        }
    };
    let points = run_grid(&grid, &condition, opts.fmax_hz, &progress);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let first = points.iter().find_map(|p| p.outcome.as_ref().ok());
    folder.check(&file_names(&opts.axes, first))?;
    let mut card = vec![format!(
        "{} ({}); {}",
        craft.name,
        opts.craft.display(),
        condition_notes(&craft, &opts.condition, &opts.axes).join("; ")
    )];
    card.extend(notes.iter().cloned());
    // tables
    let cols = columns(&opts.axes, &points);
    let path = folder.file("sweep.csv")?;
    crate::atomic::write_atomic(&path, |w| crate::columns::write_csv(&cols, w))?;
    let path = folder.file("sweep.parquet")?;
    crate::atomic::write_atomic(&path, |w| crate::columns::write_parquet(&cols, w))?;
    let roots = root_columns(&opts.axes, &points);
    let path = folder.file("sweep_roots.csv")?;
    crate::atomic::write_atomic(&path, |w| crate::columns::write_csv(&roots, w))?;
    let json = serde_json::json!({
        "cobble": env!("CARGO_PKG_VERSION"),
        "craft": opts.craft.display().to_string(),
        "params": opts.params.as_ref().map(|p| p.display().to_string()),
        "set": opts.sets.iter().map(|(k, v)| (k.clone(), *v)).collect::<BTreeMap<_, _>>(),
        "vary": opts.axes.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
        "condition": condition_notes(&craft, &opts.condition, &opts.axes),
        "notes": notes,
        "statistics": "true signals (no recording chain), integrated over the craft's [solver] grid",
        "points": points.len(),
        "failed": points.iter().filter(|p| p.outcome.is_err()).count(),
    });
    let path = folder.file("sweep.json")?;
    let body = serde_json::to_string_pretty(&json).map_err(|e| Error::Internal(e.to_string()))?;
    crate::atomic::write_atomic(&path, |w| std::io::Write::write_all(w, body.as_bytes()))?;
    // figures
    if let Some(ev) = first {
        if opts.axes.len() == 1 {
            for (stem, title, y, stats) in crate::plot::sweep::groups(ev) {
                let chart = crate::plot::sweep::line_chart(
                    &opts.axes[0],
                    &points,
                    &title,
                    &y,
                    &stats,
                    card.clone(),
                );
                for ext in ["png", "svg"] {
                    let p = folder.file(&format!("{stem}.{ext}"))?;
                    crate::plot::render(&chart, &p)?;
                }
            }
        } else {
            for stat in map_stats(ev) {
                let m = crate::plot::sweep::map(&opts.axes, &points, &stat, card.clone());
                for ext in ["png", "svg"] {
                    let p = folder.file(&format!("sweep_map_{}.{ext}", stat.stem))?;
                    crate::plot::render(&m, &p)?;
                }
            }
        }
    }
    folder.save()?;
    let failed: Vec<(String, String)> = points
        .iter()
        .filter_map(|p| {
            p.outcome.as_ref().err().map(|e| {
                let v: Vec<String> = opts
                    .axes
                    .iter()
                    .zip(&p.values)
                    .map(|(a, v)| format!("{}={v}", a.key))
                    .collect();
                (v.join(", "), e.clone())
            })
        })
        .collect();
    let mut summary = String::new();
    let _ = writeln!(
        summary,
        "swept {} over {} points ({} ok) into {}",
        opts.axes
            .iter()
            .map(|a| a.to_string())
            .collect::<Vec<_>>()
            .join(" × "),
        points.len(),
        points.len() - failed.len(),
        opts.out.display()
    );
    for line in &card {
        let _ = writeln!(summary, "  {line}");
    }
    Ok(SweepOutcome { summary, failed })
}

fn unit_suffix(q: Quantity) -> &'static str {
    match q {
        Quantity::Pressure => "pa",
        Quantity::Acceleration => "mps2",
        Quantity::Length => "m",
        Quantity::Angle => "rad",
        _ => "si",
    }
}

/// One column per swept key, its value at each of `points`.
fn key_columns<'a>(
    axes: &[Axis],
    points: impl Iterator<Item = &'a SweepPoint> + Clone,
) -> Vec<Column> {
    axes.iter()
        .enumerate()
        .map(|(i, a)| {
            number(
                &a.key,
                &a.key,
                points.clone().map(|p| Some(p.values[i])).collect(),
            )
        })
        .collect()
}

/// The sweep table: one row per grid point.
pub fn columns(axes: &[Axis], points: &[SweepPoint]) -> Vec<Column> {
    let mut cols = key_columns(axes, points.iter());
    cols.push(text(
        "status",
        "status",
        points
            .iter()
            .map(|p| {
                Some(
                    p.outcome
                        .as_ref()
                        .err()
                        .cloned()
                        .unwrap_or_else(|| "ok".into()),
                )
            })
            .collect(),
    ));
    let mut stats: Vec<(String, crate::plot::sweep::Getter)> = vec![
        ("sigma_stern_m".into(), Box::new(|e| Some(e.lin.sigma[0]))),
        ("sigma_bow_m".into(), Box::new(|e| Some(e.lin.sigma[1]))),
        ("z_m_stern_m".into(), Box::new(|e| Some(e.lin.z_m[0]))),
        ("z_m_bow_m".into(), Box::new(|e| Some(e.lin.z_m[1]))),
        ("n_r_stern".into(), Box::new(|e| Some(e.lin.n_r[0]))),
        ("n_r_bow".into(), Box::new(|e| Some(e.lin.n_r[1]))),
        ("a_bar_stern_m2".into(), Box::new(|e| Some(e.lin.a_bar[0]))),
        ("a_bar_bow_m2".into(), Box::new(|e| Some(e.lin.a_bar[1]))),
        (
            "df_iterations".into(),
            Box::new(|e| Some(e.lin.iterations as f64)),
        ),
        (
            "vent_n_sat".into(),
            Box::new(|e| e.model.consts.rcs.as_ref().map(|_| e.lin.vent.n_sat)),
        ),
        (
            "vent_mean_area_m2".into(),
            Box::new(|e| e.model.consts.rcs.as_ref().map(|_| e.lin.vent.mean_area)),
        ),
        (
            "max_re_root_per_s".into(),
            Box::new(|e| Some(e.max_re_root)),
        ),
        (
            "max_re_band_per_s".into(),
            Box::new(|e| Some(e.max_re_band)),
        ),
        (
            "min_damping".into(),
            Box::new(|e| Some(e.min_damping()).filter(|z| z.is_finite())),
        ),
        (
            "heave_f_hz".into(),
            Box::new(|e| e.heave_root().map(|r| r.f_d_hz)),
        ),
        (
            "heave_zeta".into(),
            Box::new(|e| e.heave_root().map(|r| r.zeta)),
        ),
        (
            "mode1_f_hz".into(),
            Box::new(|e| e.root("mode 1").map(|r| r.f_d_hz)),
        ),
        (
            "mode1_zeta".into(),
            Box::new(|e| e.root("mode 1").map(|r| r.zeta)),
        ),
    ];
    if let Some(ev) = points.iter().find_map(|p| p.outcome.as_ref().ok()) {
        for s in &ev.sensors {
            let n = s.name.clone();
            stats.push((
                format!("{}_std_{}", s.name, unit_suffix(s.quantity)),
                Box::new(move |e| e.sensor(&n).map(|s| s.std)),
            ));
            if s.wk_rms.is_some() {
                let n = s.name.clone();
                stats.push((
                    format!("{}_wk_rms_mps2", s.name),
                    Box::new(move |e| e.sensor(&n).and_then(|s| s.wk_rms)),
                ));
                let n = s.name.clone();
                stats.push((
                    format!("{}_wf_rms_mps2", s.name),
                    Box::new(move |e| e.sensor(&n).and_then(|s| s.wf_rms)),
                ));
            }
        }
    }
    stats.push(("leak_stern_m3s".into(), Box::new(|e| Some(e.leak_m3s[0]))));
    stats.push(("leak_bow_m3s".into(), Box::new(|e| Some(e.leak_m3s[1]))));
    stats.push(("vent_flow_m3s".into(), Box::new(|e| Some(e.vent_flow_m3s))));
    stats.push(("fan_flow_m3s".into(), Box::new(|e| Some(e.fan_flow_m3s))));
    stats.push((
        "fan_power_kw".into(),
        Box::new(|e| Some(e.fan_power_w / 1e3)),
    ));
    let stable = text(
        "stable",
        "stable",
        points
            .iter()
            .map(|p| {
                p.outcome
                    .as_ref()
                    .ok()
                    .map(|e| if e.is_stable() { "yes" } else { "no" }.to_string())
            })
            .collect(),
    );
    for (name, get) in &stats {
        cols.push(number(
            name,
            name,
            points
                .iter()
                .map(|p| p.outcome.as_ref().ok().and_then(get))
                .collect(),
        ));
        if name == "max_re_band_per_s" {
            cols.push(stable.clone());
        }
    }
    cols
}

/// The roots table: one row per grid point and resonance.
pub fn root_columns(axes: &[Axis], points: &[SweepPoint]) -> Vec<Column> {
    let rows: Vec<(&SweepPoint, usize, &crate::model::modes::Root)> = points
        .iter()
        .filter_map(|p| p.outcome.as_ref().ok().map(|e| (p, e)))
        .flat_map(|(p, e)| e.roots.iter().enumerate().map(move |(i, r)| (p, i, r)))
        .collect();
    let mut cols = key_columns(axes, rows.iter().map(|r| r.0));
    let num = |name: &str, f: &dyn Fn(&crate::model::modes::Root) -> f64| {
        number(name, name, rows.iter().map(|r| Some(f(r.2))).collect())
    };
    cols.push(number(
        "root",
        "root",
        rows.iter().map(|r| Some(r.1 as f64)).collect(),
    ));
    cols.push(num("f_d_hz", &|r| r.f_d_hz));
    cols.push(num("f_n_hz", &|r| r.f_n_hz));
    cols.push(num("zeta", &|r| r.zeta));
    cols.push(num("re_per_s", &|r| r.re));
    cols.push(text(
        "dominant",
        "dominant",
        rows.iter().map(|r| Some(r.2.dominant.clone())).collect(),
    ));
    cols.push(num("share", &|r| r.share));
    cols.push(text(
        "second",
        "second",
        rows.iter().map(|r| Some(r.2.second.0.clone())).collect(),
    ));
    cols.push(num("second_share", &|r| r.second.1));
    cols
}
