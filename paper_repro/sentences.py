r"""A sentence map of the paper: every sentence outside the references in exactly one class.

The paper's text up to (not including) the ``References`` heading is cut into *units* —
sentences, headings, figure captions and display equations — that, with the white space
between them, tile the text exactly.  Each unit then gets exactly one class:

``judged``
    a claim or summary quote of :func:`paper_repro.quotes.quote_table` overlaps the unit (the
    unit links to those claim ids);
``not_checkable``
    a ``[[not_checkable]]`` quote overlaps it (the unit carries the reason);
``narrative``
    the unit asserts nothing about this paper's results — a heading, a citation of other work,
    a definition, … (one of :data:`NARRATIVE_CLASSES`, named in ``sentence_classes.toml``);
``pending``
    the unit asserts something checkable about this paper's laws, theorems, examples or
    figures that no claim judges yet (``sentence_classes.toml`` says what would test it).

The splitting rules (:func:`split_units`)
-----------------------------------------
1. The text is read in *paragraphs* (runs of non-blank lines).  Four kinds of paragraph are
   units of their own: the first paragraph (the title), a numbered heading (``3.1 Adaptive
   …``: a number, a space, an upper-case letter, no final ``.``), a figure caption (a
   paragraph starting ``Fig. N``), and a display equation (a paragraph that starts and ends
   with ``$$``).  The word ``Abstract`` opening a paragraph is a heading unit of its own.
   A paragraph opening a labelled statement (``Property N``, ``Theorem N``, ``Remark N``,
   ``Example N``, ``Proof``) starts a new unit.
2. Everything else is *flow*: consecutive ordinary paragraphs joined (a page break in the
   middle of a sentence does not end it).  Flow is cut after a sentence end — ``.``, ``?`` or
   ``!`` followed by white space and an upper-case letter, an opening bracket (``(``, ``[``),
   a backslash or a ``$`` — except inside math (``$…$``, ``$$…$$``, ``\[…\]``,
   ``\begin{…}…\end{…}``) and after an abbreviation (:data:`ABBREVIATIONS`, or an initial: a
   lone upper-case letter).  Inline math that itself ends with ``.`` (``$x^2.$``) ends a
   sentence before any letter.
3. A special paragraph in the middle of a sentence (a caption the typesetter placed there)
   splits that sentence into two units: units are contiguous spans of the text.

The sections (:func:`section_of_units`)
---------------------------------------
A unit belongs to the section of the last heading at or before it: the title and
``Abstract`` open ``abstract``; a numbered heading ``N`` or ``N.M`` opens ``sectN`` /
``sectN.M``; inside a section ``sectN`` whose outline has example parts (keys
``sectN.exK``; here ``sect4``) a unit starting ``Example K`` opens ``sectN.exK``.  Every key
must be a section of the paper's outline (the quote table's sections).

Which paper
-----------
The paper of :func:`paper_repro.paper.current` (this paper unless inside
:func:`paper_repro.paper.using`): its text, quote table, ``sentence_classes.toml`` and
``overlap_splits.toml`` (:class:`paper_repro.paper.Paper`).

Locating quotes
---------------
A quote is searched white-space-insensitively (both sides normalised by
:func:`paper_repro.quotes.normalise`) in the pre-References text and each occurrence mapped
back to original offsets.  When a quote occurs several times, the occurrences in units of
the quote's own section are used if there are any, else all of them (so the abstract's
``ciently eliminate the chattering`` is not also found inside the introduction's
``efficiently eliminate the chattering``).
"""

from __future__ import annotations

import functools
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from paper_repro.paper import PAPER, Paper, current
from paper_repro.quotes import QuoteTable, normalise, paper_text, quote_table

__all__ = [
    "ABBREVIATIONS",
    "CLASSES_FILE",
    "KINDS",
    "NARRATIVE_CLASSES",
    "ClassEntry",
    "MappedSentence",
    "Sentence",
    "SentenceMap",
    "SentenceMapError",
    "classify",
    "load_classes",
    "parse_classes",
    "pre_references",
    "section_of_units",
    "sentence_map",
    "sentence_map_summary",
    "split_units",
]

#: The data file naming the class of every unit no quote of ``quotes.toml`` covers (this
#: paper's; :attr:`paper_repro.paper.Paper.classes_path`).
CLASSES_FILE = PAPER.classes_path

#: The four kinds of unit, in the order the counts list them.
KINDS = ("judged", "not_checkable", "narrative", "pending")

#: The classes a narrative unit may have.
NARRATIVE_CLASSES = (
    "title",  # the paper's title
    "heading",  # a section heading
    "keywords",  # the keyword list
    "citation",  # what other works did or found (a statement about the literature)
    "motivation",  # why the problem matters; general remarks on the field
    "outline",  # what the paper or a section is about to do
    "definition",  # introduces a symbol, a variable, a function, a model or a law
    "notation",  # fixes the meaning of a notation
    "assumption",  # states what is assumed (a hypothesis, not a result)
    "setup",  # an example's chosen values, initial conditions, or what a figure shows
    "transition",  # a lead-in to an equation or a step ("Thus", "Consider ... as")
    "equation-display",  # a display equation that defines or restates, asserting nothing
    "figure-caption",  # a caption that only says what is plotted
)

#: Words ending in ``.`` after which a sentence does not end.
ABBREVIATIONS = (
    "Fig.",
    "Figs.",
    "Eq.",
    "Eqs.",
    "et al.",
    "al.",
    "i.e.",
    "e.g.",
    "Ref.",
    "Refs.",
    "Sect.",
    "Sects.",
    "No.",
    "vs.",
    "cf.",
    "resp.",
)

_REFERENCES = re.compile(r"^[ \t]*References[ \t]*$", re.MULTILINE)
_HEADING = re.compile(r"(\d+(?:\.\d+)?)\s+[A-Z][^\n]*")
_CAPTION = re.compile(r"Figs?\.\s*\d+\s")
_EXAMPLE = re.compile(r"Example\s+(\d+)\b")
_LABELLED = re.compile(r"(?:Property|Theorem|Remark|Example|Lemma|Corollary)\s+\d+\s|Proof\s")
_NEXT_START = re.compile(r"\s+[A-Z(\[\\$]")
_MATH = re.compile(
    r"\$\$.*?\$\$|\$[^$]*\$|\\\[.*?\\\]|\\begin\{([^}]*)\}.*?\\end\{\1\}",
    re.DOTALL,
)


class SentenceMapError(ValueError):
    """The sentence map is inconsistent: a unit without a class, a stale or unused entry."""


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Sentence:
    """One unit of the paper's text.

    Parameters
    ----------
    index : int
        Position among the units, from 0.
    section : str
        Key of the section of ``quotes.toml`` it is in ("" before sections are assigned).
    start, end : int
        Offsets into the original text: ``text == paper[start:end]``.
    text : str
        The unit, verbatim; no leading or trailing white space.
    """

    index: int
    section: str
    start: int
    end: int
    text: str

    def __post_init__(self) -> None:
        if self.index < 0:
            raise ValueError(f"Sentence index {self.index} is negative")
        if not 0 <= self.start < self.end:
            raise ValueError(f"Sentence {self.index}: bad span [{self.start}, {self.end})")
        if len(self.text) != self.end - self.start:
            raise ValueError(f"Sentence {self.index}: text length does not match its span")
        if not self.text.strip() or self.text != self.text.strip():
            raise ValueError(f"Sentence {self.index}: text is empty or has outer white space")

    @property
    def label(self) -> str:
        """``section: first 60 characters`` — how errors name the unit."""
        head = normalise(self.text)
        return f"[{self.section or '?'}] {head[:60]!r}"


@functools.lru_cache(maxsize=4096)
def _normalised(text: str) -> str:
    """:func:`normalise`, memoised: every entry is matched against every unit."""
    return normalise(text)


@dataclass(frozen=True)
class ClassEntry:
    """An entry of ``sentence_classes.toml``: the class of the unit starting with ``prefix``.

    Parameters
    ----------
    prefix : str
        Verbatim start of the unit's text (white space aside): at least 25 characters, or the
        whole unit.
    cls : str
        ``"pending"`` or one of :data:`NARRATIVE_CLASSES`.
    test : str
        For ``pending``: one line on what would test the sentence; empty otherwise.
    section : str
        Optional section key, to tell apart units that start alike.
    """

    prefix: str
    cls: str
    test: str = ""
    section: str = ""

    def __post_init__(self) -> None:
        where = f"sentence_classes.toml entry {normalise(self.prefix)[:60]!r}"
        if not self.prefix.strip():
            raise ValueError(f"{where}: empty prefix")
        if self.cls != "pending" and self.cls not in NARRATIVE_CLASSES:
            raise ValueError(
                f"{where}: class {self.cls!r} is neither 'pending' nor one of {NARRATIVE_CLASSES}"
            )
        if self.cls == "pending" and not self.test.strip():
            raise ValueError(f"{where}: a pending sentence needs `test` (what would decide it)")
        if self.cls != "pending" and self.test:
            raise ValueError(f"{where}: `test` is only for pending sentences")
        if "\n" in self.test:
            raise ValueError(f"{where}: `test` must be one line")

    def matches(self, unit: Sentence) -> bool:
        """Whether this entry names ``unit``.

        Parameters
        ----------
        unit : Sentence
            A unit of the text.

        Returns
        -------
        bool
            The unit starts with the prefix (white space aside) — and the prefix is at least
            25 characters or the whole unit — and, if the entry has a section, it is the
            unit's.
        """
        if self.section and self.section != unit.section:
            return False
        p, t = _normalised(self.prefix), _normalised(unit.text)
        return t == p or (len(p) >= 25 and t.startswith(p))


@dataclass(frozen=True)
class MappedSentence:
    """A unit with its class.

    Parameters
    ----------
    sentence : Sentence
        The unit.
    kind : str
        One of :data:`KINDS`.
    cls : str
        The narrative class (one of :data:`NARRATIVE_CLASSES`) for ``narrative``; else equal
        to ``kind``.
    claims : tuple of str
        For ``judged``: the ids (claims and summaries) whose quotes overlap it, sorted.
    reason : str
        For ``not_checkable``: the reason(s); for ``judged`` the reasons of not-checkable
        quotes that overlap it as well ("" if none).
    test : str
        For ``pending``: what would test it.
    """

    sentence: Sentence
    kind: str
    cls: str
    claims: tuple[str, ...] = ()
    reason: str = ""
    test: str = ""

    def __post_init__(self) -> None:
        lab = self.sentence.label
        if self.kind not in KINDS:
            raise ValueError(f"{lab}: unknown kind {self.kind!r}")
        if self.kind == "narrative":
            if self.cls not in NARRATIVE_CLASSES:
                raise ValueError(f"{lab}: unknown narrative class {self.cls!r}")
        elif self.cls != self.kind:
            raise ValueError(f"{lab}: class {self.cls!r} must equal kind {self.kind!r}")
        if (self.kind == "judged") != bool(self.claims):
            raise ValueError(f"{lab}: claim ids are given exactly for judged units")
        if tuple(sorted(set(self.claims))) != self.claims:
            raise ValueError(f"{lab}: claim ids must be sorted and distinct")
        if self.kind == "not_checkable" and not self.reason:
            raise ValueError(f"{lab}: a not-checkable unit needs its reason")
        if (self.kind == "pending") != bool(self.test):
            raise ValueError(f"{lab}: a test note is given exactly for pending units")

    def to_dict(self) -> dict[str, Any]:
        """JSON form.

        Returns
        -------
        dict
            ``index``, ``section``, ``start``, ``end``, ``text``, ``kind``, ``class`` and,
            when present, ``claims``, ``reason``, ``test``.
        """
        s = self.sentence
        out: dict[str, Any] = {
            "index": s.index,
            "section": s.section,
            "start": s.start,
            "end": s.end,
            "text": s.text,
            "kind": self.kind,
            "class": self.cls,
        }
        if self.claims:
            out["claims"] = list(self.claims)
        if self.reason:
            out["reason"] = self.reason
        if self.test:
            out["test"] = self.test
        return out


@dataclass(frozen=True)
class SentenceMap:
    """Every unit of the pre-References text with its class.

    Parameters
    ----------
    units : tuple of MappedSentence
        In text order; ``units[i].sentence.index == i``.
    end : int
        Length of the pre-References text (offset of the ``References`` line).
    sections : tuple of (str, str)
        ``(key, title)`` of the quote table's sections, in the paper's order.
    paragraphs : frozenset of int
        Indices of the units that start a paragraph (a blank line before them).
    """

    units: tuple[MappedSentence, ...]
    end: int
    sections: tuple[tuple[str, str], ...] = field(default=())
    paragraphs: frozenset[int] = field(default=frozenset())

    def __post_init__(self) -> None:
        prev = 0
        for i, u in enumerate(self.units):
            if u.sentence.index != i:
                raise ValueError(f"unit {i} has index {u.sentence.index}")
            if u.sentence.start < prev:
                raise ValueError(f"unit {i} overlaps the one before it")
            prev = u.sentence.end
        if prev > self.end:
            raise ValueError("the last unit runs past the end of the pre-References text")

    def counts(self) -> dict[str, Any]:
        """How many units of each kind.

        Returns
        -------
        dict
            ``judged``, ``not_checkable``, ``pending`` and ``total`` (ints) and ``narrative``
            (class → count, every class of :data:`NARRATIVE_CLASSES` listed, in that order).
        """
        narrative = {c: 0 for c in NARRATIVE_CLASSES}
        out: dict[str, Any] = {"judged": 0, "not_checkable": 0, "narrative": narrative}
        out["pending"] = 0
        for u in self.units:
            if u.kind == "narrative":
                narrative[u.cls] += 1
            else:
                out[u.kind] += 1
        out["total"] = len(self.units)
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON form (deterministic: text order, fixed keys).

        Returns
        -------
        dict
            ``counts`` and ``units`` (each :meth:`MappedSentence.to_dict`).
        """
        return {"counts": self.counts(), "units": [u.to_dict() for u in self.units]}


# --------------------------------------------------------------------------- splitting


def pre_references(text: str) -> str:
    """The text before the ``References`` heading.

    Parameters
    ----------
    text : str
        The paper's full text.

    Returns
    -------
    str
        ``text`` up to the start of the first line reading ``References`` (the whole text if
        there is none).
    """
    m = _REFERENCES.search(text)
    return text[: m.start()] if m else text


def _paragraphs(text: str) -> list[tuple[int, int]]:
    """Spans of the paragraphs (maximal runs of non-blank lines), stripped."""
    spans = []
    pos = 0
    for m in re.finditer(r"\n[ \t]*\n|\Z", text):
        chunk = text[pos : m.start()]
        if chunk.strip():
            lead = len(chunk) - len(chunk.lstrip())
            spans.append((pos + lead, pos + len(chunk.rstrip())))
        pos = m.end()
        if m.start() == len(text):
            break
    return spans


def _is_display(p: str) -> bool:
    return len(p) >= 4 and p.startswith("$$") and p.endswith("$$")


def _is_heading(p: str, first: bool) -> bool:
    if "\n" in p or p.endswith((".", ",", ";", ":")):
        return False
    return first or bool(_HEADING.fullmatch(p)) or p == "Abstract"


def _math_spans(text: str) -> list[tuple[int, int]]:
    return [(m.start(), m.end()) for m in _MATH.finditer(text)]


def _abbreviation_before(text: str, dot: int) -> bool:
    """Whether the ``.`` at ``dot`` ends an abbreviation or an initial."""
    head = text[: dot + 1]
    for abbr in ABBREVIATIONS:
        if head.endswith(abbr):
            before = head[: -len(abbr)]
            if not before or not before[-1].isalpha():
                return True
    # an initial: one upper-case letter, not preceded by a letter ("J. Smith", "M.W.")
    return bool(re.search(r"(?:^|[^A-Za-z])[A-Z]\.$", head))


def _flow_cuts(text: str, start: int, end: int) -> list[tuple[int, int]]:
    """Split ``text[start:end]`` (flow) into sentence spans (stripped)."""
    seg = text[start:end]
    math = _math_spans(seg)
    cuts: list[int] = []
    mi = 0
    i = 0
    while i < len(seg):
        while mi < len(math) and math[mi][1] <= i:
            mi += 1
        if mi < len(math) and math[mi][0] <= i < math[mi][1]:
            ms, me = math[mi]
            body = seg[ms:me].strip("$")
            # inline math ending with a full stop ends a sentence before any letter
            if body.rstrip().endswith(".") and re.match(r"\s+[A-Za-z(\[\\$]", seg[me:]):
                cuts.append(me)
            i = me
            continue
        ch = seg[i]
        ends = ch in ".?!" and _NEXT_START.match(seg, i + 1) is not None
        if ends and not (ch == "." and _abbreviation_before(seg, i)):
            cuts.append(i + 1)
        i += 1
    spans = []
    pos = 0
    for c in [*cuts, len(seg)]:
        piece = seg[pos:c]
        if piece.strip():
            lead = len(piece) - len(piece.lstrip())
            spans.append((start + pos + lead, start + pos + len(piece.rstrip())))
        pos = c
    return spans


def split_units(text: str) -> list[tuple[int, int]]:
    """Cut the pre-References text into units (see the module docstring for the rules).

    Parameters
    ----------
    text : str
        The text to split (normally :func:`pre_references` of the paper).

    Returns
    -------
    list of (int, int)
        ``(start, end)`` offsets of the units in order; the gaps between them (and before
        the first, after the last) are white space only.
    """
    out: list[tuple[int, int]] = []
    flow: tuple[int, int] | None = None

    def flush() -> None:
        nonlocal flow
        if flow is not None:
            out.extend(_flow_cuts(text, *flow))
            flow = None

    for k, (s, e) in enumerate(_paragraphs(text)):
        p = text[s:e]
        if _is_heading(p, first=k == 0) or _CAPTION.match(p) or _is_display(p):
            flush()
            out.append((s, e))
            continue
        if _LABELLED.match(p):
            flush()
        if k > 0 and flow is None and re.match(r"Abstract\s", p):
            out.append((s, s + len("Abstract")))
            s = s + len("Abstract")
            s += len(text[s:e]) - len(text[s:e].lstrip())
        flow = (flow[0], e) if flow is not None else (s, e)
    flush()
    return out


def section_of_units(
    text: str, spans: list[tuple[int, int]], sections: dict[str, str] | None = None
) -> list[str]:
    """The section key of every unit (see the module docstring for the rule).

    Parameters
    ----------
    text : str
        The text the spans index.
    spans : list of (int, int)
        The units, from :func:`split_units`.
    sections : dict, optional
        The known section keys (``QuoteTable.sections``); when given, every key produced
        must be one of them.

    Returns
    -------
    list of str
        One key per unit.

    Raises
    ------
    SentenceMapError
        If a heading maps to a key that is not a known section.
    """
    current = "abstract"
    keys = []
    for s, e in spans:
        t = text[s:e]
        m = _HEADING.fullmatch(t) if "\n" not in t else None
        if m and not t.endswith("."):
            current = f"sect{m.group(1)}"
        elif t == "Abstract":
            current = "abstract"
        else:
            ex = _EXAMPLE.match(t)
            top = current.split(".", 1)[0]
            if ex and top.startswith("sect") and _has_examples(top, sections):
                current = f"{top}.ex{ex.group(1)}"
        if sections is not None and current not in sections:
            raise SentenceMapError(
                f"unit {normalise(t)[:60]!r} opens section {current!r}, which is not a "
                f"section of quotes.toml; add it to [sections] or fix the heading rule"
            )
        keys.append(current)
    return keys


def _has_examples(top: str, sections: Mapping[str, str] | None) -> bool:
    """Whether units of section ``top`` starting ``Example K`` open a part ``top.exK``.

    With known sections: when one of them is ``top.ex<something>``; without: always.
    """
    if sections is None:
        return True
    return any(k.startswith(f"{top}.ex") for k in sections)


# --------------------------------------------------------------------------- quotes


def _normalised_with_map(text: str) -> tuple[str, list[int]]:
    """``normalise(text)`` and, for each of its characters, the offset it came from."""
    chars: list[str] = []
    where: list[int] = []
    for m in re.finditer(r"\s+|\S+", text):
        if m.group()[0].isspace():
            if chars:
                chars.append(" ")
                where.append(m.start())
        else:
            chars.extend(m.group())
            where.extend(range(m.start(), m.end()))
    if chars and chars[-1] == " ":
        chars.pop()
        where.pop()
    return "".join(chars), where


def _occurrences(norm: str, where: list[int], quote: str) -> list[tuple[int, int]]:
    q = normalise(quote)
    found = []
    i = norm.find(q)
    while i >= 0 and q:
        found.append((where[i], where[i + len(q) - 1] + 1))
        i = norm.find(q, i + 1)
    return found


def _overlapping(units: list[Sentence], span: tuple[int, int]) -> list[int]:
    return [u.index for u in units if span[0] < u.end and span[1] > u.start]


def _quote_units(
    units: list[Sentence], norm: str, where: list[int], section: str, quotes: tuple[str, ...]
) -> set[int]:
    hit: set[int] = set()
    for q in quotes:
        occ = [_overlapping(units, span) for span in _occurrences(norm, where, q)]
        own = [o for o in occ if any(units[i].section == section for i in o)]
        for o in own or occ:
            hit.update(o)
    return hit


# --------------------------------------------------------------------------- classes


def parse_classes(data: dict[str, Any]) -> tuple[ClassEntry, ...]:
    """Validate the content of ``sentence_classes.toml``.

    Parameters
    ----------
    data : dict
        ``{"sentence": [{"prefix": ..., "class": ..., "test": ..., "section": ...}, ...]}``.

    Returns
    -------
    tuple of ClassEntry
        In file order.

    Raises
    ------
    ValueError
        On unknown keys, a missing prefix or class, an unknown class, a pending entry
        without a test; the message names the entry.
    """
    unknown = set(data) - {"sentence"}
    if unknown:
        raise ValueError(f"sentence_classes.toml: unknown top-level keys {sorted(unknown)}")
    out = []
    for i, entry in enumerate(data.get("sentence", [])):
        bad = set(entry) - {"prefix", "class", "test", "section"}
        if bad:
            raise ValueError(f"sentence_classes.toml [[sentence]] #{i + 1}: unknown {sorted(bad)}")
        if not isinstance(entry.get("prefix"), str) or not isinstance(entry.get("class"), str):
            raise ValueError(f"sentence_classes.toml [[sentence]] #{i + 1}: prefix and class")
        out.append(
            ClassEntry(
                entry["prefix"],
                entry["class"],
                str(entry.get("test", "")),
                str(entry.get("section", "")),
            )
        )
    return tuple(out)


def load_classes(path: Path | None = None) -> tuple[ClassEntry, ...]:
    """Read ``sentence_classes.toml``.

    Parameters
    ----------
    path : Path, optional
        Default: the current paper's (:attr:`paper_repro.paper.Paper.classes_path`; this
        paper's is :data:`CLASSES_FILE`).

    Returns
    -------
    tuple of ClassEntry
        The validated entries.
    """
    with (path or current().classes_path).open("rb") as fh:
        return parse_classes(tomllib.load(fh))


def classify(
    units: list[Sentence], text: str, table: QuoteTable, entries: tuple[ClassEntry, ...]
) -> list[MappedSentence]:
    """Give every unit exactly one class.

    Parameters
    ----------
    units : list of Sentence
        The units, with their sections.
    text : str
        The text their offsets index.
    table : QuoteTable
        Claims, summaries and not-checkable sentences.
    entries : tuple of ClassEntry
        The narrative and pending classes.

    Returns
    -------
    list of MappedSentence
        One per unit, in order.

    Raises
    ------
    SentenceMapError
        Listing every problem: a unit with no class, a unit both quoted and listed (a stale
        entry), a unit listed twice, an entry that matches no unit or several; each names
        the unit or entry and the fix.
    """
    norm, where = _normalised_with_map(text)
    claims_of: dict[int, set[str]] = {}
    for cid, (section, quotes) in table.claims.items():
        for i in _quote_units(units, norm, where, section, quotes):
            claims_of.setdefault(i, set()).add(cid)
    for sid, entry in table.summaries.items():
        for i in _quote_units(units, norm, where, entry["section"], entry["quote"]):
            claims_of.setdefault(i, set()).add(sid)
    reasons_of: dict[int, list[str]] = {}
    for nc in table.not_checkable:
        for i in _quote_units(units, norm, where, nc.section, nc.quote):
            if nc.reason not in reasons_of.setdefault(i, []):
                reasons_of[i].append(nc.reason)

    errors: list[str] = []
    listed: dict[int, ClassEntry] = {}
    for entry in entries:
        hits = [u for u in units if entry.matches(u)]
        head = f"sentence_classes.toml entry {normalise(entry.prefix)[:60]!r}"
        if not hits:
            errors.append(
                f"{head} matches no unit: fix the prefix (verbatim, >= 25 characters or the "
                f"whole unit) or remove the entry"
            )
            continue
        if len(hits) > 1:
            names = ", ".join(u.label for u in hits)
            errors.append(f"{head} matches {len(hits)} units ({names}): lengthen the prefix")
            continue
        u = hits[0]
        if u.index in listed:
            errors.append(f"unit {u.label} is listed twice in sentence_classes.toml: keep one")
        elif u.index in claims_of or u.index in reasons_of:
            what = "judged" if u.index in claims_of else "not_checkable"
            errors.append(
                f"unit {u.label} is {what} (quotes.toml) and also listed in "
                f"sentence_classes.toml as {entry.cls!r}: remove the stale entry"
            )
        listed[u.index] = entry

    out: list[MappedSentence] = []
    for u in units:
        reason = " / ".join(reasons_of.get(u.index, []))
        if u.index in claims_of:
            ids = tuple(sorted(claims_of[u.index]))
            out.append(MappedSentence(u, "judged", "judged", ids, reason=reason))
        elif u.index in reasons_of:
            out.append(MappedSentence(u, "not_checkable", "not_checkable", reason=reason))
        elif u.index in listed:
            e = listed[u.index]
            kind = "pending" if e.cls == "pending" else "narrative"
            out.append(MappedSentence(u, kind, e.cls, test=e.test))
        else:
            errors.append(
                f"unit {u.label} has no class: quote it in a claim of quotes.toml, list it "
                f"under [[not_checkable]], or add it to sentence_classes.toml "
                f"(prefix = the unit's first >= 25 characters, class = 'pending' with a "
                f"test, or one of {NARRATIVE_CLASSES})"
            )
    if errors:
        raise SentenceMapError("sentence map:\n  " + "\n  ".join(errors))
    return out


def _units(text: str, table: QuoteTable | None) -> list[Sentence]:
    spans = split_units(text)
    keys = section_of_units(text, spans, table.sections if table is not None else None)
    return [
        Sentence(i, k, s, e, text[s:e])
        for i, ((s, e), k) in enumerate(zip(spans, keys, strict=True))
    ]


def sentence_map(
    table: QuoteTable | None = None,
    text: str | None = None,
    classes: tuple[ClassEntry, ...] | None = None,
) -> SentenceMap:
    """The sentence map of the paper.

    Parameters
    ----------
    table : QuoteTable, optional
        Default :func:`paper_repro.quotes.quote_table` (of the current paper).
    text : str, optional
        The paper's full text (cut at ``References`` here); default
        :func:`paper_repro.quotes.paper_text` (of the current paper).
    classes : tuple of ClassEntry, optional
        Default :func:`load_classes`.

    Returns
    -------
    SentenceMap
        Every unit with its class.

    Raises
    ------
    FileNotFoundError
        If no text is given and the paper's text is not available (the message says how to
        provide it).
    SentenceMapError
        If the map is inconsistent (see :func:`classify`).
    """
    table = table if table is not None else quote_table()
    if text is None:
        text = paper_text()
        if text is None:
            raise FileNotFoundError(f"the paper's text is not available: {_how_to(current())}")
    pre = pre_references(text)
    units = _units(pre, table)
    mapped = classify(units, pre, table, classes if classes is not None else load_classes())
    paragraphs = frozenset(
        u.index
        for u in units
        if u.index == 0 or re.search(r"\n[ \t]*\n", pre[units[u.index - 1].end : u.start])
    )
    return SentenceMap(
        tuple(mapped), len(pre), tuple(table.sections.items()), paragraphs=paragraphs
    )


def sentence_map_summary() -> dict[str, Any]:
    """The counts for the ledger (``claims.json``).

    Returns
    -------
    dict
        ``{"available": True, **SentenceMap.counts(), "pending_sentences": [...]}`` (each
        pending sentence as ``section``, ``text`` (normalised), ``test``), or
        ``{"available": False, "reason": ...}`` when the paper's text is missing.

    Raises
    ------
    SentenceMapError
        If the map is inconsistent.
    """
    try:
        smap = sentence_map()
    except FileNotFoundError as exc:
        return {"available": False, "reason": str(exc)}
    pending = [
        {"section": u.sentence.section, "text": normalise(u.sentence.text), "test": u.test}
        for u in smap.units
        if u.kind == "pending"
    ]
    return {"available": True, **smap.counts(), "pending_sentences": pending}


def _how_to(paper: Paper) -> str:
    """How to provide the text, in the short form the sentence map's messages use."""
    if paper.text_env:
        return f"set {paper.text_env} to its file"
    return f"place it at {paper.text_path()}"


# --------------------------------------------------------------------------- overlapping quotes

#: The file declaring which claims with overlapping quotes may differ in status, and why (this
#: paper's; :attr:`paper_repro.paper.Paper.splits_path`).
SPLITS_FILE = PAPER.splits_path

#: Rules under which claims whose quotes overlap may have different statuses.
SPLIT_RULES = {
    "criteria": "a condition shown to be no restriction is judged apart from the statement "
    "that it suffices: 'exists' and 'restricts' are separate claims (ledger rule 'criteria')",
    "printed-vs-corrected": "one claim judges what the printed form implies, the other the "
    "proven correction of the same words; the printed one is never better than the corrected",
    "qualifier": "one claim judges a qualifier inside the other's quote (e.g. the class of "
    "gains a theorem names), the other the sentence's main assertion; the qualifier's quote "
    "lies inside the other's",
    "different-parts": "the quotes only share connecting words: each claim judges a part of the "
    "sentence the other's quote does not contain (e.g. a theorem's hypotheses and its "
    "conclusion); neither quote contains the other",
}

#: Statuses from best to worst (as paper_repro.ledger.STATUSES; not imported: no cycle).
_ORDER = (
    "reproduced",
    "reproduced_with_correction",
    "partially_reproduced",
    "not_reproduced",
    "refuted",
    "not_checkable",
)


@dataclass(frozen=True)
class Split:
    """Two claims with overlapping quotes whose statuses may differ, under a stated rule.

    Parameters
    ----------
    claims : tuple of str
        The two claim ids.
    rule : str
        A key of :data:`SPLIT_RULES`.
    why : str
        One line: why the rule applies to these two.
    """

    claims: tuple[str, str]
    rule: str
    why: str

    def __post_init__(self) -> None:
        ids = tuple(self.claims)
        if len(ids) != 2 or len(set(ids)) != 2 or not all(isinstance(i, str) for i in ids):
            raise ValueError(f"split {ids!r}: claims must be two different ids")
        object.__setattr__(self, "claims", ids)
        if self.rule not in SPLIT_RULES:
            raise ValueError(f"split {ids!r}: rule {self.rule!r} not in {sorted(SPLIT_RULES)}")
        if not isinstance(self.why, str) or not self.why.strip() or "\n" in self.why:
            raise ValueError(f"split {ids!r}: `why` must be one non-empty line")


def _splits_name() -> str:
    """The file name the split messages cite (the current paper's)."""
    path = current().splits_path
    return path.name if path is not None else "overlap_splits.toml"


def load_splits(path: Path | None = None) -> tuple[Split, ...]:
    """Read the declared splits (``[[split]]`` tables: ``claims``, ``rule``, ``why``).

    Parameters
    ----------
    path : Path, optional
        Default: the current paper's (:attr:`paper_repro.paper.Paper.splits_path`; this
        paper's is :data:`SPLITS_FILE`).

    Returns
    -------
    tuple of Split
        Empty when no path is given and the paper declares no splits file.
    """
    path = path or current().splits_path
    if path is None:
        return ()
    with path.open("rb") as fh:
        data = tomllib.load(fh)
    unknown = set(data) - {"split"}
    if unknown:
        raise ValueError(f"{path.name}: unknown top-level keys {sorted(unknown)}")
    out = []
    for i, e in enumerate(data.get("split", [])):
        bad = set(e) - {"claims", "rule", "why"}
        if bad:
            raise ValueError(f"{path.name} [[split]] #{i + 1}: unknown keys {sorted(bad)}")
        out.append(Split(tuple(e.get("claims", ())), e.get("rule", ""), e.get("why", "")))
    return tuple(out)


def quote_spans(claims: list[Mapping[str, Any]], text: str | None = None) -> dict[str, list]:
    """Where each claim's quotes occur in the paper (offsets into the pre-References text).

    An occurrence inside the claim's own section is preferred (as for the sentence map).

    Parameters
    ----------
    claims : list of mapping
        Ledger entries (``id``, ``section``, ``quote``).
    text : str, optional
        The paper's text; default :func:`paper_repro.quotes.paper_text`.

    Returns
    -------
    dict
        Claim id → list of ``(start, end)``.

    Raises
    ------
    FileNotFoundError
        When the paper's text is missing.
    """
    if text is None:
        text = paper_text()
        if text is None:
            paper = current()
            how = f"set ${paper.text_env}" if paper.text_env else f"at {paper.text_path()}"
            raise FileNotFoundError(f"the paper's text is missing ({how})")
    body = pre_references(text)
    norm, where = _normalised_with_map(body)
    units = _units(body, quote_table())
    out: dict[str, list] = {}
    for c in claims:
        quotes = [c["quote"]] if isinstance(c["quote"], str) else list(c["quote"])
        spans = []
        for q in quotes:
            occ = _occurrences(norm, where, q)
            own = [
                o
                for o in occ
                if any(
                    u.section == c.get("section") for u in units if o[0] < u.end and o[1] > u.start
                )
            ]
            spans += own or occ
        out[str(c["id"])] = spans
    return out


def overlap_groups(spans: Mapping[str, list]) -> list[tuple[str, ...]]:
    """Claims whose quotes overlap in the text, as connected groups (size ≥ 2).

    Parameters
    ----------
    spans : mapping
        Claim id → list of ``(start, end)`` (:func:`quote_spans`).

    Returns
    -------
    list of tuple of str
        Each group in ledger order; groups ordered by their first member.
    """
    ids = list(spans)
    parent = {i: i for i in ids}

    def root(i: str) -> str:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a_i, a in enumerate(ids):
        for b in ids[a_i + 1 :]:
            if any(x[0] < y[1] and y[0] < x[1] for x in spans[a] for y in spans[b]):
                parent[root(a)] = root(b)
    groups: dict[str, list[str]] = {}
    for i in ids:
        groups.setdefault(root(i), []).append(i)
    return [tuple(g) for g in groups.values() if len(g) > 1]


def _contains(a: list, b: list) -> bool:
    """Whether some span of ``a`` lies inside one of ``b`` or the other way round."""
    return any(
        (x[0] <= y[0] and y[1] <= x[1]) or (y[0] <= x[0] and x[1] <= y[1]) for x in a for y in b
    )


def overlap_summary(
    claims: list[Mapping[str, Any]],
    splits: tuple[Split, ...] | None = None,
    text: str | None = None,
) -> dict[str, Any]:
    """Overlapping-quote groups with their statuses, each difference justified by a split.

    Rule (issue 17, item 4): claims whose quotes overlap form one group; their statuses are
    equal, or every pair that differs is declared in the paper's splits file
    (:data:`SPLITS_FILE` for this paper) under a rule of
    :data:`SPLIT_RULES` whose condition holds.

    Parameters
    ----------
    claims : list of mapping
        Ledger entries (``id``, ``section``, ``quote``, ``status``).
    splits : tuple of Split, optional
        Default :func:`load_splits`.
    text : str, optional
        The paper's text.

    Returns
    -------
    dict
        ``{"available": True, "groups": [{"claims", "statuses", "splits"}], "problems": [...]}``
        (``problems``: undeclared differences, violated rule conditions, splits naming
        claims that are not in one group), or ``{"available": False, "reason"}``.
    """
    try:
        spans = quote_spans(claims, text)
    except FileNotFoundError as exc:
        return {"available": False, "reason": str(exc)}
    splits = load_splits() if splits is None else splits
    status = {str(c["id"]): c["status"] for c in claims}
    declared = {frozenset(s.claims): s for s in splits}
    groups, problems, used = [], [], set()
    for g in overlap_groups(spans):
        rows = []
        for k, a in enumerate(g):
            for b in g[k + 1 :]:
                if status[a] == status[b]:
                    continue
                s = declared.get(frozenset((a, b)))
                if s is None:
                    problems.append(
                        f"{a} ({status[a]}) and {b} ({status[b]}) quote overlapping words: "
                        f"make their statuses agree or declare the split in {_splits_name()}"
                    )
                    continue
                used.add(frozenset((a, b)))
                if s.rule == "printed-vs-corrected":
                    fixed = [i for i in (a, b) if status[i] == "reproduced_with_correction"]
                    other = [i for i in (a, b) if i not in fixed]
                    if len(fixed) != 1 or _ORDER.index(status[other[0]]) < _ORDER.index(
                        "reproduced_with_correction"
                    ):
                        problems.append(
                            f"split {a}/{b} (printed-vs-corrected): needs one "
                            "reproduced_with_correction claim and a printed one no better"
                        )
                if s.rule == "qualifier" and not _contains(spans[a], spans[b]):
                    problems.append(
                        f"split {a}/{b} (qualifier): neither quote lies inside the other"
                    )
                if s.rule == "different-parts" and _contains(spans[a], spans[b]):
                    problems.append(
                        f"split {a}/{b} (different-parts): one quote contains the other, so "
                        "they judge the same words"
                    )
                rows.append({"claims": [a, b], "rule": s.rule, "why": s.why})
        groups.append({"claims": list(g), "statuses": [status[i] for i in g], "splits": rows})
    for key, s in declared.items():
        if key not in used:
            problems.append(
                f"split {'/'.join(s.claims)} in {_splits_name()} justifies no difference "
                "(statuses agree, or the quotes do not overlap): remove it"
            )
    return {"available": True, "groups": groups, "problems": problems}
