//! Statistical quality of Welch estimates: equivalent degrees of freedom, χ² intervals of
//! auto-spectra, the coherence significance level.
//!
//! # References
//! Welch, P. D. (1967). The use of fast Fourier transform for the estimation of power spectra.
//! IEEE Trans. Audio Electroacoustics 15(2), 70–73.
//! Bendat, J. S. & Piersol, A. G. Random Data: Analysis and Measurement Procedures, ch. 8–9.

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Equivalent degrees of freedom of a Welch auto-spectrum from `k` segments of window `w`
/// stepped by `step` samples, for a Gaussian process whose spectrum is flat over the window's
/// bandwidth [Welch 1967, eq. 11]:
///
/// ν = 2K / (1 + 2 Σ_{l=1}^{K−1} (1 − l/K) ρ(l)²),  ρ(l) = Σ_n w[n] w[n + l·step] / Σ_n w[n]².
///
/// Hann with 50 % overlap gives ρ(1) = 1/6 and ν ≈ 1.89 K for large K.
pub fn welch_edof(w: &[f64], step: usize, k: usize) -> f64 {
    let norm: f64 = w.iter().map(|x| x * x).sum();
    let mut denom = 1.0;
    for l in 1..k {
        let shift = l * step;
        if shift >= w.len() {
            break;
        }
        let rho: f64 = w[..w.len() - shift]
            .iter()
            .zip(&w[shift..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / norm;
        denom += 2.0 * (1.0 - l as f64 / k as f64) * rho * rho;
    }
    2.0 * k as f64 / denom
}

/// Factors (lo, hi) such that [lo·Ŝ, hi·Ŝ] is the two-sided `level` confidence interval of a
/// spectrum estimated with `nu` degrees of freedom: lo = ν/χ²_{ν,(1+level)/2},
/// hi = ν/χ²_{ν,(1−level)/2}.
pub fn chi2_interval_factors(nu: f64, level: f64) -> (f64, f64) {
    let chi = ChiSquared::new(nu).expect("nu > 0");
    let a = (1.0 - level) / 2.0;
    (nu / chi.inverse_cdf(1.0 - a), nu / chi.inverse_cdf(a))
}

/// Coherence significance level for `n_d` independent averages: the value that the coherence of
/// two independent Gaussian signals exceeds with probability `alpha`, 1 − α^{1/(n_d − 1)}
/// [Bendat & Piersol; MODEL.md §17.3].
pub fn coherence_significance(n_d: f64, alpha: f64) -> f64 {
    if n_d <= 1.0 {
        1.0
    } else {
        1.0 - alpha.powf(1.0 / (n_d - 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::Window;
    use approx::assert_relative_eq;

    #[test]
    fn edof_limits() {
        let w = Window::Hann.periodic(512);
        // No overlap: independent segments, ν = 2K.
        assert_relative_eq!(welch_edof(&w, 512, 10), 20.0, epsilon = 1e-12);
        // Hann 50 %: ρ(1) = 1/6 exactly for the periodic window.
        let k = 1000;
        let nu = welch_edof(&w, 256, k);
        let want = 2.0 * k as f64 / (1.0 + 2.0 * (1.0 - 1.0 / k as f64) / 36.0);
        assert_relative_eq!(nu, want, max_relative = 1e-9);
        assert_relative_eq!(welch_edof(&w, 256, 1), 2.0, epsilon = 1e-12);
    }

    #[test]
    fn chi2_factors_bracket_one() {
        let (lo, hi) = chi2_interval_factors(10.0, 0.95);
        // scipy.stats.chi2.ppf(0.975, 10) = 20.4832, ppf(0.025, 10) = 3.24697
        assert_relative_eq!(lo, 10.0 / 20.483177350807395, max_relative = 1e-9);
        assert_relative_eq!(hi, 10.0 / 3.246972780236841, max_relative = 1e-9);
    }

    #[test]
    fn significance_formula() {
        assert_relative_eq!(
            coherence_significance(43.0, 0.05),
            1.0 - 0.05f64.powf(1.0 / 42.0)
        );
        assert_eq!(coherence_significance(1.0, 0.05), 1.0);
    }
}
