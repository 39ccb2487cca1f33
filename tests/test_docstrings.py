"""numpydoc docstrings on the public API, checked with :mod:`numpydoc.docscrape`.

In scope: every public (no leading ``_``) top-level function and class defined in a
``lagproof`` module (which covers every name in the ``__all__`` of ``lagproof`` and of
its subpackages, checked below); the ledger/CLI modules of ``paper_repro`` are held to
the same rules by ``tests/paper/test_docstrings_paper.py``.  Rules, per object:

* a summary line;
* functions: a ``Parameters`` section naming every parameter of the signature
  (``self``/``cls`` excluded; ``*args``/``**kwargs`` as ``*args``/``**kwargs`` or
  without stars) when there is any; a ``Returns`` section when the function returns
  something (read from the return annotation, else from a ``return <value>`` in the
  body), a ``Yields`` (or ``Returns``) section for generators and context managers;
* classes: a ``Parameters`` or ``Attributes`` section naming every constructor
  parameter when the constructor takes any.

The test is parametrised per module so a failure names the module; its message
lists every offending name with what is missing.
"""

from __future__ import annotations

import ast
import enum
import importlib
import inspect
import pkgutil
import textwrap
import warnings

import pytest
from numpydoc.docscrape import NumpyDocString

import lagproof

#: Modules whose docstrings are being rewritten on another branch: strict xfail, so the
#: suite stays green now and reports XPASS (a failure) once a rewrite lands; the
#: integrator removes the entries (and then the set) after merging.
PENDING: set[str] = set()

_NO_RETURN = {"None", "NoReturn", "Never", "typing.NoReturn", "typing.Never"}


def _modules() -> list[str]:
    names = [lagproof.__name__]
    names += [m.name for m in pkgutil.walk_packages(lagproof.__path__, prefix="lagproof.")]
    return sorted(names)


MODULES = _modules()


def _is_function_or_class(obj: object) -> bool:
    """Classes, and functions even when wrapped (``lru_cache``, ``contextmanager``)."""
    return inspect.isclass(obj) or (callable(obj) and inspect.isfunction(inspect.unwrap(obj)))


def _public_objects(modname: str) -> dict[str, object]:
    """Public top-level functions and classes defined in ``modname`` (not re-exports)."""
    mod = importlib.import_module(modname)
    out = {}
    for name, obj in vars(mod).items():
        if name.startswith("_"):
            continue
        if _is_function_or_class(obj) and getattr(obj, "__module__", None) == modname:
            out[name] = obj
    return out


def _documented(sections: list) -> set[str]:
    names = set()
    for p in sections:
        for part in p.name.split(","):
            part = part.strip()
            if part:
                names.add(part)
                names.add(part.lstrip("*"))
    return names


def _signature_params(obj: object) -> list[str] | None:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    out = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is p.VAR_POSITIONAL:
            out.append(f"*{p.name}")
        elif p.kind is p.VAR_KEYWORD:
            out.append(f"**{p.name}")
        else:
            out.append(p.name)
    return out


def _body_nodes(func: ast.AST):
    """Nodes of ``func``'s body, not descending into nested functions or classes."""
    stack = list(ast.iter_child_nodes(func))
    while stack:
        node = stack.pop()
        yield node
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda | ast.ClassDef):
            stack.extend(ast.iter_child_nodes(node))


def _returns(func) -> tuple[bool, bool]:
    """(returns a value, is a generator) for a plain function."""
    gen = inspect.isgeneratorfunction(func)
    ann = inspect.signature(func).return_annotation
    if ann is not inspect.Signature.empty:
        text = ann if isinstance(ann, str) else getattr(ann, "__name__", repr(ann))
        if text in _NO_RETURN or ann is None:
            return False, gen
        return not gen, gen
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError, SyntaxError):
        return True, gen  # cannot tell: require the section
    fdef = tree.body[0]
    value = any(
        isinstance(n, ast.Return)
        and n.value is not None
        and not (isinstance(n.value, ast.Constant) and n.value.value is None)
        for n in _body_nodes(fdef)
    )
    return value and not gen, gen


def docstring_problems(name: str, obj: object) -> list[str]:
    """What is missing from ``obj``'s docstring (empty when it follows the rules)."""
    doc = inspect.getdoc(obj)
    if not doc:
        return [f"{name}: no docstring"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            parsed = NumpyDocString(doc)
        except Exception as err:  # numpydoc's parse errors and its warnings
            return [f"{name}: docstring does not parse as numpydoc ({err})"]
    problems = []
    if not "".join(parsed["Summary"]).strip():
        problems.append(f"{name}: no summary line")
    if inspect.isclass(obj):
        if issubclass(obj, enum.Enum):
            return problems
        params = _signature_params(obj) or []
        named = [p for p in params if not p.startswith("*")]
        documented = _documented(parsed["Parameters"]) | _documented(parsed["Attributes"])
        if named and not (parsed["Parameters"] or parsed["Attributes"]):
            problems.append(f"{name}: no Parameters or Attributes section")
        else:
            missing = [p for p in named if p not in documented]
            if missing:
                problems.append(f"{name}: constructor parameters not documented: {missing}")
        return problems
    func = inspect.unwrap(obj)
    params = _signature_params(func) or []
    documented = _documented(parsed["Parameters"]) | _documented(parsed["Other Parameters"])
    if params and not parsed["Parameters"]:
        problems.append(f"{name}: no Parameters section")
    else:
        missing = [p for p in params if p not in documented and p.lstrip("*") not in documented]
        if missing:
            problems.append(f"{name}: parameters not documented: {missing}")
    value, gen = _returns(func)
    is_cm = func is not obj and gen  # e.g. a contextlib.contextmanager
    if gen or is_cm:
        if not (parsed["Yields"] or parsed["Returns"]):
            problems.append(f"{name}: no Yields section")
    elif value and not parsed["Returns"]:
        problems.append(f"{name}: no Returns section")
    return problems


def module_problems(modname: str) -> list[str]:
    """Every docstring problem of the public functions and classes of ``modname``."""
    out = []
    for name, obj in sorted(_public_objects(modname).items()):
        out += docstring_problems(f"{modname}.{name}", obj)
    return out


def module_params(modules) -> list:
    """The modules as parameters, those in PENDING as strict expected failures."""
    return [
        pytest.param(
            m,
            marks=pytest.mark.xfail(
                strict=True, reason="docstrings being rewritten on another branch"
            ),
        )
        if m in PENDING
        else m
        for m in modules
    ]


@pytest.mark.parametrize("modname", module_params(MODULES))
def test_numpydoc_sections(modname):
    problems = module_problems(modname)
    assert not problems, f"{len(problems)} problem(s) in {modname}:\n" + "\n".join(problems)


def test_pending_modules_exist():
    assert not PENDING - set(MODULES), PENDING - set(MODULES)


@pytest.mark.parametrize("package", ["lagproof", "lagproof.proofs"])
def test_all_names_are_checked(package):
    """Every function/class in a package's ``__all__`` is checked in its defining module."""
    pkg = importlib.import_module(package)
    for name in pkg.__all__:
        obj = getattr(pkg, name)
        if _is_function_or_class(obj):
            assert obj.__module__ in MODULES, f"{package}.{name} from {obj.__module__}"
            assert name in _public_objects(obj.__module__), f"{package}.{name} not walked"


def _example(a: int, *args: int, b: str = "", **kw: int) -> int:
    """Summary.

    Parameters
    ----------
    a, *args : int
        Numbers.
    b : str
        Text.
    **kw : int
        More.

    Returns
    -------
    int
        Something.
    """
    return a


def test_checker_accepts_and_rejects():
    """The checker itself: a complete docstring passes, each omission is reported."""
    assert docstring_problems("ok", _example) == []

    def no_returns(a):
        """Summary.

        Parameters
        ----------
        a : int
            A.
        """
        return a

    def no_params(a, b) -> None:
        """Summary.

        Parameters
        ----------
        a : int
            A.
        """

    def gen():
        """Summary."""
        yield 1

    class NoAttrs:
        """Summary."""

        def __init__(self, x):
            self.x = x

    assert docstring_problems("f", no_returns) == ["f: no Returns section"]
    assert docstring_problems("f", no_params) == ["f: parameters not documented: ['b']"]
    assert docstring_problems("f", gen) == ["f: no Yields section"]
    assert docstring_problems("C", NoAttrs) == ["C: no Parameters or Attributes section"]
    assert docstring_problems("f", lambda: 1) == ["f: no docstring"]
