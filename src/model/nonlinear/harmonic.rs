//! Harmonic-balance prediction of a limit cycle: the linear system with the leakage and the fan
//! replaced by their *sinusoidal-input* describing functions at the cycle's amplitude, and the
//! amplitude at which the critical root reaches the imaginary axis.
//!
//! For a trial amplitude X of the pressure at the reference point, the critical mode's shape
//! (from the previous evaluation) gives the gap amplitude a_e at each seal and the pressure
//! amplitude P_i at each fan outlet; the seals get N_s(z_m/a_e) and the mean area
//! A_const + b·E[max(0, z_m + a sin θ)] ([`crate::model::leakage::sine_gain`]), each fan the slope
//! (1/(πP)) ∫ Q(p0 + P sin θ) sin θ dθ of its curve; the orifice law √p at each seal, under
//! the seal's pressure amplitude, scales the seal's conductance by its first-harmonic slope and
//! the area-modulation gain by its mean (one nonlinearity at a time: a product of describing
//! functions, not the describing function of the product). X is found by bisection on log X
//! where the real part of the critical root changes sign; the cycle's frequency is that root's.
//! The shift of the mean pressure is left out: a first-harmonic estimate, good when one mode
//! dominates the cycle.

use num_complex::Complex64;

use crate::craft::fan_curve::FanCurve;
use crate::craft::Craft;
use crate::model::consts::{AP, FP};
use crate::model::leakage::{sine_gain, sine_mean_opening};
use crate::model::modes::{eigenvalues, mode_shape, F_REF_HZ};
use crate::model::system::MU0;
use crate::model::{Linearisation, Model, ModelError};

/// A predicted limit cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Amplitude (peak) of the dynamic pressure at the reference point [Pa].
    pub amplitude_pa: f64,
    /// Frequency [Hz].
    pub freq_hz: f64,
}

/// The oscillatory root up to `fmax_hz` with the largest real part, or `None` without one.
pub fn critical_root(model: &Model, lin: &Linearisation, fmax_hz: f64) -> Option<Complex64> {
    let fz = model.freeze(lin);
    eigenvalues(model, &fz, F_REF_HZ)
        .into_iter()
        .filter(|s| s.im > 1e-6 && s.re.is_finite())
        .filter(|s| s.im <= 2.0 * std::f64::consts::PI * fmax_hz)
        .max_by(|a, b| a.re.total_cmp(&b.re))
}

/// The slope of the first harmonic of Q(p0 + P sin θ) [m³/(s Pa)].
fn fan_slope(curve: &FanCurve, p0: f64, amp: f64) -> f64 {
    if amp <= 1e-9 * p0 {
        return curve.eval(p0).1;
    }
    let n = 64;
    let mut acc = 0.0;
    for i in 0..n {
        let th = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
        acc += curve.eval(p0 + amp * th.sin()).0 * th.sin();
    }
    acc * 2.0 / (n as f64 * amp)
}

/// The orifice law sgn(p)√|p| under p = p0 + P sin θ: its first-harmonic slope and its mean,
/// each relative to the small-signal values 1/(2√p0) and √p0.
fn orifice(p0: f64, amp: f64) -> (f64, f64) {
    if amp <= 1e-9 * p0 {
        return (1.0, 1.0);
    }
    let n = 128;
    let (mut g, mut m) = (0.0, 0.0);
    for i in 0..n {
        let th = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
        let p = p0 + amp * th.sin();
        let q = p.signum() * p.abs().sqrt();
        g += q * th.sin();
        m += q;
    }
    let slope = g * 2.0 / (n as f64 * amp);
    (slope * 2.0 * p0.sqrt(), m / n as f64 / p0.sqrt())
}

struct Evaluation {
    root: Complex64,
    shape: Vec<Complex64>,
}

/// The harmonic-balance limit cycle of `model` about `lin` (calm water), with amplitudes
/// referred to the pressure at cushion position `x_ref` [m], for the modes up to `fmax_hz`:
/// `None` when the linearised craft is stable there (no cycle), or when no amplitude up to
/// 5 p0 stabilises it (no bounded cycle).
pub fn predict(
    craft: &Craft,
    model: &Model,
    lin: &Linearisation,
    x_ref: f64,
    fmax_hz: f64,
) -> Result<Option<Prediction>, ModelError> {
    let k = &model.consts;
    let curves: Vec<FanCurve> = craft
        .fans
        .iter()
        .map(|f| FanCurve::of_fan(f, k.p0).map_err(ModelError::Unsupported))
        .collect::<Result<_, _>>()?;
    let eval = |x: f64, shape: &[Complex64]| -> Option<Evaluation> {
        let p_ref: Complex64 = (0..=k.n_modes)
            .map(|j| shape[MU0 + j] * k.r(j, x_ref))
            .sum::<Complex64>()
            * k.p0;
        let scale = x / p_ref.norm().max(1e-300);
        let mut l = lin.clone();
        for e in [AP, FP] {
            let xe = k.x_seal[e];
            let mut z = shape[0] - (xe + k.x_c) * shape[1];
            if let (true, Some(bag), Some(ib)) = (e == AP, &k.bag, model.i_bag()) {
                let p_aft: Complex64 =
                    (0..=k.n_modes).map(|j| shape[MU0 + j]).sum::<Complex64>() * k.p0;
                z += shape[ib] * (bag.dh_dpb * k.p0) + p_aft * bag.dh_dpc;
            }
            let a = z.norm() * scale;
            let p_e: Complex64 = (0..=k.n_modes)
                .map(|j| shape[MU0 + j] * k.r(j, xe))
                .sum::<Complex64>()
                * k.p0;
            let (gain_sqrt, mean_sqrt) = orifice(k.p0, p_e.norm() * scale);
            l.n_r[e] = sine_gain(lin.z_m[e], a) * mean_sqrt;
            l.a_bar[e] = (lin.a_const[e] + k.b * sine_mean_opening(lin.z_m[e], a)) * gain_sqrt;
        }
        let mut m = model.clone();
        for (i, (f, curve)) in m.consts.fans.iter_mut().zip(&curves).enumerate() {
            let pf: Complex64 = (0..=k.n_modes)
                .map(|j| shape[MU0 + j] * k.r(j, craft.fans[i].x))
                .sum::<Complex64>()
                * k.p0;
            f.2 = fan_slope(curve, k.p0, pf.norm() * scale);
        }
        let root = critical_root(&m, &l, fmax_hz)?;
        let shape = mode_shape(&m, &m.freeze(&l), root)?;
        Some(Evaluation { root, shape })
    };
    let Some(s0) = critical_root(model, lin, fmax_hz) else {
        return Ok(None);
    };
    if s0.re <= 0.0 {
        return Ok(None);
    }
    let Some(shape0) = mode_shape(model, &model.freeze(lin), s0) else {
        return Ok(None);
    };
    // bracket: grow X from 10⁻⁴ p0 until the critical root is stable
    let mut lo = (
        1e-4 * k.p0,
        Evaluation {
            root: s0,
            shape: shape0,
        },
    );
    let mut hi = None;
    let mut x = lo.0;
    while x < 5.0 * k.p0 {
        x *= 2.0;
        let Some(e) = eval(x, &lo.1.shape) else {
            return Ok(None);
        };
        if e.root.re <= 0.0 {
            hi = Some((x, e));
            break;
        }
        lo = (x, e);
    }
    let Some(mut hi) = hi else {
        return Ok(None);
    };
    for _ in 0..40 {
        let mid = (lo.0 * hi.0).sqrt();
        let Some(e) = eval(mid, &lo.1.shape) else {
            break;
        };
        if e.root.re > 0.0 {
            lo = (mid, e);
        } else {
            hi = (mid, e);
        }
        if hi.0 / lo.0 < 1.0 + 1e-6 {
            break;
        }
    }
    Ok(Some(Prediction {
        amplitude_pa: (lo.0 * hi.0).sqrt(),
        freq_hz: 0.5 * (lo.1.root.im + hi.1.root.im) / (2.0 * std::f64::consts::PI),
    }))
}
