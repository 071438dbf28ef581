//! The time base of a log: strictly increasing, uniformly sampled, no gaps.
//!
//! The reference step is the median of all steps, robust to a few bad ones. A step more than
//! 1.5 × the median is a gap (missing samples); any other step off the median by more than 1 %
//! is non-uniform sampling. The first offending sample is reported.

use std::path::Path;

use super::error::{IngestError, Location};

/// Relative tolerance on the sample step against the median step.
pub const UNIFORM_TOLERANCE: f64 = 0.01;
/// A step above this multiple of the median is a gap.
pub const GAP_FACTOR: f64 = 1.5;

/// Sample rate and start time of a validated time column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeBase {
    /// Sample rate [Hz]: (n − 1) / (t_last − t_first).
    pub fs_hz: f64,
    /// First time [s].
    pub t0_s: f64,
}

/// What to do with a gap in the time column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GapPolicy {
    /// A gap is an error naming it (the default: most analyses need one contiguous record).
    #[default]
    Error,
    /// The record is split at its gaps into contiguous runs ([`crate::trial::Trial::gaps`]);
    /// the spectra are averaged over segments inside the runs.
    Split,
}

const NAMES_GAPS: &[(&str, GapPolicy)] =
    &[("error", GapPolicy::Error), ("split", GapPolicy::Split)];
crate::choice_names!(GapPolicy, NAMES_GAPS);

/// Validates `time` [s] and returns its rate. `location(i)` names sample `i` in the file
/// (a line for CSV, a sample index otherwise).
pub fn validate_time(
    path: &Path,
    time: &[f64],
    location: &dyn Fn(usize) -> Location,
) -> Result<TimeBase, IngestError> {
    validate_time_runs(path, time, location, GapPolicy::Error).map(|(tb, _)| tb)
}

/// [`validate_time`] under a gap policy: with [`GapPolicy::Split`] the gaps are returned instead
/// of refused, and the rate is that of the runs, Σ(n_run − 1) / Σ(run duration).
pub fn validate_time_runs(
    path: &Path,
    time: &[f64],
    location: &dyn Fn(usize) -> Location,
    policy: GapPolicy,
) -> Result<(TimeBase, Vec<crate::trial::Gap>), IngestError> {
    let median_dt = median_step(path, time, location)?;
    let mut checker = TimeChecker::new(path, policy, median_dt);
    checker.feed(time, location)?;
    checker.finish()
}

/// The median step of `time` [s], after checking that it has two samples or more, all finite
/// and strictly increasing (the first offending sample is named).
pub fn median_step(
    path: &Path,
    time: &[f64],
    location: &dyn Fn(usize) -> Location,
) -> Result<f64, IngestError> {
    let n = time.len();
    if n < 2 {
        return Err(IngestError::TooShort {
            path: path.to_path_buf(),
            found: n,
        });
    }
    for (i, &t) in time.iter().enumerate() {
        if !t.is_finite() {
            return Err(IngestError::NonFinite {
                path: path.to_path_buf(),
                location: location(i),
                channel: "time".into(),
                value: t,
            });
        }
        if i > 0 && t <= time[i - 1] {
            return Err(IngestError::NonMonotonicTime {
                path: path.to_path_buf(),
                location: location(i),
                t_prev: time[i - 1],
                t,
            });
        }
    }
    let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
    Ok(*median)
}

/// Checks a time column piece by piece against a reference step (the median of the whole
/// column for a file read at once, of its first block when streamed): finite, increasing,
/// uniform within [`UNIFORM_TOLERANCE`], and gaps refused or collected by the policy.
pub struct TimeChecker {
    path: std::path::PathBuf,
    policy: GapPolicy,
    median_dt: f64,
    prev: Option<f64>,
    n: usize,
    t0: f64,
    gaps: Vec<crate::trial::Gap>,
    /// Steps inside runs and the time the finished runs span [s]: the rate.
    steps: usize,
    span: f64,
    /// Time of the current run's first sample [s].
    run_t0: f64,
}

impl TimeChecker {
    /// A checker with reference step `median_dt` [s].
    pub fn new(path: &Path, policy: GapPolicy, median_dt: f64) -> TimeChecker {
        TimeChecker {
            path: path.to_path_buf(),
            policy,
            median_dt,
            prev: None,
            n: 0,
            t0: 0.0,
            gaps: Vec::new(),
            steps: 0,
            span: 0.0,
            run_t0: 0.0,
        }
    }

    /// Checks the next times `t` [s]; `location(i)` names `t[i]` in the file. Gaps found are
    /// numbered by sample from the start of the column.
    pub fn feed(
        &mut self,
        t: &[f64],
        location: &dyn Fn(usize) -> Location,
    ) -> Result<(), IngestError> {
        let path = self.path.clone();
        let median_dt = self.median_dt;
        for (i, &ti) in t.iter().enumerate() {
            if !ti.is_finite() {
                return Err(IngestError::NonFinite {
                    path: path.to_path_buf(),
                    location: location(i),
                    channel: "time".into(),
                    value: ti,
                });
            }
            let Some(prev) = self.prev else {
                self.prev = Some(ti);
                self.t0 = ti;
                self.run_t0 = ti;
                continue;
            };
            if ti <= prev {
                return Err(IngestError::NonMonotonicTime {
                    path: path.to_path_buf(),
                    location: location(i),
                    t_prev: prev,
                    t: ti,
                });
            }
            let dt = ti - prev;
            self.prev = Some(ti);
            if dt > GAP_FACTOR * median_dt {
                if self.policy == GapPolicy::Split {
                    self.span += prev - self.run_t0;
                    self.run_t0 = ti;
                    self.gaps.push(crate::trial::Gap {
                        index: self.n + i,
                        t_s: ti,
                        missing_s: dt - median_dt,
                    });
                    continue;
                }
                return Err(IngestError::Gap {
                    path: path.to_path_buf(),
                    location: location(i),
                    t: ti,
                    dt,
                    median_dt,
                    missing: ((dt / median_dt).round() as u64).saturating_sub(1),
                });
            }
            if (dt - median_dt).abs() > UNIFORM_TOLERANCE * median_dt {
                return Err(IngestError::NonUniform {
                    path: path.to_path_buf(),
                    location: location(i),
                    t: ti,
                    dt,
                    median_dt,
                });
            }
            self.steps += 1;
        }
        self.n += t.len();
        Ok(())
    }

    /// The gaps found so far.
    pub fn gaps(&self) -> &[crate::trial::Gap] {
        &self.gaps
    }

    /// The time base (the rate over the steps inside runs) and the gaps.
    pub fn finish(self) -> Result<(TimeBase, Vec<crate::trial::Gap>), IngestError> {
        if self.steps == 0 {
            return Err(IngestError::TooShort {
                path: self.path,
                found: self.n.min(1),
            });
        }
        let span = self.span + (self.prev.unwrap_or(0.0) - self.run_t0);
        Ok((
            TimeBase {
                fs_hz: self.steps as f64 / span,
                t0_s: self.t0,
            },
            self.gaps,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(t: &[f64]) -> Result<TimeBase, IngestError> {
        validate_time(Path::new("log.csv"), t, &|i| Location::Line(i as u64 + 2))
    }

    #[test]
    fn uniform_time_gives_the_rate() {
        let t: Vec<f64> = (0..1000).map(|i| 5.0 + i as f64 * 0.01).collect();
        let tb = check(&t).unwrap();
        assert!((tb.fs_hz - 100.0).abs() < 1e-9);
        assert_eq!(tb.t0_s, 5.0);
    }

    #[test]
    fn small_jitter_is_accepted() {
        let t: Vec<f64> = (0..100)
            .map(|i| i as f64 * 0.01 + if i % 2 == 1 { 5e-5 } else { 0.0 })
            .collect();
        assert!(check(&t).is_ok());
    }

    #[test]
    fn non_monotonic_names_the_line() {
        let t = [0.0, 0.01, 0.02, 0.02, 0.04];
        let e = check(&t).unwrap_err();
        assert!(
            matches!(
                e,
                IngestError::NonMonotonicTime {
                    location: Location::Line(5),
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().starts_with("log.csv: line 5:"), "{e}");
    }

    #[test]
    fn gap_is_reported_with_missing_count() {
        let mut t: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        t.extend((53..100).map(|i| i as f64 * 0.01));
        let e = check(&t).unwrap_err();
        match e {
            IngestError::Gap { missing, t, .. } => {
                assert_eq!(missing, 3);
                assert!((t - 0.53).abs() < 1e-12);
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn jitter_above_one_percent_is_non_uniform() {
        let mut t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        t[40] += 0.0003; // step into 40 is 1.03 × median
        let e = check(&t).unwrap_err();
        assert!(
            matches!(
                e,
                IngestError::NonUniform {
                    location: Location::Line(42),
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn too_short_and_nan() {
        assert!(matches!(
            check(&[0.0]),
            Err(IngestError::TooShort { found: 1, .. })
        ));
        assert!(matches!(
            check(&[0.0, f64::NAN, 0.02]),
            Err(IngestError::NonFinite { .. })
        ));
    }
}
