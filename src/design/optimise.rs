//! The ride-control setting that minimises a response objective subject to stability
//! constraints (`cobble rcs optimise`).
//!
//! The objective is a statistic of one sensor ([`Objective`]); the constraints bound the
//! smallest damping ratio of the resonances ([`Constraint`]), and every candidate must be
//! stable (every root at or above [`super::evaluate::F_BAND_HZ`] in the left half-plane). The search is bounded and derivative-free, since
//! the objective is smooth but each evaluation is a converged describing-function model:
//! a coarse grid over the box (warm-started along it) finds the best feasible cell, then
//! golden-section searches along each key in turn, inside one grid step of the best point,
//! refine it to a fraction [`REFINE_TOLERANCE`] of the range. Infeasible points carry a penalty
//! larger than any feasible objective, so the refinement stays feasible.

use std::str::FromStr;

use super::evaluate::{evaluate, Evaluation};
use super::sweep::Axis;
use crate::craft::{set_number, Craft};
use crate::model::{Condition, Linearisation};

/// Width of the final bracket as a fraction of each key's range.
pub const REFINE_TOLERANCE: f64 = 1e-4;

/// The statistic minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// ISO 2631-1 Wk-weighted rms of an acceleration [m/s²].
    WkRms,
    /// Wf-weighted rms (motion sickness) [m/s²].
    WfRms,
    /// Standard deviation of any sensor (SI unit).
    Std,
}

/// An objective `STAT:SENSOR`, e.g. `wk_rms:acc_bow`, `std:p_aft`.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// The statistic.
    pub stat: Statistic,
    /// The sensor (a key of the craft's `[sensors]`).
    pub sensor: String,
}

impl FromStr for Objective {
    type Err = String;
    fn from_str(s: &str) -> Result<Objective, String> {
        let bad = || {
            format!("'{s}': expected STAT:SENSOR with STAT one of wk_rms, wf_rms, std (e.g. wk_rms:acc_bow)")
        };
        let (stat, sensor) = s.split_once(':').ok_or_else(bad)?;
        let stat = match stat.trim() {
            "wk_rms" => Statistic::WkRms,
            "wf_rms" => Statistic::WfRms,
            "std" | "rms" => Statistic::Std,
            _ => return Err(bad()),
        };
        let sensor = sensor.trim();
        if sensor.is_empty() {
            return Err(bad());
        }
        Ok(Objective {
            stat,
            sensor: sensor.to_string(),
        })
    }
}

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self.stat {
            Statistic::WkRms => "wk_rms",
            Statistic::WfRms => "wf_rms",
            Statistic::Std => "std",
        };
        write!(f, "{s}:{}", self.sensor)
    }
}

impl Objective {
    /// Checks the sensor against the craft: it must exist, and a weighted rms needs an
    /// accelerometer.
    pub fn check(&self, craft: &Craft) -> Result<(), String> {
        if !craft.sensors.contains_key(&self.sensor) {
            let names: Vec<&str> = craft.sensors.keys().map(String::as_str).collect();
            return Err(format!(
                "objective {self}: the craft has no sensor '{}' (its [sensors]: {})",
                self.sensor,
                names.join(", ")
            ));
        }
        if self.stat != Statistic::Std && !self.sensor.starts_with("acc_") {
            return Err(format!(
                "objective {self}: a weighted rms needs an accelerometer (acc_*); use std:{}",
                self.sensor
            ));
        }
        Ok(())
    }

    /// The objective's value at `ev`.
    pub fn value(&self, ev: &Evaluation) -> Option<f64> {
        let s = ev.sensor(&self.sensor)?;
        match self.stat {
            Statistic::WkRms => s.wk_rms,
            Statistic::WfRms => s.wf_rms,
            Statistic::Std => Some(s.std),
        }
    }

    /// The unit of the value.
    pub fn unit(&self) -> &'static str {
        match self.stat {
            Statistic::WkRms | Statistic::WfRms => "m/s2",
            Statistic::Std => {
                if self.sensor.starts_with("acc_") {
                    "m/s2"
                } else if self.sensor.starts_with("p_") {
                    "Pa"
                } else {
                    "SI"
                }
            }
        }
    }
}

/// A constraint on a candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Constraint {
    /// Every resonance's damping ratio at least this.
    MinDamping(f64),
}

impl FromStr for Constraint {
    type Err = String;
    fn from_str(s: &str) -> Result<Constraint, String> {
        let bad = || format!("'{s}': expected min_damping=ZETA with 0 ≤ ZETA < 1");
        let (k, v) = s.split_once('=').ok_or_else(bad)?;
        let v: f64 = v.trim().parse().map_err(|_| bad())?;
        match k.trim() {
            "min_damping" if (0.0..1.0).contains(&v) => Ok(Constraint::MinDamping(v)),
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for Constraint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Constraint::MinDamping(z) => write!(f, "min_damping={z}"),
        }
    }
}

impl Constraint {
    /// How far `ev` violates the constraint (0: satisfied).
    pub fn violation(&self, ev: &Evaluation) -> f64 {
        match *self {
            Constraint::MinDamping(z) => (z - ev.min_damping()).max(0.0),
        }
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The values of the optimised keys.
    pub values: Vec<f64>,
    /// Objective value (None: the model failed here).
    pub objective: Option<f64>,
    /// Whether stable and every constraint holds.
    pub feasible: bool,
    /// The evaluation (None: the model failed, with the reason in `failure`).
    pub evaluation: Option<Evaluation>,
    /// Why the model failed.
    pub failure: Option<String>,
}

/// The result of an optimisation.
#[derive(Debug, Clone)]
pub struct Optimum {
    /// The best feasible candidate.
    pub best: Candidate,
    /// Every candidate evaluated, in order (the coarse grid first).
    pub history: Vec<Candidate>,
    /// Keys whose optimum lies on a bound of its range.
    pub at_bound: Vec<String>,
    /// Constraints active at the optimum (within 1 % of their bound).
    pub active: Vec<Constraint>,
}

/// What is optimised.
pub struct Problem<'a> {
    /// The craft (its `[rcs]` enabled by the caller).
    pub craft: &'a Craft,
    /// The condition of a craft.
    pub condition: &'a dyn Fn(&Craft) -> Result<Condition, String>,
    /// The keys and their ranges (the N of an axis is the coarse grid's).
    pub axes: &'a [Axis],
    /// The objective.
    pub objective: &'a Objective,
    /// The constraints.
    pub constraints: &'a [Constraint],
    /// Highest resonance frequency considered by the damping constraint [Hz].
    pub f_max_hz: f64,
}

impl Problem<'_> {
    /// Evaluates the craft with the keys at `values`.
    pub fn candidate(&self, values: &[f64], start: Option<&Linearisation>) -> Candidate {
        let run = || -> Result<Evaluation, String> {
            let mut c = self.craft.clone();
            for (a, v) in self.axes.iter().zip(values) {
                c = set_number(&c, &a.key, *v).map_err(|e| format!("{}={v}: {e}", a.key))?;
            }
            let cond = (self.condition)(&c)?;
            evaluate(&c, &cond, start, self.f_max_hz).map_err(|e| e.to_string())
        };
        match run() {
            Ok(ev) => {
                let objective = self.objective.value(&ev);
                let feasible =
                    ev.is_stable() && self.constraints.iter().all(|c| c.violation(&ev) == 0.0);
                Candidate {
                    values: values.to_vec(),
                    objective,
                    feasible: feasible && objective.is_some(),
                    evaluation: Some(ev),
                    failure: None,
                }
            }
            Err(e) => Candidate {
                values: values.to_vec(),
                objective: None,
                feasible: false,
                evaluation: None,
                failure: Some(e),
            },
        }
    }
}

/// The merit of a candidate: its objective when feasible, else a penalty above every feasible
/// objective growing with the violation.
fn merit(c: &Candidate, problem: &Problem, worst: f64) -> f64 {
    match (&c.evaluation, c.objective) {
        (Some(_), Some(v)) if c.feasible => v,
        (Some(ev), _) => {
            let viol: f64 = problem
                .constraints
                .iter()
                .map(|k| k.violation(ev))
                .sum::<f64>()
                + ev.max_re_band.max(0.0);
            2.0 * worst.abs().max(1e-30) * (1.0 + viol)
        }
        _ => f64::INFINITY,
    }
}

/// Minimises the objective over the box of `problem.axes`.
///
/// # Errors
/// When no point of the coarse grid is feasible (the message says the smallest violation found).
pub fn optimise(problem: &Problem) -> Result<Optimum, String> {
    let axes = problem.axes;
    if axes.is_empty() || axes.len() > 2 {
        return Err("rcs optimise varies one or two keys".into());
    }
    let grid = super::sweep::grid_values(axes);
    let mut history = Vec::new();
    let mut last: Option<Linearisation> = None;
    for v in &grid {
        let c = problem.candidate(v, last.as_ref());
        if let Some(ev) = &c.evaluation {
            last = Some(ev.lin.clone());
        }
        history.push(c);
    }
    let worst = history
        .iter()
        .filter(|c| c.feasible)
        .filter_map(|c| c.objective)
        .fold(0.0, f64::max);
    let Some(best_i) = (0..history.len())
        .filter(|&i| history[i].feasible)
        .min_by(|&a, &b| {
            merit(&history[a], problem, worst).total_cmp(&merit(&history[b], problem, worst))
        })
    else {
        let why = history
            .iter()
            .filter_map(|c| c.failure.clone())
            .next()
            .unwrap_or_else(|| "every grid point is unstable or violates a constraint".to_string());
        return Err(format!("no feasible point on the grid: {why}"));
    };
    let mut best = history[best_i].clone();
    // Golden-section along each key in turn, within one grid step of the best point.
    let steps: Vec<f64> = axes
        .iter()
        .map(|a| (a.hi - a.lo) / (a.n - 1) as f64)
        .collect();
    let rounds = if axes.len() == 1 { 1 } else { 3 };
    for _ in 0..rounds {
        for (d, a) in axes.iter().enumerate() {
            let x0 = best.values[d];
            let (mut lo, mut hi) = ((x0 - steps[d]).max(a.lo), (x0 + steps[d]).min(a.hi));
            let tol = REFINE_TOLERANCE * (a.hi - a.lo);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let at = |x: f64, best: &Candidate, history: &mut Vec<Candidate>| {
                let mut v = best.values.clone();
                v[d] = x;
                let start = best.evaluation.as_ref().map(|e| &e.lin);
                let c = problem.candidate(&v, start);
                history.push(c.clone());
                c
            };
            let mut c1 = at(hi - g * (hi - lo), &best, &mut history);
            let mut c2 = at(lo + g * (hi - lo), &best, &mut history);
            while hi - lo > tol {
                if merit(&c1, problem, worst) <= merit(&c2, problem, worst) {
                    hi = c2.values[d];
                    c2 = c1;
                    c1 = at(hi - g * (hi - lo), &best, &mut history);
                } else {
                    lo = c1.values[d];
                    c1 = c2;
                    c2 = at(lo + g * (hi - lo), &best, &mut history);
                }
            }
            for c in [c1, c2] {
                if c.feasible && merit(&c, problem, worst) < merit(&best, problem, worst) {
                    best = c;
                }
            }
        }
    }
    let at_bound = axes
        .iter()
        .zip(&best.values)
        .zip(&steps)
        .filter(|((a, v), s)| (**v - a.lo).abs() < 0.01 * **s || (a.hi - **v).abs() < 0.01 * **s)
        .map(|((a, _), _)| a.key.clone())
        .collect();
    let ev = best
        .evaluation
        .as_ref()
        .expect("feasible candidates are evaluated");
    let active = problem
        .constraints
        .iter()
        .filter(|c| match c {
            Constraint::MinDamping(z) => ev.min_damping() <= z * 1.01,
        })
        .copied()
        .collect();
    Ok(Optimum {
        best,
        history,
        at_bound,
        active,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objective_and_constraint_parsing() {
        let o: Objective = "wk_rms:acc_bow".parse().unwrap();
        assert_eq!(o.stat, Statistic::WkRms);
        assert_eq!(o.to_string(), "wk_rms:acc_bow");
        assert_eq!("std:p_aft".parse::<Objective>().unwrap().sensor, "p_aft");
        for bad in ["wk_rms", "peak:acc_bow", "wk_rms:"] {
            assert!(bad.parse::<Objective>().is_err(), "{bad}");
        }
        assert_eq!(
            "min_damping=0.05".parse::<Constraint>().unwrap(),
            Constraint::MinDamping(0.05)
        );
        for bad in [
            "min_damping",
            "min_damping=1.5",
            "max_damping=0.1",
            "min_damping=x",
        ] {
            assert!(bad.parse::<Constraint>().is_err(), "{bad}");
        }
    }
}
