"""Small, deterministic text renderers for results (Markdown tables, rounded numbers).

Notebooks display what these return, so stored outputs are identical on every
machine: floats are rounded to a fixed number of significant digits.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["fmt", "markdown_table"]


def fmt(value: Any, digits: int = 6) -> str:
    """Format a value for display: floats to ``digits`` significant digits, others via ``str``.

    Parameters
    ----------
    value : Any
        The value; floats and numpy scalars (anything with a ``dtype``) are rounded,
        booleans and everything else are shown with ``str``.
    digits : int
        Significant digits of floats.

    Returns
    -------
    str
        The display text (``%g`` style, so identical on every machine).
    """
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float) or hasattr(value, "dtype"):
        return f"{float(value):.{digits}g}"
    return str(value)


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence[Any]], digits: int = 6) -> str:
    """A GitHub-flavoured Markdown table; ``|`` inside cells is escaped.

    Parameters
    ----------
    headers : sequence of str
        Column titles.
    rows : iterable of sequences
        The rows; each value is formatted with :func:`fmt`.
    digits : int
        Significant digits of floats.

    Returns
    -------
    str
        The table, one line per row, ending with a newline.
    """

    def cell(v: Any) -> str:
        return fmt(v, digits).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"
