"""The paper's Examples 1 and 2 as closed loops of the numerical Lyapunov corroboration
(paper_repro.corroboration on lagproof.proofs.corroborate; the library's own tests:
tests/test_corroborate.py)."""

import numpy as np
import pytest

from lagproof.proofs.corroborate import (
    bound_gaps,
    corroborate_law3,
    halving_tolerance,
    lyapunov_check,
    rk4,
)
from paper_repro.corroboration import (
    BOUND_GAIN_READING,
    corroborate_example1,
    corroborate_example2,
    example1_law3_setup,
    example2_setup,
)
from paper_repro.examples import GAIN_READING_DEFAULT, example1_gains

#: A "real" increase must exceed the integration tolerance by at least this factor.
MARGIN = 2.0


@pytest.mark.slow
def test_example1_v2_corrected_vs_printed_coupling():
    good = corroborate_example1("compact")
    bad = corroborate_example1("printed")
    tg, tb = good.trace("V2"), bad.trace("V2")
    assert tg.nonincreasing and tg.V_end < tg.V0
    assert not tb.nonincreasing and tb.max_increase > MARGIN * tb.tol
    # agent 1 (pinned, no neighbours) loses the leader under the printed coupling
    assert bad.final_errors[0] > bad.initial_errors[0] > good.final_errors[0]


@pytest.mark.slow
def test_example1_law12_v2_nonincreasing():
    c = corroborate_example1("compact", robust="eq12")
    tr = c.trace("V2")
    assert tr.nonincreasing and tr.V_end < tr.V0
    assert "law (12)" in c.law


@pytest.mark.slow
def test_example1_pointwise_bound_corrected_vs_printed_phi():
    for robust in ("eq3", "eq12"):
        c = corroborate_example1("compact", robust=robust, gain_reading=BOUND_GAIN_READING)
        corrected, printed = c.gaps
        assert corrected.name == "Φ corrected" and corrected.holds and corrected.min_gap > 0
        assert printed.name == "Φ printed" and not printed.holds and printed.min_gap < 0
        # with the default per-joint gains K1 commutes with P⊗I: the two Φ give one bound
        d = corroborate_example1("compact", robust=robust)
        assert d.gaps[0].holds and d.gaps[0].min_gap == d.gaps[1].min_gap
    assert corroborate_example1("printed").gaps == ()


def test_example1_setup_uses_the_one_gain_reading():
    """example1_law3_setup reads the gains through paper_repro.examples.example1_gains."""
    for reading in (GAIN_READING_DEFAULT, BOUND_GAIN_READING):
        setup, _ = example1_law3_setup(gain_reading=reading)
        g = example1_gains(reading)
        for name in ("K1", "K2", "beta"):
            np.testing.assert_array_equal(getattr(setup, name), getattr(g, name))
    assert example1_gains(GAIN_READING_DEFAULT).shared_per_joint
    assert not example1_gains(BOUND_GAIN_READING).shared_per_joint


def test_corroborate_law3_labels_and_gaps():
    """The generic corroboration names the law it ran and omits the bound for the printed
    coupling (the proof's bound is about the compact closed loop)."""
    setup, x0 = example1_law3_setup(coupling="printed", robust="eq12")
    c = corroborate_law3(setup, x0, 0.1, 0.05, example="demo")
    assert c.example == "demo" and c.law.startswith("law (12), printed coupling")
    assert c.gaps == () and c.t_final == 0.1 and len(c.final_errors) == 4


def test_setup_phi_matches_symbolic_abd():
    """Law3Setup.phi (lagproof.lmi.phi) equals the symbolic A, B, D of theorem1 at a point:
    the lmi "derived"/"printed" forms are the corrected/printed first term of A."""
    import dataclasses

    import sympy as sp

    from lagproof.proofs.theorem1 import theorem1_symbols

    S = theorem1_symbols(2, 2)
    rng = np.random.default_rng(3)
    H = np.array([[1.5, -0.5], [-1.0, 1.0]])
    P = np.array([[2.0, 0.3], [0.3, 1.0]])
    K1, K2, beta = (rng.uniform(0.5, 2, (2, 2)) for _ in range(3))
    sub = {S.net.a[0, 1]: 0.5, S.net.a[1, 0]: 1.0, S.net.b[0]: 1.0, S.net.b[1]: 0.0}
    sub.update({S.net.P[0, 0]: 2.0, S.net.P[0, 1]: 0.3, S.net.P[1, 1]: 1.0})
    for G, vals in ((S.K1, K1), (S.K2, K2), (S.beta, beta)):
        sub.update(dict(zip(G.diagonal(), vals.ravel(), strict=True)))
    base, _ = example1_law3_setup()
    arm2 = base.arm.__class__(base.arm.arm, base.arm.params[:2])
    setup = dataclasses.replace(
        base, arm=arm2, H=H, P=P, K1=K1, K2=K2, K3=K1, beta=beta, fstar=np.ones((2, 2))
    )
    for corrected in (True, False):
        A, B, D = (
            np.array(sp.Matrix(X).xreplace(sub), dtype=float) for X in S.abd(corrected=corrected)
        )
        Phi = setup.phi(corrected=corrected)
        m = 4
        np.testing.assert_allclose(Phi[:m, :m], (A + A.T) / 2, atol=1e-12)
        np.testing.assert_allclose(Phi[:m, m:], B / 2, atol=1e-12)
        np.testing.assert_allclose(Phi[m:, m:], (D + D.T) / 2, atol=1e-12)
    with pytest.raises(ValueError, match="beta must have shape"):
        dataclasses.replace(setup, beta=beta[:1])


@pytest.mark.slow
def test_example2_v4_corrected_vs_printed():
    c = corroborate_example2()
    tc, tp = c.trace("V4 corrected"), c.trace("V4 printed")
    assert tc.nonincreasing and tc.V_end < tc.V0
    assert not tp.nonincreasing and tp.max_increase > MARGIN * tp.tol
    assert tp.V_end > tp.V0  # the printed V4 even ends higher than it starts


def test_printed_coupling_residual_matches_symbolic():
    """Numeric printed − compact coupling equals b_i0 (d_i − 1) ξ_i (thm1-law3-compact)."""
    printed, _ = example1_law3_setup(coupling="printed")
    compact, _ = example1_law3_setup(coupling="compact")
    xi = np.random.default_rng(0).normal(size=(4, 2))
    H = np.asarray(compact.H)
    deg = -(H - np.diag(np.diag(H))).sum(1)
    b = np.diag(H) - deg
    expected = (b * (deg - 1))[:, None] * xi
    got = printed.coupling_error(xi) - compact.coupling_error(xi)
    np.testing.assert_allclose(got, expected, atol=1e-14)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="h must"):
        rk4(lambda t, x: x, np.zeros(1), 1.0, 0.0)
    with pytest.raises(ValueError, match="t_final"):
        rk4(lambda t, x: x, np.zeros(1), -1.0, 0.1)
    with pytest.raises(ValueError, match="non-finite"):
        lyapunov_check("V", np.array([1.0, np.nan]), 1e-6)
    with pytest.raises(ValueError, match="tol"):
        lyapunov_check("V", np.array([1.0, 0.5]), 0.0)
    with pytest.raises(ValueError, match="halved grid"):
        halving_tolerance(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="coupling"):
        example1_law3_setup(coupling="other")
    with pytest.raises(ValueError, match="gain_reading"):
        example1_law3_setup(gain_reading="other")
    with pytest.raises(ValueError, match="robust"):
        example1_law3_setup(robust="eq99")
    with pytest.raises(ValueError, match="whole number of steps"):
        rk4(lambda t, x: x, np.zeros(1), 1.0, 0.3)


def test_setup_validation():
    import dataclasses

    setup, x0 = example1_law3_setup()
    with pytest.raises(ValueError, match="x must have shape"):
        setup.rhs(0.0, x0[:, :-1])
    with pytest.raises(ValueError, match="x must have shape"):
        setup.rhs(0.0, x0[:3])
    P = np.asarray(setup.P, dtype=float).copy()
    P[0, 1] += 0.1
    with pytest.raises(ValueError, match="P must be symmetric"):
        dataclasses.replace(setup, P=P)
    for g in (np.nan, np.inf, 0.0):
        with pytest.raises(ValueError, match="gamma"):
            dataclasses.replace(setup, gamma=g)
    H3 = np.asarray(setup.H)[:3, :3]
    with pytest.raises(ValueError, match="arm has 4 agents but H has 3"):
        dataclasses.replace(
            setup, H=H3, P=np.eye(3), **{k: np.ones((3, 2)) for k in ("K1", "K2", "K3", "beta")}
        )
    with pytest.raises(ValueError, match="H has non-finite"):
        dataclasses.replace(setup, H=np.full((4, 4), np.nan))
    s2, y0 = example2_setup()
    with pytest.raises(ValueError, match="x must have shape"):
        s2.rhs(0.0, y0[:, :-1])
    with pytest.raises(ValueError, match="arm has 4 agents but H has 2"):
        dataclasses.replace(s2, H=np.eye(2), P=np.eye(2))


def test_nan_bound_gap_raises():
    setup, x0 = example1_law3_setup()
    t = np.array([0.0, 0.01])
    X = np.stack([x0, np.full_like(x0, np.nan)])
    with pytest.raises(ValueError, match="non-finite"):
        bound_gaps(setup, t, X, stride=1)


def test_k3_is_the_simulation_choice():
    from paper_repro.examples import K3_DEFAULT

    setup, _ = example1_law3_setup()
    np.testing.assert_array_equal(setup.K3, K3_DEFAULT)


@pytest.mark.slow
def test_tables_render():
    from lagproof.proofs.report import corroboration_markdown, errors_markdown

    c = corroborate_example2()
    md = corroboration_markdown([c])
    assert md.count("\n") == 2 + len(c.traces)
    assert errors_markdown(c).count("\n") == 2 + len(c.final_errors)
    with pytest.raises(ValueError, match="digits"):
        corroboration_markdown([c], digits=0)
