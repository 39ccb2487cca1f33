"""Realistic inputs for the library tests: the files of ``scenarios/``, read by lagproof.

The library tests never import ``paper_repro`` (``tests/test_layering.py``).  Where they
need a concrete network they take Example 1 or 2 as the scenario files state them
(``scenarios/example1.toml``, ``example2.toml``, ``example1_printed_P.toml``), read through
:mod:`lagproof.scenario` and built into what :func:`lagproof.simulate.simulate` takes with
lagproof alone.  That these files describe the paper's examples is checked with the paper
tests (``tests/paper/test_robustness_paper.py``).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

import numpy as np

from lagproof.certify import ExactProblem
from lagproof.controllers import ControlLaw
from lagproof.leaders import SinusoidLeader
from lagproof.models import planar_arm
from lagproof.scenario import Scenario, load_scenario
from lagproof.simulate import InitialState, Network, SinusoidDisturbance

#: The repository root (this file is ``tests/_scenarios.py``).
ROOT = Path(__file__).resolve().parents[1]
#: The scenario files.
SCEN = ROOT / "scenarios"


@functools.cache
def scenario(name: str = "example1") -> Scenario:
    """``scenarios/<name>.toml`` as ``certify`` reads it (exact graph, gains, ``P``)."""
    return load_scenario(SCEN / f"{name}.toml")


def problem(name: str = "example1") -> ExactProblem:
    """The exact Theorem 1 problem of a scenario (``example1``: per-joint gains, derived Φ,
    Lyapunov form ``PH``)."""
    return scenario(name).problem


def example_H() -> np.ndarray:
    """``H = L + B`` of Example 1's network as ``scenarios/example1_printed_P.toml`` gives it
    (the matrix itself, not built from edges; floats, a fresh copy)."""
    return problem("example1_printed_P").H_float()


def example_P() -> np.ndarray:
    """The ``P`` given in ``scenarios/example1_printed_P.toml`` (floats, a fresh copy)."""
    return np.array(scenario("example1_printed_P").P, dtype=float)


@dataclasses.dataclass(frozen=True, eq=False)
class ClosedLoop:
    """What :func:`lagproof.simulate.simulate` needs for one scenario."""

    network: Network
    law: ControlLaw
    leader: SinusoidLeader
    initial: InitialState


def closed_loop(name: str = "example1", **law: Any) -> ClosedLoop:
    """The nominal closed loop of ``scenarios/<name>.toml``.

    Parameters
    ----------
    name : str
        ``"example1"`` (law (3), disturbance) or ``"example2"`` (law (14)+(15)).
    **law
        Fields of the scenario's :class:`~lagproof.robustness.LawSpec` to change
        (``equation="12"``, ``K3=2.0``, ``adaptation="printed"``, ``coupling="printed"``).

    Returns
    -------
    ClosedLoop
    """
    sc = load_scenario(SCEN / f"{name}.toml", require_gains=False)
    mc = sc.setup()
    spec = dataclasses.replace(mc.law, **law)
    d = sc.disturbance
    dist = None if d is None else SinusoidDisturbance.from_spec(sc.N, dataclasses.asdict(d))
    plant = planar_arm(sc.n).numeric(list(mc.params))
    return ClosedLoop(Network(plant, mc.graph, dist), spec.build(1), mc.leader, mc.initial)
