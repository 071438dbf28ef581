//! Seal leakage by statistical linearisation (MODEL.md §5.4).
//!
//! The leakage area is A = A_const + b·max(0, z) with z = z_m + z̃, z̃ zero-mean Gaussian of rms σ.
//! Booton's equivalent gain and the mean are
//! N_R = Φ(z_m/σ) and E[max(0, z)] = z_m Φ(z_m/σ) + σ φ(z_m/σ) (= N_B z_m, computed directly:
//! N_B diverges at z_m = 0 while the product stays 0.399σ). As σ → 0: N_R → H(z_m) (½ at 0) and
//! E → max(0, z_m).

use statrs::function::erf::erfc;

/// σ below which the σ → 0 limits are used [m].
pub const SIGMA_FLOOR: f64 = 1e-9;

/// Standard normal density φ(u).
pub fn phi(u: f64) -> f64 {
    (-0.5 * u * u).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Standard normal distribution Φ(u), accurate in both tails.
pub fn big_phi(u: f64) -> f64 {
    0.5 * erfc(-u / std::f64::consts::SQRT_2)
}

/// Booton gain N_R = Φ(z_m/σ) of max(0, z).
pub fn gain(z_m: f64, sigma: f64) -> f64 {
    if sigma < SIGMA_FLOOR {
        if z_m > 0.0 {
            1.0
        } else if z_m < 0.0 {
            0.0
        } else {
            0.5
        }
    } else {
        big_phi(z_m / sigma)
    }
}

/// E[max(0, z)] for z ~ N(z_m, σ²) [m].
pub fn mean_opening(z_m: f64, sigma: f64) -> f64 {
    if sigma < SIGMA_FLOOR {
        z_m.max(0.0)
    } else {
        let u = z_m / sigma;
        z_m * big_phi(u) + sigma * phi(u)
    }
}

/// Mean leakage area Ā = A_const + b E[max(0, z)] [m²].
pub fn mean_area(a_const: f64, beam: f64, z_m: f64, sigma: f64) -> f64 {
    a_const + beam * mean_opening(z_m, sigma)
}

/// Sinusoidal-input describing function of max(0, z) for z = z_m + a sin θ (harmonic balance):
/// the first-harmonic gain N_s = (1/(πa)) ∫ max(0, z) sin θ dθ = ½ + (asin u + u√(1 − u²))/π
/// with u = z_m/a clipped to [−1, 1] (1 for a gap that never shuts, 0 for one that never opens).
pub fn sine_gain(z_m: f64, a: f64) -> f64 {
    if a <= 0.0 {
        return gain(z_m, 0.0);
    }
    let u = (z_m / a).clamp(-1.0, 1.0);
    0.5 + (u.asin() + u * (1.0 - u * u).sqrt()) / std::f64::consts::PI
}

/// The mean of max(0, z_m + a sin θ) over a cycle [m]:
/// (a/π)(√(1 − u²) + u(π/2 + asin u)), u = z_m/a clipped to [−1, 1].
pub fn sine_mean_opening(z_m: f64, a: f64) -> f64 {
    if a <= 0.0 {
        return z_m.max(0.0);
    }
    let u = z_m / a;
    if u >= 1.0 {
        return z_m;
    }
    if u <= -1.0 {
        return 0.0;
    }
    a / std::f64::consts::PI * ((1.0 - u * u).sqrt() + u * (0.5 * std::f64::consts::PI + u.asin()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoidal_describing_functions_against_quadrature() {
        let n = 20_000;
        for (zm, a) in [
            (0.1, 0.3),
            (-0.1, 0.25),
            (0.0, 0.2),
            (0.3, 0.1),
            (-0.3, 0.1),
        ] {
            let (mut g, mut m) = (0.0, 0.0);
            for i in 0..n {
                let th = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
                let v = (zm + a * th.sin()).max(0.0);
                g += v * th.sin();
                m += v;
            }
            let (g, m) = (g * 2.0 / (n as f64 * a), m / n as f64);
            assert!((g - sine_gain(zm, a)).abs() < 1e-6, "gain {zm} {a}: {g}");
            assert!(
                (m - sine_mean_opening(zm, a)).abs() < 1e-6,
                "mean {zm} {a}: {m}"
            );
        }
        assert_eq!(sine_gain(0.2, 0.0), 1.0);
        assert_eq!(sine_mean_opening(-0.2, 0.0), 0.0);
    }

    /// Monte-Carlo averages over a deterministic Gaussian sample (Box–Muller on a Weyl sequence).
    fn samples(n: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(n);
        let (a, b) = (0.754_877_666_246_692_8_f64, 0.569_840_290_998_053_2_f64);
        for i in 0..n / 2 {
            let u = ((i as f64 + 0.5) * a).fract();
            let v = ((i as f64 + 0.5) * b).fract();
            let r = (-2.0 * u.ln()).sqrt();
            out.push(r * (2.0 * std::f64::consts::PI * v).cos());
            out.push(r * (2.0 * std::f64::consts::PI * v).sin());
        }
        out
    }

    #[test]
    fn describing_functions_against_monte_carlo() {
        let z = samples(400_000);
        for (zm, s) in [
            (0.3, 0.1),
            (-0.1, 0.05),
            (0.0, 0.2),
            (0.03, 0.09),
            (-0.2, 0.3),
        ] {
            let n = z.len() as f64;
            let mean: f64 = z.iter().map(|g| (zm + s * g).max(0.0)).sum::<f64>() / n;
            // Booton: N_R = E[z̃ max(0, z)] / σ²
            let gain_mc: f64 =
                z.iter().map(|g| s * g * (zm + s * g).max(0.0)).sum::<f64>() / n / (s * s);
            assert!((mean - mean_opening(zm, s)).abs() < 2e-3 * s, "E: {zm} {s}");
            assert!(
                (gain_mc - gain(zm, s)).abs() < 5e-3,
                "N_R: {zm} {s}: {gain_mc}"
            );
        }
    }

    #[test]
    fn limits_and_continuity() {
        assert_eq!(gain(0.1, 0.0), 1.0);
        assert_eq!(gain(-0.1, 0.0), 0.0);
        assert_eq!(gain(0.0, 0.0), 0.5);
        assert_eq!(mean_opening(0.2, 0.0), 0.2);
        assert!((mean_opening(0.0, 1.0) - 0.398_942_280_401_432_7).abs() < 1e-15);
        // Continuous through z_m = 0, and tends to the limits as σ → 0.
        let e = |z| mean_opening(z, 0.05);
        assert!((e(1e-9) - e(-1e-9)).abs() < 1e-9);
        assert!((mean_opening(0.2, 1e-4) - 0.2).abs() < 1e-12);
        assert!((gain(0.2, 1e-4) - 1.0).abs() < 1e-12);
        assert!((big_phi(-8.0) - 6.220_960_574_271_78e-16).abs() < 1e-25);
    }
}
