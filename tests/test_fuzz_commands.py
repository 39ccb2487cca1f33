"""Fuzz suite of the commands that run work: montecarlo, simulate, synthesize, sweep.

The contract of ``certify`` (tests/test_fuzz.py) for every command: hostile scenario files,
sweep specs and command-line values end in exit 0, 1 or 2 (3 is a real bug) within a bound,
with no traceback, and leave no temporary file behind.  Derandomised hypothesis; every
property is ``slow`` (each example runs a command).  ``LAGPROOF_FUZZ_EXAMPLES`` raises the
number of examples for a longer local run; the outcome counts of the session are written to
``test-artifacts/fuzz_commands.json``.
"""

from __future__ import annotations

import json
import os
import time
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lagproof.__main__ import main

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "example1.toml"
TEXT = SCEN.read_text(encoding="utf-8")
#: A one-task sweep (a valid mutation runs one certify task on one local worker).
SWEEP = """name = "fuzz"
seed = 0
base = "example1.toml"

[grid]
task = ["certify"]
graph = ["base"]
N = [4]
gain_scale = [1.0]

[random]
samples = 1
task = ["certify"]
graph = ["random"]
N = [4]
p = { low = 0.1, high = 0.4 }
gains = ["scaled"]

[options]
horizon = 1.0
family = "scalar"
starts = 1
max_evals = 30
"""
#: Wall-clock bound per run (generous: the machine is shared; refusals take < 1 s).
BOUND = 60.0
#: Examples per property (the default keeps the full suite's time in check).
EXAMPLES = int(os.environ.get("LAGPROOF_FUZZ_EXAMPLES", "12"))

OUTCOMES: dict[str, Counter] = {}

BAD_NUMBERS = st.sampled_from(
    ["0", "-1", "nan", "inf", "-inf", "1e-12", "1e12", "1e308", "1e-400", "abc", "", "1_000",
     "0x10", "1e9", "2.5", "-0.0", "9" * 400, '"1"', "[]", "{}", "true"]
)  # fmt: skip
#: Scenario tokens of [simulation], [perturbations], [law] and the rest a mutation replaces.
TOKENS = ["120.0", "0.001", "50", "5.0", "0.05", "0.2", "0.1", "[1.0, 3.0]", "[0.5, 2.0]",
          "[1, 5]", "[0, 0]", "[0.0, 0.001]", "0.8", '"3"', '"compact"', "0.08", "4",
          "2"]  # fmt: skip
EDITS = st.one_of(
    st.tuples(st.just("number"), st.sampled_from(TOKENS), BAD_NUMBERS),
    st.tuples(
        st.just("key"),
        st.sampled_from(["horizon", "record_every", "hold", "delay", "equation", "gamma", "x0"]),
        st.sampled_from(["horizn", "K3", "samples", "delay", "equaton", "Gamma", "q"]),
    ),
    st.tuples(
        st.just("append"),
        st.just(""),
        st.sampled_from(
            [
                "\n[simulation.extra]\n",
                "\n[law.sub]\nx = 1\n",
                "\nx = " + "[" * 60 + "]" * 60 + "\n",
                '\n[extra]\ny = ["a"]\n',
            ]
        ),
    ),
)


def _mutate(text: str, edits: list) -> str:
    for kind, a, b in edits:
        if kind == "append":
            text += b
        elif a in text:
            text = text.replace(a, b, 1)
    return text


def _run(name: str, args: list[str], outdir: Path, capsys) -> int:
    t0 = time.perf_counter()
    try:
        rc = main(args)
    except SystemExit as exc:  # argparse's own refusal (e.g. "--horizon -inf"): exit 2
        rc = exc.code
    dt = time.perf_counter() - t0
    cap = capsys.readouterr()
    out = cap.out + cap.err
    OUTCOMES.setdefault(name, Counter())[f"exit {rc}"] += 1
    assert rc in (0, 1, 2), out
    assert "Traceback" not in out and "internal error" not in out.lower(), out
    assert dt < BOUND, (dt, args)
    left = [p for p in outdir.rglob("*") if p.name.endswith(".tmp") or ".tmp." in p.name]
    assert not left, left
    return rc


_FUZZ = settings(
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
    max_examples=EXAMPLES,
)


def _fresh(tmp_path: Path, name: str) -> Path:
    d = tmp_path / name
    k = 0
    while d.exists():
        k += 1
        d = tmp_path / f"{name}{k}"
    d.mkdir()
    return d


@pytest.mark.slow
@_FUZZ
@given(
    edits=st.lists(EDITS, min_size=0, max_size=3),
    replicas=st.one_of(st.just("2"), BAD_NUMBERS),
    horizon=st.one_of(st.just("0.2"), BAD_NUMBERS),
    law=st.sampled_from(["3", "12", "14", "99", "3 "]),
)
def test_fuzz_montecarlo(tmp_path, capsys, edits, replicas, horizon, law):
    d = _fresh(tmp_path, "mc")
    path = d / "s.toml"
    path.write_text(_mutate(TEXT, edits), encoding="utf-8")
    args = ["montecarlo", str(path), "--replicas", replicas, "--horizon", horizon, "--law", law]
    _run("montecarlo", [*args, "--out", str(d / "out")], d, capsys)


@pytest.mark.slow
@_FUZZ
@given(
    edits=st.lists(EDITS, min_size=0, max_size=3),
    horizon=st.one_of(st.just("0.2"), BAD_NUMBERS),
    law=st.sampled_from(["3", "12", "99"]),
)
def test_fuzz_simulate(tmp_path, capsys, edits, horizon, law):
    d = _fresh(tmp_path, "sim")
    path = d / "s.toml"
    path.write_text(_mutate(TEXT, edits), encoding="utf-8")
    args = ["simulate", str(path), "--out", str(d / "out"), "--law", law, "--horizon", horizon]
    _run("simulate", args, d, capsys)


@pytest.mark.slow
@_FUZZ
@given(
    box=st.one_of(st.just("2"), BAD_NUMBERS),
    starts=st.one_of(st.just("1"), BAD_NUMBERS),
    seed=st.one_of(st.just("0"), BAD_NUMBERS),
    edits=st.lists(EDITS, min_size=0, max_size=2),
)
def test_fuzz_synthesize(tmp_path, capsys, box, starts, seed, edits):
    d = _fresh(tmp_path, "syn")
    path = d / "s.toml"
    path.write_text(_mutate(TEXT, edits), encoding="utf-8")
    args = ["synthesize", str(path), "--family", "scalar", "--box", box, "--starts", starts]
    args += ["--seed", seed, "--no-sampled-check", "--out", str(d / "r.json")]
    _run("synthesize", args, d, capsys)


SWEEP_TOKENS = [
    "24",
    "[4, 8]",
    "[4, 6, 8]",
    "1.0",
    "30",
    "0.1",
    "0.4",
    '"scalar"',
    "[0.5, 1.0, 2.0]",
]
SWEEP_EDITS = st.one_of(
    st.tuples(st.just("number"), st.sampled_from(SWEEP_TOKENS), BAD_NUMBERS),
    st.tuples(st.just("number"), st.just("samples = 1"), st.just("samples = 1000000000")),
    st.tuples(st.just("number"), st.just("N = [4]"), st.just("N = [100000]")),
    st.tuples(
        st.just("key"),
        st.sampled_from(["task", "graph", "samples", "horizon", "base"]),
        st.sampled_from(["tasks", "grph", "sample", "horizn", "basis"]),
    ),
    st.tuples(
        st.just("append"),
        st.just(""),
        st.sampled_from(["\n[grid.x]\n", "\nz = " + "[" * 60 + "]" * 60 + "\n", "\n[extra]\n"]),
    ),
)


@pytest.mark.slow
@_FUZZ
@given(edits=st.lists(SWEEP_EDITS, min_size=1, max_size=3))
def test_fuzz_sweep(tmp_path, capsys, edits, monkeypatch):
    # the cost gate bounds the work a valid mutation asks for (e.g. "samples = 1_000")
    monkeypatch.setenv("LAGPROOF_MAX_SECONDS", "20")
    d = _fresh(tmp_path, "sweep")
    (d / "example1.toml").write_text(TEXT, encoding="utf-8")
    spec = d / "spec.toml"
    spec.write_text(_mutate(SWEEP, edits), encoding="utf-8")
    rc = _run(
        "sweep",
        ["sweep", str(spec), "--out", str(d / "out"), "--workers", "1", "--no-progress"],
        d,
        capsys,
    )
    # a sweep that ran wrote its results completely (no half-written table)
    if rc == 0:
        assert (d / "out" / "results.parquet").is_file()


@pytest.mark.slow
def test_zz_report_fuzz_counts():
    """Writes the outcome counts of this session's fuzz runs (for the closing report)."""
    out = ROOT / "test-artifacts" / "fuzz_commands.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    counts = {k: dict(sorted(v.items())) for k, v in sorted(OUTCOMES.items())}
    out.write_text(json.dumps(counts, indent=1) + "\n", encoding="utf-8")
    assert all(sum(v.values()) > 0 for v in counts.values())
