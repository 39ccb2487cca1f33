"""Exact positive-definiteness proofs (LDLᵀ pivots, residual bound) and refutations."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from flint import fmpq, fmpq_mat, fmpz_mat

from lagproof.certify.exact import fmpq_to_float, to_fraction

__all__ = [
    "LDL_MAX_SIZE",
    "PDProof",
    "Refutation",
    "lift_refutation",
    "prove_pd",
    "quadratic_form",
    "refute",
]

#: Largest matrix size for which the exact LDLᵀ (Bareiss) route is used by default;
#: measured ~1 s at 128 and ~28 s at 256 on the 2-core machine, so larger blocks use
#: the residual route.
LDL_MAX_SIZE = 160


@dataclass(frozen=True)
class PDProof:
    """Outcome of an exact positive-definiteness decision for ``M - shift·I``.

    Attributes
    ----------
    proven : bool
        ``M - shift·I ≻ 0`` was proven (so ``λ_min(M) > shift``).
    method : str
        ``"ldl"`` or ``"residual"``.
    shift : Fraction
        The shift.
    smallest_pivot : Fraction or None
        Smallest LDLᵀ pivot of ``M - shift·I`` (``"ldl"`` only).
    lower_bound : Fraction or None
        A proven lower bound on ``λ_min(M)`` (``shift`` for ``"ldl"``; ``shift - ||E||_F``
        bound for ``"residual"``).
    first_bad : int or None
        Index of the first non-positive pivot (``"ldl"``, not proven).
    seconds : float
    """

    proven: bool
    method: str
    shift: Fraction
    smallest_pivot: Fraction | None
    lower_bound: Fraction | None
    first_bad: int | None
    seconds: float


def _shifted_integer(M: fmpq_mat, shift: Fraction) -> tuple[fmpz_mat, int]:
    """Integer matrix Z and positive denominator d with ``Z / d = M - shift I``."""
    n = M.nrows()
    S = (
        M
        - fmpq_mat(
            [
                [fmpq(shift.numerator, shift.denominator) if i == j else 0 for j in range(n)]
                for i in range(n)
            ]
        )
        if shift
        else M
    )
    Z, d = S.numer_denom()
    return Z, int(d)


def _prove_ldl(M: fmpq_mat, shift: Fraction) -> PDProof:
    t0 = time.perf_counter()
    Z, d = _shifted_integer(M, shift)
    n = Z.nrows()
    perm, _, _, U = Z.fflu()
    minors = [int(U[k, k]) for k in range(n)]
    # fflu exchanges rows only when a leading minor vanishes; minors before the first
    # exchange are the true leading principal minors
    swap = next((k for k in range(n) if int(perm[k, k]) != 1), n)
    identity = swap == n
    first_bad = next((k for k in range(swap) if minors[k] <= 0), None)
    if first_bad is None and not identity:
        first_bad = swap
    proven = identity and first_bad is None
    smallest = None
    if identity:
        prev = 1
        piv = []
        for m in minors:
            piv.append(Fraction(m, prev * d) if prev != 0 else Fraction(0))
            prev = m if m != 0 else 1
        smallest = min(piv)
    return PDProof(
        proven,
        "ldl",
        shift,
        smallest,
        shift if proven else None,
        first_bad,
        time.perf_counter() - t0,
    )


def _prove_residual(M: fmpq_mat, shift: Fraction) -> PDProof:
    t0 = time.perf_counter()
    n = M.nrows()
    Mf = fmpq_to_float(M)
    try:
        L = np.linalg.cholesky(Mf - float(shift) * np.eye(n))
    except np.linalg.LinAlgError:
        return PDProof(False, "residual", shift, None, None, None, time.perf_counter() - t0)
    e = 50 - math.ceil(math.log2(max(np.abs(L).max(), 1e-300)))
    Lz = fmpz_mat([[int(v) for v in row] for row in np.rint(np.ldexp(L, e)).astype(object)])
    Z, d = M.numer_denom()
    d = int(d)
    sn, sd = shift.numerator, shift.denominator
    two = 1 << (2 * e) if e >= 0 else None
    if two is None:  # huge entries: scale L down instead (never hit for sane data)
        return PDProof(False, "residual", shift, None, None, None, time.perf_counter() - t0)
    # C E = sd 2^{2e} Z - d sn 2^{2e} I - d sd Lz Lzᵀ   with   C = d sd 2^{2e}
    CE = Z * (sd * two) - (Lz * Lz.transpose()) * (d * sd)
    ssq = 0
    for i, x in enumerate(CE.entries()):
        xi = int(x)
        if i % (n + 1) == 0:
            xi -= d * sn * two
        ssq += xi * xi
    C = d * sd * two
    ub = Fraction(math.isqrt(ssq) + 1, C)  # ≥ ||E||_F
    lower = shift - ub
    return PDProof(lower > 0, "residual", shift, None, lower, None, time.perf_counter() - t0)


def prove_pd(M: fmpq_mat, shift: Fraction = Fraction(0), method: str = "auto") -> PDProof:
    """Prove ``M - shift·I ≻ 0`` exactly (``M`` symmetric rational).

    ``method``: ``"ldl"`` (exact pivots), ``"residual"`` (float Cholesky + exact residual
    bound), or ``"auto"`` (ldl up to :data:`LDL_MAX_SIZE`, else residual).
    For ``"residual"`` the shift must be positive (the bound is ``shift - ||E||_F``).
    This is the exact decision behind Theorem 1's ``Φ ≻ 0`` (and ``P ≻ 0``, ``Q ≻ 0``).

    Parameters
    ----------
    M : fmpq_mat
        Square, exactly symmetric rational matrix.
    shift : Fraction or number, default 0
        Prove ``λ_min(M) > shift``; converted with :func:`~lagproof.certify.exact.to_fraction`.
    method : {"auto", "ldl", "residual"}, default "auto"
        Which proof route to use (see above).

    Returns
    -------
    PDProof
        Whether ``M - shift·I ≻ 0`` was proven, by which method, with the proven lower
        bound on ``λ_min(M)`` and timing.

    Raises
    ------
    ValueError
        Unknown ``method``, ``M`` not square symmetric, or ``shift <= 0`` for
        ``"residual"``.
    """
    if method not in ("auto", "ldl", "residual"):
        raise ValueError(f"method must be 'auto', 'ldl' or 'residual', got {method!r}")
    if M.nrows() != M.ncols() or M.transpose() != M:
        raise ValueError("M must be a square symmetric matrix")
    shift = to_fraction(shift)
    if method == "auto":
        method = "ldl" if M.nrows() <= LDL_MAX_SIZE else "residual"
    if method == "ldl":
        return _prove_ldl(M, shift)
    if shift <= 0:
        raise ValueError("shift must be positive for the residual method")
    return _prove_residual(M, shift)


@dataclass(frozen=True)
class Refutation:
    """An exact witness that a symmetric matrix is not positive definite.

    Attributes
    ----------
    zeta : tuple of Fraction
        The vector ``ζ`` (for Φ: agent-major ``[ξ; r]``).
    value : Fraction
        ``ζᵀ M ζ`` computed exactly (``≤ 0``).
    which : str
        Which matrix was refuted (``"Phi"``, ``"P"``, ``"Q"``).
    """

    zeta: tuple[Fraction, ...]
    value: Fraction
    which: str


def quadratic_form(M: fmpq_mat, z: Sequence[Fraction]) -> Fraction:
    """``zᵀ M z`` computed exactly.

    Parameters
    ----------
    M : fmpq_mat
        Square, ``len(z) × len(z)``.
    z : sequence of Fraction

    Returns
    -------
    Fraction
    """
    v = fmpq_mat([[fmpq(x.numerator, x.denominator)] for x in z])
    return to_fraction((v.transpose() * M * v)[0, 0])


def refute(M: fmpq_mat, which: str = "Phi") -> Refutation | None:
    """A rational ``ζ`` with ``ζᵀ M ζ ≤ 0`` (preferably ``< 0``), or None if M ≻ 0.

    First tries the float eigenvector of the smallest eigenvalue rounded to 6 decimals
    (short, readable); otherwise uses the LDLᵀ pivots: with leading block
    ``M_{k-1} ≻ 0`` and pivot ``p_k ≤ 0``, ``ζ = [-M_{k-1}⁻¹ c; 1; 0]`` gives
    ``ζᵀMζ = p_k`` exactly.  A refutation of Φ shows Theorem 1's ``Φ ≻ 0`` fails for
    the given ``P`` and gains.

    Parameters
    ----------
    M : fmpq_mat
        Square, exactly symmetric rational matrix.
    which : str, default "Phi"
        Label stored in the result (``"Phi"``, ``"P"``, ``"Q"``).

    Returns
    -------
    Refutation or None
        A witness ``ζ`` with its exact value ``ζᵀ M ζ ≤ 0``, or None when ``M ≻ 0``
        (proven by exact LDLᵀ pivots).
    """
    Mf = fmpq_to_float(M)
    w, V = np.linalg.eigh(Mf)
    if w[0] < 0:
        z = [Fraction(round(float(x) * 10**6), 10**6) for x in V[:, 0]]
        val = quadratic_form(M, z)
        if val < 0:
            return Refutation(tuple(z), val, which)
    proof = _prove_ldl(M, Fraction(0))
    if proof.proven:
        return None
    n = M.nrows()
    k = proof.first_bad if proof.first_bad is not None else 0
    rows = M.tolist()
    if k == 0:
        z = [Fraction(1)] + [Fraction(0)] * (n - 1)
    else:
        Mk = fmpq_mat([r[:k] for r in rows[:k]])
        c = fmpq_mat([[rows[i][k]] for i in range(k)])
        y = Mk.solve(c)
        z = [-to_fraction(y[i, 0]) for i in range(k)] + [Fraction(1)] + [Fraction(0)] * (n - k - 1)
    return Refutation(tuple(z), quadratic_form(M, z), which)


def lift_refutation(r: Refutation, j: int, N: int, n: int) -> Refutation:
    """Lift a refutation of joint block ``j`` (:func:`lagproof.lmi.phi_blocks`) to the full Φ.

    Block ``j`` acts on ``[ξ_j; r_j]`` (joint ``j`` of every agent); the lifted vector is
    the agent-major ``ζ = [ξ; r]`` with zeros in the other joints, so ``ζᵀ Φ ζ`` equals
    the block's value (see :func:`lagproof.lmi.phi_block_permutation`).

    Parameters
    ----------
    r : Refutation
        Of a ``2N × 2N`` block.
    j : int
        The joint (0-based).
    N, n : int
        Agents and joints.

    Returns
    -------
    Refutation
        Length ``2nN``, same value, ``which = "Phi (joint j+1 block)"``.
    """
    full = [Fraction(0)] * (2 * N * n)
    for k, x in enumerate(r.zeta):
        half, a = divmod(k, N)
        full[half * N * n + a * n + j] = x
    return Refutation(tuple(full), r.value, f"Phi (joint {j + 1} block)")
