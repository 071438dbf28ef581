//! A structured solve of the per-frequency system: the modal block is diagonal plus low rank.
//!
//! Every coupling between acoustic modes goes through the local pressure at a few points (the
//! two seals, each fan, the vent; the bag face is the stern point), so the μ-block is
//! A_μμ = D + U·diag(c)·Wᵀ with D diagonal and rank r = 2 + fans (+ vent terms), r ≤ 6 here.
//! With the few other unknowns y = [η3, η5, μ_b]:
//! - Woodbury: A_μμ⁻¹R = D⁻¹R − D⁻¹U (diag(c)⁻¹ + WᵀD⁻¹U)⁻¹ WᵀD⁻¹R (in the equivalent
//!   form with c folded into W);
//! - Schur complement: (A_yy − A_yμ A_μμ⁻¹A_μy) y = b_y − A_yμ A_μμ⁻¹b_μ;
//! - back-substitution: μ = A_μμ⁻¹(b_μ − A_μy y).
//!
//! Cost O(N r) after assembly instead of the O(N³) dense LU; no allocation per frequency.
//! D_j = K1,j(ω_j² − ω² + …) vanishes on a lossless mode's own frequency: then, and for
//! `modal_coupling = "diagonal"`, [`solve`] declines and the caller uses the dense LU.

// Index loops over several parallel arrays read more plainly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use num_complex::Complex64;

use super::consts::AP;
use super::lu::Solver;
use super::system::MU0;
use super::system::{Frozen, Model};

type C = Complex64;
const ZERO: C = C::new(0.0, 0.0);

/// Most unknowns outside the modal block (η3, η5, μ_b).
const MAX_Y: usize = 3;
/// Most low-rank terms (2 seals + fans + vent bias + vent feedback).
const MAX_R: usize = 8;

/// Reusable buffers of the structured solve.
#[derive(Debug, Clone)]
pub struct Scratch {
    d: Vec<C>,
    x: Vec<C>,
    cap: Solver,
    small: Solver,
    wx: [C; MAX_R * (MAX_Y + 1)],
}

impl Scratch {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Scratch {
        let m = model.consts.n_modes + 1;
        Scratch {
            d: vec![ZERO; m],
            x: vec![ZERO; m * (MAX_Y + 1)],
            cap: Solver::new(1),
            small: Solver::new(1),
            wx: [ZERO; MAX_R * (MAX_Y + 1)],
        }
    }
}

/// Solves the system already assembled in `sol` (at s, linearisation `fz`) by structure.
/// Returns `false`, with `sol` left as assembled, when the dense solve must be used instead.
pub fn solve(model: &Model, fz: &Frozen, s: C, sol: &mut Solver, sc: &mut Scratch) -> bool {
    let k = &model.consts;
    let r = fz.lr_coef.len();
    if k.diagonal || r > MAX_R {
        return false;
    }
    let n = sol.n();
    let m = k.n_modes + 1;
    let ib = model.i_bag();
    let ny = 2 + usize::from(ib.is_some());
    let y_index = |c: usize| if c < 2 { c } else { ib.expect("bag") };
    // Coefficients c_t(s) of U diag(c) Wᵀ: s × coef, with the bag's stern terms on column 0.
    let mut coef = [ZERO; MAX_R];
    for t in 0..r {
        coef[t] = s * fz.lr_coef[t];
    }
    if let (Some(t), Some(vent)) = (fz.lr_rcs, &k.rcs) {
        coef[t] *= vent.lag(s);
    }
    for &(t, w) in &fz.lr_fan_lags {
        coef[t] /= 1.0 + s / w;
    }
    if let Some(bag) = &k.bag {
        coef[0] +=
            s * (fz.n_e[AP] * bag.dh_dpc * k.p0 + k.rho0 * k.p0 * (s * bag.dvc_dpc + bag.g_cb));
    }
    let (u, w) = (&fz.lr_u, &fz.lr_w);
    let mut dmax: f64 = 0.0;
    for j in 0..m {
        let mut uw = ZERO;
        for t in 0..r {
            uw += coef[t] * (u[t * m + j] * w[t * m + j]);
        }
        sc.d[j] = sol.a[(MU0 + j) * n + MU0 + j] - uw;
        dmax = dmax.max(sc.d[j].norm());
    }
    if sc.d.iter().any(|d| d.norm() < 1e-9 * dmax) {
        return false;
    }
    // X = D⁻¹ [b_μ, A_μy], column-major m × (1 + ny).
    let nr = 1 + ny;
    for j in 0..m {
        let inv = 1.0 / sc.d[j];
        sc.x[j] = sol.b[MU0 + j] * inv;
        for c in 0..ny {
            sc.x[(1 + c) * m + j] = sol.a[(MU0 + j) * n + y_index(c)] * inv;
        }
    }
    // Capacitance I + diag(c) Wᵀ D⁻¹ U (r × r) and diag(c) Wᵀ X (r × nr).
    if sc.cap.n() != r {
        sc.cap = Solver::new(r);
    }
    for a in 0..r {
        for b in 0..r {
            let mut v = ZERO;
            for j in 0..m {
                v += (w[a * m + j] * u[b * m + j]) / sc.d[j];
            }
            *sc.cap.at(a, b) = coef[a] * v + if a == b { 1.0 } else { 0.0 };
        }
        for c in 0..nr {
            let mut v = ZERO;
            for j in 0..m {
                v += w[a * m + j] * sc.x[c * m + j];
            }
            sc.wx[a * nr + c] = coef[a] * v;
        }
    }
    if sc.cap.factor().is_err() {
        return false;
    }
    for c in 0..nr {
        for a in 0..r {
            sc.cap.b[a] = sc.wx[a * nr + c];
        }
        sc.cap.substitute();
        // A_μμ⁻¹ R = X − D⁻¹ U Z
        for j in 0..m {
            let mut corr = ZERO;
            for t in 0..r {
                corr += u[t * m + j] * sc.cap.b[t];
            }
            sc.x[c * m + j] -= corr / sc.d[j];
        }
    }
    // Schur complement on y, equilibrated dense solve (ny ≤ 3).
    if sc.small.n() != ny {
        sc.small = Solver::new(ny);
    }
    for a in 0..ny {
        let ia = y_index(a);
        let mut rhs = sol.b[ia];
        for j in 0..m {
            rhs -= sol.a[ia * n + MU0 + j] * sc.x[j];
        }
        sc.small.b[a] = rhs;
        for b in 0..ny {
            let mut v = sol.a[ia * n + y_index(b)];
            for j in 0..m {
                v -= sol.a[ia * n + MU0 + j] * sc.x[(1 + b) * m + j];
            }
            *sc.small.at(a, b) = v;
        }
    }
    if sc.small.solve().is_err() {
        return false;
    }
    let mut y = [ZERO; MAX_Y];
    y[..ny].copy_from_slice(&sc.small.b[..ny]);
    for j in 0..m {
        let mut v = sc.x[j];
        for c in 0..ny {
            v -= sc.x[(1 + c) * m + j] * y[c];
        }
        sol.b[MU0 + j] = v;
    }
    for c in 0..ny {
        sol.b[y_index(c)] = y[c];
    }
    true
}
