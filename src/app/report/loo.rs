//! The report's leave-one-out column: each calibrated trial predicted by the parameters pooled
//! from the other trials of its craft. Runs once every trial's fit is known (after a whole
//! report, or when the shards of one are merged).

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::craft::Craft;
use crate::ingest::Manifest;
use crate::report::{LeaveOneOut, TrialRecord};

use super::trial::{craft_path, fit_options};
use super::ReportOptions;
use crate::app::Error;

/// The trials pooled for a leave-one-out prediction and the pooled values (key path, value).
type Pooled = (Vec<String>, Vec<(String, f64)>);

/// The leave-one-out column: each calibrated trial predicted by the inverse-variance pooled
/// estimates of the other trials of the same craft file whose verdicts are `ok`.
pub(super) fn leave_one_out(manifest: &Manifest, trials: &mut [TrialRecord], opts: &ReportOptions) {
    let crafts: Vec<Option<PathBuf>> = manifest
        .trials
        .iter()
        .map(|e| craft_path(manifest, e, opts))
        .collect();
    let pooled: Vec<Option<Pooled>> = (0..trials.len())
        .map(|i| {
            let fit = trials[i].fit.as_ref()?;
            let others: Vec<usize> = (0..trials.len())
                .filter(|&j| j != i && crafts[j].is_some() && crafts[j] == crafts[i])
                .filter(|&j| trials[j].fit.as_ref().is_some_and(|f| f.verdict.is_ok()))
                .collect();
            if others.is_empty() {
                return None;
            }
            let values = fit
                .parameters
                .iter()
                .map(|p| {
                    let (mut sw, mut swv) = (0.0, 0.0);
                    for &j in &others {
                        let e = trials[j]
                            .fit
                            .as_ref()?
                            .parameters
                            .iter()
                            .find(|e| e.path == p.path)?;
                        let w = e.honest_std_error.powi(-2);
                        if !w.is_finite() {
                            return None;
                        }
                        sw += w;
                        swv += w * e.value;
                    }
                    Some((p.path.clone(), swv / sw))
                })
                .collect::<Option<Vec<_>>>()?;
            Some((
                others.iter().map(|&j| trials[j].name.clone()).collect(),
                values,
            ))
        })
        .collect();
    trials
        .par_iter_mut()
        .zip(manifest.trials.par_iter().zip(crafts.par_iter()))
        .zip(pooled.into_par_iter())
        .for_each(|((rec, (entry, craft)), pooled)| {
            let (Some((from, values)), Some(craft), Some(fit)) = (pooled, craft, rec.fit.as_mut())
            else {
                return;
            };
            let predicted = (|| -> Result<crate::fit::Prediction, Error> {
                let mut c = Craft::load(craft)?;
                for (k, v) in &values {
                    c = crate::craft::set_number(&c, k, *v).map_err(|e| {
                        Error::Usage(format!("the pooled {k} = {v} does not fit the craft: {e}"))
                    })?;
                }
                let o = fit_options(manifest, entry, craft.clone(), opts, Path::new("."))?;
                crate::app::fit::held_out(&o, &c, &o.trials[0])
            })();
            fit.leave_one_out = Some(match predicted {
                Ok(p) => LeaveOneOut {
                    chi2_per_dof: Some(p.chi2_per_dof),
                    ok: p.ok,
                    pooled_from: from,
                    values,
                    error: None,
                },
                Err(e) => LeaveOneOut {
                    chi2_per_dof: None,
                    ok: false,
                    pooled_from: from,
                    values,
                    error: Some(e.to_string()),
                },
            });
        });
}
