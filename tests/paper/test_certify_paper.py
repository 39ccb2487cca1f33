"""lagproof.certify on the paper's Example 1: its printed P, gain readings and margins
(the library's own tests: tests/test_certify.py)."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
from flint import fmpq, fmpq_mat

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
    save_certificate,
    split_joint_blocks,
    to_fraction,
)
from lagproof.lmi import lyapunov_matrix, maximise_margin, phi, phi_block_permutation
from paper_repro.checks.graph_facts import lyapunov_counterexample
from paper_repro.checks.theorem1_lmi import example1_margins, example1_readings
from paper_repro.data import EXAMPLE1, H_PRINTED
from paper_repro.examples import example1_gains
from tests.test_certify import _fm

#: Float slack when comparing a proven (exact) lower bound with a float eigenvalue of the
#: same rational matrix (eigvalsh round-off on matrices of norm O(1)).
CERT_ATOL = 1e-12


def _problem(layout="per-joint", form="derived", lyapunov="PH") -> ExactProblem:
    return ExactProblem.from_floats(H_PRINTED, example1_gains(layout), form, lyapunov)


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


def test_lyapunov_forms_counterexample():
    cex = lyapunov_counterexample()
    assert cex["refuted"]
    P = np.array([[float(Fraction(x)) for x in r] for r in cex["P"]])
    assert np.linalg.eigvalsh(P).min() > 0
    assert np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, "HP")).min() > 0
    assert np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, "PH")).min() < 0
    assert Fraction(cex["value"]) < 0


def test_certify_feasible_example1_per_agent_printed():
    # printed Φ with per-agent gains: no Riccati reduction, the barrier route decides
    prob = ExactProblem.from_floats(H_PRINTED, example1_gains("per-agent-alternating"), "printed")
    only_riccati = certify_feasible(prob, routes=("riccati",))
    assert only_riccati.status == "unknown" and only_riccati.certificate is None
    assert only_riccati.attempts == ()
    res = certify_feasible(prob)
    assert res.proven and res.route.startswith("barrier")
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
