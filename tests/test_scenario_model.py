"""lagproof.scenario.model: a scenario file is read into typed, frozen, validated sections."""

import numpy as np
import pytest

from lagproof.config import defaults
from lagproof.lmi import Gains
from lagproof.scenario import load_scenario
from lagproof.scenario.model import InitialSpec, LawSection
from tests._scenarios import SCEN


def test_the_sections_of_a_file_are_typed():
    sc = load_scenario(SCEN / "example1.toml", require_gains=False)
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


def test_one_reader_one_model_for_certify_and_simulation():
    from fractions import Fraction

    from lagproof.scenario import Scenario, load_scenario

    gate = load_scenario(SCEN / "example1_printed_P.toml")  # as certify reads it
    sim = load_scenario(SCEN / "example1_printed_P.toml", require_gains=False)
    assert type(gate) is type(sim) is Scenario
    # exact numbers kept exact, the floats derived from them
    assert gate.problem.H == sim.problem.H and isinstance(gate.P[0][0], Fraction)
    assert gate.lmi == sim.lmi and gate.settings == sim.settings
    full = load_scenario(SCEN / "example1.toml")
    assert full.params is not None and full.initial is not None and full.P is None
    np.testing.assert_array_equal(full.gains.K1, np.array(full.problem.K1, dtype=float))


def test_a_scenario_without_gains_is_read_for_simulation_only(tmp_path):
    from lagproof.scenario import load_scenario

    text = (SCEN / "example1.toml").read_text(encoding="utf-8")
    start = text.index("[gains]")
    end = text.index("\n[", start + 1)
    body = text[:start] + text[end + 1 :]
    body = body.replace('equation = "3"', 'equation = "14"\nc1 = 1.0\nc2 = 1.0\nGamma = 1.0')
    f = tmp_path / "nogains.toml"
    f.write_text(body, encoding="utf-8")
    sc = load_scenario(f, require_gains=False)
    assert sc.problem is None and sc.gains is None and sc.n == 2
    with pytest.raises(ValueError, match=r"missing section \[gains\]"):
        load_scenario(f)
