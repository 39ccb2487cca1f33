"""Robustness Monte Carlo of the distributed laws (3), (12) and (14)+(15).

Each *replica* is the scenario's network with perturbed

* initial conditions ``q(0), q̇(0)`` and estimator states (uniform offsets);
* plant parameters (masses, lengths of every link of every agent; relative uniform
  offsets) -- the unknown parameters law (14) adapts to;
* the model law (3)/(12) cancels: those laws use ``M_i, C_i, G_i`` exactly, so the
  controller is given its own parameters, relative offsets *from the plant's*;
* the disturbance of eq. (2): amplitude multiplier (``> 1`` goes beyond the bound
  ``f*`` of the nominal disturbance the adaptation of eq. (9) is tuned on) and
  frequency multiplier;
* the sampling period (an integer multiple ``hold`` of the base period ``h``);
* measurement noise on ``q`` and ``q̇`` (Gaussian, stated standard deviations);
* optionally a communication delay (neighbours' and leader's positions -- and, for
  law (14), velocities -- received ``d`` samples late).

Replicas run *together*: ``R`` replicas of an ``N``-agent network are one
block-diagonal network of ``R·N`` agents for the vectorised sampled-data engine
(:func:`lagproof.simulate.simulate`), in chunks of ``chunk_size`` replicas, so a Monte
Carlo costs about one big simulation.  Every random quantity of replica ``r`` is a
function of ``(seed, r)`` only -- drawn from ``np.random.default_rng([seed, r])``, and
the per-sample measurement noise from a counter-based hash of ``(seed, r, agent,
sample)`` -- so a replica's outcome does not depend on the chunking or on which other
replicas fail.

Several *law variants* (laws (3) and (12), or the same law with other gains, e.g. the
paper's and synthesised ones) run on the same draws (common random numbers), all
eqs. (3)/(12) variants of a chunk in one network
(:class:`lagproof.controllers.Eq3FamilyLaw` with per-agent gains and exponent).

Failures are counted, never dropped: a replica whose state becomes non-finite or
exceeds ``state_bound`` (:class:`lagproof.simulate.SimulationDiverged`) is recorded as
``"diverged"`` with the time, removed from its chunk, and the chunk's current
*segment* (``segment`` seconds, aligned with every ``hold``) is re-run without it;
a replica that ends above the settling threshold is ``"not_settled"``.

All laws are simulated in sampled-data mode (ZOH at ``hold · h``, RK4 between samples,
estimators advanced by forward Euler), as on a digital controller -- also law (14),
which the paper reproduction integrates adaptively.

This module runs the replicas (chunks, segments, worker processes), summarises and
writes the results.  The imperfect controller (model error, noise, delay) is
:mod:`lagproof.imperfect` and the replicas' draws :mod:`lagproof.draws`;
:class:`~lagproof.imperfect.ImperfectController` is re-exported here.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse

from lagproof._atomic import atomic_path, atomic_write_text
from lagproof.controllers import (
    ControlLaw,
    GraphArrays,
)
from lagproof.draws import _Draw, _draw
from lagproof.imperfect import NOISE_BLOCK as NOISE_BLOCK
from lagproof.imperfect import ImperfectController, _BlockNoise
from lagproof.imperfect import _DelayedGraph as _DelayedGraph
from lagproof.laws import get_law
from lagproof.metrics import ClosedLoopMetrics, closed_loop_metrics
from lagproof.models import planar_arm
from lagproof.provenance import record
from lagproof.scenario.model import (
    LawSpec,
    MonteCarloSetup,
    PerturbationRanges,
    ReplicaDisturbance,
    RunSettings,
)
from lagproof.simulate import (
    FastPlant,
    InitialState,
    Network,
    SimulationDiverged,
    SimulationFailed,
    simulate,
)

__all__ = [
    "STATUSES",
    "ImperfectController",
    "MonteCarloResult",
    "monte_carlo",
    "summarise",
    "write_montecarlo",
]

#: Replica outcomes: finished and settled, finished but not settled, blew up, other failure.
STATUSES = ("ok", "not_settled", "diverged", "failed")


# ----------------------------------------------------------------- running
@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Rows (one per replica and law) and the run's summary.

    Attributes
    ----------
    rows : list of dict
        Inputs (drawn perturbations) and outputs (:class:`ClosedLoopMetrics` fields,
        ``status``, ``t_fail``, ``message``) of every replica; failures included.
    summary : dict
        :func:`summarise` of the rows, per law, plus settings and timings.
    corrections : dict
        Variant name → names of the corrections of the printed law it ran
        (:func:`lagproof.controllers.law_corrections`; also recorded to every enclosing
        :func:`lagproof.provenance.collecting` scope).
    """

    rows: list
    summary: dict
    corrections: dict = field(default_factory=dict)


def _lcm(a: int, b: int) -> int:
    return a * b // math.gcd(a, b)


def _segments(settings: RunSettings, holds: Sequence[int]) -> list[tuple[int, int]]:
    """Segment boundaries in base samples, each a multiple of every hold."""
    h = settings.sample_period
    K = round(settings.horizon / h)
    m = settings.record_every  # boundaries on the record grid are recorded by both segments
    for x in set(holds):
        m = _lcm(m, int(x))
    seg = max(m, round(settings.segment / h) // m * m)
    bounds = [*range(0, K, seg), K]
    return list(itertools.pairwise(bounds))


@dataclass(frozen=True, eq=False)
class _Unit:
    """One replica under one law variant: a block of N agents of a chunk."""

    draw: _Draw
    variant: str
    law: LawSpec
    group: str


def _stacked_law(units: Sequence[_Unit], N: int) -> ControlLaw:
    """One law for every unit: a family's stack (eqs. (3)/(12): Eq3FamilyLaw, per-agent
    gains and power), else the unit law built for the chunk's replicas."""
    specs = [u.law for u in units]
    plugin = specs[0].plugin
    if plugin.stack is not None:
        return plugin.stack(specs, N)
    return specs[0].build(len(units))


def _run_chunk(
    setup: MonteCarloSetup,
    units: list[_Unit],
    seed: int,
    progress: Callable[[int], None] | None,
) -> list[dict]:
    """Simulate one chunk of units together (one block-diagonal network); one row per unit."""
    st = setup.settings
    N, n = setup.N, setup.n
    arm = planar_arm(n)
    plugin = units[0].law.plugin
    est_kind = "n" if plugin.estimates == "joints" else "d"
    h = st.sample_period
    alive = list(range(len(units)))
    fails: dict[int, tuple[str, float, str]] = {}
    q = np.concatenate([setup.initial.q + u.draw.q0 for u in units])
    dq = np.concatenate([setup.initial.dq + u.draw.dq0 for u in units])
    est = np.concatenate([setup.est0(u.law.equation) + u.draw.est0[est_kind] for u in units])
    rec: list[tuple] = []
    ctrl_state = None
    built: tuple | None = None

    def rows_of(idx: list[int]) -> np.ndarray:
        return np.concatenate([np.arange(i * N, (i + 1) * N) for i in idx] or [np.zeros(0, int)])

    def build(idx: list[int]) -> tuple[Network, ImperfectController, np.ndarray]:
        us = [units[i] for i in idx]
        ds = [u.draw for u in us]
        R = len(ds)
        A = scipy.sparse.block_diag([setup.graph.adjacency] * R, format="csr").toarray()
        b = np.tile(setup.graph.pinning, R)
        graph = GraphArrays(A, b)
        dist = None
        if setup.disturbance is not None:
            parts = [setup.disturbance.arrays(N, d.dist_scale, d.dist_freq) for d in ds]
            dist = ReplicaDisturbance(*(np.concatenate([p[k] for p in parts]) for k in range(3)))
        plant = arm.numeric([p for d in ds for p in d.plant])
        net = Network(plant, graph, dist)
        model = None
        if plugin.uses_model and any(
            m is not p for d in ds for m, p in zip(d.model, d.plant, strict=True)
        ):
            model = FastPlant(arm.numeric([p for d in ds for p in d.model]))
        rep = lambda v: np.repeat(np.asarray(v), N)  # noqa: E731
        hold = rep([d.hold for d in ds]).astype(int)
        ctrl = ImperfectController(
            _stacked_law(us, N),
            model,
            rep([d.noise_q for d in ds]),
            rep([d.noise_dq for d in ds]),
            rep([d.delay for d in ds]).astype(int),
            hold,
            _BlockNoise(seed, [d.replica for d in ds], N, 2 * n),
            graph,
        )
        return net, ctrl, hold

    segs = _segments(st, [u.draw.hold for u in units])
    K = segs[-1][1]
    # progress in replicas: each finished segment reports the share of the run it covered,
    # for the units still alive; the chunk's total is topped up to len(units) at the end
    reported = 0.0

    def report(x: float) -> None:
        nonlocal reported
        if progress is not None and x > 0:
            reported += x
            progress(x)

    k_fine = K - round(st.fine_window / h)
    for a, b in segs:
        while alive:
            if built is None or built[0] != alive:
                net, ctrl, hold = build(alive)
                built = (list(alive), net, ctrl, hold)
            _, net, ctrl, hold = built
            if ctrl_state is not None:
                ctrl.restore(ctrl_state[0], ctrl_state[1])
            fw = (b - max(a, k_fine)) * h if b > k_fine else None
            try:
                res = simulate(
                    net,
                    ctrl,
                    setup.leader,
                    InitialState(q, dq, est),
                    b * h,
                    t_start=a * h,
                    hold=hold,
                    **{**st.sampled(), "fine_window": fw},
                )
            except (SimulationDiverged, SimulationFailed, FloatingPointError) as exc:
                agent = getattr(exc, "agent", 0)
                i = alive[agent // N]
                kind = "diverged" if isinstance(exc, SimulationDiverged) else "failed"
                t_fail = float(getattr(exc, "t", a * h))
                if isinstance(exc, SimulationDiverged):
                    # name the agent within its replica (1-based, as the paper numbers agents),
                    # not its row in the stacked network of the chunk
                    msg = (
                        f"simulation diverged at t = {exc.t:.6g} s, agent {agent % N + 1} of "
                        f"{N} (1-based) in replica {units[i].draw.replica}: {exc.reason}"
                    )
                else:
                    msg = str(exc)
                fails[i] = (kind, t_fail, msg)
                keep = [j for j in range(len(alive)) if j != agent // N]
                rows = rows_of(keep)
                q, dq, est = q[rows], dq[rows], est[rows]
                if ctrl_state is not None:  # first segment: the rebuilt controller is fresh
                    ctrl_state = (ctrl_state[0], ctrl_state[1][rows])
                alive = [alive[j] for j in keep]
                report(1 - a / K)  # the failed unit is done
                continue
            rec.append(
                (
                    list(alive),
                    res.t,
                    res.position_error,
                    res.velocity_error,
                    res.t_fine,
                    res.tau_fine,
                )
            )
            q, dq, est = res.q[-1], res.dq[-1], res.estimates[-1]
            ctrl_state = (ctrl.state(), np.arange(q.shape[0]))
            report(len(alive) * (b - a) / K)
            break
    # assemble per unit
    out = []
    for i, u in enumerate(units):
        row = {
            "law": u.law.equation,
            "variant": u.variant,
            "group": u.group,
            **u.draw.row(),
            "sample_period": u.draw.hold * h,
        }
        if i in fails:
            kind, t_fail, msg = fails[i]
            nan = {f: float("nan") for f in ClosedLoopMetrics.__dataclass_fields__}
            row.update(status=kind, t_fail=t_fail, message=msg, **nan)
            row["peak_exact"] = False
            out.append(row)
            continue
        ts, eq, edq, tf, tauf = [], [], [], [], []
        for idx, t_r, eq_r, edq_r, tf_r, tauf_r in rec:
            j = idx.index(i)
            sl = slice(j * N, (j + 1) * N)
            # a boundary on the record grid is recorded by both segments: keep it once
            first = 1 if ts and np.isclose(t_r[0], ts[-1][-1], rtol=0, atol=1e-9) else 0
            ts.append(t_r[first:])
            eq.append(eq_r[first:, sl])
            edq.append(edq_r[first:, sl])
            if tf_r is not None:
                f0 = 1 if tf and np.isclose(tf_r[0], tf[-1][-1], rtol=0, atol=1e-9) else 0
                tf.append(tf_r[f0:])
                tauf.append(tauf_r[f0:, sl])
        _, _, ctrl, _ = built
        j = built[0].index(i)
        m = closed_loop_metrics(
            np.concatenate(ts),
            np.concatenate(eq),
            np.concatenate(edq),
            np.concatenate(tf) if tf else None,
            np.concatenate(tauf) if tauf else None,
            float(ctrl.peak[j * N : (j + 1) * N].max()),
            st.settle_q,
            st.residual_fraction,
            st.f_cut,
        )
        status = "ok" if math.isfinite(m.settling_time) else "not_settled"
        row.update(status=status, t_fail=float("nan"), message="", **asdict(m))
        out.append(row)
    report(len(units) - reported)
    return out


def _chunk_in_worker(
    setup: MonteCarloSetup, units: list[_Unit], seed: int, queue: Any
) -> tuple[list, float]:
    """:func:`_run_chunk` in a worker process, its progress sent through ``queue``.

    Returns the rows and the worker's CPU seconds for them.
    """
    from lagproof.kernels import THREADS_ENV

    # the workers already share the cores out: one kernel thread each (spawned process: the
    # setting is this process's own)
    os.environ[THREADS_ENV] = "1"
    c0 = time.process_time()
    rows = _run_chunk(setup, units, seed, None if queue is None else queue.put)
    return rows, time.process_time() - c0


def _run_parallel(
    setup: MonteCarloSetup,
    jobs: list[list[_Unit]],
    seed: int,
    progress: Callable[[float], None] | None,
    workers: int,
) -> tuple[list[dict], float]:
    """The chunks on ``workers`` processes (spawned: nothing of this process is shared).

    Returns the rows and the workers' CPU seconds.

    The rows do not depend on where a chunk runs (the draws and the noise are functions of
    the seed and the replica only), so the result equals the sequential one.
    """
    import concurrent.futures as cf
    import multiprocessing as mp
    import queue as queue_mod

    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager:
        q = manager.Queue() if progress is not None else None
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = [pool.submit(_chunk_in_worker, setup, units, seed, q) for units in jobs]
            pending = set(futures)
            while pending:
                _, pending = cf.wait(pending, timeout=0.2)
                while q is not None:
                    try:
                        progress(q.get_nowait())
                    except queue_mod.Empty:
                        break
            rows: list[dict] = []
            cpu = 0.0
            for f in futures:
                r, c = f.result()
                rows += r
                cpu += c
        while q is not None:
            try:
                progress(q.get_nowait())
            except queue_mod.Empty:
                break
    return rows, cpu


def monte_carlo(
    setup: MonteCarloSetup,
    ranges: PerturbationRanges | Sequence[PerturbationRanges],
    replicas: int,
    laws: Sequence[str] | None = None,
    seed: int = 0,
    chunk_size: int = 500,
    progress: Callable[[int], None] | None = None,
    variants: dict[str, LawSpec] | None = None,
    groups: Sequence[str] | None = None,
    workers: int = 1,
) -> MonteCarloResult:
    """Run ``replicas`` perturbed replicas of ``setup`` under each law (module docstring).

    Parameters
    ----------
    setup : MonteCarloSetup
    ranges : PerturbationRanges or sequence of them
        One for all replicas, or one per replica (e.g. one perturbation family per group).
    replicas : int
    laws : sequence of {"3", "12", "14"}, optional
        Default: the setup's law.  Every law sees the same draws (common random numbers).
    seed : int
        Non-negative.
    chunk_size : int
        Replicas simulated together as one block-diagonal network (memory: the dense
        adjacency of ``chunk_size · variants · N`` agents).  ``1``: one after another.
    progress : callable, optional
        Called with the number of rows finished (fractional: each finished segment of a
        chunk reports the share of the horizon it covered for its live rows).
    variants : dict of name -> LawSpec, optional
        Instead of ``laws``: named laws with their own gains (e.g. the paper's and
        synthesised gains under laws (3) and (12)).  All eqs. (3)/(12) variants of a chunk
        run in *one* network (:class:`lagproof.controllers.Eq3FamilyLaw`, per-agent gains and
        exponent); law (14) variants run separately.
    groups : sequence of str, optional
        A label per replica (e.g. its perturbation family), copied into the rows.
    workers : int
        Processes the chunks run on (``1``: this process).  With ``workers > 1`` the
        replicas are split into at least ``workers`` chunks (each at most ``chunk_size``);
        the rows are the same whatever the split.

    Returns
    -------
    MonteCarloResult
    """
    if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 1:
        raise ValueError(f"replicas must be a positive integer, got {replicas!r}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if workers > 1:  # at least one chunk per worker
        chunk_size = min(chunk_size, -(-replicas // workers))
    per = [ranges] * replicas if isinstance(ranges, PerturbationRanges) else list(ranges)
    if len(per) != replicas or not all(isinstance(r, PerturbationRanges) for r in per):
        raise ValueError(f"ranges must be PerturbationRanges or {replicas} of them")
    groups = [""] * replicas if groups is None else [str(g) for g in groups]
    if len(groups) != replicas:
        raise ValueError(f"groups must have {replicas} labels, got {len(groups)}")
    if variants is None:
        laws = [setup.law.equation] if laws is None else [str(x) for x in laws]
        for eq in laws:
            get_law(eq, "law")
        variants = {eq: setup.law.with_equation(eq) for eq in laws}
    elif laws is not None:
        raise ValueError("give laws or variants, not both")
    if not variants:
        raise ValueError("variants is empty")
    for name, spec in variants.items():
        if not isinstance(spec, LawSpec):
            raise ValueError(f"variant {name!r} must be a LawSpec")
        spec.check()
        delayed = any(r.delay[1] for r in per)
        if spec.plugin.family == "eq3" and spec.coupling == "printed" and delayed:
            raise ValueError("delay: the printed coupling reading has no delayed form")
    # provenance by construction: the workers run these laws, the parent records them
    used = {name: spec.build(1).corrections(setup.graph) for name, spec in variants.items()}
    record(*(c for cs in used.values() for c in cs))
    # chunk groups: the variants of one law family (eqs. (3)/(12)) that share gamma,
    # coupling and adaptation run as one stacked law; every other variant on its own
    fams: dict[tuple, list] = {}
    for k, v in variants.items():
        if v.plugin.family is not None:
            key = (v.plugin.family, v.gamma, v.coupling, v.adaptation)
            fams.setdefault(key, []).append((k, v))
    alone = [[(k, v)] for k, v in variants.items() if v.plugin.family is None]
    batches = list(fams.values()) + alone
    t0, c0 = time.perf_counter(), time.process_time()
    draws = [_draw(setup, per[r], seed, r) for r in range(replicas)]
    jobs = [
        [
            _Unit(d, name, spec, groups[d.replica])
            for d in draws[s : s + chunk_size]
            for name, spec in batch
        ]
        for batch in batches
        for s in range(0, replicas, chunk_size)
    ]
    worker_cpu = 0.0
    if workers > 1 and len(jobs) > 1:
        rows, worker_cpu = _run_parallel(setup, jobs, seed, progress, min(workers, len(jobs)))
    else:
        rows = []
        for units in jobs:
            rows += _run_chunk(setup, units, seed, progress)
    order = {k: i for i, k in enumerate(variants)}
    rows.sort(key=lambda r: (order[r["variant"]], r["replica"]))
    summary = summarise(rows)
    summary.update(
        replicas=replicas,
        seed=seed,
        chunk_size=chunk_size,
        workers=workers,
        perturbations=per[0].to_dict()
        if len({id(r) for r in per}) == 1
        else [r.to_dict() for r in per],
        settings=asdict(setup.settings),
        wall_seconds=round(time.perf_counter() - t0, 3),
        cpu_seconds=round(time.process_time() - c0 + worker_cpu, 3),
    )
    return MonteCarloResult(
        rows, summary, {k: tuple(sorted(c.name for c in v)) for k, v in used.items()}
    )


_METRICS = (
    "residual_q",
    "residual_dq",
    "settling_time",
    "chattering_tv",
    "chattering_hf",
    "peak_torque",
)
_QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0)


def _dist(rs: Sequence[dict]) -> dict:
    counts = {s: sum(r["status"] == s for r in rs) for s in STATUSES}
    fin = [r for r in rs if r["status"] in ("ok", "not_settled")]
    dist = {}
    for m in _METRICS:
        v = np.array([r[m] for r in fin], float)
        v = v[np.isfinite(v)]
        dist[m] = (
            None
            if v.size == 0
            else {f"q{int(q * 100):02d}": float(f"{np.quantile(v, q):.6g}") for q in _QUANTILES}
            | {"mean": float(f"{v.mean():.6g}"), "n": int(v.size)}
        )
    return {"replicas": len(rs), "counts": counts, "distributions": dist}


def summarise(rows: Sequence[dict]) -> dict:
    """Per variant (law): outcome counts and quantiles of each metric over finished replicas.

    Settling-time quantiles are over the settled replicas (``not_settled`` counted apart);
    nothing is dropped silently: ``counts`` always adds up to the replicas run.  With
    group labels, the same per group (``"groups"``).

    Parameters
    ----------
    rows : sequence of dict
        Replica rows as in :attr:`MonteCarloResult.rows`: each has ``variant``, ``law``,
        ``group``, ``status`` (one of :data:`STATUSES`) and the :class:`ClosedLoopMetrics`
        fields.

    Returns
    -------
    dict
        ``{"laws": {variant: {"law", "replicas", "counts", "distributions"}}}`` where
        ``distributions`` maps each metric to its quantiles ``q00..q100``, ``mean`` and
        ``n`` (``None`` when no finished replica has a finite value), plus ``"groups"``
        (the same per group label) when the rows carry group labels.
    """
    out: dict = {"laws": {}}
    for v in dict.fromkeys(r["variant"] for r in rows):
        rs = [r for r in rows if r["variant"] == v]
        out["laws"][v] = {"law": rs[0]["law"], **_dist(rs)}
        labels = list(dict.fromkeys(r["group"] for r in rs))
        if labels != [""]:
            out.setdefault("groups", {})[v] = {
                g: _dist([r for r in rs if r["group"] == g]) for g in labels
            }
    return out


#: Columns of ``replicas.parquet``: name -> (unit, meaning), in its schema metadata.
REPLICA_COLUMNS = {
    "law": ("", "registered law name (lagproof.laws)"),
    "variant": ("", "the law variant (its name in monte_carlo's variants)"),
    "group": ("", "the replica's label (e.g. its perturbation family)"),
    "replica": ("", "replica index r; every draw is a function of (seed, r)"),
    "disturbance_scale": ("", "multiplier of the disturbance amplitude of eq. (2)"),
    "disturbance_freq": ("", "multiplier of the disturbance frequency"),
    "hold": ("samples", "ZOH period in base sample periods h"),
    "sample_period": ("s", "the replica's ZOH period (hold x h)"),
    "noise_q": ("rad", "standard deviation of the measurement noise on q"),
    "noise_dq": ("rad/s", "standard deviation of the measurement noise on dq/dt"),
    "delay": ("samples", "communication delay in base sample periods"),
    "plant_error_max": ("", "largest relative offset of a plant parameter"),
    "model_error_max": ("", "largest relative offset of the controller's model"),
    "initial_q_offset_max": ("rad", "largest offset of q(0)"),
    "initial_dq_offset_max": ("rad/s", "largest offset of dq(0)/dt"),
    "status": ("", "ok (settled), not_settled, diverged or failed"),
    "t_fail": ("s", "time of the divergence or failure (NaN otherwise)"),
    "message": ("", "what failed"),
    "residual_q": ("rad", "max |q_i - q0| over the final residual window"),
    "residual_dq": ("rad/s", "max |dq_i/dt - dq0/dt| over the final residual window"),
    "settling_time": ("s", "worst settling time below settle_q (inf: not settled)"),
    "chattering_tv": ("N m/s", "mean torque total variation per second, final window"),
    "chattering_hf": ("", "mean share of torque energy above f_cut"),
    "peak_torque": ("N m", "max |tau_ij| over the run"),
    "peak_exact": ("", "whether peak_torque covers every applied sample"),
}


def write_montecarlo(
    result: MonteCarloResult, outdir: Path | str, scenario: str | None = None
) -> tuple[Path, Path]:
    """Write ``replicas.parquet`` (one row per replica and law) and ``summary.json`` atomically.

    Parameters
    ----------
    result : MonteCarloResult
        Output of :func:`monte_carlo`.
    outdir : path-like
        Output directory, created if missing; existing files of the same names are
        replaced (temp file then rename).
    scenario : str, optional
        The scenario's name, recorded in both files.

    Returns
    -------
    tuple of Path
        ``(replicas.parquet, summary.json)`` paths written.
    """
    from datetime import UTC, datetime

    import pyarrow as pa
    import pyarrow.parquet as pq

    from lagproof import __version__

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    meta = {
        "scenario": scenario or "",
        "lagproof_version": __version__,
        "written": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    cols = list(result.rows[0]) if result.rows else []
    table = pa.table({c: [r[c] for r in result.rows] for c in cols})
    fields = []
    for f in table.schema:  # units and meanings travel with the file
        unit, what = REPLICA_COLUMNS.get(f.name, ("", ""))
        fields.append(f.with_metadata({"unit": unit, "description": what}))
    table = table.cast(pa.schema(fields, metadata=meta))
    target = outdir / "replicas.parquet"
    # a fresh temporary name (mkstemp, O_EXCL): never a path planted in the folder
    with atomic_path(target) as tmp:
        pq.write_table(table, tmp)
    doc = {**meta, **result.summary}
    s = atomic_write_text(outdir / "summary.json", json.dumps(doc, indent=1) + "\n")
    return target, s
