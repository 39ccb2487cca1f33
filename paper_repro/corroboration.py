"""The paper's Examples 1 and 2 as closed loops of :mod:`lagproof.proofs.corroborate`.

The library integrates law (3) (or (12)) and law (14)+(15) for any closed loop
(:class:`~lagproof.proofs.corroborate.Law3Setup`,
:class:`~lagproof.proofs.corroborate.Law14Setup`); this module fills them with the
printed data of :mod:`paper_repro.data` and the project's choices of
:mod:`paper_repro.examples` (gain reading, ``K3``), and fixes the horizons and RK4
steps of the corroboration.

Gain reading: :func:`example1_law3_setup` uses the project's default
(:data:`paper_repro.examples.GAIN_READING_DEFAULT`, per-joint gains).  The pointwise
bound of eq. (10) is corroborated with :data:`BOUND_GAIN_READING` instead: with
per-joint gains ``K1 = I_N ⊗ k1`` commutes with ``P ⊗ I`` and the printed and the
corrected Φ coincide, so only a reading with gains that differ between agents can
show which of the two bounds the trajectories obey.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from lagproof.dynamics import ArmParameters
from lagproof.leaders import SinusoidLeader
from lagproof.models import planar_arm
from lagproof.network import SinusoidDisturbance
from lagproof.proofs.corroborate import (
    Corroboration,
    Law3Setup,
    Law14Setup,
    corroborate_law3,
    corroborate_law14,
)
from lagproof.provenance import memo
from paper_repro.data import EXAMPLE1, EXAMPLE2, H_PRINTED, example_arm_parameters
from paper_repro.examples import (
    GAIN_READING_DEFAULT,
    K3_DEFAULT,
    GainReading,
    example1_gains,
    example2_H_P,
)

__all__ = [
    "BOUND_GAIN_READING",
    "EX1_STEP",
    "EX1_T_FINAL",
    "EX2_STEP",
    "EX2_T_FINAL",
    "corroborate_example1",
    "corroborate_example2",
    "example1_law3_setup",
    "example2_setup",
]

#: Chosen horizon (s) and RK4 step (s) of the Example 1 corroboration.
EX1_T_FINAL, EX1_STEP = 10.0, 1e-2
#: Chosen horizon (s) and RK4 step (s) of the Example 2 corroboration.
EX2_T_FINAL, EX2_STEP = 2.0, 4e-3
#: Gain reading for the pointwise bound of eq. (10): the printed Kronecker product taken
#: literally (agents 1-2 / 3-4 get different gains), so that printed and corrected Φ differ.
BOUND_GAIN_READING: GainReading = "per-agent-pairs"


def _disturbance(spec: Mapping, N: int) -> tuple[Callable[[float], np.ndarray], np.ndarray]:
    """``t -> f(t)`` (N, n) of a ``paper_repro.data`` disturbance entry, and its bound f*."""
    # the library's one sinusoidal disturbance (lagproof.network), as the simulations use it
    d = SinusoidDisturbance.from_spec(N, spec)
    return d, d.bound


def _numeric_arm(example: dict):
    params = [ArmParameters.from_dict(d) for d in example_arm_parameters(example)]
    return planar_arm(example["n"]).numeric(params)


def example1_law3_setup(
    *,
    coupling: str = "compact",
    gain_reading: GainReading = GAIN_READING_DEFAULT,
    K3: float = K3_DEFAULT,
    robust: str = "eq3",
) -> tuple[Law3Setup, np.ndarray]:
    """Law (3) (or (12)) on Example 1: printed gains, P, disturbance, initial state (Sect. 4).

    Parameters
    ----------
    coupling : {"compact", "printed"}
        As in :class:`~lagproof.proofs.corroborate.Law3Setup`.
    gain_reading : {"per-joint", "per-agent-pairs", "per-agent-alternating"}
        Reading of the printed gains (:func:`paper_repro.examples.example1_gains`).
    K3 : float
        Not given by the paper (it does not enter Φ); the default is the
        simulations' choice :data:`paper_repro.examples.K3_DEFAULT` on every joint of
        every agent.
    robust : {"eq3", "eq12"}
        The ``K3`` term of law (3) or of law (12).

    Returns
    -------
    setup : Law3Setup
    x0 : ndarray (N, 3n)
        The printed initial state ``[q, q̇, f̂]``.
    """
    E = EXAMPLE1
    N, n = E["N"], E["n"]
    gains = example1_gains(gain_reading)
    f, fstar = _disturbance(E["disturbance"], N)
    setup = Law3Setup(
        arm=_numeric_arm(E),
        leader=SinusoidLeader.from_spec(E["leader"]),
        H=H_PRINTED,
        P=E["P"],
        K1=gains.K1,
        K2=gains.K2,
        K3=np.full((N, n), K3),
        beta=gains.beta,
        gamma=E["gamma"],
        fstar=fstar,
        disturbance=f,
        coupling=coupling,
        robust=robust,
    )
    return setup, np.asarray(E["x0"], dtype=float).reshape(N, 3 * n)


def example2_setup(*, c2: float | None = None) -> tuple[Law14Setup, np.ndarray]:
    """Law (14)+(15) on Example 2: printed H, P = 0.23 I, c1, c2, Γ, initial state (Sect. 4).

    Parameters
    ----------
    c2 : float, optional
        Override of the printed ``c2`` (the weight of the analysis, not in the law).

    Returns
    -------
    setup : Law14Setup
    x0 : ndarray (N, 2n + d)
        The printed initial state ``[q, q̇, Θ̂]``.
    """
    E = EXAMPLE2
    N, n = E["N"], E["n"]
    arm = _numeric_arm(E)
    H, P = example2_H_P()
    setup = Law14Setup(
        arm=arm,
        leader=SinusoidLeader.from_spec(E["leader"]),
        H=H,
        P=P,
        c1=E["c1"],
        c2=E["c2"] if c2 is None else c2,
        Gamma=E["Gamma_scale"],
    )
    return setup, np.asarray(E["x0"], dtype=float).reshape(N, 2 * n + arm.d)


@memo
def corroborate_example1(
    coupling: str = "compact",
    t_final: float = EX1_T_FINAL,
    h: float = EX1_STEP,
    robust: str = "eq3",
    gain_reading: GainReading = GAIN_READING_DEFAULT,
) -> Corroboration:
    """V2 of eq. (7) along law (3) (or (12)) on Example 1 (cached per process).

    Parameters
    ----------
    coupling, robust : str
        As in :func:`example1_law3_setup`.
    t_final, h : float
        Horizon and RK4 step (tolerance from step halving).
    gain_reading : str
        As in :func:`example1_law3_setup`; :data:`BOUND_GAIN_READING` for the pointwise
        bound of eq. (10).

    Returns
    -------
    Corroboration
    """
    setup, x0 = example1_law3_setup(coupling=coupling, gain_reading=gain_reading, robust=robust)
    return corroborate_law3(setup, x0, t_final, h, example="Example 1")


@memo
def corroborate_example2(t_final: float = EX2_T_FINAL, h: float = EX2_STEP) -> Corroboration:
    """V4 of eq. (20), corrected and as printed, along law (14)+(15) on Example 2 (cached).

    Parameters
    ----------
    t_final, h : float
        Horizon and RK4 step (tolerance from step halving).

    Returns
    -------
    Corroboration
    """
    setup, x0 = example2_setup()
    return corroborate_law14(setup, x0, t_final, h, example="Example 2")
