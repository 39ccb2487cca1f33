"""Riccati candidates for Theorem 1's LMI: one CARE per joint, no SDP (Sect. 3.1)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np

from lagproof.lmi.barrier import subspace_margin
from lagproof.lmi.gains import Gains
from lagproof.lmi.phimatrix import FORMS, phi_blocks, symmetrise
from lagproof.lmi.threshold import LYAPUNOV_FORMS, joint_margin_form

__all__ = ["riccati_candidate", "riccati_candidates"]

#: Relative residual accepted for a CARE solution in :func:`riccati_candidate`.
_CARE_RTOL = 1e-8
#: Matrix-sign iteration of :func:`_care_sign`: at most _SIGN_MAX_ITER steps, and give up
#: after _SIGN_GIVE_UP steps while the relative change is still above _SIGN_SLOW
#: (eigenvalues on or very near the imaginary axis: no stabilising solution, or one
#: too ill-conditioned to be a useful candidate).
_SIGN_MAX_ITER = 40
_SIGN_GIVE_UP = 14
_SIGN_SLOW = 1e-3


def _care_sign(A: np.ndarray, G: np.ndarray, Q: np.ndarray) -> np.ndarray | None:
    """Stabilising solution of ``AᵀX + XA - X G X + Q = 0`` by the matrix sign function.

    The stable invariant subspace of the Hamiltonian ``[[A, -G], [-Q, -Aᵀ]]`` is the null
    space of ``sign(Ham) + I`` and equals ``range [I; X]`` (Roberts 1971); ``sign`` by the
    determinant-scaled Newton iteration ``Z ← (c Z + (c Z)⁻¹)/2`` (one LU per step, about
    6-10 steps when the solution exists -- several times cheaper than the QZ
    decomposition of the extended pencil in ``scipy.linalg.solve_continuous_are``).
    Unverified: :func:`riccati_candidate` checks the residual and the stability.
    Returns None when the iteration does not converge (no stabilising solution).
    """
    from scipy.linalg import lstsq
    from scipy.linalg.lapack import dgetrf, dgetri

    n = A.shape[0]
    Z = np.block([[A, -G], [-Q, -A.T]])
    prev = np.inf
    for k in range(_SIGN_MAX_ITER):
        lu, piv, info = dgetrf(Z)
        if info != 0:
            return None
        Zi, info = dgetri(lu, piv)
        if info != 0 or not np.all(np.isfinite(Zi)):
            return None
        # |det(cZ)| = 1 speeds up the early steps; unscaled steps converge quadratically
        c = float(np.exp(-np.log(np.abs(np.diag(lu))).sum() / (2 * n))) if prev > 1e-2 else 1.0
        Zn = 0.5 * (c * Z + Zi / c)
        diff = float(np.abs(Zn - Z).sum(axis=0).max() / np.abs(Zn).sum(axis=0).max())
        Z = Zn
        if diff < 1e-13 or (diff < 1e-8 and diff > 0.5 * prev):
            break  # converged, or stagnating at round-off level
        if k + 1 >= _SIGN_GIVE_UP and diff > _SIGN_SLOW:
            return None
        prev = diff
    else:
        return None
    eye = np.eye(n)
    lhs = np.vstack([Z[:n, n:], Z[n:, n:] + eye])
    rhs = -np.vstack([Z[:n, :n] + eye, Z[n:, :n]])
    return lstsq(lhs, rhs, check_finite=False)[0]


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
    C = symmetrise(F11 - F12 @ W @ F12.T)
    return A, C, F22, lam22


def riccati_candidate(
    H: Any, gains: Gains, joint: int, delta: float, form: str = "derived"
) -> np.ndarray | None:
    """The P making joint ``joint``'s Schur complement of Φ equal to ``δ I`` (a CARE).

    The Theorem 1 block ``Φ^(j)(P) ≻ 0`` is equivalent to ``F22 ≻ 0`` and the Riccati
    inequality ``S(P) = C + AᵀP + PA - P (F22⁻¹/4) P ≻ 0`` (see :func:`_riccati_data`).
    The stabilising solution ``X`` of ``AᵀX + XA - X (F22⁻¹/4) X + C - δI = 0``
    (matrix sign function of the Hamiltonian, :func:`_care_sign`; its residual and the
    stability of ``A - (F22⁻¹/4) X`` are verified) is the *maximal* solution of
    ``S(X) ⪰ δI``: it makes this block positive with Schur margin ``δ`` and is as large
    as possible, which helps ``P ≻ 0``.  The other blocks and the Lyapunov matrix are
    not guaranteed; :func:`riccati_candidates` scores them.

    Parameters
    ----------
    H : (N, N) array_like
        ``H = L + B``.
    gains : Gains
        Diagonal gains of law (3).
    joint : int
        The joint (0-based) whose block ``Φ^(j)`` is made positive.
    delta : float
        Target Schur margin ``δ``.
    form : {"derived", "printed"}
        Which Φ; "printed" reduces to a Riccati inequality only when the joint's ``K1``
        is the same for all agents.

    Returns
    -------
    (N, N) ndarray or None
        None when the CARE has no stabilising solution (``δ`` too large or the block
        infeasible) or the form does not reduce to a Riccati inequality.
    """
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
    G = np.linalg.inv(4 * F22)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ill-conditioned iterations -> checked below
        X = _care_sign(A, G, C - delta * np.eye(N))
    if X is None:
        return None
    X = symmetrise(X)
    if not np.all(np.isfinite(X)):
        return None
    # near the solvability boundary the computed X can be inaccurate or not
    # stabilising, so check both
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
        vals.append(np.linalg.eigvalsh(symmetrise(joint_margin_form(P, H, lyapunov))).min())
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
    the Lyapunov matrix) improves.  Cost: about 10 ``N × N`` CAREs per joint
    (:func:`_care_sign`, ``O(N³)`` each: ~0.3 s of CPU at N = 256) -- no SDP solve.

    With ``span`` a last candidate is the best P in ``span{X_1, ..., X_n, I}`` of the
    joints' candidates (:func:`subspace_margin`).

    Parameters
    ----------
    H : (N, N) array_like
        ``H = L + B``.
    gains : Gains
        Diagonal gains of law (3).
    form : {"derived", "printed"}
        Which Φ.
    lyapunov : {"PH", "HP"} or None
        Lyapunov matrix included in the float margin (and the span problem).
    ratio : float
        Geometric step of the ``δ`` search (``> 1``).
    refine : int
        Bisections of the solvability boundary.
    max_tries : int
        Largest number of ``δ`` steps down (each way).
    span : bool
        Also yield the span candidate.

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
