"""What the ledger takes from the paper: the one module of :mod:`paper_repro.ledger` that asks.

The ledger's machinery (:mod:`~paper_repro.ledger.model`, :mod:`~paper_repro.ledger.rules`,
:mod:`~paper_repro.ledger.render`, :mod:`~paper_repro.ledger.store`) is written for a paper in
general: claims, statuses, rules, Markdown, JSON.  Where it needs a paper's content it asks
this module, and this module asks :func:`paper_repro.paper.current` which paper that is: this
repository's (:data:`paper_repro.paper.PAPER`) unless the call runs inside
:func:`paper_repro.paper.using`.  Pointing the ledger at another paper means describing it
(:class:`paper_repro.paper.Paper`), not changing this file.

What it provides
----------------
- :func:`quote_table`: the paper's quote table (here ``paper_repro/quotes.toml``, through
  :mod:`paper_repro.quotes`): quotes, sections, summaries and not-checkable sentences.
- :func:`sentence_map_summary` and :func:`overlap_summary`: the sentence map of
  :mod:`paper_repro.sentences` (every sentence of the paper in one class) and the groups of
  claims that quote overlapping words.
- :func:`checks_package`: the package whose modules are the check modules
  (here :mod:`paper_repro.checks`), found by :mod:`~paper_repro.ledger.discovery`.
- :func:`ledger_path`: where the committed ledger lives (here ``figures/claims.json``).
- :data:`SOURCE_PACKAGES` (this paper's) and :func:`source_packages`: the packages whose files
  make the outputs (hashed by :func:`paper_repro.ledger.store.source_digest`).
- :data:`DISTRIBUTIONS`: the installed distributions whose versions the ledger's
  ``environment`` block records.
- :func:`~paper_repro.tolerances.ledger_rule` and
  :func:`~paper_repro.tolerances.rational_rule` (from :mod:`paper_repro.tolerances`): how
  closely the numbers of a rebuilt ledger must agree with the committed one's.

The quote table, the sentence map and the check modules are imported when a function here is
called, not when the ledger is imported: importing :mod:`paper_repro.ledger` does not read the
quote table or the paper's text.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType
from typing import Any

from paper_repro.paper import PAPER, current
from paper_repro.tolerances import ledger_rule, rational_rule

__all__ = [
    "DISTRIBUTIONS",
    "LEDGER_FILE",
    "SOURCE_PACKAGES",
    "checks_package",
    "ledger_path",
    "ledger_rule",
    "overlap_summary",
    "quote_table",
    "rational_rule",
    "sentence_map_summary",
    "source_packages",
]

#: Distributions whose installed versions the ledger's ``environment`` block records.
DISTRIBUTIONS = (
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

#: Import names of the packages whose source computes this paper's outputs (see
#: :func:`source_packages`; :attr:`paper_repro.paper.Paper.source_packages`).
SOURCE_PACKAGES = PAPER.source_packages

#: File name of the committed ledger inside the figures folder.
LEDGER_FILE = "claims.json"


def quote_table() -> Any:
    """The current paper's quote table (:func:`paper_repro.quotes.quote_table`).

    Returns
    -------
    paper_repro.quotes.QuoteTable
        Quotes and sections by claim id, the summaries and the not-checkable sentences.
    """
    from paper_repro.quotes import quote_table as _quote_table

    return _quote_table()


def sentence_map_summary() -> dict[str, Any]:
    """The paper's sentence map, summarised (:func:`paper_repro.sentences.sentence_map_summary`).

    Returns
    -------
    dict
        Counts per class and the pending sentences, or ``available: False`` and the reason when
        the paper's text is not available.
    """
    from paper_repro.sentences import sentence_map_summary as _summary

    return _summary()


def overlap_summary(claims: Any) -> Any:
    """Groups of claims quoting overlapping words (:func:`paper_repro.sentences.overlap_summary`).

    Parameters
    ----------
    claims : sequence of mapping
        The claims of the paper as dictionaries (:meth:`paper_repro.ledger.Claim.to_dict`).

    Returns
    -------
    Any
        What :func:`paper_repro.sentences.overlap_summary` returns (JSON-serialisable).
    """
    from paper_repro.sentences import overlap_summary as _overlap

    return _overlap(claims)


def checks_package() -> ModuleType:
    """The package whose (public) modules are the check modules (:mod:`paper_repro.checks`).

    Returns
    -------
    module
        The imported package :attr:`paper_repro.paper.Paper.checks` of the current paper (its
        ``__name__`` and ``__path__`` locate the check modules).
    """
    return importlib.import_module(current().checks)


def ledger_path() -> Path:
    """Where the committed ledger lives: ``figures/claims.json`` of this repository.

    Returns
    -------
    Path
        The current paper's outputs folder (:attr:`paper_repro.paper.Paper.outputs_dir`, here
        :data:`paper_repro.FIGURES`) / :data:`LEDGER_FILE`, read when called.
    """
    return current().outputs_dir / LEDGER_FILE


def source_packages() -> list[Path]:
    """The folders of the installed packages whose source makes the current paper's outputs.

    Returns
    -------
    list of Path
        For this paper (:data:`SOURCE_PACKAGES`) ``lagproof/`` and ``paper_repro/``, in that
        order.
    """
    return [
        Path(importlib.import_module(name).__file__).parent for name in current().source_packages
    ]
