"""The Theorem 1 matrix Φ(P) (Sect. 3.1, eq. (10)): derived and printed forms, joint blocks.

:func:`phi_from_matrices` is written once against a small matrix-algebra interface
(:class:`MatrixOps`), so the same formula runs in floating point (:data:`NUMPY_OPS`), in
exact rationals (:data:`lagproof.certify.FLINT_OPS`) and symbolically (tests).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from lagproof.lmi.gains import Gains
from lagproof.provenance import Correction, record

__all__ = [
    "FORMS",
    "NUMPY_OPS",
    "MatrixOps",
    "phi",
    "phi_blocks",
    "phi_from_matrices",
    "phi_remark1",
    "symmetrise",
]

#: The two constructions of Φ (see the module docstring).
FORMS = ("derived", "printed")


def symmetrise(X: Any) -> Any:
    """The symmetric part ``(X + Xᵀ) / 2`` (only the symmetric part of a quadratic form matters).

    Parameters
    ----------
    X : square ndarray or cvxpy expression
        Any object with ``+``, ``/`` and ``.T``.

    Returns
    -------
    Same type as ``X``
        ``(X + Xᵀ) / 2``.
    """
    return (X + X.T) / 2


@dataclass(frozen=True)
class MatrixOps:
    """The matrix algebra :func:`phi_from_matrices` is written against (numpy, python-flint, sympy).

    Addition and subtraction use the matrices' own ``+``/``-``; everything else goes
    through these callables, so one formula for Φ serves floats and exact rationals.

    Parameters
    ----------
    mm : callable ``(A, B) -> A B``
        Matrix product.
    T : callable ``A -> Aᵀ``
        Transpose.
    scale : callable ``(c, A) -> c A``
        Product of a scalar (a Python int or ``half``) and a matrix.
    block : callable ``(A, B, C, D) -> [[A, B], [C, D]]``
        2 × 2 block matrix.
    half : scalar
        The number 1/2 in the algebra's scalar type (``0.5``, ``fmpq(1, 2)``, ...).
    """

    mm: Callable[[Any, Any], Any]
    T: Callable[[Any], Any]
    scale: Callable[[Any, Any], Any]  # (scalar, matrix)
    block: Callable[[Any, Any, Any, Any], Any]
    half: Any


#: :class:`MatrixOps` for float ndarrays.
NUMPY_OPS = MatrixOps(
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
    ops: MatrixOps = NUMPY_OPS,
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
    ops : MatrixOps
        Matrix algebra (numpy by default; :data:`lagproof.certify.FLINT_OPS` for exact
        rationals).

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


#: Theorem 1's Φ with the first term of A derived from V̇1 of eq. (6).  Used only where
#: it differs from the printed one: some joint's K1 differs between agents (then K1 does
#: not commute with P ⊗ I_n).
DERIVED_PHI = Correction(
    "thm1-phi-derived-a",
    printed="first term of A in eq. (10): K1((PH) ⊗ I_n)",
    used="(P ⊗ I_n) K1 (H ⊗ I_n), as V̇1 of eq. (6) gives",
    proof="ledger claim thm1-phi-printed-vs-derived",
)


def record_phi_form(form: str, gains: Gains) -> None:
    """Record :data:`DERIVED_PHI` when ``form`` is ``"derived"`` and it differs on ``gains``.

    Parameters
    ----------
    form : {"derived", "printed"}
    gains : Gains
    """
    if form == "derived" and not all(
        bool(np.all(gains.K1[:, j] == gains.K1[0, j])) for j in range(gains.n)
    ):
        record(DERIVED_PHI)


def phi(P: Any, H: Any, gains: Gains, form: str = "derived") -> np.ndarray:
    """Φ(P) of Theorem 1 for general N, n, H and per-agent per-joint gains, agent-major.

    See :func:`phi_from_matrices` for ``form``; ``ζ = [ξ; r]`` with both halves
    agent-major (``ξ = [ξ_1; ...; ξ_N]``).  Implements eq. (10) with ``P ⊗ I_n`` and
    ``H ⊗ I_n``.

    Parameters
    ----------
    P : (N, N) array_like
        Symmetric matrix ``P`` of Theorem 1.
    H : (N, N) array_like
        The graph matrix ``H = L + B``.
    gains : Gains
        Per-agent, per-joint diagonal gains ``K1``, ``K2``, ``β`` of law (3).
    form : {"derived", "printed"}
        Construction of Φ (see :func:`phi_from_matrices`).

    Returns
    -------
    Φ : (2nN, 2nN) ndarray
        Symmetric matrix with ``V̇2 = -ζᵀ Φ ζ + ...`` (Theorem 1's Φ, eq. (10)).

    Raises
    ------
    ValueError
        ``P`` or ``H`` does not have shape ``(N, N)`` matching the gains, or ``P`` is not
        symmetric.
    """
    P, H = _check_PH(P, H, gains.N)
    record_phi_form(form, gains)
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
    Valid for any diagonal gains; the blocks share ``P``.  So ``Φ ≻ 0`` (Theorem 1,
    eq. (10)) iff every block is positive definite.

    Parameters
    ----------
    P : (N, N) array_like
        Symmetric matrix ``P`` of Theorem 1.
    H : (N, N) array_like
        The graph matrix ``H = L + B``.
    gains : Gains
        Per-agent, per-joint diagonal gains of law (3).
    form : {"derived", "printed"}
        Construction of Φ (see :func:`phi_from_matrices`).

    Returns
    -------
    list of (2N, 2N) ndarray
        The ``n`` per-joint blocks ``Φ^(1), ..., Φ^(n)``.

    Raises
    ------
    ValueError
        ``P`` or ``H`` does not have shape ``(N, N)``, or ``P`` is not symmetric.
    """
    P, H = _check_PH(P, H, gains.N)
    record_phi_form(form, gains)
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

    Parameters
    ----------
    P : (N, N) array_like
        Matrix ``P`` of Theorem 1.
    H : (N, N) array_like
        The graph matrix ``H = L + B``.
    k : float
        The common positive scalar gain ``K1 = K2 = K3 = k``.
    beta : float
        The positive scalar ``β``.
    n : int
        Number of joints per agent (the ``⊗ I_n`` factor).

    Returns
    -------
    Φ : (2nN, 2nN) ndarray
        Symmetric block matrix ``[[sym(A), B/2], [Bᵀ/2, sym(D)]]`` of Remark 1.

    Raises
    ------
    ValueError
        ``k`` or ``beta`` is not positive, ``n`` is not a positive integer, or ``P`` and
        ``H`` are not square of the same shape.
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
