"""lagproof.config: every default typed once, read by the functions that take the setting."""

import ast
import inspect
from pathlib import Path

import pytest

import lagproof
from lagproof import config
from lagproof.scenario.model import LawSpec, RunSettings
from lagproof.simulate import simulate, simulation_settings

ROOT = Path(lagproof.__file__).parent


def test_keys_are_unique_and_documented():
    keys = [d.key for d in config.DEFAULTS]
    assert len(keys) == len(set(keys)) == len(config.defaults)
    assert all(d.why for d in config.DEFAULTS)
    assert "law.K3 = 0.5" in config.describe("law.")


def test_the_registry_is_read_only():
    with pytest.raises(TypeError):
        config.defaults["law.K3"] = 1.0  # type: ignore[index]


def test_bad_entries_are_refused():
    with pytest.raises(ValueError, match="where"):
        config.Default("K3", 0.5, "", "x")
    with pytest.raises(ValueError, match="reason"):
        config.Default("law.K3", 0.5, "", " ")


def test_dataclasses_and_signatures_take_their_defaults_from_the_registry():
    d = config.defaults
    run = RunSettings()
    for name in ("horizon", "substeps", "record_every", "fine_window", "state_bound"):
        assert getattr(run, name) == d[f"run.{name}"], name
    assert run.sample_period == d["simulate.sample_period"]
    law = LawSpec("3")
    assert (law.K3, law.coupling, law.adaptation) == (
        d["law.K3"],
        d["law.coupling"],
        d["law.adaptation"],
    )
    for fn in (simulate, simulation_settings):
        sig = inspect.signature(fn).parameters
        for name in ("rtol", "atol", "sample_period", "substeps", "record_every", "state_bound"):
            assert sig[name].default == d[f"simulate.{name}"], (fn.__name__, name)


def _literal_defaults(tree: ast.AST, names: set[str]):
    """(name, line) of every keyword default or dataclass field of ``names`` given as a literal."""
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            args = node.args
            pos = args.posonlyargs + args.args
            pairs = list(zip(pos[len(pos) - len(args.defaults) :], args.defaults, strict=True))
            pairs += [(a, v) for a, v in zip(args.kwonlyargs, args.kw_defaults, strict=True) if v]
            for a, v in pairs:
                # None is "absent" (derived or not used), not a default value
                if a.arg in names and isinstance(v, ast.Constant) and v.value is not None:
                    yield a.arg, node.lineno
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            value = node.value
            if (
                node.target.id in names
                and isinstance(value, ast.Constant)
                and value.value is not None
            ):
                yield node.target.id, node.lineno


def test_no_module_retypes_a_registered_default():
    # settings the registry owns may not get a literal default anywhere else in lagproof
    names = {"K3", "state_bound", "record_every", "horizon", "sample_period", "output_dt"}
    found = []
    for path in ROOT.rglob("*.py"):
        if path.name == "config.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += [
            f"{path.relative_to(ROOT)}:{line} {n}" for n, line in _literal_defaults(tree, names)
        ]
    assert found == []


def test_the_scanner_finds_a_literal_default():
    tree = ast.parse("def f(x, K3=0.5):\n    pass\nclass A:\n    horizon: float = 60.0\n")
    assert sorted(_literal_defaults(tree, {"K3", "horizon"})) == [("K3", 1), ("horizon", 4)]
