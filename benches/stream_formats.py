#!/usr/bin/env python3
"""Constant memory in every format: writes 7-channel logs of 1 h and HOURS h (100 Hz) with the
real clients -- TDMS with nptdms (segments of 2^16 samples), MDF4 with asammdf (4.11, deflated
data blocks), MCAP with the Python mcap writer (one samples topic, zstd chunks) -- and times
`cobble info` and `cobble spectra` on each: wall time, peak RSS and the RSS ratio HOURS h / 1 h
(target: within 1.2 x, as benches/stream_memory.sh asks of Parquet).

Needs: the packages of tests/fixtures/requirements.txt, GNU time, a release build
(`cargo build --release`), about 1.5 GB of disk for HOURS = 10.
Usage: python3 benches/stream_formats.py [HOURS]   (default 10)
"""
import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
WORK = os.path.join(os.environ.get("TMPDIR", "/tmp"), "cobble-formats")
COBBLE = os.path.join(ROOT, "target", "release", "cobble")
FS = 100.0
NAMES = ["acc_bow", "acc_cg", "acc_stern", "p_fwd", "p_mid", "p_aft", "p_bag"]
UNITS = {"acc_bow": "m/s^2", "acc_cg": "m/s^2", "acc_stern": "m/s^2", "p_fwd": "Pa", "p_mid": "Pa",
         "p_aft": "Pa", "p_bag": "Pa"}
PIECE = 1 << 16


def pieces(hours):
    """Yields (start, block of shape (7, m)) over the log, the same noise for every format."""
    n = int(hours * 3600 * FS)
    rng = np.random.default_rng(1)
    for start in range(0, n, PIECE):
        m = min(PIECE, n - start)
        yield start, rng.standard_normal((len(NAMES), m))


def write_tdms(path, hours):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter
    with TdmsWriter(path) as w:
        for start, block in pieces(hours):
            objs = []
            if start == 0:
                objs = [RootObject(), GroupObject("Trial")]
            for name, v in zip(NAMES, block):
                props = {"unit_string": UNITS[name], "wf_increment": 1 / FS} if start == 0 else {}
                objs.append(ChannelObject("Trial", name, v, props))
            w.write_segment(objs)


def write_mdf(path, hours):
    from asammdf import MDF, Signal
    mdf = MDF(version="4.11")
    first = True
    for start, block in pieces(hours):
        t = (start + np.arange(block.shape[1])) / FS
        sigs = [Signal(v, t, name=n, unit=UNITS[n]) for n, v in zip(NAMES, block)]
        if first:
            mdf.append(sigs, acq_name="Trial")
            first = False
        else:
            mdf.extend(0, [(t, None)] + [(v, None) for v in block])
    mdf.save(path, overwrite=True, compression=1)
    mdf.close()


def write_mcap(path, hours):
    from mcap.writer import CompressionType, IndexType, Writer
    with open(path, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD, chunk_size=1 << 20,
                   index_types=IndexType.CHUNK | IndexType.METADATA)
        w.start(profile="", library="cobble-bench")
        sid = w.register_schema(name="TrialSamples", encoding="jsonschema", data=b'{"type":"object"}')
        cid = w.register_channel(topic="/trial/samples", message_encoding="json", schema_id=sid)
        for start, block in pieces(hours):
            for j in range(block.shape[1]):
                i = start + j
                ns = int(round(i / FS * 1e9))
                msg = {"t": i / FS, **{n: float(v) for n, v in zip(NAMES, block[:, j])}}
                w.add_message(cid, log_time=ns, publish_time=ns, sequence=i,
                              data=json.dumps(msg).encode())
        w.add_metadata("channels", {f"{n}.unit": u for n, u in UNITS.items()})
        w.finish()


def measure(args):
    """(wall s, peak RSS MB) of one run."""
    timing = os.path.join(WORK, "time.txt")
    subprocess.run(["/usr/bin/time", "-f", "%e %M", "-o", timing] + args, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall, kb = open(timing).read().split()[-2:]
    return float(wall), float(kb) / 1024


def main():
    hours = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    os.makedirs(WORK, exist_ok=True)
    writers = {"tdms": write_tdms, "mf4": write_mdf, "mcap": write_mcap}
    for ext, write in writers.items():
        runs = {}
        for h in (1.0, hours):
            log = os.path.join(WORK, f"trial_{h:g}h.{ext}")
            if not os.path.exists(log):
                write(log, h)
            runs[h] = {
                "info": measure([COBBLE, "info", log]),
                "spectra": measure([COBBLE, "spectra", log, "--out",
                                    os.path.join(WORK, f"spectra_{ext}_{h:g}.csv")]),
            }
        for cmd in ("info", "spectra"):
            (w1, m1), (wn, mn) = runs[1.0][cmd], runs[hours][cmd]
            print(f"{ext:5s} {cmd:8s} 1 h {w1:6.2f} s {m1:5.1f} MB | {hours:g} h {wn:6.2f} s "
                  f"{mn:5.1f} MB | RSS ratio {mn / m1:.2f} (target <= 1.2) | "
                  f"s per hour {(wn - w1) / (hours - 1):.3f}")


if __name__ == "__main__":
    main()
