"""Reports beyond one process: ``cobble.dask.analyse`` on a ``LocalCluster`` with 2 workers,
report shards merged from Python, and one ``cobble report`` give the same summary rows for the
bundled manifest; a worker killed mid-run loses and duplicates no trial; a failing trial is a
failed row, not an error; the summary's Parquet dataset partitioned by craft reads back as the
summary in pyarrow and polars.

Run from the repository root: ``python -m pytest python/tests``.
"""
import glob
import logging
import os
import signal
import threading
import time
import tomllib

import numpy as np
import pandas as pd
import polars as pl
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest
from distributed import Client, LocalCluster

import cobble
import cobble.dask

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
MANIFEST = os.path.abspath(os.path.join(ROOT, "trials", "trials.toml"))
N_TRIALS = len(tomllib.load(open(MANIFEST, "rb"))["trial"])


def new_cluster():
    return LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.CRITICAL,
    )


@pytest.fixture(scope="module")
def client():
    with new_cluster() as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    """One ``cobble report`` of the bundled manifest."""
    out = tmp_path_factory.mktemp("single") / "report"
    r = cobble.report(MANIFEST, out, jobs=2)
    assert r["trials"] == N_TRIALS
    return out


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def assert_same_summary(out, reference):
    """The same summary rows: the CSV byte for byte and the Parquet table equal."""
    assert read_bytes(os.path.join(out, "summary.csv")) == read_bytes(
        os.path.join(reference, "summary.csv")
    )
    a = pq.read_table(os.path.join(out, "summary.parquet"))
    b = pq.read_table(os.path.join(reference, "summary.parquet"))
    assert a.equals(b)
    names = a.column("trial").to_pylist()
    assert len(names) == len(set(names)) == N_TRIALS


def test_dask_shards_and_one_report_give_the_same_summary(client, single, tmp_path):
    r = cobble.dask.analyse(MANIFEST, client, tmp_path / "dask")
    assert (r["trials"], r["failed"], r["lost"]) == (N_TRIALS, [], [])
    assert_same_summary(tmp_path / "dask", single)
    # every trial's page, as in the single report
    for name in pq.read_table(os.path.join(single, "summary.parquet")).column("trial").to_pylist():
        assert os.path.isfile(tmp_path / "dask" / name / "index.html"), name

    parts = []
    for k in (1, 2, 3):
        part = tmp_path / f"part{k}"
        cobble.report(MANIFEST, part, jobs=1, shard=f"{k}/3")
        parts.append(part)
    merged = cobble.merge_reports(parts[::-1], tmp_path / "merged")
    assert merged["trials"] == N_TRIALS
    assert_same_summary(tmp_path / "merged", single)

    # the dataset partitioned by craft is the summary, read by pyarrow and by polars
    reference = pq.read_table(os.path.join(single, "summary.parquet")).to_pandas()
    reference = reference.sort_values("trial").reset_index(drop=True)
    for table in (
        ds.dataset(r["dataset"], format="parquet", partitioning="hive").to_table().to_pandas(),
        pl.read_parquet(os.path.join(r["dataset"], "**", "*.parquet"), hive_partitioning=True)
        .to_pandas(),
    ):
        table["craft"] = table["craft"].astype(object).where(table["craft"].notna(), None)
        table = table[list(reference.columns)].sort_values("trial").reset_index(drop=True)
        assert list(table["trial"]) == list(reference["trial"])
        assert list(table["craft"]) == list(reference["craft"])
        for col in reference.columns:
            if reference[col].dtype.kind == "f":
                np.testing.assert_array_equal(table[col].to_numpy(float), reference[col])
    crafts = set(reference["craft"])
    assert {"ses35_bag", "ses35_panel"} <= crafts
    assert sorted(os.listdir(r["dataset"])) == sorted(f"craft={c}" for c in crafts)


def test_a_killed_worker_loses_and_duplicates_no_trial(single, tmp_path):
    work = tmp_path / "work"
    with new_cluster() as cluster, Client(cluster) as c:
        before = c.run(os.getpid)
        victim = sorted(before.values())[0]
        killed = {}

        def kill_mid_run():
            # as soon as the first part is written, while the other tasks wait or run
            deadline = time.time() + 300
            while time.time() < deadline:
                done = glob.glob(os.path.join(work, "part-*", "part.cbor"))
                if done:
                    killed["parts_done"] = len(done)
                    os.kill(victim, signal.SIGKILL)
                    return
                time.sleep(0.02)

        killer = threading.Thread(target=kill_mid_run)
        killer.start()
        r = cobble.dask.analyse(MANIFEST, c, tmp_path / "out", work_dir=work)
        killer.join()
        assert killed, "the worker was not killed"
        assert killed["parts_done"] < N_TRIALS, "killed after the run"
        # the nanny replaced the killed worker; the scheduler ran its tasks again
        deadline = time.time() + 60
        while len(c.scheduler_info()["workers"]) < 2 and time.time() < deadline:
            time.sleep(0.1)
        assert victim not in c.run(os.getpid).values()
    assert (r["trials"], r["failed"], r["lost"]) == (N_TRIALS, [], [])
    assert_same_summary(tmp_path / "out", single)


def write_manifest(path, entries):
    lines = ["[defaults]", "prefilter = { order = 4, cutoff_hz = 40.0 }", ""]
    for name, log in entries:
        lines += ["[[trial]]", f'name = "{name}"', f'path = "{log}"', ""]
    path.write_text("\n".join(lines))
    return path


def test_a_failing_trial_is_a_failed_row_not_an_error(client, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,p_aft\n0.00,1\n0.01,x\n")
    logs = os.path.abspath(os.path.join(ROOT, "trials", "logs"))
    m = write_manifest(
        tmp_path / "m.toml",
        [
            ("bag_45kn", os.path.join(logs, "bag_45kn.parquet")),
            ("broken", bad),
            ("panel_45kn", os.path.join(logs, "panel_45kn.parquet")),
        ],
    )
    r = cobble.dask.analyse(m, client, tmp_path / "out")
    assert r["trials"] == 3 and r["lost"] == []
    assert [f[0] for f in r["failed"]] == ["broken"]
    assert "line 3" in r["failed"][0][1] and "p_aft" in r["failed"][0][1]
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert list(summary["trial"]) == ["bag_45kn", "broken", "panel_45kn"]
    assert list(summary["status"]) == ["ok", "failed", "ok"]

    # trials whose task failed outside cobble are failed rows with the reason
    cobble.report(m, tmp_path / "p1", shard="1/2")
    merged = cobble.merge_reports(
        [tmp_path / "p1"], tmp_path / "merged", lost=[(1, "its Dask task failed: KilledWorker")]
    )
    assert merged["failed"] == [
        ("broken", "its Dask task failed: KilledWorker")
    ]
    with pytest.raises(cobble.InputError, match="in no part: broken"):
        cobble.merge_reports([tmp_path / "p1"], tmp_path / "merged2")
    with pytest.raises(cobble.InputError, match="expected K/N"):
        cobble.report(m, tmp_path / "p9", shard="3/2")
