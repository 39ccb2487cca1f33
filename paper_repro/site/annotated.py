"""The annotated paper: the paper's text, sentence by sentence, marked with its class or verdict.

:func:`render_annotated_paper` turns a :class:`paper_repro.sentences.SentenceMap` and the
ledger (``figures/claims.json``) into the body of the site page ``paper.html``: every unit of
the pre-References text in order, each in one ``<span class="sent <kind> ...">``; a judged unit
shows the worst status among its claims and links each to ``ledger.html#claim-<id>``, a
not-checkable one gives the reason, a pending one what would test it, a narrative one its
class.  A legend gives the counts.  The text is HTML-escaped and its LaTeX kept as printed
(the site typesets it with MathJax).  The output depends only on its inputs (and, for
:func:`render_unavailable`, on how the current paper's text is provided:
:class:`paper_repro.paper.Paper`).
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from typing import Any

from paper_repro.ledger import STATUSES
from paper_repro.paper import current
from paper_repro.sentences import NARRATIVE_CLASSES, MappedSentence, SentenceMap
from paper_repro.site.tex import tex_html

__all__ = ["render_annotated_paper", "render_unavailable", "worst_status"]

_KIND_LABELS = {
    "judged": "judged by a claim",
    "not_checkable": "not checkable",
    "pending": "pending: checkable, not yet judged",
    "narrative": "narrative",
}


def worst_status(statuses: list[str]) -> str:
    """The worst of some ledger statuses.

    Parameters
    ----------
    statuses : list of str
        Statuses of :data:`paper_repro.ledger.STATUSES` (unknown ones are ignored).

    Returns
    -------
    str
        The latest in ``STATUSES`` other than ``not_checkable``; ``not_checkable`` if that is
        all there is; ``"unknown"`` if no status is known.
    """
    known = [s for s in statuses if s in STATUSES]
    decided = [s for s in known if s != "not_checkable"]
    if decided:
        return max(decided, key=STATUSES.index)
    return "not_checkable" if known else "unknown"


def _attr(text: str) -> str:
    return html.escape(text, quote=True)


def _unit_html(u: MappedSentence, status_of: Mapping[str, str]) -> str:
    s = u.sentence
    classes = ["sent", u.kind]
    attrs = [f'id="s-{s.index}"', f'data-index="{s.index}"', f'data-kind="{u.kind}"']
    after = ""
    if u.kind == "judged":
        statuses = [status_of.get(c, "unknown") for c in u.claims]
        worst = worst_status(statuses)
        classes.append(f"verdict-{worst}")
        attrs.append(f'data-status="{worst}"')
        title = "judged by " + ", ".join(
            f"{c} ({st})" for c, st in zip(u.claims, statuses, strict=True)
        )
        if u.reason:
            title += "; partly not checkable: " + u.reason
        links = ", ".join(
            f'<a href="ledger.html#claim-{_attr(c)}">{html.escape(c)}</a>' for c in u.claims
        )
        after = f'<sup class="sent-claims">[{links}]</sup>'
    elif u.kind == "not_checkable":
        title = "not checkable: " + u.reason
    elif u.kind == "pending":
        title = "pending — what would test it: " + u.test
    else:
        classes.append(f"cls-{u.cls}")
        attrs.append(f'data-class="{u.cls}"')
        title = "narrative: " + u.cls
    attrs.insert(0, f'class="{" ".join(classes)}"')
    attrs.append(f'title="{_attr(title)}"')
    body = tex_html(s.text)  # every TeX fragment delimited for MathJax (site.tex)
    return f"<span {' '.join(attrs)}>{body}</span>{after}"


def _legend(smap: SentenceMap, worst: Mapping[str, int]) -> str:
    c = smap.counts()
    rows = [
        (
            "judged",
            c["judged"],
            "a claim or summary of the ledger quotes it; colour = worst status",
        ),
        ("not_checkable", c["not_checkable"], "nothing can be computed to decide it (reason)"),
        ("pending", c["pending"], "checkable, no claim judges it yet (the test that would)"),
    ]
    out = ['<table class="sentence-legend">', "<tr><th>class</th><th>units</th><th></th></tr>"]
    for kind, n, note in rows:
        out.append(
            f'<tr><td><span class="swatch {kind}">{_KIND_LABELS[kind]}</span></td>'
            f"<td>{n}</td><td>{note}</td></tr>"
        )
    for status in (*STATUSES, "unknown"):
        if worst.get(status):
            out.append(
                f'<tr class="sub"><td><span class="swatch judged verdict-{status}">judged: '
                f"{status.replace('_', ' ')}</span></td><td>{worst[status]}</td><td></td></tr>"
            )
    for cls in NARRATIVE_CLASSES:
        n = c["narrative"][cls]
        if n:
            out.append(
                f'<tr class="sub"><td><span class="swatch narrative cls-{cls}">narrative: '
                f"{cls}</span></td><td>{n}</td><td></td></tr>"
            )
    out.append(f"<tr><th>Total</th><td>{c['total']}</td><td></td></tr>")
    out.append("</table>")
    return "\n".join(out)


def render_annotated_paper(smap: SentenceMap, ledger: Mapping[str, Any]) -> str:
    """The body of ``paper.html``.

    Parameters
    ----------
    smap : SentenceMap
        The sentence map (:func:`paper_repro.sentences.sentence_map`).
    ledger : mapping
        The ledger (``{"claims": [{"id": ..., "status": ...}, ...], ...}``); a claim id the
        ledger lacks shows the status ``unknown``.

    Returns
    -------
    str
        HTML: a legend with the counts, then the text by section, paragraph by paragraph,
        every unit in one ``<span class="sent ...">`` in text order.
    """
    status_of = {c["id"]: c["status"] for c in ledger.get("claims", [])}
    titles = dict(smap.sections)
    worst: dict[str, int] = {}
    for u in smap.units:
        if u.kind == "judged":
            w = worst_status([status_of.get(c, "unknown") for c in u.claims])
            worst[w] = worst.get(w, 0) + 1
    parts = [
        '<p class="intro">The paper\'s text up to the references, cut into units (sentences, '
        "headings, captions, display equations). Every unit is in exactly one class; hover a "
        "unit for its claims, reason or pending test, follow a claim id to its ledger card.</p>",
        _legend(smap, worst),
    ]
    section = None
    para_open = False
    for u in smap.units:
        s = u.sentence
        if s.section != section:
            if para_open:
                parts.append("</p>")
                para_open = False
            if section is not None:
                parts.append("</section>")
            section = s.section
            title = html.escape(titles.get(section, section))
            parts.append(
                f'<section class="paper-section" id="paper-{_attr(section)}">'
                f'<h2 class="paper-section-key">{title}</h2>'
            )
        if not para_open or s.index in smap.paragraphs:
            if para_open:
                parts.append("</p>")
            parts.append('<p class="paper-par">')
            para_open = True
        parts.append(_unit_html(u, status_of))
    if para_open:
        parts.append("</p>")
    if section is not None:
        parts.append("</section>")
    return "\n".join(parts) + "\n"


def render_unavailable(reason: str) -> str:
    """The body of ``paper.html`` when the sentence map cannot be built.

    Parameters
    ----------
    reason : str
        Why (the paper's text is missing, or the map is inconsistent).

    Returns
    -------
    str
        HTML saying so and how to provide the current paper's text
        (:func:`paper_repro.paper.current`).
    """
    paper = current()
    if paper.text_env:
        how = (
            f"Set <code>{html.escape(paper.text_env)}</code> to the paper's text file (or place "
            f"it at <code>{html.escape(paper.text_folder())}</code> beside the repository)"
        )
    else:
        how = f"Place the paper's text file at <code>{html.escape(str(paper.text_path()))}</code>"
    return (
        '<p class="warn">The annotated paper is not available in this build: '
        f"{html.escape(reason)}</p>\n"
        "<p>The paper's text is not redistributed with the project. "
        f"{how} and rebuild the site with "
        "<code>python -m paper_repro site</code>.</p>\n"
    )
