"""Step records and deciders for machine-checking the displayed proof steps of the paper.

A displayed proof step is a claim "line k follows from line k-1".  It is decided
by one of the deciders below, applied to concrete symbolic matrices (every entry
a symbol, with the structure the paper assumes):

* :func:`decide_equal` -- an equality holds when ``expand``/``cancel`` of the
  difference is zero; the difference is returned as the residual.
* :func:`decide_nonneg_cases` -- an inequality ``gap >= 0`` holds when, in every
  case of a finite case split (e.g. the signs in ``sgn``), the gap is a
  polynomial with nonnegative coefficients in nonnegative atoms.
* :func:`decide_sos` -- an inequality ``gap >= 0`` holds when ``gap`` equals a
  given nonnegative combination of squares (a sum-of-squares certificate).
* :func:`decide_psd_2x2` -- a symmetric 2x2 symbolic matrix is positive
  semidefinite (trace and determinant test, the base case of the Rayleigh bound).

Each decision is a small frozen dataclass; each step a :class:`StepCheck` whose
``verdict`` is computed from the decisions by :func:`step_verdict`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

__all__ = [
    "FOLLOWS",
    "FOLLOWS_AFTER_CORRECTION",
    "FOLLOWS_UNDER_ASSUMPTIONS",
    "NETWORK_SCOPE",
    "NOT_FOLLOWS",
    "VERDICTS",
    "Decision",
    "StepCheck",
    "SymbolicNetwork",
    "block_diag",
    "ddt",
    "decide_equal",
    "decide_nonneg_cases",
    "decide_psd_2x2",
    "decide_shape",
    "decide_sos",
    "diag_gain",
    "dot",
    "general_matrix",
    "kron",
    "leader_symbols",
    "round6",
    "short_latex",
    "sign_cases",
    "step_verdict",
    "sym_matrix",
    "symbol_vector",
]

FOLLOWS = "follows"
FOLLOWS_AFTER_CORRECTION = "follows after correction"
#: The decidable parts were proved, but the step also rests on hypotheses that no
#: decider checked (listed in :attr:`StepCheck.unchecked`), e.g. Barbalat's lemma.
FOLLOWS_UNDER_ASSUMPTIONS = "follows under unchecked assumptions"
NOT_FOLLOWS = "does not follow"
#: The verdicts a step can receive.
VERDICTS = (FOLLOWS, FOLLOWS_AFTER_CORRECTION, FOLLOWS_UNDER_ASSUMPTIONS, NOT_FOLLOWS)
#: Default :attr:`StepCheck.scope`: decided on the symbolic network of the caller's size.
NETWORK_SCOPE = "network"

#: Longest LaTeX residual kept verbatim for display; longer ones are summarised.
_MAX_LATEX = 400


@dataclass(frozen=True)
class Decision:
    """Outcome of one decider.

    Attributes
    ----------
    holds : bool
        The relation was proved (equality: residual is identically zero;
        inequality: a certificate was verified).
    residual : sympy.Expr
        ``lhs - rhs`` for equalities, the gap for inequalities (simplified).
    method : str
        How it was decided (e.g. ``"expand"``, ``"cancel"``, ``"sos certificate"``).
    counterexample : dict or None
        For a failed inequality, a point (symbol -> value) where the gap is negative.
    """

    holds: bool
    residual: sp.Expr
    method: str
    counterexample: Mapping[sp.Symbol, float] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.holds, bool | np.bool_):
            raise ValueError(f"holds must be a bool, got {type(self.holds).__name__}")
        object.__setattr__(self, "holds", bool(self.holds))


@dataclass(frozen=True)
class StepCheck:
    """A displayed proof step of the paper, the derived line and the computed verdict.

    Attributes
    ----------
    id : str
        Stable slug, e.g. ``"thm2-eq21-line3"``.
    paper_ref : str
        Where the step is printed.
    statement : str
        What the step claims, in words.
    paper_line : str
        The paper's line (LaTeX, transcribed).
    derived_line : str
        The line derived here from the closed-loop equations (LaTeX).
    printed : Decision
        Decision for the paper's line as printed (from the previous line).
    corrected : Decision or None
        Decision for the corrected line (``None`` when no correction is needed or
        none was found).
    correction : str
        The smallest correction making the step follow ("" when it follows).
    notes : str
        Residual in words, assumptions, consequences.
    extra : mapping
        Further computed facts about the step (e.g. whether it holds in a special
        case), reported with it.
    residual_form : str
        LaTeX of a structured expression the printed residual was compared with.
    residual_identified : bool or None
        Whether the printed residual equals ``residual_form`` identically (checked
        with :func:`identify_residual`); ``None`` when no form was given.
    unchecked : str
        Hypotheses the step rests on that no decider checked ("" when none); a
        non-empty value gives the verdict :data:`FOLLOWS_UNDER_ASSUMPTIONS`.
    scope : str
        What the decision was made on (default :data:`NETWORK_SCOPE`: the symbolic
        network of the caller's size).

    general_scope : dict or None
        Scope of the decision for *all* N and n: ``{"kind": "general" | "instances" |
        "numeric", "detail": ...}``, set by :func:`lagproof.proofs.general.attach_scopes`
        (``scope`` above names the instance the step was decided on).
    corrections : tuple of str
        Names of the :mod:`lagproof.provenance` corrections the step's derivation implements
        (e.g. the compact coupling); whoever reports the step records them.

    Raises
    ------
    ValueError
        If ``id``, ``paper_ref``, ``statement`` or ``scope`` is empty, or
        ``corrected`` is given without a ``correction`` text.
    """

    id: str
    paper_ref: str
    statement: str
    paper_line: str
    derived_line: str
    printed: Decision
    corrected: Decision | None = None
    correction: str = ""
    notes: str = ""
    extra: Mapping[str, object] = field(default_factory=dict)
    residual_form: str = ""
    residual_identified: bool | None = None
    unchecked: str = ""
    scope: str = NETWORK_SCOPE
    general_scope: Mapping[str, Any] | None = None
    corrections: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.id or not self.paper_ref or not self.statement:
            raise ValueError("StepCheck needs id, paper_ref and statement")
        if self.corrected is not None and not self.correction:
            raise ValueError(f"step {self.id!r}: a corrected decision needs a correction text")
        if not self.scope:
            raise ValueError(f"step {self.id!r}: scope must be non-empty")

    @property
    def verdict(self) -> str:
        """One of :data:`VERDICTS`, computed by :func:`step_verdict`."""
        return step_verdict(self.printed, self.corrected, self.unchecked)

    @property
    def residual_latex(self) -> str:
        """LaTeX of the printed line's residual (``0`` when it follows).

        When the residual was identified with a structured expression
        (``residual_identified``), that expression's LaTeX is returned.
        """
        if self.residual_identified:
            return self.residual_form
        if self.printed.method.startswith(("type check", "counterexample")):
            return rf"\text{{{self.printed.method}}}"
        return short_latex(self.printed.residual)

    @property
    def method(self) -> str:
        """How the decisive check was done."""
        d = self.corrected if (self.corrected is not None and not self.printed.holds) else None
        return (d or self.printed).method


def step_verdict(printed: Decision, corrected: Decision | None, unchecked: str = "") -> str:
    """Verdict of a step from the decision on the printed line and on its correction.

    Parameters
    ----------
    printed : Decision
        The decision on the line as printed.
    corrected : Decision or None
        The decision on the corrected line, if one was tried.
    unchecked : str
        Hypotheses the step also rests on that no decider checked ("" when none).

    Returns
    -------
    str
        :data:`FOLLOWS` when the printed line was proved,
        :data:`FOLLOWS_AFTER_CORRECTION` when only the corrected line was proved,
        :data:`FOLLOWS_UNDER_ASSUMPTIONS` when the proved line (printed or corrected)
        also rests on ``unchecked`` hypotheses, and :data:`NOT_FOLLOWS` otherwise.
    """
    proved = printed.holds or (corrected is not None and corrected.holds)
    if not proved:
        return NOT_FOLLOWS
    if unchecked:
        return FOLLOWS_UNDER_ASSUMPTIONS
    return FOLLOWS if printed.holds else FOLLOWS_AFTER_CORRECTION


def short_latex(expr: sp.Expr, max_len: int = _MAX_LATEX) -> str:
    """LaTeX of ``expr``, summarised by its number of terms when longer than ``max_len``.

    Parameters
    ----------
    expr : sympy expression or Matrix
        The expression (a matrix is summarised by its first nonzero entry and the
        number of nonzero entries).
    max_len : int
        Longest LaTeX kept verbatim.

    Returns
    -------
    str
        The LaTeX, or a ``\\text{...}`` summary; ``"0"`` for a zero matrix.
    """
    if isinstance(expr, sp.MatrixBase):
        nonzero = [(k, e) for k, e in enumerate(expr) if e != 0]
        if not nonzero:
            return "0"
        text = sp.latex(expr)
        if len(text) <= max_len:
            return text
        k, e = nonzero[0]
        first = short_latex(e, max_len)
        return rf"[\cdot]_{{{k + 1}}}={first}\ \text{{({len(nonzero)} nonzero entries)}}"
    text = sp.latex(expr)
    if len(text) <= max_len:
        return text
    n_terms = len(sp.Add.make_args(sp.expand(expr)))
    return rf"\text{{(nonzero, {n_terms} terms)}}"


def dot(u: sp.Matrix, v: sp.Matrix) -> sp.Expr:
    """Scalar ``uᵀv`` of two column vectors.

    Parameters
    ----------
    u, v : sympy Matrix, shape (m, 1)
        Column vectors of the same length.

    Returns
    -------
    sympy expression
        ``Σ_k u_k v_k``.
    """
    return (u.T * v)[0, 0]


def round6(x: float) -> float:
    """``x`` rounded to 6 significant digits (via :func:`lagproof.report.fmt`), for the ledger.

    Parameters
    ----------
    x : float
        The value.

    Returns
    -------
    float
        ``x`` to 6 significant digits (identical on every machine).
    """
    from lagproof.report import fmt

    return float(fmt(float(x), 6))


def decide_shape(expr, expected: tuple[int, int], what: str) -> Decision:
    """Decide that a printed (matrix) expression has the shape its position requires.

    Parameters
    ----------
    expr : sympy Matrix or scalar
        The printed expression, built literally (e.g. ``K3 * (ηᵀ ρ)`` with matrix ``K3``).
    expected : (rows, cols)
        The shape required where it is printed (``(1, 1)`` for a term of a scalar sum).
    what : str
        The expression in words, for the method text.

    Returns
    -------
    Decision
        ``holds`` when the shapes agree; the residual is the computed shape.
    """
    shape = tuple(expr.shape) if isinstance(expr, sp.MatrixBase) else (1, 1)
    holds = shape == tuple(expected)
    return Decision(
        holds,
        sp.Tuple(*shape),
        f"type check: {what} has shape {shape[0]}x{shape[1]}, needs {expected[0]}x{expected[1]}",
    )


def kron(A: sp.Matrix, B: sp.Matrix) -> sp.Matrix:
    """Kronecker product of two sympy matrices (the paper's ``⊗``).

    Parameters
    ----------
    A : sympy Matrix, shape (p, q)
        Left factor.
    B : sympy Matrix, shape (r, s)
        Right factor.

    Returns
    -------
    sympy Matrix, shape (p r, q s)
        ``A ⊗ B`` (block ``(i, j)`` is ``A[i, j] B``), explicit.
    """
    rows = []
    for i in range(A.rows):
        rows.append([A[i, j] * B for j in range(A.cols)])
    return sp.BlockMatrix(rows).as_explicit() if rows else sp.zeros(0, 0)


def ddt(expr, pairs: Mapping[sp.Symbol, sp.Expr]):
    """Total time derivative of ``expr`` by the chain rule.

    Parameters
    ----------
    expr : sympy expression or Matrix
        Depends on time only through the keys of ``pairs``.
    pairs : mapping symbol -> expression
        Each time-varying symbol and its time derivative (e.g. ``xi1 -> dxi1``
        or ``xi1 -> (closed-loop right-hand side)``).

    Returns
    -------
    sympy expression or Matrix
        ``Σ_s ∂expr/∂s · ṡ`` (entrywise for a matrix), same shape as ``expr``.
    """
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: ddt(e, pairs))
    return sp.Add(*[sp.diff(expr, s) * ds for s, ds in pairs.items()])


def _zero(expr: sp.Expr, rational: bool) -> tuple[bool, sp.Expr, str]:
    e = sp.expand(expr)
    if e == 0:
        return True, sp.Integer(0), "expand"
    if rational:
        c = sp.cancel(sp.together(e))
        if c == 0:
            return True, sp.Integer(0), "cancel"
        return False, sp.factor(c) if len(sp.Add.make_args(sp.numer(c))) < 40 else c, "cancel"
    return False, sp.factor(e) if len(sp.Add.make_args(e)) < 40 else e, "expand"


def decide_equal(lhs, rhs, *, subs: Mapping | None = None, rational: bool = False) -> Decision:
    """Decide ``lhs == rhs`` identically in all symbols.

    Parameters
    ----------
    lhs, rhs : sympy expressions or matrices of the same shape
    subs : mapping, optional
        Structural substitutions applied to the difference first (e.g. Property 2).
    rational : bool
        Use ``cancel`` (needed when inverses such as ``M^{-1}`` occur).

    Returns
    -------
    Decision
        ``holds`` when the difference is identically zero; the residual is the
        (factored, when small) difference.
    """
    diff = sp.Matrix(lhs) - sp.Matrix(rhs) if isinstance(lhs, sp.MatrixBase) else lhs - rhs
    if subs:
        diff = diff.xreplace(dict(subs)) if not isinstance(diff, sp.MatrixBase) else diff.subs(subs)
    if isinstance(diff, sp.MatrixBase):
        results = [_zero(e, rational) for e in diff]
        holds = all(r[0] for r in results)
        res = sp.Matrix(diff.rows, diff.cols, [r[1] for r in results])
        return Decision(holds, res, results[0][2] if results else "expand")
    holds, res, method = _zero(diff, rational)
    return Decision(holds, res, method)


def _nonneg_coefficients(poly_expr: sp.Expr, atoms: Sequence[sp.Symbol]) -> bool:
    """True when ``poly_expr`` is a polynomial in ``atoms`` with nonnegative coefficients."""
    e = sp.expand(poly_expr)
    if e == 0:
        return True
    try:
        p = sp.Poly(e, *atoms)
    except sp.PolynomialError:
        return False
    for c in p.coeffs():
        if not c.is_number or c < 0:
            # a coefficient that still contains symbols is only accepted when it is
            # itself a polynomial with nonnegative coefficients in positive symbols
            if c.is_number:
                return False
            if not all(s.is_nonnegative for s in c.free_symbols):
                return False
            if not _nonneg_coefficients(c, sorted(c.free_symbols, key=str)):
                return False
    return True


def decide_nonneg_cases(
    gap: Callable[[Mapping[str, object]], sp.Expr],
    cases: Iterable[Mapping[str, object]],
    atoms: Sequence[sp.Symbol],
    *,
    seed: int = 0,
) -> Decision:
    """Decide ``gap >= 0`` by a finite case split and nonnegative-coefficient certificates.

    Parameters
    ----------
    gap : callable
        ``gap(case)`` returns the gap as a polynomial in ``atoms`` (nonnegative
        symbols encoding the hypotheses, e.g. ``|u_k|`` and ``f*_k - f_k``).
    cases : iterable of mappings
        The case split (e.g. every sign pattern of ``sgn(u)``).
    atoms : sequence of Symbol
        Symbols known to be nonnegative.
    seed : int
        Seed for the counterexample search when a certificate fails.

    Returns
    -------
    Decision
        ``holds`` when every case's gap has nonnegative coefficients; otherwise a
        counterexample (random nonnegative atoms) is searched for.
    """
    if not all(a.is_nonnegative for a in atoms):
        raise ValueError("atoms must be declared nonnegative symbols")
    rng = np.random.default_rng(seed)
    worst = None
    for case in cases:
        g = sp.expand(gap(case))
        if _nonneg_coefficients(g, atoms):
            continue
        free = sorted(g.free_symbols, key=str)
        for _ in range(200):
            point = {
                s: float(rng.uniform(0, 2)) if s.is_nonnegative else float(rng.normal())
                for s in free
            }
            value = float(g.xreplace(point))
            if value < 0:
                return Decision(False, g, "case split: negative value found", point)
        worst = g
    if worst is not None:
        return Decision(False, worst, "case split: no certificate (undecided)")
    return Decision(True, sp.Integer(0), "case split + nonnegative coefficients")


def decide_sos(
    gap: sp.Expr,
    squares: Sequence[tuple[sp.Expr, sp.Expr]],
    *,
    rational: bool = False,
) -> Decision:
    """Decide ``gap >= 0`` from a sum-of-squares certificate ``gap = sum_k c_k * e_k**2``.

    Parameters
    ----------
    gap : sympy expression
        The quantity claimed nonnegative.
    squares : sequence of (c_k, e_k)
        Weights ``c_k`` (must be provably nonnegative: numbers >= 0 or products of
        positive symbols) and expressions ``e_k``.
    rational : bool
        Compare with ``cancel`` (weights such as ``1/epsilon``).

    Returns
    -------
    Decision
        ``holds`` when ``gap`` equals the certificate identically; the residual is
        ``gap - Σ c_k e_k²``.

    Raises
    ------
    ValueError
        If a weight is not provably nonnegative.
    """
    for c, _ in squares:
        c = sp.sympify(c)
        if not (c.is_nonnegative or (c.is_number and c >= 0)):
            raise ValueError(f"square weight {c} is not provably nonnegative")
    cert = sp.Add(*[c * e**2 for c, e in squares])
    d = decide_equal(gap, cert, rational=rational)
    return Decision(d.holds, d.residual, "sum-of-squares certificate")


def decide_psd_2x2(S: sp.Matrix) -> Decision:
    """Decide that a symmetric 2x2 symbolic matrix is PSD: trace >= 0 and det == 0 or >= 0.

    Only used on matrices whose determinant vanishes identically (``Q - λ_min(Q) I``)
    and whose trace is a sum of nonnegative terms, i.e. the Rayleigh bound
    ``x^T Q x >= λ_min(Q) ||x||^2`` for 2x2 ``Q``.

    Parameters
    ----------
    S : sympy Matrix, shape (2, 2)
        A symmetric symbolic matrix.

    Returns
    -------
    Decision
        ``holds`` when ``det S`` simplifies to 0 and ``tr S`` is provably
        nonnegative; the residual is the simplified determinant.

    Raises
    ------
    ValueError
        If ``S`` is not a symmetric 2x2 matrix.
    """
    if S.shape != (2, 2) or sp.expand(S[0, 1] - S[1, 0]) != 0:
        raise ValueError("S must be a symmetric 2x2 matrix")
    det = sp.simplify(S.det())
    tr = sp.simplify(S.trace())
    holds = det == 0 and (tr.is_nonnegative is True)
    return Decision(bool(holds), det, "2x2: det == 0 and trace >= 0")


def sign_cases(k: int) -> Iterable[tuple[int, ...]]:
    """All sign patterns in {-1, 0, 1}^k (the values of ``sgn`` on k components).

    Parameters
    ----------
    k : int
        Number of components.

    Returns
    -------
    iterable of tuple of int
        The ``3**k`` patterns, in lexicographic order.
    """
    return itertools.product((-1, 0, 1), repeat=k)


def symbol_vector(name: str, N: int, n: int, **assumptions) -> sp.Matrix:
    """Stacked ``nN`` vector of symbols ``name{i}{k}`` (agent ``i``, component ``k``, 1-based).

    Parameters
    ----------
    name : str
        Symbol name prefix.
    N : int
        Number of agents.
    n : int
        Components per agent.
    **assumptions
        Sympy assumptions of every symbol (e.g. ``real=True``).

    Returns
    -------
    sympy Matrix, shape (nN, 1)
        Agent-major stack: agent 1's ``n`` components first.
    """
    return sp.Matrix(
        [sp.Symbol(f"{name}{i + 1}{k + 1}", **assumptions) for i in range(N) for k in range(n)]
    )


def block_diag(blocks: Sequence[sp.Matrix]) -> sp.Matrix:
    """Block-diagonal matrix ``diag(M_1, ..., M_N)`` (the paper's stacked ``M``, ``C``, ``Y``).

    Parameters
    ----------
    blocks : sequence of sympy Matrix
        The diagonal blocks, in order.

    Returns
    -------
    sympy Matrix
        The block-diagonal matrix.
    """
    return sp.diag(*blocks)


def sym_matrix(name: str, k: int, **assumptions) -> sp.Matrix:
    """Symmetric ``k x k`` matrix of symbols ``name{i}{j}`` with ``i <= j``.

    Parameters
    ----------
    name : str
        Symbol name prefix.
    k : int
        Size.
    **assumptions
        Sympy assumptions of every symbol.

    Returns
    -------
    sympy Matrix, shape (k, k)
        Entry ``(i, j)`` and ``(j, i)`` share the symbol ``name{min}{max}`` (1-based).
    """
    entries = {}
    for i in range(k):
        for j in range(i, k):
            entries[i, j] = entries[j, i] = sp.Symbol(f"{name}{i + 1}{j + 1}", **assumptions)
    return sp.Matrix(k, k, lambda i, j: entries[i, j])


def general_matrix(name: str, rows: int, cols: int) -> sp.Matrix:
    """General ``rows x cols`` matrix of real symbols ``name{i}{j}``.

    Parameters
    ----------
    name : str
        Symbol name prefix.
    rows, cols : int
        Shape.

    Returns
    -------
    sympy Matrix, shape (rows, cols)
        Entry ``(i, j)`` is the real symbol ``name{i+1}{j+1}``.
    """
    return sp.Matrix(rows, cols, lambda i, j: sp.Symbol(f"{name}{i + 1}{j + 1}", real=True))


def diag_gain(name: str, N: int, n: int) -> sp.Matrix:
    """Block-diagonal positive diagonal gain ``diag(K_1, ..., K_N)``, ``K_i = diag(k_i1..k_in)``.

    Parameters
    ----------
    name : str
        Symbol name prefix (the gain's name, e.g. ``"k1"``).
    N : int
        Number of agents.
    n : int
        Joints per agent.

    Returns
    -------
    sympy Matrix, shape (nN, nN)
        Diagonal, with the positive symbols ``name{i}{k}`` in agent-major order.
    """
    return sp.diag(
        *[sp.Symbol(f"{name}{i + 1}{k + 1}", positive=True) for i in range(N) for k in range(n)]
    )


@dataclass(frozen=True, eq=False)
class SymbolicNetwork:
    """A leader-follower graph with symbolic weights: ``H = L + B`` (Sect. 2).

    ``a_ij >= 0`` (``i != j``) and ``b_i >= 0`` are symbols; ``P`` is a symmetric
    symbolic ``N x N`` matrix; ``Hk = H ⊗ I_n`` and ``Pk = P ⊗ I_n``.

    Parameters
    ----------
    N : int
        Number of followers (2 or 3 keeps every check fast).
    n : int
        Joints per agent.
    """

    N: int
    n: int

    def __post_init__(self) -> None:
        for name in ("N", "n"):
            v = getattr(self, name)
            if not isinstance(v, int | np.integer) or isinstance(v, bool):
                raise ValueError(f"{name} must be an int, got {v!r}")
        if not 2 <= self.N <= 4:
            raise ValueError(f"N must be 2..4 (symbolic checks grow fast), got {self.N}")
        if not 1 <= self.n <= 3:
            raise ValueError(f"n must be 1..3, got {self.n}")
        N, n = int(self.N), int(self.n)
        a = sp.Matrix(
            N, N, lambda i, j: 0 if i == j else sp.Symbol(f"a{i + 1}{j + 1}", nonnegative=True)
        )
        b = [sp.Symbol(f"b{i + 1}", nonnegative=True) for i in range(N)]
        L = sp.diag(*[sum(a.row(i)) for i in range(N)]) - a
        H = L + sp.diag(*b)
        P = sym_matrix("p", N, real=True)
        In = sp.eye(n)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", tuple(b))
        object.__setattr__(self, "L", L)
        object.__setattr__(self, "H", H)
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "Hk", kron(H, In))
        object.__setattr__(self, "Pk", kron(P, In))

    @property
    def m(self) -> int:
        """Stacked dimension ``nN``."""
        return int(self.N) * int(self.n)

    def agent(self, v: sp.Matrix, i: int) -> sp.Matrix:
        """Block ``i`` (0-based) of a stacked vector."""
        n = int(self.n)
        return v[i * n : (i + 1) * n, :]

    def ones_kron(self, x: sp.Matrix) -> sp.Matrix:
        """``1_N ⊗ x``."""
        return sp.Matrix.vstack(*[x] * int(self.N))


def leader_symbols(net: SymbolicNetwork) -> dict[str, sp.Matrix]:
    """Leader signals ``q0, q̇0, q̈0`` (n-vectors of symbols) and ``v0 = 1⊗q̇0``, ``v̇0 = 1⊗q̈0``.

    Parameters
    ----------
    net : SymbolicNetwork
        The network (for ``N`` and ``n``).

    Returns
    -------
    dict of str to sympy Matrix
        Keys ``"q0"``, ``"dq0"``, ``"ddq0"`` (``n x 1``, real symbols) and ``"v0"``,
        ``"dv0"`` (``nN x 1``, stacked copies).
    """
    n = int(net.n)
    out = {
        name: sp.Matrix([sp.Symbol(f"{name}{k + 1}", real=True) for k in range(n)])
        for name in ("q0", "dq0", "ddq0")
    }
    out["v0"] = net.ones_kron(out["dq0"])
    out["dv0"] = net.ones_kron(out["ddq0"])
    return out


def identify_residual(decision: Decision, expr, *, rational: bool = False) -> bool:
    """True when the residual of ``decision`` equals ``expr`` identically.

    Used to display a residual in structured form (e.g. ``(c_2 - 1)\\tilde\\Theta^TY^Tz``)
    only after checking it is the residual.

    Parameters
    ----------
    decision : Decision
        The decision whose residual is identified.
    expr : sympy expression or Matrix
        The structured form (a scalar never matches a matrix residual).
    rational : bool
        Compare with ``cancel``, as in :func:`decide_equal`.

    Returns
    -------
    bool
        Whether ``decision.residual - expr`` is identically zero.
    """
    res = decision.residual
    if isinstance(res, sp.MatrixBase) and not isinstance(expr, sp.MatrixBase):
        return False
    return decide_equal(res, expr, rational=rational).holds
