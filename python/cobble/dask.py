"""Batch reports on a Dask cluster: ``cobble.dask.analyse(manifest, client, out)``.

The trials of a manifest are mapped over the cluster's workers in tasks of a few trials each;
every task makes a partial report of its trials (the same Rust code as ``cobble report
--shard``) in a work folder, and the client merges the parts into one report in ``out``: the
same summary rows as a single ``cobble report`` of the manifest, the per-trial pages, and the
summary as a Parquet dataset partitioned by craft (``out/summary/craft=<name>/``, read by
DuckDB, Spark, polars and pyarrow as one table with ``craft`` restored from the folder names).

Fault tolerance is Dask's: a task whose worker dies is run again elsewhere (up to the
scheduler's ``allowed-failures``); a task always writes its part into the same folder, replacing
any earlier attempt as a whole, so a retried trial is neither lost nor counted twice. A trial
that fails in cobble (a bad log) is a failed row, as in the CLI; a task that fails outside
cobble (its retries exhausted) makes its trials failed rows with Dask's reason.

The work folder must be on a file system that every worker and the client see (the same
machine for a ``LocalCluster``; a shared one such as NFS or Lustre for a multi-node cluster),
and the manifest, its logs and craft files at the same paths everywhere.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import uuid
from typing import Optional, Sequence

from . import _cobble, merge_reports

__all__ = ["analyse"]


def _part(manifest: str, indices: list, folder: str, fit: bool, craft, free) -> str:
    """One task, on a worker: the partial report of the trials ``indices`` in ``folder``."""
    from cobble import _cobble as worker_cobble

    worker_cobble.report(manifest, folder, fit, 1, craft, free, None, list(indices), True)
    return folder


def analyse(
    manifest,
    client,
    out,
    *,
    fit: bool = False,
    craft=None,
    free: Optional[Sequence[str]] = None,
    work_dir=None,
    trials_per_task: int = 1,
    jobs: int = 0,
) -> dict:
    """The report of every trial of ``manifest`` computed on the Dask cluster of ``client``
    (a ``distributed.Client``) and written to the folder ``out`` (replaced as a whole, as
    ``cobble report --out``).

    ``fit``, ``craft`` and ``free`` are the CLI's ``--fit``, ``--craft`` and ``--free``.
    ``work_dir`` holds the partial reports (default: a temporary folder beside ``out``, removed
    at the end; give one on a shared file system for a multi-node cluster).
    ``trials_per_task`` trades scheduling overhead against the work a lost worker takes with it.
    ``jobs`` is the parallelism of the client's merge (the leave-one-out predictions of a
    calibrated report; 0: one per core).

    Returns ``trials``, ``failed`` and ``unreliable`` as :func:`cobble.report` does, ``lost``
    (the names of trials whose task failed outside cobble) and ``dataset`` (the partitioned
    summary's folder).
    """
    if trials_per_task < 1:
        raise ValueError(f"trials_per_task must be at least 1, got {trials_per_task}")
    manifest = os.path.abspath(os.fspath(manifest))
    out = os.path.abspath(os.fspath(out))
    names = _cobble.manifest_trials(manifest)
    craft = None if craft is None else os.path.abspath(os.fspath(craft))
    free = None if free is None else [str(f) for f in free]
    own_work = work_dir is None
    if own_work:
        work = tempfile.mkdtemp(prefix=".cobble-dask-", dir=os.path.dirname(out) or ".")
    else:
        work = os.path.abspath(os.fspath(work_dir))
        os.makedirs(work, exist_ok=True)
    run = uuid.uuid4().hex[:12]
    chunks = [
        list(range(i, min(i + trials_per_task, len(names))))
        for i in range(0, len(names), trials_per_task)
    ]
    try:
        futures = [
            client.submit(
                _part,
                manifest,
                chunk,
                os.path.join(work, f"part-{chunk[0]:06d}"),
                bool(fit),
                craft,
                free,
                key=f"cobble-report-{run}-{chunk[0]:06d}",
                pure=False,
            )
            for chunk in chunks
        ]
        parts, lost, first_error = [], [], None
        for future, chunk in zip(futures, chunks):
            try:
                parts.append(future.result())
            except Exception as e:  # the task failed outside cobble's per-trial handling
                first_error = first_error or e
                why = f"its Dask task failed: {type(e).__name__}: {e}"
                lost.extend((i, why) for i in chunk)
        if not parts and first_error is not None:
            raise first_error
        result = merge_reports(parts, out, jobs=jobs, lost=lost)
    finally:
        if own_work:
            shutil.rmtree(work, ignore_errors=True)
    result["lost"] = [names[i] for i, _ in lost]
    result["dataset"] = os.path.join(out, "summary")
    return result
