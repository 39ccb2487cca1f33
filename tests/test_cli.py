"""Tests for ``python -m lagproof certify`` (scenario TOML -> exact certificate, --check)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lagproof.__main__ import load_scenario, main
from paper_repro import ROOT

SCEN = ROOT / "scenarios"

EXAMPLE = """
[graph]
N = 4
edges = [[0, 1], [0, 2], [4, 2], [2, 3], [1, 4], [3, 4]]

[gains]
n = 2
K1 = { scale = 0.08, values = [1.4, 0.76] }
K2 = { scale = 0.12, values = [0.98, 0.86] }
beta = { scale = 2.5, values = [0.97, 1.2] }
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_example1_certify_and_check(tmp_path, capsys):
    out = tmp_path / "cert.json"
    assert main(["certify", str(SCEN / "example1.toml"), "--out", str(out)]) == 0
    assert "PROVEN" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["format"] == "lagproof-certificate-1"
    assert all("/" in x or x.lstrip("-").isdigit() for r in data["P"] for x in r)
    assert main(["certify", "--check", str(out)]) == 0
    assert "valid" in capsys.readouterr().out
    # tampering with the claimed margin makes the check fail
    data["margin_lower_bound"] = "1/10"
    out.write_text(json.dumps(data))
    assert main(["certify", "--check", str(out)]) == 1
    assert "INVALID" in capsys.readouterr().out


def test_printed_P_scenario_is_refuted(capsys):
    assert main(["certify", str(SCEN / "example1_printed_P.toml")]) == 1
    text = capsys.readouterr().out
    assert "NOT PROVEN" in text and "refutation of Phi" in text


def test_infeasible_gains_exit_1_with_refutation(tmp_path, capsys):
    text = EXAMPLE.replace("{ scale = 0.08, values = [1.4, 0.76] }", "[2.0, 2.0]")
    text = text.replace("{ scale = 2.5, values = [0.97, 1.2] }", "[0.5, 0.5]")
    assert main(["certify", str(_write(tmp_path, text))]) == 1
    out = capsys.readouterr().out
    assert "looks infeasible" in out and "refutation of Phi" in out


def test_scenario_models_agree():
    a = load_scenario(SCEN / "example1.toml")
    b = load_scenario(SCEN / "example1_printed_P.toml")
    assert a.graph == b.graph  # the edge list is the printed H
    assert a.problem.K1 == b.problem.K1 and a.problem.beta == b.problem.beta
    assert b.P is not None and a.P is None


def test_larger_scenario_subprocess(tmp_path):
    out = tmp_path / "n16.json"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "lagproof",
            "certify",
            str(SCEN / "network16.toml"),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd="/",
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = subprocess.run(
        [sys.executable, "-m", "lagproof", "certify", "--check", str(out)],
        capture_output=True,
        text=True,
        cwd="/",
    )
    assert proc.returncode == 0 and "valid" in proc.stdout


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.replace("n = 2", "n = 2\nK4 = 1"), "unknown key(s) ['K4'] in [gains]"),
        (
            lambda s: s.replace("K2 = { scale = 0.12, values = [0.98, 0.86] }\n", ""),
            "[gains].K2 is required",
        ),
        (lambda s: s.replace("[0.98, 0.86]", "[0.98, -0.86]"), "[gains].K2.values: gains must be"),
        (lambda s: s.replace("[0.98, 0.86]", "[0.98]"), "[gains].K2.values: per-joint"),
        (lambda s: s + '\n[lmi]\nlyapunov = "QQ"\n', "[lmi].lyapunov"),
        (lambda s: s + '\n[lmi]\nform = "other"\n', "[lmi].form"),
        (lambda s: s + "\n[lmi]\nP = [[1, 0], [0, 1]]\n", "[lmi].P must be N x N"),
        (lambda s: s.replace("[0, 1], ", ""), "cannot reach agent(s) 1"),
        (lambda s: s.replace("N = 4", "N = 4\nH = [[1]]"), "exactly one of"),
        (lambda s: s.replace("[gains]", "[gainz]"), "unknown key(s) ['gainz']"),
        (lambda s: s.replace("= [[0, 1]", "= [[0, 1, 0.5, 3]"), "edges entries"),
        (lambda s: s.replace("n = 2", "n = 0"), "[gains].n must be"),
        (lambda s: s + "\n[lmi]\ndecimals = 0\n", "[lmi].decimals"),
        (lambda s: s.replace("[graph]", "[graph"), "invalid TOML"),
    ],
)
def test_bad_scenarios_name_the_key(tmp_path, capsys, edit, message):
    path = _write(tmp_path, edit(EXAMPLE))
    assert main(["certify", str(path)]) == 2
    assert message in capsys.readouterr().err


def test_usage_errors(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["certify"])
    assert exc.value.code == 2
    assert main(["certify", "--check", str(tmp_path / "missing.json")]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert main(["certify", "--check", str(bad)]) == 2
    assert "not a lagproof certificate" in capsys.readouterr().err


@pytest.mark.parametrize("how", ["flag", "toml"])
def test_feasibility_goal_certifies_and_checks(tmp_path, capsys, how):
    text = (SCEN / "network16.toml").read_text(encoding="utf-8")
    args = []
    if how == "flag":
        args = ["--feasibility"]
    else:
        assert "[lmi]\n" in text
        text = text.replace("[lmi]\n", '[lmi]\ngoal = "feasibility"\n', 1)
    path = _write(tmp_path, text)
    out = tmp_path / "feas.json"
    assert main(["certify", str(path), "--out", str(out), *args]) == 0
    printed = capsys.readouterr().out
    assert "goal feasibility" in printed and "PROVEN" in printed and "candidate " in printed
    assert main(["certify", "--check", str(out)]) == 0
    assert "valid" in capsys.readouterr().out


def test_feasibility_infeasible_gains_refuted_for_every_P(tmp_path, capsys):
    text = EXAMPLE.replace("{ scale = 0.08, values = [1.4, 0.76] }", "[2.0, 2.0]")
    text = text.replace("{ scale = 2.5, values = [0.97, 1.2] }", "[0.5, 0.5]")
    assert main(["certify", str(_write(tmp_path, text)), "--feasibility"]) == 1
    out = capsys.readouterr().out
    assert "NOT PROVEN: infeasible for every P" in out and "refutation of Phi" in out


def test_bad_goal_names_the_key(tmp_path, capsys):
    path = _write(tmp_path, EXAMPLE + '\n[lmi]\ngoal = "fast"\n')
    assert main(["certify", str(path)]) == 2
    assert "[lmi].goal" in capsys.readouterr().err
