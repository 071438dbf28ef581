"""Type stubs of the native module (python/src/lib.rs); the public API is `cobble`."""
from typing import Optional, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

class InputError(Exception): ...
class InternalError(Exception): ...

class _Estimator(TypedDict):
    window: str
    nperseg: int
    noverlap: Optional[int]
    nfft: Optional[int]
    detrend: str
    scaling: str
    average: str

def welch_pairs(
    x: npt.NDArray[np.float64], fs: float, estimator: _Estimator, pairs: list[tuple[int, int]],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.complex128], int]: ...
def read_trial(
    reference: str, fs: Optional[float] = None, group: Optional[str] = None,
    gaps: Optional[str] = None,
) -> tuple[str, npt.NDArray[np.float64]]: ...
def spectral_table(reference: str, estimator: _Estimator, fs: Optional[float] = None) -> str: ...
def spectral_table_arrays(
    names: list[str], x: npt.NDArray[np.float64], fs: float, estimator: _Estimator,
) -> str: ...
def craft_load(path: str) -> str: ...
def craft_with_values(toml: str, values: list[tuple[str, float]]) -> str: ...
class _Conditions(TypedDict):
    speed_kn: Optional[float]
    hs: Optional[float]
    tp: Optional[float]

def craft_simulate(
    toml: str, source: str, conditions: _Conditions, grid: tuple[float, float, float], rao: bool,
) -> str: ...
def craft_modes(toml: str, source: str, conditions: _Conditions, fmax: float) -> str: ...
def fit(
    trials: list[str], craft: str, out: str, free: list[str], objective: str,
    band: tuple[float, float], starts: int, speed_kn: Optional[float], hs: Optional[float],
    tp: Optional[float], sea: str, validate: list[str],
) -> tuple[str, str]: ...
def report(
    manifest: str, out: str, fit: bool, jobs: int, craft: Optional[str] = None,
    free: Optional[list[str]] = None, shard: Optional[str] = None,
    trials: Optional[list[int]] = None, quiet: bool = False,
) -> tuple[int, list[tuple[str, str]], list[tuple[str, str]]]: ...
def merge_reports(
    parts: list[str], out: str, jobs: int, lost: list[tuple[int, str]],
) -> tuple[int, list[tuple[str, str]], list[tuple[str, str]]]: ...
def manifest_trials(manifest: str) -> list[str]: ...
