"""paper_repro.runs (the paper's shared runs) through lagproof.cache (tests/test_cache.py)."""

from __future__ import annotations

import pytest

from lagproof.cache import CACHE_ENV
from lagproof.simulate import simulate
from paper_repro.examples import example2
from tests.test_cache import _assert_same_result


def _ex2_args(horizon: float):
    """The paper's Example 2 (paper_repro.examples), as paper_repro.runs simulates it."""
    s = example2()
    return (s.network, s.law, s.leader, s.initial, horizon)


def test_paper_run_is_shared_through_the_cache(monkeypatch, tmp_path):
    from paper_repro import runs

    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    horizon = 0.37  # not used elsewhere: the set-up function's own memo misses
    r = runs.paper_run("example2", horizon=horizon)
    c = runs.run_cache()
    assert c.directory == tmp_path.resolve() and c.stats.misses == 1
    assert any(tmp_path.iterdir())
    _assert_same_result(r, simulate(*_ex2_args(horizon), output_dt=0.01))
    with pytest.raises(ValueError, match="unknown run"):
        runs.paper_run("example3")
    with pytest.raises(TypeError, match="paper_run"):
        runs.paper_run("example2", horizn=1.0)


@pytest.mark.slow
def test_prefetch_computes_in_a_worker_and_shares_through_the_disk(monkeypatch, tmp_path):
    from paper_repro import runs

    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(runs, "_LANES", [])  # this test's workers only
    jobs = (("example2", {"horizon": 0.23}), ("example2", {"horizon": 0.29}))
    assert runs.prefetch(jobs, workers=1) == 1
    assert runs.prefetch(jobs, workers=1) == 0  # once per process
    lanes = runs._LANES[0]
    for p in lanes.procs:
        assert p.wait(timeout=300) == 0
    assert (lanes.folder / "0.done").exists() and (lanes.folder / "1.done").exists()
    r = runs.paper_run("example2", horizon=0.29)
    c = runs.run_cache()
    assert c.stats.disk_hits == 1 and c.stats.misses == 0  # computed by the worker
    _assert_same_result(r, simulate(*_ex2_args(0.29), output_dt=0.01))
    lanes.stop()
    assert not lanes.folder.exists()
