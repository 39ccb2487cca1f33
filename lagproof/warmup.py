"""Compile the kernels before timing anything (test sessions, benchmarks).

Kept apart from :mod:`lagproof.kernels` because it builds a small closed loop (controllers,
simulate, models), which themselves use the kernels.
"""

from __future__ import annotations

import numpy as np

from lagproof.kernels import law_kernel, plant_kernel

__all__ = ["warm_up"]


def warm_up(joints: tuple[int, ...] = (2, 3)) -> None:
    """Compile (or load from numba's disk cache) the kernels of 2- and 3-link arms.

    A few seconds on a fresh machine, once; a fraction of a second afterwards.  Test
    sessions call it first so that no timed test pays the compilation.

    Parameters
    ----------
    joints : tuple of int
        The arms (links) whose plant kernels to compile.
    """
    from lagproof.controllers import Eq3Gains, Eq3Law, GraphArrays
    from lagproof.dynamics import ArmParameters
    from lagproof.leaders import SinusoidLeader
    from lagproof.models import planar_arm
    from lagproof.simulate import FastPlant, InitialState, Network, SinusoidDisturbance, simulate

    if law_kernel("eq3_family") is None:
        return
    for n in joints:
        arm = planar_arm(n)
        if plant_kernel(arm) is None:
            return
        p = ArmParameters.uniform_rods([1.0] * n, [1.0] * n)
        one = (1.0,) * n
        dist = SinusoidDisturbance(N=2, scale=0.1, amp=one, freq=one,
                                   phase_per_agent=(0.0,) * n, kind=("sin",) * n)  # fmt: skip
        graph = GraphArrays(np.zeros((2, 2)), np.ones(2))
        net = Network(FastPlant(arm.numeric([p, p])), graph, dist)
        law = Eq3Law(Eq3Gains(K1=0.1, K2=0.1, K3=0.1, beta=1.0, gamma=0.1))
        leader = SinusoidLeader(amp=np.full(n, 0.1), freq=np.ones(n))
        z = np.zeros((2, n))
        simulate(net, law, leader, InitialState(z, z, z), 0.002)
