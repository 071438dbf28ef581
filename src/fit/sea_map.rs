//! The sea state of an `rtf` fit as a function of its craft parameters ([`super::sea`] makes
//! it; [`super::problem`] reads it at every evaluation), and the bounds of the estimated sea.

use nalgebra::DMatrix;

/// Bounds of the estimated H_s [m]: from a flat calm to beyond any sea a 35 m SES runs in.
pub const HS_BOUNDS_M: (f64, f64) = (0.02, 2.5);
/// Bounds of the estimated T_p [s].
pub const TP_BOUNDS_S: (f64, f64) = (1.0, 12.0);

/// The sea of a trial as a linear function of the craft parameters, s(p) = s0 + S (p − p0),
/// with S = −(K_sᵀK_s)⁻¹ K_sᵀ K_p the sensitivity of the psd sub-fit's optimum to p (K: the
/// psd residuals' Jacobian at (p0, s0)): the psd sub-fit's answer to first order, so that
/// the rtf fit moves along the valley both objectives define instead of zig-zagging between
/// them (an alternation of whole fits converged over tens of rounds where the fan flow and a
/// discharge coefficient trade against H_s).
#[derive(Debug, Clone, PartialEq)]
pub struct SeaMap {
    /// The craft parameters where it was linearised.
    pub p0: Vec<f64>,
    /// The sea there: H_s [m], T_p [s].
    pub s0: [f64; 2],
    /// ∂s/∂p (2 × k).
    pub slope: DMatrix<f64>,
}

impl SeaMap {
    /// (H_s, T_p) at parameter values `p` (the first k of them), kept inside the sea bounds.
    pub fn at(&self, p: &[f64]) -> [f64; 2] {
        let bounds = [HS_BOUNDS_M, TP_BOUNDS_S];
        let mut s = self.s0;
        for (r, v) in s.iter_mut().enumerate() {
            for (c, p0) in self.p0.iter().enumerate() {
                *v += self.slope[(r, c)] * (p[c] - p0);
            }
            *v = v.clamp(bounds[r].0, bounds[r].1);
        }
        s
    }
}
