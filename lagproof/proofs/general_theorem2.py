"""Theorem 2 decided for all N agents, n joints and d parameters per agent.

The general decisions of the steps of :mod:`lagproof.proofs.theorem2` (Sect. 3.2):
the compact ``v*`` (index sums of ``H = L + B``), law (14) with adaptation (15), the
lines of eqs. (16), (17), (19) and (21) (Property 2 as ``C = ½(Ṁ − S)``,
``Q' = PH + HᵀP``), the gain conditions and the conclusion.  Built from
:mod:`lagproof.proofs.general_core`; :func:`theorem2_general_steps` returns them in the
order of ``theorem2_steps()`` (collected by :func:`lagproof.proofs.general.general_steps`).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from lagproof.proofs.blockalgebra import (
    BExpr,
    BlockDecision,
    NumericEnv,
    decide_identity,
    identity,
    kron_I,
    scalar,
)
from lagproof.proofs.general_core import (
    _S,
    GENERAL,
    INSTANCES,
    GeneralStep,
    I_nN,
    NumericCase,
    _and,
    _detail_block,
    _dot,
    _e,
    _ident_check,
    _Index,
    _index_equal,
    _misprint_step,
    _printed,
    _scalar_decision,
)

__all__ = ["theorem2_general_steps"]


def _t2() -> dict[str, BExpr]:
    s = _S
    Hk = s.Hk
    xi, z = _e(s.xi), _e(s.z)
    vstar = -s.c1 * Hk * xi + _e(s.v0)
    dvstar = -s.c1 * Hk * _e(s.dxi) + _e(s.dv0)
    tt = _e(s.theta) - _e(s.theta_hat)
    M, Minv, C, Y = _e(s.M), _e(s.Minv), _e(s.C), _e(s.Y)
    out = {
        "Hk": Hk,
        "Pk": s.Pk,
        "vstar": vstar,
        "dvstar": dvstar,
        "tt": tt,
        "G3": Y * _e(s.theta) - M * dvstar - C * vstar,
        "dz_closed": Minv * (-C * z - Y * tt - z),
        "dxi_closed": z + vstar - _e(s.v0),
        "V3": sp.Rational(1, 2) * _dot(xi, s.Pk * xi),
        "Qc": kron_I(s.P.expr * s.H.expr + s.H.expr.T * s.P.expr),  # Q' = PH + HᵀP
        "Qp": kron_I(s.H.expr * s.P.expr + s.P.expr * s.H.expr.T),  # Q = HP + PHᵀ (Sect. 2)
        "P2": kron_I(s.P.expr * s.P.expr),
    }
    return out


def _property2() -> dict:
    """Property 2: Ṁ − 2C = S skew, i.e. C = ½(Ṁ − S)."""
    s = _S
    return {s.C: sp.Rational(1, 2) * (_e(s.Md) - _e(s.S))}


def _V4(corrected: bool) -> BExpr:
    s = _S
    T = _t2()
    w = s.c2 if corrected else sp.Integer(1)
    z, tt = _e(s.z), T["tt"]
    return T["V3"] + s.c2 / 2 * _dot(z, _e(s.M) * z) + w / 2 * _dot(tt, _e(s.Xi) * tt)


def _closed_pairs() -> dict:
    s = _S
    T = _t2()
    return {
        s.xi: T["dxi_closed"],
        s.z: T["dz_closed"],
        s.M: _e(s.Md),
        s.theta_hat: -_e(s.Gamma) * _e(s.Y).T * _e(s.z),  # law (15)
    }


def _g_vstar() -> GeneralStep:
    ix = _Index()
    i, j, k = ix.i, ix.j, ix.k
    qi, qj, q0 = ix.q[i, k], ix.q[j, k], ix.q0[k]
    vi = ix.dq0[k] - ix.c1 * (sp.Sum(ix.a[i, j] * (qi - qj), (j, 1, ix.N)) + ix.b[i] * (qi - q0))
    ok, _ = _index_equal(vi, -ix.c1 * ix.Hxi_q() + ix.dq0[k])
    return GeneralStep(
        id="thm2-vstar-compact",
        kind=GENERAL,
        detail=(
            "Per agent i and joint k with symbolic N and n: v*_(i,k) = "
            "[−c1(H⊗I_n)ξ + v0]_(i,k), index sums over j = 1..N (sympy Sum)."
        ),
        printed=BlockDecision(ok, None, "per-agent, per-joint index sums (sympy Sum)"),
    )


def _g_eq14() -> GeneralStep:
    return GeneralStep(
        id="thm2-eq14",
        kind=INSTANCES,
        detail=(
            "Not an identity in N and n: that M̂v̇* + Ĉv* + Ĝ = YΘ̂ is Property 3 (an "
            "assumption on the model) applied at Θ̂; what can be checked is that a concrete "
            "model is linear in Θ, decided for the symbolic 2-link planar arm of "
            "lagproof.models (one agent; Y = diag(Y_i) makes the stacked statement per agent)."
        ),
        printed=None,
    )


def _g_eq16_line1() -> GeneralStep:
    s = _S
    T = _t2()
    M, C, G = _e(s.M), _e(s.C), _e(s.G)
    z, dz = _e(s.z), _e(s.dz)
    qd, qdd = z + T["vstar"], dz + T["dvstar"]
    true = M * qdd + C * qd + G
    paper = M * dz + M * T["vstar"] + C * z + C * T["vstar"] + G
    fixed = M * dz + M * T["dvstar"] + C * z + C * T["vstar"] + G
    form = M * (T["vstar"] - T["dvstar"])
    return _misprint_step(
        "thm2-eq16-line1",
        "eq16 line 1",
        "q̇ = z + v*, q̈ = ż + v̇*; residual M(v* − v̇*).",
        paper,
        fixed,
        true,
        form,
    )


def _g_eq16() -> GeneralStep:
    s = _S
    T = _t2()
    M, C, Y, z = _e(s.M), _e(s.C), _e(s.Y), _e(s.z)
    Mdz = Y * _e(s.theta_hat) - z - M * T["dvstar"] - C * z - C * T["vstar"] - T["G3"]
    lhs, rhs = Mdz + C * z, -Y * T["tt"] - z
    return GeneralStep(
        id="thm2-eq16",
        kind=GENERAL,
        detail=_detail_block("Property 3 at (v*, v̇*) as G = YΘ − Mv̇* − Cv*."),
        printed=decide_identity(lhs, rhs),
        numeric=(NumericCase("eq16", lhs, rhs, "=="),),
    )


def _g_eq17() -> GeneralStep:
    s = _S
    T = _t2()
    lhs = _e(s.M) * T["dz_closed"] + _e(s.C) * _e(s.z)
    rhs = -_e(s.Y) * T["tt"] - _e(s.z)
    return GeneralStep(
        id="thm2-eq17",
        kind=GENERAL,
        detail=_detail_block("M M⁻¹ = I."),
        printed=decide_identity(lhs, rhs),
        numeric=(NumericCase("eq17", lhs, rhs, "=="),),
    )


def _g_eq19() -> list[GeneralStep]:
    s = _S
    T = _t2()
    Pk, Hk = T["Pk"], T["Hk"]
    xi, z = _e(s.xi), _e(s.z)
    true = T["V3"].ddt({s.xi: T["dxi_closed"]})
    lines = [
        _dot(xi, Pk * (z + T["vstar"] - _e(s.v0))),
        _dot(xi, Pk * z) + _dot(xi, Pk * (-s.c1 * Hk * xi)),
        _dot(xi, Pk * z) - s.c1 * _dot(xi, kron_I(s.P.expr * s.H.expr) * xi),
    ]
    out = []
    for k, e in enumerate(lines, start=1):
        out.append(
            GeneralStep(
                id=f"thm2-eq19-line{k}",
                kind=GENERAL,
                detail=_detail_block("dV3/dt along ξ̇ = z + v* − v0 (product rule)."),
                printed=decide_identity(e, true),
                numeric=(NumericCase(f"eq19 line {k}", e, true, "=="),),
            )
        )
    h = sp.Rational(1, 2)
    printed = _dot(xi, Pk * z) - h * s.c1 * _dot(xi, T["Qp"] * xi)
    fixed = _dot(xi, Pk * z) - h * s.c1 * _dot(xi, T["Qc"] * xi)
    form = h * s.c1 * _dot(xi, (T["Qc"] - T["Qp"]) * xi)
    commuting = {s.P: s.p * identity("N")}
    pc = decide_identity(printed.subs(commuting), true.subs(commuting))
    out.append(
        _misprint_step(
            "thm2-eq19-line4",
            "eq19 line 4",
            "With Q = HP + PHᵀ the residual is ½c1ξᵀ[(PH + HᵀP − HP − PHᵀ)⊗I]ξ "
            "(= c1ξᵀ[(PH − HP)⊗I]ξ in normal form); zero for P = pI.",
            printed,
            fixed,
            true,
            form,
            extra={"holds_for_P_scalar": pc.holds},
        )
    )
    return out


def _g_eq21() -> list[GeneralStep]:
    s = _S
    T = _t2()
    Pk = T["Pk"]
    xi, z, Y, M, C, Md, Xi = (_e(s.xi), _e(s.z), _e(s.Y), _e(s.M), _e(s.C), _e(s.Md), _e(s.Xi))
    c1, c2, eps = s.c1, s.c2, s.eps
    tt, dtt = T["tt"], _e(s.dtt)
    h = sp.Rational(1, 2)
    V3dot = T["V3"].ddt({s.xi: T["dxi_closed"]})
    V3dot_19 = _dot(xi, Pk * z) - h * c1 * _dot(xi, T["Qc"] * xi)
    property2 = _property2()
    out = []

    # line 1 (free derivatives)
    free = {s.xi: _e(s.dxi), s.z: _e(s.dz), s.M: Md, s.theta_hat: -dtt}
    true1 = _V4(False).ddt(free)
    V3dot_free = T["V3"].ddt({s.xi: _e(s.dxi)})
    paper1 = V3dot_free + c2 * _dot(z, M * _e(s.dz)) + c2 / 2 * _dot(z, Md * z)
    p1 = decide_identity(paper1, true1)
    f1 = -_dot(tt, Xi * dtt)
    out.append(
        GeneralStep(
            id="thm2-eq21-line1",
            kind=GENERAL,
            detail=_detail_block("Product rule on V4 (20); residual −Θ̃ᵀΞ dΘ̃/dt."),
            printed=_printed(p1),
            corrected=decide_identity(paper1 + _dot(tt, Xi * dtt), true1),
            residual_identified=_ident_check(p1, f1),
            residual_form=str(f1),
            numeric=(
                NumericCase("eq21 line 1 printed", paper1, true1, "!="),
                NumericCase("eq21 line 1 corrected", paper1 + _dot(tt, Xi * dtt), true1, "=="),
            ),
        )
    )

    # line 2
    line1c = (
        V3dot + c2 * _dot(z, M * T["dz_closed"]) + c2 / 2 * _dot(z, Md * z) + _dot(tt, Xi * dtt)
    )
    paper2 = (
        V3dot
        + c2 / 2 * _dot(z, (Md - 2 * C) * z)
        + c2 * _dot(z, M * _e(s.Minv) * (-C * z - Y * tt - z))
        + c2 * _dot(z, C * z)
        + _dot(tt, Xi * dtt)
    )
    out.append(
        GeneralStep(
            id="thm2-eq21-line2",
            kind=GENERAL,
            detail=_detail_block("ż from (17), ± c2zᵀCz; M M⁻¹ = I (no Property 2 needed)."),
            printed=decide_identity(paper2, line1c),
            numeric=(NumericCase("eq21 line 2", paper2, line1c, "=="),),
        )
    )

    # line 3 (Property 2)
    paper3 = V3dot - c2 * _dot(z, Y * tt) - c2 * _dot(z, z) - _dot(tt, Xi * dtt)
    fixed3 = V3dot - c2 * _dot(z, Y * tt) - c2 * _dot(z, z) + _dot(tt, Xi * dtt)
    p3 = decide_identity(paper3.subs(property2), paper2.subs(property2))
    f3 = -2 * _dot(tt, Xi * dtt)
    out.append(
        GeneralStep(
            id="thm2-eq21-line3",
            kind=GENERAL,
            detail=_detail_block(
                "Property 2 as C = ½(Ṁ − S), S skew: zᵀSz = 0 by the transpose rule; "
                "residual −2Θ̃ᵀΞ dΘ̃/dt."
            ),
            printed=_printed(p3),
            corrected=decide_identity(fixed3.subs(property2), paper2.subs(property2)),
            residual_identified=_ident_check(p3, f3),
            residual_form=str(f3),
            numeric=(
                NumericCase(
                    "eq21 line 3 printed", paper3.subs(property2), paper2.subs(property2), "!="
                ),
                NumericCase(
                    "eq21 line 3 corrected", fixed3.subs(property2), paper2.subs(property2), "=="
                ),
            ),
        )
    )

    # line 4 (law (15))
    law = -_e(s.Gamma) * Y.T * z
    derived4 = V3dot - c2 * _dot(z, Y * tt) - c2 * _dot(z, z) - _dot(tt, Xi * law)
    paper4 = V3dot - c2 * _dot(z, Y * tt) + c2 * _dot(tt, Y.T * z) - c2 * _dot(z, z)
    pairs = _closed_pairs()
    true_corr = _V4(True).ddt(pairs).subs(property2)
    true_print = _V4(False).ddt(pairs).subs(property2)
    p4 = decide_identity(paper4, derived4)
    c4 = decide_identity(paper4, true_corr)
    unit = decide_identity(paper4.subs_scalars({c2: 1}), derived4.subs_scalars({c2: 1}))
    f4 = (c2 - 1) * _dot(tt, Y.T * z)
    out.append(
        GeneralStep(
            id="thm2-eq21-line4",
            kind=GENERAL,
            detail=_detail_block(
                "Law (15) dΘ̂/dt = −ΓYᵀz, ΞΓ = I; the residual with V4 as printed is "
                "(c2 − 1)Θ̃ᵀYᵀz; the corrected line is checked against dV4/dt computed from "
                "the closed loop (17)+(15) with Property 2."
            ),
            printed=_printed(p4),
            corrected=c4,
            residual_identified=_ident_check(p4, f4),
            residual_form=str(f4),
            extra={"holds_with_c2_equal_1": unit.holds},
            numeric=(
                NumericCase("eq21 line 4 printed", paper4, derived4, "!="),
                NumericCase("eq21 line 4 corrected (closed loop)", paper4, true_corr, "=="),
            ),
        )
    )

    # end to end
    target5 = V3dot_19 - c2 * _dot(z, z)
    e_print = decide_identity(true_print, target5)
    fe = (1 - c2) * _dot(tt, Y.T * z)
    out.append(
        GeneralStep(
            id="thm2-eq21-identity",
            kind=GENERAL,
            detail=_detail_block(
                "dV4/dt along (17)+(15) with Property 2, printed V4: residual (1 − c2)Θ̃ᵀYᵀz; "
                "corrected V4 (c2-weighted Θ̃ term) and Q' = PH + HᵀP: exact."
            ),
            printed=_printed(e_print),
            corrected=decide_identity(true_corr, target5),
            residual_identified=_ident_check(e_print, fe),
            residual_form=str(fe),
            numeric=(
                NumericCase("eq21 identity printed V4", true_print, target5, "!="),
                NumericCase("eq21 identity corrected V4", true_corr, target5, "=="),
            ),
        )
    )

    # line 5
    paper5 = V3dot_19 - c2 * _dot(z, z)
    rhs5 = paper4 - V3dot + V3dot_19
    out.append(
        GeneralStep(
            id="thm2-eq21-line5",
            kind=GENERAL,
            detail=_detail_block("Cross terms −c2zᵀYΘ̃ + c2Θ̃ᵀYᵀz cancel by the scalar transpose."),
            printed=decide_identity(paper5, rhs5),
            numeric=(NumericCase("eq21 line 5", paper5, rhs5, "=="),),
        )
    )

    # line 6 (Young): gap = (1/2ε)‖(P⊗I)ξ − εz‖²
    rhs6 = (
        -c1 / 2 * _dot(xi, T["Qc"] * xi)
        + _dot(xi, T["P2"] * xi) / (2 * eps)
        + eps / 2 * _dot(z, z)
        - c2 * _dot(z, z)
    )
    w = Pk * xi - eps * z
    sos = decide_identity(rhs6 - paper5, _dot(w, w) / (2 * eps))
    out.append(
        GeneralStep(
            id="thm2-eq21-line6",
            kind=GENERAL,
            detail=_detail_block(
                "gap = (1/2ε)‖(P⊗I)ξ − εz‖² as a block identity ((P⊗I)ᵀ(P⊗I) = P²⊗I); a "
                "squared norm is ≥ 0 in every dimension."
            ),
            printed=BlockDecision(sos.holds, sos.residual, "block normal form: sum-of-squares"),
            numeric=(
                NumericCase(
                    "eq21 line 6 gap = ‖·‖²/2ε", rhs6 - paper5, _dot(w, w) / (2 * eps), "=="
                ),
                NumericCase("eq21 line 6 gap ≥ 0", rhs6 - paper5, scalar(0), ">="),
            ),
        )
    )

    # line 7
    paper7 = -_dot(xi, (c1 / 2 * T["Qc"] - T["P2"] / (2 * eps)) * xi) - (c2 - eps / 2) * _dot(z, z)
    out.append(
        GeneralStep(
            id="thm2-eq21-line7",
            kind=GENERAL,
            detail=_detail_block("Regrouping."),
            printed=decide_identity(paper7, rhs6),
            numeric=(NumericCase("eq21 line 7", paper7, rhs6, "=="),),
        )
    )

    # line 8: identity general, Rayleigh bounds are the spectral theorem
    lam1, lamN = s.lam1, s.lamN
    paper8 = -(c1 * lam1 / 2 - lamN / (2 * eps)) * _dot(xi, xi) - (c2 - eps / 2) * _dot(z, z)
    gapmat = c1 / 2 * (T["Qc"] - lam1 * I_nN) + (lamN * I_nN - T["P2"]) / (2 * eps)
    ident = decide_identity(paper8 - paper7, _dot(xi, gapmat * xi))

    out.append(
        GeneralStep(
            id="thm2-eq21-line8",
            kind=INSTANCES,
            detail=(
                "The identity gap = ξᵀ[(c1/2)(Q'⊗I − λ1 I) + (1/2ε)(λN I − P²⊗I)]ξ is decided "
                "in the block algebra for all N, n (λ1, λN free symbols). That the gap is ≥ 0 "
                "for λ1 = λ1(Q'), λN = λN(P²) is the spectral theorem (Rayleigh quotient "
                "bounds, and spec(X⊗I_n) = spec(X)) -- a statement about eigenvalues, not an "
                "identity of the algebra; it is decided on instances only (a general symmetric "
                "2x2 matrix, the example's numbers in exact arithmetic) and corroborated "
                "numerically at N = 64."
            ),
            printed=BlockDecision(ident.holds, ident.residual, "block normal form (identity)"),
            unchecked="the Rayleigh bounds for symmetric Q', P² (spectral theorem; decided on "
            "instances only)",
            numeric=(
                NumericCase("eq21 line 8 identity", paper8 - paper7, _dot(xi, gapmat * xi), "=="),
                NumericCase(
                    "eq21 line 8 gap ≥ 0 at λ1(Q'), λN(P²)",
                    paper8 - paper7,
                    scalar(0),
                    ">=",
                    point=_spectral_point,
                ),
            ),
        )
    )
    return out


def _spectral_point(env: NumericEnv) -> dict:
    """Set λ1 = λ1(Q'), λN = λN(P²) (numerically) in the environment's scalars."""
    H, P = env.values["H"], env.values["P"]
    Q = P @ H + H.T @ P
    env.scalars[_S.lam1] = float(np.linalg.eigvalsh(Q)[0])
    env.scalars[_S.lamN] = float(np.linalg.eigvalsh(P @ P)[-1])
    return {}


def _g_gain_conditions() -> GeneralStep:
    s = _S
    lam1, lamN, d1, d2 = sp.symbols("lambda_1 lambda_N delta_1 delta_2", positive=True)
    c1, c2, eps = s.c1, s.c2, s.eps
    sub = {c1: lamN / (eps * lam1) + d1, c2: eps / 2 + d2}
    ok1 = sp.cancel((c1 * lam1 / 2 - lamN / (2 * eps)).xreplace(sub) - lam1 * d1 / 2) == 0
    ok2 = sp.cancel((c2 - eps / 2).xreplace(sub) - d2) == 0
    choice = {eps: 2 * lamN / (c1 * lam1), c2: 2 * lamN / (c1 * lam1)}
    m1 = sp.cancel((c1 - lamN / (eps * lam1)).xreplace(choice) - c1 / 2) == 0
    m2 = sp.cancel((c2 - eps / 2).xreplace(choice) - lamN / (c1 * lam1)) == 0
    return GeneralStep(
        id="thm2-gain-conditions",
        kind=GENERAL,
        detail=(
            "A statement in the scalars λ1, λN, ε, c1, c2 only (they do not depend on N, n, d "
            "as symbols), decided with sympy: c = threshold + δ gives coefficients λ1δ1/2 and "
            "δ2; the Example's numbers are instances (separate claim values)."
        ),
        printed=_scalar_decision(ok1 and ok2, "substitution c = threshold + δ (sympy cancel)"),
        extra={"c1_condition_vacuous": bool(m1 and m2)},
    )


_T2_UNCHECKED = (
    "Barbalat's lemma and its hypotheses (analytic, not algebraic: integrability from the "
    "strict bound, boundedness of ξ̇, ż)"
)


def _g_t2_conclusion() -> GeneralStep:
    s = _S
    T = _t2()
    x0 = sp.Symbol("x_0", real=True, nonzero=True)
    # V = x²/2 along ẋ = 0, x(t) = x0: V̇ = x ẋ = 0 ≤ 0 while x ≠ 0 (a scalar counterexample
    # to "V̇ ≤ 0 ⇒ x → 0", valid whatever the dimension)
    x = sp.Symbol("x", real=True)
    Vdot = (sp.diff(x**2 / 2, x) * 0).xreplace({x: x0})
    cex = Vdot == 0 and x0.is_nonzero
    xi_dot = decide_identity(_e(s.z) - s.c1 * T["Hk"] * _e(s.xi), T["dxi_closed"])
    lam1, lamN, d1, d2 = sp.symbols("lambda_1 lambda_N delta_1 delta_2", positive=True)
    sub = {s.c1: lamN / (s.eps * lam1) + d1, s.c2: s.eps / 2 + d2}
    a = sp.cancel((s.c1 * lam1 / 2 - lamN / (2 * s.eps)).xreplace(sub) - lam1 * d1 / 2) == 0
    b = sp.cancel((s.c2 - s.eps / 2).xreplace(sub) - d2) == 0
    corrected = _and(
        "ξ̇ = z − c1(H⊗I)ξ (block normal form) + strict coefficients (scalar)",
        xi_dot,
        _scalar_decision(a and b, "scalar"),
    )
    return GeneralStep(
        id="thm2-conclusion",
        kind=GENERAL,
        detail=_detail_block(
            "Algebraic parts decided for all N, n: ξ̇ = z − c1(H⊗I)ξ along the closed loop; "
            "the strict coefficients are scalar statements; the printed inference V̇ ≤ 0 ⇒ "
            "state → 0 is refuted by a scalar counterexample (valid in every dimension). "
            "Barbalat's lemma is an unchecked assumption."
        ),
        printed=_scalar_decision(not cex, "counterexample V = x²/2, ẋ = 0 (scalar)"),
        corrected=corrected,
        unchecked=_T2_UNCHECKED,
        numeric=(
            NumericCase(
                "ξ̇ along the closed loop",
                _e(s.z) - s.c1 * T["Hk"] * _e(s.xi),
                T["dxi_closed"],
                "==",
            ),
        ),
    )


def theorem2_general_steps() -> tuple[GeneralStep, ...]:
    """The general steps of Theorem 2, in the order of the instance steps.

    Returns
    -------
    tuple of GeneralStep
        One per step id of ``theorem2_steps()`` (every step has one), in that order.
    """
    return (
        _g_vstar(),
        _g_eq14(),
        _g_eq16_line1(),
        _g_eq16(),
        _g_eq17(),
        *_g_eq19(),
        *_g_eq21(),
        _g_gain_conditions(),
        _g_t2_conclusion(),
    )
