"""Every displayed proof step of Theorems 1 and 2 decided for ALL N agents and n joints.

:mod:`lagproof.proofs.theorem1` / :mod:`~lagproof.proofs.theorem2` decide each step on
one concrete symbolic instance (``N = 2``, ``n = 2``, ``d = 2``).  Here the same printed
and corrected statements are decided

* in the block algebra of :mod:`lagproof.proofs.blockalgebra` (noncommutative block
  symbols ``K1, K2, K3, β, M, C, Y, Γ, Ξ, ...``, lifted ``P ⊗ I``, ``H ⊗ I``, transposes,
  the Kronecker rules) -- a zero normal form is a proof for every ``N`` and ``n``;
* or, for steps resting on the diagonal / Hadamard / ``sgn`` structure or on index
  sums (the Laplacian), by a per-component (one agent, one joint, symbolic ``N``)
  scalar statement proved with sympy, which covers every ``N`` and ``n`` because the
  stacked statement is a sum (or stack) of identical per-component statements.

:func:`general_steps` returns one :class:`GeneralStep` per step id of
``theorem1_steps()`` / ``theorem2_steps()`` with its ``scope``
(``{"kind": "general" | "instances" | "numeric", "detail": ...}``) and the general
verdict; :func:`lagproof.proofs.crosscheck.cross_check` compares it with the instance verdict;
:func:`corroborate_numeric` evaluates every block identity (and inequality) at random
data on a random leader graph with ``N = 64`` agents.

A printed line that fails in the block algebra is *also* shown to fail on a concrete
instance (the exact ``N = 2`` instance, and numerically at ``N = 64``): a nonzero
normal form alone is not taken as a proof of failure.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from lagproof.proofs.blockalgebra import (
    Atom,
    BExpr,
    BlockDecision,
    Lemma,
    NumericEnv,
    component_symbol,
    componentwise,
    decide_identity,
    decide_shape_general,
    evaluate,
    evaluate_normal_form,
    identity,
    kron_I,
    scalar,
)
from lagproof.proofs.core import (
    StepCheck,
    decide_nonneg_cases,
    step_verdict,
)

__all__ = [
    "GENERAL",
    "INSTANCES",
    "NUMERIC",
    "NUMERIC_RTOL",
    "SCOPE_KINDS",
    "GeneralStep",
    "NumericCase",
    "NumericResult",
    "attach_scopes",
    "block_symbols",
    "corroborate_numeric",
    "general_step",
    "general_steps",
    "numeric_env",
    "scope_of",
]

GENERAL = "general"
INSTANCES = "instances"
NUMERIC = "numeric"
#: The kinds of :attr:`GeneralStep.scope`.
SCOPE_KINDS = (GENERAL, INSTANCES, NUMERIC)
#: Relative tolerance of the numeric corroboration: an identity holds numerically when
#: ``|lhs − rhs| <= NUMERIC_RTOL · Σ|terms|``; a printed failure must exceed
#: ``NUMERIC_FAIL`` (relative), an inequality's gap must be ``>= −NUMERIC_RTOL · Σ|terms|``.
NUMERIC_RTOL = 1e-9
NUMERIC_FAIL = 1e-6
#: Seed of the random leader graph and data of :func:`numeric_env`.
NUMERIC_SEED = 20240607

_SCALAR_NOTE = (
    "a per-component scalar statement: the stacked expression is a sum over all nN "
    "components of the same function of one component, so it holds for every N and n"
)


# ---------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NumericCase:
    """One numeric corroboration of a block statement.

    Attributes
    ----------
    name : str
    lhs, rhs : BExpr
        The two sides (for ``">="``/``"<"`` the gap is ``lhs − rhs``).
    relation : str
        ``"=="`` (identity holds), ``"!="`` (printed identity fails), ``">="`` (gap
        nonnegative), ``"<"`` (gap negative at the point set by ``point``).
    opaque : mapping Atom -> (callable, tuple of BExpr)
        Numeric definitions of opaque (Hadamard / sgn) atoms.
    point : callable or None
        ``env -> dict of atom values`` overriding the random data (constraints such as
        ``|f| <= f*``, or a counterexample in one component).
    """

    name: str
    lhs: BExpr
    rhs: BExpr
    relation: str
    opaque: Mapping[Atom, tuple[Callable, tuple[BExpr, ...]]] = field(default_factory=dict)
    point: Callable[[NumericEnv], dict] | None = None

    def __post_init__(self) -> None:
        if self.relation not in ("==", "!=", ">=", "<"):
            raise ValueError(f"relation must be ==, !=, >= or <, got {self.relation!r}")


@dataclass(frozen=True)
class GeneralStep:
    """A proof step decided for all N and n (or the reason it is not).

    Attributes
    ----------
    id : str
        The step id of ``theorem1_steps()`` / ``theorem2_steps()``.
    kind : str
        One of :data:`SCOPE_KINDS`.
    detail : str
        What was decided and how (and, when not ``general``, why not).
    printed : BlockDecision or None
        Decision on the printed line (``None``: not decided for all sizes).
    corrected : BlockDecision or None
        Decision on the corrected line.
    unchecked : str
        Hypotheses not decided (as in :attr:`StepCheck.unchecked`).
    residual_identified : bool or None
        The printed residual equals the structured form ``residual_form`` exactly.
    residual_form : str
        The structured residual (normal form text).
    numeric : tuple of NumericCase
        The statements corroborated by :func:`corroborate_numeric`.
    extra : mapping
        Further decided facts (booleans).
    """

    id: str
    kind: str
    detail: str
    printed: BlockDecision | None
    corrected: BlockDecision | None = None
    unchecked: str = ""
    residual_identified: bool | None = None
    residual_form: str = ""
    numeric: tuple[NumericCase, ...] = ()
    extra: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in SCOPE_KINDS:
            raise ValueError(f"step {self.id!r}: kind must be one of {SCOPE_KINDS}")
        if not self.detail:
            raise ValueError(f"step {self.id!r}: detail must be non-empty")

    @property
    def verdict(self) -> str | None:
        """The general verdict (as :func:`~lagproof.proofs.core.step_verdict`), or None."""
        if self.printed is None:
            return None
        return step_verdict(self.printed, self.corrected, self.unchecked)

    @property
    def scope(self) -> dict[str, Any]:
        """``{"kind": ..., "detail": ..., "hypotheses": [...]}``.

        ``hypotheses``: what "for all sizes" assumes (:func:`structural_hypotheses`) for a
        ``general`` step; empty otherwise (the detail names the instance).
        """
        hyp = list(structural_hypotheses()) if self.kind == GENERAL else []
        return {"kind": self.kind, "detail": self.detail, "hypotheses": hyp}


# ---------------------------------------------------------------------------------------
# symbols
# ---------------------------------------------------------------------------------------


def _col(name: str, dim: str = "nN", latex: str = "") -> Atom:
    return Atom(name, dim, "1", latex=latex)


def structural_hypotheses() -> tuple[str, ...]:
    """What a ``general`` decision of the block algebra assumes, read off its atoms.

    The algebra decides a step for every number of agents ``N`` and joints ``n`` but only
    for matrices with the structure its atoms declare (:class:`~lagproof.proofs.blockalgebra
    .Atom`): e.g. the gains are *diagonal* positive blocks, so "general" is general for
    diagonal gains, not for every positive-definite gain.  Derived from the atoms of
    :class:`_Sym`, not typed per step.

    Returns
    -------
    tuple of str
        ``"all N >= 1, n >= 1 (d >= 1)"`` first, then one line per structured atom and the
        sign assumptions on the scalars.
    """
    sym = _Sym()
    out = ["all N >= 1 agents, n >= 1 joints (d >= 1 parameters)"]
    for a in vars(sym).values():
        if not isinstance(a, Atom) or a.cols == "1":
            continue
        props = [
            w
            for w, on in (
                ("diagonal", a.diagonal),
                ("positive", a.positive),
                ("symmetric", a.symmetric and not a.diagonal),
                ("skew-symmetric", a.skew),
                ("invertible", bool(a.inverse)),
                ("graph-level (lifted as X ⊗ I_n)", a.graph),
            )
            if on
        ]
        if props:
            out.append(f"{a.name}: {', '.join(props)} ({a.rows} x {a.cols})")
    scalars = [str(v) for v in vars(sym).values() if isinstance(v, sp.Symbol) and v.is_positive]
    out.append(f"positive scalars: {', '.join(scalars)}")
    return tuple(out)


def _gain(name: str, latex: str = "") -> Atom:
    return Atom(name, "nN", "nN", diagonal=True, positive=True, latex=latex)


class _Sym:
    """The block symbols of both proofs (one namespace; atoms are plain data)."""

    def __init__(self) -> None:
        # graph level (N x N)
        self.P = Atom("P", "N", "N", symmetric=True, graph=True)
        self.H = Atom("H", "N", "N", graph=True)
        # block diagonal gains (diagonal blocks): commute with each other only
        self.K1, self.K2, self.K3 = _gain("K1", "K_1"), _gain("K2", "K_2"), _gain("K3", "K_3")
        self.beta = _gain("β", r"\beta")
        # model blocks
        self.M = Atom("M", "nN", "nN", symmetric=True, inverse="M⁻¹")
        self.Minv = Atom("M⁻¹", "nN", "nN", symmetric=True, inverse="M", latex="M^{-1}")
        self.Md = Atom("Ṁ", "nN", "nN", symmetric=True, latex=r"\dot M")
        self.C = Atom("C", "nN", "nN")
        self.S = Atom("S", "nN", "nN", skew=True)  # Property 2: Ṁ − 2C = S skew
        self.Y = Atom("Y", "nN", "dN")
        self.Xi = Atom("Ξ", "dN", "dN", symmetric=True, inverse="Γ", latex=r"\Xi")
        self.Gamma = Atom("Γ", "dN", "dN", symmetric=True, inverse="Ξ", latex=r"\Gamma")
        # stacked vectors
        names = {
            "xi": ("ξ", r"\xi"),
            "dxi": ("ξ̇", r"\dot\xi"),
            "ddxi": ("ξ̈", r"\ddot\xi"),
            "r": ("r", "r"),
            "z": ("z", "z"),
            "dz": ("ż", r"\dot z"),
            "v0": ("v0", "v_0"),
            "dv0": ("v̇0", r"\dot v_0"),
            "G": ("G", "G"),
            "g": ("g", "g"),
            "tau": ("τ", r"\tau"),
            "f": ("f", "f"),
            "fstar": ("f*", "f^*"),
            "fhat": ("f̂", r"\hat f"),
            "dfhat": ("ḟ̂", r"\dot{\hat f}"),
            "h": ("h", r"(\eta\circ\eta\circ\mathrm{sgn}\,\eta)"),
            "t": ("t", r"\mathrm{sgn}(\eta)"),
            "F": ("F", r"(\hat f\circ\mathrm{sgn}(M^{-1}\eta))"),
            "W": ("W", "W"),
            "dW": ("Ẇ", r"\dot W"),
            "u": ("u", "u"),
            "eta": ("η", r"\eta"),
            "brk": ("ρ", r"\rho"),
        }
        for attr, (nm, tex) in names.items():
            setattr(self, attr, _col(nm, latex=tex))
        self.theta = _col("Θ", "dN", r"\Theta")
        self.theta_hat = _col("Θ̂", "dN", r"\hat\Theta")
        self.dtt = _col("Θ̃'", "dN", r"\dot{\tilde\Theta}")
        # scalars
        self.gamma = sp.Symbol("gamma", positive=True)
        self.c1, self.c2, self.eps = sp.symbols("c1 c2 epsilon", positive=True)
        self.kappa, self.b = sp.symbols("kappa b", positive=True)
        self.lam1, self.lamN = sp.symbols("lambda_1 lambda_N", real=True)
        self.p = sp.Symbol("p", positive=True)

    @property
    def Hk(self) -> BExpr:
        return kron_I(self.H.expr)

    @property
    def Pk(self) -> BExpr:
        return kron_I(self.P.expr)


_S = _Sym()
I_nN = identity("nN")


def block_symbols() -> _Sym:
    """The block symbols used by the general decisions (atoms ``K1``, ``P``, ``ξ``, ...).

    Attributes are :class:`~lagproof.proofs.blockalgebra.Atom` (``K1, K2, K3, beta, M,
    Minv, Md, C, S, Y, Xi, Gamma, P, H``, vectors ``xi, dxi, r, z, theta, theta_hat, ...``)
    and sympy scalars (``c1, c2, eps, gamma, kappa, b, lam1, lamN``); ``Hk``/``Pk`` are
    ``H ⊗ I`` and ``P ⊗ I``.

    Returns
    -------
    _Sym
        The module's single namespace of block symbols (shared by every decision, so
        atoms compare equal across steps; do not mutate).
    """
    return _S


def _e(a: Atom) -> BExpr:
    return a.expr


def _dot(x: BExpr, y: BExpr) -> BExpr:
    return x.T * y


# ---------------------------------------------------------------------------------------
# lemmas (per component / per agent)
# ---------------------------------------------------------------------------------------


@lru_cache(maxsize=1)
def lemma_hadamard_sgn() -> Lemma:
    """``uᵀ(f̂∘s) = (u∘s)ᵀf̂`` for all vectors ``u, f̂, s`` (per component: ``u f̂ s = (u s) f̂``).

    Used with ``u = M⁻¹η``, ``s = sgn(M⁻¹η)``: ``ηᵀM⁻¹(f̂∘sgn(M⁻¹η)) = Wᵀf̂`` (eq. (10)).

    Returns
    -------
    Lemma
        ``uᵀF = Wᵀf̂`` with ``F = f̂∘s``, ``W = u∘s``; ``holds`` decided per component
        (the same identity in every one of the ``nN`` components, so for all sizes).
    """
    s = sp.Symbol("s_k", real=True)
    u, fh = component_symbol(_S.u), component_symbol(_S.fhat)
    lhs, rhs = _dot(_e(_S.u), _e(_S.F)), _dot(_e(_S.W), _e(_S.fhat))
    g = componentwise(lhs - rhs, {_S.F: fh * s, _S.W: u * s})
    return Lemma(
        "hadamard-sgn: uᵀ(f̂∘s) = (u∘s)ᵀf̂",
        lhs,
        rhs,
        sp.expand(g) == 0,
        "per component: u_k (f̂_k s_k) − (u_k s_k) f̂_k = 0 (sympy expand)",
    )


def _sum_normal(expr: sp.Expr) -> sp.Expr:
    """Split every ``Sum`` over its additive terms, pull out factors free of the index,
    and rename the dummy index canonically, so equal index sums compare equal."""
    J = sp.Symbol("_j", integer=True, positive=True)

    def one(s: sp.Sum) -> sp.Expr:
        (var, lo, hi), *rest = s.limits
        if rest:
            raise ValueError("only single sums are normalised")
        out = sp.Integer(0)
        for term in sp.Add.make_args(sp.expand(s.function.xreplace({var: J}))):
            free, dep = [], []
            for f in sp.Mul.make_args(term):
                (dep if J in f.free_symbols else free).append(f)
            out += sp.Mul(*free) * sp.Sum(sp.Mul(*dep), (J, lo, hi))
        return out

    expr = sp.expand(expr)
    return sp.expand(expr.replace(lambda e: isinstance(e, sp.Sum), one))


class _Index:
    """Indexed symbols of one agent ``i`` and one joint ``k`` with symbolic ``N``, ``n``.

    ``N = i + N1`` and ``n = k + n1`` (``N1, n1 >= 0``) encode ``1 <= i <= N``,
    ``1 <= k <= n``, so sympy resolves the Kronecker deltas of the index sums.
    """

    def __init__(self) -> None:
        self.i, self.j, self.k, self.l, self.m = sp.symbols(
            "i j k l m", integer=True, positive=True
        )
        N1, n1 = sp.symbols("N1 n1", integer=True, nonnegative=True)
        self.N, self.n = self.i + N1, self.k + n1
        self.a, self.b = sp.IndexedBase("a"), sp.IndexedBase("b")
        self.q, self.q0, self.xi = sp.IndexedBase("q"), sp.IndexedBase("q0"), sp.IndexedBase("xi")
        self.c1 = _S.c1
        self.dq0 = sp.IndexedBase("dq0")

    def H(self, i, j) -> sp.Expr:
        """``H_ij = l_ij + b_i δ_ij`` with ``l_ii = Σ_{m≠i} a_im``, ``l_ij = −a_ij`` (Sect. 2)."""
        d = sp.Sum(self.a[i, self.m], (self.m, 1, self.N)) - self.a[i, i]  # Σ_{m≠i}
        delta = sp.KroneckerDelta(i, j)
        return delta * (d + self.b[i]) - (1 - delta) * self.a[i, j]

    def Hxi(self, x: sp.IndexedBase) -> sp.Expr:
        """``[(H⊗I_n) x]_{(i,k)} = Σ_j Σ_l H_ij δ_kl x_{(j,l)}`` (Kronecker index rule)."""
        i, j, k, l = self.i, self.j, self.k, self.l
        s = sp.Sum(
            sp.Sum(self.H(i, j) * sp.KroneckerDelta(k, l) * x[j, l], (l, 1, self.n)), (j, 1, self.N)
        )
        return s.doit()

    def Hxi_q(self) -> sp.Expr:
        """``[(H⊗I_n)ξ]_{(i,k)}`` with ``ξ = q − 1⊗q0``, i.e. ``ξ_(j,l) = q_(j,l) − q0_l``."""
        return self.Hxi(self.xi).replace(
            lambda e: isinstance(e, sp.Indexed) and e.base == self.xi,
            lambda e: self.q[e.indices] - self.q0[e.indices[1]],
        )

    def degree(self) -> sp.Expr:
        return sp.Sum(self.a[self.i, self.j], (self.j, 1, self.N))


def _index_equal(lhs: sp.Expr, rhs: sp.Expr) -> tuple[bool, sp.Expr]:
    res = _sum_normal(lhs - rhs)
    return res == 0, res


@lru_cache(maxsize=1)
def lemma_block_diagonal() -> tuple[bool, str]:
    """``[diag(D_1..D_N) v]_i = D_i v_i`` for symbolic ``N, n`` (index sums with deltas).

    Returns
    -------
    (holds, method)
    """
    ix = _Index()
    D, v = sp.IndexedBase("D"), sp.IndexedBase("v")
    i, j, k, l = ix.i, ix.j, ix.k, ix.l
    # entry ((i,k),(j,l)) of the block-diagonal matrix is δ_ij (D_i)_{kl}; sum over j first
    inner = sp.Sum(sp.KroneckerDelta(i, j) * D[i, k, l] * v[j, l], (j, 1, ix.N)).doit()
    lhs = sp.Sum(inner, (l, 1, ix.n))
    rhs = sp.Sum(D[i, k, l] * v[i, l], (l, 1, ix.n))
    ok, _ = _index_equal(lhs, rhs)
    return ok, "index sums with Kronecker deltas, symbolic N and n (sympy Sum)"


# ---------------------------------------------------------------------------------------
# helpers for the decisions
# ---------------------------------------------------------------------------------------


def _ident_check(dec: BlockDecision, form: BExpr) -> bool:
    """The printed residual equals ``form`` exactly (normal forms)."""
    if dec.holds or dec.residual is None:
        return False
    return decide_identity(dec.residual, form).holds


def _printed(dec: BlockDecision) -> BlockDecision:
    """A printed line's decision; a nonzero residual is marked as such.

    A nonzero normal form is not by itself a proof that the identity fails for some size;
    :func:`scope_of` confirms it against the exact instance and
    :func:`corroborate_numeric` at ``N = 64``.
    """
    if dec.holds:
        return dec
    return BlockDecision(False, dec.residual, f"{dec.method} (nonzero residual)", dec.lemmas)


def _and(name: str, *decs: BlockDecision) -> BlockDecision:
    ok = all(d.holds for d in decs)
    res = next((d.residual for d in decs if not d.holds), None)
    return BlockDecision(ok, res, name, tuple(x for d in decs for x in d.lemmas))


def _scalar_decision(holds: bool, method: str) -> BlockDecision:
    return BlockDecision(bool(holds), None, method)


def _detail_block(extra: str = "") -> str:
    base = (
        "Block algebra, all N and n (noncommutative blocks, transposes, (A⊗I)(B⊗I) = "
        "(AB)⊗I, (A⊗I)ᵀ = Aᵀ⊗I, diagonal gains commuting only with each other)."
    )
    return base + (" " + extra if extra else "")


def _misprint_step(
    step_id: str,
    label: str,
    detail: str,
    paper: BExpr,
    fixed: BExpr,
    true: BExpr,
    form: BExpr,
    extra: Mapping[str, object] | None = None,
    more: tuple[NumericCase, ...] = (),
) -> GeneralStep:
    """A printed line with a misprint: its decision, the corrected line's, the residual.

    ``paper`` is the line as printed, ``fixed`` the corrected one, ``true`` what the
    previous line gives, ``form`` the residual the printed line should leave
    (``paper - true``); numeric corroboration of both (``label`` names them).
    """
    p = decide_identity(paper, true)
    return GeneralStep(
        id=step_id,
        kind=GENERAL,
        detail=_detail_block(detail),
        printed=_printed(p),
        corrected=decide_identity(fixed, true),
        residual_identified=_ident_check(p, form),
        residual_form=str(form),
        extra={} if extra is None else dict(extra),
        numeric=(
            NumericCase(f"{label} printed", paper, true, "!="),
            NumericCase(f"{label} corrected", fixed, true, "=="),
            *more,
        ),
    )


# ---------------------------------------------------------------------------------------
# Theorem 1
# ---------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------
# Theorem 2
# ---------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------


@lru_cache(maxsize=1)
def general_steps() -> tuple[GeneralStep, ...]:
    """Every proof step of Theorems 1 and 2 (and Remarks 1-2) decided for all N and n.

    Returns
    -------
    tuple of GeneralStep
        In the order of ``theorem1_steps()`` then ``theorem2_steps()``.
    """
    steps: list[GeneralStep] = [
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
        _g_vstar(),
        _g_eq14(),
        _g_eq16_line1(),
        _g_eq16(),
        _g_eq17(),
        *_g_eq19(),
        *_g_eq21(),
        _g_gain_conditions(),
        _g_t2_conclusion(),
    ]
    ids = [s.id for s in steps]
    if len(set(ids)) != len(ids):
        raise RuntimeError("duplicate general step ids")
    return tuple(steps)


def general_step(step_id: str) -> GeneralStep:
    """The :class:`GeneralStep` of ``step_id``.

    Parameters
    ----------
    step_id : str
        Id of an instance step (e.g. ``"thm1-eq6-line2"``).

    Returns
    -------
    GeneralStep
        Its decision for all ``N`` and ``n`` (from :func:`general_steps`).

    Raises
    ------
    KeyError
        Unknown step id.
    """
    for s in general_steps():
        if s.id == step_id:
            return s
    raise KeyError(f"no general decision for step {step_id!r}")


def scope_of(step: StepCheck, sizes: str = "") -> dict[str, Any] | None:
    """The ``scope`` dict for an instance step, with the general verdict and the agreement.

    Parameters
    ----------
    step : StepCheck
        A step of ``theorem1_steps()`` / ``theorem2_steps()``.
    sizes : str
        The instance's sizes in words (e.g. ``"N = 2, n = 2"``).

    Returns
    -------
    dict or None
        ``{"kind", "detail", "hypotheses"}`` (:attr:`GeneralStep.scope`); None for a step
        id without a general decision.
    """
    try:
        g = general_step(step.id)
    except KeyError:
        return None
    detail = g.detail
    where = f" at {sizes}" if sizes else ""
    if g.printed is not None and not g.printed.holds and not step.printed.holds:
        # a nonzero normal form is confirmed as a genuine failure by the exact instance
        detail += f" The printed line also fails on the exact symbolic instance{where}."
    if g.verdict is None:
        detail += f" Not decided for all N, n; instance verdict{where}: {step.verdict}."
    elif g.verdict == step.verdict:
        detail += f" General verdict: {g.verdict} (agrees with the instance{where})."
    else:
        detail += f" General verdict: {g.verdict}; instance verdict{where}: {step.verdict}" + (
            " (the general part is consistent; the rest is decided on instances only)."
            if g.kind != GENERAL
            else " -- DISAGREEMENT."
        )
    return {**g.scope, "detail": detail}


def attach_scopes(steps: Sequence[StepCheck], sizes: str = "") -> tuple[StepCheck, ...]:
    """The steps with :attr:`StepCheck.general_scope` set from :func:`general_steps`.

    Parameters
    ----------
    steps : sequence of StepCheck
        Steps of ``theorem1_steps()`` / ``theorem2_steps()``.
    sizes : str
        The instance sizes in words, for the detail text.

    Returns
    -------
    tuple of StepCheck
        Copies of ``steps`` (same order) with ``general_scope`` from :func:`scope_of`
        (None for a step without a general decision).
    """
    return tuple(replace(s, general_scope=scope_of(s, sizes)) for s in steps)


# ---------------------------------------------------------------------------------------
# numeric corroboration
# ---------------------------------------------------------------------------------------


def _block_diag(blocks: Sequence[np.ndarray]) -> np.ndarray:
    r = sum(b.shape[0] for b in blocks)
    c = sum(b.shape[1] for b in blocks)
    out = np.zeros((r, c))
    i = j = 0
    for b in blocks:
        out[i : i + b.shape[0], j : j + b.shape[1]] = b
        i += b.shape[0]
        j += b.shape[1]
    return out


def numeric_env(N: int = 64, n: int = 3, d: int = 2, seed: int = NUMERIC_SEED) -> NumericEnv:
    """Random data on a random leader graph (``lagproof.graphs.random_leader_graph``).

    Parameters
    ----------
    N, n, d : int
        Agents (``N >= 2``), joints, parameters per agent.
    seed : int
        Seed of the graph and of every random value (``np.random.default_rng``).

    Returns
    -------
    NumericEnv
        ``H = L + B`` of the graph; ``P`` symmetric positive definite; positive diagonal
        gains; block-diagonal ``M`` (SPD), ``Ṁ`` (symmetric), ``S`` (skew), ``C = ½(Ṁ − S)``
        (Property 2), ``Y``, ``Ξ`` (SPD), ``Γ = Ξ⁻¹``; random vectors.
    """
    from lagproof.graphs import random_leader_graph

    for name, v, lo in (("N", N, 2), ("n", n, 1), ("d", d, 1)):
        if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < lo:
            raise ValueError(f"{name} must be an int >= {lo}, got {v!r}")
    rng = np.random.default_rng(seed)
    graph = random_leader_graph(N, seed=seed, p=min(1.0, 4.0 / N), weighted=True)
    m, dm = n * N, d * N
    R = rng.normal(size=(N, N))
    P = R @ R.T / N + np.eye(N)

    def spd(k: int) -> np.ndarray:
        A = rng.normal(size=(k, k))
        return A @ A.T + k * np.eye(k)

    def sym(k: int) -> np.ndarray:
        A = rng.normal(size=(k, k))
        return (A + A.T) / 2

    def skew(k: int) -> np.ndarray:
        A = rng.normal(size=(k, k))
        return (A - A.T) / 2

    Mb = [spd(n) for _ in range(N)]
    Md = _block_diag([sym(n) for _ in range(N)])
    S = _block_diag([skew(n) for _ in range(N)])
    Xb = [spd(d) for _ in range(N)]
    vals = {
        "H": graph.H,
        "P": P,
        "M": _block_diag(Mb),
        "M⁻¹": _block_diag([np.linalg.inv(B) for B in Mb]),
        "Ṁ": Md,
        "S": S,
        "C": (Md - S) / 2,
        "Y": _block_diag([rng.normal(size=(n, d)) for _ in range(N)]),
        "Ξ": _block_diag(Xb),
        "Γ": _block_diag([np.linalg.inv(B) for B in Xb]),
    }
    for g in ("K1", "K2", "K3", "β"):
        vals[g] = np.diag(rng.uniform(0.5, 2.0, m))
    for a in vars(_S).values():
        if isinstance(a, Atom) and a.cols == "1" and a.name not in vals:
            vals[a.name] = rng.normal(size=m if a.rows == "nN" else dm)
    scal = {
        sym_: float(rng.uniform(0.5, 2.0))
        for sym_ in (_S.gamma, _S.c1, _S.c2, _S.eps, _S.kappa, _S.b, _S.lam1, _S.lamN, _S.p)
    }
    return NumericEnv(N, n, d, vals, scal)


@dataclass(frozen=True)
class NumericResult:
    """Outcome of one :class:`NumericCase`.

    Attributes
    ----------
    step_id, name, relation : str
    value : float
        ``‖lhs − rhs‖`` for ``==``/``!=``, the gap ``lhs − rhs`` for ``>=``/``<``, both
        sides evaluated *as built* (before any rewriting of the block algebra).
    scale : float
        ``Σ|terms|`` of both sides' normal forms (the relative tolerance is applied to it).
    normal_form_gap : float
        Largest relative difference between a side as built and its normal form (a
        numeric check of the rewriting rules at this size).
    ok : bool
        The relation holds numerically within :data:`NUMERIC_RTOL` / :data:`NUMERIC_FAIL`
        and both normal forms agree with the expressions as built within ``NUMERIC_RTOL``.
    """

    step_id: str
    name: str
    relation: str
    value: float
    scale: float
    normal_form_gap: float
    ok: bool


def _run_case(step_id: str, case: NumericCase, base: NumericEnv) -> NumericResult:
    env = NumericEnv(base.N, base.n, base.d, dict(base.values), dict(base.scalars))
    if case.point is not None:
        # point() returns atom values and may also set scalars (on this copy)
        env = env.with_values(case.point(env))
    for atom, (fn, args) in case.opaque.items():
        vals = [np.asarray(evaluate(a, env)[0], dtype=float).reshape(-1) for a in args]
        env = env.with_values({atom.name: fn(*vals)})
    sides = []
    nf_gap = 0.0
    for e in (case.lhs, case.rhs):
        v, sc = evaluate(e, env)
        vn, _ = evaluate_normal_form(e, env)
        v = np.asarray(v, dtype=float)
        nf_gap = max(
            nf_gap, float(np.linalg.norm(v - np.asarray(vn, dtype=float))) / max(sc, 1e-300)
        )
        sides.append((v, sc))
    (lv, ls), (rv, rs) = sides
    diff = lv - rv
    scale = ls + rs
    value = float(np.linalg.norm(diff)) if case.relation in ("==", "!=") else float(diff)
    ok = RELATIONS[case.relation](value, scale) and nf_gap <= NUMERIC_RTOL
    return NumericResult(step_id, case.name, case.relation, value, scale, nf_gap, bool(ok))


#: How a :class:`NumericCase` relation is judged from (value, scale).
RELATIONS = {
    "==": lambda v, s: v <= NUMERIC_RTOL * s,
    "!=": lambda v, s: v > NUMERIC_FAIL * s,
    ">=": lambda v, s: v >= -NUMERIC_RTOL * s,
    "<": lambda v, s: v < -NUMERIC_FAIL * s,
}


def corroborate_numeric(
    N: int = 64, n: int = 3, d: int = 2, seed: int = NUMERIC_SEED
) -> tuple[NumericResult, ...]:
    """Evaluate every block statement of :func:`general_steps` on :func:`numeric_env`.

    Parameters
    ----------
    N, n, d, seed
        Passed to :func:`numeric_env`.

    Returns
    -------
    tuple of NumericResult
        Identities hold within ``NUMERIC_RTOL`` relative to ``Σ|terms|``, printed
        failures exceed ``NUMERIC_FAIL``, inequalities' gaps are ``>= −NUMERIC_RTOL·Σ|terms|``.
    """
    base = numeric_env(N, n, d, seed)
    return tuple(_run_case(s.id, c, base) for s in general_steps() for c in s.numeric)
