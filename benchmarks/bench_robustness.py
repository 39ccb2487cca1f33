"""Benchmark of lagproof.robustness: a Monte Carlo of Example 1 costs about one big simulation.

Target (issue): 1,000 replicas of Example 1, 60 s simulated, law (3) with ZOH 1 ms,
in at most 5 minutes on this machine, and the ratio against running the replicas one
after another.  The replicas use the perturbation ranges of ``scenarios/example1.toml``
with the sampling period held at 1 ms (``hold = 1``); they are simulated in chunks of
``--chunk-size`` replicas as one block-diagonal network each.

The one-after-another baseline is the same code with ``chunk_size = 1`` on the first
``--sequential`` replicas (default 10), extrapolated linearly to all replicas (each
replica costs the same there; running 1,000 of them would take hours).  Both runs
report wall and CPU time (``time.process_time``); on the shared 2-core machine wall
times are inflated by the other processes, CPU times much less.

Run: ``.venv/bin/python benchmarks/bench_robustness.py [--replicas 1000] [--horizon 60]``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from lagproof.robustness import monte_carlo
from lagproof.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--replicas", type=int, default=1000)
    p.add_argument("--horizon", type=float, default=60.0)
    p.add_argument("--chunk-size", type=int, default=500)
    p.add_argument("--sequential", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="also write the summary JSON here")
    a = p.parse_args()
    sc = load_scenario(ROOT / "scenarios" / "example1.toml", require_gains=False)
    setup = sc.setup("3", replace(sc.settings, horizon=a.horizon, sample_period=1e-3))
    ranges = replace(sc.perturbations, hold=(1, 1))
    t0, c0 = time.perf_counter(), time.process_time()
    res = monte_carlo(setup, ranges, a.replicas, seed=a.seed, chunk_size=a.chunk_size)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    t1, c1 = time.perf_counter(), time.process_time()
    seq = monte_carlo(setup, ranges, a.sequential, seed=a.seed, chunk_size=1)
    swall, scpu = time.perf_counter() - t1, time.process_time() - c1
    per_w, per_c = swall / a.sequential, scpu / a.sequential
    same = all(
        x["status"] == y["status"]
        and abs(x["residual_q"] - y["residual_q"]) <= 1e-9 * abs(y["residual_q"])
        for x, y in zip(res.rows[: a.sequential], seq.rows, strict=True)
    )
    out = {
        "replicas": a.replicas,
        "horizon_s": a.horizon,
        "chunk_size": a.chunk_size,
        "together": {"wall_s": round(wall, 1), "cpu_s": round(cpu, 1)},
        "one_after_another": {
            "replicas_timed": a.sequential,
            "wall_s_per_replica": round(per_w, 2),
            "cpu_s_per_replica": round(per_c, 2),
            "extrapolated_wall_s": round(per_w * a.replicas, 0),
            "extrapolated_cpu_s": round(per_c * a.replicas, 0),
        },
        "ratio_wall": round(per_w * a.replicas / wall, 1),
        "ratio_cpu": round(per_c * a.replicas / cpu, 1),
        "first_replicas_agree": same,
        "counts": res.summary["laws"]["3"]["counts"],
    }
    print(json.dumps(out, indent=1))
    if a.out:
        Path(a.out).write_text(json.dumps({**out, "summary": res.summary}, indent=1) + "\n")


if __name__ == "__main__":
    main()
