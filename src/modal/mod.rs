//! Output-only modal identification of a trial: the natural frequencies, damping ratios and
//! mode shapes along the cushion that its records show, with uncertainties, independent of
//! any craft file.
//!
//! Method: covariance-driven stochastic subspace identification ([`ssi`]) of the cushion
//! pressures and vertical accelerations, each scaled to unit variance, after low-pass
//! decimation to ≥ 40 Hz ([`decimate`]); a stabilisation diagram over model orders 2 … 40
//! ([`stabilise`]); and a delete-one-block jackknife over ten consecutive stretches of the record
//! ([`covariance`] keeps the correlations per stretch), each replicate identified afresh and
//! matched to the full record's modes by frequency and MAC.
//!
//! Assumptions, and what they mean for sea trials: SSI assumes the craft is driven by broadband
//! (white) excitation. Seal flutter and turbulence are; the sea is not. In waves the response
//! below ~4 Hz is shaped by the encounter spectrum, and a pole there may be the sea's rather than
//! the craft's (callers that know the condition flag it with [`IdentifiedMode::flag_band`]). The
//! heavily damped modes (heave/uniform pressure and the first acoustic mode, ζ ≈ 0.25) need a
//! few minutes of record; the lightly damped even acoustic modes (ζ ≈ 0.08) are found in two.

pub mod covariance;
pub mod decimate;
pub mod ssi;
pub mod stabilise;

use nalgebra::DMatrix;
use num_complex::Complex64;
use rayon::prelude::*;

use crate::spectral::stats::{Moments, MomentsAcc};
use crate::trial::Trial;
use crate::units::Quantity;
use covariance::CovarianceAcc;
pub use ssi::SsiError;
pub use stabilise::{Criteria, DiagramPole};

/// Below this damping ratio a mode is a sustained oscillation rather than a damped mode: the
/// thesis's zero-speed limit cycles show as ζ ≈ 0.001 (bundled `bag_0kn_calm`).
pub const UNDAMPED_ZETA: f64 = 0.005;

/// The settings of an identification.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct SsiConfig {
    /// The record is decimated to the lowest rate at or above this [Hz].
    pub min_rate_hz: f64,
    /// The lags of the block rows span this [s] (block rows i = span × rate).
    pub lag_span_s: f64,
    /// Highest model order of the stabilisation diagram (even).
    pub max_order: usize,
    /// Stretches of the record for the jackknife (fewer when the record is short, at least 4).
    pub blocks: usize,
    /// Lowest natural frequency kept [Hz].
    pub f_min_hz: f64,
    /// Stability and clustering.
    pub criteria: Criteria,
}

impl Default for SsiConfig {
    /// 40 Hz, 0.8 s of lags (twice the period of a 2.5 Hz mode, enough for the heave/uniform
    /// mode at 1.5 Hz with ζ 0.25 to decay), orders to 40, ten stretches, 0.3 Hz up.
    fn default() -> SsiConfig {
        SsiConfig {
            min_rate_hz: 40.0,
            lag_span_s: 0.8,
            max_order: 40,
            blocks: 10,
            f_min_hz: 0.3,
            criteria: Criteria::default(),
        }
    }
}

/// One channel's part of a mode shape.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ShapeComponent {
    /// Channel name.
    pub channel: String,
    /// Magnitude relative to the largest component of the same quantity [-].
    pub amplitude: f64,
    /// Phase relative to the reference channel [deg, (−180, 180]].
    pub phase_deg: f64,
}

/// A mode the record shows.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct IdentifiedMode {
    /// Undamped natural frequency [Hz] (median over the stable poles).
    pub f_n_hz: f64,
    /// Its jackknife standard error [Hz]; none when too few replicates found the mode.
    pub f_n_se_hz: Option<f64>,
    /// Damping ratio [-].
    pub zeta: f64,
    /// Its jackknife standard error [-].
    pub zeta_se: Option<f64>,
    /// The shape over the identified channels.
    pub shape: Vec<ShapeComponent>,
    /// Phase of p_fwd relative to p_aft in this mode [deg]: near 0 for the heave/uniform and
    /// even acoustic modes, near ±180 for the first (odd) acoustic mode.
    pub fore_aft_phase_deg: Option<f64>,
    /// Stable poles behind it.
    pub stable_poles: usize,
    /// Delete-one replicates that found it again, of [`ModalId::blocks`].
    pub found_in: usize,
    /// What limits the trust in it.
    pub notes: Vec<String>,
}

impl IdentifiedMode {
    /// Whether p_fwd and p_aft move in antiphase (|phase| > 90°); none without both channels.
    pub fn antiphase(&self) -> Option<bool> {
        self.fore_aft_phase_deg.map(|p| p.abs() > 90.0)
    }

    /// Whether its uncertainty could be estimated and nothing was noted against it.
    pub fn is_reliable(&self) -> bool {
        self.f_n_se_hz.is_some() && self.notes.is_empty()
    }

    /// Adds `note` when the mode lies in [lo, hi] Hz (e.g. the band of the encounter wave
    /// spectrum, where a pole may belong to the excitation).
    pub fn flag_band(&mut self, lo: f64, hi: f64, note: &str) {
        if self.f_n_hz >= lo && self.f_n_hz <= hi {
            self.notes.push(note.to_string());
        }
    }
}

/// The identification of one trial.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ModalId {
    /// The channels identified from.
    pub channels: Vec<String>,
    /// The channel shape phases refer to.
    pub reference: String,
    /// Rate after decimation [Hz].
    pub rate_hz: f64,
    /// Decimation factor.
    pub decimation: usize,
    /// Block rows i.
    pub block_rows: usize,
    /// Highest model order.
    pub max_order: usize,
    /// Jackknife stretches.
    pub blocks: usize,
    /// Highest natural frequency kept [Hz] (0.8 × the decimated Nyquist frequency).
    pub f_max_hz: f64,
    /// The settings.
    pub config: SsiConfig,
    /// The modes, by increasing frequency.
    pub modes: Vec<IdentifiedMode>,
    /// Every pole of the diagram.
    pub diagram: Vec<DiagramPole>,
}

/// Why a trial could not be identified.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ModalError {
    /// No pressure or acceleration channel with any variation.
    #[error("no pressure or acceleration channel varies: nothing to identify")]
    NoChannels,
    /// The record is too short for the lags and the jackknife.
    #[error(
        "the record is {duration_s:.1} s long; the identification needs at least {needed_s:.0} s"
    )]
    TooShort {
        /// What there is [s].
        duration_s: f64,
        /// What is needed [s].
        needed_s: f64,
    },
    /// The subspace step failed.
    #[error(transparent)]
    Ssi(#[from] SsiError),
}

/// The modes of one set of correlations: the diagram and its clusters.
fn run(
    r: &[DMatrix<f64>],
    block_rows: usize,
    max_order: usize,
    dt_s: f64,
    band: (f64, f64),
    c: &Criteria,
) -> Result<(Vec<DiagramPole>, Vec<stabilise::Cluster>), SsiError> {
    let real = ssi::realise(r, block_rows, max_order)?;
    let mut by_order = Vec::new();
    for n in (2..=real.max_order()).step_by(2) {
        let poles: Vec<ssi::Pole> = real
            .poles(n, dt_s)?
            .into_iter()
            .filter(|p| {
                p.f_n_hz >= band.0 && p.f_n_hz <= band.1 && p.zeta > 0.0 && p.zeta < c.zeta_max
            })
            .collect();
        by_order.push((n, poles));
    }
    Ok(stabilise::stabilise(&by_order, c))
}

/// Identifies the modes of `trial` from its pressure and acceleration channels: an
/// [`Identifier`] fed the record in blocks, as a streamed log is.
pub fn identify(trial: &Trial, cfg: &SsiConfig) -> Result<ModalId, ModalError> {
    let moments: Vec<Moments> = trial
        .channels
        .iter()
        .map(|c| MomentsAcc::of(&c.samples))
        .collect();
    let mut id = Identifier::new(trial, trial.n_samples(), &moments, cfg)?;
    for (_, cols) in trial.blocks(crate::ingest::stream::BLOCK_ROWS) {
        id.push(&cols);
    }
    id.finish()
}

/// An identification fed block by block in constant memory. The record's length and each
/// channel's moments (a first pass over the log) are needed before the first sample: the
/// channels are scaled to unit variance and the jackknife stretches are cut by sample index.
/// Each channel is low-pass decimated as it comes and the lagged products summed per stretch;
/// only the last kernel's worth of samples and the last lags are kept between blocks.
pub struct Identifier {
    head: Trial,
    cfg: SsiConfig,
    /// The head's channels identified from, with their mean and std (SI units).
    picked: Vec<(usize, f64, f64)>,
    names: Vec<String>,
    decimators: Vec<decimate::Decimator>,
    outputs: Vec<Vec<f64>>,
    sample: Vec<f64>,
    cov: CovarianceAcc,
    q: usize,
    rate: f64,
    block_rows: usize,
    max_order: usize,
    blocks: usize,
}

impl Identifier {
    /// Sets up the identification of a record with channels `head.channels` (samples not
    /// needed), `n_samples` samples per channel and channel `moments` (in the head's order).
    ///
    /// # Errors
    /// No pressure or acceleration channel varies, or the record is too short.
    pub fn new(
        head: &Trial,
        n_samples: usize,
        moments: &[Moments],
        cfg: &SsiConfig,
    ) -> Result<Identifier, ModalError> {
        let q = decimate::factor(head.fs_hz, cfg.min_rate_hz);
        let h = decimate::lowpass(q);
        let picked: Vec<(usize, f64, f64)> = head
            .channels
            .iter()
            .zip(moments)
            .enumerate()
            .filter(|(_, (c, m))| {
                matches!(c.quantity, Quantity::Pressure | Quantity::Acceleration)
                    && m.std > 0.0
                    && !m.std.is_nan()
            })
            .map(|(i, (_, m))| (i, m.mean, m.std))
            .collect();
        if picked.is_empty() {
            return Err(ModalError::NoChannels);
        }
        let l = picked.len();
        let rate = head.fs_hz / q as f64;
        let block_rows = ((cfg.lag_span_s * rate).round() as usize).max(4);
        let max_order = (cfg.max_order.min((block_rows - 1) * l) / 2 * 2).max(2);
        let n = decimate::output_len(n_samples, h.len(), q);
        // each stretch at least four times the longest lag
        let per_block = 8 * block_rows;
        let blocks = cfg.blocks.min(n / per_block);
        if blocks < 4 {
            return Err(ModalError::TooShort {
                duration_s: n_samples as f64 / head.fs_hz,
                needed_s: (4 * per_block + h.len()) as f64 / rate,
            });
        }
        Ok(Identifier {
            head: head.clone_without_samples(),
            cfg: *cfg,
            names: picked
                .iter()
                .map(|&(i, _, _)| head.channels[i].name.clone())
                .collect(),
            decimators: vec![decimate::Decimator::new(h, q); l],
            outputs: vec![Vec::new(); l],
            sample: vec![0.0; l],
            cov: CovarianceAcc::new(l, 2 * block_rows, blocks, n),
            picked,
            q,
            rate,
            block_rows,
            max_order,
            blocks,
        })
    }

    /// Feeds the next samples of every channel of the head (`columns[i]` of channel i, equal
    /// lengths, SI units).
    pub fn push(&mut self, columns: &[&[f64]]) {
        for ((d, out), &(i, mean, sd)) in self
            .decimators
            .iter_mut()
            .zip(self.outputs.iter_mut())
            .zip(&self.picked)
        {
            out.clear();
            d.push(columns[i], |v| (v - mean) / sd, out);
        }
        let m = self.outputs[0].len();
        for j in 0..m {
            for (s, out) in self.sample.iter_mut().zip(&self.outputs) {
                *s = out[j];
            }
            self.cov.push(&self.sample);
        }
    }

    /// The identification of everything fed.
    ///
    /// # Errors
    /// The subspace step of the whole record failed.
    pub fn finish(self) -> Result<ModalId, ModalError> {
        let Identifier {
            head: trial,
            cfg,
            picked,
            names,
            cov,
            q,
            rate,
            block_rows,
            max_order,
            blocks,
            ..
        } = self;
        let trial = &trial;
        let cfg = &cfg;
        let stds: Vec<f64> = picked.iter().map(|p| p.2).collect();
        let dt = 1.0 / rate;
        let f_max = 0.8 * rate / 2.0;
        let band = (cfg.f_min_hz, f_max);
        let cov = cov.finish();
        let runs: Vec<Result<_, SsiError>> = (0..=blocks)
            .into_par_iter()
            .map(|k| {
                let left_out = (k > 0).then(|| k - 1);
                run(
                    &cov.correlations(left_out),
                    block_rows,
                    max_order,
                    dt,
                    band,
                    &cfg.criteria,
                )
            })
            .collect();
        let mut runs = runs.into_iter();
        let (diagram, clusters) = runs.next().expect("the full record")?;
        let replicates: Vec<Vec<stabilise::Cluster>> = runs
            .map(|r| r.map(|(_, c)| c).unwrap_or_default())
            .collect();
        let reference = names.iter().position(|s| s == "p_aft").unwrap_or(0);
        let fwd = names.iter().position(|s| s == "p_fwd");
        let aft = names.iter().position(|s| s == "p_aft");
        let modes = clusters
        .iter()
        .map(|c| {
            let (fs, zs): (Vec<f64>, Vec<f64>) = replicates
                .iter()
                .filter_map(|rep| {
                    rep.iter()
                        .filter(|m| {
                            (m.f_n_hz - c.f_n_hz).abs() <= 0.05 * c.f_n_hz
                                && ssi::mac(&m.shape, &c.shape) >= 0.8
                        })
                        .min_by(|a, b| {
                            (a.f_n_hz - c.f_n_hz)
                                .abs()
                                .total_cmp(&(b.f_n_hz - c.f_n_hz).abs())
                        })
                        .map(|m| (m.f_n_hz, m.zeta))
                })
                .unzip();
            let found = fs.len();
            let mut notes = Vec::new();
            let (f_se, z_se) = if 2 * found >= blocks && found >= 2 {
                (Some(jackknife_se(&fs)), Some(jackknife_se(&zs)))
            } else {
                notes.push(format!(
                    "found again in only {found} of {blocks} delete-one replicates"
                ));
                (None, None)
            };
            if c.zeta < UNDAMPED_ZETA {
                notes.push(format!(
                    "ζ below {UNDAMPED_ZETA}: a sustained oscillation (a limit cycle or periodic forcing), not a damped mode"
                ));
            }
            let si: Vec<Complex64> = c.shape.iter().zip(&stds).map(|(v, s)| v * s).collect();
            let fore_aft = fwd
                .zip(aft)
                .filter(|&(a, b)| si[b].norm() > 0.0 && si[a].norm() > 0.0)
                .map(|(a, b)| (si[a] / si[b]).arg().to_degrees());
            IdentifiedMode {
                f_n_hz: c.f_n_hz,
                f_n_se_hz: f_se,
                zeta: c.zeta,
                zeta_se: z_se,
                shape: shape_components(trial, &names, &si, reference),
                fore_aft_phase_deg: fore_aft,
                stable_poles: c.members,
                found_in: found,
                notes,
            }
        })
        .collect();
        Ok(ModalId {
            reference: names[reference].clone(),
            channels: names,
            rate_hz: rate,
            decimation: q,
            block_rows,
            max_order,
            blocks,
            f_max_hz: f_max,
            config: *cfg,
            modes,
            diagram,
        })
    }
}

/// Delete-one jackknife standard error of replicate estimates `v`: √((m−1)/m Σ(vᵢ − v̄)²).
fn jackknife_se(v: &[f64]) -> f64 {
    let m = v.len() as f64;
    let mean = v.iter().sum::<f64>() / m;
    ((m - 1.0) / m * v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>()).sqrt()
}

/// The shape `si` (SI units per channel) as magnitudes relative to the largest of the same
/// quantity and phases relative to channel `reference`.
fn shape_components(
    trial: &Trial,
    names: &[String],
    si: &[Complex64],
    reference: usize,
) -> Vec<ShapeComponent> {
    let quantity = |n: &str| trial.channel_index(n).map(|i| trial.channels[i].quantity);
    let r = si[reference];
    names
        .iter()
        .zip(si)
        .map(|(n, v)| {
            let top = names
                .iter()
                .zip(si)
                .filter(|(m, _)| quantity(m.as_str()) == quantity(n.as_str()))
                .map(|(_, w)| w.norm())
                .fold(0.0, f64::max);
            ShapeComponent {
                channel: n.to_string(),
                amplitude: if top > 0.0 { v.norm() / top } else { 0.0 },
                phase_deg: if r.norm() > 0.0 {
                    (v / r).arg().to_degrees()
                } else {
                    0.0
                },
            }
        })
        .collect()
}
