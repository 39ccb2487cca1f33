"""Theorem 1's margin LMI and Theorem 2's threshold SDP solved with cvxpy (Clarabel, SCS).

Float evidence only: a solver status never proves anything (see :mod:`lagproof.certify`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lagproof.lmi.gains import Gains
from lagproof.lmi.phimatrix import FORMS, phi, phi_blocks, symmetrise
from lagproof.lmi.threshold import (
    LYAPUNOV_FORMS,
    ThresholdResult,
    joint_margin_form,
    theorem2_threshold,
)

__all__ = [
    "NORMALISATIONS",
    "LMIResult",
    "MarginComparison",
    "compare_structured_full",
    "maximise_margin",
    "minimise_threshold",
]

#: Normalisations of P for the margin problem (see :func:`maximise_margin`).
NORMALISATIONS = ("joint", "trace", "unit")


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
    normalisation : str
        How the scale of P was fixed (one of :data:`NORMALISATIONS`, or a description
        such as ``"lambda_max(P) = 1.0"`` for :func:`minimise_threshold`).
    form : str
        Which Φ was used (``"derived"``/``"printed"``), or ``"theorem2"`` for the
        threshold SDP.
    lyapunov : str or None
        The Lyapunov form (``"PH"``/``"HP"``) also required positive, or None.
    extra : dict
        Free-form additional diagnostics (empty by default).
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
    solver_opts : dict, optional
        Per-solver keyword options (``{"CLARABEL": {...}, "SCS": {...}}``) replacing the
        tight default tolerances for the solvers named.

    Returns
    -------
    LMIResult
        Status, optimal margin ``t``, the returned P and the float smallest eigenvalues of
        Φ(P) (eq. (10)), P and Q at it (float evidence only).

    Raises
    ------
    ValueError
        Unknown ``form``, ``normalisation`` or ``lyapunov``, or ``H`` not ``(N, N)``.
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
            lin = cp.bmat([[symmetrise(first), -P / 2], [-P / 2, np.zeros((N, N))]])
            cons.append(symmetrise(F0 + lin) >> t * np.eye(2 * N))
    else:
        F0 = phi(zero, H, gains, form)
        In = np.eye(n)
        Pn = cp.kron(P, In)
        K1 = gains.matrix("K1")
        Hn = np.kron(H, In)
        first = Pn @ (K1 @ Hn) if form == "derived" else K1 @ Pn @ Hn
        Z = np.zeros((n * N, n * N))
        lin = cp.bmat([[symmetrise(first), -Pn / 2], [-Pn / 2, Z]])
        cons.append(symmetrise(F0 + lin) >> t * np.eye(2 * n * N))
    if normalisation == "joint":
        cons.append(P >> t * np.eye(N))
    elif normalisation == "trace":
        cons += [cp.trace(P) == N, P >> 0]
    else:
        cons.append(P >> np.eye(N))
    if lyapunov is not None:
        Q = P @ H + H.T @ P if lyapunov == "PH" else H @ P + P @ H.T
        cons.append(symmetrise(Q) >> (t if normalisation == "joint" else 0) * np.eye(N))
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
    Pv = None if P.value is None else symmetrise(np.asarray(P.value))
    lam = (None, None, None)
    if Pv is not None:
        lam = (
            float(np.linalg.eigvalsh(phi(Pv, H, gains, form)).min()),
            float(np.linalg.eigvalsh(Pv).min()),
            None
            if lyapunov is None
            else float(np.linalg.eigvalsh(symmetrise(joint_margin_form(Pv, H, lyapunov))).min()),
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

    Parameters
    ----------
    H : (N, N) array_like
        The graph matrix ``H = L + B``.
    epsilon : float
        The positive constant ``ε`` of Theorem 2 (eq. (21)).
    scale : float
        The fixed largest eigenvalue ``λ_N(P) = scale`` (positive).
    which : {"PH", "HP"}
        The Lyapunov matrix ``Q`` (eq. (19); see :func:`lyapunov_matrix`).
    solvers : sequence of str
        cvxpy solvers tried in order.

    Returns
    -------
    threshold : ThresholdResult
        Theorem 2's bound (eq. (21)) evaluated at the optimal P.
    lmi : LMIResult
        The SDP outcome (``t`` is the optimal ``λ_1(Q)``, ``P`` the minimiser).

    Raises
    ------
    ValueError
        Unknown ``which``, non-positive ``scale``, or no solver returned a P.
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
    cons = [symmetrise(Q) >> t * np.eye(N), P >> 0, P << scale * np.eye(N)]
    prob = cp.Problem(cp.Maximize(t), cons)
    t0 = time.perf_counter()
    status, solver, note = _solve(prob, solvers, {"SCS": {"eps": 1e-9}})
    seconds = time.perf_counter() - t0
    if P.value is None:
        raise ValueError(f"minimise_threshold: solver status {status} ({note})")
    Pv = symmetrise(np.asarray(P.value))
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

    Attributes
    ----------
    N, n : int
        Number of agents and of joints.
    t_full, t_structured : float or None
        Optimal margins of the full LMI and of the block form (None if not solved).
    rel_diff : float or None
        ``|t_full - t_structured| / |t_full|`` (None when either is missing or
        ``t_full == 0``).
    seconds_full : float or None
        Wall time of the full solve (None when it was skipped).
    seconds_structured : float
        Wall time of the block solve.
    solver : str
        The solver used for the block form.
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
    """Solve Theorem 1's margin problem both ways (:func:`maximise_margin`) and compare.

    Parameters
    ----------
    H : (N, N) array_like
        The graph matrix ``H = L + B``.
    gains : Gains
        Diagonal gains of law (3).
    lyapunov : {"PH", "HP"} or None
        Also require the Lyapunov matrix positive (see :func:`maximise_margin`).
    form : {"derived", "printed"}
        Which Φ (eq. (10)).
    full : bool
        Also solve the full ``2nN`` LMI (False: block form only, ``t_full`` is None).
    solvers : sequence of str
        cvxpy solvers tried in order.

    Returns
    -------
    MarginComparison
        Both margins, their relative difference and the wall times ("joint"
        normalisation).
    """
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
