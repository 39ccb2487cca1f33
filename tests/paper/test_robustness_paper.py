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
