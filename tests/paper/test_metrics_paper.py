"""lagproof.metrics on the paper's Example 2 run (paper_repro.runs) with its printed P, c1, c2
and Γ (the library's own tests: tests/test_metrics.py)."""

from __future__ import annotations

import numpy as np

from lagproof.metrics import lyapunov_theorem2, lyapunov_theorem2_terms
from paper_repro.data import EXAMPLE2
from paper_repro.examples import example2
from paper_repro.runs import paper_run

#: Relative increase of V per output step tolerated as integration error (rtol 1e-8 runs).
V_INCREASE_TOL = 1e-6


def test_lyapunov_theorem2_nonincreasing_on_example2():
    """Along law (14)+(15) the (c2-weighted) eq. (20) function must not increase."""
    r = paper_run("example2", horizon=6.0)
    s = example2()
    args = (
        r,
        s.network,
        EXAMPLE2["P_scale"] * np.eye(4),
        EXAMPLE2["c2"],
        EXAMPLE2["Gamma_scale"],
        EXAMPLE2["c1"],
    )
    V = lyapunov_theorem2(*args)
    assert np.max(np.diff(V)) <= V_INCREASE_TOL * V[0]
    assert V[-1] < 0.8 * V[0]
    terms = lyapunov_theorem2_terms(*args)
    np.testing.assert_allclose(terms.V, V, rtol=1e-12)
    assert np.all((terms.parameter_share >= 0) & (terms.parameter_share <= 1))
    # Θ̃ term at t = 0 from the printed initial estimates, computed directly
    theta_err = np.asarray(s.network.plant.theta) - s.initial.est
    expected = 0.5 * EXAMPLE2["c2"] / EXAMPLE2["Gamma_scale"] * np.sum(theta_err**2)
    np.testing.assert_allclose(terms.parameter[0], expected, rtol=1e-12)
