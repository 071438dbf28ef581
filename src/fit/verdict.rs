//! Whether a fit can be trusted: the verdict every fit ends with (fit.json, the terminal, the
//! report's status column). A fit is `ok` only when none of these holds:
//! - a gross misfit: χ²/dof above [`GROSS_MISFIT_CHI2`] (the model does not describe the data;
//!   its intervals, scaled by χ², no longer mean what they say);
//! - a model too simple for the data: a richer one (twice the acoustic modes, a short-crested
//!   sea) describes them materially better ([`super::refine`]);
//! - a parameter at one of its bounds (the optimum is the bound's, not the data's);
//! - a (misfit-aware) 95 % interval that reaches outside physics: a value there would be refused by the craft
//!   checks (negative inertia, area or compliance…) or puts a seal's mean gap below −draft;
//! - a parameter the data cannot determine (standard error above 50 % of the value);
//! - two parameters correlated beyond |ρ| = 0.95 (the data fix a combination, not each).

use std::fmt;

use super::refine::Refinement;
use super::{Estimate, FreeParam};
use crate::craft::{set_number, Craft};

/// χ²/dof above which a fit is a gross misfit. Well-specified synthetic calibration trials give
/// 0.6–1.3 (the bundled set); a model that misses a resonance or a mechanism gives tens to
/// thousands. Between 1.3 and 3 the intervals (scaled by χ²) widen but the fit stands.
pub const GROSS_MISFIT_CHI2: f64 = 3.0;

/// One reason a fit cannot be trusted.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Concern {
    /// χ²/dof above the threshold.
    GrossMisfit {
        /// χ²/dof at the optimum.
        chi2_per_dof: f64,
        /// [`GROSS_MISFIT_CHI2`].
        threshold: f64,
    },
    /// The estimate sits on a bound.
    AtBound {
        /// Parameter (display name).
        parameter: String,
        /// The bound it sits on.
        bound: f64,
    },
    /// An end of the 95 % interval is outside what the craft can physically be.
    OutsidePhysics {
        /// Parameter (display name).
        parameter: String,
        /// The interval's end that is outside.
        end: f64,
        /// Why a craft with that value is impossible.
        why: String,
    },
    /// The data do not determine the parameter.
    NotIdentifiable {
        /// Parameter (display name).
        parameter: String,
    },
    /// A richer model describes the data materially better ([`super::refine`]: twice the
    /// acoustic modes, a short-crested sea): the fitted one is too simple for them, and the
    /// misfit-aware intervals carry the difference.
    TooSimple {
        /// The craft key the richer model changes.
        key: String,
        /// Its value in the fitted model.
        from: f64,
        /// Its value in the richer one.
        to: f64,
        /// χ²/dof of the fit.
        chi2_per_dof: f64,
        /// χ²/dof the richer model reaches.
        chi2_per_dof_refined: f64,
        /// What to do about it.
        advice: String,
    },
    /// The trial's spectra show a self-excited oscillation (a line far above its neighbourhood
    /// with a coherent second harmonic, [`crate::spectral::lines`]): a limit cycle, which no
    /// linear model describes, whatever its parameters or modes.
    SelfExcited {
        /// The trial.
        trial: String,
        /// The line as found.
        line: crate::spectral::lines::SelfExcitedLine,
    },
    /// The data determine a combination of the parameters, not each.
    Correlated {
        /// Parameter (display name).
        parameter: String,
        /// The parameters it is correlated with.
        with: Vec<String>,
    },
}

impl fmt::Display for Concern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Concern::GrossMisfit {
                chi2_per_dof,
                threshold,
            } => write!(
                f,
                "gross misfit (chi2/dof {chi2_per_dof:.2} > {threshold}: the model does not describe the data)"
            ),
            Concern::AtBound { parameter, bound } => {
                write!(f, "{parameter} at its bound {bound:.6e}")
            }
            Concern::OutsidePhysics {
                parameter,
                end,
                why,
            } => write!(
                f,
                "the 95 % interval of {parameter} reaches {end:.6e}, outside physics ({why})"
            ),
            Concern::TooSimple {
                key,
                from,
                to,
                chi2_per_dof,
                chi2_per_dof_refined,
                advice,
            } => write!(
                f,
                "the model is too simple for these data (chi2/dof {chi2_per_dof:.2} with {key} = \
                 {from} and {chi2_per_dof_refined:.2} with {to}: {advice})"
            ),
            Concern::SelfExcited { trial, line } => write!(
                f,
                "{trial} holds a self-excited oscillation: {} shows a line at {:.3} Hz, {:.0}x its \
                 neighbourhood, with its harmonic at {:.3} Hz (coherence {:.2} and {:.2} across \
                 the cushion); a limit cycle, which the linear model cannot describe: see \
                 `cobble limit-cycles` and the time-domain model (`simulate --time-domain`)",
                line.channel,
                line.f_hz,
                line.line_ratio,
                line.harmonic_hz,
                line.coherence.0,
                line.coherence.1
            ),
            Concern::NotIdentifiable { parameter } => {
                write!(f, "{parameter} not identifiable from these data")
            }
            Concern::Correlated { parameter, with } => write!(
                f,
                "{parameter} correlated (|rho| > 0.95) with {}",
                with.join(", ")
            ),
        }
    }
}

/// The verdict of a fit: no concern is `ok`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Verdict {
    /// The reasons it cannot be trusted, in the order listed in the module doc.
    pub concerns: Vec<Concern>,
}

impl Verdict {
    /// No concern.
    pub fn is_ok(&self) -> bool {
        self.concerns.is_empty()
    }

    /// Adds what a fit that failed met in trial `trial`'s spectra: a self-excited `line`. The
    /// advice of a "too simple" concern changes with it, since more modes or a richer sea do
    /// not describe a limit cycle. A verdict that is `ok` is left as it is.
    pub fn note_self_excited(
        &mut self,
        trial: &str,
        line: crate::spectral::lines::SelfExcitedLine,
    ) {
        if self.is_ok() {
            return;
        }
        for c in &mut self.concerns {
            if let Concern::TooSimple { advice, .. } = c {
                *advice =
                    "no richer linear model is the cure: the data hold a limit cycle, the first reason"
                        .into();
            }
        }
        // the cause first: the other concerns follow from it
        self.concerns.insert(
            0,
            Concern::SelfExcited {
                trial: trial.to_string(),
                line,
            },
        );
    }

    /// The reasons as one line each.
    pub fn reasons(&self) -> Vec<String> {
        self.concerns.iter().map(ToString::to_string).collect()
    }
}

impl fmt::Display for Verdict {
    /// `ok`, or `fit unreliable: reason; reason`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_ok() {
            f.write_str("ok")
        } else {
            write!(f, "fit unreliable: {}", self.reasons().join("; "))
        }
    }
}

impl serde::Serialize for Verdict {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Verdict", 4)?;
        st.serialize_field("ok", &self.is_ok())?;
        st.serialize_field("summary", &self.to_string())?;
        st.serialize_field("reasons", &self.reasons())?;
        st.serialize_field("concerns", &self.concerns)?;
        st.end()
    }
}

impl<'de> serde::Deserialize<'de> for Verdict {
    /// Reads what [`Verdict`]'s `Serialize` writes: the concerns; `ok`, `summary` and `reasons`
    /// follow from them.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Verdict, D::Error> {
        #[derive(serde::Deserialize)]
        struct Stored {
            concerns: Vec<Concern>,
        }
        Stored::deserialize(d).map(|s| Verdict {
            concerns: s.concerns,
        })
    }
}

/// Why `value` of `path` is physically impossible for `craft` (the craft checks, and a seal's
/// mean gap below −draft: the seal tip cannot sit deeper than the sidehulls' keels), or `None`.
pub fn outside_physics(craft: &Craft, path: &str, value: f64) -> Option<String> {
    if let Err(e) = set_number(craft, path, value) {
        // "<craft>: key = value: reason" → "reason"
        let e = e.trim_start_matches("<craft>: ");
        let reason = e
            .strip_prefix(path)
            .and_then(|r| r.split_once(": "))
            .map_or(e, |(_, why)| why);
        return Some(reason.to_string());
    }
    if path.starts_with("seals.") && path.ends_with(".mean_gap") {
        let draft = craft.sidehulls.draft;
        if value < -draft {
            return Some(format!("a mean gap below −draft = {:.3} m", -draft));
        }
    }
    None
}

/// The verdict on `estimates` of `free` (the crafts `bases[t]` hold each trial's condition;
/// shared parameters are judged on the first) at χ²/dof `chi2_per_dof`.
pub fn judge(
    estimates: &[Estimate],
    free: &[FreeParam],
    bases: &[&Craft],
    chi2_per_dof: f64,
    refinements: &[Refinement],
) -> Verdict {
    let mut concerns = Vec::new();
    if chi2_per_dof.is_nan() || chi2_per_dof > GROSS_MISFIT_CHI2 {
        concerns.push(Concern::GrossMisfit {
            chi2_per_dof,
            threshold: GROSS_MISFIT_CHI2,
        });
    }
    for m in refinements.iter().filter(|m| m.material) {
        concerns.push(Concern::TooSimple {
            key: m.key.clone(),
            from: m.from,
            to: m.to,
            chi2_per_dof: m.chi2_per_dof,
            chi2_per_dof_refined: m.chi2_per_dof_refined,
            advice: m.advice().to_string(),
        });
    }
    for (e, f) in estimates.iter().zip(free) {
        if e.at_bound {
            let bound = if (e.value - f.lo).abs() < (f.hi - e.value).abs() {
                f.lo
            } else {
                f.hi
            };
            concerns.push(Concern::AtBound {
                parameter: e.path.clone(),
                bound,
            });
        }
    }
    for (e, f) in estimates.iter().zip(free) {
        let base = bases[f.trial.unwrap_or(0).min(bases.len().saturating_sub(1))];
        let outside = [e.honest_ci95.0, e.honest_ci95.1]
            .into_iter()
            .filter(|v| v.is_finite())
            .find_map(|end| outside_physics(base, &f.path, end).map(|why| (end, why)));
        if let Some((end, why)) = outside {
            concerns.push(Concern::OutsidePhysics {
                parameter: e.path.clone(),
                end,
                why,
            });
        }
    }
    for e in estimates.iter().filter(|e| e.not_identifiable) {
        concerns.push(Concern::NotIdentifiable {
            parameter: e.path.clone(),
        });
    }
    for (i, e) in estimates.iter().enumerate() {
        // each correlated pair once, from its first member
        let later: Vec<String> = e
            .correlated_with
            .iter()
            .filter(|w| estimates[..=i].iter().all(|x| &x.path != *w))
            .cloned()
            .collect();
        if !later.is_empty() {
            concerns.push(Concern::Correlated {
                parameter: e.path.clone(),
                with: later,
            });
        }
    }
    Verdict { concerns }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn craft() -> Craft {
        Craft::load(std::path::Path::new("trials/crafts/ses35_bag.toml")).unwrap()
    }

    fn est(path: &str, value: f64, ci: (f64, f64)) -> Estimate {
        Estimate {
            path: path.into(),
            value,
            std_error: (ci.1 - ci.0) / 3.92,
            ci95: ci,
            honest_std_error: (ci.1 - ci.0) / 3.92,
            honest_candidates: None,
            honest_ci95: ci,
            at_bound: false,
            not_identifiable: false,
            correlated_with: vec![],
        }
    }

    fn free(path: &str, lo: f64, hi: f64) -> FreeParam {
        FreeParam {
            path: path.into(),
            lo,
            hi,
            trial: None,
        }
    }

    #[test]
    fn a_clean_fit_is_ok_and_says_so() {
        let c = craft();
        let e = [est("mass.pitch_inertia", 1.0e7, (0.9e7, 1.1e7))];
        let v = judge(&e, &[free("mass.pitch_inertia", 5e6, 2e7)], &[&c], 1.1, &[]);
        assert!(v.is_ok());
        assert_eq!(v.to_string(), "ok");
    }

    #[test]
    fn intervals_outside_physics_are_named() {
        let c = craft();
        let draft = c.sidehulls.draft;
        let e = [
            // the pitch inertia: −1.8e7 … 2.9e7
            est("mass.pitch_inertia", 5.5e6, (-1.8e7, 2.9e7)),
            // a negative compliance
            est("bag.dvc_dpc", 1e-4, (-1e-4, 3e-4)),
            // a gap below −draft (the seal cannot sit deeper than the keels)
            est("seals.stern.mean_gap", 0.0, (-draft - 0.1, 0.05)),
            // an area inside physics
            est("seals.bow.constant_area", 0.1, (0.05, 0.15)),
        ];
        let fr = [
            free("mass.pitch_inertia", 1e6, 5e7),
            free("bag.dvc_dpc", 1e-5, 1e-3),
            free("seals.stern.mean_gap", -1.0, 1.0),
            free("seals.bow.constant_area", 0.0, 1.0),
        ];
        let v = judge(&e, &fr, &[&c], 1.0, &[]);
        let outside: Vec<&str> = v
            .concerns
            .iter()
            .filter_map(|c| match c {
                Concern::OutsidePhysics { parameter, .. } => Some(parameter.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(
            outside,
            ["mass.pitch_inertia", "bag.dvc_dpc", "seals.stern.mean_gap"]
        );
        let text = v.to_string();
        assert!(text.starts_with("fit unreliable: "), "{text}");
        assert!(text.contains("must be positive"), "{text}");
        assert!(text.contains("below −draft"), "{text}");
    }

    #[test]
    fn misfit_bounds_identifiability_and_correlation_each_count() {
        let c = craft();
        let mut a = est("mass.pitch_inertia", 2e7, (1.9e7, 2.1e7));
        a.at_bound = true;
        a.correlated_with = vec!["bag.dvc_dpc".into()];
        let mut b = est("bag.dvc_dpc", 5e-4, (4e-4, 6e-4));
        b.correlated_with = vec!["mass.pitch_inertia".into()];
        b.not_identifiable = true;
        let fr = [
            free("mass.pitch_inertia", 5e6, 2e7),
            free("bag.dvc_dpc", 1e-4, 1e-3),
        ];
        let v = judge(&[a, b], &fr, &[&c], 9292.0, &[]);
        let kinds: Vec<String> = v
            .concerns
            .iter()
            .map(|c| {
                serde_json::to_value(c).unwrap()["kind"]
                    .as_str()
                    .unwrap()
                    .to_string()
            })
            .collect();
        // the correlated pair once, from its first member
        assert_eq!(
            kinds,
            ["gross_misfit", "at_bound", "not_identifiable", "correlated"]
        );
        assert!(matches!(v.concerns[1], Concern::AtBound { bound, .. } if bound == 2e7));
        // a χ² that is not a number is no pass either
        assert!(!judge(&[], &[], &[&c], f64::NAN, &[]).is_ok());
        assert!(judge(&[], &[], &[&c], GROSS_MISFIT_CHI2, &[]).is_ok());
    }

    #[test]
    fn a_model_too_simple_for_the_data_is_no_pass_and_one_that_is_not_passes() {
        let c = craft();
        let check = |material| Refinement {
            key: "cushion.n_modes".into(),
            from: 6.0,
            to: 12.0,
            chi2_per_dof: 2.5,
            chi2_per_dof_refined: 1.1,
            shift: vec![],
            material,
        };
        let v = judge(&[], &[], &[&c], 2.5, &[check(false), check(true)]);
        assert_eq!(v.concerns.len(), 1);
        let text = v.to_string();
        assert!(text.contains("too simple"), "{text}");
        assert!(
            text.contains("cushion.n_modes = 6 and 1.10 with 12: fit with more modes"),
            "{text}"
        );
        // no comma: a report's CSV keeps the reasons in one unquoted field
        assert!(!text.contains(','), "{text}");
        assert!(judge(&[], &[], &[&c], 2.5, &[check(false)]).is_ok());
    }
}
