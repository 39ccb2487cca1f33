"""Per-agent, per-joint diagonal gains of law (3) and the stacking permutations (Sect. 3).

The paper stacks ``ξ = [ξ_1; ...; ξ_N]`` *agent-major* (entry ``a*n + j`` is joint ``j``
of agent ``a``); :func:`stacking_permutation` maps it to *joint-major* order and
:func:`phi_block_permutation` regroups ``ζ = [ξ; r]`` so that Φ becomes block diagonal
(see :mod:`lagproof.lmi`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Gains", "phi_block_permutation", "stacking_permutation"]


def _positive_array(name: str, value: Any, shape: tuple[int, int] | None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be an (N, n) array of diagonal gains, got shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} has shape {arr.shape}, expected {shape} like K1")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} has non-finite entries")
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be positive definite (all diagonal entries > 0)")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Gains:
    """Per-agent, per-joint diagonal gains of law (3).

    Parameters
    ----------
    K1, K2, beta : (N, n) array_like
        ``K1[a, j]`` is the ``j``-th diagonal entry of agent ``a``'s gain ``K_1(a+1)``
        (positive: the paper requires positive-definite diagonal gains).
    K3 : (N, n) array_like, optional
        Gain of the smooth robust term; it does not enter Φ (the ``K3`` term of eq. (10)
        is ``≤ 0`` on its own), so it only matters for simulation.

    Raises
    ------
    ValueError
        Wrong shape, non-finite or non-positive entries (the name is given).
    """

    K1: np.ndarray
    K2: np.ndarray
    beta: np.ndarray
    K3: np.ndarray | None = None

    def __post_init__(self) -> None:
        K1 = _positive_array("K1", self.K1, None)
        object.__setattr__(self, "K1", K1)
        object.__setattr__(self, "K2", _positive_array("K2", self.K2, K1.shape))
        object.__setattr__(self, "beta", _positive_array("beta", self.beta, K1.shape))
        if self.K3 is not None:
            object.__setattr__(self, "K3", _positive_array("K3", self.K3, K1.shape))

    @property
    def N(self) -> int:
        """Number of agents."""
        return int(self.K1.shape[0])

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.K1.shape[1])

    @property
    def shared_per_joint(self) -> bool:
        """All agents have the same per-joint gains (``K = I_N ⊗ diag(k)``)."""
        return all(bool(np.all(g == g[0])) for g in (self.K1, self.K2, self.beta))

    @classmethod
    def shared(cls, N: int, K1: Any, K2: Any, beta: Any, K3: Any | None = None) -> Gains:
        """Every agent gets the same per-joint gains ``K = I_N ⊗ diag(k)`` (length-n vectors)."""
        if not isinstance(N, int | np.integer) or N < 1:
            raise ValueError(f"N must be a positive integer, got {N!r}")

        def tile(name: str, v: Any) -> np.ndarray:
            v = np.atleast_1d(np.array(v, dtype=float))
            if v.ndim != 1:
                raise ValueError(f"{name} must be a vector of per-joint gains")
            return np.tile(v, (N, 1))

        return cls(
            tile("K1", K1),
            tile("K2", K2),
            tile("beta", beta),
            None if K3 is None else tile("K3", K3),
        )

    @classmethod
    def from_stacked_diagonals(
        cls, N: int, n: int, K1: Any, K2: Any, beta: Any, stacking: str = "agent-major"
    ) -> Gains:
        """From the diagonals (length ``nN``) of the stacked gain matrices in a given stacking.

        Used for the readings of Example 1's ``0.08 (diag(1.4, 0.76) ⊗ I4)``: its diagonal
        ``kron([1.4, 0.76], ones(4))`` means "agents 1-2 / 3-4" in agent-major stacking and
        "joint 1 / joint 2, all agents" in joint-major stacking.
        """
        if stacking not in ("agent-major", "joint-major"):
            raise ValueError(f"stacking must be 'agent-major' or 'joint-major', got {stacking!r}")

        def unstack(name: str, d: Any) -> np.ndarray:
            d = np.array(d, dtype=float)
            if d.shape != (N * n,):
                raise ValueError(f"{name} diagonal must have length N*n = {N * n}")
            return d.reshape(N, n) if stacking == "agent-major" else d.reshape(n, N).T

        return cls(unstack("K1", K1), unstack("K2", K2), unstack("beta", beta))

    def matrix(self, name: str) -> np.ndarray:
        """The stacked ``nN × nN`` diagonal matrix ``diag(K_1, ..., K_N)`` (agent-major)."""
        if name not in ("K1", "K2", "beta", "K3"):
            raise ValueError(f"name must be one of K1, K2, beta, K3, got {name!r}")
        g = getattr(self, name)
        if g is None:
            raise ValueError(f"{name} was not given")
        return np.diag(g.reshape(-1))


def stacking_permutation(N: int, n: int) -> np.ndarray:
    """Permutation matrix Π with ``(Π x)[j*N + a] = x[a*n + j]`` (agent-major -> joint-major).

    ``Π (H ⊗ I_n) Πᵀ = I_n ⊗ H`` and ``Π (I_N ⊗ D) Πᵀ = D ⊗ I_N`` for ``n × n`` ``D``.
    """
    perm = np.arange(N * n).reshape(N, n).T.reshape(-1)  # joint-major position -> source
    Pi = np.zeros((N * n, N * n))
    Pi[np.arange(N * n), perm] = 1.0
    return Pi


def phi_block_permutation(N: int, n: int) -> np.ndarray:
    """Permutation Σ with ``Σ Φ Σᵀ = blockdiag(Φ^(1), ..., Φ^(n))`` (ζ = [ξ; r] agent-major).

    Row ``j*2N + k`` of ``Σ ζ`` is ``ξ`` (k < N) or ``r`` (k >= N) of agent ``k mod N``,
    joint ``j``.
    """
    src = np.empty(2 * N * n, dtype=int)
    for j in range(n):
        for k in range(2 * N):
            half, a = divmod(k, N)
            src[j * 2 * N + k] = half * N * n + a * n + j
    S = np.zeros((2 * N * n, 2 * N * n))
    S[np.arange(2 * N * n), src] = 1.0
    return S
