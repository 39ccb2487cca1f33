"""Tests of lagproof.simulate and lagproof.leaders.

The closed loops are those of scenarios/example{1,2}.toml (tests/_scenarios.py); the paper's
example set-ups and runs: tests/paper/test_simulate_paper.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.controllers import ControlLaw, Eq14Gains, Eq14Law, InformationUse
from lagproof.leaders import FunctionLeader, SinusoidLeader
from lagproof.simulate import (
    AdaptiveSettings,
    FastPlant,
    InitialState,
    Network,
    SampledSettings,
    SimulationBudget,
    SimulationBudgetExceeded,
    SimulationDiverged,
    SimulationFailed,
    SinusoidDisturbance,
    simulate,
    simulation_settings,
)
from tests._scenarios import closed_loop

#: Agreement of two integrations of the same smooth trajectory.
SAME_TRAJECTORY = 1e-9
#: Floating-point round-off of the same arithmetic in a different order.
ROUNDOFF = 1e-12


def test_disturbance_matches_printed_formula():
    f = closed_loop("example1").network.disturbance
    t = 1.7
    for i in range(1, 5):
        expected = 0.6 * np.array(
            [0.25 * np.sin(0.9 * t + 0.02 * i), 0.5 * np.cos(0.6 * t + 0.03 * i)]
        )
        np.testing.assert_allclose(f(t)[i - 1], expected, atol=ROUNDOFF)
    np.testing.assert_allclose(f.bound, np.tile([0.15, 0.3], (4, 1)))
    with pytest.raises(ValueError, match="kind"):
        SinusoidDisturbance(2, 1.0, (1.0,), (1.0,), (0.0,), ("tan",))


def test_leader_matches_printed_formula():
    lead = closed_loop("example1").leader
    t = np.array([0.0, 0.4, 3.0])
    s = lead.signals(t)
    np.testing.assert_allclose(s.q0[:, 0], 0.21 * np.sin(0.82 * t), atol=ROUNDOFF)
    np.testing.assert_allclose(s.q0[:, 1], 0.2 + 0.26 * np.cos(0.5 * t), atol=ROUNDOFF)
    np.testing.assert_allclose(s.dq0[:, 1], -0.13 * np.sin(0.5 * t), atol=ROUNDOFF)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 20.0), st.floats(0.1, 3.0), st.floats(-2.0, 2.0))
def test_sinusoid_derivatives(t, w, phase):
    lead = SinusoidLeader(amp=[0.3, 1.2], freq=[w, 2 * w], phase=[phase, 0.0], offset=[0.1, 0])
    h = 1e-5
    s, sp, sm = lead.signals(t), lead.signals(t + h), lead.signals(t - h)
    np.testing.assert_allclose(s.dq0, (sp.q0 - sm.q0) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(s.ddq0, (sp.dq0 - sm.dq0) / (2 * h), atol=1e-6)


#: Errors of FunctionLeader's balanced central differences (first / second difference).
FD_FIRST_ATOL = 1e-9
FD_SECOND_ATOL = 4e-7


def test_function_leader_finite_differences_match_exact():
    exact = SinusoidLeader(amp=[0.25, 0.375], freq=[1.9, 1.9], phase=[np.pi / 2, 0.0])
    fl = FunctionLeader(n=2, q0=lambda t: exact.signals(t).q0)
    t = np.linspace(0, 3, 7)
    a, b = fl.signals(t), exact.signals(t)
    # balanced steps (FunctionLeader docstring): ~1e-10 and ~4e-8 measured; 10x margin
    np.testing.assert_allclose(a.dq0, b.dq0, atol=FD_FIRST_ATOL)
    np.testing.assert_allclose(a.ddq0, b.ddq0, atol=FD_SECOND_ATOL)
    via_dq0 = FunctionLeader(
        n=2, q0=lambda t: exact.signals(t).q0, dq0=lambda t: exact.signals(t).dq0
    )
    np.testing.assert_allclose(via_dq0.signals(t).ddq0, b.ddq0, atol=FD_FIRST_ATOL)
    # the round-off term 4ε|q|/h² dominates a too small fixed step
    small = FunctionLeader(n=2, q0=lambda t: exact.signals(t).q0, fd_step=1e-5).signals(t)
    assert np.max(np.abs(small.ddq0 - b.ddq0)) > 10 * np.max(np.abs(a.ddq0 - b.ddq0))
    with pytest.raises(ValueError, match="returned shape"):
        FunctionLeader(n=3, q0=lambda t: np.zeros(2)).signals(0.0)
    with pytest.raises(ValueError, match="fd_step"):
        FunctionLeader(n=2, q0=lambda t: np.zeros(2), fd_step=0.0)


def test_fast_plant_matches_numeric_arm():
    s = closed_loop("example2")
    plant = s.network.plant
    fast = FastPlant(plant)
    rng = np.random.default_rng(0)
    q, dq, xi, dxi = (rng.normal(size=(4, 2)) for _ in range(4))
    t = fast.terms(q, dq)
    np.testing.assert_allclose(t.M, plant.M(q), atol=ROUNDOFF)
    np.testing.assert_allclose(t.Cdq, np.einsum("kij,kj->ki", plant.C(q, dq), dq), atol=1e-11)
    np.testing.assert_allclose(t.G, plant.G(q), atol=ROUNDOFF)
    np.testing.assert_allclose(fast.Y(q, dq, xi, dxi), plant.Y(q, dq, xi, dxi), atol=1e-11)
    np.testing.assert_allclose(fast.forward(q, dq, xi), plant.forward(q, dq, xi), atol=1e-10)


def test_stacked_blocks_match_single_runs():
    a, b = closed_loop("example1"), closed_loop("example1", K3=2.0)
    net = Network.stack([a.network, b.network])
    from lagproof.controllers import Eq3Gains, Eq3Law

    ga, gb = a.law.gains, b.law.gains

    def twice(x):  # the same per-agent gains on both copies
        return np.concatenate([np.broadcast_to(x, (4, 2))] * 2)

    gains = Eq3Gains(
        K1=twice(ga.K1),
        K2=twice(ga.K2),
        K3=np.repeat([0.5, 2.0], 4)[:, None] * np.ones((8, 2)),
        beta=twice(ga.beta),
        gamma=ga.gamma,
    )
    init = InitialState.stack([a.initial, b.initial])
    r = simulate(net, Eq3Law(gains), a.leader, init, 0.5)
    ra = simulate(a.network, a.law, a.leader, a.initial, 0.5)
    rb = simulate(b.network, Eq3Law(gb), b.leader, b.initial, 0.5)
    np.testing.assert_allclose(r.select_agents(slice(0, 4)).q, ra.q, atol=ROUNDOFF)
    np.testing.assert_allclose(r.select_agents(slice(4, 8)).tau, rb.tau, atol=1e-10)


def test_sampled_mode_matches_adaptive_for_smooth_law():
    """ZOH error of the smooth law (14) is first order in h (sampled mode converges)."""
    s = closed_loop("example2")
    ref = simulate(s.network, s.law, s.leader, s.initial, 1.0, mode="adaptive", output_dt=0.01)
    errs = []
    for h in (2e-3, 1e-3):
        r = simulate(
            s.network,
            s.law,
            s.leader,
            s.initial,
            1.0,
            mode="sampled",
            sample_period=h,
            record_every=round(0.01 / h),
        )
        errs.append(np.max(np.abs(r.q - ref.q)))
    # initial transient of Example 2 is violent (|τ| ~ 200 N m): 1.5e-2 rad after 1 s at 1 ms
    assert errs[1] < 3e-2
    assert 1.6 < errs[0] / errs[1] < 2.5  # first order: halving h halves the error


def test_rk4_substeps_do_not_change_sampled_result():
    s = closed_loop("example1")
    a = simulate(s.network, s.law, s.leader, s.initial, 0.5, substeps=1)
    b = simulate(s.network, s.law, s.leader, s.initial, 0.5, substeps=4)
    assert np.max(np.abs(a.q - b.q)) < SAME_TRAJECTORY


def test_multirate_hold_equals_slower_sampling():
    s = closed_loop("example1")
    a = simulate(
        s.network,
        s.law,
        s.leader,
        s.initial,
        0.4,
        sample_period=1e-3,
        hold=np.full(4, 2),
        record_every=2,
    )
    b = simulate(s.network, s.law, s.leader, s.initial, 0.4, sample_period=2e-3, substeps=2)
    np.testing.assert_allclose(a.q, b.q, atol=1e-11)
    np.testing.assert_allclose(a.tau, b.tau, atol=1e-9)
    with pytest.raises(ValueError, match="hold"):
        simulate(s.network, s.law, s.leader, s.initial, 0.4, hold=np.zeros(4, int))


class _Unstable(ControlLaw):
    """τ_i = k_i q̇_i with k > 0 for one agent: positive velocity feedback, blows up."""

    equation = "test"
    estimate_name = "none"

    def __init__(self, agent):
        self.agent = agent

    def n_estimates(self, n, d):
        return 1

    def check(self, N, n, d):
        pass

    information_claimed = information_needed = InformationUse(
        False, False, True, "none", False, False, "none"
    )

    def evaluate(self, t, q, dq, est, leader, graph, terms, plant):
        k = np.zeros((q.shape[0], 1))
        k[self.agent] = 2e3
        return terms.G + k * dq, np.zeros_like(est)


@pytest.mark.parametrize("mode", ["adaptive", "sampled"])
def test_blow_up_names_time_and_agent(mode):
    s = closed_loop("example2")
    init = InitialState(s.initial.q, s.initial.dq, np.zeros((4, 1)))
    with pytest.raises(SimulationDiverged, match="agent 2") as info:
        simulate(s.network, _Unstable(2), s.leader, init, 5.0, mode=mode, state_bound=1e3)
    assert info.value.agent == 2 and 0 < info.value.t < 5.0


def test_eval_budget_raises():
    s = closed_loop("example2")
    with pytest.raises(SimulationFailed, match="max_evals") as info:
        simulate(s.network, s.law, s.leader, s.initial, 5.0, max_evals=50)
    err = info.value
    assert isinstance(err, SimulationBudgetExceeded) and err.budget == "max_evals"
    assert err.nfev == 51 and 0 <= err.t < 5.0 and err.t_final == 5.0


def test_stiff_law14_run_stops_at_its_budget():
    """A stiff law (14) (c1 = 50: 2e4 evaluations reach only t = 0.02 s) makes DOP853
    crawl; the budget stops it with a clear error instead of running for many minutes."""
    s = closed_loop("example2")
    stiff = Eq14Law(Eq14Gains(c1=50.0, Gamma=8.5))
    with pytest.raises(SimulationBudgetExceeded, match="raise max_evals") as info:
        simulate(s.network, stiff, s.leader, s.initial, 80.0, max_evals=3000)
    assert info.value.t < 1.0  # it had barely started
    with pytest.raises(SimulationBudgetExceeded, match="max_wall_time") as info:
        simulate(s.network, stiff, s.leader, s.initial, 80.0, max_wall_time=0.2)
    assert info.value.budget == "max_wall_time" and info.value.elapsed >= 0.2


def test_sampled_run_over_budget_is_refused_up_front():
    s = closed_loop("example1")
    with pytest.raises(SimulationBudgetExceeded, match="needs 4000 plant evaluations") as info:
        simulate(s.network, s.law, s.leader, s.initial, 1.0, max_evals=3999)
    assert info.value.needed == 4000 and info.value.nfev == 0
    r = simulate(s.network, s.law, s.leader, s.initial, 0.01, max_evals=40)
    assert r.nfev == 40
    with pytest.raises(ValueError, match="max_evals must be a positive integer"):
        SimulationBudget(max_evals=0)
    with pytest.raises(TypeError, match="max_wall_time"):
        SimulationBudget(max_wall_time="1 min")


def test_settings_are_validated_and_normalised():
    s = closed_loop("example1")
    with pytest.raises(ValueError, match="whole number"):
        SampledSettings(t_final=1.0005, sample_period=7e-4)
    with pytest.raises(ValueError, match="hold"):
        SampledSettings(t_final=1.0, hold=(1, 0))
    with pytest.raises(TypeError, match="substeps"):
        SampledSettings(t_final=1.0, substeps=1.5)
    with pytest.raises(TypeError, match="method"):
        AdaptiveSettings(t_final=1.0, method=None)
    with pytest.raises(ValueError, match="t_final > t_start"):
        AdaptiveSettings(t_final=1.0, t_start=2.0)
    a = simulation_settings(s.law, 1.0, mode="adaptive", sample_period=5e-3)
    assert a == AdaptiveSettings(t_final=1.0)  # sampled-mode settings are dropped
    b = simulation_settings(s.law, 1, hold=np.array([1, 2, 1, 1]))  # law (3): sampled
    assert b == SampledSettings(t_final=1.0, hold=(1, 2, 1, 1)) and b.n_evals == 4000
    assert AdaptiveSettings(t_final=0.05).t_eval.size == 6
    with pytest.raises(ValueError, match="mode"):
        simulation_settings(s.law, 1.0, mode="euler")


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"t_final": "10"}, "t_final"),
        ({"t_final": None}, "t_final"),
        ({"t_start": "0"}, "t_start"),
        ({"rtol": "1e-8"}, "rtol"),
        ({"atol": None}, "atol"),
        ({"output_dt": "0.01"}, "output_dt"),
        ({"state_bound": [1e6]}, "state_bound"),
        ({"max_evals": 1e6}, "max_evals"),
        ({"max_step": "inf"}, "max_step"),
    ],
)
def test_non_numeric_settings_name_the_parameter(kw, name):
    s = closed_loop("example2")
    kw = {"t_final": 1.0, **kw}
    t_final = kw.pop("t_final")
    with pytest.raises(TypeError, match=name):
        simulate(s.network, s.law, s.leader, s.initial, t_final, mode="adaptive", **kw)


@pytest.mark.parametrize(
    ("kw", "name"),
    [({"sample_period": "1e-3"}, "sample_period"), ({"fine_window": "5"}, "fine_window")],
)
def test_non_numeric_sampled_settings_name_the_parameter(kw, name):
    s = closed_loop("example1")
    with pytest.raises(TypeError, match=name):
        simulate(s.network, s.law, s.leader, s.initial, 1.0, **kw)


def test_non_numeric_leader_and_disturbance_name_the_parameter():
    with pytest.raises(TypeError, match="amp"):
        SinusoidLeader(amp="0.2", freq=[1.0])
    with pytest.raises(TypeError, match="freq"):
        SinusoidLeader(amp=[0.2], freq=[None])
    with pytest.raises(TypeError, match="fd_step"):
        FunctionLeader(n=1, q0=lambda t: np.zeros(1), fd_step="1e-4")
    with pytest.raises(TypeError, match="scale"):
        SinusoidDisturbance(2, "0.6", (1.0,), (1.0,), (0.0,), ("sin",))
    with pytest.raises(TypeError, match="amp"):
        SinusoidDisturbance(2, 0.6, ("1",), (1.0,), (0.0,), ("sin",))


def test_bad_inputs():
    s = closed_loop("example1")
    args = (s.network, s.law, s.leader)
    with pytest.raises(ValueError, match="initial est"):
        simulate(*args, InitialState(s.initial.q, s.initial.dq, np.zeros((4, 3))), 1.0)
    with pytest.raises(ValueError, match="initial q must have shape"):
        simulate(*args, InitialState(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2))), 1.0)
    with pytest.raises(ValueError, match="finite"):
        InitialState(np.full((4, 2), np.nan), np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="t_final"):
        simulate(*args, s.initial, 0.0)
    with pytest.raises(ValueError, match="whole number"):
        simulate(*args, s.initial, 1.0005, sample_period=1e-3 * 0.7)
    with pytest.raises(ValueError, match="leader has n"):
        simulate(s.network, s.law, SinusoidLeader([1.0], [1.0]), s.initial, 1.0)
    with pytest.raises(ValueError, match="mode"):
        simulate(*args, s.initial, 1.0, mode="euler")
    with pytest.raises(ValueError, match="agents but graph"):
        Network(s.network.plant, np.eye(3))
    with pytest.raises(SimulationDiverged, match="t = 0"):
        simulate(*args, InitialState(s.initial.q * 1e7, s.initial.dq, s.initial.est), 1.0)
