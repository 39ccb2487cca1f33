"""The paper's dynamics statements: eq. (22), Θ, Example 2's regressor (checks.dynamics)."""

import pytest
import sympy as sp

from lagproof.models import planar_arm
from paper_repro.checks import dynamics as dyn
from paper_repro.data import PRINTED_THETA


@pytest.mark.slow
def test_theta_matches_paper():
    reg = planar_arm(2).regressor()
    printed = [sp.sympify(e, locals=dyn.printed_symbols()) for e in PRINTED_THETA]
    assert [sp.expand(a - b) for a, b in zip(reg.theta, printed, strict=True)] == [0] * 5
    claim = next(c for c in dyn.claims() if c.id == "dyn-ex1-theta")
    assert claim.status == "reproduced"


def test_eq22_matches_derivation():
    comps = dyn.eq22_comparisons()
    assert set(comps) == {"M", "C", "G"}
    assert all(c.equal for cs in comps.values() for c in cs)


def test_regressor_misprints():
    comps = dyn.regressor_comparisons()
    wrong = [(c.row, c.col) for c in comps if not c.equal]
    assert wrong == [(1, 1)]
    reg = planar_arm(2).regressor()
    bad = next(c for c in comps if not c.equal)
    assert sp.expand(bad.residual - (reg.dxi[0] - reg.xi[0]) * sp.cos(planar_arm(2).q[1])) == 0
    ids = {c.id: c for c in dyn.claims()}
    assert ids["dyn-ex2-regressor-y22"].status == "refuted"
    assert "dv1*cos(q2)" in ids["dyn-ex2-regressor-y22"].notes
    assert ids["dyn-ex2-regressor"].status == "reproduced_with_correction"


def test_inertia_assumption():
    c = next(c for c in dyn.claims() if c.id == "dyn-ex1-inertia-assumption")
    assert c.status == "reproduced" and c.reproduced_value == "l**2*m/12"


def test_examples_nonidentical():
    c = next(c for c in dyn.claims() if c.id == "dyn-examples-nonidentical")
    assert c.status == "reproduced"
    assert len(c.reproduced_value["ex1"]) == 4 and len(c.reproduced_value["ex2"][0]) == 5
