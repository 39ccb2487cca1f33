"""The random draws of the robustness Monte Carlo: everything random about one replica.

Replica ``r`` of a run with seed ``seed`` draws from ``np.random.default_rng([seed, r])``
only (:func:`_draw`), so its draw does not depend on the chunking or on which other
replicas fail:

* offsets of the initial conditions ``q(0), q̇(0)`` and of the estimator states
  (uniform); one offset array per estimator kind, so that laws (3)/(12) and law
  (14)+(15) see the same ``q``, ``q̇`` draws;
* the plant parameters: masses and lengths of every link of every agent, relative
  uniform offsets (:func:`_perturbed`) -- the unknown parameters law (14) adapts to;
* the controller's model, which laws (3)/(12) cancel exactly: relative offsets *from the
  plant's*;
* the disturbance of eq. (2): amplitude multiplier and frequency multiplier;
* the sampling period (an integer multiple ``hold`` of the base period ``h``), the
  standard deviations of the measurement noise on ``q``, ``q̇`` and the communication
  delay in samples.

The ranges are :class:`lagproof.scenario.model.PerturbationRanges`; a draw is a
:class:`_Draw`, whose :meth:`_Draw.row` are its columns of ``replicas.parquet``.  The
per-sample noise itself is :mod:`lagproof.imperfect`'s; running the replicas is
:mod:`lagproof.robustness`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lagproof.dynamics import ArmParameters
from lagproof.scenario.model import MonteCarloSetup, PerturbationRanges

__all__: list[str] = []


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
