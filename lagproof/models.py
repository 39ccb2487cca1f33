"""Canonical systems shared by the tests, the notebooks and ``paper_repro``.

Like ``sympy.physics.mechanics.models``: one place that builds the standard
manipulators, so every user of the suite derives them the same way.
"""

from __future__ import annotations

from functools import cache

from lagproof.dynamics import ArmParameters, PlanarArm

__all__ = ["ArmParameters", "planar_arm"]


@cache
def planar_arm(n: int) -> PlanarArm:
    """The ``n``-link planar revolute arm with gravity in the plane (cached: symbolic derivation).

    Examples
    --------
    >>> arm = planar_arm(2)
    >>> arm.M.shape
    (2, 2)
    """
    return PlanarArm(n)
