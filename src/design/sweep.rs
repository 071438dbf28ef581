//! A grid over one or two craft keys (`KEY=LO:HI:N`), each point evaluated by
//! [`super::evaluate()`], the describing functions warm-started along the grid.

use std::str::FromStr;

use super::evaluate::{evaluate, Evaluation};
use crate::craft::{is_integer, set_number, Craft};
use crate::model::Condition;

/// The most points a sweep evaluates (each is a converged model: about 0.05 s).
pub const MAX_POINTS: usize = 10_000;

/// One swept key: N values from LO to HI, evenly spaced, ends included.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Craft key path (`bag.dvc_dpc`, `rcs.gain`, `fans.0.dq_dp`).
    pub key: String,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of values (≥ 2).
    pub n: usize,
}

impl FromStr for Axis {
    type Err = String;

    /// Parses `KEY=LO:HI:N`.
    fn from_str(s: &str) -> Result<Axis, String> {
        let bad =
            |why: &str| format!("'{s}': expected KEY=LO:HI:N (N ≥ 2 values from LO < HI); {why}");
        let (key, range) = s.split_once('=').ok_or_else(|| bad("no '='"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("no key"));
        }
        let parts: Vec<&str> = range.split(':').collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad("the range needs three parts"));
        };
        let num = |t: &str| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("'{t}' is not a finite number")))
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad(&format!("'{n}' is not a whole number of values")))?;
        if n < 2 {
            return Err(bad("N must be at least 2"));
        }
        if n > MAX_POINTS {
            return Err(bad(&format!("at most {MAX_POINTS} values")));
        }
        if lo >= hi {
            return Err(bad("LO must be below HI"));
        }
        Ok(Axis {
            key: key.to_string(),
            lo,
            hi,
            n,
        })
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}:{}:{}", self.key, self.lo, self.hi, self.n)
    }
}

impl Axis {
    /// The values LO, …, HI.
    pub fn values(&self) -> Vec<f64> {
        let step = (self.hi - self.lo) / (self.n - 1) as f64;
        (0..self.n)
            .map(|i| {
                if i + 1 == self.n {
                    self.hi
                } else {
                    self.lo + i as f64 * step
                }
            })
            .collect()
    }
}

/// The grid of one or two axes, the first outer: each point's values in the order of the axes
/// (empty for more than two).
pub fn grid_values(axes: &[Axis]) -> Vec<Vec<f64>> {
    match axes {
        [a] => a.values().into_iter().map(|v| vec![v]).collect(),
        [a, b] => a
            .values()
            .into_iter()
            .flat_map(|u| b.values().into_iter().map(move |v| vec![u, v]))
            .collect(),
        _ => Vec::new(),
    }
}

/// One grid point: the swept values (one per axis) and what the model gave, or why not.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// The swept values, in the order of the axes.
    pub values: Vec<f64>,
    /// The evaluation, or the model's reason (no mean-flow balance, no convergence).
    pub outcome: Result<Evaluation, String>,
}

/// The crafts of the grid `axes` (first axis outer), each checked: `Err` names the first key or
/// value the craft refuses (no such key, not a number, a whole-number key given a fraction, a
/// value outside physics), before anything is computed.
pub fn crafts(craft: &Craft, axes: &[Axis]) -> Result<Vec<(Vec<f64>, Craft)>, String> {
    if axes.is_empty() || axes.len() > 2 {
        return Err("a sweep varies one or two keys (--vary KEY=LO:HI:N, at most twice)".into());
    }
    if axes.len() == 2 && axes[0].key == axes[1].key {
        return Err(format!("'{}' is swept twice", axes[0].key));
    }
    let total: usize = axes.iter().map(|a| a.n).product();
    if total > MAX_POINTS {
        return Err(format!("{total} grid points; at most {MAX_POINTS}"));
    }
    for a in axes {
        if crate::craft::get_number(craft, &a.key).is_none() {
            set_number(craft, &a.key, a.lo).map_err(|e| format!("--vary {a}: {e}"))?;
        }
        if is_integer(craft, &a.key) {
            if let Some(v) = a.values().into_iter().find(|v| v.fract() != 0.0) {
                return Err(format!(
                    "--vary {a}: '{}' is a whole number, and the grid gives {v}",
                    a.key
                ));
            }
        }
    }
    grid_values(axes)
        .into_iter()
        .map(|vals| {
            let mut c = craft.clone();
            for (a, v) in axes.iter().zip(&vals) {
                c = set_number(&c, &a.key, *v).map_err(|e| format!("--vary {a} at {v}: {e}"))?;
            }
            Ok((vals, c))
        })
        .collect()
}

/// Evaluates every point of `grid` (from [`crafts`]) in order, the describing functions of each
/// warm-started from the previous successful point; `condition` gives each craft's condition
/// (the craft's own sea and speed unless overridden) and `progress` is told of each point done.
pub fn run(
    grid: &[(Vec<f64>, Craft)],
    condition: &dyn Fn(&Craft) -> Result<Condition, String>,
    f_max_hz: f64,
    progress: &dyn Fn(usize),
) -> Vec<SweepPoint> {
    let mut last: Option<crate::model::Linearisation> = None;
    grid.iter()
        .enumerate()
        .map(|(i, (values, craft))| {
            let outcome = condition(craft).and_then(|cond| {
                evaluate(craft, &cond, last.as_ref(), f_max_hz).map_err(|e| e.to_string())
            });
            if let Ok(ev) = &outcome {
                last = Some(ev.lin.clone());
            }
            progress(i + 1);
            SweepPoint {
                values: values.clone(),
                outcome,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_parsing_and_values() {
        let a: Axis = "bag.dvc_dpc=1e-4:5e-4:5".parse().unwrap();
        assert_eq!(a.key, "bag.dvc_dpc");
        let v = a.values();
        assert_eq!(v.len(), 5);
        assert_eq!((v[0], v[4]), (1e-4, 5e-4));
        assert!((v[2] - 3e-4).abs() < 1e-18);
        for bad in [
            "x=1:0:3",
            "x=0:1:1",
            "x=0:1",
            "x0:1:3",
            "=0:1:3",
            "x=a:1:3",
            "x=0:inf:3",
            "x=0:1:2.5",
            "x=1:1:3",
        ] {
            let e = bad.parse::<Axis>().unwrap_err();
            assert!(e.contains("KEY=LO:HI:N"), "{bad}: {e}");
        }
    }
}
