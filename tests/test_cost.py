"""Cost before work (lagproof.cost): estimates, refusal with advice, measured peak memory."""

from __future__ import annotations

import subprocess
import sys

import pytest

from lagproof.cost import (
    BASE_BYTES,
    CostError,
    available_memory,
    entry_bits,
    estimate,
    require_affordable,
)


def test_estimates_grow_and_refuse_with_advice(monkeypatch):
    monkeypatch.setenv("LAGPROOF_MEMORY_BYTES", str(8 * 2**30))
    assert available_memory() == 8 * 2**30
    small = require_affordable(4, 2, "margin")
    assert small.bytes >= BASE_BYTES and small.seconds < 1
    with pytest.raises(CostError, match=r"use --feasibility") as exc:
        require_affordable(300, 2, "margin", where="chain300.toml")
    msg = str(exc.value)
    assert "chain300.toml" in msg and "GB" in msg and "N = 300" in msg
    # cvxpy's route (other normalisations, full form) costs n N⁴ with a large constant;
    # refused with the structured route as the advice when that one fits
    with pytest.raises(CostError, match=r'normalisation = "joint"') as exc:
        require_affordable(60, 2, "margin-sdp", where="chain60.toml")
    assert "route 'margin-sdp'" in str(exc.value)
    assert require_affordable(60, 2, "margin").bytes < estimate(60, 2, "margin-sdp").bytes / 20
    with pytest.raises(CostError, match="TB"):
        require_affordable(300, 2, "margin-sdp")
    with pytest.raises(CostError, match="no route fits"):
        require_affordable(20000, 2, "feasibility")
    # astronomically large N: no overflow, still a clean refusal
    with pytest.raises(CostError):
        require_affordable(10**4000, 2, "check")
    assert estimate(100, 2, "check", exact="ldl").seconds > estimate(100, 2, "check").seconds
    monkeypatch.setenv("LAGPROOF_MAX_SECONDS", "1")
    with pytest.raises(CostError, match="CPU time"):
        require_affordable(150, 2, "feasibility")


@pytest.mark.parametrize("bad", [(2.5, 2), (True, 2), (4, 0)])
def test_estimate_validates(bad):
    with pytest.raises((TypeError, ValueError), match=r"N|n"):
        estimate(*bad, "margin")
    with pytest.raises(ValueError, match="route"):
        estimate(4, 2, "fast")


def test_entry_bits_sees_distinct_denominators():
    from fractions import Fraction

    plain = [[Fraction(k, 10**8) for k in range(1, 50)]]
    primes = [[Fraction(1, 10**30 + 2 * k + 1) for k in range(50)]]
    assert entry_bits(plain) < 64 < 40 * 99 < entry_bits(primes)
    assert (
        estimate(10, 2, "check", bits=entry_bits(primes)).seconds
        > 100 * estimate(10, 2, "check").seconds
    )


# VmHWM (peak RSS of this process image): ru_maxrss would include the forking parent's peak
_PROBE = """
import sys
from lagproof.__main__ import main
rc = main(["certify", sys.argv[1], "--out", sys.argv[2]] + sys.argv[3:])
hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM")][0].split()[1]
print(rc, int(hwm) * 1024)
"""


@pytest.mark.slow
@pytest.mark.parametrize(("N", "route"), [(40, "margin"), (40, "feasibility")])
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_estimate_bounds_measured_peak_memory(tmp_path, N, route):
    """Peak RSS of a real run (chain graph) stays below the estimate of its route."""
    edges = [[i, i + 1] for i in range(N)]
    scen = tmp_path / "chain.toml"
    scen.write_text(
        f"[graph]\nN = {N}\nedges = {edges}\n[gains]\nn = 2\n"
        "K1 = { scale = 0.08, values = [1.4, 0.76] }\n"
        "K2 = { scale = 0.12, values = [0.98, 0.86] }\n"
        "beta = { scale = 2.5, values = [0.97, 1.2] }\n"
    )
    extra = ["--feasibility"] if route == "feasibility" else []
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, str(scen), str(tmp_path / "c.json"), *extra],
        capture_output=True,
        text=True,
        check=True,
    )
    rc, peak = map(int, proc.stdout.split()[-2:])
    assert rc == 0, proc.stdout + proc.stderr
    est = estimate(N, 2, route)
    assert peak <= est.bytes, (peak, est)


def test_synthesis_estimate_charges_every_solve_and_refuses_over_the_bound(monkeypatch):
    from lagproof.cost import (
        SYNTHESIS_SECONDS_PER_SOLVE,
        CostError,
        require_affordable_synthesis,
    )

    est = require_affordable_synthesis(4, 2, 909, "s.toml")
    # Example 1's per-joint search: at most 909 solves, measured 599 in 25 s (module doc)
    assert est.seconds >= 909 * SYNTHESIS_SECONDS_PER_SOLVE and est.route == "synthesis"
    monkeypatch.setenv("LAGPROOF_MAX_SECONDS", "10")
    with pytest.raises(CostError, match=r"s\.toml: the synthesis needs up to"):
        require_affordable_synthesis(4, 2, 909, "s.toml")
