"""Exact normal forms in the free algebra of block matrices (all N agents, all n joints).

The proofs of Theorems 1 and 2 manipulate *block* objects: stacked vectors (``ξ``,
``r``, ``η``, ``z``, ...), block-diagonal matrices (``M``, ``C``, ``Y``, gains ``K1``,
``K2``, ``K3``, ``β``, ``Γ``, ``Ξ``) and lifted graph matrices ``X ⊗ I_n`` (``P ⊗ I``,
``H ⊗ I``).  An identity such as eq. (6) holds for *every* number of agents ``N`` and
joints ``n`` when it follows from the rules of that algebra alone.  This module decides
such identities exactly: both sides are brought into a normal form -- a finite sum
``Σ c · s_1 ⋯ s_k · w`` of *words* ``w`` (products of letters) times closed scalar
factors ``s_j`` (words ``xᵀ ⋯ y`` from a row vector to a column vector), with
commutative sympy coefficients ``c`` -- and ``lhs − rhs`` is decided zero when every
coefficient cancels.  The residual of a failed identity is returned in normal form
(e.g. ``-ξᵀ K1 ((PH)⊗I) ξ + ξᵀ (P⊗I) K1 (H⊗I) ξ``, the commutator residual of eq. (6)),
so a correction can be stated and its residual identified exactly.

Rules (each one a true matrix identity for every ``N`` and ``n``; nothing else is used)

* associativity and distributivity; scalars (sympy symbols) commute with everything;
* transposition is an involution reversing products; atoms declared ``symmetric``
  satisfy ``Xᵀ = X``, ``skew`` ones ``Xᵀ = −X``;
* atoms declared ``diagonal`` (every block diagonal: ``K1, K2, K3, β``, and lifted
  diagonal graph matrices such as ``B ⊗ I``) commute with each other -- and with
  nothing else (in particular not with ``P ⊗ I`` or ``H ⊗ I``): maximal runs of
  adjacent diagonal letters are sorted;
* declared inverse pairs cancel: ``M M⁻¹ = M⁻¹ M = I``;
* the Kronecker rules for lifted ``N x N`` matrices: ``(A ⊗ I)(B ⊗ I) = (AB) ⊗ I``,
  ``(A ⊗ I)ᵀ = Aᵀ ⊗ I``, ``(A + B) ⊗ I = A ⊗ I + B ⊗ I``, ``(cA) ⊗ I = c (A ⊗ I)``.
  :func:`kron_I` maps a graph-level expression to the block level letter by letter,
  so the normal form keeps lifted letters split (``(PH) ⊗ I`` *is* ``(P⊗I)(H⊗I)``);
* a scalar equals its transpose: ``xᵀ A y = yᵀ Aᵀ x``; a closed scalar factor is
  stored as the smaller (in a fixed order) of itself and its transpose, so
  ``zᵀ S z = 0`` for skew ``S`` comes out automatically.

Each rule is applied in one direction only (cancel, sort, split, pick the smaller
transpose); the rewriting terminates and its choices do not depend on the order of
application, so equal normal forms are a canonical test for these relations.  The
decisions rely on soundness only: a zero normal form proves the identity for all sizes.  A
nonzero normal form proves nothing by itself; the callers confirm failures on a
concrete instance (exact symbolic ``N = 2`` and numeric ``N = 64``).

Hadamard and ``sgn`` terms (``η∘η∘sgn(η)``, ``f̂∘sgn(M⁻¹η)``) are opaque column atoms
here.  Facts about them are per-component scalar statements: :func:`componentwise`
reduces a scalar that is a sum of bilinear terms ``xᵀy`` / ``xᵀDy`` (``D`` diagonal)
to its summand for one generic component, ``Σ_k g(x_k, y_k, D_kk)``, which sympy then
decides; because the sum consists of identical per-component terms, the result holds
for every ``N`` and ``n`` (:class:`Lemma`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

__all__ = [
    "DIMS",
    "Atom",
    "BExpr",
    "BlockDecision",
    "Lemma",
    "Letter",
    "NumericEnv",
    "component_symbol",
    "componentwise",
    "decide_identity",
    "decide_shape_general",
    "dims_differ",
    "evaluate",
    "evaluate_normal_form",
    "identity",
    "kron_I",
    "scalar",
]

#: Dimension labels: ``1``; ``n`` joints; ``N`` agents (graph level); ``nN`` stacked
#: joint space; ``dN`` stacked parameter space.
DIMS = ("1", "n", "N", "nN", "dN")
#: The symbolic sizes behind the labels: ``N >= 2`` agents, ``n >= 1`` joints, ``d >= 1``.
SIZE_SYMBOLS = {
    "N": sp.Symbol("N", integer=True, positive=True),
    "n": sp.Symbol("n", integer=True, positive=True),
    "d": sp.Symbol("d", integer=True, positive=True),
}


def _dim_expr(label: str) -> sp.Expr:
    N, n, d = SIZE_SYMBOLS["N"], SIZE_SYMBOLS["n"], SIZE_SYMBOLS["d"]
    return {"1": sp.Integer(1), "n": n, "N": N, "nN": n * N, "dN": d * N}[label]


@dataclass(frozen=True)
class Atom:
    """A block-level (or graph-level) symbol of the algebra.

    Parameters
    ----------
    name : str
        Unique display name (``"K1"``, ``"ξ"``, ``"P"``); also the sort key.
    rows, cols : str
        Dimension labels from :data:`DIMS` (``"nN"``, ``"1"`` ...).  A column vector
        has ``cols == "1"``; graph-level matrices are ``"N" x "N"``.
    symmetric, skew : bool
        ``Xᵀ = X`` or ``Xᵀ = −X`` (square atoms only; not both).
    diagonal : bool
        A diagonal matrix: commutes with every other diagonal atom (implies symmetric).
    positive : bool
        Positive diagonal (used by :func:`componentwise` for the component symbol).
    graph : bool
        An ``N x N`` graph-level matrix, liftable to ``X ⊗ I_n`` by :func:`kron_I`.
    inverse : str
        Name of the atom that is its inverse (declare it on both atoms).
    latex : str
        LaTeX for display (defaults to ``name``).
    """

    name: str
    rows: str
    cols: str
    symmetric: bool = False
    skew: bool = False
    diagonal: bool = False
    positive: bool = False
    graph: bool = False
    inverse: str = ""
    latex: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError("Atom name must be a non-empty string")
        for lab in ("rows", "cols"):
            if getattr(self, lab) not in DIMS:
                raise ValueError(f"Atom {self.name!r}: {lab} must be one of {DIMS}")
        square = self.rows == self.cols
        if (self.symmetric or self.skew or self.diagonal or self.inverse) and not square:
            raise ValueError(
                f"Atom {self.name!r}: symmetric/skew/diagonal/inverse need a square atom"
            )
        if self.symmetric and self.skew:
            raise ValueError(f"Atom {self.name!r}: cannot be both symmetric and skew")
        if self.diagonal and self.skew:
            raise ValueError(f"Atom {self.name!r}: a diagonal atom is symmetric, not skew")
        if self.diagonal and self.inverse:
            # keeps the normal form simple (cancellation never meets the run sorting)
            raise ValueError(f"Atom {self.name!r}: diagonal atoms cannot declare an inverse")
        if self.positive and not self.diagonal:
            raise ValueError(f"Atom {self.name!r}: positive is only meaningful for diagonal atoms")
        if self.graph and (self.rows, self.cols) != ("N", "N"):
            raise ValueError(f"Atom {self.name!r}: graph atoms are N x N")
        if self.diagonal:
            object.__setattr__(self, "symmetric", True)
        if not self.latex:
            object.__setattr__(self, "latex", self.name)

    @property
    def expr(self) -> BExpr:
        """The atom as a one-letter expression."""
        return BExpr._letter(Letter(self, False, False))

    @property
    def T(self) -> BExpr:
        """Transpose of the atom."""
        return self.expr.T


@dataclass(frozen=True)
class Letter:
    """An occurrence of an atom: possibly transposed, possibly lifted to ``X ⊗ I_n``.

    Parameters
    ----------
    atom : Atom
        The symbol.
    t : bool
        Transposed (``Xᵀ``).
    lifted : bool
        Lifted to ``X ⊗ I_n`` (graph-level atoms only, see :func:`kron_I`).
    """

    atom: Atom
    t: bool = False
    lifted: bool = False

    @property
    def key(self) -> tuple:
        """Sort key (name, transposed, lifted)."""
        return (self.atom.name, self.t, self.lifted)

    @property
    def shape(self) -> tuple[str, str]:
        """Dimension labels of the letter."""
        r, c = ("nN", "nN") if self.lifted else (self.atom.rows, self.atom.cols)
        return (c, r) if self.t else (r, c)

    @property
    def diagonal(self) -> bool:
        """Diagonal letters commute with each other."""
        return self.atom.diagonal

    def transpose(self) -> tuple[int, Letter]:
        """``(sign, letter)`` with ``letterᵀ = sign · letter'``."""
        if self.atom.symmetric:
            return 1, self
        if self.atom.skew:
            return -1, self
        return 1, Letter(self.atom, not self.t, self.lifted)

    @property
    def is_row(self) -> bool:
        """A row vector (``1 x k``, ``k != 1``), e.g. ``ξᵀ``."""
        r, c = self.shape
        return r == "1" and c != "1"

    @property
    def is_col(self) -> bool:
        """A column vector (``k x 1``, ``k != 1``)."""
        r, c = self.shape
        return c == "1" and r != "1"

    def text(self) -> str:
        """Plain-text form (``ξᵀ``)."""
        s = self.atom.name + ("ᵀ" if self.t else "")
        return s

    def tex(self) -> str:
        """LaTeX form."""
        s = self.atom.latex
        return s + "^T" if self.t else s


Word = tuple[Letter, ...]
Key = tuple[tuple[Word, ...], Word]


def _wkey(w: Word) -> tuple:
    return tuple(le.key for le in w)


def _reduce(word: Word) -> Word:
    """Cancel adjacent declared inverse pairs (free reduction, confluent)."""
    out: list[Letter] = []
    for le in word:
        if (
            out
            and le.atom.inverse
            and out[-1].atom.name == le.atom.inverse
            and out[-1].t == le.t
            and out[-1].lifted == le.lifted
        ):
            out.pop()
        else:
            out.append(le)
    return tuple(out)


def _sort_runs(word: Word) -> Word:
    """Sort every maximal run of adjacent diagonal letters (they commute pairwise)."""
    out: list[Letter] = []
    run: list[Letter] = []
    for le in word:
        if le.diagonal:
            run.append(le)
            continue
        out.extend(sorted(run, key=lambda x: x.key))
        run = []
        out.append(le)
    out.extend(sorted(run, key=lambda x: x.key))
    return tuple(out)


def _normal_word(word: Word) -> Word:
    return _sort_runs(_reduce(word))


def _transpose_word(word: Word) -> tuple[int, Word]:
    sign = 1
    out = []
    for le in reversed(word):
        s, t = le.transpose()
        sign *= s
        out.append(t)
    return sign, _normal_word(tuple(out))


def _scalar_order(w: Word) -> tuple:
    # fewer transposed letters first (so ξᵀ(P⊗I)K1(H⊗I)ξ rather than its transpose), then names
    return (sum(le.t for le in w), _wkey(w))


def _canon_scalar(seg: Word) -> tuple[int, Word]:
    """Canonical form of a closed scalar factor: the smaller of itself and its transpose.

    Returns ``(0, seg)`` when the factor equals minus itself (e.g. ``zᵀSz``, ``S`` skew).
    """
    sign, tw = _transpose_word(seg)
    if tw == seg:
        return (1 if sign == 1 else 0), seg
    if _scalar_order(tw) < _scalar_order(seg):
        return sign, tw
    return 1, seg


def _extract_scalars(word: Word) -> tuple[list[Word], Word]:
    """Split off every closed scalar factor ``xᵀ ⋯ y`` (row vector ... next column vector)."""
    segs: list[Word] = []
    rest: list[Letter] = []
    i = 0
    w = list(word)
    while i < len(w):
        if w[i].is_row:
            j = i + 1
            while j < len(w) and not w[j].is_col:
                j += 1
            if j < len(w):
                segs.append(tuple(w[i : j + 1]))
                i = j + 1
                continue
        rest.append(w[i])
        i += 1
    return segs, tuple(rest)


def _normal_term(scalars: Iterable[Word], word: Word) -> tuple[int, Key]:
    word = _normal_word(word)
    segs, word = _extract_scalars(word)
    sign = 1
    out = list(scalars)
    for seg in segs:
        s, c = _canon_scalar(_normal_word(seg))
        if s == 0:
            return 0, ((), ())
        sign *= s
        out.append(c)
    return sign, (tuple(sorted(out, key=_wkey)), word)


def _check_shape(shape) -> tuple[str, str]:
    r, c = shape
    if r not in DIMS or c not in DIMS:
        raise ValueError(f"shape labels must be in {DIMS}, got {shape}")
    return (r, c)


class BExpr:
    """An element of the block algebra in normal form: ``Σ c · (scalar factors) · word``.

    Build expressions from :attr:`Atom.expr`, :func:`identity`, :func:`scalar`,
    :func:`kron_I` with ``+``, ``-``, ``*`` (matrix product, or scalar
    multiplication when one side is ``1 x 1`` or a sympy scalar) and ``.T``.

    Besides the normal form, every expression built by these operations keeps a
    numeric evaluator of the expression *as built* (before any rewriting; derivatives
    by an exact 5-point stencil), used by :func:`evaluate` -- so a numeric check at a
    concrete size tests the rewriting rules as well, not only the final normal forms.

    Parameters
    ----------
    shape : (str, str)
        Dimension labels.
    terms : mapping
        ``(scalar factors, word) -> sympy coefficient``; normalised keys only
        (use the constructors, not this directly).
    """

    __slots__ = ("_num", "shape", "terms")

    def __init__(self, shape, terms: Mapping[Key, sp.Expr] | None = None) -> None:
        self.shape = _check_shape(shape)
        self.terms: dict[Key, sp.Expr] = {}
        self._num: Callable | None = None
        for k, c in (terms or {}).items():
            c = sp.sympify(c)
            if c != 0:
                self.terms[k] = c

    def _tag(self, fn: Callable) -> BExpr:
        self._num = fn
        return self

    # -- constructors -------------------------------------------------------------
    @classmethod
    def _letter(cls, le: Letter) -> BExpr:
        sign, key = _normal_term((), (le,))
        return cls(le.shape, {key: sign} if sign else {})._tag(lambda env: env.letter(le))

    # -- arithmetic ---------------------------------------------------------------
    def _new(self, shape, items: Iterable[tuple[Key, sp.Expr]]) -> BExpr:
        acc: dict[Key, sp.Expr] = {}
        for k, c in items:
            acc[k] = acc.get(k, sp.Integer(0)) + c
        return BExpr(shape, acc)

    def __add__(self, other) -> BExpr:
        other = self._coerce(other)
        if other.shape != self.shape:
            raise TypeError(f"cannot add shapes {self.shape} and {other.shape}")
        a, b = self._fn(), other._fn()
        return self._new(self.shape, [*self.terms.items(), *other.terms.items()])._tag(
            lambda env: a(env) + b(env)
        )

    def _fn(self) -> Callable:
        """The numeric evaluator of the expression as built (normal form as fallback)."""
        if self._num is not None:
            return self._num
        return lambda env: evaluate_normal_form(self, env)[0]

    def __radd__(self, other) -> BExpr:
        return self.__add__(other)

    def __neg__(self) -> BExpr:
        a = self._fn()
        return BExpr(self.shape, {k: -c for k, c in self.terms.items()})._tag(lambda env: -a(env))

    def __sub__(self, other) -> BExpr:
        return self + (-self._coerce(other))

    def __rsub__(self, other) -> BExpr:
        return self._coerce(other) - self

    def _coerce(self, other) -> BExpr:
        if isinstance(other, BExpr):
            return other
        c = sp.sympify(other)
        if c == 0:
            return BExpr(self.shape)._tag(lambda env: 0.0)
        if self.shape != ("1", "1"):
            raise TypeError(
                f"cannot add the scalar {c} to a {self.shape} matrix; use c * identity(dim)"
            )
        return scalar(c)

    def __mul__(self, other) -> BExpr:
        a = self._fn()
        if not isinstance(other, BExpr):
            c = sp.sympify(other)
            return BExpr(self.shape, {k: v * c for k, v in self.terms.items()})._tag(
                lambda env: env.scalar(c) * a(env)
            )
        if self.shape[1] == other.shape[0]:
            shape = (self.shape[0], other.shape[1])
        elif self.shape == ("1", "1"):
            shape = other.shape
        elif other.shape == ("1", "1"):
            shape = self.shape
        else:
            raise TypeError(f"shape mismatch in product: {self.shape} * {other.shape}")
        items = []
        for (s1, w1), c1 in self.terms.items():
            for (s2, w2), c2 in other.terms.items():
                sign, key = _normal_term(s1 + s2, w1 + w2)
                if sign:
                    items.append((key, sign * c1 * c2))
        b = other._fn()
        return self._new(shape, items)._tag(lambda env: _nmul(a(env), b(env)))

    def __rmul__(self, other) -> BExpr:
        return self.__mul__(other)

    def subs_scalars(self, mapping: Mapping[sp.Symbol, sp.Expr]) -> BExpr:
        """Substitute values for scalar symbols in the coefficients (e.g. ``c2 = 1``)."""
        a, mp = self._fn(), dict(mapping)
        return self._new(
            self.shape, [(k, sp.sympify(c).xreplace(mp)) for k, c in self.terms.items()]
        )._tag(lambda env: a(env.with_scalars({k: env.scalar(v) for k, v in mp.items()})))

    def __truediv__(self, other) -> BExpr:
        return self * (1 / sp.sympify(other))

    @property
    def T(self) -> BExpr:
        """Transpose (scalar factors are their own transposes)."""
        items = []
        for (segs, w), c in self.terms.items():
            sign, tw = _transpose_word(w)
            s2, key = _normal_term(segs, tw)
            items.append((key, sign * s2 * c))
        a = self._fn()
        return self._new((self.shape[1], self.shape[0]), items)._tag(lambda env: _ntrans(a(env)))

    # -- substitution, derivative --------------------------------------------------
    def _rebuild(self, letter_map: Callable[[Letter], BExpr]) -> BExpr:
        out = BExpr(self.shape)
        for (segs, w), c in self.terms.items():
            prod = scalar(c)
            for seg in segs:
                prod = prod * _product([letter_map(le) for le in seg])
            if w:
                prod = prod * _product([letter_map(le) for le in w])
            elif self.shape != ("1", "1"):
                prod = prod * identity(self.shape[0])  # a multiple of the identity
            out = out + prod
        return out

    def subs(self, mapping: Mapping[Atom, BExpr]) -> BExpr:
        """Substitute atoms by expressions (transposed/lifted occurrences accordingly)."""
        for a, e in mapping.items():
            if not isinstance(e, BExpr):
                raise TypeError(f"substitute for {a.name!r} must be a BExpr")
            if e.shape != (a.rows, a.cols):
                raise TypeError(f"substitute for {a.name!r} has shape {e.shape}")

        def lm(le: Letter) -> BExpr:
            e = mapping.get(le.atom)
            if e is None:
                return BExpr._letter(le)
            if le.lifted:
                e = kron_I(e)
            return e.T if le.t else e

        a = self._fn()
        subs_fn = {at.name: e._fn() for at, e in mapping.items()}

        def num(env: NumericEnv):
            return a(env.with_values({nm: f(env) for nm, f in subs_fn.items()}))

        return self._rebuild(lm)._tag(num)

    def ddt(self, derivatives: Mapping[Atom, BExpr]) -> BExpr:
        """Time derivative by the product rule; atoms absent from ``derivatives`` are constant."""
        for a, e in derivatives.items():
            if e.shape != (a.rows, a.cols):
                raise TypeError(f"derivative of {a.name!r} has shape {e.shape}")
        out = BExpr(self.shape)
        for (segs, w), c in self.terms.items():
            factors = [*segs, w]
            for fi, fac in enumerate(factors):
                for p, le in enumerate(fac):
                    d = derivatives.get(le.atom)
                    if d is None:
                        continue
                    if le.lifted:
                        d = kron_I(d)
                    d = d.T if le.t else d
                    prod = scalar(c)
                    for fj, other in enumerate(factors):
                        if not other:
                            continue
                        if fj == fi:
                            parts = [BExpr._letter(x) for x in other]
                            parts[p] = d
                            prod = prod * _product(parts)
                        else:
                            prod = prod * _product([BExpr._letter(x) for x in other])
                    if not w and self.shape[0] != "1":
                        prod = prod * identity(self.shape[0])
                    out = out + prod
        moving = {a.name for a in derivatives}
        degree = max(
            (sum(le.atom.name in moving for f in (*segs, w) for le in f) for segs, w in self.terms),
            default=0,
        )
        a = self._fn()
        dfn = {at.name: e._fn() for at, e in derivatives.items()}

        def num(env: NumericEnv):
            # directional derivative d/dh a(x + h ẋ) at h = 0 by the 5-point stencil, exact
            # (up to rounding) for polynomials of degree <= 4 in h
            if degree > 4:
                raise NotImplementedError("numeric derivative needs degree <= 4 in the atoms")
            base = {nm: np.asarray(env.values[nm], dtype=float) for nm in dfn}
            dirs = {
                nm: np.asarray(f(env), dtype=float).reshape(base[nm].shape) for nm, f in dfn.items()
            }
            h = _STENCIL_H
            vals = [
                a(env.with_values({nm: base[nm] + k * h * dirs[nm] for nm in dfn}))
                for k in (-2, -1, 1, 2)
            ]
            return (vals[0] - 8 * vals[1] + 8 * vals[2] - vals[3]) / (12 * h)

        return out._tag(num)

    # -- decisions, display --------------------------------------------------------
    def simplified(self) -> BExpr:
        """Coefficients cancelled (``sympy.cancel``) and factored; zero terms dropped."""
        out = {}
        for k, c in self.terms.items():
            c = sp.cancel(sp.together(c))
            if c != 0:
                out[k] = sp.factor(c)
        return BExpr(self.shape, out)._tag(self._fn())

    def is_zero(self) -> bool:
        """Every coefficient cancels to zero."""
        return not self.simplified().terms

    def __eq__(self, other) -> bool:
        if not isinstance(other, BExpr):
            try:
                other = self._coerce(other)
            except TypeError:
                return False
        return self.shape == other.shape and (self - other).is_zero()

    def __hash__(self) -> int:  # pragma: no cover - expressions are not dict keys
        raise TypeError("BExpr is not hashable")

    def __len__(self) -> int:
        return len(self.terms)

    def sorted_terms(self) -> list[tuple[Key, sp.Expr]]:
        """Terms in a fixed order (by words)."""
        return sorted(
            self.terms.items(),
            key=lambda kv: (tuple(_wkey(s) for s in kv[0][0]), _wkey(kv[0][1])),
        )

    def _fmt(self, tex: bool) -> str:
        if not self.terms:
            return "0"
        parts = []
        for (segs, w), c in self.sorted_terms():
            body = " ".join([_fmt_word(s, tex) for s in segs] + ([_fmt_word(w, tex)] if w else []))
            cs = sp.latex(c) if tex else sp.sstr(c)
            if body:
                if c == 1:
                    t = body
                elif c == -1:
                    t = "-" + body
                else:
                    t = (
                        (f"({cs})" if len(sp.Add.make_args(c)) > 1 else cs)
                        + (" " if tex else "·")
                        + body
                    )
            else:
                t = cs
            parts.append(t)
        s = " + ".join(parts)
        return s.replace("+ -", "- ")

    def __str__(self) -> str:
        return self._fmt(False)

    __repr__ = __str__

    def latex(self) -> str:
        """LaTeX of the normal form (lifted runs shown as ``(XY)\\otimes I_n``)."""
        return self._fmt(True)


def _fmt_word(w: Word, tex: bool) -> str:
    """A word with runs of lifted letters shown as one lift: ``((PH)⊗I)``."""
    out = []
    i = 0
    while i < len(w):
        if w[i].lifted:
            j = i
            while j < len(w) and w[j].lifted:
                j += 1
            inner = "".join(le.tex() if tex else le.text() for le in w[i:j])
            if j - i > 1:
                inner = f"({inner})"
            out.append(rf"({inner}\otimes I_n)" if tex else f"({inner}⊗I)")
            i = j
        else:
            out.append(w[i].tex() if tex else w[i].text())
            i += 1
    return " ".join(out)


def _product(parts: Sequence[BExpr]) -> BExpr:
    prod = parts[0]
    for p in parts[1:]:
        prod = prod * p
    return prod


def identity(dim: str) -> BExpr:
    """The identity matrix of dimension label ``dim`` (the empty word).

    Parameters
    ----------
    dim : str
        Dimension label from :data:`DIMS` (``"nN"``, ``"dN"``, ``"N"``, ``"1"`` ...).

    Returns
    -------
    BExpr
        The ``dim x dim`` identity; numerically ``np.eye`` of that size (``1.0`` for
        ``"1"``).
    """
    return BExpr((dim, dim), {((), ()): sp.Integer(1)})._tag(
        lambda env: 1.0 if dim == "1" else np.eye(env.dim(dim))
    )


def scalar(c) -> BExpr:
    """The scalar ``c`` (a sympy expression) as a ``1 x 1`` expression.

    Parameters
    ----------
    c : sympy expression or number
        The coefficient (sympified).

    Returns
    -------
    BExpr
        A ``1 x 1`` expression; numerically the value of ``c`` under
        :attr:`NumericEnv.scalars`.
    """
    c = sp.sympify(c)
    return BExpr(("1", "1"), {((), ()): c})._tag(lambda env: env.scalar(c))


#: Step of the 5-point stencil of the numeric derivative (exact for degree <= 4).
_STENCIL_H = 1e-2


def _nmul(x, y):
    """Numeric product: scalar multiplication when one side is 1 x 1, else ``@``."""
    xs = np.ndim(x) == 0 or np.shape(x) == (1, 1)
    ys = np.ndim(y) == 0 or np.shape(y) == (1, 1)
    if xs or ys:
        x = float(np.asarray(x).reshape(())) if xs else x
        y = float(np.asarray(y).reshape(())) if ys else y
        return x * y
    out = np.asarray(x) @ np.asarray(y)
    return float(out[0, 0]) if out.shape == (1, 1) else out


def _ntrans(x):
    return x if np.ndim(x) == 0 else np.asarray(x).T


def kron_I(expr: BExpr) -> BExpr:
    """``X ⊗ I_n`` of a graph-level expression ``X`` (``N x N``), letter by letter.

    This is where the Kronecker rules live: a product of graph letters maps to the
    product of lifted letters, ``(AB) ⊗ I = (A ⊗ I)(B ⊗ I)``; transposes map to
    transposes; linear combinations to linear combinations; ``I_N ⊗ I_n = I_{nN}``.

    Parameters
    ----------
    expr : BExpr
        An ``N x N`` expression in graph-level atoms only (no scalar vector factors).

    Returns
    -------
    BExpr
        The ``nN x nN`` expression ``expr ⊗ I_n`` in lifted letters; numerically
        ``np.kron(X, I_n)``.

    Raises
    ------
    TypeError
        ``expr`` is not ``N x N`` or contains a non-graph or already lifted atom.
    """
    if expr.shape != ("N", "N"):
        raise TypeError(f"kron_I needs an N x N graph-level expression, got {expr.shape}")
    out = []
    for (segs, w), c in expr.terms.items():
        if segs:
            raise TypeError("graph-level expressions have no scalar vector factors")
        lw = []
        for le in w:
            if le.lifted or not le.atom.graph:
                raise TypeError(f"kron_I: {le.atom.name!r} is not a graph-level atom")
            lw.append(Letter(le.atom, le.t, True))
        sign, key = _normal_term((), tuple(lw))
        out.append((key, sign * c))
    a = expr._fn()

    def num(env: NumericEnv):
        X = a(env)
        if np.ndim(X) == 0:  # a multiple of I_N
            X = float(X) * np.eye(env.N)
        return np.kron(X, np.eye(env.n))

    return BExpr(("nN", "nN"))._new(("nN", "nN"), out)._tag(num)


# ---------------------------------------------------------------------------------------
# decisions
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Lemma:
    """A proven identity ``lhs = rhs`` used as a side relation (e.g. a Hadamard fact).

    Attributes
    ----------
    name : str
    lhs, rhs : BExpr
    holds : bool
        Whether the proof (``method``) succeeded; only holding lemmas may be used.
    method : str
        How it was proved (e.g. "per-component sympy").
    """

    name: str
    lhs: BExpr
    rhs: BExpr
    holds: bool
    method: str

    @property
    def difference(self) -> BExpr:
        """``lhs − rhs`` (zero as a matrix function when the lemma holds)."""
        return self.lhs - self.rhs

    def subs(self, mapping: Mapping[Atom, BExpr]) -> Lemma:
        """The lemma instantiated (valid when the lemma holds for all values of the atoms)."""
        return Lemma(
            self.name, self.lhs.subs(mapping), self.rhs.subs(mapping), self.holds, self.method
        )


@dataclass(frozen=True)
class BlockDecision:
    """Outcome of a decision in the block algebra.

    Attributes
    ----------
    holds : bool
        Proved for every ``N`` and ``n``.
    residual : BExpr
        ``lhs − rhs`` in normal form (zero when it holds without lemmas).
    method : str
        How it was decided.
    lemmas : tuple of str
        Names of the lemmas used, with their multipliers.
    """

    holds: bool
    residual: BExpr | None
    method: str
    lemmas: tuple[str, ...] = ()

    @property
    def residual_text(self) -> str:
        """The residual as text ("0" when it holds)."""
        return "0" if self.residual is None else str(self.residual)


def decide_identity(lhs: BExpr, rhs: BExpr, *, lemmas: Sequence[Lemma] = ()) -> BlockDecision:
    """Decide ``lhs = rhs`` for all ``N``, ``n`` in the block algebra.

    Parameters
    ----------
    lhs, rhs : BExpr
        Of the same shape.
    lemmas : sequence of Lemma
        Proven side relations; the residual may be a scalar combination
        ``Σ c_j (lhs_j − rhs_j)`` of them (the ``c_j`` are found by an exact linear
        solve over the coefficients of the normal form).

    Returns
    -------
    BlockDecision
        ``holds`` when the residual is zero, or a combination of the lemmas; the
        residual (without lemmas) in normal form otherwise.
    """
    if lhs.shape != rhs.shape:
        raise TypeError(f"identity sides have shapes {lhs.shape} and {rhs.shape}")
    res = (lhs - rhs).simplified()
    if not res.terms:
        return BlockDecision(True, None, "block normal form")
    for lem in lemmas:
        if not lem.holds:
            raise ValueError(f"lemma {lem.name!r} was not proved; it cannot be used")
    if lemmas:
        diffs = [lem.difference.simplified() for lem in lemmas]
        cs = sp.symbols(f"lemma_c0:{len(lemmas)}")
        keys = set(res.terms)
        for d in diffs:
            keys |= set(d.terms)
        eqs = [
            res.terms.get(k, 0) - sum(c * d.terms.get(k, 0) for c, d in zip(cs, diffs, strict=True))
            for k in keys
        ]
        sol = sp.linsolve(eqs, cs)
        if sol != sp.EmptySet and len(sol.args) == 1:
            vals = sol.args[0]
            if all(not (v.free_symbols & set(cs)) for v in vals):
                used = tuple(
                    f"{lem.name} (×{sp.sstr(sp.simplify(v))})"
                    for lem, v in zip(lemmas, vals, strict=True)
                    if v != 0
                )
                return BlockDecision(True, None, "block normal form + lemmas", used)
    return BlockDecision(False, res, "block normal form")


def dims_differ(a: str, b: str) -> bool:
    """True when the dimension labels ``a`` and ``b`` differ for every ``N >= 2, n, d >= 1``.

    Decided by substituting ``N = 2 + N0``, ``n = 1 + n0``, ``d = 1 + d0`` (``N0, n0,
    d0 >= 0``): the difference is then a polynomial whose coefficients all have one
    sign and whose constant term is nonzero.

    Parameters
    ----------
    a, b : str
        Dimension labels from :data:`DIMS`.

    Returns
    -------
    bool
        True when ``a`` and ``b`` name different sizes for every ``N >= 2``, ``n >= 1``,
        ``d >= 1``; False when they agree for some sizes (or are equal).
    """
    N0, n0, d0 = sp.symbols("N0 n0 d0", nonnegative=True)
    sub = {
        SIZE_SYMBOLS["N"]: 2 + N0,
        SIZE_SYMBOLS["n"]: 1 + n0,
        SIZE_SYMBOLS["d"]: 1 + d0,
    }
    diff = sp.expand((_dim_expr(a) - _dim_expr(b)).xreplace(sub))
    if diff == 0:
        return False
    poly = sp.Poly(diff, N0, n0, d0)
    coeffs = poly.coeffs()
    const = poly.coeff_monomial(1)
    return const != 0 and (all(c >= 0 for c in coeffs) or all(c <= 0 for c in coeffs))


def decide_shape_general(
    shape: tuple[str, str], expected: tuple[str, str], what: str
) -> BlockDecision:
    """Decide that a printed expression has the shape its position needs, for all sizes.

    ``holds`` when the labels agree; when they differ for every ``N >= 2``, ``n``, ``d``
    (:func:`dims_differ`) the printed expression is ill-typed for every size.

    Parameters
    ----------
    shape, expected : (str, str)
        Dimension labels of the printed expression and of its position.
    what : str
        The expression in words (for the method text).

    Returns
    -------
    BlockDecision
        ``holds`` True (shapes agree) or False (ill-typed for every size); the
        ``method`` text states the shapes.

    Raises
    ------
    ValueError
        The labels differ but agree for some sizes (neither verdict is valid for all).
    """
    if tuple(shape) == tuple(expected):
        return BlockDecision(True, None, f"type check: {what} has shape {shape}")
    never = any(dims_differ(a, b) for a, b in zip(shape, expected, strict=True) if a != b)
    if not never:
        raise ValueError(f"{what}: shapes {shape} and {expected} agree for some sizes")
    sh = "x".join(shape)
    ex = "x".join(expected)
    return BlockDecision(
        False,
        None,
        f"type check: {what} has shape {sh}, needs {ex} (differs for every N >= 2, n >= 1)",
    )


# ---------------------------------------------------------------------------------------
# per-component reduction
# ---------------------------------------------------------------------------------------


def component_symbol(atom: Atom) -> sp.Symbol:
    """The symbol of one generic component of a column atom (or diagonal entry).

    Parameters
    ----------
    atom : Atom
        A column atom, or a diagonal atom (then the symbol is its ``k``-th diagonal
        entry, positive when the atom is).

    Returns
    -------
    sympy.Symbol
        ``<name>_k`` (column atom) or ``<name>_kk`` (diagonal atom), real.
    """
    if atom.diagonal:
        return sp.Symbol(f"{atom.name}_kk", positive=atom.positive, real=True)
    return sp.Symbol(f"{atom.name}_k", real=True)


def componentwise(expr: BExpr, defs: Mapping[Atom, sp.Expr] | None = None) -> sp.Expr:
    """Summand ``g`` of a scalar ``expr = Σ_k g(component k)`` (k over all ``nN`` entries).

    Parameters
    ----------
    expr : BExpr
        A ``1 x 1`` expression every term of which is a coefficient times one bilinear
        factor ``xᵀy`` or ``xᵀDy`` (``x, y`` column atoms, ``D`` a diagonal atom).
    defs : mapping Atom -> sympy expression, optional
        Component values of opaque atoms in terms of other component symbols (e.g.
        ``W_k = u_k s_k`` for ``W = u ∘ sgn(u)``); other atoms get
        :func:`component_symbol`.

    Returns
    -------
    sympy.Expr
        ``g``, a function of one component's symbols; ``expr`` is the sum of ``g`` over
        the ``nN`` components with the same function in every component, so a fact
        about ``g`` is a fact for every ``N`` and ``n``.

    Raises
    ------
    ValueError
        When a term is not of the bilinear form (e.g. a matrix between the vectors).
    """
    if expr.shape != ("1", "1"):
        raise ValueError(f"componentwise needs a scalar expression, got shape {expr.shape}")
    defs = dict(defs or {})

    def val(a: Atom) -> sp.Expr:
        return defs.get(a, component_symbol(a))

    out = sp.Integer(0)
    for (segs, w), c in expr.terms.items():
        if w or len(segs) != 1:
            raise ValueError(
                f"term {c}·{segs} is not bilinear in column vectors (one factor xᵀy or xᵀDy)"
            )
        seg = segs[0]
        inner = seg[1:-1]
        if len(inner) > 1 or (inner and not inner[0].diagonal):
            raise ValueError(
                f"term with {_fmt_word(seg, False)}: only a diagonal atom may sit "
                "between the vectors"
            )
        x, y = seg[0], seg[-1]
        if x.lifted or y.lifted or not x.is_row or not y.is_col:
            raise ValueError(f"term {_fmt_word(seg, False)} is not xᵀ(D)y")
        value = val(x.atom) * val(y.atom)
        if inner:
            value *= val(inner[0].atom)
        out += c * value
    return out


# ---------------------------------------------------------------------------------------
# numeric evaluation
# ---------------------------------------------------------------------------------------


@dataclass
class NumericEnv:
    """Numeric values for :func:`evaluate`: one concrete instance of the algebra.

    Parameters
    ----------
    N, n, d : int
        Agents, joints per agent, parameters per agent.
    values : dict atom name -> array
        Block atoms ``(nN, nN)`` / ``(nN, dN)`` / ``(dN, dN)``, column atoms 1-D,
        graph atoms ``(N, N)``.
    scalars : dict sympy Symbol -> float
        Values of the coefficient symbols.
    _lifted : dict, optional
        Internal cache of letter matrices (lifted by ``np.kron``), filled by
        :meth:`letter`; leave at its default.
    """

    N: int
    n: int
    d: int
    values: dict
    scalars: dict
    _lifted: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        for name in ("N", "n", "d"):
            v = getattr(self, name)
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{name} must be a positive int, got {v!r}")

    def dim(self, label: str) -> int:
        """Numeric size of a dimension label."""
        return {"1": 1, "n": self.n, "N": self.N, "nN": self.n * self.N, "dN": self.d * self.N}[
            label
        ]

    def letter(self, le: Letter) -> np.ndarray:
        """Matrix of a letter (lifted: ``np.kron(X, I_n)``; transposed)."""
        k = (le.atom.name, le.lifted)
        if k not in self._lifted:
            if le.atom.name not in self.values:
                raise KeyError(f"no numeric value for atom {le.atom.name!r}")
            X = np.asarray(self.values[le.atom.name], dtype=float)
            if X.ndim == 1:
                X = X.reshape(-1, 1)
            if le.lifted:
                X = np.kron(X, np.eye(self.n))
            self._lifted[k] = X
        X = self._lifted[k]
        return X.T if le.t else X

    def with_values(self, extra: Mapping[str, np.ndarray]) -> NumericEnv:
        """A copy with further (or replaced) atom values."""
        return NumericEnv(self.N, self.n, self.d, {**self.values, **extra}, dict(self.scalars))

    def with_scalars(self, extra: Mapping[sp.Symbol, float]) -> NumericEnv:
        """A copy with further (or replaced) scalar values."""
        return NumericEnv(self.N, self.n, self.d, dict(self.values), {**self.scalars, **extra})

    def scalar(self, c) -> float:
        """Value of a sympy coefficient."""
        return float(sp.sympify(c).xreplace(self.scalars))


def evaluate(expr: BExpr, env: NumericEnv) -> tuple[np.ndarray | float, float]:
    """Numeric value of ``expr`` *as built* (before rewriting) and the scale ``Σ|terms|``.

    Parameters
    ----------
    expr : BExpr
    env : NumericEnv

    Returns
    -------
    (value, scale)
        The value of the expression tree (products, sums, transposes, lifts,
        substitutions, derivatives evaluated numerically) and the sum of the
        magnitudes of the normal-form terms (the scale of a relative tolerance).
    """
    value = expr._fn()(env)
    if isinstance(value, np.ndarray) and value.shape == (1, 1):
        value = float(value[0, 0])
    _, scale = evaluate_normal_form(expr, env)
    return value, scale


def evaluate_normal_form(expr: BExpr, env: NumericEnv) -> tuple[np.ndarray | float, float]:
    """Numeric value of the normal form of ``expr`` and the sum of the magnitudes of its terms.

    Parameters
    ----------
    expr : BExpr
    env : NumericEnv

    Returns
    -------
    (value, scale)
        ``value`` (a float for ``1 x 1``, else an array) and ``Σ |term|`` (Frobenius
        norms), the scale of a relative tolerance.
    """

    def word_value(w: Word) -> np.ndarray:
        # right to left, so a word ending in a vector costs matrix-vector products only
        acc = env.letter(w[-1])
        for le in reversed(w[:-1]):
            acc = env.letter(le) @ acc
        return acc

    total: np.ndarray | float = 0.0
    scale = 0.0
    for (segs, w), c in expr.terms.items():
        val: np.ndarray | float = float(sp.sympify(c).xreplace(env.scalars))
        for seg in segs:
            val = val * float(word_value(seg)[0, 0])
        if w:
            val = val * word_value(w)
        elif expr.shape != ("1", "1"):
            val = val * np.eye(env.dim(expr.shape[0]))  # a multiple of the identity
        scale += float(np.linalg.norm(val)) if isinstance(val, np.ndarray) else abs(val)
        total = total + val
    if isinstance(total, np.ndarray) and total.shape == (1, 1):
        total = float(total[0, 0])
    return total, scale
