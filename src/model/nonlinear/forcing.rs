//! What drives the time-domain model from outside: the vector of [`super::plant::drive`] (wave
//! elevation at the seals, water volume and pumping rates under the cushion, sidehull wave
//! forces, seal flutter) as a function of time.
//!
//! Every drive channel is linear in the incident wave, with the transfer function per metre of
//! wave amplitude that the frequency-domain model uses for the same term ([`wave_transfer`]), so
//! a time-domain run and a frequency-domain run see the same sea. Deterministic drives live
//! here ([`Calm`], [`Sines`]); the random sea, filtered from the seeded noise streams that the
//! linear synthesis uses, lives in `synth` beside them.

use num_complex::Complex64;

use super::plant::{drive, Plant};
use crate::model::{Input, Model};

type C = Complex64;

/// A drive: the drive vector at time `t`. Calls come at non-decreasing times.
pub trait Drive {
    /// Writes the drive vector at `t` [s] into `w`.
    fn at(&mut self, t: f64, w: &mut [f64]);
}

/// No drive: calm water, no flutter.
#[derive(Debug, Clone, Copy, Default)]
pub struct Calm;

impl Drive for Calm {
    fn at(&mut self, _t: f64, w: &mut [f64]) {
        w.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// The drive channels per metre of incident-wave amplitude at encounter frequency `f_hz`
/// (crest at x = 0 at t = 0; layout [`drive`], then ζ at each of `extra_x`) for the wave that
/// sea input `input` brings ([`Model::wave_of`]: the head sea, or one heading of a short-crested
/// sea, whose cushion terms carry the beam average and whose sidehull forces the hulls' lateral
/// phase, as in the frequency-domain model).
pub fn wave_transfer(
    model: &Model,
    plant: &Plant,
    extra_x: &[f64],
    f_hz: f64,
    input: Input,
) -> Vec<C> {
    let k = &model.consts;
    let wave = model.wave_of(input, f_hz);
    let mut h = vec![C::new(0.0, 0.0); plant.n_drive(extra_x.len())];
    h[drive::ZETA_AP] = C::from_polar(wave.beam, wave.kx * k.x_seal[0]);
    h[drive::ZETA_FP] = C::from_polar(wave.beam, wave.kx * k.x_seal[1]);
    h[drive::WATER_VOLUME] = k.j_j(0, wave.kx) * k.b * wave.beam;
    let (f3, f5) = model.hulls.excitation(wave.we, wave.w0, wave.k, wave.kx);
    h[drive::F3] = f3 * wave.hull;
    h[drive::F5] = f5 * wave.hull;
    let iw = C::new(0.0, wave.we);
    for j in 0..=k.n_modes {
        h[drive::PUMP + j] = iw * k.b * k.j_j(j, wave.kx) * wave.beam;
    }
    let base = drive::PUMP + k.n_modes + 1;
    for (i, &x) in extra_x.iter().enumerate() {
        h[base + i] = C::from_polar(1.0, wave.kx * x);
    }
    h
}

/// A sum of regular waves (amplitude [m], encounter frequency [Hz], phase [rad] of the crest at
/// x = 0), evaluated exactly at any time: ζ(x, t) = Σ a cos(2πf t + φ + kx).
#[derive(Debug, Clone)]
pub struct Sines {
    /// Per component: angular frequency [rad/s] and the complex amplitude a e^{iφ} H of every
    /// drive channel.
    comps: Vec<(f64, Vec<C>)>,
}

impl Sines {
    /// The drive of `waves` (amplitude, frequency, phase) on `plant`, with ζ also at `extra_x`.
    pub fn new(model: &Model, plant: &Plant, waves: &[(f64, f64, f64)], extra_x: &[f64]) -> Sines {
        let comps = waves
            .iter()
            .map(|&(a, f, phase)| {
                let h = wave_transfer(model, plant, extra_x, f, Input::Wave);
                let c = C::from_polar(a, phase);
                (
                    2.0 * std::f64::consts::PI * f,
                    h.into_iter().map(|v| v * c).collect(),
                )
            })
            .collect();
        Sines { comps }
    }
}

impl Drive for Sines {
    fn at(&mut self, t: f64, w: &mut [f64]) {
        w.iter_mut().for_each(|v| *v = 0.0);
        for (om, h) in &self.comps {
            let e = C::from_polar(1.0, om * t);
            for (wi, hi) in w.iter_mut().zip(h) {
                *wi += (hi * e).re;
            }
        }
    }
}
