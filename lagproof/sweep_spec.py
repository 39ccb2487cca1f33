"""Sweep specs: a spec TOML validated and expanded into its tasks (:mod:`lagproof.sweep`).

Holds the spec format: :class:`SweepSpec`, :func:`expand` (alias :func:`spec_from_dict`),
:func:`load_spec`, the task parameters and their defaults (:data:`PARAMETERS`), the graphs
a task may name (:func:`_graph_of`) and :func:`task_key`, the hash of a task's inputs that
keys its result row.  Running a task is :mod:`lagproof.sweep_tasks`, recording and resuming
:mod:`lagproof.sweep_store`, the Dask run :func:`lagproof.sweep.run_sweep`.  No equation of
the paper is computed here; the ``law`` parameter names the law (3), (12) or (14) of a task
by the registry of :mod:`lagproof.laws`.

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
    (the same gains with ``K1, K2`` scaled to the graph, see
    :func:`lagproof.sweep_tasks.scaled_gains`);
    ``gain_scale`` multiplies ``K1, K2, β``.
``law``, ``horizon``, ``replicas``, ``family``, ``starts``, ``max_evals``, ``seed``
    Law (3/12/14) of simulate / Monte Carlo tasks, their horizon and replica count,
    the synthesis family and budget, the task's seed.
``arms``
    ``"base"``: the base scenario's arm parameters, repeated cyclically when ``N`` differs.

Each task is keyed by a hash of its inputs, the base scenario's content included
(:func:`task_key`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lagproof.numbers import read_input, unknown_keys

__all__ = [
    "GAINS",
    "GRAPHS",
    "PARAMETERS",
    "TASKS",
    "SweepSpec",
    "expand",
    "load_spec",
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


#: Integers a spec may give: what the results' int64 columns hold.
_INT64 = (-(2**63), 2**63 - 1)


def _int(x: Any, low: int) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and low <= x <= _INT64[1]


def _real(x: Any) -> bool:
    """A number that is a finite float (a huge integer or ``inf`` is not)."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


def _check_value(key: str, v: Any, where: str) -> None:
    ok = {
        "task": lambda x: x in TASKS,
        "graph": lambda x: x in GRAPHS,
        "gains": lambda x: x in GAINS,
        "N": lambda x: _int(x, 1),
        "p": lambda x: _real(x) and 0 <= x <= 1,
        "n_pinned": lambda x: _int(x, 1),
        "graph_seed": lambda x: _int(x, 0),
        "gain_scale": lambda x: _real(x) and x > 0,
        "law": _registered_law,
        "horizon": lambda x: _real(x) and x > 0,
        "replicas": lambda x: _int(x, 1),
        "family": lambda x: x in ("scalar", "per-joint"),
        "starts": lambda x: _int(x, 1),
        "max_evals": lambda x: _int(x, 1),
        "seed": lambda x: _int(x, 0),
        "arms": lambda x: x == "base",
    }[key]
    if not ok(v):
        from lagproof.numbers import short

        raise ValueError(
            f"{where}: invalid value {short(v)} for {key} (numbers must be finite, integers "
            f"at most {_INT64[1]})"
        )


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
                for end in ("low", "high"):
                    if not _real(v[end]) or abs(float(v[end])) > _INT64[1]:
                        from lagproof.numbers import short

                        raise ValueError(
                            f"{where}: [random].{k}.{end} must be a finite number, got "
                            f"{short(v[end])}"
                        )
                if not isinstance(v.get("integer", False), bool):
                    raise ValueError(f"{where}: [random].{k}.integer must be true or false")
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
