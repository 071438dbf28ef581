//! Resonances of the coupled linear system (MODEL.md §14).
//!
//! The sidehull coefficients are frozen at a reference frequency (3 Hz), so that the assembled
//! matrix in polynomial row form is exactly P(s) = s²M + sC + K with real M, C, K (read off as
//! K = P(0), C = (P(1) − P(−1))/2, M = (P(1) + P(−1))/2 − K). The bag row has no s² term, so μ_b
//! is a first-order state: with w = sμ_b eliminated through the bag row, the state
//! z = [x_q, s x_q, μ_b] (q: every unknown but μ_b) obeys s z = A z, a real standard eigenproblem
//! of size 2n_q + 1, solved after a diagonal balancing by nalgebra's Schur decomposition.
//! For each root: f_d = Im s/2π, f_n = |s|/2π, ζ = −Re s/|s|, and the dominant component from
//! the null vector of P(s) weighted by energy (kinetic for the motions, compression for the
//! cushion and the bag).

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::hydro::Coeffs;
use super::lu::Solver;
use super::system::{Frozen, Model};

/// Reference frequency at which the sidehull coefficients are frozen [Hz].
pub const F_REF_HZ: f64 = 3.0;

/// One resonance.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Root {
    /// The eigenvalue s [1/s].
    pub re: f64,
    /// Im s [rad/s].
    pub im: f64,
    /// Damped frequency Im s/2π [Hz].
    pub f_d_hz: f64,
    /// Undamped frequency |s|/2π [Hz].
    pub f_n_hz: f64,
    /// Damping ratio −Re s/|s|.
    pub zeta: f64,
    /// The dominant degree of freedom: `heave`, `pitch`, `uniform`, `mode j`, `bag`.
    pub dominant: String,
    /// Its share of the mode's energy.
    pub share: f64,
    /// The second largest component and its share.
    pub second: (String, f64),
}

impl Root {
    /// A root with Re s > 0: the linearised craft is unstable in this mode.
    pub fn is_unstable(&self) -> bool {
        self.re > 0.0
    }
}

/// The polynomial matrices (M, C, K) of P(s) with the hydro coefficients `hy`.
pub fn polynomial(
    model: &Model,
    fz: &Frozen,
    hy: &Coeffs,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = model.n_unknowns();
    let mut sol = Solver::new(n);
    let mut eval = |s: f64| {
        model.assemble(fz, Complex64::new(s, 0.0), hy, None, &mut sol);
        DMatrix::from_fn(n, n, |r, c| sol.a[r * n + c].re)
    };
    let (p0, p1, pm) = (eval(0.0), eval(1.0), eval(-1.0));
    let c = (&p1 - &pm) * 0.5;
    let m = (&p1 + &pm) * 0.5 - &p0;
    (m, c, p0)
}

/// The first-order system matrix A with s z = A z (see the module notes).
pub fn companion(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    bag: Option<usize>,
) -> DMatrix<f64> {
    let n = m.nrows();
    let q: Vec<usize> = (0..n).filter(|&i| Some(i) != bag).collect();
    let nq = q.len();
    let sub = |a: &DMatrix<f64>| DMatrix::from_fn(nq, nq, |r, cc| a[(q[r], q[cc])]);
    let (mut mq, mut cq, mut kq) = (sub(m), sub(c), sub(k));
    let size = 2 * nq + usize::from(bag.is_some());
    let mut a = DMatrix::zeros(size, size);
    // rows of s x = v
    for i in 0..nq {
        a[(i, nq + i)] = 1.0;
    }
    let mut coef_mu = nalgebra::DVector::zeros(nq);
    if let Some(b) = bag {
        let col = |a: &DMatrix<f64>| nalgebra::DVector::from_fn(nq, |r, _| a[(q[r], b)]);
        let row = |a: &DMatrix<f64>| nalgebra::RowDVector::from_fn(nq, |_, cc| a[(b, q[cc])]);
        let (m_qb, c_qb, k_qb) = (col(m), col(c), col(k));
        let (c_bq, k_bq) = (row(c), row(k));
        let (c_bb, k_bb) = (c[(b, b)], k[(b, b)]);
        let d = &c_qb - &m_qb * (k_bb / c_bb);
        mq -= &m_qb * &c_bq / c_bb;
        cq -= &m_qb * &k_bq / c_bb + &d * &c_bq / c_bb;
        kq -= &d * &k_bq / c_bb;
        coef_mu = -(&k_qb - &d * (k_bb / c_bb));
        // s μ_b = −(C_bq v + K_bq x + K_bb μ_b)/C_bb
        let last = 2 * nq;
        for i in 0..nq {
            a[(last, i)] = -k_bq[i] / c_bb;
            a[(last, nq + i)] = -c_bq[i] / c_bb;
        }
        a[(last, last)] = -k_bb / c_bb;
    }
    let minv = mq
        .try_inverse()
        .expect("the mass-like matrix is invertible");
    let ax = -&minv * &kq;
    let av = -&minv * &cq;
    for r in 0..nq {
        for cc in 0..nq {
            a[(nq + r, cc)] = ax[(r, cc)];
            a[(nq + r, nq + cc)] = av[(r, cc)];
        }
    }
    if bag.is_some() {
        let au = &minv * &coef_mu;
        for r in 0..nq {
            a[(nq + r, 2 * nq)] = au[r];
        }
    }
    a
}

/// Balances `a` in place by a diagonal similarity with powers of two (Parlett & Reinsch), so
/// that rows and columns of very different units do not spoil the eigenvalues.
pub fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    loop {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut f, s) = (1.0, c + r);
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * s {
                done = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

/// The eigenvalues of the model linearised by `fz`, sidehull coefficients frozen at `f_ref_hz`.
pub fn eigenvalues(model: &Model, fz: &Frozen, f_ref_hz: f64) -> Vec<Complex64> {
    let hy = model.hulls.coeffs(
        2.0 * std::f64::consts::PI * f_ref_hz,
        model.k.encounter.u_mps,
    );
    let (m, c, k) = polynomial(model, fz, &hy);
    let mut a = companion(&m, &c, &k, model.i_bag());
    balance(&mut a);
    a.complex_eigenvalues().iter().copied().collect()
}

fn label(model: &Model, i: usize) -> String {
    match i {
        0 => "heave".into(),
        1 => "pitch".into(),
        2 => "uniform".into(),
        _ if Some(i) == model.i_bag() => "bag".into(),
        _ => format!("mode {}", i - 2),
    }
}

/// The resonances below `f_max_hz` (one per conjugate pair, overdamped real roots excluded),
/// by increasing damped frequency.
pub fn resonances(model: &Model, fz: &Frozen, f_max_hz: f64) -> Vec<Root> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let hy = model
        .hulls
        .coeffs(two_pi * F_REF_HZ, model.k.encounter.u_mps);
    let n = model.n_unknowns();
    let k = &model.k;
    let mut sol = Solver::new(n);
    let mut roots: Vec<Root> = eigenvalues(model, fz, F_REF_HZ)
        .into_iter()
        .filter(|s| s.im > 1e-9 && s.im / two_pi <= f_max_hz)
        .map(|s| {
            // Null vector of P(s): solve P(s') v = 1 at s' a hair off the root.
            let sp = s * (1.0 + 1e-9);
            model.assemble(fz, sp, &hy, None, &mut sol);
            sol.b.iter_mut().for_each(|v| *v = Complex64::new(1.0, 0.0));
            let ok = sol.solve().is_ok();
            let v = &sol.b;
            let mut e: Vec<(usize, f64)> = (0..n)
                .map(|i| {
                    let a = if ok { v[i].norm_sqr() } else { 0.0 };
                    let w = match i {
                        0 => model.hulls.mass * s.norm_sqr(),
                        1 => model.hulls.inertia * s.norm_sqr(),
                        _ if Some(i) == model.i_bag() => {
                            let b = k.bag.as_ref().expect("bag");
                            (b.c_b + b.dvb_dpb) * k.p0 * k.p0
                        }
                        _ => k.k1j(i - 2) * k.p0 / k.rho0,
                    };
                    (i, a * w)
                })
                .collect();
            let total: f64 = e.iter().map(|x| x.1).sum::<f64>().max(1e-300);
            e.sort_by(|a, b| b.1.total_cmp(&a.1));
            Root {
                re: s.re,
                im: s.im,
                f_d_hz: s.im / two_pi,
                f_n_hz: s.norm() / two_pi,
                zeta: -s.re / s.norm(),
                dominant: label(model, e[0].0),
                share: e[0].1 / total,
                second: (label(model, e[1].0), e[1].1 / total),
            }
        })
        .collect();
    roots.sort_by(|a, b| a.f_d_hz.total_cmp(&b.f_d_hz));
    roots
}
