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


@pytest.mark.slow
def test_regressor_misprints():
    """Both misprints of the printed Y_i (excerpt ex2-regressor) reach the check.

    (1,2): the printed v̇*_{i2} q̇_{i12} should be v*_{i2} q̇_{i12} (a spurious
    derivative; data.py used to store it corrected); (2,2): the printed
    v*_{i1} cos q_{i2} should be v̇*_{i1} cos q_{i2} (a missing derivative).
    """
    comps = dyn.regressor_comparisons()
    wrong = [(c.row, c.col) for c in comps if not c.equal]
    assert wrong == [(0, 1), (1, 1)]
    arm = planar_arm(2)
    reg = arm.regressor()
    (v1, v2), (dv1, dv2), (dq1, dq2), q2 = reg.xi, reg.dxi, arm.dq, arm.q[1]
    res = {(c.row, c.col): c.residual for c in comps if not c.equal}
    assert sp.expand(res[0, 1] - (dv2 - v2) * (dq1 + dq2) * sp.sin(q2)) == 0
    assert sp.expand(res[1, 1] - (dv1 - v1) * sp.cos(q2)) == 0
    ids = {c.id: c for c in dyn.claims()}
    assert ids["dyn-ex2-regressor-y12"].status == "reproduced_with_correction"
    assert "spurious time derivative" in ids["dyn-ex2-regressor-y12"].notes
    assert "v2*(dq1 + dq2)" in ids["dyn-ex2-regressor-y12"].notes
    assert ids["dyn-ex2-regressor-y22"].status == "reproduced_with_correction"
    assert "missing time derivative" in ids["dyn-ex2-regressor-y22"].notes
    assert "dv1*cos(q2)" in ids["dyn-ex2-regressor-y22"].notes
    assert ids["dyn-ex2-regressor"].status == "reproduced_with_correction"
    assert ids["dyn-ex2-regressor"].reproduced_value == "8 of 10 entries agree"


@pytest.mark.slow
def test_inertia_assumption():
    c = next(c for c in dyn.claims() if c.id == "dyn-ex1-inertia-assumption")
    assert c.status == "reproduced" and c.reproduced_value == "l**2*m/12"


@pytest.mark.slow
def test_examples_nonidentical():
    c = next(c for c in dyn.claims() if c.id == "dyn-examples-nonidentical")
    assert c.status == "reproduced"
    assert len(c.reproduced_value["ex1"]) == 4 and len(c.reproduced_value["ex2"][0]) == 5


def test_eq22_inherent_nonlinearity():
    """Every printed matrix of eq. (22) has an entry that is not affine in q_i."""
    from paper_repro.checks.dynamics import _nonlinearity_claim

    c = _nonlinearity_claim()
    assert c.status == "reproduced"
    found = c.reproduced_value
    assert all(found.values()) and len(found) == 3
    assert any("cos(q2)" in e for e in found["M entries not affine in q_i"])
