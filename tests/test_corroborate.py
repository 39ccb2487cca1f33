"""Tests of the numerical Lyapunov corroboration (lagproof.proofs.corroborate).

The paper's Examples 1 and 2 as its closed loops (paper_repro.corroboration):
tests/paper/test_corroborate_paper.py.
"""

import numpy as np
import pytest

from lagproof.proofs.corroborate import lyapunov_check, rk4

#: RK4 is fourth order: halving h divides the error by ~16; accept 12..20 for rounding.
RK4_RATIO_RANGE = (12.0, 20.0)


def test_rk4_is_fourth_order():
    def f(t, x):
        return np.array([x[1], -x[0]])

    errs = []
    for h in (0.1, 0.05):
        t, X = rk4(f, np.array([1.0, 0.0]), 2.0, h)
        errs.append(abs(X[-1, 0] - np.cos(t[-1])))
    assert RK4_RATIO_RANGE[0] < errs[0] / errs[1] < RK4_RATIO_RANGE[1]


def test_lyapunov_check_detects_increase():
    V = np.array([3.0, 2.0, 2.5, 1.0])
    tr = lyapunov_check("V", V, 0.1)
    assert not tr.nonincreasing and tr.max_increase == pytest.approx(0.5)
    assert lyapunov_check("V", np.array([3.0, 2.0, 2.05]), 0.1).nonincreasing
