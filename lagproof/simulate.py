"""Closed-loop simulation of N nonidentical manipulators under a distributed law.

:func:`simulate` integrates the plant of eq. (2), ``M_i q̈_i + C_i q̇_i + G_i = τ_i + f_i``
(eq. (1) when ``f = 0``), closed by a law, for all agents at once: the right-hand side
is vectorised over agents (no per-agent Python loop).  Two integration modes:

``"adaptive"``
    ``scipy.integrate.solve_ivp`` with stated ``method``, ``rtol`` and ``atol``
    on the full closed loop (plant + estimator).  For smooth laws (eq. (14)+(15)).
``"sampled"``
    Sampled-data control with zero-order hold, as on a digital controller: at
    every sampling instant ``t_k = t0 + k h`` the law is evaluated once, ``τ_k``
    is held on ``[t_k, t_k + h)``, the estimator is advanced by the controller's
    own forward-Euler step ``x̂_{k+1} = x̂_k + h dx̂/dt``, and the plant (with the
    continuous disturbance ``f(t)``) is integrated by classical RK4 with
    ``substeps`` steps per sample (smooth between samples, so RK4 is accurate:
    local error ``O((h/substeps)^5)``).  This is how the discontinuous
    ``sgn``-laws (3), (11), (12) behave in practice; an adaptive solver would
    grind to a halt on their sliding motion.  Agents may sample at different
    integer multiples of ``h`` (``hold``), and the applied torque can be kept at
    every sample over a final window (``fine_window``) for chattering measurements.

Independent set-ups can be run as one network (:meth:`Network.stack`, split with
:meth:`SimulationResult.select_agents`): the per-sample cost is dominated by
Python overhead, so a batch of a dozen 4-agent networks costs about one run.

A state that becomes non-finite or exceeds ``state_bound`` stops the run with
:class:`SimulationDiverged`, naming the time and the agent.

:func:`simulate` validates its keyword arguments into a frozen
:class:`AdaptiveSettings` or :class:`SampledSettings` (everything that shapes the
trajectory; :func:`simulation_settings`) and a :class:`SimulationBudget`
(``max_evals`` plant evaluations, default :data:`DEFAULT_MAX_EVALS`, and an
optional ``max_wall_time``); a run over budget stops with
:class:`SimulationBudgetExceeded` saying how far it got.  A setting given as a
string or ``None`` raises ``TypeError`` naming it.  Runs are cached by
:mod:`lagproof.cache`.

This module holds :func:`simulate`, its result :class:`SimulationResult` and the two
integrators.  The network model (plant, graph, disturbance, initial state) is
:mod:`lagproof.network`; the settings, budget, failures and ``DEFAULT_*`` constants are
:mod:`lagproof.simsettings`; both are re-exported here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from contextvars import ContextVar
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
from scipy.integrate import solve_ivp

from lagproof.controllers import ControlLaw, GraphArrays, solve_batched
from lagproof.leaders import Leader, LeaderSignals
from lagproof.network import Disturbance as Disturbance
from lagproof.network import FastPlant, InitialState, Network, SinusoidDisturbance
from lagproof.provenance import record
from lagproof.simsettings import (
    _RECORD_EVERY,
    _SUBSTEPS,
    DEFAULT_ATOL,
    DEFAULT_MAX_EVALS,
    DEFAULT_OUTPUT_DT,
    DEFAULT_RTOL,
    DEFAULT_SAMPLE_PERIOD,
    DEFAULT_STATE_BOUND,
    AdaptiveSettings,
    SampledSettings,
    SimulationBudget,
    SimulationBudgetExceeded,
    SimulationDiverged,
    SimulationFailed,
    _check_state,
    _Meter,
    simulation_settings,
)

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_MAX_EVALS",
    "DEFAULT_OUTPUT_DT",
    "DEFAULT_RTOL",
    "DEFAULT_SAMPLE_PERIOD",
    "DEFAULT_STATE_BOUND",
    "AdaptiveSettings",
    "FastPlant",
    "InitialState",
    "Network",
    "SampledSettings",
    "SimulationBudget",
    "SimulationBudgetExceeded",
    "SimulationDiverged",
    "SimulationFailed",
    "SimulationResult",
    "SinusoidDisturbance",
    "simulate",
    "simulation_settings",
    "with_provenance",
]

#: Set by :meth:`lagproof.cache.SimulationCache.active`: a callable that serves
#: :func:`simulate` calls (with the same arguments) instead of integrating directly.
_SIMULATE_HOOK: ContextVar[Callable[..., SimulationResult] | None] = ContextVar(
    "lagproof_simulate_hook", default=None
)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A closed-loop trajectory with everything needed to judge it.

    Attributes
    ----------
    t : ndarray (T,)
    q, dq, tau : ndarray (T, N, n)
        ``tau`` is the applied torque (the held value in sampled mode).
    estimates : ndarray (T, N, p)
    q0, dq0, ddq0 : ndarray (T, n)
        Leader signals.
    mode : str
        ``"adaptive"`` or ``"sampled"``.
    law : str
        Equation of the law.
    estimate_name : str
    method : str
        Integrator (``solve_ivp`` method, or ``"ZOH+RK4"``).
    rtol, atol : float or None
        Adaptive mode tolerances.
    sample_period : float or None
    substeps : int or None
    nfev : int
        Right-hand-side (plant) evaluations.
    hold : ndarray (N,) of int or None
        Sampled mode: each agent's period in units of ``sample_period``.
    t_fine, tau_fine : ndarray or None
        Sampled mode: full-rate applied torque over the last ``fine_window`` seconds.
    corrections : tuple of str
        Names of the :class:`lagproof.provenance.Correction` objects of the printed law
        the run used (:meth:`lagproof.controllers.ControlLaw.corrections`), set by
        :func:`simulate`.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    estimates: np.ndarray
    tau: np.ndarray
    q0: np.ndarray
    dq0: np.ndarray
    ddq0: np.ndarray
    mode: str
    law: str
    estimate_name: str
    method: str
    rtol: float | None
    atol: float | None
    sample_period: float | None
    substeps: int | None
    nfev: int
    hold: np.ndarray | None = None
    t_fine: np.ndarray | None = None
    tau_fine: np.ndarray | None = None
    corrections: tuple[str, ...] = ()

    @property
    def position_error(self) -> np.ndarray:
        """``q_i − q0`` (T, N, n)."""
        return self.q - self.q0[:, None, :]

    @property
    def velocity_error(self) -> np.ndarray:
        """``q̇_i − q̇0`` (T, N, n)."""
        return self.dq - self.dq0[:, None, :]

    @property
    def N(self) -> int:
        """Number of agents."""
        return int(self.q.shape[1])

    def select_agents(self, agents: slice | np.ndarray | list[int]) -> SimulationResult:
        """The same run restricted to some agents (e.g. one block of a stacked batch)."""

        def pick(x: np.ndarray | None, axis: int = 1) -> np.ndarray | None:
            if x is None:
                return None
            return x[(slice(None),) * axis + (agents,)]

        return dataclasses.replace(
            self,
            q=pick(self.q),
            dq=pick(self.dq),
            estimates=pick(self.estimates),
            tau=pick(self.tau),
            tau_fine=pick(self.tau_fine),
            hold=None if self.hold is None else self.hold[agents],
        )

    @property
    def n(self) -> int:
        """Joints per agent."""
        return int(self.q.shape[2])


@dataclass(frozen=True, eq=False)
class _Problem:
    """One closed loop, checked and ready to integrate (what both modes need)."""

    fast: FastPlant
    graph: GraphArrays
    law: ControlLaw
    leader: Leader
    initial: InitialState
    disturbance: Callable[[float], np.ndarray | float]
    p: int
    network_disturbance: Any = None


def _problem(network: Network, law: ControlLaw, leader: Leader, initial: InitialState) -> _Problem:
    if not isinstance(network, Network):
        raise ValueError(f"network must be a Network, got {type(network).__name__}")
    if not isinstance(law, ControlLaw):
        raise ValueError(f"law must be a ControlLaw, got {type(law).__name__}")
    if not isinstance(initial, InitialState):
        raise ValueError(f"initial must be an InitialState, got {type(initial).__name__}")
    N, n, d = network.N, network.n, network.d
    if int(leader.n) != n:
        raise ValueError(f"leader has n = {leader.n} joints, the arms have n = {n}")
    law.check(N, n, d)
    p = law.n_estimates(n, d)
    if initial.q.shape != (N, n):
        raise ValueError(f"initial q must have shape ({N}, {n}), got {initial.q.shape}")
    if initial.est.shape != (N, p):
        raise ValueError(
            f"initial est must have shape ({N}, {p}) for law {law.equation}, "
            f"got {initial.est.shape}"
        )
    dist = network.disturbance

    def disturbance(t: float) -> np.ndarray | float:
        if dist is None:
            return 0.0
        f = np.asarray(dist(t), dtype=float)
        if f.shape != (N, n):
            raise ValueError(f"disturbance(t) must have shape ({N}, {n}), got {f.shape}")
        return f

    return _Problem(network.fast, network.graph, law, leader, initial, disturbance, p, dist)


def simulate(
    network: Network,
    law: ControlLaw,
    leader: Leader,
    initial: InitialState,
    t_final: float,
    *,
    t_start: float = 0.0,
    mode: Literal["adaptive", "sampled"] | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
    max_step: float = np.inf,
    output_dt: float | None = None,
    sample_period: float = DEFAULT_SAMPLE_PERIOD,
    substeps: int = _SUBSTEPS,
    record_every: int = _RECORD_EVERY,
    hold: np.ndarray | None = None,
    fine_window: float | None = None,
    state_bound: float = DEFAULT_STATE_BOUND,
    max_evals: int | None = DEFAULT_MAX_EVALS,
    max_wall_time: float | None = None,
) -> SimulationResult:
    """Simulate eq. (2) under ``law`` from ``initial`` over ``[t_start, t_final]``.

    Parameters
    ----------
    network, law, leader, initial
        The plant + graph (+ disturbance), the control law, the leader, ``x(0)``.
    t_final, t_start : float
        Horizon in seconds.
    mode : {"adaptive", "sampled"}, optional
        Default: ``"sampled"`` for discontinuous laws, ``"adaptive"`` otherwise.
    rtol, atol, method, max_step
        ``solve_ivp`` settings (adaptive mode).
    output_dt : float, optional
        Output grid spacing in adaptive mode (default :data:`DEFAULT_OUTPUT_DT`).
    sample_period, substeps, record_every
        Sampled mode: ZOH period ``h``, RK4 steps per sample, keep every k-th sample.
    hold : array of int (N,), optional
        Multirate sampled mode: agent ``i`` samples every ``hold[i]`` periods
        (its own period is ``hold[i] · h``; the plant is still integrated at ``h``).
    fine_window : float, optional
        Sampled mode: also keep ``τ`` at every sample over the last ``fine_window``
        seconds (``t_fine``, ``tau_fine``) for chattering measurements.
    state_bound : float
        Blow-up bound on ``|q|``, ``|q̇|``, estimates.
    max_evals : int or None
        Budget of plant evaluations (default :data:`DEFAULT_MAX_EVALS`; ``None`` =
        unlimited).  Guards against a stiff or stalled adaptive solve, which would
        otherwise grind on for many minutes.
    max_wall_time : float or None
        Budget of wall-clock seconds (default unlimited).

    Returns
    -------
    SimulationResult

    Raises
    ------
    TypeError
        A setting that is not a number (e.g. ``t_final="10"``), named in the message.
    ValueError
        Inconsistent shapes, non-finite inputs, bad settings.
    SimulationDiverged
        Blow-up (time and agent in the message).
    SimulationBudgetExceeded
        The run needed more than ``max_evals`` evaluations or ``max_wall_time``
        seconds (a :class:`SimulationFailed`).
    SimulationFailed
        The integrator failed.
    """
    kwargs = dict(
        t_start=t_start,
        mode=mode,
        rtol=rtol,
        atol=atol,
        method=method,
        max_step=max_step,
        output_dt=output_dt,
        sample_period=sample_period,
        substeps=substeps,
        record_every=record_every,
        hold=hold,
        fine_window=fine_window,
        state_bound=state_bound,
        max_evals=max_evals,
        max_wall_time=max_wall_time,
    )
    hook = _SIMULATE_HOOK.get()
    if hook is not None:  # a lagproof.cache.SimulationCache.active() block
        return hook(network, law, leader, initial, t_final, **kwargs)
    return with_provenance(
        law, network, _simulate_uncached(network, law, leader, initial, t_final, **kwargs)
    )


def with_provenance(law: ControlLaw, network: Network, result: SimulationResult):
    """Record the corrections ``law`` uses on ``network``, and make ``result`` carry them.

    Provenance by construction (:mod:`lagproof.provenance`): every run says which
    corrections of the printed law it used, to every enclosing scope.

    Parameters
    ----------
    law : ControlLaw
    network : Network
    result : SimulationResult
        The run of ``law`` on ``network``.

    Returns
    -------
    SimulationResult
        ``result`` itself when it already carries them, else a copy that does.
    """
    used = law.corrections(network.graph)
    record(*used)
    names = tuple(sorted(c.name for c in used))
    return result if result.corrections == names else replace(result, corrections=names)


def _simulate_uncached(
    network: Network,
    law: ControlLaw,
    leader: Leader,
    initial: InitialState,
    t_final: float,
    *,
    max_evals: int | None = DEFAULT_MAX_EVALS,
    max_wall_time: float | None = None,
    **settings_kwargs: Any,
) -> SimulationResult:
    """:func:`simulate` without the cache hook (what a cache calls on a miss)."""
    problem = _problem(network, law, leader, initial)
    settings = simulation_settings(law, t_final, **settings_kwargs)
    budget = SimulationBudget(max_evals=max_evals, max_wall_time=max_wall_time)
    return _run(problem, settings, budget)


def _run(
    problem: _Problem, settings: AdaptiveSettings | SampledSettings, budget: SimulationBudget
) -> SimulationResult:
    """Integrate a checked problem with validated settings in the mode they select."""
    ini = problem.initial
    _check_state(settings.t_start, (ini.q, ini.dq, ini.est), settings.state_bound)
    if isinstance(settings, AdaptiveSettings):
        return _run_adaptive(problem, settings, budget)
    if isinstance(settings, SampledSettings):
        return _run_sampled(problem, settings, budget)
    raise TypeError(f"settings must be AdaptiveSettings or SampledSettings, got {settings!r}")


def _run_adaptive(pb: _Problem, st: AdaptiveSettings, budget: SimulationBudget) -> SimulationResult:
    fast, graph, law, leader, disturbance, p = (
        pb.fast,
        pb.graph,
        pb.law,
        pb.leader,
        pb.disturbance,
        pb.p,
    )
    N, n = fast.N, fast.n
    t_eval = st.t_eval
    nq = N * n
    bound = st.state_bound
    meter = _Meter(budget, st.t_final)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        meter.charge(1, t)
        q = y[:nq].reshape(N, n)
        dq = y[nq : 2 * nq].reshape(N, n)
        est = y[2 * nq :].reshape(N, p)
        if not (y.max() <= bound and y.min() >= -bound):  # fast path: whole state at once
            _check_state(t, (q, dq, est), bound)
        lead = leader.signals(t)
        terms = fast.terms(q, dq)
        tau, dest = law.evaluate(t, q, dq, est, lead, graph, terms, fast)
        ddq = solve_batched(terms.M, tau + disturbance(t) - terms.Cdq - terms.G)
        return np.concatenate([dq.ravel(), ddq.ravel(), dest.ravel()])

    ini = pb.initial
    y0 = np.concatenate([ini.q.ravel(), ini.dq.ravel(), ini.est.ravel()])
    sol = solve_ivp(
        rhs,
        (st.t_start, st.t_final),
        y0,
        method=st.method,
        t_eval=t_eval,
        rtol=st.rtol,
        atol=st.atol,
        max_step=st.max_step,
    )
    if sol.status != 0:
        raise SimulationFailed(
            f"solve_ivp ({st.method}) failed at t = {sol.t[-1]:.6g}: {sol.message}"
        )
    Y = sol.y.T
    q = Y[:, :nq].reshape(-1, N, n)
    dq = Y[:, nq : 2 * nq].reshape(-1, N, n)
    est = Y[:, 2 * nq :].reshape(-1, N, p)
    lead = leader.signals(sol.t)
    tau = np.empty_like(q)
    for k, t in enumerate(sol.t):  # output grid only; the RHS itself has no agent loop
        lk = LeaderSignals(lead.q0[k], lead.dq0[k], lead.ddq0[k])
        tau[k] = law.evaluate(t, q[k], dq[k], est[k], lk, graph, fast.terms(q[k], dq[k]), fast)[0]
    return SimulationResult(
        t=sol.t,
        q=q,
        dq=dq,
        estimates=est,
        tau=tau,
        q0=lead.q0,
        dq0=lead.dq0,
        ddq0=lead.ddq0,
        mode="adaptive",
        law=law.equation,
        estimate_name=law.estimate_name,
        method=st.method,
        rtol=st.rtol,
        atol=st.atol,
        sample_period=None,
        substeps=None,
        nfev=int(sol.nfev),
    )


def _run_sampled(pb: _Problem, st: SampledSettings, budget: SimulationBudget) -> SimulationResult:
    fast, graph, law, leader, disturbance, p = (
        pb.fast,
        pb.graph,
        pb.law,
        pb.leader,
        pb.disturbance,
        pb.p,
    )
    t0, h, substeps, record_every = st.t_start, st.sample_period, st.substeps, st.record_every
    bound = st.state_bound
    K = st.n_samples
    N, n = fast.N, fast.n
    meter = _Meter(budget, st.t_final)
    if budget.max_evals is not None and st.n_evals > budget.max_evals:
        # known in advance: refuse at once instead of after max_evals evaluations
        raise SimulationBudgetExceeded(
            "max_evals", budget.max_evals, t0, st.t_final, 0, 0.0, needed=st.n_evals
        )
    if st.hold is None:
        hold_arr = np.ones(N, dtype=int)
    else:
        hold_arr = np.array(st.hold, dtype=int)
        if hold_arr.shape != (N,):
            raise ValueError(
                f"hold must be {N} positive integers (sample periods in units of "
                f"sample_period), got {st.hold!r}"
            )
    multirate = bool(np.any(hold_arr != 1))
    # without a fine window there is no full-rate torque record (k_fine beyond the run)
    k_fine = K + 1 if st.fine_window is None else max(0, K - round(st.fine_window / h))
    n_rec = K // record_every + 1
    T = np.empty(n_rec)
    Q, DQ, TAU = (np.empty((n_rec, N, n)) for _ in range(3))
    EST = np.empty((n_rec, N, p))
    T_F = np.empty(K + 1 - k_fine) if k_fine <= K else None
    TAU_F = np.empty((K + 1 - k_fine, N, n)) if k_fine <= K else None
    ini = pb.initial
    q, dq, est = ini.q.copy(), ini.dq.copy(), ini.est.copy()
    hs = h / substeps
    forward = fast.forward
    kernel, dist_arrays = getattr(fast, "kernel", None), None
    if kernel is not None and pb.network_disturbance is not None:
        arrays = getattr(pb.network_disturbance, "sinusoid_arrays", None)
        dist_arrays = arrays() if arrays is not None else None
        if dist_arrays is None or any(a.shape != (N, n) for a in dist_arrays):
            kernel = None  # a disturbance the kernel cannot evaluate: the numpy path

    tau_held = np.zeros((N, n))
    dest_held = np.zeros((N, p))
    r = 0
    for k in range(K + 1):
        t = t0 + k * h
        lead = leader.signals(t)
        terms = fast.terms(q, dq)
        tau, dest = law.evaluate(t, q, dq, est, lead, graph, terms, fast)
        if multirate:
            # agents whose own period (hold_i samples) starts now take the new values
            due = (k % hold_arr) == 0
            tau_held[due], dest_held[due] = tau[due], dest[due]
            tau, dest = tau_held.copy(), dest_held
        if k % record_every == 0:
            T[r], Q[r], DQ[r], EST[r], TAU[r] = t, q, dq, est, tau
            r += 1
        if k >= k_fine:
            T_F[k - k_fine], TAU_F[k - k_fine] = t, tau
        if k == K:
            break
        meter.charge(4 * substeps, t)
        if kernel is not None:
            # the same RK4 as below, fused per agent (lagproof.kernels; agents are
            # decoupled while τ is held)
            q, dq = kernel.rk4(q, dq, tau, fast._theta, fast._g_arr, dist_arrays, t, h, substeps)
            est = est + h * dest
            _check_state(t + h, (q, dq, est), bound)
            continue
        # RK4 on the plant with τ held; the first stage reuses the terms just computed,
        # the two midpoint stages share one disturbance value (same time).
        ts = t
        for s in range(substeps):
            if s == 0:
                a1 = solve_batched(terms.M, tau + disturbance(ts) - terms.Cdq - terms.G)
            else:
                a1 = forward(q, dq, tau + disturbance(ts))
            u_mid = tau + disturbance(ts + 0.5 * hs)
            v1 = dq
            v2 = dq + 0.5 * hs * a1
            a2 = forward(q + 0.5 * hs * v1, v2, u_mid)
            v3 = dq + 0.5 * hs * a2
            a3 = forward(q + 0.5 * hs * v2, v3, u_mid)
            v4 = dq + hs * a3
            a4 = forward(q + hs * v3, v4, tau + disturbance(ts + hs))
            q = q + hs / 6 * (v1 + 2 * v2 + 2 * v3 + v4)
            dq = dq + hs / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            ts += hs
        # the controller integrates its estimator by forward Euler over its own period;
        # spreading that step evenly over the hold is identical at the agent's sampling instants
        est = est + h * dest
        _check_state(t + h, (q, dq, est), bound)
    lead = leader.signals(T[:r])
    return SimulationResult(
        t=T[:r],
        q=Q[:r],
        dq=DQ[:r],
        estimates=EST[:r],
        tau=TAU[:r],
        q0=lead.q0,
        dq0=lead.dq0,
        ddq0=lead.ddq0,
        mode="sampled",
        law=law.equation,
        estimate_name=law.estimate_name,
        method="ZOH+RK4",
        rtol=None,
        atol=None,
        sample_period=float(h),
        substeps=int(substeps),
        nfev=meter.nfev,
        hold=hold_arr.copy(),
        t_fine=T_F,
        tau_fine=TAU_F,
    )
