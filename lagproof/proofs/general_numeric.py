"""Numeric corroboration of the general decisions at N = 64 agents.

Every block statement of a :class:`~lagproof.proofs.general_core.GeneralStep` (its
:class:`~lagproof.proofs.general_core.NumericCase` entries: the identities of eqs.
(3)-(21) as printed and corrected, and the inequalities of eqs. (8) and (21)) is
evaluated on random data: :func:`numeric_env` draws a random leader graph
(``H = L + B``), a positive-definite ``P``, diagonal gains and block-diagonal model
matrices with Property 2 (``C = ½(Ṁ − S)``); :data:`RELATIONS` judges a case from its
value and scale, giving a :class:`NumericResult`.  The loop over all steps is
:func:`lagproof.proofs.general.corroborate_numeric`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lagproof.proofs.blockalgebra import (
    Atom,
    NumericEnv,
    evaluate,
    evaluate_normal_form,
)
from lagproof.proofs.general_core import (
    _S,
    NUMERIC_FAIL,
    NUMERIC_RTOL,
    NUMERIC_SEED,
    NumericCase,
)

__all__ = ["RELATIONS", "NumericResult", "numeric_env"]


def _block_diag(blocks: Sequence[np.ndarray]) -> np.ndarray:
    r = sum(b.shape[0] for b in blocks)
    c = sum(b.shape[1] for b in blocks)
    out = np.zeros((r, c))
    i = j = 0
    for b in blocks:
        out[i : i + b.shape[0], j : j + b.shape[1]] = b
        i += b.shape[0]
        j += b.shape[1]
    return out


def numeric_env(N: int = 64, n: int = 3, d: int = 2, seed: int = NUMERIC_SEED) -> NumericEnv:
    """Random data on a random leader graph (``lagproof.graphs.random_leader_graph``).

    Parameters
    ----------
    N, n, d : int
        Agents (``N >= 2``), joints, parameters per agent.
    seed : int
        Seed of the graph and of every random value (``np.random.default_rng``).

    Returns
    -------
    NumericEnv
        ``H = L + B`` of the graph; ``P`` symmetric positive definite; positive diagonal
        gains; block-diagonal ``M`` (SPD), ``Ṁ`` (symmetric), ``S`` (skew), ``C = ½(Ṁ − S)``
        (Property 2), ``Y``, ``Ξ`` (SPD), ``Γ = Ξ⁻¹``; random vectors.
    """
    from lagproof.graphs import random_leader_graph

    for name, v, lo in (("N", N, 2), ("n", n, 1), ("d", d, 1)):
        if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < lo:
            raise ValueError(f"{name} must be an int >= {lo}, got {v!r}")
    rng = np.random.default_rng(seed)
    graph = random_leader_graph(N, seed=seed, p=min(1.0, 4.0 / N), weighted=True)
    m, dm = n * N, d * N
    R = rng.normal(size=(N, N))
    P = R @ R.T / N + np.eye(N)

    def spd(k: int) -> np.ndarray:
        A = rng.normal(size=(k, k))
        return A @ A.T + k * np.eye(k)

    def sym(k: int) -> np.ndarray:
        A = rng.normal(size=(k, k))
        return (A + A.T) / 2

    def skew(k: int) -> np.ndarray:
        A = rng.normal(size=(k, k))
        return (A - A.T) / 2

    Mb = [spd(n) for _ in range(N)]
    Md = _block_diag([sym(n) for _ in range(N)])
    S = _block_diag([skew(n) for _ in range(N)])
    Xb = [spd(d) for _ in range(N)]
    vals = {
        "H": graph.H,
        "P": P,
        "M": _block_diag(Mb),
        "M⁻¹": _block_diag([np.linalg.inv(B) for B in Mb]),
        "Ṁ": Md,
        "S": S,
        "C": (Md - S) / 2,
        "Y": _block_diag([rng.normal(size=(n, d)) for _ in range(N)]),
        "Ξ": _block_diag(Xb),
        "Γ": _block_diag([np.linalg.inv(B) for B in Xb]),
    }
    for g in ("K1", "K2", "K3", "β"):
        vals[g] = np.diag(rng.uniform(0.5, 2.0, m))
    for a in vars(_S).values():
        if isinstance(a, Atom) and a.cols == "1" and a.name not in vals:
            vals[a.name] = rng.normal(size=m if a.rows == "nN" else dm)
    scal = {
        sym_: float(rng.uniform(0.5, 2.0))
        for sym_ in (_S.gamma, _S.c1, _S.c2, _S.eps, _S.kappa, _S.b, _S.lam1, _S.lamN, _S.p)
    }
    return NumericEnv(N, n, d, vals, scal)


@dataclass(frozen=True)
class NumericResult:
    """Outcome of one :class:`NumericCase`.

    Attributes
    ----------
    step_id, name, relation : str
    value : float
        ``‖lhs − rhs‖`` for ``==``/``!=``, the gap ``lhs − rhs`` for ``>=``/``<``, both
        sides evaluated *as built* (before any rewriting of the block algebra).
    scale : float
        ``Σ|terms|`` of both sides' normal forms (the relative tolerance is applied to it).
    normal_form_gap : float
        Largest relative difference between a side as built and its normal form (a
        numeric check of the rewriting rules at this size).
    ok : bool
        The relation holds numerically within :data:`NUMERIC_RTOL` / :data:`NUMERIC_FAIL`
        and both normal forms agree with the expressions as built within ``NUMERIC_RTOL``.
    """

    step_id: str
    name: str
    relation: str
    value: float
    scale: float
    normal_form_gap: float
    ok: bool


def _run_case(step_id: str, case: NumericCase, base: NumericEnv) -> NumericResult:
    env = NumericEnv(base.N, base.n, base.d, dict(base.values), dict(base.scalars))
    if case.point is not None:
        # point() returns atom values and may also set scalars (on this copy)
        env = env.with_values(case.point(env))
    for atom, (fn, args) in case.opaque.items():
        vals = [np.asarray(evaluate(a, env)[0], dtype=float).reshape(-1) for a in args]
        env = env.with_values({atom.name: fn(*vals)})
    sides = []
    nf_gap = 0.0
    for e in (case.lhs, case.rhs):
        v, sc = evaluate(e, env)
        vn, _ = evaluate_normal_form(e, env)
        v = np.asarray(v, dtype=float)
        nf_gap = max(
            nf_gap, float(np.linalg.norm(v - np.asarray(vn, dtype=float))) / max(sc, 1e-300)
        )
        sides.append((v, sc))
    (lv, ls), (rv, rs) = sides
    diff = lv - rv
    scale = ls + rs
    value = float(np.linalg.norm(diff)) if case.relation in ("==", "!=") else float(diff)
    ok = RELATIONS[case.relation](value, scale) and nf_gap <= NUMERIC_RTOL
    return NumericResult(step_id, case.name, case.relation, value, scale, nf_gap, bool(ok))


#: How a :class:`NumericCase` relation is judged from (value, scale).
RELATIONS = {
    "==": lambda v, s: v <= NUMERIC_RTOL * s,
    "!=": lambda v, s: v > NUMERIC_FAIL * s,
    ">=": lambda v, s: v >= -NUMERIC_RTOL * s,
    "<": lambda v, s: v < -NUMERIC_FAIL * s,
}
