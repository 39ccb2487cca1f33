"""Ledger checks for Theorem 2's gain bound (Sect. 3.2, eq. (21)) on Example 2 (Sect. 4).

The printed threshold ``λN(P²)/(ε λ1(Q)) = 0.2846`` under the readings of ``Q``, the
printed ``c1``, ``c2`` against it, and what the bound restricts (it is homogeneous in
``P``).  Every status below is computed: floats compared at the printed number of
digits, exact certificates from :mod:`lagproof.certify`.
"""

from __future__ import annotations

from fractions import Fraction

# private helper of lagproof.certify (exact rational matrices); imported once here
from lagproof.certify import (
    ExactProblem,
    exact_lyapunov,
    fmpq_matrix,
    prove_pd,
    rationalise,
    to_fraction,
)
from lagproof.lmi import minimise_threshold, theorem2_threshold
from lagproof.provenance import isolated, memo
from paper_repro.checks._common import NB_LMI, sig
from paper_repro.data import EXAMPLE2
from paper_repro.examples import example1_gains, example2_H_P
from paper_repro.ledger import Claim, Reading, verdict

__all__ = ["claims"]

T_EX2 = "tests/paper/test_lmi_paper.py::test_example2_threshold_matches_print_and_scales"


@memo
def _printed_threshold():
    """Theorem 2's threshold at Example 2's printed H, P = 0.23 I, ε, c1, c2 (Q = PH + HᵀP)."""
    H, P = example2_H_P()
    E = EXAMPLE2
    return theorem2_threshold(P, H, E["epsilon"], "PH", E["c1"], E["c2"])


def _claim_ex2_c1_threshold() -> Claim:
    H, P = example2_H_P()
    eps, c1, c2 = EXAMPLE2["epsilon"], EXAMPLE2["c1"], EXAMPLE2["c2"]
    target = EXAMPLE2["c1_threshold"]
    rows = []
    for which in ("PH", "HP"):
        for qf, qname in ((1.0, "Q"), (0.5, "(1/2)Q")):
            r = theorem2_threshold(P, H, eps, which, c1, c2, qf)
            ok = round(r.threshold, 4) == target
            rows.append(
                Reading(
                    f"{qname}, Q = {'PH+H^T P' if which == 'PH' else 'HP+PH^T'}",
                    sig(r.threshold),
                    "reproduced" if ok else "not_reproduced",
                )
            )
    main = _printed_threshold()
    return Claim(
        id="ex2-c1-threshold",
        paper_ref="Sect. 4, Example 2 (λN(P²)/(ε λ1(Q)) = 0.2846, P = 0.23 I, ε = 0.98)",
        statement="The Theorem 2 threshold for Example 2 is 0.2846.",
        status=verdict(round(main.threshold, 4) == target),
        paper_value=target,
        reproduced_value=sig(main.threshold),
        readings=rows,
        evidence=(T_EX2, NB_LMI),
        notes=(
            f"λN(P²) = {sig(main.lambda_max_P2)}, λ1(Q) = {sig(main.lambda_min_Q)} with "
            "Q = PH + H^T P = 0.23 (H + H^T) (= HP + PH^T for scalar P). The (1/2)Q "
            "reading doubles the threshold."
        ),
    )


def _claim_ex2_c1_c2_conditions() -> Claim:
    eps, c1, c2 = EXAMPLE2["epsilon"], EXAMPLE2["c1"], EXAMPLE2["c2"]
    main = _printed_threshold()
    return Claim(
        id="ex2-c1-c2-conditions",
        paper_ref="Sect. 4, Example 2 (c1 = 0.73, c2 = 0.56; c2 > ε/2 = 0.49)",
        statement="c1 = 0.73 and c2 = 0.56 satisfy the printed inequalities c1 > 0.2846 and "
        "c2 > ε/2 = 0.49 (whether these are Theorem 2's conditions is "
        "ex2-theorem2-conditions-satisfied).",
        status=verdict(
            bool(main.c1_ok and main.c2_ok and round(eps / 2, 2) == EXAMPLE2["c2_threshold"])
        ),
        paper_value={"c1": c1, "c2": c2, "c2_threshold": EXAMPLE2["c2_threshold"]},
        reproduced_value={
            "c1 > threshold": main.c1_ok,
            "c2 > eps/2": main.c2_ok,
            "eps/2": eps / 2,
        },
        evidence=(T_EX2,),
    )


def _claim_thm2_threshold_exists() -> Claim:
    H, P = example2_H_P()
    s, eps = EXAMPLE2["P_scale"], EXAMPLE2["epsilon"]
    N = len(H)
    main = _printed_threshold()
    with isolated():  # the threshold-minimising P (reported) uses eq. (19)'s PH + HᵀP
        best, best_lmi = minimise_threshold(H, eps, scale=s)
    scaled = theorem2_threshold(P / 10, H, eps).threshold
    # Theorem 2's c1 exists iff the bound is finite for some P > 0, i.e. some P > 0 has
    # Q = PH + H^T P > 0: decided exactly at the paper's P = 0.23 I (could fail if H + H^T
    # were indefinite) and at the threshold-minimising P (rounded to 8 decimals).  The
    # exact problem only supplies H to exact_lyapunov (its gains do not enter Q).
    prob = ExactProblem.from_floats(H, example1_gains(), "derived", "PH")
    P_ex = [[to_fraction(s) if i == j else Fraction(0) for j in range(N)] for i in range(N)]
    paper_P_ok = prove_pd(fmpq_matrix(P_ex), 0, "ldl").proven
    paper_Q_ok = prove_pd(exact_lyapunov(prob, P_ex), 0, "ldl").proven
    B_ex = [list(r) for r in rationalise(best_lmi.P, 8)]
    with isolated():
        best_ok = (
            prove_pd(fmpq_matrix(B_ex), 0, "ldl").proven
            and prove_pd(exact_lyapunov(prob, B_ex), 0, "ldl").proven
        )
    # does the paper's P minimise the bound at its own scale? (float: SDP optimum)
    paper_minimal = main.threshold <= best.threshold * (1 + 1e-6)
    return Claim(
        id="thm2-threshold-exists",
        paper_ref="Theorem 2, eq. (21)",
        statement=(
            "There exists an appropriate c1 > 0 (c1 > λN(P²)/(ε λ1(Q))) for the algorithm to track."
        ),
        status=verdict(paper_P_ok and paper_Q_ok),
        reason="a P > 0 with PH + H^T P > 0 is certified exactly (P = 0.23 I), so the "
        "threshold is finite and some c1 exceeds it",
        paper_value="c1 > λN(P²)/(ε λ1(Q))",
        reproduced_value={
            "P = 0.23 I and PH + H^T P ≻ 0 (exact): finite threshold": bool(
                paper_P_ok and paper_Q_ok
            ),
            "threshold-minimising P ≻ 0, Q ≻ 0 (exact)": bool(best_ok),
            "threshold(P/10) / threshold(P)": sig(scaled / main.threshold, 4),
            "min threshold at λN(P) = 0.23": sig(best.threshold, 4),
            "paper's P minimises the threshold at its scale": bool(paper_minimal),
        },
        evidence=(T_EX2, NB_LMI),
        notes=(
            "Decided: a P > 0 with Q = PH + H^T P > 0 exists (exact LDL^T at P = 0.23 I: "
            f"P {'proven' if paper_P_ok else 'NOT proven'}, Q "
            f"{'proven' if paper_Q_ok else 'NOT proven'}), so the threshold is finite and "
            "an appropriate c1 exists. The bound is homogeneous of degree one in P "
            "(λN((sP)²) = s² λN(P²), λ1(sQ) = s λ1(Q); computed ratio at P/10: "
            f"{sig(scaled / main.threshold, 4)}), so any c1 > 0 (and any c2 > ε/2 with ε "
            "free) satisfies it for P small enough: the condition is no restriction on "
            "c1. At the paper's scale λN(P) = 0.23 the best P (SDP: max λ1(PH + H^T P), "
            f"0 ⪯ P ⪯ 0.23 I, solver {best_lmi.solver}) gives {sig(best.threshold, 4)} "
            f"versus {sig(main.threshold, 4)} for 0.23 I"
            + ("" if paper_minimal else ": the paper's P is not the minimiser")
            + "."
        ),
    )


def _claim_thm2_threshold_restricts() -> Claim:
    """'Exists' is not 'restricts': the bound is homogeneous in P (issue rule)."""
    H, P = example2_H_P()
    eps = EXAMPLE2["epsilon"]
    main = _printed_threshold()
    ratios = {
        f"threshold({s}P)/threshold(P)": sig(
            theorem2_threshold(s * P, H, eps).threshold / main.threshold, 6
        )
        for s in (0.1, 0.01, 10.0)
    }
    homogeneous = all(
        abs(r - s) <= 1e-9 * s for r, s in zip(ratios.values(), (0.1, 0.01, 10.0), strict=True)
    )
    return Claim(
        id="thm2-threshold-restricts",
        paper_ref="Theorem 2, after eq. (21); Example 2",
        statement="Observation (the sentence asserts sufficiency, judged by "
        "thm2-gain-conditions; no sentence says the condition restricts c1): does the "
        "condition c1 > λN(P²)/(ε λ1(Q)) restrict the choice of c1?",
        status=verdict(not homogeneous),
        # not a claim of the paper (the independent audit: the quoted sentence asserts
        # sufficiency); the finding that the bound is vacuous is reported as an observation
        kind="observation",
        paper_value="c1 > λN(P²)/(ε λ1(Q))",
        reproduced_value=ratios,
        evidence=(T_EX2, NB_LMI),
        reason="the bound scales like P (λN((sP)²)/λ1(sQ) = s λN(P²)/λ1(Q)) and P is free, "
        "so every c1 > 0 satisfies it for a smaller P: no restriction",
        notes="Decided by evaluating the threshold at sP for s = 0.1, 0.01, 10 (ratios equal "
        "to s within 1e-9 relative). The same holds for ε (free in the analysis, not in the "
        "law). What remains of the condition is the existence claim thm2-threshold-exists.",
    )


#: One function per claim, in ledger order.
CLAIMS = (
    _claim_ex2_c1_threshold,
    _claim_ex2_c1_c2_conditions,
    _claim_thm2_threshold_exists,
    _claim_thm2_threshold_restricts,
)


def claims() -> list[Claim]:
    """Theorem 2's threshold on Example 2, with computed statuses."""
    return [make() for make in CLAIMS]
