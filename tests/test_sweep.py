"""Tests for lagproof.sweep: spec validation, Dask LocalCluster, external scheduler, resume."""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lagproof.__main__ import main
from lagproof.sweep import (
    PARAMETERS,
    RESULT_COLUMNS,
    expand,
    load_spec,
    read_results,
    run_sweep,
    task_key,
)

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
    cert = by_task["certify"]
    assert cert["result"] in ("proven", "infeasible", "unknown") and cert["N_agents"] == 3
    sim = by_task["simulate"]
    assert sim["law_used"] == "3" and sim["peak_torque"] > 0 and sim["proven"] is None
    by_key = {task_key(t): t for t in spec.tasks}
    for r in rows:
        assert r["version"] and r["wall_seconds"] >= 0 and r["status"] == "done"
        assert r["graph"] == "chain" and r["key"] in by_key
        assert all(r[k] == by_key[r["key"]][k] for k in PARAMETERS)
    assert len(seen) == 2
    _assert_self_describing(tmp_path / "o" / "results.parquet", spec)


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


def _rewrite(path, edit, digest=None):
    """Rewrite a results file through ``edit`` (the spec in its metadata kept, or ``digest``)."""
    import pyarrow.parquet as pq

    from lagproof.sweep import _write_table

    table = pq.read_table(path)
    meta = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    _write_table(edit(table.to_pylist()), path, meta["spec"], digest or meta["spec_sha256"])


@pytest.mark.slow
def test_resume_recomputes_a_forged_proof(tmp_path):
    spec = _certify_spec()
    run_sweep(spec, tmp_path / "o", workers=1, progress=False)

    def forge(rows):
        for r in rows:
            if r["proven"]:
                r.update(margin_lower_bound=999.0, margin_lower_bound_exact="999")
        return rows

    _rewrite(tmp_path / "o" / "results.parquet", forge)
    again = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    proven = [r for r in again.rows if r["proven"]]
    assert proven and again.rejected == len(proven) and again.done == len(proven)
    assert all(r["margin_lower_bound"] < 1 for r in proven)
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
        (lambda p: _rewrite(p, lambda rows: rows, digest="0" * 64), "not this spec"),
        (lambda p: _retyped(p, "N"), "column N is string, not int64"),
        (lambda p: _retyped(p, None), "schema metadata format 'other'"),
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
        lambda r: r.update(status="failed", margin_lower_bound=999.0),
        lambda r: r.update(route="forged", N_agents=99),
        lambda r: r.update(result="PROVEN!!"),
        lambda r: r.update(N=1000, gain_scale=7.0),
        lambda r: r.update(max_evals=7),
        lambda r: r.update(margin_lower_bound_exact="999/1000"),  # the exact column alone
        lambda r: r.update(P_lower_bound=r["P_lower_bound"] * 2),  # the double alone
        lambda r: r.update(peak_torque=1.0),  # a column certify does not fill
    ],
)
def test_resume_recomputes_rows_whose_claims_do_not_recheck(tmp_path, forge):
    spec = expand(_spec(grid='task = ["certify"]\ngraph = ["chain"]\nN = [3]'))
    run_sweep(spec, tmp_path / "o", workers=1, progress=False)

    def edit(rows):
        for r in rows:
            assert r["proven"]  # the claim being forged is a proof
            forge(r)
        return rows

    _rewrite(tmp_path / "o" / "results.parquet", edit)
    again = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    assert (again.rejected, again.done, again.skipped) == (1, 1, 0)
    (row,) = again.rows
    assert row["status"] == "done" and row["margin_lower_bound"] < 1 and row["N_agents"] == 3
    assert row["peak_torque"] is None and row["max_evals"] == PARAMETERS["max_evals"]


# ------------------------------------------------------- results that describe themselves


def _assert_self_describing(path, spec):
    """Typed columns with unit and meaning, the spec and the versions in the metadata."""
    from datetime import UTC, datetime, timedelta
    from importlib.metadata import version

    import pyarrow as pa
    import pyarrow.parquet as pq

    import lagproof
    from lagproof.sweep_store import RESULTS_FORMAT, spec_digest

    schema = pq.read_schema(path)
    meta = {k.decode(): v.decode() for k, v in schema.metadata.items()}
    assert meta["format"] == RESULTS_FORMAT == "lagproof-sweep-results-2"
    assert meta["spec"] == spec.name
    assert meta["spec_sha256"] == spec_digest([task_key(t) for t in spec.tasks])
    assert meta["lagproof_version"] == lagproof.__version__
    for package in ("numpy", "pyarrow", "dask"):
        assert meta[f"{package}_version"] == version(package)
    assert datetime.fromisoformat(meta["written"]).utcoffset() == timedelta(0)
    assert schema.names == list(RESULT_COLUMNS)
    for field in schema:
        fm = {k.decode(): v.decode() for k, v in field.metadata.items()}
        assert fm["unit"] == RESULT_COLUMNS[field.name][1] and fm["description"], field.name
    typ = schema.field
    assert typ("proven").type == pa.bool_() and typ("N").type == pa.int64()
    assert typ("N_agents").type == pa.int64() and typ("n_ok").type == pa.int64()
    assert typ("margin_lower_bound").type == pa.float64() == typ("peak_torque").type
    assert typ("margin_lower_bound_exact").type == pa.string() == typ("finished").type
    assert typ("best_K1").type == pa.list_(pa.list_(pa.float64()))
    assert typ("best_gains_exact").type == pa.struct(
        [(k, pa.list_(pa.list_(pa.string()))) for k in ("K1", "K2", "beta")]
    )
    assert {"inputs", "outputs", "best_gains"}.isdisjoint(schema.names)  # no JSON columns
    unit = lambda name: schema.field(name).metadata[b"unit"].decode()  # noqa: E731
    assert unit("finished") == "ISO 8601 UTC" and unit("peak_torque") == "N m"
    assert unit("horizon") == unit("settling_time") == "s" and unit("residual_q") == "rad"
    for r in pq.read_table(path).to_pylist():
        t = datetime.fromisoformat(r["finished"])
        assert t.utcoffset() == timedelta(0) and abs(datetime.now(UTC) - t) < timedelta(hours=1)
        if r["proven"] and r["task"] == "certify":
            from fractions import Fraction

            from lagproof.certify import Certificate, check_certificate

            exact = Fraction(r["margin_lower_bound_exact"])
            assert float(exact) == r["margin_lower_bound"] and exact > 0
            cert = Certificate.from_json(json.loads(r["certificate"]))
            assert cert.margin_lower_bound == exact and check_certificate(cert).valid


def _retyped(path, column):
    """Rewrite a results file with one column as strings (or, for None, a foreign format)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    if column is None:
        meta[b"format"] = b"other"
    else:
        i = table.schema.get_field_index(column)
        table = table.set_column(i, column, table.column(column).cast(pa.string()))
    pq.write_table(table.replace_schema_metadata(meta), path)


_OUTPUTS = {
    "certify": {"status": "infeasible", "proven": False, "route": None, "N_agents": 3},
    "synthesize": {
        "status": "not_proven",
        "proven": False,
        "reference_certified": 0.5,
        "reference_certified_exact": "1/2",
        "best_K1": [[0.25, 0.5]] * 3,
        "best_K2": [[0.25, 0.5]] * 3,
        "best_beta": [[1.0, 3.0]] * 3,
        "best_gains_exact": {
            "K1": [["1/4", "1/2"]] * 3,
            "K2": [["1/4", "1/2"]] * 3,
            "beta": [["1", "3"]] * 3,
        },
        "N_agents": 3,
    },
    "simulate": {
        "law_used": "3",
        "status": "not_settled",
        "residual_q": 0.5,
        "residual_dq": 0.1,
        "settling_time": math.inf,
        "chattering_tv": 4.0,
        "chattering_hf": 0.25,
        "peak_torque": 100.0,
        "N_agents": 3,
    },
    "montecarlo": {
        "law_used": "3",
        "status": "done",
        "n_ok": 1,
        "n_not_settled": 1,
        "n_diverged": 0,
        "n_failed": 0,
        "residual_q": 0.5,
        "settling_time": 3.0,
        "chattering_tv": 4.0,
        "peak_torque": 100.0,
        "N_agents": 3,
    },
}


def test_results_file_is_typed_and_describes_itself(tmp_path):
    """Every kind of row through the writer and the reader: types kept, metadata present."""
    from lagproof.sweep_store import _row, _write_table, reverified, spec_digest
    from lagproof.sweep_tasks import utc_now

    grid = 'task = ["certify", "synthesize", "simulate", "montecarlo"]\ngraph = ["chain"]\nN = [3]'
    spec = expand(_spec(grid=grid))
    keys = [task_key(t) for t in spec.tasks]

    def res(t, ok=True):
        return {
            "key": task_key(t),
            "ok": ok,
            "outputs": _OUTPUTS[t["task"]] if ok else {},
            "error": "" if ok else "ValueError: boom",
            "wall_seconds": 1.0,
            "cpu_seconds": 0.5,
            "worker": "host:1",
            "version": "0",
            "finished": utc_now(),
        }

    rows = [_row(t, res(t, ok=t["task"] != "montecarlo")) for t in spec.tasks]
    _write_table(rows, tmp_path / "results.parquet", spec.name, spec_digest(keys))
    _assert_self_describing(tmp_path / "results.parquet", spec)
    back = {r["key"]: r for r in read_results(tmp_path, keys)}
    assert back == {r["key"]: r for r in rows}  # every value, typed, as written
    syn = back[task_key(spec.tasks[1])]
    assert syn["best_gains_exact"]["beta"] == [["1", "3"]] * 3 and syn["best_K1"][0] == [0.25, 0.5]
    assert back[task_key(spec.tasks[2])]["settling_time"] == math.inf
    failed = back[task_key(spec.tasks[3])]
    assert failed["status"] == "failed" and failed["result"] is None and failed["n_ok"] is None
    assert all(reverified(back[task_key(t)], t) for t in spec.tasks)
    with pytest.raises(ValueError, match="not result columns"):
        _row(spec.tasks[0], {**res(spec.tasks[0]), "outputs": {"colour": "red"}})


_LEGACY_SCHEMA = [
    ("key", "s"),
    ("task", "s"),
    ("graph", "s"),
    ("N", "i"),
    ("p", "f"),
    ("n_pinned", "i"),
    ("graph_seed", "i"),
    ("gains", "s"),
    ("gain_scale", "f"),
    ("law", "s"),
    ("status", "s"),
    ("inputs", "s"),
    ("outputs", "s"),
    ("result", "s"),
    ("error", "s"),
    ("wall_seconds", "f"),
    ("cpu_seconds", "f"),
    ("worker", "s"),
    ("version", "s"),
    ("finished", "f"),
]


def _legacy_row(r, task):
    """A row as lagproof wrote it before typed columns (JSON inputs/outputs, UNIX time)."""
    from datetime import datetime

    out = {"status": r["result"], "N_agents": r["N_agents"]}
    if r["task"] == "certify":
        cert = None if r["certificate"] is None else json.loads(r["certificate"])
        out.update(
            proven=r["proven"],
            route=r["route"],
            certificate=cert,
            margin_lower_bound=r["margin_lower_bound"],
            P_lower_bound=r["P_lower_bound"],
        )
    else:
        metrics = (
            "residual_q",
            "residual_dq",
            "settling_time",
            "chattering_tv",
            "chattering_hf",
            "peak_torque",
        )
        out.update(law=r["law_used"], **{k: r[k] for k in metrics})
    inputs = {k: v for k, v in task.items() if k != "base"}
    return {
        **{k: r[k] for k, _ in _LEGACY_SCHEMA if k in r},
        "inputs": json.dumps(inputs, sort_keys=True, default=str),
        "outputs": json.dumps(out),
        "finished": datetime.fromisoformat(r["finished"]).timestamp(),
    }


@pytest.mark.slow
def test_resume_reads_results_of_the_previous_format(tmp_path, capsys):
    """A folder written before typed columns resumes: its rows re-checked, then rewritten."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    grid = 'task = ["certify", "simulate"]\ngraph = ["chain"]\nN = [3, 4]'
    spec = expand(_spec(grid=grid, extra="[options]\nhorizon = 0.5"))
    out = tmp_path / "o"
    first = run_sweep(spec, out, workers=2, progress=False)
    assert first.done == 4
    by_key = {task_key(t): t for t in spec.tasks}
    legacy = [_legacy_row(r, by_key[r["key"]]) for r in first.rows]
    damaged = next(r for r in legacy if r["task"] == "simulate" and r["N"] == 4)
    damaged["outputs"] = '{"status": '  # a row that does not convert is recomputed
    kinds = {"s": pa.string(), "i": pa.int64(), "f": pa.float64()}
    schema = pa.schema([(k, kinds[t]) for k, t in _LEGACY_SCHEMA])
    pq.write_table(pa.Table.from_pylist(legacy, schema=schema), out / "results.parquet")
    converted = {r["key"]: r for r in read_results(out, list(by_key))}
    before = {r["key"]: r for r in first.rows}
    for key, r in converted.items():
        if key == damaged["key"]:
            assert r["status"] == "unreadable"
            continue
        same = [c for c in RESULT_COLUMNS if c not in ("finished", "wall_seconds", "cpu_seconds")]
        assert {c: r[c] for c in same} == {c: before[key][c] for c in same}
    again = run_sweep(spec, out, workers=1, progress=False)
    assert (again.skipped, again.rejected, again.done) == (3, 1, 1)
    _assert_self_describing(out / "results.parquet", spec)
    rows = {r["key"]: r for r in read_results(out, list(by_key))}
    assert len(rows) == 4 and all(r["status"] == "done" for r in rows.values())
    for key in rows.keys() - {damaged["key"]}:
        assert rows[key]["certificate"] == before[key]["certificate"]
        assert rows[key]["finished"][:19] == before[key]["finished"][:19]


@pytest.mark.parametrize(
    ("key", "value"),
    [("gain_scale", "9" * 400), ("gain_scale", "inf"), ("gain_scale", "nan"),
     ("gain_scale", "1e400"), ("N", str(2**63))],
)  # fmt: skip
def test_a_spec_number_beyond_a_float_or_int64_is_exit_2(tmp_path, key, value):
    """Found by tests/test_fuzz_commands.py: a 400-digit gain_scale was an internal error."""
    from lagproof.sweep import load_spec

    spec = tmp_path / "s.toml"
    spec.write_text(
        'name = "x"\nseed = 0\n[grid]\ntask = ["certify"]\ngraph = ["chain"]\n'
        + ("" if key == "N" else "N = [3]\n")
        + f"{key} = [{value}]\n",
        encoding="utf-8",
    )
    with pytest.raises(ValueError, match="must be finite"):
        load_spec(spec)
