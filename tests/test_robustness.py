"""Tests for lagproof.robustness and the extended scenario format (lagproof.scenario.simulation).

That scenarios/example{1,2}.toml are the paper's examples: tests/paper/test_robustness_paper.py.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lagproof.__main__ import main
from lagproof.controllers import GraphArrays
from lagproof.graphs import LeaderGraph
from lagproof.leaders import LeaderSignals
from lagproof.metrics import closed_loop_metrics
from lagproof.models import planar_arm
from lagproof.robustness import (
    ImperfectController,
    _BlockNoise,
    _DelayedGraph,
    monte_carlo,
    write_montecarlo,
)
from lagproof.scenario import load_scenario, scenario_from_dict
from lagproof.scenario.model import PerturbationRanges, RunSettings
from lagproof.simulate import FastPlant, Network, simulate
from tests._scenarios import closed_loop

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
SHORT = RunSettings(horizon=1.0, record_every=10, fine_window=0.5, segment=0.4)


def _same(a: dict, b: dict, rel: float = 1e-9) -> bool:
    """Rows equal up to floating-point rounding (stacked and single runs may sum in
    another order: dense coupling products over more agents)."""
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            if not (isinstance(y, float) and math.isnan(y)):
                return False
        elif isinstance(x, float) and k != "t_fail":
            if x != pytest.approx(y, rel=rel, abs=1e-12):
                return False
        elif x != y and k != "message":
            return False
    return set(a) == set(b)


@pytest.fixture(scope="module")
def ex1():
    return load_scenario(SCEN / "example1.toml", require_gains=False)


def test_unperturbed_replica_is_the_nominal_run(ex1):
    setup = ex1.setup("3", SHORT)
    res = monte_carlo(setup, PerturbationRanges(), 1, seed=0)
    row = res.rows[0]
    s = closed_loop("example1")
    r = simulate(
        Network(planar_arm(2).numeric(list(setup.params)), setup.graph, s.network.disturbance),
        s.law,
        s.leader,
        s.initial,
        1.0,
        mode="sampled",
        record_every=1,
        fine_window=0.5,
    )
    sub = slice(None, None, 10)
    m = closed_loop_metrics(
        r.t[sub],
        r.position_error[sub],
        r.velocity_error[sub],
        r.t_fine,
        r.tau_fine,
        np.abs(r.tau).max(),
        settle_q=SHORT.settle_q,
    )
    for k, v in m.__dict__.items():
        assert row[k] == pytest.approx(v, rel=1e-9), k
    assert row["status"] in ("ok", "not_settled")
    assert res.summary["laws"]["3"]["counts"][row["status"]] == 1


def test_replicas_do_not_depend_on_chunking(ex1):
    """A replica's outcome is a function of (seed, replica): chunks of 3 == one at a time."""
    setup = ex1.setup("3", SHORT)
    pr = replace(ex1.perturbations, delay=(0, 3))
    a = monte_carlo(setup, pr, 2, seed=5, chunk_size=2).rows
    b = monte_carlo(setup, pr, 2, seed=5, chunk_size=1).rows
    assert all(_same(x, y) for x, y in zip(a, b, strict=True))
    c = monte_carlo(setup, pr, 1, seed=6, chunk_size=1).rows
    assert not _same(a[0], c[0])
    # the draws use the ranges: every drawn quantity lies in its range
    for r in a:
        assert 1 <= r["hold"] <= 5 and 0 <= r["delay"] <= 3
        assert 1.0 <= r["disturbance_scale"] <= 3.0 and 0.5 <= r["disturbance_freq"] <= 2.0
        assert r["plant_error_max"] <= 0.1 and r["model_error_max"] <= 0.1
        assert r["sample_period"] == pytest.approx(r["hold"] * 1e-3)


def test_failures_are_counted_not_dropped(ex1):
    """Replicas that blow up are rows with their time; the others are unaffected."""
    setup = ex1.setup("3", replace(SHORT, state_bound=3.0))
    pr = PerturbationRanges(initial_dq=3.0)
    res = monte_carlo(setup, pr, 4, seed=2, chunk_size=4)
    st = [r["status"] for r in res.rows]
    assert "diverged" in st and len(st) == 4
    assert any(s != "diverged" for s in st)
    counts = res.summary["laws"]["3"]["counts"]
    assert sum(counts.values()) == 4 and counts["diverged"] == st.count("diverged")
    for r in res.rows:
        if r["status"] == "diverged":
            assert 0 <= r["t_fail"] <= 1.0 and "diverged" in r["message"]
            # the agent within its replica (1..N), not the row of the stacked chunk
            assert f"in replica {r['replica']}" in r["message"]
            agent = int(r["message"].split(" agent ")[1].split(" of ")[0])
            assert 1 <= agent <= 4 and "of 4 (1-based)" in r["message"]
            assert math.isnan(r["residual_q"])
    alone = monte_carlo(setup, pr, 4, seed=2, chunk_size=1).rows
    assert all(_same(x, y) for x, y in zip(res.rows, alone, strict=True))


def test_delayed_coupling():
    """e_i = Σ_j a_ij (x_i(t) − x_j(t − d_i)) + b_i (x_i(t) − x0(t − d_i)), history held."""
    g = GraphArrays.from_leader_graph(LeaderGraph.from_edges(3, [(0, 1), (1, 2), (2, 3), (1, 3)]))
    d = np.array([0, 2, 1])
    dg = _DelayedGraph(g, d)
    xs = [np.arange(6.0).reshape(3, 2) * (k + 1) for k in range(5)]
    x0s = [np.array([0.5, -0.5]) * (k + 2) for k in range(5)]
    A, b = g.adjacency, g.pinning
    for k in range(5):
        dg.begin(k)
        e = dg.consensus_error(xs[k], x0s[k])
        for i in range(3):
            kd = max(k - d[i], 0)
            want = (A[i].sum() + b[i]) * xs[k][i] - A[i] @ xs[kd] - b[i] * x0s[kd]
            assert np.allclose(e[i], want)
    # zero delay is the graph's own coupling
    dz = _DelayedGraph(g, np.zeros(3, int))
    dz.begin(0)
    assert np.allclose(dz.consensus_error(xs[1], x0s[1]), g.consensus_error(xs[1], x0s[1]))


def test_block_noise():
    src = _BlockNoise(7, range(50), 4, 2, block=64)
    z = np.concatenate([src(k) for k in range(200)])
    assert abs(z.mean()) < 0.02 and abs(z.std() - 1) < 0.02
    again = _BlockNoise(7, range(50), 4, 2, block=64)
    assert np.array_equal(src(130), again(130)) and np.array_equal(src(3), again(3))
    # a replica's noise does not depend on the other replicas in its chunk
    part = _BlockNoise(7, [10, 11], 4, 2, block=64)
    assert np.array_equal(part(99), src(99)[40:48])
    assert not np.array_equal(src(5), src(6))


def test_imperfect_controller_passes_through(ex1):
    """No noise, no delay, the plant as model: exactly the inner law."""
    s = closed_loop("example1")
    net = s.network
    N = net.N
    z = np.zeros(N)
    ctrl = ImperfectController(
        s.law,
        FastPlant(net.plant),
        z,
        z,
        z.astype(int),
        np.ones(N, int),
        None,
        net.graph,
    )
    rng = np.random.default_rng(1)
    q, dq = rng.normal(size=(N, 2)), rng.normal(size=(N, 2))
    est = rng.normal(size=(N, 2))
    lead = LeaderSignals(*(rng.normal(size=2) for _ in range(3)))
    terms = net.fast.terms(q, dq)
    a = ctrl.evaluate(0.0, q, dq, est, lead, net.graph, terms, net.fast)
    b = s.law.evaluate(0.0, q, dq, est, lead, net.graph, terms, net.fast)
    assert np.allclose(a[0], b[0], rtol=1e-13) and np.allclose(a[1], b[1])
    assert np.allclose(ctrl.peak, np.abs(a[0]).max(axis=1))


def test_model_error_changes_law3_only(ex1):
    setup = ex1.setup("3", SHORT)
    base = monte_carlo(setup, PerturbationRanges(), 1).rows[0]
    mod = monte_carlo(setup, PerturbationRanges(model=0.3), 1).rows[0]
    assert mod["model_error_max"] > 0 and mod["residual_q"] != base["residual_q"]


def test_law14_montecarlo_example2():
    sc = load_scenario(SCEN / "example2.toml", require_gains=False)
    setup = sc.setup(None, replace(SHORT, settle_q=0.1))
    res = monte_carlo(setup, sc.perturbations, 2, seed=1)
    assert [r["law"] for r in res.rows] == ["14", "14"]
    assert all(r["status"] in ("ok", "not_settled", "diverged") for r in res.rows)
    # law (3) on example2 has no gains
    with pytest.raises(ValueError, match=r"\[gains\]\.K1"):
        sc.setup("3")


def test_write_montecarlo(ex1, tmp_path):
    import pyarrow.parquet as pq

    res = monte_carlo(ex1.setup("3", SHORT), ex1.perturbations, 2, seed=3)
    pq_path, js = write_montecarlo(res, tmp_path / "mc", "example1")
    t = pq.read_table(pq_path)
    assert t.num_rows == 2 and "residual_q" in t.column_names and "status" in t.column_names
    # the file describes itself: every column's unit and meaning, the scenario, the version
    from lagproof.robustness import REPLICA_COLUMNS

    assert set(t.column_names) == set(REPLICA_COLUMNS)
    assert t.schema.field("residual_q").metadata[b"unit"] == b"rad"
    assert all(t.schema.field(c).metadata[b"description"] for c in t.column_names)
    assert t.schema.metadata[b"scenario"] == b"example1"
    s = json.loads(js.read_text())
    assert s["replicas"] == 2 and sum(s["laws"]["3"]["counts"].values()) == 2
    assert s["laws"]["3"]["distributions"]["peak_torque"]["n"] >= 0
    assert s["scenario"] == "example1" and s["written"].endswith("+00:00")


def test_perturbation_ranges_validation():
    with pytest.raises(ValueError, match="hold"):
        PerturbationRanges(hold=(0, 2))
    with pytest.raises(ValueError, match="disturbance_scale"):
        PerturbationRanges(disturbance_scale=(3, 1))
    with pytest.raises(ValueError, match="plant"):
        PerturbationRanges(plant=1.5)
    with pytest.raises(ValueError, match="delay"):
        PerturbationRanges(delay=(0, 1.5))
    with pytest.raises(ValueError, match="unknown key"):
        PerturbationRanges.from_dict({"noise": 1})


BASE = (SCEN / "example1.toml").read_text()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("\n[leader2]\nx = 1\n", "leader2"),
        ("", None),
    ],
)
def test_unknown_sections_rejected_by_certify(tmp_path, capsys, extra, message):
    p = tmp_path / "s.toml"
    p.write_text(BASE + extra)
    rc = main(["certify", str(p), "--out", str(tmp_path / "c.json")])
    if message is None:
        assert rc == 0
    else:
        assert rc == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("amp = [0.21, 0.26]", "amp = [0.21, 0.26]\nwobble = 1", "[leader]"),
        ("initial_q = 0.2 ", "initial_qq = 0.2 ", "initial_qq"),
        (
            'kind = ["sin", "cos"]\n\n[initial]',
            'kind = ["sin", "tan"]\n\n[initial]',
            "[disturbance].kind",
        ),
        ("hold = [1, 5]", "hold = [1, 2.5]", "hold"),
        ('equation = "3"', 'equation = "7"', "[law].equation"),
        ("record_every = 50", "record_every = 0", "[simulation].record_every"),
        ("m = { base = [1.2, 1.4]", "m = { base = [1.2, 1.4, 3.0]", "[arms].m.base"),
    ],
)
def test_bad_simulation_sections_name_the_key(tmp_path, capsys, old, new, message):
    assert old in BASE
    p = tmp_path / "s.toml"
    p.write_text(BASE.replace(old, new, 1))
    # certify checks the simulation sections too (every key), and so does montecarlo
    assert main(["certify", str(p), "--out", str(tmp_path / "c.json")]) == 2
    assert message in capsys.readouterr().err
    args = [
        "montecarlo",
        str(p),
        "--replicas",
        "1",
        "--horizon",
        "0.1",
        "--out",
        str(tmp_path / "o"),
    ]
    assert main(args) == 2
    assert message in capsys.readouterr().err


def test_scenario_from_dict_without_gains():
    sc = scenario_from_dict(
        {
            "graph": {"N": 2, "edges": [[0, 1], [1, 2]]},
            "arms": {"m": [1.0, 1.0], "l": [1.0, 1.0]},
            "leader": {"amp": [0.1, 0.1], "freq": [1.0, 1.0]},
            "initial": {"q": [[0, 0], [0, 0]], "dq": [[0, 0], [0, 0]]},
            "law": {"equation": "14", "c1": 1.0, "Gamma": 2.0},
        }
    )
    assert sc.n == 2 and sc.gains is None
    s = sc.setup()
    assert s.initial.est.shape == (2, 5)
    with pytest.raises(ValueError, match="no spanning tree"):
        scenario_from_dict({"graph": {"N": 2, "edges": [[1, 2]]}, "arms": {"m": [1.0], "l": [1.0]}})


def test_cli_montecarlo(ex1, tmp_path, capsys):
    import pyarrow.parquet as pq

    out = tmp_path / "mc"
    args = ["montecarlo", str(SCEN / "example1.toml"), "--replicas", "3", "--horizon", "0.5"]
    assert main([*args, "--seed", "4", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "law (3)" in text
    t = pq.read_table(out / "replicas.parquet").to_pylist()
    assert [r["replica"] for r in t] == [0, 1, 2]
    s = json.loads((out / "summary.json").read_text())
    assert s["settings"]["horizon"] == 0.5 and s["seed"] == 4
    # law (14) needs c1, Gamma: bad input naming the key
    assert main([*args, "--law", "14", "--out", str(tmp_path / "x")]) == 2
    assert "[law].c1" in capsys.readouterr().err
    # the horizon must be whole sample periods
    assert main([*args[:-1], "0.0005", "--out", str(tmp_path / "y")]) == 2


def test_variants_share_one_network_and_the_draws(ex1):
    """Laws (3) and (12), paper and doubled gains, in one stacked run == separate runs."""
    setup = ex1.setup("3", SHORT)
    pr = [PerturbationRanges(), ex1.perturbations, ex1.perturbations]
    law = setup.law
    doubled = replace(law, K1=2 * np.asarray(law.K1), K2=2 * np.asarray(law.K2))
    variants = {"eq3": law, "eq12": law.with_equation("12"), "eq3x2": doubled}
    res = monte_carlo(setup, pr, 3, seed=9, variants=variants, groups=["nominal", "all", "all"])
    assert [r["variant"] for r in res.rows] == ["eq3"] * 3 + ["eq12"] * 3 + ["eq3x2"] * 3
    sep = monte_carlo(setup, pr, 3, seed=9, laws=["3", "12"], groups=["nominal", "all", "all"]).rows
    for a, b in zip(res.rows[:6], sep, strict=True):
        assert _same({**a, "variant": b["variant"]}, b)
    one = monte_carlo(setup, pr, 3, seed=9, variants={"eq3x2": doubled}).rows
    for a, b in zip(res.rows[6:], one, strict=True):
        assert _same({**a, "group": ""}, b)
    # the same draws for every variant (common random numbers)
    for k in ("disturbance_scale", "hold", "noise_q", "model_error_max"):
        assert res.rows[1][k] == res.rows[4][k] == res.rows[7][k]
    g = res.summary["groups"]["eq12"]
    assert g["nominal"]["replicas"] == 1 and g["all"]["replicas"] == 2
    with pytest.raises(ValueError, match="ranges"):
        monte_carlo(setup, pr[:2], 3)


@pytest.mark.slow
def test_worker_processes_give_the_same_rows_and_report_progress(ex1):
    """Chunks on two spawned processes: the same rows as in this process, progress to 1.0."""
    setup = ex1.setup("3", SHORT)
    pr = replace(ex1.perturbations, delay=(0, 3))
    seen: list[float] = []
    par = monte_carlo(setup, pr, 4, seed=5, chunk_size=4, workers=2, progress=seen.append)
    seq = monte_carlo(setup, pr, 4, seed=5, chunk_size=4)
    assert all(_same(x, y) for x, y in zip(par.rows, seq.rows, strict=True))
    assert sum(seen) == pytest.approx(4.0) and len(seen) > 2  # per segment, not per chunk
    assert par.summary["workers"] == 2 and par.summary["cpu_seconds"] > 0


def test_progress_is_reported_per_segment_and_sums_to_the_rows(ex1):
    setup = ex1.setup("3", SHORT)
    seen: list[float] = []
    monte_carlo(setup, ex1.perturbations, 2, seed=1, progress=seen.append)
    assert sum(seen) == pytest.approx(2.0) and len(seen) >= 2


def test_montecarlo_refuses_before_work_what_would_not_fit(tmp_path, capsys):
    import time

    t0 = time.perf_counter()
    code = main(
        ["montecarlo", str(SCEN / "example1.toml"), "--replicas", "100000000", "--horizon", "60",
         "--out", str(tmp_path / "mc")]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "the Monte Carlo needs" in err and "replicas" in err
    assert time.perf_counter() - t0 < 5 and not (tmp_path / "mc").exists()


def test_montecarlo_estimate_tracks_the_measured_cost():
    """The estimate's terms (benchmarks/bench_mc_kernel.py measures the whole run)."""
    from lagproof.cost import montecarlo_estimate

    kw = {"N": 4, "n": 2, "sample_period": 1e-3, "record_every": 50}
    one = montecarlo_estimate(replicas=1000, horizon=10, chunk_size=500, workers=1, **kw)
    two = montecarlo_estimate(replicas=1000, horizon=10, chunk_size=500, workers=2, **kw)
    assert 1.7 < one.seconds / two.seconds < 2.0  # two chunks on two processes
    longer = montecarlo_estimate(replicas=1000, horizon=60, chunk_size=500, workers=1, **kw)
    assert longer.seconds / one.seconds == pytest.approx(6, rel=0.05)
