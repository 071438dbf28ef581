//! Output correlations R_k = E[y(t + k) yᵀ(t)] summed over consecutive time blocks, so that a
//! delete-one-block jackknife needs no second pass over the samples.

use nalgebra::DMatrix;

/// Lagged products of `l` channels summed per time block.
#[derive(Debug, Clone)]
pub struct BlockCovariances {
    /// Number of channels l.
    pub n_channels: usize,
    /// Largest lag kept [samples].
    pub max_lag: usize,
    /// Per block b and lag k: Σ_t y(t + k) y(t)ᵀ over the t of block b with t + k inside the
    /// record, l × l row-major (row: the lagged channel).
    sums: Vec<Vec<Vec<f64>>>,
    /// The number of products in each sum.
    counts: Vec<Vec<usize>>,
}

impl BlockCovariances {
    /// The sums of channels `y` (equal lengths) over `blocks` consecutive blocks of equal length
    /// (the remainder joins the last), lags 0 to `max_lag`.
    pub fn new(y: &[Vec<f64>], max_lag: usize, blocks: usize) -> BlockCovariances {
        let l = y.len();
        let n = y.first().map_or(0, Vec::len);
        let blocks = blocks.max(1);
        let len = n / blocks;
        let mut sums = Vec::with_capacity(blocks);
        let mut counts = Vec::with_capacity(blocks);
        for b in 0..blocks {
            let t0 = b * len;
            let t1 = if b + 1 == blocks { n } else { t0 + len };
            let mut s = Vec::with_capacity(max_lag + 1);
            let mut c = Vec::with_capacity(max_lag + 1);
            for k in 0..=max_lag {
                let end = t1.min(n.saturating_sub(k));
                let mut m = vec![0.0; l * l];
                if end > t0 {
                    for (a, ya) in y.iter().enumerate() {
                        let lagged = &ya[t0 + k..end + k];
                        for (b2, yb) in y.iter().enumerate() {
                            m[a * l + b2] =
                                lagged.iter().zip(&yb[t0..end]).map(|(p, q)| p * q).sum();
                        }
                    }
                }
                s.push(m);
                c.push(end.saturating_sub(t0));
            }
            sums.push(s);
            counts.push(c);
        }
        BlockCovariances {
            n_channels: l,
            max_lag,
            sums,
            counts,
        }
    }

    /// Number of blocks.
    pub fn n_blocks(&self) -> usize {
        self.sums.len()
    }

    /// R_0 … R_max_lag over every block except `left_out` (all blocks for `None`).
    pub fn correlations(&self, left_out: Option<usize>) -> Vec<DMatrix<f64>> {
        let l = self.n_channels;
        (0..=self.max_lag)
            .map(|k| {
                let mut m = vec![0.0; l * l];
                let mut count = 0usize;
                for (b, (s, c)) in self.sums.iter().zip(&self.counts).enumerate() {
                    if Some(b) == left_out {
                        continue;
                    }
                    m.iter_mut().zip(&s[k]).for_each(|(a, v)| *a += v);
                    count += c[k];
                }
                let scale = 1.0 / count.max(1) as f64;
                DMatrix::from_row_slice(l, l, &m) * scale
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_correlations_are_the_lagged_means_and_leave_a_block_out() {
        let a: Vec<f64> = (0..100).map(|k| ((k * 7919) % 13) as f64 - 6.0).collect();
        let b: Vec<f64> = (0..100).map(|k| ((k * 104729) % 11) as f64 - 5.0).collect();
        let y = vec![a.clone(), b.clone()];
        let c = BlockCovariances::new(&y, 5, 4);
        let r = c.correlations(None);
        for k in 0..=5 {
            let direct: f64 = (0..100 - k).map(|t| b[t + k] * a[t]).sum::<f64>() / (100 - k) as f64;
            assert!((r[k][(1, 0)] - direct).abs() < 1e-12, "lag {k}");
        }
        // leaving block 1 (t = 25..50) out
        let r = c.correlations(Some(1));
        let ts: Vec<usize> = (0..100 - 3).filter(|t| !(25..50).contains(t)).collect();
        let direct: f64 = ts.iter().map(|&t| a[t + 3] * b[t]).sum::<f64>() / ts.len() as f64;
        assert!((r[3][(0, 1)] - direct).abs() < 1e-12);
    }
}
