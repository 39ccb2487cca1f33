"""The extended scenario format: everything needed to *simulate* a scenario, checked strictly.

``python -m lagproof certify`` reads ``[graph]``, ``[gains]`` and ``[lmi]``
(:func:`lagproof.scenario.exact.read_exact`).  The simulation commands (``synthesize``'s
closed-loop comparison, ``montecarlo``, ``sweep``) also need the arms, the leader, the
disturbance, the initial conditions, the law, the simulation settings and the
perturbation ranges.  These sections are optional for ``certify`` -- but when present
every key is checked there too (:func:`check_sections`), as for the other sections::

    [arms]                  # planar n-link arms, uniform rods: lc = l/2, J = m lc²/3
    g = 9.8
    m = {base = [1.2, 1.4], step = [0.2, 0.12]}   # m_ik = base_k + step_k * i (i = 1..N)
    l = [[1.88, 2.34], ...]                        # or an N x n table, or n values for all

    [leader]                # q0_k(t) = offset_k + amp_k kind_k(freq_k t + phase_k)
    amp = [0.21, 0.26]
    freq = [0.82, 0.5]
    offset = [0.0, 0.2]     # optional (default 0)
    phase = [0.0, 0.0]      # optional (default 0)
    kind = ["sin", "cos"]   # optional (default "sin")

    [disturbance]           # f_ij = scale amp_j kind_j(freq_j t + phase_per_agent_j i), eq. (2)
    scale = 0.6
    amp = [0.25, 0.5]
    freq = [0.9, 0.6]
    phase_per_agent = [0.02, 0.03]
    kind = ["sin", "cos"]

    [initial]               # x(0): the printed stacked [q_1, dq_1, est_1, q_2, ...] ...
    x0 = [...]
    # ... or q = [[...]], dq = [[...]] (N x n), est = [[...]] (N x p, default zeros)

    [law]
    equation = "3"          # "3", "12" (gains K1, K2, beta, K3 from [gains]) or "14"
    gamma = 0.8             # eq. (9)
    coupling = "compact"    # or "printed" (see lagproof.controllers)
    # c1 = 0.73, Gamma = 8.5, c2 = 0.56     (eqs. (14)-(15))

    [simulation]            # lagproof.scenario.model.RunSettings (all optional)
    horizon = 60.0
    sample_period = 0.001
    record_every = 50
    fine_window = 5.0

    [perturbations]         # lagproof.scenario.model.PerturbationRanges (all optional)
    initial_q = 0.2
    model = 0.1
    disturbance_scale = [1.0, 3.0]
    hold = [1, 5]

A scenario for law (14) needs no ``[gains]`` (Theorem 2 has no Φ), so its ``certify``
fails with "missing section [gains]"; ``n`` is then read from ``[arms]``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from lagproof.config import defaults
from lagproof.dynamics import ArmParameters
from lagproof.graphs import LeaderGraph
from lagproof.laws import COMMON_LAW_KEYS, get_law, registry
from lagproof.leaders import SinusoidLeader
from lagproof.lmi.gains import Gains
from lagproof.numbers import read_input, unknown_keys
from lagproof.scenario.exact import read_exact
from lagproof.scenario.model import (
    DisturbanceSpec,
    InitialSpec,
    LawSection,
    LMISection,
    PerturbationRanges,
    RunSettings,
    Scenario,
)

__all__ = [
    "KEYS",
    "SECTIONS",
    "check_sections",
    "exact_graph",
    "load_scenario",
    "parse_sections",
    "scenario_from_dict",
    "validate_sections",
]

#: The simulation sections and their keys (every other key is an error).
KEYS = {
    "arms": {"g", "m", "l"},
    "leader": {"amp", "freq", "offset", "phase", "kind"},
    "disturbance": {"scale", "amp", "freq", "phase_per_agent", "kind"},
    "initial": {"x0", "q", "dq", "est"},
    # [law]: the law's name and coupling reading, and the parameters of every registered
    # law (a file may carry those of several, for --law); see law_keys()
    "law": set(COMMON_LAW_KEYS),
    "simulation": set(RunSettings.__dataclass_fields__),
    "perturbations": set(PerturbationRanges.__dataclass_fields__),
}
SECTIONS = tuple(KEYS)


def _err(where: str, msg: str) -> ValueError:
    return ValueError(f"{where}: {msg}")


def _num(x: Any, key: str) -> float:
    from lagproof.numbers import TomlFloat, parse_exact

    if isinstance(x, TomlFloat):  # the certify CLI reads floats as text (lagproof.numbers)
        x = parse_exact(x, key)
    if isinstance(x, bool) or not isinstance(x, int | float | Decimal | Fraction):
        raise ValueError(f"{key}: expected a number, got {x!r}")
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"{key}: not a finite number ({x!r})")
    return v


def _plain(x: Any) -> Any:
    """Decimals (and bounded exact TOML floats) to floats, recursively."""
    from lagproof.numbers import TomlFloat, parse_exact

    if isinstance(x, TomlFloat):
        return float(parse_exact(x, "number"))
    if isinstance(x, Decimal | Fraction):
        return float(x)
    if isinstance(x, list):
        return [_plain(v) for v in x]
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    return x


def _vec(x: Any, key: str, n: int | None) -> list[float]:
    if not isinstance(x, list) or any(isinstance(v, list | dict) for v in x):
        raise ValueError(f"{key}: expected a list of numbers, got {x!r}")
    if n is not None and len(x) != n:
        raise ValueError(f"{key}: expected {n} values (one per joint), got {len(x)}")
    if not x:
        raise ValueError(f"{key}: empty list")
    return [_num(v, f"{key}[{i}]") for i, v in enumerate(x)]


def _table(x: Any, key: str, N: int, n: int | None) -> np.ndarray:
    """An N x n table from a number (all), n values (every agent) or N rows."""
    from lagproof.numbers import TomlFloat

    if isinstance(x, int | float | Decimal | Fraction | TomlFloat) and not isinstance(x, bool):
        if n is None:
            raise ValueError(f"{key}: give per-joint values (n is not known yet)")
        return np.full((N, n), _num(x, key))
    if isinstance(x, list) and x and all(isinstance(r, list) for r in x):
        if len(x) != N:
            raise ValueError(f"{key}: expected N = {N} rows (one per agent), got {len(x)}")
        rows = [_vec(r, f"{key}[{i}]", n if n is not None else len(x[0])) for i, r in enumerate(x)]
        return np.array(rows)
    return np.tile(_vec(x, key, n), (N, 1))


def _exact(x: Any) -> Fraction:
    from lagproof.numbers import TomlFloat, parse_exact

    if isinstance(x, TomlFloat):
        return parse_exact(x, "number")
    return Fraction(x)  # int, Decimal and float convert exactly


def _exact_scaled(scale: Any, values: Any, shape: tuple[int, int]) -> np.ndarray:
    """``scale · values`` (a number, n values or N rows, already validated by
    :func:`_table`) computed exactly and rounded once to float."""
    s = _exact(scale)
    if not isinstance(values, list):
        rows = [[values] * shape[1]] * shape[0]
    elif values and all(isinstance(r, list) for r in values):
        rows = values
    else:
        rows = [values] * shape[0]
    return np.array([[float(s * _exact(v)) for v in r] for r in rows], dtype=float)


def _kinds(x: Any, key: str, n: int) -> tuple[str, ...]:
    if not isinstance(x, list) or len(x) != n or any(k not in ("sin", "cos") for k in x):
        raise ValueError(f"{key}: expected {n} entries 'sin' or 'cos', got {x!r}")
    return tuple(x)


def law_keys() -> set[str]:
    """The keys ``[law]`` accepts: the common ones and every registered law's parameters.

    Returns
    -------
    set of str
    """
    return set(COMMON_LAW_KEYS).union(*(p.parameters for p in registry().values()))


def _check_keys(t: Any, sec: str, where: str) -> dict:
    if not isinstance(t, dict):
        raise _err(where, f"[{sec}] must be a table")
    allowed = law_keys() if sec == "law" else KEYS[sec]
    bad = set(t) - allowed
    if bad:
        raise _err(where, unknown_keys(bad, allowed, f"[{sec}]"))
    return t


def _arm_values(x: Any, key: str, N: int, n: int | None) -> np.ndarray:
    if isinstance(x, dict):
        bad = set(x) - {"base", "step"}
        if bad or "base" not in x:
            raise ValueError(f"{key}: a table needs 'base' (and optional 'step'), got {sorted(x)}")
        base = np.array(_vec(x["base"], f"{key}.base", n))
        step = np.array(_vec(x.get("step", [0.0] * len(base)), f"{key}.step", len(base)))
        return base + step * np.arange(1, N + 1)[:, None]
    return _table(x, key, N, n)


@dataclass(frozen=True, eq=False)
class _Parsed:
    params: tuple[ArmParameters, ...] | None
    leader: SinusoidLeader | None
    disturbance: DisturbanceSpec | None
    initial: InitialSpec | None
    law: LawSection | None
    settings: RunSettings
    perturbations: PerturbationRanges


def parse_sections(data: dict, where: str, N: int, n: int | None) -> _Parsed:
    """Validate and parse the simulation sections present in ``data`` (a TOML dict).

    Parameters
    ----------
    data : dict
        The whole scenario (only the :data:`SECTIONS` are read).
    where : str
        File name for messages.
    N : int
        Agents (from ``[graph]``).
    n : int or None
        Joints (from ``[gains]``; ``None``: read from ``[arms]``).

    Returns
    -------
    _Parsed
        Frozen record with fields ``params`` (tuple of :class:`ArmParameters`, one per
        agent), ``leader`` (:class:`SinusoidLeader`), ``disturbance``
        (:class:`DisturbanceSpec`, eq. (2)), ``initial`` (:class:`InitialSpec`), ``law``
        (:class:`LawSection`: ``equation`` and its parameters), each ``None``
        when its section is absent, and ``settings`` (:class:`RunSettings`) and
        ``perturbations`` (:class:`PerturbationRanges`), defaulted when absent.

    Raises
    ------
    ValueError
        ``"FILE: [section].key: ..."`` naming the offending key.
    """
    try:
        params = None
        if "arms" in data:
            t = _check_keys(data["arms"], "arms", where)
            for k in ("m", "l"):
                if k not in t:
                    raise ValueError(f"[arms].{k} is required")
            m = _arm_values(t["m"], "[arms].m", N, n)
            n = m.shape[1] if n is None else n
            l = _arm_values(t["l"], "[arms].l", N, n)
            g = _num(t.get("g", defaults["arms.g"]), "[arms].g")
            try:
                params = tuple(
                    ArmParameters.uniform_rods(mi, li, g=g) for mi, li in zip(m, l, strict=True)
                )
            except ValueError as exc:
                raise ValueError(f"[arms]: {exc}") from exc
        leader = None
        if "leader" in data:
            t = _check_keys(data["leader"], "leader", where)
            if "amp" not in t or "freq" not in t:
                raise ValueError("[leader] needs amp and freq")
            amp = _vec(t["amp"], "[leader].amp", n)
            nn = len(amp)
            kind = _kinds(t.get("kind", ["sin"] * nn), "[leader].kind", nn)
            phase = np.array(_vec(t.get("phase", [0.0] * nn), "[leader].phase", nn))
            phase = phase + np.array([np.pi / 2 if k == "cos" else 0.0 for k in kind])
            leader = SinusoidLeader(
                amp=amp,
                freq=_vec(t["freq"], "[leader].freq", nn),
                phase=phase,
                offset=_vec(t.get("offset", [0.0] * nn), "[leader].offset", nn),
            )
        dist = None
        if "disturbance" in data:
            t = _check_keys(data["disturbance"], "disturbance", where)
            missing = KEYS["disturbance"] - set(t)
            if missing:
                raise ValueError(f"[disturbance] needs {sorted(missing)}")
            amp = _vec(t["amp"], "[disturbance].amp", n)
            nn = len(amp)
            dist = DisturbanceSpec(
                scale=_num(t["scale"], "[disturbance].scale"),
                amp=tuple(amp),
                freq=tuple(_vec(t["freq"], "[disturbance].freq", nn)),
                phase_per_agent=tuple(
                    _vec(t["phase_per_agent"], "[disturbance].phase_per_agent", nn)
                ),
                kind=_kinds(t["kind"], "[disturbance].kind", nn),
            )
        initial = None
        if "initial" in data:
            t = _check_keys(data["initial"], "initial", where)
            if "x0" in t and ({"q", "dq", "est"} & set(t)):
                raise ValueError("[initial]: give either x0 or q, dq (, est)")
            if "x0" in t:
                initial = InitialSpec(x0=np.array(_vec(t["x0"], "[initial].x0", None)))
            else:
                if "q" not in t or "dq" not in t:
                    raise ValueError("[initial] needs x0, or q and dq")
                initial = InitialSpec(
                    **{
                        k: _table(t[k], f"[initial].{k}", N, n if k != "est" else None)
                        for k in ("q", "dq", "est")
                        if k in t
                    }
                )
        law = None
        if "law" in data:
            if isinstance(data["law"], dict):  # the law first: its plugin declares the keys
                get_law(str(data["law"].get("equation", "3")), "[law].equation")
            t = _check_keys(data["law"], "law", where)
            eq = str(t.get("equation", "3"))
            given = []
            for k in sorted(set(t) - set(COMMON_LAW_KEYS)):
                v = _num(t[k], f"[law].{k}")
                if v <= 0:
                    raise ValueError(f"[law].{k} must be positive, got {v}")
                given.append((k, v))
            law = LawSection(eq, t.get("coupling", defaults["law.coupling"]), tuple(given))
        sim = _check_keys(data.get("simulation", {}), "simulation", where)
        sim = _plain(sim)
        for k, v in sim.items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ValueError(f"[simulation].{k} must be a number, got {v!r}")
        settings = RunSettings(**sim)
        pert = _check_keys(data.get("perturbations", {}), "perturbations", where)
        perturbations = PerturbationRanges.from_dict(_plain(pert))
    except ValueError as exc:
        if str(exc).startswith(f"{where}:"):
            raise
        raise _err(where, str(exc)) from exc
    return _Parsed(params, leader, dist, initial, law, settings, perturbations)


def check_sections(data: dict, where: str, N: int, n: int) -> None:
    """Validate the simulation sections of a scenario (called by ``certify``'s loader).

    Parameters
    ----------
    data : dict
        The whole scenario as read from TOML (only the :data:`SECTIONS` are checked).
    where : str
        File name for messages.
    N : int
        Agents (from ``[graph]``).
    n : int
        Joints (from ``[gains]``).

    Raises
    ------
    ValueError
        ``"FILE: [section].key: ..."`` naming the offending key (see
        :func:`parse_sections`).
    """
    parse_sections(data, where, N, n)


def _graph_float(t: Any, where: str) -> LeaderGraph:
    """``[graph]`` for scenarios without ``[gains]`` (floats; LeaderGraph validates)."""
    if not isinstance(t, dict):
        raise _err(where, "missing section [graph]")
    allowed = {"N", "edges", "pinned", "adjacency", "pinning", "H"}
    bad = set(t) - allowed
    if bad:
        raise _err(where, unknown_keys(bad, allowed, "[graph]"))
    kinds = [k for k in ("edges", "adjacency", "H") if k in t]
    if len(kinds) != 1:
        raise _err(where, "[graph] needs exactly one of 'edges', 'adjacency', 'H'")
    t = _plain(t)
    try:
        if kinds[0] == "H":
            return LeaderGraph.from_H(np.array(t["H"], dtype=float))
        if kinds[0] == "adjacency":
            if "pinning" not in t:
                raise ValueError("[graph].pinning is required with adjacency")
            return LeaderGraph.from_adjacency(np.array(t["adjacency"], float), t["pinning"])
        N = t.get("N")
        if isinstance(N, bool) or not isinstance(N, int) or N < 1:
            raise ValueError("[graph].N must be a positive integer (required with edges)")
        edges = t["edges"]
        if not isinstance(edges, list) or any(not isinstance(e, list) for e in edges):
            raise ValueError("[graph].edges must be a list of [sender, receiver(, weight)]")
        pinned = t.get("pinned", [])
        if isinstance(pinned, dict):
            pinned = {int(k): v for k, v in pinned.items()}
        return LeaderGraph.from_edges(N, [tuple(e) for e in edges], pinned)
    except (ValueError, TypeError) as exc:
        raise _err(where, f"[graph]: {exc}") from exc


def exact_graph(section: Any, where: str) -> LeaderGraph:
    """``[graph]`` read by the certify gate: exact ``H = L + B``, canonical pinning keys,
    integer agent ids, bounded numbers (the one validation every command shares).

    Parameters
    ----------
    section : dict
        The ``[graph]`` table as :func:`lagproof.numbers.load_toml` parses it.
    where : str
        File name for messages.

    Returns
    -------
    LeaderGraph
        The graph built from the exact (rational) weights, as ``certify`` builds it.
    """
    from lagproof.scenario.exact import _graph  # the certify gate's exact reader

    if not isinstance(section, dict):
        raise _err(where, "missing section [graph]")
    return _graph(section, where)[0]


def scenario_from_dict(
    data: dict,
    where: str = "scenario",
    problem: Any = None,
    graph: LeaderGraph | None = None,
    lmi: LMISection | None = None,
) -> Scenario:
    """A :class:`~lagproof.scenario.model.Scenario` from a TOML-like dict (numbers as float or
    Decimal).

    ``[graph]`` and ``[gains]`` are read as floats here; pass the exact ``problem`` (as
    ``certify`` reads it) to keep it (:func:`load_scenario` does).

    Parameters
    ----------
    data : dict
        The scenario: top-level keys ``graph``, ``gains``, ``lmi``, ``name``,
        ``description`` and the :data:`SECTIONS`; any other key is an error.
    where : str
        File name for messages; also the scenario's name when ``data`` has no ``name``.
    problem : ExactProblem or None
        Theorem 1's exact data, stored as :attr:`Scenario.problem` unchanged.
    graph : LeaderGraph, optional
        The graph as the exact gate read it (:func:`exact_graph`); default: read
        ``[graph]`` from ``data`` in floats.
    lmi : LMISection, optional
        ``[lmi]`` as the exact reader read it; default: the defaults.

    Returns
    -------
    Scenario
        The validated scenario (``gains`` a float :class:`lagproof.lmi.Gains`, ``K3``
        None when not given).

    Raises
    ------
    ValueError
        ``"WHERE: ..."`` naming the offending section and key.
    """
    if not isinstance(data, dict):
        raise _err(where, "scenario must be a table")
    allowed = {"graph", "gains", "lmi", "name", "description", *SECTIONS}
    bad = set(data) - allowed
    if bad:
        raise _err(where, unknown_keys(bad, allowed, "top level"))
    graph = graph if graph is not None else _graph_float(data.get("graph"), where)
    N = graph.N
    gains = None
    n = None
    if "gains" in data:
        g = data["gains"]
        if not isinstance(g, dict):
            raise _err(where, "[gains] must be a table")
        bad = set(g) - {"n", "K1", "K2", "beta", "K3"}
        if bad:
            raise _err(where, f"unknown key(s) {sorted(bad)} in [gains]")
        n = g.get("n")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise _err(where, "[gains].n must be a positive integer")
        arrays = {}
        try:
            for k in ("K1", "K2", "beta", "K3"):
                if k not in g:
                    if k == "K3":
                        continue
                    raise ValueError(f"[gains].{k} is required")
                v = g[k]
                scale = None
                if isinstance(v, dict):
                    scale = v.get("scale", 1)
                    _num(scale, f"[gains].{k}.scale")
                    v = v.get("values")
                arr = _table(v, f"[gains].{k}", N, n)
                if scale is not None:
                    # the float nearest the exact product, as certify's rationals round
                    arr = _exact_scaled(scale, v, arr.shape)
                if np.any(arr <= 0):
                    raise ValueError(f"[gains].{k}: gains must be positive")
                arrays[k] = arr
            gains = Gains(**arrays)
        except ValueError as exc:
            raise _err(where, str(exc)) from exc
    parsed = parse_sections(data, where, N, n)
    if n is None:
        if parsed.params is None:
            raise _err(where, "n is unknown: give [gains].n or [arms]")
        n = parsed.params[0].n
    name = data.get("name", where)
    return Scenario(
        name=str(name),
        graph=graph,
        n=int(n),
        problem=problem,
        gains=gains,
        params=parsed.params,
        leader=parsed.leader,
        disturbance=parsed.disturbance,
        initial=parsed.initial,
        law=parsed.law,
        settings=parsed.settings,
        perturbations=parsed.perturbations,
        lmi=lmi if lmi is not None else LMISection(),
    )


def load_scenario(
    path: Path | str, route: str | None = None, *, require_gains: bool = True
) -> Scenario:
    """Read a scenario file: the one reader of the format, for every command.

    The whole document goes first through the bounded exact parser, the graph as
    ``certify`` reads it (exact ``H``, canonical keys), so that ``montecarlo``, ``sweep``,
    ``synthesize`` and ``simulate`` never accept what ``certify`` refuses; ``[gains]`` and
    ``[lmi]`` are read exactly (:func:`lagproof.scenario.exact.read_exact`, with the cost of
    ``route`` estimated before work), and the simulation sections as floats derived from
    the same numbers.

    Parameters
    ----------
    path : path-like
        The scenario TOML file (UTF-8).
    route : {"margin", "feasibility", "check", "given-P"} or None
        The LMI work that will follow, as in :func:`~lagproof.scenario.exact.read_exact`.
    require_gains : bool
        ``True`` (``certify``, ``synthesize``): ``[gains]`` is required and every
        simulation section is checked against the law (shapes of ``x0``, ``est``).
        ``False`` (the simulation commands): a scenario of a law without Theorem 1's gains
        (law (14), a plugin law) is read too, with ``problem`` None.

    Returns
    -------
    Scenario
        Named by its ``name`` key or else the file's stem.

    Raises
    ------
    ValueError
        ``"FILE: ..."`` for a missing file, non-UTF-8 text, invalid TOML, a bad key, or
        too expensive (:class:`lagproof.cost.CostError`).
    """
    path = Path(path)
    where = str(path)  # the file as the user named it
    if require_gains:
        exact = read_exact(path, route, sections=validate_sections)
    try:
        raw = read_input(path, where)
        data = tomllib.loads(raw.decode("utf-8"), parse_float=Decimal)
    except FileNotFoundError as exc:
        raise _err(where, "file not found") from exc
    except IsADirectoryError as exc:
        raise _err(where, "is a directory, not a scenario file") from exc
    except UnicodeDecodeError as exc:
        raise _err(where, f"not UTF-8 text ({exc})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise _err(where, f"invalid TOML ({exc})") from exc
    if not require_gains:
        from lagproof.numbers import load_toml

        graph = exact_graph(load_toml(raw, where).get("graph"), where)
        exact = read_exact(path, route) if "gains" in data else None
    else:
        graph = exact.graph
    problem, lmi = (None, None) if exact is None else (exact.problem, exact.lmi)
    sc = scenario_from_dict(data, where, problem, graph, lmi)
    if "name" not in data:
        sc = dataclasses.replace(sc, name=path.stem)
    return sc


def validate_sections(data: dict, graph: LeaderGraph, where: str, n: int) -> None:
    """Check the simulation sections of a scenario ``certify`` reads (every key, every shape).

    Passed by :func:`lagproof.scenario.load_scenario` to the exact reader, so that
    ``certify`` never proves a scenario that ``montecarlo`` rejects (e.g. an ``x0`` of the
    wrong length).

    Parameters
    ----------
    data : dict
        The parsed TOML document.
    graph : LeaderGraph
        The graph as the exact reader built it.
    where : str
        The file (prefix of messages).
    n : int
        Joints.

    Raises
    ------
    ValueError
        ``"FILE: ..."`` naming the offending key.
    """
    check_sections(data, where, graph.N, n)
    if not any(k in data for k in SECTIONS):
        return
    sc = scenario_from_dict(_plain(data), where, None, graph)
    if all(getattr(sc, k) is not None for k in ("params", "leader", "initial")):
        try:
            sc.setup()  # shapes of every array (x0, est) against N, n and the law
        except ValueError as exc:
            raise _err(where, str(exc)) from exc
