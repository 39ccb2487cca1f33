"""The Theorem 1 matrix Φ(P), the Theorem 2 threshold, and their LMIs (Sect. 3).

Stacking
--------
The paper stacks ``ξ = q - 1_N ⊗ q_0 = [ξ_1; ...; ξ_N]`` *agent-major*: entry
``a*n + j`` is joint ``j`` of agent ``a`` (0-based).  Then ``H`` acts as ``H ⊗ I_n``,
``P`` as ``P ⊗ I_n`` and the per-agent gains ``K1 = diag(K_11, ..., K_1N)`` are block
diagonal.  The *joint-major* stacking (entry ``j*N + a``) is ``Π ξ`` with the
permutation :func:`stacking_permutation`; there ``H ⊗ I_n`` becomes ``I_n ⊗ H``.

Two constructions of Φ
----------------------
(a) :func:`phi_derived` -- the quadratic form that ``V̇2`` of eqs. (7)-(10) really
    produces under law (3) (closed loop ``ξ̈ = -βη - K3 η∘η∘sgn η + disturbance terms``),
    with ``ζ = [ξ; r]``, ``r = ξ̇ + K1(H⊗I)ξ``, ``η = K2(H⊗I)ξ + r``::

        V̇2 = -ζᵀ M ζ + (K3 and disturbance terms),
        M11 = (P⊗I) K1 (H⊗I) + (H⊗I)ᵀ K2 (K1+K2)(H⊗I) K1 (H⊗I) + (H⊗I)ᵀ K2 β K2 (H⊗I)
        M12 = -(P⊗I) - (H⊗I)ᵀ K2 (K1+K2)(H⊗I) + (H⊗I)ᵀ K2 β
        M21 = (K1+K2)(H⊗I) K1 (H⊗I) + β K2 (H⊗I)
        M22 = β - (K1+K2)(H⊗I)

    and Φ = sym(M) (only the symmetric part of a quadratic form matters).
(b) :func:`phi_printed` -- A, B, D exactly as printed in Sect. 3.1 and
    Φ = [[(A+Aᵀ)/2, B/2], [Bᵀ/2, (D+Dᵀ)/2]].

They differ only in the first term of A: printed ``K1[(PH)⊗I]`` versus derived
``(P⊗I) K1 (H⊗I)`` (eq. (6) silently commutes ``K1`` and ``P⊗I``).  ``B`` and
``D`` agree identically (the gains are diagonal, so ``K2 β = β K2``).  Hence (a) = (b)
whenever ``K1 (P⊗I) = (P⊗I) K1``, in particular whenever all agents share the same
per-joint gain ``K1 = I_N ⊗ diag(k1)`` (for every P), and also for diagonal P.

Block structure
---------------
For *any* diagonal gains every factor above is block diagonal in joint-major order,
so ``Π₂ Φ Π₂ᵀ = blockdiag(Φ^(1), ..., Φ^(n))`` with ``Φ^(j)`` the same formula for
``n = 1`` with the ``N × N`` diagonal gains of joint ``j`` (:func:`phi_blocks`); the
permutation ``Π₂ = blockdiag(Π, Π)`` followed by the regrouping of the ``(ξ, r)``
halves is :func:`phi_block_permutation`.  Φ ≻ 0 iff every 2N × 2N block is.

Riccati candidates
------------------
Each block's ``(r, r)`` part ``sym(β - (K1+K2)H)`` does not involve P, so by a Schur
complement block ``j`` is positive iff that part is and a Riccati inequality
``C + AᵀP + PA - P G P ≻ 0`` holds (:func:`riccati_candidate`).  Its maximal solution,
one CARE per joint, and the best P in the span of those (:func:`subspace_margin`)
are cheap candidates for an exact feasibility certificate
(:func:`lagproof.certify.certify_feasible`) -- no SDP solve.
"""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "FORMS",
    "LYAPUNOV_FORMS",
    "NORMALISATIONS",
    "Gains",
    "LMIResult",
    "MarginComparison",
    "ThresholdResult",
    "blas_threads",
    "compare_structured_full",
    "lyapunov_matrix",
    "maximise_margin",
    "maximise_margin_barrier",
    "minimise_threshold",
    "phi",
    "phi_block_permutation",
    "phi_blocks",
    "phi_from_matrices",
    "phi_remark1",
    "riccati_candidate",
    "riccati_candidates",
    "stacking_permutation",
    "subspace_margin",
    "theorem2_threshold",
]

#: The two constructions of Φ (see the module docstring).
FORMS = ("derived", "printed")
#: The two Lyapunov matrices: ``"PH"`` -> ``PH + HᵀP`` (what eq. (19) uses),
#: ``"HP"`` -> ``HP + PHᵀ`` (what Sect. 2 states).
LYAPUNOV_FORMS = ("PH", "HP")
#: Normalisations of P for the margin problem (see :func:`maximise_margin`).
NORMALISATIONS = ("joint", "trace", "unit")
#: Barrier schedule of :func:`maximise_margin_barrier`: mu is divided by _MU_FACTOR once the
#: Newton decrement² / 2 drops below _CENTER_TOL with a full step (measured on seeded random
#: graphs N = 16, 32 and Example 1: ~50 Newton steps instead of ~75 for (10, 1e-2)).
_MU_FACTOR = 100.0
_CENTER_TOL = 0.5
#: Newton decrement² / 2 required at the final μ before the result is called "optimal".
_FINAL_TOL = 1e-3
#: Relative residual accepted for a CARE solution in :func:`riccati_candidate`.
_CARE_RTOL = 1e-8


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


@dataclass(frozen=True)
class _Ops:
    """Matrix algebra used by :func:`phi_from_matrices` (numpy or python-flint)."""

    mm: Callable[[Any, Any], Any]
    T: Callable[[Any], Any]
    scale: Callable[[Any, Any], Any]  # (scalar, matrix)
    block: Callable[[Any, Any, Any, Any], Any]
    half: Any


NUMPY_OPS = _Ops(
    mm=np.matmul,
    T=np.transpose,
    scale=lambda c, X: c * X,
    block=lambda a, b, c, d: np.block([[a, b], [c, d]]),
    half=0.5,
)


def phi_from_matrices(
    Pn: Any,
    Hn: Any,
    K1: Any,
    K2: Any,
    beta: Any,
    form: str = "derived",
    PHn: Any | None = None,
    ops: _Ops = NUMPY_OPS,
) -> Any:
    """Φ of Theorem 1 from already-stacked matrices (Sect. 3.1, eq. (10)).

    Parameters
    ----------
    Pn, Hn : matrices
        The stacked ``P`` and ``H`` (``P ⊗ I_n``, ``H ⊗ I_n`` in agent-major stacking).
    K1, K2, beta : matrices
        Stacked diagonal gains.
    form : {"derived", "printed"}
        "derived": first term of A is ``Pn K1 Hn`` (what V̇1 in eq. (6) really is);
        "printed": ``K1 PHn`` with ``PHn = (PH) ⊗ I_n`` as printed in Sect. 3.1.
    PHn : matrix, optional
        The stacked ``PH`` (default ``Pn Hn``, which equals ``(PH) ⊗ I_n``).
    ops : _Ops
        Matrix algebra (numpy by default; python-flint for exact arithmetic).

    Returns
    -------
    Φ : matrix
        Symmetric ``2nN × 2nN`` matrix with ``V̇2 = -ζᵀ Φ ζ + ...``, ``ζ = [ξ; r]``.
    """
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    mm, T, sc, h = ops.mm, ops.T, ops.scale, ops.half
    S = K1 + K2
    HnT = T(Hn)
    HtK2 = mm(HnT, K2)
    SHn = mm(S, Hn)
    K1Hn = mm(K1, Hn)
    if PHn is None:
        PHn = mm(Pn, Hn)
    first = mm(Pn, K1Hn) if form == "derived" else mm(K1, PHn)
    A = first + mm(mm(HtK2, SHn), K1Hn) + mm(mm(HtK2, beta), mm(K2, Hn))
    B = (-Pn) - mm(HtK2, SHn) + mm(mm(HnT, K1), mm(HnT, S)) + sc(2, mm(HtK2, beta))
    D = beta - SHn
    A11 = sc(h, A + T(A))
    B12 = sc(h, B)
    D22 = sc(h, D + T(D))
    return ops.block(A11, B12, T(B12), D22)


def _check_PH(P: Any, H: Any, N: int) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    if H.shape != (N, N):
        raise ValueError(f"H must have shape ({N}, {N}) to match the gains, got {H.shape}")
    if P.shape != (N, N):
        raise ValueError(f"P must have shape ({N}, {N}), got {P.shape}")
    if not np.allclose(P, P.T, rtol=0, atol=0):
        raise ValueError("P must be symmetric")
    return P, H


def phi(P: Any, H: Any, gains: Gains, form: str = "derived") -> np.ndarray:
    """Φ(P) of Theorem 1 for general N, n, H and per-agent per-joint gains, agent-major.

    See :func:`phi_from_matrices` for ``form``; ``ζ = [ξ; r]`` with both halves
    agent-major (``ξ = [ξ_1; ...; ξ_N]``).
    """
    P, H = _check_PH(P, H, gains.N)
    In = np.eye(gains.n)
    return phi_from_matrices(
        np.kron(P, In),
        np.kron(H, In),
        gains.matrix("K1"),
        gains.matrix("K2"),
        gains.matrix("beta"),
        form=form,
        PHn=np.kron(P @ H, In),
    )


def phi_blocks(P: Any, H: Any, gains: Gains, form: str = "derived") -> list[np.ndarray]:
    """The ``n`` diagonal blocks (``2N × 2N``) of ``Σ Φ Σᵀ`` (see :func:`phi_block_permutation`).

    Block ``j`` is Φ for one joint (``n = 1``) with the diagonal gains ``diag_a K[a, j]``.
    Valid for any diagonal gains; the blocks share ``P``.
    """
    P, H = _check_PH(P, H, gains.N)
    return [
        phi_from_matrices(
            P,
            H,
            np.diag(gains.K1[:, j]),
            np.diag(gains.K2[:, j]),
            np.diag(gains.beta[:, j]),
            form=form,
            PHn=P @ H,
        )
        for j in range(gains.n)
    ]


def phi_remark1(P: Any, H: Any, k: float, beta: float, n: int) -> np.ndarray:
    """Φ of Remark 1 (scalar gains ``K1 = K2 = K3 = k``, scalar ``β``), as printed.

    ``A = k(PH)⊗I + 2k³(HᵀH²)⊗I + k²β(HᵀH)⊗I``,
    ``B = -P⊗I - 2k²(HᵀH)⊗I + 2k²(Hᵀ)²⊗I + 2kβ Hᵀ⊗I``, ``D = βI - 2k H⊗I``.
    """
    if not (np.isfinite(k) and k > 0):
        raise ValueError(f"k must be a positive scalar, got {k!r}")
    if not (np.isfinite(beta) and beta > 0):
        raise ValueError(f"beta must be a positive scalar, got {beta!r}")
    if not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    if H.ndim != 2 or H.shape[0] != H.shape[1] or P.shape != H.shape:
        raise ValueError(f"P and H must be square of the same shape, got {P.shape}, {H.shape}")
    In = np.eye(n)
    A = np.kron(k * P @ H + 2 * k**3 * H.T @ H @ H + k**2 * beta * H.T @ H, In)
    B = np.kron(-P - 2 * k**2 * H.T @ H + 2 * k**2 * H.T @ H.T + 2 * k * beta * H.T, In)
    D = beta * np.eye(H.shape[0] * n) - 2 * k * np.kron(H, In)
    return np.block([[(A + A.T) / 2, B / 2], [B.T / 2, (D + D.T) / 2]])


def lyapunov_matrix(P: Any, H: Any, which: str = "PH") -> np.ndarray:
    """``Q = PH + HᵀP`` (``which="PH"``, what eq. (19) uses) or ``HP + PHᵀ`` (Sect. 2)."""
    if which not in LYAPUNOV_FORMS:
        raise ValueError(f"which must be one of {LYAPUNOV_FORMS}, got {which!r}")
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    if P.shape != H.shape or H.ndim != 2 or H.shape[0] != H.shape[1]:
        raise ValueError(f"P and H must be square of the same shape, got {P.shape}, {H.shape}")
    return P @ H + H.T @ P if which == "PH" else H @ P + P @ H.T


# ------------------------------------------------------------------ Theorem 2
@dataclass(frozen=True)
class ThresholdResult:
    """The Theorem 2 gain bound ``c1 > λ_N(P²) / (ε λ_1(Q))`` (eq. (21)).

    Attributes
    ----------
    lambda_max_P2, lambda_min_Q : float
        ``λ_N(P²)`` and ``λ_1(Q)`` (``Q`` per ``which``, times ``q_factor``).
    threshold : float
        ``λ_N(P²) / (ε λ_1(Q))`` (``inf`` when ``λ_1(Q) <= 0``).
    c1_ok, c2_ok : bool or None
        ``c1 > threshold`` and ``c2 > ε/2`` when c1, c2 were given.
    which, q_factor : str, float
        Lyapunov form and the factor applied to Q (``0.5`` for the "(1/2)Q" reading).
    """

    lambda_max_P2: float
    lambda_min_Q: float
    threshold: float
    c1_ok: bool | None
    c2_ok: bool | None
    which: str
    q_factor: float

    @property
    def message(self) -> str:
        """One-line summary of the Theorem 2 conditions."""
        parts = [f"threshold {self.threshold:.6g} (Q = {self.which}, factor {self.q_factor:g})"]
        if self.c1_ok is not None:
            parts.append("c1 ok" if self.c1_ok else "c1 too small")
        if self.c2_ok is not None:
            parts.append("c2 ok" if self.c2_ok else "c2 too small")
        return ", ".join(parts)


def theorem2_threshold(
    P: Any,
    H: Any,
    epsilon: float,
    which: str = "PH",
    c1: float | None = None,
    c2: float | None = None,
    q_factor: float = 1.0,
) -> ThresholdResult:
    """Evaluate the Theorem 2 conditions ``c1 > λ_N(P²)/(ε λ_1(Q))`` and ``c2 > ε/2`` (eq. (21)).

    Note the bound is homogeneous of degree one in P: ``threshold(sP) = s threshold(P)``,
    so it can be made as small as one likes by scaling P -- see :func:`minimise_threshold`.
    """
    if not (np.isfinite(epsilon) and epsilon > 0):
        raise ValueError(f"epsilon must be positive, got {epsilon!r}")
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or not np.allclose(P, P.T) or np.linalg.eigvalsh(P).min() <= 0:
        raise ValueError("P must be a symmetric positive-definite matrix")
    Q = q_factor * lyapunov_matrix(P, H, which)
    lmax = float(np.linalg.eigvalsh(P @ P).max())
    lmin = float(np.linalg.eigvalsh((Q + Q.T) / 2).min())
    thr = lmax / (epsilon * lmin) if lmin > 0 else float("inf")
    return ThresholdResult(
        lambda_max_P2=lmax,
        lambda_min_Q=lmin,
        threshold=thr,
        c1_ok=None if c1 is None else bool(c1 > thr),
        c2_ok=None if c2 is None else bool(c2 > epsilon / 2),
        which=which,
        q_factor=q_factor,
    )


# --------------------------------------------------------------- SDP solving
@dataclass(frozen=True, eq=False)
class LMIResult:
    """Outcome of an LMI solve.  A float status never proves anything: see ``lagproof.certify``.

    Attributes
    ----------
    status : str
        Solver status (cvxpy's), e.g. ``"optimal"``, ``"infeasible"``, ``"solver_error"``.
    feasible : bool
        The solver reports an optimum with ``t > 0`` (float evidence only).
    t : float or None
        Optimal margin (``nan`` when not solved).
    P : (N, N) ndarray or None
        The returned P (symmetrised).
    lambda_min_phi, lambda_min_P, lambda_min_Q : float or None
        Float smallest eigenvalues at the returned P.
    solver : str
        The solver that produced the answer.
    fallback : str
        Empty, or why the default solver was not used.
    seconds : float
        Wall time of the solve (volatile; never displayed in notebooks).
    structured : bool
        Whether the n-block form was used.
    """

    status: str
    feasible: bool
    t: float | None
    P: np.ndarray | None
    lambda_min_phi: float | None
    lambda_min_P: float | None
    lambda_min_Q: float | None
    solver: str
    fallback: str
    seconds: float
    structured: bool
    normalisation: str
    form: str
    lyapunov: str | None
    extra: dict = field(default_factory=dict)

    @property
    def message(self) -> str:
        """One-line verdict (float evidence only; certify with :mod:`lagproof.certify`)."""
        if self.t is None:
            return f"{self.solver}: no solution (status {self.status}; {self.fallback})"
        verdict = "feasible" if self.feasible else "infeasible (max margin t <= 0)"
        note = f"; fallback: {self.fallback}" if self.fallback else ""
        return f"{self.solver}: {self.status}, t = {self.t:.6g}, {verdict}{note}"


def _solve(prob: Any, solvers: Sequence[str], solver_opts: dict) -> tuple[str, str, str]:
    """Solve with the first solver that works; return (status, solver, fallback note)."""
    import cvxpy as cp

    notes = []
    installed = set(cp.installed_solvers())
    for name in solvers:
        if name not in installed:
            notes.append(f"{name} not installed")
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # solver chatter (e.g. SCS accuracy) -> status
                prob.solve(solver=name, **solver_opts.get(name, {}))
        except cp.error.SolverError as exc:
            notes.append(f"{name} failed: {str(exc).splitlines()[0]}")
            continue
        if prob.status in ("optimal", "optimal_inaccurate", "infeasible", "unbounded"):
            return prob.status, name, "; ".join(notes)
        notes.append(f"{name} returned status {prob.status}")
    return "solver_error", "none", "; ".join(notes)


def _sym(X: Any) -> Any:
    return (X + X.T) / 2


def maximise_margin(
    H: Any,
    gains: Gains,
    form: str = "derived",
    structured: bool | None = None,
    normalisation: str = "joint",
    lyapunov: str | None = None,
    solvers: Sequence[str] = ("CLARABEL", "SCS"),
    solver_opts: dict | None = None,
) -> LMIResult:
    """Maximise the margin ``t`` of Theorem 1's LMI ``Φ(P) ⪰ t I`` over symmetric P.

    Parameters
    ----------
    H : (N, N) array
        ``H = L + B``.
    gains : Gains
        Diagonal gains of law (3).
    form : {"derived", "printed"}
        Which Φ (module docstring).
    structured : bool, optional
        Use the n blocks of size 2N (:func:`phi_blocks`) instead of the full 2nN LMI.
        Default: True (the split holds for all diagonal gains).
    normalisation : {"joint", "trace", "unit"}
        Φ is affine, not homogeneous, in P (the ``½ηᵀη`` part of V2 has a fixed weight),
        so the scale of P is part of the problem.  "joint" (default): maximise ``t``
        with ``Φ(P) ⪰ tI`` *and* ``P ⪰ tI`` (and ``Q ⪰ tI`` if ``lyapunov``) -- no
        arbitrary scale, and ``t > 0`` certifies every inequality with the same margin.
        "trace": ``trace P = N``, ``P ⪰ 0``; "unit": ``P ⪰ I``.
    lyapunov : {"PH", "HP"} or None
        Also require the Lyapunov matrix (:func:`lyapunov_matrix`) to be positive.
    solvers : sequence of str
        Tried in order; the default is Clarabel then SCS (the fallback is reported).

    Returns
    -------
    LMIResult
    """
    import cvxpy as cp

    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if normalisation not in NORMALISATIONS:
        raise ValueError(f"normalisation must be one of {NORMALISATIONS}, got {normalisation!r}")
    if lyapunov is not None and lyapunov not in LYAPUNOV_FORMS:
        raise ValueError(f"lyapunov must be None or one of {LYAPUNOV_FORMS}, got {lyapunov!r}")
    H = np.asarray(H, dtype=float)
    N, n = gains.N, gains.n
    if H.shape != (N, N):
        raise ValueError(f"H must have shape ({N}, {N}) to match the gains, got {H.shape}")
    structured = True if structured is None else bool(structured)

    P = cp.Variable((N, N), symmetric=True)
    t = cp.Variable()
    cons = []
    # Φ(P) = Φ(0) + linear part: build the constant part numerically and the linear
    # part (P appears in A's first term and in B = -P⊗I + ...) symbolically.
    zero = np.zeros((N, N))
    if structured:
        blocks0 = phi_blocks(zero, H, gains, form)
        for j, F0 in enumerate(blocks0):
            k1 = np.diag(gains.K1[:, j])
            first = P @ (k1 @ H) if form == "derived" else k1 @ P @ H
            lin = cp.bmat([[_sym(first), -P / 2], [-P / 2, np.zeros((N, N))]])
            cons.append(_sym(F0 + lin) >> t * np.eye(2 * N))
    else:
        F0 = phi(zero, H, gains, form)
        In = np.eye(n)
        Pn = cp.kron(P, In)
        K1 = gains.matrix("K1")
        Hn = np.kron(H, In)
        first = Pn @ (K1 @ Hn) if form == "derived" else K1 @ Pn @ Hn
        Z = np.zeros((n * N, n * N))
        lin = cp.bmat([[_sym(first), -Pn / 2], [-Pn / 2, Z]])
        cons.append(_sym(F0 + lin) >> t * np.eye(2 * n * N))
    if normalisation == "joint":
        cons.append(P >> t * np.eye(N))
    elif normalisation == "trace":
        cons += [cp.trace(P) == N, P >> 0]
    else:
        cons.append(P >> np.eye(N))
    if lyapunov is not None:
        Q = P @ H + H.T @ P if lyapunov == "PH" else H @ P + P @ H.T
        cons.append(_sym(Q) >> (t if normalisation == "joint" else 0) * np.eye(N))
    prob = cp.Problem(cp.Maximize(t), cons)
    # tight interior-point tolerances: margins of large graphs are ~1e-5, and Clarabel's
    # default absolute gap 1e-8 would leave only ~3 correct digits
    opts = {
        "CLARABEL": {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
        "SCS": {"eps": 1e-9, "max_iters": 200000},
    }
    opts.update(solver_opts or {})
    t0 = time.perf_counter()
    status, solver, note = _solve(prob, solvers, opts)
    seconds = time.perf_counter() - t0
    Pv = None if P.value is None else _sym(np.asarray(P.value))
    lam = (None, None, None)
    if Pv is not None:
        lam = (
            float(np.linalg.eigvalsh(phi(Pv, H, gains, form)).min()),
            float(np.linalg.eigvalsh(Pv).min()),
            None
            if lyapunov is None
            else float(np.linalg.eigvalsh(_sym(lyapunov_matrix(Pv, H, lyapunov))).min()),
        )
    tv = None if t.value is None else float(t.value)
    return LMIResult(
        status=status,
        feasible=bool(status in ("optimal", "optimal_inaccurate") and tv is not None and tv > 0),
        t=tv,
        P=Pv,
        lambda_min_phi=lam[0],
        lambda_min_P=lam[1],
        lambda_min_Q=lam[2],
        solver=solver,
        fallback=note,
        seconds=seconds,
        structured=structured,
        normalisation=normalisation,
        form=form,
        lyapunov=lyapunov,
    )


def minimise_threshold(
    H: Any,
    epsilon: float,
    scale: float = 1.0,
    which: str = "PH",
    solvers: Sequence[str] = ("CLARABEL", "SCS"),
) -> tuple[ThresholdResult, LMIResult]:
    """The P minimising Theorem 2's bound ``λ_N(P²)/(ε λ_1(Q))`` at fixed scale ``λ_N(P) = scale``.

    The bound is homogeneous of degree one in P, so without a scale its infimum is 0
    (any ``c1 > 0`` satisfies eq. (21) for ``P`` small enough).  At ``λ_N(P) = s`` it
    equals ``s² / (ε max{λ_1(Q) : 0 ⪯ P ⪯ sI})``, an SDP in P.
    """
    import cvxpy as cp

    if which not in LYAPUNOV_FORMS:
        raise ValueError(f"which must be one of {LYAPUNOV_FORMS}, got {which!r}")
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be positive, got {scale!r}")
    H = np.asarray(H, dtype=float)
    N = H.shape[0]
    P = cp.Variable((N, N), symmetric=True)
    t = cp.Variable()
    Q = P @ H + H.T @ P if which == "PH" else H @ P + P @ H.T
    prob = cp.Problem(cp.Maximize(t), [_sym(Q) >> t * np.eye(N), P >> 0, P << scale * np.eye(N)])
    t0 = time.perf_counter()
    status, solver, note = _solve(prob, solvers, {"SCS": {"eps": 1e-9}})
    seconds = time.perf_counter() - t0
    if P.value is None:
        raise ValueError(f"minimise_threshold: solver status {status} ({note})")
    Pv = _sym(np.asarray(P.value))
    res = theorem2_threshold(Pv, H, epsilon, which)
    lmi = LMIResult(
        status=status,
        feasible=bool(t.value is not None and t.value > 0),
        t=float(t.value),
        P=Pv,
        lambda_min_phi=None,
        lambda_min_P=float(np.linalg.eigvalsh(Pv).min()),
        lambda_min_Q=res.lambda_min_Q,
        solver=solver,
        fallback=note,
        seconds=seconds,
        structured=False,
        normalisation=f"lambda_max(P) = {scale}",
        form="theorem2",
        lyapunov=which,
    )
    return res, lmi


@dataclass(frozen=True)
class MarginComparison:
    """Full ``2nN`` LMI versus the ``n`` blocks of size ``2N``: margins and wall times.

    ``rel_diff = |t_full - t_structured| / |t_full|``; times are volatile (do not display
    them where outputs must be reproducible).
    """

    N: int
    n: int
    t_full: float | None
    t_structured: float | None
    rel_diff: float | None
    seconds_full: float | None
    seconds_structured: float
    solver: str


def compare_structured_full(
    H: Any,
    gains: Gains,
    lyapunov: str | None = "PH",
    form: str = "derived",
    full: bool = True,
    solvers: Sequence[str] = ("CLARABEL", "SCS"),
) -> MarginComparison:
    """Solve the margin problem both ways (:func:`maximise_margin`) and compare."""
    s = maximise_margin(H, gains, form, True, "joint", lyapunov, solvers)
    f = maximise_margin(H, gains, form, False, "joint", lyapunov, solvers) if full else None
    tf = None if f is None else f.t
    rel = None
    if tf is not None and s.t is not None and tf != 0:
        rel = abs(tf - s.t) / abs(tf)
    return MarginComparison(
        N=gains.N,
        n=gains.n,
        t_full=tf,
        t_structured=s.t,
        rel_diff=rel,
        seconds_full=None if f is None else f.seconds,
        seconds_structured=s.seconds,
        solver=s.solver,
    )


@contextlib.contextmanager
def blas_threads(n: int = 1) -> Iterator[int]:
    """Temporarily limit the OpenBLAS thread pools loaded by numpy and scipy to ``n`` threads.

    On a shared 2-core machine multi-threaded OpenBLAS spins against other processes:
    a 2081 × 2081 Cholesky took 2.9 s with 2 threads versus 0.09 s with one.  Linux
    only (reads ``/proc/self/maps``); elsewhere a no-op.  Yields the number of pools set.
    """
    import ctypes
    import re

    pools = []
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        maps = ""
    for path in sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", maps))):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for suffix in ("64_", ""):
            get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
            put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
            if get is None or put is None:
                get = getattr(lib, f"openblas_get_num_threads{suffix}", None)
                put = getattr(lib, f"openblas_set_num_threads{suffix}", None)
            if get is not None and put is not None:
                pools.append((get(), put))
                put(int(n))
                break
    try:
        yield len(pools)
    finally:
        for old, put in pools:
            put(int(old))


# ------------------------------------------------- structured barrier solver
def _margin_blocks(
    H: np.ndarray, gains: Gains, form: str, lyapunov: str | None
) -> list[tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]]:
    """The margin problem as blocks ``C_k + Σ_r (A_r P B_rᵀ + B_r P A_rᵀ) - tI ⪰ 0``.

    Φ^(j)(P) - Φ^(j)(0) = [[sym(P K H), -P/2], [-P/2, 0]] (derived) or with ``K P H``
    (printed); plus ``P ⪰ tI`` and optionally ``Q(P) ⪰ tI``.
    """
    N = gains.N
    I, Z = np.eye(N), np.zeros((N, N))
    E1, E2 = np.vstack([I, Z]), np.vstack([Z, I])
    zero = np.zeros((N, N))
    blocks = []
    for j, F0 in enumerate(phi_blocks(zero, H, gains, form)):
        K = np.diag(gains.K1[:, j])
        if form == "derived":  # E1 P (K H E1ᵀ - E2ᵀ)/2 + transpose
            terms = [(E1, 0.5 * (E1 @ H.T @ K - E2))]
        else:  # (E1 K) P (H E1ᵀ)/2 + E1 P (-E2ᵀ/2) + transposes
            terms = [(E1 @ K, 0.5 * E1 @ H.T), (E1, -0.5 * E2)]
        blocks.append((F0, terms))
    blocks.append((zero, [(I, 0.5 * I)]))
    if lyapunov == "PH":
        blocks.append((zero, [(I, H.T.copy())]))
    elif lyapunov == "HP":
        blocks.append((zero, [(H.copy(), I)]))
    return blocks


def maximise_margin_barrier(
    H: Any,
    gains: Gains,
    form: str = "derived",
    lyapunov: str | None = "PH",
    rtol: float = 1e-7,
    P0: np.ndarray | None = None,
    max_newton: int = 400,
    threads: int = 1,
    stop_at: float | None = None,
) -> LMIResult:
    """Maximise ``t`` with ``Φ(P) ⪰ tI``, ``P ⪰ tI`` (and ``Q ⪰ tI``): structured barrier method.

    Same problem as :func:`maximise_margin` with ``normalisation="joint"`` and the block
    form, solved by Newton's method on ``-t/μ - Σ_k log det(M_k)`` with ``μ`` decreased
    geometrically.  The Newton system is the *Schur complement* in the ``N(N+1)/2``
    entries of P: every block's Hessian is a sum of Kronecker products
    ``(Y ⊗ X)`` of ``N × N`` matrices (``tr(D X D Y)`` terms), so one Newton step costs
    ``O(N⁴)`` to form and ``O(N⁶/8)`` to factor -- instead of the dense
    ``(2N²)²``-sized scaling blocks a general-purpose conic solver factors.  On exit
    the barrier gap bound ``ν μ`` (``ν`` = total block size) is below ``rtol |t|``.

    Parameters
    ----------
    H, gains, form, lyapunov
        As in :func:`maximise_margin`.
    rtol : float
        Relative accuracy of ``t`` guaranteed by the barrier gap bound.
    P0 : (N, N) array, optional
        Starting P (any symmetric P: ``t`` starts below the smallest eigenvalue).
    max_newton : int
        Newton-step budget (status ``"optimal_inaccurate"`` when exhausted).
    threads : int
        OpenBLAS threads during the solve (:func:`blas_threads`).
    stop_at : float, optional
        Phase-I / feasibility mode: stop as soon as an iterate has ``t >= stop_at``
        (status ``"stopped"``).  Every iterate is strictly feasible for
        ``Φ(P) ≻ tI, P ≻ tI (, Q ≻ tI)``, so such a P is a candidate for an exact
        certificate (:func:`lagproof.certify.certify_feasible`).  Default: no early stop.

    Returns
    -------
    LMIResult
        ``solver = "lagproof-barrier"``, ``extra = {"newton_steps", "gap_bound"}``.
    """
    with blas_threads(threads):
        return _maximise_margin_barrier(H, gains, form, lyapunov, rtol, P0, max_newton, stop_at)


def _maximise_margin_barrier(
    H: Any,
    gains: Gains,
    form: str,
    lyapunov: str | None,
    rtol: float,
    P0: np.ndarray | None,
    max_newton: int,
    stop_at: float | None,
) -> LMIResult:
    """Body of :func:`maximise_margin_barrier` (defaults live only in the public wrapper)."""
    from scipy.linalg import cho_factor, cho_solve

    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if lyapunov is not None and lyapunov not in LYAPUNOV_FORMS:
        raise ValueError(f"lyapunov must be None or one of {LYAPUNOV_FORMS}, got {lyapunov!r}")
    H = np.asarray(H, dtype=float)
    N = gains.N
    if H.shape != (N, N):
        raise ValueError(f"H must have shape ({N}, {N}) to match the gains, got {H.shape}")
    t_start = time.perf_counter()
    blocks = _margin_blocks(H, gains, form, lyapunov)
    nu = sum(C.shape[0] for C, _ in blocks)
    ia, ib = np.triu_indices(N)
    idx1, idx2 = ia * N + ib, ib * N + ia
    diag = ia == ib
    w = np.where(diag, 0.5, 1.0)
    ww = np.outer(w, w)
    NN = N * N
    # flat indices into R (N² × N²) of the four (u, v) combinations below
    a_, b_ = ia.astype(np.int64), ib.astype(np.int64)

    def flat(u1, v1, u2, v2):
        return ((u1 * N)[:, None] + v1[None, :]) * NN + ((u2 * N)[:, None] + v2[None, :])

    combos = (
        flat(a_, a_, b_, b_),
        flat(a_, b_, b_, a_),
        flat(b_, a_, a_, b_),
        flat(b_, b_, a_, a_),
    )

    def to_mat(p: np.ndarray) -> np.ndarray:
        M = np.zeros((N, N))
        M[ia, ib] = p
        M[ib, ia] = p
        return M

    def lmis(P: np.ndarray, t: float) -> list[np.ndarray]:
        out = []
        for C, terms in blocks:
            M = C.copy()
            for A, B in terms:
                X = A @ P @ B.T
                M += X + X.T
            M -= t * np.eye(C.shape[0])
            out.append(M)
        return out

    def chol_all(Ms: list[np.ndarray]) -> list[np.ndarray] | None:
        try:
            return [np.linalg.cholesky(M) for M in Ms]
        except np.linalg.LinAlgError:
            return None

    def barrier(Ls: list[np.ndarray]) -> float:
        return float(-2 * sum(np.log(np.diag(L)).sum() for L in Ls))

    P = np.eye(N) if P0 is None else _sym(np.asarray(P0, dtype=float))
    lam0 = min(np.linalg.eigvalsh(M).min() for M in lmis(P, 0.0))
    t = lam0 - max(1.0, abs(lam0))
    mu = 1.0
    steps = 0
    dec = np.inf
    stopped = False
    final = False  # last centering: tight decrement so that the gap bound ν μ applies
    while True:
        # centering: Newton on f(p, t) = -t/mu + barrier
        centred = False
        for _ in range(30 if final else 50):
            Ms = lmis(P, t)
            Ls = chol_all(Ms)
            gP = np.zeros((N, N))
            hPt = np.zeros((N, N))
            gt, htt = -1.0 / mu, 0.0
            left, right = [], []
            for (_C, terms), L in zip(blocks, Ls, strict=True):
                Li = np.linalg.inv(L)
                S = Li.T @ Li
                S2 = S @ S
                gt += np.trace(S)
                htt += np.sum(S * S)
                for A, B in terms:
                    gP -= 2 * _sym(A.T @ S @ B)
                    hPt -= 2 * _sym(A.T @ S2 @ B)
                for Ar, Br in terms:
                    for As, Bs in terms:
                        # 2 tr(D X D Y) for (X, Y) = (Brᵀ S As, Bsᵀ S Ar), (Brᵀ S Bs, Asᵀ S Ar):
                        # Hessian entry [(k,i),(l,j)] = Yᵀ[k,l] X[i,j] + Y[k,l] Xᵀ[i,j]
                        for X, Y in (
                            (Br.T @ S @ As, Bs.T @ S @ Ar),
                            (Br.T @ S @ Bs, As.T @ S @ Ar),
                        ):
                            left += [Y.T.ravel(), Y.ravel()]
                            right += [X.ravel(), X.T.ravel()]
            # R[(k,l),(i,j)] = Σ_q left_q[k,l] right_q[i,j]: one GEMM instead of Kronecker sums
            R = np.stack(left, axis=1) @ np.stack(right, axis=0)
            Rf = R.reshape(-1)
            # Hessian in the upper-triangular coordinates of P (D = Σ p_ab E_ab):
            # Hs[α,β] = Σ R[u1 N + v1, u2 N + v2] over u ∈ {(a,b),(b,a)}, v ∈ {(c,d),(d,c)}
            Hs = Rf[combos[0]] + Rf[combos[1]]
            Hs += Rf[combos[2]]
            Hs += Rf[combos[3]]
            Hs *= ww
            gp = (gP.reshape(-1)[idx1] + gP.reshape(-1)[idx2]) * w
            hpt = (hPt.reshape(-1)[idx1] + hPt.reshape(-1)[idx2]) * w
            m = ia.size
            K = np.empty((m + 1, m + 1))
            K[:m, :m], K[:m, m], K[m, :m], K[m, m] = Hs, hpt, hpt, htt
            g = np.concatenate([gp, [gt]])
            steps += 1
            try:
                dx = -cho_solve(cho_factor(K), g)
            except np.linalg.LinAlgError:
                dx = -np.linalg.lstsq(K, g, rcond=None)[0]
            dec = float(-g @ dx)
            if dec / 2 < (_FINAL_TOL if final else 1e-6):
                centred = True
                break
            # backtracking line search on f, staying strictly feasible
            f0 = -t / mu + barrier(Ls)
            dP, dt = to_mat(dx[:m]), dx[m]
            s = 1.0
            while s > 1e-12:
                Ln = chol_all(lmis(P + s * dP, t + s * dt))
                if Ln is not None and -(t + s * dt) / mu + barrier(Ln) <= f0 - 0.25 * s * dec:
                    break
                s *= 0.5
            P, t = P + s * dP, t + s * dt
            if stopped := (stop_at is not None and t >= stop_at):
                break
            if steps >= max_newton:
                break
            if not final and dec / 2 < _CENTER_TOL and s == 1.0:
                centred = True
                break  # close enough to the central path for this mu
        if final or stopped or steps >= max_newton:
            break
        if nu * mu <= rtol * max(abs(t), 1e-12):
            final = True  # re-centre tightly at this mu before reporting
            continue
        mu /= _MU_FACTOR
    status = "optimal" if (final and centred) else "optimal_inaccurate"
    if stopped:
        status = "stopped"
    seconds = time.perf_counter() - t_start
    P = _sym(P)
    return LMIResult(
        status=status,
        feasible=bool(t > 0),
        t=float(t),
        P=P,
        lambda_min_phi=float(np.linalg.eigvalsh(phi(P, H, gains, form)).min()),
        lambda_min_P=float(np.linalg.eigvalsh(P).min()),
        lambda_min_Q=None
        if lyapunov is None
        else float(np.linalg.eigvalsh(_sym(lyapunov_matrix(P, H, lyapunov))).min()),
        solver="lagproof-barrier",
        fallback="",
        seconds=seconds,
        structured=True,
        normalisation="joint",
        form=form,
        lyapunov=lyapunov,
        # near the central path (Newton decrement λ² = dec) the gap is at most μ(ν + λ√ν)
        extra={"newton_steps": steps, "gap_bound": float(mu * (nu + np.sqrt(max(dec, 0) * nu)))},
    )


# ------------------------------------------------ Riccati candidates (feasibility)
def _riccati_data(
    H: np.ndarray, gains: Gains, joint: int, form: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """``(A, C, F22, λ_min(F22))`` of joint ``joint``'s Schur complement, or None if unusable.

    Block ``j`` of Φ is ``[[F11 + sym(P K H), F12 - P/2], [·, F22]]`` (derived form,
    ``K = diag K1[:, j]``; ``F = Φ^(j)(0)``).  With ``W = F22⁻¹`` its Schur complement is
    ``S(P) = C + AᵀP + PA - P (W/4) P``, ``A = (K H + W F12ᵀ)/2``, ``C = F11 - F12 W F12ᵀ``.
    The printed form has ``sym(K P H)`` instead, which is the same when ``K`` is a
    multiple of I (shared per-joint gains); otherwise None.
    """
    N = gains.N
    k = gains.K1[:, joint]
    if form == "printed" and not np.all(k == k[0]):
        return None
    F = phi_blocks(np.zeros((N, N)), H, gains, form)[joint]
    F11, F12, F22 = F[:N, :N], F[:N, N:], F[N:, N:]
    lam22 = float(np.linalg.eigvalsh(F22).min())
    if not lam22 > 0:  # Φ's constant (2,2) block: no P can make Φ ≻ 0
        return None
    W = np.linalg.inv(F22)
    A = 0.5 * (np.diag(k) @ H + W @ F12.T)
    C = _sym(F11 - F12 @ W @ F12.T)
    return A, C, F22, lam22


def riccati_candidate(
    H: Any, gains: Gains, joint: int, delta: float, form: str = "derived"
) -> np.ndarray | None:
    """The P making joint ``joint``'s Schur complement of Φ equal to ``δ I`` (a CARE).

    The Theorem 1 block ``Φ^(j)(P) ≻ 0`` is equivalent to ``F22 ≻ 0`` and the Riccati
    inequality ``S(P) = C + AᵀP + PA - P (F22⁻¹/4) P ≻ 0`` (see :func:`_riccati_data`).
    The stabilising solution ``X`` of ``AᵀX + XA - X (F22⁻¹/4) X + C - δI = 0``
    (``scipy.linalg.solve_continuous_are``; its residual and the stability of
    ``A - (F22⁻¹/4) X`` are verified) is the *maximal* solution of ``S(X) ⪰ δI``: it
    makes this block positive with Schur margin ``δ`` and is as large as possible,
    which helps ``P ≻ 0``.  The other blocks and the Lyapunov matrix are
    not guaranteed; :func:`riccati_candidates` scores them.

    Returns
    -------
    (N, N) ndarray or None
        None when the CARE has no stabilising solution (``δ`` too large or the block
        infeasible) or the form does not reduce to a Riccati inequality.
    """
    from scipy.linalg import solve_continuous_are

    H = np.asarray(H, dtype=float)
    if not 0 <= joint < gains.n:
        raise ValueError(f"joint must be in 0..{gains.n - 1}, got {joint!r}")
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if H.shape != (gains.N, gains.N):
        raise ValueError(f"H must have shape ({gains.N}, {gains.N}) to match the gains")
    data = _riccati_data(H, gains, joint, form)
    if data is None:
        return None
    A, C, F22, _ = data
    N = gains.N
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ill-conditioned pencils -> checked below
            X = solve_continuous_are(A, np.eye(N), C - delta * np.eye(N), 4 * F22)
    except (np.linalg.LinAlgError, ValueError):
        return None
    X = _sym(X)
    if not np.all(np.isfinite(X)):
        return None
    # scipy does not verify its answer: near the solvability boundary the Hamiltonian
    # Schur method can return an inaccurate or non-stabilising X, so check both
    G = np.linalg.inv(4 * F22)
    res = A.T @ X + X @ A - X @ G @ X + C - delta * np.eye(N)
    scale = max(np.abs(C).max(), np.abs(A.T @ X).max(), np.abs(X @ G @ X).max(), delta)
    if np.abs(res).max() > _CARE_RTOL * scale:
        return None
    if np.linalg.eigvals(A - G @ X).real.max() >= 0:
        return None
    return X


def _float_margin(P: np.ndarray, H: np.ndarray, gains: Gains, form: str, lyapunov: str | None):
    """min(λ_min Φ^(j)(P), λ_min P, λ_min Q) in floating point."""
    vals = [np.linalg.eigvalsh(B).min() for B in phi_blocks(P, H, gains, form)]
    vals.append(np.linalg.eigvalsh(P).min())
    if lyapunov is not None:
        vals.append(np.linalg.eigvalsh(_sym(lyapunov_matrix(P, H, lyapunov))).min())
    return float(min(vals))


def riccati_candidates(
    H: Any,
    gains: Gains,
    form: str = "derived",
    lyapunov: str | None = "PH",
    ratio: float = 10.0,
    refine: int = 3,
    max_tries: int = 16,
    span: bool = True,
) -> Iterator[tuple[str, np.ndarray, float]]:
    """Cheap structured candidates P for Theorem 1's LMI from per-joint Riccati equations.

    For each joint ``j`` (lazily, in order), :func:`riccati_candidate` is solved for
    ``δ = λ_min(F22) / ratio^k``, ``k = 1, 2, ...`` (the block margin cannot exceed
    ``λ_min(F22)``) until the CARE first has a stabilising solution; the boundary is then
    refined by ``refine`` geometric bisections (the block margin grows with ``δ``), and
    smaller ``δ`` are tried while the float margin of the whole LMI (all blocks, P and
    the Lyapunov matrix) improves.  Cost: about ``max_tries`` ``N × N`` CAREs per joint
    (``O(N³)`` each, ~0.35 s at N = 128) -- no SDP solve.

    With ``span`` a last candidate is the best P in ``span{X_1, ..., X_n, I}`` of the
    joints' candidates (:func:`subspace_margin`).

    Yields
    ------
    (label, P, float margin)
        The best candidate of each joint, then the span candidate (margins may be
        negative).
    """
    H = np.asarray(H, dtype=float)
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if lyapunov is not None and lyapunov not in LYAPUNOV_FORMS:
        raise ValueError(f"lyapunov must be None or one of {LYAPUNOV_FORMS}, got {lyapunov!r}")
    if H.shape != (gains.N, gains.N):
        raise ValueError(f"H must have shape ({gains.N}, {gains.N}) to match the gains")
    if not ratio > 1:
        raise ValueError(f"ratio must be > 1, got {ratio!r}")
    found: list[np.ndarray] = []
    for j in range(gains.n):
        data = _riccati_data(H, gains, j, form)
        if data is None:
            continue
        best: tuple[float, float, np.ndarray] | None = None  # (margin, delta, P)

        def trial(delta: float, j: int = j) -> float | None:
            nonlocal best
            X = riccati_candidate(H, gains, j, delta, form)
            if X is None:
                return None
            m = _float_margin(X, H, gains, form, lyapunov)
            if best is None or m > best[0]:
                best = (m, delta, X)
            return m

        hi = data[3]  # CARE unsolvable at δ = λ_min(F22)
        lo = None
        for k in range(1, max_tries + 1):
            delta = data[3] / ratio**k
            if trial(delta) is not None:
                lo = delta
                break
            hi = delta
        if lo is None:
            continue
        for _ in range(refine):  # the largest solvable δ gives the largest block margin
            mid = float(np.sqrt(lo * hi))
            if trial(mid) is None:
                hi = mid
            else:
                lo = mid
        delta = best[1]
        for _ in range(max_tries):  # other blocks may prefer smaller δ
            before = best[0]
            delta /= ratio
            m = trial(delta)
            if m is None or m <= before:
                break
        m, delta, X = best
        found.append(X)
        yield f"riccati(joint {j + 1}, delta={delta:.3g})", X, m
    if span and found:
        # one joint's maximal solution may violate another joint's block (per-agent
        # gains): the best P in span{X_1, ..., X_n, I} is a small SDP (n + 2 unknowns)
        P, _t = subspace_margin(H, gains, [*found, np.eye(gains.N)], form, lyapunov)
        yield (
            f"riccati-span({len(found)} joints + I)",
            P,
            _float_margin(P, H, gains, form, lyapunov),
        )


def subspace_margin(
    H: Any,
    gains: Gains,
    basis: Sequence[np.ndarray],
    form: str = "derived",
    lyapunov: str | None = "PH",
    rtol: float = 1e-4,
    max_newton: int = 200,
) -> tuple[np.ndarray, float]:
    """Maximise the joint margin ``t`` over ``P = Σ_i c_i X_i`` for a few given ``X_i``.

    The same problem as :func:`maximise_margin_barrier` restricted to a subspace:
    ``Φ(P) ⪰ tI``, ``P ⪰ tI`` (and ``Q ⪰ tI``) with ``len(basis) + 1`` unknowns, solved
    by a dense barrier method (each Newton step: one Cholesky per block and
    ``len(basis)`` products -- milliseconds at N = 128).  The barrier gap bound
    ``ν μ`` is driven below ``rtol |t|``.

    Returns
    -------
    P : (N, N) ndarray
        ``Σ c_i X_i`` at the best ``c`` found.
    t : float
        Its margin (the minimum eigenvalue over all blocks, in floating point).
    """
    H = np.asarray(H, dtype=float)
    N = gains.N
    if H.shape != (N, N):
        raise ValueError(f"H must have shape ({N}, {N}) to match the gains, got {H.shape}")
    X = [_sym(np.asarray(b, dtype=float)) for b in basis]
    if not X or any(b.shape != (N, N) for b in X):
        raise ValueError(f"basis must be a non-empty list of ({N}, {N}) matrices")
    blocks = _margin_blocks(H, gains, form, lyapunov)

    def lin(terms: list[tuple[np.ndarray, np.ndarray]], P: np.ndarray) -> np.ndarray:
        out = sum(A @ P @ B.T for A, B in terms)
        return out + out.T

    F = [C for C, _ in blocks]
    L = [[lin(terms, b) for b in X] for _, terms in blocks]  # L[k][i] = block k of X_i
    m = len(X)
    nu = sum(C.shape[0] for C in F)

    def mats(c: np.ndarray, t: float) -> list[np.ndarray]:
        return [
            Fk + sum(ci * Lki for ci, Lki in zip(c, Lk, strict=True)) - t * np.eye(Fk.shape[0])
            for Fk, Lk in zip(F, L, strict=True)
        ]

    def chol(Ms: list[np.ndarray]) -> list[np.ndarray] | None:
        try:
            return [np.linalg.cholesky(M) for M in Ms]
        except np.linalg.LinAlgError:
            return None

    def margin(c: np.ndarray) -> float:
        return float(min(np.linalg.eigvalsh(M).min() for M in mats(c, 0.0)))

    def f(Ls: list[np.ndarray], t: float, mu: float) -> float:  # barrier objective
        return -t / mu - 2 * sum(np.log(np.diag(M)).sum() for M in Ls)

    # start: the best single basis element (scaled), t strictly below its margin
    c = max((np.eye(m)[i] for i in range(m)), key=margin)
    t = margin(c)
    t -= max(1.0, abs(t))
    mu, steps = 1.0, 0
    while steps < max_newton:
        for _ in range(50):
            Ls = chol(mats(c, t))
            g = np.zeros(m + 1)
            Hs = np.zeros((m + 1, m + 1))
            g[m] = -1.0 / mu
            for Lk_chol, Lk in zip(Ls, L, strict=True):
                Minv = np.linalg.inv(Lk_chol)
                Minv = Minv.T @ Minv
                Y = [Minv @ Li for Li in Lk] + [-Minv]  # derivative of M w.r.t. (c, t)
                for i in range(m + 1):
                    g[i] -= np.trace(Y[i])
                    for k in range(i, m + 1):
                        Hs[i, k] += np.sum(Y[i] * Y[k].T)
            Hs = np.triu(Hs) + np.triu(Hs, 1).T
            steps += 1
            try:
                dx = -np.linalg.solve(Hs, g)
            except np.linalg.LinAlgError:
                dx = -np.linalg.lstsq(Hs, g, rcond=None)[0]
            dec = float(-g @ dx)
            if dec / 2 < 1e-6:
                break
            f0, s = f(Ls, t, mu), 1.0
            while s > 1e-12:
                Ln = chol(mats(c + s * dx[:m], t + s * dx[m]))
                if Ln is not None and f(Ln, t + s * dx[m], mu) <= f0 - 0.25 * s * dec:
                    break
                s *= 0.5
            c, t = c + s * dx[:m], t + s * dx[m]
            if (dec / 2 < _CENTER_TOL and s == 1.0) or steps >= max_newton:
                break
        if nu * mu <= rtol * max(abs(t), 1e-12):
            break
        mu /= _MU_FACTOR
    P = _sym(sum(ci * b for ci, b in zip(c, X, strict=True)))
    return P, margin(c)
