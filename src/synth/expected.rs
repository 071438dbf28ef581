//! What a synthetic recording's Welch estimate should show: the multi-input model spectrum with
//! the prefilters, the folding of everything above the recorder's Nyquist frequency, sensor and
//! quantisation noise, and the Hann window's spectral smoothing. The independent reference for
//! testing `synth` against `simulate` and `spectra`.

use num_complex::Complex64;

use super::SynthSpec;
use crate::model::excitation::{excitations, Excitation};
use crate::model::{Frozen, Model, ModelError};
use crate::prefilter::cross_gain;

/// The expected recorded spectra of a synthetic trial.
pub struct Expected<'a> {
    spec: &'a SynthSpec,
    model: Model,
    fz: Frozen,
    inputs: Vec<Excitation>,
}

impl<'a> Expected<'a> {
    /// For `spec` (the describing functions are converged as `synth` does). For the nonlinear
    /// engine, the small-amplitude limit: its sidehull coefficients are frozen at
    /// [`crate::model::modes::F_REF_HZ`] as the time-domain model's are.
    pub fn new(spec: &'a SynthSpec) -> Result<Expected<'a>, ModelError> {
        let (mut model, lin) = super::linearised(spec)?;
        if spec.engine == super::Engine::Nonlinear {
            model.hydro_frozen_hz = Some(crate::model::modes::F_REF_HZ);
        }
        let fz = model.freeze(&lin);
        let inputs = excitations(&model, &spec.craft.synth);
        Ok(Expected {
            spec,
            model,
            fz,
            inputs,
        })
    }

    /// The analog (pre-sampling) cross-spectrum of channels x, y at `f` [Hz], prefilters applied.
    pub fn analog(&self, x: usize, y: usize, f: &[f64]) -> Result<Vec<Complex64>, ModelError> {
        let (cx, cy) = (&self.spec.channels[x], &self.spec.channels[y]);
        let mut out = vec![Complex64::new(0.0, 0.0); f.len()];
        for (input, s) in &self.inputs {
            let rao = self.model.response(&self.fz, f, *input)?;
            let hx = self.model.transfer(&rao, &cx.output);
            let hy = self.model.transfer(&rao, &cy.output);
            for (i, &fi) in f.iter().enumerate() {
                out[i] += hx[i].conj()
                    * hy[i]
                    * s(fi)
                    * cross_gain(cx.prefilter.as_ref(), cy.prefilter.as_ref(), fi);
            }
        }
        Ok(out)
    }

    /// The recorded cross-spectrum at `f` ≤ Nyquist: the analog spectrum folded from every image
    /// m·fs ± f below the internal Nyquist frequency (reflected images conjugated), plus white
    /// sensor and quantisation noise on auto-spectra.
    pub fn recorded(&self, x: usize, y: usize, f: &[f64]) -> Result<Vec<Complex64>, ModelError> {
        let set = &self.spec.craft.synth;
        let fs = self.spec.craft.prefilter.sample_rate_hz;
        let top = set.internal_rate_hz / 2.0;
        let mut out = self.analog(x, y, f)?;
        let mut m = 1.0;
        while m * fs - f.iter().copied().fold(0.0, f64::max) < top {
            for (sign, conj) in [(-1.0, true), (1.0, false)] {
                let img: Vec<f64> = f.iter().map(|&fi| m * fs + sign * fi).collect();
                let ok: Vec<usize> = (0..f.len())
                    .filter(|&i| img[i] > 0.0 && img[i] < top)
                    .collect();
                let fi: Vec<f64> = ok.iter().map(|&i| img[i]).collect();
                if fi.is_empty() {
                    continue;
                }
                let v = self.analog(x, y, &fi)?;
                for (k, &i) in ok.iter().enumerate() {
                    out[i] += if conj { v[k].conj() } else { v[k] };
                }
            }
            m += 1.0;
        }
        if x == y {
            let floor = set.noise_floor_psd(self.spec.channels[x].output.quantity(), fs);
            out.iter_mut().for_each(|v| *v += floor);
        }
        Ok(out)
    }

    /// The expectation of a Welch estimate (window `w`, density scaling) at bin frequencies
    /// `bins`: the analog spectrum averaged with the window's spectral weight |W(f − f_k)|² over
    /// ±4 bins on a 16× finer grid, plus the folded images and the noise floor at the bin
    /// centres (both smooth on the scale of a bin).
    pub fn welch(
        &self,
        x: usize,
        y: usize,
        bins: &[f64],
        w: &[f64],
    ) -> Result<Vec<Complex64>, ModelError> {
        let fs = self.spec.craft.prefilter.sample_rate_hz;
        let df = fs / w.len() as f64;
        let offs = crate::spectral::bin_offsets(df, 4, 16);
        let weight = crate::spectral::spectral_weights(w, fs, &offs);
        let grid: Vec<f64> = bins
            .iter()
            .flat_map(|&b| offs.iter().map(move |&d| (b + d).abs().max(1e-3)))
            .collect();
        let s = self.analog(x, y, &grid)?;
        let rec = self.recorded(x, y, bins)?;
        let direct = self.analog(x, y, bins)?;
        Ok(bins
            .iter()
            .enumerate()
            .map(|(k, _)| {
                let chunk = &s[k * offs.len()..(k + 1) * offs.len()];
                chunk
                    .iter()
                    .zip(&weight)
                    .map(|(v, wt)| v * *wt)
                    .sum::<Complex64>()
                    + (rec[k] - direct[k])
            })
            .collect())
    }
}
