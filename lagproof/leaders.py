"""Leader trajectories ``q0(t)``, ``q̇0(t)``, ``q̈0(t)`` for the tracking laws of Sect. 3.

The paper assumes (Sect. 2) that every follower knows the leader's velocity and
acceleration and that only the pinned followers (``b_i0 > 0``) know ``q0``.  A
leader object therefore returns all three signals; which follower may use which
signal is declared by the control laws (:mod:`lagproof.controllers`).

Two kinds are provided: :class:`SinusoidLeader` (analytic, exact derivatives;
both examples of Sect. 4 are of this kind) and :class:`FunctionLeader` (wraps
user callables; missing derivatives are taken by central differences with a
stated step).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from lagproof._checks import real_array, real_scalar

__all__ = ["FunctionLeader", "Leader", "LeaderSignals", "SinusoidLeader"]

#: Unit round-off of float64, for the finite-difference steps of :class:`FunctionLeader`.
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True, eq=False)
class LeaderSignals:
    """The leader's position, velocity and acceleration at one or several times.

    Attributes
    ----------
    q0, dq0, ddq0 : ndarray, shape (n,) or (T, n)
    """

    q0: np.ndarray
    dq0: np.ndarray
    ddq0: np.ndarray


@runtime_checkable
class Leader(Protocol):
    """Anything with a joint count ``n`` and ``signals(t) -> LeaderSignals``."""

    @property
    def n(self) -> int: ...

    def signals(self, t: float | np.ndarray) -> LeaderSignals: ...


def _vector(name: str, value: object, n: int | None = None) -> np.ndarray:
    arr = np.atleast_1d(real_array(name, value))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D sequence, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} must have length {n}, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class SinusoidLeader:
    """``q0_k(t) = offset_k + amp_k sin(freq_k t + phase_k)`` for each joint ``k``.

    A cosine is a sine with phase ``π/2`` (see :meth:`from_spec`).  Derivatives
    are exact: ``q̇0_k = amp_k freq_k cos(·)``, ``q̈0_k = −amp_k freq_k² sin(·)``.

    Parameters
    ----------
    amp, freq, phase, offset : sequence of float, length n
        Amplitudes (rad), angular frequencies (rad/s), phases (rad), offsets (rad).
    """

    amp: np.ndarray
    freq: np.ndarray
    phase: np.ndarray = field(default=None)  # type: ignore[assignment]
    offset: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        amp = _vector("amp", self.amp)
        n = amp.shape[0]
        object.__setattr__(self, "amp", amp)
        object.__setattr__(self, "freq", _vector("freq", self.freq, n))
        for name in ("phase", "offset"):
            value = getattr(self, name)
            object.__setattr__(
                self, name, _vector(name, np.zeros(n) if value is None else value, n)
            )

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.amp.shape[0])

    @classmethod
    def from_spec(cls, spec: Mapping[str, object]) -> SinusoidLeader:
        """Build from a ``paper_repro.data`` leader entry (``amp, freq, offset, kind``).

        ``kind`` is a per-joint tuple of ``"sin"`` / ``"cos"``.
        """
        kinds = tuple(spec["kind"])  # type: ignore[arg-type]
        bad = [k for k in kinds if k not in ("sin", "cos")]
        if bad:
            raise ValueError(f"spec['kind'] entries must be 'sin' or 'cos', got {bad}")
        phase = [np.pi / 2 if k == "cos" else 0.0 for k in kinds]
        return cls(
            amp=spec["amp"],
            freq=spec["freq"],
            phase=phase,  # type: ignore[arg-type]
            offset=spec.get("offset", np.zeros(len(kinds))),
        )  # type: ignore[arg-type]

    def signals(self, t: float | np.ndarray) -> LeaderSignals:
        """``q0, q̇0, q̈0`` at time(s) ``t``; shape ``(n,)`` for scalar ``t`` else ``(T, n)``."""
        t_arr = np.asarray(t, dtype=float)
        arg = np.multiply.outer(t_arr, self.freq) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        return LeaderSignals(
            q0=self.offset + self.amp * s,
            dq0=self.amp * self.freq * c,
            ddq0=-self.amp * self.freq**2 * s,
        )


@dataclass(frozen=True, eq=False)
class FunctionLeader:
    """Leader given by user functions of time.

    Parameters
    ----------
    n : int
        Number of joints.
    q0 : callable
        ``q0(t) -> array (n,)``.
    dq0, ddq0 : callable, optional
        Exact derivatives.  If omitted they are approximated by central
        differences of ``q0`` (respectively ``dq0``).  With step ``h`` and unit
        round-off ``ε`` (float64: 2.2e-16), the errors are

        * first difference ``(q(t+h) − q(t−h)) / 2h``:
          ``h²/6 |q⁽³⁾| + ε|q|/h`` (truncation + round-off);
        * second difference ``(q(t+h) − 2q(t) + q(t−h)) / h²``:
          ``h²/12 |q⁽⁴⁾| + 4ε|q|/h²``.

        The round-off term grows as the step shrinks: at ``h = 1e-5`` the second
        difference of an O(1) signal is only good to about ``1e-6``.  The default
        steps balance the two terms: ``h ≈ ε^(1/3) s`` (≈ 6e-6 s) for first
        differences and ``h ≈ ε^(1/4) s`` (≈ 1.2e-4 s) for the second difference,
        both scaled by ``max(1, |t|)`` because ``t ± h`` itself is rounded to
        ``ε|t|``; the resulting errors are about ``1e-11`` and ``1e-8`` for
        signals and derivatives of order one.
    fd_step : float, optional
        Fixed finite-difference step in seconds for both derivatives (overrides
        the balanced defaults above).
    """

    n: int
    q0: Callable[[float], np.ndarray]
    dq0: Callable[[float], np.ndarray] | None = None
    ddq0: Callable[[float], np.ndarray] | None = None
    fd_step: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.n, int | np.integer) or self.n < 1:
            raise ValueError(f"n must be a positive integer, got {self.n!r}")
        for name in ("q0", "dq0", "ddq0"):
            f = getattr(self, name)
            if f is not None and not callable(f):
                raise ValueError(f"{name} must be callable, got {type(f).__name__}")
        if self.q0 is None:
            raise ValueError("q0 is required")
        if self.fd_step is not None:
            object.__setattr__(self, "fd_step", real_scalar("fd_step", self.fd_step, positive=True))

    def _step(self, t: float, order: int) -> float:
        """Step of a central difference of the given order at time ``t`` (class docstring)."""
        if self.fd_step is not None:
            return float(self.fd_step)
        return _EPS ** (1.0 / (2 + order)) * max(1.0, abs(t))

    def _eval(self, name: str, f: Callable[[float], np.ndarray], t: float) -> np.ndarray:
        v = np.asarray(f(t), dtype=float)
        if v.shape != (self.n,):
            raise ValueError(f"{name}({t}) returned shape {v.shape}, expected ({self.n},)")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name}({t}) is not finite: {v.tolist()}")
        return v

    def _velocity(self, t: float) -> np.ndarray:
        if self.dq0 is not None:
            return self._eval("dq0", self.dq0, t)
        h = self._step(t, 1)
        return (self._eval("q0", self.q0, t + h) - self._eval("q0", self.q0, t - h)) / (2 * h)

    def _acceleration(self, t: float) -> np.ndarray:
        if self.ddq0 is not None:
            return self._eval("ddq0", self.ddq0, t)
        if self.dq0 is not None:
            h = self._step(t, 1)
            return (self._velocity(t + h) - self._velocity(t - h)) / (2 * h)
        h = self._step(t, 2)
        q = self.q0
        return (
            self._eval("q0", q, t + h) - 2 * self._eval("q0", q, t) + self._eval("q0", q, t - h)
        ) / h**2

    def signals(self, t: float | np.ndarray) -> LeaderSignals:
        """``q0, q̇0, q̈0`` at time(s) ``t``; shape ``(n,)`` for scalar ``t`` else ``(T, n)``."""
        t_arr = np.asarray(t, dtype=float)
        if t_arr.ndim == 0:
            tt = float(t_arr)
            return LeaderSignals(
                self._eval("q0", self.q0, tt), self._velocity(tt), self._acceleration(tt)
            )
        parts = [self.signals(float(tt)) for tt in t_arr.ravel()]
        shape = (*t_arr.shape, self.n)
        return LeaderSignals(
            np.array([p.q0 for p in parts]).reshape(shape),
            np.array([p.dq0 for p in parts]).reshape(shape),
            np.array([p.ddq0 for p in parts]).reshape(shape),
        )
