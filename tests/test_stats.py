"""Tests of lagproof.stats: exact binomial bounds and the decisions they make."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from lagproof.stats import clopper_pearson, decide_rate, replicas_to_decide


def test_zero_failure_bound_has_its_closed_form():
    # upper bound for k = 0: 1 - alpha^(1/n) (the "rule of three" for large n)
    for n in (1, 5, 59, 300):
        assert clopper_pearson(0, n)[1] == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-12)
    assert clopper_pearson(3, 3) == (pytest.approx(0.05 ** (1 / 3), rel=1e-12), 1.0)


def test_replicas_to_decide_five_percent():
    assert replicas_to_decide(0.05) == 59
    assert replicas_to_decide(0.1) == 29
    assert clopper_pearson(0, 58)[1] > 0.05 > clopper_pearson(0, 59)[1]


@given(st.integers(1, 200).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_bounds_bracket_the_estimate_and_cover_it(kn):
    k, n = kn
    lo, up = clopper_pearson(k, n)
    assert 0 <= lo <= k / n <= up <= 1
    # exactness: the binomial tail at the bound is the confidence's complement
    from scipy.stats import binom

    if k < n:
        assert binom.cdf(k, n, up) == pytest.approx(0.05, rel=1e-6)
    if k > 0:
        assert binom.sf(k - 1, n, lo) == pytest.approx(0.05, rel=1e-6)


def test_decisions_hold_fail_and_undecided():
    assert decide_rate(0, 59, 0.05).outcome == "holds"
    assert decide_rate(0, 5, 0.05).outcome == "undecided"
    assert "zero failures decide it from 59 on" in decide_rate(0, 5, 0.05).message
    assert "undecided at 59 replicas" in decide_rate(2, 59, 0.05).message
    assert decide_rate(59, 59, 0.05).outcome == "fails"
    d = decide_rate(10, 59, 0.05)
    assert d.outcome == "fails" and d.lower > 0.05 and math.isclose(d.to_dict()["p_max"], 0.05)


@pytest.mark.parametrize(("k", "n"), [(-1, 5), (6, 5), (0, 0), (1.0, 5)])
def test_bad_counts_are_refused(k, n):
    with pytest.raises(ValueError, match="0 <= k <= n"):
        clopper_pearson(k, n)
