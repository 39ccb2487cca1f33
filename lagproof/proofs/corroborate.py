"""Numerical corroboration of the corrected Lyapunov functions along closed-loop trajectories.

A deliberately small, independent fixed-step RK4 simulation (vectorised over the
agents) of

* law (3) (compact coupling ``(H⊗I)ξ``, or the printed coupling with ``b_i0``
  inside the sum) with the adaptive law ``d f̂/dt = γW`` on system (2), and
* law (14) with adaptation (15) on system (1),

followed by the evaluation of the Lyapunov functions of the proofs along the
trajectory:

* ``V2 = ½ξᵀ(P⊗I)ξ + ½ηᵀη + (1/2γ)f̃ᵀf̃`` (eq. (7)),
* ``V4 = ½ξᵀ(P⊗I)ξ + (c2/2)zᵀMz + (w/2)Θ̃ᵀΓ⁻¹Θ̃`` (eq. (20)) with ``w = c2``
  (corrected) or ``w = 1`` (as printed).

A function is *non-increasing within integration error* when its largest
one-step increase is below the tolerance ``tol`` of :class:`LyapunovTrace`
(see :func:`lyapunov_check`).

The functions here take the closed loop as a parameter (:class:`Law3Setup`,
:class:`Law14Setup`, :func:`corroborate_law3`, :func:`corroborate_law14`); the
set-ups of the paper's Examples 1 and 2 are built outside the library, by
``paper_repro.corroboration``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lagproof.proofs.core import round6 as _r6

__all__ = [
    "GAP_TOL",
    "TOL_FACTOR",
    "BoundGap",
    "Corroboration",
    "Law3Setup",
    "Law14Setup",
    "LyapunovTrace",
    "bound_gaps",
    "corroborate_law3",
    "corroborate_law14",
    "halving_tolerance",
    "lyapunov_check",
    "rk4",
    "simulate_law3",
    "simulate_law14",
]


#: Relative tolerance for ``t_final / h`` being a whole number of steps (float rounding).
_STEP_RTOL = 1e-9


def rk4(
    f: Callable[[float, np.ndarray], np.ndarray], x0: np.ndarray, t_final: float, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Classical fixed-step Runge-Kutta 4 for ``ẋ = f(t, x)`` on ``[0, t_final]``.

    Parameters
    ----------
    f : callable
        Right-hand side on arrays of any shape (the state's shape is kept).
    x0 : ndarray
        Initial state.
    t_final, h : float
        Horizon and step; ``t_final / h`` must be a whole number of steps (to 1e-9
        relative), so that the last sample is at ``t_final``.

    Returns
    -------
    t : ndarray, shape (K + 1,)
    X : ndarray, shape (K + 1, *x0.shape)
    """
    if not (np.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be positive, got {t_final}")
    if not (np.isfinite(h) and 0 < h <= t_final):
        raise ValueError(f"h must be in (0, t_final], got {h}")
    K = round(t_final / h)
    if abs(K * h - t_final) > _STEP_RTOL * t_final:
        raise ValueError(f"t_final / h must be a whole number of steps, got {t_final} / {h}")
    x = np.array(x0, dtype=float)
    X = np.empty((K + 1, *x.shape))
    X[0] = x
    t = np.arange(K + 1) * h
    for k in range(K):
        tk = t[k]
        k1 = f(tk, x)
        k2 = f(tk + h / 2, x + h / 2 * k1)
        k3 = f(tk + h / 2, x + h / 2 * k2)
        k4 = f(tk + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        X[k + 1] = x
    return t, X


def _check_square(name: str, A: np.ndarray, N: int | None = None) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or (N is not None and A.shape[0] != N):
        raise ValueError(f"{name} must be a square {N or ''} matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} has non-finite entries")
    return A


def _check_agents(arm, N: int) -> None:
    """The numeric arm must carry one parameter set per agent of ``H``."""
    K = int(arm.K)
    if K != N:
        raise ValueError(f"arm has {K} agents but H has {N}")


def _check_state(x: np.ndarray, N: int, cols: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape != (N, cols):
        raise ValueError(f"x must have shape ({N}, {cols}), got {x.shape}")
    return x


@dataclass(frozen=True)
class BoundGap:
    """The pointwise bound of (10) along a trajectory (values rounded to 6 digits).

    Attributes
    ----------
    name : str
    min_gap, max_gap : float
        Extremes of ``(−ζᵀΦζ − ηᵀK3ρ(η)) − dV2/dt`` over the sampled states.
    holds : bool
        ``min_gap >= −GAP_TOL``.
    """

    name: str
    min_gap: float
    max_gap: float
    holds: bool


#: Rounding tolerance of the pointwise bound (dV2/dt is exact; |terms| ~ 1e1).
GAP_TOL = 1e-9


def bound_gaps(setup: Law3Setup, t: np.ndarray, X: np.ndarray, *, stride: int = 5):
    """:class:`BoundGap` with the corrected and the printed Φ along ``(t, X)``.

    Parameters
    ----------
    setup : Law3Setup
        The closed loop whose trajectory was simulated.
    t : ndarray, shape (T,)
        Sample times.
    X : ndarray, shape (T, N, 3n)
        States ``[q, q̇, f̂]`` at the times ``t`` (e.g. from :func:`simulate_law3`).
    stride : int
        Evaluate every ``stride``-th sample (``>= 1``).

    Returns
    -------
    tuple of BoundGap
        Two gaps of the bound of eq. (10) (``(−ζᵀΦζ − ηᵀK3ρ(η)) − dV2/dt``): with the
        corrected ``Φ`` (named ``"Φ corrected"``), then with the printed one
        (``"Φ printed"``).

    Raises
    ------
    ValueError
        ``stride < 1``, or the gap is not finite (diverged simulation).
    """
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    out = []
    for corrected in (True, False):
        Phi = setup.phi(corrected=corrected)
        g = np.array([setup.bound_gap(t[k], X[k], Phi) for k in range(0, len(t), stride)])
        if not np.all(np.isfinite(g)):
            raise ValueError("the bound gap has non-finite values (simulation diverged?)")
        name = "Φ corrected" if corrected else "Φ printed"
        out.append(BoundGap(name, _r6(g.min()), _r6(g.max()), bool(g.min() >= -GAP_TOL)))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Law3Setup:
    """Closed loop of law (3) with ``d f̂/dt = γW`` (Theorem 1, corrected).

    Parameters
    ----------
    arm : NumericArm
        Numeric dynamics of the ``N`` agents (``lagproof.models.planar_arm(n).numeric``).
    leader : Leader
        ``signals(t)`` gives ``q0, q̇0, q̈0``.
    H, P : ndarray (N, N)
        ``H = L + B`` and the ``P`` of ``V1``.
    K1, K2, K3, beta : ndarray (N, n)
        Diagonals of the per-agent gains (positive).
    gamma : float
        Adaptation gain (> 0).
    fstar : ndarray (N, n)
        Componentwise disturbance bound ``|f_ik| <= f*_ik``.
    disturbance : callable
        ``t -> f(t)`` of shape (N, n).
    coupling : {"compact", "printed"}
        ``(H⊗I)ξ`` (the proof) or the printed bracket with ``b_i0`` inside the sum.
    robust : {"eq3", "eq12"}
        The ``K3`` term of law (3) (``η∘η∘sgn η``) or of law (12) (``sgn η``).
    """

    arm: object
    leader: object
    H: np.ndarray
    P: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    K3: np.ndarray
    beta: np.ndarray
    gamma: float
    fstar: np.ndarray
    disturbance: Callable[[float], np.ndarray]
    coupling: str = "compact"
    robust: str = "eq3"

    def __post_init__(self) -> None:
        if self.robust not in ("eq3", "eq12"):
            raise ValueError(f"robust must be 'eq3' or 'eq12', got {self.robust!r}")
        H = _check_square("H", self.H)
        N = H.shape[0]
        _check_agents(self.arm, N)
        P = _check_square("P", self.P, N)
        if not np.array_equal(P, P.T):
            raise ValueError("P must be symmetric")
        n = int(self.arm.n)
        for name in ("K1", "K2", "K3", "beta", "fstar"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (N, n):
                raise ValueError(f"{name} must have shape ({N}, {n}), got {v.shape}")
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} has non-finite entries")
            if name != "fstar" and not np.all(v > 0):
                raise ValueError(f"{name} must be positive")
            if name == "fstar" and not np.all(v >= 0):
                raise ValueError("fstar must be nonnegative")
        if not (np.isfinite(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma must be positive and finite, got {self.gamma}")
        if self.coupling not in ("compact", "printed"):
            raise ValueError(f"coupling must be 'compact' or 'printed', got {self.coupling!r}")

    @property
    def N(self) -> int:
        """Number of agents."""
        return int(np.asarray(self.H).shape[0])

    def coupling_error(self, xi: np.ndarray) -> np.ndarray:
        """``(H⊗I)ξ`` or the printed bracket ``Σ_j a_ij[(q_i − q_j) + b_i0(q_i − q0)]``."""
        H = np.asarray(self.H, dtype=float)
        if self.coupling == "compact":
            return H @ xi
        A = -(H - np.diag(np.diag(H)))
        deg = A.sum(axis=1)
        b = np.diag(H) - deg
        L = np.diag(deg) - A
        return L @ xi + (b * deg)[:, None] * xi

    def robust_term(self, eta: np.ndarray) -> np.ndarray:
        """``η∘η∘sgn(η)`` of law (3) or ``sgn(η)`` of law (12)."""
        return eta * np.abs(eta) if self.robust == "eq3" else np.sign(eta)

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        """``ẋ`` for the stacked state ``x = [q, q̇, f̂]`` of shape (N, 3n)."""
        n = int(self.arm.n)
        x = _check_state(x, self.N, 3 * n)
        q, dq, fhat = x[:, :n], x[:, n : 2 * n], x[:, 2 * n :]
        s = self.leader.signals(t)
        xi, dxi = q - s.q0, dq - s.dq0
        eta = (self.K1 + self.K2) * self.coupling_error(xi) + dxi
        M = self.arm.M(q)
        u = np.linalg.solve(M, eta[..., None])[..., 0]
        Cdq = np.einsum("kij,kj->ki", self.arm.C(q, dq), dq)
        G = self.arm.G(q)
        Mv = lambda v: np.einsum("kij,kj->ki", M, v)  # noqa: E731
        tau = (
            Cdq
            + G
            + Mv(np.broadcast_to(s.ddq0, q.shape))
            - Mv(self.beta * eta)
            - Mv(self.K3 * self.robust_term(eta))
            - fhat * np.sign(u)
        )
        f = self.disturbance(t)
        ddq = np.linalg.solve(M, (tau + f - Cdq - G)[..., None])[..., 0]
        dfhat = self.gamma * np.abs(u)
        return np.concatenate([dq, ddq, dfhat], axis=1)

    def phi(self, *, corrected: bool) -> np.ndarray:
        """Φ of Theorem 1 for these gains (agent-major stacking), from :func:`lagproof.lmi.phi`.

        ``corrected`` selects the first term of ``A``: ``(P⊗I)K1(H⊗I)`` (lmi form
        ``"derived"``, thm1-eq10-line3) or the printed ``K1[(PH)⊗I]`` (``"printed"``).
        """
        from lagproof.lmi import Gains, phi

        gains = Gains(self.K1, self.K2, self.beta)
        return phi(self.P, self.H, gains, form="derived" if corrected else "printed")

    def bound_gap(self, t: float, x: np.ndarray, Phi: np.ndarray) -> float:
        """``(−ζᵀΦζ − ηᵀK3 ρ(η)) − dV2/dt`` at one state (eqs. (8)-(10), (13)).

        ``dV2/dt`` is computed exactly from the vector field :meth:`rhs` (no
        integration error); ``ρ(η) = η∘η∘sgn η`` for law (3), ``sgn η`` for law (12).
        The corrected chain (8)-(10) says the gap is ``Wᵀf* − (M⁻¹η)ᵀf >= 0``.
        """
        n = int(self.arm.n)
        dx = self.rhs(t, x)
        s = self.leader.signals(t)
        xi, dxi = x[:, :n] - s.q0, x[:, n : 2 * n] - s.dq0
        ddxi = dx[:, n : 2 * n] - s.ddq0
        Kt = self.K1 + self.K2
        Hxi, Hdxi = self.H @ xi, self.H @ dxi
        eta = Kt * Hxi + dxi
        deta = Kt * Hdxi + ddxi
        ftil = self.fstar - x[:, 2 * n :]
        vdot = (
            np.sum(xi * (self.P @ dxi))
            + np.sum(eta * deta)
            - np.sum(ftil * dx[:, 2 * n :]) / self.gamma
        )
        r = dxi + self.K1 * Hxi
        zeta = np.concatenate([xi.ravel(), r.ravel()])
        bound = -zeta @ Phi @ zeta - np.sum(eta * self.K3 * self.robust_term(eta))
        return float(bound - vdot)

    def V2(self, t: np.ndarray, X: np.ndarray) -> np.ndarray:
        """eq. (7) along a trajectory ``X`` of shape (T, N, 3n) (the proof's ``η``)."""
        n = int(self.arm.n)
        s = self.leader.signals(t)
        q, dq, fhat = X[..., :n], X[..., n : 2 * n], X[..., 2 * n :]
        xi, dxi = q - s.q0[:, None, :], dq - s.dq0[:, None, :]
        Hxi = np.einsum("ij,tjk->tik", self.H, xi)
        eta = (self.K1 + self.K2) * Hxi + dxi
        ftil = self.fstar - fhat
        V1 = 0.5 * np.einsum("tik,ij,tjk->t", xi, self.P, xi)
        return (
            V1 + 0.5 * np.sum(eta**2, axis=(1, 2)) + np.sum(ftil**2, axis=(1, 2)) / (2 * self.gamma)
        )


@dataclass(frozen=True, eq=False)
class Law14Setup:
    """Closed loop of law (14) with adaptation (15) (Theorem 2).

    Parameters
    ----------
    arm : NumericArm
    leader : Leader
    H, P : ndarray (N, N)
    c1, c2 : float
        Gain of ``v*`` and the analysis weight of (20) (``c2`` is not in the law).
    Gamma : float
        ``Γ_i = Gamma * I_d`` (> 0).
    """

    arm: object
    leader: object
    H: np.ndarray
    P: np.ndarray
    c1: float
    c2: float
    Gamma: float

    def __post_init__(self) -> None:
        H = _check_square("H", self.H)
        _check_agents(self.arm, H.shape[0])
        P = _check_square("P", self.P, H.shape[0])
        if not np.array_equal(P, P.T):
            raise ValueError("P must be symmetric")
        for name in ("c1", "c2", "Gamma"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive, got {v}")

    def _signals(self, t, q, dq):
        s = self.leader.signals(t)
        xi, dxi = q - s.q0, dq - s.dq0
        vstar = s.dq0 - self.c1 * (self.H @ xi)
        dvstar = s.ddq0 - self.c1 * (self.H @ dxi)
        return xi, vstar, dvstar

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        """``ẋ`` for the stacked state ``x = [q, q̇, Θ̂]`` of shape (N, 2n + d)."""
        n = int(self.arm.n)
        x = _check_state(x, int(np.asarray(self.H).shape[0]), 2 * n + int(self.arm.d))
        q, dq, th_hat = x[:, :n], x[:, n : 2 * n], x[:, 2 * n :]
        _, vstar, dvstar = self._signals(t, q, dq)
        z = dq - vstar
        Y = self.arm.Y(q, dq, vstar, dvstar)
        tau = np.einsum("kij,kj->ki", Y, th_hat) - z
        ddq = self.arm.forward(q, dq, tau)
        dth_hat = -self.Gamma * np.einsum("kij,ki->kj", Y, z)
        return np.concatenate([dq, ddq, dth_hat], axis=1)

    def V4(self, t: np.ndarray, X: np.ndarray, *, corrected: bool) -> np.ndarray:
        """eq. (20) along ``X`` (T, N, 2n + d); ``corrected`` weights Θ̃ by ``c2``."""
        n = int(self.arm.n)
        out = np.empty(len(t))
        w = self.c2 if corrected else 1.0
        for k, tk in enumerate(t):
            q, dq, th_hat = X[k, :, :n], X[k, :, n : 2 * n], X[k, :, 2 * n :]
            xi, vstar, _ = self._signals(tk, q, dq)
            z = dq - vstar
            M = self.arm.M(q)
            tt = self.arm.theta - th_hat
            out[k] = (
                0.5 * np.einsum("ik,ij,jk->", xi, self.P, xi)
                + self.c2 / 2 * np.einsum("ki,kij,kj->", z, M, z)
                + w / 2 * np.sum(tt**2) / self.Gamma
            )
        return out


@dataclass(frozen=True)
class LyapunovTrace:
    """A Lyapunov function evaluated along a trajectory, with the monotonicity verdict.

    Attributes
    ----------
    name : str
    V0, V_end : float
        First and last value (rounded, 6 significant digits).
    max_increase : float
        Largest one-step increase ``max_k (V_{k+1} − V_k)`` (rounded).
    tol : float
        Tolerance for "non-increasing within integration error".
    nonincreasing : bool
        ``max_increase <= tol``.
    """

    name: str
    V0: float
    V_end: float
    max_increase: float
    tol: float
    nonincreasing: bool


def lyapunov_check(name: str, V: np.ndarray, tol: float) -> LyapunovTrace:
    """Decide whether ``V`` (sampled on the RK4 grid) is non-increasing within ``tol``.

    Parameters
    ----------
    name : str
        Label of the function (stored in the result, used in error messages).
    V : ndarray, shape (T,)
        The Lyapunov function on the RK4 grid (``T >= 2``, finite).
    tol : float
        Absolute tolerance on one-step increases (> 0).

    Returns
    -------
    LyapunovTrace
        First and last value, largest one-step increase, ``tol`` and the verdict
        ``nonincreasing``.

    Raises
    ------
    ValueError
        ``V`` not 1-D with two samples or not finite, or ``tol <= 0``.
    """
    V = np.asarray(V, dtype=float)
    if V.ndim != 1 or V.size < 2:
        raise ValueError(f"V must be a 1-D array with at least two samples, got shape {V.shape}")
    if not np.all(np.isfinite(V)):
        raise ValueError(f"{name}: V has non-finite values (simulation diverged?)")
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    inc = float(np.max(np.diff(V)))
    return LyapunovTrace(name, _r6(V[0]), _r6(V[-1]), _r6(inc), _r6(tol), bool(inc <= tol))


def simulate_law3(setup: Law3Setup, x0: np.ndarray, t_final: float, h: float):
    """RK4 trajectory of law (3); returns ``(t, X, V2)``.

    Parameters
    ----------
    setup : Law3Setup
        The closed loop of law (3) (or (12)) with ``d f̂/dt = γW``.
    x0 : ndarray, shape (N, 3n)
        Initial state ``[q, q̇, f̂]``.
    t_final, h : float
        Horizon and RK4 step (``t_final / h`` a whole number, see :func:`rk4`).

    Returns
    -------
    t : ndarray, shape (K + 1,)
        Sample times.
    X : ndarray, shape (K + 1, N, 3n)
        States.
    V2 : ndarray, shape (K + 1,)
        ``V2`` of eq. (7) along the trajectory (:meth:`Law3Setup.V2`).
    """
    t, X = rk4(setup.rhs, x0, t_final, h)
    return t, X, setup.V2(t, X)


def simulate_law14(setup: Law14Setup, x0: np.ndarray, t_final: float, h: float):
    """RK4 trajectory of law (14)+(15); returns ``(t, X, V4_corrected, V4_printed)``.

    Parameters
    ----------
    setup : Law14Setup
        The closed loop of law (14) with adaptation (15).
    x0 : ndarray, shape (N, 2n + d)
        Initial state ``[q, q̇, Θ̂]``.
    t_final, h : float
        Horizon and RK4 step (``t_final / h`` a whole number, see :func:`rk4`).

    Returns
    -------
    t : ndarray, shape (K + 1,)
        Sample times.
    X : ndarray, shape (K + 1, N, 2n + d)
        States.
    V4_corrected, V4_printed : ndarray, shape (K + 1,)
        ``V4`` of eq. (20) with the ``Θ̃`` term weighted by ``c2`` (corrected) and by 1
        (as printed).
    """
    t, X = rk4(setup.rhs, x0, t_final, h)
    return t, X, setup.V4(t, X, corrected=True), setup.V4(t, X, corrected=False)


#: Safety factor between the step-halving estimate of the per-step integration error and
#: the tolerance on one-step increases (the estimate is a global difference spread evenly
#: over the steps; a factor 10 covers its unevenness without masking real increases,
#: which are orders of magnitude larger, see the tests).
TOL_FACTOR = 10.0
#: Floor of the tolerance (roundoff of V itself, |V| ~ 1e2).
TOL_FLOOR = 1e-10


def halving_tolerance(V_h: np.ndarray, V_h2: np.ndarray) -> float:
    """Tolerance from step halving: ``TOL_FACTOR * max_k |V_h − V_{h/2}| / K + TOL_FLOOR``.

    Parameters
    ----------
    V_h : ndarray (K + 1,)
        Lyapunov function on the grid of step ``h``.
    V_h2 : ndarray (2K + 1,)
        The same on the grid of step ``h/2``.

    Returns
    -------
    float
        The absolute tolerance on one-step increases for :func:`lyapunov_check`.

    Raises
    ------
    ValueError
        ``V_h2`` is not sampled on the halved grid of ``V_h``.
    """
    V_h, V_h2 = np.asarray(V_h, float), np.asarray(V_h2, float)
    if V_h2.shape[0] != 2 * (V_h.shape[0] - 1) + 1:
        raise ValueError("V_h2 must be sampled on the halved grid of V_h")
    K = V_h.shape[0] - 1
    return float(TOL_FACTOR * np.max(np.abs(V_h - V_h2[::2])) / K + TOL_FLOOR)


@dataclass(frozen=True)
class Corroboration:
    """Lyapunov traces of one simulated example (values rounded to 6 significant digits).

    Attributes
    ----------
    example : str
    law : str
    t_final, h : float
    traces : tuple of LyapunovTrace
    final_errors : tuple of float
        ``‖q_i(t_final) − q0(t_final)‖`` per agent.
    initial_errors : tuple of float
    gaps : tuple of BoundGap
        The pointwise bound of (10) with the corrected and the printed Φ (law (3)
        with the compact coupling only: for the printed coupling the proof's bound
        is about a different closed loop).
    """

    example: str
    law: str
    t_final: float
    h: float
    traces: tuple[LyapunovTrace, ...]
    final_errors: tuple[float, ...]
    initial_errors: tuple[float, ...]
    gaps: tuple[BoundGap, ...] = ()

    def trace(self, name: str) -> LyapunovTrace:
        """The trace called ``name``."""
        for tr in self.traces:
            if tr.name == name:
                return tr
        raise ValueError(f"no trace {name!r}; have {[t.name for t in self.traces]}")


def _errors(setup, t, X) -> tuple[tuple[float, ...], tuple[float, ...]]:
    n = int(setup.arm.n)
    s = setup.leader.signals(t[[0, -1]])
    e = [np.linalg.norm(X[k, :, :n] - s.q0[j], axis=1) for j, k in enumerate((0, -1))]
    return tuple(_r6(v) for v in e[0]), tuple(_r6(v) for v in e[1])


def corroborate_law3(
    setup: Law3Setup, x0: np.ndarray, t_final: float, h: float, *, example: str = ""
) -> Corroboration:
    """V2 of eq. (7) along law (3) (or (12)) for one closed loop, with the bound of (10).

    Parameters
    ----------
    setup : Law3Setup
        The closed loop (its ``coupling`` and ``robust`` name the law).
    x0 : ndarray (N, 3n)
        Initial state ``[q, q̇, f̂]``.
    t_final, h : float
        Horizon and RK4 step; the tolerance comes from a second run at ``h/2``
        (:func:`halving_tolerance`).
    example : str
        Label stored in the result.

    Returns
    -------
    Corroboration
        One trace ``"V2"``; the pointwise bound gaps (:func:`bound_gaps`) for the
        compact coupling only.
    """
    t, X, V = simulate_law3(setup, x0, t_final, h)
    _, _, V2 = simulate_law3(setup, x0, t_final, h / 2)
    tr = lyapunov_check("V2", V, halving_tolerance(V, V2))
    e0, e1 = _errors(setup, t, X)
    law = "law (3)" if setup.robust == "eq3" else "law (12)"
    gaps = bound_gaps(setup, t, X) if setup.coupling == "compact" else ()
    return Corroboration(
        example,
        f"{law}, {setup.coupling} coupling, dfhat/dt = gamma W",
        t_final,
        h,
        (tr,),
        e1,
        e0,
        gaps,
    )


def corroborate_law14(
    setup: Law14Setup, x0: np.ndarray, t_final: float, h: float, *, example: str = ""
) -> Corroboration:
    """V4 of eq. (20), corrected (Θ̃ weighted by c2) and as printed, along law (14)+(15).

    Parameters
    ----------
    setup : Law14Setup
    x0 : ndarray (N, 2n + d)
        Initial state ``[q, q̇, Θ̂]``.
    t_final, h : float
        Horizon and RK4 step (tolerance from a second run at ``h/2``).
    example : str
        Label stored in the result.

    Returns
    -------
    Corroboration
        Traces ``"V4 corrected"`` and ``"V4 printed"``.
    """
    t, X, Vc, Vp = simulate_law14(setup, x0, t_final, h)
    _, _, Vc2, Vp2 = simulate_law14(setup, x0, t_final, h / 2)
    traces = (
        lyapunov_check("V4 corrected", Vc, halving_tolerance(Vc, Vc2)),
        lyapunov_check("V4 printed", Vp, halving_tolerance(Vp, Vp2)),
    )
    e0, e1 = _errors(setup, t, X)
    return Corroboration(example, "law (14) + (15)", t_final, h, traces, e1, e0)
