"""Tests for lagproof.certify: exact proofs, refutations and certificates.

Example 1's network and per-joint gains come from scenarios/example1.toml (tests/_scenarios.py);
the paper's printed P, gain readings and margins: tests/paper/test_certify_paper.py.
"""

from __future__ import annotations

from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from flint import fmpq, fmpq_mat
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lagproof.certify import (
    ExactProblem,
    certify,
    certify_feasible,
    check_certificate,
    exact_phi_full,
    prove_pd,
    rationalise,
    refute,
    to_fraction,
)
from lagproof.graphs import random_leader_graph
from lagproof.lmi import (
    Gains,
    maximise_margin,
    maximise_margin_barrier,
)
from lagproof.models import random_scaled_network
from tests._scenarios import example_H, problem

#: Hypothesis settings for every property test here: no deadline and no speed health
#: check (timing depends on machine load, e.g. a benchmark running alongside), fixed
#: examples and no shared example database (concurrent runs must not interact).
HYP = {
    "deadline": None,
    "derandomize": True,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow],
}


def _fm(rows) -> fmpq_mat:
    return fmpq_mat(
        [[fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in r] for r in rows]
    )


small_int_matrix = st.integers(1, 5).flatmap(
    lambda n: st.lists(st.integers(-4, 4), min_size=n * n, max_size=n * n).map(
        lambda v: np.array(v).reshape(n, n)
    )
)


@settings(max_examples=60, **HYP)
@given(small_int_matrix, st.sampled_from([0, 1, 3]))
def test_ldl_decision_matches_sympy(X, shift_diag):
    M = X @ X.T - 2 * np.eye(len(X)) + shift_diag * np.eye(len(X))  # sometimes PD
    proof = prove_pd(_fm(M.astype(int).tolist()))
    assert proof.proven == bool(sp.Matrix(M.astype(int)).is_positive_definite)
    if proof.proven:
        # smallest pivot is a lower bound of nothing in general, but it must be positive
        assert proof.smallest_pivot > 0
    else:
        ref = refute(_fm(M.astype(int).tolist()))
        z = sp.Matrix([sp.Rational(x.numerator, x.denominator) for x in ref.zeta])
        value = (z.T * sp.Matrix(M.astype(int)) * z)[0, 0]
        assert value == sp.Rational(ref.value.numerator, ref.value.denominator)
        assert value <= 0 and any(x != 0 for x in ref.zeta)


@settings(max_examples=30, **HYP)
@given(st.integers(0, 10_000), st.integers(2, 12))
def test_residual_bound_is_a_true_lower_bound(seed, n):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, n))
    M = np.round(X @ X.T + 0.05 * np.eye(n), 6)
    R = rationalise(M, 6)
    lam = np.linalg.eigvalsh(M).min()
    shift = Fraction(lam * 0.9).limit_denominator(10**6)
    proof = prove_pd(_fm(R), shift, "residual")
    assert proof.proven
    assert float(proof.lower_bound) <= lam + 1e-12
    assert prove_pd(_fm(R), shift, "ldl").proven  # consistent with the exact pivots


def test_residual_route_certificate():
    H = random_leader_graph(12, 5, p=0.2).H
    gains = Gains.shared(12, [0.1, 0.06], [0.12, 0.1], [2.4, 3.0])
    res = maximise_margin(H, gains, lyapunov="PH")
    prob = ExactProblem.from_floats(H, gains, "derived", "PH")
    out = certify(prob, res.P, decimals=8, method="residual")
    assert out.proven and out.certificate.method == "residual"
    # the residual route proves lambda_min >= bound: the claim and message say ">="
    assert "lambda_min(Phi(P)) >= margin_lower_bound" in out.certificate.to_json()["claim"]
    assert "lambda_min(Phi) >= " in out.message
    assert check_certificate(out.certificate, method="residual").valid
    assert check_certificate(out.certificate, method="ldl").valid


def test_to_fraction_and_rationalise():
    assert to_fraction(0.112) == Fraction(14, 125)  # the short reading round-trips
    # 0.08 * 1.4 is the float 0.11199999999999999, not 0.112: kept as that decimal
    assert to_fraction(0.08 * 1.4) == Fraction("0.11199999999999999") != Fraction(14, 125)
    assert to_fraction("14/125") == Fraction(14, 125)
    assert to_fraction(Decimal("0.123456789012345678901")) == Fraction("0.123456789012345678901")
    assert to_fraction(fmpq(1, 3)) == Fraction(1, 3)
    R = rationalise(np.array([[1.0, 0.123456789], [0.1234567891, 2.0]]), 4)
    assert R[0][1] == R[1][0] == Fraction(1235, 10000)
    for bad in (float("nan"), Decimal("inf"), Decimal("NaN"), None, [1], "heavy", True):
        with pytest.raises(ValueError):
            to_fraction(bad)
    with pytest.raises(ValueError, match="P must be square"):
        rationalise(np.ones((2, 3)))


def test_to_fraction_small_and_long_floats_exact():
    # regression: limit_denominator(10**12) mapped 1e-13 to 0 and rounded long decimals
    assert to_fraction(1e-13) == Fraction(1, 10**13)
    assert to_fraction(-1e-13) == -Fraction(1, 10**13)
    assert to_fraction(0.123456789012345) == Fraction("0.123456789012345")


@settings(max_examples=200, **HYP)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_to_fraction_round_trips_and_keeps_sign(x):
    r = to_fraction(x)
    assert float(r) == x  # never lossy
    assert (r > 0) == (x > 0) and (r < 0) == (x < 0)  # never maps a nonzero value to 0


def test_tiny_H_entry_and_tiny_gain_kept():
    H = example_H()
    H[0, 1] = -1e-13
    g = problem().gains()
    prob = ExactProblem.from_floats(H, g)
    assert prob.H[0][1] == -Fraction(1, 10**13)
    K1 = g.K1.copy()
    K1[0, 0] = 1e-13
    tiny = ExactProblem.from_floats(example_H(), Gains(K1, g.K2, g.beta))
    assert tiny.K1[0][0] == Fraction(1, 10**13)


def test_bad_problem_input():
    g = problem().gains()
    with pytest.raises(ValueError, match="K1 must be positive"):
        ExactProblem(example_H().tolist(), (-g.K1).tolist(), g.K2.tolist(), g.beta.tolist())
    with pytest.raises(ValueError, match="K2 has shape"):
        ExactProblem(example_H().tolist(), g.K1.tolist(), g.K2[:, :1].tolist(), g.beta.tolist())
    with pytest.raises(ValueError, match="form must be"):
        ExactProblem(example_H().tolist(), g.K1.tolist(), g.K2.tolist(), g.beta.tolist(), "x")
    with pytest.raises(ValueError, match="P must be exactly symmetric"):
        exact_phi_full(problem(), [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    with pytest.raises(ValueError, match="shift must be positive"):
        prove_pd(_fm([[1]]), 0, "residual")
    with pytest.raises(ValueError, match="symmetric"):
        prove_pd(_fm([[1, 2], [0, 1]]))


# ------------------------------------------------------------ certify_feasible
def _bench_problem(N: int) -> ExactProblem:
    """The graphs and gains of ``benchmarks/bench_lmi.py`` (small N only in tests)."""
    net = random_scaled_network(N, seed=N)
    return ExactProblem.from_floats(net.H, net.gains, "derived", "PH")


def _infeasible_problem() -> ExactProblem:
    # large K1 + K2 against a small beta: sym(beta - (K1 + K2) H) is indefinite
    g = Gains.shared(4, [2.0, 2.0], [0.1, 0.1], [0.5, 0.5])
    return ExactProblem.from_floats(example_H(), g, "derived", "PH")


@pytest.mark.parametrize("N", [4, 8, 16])
def test_certify_feasible_fast_path_recheckable(N):
    prob = _bench_problem(N)
    res = certify_feasible(prob, recheck=True)
    assert res.status == "proven" and res.proven and res.checked is True
    assert res.route in {a.route for a in res.attempts if a.proven}
    assert check_certificate(res.certificate).valid  # independent of certify's blockwise proof
    assert res.certificate.margin_lower_bound > 0 and res.certificate.P_lower_bound > 0
    assert set(res.seconds) == {"candidates", "barrier", "certify", "check", "total"}
    assert "proven via" in res.message


def test_certify_feasible_each_route_alone():
    prob = _bench_problem(16)
    ric = certify_feasible(prob, routes=("riccati",))
    assert ric.proven and ric.route.startswith("riccati")
    bar = certify_feasible(prob, routes=("barrier",))
    assert bar.proven and bar.route == "barrier(stop)"
    for r in (ric, bar):
        assert check_certificate(r.certificate).valid


def test_certify_feasible_unknown_is_not_a_false_verdict():
    # a feasible problem where the only allowed route is switched off (N > barrier_max_N):
    # the answer must be "unknown", neither a certificate nor "infeasible"
    prob = _bench_problem(8)
    alone = certify_feasible(prob, routes=("barrier",), barrier_max_N=4)
    assert alone.status == "unknown" and not alone.proven
    assert alone.certificate is None and alone.route is None and alone.attempts == ()
    assert alone.refutations == () and "unknown" in alone.message
    full = certify_feasible(prob)
    assert full.proven and check_certificate(full.certificate).valid


def test_certify_feasible_infeasible_refutes_every_P():
    prob = _infeasible_problem()
    res = certify_feasible(prob)
    assert res.status == "infeasible" and res.certificate is None and not res.proven
    assert res.solver_margin is not None and res.solver_margin <= 0
    (ref,) = res.refutations
    assert ref.value < 0 and "for every P" in ref.which
    rng = np.random.default_rng(0)
    for _ in range(3):  # the witness is P-independent: check it exactly at random P
        X = rng.integers(-9, 10, (4, 4))
        P = rationalise(X @ X.T / 7.0, 6)
        assert _quad_exact(exact_phi_full(prob, P), ref.zeta) == ref.value


def _quad_exact(M: fmpq_mat, z) -> Fraction:
    v = _fm([[x] for x in z])
    return to_fraction((v.transpose() * M * v)[0, 0])


@settings(max_examples=12, **HYP)
@given(st.integers(0, 10_000), st.integers(2, 5), st.integers(1, 2))
def test_certify_feasible_never_false(seed, N, n):
    rng = np.random.default_rng(seed)
    H = random_leader_graph(N, seed, p=0.4).H
    gains = Gains(*(np.round(rng.uniform(0.05, 2.5, (N, n)), 3) for _ in range(3)))
    lyap = ("PH", "HP", None)[seed % 3]
    prob = ExactProblem.from_floats(H, gains, "derived", lyap)
    res = certify_feasible(prob)
    ref = maximise_margin_barrier(H, gains, lyapunov=lyap)
    if res.proven:
        assert check_certificate(res.certificate).valid
        assert ref.t > 0
    elif res.status == "infeasible":
        assert ref.t <= 0
        (r,) = res.refutations
        assert _quad_exact(exact_phi_full(prob, rationalise(ref.P, 6)), r.zeta) == r.value < 0
    else:
        assert res.certificate is None


def test_certify_feasible_bad_input():
    prob = _bench_problem(4)
    with pytest.raises(ValueError, match="routes"):
        certify_feasible(prob, routes=("sdp",))
    with pytest.raises(ValueError, match="routes"):
        certify_feasible(prob, routes=())
    with pytest.raises(ValueError, match="decimals"):
        certify_feasible(prob, decimals=0)


def test_certify_feasible_per_agent_gains_via_span():
    base = _bench_problem(8)
    rng = np.random.default_rng(2)
    g = base.gains()
    gains = Gains(*(np.round(x * rng.uniform(0.7, 1.3, x.shape), 4) for x in (g.K1, g.K2, g.beta)))
    prob = ExactProblem.from_floats(base.H_float(), gains, "derived", "PH")
    res = certify_feasible(prob, routes=("riccati",))
    assert res.proven and res.route.startswith("riccati-span")
    assert check_certificate(res.certificate).valid


def test_certificate_record_is_descriptive_and_round_trips():
    """``about`` travels with a certificate, is checked for form, and never for the proof."""
    from dataclasses import replace
    from datetime import datetime

    import lagproof
    from lagproof.certify import CERTIFICATE_ROUTES, Certificate, CertificateAbout

    res = certify_feasible(_bench_problem(3))
    plain = res.certificate
    assert plain.about is None and "about" not in plain.to_json()  # the library writes none
    about = CertificateAbout.now("net\u202e\n", "a/b.toml", "feasibility")
    assert about.scenario == "net\\u202e\\n"  # control and bidi characters escaped
    assert about.lagproof_version == lagproof.__version__
    assert datetime.fromisoformat(about.written).tzinfo is not None
    cert = replace(plain, about=about)
    d = cert.to_json()
    assert d["about"] == about.to_json()
    back = Certificate.from_json(d)
    assert back.about == about and back == plain  # equality is the proof's, not the record's
    assert check_certificate(back).valid
    for route in CERTIFICATE_ROUTES:
        assert CertificateAbout.from_json({**d["about"], "route": route}).route == route
    with pytest.raises(ValueError, match=r"about\.route"):
        CertificateAbout.from_json({**d["about"], "route": "ldl"})
    with pytest.raises(ValueError, match="about must be a JSON object"):
        Certificate.from_json({**d, "about": "example1"})
