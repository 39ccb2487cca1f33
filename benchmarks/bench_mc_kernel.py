"""Benchmark of the Monte Carlo against its floor: the fused per-agent kernels alone.

The reference workload of the speed issue: ``montecarlo scenarios/example1.toml --replicas
1000 --horizon 60 --law 3`` (4,000 agents, 60,000 ZOH samples of RK4).  Measured here:

* **floor** — the compiled kernels alone on 4,000 agents: one ZOH+RK4 sample of the plant
  (:meth:`lagproof.kernels.PlantKernel.rk4`) plus one evaluation of law (3)
  (``lagproof.kernels._eq3_family``) per sample, no Python in between; times 60,000 samples;
* **engine** — :func:`lagproof.robustness.monte_carlo` on the same workload (a shorter
  horizon, ``--horizon``, scaled to 60 s: its cost is linear in the horizon), with the
  kernels and with the numpy reference path (``LAGPROOF_KERNELS=numpy``, in a subprocess);
* the ratio engine / floor.

Run: ``.venv/bin/python benchmarks/bench_mc_kernel.py [--horizon 4] [--workers 1]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REPLICAS, AGENTS_PER, SAMPLES_60S = 1000, 4, 60_000


def floor(samples: int = 2000) -> float:
    """Seconds per ZOH sample of 4,000 agents through the fused kernels alone."""
    from lagproof.dynamics import ArmParameters
    from lagproof.kernels import law_kernel, plant_kernel
    from lagproof.models import planar_arm

    arm = planar_arm(2)
    pk, lk = plant_kernel(arm), law_kernel("eq3_family")
    N = REPLICAS * AGENTS_PER
    rng = np.random.default_rng(0)
    num = arm.numeric([ArmParameters.uniform_rods([1.2, 1.4], [1.8, 2.3])] * N)
    theta = np.ascontiguousarray(np.broadcast_to(num.theta, (N, num.theta.shape[-1])), float)
    g = np.full(N, 9.8)
    q, dq = rng.normal(0, 0.1, (N, 2)), rng.normal(0, 0.1, (N, 2))
    est, e = np.zeros((N, 2)), rng.normal(0, 0.01, (N, 2))
    dist = tuple(np.ascontiguousarray(rng.uniform(0.1, 1, (N, 2))) for _ in range(3))
    gains = [np.full((N, 2), v) for v in (0.2, 2.5, 0.5)]
    z2, tau, dest = np.zeros(2), np.empty((N, 2)), np.empty((N, 2))
    pw = np.full(N, 2.0)
    t0 = time.perf_counter()
    for k in range(samples):
        T = pk.terms(q, dq, theta, g)
        lk(e, dq, est, z2, z2, *gains, pw, 0, 0.4, True, T, tau, dest)
        q, dq = pk.rk4(q, dq, tau * 0.0, theta, g, dist, k * 1e-3, 1e-3, 1)
    return (time.perf_counter() - t0) / samples


def engine(horizon: float, workers: int) -> dict:
    from lagproof.robustness import monte_carlo
    from lagproof.scenario import load_scenario

    sc = load_scenario(ROOT / "scenarios" / "example1.toml", require_gains=False)
    setup = sc.setup("3", replace(sc.settings, horizon=horizon))
    t0, c0 = time.perf_counter(), time.process_time()
    kw = {"workers": workers} if workers != 1 else {}
    res = monte_carlo(setup, sc.perturbations, REPLICAS, seed=0, **kw)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"wall_s": wall, "cpu_s": cpu, "rows": len(res.rows)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--horizon", type=float, default=4.0)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--engine-only", action="store_true", help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.engine_only:
        print(json.dumps(engine(a.horizon, a.workers)))
        return
    per_sample = floor()
    scale = 60.0 / a.horizon
    out = {"floor_s_60": round(per_sample * SAMPLES_60S, 1)}
    runs = {}
    for label, env in (("kernels", {}), ("numpy", {"LAGPROOF_KERNELS": "numpy"})):
        cmd = [sys.executable, __file__, "--engine-only", "--horizon", str(a.horizon)]
        cmd += ["--workers", str(a.workers)]
        r = subprocess.run(
            cmd, env={**os.environ, **env, "TQDM_DISABLE": "1"}, capture_output=True, text=True,
            check=True,
        )  # fmt: skip
        runs[label] = json.loads(r.stdout.strip().splitlines()[-1])
        out[f"{label}_wall_s_60"] = round(runs[label]["wall_s"] * scale, 1)
        out[f"{label}_cpu_s_60"] = round(runs[label]["cpu_s"] * scale, 1)
    out["kernels_over_floor"] = round(out["kernels_wall_s_60"] / out["floor_s_60"], 2)
    out["numpy_over_kernels"] = round(out["numpy_wall_s_60"] / out["kernels_wall_s_60"], 2)
    out["note"] = f"engine measured at {a.horizon} s and scaled x{scale:g} (linear in horizon)"
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
