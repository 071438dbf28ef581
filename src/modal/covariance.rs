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
        let n = y.first().map_or(0, Vec::len);
        let mut acc = CovarianceAcc::new(y.len(), max_lag, blocks, n);
        let mut sample = vec![0.0; y.len()];
        for t in 0..n {
            sample.iter_mut().zip(y).for_each(|(s, c)| *s = c[t]);
            acc.push(&sample);
        }
        acc.finish()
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

/// [`BlockCovariances`] of a record of known length `n` fed one sample vector at a time (a
/// streamed record): the sums are the same, bit for bit, as over the whole record, and only
/// the last `max_lag` samples are kept.
#[derive(Debug, Clone)]
pub struct CovarianceAcc {
    l: usize,
    max_lag: usize,
    /// Samples per block; the last block takes the remainder.
    block_len: usize,
    blocks: usize,
    sums: Vec<Vec<Vec<f64>>>,
    counts: Vec<Vec<usize>>,
    /// The last `max_lag + 1` sample vectors, `history[t % (max_lag + 1)]`.
    history: Vec<Vec<f64>>,
    t: usize,
}

impl CovarianceAcc {
    /// Sums for `l` channels over `blocks` blocks of a record of `n` samples, lags 0 to
    /// `max_lag`.
    pub fn new(l: usize, max_lag: usize, blocks: usize, n: usize) -> CovarianceAcc {
        let blocks = blocks.max(1);
        CovarianceAcc {
            l,
            max_lag,
            block_len: n / blocks,
            blocks,
            sums: vec![vec![vec![0.0; l * l]; max_lag + 1]; blocks],
            counts: vec![vec![0; max_lag + 1]; blocks],
            history: vec![vec![0.0; l]; max_lag + 1],
            t: 0,
        }
    }

    /// Adds the sample vector y(u) of the next time u: the products y(u) y(u − k)ᵀ, each in
    /// the block of u − k.
    pub fn push(&mut self, y: &[f64]) {
        let u = self.t;
        let ring = self.max_lag + 1;
        self.history[u % ring].copy_from_slice(y);
        let l = self.l;
        for k in 0..=self.max_lag.min(u) {
            let t = u - k;
            let b = match self.block_len {
                0 => self.blocks - 1,
                len => (t / len).min(self.blocks - 1),
            };
            let past = &self.history[t % ring];
            let m = &mut self.sums[b][k];
            for (a, ya) in y.iter().enumerate() {
                for (b2, yb) in past.iter().enumerate() {
                    m[a * l + b2] += ya * yb;
                }
            }
            self.counts[b][k] += 1;
        }
        self.t += 1;
    }

    /// The sums.
    pub fn finish(self) -> BlockCovariances {
        BlockCovariances {
            n_channels: self.l,
            max_lag: self.max_lag,
            sums: self.sums,
            counts: self.counts,
        }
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
