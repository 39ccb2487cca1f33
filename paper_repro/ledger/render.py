"""The ledger rendered as Markdown: ``CLAIMS.md`` and the tables other pages share.

- :func:`ledger_markdown`: the whole of ``CLAIMS.md``: the status rules
  (:data:`~paper_repro.ledger.model.STATUS_RULES`), the counts, the decision margins, the
  corrections and choices the computations used, the sentence map, the claims section by
  section (with the sentences judged not checkable), the choices and observations listed
  apart, and the errata last;
- :func:`errata_rows`: the errata table's rows (``CLAIMS.md`` and the report site share them);
- :func:`provenance_table`: every correction and choice some claim's computation used, with
  the claims that did (also serialised in ``claims.json``).

The functions take the claims (and, for the sections, titles and sentences judged not
checkable, the paper's quote table from :mod:`paper_repro.ledger.paper`); they write no file
(:func:`paper_repro.ledger.store.write_ledger` does).  Links to evidence are relative to the
figures folder, where ``CLAIMS.md`` is written.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from lagproof import provenance as _pv
from paper_repro.ledger import paper as _paper
from paper_repro.ledger.model import (
    DECISION_REL_ERROR,
    STATUS_RULES,
    STATUSES,
    Claim,
    _jsonable,
)
from paper_repro.ledger.rules import decision_margins

__all__ = ["errata_rows", "ledger_markdown", "provenance_table"]


def _cell(value: Any, width: int = 60) -> str:
    if value is None:
        return ""
    text = value if isinstance(value, str) else json.dumps(_jsonable(value))
    text = text.replace("|", "\\|").replace("\n", " ")
    return text if len(text) <= width else text[: width - 1] + "…"


def _quote_cell(quote: Sequence[str], width: int = 220) -> str:
    return " … ".join(_cell(" ".join(q.split()), width) for q in quote)


def _evidence_cell(evidence: Sequence[str]) -> str:
    # Links relative to figures/CLAIMS.md: tests and notebooks live one folder up.
    links = []
    for e in evidence:
        path = e.split("::", 1)[0]
        links.append(f"[`{e}`](../{path})" if "/" in path else f"`{e}`")
    return "<br>".join(links)


def errata_rows(claims: Sequence[Claim | Mapping[str, Any]]) -> list[dict[str, str]]:
    """The rows of the errata table (``CLAIMS.md`` and the report site share them).

    Parameters
    ----------
    claims : sequence of Claim or mapping
        Claims, or their dictionaries as in ``claims.json``.

    Returns
    -------
    list of dict
        In ledger order, one row per claim of the paper (kind ``"claim"``) whose status is
        neither ``reproduced`` nor ``not_checkable``: ``id``, ``paper_ref``, ``status`` and
        ``correction`` (the claim's notes — residual and proven correction — or its statement
        when it has none).
    """
    rows = []
    for c in claims:
        d = c if isinstance(c, Mapping) else {k: getattr(c, k) for k in _ERRATA_FIELDS}
        if d["status"] in ("reproduced", "not_checkable") or d.get("kind", "claim") != "claim":
            continue
        rows.append(
            {
                "id": d["id"],
                "paper_ref": d["paper_ref"],
                "status": d["status"],
                "correction": d.get("notes") or d["statement"],
            }
        )
    return rows


_ERRATA_FIELDS = ("id", "paper_ref", "status", "notes", "statement", "kind")


def provenance_table(claims: Sequence[Claim]) -> dict[str, dict[str, Any]]:
    """Every correction and choice some claim's computation used, with the claims that did.

    Parameters
    ----------
    claims : sequence of Claim

    Returns
    -------
    dict
        Name → the object's JSON form (:mod:`lagproof.provenance`) plus ``used_by`` (claim
        ids, in ledger order), sorted by kind then name.
    """
    used: dict[str, list[str]] = {}
    for c in claims:
        for n in c.uses:
            used.setdefault(n, []).append(c.id)
    items = sorted(used, key=lambda n: (_pv.lookup(n).kind, n))
    return {n: {**_pv.lookup(n).to_dict(), "used_by": used[n]} for n in items}


def _provenance_markdown(claims: Sequence[Claim]) -> list[str]:
    table = provenance_table(claims)
    fixes = [v for v in table.values() if v["kind"] == "correction"]
    if not fixes:
        return []
    lines = [
        "## Corrections the computations used",
        "",
        "Recorded by the code that implements each correction when it runs",
        "(`lagproof.provenance`), never declared by a check; a claim whose computation used one",
        "is not `reproduced` (status rule *provenance*).",
        "",
        "| correction | printed | used instead | proven in | claims whose computation used it |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| `{v['name']}` | {_cell(v['printed'], 120)} | {_cell(v['used'], 120)} "
        f"| {v['proof']} | {', '.join(f'`{i}`' for i in v['used_by'])} |"
        for v in fixes
    ]
    return [*lines, ""]


def _choices_markdown(claims: Sequence[Claim]) -> list[str]:
    table = provenance_table(claims)
    chosen = [v for v in table.values() if v["kind"] == "choice"]
    if not chosen:
        return []
    flips: dict[str, list[str]] = {}
    for c in claims:
        for e in (c.sensitivity or {}).get("flips", []):
            flips.setdefault(e["choice"], []).append(f"`{c.id}` at {e['value']:g}: {e['status']}")
    lines = [
        "## The suite's own choices",
        "",
        "Values the paper does not give (thresholds, criteria, horizons, sampling), each a",
        "named `lagproof.provenance.Choice` with a default and the range a careful reader would",
        "accept. Verdicts that read a choice are recomputed at both ends of its range and take",
        "the weakest status (status rule *sensitivity*); choices marked *held* are used at their",
        "default only (changing them needs new simulations; see the choice entries of the",
        "ledger for the studies that vary K3, the sampling and the horizon).",
        "",
        "| choice | default | accepted range | explored | why | claims | verdicts that flip |",
        "|---|---|---|---|---|---|---|",
    ]
    for v in chosen:
        unit = f" {v['unit']}" if v["unit"] else ""
        lo, hi = v["accepted"]
        lines.append(
            f"| `{v['name']}` | {v['default']:g}{unit} | {lo:g} to {hi:g} | "
            f"{'yes' if v['explored'] else 'held'} | {_cell(v['why'], 160)} | "
            f"{len(v['used_by'])} | {'; '.join(flips.get(v['name'], [])) or 'none'} |"
        )
    return [*lines, ""]


def _sentence_map_markdown() -> list[str]:
    m = _paper.sentence_map_summary()
    if not m.get("available"):
        return ["## Sentence map", "", f"Not built: {m.get('reason', 'no paper text')}.", ""]
    narrative = ", ".join(f"{k} {v}" for k, v in sorted(m["narrative"].items()))
    lines = [
        "## Sentence map",
        "",
        f"Every one of the paper's {m['total']} sentences outside the references is in exactly",
        f"one class (`paper_repro/sentences.py`): judged by a claim {m['judged']}, not checkable",
        f"{m['not_checkable']}, narrative {sum(m['narrative'].values())} ({narrative}), and",
        f"**pending {m['pending']}**: checkable sentences no claim judges yet, each with the",
        "test that would decide it.",
        "",
        "| section | pending sentence | what would test it |",
        "|---|---|---|",
    ]
    lines += [
        f"| {p['section']} | {_cell(p['text'], 160)} | {_cell(p['test'], 160)} |"
        for p in m["pending_sentences"]
    ]
    return [*lines, ""]


def ledger_markdown(claims: Sequence[Claim]) -> str:
    """``CLAIMS.md``: status rules, counts, the claims by section, apart-lists, errata last.

    Parameters
    ----------
    claims : sequence of Claim
        The ledger's entries, in ledger (section) order.

    Returns
    -------
    str
        Markdown text.
    """
    table = _paper.quote_table()
    paper = [c for c in claims if c.kind == "claim"]
    counts = {s: sum(c.status == s for c in paper) for s in STATUSES}
    lines = [
        "# Claims ledger",
        "",
        "Generated by `python -m paper_repro`; every status was computed by the check named in",
        "its evidence. Do not edit by hand. Each claim quotes the paper's words it judges.",
        "",
        "## Status rules",
        "",
        *(f"- **{k}**: {v}." for k, v in STATUS_RULES.items()),
        "",
        f"{len(paper)} claims of the paper:",
        "",
        "| status | count |",
        "|---|---|",
        *(f"| {s} | {n} |" for s, n in counts.items() if n),
        "",
    ]
    margins = decision_margins([c.to_dict() for c in claims])
    quantitative = sorted(
        (c for c in paper if c.id in margins), key=lambda c: (margins[c.id][0], c.id)
    )
    if quantitative:
        lines += [
            "## Decision margins",
            "",
            "Each quantitative verdict compares computed values with thresholds; its decision",
            "margin is the distance of the closest comparison to its threshold, relative to the",
            "threshold (own comparisons and those of the claims it rests on). A verdict within",
            f"the numerical error ({DECISION_REL_ERROR:g} relative) of a threshold is *fragile*: "
            "not decided.",
            "",
            "| id | status | decision margin | fragile |",
            "|---|---|---|---|",
            *(
                f"| `{c.id}` | {c.status} | {margins[c.id][0]:.3g} | "
                f"{'yes' if margins[c.id][1] else 'no'} |"
                for c in quantitative
            ),
            "",
        ]
    lines += _provenance_markdown(claims)
    lines += _choices_markdown(claims)
    lines += _sentence_map_markdown()
    head = ["| id | status | quote | reason | evidence |", "|---|---|---|---|---|"]
    sections = dict(table.sections)
    if any(c.section not in sections for c in paper):
        sections[""] = "Not placed in a section"  # only claims built outside collect_claims
    for key, title in sections.items():
        rows = [c for c in paper if (c.section if c.section in table.sections else "") == key]
        nc = [n for n in table.not_checkable if n.section == key]
        if not rows and not nc:
            continue
        lines += [f"## {title}", ""]
        if rows:
            lines += head
            for c in rows:
                lines.append(
                    f"| `{c.id}` | {c.status} | {_quote_cell(c.quote)} | {_cell(c.reason, 200)} "
                    f"| {_evidence_cell(c.evidence)} |"
                )
            lines.append("")
        if nc:
            lines += ["Not checkable here:", ""]
            lines += [f"- \u201c{_quote_cell(n.quote)}\u201d \u2014 {n.reason}" for n in nc]
            lines.append("")
    for kind, title, blurb in (
        (
            "choice",
            "Choices (not claims of the paper)",
            "What we had to choose because the paper is silent; not counted among the claims.",
        ),
        (
            "observation",
            "Observations (not claims of the paper)",
            "Findings beyond the text that no sentence of the paper asks for; not counted.",
        ),
    ):
        rows = [c for c in claims if c.kind == kind]
        if rows:
            lines += [
                f"## {title}",
                "",
                blurb,
                "",
                "| id | statement | finding | evidence |",
                "|---|---|---|---|",
            ]
            lines += [
                f"| `{c.id}` | {_cell(c.statement, 160)} | {_cell(c.reason, 200)} "
                f"| {_evidence_cell(c.evidence)} |"
                for c in rows
            ]
            lines.append("")
    errata = errata_rows(claims)
    if errata:
        lines += [
            "## Errata",
            "",
            "Every claim of the paper whose computed status is not `reproduced`: what is wrong",
            "and the correction that was proven (from the claim's notes).",
            "",
            "| id | paper ref | status | residual / correction |",
            "|---|---|---|---|",
        ]
        for row in errata:
            lines.append(
                f"| `{row['id']}` | {_cell(row['paper_ref'], 60)} | {row['status']} "
                f"| {_cell(row['correction'], 400)} |"
            )
    return "\n".join(lines).rstrip("\n") + "\n"
