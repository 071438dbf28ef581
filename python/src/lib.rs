//! The Python binding of cobble (module `cobble._cobble`, wrapped by the `cobble` package).
//!
//! It only converts: numpy arrays and Python values into the library's types, the library's
//! results back into arrays, JSON text and plain values. Every computation is `cobble`'s own,
//! run with the GIL released. What the CLI exits 2 on is raised as `cobble.InputError` with the
//! CLI's one-line message; anything else as `cobble.InternalError`. Panics never reach the
//! interpreter as a crash: pyo3 turns them into `PanicException`.

use std::path::PathBuf;

use num_complex::Complex64;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use cobble::app::Error;
use cobble::spectral::{ChannelId, Pairs, Welch, WelchConfig};

pyo3::create_exception!(
    _cobble,
    InputError,
    PyException,
    "Bad input (what the cobble CLI exits 2 on): the message names the file, line or sample, channel and what was expected."
);
pyo3::create_exception!(
    _cobble,
    InternalError,
    PyException,
    "A failure that is not the input's fault (the CLI's exit 1): a bug, please report it."
);

/// The Python exception of a library error, by the CLI's exit code.
fn py_err(e: impl Into<Error>) -> PyErr {
    let e: Error = e.into();
    if e.exit_code() == 2 {
        InputError::new_err(e.to_string())
    } else {
        InternalError::new_err(e.to_string())
    }
}

/// A bad argument: `InputError` with `what` and the parser's message.
fn bad(what: &str, e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(format!("{what}: {e}"))
}

/// The estimator as scipy's arguments, defaulted by the Python layer (a dict with these keys).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct Estimator {
    window: String,
    nperseg: usize,
    noverlap: Option<usize>,
    nfft: Option<usize>,
    detrend: String,
    scaling: String,
    average: String,
}

impl Estimator {
    /// The Welch settings at `fs` [Hz], checked.
    fn config(&self, fs: f64) -> PyResult<WelchConfig> {
        let cfg = WelchConfig {
            fs_hz: fs,
            window: self.window.parse().map_err(|e| bad("window", e))?,
            nperseg: self.nperseg,
            noverlap: self.noverlap,
            nfft: self.nfft,
            detrend: self.detrend.parse().map_err(|e| bad("detrend", e))?,
            scaling: self.scaling.parse().map_err(|e| bad("scaling", e))?,
            average: self.average.parse().map_err(|e| bad("average", e))?,
        };
        cfg.validate().map_err(py_err)?;
        Ok(cfg)
    }
}

/// How `fit` and `report` read the logs and estimate their spectra, as the CLI's read and
/// estimator flags (a dict with every one of these keys, `None` for the CLI's default; the
/// Python layer builds it).
#[derive(FromPyObject, Default)]
#[pyo3(from_item_all)]
struct RunOptions {
    fs: Option<f64>,
    group: Option<String>,
    gaps: Option<String>,
    exclude: Option<Vec<String>>,
    rename: Option<std::collections::BTreeMap<String, String>>,
    nperseg: Option<usize>,
    segment_s: Option<f64>,
    noverlap: Option<usize>,
    window: Option<String>,
}

impl RunOptions {
    /// `--fs`, `--group`, `--gaps`, `--exclude`, `--rename`.
    fn read_as(&self) -> PyResult<cobble::ingest::ReadAs> {
        Ok(cobble::ingest::ReadAs {
            fs_hz: self.fs,
            group: self.group.clone(),
            gaps: match &self.gaps {
                None => Default::default(),
                Some(g) => g.parse().map_err(|e| bad("gaps", e))?,
            },
            select: cobble::ingest::Selection {
                keep: Vec::new(),
                exclude: self.exclude.clone().unwrap_or_default(),
                rename: self
                    .rename
                    .clone()
                    .unwrap_or_default()
                    .into_iter()
                    .collect(),
            },
        })
    }

    /// `--nperseg` or `--segment-s`, `--noverlap`, `--window`.
    fn segmenting(&self) -> PyResult<cobble::spectral::Segmenting> {
        Ok(cobble::spectral::Segmenting {
            nperseg: self.nperseg,
            segment_s: self.segment_s,
            noverlap: self.noverlap,
            window: match &self.window {
                None => None,
                Some(w) => Some(w.parse().map_err(|e| bad("window", e))?),
            },
        })
    }
}

/// Welch estimates of the rows of `x` (shape (signals, samples)) for the row pairs `pairs`
/// (a, b): conj(X_a)·X_b averaged over segments, as scipy.signal.csd. Returns the frequencies
/// [Hz], the estimates (pairs × bins) and the number of segments.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn welch_pairs<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    estimator: Estimator,
    pairs: Vec<(usize, usize)>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<Complex64>>,
    usize,
)> {
    let cfg = estimator.config(fs)?;
    let a = x.as_array();
    // the rows of a C-contiguous array are read in place (no copy); others are copied once
    let copied: Vec<Vec<f64>> = if a.is_standard_layout() {
        Vec::new()
    } else {
        a.outer_iter().map(|r| r.to_vec()).collect()
    };
    let rows: Vec<&[f64]> = match a.as_slice() {
        Some(flat) => {
            let n = a.ncols();
            (0..a.nrows()).map(|i| &flat[i * n..(i + 1) * n]).collect()
        }
        None => copied.iter().map(Vec::as_slice).collect(),
    };
    if let Some(&(a, b)) = pairs
        .iter()
        .find(|p| p.0 >= rows.len() || p.1 >= rows.len())
    {
        return Err(bad(
            "pairs",
            format!("({a}, {b}) names a row beyond the {} given", rows.len()),
        ));
    }
    let (freqs, values, segments) = py
        .detach(|| {
            let ids = (0..rows.len())
                .map(|i| ChannelId::new(format!("x{i}"), cobble::units::Quantity::Dimensionless))
                .collect();
            let mut w = Welch::new(cfg, ids, &Pairs::Some(pairs.clone()))?;
            w.push(&rows)?;
            let s = w.finish()?;
            // the estimate holds the auto-spectra too: hand out the pairs asked for, in order
            let values = pairs
                .iter()
                .map(|p| {
                    let k = s
                        .pairs
                        .iter()
                        .position(|q| q == p)
                        .expect("a requested pair");
                    s.values[k].clone()
                })
                .collect::<Vec<_>>();
            Ok::<_, cobble::spectral::SpectralError>((s.freqs_hz, values, s.n_segments))
        })
        .map_err(py_err)?;
    let values =
        PyArray2::from_vec2(py, &values).map_err(|e| InternalError::new_err(e.to_string()))?;
    Ok((freqs.into_pyarray(py), values, segments))
}

/// Reads a trial log or manifest entry (`MANIFEST.toml#NAME`). Returns the head as JSON text
/// (source, fs, t0, channels without samples, metadata, gaps) and the samples (channels ×
/// samples, SI units).
#[pyfunction]
#[pyo3(signature = (reference, fs=None, group=None, gaps=None, exclude=None, rename=None))]
fn read_trial<'py>(
    py: Python<'py>,
    reference: &str,
    fs: Option<f64>,
    group: Option<String>,
    gaps: Option<String>,
    exclude: Option<Vec<String>>,
    rename: Option<std::collections::BTreeMap<String, String>>,
) -> PyResult<(String, Bound<'py, PyArray2<f64>>)> {
    let gaps = match gaps {
        None => Default::default(),
        Some(g) => g.parse().map_err(|e| bad("gaps", e))?,
    };
    let tref = cobble::ingest::TrialRef::parse(reference);
    let how = cobble::ingest::ReadAs {
        fs_hz: fs,
        group,
        gaps,
        select: cobble::ingest::Selection {
            keep: Vec::new(),
            exclude: exclude.unwrap_or_default(),
            rename: rename.unwrap_or_default().into_iter().collect(),
        },
    };
    let trial = py.detach(move || tref.load_as(&how)).map_err(py_err)?;
    let head = serde_json::json!({
        "source": trial.source.display().to_string(),
        "fs": trial.fs_hz,
        "t0": trial.t0_s,
        "metadata": trial.metadata,
        "gaps": trial.gaps.iter().map(|g| serde_json::json!({
            "index": g.index, "t_s": g.t_s, "missing_s": g.missing_s
        })).collect::<Vec<_>>(),
        "channels": trial.channels.iter().map(|c| serde_json::json!({
            "name": c.name,
            "unit": c.unit(),
            "source_unit": c.source_unit.symbol(),
            "quantity": format!("{:?}", c.quantity).to_lowercase(),
            "x_m": c.x_m,
            "prefilter": c.prefilter.map(|p| serde_json::json!({"order": p.order, "cutoff_hz": p.cutoff_hz})),
        })).collect::<Vec<_>>(),
    });
    let samples: Vec<Vec<f64>> = trial.channels.into_iter().map(|c| c.samples).collect();
    let samples = if samples.is_empty() {
        PyArray2::zeros(py, [0, 0], false)
    } else {
        PyArray2::from_vec2(py, &samples).map_err(|e| InternalError::new_err(e.to_string()))?
    };
    Ok((head.to_string(), samples))
}

/// The tidy spectral rows of `trial` (every pair), as `cobble spectra` writes them with
/// `--stats`, as JSON text.
fn table_json(trial: &cobble::trial::Trial, cfg: &WelchConfig) -> Result<String, Error> {
    let spectra = cobble::spectral::estimate(trial, cfg, &Pairs::All)?;
    let pairs = cobble::spectral::pair_list(trial.channels.len(), &Pairs::All);
    let options = cobble::table::TableOptions {
        stats: true,
        ..Default::default()
    };
    let rows = cobble::table::rows_with(&spectra, &pairs, None, &options);
    serde_json::to_string(&rows).map_err(|e| Error::Internal(e.to_string()))
}

/// The tidy spectral table of a trial log or manifest entry (the CLI's `spectra` columns,
/// with degrees of freedom, the χ² interval of the auto-spectra, the unwrapped phase and the
/// coherence significance) as JSON text of rows; the estimator as [`welch_pairs`].
#[pyfunction]
#[pyo3(signature = (reference, estimator, fs=None))]
fn spectral_table(
    py: Python<'_>,
    reference: &str,
    estimator: Estimator,
    fs: Option<f64>,
) -> PyResult<String> {
    let tref = cobble::ingest::TrialRef::parse(reference);
    let trial = py.detach(|| tref.load(fs)).map_err(py_err)?;
    let cfg = estimator.config(trial.fs_hz)?;
    py.detach(move || table_json(&trial, &cfg)).map_err(py_err)
}

/// [`spectral_table`] of the rows of `x` (channels × samples, SI units) named `names` at
/// `fs` [Hz]: each channel's quantity from its name as for a log (`p_*` Pa, `acc_*` m/s², …).
#[pyfunction]
fn spectral_table_arrays(
    py: Python<'_>,
    names: Vec<String>,
    x: PyReadonlyArray2<'_, f64>,
    fs: f64,
    estimator: Estimator,
) -> PyResult<String> {
    let cfg = estimator.config(fs)?;
    let rows = x.as_array();
    if names.len() != rows.nrows() {
        return Err(bad(
            "names",
            format!("{} names for {} rows", names.len(), rows.nrows()),
        ));
    }
    let channels = names
        .into_iter()
        .zip(rows.outer_iter())
        .map(|(name, r)| {
            let unit = cobble::units::default_unit_for(&name).unwrap_or(cobble::units::Unit::One);
            cobble::trial::Channel {
                quantity: unit.quantity(),
                source_unit: unit.quantity().si_unit(),
                name,
                samples: r.to_vec(),
                x_m: None,
                prefilter: None,
            }
        })
        .collect();
    let trial = cobble::trial::Trial {
        channels,
        source: PathBuf::from("<array>"),
        fs_hz: fs,
        t0_s: 0.0,
        metadata: Default::default(),
        gaps: Vec::new(),
    };
    py.detach(move || table_json(&trial, &cfg)).map_err(py_err)
}

/// A craft file, loaded and checked. Returns its canonical TOML text.
#[pyfunction]
fn craft_load(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    py.detach(move || {
        let c = cobble::craft::Craft::load(&path)?;
        Ok::<_, Error>(c.to_toml())
    })
    .map_err(py_err)
}

/// Craft TOML text with the parameters `values` (key path → value) changed, checked as a
/// craft file is.
#[pyfunction]
fn craft_with_values(py: Python<'_>, toml: String, values: Vec<(String, f64)>) -> PyResult<String> {
    py.detach(move || {
        let c = craft_of(&toml, "<python>")?;
        let c = cobble::app::condition::apply_sets(&c, &values)?;
        Ok::<_, Error>(c.to_toml())
    })
    .map_err(py_err)
}

/// A craft from its TOML text (`source` names it in errors).
fn craft_of(toml: &str, source: &str) -> Result<cobble::craft::Craft, Error> {
    Ok(cobble::craft::Craft::parse(
        toml,
        std::path::Path::new(source),
    )?)
}

/// The condition overrides of the craft file's own (a dict `speed_kn`, `hs`, `tp`; `None`
/// keeps the craft file's value).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct Conditions {
    speed_kn: Option<f64>,
    hs: Option<f64>,
    tp: Option<f64>,
}

impl Conditions {
    fn args(&self) -> cobble::app::condition::ConditionArgs {
        cobble::app::condition::ConditionArgs {
            speed_kn: self.speed_kn,
            hs: self.hs,
            tp: self.tp,
            spectrum: None,
        }
    }
}

/// The model's spectra (every pair of the craft's sensors) or transfer functions (`rao`) on
/// the grid fmin…fmax step df [Hz], as `cobble simulate` writes them: JSON text of rows.
#[pyfunction]
fn craft_simulate(
    py: Python<'_>,
    toml: String,
    source: String,
    conditions: Conditions,
    grid: (f64, f64, f64),
    rao: bool,
) -> PyResult<String> {
    py.detach(move || {
        let craft = craft_of(&toml, &source)?;
        let opts = cobble::app::simulate::SimulateOptions {
            craft: PathBuf::from(&source),
            channels_from: None,
            condition: conditions.args(),
            grid,
            like_nperseg: None,
            rao,
            set: Vec::new(),
            out: PathBuf::new(),
        };
        let (_, _, out) = cobble::app::simulate::simulate(&craft, &opts)?;
        let text = match out {
            cobble::app::simulate::Simulated::Rao(rows) => serde_json::to_string(&rows),
            cobble::app::simulate::Simulated::Spectra(rows) => serde_json::to_string(&rows),
        };
        text.map_err(|e| Error::Internal(e.to_string()))
    })
    .map_err(py_err)
}

/// The craft's linear roots up to `fmax` [Hz] (damped), as `cobble modes` lists them: JSON text
/// of rows.
#[pyfunction]
fn craft_modes(
    py: Python<'_>,
    toml: String,
    source: String,
    conditions: Conditions,
    fmax: f64,
) -> PyResult<String> {
    py.detach(move || {
        let craft = craft_of(&toml, &source)?;
        let (_, _, roots, _) = cobble::app::simulate::roots(&craft, &conditions.args(), fmax)
            .map_err(|e| e.in_craft(std::path::Path::new(&source)))?;
        serde_json::to_string(&roots).map_err(|e| Error::Internal(e.to_string()))
    })
    .map_err(py_err)
}

/// Calibrates `craft` (a craft file) to `trials` (logs or manifest entries), writing
/// `fitted.toml`, `fit.json` and the overlay figures into `out`, as `cobble fit`. Returns the
/// result as JSON text (`FitResult`: parameters with intervals, verdict, χ²/dof, …) and the
/// path of `fitted.toml`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (trials, craft, out, free, objective, band, starts, speed_kn, hs, tp, sea, validate, options=None))]
fn fit(
    py: Python<'_>,
    trials: Vec<String>,
    craft: PathBuf,
    out: PathBuf,
    free: Vec<String>,
    objective: &str,
    band: (f64, f64),
    starts: usize,
    speed_kn: Option<f64>,
    hs: Option<f64>,
    tp: Option<f64>,
    sea: &str,
    validate: Vec<String>,
    options: Option<RunOptions>,
) -> PyResult<(String, String)> {
    let options = options.unwrap_or_default();
    let opts = cobble::app::fit::FitOptions {
        trials: trials
            .iter()
            .map(|t| cobble::ingest::TrialRef::parse(t))
            .collect(),
        craft,
        free,
        bounds: Vec::new(),
        objective: objective.parse().map_err(|e| bad("objective", e))?,
        band,
        pairs: None,
        starts,
        conditions: cobble::model::trial_condition::Overrides {
            speed_kn,
            hs_m: hs,
            tp_s: tp,
        },
        sea: sea.parse().map_err(|e| bad("sea", e))?,
        validate: validate
            .iter()
            .map(|t| cobble::ingest::TrialRef::parse(t))
            .collect(),
        out,
        read: options.read_as()?,
        estimator: options.segmenting()?,
    };
    py.detach(move || {
        let done = cobble::app::fit::run(&opts)?;
        let text =
            serde_json::to_string(&done.result).map_err(|e| Error::Internal(e.to_string()))?;
        Ok::<_, Error>((text, done.fitted.display().to_string()))
    })
    .map_err(py_err)
}

/// `cobble report` of `manifest` into `out` (`fit`: calibrate every trial with a craft file;
/// `craft`, `free`: as `--craft`, `--free`). `shard` (`"K/N"`) or `trials` (manifest indices)
/// make a partial report of those trials, for [`merge_reports`]; `quiet`: no progress lines on
/// stderr. Returns the number of trials, the failed ones and the unreliable fits (name, reason).
#[pyfunction]
#[pyo3(signature = (manifest, out, fit, jobs, craft=None, free=None, shard=None, trials=None, quiet=false, options=None))]
#[allow(clippy::too_many_arguments)]
fn report(
    py: Python<'_>,
    manifest: PathBuf,
    out: PathBuf,
    fit: bool,
    jobs: usize,
    craft: Option<PathBuf>,
    free: Option<Vec<String>>,
    shard: Option<String>,
    trials: Option<Vec<usize>>,
    quiet: bool,
    options: Option<RunOptions>,
) -> PyResult<ReportSummary> {
    let options = options.unwrap_or_default();
    if options.fs.is_some() || options.group.is_some() || options.gaps.is_some() {
        return Err(bad(
            "report",
            "fs, group and gaps are per trial: give them in the manifest's entries or [defaults]",
        ));
    }
    use cobble::app::report::Share;
    let share = match (shard, trials) {
        (Some(_), Some(_)) => {
            return Err(bad("report", "give shard or trials, not both"));
        }
        (Some(s), None) => Share::Shard(s.parse().map_err(|e| bad("shard", e))?),
        (None, Some(t)) => Share::Trials(t),
        (None, None) => Share::All,
    };
    let opts = cobble::app::report::ReportOptions {
        command: format!(
            "cobble.report({:?}, {:?}{})",
            manifest.display().to_string(),
            out.display().to_string(),
            match &share {
                Share::All => String::new(),
                Share::Shard(s) => format!(", shard={:?}", s.to_string()),
                Share::Trials(t) => format!(", trials={t:?}"),
            }
        ),
        manifest,
        out,
        craft,
        fit,
        free,
        jobs,
        share,
        quiet,
        select: options.read_as()?.select,
        estimator: options.segmenting()?,
    };
    py.detach(move || cobble::app::report::run(&opts))
        .map(|o| (o.trials, o.failed, o.unreliable))
        .map_err(py_err)
}

/// `cobble report --merge`: one report in `out` from the partial reports `parts`; `lost`
/// (manifest index, why) are trials no part holds because their task failed, recorded as
/// failed trials.
#[pyfunction]
#[pyo3(signature = (parts, out, jobs, lost))]
fn merge_reports(
    py: Python<'_>,
    parts: Vec<PathBuf>,
    out: PathBuf,
    jobs: usize,
    lost: Vec<(usize, String)>,
) -> PyResult<ReportSummary> {
    let opts = cobble::app::report::merge::MergeOptions {
        command: format!(
            "cobble.merge_reports({} parts, {:?})",
            parts.len(),
            out.display().to_string()
        ),
        parts,
        out,
        jobs,
        lost,
    };
    py.detach(move || cobble::app::report::merge::merge(&opts))
        .map(|o| (o.trials, o.failed, o.unreliable))
        .map_err(py_err)
}

/// The names of the manifest's trials, in order (the manifest validated as `report` does).
#[pyfunction]
fn manifest_trials(manifest: PathBuf) -> PyResult<Vec<String>> {
    let m = cobble::ingest::Manifest::load(&manifest).map_err(py_err)?;
    Ok(m.trials.into_iter().map(|e| e.name).collect())
}

/// What [`report`] returns: trials, failures and unreliable fits.
type ReportSummary = (usize, Vec<(String, String)>, Vec<(String, String)>);

/// The module.
#[pymodule]
fn _cobble(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("InternalError", m.py().get_type::<InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(welch_pairs, m)?)?;
    m.add_function(wrap_pyfunction!(read_trial, m)?)?;
    m.add_function(wrap_pyfunction!(spectral_table, m)?)?;
    m.add_function(wrap_pyfunction!(spectral_table_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(craft_load, m)?)?;
    m.add_function(wrap_pyfunction!(craft_with_values, m)?)?;
    m.add_function(wrap_pyfunction!(craft_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(craft_modes, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(merge_reports, m)?)?;
    m.add_function(wrap_pyfunction!(manifest_trials, m)?)?;
    Ok(())
}
