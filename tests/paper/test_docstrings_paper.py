"""numpydoc docstrings on the ledger/CLI modules of ``paper_repro``: the rules of
``tests/test_docstrings.py`` (which checks every ``lagproof`` module), applied here."""

from __future__ import annotations

import pytest

from tests.test_docstrings import module_params, module_problems

#: paper_repro modules held to the same rule (the rest of paper_repro is paper data).
EXTRA_MODULES = ("paper_repro.__main__", "paper_repro.check", "paper_repro.ledger")


@pytest.mark.parametrize("modname", module_params(EXTRA_MODULES))
def test_numpydoc_sections(modname):
    problems = module_problems(modname)
    assert not problems, f"{len(problems)} problem(s) in {modname}:\n" + "\n".join(problems)
