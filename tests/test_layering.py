"""Layering: ``lagproof`` is the general library and never imports ``paper_repro``.

Every module under ``lagproof/`` is parsed (not imported) and its whole syntax tree is
walked, so imports inside functions, classes, ``try`` and ``if TYPE_CHECKING`` blocks
count as much as top-level ones.  Flagged:

* ``import paper_repro...`` and ``from paper_repro... import ...``;
* a call of ``importlib.import_module``, ``__import__``, ``importlib.util.find_spec``
  (however it is spelled: attribute or bare name) with an argument containing the
  string ``paper_repro`` as a whole name (literal, concatenation or f-string part).

Not flagged: mentions in docstrings and comments (the library may *say* where the
paper lives), and module names computed from variables at run time (not decidable
statically; none exist in the library).

The directory scanned is the ``lagproof`` package next to this ``tests/`` folder, or
``$LAGPROOF_LAYERING_ROOT`` when set (e.g. ``LAGPROOF_LAYERING_ROOT=/old/checkout/lagproof``
to see the test fail on a tree that still imports the paper).
"""

from __future__ import annotations

import ast
import os
import re
from pathlib import Path

import pytest

#: The package the library must not depend on.
FORBIDDEN = "paper_repro"
#: ``paper_repro`` as a whole dotted-name component (not ``paper_reproduction``).
_FORBIDDEN_RE = re.compile(r"(?<![\w])paper_repro(?![\w])")
#: Callables that import a module named by a string.
_IMPORT_CALLS = frozenset({"import_module", "__import__", "find_spec"})
#: Modules the scan must see (so that an empty or wrong directory cannot pass).
_MUST_SEE = ("__init__.py", "models.py", "proofs/theorem2.py", "proofs/corroborate.py")


def _root() -> Path:
    env = os.environ.get("LAGPROOF_LAYERING_ROOT")
    return Path(env) if env else Path(__file__).resolve().parents[1] / "lagproof"


def _is_forbidden_module(name: str | None) -> bool:
    return name is not None and (name == FORBIDDEN or name.startswith(FORBIDDEN + "."))


def _call_name(func: ast.expr) -> str | None:
    if isinstance(func, ast.Name):
        return func.id
    if isinstance(func, ast.Attribute):
        return func.attr
    return None


def _strings(node: ast.AST):
    """Every string constant inside ``node`` (literals, ``+`` operands, f-string parts)."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
            yield sub.value


def layering_violations(source: str, filename: str = "<string>") -> list[str]:
    """``file:line: what`` for every import of ``paper_repro`` in ``source``.

    Parameters
    ----------
    source : str
        Python source text.
    filename : str
        Used in the messages (and by ``ast.parse`` for syntax errors).

    Returns
    -------
    list of str
        Empty when the source does not import ``paper_repro``.
    """
    tree = ast.parse(source, filename=filename)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [
                f"{filename}:{node.lineno}: import {a.name}"
                for a in node.names
                if _is_forbidden_module(a.name)
            ]
        elif isinstance(node, ast.ImportFrom):
            # relative imports (level > 0) resolve inside lagproof and cannot reach it
            if node.level == 0 and _is_forbidden_module(node.module):
                out.append(f"{filename}:{node.lineno}: from {node.module} import ...")
        elif isinstance(node, ast.Call) and _call_name(node.func) in _IMPORT_CALLS:
            args = [*node.args, *(k.value for k in node.keywords)]
            if any(_FORBIDDEN_RE.search(s) for a in args for s in _strings(a)):
                out.append(f"{filename}:{node.lineno}: {_call_name(node.func)}(...paper_repro...)")
    return out


# --------------------------------------------------------------- the library itself
def test_lagproof_does_not_import_paper_repro():
    root = _root()
    files = sorted(root.rglob("*.py"))
    seen = {p.relative_to(root).as_posix() for p in files}
    missing = [m for m in _MUST_SEE if m not in seen]
    assert not missing, f"{root} is not the lagproof package (missing {missing})"
    bad = [v for p in files for v in layering_violations(p.read_text("utf-8"), str(p))]
    assert not bad, "lagproof must not import paper_repro:\n" + "\n".join(bad)


# --------------------------------------------------------------- the scanner can fail
FLAGGED = {
    "plain import": "import paper_repro\n",
    "dotted import with alias": "import numpy, paper_repro.data as d\n",
    "from import": "from paper_repro.data import EXAMPLE2\n",
    # the pattern lagproof/proofs/theorem2.py had: a lazy import inside a general function
    "lazy import in a function": (
        "def _example2_HP():\n"
        '    """H and P of Example 2."""\n'
        "    from paper_repro.data import EXAMPLE2, H_PRINTED\n"
        "\n"
        '    return H_PRINTED, EXAMPLE2["P_scale"]\n'
    ),
    "import in a method": "class C:\n    def m(self):\n        import paper_repro.examples\n",
    "guarded import": "try:\n    import paper_repro\nexcept ImportError:\n    pass\n",
    "type-checking import": (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n"
        "    from paper_repro.ledger import Claim\n"
    ),
    "importlib.import_module": "import importlib\nimportlib.import_module('paper_repro.data')\n",
    "bare import_module": "from importlib import import_module\nimport_module('paper_repro')\n",
    "__import__": "def f():\n    return __import__('paper_repro.examples')\n",
    "keyword argument": "import importlib\nimportlib.import_module(name='paper_repro')\n",
    "concatenated name": "import importlib\nimportlib.import_module('paper_repro' + '.data')\n",
    "f-string name": "import importlib\nx = 'data'\nimportlib.import_module(f'paper_repro.{x}')\n",
    "find_spec": "import importlib.util\nimportlib.util.find_spec('paper_repro')\n",
}

CLEAN = {
    "docstring mention": '"""Built from ``paper_repro.data`` by the caller."""\nimport numpy\n',
    "comment mention": "# paper_repro builds the examples\nx = 1\n",
    "library import": "from lagproof.models import planar_arm\n",
    "similar name": "import paper_reproduction\nfrom paper_repro_extra import y\n",
    "relative import": "from .paper_repro import x\n",
    "string not imported": "label = 'paper_repro'\n",
    "other module by importlib": "import importlib\nimportlib.import_module('lagproof.lmi')\n",
}


@pytest.mark.parametrize("name", sorted(FLAGGED))
def test_scanner_flags(name):
    found = layering_violations(FLAGGED[name], name)
    assert len(found) == 1, found
    assert found[0].startswith(f"{name}:")


@pytest.mark.parametrize("name", sorted(CLEAN))
def test_scanner_passes(name):
    assert layering_violations(CLEAN[name], name) == []


def test_scanner_reports_every_violation_with_its_line():
    src = "import os\nfrom paper_repro import data\n\ndef f():\n    import paper_repro.examples\n"
    assert layering_violations(src, "m.py") == [
        "m.py:2: from paper_repro import ...",
        "m.py:5: import paper_repro.examples",
    ]


def test_root_override_is_checked(tmp_path, monkeypatch):
    """A tree with a lazy paper import fails the real test (run on a synthetic package)."""
    for rel in _MUST_SEE:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("import numpy\n")
    (tmp_path / "proofs/theorem2.py").write_text(FLAGGED["lazy import in a function"])
    monkeypatch.setenv("LAGPROOF_LAYERING_ROOT", str(tmp_path))
    with pytest.raises(AssertionError, match=r"theorem2\.py:3: from paper_repro\.data"):
        test_lagproof_does_not_import_paper_repro()
    (tmp_path / "proofs/theorem2.py").write_text("import numpy\n")
    test_lagproof_does_not_import_paper_repro()
    monkeypatch.setenv("LAGPROOF_LAYERING_ROOT", str(tmp_path / "proofs"))
    with pytest.raises(AssertionError, match="is not the lagproof package"):
        test_lagproof_does_not_import_paper_repro()


# --------------------------------------------------------------- no import cycles
def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the ``lagproof`` modules it imports anywhere (function-level included).

    ``from lagproof.x import y`` counts as an import of ``lagproof.x.y`` when that is a
    module, else of ``lagproof.x``; a name is resolved to the longest module prefix.
    """
    pkg = root.name
    mods: dict[str, Path] = {}
    for f in sorted(root.rglob("*.py")):
        parts = (pkg, *f.relative_to(root).with_suffix("").parts)
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = f

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, f in mods.items():
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"), filename=str(f))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                targets = [
                    f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in mods else node.module
                    for a in node.names
                ]
            for t in targets:
                if t == pkg or t.startswith(pkg + "."):
                    r = resolve(t)
                    if r is not None and r != m:
                        graph[m].add(r)
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_lagproof_has_no_import_cycle():
    """No two lagproof modules import each other, directly or through others, counting
    imports inside functions (a lazy import is still a dependency)."""
    graph = import_graph(_root())
    assert len(graph) > 40
    assert import_cycles(graph) == []


def test_the_cycle_scanner_finds_a_function_level_cycle(tmp_path):
    pkg = tmp_path / "toy"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from toy.b import f\n")
    (pkg / "b.py").write_text("def f():\n    from toy import a\n")
    (pkg / "c.py").write_text("import toy.a\n")
    assert import_cycles(import_graph(pkg)) == [["toy.a", "toy.b"]]


# --------------------------------------------------------------- the library's tests
#: Files the scan of the library tests must see (so that a wrong folder cannot pass).
_MUST_SEE_TESTS = ("conftest.py", "test_layering.py", "test_models.py")


def test_library_tests_do_not_import_the_paper():
    """The library's tests (``tests/*.py``) run without ``paper_repro``: none imports it,
    at any nesting level (function-level and guarded imports included).

    The paper's tests live in ``tests/paper/``; ``tests/fixtures/`` holds packages, not
    tests; neither is scanned.  The scan is the syntax tree's (:func:`layering_violations`),
    so mentions in strings and docstrings (this file's examples above) do not count.
    """
    folder = Path(__file__).resolve().parent
    files = sorted(p for p in folder.glob("*.py") if p.is_file())
    missing = [m for m in _MUST_SEE_TESTS if not (folder / m).is_file()]
    assert not missing, f"{folder} is not the tests folder (missing {missing})"
    bad = [
        v
        for p in files
        for v in layering_violations(p.read_text("utf-8"), p.relative_to(folder.parent).as_posix())
    ]
    assert not bad, (
        "the library tests must not import paper_repro (move paper tests to tests/paper/):\n"
        + "\n".join(bad)
    )


def test_no_package_attribute_hides_a_submodule():
    """``lagproof.X.name`` is the submodule ``name`` whenever one exists (a function of the
    same name re-exported by the package would hide it: ``lagproof.lmi.phi`` did)."""
    import importlib
    import pkgutil
    import types

    import lagproof

    hidden = []
    packages = [lagproof] + [
        importlib.import_module(m.name)
        for m in pkgutil.walk_packages(lagproof.__path__, "lagproof.")
        if m.ispkg
    ]
    for pkg in packages:
        for sub in pkgutil.iter_modules(pkg.__path__):
            importlib.import_module(f"{pkg.__name__}.{sub.name}")
            if not isinstance(getattr(pkg, sub.name, None), types.ModuleType):
                hidden.append(f"{pkg.__name__}.{sub.name}")
    assert hidden == []
