"""Canonical systems shared by the tests, the notebooks and ``paper_repro``.

Like ``sympy.physics.mechanics.models``: one place that builds the standard
manipulators, so every user of the suite derives them the same way.
"""

from __future__ import annotations

from functools import cache

from lagproof.dynamics import ArmParameters, PlanarArm

__all__ = ["ArmParameters", "planar_arm"]


def planar_arm(n: int) -> PlanarArm:
    """The ``n``-link planar revolute arm with gravity in the plane (cached: symbolic derivation).

    Parameters
    ----------
    n : int
        Number of links (``>= 1``); a bool (``True``) or float is a ``TypeError``, not
        one link.

    Returns
    -------
    PlanarArm

    Examples
    --------
    >>> arm = planar_arm(2)
    >>> arm.M.shape
    (2, 2)
    """
    if isinstance(n, bool) or not isinstance(n, int):
        raise TypeError(f"n must be an integer number of links, got {n!r} ({type(n).__name__})")
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    return _planar_arm(n)


@cache
def _planar_arm(n: int) -> PlanarArm:
    # validated first: functools.cache would map True to a cached planar_arm(1) (True == 1)
    return PlanarArm(n)
