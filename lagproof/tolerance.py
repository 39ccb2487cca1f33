"""Comparison rules for stored results: exact, or a declared float tolerance.

A float never decides equality by its bytes: two machines (another CPU family, another
BLAS kernel, another thread count) compute the same simulation to within its own error,
not to the last bit.  Every stored artefact therefore has a :class:`Rule`: ``exact`` for
statuses, text, structure, rationals and anything decided symbolically, and, for floats,
``|committed − rebuilt| <= atol + rtol · |committed|`` — the tolerance model of
pytest-regressions' ``num_regression`` / ``ndarrays_regression`` and of
:func:`numpy.isclose`.  pytest-regressions itself is not used: it is a pytest fixture that
compares files it owns inside a test, while ``python -m paper_repro check`` compares whole
output folders from the command line; the ~100 lines below implement its semantics.

Two comparers are provided: :func:`compare_csv` (cell by cell, numbers by the column's rule,
everything else exact) and :func:`compare_json` (recursively: keys, types, strings and
booleans exact, numbers by the rule of their path).  Each returns :class:`Mismatch` records
that say where, the two values, their difference and the tolerance.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

__all__ = [
    "EXACT",
    "GRID_SHARE",
    "Mismatch",
    "Rule",
    "compare_csv",
    "compare_json",
    "grid_decimals",
    "parse_number",
]


@dataclass(frozen=True)
class Rule:
    """How two stored values are compared.

    Parameters
    ----------
    name : str
        Short name shown in reports.
    rtol, atol : float
        Relative and absolute tolerance (``0, 0``: exact).  Numbers agree when
        ``|a − b| <= atol + rtol · |a|`` (``a`` the committed value); NaN equals NaN.
    why : str
        Where the tolerance comes from (the computation's own error).
    """

    name: str
    rtol: float = 0.0
    atol: float = 0.0
    why: str = ""

    def __post_init__(self) -> None:
        for k in ("rtol", "atol"):
            v = getattr(self, k)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"Rule {self.name!r}: {k} must be a finite number >= 0, got {v!r}")

    @property
    def exact(self) -> bool:
        """Whether the rule is exact (no tolerance)."""
        return self.rtol == 0 and self.atol == 0

    def bound(self, committed: float) -> float:
        """The allowed difference at the committed value ``committed``."""
        return self.atol + self.rtol * abs(committed)

    def agree(self, committed: float, rebuilt: float) -> bool:
        """Whether two numbers agree under this rule.

        Parameters
        ----------
        committed, rebuilt : float

        Returns
        -------
        bool
        """
        if math.isnan(committed) or math.isnan(rebuilt):
            return math.isnan(committed) and math.isnan(rebuilt)
        if math.isinf(committed) or math.isinf(rebuilt):
            return committed == rebuilt
        return abs(committed - rebuilt) <= self.bound(committed)

    def describe(self) -> str:
        """``"exact"`` or ``"atol A + rtol R"``."""
        return "exact" if self.exact else f"atol {self.atol:g} + rtol {self.rtol:g}"


#: Exact comparison (statuses, text, structure, rationals, certificates).
EXACT = Rule("exact", why="decided exactly (text, status, rational, symbolic)")


@dataclass(frozen=True)
class Mismatch:
    """One value that differs beyond its rule.

    Parameters
    ----------
    location : str
        Where (``line 12, column q1_1`` or a JSON path).
    committed, rebuilt : str
        The two values as stored.
    difference : float or None
        ``|committed − rebuilt|`` for numbers, else ``None``.
    tolerance : str
        The rule's description and, for numbers, the allowed difference.
    """

    location: str
    committed: str
    rebuilt: str
    difference: float | None
    tolerance: str

    def __str__(self) -> str:
        diff = "" if self.difference is None else f", |difference| {self.difference:.3g}"
        return (
            f"{self.location}: committed {self.committed}, rebuilt {self.rebuilt}{diff} "
            f"(tolerance: {self.tolerance})"
        )


def parse_number(text: str) -> float | None:
    """The float a CSV cell holds, or ``None`` when it is not a number.

    Parameters
    ----------
    text : str

    Returns
    -------
    float or None
    """
    try:
        return float(text)
    except ValueError:
        return None


def _numbers(committed: float, rebuilt: float, rule: Rule, where: str, a: str, b: str):
    if rule.agree(committed, rebuilt):
        return None
    finite = math.isfinite(committed) and math.isfinite(rebuilt)
    diff = abs(committed - rebuilt) if finite else None
    tol = rule.describe() + (f" = {rule.bound(committed):.3g}" if finite and not rule.exact else "")
    return Mismatch(where, a, b, diff, tol)


def compare_csv(
    committed: str, rebuilt: str, rule_for: Callable[[str], Rule], *, limit: int = 20
) -> list[Mismatch]:
    """Compare two CSV texts cell by cell.

    Parameters
    ----------
    committed, rebuilt : str
        The files' texts.  The first row is the header when it holds a non-number.
    rule_for : callable
        Column name (or ``"column K"`` without a header) → :class:`Rule` for its numbers.
        Cells that are not numbers are compared exactly.
    limit : int
        Stop after this many mismatches (a count of the rest is appended).

    Returns
    -------
    list of Mismatch
        Empty when the files agree under the rules.
    """
    ra = list(csv.reader(io.StringIO(committed)))
    rb = list(csv.reader(io.StringIO(rebuilt)))
    out: list[Mismatch] = []
    if len(ra) != len(rb):
        return [Mismatch("rows", str(len(ra)), str(len(rb)), None, "exact")]
    header = ra[0] if ra and any(parse_number(c) is None for c in ra[0]) else None
    extra = 0
    for i, (x, y) in enumerate(zip(ra, rb, strict=True), start=1):
        if len(x) != len(y):
            out.append(Mismatch(f"line {i}", f"{len(x)} cells", f"{len(y)} cells", None, "exact"))
            continue
        for j, (a, b) in enumerate(zip(x, y, strict=True)):
            if a == b:
                continue
            col = header[j] if header is not None and j < len(header) else f"column {j + 1}"
            where = f"line {i}, column {col}"
            na, nb = parse_number(a), parse_number(b)
            if (i == 1 and header is not None) or na is None or nb is None:
                m = Mismatch(where, repr(a), repr(b), None, "exact (text)")
            else:
                m = _numbers(na, nb, rule_for(col), where, a, b)
            if m is not None:
                if len(out) < limit:
                    out.append(m)
                else:
                    extra += 1
    if extra:
        out.append(Mismatch("…", f"{extra} more cells differ", "", None, ""))
    return out


_RATIONAL = re.compile(r"-?\d+(/\d+)?")


def _walk(
    a: Any, b: Any, path: str, rule_for: Callable[[str], Rule], rational: Rule | None = None
) -> Iterator[Mismatch]:
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        if (a is not b and a != b) or type(a) is not type(b):
            yield Mismatch(path or "/", repr(a), repr(b), None, "exact")
        return
    if isinstance(a, int | float) and isinstance(b, int | float):
        m = _numbers(float(a), float(b), rule_for(path), path or "/", repr(a), repr(b))
        if m is not None:
            yield m
        return
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                side = "rebuilt" if k in b else "committed"
                yield Mismatch(
                    f"{path}/{k}",
                    "—" if k in b else "present",
                    "present" if k in b else "—",
                    None,
                    f"exact (key only in the {side} file)",
                )
            else:
                yield from _walk(a[k], b[k], f"{path}/{k}", rule_for, rational)
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield Mismatch(path or "/", f"{len(a)} items", f"{len(b)} items", None, "exact")
            return
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            yield from _walk(x, y, f"{path}[{k}]", rule_for, rational)
        return
    if (
        rational is not None
        and isinstance(a, str)
        and isinstance(b, str)
        and _RATIONAL.fullmatch(a)
        and _RATIONAL.fullmatch(b)
    ):
        fa, fb = Fraction(a), Fraction(b)
        m = _numbers(float(fa), float(fb), rational, path or "/", repr(a), repr(b))
        if m is not None:
            yield m
        return
    if type(a) is not type(b) or a != b:
        ta, tb = repr(a), repr(b)
        yield Mismatch(path or "/", ta[:120], tb[:120], None, "exact")


def compare_json(
    committed: Any,
    rebuilt: Any,
    rule_for: Callable[[str], Rule],
    root: str = "",
    rational: Rule | None = None,
) -> list[Mismatch]:
    """Compare two parsed JSON documents.

    Parameters
    ----------
    committed, rebuilt : Any
        Parsed JSON (dicts, lists, strings, numbers, booleans, ``None``).
    rule_for : callable
        JSON path (``/claims[3]/reproduced_value/margin``) → :class:`Rule` for a number
        there.  Strings, booleans, ``None``, keys and lengths are compared exactly.
    root : str
        Path of the compared documents inside a larger one (prefix of every location).
    rational : Rule, optional
        When given, two strings that are both exact rationals (``"7214/390625"``) are
        compared as numbers under it instead of exactly: for documents rebuilt from
        deliberately perturbed inputs, whose exact values then legitimately move.

    Returns
    -------
    list of Mismatch
    """
    return list(_walk(committed, rebuilt, root, rule_for, rational))


#: Share of the margin that the rounding grid of a certified P may take (see
#: :func:`grid_decimals`).
GRID_SHARE = 1e-2


def grid_decimals(margin: float, share: float = GRID_SHARE, most: int = 12) -> int:
    """Decimal places to round a solver's ``P`` to before its exact proof.

    The float ``P`` of an interior-point solve moves by ~1e-8 between machines (another
    BLAS kernel); rounded to 8 decimals, the certified rational ``P`` — and so the
    certificate's pivots and bounds — would differ from machine to machine.  Rounding to a
    grid ``10^-d <= share · margin`` (the coarsest such) keeps the proof (the rounding moves
    Φ's eigenvalues by about the grid, a ``share`` of the margin) while making the rounded
    ``P`` the same everywhere unless an entry lies within the float noise of a grid
    midpoint (probability ≈ noise / grid per entry).

    Parameters
    ----------
    margin : float
        The float margin ``t`` of the solve (> 0).
    share : float
        Grid size as a share of ``margin``.
    most : int
        Upper limit of the decimals (tiny margins).

    Returns
    -------
    int
        Decimal places, at least 1.

    Raises
    ------
    ValueError
        If ``margin`` or ``share`` is not a finite positive number.
    """
    for name, v in (("margin", margin), ("share", share)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
    return int(min(most, max(1, math.ceil(-math.log10(share * margin)))))
