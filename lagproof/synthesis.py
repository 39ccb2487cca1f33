"""Gain synthesis for Theorem 1 with exact certificates (Sect. 3.1, Remark 1).

For fixed gains, ``Φ(P) ≻ 0`` is an LMI in ``P``; the gains enter Φ polynomially
(``K1 K2 K1`` cubic terms, ``P K1`` products), so choosing gains and ``P`` together
is not an LMI.  This module searches the gains of law (3) *around* the inner LMI: each
gain point is one structured margin problem (:func:`lagproof.margins.margin`, i.e.
:func:`lagproof.lmi.maximise_margin_barrier`, the fast block route), and only the final
point is certified exactly (:func:`lagproof.margins.certified_margin`, i.e.
:func:`lagproof.certify.certify`, rational ``P``).  It also simulates law (3) under
candidate gains side by side (:func:`compare_closed_loop`).

The margin of given gains, its normalisation, the gain families and margin maps are
:mod:`lagproof.margins`; their names are re-exported here (``from lagproof.synthesis
import margin_map`` works).

The margin and the scale the search keeps
-----------------------------------------
``margin(K1, K2, β) = max { t : Φ(P) ⪰ tI, P ⪰ tI, Q(P) ⪰ tI }`` over symmetric ``P``
(:data:`lagproof.margins.NORMALISATION`).  It grows roughly like ``s³`` under the time
scaling ``(K1, K2, β) → s (K1, K2, β)``, so gains are compared at equal controller scale
``σ`` (:func:`lagproof.margins.controller_scale`, the geometric mean of the entries of
``K1 + K2`` and ``β``), and the search keeps ``σ`` equal to the reference's (the
scenario's gains, e.g. the paper's).  Law (3) uses the gains only through ``K1 + K2``,
``β`` (and ``K3``, which is not in Φ): the split ``K1 = θ (K1 + K2)`` is an *analysis*
choice, free for the same controller.  The search therefore reports three margins on the
same scale: the reference gains as given, the reference *controller* with its best
split, and the best controller.

Search method
-------------
Coordinates: ``log(K1 + K2)_j``, ``log β_j`` (``j = 1..n``) within a factor ``box`` of
the reference, on the hyperplane ``Σ log = const`` (equal ``σ``), and ``θ_j`` in
``theta_bounds``.  The margin is the optimal value of an SDP whose data move
polynomially with the gains: continuous but nonsmooth (a minimum eigenvalue) and
nonconvex in the gains, with a handful of variables (``2`` or ``3n``) and an inner
solve of milliseconds at small N.  Hence a derivative-free *pattern search* on an exact
lattice (:func:`_optimise`): coordinates move by integer multiples of
:data:`LATTICE_UNIT` along directions that keep the scale constraint exactly, the step
halves when no neighbour improves, and margins are compared after rounding to a grid of
:data:`VALUE_QUANTUM` times the reference margin (a move must gain two grid steps).  The
search is restarted from the reference, from the scalar family's optimum (per-joint) and
from seeded random points of the box (the outer problem is nonconvex), best point kept.
It is a *local* search: the result is the best of its starts (all reported in
``SynthesisResult.starts``), not a global optimum.

Why not a trust-region method (COBYQA, used before): its path depends on the last bits
of every margin it is given and of its own BLAS-backed linear algebra, so two machines
returned different gains (``K1 = [0.2161, 0.2161]`` against ``[0.2152, 0.08609]`` on
Example 1).  On the lattice every decision compares integers derived from margins whose
machine-to-machine noise (~1e-12) is far below the grid, so the path, the gains and the
certificate are the same everywhere.  Bisection would need a monotone quantity (there is
none in the gains) and finite-difference gradients of a nonsmooth function are
unreliable; the pattern search needs neither.

Families: ``"scalar"`` (Remark 1, coordinates ``(k, β)``, ``θ = 1/2``) and
``"per-joint"`` (``K1[j], K2[j], beta[j]``), see :class:`lagproof.margins.GainFamily`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np

from lagproof.certify import Certificate, ExactProblem
from lagproof.lmi import Gains
from lagproof.margins import (
    FAMILIES,
    NORMALISATION,
    GainFamily,
    MarginMap,
    MarginPoint,
    certified_margin,
    controller_scale,
    margin,
    margin_map,
    rescale,
)
from lagproof.margins import SEARCH_RTOL as SEARCH_RTOL

__all__ = [
    "FAMILIES",
    "NORMALISATION",
    "GainFamily",
    "MarginMap",
    "MarginPoint",
    "SynthesisResult",
    "certified_margin",
    "compare_closed_loop",
    "controller_scale",
    "margin",
    "margin_map",
    "margin_solves",
    "rescale",
    "synthesize",
]


def _sig(x: float, digits: int) -> Fraction:
    """``x`` rounded to ``digits`` significant decimal digits, as an exact rational."""
    return Fraction(Decimal(f"{x:.{digits}g}"))


# ---------------------------------------------------------------------- search
@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Outcome of :func:`synthesize`.

    Attributes
    ----------
    family : str
    normalisation : str
        :data:`NORMALISATION`.
    scale : float
        The controller scale ``σ`` kept fixed (the reference's).
    box : float
        Factor bounding ``K1 + K2`` and ``β`` around the reference.
    reference : ExactProblem
        The reference (scenario) problem.
    reference_margin : float
        Float joint margin of the reference gains as given.
    reference_certified : Fraction or None
        Its exact lower bound (``None``: not proven).
    split_problem : ExactProblem or None
        The reference controller (same ``K1 + K2``, ``β``) with the best ``K1/K2`` split
        (``"per-joint"`` only).
    split_margin, split_certified : float, Fraction or None
    best : ExactProblem
        The synthesised gains, rounded to ``digits`` significant digits (exact).
    best_margin : float
    certified : Fraction or None
        Proven lower bound on the joint margin of ``best`` (``None``: not proven).
    certificate : Certificate or None
        The exact certificate of ``best`` (rational P).
    evaluations : int
        Inner margin solves.
    starts : tuple of (tuple of float, float)
        Each start's final coordinates and margin.
    seconds : float
    """

    family: str
    normalisation: str
    scale: float
    box: float
    reference: ExactProblem
    reference_margin: float
    reference_certified: Fraction | None
    split_problem: ExactProblem | None
    split_margin: float | None
    split_certified: Fraction | None
    best: ExactProblem
    best_margin: float
    certified: Fraction | None
    certificate: Certificate | None
    evaluations: int
    starts: tuple = field(default_factory=tuple)
    seconds: float = 0.0

    @property
    def proven(self) -> bool:
        """The synthesised gains' margin is proven exactly (positive)."""
        return self.certified is not None and self.certified > 0

    @property
    def improvement(self) -> float | None:
        """``certified / reference_certified`` (``None`` if either is not proven)."""
        if self.certified is None or not self.reference_certified:
            return None
        return float(self.certified / self.reference_certified)

    def to_json(self) -> dict:
        """JSON-ready dictionary (rationals as exact strings, floats rounded to 6 digits)."""

        def gains(p: ExactProblem | None) -> dict | None:
            if p is None:
                return None
            s = lambda M: [[str(x) for x in r] for r in M]  # noqa: E731
            S = [
                [str(a + b) for a, b in zip(r1, r2, strict=True)]
                for r1, r2 in zip(p.K1, p.K2, strict=True)
            ]
            return {"K1": s(p.K1), "K2": s(p.K2), "beta": s(p.beta), "K1+K2": S}

        r6 = lambda x: None if x is None else float(f"{x:.6g}")  # noqa: E731
        fr = lambda x: None if x is None else str(x)  # noqa: E731
        return {
            "format": "lagproof-synthesis-1",
            "family": self.family,
            "normalisation": self.normalisation,
            "controller_scale_sigma": r6(self.scale),
            "box_factor": self.box,
            "reference": {
                "gains": gains(self.reference),
                "margin_float": r6(self.reference_margin),
                "certified_margin": fr(self.reference_certified),
                "certified_margin_float": r6(
                    None if self.reference_certified is None else float(self.reference_certified)
                ),
            },
            "reference_controller_best_split": None
            if self.split_problem is None
            else {
                "gains": gains(self.split_problem),
                "margin_float": r6(self.split_margin),
                "certified_margin": fr(self.split_certified),
            },
            "best": {
                "gains": gains(self.best),
                "margin_float": r6(self.best_margin),
                "certified_margin": fr(self.certified),
                "certified_margin_float": r6(
                    None if self.certified is None else float(self.certified)
                ),
                "ratio_to_reference": r6(self.improvement),
            },
            "proven": self.proven,
            "certificate": None if self.certificate is None else self.certificate.to_json(),
            "evaluations": self.evaluations,
        }


def _per_joint_mean(M: Sequence[Sequence[Fraction]]) -> np.ndarray:
    a = np.array([[float(x) for x in r] for r in M])
    return np.exp(np.log(a).mean(axis=0))


class _Search:
    """Coordinates ``u = [log S_j, log β_j, θ_j]`` (per-joint) or ``[log k, log β]`` (scalar)."""

    def __init__(self, family: GainFamily, H: np.ndarray, form: str, lyapunov: str | None):
        self.family, self.H, self.form, self.lyapunov = family, H, form, lyapunov
        self.evaluations = 0

    def gains(self, u: np.ndarray) -> Gains:
        n, fam = self.family.n, self.family
        if fam.kind == "scalar":
            return fam.gains(np.exp(u))
        S, b, th = np.exp(u[:n]), np.exp(u[n : 2 * n]), u[2 * n :]
        return fam.gains(np.concatenate([th * S, (1 - th) * S, b]))

    def value(self, u: np.ndarray) -> float:
        self.evaluations += 1
        try:
            return margin(self.H, self.gains(u), self.form, self.lyapunov)[0]
        except (ValueError, np.linalg.LinAlgError):
            return float("-inf")


#: Search lattice: coordinates move by integer multiples of this (a power of two, so every
#: lattice point ``start + LATTICE_UNIT * d`` is computed the same way on every machine).
LATTICE_UNIT = 2.0**-9
#: First poll step of the pattern search, in lattice units (0.25 in log scale / θ).
FIRST_STEP = 2**7
#: Margins are compared on a grid of this relative size (of the reference margin): the
#: inner solve is accurate to SEARCH_RTOL, and float noise between machines (~1e-12) must
#: not decide a comparison.  A move is taken only when it gains at least two grid steps.
VALUE_QUANTUM = 1e-5


def _optimise(
    search: _Search,
    starts: list[np.ndarray],
    lo: np.ndarray,
    hi: np.ndarray,
    directions: Sequence[Sequence[int]],
    max_evals: int,
    quantum: float,
) -> list[tuple[np.ndarray, float]]:
    """Deterministic pattern search on an exact lattice, from each start.

    Points are ``u = start + LATTICE_UNIT · d`` with integer ``d``; each poll tries
    ``± step · direction`` for every direction (integer vectors; those that must keep a
    linear equality have zero sum over its coordinates), takes the best neighbour whose
    quantised margin ``round(value / quantum)`` beats the current one by at least two
    quanta (ties: the first in poll order), and halves ``step`` when none does, down to one
    lattice unit or ``max_evals`` evaluations.  Every decision is a comparison of
    integers computed from a margin with ~1e-12 float noise on a grid of ``quantum``, so
    the path and the result are the same on every machine (up to a probability of about
    ``noise / quantum`` per comparison near a tie).

    Parameters
    ----------
    search : _Search
        The objective (joint margin of the gains at ``u``).
    starts : list of ndarray
        Start points (need not be lattice points: the lattice is anchored at each).
    lo, hi : ndarray
        Bounds of ``u``.
    directions : sequence of integer sequences
        Poll directions.
    max_evals : int
        Margin solves per start.
    quantum : float
        Grid of the compared margins (> 0).

    Returns
    -------
    list of (u, margin)
        The best point of each run and its margin (as computed, not quantised).
    """
    D = [np.asarray(d, dtype=np.int64) for d in directions]
    out = []
    for u0 in starts:
        u0 = np.asarray(u0, float)
        seen: dict[tuple[int, ...], float] = {}

        def value(d: np.ndarray, u0: np.ndarray = u0, seen: dict = seen) -> float:
            key = tuple(int(x) for x in d)
            if key not in seen:
                u = u0 + LATTICE_UNIT * d.astype(float)
                inside = bool(np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12))
                seen[key] = search.value(u) if inside else float("-inf")
            return seen[key]

        def q(v: float) -> float:
            return math.floor(v / quantum + 0.5) if math.isfinite(v) else -math.inf

        d_cur = np.zeros(u0.size, dtype=np.int64)
        v_cur = value(d_cur)
        step = FIRST_STEP
        while step >= 1 and len(seen) < max_evals + 1:
            best_d, best_q = None, q(v_cur) + 1  # must beat by >= 2 quanta
            for direction in D:
                for sign in (1, -1):
                    if len(seen) >= max_evals + 1:
                        break
                    d = d_cur + sign * step * direction
                    qv = q(value(d))
                    if qv > best_q:
                        best_d, best_q = d, qv
            if best_d is None:
                step //= 2
            else:
                d_cur = best_d
                v_cur = seen[tuple(int(x) for x in d_cur)]
        out.append((u0 + LATTICE_UNIT * d_cur.astype(float), v_cur))
    return out


def _directions(m: int, keep_sum: Sequence[int], free: Sequence[int]) -> list[list[int]]:
    """Poll directions in ``R^m``: ``e_i − e_j`` for ``i < j`` in ``keep_sum`` (their sum
    stays fixed: the equal-scale hyperplane), then ``e_k`` for each ``k`` in ``free``."""
    out = []
    for a, i in enumerate(keep_sum):
        for j in keep_sum[a + 1 :]:
            d = [0] * m
            d[i], d[j] = 1, -1
            out.append(d)
    for k in free:
        d = [0] * m
        d[k] = 1
        out.append(d)
    return out


def _exact(problem: ExactProblem, gains: Gains, digits: int) -> ExactProblem:
    """``gains`` rounded to ``digits`` significant digits, with ``problem``'s H, form, Q."""
    r = lambda a: [[_sig(float(x), digits) for x in row] for row in a]  # noqa: E731
    return ExactProblem(
        problem.H, r(gains.K1), r(gains.K2), r(gains.beta), problem.form, problem.lyapunov
    )


def margin_solves(family: str = "per-joint", starts: int = 4, max_evals: int = 150) -> int:
    """Upper bound on the float margin solves of :func:`synthesize` (for the cost guard).

    Every pattern-search run evaluates its start plus at most ``max_evals`` points; there
    are ``starts`` runs, plus (``"per-joint"``) the reference's split and the scalar
    family's run, plus the reference, the split and the best gains once more.

    Parameters
    ----------
    family : {"scalar", "per-joint"}
    starts : int
        As in :func:`synthesize`.
    max_evals : int
        As in :func:`synthesize`.

    Returns
    -------
    int
    """
    runs = starts + (2 if family == "per-joint" else 0)
    return runs * (max_evals + 1) + 3


def synthesize(
    problem: ExactProblem,
    family: str = "per-joint",
    box: float = 4.0,
    theta_bounds: tuple[float, float] = (0.05, 0.95),
    starts: int = 4,
    seed: int = 0,
    max_evals: int = 150,
    digits: int = 4,
    decimals: int | None = None,
) -> SynthesisResult:
    """Gains of law (3) maximising the certified joint margin at the reference's scale.

    See the module docstring for the margin, the normalisation and the method.

    Parameters
    ----------
    problem : ExactProblem
        The reference: exact ``H``, gains (e.g. the paper's), Φ form and Lyapunov form.
    family : {"scalar", "per-joint"}
    box : float
        ``K1 + K2`` and ``β`` stay within ``[ref / box, ref · box]`` per joint (> 1).
    theta_bounds : (float, float)
        Bounds of the split ``θ_j = K1_j / (K1 + K2)_j`` (``"per-joint"``), in (0, 1).
    starts : int
        Number of pattern-search runs: from the reference, then seeded random points.
    seed : int
        Seed of the random starts (``np.random.default_rng``).
    max_evals : int
        Inner margin solves per run.
    digits : int
        Significant digits of the reported (exact, rational) gains.
    decimals : int, optional
        Rounding of P before the exact proof (default: the machine-independent grid of
        :func:`lagproof.tolerance.grid_decimals`).

    Returns
    -------
    SynthesisResult
    """
    t0 = time.perf_counter()
    if not isinstance(problem, ExactProblem):
        raise ValueError(f"problem must be an ExactProblem, got {type(problem).__name__}")
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    if not (np.isfinite(box) and box > 1):
        raise ValueError(f"box must be a finite factor > 1, got {box!r}")
    lo_t, hi_t = theta_bounds
    if not 0 < lo_t < hi_t < 1:
        raise ValueError(f"theta_bounds must satisfy 0 < lo < hi < 1, got {theta_bounds!r}")
    for name, v in (("starts", starts), ("max_evals", max_evals), ("digits", digits)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    N, n = problem.N, problem.n
    H = problem.H_float()
    fam = GainFamily(family, N, n)
    ref_gains = problem.gains()
    sigma = controller_scale(ref_gains)
    search = _Search(fam, H, problem.form, problem.lyapunov)
    ref_margin = margin(H, ref_gains, problem.form, problem.lyapunov)[0]
    # the grid on which margins are compared (module docstring, "Search method")
    quantum = VALUE_QUANTUM * (
        abs(ref_margin) if math.isfinite(ref_margin) and ref_margin else 1e-3
    )
    ref_cert, _ = certified_margin(problem, decimals)
    rng = np.random.default_rng(seed)
    L = math.log(box)
    S_ref = _per_joint_mean(problem.K1) + _per_joint_mean(problem.K2)
    b_ref = _per_joint_mean(problem.beta)
    theta_ref = np.clip(_per_joint_mean(problem.K1) / S_ref, lo_t, hi_t)
    split_problem = split_margin = split_cert = None
    if family == "scalar":
        c = fam.coordinates(ref_gains)
        u_ref = np.log(c)
        lo, hi = u_ref - L, u_ref + L
        # σ = sqrt(2k β): log k + log β fixed
        A = np.array([1.0, 1.0])
    else:
        u_ref = np.concatenate([np.log(S_ref), np.log(b_ref), theta_ref])
        lo = np.concatenate([u_ref[: 2 * n] - L, np.full(n, lo_t)])
        hi = np.concatenate([u_ref[: 2 * n] + L, np.full(n, hi_t)])
        A = np.concatenate([np.ones(2 * n), np.zeros(n)])
        # the reference controller's best split: only θ moves
        fixed = u_ref.copy()
        lo_s, hi_s = fixed.copy(), fixed.copy()
        lo_s[2 * n :], hi_s[2 * n :] = lo_t, hi_t
        split = _optimise(
            search,
            [fixed],
            lo_s,
            hi_s,
            _directions(3 * n, [], range(2 * n, 3 * n)),
            max_evals,
            quantum,
        )
        u_split, split_margin = max(split, key=lambda r: r[1])
        rounded = _exact(problem, search.gains(u_split), digits)
        # K2 = (K1 + K2) - K1 exactly: the same controller as the reference, only the split moves
        K2 = [
            [a + b - c for a, b, c in zip(r1, r2, r3, strict=True)]
            for r1, r2, r3 in zip(problem.K1, problem.K2, rounded.K1, strict=True)
        ]
        split_problem = ExactProblem(
            problem.H, rounded.K1, K2, problem.beta, problem.form, problem.lyapunov
        )
        split_margin = margin(H, split_problem.gains(), problem.form, problem.lyapunov)[0]
        split_cert, _ = certified_margin(split_problem, decimals)
    b_eq = math.fsum(u_ref[A > 0])
    start_points = [u_ref]
    if family == "per-joint":
        # the scalar family (θ = 1/2, equal joints) is a subset of the per-joint one: its
        # optimum, embedded exactly (same σ), is a start, so per-joint >= scalar always
        sc = _Search(GainFamily("scalar", N, n), H, problem.form, problem.lyapunov)
        cs = GainFamily("scalar", N, n).coordinates(ref_gains)
        us = np.log(cs)
        runs_s = _optimise(sc, [us], us - L, us + L, _directions(2, [0, 1], []), max_evals, quantum)
        search.evaluations += sc.evaluations
        (lk, lb), _ = runs_s[0]
        emb = np.concatenate([np.full(n, lk + math.log(2)), np.full(n, lb), np.full(n, 0.5)])
        if np.all(emb >= lo) and np.all(emb <= hi):
            start_points.append(emb)
    while len(start_points) < starts:
        u = rng.uniform(lo, hi)
        # move the log-scale coordinates onto the equal-σ hyperplane (A u = b_eq); math.fsum,
        # not a BLAS dot product, so that every machine computes the same start
        k = A > 0
        u[k] += (b_eq - math.fsum(u[k])) / int(k.sum())
        start_points.append(np.clip(u, lo, hi))
    m = u_ref.size
    on_plane = [i for i in range(m) if A[i] > 0]
    free = [i for i in range(m) if A[i] == 0]
    runs = _optimise(
        search, start_points, lo, hi, _directions(m, on_plane, free), max_evals, quantum
    )
    # the best run by quantised margin; ties go to the earliest start (reference first)
    u_best, _ = max(
        runs, key=lambda r: math.floor(r[1] / quantum + 0.5) if math.isfinite(r[1]) else -math.inf
    )
    g = search.gains(u_best)
    best = _exact(problem, g, digits)
    best_margin = margin(H, best.gains(), problem.form, problem.lyapunov, rtol=1e-7)[0]
    cert_m, out = certified_margin(best, decimals)
    certificate = getattr(out, "certificate", None) if cert_m is not None else None
    return SynthesisResult(
        family=family,
        normalisation=NORMALISATION,
        scale=sigma,
        box=float(box),
        reference=problem,
        reference_margin=ref_margin,
        reference_certified=ref_cert,
        split_problem=split_problem,
        split_margin=split_margin,
        split_certified=split_cert,
        best=best,
        best_margin=best_margin,
        certified=cert_m,
        certificate=certificate,
        evaluations=search.evaluations,
        starts=tuple((tuple(float(v) for v in u), float(m)) for u, m in runs),
        seconds=time.perf_counter() - t0,
    )


# ----------------------------------------------------------- closed loop
def compare_closed_loop(setup: Any, candidates: dict[str, Gains]) -> dict[str, Any]:
    """Simulate law (3) with each candidate's gains on the same network, side by side.

    The candidates are independent copies of ``setup``'s network stacked into one
    block-diagonal network (:mod:`lagproof.robustness`), so the comparison costs about one
    run.  Law (3) sees ``K1 + K2``, ``β`` and ``setup.law.K3`` (not in Φ, kept); sampled
    data at ``setup.settings.sample_period``.  What a larger margin buys (or not) is read
    off the returned :class:`~lagproof.metrics.ClosedLoopMetrics`: residual tracking
    error, settling time, chattering index and peak torque.

    Parameters
    ----------
    setup : lagproof.scenario.model.MonteCarloSetup
        Network, leader, disturbance, initial state, law (3) settings and run settings.
    candidates : dict of name -> Gains
        ``(N, n)`` gains per candidate (e.g. ``{"paper": ..., "synthesised": ...}``).

    Returns
    -------
    dict of name -> ClosedLoopMetrics or str
        A string (``"diverged at t = ..."``) for a candidate whose run blew up.
    """
    import scipy.sparse

    from lagproof.controllers import Eq3Gains, Eq3Law, GraphArrays
    from lagproof.imperfect import ImperfectController
    from lagproof.metrics import closed_loop_metrics
    from lagproof.models import planar_arm
    from lagproof.scenario.model import ReplicaDisturbance
    from lagproof.simulate import InitialState, Network, SimulationDiverged, simulate

    if not candidates:
        raise ValueError("candidates is empty")
    N, n = setup.N, setup.n
    for name, g in candidates.items():
        if not isinstance(g, Gains) or g.N != N or g.n != n:
            raise ValueError(f"candidate {name!r} must be Gains of shape N x n = {N} x {n}")
    st, law = setup.settings, setup.law
    names = list(candidates)
    out: dict[str, Any] = {}
    while names:
        R = len(names)
        A = scipy.sparse.block_diag([setup.graph.adjacency] * R, format="csr").toarray()
        graph = GraphArrays(A, np.tile(setup.graph.pinning, R))
        dist = None
        if setup.disturbance is not None:
            parts = setup.disturbance.arrays(N)
            dist = ReplicaDisturbance(*(np.tile(p, (R, 1)) for p in parts))
        net = Network(planar_arm(n).numeric(list(setup.params) * R), graph, dist)
        stack = lambda key: np.vstack([getattr(candidates[k], key) for k in names])  # noqa: E731
        K3 = np.asarray(law.K3, float)
        inner = Eq3Law(
            Eq3Gains(
                K1=stack("K1"),
                K2=stack("K2"),
                K3=np.tile(K3, (R, 1)) if K3.ndim == 2 else K3,
                beta=stack("beta"),
                gamma=float(law.gamma),
                coupling=law.coupling,
            )
        )
        M = R * N
        z = np.zeros(M)
        ctrl = ImperfectController(inner, None, z, z, z.astype(int), np.ones(M, int), None, graph)
        init = InitialState.stack([setup.initial] * R)
        try:
            res = simulate(
                net,
                ctrl,
                setup.leader,
                init,
                st.horizon,
                **st.sampled(),
            )
        except SimulationDiverged as exc:
            bad = names[exc.agent // N]
            out[bad] = f"diverged at t = {exc.t:.6g} s"
            names.remove(bad)
            continue
        for k, name in enumerate(names):
            sl = slice(k * N, (k + 1) * N)
            out[name] = closed_loop_metrics(
                res.t,
                res.position_error[:, sl],
                res.velocity_error[:, sl],
                res.t_fine,
                res.tau_fine[:, sl],
                float(ctrl.peak[sl].max()),
                st.settle_q,
                st.residual_fraction,
                st.f_cut,
            )
        break
    return {k: out[k] for k in candidates}
