"""Parameter sweeps on Dask: certify / synthesize / simulate / Monte Carlo over many scenarios.

``python -m lagproof sweep SPEC.toml --out DIR [--scheduler tcp://HOST:PORT] [--workers K]``

Spec format (every key checked; unknown keys, empty grids and impossible graphs are
errors naming the key)::

    name = "sweep_small"
    seed = 0                      # random sampling and per-task seeds
    base = "example1.toml"        # optional scenario the tasks start from (relative path)

    [grid]                        # cartesian product of the listed values ...
    task = ["certify", "synthesize", "simulate"]
    graph = ["base", "random"]
    N = [4, 8]
    gain_scale = [0.5, 1.0]

    [random]                      # ... and/or a seeded random sample
    samples = 20
    task = ["certify"]            # a list: uniform choice
    N = [8, 16, 32, 64]
    p = {low = 0.05, high = 0.3}  # a table: uniform in [low, high] (integer = true: ints)

    [options]                     # fixed task options (defaults below)
    horizon = 2.0
    replicas = 4

Task parameters (grid/random dimensions or options):

``task``
    ``"certify"`` (fast exact feasibility, :func:`lagproof.certify.certify_feasible`),
    ``"synthesize"`` (:func:`lagproof.synthesis.synthesize`), ``"simulate"`` (one run,
    :class:`lagproof.metrics.ClosedLoopMetrics`), ``"montecarlo"``
    (:func:`lagproof.robustness.monte_carlo`, ``replicas``).
``graph``
    ``"base"`` (the base scenario's), ``"random"`` (:func:`lagproof.graphs.random_leader_graph`
    with ``N``, ``p``, ``n_pinned``, ``graph_seed``), ``"chain"`` (leader → 1 → 2 → … → N),
    ``"ring"`` (directed ring, agent 1 pinned).
``gains``
    ``"base"`` (the base scenario's per-joint gains, for every agent) or ``"scaled"``
    (the same gains with ``K1, K2`` scaled to the graph, see :func:`scaled_gains`);
    ``gain_scale`` multiplies ``K1, K2, β``.
``law``, ``horizon``, ``replicas``, ``family``, ``starts``, ``max_evals``, ``seed``
    Law (3/12/14) of simulate / Monte Carlo tasks, their horizon and replica count,
    the synthesis family and budget, the task's seed.
``arms``
    ``"base"``: the base scenario's arm parameters, repeated cyclically when ``N`` differs.

Each task is keyed by a hash of its inputs (the base scenario's content included).
Results are written incrementally -- ``DIR/parts/part-*.parquet``, one file per batch of
finished tasks, each written atomically -- and consolidated into ``DIR/results.parquet``
(one row per task: inputs, outputs, timings, worker, package version, or the error of a
failed task).  Rerunning with the same ``DIR`` skips every task that already has a row
(finished or failed), so an interrupted sweep resumes and never duplicates a task.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import socket
import time
import tomllib
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lagproof.numbers import read_input, unknown_keys

__all__ = [
    "GRAPHS",
    "OWNED",
    "PARAMETERS",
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

TASKS = ("certify", "synthesize", "simulate", "montecarlo")
GRAPHS = ("base", "random", "chain", "ring")
GAINS = ("base", "scaled")
#: Parameters a task is defined by, with their defaults.
PARAMETERS: dict[str, Any] = {
    "task": "certify",
    "graph": "base",
    "N": None,
    "p": None,
    "n_pinned": 1,
    "graph_seed": None,
    "gains": "base",
    "gain_scale": 1.0,
    "law": None,
    "horizon": 2.0,
    "replicas": 4,
    "family": "per-joint",
    "starts": 2,
    "max_evals": 60,
    "seed": 0,
    "arms": "base",
}
_TOP = {"name", "description", "seed", "base", "grid", "random", "options"}
#: Finished tasks per part file (and at most this many seconds between part files).
PART_ROWS = 25
PART_SECONDS = 10.0


def _version() -> str:
    from lagproof import __version__

    return __version__


# -------------------------------------------------------------------- spec
@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the task list and where it came from.

    Attributes
    ----------
    name : str
        The spec's ``name`` key, else the file's stem (or ``where``).
    tasks : tuple of dict
        Every task's full inputs (parameters + the base scenario), in a fixed order.
    description : str
        The spec's ``description`` key (empty when absent).
    seed : int
        The spec's ``seed``: seeds the random sample and the per-sample graph seeds.
    base_path : str or None
        The ``base`` scenario path as written in the spec (relative to its folder).
    """

    name: str
    tasks: tuple[dict, ...]
    description: str = ""
    seed: int = 0
    base_path: str | None = None


def _registered_law(x: Any) -> bool:
    """Whether ``x`` names a law of the registry (:mod:`lagproof.laws`)."""
    from lagproof.laws import registry

    return isinstance(x, str | int) and not isinstance(x, bool) and str(x) in registry()


def _check_value(key: str, v: Any, where: str) -> None:
    ok = {
        "task": lambda x: x in TASKS,
        "graph": lambda x: x in GRAPHS,
        "gains": lambda x: x in GAINS,
        "N": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 1,
        "p": lambda x: isinstance(x, int | float) and not isinstance(x, bool) and 0 <= x <= 1,
        "n_pinned": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 1,
        "graph_seed": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 0,
        "gain_scale": lambda x: isinstance(x, int | float) and not isinstance(x, bool) and x > 0,
        "law": _registered_law,
        "horizon": lambda x: isinstance(x, int | float) and not isinstance(x, bool) and x > 0,
        "replicas": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 1,
        "family": lambda x: x in ("scalar", "per-joint"),
        "starts": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 1,
        "max_evals": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 1,
        "seed": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 0,
        "arms": lambda x: x == "base",
    }[key]
    if not ok(v):
        raise ValueError(f"{where}: invalid value {v!r} for {key}")


def _plain(x: Any) -> Any:
    from decimal import Decimal

    if isinstance(x, Decimal):
        return float(x)
    if isinstance(x, list):
        return [_plain(v) for v in x]
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    return x


def _graph_of(t: dict, base: dict | None) -> Any:
    """The LeaderGraph of a task (raises ValueError for impossible graphs)."""
    from lagproof.graphs import LeaderGraph, random_leader_graph
    from lagproof.scenario import scenario_from_dict

    kind = t["graph"]
    if kind == "base":
        if base is None:
            raise ValueError("graph = 'base' needs a base scenario")
        return scenario_from_dict(base, "base").graph
    N = t["N"]
    if N is None:
        raise ValueError(f"graph = {kind!r} needs N")
    if kind == "random":
        p = t["p"] if t["p"] is not None else min(0.3, 3.0 / N)
        if t["n_pinned"] > N:
            raise ValueError(f"n_pinned = {t['n_pinned']} exceeds N = {N}")
        return random_leader_graph(N, int(t["graph_seed"] or 0), p=p, n_pinned=t["n_pinned"])
    if kind == "chain":
        return LeaderGraph.from_edges(N, [(i, i + 1) for i in range(N)])
    edges = [(i, i % N + 1) for i in range(1, N + 1)] if N > 1 else []
    return LeaderGraph.from_edges(N, edges, [1])


def expand(data: dict, where: str = "spec", base_dir: Path | None = None) -> SweepSpec:
    """Validate a spec dict and expand it into its tasks (see the module docstring).

    The grid points (cartesian product of ``[grid]``) come first, then the ``[random]``
    samples drawn with ``np.random.default_rng([seed, 7])``; every point is completed with
    :data:`PARAMETERS` defaults and ``[options]``, its graph is built once to reject
    impossible ones, and duplicates (same :func:`task_key`) are dropped.

    Parameters
    ----------
    data : dict
        The spec as read from TOML: top-level keys ``name``, ``description``, ``seed``,
        ``base``, ``grid``, ``random``, ``options``.
    where : str
        Name used in error messages and as the default spec name.
    base_dir : Path or None
        Folder a relative ``base`` path is resolved against (``None``: the current
        directory).

    Returns
    -------
    SweepSpec
        The validated spec with its expanded tasks, each carrying the base scenario.

    Raises
    ------
    ValueError
        ``"WHERE: ..."`` naming the offending key (unknown key, empty grid, missing base,
        impossible graph, ...).
    """
    if not isinstance(data, dict):
        raise ValueError(f"{where}: spec must be a table")
    data = _plain(data)
    bad = set(data) - _TOP
    if bad:
        raise ValueError(f"{where}: {unknown_keys(bad, _TOP, 'top level')}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"{where}: seed must be a non-negative integer, got {seed!r}")
    base = None
    base_path = data.get("base")
    if base_path is not None:
        if not isinstance(base_path, str):
            raise ValueError(f"{where}: base must be a path string")
        p = Path(base_path)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        try:
            raw = read_input(p)
            base = _plain(tomllib.loads(raw.decode("utf-8")))
            # the base passes the certify gate (bounded numbers, exact H, canonical keys)
            from lagproof.numbers import load_toml
            from lagproof.scenario import exact_graph

            exact = load_toml(raw, p.name)
            if "graph" in exact:
                exact_graph(exact["graph"], p.name)
        except FileNotFoundError as exc:
            raise ValueError(f"{where}: base scenario {base_path!r} not found") from exc
        except (UnicodeDecodeError, IsADirectoryError) as exc:
            raise ValueError(f"{where}: base scenario {base_path!r}: {exc}") from exc
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{where}: base scenario {base_path!r}: invalid TOML ({exc})") from exc
        from lagproof.scenario import scenario_from_dict

        scenario_from_dict(base, Path(base_path).name)  # validates every key
    if "grid" not in data and "random" not in data:
        raise ValueError(f"{where}: give [grid] and/or [random]")
    options = data.get("options", {})
    if not isinstance(options, dict):
        raise ValueError(f"{where}: [options] must be a table")
    for k, v in options.items():
        if k not in PARAMETERS:
            raise ValueError(f"{where}: {unknown_keys([k], PARAMETERS, '[options]')}")
        _check_value(k, v, f"{where}: [options].{k}")
    points: list[dict] = []
    if "grid" in data:
        g = data["grid"]
        if not isinstance(g, dict) or not g:
            raise ValueError(f"{where}: [grid] must be a non-empty table of lists")
        for k, vals in g.items():
            if k not in PARAMETERS:
                raise ValueError(f"{where}: {unknown_keys([k], PARAMETERS, '[grid]')}")
            if not isinstance(vals, list):
                raise ValueError(f"{where}: [grid].{k} must be a list of values")
            if not vals:
                raise ValueError(f"{where}: [grid].{k} is empty (the grid has no points)")
            for v in vals:
                _check_value(k, v, f"{where}: [grid].{k}")
        keys = list(g)
        for combo in itertools.product(*(g[k] for k in keys)):
            points.append(dict(zip(keys, combo, strict=True)))
    if "random" in data:
        r = data["random"]
        if not isinstance(r, dict):
            raise ValueError(f"{where}: [random] must be a table")
        n = r.get("samples")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"{where}: [random].samples must be a positive integer, got {n!r}")
        dims = {k: v for k, v in r.items() if k != "samples"}
        rng = np.random.default_rng([seed, 7])
        for k, v in dims.items():
            if k not in PARAMETERS:
                raise ValueError(
                    f"{where}: unknown key {k!r} in [random]; allowed: {sorted(PARAMETERS)}"
                )
            if isinstance(v, list):
                if not v:
                    raise ValueError(f"{where}: [random].{k} is empty (nothing to choose from)")
                for x in v:
                    _check_value(k, x, f"{where}: [random].{k}")
            elif isinstance(v, dict):
                badk = set(v) - {"low", "high", "integer"}
                if badk or "low" not in v or "high" not in v:
                    raise ValueError(f"{where}: [random].{k} must be {{low, high(, integer)}}")
                if not v["low"] <= v["high"]:
                    raise ValueError(f"{where}: [random].{k}: low > high")
            else:
                raise ValueError(f"{where}: [random].{k} must be a list (choice) or {{low, high}}")
        for i in range(n):
            pt: dict = {}
            for k, v in dims.items():
                if isinstance(v, list):
                    pt[k] = v[int(rng.integers(len(v)))]
                elif v.get("integer"):
                    pt[k] = int(rng.integers(int(v["low"]), int(v["high"]) + 1))
                else:
                    pt[k] = float(rng.uniform(v["low"], v["high"]))
                _check_value(k, pt[k], f"{where}: [random].{k}")
            # every random sample gets its own graph unless a graph seed is given
            pt.setdefault("graph_seed", int(np.random.default_rng([seed, 11, i]).integers(2**31)))
            points.append(pt)
    tasks = []
    seen: set[str] = set()
    base_N = None
    if base is not None:
        from lagproof.scenario import scenario_from_dict

        base_N = scenario_from_dict(base, "base").N
    for pt in points:
        t = {**PARAMETERS, **options, **pt}
        if t["law"] is not None:
            t["law"] = str(t["law"])
        if t["graph"] == "base":  # the base graph: N is the base's, graph knobs do not apply
            t.update(N=base_N, p=None, n_pinned=1, graph_seed=None)
        if t["graph"] != "base" and t["N"] is None:
            raise ValueError(
                f"{where}: graph = {t['graph']!r} needs N (in [grid], [random] or [options])"
            )
        if base is None:
            raise ValueError(f"{where}: tasks need a base scenario (top-level key 'base')")
        try:
            _graph_of(t, base)
        except ValueError as exc:
            raise ValueError(f"{where}: impossible graph {_describe(t)}: {exc}") from exc
        t["base"] = base
        k = task_key(t)
        if k not in seen:  # a grid may name the same task twice (e.g. N with the base graph)
            seen.add(k)
            tasks.append(t)
    name = data.get("name", where)
    return SweepSpec(str(name), tuple(tasks), str(data.get("description", "")), seed, base_path)


def _describe(t: dict) -> str:
    keys = ("task", "graph", "N", "p", "n_pinned", "graph_seed")
    return "(" + ", ".join(f"{k}={t[k]!r}" for k in keys if t.get(k) is not None) + ")"


def spec_from_dict(data: dict, where: str = "spec", base_dir: Path | None = None) -> SweepSpec:
    """Alias of :func:`expand` (validate + expand a spec dict).

    Parameters
    ----------
    data : dict
        The spec as read from TOML.
    where : str
        Name used in error messages and as the default spec name.
    base_dir : Path or None
        Folder a relative ``base`` path is resolved against.

    Returns
    -------
    SweepSpec
        ``expand(data, where, base_dir)``.
    """
    return expand(data, where, base_dir)


def load_spec(path: Path | str) -> SweepSpec:
    """Read and expand a spec TOML (``base`` is relative to the spec's folder).

    Parameters
    ----------
    path : path-like
        The spec TOML file.

    Returns
    -------
    SweepSpec
        The expanded spec, named by its ``name`` key or else the file's stem.

    Raises
    ------
    ValueError
        ``"FILE: ..."`` for a missing file, invalid TOML or a bad key (see :func:`expand`).
    """
    path = Path(path)
    try:
        data = tomllib.loads(read_input(path).decode("utf-8"))
    except FileNotFoundError as exc:
        raise ValueError(f"{path.name}: file not found") from exc
    except IsADirectoryError as exc:
        raise ValueError(f"{path.name}: is a directory, not a sweep spec") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path.name}: not UTF-8 text ({exc})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path.name}: invalid TOML ({exc})") from exc
    spec = expand(data, path.name, path.parent)
    if "name" not in data:
        spec = SweepSpec(path.stem, spec.tasks, spec.description, spec.seed, spec.base_path)
    return spec


def task_key(task: dict) -> str:
    """SHA-256 (first 16 hex digits) of the canonical JSON of a task's inputs.

    Parameters
    ----------
    task : dict
        A task's full inputs (an entry of :attr:`SweepSpec.tasks`, base scenario
        included); keys are sorted and non-JSON values stringified.

    Returns
    -------
    str
        16 lowercase hex digits, identical for identical inputs (the resume key).
    """
    blob = json.dumps(task, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


# ------------------------------------------------------------------- tasks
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
        "margin_lower_bound": None if c is None else float(c.margin_lower_bound),
        "P_lower_bound": None if c is None else float(c.P_lower_bound),
        "N_agents": sc.N,
        # the exact certificate: a resumed sweep re-checks it before keeping the row
        "certificate": None if c is None else c.to_json(),
    }


def _certify_problem(t: dict) -> Any:
    """The exact problem a certify task certifies (as :func:`_certify_task` builds it)."""
    from lagproof.certify import ExactProblem
    from lagproof.lmi import Gains
    from lagproof.scenario import scenario_from_dict

    sc = scenario_from_dict(_scenario_dict(t), "task")
    g = Gains(sc.gains.K1, sc.gains.K2, sc.gains.beta)
    return ExactProblem.from_floats(sc.graph.H, g, *_forms(t))


def reverified(row: dict, task: dict) -> bool:
    """Whether a recorded row may be kept on resume without recomputing it.

    Nothing read back is trusted: the row's input columns must be exactly those of the
    current spec's task with its key, its status columns must agree with its outputs,
    and a row that claims a proof is kept only when that proof re-checks exactly — a
    certify row's certificate against the task's own problem, with the margins, N and
    status the row reports; a synthesize row that claims a proof is always recomputed
    (its certificate is not stored).  Rows of simulation tasks (numbers that only a rerun
    could confirm) are kept when consistent.

    Parameters
    ----------
    row : dict
        A row as read from the folder.
    task : dict
        The task of the current spec with the row's key.

    Returns
    -------
    bool
        ``False``: the row is dropped and its task recomputed.
    """
    expected = _row(task, _PLACEHOLDER)
    if any(row.get(k) != expected[k] for k in ("task", *_INPUT_COLS[1:], "inputs")):
        return False
    try:
        out = json.loads(row.get("outputs") or "{}")
    except (TypeError, ValueError):
        return False
    if not isinstance(out, dict):
        return False
    claims_proof = bool(out.get("proven")) or row.get("result") == "proven"
    if row.get("status") == "failed":
        return out == {} and row.get("result") is None and bool(row.get("error"))
    if (
        row.get("status") != "done"
        or row.get("error")
        or row.get("result") != str(out.get("status", ""))
    ):
        return False
    kind = task.get("task")
    if kind == "synthesize":
        return not claims_proof
    if kind != "certify":
        return True
    if not claims_proof:
        # a certify row without a proof says so consistently; nothing to re-check
        return out.get("proven") is False and out.get("certificate") is None
    from lagproof.certify import Certificate, check_certificate
    from lagproof.certify.feasible import FEASIBILITY_ROUTES

    try:
        cert = Certificate.from_json(out["certificate"])
        ok = check_certificate(cert, expected=_certify_problem(task)).valid
    except Exception:  # a damaged or forged certificate is not a proof
        return False
    allowed = {
        "status",
        "proven",
        "route",
        "margin_lower_bound",
        "P_lower_bound",
        "N_agents",
        "certificate",
    }
    return (
        ok
        and set(out) == allowed
        and out["status"] == "proven"
        and out["proven"] is True
        and isinstance(out["route"], str)
        and out["route"].split("(", 1)[0] in FEASIBILITY_ROUTES
        and out["margin_lower_bound"] == float(cert.margin_lower_bound)
        and out["P_lower_bound"] == float(cert.P_lower_bound)
        and out["N_agents"] == cert.problem.N
    )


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
    f = lambda x: None if x is None else float(x)  # noqa: E731
    return {
        "status": "proven" if res.proven else "not_proven",
        "proven": res.proven,
        "reference_certified": f(res.reference_certified),
        "best_certified": f(res.certified),
        "ratio": res.improvement,
        "best_gains": json.dumps(res.to_json()["best"]["gains"]),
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
        "status",
        "residual_q",
        "residual_dq",
        "settling_time",
        "chattering_tv",
        "chattering_hf",
        "peak_torque",
    )
    return {"law": setup.law.equation, **{k: row[k] for k in keep}, "N_agents": sc.N}


def _montecarlo_task(t: dict) -> dict:
    from lagproof.robustness import monte_carlo

    sc, setup = _setup_of(t)
    res = monte_carlo(setup, sc.perturbations, int(t["replicas"]), seed=t["seed"])
    law = setup.law.equation
    s = res.summary["laws"][law]
    med = lambda m: None if s["distributions"][m] is None else s["distributions"][m]["q50"]  # noqa: E731
    return {
        "law": law,
        "status": "done",
        **{f"n_{k}": v for k, v in s["counts"].items()},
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
        ``key``, ``ok``, ``outputs`` (JSON string), ``error``, ``wall_seconds``,
        ``cpu_seconds``, ``worker``, ``version``, ``finished`` (UNIX time).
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
        "outputs": json.dumps(out, default=_json_default),
        "error": err,
        "wall_seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "version": _version(),
        "finished": time.time(),
    }


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    return str(x)


# ------------------------------------------------------------------ results
_INPUT_COLS = ("task", "graph", "N", "p", "n_pinned", "graph_seed", "gains", "gain_scale", "law")


#: What a sweep writes in its output folder (``--out`` may hold nothing else).
OWNED = ("results.parquet", "parts/", "sweep.json")


#: A result placeholder: :func:`_row` of it gives a task's input columns (for re-checking).
_PLACEHOLDER = {
    "key": "",
    "ok": True,
    "outputs": "{}",
    "error": "",
    "wall_seconds": 0.0,
    "cpu_seconds": 0.0,
    "worker": "",
    "version": "",
    "finished": 0.0,
}


def _row(task: dict, res: dict) -> dict:
    inputs = {k: v for k, v in task.items() if k != "base"}
    row = {k: (None if task[k] is None else task[k]) for k in _INPUT_COLS}
    row = {k: (str(v) if k == "law" and v is not None else v) for k, v in row.items()}
    for k in ("p", "gain_scale"):
        row[k] = None if row[k] is None else float(row[k])
    out = json.loads(res["outputs"])
    return {
        "key": res["key"],
        **row,
        "status": "done" if res["ok"] else "failed",
        "inputs": json.dumps(inputs, sort_keys=True, default=_json_default),
        "outputs": res["outputs"],
        "result": None if not res["ok"] else str(out.get("status", "")),
        "error": res["error"],
        "wall_seconds": float(res["wall_seconds"]),
        "cpu_seconds": float(res["cpu_seconds"]),
        "worker": res["worker"],
        "version": res["version"],
        "finished": float(res["finished"]),
    }


def _schema() -> Any:
    import pyarrow as pa

    s, f, i = pa.string(), pa.float64(), pa.int64()
    return pa.schema(
        [
            ("key", s),
            ("task", s),
            ("graph", s),
            ("N", i),
            ("p", f),
            ("n_pinned", i),
            ("graph_seed", i),
            ("gains", s),
            ("gain_scale", f),
            ("law", s),
            ("status", s),
            ("inputs", s),
            ("outputs", s),
            ("result", s),
            ("error", s),
            ("wall_seconds", f),
            ("cpu_seconds", f),
            ("worker", s),
            ("version", s),
            ("finished", f),
        ]
    )


def _write_table(rows: Sequence[dict], target: Path) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from lagproof._atomic import atomic_path

    schema = _schema()
    table = pa.Table.from_pylist(list(rows), schema=schema)
    # a fresh temporary name (mkstemp, O_EXCL): never a path planted in the folder
    with atomic_path(target) as tmp:
        pq.write_table(table, tmp)
    return target


#: Seconds ``--scheduler`` may take to prove it is a Dask scheduler (connect, handshake,
#: identity) before the sweep is refused (exit 2).
SCHEDULER_PROBE_SECONDS = 10.0


class SchedulerError(ValueError):
    """``--scheduler`` is not the address of a reachable Dask scheduler (exit 2)."""


def probe_scheduler(address: str, timeout: float = SCHEDULER_PROBE_SECONDS) -> str:
    """Check, within ``timeout`` seconds, that ``address`` is a Dask scheduler.

    The address must be ``tcp://HOST:PORT`` (or ``tls://``); then a TCP connection, the
    Dask comm handshake and the scheduler's ``identity`` reply (``type == "Scheduler"``)
    must all arrive in time: a closed port, an HTTP server or a silent listener is
    refused at once or after ``timeout``, never waited on.

    Parameters
    ----------
    address : str
    timeout : float

    Returns
    -------
    str
        The scheduler's own address from its identity.

    Raises
    ------
    SchedulerError
        Naming the address, what failed and the fix.
    """
    import asyncio
    import re

    m = re.fullmatch(r"(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})", address or "")
    if not m or not 0 < int(m.group(3)) < 65536:
        raise SchedulerError(
            f"--scheduler: {address!r} is not tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786, "
            "the address `dask scheduler` prints)"
        )
    host, port = m.group(2).strip("[]"), int(m.group(3))
    fix = "start one with `dask scheduler` (and `dask worker ADDRESS`), or omit --scheduler"
    try:  # the cheap part first: is anything listening?
        socket.create_connection((host, port), timeout=min(timeout, 5.0)).close()
    except OSError as exc:
        raise SchedulerError(f"--scheduler: nothing answers at {address} ({exc}); {fix}") from exc

    async def identity() -> dict:
        from distributed.comm import connect

        comm = await connect(address, timeout=timeout, handshake_overrides=None)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            await comm.close()

    from concurrent.futures import ThreadPoolExecutor

    try:  # a thread of its own: asyncio.run would fail inside a running event loop
        with ThreadPoolExecutor(1) as pool:
            ident = pool.submit(asyncio.run, asyncio.wait_for(identity(), timeout)).result()
    except Exception as exc:  # timeout, a protocol error: not a Dask scheduler
        why = "no Dask reply" if isinstance(exc, TimeoutError) else type(exc).__name__
        raise SchedulerError(
            f"--scheduler: {address} is not a Dask scheduler ({why} within {timeout:g} s); {fix}"
        ) from exc
    if not isinstance(ident, dict) or ident.get("type") != "Scheduler":
        raise SchedulerError(f"--scheduler: {address} answered, but not as a Dask scheduler; {fix}")
    return str(ident.get("address", address))


class SweepResumeError(ValueError):
    """A sweep folder that cannot be resumed (damaged, foreign or forged); says how to recover."""


#: Format of the folder's ``sweep.json`` (which spec the folder belongs to).
MARKER_FORMAT = "lagproof-sweep-1"


def spec_digest(keys: Sequence[str]) -> str:
    """SHA-256 of a spec's sorted task keys: which sweep a folder belongs to.

    Parameters
    ----------
    keys : sequence of str

    Returns
    -------
    str
    """
    return hashlib.sha256("\n".join(sorted(set(keys))).encode()).hexdigest()


def read_results(outdir: Path | str, keys: Sequence[str] | None = None) -> list[dict]:
    """Every row recorded in ``outdir`` (``results.parquet`` and part files), one per key.

    Parameters
    ----------
    outdir : path-like
        A sweep's output directory (may hold neither file yet).
    keys : sequence of str, optional
        The task keys of the current spec: a row with another key (or none) makes the
        folder foreign or damaged.

    Returns
    -------
    list of dict
        The rows (as from :func:`run_task`), the first found per ``key`` (consolidated
        results before part files), sorted by ``finished`` time; empty when nothing is
        recorded.

    Raises
    ------
    SweepResumeError
        A file that is not a readable results table of this format, a row without a key,
        or (with ``keys``) a row of another spec; the message names the file and the fix.
    """
    import pyarrow.parquet as pq

    outdir = Path(outdir)
    rows: dict[str, dict] = {}
    files = []
    if (outdir / "results.parquet").exists():
        files.append(outdir / "results.parquet")
    files += (
        sorted((outdir / "parts").glob("part-*.parquet")) if (outdir / "parts").exists() else []
    )
    want = set(_schema().names)
    allowed = None if keys is None else set(keys)
    for f in files:
        if f.is_symlink() or not f.is_file():
            raise SweepResumeError(f"{f}: not a regular file; remove it or use another --out")
        try:
            table = pq.read_table(f)
        except Exception as exc:  # pyarrow raises several types for damaged files
            raise SweepResumeError(
                f"{f}: not a readable results table ({type(exc).__name__}: {exc}); delete it "
                "to recompute the tasks it held, or use another --out"
            ) from exc
        if set(table.column_names) != want:
            raise SweepResumeError(
                f"{f}: columns {sorted(table.column_names)} are not those of a lagproof sweep; "
                "delete it or use another --out"
            )
        for r in table.to_pylist():
            key = r.get("key")
            if not isinstance(key, str) or not key:
                raise SweepResumeError(
                    f"{f}: a row without a task key (damaged or edited); delete the file to "
                    "recompute its tasks"
                )
            if allowed is not None and key not in allowed:
                raise SweepResumeError(
                    f"{f}: row {key} is not a task of this spec (a folder of another sweep); "
                    "use another --out"
                )
            rows.setdefault(key, r)
    return sorted(rows.values(), key=lambda r: r["finished"] or 0.0)


def _check_parts(parts: Path) -> None:
    """``parts/`` may hold only this format's part files (regular files, no links)."""
    if parts.is_symlink() or (parts.exists() and not parts.is_dir()):
        raise SweepResumeError(f"{parts} is not a plain folder; remove it or use another --out")
    if not parts.is_dir():
        return
    for p in parts.iterdir():
        if (
            p.is_symlink()
            or not p.is_file()
            or not (
                (p.name.startswith("part-") and p.name.endswith(".parquet"))
                or p.name.startswith(".")
            )
        ):
            raise SweepResumeError(
                f"{p}: not a part file of this sweep (links and other files are never read or "
                "deleted); remove it or use another --out"
            )


def _check_marker(outdir: Path, name: str, digest: str) -> None:
    """Refuse a folder of another spec; write the marker of this one (atomically)."""
    from lagproof._atomic import atomic_write_text

    marker = outdir / "sweep.json"
    if marker.exists() or marker.is_symlink():
        if marker.is_symlink() or not marker.is_file():
            raise SweepResumeError(f"{marker}: not a regular file; remove it or use another --out")
        try:
            d = json.loads(read_input(marker).decode("utf-8"))
            ok = isinstance(d, dict) and d.get("format") == MARKER_FORMAT
        except (ValueError, UnicodeDecodeError):
            ok = False
        if not ok:
            raise SweepResumeError(
                f"{marker}: not a lagproof sweep marker (damaged); use another --out"
            )
        if d.get("spec_sha256") != digest:
            raise SweepResumeError(
                f"{outdir} holds results of sweep {d.get('spec')!r}, another spec than "
                f"{name!r} (spec hash {str(d.get('spec_sha256'))[:12]} vs {digest[:12]}); "
                "use another --out"
            )
        return
    if (outdir / "results.parquet").exists() or any((outdir / "parts").glob("*.parquet")):
        raise SweepResumeError(
            f"{outdir} holds sweep results without a sweep.json marker (another or an older "
            "sweep); use another --out"
        )
    outdir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(
        marker,
        json.dumps({"format": MARKER_FORMAT, "spec": name, "spec_sha256": digest}, indent=1) + "\n",
    )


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
    _check_marker(outdir, spec.name, spec_digest(list(keyed)))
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
            _write_table(buf, outdir / "parts" / f"part-{n_parts:05d}-{os.getpid()}.parquet")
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
                            "outputs": "{}",
                            "error": f"{type(exc).__name__}: {exc}",
                            "wall_seconds": math.nan,
                            "cpu_seconds": math.nan,
                            "worker": "",
                            "version": _version(),
                            "finished": time.time(),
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
    rows = sorted([*kept, *new_rows], key=lambda r: r["finished"] or 0.0)
    target = _write_table(rows, outdir / "results.parquet")
    for p in (outdir / "parts").glob("part-*.parquet"):
        p.unlink()  # consolidated into results.parquet (written first, atomically)
    return SweepOutcome(
        target, done, failed, skipped, time.perf_counter() - t_start, rows, rejected
    )
