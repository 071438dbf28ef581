//! Covariance-driven stochastic subspace identification (SSI-COV; Peeters & De Roeck 1999).
//!
//! For outputs y(t) of a linear system driven by white noise, the correlations factor as
//! R_k = C A^(k−1) G. Stacked into the block Toeplitz matrix
//! T = [R_i R_(i−1) … R_1; R_(i+1) … R_2; …; R_(2i−1) … R_i], T = O Γ with the observability
//! matrix O = [C; C A; …; C A^(i−1)]. The SVD T = U S Vᵀ truncated to order n gives
//! O = U_n S_n^½, C = its first block row and A by least squares from the shift
//! O_(without last block row) A = O_(without first block row). The poles μ of A give the
//! continuous-time λ = ln(μ)/Δt, the undamped natural frequency |λ|/2π and the damping ratio
//! −Re λ/|λ|; the mode shape is C ψ for the eigenvector ψ. One SVD serves every order.

use nalgebra::DMatrix;
use num_complex::Complex64;

/// A pole of one model order.
#[derive(Debug, Clone)]
pub struct Pole {
    /// Undamped natural frequency |λ|/2π [Hz].
    pub f_n_hz: f64,
    /// Damping ratio −Re λ/|λ| [-].
    pub zeta: f64,
    /// Mode shape C ψ over the channels, in the units the correlations were formed in.
    pub shape: Vec<Complex64>,
}

/// The SVD of the block Toeplitz matrix, kept for the realisations of every order.
pub struct Realisation {
    /// Left singular vectors, first `max_order` columns ((i·l) × max_order).
    u: DMatrix<f64>,
    /// The singular values, descending.
    pub singular_values: Vec<f64>,
    /// Channels l.
    l: usize,
}

/// Why a realisation failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SsiError {
    /// Fewer correlations than the block rows need.
    #[error(
        "{block_rows} block rows need correlations up to lag {needed}, only {have} were formed"
    )]
    TooFewLags {
        /// i.
        block_rows: usize,
        /// 2i − 1.
        needed: usize,
        /// What was given.
        have: usize,
    },
    /// The SVD or the least-squares step failed (a degenerate record).
    #[error("the subspace step failed: {0}")]
    Numerical(String),
}

/// The block Toeplitz matrix of `r` (R_0 … R_k, each l × l) with `block_rows` block rows,
/// factored by SVD; `max_order` columns of U are kept.
pub fn realise(
    r: &[DMatrix<f64>],
    block_rows: usize,
    max_order: usize,
) -> Result<Realisation, SsiError> {
    let i = block_rows;
    if r.len() < 2 * i {
        return Err(SsiError::TooFewLags {
            block_rows: i,
            needed: 2 * i - 1,
            have: r.len().saturating_sub(1),
        });
    }
    let l = r[0].nrows();
    let mut t = DMatrix::<f64>::zeros(i * l, i * l);
    for a in 0..i {
        for b in 0..i {
            t.view_mut((a * l, b * l), (l, l)).copy_from(&r[i + a - b]);
        }
    }
    // U and S from the symmetric eigenproblem of T Tᵀ: nalgebra's SVD of the rank-deficient T
    // left the leading singular vectors inexact (a 0.1 % pole error on exact correlations), the
    // symmetric QR algorithm does not; the squared condition number is harmless for the ≤ 40
    // leading directions kept.
    let tt = &t * t.transpose();
    let eig = nalgebra::SymmetricEigen::new(tt);
    let mut idx: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let keep = max_order.min(idx.len());
    let mut uk = DMatrix::<f64>::zeros(i * l, keep);
    for (c, &j) in idx[..keep].iter().enumerate() {
        uk.set_column(c, &eig.eigenvectors.column(j));
    }
    let singular_values = idx
        .iter()
        .map(|&j| eig.eigenvalues[j].max(0.0).sqrt())
        .collect();
    Ok(Realisation {
        u: uk,
        singular_values,
        l,
    })
}

impl Realisation {
    /// The largest order this realisation can give.
    pub fn max_order(&self) -> usize {
        self.u.ncols()
    }

    /// The poles of order `n` (≤ [`Realisation::max_order`]) at sample interval `dt_s` [s],
    /// one per complex-conjugate pair (Im λ > 0); real poles are dropped.
    pub fn poles(&self, n: usize, dt_s: f64) -> Result<Vec<Pole>, SsiError> {
        let l = self.l;
        let rows = self.u.nrows();
        let n = n.min(self.max_order());
        let mut o = self.u.columns(0, n).into_owned();
        for c in 0..n {
            let s = self.singular_values[c].max(0.0).sqrt();
            o.column_mut(c).scale_mut(s);
        }
        let up = o.rows(0, rows - l).into_owned();
        let down = o.rows(l, rows - l).into_owned();
        // least squares by QR (up has full column rank n)
        let qr = up.qr();
        let qtb = qr.q().transpose() * &down;
        let a = qr
            .r()
            .solve_upper_triangular(&qtb)
            .ok_or_else(|| SsiError::Numerical("a rank-deficient shift".into()))?;
        let c = o.rows(0, l).into_owned();
        let mu = a.complex_eigenvalues();
        let ac = a.map(|v| Complex64::new(v, 0.0));
        let cc = c.map(|v| Complex64::new(v, 0.0));
        let two_pi = 2.0 * std::f64::consts::PI;
        let mut out = Vec::new();
        for &m in mu.iter() {
            if m.im <= 0.0 || m.norm() == 0.0 {
                continue;
            }
            let lam = m.ln() / dt_s;
            let Some(psi) = eigenvector(&ac, m) else {
                continue;
            };
            let shape = &cc * psi;
            out.push(Pole {
                f_n_hz: lam.norm() / two_pi,
                zeta: -lam.re / lam.norm(),
                shape: shape.iter().copied().collect(),
            });
        }
        Ok(out)
    }
}

/// The eigenvector of `a` for eigenvalue `mu` by one step of inverse iteration from a hair off
/// the eigenvalue (the near-singular direction dominates the solution), unit norm.
fn eigenvector(a: &DMatrix<Complex64>, mu: Complex64) -> Option<nalgebra::DVector<Complex64>> {
    let n = a.nrows();
    let shift = mu * (1.0 + 1e-10) + Complex64::new(1e-14, 1e-14);
    let m = a - DMatrix::<Complex64>::identity(n, n) * shift;
    let b = nalgebra::DVector::<Complex64>::from_element(n, Complex64::new(1.0, 0.3));
    let mut v = m.lu().solve(&b)?;
    let norm = v.norm();
    if !norm.is_finite() || norm == 0.0 {
        return None;
    }
    v.unscale_mut(norm);
    Some(v)
}

/// Modal assurance criterion |aᴴb|² / (|a|²|b|²) [0, 1].
pub fn mac(a: &[Complex64], b: &[Complex64]) -> f64 {
    let ab: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        ab.norm_sqr() / (aa * bb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact correlations of a known two-mode discrete system: SSI returns its poles.
    #[test]
    fn exact_correlations_of_a_two_mode_system_give_its_poles() {
        let dt = 0.02;
        let modes = [(1.5, 0.25), (5.0, 0.05)];
        // R_k = C A^(k-1) G with A block-diagonal in the modal coordinates (real form)
        let mut a = DMatrix::<f64>::zeros(4, 4);
        for (j, &(f, z)) in modes.iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * f;
            let lam = Complex64::new(-z * w, w * (1.0 - z * z).sqrt());
            let mu = (lam * dt).exp();
            a[(2 * j, 2 * j)] = mu.re;
            a[(2 * j, 2 * j + 1)] = -mu.im;
            a[(2 * j + 1, 2 * j)] = mu.im;
            a[(2 * j + 1, 2 * j + 1)] = mu.re;
        }
        let c = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 0.2, 0.5, -0.1, 0.8, 0.0, -1.0, 0.3, 0.3, 0.4, 0.9, 0.2],
        );
        let g = DMatrix::from_row_slice(
            4,
            3,
            &[
                0.5, 0.1, 0.2, -0.2, 0.4, 0.1, 0.3, 0.3, -0.5, 0.1, -0.2, 0.6,
            ],
        );
        let mut r = vec![DMatrix::<f64>::zeros(3, 3)];
        let mut ak = DMatrix::<f64>::identity(4, 4);
        for _ in 1..40 {
            r.push(&c * &ak * &g);
            ak = &ak * &a;
        }
        let real = realise(&r, 15, 10).unwrap();
        let mut p = real.poles(4, dt).unwrap();
        p.sort_by(|x, y| x.f_n_hz.total_cmp(&y.f_n_hz));
        assert_eq!(p.len(), 2);
        for (got, &(f, z)) in p.iter().zip(&modes) {
            assert!((got.f_n_hz - f).abs() < 1e-8 * f, "{} vs {f}", got.f_n_hz);
            assert!((got.zeta - z).abs() < 1e-8, "{} vs {z}", got.zeta);
        }
        // the shapes are the columns of C in the modal coordinates (up to scale): C (e1 − i e2)
        let want: Vec<Complex64> = (0..3)
            .map(|row| Complex64::new(c[(row, 0)], -c[(row, 1)]))
            .collect();
        assert!(
            mac(&p[0].shape, &want) > 1.0 - 1e-9,
            "{}",
            mac(&p[0].shape, &want)
        );
    }

    #[test]
    fn too_few_lags_is_an_error() {
        let r = vec![DMatrix::<f64>::identity(2, 2); 5];
        assert!(matches!(
            realise(&r, 3, 4),
            Err(SsiError::TooFewLags { .. })
        ));
    }
}
