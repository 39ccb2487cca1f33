"""The ledger's model: claim records, the verdict vocabulary, decisions.

The types and words every other module of :mod:`paper_repro.ledger` builds on, written for a
paper in general (this paper's quote table comes from :mod:`paper_repro.ledger.paper`):

- the vocabulary: :data:`STATUSES` (best to worst), :data:`STATUS_RULES` (the rules' text, the
  head of ``CLAIMS.md``), :data:`KINDS` (claim, choice, observation) and :data:`SCOPE_KINDS`;
- the records: :class:`Claim` (a claim with what was computed and its computed status) and
  :class:`Reading` (one reading of an ambiguous claim); :func:`first_sentence` gives a claim
  its one-line ``reason``, and :func:`attach_quotes` its quote and section from the quote
  table;
- provenance by construction: inside :func:`claim_scope`, every :class:`Claim` built takes
  the corrections and choices its computation recorded (:mod:`lagproof.provenance`);
- verdicts and decisions: :func:`verdict` maps a check's boolean outcome to a status;
  :func:`decision` records a threshold comparison with its decision margin, and
  :func:`decisions_of` finds such records in a claim's value.

Nothing here runs a check module or applies a status rule (:mod:`paper_repro.ledger.rules`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from lagproof import provenance as _pv
from paper_repro.ledger import paper as _paper

__all__ = [
    "DECISION_REL_ERROR",
    "KINDS",
    "RELATIONS",
    "SCOPE_KINDS",
    "STATUSES",
    "STATUS_RULES",
    "Claim",
    "Reading",
    "attach_quotes",
    "claim_scope",
    "decision",
    "decisions_of",
    "first_sentence",
    "verdict",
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
    "implements it, lagproof.provenance; never declared) is not reproduced; and a refutation "
    "computed on a corrected form refutes that form only: unless a reading of the printed form "
    "is itself refuted, the sentence is not_reproduced",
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
        Ids of the claims this one rests on (the chain rule of
        :func:`~paper_repro.ledger.rules.apply_chain_rule`).
    kind : str
        ``"claim"`` (a claim of the paper), ``"choice"`` (what we had to choose because the
        paper is silent) or ``"observation"`` (a finding no sentence asks for).
    quantitative : bool
        The statement is quantitative (e.g. convergence judged from a measured residual); only
        such claims may be ``partially_reproduced``.
    uses : sequence of str or None
        Names of the :mod:`lagproof.provenance` corrections and choices the claim's
        computation used.  Leave it None: it is then collected from what the computation
        recorded (:func:`claim_scope`), and
        :func:`~paper_repro.ledger.rules.apply_provenance_rule` derives the status from it;
        ``dataclasses.replace`` keeps it.
    reads : sequence of str or None
        The choices among ``uses`` whose value the computation read (and so can be
        re-evaluated at other values); collected like ``uses``.  A used choice it did not
        read was held at its default (:attr:`lagproof.provenance.Choice.held`).
    sensitivity : dict or None
        Set by :func:`~paper_repro.ledger.rules.apply_sensitivity_rule`: the status at each
        end of each read choice's accepted range, and the status at the defaults.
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
    table = table or _paper.quote_table()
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
    they used.  :func:`~paper_repro.ledger.discovery.collect_claims` runs each check module
    in its own scope.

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
