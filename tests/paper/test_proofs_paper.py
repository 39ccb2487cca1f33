"""The machine-checked proof steps on the paper's Example 2 (its H and P = 0.23 I), the
printed gain conditions and the ledger's notes (lagproof.proofs with paper_repro; the
library's own tests: tests/test_proofs.py)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.proofs import (
    FOLLOWS_AFTER_CORRECTION,
    NOT_FOLLOWS,
    gain_conditions,
    theorem1_steps,
    theorem2_steps,
)
from lagproof.proofs.core import FOLLOWS_UNDER_ASSUMPTIONS, NETWORK_SCOPE
from paper_repro.data import EXAMPLE2, H_PRINTED
from paper_repro.examples import example2_H_P
from tests.test_proofs import EXPECTED_T2, _check_consistency, _random_graph

# every test here decides whole proofs on the symbolic network (~9 s to build once)
pytestmark = pytest.mark.slow

FC, NF, FU = FOLLOWS_AFTER_CORRECTION, NOT_FOLLOWS, FOLLOWS_UNDER_ASSUMPTIONS

#: Relative tolerance when dV/dt is a central difference along the vector field (step
#: FD_STEP: truncation ~FD_STEP², roundoff ~1e-16/FD_STEP).
FD_RTOL = 1e-6
FD_STEP = 1e-5


def _t2_steps():
    """The Theorem 2 steps as the ledger decides them (with Example 2's H and P)."""
    return theorem2_steps(2, 2, 2, example=example2_H_P())


@pytest.mark.slow
def test_theorem2_step_verdicts():
    steps = _t2_steps()
    assert {s.id: s.verdict for s in steps} == EXPECTED_T2
    _check_consistency(steps)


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


def test_eq21_line4_holds_for_c2_one():
    step = next(s for s in _t2_steps() if s.id == "thm2-eq21-line4")
    assert step.extra["holds_with_c2_equal_1"] is True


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
