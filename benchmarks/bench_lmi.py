"""Benchmark: Theorem 1's margin LMI, full versus structured, solvers, exact certificates.

Seeded random directed graphs with a spanning tree rooted at the leader
(``random_leader_graph(N, seed=N, p=2/N, n_pinned=max(1, N // 8))``), n = 2 joints,
per-joint gains shared by all agents, scaled by the largest row sum d of H:
``K1 = (0.45, 0.25)/d``, ``K2 = (0.47, 0.41)/d``, ``β = (2.4, 3.0)``.  Problem:
maximise t with Φ(P) ⪰ tI, P ⪰ tI, PH + HᵀP ⪰ tI (derived Φ, "joint" normalisation).

Methods: ``feasible`` (:func:`lagproof.certify.certify_feasible`: per-joint Riccati
candidates, then a phase-I barrier; no margin optimisation -- "margin t" is then the float
margin of the certified candidate, "solve" the candidate search), ``clarabel-full``
(one 2nN LMI), ``clarabel-blocks`` (n LMIs of size 2N),
``scs-blocks`` (eps 1e-6), ``scs-fast`` (eps 1e-4; feasibility only, for the
``--cert-sizes``), ``barrier-blocks`` (:func:`lagproof.lmi.maximise_margin_barrier`).
For every returned P: the exact certificate (P rounded to 8 decimals, Φ's blocks proven
positive definite with a margin, P and Q too) and its independent re-check on the full
Φ.  ``rel_err`` is relative to the barrier margin (gap bound ≤ 1e-7 |t|).

Usage::

    python benchmarks/bench_lmi.py [--sizes 4 8 16 32 64] [--cert-sizes 128]
        [--feasible-sizes 4 8 16 32 64 128]
        [--full-max 16] [--clarabel-max 32] [--scs-max 64] [--barrier-max 64]

``end-to-end`` = solve + certify + re-check (for ``feasible`` also building the exact
problem); ``end-to-end CPU`` is the process CPU time of the whole row (all threads), the
number to compare on a shared machine.

Sizes above a method's cap are skipped (Clarabel needs minutes at N = 64).  Timings are
wall-clock on a shared 2-core machine and vary between runs.
"""

from __future__ import annotations

import argparse
import time
from fractions import Fraction

import numpy as np

from lagproof.certify import (
    ExactProblem,
    certify,
    certify_feasible,
    check_certificate,
    to_fraction,
)
from lagproof.graphs import random_leader_graph
from lagproof.lmi import Gains, maximise_margin, maximise_margin_barrier
from lagproof.report import markdown_table


def problem(N: int) -> tuple[np.ndarray, Gains]:
    """The benchmark's graph and gains for N agents."""
    H = random_leader_graph(N, N, p=2.0 / N, n_pinned=max(1, N // 8)).H
    d = float(np.abs(H).sum(axis=1).max())
    return H, Gains.shared(N, [0.45 / d, 0.25 / d], [0.47 / d, 0.41 / d], [2.4, 3.0])


def exact_problem(H: np.ndarray) -> ExactProblem:
    """The benchmark's problem in exact rationals: ``(0.45, 0.25)/d`` etc. as fractions.

    ``to_fraction`` reads a float such as ``0.47 / 12`` as its 17-digit decimal (no
    snapping), which made the exact LDLᵀ ~9x slower at N = 64; the intended gains are
    the short fractions, so they are built exactly here (``H`` and ``d`` are integers).
    """
    N = len(H)
    d = to_fraction(float(np.abs(H).sum(axis=1).max()))
    per_joint = lambda *v: [[Fraction(x) / d for x in v]] * N  # noqa: E731
    beta = [[Fraction("2.4"), Fraction(3)]] * N
    return ExactProblem(
        H.tolist(), per_joint("0.45", "0.25"), per_joint("0.47", "0.41"), beta, "derived", "PH"
    )


def run_feasible(N: int, H: np.ndarray, gains: Gains) -> list:
    """End-to-end exact feasibility certificate (:func:`certify_feasible`, re-checked)."""
    t0 = time.perf_counter()
    prob = exact_problem(H)
    res = certify_feasible(prob, recheck=True)
    total = time.perf_counter() - t0
    s = res.seconds
    margin = next((a.float_margin for a in res.attempts if a.proven), None)
    proof = res.certificate.method if res.proven else ""
    status = f"{res.status}: {res.route}" if res.proven else res.status
    solve = s["candidates"] + s["barrier"]
    ok = bool(res.proven and res.checked)
    return [N, "feasible", status, margin, None, solve, s["certify"], s["check"], ok, proof, total]


def run(N: int, method: str, H: np.ndarray, gains: Gains, ref: float | None) -> list:
    if method == "barrier-blocks":
        res = maximise_margin_barrier(H, gains, lyapunov="PH")
    else:
        solver = "CLARABEL" if method.startswith("clarabel") else "SCS"
        # "scs-fast": a loose first-order solve whose P only has to pass the exact check
        eps, iters = (1e-4, 5000) if method == "scs-fast" else (1e-6, 20000)
        opts = {"SCS": {"eps": eps, "max_iters": iters}}
        res = maximise_margin(
            H,
            gains,
            structured=not method.endswith("full"),
            lyapunov="PH",
            solvers=(solver,),
            solver_opts=opts,
        )
    rel = None if (ref is None or res.t is None) else abs(res.t - ref) / abs(ref)
    cert_s = check_s = None
    proven = False
    how = ""
    if res.P is not None:
        prob = exact_problem(H)
        t0 = time.perf_counter()
        out = certify(prob, res.P, decimals=8)
        cert_s = time.perf_counter() - t0
        proven = out.proven
        if proven:
            how = out.certificate.method
            t0 = time.perf_counter()
            proven = check_certificate(out.certificate).valid
            check_s = time.perf_counter() - t0
    total = res.seconds + (cert_s or 0.0) + (check_s or 0.0)
    return [N, method, res.status, res.t, rel, res.seconds, cert_s, check_s, proven, how, total]


def timed(fn, *args) -> list:
    """``fn(*args)`` (a table row) with the process CPU time of the whole row appended.

    CPU time (all threads of this process) is the figure to compare on a shared machine:
    wall time is inflated by other processes competing for the two cores.
    """
    c0 = time.process_time()
    row = fn(*args)
    return [*row, time.process_time() - c0]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[4, 8, 16, 32, 64])
    ap.add_argument(
        "--cert-sizes",
        type=int,
        nargs="*",
        default=[128],
        help="sizes where only SCS + the exact certificate are run",
    )
    ap.add_argument(
        "--feasible-sizes",
        type=int,
        nargs="*",
        default=[4, 8, 16, 32, 64, 128],
        help="sizes for the end-to-end exact feasibility route",
    )
    ap.add_argument("--full-max", type=int, default=16)
    ap.add_argument("--clarabel-max", type=int, default=32)
    ap.add_argument("--scs-max", type=int, default=64)
    ap.add_argument("--barrier-max", type=int, default=64)
    args = ap.parse_args(argv)
    rows = []
    for N in args.feasible_sizes:
        H, gains = problem(N)
        row = timed(run_feasible, N, H, gains)
        rows.append(row)
        print(markdown_table(HEAD, [row], digits=4).splitlines()[-1], flush=True)
    for N in args.sizes:
        H, gains = problem(N)
        ref = None
        plan = []
        if args.barrier_max >= N:
            plan.append("barrier-blocks")
        if args.full_max >= N:
            plan.append("clarabel-full")
        if args.clarabel_max >= N:
            plan.append("clarabel-blocks")
        if args.scs_max >= N:
            plan.append("scs-blocks")
        for method in plan:
            row = timed(run, N, method, H, gains, ref)
            if method == "barrier-blocks":
                ref = row[3]
            rows.append(row)
            print(markdown_table(HEAD, [row], digits=4).splitlines()[-1], flush=True)
    for N in args.cert_sizes:
        H, gains = problem(N)
        row = timed(run, N, "scs-fast", H, gains, None)
        rows.append(row)
        print(markdown_table(HEAD, [row], digits=4).splitlines()[-1], flush=True)
    print()
    print(markdown_table(HEAD, rows, digits=4))


HEAD = [
    "N",
    "method",
    "status",
    "margin t",
    "rel_err",
    "solve [s]",
    "certify [s]",
    "re-check [s]",
    "proven",
    "proof",
    "end-to-end [s]",
    "end-to-end CPU [s]",
]

if __name__ == "__main__":
    main()
