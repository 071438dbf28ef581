//! Resonances of the coupled linear system (MODEL.md §14).
//!
//! The sidehull coefficients are frozen at a reference frequency (3 Hz), so that the assembled
//! matrix in polynomial row form is exactly P(s) = s²M + sC + K with real M, C, K (read off as
//! K = P(0), C = (P(1) − P(−1))/2, M = (P(1) + P(−1))/2 − K). The bag row has no s² term, so μ_b
//! is a first-order state: with w = sμ_b eliminated through the bag row, the state
//! z = [x_q, s x_q, μ_b] (q: every unknown but μ_b) obeys s z = A z, a real standard eigenproblem
//! of size 2n_q + 1, solved after a diagonal balancing by nalgebra's Schur decomposition.
//! A feeding-back vent or a fan with a bandwidth makes P(s) rational; their lags then become
//! extra unknowns ([`augmented_polynomial`]) and the quadratic problem is solved as a
//! generalised one ([`generalized_eigenvalues`]).
//! For each root: f_d = Im s/2π, f_n = |s|/2π, ζ = −Re s/|s|, and the dominant component from
//! the null vector of P(s) weighted by energy (kinetic for the motions, compression for the
//! cushion and the bag).

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::hydro::Coeffs;
use super::lu::Solver;
use super::system::MU0;
use super::system::{Frozen, Model};

/// Reference frequency at which the sidehull coefficients are frozen [Hz].
pub const F_REF_HZ: f64 = 3.0;

/// One resonance.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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

/// Scale of the vent-area unknown of [`augmented_polynomial`] [m²], so that its row and column are of
/// the size of the others before balancing.
const VENT_AREA_SCALE: f64 = 1e-3;

/// With a feeding-back vent or a fan with a bandwidth: (M, C, K) of the system augmented by
/// extra unknowns, so that the lags and a motion signal stay polynomial of degree ≤ 2
/// (substituted, they are rational or of degree 3). `None` when there is neither.
///
/// - The vent area a = ΔA_R/A_S: its row is (1 + s/ω_a) a − (g N_s/A_S) ŷ(s) = 0; its column
///   the outflow ρ_a K2,R A_S a in the continuity rows (× s) or (ρ_a/ρ_b) K2,R A_S a in the bag
///   row.
/// - Per lagged fan, the pressure its flow follows, φ = Σ_c r_c(x_F) μ_c/(1 + s/ω_F): its row
///   (1 + s/ω_F) φ − Σ_c r_c(x_F) μ_c = 0; its column −ρ0 p0 ∂Q/∂p r_j(x_F) φ in the continuity
///   rows (× s).
pub fn augmented_polynomial(
    model: &Model,
    fz: &Frozen,
    hy: &Coeffs,
) -> Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    use crate::craft::{RcsSignal, VentLocation};
    let k = &model.consts;
    let vent = k.rcs.as_ref().filter(|_| fz.vent_gain != 0.0);
    if vent.is_none() && fz.fan_lags.is_empty() {
        return None;
    }
    let mut open = fz.clone();
    open.rcs.iter_mut().for_each(|v| *v = 0.0);
    open.vent_gain = 0.0;
    open.fan_lags.clear();
    let (m0, c0, k0) = polynomial(model, &open, hy);
    let n = m0.nrows();
    let extra = usize::from(vent.is_some()) + fz.fan_lags.len();
    let grow = |a: &DMatrix<f64>| {
        let mut b = DMatrix::zeros(n + extra, n + extra);
        b.view_mut((0, 0), (n, n)).copy_from(a);
        b
    };
    let (mut m, mut c, mut kk) = (grow(&m0), grow(&c0), grow(&k0));
    if let Some(r) = vent {
        let a_s = VENT_AREA_SCALE;
        match (r.location, model.i_bag()) {
            (VentLocation::Bag, Some(ib)) => kk[(ib, n)] = r.density_ratio * r.k2 * a_s,
            _ => {
                for j in 0..=k.n_modes {
                    c[(MU0 + j, n)] = k.r(j, r.x) * k.rho_a * r.k2 * a_s;
                }
            }
        }
        kk[(n, n)] = 1.0;
        if let Some(w) = r.omega_a {
            c[(n, n)] = 1.0 / w;
        }
        let g = fz.vent_gain / a_s;
        let arm = -(r.tap_x + k.x_c);
        match r.signal {
            RcsSignal::Pressure => {
                for l in 0..=k.n_modes {
                    kk[(n, MU0 + l)] = -g * k.p0 * k.r(l, r.tap_x);
                }
            }
            RcsSignal::Velocity => {
                c[(n, 0)] = -g;
                c[(n, 1)] = -g * arm;
            }
            RcsSignal::Acceleration => {
                m[(n, 0)] = -g;
                m[(n, 1)] = -g * arm;
            }
        }
    }
    let first_fan = n + usize::from(vent.is_some());
    for (q, &(xf, coef, w)) in fz.fan_lags.iter().enumerate() {
        let i = first_fan + q;
        kk[(i, i)] = 1.0;
        c[(i, i)] = 1.0 / w;
        for j in 0..=k.n_modes {
            kk[(i, MU0 + j)] = -k.r(j, xf);
            c[(MU0 + j, i)] = coef * k.r(j, xf);
        }
    }
    Some((m, c, kk))
}

/// The finite eigenvalues of the quadratic problem (s²M + sC + K) x = 0 with M possibly
/// singular (first-order and algebraic unknowns): the linearisation A z = s B z,
/// A = [[0, I], [−K, −C]], B = [[I, 0], [0, M]], solved by shift and invert,
/// T = (A − σB)⁻¹B, λ(T) = 1/(s − σ); λ ≈ 0 are the infinite eigenvalues and are dropped.
pub fn generalized_eigenvalues(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Vec<Complex64> {
    let n = m.nrows();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        b[(i, i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -k[(i, j)];
            a[(n + i, n + j)] = -c[(i, j)];
            b[(n + i, n + j)] = m[(i, j)];
        }
    }
    // Equilibrate rows and columns of A (powers of two) so that the shift is of every row's size.
    let (dr, dc) = equilibrate(&a, &b);
    for i in 0..2 * n {
        for j in 0..2 * n {
            a[(i, j)] *= dr[i] * dc[j];
            b[(i, j)] *= dr[i] * dc[j];
        }
    }
    // A shift away from the physical roots (they have |s| ≳ 1 rad/s); the next if singular.
    for sigma in [-0.731, 0.913, -2.17, 3.3] {
        let Some(mut t) = (&a - &b * sigma).lu().solve(&b) else {
            continue;
        };
        balance(&mut t);
        let lam = t.complex_eigenvalues();
        let big = lam.iter().map(|l| l.norm()).fold(0.0, f64::max);
        return lam
            .iter()
            .filter(|l| l.norm() > 1e-10 * big)
            .map(|l| Complex64::new(sigma, 0.0) + Complex64::new(1.0, 0.0) / *l)
            .collect();
    }
    Vec::new()
}

/// Row and column scalings (powers of two) that bring the rows of A and B and the columns of A
/// to unit size.
fn equilibrate(a: &DMatrix<f64>, b: &DMatrix<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = a.nrows();
    let pow2 = |x: f64| {
        if x > 0.0 {
            2f64.powi(-x.log2().round() as i32)
        } else {
            1.0
        }
    };
    let dr: Vec<f64> = (0..n)
        .map(|i| {
            let row = (0..n)
                .map(|j| a[(i, j)].abs().max(b[(i, j)].abs()))
                .fold(0.0, f64::max);
            pow2(row)
        })
        .collect();
    let dc: Vec<f64> = (0..n)
        .map(|j| {
            let col = (0..n)
                .map(|i| (a[(i, j)] * dr[i]).abs().max((b[(i, j)] * dr[i]).abs()))
                .fold(0.0, f64::max);
            pow2(col)
        })
        .collect();
    (dr, dc)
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
        model.consts.encounter.u_mps,
    );
    if let Some((m, c, k)) = augmented_polynomial(model, fz, &hy) {
        // Rounding leaves the infinite eigenvalues of the singular B as huge finite ones: keep
        // only those within 10⁴ × the fastest physical time scale (the highest acoustic mode,
        // the louvre, the fans' lags, 10 Hz).
        let kk = &model.consts;
        let fastest = [
            kk.omega_j.last().copied().unwrap_or(0.0),
            kk.rcs.as_ref().and_then(|r| r.omega_a).unwrap_or(0.0),
            2.0 * std::f64::consts::PI * 10.0,
        ]
        .into_iter()
        .chain(fz.fan_lags.iter().map(|f| f.2))
        .fold(0.0, f64::max);
        return generalized_eigenvalues(&m, &c, &k)
            .into_iter()
            .filter(|s| s.norm() < 1e4 * fastest)
            .collect();
    }
    let (m, c, k) = polynomial(model, fz, &hy);
    let mut a = companion(&m, &c, &k, model.i_bag());
    balance(&mut a);
    a.complex_eigenvalues().iter().copied().collect()
}

/// The real (non-oscillatory) roots among `eig` with |s| ≤ 2π`f_max_hz`, the structural root
/// at s = 0 left out, in increasing order [1/s]. A positive one is a static instability: the
/// mean state leaves without oscillating (another equilibrium), which [`resonances`] cannot
/// show.
pub fn real_roots(eig: &[Complex64], f_max_hz: f64) -> Vec<f64> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut r: Vec<f64> = without_structural_root(eig.to_vec())
        .iter()
        .filter(|s| s.re.is_finite() && s.im.abs() <= 1e-9 * s.norm().max(1.0))
        .filter(|s| s.norm() <= two_pi * f_max_hz)
        .map(|s| s.re)
        .collect();
    r.sort_by(f64::total_cmp);
    r
}

/// `eig` without the structural root at s = 0 that scaling the continuity rows by s adds (the
/// smallest root, when below 10⁻⁶ 1/s).
pub fn without_structural_root(mut eig: Vec<Complex64>) -> Vec<Complex64> {
    if let Some(i) = (0..eig.len()).min_by(|&a, &b| eig[a].norm().total_cmp(&eig[b].norm())) {
        if eig[i].norm() < 1e-6 {
            eig.swap_remove(i);
        }
    }
    eig
}

/// The null vector of P(s) near root `s` into `sol.b` (P(s') v = 1 solved a hair off the root,
/// so the near-singular direction dominates); false when the solve fails.
fn shape_into(model: &Model, fz: &Frozen, hy: &Coeffs, s: Complex64, sol: &mut Solver) -> bool {
    let sp = s * (1.0 + 1e-9);
    model.assemble(fz, sp, hy, None, sol);
    sol.b.iter_mut().for_each(|v| *v = Complex64::new(1.0, 0.0));
    sol.solve().is_ok()
}

/// The mode shape x = [η3, η5, μ_0 … μ_N, (μ_b)] of root `s` (arbitrary scale and phase), with
/// the sidehull coefficients frozen at [`F_REF_HZ`]; `None` when it cannot be solved for.
pub fn mode_shape(model: &Model, fz: &Frozen, s: Complex64) -> Option<Vec<Complex64>> {
    let hy = model.hulls.coeffs(
        2.0 * std::f64::consts::PI * F_REF_HZ,
        model.consts.encounter.u_mps,
    );
    let mut sol = Solver::new(model.n_unknowns());
    shape_into(model, fz, &hy, s, &mut sol).then(|| sol.b.clone())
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
    resonances_of(model, fz, &eigenvalues(model, fz, F_REF_HZ), f_max_hz)
}

/// [`resonances`] from already computed eigenvalues `eig` (of [`eigenvalues`] at [`F_REF_HZ`]).
pub fn resonances_of(model: &Model, fz: &Frozen, eig: &[Complex64], f_max_hz: f64) -> Vec<Root> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let hy = model
        .hulls
        .coeffs(two_pi * F_REF_HZ, model.consts.encounter.u_mps);
    let n = model.n_unknowns();
    let k = &model.consts;
    let mut sol = Solver::new(n);
    let mut roots: Vec<Root> = eig
        .iter()
        .copied()
        .filter(|s| s.im > 1e-9 && s.im / two_pi <= f_max_hz)
        .map(|s| {
            let ok = shape_into(model, fz, &hy, s, &mut sol);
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
