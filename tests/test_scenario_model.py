"""lagproof.scenario.model: a scenario file is read into typed, frozen, validated sections."""

import numpy as np
import pytest

from lagproof.config import defaults
from lagproof.lmi import Gains
from lagproof.scenario import load_simulation_scenario
from lagproof.scenario.model import InitialSpec, LawSection
from tests._scenarios import SCEN


def test_the_sections_of_a_file_are_typed():
    sc = load_simulation_scenario(SCEN / "example1.toml")
    assert isinstance(sc.gains, Gains) and sc.gains.K1.shape == (sc.N, sc.n)
    assert isinstance(sc.law, LawSection) and isinstance(sc.initial, InitialSpec)
    assert sc.law.get("equation") == sc.law.equation
    spec = sc.law_spec()
    k3 = defaults["law.K3"] if sc.gains.K3 is None else sc.gains.K3
    np.testing.assert_array_equal(
        np.broadcast_to(k3, (sc.N, sc.n)), np.broadcast_to(spec.K3, (sc.N, sc.n))
    )
    setup = sc.setup()
    assert setup.initial.q.shape == (sc.N, sc.n)


def test_law_section_validates_and_sorts_its_parameters():
    s = LawSection("14", params=(("c2", 2), ("c1", 1)))
    assert s.params == (("c1", 1.0), ("c2", 2.0)) and s.get("c2") == 2.0 and s.get("x", 3) == 3
    with pytest.raises(ValueError, match="coupling"):
        LawSection("3", coupling="loose")
    with pytest.raises(ValueError, match="positive"):
        LawSection("3", params=(("gamma", -1.0),))
    with pytest.raises(ValueError, match="law name"):
        LawSection("")


def test_initial_spec_takes_one_form_and_checks_sizes():
    with pytest.raises(ValueError, match="either"):
        InitialSpec(x0=np.zeros(4), q=np.zeros((1, 2)))
    with pytest.raises(ValueError, match="needs"):
        InitialSpec(q=np.zeros((1, 2)))
    with pytest.raises(ValueError, match="finite"):
        InitialSpec(q=np.full((1, 2), np.nan), dq=np.zeros((1, 2)))
    spec = InitialSpec(x0=np.arange(5.0))
    with pytest.raises(ValueError, match=r"N \(2n \+ p\) = 10"):
        spec.state(2, 2, 1, "f.toml")
    st = InitialSpec(q=np.ones((2, 2)), dq=np.zeros((2, 2))).state(2, 2, 3)
    assert st.est.shape == (2, 3) and not st.est.any()
    with pytest.raises(ValueError, match="est must be N x p"):
        InitialSpec(q=np.ones((2, 2)), dq=np.zeros((2, 2)), est=np.zeros((2, 1))).state(2, 2, 3)
