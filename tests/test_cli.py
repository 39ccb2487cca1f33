"""Tests for ``python -m lagproof certify`` (scenario TOML -> exact certificate, --check)."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from lagproof.__main__ import load_scenario, main

ROOT = Path(__file__).resolve().parents[1]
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
    assert main(["certify", "--check", str(out), "--self-consistent-ok"]) == 0
    assert "valid" in capsys.readouterr().out
    # tampering with the claimed margin makes the check fail
    data["margin_lower_bound"] = "1/10"
    out.write_text(json.dumps(data))
    assert main(["certify", "--check", str(out), "--self-consistent-ok"]) == 1
    assert "INVALID" in capsys.readouterr().out


def test_printed_P_scenario_is_refuted(tmp_path, capsys):
    out = tmp_path / "never.json"
    assert main(["certify", str(SCEN / "example1_printed_P.toml"), "--out", str(out)]) == 1
    assert not out.exists()
    text = capsys.readouterr().out
    assert "NOT PROVEN" in text and "refutation of Phi" in text
    assert "NOT PROVEN: not proven" not in text  # the verdict once, not twice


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


@pytest.mark.slow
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
        [
            sys.executable,
            "-m",
            "lagproof",
            "certify",
            "--check",
            str(out),
            "--scenario",
            str(SCEN / "network16.toml"),
        ],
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
        (
            lambda s: s + '\n[lmi]\nnormalization = "joint"\n',
            "(did you mean 'normalization' -> 'normalisation'?)",
        ),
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
    assert main(["certify", "--check", str(out), "--self-consistent-ok"]) == 0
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


# ------------------------------------------------ exact input, malformed input, exit codes
def test_scenario_numbers_are_exact(tmp_path):
    text = EXAMPLE.replace("[0.98, 0.86]", "[0.123456789012345, 1e-13]")
    text = text.replace("[4, 2]", "[4, 2, 0.1]")
    sc = load_scenario(_write(tmp_path, text))
    expected = (Fraction("0.12") * Fraction("0.123456789012345"), Fraction("0.12e-13"))
    assert sc.problem.K2[0] == expected
    assert sc.problem.K1[0] == (Fraction(14, 125), Fraction(76, 1250))  # 0.08 * [1.4, 0.76]
    # H = L + B built exactly from the weights: agent 2 receives from the leader and agent 4
    H = sc.problem.H
    assert H[1][1] == Fraction(11, 10) and H[1][3] == Fraction(-1, 10)
    assert sum(H[1]) == 1  # row sums of L vanish, leaving the pinning weight


def test_tiny_H_entry_kept_exactly(tmp_path):
    text = (SCEN / "example1_printed_P.toml").read_text(encoding="utf-8")
    text = text.replace("[[1, 0, 0, 0]", "[[1, -1e-13, 0, 0]")
    sc = load_scenario(_write(tmp_path, text))
    assert sc.problem.H[0][1] == Fraction(-1, 10**13)


def test_adjacency_scenario_matches_edges(tmp_path):
    adj = EXAMPLE.replace(
        "edges = [[0, 1], [0, 2], [4, 2], [2, 3], [1, 4], [3, 4]]",
        "adjacency = [[0, 0, 0, 0], [0, 0, 0, 1], [0, 1, 0, 0], [1, 0, 1, 0]]\n"
        "pinning = [1, 1, 0, 0]",
    ).replace("N = 4\n", "")
    a = load_scenario(_write(tmp_path, adj)).problem
    b = load_scenario(SCEN / "example1.toml").problem
    # the same H given directly ([graph] H, as the paper prints it)
    printed = load_scenario(SCEN / "example1_printed_P.toml").problem.H
    assert a.H == b.H == printed


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda s: s.replace(
                "edges = [[0, 1], [0, 2], [4, 2], [2, 3], [1, 4], [3, 4]]",
                "adjacency = [[0, 0, 0, 0], [0, 0, 0, 1], [0, 1, 0, 0], [1, 0, 1, 0]]\npinning = 5",
            ),
            "[graph].pinning: expected a list",
        ),
        (lambda s: s.replace("N = 4", 'N = 4\npinned = {"x" = 1}'), "[graph].pinned: key 'x'"),
        (lambda s: s.replace("N = 4", "N = 4\npinned = 3"), "[graph].pinned must be"),
        (lambda s: s.replace("[4, 2]", '[4, 2, "heavy"]'), "[graph].edges[2] weight"),
        (lambda s: s.replace("[4, 2]", "4"), "[graph].edges[2]"),
        (lambda s: s.replace("[0.98, 0.86]", "[0.98, nan]"), "[gains].K2.values[1]"),
        (lambda s: s.replace("[0.98, 0.86]", "[0.98, inf]"), "[gains].K2.values[1]"),
        (lambda s: s.replace("[0.98, 0.86]", "[0.98, [1]]"), "[gains].K2"),
        (lambda s: s.replace("scale = 0.12", 'scale = "x"'), "[gains].K2.scale"),
        (lambda s: "name = 5\n" + s, "name must be a string"),
    ],
)
def test_malformed_scenarios_exit_2_naming_the_key(tmp_path, capsys, edit, message):
    path = _write(tmp_path, edit(EXAMPLE))
    assert main(["certify", str(path), "--out", str(tmp_path / "c.json")]) == 2
    assert message in capsys.readouterr().err


@pytest.fixture(scope="module")
def example1_cert(tmp_path_factory) -> Path:
    """A certificate of scenarios/example1.toml, written once to a private directory."""
    out = tmp_path_factory.mktemp("cert") / "example1.json"
    assert main(["certify", str(SCEN / "example1.toml"), "--out", str(out)]) == 0
    return out


def _tampered(tmp_path: Path, cert: Path, **changes) -> Path:
    data = json.loads(cert.read_text())
    for key, value in changes.items():
        if key.startswith("problem."):
            data["problem"][key.removeprefix("problem.")] = value
        else:
            data[key] = value
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"P": 5}, "P must be a non-empty matrix"),
        ({"P": [[1, 2], "x"]}, "P must be a non-empty matrix"),
        ({"P": [[0.5, 0], [0, 0.5]]}, "P entries must be exact"),
        ({"margin_lower_bound": None}, "margin_lower_bound"),
        ({"margin_lower_bound": [1]}, "margin_lower_bound"),
        ({"Q_lower_bound": "abc"}, "Q_lower_bound"),
        ({"smallest_pivot": {}}, "smallest_pivot"),
        ({"method": 3}, "method"),
        ({"problem": 5}, "problem must be an object"),
        ({"problem.K1": "x"}, "problem.K1"),
        ({"problem.H": [["1", "heavy"]]}, "problem.H[0]"),
        ({"problem.form": 1}, "problem.form"),
    ],
)
def test_malformed_certificates_exit_2_naming_the_key(
    tmp_path, capsys, example1_cert, changes, message
):
    path = _tampered(tmp_path, example1_cert, **changes)
    assert main(["certify", "--check", str(path)]) == 2
    assert message in capsys.readouterr().err


def test_check_against_scenario(tmp_path, capsys, example1_cert):
    cert = str(example1_cert)
    assert main(["certify", "--check", cert, "--scenario", str(SCEN / "example1.toml")]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "problem matches scenario example1" in out
    assert "smallest_pivot True" in out and "Q True" in out
    # a valid certificate of another problem (other gains) must not pass the gate
    other = _write(tmp_path, EXAMPLE.replace("[0.98, 0.86]", "[0.98, 0.87]"))
    assert main(["certify", "--check", cert, "--scenario", str(other)]) == 1
    out = capsys.readouterr().out
    assert "INVALID: problem differs from the scenario: K2" in out and "DIFFERS" in out
    # a different Lyapunov condition is a different problem
    hp = _write(tmp_path, (SCEN / "example1.toml").read_text().replace('"PH"', '"HP"'))
    assert main(["certify", "--check", cert, "--scenario", str(hp)]) == 1
    assert "lyapunov" in capsys.readouterr().out
    # without a scenario only self-consistency is checked: exit 1 unless accepted explicitly
    assert main(["certify", "--check", cert]) == 1
    assert "self-consistency only: not tied to a scenario" in capsys.readouterr().out
    assert main(["certify", "--check", cert, "--self-consistent-ok"]) == 0
    assert "self-consistency only: not tied to a scenario" in capsys.readouterr().out


def test_check_lyapunov_null_is_not_a_pass(tmp_path, capsys, example1_cert):
    # the claim text must say "Q not required" too (a changed problem alone is rejected)
    stale = _tampered(tmp_path, example1_cert, **{"problem.lyapunov": None})
    assert main(["certify", "--check", str(stale), "--self-consistent-ok"]) == 1
    assert "claim text" in capsys.readouterr().out
    claim = json.loads(example1_cert.read_text())["claim"]
    claim = claim[: claim.index("lambda_min(Q)")] + "Q not required (exact)"
    path = _tampered(tmp_path, example1_cert, **{"problem.lyapunov": None, "claim": claim})
    # self-consistent, Φ and P only
    assert main(["certify", "--check", str(path), "--self-consistent-ok"]) == 0
    out = capsys.readouterr().out
    assert "Q not required" in out and "Q True" not in out
    # the scenario requires PH + H^T P > 0: the certificate does not certify it
    assert main(["certify", "--check", str(path), "--scenario", str(SCEN / "example1.toml")]) == 1
    assert "problem differs from the scenario: lyapunov" in capsys.readouterr().out


def test_check_wrong_smallest_pivot_fails(tmp_path, capsys, example1_cert):
    path = _tampered(tmp_path, example1_cert, smallest_pivot="1/1000000000000")
    assert main(["certify", "--check", str(path), "--self-consistent-ok"]) == 1
    assert "INVALID: smallest_pivot" in capsys.readouterr().out


def test_internal_error_exit_3_not_a_verdict(tmp_path, capsys, example1_cert, monkeypatch):
    import lagproof.__main__ as cli

    def boom(*args, **kwargs):
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(cli, "check_certificate", boom)
    assert main(["certify", "--check", str(example1_cert), "--self-consistent-ok"]) == 3
    assert "internal error: RuntimeError: simulated bug" in capsys.readouterr().err


def test_help_documents_exit_codes(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for line in ("0  proven", "1  not proven", "2  bad input", "3  internal error"):
        assert line in text
    assert "--scenario" in text
    with pytest.raises(SystemExit) as exc:
        main(["certify", str(SCEN / "example1.toml"), "--scenario", "x.toml"])
    assert exc.value.code == 2


# ---------------------------------------------------------------- hostile input (issue)
@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.replace("scale = 0.08", "scale = 1e-999999999"), "[gains].K1.scale"),
        (lambda s: s.replace("scale = 0.08", "scale = 1e5000"), "exponent beyond"),
        (lambda s: s.replace("scale = 0.08", "scale = 1e-5000"), "exponent beyond"),
        (lambda s: s.replace("scale = 0.08", "scale = 1e40"), "outside the supported"),
        (lambda s: s.replace("N = 4", 'N = 4\npinned = {"1" = 1, "01" = 2}'), "leading zeros"),
        (lambda s: s.replace("[0, 1], ", "[0, 1.0], "), "agent ids must be integers"),
        (lambda s: s.replace("N = 4", "N = 300"), "use --feasibility"),
    ],
)
def test_hostile_scenarios_exit_2_fast(tmp_path, capsys, edit, message, monkeypatch):
    import time

    monkeypatch.setenv("LAGPROOF_MEMORY_BYTES", str(16 * 2**30))
    path = _write(tmp_path, edit(EXAMPLE))
    t0 = time.process_time()
    assert main(["certify", str(path), "--out", str(tmp_path / "c.json")]) == 2
    assert time.process_time() - t0 < 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("entry", ["1e-13", "-1e-13"])
def test_H_not_L_plus_B_exactly_is_refused(tmp_path, capsys, entry):
    # +1e-13 off the diagonal, or a row summing to -1e-13: not L + B, although the float
    # validation (|h| < 1e-12 is 0) would accept it
    row = f"[{entry}, 0, 0, 0]" if entry.startswith("-") else f"[1, {entry}, 0, 0]"
    text = (SCEN / "example1_printed_P.toml").read_text()
    text = text.replace("H = [[1, 0, 0, 0]", f"H = [{row}").split("[lmi]")[0]
    assert main(["certify", str(_write(tmp_path, text))]) == 2
    err = capsys.readouterr().err
    assert ("> 0" in err or "< 0" in err) and "L + B" in err


def test_out_path_refusals(tmp_path, capsys):
    scen = _write(tmp_path, EXAMPLE)
    before = scen.read_text()
    assert main(["certify", str(scen), "--out", ""]) == 2
    assert "--out: empty path" in capsys.readouterr().err
    assert main(["certify", str(scen), "--out", str(scen)]) == 2
    assert "scenario file itself" in capsys.readouterr().err
    assert scen.read_text() == before


def test_check_verifies_scenario_P_claim_and_fields(tmp_path, capsys, example1_cert):
    cert = str(example1_cert)
    # the scenario's own [lmi].P is refuted; a certificate of the solved P must not pass
    assert (
        main(["certify", "--check", cert, "--scenario", str(SCEN / "example1_printed_P.toml")]) == 1
    )
    assert "P differs from the scenario's [lmi].P" in capsys.readouterr().out
    bad_claim = _tampered(tmp_path, example1_cert, claim="lambda_min(Phi) > 1000")
    assert (
        main(["certify", "--check", str(bad_claim), "--scenario", str(SCEN / "example1.toml")]) == 1
    )
    assert "claim text" in capsys.readouterr().out
    extra = _tampered(tmp_path, example1_cert, verified_by="me")
    assert main(["certify", "--check", str(extra), "--scenario", str(SCEN / "example1.toml")]) == 2
    assert "unknown key(s) 'verified_by'" in capsys.readouterr().err
    flt = _tampered(tmp_path, example1_cert, **{"problem.K1": [[0.112, 0.0608]] * 4})
    assert main(["certify", "--check", str(flt), "--scenario", str(SCEN / "example1.toml")]) == 2
    assert "problem.K1[0][0]" in capsys.readouterr().err


@pytest.mark.parametrize("margin", ["1e-999999999", "1e99999"])
def test_check_huge_exponent_is_fast_exit_2(tmp_path, capsys, example1_cert, margin):
    import time

    path = _tampered(tmp_path, example1_cert, margin_lower_bound=margin)
    t0 = time.process_time()
    assert main(["certify", "--check", str(path), "--scenario", str(SCEN / "example1.toml")]) == 2
    assert time.process_time() - t0 < 1
    assert "margin_lower_bound" in capsys.readouterr().err


def test_check_different_problem_fails_fast(tmp_path, capsys, example1_cert, monkeypatch):
    import importlib

    # (lagproof.certify is also the name of a function re-exported by lagproof)
    cc = importlib.import_module("lagproof.certify.certificate")

    calls = []
    monkeypatch.setattr(cc, "exact_phi_blocks", lambda *a: calls.append(a) or [])
    other = _write(tmp_path, EXAMPLE.replace("[0.98, 0.86]", "[0.98, 0.87]"))
    assert main(["certify", "--check", str(example1_cert), "--scenario", str(other)]) == 1
    assert "rejected before the exact verification" in capsys.readouterr().out
    assert calls == []


def test_api_argument_types():
    from lagproof.graphs import random_leader_graph
    from lagproof.models import planar_arm

    with pytest.raises(TypeError, match="N must be an integer"):
        random_leader_graph(2.5, 0)
    planar_arm(1)  # cached: True == 1 must still not hit the cache
    with pytest.raises(TypeError, match="n must be an integer"):
        planar_arm(True)


_ROUTE_PROBE = """
import sys
from lagproof.__main__ import main
rc = main(["certify", sys.argv[1], "--out", sys.argv[2]])
print("cvxpy imported:", "cvxpy" in sys.modules)
sys.exit(rc)
"""


@pytest.mark.parametrize(
    ("lmi", "route", "solver", "cvxpy"),
    [
        ("", "margin", "lagproof-barrier", False),
        ('[lmi]\nnormalisation = "trace"\n', "margin-sdp", "CLARABEL", True),
        ("[lmi]\nstructured = false\n", "margin-sdp", "CLARABEL", True),
    ],
)
@pytest.mark.slow
def test_margin_route_builds_no_conic_solver_objects(tmp_path, lmi, route, solver, cvxpy):
    """The default margin goal never loads cvxpy: its one dense object is the Newton matrix.

    Only the normalisations the structured solver does not handle (and the full form)
    go through cvxpy + Clarabel, under their own cost route.
    """
    scen = _write(tmp_path, EXAMPLE + lmi)
    proc = subprocess.run(
        [sys.executable, "-c", _ROUTE_PROBE, str(scen), str(tmp_path / "c.json")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"cost estimate ({route} route)" in proc.stdout
    assert f"solver {solver}: status optimal, margin t = " in proc.stdout
    assert f"cvxpy imported: {cvxpy}" in proc.stdout


def test_margin_routes_agree_on_example1(tmp_path, capsys):
    """Structured solver and Clarabel report the same optimal joint margin (6 digits)."""
    margins = {}
    for lmi in ("", "[lmi]\nstructured = false\n"):
        scen = _write(tmp_path, EXAMPLE + lmi)
        assert main(["certify", str(scen), "--out", str(tmp_path / "c.json")]) == 0
        line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("solver"))
        margins[lmi] = line.split("margin t = ")[1]
    assert len(set(margins.values())) == 1, margins


@pytest.mark.slow
@pytest.mark.parametrize("name", ["example1", "network16"])
def test_margin_certificate_is_the_same_under_another_blas_kernel(tmp_path, name):
    """The certificate's bytes do not depend on the floating-point path (issue 16).

    The optimum P of the margin problem moved by 1e-4 (example1) to 9e-4 (network16)
    between OpenBLAS kernels; the certified P is the barrier's central point, which moved
    by < 1e-9 there, so the rational P rounded to the scenario's 8 decimals is the same.
    Only the time in the descriptive record (``about.written``) may differ.
    """
    import os

    def run(extra: dict, out: Path) -> bytes:
        subprocess.run(
            [
                sys.executable,
                "-m",
                "lagproof",
                "certify",
                str(SCEN / f"{name}.toml"),
                "--out",
                str(out),
            ],
            env={**os.environ, **extra},
            capture_output=True,
            timeout=120,
            check=True,
        )
        text = out.read_text()
        written = json.loads(text)["about"]["written"]
        return text.replace(written, "TIME").encode()

    a = run({"OPENBLAS_NUM_THREADS": "2"}, tmp_path / "a.json")
    b = run({"OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1"}, tmp_path / "b.json")
    assert a == b


# ------------------------------------------------ what a certificate records about itself


def _about(path: Path) -> dict:
    return json.loads(path.read_text())["about"]


def test_certificate_records_scenario_route_version_and_time(tmp_path, capsys, example1_cert):
    from datetime import UTC, datetime, timedelta

    import lagproof

    about = _about(example1_cert)
    assert set(about) == {"scenario", "scenario_file", "route", "lagproof_version", "written"}
    assert about["scenario"] == "example1"
    assert about["scenario_file"] == str(SCEN / "example1.toml")  # as given on the command line
    assert about["route"] == "margin" and about["lagproof_version"] == lagproof.__version__
    t = datetime.fromisoformat(about["written"])
    assert t.utcoffset() == timedelta(0) and abs(datetime.now(UTC) - t) < timedelta(hours=1)
    # --check prints the record, labelled as not part of the proof, then verifies the proof
    assert (
        main(["certify", "--check", str(example1_cert), "--scenario", str(SCEN / "example1.toml")])
        == 0
    )
    out = capsys.readouterr().out
    assert "record (descriptive, not verified" in out
    assert "  scenario          example1\n" in out and "  route             margin\n" in out
    assert f"  written           {about['written']}\n" in out
    assert out.index("record") < out.index("valid (Phi True")


@pytest.mark.parametrize(
    ("args", "route"),
    [(["--feasibility"], "feasibility"), ([], "given-P")],
)
def test_certificate_records_the_route(tmp_path, capsys, example1_cert, args, route):
    scen = SCEN / "example1.toml"
    if route == "given-P":  # the certified P of example1, given in [lmi].P
        P = [
            [str(float(Fraction(x))) for x in r] for r in json.loads(example1_cert.read_text())["P"]
        ]
        text = scen.read_text().replace(
            "decimals = 8\n",
            "decimals = 8\nP = [" + ", ".join(f"[{', '.join(r)}]" for r in P) + "]\n",
        )
        scen = tmp_path / "given.toml"
        scen.write_text(text)
    out = tmp_path / "c.json"
    assert main(["certify", str(scen), "--out", str(out), "--no-sampled-check", *args]) == 0
    assert f"route {route}," in capsys.readouterr().out
    assert _about(out)["route"] == route and _about(out)["scenario_file"] == str(scen)
    assert main(["certify", "--check", str(out), "--scenario", str(scen)]) == 0


def test_certificate_without_a_record_still_checks(tmp_path, capsys, example1_cert):
    """A certificate written before the record (or by the library) is verified as before."""
    data = json.loads(example1_cert.read_text())
    del data["about"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    assert main(["certify", "--check", str(old), "--scenario", str(SCEN / "example1.toml")]) == 0
    out = capsys.readouterr().out
    assert "record: none" in out and "valid (Phi True" in out


def test_edited_record_never_makes_a_wrong_proof_pass(tmp_path, capsys, example1_cert):
    from lagproof.certify import load_certificate

    scen = ["--scenario", str(SCEN / "example1.toml")]
    data = json.loads(example1_cert.read_text())
    data["about"].update(scenario="example2", route="given-P", lagproof_version="9.9")
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(data))
    # the record is descriptive: editing it leaves the same proof (shown, with a note)
    assert load_certificate(edited) == load_certificate(example1_cert)
    assert main(["certify", "--check", str(edited), *scen]) == 0
    out = capsys.readouterr().out
    assert "  scenario          example2\n" in out
    assert "recorded for scenario 'example2', checked against 'example1'" in out
    # a tampered proof fails whatever the record says (original or edited)
    for about in (_about(example1_cert), data["about"]):
        bad = {**json.loads(example1_cert.read_text()), "about": about}
        bad["margin_lower_bound"] = "1/10"
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(bad))
        for extra in (scen, ["--self-consistent-ok"]):
            assert main(["certify", "--check", str(path), *extra]) == 1
            assert "INVALID" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda a: a.update(route="trust-me"), "about.route must be one of"),
        (lambda a: a.update(written="yesterday"), "about.written must be an ISO 8601 time"),
        (lambda a: a.update(written="2026-01-31T12:00:00"), "with its time zone"),
        (lambda a: a.update(scenario=7), "about.scenario must be a string"),
        (lambda a: a.update(scenario="x\n/tmp/c.json: valid"), "control characters"),
        (lambda a: a.update(signed_by="the paper's authors"), "unknown key(s) 'signed_by'"),
        (lambda a: a.pop("route"), "missing key(s) route"),
    ],
)
def test_malformed_record_is_bad_input(tmp_path, capsys, example1_cert, edit, message):
    data = json.loads(example1_cert.read_text())
    edit(data["about"])
    path = tmp_path / "m.json"
    path.write_text(json.dumps(data))
    assert main(["certify", "--check", str(path), "--scenario", str(SCEN / "example1.toml")]) == 2
    assert message in capsys.readouterr().err


def test_closed_loop_comparison_is_a_table():
    from lagproof.commands import closed_loop_lines

    m = {
        "residual_q": 0.0235778,
        "residual_dq": 0.0157861,
        "settling_time": 34.6,
        "chattering_tv": 1364.22,
        "chattering_hf": 0.197482,
        "peak_torque": 178.493,
        "peak_exact": True,
    }
    lines = closed_loop_lines(
        {"scenario": m, "synthesised": {**m, "peak_torque": 12.5}, "other": "diverged at t = 3.2 s"}
    )
    text = "\n".join(lines)
    assert "{" not in text and "'residual_q'" not in text  # no dict reprs
    assert lines[1].split() == ["scenario", "synthesised"]
    row = next(line for line in lines if "peak torque [N m]" in line)
    assert row.split()[-2:] == ["178.493", "12.5"]
    assert len({len(line) for line in lines[1:-1]}) == 1  # aligned columns
    assert lines[-1] == "  other: diverged at t = 3.2 s"
