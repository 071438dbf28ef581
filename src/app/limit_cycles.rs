//! `cobble limit-cycles`: for each value of a craft key, the linear stability, the time-domain
//! outcome of a small perturbation in calm water and the harmonic-balance prediction, as a
//! table, a JSON summary and a bifurcation figure.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::condition::ConditionArgs;
use super::Error;
use crate::columns::{number, text, Column};
use crate::design::limit_cycles::{run as run_study, Study, Watch, PERTURBATION_MU0};
use crate::design::Axis;

/// What `cobble limit-cycles` is asked to do.
#[derive(Debug, Clone)]
pub struct LimitCycleOptions {
    /// Craft file.
    pub craft: PathBuf,
    /// Parameter values to apply first.
    pub params: Option<PathBuf>,
    /// `--set` changes.
    pub sets: Vec<(String, f64)>,
    /// Speed override (the sea is calm).
    pub condition: ConditionArgs,
    /// The swept key.
    pub axis: Axis,
    /// Time-domain duration per value [s].
    pub duration_s: f64,
    /// Highest root frequency considered [Hz].
    pub fmax_hz: f64,
    /// Output folder.
    pub out: PathBuf,
}

/// What a study produced.
#[derive(Debug, Clone)]
pub struct LimitCycleOutcome {
    /// Lines for the terminal.
    pub summary: String,
    /// Values the model failed at: (value, reason).
    pub failed: Vec<(f64, String)>,
}

impl std::fmt::Display for LimitCycleOutcome {
    /// The summary, then the failed points.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.summary)?;
        super::write_failures(f, "values", &self.failed)
    }
}

impl super::Outcome for LimitCycleOutcome {
    /// [`super::EXIT_BATCH_FAILURES`] when some failed.
    fn exit_code(&self) -> u8 {
        super::batch_code(&self.failed)
    }
}

const FILES: [&str; 4] = [
    "limit_cycles.csv",
    "limit_cycles.json",
    "limit_cycles.png",
    "limit_cycles.svg",
];

/// The table of `study`: one row per value, the columns (amplitudes as std).
fn columns(study: &Study) -> Vec<Column> {
    let get = |f: &dyn Fn(&crate::design::limit_cycles::CyclePoint) -> Option<f64>| {
        study
            .points
            .iter()
            .map(|(_, p)| p.as_ref().ok().and_then(f))
            .collect::<Vec<_>>()
    };
    vec![
        number(
            "value",
            "value",
            study.points.iter().map(|p| Some(p.0)).collect(),
        ),
        number(
            "max_re_root_per_s",
            "max Re(s) [1/s]",
            get(&|p| Some(p.max_re_per_s)),
        ),
        number(
            "root_freq_hz",
            "its frequency [Hz]",
            get(&|p| Some(p.root_freq_hz)),
        ),
        text(
            "outcome",
            "time domain",
            study
                .points
                .iter()
                .map(|(_, p)| {
                    Some(match p {
                        Ok(p) => p.run.outcome.to_string(),
                        Err(_) => "failed".into(),
                    })
                })
                .collect(),
        ),
        number(
            "amplitude_p_aft_pa",
            "std p [Pa]",
            get(&|p| p.run.amplitude_pa),
        ),
        number(
            "amplitude_heave_m",
            "std heave [m]",
            get(&|p| p.run.amplitude_heave_m),
        ),
        number("freq_hz", "cycle [Hz]", get(&|p| p.run.freq_hz)),
        number(
            "hb_amplitude_p_aft_pa",
            "HB std p [Pa]",
            get(&|p| p.hb.map(|h| h.0)),
        ),
        number("hb_freq_hz", "HB [Hz]", get(&|p| p.hb.map(|h| h.1))),
        number(
            "growth_rate_per_s",
            "initial growth [1/s]",
            get(&|p| Some(p.run.growth_per_s)),
        ),
    ]
}

/// The reference pressure tap: the craft's `p_aft` sensor, else the stern end.
fn reference_x(craft: &crate::craft::Craft) -> (f64, String) {
    match craft.sensors.get("p_aft") {
        Some(crate::craft::SensorPos::At(x)) => (*x, format!("p_aft at x = {x} m")),
        _ => {
            let x = -craft.cushion.length / 2.0;
            (
                x,
                format!("the stern end x = {x} m (the craft has no p_aft sensor)"),
            )
        }
    }
}

/// Runs `cobble limit-cycles`.
pub fn run(opts: &LimitCycleOptions) -> Result<LimitCycleOutcome, Error> {
    if !(opts.duration_s.is_finite() && (40.0..=3600.0).contains(&opts.duration_s)) {
        return Err(Error::Usage(format!(
            "--duration-s {}: expected 40 to 3600 s (the outcome compares the last two 20 s windows)",
            opts.duration_s
        )));
    }
    if opts.condition.hs.is_some_and(|h| h != 0.0) {
        return Err(Error::Usage(
            "--hs: limit-cycles releases a perturbation in calm water; leave --hs out or give 0"
                .into(),
        ));
    }
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.params.clone());
    let mut folder = crate::output::OutputFolder::open(&opts.out, &inputs)?;
    folder.check(&FILES.map(String::from))?;
    let mut notes = Vec::new();
    let craft =
        super::sweep::study_craft(&opts.craft, opts.params.as_deref(), &opts.sets, &mut notes)?;
    super::sweep::check_condition_keys(std::slice::from_ref(&opts.axis), &opts.condition)?;
    if crate::craft::get_number(&craft, &opts.axis.key).is_none() {
        crate::craft::set_number(&craft, &opts.axis.key, opts.axis.lo)
            .map_err(|e| Error::Usage(format!("--sweep {e}")))?;
    }
    let (x_ref, tap) = reference_x(&craft);
    let mut cond_args = opts.condition.clone();
    cond_args.hs = Some(0.0);
    let condition =
        move |c: &crate::craft::Craft| cond_args.condition(c).map_err(|e| e.to_string());
    let watch = Watch {
        x_ref,
        duration_s: opts.duration_s,
        fmax_hz: opts.fmax_hz,
    };
    let study = run_study(&craft, &condition, &opts.axis, &watch);
    let speed = match opts.condition.speed_kn {
        Some(v) => format!("{v} kn (option)"),
        None => format!(
            "{} kn (craft file operation.speed_kn)",
            craft.operation.speed_kn
        ),
    };
    let mut card = vec![format!(
        "{} ({}); speed {speed}; calm water; released: uniform pressure +{:.1} % of p0",
        craft.name,
        opts.craft.display(),
        100.0 * PERTURBATION_MU0
    )];
    card.push(format!(
        "amplitudes: std over the last 20 s of {} s, pressure at {tap}; roots up to {} Hz",
        opts.duration_s, opts.fmax_hz
    ));
    card.extend(notes.iter().cloned());
    let cols = columns(&study);
    let path = folder.file("limit_cycles.csv")?;
    crate::atomic::write_atomic(&path, |w| crate::columns::write_csv(&cols, w))?;
    let json = serde_json::json!({
        "cobble": env!("CARGO_PKG_VERSION"),
        "craft": opts.craft.display().to_string(),
        "sweep": opts.axis.to_string(),
        "speed": speed,
        "sea": "calm (Hs = 0)",
        "reference_pressure": tap,
        "perturbation_mu0": PERTURBATION_MU0,
        "duration_s": opts.duration_s,
        "fmax_hz": opts.fmax_hz,
        "notes": notes,
        "onset_linear": study.onset_linear,
        "onset_linear_from": "the largest real part of the roots with |s| >= 2 pi x 1 Hz (the cushion band), interpolated",
        "onset_time_domain": study.onset_time_domain,
        "outcome_rule": "decays: rms of the last 20 s more than 2 % below the 20 s before and below the released perturbation's (or below 1e-6 p0); limit_cycle: within 2 %; irregular: bounded, not periodic; diverges: still growing after five times the duration, mean pressure off by more than 5 % of p0 and by more than the rms about it (another equilibrium), or the integration blew up",
        "harmonic_balance": "sinusoidal-input describing functions of the seal gaps, the orifice law and the fan curves; amplitude as std (peak / sqrt 2)",
    });
    let path = folder.file("limit_cycles.json")?;
    let body = serde_json::to_string_pretty(&json).map_err(|e| Error::Internal(e.to_string()))?;
    crate::atomic::write_atomic(&path, |w| std::io::Write::write_all(w, body.as_bytes()))?;
    let chart = crate::plot::bifurcation::chart(&opts.axis, &study, card.clone());
    for ext in ["png", "svg"] {
        let p = folder.file(&format!("limit_cycles.{ext}"))?;
        crate::plot::render(&chart, &p)?;
    }
    folder.save()?;
    let failed: Vec<(f64, String)> = study
        .points
        .iter()
        .filter_map(|(v, p)| p.as_ref().err().map(|e| (*v, e.clone())))
        .collect();
    let mut summary = String::new();
    let _ = writeln!(
        summary,
        "limit cycles over {} ({} values, {} ok) into {}",
        opts.axis,
        study.points.len(),
        study.points.len() - failed.len(),
        opts.out.display()
    );
    let fmt = |o: Option<f64>| o.map_or("none in the range".into(), |v| format!("{v:.6}"));
    let _ = writeln!(
        summary,
        "  onset of instability: linear roots {}, time domain {}",
        fmt(study.onset_linear),
        fmt(study.onset_time_domain)
    );
    for (v, p) in &study.points {
        if let Ok(p) = p {
            let amp = p.run.amplitude_pa.map_or(String::new(), |a| {
                format!(
                    ", std {a:.1} Pa at {:.3} Hz",
                    p.run.freq_hz.unwrap_or(f64::NAN)
                )
            });
            let _ = writeln!(
                summary,
                "  {v:+.6e}: max Re(s) {:+.3} /s at {:.2} Hz; {}{amp}",
                p.max_re_per_s, p.root_freq_hz, p.run.outcome
            );
        }
    }
    for line in &card {
        let _ = writeln!(summary, "  {line}");
    }
    Ok(LimitCycleOutcome { summary, failed })
}
