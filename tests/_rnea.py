"""Recursive Newton–Euler inverse dynamics of a planar revolute arm, written independently.

Used only to cross-check the Lagrangian derivation of :mod:`lagproof.dynamics`:
it shares no code with it (vector mechanics of each link instead of energies).
"""

import numpy as np


def _cross(a, b):
    """z-component of the planar cross product a × b."""
    return a[0] * b[1] - a[1] * b[0]


def rnea(m, l, lc, J, g, q, dq, ddq):
    """Joint torques τ = M(q)q̈ + C(q,q̇)q̇ + G(q) for one planar arm (1-D arrays)."""
    n = len(q)
    th = np.cumsum(q)
    w = np.cumsum(dq)
    al = np.cumsum(ddq)
    grav = np.array([0.0, g])  # a_base = +g ŷ: gravity as an upward base acceleration
    a_joint = grav.copy()
    a_com = []
    for k in range(n):
        u = np.array([np.cos(th[k]), np.sin(th[k])])
        perp = np.array([-u[1], u[0]])
        a_com.append(a_joint + lc[k] * (al[k] * perp - w[k] ** 2 * u))
        a_joint = a_joint + l[k] * (al[k] * perp - w[k] ** 2 * u)
    tau = np.zeros(n)
    f_next = np.zeros(2)
    n_next = 0.0
    for k in reversed(range(n)):
        u = np.array([np.cos(th[k]), np.sin(th[k])])
        f = m[k] * a_com[k] + f_next
        # moment about joint k: own inertia, own COM force, force passed on at the link end
        nk = J[k] * al[k] + _cross(lc[k] * u, m[k] * a_com[k]) + n_next + _cross(l[k] * u, f_next)
        tau[k] = nk
        f_next, n_next = f, nk
    return tau
