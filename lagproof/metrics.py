"""Tracking and chattering metrics of a closed-loop run.

* per-agent, per-joint tracking errors ``q_i − q0`` and ``q̇_i − q̇0``;
* settling time: the first time after which ``|error|`` stays below a threshold
  until the end of the horizon (``inf`` if it never does);
* residual error: ``max |error|`` (and RMS) over the last part of the horizon;
* chattering index of a torque signal: total variation per second
  ``Σ_k |τ_{k+1} − τ_k| / T`` and the share of the signal energy (mean removed)
  above a stated frequency.

All functions are pure and return small frozen dataclasses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lagproof._checks import real_array, real_scalar

__all__ = [
    "ChatteringIndex",
    "LyapunovTerms",
    "Residual",
    "Settling",
    "chattering_index",
    "lyapunov_theorem2",
    "lyapunov_theorem2_terms",
    "residual_error",
    "settling_time",
]


def _float_array(name: str, v: Any) -> np.ndarray:
    # no copy for the float arrays of a SimulationResult; anything else is checked
    return v if isinstance(v, np.ndarray) and v.dtype == np.float64 else real_array(name, v)


def _check_series(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = _float_array("t", t)
    x = _float_array("signal", x)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must be 1-D with at least 2 samples, got shape {t.shape}")
    if x.shape[0] != t.size:
        raise ValueError(f"signal has {x.shape[0]} samples along axis 0, t has {t.size}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if not np.all(np.isfinite(x)):
        raise ValueError("signal contains non-finite values")
    return t, x


@dataclass(frozen=True, eq=False)
class Settling:
    """Settling times per component (``inf`` = not settled within the horizon).

    Attributes
    ----------
    times : ndarray, shape of the signal without the time axis
    threshold : float
    horizon : float
        End of the horizon.
    all_settled : bool
    worst : float
        Largest settling time (``inf`` if any component never settles).
    """

    times: np.ndarray
    threshold: float
    horizon: float
    all_settled: bool
    worst: float


def settling_time(t: np.ndarray, err: np.ndarray, threshold: float) -> Settling:
    """First time after which ``|err|`` stays ``< threshold`` up to the end of ``t``.

    Parameters
    ----------
    t : array (T,)
    err : array (T, ...)
        Errors; every trailing component is judged separately.
    threshold : float
        Positive bound.
    """
    t, err = _check_series(t, err)
    threshold = real_scalar("threshold", threshold, positive=True)
    above = np.abs(err) >= threshold
    # index of the last sample above the threshold, per component
    rev = above[::-1]
    any_above = rev.any(axis=0)
    last = err.shape[0] - 1 - np.argmax(rev, axis=0)
    times = np.where(any_above, t[np.minimum(last + 1, t.size - 1)], t[0])
    never = above[-1]  # still above at the end: not settled
    times = np.where(never, np.inf, times)
    return Settling(
        times=times,
        threshold=float(threshold),
        horizon=float(t[-1]),
        all_settled=bool(np.all(np.isfinite(times))),
        worst=float(np.max(times)),
    )


@dataclass(frozen=True, eq=False)
class Residual:
    """Error over the final window ``[t_end − window, t_end]``.

    Attributes
    ----------
    max_abs, rms : ndarray
        Per component.
    window : tuple of float
    worst : float
        Largest ``max_abs``.
    """

    max_abs: np.ndarray
    rms: np.ndarray
    window: tuple[float, float]
    worst: float


def residual_error(t: np.ndarray, err: np.ndarray, fraction: float = 0.1) -> Residual:
    """``max |err|`` and RMS over the last ``fraction`` of the horizon.

    Parameters
    ----------
    t : array (T,)
    err : array (T, ...)
    fraction : float in (0, 1]
    """
    t, err = _check_series(t, err)
    fraction = real_scalar("fraction", fraction)
    if not (0 < fraction <= 1):
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    t_start = t[-1] - fraction * (t[-1] - t[0])
    w = t >= t_start - 1e-12
    seg = err[w]
    max_abs = np.abs(seg).max(axis=0)
    return Residual(
        max_abs=max_abs,
        rms=np.sqrt(np.mean(seg**2, axis=0)),
        window=(float(t[w][0]), float(t[-1])),
        worst=float(max_abs.max()),
    )


@dataclass(frozen=True, eq=False)
class ChatteringIndex:
    """Chattering of a sampled signal over a window.

    Attributes
    ----------
    total_variation_per_s : ndarray
        ``Σ_k |x_{k+1} − x_k| / (t_end − t_start)`` per component (signal units per second).
    hf_energy_share : ndarray
        Share of the energy of ``x − mean(x)`` at frequencies ``> f_cut`` (in [0, 1]).
    f_cut : float
        Stated frequency in Hz.
    window : tuple of float
    sample_period : float
    """

    total_variation_per_s: np.ndarray
    hf_energy_share: np.ndarray
    f_cut: float
    window: tuple[float, float]
    sample_period: float


def chattering_index(t: np.ndarray, x: np.ndarray, f_cut: float = 5.0) -> ChatteringIndex:
    """Total variation per second and high-frequency energy share of ``x(t)``.

    Parameters
    ----------
    t : array (T,)
        Uniform sampling (the applied, held torque of a sampled-data run).
    x : array (T, ...)
    f_cut : float
        Frequency (Hz) above which energy counts as chattering; must lie below Nyquist.
    """
    t, x = _check_series(t, x)
    dt = np.diff(t)
    h = float(np.mean(dt))
    if np.max(np.abs(dt - h)) > 1e-6 * h:
        raise ValueError("chattering_index needs uniformly sampled t")
    f_cut = real_scalar("f_cut", f_cut)
    if not (0 < f_cut < 0.5 / h):
        raise ValueError(f"f_cut must be in (0, Nyquist = {0.5 / h:g} Hz), got {f_cut}")
    span = float(t[-1] - t[0])
    tv = np.abs(np.diff(x, axis=0)).sum(axis=0) / span
    xc = x - x.mean(axis=0)
    spec = np.abs(np.fft.rfft(xc, axis=0)) ** 2
    freqs = np.fft.rfftfreq(x.shape[0], d=h)
    total = spec.sum(axis=0)
    hf = spec[freqs > f_cut].sum(axis=0)
    share = np.divide(hf, total, out=np.zeros_like(total), where=total > 0)
    return ChatteringIndex(
        total_variation_per_s=tv,
        hf_energy_share=share,
        f_cut=float(f_cut),
        window=(float(t[0]), float(t[-1])),
        sample_period=h,
    )


@dataclass(frozen=True)
class LyapunovTerms:
    """The three terms of ``V`` (eq. (20), Θ̃ term weighted by ``c2``) along a run.

    Attributes
    ----------
    consensus, velocity, parameter : ndarray (T,)
        ``½ ξᵀ(P⊗I)ξ``, ``(c2/2) zᵀ M z`` and ``(c2/2) Θ̃ᵀ Γ⁻¹ Θ̃``.
    """

    consensus: np.ndarray
    velocity: np.ndarray
    parameter: np.ndarray

    @property
    def V(self) -> np.ndarray:
        """``V(t)``, the sum of the three terms."""
        return self.consensus + self.velocity + self.parameter

    @property
    def parameter_share(self) -> np.ndarray:
        """Share of ``V`` held by the parameter-error term ``(c2/2) Θ̃ᵀ Γ⁻¹ Θ̃`` (in [0, 1])."""
        V = self.V
        return np.divide(self.parameter, V, out=np.zeros_like(V), where=V > 0)


def lyapunov_theorem2_terms(
    result: Any,
    network: Any,
    P: np.ndarray,
    c2: float,
    Gamma: float,
    c1: float,
) -> LyapunovTerms:
    """The terms of ``V(t) = ½ ξᵀ(P⊗I)ξ + (c2/2) zᵀ M z + (c2/2) Θ̃ᵀ Γ⁻¹ Θ̃`` (law (14)+(15)).

    This is eq. (20) with the ``Θ̃`` term weighted by ``c2`` as well: that is the
    weighting under which the cross terms of eq. (21) cancel for the printed
    adaptation law (15) (with eq. (20) as printed they cancel only for ``c2 = 1``).
    Along exact solutions ``V`` is nonincreasing.

    Parameters
    ----------
    result : SimulationResult
        Of :class:`lagproof.controllers.Eq14Law` (estimates are ``Θ̂``).
    network : Network
        The simulated network (plant parameters give the true ``Θ``).
    P : array (N, N)
    c2, Gamma, c1 : float
        Scalar ``Γ_i = Gamma · I``.
    """
    P = np.asarray(P, dtype=float)
    c1 = real_scalar("c1", c1, positive=True)
    c2 = real_scalar("c2", c2, positive=True)
    Gamma = real_scalar("Gamma", Gamma, positive=True)
    xi = result.position_error  # (T, N, n)
    graph, fast = network.graph, network.fast
    theta = np.asarray(network.plant.theta, dtype=float)
    T = result.t.size
    cons, vel, par = np.empty(T), np.empty(T), np.empty(T)
    for k in range(T):
        e = graph.consensus_error(result.q[k], result.q0[k])
        z = result.dq[k] - (result.dq0[k] - c1 * e)
        M = fast.terms(result.q[k], result.dq[k]).M
        tt = theta - result.estimates[k]
        cons[k] = 0.5 * np.einsum("ij,ik,jk->", P, xi[k], xi[k])
        vel[k] = 0.5 * c2 * np.einsum("ki,kij,kj->", z, M, z)
        par[k] = 0.5 * c2 / Gamma * np.sum(tt**2)
    return LyapunovTerms(cons, vel, par)


def lyapunov_theorem2(
    result: Any,
    network: Any,
    P: np.ndarray,
    c2: float,
    Gamma: float,
    c1: float,
) -> np.ndarray:
    """``V(t)`` of :func:`lyapunov_theorem2_terms` (eq. (20), Θ̃ term weighted by ``c2``)."""
    return lyapunov_theorem2_terms(result, network, P, c2, Gamma, c1).V
