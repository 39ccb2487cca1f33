"""The paper's example set-ups and runs (paper_repro.examples, paper_repro.runs) under
lagproof.simulate (the library's own tests: tests/test_simulate.py)."""

from __future__ import annotations

import numpy as np
import pytest

from lagproof.simulate import InitialState, simulate
from paper_repro.data import EXAMPLE1, EXAMPLE2
from paper_repro.examples import example1, example2
from paper_repro.runs import paper_run


def test_printed_initial_values_split():
    s = example1()
    x0 = EXAMPLE1["x0"]
    np.testing.assert_array_equal(s.initial.q[0], x0[0:2])
    np.testing.assert_array_equal(s.initial.dq[0], x0[2:4])
    np.testing.assert_array_equal(s.initial.est[3], x0[22:24])
    s2 = example2()
    np.testing.assert_array_equal(s2.initial.est[1], EXAMPLE2["x0"][13:18])
    with pytest.raises(ValueError, match="x0 must have length"):
        InitialState.from_stacked(x0[:-1], 4, 2, 2)


def test_example1_short_run_reduces_error():
    for law in ("eq3", "eq12"):
        r = paper_run("example1", law=law, horizon=5.0)
        e = np.abs(r.position_error).max(axis=(1, 2))
        ev = np.abs(r.velocity_error).max(axis=(1, 2))
        assert e[-1] < 0.6 * e[0]
        assert ev[-1] < 0.2 * ev[0]
        assert r.mode == "sampled" and r.sample_period == 1e-3 and r.rtol is None
        assert np.all(np.diff(r.estimates, axis=0) >= 0)  # d f̂/dt = γ|M⁻¹η| >= 0


def test_example2_short_run_reduces_error():
    r = paper_run("example2", horizon=6.0)
    e = np.abs(r.position_error).max(axis=(1, 2))
    assert e[-1] < 0.5 * e[0]
    assert r.mode == "adaptive" and r.rtol == 1e-8 and r.method == "DOP853"
    assert r.estimates.shape == (r.t.size, 4, 5)


def test_adaptive_mode_converges_with_tolerance():
    """Example 2 at rtol 1e-6 and at the ledger's 1e-8 agree: the integrator is resolved."""
    s = example2()
    a = simulate(s.network, s.law, s.leader, s.initial, 3.0, rtol=1e-6, atol=1e-8)
    b = paper_run("example2", horizon=3.0)
    assert np.max(np.abs(a.q - b.q)) < 1e-4
    assert np.max(np.abs(a.q - b.q)) > 0  # two genuinely different integrations


#: Law (3) closed loop vs the independent RHS: the engine holds τ over each sample (ZOH),
#: the reference re-evaluates it at every RK4 stage, so they differ by O(h): measured
#: 1.7e-3 rad / 4.2e-3 rad/s at h = 1 ms over 0.5 s; bound with a 2-3x margin.
LAW3_ZOH_ATOL = 5e-3


@pytest.mark.slow
def test_law3_closed_loop_matches_independent_rhs():
    """``simulate`` + ``Eq3Law`` against ``Law3Setup.rhs`` of lagproof.proofs.corroborate.

    The reference is written separately (its own gains, disturbance, coupling and
    state layout ``[q, q̇, f̂]``); with the per-joint gain reading it is the same
    closed loop (compact coupling, d f̂/dt = γ|M⁻¹η|).  Both discretisations must
    converge to the same trajectory: the gap halves when h halves.
    """
    from lagproof.proofs.corroborate import rk4
    from paper_repro.corroboration import example1_law3_setup

    s = example1()
    ref, x0 = example1_law3_setup(gain_reading="per-joint")
    np.testing.assert_array_equal(x0[:, :2], s.initial.q)
    horizon, n = 0.5, s.network.n
    gaps = []
    for h in (1e-3, 5e-4):
        r = simulate(s.network, s.law, s.leader, s.initial, horizon, sample_period=h)
        assert r.mode == "sampled"
        t_ref, X = rk4(ref.rhs, x0, horizon, h)
        np.testing.assert_allclose(r.t, t_ref, atol=1e-12)
        gap = max(
            np.max(np.abs(r.q - X[:, :, :n])),
            np.max(np.abs(r.dq - X[:, :, n : 2 * n])),
            np.max(np.abs(r.estimates - X[:, :, 2 * n :])),
        )
        gaps.append(gap)
    assert gaps[0] < LAW3_ZOH_ATOL
    assert 1.8 < gaps[0] / gaps[1] < 2.2  # first order in h: the same limit trajectory
