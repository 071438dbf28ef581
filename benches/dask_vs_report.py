#!/usr/bin/env python3
"""A batch report three ways over the 200-trial synthetic set of benches/report.sh (7 channels,
120 s at 100 Hz each; made there on first use), on the same machine:

- ``cobble report MANIFEST --jobs 2`` (the reference);
- ``cobble.dask.analyse`` on a ``LocalCluster`` of 2 worker processes with 1 thread each
  (the cluster's start-up timed apart; target: within 1.5x of the reference);
- ``cobble report --shard K/2`` twice at once (two array jobs) then ``--merge``.

All three summaries are checked equal (summary.csv byte for byte) before the times are printed.
Needs: the package built (`pip install ./python`), dask[distributed], GNU time not needed.
Usage: python3 benches/dask_vs_report.py [N_TRIALS]   (default 200)
"""
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
COBBLE = os.path.join(ROOT, "target", "release", "cobble")


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    work = os.path.join(os.environ.get("TMPDIR", "/tmp"), "cobble-report-bench")
    manifest = os.path.join(work, f"trials_{n}.toml")
    if not os.path.isfile(manifest):
        subprocess.run([os.path.join(ROOT, "benches", "report.sh"), str(n)], check=True)
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)

    import cobble.dask
    from distributed import Client, LocalCluster

    out = tempfile.mkdtemp(prefix="cobble-dask-bench-")
    try:
        cli = os.path.join(out, "cli")
        _, t_cli = timed(
            lambda: subprocess.run(
                [COBBLE, "report", manifest, "--out", cli, "--jobs", "2"],
                check=True,
                stderr=subprocess.DEVNULL,
            )
        )
        (cluster, client), t_start = timed(
            lambda: (
                lambda c: (c, Client(c))
            )(
                LocalCluster(
                    n_workers=2,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.CRITICAL,
                )
            )
        )
        dask_out = os.path.join(out, "dask")
        r, t_dask = timed(lambda: cobble.dask.analyse(manifest, client, dask_out))
        client.close()
        cluster.close()
        assert r["trials"] == n and not r["lost"], r

        def sharded():
            parts = [os.path.join(out, f"part{k}") for k in (1, 2)]
            jobs = [
                subprocess.Popen(
                    [COBBLE, "report", manifest, "--out", p, "--shard", f"{k}/2", "--jobs", "1"],
                    stderr=subprocess.DEVNULL,
                )
                for k, p in zip((1, 2), parts)
            ]
            assert all(j.wait() == 0 for j in jobs)
            subprocess.run(
                [COBBLE, "report", "--merge", *parts, "--out", os.path.join(out, "merged")],
                check=True,
                stderr=subprocess.DEVNULL,
            )

        _, t_shard = timed(sharded)
        ref = open(os.path.join(cli, "summary.csv"), "rb").read()
        for other in ("dask", "merged"):
            assert open(os.path.join(out, other, "summary.csv"), "rb").read() == ref, other
        print(f"{n} trials (7 channels, 120 s at 100 Hz), 2 workers; summaries equal")
        print(f"  cobble report --jobs 2         {t_cli:7.1f} s")
        print(
            f"  cobble.dask.analyse            {t_dask:7.1f} s  ({t_dask / t_cli:.2f}x; "
            f"LocalCluster start-up {t_start:.1f} s more)"
        )
        print(f"  --shard 1/2 + 2/2, then merge  {t_shard:7.1f} s  ({t_shard / t_cli:.2f}x)")
    finally:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
