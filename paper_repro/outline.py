"""The paper's outline, kept once (``paper_repro/outline.toml`` for this paper).

Every part of the paper in its order, with a stable key, the title the ledger and the site
show, the pattern that finds the part in a claim's free-text reference, and, for the parts
whose printed values are read as excerpts, the verbatim text that opens and closes them.
The quote table (:mod:`paper_repro.quotes`), the sentence map
(:mod:`paper_repro.sentences`), the excerpts (:mod:`paper_repro.data`) and the site
(:mod:`paper_repro.site.builder`) all read it from here.

Which paper's outline: the one of :func:`paper_repro.paper.current`
(:data:`~paper_repro.paper.PAPER` unless inside :func:`paper_repro.paper.using`), or of the
``paper`` given.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from paper_repro.paper import PAPER, Paper, current

__all__ = ["OUTLINE_FILE", "Part", "anchors", "outline", "parse_outline", "titles"]

#: This paper's outline, shipped with the package (:attr:`paper_repro.paper.Paper.outline_path`).
OUTLINE_FILE = PAPER.outline_path

_KEY = re.compile(r"[a-z0-9][a-z0-9.-]*")


@dataclass(frozen=True)
class Part:
    """One part of the paper.

    Parameters
    ----------
    key : str
        Stable slug (lower case, digits, ``.`` and ``-``).
    title : str
        The heading shown for it.
    cites : str
        Regular expression that finds a reference to this part in a claim's ``paper_ref``;
        empty when the part is reached only through an explicit section key.
    starts, ends : str
        Verbatim text of the paper that opens the part and the first text after it; both
        empty when the part has no excerpt span.
    """

    key: str
    title: str
    cites: str = ""
    starts: str = ""
    ends: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not _KEY.fullmatch(self.key):
            raise ValueError(f"outline: part key {self.key!r} is not a slug ([a-z0-9.-])")
        if not isinstance(self.title, str) or not self.title.strip():
            raise ValueError(f"outline: part {self.key!r} needs a title")
        for name in ("cites", "starts", "ends"):
            if not isinstance(getattr(self, name), str):
                raise ValueError(f"outline: part {self.key!r}: {name} must be a string")
        if bool(self.starts) != bool(self.ends):
            raise ValueError(f"outline: part {self.key!r} needs both starts and ends, or neither")
        if self.cites:
            try:
                re.compile(self.cites)
            except re.error as exc:
                raise ValueError(f"outline: part {self.key!r}: cites is no regex: {exc}") from None


def parse_outline(data: dict[str, Any], where: str = "outline.toml") -> tuple[Part, ...]:
    """Validate an outline's content.

    Parameters
    ----------
    data : dict
        As read from an ``outline.toml``: a list ``part`` of tables with the fields of
        :class:`Part`.
    where : str
        The file's name, for messages.

    Returns
    -------
    tuple of Part
        In the paper's order.

    Raises
    ------
    ValueError
        On unknown keys, a missing or duplicate part key, naming the file and part.
    """
    if set(data) - {"part"}:
        raise ValueError(f"{where}: unknown top-level keys {sorted(set(data) - {'part'})}")
    rows = data.get("part")
    if not isinstance(rows, list) or not rows:
        raise ValueError(f"{where}: needs at least one [[part]]")
    fields = set(Part.__dataclass_fields__)
    parts: list[Part] = []
    for i, row in enumerate(rows, 1):
        if not isinstance(row, dict) or set(row) - fields:
            extra = sorted(set(row) - fields) if isinstance(row, dict) else row
            raise ValueError(f"{where}: part {i}: unknown keys {extra}; allowed {sorted(fields)}")
        parts.append(Part(**row))
    keys = [p.key for p in parts]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise ValueError(f"{where}: part keys {dup} appear twice")
    return tuple(parts)


@lru_cache(maxsize=8)
def _outline_of(path: Path) -> tuple[Part, ...]:
    with path.open("rb") as fh:
        return parse_outline(tomllib.load(fh), path.name)


def outline(paper: Paper | None = None) -> tuple[Part, ...]:
    """A paper's outline, parsed once per file.

    Parameters
    ----------
    paper : Paper, optional
        Default :func:`paper_repro.paper.current` (this paper's ``paper_repro/outline.toml``
        unless inside :func:`paper_repro.paper.using`).

    Returns
    -------
    tuple of Part
        In the paper's order.
    """
    return _outline_of((paper or current()).outline_path)


def titles(paper: Paper | None = None) -> dict[str, str]:
    """Part key → title, in the paper's order.

    Parameters
    ----------
    paper : Paper, optional
        Default :func:`paper_repro.paper.current`.

    Returns
    -------
    dict of str to str
    """
    return {p.key: p.title for p in outline(paper)}


def anchors(paper: Paper | None = None) -> dict[str, tuple[str, str]]:
    """Part key → ``(starts, ends)`` for the parts with an excerpt span.

    Parameters
    ----------
    paper : Paper, optional
        Default :func:`paper_repro.paper.current`.

    Returns
    -------
    dict of str to (str, str)
    """
    return {p.key: (p.starts, p.ends) for p in outline(paper) if p.starts}
