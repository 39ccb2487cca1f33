"""Smoke tests for the fast loop (``pytest -m "not slow"``): every lagproof module is imported.

The paper_repro modules and the figure scripts (run end to end on short simulations) are
smoke-tested by ``tests/paper/test_smoke_paper.py``; the figure scripts' real runs are
exercised by ``python -m paper_repro check`` (in CI).
"""

import importlib
import importlib.util
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import lagproof

ROOT = Path(__file__).resolve().parents[1]


def _all_modules() -> list[str]:
    names = []
    for pkg in (lagproof,):
        names.append(pkg.__name__)
        names += [m.name for m in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg.__name__}.")]
    return sorted(names)


MODULES = _all_modules()


@pytest.mark.parametrize("name", MODULES)
def test_every_module_imports(name):
    mod = importlib.import_module(name)
    assert mod.__doc__, f"{name} has no module docstring"
    for public in getattr(mod, "__all__", ()):
        assert hasattr(mod, public), f"{name}.__all__ names {public!r}, which does not exist"


# The layering rule (lagproof never imports paper_repro) is tests/test_layering.py.


# --------------------------------------------------------------------------- small modules


def test_report_rendering():
    from lagproof.report import fmt, markdown_table

    assert fmt(np.float64(1 / 3), 3) == "0.333" and fmt(True) == "True" and fmt("x") == "x"
    table = markdown_table(["a", "b"], [[1.23456789, "p|q"]], digits=3)
    assert table == "| a | b |\n|---|---|\n| 1.23 | p\\|q |\n"


def test_slow_notebooks_list_names_existing_notebooks():
    # loaded by path: tests/conftest.py is also a module called "conftest"
    spec = importlib.util.spec_from_file_location("_root_conftest", ROOT / "conftest.py")
    root_conftest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(root_conftest)
    assert root_conftest.SLOW_NOTEBOOKS
    for rel in root_conftest.SLOW_NOTEBOOKS:
        assert (ROOT / rel).is_file(), rel
