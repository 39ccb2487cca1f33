"""The claims ledger: every claim of the paper, what was computed, and a computed status.

This module owns the ledger.  Claims are produced by *check modules* in
:mod:`paper_repro.checks`; each such module defines a function ``claims()``
returning a list of :class:`Claim`.  A status is never typed in: a check
module obtains it from a computation (usually through :func:`verdict`), and the
chain rule below may only lower it.

Status rules
------------
These rules are the ledger's contract; :data:`STATUS_RULES` holds the same text (it heads
``CLAIMS.md``) and ``tests/paper/test_ledger_rules.py`` enforces each one.

- ``reproduced``: the quoted statement holds **as printed**.  If any correction was needed
  anywhere in the chain the claim rests on (its ``depends_on``), it is not ``reproduced``.
- ``reproduced_with_correction``: the statement holds after a stated correction that is itself
  proven (the notes state the correction).
- ``refuted``: the quoted statement is false (a counterexample, or a computation that decides
  it), and no proven correction of a misprint makes it hold.
- ``not_reproduced``: our computation does not give the printed value, without a proof that it
  is false.
- ``not_checkable``: the paper gives too little to decide; the reason says what is missing.
- ``partially_reproduced``: only for genuinely quantitative statements (``quantitative``), e.g.
  "converges" when the error settles at a measured level; the notes say what the data shows
  (decaying, oscillating at a bounded level, growing), over which window, and how that changes
  with a longer horizon.  A claim that bundles several statements is split, one status each.
- Provenance: a claim whose computation ran a correction is not ``reproduced``.  The
  corrections (and the suite's choices) a computation used are recorded by the library
  code that implements them (:mod:`lagproof.provenance`) and collected per claim
  (:func:`claim_scope`); :func:`apply_provenance_rule` derives the status from them.
- Claims that quote the same words have the same status.
- A condition shown to be no restriction is not ``reproduced`` as a criterion: "exists" and
  "restricts" are separate claims.

Every claim quotes what it judges (``quote``, verbatim from the paper's text; see
:mod:`paper_repro.quotes`) and sits in a section of the paper (``section``).  Checks that no
sentence of the paper asks for are not claims of the paper: they are ``choices`` (what we had
to choose because the paper is silent) or ``observations`` (findings beyond the text), listed
apart and never counted.  Sentences judged not checkable are listed with the reason.

The ledger is serialised as ``{"status_rules": ..., "claims": [...], "choices": [...],
"observations": [...], "not_checkable_sentences": [...], "environment": {...}}``
(``python -m paper_repro claims --json``) and written to ``figures/claims.json`` and
``figures/CLAIMS.md`` by ``python -m paper_repro``.

The ``environment`` block (Python, package versions, platform) describes the machine that
computed the ledger, and ``source_sha256`` the code that did (:func:`source_digest`);
:func:`diff_ledgers` ignores the former and compares the latter when
``python -m paper_repro check`` compares a rebuilt ledger with the committed one.
"""

from __future__ import annotations

import functools
import importlib
import json
import math
import pkgutil
import platform
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import asdict, dataclass, field, replace
from importlib import metadata
from pathlib import Path
from typing import Any

from lagproof import provenance as _pv
from lagproof._atomic import atomic_write_text
from lagproof.tolerance import Rule, compare_json
from paper_repro.tolerances import ledger_rule, rational_rule

__all__ = [
    "KINDS",
    "MACHINE_SPECIFIC_KEYS",
    "SCOPE_KINDS",
    "STATUSES",
    "STATUS_RULES",
    "Claim",
    "Reading",
    "apply_chain_rule",
    "apply_provenance_rule",
    "attach_quotes",
    "check_module_names",
    "claim_scope",
    "collect_claims",
    "decision",
    "decision_margins",
    "decisions_of",
    "diff_ledgers",
    "environment",
    "errata_rows",
    "ledger_dict",
    "ledger_markdown",
    "load_ledger",
    "module_claims",
    "provenance_table",
    "source_digest",
    "summary_claims",
    "verdict",
    "verdict_table",
    "write_ledger",
]

#: Kinds of :attr:`Claim.scope`: decided for all sizes, on instances only, numerically.
SCOPE_KINDS = ("general", "instances", "numeric")

#: The statuses a claim can have, from best to worst for the paper.
STATUSES = (
    "reproduced",
    "reproduced_with_correction",
    "partially_reproduced",
    "not_reproduced",
    "refuted",
    "not_checkable",
)

#: The ledger's status rules, one line per status (and the two consistency rules).
STATUS_RULES = {
    "reproduced": "the quoted statement holds as printed; no correction anywhere in the chain "
    "it rests on",
    "reproduced_with_correction": "holds after a stated correction that is itself proven",
    "partially_reproduced": "quantitative statements only: holds to a measured level "
    "(the notes give the trend, the window and the effect of a longer horizon)",
    "not_reproduced": "our computation does not give the printed value, without a proof that "
    "it is false",
    "refuted": "the quoted statement is false (counterexample or deciding computation) and no "
    "proven correction makes it hold",
    "not_checkable": "the paper gives too little to decide; the reason says what is missing",
    "provenance": "a claim whose computation ran a correction (recorded by the code that "
    "implements it, lagproof.provenance; never declared) is not reproduced",
    "sensitivity": "a verdict that depends on the suite's own choices (thresholds, criteria) "
    "is recomputed at the ends of each choice's accepted range; its status is the weakest "
    "over the range, and a refutation that does not hold over the whole range is "
    "not_reproduced",
    "same quote": "claims that quote the same words have the same status",
    "criteria": "a condition shown to be no restriction is not reproduced as a criterion: "
    "'exists' and 'restricts' are separate claims",
}

#: What an entry of the ledger is: a claim of the paper, or not counted among them.
KINDS = ("claim", "choice", "observation")

#: Worst-first order used by the chain rule.
_SEVERITY = {s: i for i, s in enumerate(STATUSES)}

_SLUG = re.compile(r"^[a-z0-9]+(?:[-_.][a-z0-9]+)*$")


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, sympy objects to JSON-friendly values."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _jsonable(value.tolist())
    return str(value)  # sympy expressions, Fractions: their exact string form


@dataclass(frozen=True)
class Reading:
    """One reading of an ambiguous claim: a name, the computed value, its status.

    Parameters
    ----------
    name : str
        Short name of the reading (e.g. ``"mismatched-kronecker"``).
    value : Any
        The value computed under this reading (made JSON-friendly on output).
    status : str
        One of :data:`STATUSES`, computed for this reading.

    Raises
    ------
    ValueError
        If ``status`` is not one of :data:`STATUSES`.
    """

    name: str
    value: Any
    status: str

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"Reading {self.name!r}: status {self.status!r} not in {STATUSES}")


@dataclass(frozen=True)
class Claim:
    """A claim of the paper together with what was computed and the computed verdict.

    Parameters
    ----------
    id : str
        Stable slug, e.g. ``"thm2-eq21-line3"``.
    paper_ref : str
        Where the claim is printed (section, equation, example or figure).
    statement : str
        The claim, in our words.
    status : str
        One of :data:`STATUSES`; must come from a computation.
    paper_value, reproduced_value : optional
        The printed value (typed in only as the value to compare against) and
        the value the code computed.
    readings : sequence of Reading
        Several computed readings when the paper is ambiguous.
    evidence : sequence of str
        Test node ids (``tests/test_x.py::test_y``) and notebook paths.
    notes : str
        Residuals, corrections, assumptions.
    quote : str or sequence of str
        The paper's words the claim judges, verbatim; attached from ``quotes.toml`` by
        :func:`attach_quotes` when the check module leaves it empty.
    section : str
        Key of the paper section (``quotes.toml`` ``[sections]``); attached with the quote.
    reason : str
        One line saying why the status is what it is; defaults to the first sentence of
        ``notes``.
    depends_on : sequence of str
        Ids of the claims this one rests on (the chain rule of :func:`apply_chain_rule`).
    kind : str
        ``"claim"`` (a claim of the paper), ``"choice"`` (what we had to choose because the
        paper is silent) or ``"observation"`` (a finding no sentence asks for).
    quantitative : bool
        The statement is quantitative (e.g. convergence judged from a measured residual); only
        such claims may be ``partially_reproduced``.
    uses : sequence of str or None
        Names of the :mod:`lagproof.provenance` corrections and choices the claim's
        computation used.  Leave it None: it is then collected from what the computation
        recorded (:func:`claim_scope`), and :func:`apply_provenance_rule` derives the status
        from it; ``dataclasses.replace`` keeps it.
    reads : sequence of str or None
        The choices among ``uses`` whose value the computation read (and so can be
        re-evaluated at other values); collected like ``uses``.  A used choice it did not
        read was held at its default (:attr:`lagproof.provenance.Choice.held`).
    sensitivity : dict or None
        Set by :func:`apply_sensitivity_rule`: the status at each end of each read choice's
        accepted range, and the status at the defaults.
    scope : dict or None
        For claims about proof steps: for which sizes the claim was decided,
        ``{"kind": "general" | "instances" | "numeric", "detail": "..."}`` (see
        :mod:`lagproof.proofs.general`); serialised only when set.

    Raises
    ------
    ValueError
        If ``id`` is not a slug, ``status`` is not in :data:`STATUSES`, or
        ``paper_ref`` or ``statement`` is empty.
    """

    id: str
    paper_ref: str
    statement: str
    status: str
    paper_value: Any = None
    reproduced_value: Any = None
    readings: Sequence[Reading] = field(default_factory=tuple)
    evidence: Sequence[str] = field(default_factory=tuple)
    notes: str = ""
    quote: str | Sequence[str] = ()
    section: str = ""
    reason: str = ""
    depends_on: Sequence[str] = field(default_factory=tuple)
    kind: str = "claim"
    quantitative: bool = False
    scope: Mapping[str, str] | None = None
    uses: Sequence[str] | None = None
    reads: Sequence[str] | None = None
    sensitivity: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if not _SLUG.match(self.id):
            raise ValueError(f"claim id {self.id!r} is not a slug (lower-case, digits, - _ .)")
        if self.status not in STATUSES:
            raise ValueError(f"claim {self.id!r}: status {self.status!r} not in {STATUSES}")
        if not self.paper_ref or not self.statement:
            raise ValueError(f"claim {self.id!r}: paper_ref and statement are required")
        if self.kind not in KINDS:
            raise ValueError(f"claim {self.id!r}: kind {self.kind!r} not in {KINDS}")
        quote = (self.quote,) if isinstance(self.quote, str) else tuple(self.quote)
        if not all(isinstance(q, str) and q.strip() for q in quote):
            raise ValueError(f"claim {self.id!r}: every quote must be a non-empty string")
        if "\n" in self.reason:
            raise ValueError(f"claim {self.id!r}: reason must be one line")
        object.__setattr__(self, "quote", quote)
        object.__setattr__(self, "readings", tuple(self.readings))
        object.__setattr__(self, "evidence", tuple(self.evidence))
        object.__setattr__(self, "depends_on", tuple(self.depends_on))
        if not self.reason:
            object.__setattr__(self, "reason", first_sentence(self.notes or self.statement))
        if self.uses is None:
            # provenance by construction: what the computation recorded since the previous
            # claim of its check module was built (never typed in; see claim_scope)
            scope = _CLAIM_SCOPE.get()
            object.__setattr__(self, "uses", scope.take() if scope is not None else ())
        else:
            for name in self.uses:
                _pv.lookup(name)  # raises on an unknown name
            object.__setattr__(self, "uses", tuple(sorted(set(self.uses))))
        if self.reads is None:
            # the choices the computation read through Choice.value (re-evaluated at the
            # ends of their ranges by apply_sensitivity_rule); used but not read = held
            reads = _CLAIM_READS.get()
            object.__setattr__(self, "reads", tuple(sorted(reads)) if reads is not None else ())
            if reads is not None:
                reads.clear()
        else:
            object.__setattr__(self, "reads", tuple(sorted(set(self.reads))))
        if self.scope is not None:
            sc = self.scope
            if not isinstance(sc, Mapping) or not {"kind", "detail"} <= set(sc) <= {
                "kind",
                "detail",
                "hypotheses",
            }:
                raise ValueError(
                    f"claim {self.id!r}: scope must be a dict with keys kind, detail "
                    "(and hypotheses)"
                )
            if sc["kind"] not in SCOPE_KINDS:
                raise ValueError(
                    f"claim {self.id!r}: scope kind {sc['kind']!r} not in {SCOPE_KINDS}"
                )
            if not isinstance(sc["detail"], str) or not sc["detail"].strip():
                raise ValueError(f"claim {self.id!r}: scope detail must be a non-empty string")
            hyp = sc.get("hypotheses") or ()
            if isinstance(hyp, str) or not all(isinstance(h, str) and h.strip() for h in hyp):
                raise ValueError(f"claim {self.id!r}: scope hypotheses must be non-empty strings")
            object.__setattr__(
                self,
                "scope",
                {"kind": sc["kind"], "detail": sc["detail"], "hypotheses": list(hyp)},
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON form of the claim.

        Returns
        -------
        dict
            Every field; ``quote`` as a string when there is one, else a list.
        """
        d = asdict(self)
        d["readings"] = [asdict(r) for r in self.readings]
        d["evidence"] = list(self.evidence)
        d["quote"] = self.quote[0] if len(self.quote) == 1 else list(self.quote)
        d["depends_on"] = list(self.depends_on)
        del d["uses"], d["reads"]
        d["corrections_used"] = [n for n in self.uses if _pv.lookup(n).kind == "correction"]
        d["choices_used"] = [n for n in self.uses if _pv.lookup(n).kind == "choice"]
        if self.sensitivity is None:
            del d["sensitivity"]  # only claims whose computation read a choice carry it
        if self.scope is None:
            del d["scope"]  # only proof-step claims carry a scope
        return _jsonable(d)


#: Words whose full stop does not end a sentence ("Sect. 4", "eq. (3)", "e.g.").
_ABBREVIATIONS = {
    "sect", "fig", "figs", "eq", "eqs", "e.g", "i.e", "vs", "cf", "ref", "refs", "no", "approx",
    "resp", "thm", "prop", "def", "al", "p",
}  # fmt: skip


def first_sentence(text: str) -> str:
    """The first sentence of ``text`` on one line, whole (the ledger never truncates a reason;
    a page that needs a shorter one shortens it for display).

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    text = " ".join(text.split())
    for m in re.finditer(r"[.!?;](?=\s+(?![a-z])|$)", text):
        if m.group() == ";":
            continue
        word = re.search(r"(\S+)$", text[: m.start()])
        w = (word.group(1) if word else "").lstrip("(").lower()
        if w in _ABBREVIATIONS:
            continue
        return text[: m.end()]
    return text


def attach_quotes(
    claims: Sequence[Claim], table: Any = None, *, strict: bool = True
) -> list[Claim]:
    """Give every claim its quote and section from the quote table.

    Parameters
    ----------
    claims : sequence of Claim
        As built by the check modules.
    table : paper_repro.quotes.QuoteTable, optional
        Defaults to the package's ``quotes.toml``.
    strict : bool
        Also fail when the table quotes ids that no check module produced (off for a run of
        some check modules only).

    Returns
    -------
    list of Claim
        The claims with ``quote`` and ``section`` set (a quote a check module gave itself is
        kept) and the table's ``depends_on`` / ``quantitative`` merged in, sorted by section
        in the paper's order (stable within a section).

    Raises
    ------
    ValueError
        If a claim of kind ``"claim"`` has no quote, if the table quotes an id no check module
        produced, or if a claim's section is unknown.
    """
    from paper_repro.quotes import quote_table

    table = table or quote_table()
    ids = {c.id for c in claims}
    orphans = sorted(set(table.claims) - ids)
    if strict and orphans:
        raise ValueError(f"quotes.toml quotes claims no check module produced: {orphans}")
    listed = {cid for cid, m in table.meta.items() if "kind" in m}
    orphans = sorted(set(orphans) | (listed - ids))
    if strict and orphans:
        raise ValueError(f"quotes.toml names claims no check module produced: {orphans}")
    out = []
    for c in claims:
        if "kind" in table.meta.get(c.id, {}):
            c = replace(c, kind=table.meta[c.id]["kind"])
        section, quote = table.claims.get(c.id, (c.section, c.quote))
        if c.quote:
            quote = c.quote
        if c.kind == "claim" and not quote:
            raise ValueError(f"claim {c.id!r} has no quote (add it to paper_repro/quotes.toml)")
        if c.kind == "claim" and not section:
            raise ValueError(f"claim {c.id!r} has no section (add it to paper_repro/quotes.toml)")
        if section:
            table.section_rank(section)  # raises on an unknown section
        extra = {k: v for k, v in table.meta.get(c.id, {}).items() if k != "kind"}
        if c.depends_on and "depends_on" in extra:
            extra["depends_on"] = tuple(dict.fromkeys((*c.depends_on, *extra["depends_on"])))
        out.append(replace(c, quote=quote, section=section, **extra))
    rank = {k: i for i, k in enumerate(table.sections)}
    return sorted(out, key=lambda c: rank.get(c.section, len(rank)))


#: The provenance scope of the check module being run (see :func:`claim_scope`).
_CLAIM_SCOPE: ContextVar[_pv.Used | None] = ContextVar("paper_repro_claim_scope", default=None)
_CLAIM_READS: ContextVar[dict[str, None] | None] = ContextVar(
    "paper_repro_claim_reads", default=None
)


@contextmanager
def claim_scope() -> Iterator[_pv.Used]:
    """Collect provenance for the claims built inside the block.

    Every :class:`Claim` built inside takes (:attr:`Claim.uses`) what the computation
    recorded since the previous claim was built: the corrections and choices that
    library code (:mod:`lagproof.provenance`) and memoised helpers
    (:func:`lagproof.provenance.memo`, which replay what they recorded on every hit) said
    they used.  :func:`collect_claims` runs each check module in its own scope.

    Yields
    ------
    lagproof.provenance.Used
    """
    with _pv.collecting() as used, _pv.watching() as reads:
        token = _CLAIM_SCOPE.set(used)
        token_r = _CLAIM_READS.set(reads)
        try:
            yield used
        finally:
            _CLAIM_SCOPE.reset(token)
            _CLAIM_READS.reset(token_r)


def _module_claims(name: str) -> list[Claim]:
    with claim_scope():
        out = list(importlib.import_module(name).claims())
    if not _pv.current_overrides():
        _MODULE_IDS[name] = tuple(c.id for c in out)
    return out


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
    from paper_repro.quotes import quote_table

    table = table or quote_table()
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


#: Relative numerical error of a computed quantity that a verdict compares with a threshold:
#: the simulations' global error bound of :mod:`paper_repro.tolerances` (``ode`` and
#: ``sampled`` rules, rtol 1e-6).  A value closer to its threshold than this is *fragile*.
DECISION_REL_ERROR = 1e-6
#: Relations a :func:`decision` may test.
RELATIONS = ("<=", "<", ">=", ">")


def decision(
    name: str,
    value: float,
    relation: str,
    threshold: float | _pv.Choice,
    rel_error: float = DECISION_REL_ERROR,
) -> dict[str, Any]:
    """Record one threshold comparison that decides a verdict, with its decision margin.

    Check modules put the returned record into a claim's ``reproduced_value``; the ledger
    collects every such record (:func:`decisions_of`) and reports, per claim, the smallest
    distance to a threshold (``decision_margin``) and whether any comparison lies within the
    numerical error of its threshold (``fragile``: then the verdict is not decided by the
    computation, and the ledger says so instead of deciding it silently).

    Parameters
    ----------
    name : str
        What is compared (e.g. ``"residual / amplitude <= strict limit"``).
    value : float
        The computed value (unrounded).
    relation : {"<=", "<", ">=", ">"}
    threshold : float or lagproof.provenance.Choice
        The threshold (non-zero); a choice of the suite is read at its value in force, and
        the record then says where the comparison flips (``choice``, ``flips_at`` = the
        value compared, ``flips_inside_range``).
    rel_error : float
        Relative numerical error of ``value``.

    Returns
    -------
    dict
        ``decision`` (the name), ``value`` (6 digits), ``relation``, ``threshold``,
        ``holds``, ``margin`` (signed distance to the threshold relative to it: positive when
        the comparison holds) and ``fragile``.
    """
    if relation not in RELATIONS:
        raise ValueError(f"relation must be one of {RELATIONS}, got {relation!r}")
    if isinstance(threshold, _pv.Choice):
        out = decision(name, value, relation, threshold.value, rel_error)
        lo, hi = threshold.accepted
        if out["margin"] is not None:
            out["choice"] = threshold.name
            out["flips_at"] = out["value"]
            out["flips_inside_range"] = bool(lo <= float(value) <= hi)
        return out
    value, threshold = float(value), float(threshold)
    if threshold == 0 or not (math.isfinite(threshold)):
        raise ValueError(f"threshold must be finite and non-zero, got {threshold!r}")
    holds = {
        "<=": value <= threshold,
        "<": value < threshold,
        ">=": value >= threshold,
        ">": value > threshold,
    }[relation]
    if not math.isfinite(value):
        return {
            "decision": name,
            "value": str(value),
            "relation": relation,
            "threshold": threshold,
            "holds": holds,
            "margin": None,
            "fragile": False,
        }
    signed = (threshold - value) if relation in ("<=", "<") else (value - threshold)
    return {
        "decision": name,
        "value": float(f"{value:.6g}"),
        "relation": relation,
        "threshold": threshold,
        "holds": holds,
        "margin": float(f"{signed / abs(threshold):.6g}"),
        "fragile": abs(value - threshold) <= rel_error * abs(value),
    }


def decisions_of(value: Any) -> list[dict[str, Any]]:
    """Every :func:`decision` record found (recursively) in a claim's value.

    Parameters
    ----------
    value : Any
        A ``reproduced_value`` (dicts, lists, scalars).

    Returns
    -------
    list of dict
    """
    out: list[dict[str, Any]] = []
    if isinstance(value, Mapping):
        if "decision" in value and "relation" in value and "margin" in value:
            return [dict(value)]
        for v in value.values():
            out += decisions_of(v)
    elif isinstance(value, list | tuple):
        for v in value:
            out += decisions_of(v)
    return out


def verdict(holds: bool, *, corrected: bool = False, partial: bool = False) -> str:
    """Map the boolean outcome of a check to a ledger status.

    Parameters
    ----------
    holds : bool
        Whether the computation confirmed the paper's claim (as printed, or
        after the correction when ``corrected``).
    corrected : bool
        The claim was checked in a corrected form (misprint fixed).
    partial : bool
        Only part of the claim could be confirmed.

    Returns
    -------
    str
        ``"reproduced"``, ``"reproduced_with_correction"`` or
        ``"partially_reproduced"`` when ``holds``; otherwise ``"refuted"``
        (``"not_reproduced"`` when ``partial``).
    """
    holds = bool(holds)
    if not holds:
        return "refuted" if not partial else "not_reproduced"
    if partial:
        return "partially_reproduced"
    return "reproduced_with_correction" if corrected else "reproduced"


def _check_modules() -> list[str]:
    from paper_repro import checks

    return sorted(
        f"{checks.__name__}.{m.name}"
        for m in pkgutil.iter_modules(checks.__path__)
        if not m.name.startswith("_")
    )


def check_module_names() -> list[str]:
    """Short names of the check modules, as accepted by ``--only``.

    Returns
    -------
    list of str
        Sorted module names under :mod:`paper_repro.checks` (e.g. ``"dynamics"``),
        without the package prefix; modules starting with ``_`` are not checks.
    """
    return [n.rsplit(".", 1)[1] for n in _check_modules()]


def module_claims(modules: Sequence[str]) -> dict[str, list[Claim]]:
    """The claims of some check modules (short names), by module: for a worker process.

    Parameters
    ----------
    modules : sequence of str
        Short names (:func:`check_module_names`).

    Returns
    -------
    dict of str to list of Claim
    """
    full = {n.rsplit(".", 1)[1]: n for n in _check_modules()}
    return {m: _module_claims(full[m]) for m in modules}


def collect_claims(
    only: Iterable[str] | None = None,
    progress: bool = False,
    precomputed: Mapping[str, list[Claim]] | None = None,
) -> list[Claim]:
    """Run every check module (or the ones named in ``only``) and gather their claims.

    Parameters
    ----------
    only : iterable of str, optional
        Short names of the check modules to run (see :func:`check_module_names`);
        ``None`` runs all of them.
    progress : bool
        Show a progress bar (on stderr) while the modules run.
    precomputed : mapping of short module name to its claims, optional
        Modules already run (e.g. by :func:`module_claims` in another process): their
        claims are taken as given, in their place in the module order.

    Returns
    -------
    list of Claim
        The claims in module order (modules sorted by name), each module's in the
        order its ``claims()`` returns them.

    Raises
    ------
    ValueError
        If two claims share an id, or ``only`` names an unknown module.
    """
    names = _check_modules()
    if only is not None:
        wanted = set(only)
        have = check_module_names()
        unknown = wanted - set(have)
        if unknown:
            raise ValueError(
                f"unknown check module(s) {sorted(unknown)}; choose from {', '.join(have)}"
            )
        names = [n for n in names if n.rsplit(".", 1)[1] in wanted]
    iterator: Iterable[str] = names
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(names, desc="claims", unit="module")
    out: list[Claim] = []
    done = dict(precomputed or {})
    for name in iterator:
        short = name.rsplit(".", 1)[1]
        if short in done:
            out.extend(done[short])
            _MODULE_IDS[name] = tuple(c.id for c in done[short])
        else:
            out.extend(_module_claims(name))
    seen: set[str] = set()
    for c in out:
        if c.id in seen:
            raise ValueError(f"duplicate claim id {c.id!r}")
        seen.add(c.id)
    if only is not None:
        # A partial run cannot resolve chains across modules: statuses before the chain rule.
        return attach_quotes(out, strict=False)
    ends = sensitivity_runs(out, names)
    decided = apply_chain_rule(
        apply_sensitivity_rule(apply_provenance_rule(attach_quotes(out)), ends)
    )
    return attach_quotes([*decided, *summary_claims(decided)])


def sensitivity_runs(
    claims: Sequence[Claim], modules: Sequence[str]
) -> dict[tuple[str, str, Any], dict[str, str]]:
    """Re-run the check modules whose claims read choices, once per end of each range.

    Only modules with a claim that read (:attr:`Claim.reads`) an explored choice
    (:attr:`lagproof.provenance.Choice.explored`) are re-run, and only for those choices;
    memoised computations that did not read the overridden choice are reused (a threshold
    applied to a simulation's result does not re-run the simulation).

    Parameters
    ----------
    claims : sequence of Claim
        The claims at the defaults.
    modules : sequence of str
        Full names of the check modules that produced them.

    Returns
    -------
    dict
        ``(module, choice, value)`` → claim id → status at that value.
    """
    by_id = {c.id: c for c in claims}
    out: dict[tuple[str, str, Any], dict[str, str]] = {}
    for name in modules:
        short = name.rsplit(".", 1)[1]
        mod_claims = _module_ids(name, by_id)
        wanted = sorted({r for c in mod_claims for r in c.reads if _pv.lookup(r).explored})
        for choice in wanted:
            for end in _pv.lookup(choice).ends():
                with _pv.overriding({choice: end}):
                    again = _module_claims(name)
                out[(short, choice, end)] = {c.id: c.status for c in again}
    return out


def _module_ids(name: str, by_id: Mapping[str, Claim]) -> list[Claim]:
    """The claims of one check module among ``by_id`` (by the module's own id list)."""
    ids = _MODULE_IDS.get(name, ())
    return [by_id[i] for i in ids if i in by_id]


#: Claim ids each check module produced at the defaults (filled by _module_claims).
_MODULE_IDS: dict[str, tuple[str, ...]] = {}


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
        :func:`sensitivity_runs`.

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
        # an end's status is before the provenance rule: lower it the same way
        fixes = any(_pv.lookup(n).kind == "correction" for n in c.uses)
        for e in ends:
            if fixes and e["status"] == "reproduced":
                e["status"] = "reproduced_with_correction"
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


_DISTRIBUTIONS = (
    "lagproof",
    "sympy",
    "numpy",
    "scipy",
    "cvxpy",
    "clarabel",
    "scs",
    "matplotlib",
    "networkx",
    "python-flint",
)


#: Top-level ledger keys that describe the machine, not the results: ignored by
#: :func:`diff_ledgers` (and hence by ``python -m paper_repro check``).
MACHINE_SPECIFIC_KEYS = ("environment",)
#: Top-level keys computed over every claim (a ``--only`` rebuild cannot reproduce them).
AGGREGATE_KEYS = ("provenance", "overlap_groups", "sentence_map")
#: The one key of the ``environment`` block that is compared: which source made the files.
PROVENANCE_KEY = "source_sha256"


#: What the source digest covers: every file of the two packages that can change an output.
SOURCE_SUFFIXES = (".py", ".toml", ".j2", ".json", ".css", ".js", ".html")


def source_digest(packages: Sequence[Path] | None = None) -> str:
    """SHA-256 of the source that computes the outputs (``lagproof/`` and ``paper_repro/``).

    The files are hashed in sorted order of their path relative to the package's parent,
    each as ``path NUL bytes NUL``; ``__pycache__`` and hidden files are skipped.  The digest
    is recorded in the ledger's ``environment`` block and checked by
    ``python -m paper_repro check``: the committed outputs must come from the checked-out
    code (a git commit cannot say that, since the files are committed after they are made).

    Parameters
    ----------
    packages : sequence of Path, optional
        Package folders (default: the installed ``lagproof`` and ``paper_repro``).

    Returns
    -------
    str
        64 hex digits.
    """
    import hashlib

    if packages is None:
        import lagproof
        import paper_repro

        packages = [Path(lagproof.__file__).parent, Path(paper_repro.__file__).parent]
    h = hashlib.sha256()
    for pkg in packages:
        pkg = Path(pkg)
        files = sorted(
            p
            for p in pkg.rglob("*")
            if p.is_file()
            and p.suffix in SOURCE_SUFFIXES
            and "__pycache__" not in p.parts
            and not any(part.startswith(".") for part in p.relative_to(pkg).parts)
        )
        for f in files:
            rel = f.relative_to(pkg.parent).as_posix()
            h.update(rel.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def environment() -> dict[str, str]:
    """Versions of Python and of the packages the computations depend on, and the source.

    Returns
    -------
    dict of str to str
        ``"python"``; the installed version (or ``"not installed"``) of
        ``lagproof`` and of each key dependency: sympy, numpy, scipy, cvxpy,
        clarabel, scs, matplotlib, networkx, python-flint; ``"platform"``; and
        ``"source_sha256"`` (see :func:`source_digest`): what really produced the files.
    """
    env = {"python": platform.python_version()}
    for dist in _DISTRIBUTIONS:
        try:
            env[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            env[dist] = "not installed"
    env["platform"] = platform.platform()
    env["source_sha256"] = source_digest()
    return env


def decision_margins(entries: Sequence[Mapping[str, Any]]) -> dict[str, tuple[float, bool]]:
    """Per entry whose verdict rests on threshold comparisons: (decision margin, fragile).

    The decision margin is the smallest ``|margin|`` of the :func:`decision` records in the
    entry's value or in the entries it rests on (``depends_on``, transitively): how far the
    closest comparison is from flipping, relative to its threshold.  ``fragile`` is true when
    any of them lies within the numerical error of its threshold.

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


def ledger_dict(claims: Sequence[Claim]) -> dict[str, Any]:
    """The ledger as a JSON-serialisable dictionary.

    Parameters
    ----------
    claims : sequence of Claim
        Everything the check modules produced (claims, choices and observations).

    Returns
    -------
    dict
        ``status_rules``, ``sections`` (key → title, in the paper's order), ``claims`` (kind
        ``"claim"`` only: the paper's claims),
        ``choices``, ``observations``, ``not_checkable_sentences``, ``provenance``
        (:func:`provenance_table`), ``sentence_map``
        (:func:`paper_repro.sentences.sentence_map_summary`: every sentence of the paper in
        one class, the counts), ``overlap_groups``
        (:func:`paper_repro.sentences.overlap_summary`) and ``environment``.
    """
    from paper_repro.quotes import quote_table
    from paper_repro.sentences import overlap_summary, sentence_map_summary

    by_kind = {k: [c.to_dict() for c in claims if c.kind == k] for k in KINDS}
    margins = decision_margins([d for k in KINDS for d in by_kind[k]])
    for d in (d for k in KINDS for d in by_kind[k]):
        if d["id"] in margins:
            d["decision_margin"], d["fragile"] = margins[d["id"]]
    return {
        "status_rules": dict(STATUS_RULES),
        "sections": dict(quote_table().sections),
        "claims": by_kind["claim"],
        "choices": by_kind["choice"],
        "observations": by_kind["observation"],
        "not_checkable_sentences": [n.to_dict() for n in quote_table().not_checkable],
        "provenance": provenance_table(claims),
        "sentence_map": sentence_map_summary(),
        "overlap_groups": overlap_summary(by_kind["claim"]),
        "environment": environment(),
    }


def _claim_rule(claim: str, path: str) -> Rule:
    return ledger_rule(path, claim)


def diff_ledgers(
    expected: Mapping[str, Any],
    actual: Mapping[str, Any],
    *,
    subset: bool = False,
    provenance_optional: bool = True,
) -> list[str]:
    """Differences between two ledgers (as loaded from ``claims.json``), claim by claim.

    The keys in :data:`MACHINE_SPECIFIC_KEYS` (the ``environment`` block) are not
    compared, except its :data:`PROVENANCE_KEY`.  Statuses, ids, quotes and every string
    are compared exactly; numbers by :func:`paper_repro.tolerances.ledger_rule` (they are
    stored rounded to 6 significant digits, so another machine may round the other way).

    Parameters
    ----------
    expected : mapping
        The reference ledger (the committed ``figures/claims.json``).
    actual : mapping
        The rebuilt ledger.
    subset : bool
        ``actual`` comes from some check modules only (``--only``): claims of
        ``expected`` that ``actual`` lacks, and the claims' order, are not reported.
    provenance_optional : bool
        Compare ``environment.source_sha256`` only when ``expected`` has it (``False``:
        always; a committed ledger without it is then a difference).

    Returns
    -------
    list of str
        One line per difference, e.g. ``"claim thm1-eq6-line1: status, notes differ"``,
        ``"claim x: not in the committed ledger"``; empty when the ledgers agree.
    """
    out: list[str] = []
    keys = (set(expected) | set(actual)) - set(MACHINE_SPECIFIC_KEYS)
    # choices and observations are entries like claims: compared entry by entry below
    entry_lists = {"claims", "choices", "observations"}
    for key in sorted(keys - entry_lists):
        value = actual.get(key)
        if isinstance(value, Mapping) and value.get("available") is False:
            continue  # rebuilt without the paper's text: the map cannot be compared
        if subset and key in AGGREGATE_KEYS:
            continue  # built from some modules' claims only: compared in a full check
        if expected.get(key) != actual.get(key):
            out.append(f"top-level key {key!r} differs")
    if not provenance_optional or PROVENANCE_KEY in expected.get("environment", {}):
        got = expected.get("environment", {}).get(PROVENANCE_KEY, "missing")
        want = actual.get("environment", {}).get(PROVENANCE_KEY, "missing")
        if got != want:
            out.append(
                f"environment.{PROVENANCE_KEY}: the committed files were produced by other "
                f"code (committed {got[:12]}, checked-out code {want[:12]}): run "
                "python -m paper_repro and commit its outputs"
            )

    def by_id(ledger: Mapping[str, Any], which: str) -> dict[str, Mapping[str, Any]]:
        entries: dict[str, Mapping[str, Any]] = {}
        for part in sorted(entry_lists):
            claims = ledger.get(part, [] if part != "claims" else None)
            if not isinstance(claims, list) or not all(
                isinstance(c, Mapping) and "id" in c for c in claims
            ):
                out.append(f"{which} ledger: {part!r} is not a list of entries with ids")
                continue
            entries.update({str(c["id"]): c for c in claims})
        return entries

    exp, act = by_id(expected, "committed"), by_id(actual, "rebuilt")
    for cid, claim in act.items():
        if cid not in exp:
            out.append(f"claim {cid}: not in the committed ledger")
            continue
        fields = sorted(k for k in set(claim) | set(exp[cid]) if claim.get(k) != exp[cid].get(k))
        rules = functools.partial(_claim_rule, cid)
        found = {
            k: compare_json(exp[cid].get(k), claim.get(k), rules, k, rational_rule())
            for k in fields
        }
        bad = [k for k in fields if found[k]]
        if bad:
            out.append(f"claim {cid}: {', '.join(bad)} differ")
            out += [f"  {m}" for k in bad for m in found[k][:5]]
    if not subset:
        out += [
            f"claim {cid}: in the committed ledger, not produced" for cid in exp if cid not in act
        ]
        common = [cid for cid in act if cid in exp]
        if common != [cid for cid in exp if cid in act]:
            out.append("claims are in a different order")
    return out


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
    from paper_repro.sentences import sentence_map_summary

    m = sentence_map_summary()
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
    from paper_repro.quotes import quote_table

    table = quote_table()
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


def load_ledger(path: Path | str | None = None) -> dict[str, Any]:
    """The committed ledger (``figures/claims.json``) as written by :func:`write_ledger`.

    Parameters
    ----------
    path : Path or str, optional
        Default: ``figures/claims.json`` of this repository.

    Returns
    -------
    dict
        The parsed JSON (see :func:`ledger_dict`).
    """
    from paper_repro import FIGURES

    p = Path(path) if path is not None else FIGURES / "claims.json"
    return json.loads(p.read_text(encoding="utf-8"))


def verdict_table(ids: Sequence[str], ledger: Mapping[str, Any] | None = None) -> str:
    """A Markdown table of the ledger's verdicts for the claims a notebook discusses.

    Notebooks show these verdicts from the committed ledger rather than recomputing them, so
    what a reader sees there is what ``figures/CLAIMS.md`` and the report site say.

    Parameters
    ----------
    ids : sequence of str
        Claim ids, in the order to show (claims, choices or observations).
    ledger : mapping, optional
        A loaded ledger (default: :func:`load_ledger`).

    Returns
    -------
    str
        ``| claim | status | reason |`` rows.

    Raises
    ------
    KeyError
        If an id is not in the ledger (the message names it).
    """
    ledger = ledger if ledger is not None else load_ledger()
    entries = {
        c["id"]: c for part in ("claims", "choices", "observations") for c in ledger.get(part, [])
    }
    missing = [i for i in ids if i not in entries]
    if missing:
        raise KeyError(f"not in the ledger: {missing}")
    lines = ["| claim | status | reason |", "|---|---|---|"]
    for i in ids:
        c = entries[i]
        status = c["status"] if c.get("kind", "claim") == "claim" else c["kind"]
        lines.append(f"| `{i}` | {status} | {_cell(c.get('reason', ''), 200)} |")
    return "\n".join(lines) + "\n"


def write_ledger(claims: Sequence[Claim], outdir: Path) -> tuple[Path, Path]:
    """Write ``claims.json`` and ``CLAIMS.md`` into ``outdir`` atomically.

    Parameters
    ----------
    claims : sequence of Claim
        The claims to write.
    outdir : Path
        The folder (created if missing).

    Returns
    -------
    tuple of Path
        The paths of ``claims.json`` and ``CLAIMS.md``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    j = atomic_write_text(outdir / "claims.json", json.dumps(ledger_dict(claims), indent=2) + "\n")
    m = atomic_write_text(outdir / "CLAIMS.md", ledger_markdown(claims))
    return j, m
