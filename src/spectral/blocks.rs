//! The spectra of contiguous time blocks of one record: the parts of a block jackknife
//! ([`crate::fit::jackknife`]), which [`CrossSpectra::pooled`] recombines.
//!
//! The blocks share out the Welch segments of the whole record's estimate: with K segments and
//! B blocks, block b holds segments ⌊bK/B⌋ … ⌊(b+1)K/B⌋ − 1 of the whole record's grid, and so
//! its samples overlap its neighbours' by `nperseg − step`. Pooled, all blocks are the whole
//! estimate, so a delete-one jackknife over them measures the scatter of the estimate the fit
//! actually uses. Blocks that each ran their own Welch over a disjoint 1/B of the samples lost
//! the segments that straddle a boundary (about a third of them at 120 s, 8 blocks of
//! 512-sample segments) and, in a 20-seed study, put the jackknife's variance of the bag
//! compliance 2.1 × above the seeds' scatter.
//!
//! A record with gaps: each block's segments restart after a gap as the whole estimate's do,
//! but the block boundaries are placed on the grid of a gap-free record of the same length, so
//! near a gap a block's segments may differ from the whole's by one.

use crate::ingest::stream::BLOCK_ROWS;
use crate::trial::Trial;

use super::result::{ChannelId, CrossSpectra};
use super::welch::{Pairs, Welch};
use super::{SpectralError, WelchConfig};

/// The spectra of `n_blocks` contiguous time blocks of `trial` ([`BlockWelch`]).
///
/// # Errors
/// Fewer segments than blocks, or a bad configuration.
pub fn estimate_blocks(
    trial: &Trial,
    config: &WelchConfig,
    pairs: &Pairs,
    n_blocks: usize,
) -> Result<Vec<CrossSpectra>, SpectralError> {
    let n = trial.n_samples();
    let ids = ChannelId::of_trial(trial);
    let mut w = BlockWelch::new(&trial.source, config, ids, pairs, n, n_blocks)?;
    let run_starts: Vec<usize> = trial.gaps.iter().map(|g| g.index).collect();
    for (start, chunk) in trial.blocks(BLOCK_ROWS) {
        w.push_runs(&chunk, start, &run_starts)?;
    }
    w.finish()
}

/// Block spectra fed chunk by chunk (a streamed record of known length `n`): each chunk goes to
/// the Welch sums of every block whose sample range it meets (module doc).
pub struct BlockWelch {
    parts: Vec<Welch>,
    /// Each block's samples [first, end) in the record.
    ranges: Vec<(usize, usize)>,
}

impl BlockWelch {
    /// The blocks of a record of `n` samples per channel of `ids` from `path` (none for
    /// `n_blocks` = 0).
    ///
    /// # Errors
    /// A record with fewer Welch segments than `n_blocks`, or a bad configuration.
    pub fn new(
        path: &std::path::Path,
        config: &WelchConfig,
        ids: Vec<ChannelId>,
        pairs: &Pairs,
        n: usize,
        n_blocks: usize,
    ) -> Result<BlockWelch, SpectralError> {
        let k = config.n_segments(n);
        if n_blocks > 0 && k < n_blocks {
            return Err(SpectralError::ShortTrial {
                path: path.to_path_buf(),
                samples: n / n_blocks,
                nperseg: config.nperseg,
            });
        }
        let step = config.step();
        let ranges: Vec<(usize, usize)> = (0..n_blocks)
            .map(|b| {
                let (s, e) = (b * k / n_blocks, (b + 1) * k / n_blocks);
                (s * step, (e - 1) * step + config.nperseg)
            })
            .collect();
        let parts = (0..n_blocks)
            .map(|_| Welch::new(config.clone(), ids.clone(), pairs))
            .collect::<Result<_, _>>()?;
        Ok(BlockWelch { parts, ranges })
    }

    /// Feeds `chunk` (one slice per channel) whose first sample is sample `first` of the record,
    /// ending a run before each record index in `run_starts` (as [`Welch::push_runs`]).
    ///
    /// # Errors
    /// As [`Welch::push`].
    pub fn push_runs(
        &mut self,
        chunk: &[&[f64]],
        first: usize,
        run_starts: &[usize],
    ) -> Result<(), SpectralError> {
        let n = chunk.first().map_or(0, |c| c.len());
        for (w, &(lo, hi)) in self.parts.iter_mut().zip(&self.ranges) {
            let (from, to) = (lo.max(first), hi.min(first + n));
            if from >= to {
                continue;
            }
            let part: Vec<&[f64]> = chunk.iter().map(|c| &c[from - first..to - first]).collect();
            let starts: Vec<usize> = run_starts
                .iter()
                .copied()
                .filter(|&g| g > lo && g < hi)
                .collect();
            w.push_runs(&part, from, &starts)?;
        }
        Ok(())
    }

    /// The blocks' estimates.
    ///
    /// # Errors
    /// As [`Welch::finish`].
    pub fn finish(self) -> Result<Vec<CrossSpectra>, SpectralError> {
        self.parts.into_iter().map(Welch::finish).collect()
    }
}
