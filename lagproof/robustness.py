"""Robustness Monte Carlo of the distributed laws (3), (12) and (14)+(15).

Each *replica* is the scenario's network with perturbed

* initial conditions ``q(0), q̇(0)`` and estimator states (uniform offsets);
* plant parameters (masses, lengths of every link of every agent; relative uniform
  offsets) -- the unknown parameters law (14) adapts to;
* the model law (3)/(12) cancels: those laws use ``M_i, C_i, G_i`` exactly, so the
  controller is given its own parameters, relative offsets *from the plant's*;
* the disturbance of eq. (2): amplitude multiplier (``> 1`` goes beyond the bound
  ``f*`` of the nominal disturbance the adaptation of eq. (9) is tuned on) and
  frequency multiplier;
* the sampling period (an integer multiple ``hold`` of the base period ``h``);
* measurement noise on ``q`` and ``q̇`` (Gaussian, stated standard deviations);
* optionally a communication delay (neighbours' and leader's positions -- and, for
  law (14), velocities -- received ``d`` samples late).

Replicas run *together*: ``R`` replicas of an ``N``-agent network are one
block-diagonal network of ``R·N`` agents for the vectorised sampled-data engine
(:func:`lagproof.simulate.simulate`), in chunks of ``chunk_size`` replicas, so a Monte
Carlo costs about one big simulation.  Every random quantity of replica ``r`` is a
function of ``(seed, r)`` only -- drawn from ``np.random.default_rng([seed, r])``, and
the per-sample measurement noise from a counter-based hash of ``(seed, r, agent,
sample)`` -- so a replica's outcome does not depend on the chunking or on which other
replicas fail.

Several *law variants* (laws (3) and (12), or the same law with other gains, e.g. the
paper's and synthesised ones) run on the same draws (common random numbers), all
eqs. (3)/(12) variants of a chunk in one network
(:class:`lagproof.controllers.Eq3FamilyLaw` with per-agent gains and exponent).

Failures are counted, never dropped: a replica whose state becomes non-finite or
exceeds ``state_bound`` (:class:`lagproof.simulate.SimulationDiverged`) is recorded as
``"diverged"`` with the time, removed from its chunk, and the chunk's current
*segment* (``segment`` seconds, aligned with every ``hold``) is re-run without it;
a replica that ends above the settling threshold is ``"not_settled"``.

All laws are simulated in sampled-data mode (ZOH at ``hold · h``, RK4 between samples,
estimators advanced by forward Euler), as on a digital controller -- also law (14),
which the paper reproduction integrates adaptively.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse

from lagproof._atomic import atomic_path, atomic_write_text
from lagproof.controllers import (
    ControlLaw,
    GraphArrays,
    InformationUse,
)
from lagproof.dynamics import ArmParameters
from lagproof.laws import LawPlugin, get_law, registry, same_family
from lagproof.metrics import chattering_index, residual_error, settling_time
from lagproof.models import planar_arm
from lagproof.provenance import record
from lagproof.simulate import (
    FastPlant,
    InitialState,
    Network,
    SimulationDiverged,
    SimulationFailed,
    SimulationResult,
    simulate,
)

__all__ = [
    "STATUSES",
    "ClosedLoopMetrics",
    "DisturbanceSpec",
    "ImperfectController",
    "LawSpec",
    "MonteCarloResult",
    "MonteCarloSetup",
    "PerturbationRanges",
    "ReplicaDisturbance",
    "RunSettings",
    "closed_loop_metrics",
    "monte_carlo",
    "summarise",
    "write_montecarlo",
]

#: Replica outcomes: finished and settled, finished but not settled, blew up, other failure.
STATUSES = ("ok", "not_settled", "diverged", "failed")


# ------------------------------------------------------------------ metrics
@dataclass(frozen=True)
class ClosedLoopMetrics:
    """Tracking and effort metrics of one run (one replica or one candidate).

    Attributes
    ----------
    residual_q, residual_dq : float
        ``max |q_i − q0|`` and ``max |q̇_i − q̇0|`` over agents, joints and the last
        ``residual_fraction`` of the horizon (on the recorded samples).
    settling_time : float
        Worst (agents, joints) settling time of ``|q_i − q0|`` below ``settle_q``
        (:func:`lagproof.metrics.settling_time`; ``inf`` if not settled).
    chattering_tv : float
        Mean over agents and joints of the applied torque's total variation per second
        over the final ``fine_window`` (full rate; :func:`lagproof.metrics.chattering_index`).
    chattering_hf : float
        Mean share of that torque's energy above ``f_cut`` Hz.
    peak_torque : float
        ``max |τ_ij|`` over every applied sample of the run (or over the recorded samples
        when the run was not observed at full rate; see ``peak_exact``).
    peak_exact : bool
        Whether ``peak_torque`` covers every applied sample (``False``: a lower bound
        from the recorded samples only).
    """

    residual_q: float
    residual_dq: float
    settling_time: float
    chattering_tv: float
    chattering_hf: float
    peak_torque: float
    peak_exact: bool = True


def closed_loop_metrics(
    t: np.ndarray,
    err_q: np.ndarray,
    err_dq: np.ndarray,
    t_fine: np.ndarray | None,
    tau_fine: np.ndarray | None,
    peak_torque: float,
    settle_q: float = 0.05,
    residual_fraction: float = 0.1,
    f_cut: float = 5.0,
    peak_exact: bool = True,
) -> ClosedLoopMetrics:
    """:class:`ClosedLoopMetrics` from recorded errors and the full-rate final torque.

    Parameters
    ----------
    t : (T,) array
        Record times.
    err_q, err_dq : (T, ...) arrays
        ``q − q0``, ``q̇ − q̇0`` at the record times.
    t_fine, tau_fine : arrays or None
        Full-rate applied torque over the final window (``None``: chattering not measured,
        reported as NaN).
    peak_torque : float
        ``max |τ_ij|`` of the run, computed by the caller (see ``peak_exact``).
    settle_q, residual_fraction, f_cut : float
        Settling threshold (rad), residual window (fraction of the horizon), chattering
        cut-off (Hz).
    peak_exact : bool
        Whether ``peak_torque`` covers every applied sample.

    Returns
    -------
    ClosedLoopMetrics
        Residual position/velocity errors over the last ``residual_fraction`` of the
        record, worst settling time, chattering (NaN without ``t_fine``/``tau_fine``)
        and the peak torque.
    """
    res_q = residual_error(t, err_q, residual_fraction)
    res_dq = residual_error(t, err_dq, residual_fraction)
    st = settling_time(t, err_q, settle_q)
    if t_fine is not None and tau_fine is not None and t_fine.size >= 2:
        ch = chattering_index(t_fine, tau_fine, f_cut)
        tv, hf = float(ch.total_variation_per_s.mean()), float(ch.hf_energy_share.mean())
    else:
        tv = hf = float("nan")
    return ClosedLoopMetrics(
        residual_q=res_q.worst,
        residual_dq=res_dq.worst,
        settling_time=st.worst,
        chattering_tv=tv,
        chattering_hf=hf,
        peak_torque=float(peak_torque),
        peak_exact=bool(peak_exact),
    )


def result_metrics(
    r: SimulationResult, settle_q: float = 0.05, residual_fraction: float = 0.1, f_cut: float = 5.0
) -> ClosedLoopMetrics:
    """:func:`closed_loop_metrics` of a :class:`~lagproof.simulate.SimulationResult`.

    The peak torque is over the recorded samples (exact when ``record_every = 1``).

    Parameters
    ----------
    r : SimulationResult
        A finished run; its position/velocity tracking errors, full-rate final torque
        window (``t_fine``, ``tau_fine``) and recorded torque are used.
    settle_q : float
        Settling threshold on ``|q_i − q0|`` (rad).
    residual_fraction : float
        Final fraction of the horizon over which residual errors are taken.
    f_cut : float
        Chattering cut-off frequency (Hz).

    Returns
    -------
    ClosedLoopMetrics
        The metrics; ``peak_exact`` is true only for a sampled run recorded at every
        sample.
    """
    exact = r.mode == "sampled" and (r.t.size < 2 or np.isclose(r.t[1] - r.t[0], r.sample_period))
    return closed_loop_metrics(
        r.t,
        r.position_error,
        r.velocity_error,
        r.t_fine,
        r.tau_fine,
        float(np.abs(r.tau).max()),
        settle_q,
        residual_fraction,
        f_cut,
        peak_exact=bool(exact),
    )


# ------------------------------------------------------------- specifications
def _range(name: str, v: Any, integer: bool = False, nonneg: bool = True) -> tuple[float, float]:
    """A ``(lo, hi)`` range from a number or a pair (errors name the parameter)."""
    if isinstance(v, bool):
        raise ValueError(f"{name} must be a number or [lo, hi], got {v!r}")
    if isinstance(v, int | float | np.integer | np.floating):
        lo = hi = v
    elif isinstance(v, list | tuple) and len(v) == 2:
        lo, hi = v
    else:
        raise ValueError(f"{name} must be a number or [lo, hi], got {v!r}")
    for x in (lo, hi):
        if isinstance(x, bool) or not isinstance(x, int | float | np.integer | np.floating):
            raise ValueError(f"{name} must be a number or [lo, hi], got {v!r}")
        if not math.isfinite(float(x)):
            raise ValueError(f"{name} must be finite, got {v!r}")
        if integer and float(x) != int(x):
            raise ValueError(f"{name} must hold integers, got {v!r}")
    lo, hi = (int(lo), int(hi)) if integer else (float(lo), float(hi))
    if lo > hi:
        raise ValueError(f"{name}: lo > hi in {v!r}")
    if nonneg and lo < 0:
        raise ValueError(f"{name} must be >= 0, got {v!r}")
    return lo, hi


@dataclass(frozen=True)
class PerturbationRanges:
    """What each replica varies (module docstring); every default means "unperturbed".

    Parameters
    ----------
    initial_q, initial_dq, initial_est : float
        Half-widths of the uniform offsets added to every entry of ``q(0)`` (rad),
        ``q̇(0)`` (rad/s) and the estimator state ``f̂(0)`` / ``Θ̂(0)``.
    plant : float
        Relative half-width: each plant mass and length is ``nominal · (1 + U(−p, p))``
        (centres of mass and inertias follow as uniform rods, ``lc = l/2``, ``J = m lc²/3``).
    model : float
        Relative half-width of the errors of the parameters law (3)/(12) is given, relative
        to the plant's (ignored by law (14), which adapts).
    disturbance_scale, disturbance_freq : (lo, hi)
        Uniform per-replica multipliers of the disturbance amplitude and frequencies.
    hold : (lo, hi) of int
        Per-replica sampling period ``hold · h`` (uniform integer).
    noise_q, noise_dq : (lo, hi)
        Per-replica standard deviation of the Gaussian measurement noise (uniform).
    delay : (lo, hi) of int
        Per-replica communication delay in base samples ``h`` (uniform integer).
    """

    initial_q: float = 0.0
    initial_dq: float = 0.0
    initial_est: float = 0.0
    plant: float = 0.0
    model: float = 0.0
    disturbance_scale: tuple[float, float] = (1.0, 1.0)
    disturbance_freq: tuple[float, float] = (1.0, 1.0)
    hold: tuple[int, int] = (1, 1)
    noise_q: tuple[float, float] = (0.0, 0.0)
    noise_dq: tuple[float, float] = (0.0, 0.0)
    delay: tuple[int, int] = (0, 0)

    def __post_init__(self) -> None:
        for name in ("initial_q", "initial_dq", "initial_est", "plant", "model"):
            v = getattr(self, name)
            lo, _ = _range(name, v)
            object.__setattr__(self, name, float(lo))
        for name in ("plant", "model"):
            if getattr(self, name) >= 1:
                raise ValueError(f"{name} must be < 1 (relative errors keep parameters > 0)")
        for name in ("disturbance_scale", "disturbance_freq", "noise_q", "noise_dq"):
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        for name in ("hold", "delay"):
            object.__setattr__(self, name, _range(name, getattr(self, name), integer=True))
        if self.hold[0] < 1:
            raise ValueError(f"hold must be >= 1 (integer multiples of h), got {self.hold!r}")

    @classmethod
    def from_dict(cls, d: dict) -> PerturbationRanges:
        """From a ``[perturbations]`` table (unknown keys raise, naming them)."""
        allowed = {f.name for f in cls.__dataclass_fields__.values()}
        bad = set(d) - allowed
        if bad:
            raise ValueError(
                f"[perturbations]: unknown key(s) {sorted(bad)}; allowed: {sorted(allowed)}"
            )
        try:
            return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})
        except ValueError as exc:
            raise ValueError(f"[perturbations].{exc}") from exc

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class DisturbanceSpec:
    """``f_ij(t) = scale · amp_j · trig_j(freq_j t + phase_j · i)`` of eq. (2), ``i = 1..N``.

    Parameters
    ----------
    scale : float
    amp, freq, phase_per_agent : tuple of float (length n)
    kind : tuple of {"sin", "cos"}
    """

    scale: float
    amp: tuple[float, ...]
    freq: tuple[float, ...]
    phase_per_agent: tuple[float, ...]
    kind: tuple[str, ...]

    def __post_init__(self) -> None:
        n = len(self.amp)
        for name in ("freq", "phase_per_agent", "kind"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"[disturbance].{name} must have length {n} like amp")
        if any(k not in ("sin", "cos") for k in self.kind):
            raise ValueError(f"[disturbance].kind entries must be 'sin' or 'cos', got {self.kind}")
        vals = [self.scale, *self.amp, *self.freq, *self.phase_per_agent]
        if not all(math.isfinite(float(v)) for v in vals):
            raise ValueError("[disturbance] values must be finite")

    @property
    def n(self) -> int:
        """Joints."""
        return len(self.amp)

    def arrays(
        self, N: int, scale: float = 1.0, freq: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(gain, angular frequency, phase)`` arrays (N, n) with the given multipliers."""
        i = np.arange(1, N + 1, dtype=float)[:, None]
        shift = np.array([np.pi / 2 if k == "cos" else 0.0 for k in self.kind])
        gain = np.broadcast_to(scale * self.scale * np.asarray(self.amp, float), (N, self.n))
        w = np.broadcast_to(freq * np.asarray(self.freq, float), (N, self.n))
        return gain.copy(), w.copy(), np.asarray(self.phase_per_agent, float) * i + shift

    def bound(self) -> np.ndarray:
        """``f*_j = |scale · amp_j|`` (n,)."""
        return np.abs(self.scale * np.asarray(self.amp, float))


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


@dataclass(frozen=True)
class LawSpec:
    """The law and its gains, as the scenario file gives them.

    The law is any registered :class:`lagproof.laws.LawPlugin` (lagproof's ``"3"``,
    ``"12"``, ``"14"`` or a plugin's); its fields below are those of lagproof's own laws,
    ``params`` holds a plugin law's own ``[law]`` parameters.

    Parameters
    ----------
    equation : str
        A registered law name (:func:`lagproof.laws.law_names`).
    K1, K2, beta, K3 : (N, n) arrays or None
        Laws (3)/(12) (``K3`` default 0.5, as Example 1 prints none).
    gamma : float or None
        Adaptation gain of eq. (9).
    coupling : {"compact", "printed"}
    c1, Gamma, c2 : float or None
        Law (14)+(15) (``Gamma``: scalar, ``Γ_i = Gamma · I``).
    adaptation : {"rate", "printed"}
        Reading of eq. (9) for laws (3)/(12) (:class:`lagproof.controllers.Eq3Gains`).
    params : tuple of (str, float) pairs
        A plugin law's ``[law]`` parameters (its :attr:`~lagproof.laws.LawPlugin.parameters`).
    """

    equation: str
    K1: Any = None
    K2: Any = None
    beta: Any = None
    K3: Any = 0.5
    gamma: float | None = None
    coupling: str = "compact"
    c1: float | None = None
    Gamma: float | None = None
    c2: float | None = None
    adaptation: str = "rate"
    params: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        plugin = get_law(self.equation)
        if self.adaptation not in ("rate", "printed"):
            raise ValueError(f"adaptation must be 'rate' or 'printed', got {self.adaptation!r}")
        params = tuple(sorted((str(k), float(v)) for k, v in dict(self.params).items()))
        own = set(self.__dataclass_fields__)
        known = {k for p in registry().values() for k in p.parameters} - own
        for k, _ in params:  # a registered law's parameter (kept for with_equation)
            if k not in known:
                raise ValueError(
                    f"[law].{k} is not a parameter of a registered law "
                    f"(law {self.equation!r} takes {', '.join(plugin.parameters) or 'none'})"
                )
        object.__setattr__(self, "params", params)

    @property
    def plugin(self) -> LawPlugin:
        """The registered law (:mod:`lagproof.laws`)."""
        return get_law(self.equation)

    def value(self, key: str) -> Any:
        """A gain or parameter by its scenario key (``None`` when not given)."""
        if key in self.__dataclass_fields__ and key != "params":
            return getattr(self, key)
        return dict(self.params).get(key)

    def with_equation(self, equation: str) -> LawSpec:
        """The same gains under another law (validated when built)."""
        return replace(self, equation=str(equation))

    def check(self) -> None:
        """Raise ``ValueError`` naming every missing gain and parameter of this law."""
        plugin = self.plugin
        need = plugin.required
        missing = [k for k in need if self.value(k) is None]
        if missing:  # every missing key at once, each in its section
            where = [plugin.where(k) for k in need]
            gone = [plugin.where(k) for k in missing]
            raise ValueError(
                f"law ({self.equation}) needs {', '.join(where)}; missing: {', '.join(gone)}"
            )

    def build(self, R: int) -> ControlLaw:
        """The law for ``R`` stacked replicas (per-agent gains tiled)."""
        self.check()
        law = self.plugin.build(self, R)
        if not isinstance(law, ControlLaw):
            raise TypeError(
                f"law {self.equation!r}: build returned {type(law).__name__}, not a ControlLaw"
            )
        return law

    def n_estimates(self, n: int, d: int) -> int:
        """Estimator length per agent (``n`` for f̂, ``d`` for Θ̂)."""
        return self.plugin.n_estimates(n, d)


@dataclass(frozen=True)
class RunSettings:
    """Sampled-data simulation and metric settings.

    Parameters
    ----------
    horizon : float
        Seconds simulated.
    sample_period : float
        Base period ``h`` (s); replicas sample at ``hold · h``.
    substeps : int
        RK4 steps per base period.
    record_every : int
        Keep every k-th base sample for the error metrics.
    fine_window : float
        Final window (s) of full-rate torque for the chattering index.
    state_bound : float
        Blow-up bound on ``|q|``, ``|q̇|``, estimates.
    settle_q : float
        Settling threshold on ``|q_i − q0|`` (rad).
    residual_fraction : float
        Residual window as a fraction of the horizon.
    f_cut : float
        Chattering cut-off (Hz).
    segment : float
        Length (s) of the segments a chunk is advanced by (a failure re-runs one segment).
    """

    horizon: float = 60.0
    sample_period: float = 1e-3
    substeps: int = 1
    record_every: int = 50
    fine_window: float = 5.0
    state_bound: float = 1e4
    settle_q: float = 0.05
    residual_fraction: float = 0.1
    f_cut: float = 5.0
    segment: float = 10.0

    def __post_init__(self) -> None:
        for name in ("horizon", "sample_period", "fine_window", "state_bound", "settle_q"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (
                isinstance(v, int | float) and math.isfinite(v) and v > 0
            ):
                raise ValueError(f"[simulation].{name} must be a positive number, got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("substeps", "record_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"[simulation].{name} must be a positive integer, got {v!r}")
        if not 0 < self.residual_fraction <= 1:
            raise ValueError("[simulation].residual_fraction must be in (0, 1]")
        if not (self.f_cut > 0 and self.f_cut < 0.5 / self.sample_period):
            raise ValueError("[simulation].f_cut must be in (0, Nyquist of sample_period)")
        if not self.segment > 0:
            raise ValueError("[simulation].segment must be positive")
        samples = round(self.horizon / self.sample_period)
        least = 2 * self.record_every
        if samples < least:  # the metrics need a recorded trajectory
            raise ValueError(
                f"[simulation]: horizon {self.horizon:g} s is {samples} sample period(s) of "
                f"{self.sample_period:g} s; it must span at least 2 x record_every = "
                f"{least} of them ({least * self.sample_period:g} s)"
            )
        if abs(samples * self.sample_period - self.horizon) > 1e-9 * max(1.0, self.horizon):
            raise ValueError(
                f"[simulation]: horizon {self.horizon} is not a whole number of sample periods "
                f"{self.sample_period}"
            )


@dataclass(frozen=True, eq=False)
class MonteCarloSetup:
    """The nominal scenario a Monte Carlo perturbs.

    Parameters
    ----------
    params : sequence of ArmParameters
        Nominal plant parameters, one per agent (uniform rods: masses and lengths are
        perturbed, ``lc``, ``J`` follow).
    graph : GraphArrays
    leader : Leader
    disturbance : DisturbanceSpec or None
    initial : InitialState
        Nominal initial state for the setup's law.
    law : LawSpec
    settings : RunSettings
    initial_est : dict, optional
        Nominal estimator states per law equation (``{"14": (N, d) array}``) used when
        another law is run; default zeros.
    """

    params: tuple[ArmParameters, ...]
    graph: GraphArrays
    leader: Any
    disturbance: DisturbanceSpec | None
    initial: InitialState
    law: LawSpec
    settings: RunSettings = field(default_factory=RunSettings)
    initial_est: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        params = tuple(self.params)
        object.__setattr__(self, "params", params)
        if not params or any(not isinstance(p, ArmParameters) for p in params):
            raise ValueError("params must be a non-empty sequence of ArmParameters")
        if len({p.n for p in params}) != 1:
            raise ValueError("all arms must have the same number of links")
        if len(params) != self.graph.N:
            raise ValueError(f"graph has {self.graph.N} agents, params {len(params)}")
        if self.initial.q.shape != (self.N, self.n):
            raise ValueError(f"initial q must be ({self.N}, {self.n}), got {self.initial.q.shape}")
        if int(self.leader.n) != self.n:
            raise ValueError(f"leader has n = {self.leader.n}, arms n = {self.n}")
        if self.disturbance is not None and self.disturbance.n != self.n:
            raise ValueError(f"disturbance has n = {self.disturbance.n}, arms n = {self.n}")

    @property
    def N(self) -> int:
        """Agents per replica."""
        return len(self.params)

    @property
    def n(self) -> int:
        """Joints."""
        return self.params[0].n

    @property
    def d(self) -> int:
        """Grouped parameters per arm."""
        return planar_arm(self.n).numeric(self.params[0]).theta.shape[-1]

    def est0(self, equation: str) -> np.ndarray:
        """Nominal estimator state for ``equation``: the setup's own, a given one, or zeros."""
        p = self.law.with_equation(equation).n_estimates(self.n, self.d)
        if same_family(equation, self.law.equation):
            return np.asarray(self.initial.est, float)
        if equation in self.initial_est:
            est = np.asarray(self.initial_est[equation], float)
            if est.shape != (self.N, p):
                raise ValueError(f"initial_est[{equation!r}] must be ({self.N}, {p})")
            return est
        return np.zeros((self.N, p))


# ----------------------------------------------------------- the controller
#: Samples of measurement noise generated at once per replica (memory: block · agents · 2n).
NOISE_BLOCK = 500


class _BlockNoise:
    """Standard normals for (replica, agent, sample), a function of ``(seed, r, k)`` only.

    Block ``b = k // block`` of replica ``r`` is ``default_rng([seed, r, b])``'s
    ``standard_normal((block, N, m))``: cheap (one generator call per replica and block,
    not per sample) and independent of which other replicas share the chunk.
    """

    def __init__(
        self, seed: int, replicas: Sequence[int], N: int, m: int, block: int = NOISE_BLOCK
    ):
        self.seed, self.replicas, self.N, self.m, self.block = seed, list(replicas), N, m, block
        self.b: int | None = None
        self.buf: np.ndarray | None = None

    def __call__(self, k: int) -> np.ndarray:
        b = k // self.block
        if b != self.b:
            self.buf = np.concatenate(
                [
                    np.random.default_rng([self.seed, r, b]).standard_normal(
                        (self.block, self.N, self.m)
                    )
                    for r in self.replicas
                ],
                axis=1,
            )
            self.b = b
        return self.buf[k % self.block]


class _DelayedGraph:
    """``consensus_error`` with neighbours' and leader's values ``delay_i`` samples late.

    ``e_i(t) = Σ_j a_ij (x_i(t) − x_j(t − d_i)) + b_i0 (x_i(t) − x_0(t − d_i))``; before the
    history fills, the first value is held.  Successive calls within one controller
    evaluation (law (14) asks for positions, then velocities) use separate histories.
    """

    def __init__(self, graph: GraphArrays, delay: np.ndarray):
        self.graph = graph
        A = scipy.sparse.csr_matrix(graph.adjacency)
        self.b = np.asarray(graph.pinning, float)
        self.diag = np.asarray(graph.in_degree, float) + self.b
        self.delay = np.asarray(delay, dtype=int)
        self.D = int(self.delay.max(initial=0))
        self.groups = []
        for d in np.unique(self.delay):
            rows = np.flatnonzero(self.delay == d)
            self.groups.append((int(d), rows, A[rows]))
        self.hist: list[np.ndarray] = []
        self.hist0: list[np.ndarray] = []
        self.k = 0
        self.slot = 0

    @property
    def N(self) -> int:
        return self.graph.N

    @property
    def pinning(self) -> np.ndarray:
        return self.graph.pinning

    def begin(self, k: int) -> None:
        self.k, self.slot = k, 0

    def consensus_error(self, x: np.ndarray, x0: np.ndarray) -> np.ndarray:
        s, L = self.slot, self.D + 1
        self.slot += 1
        x0 = np.asarray(x0, float)
        if s == len(self.hist):  # first call: the history before t = 0 holds the first value
            self.hist.append(np.repeat(x[None], L, axis=0))
            self.hist0.append(np.repeat(x0[None], L, axis=0))
        H, H0 = self.hist[s], self.hist0[s]
        H[self.k % L] = x
        H0[self.k % L] = x0
        out = self.diag[:, None] * x
        for d, rows, Ad in self.groups:
            j = max(self.k - d, 0) % L  # sample k - d (position 0 still holds k = 0 early on)
            out[rows] -= Ad @ H[j] + self.b[rows, None] * H0[j]
        return out

    def printed_eq3_error(self, q: np.ndarray, q0: np.ndarray) -> np.ndarray:
        raise ValueError("communication delay is implemented for the compact coupling only")

    def state(self) -> dict:
        return {"hist": [h.copy() for h in self.hist], "hist0": [h.copy() for h in self.hist0]}

    def restore(self, st: dict, rows: np.ndarray) -> None:
        self.hist = [h[:, rows].copy() for h in st["hist"]]
        self.hist0 = [h.copy() for h in st["hist0"]]


class ImperfectController(ControlLaw):
    """A law evaluated as a digital controller sees it: own model, noisy, delayed data.

    At every sample the inner law gets the *measured* state ``q + n_q``, ``q̇ + n_q̇``
    (Gaussian, per-agent standard deviations; counter-based noise, see the module
    docstring), model terms ``M, C q̇, G`` computed from its own parameters at the
    measured state (law (3)/(12) cancel them exactly), and a graph whose coupling uses
    neighbours' values ``delay_i`` samples late.  It also records the peak applied torque.
    Evaluations repeated at the same instant and state (segment boundaries) return the
    cached output, so noise and histories advance once per sample.

    Parameters
    ----------
    inner : ControlLaw
    model : FastPlant or None
        The controller's model (``None``: the plant's own terms).
    noise_q, noise_dq : (M,) arrays
        Noise standard deviations per agent.
    delay : (M,) int array
        Delay per agent in base samples.
    hold : (M,) int array
        Sampling period per agent in base samples (for the peak torque).
    noise : _BlockNoise or None
        Source of the standard normals (``None``: no noise).
    graph : GraphArrays
        The stacked graph (for the delayed coupling).
    """

    discontinuous = True

    def __init__(
        self,
        inner: ControlLaw,
        model: FastPlant | None,
        noise_q: np.ndarray,
        noise_dq: np.ndarray,
        delay: np.ndarray,
        hold: np.ndarray,
        noise: _BlockNoise | None,
        graph: GraphArrays,
    ):
        self.inner, self.model = inner, model
        self.equation = inner.equation
        self.estimate_name = inner.estimate_name
        self.noise_q = np.asarray(noise_q, float)[:, None]
        self.noise_dq = np.asarray(noise_dq, float)[:, None]
        self.noisy = noise is not None and bool(
            np.any(self.noise_q > 0) or np.any(self.noise_dq > 0)
        )
        self.hold = np.asarray(hold, dtype=int)
        self.every_sample = bool(np.all(self.hold == 1))
        self.noise = noise
        self.delayed = _DelayedGraph(graph, delay) if np.any(np.asarray(delay) > 0) else None
        self.k = 0
        self.cache: tuple | None = None
        self.peak = np.zeros(len(self.hold))

    def n_estimates(self, n: int, d: int) -> int:
        return self.inner.n_estimates(n, d)

    def check(self, N: int, n: int, d: int) -> None:
        self.inner.check(N, n, d)

    @property
    def information_claimed(self) -> InformationUse:
        return self.inner.information_claimed

    @property
    def information_needed(self) -> InformationUse:
        return self.inner.information_needed

    def evaluate(self, t, q, dq, est, leader, graph, terms, plant):
        """Inner law at the measured state with the controller's model (class docstring)."""
        c = self.cache
        if c is not None and c[0] == t and np.array_equal(c[1], q) and np.array_equal(c[2], dq):
            return c[3], c[4]
        k = self.k
        if self.noisy:
            z = self.noise(k)
            n = q.shape[1]
            qm = q + self.noise_q * z[:, :n]
            dqm = dq + self.noise_dq * z[:, n:]
        else:
            qm, dqm = q, dq
        model = self.model if self.model is not None else plant
        if self.model is not None or self.noisy:
            terms = model.terms(qm, dqm)
        g = graph
        if self.delayed is not None:
            self.delayed.begin(k)
            g = self.delayed
        tau, dest = self.inner.evaluate(t, qm, dqm, est, leader, g, terms, model)
        if self.every_sample:
            np.maximum(self.peak, np.abs(tau).max(axis=1), out=self.peak)
        else:  # only the agents sampling now apply the new torque
            due = (k % self.hold) == 0
            self.peak[due] = np.maximum(self.peak[due], np.abs(tau[due]).max(axis=1))
        self.cache = (t, q.copy(), dq.copy(), tau, dest)
        self.k = k + 1
        return tau, dest

    def state(self) -> dict:
        """Snapshot (for re-running a segment)."""
        return {
            "k": self.k,
            "cache": self.cache,
            "peak": self.peak.copy(),
            "delayed": None if self.delayed is None else self.delayed.state(),
        }

    def restore(self, st: dict, rows: np.ndarray) -> None:
        """Restore a snapshot restricted to agent ``rows`` (the survivors)."""
        self.k = st["k"]
        c = st["cache"]
        self.cache = None if c is None else (c[0], c[1][rows], c[2][rows], c[3][rows], c[4][rows])
        self.peak = st["peak"][rows].copy()
        if self.delayed is not None and st["delayed"] is not None:
            self.delayed.restore(st["delayed"], rows)


# --------------------------------------------------------------- the draws
def _perturbed(p: ArmParameters, rng: np.random.Generator, w: float) -> ArmParameters:
    """Masses and lengths times ``1 + U(−w, w)`` (uniform rods)."""
    if w == 0:
        return p
    m = np.asarray(p.m) * (1 + rng.uniform(-w, w, p.n))
    l = np.asarray(p.l) * (1 + rng.uniform(-w, w, p.n))
    return ArmParameters.uniform_rods(m, l, g=p.g)


@dataclass(frozen=True, eq=False)
class _Draw:
    """Everything random about one replica (a function of ``(seed, replica)``)."""

    replica: int
    q0: np.ndarray
    dq0: np.ndarray
    est0: dict
    plant: tuple[ArmParameters, ...]
    model: tuple[ArmParameters, ...]
    dist_scale: float
    dist_freq: float
    hold: int
    noise_q: float
    noise_dq: float
    delay: int
    plant_error: float
    model_error: float

    def row(self) -> dict:
        return {
            "replica": self.replica,
            "disturbance_scale": self.dist_scale,
            "disturbance_freq": self.dist_freq,
            "hold": self.hold,
            "noise_q": self.noise_q,
            "noise_dq": self.noise_dq,
            "delay": self.delay,
            "plant_error_max": self.plant_error,
            "model_error_max": self.model_error,
            "initial_q_offset_max": float(np.abs(self.q0).max()),
            "initial_dq_offset_max": float(np.abs(self.dq0).max()),
        }


def _rel_err(a: Sequence[ArmParameters], b: Sequence[ArmParameters]) -> float:
    x = np.array([[*p.m, *p.l] for p in a])
    y = np.array([[*p.m, *p.l] for p in b])
    return float(np.abs(x / y - 1).max())


def _draw(setup: MonteCarloSetup, ranges: PerturbationRanges, seed: int, r: int) -> _Draw:
    rng = np.random.default_rng([seed, r])
    N, n, pr = setup.N, setup.n, ranges
    q0 = rng.uniform(-1, 1, (N, n)) * pr.initial_q
    dq0 = rng.uniform(-1, 1, (N, n)) * pr.initial_dq
    # one offset array per estimator kind, so law (3) and law (14) see the same q, q̇ draws
    e_n = rng.uniform(-1, 1, (N, n)) * pr.initial_est
    e_d = rng.uniform(-1, 1, (N, setup.d)) * pr.initial_est
    plant = tuple(_perturbed(p, rng, pr.plant) for p in setup.params)
    model = tuple(_perturbed(p, rng, pr.model) for p in plant)
    ds = float(rng.uniform(*pr.disturbance_scale))
    df = float(rng.uniform(*pr.disturbance_freq))
    hold = int(rng.integers(pr.hold[0], pr.hold[1] + 1))
    nq = float(rng.uniform(*pr.noise_q))
    ndq = float(rng.uniform(*pr.noise_dq))
    delay = int(rng.integers(pr.delay[0], pr.delay[1] + 1))
    return _Draw(
        r,
        q0,
        dq0,
        {"n": e_n, "d": e_d},
        plant,
        model,
        ds,
        df,
        hold,
        nq,
        ndq,
        delay,
        _rel_err(plant, setup.params),
        _rel_err(model, plant),
    )


# ----------------------------------------------------------------- running
@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Rows (one per replica and law) and the run's summary.

    Attributes
    ----------
    rows : list of dict
        Inputs (drawn perturbations) and outputs (:class:`ClosedLoopMetrics` fields,
        ``status``, ``t_fail``, ``message``) of every replica; failures included.
    summary : dict
        :func:`summarise` of the rows, per law, plus settings and timings.
    corrections : dict
        Variant name → names of the corrections of the printed law it ran
        (:func:`lagproof.controllers.law_corrections`; also recorded to every enclosing
        :func:`lagproof.provenance.collecting` scope).
    """

    rows: list
    summary: dict
    corrections: dict = field(default_factory=dict)


def _lcm(a: int, b: int) -> int:
    return a * b // math.gcd(a, b)


def _segments(settings: RunSettings, holds: Sequence[int]) -> list[tuple[int, int]]:
    """Segment boundaries in base samples, each a multiple of every hold."""
    h = settings.sample_period
    K = round(settings.horizon / h)
    m = settings.record_every  # boundaries on the record grid are recorded by both segments
    for x in set(holds):
        m = _lcm(m, int(x))
    seg = max(m, round(settings.segment / h) // m * m)
    bounds = [*range(0, K, seg), K]
    return list(itertools.pairwise(bounds))


@dataclass(frozen=True, eq=False)
class _Unit:
    """One replica under one law variant: a block of N agents of a chunk."""

    draw: _Draw
    variant: str
    law: LawSpec
    group: str


def _stacked_law(units: Sequence[_Unit], N: int) -> ControlLaw:
    """One law for every unit: a family's stack (eqs. (3)/(12): Eq3FamilyLaw, per-agent
    gains and power), else the unit law built for the chunk's replicas."""
    specs = [u.law for u in units]
    plugin = specs[0].plugin
    if plugin.stack is not None:
        return plugin.stack(specs, N)
    return specs[0].build(len(units))


def _run_chunk(
    setup: MonteCarloSetup,
    units: list[_Unit],
    seed: int,
    progress: Callable[[int], None] | None,
) -> list[dict]:
    """Simulate one chunk of units together (one block-diagonal network); one row per unit."""
    st = setup.settings
    N, n = setup.N, setup.n
    arm = planar_arm(n)
    plugin = units[0].law.plugin
    est_kind = "n" if plugin.estimates == "joints" else "d"
    h = st.sample_period
    alive = list(range(len(units)))
    fails: dict[int, tuple[str, float, str]] = {}
    q = np.concatenate([setup.initial.q + u.draw.q0 for u in units])
    dq = np.concatenate([setup.initial.dq + u.draw.dq0 for u in units])
    est = np.concatenate([setup.est0(u.law.equation) + u.draw.est0[est_kind] for u in units])
    rec: list[tuple] = []
    ctrl_state = None
    built: tuple | None = None

    def rows_of(idx: list[int]) -> np.ndarray:
        return np.concatenate([np.arange(i * N, (i + 1) * N) for i in idx] or [np.zeros(0, int)])

    def build(idx: list[int]) -> tuple[Network, ImperfectController, np.ndarray]:
        us = [units[i] for i in idx]
        ds = [u.draw for u in us]
        R = len(ds)
        A = scipy.sparse.block_diag([setup.graph.adjacency] * R, format="csr").toarray()
        b = np.tile(setup.graph.pinning, R)
        graph = GraphArrays(A, b)
        dist = None
        if setup.disturbance is not None:
            parts = [setup.disturbance.arrays(N, d.dist_scale, d.dist_freq) for d in ds]
            dist = ReplicaDisturbance(*(np.concatenate([p[k] for p in parts]) for k in range(3)))
        plant = arm.numeric([p for d in ds for p in d.plant])
        net = Network(plant, graph, dist)
        model = None
        if plugin.uses_model and any(
            m is not p for d in ds for m, p in zip(d.model, d.plant, strict=True)
        ):
            model = FastPlant(arm.numeric([p for d in ds for p in d.model]))
        rep = lambda v: np.repeat(np.asarray(v), N)  # noqa: E731
        hold = rep([d.hold for d in ds]).astype(int)
        ctrl = ImperfectController(
            _stacked_law(us, N),
            model,
            rep([d.noise_q for d in ds]),
            rep([d.noise_dq for d in ds]),
            rep([d.delay for d in ds]).astype(int),
            hold,
            _BlockNoise(seed, [d.replica for d in ds], N, 2 * n),
            graph,
        )
        return net, ctrl, hold

    segs = _segments(st, [u.draw.hold for u in units])
    K = segs[-1][1]
    # progress in replicas: each finished segment reports the share of the run it covered,
    # for the units still alive; the chunk's total is topped up to len(units) at the end
    reported = 0.0

    def report(x: float) -> None:
        nonlocal reported
        if progress is not None and x > 0:
            reported += x
            progress(x)

    k_fine = K - round(st.fine_window / h)
    for a, b in segs:
        while alive:
            if built is None or built[0] != alive:
                net, ctrl, hold = build(alive)
                built = (list(alive), net, ctrl, hold)
            _, net, ctrl, hold = built
            if ctrl_state is not None:
                ctrl.restore(ctrl_state[0], ctrl_state[1])
            fw = (b - max(a, k_fine)) * h if b > k_fine else None
            try:
                res = simulate(
                    net,
                    ctrl,
                    setup.leader,
                    InitialState(q, dq, est),
                    b * h,
                    t_start=a * h,
                    mode="sampled",
                    sample_period=h,
                    substeps=st.substeps,
                    record_every=st.record_every,
                    hold=hold,
                    fine_window=fw,
                    state_bound=st.state_bound,
                )
            except (SimulationDiverged, SimulationFailed, FloatingPointError) as exc:
                agent = getattr(exc, "agent", 0)
                i = alive[agent // N]
                kind = "diverged" if isinstance(exc, SimulationDiverged) else "failed"
                t_fail = float(getattr(exc, "t", a * h))
                if isinstance(exc, SimulationDiverged):
                    # name the agent within its replica (1-based, as the paper numbers agents),
                    # not its row in the stacked network of the chunk
                    msg = (
                        f"simulation diverged at t = {exc.t:.6g} s, agent {agent % N + 1} of "
                        f"{N} (1-based) in replica {units[i].draw.replica}: {exc.reason}"
                    )
                else:
                    msg = str(exc)
                fails[i] = (kind, t_fail, msg)
                keep = [j for j in range(len(alive)) if j != agent // N]
                rows = rows_of(keep)
                q, dq, est = q[rows], dq[rows], est[rows]
                if ctrl_state is not None:  # first segment: the rebuilt controller is fresh
                    ctrl_state = (ctrl_state[0], ctrl_state[1][rows])
                alive = [alive[j] for j in keep]
                report(1 - a / K)  # the failed unit is done
                continue
            rec.append(
                (
                    list(alive),
                    res.t,
                    res.position_error,
                    res.velocity_error,
                    res.t_fine,
                    res.tau_fine,
                )
            )
            q, dq, est = res.q[-1], res.dq[-1], res.estimates[-1]
            ctrl_state = (ctrl.state(), np.arange(q.shape[0]))
            report(len(alive) * (b - a) / K)
            break
    # assemble per unit
    out = []
    for i, u in enumerate(units):
        row = {
            "law": u.law.equation,
            "variant": u.variant,
            "group": u.group,
            **u.draw.row(),
            "sample_period": u.draw.hold * h,
        }
        if i in fails:
            kind, t_fail, msg = fails[i]
            nan = {f: float("nan") for f in ClosedLoopMetrics.__dataclass_fields__}
            row.update(status=kind, t_fail=t_fail, message=msg, **nan)
            row["peak_exact"] = False
            out.append(row)
            continue
        ts, eq, edq, tf, tauf = [], [], [], [], []
        for idx, t_r, eq_r, edq_r, tf_r, tauf_r in rec:
            j = idx.index(i)
            sl = slice(j * N, (j + 1) * N)
            # a boundary on the record grid is recorded by both segments: keep it once
            first = 1 if ts and np.isclose(t_r[0], ts[-1][-1], rtol=0, atol=1e-9) else 0
            ts.append(t_r[first:])
            eq.append(eq_r[first:, sl])
            edq.append(edq_r[first:, sl])
            if tf_r is not None:
                f0 = 1 if tf and np.isclose(tf_r[0], tf[-1][-1], rtol=0, atol=1e-9) else 0
                tf.append(tf_r[f0:])
                tauf.append(tauf_r[f0:, sl])
        _, _, ctrl, _ = built
        j = built[0].index(i)
        m = closed_loop_metrics(
            np.concatenate(ts),
            np.concatenate(eq),
            np.concatenate(edq),
            np.concatenate(tf) if tf else None,
            np.concatenate(tauf) if tauf else None,
            float(ctrl.peak[j * N : (j + 1) * N].max()),
            st.settle_q,
            st.residual_fraction,
            st.f_cut,
        )
        status = "ok" if math.isfinite(m.settling_time) else "not_settled"
        row.update(status=status, t_fail=float("nan"), message="", **asdict(m))
        out.append(row)
    report(len(units) - reported)
    return out


def _chunk_in_worker(
    setup: MonteCarloSetup, units: list[_Unit], seed: int, queue: Any
) -> tuple[list, float]:
    """:func:`_run_chunk` in a worker process, its progress sent through ``queue``.

    Returns the rows and the worker's CPU seconds for them.
    """
    c0 = time.process_time()
    rows = _run_chunk(setup, units, seed, None if queue is None else queue.put)
    return rows, time.process_time() - c0


def _run_parallel(
    setup: MonteCarloSetup,
    jobs: list[list[_Unit]],
    seed: int,
    progress: Callable[[float], None] | None,
    workers: int,
) -> tuple[list[dict], float]:
    """The chunks on ``workers`` processes (spawned: nothing of this process is shared).

    Returns the rows and the workers' CPU seconds.

    The rows do not depend on where a chunk runs (the draws and the noise are functions of
    the seed and the replica only), so the result equals the sequential one.
    """
    import concurrent.futures as cf
    import multiprocessing as mp
    import queue as queue_mod

    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager:
        q = manager.Queue() if progress is not None else None
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = [pool.submit(_chunk_in_worker, setup, units, seed, q) for units in jobs]
            pending = set(futures)
            while pending:
                _, pending = cf.wait(pending, timeout=0.2)
                while q is not None:
                    try:
                        progress(q.get_nowait())
                    except queue_mod.Empty:
                        break
            rows: list[dict] = []
            cpu = 0.0
            for f in futures:
                r, c = f.result()
                rows += r
                cpu += c
        while q is not None:
            try:
                progress(q.get_nowait())
            except queue_mod.Empty:
                break
    return rows, cpu


def monte_carlo(
    setup: MonteCarloSetup,
    ranges: PerturbationRanges | Sequence[PerturbationRanges],
    replicas: int,
    laws: Sequence[str] | None = None,
    seed: int = 0,
    chunk_size: int = 500,
    progress: Callable[[int], None] | None = None,
    variants: dict[str, LawSpec] | None = None,
    groups: Sequence[str] | None = None,
    workers: int = 1,
) -> MonteCarloResult:
    """Run ``replicas`` perturbed replicas of ``setup`` under each law (module docstring).

    Parameters
    ----------
    setup : MonteCarloSetup
    ranges : PerturbationRanges or sequence of them
        One for all replicas, or one per replica (e.g. one perturbation family per group).
    replicas : int
    laws : sequence of {"3", "12", "14"}, optional
        Default: the setup's law.  Every law sees the same draws (common random numbers).
    seed : int
        Non-negative.
    chunk_size : int
        Replicas simulated together as one block-diagonal network (memory: the dense
        adjacency of ``chunk_size · variants · N`` agents).  ``1``: one after another.
    progress : callable, optional
        Called with the number of rows finished (fractional: each finished segment of a
        chunk reports the share of the horizon it covered for its live rows).
    variants : dict of name -> LawSpec, optional
        Instead of ``laws``: named laws with their own gains (e.g. the paper's and
        synthesised gains under laws (3) and (12)).  All eqs. (3)/(12) variants of a chunk
        run in *one* network (:class:`lagproof.controllers.Eq3FamilyLaw`, per-agent gains and
        exponent); law (14) variants run separately.
    groups : sequence of str, optional
        A label per replica (e.g. its perturbation family), copied into the rows.
    workers : int
        Processes the chunks run on (``1``: this process).  With ``workers > 1`` the
        replicas are split into at least ``workers`` chunks (each at most ``chunk_size``);
        the rows are the same whatever the split.

    Returns
    -------
    MonteCarloResult
    """
    if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 1:
        raise ValueError(f"replicas must be a positive integer, got {replicas!r}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if workers > 1:  # at least one chunk per worker
        chunk_size = min(chunk_size, -(-replicas // workers))
    per = [ranges] * replicas if isinstance(ranges, PerturbationRanges) else list(ranges)
    if len(per) != replicas or not all(isinstance(r, PerturbationRanges) for r in per):
        raise ValueError(f"ranges must be PerturbationRanges or {replicas} of them")
    groups = [""] * replicas if groups is None else [str(g) for g in groups]
    if len(groups) != replicas:
        raise ValueError(f"groups must have {replicas} labels, got {len(groups)}")
    if variants is None:
        laws = [setup.law.equation] if laws is None else [str(x) for x in laws]
        for eq in laws:
            get_law(eq, "law")
        variants = {eq: setup.law.with_equation(eq) for eq in laws}
    elif laws is not None:
        raise ValueError("give laws or variants, not both")
    if not variants:
        raise ValueError("variants is empty")
    for name, spec in variants.items():
        if not isinstance(spec, LawSpec):
            raise ValueError(f"variant {name!r} must be a LawSpec")
        spec.check()
        delayed = any(r.delay[1] for r in per)
        if spec.plugin.family == "eq3" and spec.coupling == "printed" and delayed:
            raise ValueError("delay: the printed coupling reading has no delayed form")
    # provenance by construction: the workers run these laws, the parent records them
    used = {name: spec.build(1).corrections(setup.graph) for name, spec in variants.items()}
    record(*(c for cs in used.values() for c in cs))
    # chunk groups: the variants of one law family (eqs. (3)/(12)) that share gamma,
    # coupling and adaptation run as one stacked law; every other variant on its own
    fams: dict[tuple, list] = {}
    for k, v in variants.items():
        if v.plugin.family is not None:
            key = (v.plugin.family, v.gamma, v.coupling, v.adaptation)
            fams.setdefault(key, []).append((k, v))
    alone = [[(k, v)] for k, v in variants.items() if v.plugin.family is None]
    batches = list(fams.values()) + alone
    t0, c0 = time.perf_counter(), time.process_time()
    draws = [_draw(setup, per[r], seed, r) for r in range(replicas)]
    jobs = [
        [
            _Unit(d, name, spec, groups[d.replica])
            for d in draws[s : s + chunk_size]
            for name, spec in batch
        ]
        for batch in batches
        for s in range(0, replicas, chunk_size)
    ]
    worker_cpu = 0.0
    if workers > 1 and len(jobs) > 1:
        rows, worker_cpu = _run_parallel(setup, jobs, seed, progress, min(workers, len(jobs)))
    else:
        rows = []
        for units in jobs:
            rows += _run_chunk(setup, units, seed, progress)
    order = {k: i for i, k in enumerate(variants)}
    rows.sort(key=lambda r: (order[r["variant"]], r["replica"]))
    summary = summarise(rows)
    summary.update(
        replicas=replicas,
        seed=seed,
        chunk_size=chunk_size,
        workers=workers,
        perturbations=per[0].to_dict()
        if len({id(r) for r in per}) == 1
        else [r.to_dict() for r in per],
        settings=asdict(setup.settings),
        wall_seconds=round(time.perf_counter() - t0, 3),
        cpu_seconds=round(time.process_time() - c0 + worker_cpu, 3),
    )
    return MonteCarloResult(
        rows, summary, {k: tuple(sorted(c.name for c in v)) for k, v in used.items()}
    )


_METRICS = (
    "residual_q",
    "residual_dq",
    "settling_time",
    "chattering_tv",
    "chattering_hf",
    "peak_torque",
)
_QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0)


def _dist(rs: Sequence[dict]) -> dict:
    counts = {s: sum(r["status"] == s for r in rs) for s in STATUSES}
    fin = [r for r in rs if r["status"] in ("ok", "not_settled")]
    dist = {}
    for m in _METRICS:
        v = np.array([r[m] for r in fin], float)
        v = v[np.isfinite(v)]
        dist[m] = (
            None
            if v.size == 0
            else {f"q{int(q * 100):02d}": float(f"{np.quantile(v, q):.6g}") for q in _QUANTILES}
            | {"mean": float(f"{v.mean():.6g}"), "n": int(v.size)}
        )
    return {"replicas": len(rs), "counts": counts, "distributions": dist}


def summarise(rows: Sequence[dict]) -> dict:
    """Per variant (law): outcome counts and quantiles of each metric over finished replicas.

    Settling-time quantiles are over the settled replicas (``not_settled`` counted apart);
    nothing is dropped silently: ``counts`` always adds up to the replicas run.  With
    group labels, the same per group (``"groups"``).

    Parameters
    ----------
    rows : sequence of dict
        Replica rows as in :attr:`MonteCarloResult.rows`: each has ``variant``, ``law``,
        ``group``, ``status`` (one of :data:`STATUSES`) and the :class:`ClosedLoopMetrics`
        fields.

    Returns
    -------
    dict
        ``{"laws": {variant: {"law", "replicas", "counts", "distributions"}}}`` where
        ``distributions`` maps each metric to its quantiles ``q00..q100``, ``mean`` and
        ``n`` (``None`` when no finished replica has a finite value), plus ``"groups"``
        (the same per group label) when the rows carry group labels.
    """
    out: dict = {"laws": {}}
    for v in dict.fromkeys(r["variant"] for r in rows):
        rs = [r for r in rows if r["variant"] == v]
        out["laws"][v] = {"law": rs[0]["law"], **_dist(rs)}
        labels = list(dict.fromkeys(r["group"] for r in rs))
        if labels != [""]:
            out.setdefault("groups", {})[v] = {
                g: _dist([r for r in rs if r["group"] == g]) for g in labels
            }
    return out


def write_montecarlo(result: MonteCarloResult, outdir: Path | str) -> tuple[Path, Path]:
    """Write ``replicas.parquet`` (one row per replica and law) and ``summary.json`` atomically.

    Parameters
    ----------
    result : MonteCarloResult
        Output of :func:`monte_carlo`.
    outdir : path-like
        Output directory, created if missing; existing files of the same names are
        replaced (temp file then rename).

    Returns
    -------
    tuple of Path
        ``(replicas.parquet, summary.json)`` paths written.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    cols = list(result.rows[0]) if result.rows else []
    table = pa.table({c: [r[c] for r in result.rows] for c in cols})
    target = outdir / "replicas.parquet"
    # a fresh temporary name (mkstemp, O_EXCL): never a path planted in the folder
    with atomic_path(target) as tmp:
        pq.write_table(table, tmp)
    s = atomic_write_text(outdir / "summary.json", json.dumps(result.summary, indent=1) + "\n")
    return target, s
