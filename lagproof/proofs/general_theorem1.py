"""Theorem 1 and Remarks 1-2 decided for all N agents and n joints.

The general decisions of the steps of :mod:`lagproof.proofs.theorem1` (Sect. 3.1):
the compact form of law (3) (index sums of ``H = L + B``, symbolic ``N`` and ``n``),
the definition of ``η``, the lines of eqs. (6), (8) (and its inequality, per component),
(9) and (10) (with the Hadamard/sgn lemma), ``V2 > 0`` and the conclusion; Remark 1
(scalar gains, law (11)) and Remark 2 (law (12), eq. (13), smoothness of the law).
Built from :mod:`lagproof.proofs.general_core`; :func:`theorem1_general_steps` returns
them in the order of ``theorem1_steps()`` (collected by
:func:`lagproof.proofs.general.general_steps`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp

from lagproof.proofs.blockalgebra import (
    BExpr,
    BlockDecision,
    NumericEnv,
    component_symbol,
    componentwise,
    decide_identity,
    decide_shape_general,
    kron_I,
    scalar,
)
from lagproof.proofs.core import decide_nonneg_cases
from lagproof.proofs.general_core import (
    _S,
    _SCALAR_NOTE,
    GENERAL,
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
    lemma_block_diagonal,
    lemma_hadamard_sgn,
)

__all__ = ["theorem1_general_steps"]


def _t1() -> dict[str, BExpr]:
    s = _S
    Hk, Pk = s.Hk, s.Pk
    K1, K2, Kt = _e(s.K1), _e(s.K2), _e(s.K1) + _e(s.K2)
    xi, dxi, r = _e(s.xi), _e(s.dxi), _e(s.r)
    out = {
        "Hk": Hk,
        "Pk": Pk,
        "Kt": Kt,
        "eta_xi": K2 * Hk * xi + dxi + K1 * Hk * xi,
        "eta_zeta": K2 * Hk * xi + r,
        "dxi_zeta": r - K1 * Hk * xi,
        "qd": dxi + _e(s.v0),
        "qdd": _e(s.ddxi) + _e(s.dv0),
        "V1": sp.Rational(1, 2) * _dot(xi, Pk * xi),
        "ftil": _e(s.fstar) - _e(s.fhat),
    }
    return out


def _law_compact(T: dict, eta_bracket: BExpr | None = None) -> BExpr:
    """Compact law (3): ``Cq̇ + G + Mv̇0 − Mβ[(K1+K2)(H⊗I)ξ + ξ̇] − MK3 h − F``."""
    s = _S
    M = _e(s.M)
    br = eta_bracket if eta_bracket is not None else T["Kt"] * T["Hk"] * _e(s.xi) + _e(s.dxi)
    return (
        _e(s.C) * T["qd"]
        + _e(s.G)
        + M * _e(s.dv0)
        - M * _e(s.beta) * br
        - M * _e(s.K3) * _e(s.h)
        - _e(s.F)
    )


def _opaque_t1(eta: BExpr) -> dict:
    """Numeric values of the Hadamard/sgn atoms from η (as defined in law (3))."""
    s = _S
    u = _e(s.Minv) * eta
    return {
        s.h: (lambda e: e * e * np.sign(e), (eta,)),
        s.t: (np.sign, (eta,)),
        s.W: (lambda x: x * np.sign(x), (u,)),
        s.F: (lambda fh, x: fh * np.sign(x), (_e(s.fhat), u)),
    }


def _g_law3_compact() -> GeneralStep:
    ix = _Index()
    i, j, k = ix.i, ix.j, ix.k
    Hxi = ix.Hxi_q()
    qi, qj, q0 = ix.q[i, k], ix.q[j, k], ix.q0[k]
    printed = sp.Sum(ix.a[i, j] * ((qi - qj) + ix.b[i] * (qi - q0)), (j, 1, ix.N))
    fixed = sp.Sum(ix.a[i, j] * (qi - qj), (j, 1, ix.N)) + ix.b[i] * (qi - q0)
    p_ok, p_res = _index_equal(printed, Hxi)
    c_ok, _ = _index_equal(fixed, Hxi)
    form = ix.b[i] * (ix.degree() - 1) * (qi - q0)
    ident, _ = _index_equal(p_res, form)
    method = "per-agent, per-joint index sums with symbolic N and n (sympy Sum)"
    return GeneralStep(
        id="thm1-law3-compact",
        kind=GENERAL,
        detail=(
            "Per agent i and joint k with symbolic N and n: [(H⊗I_n)ξ]_(i,k) = "
            "Σ_j Σ_l H_ij δ_kl ξ_(j,l) from H = L + B (l_ii = Σ_{m≠i} a_im, l_ij = −a_ij), "
            "compared with the bracket of law (3) as index sums over j = 1..N; residual "
            "b_i0(d_i − 1)(q_i − q0)_k identified exactly."
        ),
        printed=BlockDecision(p_ok, None, method),
        corrected=BlockDecision(c_ok, None, method),
        residual_identified=ident,
        residual_form="b_i0 (d_i − 1)(q_ik − q0_k), d_i = Σ_j a_ij",
    )


def _g_eta_def() -> GeneralStep:
    T = _t1()
    s = _S
    stacked = T["Kt"] * T["Hk"] * _e(s.xi) + _e(s.dxi)
    d = decide_identity(T["eta_xi"], stacked)
    bd, how = lemma_block_diagonal()
    dec = _and(f"block normal form + block-diagonal lemma ({how})", d, _scalar_decision(bd, how))
    return GeneralStep(
        id="thm1-eta-def",
        kind=GENERAL,
        detail=_detail_block(
            "η = K2(H⊗I)ξ + ξ̇ + K1(H⊗I)ξ = (K1+K2)(H⊗I)ξ + ξ̇; block i of it is "
            "(K1i + K2i)[(H⊗I)ξ]_i + ξ̇_i by the block-diagonal lemma [diag(D_i)v]_i = D_i v_i "
            "(index sums, symbolic N, n)."
        ),
        printed=dec,
        numeric=(NumericCase("η = (K1+K2)(H⊗I)ξ + ξ̇", T["eta_xi"], stacked, "=="),),
    )


def _g_eq6_line1() -> GeneralStep:
    T = _t1()
    s = _S
    xi = _e(s.xi)
    derived = T["V1"].ddt({s.xi: T["dxi_zeta"]})
    paper = _dot(xi, T["Pk"] * T["dxi_zeta"])
    return GeneralStep(
        id="thm1-eq6-line1",
        kind=GENERAL,
        detail=_detail_block("d/dt ½ξᵀ(P⊗I)ξ by the product rule; P symmetric."),
        printed=decide_identity(paper, derived),
        numeric=(NumericCase("eq6 line 1", paper, derived, "=="),),
    )


def _g_eq6_line2() -> GeneralStep:
    T = _t1()
    s = _S
    xi, r, K1 = _e(s.xi), _e(s.r), _e(s.K1)
    Pk, Hk = T["Pk"], T["Hk"]
    line1 = _dot(xi, Pk * (r - K1 * Hk * xi))
    PH = kron_I(s.P.expr * s.H.expr)
    paper = _dot(xi, Pk * r) - _dot(xi, K1 * PH * xi)
    fixed = _dot(xi, Pk * r) - _dot(xi, Pk * K1 * Hk * xi)
    p = decide_identity(paper, line1)
    comm = _dot(xi, (Pk * K1 - K1 * Pk) * Hk * xi)
    uniform = {s.K1: s.kappa * I_nN}
    u = decide_identity(paper.subs(uniform), line1.subs(uniform))
    return GeneralStep(
        id="thm1-eq6-line2",
        kind=GENERAL,
        detail=_detail_block(
            "The printed reordering leaves the residual ξᵀ[(P⊗I)K1 − K1(P⊗I)](H⊗I)ξ "
            "(identified exactly); "
            "with K1 = κI (agent-uniform scalar gain) it vanishes."
        ),
        printed=_printed(p),
        corrected=decide_identity(fixed, line1),
        residual_identified=_ident_check(p, comm),
        residual_form=str(comm),
        extra={"holds_for_uniform_K1": u.holds},
        numeric=(
            NumericCase("eq6 printed", paper, line1, "!="),
            NumericCase("eq6 corrected", fixed, line1, "=="),
            NumericCase("eq6 residual = commutator", paper - line1, comm, "=="),
        ),
    )


def _g_eq8_line1() -> GeneralStep:
    T = _t1()
    s = _S
    eta, ftil = T["eta_xi"], T["ftil"]
    V2 = T["V1"] + sp.Rational(1, 2) * _dot(eta, eta) + _dot(ftil, ftil) / (2 * s.gamma)
    pairs = {s.xi: _e(s.dxi), s.dxi: _e(s.ddxi), s.fhat: _e(s.dfhat)}
    true = V2.ddt(pairs)
    V1dot = T["V1"].ddt({s.xi: _e(s.dxi)})
    rdot = _e(s.ddxi) + _e(s.K1) * T["Hk"] * _e(s.dxi)
    dftil = -_e(s.dfhat)
    common = V1dot + _dot(eta, _e(s.K2) * T["Hk"] * _e(s.dxi) + rdot)
    paper = common - _dot(ftil, dftil) / s.gamma
    fixed = common + _dot(ftil, dftil) / s.gamma
    form = 2 * _dot(ftil, _e(s.dfhat)) / s.gamma
    return _misprint_step(
        "thm1-eq8-line1",
        "eq8 line 1",
        "Product rule on V2 (7); residual (2/γ)f̃ᵀ(d f̂/dt) identified.",
        paper,
        fixed,
        true,
        form,
    )


def _g_eq8_line2() -> GeneralStep:
    T = _t1()
    s = _S
    true = T["eta_xi"].ddt({s.xi: _e(s.dxi), s.dxi: _e(s.ddxi)})
    base = T["Kt"] * T["Hk"] * _e(s.dxi) - _e(s.dv0)
    paper, fixed = base + T["qd"], base + T["qdd"]
    form = T["qd"] - T["qdd"]
    return _misprint_step(
        "thm1-eq8-line2",
        "eq8 line 2",
        "η̇ by the product rule (constant gains); residual q̇ − q̈.",
        paper,
        fixed,
        true,
        form,
    )


def _g_eq8_line3() -> GeneralStep:
    T = _t1()
    s = _S
    rhs = -_e(s.C) * T["qd"] - _e(s.G) + _e(s.tau) + _e(s.f)
    lhs = _e(s.M) * (_e(s.Minv) * rhs)
    return GeneralStep(
        id="thm1-eq8-line3",
        kind=GENERAL,
        detail=_detail_block("M M⁻¹ = I."),
        printed=decide_identity(lhs, rhs),
        numeric=(NumericCase("eq4", lhs, rhs, "=="),),
    )


def _eq8_gaps() -> tuple[BExpr, BExpr]:
    """The gaps (rhs − lhs) of the inequality of (8), printed and corrected, with η = M u."""
    T = _t1()
    s = _S
    eta = _e(s.M) * _e(s.u)  # u = M⁻¹η ranges over all vectors (M invertible)
    ftil = T["ftil"]
    dftil = -_e(s.dfhat)
    Minv, tau, f, W, fh = _e(s.Minv), _e(s.tau), _e(s.f), _e(s.W), _e(s.fhat)
    common = _dot(eta, Minv * tau)
    lhs = _dot(eta, Minv * (tau + f))
    g = s.gamma
    gap_p = (common + _dot(W, fh) - _dot(ftil, fh - g * W) / g) - (lhs - _dot(ftil, dftil) / g)
    gap_c = (common + _dot(W, fh) - _dot(ftil, _e(s.dfhat) - g * W) / g) - (
        lhs + _dot(ftil, dftil) / g
    )
    return gap_p, gap_c


def _eq8_counterexample_point(g: sp.Expr, cex: Mapping[sp.Symbol, float]):
    """Embed the one-component counterexample of the printed gap in component 0 (others 0).

    ``cex`` (from the case split) fixes |u_k|, p_k, m_k, f̂_k, d f̂_k/dt and γ; the sign case
    is the one in which the summand is negative there.
    """
    sgn = sp.Symbol("s_k", real=True)
    byname = {str(k): float(v) for k, v in cex.items()}
    sign = (
        next((c for c in (-1, 0, 1) if float(g.xreplace({sgn: c, **dict(cex)})) < 0), None)
        if cex
        else None
    )

    def point(env: NumericEnv) -> dict:
        if sign is None:
            raise ValueError("no counterexample to embed")
        m = env.dim("nN")
        a, pp, qm = byname.get("abs_u", 0.0), byname.get("p_k", 0.0), byname.get("m_k", 0.0)
        comp = {
            "u": sign * a,
            "W": sign * sign * a,
            "f": (qm - pp) / 2,
            "f*": (qm + pp) / 2,
            "f̂": byname.get(str(component_symbol(_S.fhat)), 0.0),
            "ḟ̂": byname.get(str(component_symbol(_S.dfhat)), 0.0),
        }
        if "gamma" in byname:
            env.scalars[_S.gamma] = byname["gamma"]
        out = {}
        for nm, x in comp.items():
            v = np.zeros(m)
            v[0] = x
            out[nm] = v
        return out

    return point


def _eq8_component(gap: BExpr):
    """Per-component gap with u_k = s|u_k|, W_k = |u_k|, |f_k| <= f*_k as f = (m − p)/2."""
    s = _S
    sgn = sp.Symbol("s_k", real=True)
    a, pp, qm = sp.symbols("abs_u p_k m_k", nonnegative=True)
    defs = {
        s.u: sgn * a,
        s.W: sgn * a * sgn,  # W_k = u_k sgn(u_k)
        s.f: (qm - pp) / 2,
        s.fstar: (qm + pp) / 2,
    }
    g = componentwise(gap, defs)
    return g, sgn, [a, pp, qm]


def _g_eq8_inequality() -> GeneralStep:
    s = _S
    gap_p, gap_c = _eq8_gaps()
    target = _dot(_e(s.W), _e(s.fstar)) - _dot(_e(s.u), _e(s.f))
    block = decide_identity(gap_c, target)
    decs = {}
    comps = {}
    for name, gap in (("printed", gap_p), ("corrected", gap_c)):
        g, sgn, atoms = _eq8_component(gap)
        comps[name] = g
        zero_at_origin = (
            sp.expand(g.xreplace({x: 0 for x in g.free_symbols if x not in (s.gamma,)})) == 0
        )
        d = decide_nonneg_cases(
            lambda c, g=g, sgn=sgn: g.xreplace({sgn: c[0]}), [(-1,), (0,), (1,)], atoms
        )
        decs[name] = (d, zero_at_origin)
    dp, z0 = decs["printed"]
    dc, _ = decs["corrected"]
    if not dp.holds and (dp.counterexample is None or not z0):
        raise RuntimeError("eq. (8): printed gap undecided (no embeddable counterexample)")
    printed = BlockDecision(
        dp.holds,
        gap_p.simplified(),
        "block normal form of the gap + per-component case split sgn(u_k) ∈ {−1, 0, 1}: "
        + ("certificate" if dp.holds else "negative value in one component")
        + (
            " (the summand vanishes at a zero component, so the counterexample embeds in every "
            "N, n)"
            if z0 and not dp.holds
            else ""
        ),
    )
    corrected = BlockDecision(
        dc.holds and block.holds,
        None if block.holds else block.residual,
        "block normal form: gap = Wᵀf* − uᵀf (u = M⁻¹η) + per-component case split "
        "|u_k| f*_k − u_k f_k ≥ 0 given |f_k| ≤ f*_k",
    )
    point = _eq8_counterexample_point(comps["printed"], dp.counterexample or {})

    def constrained(env: NumericEnv) -> dict:
        f = env.values["f"]
        return {"f*": np.abs(f) + env.values["f*"] ** 2, "W": np.abs(env.values["u"])}

    return GeneralStep(
        id="thm1-eq8-inequality",
        kind=GENERAL,
        detail=(
            "The gap of the inequality is brought to normal form in the block algebra "
            "(η = Mu, u = M⁻¹η); corrected it is Wᵀf* − uᵀf, "
            + _SCALAR_NOTE
            + "; decided per component by the case split sgn(u_k) ∈ {−1, 0, 1} with "
            "|f_k| ≤ f*_k. The printed gap has a negative per-component value (a counterexample "
            "in one component, the others zero, for every N and n)."
        ),
        printed=printed,
        corrected=corrected,
        extra={
            "printed_component_gap": str(comps["printed"]),
            "corrected_component_gap": str(comps["corrected"]),
        },
        numeric=(
            NumericCase("eq8 corrected gap ≥ 0", gap_c, scalar(0), ">=", point=constrained),
            NumericCase("eq8 corrected gap = Wᵀf* − uᵀf", gap_c, target, "==", point=constrained),
            NumericCase(
                "eq8 printed gap < 0 (one-component counterexample)",
                gap_p,
                scalar(0),
                "<",
                point=point,
            ),
        ),
    )


def _g_eq9_law() -> GeneralStep:
    T = _t1()
    s = _S
    g = s.gamma
    bracket = -_dot(T["ftil"], _e(s.dfhat) - g * _e(s.W)) / g
    static = bracket.subs({s.dfhat: g * _e(s.dW), s.fhat: g * _e(s.W)})
    dynamic = bracket.subs({s.dfhat: g * _e(s.W)})
    p = decide_identity(static, scalar(0))
    comp = componentwise(static) if not p.holds else sp.Integer(0)
    nonzero_poly = sp.expand(comp) != 0
    method = "block normal form"
    if nonzero_poly:
        method += (
            f"; the per-component summand {sp.sstr(sp.factor(comp))} is a nonzero polynomial, "
            "so the term is nonzero for every N, n (one nonzero component)"
        )
    printed = BlockDecision(p.holds, p.residual, method)
    return GeneralStep(
        id="thm1-eq9-law",
        kind=GENERAL,
        detail=_detail_block(
            "With the printed static law the bracket is −(f* − γW)ᵀ(Ẇ − W) (nonzero per "
            "component); with d f̂/dt = γW it is 0."
        ),
        printed=printed,
        corrected=decide_identity(dynamic, scalar(0)),
        numeric=(
            NumericCase("eq9 printed term ≠ 0", static, scalar(0), "!="),
            NumericCase("eq9 corrected term = 0", dynamic, scalar(0), "=="),
        ),
    )


def _g_eq10_line1() -> GeneralStep:
    T = _t1()
    s = _S
    eta = T["eta_xi"]
    tau = _law_compact(T)
    V1dot = T["V1"].ddt({s.xi: _e(s.dxi)})
    g = s.gamma
    W = _e(s.W)
    line4 = (
        V1dot
        + _dot(
            eta,
            T["Kt"] * T["Hk"] * _e(s.dxi)
            + _e(s.Minv) * (-_e(s.C) * T["qd"] - _e(s.G) + tau)
            - _e(s.dv0),
        )
        + _dot(W, _e(s.fhat))
        - _dot(T["ftil"], _e(s.dfhat) - g * W) / g
    ).subs({s.dfhat: g * W})
    paper = (
        V1dot
        + _dot(eta, T["Kt"] * T["Hk"] * _e(s.dxi))
        - _dot(eta, _e(s.beta) * eta + _e(s.K3) * _e(s.h))
    )
    lem = lemma_hadamard_sgn().subs({s.u: _e(s.Minv) * eta})
    d = decide_identity(paper, line4, lemmas=(lem,))
    return GeneralStep(
        id="thm1-eq10-line1",
        kind=GENERAL,
        detail=_detail_block(
            "Opaque atoms h = η∘η∘sgn η, F = f̂∘sgn(M⁻¹η), W = (M⁻¹η)∘sgn(M⁻¹η); the only "
            "Hadamard fact used is the per-component lemma uᵀ(f̂∘s) = (u∘s)ᵀf̂ at u = M⁻¹η, "
            "i.e. ηᵀM⁻¹F = Wᵀf̂ (" + _SCALAR_NOTE + ")."
        ),
        printed=d,
        numeric=(NumericCase("eq10 line 1", paper, line4, "==", opaque=_opaque_t1(eta)),),
    )


def _line_after_law(printed_V1: bool, k3: BExpr | None) -> BExpr:
    T = _t1()
    s = _S
    xi, r, K1 = _e(s.xi), _e(s.r), _e(s.K1)
    Pk, Hk = T["Pk"], T["Hk"]
    eta = T["eta_zeta"]
    if printed_V1:
        V1dot = _dot(xi, Pk * r) - _dot(xi, K1 * kron_I(s.P.expr * s.H.expr) * xi)
    else:
        V1dot = _dot(xi, Pk * (r - K1 * Hk * xi))
    out = V1dot + _dot(eta, T["Kt"] * Hk * T["dxi_zeta"]) - _dot(eta, _e(s.beta) * eta)
    return out - k3 if k3 is not None else out


def _abd(corrected: bool) -> tuple[BExpr, BExpr, BExpr]:
    """A, B, D of Theorem 1 (printed, or with the first term of A corrected)."""
    s = _S
    T = _t1()
    Hk, Pk = T["Hk"], T["Pk"]
    K1, K2, beta, Kt = _e(s.K1), _e(s.K2), _e(s.beta), T["Kt"]
    first = Pk * K1 * Hk if corrected else K1 * kron_I(s.P.expr * s.H.expr)
    A = first + Hk.T * K2 * (Kt * Hk) * K1 * Hk + Hk.T * K2 * beta * K2 * Hk
    B = -Pk - Hk.T * K2 * (Kt * Hk) + Hk.T * K1 * (Hk.T * Kt) + 2 * Hk.T * K2 * beta
    D = beta - Kt * Hk
    return A, B, D


def _zeta_phi_zeta(corrected: bool) -> BExpr:
    s = _S
    A, B, D = _abd(corrected)
    xi, r = _e(s.xi), _e(s.r)
    h = sp.Rational(1, 2)
    return (
        _dot(xi, h * (A + A.T) * xi)
        + _dot(xi, h * B * r)
        + _dot(r, h * B.T * xi)
        + _dot(r, h * (D + D.T) * r)
    )


def _g_eq10_line2() -> GeneralStep:
    T = _t1()
    s = _S
    xi, r, K1, K2 = _e(s.xi), _e(s.r), _e(s.K1), _e(s.K2)
    Pk, Hk, Kt = T["Pk"], T["Hk"], T["Kt"]
    eta = T["eta_zeta"]
    k3 = _dot(eta, _e(s.K3) * _e(s.h))
    prev = _line_after_law(True, k3)
    row = (K2 * Hk * xi + r).T
    quad = (
        _dot(xi, Pk * r)
        - _dot(xi, K1 * kron_I(s.P.expr * s.H.expr) * xi)
        + row * (Kt * Hk) * (r - K1 * Hk * xi)
        - row * _e(s.beta) * (K2 * Hk * xi + r)
    )
    printed_k3 = _e(s.K3) * _dot(eta, _e(s.h))
    p = decide_shape_general(printed_k3.shape, ("1", "1"), "the term −K3 ηᵀ(η∘η∘sgn η)")
    fixed = quad - k3
    return GeneralStep(
        id="thm1-eq10-line2",
        kind=GENERAL,
        detail=_detail_block(
            "Printed: −K3ηᵀ(…) is an nN x nN matrix in a scalar sum (type check with symbolic "
            "sizes: nN ≠ 1 for every N ≥ 2). Corrected line decided in normal form."
        ),
        printed=p,
        corrected=decide_identity(fixed, prev),
        numeric=(NumericCase("eq10 line 2 corrected", fixed, prev, "==", opaque=_opaque_t1(eta)),),
    )


def _g_eq10_line3() -> GeneralStep:
    s = _S
    T = _t1()
    true = _line_after_law(False, None)
    printed_prev = _line_after_law(True, None)
    paper = -_zeta_phi_zeta(False)
    fixed = -_zeta_phi_zeta(True)
    xi = _e(s.xi)
    comm = _dot(xi, (T["Pk"] * _e(s.K1) - _e(s.K1) * T["Pk"]) * T["Hk"] * xi)
    fp = decide_identity(paper, printed_prev)
    return _misprint_step(
        "thm1-eq10-line3",
        "eq10 −ζᵀΦζ",
        "−ζᵀΦζ expanded with the printed and the corrected A (B, D as printed); the "
        "only residual is the eq. (6) commutator ξᵀ[(P⊗I)K1 − K1(P⊗I)](H⊗I)ξ.",
        paper,
        fixed,
        true,
        comm,
        extra={"follows_from_printed_previous_line": fp.holds},
        more=(NumericCase("eq10 from printed previous line", paper, printed_prev, "=="),),
    )


def _v2_positive() -> tuple[BlockDecision, tuple[NumericCase, ...]]:
    s = _S
    T = _t1()
    Hk, Pk, K2 = T["Hk"], T["Pk"], _e(s.K2)
    xi, r = _e(s.xi), _e(s.r)
    S11 = Pk + Hk.T * K2 * K2 * Hk
    S12 = Hk.T * K2
    form_l = _dot(xi, S11 * xi) + _dot(xi, S12 * r) + _dot(r, S12.T * xi) + _dot(r, r)
    eta = T["eta_zeta"]
    form_r = 2 * T["V1"] + _dot(eta, eta)
    schur_l = S11 - S12 * S12.T
    d = _and(
        "block normal form (quadratic form + Schur complement)",
        decide_identity(form_l, form_r),
        decide_identity(schur_l, Pk),
    )
    cases = (
        NumericCase("2V1 + ηᵀη = ζᵀSζ", form_l, form_r, "=="),
        NumericCase("Schur complement S11 − S12S12ᵀ = P⊗I", schur_l, Pk, "=="),
    )
    return d, cases


def _g_v2_positive() -> GeneralStep:
    d, cases = _v2_positive()
    return GeneralStep(
        id="thm1-v2-positive",
        kind=GENERAL,
        detail=_detail_block(
            "2V1 + ηᵀη = ζᵀSζ and S11 − S12S12ᵀ = P⊗I as block identities (S ≻ 0 iff "
            "P⊗I ≻ 0 is the Schur-complement theorem, as in the instance check)."
        ),
        printed=d,
        numeric=cases,
    )


_T1_UNCHECKED = (
    "Barbalat's lemma and its hypotheses (analytic, not algebraic: Φ ≻ 0, integrability of "
    "‖ζ‖², boundedness of ζ̇, existence of Filippov solutions)"
)


def _g_t1_conclusion() -> GeneralStep:
    s = _S
    T = _t1()
    xi, dxi, K1, Hk = _e(s.xi), _e(s.dxi), _e(s.K1), T["Hk"]
    r_def = dxi + K1 * Hk * xi
    paper_r = dxi + Hk * xi
    p = decide_identity(paper_r, r_def)
    form = (I_nN - K1) * Hk * xi
    xi_dot = decide_identity(T["dxi_zeta"].subs({s.r: r_def}), dxi)
    pd, _ = _v2_positive()
    corrected = _and("ξ̇ = r − K1(H⊗I)ξ + V2 positive definite (block normal form)", xi_dot, pd)
    return GeneralStep(
        id="thm1-conclusion",
        kind=GENERAL,
        detail=_detail_block(
            "Algebraic parts decided for all N, n: the printed r relation has residual "
            "(I − K1)(H⊗I)ξ; ξ̇ = r − K1(H⊗I)ξ; V1 + ½ηᵀη positive definite in ζ. The analytic "
            "convergence argument (Barbalat) is an unchecked assumption, for every size."
        ),
        printed=_printed(p),
        corrected=corrected,
        unchecked=_T1_UNCHECKED,
        residual_identified=_ident_check(p, form),
        residual_form=str(form),
        numeric=(
            NumericCase("printed r relation", paper_r, r_def, "!="),
            NumericCase("ξ̇ from r", T["dxi_zeta"].subs({s.r: r_def}), dxi, "=="),
        ),
    )


def _scalar_gains() -> dict:
    s = _S
    return {
        s.K1: s.kappa * I_nN,
        s.K2: s.kappa * I_nN,
        s.K3: s.kappa * I_nN,
        s.beta: s.b * I_nN,
    }


def _g_remark1() -> list[GeneralStep]:
    s = _S
    k, b = s.kappa, s.b
    H, P = s.H.expr, s.P.expr
    Hk = s.Hk
    A_r = k * kron_I(P * H) + 2 * k**3 * kron_I(H.T * H * H) + k**2 * b * kron_I(H.T * H)
    B_r = -s.Pk - 2 * k**2 * kron_I(H.T * H) + 2 * k**2 * kron_I(H.T * H.T) + 2 * k * b * Hk.T
    D_r = b * I_nN - 2 * k * Hk
    sc = _scalar_gains()
    Ap, Bp, Dp = (X.subs(sc) for X in _abd(False))
    Ac = _abd(True)[0].subs(sc)
    out = []
    for name, rem, gen in (("A", A_r, Ap), ("B", B_r, Bp), ("D", D_r, Dp)):
        d = decide_identity(rem, gen)
        extra = {}
        cases = [NumericCase(f"Remark 1 {name}", rem, gen, "==")]
        if name == "A":
            extra["equals_corrected_A"] = decide_identity(rem, Ac).holds
            cases.append(NumericCase("Remark 1 A = corrected A", rem, Ac, "=="))
        out.append(
            GeneralStep(
                id=f"rem1-{name.lower()}",
                kind=GENERAL,
                detail=_detail_block(
                    f"Theorem 1's {name} with K1 = K2 = K3 = κI, β = bI substituted, against "
                    f"Remark 1's {name} written with lifted products ((HᵀH²)⊗I etc.)."
                ),
                printed=d,
                extra=extra,
                numeric=tuple(cases),
            )
        )
    out.append(_g_law11())
    return out


def _g_law11() -> GeneralStep:
    s = _S
    T = _t1()
    k, b = s.kappa, s.b
    M = _e(s.M)
    printed = decide_shape_general(("nN", "1"), ("n", "1"), "sgn(M⁻¹η) (stacked) in f̂_i∘sgn(M⁻¹η)")

    def law11(bracket: BExpr) -> BExpr:
        return (
            _e(s.C) * T["qd"]
            + _e(s.G)
            + M * _e(s.dv0)
            - M * b * (2 * k * bracket + _e(s.dxi))
            - M * k * _e(s.h)
            - _e(s.F)
        )

    compact = _law_compact(T).subs(_scalar_gains())
    law = decide_identity(law11(T["Hk"] * _e(s.xi)), compact)
    bd, how = lemma_block_diagonal()
    corrected = _and(
        f"block normal form + block-diagonal lemma ({how})", law, _scalar_decision(bd, how)
    )
    kept = decide_identity(law11(_e(s.brk)), compact)
    kept_form = -2 * k * b * M * (_e(s.brk) - T["Hk"] * _e(s.xi))
    return GeneralStep(
        id="rem1-law11",
        kind=GENERAL,
        detail=_detail_block(
            "Printed: f̂_i (n entries) ∘ sgn(M⁻¹η) (nN entries) is ill-typed for every "
            "N ≥ 2 (symbolic sizes). Corrected: the stacked law (11) equals the compact law "
            "(3) at K1 = K2 = K3 = κI, β = bI; its blocks are the per-agent laws by the "
            "block-diagonal lemma (so sgn(M⁻¹η)_i = sgn(M_i⁻¹η_i)). With the printed bracket "
            "ρ the residual is −2κb M(ρ − (H⊗I)ξ), ρ − (H⊗I)ξ as in thm1-law3-compact."
        ),
        printed=printed,
        corrected=corrected,
        extra={"bracket_error_kept": (not kept.holds) and _ident_check(kept, kept_form)},
        numeric=(
            NumericCase(
                "law (11) = compact law (3) at scalar gains",
                law11(T["Hk"] * _e(s.xi)),
                compact,
                "==",
            ),
        ),
    )


def _g_remark2() -> list[GeneralStep]:
    s = _S
    T = _t1()
    eta = T["eta_xi"]
    Minv = _e(s.Minv)

    def law12(Gterm: BExpr) -> BExpr:
        return (
            _e(s.C) * T["qd"]
            + Gterm
            + _e(s.M) * _e(s.dv0)
            - _e(s.M) * _e(s.beta) * (T["Kt"] * T["Hk"] * _e(s.xi) + _e(s.dxi))
            - _e(s.M) * _e(s.K3) * _e(s.t)
            - _e(s.F)
        )

    def closed(tau: BExpr) -> BExpr:
        return Minv * (-_e(s.C) * T["qd"] - _e(s.G) + tau) - _e(s.dv0)

    target = -_e(s.beta) * eta - _e(s.K3) * _e(s.t) - Minv * _e(s.F)
    p = decide_identity(closed(law12(_e(s.g))), target)
    law = GeneralStep(
        id="rem2-law12",
        kind=GENERAL,
        detail=_detail_block("Closed loop of law (12); printed g leaves M⁻¹(g − G)."),
        printed=_printed(p),
        corrected=decide_identity(closed(law12(_e(s.G))), target),
        residual_identified=_ident_check(p, Minv * (_e(s.g) - _e(s.G))),
        residual_form=str(Minv * (_e(s.g) - _e(s.G))),
        numeric=(
            NumericCase("law (12) printed", closed(law12(_e(s.g))), target, "!="),
            NumericCase("law (12) corrected", closed(law12(_e(s.G))), target, "=="),
        ),
    )
    # (13): the shape of the printed term; −ηᵀK3 sgn(η) ≤ 0 per component; rest of (10)
    etaz = T["eta_zeta"]
    printed13 = decide_shape_general(
        (_e(s.K3) * _dot(etaz, _e(s.t))).shape, ("1", "1"), "the term −K3 ηᵀsgn(η)"
    )
    e_, a = sp.Symbol("s_k", real=True), sp.Symbol("abs_eta", nonnegative=True)
    # for any vector η (atom η): ηᵀK3 sgn(η) per component, η_k = s_k |η_k|, sgn(η_k) = s_k
    g = componentwise(_dot(_e(s.eta), _e(s.K3) * _e(s.t)), {s.eta: e_ * a, s.t: e_})
    nonneg = decide_nonneg_cases(lambda c: g.xreplace({e_: c[0]}), [(-1,), (0,), (1,)], [a])
    k3t = _dot(etaz, _e(s.K3) * _e(s.t))
    rest = decide_identity(_line_after_law(False, k3t), -_zeta_phi_zeta(True) - k3t)
    corrected13 = _and(
        "per-component case split (ηᵀK3 sgn η = Σ_k k3_k|η_k| ≥ 0) + block normal form of "
        "(10) with law (12)",
        _scalar_decision(nonneg.holds, "case split"),
        rest,
    )
    eq13 = GeneralStep(
        id="rem2-eq13",
        kind=GENERAL,
        detail=(
            "Printed term −K3ηᵀsgn(η) is nN x nN (type check, symbolic sizes). Corrected: "
            "ηᵀK3 sgn(η) = Σ_k k3_k η_k sgn(η_k), " + _SCALAR_NOTE + " (case split per "
            "component); the rest of (10) with law (12) decided in the block algebra."
        ),
        printed=printed13,
        corrected=corrected13,
        numeric=(
            NumericCase("eq13 ηᵀK3 sgn η ≥ 0", k3t, scalar(0), ">=", opaque=_opaque_t1(etaz)),
            NumericCase(
                "eq13 bound with law (12)",
                _line_after_law(False, k3t),
                -_zeta_phi_zeta(True) - k3t,
                "==",
                opaque=_opaque_t1(etaz),
            ),
        ),
    )
    # smoothness: one component of the law
    x = sp.Symbol("x", real=True)
    fh = sp.Symbol("fh", positive=True)
    d1 = sp.diff(x**2 * sp.sign(x), x)
    c1_ok = sp.limit(d1, x, 0, "-") == sp.limit(d1, x, 0, "+")
    jump = sp.limit(fh * sp.sign(x), x, 0, "+") - sp.limit(fh * sp.sign(x), x, 0, "-")
    smooth = GeneralStep(
        id="rem2-smoothness",
        kind=GENERAL,
        detail=(
            "Per-component scalar statement (the law acts componentwise): x² sgn(x) is C¹, "
            "but component k of −f̂∘sgn(M⁻¹η) jumps by 2f̂_k across (M⁻¹η)_k = 0; one "
            "discontinuous component makes the stacked law discontinuous for every N and n."
        ),
        printed=_scalar_decision(
            bool(c1_ok) and sp.simplify(jump) == 0, "one-sided limits (sympy), one component"
        ),
        extra={"jump": str(jump)},
    )
    return [law, eq13, smooth]


def theorem1_general_steps() -> tuple[GeneralStep, ...]:
    """The general steps of Theorem 1 and Remarks 1-2, in the order of the instance steps.

    Returns
    -------
    tuple of GeneralStep
        One per step id of ``theorem1_steps()`` (every step has one), in that order.
    """
    return (
        _g_law3_compact(),
        _g_eta_def(),
        _g_eq6_line1(),
        _g_eq6_line2(),
        _g_eq8_line1(),
        _g_eq8_line2(),
        _g_eq8_line3(),
        _g_eq8_inequality(),
        _g_eq9_law(),
        _g_eq10_line1(),
        _g_eq10_line2(),
        _g_eq10_line3(),
        _g_v2_positive(),
        _g_t1_conclusion(),
        *_g_remark1(),
        *_g_remark2(),
    )
