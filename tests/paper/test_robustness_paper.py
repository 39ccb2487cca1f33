"""The scenario files of the paper's examples against paper_repro.examples (the library tests
take Examples 1 and 2 from scenarios/example{1,2}.toml; lagproof.robustness itself:
tests/test_robustness.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lagproof.scenario import load_scenario
from lagproof.scenario.model import ReplicaDisturbance
from paper_repro.examples import example1, example2

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "scenarios"


@pytest.mark.parametrize(
    ("path", "build"), [("example1.toml", example1), ("example2.toml", example2)]
)
def test_scenarios_match_paper_data(path, build):
    """scenarios/example{1,2}.toml describe the same networks as paper_repro.examples."""
    sc = load_scenario(SCEN / path, require_gains=False)
    s = sc.setup()
    ex = build()
    phys = lambda ps: np.array([list(p.as_dict().values()) for p in ps])  # noqa: E731
    assert np.allclose(phys(s.params), phys(ex.network.plant.params), rtol=1e-14)
    t = np.linspace(0, 20, 11)
    a, b = s.leader.signals(t), ex.leader.signals(t)
    assert np.allclose(a.q0, b.q0) and np.allclose(a.dq0, b.dq0) and np.allclose(a.ddq0, b.ddq0)
    assert np.array_equal(s.graph.H, ex.network.graph.H)
    assert np.array_equal(s.initial.q, ex.initial.q) and np.array_equal(s.initial.dq, ex.initial.dq)
    assert np.array_equal(s.initial.est, ex.initial.est)
    if ex.network.disturbance is None:
        assert s.disturbance is None
    else:
        d = ReplicaDisturbance(*s.disturbance.arrays(4))
        for tt in (0.0, 1.3, 7.7):
            assert np.allclose(d(tt), ex.network.disturbance(tt), rtol=1e-14, atol=1e-15)
    g = ex.law.gains
    if s.law.equation == "14":
        assert (s.law.c1, s.law.Gamma) == (g.c1, float(g.Gamma))
    else:
        for k in ("K1", "K2", "beta", "K3"):
            assert np.allclose(getattr(s.law, k), np.broadcast_to(getattr(g, k), (4, 2)))
        assert s.law.gamma == g.gamma


def test_example1_toml_is_the_paper_s_example1_scenario():
    """scenarios/example1.toml read by the one reader equals Example 1 built once from the
    paper's parsed data (paper_repro.examples.example1_scenario)."""
    from paper_repro.examples import example1_scenario

    built = example1_scenario()
    sc = load_scenario(SCEN / "example1.toml")
    assert sc.problem.H == built.problem.H
    for k in ("K1", "K2", "beta"):
        assert getattr(sc.problem, k) == getattr(built.problem, k), k
        np.testing.assert_array_equal(getattr(sc.gains, k), getattr(built.gains, k))
    k3 = built.gains.K3 if sc.gains.K3 is None else sc.gains.K3
    np.testing.assert_array_equal(np.broadcast_to(k3, (4, 2)), built.gains.K3)
    assert (sc.law.equation, sc.law.coupling) == (built.law.equation, built.law.coupling)
    assert sc.law.get("gamma") == built.law.get("gamma")
    assert sc.disturbance == built.disturbance
    a, b = sc.setup(), built.setup()
    for k in ("q", "dq", "est"):
        np.testing.assert_array_equal(getattr(a.initial, k), getattr(b.initial, k))
    assert np.array_equal(a.graph.H, b.graph.H)


def test_example2_toml_is_the_paper_s_example2_scenario():
    """scenarios/example2.toml equals Example 2 built once from the paper's data."""
    from paper_repro.examples import example2_scenario

    built = example2_scenario()
    sc = load_scenario(SCEN / "example2.toml", require_gains=False)
    assert sc.problem is None and built.problem is None and sc.disturbance is None
    assert (sc.law.equation, sc.law.params) == (built.law.equation, built.law.params)
    a, b = sc.setup(), built.setup()
    assert a.law == b.law
    for k in ("q", "dq", "est"):
        np.testing.assert_array_equal(getattr(a.initial, k), getattr(b.initial, k))
    phys = lambda ps: np.array([list(p.as_dict().values()) for p in ps])  # noqa: E731
    assert np.allclose(phys(a.params), phys(b.params), rtol=1e-14)
