"""One closed-loop run of a scenario: trajectories, metrics, a plot (``lagproof simulate``).

The scenario's nominal replica, simulated as the Monte Carlo simulates every replica
(:mod:`lagproof.robustness`: sampled-data mode, ZOH at ``[simulation].sample_period``,
RK4 between samples, the scenario's law from the registry :mod:`lagproof.laws`), but
with its trajectories kept: :func:`run_nominal` returns them with the
:class:`~lagproof.metrics.ClosedLoopMetrics`; :func:`write_nominal` writes
``trajectory.parquet`` (long format, typed columns, units in the schema metadata),
``metrics.json`` and ``tracking.png``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from lagproof._atomic import atomic_path, atomic_write_text
from lagproof.metrics import ClosedLoopMetrics, result_metrics
from lagproof.models import planar_arm
from lagproof.scenario.model import MonteCarloSetup, ReplicaDisturbance, RunSettings, Scenario
from lagproof.simulate import (
    Network,
    SimulationDiverged,
    SimulationFailed,
    SimulationResult,
    simulate,
)

__all__ = [
    "CERTIFICATE_SCOPE",
    "NominalRun",
    "SampledCheck",
    "run_nominal",
    "sampled_check",
    "short_settings",
    "write_nominal",
]

#: Files :func:`write_nominal` writes (the ``simulate`` command owns these names).
FILES = ("trajectory.parquet", "metrics.json", "tracking.png")

#: Columns of ``trajectory.parquet``: name -> (unit, meaning).
COLUMNS = {
    "t": ("s", "time of the recorded sample"),
    "agent": ("", "follower i, 1-based as the paper numbers agents"),
    "joint": ("", "joint j, 1-based"),
    "q": ("rad", "q_ij(t)"),
    "dq": ("rad/s", "dq_ij/dt(t)"),
    "tau": ("N m", "applied torque tau_ij(t) (held over the sample)"),
    "q0": ("rad", "leader q0_j(t)"),
    "dq0": ("rad/s", "leader dq0_j/dt(t)"),
}


@dataclass(frozen=True, eq=False)
class NominalRun:
    """One run: its status, message, metrics and (when it finished) trajectories.

    Attributes
    ----------
    scenario : str
        Scenario name.
    law : str
        Registered law name (:mod:`lagproof.laws`).
    status : {"ok", "not_settled", "diverged"}
        As the Monte Carlo's replica statuses.
    message : str
    metrics : ClosedLoopMetrics or None
        ``None`` when the run diverged.
    result : SimulationResult or None
    corrections : tuple of str
        Corrections of the printed law the run used (:mod:`lagproof.provenance`).
    settings : dict
        The run settings (``[simulation]``).
    """

    scenario: str
    law: str
    status: str
    message: str
    metrics: ClosedLoopMetrics | None
    result: SimulationResult | None
    corrections: tuple[str, ...]
    settings: dict


def run_nominal(setup: MonteCarloSetup | Scenario, scenario: str | None = None) -> NominalRun:
    """Simulate the nominal closed loop of ``setup`` (module docstring).

    Parameters
    ----------
    setup : MonteCarloSetup or Scenario
        A :class:`~lagproof.scenario.Scenario` (its own law and settings:
        :meth:`~lagproof.scenario.Scenario.setup`), or a set-up built from one.
    scenario : str, optional
        The name for the result (default: the scenario's name, else ``"scenario"``).

    Returns
    -------
    NominalRun
        ``status`` ``"ok"`` (settled below ``settle_q``), ``"not_settled"`` or
        ``"diverged"`` (state beyond ``state_bound``; no metrics then).
    """
    if isinstance(setup, Scenario):
        scenario = setup.name if scenario is None else scenario
        setup = setup.setup()
    scenario = "scenario" if scenario is None else scenario
    st = setup.settings
    plant = planar_arm(setup.n).numeric(list(setup.params))
    dist = None
    if setup.disturbance is not None:
        dist = ReplicaDisturbance(*setup.disturbance.arrays(setup.N))
    law = setup.law.build(1)
    net = Network(plant, setup.graph, dist)
    base = {"scenario": scenario, "law": setup.law.equation, "settings": asdict(st)}
    try:
        r = simulate(
            net,
            law,
            setup.leader,
            setup.initial,
            st.horizon,
            **st.sampled(),
        )
    except SimulationDiverged as exc:
        msg = (
            f"law ({setup.law.equation}) diverged at t = {exc.t:.6g} s, agent {exc.agent + 1} "
            f"(1-based): {exc.reason}"
        )
        corr = tuple(sorted(c.name for c in law.corrections(setup.graph)))
        return NominalRun(**base, status="diverged", message=msg, metrics=None, result=None,
                          corrections=corr)  # fmt: skip
    m = result_metrics(r, st.settle_q, st.residual_fraction, st.f_cut)
    status = "ok" if math.isfinite(m.settling_time) else "not_settled"
    msg = (
        f"law ({setup.law.equation}): residual |q - q0| {m.residual_q:.4g} rad over the last "
        f"{st.residual_fraction:g} of {st.horizon:g} s; "
        + (f"settled below {st.settle_q:g} rad at {m.settling_time:.4g} s" if status == "ok"
           else f"not settled below {st.settle_q:g} rad")
    )  # fmt: skip
    return NominalRun(
        **base,
        status=status,
        message=msg,
        metrics=m,
        result=r,
        corrections=tuple(r.corrections),
    )


def _jsonable(x: Any) -> Any:
    if isinstance(x, float):
        return float(f"{x:.6g}") if math.isfinite(x) else str(x)
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    return x


def write_nominal(run: NominalRun, outdir: Path | str, plot: bool = True) -> list[Path]:
    """Write ``metrics.json`` and, when the run finished, ``trajectory.parquet`` and
    ``tracking.png`` into ``outdir`` (each atomically: temporary file, then rename).

    Parameters
    ----------
    run : NominalRun
    outdir : path-like
        Created if missing.
    plot : bool
        Also ``tracking.png`` (when the run finished).

    Returns
    -------
    list of Path
        The files written.
    """
    from lagproof import __version__

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    meta = {
        "scenario": run.scenario,
        "law": run.law,
        "lagproof_version": __version__,
        "written": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    r = run.result
    if r is not None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        T, N, n = r.q.shape
        cols = {
            "t": np.repeat(r.t, N * n),
            "agent": np.tile(np.repeat(np.arange(1, N + 1, dtype=np.int32), n), T),
            "joint": np.tile(np.arange(1, n + 1, dtype=np.int32), T * N),
            "q": r.q.reshape(-1),
            "dq": r.dq.reshape(-1),
            "tau": r.tau.reshape(-1),
            "q0": np.repeat(r.q0, N, axis=0).reshape(-1),
            "dq0": np.repeat(r.dq0, N, axis=0).reshape(-1),
        }
        fields = [
            pa.field(k, pa.array(v).type, metadata={"unit": u, "description": d})
            for k, (u, d) in COLUMNS.items()
            for v in [cols[k]]
        ]
        schema = pa.schema(fields, metadata={k: str(v) for k, v in meta.items()})
        table = pa.table(cols, schema=schema)
        target = outdir / "trajectory.parquet"
        with atomic_path(target) as tmp:
            pq.write_table(table, tmp)
        written.append(target)
        if plot:
            written.append(_plot(run, outdir / "tracking.png"))
    doc = {
        **meta,
        "status": run.status,
        "message": run.message,
        "metrics": None if run.metrics is None else _jsonable(asdict(run.metrics)),
        "units": {"residual_q": "rad", "residual_dq": "rad/s", "settling_time": "s",
                  "chattering_tv": "N m/s", "chattering_hf": "", "peak_torque": "N m"},
        "corrections": list(run.corrections),
        "settings": _jsonable(run.settings),
    }  # fmt: skip
    written.append(atomic_write_text(outdir / "metrics.json", json.dumps(doc, indent=1) + "\n"))
    return written


def _plot(run: NominalRun, target: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lagproof.plotting_sim import plot_tracking

    fig = plot_tracking(run.result, "q", title=f"{run.scenario}: law ({run.law})")
    try:
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format="png", dpi=120)
    finally:
        plt.close(fig)
    return target


#: Seconds of the sampled loop ``certify`` and ``synthesize`` run beside a certificate.
SAMPLED_CHECK_SECONDS = 2.0

#: What an LMI certificate of Theorem 1 covers (printed beside every certificate).
CERTIFICATE_SCOPE = (
    "scope: the certificate is for Theorem 1's continuous-time closed loop (law (3) applied "
    "continuously: no sampling, no delay, no measurement noise)"
)


@dataclass(frozen=True)
class SampledCheck:
    """A short run of the sampled closed loop beside a continuous-time certificate.

    Attributes
    ----------
    status : {"ok", "not_settled", "diverged", "failed", "skipped"}
        The run's status (:class:`NominalRun`), ``"failed"`` (the integrator gave up), or
        ``"skipped"`` (no simulation sections, or too expensive).
    message : str
        One line for the user.
    """

    status: str
    message: str


def short_settings(st: RunSettings, seconds: float = SAMPLED_CHECK_SECONDS) -> RunSettings:
    """``st`` cut to about ``seconds`` (whole samples; at least two recorded ones).

    Parameters
    ----------
    st : RunSettings
    seconds : float

    Returns
    -------
    RunSettings
        With the horizon, fine window and segment fitted to the short run.
    """
    from dataclasses import replace

    h = st.sample_period
    T = min(st.horizon, max(2 * st.record_every * h, round(seconds / h) * h))
    return replace(st, horizon=T, fine_window=min(st.fine_window, T / 2), segment=T)


def sampled_check(
    path: Path | str, seconds: float = SAMPLED_CHECK_SECONDS, gains: Any = None
) -> SampledCheck:
    """Run law (3) sampled as the scenario samples it for ``seconds`` (never raises).

    A certificate of Theorem 1's LMI is about the continuous-time loop; a scenario whose
    ``[simulation]`` samples the law (ZOH at ``sample_period``) can still blow up (3-link arms
    at 1 ms).  This runs the scenario's nominal replica under law (3) for a short horizon
    (the cost estimate first) and says what it saw.

    Parameters
    ----------
    path : path-like
        The scenario file.
    seconds : float
        Horizon of the short run (capped at the scenario's own horizon).
    gains : lagproof.lmi.Gains, optional
        ``K1, K2, β`` to run instead of the scenario's (``synthesize``'s best gains).

    Returns
    -------
    SampledCheck
    """
    from dataclasses import replace

    from lagproof.cost import CostError, require_affordable_montecarlo
    from lagproof.scenario import load_scenario

    try:
        sc = load_scenario(path, require_gains=False)
        if sc.params is None or sc.leader is None or sc.initial is None:
            return SampledCheck("skipped", "sampled loop: not checked (the scenario has no "
                                "[arms], [leader] and [initial] to simulate)")  # fmt: skip
        st = short_settings(sc.settings, seconds)
        h, T = st.sample_period, st.horizon
        setup = sc.setup("3", st)
        if gains is not None:
            law = replace(setup.law, K1=gains.K1, K2=gains.K2, beta=gains.beta)
            setup = replace(setup, law=law)
        require_affordable_montecarlo(
            str(path), "the sampled check", replicas=1, N=sc.N, n=setup.n, horizon=T,
            sample_period=h, chunk_size=1, workers=1, record_every=st.record_every,
        )  # fmt: skip
    except (ValueError, CostError) as exc:
        return SampledCheck("skipped", f"sampled loop: not checked ({exc})")
    who = "law (3)" if gains is None else "synthesised gains, law (3)"
    head = f"sampled loop ({who}, ZOH h = {h:g} s, first {T:g} s): "
    try:
        run = run_nominal(setup, sc.name)
    except (SimulationFailed, ArithmeticError, np.linalg.LinAlgError) as exc:
        # the integrator gave up (a singular inertia matrix, a budget): said, not raised --
        # the certificate beside it stands on its own
        return SampledCheck("failed", head + f"the run failed ({type(exc).__name__}: {exc})")
    if run.status == "diverged":
        return SampledCheck("diverged", head + run.message + " -- the continuous-time "
                            "certificate does not cover this sampling period")  # fmt: skip
    m = run.metrics
    return SampledCheck(
        run.status,
        head + f"finite; |q - q0| over its last {st.residual_fraction:g}: {m.residual_q:.3g} rad, "
        f"peak torque {m.peak_torque:.3g} N m (a short run: evidence, not a proof)",
    )
