"""Tests of lagproof.provenance: what a computation used is recorded by the computation."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from lagproof import provenance as pv

FIX = pv.Correction("test-fix", "printed a", "uses b", "tests/test_provenance.py")
LIMIT = pv.Choice("test-limit", 0.25, (0.1, 0.5), "a threshold the paper does not give")


def test_nothing_is_recorded_outside_a_scope():
    pv.record(FIX)  # no scope: no effect, no error
    with pv.collecting() as used:
        pass
    assert used.names == ()


def test_nested_scopes_all_see_a_record_and_take_resets():
    with pv.collecting() as outer:
        with pv.collecting() as inner:
            pv.record(FIX)
            assert LIMIT.value == 0.25
        assert inner.corrections == ("test-fix",) and inner.choices == ("test-limit",)
    assert outer.names == ("test-fix", "test-limit")
    assert outer.take() == ("test-fix", "test-limit") and outer.names == ()


def test_memo_replays_what_the_first_call_recorded():
    calls = []

    @pv.memo
    def shared(x):
        calls.append(x)
        pv.record(FIX)
        return 2 * x

    with pv.collecting() as first:
        assert shared(3) == 6
    with pv.collecting() as second:  # a cache hit: still charged with the correction
        assert shared(3) == 6
    assert calls == [3]
    assert first.names == second.names == ("test-fix",)


def test_overriding_changes_the_value_and_the_memo_key():
    @pv.memo
    def limit():
        return LIMIT.value

    assert limit() == 0.25
    with pv.overriding({"test-limit": 0.5}):
        assert LIMIT.value == 0.5 and limit() == 0.5
    assert limit() == 0.25 and dict(pv.current_overrides()) == {}


OTHER = pv.Choice("test-other", 1.0, (0.5, 2.0), "a choice the memoised run never reads")


def test_memo_recomputes_only_when_a_choice_it_read_changes():
    calls = []

    @pv.memo
    def run(x):
        calls.append(x)
        with pv.isolated():  # reads are seen even where records are hidden
            return x * LIMIT.value

    assert run(2) == 0.5
    with pv.overriding({"test-other": 2.0}):  # never read by run: a hit
        assert run(2) == 0.5
    assert calls == [2]
    with pv.overriding({"test-limit": 0.5}):  # read by run: recomputed
        assert run(2) == 1.0
    assert calls == [2, 2]
    with pv.overriding({"test-limit": 0.5, "test-other": 0.5}):
        assert run(2) == 1.0
    assert run(2) == 0.5 and calls == [2, 2]

    @pv.memo
    def outer(x):  # a memo over a memo depends on what the inner one read
        return run(x) + 1

    assert outer(2) == 1.5
    with pv.overriding({"test-limit": 0.1}):
        assert outer(2) == pytest.approx(1.2)


@pytest.mark.parametrize(
    ("values", "error", "match"),
    [
        ({"test-limit": 0.9}, ValueError, "outside its accepted range"),
        ({"test-fix": 1.0}, ValueError, "is a correction, not a choice"),
        ({"no-such": 1.0}, KeyError, "no correction or choice 'no-such'"),
    ],
)
def test_overriding_rejects_bad_values(values, error, match):
    with pytest.raises(error, match=match), pv.overriding(values):
        pass


def test_definitions_are_validated_and_unique():
    with pytest.raises(ValueError, match="not a slug"):
        pv.Correction("Bad Name", "a", "b", "c")
    with pytest.raises(ValueError, match="must be a non-empty string"):
        pv.Correction("ok-name", "", "b", "c")
    with pytest.raises(ValueError, match="low <= default <= high"):
        pv.Choice("ok-choice", 2.0, (0.0, 1.0), "why")
    with pytest.raises(ValueError, match="already defined differently"):
        pv.Correction("test-fix", "printed a", "uses c", "elsewhere")
    with pytest.raises(KeyError, match="no correction or choice"), pv.collecting():
        pv.record("never-defined")
    # the same definition twice is fine (a module imported under two names)
    pv.Correction("test-fix", "printed a", "uses b", "tests/test_provenance.py")


@given(st.floats(0.1, 0.5))
def test_choice_value_is_the_override_for_every_accepted_value(v):
    with pv.overriding({"test-limit": v}):
        assert LIMIT.value == v
    assert LIMIT.ends() == (0.1, 0.5)


# ------------------------------------------------------------- the library records itself
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from lagproof.controllers import (  # noqa: E402
    COMPACT_COUPLING,
    EQ12_GRAVITY,
    RATE_ADAPTATION,
    coupling_forms_differ,
    law_corrections,
)

SCEN = Path(__file__).resolve().parents[1] / "scenarios"


def test_law_corrections_follow_the_configuration_and_the_graph():
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    alone = np.array([1.0, 0.0])  # agent 1 pinned, in-degree 0: the printed sum loses q0
    assert coupling_forms_differ(A, alone)
    both = law_corrections("(12)", "compact", "rate", A, alone)
    assert both == (COMPACT_COUPLING, RATE_ADAPTATION, EQ12_GRAVITY)
    A1 = np.array([[0.0, 1.0], [1.0, 0.0]])
    one = np.array([1.0, 0.0])  # the pinned agent has in-degree 1: the readings agree
    assert not coupling_forms_differ(A1, one)
    assert law_corrections("3", "compact", "rate", A1, one) == (RATE_ADAPTATION,)
    assert law_corrections("3", "printed", "printed", A, alone) == ()
    assert law_corrections("(14)+(15)", "compact", "rate", A, alone) == ()


def test_a_monte_carlo_records_and_carries_its_laws_corrections():
    from lagproof.robustness import monte_carlo
    from lagproof.scenario import load_scenario
    from lagproof.scenario.model import PerturbationRanges, RunSettings

    sc = load_scenario(SCEN / "example1.toml", require_gains=False)
    settings = RunSettings(horizon=0.2, sample_period=0.01, record_every=5, segment=0.2)
    setup = sc.setup(settings=settings)
    with pv.collecting() as used:
        res = monte_carlo(setup, PerturbationRanges(), 1, laws=["3", "12"])
    assert set(res.corrections["12"]) == {
        "eq3-compact-coupling",
        "eq9-rate-adaptation",
        "eq12-gravity-vector",
    }
    assert set(res.corrections["3"]) == {"eq3-compact-coupling", "eq9-rate-adaptation"}
    assert set(used.corrections) == set(res.corrections["12"])


def test_a_simulation_records_and_carries_its_laws_corrections():
    from lagproof.controllers import Eq3Gains, Eq3Law, GraphArrays
    from lagproof.dynamics import ArmParameters
    from lagproof.leaders import SinusoidLeader
    from lagproof.models import planar_arm
    from lagproof.simulate import InitialState, Network, simulate

    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([1.0, 0.0])  # agent 1 pinned without neighbours: the couplings differ
    params = ArmParameters(m=(1.0,), l=(1.0,), lc=(0.5,), J=(0.1,), g=9.8)
    net = Network(planar_arm(1).numeric([params, params]), GraphArrays(A, b))
    one = np.ones((2, 1))
    leader = SinusoidLeader(amp=[0.2], freq=[1.0])
    init = InitialState(np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    for coupling, expected in (
        ("compact", ("eq3-compact-coupling", "eq9-rate-adaptation")),
        ("printed", ("eq9-rate-adaptation",)),
    ):
        law = Eq3Law(Eq3Gains(one, one, 2 * one, one, 1.0, coupling=coupling))
        with pv.collecting() as used:
            r = simulate(net, law, leader, init, 0.05, mode="sampled", sample_period=0.01)
        assert r.corrections == expected and used.corrections == expected


def test_lmi_forms_record_only_where_they_differ_from_the_printed_ones():
    from lagproof.lmi import Gains, lyapunov_matrix, phi_blocks

    H = np.array([[2.0, -1.0], [0.0, 1.0]])  # not symmetric
    P = np.eye(2)
    shared = Gains.shared(2, [1.0], [1.0], [2.0])
    mixed = Gains(np.array([[1.0], [2.0]]), np.ones((2, 1)), 2 * np.ones((2, 1)))
    with pv.collecting() as a:
        phi_blocks(P, H, shared, form="derived")
        lyapunov_matrix(P, H.T @ H, "PH")  # symmetric H: the two forms agree
    with pv.collecting() as b:
        phi_blocks(P, H, mixed, form="derived")
        lyapunov_matrix(np.diag([1.0, 2.0]), H, "PH")  # PH + HᵀP ≠ HP + PHᵀ here
    with pv.collecting() as scalar:  # P = 0.23 I: the two forms are the same matrix
        lyapunov_matrix(0.23 * np.eye(2), H, "PH")
    assert scalar.names == ()
    with pv.collecting() as c:
        phi_blocks(P, H, mixed, form="printed")
        lyapunov_matrix(P, H, "HP")
    assert a.names == () and c.names == ()
    assert b.corrections == ("eq19-lyapunov-ph", "thm1-phi-derived-a")


def test_an_exact_certificate_records_no_lyapunov_form():
    from lagproof.certify import certify
    from lagproof.lmi import central_margin_point
    from lagproof.scenario import load_scenario

    prob = load_scenario(SCEN / "example1.toml").problem
    res = central_margin_point(prob.H_float(), prob.gains(), prob.form, prob.lyapunov)
    with pv.collecting() as used:
        assert certify(prob, res.P, decimals=8).proven
    # Example 1's gains are shared per joint (Φ forms agree); the certificate's Q block is
    # the joint margin's extra constraint, not Theorem 1's: no Lyapunov-form correction
    assert used.corrections == ()
