"""The claims ledger: every claim of the paper, what was computed, and a computed status.

This package owns the ledger.  Claims are produced by *check modules* in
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

Modules
-------
Every name is importable from here (``from paper_repro.ledger import Claim``); it is defined in
one of these modules, in dependency order (each imports only those above it):

- :mod:`~paper_repro.ledger.paper`: what the ledger takes from this paper (quote table,
  sentence map, where the check modules and the committed ledger are, which sources and
  distributions make the outputs, the tolerances for comparing numbers), in one place;
- :mod:`~paper_repro.ledger.model`: the vocabulary (:data:`STATUSES`, :data:`STATUS_RULES`,
  :data:`KINDS`, :data:`SCOPE_KINDS`), :class:`Claim` and :class:`Reading`,
  :func:`claim_scope`, :func:`verdict`, :func:`decision` and :func:`decisions_of`,
  :func:`first_sentence`, :func:`attach_quotes`;
- :mod:`~paper_repro.ledger.rules`: the status rules (:func:`apply_provenance_rule`,
  :func:`apply_sensitivity_rule`, :func:`apply_chain_rule`, :func:`summary_claims`) and
  :func:`decision_margins`;
- :mod:`~paper_repro.ledger.render`: Markdown (:func:`ledger_markdown`, :func:`errata_rows`,
  :func:`provenance_table`);
- :mod:`~paper_repro.ledger.store`: the files (:func:`ledger_dict`, :func:`write_ledger`,
  :func:`load_ledger`, :func:`verdict_table`, :func:`diff_ledgers`, :func:`environment`,
  :func:`source_digest`);
- :mod:`~paper_repro.ledger.discovery`: finding and running the check modules
  (:func:`check_module_names`, :func:`collect_claims`, :func:`module_claims`,
  :func:`sensitivity_runs`).

``model``, ``rules``, ``render`` and ``store`` are written for a paper in general;
:mod:`~paper_repro.ledger.paper` is where they ask for the paper's content, and it asks
:func:`paper_repro.paper.current` which paper that is (this one, :data:`paper_repro.paper.PAPER`,
unless the call runs inside :func:`paper_repro.paper.using`).
"""

from paper_repro.ledger.discovery import (
    check_module_names,
    collect_claims,
    module_claims,
    sensitivity_runs,  # noqa: F401 (public, not in __all__)
)
from paper_repro.ledger.model import (
    DECISION_REL_ERROR,  # noqa: F401 (public, not in __all__)
    KINDS,
    RELATIONS,  # noqa: F401 (public, not in __all__)
    SCOPE_KINDS,
    STATUS_RULES,
    STATUSES,
    Claim,
    Reading,
    attach_quotes,
    claim_scope,
    decision,
    decisions_of,
    first_sentence,  # noqa: F401 (public, not in __all__)
    verdict,
)
from paper_repro.ledger.render import errata_rows, ledger_markdown, provenance_table
from paper_repro.ledger.rules import (
    apply_chain_rule,
    apply_provenance_rule,
    apply_sensitivity_rule,  # noqa: F401 (public, not in __all__)
    decision_margins,
    summary_claims,
)
from paper_repro.ledger.store import (
    AGGREGATE_KEYS,  # noqa: F401 (public, not in __all__)
    MACHINE_SPECIFIC_KEYS,
    PROVENANCE_KEY,  # noqa: F401 (public, not in __all__)
    SOURCE_SUFFIXES,  # noqa: F401 (public, not in __all__)
    diff_ledgers,
    environment,
    ledger_dict,
    load_ledger,
    source_digest,
    verdict_table,
    write_ledger,
)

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
