//! `cobble simulate` and `cobble modes`: the model's spectra, transfer functions and resonances.

use num_complex::Complex64;
use std::fmt::Write as _;
use std::path::PathBuf;

use crate::craft::Craft;
use crate::ingest::TrialRef;
use crate::model::channels::trial_channels;
use crate::model::modes::{eigenvalues, real_roots, resonances_of, Root, F_REF_HZ};
use crate::model::{mean_flow, Linearisation, Model};
use crate::sea::MPS_PER_KNOT;
use crate::spectral::WelchConfig;
use crate::table::SpectraRow;

use super::condition::{apply_sets, model_channels, ConditionArgs};
use super::Error;

/// What `cobble simulate` is asked to do.
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    /// Craft file.
    pub craft: PathBuf,
    /// Trial (log or manifest entry) whose channels, positions and prefilters to model.
    pub channels_from: Option<TrialRef>,
    /// Condition overrides.
    pub condition: ConditionArgs,
    /// Frequency grid [Hz]: fmin, fmax, step.
    pub grid: (f64, f64, f64),
    /// Put the spectra on the Welch bins of `channels_from` as `cobble spectra` would estimate
    /// them with this nperseg (bins above 0 Hz and up to `grid.1`), instead of `grid`, so that
    /// the two tables join on (x, y, freq_hz).
    pub like_nperseg: Option<usize>,
    /// Write transfer functions instead of spectra.
    pub rao: bool,
    /// Craft parameters to change, `key.path = value`.
    pub set: Vec<(String, f64)>,
    /// Output table (.csv or .parquet).
    pub out: PathBuf,
}

/// The most frequencies `simulate` solves for (a few hundred MB of transfer functions).
pub const MAX_FREQUENCIES: usize = 200_000;

/// The frequency grid fmin, fmin + df, … ≤ fmax.
pub fn grid(fmin: f64, fmax: f64, df: f64) -> Result<Vec<f64>, Error> {
    if !(fmin > 0.0 && fmax > fmin && df > 0.0 && fmin.is_finite() && fmax.is_finite()) {
        return Err(Error::Usage(format!(
            "frequency grid --fmin {fmin} --fmax {fmax} --df {df}: expected 0 < fmin < fmax and df > 0 (the model needs f > 0)"
        )));
    }
    let n = ((fmax - fmin) / df + 1e-9).floor();
    if n > MAX_FREQUENCIES as f64 {
        return Err(Error::Usage(format!(
            "--fmin {fmin} --fmax {fmax} --df {df} gives {n:.0} frequencies; at most {MAX_FREQUENCIES} (raise --df)"
        )));
    }
    let n = n as usize;
    Ok((0..=n).map(|i| fmin + i as f64 * df).collect())
}

/// A converged model: the craft at the condition with its describing functions.
pub fn converge(craft: &Craft, cond: &ConditionArgs) -> Result<(Model, Linearisation), Error> {
    let model = Model::new(craft, &cond.condition(craft)?);
    let lin = model.linearise(&craft.solver, None)?;
    Ok((model, lin))
}

/// What `cobble simulate` wrote, with the describing-function state it converged to.
#[derive(Debug, Clone)]
pub struct SimulateOutcome {
    /// The converged describing functions.
    pub lin: Linearisation,
    /// Rows written.
    pub rows: usize,
    /// The table.
    pub out: PathBuf,
    /// The craft file's weight check ([`crate::craft::weight`]), when it fails.
    pub weight_warning: Option<String>,
}

impl std::fmt::Display for SimulateOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(w) = &self.weight_warning {
            writeln!(f, "cobble: warning: {w}")?;
        }
        writeln!(
            f,
            "wrote {} rows to {}; describing functions converged in {} iterations (sigma stern {:.4} m, bow {:.4} m)",
            self.rows,
            self.out.display(),
            self.lin.iterations,
            self.lin.sigma[0],
            self.lin.sigma[1]
        )
    }
}

impl super::Outcome for SimulateOutcome {}

/// Runs `cobble simulate`.
pub fn run(opts: &SimulateOptions) -> Result<SimulateOutcome, Error> {
    let mut inputs = vec![opts.craft.clone()];
    inputs.extend(opts.channels_from.iter().flat_map(TrialRef::input_paths));
    let extensions = if opts.rao {
        &["csv"][..]
    } else {
        crate::table::EXTENSIONS
    };
    crate::output::check_file(&opts.out, extensions, &inputs)?;
    let file_craft = Craft::load(&opts.craft)?;
    let weight_warning = super::weight_warning(&file_craft, &opts.craft);
    let craft = apply_sets(&file_craft, &opts.set)?;
    let (model, lin, out) = simulate(&craft, opts)?;
    let rows = match out {
        Simulated::Rao(rows) => {
            write_rao(&opts.out, &rows)?;
            return Ok(SimulateOutcome {
                lin,
                rows: rows.len(),
                out: opts.out.clone(),
                weight_warning,
            });
        }
        Simulated::Spectra(rows) => rows,
    };
    let meta = vec![
        ("craft".to_string(), opts.craft.display().to_string()),
        (
            "speed_kn".into(),
            (model.consts.encounter.u_mps / MPS_PER_KNOT).to_string(),
        ),
        ("hs_m".into(), model.consts.sea.hs.to_string()),
        ("tp_s".into(), model.consts.sea.tp.to_string()),
        ("cobble".into(), env!("CARGO_PKG_VERSION").into()),
    ];
    crate::table::write(&opts.out, &rows, &meta)?;
    Ok(SimulateOutcome {
        lin,
        rows: rows.len(),
        out: opts.out.clone(),
        weight_warning,
    })
}

/// What a simulation gives: the transfer functions (`--rao`) or the spectra of every channel
/// pair.
#[derive(Debug, Clone)]
pub enum Simulated {
    /// Transfer functions per channel and frequency.
    Rao(Vec<RaoRow>),
    /// Auto- and cross-spectra per channel pair and frequency (tidy, as `cobble spectra`).
    Spectra(Vec<SpectraRow>),
}

/// The model of `craft` (its parameters already set) at the condition, channels and grid of
/// `opts` (its `craft` path names the file in errors; `out` and `set` are not used): the
/// converged model, its linearisation and the rows `cobble simulate` writes.
pub fn simulate(
    craft: &Craft,
    opts: &SimulateOptions,
) -> Result<(Model, Linearisation, Simulated), Error> {
    let (channels, f) = match (opts.like_nperseg, &opts.channels_from) {
        (Some(nperseg), Some(t)) => {
            // the log's channels the model has no output for are left out
            let (how, _) =
                super::condition::modelled_read(craft, t, &crate::ingest::ReadAs::default())?;
            let trial = t.load_as(&how)?;
            let mut cfg = WelchConfig::new(trial.fs_hz);
            cfg.nperseg = nperseg;
            cfg.validate()?;
            let f: Vec<f64> = cfg
                .freqs_hz()
                .into_iter()
                .filter(|&x| x > 0.0 && x <= opts.grid.1 * (1.0 + 1e-12))
                .collect();
            (trial_channels(craft, &trial)?, f)
        }
        (Some(_), None) => {
            return Err(Error::Usage(
                "the spectra grid of a trial needs the trial (--like TRIAL)".into(),
            ))
        }
        (None, t) => (
            model_channels(craft, t.as_ref())?,
            grid(opts.grid.0, opts.grid.1, opts.grid.2)?,
        ),
    };
    let (model, lin) = converge(craft, &opts.condition).map_err(|e| e.in_craft(&opts.craft))?;
    if opts.rao {
        // The transfer functions of the head sea (per metre of wave from ahead), whatever the
        // spreading: a short-crested sea has one per heading.
        let rao = model.rao(&lin, &f)?;
        let rows: Vec<RaoRow> = channels
            .iter()
            .flat_map(|c| {
                let h = model.transfer(&rao, &c.output);
                let unit = format!("{}/m", c.output.quantity().factor_symbol());
                f.iter().zip(h).map(move |(&f, v)| RaoRow {
                    channel: c.name.clone(),
                    freq_hz: f,
                    re: v.re,
                    im: v.im,
                    abs: v.norm(),
                    deg: v.arg().to_degrees(),
                    unit: unit.clone(),
                })
            })
            .collect();
        return Ok((model, lin, Simulated::Rao(rows)));
    }
    // Summed over the sea's independent inputs: one for a long-crested sea (coherence 1
    // wherever there is energy), one per heading for a short-crested one (coherence below 1
    // where the headings' transfer-function ratios differ, MODEL.md §11.7).
    let raos = model.sea_raos(&model.freeze(&lin), &f)?;
    let n = channels.len();
    let h: Vec<Vec<Vec<Complex64>>> = channels
        .iter()
        .map(|c| model.sea_transfers(&raos, &c.output))
        .collect();
    let cross = |x: usize, y: usize| {
        let (cx, cy) = (&channels[x], &channels[y]);
        model.sea_cross_of(
            &raos,
            &h[x],
            &h[y],
            cx.prefilter.as_ref(),
            cy.prefilter.as_ref(),
        )
    };
    let autos: Vec<Vec<Complex64>> = (0..n).map(|c| cross(c, c)).collect();
    let mut rows = Vec::new();
    let pairs = crate::spectral::pair_list(n, &crate::spectral::Pairs::All);
    for (x, y) in pairs {
        let (cx, cy) = (&channels[x], &channels[y]);
        let s = if x == y {
            autos[x].clone()
        } else {
            cross(x, y)
        };
        let unit = crate::units::spectrum_unit(cx.output.quantity(), cy.output.quantity(), true);
        for (i, v) in s.iter().enumerate() {
            let d = autos[x][i].re * autos[y][i].re;
            let coh = if raos.len() == 1 {
                f64::from(u8::from(v.norm() > 0.0))
            } else if d > 0.0 && v.norm() > 0.0 {
                (v.norm_sqr() / d).min(1.0)
            } else {
                0.0
            };
            rows.push(SpectraRow::new(&cx.name, &cy.name, f[i], *v, coh, &unit));
        }
    }
    Ok((model, lin, Simulated::Spectra(rows)))
}

/// One row of `--rao` output.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RaoRow {
    /// The channel's name.
    pub channel: String,
    /// Encounter frequency [Hz].
    pub freq_hz: f64,
    /// Re H.
    pub re: f64,
    /// Im H.
    pub im: f64,
    /// |H|.
    pub abs: f64,
    /// arg H [deg].
    pub deg: f64,
    /// Unit of H (per metre of wave amplitude).
    pub unit: String,
}

fn write_rao(path: &std::path::Path, rows: &[RaoRow]) -> Result<(), Error> {
    crate::atomic::write_atomic(path, |w| {
        use std::io::Write;
        writeln!(w, "channel,freq_hz,re,im,abs,deg,unit")?;
        for r in rows {
            writeln!(
                w,
                "{},{},{:e},{:e},{:e},{},{}",
                r.channel, r.freq_hz, r.re, r.im, r.abs, r.deg, r.unit
            )?;
        }
        Ok::<(), std::io::Error>(())
    })?;
    Ok(())
}

/// The describing-function state as text lines.
pub fn describe_state(model: &Model, lin: &Linearisation) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "describing functions ({} iterations, tolerance reached):",
        lin.iterations
    );
    let _ = writeln!(
        s,
        "  seal   sigma [m]  bias z_m [m]  gain N_R  mean area [m2]  rms leakage [m2]"
    );
    for (e, name) in [(0, "stern"), (1, "bow")] {
        let _ = writeln!(
            s,
            "  {name:<5} {:>10.5} {:>13.5} {:>9.4} {:>15.5} {:>17.5}",
            lin.sigma[e],
            lin.z_m[e],
            lin.n_r[e],
            lin.a_bar[e],
            model.consts.b * lin.n_r[e] * lin.sigma[e]
        );
    }
    let xi = mean_flow::modal_damping(&model.consts, lin);
    let _ = writeln!(
        s,
        "  K3 = {:.2} kg/s; modal damping xi_1..3 = {:.3}, {:.3}, {:.3}",
        mean_flow::k3(&model.consts, lin),
        xi[0],
        xi.get(1).copied().unwrap_or(f64::NAN),
        xi.get(2).copied().unwrap_or(f64::NAN)
    );
    if lin.imbalance_kg_s != 0.0 {
        let _ = writeln!(
            s,
            "  mean-flow imbalance (closure none): {:.3} kg/s",
            lin.imbalance_kg_s
        );
    }
    if let Some(r) = &model.consts.rcs {
        let loc = match r.location {
            crate::craft::VentLocation::Cushion => format!("cushion at x = {} m", r.x),
            crate::craft::VentLocation::Bag => "bag".to_string(),
        };
        let sig = match r.signal {
            crate::craft::RcsSignal::Pressure => "pressure",
            crate::craft::RcsSignal::Velocity => "velocity",
            crate::craft::RcsSignal::Acceleration => "acceleration",
        };
        let lag = r.omega_a.map_or("ideal louvre".to_string(), |w| {
            format!(
                "louvre bandwidth {:.3} Hz",
                w / (2.0 * std::f64::consts::PI)
            )
        });
        let sat = if r.saturates() {
            format!(
                "; saturation gain N_s {:.3} at commanded rms {:.4} m2",
                lin.vent.n_sat, lin.vent.sigma_cmd
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "  ride-control vent: {loc}, {sig} at x = {} m, gain {:.4e} {}, {lag}; mean area {:.4} m2{sat}",
            r.tap_x,
            r.gain,
            r.signal.gain_unit(),
            lin.vent.mean_area
        );
    }
    if let Some(b) = &model.consts.bag {
        let _ = writeln!(
            s,
            "  bag: K_s = {:.1} kPa/m, K_b = {:.1} kPa/m, beta_inf = {:.3}",
            b.k_s() / 1e3,
            b.k_b() / 1e3,
            b.beta_inf()
        );
    }
    s
}

/// The linear roots of `craft` at its condition with the overrides `cond`, up to `fmax_hz`
/// (damped), with the sidehull coefficients frozen (MODEL.md §14), and the converged model
/// with its linearisation: the resonances and the real roots [1/s].
pub fn roots(
    craft: &Craft,
    cond: &ConditionArgs,
    fmax_hz: f64,
) -> Result<(Model, Linearisation, Vec<Root>, Vec<f64>), Error> {
    let (model, lin) = converge(craft, cond)?;
    let fz = model.freeze(&lin);
    let eig = eigenvalues(&model, &fz, F_REF_HZ);
    let roots = resonances_of(&model, &fz, &eig, fmax_hz);
    let real = real_roots(&eig, fmax_hz);
    Ok((model, lin, roots, real))
}

/// What `cobble modes` found for a craft: the table it prints and the roots (`--json`).
#[derive(Debug, Clone)]
pub struct ModesOutcome {
    /// The roots' table and the converged state.
    pub text: String,
    /// The roots ([`roots`]).
    pub roots: Vec<Root>,
    /// The real roots [1/s] ([`real_roots`]).
    pub real_roots_per_s: Vec<f64>,
    /// The craft file's weight check ([`crate::craft::weight`]), when it fails: for stderr,
    /// beside the table on stdout.
    pub weight_warning: Option<String>,
}

impl std::fmt::Display for ModesOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl super::Outcome for ModesOutcome {}

/// Runs `cobble modes --craft`.
pub fn modes(
    craft_path: &std::path::Path,
    cond: &ConditionArgs,
    fmax_hz: f64,
) -> Result<ModesOutcome, Error> {
    let craft = Craft::load(craft_path)?;
    let (model, lin, roots, real) =
        roots(&craft, cond, fmax_hz).map_err(|e| e.in_craft(craft_path))?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {:.1} kn, Hs {} m, Tp {} s; sidehull coefficients frozen at {F_REF_HZ} Hz (MODEL.md §14)",
        craft.name,
        model.consts.encounter.u_mps / MPS_PER_KNOT,
        model.consts.sea.hs,
        model.consts.sea.tp
    );
    let _ = writeln!(
        s,
        "  f_d [Hz]  f_n [Hz]   zeta   dominant (share)       next (share)"
    );
    for r in &roots {
        let _ = writeln!(
            s,
            "  {:>8.3}  {:>8.3}  {:>6.3}   {:<10} ({:>4.2})      {:<10} ({:>4.2}){}{}",
            r.f_d_hz,
            r.f_n_hz,
            r.zeta,
            r.dominant,
            r.share,
            r.second.0,
            r.second.1,
            if r.is_unstable() { "  UNSTABLE" } else { "" },
            if r.f_d_hz < 1.0 {
                "  (below 1 Hz: frozen sidehull coefficients are approximate)"
            } else {
                ""
            }
        );
    }
    let fmt_real = |v: &[f64]| {
        v.iter()
            .map(|r| format!("{r:+.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let unstable: Vec<f64> = real.iter().copied().filter(|r| *r > 0.0).collect();
    let _ = writeln!(
        s,
        "  real roots [1/s] (non-oscillatory, up to {fmax_hz} Hz): {}{}",
        if real.is_empty() {
            "none".to_string()
        } else {
            fmt_real(&real)
        },
        if unstable.is_empty() {
            String::new()
        } else {
            format!(
                "  UNSTABLE ({}: the mean state leaves without oscillating)",
                fmt_real(&unstable)
            )
        }
    );
    s.push_str(&describe_state(&model, &lin));
    Ok(ModesOutcome {
        text: s,
        roots,
        real_roots_per_s: real,
        weight_warning: super::weight_warning(&craft, craft_path),
    })
}
