//! What a report says about one trial, computed from the trial and its spectra: channel
//! statistics, spectral peaks with their coherence, the measured modes (output-only SSI,
//! [`crate::modal`]), the resonances f1/f2 with their uncertainty and where they came from, the
//! fore/aft phase at the acoustic peak and the ISO 2631-1 comfort figures of each accelerometer.

use num_complex::Complex64;

use crate::comfort::{comfort_reaction, msdv, WF, WK};
use crate::modal::{IdentifiedMode, Identifier, ModalError, ModalId, SsiConfig};
use crate::spectral::stats::{peaks, Moments, MomentsAcc};
use crate::spectral::{ChannelId, CrossSpectra, Pairs, SpectralError, Welch, WelchConfig};
use crate::trial::Trial;
use crate::units::{Quantity, PA_PER_MMWC};

/// The band searched for resonances [Hz] (the cobblestone band and a margin).
pub const RESONANCE_BAND_HZ: (f64, f64) = (0.5, 12.0);

/// Where the heave/uniform-pressure resonance is looked for [Hz] (1.4–3 Hz on the reference crafts;
/// above 4 Hz the in-phase part belongs to the even acoustic modes near 10 Hz).
pub const HEAVE_BAND_HZ: (f64, f64) = (0.5, 4.0);
/// Where the first acoustic (fore/aft antiphase) resonance is looked for [Hz] (c/2L ≈ 6 Hz, lowered
/// to ≈ 5 Hz by a bag seal).
pub const ACOUSTIC_BAND_HZ: (f64, f64) = (3.0, 9.0);

/// A spectral peak of one channel and the coherence with the reference channel there.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PeakAt {
    /// Frequency [Hz].
    pub freq_hz: f64,
    /// Auto-spectral value at the peak bin [SI unit²/Hz].
    pub psd: f64,
    /// γ² with the reference channel at the peak bin (none for the reference itself).
    pub coherence: Option<f64>,
}

/// A resonance frequency and where it came from.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Resonance {
    /// Frequency [Hz]: an identified mode's undamped natural frequency, else a spectral peak.
    pub freq_hz: f64,
    /// Its standard error [Hz]: the jackknife's for a mode, half the bin width for a peak.
    pub se_hz: f64,
    /// Damping ratio of the mode [-] (modes only).
    pub zeta: Option<f64>,
    /// Its standard error [-].
    pub zeta_se: Option<f64>,
    /// `SSI mode`, `co-spectrum peak` or `auto-spectrum peak`.
    pub source: String,
    /// γ²(p_aft, p_fwd) at the peak bin (peaks only): below 0.5 the peak is mostly noise.
    pub coherence: Option<f64>,
    /// What limits the trust in it.
    pub notes: Vec<String>,
}

impl Resonance {
    /// From an identified mode.
    fn of_mode(m: &IdentifiedMode) -> Resonance {
        Resonance {
            freq_hz: m.f_n_hz,
            se_hz: m.f_n_se_hz.unwrap_or(f64::NAN),
            zeta: Some(m.zeta),
            zeta_se: m.zeta_se,
            source: "SSI mode".into(),
            coherence: None,
            notes: m.notes.clone(),
        }
    }
}

/// The note on a mode or peak inside the band of the encounter wave spectrum.
pub fn sea_band_note(band: (f64, f64)) -> String {
    format!(
        "inside the half-power band of the encounter wave spectrum ({:.2}–{:.2} Hz): may be the sea's peak, not the craft's",
        band.0, band.1
    )
}

/// One channel's row of the channel table.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ChannelStats {
    /// Channel name.
    pub name: String,
    /// SI unit the statistics are in.
    pub unit: String,
    /// Unit the log used.
    pub source_unit: String,
    /// Sensor position from the cushion centre, positive forward [m].
    pub x_m: Option<f64>,
    /// Mean [SI].
    pub mean: f64,
    /// Standard deviation [SI].
    pub std: f64,
    /// RMS about zero [SI].
    pub rms: f64,
    /// The std in the unit of the log (mmWc for pressures logged so, g, …).
    pub std_source_unit: f64,
    /// The strongest peaks in the resonance band (at most 3), strongest first.
    pub peaks: Vec<PeakAt>,
}

/// ISO 2631-1 figures of one vertical accelerometer.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Comfort {
    /// The channel's name.
    pub channel: String,
    /// Where it sits: `bow`, `cg` or `stern`, when that can be told.
    pub station: Option<String>,
    /// Unweighted rms of the fluctuation (std) [m/s²].
    pub a_rms: f64,
    /// Wk-weighted rms [m/s²].
    pub a_wk: f64,
    /// The comfort-reaction band of `a_wk` (ISO 2631-1 Annex C).
    pub reaction: String,
    /// Wf-weighted rms [m/s²].
    pub a_wf: f64,
    /// Motion sickness dose value over the trial, a_wf·√T [m/s^1.5].
    pub msdv: f64,
}

/// Everything the report computes from one trial's samples.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Analysis {
    /// Reference channel of coherences and phases (`p_aft` when present).
    pub reference: Option<String>,
    /// Channel table.
    pub channels: Vec<ChannelStats>,
    /// The heave/uniform-pressure resonance f1 (see [`Resonance`]).
    pub f1: Option<Resonance>,
    /// The first acoustic resonance f2.
    pub f2: Option<Resonance>,
    /// The modes the record shows (output-only identification); none when it could not run.
    pub modal: Option<ModalId>,
    /// Why there is no identification, or what limits it.
    pub modal_note: Option<String>,
    /// Phase of S(p_aft, p_fwd) over ±0.25 Hz around the second resonance [deg, (−180, 180]].
    pub fore_aft_phase_deg: Option<f64>,
    /// Comfort figures per vertical accelerometer.
    pub comfort: Vec<Comfort>,
    /// The segment length of the comfort spectra (longer than the figures' for Wf's 0.1 Hz).
    pub comfort_nperseg: usize,
}

/// The reference channel: `p_aft`, else `p_fwd`, else the first pressure, else the first channel.
pub fn reference_channel(trial: &Trial) -> Option<usize> {
    trial
        .channel_index("p_aft")
        .or_else(|| trial.channel_index("p_fwd"))
        .or_else(|| {
            trial
                .channels
                .iter()
                .position(|c| c.quantity == Quantity::Pressure)
        })
        .or(if trial.channels.is_empty() {
            None
        } else {
            Some(0)
        })
}

/// Bow, CG and stern accelerometers: by name (`acc_bow`, `acc_cg`, `acc_stern`), else by position
/// among the acceleration channels (most forward, nearest the centre, most aft).
pub fn stations(trial: &Trial) -> Vec<(&'static str, usize)> {
    let acc: Vec<usize> = (0..trial.channels.len())
        .filter(|&i| trial.channels[i].quantity == Quantity::Acceleration)
        .collect();
    let by_name = |n: &str| trial.channel_index(n).filter(|i| acc.contains(i));
    let x = |i: usize| trial.channels[i].x_m;
    let with_x: Vec<usize> = acc.iter().copied().filter(|&i| x(i).is_some()).collect();
    let pick = |key: fn(f64) -> f64| {
        with_x
            .iter()
            .copied()
            .min_by(|&a, &b| key(x(a).unwrap()).total_cmp(&key(x(b).unwrap())))
    };
    let mut out = Vec::new();
    let bow = by_name("acc_bow").or_else(|| pick(|v| -v));
    let cg = by_name("acc_cg").or_else(|| pick(f64::abs));
    let stern = by_name("acc_stern").or_else(|| pick(|v| v));
    for (name, i) in [("bow", bow), ("cg", cg), ("stern", stern)] {
        if let Some(i) = i {
            if !out.iter().any(|&(_, j)| j == i) {
                out.push((name, i));
            }
        }
    }
    out
}

fn band_indices(f: &[f64], lo: f64, hi: f64) -> std::ops::Range<usize> {
    let a = f.iter().position(|&v| v >= lo).unwrap_or(f.len());
    let b = f.iter().rposition(|&v| v <= hi).map_or(a, |k| k + 1);
    a..b.max(a)
}

/// The frequency of the largest positive value of `v` on `range`, refined by a parabola through
/// its neighbours; none when `v` is nowhere positive there.
fn argmax_refined(f: &[f64], v: &[f64], range: std::ops::Range<usize>) -> Option<f64> {
    let k = range
        .clone()
        .max_by(|&a, &b| v[a].total_cmp(&v[b]))
        .filter(|&k| v[k] > 0.0)?;
    if k == 0 || k + 1 >= v.len() {
        return Some(f[k]);
    }
    let (a, b, c) = (v[k - 1], v[k], v[k + 1]);
    let d = a - 2.0 * b + c;
    let shift = if d < 0.0 { 0.5 * (a - c) / d } else { 0.0 };
    Some(f[k] + shift.clamp(-0.5, 0.5) * (f[k + 1] - f[k]))
}

/// The analysis of a record fed block by block: the second pass over a log, after a first
/// pass gave the head (channels, the whole record's rate, metadata), the number of samples and
/// each channel's moments. The spectra, the comfort spectra (segments sized by the record's
/// length) and the modal identification (channels scaled by their std, stretches cut by
/// sample index) all need those before their first sample; the samples themselves are not
/// kept, so a log of any length is analysed in constant memory.
pub struct Analyser {
    head: Trial,
    n_samples: usize,
    moments: Vec<Moments>,
    welch: Welch,
    /// The accelerometers' auto-spectra for the comfort figures, and their channel indices.
    comfort: Option<(Welch, Vec<usize>)>,
    modal: Result<Identifier, ModalError>,
}

impl Analyser {
    /// Sets up the analysis of a record of `n_samples` samples per channel of `head` (samples
    /// not needed; its rate is the whole record's) with channel `moments`, the spectra
    /// estimated with `config` over every pair.
    ///
    /// # Errors
    /// The record is shorter than one segment.
    pub fn new(
        head: &Trial,
        n_samples: usize,
        moments: Vec<Moments>,
        config: &WelchConfig,
    ) -> Result<Analyser, SpectralError> {
        if n_samples < config.nperseg {
            return Err(SpectralError::ShortTrial {
                path: head.source.clone(),
                samples: n_samples,
                nperseg: config.nperseg,
            });
        }
        let ids = ChannelId::of_trial(head);
        let welch = Welch::new(config.clone(), ids.clone(), &Pairs::All)?;
        let acc: Vec<usize> = (0..head.channels.len())
            .filter(|&i| head.channels[i].quantity == Quantity::Acceleration)
            .collect();
        let comfort = if acc.is_empty() {
            None
        } else {
            let mut cfg = WelchConfig::new(head.fs_hz);
            cfg.nperseg = comfort_nperseg(n_samples);
            let sub: Vec<ChannelId> = acc.iter().map(|&i| ids[i].clone()).collect();
            Some((Welch::new(cfg, sub, &Pairs::AutoOnly)?, acc))
        };
        let modal = Identifier::new(head, n_samples, &moments, &SsiConfig::default());
        Ok(Analyser {
            head: head.clone_without_samples(),
            n_samples,
            moments,
            welch,
            comfort,
            modal,
        })
    }

    /// Feeds the next samples of every channel (`columns[i]` of channel i, equal lengths, SI
    /// units), the first being sample `first` of the record; a run of the record starts at
    /// each index of `run_starts` (its gaps).
    ///
    /// # Errors
    /// As [`Welch::push`].
    pub fn push(
        &mut self,
        columns: &[&[f64]],
        first: usize,
        run_starts: &[usize],
    ) -> Result<(), SpectralError> {
        self.welch.push_runs(columns, first, run_starts)?;
        if let Some((w, acc)) = &mut self.comfort {
            let cols: Vec<&[f64]> = acc.iter().map(|&i| columns[i]).collect();
            w.push_runs(&cols, first, run_starts)?;
        }
        if let Ok(id) = &mut self.modal {
            id.push(columns);
        }
        Ok(())
    }

    /// The spectra and the analysis of everything fed. `sea_band_hz`, when the sea state is
    /// known, is the band of the encounter wave spectrum (a mode or peak inside it is flagged).
    ///
    /// # Errors
    /// No segment fitted in a run of the record.
    pub fn finish(
        self,
        sea_band_hz: Option<(f64, f64)>,
    ) -> Result<(CrossSpectra, Analysis), SpectralError> {
        let Analyser {
            head,
            n_samples,
            moments,
            welch,
            comfort,
            modal,
        } = self;
        if welch.n_segments() == 0 {
            return Err(SpectralError::ShortTrial {
                path: head.source.clone(),
                samples: n_samples,
                nperseg: welch.config().nperseg,
            });
        }
        let s = welch.finish()?;
        let comfort = match comfort {
            Some((w, acc)) => {
                let nperseg = w.config().nperseg;
                let duration_s = n_samples as f64 / head.fs_hz;
                (
                    comfort_figures(&head, &moments, &w.finish()?, &acc, duration_s),
                    nperseg,
                )
            }
            None => (Vec::new(), 0),
        };
        let modal = modal.and_then(Identifier::finish);
        let a = summarise(&head, &moments, &s, modal, comfort, sea_band_hz);
        Ok((s, a))
    }
}

/// Analyses the whole `trial` (its spectra estimated with `config`): an [`Analyser`] fed the
/// record in blocks, as a streamed log is.
///
/// # Errors
/// As [`Analyser::new`] and [`Analyser::finish`].
pub fn analyse(
    trial: &Trial,
    config: &WelchConfig,
    sea_band_hz: Option<(f64, f64)>,
) -> Result<(CrossSpectra, Analysis), SpectralError> {
    let moments: Vec<Moments> = trial
        .channels
        .iter()
        .map(|c| MomentsAcc::of(&c.samples))
        .collect();
    let mut an = Analyser::new(trial, trial.n_samples(), moments, config)?;
    let starts: Vec<usize> = trial.gaps.iter().map(|g| g.index).collect();
    for (start, cols) in trial.blocks(crate::ingest::stream::BLOCK_ROWS) {
        an.push(&cols, start, &starts)?;
    }
    an.finish(sea_band_hz)
}

/// The segment length of the comfort spectra: up to 8192 samples (82 s at 100 Hz: Wf weights
/// 0.08–0.63 Hz, which 512-sample segments resolve in three bins only), halved down to 256
/// until two segments fit the record.
fn comfort_nperseg(n: usize) -> usize {
    let mut nperseg = 8192;
    while nperseg > 256 && nperseg > n / 2 {
        nperseg /= 2;
    }
    nperseg.min(n.max(1))
}

/// The analysis of `trial` (its channels; samples not used) with channel `moments`, spectra `s`
/// (every pair, or at least the auto-spectra and the pairs with the reference), the modal
/// identification and the comfort figures. `sea_band_hz`, when the sea state is known, is the band of the
/// encounter wave spectrum (a mode or peak inside it is flagged).
///
/// f1 and f2 come from the identified modes when the record shows them (f1: the mode in
/// 0.5–4 Hz with the cushion ends in phase and the most stable poles; f2: the lowest mode in
/// 3–9 Hz with the ends in antiphase), each with its jackknife error and no note against it;
/// otherwise from the co-spectrum peaks with half a bin width as error and the coherence there.
fn summarise(
    trial: &Trial,
    moments: &[Moments],
    s: &CrossSpectra,
    modal: Result<ModalId, ModalError>,
    comfort: (Vec<Comfort>, usize),
    sea_band_hz: Option<(f64, f64)>,
) -> Analysis {
    let reference = reference_channel(trial);
    let f = &s.freqs_hz;
    let band = band_indices(f, RESONANCE_BAND_HZ.0, RESONANCE_BAND_HZ.1);
    let mut channels = Vec::new();
    for (i, c) in trial.channels.iter().enumerate() {
        let m = moments[i];
        let p = s.auto(i);
        let coh = reference
            .filter(|&r| r != i)
            .and_then(|r| s.coherence(r, i));
        let pk = peaks(&f[band.clone()], &p[band.clone()], 0.05, 3)
            .into_iter()
            .map(|q| {
                let k = band.start
                    + f[band.clone()]
                        .iter()
                        .position(|&v| (v - q.freq_hz).abs() <= 0.5 * s.config.df_hz())
                        .unwrap_or(0);
                PeakAt {
                    freq_hz: q.freq_hz,
                    psd: q.value,
                    coherence: coh.as_ref().map(|g| g[k]),
                }
            })
            .collect();
        channels.push(ChannelStats {
            name: c.name.clone(),
            unit: c.unit().to_string(),
            source_unit: c.source_unit.symbol().to_string(),
            x_m: c.x_m,
            mean: m.mean,
            std: m.std,
            rms: m.rms,
            std_source_unit: m.std / c.source_unit.to_si_factor(),
            peaks: pk,
        });
    }
    let (aft, fwd) = (trial.channel_index("p_aft"), trial.channel_index("p_fwd"));
    let co = match (aft, fwd) {
        (Some(a), Some(b)) => s
            .cross(a, b)
            .map(|c| c.iter().map(|z| z.re).collect::<Vec<f64>>()),
        _ => None,
    };
    let peaks_hz: [Option<f64>; 2] = match (&co, reference) {
        // The uniform-pressure (heave) resonance moves both cushion ends in phase, the first
        // acoustic mode in antiphase: the largest in-phase and antiphase parts of the fore/aft
        // co-spectrum single them out even where the sea spectrum puts other bumps on the
        // auto-spectra.
        (Some(co), _) => {
            let neg: Vec<f64> = co.iter().map(|v| -v).collect();
            let heave = band_indices(f, HEAVE_BAND_HZ.0, HEAVE_BAND_HZ.1);
            let acoustic = band_indices(f, ACOUSTIC_BAND_HZ.0, ACOUSTIC_BAND_HZ.1);
            [
                argmax_refined(f, co, heave),
                argmax_refined(f, &neg, acoustic),
            ]
        }
        (None, Some(r)) => {
            let p = s.auto(r);
            let mut v: Vec<f64> = peaks(&f[band.clone()], &p[band.clone()], 0.05, 6)
                .iter()
                .map(|q| q.freq_hz)
                .collect();
            v.sort_by(f64::total_cmp);
            [v.first().copied(), v.get(1).copied()]
        }
        (None, None) => [None, None],
    };
    let (mut modal, modal_note) = match modal {
        Ok(m) => (Some(m), None),
        Err(e) => (None, Some(e.to_string())),
    };
    if let (Some(m), Some(b)) = (modal.as_mut(), sea_band_hz) {
        let note = sea_band_note(b);
        m.modes
            .iter_mut()
            .for_each(|x| x.flag_band(b.0, b.1, &note));
    }
    let modes: &[IdentifiedMode] = modal.as_ref().map_or(&[], |m| &m.modes);
    let in_band = |m: &&IdentifiedMode, b: (f64, f64)| m.f_n_hz >= b.0 && m.f_n_hz <= b.1;
    let ssi_f1 = modes
        .iter()
        .filter(|m| in_band(m, HEAVE_BAND_HZ) && m.antiphase() != Some(true) && m.is_reliable())
        .max_by_key(|m| m.stable_poles)
        .map(Resonance::of_mode);
    let ssi_f2 = modes
        .iter()
        .find(|m| in_band(m, ACOUSTIC_BAND_HZ) && m.antiphase() == Some(true) && m.is_reliable())
        .map(Resonance::of_mode);
    let coherence = match (aft, fwd) {
        (Some(a), Some(b)) => s.coherence(a, b),
        _ => None,
    };
    let half_bin = 0.5 * s.config.df_hz();
    let peak = |fr: f64| {
        let k = f
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - fr).abs().total_cmp(&(b.1 - fr).abs()))
            .map_or(0, |x| x.0);
        let g = coherence.as_ref().map(|c| c[k]);
        let mut notes = Vec::new();
        if let Some(b) = sea_band_hz.filter(|b| fr >= b.0 && fr <= b.1) {
            notes.push(sea_band_note(b));
        }
        if g.is_some_and(|g| g < 0.5) {
            notes.push("fore/aft coherence below 0.5 at the peak".into());
        }
        Resonance {
            freq_hz: fr,
            se_hz: half_bin,
            zeta: None,
            zeta_se: None,
            source: if co.is_some() {
                "co-spectrum peak".into()
            } else {
                "auto-spectrum peak".into()
            },
            coherence: g,
            notes,
        }
    };
    let f1 = ssi_f1.or_else(|| peaks_hz[0].map(peak));
    let f2 = ssi_f2.or_else(|| peaks_hz[1].map(peak));
    let fore_aft_phase_deg = match (aft, fwd, f2.as_ref().map(|r| r.freq_hz)) {
        (Some(a), Some(b), Some(fr)) => s.cross(a, b).map(|c| {
            let sum: Complex64 = band_indices(f, fr - 0.25, fr + 0.25).map(|k| c[k]).sum();
            sum.arg().to_degrees()
        }),
        _ => None,
    };
    let (comfort, comfort_nperseg) = comfort;
    Analysis {
        reference: reference.map(|r| trial.channels[r].name.clone()),
        channels,
        f1,
        f2,
        modal,
        modal_note,
        fore_aft_phase_deg,
        comfort,
        comfort_nperseg,
    }
}

/// ISO 2631-1 figures of the accelerometers `acc` (channel indices of `trial`) from their
/// auto-spectra `s` (in the order of `acc`) over a record of `duration_s`.
fn comfort_figures(
    trial: &Trial,
    moments: &[Moments],
    s: &CrossSpectra,
    acc: &[usize],
    duration_s: f64,
) -> Vec<Comfort> {
    let st = stations(trial);
    acc.iter()
        .enumerate()
        .map(|(j, &i)| {
            let p = s.auto(j);
            let a_wk = WK.weighted_rms(&s.freqs_hz, &p);
            let a_wf = WF.weighted_rms(&s.freqs_hz, &p);
            Comfort {
                channel: trial.channels[i].name.clone(),
                station: st
                    .iter()
                    .find(|&&(_, k)| k == i)
                    .map(|&(n, _)| n.to_string()),
                a_rms: moments[i].std,
                a_wk,
                reaction: comfort_reaction(a_wk).to_string(),
                a_wf,
                msdv: msdv(a_wf, duration_s),
            }
        })
        .collect()
}

/// p0 in mmWc for display.
pub fn mmwc(pa: f64) -> f64 {
    pa / PA_PER_MMWC
}
