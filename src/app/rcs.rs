//! `cobble rcs optimise`: the ride-control gain (and lag, or any `rcs.` key) that minimises a
//! response objective under stability constraints, with the predicted spectra before and after.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::condition::ConditionArgs;
use super::sweep::{check_condition_keys, condition_notes, enable_rcs_for, study_craft};
use super::Error;
use crate::craft::{set_number, Craft};
use crate::design::optimise::{optimise, Constraint, Objective, Optimum, Problem};
use crate::design::{evaluate, Axis, Evaluation};
use crate::model::channels::{craft_channels, map_channels};
use crate::plot::chart::{colors, Chart, Line};

/// What `cobble rcs optimise` is asked to do.
#[derive(Debug, Clone)]
pub struct RcsOptions {
    /// Craft file.
    pub craft: PathBuf,
    /// Parameter values applied first (a fit's `fitted.toml`).
    pub params: Option<PathBuf>,
    /// `--set` changes.
    pub sets: Vec<(String, f64)>,
    /// Condition overrides.
    pub condition: ConditionArgs,
    /// The objective.
    pub objective: Objective,
    /// The constraints.
    pub constraints: Vec<Constraint>,
    /// The keys optimised and their ranges (N: the coarse grid).
    pub axes: Vec<Axis>,
    /// Highest resonance considered [Hz].
    pub fmax_hz: f64,
    /// Output folder.
    pub out: PathBuf,
}

/// The result for the terminal and the verdict.
#[derive(Debug, Clone)]
pub struct RcsOutcome {
    /// Lines for the terminal.
    pub summary: String,
    /// `ok`, or the reasons the optimum is not an interior, unconstrained minimum.
    pub verdict: Vec<String>,
}

impl std::fmt::Display for RcsOutcome {
    /// The summary (which ends with the verdict).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.summary)
    }
}

impl super::Outcome for RcsOutcome {
    /// 0 for an `ok` verdict, [`super::EXIT_FIT_UNRELIABLE`] otherwise (an optimum at a bound,
    /// an active constraint, no improvement: the files are written either way), as `fit` does.
    fn exit_code(&self) -> u8 {
        if self.verdict == ["ok"] {
            0
        } else {
            super::EXIT_FIT_UNRELIABLE
        }
    }
}

const FILES: [&str; 6] = [
    "rcs.toml",
    "rcs.json",
    "rcs_spectra.png",
    "rcs_spectra.svg",
    "rcs_objective.png",
    "rcs_objective.svg",
];

/// Runs `cobble rcs optimise`.
pub fn run(opts: &RcsOptions) -> Result<RcsOutcome, Error> {
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.params.clone());
    let mut folder = crate::output::OutputFolder::open(&opts.out, &inputs)?;
    folder.check(&FILES.map(String::from))?;
    if opts.axes.is_empty() || opts.axes.len() > 2 {
        return Err(Error::Usage(
            "rcs optimise varies one or two keys (--vary rcs.gain=LO:HI:N [--vary rcs.bandwidth_hz=…])".into(),
        ));
    }
    if let Some(a) = opts.axes.iter().find(|a| !a.key.starts_with("rcs.")) {
        return Err(Error::Usage(format!(
            "--vary {}: rcs optimise varies the ride-control system's keys (rcs.gain, rcs.bandwidth_hz, …); vary other keys with cobble sweep",
            crate::text::quote_input(&a.key)
        )));
    }
    let mut notes = Vec::new();
    let base = study_craft(&opts.craft, opts.params.as_deref(), &opts.sets, &mut notes)?;
    opts.objective.check(&base).map_err(Error::Usage)?;
    let mut craft = base.clone();
    let keys: Vec<&str> = opts.axes.iter().map(|a| a.key.as_str()).collect();
    enable_rcs_for(&mut craft, &keys, &mut notes);
    check_condition_keys(&opts.axes, &opts.condition)?;
    // every key and both ends of its range must be accepted by the craft before computing
    crate::design::sweep::crafts(&craft, &opts.axes).map_err(Error::Usage)?;
    let cond_args = opts.condition.clone();
    let condition = move |c: &Craft| cond_args.condition(c).map_err(|e| e.to_string());
    let before = evaluate(&base, &opts.condition.condition(&base)?, None, opts.fmax_hz)
        .map_err(|e| Error::from(e).in_craft(&opts.craft))?;
    let problem = Problem {
        craft: &craft,
        condition: &condition,
        axes: &opts.axes,
        objective: &opts.objective,
        constraints: &opts.constraints,
        f_max_hz: opts.fmax_hz,
    };
    let opt = optimise(&problem).map_err(Error::Usage)?;
    let after = opt
        .best
        .evaluation
        .as_ref()
        .ok_or_else(|| Error::Internal("feasible optimum without an evaluation".into()))?;
    let mut verdict: Vec<String> = opt
        .at_bound
        .iter()
        .map(|k| format!("{k} at a bound of its range (widen --vary)"))
        .collect();
    verdict.extend(opt.active.iter().map(|c| format!("constraint {c} active")));
    let (v0, v1) = (
        opts.objective.value(&before).unwrap_or(f64::NAN),
        opts.objective.value(after).unwrap_or(f64::NAN),
    );
    if v1 >= v0 {
        verdict.push("no improvement on the craft as given".into());
    }
    if verdict.is_empty() {
        verdict.push("ok".into());
    }
    // the optimised craft
    let mut best_craft = craft.clone();
    for (a, v) in opts.axes.iter().zip(&opt.best.values) {
        best_craft = set_number(&best_craft, &a.key, *v).map_err(Error::Usage)?;
    }
    let cond_line = condition_notes(&base, &opts.condition, &[]).join("; ");
    let header = format!(
        "# cobble rcs optimise: {} minimised{}; {cond_line}\n# {}\n",
        opts.objective,
        opts.constraints
            .iter()
            .map(|c| format!(", {c}"))
            .collect::<String>(),
        opts.axes
            .iter()
            .zip(&opt.best.values)
            .map(|(a, v)| format!("{} = {v} (optimised over {}:{})", a.key, a.lo, a.hi))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let p = folder.file("rcs.toml")?;
    let body = header + &best_craft.to_toml();
    crate::atomic::write_atomic(&p, |w| std::io::Write::write_all(w, body.as_bytes()))?;
    let json = serde_json::json!({
        "cobble": env!("CARGO_PKG_VERSION"),
        "craft": opts.craft.display().to_string(),
        "params": opts.params.as_ref().map(|p| p.display().to_string()),
        "objective": opts.objective.to_string(),
        "unit": opts.objective.unit(),
        "constraints": opts.constraints.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
        "condition": cond_line,
        "notes": notes,
        "optimum": opts.axes.iter().zip(&opt.best.values).map(|(a, v)| (a.key.clone(), serde_json::json!(*v))).collect::<serde_json::Map<_, _>>(),
        "objective_before": v0,
        "objective_after": v1,
        "improvement_percent": 100.0 * (1.0 - v1 / v0),
        "min_damping_before": before.min_damping(),
        "min_damping_after": after.min_damping(),
        "max_re_root_after_per_s": after.max_re_root,
        "max_re_band_after_per_s": after.max_re_band,
        "verdict": verdict,
        "evaluations": opt.history.len(),
        "history": opt.history.iter().map(|c| serde_json::json!({
            "values": c.values, "objective": c.objective, "feasible": c.feasible,
            "min_damping": c.evaluation.as_ref().map(|e| e.min_damping()).filter(|z| z.is_finite()),
            "failure": c.failure,
        })).collect::<Vec<_>>(),
    });
    let p = folder.file("rcs.json")?;
    let body = serde_json::to_string_pretty(&json).map_err(|e| Error::Internal(e.to_string()))?;
    crate::atomic::write_atomic(&p, |w| std::io::Write::write_all(w, body.as_bytes()))?;
    let card = vec![
        format!("{} ({}); {cond_line}", base.name, opts.craft.display()),
        format!(
            "{} {:.4} → {:.4} {} ({:+.1} %); smallest damping ratio {:.3} → {:.3}; verdict: {}",
            opts.objective,
            v0,
            v1,
            opts.objective.unit(),
            -100.0 * (1.0 - v1 / v0),
            before.min_damping(),
            after.min_damping(),
            verdict.join("; ")
        ),
    ];
    let spectra = spectra_chart(
        &base,
        &best_craft,
        &before,
        after,
        &opts.objective,
        card.clone(),
    )?;
    let objective = objective_chart(&opts.axes[0], &opt, &opts.objective, v0, card);
    for ext in ["png", "svg"] {
        let p = folder.file(&format!("rcs_spectra.{ext}"))?;
        crate::plot::render(&spectra, &p)?;
        let p = folder.file(&format!("rcs_objective.{ext}"))?;
        crate::plot::render(&objective, &p)?;
    }
    folder.save()?;
    let mut summary = String::new();
    let _ = writeln!(summary, "{}: {cond_line}", base.name);
    for (a, v) in opts.axes.iter().zip(&opt.best.values) {
        let _ = writeln!(
            summary,
            "  {} = {v:.6e} (searched {}:{})",
            a.key, a.lo, a.hi
        );
    }
    let _ = writeln!(
        summary,
        "  {}: {v0:.5} → {v1:.5} {} ({:.1} % lower); smallest damping ratio {:.3} → {:.3}; {} evaluations",
        opts.objective,
        opts.objective.unit(),
        100.0 * (1.0 - v1 / v0),
        before.min_damping(),
        after.min_damping(),
        opt.history.len()
    );
    for n in &notes {
        let _ = writeln!(summary, "  {n}");
    }
    let _ = writeln!(summary, "  verdict: {}", verdict.join("; "));
    let _ = writeln!(summary, "  wrote {}", opts.out.display());
    Ok(RcsOutcome { summary, verdict })
}

/// The objective sensor's predicted auto-spectrum before and after (true signal, 0.1–20 Hz).
fn spectra_chart(
    base: &Craft,
    best: &Craft,
    before: &Evaluation,
    after: &Evaluation,
    objective: &Objective,
    card: Vec<String>,
) -> Result<Chart, Error> {
    let f: Vec<f64> = (0..=1990).map(|i| 0.1 + 0.01 * i as f64).collect();
    let psd = |craft: &Craft, ev: &Evaluation| -> Result<Vec<f64>, Error> {
        let ch = map_channels(craft, &craft_channels(craft))?;
        let c = ch
            .iter()
            .find(|c| c.name == objective.sensor)
            .ok_or_else(|| Error::Internal("objective sensor vanished".into()))?;
        let raos = ev.model.sea_raos(&ev.model.freeze(&ev.lin), &f)?;
        Ok(ev
            .model
            .sea_cross_spectrum(&raos, (&c.output, None), (&c.output, None))
            .iter()
            .map(|v| v.re)
            .collect())
    };
    let (s0, s1) = (psd(base, before)?, psd(best, after)?);
    let top = s0.iter().chain(&s1).copied().fold(0.0, f64::max);
    let unit = if objective.sensor.starts_with("p_") {
        "Pa²/Hz"
    } else if objective.sensor.starts_with("acc_") {
        "(m/s²)²/Hz"
    } else {
        "SI²/Hz"
    };
    Ok(Chart {
        title: format!(
            "Predicted spectrum of {} without and with the optimised ride control",
            objective.sensor
        ),
        x_desc: "encounter frequency [Hz]".into(),
        y_desc: format!("PSD [{unit}]"),
        y2_desc: None,
        x_range: (0.0, 20.0),
        y_range: (0.0, crate::plot::nice_max(top.max(1e-30))),
        y2_range: (0.0, 1.0),
        y2_step: None,
        lines: vec![
            Line {
                label: "craft as given".into(),
                x: f.clone(),
                y: s0,
                color: colors::BLUE,
                secondary: false,
                dashed: true,
            },
            Line {
                label: "optimised ride control".into(),
                x: f,
                y: s1,
                color: colors::ORANGE,
                secondary: false,
                dashed: false,
            },
        ],
        bands: vec![],
        hlines: vec![],
        alias_from: None,
        card,
        legend_low: false,
        markers: vec![],
        log_y: false,
    })
}

/// The objective against the first key over the coarse grid, with the refinement points.
fn objective_chart(
    axis: &Axis,
    opt: &Optimum,
    objective: &Objective,
    before: f64,
    card: Vec<String>,
) -> Chart {
    let mut pts: Vec<(f64, f64, bool)> = opt
        .history
        .iter()
        .filter_map(|c| c.objective.map(|v| (c.values[0], v, c.feasible)))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let feasible: Vec<&(f64, f64, bool)> = pts.iter().filter(|p| p.2).collect();
    let infeasible: Vec<&(f64, f64, bool)> = pts.iter().filter(|p| !p.2).collect();
    let top = pts.iter().map(|p| p.1).fold(before, f64::max);
    let mut lines = vec![Line {
        label: format!("{objective} (stable, constraints hold)"),
        x: feasible.iter().map(|p| p.0).collect(),
        y: feasible.iter().map(|p| p.1).collect(),
        color: colors::BLUE,
        secondary: false,
        dashed: false,
    }];
    if !infeasible.is_empty() {
        lines.push(Line {
            label: "unstable or constraint violated".into(),
            x: infeasible.iter().map(|p| p.0).collect(),
            y: infeasible.iter().map(|p| p.1).collect(),
            color: colors::RED,
            secondary: false,
            dashed: true,
        });
    }
    let best = opt.best.values[0];
    let vbest = opt.best.objective.unwrap_or(f64::NAN);
    lines.push(Line {
        label: format!("optimum {} = {best:.4e}", axis.key),
        x: vec![best, best],
        y: vec![0.0, vbest],
        color: colors::ORANGE,
        secondary: false,
        dashed: false,
    });
    Chart {
        title: format!("Objective {objective} against {}", axis.key),
        x_desc: axis.key.clone(),
        y_desc: format!("{objective} [{}]", objective.unit()),
        y2_desc: None,
        x_range: (axis.lo, axis.hi),
        y_range: (0.0, crate::plot::nice_max(top.max(1e-30))),
        y2_range: (0.0, 1.0),
        y2_step: None,
        lines,
        bands: vec![],
        hlines: vec![(before, "craft as given".into())],
        alias_from: None,
        card,
        legend_low: true,
        markers: vec![],
        log_y: false,
    }
}
