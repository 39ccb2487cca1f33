"""Settings, budget and failures of one simulation run (:func:`lagproof.simulate.simulate`).

Holds what :func:`lagproof.simulate.simulate` validates its keyword arguments into:

:class:`AdaptiveSettings`, :class:`SampledSettings`
    Everything that shapes the trajectory of an adaptive (``solve_ivp``, for the smooth
    law (14)+(15)) or a sampled-data run (zero-order hold + RK4, for the ``sgn``-laws (3),
    (11), (12)); :func:`simulation_settings` builds the one of the chosen mode.  A setting
    given as a string or ``None`` raises ``TypeError`` naming it.
:class:`SimulationBudget`
    ``max_evals`` plant evaluations (default :data:`DEFAULT_MAX_EVALS`) and an optional
    ``max_wall_time``, counted during a run (``_Meter``).
:class:`SimulationDiverged`, :class:`SimulationFailed`, :class:`SimulationBudgetExceeded`
    How a run stops: a non-finite state or one beyond ``state_bound`` (``_check_state``,
    naming the time and the agent), an integrator failure, a run over budget.

The defaults ``DEFAULT_*`` are read from :data:`lagproof.config.defaults`.  No equation of
the paper is computed here; every name is re-exported by :mod:`lagproof.simulate`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from lagproof._checks import positive_int, real_scalar
from lagproof.config import defaults
from lagproof.controllers import ControlLaw

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_MAX_EVALS",
    "DEFAULT_OUTPUT_DT",
    "DEFAULT_RTOL",
    "DEFAULT_SAMPLE_PERIOD",
    "DEFAULT_STATE_BOUND",
    "AdaptiveSettings",
    "SampledSettings",
    "SimulationBudget",
    "SimulationBudgetExceeded",
    "SimulationDiverged",
    "SimulationFailed",
    "simulation_settings",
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
