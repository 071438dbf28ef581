//! `cobble spectra`: a trial's auto- and cross-spectra and coherence as a tidy table.

use std::path::PathBuf;

use num_complex::Complex64;

use crate::ingest::TrialRef;
use crate::prefilter::{correct_measured, correction_limit_hz, Butterworth};
use crate::spectral::{self, stats, Pairs, WelchConfig};
use crate::trial::{PrefilterSpec, Trial};

use super::Error;

/// What `cobble spectra` is asked to do.
#[derive(Debug, Clone)]
pub struct SpectraOptions {
    /// The trial.
    pub trial: TrialRef,
    /// How to read the trial: the rate of a log without time, the group of a TDMS or MDF4 log,
    /// the gap policy (`--gaps split`: Welch over the contiguous runs).
    pub read: crate::ingest::ReadAs,
    /// Channels to analyse (default: all).
    pub channels: Option<Vec<String>>,
    /// Channel pairs (x, y) (default: all pairs of the channels).
    pub pairs: Option<Vec<(String, String)>>,
    /// Welch settings; `fs_hz` is replaced by the trial's rate when the log is read.
    pub estimator: WelchConfig,
    /// Segment length [s] instead of `estimator.nperseg`: rounded to whole samples at the
    /// trial's rate.
    pub segment_s: Option<f64>,
    /// Divide out each channel's prefilter (default spec: the thesis chain).
    pub correct_prefilter: bool,
    /// Highest frequency for the correction, as a fraction of Nyquist.
    pub correction_fraction: f64,
    /// Highest frequency written [Hz].
    pub fmax_hz: Option<f64>,
    /// Optional columns and output units of the table.
    pub table: crate::table::TableOptions,
    /// Output table (.csv or .parquet).
    pub out: PathBuf,
}

/// Statistics of one channel for the JSON summary.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ChannelSummary {
    /// The channel's name.
    pub name: String,
    /// SI unit of the samples.
    pub unit: String,
    /// Unit the log used.
    pub logged_unit: String,
    /// Sensor position [m].
    pub x_m: Option<f64>,
    /// Moments of the samples (SI).
    pub moments: stats::Moments,
    /// Peaks of the auto-spectrum, strongest first.
    pub peaks: Vec<stats::Peak>,
}

/// The estimator as used, for provenance.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EstimatorCard {
    /// Window name.
    pub window: String,
    /// Segment length.
    pub nperseg: usize,
    /// Samples shared by consecutive segments.
    pub noverlap: usize,
    /// FFT length.
    pub nfft: usize,
    /// Per-segment detrend (scipy's name).
    pub detrend: String,
    /// Scaling, `density` or `spectrum`.
    pub scaling: String,
    /// Averaging of the segments, `mean` or `median`.
    pub average: String,
    /// Bin spacing [Hz].
    pub df_hz: f64,
    /// Segments averaged.
    pub n_segments: usize,
    /// Contiguous runs of the record that gave segments (more than 1 only with `--gaps split`).
    pub runs_used: usize,
    /// Length of the record inside at least one segment [s].
    pub duration_used_s: f64,
    /// Equivalent degrees of freedom of auto-spectra.
    pub edof: f64,
    /// 95 % coherence significance level.
    pub coherence_significance_95: f64,
    /// Prefilter correction applied up to this frequency [Hz], if any.
    pub prefilter_corrected_to_hz: Option<f64>,
}

impl EstimatorCard {
    /// The card of an estimate made with `cfg`.
    pub fn of(
        cfg: &WelchConfig,
        spectra: &spectral::CrossSpectra,
        corrected_to: Option<f64>,
    ) -> EstimatorCard {
        EstimatorCard {
            window: cfg.window.to_string(),
            nperseg: cfg.nperseg,
            noverlap: cfg.noverlap(),
            nfft: cfg.nfft(),
            detrend: cfg.detrend.to_string(),
            scaling: cfg.scaling.to_string(),
            average: cfg.average.to_string(),
            df_hz: cfg.df_hz(),
            n_segments: spectra.n_segments,
            runs_used: spectra.runs_used,
            duration_used_s: spectra.samples_used as f64 / cfg.fs_hz,
            edof: spectra.edof,
            coherence_significance_95: spectra.coherence_significance(0.05),
            prefilter_corrected_to_hz: corrected_to,
        }
    }

    /// The card as key-value pairs (the table's metadata), with scipy's names.
    pub fn pairs(&self) -> Vec<(String, String)> {
        let mut v: Vec<(String, String)> = vec![
            ("window".into(), self.window.clone()),
            ("nperseg".into(), self.nperseg.to_string()),
            ("noverlap".into(), self.noverlap.to_string()),
            ("nfft".into(), self.nfft.to_string()),
            ("detrend".into(), self.detrend.clone()),
            ("scaling".into(), self.scaling.clone()),
            ("average".into(), self.average.clone()),
            ("df_hz".into(), self.df_hz.to_string()),
            ("n_segments".into(), self.n_segments.to_string()),
            ("runs_used".into(), self.runs_used.to_string()),
            ("duration_used_s".into(), self.duration_used_s.to_string()),
            ("edof".into(), self.edof.to_string()),
            (
                "coherence_significance_95".into(),
                self.coherence_significance_95.to_string(),
            ),
        ];
        if let Some(f) = self.prefilter_corrected_to_hz {
            v.push(("prefilter_corrected_to_hz".into(), f.to_string()));
        }
        v
    }
}

/// What `cobble spectra --json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SpectraSummary {
    /// Trial name.
    pub trial: Option<String>,
    /// Log file.
    pub source: String,
    /// Sample rate [Hz].
    pub fs_hz: f64,
    /// Duration [s]: samples / rate (the runs only, for a record split at its gaps).
    pub duration_s: f64,
    /// The gaps the record was split at (`--gaps split`).
    pub gaps: Vec<crate::trial::Gap>,
    /// How the estimate was made and from how much data.
    pub estimator: EstimatorCard,
    /// Each channel's statistics and spectral peaks.
    pub channels: Vec<ChannelSummary>,
    /// Rows written.
    pub rows: usize,
    /// Output file.
    pub out: String,
    /// The `--segment-s` asked for, if any (its nperseg is in `estimator`).
    #[serde(skip)]
    pub segment_s: Option<f64>,
}

impl std::fmt::Display for SpectraSummary {
    /// How the record was split at gaps, the nperseg a `--segment-s` gave, the rows written.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let e = &self.estimator;
        if !self.gaps.is_empty() {
            writeln!(
                f,
                "split at {} gap(s): {} segments from {} of {} runs, {:.3} s of {:.3} s recorded used",
                self.gaps.len(),
                e.n_segments,
                e.runs_used,
                self.gaps.len() + 1,
                e.duration_used_s,
                self.duration_s
            )?;
        }
        if let Some(t) = self.segment_s {
            writeln!(
                f,
                "--segment-s {t}: nperseg {} at {} Hz ({} s, df {} Hz)",
                e.nperseg,
                self.fs_hz,
                e.nperseg as f64 / self.fs_hz,
                e.df_hz
            )?;
        }
        writeln!(f, "wrote {} rows to {}", self.rows, self.out)
    }
}

impl super::Outcome for SpectraSummary {}

fn parse_pairs(trial: &Trial, pairs: &[(String, String)]) -> Result<Vec<(usize, usize)>, Error> {
    pairs
        .iter()
        .map(|(x, y)| {
            let idx = |n: &String| {
                trial.channel_index(n).ok_or_else(|| {
                    Error::Ingest(crate::ingest::IngestError::MissingChannel(
                        crate::trial::MissingChannel {
                            path: trial.source.clone(),
                            channel: n.clone(),
                            present: trial.channel_names().join(", "),
                        },
                    ))
                })
            };
            Ok((idx(x)?, idx(y)?))
        })
        .collect()
}

/// Runs `cobble spectra`: reads the trial, estimates, writes the table, returns the summary.
pub fn run(opts: &SpectraOptions) -> Result<SpectraSummary, Error> {
    crate::output::check_file(
        &opts.out,
        crate::table::EXTENSIONS,
        &opts.trial.input_paths(),
    )?;
    // the log is read block by block: the samples go into the Welch sums and the moments, and
    // are not kept (constant memory whatever the log's length)
    let mut stream = opts.trial.open_stream(&opts.read)?;
    let mut trial = stream.head.clone();
    // --channels selects channels; --pairs may name any channel of the log, whatever
    // --channels says: the analysed channels are those of --channels, then those the pairs add.
    let wanted: Option<Vec<String>> = match (&opts.channels, &opts.pairs) {
        (None, None) => None,
        (ch, pairs) => {
            let mut names: Vec<String> = ch.clone().unwrap_or_default();
            for n in pairs.iter().flatten().flat_map(|(a, b)| [a, b]) {
                if !names.contains(n) {
                    names.push(n.clone());
                }
            }
            Some(names)
        }
    };
    if let Some(ch) = &wanted {
        trial = trial.select(ch).map_err(crate::ingest::IngestError::from)?;
    }
    // the columns of the analysed channels in the stream's blocks
    let columns: Vec<usize> = trial
        .channels
        .iter()
        .map(|c| {
            stream
                .head
                .channel_index(&c.name)
                .expect("selected from the head")
        })
        .collect();
    // the rate from the first block; the final one (the whole record's) scales the estimate
    let mut cfg = opts.estimator.at_rate(trial.fs_hz, opts.segment_s);
    if let Some(f) = opts.fmax_hz.filter(|&f| f > 0.5 * trial.fs_hz) {
        return Err(Error::Usage(format!(
            "--fmax {f} Hz is above the Nyquist frequency of {}, {} Hz; give at most that",
            trial.source.display(),
            crate::units::short(0.5 * trial.fs_hz)
        )));
    }
    let (pairs_sel, out_pairs) = match &opts.pairs {
        None => (
            Pairs::All,
            spectral::pair_list(trial.channels.len(), &Pairs::All),
        ),
        Some(p) => {
            let idx = parse_pairs(&trial, p)?;
            let mut out: Vec<(usize, usize)> = Vec::new();
            // the auto-spectra of --channels, then each pair with its two auto-spectra
            if let Some(ch) = &opts.channels {
                for n in ch {
                    if let Some(i) = trial.channel_index(n) {
                        out.push((i, i));
                    }
                }
            }
            for &(a, b) in &idx {
                for q in [(a, a), (b, b), (a, b)] {
                    if !out.contains(&q) {
                        out.push(q);
                    }
                }
            }
            let mut all = spectral::pair_list(trial.channels.len(), &Pairs::AutoOnly);
            all.extend(idx.iter().copied().filter(|&(a, b)| a != b));
            (Pairs::Some(all), out)
        }
    };
    let ids = spectral::ChannelId::of_trial(&trial);
    let mut welch = spectral::Welch::new(cfg.clone(), ids, &pairs_sel)?;
    let mut acc = vec![stats::MomentsAcc::default(); columns.len()];
    while let Some(block) = stream.next_block()? {
        let cols: Vec<&[f64]> = columns.iter().map(|&i| &block.columns[i][..]).collect();
        let starts: Vec<usize> = block.gaps.iter().map(|g| g.index).collect();
        welch.push_runs(&cols, block.first, &starts)?;
        for (a, c) in acc.iter_mut().zip(&cols) {
            a.push(c);
        }
    }
    let end = stream.finish()?;
    if welch.n_segments() == 0 {
        let starts: Vec<usize> = end.gaps.iter().map(|g| g.index).collect();
        return Err(spectral::SpectralError::no_segment(
            &trial.source,
            end.n_samples,
            &starts,
            cfg.nperseg,
        )
        .into());
    }
    trial.fs_hz = end.time_base.fs_hz;
    trial.t0_s = end.time_base.t0_s;
    trial.gaps = end.gaps;
    trial.metadata = end.metadata;
    cfg.fs_hz = trial.fs_hz;
    welch.set_fs_hz(trial.fs_hz);
    let mut spectra = welch.finish()?;
    let mut fmax = opts.fmax_hz;
    let mut corrected_to = None;
    if opts.correct_prefilter {
        let limit = correction_limit_hz(trial.fs_hz, opts.correction_fraction);
        let top = fmax.unwrap_or(limit);
        let n_keep = spectra
            .freqs_hz
            .iter()
            .filter(|&&f| f <= top * (1.0 + 1e-12))
            .count();
        let filters: Vec<Butterworth> = trial
            .channels
            .iter()
            .map(|c| Butterworth::from_spec(c.prefilter.unwrap_or(PrefilterSpec::THESIS)))
            .collect();
        let f = spectra.freqs_hz[..n_keep].to_vec();
        for (p, &(a, b)) in spectra.pairs.clone().iter().enumerate() {
            let v: &mut Vec<Complex64> = &mut spectra.values[p];
            v.truncate(n_keep);
            correct_measured(
                &f,
                v,
                Some(&filters[a]),
                Some(&filters[b]),
                trial.fs_hz,
                opts.correction_fraction,
            )?;
        }
        spectra.freqs_hz.truncate(n_keep);
        fmax = Some(top);
        corrected_to = Some(top);
    }
    let rows = crate::table::rows_with(&spectra, &out_pairs, fmax, &opts.table);
    let card = EstimatorCard::of(&cfg, &spectra, corrected_to);
    let mut meta = vec![
        (
            "trial".to_string(),
            trial.metadata.name.clone().unwrap_or_default(),
        ),
        ("source".into(), trial.source.display().to_string()),
        ("fs_hz".into(), trial.fs_hz.to_string()),
    ];
    meta.extend(card.pairs());
    meta.push(("cobble".into(), env!("CARGO_PKG_VERSION").into()));
    crate::table::write(&opts.out, &rows, &meta)?;

    let f = &spectra.freqs_hz;
    let channels = trial
        .channels
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let psd = spectra.auto(i);
            let n = f.iter().filter(|&&x| fmax.is_none_or(|m| x <= m)).count();
            ChannelSummary {
                name: c.name.clone(),
                unit: c.unit().to_string(),
                logged_unit: c.source_unit.symbol().to_string(),
                x_m: c.x_m,
                moments: acc[i].moments(),
                peaks: stats::peaks(&f[..n], &psd[..n], 0.01, 5),
            }
        })
        .collect();
    Ok(SpectraSummary {
        trial: trial.metadata.name.clone(),
        source: trial.source.display().to_string(),
        fs_hz: trial.fs_hz,
        duration_s: end.n_samples as f64 / trial.fs_hz,
        gaps: trial.gaps.clone(),
        estimator: card,
        channels,
        rows: rows.len(),
        out: opts.out.display().to_string(),
        segment_s: opts.segment_s,
    })
}
