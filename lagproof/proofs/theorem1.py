"""Machine check of the Theorem 1 proof (Sect. 3.1, eqs. (3)-(10)) and Remarks 1-2.

Every displayed step is re-derived from the closed loop (2)+(3) on concrete
symbolic matrices (``N`` agents, ``n`` joints, every entry a symbol): diagonal
positive gains ``K1, K2, K3, β``, symmetric ``P``, symmetric inertia blocks
``M_i``, general ``C_i``, ``G_i``, ``H = L + B`` from symbolic weights.  The
error variables are those of the proof::

    ξ = q − 1⊗q0,   r = ξ̇ + K1 (H⊗I) ξ,   η = K2 (H⊗I) ξ + r,   f̃ = f* − f̂.

:func:`theorem1_steps` returns one :class:`~lagproof.proofs.core.StepCheck` per
displayed step, in the order of the paper.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from lagproof.controllers import COMPACT_COUPLING
from lagproof.proofs.core import (
    Decision,
    StepCheck,
    SymbolicNetwork,
    block_diag,
    ddt,
    decide_equal,
    decide_nonneg_cases,
    decide_shape,
    diag_gain,
    dot,
    general_matrix,
    identify_residual,
    leader_symbols,
    sign_cases,
    sym_matrix,
    symbol_vector,
)

__all__ = ["Theorem1Symbols", "theorem1_steps", "theorem1_symbols"]


def _had(u: sp.Matrix, v: sp.Matrix) -> sp.Matrix:
    """Hadamard product ``u ∘ v`` of two column vectors."""
    return sp.Matrix([ui * vi for ui, vi in zip(u, v, strict=True)])


class Theorem1Symbols:
    """The symbolic objects of the Theorem 1 proof for one network size.

    Every entry is a sympy symbol, so the identities decided on these objects hold for
    all values at this size (``N`` agents, ``n`` joints, ``m = nN``).

    Parameters
    ----------
    N, n : int
        Number of agents and of joints per agent.

    Attributes
    ----------
    net : SymbolicNetwork
        The network: ``H = L + B`` from symbolic weights, symmetric ``P``, and the
        lifted ``Hk = H⊗I_n``, ``Pk = P⊗I_n``.
    K1, K2, K3, beta : sympy.Matrix, shape (m, m)
        Diagonal positive gains of law (3).
    xi, dxi, ddxi, r, dr : sympy.Matrix, shape (m, 1)
        ``ξ = q − 1⊗q0`` and its derivatives, ``r`` and ``ṙ`` (free symbols; the proof
        substitutes ``r = ξ̇ + K1(H⊗I)ξ``).
    q0, dq0, ddq0, v0, dv0 : sympy.Matrix
        Leader position, velocity, acceleration (``n x 1``) and ``v0 = 1⊗q̇0``,
        ``v̇0 = 1⊗q̈0`` (``m x 1``), from :func:`~lagproof.proofs.core.leader_symbols`.
    q : sympy.Matrix, shape (m, 1)
        ``ξ + 1⊗q0``.
    M, Minv, C : sympy.Matrix, shape (m, m)
        Block-diagonal inertia (symmetric blocks ``M_i``), its inverse, and general
        Coriolis blocks ``C_i`` of model (2)/(4).
    G, f, tau : sympy.Matrix, shape (m, 1)
        Gravity, disturbance and control input of model (2).
    fstar, fhat, dfhat : sympy.Matrix, shape (m, 1)
        Disturbance bound ``f*`` (nonnegative), estimate ``f̂`` and ``d f̂/dt``.
    gamma : sympy.Symbol
        Adaptation gain ``γ > 0`` of eqs. (7) and (9).
    s : sympy.Matrix, shape (m, 1)
        Values of ``sgn(M⁻¹η)`` (free real symbols).
    h : sympy.Matrix, shape (m, 1)
        Stands for ``η∘η∘sgn(η)`` (the ``K3`` term of law (3)).
    m : int
        ``nN``, the stacked dimension.
    """

    def __init__(self, N: int, n: int) -> None:
        net = SymbolicNetwork(N, n)
        self.net = net
        m = net.m
        self.K1 = diag_gain("k", N, n)
        self.K2 = diag_gain("l", N, n)
        self.K3 = diag_gain("h", N, n)
        self.beta = diag_gain("beta", N, n)
        self.xi = symbol_vector("xi", N, n, real=True)
        self.dxi = symbol_vector("dxi", N, n, real=True)
        self.ddxi = symbol_vector("ddxi", N, n, real=True)
        self.r = symbol_vector("r", N, n, real=True)
        self.dr = symbol_vector("dr", N, n, real=True)
        for name, value in leader_symbols(net).items():
            setattr(self, name, value)
        self.q = self.xi + net.ones_kron(self.q0)
        blocks = [sym_matrix(f"m{i + 1}_", n, real=True) for i in range(N)]
        self.M = block_diag(blocks)
        self.Minv = block_diag([B.inv() for B in blocks])
        self.C = block_diag([general_matrix(f"c{i + 1}_", n, n) for i in range(N)])
        self.G = symbol_vector("g", N, n, real=True)
        self.f = symbol_vector("f", N, n, real=True)
        self.tau = symbol_vector("tau", N, n, real=True)
        self.fstar = symbol_vector("fs", N, n, nonnegative=True)
        self.fhat = symbol_vector("fh", N, n, real=True)
        self.dfhat = symbol_vector("dfh", N, n, real=True)
        self.gamma = sp.Symbol("gamma", positive=True)
        self.s = symbol_vector("s", N, n, real=True)
        self.h = symbol_vector("w", N, n, real=True)  # stands for η∘η∘sgn(η)
        self.m = m

    # error variables in the coordinates (ξ, ξ̇)
    @property
    def eta_xi(self) -> sp.Matrix:
        """``η = K2 (H⊗I) ξ + r`` with ``r = ξ̇ + K1 (H⊗I) ξ`` substituted."""
        Hk = self.net.Hk
        return self.K2 * Hk * self.xi + self.dxi + self.K1 * Hk * self.xi

    # error variables in the coordinates ζ = (ξ, r)
    @property
    def dxi_zeta(self) -> sp.Matrix:
        """``ξ̇ = r − K1 (H⊗I) ξ``."""
        return self.r - self.K1 * self.net.Hk * self.xi

    @property
    def eta_zeta(self) -> sp.Matrix:
        """``η = K2 (H⊗I) ξ + r``."""
        return self.K2 * self.net.Hk * self.xi + self.r

    def V1(self) -> sp.Expr:
        """eq. (5): ``V1 = ½ ξᵀ (P⊗I) ξ``."""
        return sp.Rational(1, 2) * dot(self.xi, self.net.Pk * self.xi)

    def law_compact(self) -> sp.Matrix:
        """The compact form of law (3) printed before (8), with ``sgn(M⁻¹η)`` values ``s``.

        ``τ = Cq̇ + G + M v̇0 − Mβ[(K1+K2)(H⊗I)ξ + ξ̇] − M K3 (η∘η∘sgn η) − f̂∘sgn(M⁻¹η)``.
        """
        Kt = self.K1 + self.K2
        qd = self.dxi + self.v0
        return (
            self.C * qd
            + self.G
            + self.M * self.dv0
            - self.M * self.beta * (Kt * self.net.Hk * self.xi + self.dxi)
            - self.M * self.K3 * self.h
            - _had(self.fhat, self.s)
        )

    def abd(self, *, corrected: bool) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        """``A, B, D`` of Theorem 1 (printed, or with the first term of ``A`` corrected).

        The printed first term of ``A`` is ``K1[(PH)⊗I]``; the derivation gives
        ``(P⊗I) K1 (H⊗I)`` (they agree when ``K1`` commutes with ``P⊗I``).
        """
        Hk, Pk, K1, K2, beta = self.net.Hk, self.net.Pk, self.K1, self.K2, self.beta
        Kt = K1 + K2
        first = Pk * K1 * Hk if corrected else K1 * (Pk * Hk)
        A = first + Hk.T * K2 * (Kt * Hk) * K1 * Hk + Hk.T * K2 * beta * K2 * Hk
        B = -Pk - Hk.T * K2 * (Kt * Hk) + Hk.T * K1 * (Hk.T * Kt) + 2 * Hk.T * K2 * beta
        D = beta - Kt * Hk
        return A, B, D

    def zeta_Phi_zeta(self, *, corrected: bool) -> sp.Expr:
        """``ζᵀ Φ ζ`` with ``Φ = [[½(A+Aᵀ), ½B], [½Bᵀ, ½(D+Dᵀ)]]``, ``ζ = (ξ, r)``."""
        A, B, D = self.abd(corrected=corrected)
        half = sp.Rational(1, 2)
        Phi = sp.BlockMatrix([[half * (A + A.T), half * B], [half * B.T, half * (D + D.T)]])
        zeta = sp.Matrix.vstack(self.xi, self.r)
        return dot(zeta, Phi.as_explicit() * zeta)


@lru_cache(maxsize=4)
def theorem1_symbols(N: int = 2, n: int = 2) -> Theorem1Symbols:
    """Cached :class:`Theorem1Symbols` for ``N`` agents with ``n`` joints.

    Parameters
    ----------
    N, n : int
        Number of agents and of joints per agent of the symbolic network.

    Returns
    -------
    Theorem1Symbols
        Cached per ``(N, n)`` (``lru_cache``), so it is shared between callers and
        must not be mutated.
    """
    return Theorem1Symbols(N, n)


# ---------------------------------------------------------------------------------------
# the steps
# ---------------------------------------------------------------------------------------


def step_law3_compact(S: Theorem1Symbols) -> StepCheck:
    """Law (3)'s bracket vs its compact form ``(H⊗I)ξ`` (used in η and in the compact τ).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-law3-compact`` (eq. (3) and its compact form before eq. (8)): the
        printed bracket fails with the residual ``b_i0 (d_i − 1)(q_i − q0)`` identified;
        the corrected bracket (``b_i0(q_i − q0)`` outside the sum) holds.
    """
    net = S.net
    N = int(net.N)
    printed, fixed = [], []
    for i in range(N):
        qi = net.agent(S.q, i)
        pr = sp.zeros(int(net.n), 1)
        fx = sp.zeros(int(net.n), 1)
        for j in range(N):
            qj = net.agent(S.q, j)
            pr += net.a[i, j] * ((qi - qj) + net.b[i] * (qi - S.q0))
            fx += net.a[i, j] * (qi - qj)
        fx += net.b[i] * (qi - S.q0)
        printed.append(pr)
        fixed.append(fx)
    compact = net.Hk * S.xi
    p = decide_equal(sp.Matrix.vstack(*printed), compact)
    c = decide_equal(sp.Matrix.vstack(*fixed), compact)
    deg = [sum(net.a.row(i)) for i in range(N)]
    form = sp.Matrix.vstack(*[net.b[i] * (deg[i] - 1) * net.agent(S.xi, i) for i in range(N)])
    ident = identify_residual(p, form)
    return StepCheck(
        id="thm1-law3-compact",
        paper_ref="Sect. 3.1, eq. (3) and its compact form before eq. (8)",
        statement="The bracket of law (3) equals block i of (H⊗I_n)ξ.",
        paper_line=r"\sum_{j=1}^N a_{ij}\,[(q_i-q_j)+b_{i0}(q_i-q_0)] = [(H\otimes I_n)\xi]_i",
        derived_line=r"[(H\otimes I_n)\xi]_i=\sum_{j=1}^N a_{ij}(q_i-q_j)+b_{i0}(q_i-q_0)",
        printed=p,
        corrected=c,
        correction="move b_i0 (q_i - q_0) out of the sum over j (as in v_i* of Sect. 3.2)",
        residual_form=r"b_{i0}\,(d_i-1)(q_i-q_0),\quad d_i=\textstyle\sum_j a_{ij}",
        residual_identified=ident,
        notes=(
            "Residual of agent i: b_i0 (d_i - 1)(q_i - q_0) with d_i = sum_j a_ij, so the printed "
            "bracket equals the compact form only when every pinned agent has in-degree 1. In "
            "Example 1 agent 1 is pinned (b_10 = 1) with no neighbours (d_1 = 0): the printed law "
            "gives it no position feedback at all. The proof uses the compact form throughout, "
            "so the proof is about the corrected law."
        ),
    )


def step_eta_definition(S: Theorem1Symbols) -> StepCheck:
    """η = K2(H⊗I)ξ + r equals the stacked η_i of (3) (corrected bracket).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eta-def`` (eqs. (3) and (7)): ``K2(H⊗I)ξ + r`` against the stacked
        ``η_i`` of law (3).
    """
    net = S.net
    Kt = S.K1 + S.K2
    Hxi = net.Hk * S.xi
    stacked = sp.Matrix.vstack(
        *[
            net.agent(Kt, i)[:, i * int(net.n) : (i + 1) * int(net.n)] * net.agent(Hxi, i)
            + net.agent(S.dxi, i)
            for i in range(int(net.N))
        ]
    )
    d = decide_equal(S.eta_xi, stacked)
    return StepCheck(
        id="thm1-eta-def",
        # the stacked η_i above is the compact coupling (H⊗I)ξ, not the printed bracket
        # with b_i0 inside the sum over j: the step holds for the corrected law (3)
        corrections=(COMPACT_COUPLING.name,),
        paper_ref="Sect. 3.1, eq. (3) (η_i) and eq. (7) (η)",
        statement="η = K2(H⊗I)ξ + r, r = ξ̇ + K1(H⊗I)ξ, stacks the η_i of law (3).",
        paper_line=r"\eta = K_2(H\otimes I_n)\xi + r",
        derived_line=r"\eta_i=(K_{1i}+K_{2i})[(H\otimes I_n)\xi]_i+\dot\xi_i",
        printed=d,
        notes=(
            "No commutation of K1, K2 with H⊗I is needed: both gains multiply (H⊗I)ξ from the "
            "left and are block diagonal, so block i of (K1+K2)(H⊗I)ξ is (K1i+K2i)[(H⊗I)ξ]_i."
        ),
    )


def step_eq6_line1(S: Theorem1Symbols) -> StepCheck:
    """dV1/dt = ξᵀ(P⊗I)ξ̇ = ξᵀ(P⊗I)[r − K1(H⊗I)ξ].

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq6-line1`` (eq. (6), first line): the printed ``V̇1`` against the
        time derivative of ``V1`` of eq. (5).
    """
    net = S.net
    derived = ddt(S.V1(), dict(zip(S.xi, S.dxi_zeta, strict=True)))
    paper = dot(S.xi, net.Pk * (S.r - S.K1 * net.Hk * S.xi))
    return StepCheck(
        id="thm1-eq6-line1",
        paper_ref="Sect. 3.1, eq. (6), first line",
        statement="Derivative of V1 (5) along ξ̇ = r − K1(H⊗I)ξ.",
        paper_line=r"\dot V_1=\xi^T(P\otimes I_n)[r-K_1(H\otimes I_n)\xi]",
        derived_line=r"\dot V_1=\xi^T(P\otimes I_n)\dot\xi,\ \dot\xi=r-K_1(H\otimes I_n)\xi",
        printed=decide_equal(paper, derived),
    )


def step_eq6_line2(S: Theorem1Symbols) -> StepCheck:
    """The reordering ξᵀ(P⊗I)K1(H⊗I)ξ = ξᵀ[K1((PH)⊗I)]ξ.

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq6-line2`` (eq. (6), second line): printed ``K1((PH)⊗I)`` against
        the derived ``(P⊗I)K1(H⊗I)``, with the commutator residual identified and
        ``extra["holds_for_uniform_K1"]`` (the printed line at agent-uniform ``K1``).
    """
    net = S.net
    line1 = dot(S.xi, net.Pk * (S.r - S.K1 * net.Hk * S.xi))
    paper = dot(S.xi, net.Pk * S.r) - dot(S.xi, S.K1 * (net.Pk * net.Hk) * S.xi)
    fixed = dot(S.xi, net.Pk * S.r) - dot(S.xi, net.Pk * S.K1 * net.Hk * S.xi)
    p = decide_equal(paper, line1)
    comm = dot(S.xi, (net.Pk * S.K1 - S.K1 * net.Pk) * net.Hk * S.xi)
    ident = identify_residual(p, comm)
    # the printed line does hold for agent-uniform gains K1 = I_N ⊗ k (K1 commutes with P⊗I)
    n = int(net.n)
    uniform = {S.K1[i * n + k, i * n + k]: S.K1[k, k] for i in range(int(net.N)) for k in range(n)}
    u = decide_equal(paper.xreplace(uniform), line1.xreplace(uniform))
    return StepCheck(
        id="thm1-eq6-line2",
        paper_ref="Sect. 3.1, eq. (6), second line",
        statement="ξᵀ(P⊗I)[r − K1(H⊗I)ξ] = ξᵀ(P⊗I)r − ξᵀ[K1((PH)⊗I)]ξ.",
        paper_line=r"\xi^T(P\otimes I_n)r-\xi^T[K_1((PH)\otimes I_n)]\xi",
        derived_line=r"\xi^T(P\otimes I_n)r-\xi^T(P\otimes I_n)K_1(H\otimes I_n)\xi",
        printed=p,
        corrected=decide_equal(fixed, line1),
        correction="write ξᵀ(P⊗I)K1(H⊗I)ξ (and use (P⊗I)K1(H⊗I) as the first term of A), "
        "or assume agent-uniform gains K1 = I_N ⊗ k1 so that K1 commutes with P⊗I",
        notes=(
            "Residual ξᵀ[(P⊗I)K1 − K1(P⊗I)](H⊗I)ξ: P⊗I mixes agents and K1 = diag(K11..K1N) "
            "need not commute with it. "
            f"With agent-uniform K1 the printed line holds: {u.holds}. The error propagates into "
            "the first term of A in Φ."
        ),
        extra={"holds_for_uniform_K1": u.holds},
        residual_form=r"\xi^T[(P\otimes I_n)K_1-K_1(P\otimes I_n)](H\otimes I_n)\xi",
        residual_identified=ident,
    )


def _V2_true_derivative(S: Theorem1Symbols) -> sp.Expr:
    """dV2/dt for V2 = V1 + ½ηᵀη + (1/2γ) f̃ᵀ f̃, coordinates (ξ, ξ̇), f̂ evolving with dfhat."""
    eta = S.eta_xi
    ftil = S.fstar - S.fhat
    V2 = S.V1() + sp.Rational(1, 2) * dot(eta, eta) + dot(ftil, ftil) / (2 * S.gamma)
    pairs = {
        **dict(zip(S.xi, S.dxi, strict=True)),
        **dict(zip(S.dxi, S.ddxi, strict=True)),
        **dict(zip(S.fhat, S.dfhat, strict=True)),
    }
    return ddt(V2, pairs)


def step_eq8_line1(S: Theorem1Symbols) -> StepCheck:
    """dV2/dt = V̇1 + ηᵀη̇ − (1/γ) f̃ᵀ d f̃/dt  (printed sign) = V̇1 + ηᵀ[K2(H⊗I)ξ̇ + ṙ] − …

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq8-line1`` (eq. (8), first line): the printed ``V̇2`` against the
        derivative of ``V2`` of eq. (7); residual ``(2/γ) f̃ᵀ d f̂/dt`` (sign error).
    """
    net = S.net
    eta = S.eta_xi
    ftil = S.fstar - S.fhat
    dftil = -S.dfhat  # f* is constant
    V1dot = ddt(S.V1(), dict(zip(S.xi, S.dxi, strict=True)))
    rdot = S.ddxi + S.K1 * net.Hk * S.dxi
    true = _V2_true_derivative(S)
    paper = V1dot + dot(eta, S.K2 * net.Hk * S.dxi + rdot) - dot(ftil, dftil) / S.gamma
    fixed = V1dot + dot(eta, S.K2 * net.Hk * S.dxi + rdot) + dot(ftil, dftil) / S.gamma
    p = decide_equal(paper, true)
    ident = identify_residual(p, 2 * dot(ftil, S.dfhat) / S.gamma)
    return StepCheck(
        id="thm1-eq8-line1",
        paper_ref="Sect. 3.1, eq. (8), first line",
        statement="Derivative of V2 (7) with f̃ = f* − f̂, f* constant.",
        paper_line=r"\dot V_2=\dot V_1+\eta^T[K_2(H\otimes I_n)\dot\xi+\dot r]"
        r"-\tfrac1\gamma\tilde f^T\dot{\tilde f}",
        derived_line=r"\dot V_2=\dot V_1+\eta^T[K_2(H\otimes I_n)\dot\xi+\dot r]"
        r"-\tfrac1\gamma\tilde f^T\dot{\hat f}",
        printed=p,
        corrected=decide_equal(fixed, true),
        correction="−(1/γ) f̃ᵀ d f̃/dt → +(1/γ) f̃ᵀ d f̃/dt = −(1/γ) f̃ᵀ d f̂/dt",
        notes="Residual (printed − true) = −(2/γ) f̃ᵀ d f̃/dt = (2/γ) f̃ᵀ d f̂/dt.",
        residual_form=r"\tfrac2\gamma\tilde f^T\dot{\hat f}",
        residual_identified=ident,
    )


def step_eq8_line2(S: Theorem1Symbols) -> StepCheck:
    """η̇ = K2(H⊗I)ξ̇ + ṙ = (K1+K2)(H⊗I)ξ̇ + q̈ − v̇0 (printed with q̇).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq8-line2`` (eq. (8), second line): the printed ``η̇`` (with ``q̇``)
        against the derived one (with ``q̈``); residual ``q̇ − q̈``.
    """
    net = S.net
    Kt = S.K1 + S.K2
    eta = S.eta_xi
    true_eta_dot = ddt(
        eta, {**dict(zip(S.xi, S.dxi, strict=True)), **dict(zip(S.dxi, S.ddxi, strict=True))}
    )
    qd, qdd = S.dxi + S.v0, S.ddxi + S.dv0
    paper = Kt * net.Hk * S.dxi + qd - S.dv0
    fixed = Kt * net.Hk * S.dxi + qdd - S.dv0
    p = decide_equal(paper, true_eta_dot)
    ident = identify_residual(p, qd - qdd)
    return StepCheck(
        id="thm1-eq8-line2",
        paper_ref="Sect. 3.1, eq. (8), second line",
        statement="η̇ = (K1+K2)(H⊗I)ξ̇ + q̈ − v̇0.",
        paper_line=r"\dot\eta=(K_1+K_2)(H\otimes I_n)\dot\xi+\dot q-\dot v_0",
        derived_line=r"\dot\eta=(K_1+K_2)(H\otimes I_n)\dot\xi+\ddot q-\dot v_0",
        printed=p,
        corrected=decide_equal(fixed, true_eta_dot),
        residual_form=r"\dot q-\ddot q",
        residual_identified=ident,
        correction="q̇ → q̈ (missing second time derivative; the next line substitutes q̈ from (4))",
        notes="No commutation with H⊗I is needed (gains constant); residual q̇ − q̈. The q̇ is "
        "as printed in the available text; may be a lost overdot (the check decides on the "
        "text as given).",
    )


def step_eq8_line3(S: Theorem1Symbols) -> StepCheck:
    """Substitution of q̈ from the compact model (4).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq8-line3`` (eqs. (4) and (8), third line): ``q̈`` of the compact
        model (4) is system (2) solved for ``q̈``.
    """
    qd = S.dxi + S.v0
    qdd_model = S.Minv * (-S.C * qd - S.G + S.tau + S.f)
    lhs = S.M * qdd_model
    rhs = -S.C * qd - S.G + S.tau + S.f
    return StepCheck(
        id="thm1-eq8-line3",
        paper_ref="Sect. 3.1, eqs. (4) and (8), third line",
        statement="q̈ = M⁻¹(−Cq̇ − G + τ + f) is (2) solved for q̈.",
        paper_line=r"\ddot q=M^{-1}(-C\dot q-G+\tau+f)",
        derived_line=r"M\ddot q+C\dot q+G=\tau+f",
        printed=decide_equal(lhs, rhs, rational=True),
    )


def _case_atoms(S: Theorem1Symbols):
    m = S.m
    a = [sp.Symbol(f"abs_u{k + 1}", nonnegative=True) for k in range(m)]
    p = [sp.Symbol(f"fp{k + 1}", nonnegative=True) for k in range(m)]  # f*_k - f_k
    q = [sp.Symbol(f"fm{k + 1}", nonnegative=True) for k in range(m)]  # f*_k + f_k
    return a, p, q


def step_eq8_inequality(S: Theorem1Symbols) -> StepCheck:
    """ηᵀM⁻¹f − (1/γ)f̃ᵀ d f̃/dt ≤ Wᵀf̂ − (1/γ)f̃ᵀ[f̂ − γW] (the ≤ of (8)).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq8-inequality`` (eq. (8), fourth line): the gap of the inequality,
        decided nonnegative (or refuted by a counterexample) over every sign pattern of
        ``sgn(M⁻¹η)`` with ``|f_k| <= f*_k``, as printed and with the corrected sign.
    """
    a, p, qm = _case_atoms(S)
    m = S.m

    # the gap is computed once with symbolic u = M^{-1}η and sign values s, then each sign
    # case substitutes u_k = s_k |u_k| (hypotheses as nonnegative atoms; |f_k| <= f*_k is
    # f = (qm - p)/2, f* = (qm + p)/2 with p, qm >= 0)
    u_sym = symbol_vector("u", S.net.N, S.net.n, real=True)
    W = _had(u_sym, S.s)
    f = sp.Matrix([(qm[k] - p[k]) / 2 for k in range(m)])
    fstar = sp.Matrix([(qm[k] + p[k]) / 2 for k in range(m)])
    eta = S.M * u_sym
    ftil = fstar - S.fhat
    dftil = -S.dfhat
    common = dot(eta, S.Minv * S.tau)
    lhs = dot(eta, S.Minv * (S.tau + f))
    gaps = {}
    for printed in (True, False):
        if printed:
            lhs_p = lhs - dot(ftil, dftil) / S.gamma
            rhs = common + dot(W, S.fhat) - dot(ftil, S.fhat - S.gamma * W) / S.gamma
        else:
            lhs_p = lhs + dot(ftil, dftil) / S.gamma
            rhs = common + dot(W, S.fhat) - dot(ftil, S.dfhat - S.gamma * W) / S.gamma
        gaps[printed] = sp.cancel(sp.together(rhs - lhs_p))

    def build(case, printed: bool) -> sp.Expr:
        sub = {
            **{u_sym[k]: case[k] * a[k] for k in range(m)},
            **{S.s[k]: case[k] for k in range(m)},
        }
        return gaps[printed].xreplace(sub)

    atoms = [*a, *p, *qm]
    cases = list(sign_cases(m))
    # every case is tried; the decider stops at the first counterexample and returns it
    printed = decide_nonneg_cases(lambda c: build(c, True), cases, atoms)
    fixed = decide_nonneg_cases(lambda c: build(c, False), cases, atoms)
    return StepCheck(
        id="thm1-eq8-inequality",
        paper_ref="Sect. 3.1, eq. (8), the inequality (fourth line)",
        statement="The disturbance enters through ηᵀM⁻¹f ≤ |M⁻¹η|ᵀ f* = Wᵀf*.",
        paper_line=r"\le\dot V_1+\eta^T[\dots+M^{-1}(-C\dot q-G+\tau)-\dot v_0]+W^T\hat f"
        r"-\tfrac1\gamma\tilde f^T[\hat f-\gamma W]",
        derived_line=r"\le\dot V_1+\eta^T[\dots+M^{-1}(-C\dot q-G+\tau)-\dot v_0]+W^T\hat f"
        r"-\tfrac1\gamma\tilde f^T[\dot{\hat f}-\gamma W]",
        printed=printed,
        corrected=fixed,
        correction="with the sign of line 1 corrected, write [d f̂/dt − γW] in the bracket; the "
        "gap is then Wᵀf* − (M⁻¹η)ᵀf = Σ_k |u_k|(f*_k − sgn(u_k) f_k) ≥ 0",
        notes=(
            "Decided by a case split over every sign pattern of sgn(M⁻¹η) "
            f"({len(cases)} cases), with |f_k| ≤ f*_k encoded as f*_k ± f_k ≥ 0 and M symmetric "
            "(so ηᵀM⁻¹f = (M⁻¹η)ᵀf). As printed (sign of line 1 and f̂ without dot) the gap "
            "contains the sign-indefinite terms −(1/γ)f̃ᵀ(f̂ + d f̂/dt); a negative value was "
            "found."
        ),
    )


def step_eq9_law(S: Theorem1Symbols) -> StepCheck:
    """Adaptive law (9) printed as f̂ = γW; the bracket vanishes only for d f̂/dt = γW.

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq9-law`` (eq. (9)): the printed static law ``f̂ = γW`` fails, the
        update law ``d f̂/dt = γW`` makes the adaptive term vanish.
    """
    ftil = S.fstar - S.fhat
    W = symbol_vector("W", S.net.N, S.net.n, nonnegative=True)
    dW = symbol_vector("dW", S.net.N, S.net.n, real=True)
    bracket = -dot(ftil, S.dfhat - S.gamma * W) / S.gamma
    # printed static law f̂ = γW: f̂ and its derivative γẆ
    static = bracket.xreplace(
        {
            **dict(zip(S.dfhat, S.gamma * dW, strict=True)),
            **dict(zip(S.fhat, S.gamma * W, strict=True)),
        }
    )
    dynamic = bracket.xreplace(dict(zip(S.dfhat, S.gamma * W, strict=True)))
    return StepCheck(
        id="thm1-eq9-law",
        paper_ref="Sect. 3.1, eq. (9)",
        statement="With the adaptive law the term −(1/γ)f̃ᵀ[d f̂/dt − γW] vanishes.",
        paper_line=r"\hat f=\gamma W",
        derived_line=r"\dot{\hat f}=\gamma W",
        printed=decide_equal(static, 0),
        corrected=decide_equal(dynamic, 0),
        correction="f̂ = γW → d f̂/dt = γW (an update law; Example 1 gives f̂(0) as initial data)",
        notes=(
            "f̂ (for the derivative of f̂) is as printed in the available text; may be a lost "
            "overdot (the check decides on the text as given). "
            "With the printed static law the term is −f̃ᵀ(Ẇ − W), not sign-definite. With "
            "d f̂/dt = γW ≥ 0 componentwise, f̂ is nondecreasing (it never converges to f* from "
            "above), so the estimate drifts upward whenever M⁻¹η ≠ 0."
        ),
    )


def _line_after_law(S: Theorem1Symbols, use_printed_V1: bool, k3_term) -> sp.Expr:
    net = S.net
    Kt = S.K1 + S.K2
    xi, r = S.xi, S.r
    eta = S.eta_zeta
    if use_printed_V1:
        V1dot = dot(xi, net.Pk * r) - dot(xi, S.K1 * (net.Pk * net.Hk) * xi)
    else:
        V1dot = dot(xi, net.Pk * (r - S.K1 * net.Hk * xi))
    return V1dot + dot(eta, Kt * net.Hk * S.dxi_zeta) - dot(eta, S.beta * eta) - k3_term(eta)


def step_eq10_line1(S: Theorem1Symbols) -> StepCheck:
    """(8)'s bound with law (3) (compact) and (9) substituted: the first line of (10).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq10-line1`` (eq. (10), first line): the bound (8) with the compact
        law (3) and ``d f̂/dt = γW`` substituted.
    """
    net = S.net
    Kt = S.K1 + S.K2
    eta = S.eta_xi
    qd = S.dxi + S.v0
    u = S.Minv * eta
    W = _had(u, S.s)
    tau = S.law_compact()
    V1dot = dot(S.xi, net.Pk * S.dxi)
    ftil = S.fstar - S.fhat
    line4 = (
        V1dot
        + dot(eta, Kt * net.Hk * S.dxi + S.Minv * (-S.C * qd - S.G + tau) - S.dv0)
        + dot(W, S.fhat)
        - dot(ftil, S.dfhat - S.gamma * W) / S.gamma
    )
    # the corrected adaptive law (9): d f̂/dt = γW
    line4 = line4.xreplace(dict(zip(S.dfhat, S.gamma * W, strict=True)))
    paper = V1dot + dot(eta, Kt * net.Hk * S.dxi) - dot(eta, S.beta * eta + S.K3 * S.h)
    return StepCheck(
        id="thm1-eq10-line1",
        paper_ref="Sect. 3.1, eq. (10), first line",
        statement="Substituting the compact law (3) and d f̂/dt = γW into the bound (8).",
        paper_line=r"\dot V_2\le\dot V_1+\eta^T[(K_1+K_2)(H\otimes I_n)\dot\xi]"
        r"-\eta^T(\beta\eta+K_3\eta\circ\eta\circ\mathrm{sgn}(\eta))",
        derived_line=r"M^{-1}(-C\dot q-G+\tau)-\dot v_0=-\beta\eta-K_3\,\eta\circ\eta\circ"
        r"\mathrm{sgn}(\eta)-M^{-1}(\hat f\circ\mathrm{sgn}(M^{-1}\eta))",
        printed=decide_equal(paper, line4, rational=True),
        notes="Uses η = (K1+K2)(H⊗I)ξ + ξ̇ (so the β-bracket of the law is βη) and "
        "(M⁻¹η)ᵀ(f̂∘sgn(M⁻¹η)) = Wᵀf̂, which cancels the +Wᵀf̂ of (8).",
    )


def step_eq10_line2(S: Theorem1Symbols) -> StepCheck:
    """Substituting η = K2(H⊗I)ξ + r and ξ̇ = r − K1(H⊗I)ξ; the K3 term.

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq10-line2`` (eq. (10), second line): the printed ``K3`` term is
        ill-shaped (a matrix times a scalar), corrected to ``−ηᵀK3(η∘η∘sgn η)``.
    """
    net = S.net
    Kt = S.K1 + S.K2
    xi, r = S.xi, S.r
    prev = _line_after_law(S, True, lambda e: dot(e, S.K3 * S.h))
    quad = (
        dot(xi, net.Pk * r)
        - dot(xi, S.K1 * (net.Pk * net.Hk) * xi)
        + ((xi.T * net.Hk.T * S.K2 + r.T) * (Kt * net.Hk) * (r - S.K1 * net.Hk * xi))[0, 0]
        - ((xi.T * net.Hk.T * S.K2 + r.T) * S.beta * (S.K2 * net.Hk * xi + r))[0, 0]
    )
    eta = S.eta_zeta
    # the printed "− K3 ηᵀ(η∘η∘sgn η)" is an (nN x nN) matrix times a scalar
    printed_k3 = S.K3 * dot(eta, S.h)
    p = decide_shape(printed_k3, (1, 1), "the term −K3 ηᵀ(η∘η∘sgn η) of a scalar sum")
    fixed = quad - dot(eta, S.K3 * S.h)
    return StepCheck(
        id="thm1-eq10-line2",
        paper_ref="Sect. 3.1, eq. (10), second line",
        statement="The first line of (10) in the variables ζ = (ξ, r).",
        paper_line=r"\dots-[\xi^T(H^T\otimes I_n)K_2+r^T]\beta[K_2(H\otimes I_n)\xi+r]"
        r"-K_3\eta^T(\eta\circ\eta\circ\mathrm{sgn}(\eta))",
        derived_line=r"\dots-[\xi^T(H^T\otimes I_n)K_2+r^T]\beta[K_2(H\otimes I_n)\xi+r]"
        r"-\eta^TK_3(\eta\circ\eta\circ\mathrm{sgn}(\eta))",
        printed=p,
        corrected=decide_equal(fixed, prev),
        correction="−K3 ηᵀ(η∘η∘sgn η) → −ηᵀK3(η∘η∘sgn η) (K3 is a matrix)",
        notes="The quadratic part is exactly right; ηᵀK3(η∘η∘sgn η) = Σ_k k3_k |η_k|³ ≥ 0.",
    )


def step_eq10_line3(S: Theorem1Symbols) -> StepCheck:
    """= −ζᵀΦζ − ηᵀK3(η∘η∘sgn η) with the printed A, B, D.

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-eq10-line3`` (eq. (10), last line; ``A, B, D`` and ``Φ``): ``−ζᵀΦζ``
        with the printed and with the corrected first term of ``A``, and
        ``extra["follows_from_printed_previous_line"]``.
    """
    true = _line_after_law(S, False, lambda e: 0)
    printed_prev = _line_after_law(S, True, lambda e: 0)
    paper = -S.zeta_Phi_zeta(corrected=False)
    fixed = -S.zeta_Phi_zeta(corrected=True)
    from_prev = decide_equal(paper, printed_prev)
    p = decide_equal(paper, true)
    net = S.net
    ident = identify_residual(p, dot(S.xi, (net.Pk * S.K1 - S.K1 * net.Pk) * net.Hk * S.xi))
    return StepCheck(
        id="thm1-eq10-line3",
        paper_ref="Sect. 3.1, eq. (10), last line; A, B, D and Φ before Theorem 1",
        statement="The quadratic part of the bound equals −ζᵀΦζ with the printed A, B, D.",
        paper_line=r"=-\zeta^T\Phi\zeta-K_3\eta^T(\eta\circ\eta\circ\mathrm{sgn}(\eta)),\ "
        r"A=K_1[(PH)\otimes I_n]+\dots",
        derived_line=r"=-\zeta^T\Phi\zeta-\eta^TK_3(\eta\circ\eta\circ\mathrm{sgn}(\eta)),\ "
        r"A=(P\otimes I_n)K_1(H\otimes I_n)+\dots",
        printed=p,
        corrected=decide_equal(fixed, true),
        residual_form=r"\xi^T[(P\otimes I_n)K_1-K_1(P\otimes I_n)](H\otimes I_n)\xi",
        residual_identified=ident,
        correction="first term of A: K1[(PH)⊗I] → (P⊗I)K1(H⊗I) (or agent-uniform K1); "
        "K3 term as in thm1-eq10-line2",
        notes=(
            "Checked against the bound derived from the closed loop. B and D are exactly right, "
            "including the sign of the ξᵀ(P⊗I)r term (B contains −(P⊗I) because ζᵀΦζ contains "
            "+ξᵀBr). From the printed previous line the equality holds verbatim "
            f"({from_prev.holds}); the only residual is the eq. (6) commutator "
            "ξᵀ[K1(P⊗I) − (P⊗I)K1](H⊗I)ξ carried into A."
        ),
        extra={"follows_from_printed_previous_line": from_prev.holds},
    )


def _v2_positive_decision(S: Theorem1Symbols) -> Decision:
    """``2V1 + ηᵀη = ζᵀSζ`` and the Schur complement ``S/I = P⊗I`` (so ``S ≻ 0`` iff ``P ≻ 0``)."""
    net = S.net
    Hk, K2 = net.Hk, S.K2
    m = S.m
    S11 = net.Pk + Hk.T * K2 * K2 * Hk
    S12 = Hk.T * K2
    Smat = sp.BlockMatrix([[S11, S12], [S12.T, sp.eye(m)]]).as_explicit()
    zeta = sp.Matrix.vstack(S.xi, S.r)
    eta = S.eta_zeta
    form = decide_equal(dot(zeta, Smat * zeta), 2 * S.V1() + dot(eta, eta))
    schur = decide_equal(S11 - S12 * S12.T, net.Pk)
    return Decision(form.holds and schur.holds, form.residual, "quadratic form + Schur complement")


def step_V2_positive(S: Theorem1Symbols) -> StepCheck:
    """V1 + ½ηᵀη is a positive-definite quadratic form in ζ (Schur complement = P⊗I).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-v2-positive`` (eq. (7)): ``2V1 + ηᵀη = ζᵀSζ`` with Schur complement
        ``S/I = P⊗I``, so ``V2`` is positive definite in ``ζ`` when ``P ≻ 0``.
    """
    ok = _v2_positive_decision(S)
    return StepCheck(
        id="thm1-v2-positive",
        paper_ref="Sect. 3.1, eq. (7) (used implicitly after (10))",
        statement="V1 + ½ηᵀη = ½ζᵀSζ with Schur complement S/I = P⊗I > 0, so V2 is "
        "positive definite in ζ.",
        paper_line=r"V_2=V_1+\tfrac12\eta^T\eta+\tfrac1{2\gamma}\tilde f^T\tilde f",
        derived_line=r"V_1+\tfrac12\eta^T\eta=\tfrac12\zeta^T\begin{bmatrix}P\otimes I_n+"
        r"(H^T\otimes I_n)K_2^2(H\otimes I_n)&(H^T\otimes I_n)K_2\\K_2(H\otimes I_n)&I\end{bmatrix}"
        r"\zeta",
        printed=ok,
        notes="Needed (and not stated) for the convergence argument: V2 bounds ‖ζ‖².",
    )


def step_conclusion(S: Theorem1Symbols) -> StepCheck:
    """The last lines: ‖ζ‖ → 0 and 'r = ξ̇ + (H⊗I)ξ'.

    The printed relation is decided against the definition of ``r``.  Of the corrected
    argument only the algebraic parts are decided: ``ξ̇ = r − K1(H⊗I)ξ`` follows from
    the definition of ``r`` (so ``ξ, r → 0`` gives ``ξ̇ → 0``) and ``V1 + ½ηᵀη`` is a
    positive-definite quadratic form in ``ζ`` (:func:`_v2_positive_decision`).  The
    analytic part (Barbalat's lemma and its hypotheses) is recorded in ``unchecked``,
    so the verdict is "follows under unchecked assumptions", never "follows".

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    StepCheck
        Step ``thm1-conclusion``: the printed relation ``r = ξ̇ + (H⊗I)ξ`` (residual
        ``(I − K1)(H⊗I)ξ``), the decided algebraic parts of the corrected argument, and
        the analytic parts (Barbalat's lemma) in ``unchecked``.
    """
    net = S.net
    r_def = S.dxi + S.K1 * net.Hk * S.xi
    paper_r = S.dxi + net.Hk * S.xi
    p = decide_equal(paper_r, r_def)
    ident = identify_residual(p, (sp.eye(S.m) - S.K1) * net.Hk * S.xi)
    # ξ̇ as used in every step of the proof (S.dxi_zeta), with r replaced by its definition
    xi_dot = decide_equal(S.dxi_zeta.xreplace(dict(zip(S.r, r_def, strict=True))), S.dxi)
    pd = _v2_positive_decision(S)
    corrected = Decision(
        xi_dot.holds and pd.holds,
        xi_dot.residual,
        "ξ̇ = r − K1(H⊗I)ξ from the definition of r + V2 positive definite in ζ (Schur complement)",
    )
    return StepCheck(
        id="thm1-conclusion",
        paper_ref="Sect. 3.1, last lines of the proof of Theorem 1",
        statement="ξ → 0 and r → 0 imply q_i → q0 and q̇_i → q̇0 through r = ξ̇ + (H⊗I)ξ.",
        paper_line=r"r=\dot\xi+(H\otimes I_n)\xi\ \Rightarrow\ \|\xi\|\to0",
        derived_line=r"\dot\xi=r-K_1(H\otimes I_n)\xi\to0",
        printed=p,
        corrected=corrected,
        residual_form=r"(I-K_1)(H\otimes I_n)\xi",
        residual_identified=ident,
        correction="r = ξ̇ + K1(H⊗I)ξ (K1 missing); conclude ‖ξ̇‖ → 0 (printed: ‖ξ‖ → 0 twice); "
        "use Barbalat's lemma: V̇2 ≤ −λ1(Φ)‖ζ‖², V2 ≥ ½λ_min(S)‖ζ‖² (thm1-v2-positive) give "
        "ζ ∈ L2 ∩ L∞ and f̂ bounded; ζ̇ is bounded when q̈0 and f are bounded and M⁻¹ is "
        "uniformly bounded, so ζ → 0",
        unchecked=(
            "Barbalat's lemma and its hypotheses: Φ ≻ 0 (gain-dependent; decided per example by "
            "the LMI claims, not here), ∫‖ζ‖² ≤ V2(0)/λ1(Φ) from V̇2 ≤ −ζᵀΦζ (integration, not "
            "decided), ζ̇ uniformly bounded (needs bounded q0, q̇0, q̈0, f and k I ≤ M_i, which "
            "Property 1 as printed does not give), and existence of Filippov solutions of the "
            "discontinuous closed loop"
        ),
        notes=(
            "Decided: the printed r relation is wrong (residual (I − K1)(H⊗I)ξ); with the "
            "definition of r, ξ̇ = r − K1(H⊗I)ξ, so ξ, r → 0 gives ξ̇ → 0; V1 + ½ηᵀη is positive "
            "definite in ζ. Not decided: the analytic convergence argument (see the unchecked "
            "assumptions), so the conclusion is not decided here (the ledger "
            "marks it not checkable and lists what is missing). 'Invariance-like "
            "theorem' must be Barbalat/LaSalle-Yoshizawa (the closed loop is time-varying "
            "through q0 and f); f̃ does not converge to 0 and is not claimed to. The bound of "
            "(8) holds for every selection sgn(0) ∈ [−1, 1] because the term u_k f̂_k sgn(u_k) "
            "vanishes at u_k = 0."
        ),
    )


def step_remark1(S: Theorem1Symbols) -> list[StepCheck]:
    """Remark 1: law (11) and the simplified A, B, D for scalar gains K1 = K2 = K3 = k, β.

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    list of StepCheck
        ``rem1-a``, ``rem1-b``, ``rem1-d`` (Remark 1's ``A, B, D`` against Theorem 1's at
        ``K1 = K2 = K3 = kI``, ``β = bI``) and ``rem1-law11`` (eq. (11) against block i of
        the compact law (3)).
    """
    net = S.net
    k = sp.Symbol("kappa", positive=True)
    bsc = sp.Symbol("b", positive=True)
    scalar = {
        **{e: k for e in S.K1.diagonal()},
        **{e: k for e in S.K2.diagonal()},
        **{e: k for e in S.K3.diagonal()},
        **{e: bsc for e in S.beta.diagonal()},
    }
    H, P = net.H, net.P
    In = sp.eye(int(net.n))
    from lagproof.proofs.core import kron

    A_r = k * kron(P * H, In) + 2 * k**3 * kron(H.T * H * H, In) + k**2 * bsc * kron(H.T * H, In)
    B_r = (
        -kron(P, In)
        - 2 * k**2 * kron(H.T * H, In)
        + 2 * k**2 * kron(H.T * H.T, In)
        + 2 * k * bsc * kron(H.T, In)
    )
    D_r = bsc * sp.eye(S.m) - 2 * k * net.Hk
    out = []
    Ap, Bp, Dp = (X.xreplace(scalar) for X in S.abd(corrected=False))
    Ac = S.abd(corrected=True)[0].xreplace(scalar)
    names = (
        (
            "A",
            A_r,
            Ap,
            r"A=k[(PH)\otimes I_n]+2k^3[(H^TH^2)\otimes I_n]+k^2\beta[(H^TH)"
            r"\otimes I_n]",
        ),
        (
            "B",
            B_r,
            Bp,
            r"B=-(P\otimes I_n)-2k^2[(H^TH)\otimes I_n]+2k^2[(H^T)^2\otimes I_n]"
            r"+2k\beta(H^T\otimes I_n)",
        ),
        ("D", D_r, Dp, r"D=\beta I_{nN}-2k(H\otimes I_n)"),
    )
    for name, rem, general, latex in names:
        d = decide_equal(rem, general)
        note = "Agrees with the general formula at K1 = K2 = k I, β = b I."
        if name == "A":
            dc = decide_equal(rem, Ac)
            note += (
                " Scalar K1 commutes with P⊗I, so it also equals the corrected A "
                f"(thm1-eq10-line3): {dc.holds}."
            )
        out.append(
            StepCheck(
                id=f"rem1-{name.lower()}",
                paper_ref=f"Sect. 3.1, Remark 1 ({name} for scalar gains)",
                statement=f"Remark 1's {name} is Theorem 1's {name} at K1 = K2 = K3 = k, β scalar.",
                paper_line=latex,
                derived_line=f"{name}|_{{K_1=K_2=kI,\\ \\beta=bI}}",
                printed=d,
                notes=note,
            )
        )
    out.append(_step_law11(S, k, bsc, scalar))
    return out


def _step_law11(S: Theorem1Symbols, k: sp.Symbol, bsc: sp.Symbol, scalar: dict) -> StepCheck:
    """Law (11) per agent against block i of the compact law (3) at scalar gains.

    Printed: ``f̂_i ∘ sgn(M⁻¹η)`` does not conform (``n`` vs ``nN`` entries), decided by
    :func:`~lagproof.proofs.core.decide_shape`.  Corrected (``sgn(M_i⁻¹η_i)`` and
    ``b_i0(q_i − q0)`` outside the sum, as in thm1-law3-compact): decided that
    ``M⁻¹`` is block diagonal with blocks ``M_i⁻¹`` (so block i of ``sgn(M⁻¹η)`` is
    ``sgn(M_i⁻¹η_i)``, the symbols ``s_i`` of the compact law) and that law (11)
    equals block i of the compact law (3) with ``K1 = K2 = K3 = kI``, ``β = bI``.
    """
    net = S.net
    N, n = int(net.N), int(net.n)
    eta = S.eta_xi
    qd = S.dxi + S.v0

    def blk(X, i, j):
        return X[i * n : (i + 1) * n, j * n : (j + 1) * n]

    def law11_agent(i: int, sgn_i: sp.Matrix, bracket: str) -> sp.Matrix:
        qi = net.agent(S.q, i)
        brk = sp.zeros(n, 1)
        for j in range(N):
            qj = net.agent(S.q, j)
            if bracket == "printed":
                brk += net.a[i, j] * ((qi - qj) + net.b[i] * (qi - S.q0))
            else:
                brk += net.a[i, j] * (qi - qj)
        if bracket != "printed":
            brk += net.b[i] * (qi - S.q0)
        Mi = blk(S.M, i, i)
        return (
            blk(S.C, i, i) * net.agent(qd, i)
            + net.agent(S.G, i)
            + Mi * S.ddq0
            - Mi * bsc * (2 * k * brk + net.agent(S.dxi, i))
            - Mi * k * net.agent(S.h, i)
            - _had(net.agent(S.fhat, i), sgn_i)
        )

    # printed: f̂_i (n entries) ∘ sgn(M⁻¹η) (nN entries)
    printed = decide_shape(
        S.Minv * eta, tuple(net.agent(S.fhat, 0).shape), "sgn(M⁻¹η) in f̂_i∘sgn(M⁻¹η)"
    )
    # M⁻¹ is the inverse of M and block diagonal, so [M⁻¹η]_i = M_i⁻¹η_i
    inverse = decide_equal(S.M * S.Minv, sp.eye(S.m), rational=True)
    offdiag = all(blk(S.Minv, i, j).is_zero_matrix for i in range(N) for j in range(N) if i != j)
    compact = S.law_compact().xreplace(scalar)
    law = decide_equal(
        sp.Matrix.vstack(*[law11_agent(i, net.agent(S.s, i), "fixed") for i in range(N)]),
        compact,
    )
    corrected = Decision(
        inverse.holds and offdiag and law.holds,
        law.residual,
        "M⁻¹ block diagonal + law (11) = block i of the compact law (3) at scalar gains",
    )
    # with the sgn fixed but the printed bracket, law (11) keeps the error of law (3)
    kept = decide_equal(
        sp.Matrix.vstack(*[law11_agent(i, net.agent(S.s, i), "printed") for i in range(N)]),
        compact,
    )
    deg = [sum(net.a.row(i)) for i in range(N)]
    kept_form = sp.Matrix.vstack(
        *[
            -blk(S.M, i, i) * bsc * 2 * k * net.b[i] * (deg[i] - 1) * net.agent(S.xi, i)
            for i in range(N)
        ]
    )
    kept_ident = identify_residual(kept, kept_form)
    return StepCheck(
        id="rem1-law11",
        paper_ref="Sect. 3.1, Remark 1, eq. (11)",
        statement="Law (11) is law (3) with K1 = K2 = K3 = k, β scalar.",
        paper_line=r"\dots-M_ik[\eta_i\circ\eta_i\circ\mathrm{sgn}(\eta_i)]-\hat f_i\circ"
        r"\mathrm{sgn}(M^{-1}\eta)",
        derived_line=r"\dots-M_ik[\eta_i\circ\eta_i\circ\mathrm{sgn}(\eta_i)]-\hat f_i\circ"
        r"\mathrm{sgn}(M_i^{-1}\eta_i)=[\tau_{(3)}]_i\big|_{K_1=K_2=K_3=kI,\ \beta=bI}",
        printed=printed,
        corrected=corrected,
        correction="sgn(M⁻¹η) → sgn(M_i⁻¹η_i), and b_i0(q_i − q0) out of the sum over j (as "
        "for law (3), thm1-law3-compact)",
        notes=(
            "Compared per agent with block i of the compact law (3) at K1 = K2 = K3 = kI, "
            "β = bI. With only the sgn corrected, law (11) keeps the bracket error of law (3): "
            f"the residual is −2kb M_i b_i0(d_i − 1)(q_i − q0) (identified: {kept_ident})."
        ),
        extra={"bracket_error_kept": (not kept.holds) and kept_ident},
    )


def step_remark2(S: Theorem1Symbols) -> list[StepCheck]:
    """Remark 2: law (12) (with sgn(η)) and the bound (13); the smoothness claim for (3).

    Parameters
    ----------
    S : Theorem1Symbols
        The symbolic objects of the proof for one network size (:func:`theorem1_symbols`).

    Returns
    -------
    list of StepCheck
        ``rem2-law12`` (eq. (12)), ``rem2-eq13`` (eq. (13): the ``K3`` term is ``<= 0``)
        and ``rem2-smoothness`` (the no-chattering claim for law (3)).
    """
    net = S.net
    Kt = S.K1 + S.K2
    eta = S.eta_xi
    qd = S.dxi + S.v0
    g_printed = symbol_vector("gp", net.N, net.n, real=True)  # the printed lower-case "g"
    sgn_eta = symbol_vector("t", net.N, net.n, real=True)

    def law12(Gterm):
        return (
            S.C * qd
            + Gterm
            + S.M * S.dv0
            - S.M * S.beta * (Kt * net.Hk * S.xi + S.dxi)
            - S.M * S.K3 * sgn_eta
            - _had(S.fhat, S.s)
        )

    def closed(tau):
        return S.Minv * (-S.C * qd - S.G + tau) - S.dv0

    target = -S.beta * eta - S.K3 * sgn_eta - S.Minv * _had(S.fhat, S.s)
    law = StepCheck(
        id="rem2-law12",
        paper_ref="Sect. 3.1, Remark 2, eq. (12)",
        statement="Law (12) cancels the dynamics as law (3) does, with K3 sgn(η) instead of "
        "K3 η∘η∘sgn(η).",
        paper_line=r"\tau=C\dot q+g+M\dot v_0-\dots",
        derived_line=r"\tau=C\dot q+G+M\dot v_0-\dots",
        printed=decide_equal(closed(law12(g_printed)), target, rational=True),
        corrected=decide_equal(closed(law12(S.G)), target, rational=True),
        correction="g → G (the stacked gravity vector)",
        notes="Residual M⁻¹(g − G).",
    )
    # (13): the K3 term is -ηᵀK3 sgn(η) = -Σ k3_k |η_k| <= 0
    m = S.m
    a = [sp.Symbol(f"abs_eta{k + 1}", nonnegative=True) for k in range(m)]

    def gap(case):
        e = sp.Matrix([c * ak for c, ak in zip(case, a, strict=True)])
        return dot(e, S.K3 * sp.Matrix(case))

    nonneg = decide_nonneg_cases(gap, list(sign_cases(m)), a)
    eq13 = StepCheck(
        id="rem2-eq13",
        paper_ref="Sect. 3.1, Remark 2, eq. (13)",
        statement="With law (12), V̇2 ≤ −ζᵀΦζ − K3ηᵀsgn(η) and the last term is ≤ 0.",
        paper_line=r"\dot V_2\le-\zeta^T\Phi\zeta-K_3\eta^T\mathrm{sgn}(\eta)",
        derived_line=r"\dot V_2\le-\zeta^T\Phi\zeta-\eta^TK_3\,\mathrm{sgn}(\eta),\quad "
        r"\eta^TK_3\,\mathrm{sgn}(\eta)=\textstyle\sum_k k_{3k}|\eta_k|\ge0",
        printed=decide_shape(
            S.K3 * dot(eta, sgn_eta), (1, 1), "the term −K3 ηᵀsgn(η) of a scalar bound"
        ),
        corrected=nonneg,
        correction="−K3ηᵀsgn(η) → −ηᵀK3 sgn(η); Φ with the corrected A (thm1-eq10-line3)",
        notes="The rest of (10) is unchanged because (12) differs from (3) only in the K3 term.",
    )
    # smoothness: d/dx (x^2 sgn x) = 2|x| is continuous, but f̂∘sgn(M⁻¹η) jumps by 2 f̂_k
    x = sp.Symbol("x", real=True)
    fh = sp.Symbol("fh", positive=True)
    smooth_left = sp.limit(sp.diff(x**2 * sp.sign(x), x), x, 0, "-")
    smooth_right = sp.limit(sp.diff(x**2 * sp.sign(x), x), x, 0, "+")
    jump = sp.limit(fh * sp.sign(x), x, 0, "+") - sp.limit(fh * sp.sign(x), x, 0, "-")
    term_c1 = decide_equal(smooth_left, smooth_right)
    law_continuous = decide_equal(jump, 0)
    smooth = StepCheck(
        id="rem2-smoothness",
        paper_ref="Sect. 3.1, Remark 2 (and the abstract, Sect. 1, Sect. 5)",
        statement="Law (3) eliminates chattering because η∘η∘sgn(η) is smooth.",
        paper_line=r"\tau_i\ \text{of (3) is smooth (no chattering)}",
        derived_line=r"\tau_i\ni-\hat f_i\circ\mathrm{sgn}(M_i^{-1}\eta_i),\quad "
        r"\text{jump } 2\hat f_{ik}\ \text{across } (M_i^{-1}\eta_i)_k=0",
        printed=Decision(
            term_c1.holds and law_continuous.holds, jump, "one-sided limits of the law's terms"
        ),
        notes=(
            f"x² sgn(x) is C¹ (one-sided derivative limits agree: {term_c1.holds}), but law (3) "
            "also contains −f̂∘sgn(M⁻¹η), discontinuous with jump 2f̂_k; with d f̂/dt = γW ≥ 0 "
            "(eq. (9) read as the update law the proof's steps (8)-(10) need) the estimate is "
            "nondecreasing, so the jump does not die out. Read literally as an assignment, "
            "f̂ = γW makes f̂∘sgn(M⁻¹η) = γM⁻¹η continuous: the law is then smooth, but the "
            "proof no longer applies and nothing estimates the disturbance bound "
            "(ex1-eq9-printed-reading). The smoothness of η∘η∘sgn(η) alone does not make the "
            "law smooth."
        ),
        scope="scalar symbols x, f̂ (one component; independent of N and n)",
        # the jump argument is the update-law reading of eq. (9): a correction
        corrections=("eq9-rate-adaptation",),
    )
    return [law, eq13, smooth]


@lru_cache(maxsize=4)
def theorem1_steps(N: int = 2, n: int = 2) -> tuple[StepCheck, ...]:
    """Every displayed step of the Theorem 1 proof and of Remarks 1-2, decided.

    Parameters
    ----------
    N, n : int
        Size of the symbolic network (the identities are checked for these sizes;
        ``N = 2, n = 2`` runs in a few seconds).

    Returns
    -------
    tuple of StepCheck
        In the order of the paper.
    """
    S = theorem1_symbols(N, n)
    steps = [
        step_law3_compact(S),
        step_eta_definition(S),
        step_eq6_line1(S),
        step_eq6_line2(S),
        step_eq8_line1(S),
        step_eq8_line2(S),
        step_eq8_line3(S),
        step_eq8_inequality(S),
        step_eq9_law(S),
        step_eq10_line1(S),
        step_eq10_line2(S),
        step_eq10_line3(S),
        step_V2_positive(S),
        step_conclusion(S),
        *step_remark1(S),
        *step_remark2(S),
    ]
    from lagproof.proofs.general import attach_scopes  # lazy: the general algebra is large

    return attach_scopes(steps, f"N = {N}, n = {n}")
