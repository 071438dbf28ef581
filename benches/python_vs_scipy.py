#!/usr/bin/env python3
"""cobble's Python functions against scipy.signal in the same process, on a 7-channel array
already in memory (HOURS h at 100 Hz, Hann segments of 512 samples):

- the whole cross-spectral matrix: ``cobble.spectral_matrix(x, fs, names)`` (every pair, with
  coherence and the confidence intervals) against scipy's ``welch`` of each channel plus
  ``csd`` and ``coherence`` of each of the 21 pairs (target: >= 20x faster);
- ``cobble.welch(x)`` against ``scipy.signal.welch(x)`` on the 2-D array.

The two are checked to agree (1e-9) before the times are printed.
Needs: the package built (`pip install ./python`), numpy, scipy, pandas.
Usage: python3 benches/python_vs_scipy.py [HOURS]   (default 10)
"""
import itertools
import sys
import time

import numpy as np
import scipy.signal as ss

import cobble

NAMES = ["acc_bow", "acc_cg", "acc_stern", "p_fwd", "p_mid", "p_aft", "p_bag"]
FS = 100.0
NPERSEG = 512


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    hours = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    n = int(hours * 3600 * FS)
    rng = np.random.default_rng(1)
    x = rng.standard_normal((len(NAMES), n))
    x[3:] += 0.5 * x[0]  # some coherence between the pressures and the bow accelerometer

    table, t_cobble = timed(lambda: cobble.spectral_matrix(x, fs=FS, names=NAMES, nperseg=NPERSEG))

    def scipy_matrix():
        out = {}
        for i in range(len(NAMES)):
            out[(i, i)] = ss.welch(x[i], fs=FS, nperseg=NPERSEG)[1]
        for i, j in itertools.combinations(range(len(NAMES)), 2):
            out[(i, j)] = (ss.csd(x[i], x[j], fs=FS, nperseg=NPERSEG)[1],
                           ss.coherence(x[i], x[j], fs=FS, nperseg=NPERSEG)[1])
        return out

    ref, t_scipy = timed(scipy_matrix)
    # the same numbers
    for (i, j), v in ref.items():
        rows = table[(table.x == NAMES[i]) & (table.y == NAMES[j])]
        if i == j:
            assert np.allclose(rows.pxy_re.to_numpy(), v, rtol=1e-9, atol=0), NAMES[i]
        else:
            pxy, coh = v
            got = rows.pxy_re.to_numpy() + 1j * rows.pxy_im.to_numpy()
            assert np.max(np.abs(got - pxy)) <= 1e-9 * np.max(np.abs(pxy)), (i, j)
            assert np.max(np.abs(rows.coherence.to_numpy() - coh)) <= 1e-9, (i, j)

    (f, p), t_cw = timed(lambda: cobble.welch(x, fs=FS, nperseg=NPERSEG))
    (g, q), t_sw = timed(lambda: ss.welch(x, fs=FS, nperseg=NPERSEG))
    assert np.max(np.abs(p - q)) <= 1e-9 * np.max(q)

    print(f"{len(NAMES)} channels x {hours:g} h at {FS:g} Hz ({x.nbytes / 1e6:.0f} MB in memory)")
    print(f"cross-spectral matrix: cobble.spectral_matrix {t_cobble:7.2f} s | scipy welch+csd+"
          f"coherence per pair {t_scipy:7.2f} s | {t_scipy / t_cobble:5.1f}x (target >= 20x)")
    print(f"auto-spectra (2-D):    cobble.welch           {t_cw:7.2f} s | scipy.signal.welch"
          f"              {t_sw:7.2f} s | {t_sw / t_cw:5.1f}x")


if __name__ == "__main__":
    main()
