"""Regression tests of the machine-checked proof steps (lagproof.proofs, issue 4).

The steps decided with the paper's Example 2 (its H and P), the printed gain conditions and
the ledger's notes: tests/paper/test_proofs_paper.py.
"""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.proofs import (
    FOLLOWS,
    FOLLOWS_AFTER_CORRECTION,
    NOT_FOLLOWS,
    decide_equal,
    decide_nonneg_cases,
    decide_psd_2x2,
    decide_sos,
    gain_conditions,
    step_markdown,
    steps_table_markdown,
    theorem1_steps,
)
from lagproof.proofs import theorem1 as t1
from lagproof.proofs import theorem2 as t2
from lagproof.proofs.core import (
    FOLLOWS_UNDER_ASSUMPTIONS,
    StepCheck,
    SymbolicNetwork,
    decide_shape,
    step_verdict,
)
from tests._scenarios import example_H

# every test here decides whole proofs on the symbolic network (~9 s to build once)
pytestmark = pytest.mark.slow


F, FC, NF, FU = FOLLOWS, FOLLOWS_AFTER_CORRECTION, NOT_FOLLOWS, FOLLOWS_UNDER_ASSUMPTIONS

#: Relative tolerance of the numeric identity checks (float64 on O(1) random data).
IDENTITY_RTOL = 1e-9

#: The verdicts of the analysis of Sect. 3.1 (one per displayed step); the machine must agree.
#: Every verdict is computed by a decider (no typed-in decision); the conclusion is FU
#: because Barbalat's lemma and its hypotheses are not checked.
EXPECTED_T1 = {
    "thm1-law3-compact": FC,
    "thm1-eta-def": F,
    "thm1-eq6-line1": F,
    "thm1-eq6-line2": FC,
    "thm1-eq8-line1": FC,
    "thm1-eq8-line2": FC,
    "thm1-eq8-line3": F,
    "thm1-eq8-inequality": FC,
    "thm1-eq9-law": FC,
    "thm1-eq10-line1": F,
    "thm1-eq10-line2": FC,
    "thm1-eq10-line3": FC,
    "thm1-v2-positive": F,
    "thm1-conclusion": FU,
    "rem1-a": F,
    "rem1-b": F,
    "rem1-d": F,
    "rem1-law11": FC,
    "rem2-law12": FC,
    "rem2-eq13": FC,
    "rem2-smoothness": NF,
}

#: The verdicts of the analysis of Sect. 3.2.
EXPECTED_T2 = {
    "thm2-vstar-compact": F,
    "thm2-eq14": F,
    "thm2-eq16-line1": FC,
    "thm2-eq16": F,
    "thm2-eq17": F,
    "thm2-eq19-line1": F,
    "thm2-eq19-line2": F,
    "thm2-eq19-line3": F,
    "thm2-eq19-line4": FC,
    "thm2-eq21-line1": FC,
    "thm2-eq21-line2": F,
    "thm2-eq21-line3": FC,
    "thm2-eq21-line4": FC,
    "thm2-eq21-identity": FC,
    "thm2-eq21-line5": F,
    "thm2-eq21-line6": F,
    "thm2-eq21-line7": F,
    "thm2-eq21-line8": F,
    "thm2-gain-conditions": F,
    "thm2-conclusion": FU,
}


def _check_consistency(steps):
    for s in steps:
        if s.verdict == FC:
            assert not s.printed.holds and s.corrected.holds and s.correction, s.id
        if s.verdict == FU:
            assert s.unchecked and (s.printed.holds or s.corrected.holds), s.id
        else:
            assert not s.unchecked, s.id
        # no decision is a bare typed-in boolean: every one names how it was decided
        for d in (s.printed, s.corrected):
            assert d is None or d.method, s.id


@pytest.mark.slow
def test_theorem1_step_verdicts():
    steps = theorem1_steps(2, 2)
    assert {s.id: s.verdict for s in steps} == EXPECTED_T1
    _check_consistency(steps)


def test_type_checks_are_computed():
    """The printed ill-typed lines fail a shape check; a conforming expression passes it."""
    steps = {s.id: s for s in theorem1_steps(2, 2)}
    for sid, shape in (
        ("thm1-eq10-line2", (4, 4)),
        ("rem2-eq13", (4, 4)),
        ("rem1-law11", (4, 1)),
    ):
        d = steps[sid].printed
        assert not d.holds and d.method.startswith("type check"), sid
        assert tuple(d.residual) == shape, sid
    K = sp.diag(*sp.symbols("k1 k2", positive=True))
    v = sp.Matrix(sp.symbols("v1 v2", real=True))
    assert decide_shape(v.T * K * v, (1, 1), "vᵀKv").holds
    assert not decide_shape(K * (v.T * v)[0, 0], (1, 1), "K vᵀv").holds


def test_law11_compared_with_compact_law3():
    """Corrected law (11) equals block i of the compact law (3) at scalar gains; with only
    the sgn fixed, the printed bracket leaves the law-(3) bracket residual."""
    step = next(s for s in theorem1_steps(2, 2) if s.id == "rem1-law11")
    assert step.corrected.holds and "compact law (3)" in step.corrected.method
    assert step.extra["bracket_error_kept"] is True


def test_eq8_printed_decided_on_all_cases():
    """The printed inequality is refuted by a counterexample found in the full case split."""
    step = next(s for s in theorem1_steps(2, 2) if s.id == "thm1-eq8-inequality")
    assert step.printed.method == "case split: negative value found"
    assert step.corrected.holds and "81 cases" in step.notes


@pytest.mark.slow
def test_key_errata_other_sizes():
    """The errata do not depend on the symbolic size: N = 3 agents with n = 1 joint."""
    S = t1.theorem1_symbols(3, 1)
    for step in (t1.step_law3_compact(S), t1.step_eq6_line2(S), t1.step_eq10_line3(S)):
        assert step.verdict == FC and step.residual_identified, step.id
    assert t1.step_V2_positive(S).verdict == F
    S2 = t2.theorem2_symbols(3, 1, 1)
    verdicts = {s.id: s.verdict for s in t2.step_eq21(S2)}
    assert verdicts == {k: v for k, v in EXPECTED_T2.items() if k in verdicts}
    assert t2.step_eq19(S2)[-1].verdict == FC


def test_eq6_holds_for_agent_uniform_gains():
    step = t1.step_eq6_line2(t1.theorem1_symbols(2, 2))
    assert step.extra["holds_for_uniform_K1"] is True


def test_inequality_counterexample_is_negative():
    step = next(s for s in theorem1_steps(2, 2) if s.id == "thm1-eq8-inequality")
    point = step.printed.counterexample
    assert point is not None
    assert float(step.printed.residual.xreplace(point)) < 0


def test_deciders_reject_false_claims():
    x, y = sp.symbols("x y", real=True)
    a, b = sp.symbols("a b", nonnegative=True)
    assert decide_equal((x + y) ** 2, x**2 + 2 * x * y + y**2).holds
    assert not decide_equal((x + y) ** 2, x**2 + y**2).holds
    assert decide_equal(x / (1 + x**2) * (1 + x**2), x, rational=True).holds
    assert decide_sos(x**2 - 2 * x * y + y**2, [(1, x - y)]).holds
    assert not decide_sos(x**2 + y**2, [(1, x - y)]).holds
    ok = decide_nonneg_cases(lambda c: c["s"] * a * b + a * b, [{"s": 1}, {"s": 0}], [a, b])
    assert ok.holds
    bad = decide_nonneg_cases(lambda c: c["s"] * a * b, [{"s": 1}, {"s": -1}], [a, b])
    assert not bad.holds and float(bad.residual.xreplace(bad.counterexample)) < 0
    assert not decide_psd_2x2(sp.Matrix([[1, 2], [2, 1]])).holds


def test_bad_inputs_raise():
    x = sp.Symbol("x", real=True)
    with pytest.raises(ValueError, match="nonnegative"):
        decide_sos(x**2, [(-1, x)])
    with pytest.raises(ValueError, match="atoms"):
        decide_nonneg_cases(lambda c: x, [{}], [x])
    with pytest.raises(ValueError, match="symmetric 2x2"):
        decide_psd_2x2(sp.Matrix([[1, 2], [0, 1]]))
    with pytest.raises(ValueError, match="N must be"):
        SymbolicNetwork(1, 2)
    with pytest.raises(ValueError, match="reading"):
        t2.theorem2_symbols(2, 1, 1).Q("HP")
    with pytest.raises(ValueError, match="positive definite"):
        gain_conditions(example_H(), -np.eye(4), 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="eps"):
        gain_conditions(example_H(), np.eye(4), 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="shape"):
        gain_conditions(example_H(), np.eye(3), 1.0, 1.0, 1.0)
    for H, P, name in (
        (np.where(example_H() == 2.0, np.nan, example_H()), np.eye(4), "H"),
        (example_H(), np.diag([1.0, np.inf, 1.0, 1.0]), "P"),
    ):
        with pytest.raises(ValueError, match=f"{name} has non-finite"):
            gain_conditions(H, P, 1.0, 1.0, 1.0)


def test_step_verdict_and_record_validation():
    yes = decide_equal(sp.Integer(1), sp.Integer(1))
    no = decide_equal(sp.Integer(1), sp.Integer(0))
    assert step_verdict(yes, None) == F
    assert step_verdict(no, yes) == FC
    assert step_verdict(no, None) == NF
    assert step_verdict(no, no) == NF
    assert step_verdict(no, yes, "Barbalat") == FU and step_verdict(yes, None, "x") == FU
    assert step_verdict(no, no, "Barbalat") == NF
    with pytest.raises(ValueError, match="correction"):
        StepCheck("x", "ref", "st", "", "", printed=no, corrected=yes)
    with pytest.raises(ValueError, match="scope"):
        StepCheck("x", "ref", "st", "", "", printed=yes, scope="")


def test_rendering_contains_verdicts():
    steps = theorem1_steps(2, 2)
    table = steps_table_markdown(steps)
    assert table.count("\n") == len(steps) + 2
    md = step_markdown(steps[0])
    assert "follows after correction" in md and "residual" in md


def _random_graph(rng, N):
    A = rng.uniform(0, 1, (N, N)) * (rng.uniform(size=(N, N)) < 0.6)
    np.fill_diagonal(A, 0)
    return np.diag(A.sum(1)) - A + np.diag(rng.uniform(0, 1, N))


@settings(max_examples=25, deadline=None)
@given(
    N=st.integers(2, 5),
    n=st.integers(1, 2),
    seed=st.integers(0, 2**31 - 1),
)
def test_lmi_phi_is_the_quadratic_form_for_any_size(N, n, seed):
    """lagproof.lmi.phi (used by the corroboration) against an independent construction:
    V̇2's quadratic part computed from the error dynamics is −ζᵀΦζ for the derived Φ, and
    the printed Φ differs when K1 does not commute with P⊗I."""
    from lagproof.lmi import Gains, phi

    rng = np.random.default_rng(seed)
    H = _random_graph(rng, N)
    R = rng.normal(size=(N, N))
    P = R @ R.T + N * np.eye(N)
    gains = Gains(*(rng.uniform(0.1, 2, (N, n)) for _ in range(3)))
    K1, K2, beta = (np.diag(g.ravel()) for g in (gains.K1, gains.K2, gains.beta))
    m = N * n
    xi, r = rng.normal(size=m), rng.normal(size=m)
    Hk, Pk = np.kron(H, np.eye(n)), np.kron(P, np.eye(n))
    # independent: V1 = ½ξᵀ(P⊗I)ξ, ξ̇ = r − K1Hξ, η = K2Hξ + r and the closed-loop
    # η̇ = (K1+K2)Hξ̇ − βη (the K3 and disturbance terms are bounded separately)
    dxi = r - K1 @ Hk @ xi
    eta = K2 @ Hk @ xi + r
    vdot = xi @ Pk @ dxi + eta @ ((K1 + K2) @ Hk @ dxi) - eta @ beta @ eta
    zeta = np.concatenate([xi, r])
    Phi_c = phi(P, H, gains, form="derived")
    Phi_p = phi(P, H, gains, form="printed")
    scale = 1 + abs(vdot)
    assert abs(vdot + zeta @ Phi_c @ zeta) <= IDENTITY_RTOL * scale
    commutator = np.abs(Pk @ K1 - K1 @ Pk).max()
    if commutator > 1e-3:
        assert np.abs(Phi_c - Phi_p).max() > 1e-9
