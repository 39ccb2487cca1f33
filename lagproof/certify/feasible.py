"""Fast exact certificate of *feasibility* of Theorem 1's LMI (no margin optimisation)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from flint import fmpq_mat

from lagproof.certify.certificate import (
    Certificate,
    CertificationResult,
    certify,
    check_certificate,
)
from lagproof.certify.exact import P_DECIMALS, ExactProblem, exact_phi_blocks
from lagproof.certify.pd import Refutation, lift_refutation, quadratic_form, refute
from lagproof.lmi import (
    Gains,
    blas_threads,
    central_margin_point,
    maximise_margin_barrier,
    riccati_candidates,
)

__all__ = [
    "BARRIER_MAX_N",
    "FEASIBILITY_ROUTES",
    "FeasibilityAttempt",
    "FeasibilityResult",
    "certify_feasible",
]

#: Routes of :func:`certify_feasible`, tried in this order.
FEASIBILITY_ROUTES = ("riccati", "barrier")
#: Largest N for which :func:`certify_feasible` runs the barrier fallback by default
#: (one interior-point iteration factors an N(N+1)/2-square dense system, O(N⁶/48):
#: measured ~0.2 s of CPU at N = 64 but ~6 s and 1.7 GB resident at N = 128).
BARRIER_MAX_N = 64


@dataclass(frozen=True)
class FeasibilityAttempt:
    """One candidate P tried by :func:`certify_feasible`.

    Attributes
    ----------
    route : str
        ``"riccati(joint j, delta=...)"``, ``"barrier(stop)"`` or ``"barrier(optimal)"``.
    float_margin : float
        Float ``min(λ_min Φ, λ_min P, λ_min Q)`` at the candidate (before rounding).
    proven : bool
        The exact certificate succeeded for this candidate.
    solve_seconds, certify_seconds : float
        Wall time to produce the candidate and to attempt its certificate (volatile).
    message : str
        The certifier's message (or why it was not attempted).
    """

    route: str
    float_margin: float
    proven: bool
    solve_seconds: float
    certify_seconds: float
    message: str


@dataclass(frozen=True, eq=False)
class FeasibilityResult:
    """Outcome of :func:`certify_feasible`; only ``status == "proven"`` is a proof of feasibility.

    Attributes
    ----------
    status : {"proven", "infeasible", "unknown"}
        ``"proven"``: ``certificate`` proves Φ(P) ≻ 0, P ≻ 0 (and Q ≻ 0) exactly.
        ``"infeasible"``: an exact refutation valid for *every* P (Φ's P-independent
        ``(r, r)`` block is not positive definite).  ``"unknown"``: neither; see
        ``solver_margin`` for float evidence.
    certificate : Certificate or None
    P : (N, N) ndarray or None
        The float P that was certified (or the last candidate tried).
    route : str or None
        The route whose candidate was certified.
    attempts : tuple of FeasibilityAttempt
    refutations : tuple of Refutation
        For ``"infeasible"``: the P-independent witness; for ``"unknown"``: exact
        refutations of the last candidate P only.
    solver_margin : float or None
        Float maximum margin from the barrier solve when it ran to optimality (``<= 0``
        is float evidence of infeasibility, not a proof).
    seconds : dict
        ``{"candidates", "barrier", "certify", "check", "total"}`` wall times (volatile).
    checked : bool or None
        Result of :func:`check_certificate` when ``recheck=True``.
    """

    status: str
    certificate: Certificate | None
    P: np.ndarray | None
    route: str | None
    attempts: tuple[FeasibilityAttempt, ...]
    refutations: tuple[Refutation, ...]
    solver_margin: float | None
    seconds: dict
    checked: bool | None = None

    @property
    def proven(self) -> bool:
        """An exact certificate of feasibility was found."""
        return self.status == "proven"

    @property
    def message(self) -> str:
        """One-line verdict."""
        if self.status == "proven":
            c = self.certificate
            return f"proven via {self.route}: lambda_min(Phi) > {float(c.margin_lower_bound):.6g}"
        if self.status == "infeasible":
            return "infeasible for every P (exact): " + ", ".join(r.which for r in self.refutations)
        ev = (
            ""
            if self.solver_margin is None
            else f"; float max margin t = {self.solver_margin:.6g}"
            + (" <= 0 (float evidence of infeasibility)" if self.solver_margin <= 0 else "")
        )
        return f"unknown: no candidate P could be certified ({len(self.attempts)} tried){ev}"


def _rounding_slack(H: np.ndarray, gains: Gains, decimals: int) -> float:
    """Upper bound on how much rounding P to ``decimals`` places can move any λ_min.

    ``|ΔP_ij| ≤ 10^-d / 2`` so ``||ΔP||₂ ≤ N 10^-d / 2``; Φ^(j) moves by at most
    ``||ΔP||₂ (||K_j H||₂ + 1)`` and ``Q`` by ``2 ||ΔP||₂ ||H||₂``.
    """
    N = gains.N
    nH = float(np.linalg.norm(H, 2))
    nKH = max(float(np.linalg.norm(np.diag(gains.K1[:, j]) @ H, 2)) for j in range(gains.n))
    return N * 10.0**-decimals / 2 * (1 + max(nKH + 1, 2 * nH))


def _p_independent_refutation(problem: ExactProblem) -> Refutation | None:
    """A ζ = [0; v] with vᵀ F22 v ≤ 0 for a joint block, refuting Φ(P) ≻ 0 for every P.

    Φ^(j)(P)'s ``(r, r)`` block ``sym(β - (K1+K2)H)`` does not involve P, so if it is not
    positive definite no P exists; the lifted ζ has a zero ξ-part.
    """
    N = problem.N
    zero = tuple(tuple(Fraction(0) for _ in range(N)) for _ in range(N))
    for j, B in enumerate(exact_phi_blocks(problem, zero)):
        rows = B.tolist()
        F22 = fmpq_mat([r[N:] for r in rows[N:]])
        r = refute(F22, "F22")
        if r is not None:
            z = (Fraction(0),) * N + r.zeta
            lifted = lift_refutation(Refutation(z, quadratic_form(B, z), "Phi"), j, N, problem.n)
            return Refutation(lifted.zeta, lifted.value, f"{lifted.which}, for every P")
    return None


def certify_feasible(
    problem: ExactProblem,
    routes: Sequence[str] = FEASIBILITY_ROUTES,
    decimals: int = P_DECIMALS,
    barrier_max_N: int = BARRIER_MAX_N,
    recheck: bool = False,
    threads: int = 1,
) -> FeasibilityResult:
    """Exact certificate of *feasibility* of Theorem 1's LMI, fast (no margin optimisation).

    Feasibility, not the best margin: any P that the exact certifier accepts decides the
    question, so cheap candidates are tried first and the certificate -- never a float
    status -- decides.

    1. ``"riccati"``: the per-joint Riccati candidates of
       :func:`lagproof.lmi.riccati_candidates` (a few CAREs, no SDP), best float margin
       first; each with a positive float margin is rounded to ``decimals`` places and
       passed to :func:`certify`.
    2. ``"barrier"`` (``N <= barrier_max_N``): :func:`lagproof.lmi.maximise_margin_barrier`
       in phase-I mode, stopped as soon as ``t`` exceeds the rounding slack
       (:func:`_rounding_slack`), warm-started from the best Riccati candidate; if that P
       fails, the barrier is run to the optimum and the central point near it
       (:func:`lagproof.lmi.central_margin_point`, unique, so machine-independent) is
       certified.

    When nothing is proven, an exact P-independent refutation is sought (the ``(r, r)``
    block of Φ does not depend on P); otherwise the status is ``"unknown"``.

    Parameters
    ----------
    problem : ExactProblem
    routes : sequence of {"riccati", "barrier"}
    decimals : int
        Rounding of P before the exact proof.
    barrier_max_N : int
        Skip the barrier route above this N.
    recheck : bool
        Also re-verify the certificate with :func:`check_certificate` (timed).
    threads : int
        OpenBLAS threads during the whole route (:func:`lagproof.lmi.blas_threads`; on the
        shared 2-core machine one thread was ~10x faster for the N = 64 CAREs).

    Returns
    -------
    FeasibilityResult
    """
    bad = [r for r in routes if r not in FEASIBILITY_ROUTES]
    if bad or not routes:
        raise ValueError(f"routes must be a non-empty subset of {FEASIBILITY_ROUTES}, got {routes}")
    if isinstance(decimals, bool) or not isinstance(decimals, int) or not 1 <= decimals <= 30:
        raise ValueError(f"decimals must be an integer in 1..30, got {decimals!r}")
    with blas_threads(threads):
        t_all = time.perf_counter()
        H, gains = problem.H_float(), problem.gains()
        form, lyap = problem.form, problem.lyapunov
        secs = {"candidates": 0.0, "barrier": 0.0, "certify": 0.0, "check": 0.0}
        attempts: list[FeasibilityAttempt] = []
        last: tuple[np.ndarray, CertificationResult] | None = None

        def attempt(route: str, P: np.ndarray, margin: float, solve_s: float, d: int) -> bool:
            nonlocal last
            t0 = time.perf_counter()
            out = certify(problem, P, decimals=d)
            dt = time.perf_counter() - t0
            secs["certify"] += dt
            attempts.append(FeasibilityAttempt(route, margin, out.proven, solve_s, dt, out.message))
            last = (P, out)
            return out.proven

        def done(route: str) -> FeasibilityResult:
            P, out = last
            checked = None
            if recheck:
                t0 = time.perf_counter()
                checked = check_certificate(out.certificate).valid
                secs["check"] = time.perf_counter() - t0
            secs["total"] = time.perf_counter() - t_all
            if checked is False:  # never happens unless certify and the re-check disagree
                return FeasibilityResult(
                    "unknown", None, P, None, tuple(attempts), (), None, secs, checked
                )
            return FeasibilityResult(
                "proven", out.certificate, P, route, tuple(attempts), (), None, secs, checked
            )

        def fine_enough(margin: float) -> int | None:
            """Decimals (``>= decimals``) at which rounding cannot destroy a float margin."""
            ok = (d for d in range(decimals, 16) if _rounding_slack(H, gains, d) <= margin / 2)
            return next(ok, None)

        slack = _rounding_slack(H, gains, decimals)
        warm = None
        if "riccati" in routes:
            t0 = time.perf_counter()
            for label, P, margin in riccati_candidates(H, gains, form, lyap):
                secs["candidates"] += time.perf_counter() - t0
                if warm is None or margin > warm[1]:
                    warm = (P, margin)
                d = fine_enough(margin)
                if d is not None and attempt(label, P, margin, secs["candidates"], d):
                    return done(label)
                t0 = time.perf_counter()
            secs["candidates"] += time.perf_counter() - t0
            warm = None if warm is None else warm[0]
        solver_margin = None
        if "barrier" in routes and barrier_max_N >= problem.N:
            t0 = time.perf_counter()
            res = maximise_margin_barrier(H, gains, form, lyap, P0=warm, stop_at=2 * slack)
            secs["barrier"] += time.perf_counter() - t0
            if res.status == "stopped" and attempt(
                "barrier(stop)", res.P, res.t, res.seconds, decimals
            ):
                return done("barrier(stop)")
            if res.status == "stopped":  # rounding was not enough: go to the optimum
                t0 = time.perf_counter()
                res = maximise_margin_barrier(H, gains, form, lyap, P0=res.P)
                if res.t is not None and res.t > 0:
                    # its central point: unique, so the same certificate on every machine
                    cen = central_margin_point(H, gains, form, lyap, P0=res.P)
                    res = cen if cen.status == "central" else res
                secs["barrier"] += time.perf_counter() - t0
            solver_margin = res.t
            d = None if res.t is None else fine_enough(res.t)
            if d is not None and attempt("barrier(optimal)", res.P, res.t, res.seconds, d):
                return done("barrier(optimal)")
            if last is None or (res.t is not None and res.t <= 0):
                # nothing certifiable: record the exact refutations of the solver's best P
                attempt("barrier(optimal)", res.P, res.t, res.seconds, decimals)
        refs: tuple[Refutation, ...] = ()
        status = "unknown"
        every = _p_independent_refutation(problem)
        if every is not None:
            status, refs = "infeasible", (every,)
        elif last is not None:
            refs = last[1].refutations
        secs["total"] = time.perf_counter() - t_all
        return FeasibilityResult(
            status,
            None,
            None if last is None else last[0],
            None,
            tuple(attempts),
            refs,
            solver_margin,
            secs,
        )
