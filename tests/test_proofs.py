"""Regression tests of the machine-checked proof steps (lagproof.proofs, issue 4)."""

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
    theorem2_steps,
)
from lagproof.proofs import theorem1 as t1
from lagproof.proofs import theorem2 as t2
from lagproof.proofs.core import (
    FOLLOWS_UNDER_ASSUMPTIONS,
    NETWORK_SCOPE,
    StepCheck,
    SymbolicNetwork,
    decide_shape,
    step_verdict,
)
from paper_repro.data import EXAMPLE2, H_PRINTED
from paper_repro.examples import example2_H_P

# every test here decides whole proofs on the symbolic network (~9 s to build once)
pytestmark = pytest.mark.slow


def _t2_steps():
    """The Theorem 2 steps as the ledger decides them (with Example 2's H and P)."""
    return theorem2_steps(2, 2, 2, example=example2_H_P())


F, FC, NF, FU = FOLLOWS, FOLLOWS_AFTER_CORRECTION, NOT_FOLLOWS, FOLLOWS_UNDER_ASSUMPTIONS

#: Relative tolerance of the numeric identity checks (float64 on O(1) random data).
IDENTITY_RTOL = 1e-9
#: Relative tolerance when dV/dt is a central difference along the vector field (step
#: FD_STEP: truncation ~FD_STEP², roundoff ~1e-16/FD_STEP).
FD_RTOL = 1e-6
FD_STEP = 1e-5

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


@pytest.mark.slow
def test_theorem2_step_verdicts():
    steps = _t2_steps()
    assert {s.id: s.verdict for s in steps} == EXPECTED_T2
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


def test_conclusions_rest_on_named_assumptions():
    steps = {s.id: s for s in (*theorem1_steps(2, 2), *_t2_steps())}
    for sid in ("thm1-conclusion", "thm2-conclusion"):
        s = steps[sid]
        assert s.verdict == FU and "Barbalat" in s.unchecked, sid
        assert not s.printed.holds, sid
    # the thm2 printed inference is refuted by a computed counterexample
    assert steps["thm2-conclusion"].printed.method.startswith("counterexample (computed)")


def test_eq21_line8_connected_to_example():
    from lagproof.proofs.theorem2 import rayleigh_bracket

    step = next(s for s in _t2_steps() if s.id == "thm2-eq21-line8")
    assert step.printed.holds and "exact example bracket" in step.printed.method
    assert "spectral theorem" in step.notes and "proved symbolically" not in step.notes
    assert "example's numbers" in step.scope and "For the example's H and P" in step.notes
    # the library function is general: without an example the line is decided symbolically
    # only, and neither its method nor its scope claims an example
    bare = next(s for s in theorem2_steps(2, 2, 2) if s.id == "thm2-eq21-line8")
    assert bare.printed.holds and "example" not in bare.printed.method
    assert "example" not in bare.scope and "For the example's" not in bare.notes
    for bad, match in (
        ((H_PRINTED,), "pair"),
        ((H_PRINTED, np.eye(3)), "shape of H"),
        ((H_PRINTED[:2], np.eye(4)), "H must be a square"),
        ((H_PRINTED, np.full((4, 4), np.nan)), "P has non-finite"),
    ):
        with pytest.raises(ValueError, match=match):
            theorem2_steps(2, 2, 2, example=bad)
    E = EXAMPLE2
    P = E["P_scale"] * np.eye(E["N"])
    br = rayleigh_bracket(H_PRINTED, P)
    lam1 = np.linalg.eigvalsh(P @ H_PRINTED + H_PRINTED.T @ P)[0]
    lamN = np.linalg.eigvalsh(P @ P)[-1]
    assert br.holds
    assert float(br.lambda1_lo) <= lam1 <= float(br.lambda1_lo + br.delta)
    assert float(br.lambdaN_hi - br.delta) <= lamN <= float(br.lambdaN_hi)
    # a P for which Q' is indefinite still brackets (λ1 < 0): the bracket is not a PD test
    assert rayleigh_bracket(H_PRINTED, np.diag([1.0, 9.0, 1.0, 9.0])).holds
    with pytest.raises(ValueError, match="symmetric"):
        rayleigh_bracket(H_PRINTED, np.triu(np.ones((4, 4))))
    with pytest.raises(ValueError, match="non-finite"):
        rayleigh_bracket(np.full((4, 4), np.nan), np.eye(4))
    with pytest.raises(ValueError, match="delta"):
        rayleigh_bracket(H_PRINTED, np.eye(4), delta=0)


def test_errata_residuals_identified():
    """Every structured residual shown for an erratum was checked to be the residual."""
    steps = [*theorem1_steps(2, 2), *_t2_steps()]
    shown = [s for s in steps if s.residual_form]
    assert len(shown) >= 12
    for s in shown:
        assert s.residual_identified is True, s.id
        assert not s.printed.holds, s.id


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


def test_eq21_line4_holds_for_c2_one():
    step = next(s for s in _t2_steps() if s.id == "thm2-eq21-line4")
    assert step.extra["holds_with_c2_equal_1"] is True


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
        gain_conditions(H_PRINTED, -np.eye(4), 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="eps"):
        gain_conditions(H_PRINTED, np.eye(4), 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="shape"):
        gain_conditions(H_PRINTED, np.eye(3), 1.0, 1.0, 1.0)
    for H, P, name in (
        (np.where(H_PRINTED == 2.0, np.nan, H_PRINTED), np.eye(4), "H"),
        (H_PRINTED, np.diag([1.0, np.inf, 1.0, 1.0]), "P"),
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


def test_example2_gain_conditions():
    E = EXAMPLE2
    g = gain_conditions(H_PRINTED, E["P_scale"] * np.eye(4), E["epsilon"], E["c1"], E["c2"])
    # the printed threshold 0.2846 is reproduced to its 4 printed digits
    assert g.c1_threshold == pytest.approx(E["c1_threshold"], abs=5e-5)
    assert g.c2_threshold == pytest.approx(E["c2_threshold"], abs=1e-12)
    # P = p I commutes with H: both readings of Q coincide
    assert g.lambda1_Q["HP+PH^T"] == pytest.approx(g.lambda1_Q["PH+H^TP"])
    assert g.printed_conditions_hold and g.sharp_margin > 0
    assert E["c1"] * E["c2"] > g.product_threshold
    # the threshold is lagproof.lmi's (no second implementation)
    from lagproof.lmi import theorem2_threshold

    thr = theorem2_threshold(E["P_scale"] * np.eye(4), H_PRINTED, E["epsilon"], which="PH")
    assert g.c1_threshold == pytest.approx(thr.threshold, rel=1e-5)


def test_c1_condition_vacuous():
    step = next(s for s in _t2_steps() if s.id == "thm2-gain-conditions")
    assert step.extra["c1_condition_vacuous"] is True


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


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_law14_v4_identity_on_random_graphs(seed):
    """The library closed loop of law (14)+(15) (corroborate.Law14Setup, the 2-link arms of
    Example 2) on random graphs, P, c1, c2 and states: dV4/dt of the corrected V4 (central
    difference along the vector field) is ξᵀ(P⊗I)z − ½c1ξᵀ(Q'⊗I)ξ − c2zᵀz with
    Q' = lmi.lyapunov_matrix(P, H, "PH"); the printed V4 leaves (1 − c2)zᵀYΘ̃."""
    import dataclasses

    from lagproof.lmi import lyapunov_matrix
    from paper_repro.corroboration import example2_setup

    rng = np.random.default_rng(seed)
    base, x0 = example2_setup()
    N, n = x0.shape[0], int(base.arm.n)
    H = _random_graph(rng, N)
    R = rng.normal(size=(N, N))
    P = R @ R.T + np.eye(N)
    c1, c2 = rng.uniform(0.1, 2), rng.uniform(0.1, 2)
    setup = dataclasses.replace(base, H=H, P=P, c1=c1, c2=c2)
    t = float(rng.uniform(0, 5))
    x = x0 + rng.normal(scale=0.5, size=x0.shape)
    f = setup.rhs(t, x)
    ts = np.array([t - FD_STEP, t + FD_STEP])
    X = np.stack([x - FD_STEP * f, x + FD_STEP * f])
    rates = {
        c: float(np.diff(setup.V4(ts, X, corrected=c))[0] / (2 * FD_STEP)) for c in (True, False)
    }
    s = base.leader.signals(t)
    q, dq, th_hat = x[:, :n], x[:, n : 2 * n], x[:, 2 * n :]
    xi = q - s.q0
    vstar = s.dq0 - c1 * (H @ xi)
    z = dq - vstar
    Y = setup.arm.Y(q, dq, vstar, s.ddq0 - c1 * (H @ (dq - s.dq0)))
    tt = setup.arm.theta - th_hat
    Qp = lyapunov_matrix(P, H, "PH")
    target = np.sum(xi * (P @ z)) - c1 / 2 * np.sum(xi * (Qp @ xi)) - c2 * np.sum(z * z)
    cross = float(np.einsum("ki,kij,kj->", z, Y, tt))
    scale = 1 + abs(target) + abs(cross)
    assert abs(rates[True] - target) <= FD_RTOL * scale
    assert abs(rates[False] - target - (1 - c2) * cross) <= FD_RTOL * scale


def test_ledger_notes_state_the_scope_per_step():
    """Only steps decided on the symbolic network say so; the others name what they used."""
    from paper_repro.checks.proofs import _notes

    steps = (*theorem1_steps(2, 2), *_t2_steps())
    for s in steps:
        note = _notes(s)
        if s.scope == NETWORK_SCOPE:
            assert "Checked symbolically on the network with N = 2" in note, s.id
        else:
            assert "Checked symbolically on the network" not in note, s.id
            assert "Decided on:" in note, s.id
    off_network = {s.id for s in steps if not s.scope.startswith(NETWORK_SCOPE)}
    assert {"rem2-smoothness", "thm2-eq14", "thm2-gain-conditions"} <= off_network


def test_overdot_notes():
    steps = {s.id: s for s in (*theorem1_steps(2, 2), *_t2_steps())}
    for sid in ("thm1-eq8-line2", "thm1-eq9-law", "thm2-eq16-line1"):
        assert "may be a lost overdot" in steps[sid].notes, sid
        assert steps[sid].verdict == FC, sid


def test_survival_and_tables():
    from lagproof.proofs.report import survival_markdown, theorem_survives, verdict_counts

    s1, s2 = theorem1_steps(2, 2), _t2_steps()
    assert theorem_survives(s1, "thm1") and theorem_survives(s2, "thm2")
    # the conclusions rest on unchecked hypotheses, and the summary says so
    assert "not checked" in survival_markdown(s1, "thm1", "Theorem 1")
    assert "`thm1-conclusion`" in survival_markdown(s1, "thm1", "Theorem 1")
    # the remarks contain the refuted chattering claim
    assert not theorem_survives(s1, "rem2")
    assert verdict_counts(s1)[NF] == 1
    assert "survives" in survival_markdown(s2, "thm2", "Theorem 2")
    with pytest.raises(ValueError, match="no step"):
        theorem_survives(s1, "thm9")
