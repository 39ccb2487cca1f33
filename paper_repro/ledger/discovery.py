"""Finding the paper's check modules, running them, and collecting their claims.

A *check module* is a public module of the checks package (for this paper
:mod:`paper_repro.checks`; the current paper's, named by
:func:`paper_repro.ledger.paper.checks_package`) defining ``claims()``, which returns a
list of :class:`~paper_repro.ledger.model.Claim`.  This module

- finds them (:func:`check_module_names`: short names, as ``--only`` accepts them);
- runs each in its own provenance scope (:func:`~paper_repro.ledger.model.claim_scope`), in
  this process (:func:`collect_claims`) or in a worker (:func:`module_claims`, whose result
  :func:`collect_claims` takes as ``precomputed``);
- re-runs the modules whose claims read a choice of the suite at the ends of its accepted
  range (:func:`sensitivity_runs`);
- applies the status rules of :mod:`paper_repro.ledger.rules` and attaches the quote table,
  giving the ledger's entries in the paper's order.

It remembers which claim ids each module produced at the defaults (for the sensitivity
re-runs); nothing else is kept between calls.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from lagproof import provenance as _pv
from paper_repro.ledger import paper as _paper
from paper_repro.ledger.model import Claim, attach_quotes, claim_scope
from paper_repro.ledger.rules import (
    apply_chain_rule,
    apply_provenance_rule,
    apply_sensitivity_rule,
    summary_claims,
)

__all__ = ["check_module_names", "collect_claims", "module_claims", "sensitivity_runs"]

#: Claim ids each check module produced at the defaults (filled by _module_claims).
_MODULE_IDS: dict[str, tuple[str, ...]] = {}


def _check_modules() -> list[str]:
    """Full names of the check modules: the public modules of the checks package, sorted."""
    checks = _paper.checks_package()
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


def _module_claims(name: str) -> list[Claim]:
    """Run one check module (full name) in its own provenance scope; remember its ids."""
    with claim_scope():
        out = list(importlib.import_module(name).claims())
    if not _pv.current_overrides():
        _MODULE_IDS[name] = tuple(c.id for c in out)
    return out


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
