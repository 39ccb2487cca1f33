"""Parameter sweeps on Dask: certify / synthesize / simulate / Monte Carlo over many scenarios.

``python -m lagproof sweep SPEC.toml --out DIR [--scheduler tcp://HOST:PORT] [--workers K]``

:func:`run_sweep` runs (or resumes) a sweep and returns a :class:`SweepOutcome`.  The parts
it is made of, each in a module of its own (and re-exported here):

:mod:`lagproof.sweep_spec`
    The spec TOML (format, task parameters and defaults), validated and expanded into its
    tasks: :class:`SweepSpec`, :func:`expand`, :func:`load_spec`, :func:`task_key`.
:mod:`lagproof.sweep_tasks`
    One task on a worker: :func:`run_task` (certify, synthesize, simulate, montecarlo),
    :func:`scaled_gains`.
:mod:`lagproof.sweep_store`
    The results table (:data:`RESULT_COLUMNS`: each column's type, unit and meaning) and
    resume: :func:`read_results`, :class:`SweepResumeError`.
:mod:`lagproof.scheduler`
    The ``--scheduler`` probe: :func:`probe_scheduler`, :class:`SchedulerError`.

Each task is keyed by a hash of its inputs (the base scenario's content included).
Results are written incrementally -- ``DIR/parts/part-*.parquet``, one file per batch of
finished tasks, each written atomically -- and consolidated into ``DIR/results.parquet``
(one row per task: inputs, outputs, timings, worker, package version, or the error of a
failed task, in typed columns; each column's unit and meaning, the spec's name and hash and
the versions of lagproof, numpy, pyarrow and dask are in the schema metadata).  Rerunning
with the same ``DIR`` skips every task that already has a row (finished or failed), so an
interrupted sweep resumes and never duplicates a task; a results file of the previous
format (JSON columns) is read and converted (:func:`read_results`).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from lagproof.scheduler import SchedulerError as SchedulerError
from lagproof.scheduler import probe_scheduler
from lagproof.sweep_spec import (
    GRAPHS,
    PARAMETERS,
    TASKS,
    SweepSpec,
    expand,
    load_spec,
    spec_from_dict,
    task_key,
)
from lagproof.sweep_store import (
    OWNED,
    RESULT_COLUMNS,
    SweepResumeError,
    _check_marker,
    _check_parts,
    _row,
    _write_table,
    read_results,
    reverified,
    spec_digest,
)
from lagproof.sweep_tasks import _version, run_task, scaled_gains, utc_now

__all__ = [
    "GRAPHS",
    "OWNED",
    "PARAMETERS",
    "RESULT_COLUMNS",
    "TASKS",
    "SweepOutcome",
    "SweepResumeError",
    "SweepSpec",
    "expand",
    "load_spec",
    "read_results",
    "run_sweep",
    "run_task",
    "scaled_gains",
    "spec_from_dict",
    "task_key",
]


#: Finished tasks per part file (and at most this many seconds between part files).
PART_ROWS = 25
PART_SECONDS = 10.0


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    path : Path
        ``results.parquet``.
    done, failed : int
        Tasks finished (successfully / with an error row) in this run.
    skipped : int
        Tasks already recorded in the output directory (resume).
    seconds : float
        Wall time of this run.
    rows : list of dict
        All rows (this run and earlier ones).
    rejected : int
        Recorded rows that failed re-verification (a proof that did not re-check) and
        were recomputed.
    """

    path: Path
    done: int
    failed: int
    skipped: int
    seconds: float
    rows: list = field(default_factory=list)
    rejected: int = 0


def run_sweep(
    spec: SweepSpec,
    outdir: Path | str,
    scheduler: str | None = None,
    workers: int = 2,
    progress: bool = True,
    stop_after: int | None = None,
    on_result: Callable[[dict], None] | None = None,
) -> SweepOutcome:
    """Run (or resume) a sweep on Dask and write ``outdir/results.parquet``.

    Parameters
    ----------
    spec : SweepSpec
    outdir : path
        Output directory; rerunning with the same one skips recorded tasks.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing Dask scheduler; default an in-process
        ``distributed.LocalCluster`` with ``workers`` single-threaded worker processes.
    workers : int
    progress : bool
        Show a progress bar (done / failed / remaining).
    stop_after : int, optional
        Stop after this many tasks have finished in this run (simulates an interruption:
        the finished ones are on disk, the rest is not).
    on_result : callable, optional
        Called with every new row.

    Returns
    -------
    SweepOutcome
    """
    from distributed import Client, LocalCluster, as_completed

    t_start = time.perf_counter()
    outdir = Path(outdir)
    keyed = {}
    for t in spec.tasks:
        keyed.setdefault(task_key(t), t)  # identical tasks are one task
    _check_parts(outdir / "parts")
    digest = spec_digest(list(keyed))
    _check_marker(outdir, spec.name, digest)
    (outdir / "parts").mkdir(parents=True, exist_ok=True)
    found = read_results(outdir, list(keyed))
    kept = [r for r in found if reverified(r, keyed[r["key"]])]
    recorded = {r["key"] for r in kept}
    rejected = len(found) - len(kept)
    new_rows: list[dict] = []
    todo = [(k, t) for k, t in keyed.items() if k not in recorded]
    skipped = len(keyed) - len(todo)
    done = failed = 0
    n_parts = len(list((outdir / "parts").glob("part-*.parquet")))
    buf: list[dict] = []
    last_flush = time.perf_counter()

    def flush() -> None:
        nonlocal buf, n_parts, last_flush
        if buf:
            n_parts += 1
            part = outdir / "parts" / f"part-{n_parts:05d}-{os.getpid()}.parquet"
            _write_table(buf, part, spec.name, digest)
            buf = []
        last_flush = time.perf_counter()

    if scheduler is not None and todo:  # a bounded refusal, never an endless wait
        probe_scheduler(scheduler)
    cluster = None
    if scheduler is None and todo:
        import logging

        logging.getLogger("distributed").setLevel(logging.WARNING)
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            # loopback only, and a free port for the scheduler's HTTP routes: None would still
            # bind 8787, which a cluster closing under load may not have released yet
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.WARNING,
            env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
        )
    bar = None
    try:
        if todo:
            client = Client(cluster if cluster is not None else scheduler, timeout=30)
            try:
                futures = {
                    client.submit(run_task, t, key=f"lagproof-{k}", pure=False): t for k, t in todo
                }
                if progress:
                    from tqdm.auto import tqdm

                    bar = tqdm(total=len(todo), desc=f"sweep {spec.name}", unit="task")
                for fut in as_completed(futures):
                    task = futures[fut]
                    try:
                        res = fut.result()
                    except Exception as exc:  # the worker died: still a row
                        res = {
                            "key": task_key(task),
                            "ok": False,
                            "outputs": {},
                            "error": f"{type(exc).__name__}: {exc}",
                            "wall_seconds": math.nan,
                            "cpu_seconds": math.nan,
                            "worker": "",
                            "version": _version(),
                            "finished": utc_now(),
                        }
                    row = _row(task, res)
                    buf.append(row)
                    new_rows.append(row)
                    done += row["status"] == "done"
                    failed += row["status"] == "failed"
                    if on_result is not None:
                        on_result(row)
                    if bar is not None:
                        bar.update(1)
                        bar.set_postfix(
                            done=done, failed=failed, remaining=len(todo) - done - failed
                        )
                    if len(buf) >= PART_ROWS or time.perf_counter() - last_flush > PART_SECONDS:
                        flush()
                    if stop_after is not None and done + failed >= stop_after:
                        for f in futures:
                            f.cancel()
                        break
            finally:
                flush()
                client.close()
    finally:
        if bar is not None:
            bar.close()
        if cluster is not None:
            cluster.close()
    # the verified recorded rows and this run's rows; recorded rows that failed
    # re-verification are dropped (their tasks were recomputed, or are still to do)
    rows = sorted([*kept, *new_rows], key=lambda r: r["finished"] or "")
    target = _write_table(rows, outdir / "results.parquet", spec.name, digest)
    for p in (outdir / "parts").glob("part-*.parquet"):
        p.unlink()  # consolidated into results.parquet (written first, atomically)
    return SweepOutcome(
        target, done, failed, skipped, time.perf_counter() - t_start, rows, rejected
    )
