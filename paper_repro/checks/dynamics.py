"""Ledger entries for the dynamics statements (Properties 1–3, eq. (22), Example 2's Y).

Everything is derived by :mod:`lagproof.dynamics` and decided by
:mod:`lagproof.properties` / :mod:`lagproof.symbolic`; the printed matrices of
:mod:`paper_repro.data` are only compared against.
"""

from __future__ import annotations

import sympy as sp

from lagproof.dynamics import ArmParameters
from lagproof.models import planar_arm
from lagproof.properties import (
    alternative_coriolis,
    check_positive_definite,
    check_property1,
    check_property2,
    check_property3,
)
from lagproof.provenance import memo
from lagproof.report import markdown_table
from lagproof.symbolic import EntryComparison, compare_matrices
from paper_repro.data import (
    EXAMPLE1,
    EXAMPLE2,
    PRINTED_ASSUMPTIONS,
    PRINTED_EQ22,
    PRINTED_REGRESSOR_EX2,
    PRINTED_THETA,
    example_arm_parameters,
)
from paper_repro.ledger import Claim, verdict

__all__ = ["claims", "eq22_comparisons", "printed_symbols", "regressor_comparisons"]

NB = "notebooks/01_dynamics_and_properties.ipynb"
T = "tests/paper/test_paper_dynamics.py"
ROUND = 6  # significant digits of floats stored in the ledger


def _r(x: float) -> float:
    return float(f"{x:.{ROUND}g}")


def printed_symbols() -> dict[str, sp.Symbol]:
    """Names used in :mod:`paper_repro.data`'s printed expressions → the derived arm's symbols."""
    arm = planar_arm(2)
    reg = arm.regressor()
    names: dict[str, sp.Symbol] = dict(arm.parameters)
    names.update({f"q{k + 1}": s for k, s in enumerate(arm.q)})
    names.update({f"dq{k + 1}": s for k, s in enumerate(arm.dq)})
    names.update({f"T{k + 1}": s for k, s in enumerate(reg.theta_symbols)})
    names.update({f"v{k + 1}": s for k, s in enumerate(reg.xi)})
    names.update({f"dv{k + 1}": s for k, s in enumerate(reg.dxi)})
    return names


def _parse(text: str) -> sp.Expr:
    return sp.sympify(text, locals=printed_symbols())


@memo
def eq22_comparisons() -> dict[str, list[EntryComparison]]:
    """Printed eq. (22) ``M, C, G`` (in Θ) against the derived ``M_Θ, C_Θ, G_Θ``."""
    arm = planar_arm(2)
    reg = arm.regressor()
    derived = {"M": reg.M_theta, "C": reg.C_theta, "G": reg.G_theta}
    out = {}
    for key, rows in PRINTED_EQ22.items():
        printed = (
            sp.Matrix([[_parse(e) for e in r] for r in rows])
            if key != "G"
            else sp.Matrix([_parse(e) for e in rows])
        )
        out[key] = compare_matrices(derived[key], printed, arm.q)
    return out


@memo
def regressor_comparisons() -> list[EntryComparison]:
    """Printed Example 2 regressor against the derived ``Y(q, q̇, v*, v̇*)``."""
    arm = planar_arm(2)
    printed = sp.Matrix([[_parse(e) for e in r] for r in PRINTED_REGRESSOR_EX2])
    return compare_matrices(arm.regressor().Y, printed, arm.q)


def _show(e: sp.Expr) -> str:
    """Print an expression with the paper's names v (= v*_i) and dv (= v̇*_i) for ξ, ξ̇."""
    return sp.sstr(e).replace("dxi", "dv").replace("xi", "v")


def _diagnose(c: EntryComparison) -> str:
    """Name the smallest correction when the residual is a missing or spurious time derivative."""
    return _correction(c)[0]


def _correction(c: EntryComparison) -> tuple[str, bool]:
    """The single-symbol correction of a printed entry and whether it was proven to fix it."""
    arm = planar_arm(2)
    reg = arm.regressor()
    for v, dv in zip(reg.xi, reg.dxi, strict=True):
        for old, new, kind in ((v, dv, "missing"), (dv, v, "spurious")):
            # does replacing old by new in one printed product (e.g. v̇2·q̇12) fix it?
            for term in sp.preorder_traversal(c.printed):
                if not (isinstance(term, sp.Mul) and old in term.args):
                    continue
                repl = term.xreplace({old: new})
                fixed = sp.expand(c.printed.xreplace({term: repl}))
                if (
                    sp.expand(fixed - c.derived) == 0
                    or compare_matrices(sp.Matrix([c.derived]), sp.Matrix([fixed]), arm.q)[0].equal
                ):
                    return (
                        f"{kind} time derivative: the term {_show(term)} should read "
                        f"{_show(repl)} (correction proven: the corrected entry equals the "
                        "derived one exactly)",
                        True,
                    )
    return "no single-symbol correction found", False


def _theta_claim() -> Claim:
    arm = planar_arm(2)
    reg = arm.regressor()
    printed = [_parse(e) for e in PRINTED_THETA]
    same = [sp.expand(d - p) == 0 for d, p in zip(reg.theta, printed, strict=True)]
    holds = len(printed) == reg.d and all(same)
    # and under the paper's printed assumptions lc = l/2, J = m lc^2 / 3 (J first: it has lc)
    P = arm.parameters
    assume_J = {P[k]: _parse(v) for k, v in PRINTED_ASSUMPTIONS.items() if k.startswith("J")}
    assume_lc = {P[k]: _parse(v) for k, v in PRINTED_ASSUMPTIONS.items() if k.startswith("lc")}
    same_assumed = all(
        sp.expand((d - p).subs(assume_J).subs(assume_lc)) == 0
        for d, p in zip(reg.theta, printed, strict=True)
    )
    return Claim(
        id="dyn-ex1-theta",
        paper_ref="Sect. 4, Example 1, grouped parameters Θ_i1..Θ_i5",
        statement="The two-link arm's dynamics are linear in the five printed grouped parameters.",
        status=verdict(holds and same_assumed),
        paper_value=list(PRINTED_THETA),
        reproduced_value=[sp.sstr(e) for e in reg.theta],
        evidence=(f"{T}::test_theta_matches_paper", NB),
        notes=(
            "Θ found automatically as a basis of the coefficients of M and V (order: M upper "
            f"triangle row by row, then V); d = {reg.d}; equal entry by entry "
            "(difference expands to 0), also with lc = l/2 and J = m lc²/3 substituted."
        ),
    )


def _eq22_claims() -> list[Claim]:
    out = []
    for key, comps in eq22_comparisons().items():
        holds = all(c.equal for c in comps)
        wrong = [c for c in comps if not c.equal]
        out.append(
            Claim(
                id=f"dyn-eq22-{key.lower()}",
                paper_ref=f"Sect. 4, Example 1, eq. (22), {key}_i",
                statement=f"The printed {key}_i of the two-link arm equals the one derived from "
                "the Lagrangian (in the grouped parameters Θ).",
                status=verdict(holds),
                paper_value=[sp.sstr(c.printed) for c in comps],
                reproduced_value=[sp.sstr(c.derived) for c in comps],
                evidence=(f"{T}::test_eq22_matches_derivation", NB),
                notes=(
                    "exact: derived − printed reduces to 0 modulo sin²+cos²=1"
                    if holds
                    else "; ".join(
                        f"({c.row + 1},{c.col + 1}): residual {c.residual}" for c in wrong
                    )
                ),
            )
        )
    return out


def _regressor_claims() -> list[Claim]:
    comps = regressor_comparisons()
    wrong = [c for c in comps if not c.equal]
    fixes = {(c.row, c.col): _correction(c) for c in wrong}
    all_fixed = all(ok for _, ok in fixes.values())
    out = [
        Claim(
            id="dyn-ex2-regressor",
            paper_ref="Sect. 4, Example 2, regressor Y_i",
            statement="The printed regressor Y_i satisfies M v̇* + C v* + G = Y_i Θ_i (Property 3).",
            # as printed it holds iff no entry is wrong; corrected iff every wrong entry has a
            # proven single-symbol correction
            status=verdict(all_fixed, corrected=bool(wrong)),
            paper_value=f"{len(comps)} entries printed",
            reproduced_value=f"{len(comps) - len(wrong)} of {len(comps)} entries agree",
            evidence=(f"{T}::test_regressor_misprints", NB),
            notes=(
                "misprinted entries (row, col of the 2×5 Y): "
                + ", ".join(f"({c.row + 1},{c.col + 1})" for c in wrong)
                + "; each is corrected by one proven single-symbol change (see the entries); "
                "the derived Y is proven to satisfy Property 3 (dyn-property3-n2)."
                if wrong
                else "all entries agree"
            ),
        )
    ]
    for c in wrong:
        out.append(
            Claim(
                id=f"dyn-ex2-regressor-y{c.row + 1}{c.col + 1}",
                paper_ref=f"Sect. 4, Example 2, Y_i entry ({c.row + 1},{c.col + 1}) "
                f"(printed as row {c.col + 1}, column {c.row + 1} of Y_iᵀ)",
                statement=f"Printed regressor entry Y({c.row + 1},{c.col + 1}).",
                status=verdict(fixes[c.row, c.col][1], corrected=True),
                paper_value=_show(c.printed),
                reproduced_value=_show(c.derived),
                evidence=(f"{T}::test_regressor_misprints", NB),
                notes=f"derived − printed = {_show(c.residual)}; {fixes[c.row, c.col][0]}. "
                "Names: v = v*_i, dv = v̇*_i, q = q_i, dq = q̇_i.",
            )
        )
    return out


def _property_claims() -> list[Claim]:
    out = []
    for n in (1, 2, 3):
        arm = planar_arm(n)
        r2 = check_property2(arm)
        r3 = check_property3(arm)
        extra = ""
        holds2 = r2.holds
        if n >= 2:
            alt = check_property2(arm, alternative_coriolis(arm))
            extra = (
                f" A different factorisation C′ with C′q̇ = Cq̇ "
                f"(same torque: {alt.evidence['same_coriolis_torque']}) gives a skew test of "
                f"{alt.holds}: Property 2 depends on choosing the Christoffel C."
            )
            holds2 = holds2 and not alt.holds and alt.evidence["same_coriolis_torque"]
        # the 2-link arm is Example 1's manipulator ("satisfies the Property 1 and 2"):
        # decided there; for the class of systems (1) Property 2 is an assumption, which the
        # 1- and 3-link arms only illustrate (and C′ shows it needs the Christoffel C)
        example = n == 2
        out.append(
            Claim(
                id=f"dyn-property2-n{n}",
                paper_ref="Sect. 4, Example 1 ('satisfies the Property 1 and 2')"
                if example
                else "Sect. 2, Property 2 (an assumption on the systems (1))",
                statement=f"Ṁ − 2C is skew-symmetric for the {n}-link planar arm"
                + (" of Example 1 (its C from Christoffel symbols)." if example else "."),
                status=verdict(holds2) if example else "not_checkable",
                reason=""
                if example
                else "an assumption on the class of systems (1), not decidable in general: "
                f"proven for the {n}-link arm's Christoffel C; another C with the same Cq̇ "
                "breaks it",
                reproduced_value="sym(Ṁ − 2C) ≡ 0" if r2.holds else str(r2.evidence),
                evidence=(f"tests/test_properties.py::test_property2_skew[{n}]", NB),
                notes="proven symbolically (exact reduction modulo sin²+cos²=1)." + extra,
            )
        )
        out.append(
            Claim(
                id=f"dyn-property3-n{n}",
                paper_ref="Sect. 2, Property 3 (an assumption on the systems (1))",
                statement=f"The {n}-link arm's dynamics are linear in constant grouped parameters: "
                "M ξ̇ + C ξ + G = Y(q, q̇, ξ, ξ̇) Θ for all ξ, ξ̇.",
                # an assumption on the class (1); the arms illustrate it (Example 2's own
                # regressor is judged by dyn-ex2-regressor*)
                status="not_checkable" if r3.holds else "refuted",
                reason=f"an assumption on the class of systems (1), not decidable in general; "
                f"it holds for the {n}-link planar arm (YΘ − (Mξ̇ + Cξ + G) ≡ 0, d = "
                f"{r3.evidence['d']})",
                reproduced_value=f"d = {r3.evidence['d']} grouped parameters",
                evidence=(f"tests/test_properties.py::test_property3_regressor[{n}]", NB),
                notes="YΘ − (Mξ̇ + Cξ + G) reduces to the zero vector.",
            )
        )
    return out


def example_parameters() -> dict[str, list[ArmParameters]]:
    """The eight manipulators of Examples 1 and 2 (paper's assumptions lc = l/2, J = m lc²/3)."""
    return {
        "ex1": [ArmParameters.from_dict(d) for d in example_arm_parameters(EXAMPLE1)],
        "ex2": [ArmParameters.from_dict(d) for d in example_arm_parameters(EXAMPLE2)],
    }


def _property1_claims() -> list[Claim]:
    arm = planar_arm(2)
    out = []
    for ex, plist in example_parameters().items():
        for i, p in enumerate(plist, start=1):
            r = check_property1(arm, p)
            pd = check_positive_definite(arm, p)
            e = r.evidence
            out.append(
                Claim(
                    id=f"dyn-property1-{ex}-agent{i}",
                    paper_ref=f"Sect. 2, Property 1; Sect. 4, Example {ex[-1]}, manipulator {i}",
                    # Example 1 says its manipulators satisfy Property 1; Example 2 does not
                    # (an observation beyond the text)
                    kind="claim" if ex == "ex1" else "observation",
                    statement="There are positive k_m̄ ≤ ‖M(q)‖ ≤ k_m and k_c with "
                    "‖C(q, q̇)‖ ≤ k_c‖q̇‖; M(q) ≻ 0 for all q.",
                    status=verdict(r.holds and pd.holds),
                    reproduced_value={
                        "k_mbar": _r(e["k_mbar_lower_bound"]),
                        "k_m": _r(e["k_m"]),
                        "inf_lambda_min_M": _r(e["inf_lambda_min_M"]),
                        "k_c_sampled": _r(e["k_c_sampled"]),
                        "k_c_frobenius": _r(e["k_c_frobenius_bound"]),
                        "k_c_proven": _r(e["k_c_proven_bound"]),
                        "min_det_M": _r(pd.evidence["min_det_value"]),
                    },
                    evidence=("tests/test_properties.py::test_property1_examples", NB),
                    notes=(
                        "spectral norm. k_m and k_m̄ rigorous (λmax of M, affine in cos q2, "
                        "is convex; k_m̄ from a subgradient bound); inf λmin(M) at "
                        "cos q2 = ±1 (concavity); k_c proven as (Σ b_ijk²)^½ with b_ijk the "
                        "sum of |coefficients| of the sin/cos polynomial multiplying q̇_k in "
                        "C_ij (lagproof.properties.coriolis_bound); the sampled sup on a "
                        "721×721 grid and the Frobenius values at the grid points show how "
                        "tight it is."
                    ),
                )
            )
    arm_pd = check_positive_definite(arm)
    out.append(
        Claim(
            id="dyn-ex1-inertia-positive-definite",
            paper_ref="Sect. 4, Example 1: 'M_i(q_i) is symmetric, positive definite'",
            statement="M(q) ≻ 0 for every q and every positive mass, length and inertia.",
            status=verdict(arm_pd.holds),
            reproduced_value=sp.sstr(arm_pd.evidence["min_det_condition"]) + " > 0",
            evidence=("tests/test_properties.py::test_positive_definite_symbolic", NB),
            notes=(
                "det M = " + sp.sstr(arm_pd.evidence["det_M"]) + "; its minimum over q in the "
                "physical parameters is "
                + sp.sstr(arm_pd.evidence["min_det_in_physical"])
                + ", a polynomial with positive coefficients only; with M22 = Θ3 > 0 this "
                "proves M ≻ 0."
            ),
        )
    )
    return out


def _nonlinearity_claim() -> Claim:
    """Eq. (22)'s printed M, C, G are not affine in q_i (some entry has a non-zero second
    derivative in q), computed on the printed entries."""
    arm = planar_arm(2)
    q = list(arm.q)
    found = {}
    for key, rows in PRINTED_EQ22.items():
        entries = [_parse(e) for r in rows for e in r] if key != "G" else [_parse(e) for e in rows]
        curved = [
            sp.sstr(e)
            for e in entries
            if any(sp.simplify(sp.diff(e, a, b)) != 0 for a in q for b in q)
        ]
        found[key] = curved
    holds = all(found.values())
    return Claim(
        id="dyn-ex1-inherent-nonlinearity",
        paper_ref="Sect. 4, Example 1, after eq. (22)",
        statement="M_i(q_i), C_i(q_i, q̇_i) and G_i(q_i) of eq. (22) are nonlinear in q_i.",
        status=verdict(holds),
        paper_value="inherent nonlinearity",
        reproduced_value={f"{k} entries not affine in q_i": v for k, v in found.items()},
        evidence=(f"{T}::test_eq22_inherent_nonlinearity", NB),
        notes="On the printed entries of (22): an entry is nonlinear in q_i when some second "
        "partial derivative in q_i1, q_i2 is not identically zero (sympy simplify); M has "
        "cos(q_i2), C has sin(q_i2) q̇, G has cos(q_i1) and cos(q_i1 + q_i2).",
    )


def _inertia_assumption_claim() -> Claim:
    # moment of inertia of a uniform rod of mass m and length l about its centre
    x, m, l, lc = sp.symbols("x m l lc", positive=True)
    J_rod = sp.integrate(m / l * x**2, (x, -l / 2, l / 2))
    # the printed J_i1 = (1/3) m_i1 lc_i1² and lc_i1 = l_i1 / 2 (paper_repro.data)
    local = {"m1": m, "l1": l, "lc1": lc}
    paper_J = sp.sympify(PRINTED_ASSUMPTIONS["J1"], locals=local)
    paper = paper_J.subs(lc, sp.sympify(PRINTED_ASSUMPTIONS["lc1"], locals=local))
    holds = sp.simplify(J_rod - paper) == 0
    return Claim(
        id="dyn-ex1-inertia-assumption",
        paper_ref="Sect. 4, Example 1: J_i1 = m_i1 l_ci1²/3, l_ci = l_i/2",
        statement="J = m lc²/3 with lc = l/2 is the inertia of a uniform link about its centre of "
        "mass, as Θ1 and Θ3 (m lc² + J) require.",
        status=verdict(holds),
        paper_value=sp.sstr(paper_J),
        reproduced_value=sp.sstr(J_rod),
        evidence=("tests/paper/test_paper_dynamics.py::test_inertia_assumption", NB),
        notes="∫ (m/l) x² dx over [−l/2, l/2] = m l²/12 = m lc²/3.",
    )


def _nonidentical_claim() -> Claim:
    arm = planar_arm(2)
    out = {}
    for ex, plist in example_parameters().items():
        th = arm.numeric(plist).theta
        out[ex] = [[_r(v) for v in row] for row in th]
    distinct = all(len({tuple(r) for r in rows}) == len(rows) for rows in out.values())
    return Claim(
        id="dyn-examples-nonidentical",
        paper_ref="Sect. 4, Examples 1 and 2: 'the network systems are nonidentical'",
        statement="The four manipulators of each example have different dynamics.",
        status=verdict(distinct),
        reproduced_value=out,
        evidence=("tests/paper/test_paper_dynamics.py::test_examples_nonidentical", NB),
        notes="grouped parameters Θ_i of each agent (rows), computed from the printed masses and "
        "lengths; all rows differ.",
    )


def claims() -> list[Claim]:
    """All dynamics claims of the paper (see module docstring)."""
    return list(_all_claims())


@memo
def _all_claims() -> tuple[Claim, ...]:
    return (
        _theta_claim(),
        *_eq22_claims(),
        *_regressor_claims(),
        *_property_claims(),
        *_property1_claims(),
        _inertia_assumption_claim(),
        _nonidentical_claim(),
        _nonlinearity_claim(),
    )


# ------------------------------------------------------------------- tables for notebook 01


def _latex(e: sp.Expr) -> str:
    return "$" + sp.latex(e) + "$"


def eq22_table() -> str:
    """Markdown table: printed vs derived eq. (22) entries and the exact verdict."""
    rows = []
    for key, comps in eq22_comparisons().items():
        for c in comps:
            rows.append(
                (
                    f"{key}[{c.row + 1},{c.col + 1}]",
                    _latex(c.printed),
                    _latex(c.derived),
                    "equal" if c.equal else f"differs by {_latex(c.residual)}",
                )
            )
    return markdown_table(["entry", "printed (22)", "derived", "verdict"], rows)


def regressor_table() -> str:
    """Markdown table: printed vs derived Example 2 regressor entries."""
    reg = planar_arm(2).regressor()
    names = {x: sp.Symbol(f"v^*_{k + 1}") for k, x in enumerate(reg.xi)}
    names.update({x: sp.Symbol(rf"\dot v^*_{k + 1}") for k, x in enumerate(reg.dxi)})
    rows = []
    for c in regressor_comparisons():
        rows.append(
            (
                f"Y[{c.row + 1},{c.col + 1}]",
                _latex(c.printed.subs(names)),
                _latex(c.derived.subs(names)),
                "equal"
                if c.equal
                else f"misprint: derived − printed = {_latex(c.residual.subs(names))}",
            )
        )
    return markdown_table(["entry", "printed", "derived", "verdict"], rows)


def properties_table() -> str:
    """Markdown table of the Property 2 and 3 verdicts for n = 1, 2, 3."""
    rows = []
    for n in (1, 2, 3):
        arm = planar_arm(n)
        alt = check_property2(arm, alternative_coriolis(arm)).holds if n > 1 else "—"
        rows.append(
            (n, arm.regressor().d, check_property2(arm).holds, alt, check_property3(arm).holds)
        )
    return markdown_table(
        [
            "n",
            "d = dim Θ",
            "Ṁ − 2C skew (Christoffel C)",
            "skew for other C′ (C′q̇ = Cq̇)",
            "YΘ = Mξ̇ + Cξ + G",
        ],
        rows,
    )


def property1_table() -> str:
    """Markdown table of Property 1 constants for the eight manipulators."""
    rows = []
    for c in _all_claims():
        if c.id.startswith("dyn-property1-"):
            v = c.reproduced_value
            ex, agent = c.id.split("-")[2:4]
            rows.append(
                (
                    ex,
                    agent[-1],
                    v["k_mbar"],
                    v["k_m"],
                    v["inf_lambda_min_M"],
                    v["k_c_sampled"],
                    v["k_c_frobenius"],
                    c.status,
                )
            )
    return markdown_table(
        [
            "example",
            "agent",
            "k_m̄",
            "k_m",
            "inf λmin(M)",
            "k_c (sampled)",
            "k_c (Frobenius)",
            "status",
        ],
        rows,
        digits=5,
    )
