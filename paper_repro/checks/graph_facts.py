"""Ledger checks for the graph of Sect. 2 and Fig. 1: the printed ``H`` (Example 1,
also Example 2) as ``L + B``, its spanning tree and positive stability, and which
Lyapunov form (``HP + PHᵀ`` or ``PH + HᵀP``) the proofs need.

Every status below is computed: exact rational readings of the printed ``H``,
exact certificates/refutations from :mod:`lagproof.certify`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

# private helpers of lagproof.certify (exact rational matrices); imported once here
from lagproof.certify import (
    ExactProblem,
    exact_lyapunov,
    fmpq_matrix,
    prove_pd,
    refute,
    to_fraction,
)
from lagproof.graphs import LeaderGraph, laplacian_matrix
from lagproof.lmi import lyapunov_matrix
from lagproof.provenance import isolated, memo
from paper_repro.checks._common import NB_LMI, sig
from paper_repro.data import H_PRINTED
from paper_repro.examples import example1_gains
from paper_repro.ledger import Claim, verdict

__all__ = [
    "LYAP_SEARCH_TRIES",
    "SECT2_EDGE_OF_A",
    "SECT2_EDGE_RECEIVER",
    "SECT4_ARROW_RECEIVER",
    "claims",
    "lyapunov_counterexample",
]

T_GRAPH = "tests/paper/test_graphs_paper.py::test_printed_H_reconstruction"
T_STABLE = "tests/test_graphs.py::test_H_positive_stable_iff_spanning_tree"
T_FIG1 = "tests/paper/test_graphs_paper.py::test_fig1_edges_read_off_H_independently"
T_LYAP_INCONCLUSIVE = (
    "tests/paper/test_graphs_paper.py::test_sect2_lyapunov_inconclusive_search_is_not_a_refutation"
)
T_LYAP = "tests/paper/test_certify_paper.py::test_lyapunov_forms_counterexample"


#: The two places the paper states the arrow convention, as (sender, receiver) maps.
#: Sect. 2: "the edge (i, j) ... denotes that agent j can obtain information from agent
#: i" and "a_ij > 0 if (j, i) in E"; Sect. 4: "An arrow from node i to node j indicates
#: that agent j can obtain position information from agent i".
def SECT2_EDGE_OF_A(i: int, j: int) -> tuple[int, int]:
    """Sect. 2: ``a_ij > 0`` iff ``(j, i)`` is an edge."""
    return (j, i)


def SECT2_EDGE_RECEIVER(u: int, v: int) -> int:
    """Sect. 2: edge ``(u, v)`` means agent ``v`` obtains information from ``u``."""
    return v


def SECT4_ARROW_RECEIVER(u: int, v: int) -> int:
    """Sect. 4: an arrow ``u -> v`` means agent ``v`` obtains position information from ``u``."""
    return v


def _edges_from_printed_H(H) -> tuple[bool, set[tuple[int, int, Fraction]]]:
    """Independent exact reading of the printed H: is it L + B, and its arrows (j, i, w).

    Row ``i`` of ``L + B`` is the receiving agent (``l_ij = -a_ij``), so an off-diagonal
    ``h_ij < 0`` is an arrow ``j -> i``; the row sum is ``b_i0`` (arrow ``0 -> i``).
    """
    R = [[to_fraction(x) for x in row] for row in np.asarray(H).tolist()]
    N = len(R)
    off = [(i, j) for i in range(N) for j in range(N) if i != j]
    is_LB = all(R[i][j] <= 0 for i, j in off) and all(sum(r) >= 0 for r in R)
    arrows = {(j + 1, i + 1, -R[i][j]) for i, j in off if R[i][j] != 0}
    arrows |= {(0, i + 1, sum(R[i])) for i in range(N) if sum(R[i]) != 0}
    return is_LB, arrows


#: Candidates tried by :func:`lyapunov_counterexample` before giving up (inconclusive).
LYAP_SEARCH_TRIES = 1000


@memo
def lyapunov_counterexample() -> dict:
    """Seeded search for P > 0 with HP + PHᵀ ≻ 0 but PH + HᵀP ⊁ 0 (exact, printed H)."""
    H = H_PRINTED
    prob_hp = ExactProblem.from_floats(H, example1_gains(), "derived", "HP")
    prob_ph = ExactProblem.from_floats(H, example1_gains(), "derived", "PH")
    rng = np.random.default_rng(0)
    for _ in range(LYAP_SEARCH_TRIES):
        v = rng.standard_normal((4, 1))
        P = solve_continuous_lyapunov(H, v @ v.T + 0.01 * np.eye(4))
        Pr = [[Fraction(round(x * 1000), 1000) for x in row] for row in (P + P.T) / 2]
        Pr = [[(Pr[i][j] + Pr[j][i]) / 2 for j in range(4)] for i in range(4)]
        if not prove_pd(fmpq_matrix(Pr), 0, "ldl").proven:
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
                "lam_hp": sig(float(np.linalg.eigvalsh(lyapunov_matrix(Pf, H, "HP")).min())),
                "lam_ph": sig(float(np.linalg.eigvalsh(lyapunov_matrix(Pf, H, "PH")).min())),
            }
    return {
        "refuted": False,
        "P": None,
        "zeta": None,
        "value": None,
        "lam_hp": None,
        "lam_ph": None,
    }


@dataclass(frozen=True)
class _GraphReading:
    """Everything the graph claims compute from the printed H (once per process)."""

    is_LB: bool
    arrows_H: frozenset
    report: object  # GraphReport, or None if H is not L + B with a spanning tree
    edges_ok: bool
    H_ok: bool
    conv_ok: bool
    why: str


@memo
def _graph_reading() -> _GraphReading:
    is_LB, arrows_H = _edges_from_printed_H(H_PRINTED)
    try:
        g = LeaderGraph.from_H(H_PRINTED)
    except ValueError as exc:  # not of the form L + B, or no spanning tree
        g, why = None, str(exc)
    if g is None:
        rep, edges_ok, H_ok, conv_ok = None, False, False, False
    else:
        rep = g.report()
        edges_ok = {(j, i, to_fraction(w)) for j, i, w in g.edges()} == arrows_H
        # H recomputed from the reconstructed weights through the Laplacian definition
        H_ok = bool(np.array_equal(laplacian_matrix(g.adjacency) + np.diag(g.pinning), H_PRINTED))
        # each a_ij > 0 read through Sect. 2's edge definition and Sect. 4's arrow
        # definition must name the same receiver i (the row of L, as lagproof uses)
        conv_ok = all(
            SECT2_EDGE_RECEIVER(*SECT2_EDGE_OF_A(i, j)) == i
            and SECT4_ARROW_RECEIVER(*SECT2_EDGE_OF_A(i, j)) == i
            for i, j in np.argwhere(g.adjacency > 0).tolist()
        )
        why = rep.message
    return _GraphReading(is_LB, frozenset(arrows_H), rep, edges_ok, H_ok, conv_ok, why)


def _claim_fig1_graph_from_h() -> Claim:
    r = _graph_reading()
    rep = r.report
    tree = rep is not None and rep.has_spanning_tree
    arrows = [(j, i) for j, i, _ in sorted(r.arrows_H)]
    return Claim(
        id="fig1-graph-from-h",
        paper_ref="Sect. 4, Example 1, printed H and Fig. 1",
        statement=(
            "The printed H is L + B of a directed graph with non-negative weights whose "
            "leader-augmented graph has a spanning tree rooted at the leader (Fig. 1)."
        ),
        status=verdict(r.is_LB and tree and r.edges_ok and r.H_ok and r.conv_ok),
        paper_value="H = [[1,0,0,0],[0,2,0,-1],[0,-1,1,0],[-1,0,-1,2]]",
        reproduced_value={
            "H is L + B (exact signs)": r.is_LB,
            "arrows_j_to_i": arrows,
            "reconstructed edges = edges read off H exactly": r.edges_ok,
            "L + B of the reconstruction = printed H": r.H_ok,
            "Sect. 2 and Sect. 4 arrow conventions agree": r.conv_ok,
            "spanning tree rooted at the leader": tree,
            "pinned": [] if rep is None else list(rep.pinned),
            "unreachable": None if rep is None else list(rep.unreachable),
        },
        evidence=(T_GRAPH, T_FIG1, NB_LMI),
        notes=(
            "Arrows read off the printed H independently (exact rationals: h_ij < 0 is "
            "j -> i, row sum = b_i0) and compared with LeaderGraph.from_H: "
            f"{arrows}. {r.why}. Sect. 2 (edge (i, j): j obtains from i; a_ij > 0 iff "
            "(j, i) in E) and Sect. 4 (arrow i -> j: j obtains from i) name the same "
            f"receiver for every arrow: {r.conv_ok}. Fig. 1 itself is an image not in the "
            "text, so the drawn arrows are not compared; figures/fig1_topology.png draws "
            "this reconstruction."
        ),
    )


def _claim_sect2_h_positive_stable() -> Claim:
    r = _graph_reading()
    rep = r.report
    return Claim(
        id="sect2-h-positive-stable",
        paper_ref="Sect. 2 (spanning tree => H positive stable), Example 1's H",
        statement="With a spanning tree rooted at the leader, H = L + B is positive stable.",
        # the sentence is general (every graph with a spanning tree); what is computed here is
        # the printed H exactly, and random graphs in the tests: instances, so at best
        # not_reproduced (a counterexample would refute it)
        status=(
            "not_checkable"
            if rep is None
            else "not_reproduced"
            if rep.positive_stable and rep.has_spanning_tree
            else "refuted"
        ),
        scope={
            "kind": "instances",
            "detail": "the printed H (exact); random graphs with a spanning tree in "
            f"{T_STABLE}; no general proof is computed",
        },
        reason=(
            "holds for the printed H (exact) and on random spanning-tree graphs, but the "
            "sentence is about every graph with a spanning tree and no general proof is "
            "computed (the M-matrix argument is not re-proven)"
            if rep is not None and rep.positive_stable and rep.has_spanning_tree
            else ""
        ),
        paper_value="positive stable",
        reproduced_value=(
            None
            if rep is None
            else {
                "eigenvalues": [[sig(z.real), sig(z.imag)] for z in rep.eigenvalues],
                "leading_minors": [str(m) for m in rep.minors],
            }
        ),
        evidence=(T_STABLE, NB_LMI),
        notes=(
            f"Not decided: {r.why}"
            if rep is None
            else (
                f"Decided exactly: H is a Z-matrix with leading principal minors "
                f"{[str(m) for m in rep.minors]} (all positive: {rep.positive_stable}), "
                "i.e. a nonsingular M-matrix iff all are positive; min Re eig = "
                f"{sig(rep.min_real_part)}. The hypothesis test checks 'positive stable "
                "iff spanning tree' on random graphs."
            )
        ),
    )


def _claim_sect2_lyapunov_form() -> Claim:
    H = H_PRINTED
    # Sect. 2: a P > 0 with HP + PH^T = I exists (solve, rationalise, prove exactly)
    P = solve_continuous_lyapunov(H, np.eye(4))
    prob_hp = ExactProblem.from_floats(H, example1_gains(), "derived", "HP")
    Pr = [[Fraction(round(x * 10**6), 10**6) for x in row] for row in (P + P.T) / 2]
    p_ok = prove_pd(fmpq_matrix(Pr), 0, "ldl").proven
    q_ok = prove_pd(exact_lyapunov(prob_hp, Pr), 0, "ldl").proven
    # a P > 0 with HP + PH^T > 0 but PH + H^T P not > 0 (what eq. (19) needs)
    with isolated():  # information about the other form; the sentence is decided on HP
        cex = lyapunov_counterexample()
    solvable = bool(p_ok and q_ok)
    if cex["refuted"]:
        found = (
            "the exact counterexample P > 0 satisfies HP + PH^T > 0 while "
            f"zeta^T (PH + H^T P) zeta = {cex['value']} < 0"
        )
    else:
        # a seeded search that finds nothing proves nothing about the other form
        found = (
            f"the seeded search ({LYAP_SEARCH_TRIES} candidates) found no P > 0 with "
            "HP + PH^T > 0 and PH + H^T P not > 0 (inconclusive)"
        )
    return Claim(
        id="sect2-lyapunov-form",
        paper_ref="Sect. 2 (HP + PH^T = Q > 0) vs eqs. (6), (19), (21)",
        statement="Sect. 2: H positive stable => there is P > 0 with HP + PH^T = Q > 0.",
        # the sentence as printed is an existence statement for every positive stable H:
        # certified for the printed H only (an instance), so at best not_reproduced; an
        # inconclusive exact check is not a refutation
        status="not_reproduced" if solvable else "not_checkable",
        scope={
            "kind": "instances",
            "detail": "the printed H (exact certificate); the general statement (Lyapunov's "
            "theorem for every positive stable H) is not computed",
        },
        paper_value="HP + PH^T = Q > 0",
        reproduced_value={
            "HP+PH^T=I solvable with P>0 (exact)": solvable,
            "counterexample_P": cex["P"],
            "lambda_min(HP+PH^T)": cex["lam_hp"],
            "lambda_min(PH+H^T P)": cex["lam_ph"],
        },
        evidence=(T_LYAP, T_LYAP_INCONCLUSIVE, NB_LMI),
        reason=(
            "true for the printed H (exact certificate of a P > 0 with HP + PH^T > 0), but the "
            "sentence is about every positive stable H and no general proof is computed; the "
            "proofs use the other form PH + H^T P, judged at thm2-eq19-line4"
            if solvable
            else "the exact check of the rounded solution of HP + PH^T = I failed (inconclusive)"
        ),
        notes=(
            "HP + PH^T = I with P > 0 (rounded to 6 decimals, exact LDL^T): "
            f"{'proven' if solvable else 'not proven'}. The proofs use xi^T((PH) ⊗ I)xi = "
            "(1/2) xi^T((PH + H^T P) ⊗ I) xi, i.e. Q = PH + H^T P, a different condition: "
            f"{found}. That use is judged at thm2-eq19-line4 (reproduced after the "
            "correction Q = PH + H^T P); for scalar P (Example 2's 0.23 I) the two coincide."
        ),
    )


def _claim_sect4_graph_directed_tree_pinned() -> Claim:
    r = _graph_reading()
    rep = r.report
    A = None if rep is None else LeaderGraph.from_H(H_PRINTED).adjacency
    directed = A is not None and bool(np.any(A != A.T))
    tree = rep is not None and rep.has_spanning_tree
    pinned = [] if rep is None else list(rep.pinned)
    return Claim(
        id="sect4-graph-directed-tree-pinned",
        paper_ref="Sect. 4 (opening): the examples' topology graph",
        statement="The examples' graph (the printed H) is directed, has a spanning tree rooted "
        "at the leader, and at least one follower receives q0.",
        status=verdict(r.is_LB and directed and tree and bool(pinned)),
        paper_value="directed, spanning tree, at least one follower accesses q0",
        reproduced_value={
            "directed (A not symmetric)": directed,
            "spanning tree rooted at the leader": tree,
            "followers receiving q0 (b_i0 > 0)": pinned,
        },
        evidence=(T_GRAPH, T_FIG1, NB_LMI),
        notes=(
            "Read off the printed H = L + B (fig1-graph-from-h): the adjacency A is not "
            f"symmetric ({directed}), the leader-augmented graph has a spanning tree ({tree}), "
            f"and b_i0 > 0 for followers {pinned} (exact rationals)."
        ),
    )


#: One function per claim, in ledger order.
CLAIMS = (
    _claim_fig1_graph_from_h,
    _claim_sect2_h_positive_stable,
    _claim_sect2_lyapunov_form,
    _claim_sect4_graph_directed_tree_pinned,
)


def claims() -> list[Claim]:
    """The graph facts of Sect. 2 and Fig. 1 (printed H), with computed statuses."""
    return [make() for make in CLAIMS]
