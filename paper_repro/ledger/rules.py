"""The ledger's status rules: how a computed status is lowered (and a refutation bounded).

A check module computes each claim's status (:func:`paper_repro.ledger.model.verdict`); the
rules here, applied by :func:`paper_repro.ledger.discovery.collect_claims` in this order, only
lower it, and say why in the claim's ``reason`` and ``notes``:

1. :func:`apply_provenance_rule`: a claim whose computation ran a correction
   (:attr:`~paper_repro.ledger.model.Claim.uses`) is not ``reproduced``, and its refutation
   refutes the corrected form only (``not_reproduced`` unless a printed reading is refuted) —
   the one rule that can make a status kinder, because the computation did not decide the
   sentence as printed;
2. :func:`apply_sensitivity_rule`: a verdict that read the suite's own choices takes the
   weakest status over their accepted ranges (the statuses at the range ends come from
   :func:`paper_repro.ledger.discovery.sensitivity_runs`);
3. :func:`apply_chain_rule`: a claim holds only as well as the claims it rests on
   (``depends_on``);
4. :func:`summary_claims`: the sentences that restate results decided elsewhere (abstract,
   conclusion) take the status of their weakest part.

:func:`decision_margins` reports, per entry, how far its closest threshold comparison is from
flipping and whether it is *fragile* (within the numerical error of its threshold).

The rules are the ones listed in :data:`paper_repro.ledger.model.STATUS_RULES`;
``tests/paper/test_ledger_rules.py`` enforces them on the committed ledger.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from lagproof import provenance as _pv
from paper_repro.ledger import paper as _paper
from paper_repro.ledger.model import STATUSES, Claim, decisions_of, first_sentence

__all__ = [
    "apply_chain_rule",
    "apply_provenance_rule",
    "apply_sensitivity_rule",
    "decision_margins",
    "printed_refuted",
    "provenance_status",
    "summary_claims",
]

#: Worst-first order used by the chain rule.
_SEVERITY = {s: i for i, s in enumerate(STATUSES)}


def printed_refuted(claim: Claim) -> bool:
    """A reading of the printed form is itself refuted (its name starts with "printed").

    Parameters
    ----------
    claim : Claim

    Returns
    -------
    bool
    """
    return any(
        r.status == "refuted" and r.name.lower().lstrip("(").startswith(("printed", "as printed"))
        for r in claim.readings
    )


def provenance_status(status: str, claim: Claim) -> str:
    """The status ``status`` of ``claim`` after the provenance rule (:data:`STATUS_RULES`).

    ``reproduced`` with a correction in the computation becomes ``reproduced_with_correction``;
    ``refuted`` with a correction becomes ``not_reproduced`` unless a printed reading is itself
    refuted (:func:`printed_refuted`): the computation decided the corrected form, not the
    sentence as printed.

    Parameters
    ----------
    status : str
        A status computed for ``claim`` (at the defaults, or at a choice's range end).
    claim : Claim
        Whose recorded corrections (:attr:`Claim.uses`) and readings decide.

    Returns
    -------
    str
    """
    fixes = any(_pv.lookup(n).kind == "correction" for n in claim.uses)
    if not fixes:
        return status
    if status == "reproduced":
        return "reproduced_with_correction"
    if status == "refuted" and not printed_refuted(claim):
        return "not_reproduced"
    return status


def apply_provenance_rule(claims: Sequence[Claim]) -> list[Claim]:
    """Lower ``reproduced`` to ``reproduced_with_correction`` when the computation used one.

    The status comes from what the claim's computation recorded (:attr:`Claim.uses`), not
    from a declaration: a check that runs a corrected law, Φ or Lyapunov form cannot
    report that the quoted statement holds *as printed*.

    Parameters
    ----------
    claims : sequence of Claim

    Returns
    -------
    list of Claim
        The same claims, in order; ``reproduced`` ones whose computation used a
        correction become ``reproduced_with_correction`` and their notes name the
        corrections and where each is proven.
    """
    out = []
    for c in claims:
        fixes = [_pv.lookup(n) for n in c.uses if _pv.lookup(n).kind == "correction"]
        if c.status == "reproduced" and fixes:
            names = ", ".join(f.name for f in fixes)
            detail = "; ".join(f"{f.name}: {f.printed} -> {f.used} ({f.proof})" for f in fixes)
            c = replace(
                c,
                status="reproduced_with_correction",
                reason=f"holds for the corrected form its computation ran ({names}), not as "
                "printed",
                notes=(c.notes + " " if c.notes else "")
                + f"Provenance rule: the computation used the corrections {detail}.",
            )
        elif provenance_status(c.status, c) != c.status:  # a refutation of a corrected form
            names = ", ".join(f.name for f in fixes)
            c = replace(
                c,
                status="not_reproduced",
                reason=f"false for the corrected form its computation ran ({names}); the "
                f"printed form is not decided false: {c.reason}",
                notes=(c.notes + " " if c.notes else "")
                + "Provenance rule: the refutation was computed on the corrected form "
                f"({names}); no reading of the printed form is refuted, so the sentence as "
                "printed is not reproduced rather than refuted.",
            )
        out.append(c)
    return out


def apply_chain_rule(claims: Sequence[Claim]) -> list[Claim]:
    """Lower ``reproduced`` to ``reproduced_with_correction`` when the chain needed a correction.

    A claim rests on the claims in its ``depends_on`` (and, transitively, on theirs).  If its
    own check found it to hold as printed but something it rests on holds only after a
    correction, the quoted statement does not hold as printed: its status becomes
    ``reproduced_with_correction`` and the notes say which dependency needed the correction.

    Parameters
    ----------
    claims : sequence of Claim
        Claims with their computed statuses.

    Returns
    -------
    list of Claim
        The same claims, in the same order, statuses lowered where the rule applies.

    Raises
    ------
    ValueError
        If a dependency is unknown or cyclic, or if a claim computed as ``reproduced`` rests on
        one that is refuted, not reproduced, not checkable or only partially reproduced: the
        check module must decide that case itself.
    """
    by_id = {c.id: c for c in claims}
    for c in claims:
        unknown = [d for d in c.depends_on if d not in by_id]
        if unknown:
            raise ValueError(f"claim {c.id!r} depends on unknown claims {unknown}")
    final: dict[str, Claim] = {}

    def resolve(cid: str, stack: tuple[str, ...]) -> Claim:
        if cid in final:
            return final[cid]
        if cid in stack:
            raise ValueError(f"cyclic depends_on: {' -> '.join((*stack, cid))}")
        c = by_id[cid]
        deps = [resolve(d, (*stack, cid)) for d in c.depends_on]
        if c.status == "reproduced" and deps:
            worst = max(deps, key=lambda d: _SEVERITY[d.status])
            if worst.status == "reproduced_with_correction":
                corrected = [d.id for d in deps if d.status == worst.status]
                c = replace(
                    c,
                    status="reproduced_with_correction",
                    reason=f"holds as printed given what it rests on, but that needs a "
                    f"correction ({', '.join(corrected)})",
                    notes=(c.notes + " " if c.notes else "")
                    + f"Chain rule: rests on {', '.join(corrected)}, which hold only after a "
                    "proven correction, so this statement does not hold as printed.",
                )
            elif worst.status != "reproduced":
                raise ValueError(
                    f"claim {c.id!r} is computed as reproduced but rests on {worst.id!r} "
                    f"({worst.status}); its check module must decide this case"
                )
        elif c.status == "reproduced_with_correction" and deps:
            # a corrected statement that rests on something worse holds only as well as that
            worst = max(deps, key=lambda d: _SEVERITY[d.status])
            if _SEVERITY[worst.status] > _SEVERITY[c.status]:
                c = replace(
                    c,
                    status=worst.status,
                    reason=first_sentence(
                        f"rests on {worst.id} ({worst.status}); its own part holds after a "
                        f"correction: {c.reason}"
                    ),
                    notes=(c.notes + " " if c.notes else "")
                    + f"Chain rule: rests on {worst.id} ({worst.status}), so the statement "
                    "holds only as well as that.",
                )
        final[cid] = c
        return c

    return [resolve(c.id, ()) for c in claims]


#: Order in which a summary takes the status of its weakest part.
_SUMMARY_ORDER = (
    "reproduced",
    "reproduced_with_correction",
    "partially_reproduced",
    "not_checkable",
    "not_reproduced",
    "refuted",
)


def summary_claims(claims: Sequence[Claim], table: Any = None) -> list[Claim]:
    """Claims for the sentences that restate results decided elsewhere (abstract, conclusion).

    A sentence such as the abstract's "all followers can track the leader's dynamics" bundles
    results that other claims decide.  It holds only as well as its weakest part: its status is
    the worst status among the claims it rests on, in the order reproduced,
    reproduced_with_correction, partially_reproduced, not_checkable, not_reproduced, refuted.

    Parameters
    ----------
    claims : sequence of Claim
        The decided claims (after the chain rule).
    table : paper_repro.quotes.QuoteTable, optional
        Defaults to the package's ``quotes.toml``.

    Returns
    -------
    list of Claim
        One claim per ``[summaries.ID]`` entry of the table.

    Raises
    ------
    ValueError
        If a summary rests on an id that is not a decided claim of the paper.
    """
    table = table or _paper.quote_table()
    by_id = {c.id: c for c in claims if c.kind == "claim"}
    rank = {s: i for i, s in enumerate(_SUMMARY_ORDER)}
    out = []
    for sid, entry in table.summaries.items():
        missing = [d for d in entry["depends_on"] if d not in by_id]
        if missing:
            raise ValueError(f"summary {sid!r} rests on unknown claims {missing}")
        deps = [by_id[d] for d in entry["depends_on"]]
        worst = max(deps, key=lambda d: rank[d.status])
        parts = "; ".join(f"{d.id}: {d.status}" for d in deps)
        out.append(
            Claim(
                id=sid,
                paper_ref=table.sections[entry["section"]],
                statement=entry["statement"],
                status=worst.status,
                reproduced_value={d.id: d.status for d in deps},
                evidence=tuple(dict.fromkeys(e for d in deps for e in d.evidence)),
                notes=f"Restates results decided by other claims ({parts}); it holds only as "
                f"well as its weakest part, {worst.id}.",
                reason=f"as its weakest part, {worst.id} ({worst.status}): {worst.reason}",
                quote=entry["quote"],
                section=entry["section"],
                depends_on=entry["depends_on"],
                quantitative=any(d.quantitative for d in deps),
            )
        )
    return out


def _weakest(statuses: Sequence[str]) -> str:
    """The weakest status over a range: the least kind; a refutation that some accepted value
    does not reproduce becomes not_reproduced (neither shown nor disproved everywhere)."""
    worst = max(statuses, key=lambda s: _SEVERITY[s])
    if worst == "refuted" and any(s != "refuted" for s in statuses):
        return "not_reproduced"
    return worst


def apply_sensitivity_rule(
    claims: Sequence[Claim], runs: Mapping[tuple[str, str, Any], Mapping[str, str]]
) -> list[Claim]:
    """Give each claim the weakest status over its choices' accepted ranges.

    Parameters
    ----------
    claims : sequence of Claim
        After :func:`apply_provenance_rule`.
    runs : mapping
        :func:`~paper_repro.ledger.discovery.sensitivity_runs`.

    Returns
    -------
    list of Claim
        The same claims; those whose computation read a choice carry ``sensitivity``
        (``at_defaults``, ``ends`` = list of ``{choice, value, unit, status}``, ``flips``,
        ``held`` = used choices held at their defaults), and a claim whose status changes
        over a range takes the weakest one, its reason naming the flip.
    """
    out = []
    for c in claims:
        held = sorted(
            n for n in c.uses if _pv.lookup(n).kind == "choice" and n not in c.reads
        ) + sorted(n for n in c.reads if not _pv.lookup(n).explored)
        if not c.reads and not held:
            out.append(c)
            continue
        ends = []
        for (_, choice, value), statuses in sorted(runs.items(), key=lambda kv: repr(kv[0])):
            if choice in c.reads and c.id in statuses:
                st = statuses[c.id]
                ends.append(
                    {
                        "choice": choice,
                        "value": value,
                        "unit": _pv.lookup(choice).unit,
                        "status": st,
                    }
                )
        # an end's status is before the provenance rule: apply it the same way
        for e in ends:
            e["status"] = provenance_status(e["status"], c)
        flips = [e for e in ends if e["status"] != c.status]
        sens = {"at_defaults": c.status, "ends": ends, "flips": flips, "held": held}
        if c.status == "not_checkable" or not flips:
            out.append(replace(c, sensitivity=sens))
            continue
        new = _weakest([c.status, *(e["status"] for e in ends)])
        # the flip that lowers the status most names the reason
        f = max(flips, key=lambda e: _SEVERITY[e["status"]])
        unit = f" {f['unit']}" if f["unit"] else ""
        ends_text = "; ".join(
            f"{e['choice']} = {e['value']:g}{' ' + e['unit'] if e['unit'] else ''}: {e['status']}"
            for e in ends
        )
        if new == c.status:
            # already the weakest: the reason stands, the notes say what moves it
            out.append(
                replace(
                    c,
                    notes=(c.notes + " " if c.notes else "")
                    + "Sensitivity rule: the weakest status over the choices' ranges "
                    f"({ends_text}).",
                    sensitivity=sens,
                )
            )
            continue
        reason = (
            f"{c.status} at the suite's defaults, {f['status']} at {f['choice']} = "
            f"{f['value']:g}{unit}, inside the range a reader accepts: {new} over the range"
        )
        out.append(
            replace(
                c,
                status=new,
                reason=first_sentence(reason),
                notes=(c.notes + " " if c.notes else "")
                + f"Sensitivity rule: at the defaults: {c.reason}; at the range ends: {ends_text}.",
                sensitivity=sens,
            )
        )
    return out


def decision_margins(entries: Sequence[Mapping[str, Any]]) -> dict[str, tuple[float, bool]]:
    """Per entry whose verdict rests on threshold comparisons: (decision margin, fragile).

    The decision margin is the smallest ``|margin|`` of the
    :func:`~paper_repro.ledger.model.decision` records in the entry's value or in the entries
    it rests on (``depends_on``, transitively): how far the closest comparison is from
    flipping, relative to its threshold.  ``fragile`` is true when any of them lies within
    the numerical error of its threshold.

    Parameters
    ----------
    entries : sequence of mapping
        Ledger entries as dictionaries (:meth:`Claim.to_dict`).

    Returns
    -------
    dict of str to (float, bool)
        Only entries with at least one finite comparison.
    """
    by_id = {d["id"]: d for d in entries}
    own = {d["id"]: decisions_of(d.get("reproduced_value")) for d in entries}

    def collect(cid: str, seen: set[str]) -> list[dict[str, Any]]:
        if cid in seen or cid not in by_id:
            return []
        seen.add(cid)
        out = list(own[cid])
        for dep in by_id[cid].get("depends_on", []):
            out += collect(dep, seen)
        return out

    result = {}
    for d in entries:
        found = [x for x in collect(d["id"], set()) if x["margin"] is not None]
        if found:
            result[d["id"]] = (
                min(abs(x["margin"]) for x in found),
                any(x["fragile"] for x in found),
            )
    return result
