"""Exact zero tests for trigonometric-polynomial expressions in joint angles.

Manipulator dynamics are polynomials in ``sin``/``cos`` of sums of joint angles,
in joint velocities and in physical parameters.  ``sympy.simplify`` can decide
such identities but is slow and its answer ``!= 0`` proves nothing.  Here an
expression is reduced to a canonical form instead:

1. ``expand_trig`` rewrites every ``sin``/``cos`` of a sum into products of
   ``sin q_k``, ``cos q_k``;
2. ``sin q_k -> s_k``, ``cos q_k -> c_k`` turns it into a polynomial;
3. the remainder modulo ``{s_k**2 + c_k**2 - 1}`` (a Gröbner basis: the leading
   terms ``s_k**2`` are pairwise coprime) is unique, so the expression is
   identically zero **iff** the remainder is the zero polynomial.

This is a proof, not a numerical test.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

__all__ = ["EntryComparison", "compare_matrices", "trig_canonical", "trig_is_zero"]


def trig_canonical(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> sp.Expr:
    """Canonical polynomial form of ``expr`` modulo the Pythagorean identities.

    Parameters
    ----------
    expr : sympy expression
        Polynomial in ``sin``/``cos`` of integer combinations of ``angles`` and
        in any other symbols (rational functions of the other symbols allowed in
        the coefficients).
    angles : sequence of Symbol
        The angle symbols ``q_1..q_n``.

    Returns
    -------
    sympy expression
        The remainder, written in ``sin(q_k)``, ``cos(q_k)``.
    """
    angles = list(angles)
    s = sp.symbols(f"_s0:{len(angles)}")
    c = sp.symbols(f"_c0:{len(angles)}")
    e = sp.expand_trig(sp.sympify(expr))
    e = e.subs({sp.sin(a): si for a, si in zip(angles, s, strict=True)})
    e = e.subs({sp.cos(a): ci for a, ci in zip(angles, c, strict=True)})
    e = sp.expand(e)
    if e == 0:
        return sp.Integer(0)
    if e.has(sp.sin, sp.cos):
        raise ValueError(f"expression has trigonometric terms not in the angles {angles}: {e}")
    num, den = sp.fraction(sp.together(e))
    pyth = [si**2 + ci**2 - 1 for si, ci in zip(s, c, strict=True)]
    _, rem = sp.reduced(sp.expand(num), pyth, *s, *c, order="lex")
    back = {si: sp.sin(a) for a, si in zip(angles, s, strict=True)}
    back.update({ci: sp.cos(a) for a, ci in zip(angles, c, strict=True)})
    return sp.expand(rem).subs(back) / den


def trig_is_zero(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> bool:
    """Decide exactly whether ``expr`` is identically zero (see module docstring).

    Parameters
    ----------
    expr : sympy expression
        As for :func:`trig_canonical`.
    angles : sequence of Symbol
        The angle symbols ``q_1..q_n``.

    Returns
    -------
    bool
        ``True`` iff the canonical remainder is the zero polynomial: a proof that
        ``expr`` vanishes for all angles, not a numerical test.
    """
    return trig_canonical(expr, angles) == 0


@dataclass(frozen=True)
class EntryComparison:
    """One entry of a printed matrix compared with the derived one.

    Attributes
    ----------
    row, col : int
        Position of the entry (0-based).
    printed : sympy expression
        The printed entry.
    derived : sympy expression
        The derived entry.
    residual : sympy expression
        ``derived − printed`` in canonical form (factored).
    equal : bool
        Whether the residual is exactly zero.
    """

    row: int
    col: int
    printed: sp.Expr
    derived: sp.Expr
    residual: sp.Expr
    equal: bool


def compare_matrices(
    derived: sp.Matrix, printed: sp.Matrix, angles: Sequence[sp.Symbol]
) -> list[EntryComparison]:
    """Compare two matrices entry by entry with the exact trigonometric zero test.

    Parameters
    ----------
    derived : sympy Matrix
        The matrix derived by the library.
    printed : sympy Matrix
        The matrix as printed (same shape).
    angles : sequence of Symbol
        The angle symbols, as for :func:`trig_canonical`.

    Returns
    -------
    list of EntryComparison
        One comparison per entry, in row-major order.

    Raises
    ------
    ValueError
        If the shapes differ.
    """
    derived, printed = sp.Matrix(derived), sp.Matrix(printed)
    if derived.shape != printed.shape:
        raise ValueError(f"shapes differ: derived {derived.shape}, printed {printed.shape}")
    out = []
    for i in range(derived.rows):
        for j in range(derived.cols):
            res = trig_canonical(derived[i, j] - printed[i, j], angles)
            out.append(
                EntryComparison(i, j, printed[i, j], derived[i, j], sp.factor(res), res == 0)
            )
    return out
