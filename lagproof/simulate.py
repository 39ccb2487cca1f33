"""Closed-loop simulation of N nonidentical manipulators under a distributed law.

The plant is eq. (2), ``M_i q̈_i + C_i q̇_i + G_i = τ_i + f_i`` (eq. (1) when
``f = 0``), for all agents at once: the right-hand side is vectorised over
agents (no per-agent Python loop).  Two integration modes:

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
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from lagproof.controllers import ControlLaw, GraphArrays, PlantTerms, _solve
from lagproof.graphs import LeaderGraph
from lagproof.leaders import Leader, LeaderSignals

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "DEFAULT_STATE_BOUND",
    "FastPlant",
    "InitialState",
    "Network",
    "SimulationDiverged",
    "SimulationFailed",
    "SimulationResult",
    "SinusoidDisturbance",
    "simulate",
]

#: Default tolerances of the adaptive mode (relative, absolute).
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-9
#: Default bound on |q|, |q̇| and the estimates beyond which a run counts as blown up.
DEFAULT_STATE_BOUND = 1e6


class SimulationDiverged(RuntimeError):
    """The closed loop blew up: non-finite state or a state beyond the stated bound.

    Attributes
    ----------
    t : float
        Time at which it was detected.
    agent : int
        0-based index of the first offending agent.
    """

    def __init__(self, t: float, agent: int, reason: str):
        self.t, self.agent, self.reason = float(t), int(agent), reason
        super().__init__(
            f"simulation diverged at t = {t:.6g} s, agent {agent} "
            f"(0-based; paper's agent {agent + 1}): {reason}"
        )


class SimulationFailed(RuntimeError):
    """The integrator gave up (step size collapse or evaluation budget exhausted)."""


class Disturbance(Protocol):
    """``f(t) -> (N, n)`` disturbance torques of eq. (2)."""

    def __call__(self, t: float) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class SinusoidDisturbance:
    """``f_ij(t) = scale · amp_j · trig_j(freq_j t + phase_j · i)``, ``i = 1..N`` (Example 1).

    Parameters
    ----------
    N : int
    scale : float
    amp, freq, phase_per_agent : sequence of float, length n
    kind : sequence of {"sin", "cos"}, length n
    agent_index : sequence of int, optional
        The paper's index ``i`` of each row (default ``1..N``); used when stacking.
    """

    N: int
    scale: float
    amp: tuple[float, ...]
    freq: tuple[float, ...]
    phase_per_agent: tuple[float, ...]
    kind: tuple[str, ...]
    agent_index: tuple[int, ...] | None = None
    _phase: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.N, int | np.integer) or self.N < 1:
            raise ValueError(f"N must be a positive integer, got {self.N!r}")
        n = len(self.amp)
        for name in ("freq", "phase_per_agent", "kind"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} must have length {n} like amp")
        if any(k not in ("sin", "cos") for k in self.kind):
            raise ValueError(f"kind entries must be 'sin' or 'cos', got {self.kind}")
        vals = np.array([self.scale, *self.amp, *self.freq, *self.phase_per_agent], float)
        if not np.all(np.isfinite(vals)):
            raise ValueError("disturbance parameters must be finite")
        if self.agent_index is None:
            i = np.arange(1, self.N + 1)[:, None]
        else:
            i = np.asarray(self.agent_index, dtype=float)[:, None]
            if i.shape != (self.N, 1):
                raise ValueError(f"agent_index must have length N = {self.N}")
        shift = np.array([np.pi / 2 if k == "cos" else 0.0 for k in self.kind])
        object.__setattr__(self, "_phase", np.asarray(self.phase_per_agent) * i + shift)
        object.__setattr__(self, "_gain", self.scale * np.asarray(self.amp, dtype=float))
        object.__setattr__(self, "_freq", np.asarray(self.freq, dtype=float))

    @classmethod
    def from_spec(cls, N: int, spec: Mapping[str, Any]) -> SinusoidDisturbance:
        """From a ``paper_repro.data`` disturbance entry."""
        return cls(
            N=N,
            scale=float(spec["scale"]),
            amp=tuple(spec["amp"]),
            freq=tuple(spec["freq"]),
            phase_per_agent=tuple(spec["phase_per_agent"]),
            kind=tuple(spec["kind"]),
        )

    @property
    def bound(self) -> np.ndarray:
        """``f*_i`` with ``|f_ij| ≤ f*_ij`` (N, n)."""
        return np.broadcast_to(
            abs(self.scale) * np.abs(np.asarray(self.amp)), (self.N, len(self.amp))
        ).copy()

    def __call__(self, t: float) -> np.ndarray:
        return self._gain * np.sin(self._freq * t + self._phase)


class FastPlant:
    """Fused vectorised numerics of a ``lagproof`` :class:`~lagproof.dynamics.NumericArm`.

    One ``lambdify(..., cse=True)`` call returns ``M``, ``C q̇`` and ``G`` of all
    agents together (a single pass with shared subexpressions), another one the
    regressor ``Y``.  Objects without the symbolic ``arm`` fall back to their
    ``M``, ``C``, ``G``, ``Y`` methods.

    Parameters
    ----------
    numeric : NumericArm
        With ``theta`` of shape (N, d).
    """

    def __init__(self, numeric: Any):
        theta = np.asarray(numeric.theta, dtype=float)
        if theta.ndim != 2:
            raise ValueError(
                "plant must describe N agents (theta of shape (N, d)); "
                "pass a sequence of ArmParameters to numeric()"
            )
        self.numeric = numeric
        self.N, self.d = theta.shape
        self.n = int(numeric.n)
        self._theta_cols = [theta[:, k] for k in range(self.d)]
        self._g = np.broadcast_to(np.asarray(numeric.g, float), (self.N,))
        arm = getattr(numeric, "arm", None)
        self._terms_fn = self._y_fn = None
        if arm is not None and hasattr(arm, "regressor"):
            self._build(arm)

    def _build(self, arm: Any) -> None:
        reg = arm.regressor()
        n = self.n
        dq = sp.Matrix(arm.dq)
        g = arm.parameters["g"]
        exprs = [*reg.M_theta, *(reg.C_theta * dq), *reg.G_theta]
        args = (*arm.q, *arm.dq, *reg.theta_symbols, g)
        self._terms_fn = sp.lambdify(args, exprs, modules="numpy", cse=True)
        yargs = (*arm.q, *arm.dq, *reg.xi, *reg.dxi, *reg.theta_symbols, g)
        self._y_fn = sp.lambdify(yargs, list(reg.Y), modules="numpy", cse=True)
        self._n_terms = n * n + 2 * n

    def _fill(self, vals: list, width: int) -> np.ndarray:
        out = np.empty((self.N, width))
        for k, v in enumerate(vals):
            out[:, k] = v  # constants (e.g. 0) broadcast
        return out

    def terms(self, q: np.ndarray, dq: np.ndarray) -> PlantTerms:
        """``M(q)``, ``C(q, q̇) q̇`` and ``G(q)`` for all agents."""
        n = self.n
        if self._terms_fn is None:
            M = self.numeric.M(q)
            Cdq = np.einsum("kij,kj->ki", self.numeric.C(q, dq), dq)
            return PlantTerms(M=M, Cdq=Cdq, G=self.numeric.G(q))
        vals = self._terms_fn(*q.T, *dq.T, *self._theta_cols, self._g)
        out = self._fill(vals, self._n_terms)
        return PlantTerms(
            M=out[:, : n * n].reshape(self.N, n, n),
            Cdq=out[:, n * n : n * n + n],
            G=out[:, n * n + n :],
        )

    def forward(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint accelerations ``M⁻¹(u − C q̇ − G)`` (N, n) for total input ``u = τ + f``."""
        t = self.terms(q, dq)
        return _solve(t.M, u - t.Cdq - t.G)

    def Y(self, q: np.ndarray, dq: np.ndarray, xi: np.ndarray, dxi: np.ndarray) -> np.ndarray:
        """Regressor of Property 3, shape (N, n, d)."""
        if self._y_fn is None:
            return self.numeric.Y(q, dq, xi, dxi)
        vals = self._y_fn(*q.T, *dq.T, *xi.T, *dxi.T, *self._theta_cols, self._g)
        return self._fill(vals, self.n * self.d).reshape(self.N, self.n, self.d)


@dataclass(frozen=True, eq=False)
class Network:
    """N follower arms, their communication graph and (optionally) disturbances.

    Parameters
    ----------
    plant : NumericArm
        ``planar_arm(n).numeric([params_1, ..., params_N])`` (one parameter set per agent).
    graph : GraphArrays or LeaderGraph or ndarray
        Anything with ``adjacency`` and ``pinning``, or ``H = L + B`` as an array.
    disturbance : callable, optional
        ``f(t) -> (N, n)`` of eq. (2); ``None`` for eq. (1).
    """

    plant: Any
    graph: Any
    disturbance: Callable[[float], np.ndarray] | None = None
    fast: FastPlant = field(init=False, repr=False)

    def __post_init__(self) -> None:
        g = self.graph
        if isinstance(g, np.ndarray | list | tuple):
            g = GraphArrays.from_H(np.asarray(g, float))
        elif isinstance(g, LeaderGraph):
            g = GraphArrays.from_leader_graph(g)
        elif not isinstance(g, GraphArrays):
            raise ValueError(
                f"graph must be GraphArrays, a LeaderGraph or an H matrix, got {type(g).__name__}"
            )
        object.__setattr__(self, "graph", g)
        fast = self.plant if isinstance(self.plant, FastPlant) else FastPlant(self.plant)
        object.__setattr__(self, "fast", fast)
        if fast.N != g.N:
            raise ValueError(f"plant has {fast.N} agents but graph has {g.N}")
        if self.disturbance is not None and not callable(self.disturbance):
            raise ValueError("disturbance must be callable f(t) -> (N, n) or None")

    @classmethod
    def stack(cls, networks: Sequence[Network]) -> Network:
        """Independent copies side by side: block-diagonal graph, concatenated agents.

        Running a batch of set-ups as one network costs little more than one run
        (the right-hand side is vectorised over agents); split the result with
        :meth:`SimulationResult.select_agents`.  All plants must share one arm type.
        """
        nets = list(networks)
        if not nets:
            raise ValueError("networks is empty")
        arms = {id(getattr(net.plant, "arm", None)) for net in nets}
        if len(arms) != 1 or getattr(nets[0].plant, "arm", None) is None:
            raise ValueError("networks must share one symbolic arm (planar_arm(n).numeric(...))")
        params = [p for net in nets for p in net.plant.params]
        plant = nets[0].plant.arm.numeric(params)
        sizes = [net.N for net in nets]
        A = np.zeros((sum(sizes), sum(sizes)))
        off = 0
        for net, m in zip(nets, sizes, strict=True):
            A[off : off + m, off : off + m] = net.graph.adjacency
            off += m
        b = np.concatenate([net.graph.pinning for net in nets])
        dists = [net.disturbance for net in nets]
        n = nets[0].n
        disturbance = None
        first = dists[0]
        same_sinusoid = isinstance(first, SinusoidDisturbance) and all(
            isinstance(f, SinusoidDisturbance)
            and (f.scale, f.amp, f.freq, f.phase_per_agent, f.kind)
            == (first.scale, first.amp, first.freq, first.phase_per_agent, first.kind)
            for f in dists
        )
        if same_sinusoid:
            # one vectorised disturbance instead of a Python loop over the blocks
            index = [i for f in dists for i in (f.agent_index or range(1, f.N + 1))]
            disturbance = dataclasses.replace(first, N=len(index), agent_index=tuple(index))
        elif any(f is not None for f in dists):

            def disturbance(t: float) -> np.ndarray:
                return np.concatenate(
                    [
                        np.zeros((m, n)) if f is None else np.asarray(f(t))
                        for f, m in zip(dists, sizes, strict=True)
                    ]
                )

        return cls(plant, GraphArrays(A, b), disturbance)

    @property
    def N(self) -> int:
        """Number of followers."""
        return self.fast.N

    @property
    def n(self) -> int:
        """Joints per arm."""
        return self.fast.n

    @property
    def d(self) -> int:
        """Grouped parameters per arm."""
        return self.fast.d


@dataclass(frozen=True, eq=False)
class InitialState:
    """Initial joint angles, velocities and estimator states.

    Parameters
    ----------
    q, dq : array (N, n)
    est : array (N, p)
        ``f̂(0)`` for eqs. (3)/(11)/(12), ``Θ̂(0)`` for eq. (15).
    """

    q: np.ndarray
    dq: np.ndarray
    est: np.ndarray

    def __post_init__(self) -> None:
        for name in ("q", "dq", "est"):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.ndim != 2:
                raise ValueError(f"initial {name} must be 2-D (N, ·), got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"initial {name} must be finite")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.q.shape != self.dq.shape:
            raise ValueError(f"initial q {self.q.shape} and dq {self.dq.shape} differ in shape")
        if self.est.shape[0] != self.q.shape[0]:
            raise ValueError(f"initial est has {self.est.shape[0]} rows, q has {self.q.shape[0]}")

    @classmethod
    def stack(cls, states: Sequence[InitialState]) -> InitialState:
        """Concatenate the agents of several initial states (see :meth:`Network.stack`)."""
        states = list(states)
        if not states:
            raise ValueError("states is empty")
        return cls(*(np.concatenate([getattr(s, k) for s in states]) for k in ("q", "dq", "est")))

    @classmethod
    def from_stacked(cls, x0: np.ndarray, N: int, n: int, p: int) -> InitialState:
        """Split the paper's printed ``[q_1, q̇_1, x̂_1, q_2, ...]`` vector."""
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (N * (2 * n + p),):
            raise ValueError(
                f"x0 must have length N(2n + p) = {N * (2 * n + p)}, got shape {x0.shape}"
            )
        blocks = x0.reshape(N, 2 * n + p)
        return cls(blocks[:, :n], blocks[:, n : 2 * n], blocks[:, 2 * n :])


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


def _check_state(t: float, parts: tuple[np.ndarray, ...], bound: float) -> None:
    """Raise :class:`SimulationDiverged` if any agent's state is non-finite or beyond ``bound``."""
    for x in parts:
        a = np.abs(x)
        if not (a.max() <= bound):  # also catches NaN
            per_agent = a.reshape(a.shape[0], -1)
            bad_nan = ~np.all(np.isfinite(per_agent), axis=1)
            bad = bad_nan | (per_agent.max(axis=1, initial=0) > bound)
            agent = int(np.argmax(bad))
            reason = (
                "non-finite state"
                if bad_nan[agent]
                else f"state norm {per_agent[agent].max():.3g} exceeds bound {bound:g}"
            )
            raise SimulationDiverged(t, agent, reason)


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
    sample_period: float = 1e-3,
    substeps: int = 1,
    record_every: int = 1,
    hold: np.ndarray | None = None,
    fine_window: float | None = None,
    state_bound: float = DEFAULT_STATE_BOUND,
    max_evals: int = 5_000_000,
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
        Output grid spacing in adaptive mode (default 0.01 s).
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
    max_evals : int
        Budget of plant evaluations (guards against a stalled adaptive solve).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Inconsistent shapes, non-finite inputs, bad settings.
    SimulationDiverged
        Blow-up (time and agent in the message).
    SimulationFailed
        The integrator failed or exceeded ``max_evals``.
    """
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
    if not (np.isfinite(t_start) and np.isfinite(t_final) and t_final > t_start):
        raise ValueError(f"need finite t_final > t_start, got t_start={t_start}, t_final={t_final}")
    if not (np.isfinite(state_bound) and state_bound > 0):
        raise ValueError(f"state_bound must be positive and finite, got {state_bound}")
    mode = mode or ("sampled" if law.discontinuous else "adaptive")
    if mode not in ("adaptive", "sampled"):
        raise ValueError(f"mode must be 'adaptive' or 'sampled', got {mode!r}")
    _check_state(t_start, (initial.q, initial.dq, initial.est), state_bound)

    fast, graph = network.fast, network.graph
    dist = network.disturbance

    def disturbance(t: float) -> np.ndarray:
        if dist is None:
            return 0.0  # type: ignore[return-value]
        f = np.asarray(dist(t), dtype=float)
        if f.shape != (N, n):
            raise ValueError(f"disturbance(t) must have shape ({N}, {n}), got {f.shape}")
        return f

    if mode == "adaptive":
        return _run_adaptive(
            fast,
            graph,
            law,
            leader,
            initial,
            disturbance,
            t_start,
            t_final,
            rtol,
            atol,
            method,
            max_step,
            output_dt,
            state_bound,
            max_evals,
            p,
        )
    return _run_sampled(
        fast,
        graph,
        law,
        leader,
        initial,
        disturbance,
        t_start,
        t_final,
        sample_period,
        substeps,
        record_every,
        state_bound,
        p,
        hold,
        fine_window,
    )


def _run_adaptive(
    fast,
    graph,
    law,
    leader,
    initial,
    disturbance,
    t0,
    tf,
    rtol,
    atol,
    method,
    max_step,
    output_dt,
    bound,
    max_evals,
    p,
) -> SimulationResult:
    N, n = fast.N, fast.n
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be positive and finite, got {v}")
    dt = 0.01 if output_dt is None else output_dt
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"output_dt must be positive, got {dt}")
    n_out = int(np.floor((tf - t0) / dt + 1e-9)) + 1
    t_eval = t0 + dt * np.arange(n_out)
    nq = N * n
    count = [0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        count[0] += 1
        if count[0] > max_evals:
            raise SimulationFailed(f"more than max_evals = {max_evals} evaluations at t = {t:.6g}")
        q = y[:nq].reshape(N, n)
        dq = y[nq : 2 * nq].reshape(N, n)
        est = y[2 * nq :].reshape(N, p)
        _check_state(t, (q, dq, est), bound)
        lead = leader.signals(t)
        terms = fast.terms(q, dq)
        tau, dest = law.evaluate(t, q, dq, est, lead, graph, terms, fast)
        ddq = _solve(terms.M, tau + disturbance(t) - terms.Cdq - terms.G)
        return np.concatenate([dq.ravel(), ddq.ravel(), dest.ravel()])

    y0 = np.concatenate([initial.q.ravel(), initial.dq.ravel(), initial.est.ravel()])
    sol = solve_ivp(
        rhs, (t0, tf), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol, max_step=max_step
    )
    if sol.status != 0:
        raise SimulationFailed(f"solve_ivp ({method}) failed at t = {sol.t[-1]:.6g}: {sol.message}")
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
        method=method,
        rtol=rtol,
        atol=atol,
        sample_period=None,
        substeps=None,
        nfev=int(sol.nfev),
    )


def _run_sampled(
    fast,
    graph,
    law,
    leader,
    initial,
    disturbance,
    t0,
    tf,
    h,
    substeps,
    record_every,
    bound,
    p,
    hold,
    fine_window,
) -> SimulationResult:
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"sample_period must be positive and finite, got {h}")
    if not isinstance(substeps, int | np.integer) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    if not isinstance(record_every, int | np.integer) or record_every < 1:
        raise ValueError(f"record_every must be a positive integer, got {record_every!r}")
    K = round((tf - t0) / h)
    if K < 1 or abs(K * h - (tf - t0)) > 1e-9 * max(1.0, tf - t0):
        raise ValueError(f"horizon {tf - t0} s is not a whole number of sample periods {h} s")
    N, n = fast.N, fast.n
    if hold is None:
        hold_arr = np.ones(N, dtype=int)
    else:
        hold_arr = np.asarray(hold)
        if (
            hold_arr.shape != (N,)
            or not np.issubdtype(hold_arr.dtype, np.integer)
            or np.any(hold_arr < 1)
        ):
            raise ValueError(
                f"hold must be {N} positive integers (sample periods in units of "
                f"sample_period), got {hold!r}"
            )
    multirate = bool(np.any(hold_arr != 1))
    if fine_window is None:
        k_fine = K + 1  # no full-rate torque record
    else:
        if not (np.isfinite(fine_window) and fine_window > 0):
            raise ValueError(f"fine_window must be positive, got {fine_window}")
        k_fine = max(0, K - round(fine_window / h))
    n_rec = K // record_every + 1
    T = np.empty(n_rec)
    Q, DQ, TAU = (np.empty((n_rec, N, n)) for _ in range(3))
    EST = np.empty((n_rec, N, p))
    T_F = np.empty(K + 1 - k_fine) if k_fine <= K else None
    TAU_F = np.empty((K + 1 - k_fine, N, n)) if k_fine <= K else None
    q, dq, est = initial.q.copy(), initial.dq.copy(), initial.est.copy()
    hs = h / substeps
    nfev = 0

    def acc(t: float, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return fast.forward(q, dq, tau + disturbance(t))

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
        # RK4 on the plant with τ held; the first stage reuses the terms just computed.
        ts = t
        for s in range(substeps):
            if s == 0:
                a1 = _solve(terms.M, tau + disturbance(ts) - terms.Cdq - terms.G)
            else:
                a1 = acc(ts, q, dq, tau)
            v1 = dq
            v2 = dq + 0.5 * hs * a1
            a2 = acc(ts + 0.5 * hs, q + 0.5 * hs * v1, v2, tau)
            v3 = dq + 0.5 * hs * a2
            a3 = acc(ts + 0.5 * hs, q + 0.5 * hs * v2, v3, tau)
            v4 = dq + hs * a3
            a4 = acc(ts + hs, q + hs * v3, v4, tau)
            q = q + hs / 6 * (v1 + 2 * v2 + 2 * v3 + v4)
            dq = dq + hs / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            ts += hs
            nfev += 4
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
        nfev=nfev,
        hold=hold_arr.copy(),
        t_fine=T_F,
        tau_fine=TAU_F,
    )
