"""Tests of ``python -m paper_repro check``, the staged output and the CLI's usage errors.

The comparison is tested on small synthetic folders; one end-to-end run rebuilds two
cheap figures (no simulation) and compares them with a temporary copy of
``figures/`` (the real folder is never modified).
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import paper_repro.__main__ as cli
from paper_repro import FIGURES, ROOT
from paper_repro.check import Difference, compare_outputs
from paper_repro.ledger import check_module_names, diff_ledgers, environment, source_digest

# --------------------------------------------------------------------------- helpers


def _ledger(claims, env=None):
    return {"claims": claims, "environment": env or {"python": "3.11.7"}}


def _claim(cid, **kw):
    base = {"id": cid, "paper_ref": "eq. (1)", "statement": "s", "status": "reproduced"}
    return {**base, **kw}


@pytest.fixture
def pair(tmp_path):
    """Two identical synthetic output folders: (committed, rebuilt)."""
    folders = []
    for name in ("committed", "rebuilt"):
        d = tmp_path / name
        d.mkdir()
        (d / "a.csv").write_text("t,x\n0,1\n1,2\n")
        (d / "a.png").write_bytes(b"\x89PNG " + name.encode())  # bytes differ on purpose
        (d / "a.pdf").write_bytes(b"%PDF " + name.encode())
        (d / "claims.json").write_text(
            json.dumps(_ledger([_claim("c-1"), _claim("c-2")], env={"machine": name}))
        )
        (d / "CLAIMS.md").write_text("# Claims ledger\n")
        folders.append(d)
    return folders


# --------------------------------------------------------------------------- comparison


def test_identical_folders_have_no_differences(pair):
    committed, rebuilt = pair
    assert compare_outputs(committed, rebuilt) == []


def test_doctored_csv_is_reported_with_the_line(pair):
    committed, rebuilt = pair
    (committed / "a.csv").write_text("t,x\n0,1\n1,2.5\n")
    (d,) = compare_outputs(committed, rebuilt)
    assert (d.name, d.kind) == ("a.csv", "content")
    assert "line 3" in d.details[0] and "2.5" in d.details[0]


def test_claim_field_change_names_the_claim_and_field(pair):
    committed, rebuilt = pair
    doctored = _ledger([_claim("c-1", status="refuted"), _claim("c-2")])
    (committed / "claims.json").write_text(json.dumps(doctored))
    (d,) = compare_outputs(committed, rebuilt)
    assert d.name == "claims.json"
    assert d.details == (
        "claim c-1: status differ",
        "  status: committed 'refuted', rebuilt 'reproduced' (tolerance: exact)",
    )
    assert "claims.json: differs" in str(d) and "c-1" in str(d)


def test_environment_block_is_ignored():
    a = _ledger([_claim("c-1")], env={"platform": "a", "numpy": "1"})
    b = _ledger([_claim("c-1")], env={"platform": "b", "numpy": "2"})
    assert diff_ledgers(a, b) == []
    b["extra"] = 1
    assert diff_ledgers(a, b) == ["top-level key 'extra' differs"]


def test_ledger_added_removed_reordered_claims():
    a = _ledger([_claim("c-1"), _claim("c-2"), _claim("c-3")])
    b = _ledger([_claim("c-2"), _claim("c-1"), _claim("c-4")])
    out = diff_ledgers(a, b)
    assert "claim c-4: not in the committed ledger" in out
    assert "claim c-3: in the committed ledger, not produced" in out
    assert "claims are in a different order" in out
    # a rebuild from some check modules only: absent claims and order are not differences
    assert diff_ledgers(a, b, subset=True) == ["claim c-4: not in the committed ledger"]


def test_malformed_committed_ledger_is_a_difference(pair):
    committed, rebuilt = pair
    (committed / "claims.json").write_text("{not json")
    (d,) = compare_outputs(committed, rebuilt)
    assert "not valid JSON" in d.details[0]
    (committed / "claims.json").write_text(json.dumps({"claims": "nope"}))
    (d,) = compare_outputs(committed, rebuilt)
    assert "'claims' is not a list of entries" in d.details[0]


def test_missing_extra_and_empty_files(pair):
    committed, rebuilt = pair
    (committed / "a.pdf").unlink()
    (committed / "stale.csv").write_text("x\n")
    (committed / "a.png").write_bytes(b"")
    (committed / ".hidden.tmp").write_text("ignored")
    got = {(d.name, d.kind) for d in compare_outputs(committed, rebuilt)}
    assert got == {("a.pdf", "missing"), ("stale.csv", "extra"), ("a.png", "empty")}
    # a partial rebuild does not call the other committed files extra
    got = {(d.name, d.kind) for d in compare_outputs(committed, rebuilt, complete=False)}
    assert got == {("a.pdf", "missing"), ("a.png", "empty")}


def test_ledger_subset_skips_claims_md(pair):
    committed, rebuilt = pair
    (committed / "CLAIMS.md").write_text("# other\n")
    assert [d.name for d in compare_outputs(committed, rebuilt)] == ["CLAIMS.md"]
    assert compare_outputs(committed, rebuilt, ledger_subset=True) == []


def test_npz_compared_by_arrays(pair):
    committed, rebuilt = pair
    np.savez(committed / "d.npz", x=np.array([1.0, np.nan]), k=np.arange(3))
    np.savez(rebuilt / "d.npz", k=np.arange(3), x=np.array([1.0, np.nan]))
    assert compare_outputs(committed, rebuilt) == []
    np.savez(rebuilt / "d.npz", k=np.arange(3), x=np.array([1.0, 2.0]), y=np.zeros(1))
    (d,) = compare_outputs(committed, rebuilt)
    assert d.details == ("array 'y' only in the rebuilt file", "array 'x': values differ")


def test_compare_outputs_rejects_non_folders(tmp_path):
    with pytest.raises(NotADirectoryError, match="expected"):
        compare_outputs(tmp_path / "nope", tmp_path)


def test_difference_str():
    d = Difference("f.csv", "content", ("line 2: ...",))
    assert str(d) == "f.csv: differs\n    line 2: ..."


# --------------------------------------------------------------------------- environment


def test_environment_records_source_digest_and_key_packages():
    env = environment()
    for key in ("numpy", "scipy", "sympy", "cvxpy", "clarabel", "python-flint", "matplotlib"):
        assert env[key] and env[key] != "not installed", key
    assert env["source_sha256"] == source_digest()
    assert len(env["source_sha256"]) == 64 and "git_commit" not in env


def test_source_digest_follows_the_source(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "__pycache__").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    d0 = source_digest([pkg])
    (pkg / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"junk")  # not source
    (pkg / "notes.txt").write_text("not source")
    assert source_digest([pkg]) == d0
    (pkg / "a.py").write_text("x = 2\n")
    assert source_digest([pkg]) != d0


def test_provenance_is_compared():
    a = _ledger([_claim("c-1")], env={"source_sha256": "a" * 64})
    b = _ledger([_claim("c-1")], env={"source_sha256": "b" * 64})
    (line,) = diff_ledgers(a, b)
    assert "source_sha256" in line and "aaaaaaaaaaaa" in line and "bbbbbbbbbbbb" in line
    # a committed ledger without a digest is a difference when provenance is required
    c = _ledger([_claim("c-1")], env={})
    assert diff_ledgers(c, b) == []
    assert diff_ledgers(c, b, provenance_optional=False)


def test_ledger_numbers_compare_within_their_rule_and_text_exactly():
    a = _ledger([_claim("c-1", reproduced_value={"x": 0.123456, "s": "0.1"})])
    b = _ledger([_claim("c-1", reproduced_value={"x": 0.123457, "s": "0.1"})])
    assert diff_ledgers(a, b) == []  # one unit of the 6th digit: within ledger-6-digits
    c = _ledger([_claim("c-1", reproduced_value={"x": 0.12350, "s": "0.1"})])
    out = diff_ledgers(a, c)
    assert out[0] == "claim c-1: reproduced_value differ"
    assert "committed 0.123456, rebuilt 0.1235" in out[1] and "tolerance: atol" in out[1]
    d = _ledger([_claim("c-1", reproduced_value={"x": 0.123456, "s": "0.2"})])
    assert "exact" in diff_ledgers(a, d)[1]  # a string holding a number is text


# --------------------------------------------------------------------------- end to end


@pytest.fixture
def committed_copy(tmp_path):
    copy = tmp_path / "figures"
    shutil.copytree(FIGURES, copy)
    return copy


@pytest.mark.slow
def test_check_identical_then_doctored(committed_copy, capsys):
    """Two cheap figures (no simulation) rebuilt and compared with a copy of figures/."""
    args = ["check", "fig1", "fig5", "--against", str(committed_copy)]
    assert cli.main(args) == 0
    assert "agree within their comparison rules" in capsys.readouterr().out
    csv = committed_copy / "fig5_sgn_comparison.csv"
    lines = csv.read_text().splitlines(keepends=True)
    lines[5] = "0.5,0.5,0.5\n"
    csv.write_text("".join(lines))
    (committed_copy / "fig1_topology.png").unlink()
    assert cli.main(args) == 1
    out = capsys.readouterr().out
    assert "fig5_sgn_comparison.csv: differs" in out and "line 6" in out
    assert "fig1_topology.png: missing" in out
    assert "2 file(s) differ" in out
    assert not list(Path(os.environ.get("TMPDIR", "/tmp")).glob(f"{cli.CHECK_PREFIX}*")), (
        "check left its temporary folder behind"
    )


@pytest.mark.slow
def test_check_ledger_subset_reports_doctored_claim(committed_copy, capsys):
    """``check claims --only dynamics`` rebuilds part of the ledger (a few seconds)."""
    path = committed_copy / "claims.json"
    ledger = json.loads(path.read_text())
    ids = {c["id"] for c in ledger["claims"]}
    args = ["check", "claims", "--only", "dynamics", "--against", str(committed_copy)]
    assert cli.main(args) == 0, capsys.readouterr().out
    victim = next(c for c in ledger["claims"] if c["id"].startswith("dyn-"))
    victim["status"] = "refuted" if victim["status"] != "refuted" else "reproduced"
    ledger["environment"] = {"anything": "else"}
    path.write_text(json.dumps(ledger))
    assert cli.main(args) == 1
    out = capsys.readouterr().out
    assert f"claim {victim['id']}: status differ" in out
    assert len(ids) == len(ledger["claims"])


# --------------------------------------------------------------------------- usage errors


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["claims", "--only", "nonexistent"], "unknown check module(s) nonexistent"),
        (["check", "claims", "--only", "nope"], "unknown check module(s) nope"),
        (["fig5", "--only", "dynamics"], "apply to the target 'claims' alone"),
        (["fig5", "claims", "--json"], "apply to the target 'claims' alone"),
        (["--json"], "apply to the target 'claims' alone"),
        (["check", "fig1", "--only", "dynamics"], "apply to the target 'claims' alone"),
        (["fig99"], "unknown target(s) fig99"),
        (["check", "--against", "/nonexistent/folder"], "is not a folder"),
    ],
)
def test_usage_errors_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err
    if "module" in message:
        assert ", ".join(check_module_names()) in err  # lists the valid names


@pytest.mark.slow
def test_only_nonexistent_subprocess_exits_2_without_traceback():
    out = subprocess.run(
        [sys.executable, "-m", "paper_repro", "claims", "--only", "nonexistent"],
        capture_output=True,
        text=True,
        cwd="/",
    )
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert "dynamics" in out.stderr


# --------------------------------------------------------------------------- staging


def _fake_figures(monkeypatch, **makers):
    monkeypatch.setattr(
        cli, "figure_modules", lambda: {k: SimpleNamespace(make=v) for k, v in makers.items()}
    )


def _write(outdir, *names):
    paths = []
    for n in names:
        p = Path(outdir) / n
        p.write_text(f"new {n}\n")
        paths.append(p)
    return paths


def test_figure_files_replaced_together(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "f.png").write_text("old\n")
    (out / "f.csv").write_text("old\n")
    _fake_figures(monkeypatch, figA=lambda d: _write(d, "f.png", "f.csv"))
    written = cli.build(out, ["figA"], False, echo=None, progress=False)
    assert sorted(p.name for p in written) == ["f.csv", "f.png"]
    assert (out / "f.png").read_text() == (out / "f.csv").read_text().replace("csv", "png")
    assert sorted(p.name for p in out.iterdir()) == ["f.csv", "f.png"]


def test_failed_figure_leaves_old_files_and_no_staging(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "f.png").write_text("old\n")
    (out / "f.csv").write_text("old\n")

    def half_then_fail(d):
        _write(d, "f.png")  # the PNG is written, the CSV never is
        raise RuntimeError("boom")

    _fake_figures(monkeypatch, figA=half_then_fail)
    with pytest.raises(RuntimeError, match="boom"):
        cli.build(out, ["figA"], False, echo=None, progress=False)
    assert (out / "f.png").read_text() == "old\n" and (out / "f.csv").read_text() == "old\n"
    assert sorted(p.name for p in out.iterdir()) == ["f.csv", "f.png"]


def test_figure_reporting_wrong_files_is_an_error(tmp_path, monkeypatch):
    out = tmp_path / "out"
    _fake_figures(monkeypatch, figA=lambda d: _write(d, "f.png", "g.csv")[:1])
    with pytest.raises(RuntimeError, match="reported"):
        cli.build(out, ["figA"], False, echo=None, progress=False)
    assert list(out.iterdir()) == []


def test_sigterm_in_process_cleans_up(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "f.png").write_text("old\n")

    def killed(d):
        _write(d, "f.png")
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler interrupts this
        raise AssertionError("SIGTERM was not handled")

    _fake_figures(monkeypatch, figA=killed)
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as exc:
        cli.build(out, ["figA"], False, echo=None, progress=False)
    assert exc.value.code == 128 + signal.SIGTERM
    assert sorted(p.name for p in out.iterdir()) == ["f.png"]
    assert (out / "f.png").read_text() == "old\n"
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.slow
def test_sigterm_from_outside_cleans_up(tmp_path):
    out = tmp_path / "out"
    script = textwrap.dedent(
        f"""
        import sys, time
        from pathlib import Path
        from types import SimpleNamespace
        import paper_repro.__main__ as cli

        def slow(d):
            (Path(d) / "f.csv").write_text("x\\n")
            print("staged", flush=True)
            time.sleep(60)
            return [Path(d) / "f.csv"]

        cli.figure_modules = lambda: {{"figA": SimpleNamespace(make=slow)}}
        sys.exit(cli.main(["figA", "--outdir", {str(out)!r}]))
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    try:
        assert proc.stdout.readline().strip() == "staged"
        assert next(p.name for p in out.iterdir()).startswith(cli.STAGING_PREFIX)
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    assert rc == 128 + signal.SIGTERM
    assert list(out.iterdir()) == []


def test_build_writes_into_an_arbitrary_folder(tmp_path):
    """The real figure scripts take their output folder (fig5: no simulation)."""
    out = tmp_path / "some" / "where"
    written = cli.build(out, ["fig5"], False, echo=None, progress=False)
    names = sorted(p.name for p in written)
    assert names == [
        "fig5_sgn_comparison.csv",
        "fig5_sgn_comparison.pdf",
        "fig5_sgn_comparison.png",
    ]
    assert sorted(p.name for p in out.iterdir()) == names


def test_ci_runs_the_readme_test_command_verbatim():
    """``.ci/run`` is the README's Quick start second command, which runs ``check``."""
    readme = (ROOT / "README.md").read_text()
    block = readme.split("## Quick start", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    second = block.splitlines()[1]
    ci = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.startswith("python")]
    assert ci == [second]
    assert "-m paper_repro check --second-environment &&" in second
    assert "-m pytest tests -n 2 --dist loadfile &&" in second
    # the notebooks run under the second BLAS kernel (simulations from the run cache: the
    # check has recomputed them there)
    fp2 = "OPENBLAS_CORETYPE=Prescott OPENBLAS_NUM_THREADS=1"
    nbval = ".venv/bin/python -m pytest --nbval notebooks -n 2 --dist loadfile"
    assert second.endswith(f"{fp2} {nbval}")
    assert cli.SECOND_CACHE == ".lagproof-cache-fp2"
    # the check's second environment also perturbs the inputs (the fragility test); the
    # notebooks run unperturbed (their stored outputs are the unperturbed results)
    assert cli.SECOND_ENVIRONMENT == {
        "OPENBLAS_CORETYPE": "Prescott",
        "OPENBLAS_NUM_THREADS": "1",
        "PAPER_REPRO_PERTURB": "1e-12",
    }


def test_staging_folders_are_gitignored():
    patterns = (ROOT / ".gitignore").read_text().splitlines()
    assert f"{cli.STAGING_PREFIX}*/" in patterns


# --------------------------------------------------------------------------- publishing


def _unit(folder: Path, value: str, image: bytes = b"\x89PNG img") -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "fig6_ex2_angles.csv").write_text(f"t,q0_1\n0,{value}\n")
    (folder / "fig6_ex2_angles.png").write_bytes(image)
    return sorted(folder.iterdir())


def test_publish_keeps_a_unit_that_agrees_within_its_rule(tmp_path):
    out = tmp_path / "figures"
    _unit(out, "0.2500000", b"\x89PNG committed")
    stage = tmp_path / "stage"
    # 1e-9 apart: inside fig6's ODE rule (atol 1e-7 + rtol 1e-6)
    paths, replaced = cli._publish(stage, _unit(stage, "0.2500000001", b"\x89PNG new"), out)
    assert not replaced and [p.parent for p in paths] == [out, out]
    assert (out / "fig6_ex2_angles.png").read_bytes() == b"\x89PNG committed"
    assert (out / "fig6_ex2_angles.csv").read_text().endswith("0.2500000\n")


def test_publish_replaces_the_whole_unit_beyond_its_rule_or_when_forced(tmp_path):
    out = tmp_path / "figures"
    _unit(out, "0.25", b"\x89PNG committed")
    stage = tmp_path / "stage"
    _, replaced = cli._publish(stage, _unit(stage, "0.26", b"\x89PNG new"), out)
    assert replaced and (out / "fig6_ex2_angles.png").read_bytes() == b"\x89PNG new"
    _, replaced = cli._publish(stage, _unit(stage, "0.26", b"\x89PNG again"), out, force=True)
    assert replaced and (out / "fig6_ex2_angles.png").read_bytes() == b"\x89PNG again"
    # a missing or empty committed image is replaced too
    (out / "fig6_ex2_angles.png").write_bytes(b"")
    _, replaced = cli._publish(stage, _unit(stage, "0.26"), out)
    assert replaced


@pytest.mark.slow
def test_check_second_environment_runs_the_same_check_there(committed_copy, capsys):
    args = ["check", "fig1", "fig5", "--against", str(committed_copy), "--second-environment"]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "the same check under OPENBLAS_CORETYPE=Prescott, OPENBLAS_NUM_THREADS=1" in out
    assert out.count("agree within their comparison rules") == 2
    csv = committed_copy / "fig5_sgn_comparison.csv"
    csv.write_text(csv.read_text().replace("-4", "-5", 1))
    assert cli.main(args) == 1  # both report it
    assert capsys.readouterr().out.count("fig5_sgn_comparison.csv: differs") == 2
