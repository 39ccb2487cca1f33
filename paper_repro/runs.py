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

import inspect
import multiprocessing
import os
import time
from collections.abc import Callable, Mapping
from typing import Any

from lagproof.cache import SimulationCache, default_cache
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
    return _compute(name, kwargs, run_cache())


# -- background workers --------------------------------------------------------------------

#: Job states shared with the workers.
_PENDING, _RUNNING, _DONE, _FAILED, _TAKEN = range(5)


def _worker(jobs: list, directory: str, state: Any) -> None:
    """Worker process: compute every job still pending (claimed under the shared lock)."""
    cache = SimulationCache(directory)
    for i, (name, kwargs) in enumerate(jobs):
        with state.get_lock():
            if state[i] != _PENDING:
                continue
            state[i] = _RUNNING
        try:
            _compute(name, kwargs, cache)
        except Exception:  # the requesting process recomputes and raises it itself
            state[i] = _FAILED
        else:
            state[i] = _DONE


class _Lanes:
    """Background workers sharing one job list (:func:`prefetch`)."""

    def __init__(self, jobs: list, cache: SimulationCache, workers: int):
        ctx = multiprocessing.get_context("spawn")  # no fork of a process with threads
        self.requests = [_request(n, kw) for n, kw in jobs]
        self.state = ctx.Array("b", len(jobs))
        self.procs = [
            ctx.Process(
                target=_worker,
                args=(jobs, str(cache.directory), self.state),
                daemon=True,  # ended with the main process
                name=f"paper_repro-run-{k}",
            )
            for k in range(workers)
        ]
        for p in self.procs:
            p.start()

    def take_or_wait(self, req: tuple) -> None:
        """Take a queued job (the caller computes it) or wait until a worker has finished it."""
        if req not in self.requests:
            return
        i = self.requests.index(req)
        with self.state.get_lock():
            if self.state[i] == _PENDING:
                self.state[i] = _TAKEN
                return
        while self.state[i] == _RUNNING and any(p.is_alive() for p in self.procs):
            time.sleep(0.05)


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
        Requests as for :func:`paper_run`, in the order the workers take them.
    workers : int, optional
        Number of worker processes (default: ``$LAGPROOF_SIM_WORKERS``, else the
        usable CPUs minus one).

    Returns
    -------
    int
        Number of workers started (0 if none, or if already started).
    """
    if _LANES or multiprocessing.parent_process() is not None:
        return 0
    n = _default_workers() if workers is None else int(workers)
    cache = run_cache()
    if n <= 0 or not cache.disk:
        return 0
    try:
        cache.directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return 0
    todo = [(name, dict(kw)) for name, kw in jobs]
    _LANES.append(_Lanes(todo, cache, min(n, len(todo))))
    return len(_LANES[0].procs)
