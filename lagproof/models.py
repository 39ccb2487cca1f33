"""Canonical systems shared by the tests, the notebooks, the benchmarks and the paper checks.

Like ``sympy.physics.mechanics.models``: one place that builds the standard
manipulators and test networks, so every user of the suite derives them the same way.

* :func:`planar_arm` -- the ``n``-link planar revolute arm (symbolic, cached).
* :func:`random_scaled_network` -- a seeded random leader network with per-joint
  gains of law (3) scaled to its ``H`` (the test/benchmark family of Theorem 1's LMI).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from numbers import Integral, Real

import numpy as np

from lagproof.dynamics import ArmParameters, PlanarArm
from lagproof.graphs import LeaderGraph, random_leader_graph
from lagproof.lmi import Gains

__all__ = [
    "SCALED_BETA",
    "SCALED_K1",
    "SCALED_K2",
    "ArmParameters",
    "ScaledNetwork",
    "planar_arm",
    "random_scaled_network",
]


def planar_arm(n: int) -> PlanarArm:
    """The ``n``-link planar revolute arm with gravity in the plane (cached: symbolic derivation).

    Parameters
    ----------
    n : int
        Number of links (``>= 1``); a bool (``True``) or float is a ``TypeError``, not
        one link.

    Returns
    -------
    PlanarArm
        Symbolic ``M, C, G`` of eq. (1), with the base-parameter regressor
        (:meth:`~lagproof.dynamics.PlanarArm.regressor`) and vectorised numerics
        (:meth:`~lagproof.dynamics.PlanarArm.numeric`); for ``n = 2`` the two-link
        manipulator of eq. (22).  Cached per ``n`` (shared between callers).

    Examples
    --------
    >>> arm = planar_arm(2)
    >>> arm.M.shape
    (2, 2)
    """
    if isinstance(n, bool) or not isinstance(n, int):
        raise TypeError(f"n must be an integer number of links, got {n!r} ({type(n).__name__})")
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    return _planar_arm(n)


@cache
def _planar_arm(n: int) -> PlanarArm:
    # validated first: functools.cache would map True to a cached planar_arm(1) (True == 1)
    return PlanarArm(n)


#: Per-joint base gains of :func:`random_scaled_network` (two joints): ``K1``, ``K2``
#: are divided by the graph's largest absolute row sum, ``β`` is used as is.  Chosen
#: (not from the paper) so that Theorem 1's LMI is feasible with a margin for the
#: graphs of the benchmark (N = 4 ... 128).
SCALED_K1 = (0.45, 0.25)
SCALED_K2 = (0.47, 0.41)
SCALED_BETA = (2.4, 3.0)


@dataclass(frozen=True, eq=False)
class ScaledNetwork:
    """A leader network and law (3)'s gains scaled to it (:func:`random_scaled_network`).

    Attributes
    ----------
    graph : LeaderGraph
        Directed follower graph with pinning, a spanning tree rooted at the leader.
    gains : Gains
        Per-joint gains shared by all agents (``K = I_N ⊗ diag(k)``).
    row_sum : float
        ``d = max_i Σ_j |h_ij|`` (``‖H‖_∞``), the scale of ``K1`` and ``K2``.
    """

    graph: LeaderGraph
    gains: Gains
    row_sum: float

    @property
    def H(self) -> np.ndarray:
        """``H = L + B`` of the graph (Sect. 2)."""
        return self.graph.H

    @property
    def N(self) -> int:
        """Number of agents."""
        return self.gains.N


def _positive_vector(name: str, v: Sequence[float]) -> np.ndarray:
    arr = np.asarray(v, dtype=float)
    if arr.ndim != 1 or arr.size < 1:
        raise ValueError(f"{name} must be a non-empty vector of per-joint gains, got {v!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must have finite positive entries, got {v!r}")
    return arr


def random_scaled_network(
    N: int,
    seed: int,
    *,
    degree: float = 2.0,
    n_pinned: int | None = None,
    k1: Sequence[float] = SCALED_K1,
    k2: Sequence[float] = SCALED_K2,
    beta: Sequence[float] = SCALED_BETA,
) -> ScaledNetwork:
    """A seeded random leader network with per-joint gains of law (3) scaled to its ``H``.

    The graph is :func:`lagproof.graphs.random_leader_graph` (a random spanning tree
    rooted at the leader plus Erdős–Rényi arrows, unit weights, drawn from
    ``np.random.default_rng(seed)``) with arrow probability ``p = min(1, degree / N)``
    (about ``degree`` extra in-neighbours per agent, whatever ``N``) and up to
    ``n_pinned`` agents pinned to the leader (the tree's root and ``n_pinned - 1``
    random draws, which may coincide with it).  With ``d = max_i Σ_j |h_ij|`` of ``H = L + B``
    (Sect. 2), every agent gets ``K1 = diag(k1)/d``, ``K2 = diag(k2)/d`` and
    ``β = diag(beta)``: dividing by ``d`` keeps ``‖(K1 + K2)(H ⊗ I_n)‖_∞ =
    max(k1 + k2)`` for every graph, the term that ``β`` must dominate in the
    ``(r, r)`` block of Theorem 1's Φ (eq. (10)).

    Parameters
    ----------
    N : int
        Number of agents (>= 1).
    seed : int
        Seed of ``np.random.default_rng`` (>= 0); the same seed gives the same network.
    degree : float
        Expected number of random arrows into each agent (> 0, finite).
    n_pinned : int, optional
        At most this many agents are pinned to the leader, ``1 <= n_pinned <= N``;
        default ``max(1, N // 8)``.
    k1, k2, beta : sequence of float
        Per-joint base gains (one entry per joint, the same length, positive).

    Returns
    -------
    ScaledNetwork
        The graph, the scaled gains and the row sum ``d`` they were scaled by.

    Raises
    ------
    TypeError
        ``N``, ``seed`` or ``n_pinned`` not an integer, or ``degree`` not a real number.
    ValueError
        Out-of-range ``N``, ``seed``, ``degree`` or ``n_pinned``; gains of different
        lengths, non-positive or non-finite.

    Examples
    --------
    >>> net = random_scaled_network(8, seed=8)
    >>> net.H.shape, net.gains.n, net.gains.shared_per_joint
    ((8, 8), 2, True)
    """
    for name, v in (("N", N), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, Integral):
            raise TypeError(f"{name} must be an integer, got {v!r}")
    if N < 1:
        raise ValueError(f"N must be >= 1, got {N}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    if isinstance(degree, bool) or not isinstance(degree, Real):
        raise TypeError(f"degree must be a real number, got {degree!r}")
    if not (np.isfinite(degree) and degree > 0):
        raise ValueError(f"degree must be positive and finite, got {degree}")
    if n_pinned is None:
        n_pinned = max(1, N // 8)
    elif isinstance(n_pinned, bool) or not isinstance(n_pinned, Integral):
        raise TypeError(f"n_pinned must be an integer, got {n_pinned!r}")
    if not 1 <= n_pinned <= N:
        raise ValueError(f"n_pinned must be in [1, N = {N}], got {n_pinned}")
    k1v, k2v, bv = (_positive_vector(n, v) for n, v in (("k1", k1), ("k2", k2), ("beta", beta)))
    if not k1v.size == k2v.size == bv.size:
        raise ValueError(
            f"k1, k2, beta must have one entry per joint each, got {k1v.size}, {k2v.size}, "
            f"{bv.size}"
        )
    graph = random_leader_graph(int(N), int(seed), p=min(1.0, degree / N), n_pinned=int(n_pinned))
    d = float(np.abs(graph.H).sum(axis=1).max())
    return ScaledNetwork(graph, Gains.shared(int(N), k1v / d, k2v / d, bv), d)
