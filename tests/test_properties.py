"""Tests of Properties 1-3 (lagproof.properties)."""

import numpy as np
import pytest
import sympy as sp

from lagproof.dynamics import ArmParameters
from lagproof.models import planar_arm
from lagproof.properties import (
    alternative_coriolis,
    check_positive_definite,
    check_property1,
    check_property2,
    check_property3,
    inertia_determinant_condition,
)
from lagproof.scenario import load_scenario
from tests._scenarios import SCEN


@pytest.mark.parametrize("n", [1, 2, 3])
def test_property2_skew(n):
    res = check_property2(planar_arm(n))
    assert res.holds and res.rigorous
    assert res.evidence["symmetric_part"] == sp.zeros(n, n)


@pytest.mark.parametrize("n", [2, 3])
def test_property2_fails_for_other_factorisation(n):
    arm = planar_arm(n)
    Cp = alternative_coriolis(arm)
    res = check_property2(arm, Cp)
    assert res.evidence["same_coriolis_torque"], "C' must give the same Coriolis torque"
    assert not res.holds


@pytest.mark.parametrize("n", [1, 2, 3])
def test_property3_regressor(n):
    res = check_property3(planar_arm(n))
    assert res.holds


def test_property3_detects_a_wrong_regressor():
    arm = planar_arm(2)
    reg = arm.regressor()
    Y_bad = reg.Y.copy()
    Y_bad[1, 1] = Y_bad[1, 1].subs(reg.dxi[0], reg.xi[0])  # the paper's misprint
    diff = Y_bad * reg.theta - reg.Y * reg.theta
    from lagproof.symbolic import trig_is_zero

    assert not all(trig_is_zero(e, arm.q) for e in diff)


def test_positive_definite_symbolic():
    arm = planar_arm(2)
    res = check_positive_definite(arm)
    assert res.holds and res.evidence["physical_coefficients_positive"]
    _, cond = inertia_determinant_condition(arm)
    T1, T2, T3 = arm.regressor().theta_symbols[:3]
    assert sp.expand(cond - (T1 * T3 - T3**2 - T2**2)) == 0
    with pytest.raises(ValueError, match="n = 2"):
        inertia_determinant_condition(planar_arm(3))


@pytest.mark.slow
def test_property1_examples():
    arm = planar_arm(2)
    rng = np.random.default_rng(11)
    # the eight manipulators of Examples 1 and 2 (scenarios/example{1,2}.toml)
    for name in ("example1", "example2"):
        for p in load_scenario(SCEN / f"{name}.toml", require_gains=False).params:
            e = check_property1(arm, p).evidence
            assert 0 < e["k_mbar_lower_bound"] <= e["k_mbar"] <= e["k_m"]
            assert e["k_c_sampled"] <= e["k_c_frobenius_bound"] * (1 + 1e-12)
            # the proven bound is above everything the grid sees
            assert e["k_c_frobenius_bound"] <= e["k_c_proven_bound"] * (1 + 1e-12)
            # independent random spot checks of the bounds
            num = arm.numeric(p)
            q = rng.uniform(-np.pi, np.pi, (2000, 2))
            dq = rng.normal(size=(2000, 2))
            nM = np.linalg.norm(num.M(q), ord=2, axis=(-2, -1))
            assert nM.max() <= e["k_m"] * (1 + 1e-12)
            assert nM.min() >= e["k_mbar_lower_bound"] * (1 - 1e-12)
            assert np.linalg.eigvalsh(num.M(q))[:, 0].min() >= e["inf_lambda_min_M"] * (1 - 1e-12)
            nC = np.linalg.norm(num.C(q, dq), ord=2, axis=(-2, -1)) / np.linalg.norm(dq, axis=-1)
            assert nC.max() <= e["k_c_frobenius_bound"] * (1 + 1e-9)
            assert nC.max() <= e["k_c_proven_bound"] * (1 + 1e-12)


def test_property1_rejects_other_n():
    with pytest.raises(ValueError, match="n = 2"):
        check_property1(planar_arm(3), ArmParameters.uniform_rods([1, 1, 1], [1, 1, 1]))
