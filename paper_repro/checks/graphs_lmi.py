"""Ledger checks for the graph (Sect. 2, Fig. 1), Theorem 1's Φ (Sect. 3.1, Remark 1,
Example 1) and Theorem 2's gain bound (Sect. 3.2, Example 2).

Every status below is computed: exact certificates/refutations from
:mod:`lagproof.certify`, float comparisons with tolerances derived from the
number of printed digits.
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from lagproof.certify import (
    ExactProblem,
    certify,
    exact_lyapunov,
    exact_phi_blocks,
    exact_phi_full,
    prove_pd,
    refute,
    to_fraction,
)
from lagproof.graphs import LeaderGraph
from lagproof.lmi import (
    Gains,
    lyapunov_matrix,
    maximise_margin,
    minimise_threshold,
    phi,
    phi_remark1,
    theorem2_threshold,
)
from paper_repro.data import EXAMPLE1, EXAMPLE2, H_PRINTED
from paper_repro.ledger import Claim, Reading, verdict

__all__ = ["LAYOUTS", "claims", "example1_gains", "example1_readings", "reading_tolerance"]

NB = "notebooks/02_lmi_feasibility.ipynb"
T_GRAPH = "tests/test_graphs.py::test_printed_H_reconstruction"
T_STABLE = "tests/test_graphs.py::test_H_positive_stable_iff_spanning_tree"
T_FORMS = "tests/test_lmi.py::test_printed_equals_derived_iff_gains_shared"
T_VDOT = "tests/test_lmi.py::test_derived_phi_is_the_vdot2_quadratic_form"
T_SYMPY = "tests/test_lmi.py::test_derived_phi_exact_identity_sympy"
T_REM1 = "tests/test_lmi.py::test_remark1_is_printed_form_with_scalar_gains"
T_READ = "tests/test_certify.py::test_example1_readings_statuses"
T_MARGIN = "tests/test_certify.py::test_example1_best_margin_certified"
T_PRINTED_P = "tests/test_certify.py::test_example1_printed_P_refuted_per_joint"
T_EX2 = "tests/test_lmi.py::test_example2_threshold_matches_print_and_scales"
T_LYAP = "tests/test_certify.py::test_lyapunov_forms_counterexample"

#: How Example 1's ``0.08 (diag(1.4, 0.76) ⊗ I4)`` can be read (diagonal of the 8 × 8 gain
#: matrix, and the stacking it is read in).
LAYOUTS = {
    # joint 1 gain 1.4, joint 2 gain 0.76 for every agent: I_4 ⊗ diag in agent-major,
    # i.e. the printed diag ⊗ I_4 read in joint-major stacking
    "per-joint": ("diag⊗I4", "joint-major"),
    # the printed Kronecker product taken literally in the paper's agent-major stacking:
    # agents 1-2 get 1.4, agents 3-4 get 0.76 (both joints)
    "per-agent-pairs": ("diag⊗I4", "agent-major"),
    # I_4 ⊗ diag (the paper's K1 = diag(K_11..K_14) with K_1i = 0.08 diag(1.4, 0.76))
    # combined with I_2 ⊗ H and I_2 ⊗ P (joint-major) instead of H ⊗ I_2, P ⊗ I_2:
    # mixed Kronecker orders; equivalent to agents 1, 3 getting 1.4 and 2, 4 getting 0.76
    "per-agent-alternating": ("I4⊗diag", "joint-major"),
}


def example1_gains(layout: str = "per-joint") -> Gains:
    """Example 1's gains under one of the :data:`LAYOUTS` readings."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {list(LAYOUTS)}, got {layout!r}")
    kron, stacking = LAYOUTS[layout]
    N = EXAMPLE1["N"]

    def diagonal(spec: tuple) -> np.ndarray:
        scale, v = spec
        v = scale * np.array(v)
        return np.kron(v, np.ones(N)) if kron == "diag⊗I4" else np.kron(np.ones(N), v)

    return Gains.from_stacked_diagonals(
        N,
        EXAMPLE1["n"],
        diagonal(EXAMPLE1["K1"]),
        diagonal(EXAMPLE1["K2"]),
        diagonal(EXAMPLE1["beta"]),
        stacking,
    )


def _sig(x: float, digits: int = 6) -> float:
    return float(f"{x:.{digits}g}")


def reading_tolerance(gains: Gains, H: np.ndarray, b_factor: float = 0.5) -> float:
    """How far λ_min(Φ) may move because P is printed to 4 decimals, plus display rounding.

    ``|ΔP_ij| ≤ 5e-5`` gives ``||ΔP||_2 ≤ N 5e-5``; P enters Φ through
    ``sym(K1 (P⊗I)(H⊗I))`` (either order) and ``b_factor (P⊗I)`` off the diagonal, so
    ``|Δλ_min| ≤ ||ΔP||_2 (||K1||_2 ||H||_2 + b_factor)`` (Weyl).  The printed 0.0061
    itself carries ``±5e-5``.
    """
    N = gains.N
    dP = N * 5e-5
    return 5e-5 + dP * (gains.K1.max() * np.linalg.norm(H, 2) + b_factor)


SYMMETRISATIONS = ("as-printed", "B-not-halved", "unsymmetrised-eig")


def _variant_exact(problem: ExactProblem, P, variant: str):
    """Exact Φ for a symmetric variant (off-diagonal blocks doubled for B-not-halved)."""
    F = exact_phi_full(problem, P)
    if variant == "as-printed":
        return F
    from flint import fmpq_mat

    rows = F.tolist()
    m = len(rows) // 2
    return fmpq_mat(
        [
            [x * 2 if (i < m) != (j < m) else x for j, x in enumerate(row)]
            for i, row in enumerate(rows)
        ]
    )


def _unsym_phi(P, H, gains: Gains, form: str) -> np.ndarray:
    """[[A, B/2], [Bᵀ/2, D]] without symmetrising A and D (a plausible MATLAB slip)."""
    N, n = gains.N, gains.n
    In = np.eye(n)
    F = phi(P, H, gains, form)  # its off-diagonal blocks are B/2 and B^T/2
    Hn, Pn = np.kron(H, In), np.kron(P, In)
    K1, K2, b = gains.matrix("K1"), gains.matrix("K2"), gains.matrix("beta")
    S = K1 + K2
    first = Pn @ K1 @ Hn if form == "derived" else K1 @ np.kron(P @ H, In)
    A = first + Hn.T @ K2 @ S @ Hn @ K1 @ Hn + Hn.T @ K2 @ b @ K2 @ Hn
    D = b - S @ Hn
    m = N * n
    return np.block([[A, F[:m, m:]], [F[m:, :m], D]])


@cache
def example1_readings() -> tuple[Reading, ...]:
    """λ_min(Φ) at the printed P under every reading, each certified or refuted exactly."""
    P_exact = [[to_fraction(x) for x in row] for row in EXAMPLE1["P"]]
    P = EXAMPLE1["P"]
    target = EXAMPLE1["lambda_min_Phi"]
    out = []
    for layout in LAYOUTS:
        gains = example1_gains(layout)
        for hname, H in (("H", H_PRINTED), ("H^T", H_PRINTED.T)):
            for form in ("printed", "derived"):
                prob = ExactProblem.from_floats(H, gains, form, lyapunov=None)
                for sym in SYMMETRISATIONS:
                    name = f"{layout} | {hname} | Phi {form} | {sym}"
                    if sym == "unsymmetrised-eig":
                        lam = float(np.linalg.eigvals(_unsym_phi(P, H, gains, form)).real.min())
                        tol = reading_tolerance(gains, H)
                        match = abs(lam - target) <= tol
                        value = {"lambda_min": _sig(lam), "printed_P": "n/a (not symmetric)"}
                        out.append(
                            Reading(
                                name,
                                value,
                                verdict(match, partial=False) if match else "not_reproduced",
                            )
                        )
                        continue
                    M = _variant_exact(prob, P_exact, sym)
                    proof = prove_pd(M, 0, "ldl")
                    if proof.proven:
                        lam_f = _lam_exact_float(M)
                        fate = "certified"
                    else:
                        ref = refute(M)
                        lam_f = _lam_exact_float(M)
                        fate = f"refuted (zeta^T Phi zeta = {_sig(float(ref.value), 4)})"
                    tol = reading_tolerance(gains, H, 1.0 if sym == "B-not-halved" else 0.5)
                    match = abs(lam_f - target) <= tol
                    if not proof.proven:
                        status = "refuted"
                    elif match:
                        status = "reproduced"
                    else:
                        status = "partially_reproduced"
                    out.append(
                        Reading(name, {"lambda_min": _sig(lam_f), "printed_P": fate}, status)
                    )
    # one joint at a time (n = 1 with that joint's gains): Φ's diagonal blocks
    gains = example1_gains("per-joint")
    prob = ExactProblem.from_floats(H_PRINTED, gains, "derived", lyapunov=None)
    for j, M in enumerate(exact_phi_blocks(prob, P_exact)):
        lam_f = _lam_exact_float(M)
        ok = prove_pd(M, 0, "ldl").proven
        fate = (
            "certified" if ok else f"refuted (zeta^T Phi zeta = {_sig(float(refute(M).value), 4)})"
        )
        match = abs(lam_f - target) <= reading_tolerance(gains, H_PRINTED)
        status = "refuted" if not ok else ("reproduced" if match else "partially_reproduced")
        out.append(
            Reading(
                f"per-joint | H | joint {j + 1} block only (n = 1)",
                {"lambda_min": _sig(lam_f), "printed_P": fate},
                status,
            )
        )
    return tuple(out)


def _lam_exact_float(M) -> float:
    from lagproof.certify import _to_float_array

    return float(np.linalg.eigvalsh(_to_float_array(M)).min())


@cache
def example1_margins() -> dict[str, dict]:
    """Best margin per layout (joint normalisation, with PH + HᵀP ≻ 0), certified exactly."""
    out = {}
    for layout in LAYOUTS:
        gains = example1_gains(layout)
        res = maximise_margin(H_PRINTED, gains, form="derived", lyapunov="PH")
        prob = ExactProblem.from_floats(H_PRINTED, gains, "derived", "PH")
        cert = certify(prob, res.P, decimals=8)
        out[layout] = {
            "t_solver": res.t,
            "solver": res.solver,
            "proven": cert.proven,
            "margin_lower_bound": (
                float(cert.certificate.margin_lower_bound) if cert.proven else None
            ),
        }
    return out


def _graph_claims() -> list[Claim]:
    g = LeaderGraph.from_H(H_PRINTED)
    rep = g.report()
    same = bool(np.array_equal(g.H, H_PRINTED))
    arrows = [(j, i) for j, i, _ in g.edges()]
    return [
        Claim(
            id="fig1-graph-from-h",
            paper_ref="Sect. 4, Example 1, printed H and Fig. 1",
            statement=(
                "The printed H is L + B of a directed graph with non-negative weights whose "
                "leader-augmented graph has a spanning tree rooted at the leader (Fig. 1)."
            ),
            status=verdict(same and rep.has_spanning_tree),
            paper_value="H = [[1,0,0,0],[0,2,0,-1],[0,-1,1,0],[-1,0,-1,2]]",
            reproduced_value={
                "arrows_j_to_i": arrows,
                "pinned": list(rep.pinned),
                "unreachable": list(rep.unreachable),
            },
            evidence=(T_GRAPH, NB),
            notes=(
                "Reconstructed with a_ij = -h_ij, b_i0 = row sum: the leader pins agents "
                f"{list(rep.pinned)}; agent 2 receives from 4, agent 3 from 2, agent 4 from 1 "
                "and 3 (arrow j -> i = agent i obtains information from j, consistent with "
                "Sect. 2's definition a_ij > 0 iff (j, i) in E and with the Fig. 1 caption)."
            ),
        ),
        Claim(
            id="sect2-h-positive-stable",
            paper_ref="Sect. 2 (spanning tree => H positive stable), Example 1's H",
            statement="With a spanning tree rooted at the leader, H = L + B is positive stable.",
            status=verdict(rep.positive_stable and rep.has_spanning_tree),
            paper_value="positive stable",
            reproduced_value={
                "eigenvalues": [[_sig(z.real), _sig(z.imag)] for z in rep.eigenvalues],
                "leading_minors": [str(m) for m in rep.minors],
            },
            evidence=(T_STABLE, NB),
            notes=(
                "Decided exactly: H is a Z-matrix with all leading principal minors positive "
                f"({[str(m) for m in rep.minors]}), hence a nonsingular M-matrix; min Re eig = "
                f"{_sig(rep.min_real_part)}. The hypothesis test checks 'positive stable iff "
                "spanning tree' on random graphs."
            ),
        ),
    ]


def _lyapunov_claims() -> list[Claim]:
    H = H_PRINTED
    # Sect. 2: a P > 0 with HP + PH^T = I exists (solve, rationalise, prove exactly)
    P = solve_continuous_lyapunov(H, np.eye(4))
    prob_hp = ExactProblem.from_floats(H, example1_gains(), "derived", "HP")
    Pr = [[Fraction(round(x * 10**6), 10**6) for x in row] for row in (P + P.T) / 2]
    from lagproof.certify import _fmpq_mat

    p_ok = prove_pd(_fmpq_mat(Pr), 0, "ldl").proven
    q_ok = prove_pd(exact_lyapunov(prob_hp, Pr), 0, "ldl").proven
    # a P > 0 with HP + PH^T > 0 but PH + H^T P not > 0 (what eq. (19) needs)
    cex = lyapunov_counterexample()
    return [
        Claim(
            id="sect2-lyapunov-form",
            paper_ref="Sect. 2 (HP + PH^T = Q > 0) vs eqs. (6), (19), (21)",
            statement=(
                "Sect. 2: H positive stable => there is P > 0 with HP + PH^T = Q > 0. The "
                "proofs use xi^T((PH) ⊗ I)xi = (1/2) xi^T((PH + H^T P) ⊗ I) xi, so the "
                "Lyapunov matrix they need is Q = PH + H^T P."
            ),
            status=verdict(p_ok and q_ok and cex["refuted"], corrected=True),
            paper_value="HP + PH^T = Q > 0",
            reproduced_value={
                "HP+PH^T=I solvable with P>0 (exact)": bool(p_ok and q_ok),
                "counterexample_P": cex["P"],
                "lambda_min(HP+PH^T)": cex["lam_hp"],
                "lambda_min(PH+H^T P)": cex["lam_ph"],
            },
            evidence=(T_LYAP, NB),
            notes=(
                "Both Lyapunov inequalities are solvable (H and H^T are positive stable), but "
                "they are different conditions: the exact counterexample P > 0 satisfies "
                "HP + PH^T > 0 while zeta^T (PH + H^T P) zeta = "
                f"{cex['value']} < 0. Correction: state Q = PH + H^T P (equivalently a "
                "Lyapunov equation for H^T). For Example 2's P = 0.23 I the two coincide."
            ),
        )
    ]


@cache
def lyapunov_counterexample() -> dict:
    """Seeded search for P > 0 with HP + PHᵀ ≻ 0 but PH + HᵀP ⊁ 0 (exact, printed H)."""
    from lagproof.certify import _fmpq_mat

    H = H_PRINTED
    prob_hp = ExactProblem.from_floats(H, example1_gains(), "derived", "HP")
    prob_ph = ExactProblem.from_floats(H, example1_gains(), "derived", "PH")
    rng = np.random.default_rng(0)
    for _ in range(1000):
        v = rng.standard_normal((4, 1))
        P = solve_continuous_lyapunov(H, v @ v.T + 0.01 * np.eye(4))
        Pr = [[Fraction(round(x * 1000), 1000) for x in row] for row in (P + P.T) / 2]
        Pr = [[(Pr[i][j] + Pr[j][i]) / 2 for j in range(4)] for i in range(4)]
        if not prove_pd(_fmpq_mat(Pr), 0, "ldl").proven:
            continue
        if not prove_pd(exact_lyapunov(prob_hp, Pr), 0, "ldl").proven:
            continue
        ref = refute(exact_lyapunov(prob_ph, Pr), "Q")
        if ref is not None and ref.value < 0:
            Pf = np.array([[float(x) for x in r] for r in Pr])
            return {
                "refuted": True,
                "P": [[str(x) for x in r] for r in Pr],
                "zeta": [str(x) for x in ref.zeta],
                "value": str(ref.value),
                "lam_hp": _sig(float(np.linalg.eigvalsh(lyapunov_matrix(Pf, H, "HP")).min())),
                "lam_ph": _sig(float(np.linalg.eigvalsh(lyapunov_matrix(Pf, H, "PH")).min())),
            }
    return {
        "refuted": False,
        "P": None,
        "zeta": None,
        "value": None,
        "lam_hp": None,
        "lam_ph": None,
    }


def _phi_claims() -> list[Claim]:
    P = EXAMPLE1["P"]
    shared = example1_gains("per-joint")
    literal = example1_gains("per-agent-pairs")
    d_shared = float(
        np.abs(phi(P, H_PRINTED, shared, "printed") - phi(P, H_PRINTED, shared, "derived")).max()
    )
    d_lit = float(
        np.abs(phi(P, H_PRINTED, literal, "printed") - phi(P, H_PRINTED, literal, "derived")).max()
    )
    m = 2 * EXAMPLE1["N"] * EXAMPLE1["n"] // 2
    Fa, Fb = phi(P, H_PRINTED, literal, "derived"), phi(P, H_PRINTED, literal, "printed")
    bd_same = bool(
        np.allclose(Fa[:m, m:], Fb[:m, m:], atol=1e-14)
        and np.allclose(Fa[m:, m:], Fb[m:, m:], atol=1e-14)
    )
    agree_shared = d_shared < 1e-14
    differ_literal = d_lit > 1e-6
    k, b = 0.3, 2.0
    rem = float(
        np.abs(
            phi_remark1(P, H_PRINTED, k, b, 2)
            - phi(P, H_PRINTED, Gains.shared(4, [k, k], [k, k], [b, b]), "printed")
        ).max()
    )
    return [
        Claim(
            id="thm1-phi-printed-vs-derived",
            paper_ref="Sect. 3.1 (A, B, D, Φ), eqs. (6), (10)",
            statement=(
                "The printed A, B, D give the quadratic form of V̇2 in eq. (10): "
                "V̇2 = -zeta^T Φ zeta - K3 eta^T(eta∘eta∘sgn eta)."
            ),
            status=verdict(agree_shared and differ_literal and bd_same, corrected=True),
            paper_value="A = K1[(PH)⊗I_n] + ...",
            reproduced_value={
                "max|Φ_printed - Φ_derived| (shared per-joint gains)": _sig(d_shared),
                "max|Φ_printed - Φ_derived| (per-agent gains, Example 1 literal)": _sig(d_lit),
                "B and D blocks identical": bd_same,
            },
            evidence=(T_FORMS, T_VDOT, T_SYMPY, NB),
            notes=(
                "Only A's first term is wrong in general: V̇1 (eq. (6)) is "
                "-xi^T (P⊗I) K1 (H⊗I) xi, printed as -xi^T K1((PH)⊗I) xi. They agree iff "
                "K1 commutes with P⊗I (e.g. identical gains across agents, K1 = I_N ⊗ diag(k1), "
                "or diagonal P). B and D are exactly right. Also, with any diagonal gains Φ "
                "splits by a permutation into n blocks of size 2N sharing P."
            ),
        ),
        Claim(
            id="remark1-scalar-phi",
            paper_ref="Remark 1 (scalar gains K1 = K2 = K3 = k, scalar β)",
            statement="Remark 1's A, B, D are Sect. 3.1's with scalar gains.",
            status=verdict(rem < 1e-12),
            paper_value="A = k(PH)⊗I + 2k^3(H^T H^2)⊗I + k^2 β (H^T H)⊗I, ...",
            reproduced_value={"max|Φ_remark1 - Φ_sect3.1|": _sig(rem)},
            evidence=(T_REM1,),
            notes="Scalar gains commute with everything, so Remark 1 is also the derived Φ.",
        ),
    ]


def _example1_claims() -> list[Claim]:
    P = EXAMPLE1["P"]
    target = EXAMPLE1["lambda_min_Phi"]
    readings = example1_readings()
    stated = next(r for r in readings if r.name == "per-agent-pairs | H | Phi printed | as-printed")
    intended = next(r for r in readings if r.name == "per-joint | H | Phi derived | as-printed")
    repro = [r.name for r in readings if r.status == "reproduced"]
    joint1 = next(r for r in readings if r.name.startswith("per-joint | H | joint 1 block"))
    nearest = min(readings, key=lambda r: abs(r.value["lambda_min"] - target))
    # P, HP + PH^T, PH + H^T P for the printed P (exact)
    prob = ExactProblem.from_floats(H_PRINTED, example1_gains(), "derived", "PH")
    Pex = [[to_fraction(x) for x in row] for row in P]
    from lagproof.certify import _fmpq_mat

    p_ok = prove_pd(_fmpq_mat(Pex), 0, "ldl").proven
    qs = {}
    for which in ("HP", "PH"):
        pr = ExactProblem(prob.H, prob.K1, prob.K2, prob.beta, "derived", which)
        qs[which] = (
            prove_pd(exact_lyapunov(pr, Pex), 0, "ldl").proven,
            _sig(float(np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, which)).min())),
        )
    margins = example1_margins()
    all_proven = all(v["proven"] for v in margins.values())
    return [
        Claim(
            id="ex1-lambda-min-phi",
            paper_ref="Sect. 4, Example 1 (λ1(Φ) = 0.0061 with the printed gains and P)",
            statement=(
                "With the printed gains and P, the smallest eigenvalue of Φ is 0.0061 > 0, so "
                "Theorem 1 applies."
            ),
            status=stated.status,
            paper_value=target,
            reproduced_value={
                "stated conventions (agent-major, printed Φ)": stated.value,
                "per-joint gains (derived = printed Φ)": intended.value,
                "readings reproducing 0.0061": repro,
            },
            readings=readings,
            evidence=(T_READ, T_PRINTED_P, NB),
            notes=(
                "Under the paper's stated conventions (ξ agent-major, K1 = 0.08(diag(1.4,0.76)"
                "⊗I4) taken literally, printed Φ) λ_min = "
                f"{stated.value['lambda_min']} ({stated.value['printed_P']}). With per-joint "
                "gains shared by all agents (the physically natural reading, where printed and "
                f"derived Φ coincide) λ_min = {intended.value['lambda_min']}: the printed P "
                f"is {intended.value['printed_P']}. Reading(s) within the rounding tolerance "
                f"of 0.0061: {repro or 'none'}; nearest: {nearest.name} = "
                f"{nearest.value['lambda_min']}. Tolerance = 5e-5 + N·5e-5·(||K1|| ||H|| + "
                f"1/2) = {_sig(reading_tolerance(example1_gains(), H_PRINTED), 3)} (per-joint) "
                "from the 4-digit P. With per-joint gains, the joint-1 block alone gives "
                f"{joint1.value['lambda_min']} (just outside) while the joint-2 block is "
                "negative: checking one joint only would have hidden the failure."
            ),
        ),
        Claim(
            id="ex1-printed-p-lyapunov",
            paper_ref="Sect. 4, Example 1 ('Φ > 0 and Q > 0'), Sect. 2",
            statement="The printed P is positive definite and Q > 0 (both Lyapunov forms).",
            status=verdict(p_ok and qs["HP"][0] and qs["PH"][0]),
            paper_value="P > 0, Q > 0",
            reproduced_value={
                "lambda_min(P)": _sig(float(np.linalg.eigvalsh(P).min())),
                "lambda_min(HP+PH^T)": qs["HP"][1],
                "lambda_min(PH+H^T P)": qs["PH"][1],
            },
            evidence=(T_PRINTED_P, NB),
            notes="All three proven exactly (LDL^T pivots of the printed decimals).",
        ),
        Claim(
            id="ex1-phi-feasible-best-margin",
            paper_ref="Sect. 4, Example 1 ('there exists feasible solution P ... Φ > 0')",
            statement="With the printed gains, Theorem 1's LMI Φ(P) > 0 with P > 0 is feasible.",
            status=verdict(all_proven),
            paper_value="feasible",
            reproduced_value={
                k: {
                    "margin_lower_bound": None
                    if v["margin_lower_bound"] is None
                    else _sig(v["margin_lower_bound"], 4),
                    "certified": v["proven"],
                }
                for k, v in margins.items()
            },
            evidence=(T_MARGIN, NB),
            notes=(
                "Maximum of t with Φ(P) ⪰ tI, P ⪰ tI, PH + H^T P ⪰ tI (Clarabel, derived Φ), "
                "the returned P rounded to 8 decimals and certified exactly (LDL^T pivots "
                "of Φ - t I). Normalisation 'joint': Φ is affine but not homogeneous in P "
                "(the ½η^Tη part of V2 has a fixed weight), so no scale of P is imposed; "
                "P ⪰ I is infeasible for these gains. Feasibility holds under every reading "
                "although the printed P fails under the per-joint reading."
            ),
        ),
    ]


def _example2_claims() -> list[Claim]:
    H = H_PRINTED
    s, eps = EXAMPLE2["P_scale"], EXAMPLE2["epsilon"]
    P = s * np.eye(4)
    c1, c2 = EXAMPLE2["c1"], EXAMPLE2["c2"]
    target = EXAMPLE2["c1_threshold"]
    rows = []
    for which in ("PH", "HP"):
        for qf, qname in ((1.0, "Q"), (0.5, "(1/2)Q")):
            r = theorem2_threshold(P, H, eps, which, c1, c2, qf)
            ok = round(r.threshold, 4) == target
            rows.append(
                Reading(
                    f"{qname}, Q = {'PH+H^T P' if which == 'PH' else 'HP+PH^T'}",
                    _sig(r.threshold),
                    "reproduced" if ok else "not_reproduced",
                )
            )
    main = theorem2_threshold(P, H, eps, "PH", c1, c2)
    best, _ = minimise_threshold(H, eps, scale=s)
    scaled = theorem2_threshold(P / 10, H, eps).threshold
    homog = abs(scaled - main.threshold / 10) < 1e-12
    return [
        Claim(
            id="ex2-c1-threshold",
            paper_ref="Sect. 4, Example 2 (λN(P²)/(ε λ1(Q)) = 0.2846, P = 0.23 I, ε = 0.98)",
            statement="The Theorem 2 threshold for Example 2 is 0.2846.",
            status=verdict(round(main.threshold, 4) == target),
            paper_value=target,
            reproduced_value=_sig(main.threshold),
            readings=rows,
            evidence=(T_EX2, NB),
            notes=(
                f"λN(P²) = {_sig(main.lambda_max_P2)}, λ1(Q) = {_sig(main.lambda_min_Q)} with "
                "Q = PH + H^T P = 0.23 (H + H^T) (= HP + PH^T for scalar P). The (1/2)Q "
                "reading doubles the threshold."
            ),
        ),
        Claim(
            id="ex2-c1-c2-conditions",
            paper_ref="Sect. 4, Example 2 (c1 = 0.73, c2 = 0.56; c2 > ε/2 = 0.49)",
            statement="c1 = 0.73 and c2 = 0.56 satisfy Theorem 2's conditions.",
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
        ),
        Claim(
            id="thm2-threshold-scale",
            paper_ref="Theorem 2, eq. (21)",
            statement=(
                "There exists an appropriate c1 > 0 (c1 > λN(P²)/(ε λ1(Q))) for the algorithm "
                "to track."
            ),
            status=verdict(homog and best.threshold <= main.threshold + 1e-9),
            paper_value="c1 > λN(P²)/(ε λ1(Q))",
            reproduced_value={
                "threshold(P/10) / threshold(P)": _sig(scaled / main.threshold),
                "min threshold at λN(P) = 0.23": _sig(best.threshold, 4),
            },
            evidence=(T_EX2, NB),
            notes=(
                "The bound is homogeneous of degree one in P (λN((sP)²) = s² λN(P²), "
                "λ1(sQ) = s λ1(Q)), so any c1 > 0 (and any c2 > ε/2 with ε free) satisfies "
                "it for P small enough: the condition is no restriction on c1. At the "
                "paper's scale λN(P) = 0.23 the best P (SDP: max λ1(PH + H^T P), 0 ⪯ P ⪯ "
                f"0.23 I) gives {_sig(best.threshold, 4)} instead of 0.2846."
            ),
        ),
    ]


def claims() -> list[Claim]:
    """All graph / LMI claims of the paper with computed statuses."""
    return [
        *_graph_claims(),
        *_lyapunov_claims(),
        *_phi_claims(),
        *_example1_claims(),
        *_example2_claims(),
    ]
