"""Tests of lagproof.dynamics: derivation from the Lagrangian, numerics, bad input."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.dynamics import ArmParameters, PlanarArm
from lagproof.models import planar_arm
from lagproof.symbolic import trig_is_zero
from tests._rnea import rnea

#: Agreement of two float64 evaluations of the same dynamics (different operation order).
RTOL = 1e-10


def random_params(rng, n):
    m = 0.5 + rng.random(n)
    l = 0.5 + rng.random(n)
    lc = l * (0.1 + 0.8 * rng.random(n))
    J = 0.1 * rng.random(n)
    return ArmParameters(m=m, l=l, lc=lc, J=J, g=9.8)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_simplified_M_equals_hessian_of_kinetic_energy(n):
    arm = planar_arm(n)
    assert all(
        trig_is_zero(arm.M_raw[i, j] - arm.M[i, j], arm.q) for i in range(n) for j in range(n)
    )


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2, 3])
def test_M_C_G_reproduce_euler_lagrange_equations(n):
    arm = planar_arm(n)
    ddq = sp.symbols(f"ddq1:{n + 1}")
    el = arm.euler_lagrange(ddq)
    mcg = arm.M * sp.Matrix(ddq) + arm.C * sp.Matrix(arm.dq) + arm.G
    assert all(trig_is_zero(e, arm.q) for e in el - mcg)


def test_symbols_and_parameter_names():
    arm = planar_arm(2)
    assert [str(s) for s in arm.q] == ["q1", "q2"]
    assert [str(s) for s in arm.dq] == ["dq1", "dq2"]
    assert set(arm.parameters) == {"m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2", "g"}
    assert arm.M.free_symbols <= set(arm.parameters.values()) | set(arm.q)
    assert sp.expand(arm.M - arm.M.T) == sp.zeros(2, 2)


def test_planar_arm_is_cached_and_validated():
    assert planar_arm(2) is planar_arm(2)
    with pytest.raises(ValueError, match="positive integer"):
        PlanarArm(0)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_numeric_matches_independent_newton_euler(n):
    rng = np.random.default_rng(100 + n)
    arm = planar_arm(n)
    for _ in range(5):
        p = random_params(rng, n)
        num = arm.numeric(p)
        q, dq, ddq = rng.uniform(-np.pi, np.pi, (3, n))
        tau = num.M(q) @ ddq + num.C(q, dq) @ dq + num.G(q)
        ref = rnea(p.m, p.l, p.lc, p.J, p.g, q, dq, ddq)
        np.testing.assert_allclose(tau, ref, rtol=RTOL, atol=RTOL)


def test_numeric_vectorised_over_agents_matches_single():
    rng = np.random.default_rng(7)
    arm = planar_arm(2)
    plist = [random_params(rng, 2) for _ in range(6)]
    batch = arm.numeric(plist)
    q, dq, xi, dxi = rng.normal(size=(4, 6, 2))
    M, C, G, Y = batch.M(q), batch.C(q, dq), batch.G(q), batch.Y(q, dq, xi, dxi)
    assert M.shape == (6, 2, 2) and C.shape == (6, 2, 2) and G.shape == (6, 2)
    assert Y.shape == (6, 2, 5) and batch.theta.shape == (6, 5)
    for k, p in enumerate(plist):
        one = arm.numeric(p)
        np.testing.assert_allclose(M[k], one.M(q[k]), rtol=RTOL)
        np.testing.assert_allclose(C[k], one.C(q[k], dq[k]), rtol=RTOL)
        np.testing.assert_allclose(G[k], one.G(q[k]), rtol=RTOL)
        np.testing.assert_allclose(Y[k], one.Y(q[k], dq[k], xi[k], dxi[k]), rtol=RTOL)
    # Property 3 numerically, for every agent
    lhs = np.einsum("kij,kj->ki", M, dxi) + np.einsum("kij,kj->ki", C, xi) + G
    np.testing.assert_allclose(np.einsum("kij,kj->ki", Y, batch.theta), lhs, rtol=RTOL, atol=RTOL)


def test_forward_dynamics_inverts_inverse_dynamics():
    rng = np.random.default_rng(3)
    arm = planar_arm(3)
    num = arm.numeric([random_params(rng, 3) for _ in range(4)])
    q, dq, ddq = rng.normal(size=(3, 4, 3))
    tau = np.einsum("kij,kj->ki", num.M(q), ddq) + np.einsum("kij,kj->ki", num.C(q, dq), dq)
    tau = tau + num.G(q)
    np.testing.assert_allclose(num.forward(q, dq, tau), ddq, rtol=1e-8, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(
    q=st.lists(st.floats(-10, 10), min_size=2, max_size=2),
    dq=st.lists(st.floats(-10, 10), min_size=2, max_size=2),
    m=st.lists(st.floats(0.1, 10), min_size=2, max_size=2),
    l=st.lists(st.floats(0.1, 5), min_size=2, max_size=2),
    frac=st.floats(0.0, 1.0),
)
def test_symbolic_equals_lambdified(q, dq, m, l, frac):
    arm = planar_arm(2)
    p = ArmParameters(m=m, l=l, lc=[frac * x for x in l], J=[0.1 * x for x in m])
    num = arm.numeric(p)
    sub = {arm.parameters[k]: v for k, v in p.as_dict().items()}
    sub.update(dict(zip(arm.q, q, strict=True)))
    sub.update(dict(zip(arm.dq, dq, strict=True)))
    M_sym = np.array(arm.M.subs(sub).evalf(), dtype=float)
    C_sym = np.array(arm.C.subs(sub).evalf(), dtype=float)
    G_sym = np.array(arm.G.subs(sub).evalf(), dtype=float).ravel()
    np.testing.assert_allclose(num.M(np.array(q)), M_sym, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(num.C(np.array(q), np.array(dq)), C_sym, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(num.G(np.array(q)), G_sym, rtol=1e-9, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    q=st.lists(st.floats(-20, 20), min_size=3, max_size=3),
    m=st.lists(st.floats(0.01, 100), min_size=3, max_size=3),
    l=st.lists(st.floats(0.01, 10), min_size=3, max_size=3),
    frac=st.floats(0.0, 1.0),
)
def test_inertia_positive_definite_everywhere(q, m, l, frac):
    p = ArmParameters(m=m, l=l, lc=[frac * x for x in l], J=[0.01 * x for x in m])
    M = planar_arm(3).numeric(p).M(np.array(q))
    np.testing.assert_allclose(M, M.T, rtol=1e-12)
    # Cholesky succeeds iff M is positive definite (in floating point)
    np.linalg.cholesky(M)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"m": [1.0, -1.0], "l": [1, 1], "lc": [0.5, 0.5], "J": [0, 0]}, "m2"),
        ({"m": [1.0, 0.0], "l": [1, 1], "lc": [0.5, 0.5], "J": [0, 0]}, "m2"),
        ({"m": [1.0, 1.0], "l": [0.0, 1], "lc": [0.0, 0.5], "J": [0, 0]}, "l1"),
        ({"m": [1.0, 1.0], "l": [1, 1], "lc": [0.5, 1.5], "J": [0, 0]}, "lc2"),
        ({"m": [1.0, 1.0], "l": [1, 1], "lc": [-0.1, 0.5], "J": [0, 0]}, "lc1"),
        ({"m": [1.0, 1.0], "l": [1, 1], "lc": [0.5, 0.5], "J": [0, -1]}, "J2"),
        ({"m": [1.0, 1.0], "l": [1, 1, 1], "lc": [0.5, 0.5], "J": [0, 0]}, "'l'"),
        ({"m": [1.0, 1.0], "l": [1, 1], "lc": [0.5], "J": [0, 0]}, "'lc'"),
        ({"m": [1.0, np.nan], "l": [1, 1], "lc": [0.5, 0.5], "J": [0, 0]}, "'m'"),
        ({"m": [1.0, 1.0], "l": [1, 1], "lc": [0.5, 0.5], "J": [0, 0], "g": -1}, "'g'"),
    ],
)
def test_bad_parameters_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ArmParameters(**kwargs)


def test_from_dict_round_trip_and_errors():
    p = ArmParameters.uniform_rods([1.0, 2.0], [3.0, 4.0])
    assert ArmParameters.from_dict(p.as_dict()) == p
    assert p.lc == (1.5, 2.0) and pytest.approx((0.75, 8 / 3)) == p.J
    with pytest.raises(ValueError, match="missing"):
        ArmParameters.from_dict({"m1": 1.0, "l1": 1.0})


def test_numeric_rejects_wrong_shapes_and_link_counts():
    arm = planar_arm(2)
    p3 = ArmParameters.uniform_rods([1, 1, 1], [1, 1, 1])
    with pytest.raises(ValueError, match="3 links"):
        arm.numeric(p3)
    with pytest.raises(ValueError, match="expected ArmParameters"):
        arm.numeric([{"m1": 1}])
    num = arm.numeric([ArmParameters.uniform_rods([1, 1], [1, 1])] * 3)
    with pytest.raises(ValueError, match="q must have last axis"):
        num.M(np.zeros(3))
    with pytest.raises(ValueError, match="do not broadcast"):
        num.M(np.zeros((4, 2)))
