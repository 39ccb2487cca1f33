"""Tests of lagproof.cache (content-addressed run cache).

The runs are the closed loops of scenarios/example{1,2}.toml (tests/_scenarios.py).  The
paper's shared runs (paper_repro.runs) through the cache: tests/paper/test_cache_paper.py.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import lagproof.cache as cache_mod
from lagproof.cache import (
    CACHE_ENV,
    SimulationCache,
    UncacheableInput,
    canonical,
    default_cache_dir,
    simulation_key,
)
from lagproof.controllers import Eq14Gains, Eq14Law
from lagproof.dynamics import ArmParameters
from lagproof.leaders import FunctionLeader, SinusoidLeader
from lagproof.simulate import (
    DEFAULT_RTOL,
    InitialState,
    Network,
    SimulationResult,
    SinusoidDisturbance,
    simulate,
)
from tests._scenarios import closed_loop

#: Short horizons: the cache logic does not depend on the length of a run.
T_ADAPTIVE = 0.3
T_SAMPLED = 0.05


def _ex2_args(horizon: float = T_ADAPTIVE):
    s = closed_loop("example2")
    return (s.network, s.law, s.leader, s.initial, horizon)


def _assert_same_result(a: SimulationResult, b: SimulationResult) -> None:
    for f in dataclasses.fields(SimulationResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        else:
            assert x == y, f.name


def test_hit_miss_and_equal_to_uncached(tmp_path):
    args = _ex2_args()
    c = SimulationCache(tmp_path)
    r1 = c.simulate(*args)
    assert (c.stats.misses, c.stats.memory_hits, c.stats.disk_hits) == (1, 0, 0)
    r2 = c.simulate(*args)
    assert r2 is r1 and c.stats.memory_hits == 1
    fresh = SimulationCache(tmp_path)  # a new process: only the disk is shared
    r3 = fresh.simulate(*args)
    assert (fresh.stats.disk_hits, fresh.stats.misses) == (1, 0)
    uncached = simulate(*args)
    _assert_same_result(r1, uncached)
    _assert_same_result(r3, uncached)
    # sampled mode with the optional arrays (hold, fine window)
    s = closed_loop("example1")
    kw = dict(fine_window=0.02, record_every=2, hold=np.array([1, 1, 2, 1]))
    r4 = c.simulate(s.network, s.law, s.leader, s.initial, T_SAMPLED, **kw)
    r5 = SimulationCache(tmp_path).simulate(s.network, s.law, s.leader, s.initial, T_SAMPLED, **kw)
    _assert_same_result(r5, simulate(s.network, s.law, s.leader, s.initial, T_SAMPLED, **kw))
    _assert_same_result(r4, r5)


def test_cached_results_are_read_only(tmp_path):
    r = SimulationCache(tmp_path).simulate(*_ex2_args())
    with pytest.raises(ValueError, match="read-only"):
        r.q[0, 0, 0] = 1.0
    r2 = SimulationCache(tmp_path).simulate(*_ex2_args())  # loaded from disk
    with pytest.raises(ValueError, match="read-only"):
        r2.tau[...] = 0.0


def _key(*args, **kw) -> str:
    return simulation_key(*args, **kw)[0]


def _with_params(s, agent: int, **change):
    """Example 2 with one agent's physical parameters changed."""
    params = list(s.network.plant.params)
    params[agent] = dataclasses.replace(params[agent], **change)
    plant = s.network.plant.arm.numeric(params)
    return Network(plant, s.network.graph, s.network.disturbance)


def test_key_changes_with_every_input():
    s, e = closed_loop("example2"), closed_loop("example1")
    base = _key(*_ex2_args())
    assert base == _key(*_ex2_args())  # stable
    assert len(base) == 64
    H = np.asarray(s.network.graph.H).copy()
    H[1, 1] += 1.0  # one more pinning weight
    q_moved = np.array(s.initial.q)
    q_moved[2, 1] += 1e-12  # a bit-level change of one initial angle
    m2 = tuple(np.array(s.network.plant.params[0].m) * [1.0, 1.0 + 1e-9])
    variants = {
        "arm parameters": (_with_params(s, 0, m=m2), s.law, s.leader, s.initial, T_ADAPTIVE),
        "graph": (Network(s.network.plant, H), s.law, s.leader, s.initial, T_ADAPTIVE),
        "gains": (s.network, Eq14Law(Eq14Gains(c1=0.75, Gamma=8.5)), s.leader, s.initial, 0.3),
        "leader": (s.network, s.law, SinusoidLeader([0.25, 0.3], [1.0, 1.0]), s.initial, 0.3),
        "initial state": (
            s.network,
            s.law,
            s.leader,
            InitialState(q_moved, s.initial.dq, s.initial.est),
            T_ADAPTIVE,
        ),
        "horizon": _ex2_args(T_ADAPTIVE + 0.01),
    }
    keys = {name: _key(*args) for name, args in variants.items()}
    settings = {
        "mode": dict(mode="sampled"),
        "rtol": dict(rtol=1e-7),
        "atol": dict(atol=1e-10),
        "method": dict(method="RK45"),
        "output_dt": dict(output_dt=0.02),
        "max_step": dict(max_step=0.1),
        "state_bound": dict(state_bound=1e5),
    }
    keys.update({name: _key(*_ex2_args(), **kw) for name, kw in settings.items()})
    # sampled-mode settings and the disturbance, on Example 1
    e_args = (e.network, e.law, e.leader, e.initial, T_SAMPLED)
    e_base = _key(*e_args)
    dist = dataclasses.replace(e.network.disturbance, scale=0.61)
    keys["disturbance"] = _key(Network(e.network.plant, e.network.graph, dist), *e_args[1:])
    for name, kw in {
        "sample_period": dict(sample_period=5e-4),
        "substeps": dict(substeps=2),
        "record_every": dict(record_every=2),
        "hold": dict(hold=np.array([1, 2, 1, 1])),
        "fine_window": dict(fine_window=0.01),
    }.items():
        keys[name] = _key(*e_args, **kw)
    assert base not in keys.values() and e_base not in keys.values()
    assert len(set(keys.values())) == len(keys), "two different inputs share a key"
    # what does not change the result does not change the key
    assert _key(*_ex2_args(), rtol=DEFAULT_RTOL, max_evals=10**7, max_wall_time=5.0) == base
    assert _key(*_ex2_args(), sample_period=5e-4) == base  # irrelevant to an adaptive run
    assert _key(*e_args, rtol=1e-3) == e_base  # irrelevant to a sampled run


def test_key_changes_with_the_code(monkeypatch):
    args = _ex2_args()
    key, doc = simulation_key(*args)
    sources = doc["code"]["sources"]
    for module in ("lagproof.simulate", "lagproof.controllers", "lagproof.dynamics"):
        assert module in sources  # the modules that compute the run
    real = cache_mod._source_digest
    monkeypatch.setattr(cache_mod, "_CODE_FINGERPRINTS", {})
    monkeypatch.setattr(
        cache_mod,
        "_source_digest",
        lambda name: "0" * 64 if name == "lagproof.controllers" else real(name),
    )
    assert simulation_key(*args)[0] != key


def test_classes_met_in_the_inputs_are_in_the_code_fingerprint():
    s = closed_loop("example2")

    class LocalLaw(Eq14Law):  # defined in this test module: its source is part of the key
        pass

    doc = simulation_key(s.network, LocalLaw(s.law.gains), s.leader, s.initial, T_ADAPTIVE)[1]
    assert __name__ in doc["code"]["sources"]


def _entry_files(c: SimulationCache, args) -> tuple[str, Path, Path]:
    key = _key(*args)
    npz, meta = c.paths(key)
    return key, npz, meta


@pytest.mark.parametrize(
    "damage", ["truncate_npz", "flip_npz_byte", "wrong_digest", "bad_json", "missing_npz"]
)
def test_corrupt_entry_is_recomputed(tmp_path, damage):
    args = _ex2_args()
    good = SimulationCache(tmp_path).simulate(*args)
    c = SimulationCache(tmp_path)
    _, npz, meta = _entry_files(c, args)
    assert npz.is_file() and meta.is_file()
    if damage == "truncate_npz":
        npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])
    elif damage == "flip_npz_byte":
        data = bytearray(npz.read_bytes())
        data[len(data) // 2] ^= 0xFF  # inside the array data (one flipped bit pattern)
        npz.write_bytes(bytes(data))
    elif damage == "wrong_digest":
        m = json.loads(meta.read_text())
        m["arrays"]["q"] = "0" * 64
        meta.write_text(json.dumps(m))
    elif damage == "bad_json":
        meta.write_text('{"key": ')
    else:
        npz.unlink()  # a partial entry: metadata without arrays
    with pytest.warns(RuntimeWarning, match="damaged"):
        r = c.simulate(*args)
    assert (c.stats.corrupt, c.stats.misses, c.stats.disk_hits) == (1, 1, 0)
    _assert_same_result(r, good)
    again = SimulationCache(tmp_path)  # rewritten: valid again
    _assert_same_result(again.simulate(*args), good)
    assert again.stats.disk_hits == 1 and again.stats.corrupt == 0


def test_uncacheable_inputs_run_uncached(tmp_path):
    s = closed_loop("example2")
    lead = FunctionLeader(n=2, q0=lambda t: s.leader.signals(t).q0)
    with pytest.raises(UncacheableInput, match=r"leader\.q0"):
        simulation_key(s.network, s.law, lead, s.initial, 0.05)
    c = SimulationCache(tmp_path)
    r = c.simulate(s.network, s.law, lead, s.initial, 0.05)
    assert c.stats.uncacheable == 1 and r.t[-1] == pytest.approx(0.05)
    assert not any(tmp_path.iterdir())  # nothing written
    with pytest.raises(UncacheableInput):
        canonical(print)


def test_canonical_is_bit_exact():
    assert canonical(0.1) != canonical(float(np.nextafter(0.1, 1.0)))  # one ulp apart
    assert canonical(np.float64(0.1)) == canonical(0.1)
    assert canonical(1) != canonical(1.0) and canonical(True) != canonical(1)
    a = np.arange(4.0)
    assert canonical(a) == canonical(a.copy()) != canonical(a.reshape(2, 2))
    p = ArmParameters(m=(1.0, 2.0), l=(1.0, 1.0), lc=(0.5, 0.5), J=(0.1, 0.1))
    assert canonical(p) == canonical(dataclasses.replace(p))
    assert canonical(p) != canonical(dataclasses.replace(p, g=9.81))


def test_active_block_routes_simulate_through_the_cache(tmp_path):
    c = SimulationCache(tmp_path)
    with c.active():
        r1 = simulate(*_ex2_args())
        r2 = simulate(*_ex2_args())
    assert r1 is r2 and (c.stats.misses, c.stats.memory_hits) == (1, 1)
    simulate(*_ex2_args())  # outside the block: not served by the cache
    assert c.stats.memory_hits == 1


def test_default_directory(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "elsewhere"))
    assert default_cache_dir() == (tmp_path / "elsewhere").resolve()
    monkeypatch.delenv(CACHE_ENV)
    monkeypatch.chdir(tmp_path)  # never relative to the working directory
    d = default_cache_dir()
    assert d.is_absolute() and tmp_path not in d.parents
    root = Path(cache_mod.__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file():  # a source checkout: the git-ignored folder
        assert d == root / ".lagproof-cache"
        assert ".lagproof-cache/" in (root / ".gitignore").read_text().splitlines()


def test_unwritable_directory_keeps_results_in_memory(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    c = SimulationCache(blocker / "cache")
    with pytest.warns(RuntimeWarning, match="not writable"):
        r = c.simulate(*_ex2_args())
    assert c.simulate(*_ex2_args()) is r


def test_disturbance_dataclass_is_canonical():
    d = SinusoidDisturbance(2, 0.5, (1.0,), (2.0,), (0.0,), ("sin",))
    assert canonical(d) == canonical(SinusoidDisturbance(2, 0.5, (1.0,), (2.0,), (0.0,), ("sin",)))
    assert canonical(d) != canonical(dataclasses.replace(d, kind=("cos",)))
