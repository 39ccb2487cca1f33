"""What each claim judges, in the paper's own words (``paper_repro/quotes.toml``).

Every claim of the ledger quotes the sentence, formula or number it judges, verbatim from the
paper's text file.  The quotes are data, kept beside :mod:`paper_repro.data` in
``quotes.toml``; this module loads them, attaches them to the claims the check modules build,
and verifies them against the paper's text.

The paper's text is not redistributed with the project.  :func:`paper_text` reads it where
:meth:`paper_repro.paper.Paper.text_path` says (for this paper ``$LAGPROOF_PAPER_TEXT``, else
``../shared/paper/`` beside the repository, where CI has it) and returns None when it is
missing; callers decide what to do then (the tests skip and say so).

Which paper: the one of :func:`paper_repro.paper.current` (this paper unless inside
:func:`paper_repro.paper.using`), or the ``paper`` given.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from paper_repro.outline import titles
from paper_repro.paper import PAPER, Paper, current

__all__ = [
    "QUOTES_FILE",
    "NotCheckable",
    "QuoteTable",
    "find_paper_text",
    "missing_quotes",
    "normalise",
    "paper_text",
    "quote_table",
]

#: This paper's quote table, shipped with the package (:attr:`paper_repro.paper.Paper.quotes_path`).
QUOTES_FILE = PAPER.quotes_path


def normalise(text: str) -> str:
    """Collapse every run of whitespace to one space and strip the ends (nothing else).

    The only liberty a verbatim comparison takes (shared with :mod:`paper_repro.data`'s
    excerpts, as ``normalise_whitespace``).

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    return re.sub(r"\s+", " ", text).strip()


def find_paper_text(paper: Paper | None = None) -> Path | None:
    """Locate the paper's text file.

    Parameters
    ----------
    paper : Paper, optional
        Default :func:`paper_repro.paper.current`.

    Returns
    -------
    pathlib.Path or None
        :meth:`paper_repro.paper.Paper.find_text`: the text's path when the paper's variable
        (``$LAGPROOF_PAPER_TEXT``) is set (even if it does not exist, so that a wrong setting
        is reported rather than silently replaced) or when the default file exists; else None.
    """
    return (paper or current()).find_text()


def paper_text(paper: Paper | None = None) -> str | None:
    """The paper's full text, or None when it is not available on this machine.

    Parameters
    ----------
    paper : Paper, optional
        Default :func:`paper_repro.paper.current`.

    Returns
    -------
    str or None
        The text of the file found by :func:`find_paper_text`.

    Raises
    ------
    FileNotFoundError
        If ``$LAGPROOF_PAPER_TEXT`` names a file that does not exist.
    """
    paper = paper or current()
    if paper.find_text() is None:
        return None
    return paper.read_text()


def _as_tuple(quote: Any, where: str) -> tuple[str, ...]:
    if isinstance(quote, str):
        quote = [quote]
    if not isinstance(quote, list) or not quote or not all(isinstance(q, str) for q in quote):
        raise ValueError(f"{where}: quote must be a non-empty string or list of strings")
    if any(not q.strip() for q in quote):
        raise ValueError(f"{where}: empty quote")
    return tuple(quote)


@dataclass(frozen=True)
class NotCheckable:
    """A sentence of the paper judged not checkable, with the reason.

    Parameters
    ----------
    section : str
        Key of the paper section (see :attr:`QuoteTable.sections`).
    quote : tuple of str
        The sentence, verbatim.
    reason : str
        Why nothing can be computed to decide it.
    """

    section: str
    quote: tuple[str, ...]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON form.

        Returns
        -------
        dict
            ``section``, ``quote`` (a string or a list of strings) and ``reason``.
        """
        q: Any = self.quote[0] if len(self.quote) == 1 else list(self.quote)
        return {"section": self.section, "quote": q, "reason": self.reason}


@dataclass(frozen=True)
class QuoteTable:
    """The parsed ``quotes.toml``.

    Parameters
    ----------
    sections : dict
        Section key → title, in the paper's order.
    claims : dict
        Claim id → ``(section, quote)``.
    meta : dict
        Claim id → extra fields given in the table (``depends_on``, ``quantitative``, and
        ``kind`` for the ids listed under ``choices`` / ``observations``).
    summaries : dict
        Summary id → ``section``, ``quote``, ``statement``, ``depends_on``: sentences (the
        abstract's, the conclusion's) that restate results decided by other claims; the ledger
        gives each the status of its weakest part.
    not_checkable : tuple of NotCheckable
        Sentences judged not checkable.
    """

    sections: dict[str, str]
    claims: dict[str, tuple[str, tuple[str, ...]]]
    not_checkable: tuple[NotCheckable, ...]
    meta: dict[str, dict[str, Any]] = field(default_factory=dict)
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)

    def section_rank(self, key: str) -> int:
        """Position of a section in the paper.

        Parameters
        ----------
        key : str
            A section key.

        Returns
        -------
        int
            0 for the first section of the paper.

        Raises
        ------
        ValueError
            If the key is not a section of the table.
        """
        try:
            return list(self.sections).index(key)
        except ValueError:
            raise ValueError(f"unknown section {key!r}; have {list(self.sections)}") from None


def parse_quote_table(
    data: dict[str, Any], sections: Mapping[str, str] | None = None
) -> QuoteTable:
    """Validate the content of a quote table.

    Parameters
    ----------
    data : dict
        As read from ``quotes.toml``.
    sections : mapping, optional
        Section key → title in the paper's order; defaults to the current paper's outline
        (:func:`paper_repro.outline.titles`), the one place the outline is kept.

    Returns
    -------
    QuoteTable
        The validated table.

    Raises
    ------
    ValueError
        On unknown keys, unknown sections or empty quotes, naming the entry.
    """
    if "sections" in data:
        raise ValueError(
            "quotes.toml: [sections] is not read here; the paper's outline is kept once, in "
            "paper_repro/outline.toml"
        )
    unknown = set(data) - {
        "claims",
        "not_checkable",
        "choices",
        "observations",
        "summaries",
    }
    if unknown:
        raise ValueError(f"quotes.toml: unknown top-level keys {sorted(unknown)}")
    sections = dict(titles() if sections is None else sections)
    if not sections:
        raise ValueError("quotes.toml: the outline has no sections")
    claims: dict[str, tuple[str, tuple[str, ...]]] = {}
    meta: dict[str, dict[str, Any]] = {}
    for cid, entry in data.get("claims", {}).items():
        where = f"quotes.toml [claims.{cid}]"
        bad = set(entry) - {"section", "quote", "depends_on", "quantitative"}
        if bad:
            raise ValueError(f"{where}: unknown keys {sorted(bad)}")
        section = entry.get("section")
        if section not in sections:
            raise ValueError(f"{where}: unknown section {section!r}")
        claims[cid] = (section, _as_tuple(entry.get("quote"), where))
        extra: dict[str, Any] = {}
        if "depends_on" in entry:
            deps = entry["depends_on"]
            if not isinstance(deps, list) or not all(isinstance(d, str) for d in deps):
                raise ValueError(f"{where}: depends_on must be a list of claim ids")
            extra["depends_on"] = tuple(deps)
        if "quantitative" in entry:
            if not isinstance(entry["quantitative"], bool):
                raise ValueError(f"{where}: quantitative must be true or false")
            extra["quantitative"] = entry["quantitative"]
        if extra:
            meta[cid] = extra
    nc = []
    for i, entry in enumerate(data.get("not_checkable", [])):
        where = f"quotes.toml [[not_checkable]] #{i + 1}"
        bad = set(entry) - {"section", "quote", "reason"}
        if bad:
            raise ValueError(f"{where}: unknown keys {sorted(bad)}")
        if entry.get("section") not in sections:
            raise ValueError(f"{where}: unknown section {entry.get('section')!r}")
        reason = entry.get("reason", "")
        if not isinstance(reason, str) or not reason.strip():
            raise ValueError(f"{where}: a reason is required")
        nc.append(NotCheckable(entry["section"], _as_tuple(entry.get("quote"), where), reason))
    summaries: dict[str, dict[str, Any]] = {}
    for sid, entry in data.get("summaries", {}).items():
        where = f"quotes.toml [summaries.{sid}]"
        bad = set(entry) ^ {"section", "quote", "statement", "depends_on"}
        if bad:
            raise ValueError(f"{where}: needs exactly section, quote, statement, depends_on")
        if entry["section"] not in sections:
            raise ValueError(f"{where}: unknown section {entry['section']!r}")
        deps = entry["depends_on"]
        if not isinstance(deps, list) or not deps or not all(isinstance(d, str) for d in deps):
            raise ValueError(f"{where}: depends_on must be a non-empty list of claim ids")
        if sid in claims:
            raise ValueError(f"{where}: {sid!r} is also a quoted claim")
        summaries[sid] = {
            "section": entry["section"],
            "quote": _as_tuple(entry["quote"], where),
            "statement": str(entry["statement"]),
            "depends_on": tuple(deps),
        }
    for kind in ("choices", "observations"):
        ids = data.get(kind, [])
        if not isinstance(ids, list) or not all(isinstance(i, str) for i in ids):
            raise ValueError(f"quotes.toml: {kind} must be a list of ids")
        for cid in ids:
            if cid in claims:
                raise ValueError(f"quotes.toml: {cid!r} is both a quoted claim and in {kind}")
            meta[cid] = {"kind": kind[:-1]}
    return QuoteTable(
        sections=sections,
        claims=claims,
        not_checkable=tuple(nc),
        meta=meta,
        summaries=summaries,
    )


@lru_cache(maxsize=8)
def _quote_table_of(quotes: Path, sections: tuple[tuple[str, str], ...]) -> QuoteTable:
    with quotes.open("rb") as fh:
        return parse_quote_table(tomllib.load(fh), sections=dict(sections))


def quote_table(paper: Paper | None = None) -> QuoteTable:
    """A paper's quote table (for this paper ``paper_repro/quotes.toml``), parsed once.

    Parameters
    ----------
    paper : Paper, optional
        Default :func:`paper_repro.paper.current`.

    Returns
    -------
    QuoteTable
        Sections (from the paper's outline), claim quotes and the not-checkable sentences.
    """
    paper = paper or current()
    sections = tuple(titles(paper).items())
    return _quote_table_of(paper.quotes_path, sections)


def missing_quotes(quotes: dict[str, tuple[str, ...]], text: str) -> list[tuple[str, str]]:
    """The quotes that do not occur verbatim (white space aside) in ``text``.

    Parameters
    ----------
    quotes : dict
        Label → quote strings.
    text : str
        The paper's text.

    Returns
    -------
    list of (str, str)
        ``(label, quote)`` for every quote string not found.
    """
    haystack = normalise(text)
    return [(label, q) for label, qs in quotes.items() for q in qs if normalise(q) not in haystack]
