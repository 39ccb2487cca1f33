"""Tests for lagproof.sweep: spec validation, Dask LocalCluster, external scheduler, resume."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lagproof.__main__ import main
from lagproof.sweep import expand, load_spec, read_results, run_sweep, task_key

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"


def _spec(extra: str = "", grid: str | None = None) -> dict:
    import tomllib

    text = f"""
name = "t"
base = "{(SCEN / "example1.toml").as_posix()}"
[grid]
{grid or 'task = ["certify"]' + chr(10) + 'graph = ["chain", "ring"]' + chr(10) + "N = [3, 5]"}
{extra}
"""
    return tomllib.loads(text)


def test_expand_grid_and_random():
    spec = expand(_spec())
    assert len(spec.tasks) == 4
    assert {(t["graph"], t["N"]) for t in spec.tasks} == {
        ("chain", 3),
        ("chain", 5),
        ("ring", 3),
        ("ring", 5),
    }
    keys = [task_key(t) for t in spec.tasks]
    assert len(set(keys)) == 4
    # the base scenario is part of the inputs: its content is in every task (and its hash)
    assert all(t["base"]["graph"]["N"] == 4 for t in spec.tasks)
    d = _spec(
        "[random]\nsamples = 5\ntask = ['certify']\ngraph = ['random']\nN = [4, 6]\n"
        "p = {low = 0.1, high = 0.3}"
    )
    a, b = expand(d), expand(d)
    assert len(a.tasks) == 9 and [task_key(t) for t in a.tasks] == [task_key(t) for t in b.tasks]
    rnd = [t for t in a.tasks if t["graph"] == "random"]
    assert all(0.1 <= t["p"] <= 0.3 and t["N"] in (4, 6) for t in rnd)
    assert len({t["graph_seed"] for t in rnd}) == 5  # each sample its own graph
    # the base graph ignores N: duplicates collapse into one task
    base = expand(_spec(grid='task = ["certify"]\ngraph = ["base"]\nN = [4, 8]'))
    assert len(base.tasks) == 1 and base.tasks[0]["N"] == 4


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(colour=1), "unknown key(s) ['colour']"),
        (lambda d: d["grid"].update(speed=[1]), "unknown key(s) ['speed'] in [grid]"),
        (lambda d: d["grid"].update(N=[]), "[grid].N is empty"),
        (lambda d: d["grid"].update(task=["fly"]), "invalid value 'fly' for task"),
        (lambda d: d["grid"].update(N=[0]), "invalid value 0 for N"),
        (lambda d: d.pop("grid"), "give [grid] and/or [random]"),
        (lambda d: d.update(base="nowhere.toml"), "not found"),
        (lambda d: d["grid"].update(graph=["random"], n_pinned=[7]), "impossible graph"),
        (lambda d: d.update(options={"horizon": -1}), "[options].horizon"),
        (lambda d: d.update(random={"samples": 0}), "[random].samples"),
        (lambda d: d.update(random={"samples": 2, "N": []}), "[random].N is empty"),
    ],
)
def test_bad_specs_are_clear_errors(edit, message):
    d = _spec()
    edit(d)
    with pytest.raises(ValueError) as e:
        expand(d)
    assert message in str(e.value)


@pytest.mark.slow
def test_local_cluster_two_workers(tmp_path):
    spec = expand(
        _spec(grid='task = ["certify", "simulate"]\ngraph = ["chain"]\nN = [3]'), base_dir=SCEN
    )
    seen = []
    out = run_sweep(spec, tmp_path / "o", workers=2, progress=False, on_result=seen.append)
    assert (out.done, out.failed, out.skipped) == (2, 0, 0)
    rows = read_results(tmp_path / "o")
    assert len(rows) == 2 and not list((tmp_path / "o" / "parts").glob("*.parquet"))
    by_task = {r["task"]: r for r in rows}
    cert = json.loads(by_task["certify"]["outputs"])
    assert cert["status"] in ("proven", "infeasible", "unknown") and cert["N_agents"] == 3
    sim = json.loads(by_task["simulate"]["outputs"])
    assert sim["law"] == "3" and sim["peak_torque"] > 0
    for r in rows:
        assert r["version"] and r["wall_seconds"] >= 0 and r["status"] == "done"
        assert json.loads(r["inputs"])["graph"] == "chain"
        assert r["key"] == task_key({**json.loads(r["inputs"]), "base": spec.tasks[0]["base"]})
    assert len(seen) == 2


@pytest.mark.slow
def test_failing_task_is_a_row_and_resume_skips_everything(tmp_path):
    grid = 'task = ["simulate", "certify"]\ngraph = ["chain"]\nN = [3]\nlaw = ["14"]'
    spec = expand(_spec(grid=grid))
    out = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    assert (out.done, out.failed) == (1, 1)  # law (14) needs [law].c1 on Example 1
    bad = [r for r in out.rows if r["status"] == "failed"]
    assert len(bad) == 1 and "[law].c1" in bad[0]["error"]
    again = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    assert (again.done, again.failed, again.skipped) == (0, 0, 2)
    assert len(read_results(tmp_path / "o")) == 2


@pytest.mark.slow
def test_interrupt_and_resume(tmp_path):
    d = _spec(grid='task = ["certify"]\ngraph = ["chain", "ring"]\nN = [2, 3, 4]')
    spec = expand(d)
    assert len(spec.tasks) == 6
    first = run_sweep(spec, tmp_path / "o", workers=2, progress=False, stop_after=2)
    assert first.done + first.failed == 2
    keys_first = {r["key"] for r in read_results(tmp_path / "o")}
    assert len(keys_first) == 2
    second = run_sweep(spec, tmp_path / "o", workers=2, progress=False)
    assert second.skipped == 2 and second.done + second.failed == 4
    rows = read_results(tmp_path / "o")
    assert len(rows) == 6 and len({r["key"] for r in rows}) == 6
    assert {task_key(t) for t in spec.tasks} == {r["key"] for r in rows}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_external_scheduler_subprocesses(tmp_path):
    """`dask scheduler` + `dask worker` on 127.0.0.1, the sweep through --scheduler."""
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        procs.append(
            subprocess.Popen(
                [dask, "worker", addr, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                cwd=tmp_path,
            )
        )
        deadline = time.time() + 60
        while True:  # wait until the scheduler accepts connections
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.2)
        spec_file = tmp_path / "spec.toml"
        spec_file.write_text(
            f'name = "ext"\nbase = "{(SCEN / "example1.toml").as_posix()}"\n'
            '[grid]\ntask = ["certify"]\ngraph = ["chain"]\nN = [2, 3]\n'
        )
        rc = main(
            [
                "sweep",
                str(spec_file),
                "--out",
                str(tmp_path / "o"),
                "--scheduler",
                addr,
                "--no-progress",
            ]
        )
        assert rc == 0
        rows = read_results(tmp_path / "o")
        assert len(rows) == 2 and all(r["status"] == "done" for r in rows)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)


def test_cli_sweep_exit_codes(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[grid]\ntask = []\n')
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "empty" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2


@pytest.mark.slow
def test_shipped_small_sweep_expands():
    spec = load_spec(SCEN / "sweep_small.toml")
    tasks = {t["task"] for t in spec.tasks}
    assert tasks == {"certify", "synthesize", "simulate"}
    assert 24 <= len(spec.tasks) <= 60


# ------------------------------------------------------------------ resume trusts nothing


def _certify_spec():
    return expand(_spec(grid='task = ["certify"]\ngraph = ["chain"]\nN = [3, 4]'))


def _rewrite(path, edit):
    import pyarrow.parquet as pq

    from lagproof.sweep import _write_table

    rows = pq.read_table(path).to_pylist()
    _write_table(edit(rows), path)


@pytest.mark.slow
def test_resume_recomputes_a_forged_proof(tmp_path):
    spec = _certify_spec()
    run_sweep(spec, tmp_path / "o", workers=1, progress=False)

    def forge(rows):
        for r in rows:
            out = json.loads(r["outputs"])
            if out.get("proven"):
                out["margin_lower_bound"] = 999.0
                r["outputs"] = json.dumps(out)
        return rows

    _rewrite(tmp_path / "o" / "results.parquet", forge)
    again = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    proven = [r for r in again.rows if json.loads(r["outputs"]).get("proven")]
    assert proven and again.rejected == len(proven) and again.done == len(proven)
    assert all(json.loads(r["outputs"])["margin_lower_bound"] < 1 for r in proven)
    assert len(again.rows) == 2  # no forged row carried forward beside its recomputation


@pytest.mark.slow
@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda p: p.write_bytes(p.read_bytes()[:100]), "not a readable results table"),
        (lambda p: p.write_bytes(b""), "not a readable results table"),
        (lambda p: p.write_bytes(os.urandom(4096)), "not a readable results table"),
        (
            lambda p: _rewrite(p, lambda rows: [*rows, {**rows[0], "key": None}]),
            "without a task key",
        ),
        (lambda p: _rewrite(p, lambda rows: [*rows, {**rows[0], "key": "f" * 16}]), "not a task"),
    ],
)
def test_damaged_or_foreign_results_are_exit_2(tmp_path, capsys, damage, message):
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(
        f'name = "t"\nbase = "{(SCEN / "example1.toml").as_posix()}"\n'
        '[grid]\ntask = ["certify"]\ngraph = ["chain"]\nN = [3]\n'
    )
    out = tmp_path / "o"
    assert main(["sweep", str(spec_file), "--out", str(out), "--no-progress"]) == 0
    damage(out / "results.parquet")
    capsys.readouterr()
    assert main(["sweep", str(spec_file), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr()
    assert message in err.out + err.err and "results.parquet" in err.out + err.err


@pytest.mark.slow
def test_a_folder_of_another_spec_is_refused(tmp_path, capsys):
    a = expand(_spec(grid='task = ["certify"]\ngraph = ["chain"]\nN = [3]'))
    run_sweep(a, tmp_path / "o", workers=1, progress=False)
    b = expand(_spec(grid='task = ["certify"]\ngraph = ["ring"]\nN = [3]'))
    from lagproof.sweep import SweepResumeError

    with pytest.raises(SweepResumeError, match="another spec"):
        run_sweep(b, tmp_path / "o", workers=1, progress=False)
    assert len(read_results(tmp_path / "o")) == 1  # nothing merged


@pytest.mark.slow
@pytest.mark.parametrize(
    "forge",
    [
        lambda r, o: (r.update(status="failed"), o.update(margin_lower_bound=999.0)),
        lambda r, o: o.update(route="forged", N_agents=99),
        lambda r, o: r.update(result="PROVEN!!"),
        lambda r, o: r.update(N=1000, gain_scale=7.0),
        lambda r, o: r.update(inputs='{"forged": 1}'),
    ],
)
def test_resume_recomputes_rows_whose_claims_do_not_recheck(tmp_path, forge):
    spec = expand(_spec(grid='task = ["certify"]\ngraph = ["chain"]\nN = [3]'))
    run_sweep(spec, tmp_path / "o", workers=1, progress=False)

    def edit(rows):
        for r in rows:
            out = json.loads(r["outputs"])
            forge(r, out)
            r["outputs"] = json.dumps(out)
        return rows

    _rewrite(tmp_path / "o" / "results.parquet", edit)
    again = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    assert (again.rejected, again.done, again.skipped) == (1, 1, 0)
    (row,) = again.rows
    out = json.loads(row["outputs"])
    assert row["status"] == "done" and out["margin_lower_bound"] < 1 and out["N_agents"] == 3
