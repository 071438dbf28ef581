//! The sidehulls' low-frequency radiation damping, which freezing their coefficients at 3 Hz
//! removes (b33(ω) of MODEL.md §7 is large below 1 Hz and vanishes above 1.5 Hz).
//!
//! Without it, the frozen equations of the panel craft at 45 kn have a slow heave–pitch root at
//! 0.25 Hz with ζ = −0.012 (`cobble modes` lists it, flagged "below 1 Hz: approximate"), and a
//! time-domain run grows a spurious 0.25 Hz oscillation over minutes. The frequency-domain model
//! has B55 = 3.5·10⁷ N m s there. A causal damping force whose real part follows b33(ω) exactly
//! would, by the Kramers–Kronig relations, change the added mass above 1 Hz by up to 80 % (the
//! frequency-domain model's constant a33 with its empirical b33 is not a causal pair), so the
//! time-domain model adds only a band-limited part of it: on heave and on pitch, a force
//! −K(s)·η̇ with K(s) = r·s·p/(s² + 2ζ_f p s + p²), centred on the slow rigid-body root
//! (p = its |s|, ζ_f = 0.7), whose peak damping r/(2ζ_f) is the frequency-domain model's excess
//! over the frozen value at p, capped so that the added-mass change it implies at 1 Hz,
//! r·p/(2π)², stays below 0.5 % of the mass or inertia. Two states per degree of freedom,
//! ẍ + 2ζ_f p ẋ + p² x = p η, force −r ẍ.

use crate::model::hydro::Coeffs;
use crate::model::modes::{eigenvalues, F_REF_HZ};
use crate::model::{Linearisation, Model};

/// Damping ratio of the filter.
pub const ZETA_F: f64 = 0.7;
/// The largest added-mass change at 1 Hz, as a fraction of the (rigid + added) mass.
pub const ADDED_MASS_CAP: f64 = 0.005;

/// The filter of [`super::radiation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowFrequencyDamping {
    /// Centre p [rad/s].
    pub p: f64,
    /// Residues r (heave [N s/m], pitch [N m s]).
    pub r: [f64; 2],
}

impl LowFrequencyDamping {
    /// The filter for `model` about `lin`, with the frozen coefficients `frozen` and the total
    /// heave mass and pitch inertia `inertia`; `None` when the frozen system has no slow
    /// oscillatory root below 1 Hz.
    pub fn design(
        model: &Model,
        lin: &Linearisation,
        frozen: &Coeffs,
        inertia: [f64; 2],
    ) -> Option<LowFrequencyDamping> {
        let two_pi = 2.0 * std::f64::consts::PI;
        let slow = eigenvalues(model, &model.freeze(lin), F_REF_HZ)
            .into_iter()
            .filter(|s| s.im > 1e-6 && s.norm() < two_pi && s.norm() > 1e-3)
            .min_by(|a, b| a.norm().total_cmp(&b.norm()))?;
        let p = slow.norm();
        let exact = model.hulls.coeffs(p, model.consts.encounter.u_mps);
        let r = [0, 1].map(|q| {
            let want = (exact.b[q][q] - frozen.b[q][q]).max(0.0);
            let cap = ADDED_MASS_CAP * inertia[q] * two_pi * two_pi / p;
            2.0 * ZETA_F * want.min(cap / (2.0 * ZETA_F))
        });
        Some(LowFrequencyDamping { p, r })
    }
}
