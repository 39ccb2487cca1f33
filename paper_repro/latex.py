r"""A small, strict converter from the paper's LaTeX to sympy.

The formulas that the checks compare against are stored in
:mod:`paper_repro.data` exactly as the paper's text file prints them; this
module turns such an excerpt into a sympy object.  It is a tokenizer plus a
recursive-descent parser for the handful of constructs the paper uses, chosen
over ``sympy.parsing.latex`` because its behaviour on this notation is fully
specified here (no optional ANTLR/lark dependency, no silent guesses).  Any
construct not listed below raises :class:`ValueError` naming the token.

Grammar and meaning
-------------------
* **numbers** ``1.2487``, ``0.08``, ``2`` -- the exact rational of the printed
  decimal (``sp.Rational("1.2487")``); nothing is rounded.
* **sums and products** ``a + b``, ``a - b``, unary ``-a``; juxtaposition is
  multiplication (``2\Theta_{i2}\cos(q_{i2})``, ``0.82t``, ``0.6[...]``); ``\cdot``
  is an explicit product.  ``\otimes`` is the Kronecker product, with the same
  precedence as ``\cdot`` and left-associative (the paper always brackets it).
* **fractions** ``\frac{a}{b}``; **powers** ``x^2``, ``x^{2}``; ``^T`` (or
  ``^{T}``) is the transpose and is only accepted on a matrix.
* **functions** ``\cos``/``\sin`` with a parenthesised argument ``\cos(q_{i2})``
  or, without parentheses, exactly one atom with its sub/superscripts
  ``\cos q_{i2}`` (``\cos q_{i2}\dot q_{i1}`` is ``cos(q_{i2})·q̇_{i1}``).
* **symbols**: a letter or a Greek command (``\Theta \Gamma \Phi \beta \gamma
  \varepsilon \epsilon \lambda``), optionally under ``\dot`` (``\dot{q}``,
  ``\dot q``), with a subscript (``_{i1}``, ``_1``, nested ``l_{c_{i1}}``) and an
  optional ``^*`` (``v_{i1}^*``).  A symbol's *name* is its LaTeX with the
  subscript always braced and no spaces: ``\Theta_{i1}``, ``\dot{q}_{i2}``,
  ``v_{i1}^*``, ``\dot{v}_{i1}^*``, ``l_{c_{i1}}``, ``P_{1}``, ``g``, ``t``.  Names
  are looked up in the ``symbols`` mapping given to :func:`parse` (an unmapped
  name is an error); without a mapping each name becomes ``sp.Symbol(name)``.
* **the paper's q_{i12} convention** (Sect. 4, Example 1: "q_{i12} and
  \dot{q}_{i12} denote q_{i1} + q_{i2} and \dot{q}_{i1} + \dot{q}_{i2}"): for the
  bases ``q`` and ``\dot{q}`` a subscript ``<index letter>12`` is the *sum* of the
  symbols with subscripts ``<index>1`` and ``<index>2``.  No other base is
  expanded.
* **constants**: ``\pi``; ``I_{n}`` / ``I_4`` with an integer subscript is the
  ``n × n`` identity matrix.
* **matrices** ``\begin{bmatrix} a & b \\ c & d \end{bmatrix}``; **lists**
  ``[a, b, c]`` or ``(a, b, c)`` (two or more comma-separated items) are a
  ``1 × k`` row, or, when every item is a column matrix of one height, those
  columns side by side (``[P_1, P_2, P_3, P_4]``); ``[...]^T`` is thus a column.
* ``\text{diag}(a, b, ...)`` is the diagonal matrix of scalars.
* ``$`` is ignored: the text file closes and reopens math mode where the paper
  breaks a formula over a page (``\text{diag}(0.97,$ $1.2)``).
* **relations** ``=``, ``<``, ``>``, ``\in``, ``\geq``, ``\leq`` are not part of an
  expression: :func:`split_relations` cuts an excerpt at the top-level relations
  and :func:`parse_side` parses one side (e.g. the right of ``\gamma = 0.8``).
  Units after a printed number (``9.8m/s^2``) are removed by ``parse_side(...,
  unit=...)`` only when given explicitly.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

import sympy as sp

__all__ = [
    "Node",
    "evaluate",
    "parse",
    "parse_side",
    "parse_tree",
    "split_relations",
    "strip_unit",
    "symbol_names",
    "tokenize",
]

#: Greek-letter commands accepted as symbol bases (anything else is an error).
GREEK = frozenset({"Theta", "Gamma", "Phi", "beta", "gamma", "varepsilon", "epsilon", "lambda"})
#: Relation tokens that separate the sides of an excerpt (never inside an expression).
RELATIONS = frozenset({"=", "<", ">", r"\in", r"\geq", r"\leq"})
#: Bases to which the paper's ``_{i12}`` (sum of joints 1 and 2) convention applies.
SUM_CONVENTION_BASES = frozenset({"q", r"\dot{q}"})
_SINGLE = set("{}()[]+-^_&,*=<>")


@dataclass(frozen=True)
class Token:
    """One lexical token: ``kind`` in ``num, cmd, letter, char, rowsep``; ``pos`` in the text."""

    kind: str
    text: str
    pos: int


def tokenize(text: str) -> list[Token]:
    """Split ``text`` into tokens (see the module docstring).

    Parameters
    ----------
    text : str
        LaTeX as printed in the paper's text file.

    Returns
    -------
    list of Token

    Raises
    ------
    ValueError
        On a character the converter does not know (named with its position).
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    out: list[Token] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch.isspace() or ch == "$":
            i += 1
        elif ch.isdigit() or (ch == "." and i + 1 < n and text[i + 1].isdigit()):
            m = re.match(r"\d*\.?\d+|\d+", text[i:])
            assert m is not None  # the branch condition guarantees a digit
            out.append(Token("num", m.group(), i))
            i += m.end()
        elif ch == "\\":
            if text.startswith("\\\\", i):
                out.append(Token("rowsep", "\\\\", i))
                i += 2
                continue
            m = re.match(r"\\[A-Za-z]+", text[i:])
            if m is None:
                raise ValueError(f"unknown LaTeX control sequence at {i}: {text[i : i + 2]!r}")
            out.append(Token("cmd", m.group(), i))
            i += m.end()
        elif ch.isalpha() and ch.isascii():
            out.append(Token("letter", ch, i))
            i += 1
        elif ch in _SINGLE:
            out.append(Token("char", ch, i))
            i += 1
        else:
            raise ValueError(f"unknown character {ch!r} at {i} in {text!r}")
    return out


# ----------------------------------------------------------------------------- syntax tree


@dataclass(frozen=True)
class Node:
    """A node of the parse tree: ``op`` and its ``args`` (nodes or strings).

    ``op`` is one of ``num`` (args: decimal text), ``sym`` (name), ``pi``, ``eye`` (n),
    ``add`` (terms), ``neg``, ``mul`` (factors), ``kron`` (left, right), ``frac``,
    ``pow``, ``transpose``, ``cos``, ``sin``, ``diag`` (items), ``list`` (items),
    ``matrix`` (rows, each a tuple of nodes).
    """

    op: str
    args: tuple

    def __repr__(self) -> str:
        return f"{self.op}{self.args!r}"


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = tokenize(text)
        self.i = 0

    # -- token helpers
    def peek(self, k: int = 0) -> Token | None:
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else None

    def at(self, text: str, k: int = 0) -> bool:
        t = self.peek(k)
        return t is not None and t.text == text

    def error(self, what: str, tok: Token | None = None) -> ValueError:
        tok = tok if tok is not None else self.peek()
        where = "end of input" if tok is None else f"token {tok.text!r} at {tok.pos}"
        return ValueError(f"{what}: {where} in {self.text!r}")

    def take(self, text: str | None = None) -> Token:
        tok = self.peek()
        if tok is None:
            raise self.error(f"expected {text!r}" if text else "unexpected end")
        if text is not None and tok.text != text:
            raise self.error(f"expected {text!r}")
        self.i += 1
        return tok

    # -- grammar
    def parse_all(self) -> Node:
        node = self.expr()
        if self.peek() is not None:
            tok = self.peek()
            if tok.text in RELATIONS:
                raise self.error("relation inside an expression (use split_relations/parse_side)")
            raise self.error("unexpected token")
        return node

    def expr(self) -> Node:
        terms: list[Node] = []
        sign = None
        if self.at("+") or self.at("-"):
            sign = self.take().text
        t = self.term()
        terms.append(Node("neg", (t,)) if sign == "-" else t)
        while self.at("+") or self.at("-"):
            op = self.take().text
            t = self.term()
            terms.append(Node("neg", (t,)) if op == "-" else t)
        return terms[0] if len(terms) == 1 else Node("add", tuple(terms))

    def _starts_factor(self) -> bool:
        tok = self.peek()
        if tok is None:
            return False
        if tok.kind in ("num", "letter"):
            return True
        if tok.kind == "cmd":
            return tok.text not in (r"\otimes", r"\cdot", r"\end", *RELATIONS)
        return tok.text in ("(", "[", "{")

    def term(self) -> Node:
        node = self.postfix()
        while True:
            if self.at(r"\otimes"):
                self.take()
                node = Node("kron", (node, self.postfix()))
            elif self.at(r"\cdot"):
                self.take()
                node = _mul(node, self.postfix())
            elif self._starts_factor():
                node = _mul(node, self.postfix())
            else:
                return node

    def postfix(self) -> Node:
        node = self.atom()
        while self.at("^"):
            self.take("^")
            if self.at("T") or (self.at("{") and self.at("T", 1) and self.at("}", 2)):
                if self.at("{"):
                    self.take("{")
                    self.take("T")
                    self.take("}")
                else:
                    self.take("T")
                node = Node("transpose", (node,))
            elif self.at("*"):
                raise self.error("'^*' only directly after a symbol")
            else:
                node = Node("pow", (node, self.script()))
        return node

    def script(self) -> Node:
        """Argument of ``^``: a braced expression or one digit/letter token."""
        if self.at("{"):
            self.take("{")
            e = self.expr()
            self.take("}")
            return e
        tok = self.take()
        if tok.kind == "num" and re.fullmatch(r"\d", tok.text):
            return Node("num", (tok.text,))
        if tok.kind == "num":
            raise self.error("multi-digit exponent must be braced", tok)
        raise self.error("unsupported exponent", tok)

    def atom(self) -> Node:
        tok = self.peek()
        if tok is None:
            raise self.error("expected an expression")
        if tok.kind == "num":
            self.take()
            return Node("num", (tok.text,))
        if tok.text == "(" or tok.text == "[":
            return self.group()
        if tok.text == "{":
            self.take("{")
            e = self.expr()
            self.take("}")
            return e
        if tok.kind == "letter" or (tok.kind == "cmd" and tok.text[1:] in GREEK):
            return self.symbol()
        if tok.kind == "cmd":
            name = tok.text
            if name == r"\dot":
                return self.symbol()
            if name in (r"\cos", r"\sin"):
                self.take()
                if self.at("^"):
                    raise self.error("powers of functions are not supported")
                arg = self.paren_expr() if self.at("(") else self.postfix()
                return Node(name[1:], (arg,))
            if name == r"\frac":
                self.take()
                num = self.braced()
                den = self.braced()
                return Node("frac", (num, den))
            if name == r"\pi":
                self.take()
                return Node("pi", ())
            if name == r"\text":
                self.take()
                word = self.braced_word()
                if word != "diag":
                    raise self.error(f"unsupported \\text{{{word}}}", tok)
                if not self.at("("):
                    raise self.error("expected '(' after \\text{diag}")
                g = self.group()
                items = g.args if g.op == "list" else (g,)
                return Node("diag", tuple(items))
            if name == r"\begin":
                return self.matrix()
        raise self.error("unknown construct", tok)

    def braced(self) -> Node:
        self.take("{")
        e = self.expr()
        self.take("}")
        return e

    def braced_word(self) -> str:
        self.take("{")
        letters = []
        while not self.at("}"):
            tok = self.take()
            if tok.kind != "letter":
                raise self.error("expected letters", tok)
            letters.append(tok.text)
        self.take("}")
        return "".join(letters)

    def paren_expr(self) -> Node:
        self.take("(")
        e = self.expr()
        self.take(")")
        return e

    def group(self) -> Node:
        """``( e )`` grouping, or ``( a, b, ... )`` / ``[ a, b, ... ]`` lists."""
        open_ = self.take().text
        close = ")" if open_ == "(" else "]"
        items = [self.expr()]
        while self.at(","):
            self.take(",")
            items.append(self.expr())
        self.take(close)
        if len(items) == 1 and open_ == "(":
            return items[0]
        if len(items) == 1:
            raise self.error("a one-item [...] is not a construct of the paper")
        return Node("list", tuple(items))

    def matrix(self) -> Node:
        self.take(r"\begin")
        env = self.braced_word()
        if env != "bmatrix":
            raise self.error(f"unsupported environment {env!r}")
        rows: list[tuple[Node, ...]] = []
        row: list[Node] = []
        while True:
            if self.at(r"\end"):
                break
            row.append(self.expr())
            if self.at("&"):
                self.take("&")
                continue
            if self.peek() is not None and self.peek().kind == "rowsep":
                self.take()
                rows.append(tuple(row))
                row = []
                continue
            if self.at(r"\end"):
                break
            raise self.error("expected '&', '\\\\' or \\end{bmatrix}")
        if row:
            rows.append(tuple(row))
        self.take(r"\end")
        if self.braced_word() != "bmatrix":
            raise self.error("\\begin{bmatrix} closed by another environment")
        if not rows:
            raise self.error("empty matrix")
        return Node("matrix", tuple(rows))

    def subscript_text(self) -> str:
        """Raw text of a subscript (braced, possibly nested), normalised without spaces."""
        if not self.at("{"):
            tok = self.take()
            if tok.kind not in ("num", "letter"):
                raise self.error("unsupported subscript", tok)
            return tok.text
        self.take("{")
        depth, parts = 1, []
        while True:
            tok = self.take()
            if tok.text == "{":
                depth += 1
            elif tok.text == "}":
                depth -= 1
                if depth == 0:
                    break
            parts.append(tok.text)
        if not parts:
            raise self.error("empty subscript")
        return "".join(parts)

    def symbol(self) -> Node:
        tok = self.take()
        if tok.text == r"\dot":
            if self.at("{"):
                self.take("{")
                inner = self.take()
                self.take("}")
            else:
                inner = self.take()
            if inner.kind != "letter" and not (inner.kind == "cmd" and inner.text[1:] in GREEK):
                raise self.error("\\dot of something other than a symbol", inner)
            base = rf"\dot{{{inner.text}}}"
        else:
            base = tok.text
        sub: str | None = None
        star = False
        while True:
            if self.at("_") and sub is None:
                self.take("_")
                sub = self.subscript_text()
            elif self.at("^") and self.at("*", 1) and not star:
                self.take("^")
                self.take("*")
                star = True
            elif self.at("^") and self.at("{", 1) and self.at("*", 2) and self.at("}", 3):
                if star:
                    raise self.error("double '^*'")
                for t in "^{*}":
                    self.take(t)
                star = True
            else:
                break
        if base == "I" and sub is not None and sub.isdigit() and not star:
            return Node("eye", (int(sub),))
        if (
            base in SUM_CONVENTION_BASES
            and sub is not None
            and re.fullmatch(r"[a-z]12", sub)
            and not star
        ):
            idx = sub[0]
            return Node(
                "add", (Node("sym", (f"{base}_{{{idx}1}}",)), Node("sym", (f"{base}_{{{idx}2}}",)))
            )
        name = base + (f"_{{{sub}}}" if sub is not None else "") + ("^*" if star else "")
        return Node("sym", (name,))


def _mul(a: Node, b: Node) -> Node:
    left = a.args if a.op == "mul" else (a,)
    return Node("mul", (*left, b))


def parse_tree(text: str) -> Node:
    """Parse one expression (no relations) into a :class:`Node` tree.

    Parameters
    ----------
    text : str
        LaTeX of a single expression.

    Returns
    -------
    Node

    Raises
    ------
    ValueError
        On any construct outside the grammar of the module docstring.
    """
    return _Parser(text).parse_all()


# ----------------------------------------------------------------------------- evaluation


def _is_matrix(x: object) -> bool:
    return isinstance(x, sp.MatrixBase)


def _kron(a: sp.MatrixBase, b: sp.MatrixBase) -> sp.Matrix:
    """Kronecker product ``a ⊗ b`` of explicit matrices (block (i, j) is ``a[i, j] b``)."""
    r, c = b.shape
    return sp.Matrix(a.rows * r, a.cols * c, lambda i, j: a[i // r, j // c] * b[i % r, j % c])


def evaluate(node: Node, symbols: Mapping[str, object] | None = None):
    """Evaluate a parse tree to a sympy expression or explicit ``sp.Matrix``.

    Parameters
    ----------
    node : Node
        From :func:`parse_tree`.
    symbols : mapping of str to sympy object, optional
        Symbol name (see module docstring) → what it stands for (a sympy
        expression, or a matrix for names such as ``P_{1}``).  When given, every
        symbol of the expression must be mapped.

    Returns
    -------
    sympy.Expr or sympy.Matrix

    Raises
    ------
    ValueError
        For an unmapped symbol or an operation that makes no sense for the
        operand (``^T`` of a scalar, ``\\cos`` of a matrix, ragged matrix, ...).
    """
    op, args = node.op, node.args
    ev = lambda n: evaluate(n, symbols)  # noqa: E731
    if op == "num":
        return sp.Rational(args[0])
    if op == "sym":
        name = args[0]
        if symbols is None:
            return sp.Symbol(name)
        if name not in symbols:
            raise ValueError(f"symbol {name!r} has no entry in the symbols mapping")
        return symbols[name]
    if op == "pi":
        return sp.pi
    if op == "eye":
        if args[0] < 1:
            raise ValueError(f"identity I_{args[0]} must have a positive size")
        return sp.eye(args[0])
    if op == "neg":
        return -ev(args[0])
    if op == "add":
        vals = [ev(a) for a in args]
        kinds = {_is_matrix(v) for v in vals}
        if len(kinds) > 1:
            raise ValueError(f"sum of a matrix and a scalar in {node!r}")
        out = vals[0]
        for v in vals[1:]:
            if _is_matrix(v) and v.shape != out.shape:
                raise ValueError(f"sum of matrices of shapes {out.shape} and {v.shape}")
            out = out + v
        return out
    if op == "mul":
        out = ev(args[0])
        for a in args[1:]:
            v = ev(a)
            if _is_matrix(out) and _is_matrix(v) and out.cols != v.rows:
                raise ValueError(f"product of matrices of shapes {out.shape} and {v.shape}")
            out = out * v
        return out
    if op == "kron":
        a, b = ev(args[0]), ev(args[1])
        if not (_is_matrix(a) and _is_matrix(b)):
            raise ValueError(f"\\otimes needs two matrices in {node!r}")
        return _kron(a, b)
    if op == "frac":
        num, den = ev(args[0]), ev(args[1])
        if _is_matrix(den):
            raise ValueError(f"\\frac with a matrix denominator in {node!r}")
        return num / den
    if op == "pow":
        base, ex = ev(args[0]), ev(args[1])
        if _is_matrix(ex):
            raise ValueError(f"matrix exponent in {node!r}")
        return base**ex
    if op == "transpose":
        v = ev(args[0])
        if not _is_matrix(v):
            raise ValueError(f"^T applied to the scalar {v} in {node!r}")
        return v.T
    if op in ("cos", "sin"):
        v = ev(args[0])
        if _is_matrix(v):
            raise ValueError(f"\\{op} of a matrix in {node!r}")
        return getattr(sp, op)(v)
    if op == "diag":
        vals = [ev(a) for a in args]
        if any(_is_matrix(v) for v in vals):
            raise ValueError(f"\\text{{diag}} of matrices is not used by the paper: {node!r}")
        return sp.diag(*vals)
    if op == "list":
        vals = [ev(a) for a in args]
        if not any(_is_matrix(v) for v in vals):
            return sp.Matrix([vals])
        if all(_is_matrix(v) and v.cols == 1 for v in vals) and len({v.rows for v in vals}) == 1:
            return sp.Matrix.hstack(*vals)
        raise ValueError(f"list mixes scalars and matrices or columns of unequal height: {node!r}")
    if op == "matrix":
        rows = [[ev(c) for c in r] for r in args]
        if len({len(r) for r in rows}) != 1:
            raise ValueError(f"ragged matrix (row lengths {[len(r) for r in rows]})")
        if any(_is_matrix(c) for r in rows for c in r):
            raise ValueError("block matrices are not used by the paper")
        return sp.Matrix(rows)
    raise ValueError(f"unknown node {op!r}")


def parse(text: str, symbols: Mapping[str, object] | None = None):
    """Parse one LaTeX expression of the paper to sympy (see the module docstring).

    Parameters
    ----------
    text : str
        A single expression (no ``=``; use :func:`parse_side` for an equation).
    symbols : mapping of str to sympy object, optional
        Symbol names → sympy objects; see :func:`evaluate`.

    Returns
    -------
    sympy.Expr or sympy.Matrix

    Raises
    ------
    ValueError
        On unknown tokens or constructs, relations, unmapped symbols.
    """
    return evaluate(parse_tree(text), symbols)


def split_relations(text: str) -> tuple[list[str], list[str]]:
    """Cut ``text`` at its top-level relation symbols.

    Parameters
    ----------
    text : str
        E.g. ``c_2 > \\frac{\\varepsilon}{2} = 0.49``.

    Returns
    -------
    sides : list of str
        The raw text of each side, stripped (``["c_2", "\\frac{\\varepsilon}{2}", "0.49"]``).
    relations : list of str
        The relations between consecutive sides (``[">", "="]``).

    Raises
    ------
    ValueError
        On unbalanced brackets or an empty side.
    """
    toks = tokenize(text)
    depth = 0
    cuts: list[tuple[int, int, str]] = []
    for t in toks:
        if t.text in ("{", "(", "[") or t.text == r"\begin":
            depth += 1
        elif t.text in ("}", ")", "]") or t.text == r"\end":
            depth -= 1
            if depth < 0:
                raise ValueError(f"unbalanced {t.text!r} at {t.pos} in {text!r}")
        elif depth == 0 and t.text in RELATIONS:
            cuts.append((t.pos, t.pos + len(t.text), t.text))
    if depth != 0:
        raise ValueError(f"unbalanced brackets in {text!r}")
    sides, rels, start = [], [], 0
    for a, b, rel in cuts:
        sides.append(text[start:a].strip())
        rels.append(rel)
        start = b
    sides.append(text[start:].strip())
    if any(not s for s in sides):
        raise ValueError(f"empty side of a relation in {text!r}")
    return sides, rels


def parse_side(
    text: str,
    side: int = -1,
    symbols: Mapping[str, object] | None = None,
    unit: str | None = None,
):
    """Parse one side of a relation chain such as ``\\gamma = 0.8``.

    Parameters
    ----------
    text : str
        The excerpt.
    side : int
        Index into :func:`split_relations` ``(text)[0]`` (default: the last side).
    symbols : mapping, optional
        See :func:`evaluate`.
    unit : str, optional
        A printed unit that must end the excerpt (whitespace-insensitive) and is
        removed before parsing, e.g. ``"m/s^2"`` for ``g = 9.8m/s^2``.

    Returns
    -------
    sympy.Expr or sympy.Matrix

    Raises
    ------
    ValueError
        If the side does not exist, the unit is not there, or the side does not parse.
    """
    if unit is not None:
        # the unit is not LaTeX of this grammar ('/'): cut it off the raw text first
        text = strip_unit(text, unit)
    sides, _ = split_relations(text)
    try:
        s = sides[side]
    except IndexError:
        raise ValueError(f"side {side} does not exist in {text!r} ({len(sides)} sides)") from None
    return parse(s, symbols)


def strip_unit(text: str, unit: str) -> str:
    """Remove the printed ``unit`` from the end of ``text`` (whitespace-insensitive).

    Parameters
    ----------
    text : str
        E.g. ``g = 9.8m/s^2``.
    unit : str
        E.g. ``m/s^2``.

    Returns
    -------
    str
        ``text`` without the unit (inner whitespace kept), e.g. ``g = 9.8``.

    Raises
    ------
    ValueError
        If ``text`` does not end with ``unit``.
    """
    chars = [c for c in unit if not c.isspace()]
    if not chars:
        raise ValueError("unit must not be empty")
    pattern = r"\s*".join(re.escape(c) for c in chars) + r"\s*$"
    m = re.search(pattern, text)
    if m is None:
        raise ValueError(f"unit {unit!r} not at the end of {text!r}")
    return text[: m.start()]


def symbol_names(text: str) -> set[str]:
    """The symbol names (see module docstring) occurring in one expression ``text``."""
    out: set[str] = set()

    def walk(n: Node) -> None:
        if n.op == "sym":
            out.add(n.args[0])
        for a in n.args:
            if isinstance(a, Node):
                walk(a)
            elif isinstance(a, tuple):
                for b in a:
                    if isinstance(b, Node):
                        walk(b)

    walk(parse_tree(text))
    return out
