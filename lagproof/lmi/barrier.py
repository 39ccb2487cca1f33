"""lagproof's structured interior-point solver for Theorem 1's margin LMI (Sect. 3.1, eq. (10)).

The margin problem of :func:`lagproof.lmi.maximise_margin` (``normalisation="joint"``)::

    maximise t  subject to  Z_k(P, t) = C_k + L_k(P) - t I ⪰ 0,   k = 1, ..., K,

with one block per joint (``Φ^(j)(P)``, ``2N × 2N``, :func:`lagproof.lmi.phi_blocks`), one
for ``P`` and optionally one for the Lyapunov matrix ``Q(P)``; every ``L_k`` is linear in
``P``.  One primal-dual path-following core (:func:`_primal_dual`) solves it for two
parametrisations of P:

* all ``N(N+1)/2`` entries of P (:class:`_EntryMap`, :func:`maximise_margin_barrier`): the
  Newton (Schur complement) matrix is assembled from ``N × N`` Kronecker factors per
  block, one batch of small matrix products per row (``O(N⁴)``), and factored once per
  iteration (``O(N⁶/48)``) -- instead of the dense ``(2N²)²``-sized scaling blocks a
  general-purpose conic solver factors;
* ``P = Σ_i c_i X_i`` for a few given ``X_i`` (:class:`_SpanMap`, :func:`subspace_margin`).

Method (the standard infeasible-primal, feasible-dual HKM predictor-corrector)
-----------------------------------------------------------------------------
The dual of the problem is ``min Σ_k ⟨C_k, X_k⟩`` over ``X_k ⪰ 0`` with ``Σ_k L_kᵀ(X_k) = 0``
and ``Σ_k tr X_k = 1``.  Every iterate ``(P, t)`` is strictly feasible (``Z_k ≻ 0``,
checked by a Cholesky factorisation of ``Z_k`` recomputed from ``(P, t)``), so the phase-I
mode (``stop_at``) can stop at any iterate.  Each iteration solves the Newton system of the
central path ``X_k Z_k = μ I`` twice with one factorisation (Mehrotra's predictor and
corrector).

Gap certificate
---------------
In the last, ill-conditioned iterations round-off makes the primal iterate ``X`` lose
feasibility, so ``Σ⟨X, Z⟩`` is not a bound.  Instead the gap is bounded at the strictly
feasible ``(P, t)`` by the log-barrier ``f_μ = -t/μ - Σ_k log det Z_k``: when its Newton
decrement ``λ_μ`` is below 1, ``X = μ (Z⁻¹ - Z⁻¹ A(Δy) Z⁻¹)`` (``Δy`` the Newton step)
is dual feasible and ``⪰ 0``, and weak duality gives
``t* - t ≤ μ (ν + λ_μ √ν) =: gap_bound`` (``ν`` = total block size).  ``λ_μ`` is
measured in the barrier's own (affine-invariant) norm, which keeps it accurate where
the primal iterates are not; one factorisation gives ``λ_μ`` for every μ, and up to
two damped Newton steps re-centre ``(P, t)`` when needed.  The result is "optimal"
once ``gap_bound ≤ rtol |t|`` (floating point, like every solver status here: only
:mod:`lagproof.certify` proves anything).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from scipy.linalg import cho_factor, cho_solve, eigvalsh, solve_triangular

from lagproof.lmi.gains import Gains
from lagproof.lmi.phimatrix import FORMS, phi_blocks, symmetrise
from lagproof.lmi.sdp import LMIResult
from lagproof.lmi.threads import blas_threads
from lagproof.lmi.threshold import LYAPUNOV_FORMS, joint_margin_form

__all__ = ["CENTRAL_SHARE", "central_margin_point", "maximise_margin_barrier", "subspace_margin"]

#: Fraction of the distance to the boundary of the PSD cone taken by a step.
_STEP_TO_BOUNDARY = 0.98
#: Stop (status "optimal_inaccurate") when the gap has not shrunk by this factor over
#: _STALL_ITERS iterations (float round-off near the optimum, or an unattained optimum).
_STALL_FACTOR = 0.5
_STALL_ITERS = 6
#: Rows of the Schur complement assembled per batch (bounds the temporary to
#: _ROW_CHUNK · N² floats).
_ROW_CHUNK = 128
#: Barrier Newton steps (factorisations) allowed to certify the final gap, tried once
#: Σ⟨X, Z⟩ is below _POLISH_FROM times the target (again whenever it shrank by
#: _POLISH_AGAIN since): the dual iterate y is usually closer to the optimum than the
#: primal X says.
_POLISH_STEPS = 3
_POLISH_FROM = 16.0
_POLISH_AGAIN = 0.5


# ------------------------------------------------------------------ problem data
Terms = list[tuple[np.ndarray, np.ndarray]]


def _margin_blocks(
    H: np.ndarray, gains: Gains, form: str, lyapunov: str | None
) -> list[tuple[np.ndarray, Terms]]:
    """The margin problem as blocks ``C_k + Σ_r A_r P B_rᵀ - tI ⪰ 0`` (each sum symmetric).

    Φ^(j)(P) - Φ^(j)(0) = [[sym(P K H), -P/2], [-P/2, 0]] (derived) or with ``K P H``
    (printed); plus ``P ⪰ tI`` and optionally ``Q(P) ⪰ tI``.  The terms of each block come
    in transposed pairs ``A P Bᵀ + B P Aᵀ`` (a single ``P`` for the ``P`` block).
    """
    N = gains.N
    I, Z = np.eye(N), np.zeros((N, N))
    E1, E2 = np.vstack([I, Z]), np.vstack([Z, I])
    zero = np.zeros((N, N))

    def pair(A: np.ndarray, B: np.ndarray) -> Terms:
        return [(A, B), (B, A)]

    blocks: list[tuple[np.ndarray, Terms]] = []
    for j, F0 in enumerate(phi_blocks(zero, H, gains, form)):
        K = np.diag(gains.K1[:, j])
        if form == "derived":  # E1 P (K H E1ᵀ - E2ᵀ)/2 + transpose
            terms = pair(E1, 0.5 * (E1 @ H.T @ K - E2))
        else:  # (E1 K) P (H E1ᵀ)/2 + E1 P (-E2ᵀ/2) + transposes
            terms = pair(E1 @ K, 0.5 * E1 @ H.T) + pair(E1, -0.5 * E2)
        blocks.append((F0, terms))
    blocks.append((zero, [(I, I)]))
    # the Q block is the joint margin's extra constraint (Theorem 1 needs only Φ and P):
    # no provenance here; what states something about Q computes it (lyapunov_matrix)
    if lyapunov == "PH":
        blocks.append((zero, pair(I, H.T.copy())))
    elif lyapunov == "HP":
        blocks.append((zero, pair(H.copy(), I)))
    return blocks


class _EntryMap:
    """``P ↦ (L_k(P))_k`` in the coordinates ``p = P[triu]`` (the N(N+1)/2 entries of P).

    The basis matrix of coordinate ``α = (a, b)``, ``a ≤ b``, is ``E_α = e_a e_bᵀ + e_b e_aᵀ``
    (``e_a e_aᵀ`` on the diagonal).
    """

    def __init__(self, N: int, blocks: list[tuple[np.ndarray, Terms]]) -> None:
        self.N = N
        self.C = [C for C, _ in blocks]
        self.terms = [terms for _, terms in blocks]
        self.ia, self.ib = np.triu_indices(N)
        self.m = self.ia.size
        self.w = np.where(self.ia == self.ib, 0.5, 1.0)
        self.diag = np.flatnonzero(self.ia == self.ib)
        self.idx_ab = self.ia * N + self.ib
        self.idx_ba = self.ib * N + self.ia

    def to_matrix(self, p: np.ndarray) -> np.ndarray:
        P = np.zeros((self.N, self.N))
        P[self.ia, self.ib] = p
        P[self.ib, self.ia] = p
        return P

    def from_matrix(self, P: np.ndarray) -> np.ndarray:
        return symmetrise(np.asarray(P, dtype=float))[self.ia, self.ib]

    def apply(self, p: np.ndarray) -> list[np.ndarray]:
        P = self.to_matrix(p)
        return [sum(A @ P @ B.T for A, B in terms) for terms in self.terms]

    def adjoint(self, W: Sequence[np.ndarray]) -> np.ndarray:
        """``(Σ_k ⟨L_k(E_α), W_k⟩)_α`` for symmetric ``W_k``."""
        G = sum(A.T @ Wk @ B for Wk, terms in zip(W, self.terms, strict=True) for A, B in terms)
        return (G + G.T)[self.ia, self.ib] * self.w

    def schur(
        self, X: Sequence[np.ndarray], Y: Sequence[np.ndarray], out: np.ndarray | None = None
    ) -> np.ndarray:
        """Upper triangle of the symmetric part of ``Σ_k tr(L_k(E_α) X_k L_k(E_β) Y_k)``.

        ``m × m``; symmetric in exact arithmetic when X and Y are (the Newton matrices of
        :func:`_primal_dual`); the strict lower triangle is left zero.

        With ``L(D) = Σ_r A_r D B_rᵀ`` every block contributes
        ``Σ_{r,s} tr(E_α F E_β G)``, ``F = B_rᵀ X A_s``, ``G = B_sᵀ Y A_r`` (``N × N``), and
        ``tr(E_α F E_β G) = F[b,c] G[d,a] + F[b,d] G[c,a] + F[a,c] G[d,b] + F[a,d] G[c,b]``
        for ``α = (a, b)``, ``β = (c, d)``.  So row ``α`` is ``U_α + U_αᵀ`` at ``(c, d)`` with
        ``U_α = Σ_q F_q[b, :]ᵀ G_q[:, a]ᵀ + F_q[a, :]ᵀ G_q[:, b]ᵀ``: one ``N × 2Q`` by ``2Q × N``
        product per row (``Q`` = number of ``(F, G)`` pairs), batched.
        """
        N = self.N
        F, G = [], []
        for Xk, Yk, terms in zip(X, Y, self.terms, strict=True):
            for Ar, Br in terms:
                BX = Br.T @ Xk
                AY = Ar.T @ Yk.T  # (Bsᵀ Y Ar)ᵀ = Arᵀ Yᵀ Bs
                for As, Bs in terms:
                    F.append(BX @ As)
                    G.append((AY @ Bs).T)
        # symmetric part: M[β, α] = Σ_q tr(E_α G_q E_β F_q), i.e. the pairs (G_q, F_q);
        # averaging matters: in the last iterations round-off makes M visibly asymmetric
        F, G = F + G, G + F
        Fr = np.stack(F, axis=1)  # Fr[x, q, :] = F_q[x, :]
        Gc = np.stack(G, axis=0).transpose(2, 0, 1)  # Gc[x, q, :] = G_q[:, x]
        ia, ib, m = self.ia, self.ib, self.m
        # upper triangle only (M is symmetric; the Cholesky factorisation reads no more)
        M = np.zeros((m, m)) if out is None else out
        buf1, buf2 = np.empty((_ROW_CHUNK, m)), np.empty((_ROW_CHUNK, m))
        for lo in range(0, m, _ROW_CHUNK):
            a, b = ia[lo : lo + _ROW_CHUNK], ib[lo : lo + _ROW_CHUNK]
            rows, cols = a.size, m - lo
            left = np.concatenate([Fr[b], Fr[a]], axis=1)  # (rows, 2Q, N)
            right = np.concatenate([Gc[a], Gc[b]], axis=1)
            U = np.matmul(left.transpose(0, 2, 1), right).reshape(rows, N * N)
            np.take(U, self.idx_ab[lo:], axis=1, out=buf1[:rows, :cols])
            np.take(U, self.idx_ba[lo:], axis=1, out=buf2[:rows, :cols])
            np.add(buf1[:rows, :cols], buf2[:rows, :cols], out=M[lo : lo + rows, lo:])
        # weights 1/2 of the diagonal coordinates (only N rows and N columns), and the
        # 1/2 of the average
        M *= 0.5
        M[self.diag, :] *= 0.5
        M[:, self.diag] *= 0.5
        return M


class _SpanMap:
    """``c ↦ (L_k(Σ_i c_i X_i))_k`` for a few given ``X_i`` (dense, ``m = len(basis)``)."""

    def __init__(self, blocks: list[tuple[np.ndarray, Terms]], basis: Sequence[np.ndarray]):
        self.C = [C for C, _ in blocks]
        self.basis = list(basis)
        self.m = len(self.basis)
        # L[k][i] = block k of basis element i
        self.L = [[sum(A @ Xi @ B.T for A, B in terms) for Xi in self.basis] for _, terms in blocks]

    def to_matrix(self, c: np.ndarray) -> np.ndarray:
        return symmetrise(sum(ci * Xi for ci, Xi in zip(c, self.basis, strict=True)))

    def apply(self, c: np.ndarray) -> list[np.ndarray]:
        return [sum(ci * Lki for ci, Lki in zip(c, Lk, strict=True)) for Lk in self.L]

    def adjoint(self, W: Sequence[np.ndarray]) -> np.ndarray:
        return np.array(
            [
                sum(np.sum(Lk[i] * Wk) for Lk, Wk in zip(self.L, W, strict=True))
                for i in range(self.m)
            ]
        )

    def schur(
        self, X: Sequence[np.ndarray], Y: Sequence[np.ndarray], out: np.ndarray | None = None
    ) -> np.ndarray:
        M = np.zeros((self.m, self.m))
        for Lk, Xk, Yk in zip(self.L, X, Y, strict=True):
            LX = [Li @ Xk for Li in Lk]
            LY = [Lj @ Yk for Lj in Lk]
            for i in range(self.m):
                for j in range(self.m):
                    M[i, j] += np.sum(LX[i] * LY[j].T)  # tr(L_i X L_j Y)
        M = symmetrise(M)
        if out is not None:
            out[...] = M
        return M


# --------------------------------------------------------- primal-dual core
@dataclass(frozen=True)
class _IPMResult:
    p: np.ndarray
    t: float
    status: str  # "optimal", "optimal_inaccurate" or "stopped"
    iterations: int
    gap_bound: float


def _chol(S: np.ndarray) -> np.ndarray | None:
    try:
        return np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        return None


def _max_step(Lc: np.ndarray, dS: np.ndarray) -> float:
    """Largest ``α`` with ``LLᵀ + α dS ⪰ 0`` (``inf`` if every ``α ≥ 0`` works)."""
    T = solve_triangular(Lc, dS, lower=True, check_finite=False)
    T = solve_triangular(Lc, T.T, lower=True, check_finite=False)
    lam = float(eigvalsh(symmetrise(T), subset_by_index=[0, 0], check_finite=False)[0])
    return math.inf if lam >= 0 else -1.0 / lam


def _step_lengths(
    LX: Sequence[np.ndarray], dX: Sequence[np.ndarray], LZ: Sequence[np.ndarray], dZ
) -> tuple[float, float]:
    """Largest primal and dual steps to the boundary of the PSD cones (blockwise)."""
    ap = min(_max_step(L, d) for L, d in zip(LX, dX, strict=True))
    ad = min(_max_step(L, d) for L, d in zip(LZ, dZ, strict=True))
    return ap, ad


def _inner(A: Sequence[np.ndarray], B: Sequence[np.ndarray]) -> float:
    return float(sum(np.sum(a * b) for a, b in zip(A, B, strict=True)))


def _factor(fill: Any) -> tuple[Any, bool] | None:
    """Cholesky factor, in place, of the symmetric positive (semi)definite matrix ``fill()``.

    ``fill()`` writes the upper triangle of the Newton matrix into one preallocated
    Fortran-ordered buffer and returns it; LAPACK factors that buffer in place (no copy:
    at ``N = 120`` the matrix alone is 421 MB, and a copy per factorisation plus the
    previous factor used to quadruple the peak).  Round-off can make the ill-conditioned
    Newton matrices of the last iterations numerically indefinite; a failed in-place
    factorisation has overwritten part of the buffer, so it is refilled (assembly is
    ``O(N⁴)``, cheaper than the ``O(N⁶)`` factorisation) and a tiny diagonal shift is added
    in place (``exact = False``).  Returns ``(factor, exact)`` or None.
    """
    shift, scale = 0.0, 0.0
    for attempt in range(5):
        M = fill()
        if attempt == 0:
            scale = float(np.abs(np.diag(M)).max())  # before the factorisation overwrites it
        if shift:
            M.flat[:: M.shape[0] + 1] += shift  # the diagonal, without an m × m identity
        try:
            return cho_factor(M, lower=False, overwrite_a=True, check_finite=False), shift == 0.0
        except np.linalg.LinAlgError:
            shift = max(100 * shift, 1e-14 * scale)
    return None


def _adjoint_t(op: Any, W: Sequence[np.ndarray]) -> np.ndarray:
    """``Aᵀ(W) = (adjoint(W), -Σ tr W_k)``: the adjoint of ``(p, t) ↦ (L_k(p) - t I)_k``."""
    return np.append(op.adjoint(W), -sum(np.trace(w) for w in W))


def _newton_matrix(
    op: Any, out: np.ndarray, X: Sequence[np.ndarray], Y: Sequence[np.ndarray]
) -> np.ndarray:
    """``Aᵀ(X A(·) Y)`` with the ``t`` row and column (``A_t = -I``), into ``out``."""
    m = op.m
    XY = [symmetrise(Xk @ Yk) for Xk, Yk in zip(X, Y, strict=True)]
    op.schur(X, Y, out=out[:m, :m])
    out[:m, m] = -op.adjoint(XY)
    out[m, m] = sum(np.trace(w) for w in XY)
    return out  # upper triangle is what the factorisation reads


def _primal_dual(
    op: Any,
    p0: np.ndarray,
    rtol: float,
    max_iter: int,
    stop_at: float | None,
) -> _IPMResult:
    """Maximise ``t`` subject to ``C_k + L_k(p) - t I ⪰ 0`` (HKM predictor-corrector).

    ``op`` provides ``C`` (constant blocks), ``m``, ``apply(p)``, ``adjoint(W)`` and
    ``schur(X, Y)`` (see :class:`_EntryMap`).  Notation: ``y = (p, t)``,
    ``Z(y) = C + A(y)``, ``A(y)_k = L_k(p) - t I``, ``Aᵀ(W) = (adjoint(W), -Σ tr W_k)``; the
    dual is ``min ⟨C, X⟩`` s.t. ``Aᵀ(X) = -b``, ``X ⪰ 0`` with ``b = e_t``.

    Once ``Σ⟨X, Z⟩`` is below the target, the gap is certified at the strictly feasible
    ``y`` by the log-barrier ``f_μ(y) = -t/μ - Σ log det Z_k(y)`` (``polish``), which needs
    no primal iterate: its Newton decrement is measured in the affine-invariant local
    norm, so it stays accurate when the primal iterates have lost feasibility to
    round-off (as they do in the last, ill-conditioned iterations).
    """
    m = op.m
    C = op.C
    sizes = [c.shape[0] for c in C]
    nu = sum(sizes)
    eyes = [np.eye(s) for s in sizes]

    def Z_of(p: np.ndarray, t: float) -> list[np.ndarray]:
        return [Ck + Lk - t * Ik for Ck, Lk, Ik in zip(C, op.apply(p), eyes, strict=True)]

    def A_of(dy: np.ndarray) -> list[np.ndarray]:
        return [Lk - dy[m] * Ik for Lk, Ik in zip(op.apply(dy[:m]), eyes, strict=True)]

    At = partial(_adjoint_t, op)
    # the one m × m object of the method (Fortran order: LAPACK factors it in place)
    newton_matrix = partial(_newton_matrix, op, np.zeros((m + 1, m + 1), order="F"))

    def polish(mu_b: float, steps: int = _POLISH_STEPS) -> tuple[float, int]:
        """Certify the gap at ``y`` by the barrier ``f_μ``; centre ``y`` if needed.

        For barrier Newton decrement ``λ_μ < 1`` the dual point
        ``X = μ (Z⁻¹ - Z⁻¹ A(Δy) Z⁻¹)`` (``Δy`` the Newton step of ``f_μ``) is feasible and
        ``⪰ 0``, so by weak duality ``t* - t ≤ ⟨Z, X⟩ ≤ μ (ν + λ_μ √ν)``.  The Hessian
        ``H = Aᵀ(Z⁻¹ A(·) Z⁻¹)`` does not depend on μ and ``g_μ = -b/μ - Aᵀ(Z⁻¹)``, so
        ``λ_μ² = β/μ² + 2γ/μ + δ`` (``β = bᵀH⁻¹b``, ``γ = bᵀH⁻¹a``, ``δ = aᵀH⁻¹a``,
        ``a = Aᵀ(Z⁻¹)``) and one factorisation bounds the gap for every μ.  While that
        bound exceeds the target, damped Newton steps on ``f_{μ_b}`` move ``y`` towards
        the barrier's central point (``steps`` factorisations in all).  Returns the bound
        at the final ``y`` and the number of factorisations.
        """
        nonlocal y, Z, LZ, Zinv
        bound, used = math.inf, 0
        for k in range(steps):
            fac = _factor(partial(newton_matrix, Zinv, Zinv))
            used += 1
            if fac is None or not fac[1]:
                return math.inf, used
            a = At(Zinv)
            Hb, Ha = cho_solve(fac[0], b), cho_solve(fac[0], a)
            beta, gamma, delta = float(b @ Hb), float(b @ Ha), float(a @ Ha)
            mus = mu_b * np.geomspace(1 / 64, 64.0, 97)
            lam = np.sqrt(np.maximum(beta / mus**2 + 2 * gamma / mus + delta, 0.0))
            bound = float(np.where(lam < 1.0, mus * (nu + lam * math.sqrt(nu)), np.inf).min())
            if bound <= target or k == steps - 1:
                break  # the bound belongs to the current y
            # Newton step of f_μ (g = -b/μ - a) for the μ where y is most central
            mu_b = float(mus[np.argmin(lam)])
            dy = Hb / mu_b + Ha
            lam_b = float(lam.min())
            step = 1.0 if lam_b < 0.25 else 1.0 / (1.0 + lam_b)  # stays feasible
            moved = dual_step(y, dy, step)
            if moved is None:
                break
            y, Z, LZ, Zinv = moved
        return bound, used

    def dual_step(y: np.ndarray, dy: np.ndarray, step: float):
        """``y + s dy`` with ``s ≤ step`` halved until ``Z`` is numerically ``≻ 0`` (or None)."""
        while step > 1e-12:
            y_new = y + step * dy
            Z_new = Z_of(y_new[:m], y_new[m])
            LZ_new = [_chol(Zk) for Zk in Z_new]
            if all(L is not None for L in LZ_new):
                Zi = [
                    cho_solve((L, True), I, check_finite=False)
                    for L, I in zip(LZ_new, eyes, strict=True)
                ]
                return y_new, Z_new, LZ_new, Zi
            step *= 0.5
        return None

    b = np.zeros(m + 1)
    b[m] = 1.0
    p = np.asarray(p0, dtype=float).copy()
    lam0 = min(float(np.linalg.eigvalsh(Zk).min()) for Zk in Z_of(p, 0.0))
    t = lam0 - max(1.0, abs(lam0))
    start = dual_step(np.zeros(m + 1), np.append(p, t), 1.0)
    if start is None:
        # no numerically positive-definite start (e.g. gains of 1e7 make the slack matrices
        # hopelessly ill-conditioned): report the start point and its own margin, not a crash
        return _IPMResult(p=p, t=lam0, status="stopped", iterations=0, gap_bound=math.inf)
    y, Z, LZ, Zinv = start
    # on the central path from the start: X = μ0 Z⁻¹ with Σ tr X = 1
    mu0 = 1.0 / sum(np.trace(Zi) for Zi in Zinv)
    X = [mu0 * Zi for Zi in Zinv]
    status, it, gap = "optimal_inaccurate", 0, math.inf
    history: list[float] = []
    last_polish = math.inf
    while True:
        xz = _inner(X, Z)
        mu = xz / nu
        target = rtol * max(abs(y[m]), 1e-12)
        if stop_at is not None and y[m] >= stop_at:
            status = "stopped"
            break
        if xz <= _POLISH_FROM * target and xz <= _POLISH_AGAIN * last_polish and it < max_iter:
            # certify at the iterate's own μ: y is close to the barrier's central point
            last_polish = xz
            gap, used = polish(mu, min(_POLISH_STEPS, max_iter - it))
            it += used
            if gap <= target:
                status = "optimal"
                break
            xz = _inner(X, Z)
            mu = xz / nu
        history.append(xz)
        stalled = len(history) > _STALL_ITERS and xz > _STALL_FACTOR * history[-1 - _STALL_ITERS]
        LX = [_chol(Xk) for Xk in X]
        if it >= max_iter:
            break
        if stalled or any(L is None for L in LX):
            # round-off floor (or an unattained optimum): bound the gap where we are
            if math.isinf(gap):
                gap, used = polish(mu, min(_POLISH_STEPS, max_iter - it))
                it += used
                status = "optimal" if gap <= target else status
            break
        # Aᵀ(X A(·) Z⁻¹), symmetric positive definite
        fac = _factor(partial(newton_matrix, X, Zinv))
        if fac is None:
            break
        cf = fac[0]
        it += 1
        # Aᵀ(X + dX) = -b with dX = W - sym(X dZ Z⁻¹) - X  <=>  M dy = b + Aᵀ(W)
        # predictor (affine scaling, W = 0)
        dy_a = cho_solve(cf, b, check_finite=False)
        dZ_a = A_of(dy_a)
        dX_a = [-Xk - symmetrise(Xk @ dZk @ Zi) for Xk, dZk, Zi in zip(X, dZ_a, Zinv, strict=True)]
        ap, ad = _step_lengths(LX, dX_a, LZ, dZ_a)
        ap, ad = min(1.0, ap), min(1.0, ad)
        mu_aff = (
            _inner(
                [Xk + ap * d for Xk, d in zip(X, dX_a, strict=True)],
                [Zk + ad * d for Zk, d in zip(Z, dZ_a, strict=True)],
            )
            / nu
        )
        sigma = min(1.0, max(0.0, mu_aff / mu)) ** 3
        # corrector: X dZ + dX Z = σμ I - XZ - dX_a dZ_a
        Wc = [
            sigma * mu * Zi - dXa @ dZa @ Zi for Zi, dXa, dZa in zip(Zinv, dX_a, dZ_a, strict=True)
        ]
        dy = cho_solve(cf, b + At([symmetrise(w) for w in Wc]), check_finite=False)
        dZ = A_of(dy)
        dX = [
            symmetrise(w - Xk @ dZk @ Zi) - Xk
            for w, Xk, dZk, Zi in zip(Wc, X, dZ, Zinv, strict=True)
        ]
        ap, ad = _step_lengths(LX, dX, LZ, dZ)
        # the dual iterate must stay strictly feasible when recomputed from y
        moved = dual_step(y, dy, min(1.0, _STEP_TO_BOUNDARY * ad))
        if moved is None:
            break
        X = [Xk + min(1.0, _STEP_TO_BOUNDARY * ap) * d for Xk, d in zip(X, dX, strict=True)]
        y, Z, LZ, Zinv = moved
        gap = math.inf  # a bound refers to the y it was computed at
    return _IPMResult(y[:m].copy(), float(y[m]), status, it, gap)


def _round_significant(x: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant decimal digits (``x > 0``)."""
    return float(f"{x:.{digits - 1}e}")


def _centre(op: Any, p: np.ndarray, t: float, mu: float, max_steps: int) -> tuple:
    """Minimise the barrier ``f_μ(y) = -t/μ - Σ_k log det Z_k(y)`` by Newton's method.

    ``f_μ`` is strictly convex (the ``P ⪰ tI`` block makes ``A`` injective) and
    self-concordant, so damped Newton steps from any strictly feasible ``y = (p, t)``
    converge to its unique minimiser, the central point of the margin problem at ``μ``,
    quadratically once the Newton decrement ``λ`` is below 1/4.  Steps stop when ``λ``
    reaches the round-off floor (``< 1e-10``, or no longer halving once below ``1e-6``).
    Returns ``(p, t, λ, steps)``; ``λ`` is ``inf`` when a factorisation failed.
    """
    m = op.m
    eyes = [np.eye(c.shape[0]) for c in op.C]
    b = np.zeros(m + 1)
    b[m] = 1.0
    newton = np.zeros((m + 1, m + 1), order="F")
    y = np.append(p, t)

    def state(y: np.ndarray) -> list[np.ndarray] | None:
        Z = [Ck + Lk - y[m] * Ik for Ck, Lk, Ik in zip(op.C, op.apply(y[:m]), eyes, strict=True)]
        L = [_chol(Zk) for Zk in Z]
        if any(Lk is None for Lk in L):
            return None
        return [
            cho_solve((Lk, True), Ik, check_finite=False) for Lk, Ik in zip(L, eyes, strict=True)
        ]

    Zinv = state(y)
    if Zinv is None:
        return y[:m], float(y[m]), math.inf, 0
    lam, previous = math.inf, math.inf
    for step_no in range(1, max_steps + 1):
        fac = _factor(partial(_newton_matrix, op, newton, Zinv, Zinv))
        if fac is None:
            return y[:m], float(y[m]), math.inf, step_no
        g = -b / mu - _adjoint_t(op, Zinv)
        dy = -cho_solve(fac[0], g, check_finite=False)
        lam = math.sqrt(max(float(-(g @ dy)), 0.0))
        if lam < 1e-10 or (lam < 1e-6 and lam > 0.5 * previous):
            return y[:m], float(y[m]), lam, step_no
        previous = lam
        step = 1.0 if lam < 0.25 else 1.0 / (1.0 + lam)  # damped: stays strictly feasible
        while step > 1e-12:
            moved = state(y + step * dy)
            if moved is not None:
                y, Zinv = y + step * dy, moved
                break
            step *= 0.5
        else:
            return y[:m], float(y[m]), lam, step_no
    return y[:m], float(y[m]), lam, max_steps


# ------------------------------------------------------------- public solvers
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
    """Maximise ``t`` with ``Φ(P) ⪰ tI``, ``P ⪰ tI`` (and ``Q ⪰ tI``): structured interior point.

    Same problem as :func:`lagproof.lmi.maximise_margin` with ``normalisation="joint"`` and
    the block form of Theorem 1's LMI (eq. (10); Φ's joint blocks of size ``2N``), solved by
    the primal-dual path-following method of this module over the ``N(N+1)/2`` entries of
    P.  One iteration assembles the ``N(N+1)/2``-square Newton matrix from ``N × N``
    Kronecker factors per block (``O(N⁴)``) and factors it once (Cholesky); typically
    15-30 iterations.  Every iterate is strictly feasible.

    Parameters
    ----------
    H : (N, N) array_like
        ``H = L + B``.
    gains : Gains
        Diagonal gains of law (3).
    form : {"derived", "printed"}
        Which Φ (see :mod:`lagproof.lmi`).
    lyapunov : {"PH", "HP"} or None
        Also require the Lyapunov matrix (:func:`lagproof.lmi.lyapunov_matrix`) ``⪰ tI``.
    rtol : float
        Relative accuracy of ``t``: "optimal" means ``t* - t ≤ gap_bound ≤ rtol |t|``
        (weak duality with the barrier's dual point, see the module docstring; floating
        point).
    P0 : (N, N) array_like, optional
        Starting P (any symmetric P: ``t`` starts below the smallest eigenvalue).
    max_newton : int
        Iteration budget (status ``"optimal_inaccurate"`` when exhausted; also when the
        gap stalls at round-off level).
    threads : int
        OpenBLAS threads during the solve (:func:`lagproof.lmi.blas_threads`).
    stop_at : float, optional
        Phase-I / feasibility mode: stop as soon as an iterate has ``t >= stop_at``
        (status ``"stopped"``).  Every iterate is strictly feasible for
        ``Φ(P) ≻ tI, P ≻ tI (, Q ≻ tI)``, so such a P is a candidate for an exact
        certificate (:func:`lagproof.certify.certify_feasible`).  Default: no early stop.

    Returns
    -------
    LMIResult
        ``solver = "lagproof-barrier"``, ``extra = {"newton_steps", "gap_bound"}``
        (``newton_steps``: iterations, one factorisation each; ``gap_bound``: the weak
        duality bound on ``t* - t``, ``inf`` when it could not be formed, e.g. after an
        early ``stop_at`` or an exhausted budget).

    Raises
    ------
    ValueError
        Unknown ``form``/``lyapunov``, ``H`` not ``N × N``, ``P0`` not ``N × N``.
    """
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if lyapunov is not None and lyapunov not in LYAPUNOV_FORMS:
        raise ValueError(f"lyapunov must be None or one of {LYAPUNOV_FORMS}, got {lyapunov!r}")
    H = np.asarray(H, dtype=float)
    N = gains.N
    if H.shape != (N, N):
        raise ValueError(f"H must have shape ({N}, {N}) to match the gains, got {H.shape}")
    P_start = np.eye(N) if P0 is None else np.asarray(P0, dtype=float)
    if P_start.shape != (N, N):
        raise ValueError(f"P0 must have shape ({N}, {N}), got {P_start.shape}")
    with blas_threads(threads):
        t_start = time.perf_counter()
        op = _EntryMap(N, _margin_blocks(H, gains, form, lyapunov))
        res = _primal_dual(op, op.from_matrix(P_start), rtol, max_newton, stop_at)
        seconds = time.perf_counter() - t_start
        P = op.to_matrix(res.p)
        return LMIResult(
            status=res.status,
            feasible=bool(res.t > 0),
            t=res.t,
            P=P,
            # Φ is permutation-similar to its joint blocks: no 2nN × 2nN matrix is built
            lambda_min_phi=min(
                float(np.linalg.eigvalsh(B).min()) for B in phi_blocks(P, H, gains, form)
            ),
            lambda_min_P=float(np.linalg.eigvalsh(P).min()),
            lambda_min_Q=None
            if lyapunov is None
            else float(np.linalg.eigvalsh(symmetrise(joint_margin_form(P, H, lyapunov))).min()),
            solver="lagproof-barrier",
            fallback="",
            seconds=seconds,
            structured=True,
            normalisation="joint",
            form=form,
            lyapunov=lyapunov,
            extra={"newton_steps": res.iterations, "gap_bound": res.gap_bound},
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

    The problem of :func:`maximise_margin_barrier` (Theorem 1's LMI, eq. (10), with
    ``P ⪰ tI`` and optionally ``Q ⪰ tI``) restricted to a subspace: ``len(basis) + 1``
    unknowns, solved by the same primal-dual core with a dense ``(m + 1)``-square Newton
    matrix (about 1 s of CPU at N = 128, three basis matrices, mostly ``O(N³)`` block
    products).  The duality gap is driven below ``max(rtol, CENTRAL_SHARE) |t|``; when
    the margin is positive the result is then the barrier's central point at
    ``μ = CENTRAL_SHARE · t / ν`` (as :func:`central_margin_point`), which is unique and
    so the same on every machine, at most ``CENTRAL_SHARE · t*`` below the optimum.

    Parameters
    ----------
    H : (N, N) array_like
        ``H = L + B``.
    gains : Gains
        Diagonal gains of law (3).
    basis : sequence of (N, N) arrays
        The ``X_i`` (symmetrised); the start is the best single ``X_i``.
    form, lyapunov
        As in :func:`maximise_margin_barrier`.
    rtol : float
        Relative duality gap at which to stop (at least ``CENTRAL_SHARE``).
    max_newton : int
        Iteration budget.

    Returns
    -------
    P : (N, N) ndarray
        ``Σ c_i X_i`` at the central point (or at the solver's last ``c``).
    t : float
        Its margin (the minimum eigenvalue over all blocks, in floating point).

    Raises
    ------
    ValueError
        ``H`` not ``N × N``, or ``basis`` empty or not made of ``N × N`` matrices.
    """
    H = np.asarray(H, dtype=float)
    N = gains.N
    if H.shape != (N, N):
        raise ValueError(f"H must have shape ({N}, {N}) to match the gains, got {H.shape}")
    X = [symmetrise(np.asarray(b, dtype=float)) for b in basis]
    if not X or any(b.shape != (N, N) for b in X):
        raise ValueError(f"basis must be a non-empty list of ({N}, {N}) matrices")
    op = _SpanMap(_margin_blocks(H, gains, form, lyapunov), X)

    def margin(c: np.ndarray) -> float:
        mats = [Ck + Lk for Ck, Lk in zip(op.C, op.apply(c), strict=True)]
        return float(min(np.linalg.eigvalsh(M).min() for M in mats))

    c0 = max((np.eye(op.m)[i] for i in range(op.m)), key=margin)
    res = _primal_dual(op, c0, max(rtol, CENTRAL_SHARE), max_newton, None)
    c = res.p
    if res.t > 0:
        # the central point at a fixed mu, not the solver's last iterate: unique, so the
        # candidate (and a certificate made from it) is the same on every BLAS kernel
        nu = sum(C.shape[0] for C in op.C)
        mu = _round_significant(CENTRAL_SHARE * res.t / nu, 2)
        c_mid, _, lam, _ = _centre(op, res.p, res.t, mu, max_newton)
        if lam < 1e-6:
            c = c_mid
    return op.to_matrix(c), margin(c)


#: Default share of the optimal margin given up to reach the central point
#: (:func:`central_margin_point`): μ = share · t* / ν, so t ≥ (1 - share) t* roughly.
CENTRAL_SHARE = 0.01


def central_margin_point(
    H: Any,
    gains: Gains,
    form: str = "derived",
    lyapunov: str | None = "PH",
    share: float = CENTRAL_SHARE,
    P0: np.ndarray | None = None,
    max_newton: int = 400,
    threads: int = 1,
) -> LMIResult:
    """A canonical near-maximum-margin P: the barrier's central point at a fixed μ.

    The maximum-margin P of :func:`maximise_margin_barrier` need not be unique (the
    optimum can be a face), and an interior-point solver stops at a point of it that
    depends on its floating-point path: between two BLAS kernels the P of Example 1 moved
    by ~2e-5, enough to change a certificate's rational P at any decimals.  The minimiser
    of ``f_μ(P, t) = -t/μ - Σ_k log det Z_k(P, t)`` (Theorem 1's blocks, eq. (10), as in
    :func:`maximise_margin_barrier`) is unique for every ``μ > 0`` and well conditioned,
    and Newton's method computes it to round-off from any strictly feasible start.  So:

    1. solve to a relative gap ``share`` (a point near the central path: centring from
       a near-optimal P, close to the boundary, took 40-46 damped steps instead of ~6);
    2. fix ``μ = share · t / ν`` rounded to 2 significant digits (``ν`` = total block
       size), the same number on every machine unless ``t`` lies on a rounding boundary;
    3. Newton-centre to the round-off floor.

    The result's margin is ``t* - t ≤ μ (ν + λ√ν) ≈ share · t*`` below the optimum (weak
    duality, as in the module docstring), and its P agrees between machines to about the
    centring's round-off, far below a certificate's decimals.

    Parameters
    ----------
    H, gains, form, lyapunov, P0, max_newton, threads
        As in :func:`maximise_margin_barrier`.
    share : float
        In ``(0, 0.5]``: the margin given up for uniqueness.

    Returns
    -------
    LMIResult
        ``status = "central"`` (``"optimal_inaccurate"`` if the centring did not reach
        its floor; the phase-1 status when the margin is not positive, where there is no
        margin to give up); ``t`` is the central point's margin;
        ``extra = {"mu", "decrement", "newton_steps", "phase1_t"}``.

    Raises
    ------
    ValueError
        As :func:`maximise_margin_barrier`, or ``share`` outside ``(0, 0.5]``.
    """
    if not (isinstance(share, (int, float)) and 0 < share <= 0.5):
        raise ValueError(f"share must be in (0, 0.5], got {share!r}")
    first = maximise_margin_barrier(
        H, gains, form, lyapunov, rtol=share, P0=P0, max_newton=max_newton, threads=threads
    )
    if first.t is None or not first.t > 0 or first.P is None:
        return first
    H = np.asarray(H, dtype=float)
    with blas_threads(threads):
        t0 = time.perf_counter()
        op = _EntryMap(gains.N, _margin_blocks(H, gains, form, lyapunov))
        nu = sum(c.shape[0] for c in op.C)
        mu = _round_significant(share * first.t / nu, 2)
        p, t, lam, steps = _centre(op, op.from_matrix(first.P), first.t, mu, max_newton)
        P = op.to_matrix(p)
        seconds = first.seconds + time.perf_counter() - t0
    return LMIResult(
        status="central" if lam < 1e-6 else "optimal_inaccurate",
        feasible=bool(t > 0),
        t=t,
        P=P,
        lambda_min_phi=min(
            float(np.linalg.eigvalsh(B).min()) for B in phi_blocks(P, H, gains, form)
        ),
        lambda_min_P=float(np.linalg.eigvalsh(P).min()),
        lambda_min_Q=None
        if lyapunov is None
        else float(np.linalg.eigvalsh(symmetrise(joint_margin_form(P, H, lyapunov))).min()),
        solver="lagproof-barrier",
        fallback="",
        seconds=seconds,
        structured=True,
        normalisation="joint",
        form=form,
        lyapunov=lyapunov,
        extra={
            "mu": mu,
            "decrement": lam,
            "newton_steps": first.extra["newton_steps"] + steps,
            "phase1_t": first.t,
        },
    )
