"""The exact reader of scenario files: every number a rational, for ``certify``.

``python -m lagproof certify`` proves Theorem 1's LMI in exact arithmetic, so a scenario's
graph, gains and optional ``P`` are read as :class:`fractions.Fraction` (a decimal ``0.08``
is exactly ``2/25``), bounded in size and magnitude before any work
(:func:`read_exact`).  :func:`lagproof.scenario.load_scenario`, the one reader of the
format, runs it first and adds the simulation sections (:mod:`lagproof.scenario.simulation`),
whose graph is this reader's (:func:`_graph`), so every command sees the same numbers.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from lagproof.certify import ExactProblem
from lagproof.certify.exact import h_structure_errors
from lagproof.cost import entry_bits, require_affordable
from lagproof.graphs import LeaderGraph
from lagproof.lmi import FORMS, LYAPUNOV_FORMS, NORMALISATIONS
from lagproof.numbers import TomlFloat, load_toml, parse_exact, read_input, short, unknown_keys
from lagproof.scenario.model import LMISection, Scenario

__all__ = ["GOALS", "margin_route", "read_exact"]

#: ``[lmi].goal``: maximise the margin, or only prove feasibility (fast route).
GOALS = ("margin", "feasibility")

#: Relative accuracy of the margin ``t`` on the ``"margin"`` route (duality-gap bound of
#: :func:`lagproof.lmi.maximise_margin_barrier`; floating point, the proof is exact).
MARGIN_RTOL = 1e-8

#: Magnitudes a nonzero scenario number may have: the solver works in floating point,
#: where products of a few such numbers (Φ has cubic terms) must stay finite and nonzero.
VALUE_MIN, VALUE_MAX = Fraction(1, 10**30), Fraction(10**30)

#: Digits a scenario rational may have in its numerator and denominator (exact value).
SCENARIO_DIGITS = 200
_MAX_SCENARIO_BITS = int(SCENARIO_DIGITS * 3.3219280948873626) + 1

_AGENT_KEY = re.compile(r"[1-9][0-9]{0,15}")

_KEYS = {
    # + the simulation sections of lagproof.scenario (checked there, see read_exact)
    None: {"graph", "gains", "lmi", "name", "description", "arms", "leader", "disturbance"}
    | {"initial", "law", "simulation", "perturbations"},
    "graph": {"N", "edges", "pinned", "adjacency", "pinning", "H"},
    "gains": {"n", "K1", "K2", "beta", "K3"},
    "lmi": {"form", "lyapunov", "normalisation", "structured", "decimals", "P", "goal"},
}


def margin_route(normalisation: Any = "joint", structured: Any = True) -> str:
    """The solver route of the margin goal: ``"margin"`` or ``"margin-sdp"``.

    ``"margin"`` (normalisation ``"joint"`` on the joint blocks, the default) is
    :func:`lagproof.lmi.maximise_margin_barrier`, whose only dense object is the Newton
    matrix of the ``N(N+1)/2`` entries of P; the other normalisations and the full
    ``2nN`` form need cvxpy + Clarabel (:func:`lagproof.lmi.maximise_margin`), whose dense
    ``(2N²)²`` scaling blocks grow like ``n N⁴`` with a large constant (``lagproof.cost``).

    Parameters
    ----------
    normalisation : str
        ``[lmi].normalisation`` (unvalidated values are mapped to ``"margin-sdp"``; the
        loader rejects them afterwards).
    structured : bool
        ``[lmi].structured``.

    Returns
    -------
    str
    """
    return "margin" if normalisation == "joint" and structured is True else "margin-sdp"


def _err(where: str, msg: str) -> ValueError:
    return ValueError(f"{where}: {msg}")


def _check_keys(table: dict, section: str | None, where: str) -> None:
    unknown = set(table) - _KEYS[section]
    if unknown:
        label = f"[{section}]" if section else "top level"
        raise _err(where, unknown_keys(unknown, _KEYS[section], label))


def _is_number(x: Any) -> bool:
    return isinstance(x, int | TomlFloat | str) and not isinstance(x, bool)


def _number(x: Any, key: str) -> Fraction:
    """Exact rational of a TOML number or numeric string, as written (bounded parsing).

    Every digit is kept (:func:`lagproof.numbers.parse_exact`, which also enforces the
    digit and exponent limits); nonzero magnitudes must lie in
    [:data:`VALUE_MIN`, :data:`VALUE_MAX`] because the solver works in floats.
    """
    if not _is_number(x):
        raise ValueError(f"{key}: expected a number, got {short(x)}")
    v = parse_exact(x, key)
    if max(v.numerator.bit_length(), v.denominator.bit_length()) > _MAX_SCENARIO_BITS:
        raise ValueError(
            f"{key}: {short(x)} has more than {SCENARIO_DIGITS} digits in its numerator or "
            "denominator; round it (exact arithmetic cost grows with the digits)"
        )
    if v and not VALUE_MIN <= abs(v) <= VALUE_MAX:
        raise ValueError(
            f"{key}: {short(x)} is outside the supported magnitudes 1e-30 .. 1e30 "
            "(the solver works in floating point); rescale the problem"
        )
    return v


def _matrix(x: Any, key: str) -> list[list[Fraction]]:
    if not isinstance(x, list) or not x or not all(isinstance(r, list) for r in x):
        raise ValueError(f"{key}: expected a non-empty list of rows")
    return [[_number(v, f"{key}[{i}][{j}]") for j, v in enumerate(r)] for i, r in enumerate(x)]


def _gain(x: Any, key: str, N: int, n: int) -> list[list[Fraction]]:
    scale = Fraction(1)
    if isinstance(x, dict):
        bad = set(x) - {"scale", "values"}
        if bad or "values" not in x:
            raise ValueError(
                f"{key}: a table needs 'values' (and optional 'scale'), got {sorted(x)}"
            )
        scale = _number(x.get("scale", 1), f"{key}.scale")
        x = x["values"]
        key = f"{key}.values"
    if _is_number(x):
        rows = [[_number(x, key)] * n for _ in range(N)]
    elif isinstance(x, list) and x and all(not isinstance(v, list) for v in x):
        if len(x) != n:
            raise ValueError(f"{key}: per-joint gains need n = {n} values, got {len(x)}")
        v = [_number(e, f"{key}[{j}]") for j, e in enumerate(x)]
        rows = [list(v) for _ in range(N)]
    else:
        rows = _matrix(x, key)
        if len(rows) != N or any(len(r) != n for r in rows):
            raise ValueError(f"{key}: per-agent gains must be N x n = {N} x {n}")
    out = [[scale * v for v in r] for r in rows]
    for i, r in enumerate(out):
        for j, v in enumerate(r):
            if v <= 0:
                raise ValueError(
                    f"{key}: gains must be positive definite (all entries > 0); entry "
                    f"[{i}][{j}] is {v}: write a positive value"
                )
    return out


def _vector(x: Any, key: str, N: int) -> list[Fraction]:
    if not isinstance(x, list) or any(isinstance(v, list | dict) for v in x):
        raise ValueError(f"{key}: expected a list of {N} numbers, got {short(x)}")
    if len(x) != N:
        raise ValueError(f"{key}: expected {N} values (one per follower), got {len(x)}")
    return [_number(v, f"{key}[{i}]") for i, v in enumerate(x)]


def _agent(x: Any, key: str) -> int:
    """An agent id: a TOML integer (``1.0``, ``"1"`` or ``true`` are refused, not coerced)."""
    if isinstance(x, bool) or not isinstance(x, int):
        raise ValueError(f"{key}: agent ids must be integers 0..N (0 = leader), got {short(x)}")
    return x


def _exact_H(A: list[list[Fraction]], b: list[Fraction]) -> list[list[Fraction]]:
    """``H = L + B`` exactly (a_ij > 0: agent i receives from j; eq. of Sect. 2)."""
    N = len(b)
    return [
        [
            (sum(A[i][k] for k in range(N) if k != i) + b[i]) if i == j else -A[i][j]
            for j in range(N)
        ]
        for i in range(N)
    ]


def _graph(t: dict, where: str) -> tuple[LeaderGraph, list[list[Fraction]]]:
    """The validated graph and its exact ``H`` (built from the rational weights)."""
    _check_keys(t, "graph", where)
    kinds = [k for k in ("edges", "adjacency", "H") if k in t]
    if len(kinds) != 1:
        raise _err(where, "[graph] needs exactly one of 'edges', 'adjacency', 'H'")
    try:
        if kinds[0] == "H":
            H = _matrix(t["H"], "[graph].H")
            if any(len(r) != len(H) for r in H):
                raise ValueError(f"[graph].H must be square, got {len(H)} rows")
            # exactly, before the float reconstruction (which treats |h| < 1e-12 as 0)
            errs = h_structure_errors(H, "[graph].H")
            if errs:
                raise ValueError("; ".join(errs) + "; write H = L + B of your graph")
            return LeaderGraph.from_H(np.array(H, dtype=float)), H
        if kinds[0] == "adjacency":
            if "pinning" not in t:
                raise ValueError("[graph].pinning is required with adjacency")
            A = _matrix(t["adjacency"], "[graph].adjacency")
            if any(len(r) != len(A) for r in A):
                raise ValueError(f"[graph].adjacency must be square, got {len(A)} rows")
            b = _vector(t["pinning"], "[graph].pinning", len(A))
            g = LeaderGraph.from_adjacency(np.array(A, dtype=float), np.array(b, dtype=float))
            return g, _exact_H(A, b)
        N = t.get("N")
        if isinstance(N, bool) or not isinstance(N, int) or N < 1:
            raise ValueError("[graph].N must be a positive integer (required with edges)")
        edges = t["edges"]
        if not isinstance(edges, list):
            raise ValueError("[graph].edges must be a list of [sender, receiver(, weight)]")
        exact_edges = []
        for k, e in enumerate(edges):
            if not isinstance(e, list) or len(e) not in (2, 3):
                raise ValueError(
                    f"[graph].edges[{k}]: edges entries must be [sender, receiver(, weight)], "
                    f"got {short(e)}"
                )
            if any(isinstance(v, list | dict) for v in e[:2]):
                raise ValueError(f"[graph].edges[{k}]: agent ids must be integers, got {short(e)}")
            w = _number(e[2], f"[graph].edges[{k}] weight") if len(e) == 3 else Fraction(1)
            exact_edges.append(
                (_agent(e[0], f"[graph].edges[{k}]"), _agent(e[1], f"[graph].edges[{k}]"), w)
            )
        pinned = t.get("pinned", [])
        if isinstance(pinned, dict):
            pins = {}
            for k, v in pinned.items():
                # canonical decimal only: "01" and "1" (or "+1", " 1", "١") would collide
                if not _AGENT_KEY.fullmatch(k):
                    raise ValueError(
                        f"[graph].pinned: key {short(k)} is not an agent number; write "
                        "agents as 1..N without sign, spaces or leading zeros"
                    )
                pins[int(k)] = _number(v, f"[graph].pinned.{k}")
        elif isinstance(pinned, list):
            if any(isinstance(p, list | dict) for p in pinned):
                raise ValueError(
                    f"[graph].pinned entries must be agent numbers, got {short(pinned)}"
                )
            pins = {_agent(p, "[graph].pinned"): Fraction(1) for p in pinned}
            if len(pins) != len(pinned):  # let from_edges name the duplicate
                pins = None
        else:
            raise ValueError(
                "[graph].pinned must be a list of agents or a table agent = weight, got "
                f"{short(pinned)}"
            )
        g = LeaderGraph.from_edges(
            N,
            [(j, i, float(w)) for j, i, w in exact_edges],
            pinned if pins is None else {p: float(w) for p, w in pins.items()},
        )
        # from_edges validated ids, ranges, duplicates and weights; rebuild A, b exactly
        A = [[Fraction(0)] * N for _ in range(N)]
        b = [Fraction(0)] * N
        for p, w in (pins or {}).items():
            b[int(p) - 1] = w
        for j, i, w in exact_edges:
            if int(j) == 0:
                b[int(i) - 1] = w
            else:
                A[int(i) - 1][int(j) - 1] = w
        return g, _exact_H(A, b)
    except ValueError as exc:
        raise _err(where, f"[graph]: {exc}") from exc


def _declared_size(data: dict) -> tuple[int | None, int | None]:
    """``(N, n)`` as declared, read without building anything (for the cost guard)."""
    t, g = data["graph"], data["gains"]
    N: Any = None
    if "edges" in t:
        N = t.get("N")
    elif "adjacency" in t and isinstance(t["adjacency"], list):
        N = len(t["adjacency"])
    elif "H" in t and isinstance(t["H"], list):
        N = len(t["H"])
    n = g.get("n")
    ok = lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 1  # noqa: E731
    return (N if ok(N) else None), (n if ok(n) else None)


def read_exact(
    path: Path | str,
    route: str | None = None,
    sections: Callable[[dict, LeaderGraph, str, int], None] | None = None,
) -> Scenario:
    """The exact part of the scenario reader: ``[graph]``, ``[gains]``, ``[lmi]`` as rationals.

    :func:`lagproof.scenario.load_scenario` calls it first (the gate ``certify`` trusts)
    and adds the simulation sections; the :class:`~lagproof.scenario.model.Scenario` it
    returns has those at their defaults.  Errors name the offending key.

    Parameters
    ----------
    path : path-like
        The scenario (at most :data:`lagproof.numbers.MAX_INPUT_BYTES` bytes; numbers
        within the limits of :func:`lagproof.numbers.parse_exact`).
    route : {"margin", "feasibility", "check", "given-P"} or None
        The work that will follow; before anything of size N is built, its memory and
        time are estimated (:func:`lagproof.cost.require_affordable`) and an
        unaffordable problem is refused.  ``None``: the scenario's own goal (``"given-P"``
        when ``[lmi].P`` is set).
    sections : callable, optional
        ``sections(data, graph, where, n)`` validates the simulation sections too (raises
        ``ValueError``); :func:`lagproof.scenario.load_scenario` passes
        :func:`lagproof.scenario.simulation.validate_sections` so that ``certify`` never
        proves a scenario that ``montecarlo`` rejects.  ``None``: only what Φ uses.

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        Bad input of any kind, or too expensive (:class:`lagproof.cost.CostError`); the
        message names the key, the value and the fix.
    """
    path = Path(path)
    where = str(path)  # the file as the user named it
    try:
        raw = read_input(path, where)
    except FileNotFoundError as exc:
        raise _err(where, "file not found") from exc
    except IsADirectoryError as exc:
        raise _err(where, "is a directory, not a scenario file") from exc
    # floats kept as written (TomlFloat), ints bounded; errors already carry `where`
    data = load_toml(raw, where)
    _check_keys(data, None, where)
    for sec in ("graph", "gains"):
        if not isinstance(data.get(sec), dict):
            raise _err(where, f"missing section [{sec}]")
    lmi = data.get("lmi", {})
    if not isinstance(lmi, dict):
        raise _err(where, "[lmi] must be a table")
    _check_keys(lmi, "lmi", where)
    goal = lmi.get("goal", "margin")
    if goal not in GOALS:
        raise _err(where, f"[lmi].goal must be one of {GOALS}, got {short(goal)}")
    # 0. cost before work: nothing of size N is built before this estimate
    N_decl, n_decl = _declared_size(data)
    if N_decl is not None and n_decl is not None:
        use = "given-P" if "P" in lmi and route != "check" else (route or goal)
        if use == "margin":
            use = margin_route(lmi.get("normalisation", "joint"), lmi.get("structured", True))
        require_affordable(N_decl, n_decl, use, where=where)
    graph, H = _graph(data["graph"], where)
    errs = h_structure_errors(H, "[graph] H")
    if errs:  # edges/adjacency: weights were validated; this is the exact backstop
        raise _err(where, "; ".join(errs))
    if not np.allclose(np.array(H, dtype=float), graph.H, rtol=1e-12, atol=1e-12):
        raise RuntimeError("exact H disagrees with LeaderGraph.H (convention mismatch)")
    g = data["gains"]
    _check_keys(g, "gains", where)
    n = g.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise _err(where, f"[gains].n must be a positive integer, got {short(n)}")
    for key in ("K1", "K2", "beta"):
        if key not in g:
            raise _err(where, f"[gains].{key} is required")
    try:
        gains = {k: _gain(g[k], f"[gains].{k}", graph.N, n) for k in ("K1", "K2", "beta")}
        if "K3" in g:
            _gain(g["K3"], "[gains].K3", graph.N, n)  # validated; K3 does not enter Φ
    except ValueError as exc:
        raise _err(where, str(exc)) from exc
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise _err(where, f"top-level {key} must be a string, got {short(data[key])}")
    form = lmi.get("form", "derived")
    if form not in FORMS:
        raise _err(where, f"[lmi].form must be one of {FORMS}, got {short(form)}")
    lyap = lmi.get("lyapunov", "PH")
    if lyap not in (*LYAPUNOV_FORMS, "none"):
        raise _err(where, f"[lmi].lyapunov must be 'PH', 'HP' or 'none', got {short(lyap)}")
    norm = lmi.get("normalisation", "joint")
    if norm not in NORMALISATIONS:
        raise _err(where, f"[lmi].normalisation must be one of {NORMALISATIONS}, got {short(norm)}")
    structured = lmi.get("structured", True)
    if not isinstance(structured, bool):
        raise _err(where, f"[lmi].structured must be true or false, got {short(structured)}")
    decimals = lmi.get("decimals", 8)
    if isinstance(decimals, bool) or not isinstance(decimals, int) or not 1 <= decimals <= 30:
        raise _err(where, f"[lmi].decimals must be an integer in 1..30, got {short(decimals)}")
    P = None
    if "P" in lmi:
        try:
            Pm = _matrix(lmi["P"], "[lmi].P")
        except ValueError as exc:
            raise _err(where, str(exc)) from exc
        if len(Pm) != graph.N or any(len(r) != graph.N for r in Pm):
            raise _err(where, f"[lmi].P must be N x N = {graph.N} x {graph.N}")
        for i in range(graph.N):
            for j in range(i):
                if Pm[i][j] != Pm[j][i]:
                    raise _err(
                        where,
                        f"[lmi].P must be symmetric: P[{i}][{j}] = {Pm[i][j]} but "
                        f"P[{j}][{i}] = {Pm[j][i]}",
                    )
        P = tuple(tuple(r) for r in Pm)
    if sections is not None:  # the simulation sections (lagproof.scenario.load_scenario)
        sections(data, graph, where, n)
    problem = ExactProblem(
        H, gains["K1"], gains["K2"], gains["beta"], form, None if lyap == "none" else lyap
    )
    if N_decl is not None and n_decl is not None:  # now with the actual rationals' sizes
        bits = entry_bits(H, *(gains[k] for k in ("K1", "K2", "beta")), *([P] if P else []))
        require_affordable(N_decl, n_decl, use, where=where, bits=bits)
    name = data.get("name", path.stem)
    return Scenario(
        str(name),
        graph,
        n,
        problem,
        lmi=LMISection(norm, structured, decimals, P, goal),
    )
