#!/usr/bin/env python3
"""Makes trials/demo_two_mode.csv: a signal-processing demonstration log, NOT a model run.

Two lightly damped resonances driven by independent random inputs stand in for the two
features of the thesis spectra: a 2 Hz mode that moves every sensor in phase (heave/uniform
pressure) and a 5 Hz mode whose pressures fore and aft are 180 degrees apart with a node at
mid-cushion and whose accelerations are strong at bow and stern and weak at the CG (first
acoustic mode with pitch). Sensor noise makes the coherence drop between the peaks.
The model-based synthetic trials of `cobble synth` replace it as the bundled set.

    pip install numpy==2.3.5 scipy==1.17.1 && python3 trials/make_demo.py
"""
import os
import numpy as np
import scipy.signal as sig

fs, dur = 100.0, 120.0
n = int(fs * dur)
rng = np.random.default_rng(1993)


def resonance(f0, zeta, x):
    w0 = 2 * np.pi * f0
    b, a = sig.bilinear([w0 * w0], [1.0, 2 * zeta * w0, w0 * w0], fs=fs)
    return sig.lfilter(b, a, x)


heave = resonance(2.0, 0.15, rng.standard_normal(n))
mode1 = resonance(5.0, 0.08, rng.standard_normal(n))
heave /= heave.std()
mode1 /= mode1.std()
noise = lambda s: s * rng.standard_normal(n)
ch = {
    "acc_bow [m/s^2]": 0.4 * heave + 0.9 * mode1 + noise(0.05),
    "acc_cg [m/s^2]": 0.4 * heave + 0.1 * mode1 + noise(0.05),
    "acc_stern [m/s^2]": 0.4 * heave - 0.8 * mode1 + noise(0.05),
    "p_fwd [mmWc]": 40.0 * heave - 55.0 * mode1 + noise(4.0),
    "p_mid [mmWc]": 40.0 * heave + 6.0 * mode1 + noise(4.0),
    "p_aft [mmWc]": 40.0 * heave + 60.0 * mode1 + noise(4.0),
    "p_bag [mmWc]": 52.0 * heave + 78.0 * mode1 + noise(5.0),
}
out = os.path.join(os.path.dirname(__file__), "demo_two_mode.csv")
with open(out, "w") as f:
    f.write("# name: demo_two_mode\n")
    f.write("# notes: two-resonance demonstration log made by trials/make_demo.py, not a model run\n")
    f.write("# x_m: acc_bow=14, acc_cg=0, acc_stern=-14, p_fwd=12, p_mid=0, p_aft=-12\n")
    f.write("# prefilter: order=4, cutoff_hz=40\n")
    f.write(",".join(["time_s"] + list(ch)) + "\n")
    cols = list(ch.values())
    for i in range(n):
        f.write(f"{i / fs:.2f}," + ",".join(f"{c[i]:.5g}" for c in cols) + "\n")
print("wrote", out)
