"""The network model a simulation integrates: N nonidentical arms, their graph, ``f(t)``, ``x(0)``.

Holds the plant of eq. (2), ``M_i q̈_i + C_i q̇_i + G_i = τ_i + f_i`` (eq. (1) when
``f = 0``), for all agents at once:

:class:`FastPlant`
    ``M``, ``C q̇`` and ``G`` of every agent in one fused vectorised call (and the
    regressor ``Y`` of Property 3), or the compiled per-agent kernel of
    :mod:`lagproof.kernels`.
:class:`Network`
    The follower arms, their communication graph (``H = L + B``) and the disturbance.
:class:`Disturbance`, :class:`SinusoidDisturbance`
    The disturbance torques ``f(t)`` of eq. (2) (the sinusoids of Example 1).
:class:`InitialState`
    ``q(0)``, ``q̇(0)`` and the estimator state: ``f̂(0)`` for eqs. (3)/(11)/(12),
    ``Θ̂(0)`` for eq. (15).

Independent set-ups can be run as one network (:meth:`Network.stack`,
:meth:`InitialState.stack`; split the result with
:meth:`lagproof.simulate.SimulationResult.select_agents`).  Integrating the closed loop is
:func:`lagproof.simulate.simulate`, which re-exports these names.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import sympy as sp

from lagproof._checks import real_array, real_scalar
from lagproof.controllers import GraphArrays, PlantTerms, solve_batched
from lagproof.graphs import LeaderGraph

__all__ = [
    "Disturbance",
    "FastPlant",
    "InitialState",
    "Network",
    "ReplicaDisturbance",
    "SinusoidDisturbance",
]


class Disturbance(Protocol):
    """``f(t) -> (N, n)`` disturbance torques of eq. (2)."""

    def __call__(self, t: float) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class ReplicaDisturbance:
    """``f(t) = gain ∘ sin(freq ∘ t + phase)`` with per-agent, per-joint arrays (M, n).

    The external disturbance ``f_i(t)`` of eq. (2) for the ``M`` agent rows of a batch of
    replicas (a cosine is a sine with phase ``π/2``, see :meth:`DisturbanceSpec.arrays`).
    Calling it at ``t`` returns the read-only (M, n) disturbance; the last two times are
    cached because RK4 evaluates each one twice.

    Parameters
    ----------
    gain : (M, n) array
        Amplitude of each agent's and joint's disturbance.
    freq : (M, n) array
        Angular frequency (rad/s).
    phase : (M, n) array
        Phase (rad).
    """

    gain: np.ndarray
    freq: np.ndarray
    phase: np.ndarray

    def __post_init__(self) -> None:
        shapes = {np.shape(self.gain), np.shape(self.freq), np.shape(self.phase)}
        if len(shapes) != 1 or len(next(iter(shapes))) != 2:
            raise ValueError(f"gain, freq, phase must share one (M, n) shape, got {shapes}")

    def __call__(self, t: float) -> np.ndarray:
        # the last two values are cached: RK4 evaluates t + h/2 twice, and each sample's
        # first stage is the previous sample's last (2 evaluations per step instead of 4)
        cache = self.__dict__.setdefault("_cache", {})
        v = cache.get(t)
        if v is None:
            v = self.gain * np.sin(self.freq * t + self.phase)
            v.setflags(write=False)
            if len(cache) >= 2:
                cache.pop(next(iter(cache)))
            cache[t] = v
        return v

    def sinusoid_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(gain, freq, phase)`` (M, n), for the compiled step of :mod:`lagproof.kernels`."""
        return tuple(  # type: ignore[return-value]
            np.ascontiguousarray(a, dtype=float) for a in (self.gain, self.freq, self.phase)
        )

    def select(self, rows: np.ndarray) -> ReplicaDisturbance:
        """The disturbance of some agents (rows)."""
        return ReplicaDisturbance(self.gain[rows], self.freq[rows], self.phase[rows])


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
        # the one evaluation of the sinusoidal disturbance (ReplicaDisturbance), on this
        # network's arrays
        ev = self.__dict__.get("_eval")
        if ev is None:
            ev = ReplicaDisturbance(*self.sinusoid_arrays())
            object.__setattr__(self, "_eval", ev)
        return np.array(ev(t))  # a writable copy, as before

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
