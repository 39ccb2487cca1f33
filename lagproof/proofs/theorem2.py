"""Machine check of the Theorem 2 proof (Sect. 3.2, eqs. (14)-(21)).

The closed loop of law (14) with adaptation (15) is re-derived on concrete
symbolic matrices: ``N`` agents, ``n`` joints, ``d`` parameters per agent,
symmetric ``P``, symmetric inertia blocks ``M_i`` with symmetric ``Ṁ_i``,
Property 2 as the substitution ``C_i = (Ṁ_i − S_i)/2`` with ``S_i`` skew,
Property 3 as the substitution ``G = YΘ − M v̇* − C v*``, general regressor
blocks ``Y_i`` and ``Γ_i = Ξ_i^{-1}`` with ``Ξ_i`` symmetric.  Variables::

    ξ = q − 1⊗q0,  v* = v0 − c1 (H⊗I) ξ,  z = q̇ − v*,  Θ̃ = Θ − Θ̂.

:func:`theorem2_steps` returns one :class:`~lagproof.proofs.core.StepCheck` per
displayed step; :func:`gain_conditions` evaluates the gain conditions of
Theorem 2 for given ``H``, ``P``, ``ε``, ``c1``, ``c2`` (Example 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from lagproof.proofs.core import (
    Decision,
    StepCheck,
    SymbolicNetwork,
    block_diag,
    ddt,
    decide_equal,
    decide_psd_2x2,
    decide_sos,
    dot,
    general_matrix,
    identify_residual,
    kron,
    leader_symbols,
    round6,
    sym_matrix,
    symbol_vector,
)

__all__ = [
    "GainConditions",
    "Theorem2Symbols",
    "gain_conditions",
    "rayleigh_bracket",
    "theorem2_steps",
    "theorem2_symbols",
]


def _skew(name: str, k: int) -> sp.Matrix:
    S = sp.zeros(k, k)
    for i in range(k):
        for j in range(i + 1, k):
            s = sp.Symbol(f"{name}{i + 1}{j + 1}", real=True)
            S[i, j], S[j, i] = s, -s
    return S


class Theorem2Symbols:
    """The symbolic objects of the Theorem 2 proof for one size ``(N, n, d)``.

    Every entry is a sympy symbol (``m = nN`` stacked joints, ``dN`` stacked
    parameters); Properties 2 and 3 enter as substitutions, not as assumptions.

    Parameters
    ----------
    N, n, d : int
        Number of agents, joints per agent and parameters per agent (``1 <= d <= 3``).

    Attributes
    ----------
    net : SymbolicNetwork
        The network: ``H = L + B`` from symbolic weights, symmetric ``P``, and the
        lifted ``Hk = H⊗I_n``, ``Pk = P⊗I_n``.
    d : int
        Parameters per agent.
    c1, c2, eps : sympy.Symbol
        Gains of law (14) and the analysis (positive), Young's parameter ``ε``.
    xi, dxi, z, dz : sympy.Matrix, shape (m, 1)
        ``ξ = q − 1⊗q0``, ``z = q̇ − v*`` and free symbols for their derivatives.
    q0, dq0, ddq0, v0, dv0 : sympy.Matrix
        Leader signals (``n x 1``) and ``v0 = 1⊗q̇0``, ``v̇0 = 1⊗q̈0`` (``m x 1``).
    M, Minv, Md : sympy.Matrix, shape (m, m)
        Block-diagonal inertia (symmetric blocks), its inverse and ``Ṁ`` (symmetric).
    C : sympy.Matrix, shape (m, m)
        ``(Ṁ − S)/2`` with ``S`` block-diagonal skew (Property 2).
    Y : sympy.Matrix, shape (m, dN)
        Block-diagonal general regressor blocks ``Y_i``.
    theta, theta_hat, dtheta_tilde : sympy.Matrix, shape (dN, 1)
        ``Θ``, ``Θ̂`` and a free symbol for ``dΘ̃/dt``.
    Xi, Gamma : sympy.Matrix, shape (dN, dN)
        Block-diagonal symmetric ``Ξ`` and ``Γ = Ξ⁻¹`` of law (15).
    Mblocks, Mdblocks : list of sympy.Matrix
        The ``n x n`` blocks of ``M`` and ``Ṁ``.

    Raises
    ------
    ValueError
        ``d`` outside ``1..3``.
    """

    def __init__(self, N: int, n: int, d: int) -> None:
        if not 1 <= d <= 3:
            raise ValueError(f"d must be 1..3, got {d}")
        net = SymbolicNetwork(N, n)
        self.net = net
        self.d = d
        self.c1, self.c2, self.eps = sp.symbols("c1 c2 epsilon", positive=True)
        self.xi = symbol_vector("xi", N, n, real=True)
        self.dxi = symbol_vector("dxi", N, n, real=True)
        self.z = symbol_vector("z", N, n, real=True)
        self.dz = symbol_vector("dz", N, n, real=True)
        for name, value in leader_symbols(net).items():
            setattr(self, name, value)
        Mb = [sym_matrix(f"m{i + 1}_", n, real=True) for i in range(N)]
        Mdb = [sym_matrix(f"md{i + 1}_", n, real=True) for i in range(N)]
        Sb = [_skew(f"s{i + 1}_", n) for i in range(N)]
        self.M = block_diag(Mb)
        self.Minv = block_diag([B.inv() for B in Mb])
        self.Md = block_diag(Mdb)
        self.C = block_diag([(A - B) / 2 for A, B in zip(Mdb, Sb, strict=True)])  # Property 2
        self.Y = block_diag([general_matrix(f"y{i + 1}_", n, d) for i in range(N)])
        self.theta = symbol_vector("th", N, d, real=True)
        self.theta_hat = symbol_vector("thh", N, d, real=True)
        self.dtheta_tilde = symbol_vector("dtht", N, d, real=True)
        Xb = [sym_matrix(f"x{i + 1}_", d, real=True) for i in range(N)]
        self.Xi = block_diag(Xb)
        self.Gamma = block_diag([B.inv() for B in Xb])
        self.Mblocks = Mb
        self.Mdblocks = Mdb

    @property
    def theta_tilde(self) -> sp.Matrix:
        """``Θ̃ = Θ − Θ̂``."""
        return self.theta - self.theta_hat

    @property
    def vstar(self) -> sp.Matrix:
        """Compact ``v* = −c1(H⊗I)ξ + v0``."""
        return -self.c1 * self.net.Hk * self.xi + self.v0

    @property
    def dvstar(self) -> sp.Matrix:
        """``v̇* = −c1(H⊗I)ξ̇ + v̇0``."""
        return -self.c1 * self.net.Hk * self.dxi + self.dv0

    @property
    def G_property3(self) -> sp.Matrix:
        """Property 3 with ``(ξ, ξ̇) = (v*, v̇*)`` solved for ``G``: ``G = YΘ − M v̇* − C v*``."""
        return self.Y * self.theta - self.M * self.dvstar - self.C * self.vstar

    @property
    def dz_closed(self) -> sp.Matrix:
        """eq. (17): ``ż = −M⁻¹Cz − M⁻¹YΘ̃ − M⁻¹z``."""
        return self.Minv * (-self.C * self.z - self.Y * self.theta_tilde - self.z)

    @property
    def dxi_closed(self) -> sp.Matrix:
        """``ξ̇ = z + v* − v0 = z − c1(H⊗I)ξ``."""
        return self.z + self.vstar - self.v0

    def Q(self, reading: str) -> sp.Matrix:
        """``Q`` of Sect. 2 (``"HP+PH^T"``) or the one (19) needs (``"PH+H^TP"``)."""
        H, P = self.net.H, self.net.P
        if reading == "HP+PH^T":
            return H * P + P * H.T
        if reading == "PH+H^TP":
            return P * H + H.T * P
        raise ValueError(f"reading must be 'HP+PH^T' or 'PH+H^TP', got {reading!r}")

    def V3(self) -> sp.Expr:
        """eq. (18)."""
        return sp.Rational(1, 2) * dot(self.xi, self.net.Pk * self.xi)

    def V4(self, *, corrected: bool) -> sp.Expr:
        """eq. (20); corrected: the Θ̃ term weighted by ``c2`` like the ``z`` term."""
        w = self.c2 if corrected else sp.Integer(1)
        tt = self.theta_tilde
        return (
            self.V3() + self.c2 / 2 * dot(self.z, self.M * self.z) + w / 2 * dot(tt, self.Xi * tt)
        )

    def pairs(self, closed: bool) -> dict:
        """Time derivatives of the state symbols (closed loop (17)+(15), or free symbols)."""
        p = {}
        p.update(zip(self.xi, self.dxi_closed if closed else self.dxi, strict=True))
        p.update(zip(self.z, self.dz_closed if closed else self.dz, strict=True))
        p.update(
            {
                a: b
                for A, B in zip(self.Mblocks, self.Mdblocks, strict=True)
                for a, b in zip(A, B, strict=True)
                if a.is_Symbol
            }
        )
        # Θ constant; Θ̂ evolves: dΘ̂/dt = −(dΘ̃/dt); law (15): dΘ̂/dt = −ΓYᵀz
        dth_hat = -self.Gamma * self.Y.T * self.z if closed else -self.dtheta_tilde
        p.update(zip(self.theta_hat, dth_hat, strict=True))
        return p


@lru_cache(maxsize=4)
def theorem2_symbols(N: int = 2, n: int = 2, d: int = 2) -> Theorem2Symbols:
    """Cached :class:`Theorem2Symbols`.

    Parameters
    ----------
    N, n, d : int
        Number of agents, joints per agent and parameters per agent (``1 <= d <= 3``).

    Returns
    -------
    Theorem2Symbols
        Cached per ``(N, n, d)`` (``lru_cache``), so it is shared between callers and
        must not be mutated.
    """
    return Theorem2Symbols(N, n, d)


# ---------------------------------------------------------------------------------------
# steps
# ---------------------------------------------------------------------------------------


def step_vstar(S: Theorem2Symbols) -> StepCheck:
    """v_i* = q̇0 − c1[Σ_j a_ij(q_i − q_j) + b_i0(q_i − q0)] stacks to −c1(H⊗I)ξ + v0.

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm2-vstar-compact`` (``v_i*`` and its compact form in the proof of
        Theorem 2): the stacked ``v_i*`` against ``−c1(H⊗I)ξ + v0``.
    """
    net = S.net
    q = S.xi + net.ones_kron(S.q0)
    blocks = []
    for i in range(int(net.N)):
        qi = net.agent(q, i)
        s = sp.zeros(int(net.n), 1)
        for j in range(int(net.N)):
            s += net.a[i, j] * (qi - net.agent(q, j))
        blocks.append(S.dq0 - S.c1 * (s + net.b[i] * (qi - S.q0)))
    return StepCheck(
        id="thm2-vstar-compact",
        paper_ref="Sect. 3.2, v_i* and its compact form in the proof of Theorem 2",
        statement="v* = −c1(H⊗I)ξ + v0.",
        paper_line=r"v^*=-c_1(H\otimes I_n)\xi+v_0",
        derived_line=r"v_i^*=\dot q_0-c_1\big[\sum_j a_{ij}(q_i-q_j)+b_{i0}(q_i-q_0)\big]",
        printed=decide_equal(sp.Matrix.vstack(*blocks), S.vstar),
        notes="Here b_i0 is outside the sum, so the compact form is exact (contrast "
        "thm1-law3-compact).",
    )


def step_eq16_line1(S: Theorem2Symbols) -> StepCheck:
    """System (1) with τ = YΘ̂ − z in the variables z: Mż + M v̇* + Cz + Cv* + G = YΘ̂ − z.

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm2-eq16-line1`` (before eq. (16)): the printed ``Mv*`` fails with the
        residual ``M(v* − v̇*)`` identified; ``Mv̇*`` holds.
    """
    G = sp.Matrix(symbol_vector("g", S.net.N, S.net.n, real=True))
    qd, qdd = S.z + S.vstar, S.dz + S.dvstar
    true_lhs = S.M * qdd + S.C * qd + G
    paper_lhs = S.M * S.dz + S.M * S.vstar + S.C * S.z + S.C * S.vstar + G
    fixed_lhs = S.M * S.dz + S.M * S.dvstar + S.C * S.z + S.C * S.vstar + G
    p = decide_equal(paper_lhs, true_lhs)
    ident = identify_residual(p, S.M * (S.vstar - S.dvstar))
    return StepCheck(
        id="thm2-eq16-line1",
        paper_ref="Sect. 3.2, proof of Theorem 2, before eq. (16)",
        statement="With q̇ = z + v*, system (1) under τ = YΘ̂ − z reads Mż + Mv* + Cz + Cv* + G "
        "= YΘ̂ − z.",
        paper_line=r"M\dot z+Mv^*+Cz+Cv^*+G=Y\hat\Theta-z",
        derived_line=r"M\dot z+M\dot v^*+Cz+Cv^*+G=Y\hat\Theta-z",
        printed=p,
        corrected=decide_equal(fixed_lhs, true_lhs),
        residual_form=r"M(v^*-\dot v^*)",
        residual_identified=ident,
        correction="M v* → M v̇* (q̈ = ż + v̇*)",
        notes="Residual M(v* − v̇*). The Mv* is as printed in the available text; may be a "
        "lost overdot (the check decides on the text as given).",
    )


def step_eq16(S: Theorem2Symbols) -> StepCheck:
    """eq. (16): Mż + Cz = −YΘ̃ − z, using Property 3 at (v*, v̇*).

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm2-eq16`` (eq. (16)): ``Mż + Cz = −YΘ̃ − z`` with ``G`` from Property 3.
    """
    G = S.G_property3
    # ż solved from the corrected line: M ż = YΘ̂ − z − M v̇* − C z − C v* − G
    Mdz = S.Y * S.theta_hat - S.z - S.M * S.dvstar - S.C * S.z - S.C * S.vstar - G
    return StepCheck(
        id="thm2-eq16",
        paper_ref="Sect. 3.2, eq. (16)",
        statement="Mż + Cz = −YΘ̃ − z.",
        paper_line=r"M\dot z+Cz=-Y\tilde\Theta-z",
        derived_line=r"M\dot z=Y\hat\Theta-z-M\dot v^*-Cz-Cv^*-G,\ "
        r"G=Y\Theta-M\dot v^*-Cv^*",
        printed=decide_equal(Mdz + S.C * S.z, -S.Y * S.theta_tilde - S.z),
        notes="Property 3 with ξ_i = v_i*; the regressor needs v̇_i*, i.e. the neighbours' "
        "velocities q̇_j (unlike law (3)).",
    )


def step_eq17(S: Theorem2Symbols) -> StepCheck:
    """eq. (17) is (16) solved for ż, with q̇ = z + v*.

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm2-eq17`` (eq. (17)): the printed ``ż`` solves (16).
    """
    lhs = S.M * S.dz_closed + S.C * S.z
    return StepCheck(
        id="thm2-eq17",
        paper_ref="Sect. 3.2, eq. (17)",
        statement="ż = −M⁻¹Cz − M⁻¹YΘ̃ − M⁻¹z solves (16).",
        paper_line=r"\dot z=-M^{-1}Cz-M^{-1}Y\tilde\Theta-M^{-1}z",
        derived_line=r"M\dot z+Cz=-Y\tilde\Theta-z",
        printed=decide_equal(lhs, -S.Y * S.theta_tilde - S.z, rational=True),
        notes="(17) is not closed without the parameter dynamics (15).",
    )


def step_eq19(S: Theorem2Symbols) -> list[StepCheck]:
    """The four lines of (19).

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    list of StepCheck
        ``thm2-eq19-line1`` to ``thm2-eq19-line4`` (eq. (19)); line 4 fails with
        ``Q = HP + PHᵀ`` of Sect. 2 and holds with ``Q' = PH + HᵀP`` (residual identified).
    """
    net = S.net
    Pk, Hk = net.Pk, net.Hk
    xi, z = S.xi, S.z
    true = ddt(S.V3(), dict(zip(xi, S.dxi_closed, strict=True)))
    lines = [
        (
            dot(xi, Pk * (z + S.vstar - S.v0)),
            r"\xi^T(P\otimes I_n)\dot\xi=\xi^T(P\otimes I_n)(z+v^*-v_0)",
        ),
        (
            dot(xi, Pk * z) + dot(xi, Pk * (-S.c1 * Hk * xi)),
            r"\xi^T(P\otimes I_n)z+\xi^T(P\otimes I_n)(-c_1(H\otimes I_n)\xi)",
        ),
        (
            dot(xi, Pk * z) - S.c1 * dot(xi, kron(net.P * net.H, sp.eye(int(net.n))) * xi),
            r"\xi^T(P\otimes I_n)z-c_1\xi^T[(PH)\otimes I_n]\xi",
        ),
    ]
    out = []
    for k, (expr, latex) in enumerate(lines, start=1):
        out.append(
            StepCheck(
                id=f"thm2-eq19-line{k}",
                paper_ref=f"Sect. 3.2, eq. (19), line {k}",
                statement=f"Line {k} of (19) equals dV3/dt along ξ̇ = z + v* − v0.",
                paper_line=latex,
                derived_line=r"\dot V_3=\xi^T(P\otimes I_n)(z-c_1(H\otimes I_n)\xi)",
                printed=decide_equal(expr, true),
            )
        )
    In = sp.eye(int(net.n))
    half = sp.Rational(1, 2)
    printed = dot(xi, Pk * z) - half * S.c1 * dot(xi, kron(S.Q("HP+PH^T"), In) * xi)
    fixed = dot(xi, Pk * z) - half * S.c1 * dot(xi, kron(S.Q("PH+H^TP"), In) * xi)
    p = decide_equal(printed, true)
    ident = identify_residual(
        p, half * S.c1 * dot(xi, kron(S.Q("PH+H^TP") - S.Q("HP+PH^T"), In) * xi)
    )
    out.append(
        StepCheck(
            id="thm2-eq19-line4",
            paper_ref="Sect. 3.2, eq. (19), line 4; Q of Sect. 2",
            statement="c1 ξᵀ[(PH)⊗I]ξ = ½ c1 ξᵀ(Q⊗I)ξ with Q = HP + PHᵀ (Sect. 2).",
            paper_line=r"\xi^T(P\otimes I_n)z-\tfrac12c_1\xi^T(Q\otimes I_n)\xi,\ Q=HP+PH^T",
            derived_line=r"\xi^T(P\otimes I_n)z-\tfrac12c_1\xi^T(Q'\otimes I_n)\xi,\ Q'=PH+H^TP",
            printed=p,
            corrected=decide_equal(fixed, true),
            residual_form=r"\tfrac12c_1\xi^T[(PH+H^TP-HP-PH^T)\otimes I_n]\xi",
            residual_identified=ident,
            correction="Q = HP + PHᵀ → Q' = PH + HᵀP (Lyapunov inequality for H, not Hᵀ); such a "
            "P exists too: if HP + PHᵀ > 0 then P⁻¹ satisfies P⁻¹H + HᵀP⁻¹ > 0",
            notes="Residual ½c1 ξᵀ[(HP + PHᵀ − PH − HᵀP)⊗I]ξ, zero when P commutes with H (e.g. "
            "P = pI as in Example 2). The text after (19) says 'first term of V̇1' for V̇3.",
        )
    )
    return out


def _V4_true(S: Theorem2Symbols, corrected: bool, closed: bool) -> sp.Expr:
    return ddt(S.V4(corrected=corrected), S.pairs(closed))


def step_eq21(S: Theorem2Symbols, example: tuple | None = None) -> list[StepCheck]:
    """Every line of eq. (21).

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).
    example : tuple (H, P), optional
        Numbers; adds the exact eigenvalue bracket of :func:`rayleigh_bracket` to the
        decision of the last line (and says so in its scope).

    Returns
    -------
    list of StepCheck
        ``thm2-eq21-line1`` to ``thm2-eq21-line8`` (the lines of eq. (21), line 6 being
        Young's inequality), with ``thm2-eq21-identity`` (eqs. (15), (17), (20), (21)
        end to end) after line 4.
    """
    net = S.net
    Pk = net.Pk
    xi, z, Y, M, C, Md, Xi = S.xi, S.z, S.Y, S.M, S.C, S.Md, S.Xi
    c1, c2, eps = S.c1, S.c2, S.eps
    tt = S.theta_tilde
    dtt = S.dtheta_tilde
    half = sp.Rational(1, 2)
    In = sp.eye(int(net.n))
    Qc = kron(S.Q("PH+H^TP"), In)
    V3dot = ddt(S.V3(), dict(zip(xi, S.dxi_closed, strict=True)))
    V3dot_19 = dot(xi, Pk * z) - half * c1 * dot(xi, Qc * xi)  # (19), corrected Q
    out = []

    # line 1: V̇4 = V̇3 + c2 zᵀMż + (c2/2) zᵀṀz   (free ż, dΘ̃/dt)
    true1 = ddt(S.V4(corrected=False), S.pairs(False))
    V3dot_free = ddt(S.V3(), dict(zip(xi, S.dxi, strict=True)))
    paper1 = V3dot_free + c2 * dot(z, M * S.dz) + c2 / 2 * dot(z, Md * z)
    p1 = decide_equal(paper1, true1)
    out.append(
        StepCheck(
            id="thm2-eq21-line1",
            paper_ref="Sect. 3.2, eq. (21), line 1",
            statement="dV4/dt = V̇3 + c2 zᵀMż + (c2/2) zᵀṀz.",
            paper_line=r"\dot V_4=\dot V_3+c_2z^TM\dot z+\tfrac{c_2}2z^T\dot Mz",
            derived_line=r"\dot V_4=\dot V_3+c_2z^TM\dot z+\tfrac{c_2}2z^T\dot Mz"
            r"+\tilde\Theta^T\Xi\dot{\tilde\Theta}",
            printed=p1,
            corrected=decide_equal(paper1 + dot(tt, Xi * dtt), true1),
            residual_form=r"-\tilde\Theta^T\Xi\dot{\tilde\Theta}",
            residual_identified=identify_residual(p1, -dot(tt, Xi * dtt)),
            correction="add + Θ̃ᵀΞ dΘ̃/dt (it reappears in line 2)",
            notes="Residual −Θ̃ᵀΞ dΘ̃/dt.",
        )
    )

    # line 2: substitute (17), split with Ṁ − 2C
    line1c = V3dot + c2 * dot(z, M * S.dz_closed) + c2 / 2 * dot(z, Md * z) + dot(tt, Xi * dtt)
    paper2 = (
        V3dot
        + c2 / 2 * dot(z, (Md - 2 * C) * z)
        + c2 * dot(z, M * S.Minv * (-C * z - Y * tt - z))
        + c2 * dot(z, C * z)
        + dot(tt, Xi * dtt)
    )
    out.append(
        StepCheck(
            id="thm2-eq21-line2",
            paper_ref="Sect. 3.2, eq. (21), line 2",
            statement="Substituting ż from (17) and adding/subtracting c2 zᵀCz.",
            paper_line=r"=\dot V_3+\tfrac{c_2}2z^T(\dot M-2C)z+c_2z^TM[-M^{-1}Cz"
            r"-M^{-1}Y\tilde\Theta-M^{-1}z]+c_2z^TCz+\tilde\Theta^T\Xi\dot{\tilde\Theta}",
            derived_line=r"\text{line 1 (corrected) with } \dot z \text{ from (17)}",
            printed=decide_equal(paper2, line1c, rational=True),
        )
    )

    # line 3: Property 2 (C = (Ṁ − S)/2 already substituted) — sign of the Θ̃ term
    paper3 = V3dot - c2 * dot(z, Y * tt) - c2 * dot(z, z) - dot(tt, Xi * dtt)
    fixed3 = V3dot - c2 * dot(z, Y * tt) - c2 * dot(z, z) - dot(tt, Xi * (-dtt))
    p3 = decide_equal(paper3, paper2, rational=True)
    out.append(
        StepCheck(
            id="thm2-eq21-line3",
            paper_ref="Sect. 3.2, eq. (21), line 3",
            statement="Property 2 removes zᵀ(Ṁ − 2C)z; the Θ̃ term is −Θ̃ᵀΞ dΘ̃/dt.",
            paper_line=r"=\dot V_3-c_2z^TY\tilde\Theta-c_2z^Tz-\tilde\Theta^T\Xi\dot{\tilde\Theta}",
            derived_line=r"=\dot V_3-c_2z^TY\tilde\Theta-c_2z^Tz-\tilde\Theta^T\Xi\dot{\hat\Theta}",
            printed=p3,
            corrected=decide_equal(fixed3, paper2, rational=True),
            residual_form=r"-2\tilde\Theta^T\Xi\dot{\tilde\Theta}",
            residual_identified=identify_residual(p3, -2 * dot(tt, Xi * dtt), rational=True),
            correction="−Θ̃ᵀΞ dΘ̃/dt → +Θ̃ᵀΞ dΘ̃/dt = −Θ̃ᵀΞ dΘ̂/dt (dΘ̃/dt = −dΘ̂/dt)",
            notes="Residual −2Θ̃ᵀΞ dΘ̃/dt.",
        )
    )

    # line 4: adaptive law (15) dΘ̂/dt = −ΓYᵀz, Γ = Ξ⁻¹
    law = -S.Gamma * Y.T * z
    derived4 = V3dot - c2 * dot(z, Y * tt) - c2 * dot(z, z) - dot(tt, Xi * law)
    paper4 = V3dot - c2 * dot(z, Y * tt) + c2 * dot(tt, Y.T * z) - c2 * dot(z, z)
    true_corr = _V4_true(S, corrected=True, closed=True)
    true_print = _V4_true(S, corrected=False, closed=True)
    p4 = decide_equal(paper4, derived4, rational=True)
    c4 = decide_equal(paper4, true_corr, rational=True)
    unit_c2 = decide_equal(paper4.xreplace({c2: 1}), derived4.xreplace({c2: 1}), rational=True)
    out.append(
        StepCheck(
            id="thm2-eq21-line4",
            paper_ref="Sect. 3.2, eq. (21), line 4; adaptive law (15); V4 (20)",
            statement="With (15), −Θ̃ᵀΞ dΘ̂/dt = c2 Θ̃ᵀYᵀz, so the cross terms cancel.",
            paper_line=r"=\dot V_3-c_2z^TY\tilde\Theta+c_2\tilde\Theta^TY^Tz-c_2z^Tz",
            derived_line=r"=\dot V_3-c_2z^TY\tilde\Theta+\tilde\Theta^TY^Tz-c_2z^Tz\quad"
            r"(\text{with }V_4\text{ as printed})",
            printed=p4,
            corrected=c4,
            residual_form=r"(c_2-1)\,\tilde\Theta^TY^Tz",
            residual_identified=identify_residual(p4, (c2 - 1) * dot(tt, Y.T * z), rational=True),
            correction="weight the parameter term of V4 by c2: V4 = V3 + (c2/2)zᵀMz + "
            "(c2/2)Θ̃ᵀΞΘ̃ (law (15) unchanged); equivalently keep V4 and use dΘ̂/dt = −c2ΓYᵀz, "
            "or take c2 = 1",
            notes=(
                "Residual (c2 − 1)Θ̃ᵀYᵀz: with V4 as printed and law (15) as printed, the cross "
                "terms −c2zᵀYΘ̃ + Θ̃ᵀYᵀz = (1 − c2)zᵀYΘ̃ do not cancel for c2 ≠ 1 (as in Example "
                f"2). With c2 = 1 the printed line holds: {unit_c2.holds}. The sign of (15) "
                "is right; the corrected line is checked against dV4/dt computed directly from the "
                "closed loop (17)+(15)."
            ),
            extra={"holds_with_c2_equal_1": unit_c2.holds},
        )
    )

    # end-to-end identity along the closed loop
    target5 = V3dot_19 - c2 * dot(z, z)
    e_print = decide_equal(true_print, target5, rational=True)
    e_corr = decide_equal(true_corr, target5, rational=True)
    out.append(
        StepCheck(
            id="thm2-eq21-identity",
            paper_ref="Sect. 3.2, eqs. (17), (15), (20), (21) end to end",
            statement="Along (17)+(15), dV4/dt = ξᵀ(P⊗I)z − ½c1ξᵀ(Q⊗I)ξ − c2zᵀz exactly.",
            paper_line=r"\dot V_4=\xi^T(P\otimes I_n)z-\tfrac12c_1\xi^T(Q\otimes I_n)\xi-c_2z^Tz",
            derived_line=r"\tfrac{d}{dt}\big[V_3+\tfrac{c_2}2z^TMz+\tfrac{c_2}2\tilde\Theta^T\Xi"
            r"\tilde\Theta\big]=\xi^T(P\otimes I_n)z-\tfrac12c_1\xi^T(Q'\otimes I_n)\xi-c_2z^Tz",
            printed=e_print,
            corrected=e_corr,
            residual_form=r"(1-c_2)\,\tilde\Theta^TY^Tz",
            residual_identified=identify_residual(
                e_print, (1 - c2) * dot(tt, Y.T * z), rational=True
            ),
            correction="V4 with (c2/2)Θ̃ᵀΞΘ̃ and Q' = PH + HᵀP (thm2-eq21-line4, thm2-eq19-line4)",
            notes="With the printed V4 the residual is (1 − c2) zᵀYΘ̃, sign-indefinite.",
        )
    )

    # line 5: the cancellation
    paper5 = V3dot_19 - c2 * dot(z, z)
    out.append(
        StepCheck(
            id="thm2-eq21-line5",
            paper_ref="Sect. 3.2, eq. (21), line 5",
            statement="The cross terms cancel and V̇3 is replaced by (19).",
            paper_line=r"=\xi^T(P\otimes I_n)z-\tfrac12c_1\xi^T(Q\otimes I_n)\xi-c_2z^Tz",
            derived_line=r"-c_2z^TY\tilde\Theta+c_2\tilde\Theta^TY^Tz=0",
            printed=decide_equal(paper5, paper4 - V3dot + V3dot_19),
            notes="Follows from the printed line 4 (scalar transpose) with V̇3 from (19) (Q' as in "
            "thm2-eq19-line4).",
        )
    )

    # line 6: Young's inequality
    lhs6 = paper5
    rhs6 = (
        -c1 / 2 * dot(xi, Qc * xi)
        + dot(xi, kron(net.P**2, In) * xi) / (2 * eps)
        + eps / 2 * dot(z, z)
        - c2 * dot(z, z)
    )
    w = Pk * xi - eps * z
    out.append(
        StepCheck(
            id="thm2-eq21-line6",
            paper_ref="Sect. 3.2, eq. (21), line 6 (Young's inequality)",
            statement="ξᵀ(P⊗I)z ≤ (1/2ε)ξᵀ(P²⊗I)ξ + (ε/2)zᵀz.",
            paper_line=r"\le-\tfrac{c_1}2\xi^T(Q\otimes I_n)\xi+\tfrac1{2\epsilon}\xi^T(P^2\otimes "
            r"I_n)\xi+\tfrac\epsilon2z^Tz-c_2z^Tz",
            derived_line=r"\text{gap}=\tfrac1{2\epsilon}\|(P\otimes I_n)\xi-\epsilon z\|^2\ge0",
            printed=decide_sos(rhs6 - lhs6, [(1 / (2 * eps), e) for e in w], rational=True),
            notes="Sum-of-squares certificate; uses P symmetric ((P⊗I)ᵀ(P⊗I) = P²⊗I).",
        )
    )

    # line 7: regrouping
    paper7 = -dot(xi, (c1 / 2 * Qc - kron(net.P**2, In) / (2 * eps)) * xi) - (c2 - eps / 2) * dot(
        z, z
    )
    out.append(
        StepCheck(
            id="thm2-eq21-line7",
            paper_ref="Sect. 3.2, eq. (21), line 7",
            statement="Regrouping into two quadratic forms.",
            paper_line=r"=-\xi^T[\tfrac{c_1}2(Q\otimes I_n)-\tfrac1{2\epsilon}(P^2\otimes I_n)]\xi"
            r"-z^T(c_2-\tfrac\epsilon2)z",
            derived_line=r"\text{line 6}",
            printed=decide_equal(paper7, rhs6, rational=True),
        )
    )

    # line 8: Rayleigh bounds: gap = ξᵀ[(c1/2)(Q − λ1 I) + (1/2ε)(λN I − P²)]⊗I ξ
    lam1, lamN = sp.symbols("lambda_1 lambda_N", real=True)
    m = net.m
    paper8 = -(c1 * lam1 / 2 - lamN / (2 * eps)) * dot(xi, xi) - (c2 - eps / 2) * dot(z, z)
    gapmat = c1 / 2 * (Qc - lam1 * sp.eye(m)) + (lamN * sp.eye(m) - kron(net.P**2, In)) / (2 * eps)
    ident = decide_equal(paper8 - paper7, dot(xi, gapmat * xi), rational=True)
    # instance of the spectral theorem for a general symmetric 2x2 matrix
    x, y, w_ = sp.symbols("x y w", real=True)
    Sg = sp.Matrix([[x, y], [y, w_]])
    rad = sp.sqrt(((x - w_) / 2) ** 2 + y**2)
    lo = decide_psd_2x2(Sg - ((x + w_) / 2 - rad) * sp.eye(2))
    hi = decide_psd_2x2(((x + w_) / 2 + rad) * sp.eye(2) - Sg)
    checks = [ident.holds, lo.holds, hi.holds]
    example_text = ""
    if example is not None:
        br = rayleigh_bracket(*example)
        checks.append(br.holds)
        example_text = (
            f" For the example's H and P, with exact rational arithmetic: Q' − ℓ1 I ≻ 0 and "
            f"uN I − P² ≻ 0 (Sylvester's criterion) for the rationals ℓ1 = {br.lambda1_lo} "
            f"and uN = {br.lambdaN_hi}, and rational vectors show Q' − (ℓ1 + δ)I and "
            f"(uN − δ)I − P² indefinite (δ = {br.delta}), so ℓ1 ≤ λ1(Q') ≤ ℓ1 + δ and "
            f"uN − δ ≤ λN(P²) ≤ uN: {br.holds}."
        )
    ok = Decision(
        all(checks),
        ident.residual,
        "identity + 2x2 spectral instance"
        + (" + exact example bracket" if example is not None else ""),
    )
    out.append(
        StepCheck(
            id="thm2-eq21-line8",
            paper_ref="Sect. 3.2, eq. (21), last line",
            statement="ξᵀ(Q⊗I)ξ ≥ λ1(Q)‖ξ‖² and ξᵀ(P²⊗I)ξ ≤ λN(P²)‖ξ‖².",
            paper_line=r"\le-\big(\tfrac{c_1\lambda_1(Q)}2-\tfrac{\lambda_N(P^2)}{2\epsilon}\big)"
            r"\|\xi\|_2^2-\big(c_2-\tfrac\epsilon2\big)\|z\|_2^2",
            derived_line=r"\text{gap}=\xi^T\big[\tfrac{c_1}2(Q-\lambda_1I)+\tfrac1{2\epsilon}"
            r"(\lambda_NI-P^2)\big]\otimes I_n\,\xi\ge0",
            printed=ok,
            notes=(
                "Decided symbolically: the gap between line 7 and line 8 is the quadratic form "
                "ξᵀ[(c1/2)(Q' − λ1 I) + (1/2ε)(λN I − P²)]⊗I ξ, with λ1, λN free symbols. That "
                "this form is ⪰ 0 for λ1 = λ1(Q'), λN = λN(P²) is the spectral theorem for "
                "symmetric matrices (Q' and P² are symmetric by construction), taken as the "
                "assumption of the general step, not decided here; it is decided for a general "
                "symmetric 2x2 matrix (det = 0, trace ≥ 0 of S − λ_min I and λ_max I − S)."
                + example_text
            ),
            scope="network (identity); 2x2 symbolic matrix (spectral instance)"
            + (
                "; the example's numbers in exact rational arithmetic (eigenvalue bracket)"
                if example is not None
                else ""
            ),
        )
    )
    return out


#: Width of the rational eigenvalue brackets of :func:`rayleigh_bracket`.
BRACKET_DELTA = sp.Rational(1, 10**6)


@dataclass(frozen=True)
class RayleighBracket:
    """Exact rational brackets of ``λ1(Q')`` and ``λN(P²)`` (eq. (21), last line).

    Attributes
    ----------
    lambda1_lo, lambdaN_hi : sympy.Rational
        ``Q' − lambda1_lo I ≻ 0`` and ``lambdaN_hi I − P² ≻ 0`` (Sylvester's criterion).
    delta : sympy.Rational
        ``Q' − (lambda1_lo + delta) I`` and ``(lambdaN_hi − delta) I − P²`` are shown
        indefinite by a rational vector, so both eigenvalues are within ``delta``.
    holds : bool
        All four exact checks passed.
    """

    lambda1_lo: sp.Rational
    lambdaN_hi: sp.Rational
    delta: sp.Rational
    holds: bool


def _to_rational(name: str, A) -> sp.Matrix:
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} has non-finite entries")
    # the decimal string of each float: the printed data are short decimals
    return sp.Matrix(A.shape[0], A.shape[1], lambda i, j: sp.Rational(repr(float(A[i, j]))))


def _sylvester_pd(S: sp.Matrix) -> bool:
    """Exact positive definiteness of a rational symmetric matrix (leading minors > 0)."""
    return all(S[:k, :k].det() > 0 for k in range(1, S.rows + 1))


def _rational_vector(v: np.ndarray) -> sp.Matrix:
    return sp.Matrix([sp.Rational(round(float(x) * 10**9), 10**9) for x in v])


def rayleigh_bracket(H, P, delta: sp.Rational = BRACKET_DELTA) -> RayleighBracket:
    """Bracket ``λ1(Q')``, ``Q' = PH + HᵀP``, and ``λN(P²)`` in exact rational arithmetic.

    This connects the symbols ``λ1``, ``λN`` of the last line of eq. (21) to a
    concrete ``H`` and ``P``: ``Q' − ℓ I ⪰ 0`` is proved for a rational ``ℓ`` at most
    ``delta`` below ``λ1(Q')`` (and likewise for ``P²``).

    Parameters
    ----------
    H, P : array_like (N, N)
        Finite; ``P`` symmetric (exactly, after conversion to rationals).
    delta : sympy.Rational
        Bracket width (positive).

    Returns
    -------
    RayleighBracket
        The rational bounds ``lambda1_lo`` (of ``λ1(Q')``) and ``lambdaN_hi`` (of
        ``λN(P²)``), ``delta``, and ``holds`` (all four exact checks passed).

    Raises
    ------
    ValueError
        Non-square, non-finite or mismatched ``H``/``P``, non-symmetric ``P``, ``delta <= 0``.
    """
    Hr, Pr = _to_rational("H", H), _to_rational("P", P)
    if Hr.shape != Pr.shape:
        raise ValueError(f"P must have the shape of H {Hr.shape}, got {Pr.shape}")
    if Pr != Pr.T:
        raise ValueError("P must be symmetric")
    delta = sp.Rational(delta)
    if not delta > 0:
        raise ValueError(f"delta must be positive, got {delta}")
    Q, P2 = Pr * Hr + Hr.T * Pr, Pr * Pr
    N = Hr.rows
    I = sp.eye(N)
    wq, Vq = np.linalg.eigh(np.array(Q, dtype=float))
    wp, Vp = np.linalg.eigh(np.array(P2, dtype=float))
    scale = 10**9
    lo = sp.Rational(int(np.floor(wq[0] * scale)) - 1, scale)
    hi = sp.Rational(int(np.ceil(wp[-1] * scale)) + 1, scale)
    vq, vp = _rational_vector(Vq[:, 0]), _rational_vector(Vp[:, -1])
    ok = (
        _sylvester_pd(Q - lo * I)
        and _sylvester_pd(hi * I - P2)
        and (vq.T * (Q - (lo + delta) * I) * vq)[0, 0] < 0
        and (vp.T * ((hi - delta) * I - P2) * vp)[0, 0] < 0
    )
    return RayleighBracket(lo, hi, delta, bool(ok))


@dataclass(frozen=True)
class GainConditions:
    """Theorem 2's gain conditions evaluated for numbers (Example 2).

    Attributes
    ----------
    lambda1_Q : dict
        ``λ1(Q)`` for ``Q = HP + PHᵀ`` and ``Q' = PH + HᵀP``.
    c1_threshold, c2_threshold : float
        ``λN(P²)/(ε λ1(Q'))`` and ``ε/2``.
    printed_conditions_hold : bool
        ``c1 > c1_threshold`` and ``c2 > c2_threshold``.
    sharp_margin : float
        ``λ_min(2 c1 c2 Q' − P²)``: the exact condition for dV4/dt (corrected) to be
        negative definite is ``sharp_margin > 0``.
    product_threshold : float
        ``λN(P²)/(2 λ1(Q'))``: some ``ε`` satisfies both printed conditions iff
        ``c1 c2`` exceeds it.
    c1_threshold_c2_1 : float
        ``λN(P²)/(2 λ1(Q'))``: the best bound on ``c1`` if the printed ``V4`` is kept and
        ``c2 = 1`` is forced (``ε → 2``).
    """

    lambda1_Q: dict
    c1_threshold: float
    c2_threshold: float
    printed_conditions_hold: bool
    sharp_margin: float
    product_threshold: float
    c1_threshold_c2_1: float


def gain_conditions(H, P, eps: float, c1: float, c2: float) -> GainConditions:
    """Evaluate the gain conditions after (21) (numbers rounded to 6 significant digits).

    Parameters
    ----------
    H, P : array_like, shape (N, N)
        ``H = L + B`` and the symmetric positive definite ``P``.
    eps, c1, c2 : float
        Young's parameter and the gains, all positive.

    Returns
    -------
    GainConditions
        Thresholds of the printed conditions, whether they hold, and the sharp margin
        ``λ_min(2 c1 c2 Q' − P²)`` of the corrected bound.

    Raises
    ------
    ValueError
        On bad shapes, non-symmetric or non-PD ``P``, nonpositive scalars, or when
        ``Q' = PH + HᵀP`` is not positive definite.
    """
    from lagproof.lmi import lyapunov_matrix, theorem2_threshold

    H = np.asarray(H, dtype=float)
    P = np.asarray(P, dtype=float)
    if H.ndim != 2 or H.shape[0] != H.shape[1]:
        raise ValueError(f"H must be square, got shape {H.shape}")
    if P.shape != H.shape:
        raise ValueError(f"P must have the shape of H {H.shape}, got {P.shape}")
    for name, A in (("H", H), ("P", P)):
        if not np.all(np.isfinite(A)):
            raise ValueError(f"{name} has non-finite entries")
    if not np.allclose(P, P.T):
        raise ValueError("P must be symmetric")
    if np.linalg.eigvalsh(P)[0] <= 0:
        raise ValueError("P must be positive definite")
    for name, v in (("eps", eps), ("c1", c1), ("c2", c2)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be positive, got {v}")
    # lmi's "PH" is Q' = PH + HᵀP (what (19) needs), "HP" is Q = HP + PHᵀ (Sect. 2)
    Qs = {"HP+PH^T": lyapunov_matrix(P, H, "HP"), "PH+H^TP": lyapunov_matrix(P, H, "PH")}
    lam = {k: float(np.linalg.eigvalsh(v)[0]) for k, v in Qs.items()}
    if lam["PH+H^TP"] <= 0:
        raise ValueError("Q' = PH + H^T P is not positive definite for this P")
    thr = theorem2_threshold(P, H, eps, which="PH", c1=c1, c2=c2)
    lamN = thr.lambda_max_P2
    sharp = float(np.linalg.eigvalsh(2 * c1 * c2 * Qs["PH+H^TP"] - P @ P)[0])
    return GainConditions(
        lambda1_Q={k: round6(v) for k, v in lam.items()},
        c1_threshold=round6(thr.threshold),
        c2_threshold=round6(eps / 2),
        printed_conditions_hold=bool(thr.c1_ok and thr.c2_ok),
        sharp_margin=round6(sharp),
        product_threshold=round6(lamN / (2 * lam["PH+H^TP"])),
        c1_threshold_c2_1=round6(lamN / (2 * lam["PH+H^TP"])),
    )


def step_gain_conditions(S: Theorem2Symbols) -> StepCheck:
    """c1 > λN(P²)/(ελ1(Q)), c2 > ε/2 make both coefficients positive; every c1 > 0 works.

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm2-gain-conditions`` (after eq. (21); Example 2): the implication from
        the gain conditions to positive coefficients, and ``extra["c1_condition_vacuous"]``
        (for every ``c1 > 0`` some ``ε``, ``c2`` satisfy both conditions).
    """
    lam1, lamN, d1, d2 = sp.symbols("lambda_1 lambda_N delta_1 delta_2", positive=True)
    c1, c2, eps = S.c1, S.c2, S.eps
    coef_xi = c1 * lam1 / 2 - lamN / (2 * eps)
    coef_z = c2 - eps / 2
    # c1 = threshold + δ1, c2 = ε/2 + δ2: coefficients are λ1 δ1/2 and δ2 (positive symbols)
    sub = {c1: lamN / (eps * lam1) + d1, c2: eps / 2 + d2}
    pos_xi = decide_equal(coef_xi.xreplace(sub), lam1 * d1 / 2, rational=True)
    pos_z = decide_equal(coef_z.xreplace(sub), d2)
    # vacuity: for ANY c1 > 0, ε = c2 = 2λN/(c1 λ1) satisfy both conditions with margins
    choice = {eps: 2 * lamN / (c1 * lam1), c2: 2 * lamN / (c1 * lam1)}
    m1 = decide_equal((c1 - lamN / (eps * lam1)).xreplace(choice), c1 / 2, rational=True)
    m2 = decide_equal((c2 - eps / 2).xreplace(choice), lamN / (c1 * lam1), rational=True)
    ok = Decision(pos_xi.holds and pos_z.holds, pos_xi.residual, "substitution c = threshold + δ")
    vacuous = m1.holds and m2.holds
    return StepCheck(
        id="thm2-gain-conditions",
        paper_ref="Sect. 3.2, after eq. (21); Example 2",
        statement="c1 > λN(P²)/(ελ1(Q)) and c2 > ε/2 make dV4/dt negative definite.",
        paper_line=r"c_1>\frac{\lambda_N(P^2)}{\varepsilon\lambda_1(Q)},\quad "
        r"c_2>\frac\varepsilon2",
        derived_line=r"\tfrac{c_1\lambda_1}2-\tfrac{\lambda_N}{2\varepsilon}=\tfrac{\lambda_1\delta_1}"
        r"2>0,\ c_2-\tfrac\varepsilon2=\delta_2>0",
        printed=ok,
        notes=(
            "The implication holds (with Q' = PH + HᵀP). But c2 and ε appear only in the "
            "analysis, not in law (14)-(15): with the corrected V4, for every c1 > 0 the choice "
            f"ε = c2 = 2λN(P²)/(c1λ1(Q')) satisfies both conditions ({vacuous}), so the c1 "
            "condition is vacuous: Theorem 2 holds for every c1 > 0. The exact condition for "
            "the bound is 2c1c2Q' ≻ P²; some ε exists iff c1c2 > λN(P²)/(2λ1(Q')). If instead "
            "the printed V4 is kept, c2 = 1 is forced and the best condition is "
            "c1 > λN(P²)/(2λ1(Q')); Example 2's c2 = 0.56 then is not admissible."
        ),
        extra={"c1_condition_vacuous": vacuous},
        scope="scalar symbols λ1, λN, ε, c1, c2 (independent of N, n, d)",
    )


def step_conclusion(S: Theorem2Symbols) -> StepCheck:
    """'V̇4 ≤ 0 … ‖ξ‖ → 0 and ‖z‖ → 0' and z = q̇ + c1(H⊗I)ξ − v0.

    Printed: the inference "V̇ ≤ 0 ⇒ state → 0" is decided by a computed
    counterexample (``V = x²/2``, ``ẋ = 0``: ``V̇ = 0`` along a constant nonzero
    solution).  Corrected: the decidable parts (strict coefficients of the last line of
    (21) under the gain conditions, ``ξ̇ = z − c1(H⊗I)ξ`` along the closed loop) are
    decided; Barbalat's lemma and its hypotheses are recorded as ``unchecked``.

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm2-conclusion``: the printed inference ``V̇4 <= 0 ⇒ ξ, z → 0`` refuted by a
        computed counterexample; the decidable parts of the corrected argument decided
        and Barbalat's lemma with its hypotheses recorded in ``unchecked``.
    """
    x = sp.Symbol("x", real=True)
    x0 = sp.Symbol("x_0", real=True, nonzero=True)
    # x(t) = x0 solves ẋ = 0 (its time derivative is 0); along it V = x²/2 has V̇ = 0 <= 0
    solves = decide_equal(ddt(x0, {x0: sp.Integer(0)}), 0)
    Vdot = ddt(x**2 / 2, {x: sp.Integer(0)}).xreplace({x: x0})
    vdot_zero = decide_equal(Vdot, 0)
    counterexample = solves.holds and vdot_zero.holds and x0.is_nonzero is True
    inference = Decision(
        not counterexample,
        x0,
        "counterexample (computed): V = x²/2, ẋ = 0 gives V̇ = 0 ≤ 0 while x(t) = x_0 ≠ 0",
    )
    xi_dot = S.z - S.c1 * S.net.Hk * S.xi
    ident = decide_equal(xi_dot, S.dxi_closed)
    # strict coefficients of the last line of (21) when the gain conditions hold
    lam1, lamN, d1, d2 = sp.symbols("lambda_1 lambda_N delta_1 delta_2", positive=True)
    c1, c2, eps = S.c1, S.c2, S.eps
    sub = {c1: lamN / (eps * lam1) + d1, c2: eps / 2 + d2}
    a_coef = decide_equal((c1 * lam1 / 2 - lamN / (2 * eps)).xreplace(sub), lam1 * d1 / 2)
    b_coef = decide_equal((c2 - eps / 2).xreplace(sub), d2)
    corrected = Decision(
        ident.holds and a_coef.holds and b_coef.holds,
        ident.residual,
        "ξ̇ = z − c1(H⊗I)ξ along (17) + strict coefficients a, b > 0 of (21)",
    )
    return StepCheck(
        id="thm2-conclusion",
        paper_ref="Sect. 3.2, last lines of the proof of Theorem 2",
        statement="V̇4 ≤ 0 gives ‖ξ‖ → 0, ‖z‖ → 0 'similar to Theorem 1', hence q_i → q0 and "
        "q̇_i → q̇0.",
        paper_line=r"\dot V_4\le0\Rightarrow\|\xi\|\to0,\ \|z\|\to0",
        derived_line=r"\dot V_4\le-a\|\xi\|^2-b\|z\|^2,\ a,b>0,\ \text{Barbalat}\Rightarrow"
        r"\xi,z\to0,\ \dot\xi=z-c_1(H\otimes I_n)\xi\to0",
        printed=inference,
        corrected=corrected,
        correction="use the strict bound of the last line of (21) (a, b > 0) with Barbalat's "
        "lemma; this needs ξ̇, ż bounded, i.e. bounded q0, q̇0, q̈0 (so that q, q̇, v*, v̇* "
        "and hence Y are bounded by Property 3) and M⁻¹ uniformly bounded",
        unchecked=(
            "Barbalat's lemma and its hypotheses: ∫(a‖ξ‖² + b‖z‖²) ≤ V4(0) from the strict "
            "bound (integration, not decided), ξ̇ and ż uniformly bounded (needs bounded q0, "
            "q̇0, q̈0, hence bounded Y by Property 3, and k I ≤ M_i)"
        ),
        notes="Decided: the printed inference from V̇4 ≤ 0 alone is invalid (computed "
        "counterexample); the last line of (21) has strictly positive coefficients a, b under "
        "the gain conditions; ξ̇ = z − c1(H⊗I)ξ along the closed loop, so ξ, z → 0 gives "
        "ξ̇ → 0. Not decided: the analytic convergence argument (see the unchecked "
        "assumptions), so the conclusion is not decided here (the ledger "
        "marks it not checkable and lists what is missing). Θ̂ need not converge "
        "to Θ (no persistent excitation).",
        scope="network (ξ̇ identity); scalar symbols (counterexample, coefficients)",
    )


def step_eq14(S: Theorem2Symbols) -> StepCheck | None:
    """Law (14): M̂v̇* + Ĉv* + Ĝ = YΘ̂ for the planar 2-link arm (linearity in Θ).

    Parameters
    ----------
    S : Theorem2Symbols
        The symbolic objects of the proof for one size (:func:`theorem2_symbols`).

    Returns
    -------
    StepCheck or None
        Step ``thm2-eq14`` (eq. (14)): ``M̂v̇* + Ĉv* + Ĝ = YΘ̂`` on the 2-link planar arm;
        None when :mod:`lagproof.models` cannot be imported.
    """
    try:
        from lagproof.models import planar_arm
    except ImportError:  # pragma: no cover - the models module is part of the package
        return None
    arm = planar_arm(2)
    reg = arm.regressor()
    xi, dxi = sp.Matrix(reg.xi), sp.Matrix(reg.dxi)
    that = sp.Matrix([sp.Symbol(f"thhat{k + 1}", real=True) for k in range(reg.d)])
    sub = dict(zip(reg.theta_symbols, that, strict=True))
    lhs = (
        reg.M_theta.xreplace(sub) * dxi + reg.C_theta.xreplace(sub) * xi + reg.G_theta.xreplace(sub)
    )
    return StepCheck(
        id="thm2-eq14",
        paper_ref="Sect. 3.2, eq. (14)",
        statement="M̂(q)v̇* + Ĉ(q, q̇)v* + Ĝ(q) = Y(q, q̇, v*, v̇*)Θ̂ (Property 3 with Θ̂).",
        paper_line=r"\hat M_i\dot v_i^*+\hat C_iv_i^*+\hat G_i=Y_i(q_i,\dot q_i,v_i^*,"
        r"\dot v_i^*)\hat\Theta_i",
        derived_line=r"M(\hat\Theta)\dot\xi+C(\hat\Theta)\xi+G(\hat\Theta)=Y\hat\Theta",
        printed=decide_equal(lhs, reg.Y * that),
        notes="Checked on the 2-link planar arm of lagproof.models (M, C, G linear in Θ).",
        scope="the symbolic 2-link planar arm of lagproof.models (one agent)",
    )


def _hashable_square(name: str, A) -> tuple[tuple[float, ...], ...]:
    """``A`` as a tuple of float rows (a cache key), validated as a finite square matrix."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} has non-finite entries")
    return tuple(tuple(float(x) for x in row) for row in A)


def theorem2_steps(
    N: int = 2, n: int = 2, d: int = 2, *, example: tuple | None = None
) -> tuple[StepCheck, ...]:
    """Every displayed step of the Theorem 2 proof (eqs. (14)-(21)), decided, in the paper's order.

    Parameters
    ----------
    N, n, d : int
        Sizes of the symbolic network: agents, joints, parameters per agent.
    example : tuple (H, P), optional
        A concrete ``H = L + B`` and ``P`` (array_like, square, finite, ``P``
        symmetric).  When given, the last line of eq. (21) also gets the exact
        eigenvalue bracket of :func:`rayleigh_bracket` for them (e.g. Example 2's
        ``H`` and ``P = 0.23 I``, supplied by ``paper_repro``); without it that line
        is decided symbolically only.

    Returns
    -------
    tuple of StepCheck
        Cached per ``(N, n, d, example)``.

    Raises
    ------
    ValueError
        ``example`` is not a pair of finite square matrices of one shape.
    """
    key = None
    if example is not None:
        if not (isinstance(example, tuple | list) and len(example) == 2):
            raise ValueError("example must be a pair (H, P)")
        key = (_hashable_square("H", example[0]), _hashable_square("P", example[1]))
        if len(key[0]) != len(key[1]):
            raise ValueError(f"example: P must have the shape of H ({len(key[0])} x {len(key[0])})")
    return _theorem2_steps(N, n, d, key)


@lru_cache(maxsize=4)
def _theorem2_steps(N: int, n: int, d: int, example_key) -> tuple[StepCheck, ...]:
    S = theorem2_symbols(N, n, d)
    example = None if example_key is None else tuple(np.array(A) for A in example_key)
    steps: list[StepCheck] = [step_vstar(S)]
    eq14 = step_eq14(S)
    if eq14 is not None:
        steps.append(eq14)
    steps += [
        step_eq16_line1(S),
        step_eq16(S),
        step_eq17(S),
        *step_eq19(S),
        *step_eq21(S, example=example),
        step_gain_conditions(S),
        step_conclusion(S),
    ]
    from lagproof.proofs.general import attach_scopes  # lazy: the general algebra is large

    return attach_scopes(steps, f"N = {N}, n = {n}, d = {d}")
