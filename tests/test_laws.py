"""Tests for lagproof.laws: the open law registry (entry points), and a plugin law from a
package outside lagproof run through simulate, montecarlo and sweep with no edit to lagproof.

The plugin is the fixture package ``tests/fixtures/toylaw`` (a ``toylaw`` module and its
``toylaw-0.1.0.dist-info`` with ``entry_points.txt``, as pip installs a package): putting its
folder on ``sys.path`` (``PYTHONPATH`` for a subprocess) installs it for
:func:`importlib.metadata.entry_points`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lagproof import laws
from lagproof.controllers import Eq3Law, Eq12Law, Eq14Law
from lagproof.laws import ENTRY_POINT_GROUP, LawPlugin, get_law, law_names, registry
from lagproof.nominal import run_nominal, write_nominal
from lagproof.robustness import monte_carlo
from lagproof.scenario import load_scenario
from lagproof.scenario.model import LawSpec, PerturbationRanges

ROOT = Path(__file__).resolve().parents[1]
TOY = ROOT / "tests" / "fixtures" / "toylaw"
EX1 = ROOT / "scenarios" / "example1.toml"


@pytest.fixture
def toy_installed(monkeypatch):
    """The toy plugin package on sys.path, the registry re-read (and restored after)."""
    monkeypatch.syspath_prepend(str(TOY))
    registry.cache_clear()
    yield
    monkeypatch.undo()
    sys.modules.pop("toylaw", None)
    registry.cache_clear()


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(TOY), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["TQDM_DISABLE"] = "1"
    return env


def test_lagproof_registers_its_own_laws_as_entry_points():
    from importlib.metadata import entry_points

    names = {ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)}
    assert {"3", "12", "14"} <= names
    assert law_names()[:3] == ("3", "12", "14")
    assert get_law("3").family == get_law("12").family == "eq3"
    assert get_law("14").estimates == "parameters" and not get_law("14").uses_model
    assert get_law("3").measures == Eq3Law.INFORMATION_NEEDED


def test_unknown_law_names_the_registered_ones_and_the_closest():
    with pytest.raises(ValueError, match=r"registered laws 3, 12, 14.*did you mean '12'"):
        get_law("12a")
    with pytest.raises(ValueError, match="registered laws"):
        LawSpec(equation="toy-pid")


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"name": ""}, "non-empty"),
        ({"build": 3}, "callable"),
        ({"parameters": ("coupling",)}, "reserved"),
        ({"required": ("kp",)}, "not declared"),
        ({"estimates": "states"}, "estimates"),
        ({"family": "f"}, "both family and stack"),
    ],
)
def test_plugin_declarations_are_validated(kw, message):
    base = {"name": "x", "title": "x", "build": lambda spec, R: None}
    with pytest.raises(ValueError, match=message):
        LawPlugin(**{**base, **kw})


def test_builtin_specs_build_the_paper_laws():
    sc = load_scenario(EX1, require_gains=False)
    assert isinstance(sc.law_spec().build(1), Eq3Law)
    assert isinstance(sc.law_spec("12").build(2), Eq12Law)
    with pytest.raises(ValueError, match=r"law \(14\) needs \[law\]\.c1, \[law\]\.Gamma"):
        sc.law_spec("14")
    spec = replace(sc.law_spec(), c1=0.7, Gamma=8.0).with_equation("14")
    assert isinstance(spec.build(1), Eq14Law)


def test_a_plugin_that_returns_no_control_law_is_refused(toy_installed):
    import toylaw

    bad = replace(toylaw.TOY_PID, build=lambda spec, R: "not a law")
    registry()["toy-pid"] = bad
    spec = LawSpec(equation="toy-pid", params=(("kp", 1.0), ("kd", 1.0), ("ki", 1.0)))
    with pytest.raises(TypeError, match="not a ControlLaw"):
        spec.build(1)


def test_a_broken_entry_point_is_named(monkeypatch, tmp_path):
    dist = tmp_path / "broken-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\nbad = os:sep\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    registry.cache_clear()
    try:
        with pytest.raises(laws.RegistryError, match="bad = 'os:sep' is a str, not a"):
            registry()
    finally:
        monkeypatch.undo()
        registry.cache_clear()


def test_the_toy_plugin_runs_in_the_monte_carlo_beside_law_3(toy_installed):
    sc = load_scenario(TOY / "toy_example1.toml", require_gains=False)
    assert "toy-pid" in law_names()
    st = replace(sc.settings, horizon=0.2, fine_window=0.1, segment=0.2)
    setup = sc.setup(None, st)
    assert setup.law.equation == "toy-pid" and dict(setup.law.params)["kp"] == 25.0
    res = monte_carlo(setup, PerturbationRanges(), 1, laws=["toy-pid", "3"], seed=0)
    by = {r["law"]: r for r in res.rows}
    assert set(by) == {"toy-pid", "3"}
    assert all(r["status"] in ("ok", "not_settled") for r in res.rows)
    assert res.corrections["toy-pid"] == ()  # the plugin law corrects nothing printed
    # one run of the simulate command's engine = the Monte Carlo's unperturbed replica
    run = run_nominal(setup, sc.name)
    for k in ("residual_q", "residual_dq", "chattering_tv", "chattering_hf"):
        assert getattr(run.metrics, k) == pytest.approx(by["toy-pid"][k], rel=1e-9), k
    assert run.metrics.peak_torque <= by["toy-pid"]["peak_torque"] * (1 + 1e-12)


def test_run_nominal_writes_self_describing_files(tmp_path):
    import pyarrow.parquet as pq

    sc = load_scenario(EX1, require_gains=False)
    st = replace(sc.settings, horizon=0.2, fine_window=0.1, segment=0.2, record_every=10)
    run = run_nominal(sc.setup(None, st), sc.name)
    paths = write_nominal(run, tmp_path / "out", plot=False)  # the plot: the CLI test's
    assert sorted(p.name for p in paths) == ["metrics.json", "trajectory.parquet"]
    t = pq.read_table(tmp_path / "out" / "trajectory.parquet")
    assert t.schema.field("q").metadata[b"unit"] == b"rad"
    assert t.schema.metadata[b"scenario"] == b"example1"
    assert t.num_rows == len(run.result.t) * sc.N * sc.n
    assert set(t.column("agent").to_pylist()) == {1, 2, 3, 4}  # 1-based, as the paper
    doc = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert doc["law"] == "3" and doc["status"] in ("ok", "not_settled")
    assert doc["corrections"] == ["eq3-compact-coupling", "eq9-rate-adaptation"]
    assert doc["written"].endswith("+00:00")  # ISO 8601, UTC
    assert not list((tmp_path / "out").glob("*.tmp"))
    q = t.column("q").to_numpy().reshape(run.result.q.shape)
    assert np.array_equal(q, run.result.q)


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "lagproof", *args],
        capture_output=True,
        text=True,
        env=_env(),
        cwd=cwd,
        timeout=240,
    )


@pytest.mark.slow
def test_the_toy_plugin_through_simulate_montecarlo_and_sweep(tmp_path):
    """The acceptance test of the registry: no edit to lagproof, three commands."""
    scen = TOY / "toy_example1.toml"
    p = _cli("simulate", str(scen), "--out", str(tmp_path / "sim"), "--horizon", "1")
    assert p.returncode == 0, p.stderr
    assert "law (toy-pid)" in p.stdout
    assert json.loads((tmp_path / "sim" / "metrics.json").read_text())["law"] == "toy-pid"
    p = _cli(
        "montecarlo", str(scen), "--replicas", "2", "--horizon", "1", "--out",
        str(tmp_path / "mc"),
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    summary = json.loads((tmp_path / "mc" / "summary.json").read_text())
    assert sum(summary["laws"]["toy-pid"]["counts"].values()) == 2
    p = _cli("sweep", str(TOY / "sweep_toy.toml"), "--out", str(tmp_path / "sw"), "--no-progress")
    assert p.returncode == 0, p.stderr
    import pyarrow.parquet as pq

    rows = pq.read_table(tmp_path / "sw" / "results.parquet").to_pylist()
    assert {(r["task"], r["law"], r["status"]) for r in rows} == {
        ("simulate", "toy-pid", "done"),
        ("montecarlo", "toy-pid", "done"),
    }


@pytest.mark.slow
def test_without_the_plugin_its_scenario_is_bad_input(tmp_path):
    env = {k: v for k, v in _env().items() if k != "PYTHONPATH"}
    p = subprocess.run(
        [sys.executable, "-m", "lagproof", "simulate", str(TOY / "toy_example1.toml"),
         "--out", str(tmp_path / "o")],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert p.returncode == 2
    assert "registered laws 3, 12, 14" in p.stderr and "'toy-pid'" in p.stderr
    assert not (tmp_path / "o").exists()


def test_simulate_command_refuses_bad_input_before_work(tmp_path, capsys):
    from lagproof.__main__ import main

    (tmp_path / "file").write_text("x")
    assert main(["simulate", str(EX1), "--out", str(tmp_path / "file")]) == 2
    assert main(["simulate", str(EX1), "--out", str(tmp_path / "p"), "--horizon", "-1"]) == 2
    assert main(["simulate", str(EX1), "--out", str(tmp_path / "p"), "--law", "4"]) == 2
    assert "did you mean '14'" in capsys.readouterr().err
    assert main(["simulate", str(EX1), "--out", str(tmp_path / "p"), "--horizon", "1e9"]) == 2
    assert "the run needs" in capsys.readouterr().err  # the estimate, before any work
    assert not (tmp_path / "p").exists()


@pytest.mark.slow
def test_simulate_command_writes_and_reports_divergence(tmp_path, capsys):
    from lagproof.__main__ import main

    out = tmp_path / "o"
    assert main(["simulate", str(EX1), "--out", str(out), "--horizon", "0.2"]) == 0
    assert (out / "trajectory.parquet").exists() and (out / "tracking.png").exists()
    assert "estimate" in capsys.readouterr().out
    # a closed loop beyond the state bound: exit 1, metrics.json says where
    bad = tmp_path / "blow.toml"
    bad.write_text(EX1.read_text().replace("settle_q = 0.05", "settle_q = 0.05\nstate_bound = 0.5"))
    assert main(["simulate", str(bad), "--out", str(tmp_path / "b"), "--horizon", "0.2"]) == 1
    doc = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert doc["status"] == "diverged" and "agent" in doc["message"] and doc["metrics"] is None
    assert not (tmp_path / "b" / "trajectory.parquet").exists()
