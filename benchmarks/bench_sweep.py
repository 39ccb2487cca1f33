"""Benchmark of lagproof.sweep: certify 500 random leader graphs on 2 local Dask workers.

Target (issue): 500 random leader graphs with N in {8, 16, 32, 64} (seeded, each sample its
own graph, ``p = min(0.3, 3/N)``, one pinned agent), Example 1's per-joint gains scaled
to the graph (:func:`lagproof.sweep.scaled_gains`), each certified by the fast exact
route (``certify_feasible``), on 2 local workers in at most 10 minutes; report the time
and the share of graphs on which this gain recipe is (exactly) feasible.

Wall time is inflated on the shared 2-core machine; the CPU time is the sum of the
tasks' own ``time.process_time`` (on the workers) plus the driver's.

Run: ``.venv/bin/python benchmarks/bench_sweep.py [--samples 500] [--workers 2] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from lagproof.sweep import expand, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=500)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="sweep output directory (default: a temporary one)")
    a = p.parse_args()
    spec = expand(
        {
            "name": "bench_certify_random",
            "seed": a.seed,
            "base": str(ROOT / "scenarios" / "example1.toml"),
            "random": {
                "samples": a.samples,
                "task": ["certify"],
                "graph": ["random"],
                "N": [8, 16, 32, 64],
                "gains": ["scaled"],
            },
        }
    )
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    t0, c0 = time.perf_counter(), time.process_time()
    res = run_sweep(spec, out, workers=a.workers, progress=True)
    wall, cpu_driver = time.perf_counter() - t0, time.process_time() - c0
    per_n: dict[int, list] = defaultdict(list)
    for r in res.rows:
        per_n[r["N"]].append((bool(r["proven"]), r["result"], r["cpu_seconds"]))
    report = {
        "tasks": len(res.rows),
        "done": res.done,
        "failed": res.failed,
        "skipped": res.skipped,
        "workers": a.workers,
        "wall_s": round(wall, 1),
        "cpu_s_tasks": round(sum(r["cpu_seconds"] for r in res.rows), 1),
        "cpu_s_driver": round(cpu_driver, 1),
        "feasible_share": round(
            sum(v[0] for vs in per_n.values() for v in vs) / max(1, len(res.rows)), 4
        ),
        "per_N": {
            int(N): {
                "graphs": len(vs),
                "proven_feasible": sum(v[0] for v in vs),
                "infeasible_exact": sum(v[1] == "infeasible" for v in vs),
                "unknown": sum(v[1] == "unknown" for v in vs),
                "mean_task_cpu_s": round(sum(v[2] for v in vs) / len(vs), 3),
            }
            for N, vs in sorted(per_n.items())
        },
        "results": str(res.path),
    }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
