"""numpydoc docstrings on the ledger/CLI modules of ``paper_repro``: the rules of
``tests/test_docstrings.py`` (which checks every ``lagproof`` module), applied here."""

from __future__ import annotations

import pkgutil

import pytest

import paper_repro.ledger
from tests.test_docstrings import module_params, module_problems

#: paper_repro modules held to the same rule (the rest of paper_repro is paper data).  The
#: ledger is a package whose ``__init__`` only re-exports: each of its modules is checked
#: (the check covers the names a module defines, not the ones it imports).
EXTRA_MODULES = (
    "paper_repro.__main__",
    "paper_repro.check",
    "paper_repro.ledger",
    "paper_repro.ledger.discovery",
    "paper_repro.ledger.model",
    "paper_repro.ledger.paper",
    "paper_repro.ledger.render",
    "paper_repro.ledger.rules",
    "paper_repro.ledger.store",
    "paper_repro.paper",
)


def test_every_ledger_module_is_checked():
    """A module added to the ledger package is held to the rule too."""
    prefix = paper_repro.ledger.__name__ + "."
    found = {m.name for m in pkgutil.iter_modules(paper_repro.ledger.__path__, prefix)}
    assert found <= set(EXTRA_MODULES), found - set(EXTRA_MODULES)


@pytest.mark.parametrize("modname", module_params(EXTRA_MODULES))
def test_numpydoc_sections(modname):
    problems = module_problems(modname)
    assert not problems, f"{len(problems)} problem(s) in {modname}:\n" + "\n".join(problems)
