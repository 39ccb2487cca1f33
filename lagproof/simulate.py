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

:func:`simulate` validates its keyword arguments into a frozen
:class:`AdaptiveSettings` or :class:`SampledSettings` (everything that shapes the
trajectory; :func:`simulation_settings`) and a :class:`SimulationBudget`
(``max_evals`` plant evaluations, default :data:`DEFAULT_MAX_EVALS`, and an
optional ``max_wall_time``); a run over budget stops with
:class:`SimulationBudgetExceeded` saying how far it got.  A setting given as a
string or ``None`` raises ``TypeError`` naming it.  Runs are cached by
:mod:`lagproof.cache`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from contextvars import ContextVar
from dataclasses import dataclass, field, replace
from typing import Any, Literal, Protocol

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from lagproof._checks import positive_int, real_array, real_scalar
from lagproof.config import defaults
from lagproof.controllers import ControlLaw, GraphArrays, PlantTerms, solve_batched
from lagproof.graphs import LeaderGraph
from lagproof.leaders import Leader, LeaderSignals
from lagproof.provenance import record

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

# The defaults of one run, from the one registry (lagproof.config, where each says why).
#: Default tolerances of the adaptive mode (relative, absolute).
DEFAULT_RTOL = defaults["simulate.rtol"]
DEFAULT_ATOL = defaults["simulate.atol"]
#: Default bound on |q|, |q̇| and the estimates beyond which a run counts as blown up.
DEFAULT_STATE_BOUND = defaults["simulate.state_bound"]
#: Default output spacing (s) of the adaptive mode.
DEFAULT_OUTPUT_DT = defaults["simulate.output_dt"]
#: Default zero-order-hold period (s) of the sampled mode.
DEFAULT_SAMPLE_PERIOD = defaults["simulate.sample_period"]
#: Default budget of plant evaluations of one run.
DEFAULT_MAX_EVALS = defaults["simulate.max_evals"]
_SUBSTEPS = defaults["simulate.substeps"]
_RECORD_EVERY = defaults["simulate.record_every"]


#: Set by :meth:`lagproof.cache.SimulationCache.active`: a callable that serves
#: :func:`simulate` calls (with the same arguments) instead of integrating directly.
_SIMULATE_HOOK: ContextVar[Callable[..., SimulationResult] | None] = ContextVar(
    "lagproof_simulate_hook", default=None
)


class SimulationDiverged(RuntimeError):
    """The closed loop blew up: non-finite state or a state beyond the stated bound.

    Attributes
    ----------
    t : float
        Time at which it was detected.
    agent : int
        0-based index of the first offending agent.
    reason : str
        What was detected (non-finite state, bound exceeded, ...).
    """

    def __init__(self, t: float, agent: int, reason: str):
        self.t, self.agent, self.reason = float(t), int(agent), reason
        super().__init__(
            f"simulation diverged at t = {t:.6g} s, agent {agent} "
            f"(0-based; paper's agent {agent + 1}): {reason}"
        )


class SimulationFailed(RuntimeError):
    """The integrator gave up (step size collapse or evaluation budget exhausted)."""


class SimulationBudgetExceeded(SimulationFailed):
    """A run needed more evaluations or wall time than its :class:`SimulationBudget`.

    Attributes
    ----------
    budget : {"max_evals", "max_wall_time"}
        Which limit was hit.
    limit : float
        Its value.
    t, t_final : float
        Simulated time reached and the requested end of the horizon.
    nfev : int
        Plant evaluations done.
    elapsed : float
        Wall-clock seconds spent.
    needed : int or None
        Sampled mode: the evaluations the whole run needs (it is refused up front).
    """

    def __init__(
        self,
        budget: str,
        limit: float,
        t: float,
        t_final: float,
        nfev: int,
        elapsed: float,
        needed: int | None = None,
    ):
        self.budget, self.limit = budget, limit
        self.t, self.t_final, self.nfev, self.elapsed, self.needed = (
            float(t),
            float(t_final),
            int(nfev),
            float(elapsed),
            needed,
        )
        unit = "plant evaluations" if budget == "max_evals" else "s of wall time"
        if needed is not None:
            what = f"the run needs {needed} {unit}, more than {budget} = {limit:g}"
        else:
            what = (
                f"more than {budget} = {limit:g} {unit} by t = {t:.6g} s of "
                f"t_final = {t_final:g} s ({nfev} evaluations, {elapsed:.1f} s)"
            )
        super().__init__(
            f"simulation budget exceeded: {what}; raise {budget} (None = unlimited) or "
            "shorten the run"
        )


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
        real_scalar("scale", self.scale)
        n = len(real_array("amp", self.amp).reshape(-1))
        for name in ("freq", "phase_per_agent"):
            if real_array(name, getattr(self, name)).reshape(-1).shape != (n,):
                raise ValueError(f"{name} must have length {n} like amp")
        if isinstance(self.kind, str) or len(self.kind) != n:
            raise ValueError(f"kind must be a sequence of length {n} like amp, got {self.kind!r}")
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

    def sinusoid_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(gain, freq, phase)`` of shape (N, n) with ``f(t) = gain ∘ sin(freq ∘ t + phase)``."""
        shape = self._phase.shape
        return tuple(  # type: ignore[return-value]
            np.ascontiguousarray(np.broadcast_to(a, shape), dtype=float)
            for a in (self._gain, self._freq, self._phase)
        )


#: Lambdified plant functions per arm object: ``id(arm) -> (arm, terms_fn, y_fn)`` (the arm
#: is kept so that its id cannot be reused by another object).
_LAMBDIFIED: dict[int, tuple[Any, Callable[..., Any], Callable[..., Any]]] = {}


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
        self.kernel: Any = None
        if arm is not None and hasattr(arm, "regressor"):
            self._build(arm)
            # the compiled per-agent kernel (lagproof.kernels), None without numba
            from lagproof.kernels import plant_kernel

            self.kernel = plant_kernel(arm)
            self._theta = np.ascontiguousarray(theta)
            self._g_arr = np.ascontiguousarray(self._g, dtype=float)

    def _build(self, arm: Any) -> None:
        # one lambdify per arm object (models.planar_arm caches arms): building a network
        # (e.g. the 14 stacked set-ups of a batch) then costs no symbolic work
        entry = _LAMBDIFIED.get(id(arm))
        if entry is None or entry[0] is not arm:
            reg = arm.regressor()
            dq = sp.Matrix(arm.dq)
            g = arm.parameters["g"]
            exprs = [*reg.M_theta, *(reg.C_theta * dq), *reg.G_theta]
            args = (*arm.q, *arm.dq, *reg.theta_symbols, g)
            terms_fn = sp.lambdify(args, exprs, modules="numpy", cse=True)
            yargs = (*arm.q, *arm.dq, *reg.xi, *reg.dxi, *reg.theta_symbols, g)
            y_fn = sp.lambdify(yargs, list(reg.Y), modules="numpy", cse=True)
            entry = _LAMBDIFIED[id(arm)] = (arm, terms_fn, y_fn)
        self._terms_fn, self._y_fn = entry[1], entry[2]
        self._n_terms = self.n * self.n + 2 * self.n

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
        if self.kernel is not None:
            out = self.kernel.terms(q, dq, self._theta, self._g_arr)
        else:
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
        return solve_batched(t.M, u - t.Cdq - t.G)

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


def _check_state(t: float, parts: tuple[np.ndarray, ...], bound: float) -> None:
    """Raise :class:`SimulationDiverged` if any agent's state is non-finite or beyond ``bound``."""
    for x in parts:
        # max/min instead of |x|: no temporary array; NaN fails both comparisons
        if not (x.max() <= bound and x.min() >= -bound):
            a = np.abs(x)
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


# -- settings -------------------------------------------------------------------------------


def _horizon(t_start: Any, t_final: Any) -> tuple[float, float]:
    t0 = real_scalar("t_start", t_start)
    tf = real_scalar("t_final", t_final)
    if not tf > t0:
        raise ValueError(f"need finite t_final > t_start, got t_start={t_start}, t_final={t_final}")
    return t0, tf


@dataclass(frozen=True)
class AdaptiveSettings:
    """Settings of an adaptive-mode run (``solve_ivp`` on the full closed loop).

    Everything here changes the computed trajectory (the cache key of
    :mod:`lagproof.cache` is built from it); the budget is separate
    (:class:`SimulationBudget`).

    Parameters
    ----------
    t_final : float
        End of the horizon (s), ``> t_start``.
    t_start : float
        Start of the horizon (s).
    rtol, atol : float
        ``solve_ivp`` tolerances (positive, finite).
    method : str
        ``solve_ivp`` method name (e.g. ``"DOP853"``).
    max_step : float
        Largest step (positive; ``inf`` = unbounded).
    output_dt : float
        Spacing of the output grid (positive).
    state_bound : float
        Blow-up bound on ``|q|``, ``|q̇|`` and the estimates (positive, finite).
    """

    t_final: float
    t_start: float = 0.0
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    method: str = "DOP853"
    max_step: float = np.inf
    output_dt: float = DEFAULT_OUTPUT_DT
    state_bound: float = DEFAULT_STATE_BOUND

    def __post_init__(self) -> None:
        t0, tf = _horizon(self.t_start, self.t_final)
        object.__setattr__(self, "t_start", t0)
        object.__setattr__(self, "t_final", tf)
        for name in ("rtol", "atol", "output_dt", "state_bound"):
            object.__setattr__(self, name, real_scalar(name, getattr(self, name), positive=True))
        object.__setattr__(
            self, "max_step", real_scalar("max_step", self.max_step, positive=True, finite=False)
        )
        if not isinstance(self.method, str):
            raise TypeError(f"method must be a solve_ivp method name, got {self.method!r}")

    @property
    def t_eval(self) -> np.ndarray:
        """The output grid ``t_start + k · output_dt`` up to ``t_final``."""
        dt = self.output_dt
        n_out = int(np.floor((self.t_final - self.t_start) / dt + 1e-9)) + 1
        return self.t_start + dt * np.arange(n_out)


@dataclass(frozen=True)
class SampledSettings:
    """Settings of a sampled-data run (ZOH at ``sample_period``, RK4 between samples).

    Parameters
    ----------
    t_final : float
        End of the horizon (s); ``t_final − t_start`` must be a whole number of periods.
    t_start : float
    sample_period : float
        ZOH period ``h`` (positive).
    substeps : int
        RK4 steps per sample (positive).
    record_every : int
        Keep every k-th sample in the output (positive).
    hold : tuple of int, optional
        Multirate: agent ``i`` samples every ``hold[i]`` periods (positive integers,
        one per agent; checked against ``N`` when the run starts).
    fine_window : float, optional
        Keep ``τ`` at every sample over the last ``fine_window`` seconds (positive).
    state_bound : float
        Blow-up bound on ``|q|``, ``|q̇|`` and the estimates (positive, finite).
    """

    t_final: float
    t_start: float = 0.0
    sample_period: float = DEFAULT_SAMPLE_PERIOD
    substeps: int = _SUBSTEPS
    record_every: int = _RECORD_EVERY
    hold: tuple[int, ...] | None = None
    fine_window: float | None = None
    state_bound: float = DEFAULT_STATE_BOUND

    def __post_init__(self) -> None:
        t0, tf = _horizon(self.t_start, self.t_final)
        object.__setattr__(self, "t_start", t0)
        object.__setattr__(self, "t_final", tf)
        for name in ("sample_period", "state_bound"):
            object.__setattr__(self, name, real_scalar(name, getattr(self, name), positive=True))
        for name in ("substeps", "record_every"):
            object.__setattr__(self, name, positive_int(name, getattr(self, name)))
        if self.fine_window is not None:
            fw = real_scalar("fine_window", self.fine_window, positive=True)
            object.__setattr__(self, "fine_window", fw)
        if self.hold is not None:
            arr = np.asarray(self.hold)
            if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer) or np.any(arr < 1):
                raise ValueError(
                    "hold must be positive integers (sample periods in units of "
                    f"sample_period), one per agent, got {self.hold!r}"
                )
            object.__setattr__(self, "hold", tuple(int(v) for v in arr))
        h, span = self.sample_period, tf - t0
        K = round(span / h)
        if K < 1 or abs(K * h - span) > 1e-9 * max(1.0, span):
            raise ValueError(f"horizon {span} s is not a whole number of sample periods {h} s")

    @property
    def n_samples(self) -> int:
        """Number of sampling periods ``K`` in the horizon."""
        return round((self.t_final - self.t_start) / self.sample_period)

    @property
    def n_evals(self) -> int:
        """Plant evaluations the run needs: ``K · substeps · 4`` (RK4 stages)."""
        return self.n_samples * self.substeps * 4


@dataclass(frozen=True)
class SimulationBudget:
    """How much a run may cost before it stops with :class:`SimulationBudgetExceeded`.

    Not part of the result: a run that finishes within its budget is the same
    whatever the budget (so the budget is not in the cache key).

    Parameters
    ----------
    max_evals : int or None
        Plant (right-hand-side) evaluations; ``None`` = unlimited.  A sampled run
        needs a known number (:attr:`SampledSettings.n_evals`) and is refused
        before it starts if that is larger.
    max_wall_time : float or None
        Wall-clock seconds; ``None`` = unlimited.  Checked at every sample /
        right-hand-side call.
    """

    max_evals: int | None = DEFAULT_MAX_EVALS
    max_wall_time: float | None = None

    def __post_init__(self) -> None:
        if self.max_evals is not None:
            object.__setattr__(self, "max_evals", positive_int("max_evals", self.max_evals))
        if self.max_wall_time is not None:
            wt = real_scalar("max_wall_time", self.max_wall_time, positive=True)
            object.__setattr__(self, "max_wall_time", wt)


class _Meter:
    """Counts evaluations and wall time of one run against its :class:`SimulationBudget`."""

    def __init__(self, budget: SimulationBudget, t_final: float):
        self.max_evals = budget.max_evals
        self.max_wall = budget.max_wall_time
        self.t_final = t_final
        self.nfev = 0
        self.start = time.monotonic()

    def charge(self, n: int, t: float) -> None:
        self.nfev += n
        if self.max_evals is not None and self.nfev > self.max_evals:
            self._exceeded("max_evals", self.max_evals, t)
        if self.max_wall is not None and time.monotonic() - self.start > self.max_wall:
            self._exceeded("max_wall_time", self.max_wall, t)

    def _exceeded(self, kind: str, limit: float, t: float) -> None:
        raise SimulationBudgetExceeded(
            kind, limit, t, self.t_final, self.nfev, time.monotonic() - self.start
        )


def simulation_settings(
    law: ControlLaw,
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
    hold: Sequence[int] | np.ndarray | None = None,
    fine_window: float | None = None,
    state_bound: float = DEFAULT_STATE_BOUND,
) -> AdaptiveSettings | SampledSettings:
    """The validated settings :func:`simulate` runs with (same arguments, same defaults).

    Only the settings of the chosen mode are kept (e.g. ``rtol`` is irrelevant to
    a sampled run), so two calls that compute the same trajectory give equal
    settings.

    Parameters
    ----------
    law : ControlLaw
        Decides the default mode (``"sampled"`` for discontinuous laws).
    t_final, t_start, mode, rtol, atol, method, max_step, output_dt, sample_period,
    substeps, record_every, hold, fine_window, state_bound
        As in :func:`simulate`.

    Returns
    -------
    AdaptiveSettings or SampledSettings
    """
    if mode is None:
        mode = "sampled" if law.discontinuous else "adaptive"
    if mode == "adaptive":
        return AdaptiveSettings(
            t_final=t_final,
            t_start=t_start,
            rtol=rtol,
            atol=atol,
            method=method,
            max_step=max_step,
            output_dt=DEFAULT_OUTPUT_DT if output_dt is None else output_dt,
            state_bound=state_bound,
        )
    if mode == "sampled":
        return SampledSettings(
            t_final=t_final,
            t_start=t_start,
            sample_period=sample_period,
            substeps=substeps,
            record_every=record_every,
            hold=None if hold is None else tuple(np.asarray(hold).tolist()),
            fine_window=fine_window,
            state_bound=state_bound,
        )
    raise ValueError(f"mode must be 'adaptive' or 'sampled', got {mode!r}")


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
