"""cobble from Python: sea-trial analysis of surface effect ships.

The Rust library does every computation; this package converts to and from numpy and pandas.

- ``read_trial(path_or_entry)`` reads a log (CSV, Parquet, MCAP, TDMS, MDF4) or a manifest
  entry ``"trials.toml#NAME"`` into a :class:`Trial`.
- ``welch``, ``csd`` and ``coherence`` take scipy.signal's arguments and return its values
  (frequencies first, the estimate with the frequency axis where the data axis was).
- ``spectral_matrix`` gives the tidy table of every channel pair, with the ``cobble spectra``
  columns and the confidence intervals, as a pandas DataFrame.
- ``Craft.load(path)`` and ``craft.with_values({...})`` read and change a craft file.
- ``report``, ``merge_reports``: batch reports, whole or in parts; ``cobble.dask.analyse``
  runs one over a Dask cluster.

Errors: what the CLI refuses with exit 2 raises :class:`InputError` with the same one-line
message; anything else :class:`InternalError`.
"""
from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np

from . import _cobble
from ._cobble import InputError, InternalError

__version__ = _cobble.__version__

__all__ = [
    "InputError",
    "InternalError",
    "Channel",
    "Trial",
    "read_trial",
    "welch",
    "csd",
    "coherence",
    "spectral_matrix",
    "Craft",
    "FitResult",
    "fit",
    "report",
    "merge_reports",
    "manifest_trials",
]


@dataclass(frozen=True)
class Channel:
    """One recorded channel: its name, the SI unit of its samples, the unit the log used, its
    quantity, its position from the cushion centre (x_m, positive forward, m) and the analog
    prefilter of the recording chain (``{"order": 4, "cutoff_hz": 40.0}``) when known."""

    name: str
    unit: str
    source_unit: str
    quantity: str
    x_m: Optional[float]
    prefilter: Optional[dict]


class Trial:
    """A trial read by cobble: channels with SI samples, the sample rate, start and metadata.

    Attributes: ``channels`` (list of :class:`Channel`), ``fs`` [Hz], ``t0`` [s], ``metadata``
    (dict: name, craft, seal_type, speed_kn, hs_m, p0_pa, …, and ``extra`` key-value pairs),
    ``source`` (the log's path), ``gaps`` (list of dicts ``index``, ``t_s``, ``missing_s`` of a
    record read with ``gaps="split"``) and ``samples`` (array, channels × samples, SI units).
    """

    def __init__(self, head: dict, samples: np.ndarray, reference: Optional[str] = None):
        self.source: str = head["source"]
        self.fs: float = head["fs"]
        self.t0: float = head["t0"]
        self.metadata: dict = head["metadata"]
        self.gaps: list = head["gaps"]
        self.channels = [Channel(**c) for c in head["channels"]]
        self.samples = samples
        self._reference = reference

    def __repr__(self) -> str:
        names = ", ".join(c.name for c in self.channels)
        return (f"Trial({self.metadata.get('name') or self.source!r}: {len(self)} samples at "
                f"{self.fs:g} Hz; {names})")

    def __len__(self) -> int:
        return int(self.samples.shape[1]) if self.samples.ndim == 2 else 0

    @property
    def names(self) -> list:
        """The channel names, in the log's order."""
        return [c.name for c in self.channels]

    @property
    def time(self) -> np.ndarray:
        """The time of each sample [s]: t0 + k/fs, shifted by the missing time after each gap."""
        t = self.t0 + np.arange(len(self)) / self.fs
        for g in self.gaps:
            t[g["index"]:] += g["missing_s"]
        return t

    def to_numpy(self) -> np.ndarray:
        """The samples as one array of shape (samples, channels), SI units (as
        ``DataFrame.to_numpy``)."""
        return np.ascontiguousarray(self.samples.T)

    def to_pandas(self):
        """A pandas DataFrame: one column per channel (SI units), indexed by ``time_s``. The
        units, positions and metadata are in ``df.attrs``."""
        import pandas as pd

        df = pd.DataFrame(self.to_numpy(), columns=self.names,
                          index=pd.Index(self.time, name="time_s"))
        df.attrs.update(self._attrs())
        return df

    def to_polars(self):
        """A polars DataFrame: ``time_s`` and one column per channel (SI units). Needs polars
        (``pip install polars``)."""
        try:
            import polars as pl
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Trial.to_polars needs polars: pip install polars") from e
        cols = {"time_s": self.time}
        cols.update({n: self.samples[i] for i, n in enumerate(self.names)})
        return pl.DataFrame(cols)

    def _attrs(self) -> dict:
        return {
            "units": {c.name: c.unit for c in self.channels},
            "x_m": {c.name: c.x_m for c in self.channels},
            "fs_hz": self.fs,
            "source": self.source,
            "metadata": self.metadata,
        }


def read_trial(path_or_entry, fs: Optional[float] = None, group: Optional[str] = None,
               gaps: Optional[str] = None, exclude=None, rename=None) -> Trial:
    """Reads a trial log (CSV, Parquet, MCAP, TDMS, MDF4) or a manifest entry
    (``"trials.toml#NAME"``, or a one-entry manifest). ``fs`` is the rate of a log without a
    time column [Hz], ``group`` the TDMS group or MDF4 channel group, ``gaps`` ``"error"``
    (default) or ``"split"``; ``exclude`` channels to leave out and ``rename`` a dict
    ``{"Dev1/ai0": "p_aft"}``, as ``--exclude`` and ``--rename`` (after a manifest's own).
    Raises :class:`InputError` for a log cobble refuses."""
    reference = str(path_or_entry)
    head, samples = _cobble.read_trial(reference, fs, group, gaps,
                                       list(exclude) if exclude else None,
                                       dict(rename) if rename else None)
    return Trial(json.loads(head), samples, reference)


# --- scipy.signal drop-ins ------------------------------------------------------------------

def _window_name(window) -> str:
    if isinstance(window, str):
        return window
    if isinstance(window, tuple) and len(window) == 2 and isinstance(window[0], str):
        return f"{window[0]}:{window[1]!r}"
    if isinstance(window, tuple) and len(window) == 1:
        return window[0]
    raise InputError("window: give a name or a (name, parameter) tuple as scipy.signal.get_window "
                     "takes; window arrays are not supported")


def _detrend_name(detrend) -> str:
    if detrend is False or detrend is None:
        return "none"
    if isinstance(detrend, str):
        return detrend
    raise InputError("detrend: 'constant', 'linear' or False; a detrend function is not supported")


def _settings(n: int, fs, window, nperseg, noverlap, nfft, detrend, scaling, average,
              return_onesided):
    if not return_onesided:
        raise InputError("return_onesided=False: cobble gives one-sided spectra of real signals")
    if nperseg is None:
        nperseg = 256
    if nperseg > n:
        warnings.warn(f"nperseg = {nperseg} is greater than input length  = {n}, using "
                      f"nperseg = {n}", stacklevel=3)
        nperseg = n
    return float(fs), _estimator(window, nperseg, noverlap, nfft, detrend, scaling, average)


def _estimator(window, nperseg, noverlap, nfft, detrend, scaling, average) -> dict:
    """The estimator as the native module takes it."""
    return dict(window=_window_name(window), nperseg=int(nperseg),
                noverlap=None if noverlap is None else int(noverlap),
                nfft=None if nfft is None else int(nfft), detrend=_detrend_name(detrend),
                scaling=str(scaling), average=str(average))


def _real(x, what: str) -> np.ndarray:
    a = np.asarray(x)
    if np.iscomplexobj(a):
        raise InputError(f"{what}: complex input; cobble estimates spectra of real signals")
    return np.asarray(a, dtype=np.float64)


def _estimate(rows: np.ndarray, pairs, settings) -> tuple:
    fs, estimator = settings
    f, values, _ = _cobble.welch_pairs(np.ascontiguousarray(rows), fs, estimator, pairs)
    return f, values


def _pair_rows(x, y, axis):
    """x and y (real) as two stacks of rows of equal length, broadcast against each other, and
    the broadcast shape without the sample axis."""
    x, y = _real(x, "x"), _real(y, "y")
    xm, ym = np.moveaxis(x, axis, -1), np.moveaxis(y, axis, -1)
    if xm.shape[-1] != ym.shape[-1]:
        raise InputError(f"x and y have {xm.shape[-1]} and {ym.shape[-1]} samples along axis "
                         f"{axis}; give equal lengths")
    n = xm.shape[-1]
    shape = np.broadcast_shapes(xm.shape[:-1], ym.shape[:-1])
    if x.size == 0 or y.size == 0:
        return None, None, shape, n
    xr = np.broadcast_to(xm, shape + (n,)).reshape(-1, n)
    yr = np.broadcast_to(ym, shape + (n,)).reshape(-1, n)
    return xr, yr, shape, n


def _empty(shape_before, axis, complex_=False):
    out = np.empty(shape_before + (0,), dtype=complex if complex_ else float)
    return np.empty(0), np.moveaxis(out, -1, axis)


def welch(x, fs=1.0, window="hann", nperseg=None, noverlap=None, nfft=None,
          detrend="constant", return_onesided=True, scaling="density", axis=-1,
          average="mean"):
    """scipy.signal.welch with scipy's arguments, defaults and return values: ``(f, Pxx)``,
    the estimate having the frequency axis where ``axis`` was. Windows by name or
    ``(name, parameter)``; real input."""
    x = _real(x, "x")
    xm = np.moveaxis(x, axis, -1)
    n = xm.shape[-1]
    if x.size == 0:
        return _empty(xm.shape[:-1], axis)
    s = _settings(n, fs, window, nperseg, noverlap, nfft, detrend, scaling, average,
                  return_onesided)
    rows = xm.reshape(-1, n)
    f, v = _estimate(rows, [(i, i) for i in range(rows.shape[0])], s)
    p = v.real.reshape(xm.shape[:-1] + (f.size,))
    return f, np.moveaxis(p, -1, axis)


def csd(x, y, fs=1.0, window="hann", nperseg=None, noverlap=None, nfft=None,
        detrend="constant", return_onesided=True, scaling="density", axis=-1, average="mean"):
    """scipy.signal.csd: ``(f, Pxy)``, Pxy = conj(X)·Y averaged over segments; ``x`` and
    ``y`` broadcast against each other except along ``axis``, where their lengths must be
    equal."""
    xr, yr, shape, n = _pair_rows(x, y, axis)
    if xr is None:
        return _empty(shape, axis, complex_=True)
    s = _settings(n, fs, window, nperseg, noverlap, nfft, detrend, scaling, average,
                  return_onesided)
    k = xr.shape[0]
    f, v = _estimate(np.vstack([xr, yr]), [(i, k + i) for i in range(k)], s)
    return f, np.moveaxis(v.reshape(shape + (f.size,)), -1, axis)


def coherence(x, y, fs=1.0, window="hann", nperseg=None, noverlap=None, nfft=None,
              detrend="constant", axis=-1):
    """scipy.signal.coherence: ``(f, Cxy)``, Cxy = |Pxy|² / (Pxx Pyy)."""
    xr, yr, shape, n = _pair_rows(x, y, axis)
    if xr is None:
        return _empty(shape, axis)
    s = _settings(n, fs, window, nperseg, noverlap, nfft, detrend, "density", "mean", True)
    k = xr.shape[0]
    pairs = [(i, i) for i in range(2 * k)] + [(i, k + i) for i in range(k)]
    f, v = _estimate(np.vstack([xr, yr]), pairs, s)
    pxx, pyy, pxy = v[:k].real, v[k:2 * k].real, v[2 * k:]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.abs(pxy) ** 2 / (pxx * pyy)
    return f, np.moveaxis(c.reshape(shape + (f.size,)), -1, axis)


def spectral_matrix(trial_or_array, fs: Optional[float] = None,
                    names: Optional[Sequence[str]] = None, window="hann", nperseg: int = 512,
                    noverlap=None, nfft=None, detrend="constant", scaling="density",
                    average="mean"):
    """The tidy spectral table of every channel pair as a pandas DataFrame, with the columns
    ``cobble spectra --stats`` writes: x, y, freq_hz, pxy_re, pxy_im, pxy_abs, pxy_deg,
    coherence, unit, dof, ci_lo, ci_hi (the χ² 95 % interval of the auto-spectra),
    phase_unwrapped_deg, coherence_sig (the 95 % significance level of γ²).

    ``trial_or_array`` is a :class:`Trial`, a log path or manifest entry, or an array of shape
    (channels, samples) in SI units with ``fs`` [Hz] and ``names`` (default ``x0``, ``x1``, …;
    standard names such as ``p_aft`` and ``acc_cg`` give the units)."""
    import pandas as pd

    est = _estimator(window, nperseg, noverlap, nfft, detrend, scaling, average)
    if isinstance(trial_or_array, Trial) and trial_or_array._reference is not None:
        text = _cobble.spectral_table(trial_or_array._reference, est, fs)
    elif isinstance(trial_or_array, Trial):
        t = trial_or_array
        text = _cobble.spectral_table_arrays(t.names, np.ascontiguousarray(t.samples), t.fs, est)
    elif isinstance(trial_or_array, (str, bytes)) or hasattr(trial_or_array, "__fspath__"):
        text = _cobble.spectral_table(str(trial_or_array), est, fs)
    else:
        x = np.atleast_2d(_real(trial_or_array, "array"))
        if fs is None:
            raise InputError("spectral_matrix of an array: give fs (the sample rate, Hz)")
        labels = list(names) if names is not None else [f"x{i}" for i in range(x.shape[0])]
        text = _cobble.spectral_table_arrays(labels, np.ascontiguousarray(x), float(fs), est)
    return pd.DataFrame(json.loads(text))


def _conditions(speed_kn, hs, tp) -> dict:
    """The condition overrides as the native module takes them (None: the craft file's)."""
    as_float = lambda v: None if v is None else float(v)  # noqa: E731
    return {"speed_kn": as_float(speed_kn), "hs": as_float(hs), "tp": as_float(tp)}


class Craft:
    """A craft file (``trials/crafts/*.toml``), loaded and checked as the CLI does.

    ``Craft.load(path)``; ``craft.with_values({"bag.dvc_dpc": 6e-4})`` returns a changed copy
    (checked again); ``craft.toml`` is its text, ``craft.values`` the parsed table."""

    def __init__(self, toml_text: str, source: Optional[str] = None):
        self.toml = toml_text
        self.source = source

    @staticmethod
    def load(path) -> "Craft":
        """Reads and checks a craft file; :class:`InputError` names the key that is wrong."""
        return Craft(_cobble.craft_load(str(path)), str(path))

    def with_values(self, values: dict) -> "Craft":
        """A copy with the parameters ``values`` (key path → number) changed."""
        changes = [(str(k), float(v)) for k, v in values.items()]
        return Craft(_cobble.craft_with_values(self.toml, changes), self.source)

    @property
    def values(self) -> dict:
        """The craft as nested dicts (its TOML parsed)."""
        import tomllib

        return tomllib.loads(self.toml)

    def _source(self) -> str:
        return self.source or "<python craft>"

    def simulate(self, speed_kn: Optional[float] = None, hs: Optional[float] = None,
                 tp: Optional[float] = None, fmin: float = 0.1, fmax: float = 20.0,
                 df: float = 0.01):
        """The model's auto- and cross-spectra of the craft's sensors (``cobble simulate``) at
        the craft file's condition, or the given speed [kn], Hs [m] and Tp [s], on the
        encounter-frequency grid fmin…fmax step df [Hz]: a tidy DataFrame (x, y, freq_hz,
        pxy_re, pxy_im, pxy_abs, pxy_deg, coherence, unit)."""
        import pandas as pd

        text = _cobble.craft_simulate(self.toml, self._source(), _conditions(speed_kn, hs, tp),
                                      (float(fmin), float(fmax), float(df)), False)
        return pd.DataFrame(json.loads(text)).dropna(axis=1, how="all")

    def rao(self, speed_kn: Optional[float] = None, hs: Optional[float] = None,
            tp: Optional[float] = None, fmin: float = 0.1, fmax: float = 20.0,
            df: float = 0.01):
        """The transfer functions per metre of wave amplitude of each sensor (``cobble simulate
        --rao``): a DataFrame (channel, freq_hz, re, im, abs, deg, unit)."""
        import pandas as pd

        text = _cobble.craft_simulate(self.toml, self._source(), _conditions(speed_kn, hs, tp),
                                      (float(fmin), float(fmax), float(df)), True)
        return pd.DataFrame(json.loads(text))

    def modes(self, speed_kn: Optional[float] = None, hs: Optional[float] = None,
              tp: Optional[float] = None, fmax: float = 20.0):
        """The linear roots up to ``fmax`` [Hz] (``cobble modes``): a DataFrame (re, im [1/s],
        f_d_hz, f_n_hz, zeta, the dominant degree of freedom and its energy share)."""
        import pandas as pd

        rows = json.loads(_cobble.craft_modes(self.toml, self._source(),
                                              _conditions(speed_kn, hs, tp), float(fmax)))
        for r in rows:
            r["second"], r["second_share"] = r.pop("second")
        return pd.DataFrame(rows)

    def __repr__(self) -> str:
        return f"Craft({self.values.get('name', self.source)!r})"


class FitResult:
    """What ``cobble fit`` found: ``parameters`` (list of dicts: path, value, std_error, ci95,
    the misfit-aware interval, at_bound, …), ``verdict`` (``ok``, or its concerns),
    ``chi2_per_dof``, ``ok`` (the verdict is ``ok``), ``fitted_craft`` (the craft with the
    estimates, a :class:`Craft`) and ``out`` (the folder with fit.json and the figures)."""

    def __init__(self, result: dict, fitted_path: str, out: str):
        self._result = result
        self.parameters: list = result.get("parameters", [])
        self.verdict = result.get("verdict")
        self.chi2_per_dof = result.get("chi2_per_dof")
        self.out = out
        self.fitted_craft = Craft.load(fitted_path)

    @property
    def ok(self) -> bool:
        """Whether the fit can be trusted (no concern in its verdict)."""
        v = self.verdict
        return isinstance(v, dict) and not v.get("concerns")

    @property
    def values(self) -> dict:
        """The estimates by key path."""
        return {p["path"]: p["value"] for p in self.parameters}

    def to_dict(self) -> dict:
        """The whole result as fit.json has it."""
        return dict(self._result)

    def __repr__(self) -> str:
        state = "ok" if self.ok else "unreliable"
        return f"FitResult({state}, {self.values}, chi2/dof {self.chi2_per_dof})"


def _run_options(fs=None, group=None, gaps=None, exclude=None, rename=None, nperseg=None,
                 segment_s=None, noverlap=None, window=None) -> dict:
    """The read and estimator options as the native module takes them (every key present)."""
    return dict(
        fs=None if fs is None else float(fs),
        group=None if group is None else str(group),
        gaps=None if gaps is None else str(gaps),
        exclude=None if exclude is None else [str(e) for e in exclude],
        rename=None if rename is None else {str(k): str(v) for k, v in dict(rename).items()},
        nperseg=None if nperseg is None else int(nperseg),
        segment_s=None if segment_s is None else float(segment_s),
        noverlap=None if noverlap is None else int(noverlap),
        window=None if window is None else _window_name(window),
    )


def fit(trials, craft, out, free: Optional[Sequence[str]] = None, objective: str = "rtf",
        band=(0.5, 12.0), starts: int = 3, speed_kn: Optional[float] = None,
        hs: Optional[float] = None, tp: Optional[float] = None, sea: str = "estimate",
        validate: Sequence = (), *, fs: Optional[float] = None, group: Optional[str] = None,
        gaps: Optional[str] = None, exclude=None, rename=None, nperseg: Optional[int] = None,
        segment_s: Optional[float] = None, noverlap: Optional[int] = None,
        window=None) -> FitResult:
    """Calibrates the craft model to trials, as ``cobble fit`` (same defaults): ``trials`` a
    log path or manifest entry or a list of them (a joint fit), ``craft`` a craft file path or a
    :class:`Craft`, ``out`` the output folder (fitted.toml, fit.json, figures), ``free`` the key
    paths to fit (default: those of the craft's seal type). The logs are read as
    :func:`read_trial` reads them (``fs``, ``group``, ``gaps``, ``exclude``, ``rename``), and
    their spectra estimated with ``nperseg`` or ``segment_s`` (seconds), ``noverlap`` and
    ``window`` (default: Hann, 512 samples, half overlap), as the CLI's flags. A fit whose
    verdict is not ``ok`` still returns; check ``result.ok``."""
    import os
    import tempfile

    if isinstance(trials, (str, bytes)) or hasattr(trials, "__fspath__"):
        trials = [trials]
    tmp = None
    if isinstance(craft, Craft):
        tmp = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
        tmp.write(craft.toml)
        tmp.close()
        craft_path = tmp.name
    else:
        craft_path = str(craft)
    try:
        text, fitted = _cobble.fit([str(t) for t in trials], craft_path, str(out),
                                   list(free or []), objective, (float(band[0]), float(band[1])),
                                   int(starts), speed_kn, hs, tp, sea,
                                   [str(v) for v in validate],
                                   _run_options(fs, group, gaps, exclude, rename, nperseg,
                                                segment_s, noverlap, window))
    finally:
        if tmp is not None:
            os.unlink(tmp.name)
    return FitResult(json.loads(text), fitted, str(out))


def report(
    manifest,
    out,
    fit: bool = False,
    jobs: int = 0,
    *,
    craft=None,
    free: Optional[Sequence[str]] = None,
    shard: Optional[str] = None,
    trials: Optional[Sequence[int]] = None,
    exclude=None,
    rename=None,
    nperseg: Optional[int] = None,
    segment_s: Optional[float] = None,
    noverlap: Optional[int] = None,
    window=None,
) -> dict:
    """``cobble report``: every trial of the manifest analysed into the folder ``out``
    (index.html, summary.csv/parquet, the ``summary/`` dataset partitioned by craft,
    report.json, pages); ``fit`` calibrates each trial with a craft file (``craft`` for every
    trial and ``free`` as the CLI's ``--craft`` and ``--free``). ``shard="K/N"`` or ``trials``
    (0-based manifest indices) make a partial report of those trials only, to be joined by
    :func:`merge_reports`. ``exclude`` and ``rename`` apply to every trial after the
    manifest's own, and ``nperseg`` or ``segment_s``, ``noverlap`` and ``window`` choose the
    estimator of every spectrum, as the CLI's flags. Returns ``trials``, ``failed`` and
    ``unreliable`` (lists of (name, reason)); a failed trial does not stop the batch."""
    n, failed, unreliable = _cobble.report(
        str(manifest),
        str(out),
        bool(fit),
        int(jobs),
        None if craft is None else str(craft),
        None if free is None else [str(f) for f in free],
        None if shard is None else str(shard),
        None if trials is None else [int(i) for i in trials],
        False,
        _run_options(exclude=exclude, rename=rename, nperseg=nperseg, segment_s=segment_s,
                     noverlap=noverlap, window=window),
    )
    return _report_result(n, failed, unreliable, out)


def _report_result(n, failed, unreliable, out) -> dict:
    return {"trials": n, "failed": failed, "unreliable": unreliable, "out": str(out)}


def merge_reports(parts: Sequence, out, jobs: int = 0, lost: Sequence = ()) -> dict:
    """``cobble report --merge``: one report in ``out`` from the partial reports in the
    folders ``parts`` (made by :func:`report` with ``shard`` or ``trials``), equal to the report
    of the whole manifest. Every trial must be in exactly one part, except those in ``lost``
    ((manifest index, reason) pairs: trials whose task failed), which are recorded as failed.
    Returns what :func:`report` returns."""
    n, failed, unreliable = _cobble.merge_reports(
        [str(p) for p in parts], str(out), int(jobs), [(int(i), str(w)) for i, w in lost]
    )
    return _report_result(n, failed, unreliable, out)


def manifest_trials(manifest) -> list:
    """The names of the manifest's trials in order (the manifest validated as ``report``
    does; a bad manifest raises :class:`InputError`)."""
    return _cobble.manifest_trials(str(manifest))
