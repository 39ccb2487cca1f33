"""lagproof.lmi against the paper: Φ's forms decided by paper_repro.checks.theorem1_lmi,
Example 1's gain readings, Example 2's printed threshold (the library's own tests:
tests/test_lmi.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.lmi import (
    maximise_margin,
    maximise_margin_barrier,
    minimise_threshold,
    phi,
    theorem2_threshold,
)
from paper_repro.checks.theorem1_lmi import (
    commuting_counterexample,
    exact_form_comparison,
    example1_form_comparisons,
    example1_readings,
    vdot2_closed_loop,
)
from paper_repro.data import EXAMPLE2, H_PRINTED
from paper_repro.examples import example1_gains
from tests.test_lmi import MARGIN_RTOL, _assert_within_stated_gap, _random_case


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.integers(1, 3))
def test_derived_phi_is_the_vdot2_quadratic_form(seed, N, n):
    H, P, gains = _random_case(seed, N, n)
    rng = np.random.default_rng(seed + 1)
    xi, r = rng.standard_normal(N * n), rng.standard_normal(N * n)
    F = phi(P, H, gains, "derived")
    zeta = np.concatenate([xi, r])
    lhs = vdot2_closed_loop(P, H, gains, xi, r)
    assert lhs == pytest.approx(-zeta @ F @ zeta, rel=1e-9, abs=1e-9)
    assert np.allclose(F, F.T, atol=0)


def test_printed_vs_derived_exact_and_commuting_not_necessary():
    cex = commuting_counterexample()
    # K1 does not commute with P⊗I, yet the symmetric part and hence Δ vanish exactly
    assert cex.commutator_max > 0 and cex.sym_part_fro == 0 and cex.max_abs_diff == 0
    assert cex.diff_is_sym_part
    comps = {c.label: c for c in example1_form_comparisons()}
    assert all(c.diff_is_sym_part for c in comps.values())
    for c in comps.values():
        assert (c.sym_part_fro > 0) == (c.max_abs_diff > 0)
    assert comps["per-joint"].max_abs_diff == 0 and comps["per-agent-pairs"].max_abs_diff > 0
    # a generic H and per-agent K1 give S != 0 (the condition is not vacuous)
    H, P, gains = _random_case(5, 3, 2)
    generic = exact_form_comparison(P, H, gains)
    assert generic.sym_part_fro > 0 and generic.max_abs_diff > 0


def test_example1_readings_shape():
    rows = example1_readings()
    names = [r.name for r in rows]
    assert len(names) == len(set(names))
    assert any(r.status == "reproduced" for r in rows)


def test_example2_threshold_matches_print_and_scales():
    P = EXAMPLE2["P_scale"] * np.eye(4)
    eps = EXAMPLE2["epsilon"]
    res = theorem2_threshold(P, H_PRINTED, eps, c1=EXAMPLE2["c1"], c2=EXAMPLE2["c2"])
    assert round(res.threshold, 4) == EXAMPLE2["c1_threshold"]
    assert res.c1_ok and res.c2_ok
    assert "c1 ok, c2 ok" in res.message
    hp = theorem2_threshold(P, H_PRINTED, eps, which="HP")
    assert hp.threshold == pytest.approx(res.threshold)  # P scalar: both Q coincide
    half = theorem2_threshold(P, H_PRINTED, eps, q_factor=0.5)
    assert half.threshold == pytest.approx(2 * res.threshold)
    # homogeneous of degree one in P
    assert theorem2_threshold(3 * P, H_PRINTED, eps).threshold == pytest.approx(3 * res.threshold)
    best, lmi = minimise_threshold(H_PRINTED, eps, scale=EXAMPLE2["P_scale"])
    assert best.threshold <= res.threshold + 1e-9
    assert lmi.status == "optimal"


@pytest.mark.parametrize(
    ("layout", "form"),
    [
        ("per-joint", "derived"),
        ("per-agent-pairs", "derived"),
        ("per-agent-alternating", "printed"),
    ],
)
def test_barrier_matches_clarabel_example1(layout, form):
    gains = example1_gains(layout)
    ref = maximise_margin(H_PRINTED, gains, form=form, lyapunov="PH")
    res = maximise_margin_barrier(H_PRINTED, gains, form=form, lyapunov="PH")
    assert res.status == "optimal" and res.solver == "lagproof-barrier"
    assert res.t == pytest.approx(ref.t, rel=MARGIN_RTOL)
    _assert_within_stated_gap(res, ref)
    # the returned point is feasible with the reported margin
    assert res.lambda_min_phi >= res.t * (1 - 1e-9)
    assert res.lambda_min_P >= res.t * (1 - 1e-9) and res.lambda_min_Q >= res.t * (1 - 1e-9)
    assert res.extra["gap_bound"] <= 1e-7 * abs(res.t)
