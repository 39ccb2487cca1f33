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
from typing import TYPE_CHECKING, Any

import numpy as np

from lagproof._checks import real_array, real_scalar

if TYPE_CHECKING:  # only for annotations: metrics must not import the simulator
    from lagproof.simulate import SimulationResult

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
        Settling time of each component (``inf`` when still above the threshold at the
        end of the horizon).
    threshold : float
        The bound the error has to stay below.
    horizon : float
        End of the horizon.
    all_settled : bool
        Every component settles within the horizon.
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
        Strictly increasing sample times.
    err : array (T, ...)
        Errors; every trailing component is judged separately.
    threshold : float
        Positive bound.

    Returns
    -------
    Settling
        Per-component settling times, the worst one and whether all settled.

    Raises
    ------
    ValueError
        ``t`` not 1-D increasing with at least 2 samples, ``err`` not matching ``t`` or
        non-finite, or ``threshold`` not positive.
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
    """Error over the final window ``[t_final − window, t_final]``.

    Attributes
    ----------
    max_abs, rms : ndarray
        Per component.
    window : tuple of float
        ``(t_start, t_final)`` of the samples used.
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
        Strictly increasing sample times.
    err : array (T, ...)
        Errors; every trailing component is judged separately.
    fraction : float in (0, 1]
        Share of the horizon ``t[-1] - t[0]``, counted back from the end, that forms
        the window.

    Returns
    -------
    Residual
        Per-component ``max |err|`` and RMS over the window, and the worst ``max |err|``.

    Raises
    ------
    ValueError
        Bad ``t``/``err`` (see :func:`settling_time`) or ``fraction`` outside (0, 1].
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
        ``Σ_k |x_{k+1} − x_k| / (t_final − t_start)`` per component (signal units per second).
    hf_energy_share : ndarray
        Share of the energy of ``x − mean(x)`` at frequencies ``> f_cut`` (in [0, 1]).
    f_cut : float
        Stated frequency in Hz.
    window : tuple of float
        ``(t_start, t_final)`` of the signal.
    sample_period : float
        Mean sampling period ``h`` (s).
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
        The signal (e.g. torques); every trailing component is judged separately.
    f_cut : float
        Frequency (Hz) above which energy counts as chattering; must lie below Nyquist.

    Returns
    -------
    ChatteringIndex
        Total variation per second and the energy share above ``f_cut`` per component.

    Raises
    ------
    ValueError
        Bad ``t``/``x``, non-uniform sampling, or ``f_cut`` not in ``(0, Nyquist)``.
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
        The positive-definite ``P`` of the consensus term.
    c2, Gamma, c1 : float
        Positive gains of law (14)+(15): ``c2`` weights the velocity and parameter terms,
        ``Γ_i = Gamma · I`` is the adaptation gain, ``c1`` enters ``z = q̇ − (q̇0 − c1 e)``
        (``e`` the consensus error).

    Returns
    -------
    LyapunovTerms
        The consensus, velocity and parameter terms of ``V`` at every sample.

    Raises
    ------
    ValueError
        ``c1``, ``c2`` or ``Gamma`` not a positive real scalar.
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
    """``V(t)`` of :func:`lyapunov_theorem2_terms` (eq. (20), Θ̃ term weighted by ``c2``).

    Parameters
    ----------
    result : SimulationResult
        Of :class:`lagproof.controllers.Eq14Law` (estimates are ``Θ̂``).
    network : Network
        The simulated network (plant parameters give the true ``Θ``).
    P : array (N, N)
        The positive-definite ``P`` of the consensus term.
    c2, Gamma, c1 : float
        Positive gains of law (14)+(15) (see :func:`lyapunov_theorem2_terms`).

    Returns
    -------
    ndarray (T,)
        ``V`` at every sample (nonincreasing along exact solutions).
    """
    return lyapunov_theorem2_terms(result, network, P, c2, Gamma, c1).V


# --------------------------------------------------- closed-loop metrics of one run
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
