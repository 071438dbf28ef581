#!/usr/bin/env python3
"""The reference job for benches/vs_scipy.sh: read a Parquet trial with pyarrow, compute every
auto/cross spectrum and coherence with scipy.signal (welch, csd, coherence per pair; nperseg
512, 50 % overlap, Hann), write the tidy CSV cobble writes. Usage: vs_scipy.py IN.parquet OUT.csv
"""
import sys
import numpy as np
import pyarrow.parquet as pq
import scipy.signal as sig

src, out = sys.argv[1], sys.argv[2]
table = pq.read_table(src)
names = [n for n in table.column_names if n != "time_s"]
t = table.column("time_s").to_numpy()
fs = (len(t) - 1) / (t[-1] - t[0])
x = {n.split(" [")[0]: table.column(n).to_numpy() for n in names}
del table
ch = list(x)
kw = dict(fs=fs, window="hann", nperseg=512, noverlap=256)
with open(out, "w") as f:
    f.write("x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit\n")
    for i, a in enumerate(ch):
        for b in ch[i:]:
            if a == b:
                freq, p = sig.welch(x[a], **kw)
                g = np.ones_like(p)
            else:
                freq, p = sig.csd(x[a], x[b], **kw)
                _, g = sig.coherence(x[a], x[b], **kw)
            for k in range(len(freq)):
                v = complex(p[k])
                f.write(f"{a},{b},{freq[k]},{v.real:e},{v.imag:e},{abs(v):e},"
                        f"{np.degrees(np.angle(v))},{g[k]},Pa^2/Hz\n")
