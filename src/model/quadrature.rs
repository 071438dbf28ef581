//! Quadrature of spectra over a frequency grid (the variances of the describing functions, the
//! vent command and the design studies' weighted responses).

/// Trapezoid rule of `y` over `x` (the same length; `x` increasing): ∫ y dx.
pub fn trapezoid(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| 0.5 * (x[1] - x[0]) * (y[0] + y[1]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact for a straight line, second order for a parabola.
    #[test]
    fn trapezoid_is_exact_for_lines_and_converges_on_a_parabola() {
        let x: Vec<f64> = (0..=10).map(|i| i as f64 * 0.3).collect();
        let line: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        assert!((trapezoid(&x, &line) - (9.0 + 3.0)).abs() < 1e-12);
        let err = |n: usize| {
            let x: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
            let y: Vec<f64> = x.iter().map(|v| v * v).collect();
            (trapezoid(&x, &y) - 1.0 / 3.0).abs()
        };
        assert!((err(10) / err(20) - 4.0).abs() < 1e-6);
        assert_eq!(trapezoid(&[1.0], &[5.0]), 0.0);
    }
}
