//! A small dense complex solver for the per-frequency system (MODEL.md §8.3): every row is
//! scaled by its largest |entry| (the rows carry N, N·m, kg/s and m³/s), then LU with partial
//! pivoting. Buffers are owned and reused, so a solve allocates nothing.

// Index loops over several parallel arrays read more plainly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use num_complex::Complex64;

/// Row-major n×n matrix, right-hand side and pivot buffers for repeated solves.
#[derive(Debug, Clone)]
pub struct Solver {
    n: usize,
    /// The matrix, row-major; filled by the caller before [`Solver::solve`].
    pub a: Vec<Complex64>,
    /// The right-hand side; overwritten with the solution by [`Solver::solve`].
    pub b: Vec<Complex64>,
    piv: Vec<usize>,
    scale: Vec<f64>,
}

/// The matrix is singular to working precision.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("singular system: pivot {column} vanished")]
pub struct Singular {
    /// The column whose pivot was zero.
    pub column: usize,
}

impl Solver {
    /// Buffers for n×n systems, zeroed.
    pub fn new(n: usize) -> Solver {
        Solver {
            n,
            a: vec![Complex64::new(0.0, 0.0); n * n],
            b: vec![Complex64::new(0.0, 0.0); n],
            piv: vec![0; n],
            scale: vec![1.0; n],
        }
    }

    /// The system size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Sets every entry of `a` and `b` to zero.
    pub fn clear(&mut self) {
        self.a
            .iter_mut()
            .for_each(|v| *v = Complex64::new(0.0, 0.0));
        self.b
            .iter_mut()
            .for_each(|v| *v = Complex64::new(0.0, 0.0));
    }

    /// Entry (r, c) of the matrix.
    #[inline]
    pub fn at(&mut self, r: usize, c: usize) -> &mut Complex64 {
        &mut self.a[r * self.n + c]
    }

    /// Solves a x = b in place (x replaces b; a is destroyed).
    pub fn solve(&mut self) -> Result<(), Singular> {
        self.factor()?;
        self.substitute();
        Ok(())
    }

    /// Factors `a` in place: rows scaled by their largest |entry|, then LU with partial
    /// pivoting. [`Solver::substitute`] then solves for any `b`.
    pub fn factor(&mut self) -> Result<(), Singular> {
        let n = self.n;
        let a = &mut self.a;
        self.scale.resize(n, 1.0);
        for r in 0..n {
            let row = &mut a[r * n..(r + 1) * n];
            let m = row
                .iter()
                .fold(0.0f64, |m, v| m.max(v.re.abs().max(v.im.abs())));
            let s = if m > 0.0 { 1.0 / m } else { 1.0 };
            row.iter_mut().for_each(|v| *v *= s);
            self.scale[r] = s;
        }
        for k in 0..n {
            let (mut p, mut best) = (k, 0.0);
            for r in k..n {
                let v = a[r * n + k].norm_sqr();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return Err(Singular { column: k });
            }
            self.piv[k] = p;
            if p != k {
                for c in 0..n {
                    a.swap(k * n + c, p * n + c);
                }
            }
            let inv = 1.0 / a[k * n + k];
            for r in k + 1..n {
                let f = a[r * n + k] * inv;
                a[r * n + k] = f;
                if f == Complex64::new(0.0, 0.0) {
                    continue;
                }
                let (upper, lower) = a.split_at_mut(r * n);
                let pivot_row = &upper[k * n + k + 1..k * n + n];
                for (x, y) in lower[k + 1..n].iter_mut().zip(pivot_row) {
                    *x -= f * y;
                }
            }
        }
        Ok(())
    }

    /// Solves with the factors of [`Solver::factor`]: x replaces b.
    pub fn substitute(&mut self) {
        let n = self.n;
        let (a, b) = (&self.a, &mut self.b);
        for r in 0..n {
            b[r] *= self.scale[r];
        }
        // All row interchanges first (the stored multipliers are in the final row order), then
        // the unit-lower-triangular forward solve.
        for k in 0..n {
            let p = self.piv[k];
            if p != k {
                b.swap(k, p);
            }
        }
        for k in 0..n {
            let bk = b[k];
            for r in k + 1..n {
                b[r] -= a[r * n + k] * bk;
            }
        }
        for k in (0..n).rev() {
            let mut s = b[k];
            for c in k + 1..n {
                s -= a[k * n + c] * b[c];
            }
            b[k] = s / a[k * n + k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_badly_scaled_system() {
        let n = 5;
        let mut s = Solver::new(n);
        let x: Vec<Complex64> = (0..n)
            .map(|i| Complex64::new(i as f64 - 2.0, 0.5 * i as f64))
            .collect();
        let mut orig = vec![Complex64::new(0.0, 0.0); n * n];
        for r in 0..n {
            let scale = 10f64.powi(3 * r as i32 - 6);
            for c in 0..n {
                let v = Complex64::new(
                    ((r * 7 + c * 3) % 5) as f64 + if r == c { 4.0 } else { 0.0 },
                    (r as f64 - c as f64) * 0.3,
                ) * scale;
                orig[r * n + c] = v;
            }
        }
        s.a.copy_from_slice(&orig);
        for r in 0..n {
            s.b[r] = (0..n).map(|c| orig[r * n + c] * x[c]).sum();
        }
        s.solve().unwrap();
        for (a, b) in s.b.iter().zip(&x) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
        let mut z = Solver::new(2);
        assert_eq!(z.solve(), Err(Singular { column: 0 }));
    }
}
