//! Response spectra (MODEL.md §11.2–11.4): S_xy(f_e) = conj(H_x) H_y S^{(f)}(f_e), with each
//! channel's prefilter applied as conj(H_pf,x) H_pf,y.

use num_complex::Complex64;

use super::response::Rao;
use super::Model;
use crate::prefilter::{cross_gain, Butterworth};

/// One channel of the model's channel map: a name, the output, and its recording prefilter.
#[derive(Debug, Clone)]
pub struct ModelChannel {
    /// Channel name.
    pub name: String,
    /// What it measures.
    pub output: super::Output,
    /// Prefilter of its recording chain.
    pub prefilter: Option<Butterworth>,
}

impl Model {
    /// S_xy of channels `x`, `y` on the grid of `rao` [unit_x·unit_y/Hz], from the transfer
    /// functions `hx`, `hy` (per metre of wave), with the spectrum of the sea input that drives
    /// `rao` ([`Model::sea_spectrum`]; the whole sea when it is long-crested).
    pub fn cross_spectrum(
        &self,
        rao: &Rao,
        hx: &[Complex64],
        hy: &[Complex64],
        fx: Option<&Butterworth>,
        fy: Option<&Butterworth>,
    ) -> Vec<Complex64> {
        rao.f_hz
            .iter()
            .zip(hx.iter().zip(hy))
            .map(|(&f, (a, b))| {
                a.conj() * b * self.sea_spectrum(rao.input, f) * cross_gain(fx, fy, f)
            })
            .collect()
    }
}
