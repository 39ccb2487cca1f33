"""Benchmark: symbolic derivation + property proofs, and vectorised numeric evaluation.

Run ``python benchmarks/bench_dynamics.py``.  Each derivation is timed in a fresh
subprocess (the library caches derivations per process).  Targets (issue 2):
derivation plus proofs under 5 s for n = 2 and 60 s for n = 3; M, C, G, Y for
1,000 agents at once under 5 ms.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

_CHILD = """
import time
t0 = time.perf_counter()
from lagproof.models import planar_arm
from lagproof.properties import check_property2, check_property3, alternative_coriolis
t1 = time.perf_counter()
arm = planar_arm({n})
arm.M, arm.C, arm.G, arm.regressor()
t2 = time.perf_counter()
assert check_property2(arm).holds and check_property3(arm).holds
if {n} > 1:
    assert not check_property2(arm, alternative_coriolis(arm)).holds
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def derivation_times(n: int) -> tuple[float, float, float]:
    out = subprocess.run(
        [sys.executable, "-c", _CHILD.format(n=n)], capture_output=True, text=True, check=True
    )
    return tuple(float(x) for x in out.stdout.split())


def numeric_times(K: int = 1000, repeats: int = 200) -> dict[str, float]:
    from lagproof.dynamics import ArmParameters
    from lagproof.models import planar_arm

    rng = np.random.default_rng(0)
    arm = planar_arm(2)
    plist = [ArmParameters.uniform_rods(1 + rng.random(2), 1 + rng.random(2)) for _ in range(K)]
    num = arm.numeric(plist)
    q, dq, xi, dxi = rng.normal(size=(4, K, 2))
    calls = {
        "M": lambda: num.M(q),
        "C": lambda: num.C(q, dq),
        "G": lambda: num.G(q),
        "Y": lambda: num.Y(q, dq, xi, dxi),
    }
    out = {}
    for name, f in calls.items():
        f()
        best = np.inf
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(repeats):
                f()
            best = min(best, (time.perf_counter() - t) / repeats)
        out[name] = best
    out["M+C+G+Y"] = sum(out.values())
    return out


def main() -> None:
    print("| n | import (s) | derive M, C, G, Y (s) | prove Prop. 2, 3 (s) | total (s) |")
    print("|---|---|---|---|---|")
    for n in (1, 2, 3):
        imp, der, prf = derivation_times(n)
        print(f"| {n} | {imp:.2f} | {der:.2f} | {prf:.2f} | {der + prf:.2f} |")
    print()
    print("| numeric, 1000 agents | time per call (ms) |")
    print("|---|---|")
    for name, t in numeric_times().items():
        print(f"| {name} | {t * 1e3:.3f} |")


if __name__ == "__main__":
    main()
