"""The paper's closed-loop runs, simulated once per input and shared by everything that uses them.

Figures (:mod:`paper_repro.figures`), the simulation checks
(:mod:`paper_repro.checks.simulation`), notebooks 05-06 and the tests request
runs through :func:`paper_run`, by the name of the set-up function of
:mod:`paper_repro.examples` that defines them (:data:`RUNS`) and its keyword
arguments.  The set-up functions are called unchanged, inside
:meth:`lagproof.cache.SimulationCache.active`: every ``simulate`` call they make
is served from the content-addressed cache of :mod:`lagproof.cache` (keyed by
all inputs and the source of the code), so a run is integrated once and then
loaded by every later process until an input or the code changes.

:func:`prefetch` starts the runs of :data:`STANDARD_RUNS` in background worker
processes (one per spare CPU; ``LAGPROOF_SIM_WORKERS`` overrides, ``0`` turns it
off) so that on a cold cache the independent runs of Examples 1 and 2 are
integrated in parallel.  A run requested while it is still queued is computed
by the requesting process itself; one that is being computed in the background
is waited for and loaded from the cache.  Results are identical either way (same
code, same inputs).
"""

from __future__ import annotations

import atexit
import contextlib
import inspect
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from lagproof.cache import SimulationCache, default_cache
from lagproof.provenance import record
from lagproof.simulate import SimulationResult
from paper_repro import examples

__all__ = [
    "LONG_HORIZON_EX2",
    "RUNS",
    "STANDARD_RUNS",
    "WORKERS_ENV",
    "paper_run",
    "prefetch",
    "run_cache",
]

#: The set-up functions of :mod:`paper_repro.examples` whose runs can be requested.
RUNS: Mapping[str, Callable[..., Any]] = {
    "example1": examples.run_example1,
    "example1_batch": examples.run_example1_batch,
    "example1_printed_adaptation": examples.run_example1_printed_adaptation,
    "example2": examples.run_example2,
}
#: A three times longer run of Example 2 (s): is its residual error still shrinking?
LONG_HORIZON_EX2 = 3 * examples.HORIZON_EX2
#: The runs the figures and the ledger need, in the order background workers take them
#: (the batch of Example 1, needed first by Fig. 2, is last: the main process takes it).
STANDARD_RUNS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("example2", {}),
    ("example2", {"horizon": LONG_HORIZON_EX2}),
    ("example1_printed_adaptation", {}),
    ("example1_batch", {}),
)
#: Environment variable: number of background worker processes of :func:`prefetch`.
WORKERS_ENV = "LAGPROOF_SIM_WORKERS"
#: Set in the workers' environment: a worker never starts workers itself.
_IN_WORKER = "PAPER_REPRO_RUN_WORKER"

_CACHE: list[SimulationCache] = []


def run_cache() -> SimulationCache:
    """The cache the paper's runs are served from (:func:`lagproof.cache.default_cache`).

    Returns
    -------
    SimulationCache
    """
    return _CACHE[0] if _CACHE else default_cache()


def _request(name: str, kwargs: Mapping[str, Any]) -> tuple[str, tuple[tuple[str, Any], ...]]:
    """``(name, sorted arguments with defaults filled in)``: one identity per run request."""
    if name not in RUNS:
        raise ValueError(f"unknown run {name!r}; choose from {sorted(RUNS)}")
    try:
        bound = inspect.signature(RUNS[name]).bind(**kwargs)
    except TypeError as exc:
        raise TypeError(f"paper_run({name!r}): {exc}") from None
    bound.apply_defaults()
    return name, tuple(sorted(bound.arguments.items()))


def _compute(name: str, kwargs: Mapping[str, Any], cache: SimulationCache) -> Any:
    with cache.active():
        return RUNS[name](**kwargs)


def paper_run(name: str, /, **kwargs: Any) -> SimulationResult | dict[Any, SimulationResult]:
    """The run that ``paper_repro.examples.run_<name>(**kwargs)`` defines, simulated once.

    Parameters
    ----------
    name : str
        A key of :data:`RUNS`: ``"example1"``, ``"example1_batch"``,
        ``"example1_printed_adaptation"`` or ``"example2"``.
    **kwargs
        Keyword arguments of that function (e.g. ``horizon=6.0``).

    Returns
    -------
    SimulationResult or dict
        What the function returns (``example1_batch``: a dict of results keyed by
        ``(law, variant)``); arrays are read-only.
    """
    req = _request(name, kwargs)
    for lane in _LANES:
        lane.take_or_wait(req)
    # the suite's choices behind this run, held at their defaults (provenance of its users)
    record(*examples.RUN_CHOICES.get(name, ()))
    return _compute(name, kwargs, run_cache())


# -- background workers --------------------------------------------------------------------
#
# Workers are plain ``python -c`` subprocesses (not multiprocessing: that re-imports the
# main script in every child).  Jobs are claimed through files created with O_EXCL in a
# private folder: whoever creates ``<i>.claim`` first computes job ``i`` (a worker, or the
# main process when it needs the run before a worker has started it); a worker marks the
# end with ``<i>.done`` / ``<i>.failed``.  Results travel through the disk cache.

_WORKER_CODE = "import sys; from paper_repro.runs import _worker_main; _worker_main(sys.argv[1:])"


def _claim(folder: Path, i: int) -> bool:
    try:
        os.close(os.open(folder / f"{i}.claim", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def _worker_main(argv: list[str]) -> None:
    """Entry point of a worker: ``<claims folder> <cache folder> <jobs as JSON>``."""
    folder, directory, jobs = Path(argv[0]), argv[1], json.loads(argv[2])
    cache = SimulationCache(directory)
    for i, (name, kwargs) in enumerate(jobs):
        if not _claim(folder, i):
            continue
        try:
            _compute(name, kwargs, cache)
        except Exception:  # the requesting process recomputes and raises it itself
            (folder / f"{i}.failed").touch()
        else:
            (folder / f"{i}.done").touch()


class _Lanes:
    """Background workers sharing one job list (:func:`prefetch`)."""

    def __init__(self, jobs: list, cache: SimulationCache, workers: int):
        self.requests = [_request(n, kw) for n, kw in jobs]
        self.folder = Path(tempfile.mkdtemp(prefix="paper_repro-runs-"))
        env = dict(os.environ)
        # the workers import the same lagproof / paper_repro as this process
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        env[_IN_WORKER] = "1"
        argv = [str(self.folder), str(cache.directory), json.dumps(jobs)]
        self.procs = [
            subprocess.Popen(
                [sys.executable, "-c", _WORKER_CODE, *argv], env=env, stdin=subprocess.DEVNULL
            )
            for _ in range(workers)
        ]
        atexit.register(self.stop)

    def take_or_wait(self, req: tuple) -> None:
        """Take a queued job (the caller computes it) or wait until a worker has finished it."""
        if req not in self.requests:
            return
        i = self.requests.index(req)
        if _claim(self.folder, i):
            return
        ends = (self.folder / f"{i}.done", self.folder / f"{i}.failed")
        while not any(e.exists() for e in ends) and any(p.poll() is None for p in self.procs):
            time.sleep(0.05)

    def stop(self) -> None:
        """End the workers (at exit: a run still being computed is abandoned)."""
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=5)
        shutil.rmtree(self.folder, ignore_errors=True)


_LANES: list[_Lanes] = []


def _default_workers() -> int:
    env = os.environ.get(WORKERS_ENV, "").strip()
    if env:
        try:
            n = int(env)
        except ValueError:
            raise ValueError(f"{WORKERS_ENV} must be an integer, got {env!r}") from None
        if n < 0:
            raise ValueError(f"{WORKERS_ENV} must be >= 0, got {n}")
        return n
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(0, cpus - 1)  # the main process keeps one CPU


def prefetch(
    jobs: tuple[tuple[str, dict[str, Any]], ...] = STANDARD_RUNS, workers: int | None = None
) -> int:
    """Start computing ``jobs`` in background processes (once per process; idempotent).

    Only useful on a cold cache: runs already on disk are just loaded by the
    workers.  Does nothing without a spare CPU, with the disk cache off, or
    inside a worker.

    Parameters
    ----------
    jobs : tuple of (name, kwargs)
        Requests as for :func:`paper_run` (JSON-serialisable arguments), in the
        order the workers take them.
    workers : int, optional
        Number of worker processes (default: ``$LAGPROOF_SIM_WORKERS``, else the
        usable CPUs minus one).

    Returns
    -------
    int
        Number of workers started (0 if none, or if already started).
    """
    if _LANES or os.environ.get(_IN_WORKER):
        return 0
    n = _default_workers() if workers is None else int(workers)
    cache = run_cache()
    if n <= 0 or not cache.disk:
        return 0
    try:
        cache.directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return 0
    todo = [[name, dict(kw)] for name, kw in jobs]
    try:
        lanes = _Lanes(todo, cache, min(n, len(todo)))
    except (OSError, ValueError, TypeError) as exc:  # no processes here: compute on demand
        warnings.warn(f"background simulation workers not started ({exc})", stacklevel=2)
        return 0
    _LANES.append(lanes)
    return len(lanes.procs)
