"""Ledger checks for the graph (Sect. 2, Fig. 1), Theorem 1's Φ (Sect. 3.1, Remark 1,
Example 1) and Theorem 2's gain bound (Sect. 3.2, Example 2).

Every status below is computed: exact certificates/refutations from
:mod:`lagproof.certify`, float comparisons with tolerances derived from the
number of printed digits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import numpy as np
from flint import fmpq, fmpq_mat
from scipy.linalg import solve_continuous_lyapunov

from lagproof.certify import (
    ExactProblem,
    certify,
    exact_lyapunov,
    exact_phi_blocks,
    exact_phi_full,
    fmpq_diag,
    fmpq_matrix,
    fmpq_to_float,
    kron_eye,
    prove_pd,
    rationalise,
    refute,
    to_fraction,
)
from lagproof.graphs import LeaderGraph, laplacian_matrix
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

__all__ = [
    "LAYOUTS",
    "VDOT_RTOL",
    "FormComparison",
    "VdotCheck",
    "claims",
    "commuting_counterexample",
    "exact_form_comparison",
    "example1_form_comparisons",
    "example1_gains",
    "example1_readings",
    "reading_tolerance",
    "vdot2_closed_loop",
    "vdot2_quadratic_form_check",
]

NB = "notebooks/02_lmi_feasibility.ipynb"
T_GRAPH = "tests/test_graphs.py::test_printed_H_reconstruction"
T_STABLE = "tests/test_graphs.py::test_H_positive_stable_iff_spanning_tree"
T_FORMS = "tests/test_lmi.py::test_printed_equals_derived_iff_symmetric_part_zero"
T_FORMS_EXACT = "tests/test_lmi.py::test_printed_vs_derived_exact_and_commuting_not_necessary"
T_FIG1 = "tests/test_graphs.py::test_fig1_edges_read_off_H_independently"
T_LYAP_INCONCLUSIVE = (
    "tests/test_graphs.py::test_sect2_lyapunov_inconclusive_search_is_not_a_refutation"
)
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
        # the typed product (0.08 * 1.4 = 0.112), rounded to float once, so that
        # lagproof.certify.to_fraction reads it back exactly as 14/125
        v = np.array([float(Fraction(str(scale)) * Fraction(str(x))) for x in v])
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


# ----------------------------------------------- Φ printed vs derived (Sect. 3.1)
#: Relative tolerance for ``V̇2(ζ) = -ζᵀΦζ`` at random ζ: both sides are sums of O(10²)
#: float products of O(1) entries, so agreement to ~1e-14 is expected; 1e-9 leaves room
#: for larger N, n while a wrong form misses by O(1e-3) relative or more.  (The exact
#: identity is checked symbolically in tests/test_lmi.py.)
VDOT_RTOL = 1e-9


def vdot2_closed_loop(P, H, gains: Gains, xi: np.ndarray, r: np.ndarray) -> float:
    """V̇2 of eq. (10) evaluated directly from the closed-loop error dynamics of law (3).

    With ``K3 = 0`` and no disturbance, ``V2 = ½ξᵀ(P⊗I)ξ + ½ηᵀη`` and ``r = ξ̇ +
    K1(H⊗I)ξ``, ``η = K2(H⊗I)ξ + r``, ``ξ̈ = -βη`` (law (3)); so
    ``V̇2 = ξᵀ(P⊗I)ξ̇ + ηᵀη̇`` with ``η̇ = (K1 + K2)(H⊗I)ξ̇ + ξ̈``.  No Kronecker
    commutation is used, so this is an independent route to Φ.

    Parameters
    ----------
    P : (N, N) array
    H : (N, N) array
    gains : Gains
    xi, r : (N n,) arrays
        ζ = [ξ; r], agent-major.
    """
    n = gains.n
    Hn, Pn = np.kron(H, np.eye(n)), np.kron(P, np.eye(n))
    K1, K2, b = gains.matrix("K1"), gains.matrix("K2"), gains.matrix("beta")
    dxi = r - K1 @ Hn @ xi
    eta = K2 @ Hn @ xi + r
    ddxi = -b @ eta
    deta = (K1 + K2) @ Hn @ dxi + ddxi
    return float(xi @ Pn @ dxi + eta @ deta)


@dataclass(frozen=True)
class VdotCheck:
    """Whether ``V̇2(ζ) = -ζᵀΦζ`` at seeded random ζ (eq. (10)).

    Attributes
    ----------
    form : str
        The Φ compared (``"derived"`` or ``"printed"``).
    samples : int
    max_rel_err : float
        ``max |V̇2 + ζᵀΦζ| / max(1, |V̇2|, |ζᵀΦζ|)`` over the samples.
    holds : bool
        ``max_rel_err <= VDOT_RTOL``.
    """

    form: str
    samples: int
    max_rel_err: float
    holds: bool


def vdot2_quadratic_form_check(
    P, H, gains: Gains, form: str = "derived", seed: int = 0, samples: int = 8
) -> VdotCheck:
    """Compare :func:`vdot2_closed_loop` with ``-ζᵀΦζ`` at ``samples`` seeded random ζ."""
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    H = np.asarray(H, dtype=float)
    F = phi(P, H, gains, form)
    m = gains.N * gains.n
    rng = np.random.default_rng(seed)
    err = 0.0
    for _ in range(samples):
        z = rng.standard_normal(2 * m)
        lhs = vdot2_closed_loop(P, H, gains, z[:m], z[m:])
        rhs = -float(z @ F @ z)
        err = max(err, abs(lhs - rhs) / max(1.0, abs(lhs), abs(rhs)))
    return VdotCheck(form, samples, err, err <= VDOT_RTOL)


@dataclass(frozen=True)
class FormComparison:
    """Printed versus derived Φ of Sect. 3.1 for one (P, H, gains), decided exactly.

    Attributes
    ----------
    label : str
    shared_per_joint : bool
        All agents share each joint's gains.
    K1_joint1 : tuple of float
        Joint-1 entry of K1 per agent.
    max_abs_diff : Fraction
        Exact ``max |Φ_printed - Φ_derived|``.
    sym_part_fro : float
        Frobenius norm of ``S = sym((K1(P⊗I) - (P⊗I)K1)(H⊗I))`` (exact sum of squares,
        then one square root).
    commutator_max : Fraction
        Exact ``max |K1(P⊗I) - (P⊗I)K1|``.
    diff_is_sym_part : bool
        ``Φ_printed - Φ_derived == [[S, 0], [0, 0]]`` exactly (so the forms agree iff
        ``S = 0``; commuting is sufficient, not necessary).
    """

    label: str
    shared_per_joint: bool
    K1_joint1: tuple[float, ...]
    max_abs_diff: Fraction
    sym_part_fro: float
    commutator_max: Fraction
    diff_is_sym_part: bool


def _frac_entries(M: fmpq_mat) -> list[Fraction]:
    return [Fraction(int(x.p), int(x.q)) for row in M.tolist() for x in row]


def exact_form_comparison(P, H, gains: Gains, label: str = "") -> FormComparison:
    """Decide exactly where Φ_printed and Φ_derived (Sect. 3.1, eq. (10)) differ.

    The two differ only in A's first term, ``K1((PH)⊗I) = K1(P⊗I)(H⊗I)`` printed versus
    ``(P⊗I)K1(H⊗I)`` from V̇1 (eq. (6)); after symmetrisation the difference is
    ``S = sym((K1(P⊗I) - (P⊗I)K1)(H⊗I))`` in the (ξ, ξ) block.
    """
    pp = ExactProblem.from_floats(H, gains, "printed", lyapunov=None)
    pd = ExactProblem.from_floats(H, gains, "derived", lyapunov=None)
    R = tuple(tuple(to_fraction(x) for x in row) for row in np.asarray(P).tolist())
    D = exact_phi_full(pp, R) - exact_phi_full(pd, R)
    n, m = pp.n, pp.N * pp.n
    K1 = fmpq_diag([x for row in pp.K1 for x in row])
    Pn, Hn = kron_eye(R, n), kron_eye(pp.H, n)
    C = K1 * Pn - Pn * K1
    X = C * Hn
    S = (X + X.transpose()) * fmpq(1, 2)
    Z = fmpq_mat(m, m)
    expected = fmpq_mat(
        [list(a) + list(b) for a, b in zip(S.tolist(), Z.tolist(), strict=True)]
        + [[fmpq(0)] * (2 * m) for _ in range(m)]
    )
    s_entries = _frac_entries(S)
    return FormComparison(
        label=label,
        shared_per_joint=bool(gains.shared_per_joint),
        K1_joint1=tuple(float(x) for x in gains.K1[:, 0]),
        max_abs_diff=max(abs(x) for x in _frac_entries(D)),
        sym_part_fro=math.sqrt(float(sum(x * x for x in s_entries))),
        commutator_max=max(abs(x) for x in _frac_entries(C)),
        diff_is_sym_part=bool(expected == D),
    )


@cache
def example1_form_comparisons() -> tuple[FormComparison, ...]:
    """:func:`exact_form_comparison` at Example 1's printed P and H for every gain layout."""
    return tuple(
        exact_form_comparison(EXAMPLE1["P"], H_PRINTED, example1_gains(k), k) for k in LAYOUTS
    )


@cache
def commuting_counterexample() -> FormComparison:
    """``H = I``, per-agent K1, non-diagonal P: K1 does not commute with P⊗I, yet Φs agree.

    With ``H = I`` the difference ``K1(P⊗I) - (P⊗I)K1`` is antisymmetric (K1 diagonal,
    P symmetric), so its symmetric part vanishes: commuting is not necessary.
    """
    N, n = 3, 2
    gains = Gains(
        np.array([[1.0, 0.5], [2.0, 0.25], [3.0, 1.5]]),
        np.full((N, n), 0.5),
        np.full((N, n), 2.0),
    )
    P = np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 1.0], [0.0, 1.0, 2.0]])
    return exact_form_comparison(P, np.eye(N), gains, "H = I, per-agent K1, tridiagonal P")


SYMMETRISATIONS = ("as-printed", "B-not-halved", "unsymmetrised-eig")


def _variant_exact(problem: ExactProblem, P, variant: str):
    """Exact Φ for a symmetric variant (off-diagonal blocks doubled for B-not-halved)."""
    F = exact_phi_full(problem, P)
    if variant == "as-printed":
        return F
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
    return float(np.linalg.eigvalsh(fmpq_to_float(M)).min())


@cache
def example1_margins() -> dict[str, dict]:
    """Best margin per layout (joint normalisation, with PH + HᵀP ≻ 0), certified exactly."""
    out = {}
    for layout in LAYOUTS:
        gains = example1_gains(layout)
        res = maximise_margin(H_PRINTED, gains, form="derived", lyapunov="PH")
        prob = ExactProblem.from_floats(H_PRINTED, gains, "derived", "PH")
        cert = certify(prob, res.P, decimals=8)
        c = cert.certificate if cert.proven else None
        Pr = None if c is None else np.array([[float(x) for x in r] for r in c.P])
        out[layout] = {
            "t_solver": res.t,
            "solver": res.solver,
            "fallback": res.fallback,
            "proven": cert.proven,
            "margin_lower_bound": None if c is None else float(c.margin_lower_bound),
            "P_lower_bound": None if c is None else float(c.P_lower_bound),
            "Q_lower_bound": None if c is None else float(c.Q_lower_bound),
            # float spectra at the certified (rounded, rational) P: what the bounds bound
            "lambda_min_phi": None
            if Pr is None
            else float(np.linalg.eigvalsh(phi(Pr, H_PRINTED, gains, "derived")).min()),
            "lambda_min_P": None if Pr is None else float(np.linalg.eigvalsh(Pr).min()),
            "lambda_min_Q": None
            if Pr is None
            else float(np.linalg.eigvalsh(lyapunov_matrix(Pr, H_PRINTED, "PH")).min()),
        }
    return out


@cache
def example1_unit_normalisation() -> dict:
    """Margin LMI with ``P ⪰ I`` (per-joint gains): float solver evidence that it fails."""
    res = maximise_margin(
        H_PRINTED, example1_gains("per-joint"), form="derived", lyapunov="PH", normalisation="unit"
    )
    return {"status": res.status, "feasible": res.feasible, "t": res.t, "solver": res.solver}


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


def _graph_claims() -> list[Claim]:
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
    tree = rep is not None and rep.has_spanning_tree
    arrows = [(j, i) for j, i, _ in sorted(arrows_H)]
    return [
        Claim(
            id="fig1-graph-from-h",
            paper_ref="Sect. 4, Example 1, printed H and Fig. 1",
            statement=(
                "The printed H is L + B of a directed graph with non-negative weights whose "
                "leader-augmented graph has a spanning tree rooted at the leader (Fig. 1)."
            ),
            status=verdict(is_LB and tree and edges_ok and H_ok and conv_ok),
            paper_value="H = [[1,0,0,0],[0,2,0,-1],[0,-1,1,0],[-1,0,-1,2]]",
            reproduced_value={
                "H is L + B (exact signs)": is_LB,
                "arrows_j_to_i": arrows,
                "reconstructed edges = edges read off H exactly": edges_ok,
                "L + B of the reconstruction = printed H": H_ok,
                "Sect. 2 and Sect. 4 arrow conventions agree": conv_ok,
                "spanning tree rooted at the leader": tree,
                "pinned": [] if rep is None else list(rep.pinned),
                "unreachable": None if rep is None else list(rep.unreachable),
            },
            evidence=(T_GRAPH, T_FIG1, NB),
            notes=(
                "Arrows read off the printed H independently (exact rationals: h_ij < 0 is "
                "j -> i, row sum = b_i0) and compared with LeaderGraph.from_H: "
                f"{arrows}. {why}. Sect. 2 (edge (i, j): j obtains from i; a_ij > 0 iff "
                "(j, i) in E) and Sect. 4 (arrow i -> j: j obtains from i) name the same "
                f"receiver for every arrow: {conv_ok}. Fig. 1 itself is an image not in the "
                "text, so the drawn arrows are not compared; figures/fig1_topology.png draws "
                "this reconstruction."
            ),
        ),
        Claim(
            id="sect2-h-positive-stable",
            paper_ref="Sect. 2 (spanning tree => H positive stable), Example 1's H",
            statement="With a spanning tree rooted at the leader, H = L + B is positive stable.",
            status=(
                "not_checkable"
                if rep is None
                else verdict(rep.positive_stable and rep.has_spanning_tree)
            ),
            paper_value="positive stable",
            reproduced_value=(
                None
                if rep is None
                else {
                    "eigenvalues": [[_sig(z.real), _sig(z.imag)] for z in rep.eigenvalues],
                    "leading_minors": [str(m) for m in rep.minors],
                }
            ),
            evidence=(T_STABLE, NB),
            notes=(
                f"Not decided: {why}"
                if rep is None
                else (
                    f"Decided exactly: H is a Z-matrix with leading principal minors "
                    f"{[str(m) for m in rep.minors]} (all positive: {rep.positive_stable}), "
                    "i.e. a nonsingular M-matrix iff all are positive; min Re eig = "
                    f"{_sig(rep.min_real_part)}. The hypothesis test checks 'positive stable "
                    "iff spanning tree' on random graphs."
                )
            ),
        ),
    ]


def _lyapunov_claims() -> list[Claim]:
    H = H_PRINTED
    # Sect. 2: a P > 0 with HP + PH^T = I exists (solve, rationalise, prove exactly)
    P = solve_continuous_lyapunov(H, np.eye(4))
    prob_hp = ExactProblem.from_floats(H, example1_gains(), "derived", "HP")
    Pr = [[Fraction(round(x * 10**6), 10**6) for x in row] for row in (P + P.T) / 2]
    p_ok = prove_pd(fmpq_matrix(Pr), 0, "ldl").proven
    q_ok = prove_pd(exact_lyapunov(prob_hp, Pr), 0, "ldl").proven
    # a P > 0 with HP + PH^T > 0 but PH + H^T P not > 0 (what eq. (19) needs)
    cex = lyapunov_counterexample()
    solvable = bool(p_ok and q_ok)
    if not solvable:
        # the rounded Lyapunov solution failed its exact check: inconclusive, not a refutation
        status = "not_checkable"
        found = "the exact check of the rounded solution of HP + PH^T = I failed (inconclusive)"
    elif not cex["refuted"]:
        # a seeded search that finds nothing proves nothing about the other form
        status = "partially_reproduced"
        found = (
            f"the seeded search ({LYAP_SEARCH_TRIES} candidates) found no P > 0 with "
            "HP + PH^T > 0 and PH + H^T P not > 0: inconclusive, the two forms were not "
            "shown to differ"
        )
    else:
        status = verdict(True, corrected=True)
        found = (
            "the exact counterexample P > 0 satisfies HP + PH^T > 0 while "
            f"zeta^T (PH + H^T P) zeta = {cex['value']} < 0"
        )
    return [
        Claim(
            id="sect2-lyapunov-form",
            paper_ref="Sect. 2 (HP + PH^T = Q > 0) vs eqs. (6), (19), (21)",
            statement=(
                "Sect. 2: H positive stable => there is P > 0 with HP + PH^T = Q > 0. The "
                "proofs use xi^T((PH) ⊗ I)xi = (1/2) xi^T((PH + H^T P) ⊗ I) xi, so the "
                "Lyapunov matrix they need is Q = PH + H^T P."
            ),
            status=status,
            paper_value="HP + PH^T = Q > 0",
            reproduced_value={
                "HP+PH^T=I solvable with P>0 (exact)": solvable,
                "counterexample_P": cex["P"],
                "lambda_min(HP+PH^T)": cex["lam_hp"],
                "lambda_min(PH+H^T P)": cex["lam_ph"],
            },
            evidence=(T_LYAP, T_LYAP_INCONCLUSIVE, NB),
            notes=(
                "HP + PH^T = I with P > 0 (rounded to 6 decimals, exact LDL^T): "
                f"{'proven' if solvable else 'not proven'}. Whether it is the condition the "
                f"proofs need: {found}. Correction: state Q = PH + H^T P (equivalently a "
                "Lyapunov equation for H^T). For scalar P (Example 2's 0.23 I) the two "
                "coincide."
            ),
        )
    ]


#: Candidates tried by :func:`lyapunov_counterexample` before giving up (inconclusive).
LYAP_SEARCH_TRIES = 1000


@cache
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
    comps = {c.label: c for c in example1_form_comparisons()}
    cex = commuting_counterexample()
    # Φ_printed - Φ_derived is exactly [[S, 0], [0, 0]] in every case, so "Φs agree" is
    # decided by S = 0; the counterexample shows S = 0 without K1 commuting with P⊗I
    diff_is_S = all(c.diff_is_sym_part for c in (*comps.values(), cex))
    cex_shows = cex.commutator_max > 0 and cex.max_abs_diff == 0
    agree_shared = comps["per-joint"].max_abs_diff == 0
    differ_literal = comps["per-agent-pairs"].max_abs_diff > 0
    # which Φ is V̇2's quadratic form (eq. (10)), from the closed-loop dynamics of law (3)
    vdot = {
        (k, form): vdot2_quadratic_form_check(P, H_PRINTED, example1_gains(k), form)
        for k in LAYOUTS
        for form in ("derived", "printed")
    }
    derived_is_vdot = all(v.holds for (_, f), v in vdot.items() if f == "derived")
    printed_fails = [k for (k, f), v in vdot.items() if f == "printed" and not v.holds]
    k, b = 0.3, 2.0
    rem = float(
        np.abs(
            phi_remark1(P, H_PRINTED, k, b, 2)
            - phi(P, H_PRINTED, Gains.shared(4, [k, k], [k, k], [b, b]), "printed")
        ).max()
    )
    comm = ", ".join(
        f"{c.label}: ||S||_F = {_sig(c.sym_part_fro, 4)}, max|Δ| = {_sig(float(c.max_abs_diff), 4)}"
        for c in comps.values()
    )
    return [
        Claim(
            id="thm1-phi-printed-vs-derived",
            paper_ref="Sect. 3.1 (A, B, D, Φ), eqs. (6), (10)",
            statement=(
                "The printed A, B, D give the quadratic form of V̇2 in eq. (10): "
                "V̇2 = -zeta^T Φ zeta - K3 eta^T(eta∘eta∘sgn eta)."
            ),
            status=verdict(
                derived_is_vdot and diff_is_S and cex_shows and agree_shared and differ_literal,
                corrected=True,
            ),
            paper_value="A = K1[(PH)⊗I_n] + ...",
            reproduced_value={
                "V̇2 = -ζᵀΦ_derived ζ at 8 seeded ζ, every layout": derived_is_vdot,
                "layouts where V̇2 != -ζᵀΦ_printed ζ": printed_fails,
                "exact max|Φ_printed - Φ_derived| per layout": {
                    c.label: str(c.max_abs_diff) for c in comps.values()
                },
                "||S||_F per layout": {c.label: _sig(c.sym_part_fro, 6) for c in comps.values()},
                "Φ_printed - Φ_derived = [[S, 0], [0, 0]] exactly": diff_is_S,
                "counterexample (H = I): max|[K1, P⊗I]|, max|Δ|": [
                    str(cex.commutator_max),
                    str(cex.max_abs_diff),
                ],
            },
            evidence=(T_FORMS, T_FORMS_EXACT, T_VDOT, T_SYMPY, NB),
            notes=(
                "V̇2 evaluated from the closed-loop error dynamics of law (3) (K3 = 0, f = 0) "
                "at 8 seeded random ζ agrees with -ζᵀΦζ for the derived Φ under every layout "
                f"(relative tolerance {VDOT_RTOL:g}: {derived_is_vdot}); the printed Φ misses "
                f"it for {printed_fails or 'no layout'}. Only A's first term differs: V̇1 "
                "(eq. (6)) gives (P⊗I)K1(H⊗I), printed K1((PH)⊗I). Exactly, "
                "Φ_printed - Φ_derived = [[S, 0], [0, 0]] with S = sym((K1(P⊗I) - (P⊗I)K1)"
                f"(H⊗I)) ({diff_is_S}), so the forms agree iff S = 0. Commuting K1 with P⊗I "
                "(shared per-joint gains, or diagonal P) is sufficient, not necessary: for "
                f"{cex.label} the commutator has max entry {cex.commutator_max} but "
                f"max|Δ| = {cex.max_abs_diff}. Example 1 at the printed P: {comm}. B and D "
                "are exactly right. With any diagonal gains Φ splits by a permutation into n "
                "blocks of size 2N sharing P."
            ),
        ),
        Claim(
            id="remark1-scalar-phi",
            paper_ref="Remark 1 (scalar gains K1 = K2 = K3 = k, scalar β)",
            statement="Remark 1's A, B, D are Sect. 3.1's with scalar gains.",
            status=verdict(rem < 1e-12),
            paper_value="A = k(PH)⊗I + 2k^3(H^T H^2)⊗I + k^2 β (H^T H)⊗I, ...",
            reproduced_value={"max|Φ_remark1 - Φ_sect3.1| < 1e-12": rem < 1e-12},
            evidence=(T_REM1,),
            notes=(
                "Float comparison at Example 1's P with k = 0.3, β = 2 (round-off only). "
                "Scalar gains commute with everything, so Remark 1 is also the derived Φ."
            ),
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
    joint2 = next(r for r in readings if r.name.startswith("per-joint | H | joint 2 block"))
    tol_joint = reading_tolerance(example1_gains("per-joint"), H_PRINTED)
    j1_dist = abs(joint1.value["lambda_min"] - target)
    nearest = min(readings, key=lambda r: abs(r.value["lambda_min"] - target))
    # P, HP + PH^T, PH + H^T P for the printed P (exact)
    prob = ExactProblem.from_floats(H_PRINTED, example1_gains(), "derived", "PH")
    Pex = [[to_fraction(x) for x in row] for row in P]
    p_ok = prove_pd(fmpq_matrix(Pex), 0, "ldl").proven
    qs = {}
    for which in ("HP", "PH"):
        pr = ExactProblem(prob.H, prob.K1, prob.K2, prob.beta, "derived", which)
        qs[which] = (
            prove_pd(exact_lyapunov(pr, Pex), 0, "ldl").proven,
            _sig(float(np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, which)).min())),
        )
    margins = example1_margins()
    all_proven = all(v["proven"] for v in margins.values())
    solvers = sorted(
        {v["solver"] + (f" ({v['fallback']})" if v["fallback"] else "") for v in margins.values()}
    )
    unit = example1_unit_normalisation()
    unit_text = (
        f"with P ⪰ I instead, the solver ({unit['solver']}, status {unit['status']}) reports "
        f"max t = {_sig(unit['t'], 3) if unit['t'] is not None else None}, i.e. "
        + ("feasible" if unit["feasible"] else "no P ⪰ I with Φ(P) ≻ 0")
        + " (float solver evidence only, not an exact infeasibility proof)"
    )
    lyap_text = "; ".join(
        f"{name} ≻ 0 {'proven' if ok else 'NOT proven'}"
        for name, ok in (("P", p_ok), ("HP + PH^T", qs["HP"][0]), ("PH + H^T P", qs["PH"][0]))
    )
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
                f"{joint1.value['lambda_min']} ({joint1.value['printed_P']}; "
                f"|λ - 0.0061| = {_sig(j1_dist, 3)} "
                f"{'<=' if j1_dist <= tol_joint else '>'} tolerance "
                f"{_sig(tol_joint, 3)}) while the joint-2 block gives "
                f"{joint2.value['lambda_min']} ({joint2.value['printed_P']}); the full Φ is "
                "decided by the worse block."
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
            notes=f"Exact LDL^T pivots of the printed decimals: {lyap_text}.",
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
                "Maximum of t with Φ(P) ⪰ tI, P ⪰ tI, PH + H^T P ⪰ tI (derived Φ; solver: "
                f"{', '.join(solvers)}), the returned P rounded to 8 decimals and certified "
                "exactly (LDL^T pivots of Φ - t I); certified under "
                f"{[k for k, v in margins.items() if v['proven']]}, not under "
                f"{[k for k, v in margins.items() if not v['proven']] or 'none'}. "
                "Normalisation 'joint': Φ is affine but not homogeneous in P (the ½η^Tη part "
                f"of V2 has a fixed weight), so no scale of P is imposed; {unit_text}. "
                "Margins rounded to 4 significant digits (solver accuracy)."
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
    best, best_lmi = minimise_threshold(H, eps, scale=s)
    scaled = theorem2_threshold(P / 10, H, eps).threshold
    # Theorem 2's c1 exists iff the bound is finite for some P > 0, i.e. some P > 0 has
    # Q = PH + H^T P > 0: decided exactly at the paper's P = 0.23 I (could fail if H + H^T
    # were indefinite) and at the threshold-minimising P (rounded to 8 decimals)
    prob = ExactProblem.from_floats(H, example1_gains(), "derived", "PH")
    P_ex = [[to_fraction(s) if i == j else Fraction(0) for j in range(4)] for i in range(4)]
    paper_P_ok = prove_pd(fmpq_matrix(P_ex), 0, "ldl").proven
    paper_Q_ok = prove_pd(exact_lyapunov(prob, P_ex), 0, "ldl").proven
    B_ex = [list(r) for r in rationalise(best_lmi.P, 8)]
    best_ok = (
        prove_pd(fmpq_matrix(B_ex), 0, "ldl").proven
        and prove_pd(exact_lyapunov(prob, B_ex), 0, "ldl").proven
    )
    # does the paper's P minimise the bound at its own scale? (float: SDP optimum)
    paper_minimal = main.threshold <= best.threshold * (1 + 1e-6)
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
            status=verdict(paper_P_ok and paper_Q_ok),
            paper_value="c1 > λN(P²)/(ε λ1(Q))",
            reproduced_value={
                "P = 0.23 I and PH + H^T P ≻ 0 (exact): finite threshold": bool(
                    paper_P_ok and paper_Q_ok
                ),
                "threshold-minimising P ≻ 0, Q ≻ 0 (exact)": bool(best_ok),
                "threshold(P/10) / threshold(P)": _sig(scaled / main.threshold, 4),
                "min threshold at λN(P) = 0.23": _sig(best.threshold, 4),
                "paper's P minimises the threshold at its scale": bool(paper_minimal),
            },
            evidence=(T_EX2, NB),
            notes=(
                "Decided: a P > 0 with Q = PH + H^T P > 0 exists (exact LDL^T at P = 0.23 I: "
                f"P {'proven' if paper_P_ok else 'NOT proven'}, Q "
                f"{'proven' if paper_Q_ok else 'NOT proven'}), so the threshold is finite and "
                "an appropriate c1 exists. The bound is homogeneous of degree one in P "
                "(λN((sP)²) = s² λN(P²), λ1(sQ) = s λ1(Q); computed ratio at P/10: "
                f"{_sig(scaled / main.threshold, 4)}), so any c1 > 0 (and any c2 > ε/2 with ε "
                "free) satisfies it for P small enough: the condition is no restriction on "
                "c1. At the paper's scale λN(P) = 0.23 the best P (SDP: max λ1(PH + H^T P), "
                f"0 ⪯ P ⪯ 0.23 I, solver {best_lmi.solver}) gives {_sig(best.threshold, 4)} "
                f"versus {_sig(main.threshold, 4)} for 0.23 I"
                + ("" if paper_minimal else ": the paper's P is not the minimiser")
                + "."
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
