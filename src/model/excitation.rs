//! The model's independent excitations and their spectra: the sea (the encounter wave spectrum)
//! and, where the craft file's `[synth]` gives a level, broadband leakage-area variation at each
//! seal ("seal flutter"). Used to synthesise trials and to form multi-input model spectra.

use super::{Input, Model, AP, FP};

/// One-sided spectrum of the flutter area at seal e [m⁴/Hz]: flat to the band edge with an
/// 8th-order roll-off, scaled so that its integral is rms².
pub fn flutter_shape(f: f64, band: f64) -> f64 {
    1.0 / (1.0 + (f / band).powi(8))
}

/// ∫_0^∞ 1/(1 + (f/B)^8) df = B (π/8)/sin(π/8).
pub fn flutter_norm(band: f64) -> f64 {
    let a = std::f64::consts::PI / 8.0;
    band * a / a.sin()
}

/// An independent excitation and its one-sided spectrum [input²/Hz].
pub type Excitation = (Input, Box<dyn Fn(f64) -> f64 + Sync + Send>);

/// The independent inputs of a synthetic trial: the sea (when H_s > 0; one input per heading
/// of a short-crested sea) and the flutter at each seal whose `[synth] flutter_area_rms` is
/// non-zero.
pub fn excitations(model: &Model, set: &crate::craft::SynthSettings) -> Vec<Excitation> {
    let mut inputs: Vec<Excitation> = Vec::new();
    let sea = model.consts.sea;
    for input in model.sea_inputs() {
        if let Some((enc, share)) = model.sea_share(input) {
            inputs.push((input, Box::new(move |f| share * enc.s_fe(&sea, f))));
        }
    }
    for e in [AP, FP] {
        let rms = set.flutter_area_rms[e];
        if rms > 0.0 {
            let band = set.flutter_band_hz;
            let level = rms * rms / flutter_norm(band);
            inputs.push((
                Input::Leak(e),
                Box::new(move |f| level * flutter_shape(f, band)),
            ));
        }
    }
    inputs
}
