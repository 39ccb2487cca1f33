"""Sentence-level checks of :mod:`paper_repro.checks.text` (one test per ledger entry)."""

from __future__ import annotations

import sympy as sp

from paper_repro.checks import text


def test_naturals():
    c = text.naturals()
    assert c.status == "refuted"
    assert c.reproduced_value == {"0 is nonnegative": True, "0 in {1, 2, ...}": False}


def test_edge_convention():
    c = text.edge_convention()
    assert c.status == "reproduced"
    assert c.reproduced_value["h_ji < 0 exactly for the edges"] is True


def test_regressor_bounded():
    c = text.regressor_bounded()
    # an assumption of the paper ("it is assumed that"): illustrated on the arms, which all
    # satisfy it, but not decidable for the class of systems (1)
    assert c.status == "not_checkable"
    assert c.reproduced_value == {"n=1": True, "n=2": True, "n=3": True}


def test_x2sgn():
    c = text.x2sgn_smoothness()
    assert c.status == "reproduced_with_correction"
    assert c.reproduced_value["C1"] is True and c.reproduced_value["C2"] is False
    # the decision can fail: sgn itself is not even continuous
    x = sp.Symbol("x", real=True)
    assert sp.limit(sp.sign(x), x, 0, "+") != sp.limit(sp.sign(x), x, 0, "-")


def test_disturbance_bound():
    c = text.disturbance_bound_ex1()
    assert c.status == "reproduced"
    fstar = c.reproduced_value["f* (per joint)"]
    assert all(
        p <= f
        for row in c.reproduced_value["sampled peaks per agent"]
        for p, f in zip(row, fstar, strict=True)
    )


def test_gains_positive_diagonal():
    c = text.gains_positive_diagonal_ex1()
    assert c.status == "reproduced"
    assert len(c.reproduced_value["K1"]) == 2


def test_remark1_lmi_tools():
    c = text.remark1_lmi_tools()
    assert c.status == "reproduced_with_correction"
    assert c.reproduced_value["degree of Φ in P"] == 1
    assert c.reproduced_value["total degree of Φ in (k, β, P)"] == 3


def test_thm1_pinning_hypothesis():
    c = text.thm1_pinning_hypothesis()
    assert c.status == "reproduced"
    # with a pinned follower the same quadratic form is not identically zero
    L = sp.Matrix([[1, -1, 0], [0, 1, -1], [-1, 0, 1]])
    H = L + sp.diag(1, 0, 0)
    P = sp.eye(3)
    A = P * H
    ones = sp.ones(3, 1)
    assert sp.expand((ones.T * (A + A.T) / 2 * ones)[0]) != 0


def test_thm2_pinning_hypothesis():
    c = text.thm2_pinning_hypothesis()
    # judged under the paper's own standing assumption (Sect. 2): no correction of the suite's
    assert c.status == "reproduced"
    assert c.reproduced_value[
        "with the spanning tree (Example 2, P = 0.23 I): Q > 0 (leading minors)"
    ]
    assert c.reproduced_value["v2* depends on q0"] is False
    assert c.reproduced_value["e2ᵀ(PH + HᵀP)e2 for every P"] == "0"


def test_gamma_dimension():
    c = text.gamma_dimension_ex2()
    assert c.status == "reproduced"
    assert c.reproduced_value["N*d"] == 20


def test_thm1_pd_gains():
    c = text.thm1_pd_gains()
    # the proof's dropped term is positive for a positive-definite, non-diagonal K3
    assert c.status == "not_reproduced"
    v = c.reproduced_value
    assert sp.Rational(v["-eta^T K3 (eta o eta o sgn eta)"]) > 0
    assert sp.Rational(v["det K3"]) > 0
    assert v["diagonal K3: the term is -sum k_j |eta_j|^3 <= 0 for every eta"]
