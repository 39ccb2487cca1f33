"""Sweep tasks: one task of a sweep run on a worker (:mod:`lagproof.sweep`).

Holds :func:`run_task` (what each Dask worker runs, by reference to
``lagproof.sweep_tasks.run_task``; it never raises: a failure is a row with its error) and
the four kinds of task it dispatches to: ``certify`` (exact feasibility of the LMI
``Φ > 0`` of Theorem 1, :func:`lagproof.certify.certify_feasible`), ``synthesize``
(:func:`lagproof.synthesis.synthesize`), ``simulate`` (one closed-loop run of eq. (2)
under law (3), (12) or (14), :func:`lagproof.robustness.monte_carlo` with one unperturbed
replica) and ``montecarlo`` (``replicas`` perturbed runs).  Also the scenario a task
builds from its base scenario, graph and gains (:func:`scaled_gains`: the per-joint gains
of law (3) scaled to the graph), and the exact problem a certify task certifies (which
:func:`lagproof.sweep_store.reverified` re-checks on resume).
"""

from __future__ import annotations

import json
import os
import socket
import time
import traceback
from typing import Any

import numpy as np

from lagproof.sweep_spec import _graph_of, task_key

__all__ = ["run_task", "scaled_gains", "utc_now"]


def _version() -> str:
    from lagproof import __version__

    return __version__


def scaled_gains(H: np.ndarray, K1: Any, K2: Any, beta: Any, H_ref: np.ndarray) -> tuple:
    """Per-joint gains scaled to a graph: ``K1, K2`` times ``λ_max(sym H_ref) / λ_max(sym H)``.

    The ``(r, r)`` block of Φ is ``sym(β − (K1 + K2)H)`` (independent of P), so gains
    tuned on ``H_ref`` keep that block positive on a graph with a larger ``sym H`` only if
    ``K1 + K2`` shrinks with it; ``β`` is kept.  The scaled gains are rounded to 4
    significant digits.  A heuristic, not a guarantee: the sweep certifies each graph
    exactly (Theorem 1, ``Φ > 0``).

    Parameters
    ----------
    H : (N, N) array
        The graph's ``H = L + B`` (Laplacian plus pinning) the gains are scaled to.
    K1, K2 : array-like
        Per-joint gains of law (3) tuned on ``H_ref``.
    beta : array-like
        Per-joint ``β`` of law (3) (returned unchanged, as floats).
    H_ref : (N_ref, N_ref) array
        The graph the gains were tuned on.

    Returns
    -------
    tuple of ndarray
        ``(K1, K2, beta)``: ``K1, K2`` scaled and rounded to 4 significant digits,
        ``beta`` as given.
    """
    # TODO: replace by lagproof.models.<recipe> after merge (random network with gains
    # scaled to the graph, added to lagproof/models.py by another branch)
    lam = lambda M: float(np.linalg.eigvalsh((M + M.T) / 2).max())  # noqa: E731
    s = lam(np.asarray(H_ref, float)) / lam(np.asarray(H, float))
    # 4 significant digits: short decimals keep the exact certificate's integers small
    # (a float product read exactly has a 17-digit denominator: ~15x slower LDL at N = 64)
    r4 = lambda a: np.array([float(f"{x:.4g}") for x in np.ravel(a)]).reshape(np.shape(a))  # noqa: E731
    return r4(np.asarray(K1, float) * s), r4(np.asarray(K2, float) * s), np.asarray(beta, float)


def _scenario_dict(t: dict) -> dict:
    """A scenario dict for a task: the base scenario with the task's graph and gains."""
    from lagproof.scenario import scenario_from_dict

    base = t["base"]
    sc = scenario_from_dict(base, "base")
    G = _graph_of(t, base)
    N, n = G.N, sc.n
    out = {k: v for k, v in base.items() if k not in ("graph", "name", "description")}
    out["graph"] = {"adjacency": G.adjacency.tolist(), "pinning": G.pinning.tolist()}
    if sc.gains is not None:
        K1, K2, beta = (getattr(sc.gains, k)[0] for k in ("K1", "K2", "beta"))  # agent 1
        if t["gains"] == "scaled":
            K1, K2, beta = scaled_gains(G.H, K1, K2, beta, sc.graph.H)
        s = float(t["gain_scale"])
        g = {"n": n, "K1": (s * np.asarray(K1)).tolist(), "K2": (s * np.asarray(K2)).tolist()}
        g["beta"] = (s * np.asarray(beta)).tolist()
        if sc.gains.K3 is not None:
            g["K3"] = sc.gains.K3[0].tolist()
        out["gains"] = g
    if N != sc.N:
        # arms, initial conditions, per-agent tables: repeat the base agents cyclically
        idx = [i % sc.N for i in range(N)]
        if sc.params is not None:
            out["arms"] = {
                "g": sc.params[0].g,
                "m": [list(sc.params[i].m) for i in idx],
                "l": [list(sc.params[i].l) for i in idx],
            }
        if sc.initial is not None and sc.params is not None and sc.leader is not None:
            setup = sc.setup()
            out["initial"] = {
                "q": setup.initial.q[idx].tolist(),
                "dq": setup.initial.dq[idx].tolist(),
                "est": setup.initial.est[idx].tolist(),
            }
    return out


def _forms(t: dict) -> tuple[str, str | None]:
    """Φ form and Lyapunov condition of the base scenario's ``[lmi]`` (certify's defaults)."""
    lmi = (t["base"] or {}).get("lmi", {})
    lyap = lmi.get("lyapunov", "PH")
    return lmi.get("form", "derived"), None if lyap == "none" else lyap


def _certify_task(t: dict) -> dict:
    from lagproof.certify import ExactProblem, certify_feasible
    from lagproof.scenario import scenario_from_dict

    sc = scenario_from_dict(_scenario_dict(t), "task")
    if sc.gains is None:
        raise ValueError("certify needs gains (the base scenario has no [gains])")
    from lagproof.lmi import Gains

    g = Gains(sc.gains.K1, sc.gains.K2, sc.gains.beta)
    prob = ExactProblem.from_floats(sc.graph.H, g, *_forms(t))
    res = certify_feasible(prob)
    c = res.certificate
    return {
        "status": res.status,
        "proven": res.proven,
        "route": res.route,
        **_exact_and_float("margin_lower_bound", None if c is None else c.margin_lower_bound),
        **_exact_and_float("P_lower_bound", None if c is None else c.P_lower_bound),
        "N_agents": sc.N,
        # the exact certificate: a resumed sweep re-checks it before keeping the row
        "certificate": None if c is None else json.dumps(c.to_json(), separators=(",", ":")),
    }


def _exact_and_float(name: str, x: Any) -> dict:
    """``{name: nearest double, name_exact: "p/q"}`` of a rational (both None for None)."""
    return {name: None if x is None else float(x), f"{name}_exact": None if x is None else str(x)}


def _certify_problem(t: dict) -> Any:
    """The exact problem a certify task certifies (as :func:`_certify_task` builds it)."""
    from lagproof.certify import ExactProblem
    from lagproof.lmi import Gains
    from lagproof.scenario import scenario_from_dict

    sc = scenario_from_dict(_scenario_dict(t), "task")
    g = Gains(sc.gains.K1, sc.gains.K2, sc.gains.beta)
    return ExactProblem.from_floats(sc.graph.H, g, *_forms(t))


def _synthesize_task(t: dict) -> dict:
    from lagproof.certify import ExactProblem
    from lagproof.lmi import Gains
    from lagproof.scenario import scenario_from_dict
    from lagproof.synthesis import synthesize

    sc = scenario_from_dict(_scenario_dict(t), "task")
    if sc.gains is None:
        raise ValueError("synthesize needs gains (the base scenario has no [gains])")
    g = Gains(sc.gains.K1, sc.gains.K2, sc.gains.beta)
    prob = ExactProblem.from_floats(sc.graph.H, g, *_forms(t))
    res = synthesize(
        prob, t["family"], starts=t["starts"], max_evals=t["max_evals"], seed=t["seed"]
    )
    best = res.best
    exact = lambda M: [[str(x) for x in r] for r in M]  # noqa: E731
    double = lambda M: [[float(x) for x in r] for r in M]  # noqa: E731
    gains = ("K1", "K2", "beta")
    return {
        "status": "proven" if res.proven else "not_proven",
        "proven": res.proven,
        **_exact_and_float("reference_certified", res.reference_certified),
        **_exact_and_float("best_certified", res.certified),
        "ratio": res.improvement,
        **{f"best_{k}": None if best is None else double(getattr(best, k)) for k in gains},
        "best_gains_exact": None if best is None else {k: exact(getattr(best, k)) for k in gains},
        "N_agents": sc.N,
    }


def _setup_of(t: dict) -> Any:
    from dataclasses import replace

    from lagproof.scenario import scenario_from_dict

    sc = scenario_from_dict(_scenario_dict(t), "task")
    settings = replace(sc.settings, horizon=float(t["horizon"]))
    settings = replace(settings, fine_window=min(settings.fine_window, settings.horizon / 2))
    settings = replace(settings, segment=max(settings.segment, settings.horizon))
    return sc, sc.setup(t["law"], settings)


def _simulate_task(t: dict) -> dict:
    from lagproof.robustness import monte_carlo
    from lagproof.scenario.model import PerturbationRanges

    sc, setup = _setup_of(t)
    row = monte_carlo(setup, PerturbationRanges(), 1, seed=t["seed"]).rows[0]
    keep = (
        "residual_q",
        "residual_dq",
        "settling_time",
        "chattering_tv",
        "chattering_hf",
        "peak_torque",
    )
    metrics = {k: None if row[k] is None else float(row[k]) for k in keep}
    return {"law_used": setup.law.equation, "status": row["status"], **metrics, "N_agents": sc.N}


def _montecarlo_task(t: dict) -> dict:
    from lagproof.robustness import monte_carlo

    sc, setup = _setup_of(t)
    res = monte_carlo(setup, sc.perturbations, int(t["replicas"]), seed=t["seed"])
    law = setup.law.equation
    s = res.summary["laws"][law]
    dist = s["distributions"]
    med = lambda m: None if dist[m] is None else float(dist[m]["q50"])  # noqa: E731
    return {
        "law_used": law,
        "status": "done",
        **{f"n_{k}": int(v) for k, v in s["counts"].items()},
        "residual_q": med("residual_q"),
        "settling_time": med("settling_time"),
        "chattering_tv": med("chattering_tv"),
        "peak_torque": med("peak_torque"),
        "N_agents": sc.N,
    }


def run_task(task: dict) -> dict:
    """Run one task; never raises: a failure is a row with its error message.

    BLAS is limited to one thread while the task runs (workers run tasks in parallel).

    Parameters
    ----------
    task : dict
        A task's full inputs (an entry of :attr:`SweepSpec.tasks`); ``task["task"]``
        selects certify, synthesize, simulate or montecarlo.

    Returns
    -------
    dict
        ``key``, ``ok``, ``outputs`` (a dict: the task's verdict ``status`` and its
        outputs, named as the result columns of :data:`lagproof.sweep_store.RESULT_COLUMNS`;
        empty for a failure), ``error``, ``wall_seconds``, ``cpu_seconds``, ``worker``,
        ``version``, ``finished`` (ISO 8601 UTC, :func:`utc_now`).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    fn = {
        "certify": _certify_task,
        "synthesize": _synthesize_task,
        "simulate": _simulate_task,
        "montecarlo": _montecarlo_task,
    }[task["task"]]
    try:
        from lagproof.lmi import blas_threads

        with blas_threads(1):
            out, err = fn(task), ""
    except Exception as exc:  # recorded, never lost: the row carries the message
        out = {}
        err = f"{type(exc).__name__}: {exc}\n" + "".join(traceback.format_exc(limit=3))[-1500:]
    return {
        "key": task_key(task),
        "ok": not err,
        "outputs": out,
        "error": err,
        "wall_seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "version": _version(),
        "finished": utc_now(),
    }


def utc_now() -> str:
    """The current time as ISO 8601 in UTC, to the microsecond (sorts as it reads).

    Returns
    -------
    str
        E.g. ``"2026-01-31T12:00:00.000000+00:00"`` (:meth:`datetime.datetime.isoformat`;
        :meth:`datetime.datetime.fromisoformat` reads it back).
    """
    from datetime import UTC, datetime

    return datetime.now(UTC).isoformat(timespec="microseconds")
