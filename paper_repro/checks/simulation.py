"""Ledger entries for the simulation claims of Sect. 4 (Examples 1 and 2, Figs. 2-8).

Every status is decided from closed-loop runs of :mod:`paper_repro.examples`,
requested through :func:`paper_repro.runs.paper_run` (each simulated once per input
and cached on disk), through :mod:`lagproof.metrics`; one small function per claim,
collected by :func:`claims`:

* tracking: the residual error over the last 10 % of the horizon relative to
  the leader's amplitude per joint: at most :data:`STRICT_REL` counts as
  tracking (reproduced), at most :data:`QUALITATIVE_REL` as qualitative
  tracking (partially reproduced: the curves lie on the leader's at figure
  scale but the error has not gone to zero), beyond that as not reproduced;
* chattering: total variation per second of the applied torque and its energy
  share above :data:`F_CUT` Hz, over the last ``FINE_WINDOW`` seconds, both laws
  at the same sampling period; "chattering-free" means a share below
  :data:`SMOOTH_HF_SHARE`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from lagproof.controllers import GraphArrays
from lagproof.leaders import LeaderSignals
from lagproof.metrics import (
    chattering_index,
    lyapunov_theorem2_terms,
    residual_error,
    settling_time,
)
from lagproof.provenance import Choice, memo
from lagproof.report import fmt, markdown_table
from lagproof.simulate import SimulationResult
from paper_repro.data import EXAMPLE1, EXAMPLE2, FIG8_WINDOWS, UNSPECIFIED
from paper_repro.examples import (
    EX1_VARIANTS,
    FINE_WINDOW,
    HORIZON_EX1,
    HORIZON_EX1_CHOICE,
    HORIZON_EX2,
    K3_CHOICE,
    K3_DEFAULT,
    SAMPLE_PERIOD,
    SAMPLE_PERIOD_CHOICE,
    example1,
    example2,
)
from paper_repro.ledger import Claim, Reading, decision, verdict
from paper_repro.runs import LONG_HORIZON_EX2, paper_run, prefetch

__all__ = [
    "CHATTERS_HF_SHARE",
    "EX1_HORIZONS",
    "F_CUT",
    "LONG_HORIZON_EX2",
    "QUALITATIVE_REL",
    "SMOOTH_HF_SHARE",
    "STRICT_REL",
    "V_INCREASE_TOL",
    "chattering_summary",
    "chattering_table",
    "claims",
    "claims_table",
    "tracking_summary",
    "tracking_table",
]

NB1 = "notebooks/05_example1_simulation.ipynb"
NB2 = "notebooks/06_example2_simulation.ipynb"
TS = "tests/test_simulate.py"
TC = "tests/test_controllers.py"
#: The tests of these modules that need the paper (tests/paper/).
TSP = "tests/paper/test_simulate_paper.py"
TCP = "tests/paper/test_controllers_paper.py"
TM = "tests/test_metrics.py"
ROUND = 6

#: Residual / leader amplitude at most this: tracking (asymptotic claim reproduced).
STRICT_REL = Choice(
    "track-strict-limit",
    0.01,
    (0.005, 0.02),
    "an asymptotic tracking claim is reproduced when the residual error over the last window "
    "is a small fraction of the leader's amplitude; the paper states no number: 0.5-2 % is "
    "what a reader of Figs. 2 and 6 calls 'tracks'",
    "of the leader amplitude",
)
#: Residual / leader amplitude at most this: qualitative tracking only.
QUALITATIVE_REL = Choice(
    "track-qualitative-limit",
    0.25,
    (0.1, 0.5),
    "a residual below this fraction of the leader's amplitude still follows the leader's "
    "shape (partial tracking); beyond half the amplitude nobody would call it following",
    "of the leader amplitude",
)
#: Absolute thresholds (rad, rad/s) for the reported settling times.
SETTLE_Q = (0.05, 0.01)
SETTLE_DQ = 0.05
#: Chattering: energy above this frequency (Hz) counts as chattering.  The leaders'
#: frequencies are at most 0.3 Hz, so 5 Hz is far above the reference's band.
F_CUT = Choice(
    "chatter-cutoff",
    5.0,
    (2.0, 10.0),
    "torque energy above this frequency counts as chattering; the leaders are at most "
    "0.3 Hz, so any cut-off from 2 Hz (6x their band) to 10 Hz separates switching from "
    "the useful torque",
    "Hz",
)
#: A torque with less than this share of its energy above F_CUT is called chattering-free.
SMOOTH_HF_SHARE = Choice(
    "smooth-hf-share",
    0.01,
    (0.005, 0.05),
    "'chattering-free' / 'eliminates the chattering' allows at most this share of the "
    "torque's energy above the cut-off (a few percent at most is what 'free' can mean)",
)
#: Residual window: last fraction of the horizon.
RESIDUAL_FRACTION = Choice(
    "residual-window",
    0.1,
    (0.05, 0.2),
    "the residual error is the largest error over this last fraction of the horizon: long "
    "enough to hold a leader period at the paper's horizons, short enough to exclude the "
    "transient",
    "of the horizon",
)
#: Law (12) "chatters" (Remark 2) when, on average over agents and joints, more than half of
#: its torque's energy lies above F_CUT: the switching then dominates the useful torque.
CHATTERS_HF_SHARE = Choice(
    "chatters-hf-share",
    0.5,
    (0.3, 0.7),
    "a torque 'chatters' (Remark 2) when the switching dominates it: a third to two thirds "
    "of its energy above the cut-off",
)
#: Relative increase of V per output step (of V(0)) tolerated as integration error when
#: deciding "V is nonincreasing" (Example 2 runs at rtol 1e-8: increments below 1e-6 V(0)
#: are far below the decrease V shows, and far above the solver's local error).
V_INCREASE_TOL = 1e-6
#: Horizons (s) at which the Example 1 verdict is re-judged (the paper states none).
EX1_HORIZONS = (30.0, 60.0, HORIZON_EX1)


#: Settling-time value of a component that is still above its threshold at the end.
NOT_SETTLED = "not within horizon"


def _settle_text(name: str, value: float | str) -> str:
    return f"{name}: {value}" if isinstance(value, str) else f"{name}: {value:g} s"


def _r(x: float) -> float:
    """``x`` rounded to :data:`ROUND` significant digits (:func:`lagproof.report.fmt`)."""
    x = float(x)
    return x if not np.isfinite(x) else float(fmt(x, ROUND))


def _rl(a: np.ndarray) -> list:
    return [[_r(v) for v in row] for row in np.atleast_2d(a)]


def _loglog_slope(x: list[float], y: list[float]) -> float:
    """Least-squares slope of ``log y`` against ``log x`` (the exponent of ``y ∝ x^p``)."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def _spread(values: list[float]) -> float:
    """``max / min`` of positive values: how much a result moves over the choices tried."""
    v = np.asarray(values, float)
    return float(v.max() / v.min())


def _family(prefix: str) -> list[tuple]:
    """The base Example 1 variant and those whose name starts with ``prefix`` (``"K3="``…)."""
    return [v for v in EX1_VARIANTS if v[0] == "base" or v[0].startswith(prefix)]


def _residuals(batch: dict, prefix: str) -> dict[str, list[float]]:
    """Residual ``max|q_i − q0|`` per law over :func:`_family` ``(prefix)``."""
    return {
        law: [tracking_summary(batch[(law, v[0])])["residual_q_max"] for v in _family(prefix)]
        for law in ("eq3", "eq12")
    }


def _amplitudes(r: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Leader amplitudes per joint (half peak-to-peak) of q0 and q̇0 over the run."""
    aq = 0.5 * (r.q0.max(axis=0) - r.q0.min(axis=0))
    adq = 0.5 * (r.dq0.max(axis=0) - r.dq0.min(axis=0))
    return aq, adq


def tracking_summary(r: SimulationResult, horizon: float | None = None) -> dict:
    """Settling times, residual errors and the tracking verdict of one run.

    Parameters
    ----------
    r : SimulationResult
    horizon : float, optional
        Judge the run truncated at this time (to measure the horizon's influence).
    """
    if horizon is not None:
        w = r.t <= horizon + 1e-9
        t, eq, edq = r.t[w], r.position_error[w], r.velocity_error[w]
    else:
        t, eq, edq = r.t, r.position_error, r.velocity_error
    aq, adq = _amplitudes(r)
    res_q = residual_error(t, eq, RESIDUAL_FRACTION.value)
    res_dq = residual_error(t, edq, RESIDUAL_FRACTION.value)
    # the same measure one residual window earlier: is the error still shrinking?
    t_prev = t[-1] - RESIDUAL_FRACTION.value * (t[-1] - t[0])
    wp = t <= t_prev + 1e-9
    prev_q = residual_error(t[wp], eq[wp], RESIDUAL_FRACTION.value / (1 - RESIDUAL_FRACTION.value))
    rel = max(float(np.max(res_q.max_abs / aq)), float(np.max(res_dq.max_abs / adq)))
    settle = {f"q<{thr:g}": settling_time(t, eq, thr).worst for thr in SETTLE_Q}
    settle[f"dq<{SETTLE_DQ:g}"] = settling_time(t, edq, SETTLE_DQ).worst
    return {
        "horizon": _r(t[-1]),
        "residual_q_max": _r(res_q.worst),
        "residual_dq_max": _r(res_dq.worst),
        "residual_q_previous_window": _r(prev_q.worst),
        "residual_relative_to_leader_amplitude": _r(rel),
        "residual_q_per_agent": [_r(v) for v in res_q.max_abs.max(axis=1)],
        # JSON has no infinity: a component still above the threshold at the end is reported
        # as NOT_SETTLED
        "settling_times_worst": {
            k: _r(v) if np.isfinite(v) else NOT_SETTLED for k, v in settle.items()
        },
        "strict": rel <= STRICT_REL.value,
        "qualitative": rel <= QUALITATIVE_REL.value,
        "decisions": [
            decision("residual / leader amplitude <= strict limit", rel, "<=", STRICT_REL),
            decision(
                "residual / leader amplitude <= qualitative limit", rel, "<=", QUALITATIVE_REL
            ),
        ],
    }


def _track_status(s: dict) -> str:
    return verdict(s["strict"] or s["qualitative"], partial=not s["strict"])


#: Relative change of the residual between the last two windows below which the error is
#: called "settled at a bounded level" rather than decaying or growing.
TREND_BAND = 0.1


def trend(s: dict) -> str:
    """What the data shows: decaying, settled at a bounded level, or growing.

    Parameters
    ----------
    s : dict
        A :func:`tracking_summary` (residual of the last window and of the one before).

    Returns
    -------
    str
        ``"decaying"``, ``"at a bounded level"`` or ``"growing"``, with the ratio.
    """
    ratio = s["residual_q_max"] / s["residual_q_previous_window"]
    word = (
        "decaying"
        if ratio < 1 - TREND_BAND
        else "growing"
        if ratio > 1 + TREND_BAND
        else "at a bounded level"
    )
    return f"{word} (last window / window before = {_r(ratio):g})"


def chattering_summary(r: SimulationResult) -> dict:
    """Chattering index of the applied torque over the run's full-rate window."""
    c = chattering_index(r.t_fine, r.tau_fine, F_CUT.value)
    return {
        "tv_per_s_mean": _r(c.total_variation_per_s.mean()),
        "tv_per_s_max": _r(c.total_variation_per_s.max()),
        "hf_share_mean": _r(c.hf_energy_share.mean()),
        "hf_share_max": _r(c.hf_energy_share.max()),
        "window": [_r(c.window[0]), _r(c.window[1])],
    }


@memo
def _reference_tv() -> float:
    """TV/s of the smooth torque that makes every follower move exactly like the leader.

    ``M_i(q0) q̈0 + C_i(q0, q̇0) q̇0 + G_i(q0)`` (Example 1, no disturbance),
    sampled at ``SAMPLE_PERIOD`` over the chattering window: the scale of a
    chattering-free torque.
    """
    s = example1()
    t = np.arange(HORIZON_EX1 - FINE_WINDOW, HORIZON_EX1 + 1e-9, SAMPLE_PERIOD)
    lead = s.leader.signals(t)
    N = s.network.N
    tau = np.empty((t.size, N, 2))
    for k in range(t.size):  # output grid only
        q = np.broadcast_to(lead.q0[k], (N, 2)).copy()
        dq = np.broadcast_to(lead.dq0[k], (N, 2)).copy()
        terms = s.network.fast.terms(q, dq)
        tau[k] = np.einsum("kij,j->ki", terms.M, lead.ddq0[k]) + terms.Cdq + terms.G
    return float(chattering_index(t, tau, F_CUT.value).total_variation_per_s.mean())


def _uses_neighbour(law_name: str, signal: str) -> bool:
    """Does τ_i change when a neighbour's ``signal`` (``"q"`` or ``"dq"``) is perturbed?

    Evaluated on Example 1's network for law (3) and Example 2's for law (14), at a
    random state (fixed seed); agent 1 (0-based) receives from agent 3 (a_{24} = 1).
    """
    rng = np.random.default_rng(5)
    s = example1() if law_name == "eq3" else example2()
    net, law = s.network, s.law
    N, n, d = net.N, net.n, net.d
    q, dq = rng.normal(size=(N, n)), rng.normal(size=(N, n))
    est = rng.normal(size=(N, law.n_estimates(n, d)))
    lead = LeaderSignals(rng.normal(size=n), rng.normal(size=n), rng.normal(size=n))
    graph: GraphArrays = net.graph
    i, j = 1, 3
    if graph.adjacency[i, j] <= 0:
        raise ValueError("expected agent 2 to receive from agent 4 in the printed graph")

    def tau_i(q_: np.ndarray, dq_: np.ndarray) -> np.ndarray:
        return law.evaluate(0.0, q_, dq_, est, lead, graph, net.fast.terms(q_, dq_), net.fast)[0][i]

    base = tau_i(q, dq)
    q2, dq2 = q.copy(), dq.copy()
    (q2 if signal == "q" else dq2)[j] += 0.1
    return bool(np.max(np.abs(tau_i(q2, dq2) - base)) > 1e-9)


def agents_using_leader(
    law_name: str, signal: str = "q0", coupling: str = "compact"
) -> list[int]:
    """Agents (0-based) whose τ_i changes when the leader's ``signal`` is perturbed.

    ``signal`` is ``"q0"``, ``"dq0"`` or ``"ddq0"``; evaluated like :func:`_uses_neighbour`
    at a random state (fixed seed) on Example 1's network (law (3), in the ``coupling``
    reading) or Example 2's (law (14)).
    """
    rng = np.random.default_rng(6)
    s = example1(coupling=coupling) if law_name == "eq3" else example2()
    net, law = s.network, s.law
    N, n, d = net.N, net.n, net.d
    q, dq = rng.normal(size=(N, n)), rng.normal(size=(N, n))
    est = rng.normal(size=(N, law.n_estimates(n, d)))
    base_signals = [rng.normal(size=n) for _ in range(3)]
    terms = net.fast.terms(q, dq)

    def tau(signals: list[np.ndarray]) -> np.ndarray:
        return law.evaluate(0.0, q, dq, est, LeaderSignals(*signals), net.graph, terms, net.fast)[0]

    k = ("q0", "dq0", "ddq0").index(signal)
    moved = [x.copy() for x in base_signals]
    moved[k] = moved[k] + 0.1
    change = np.abs(tau(moved) - tau(base_signals)).max(axis=-1)
    return [int(i) for i in np.flatnonzero(change > 1e-9)]


def _interval_claims() -> list[Claim]:
    out = []
    for ex, key, ref, name in (
        (EXAMPLE1, "ex1-x0-interval", "Sect. 4, Example 1, initial values", "Example 1"),
        (EXAMPLE2, "ex2-x0-interval", "Sect. 4, Example 2, initial values", "Example 2"),
    ):
        x0 = np.asarray(ex["x0"])
        lo, hi = ex["x0_interval"]
        outside = x0[(x0 <= lo) | (x0 >= hi)]
        out.append(
            Claim(
                id=key,
                paper_ref=ref,
                statement=f"The printed initial vector of {name} lies in ({lo:g}, {hi:g}).",
                status=verdict(outside.size == 0),
                paper_value=f"in ({lo:g}, {hi:g})",
                reproduced_value={
                    "n_values": int(x0.size),
                    "n_outside": int(outside.size),
                    "range": [_r(x0.min()), _r(x0.max())],
                    "outside": [_r(v) for v in outside],
                },
                evidence=(f"{TSP}::test_printed_initial_values_split",),
                notes=f"{outside.size} of {x0.size} printed values lie outside the stated "
                "interval; the simulations use the printed values.",
            )
        )
    return out


def _fhat0_claim(r3: SimulationResult) -> Claim:
    """Example 1's printed f̂_i(0) against the nonnegative bound f* they estimate (eq. (9))."""
    s = example1()
    f0 = np.asarray(s.initial.est, float)  # (N, n), from the printed x0
    fstar = np.asarray(s.network.disturbance.bound, float)  # f* = sup |f_i| (N, n)
    neg = f0 < 0
    # f̂ is nondecreasing (d f̂/dt = γ|M⁻¹η| ≥ 0): when do all estimates become ≥ 0 / ≥ f*?
    est = r3.estimates
    all_nonneg = np.all(est >= 0, axis=(1, 2))
    t_nonneg = float(r3.t[np.argmax(all_nonneg)]) if all_nonneg.any() else None
    above_end = int(np.sum(est[-1] >= fstar))
    return Claim(
        id="ex1-fhat0-nonnegative",
        paper_ref="Sect. 4, Example 1, initial values [q_i(0), q̇_i(0), f̂_i(0)]; eq. (9)",
        statement="The printed initial estimates f̂_i(0) of Example 1 are admissible estimates "
        "of the disturbance bound f* (which is ≥ 0), i.e. nonnegative.",
        status=verdict(not neg.any()),
        # decided on the printed numbers alone; the (corrected) run only describes what follows
        readings=(Reading("printed f̂_i(0)", int(neg.sum()), verdict(not neg.any())),),
        paper_value="f̂_i(0) as printed in x(0)",
        reproduced_value={
            "fhat0": _rl(f0),
            "n_negative": int(neg.sum()),
            "n_values": int(f0.size),
            "fstar": _rl(fstar),
            "all_fhat_nonnegative_from_s": _r(t_nonneg) if t_nonneg is not None else NOT_SETTLED,
            "n_fhat_at_least_fstar_at_end": above_end,
        },
        evidence=(f"{TSP}::test_printed_initial_values_split", NB1),
        notes=(
            f"{int(neg.sum())} of the {f0.size} printed f̂_i(0) are negative although f̂ "
            f"estimates f* = {_rl(fstar)[0]} (per agent) ≥ 0. Simulated as printed under law (3): "
            "f̂ is nondecreasing (d f̂/dt = γ|M⁻¹η| ≥ 0); first time all estimates are ≥ 0: "
            + (f"{_r(t_nonneg):g} s" if t_nonneg is not None else NOT_SETTLED)
            + f"; at the end of the {HORIZON_EX1:g} s run {above_end} of {f0.size} estimates "
            "are ≥ f*."
        ),
    )


@memo
def _ex1_batch() -> Mapping:
    """Example 1's stacked batch (:func:`paper_repro.examples.run_example1_batch`)."""
    prefetch()  # cold cache: the other runs of the ledger start in the background
    return paper_run("example1_batch")


def _batch_variant(K3: float, h: float) -> str:
    """The batch variant with gain ``K3`` and ZOH period ``h``, the rest as ``"base"``
    (the ex1-k3 and zoh-period choices, one moved at a time by the sensitivity rule).

    Parameters
    ----------
    K3 : float
    h : float
        Seconds; a whole multiple of :data:`paper_repro.examples.SAMPLE_PERIOD`.

    Returns
    -------
    str
        A name of :data:`paper_repro.examples.EX1_VARIANTS`.
    """
    hold = round(h / SAMPLE_PERIOD)
    base = next(v for v in EX1_VARIANTS if v[0] == "base")
    for name, k3, coupling, reading, hh in EX1_VARIANTS:
        if (k3, hh) == (K3, hold) and (coupling, reading) == base[2:4]:
            return name
    raise ValueError(
        f"no Example 1 batch variant has K3 = {K3} and h = {h} s (add it to EX1_VARIANTS)"
    )


@memo
def _ex1_item(key: str) -> Any:
    """One entry of :func:`_ex1`, computed (and charged) on its own."""
    if key == "batch":
        return _ex1_batch()
    variant = _batch_variant(K3_CHOICE.value, SAMPLE_PERIOD_CHOICE.value)
    r = _ex1_batch()[("eq3" if key.endswith("3") else "eq12", variant)]
    if key[0] == "r":
        return r
    if key[0] == "s":
        # judged at the horizon in force (the run is simulated to the default, 120 s, and
        # truncated when the sensitivity rule evaluates a shorter one)
        return tracking_summary(r, horizon=HORIZON_EX1_CHOICE.value)
    return chattering_summary(r)


class _Lazy(Mapping):
    """Read-only mapping whose entries are computed when read.

    So a claim that reads law (3)'s summary is charged with law (3)'s run only, not with
    law (12)'s (:mod:`lagproof.provenance`).
    """

    _KEYS = ("batch", "r3", "r12", "s3", "s12", "c3", "c12")

    def __getitem__(self, key: str) -> Any:
        if key not in self._KEYS:
            raise KeyError(key)
        return _ex1_item(key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._KEYS)

    def __len__(self) -> int:
        return len(self._KEYS)


def _ex1() -> Mapping:
    """Example 1's base runs under laws (3) and (12) with their tracking/chattering summaries.

    Keys ``batch``, ``r3``/``r12`` (runs), ``s3``/``s12`` (:func:`tracking_summary`),
    ``c3``/``c12`` (:func:`chattering_summary`), each computed when first read.
    """
    return _Lazy()


def _choice() -> str:
    """The unstated choices behind every Example 1 run (quoted in the tracking notes)."""
    return (
        f"K3 = {K3_DEFAULT:g} I (unspecified), horizon {HORIZON_EX1:g} s (unspecified), "
        f"ZOH sampling {SAMPLE_PERIOD * 1e3:g} ms with RK4 between samples (unspecified); "
        "coupling read as (H ⊗ I)ξ; gains per joint; d f̂/dt = γ|M⁻¹η| for eq. (9)."
    )


#: The two tracking claims of Example 1: law, paper reference, figures.
_EX1_TRACKING = (
    ("eq3", "Sect. 4, Example 1, Theorem 1, Figs. 2-3", "Figs. 2-3"),
    ("eq12", "Sect. 3.1, Remark 2 (eq. (13)), Example 1, Fig. 4", "Fig. 4"),
)


def _ex1_tracking_claim(law: str, ref: str, fig: str) -> Claim:
    """Figs. 2-4: the followers track the leader under law (3) / law (12)."""
    s = _ex1()["s3" if law == "eq3" else "s12"]
    choice = _choice()

    eq = "(3)" if law == "eq3" else "(12)"
    inst = _track_status(s)
    # Remark 2's sentence is a general implication (Φ > 0 and the K3 term ≤ 0 => tracking):
    # its last step is the proof's invariance argument (thm1-conclusion: not checkable), and
    # one run is an instance of it, which can refute it but not reproduce it
    general = law == "eq12"
    extra = (
        {
            "status": "refuted" if inst == "refuted" else "not_checkable",
            "readings": (Reading("Example 1 (one instance)", s["residual_q_max"], inst),),
        }
        if general
        else {"status": inst}
    )
    why = (
        "Remark 2's implication is general and rests on the proof's last step (the invariance "
        "argument, not checkable here: thm1-conclusion); on Example 1, one instance, it is "
        f"{inst}: "
        if general
        else ""
    )
    return Claim(
        id=f"ex1-{law}-tracking",
        paper_ref=ref,
        statement=f"Under law {eq}, all four followers' joint angles and velocities "
        f"converge to the leader's ({fig}).",
        **extra,
        paper_value="q_i(t) -> q0(t), dq_i(t) -> dq0(t), i = 1..4",
        reproduced_value=s,
        evidence=(f"{TSP}::test_example1_short_run_reduces_error", NB1),
        quantitative=True,
        reason=f"{why}the error does not vanish within {s['horizon']:g} s: residual "
        f"{s['residual_q_max']:g} rad, relative residual "
        f"{s['residual_relative_to_leader_amplitude']:g} (larger of position and velocity), "
        f"{trend(s)}",
        notes=(
            f"{choice} Residual max|q_i - q0| over the last 10 % of the horizon: "
            f"{s['residual_q_max']:g} rad (previous window "
            f"{s['residual_q_previous_window']:g} rad: {trend(s)}), max|dq_i - dq0| "
            f"{s['residual_dq_max']:g} rad/s; relative to the leader's amplitudes (the larger "
            f"of position and velocity): {s['residual_relative_to_leader_amplitude']:g}. "
            "Settling (worst agent/joint): "
            + ", ".join(_settle_text(k, v) for k, v in s["settling_times_worst"].items())
            + "."
        ),
    )


@memo
def _chattering_per_h() -> tuple[dict, list[Reading]]:
    """Chattering of both laws at every sampling period of :data:`EX1_VARIANTS` (Remark 2)."""
    batch = _ex1()["batch"]

    readings = []
    per_h = {}
    for name, _k3, _c, _g, hold in _family("h="):
        a, b = chattering_summary(batch[("eq3", name)]), chattering_summary(batch[("eq12", name)])
        h_ms = SAMPLE_PERIOD * hold * 1e3
        reduces = a["tv_per_s_mean"] < b["tv_per_s_mean"]
        free = a["hf_share_max"] < SMOOTH_HF_SHARE.value
        per_h[f"h={h_ms:g}ms"] = {"eq3": a, "eq12": b}
        readings.append(
            Reading(
                name=f"sampling {h_ms:g} ms: TV/s (3) vs (12), HF share (3) vs (12)",
                value=[
                    a["tv_per_s_mean"],
                    b["tv_per_s_mean"],
                    a["hf_share_mean"],
                    b["hf_share_mean"],
                ],
                status=verdict(reduces, partial=not free),
            )
        )
    return per_h, readings


def _chattering_data() -> dict:
    e = _ex1()
    c3, c12 = e["c3"], e["c12"]
    return {
        "c3": c3,
        "c12": c12,
        "chatters12": c12["hf_share_mean"] > CHATTERS_HF_SHARE.value,
        "reduces": c3["tv_per_s_mean"] < c12["tv_per_s_mean"],
        "free3": c3["hf_share_max"] < SMOOTH_HF_SHARE.value,
        "ratio": _r(c3["tv_per_s_mean"] / c12["tv_per_s_mean"]),
        "ref_tv": _r(_reference_tv()),
        "decisions": [
            decision(
                "law (12) mean HF share > chatter limit",
                c12["hf_share_mean"],
                ">",
                CHATTERS_HF_SHARE,
            ),
            decision(
                "law (3) max HF share < smooth limit",
                c3["hf_share_max"],
                "<",
                SMOOTH_HF_SHARE,
            ),
            decision(
                "TV/s law (3) / law (12) < 1", c3["tv_per_s_mean"] / c12["tv_per_s_mean"], "<", 1.0
            ),
        ],
    }


def _chattering_notes(d: dict) -> str:
    c3, c12 = d["c3"], d["c12"]
    return (
        f"Chattering index over the last {FINE_WINDOW:g} s at {SAMPLE_PERIOD * 1e3:g} ms: "
        f"law (12) TV {c12['tv_per_s_mean']:g} N m/s, energy share above {F_CUT.value:g} Hz "
        f"{c12['hf_share_mean']:g}; law (3) TV {c3['tv_per_s_mean']:g} N m/s, share "
        f"{c3['hf_share_mean']:g} (max {c3['hf_share_max']:g}); a chattering-free torque "
        f"(the leader-following feed-forward) has TV {d['ref_tv']:g} N m/s. "
        f"Law (12) chatters (mean share > {CHATTERS_HF_SHARE.value:g}): {d['chatters12']}; "
        f"law (3) has less TV than law (12): {d['reduces']} (ratio {d['ratio']:g}); "
        f"law (3) is chattering-free (max share < {SMOOTH_HF_SHARE.value:g}): {d['free3']}. "
        "Law (3) keeps the discontinuous term -f̂∘sgn(M⁻¹η) besides the smooth "
        f"η∘η∘sgn(η) term ({TC}::test_eq3_keeps_discontinuous_fhat_term)."
    )


def _chattering_value(d: dict) -> dict:
    return {
        "sampling_period_s": SAMPLE_PERIOD,
        "f_cut_hz": F_CUT.value,
        "eq3": d["c3"],
        "eq12": d["c12"],
        "tv_ratio_eq3_over_eq12": d["ratio"],
        "smooth_reference_tv_per_s": d["ref_tv"],
    }


_CHATTER_EVIDENCE = (
    f"{TM}::test_chattering_index_square_wave_vs_sine",
    f"{TC}::test_eq3_keeps_discontinuous_fhat_term",
    NB1,
)


def _eq12_chatters_claim() -> Claim:
    """Sect. 4: "if we choose ... (12), the chattering phenomena appears ... (see Fig. 4)"."""
    d = _chattering_data()
    return Claim(
        id="ex1-eq12-chatters",
        paper_ref="Sect. 4, Example 1 (Fig. 4 vs Fig. 3)",
        statement="Under law (12) the chattering phenomenon clearly appears during tracking "
        "(same parameters as Fig. 3).",
        status=verdict(d["chatters12"]),
        paper_value="(12): chattering 'appears during tracking clearly'",
        reproduced_value={**_chattering_value(d), "decisions": [d["decisions"][0]]},
        evidence=_CHATTER_EVIDENCE,
        quantitative=True,
        reason=f"law (12)'s torque has {d['c12']['hf_share_mean']:g} of its energy above "
        f"{F_CUT.value:g} Hz (threshold {CHATTERS_HF_SHARE.value:g}): it chatters",
        notes=_chattering_notes(d),
    )


def _eq3_chattering_free_claim() -> Claim:
    """Abstract: law (3) "efficiently eliminate[s] the chattering during tracking"."""
    d = _chattering_data()
    return Claim(
        id="ex1-eq3-chattering-free",
        paper_ref="Abstract; Sect. 4, Example 1 (law (3) at the parameters of Fig. 3)",
        statement="Law (3) efficiently eliminates the chattering during tracking.",
        status=verdict(d["free3"]),
        paper_value="(3): 'efficiently eliminate[s]' the chattering",
        reproduced_value={**_chattering_value(d), "decisions": [d["decisions"][1]]},
        readings=_chattering_per_h()[1],
        evidence=_CHATTER_EVIDENCE,
        quantitative=True,
        reason=f"reduced, not eliminated: law (3) keeps -f̂∘sgn(M⁻¹η); its torque TV is "
        f"{d['ratio']:g}× law (12)'s but {d['c3']['hf_share_mean']:g} of its energy (max "
        f"{d['c3']['hf_share_max']:g}) lies above {F_CUT.value:g} Hz",
        notes=_chattering_notes(d),
    )


def _k3_claim() -> Claim:
    """How much the unstated K3 matters (not a claim of the paper)."""
    batch = _ex1()["batch"]

    k3_readings = []
    for name, k3, _coupling, _reading, _hold in _family("K3="):
        for law in ("eq3", "eq12"):
            st = tracking_summary(batch[(law, name)])
            ch = chattering_summary(batch[(law, name)])
            k3_readings.append(
                Reading(
                    name=f"law {law}, K3 = {k3:g}: residual q (rad), TV/s",
                    value=[st["residual_q_max"], ch["tv_per_s_mean"]],
                    status=_track_status(st),
                )
            )
    eq3_tv, eq12_tv = (
        [chattering_summary(batch[(law, v[0])])["tv_per_s_mean"] for v in _family("K3=")]
        for law in ("eq3", "eq12")
    )
    order_kept = max(eq3_tv) < min(eq12_tv)
    k3s = [v[1] for v in _family("K3=")]
    k3_res = _residuals(batch, "K3=")
    slope3, slope12 = _loglog_slope(k3s, eq3_tv), _loglog_slope(k3s, eq12_tv)
    k3_verdicts = sorted({r.status for r in k3_readings})
    return Claim(
        id="ex1-k3-choice",
        paper_ref="Sect. 4, Example 1 (K3 not printed); Theorem 1 (Φ does not contain K3)",
        statement="Example 1 prints no K3 (our choice, not a claim of the paper): how much do "
        "the tracking verdicts and the chattering of laws (3) and (12) depend on it?",
        status="not_checkable",
        paper_value=UNSPECIFIED["K3"],
        reproduced_value={
            "chosen_K3": K3_DEFAULT,
            "K3_values": k3s,
            "eq3_tv_per_s": eq3_tv,
            "eq12_tv_per_s": eq12_tv,
            "tv_loglog_slope_eq3": _r(slope3),
            "tv_loglog_slope_eq12": _r(slope12),
            "eq3_tv_below_eq12_for_every_K3": order_kept,
            "residual_q_max": k3_res,
            "tracking_verdicts": k3_verdicts,
        },
        readings=k3_readings,
        evidence=(f"{TSP}::test_example1_short_run_reduces_error", NB1),
        notes=(
            f"K3 in {k3s} (identity on both joints of every agent); the paper states nothing "
            "to check, so the entry is not_checkable and the per-reading statuses are the "
            f"tracking verdicts ({', '.join(k3_verdicts)}). Residual max|q_i - q0| varies by "
            f"a factor {_r(_spread(k3_res['eq3'])):g} (law (3)) and "
            f"{_r(_spread(k3_res['eq12'])):g} (law (12)) over these K3. TV/s grows like "
            f"K3^{_r(slope3):.3g} for law (3) and K3^{_r(slope12):.3g} for law (12) "
            f"(log-log least-squares slopes); TV of law (3) below law (12) for every K3: "
            f"{order_kept}."
        ),
    )


def _sampling_claim() -> Claim:
    """How much the unstated sampling period matters (not a claim of the paper)."""
    batch = _ex1()["batch"]
    per_h = _chattering_per_h()[0]

    h_readings = []
    for name, _k3, _c, _g, hold in _family("h="):
        for law in ("eq3", "eq12"):
            st = tracking_summary(batch[(law, name)])
            h_readings.append(
                Reading(
                    name=f"law {law}, ZOH {SAMPLE_PERIOD * hold * 1e3:g} ms: residual q (rad), "
                    "dq (rad/s)",
                    value=[st["residual_q_max"], st["residual_dq_max"]],
                    status=_track_status(st),
                )
            )
    h_order = all(v["eq3"]["tv_per_s_mean"] < v["eq12"]["tv_per_s_mean"] for v in per_h.values())
    hs = [SAMPLE_PERIOD * v[4] for v in _family("h=")]
    tv_h = {law: [v[law]["tv_per_s_mean"] for v in per_h.values()] for law in ("eq3", "eq12")}
    h_slope = {law: _r(_loglog_slope(hs, tv_h[law])) for law in tv_h}
    res_h = _residuals(batch, "h=")
    h_verdicts = sorted({r.status for r in h_readings})
    return Claim(
        id="ex1-sampling-choice",
        paper_ref="Sect. 4, Example 1 (integration/sampling of the sgn laws not stated)",
        statement="The paper does not state how the discontinuous laws were integrated (our "
        "choice: ZOH 1, 2, 5 ms, not a claim of the paper): how much do the tracking verdicts "
        "and the chattering depend on the sampling period h?",
        status="not_checkable",
        paper_value=UNSPECIFIED["sampling"],
        reproduced_value={
            "chattering": per_h,
            "sampling_periods_s": hs,
            "tv_loglog_slope_vs_h": h_slope,
            "eq3_tv_below_eq12_at_every_h": h_order,
            "residual_q_max": res_h,
            "tracking_verdicts": h_verdicts,
        },
        readings=h_readings,
        evidence=(
            f"{TS}::test_sampled_mode_matches_adaptive_for_smooth_law",
            f"{TS}::test_multirate_hold_equals_slower_sampling",
            NB1,
        ),
        notes=(
            "Per-reading statuses are the tracking verdicts "
            f"({', '.join(h_verdicts)}). Total variation per second against h (log-log "
            f"least-squares slope): h^{h_slope['eq3']:.3g} for law (3), "
            f"h^{h_slope['eq12']:.3g} for law (12) (a torque that toggles once per sample "
            f"would give slope -1); TV of law (3) below law (12) at every h: {h_order}. "
            f"Residual max|q_i - q0| varies by a factor {_r(_spread(res_h['eq3'])):g} "
            f"(law (3)) and {_r(_spread(res_h['eq12'])):g} (law (12)) over these h."
        ),
    )


def _horizon_claim() -> Claim:
    """How much the unstated horizon of Figs. 2-4 matters (not a claim of the paper)."""
    e = _ex1()
    batch, s3, s12 = e["batch"], e["s3"], e["s12"]

    hz_readings, hz_status = [], {}
    for T in EX1_HORIZONS:
        for law in ("eq3", "eq12"):
            st = tracking_summary(batch[(law, "base")], horizon=T)
            hz_status[(law, T)] = _track_status(st)
            hz_readings.append(
                Reading(
                    name=f"law {law}, horizon {T:g} s: residual q (rad), relative",
                    value=[st["residual_q_max"], st["residual_relative_to_leader_amplitude"]],
                    status=_track_status(st),
                )
            )
    # earliest horizon from which the verdict equals the one at the chosen horizon
    stable_from = {
        law: next(
            T
            for k, T in enumerate(EX1_HORIZONS)
            if all(hz_status[(law, U)] == hz_status[(law, HORIZON_EX1)] for U in EX1_HORIZONS[k:])
        )
        for law in ("eq3", "eq12")
    }
    shrink = {
        law: _r(st["residual_q_max"] / st["residual_q_previous_window"])
        for law, st in (("eq3", s3), ("eq12", s12))
    }
    return Claim(
        id="ex1-horizon-choice",
        paper_ref="Sect. 4, Figs. 2-4 (time axis range not stated in the text)",
        statement="The paper does not state the horizon of Figs. 2-4 (our choice, not a claim "
        f"of the paper): how much does the tracking verdict depend on it ({EX1_HORIZONS} s)?",
        status="not_checkable",
        paper_value=UNSPECIFIED["horizon"],
        reproduced_value={
            "chosen_horizon_s": HORIZON_EX1,
            "horizons_s": list(EX1_HORIZONS),
            "statuses": {f"{law}@{T:g}s": v for (law, T), v in hz_status.items()},
            "verdict_unchanged_from_s": stable_from,
            "residual_last_over_previous_window": shrink,
        },
        readings=hz_readings,
        evidence=(NB1,),
        notes=(
            "Per-reading statuses are the tracking verdicts judged on the run truncated at "
            "each horizon. The verdict at the chosen "
            f"{HORIZON_EX1:g} s is reached from {stable_from['eq3']:g} s on for law (3) and "
            f"from {stable_from['eq12']:g} s on for law (12). Over the last 10 % of "
            f"{HORIZON_EX1:g} s the residual max|q_i - q0| is {shrink['eq3']:g} (law (3)) "
            f"and {shrink['eq12']:g} (law (12)) times its value over the window before."
        ),
    )


def _printed_coupling_claim() -> Claim:
    """Eq. (3) as printed (b_i0 inside the sum) against the compact form of the proof."""
    e = _ex1()
    batch, s3 = e["batch"], e["s3"]

    sp3 = tracking_summary(batch[("eq3", "printed_coupling")])
    g_paper = example1().network.graph
    lost = [int(i) + 1 for i in np.flatnonzero((g_paper.pinning > 0) & (g_paper.in_degree == 0))]
    return Claim(
        id="ex1-eq3-printed-coupling",
        paper_ref="Sect. 3.1, eq. (3) as printed vs its compact form in the proof",
        statement="Law (3) as printed, Σ_j a_ij[(q_i - q_j) + b_i0(q_i - q0)], makes all "
        "followers track the leader (Example 1).",
        # judged as printed, on the printed run: the corrected run (compact form, proven in
        # thm1-law3-compact) is reported beside it, it does not decide this sentence.  A
        # pinned agent without neighbours is a proof: its torque never depends on q0
        status="refuted" if lost else _track_status(sp3),
        quantitative=True,
        reason=f"as printed, pinned agents without neighbours ({lost}) never see q0 "
        f"(residual {[sp3['residual_q_per_agent'][i - 1] for i in lost]} rad); only the "
        "corrected law (b_i0 outside the sum, thm1-law3-compact) tracks as law (3)",
        paper_value="b_i0 inside the sum over j",
        reproduced_value={"printed": sp3, "compact": s3},
        readings=(
            # a pinned agent without neighbours never sees q0, whatever eq. (9) is read as:
            # the printed form itself is refuted (structurally), not only the run
            Reading(
                "printed (b_i0 inside the sum)",
                sp3["residual_q_max"],
                "refuted" if lost else _track_status(sp3),
            ),
            Reading(
                "compact (H ⊗ I_n)ξ (used everywhere else)",
                s3["residual_q_max"],
                _track_status(s3),
            ),
        ),
        evidence=(f"{TC}::test_printed_coupling_hides_leader_from_isolated_pinned_agent", NB1),
        notes=(
            "As printed, the leader term is multiplied by the in-degree Σ_j a_ij, so a "
            "pinned agent without neighbours never sees q0. Such agents in the printed "
            f"graph (numbered 1..N): {lost}; their residual position errors "
            f"{[sp3['residual_q_per_agent'][i - 1] for i in lost]} rad, against "
            f"{[s3['residual_q_per_agent'][i - 1] for i in lost]} rad with the compact form "
            "(H ⊗ I_n)ξ of the proof, the form Theorem 1 is about. Correction (proven, "
            "thm1-law3-compact): b_i0(q_i - q0) outside the sum; the corrected law's verdict "
            "is the tracking verdict of law (3) (ex1-eq3-tracking)."
        ),
    )


def _thm1_statement_claim() -> Claim:
    """Theorem 1's conclusion as printed: Example 1 meets its hypotheses and does not track."""
    e = _ex1()
    sp3 = tracking_summary(e["batch"][("eq3", "printed_coupling")])
    g_paper = example1().network.graph
    lost = [int(i) + 1 for i in np.flatnonzero((g_paper.pinning > 0) & (g_paper.in_degree == 0))]
    pinned = [int(i) + 1 for i in np.flatnonzero(g_paper.pinning > 0)]
    return Claim(
        id="thm1-statement-conclusion",
        paper_ref="Sect. 3.1, Theorem 1 (its conclusion); Example 1",
        statement="Under Theorem 1's hypotheses (a follower pinned to the leader, positive-"
        "definite gains with Φ > 0), law (3) as printed makes every follower track the leader.",
        # a counterexample to the theorem as printed: Example 1 meets the hypotheses
        # (ex1-phi-feasible-best-margin certifies Φ > 0; agents are pinned) and law (3) as
        # printed gives a pinned agent without neighbours no feedback from q0 at all
        status="refuted" if lost else "not_checkable",
        # decided structurally (no feedback from q0), not by a threshold on the run
        quantitative=False,
        reason=(
            f"Example 1 meets the hypotheses (pinned followers {pinned}, Φ > 0 certified) but "
            f"law (3) as printed never feeds q0 back to the pinned follower(s) {lost} without "
            "neighbours, so they cannot track (residual "
            f"{[sp3['residual_q_per_agent'][i - 1] for i in lost]} rad); after the correction "
            "(the compact coupling of the proof) the conclusion is what the proof gives, which "
            "is not checkable (thm1-conclusion)"
            if lost
            else "no pinned follower without neighbours: the printed coupling gives every "
            "pinned agent feedback from q0; the conclusion is what the proof gives"
        ),
        paper_value="q_i(t) → q_0(t), q̇_i(t) → q̇_0(t) as t → ∞ for every i",
        reproduced_value={
            "pinned followers": pinned,
            "pinned followers without neighbours (never see q0 as printed)": lost,
            "residual_q_per_agent (printed coupling)": sp3["residual_q_per_agent"],
        },
        readings=(
            Reading(
                "printed law (3) (b_i0 inside the sum)",
                sp3["residual_q_max"],
                "refuted" if lost else "not_checkable",
            ),
            Reading("compact coupling of the proof (corrected)", None, "not_checkable"),
        ),
        evidence=(f"{TC}::test_printed_coupling_hides_leader_from_isolated_pinned_agent", NB1),
        notes=(
            "Theorem 1 states its conclusion for law (3) as printed, under hypotheses Example 1 "
            "meets: at least one follower has access to q0 (pinned: "
            f"{pinned}) and Φ > 0 has a solution for the printed gains "
            "(ex1-phi-feasible-best-margin). As printed, the leader term b_i0(q_i − q0) sits "
            "inside the sum over neighbours, so a pinned follower with no neighbours "
            f"({lost}) receives no position feedback from the leader: its position error is "
            "not driven to zero whatever the gains, a counterexample to the theorem as printed "
            "(the run shows residuals "
            f"{[sp3['residual_q_per_agent'][i - 1] for i in lost]} rad). With the compact form "
            "(H ⊗ I_n)ξ the proof uses (thm1-law3-compact), the conclusion is the proof's, "
            "whose last step is not checkable (thm1-conclusion)."
        ),
    )


def _eq9_claim() -> Claim:
    """Eq. (9) read as printed, f̂ = γW, against the update law d f̂/dt = γW."""
    s3 = _ex1()["s3"]
    s9 = tracking_summary(paper_run("example1_printed_adaptation"))

    jump9 = example1(adaptation="printed").law.discontinuous
    return Claim(
        id="ex1-eq9-printed-reading",
        paper_ref="Sect. 3.1, adaptive law (9) 'f̂ = γW' (printed without a dot)",
        statement="With eq. (9) as printed (f̂ = γW, an assignment), law (3) makes all "
        "followers track the leader (Example 1).",
        # judged as printed, on the printed run; the corrected update law (thm1-eq9-law)
        # is reported beside it, it does not decide this sentence
        status=_track_status(s9),
        quantitative=True,
        reason=f"read as printed (an assignment) the residual is {s9['residual_q_max']:g} rad "
        f"({s9['residual_relative_to_leader_amplitude']:g} of the amplitude); with the "
        "correction d f̂/dt = γW (thm1-eq9-law) it tracks as law (3) does, which is not "
        "this sentence",
        paper_value="f̂ = γW",
        reproduced_value={"printed_assignment": s9, "update_law": s3},
        readings=(
            Reading("printed f̂ = γW", s9["residual_q_max"], _track_status(s9)),
            Reading("d f̂/dt = γW (used everywhere else)", s3["residual_q_max"], _track_status(s3)),
        ),
        evidence=(f"{TC}::test_printed_adaptation_is_smooth_linear_damping", NB1),
        notes=(
            "Read literally, f̂∘sgn(M⁻¹η) = γ|M⁻¹η|∘sgn(M⁻¹η) = γM⁻¹η; the implemented "
            f"law's discontinuous flag is then {jump9} (a smooth law is simulated "
            "adaptively) and nothing estimates the disturbance bound any more; "
            f"the residual error is {s9['residual_q_max']:g} rad "
            f"({s9['residual_relative_to_leader_amplitude']:g} of the leader's amplitude) "
            f"against {s3['residual_q_max']:g} rad with the update law. The proof's step "
            "(8)-(10) needs d f̂/dt = γW. Correction (proven, thm1-eq9-law): d f̂/dt = γW."
        ),
    )


def _gain_reading_claim() -> Claim:
    """The two readings of diag(·, ·) ⊗ I4 for K1, K2, β."""
    e = _ex1()
    batch, s3 = e["batch"], e["s3"]

    sg = tracking_summary(batch[("eq3", "agent_block_gains")])
    same_gain_verdict = _track_status(sg) == _track_status(s3)
    return Claim(
        id="ex1-gain-reading",
        paper_ref="Sect. 4, Example 1, K1 = 0.08(diag(1.4, 0.76) ⊗ I4) etc.",
        statement="With K1, K2, β read as printed, diag(·,·) ⊗ I4 as per-joint gains shared "
        "by all agents (the reading the library uses), law (3) makes all followers track the "
        "leader; the agent-block reading is shown as a second reading.",
        status=_track_status(s3),
        paper_value="diag(a, b) ⊗ I4",
        reproduced_value={
            "per_joint": s3["residual_q_max"],
            "agent_blocks": sg["residual_q_max"],
            "same_verdict": same_gain_verdict,
        },
        readings=(
            Reading("per joint (used)", s3["residual_q_max"], _track_status(s3)),
            Reading("agent blocks", sg["residual_q_max"], _track_status(sg)),
        ),
        evidence=(NB1,),
        notes=(
            "The printed ⊗ I4 is ambiguous: with agent-major stacking it gives agents 1-2 / "
            "3-4 different gains on both joints, with joint-major stacking per-joint gains "
            "for all agents (lagproof.lmi.Gains.from_stacked_diagonals). The top-level "
            "status is the tracking verdict under the per-joint reading the library uses. "
            f"Residual max|q_i - q0|: {s3['residual_q_max']:g} rad (per joint, "
            f"{_track_status(s3)}), {sg['residual_q_max']:g} rad (agent blocks, "
            f"{_track_status(sg)}); same verdict under both readings: {same_gain_verdict}."
        ),
    )


def _neighbour_positions_claim() -> Claim:
    """Abstract / Remark 3: law (3) uses only the neighbours' positions."""
    q3, dq3 = _uses_neighbour("eq3", "q"), _uses_neighbour("eq3", "dq")

    return Claim(
        id="eq3-neighbour-positions-only",
        paper_ref="Abstract; Sect. 1; Remark 3",
        statement="Law (3) uses only the neighbours' positions (no neighbours' velocities).",
        status=verdict(q3 and not dq3),
        paper_value="only positions measurement of the neighbors",
        reproduced_value={
            "tau_i_depends_on_neighbour_q": q3,
            "tau_i_depends_on_neighbour_dq": dq3,
        },
        evidence=(f"{TC}::test_eq3_uses_only_neighbour_positions",),
        notes="Decided by perturbing a neighbour's q and q̇ in the implemented law: τ_i "
        f"changes with the neighbour's q: {q3}, with its q̇: {dq3}. Model the law needs "
        f"(lagproof.controllers): {example1().law.information_needed.model}.",
    )


def _eq14_information_claim() -> Claim:
    """Sect. 3.2: the signals law (14) needs (it needs the neighbours' velocities)."""
    dq3 = _uses_neighbour("eq3", "dq")
    q14, dq14 = _uses_neighbour("eq14", "q"), _uses_neighbour("eq14", "dq")

    return Claim(
        id="eq14-information-pattern",
        paper_ref="Sect. 3.2, eq. (14) with v_i* and the regressor Y_i(q_i, dq_i, v_i*, dv_i*)",
        statement="Law (14) runs on the graph of Sect. 2, which carries positions only "
        "('directed position communication'): it needs no neighbours' velocities.",
        reason="v̇_i* contains the neighbours' velocities q̇_j, so law (14) needs velocity "
        "communication that the position graph does not carry",
        status=verdict(q14 and not dq14),
        paper_value="neighbours' velocities not listed",
        reproduced_value={
            "tau_i_depends_on_neighbour_q": q14,
            "tau_i_depends_on_neighbour_dq": dq14,
        },
        readings=(
            Reading("listed signals only", bool(not dq14), verdict(not dq14)),
            Reading("listed signals + neighbours' velocities", True, verdict(q14)),
        ),
        evidence=(f"{TC}::test_eq14_needs_neighbour_velocities",),
        notes="Y_i is evaluated at dv_i* = q̈0 - c1[Σ_j a_ij(q̇_i - q̇_j) + b_i0(q̇_i - q̇0)]. "
        "Perturbing a neighbour's q̇ changes τ_i under law (14): "
        f"{dq14}; under law (3): {dq3}.",
    )


def _remark3_claim(law_name: str, label: str) -> Claim:
    """Remark 3: q0 only at the pinned followers, q̇0 and q̈0 at every follower."""
    graph = (example1() if law_name == "eq3" else example2()).network.graph
    pinned = [int(i) for i in np.flatnonzero(np.asarray(graph.pinning) > 0)]
    # law (3) is judged as printed (the bracket Σ_j a_ij[(q_i − q_j) + b_i0(q_i − q0)]);
    # the compact form (H ⊗ I)ξ the proofs use is a reading beside it
    form = "printed" if law_name == "eq3" else "compact"
    sigs = ("q0", "dq0", "ddq0")
    using = {sig: agents_using_leader(law_name, sig, form) for sig in sigs}
    every = list(range(len(graph.pinning)))
    # a subgroup: some followers, not all, and only pinned ones
    q0_at = set(using["q0"])
    subgroup = bool(q0_at) and q0_at <= set(pinned) and len(q0_at) < len(every)
    holds = subgroup and using["dq0"] == using["ddq0"] == every
    readings: tuple[Reading, ...] = ()
    if law_name == "eq3":
        compact = {sig: agents_using_leader(law_name, sig, "compact") for sig in sigs}
        ok = compact["q0"] == pinned and compact["dq0"] == compact["ddq0"] == every
        readings = (
            Reading(
                "law (3), compact coupling (H ⊗ I)ξ (the proofs' form)",
                {f"tau_i depends on {k}": [i + 1 for i in v] for k, v in compact.items()},
                verdict(ok, corrected=True),
            ),
        )
    return Claim(
        id=f"remark3-{law_name}-leader-position-pinned-only",
        paper_ref="Remark 3; Sect. 3.2 (before v_i*); Abstract",
        statement=f"{label} needs the leader's position q0 only at a subgroup of the followers "
        "(some with b_i0 > 0), while q̇0 and q̈0 are used by every follower.",
        status=verdict(holds),
        paper_value={"q0 at": "a subgroup (b_i0 > 0)", "dq0, ddq0 at": "every follower"},
        reproduced_value={
            "pinned (b_i0 > 0)": [i + 1 for i in pinned],
            **{f"tau_i depends on {k}": [i + 1 for i in v] for k, v in using.items()},
        },
        readings=readings,
        evidence=(f"{TCP}::test_leader_position_used_only_by_pinned_agents",),
        notes=f"Decided by perturbing q0, q̇0, q̈0 in the law ({form} coupling"
        + (", as printed" if form == "printed" else "")
        + ") at a random state; agents numbered 1..N."
        + (
            " As printed, a pinned follower without in-neighbours never sees q0 (the b_i0 "
            "term sits inside Σ_j a_ij); the compact form uses q0 at every pinned follower."
            if law_name == "eq3" and set(using["q0"]) != set(pinned)
            else ""
        ),
    )


@memo
def _ex2() -> dict:
    """Example 2's run, its 3x longer run and the Lyapunov function (eq. (20)) along the run."""
    prefetch()  # cold cache: the other runs of the ledger start in the background

    r2 = paper_run("example2")
    s2 = tracking_summary(r2)
    s2_long = tracking_summary(paper_run("example2", horizon=LONG_HORIZON_EX2))
    ex2 = example2()
    vt = lyapunov_theorem2_terms(
        r2,
        ex2.network,
        EXAMPLE2["P_scale"] * np.eye(ex2.network.N),
        EXAMPLE2["c2"],
        EXAMPLE2["Gamma_scale"],
        EXAMPLE2["c1"],
    )
    V = vt.V
    v_monotone = bool(np.max(np.diff(V)) <= V_INCREASE_TOL * V[0])
    half = r2.t.searchsorted(HORIZON_EX2 / 2)
    late_rate = (V[-1] - V[half]) / (HORIZON_EX2 / 2)
    theta_share_end = _r(vt.parameter_share[-1])
    theta_share_late = _r(vt.parameter_share[half:].mean())
    long_over_short = _r(s2_long["residual_q_max"] / s2["residual_q_max"])
    return {
        "r2": r2,
        "s2": s2,
        "s2_long": s2_long,
        "V": V,
        "v_monotone": v_monotone,
        "late_rate": late_rate,
        "theta_share_end": theta_share_end,
        "theta_share_late": theta_share_late,
        "long_over_short": long_over_short,
    }


def _ex2_tracking_claim() -> Claim:
    """Figs. 6-7, Theorem 2: the followers track the leader under law (14)+(15)."""
    e = _ex2()
    s2, s2_long, V, v_monotone = e["s2"], e["s2_long"], e["V"], e["v_monotone"]
    late_rate, theta_share_end = e["late_rate"], e["theta_share_end"]
    theta_share_late, long_over_short = e["theta_share_late"], e["long_over_short"]

    return Claim(
        id="ex2-eq14-tracking",
        paper_ref="Sect. 4, Example 2, Theorem 2, Figs. 6-7",
        statement="Under law (14)+(15), all four followers' joint angles and velocities "
        "converge to the leader's (Figs. 6-7).",
        status=_track_status(s2),
        paper_value="q_i(t) -> q0(t), dq_i(t) -> dq0(t), i = 1..4",
        reproduced_value={
            **s2,
            "long_run": s2_long,
            "V_start": _r(V[0]),
            "V_end": _r(V[-1]),
            "V_nonincreasing": v_monotone,
            "V_rate_second_half": _r(late_rate),
            "V_share_theta_tilde_end": theta_share_end,
            "V_share_theta_tilde_second_half_mean": theta_share_late,
            "residual_q_long_over_horizon": long_over_short,
        },
        evidence=(f"{TSP}::test_example2_short_run_reduces_error", NB2),
        quantitative=True,
        reason=f"residual {s2['residual_q_max']:g} rad at {HORIZON_EX2:g} s ({trend(s2)}), still "
        f"{s2_long['residual_q_max']:g} rad after {_r(s2_long['horizon']):g} s: slow decay, "
        "no convergence within the figures' horizon",
        notes=(
            f"Adaptive DOP853, rtol/atol as in paper_repro.examples, horizon {HORIZON_EX2:g} s "
            f"(Fig. 8). Residual max|q_i - q0| {s2['residual_q_max']:g} rad, max|dq_i - dq0| "
            f"{s2['residual_dq_max']:g} rad/s over the last 10 % "
            f"({s2['residual_relative_to_leader_amplitude']:g} of the leader's amplitude); "
            "settling: "
            + ", ".join(_settle_text(k, v) for k, v in s2["settling_times_worst"].items())
            + ". The Lyapunov function (eq. (20) with c2 also on the Θ̃ term) goes from "
            f"{_r(V[0]):g} to {_r(V[-1]):g}; nonincreasing (steps ≤ {V_INCREASE_TOL:g} V(0)): "
            f"{v_monotone}; mean rate in the second half {_r(late_rate):g} per s. The "
            f"parameter-error term (c2/2)Θ̃ᵀΓ⁻¹Θ̃ holds a share {theta_share_end:g} of V at "
            f"the end (mean {theta_share_late:g} over the second half). In a run three times "
            f"as long ({_r(s2_long['horizon']):g} s) the residual is "
            f"{s2_long['residual_q_max']:g} rad / {s2_long['residual_dq_max']:g} rad/s, "
            f"{long_over_short:g} times the residual position error at {HORIZON_EX2:g} s "
            "(settling: "
            + ", ".join(_settle_text(k, v) for k, v in s2_long["settling_times_worst"].items())
            + ")."
        ),
    )


def _fig8_claim() -> Claim:
    """Fig. 8: the late phase portraits lie on the leader's orbit."""
    r2 = _ex2()["r2"]

    lo, hi = FIG8_WINDOWS["late"]
    w = (r2.t >= lo) & (r2.t <= hi)
    err_late = float(np.max(np.abs(r2.position_error[w])))
    derr_late = float(np.max(np.abs(r2.velocity_error[w])))
    aq, adq = _amplitudes(r2)
    rel_late = max(err_late / float(aq.min()), derr_late / float(adq.min()))
    fig8_status = verdict(rel_late <= QUALITATIVE_REL.value, partial=rel_late > STRICT_REL.value)
    lead2 = example2().leader
    semi_q = np.abs(np.asarray(lead2.amp, float))
    semi_dq = np.abs(np.asarray(lead2.amp, float) * np.asarray(lead2.freq, float))
    # with equal scaling of the q and q̇ axes the orbit is a circle iff the semi-axes agree
    circular = [bool(np.isclose(a, b, rtol=1e-9)) for a, b in zip(semi_q, semi_dq, strict=True)]
    return Claim(
        id="fig8-phase-portraits",
        paper_ref="Sect. 4, Example 2, Fig. 8 (t in [2.25, 80] s; purple t in [67.5, 80] s)",
        statement="On t in [67.5, 80] s every follower's (q_ij, dq_ij) portrait lies on the "
        "leader's closed orbit.",
        status=fig8_status,
        quantitative=True,
        reason=f"on [{lo:g}, {hi:g}] s the followers deviate from the leader's orbit by up to "
        f"{_r(err_late):g} rad ({_r(rel_late):g} of its amplitude); that orbit is an ellipse, "
        "circular only under the figure's axis scaling",
        paper_value="purple circular portraits for t in [67.5, 80] s",
        reproduced_value={
            "max_q_error": _r(err_late),
            "max_dq_error": _r(derr_late),
            "relative_to_leader_amplitude": _r(rel_late),
            "decisions": [
                decision("late error / amplitude <= strict limit", rel_late, "<=", STRICT_REL),
                decision(
                    "late error / amplitude <= qualitative limit",
                    rel_late,
                    "<=",
                    QUALITATIVE_REL,
                ),
            ],
            "leader_semi_axes_q_rad": [_r(v) for v in semi_q],
            "leader_semi_axes_dq_rad_s": [_r(v) for v in semi_dq],
            "leader_orbit_circular": circular,
        },
        evidence=(NB2,),
        notes=(
            "The leader's orbit in the (q_j, q̇_j) plane has semi-axes "
            + ", ".join(
                f"{_r(a):g} rad x {_r(b):g} rad/s (joint {j + 1}, circle at equal axis "
                f"scaling: {c})"
                for j, (a, b, c) in enumerate(zip(semi_q, semi_dq, circular, strict=True))
            )
            + f". Largest follower deviation on [{lo:g}, {hi:g}] s: {_r(err_late):g} rad, "
            f"{_r(derr_late):g} rad/s ({_r(rel_late):g} of the leader's amplitude; "
            f"≤ {STRICT_REL.value:g} reproduces, ≤ {QUALITATIVE_REL.value:g} reproduces "
            "qualitatively): "
            f"{fig8_status}."
        ),
    )


#: The two laws of the Remark 3 claims: law name, label.
_REMARK3_LAWS = (("eq3", "Law (3)"), ("eq14", "Law (14)"))


@memo
def claims() -> list[Claim]:
    """All simulation claims (Figs. 2-8, Remark 2, the unspecified choices), one function each."""
    return [
        *(_ex1_tracking_claim(*spec) for spec in _EX1_TRACKING),
        _eq12_chatters_claim(),
        _eq3_chattering_free_claim(),
        _k3_claim(),
        _sampling_claim(),
        _horizon_claim(),
        _printed_coupling_claim(),
        _thm1_statement_claim(),
        _eq9_claim(),
        _gain_reading_claim(),
        _neighbour_positions_claim(),
        _eq14_information_claim(),
        *(_remark3_claim(*spec) for spec in _REMARK3_LAWS),
        _ex2_tracking_claim(),
        _fig8_claim(),
        _fhat0_claim(_ex1()["r3"]),
        *_interval_claims(),
    ]


def tracking_table(results: dict[str, SimulationResult]) -> str:
    """Markdown table of :func:`tracking_summary` for named runs (notebooks)."""
    rows = []
    for name, r in results.items():
        s = tracking_summary(r)
        st = s["settling_times_worst"]
        rows.append(
            [
                name,
                s["horizon"],
                *st.values(),
                s["residual_q_max"],
                s["residual_dq_max"],
                s["residual_relative_to_leader_amplitude"],
                _track_status(s),
            ]
        )
    header = [
        "run",
        "horizon s",
        *(f"settle {k} s" for k in st),
        "residual q rad",
        "residual dq rad/s",
        "relative",
        "status",
    ]
    return markdown_table(header, rows, digits=4)


def chattering_table(results: dict[str, SimulationResult]) -> str:
    """Markdown table of :func:`chattering_summary` for named sampled-data runs (notebooks)."""
    rows = []
    for name, r in results.items():
        c = chattering_summary(r)
        rows.append(
            [
                name,
                f"{r.sample_period * (1 if r.hold is None else int(r.hold[0])) * 1e3:g}",
                c["tv_per_s_mean"],
                c["tv_per_s_max"],
                c["hf_share_mean"],
                c["hf_share_max"],
            ]
        )
    header = [
        "run",
        "ZOH ms",
        "TV/s mean N m/s",
        "TV/s max",
        f"share > {F_CUT.value:g} Hz mean",
        "share max",
    ]
    return markdown_table(header, rows, digits=4)


def claims_table() -> str:
    """Markdown table (id, status, paper ref) of this module's claims (notebooks)."""
    return markdown_table(
        ["id", "status", "paper ref"], [[c.id, c.status, c.paper_ref] for c in claims()], digits=4
    )
