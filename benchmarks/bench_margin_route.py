"""Benchmark: ``python -m lagproof certify`` on the margin goal, estimate versus measurement.

Chain graphs (leader -> 1 -> 2 -> ... -> N, the hostile-input issue's example), n = 2,
the gains of ``tests/test_cost.py``.  Each row is one fresh interpreter running the CLI
in-process (``lagproof.__main__.main``) and reporting its own peak resident size
(``VmHWM``) and CPU time, next to ``lagproof.cost``'s estimate of the route:

* ``margin`` -- the default (``normalisation = "joint"``, ``structured = true``): lagproof's
  structured interior point, no cvxpy;
* ``margin-sdp`` -- ``structured = false`` forces cvxpy + Clarabel on the full LMI (the
  route ``normalisation = "trace"``/``"unit"`` also take).

Usage::

    python benchmarks/bench_margin_route.py [--sizes 20 40 60 90 120] [--sdp-sizes 10 20 30]

Timings are CPU seconds of the whole run (start-up, solve, exact certificate) on a shared
2-core machine and vary between runs; the estimate must stay above the measurement.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from lagproof.cost import estimate
from lagproof.report import markdown_table

_PROBE = """
import resource, sys
from lagproof.__main__ import main
rc = main(["certify", sys.argv[1], "--out", sys.argv[2]])
hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM")][0].split()[1]
ru = resource.getrusage(resource.RUSAGE_SELF)
print("PROBE", rc, int(hwm) * 1024, ru.ru_utime + ru.ru_stime)
"""


def scenario(N: int, structured: bool) -> str:
    """The chain scenario of ``N`` followers (TOML text)."""
    edges = [[i, i + 1] for i in range(N)]
    text = (
        f"[graph]\nN = {N}\nedges = {edges}\n[gains]\nn = 2\n"
        "K1 = { scale = 0.08, values = [1.4, 0.76] }\n"
        "K2 = { scale = 0.12, values = [0.98, 0.86] }\n"
        "beta = { scale = 2.5, values = [0.97, 1.2] }\n"
    )
    return text if structured else text + "[lmi]\nstructured = false\n"


def run(N: int, route: str, folder: Path) -> list:
    """One CLI run: route, N, margin line, measured and estimated memory and CPU time."""
    scen = folder / f"chain{N}_{route}.toml"
    scen.write_text(scenario(N, route == "margin"))
    env = {**os.environ, "LAGPROOF_MAX_SECONDS": "1e6"}  # measure, do not refuse
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, str(scen), str(folder / "c.json")],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    probe = [x for x in proc.stdout.splitlines() if x.startswith("PROBE")]
    if not probe:
        return [route, N, "failed: " + proc.stderr.strip().splitlines()[-1], "", "", "", ""]
    _, rc, peak, cpu = probe[0].split()
    solver = next((x for x in proc.stdout.splitlines() if x.startswith("solver")), "")
    est = estimate(N, 2, route)
    return [
        route,
        N,
        f"rc {rc}; " + solver.split(": ", 1)[-1],
        f"{int(peak) / 2**20:.0f}",
        f"{est.bytes / 2**20:.0f}",
        f"{float(cpu):.1f}",
        f"{est.seconds:.1f}",
    ]


def main() -> None:
    """Run the benchmark and print a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[20, 40, 60, 90, 120])
    ap.add_argument("--sdp-sizes", type=int, nargs="*", default=[10, 20, 30])
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for N in args.sdp_sizes:
            rows.append(run(N, "margin-sdp", folder))
            print(rows[-1], flush=True)
        for N in args.sizes:
            rows.append(run(N, "margin", folder))
            print(rows[-1], flush=True)
    head = ["route", "N", "outcome", "peak MiB", "est. MiB", "CPU s", "est. CPU s"]
    print(markdown_table(head, rows))


if __name__ == "__main__":
    main()
