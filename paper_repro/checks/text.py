"""Ledger entries for sentences no other check covers: notation, hypotheses, remarks, examples.

The paper was read sentence by sentence (issue: "every checkable sentence"); the statements
decided here are small but each is decided by a computation:

- notation and definitions of Sect. 2 (the set N, the edge/adjacency convention, the
  boundedness assumption on the regressor);
- the "smoothness" of x² sgn(x) that Sect. 3.1 and Remark 2 rest on;
- the hypotheses of Theorems 1 and 2 (is the pinning hypothesis enough? is it used?);
- Remark 1's claim that LMI tools find a feasible solution;
- Example data that must satisfy what the theorems assume (the disturbance bound of eq. (2),
  positive diagonal gains of eq. (3), the size of Γ).

Quotes live in ``paper_repro/quotes.toml`` under the same ids.
"""

from __future__ import annotations

import re

import numpy as np
import sympy as sp

from lagproof.graphs import LeaderGraph
from lagproof.models import planar_arm
from paper_repro.data import EXAMPLE1, EXAMPLE2, EXCERPTS, H_PRINTED
from paper_repro.ledger import Claim, verdict

__all__ = ["claims"]

T = "tests/paper/test_text_checks.py"


def naturals() -> Claim:
    """Sect. 2: "N = {1, 2, ...} be the set of nonnegative integer numbers"."""
    zero_nonnegative = bool(sp.Integer(0) in sp.S.Naturals0)
    zero_in_set = bool(sp.Integer(0) in sp.S.Naturals)  # {1, 2, ...}
    holds = zero_in_set or not zero_nonnegative
    return Claim(
        id="sect2-naturals",
        paper_ref="Sect. 2, notation",
        statement="{1, 2, ...} is the set of nonnegative integers.",
        status=verdict(holds),
        paper_value="{1, 2, ...} = nonnegative integers",
        reproduced_value={"0 is nonnegative": zero_nonnegative, "0 in {1, 2, ...}": zero_in_set},
        evidence=(f"{T}::test_naturals",),
        reason="0 is a nonnegative integer but not in {1, 2, ...}: the set printed is the "
        "positive integers (harmless: N is only used as an index set).",
        notes="Decided with sympy's Naturals ({1, 2, ...}) and Naturals0 ({0, 1, 2, ...}).",
    )


def edge_convention() -> Claim:
    """Sect. 2: edge (i, j) means j obtains from i, and a_ij > 0 iff (j, i) ∈ E."""
    # Build a graph from edges in the Sect. 2 convention and check that H = L + B puts the
    # weight of "j obtains from i" in row j (the receiver's row), column i.
    rng = np.random.default_rng(20260)
    N = 5
    edges = [(i, j) for i in range(N) for j in range(N) if i != j and rng.random() < 0.4]
    edges += [(k, k + 1) for k in range(N - 1)]  # a chain keeps the leader's reach
    edges = sorted(set(edges))
    A = np.zeros((N, N))
    for i, j in edges:  # (i, j) in E: agent j obtains from agent i  =>  a_ji > 0
        A[j, i] = 1.0
    b = np.zeros(N)
    b[0] = 1.0
    graph = LeaderGraph(A, b)
    H = graph.H
    consistent = all(H[j, i] < 0 for i, j in edges) and all(
        H[i, j] == 0 for i in range(N) for j in range(N) if i != j and (j, i) not in edges
    )
    rows_sum_to_pinning = bool(np.allclose(H.sum(axis=1), b, atol=0, rtol=0))
    holds = consistent and rows_sum_to_pinning
    return Claim(
        id="sect2-edge-convention",
        paper_ref="Sect. 2, directed graph, adjacency and Laplacian",
        statement="The edge convention and the adjacency convention of Sect. 2 agree, and "
        "H = L + B has row sums b_i0.",
        status=verdict(holds),
        reproduced_value={
            "edges (i -> j: j obtains from i)": [[i + 1, j + 1] for i, j in edges],
            "h_ji < 0 exactly for the edges": consistent,
            "row sums of H = b_i0": rows_sum_to_pinning,
        },
        evidence=(f"{T}::test_edge_convention",),
        reason="(j, i) ∈ E means agent i obtains from j, and a_ij weights exactly that input; "
        "L has zero row sums, so H = L + B has row sums b_i0.",
        notes=f"Random digraph on {N} agents (seed 20260) plus a chain from the pinned agent; "
        "exact comparison of signs.",
    )


def regressor_bounded() -> Claim:
    """Property 3: "if the arguments of Y_i are bounded then Y_i is bounded"."""
    out = {}
    for n in (1, 2, 3):
        arm = planar_arm(n)
        reg = arm.regressor()
        signals = (*arm.dq, *reg.xi, *reg.dxi)
        ok = True
        for entry in reg.Y:
            poly = sp.Poly(sp.expand(entry), *signals)
            for coeff in poly.coeffs():
                # every coefficient may contain q only through sin/cos (bounded by 1)
                bare = coeff.subs({a: 0 for a in coeff.atoms(sp.sin, sp.cos)})
                if any(s in bare.free_symbols for s in arm.q):
                    ok = False
        out[f"n={n}"] = ok
    holds = all(out.values())
    return Claim(
        id="sect2-regressor-bounded",
        paper_ref="Sect. 2, Property 3 (boundedness of Y_i)",
        statement="For planar revolute arms the regressor is bounded when its arguments are.",
        # stated as an assumption ("it is assumed that"): illustrated on the arms, not
        # decidable for the class of systems (1)
        status="not_checkable" if holds else "refuted",
        reproduced_value=out,
        evidence=(f"{T}::test_regressor_bounded",),
        reason="an assumption ('it is assumed that') on the systems (1); for planar arms every "
        "entry of the derived Y is a polynomial in (q̇, ξ, ξ̇) with q only inside sin, cos",
        notes="Decided on the regressor derived from the Lagrangian (lagproof.dynamics), not on "
        "a printed one.",
    )


def x2sgn_smoothness() -> Claim:
    """Sect. 3.1: "the smoothness of function x² sgn(x)"."""
    x = sp.Symbol("x", real=True)
    f = x**2 * sp.sign(x)
    branches = {"+": x**2, "-": -(x**2)}  # x > 0 and x < 0
    d1 = {k: sp.diff(v, x) for k, v in branches.items()}
    d2 = {k: sp.diff(v, x, 2) for k, v in branches.items()}
    continuous = sp.limit(branches["+"], x, 0) == sp.limit(branches["-"], x, 0) == 0
    c1 = d1["+"].subs(x, 0) == d1["-"].subs(x, 0)
    c2 = d2["+"].subs(x, 0) == d2["-"].subs(x, 0)
    # "smooth" read literally (C^∞) fails at the second derivative; the proof needs C¹.
    status = verdict(bool(continuous and c1), corrected=not c2)
    return Claim(
        id="sect3-x2sgn-smooth",
        paper_ref="Sect. 3.1 (before eq. (2)); Remark 2",
        statement="x² sgn(x) is smooth.",
        status=status,
        paper_value="smooth",
        reproduced_value={
            "f": str(f),
            "f' one-sided at 0": [str(d1["-"].subs(x, 0)), str(d1["+"].subs(x, 0))],
            "f'' one-sided at 0": [str(d2["-"].subs(x, 0)), str(d2["+"].subs(x, 0))],
            "C1": bool(c1),
            "C2": bool(c2),
        },
        evidence=(f"{T}::test_x2sgn",),
        reason="x² sgn(x) = x|x| is continuously differentiable (f' = 2|x|) but f'' = 2 sgn(x) "
        "jumps at 0: smooth only in the C¹ sense.",
        notes="Correction: 'smooth' -> 'continuously differentiable (C¹, not C²)', decided by "
        "one-sided derivatives of the two branches. The sentence's main assertion is causal "
        "('the performance ... is upgraded because of the smoothness'): it rests on the law "
        "being smooth (rem2-smoothness, which the ledger does not reproduce: with the update "
        "law the proof needs, law (3) keeps the discontinuous f̂∘sgn(M⁻¹η)), and the "
        "ledger's runs show law (3) tracking worse than law (12) (ex1-eq3-tracking, "
        "ex1-eq12-tracking): the chain rule takes that status.",
        # the causal half of the sentence holds only as well as what it rests on
        depends_on=("rem2-smoothness",),
    )


def disturbance_bound_ex1() -> Claim:
    """Eq. (2): |f_ij| ≤ f*_ij with a constant f*; Example 1's disturbance."""
    d = EXAMPLE1["disturbance"]
    t = np.linspace(0.0, 200.0, 400001)
    peaks = []
    for i in range(1, EXAMPLE1["N"] + 1):
        row = []
        for k in range(EXAMPLE1["n"]):
            w = getattr(np, d["kind"][k])(d["freq"][k] * t + d["phase_per_agent"][k] * i)
            row.append(float(np.max(np.abs(d["scale"] * d["amp"][k] * w))))
        peaks.append(row)
    fstar = [float(f"{d['scale'] * a:.6g}") for a in d["amp"]]
    peaks = [[float(f"{p:.6g}") for p in row] for row in peaks]
    holds = all(p <= f + 1e-12 for row in peaks for p, f in zip(row, fstar, strict=True))
    return Claim(
        id="eq2-disturbance-bound-ex1",
        paper_ref="Sect. 3.1, eq. (2); Sect. 4, Example 1 (f_i)",
        statement="Example 1's disturbance is bounded componentwise by a constant f*.",
        status=verdict(holds),
        reproduced_value={"f* (per joint)": fstar, "sampled peaks per agent": peaks},
        evidence=(f"{T}::test_disturbance_bound",),
        reason=f"|sin|, |cos| ≤ 1 give the constant bound f* = {fstar} per joint, reached "
        "by the sampled peaks.",
        notes="Bound from |sin|, |cos| ≤ 1; the sampled peaks over 200 s (0.5 ms grid) reach it "
        "to 1e-6, so the bound is tight. Law (3) never uses f* itself, only its estimate.",
    )


def gains_positive_diagonal_ex1() -> Claim:
    """Eq. (3): K1i, K2i, K3i, βi are positive diagonal; Example 1's gains."""
    vals = {}
    for name in ("K1", "K2", "beta"):
        scale, diag = EXAMPLE1[name]
        vals[name] = [scale * v for v in diag]
    vals = {k: [float(f"{x:.6g}") for x in v] for k, v in vals.items()}
    holds = all(v > 0 for vs in vals.values() for v in vs)
    return Claim(
        id="eq3-gains-positive-diagonal-ex1",
        paper_ref="Sect. 3.1, after eq. (3); Sect. 4, Example 1 gains",
        statement="Example 1's K1, K2 and β are positive diagonal, as law (3) requires.",
        status=verdict(holds),
        reproduced_value=vals,
        evidence=(f"{T}::test_gains_positive_diagonal",),
        reason="Each printed gain is a positive scalar times diag of positive entries (⊗ I4), "
        "hence positive diagonal; K3 is not printed (see the choices).",
    )


def gamma_dimension_ex2() -> Claim:
    """Example 2: Γ = 8.5 I_20 must be (N·d) × (N·d)."""
    d = planar_arm(EXAMPLE2["n"]).regressor().Y.shape[1]
    size = EXAMPLE2["N"] * d
    # the paper's value to compare against: the subscript of I in the printed excerpt
    text = EXCERPTS["ex2-gamma"].text
    printed = int(re.search(r"I_\{(\d+)\}", text).group(1))
    return Claim(
        id="ex2-gamma-dimension",
        paper_ref="Sect. 4, Example 2 (Γ = 8.5 I20)",
        statement="Γ = 8.5 I20 has the size N·d of the stacked parameter estimates.",
        status=verdict(size == printed),
        paper_value=printed,
        reproduced_value={"N": EXAMPLE2["N"], "d (derived)": d, "N*d": size},
        evidence=(f"{T}::test_gamma_dimension",),
        reason=f"N = {EXAMPLE2['N']} agents × d = {d} grouped parameters = {size}.",
    )


def remark1_lmi_tools() -> Claim:
    """Remark 1: "if Φ > 0 contains feasible solution, then ... found ... by LMI tools"."""
    k, b = sp.symbols("k beta", positive=True)
    p = sp.symbols("p11 p12 p22")
    P = sp.Matrix([[p[0], p[1]], [p[1], p[2]]])
    H = sp.Matrix(H_PRINTED[:2, :2].astype(int))  # any H; the degree does not depend on it
    A = k * (P * H) + 2 * k**3 * (H.T * H**2) + k**2 * b * (H.T * H)
    B = -P - 2 * k**2 * (H.T * H) + 2 * k**2 * (H.T) ** 2 + 2 * k * b * H.T
    D = b * sp.eye(2) - 2 * k * H
    Phi = sp.Matrix(sp.BlockMatrix([[(A + A.T) / 2, B / 2], [B.T / 2, (D + D.T) / 2]]))
    deg_P = max(sp.Poly(e, *p).total_degree() for e in Phi if e != 0)
    deg_all = max(sp.Poly(e, k, b, *p).total_degree() for e in Phi if e != 0)
    affine_in_P = deg_P <= 1
    affine_jointly = deg_all <= 1
    status = verdict(affine_in_P, corrected=not affine_jointly)
    return Claim(
        id="remark1-lmi-tools",
        paper_ref="Sect. 3.1, Remark 1",
        statement="A feasible solution of Φ > 0 can always be found by LMI tools.",
        status=status,
        reproduced_value={
            "degree of Φ in P": deg_P,
            "total degree of Φ in (k, β, P)": deg_all,
            "LMI in P for fixed gains": affine_in_P,
            "LMI in gains and P jointly": affine_jointly,
        },
        evidence=(f"{T}::test_remark1_lmi_tools",),
        reason="For fixed gains Φ(P) is affine in P (an LMI, solved by interior-point tools); "
        f"jointly in gains and P it has degree {deg_all} (k³ and k·P terms), so it is not one.",
        notes="Correction: 'for fixed gains'. Decided on Remark 1's scalar-gain Φ with a "
        "generic symmetric P (polynomial degrees). Searching the gains needs a non-convex "
        "outer search (lagproof.synthesis).",
    )


def thm1_pd_gains() -> Claim:
    """Theorem 1 asks for positive-definite K1, K2, K3, β; law (3) and the proof use diagonal.

    The proof's last step drops ``−ηᵀK3(η∘η∘sgn η)`` as non-positive (Sect. 3.1, "Note
    that Φ > 0 and −K3 ηᵀ(η∘η∘sgn(η)) ≤ 0").  For a positive diagonal K3 the term is
    ``−Σ k_j |η_j|³ ≤ 0``; for a positive-definite K3 that is not diagonal it can be
    positive: an exact counterexample decides that the proof does not cover the theorem's
    stated class of gains.
    """
    b, c = sp.Rational(99, 1000), sp.Rational(1, 100)
    K3 = sp.Matrix([[1, b], [b, c]])
    eta = sp.Matrix([1, -4])
    h = sp.Matrix([e * e * sp.sign(e) for e in eta])
    dropped = -(eta.T * K3 * h)[0]  # the term the proof calls <= 0
    pd = K3[0, 0] > 0 and K3.det() > 0
    # the diagonal case holds for every η: −Σ k_j |η_j|³ with k_j > 0
    k = sp.symbols("k1:3", positive=True)
    e = sp.symbols("e1:3", real=True)
    diag_term = -sum(k[j] * e[j] * e[j] * sp.sign(e[j]) * e[j] for j in range(2))
    diag_ok = sp.simplify(diag_term + sum(k[j] * sp.Abs(e[j]) ** 3 for j in range(2))) == 0
    covered = not (pd and dropped > 0)
    return Claim(
        id="thm1-pd-gains",
        paper_ref="Sect. 3.1, Theorem 1 (hypotheses); eq. (3)",
        statement="Theorem 1 holds for positive-definite gains K1, K2, K3, β as it states "
        "(not only for the positive diagonal gains eq. (3) defines): the proof's step "
        "−K3 ηᵀ(η∘η∘sgn η) ≤ 0 holds for every positive-definite K3.",
        status=verdict(covered, partial=True),
        reproduced_value={
            "K3 (positive definite, not diagonal)": [[str(x) for x in K3.row(i)] for i in (0, 1)],
            "det K3": str(K3.det()),
            "eta": [str(x) for x in eta],
            "-eta^T K3 (eta o eta o sgn eta)": str(dropped),
            "diagonal K3: the term is -sum k_j |eta_j|^3 <= 0 for every eta": bool(diag_ok),
        },
        evidence=(f"{T}::test_thm1_pd_gains",),
        reason=f"the proof drops −K3 ηᵀ(η∘η∘sgn η) as ≤ 0, true for diagonal K3 only: a "
        f"positive-definite K3 gives {dropped} > 0; the stated class of gains is not covered",
        notes="Decided exactly (sympy): K3 = [[1, 99/1000], [99/1000, 1/100]] (det 199/10^6 > "
        "0), η = (1, −4): −ηᵀK3(η∘η∘sgn η) = 17/50. Eq. (3) calls the gains 'candidate positive "
        "diagonal', and the block algebra decides Theorem 1's steps for diagonal gains (its "
        "scope hypotheses); for non-diagonal positive-definite gains the theorem is not shown "
        "(nor refuted: only the proof's step fails).",
    )


def thm1_pinning_hypothesis() -> Claim:
    """Theorem 1: "if at least one follower has access to q0, and ... Φ > 0" — is it used?"""
    # Without pinning, H = L is singular (H 1 = 0).  Take ζ = (ξ, 0) with (H ⊗ I)ξ = 0:
    # every term of A (printed and derived) ends in (H ⊗ I) or (PH) ⊗ I, so ζᵀΦζ = 0 for
    # every P and every gain: Φ ≻ 0 is impossible, i.e. Φ ≻ 0 already implies pinning.
    N = 3
    L = sp.Matrix([[1, -1, 0], [0, 1, -1], [-1, 0, 1]])  # a directed cycle, nobody pinned
    P = sp.Matrix(N, N, lambda i, j: sp.Symbol(f"p{min(i, j)}{max(i, j)}"))
    k1 = sp.diag(*sp.symbols("a1:4", positive=True))
    k2 = sp.diag(*sp.symbols("c1:4", positive=True))
    be = sp.diag(*sp.symbols("b1:4", positive=True))
    terms = {
        "printed": k1 * (P * L) + L.T * k2 * (k1 + k2) * L * k1 * L + L.T * k2 * be * k2 * L,
        "derived": P * k1 * L + L.T * k2 * (k1 + k2) * L * k1 * L + L.T * k2 * be * k2 * L,
    }
    ones = sp.ones(N, 1)
    zero = {name: sp.expand((ones.T * (A + A.T) / 2 * ones)[0]) == 0 for name, A in terms.items()}
    holds = all(zero.values())
    return Claim(
        id="thm1-pinning-hypothesis",
        paper_ref="Sect. 3.1, Theorem 1 (hypotheses)",
        statement="Theorem 1's hypothesis 'at least one follower has access to q0' is "
        "consistent with its LMI hypothesis (Φ > 0 is impossible without it).",
        status=verdict(holds),
        reproduced_value={"ζᵀΦζ = 0 at ζ = (1, 0) without pinning": zero},
        evidence=(f"{T}::test_thm1_pinning_hypothesis",),
        reason="Without a pinned follower H1 = 0 and every term of A ends in H, so "
        "ζᵀΦζ = 0 at ζ = (1 ⊗ e, 0) for every P and gains: Φ > 0 already implies the pinning.",
        notes="Decided exactly with symbolic P and diagonal gains on an unpinned 3-cycle; the "
        "argument (right factor H in every term of A, zero r-block) is the same for every N "
        "and n. The hypothesis is therefore redundant, not wrong.",
    )


def thm2_pinning_hypothesis() -> Claim:
    """Theorem 2: "if at least one follower has access to q0, then there exists ... c1"."""
    # Counterexample: agent 1 pinned, agent 2 isolated.  H = diag(1, 0) is singular, so
    # PH + HᵀP is singular for every P (e2ᵀ(PH + HᵀP)e2 = 0): no P of the proof exists, and
    # agent 2's virtual control v2* = q̇0 never sees q0.
    H = sp.Matrix([[1, 0], [0, 0]])
    p = sp.symbols("p11 p12 p22")
    P = sp.Matrix([[p[0], p[1]], [p[1], p[2]]])
    Q = P * H + H.T * P
    e2 = sp.Matrix([0, 1])
    q_form = sp.expand((e2.T * Q * e2)[0])
    c1, q0, dq0 = sp.symbols("c1 q0 dq0")
    q = sp.symbols("q1 q2")
    A = sp.zeros(2, 2)  # nobody sends to anybody
    b = (1, 0)  # agent 1 pinned, agent 2 not
    # v_i* of Sect. 3.2 for agent 2 (index 1)
    vstar2 = dq0 - c1 * (sum(A[1, j] * (q[1] - q[j]) for j in range(2)) + b[1] * (q[1] - q0))
    depends_on_q0 = sp.diff(vstar2, q0) != 0
    counterexample = q_form == 0 and not depends_on_q0
    # With a spanning tree (the standing assumption of Sect. 2) the P exists: Example 2's.
    Hs = sp.Matrix(H_PRINTED.astype(int))
    Qs = sp.Rational(str(EXAMPLE2["P_scale"])) * (Hs + Hs.T)  # Example 2's P = 0.23 I
    standing_ok = all(m > 0 for m in (Qs[:k, :k].det() for k in range(1, 5)))
    # The theorem is stated under Sect. 2's standing assumption (a spanning tree rooted at
    # the leader, which implies a pinned follower): judged with it, as a referee reads it.
    # The counterexample shows only that the pinning clause is not the operative hypothesis.
    status = verdict(standing_ok and counterexample)
    return Claim(
        id="thm2-pinning-hypothesis",
        paper_ref="Sect. 3.2, Theorem 2 (hypotheses)",
        statement="Theorem 2's hypotheses, read with Sect. 2's standing assumption (a spanning "
        "tree rooted at the leader), give what the proof uses (P > 0 with Q = PH + HᵀP > 0).",
        status=status,
        reproduced_value={
            "counterexample H": "diag(1, 0): agent 1 pinned, agent 2 isolated",
            "e2ᵀ(PH + HᵀP)e2 for every P": str(q_form),
            "v2* depends on q0": bool(depends_on_q0),
            "with the spanning tree (Example 2, P = 0.23 I): Q > 0 (leading minors)": (standing_ok),
        },
        evidence=(f"{T}::test_thm2_pinning_hypothesis",),
        reason="Holds under Sect. 2's standing spanning-tree assumption, which implies the "
        "pinning clause; the clause alone would not suffice (an isolated follower never sees q0).",
        notes="No correction: the spanning tree is the paper's own assumption (Sect. 2), not "
        "the suite's. Counterexample to the clause alone, decided exactly: e2ᵀ(PH + HᵀP)e2 = 0 "
        "for every symmetric P, and agent 2's v2* does not contain q0.",
    )


def claims() -> list[Claim]:
    """Every entry of this module, in the paper's order.

    Returns
    -------
    list of Claim
        The sentence-level claims decided here.
    """
    return [
        naturals(),
        edge_convention(),
        regressor_bounded(),
        x2sgn_smoothness(),
        disturbance_bound_ex1(),
        gains_positive_diagonal_ex1(),
        remark1_lmi_tools(),
        thm1_pinning_hypothesis(),
        thm1_pd_gains(),
        thm2_pinning_hypothesis(),
        gamma_dimension_ex2(),
    ]
