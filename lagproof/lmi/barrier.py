"""Structured barrier solver for Theorem 1's margin LMI (Sect. 3.1), and its subspace variant."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from lagproof.lmi.gains import Gains
from lagproof.lmi.phi import FORMS, phi, phi_blocks, symmetrise
from lagproof.lmi.sdp import LMIResult
from lagproof.lmi.threads import blas_threads
from lagproof.lmi.threshold import LYAPUNOV_FORMS, lyapunov_matrix

__all__ = ["maximise_margin_barrier", "subspace_margin"]

#: Barrier schedule of :func:`maximise_margin_barrier`: mu is divided by _MU_FACTOR once the
#: Newton decrement² / 2 drops below _CENTER_TOL with a full step (measured on seeded random
#: graphs N = 16, 32 and Example 1: ~50 Newton steps instead of ~75 for (10, 1e-2)).
_MU_FACTOR = 100.0
_CENTER_TOL = 0.5
#: Newton decrement² / 2 required at the final μ before the result is called "optimal".
_FINAL_TOL = 1e-3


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

    P = np.eye(N) if P0 is None else symmetrise(np.asarray(P0, dtype=float))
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
                    gP -= 2 * symmetrise(A.T @ S @ B)
                    hPt -= 2 * symmetrise(A.T @ S2 @ B)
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
    P = symmetrise(P)
    return LMIResult(
        status=status,
        feasible=bool(t > 0),
        t=float(t),
        P=P,
        lambda_min_phi=float(np.linalg.eigvalsh(phi(P, H, gains, form)).min()),
        lambda_min_P=float(np.linalg.eigvalsh(P).min()),
        lambda_min_Q=None
        if lyapunov is None
        else float(np.linalg.eigvalsh(symmetrise(lyapunov_matrix(P, H, lyapunov))).min()),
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
    X = [symmetrise(np.asarray(b, dtype=float)) for b in basis]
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
    P = symmetrise(sum(ci * b for ci, b in zip(c, X, strict=True)))
    return P, margin(c)
