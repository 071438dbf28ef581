//! One design point: the converged model, its roots and the response statistics per sensor.

use crate::comfort::{WF, WK};
use crate::craft::Craft;
use crate::model::channels::{craft_channels, map_channels};
use crate::model::modes::{eigenvalues, resonances_of, Root, F_REF_HZ};
use crate::model::quadrature::trapezoid;
use crate::model::{df_grid, Condition, Linearisation, Model, ModelError, Output, AP, FP};
use crate::units::Quantity;

/// Lowest undamped frequency of the roots a design study judges [Hz]: below it the sidehull
/// coefficients frozen at 3 Hz for the roots are approximate (`cobble modes` says so; the slow
/// pitch root of the reference crafts lies there), and the cobblestone band starts there.
pub const F_BAND_HZ: f64 = 1.0;

/// The response of one sensor in the sea state (true signal: no recording chain).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SensorStats {
    /// Sensor name (the craft's `[sensors]` key).
    pub name: String,
    /// What it measures.
    pub quantity: Quantity,
    /// Standard deviation √∫S df in SI units (Pa, m/s², m, rad).
    pub std: f64,
    /// ISO 2631-1 Wk-weighted rms [m/s²] (accelerations only).
    pub wk_rms: Option<f64>,
    /// ISO 2631-1 Wf-weighted rms [m/s²] (motion sickness; accelerations only).
    pub wf_rms: Option<f64>,
}

/// Everything a design study reports for one craft at one condition.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The model (constants at the condition).
    pub model: Model,
    /// The converged describing-function state.
    pub lin: Linearisation,
    /// The resonances below the study's highest frequency, by frequency.
    pub roots: Vec<Root>,
    /// The largest real part of all eigenvalues (overdamped ones included; the structural root
    /// at s = 0 of the row-scaled system excluded) [1/s].
    pub max_re_root: f64,
    /// The largest real part of the eigenvalues with |s| ≥ 2π·[`F_BAND_HZ`] [1/s]: the
    /// stability of the cushion dynamics; > 0 unstable.
    pub max_re_band: f64,
    /// Per sensor, in the craft's standard sensor order.
    pub sensors: Vec<SensorStats>,
    /// Mean leakage flow under the stern and bow seals, K2,e Ā_e [m³/s of atmospheric air].
    pub leak_m3s: [f64; 2],
    /// Mean flow out of the ride-control vent, K2,R Ā_R [m³/s] (0 without a vent).
    pub vent_flow_m3s: f64,
    /// Total fan flow Σ Q0 [m³/s].
    pub fan_flow_m3s: f64,
    /// Ideal fan air power Σ Q0 p0 [W]: the power cost of the cushion.
    pub fan_power_w: f64,
}

impl Evaluation {
    /// The smallest damping ratio among the resonances at or above [`F_BAND_HZ`] (∞ when there
    /// is none).
    pub fn min_damping(&self) -> f64 {
        self.roots
            .iter()
            .filter(|r| r.f_n_hz >= F_BAND_HZ)
            .map(|r| r.zeta)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether every root at or above [`F_BAND_HZ`] is in the left half-plane.
    pub fn is_stable(&self) -> bool {
        self.max_re_band < 0.0
    }

    /// The first resonance dominated by `label` (`heave`, `uniform`, `mode 1`, …).
    pub fn root(&self, label: &str) -> Option<&Root> {
        self.roots.iter().find(|r| r.dominant == label)
    }

    /// The heave–uniform-pressure resonance: the first root above 1 Hz dominated by heave or the
    /// uniform pressure (the ~2 Hz cobblestone line; below 1 Hz is the pitch root).
    pub fn heave_root(&self) -> Option<&Root> {
        self.roots
            .iter()
            .find(|r| r.f_d_hz > 1.0 && (r.dominant == "heave" || r.dominant == "uniform"))
    }

    /// The statistics of sensor `name`.
    pub fn sensor(&self, name: &str) -> Option<&SensorStats> {
        self.sensors.iter().find(|s| s.name == name)
    }
}

/// Evaluates `craft` at `cond`: describing functions (warm-started from `start`), roots up to
/// `f_max_hz`, and the statistics of every `[sensors]` channel on the craft's solver grid.
///
/// # Errors
/// The model's: no mean-flow balance, no convergence, a sensor the model cannot produce.
pub fn evaluate(
    craft: &Craft,
    cond: &Condition,
    start: Option<&Linearisation>,
    f_max_hz: f64,
) -> Result<Evaluation, ModelError> {
    let model = Model::new(craft, cond);
    let lin = model.linearise(&craft.solver, start)?;
    let fz = model.freeze(&lin);
    let eig = eigenvalues(&model, &fz, F_REF_HZ);
    let roots = resonances_of(&model, &fz, &eig, f_max_hz);
    // The continuity rows are scaled by s (polynomial row form), which adds one root at s = 0.
    let eig = crate::model::modes::without_structural_root(eig);
    let max_re = |min_hz: f64| {
        eig.iter()
            .filter(|s| s.norm() >= 2.0 * std::f64::consts::PI * min_hz)
            .map(|s| s.re)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (max_re_root, max_re_band) = (max_re(0.0), max_re(F_BAND_HZ));
    let grid = df_grid(&craft.solver);
    // Summed over the sea's independent inputs (the headings of a short-crested sea).
    let raos = model.sea_raos(&fz, &grid)?;
    let channels = map_channels(craft, &craft_channels(craft))?;
    let sensors = channels
        .iter()
        .map(|c| {
            let s: Vec<f64> = model
                .sea_cross_spectrum(&raos, (&c.output, None), (&c.output, None))
                .iter()
                .map(|v| v.re)
                .collect();
            let weighted = |w: &crate::comfort::Weighting| {
                let sw: Vec<f64> = grid
                    .iter()
                    .zip(&s)
                    .map(|(&f, s)| w.magnitude(f).powi(2) * s)
                    .collect();
                trapezoid(&grid, &sw).sqrt()
            };
            let is_acc = matches!(c.output, Output::Acceleration { .. });
            SensorStats {
                name: c.name.clone(),
                quantity: c.output.quantity(),
                std: trapezoid(&grid, &s).sqrt(),
                wk_rms: is_acc.then(|| weighted(&WK)),
                wf_rms: is_acc.then(|| weighted(&WF)),
            }
        })
        .collect();
    let k = &model.consts;
    let vent_flow_m3s = k.rcs.as_ref().map_or(0.0, |r| r.k2 * lin.vent.mean_area);
    let fan_flow_m3s: f64 = k.fans.iter().map(|f| f.1).sum();
    Ok(Evaluation {
        leak_m3s: [k.k2[AP] * lin.a_bar[AP], k.k2[FP] * lin.a_bar[FP]],
        vent_flow_m3s,
        fan_flow_m3s,
        fan_power_w: fan_flow_m3s * k.p0,
        roots,
        max_re_root,
        max_re_band,
        sensors,
        lin,
        model,
    })
}
