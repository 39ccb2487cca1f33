"""Command line: certify Theorem 1's LMI for your own network.

``python -m lagproof certify SCENARIO.toml [--out CERT.json] [--feasibility]``
    Read a network, gains and options from TOML, maximise the LMI margin (Clarabel,
    SCS fallback), round P to rationals and prove Φ(P) ≻ 0, P ≻ 0 (and the Lyapunov
    matrix ≻ 0) exactly.  Exit 0 after writing the certificate; exit 1 with the
    refutation or the solver status otherwise; exit 2 on invalid input.
    With ``--feasibility`` (or ``goal = "feasibility"`` in ``[lmi]``) no margin is
    optimised: the fast route :func:`lagproof.certify.certify_feasible` (Riccati
    candidates, then a phase-I barrier) looks for any P that the exact certifier
    accepts -- seconds instead of minutes for large N.
``python -m lagproof certify --check CERT.json [--scenario SCENARIO.toml]``
    Re-verify a stored certificate in exact arithmetic (no solver).  With
    ``--scenario`` (use it in CI) the certificate's stored problem -- H, gains, N, n,
    the Φ form and which Lyapunov condition -- must equal the scenario's exactly;
    otherwise any self-consistent certificate of some other problem would pass.
    A certificate without a Lyapunov condition reports "Q not required"; if the
    scenario requires one, the problems differ and the check fails.  Everything is
    verified: the problem first (fail fast), the scenario's ``[lmi].P`` if it has one,
    the stored claim text, H = L + B exactly, then Φ on the joint blocks (as certify),
    P and Q.  Unknown fields and JSON floats are bad input (exit 2).
    Without ``--scenario`` only self-consistency can be checked: the output says
    "self-consistency only: not tied to a scenario" and the exit status is 1 (a gate
    that forgot ``--scenario`` fails closed) unless ``--self-consistent-ok`` is given.

Hostile input: numbers are parsed with bounded digits and exponents
(:mod:`lagproof.numbers`), and the memory and time of the route are estimated before
any work (:mod:`lagproof.cost`); an unaffordable problem is exit 2 naming the estimate
and the route that would fit (``--feasibility``).  Limits and overrides
(``LAGPROOF_MEMORY_BYTES``, ``LAGPROOF_MAX_SECONDS``) are documented there.

``python -m lagproof synthesize | montecarlo | sweep ...``
    Gain synthesis with certificates, robustness Monte Carlo and Dask sweeps: see
    :mod:`lagproof.commands` (same exit codes; the scenario format gains the simulation
    sections of :mod:`lagproof.scenario`).

Exit status (for CI gates)::

    0  proven (certificate written) / certificate valid for the given --scenario
    1  not proven, refuted, or certificate invalid / of a different problem /
       self-consistent only (--check without --scenario, unless --self-consistent-ok)
    2  bad input: unreadable, malformed or invalid scenario, certificate or arguments
    3  internal error while computing (a bug: please report; never a verdict)

Numbers are exact: scenario TOML floats are read as decimals (``0.1176`` is
1176/10000, ``1e-13`` is 10⁻¹³), gains ``scale * values`` and ``H = L + B`` are built
in rational arithmetic from the weights as written (at most 100 digits, exponents up
to ±400, nonzero magnitudes 1e-30 .. 1e30).

Scenario format (every key is checked; unknown keys are errors)::

    [graph]                 # one of: edges (+ pinned), adjacency (+ pinning), H
    N = 4
    edges = [[2, 3], [4, 2], [1, 4], [3, 4]]   # [sender, receiver(, weight)]; 0 = leader
    pinned = [1, 2]                            # or a table {"1" = 0.5}
    # adjacency = [[...]]  pinning = [...]      (a_ij > 0: agent i receives from j)
    # H = [[...]]

    [gains]
    n = 2
    K1 = {scale = 0.08, values = [1.4, 0.76]}  # per joint (all agents), or N x n lists
    K2 = [0.1176, 0.1032]
    beta = [2.425, 3.0]

    [lmi]                    # optional
    form = "derived"         # or "printed" (Sect. 3.1 as printed)
    lyapunov = "PH"          # "PH" (PH + HᵀP), "HP" (HP + PHᵀ) or "none"
    normalisation = "joint"  # see lagproof.lmi.maximise_margin; "trace"/"unit" use cvxpy
    structured = true        # false: the full 2nN LMI with cvxpy (route "margin-sdp")
    goal = "margin"          # or "feasibility" (fast route, any certified P)
    decimals = 8             # rounding of P before the exact proof
    P = [[...]]              # optional: certify this P instead of solving
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from lagproof.certify import (
    LDL_MAX_SIZE,
    Certificate,
    ExactProblem,
    certify,
    certify_feasible,
    check_certificate,
    load_certificate,
    problem_differences,
    save_certificate,
)
from lagproof.certify.exact import h_structure_errors
from lagproof.cost import MARGIN_MAX_ITERATIONS, CostError, entry_bits, require_affordable
from lagproof.graphs import LeaderGraph
from lagproof.lmi import (
    FORMS,
    LYAPUNOV_FORMS,
    NORMALISATIONS,
    maximise_margin,
    maximise_margin_barrier,
)
from lagproof.numbers import TomlFloat, load_toml, parse_exact, read_input, short

__all__ = ["GOALS", "Scenario", "load_scenario", "main", "margin_route"]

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
    # + the simulation sections of lagproof.scenario (checked there, see load_scenario)
    None: {"graph", "gains", "lmi", "name", "description", "arms", "leader", "disturbance"}
    | {"initial", "law", "simulation", "perturbations"},
    "graph": {"N", "edges", "pinned", "adjacency", "pinning", "H"},
    "gains": {"n", "K1", "K2", "beta", "K3"},
    "lmi": {"form", "lyapunov", "normalisation", "structured", "decimals", "P", "goal"},
}


@dataclass(frozen=True)
class Scenario:
    """A parsed, validated scenario: graph, exact problem and LMI options.

    Attributes
    ----------
    name : str
        The scenario's ``name`` key, else the file's stem.
    graph : LeaderGraph
        The leader-follower network of ``[graph]`` (``H = L + B``, Sect. 2).
    problem : ExactProblem
        Theorem 1 data in exact rationals: ``H``, the diagonal gains ``K1``, ``K2``,
        ``beta`` of ``[gains]``, the Φ form and the Lyapunov form of ``[lmi]``.
    normalisation : str
        Margin normalisation (:data:`lagproof.lmi.NORMALISATIONS`); ``"joint"`` (the
        default) is solved by lagproof's structured interior point, the others by cvxpy.
    structured : bool
        Whether the LMI is solved on the joint blocks of Φ (``False``: the full
        ``2nN`` LMI with cvxpy).
    decimals : int
        Decimal places ``P`` is rounded to before the exact proof.
    P : tuple of tuple of Fraction or None
        A given ``P`` (``[lmi].P``) to certify instead of solving, or None.
    goal : {"margin", "feasibility"}
        Maximise the margin of Theorem 1's ``Φ ≻ 0``, or only prove feasibility
        (:data:`GOALS`).
    """

    name: str
    graph: LeaderGraph
    problem: ExactProblem
    normalisation: str
    structured: bool
    decimals: int
    P: tuple[tuple[Fraction, ...], ...] | None
    goal: str = "margin"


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
        raise _err(
            where, f"unknown key(s) {sorted(unknown)} in {label}; allowed: {sorted(_KEYS[section])}"
        )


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


def _check_simulation_sections(data: dict, graph: LeaderGraph, where: str) -> None:
    """Validate the simulation sections too, so ``certify`` never proves a scenario that
    ``montecarlo`` rejects (e.g. an ``x0`` of the wrong length)."""
    from lagproof.scenario import SECTIONS, _plain, scenario_from_dict

    if not any(k in data for k in SECTIONS):
        return
    sc = scenario_from_dict(_plain(data), where, None, graph)
    if all(getattr(sc, k) is not None for k in ("params", "leader", "initial")):
        try:
            sc.setup()  # shapes of every array (x0, est) against N, n and the law
        except ValueError as exc:
            raise _err(where, str(exc)) from exc


def load_scenario(path: Path | str, route: str | None = None) -> Scenario:
    """Parse and validate a scenario TOML file (errors name the offending key).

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
    where = path.name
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
    _check_simulation_sections(data, graph, where)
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
    from lagproof.scenario import check_sections  # simulation sections: every key checked

    check_sections(data, where, graph.N, n)
    problem = ExactProblem(
        H, gains["K1"], gains["K2"], gains["beta"], form, None if lyap == "none" else lyap
    )
    if N_decl is not None and n_decl is not None:  # now with the actual rationals' sizes
        bits = entry_bits(H, *(gains[k] for k in ("K1", "K2", "beta")), *([P] if P else []))
        require_affordable(N_decl, n_decl, use, where=where, bits=bits)
    name = data.get("name", path.stem)
    return Scenario(str(name), graph, problem, norm, structured, decimals, P, goal)


def _fmt(x: Fraction) -> str:
    return f"{float(x):.6g}"


def _print_refutations(refutations: Sequence[Any]) -> None:
    for r in refutations:
        print(
            f"  refutation of {r.which}: zeta^T M zeta = {r.value} "
            f"(~{float(r.value):.6g}); zeta = [{', '.join(map(str, r.zeta))}]"
        )


def _cmd_certify(sc: Scenario, scenario_path: str, out: str | None, feasibility: bool) -> int:
    prob = sc.problem
    goal = "feasibility" if feasibility else sc.goal
    print(
        f"scenario {sc.name}: N = {prob.N}, n = {prob.n}, Φ {prob.form}, "
        f"Lyapunov {prob.lyapunov or 'none'}, goal {goal}"
    )
    prob_bits = entry_bits(prob.H, prob.K1, prob.K2, prob.beta, *([sc.P] if sc.P else []))
    route = "given-P" if sc.P is not None else goal
    if route == "margin":
        route = margin_route(sc.normalisation, sc.structured)
    est = require_affordable(prob.N, prob.n, route, sc.name, bits=prob_bits)
    print(f"cost estimate ({route} route): {est.describe()}")
    if sc.P is None and goal == "feasibility":
        fres = certify_feasible(prob, decimals=sc.decimals)
        for a in fres.attempts:
            print(f"candidate {a.route}: float margin {a.float_margin:.6g}, {a.message}")
        if not fres.proven:
            print(f"NOT PROVEN: {fres.message}")
            _print_refutations(fres.refutations)
            return 1
        return _write_certificate(fres.certificate, scenario_path, out)
    if sc.P is not None:
        P: Any = sc.P
        print("using the P given in [lmi].P")
        decimals = None
    else:
        if route == "margin":  # no cvxpy: the Newton matrix is the one dense object
            res = maximise_margin_barrier(
                prob.H_float(),
                prob.gains(),
                form=prob.form,
                lyapunov=prob.lyapunov,
                rtol=MARGIN_RTOL,
                max_newton=MARGIN_MAX_ITERATIONS,
            )
        else:
            res = maximise_margin(
                prob.H_float(),
                prob.gains(),
                form=prob.form,
                structured=sc.structured,
                normalisation=sc.normalisation,
                lyapunov=prob.lyapunov,
            )
        note = f" (fallback: {res.fallback})" if res.fallback else ""
        print(
            f"solver {res.solver}{note}: status {res.status}, margin t = "
            f"{res.t if res.t is None else f'{res.t:.6g}'}"
        )
        if res.P is None:
            print(f"NOT PROVEN: no candidate P (solver status {res.status})")
            return 1
        if res.t is not None and res.t <= 0:
            print(
                "solver: maximum margin t <= 0, the LMI looks infeasible (float evidence); "
                "the exact refutations below concern the returned P"
            )
        P, decimals = res.P, sc.decimals
    result = certify(prob, P, decimals=decimals)
    if not result.proven:
        print(f"NOT PROVEN: {result.message}")
        _print_refutations(result.refutations)
        return 1
    return _write_certificate(result.certificate, scenario_path, out)


def _target(scenario_path: str, out: str | None) -> Path:
    """Where the certificate goes; never the scenario itself, never an empty name."""
    if out is not None and not out.strip():
        raise ValueError("--out: empty path; give a file name such as cert.json")
    target = Path(out) if out is not None else Path(scenario_path).with_suffix(".cert.json")
    if target.exists() and target.is_dir():
        raise ValueError(f"--out: {target} is a directory; give a file name such as cert.json")
    try:
        same = target.exists() and os.path.samefile(target, scenario_path)
    except OSError:
        same = False
    if same or target.resolve() == Path(scenario_path).resolve():
        raise ValueError(
            f"--out: {target} is the scenario file itself; writing the certificate there "
            "would overwrite the scenario (choose another path)"
        )
    return target


def _write_certificate(cert: Certificate, scenario_path: str, out: str | None) -> int:
    prob = cert.problem
    target = _target(scenario_path, out)
    save_certificate(cert, target)
    rel = ">" if cert.method == "ldl" else ">="
    rel_pq = ">" if prob.N <= LDL_MAX_SIZE or cert.method == "ldl" else ">="  # as in claim
    print(
        f"PROVEN: lambda_min(Phi) {rel} {_fmt(cert.margin_lower_bound)}, "
        f"lambda_min(P) {rel_pq} {_fmt(cert.P_lower_bound)}"
        + (f", lambda_min(Q) {rel_pq} {_fmt(cert.Q_lower_bound)}" if prob.lyapunov else "")
        + f" [{cert.method}]"
    )
    print(f"certificate written to {target}")
    return 0


def _ok(flag: bool | None, absent: str) -> str:
    return absent if flag is None else str(flag)


#: Printed (and exit 1) when --check ran without --scenario and without --self-consistent-ok.
SELF_CONSISTENT_ONLY = "self-consistency only: not tied to a scenario"


#: ``format`` of a ``synthesize`` result (:meth:`lagproof.synthesis.SynthesisResult.to_json`).
SYNTHESIS_FORMAT = "lagproof-synthesis-1"


def _load_check_target(path: str) -> tuple[Certificate, dict | None]:
    """A certificate file, or a ``synthesize`` result and the certificate it carries."""
    from lagproof.numbers import load_json

    d = load_json(read_input(path, path), path)
    if isinstance(d, dict) and d.get("format") == SYNTHESIS_FORMAT:
        c = d.get("certificate")
        if not isinstance(c, dict):
            raise ValueError(f"{path}: a synthesis result without a certificate (not proven)")
        return Certificate.from_json(c), d
    return load_certificate(path), None


def _synthesis_expected(path: str, synthesis: dict, sc: Scenario) -> ExactProblem:
    """The problem a synthesis result claims: the scenario's H and forms, the best gains."""
    try:
        g = synthesis["best"]["gains"]
        mat = lambda M: [[Fraction(str(x)) for x in row] for row in M]  # noqa: E731
        K1, K2, beta = mat(g["K1"]), mat(g["K2"]), mat(g["beta"])
    except (KeyError, TypeError, ValueError, ZeroDivisionError) as exc:
        raise ValueError(f"{path}: best.gains is not a set of exact gains ({exc})") from exc
    p = sc.problem
    return ExactProblem(p.H, K1, K2, beta, p.form, p.lyapunov)


def _synthesis_inconsistencies(d: dict, proven: Fraction, sc: Scenario | None) -> list[str]:
    """Claims of a synthesis result that contradict its verified certificate or scenario."""
    r6 = lambda x: float(f"{x:.6g}")  # noqa: E731 (the result's own rounding)

    def num(x: Any) -> float | None:  # JSON numbers are read exactly (JsonFloat)
        try:
            return None if x is None else float(parse_exact(x, "value"))
        except (ValueError, TypeError):
            return None

    best = d.get("best") or {}
    out = []
    if d.get("proven") is not True:
        out.append(f"proven = {short(str(d.get('proven')))} beside a valid certificate")
    if num(best.get("certified_margin_float")) != r6(float(proven)):
        out.append(
            f"best.certified_margin_float {short(str(best.get('certified_margin_float')))} "
            f"is not {r6(float(proven))}"
        )
    if sc is not None and d.get("scenario") != sc.name:
        out.append(f"scenario {short(str(d.get('scenario')))} is not {sc.name!r}")
    ref = (d.get("reference") or {}).get("certified_margin")
    if ref is not None:
        try:
            ratio = r6(float(proven / Fraction(str(ref))))
        except (ValueError, ZeroDivisionError):
            ratio = None
        if num(best.get("ratio_to_reference")) != ratio:
            out.append(
                f"best.ratio_to_reference {short(str(best.get('ratio_to_reference')))} is not "
                f"best / reference certified margin = {ratio}"
            )
    return out


def _joint_margin(cert: Certificate) -> Fraction:
    vals = [cert.margin_lower_bound, cert.P_lower_bound]
    if cert.problem.lyapunov is not None:
        vals.append(cert.Q_lower_bound)
    return min(vals)


def _cmd_check(
    path: str,
    cert: Certificate,
    sc: Scenario | None,
    self_ok: bool,
    synthesis: dict | None = None,
) -> int:
    prob = cert.problem
    expected = None if sc is None else sc.problem
    if synthesis is not None and sc is not None:
        # a synthesis result certifies its best gains on the scenario's network and forms
        expected = _synthesis_expected(path, synthesis, sc)
        print(f"synthesis result: checking the certificate of its best gains on {sc.name}")
    if sc is not None:
        same = not problem_differences(prob, expected)
        print(f"problem {'matches' if same else 'DIFFERS FROM'} scenario {sc.name}")
    bits = entry_bits(prob.H, prob.K1, prob.K2, prob.beta, cert.P)
    est = require_affordable(prob.N, prob.n, "check", path, exact=cert.method, bits=bits)
    print(f"checking N = {prob.N}, n = {prob.n} [{cert.method}]: estimate {est.describe()}")
    chk = check_certificate(
        cert,
        expected=expected,
        expected_P=None if sc is None or synthesis is not None else sc.P,
    )
    rel = ">" if cert.method == "ldl" else ">="
    if chk.screened:
        print(f"{path}: {chk.message} (rejected before the exact verification)")
        return 1
    print(
        f"{path}: {chk.message} (Phi {chk.phi_ok}, P {chk.P_ok}, "
        f"Q {_ok(chk.Q_ok, 'not required')}, "
        f"smallest_pivot {_ok(chk.pivot_ok, 'not claimed')}; {chk.method}); "
        f"claimed lambda_min(Phi) {rel} {_fmt(cert.margin_lower_bound)}"
    )
    if not chk.valid:
        return 1
    if synthesis is not None:
        claimed = (synthesis.get("best") or {}).get("certified_margin")
        proven = _joint_margin(cert)
        try:
            ok = claimed is not None and Fraction(str(claimed)) == proven
        except (ValueError, ZeroDivisionError):
            ok = False
        if not ok:
            print(
                f"{path}: best.certified_margin {short(str(claimed))} is not the joint margin the "
                f"certificate proves ({proven}, ≈ {float(proven):.6g}): the result was edited"
            )
            return 1
        print(f"best.certified_margin = {float(proven):.6g} is the proven joint margin (exact)")
        bad = _synthesis_inconsistencies(synthesis, proven, sc)
        if bad:
            print(f"{path}: inconsistent with its own certificate: " + "; ".join(bad))
            return 1
        print(
            "not re-verified (float solver values and the reference's margin; rerun "
            "synthesize to reproduce them): reference.*, *.margin_float"
        )
    if sc is None:
        print(
            f"{SELF_CONSISTENT_ONLY}: the certificate proves its own stored problem, which "
            "was not compared with your network and gains; use --scenario SCENARIO.toml"
            + ("" if self_ok else " (exit 1; pass --self-consistent-ok to accept)")
        )
        return 0 if self_ok else 1
    if sc.P is not None:
        print("P equals the scenario's [lmi].P")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m lagproof``; returns the exit status (0, 1, 2 or 3).

    Parameters
    ----------
    argv : sequence of str or None, default None
        Command-line arguments without the program name (``["certify", "s.toml"]``);
        None reads ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 proven / certificate valid, 1 not proven, refuted or invalid
        (or self-consistent only), 2 bad input, 3 internal error (see the module
        docstring).
    """
    parser = argparse.ArgumentParser(
        prog="python -m lagproof",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser(
        "certify",
        help="certify Theorem 1's LMI for a scenario",
        description="exit status: 0 proven / valid, 1 not proven / refuted / invalid, "
        "2 bad input, 3 internal error",
    )
    c.add_argument("scenario", nargs="?", help="scenario TOML file")
    c.add_argument("--out", help="certificate path (default: SCENARIO.cert.json)")
    c.add_argument("--check", metavar="CERT.json", help="re-verify a stored certificate")
    c.add_argument(
        "--scenario",
        dest="against",
        metavar="SCENARIO.toml",
        help="with --check: the certificate's problem (and P, if the scenario gives one) "
        "must equal this scenario's exactly",
    )
    c.add_argument(
        "--self-consistent-ok",
        action="store_true",
        help="with --check and no --scenario: exit 0 for a self-consistent certificate "
        "(default: exit 1, since nothing ties it to your problem)",
    )
    c.add_argument(
        "--feasibility",
        action="store_true",
        help="only prove feasibility (fast route, no margin optimisation)",
    )
    from lagproof.commands import register, run  # synthesize, montecarlo, sweep

    register(sub)
    args = parser.parse_args(argv)
    if args.command != "certify":
        return run(args)
    if (args.scenario is None) == (args.check is None):
        parser.error("give either SCENARIO.toml or --check CERT.json [--scenario SCENARIO.toml]")
    if args.against is not None and args.check is None:
        parser.error("--scenario is only used with --check (certify takes SCENARIO.toml)")
    if args.self_consistent_ok and (args.check is None or args.against is not None):
        parser.error("--self-consistent-ok is only used with --check and without --scenario")
    if args.check is not None and (args.out is not None or args.feasibility):
        parser.error("--out and --feasibility are not used with --check")
    # 1. parse: any failure here is bad input (exit 2), never "not proven" (exit 1)
    try:
        if args.check:
            cert, synthesis = _load_check_target(args.check)
            sc = None if args.against is None else load_scenario(args.against, route="check")
        else:
            sc = load_scenario(args.scenario, route="feasibility" if args.feasibility else None)
            _target(args.scenario, args.out)  # refuse a bad --out before any work
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (RecursionError, MemoryError) as exc:
        print(
            f"error: input too large or too deeply nested ({type(exc).__name__})", file=sys.stderr
        )
        return 2
    except Exception as exc:  # malformed input that slipped past validation
        print(f"error: bad input ({type(exc).__name__}: {short(str(exc), 300)})", file=sys.stderr)
        return 2
    # 2. decide: a crash is reported as such (exit 3), never as a verdict
    try:
        if args.check:
            return _cmd_check(args.check, cert, sc, args.self_consistent_ok, synthesis)
        return _cmd_certify(sc, args.scenario, args.out, args.feasibility)
    except CostError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            "error: out of memory; the cost estimate was too optimistic for this machine: "
            "use --feasibility or a smaller N (please report the scenario)",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:
        print(f"internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
