"""Tests for lagproof.certify: exact proofs, refutations and certificates."""

from __future__ import annotations

import dataclasses
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from flint import fmpq, fmpq_mat
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lagproof.certify import (
    Certificate,
    ExactProblem,
    certify,
    certify_feasible,
    check_certificate,
    exact_lyapunov,
    exact_phi_blocks,
    exact_phi_full,
    load_certificate,
    prove_pd,
    rationalise,
    refute,
    save_certificate,
    split_joint_blocks,
    to_fraction,
)
from lagproof.graphs import random_leader_graph
from lagproof.lmi import (
    Gains,
    lyapunov_matrix,
    maximise_margin,
    maximise_margin_barrier,
    phi,
    phi_block_permutation,
)
from lagproof.models import random_scaled_network
from paper_repro.checks.graph_facts import lyapunov_counterexample
from paper_repro.checks.theorem1_lmi import example1_margins, example1_readings
from paper_repro.data import EXAMPLE1, H_PRINTED
from paper_repro.examples import example1_gains

#: Hypothesis settings for every property test here: no deadline and no speed health
#: check (timing depends on machine load, e.g. a benchmark running alongside), fixed
#: examples and no shared example database (concurrent runs must not interact).
HYP = {
    "deadline": None,
    "derandomize": True,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow],
}

#: Float slack when comparing a proven (exact) lower bound with a float eigenvalue of the
#: same rational matrix (eigvalsh round-off on matrices of norm O(1)).
CERT_ATOL = 1e-12


def _fm(rows) -> fmpq_mat:
    return fmpq_mat(
        [[fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in r] for r in rows]
    )


def _problem(layout="per-joint", form="derived", lyapunov="PH") -> ExactProblem:
    return ExactProblem.from_floats(H_PRINTED, example1_gains(layout), form, lyapunov)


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


def test_exact_phi_matches_float_and_blocks():
    prob = _problem("per-agent-pairs", "printed")
    P = [[to_fraction(x) for x in r] for r in EXAMPLE1["P"]]
    F = exact_phi_full(prob, P)
    Ff = np.array([[float(x) for x in r] for r in F.tolist()])
    assert np.allclose(
        Ff, phi(EXAMPLE1["P"], H_PRINTED, example1_gains("per-agent-pairs"), "printed"), atol=1e-13
    )
    # exact permutation similarity with the joint blocks
    S = phi_block_permutation(4, 2)
    idx = S.argmax(axis=1)
    rows = F.tolist()
    blocks = exact_phi_blocks(prob, P)
    for j, B in enumerate(blocks):
        sel = idx[j * 8 : (j + 1) * 8]
        assert [[rows[a][b] for b in sel] for a in sel] == B.tolist()
        other = idx[(1 - j) * 8 : (2 - j) * 8]
        assert all(rows[a][b] == 0 for a in sel for b in other)


def test_example1_printed_P_refuted_per_joint():
    prob = _problem("per-joint", "derived", "PH")
    res = certify(prob, EXAMPLE1["P"])
    assert not res.proven and res.certificate is None
    ref = res.refutations[0]
    assert ref.which.startswith("Phi")
    # independent re-evaluation of ζᵀΦζ on the full agent-major Φ
    F = exact_phi_full(prob, [[to_fraction(x) for x in r] for r in EXAMPLE1["P"]])
    z = fmpq_mat([[fmpq(x.numerator, x.denominator)] for x in ref.zeta])
    value = (z.transpose() * F * z)[0, 0]
    assert value < 0 and to_fraction(value) == ref.value
    # P itself and both Lyapunov matrices are fine
    P = [[to_fraction(x) for x in r] for r in EXAMPLE1["P"]]
    assert prove_pd(_fm(P)).proven
    assert prove_pd(exact_lyapunov(prob, P)).proven


def test_example1_readings_statuses():
    rows = {r.name: r for r in example1_readings()}
    assert rows["per-joint | H | Phi derived | as-printed"].status == "refuted"
    assert rows["per-agent-pairs | H | Phi printed | as-printed"].status == "partially_reproduced"
    repro = [name for name, r in rows.items() if r.status == "reproduced"]
    assert repro == ["per-agent-alternating | H | Phi printed | as-printed"]
    target = EXAMPLE1["lambda_min_Phi"]
    assert abs(rows[repro[0]].value["lambda_min"] - target) < 1e-4
    # printed and derived coincide for per-joint gains, differ for per-agent gains
    pj = [rows[f"per-joint | H | Phi {f} | as-printed"].value for f in ("printed", "derived")]
    assert pj[0] == pj[1]
    pa = [rows[f"per-agent-pairs | H | Phi {f} | as-printed"].value for f in ("printed", "derived")]
    assert pa[0] != pa[1]


def test_example1_best_margin_certified():
    margins = example1_margins()
    assert all(v["proven"] for v in margins.values())
    for v in margins.values():
        # guaranteed: each proven bound lies below the true smallest eigenvalue at the
        # certified (rounded) P -- not below the solver's t, which is min over Φ, P and Q
        assert 0 < v["margin_lower_bound"] <= v["lambda_min_phi"] + CERT_ATOL
        assert 0 < v["P_lower_bound"] <= v["lambda_min_P"] + CERT_ATOL
        assert 0 < v["Q_lower_bound"] <= v["lambda_min_Q"] + CERT_ATOL


def test_certificate_round_trip_and_tamper(tmp_path):
    prob = _problem()
    res = maximise_margin(H_PRINTED, example1_gains(), lyapunov="PH")
    out = certify(prob, res.P, decimals=8)
    assert out.proven
    cert = out.certificate
    assert cert.smallest_pivot > 0 and cert.margin_lower_bound > 0
    assert check_certificate(cert).valid
    path = save_certificate(cert, tmp_path / "c.json")
    again = load_certificate(path)
    assert again == cert and check_certificate(again).valid
    assert "lambda_min(Phi(P)) > margin_lower_bound" in cert.to_json()["claim"]  # ldl: strict
    chk = check_certificate(cert, expected=prob)
    assert chk.valid and chk.pivot_ok is True and chk.problem_ok is True and chk.Q_ok is True
    # a wrong smallest_pivot claim is caught by the exact recomputation
    wrong = dataclasses.replace(cert, smallest_pivot=cert.smallest_pivot * 2)
    chk = check_certificate(wrong)
    assert not chk.valid and chk.pivot_ok is False and "smallest_pivot" in chk.message
    # the same certificate against another problem (other gains) fails
    other = _problem("per-agent-pairs")
    chk = check_certificate(cert, expected=other)
    assert not chk.valid and chk.problem_ok is False and "K1" in chk.message
    # a certificate of the problem without the Lyapunov condition: Q is "not required"
    # (None, never True) and it does not certify the problem that requires it
    no_q = dataclasses.replace(cert, problem=dataclasses.replace(prob, lyapunov=None))
    chk = check_certificate(no_q)
    assert chk.valid and chk.Q_ok is None
    chk = check_certificate(no_q, expected=prob)
    assert not chk.valid and "lyapunov" in chk.message
    # a margin larger than the truth must be rejected
    lam = np.linalg.eigvalsh(phi(np.array(cert.P, dtype=float), H_PRINTED, example1_gains())).min()
    bad = Certificate(
        cert.problem,
        cert.P,
        to_fraction(lam * 1.01),
        None,
        cert.P_lower_bound,
        cert.Q_lower_bound,
        cert.method,
    )
    assert not check_certificate(bad).valid
    # a P that fails
    P_bad = [[to_fraction(x) for x in r] for r in EXAMPLE1["P"]]
    bad2 = Certificate(
        cert.problem,
        tuple(map(tuple, P_bad)),
        Fraction(0),
        None,
        Fraction(1, 2),
        Fraction(1, 2),
        "ldl",
    )
    chk = check_certificate(bad2)
    assert not chk.valid and not chk.phi_ok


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


def test_lyapunov_forms_counterexample():
    cex = lyapunov_counterexample()
    assert cex["refuted"]
    P = np.array([[float(Fraction(x)) for x in r] for r in cex["P"]])
    assert np.linalg.eigvalsh(P).min() > 0
    assert np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, "HP")).min() > 0
    assert np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, "PH")).min() < 0
    assert Fraction(cex["value"]) < 0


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
    H = H_PRINTED.astype(float).copy()
    H[0, 1] = -1e-13
    g = example1_gains()
    prob = ExactProblem.from_floats(H, g)
    assert prob.H[0][1] == -Fraction(1, 10**13)
    K1 = g.K1.copy()
    K1[0, 0] = 1e-13
    tiny = ExactProblem.from_floats(H_PRINTED, Gains(K1, g.K2, g.beta))
    assert tiny.K1[0][0] == Fraction(1, 10**13)


def test_bad_problem_input():
    g = example1_gains()
    with pytest.raises(ValueError, match="K1 must be positive"):
        ExactProblem(H_PRINTED.tolist(), (-g.K1).tolist(), g.K2.tolist(), g.beta.tolist())
    with pytest.raises(ValueError, match="K2 has shape"):
        ExactProblem(H_PRINTED.tolist(), g.K1.tolist(), g.K2[:, :1].tolist(), g.beta.tolist())
    with pytest.raises(ValueError, match="form must be"):
        ExactProblem(H_PRINTED.tolist(), g.K1.tolist(), g.K2.tolist(), g.beta.tolist(), "x")
    with pytest.raises(ValueError, match="P must be exactly symmetric"):
        exact_phi_full(_problem(), [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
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
    return ExactProblem.from_floats(H_PRINTED, g, "derived", "PH")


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


def test_certify_feasible_example1_per_agent_printed():
    # printed Φ with per-agent gains: no Riccati reduction, the barrier route decides
    prob = ExactProblem.from_floats(H_PRINTED, example1_gains("per-agent-alternating"), "printed")
    only_riccati = certify_feasible(prob, routes=("riccati",))
    assert only_riccati.status == "unknown" and only_riccati.certificate is None
    assert only_riccati.attempts == ()
    res = certify_feasible(prob)
    assert res.proven and res.route.startswith("barrier")
    assert check_certificate(res.certificate).valid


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


def test_split_joint_blocks_of_the_full_phi():
    # the Kronecker-built Φ permutes exactly to the joint blocks; one nonzero entry that
    # couples two joints makes the split (and hence the blockwise re-check) fail
    prob = _problem("per-agent-pairs", "printed")
    P = rationalise(np.eye(4) + 0.1 * np.ones((4, 4)), 6)
    F = exact_phi_full(prob, P)
    blocks = split_joint_blocks(F, prob.N, prob.n)
    assert blocks == exact_phi_blocks(prob, P)
    i, j = 0, 1  # agent 1 joint 1 (xi) and agent 1 joint 2 (xi)
    assert F[i, j] == 0
    F[i, j] = F[j, i] = fmpq(1, 10**9)
    assert split_joint_blocks(F, prob.N, prob.n) is None
