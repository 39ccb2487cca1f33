"""Records, block symbols, lemmas and decision helpers of the general proof steps.

The shared ground of :mod:`lagproof.proofs.general_theorem1`,
:mod:`~lagproof.proofs.general_theorem2` and :mod:`~lagproof.proofs.general_numeric`
(public entry: :mod:`lagproof.proofs.general`):

* the scope kinds (:data:`GENERAL`, :data:`INSTANCES`, :data:`NUMERIC`,
  :data:`SCOPE_KINDS`), the tolerances and seed of the numeric corroboration
  (:data:`NUMERIC_RTOL`, :data:`NUMERIC_FAIL`, :data:`NUMERIC_SEED`) and the records
  :class:`NumericCase` and :class:`GeneralStep`;
* the block symbols of both proofs (:func:`block_symbols`: gains ``K1, K2, K3, β``, model
  blocks ``M, C, Y, Ξ, Γ``, graph matrices ``P, H`` lifted as ``P ⊗ I``, ``H ⊗ I``, the
  stacked vectors) and what a ``general`` decision assumes about them
  (:func:`structural_hypotheses`);
* the lemmas decided per component or per agent with symbolic ``N`` and ``n``:
  :func:`lemma_hadamard_sgn` (``ηᵀM⁻¹(f̂∘sgn(M⁻¹η)) = Wᵀf̂``, used for eq. (10)),
  :func:`lemma_block_diagonal` and the index sums of the Laplacian ``H = L + B``
  (Sect. 2; used for law (3) and for ``v*`` of Theorem 2);
* the helpers that turn block-algebra decisions into steps (printed line with a
  misprint, corrected line, structured residual).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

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
    identity,
    kron_I,
)
from lagproof.proofs.core import step_verdict

__all__ = [
    "GENERAL",
    "INSTANCES",
    "NUMERIC",
    "NUMERIC_FAIL",
    "NUMERIC_RTOL",
    "NUMERIC_SEED",
    "SCOPE_KINDS",
    "GeneralStep",
    "NumericCase",
    "block_symbols",
    "lemma_block_diagonal",
    "lemma_hadamard_sgn",
    "structural_hypotheses",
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
        The statements corroborated by :func:`~lagproof.proofs.general.corroborate_numeric`.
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
    :func:`~lagproof.proofs.general.scope_of` confirms it against the exact instance and
    :func:`~lagproof.proofs.general.corroborate_numeric` at ``N = 64``.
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
