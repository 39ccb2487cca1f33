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
from lagproof.proofs.core import StepCheck, SymbolicNetwork, step_verdict
from paper_repro.data import EXAMPLE2, H_PRINTED

F, FC, NF = FOLLOWS, FOLLOWS_AFTER_CORRECTION, NOT_FOLLOWS

#: The verdicts of the analysis of Sect. 3.1 (one per displayed step); the machine must agree.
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
    "thm1-conclusion": FC,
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
    "thm2-conclusion": FC,
}


def test_theorem1_step_verdicts():
    steps = theorem1_steps(2, 2)
    assert {s.id: s.verdict for s in steps} == EXPECTED_T1
    for s in steps:
        if s.verdict == FC:
            assert not s.printed.holds and s.corrected.holds and s.correction, s.id


def test_theorem2_step_verdicts():
    steps = theorem2_steps(2, 2, 2)
    assert {s.id: s.verdict for s in steps} == EXPECTED_T2
    for s in steps:
        if s.verdict == FC:
            assert not s.printed.holds and s.corrected.holds and s.correction, s.id


def test_errata_residuals_identified():
    """Every structured residual shown for an erratum was checked to be the residual."""
    steps = [*theorem1_steps(2, 2), *theorem2_steps(2, 2, 2)]
    shown = [s for s in steps if s.residual_form]
    assert len(shown) >= 12
    for s in shown:
        assert s.residual_identified is True, s.id
        assert not s.printed.holds, s.id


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
    step = next(s for s in theorem2_steps(2, 2, 2) if s.id == "thm2-eq21-line4")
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


def test_step_verdict_and_record_validation():
    yes = decide_equal(sp.Integer(1), sp.Integer(1))
    no = decide_equal(sp.Integer(1), sp.Integer(0))
    assert step_verdict(yes, None) == F
    assert step_verdict(no, yes) == FC
    assert step_verdict(no, no) == NF and step_verdict(no, None) == NF
    with pytest.raises(ValueError, match="correction"):
        StepCheck("x", "ref", "st", "", "", printed=no, corrected=yes)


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


def test_c1_condition_vacuous():
    step = next(s for s in theorem2_steps(2, 2, 2) if s.id == "thm2-gain-conditions")
    assert step.extra["c1_condition_vacuous"] is True


def test_rendering_contains_verdicts():
    steps = theorem1_steps(2, 2)
    table = steps_table_markdown(steps)
    assert table.count("\n") == len(steps) + 2
    md = step_markdown(steps[0])
    assert "follows after correction" in md and "residual" in md


def _numeric_phi(H, P, K1, K2, beta, n, corrected):
    """Φ from the formulas of Theorem 1 (numpy; first term of A printed or corrected)."""
    In = np.eye(n)
    Hk, Pk = np.kron(H, In), np.kron(P, In)
    Kt = K1 + K2
    first = Pk @ K1 @ Hk if corrected else K1 @ (Pk @ Hk)
    A = first + Hk.T @ K2 @ (Kt @ Hk) @ K1 @ Hk + Hk.T @ K2 @ beta @ K2 @ Hk
    B = -Pk - Hk.T @ K2 @ (Kt @ Hk) + Hk.T @ K1 @ (Hk.T @ Kt) + 2 * Hk.T @ K2 @ beta
    D = beta - Kt @ Hk
    return np.block([[(A + A.T) / 2, B / 2], [B.T / 2, (D + D.T) / 2]])


@settings(max_examples=25, deadline=None)
@given(
    N=st.integers(2, 5),
    n=st.integers(1, 2),
    seed=st.integers(0, 2**31 - 1),
)
def test_corrected_phi_is_the_quadratic_form_for_any_size(N, n, seed):
    """Numerically, for random graphs and gains of any size, V̇2's quadratic part is −ζᵀΦζ
    with the corrected A, and differs from the printed Φ when K1 is not agent-uniform."""
    rng = np.random.default_rng(seed)
    A = rng.uniform(0, 1, (N, N)) * (rng.uniform(size=(N, N)) < 0.6)
    np.fill_diagonal(A, 0)
    b = rng.uniform(0, 1, N)
    H = np.diag(A.sum(1)) - A + np.diag(b)
    R = rng.normal(size=(N, N))
    P = R @ R.T + N * np.eye(N)
    m = N * n
    K1, K2, beta = (np.diag(rng.uniform(0.1, 2, m)) for _ in range(3))
    xi, r = rng.normal(size=m), rng.normal(size=m)
    Hk, Pk = np.kron(H, np.eye(n)), np.kron(P, np.eye(n))
    dxi = r - K1 @ Hk @ xi
    eta = K2 @ Hk @ xi + r
    vdot = xi @ Pk @ dxi + eta @ ((K1 + K2) @ Hk @ dxi) - eta @ beta @ eta
    zeta = np.concatenate([xi, r])
    Phi_c = _numeric_phi(H, P, K1, K2, beta, n, corrected=True)
    Phi_p = _numeric_phi(H, P, K1, K2, beta, n, corrected=False)
    scale = 1 + abs(vdot)
    assert abs(vdot + zeta @ Phi_c @ zeta) <= 1e-9 * scale
    commutator = np.abs(Pk @ K1 - K1 @ Pk).max()
    if commutator > 1e-3:
        assert np.abs(Phi_c - Phi_p).max() > 1e-9


@settings(max_examples=25, deadline=None)
@given(
    N=st.integers(2, 5),
    n=st.integers(1, 3),
    d=st.integers(1, 4),
    seed=st.integers(0, 2**31 - 1),
)
def test_corrected_v4_identity_for_any_size(N, n, d, seed):
    """Numerically, for any size, the corrected V4 (c2-weighted Θ̃ term) has
    dV4/dt = ξᵀ(P⊗I)z − ½c1ξᵀ(Q'⊗I)ξ − c2zᵀz along (17)+(15), with Q' = PH + HᵀP;
    the printed V4 leaves (1 − c2)zᵀYΘ̃."""
    rng = np.random.default_rng(seed)
    m = N * n
    A = rng.uniform(0, 1, (N, N)) * (rng.uniform(size=(N, N)) < 0.6)
    np.fill_diagonal(A, 0)
    H = np.diag(A.sum(1)) - A + np.diag(rng.uniform(0, 1, N))
    R = rng.normal(size=(N, N))
    P = R @ R.T + np.eye(N)
    Pk, Hk = np.kron(P, np.eye(n)), np.kron(H, np.eye(n))
    blocks = [rng.normal(size=(n, n)) for _ in range(N)]
    M = np.zeros((m, m))
    Md = np.zeros((m, m))
    Sk = np.zeros((m, m))
    Y = np.zeros((m, N * d))
    Xi = np.zeros((N * d, N * d))
    for i, Bm in enumerate(blocks):
        sl, sd = slice(i * n, (i + 1) * n), slice(i * d, (i + 1) * d)
        M[sl, sl] = Bm @ Bm.T + np.eye(n)
        T = rng.normal(size=(n, n))
        Md[sl, sl] = T + T.T
        U = rng.normal(size=(n, n))
        Sk[sl, sl] = U - U.T
        Y[sl, sd] = rng.normal(size=(n, d))
        W = rng.normal(size=(d, d))
        Xi[sd, sd] = W @ W.T + np.eye(d)
    C = (Md - Sk) / 2  # Property 2
    c1, c2 = rng.uniform(0.1, 2), rng.uniform(0.1, 2)
    xi, z, tt = rng.normal(size=m), rng.normal(size=m), rng.normal(size=N * d)
    dxi = z - c1 * Hk @ xi
    dz = np.linalg.solve(M, -C @ z - Y @ tt - z)  # eq. (17)
    dtt = np.linalg.solve(Xi, Y.T @ z)  # dΘ̃/dt = −dΘ̂/dt = ΓYᵀz, eq. (15)
    base = xi @ Pk @ dxi + c2 * z @ M @ dz + c2 / 2 * z @ Md @ z
    corrected = base + c2 * tt @ Xi @ dtt
    printed = base + tt @ Xi @ dtt
    Qp = np.kron(P @ H + H.T @ P, np.eye(n))
    target = xi @ Pk @ z - c1 / 2 * xi @ Qp @ xi - c2 * z @ z
    scale = 1 + abs(target) + abs(z @ Y @ tt)
    assert abs(corrected - target) <= 1e-9 * scale
    assert abs(printed - target - (1 - c2) * z @ Y @ tt) <= 1e-9 * scale


def test_survival_and_tables():
    from lagproof.proofs.report import survival_markdown, theorem_survives, verdict_counts

    s1, s2 = theorem1_steps(2, 2), theorem2_steps(2, 2, 2)
    assert theorem_survives(s1, "thm1") and theorem_survives(s2, "thm2")
    # the remarks contain the refuted chattering claim
    assert not theorem_survives(s1, "rem2")
    assert verdict_counts(s1)[NF] == 1
    assert "survives" in survival_markdown(s2, "thm2", "Theorem 2")
    with pytest.raises(ValueError, match="no step"):
        theorem_survives(s1, "thm9")
