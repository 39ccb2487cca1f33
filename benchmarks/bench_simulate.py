"""Benchmark of lagproof.simulate: simulated seconds per wall second.

Adaptive mode (law (14)+(15), ``solve_ivp`` DOP853, same tolerances for both):
the vectorised engine against a straightforward per-agent-loop right-hand side
(one ``NumericArm`` per agent, neighbour sums in Python).  Sampled-data mode
(law (3), ZOH + RK4): the engine's cost per sample against a vectorised
fixed-step RK4 loop over the full closed loop (law evaluated at every stage).

Horizons are short for the big networks so that the run stays bounded (about a
minute on 2 cores).  Finally the run cache (:mod:`lagproof.cache`): a 10 s run of
law (14) computed, then served from the in-process memo and from disk (key
computation, NPZ load and digest check included).
Run: ``.venv/bin/python benchmarks/bench_simulate.py``.
"""

from __future__ import annotations

import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from lagproof.cache import SimulationCache
from lagproof.controllers import Eq3Gains, Eq3Law, Eq14Gains, Eq14Law, GraphArrays
from lagproof.dynamics import ArmParameters
from lagproof.graphs import random_leader_graph
from lagproof.leaders import SinusoidLeader
from lagproof.models import planar_arm
from lagproof.simulate import InitialState, Network, simulate

RTOL, ATOL = 1e-6, 1e-8
LEADER = SinusoidLeader(amp=[0.25, 0.375], freq=[0.6 * np.pi] * 2, phase=[np.pi / 2, 0.0])
#: (N, horizon of the adaptive comparison in s, samples of the sampled-data comparison)
CASES = ((4, 1.0, 2000), (64, 0.1, 500), (1024, 0.01, 100))


def _network(N: int, seed: int = 0) -> tuple[Network, list[ArmParameters], GraphArrays]:
    rng = np.random.default_rng(seed)
    params = [
        ArmParameters.uniform_rods(m=rng.uniform(1, 2, 2), l=rng.uniform(1, 2.5, 2))
        for _ in range(N)
    ]
    g = random_leader_graph(N, seed, p=min(0.3, 3.0 / N))
    graph = GraphArrays.from_leader_graph(g)
    return Network(planar_arm(2).numeric(params), graph), params, graph


def _initial(N: int, p: int, seed: int = 1) -> InitialState:
    rng = np.random.default_rng(seed)
    return InitialState(
        rng.uniform(-1, 1, (N, 2)), rng.uniform(-1, 1, (N, 2)), rng.uniform(0.5, 2, (N, p))
    )


def _loop_baseline(params, graph, c1, gamma, init, horizon):
    """Per-agent Python loop RHS of law (14)+(15), as a first implementation would be."""
    arms = [planar_arm(2).numeric(p) for p in params]
    N, n, d = len(arms), 2, arms[0].d
    A, b = graph.adjacency, graph.pinning
    nbrs = [np.nonzero(A[i])[0] for i in range(N)]

    def rhs(t, y):
        x = y.reshape(N, 2 * n + d)
        lead = LEADER.signals(t)
        out = np.empty_like(x)
        for i in range(N):
            q, dq, th = x[i, :n], x[i, n : 2 * n], x[i, 2 * n :]
            e = b[i] * (q - lead.q0)
            de = b[i] * (dq - lead.dq0)
            for j in nbrs[i]:
                e = e + A[i, j] * (q - x[j, :n])
                de = de + A[i, j] * (dq - x[j, n : 2 * n])
            vs, dvs = lead.dq0 - c1 * e, lead.ddq0 - c1 * de
            z = dq - vs
            Y = arms[i].Y(q, dq, vs, dvs)
            tau = Y @ th - z
            ddq = np.linalg.solve(arms[i].M(q), tau - arms[i].C(q, dq) @ dq - arms[i].G(q))
            out[i] = np.concatenate([dq, ddq, -gamma * Y.T @ z])
        return out.ravel()

    y0 = np.concatenate([init.q, init.dq, init.est], axis=1).ravel()
    sol = solve_ivp(rhs, (0, horizon), y0, method="DOP853", rtol=RTOL, atol=ATOL)
    return sol


def _rk4_loop(net, law, init, h, K):
    """Vectorised fixed-step RK4 on the closed loop (law re-evaluated at every stage)."""
    fast, graph = net.fast, net.graph

    def f(t, q, dq, est):
        terms = fast.terms(q, dq)
        tau, dest = law.evaluate(t, q, dq, est, LEADER.signals(t), graph, terms, fast)
        return dq, fast.forward(q, dq, tau), dest

    q, dq, est = init.q.copy(), init.dq.copy(), init.est.copy()
    for k in range(K):
        t = k * h
        k1 = f(t, q, dq, est)
        k2 = f(t + h / 2, *(x + h / 2 * dx for x, dx in zip((q, dq, est), k1, strict=True)))
        k3 = f(t + h / 2, *(x + h / 2 * dx for x, dx in zip((q, dq, est), k2, strict=True)))
        k4 = f(t + h, *(x + h * dx for x, dx in zip((q, dq, est), k3, strict=True)))
        q, dq, est = (
            x + h / 6 * (a + 2 * b + 2 * c + d)
            for x, a, b, c, d in zip((q, dq, est), k1, k2, k3, k4, strict=True)
        )
    return q


def _best(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    print(f"adaptive mode (law (14)+(15), DOP853 rtol={RTOL:g} atol={ATOL:g})")
    print("| N | horizon s | engine sim-s/s | loop sim-s/s | speed-up | max |Δq| |")
    print("|---|---|---|---|---|---|")
    law14 = Eq14Law(Eq14Gains(c1=0.73, Gamma=8.5))
    for N, horizon, _ in CASES:
        net, params, graph = _network(N)
        init = _initial(N, net.d)
        t_eng, res = _best(
            lambda net=net, init=init, horizon=horizon: simulate(
                net,
                law14,
                LEADER,
                init,
                horizon,
                mode="adaptive",
                rtol=RTOL,
                atol=ATOL,
                output_dt=horizon,
            ),
            3,
        )
        t_loop, sol = _best(
            lambda params=params, graph=graph, init=init, horizon=horizon: _loop_baseline(
                params, graph, 0.73, 8.5, init, horizon
            ),
            1,
        )
        dq = np.max(np.abs(sol.y[:, -1].reshape(N, -1)[:, :2] - res.q[-1]))
        print(
            f"| {N} | {horizon:g} | {horizon / t_eng:.3g} | {horizon / t_loop:.3g} | "
            f"{t_loop / t_eng:.1f}x | {dq:.1e} |"
        )

    print("\nsampled-data mode (law (3), ZOH h = 1 ms, RK4 between samples)")
    print("| N | samples | engine us/sample | RK4 loop us/step | engine/RK4 |")
    print("|---|---|---|---|---|")
    h = 1e-3
    for N, _, K in CASES:
        net, _, _ = _network(N)
        law3 = Eq3Law(Eq3Gains(K1=0.1, K2=0.1, K3=0.5, beta=2.5, gamma=0.8))
        init = _initial(N, 2)
        t_eng, _ = _best(
            lambda net=net, law3=law3, init=init, K=K: simulate(
                net, law3, LEADER, init, K * h, mode="sampled", sample_period=h
            ),
            2,
        )
        t_rk4, _ = _best(
            lambda net=net, law3=law3, init=init, K=K: _rk4_loop(net, law3, init, h, K), 2
        )
        print(
            f"| {N} | {K} | {t_eng / K * 1e6:.0f} | {t_rk4 / K * 1e6:.0f} | {t_eng / t_rk4:.2f} |"
        )

    print("\nrun cache (law (14)+(15), N = 4, 10 s, DOP853 rtol=1e-8)")
    print("| served by | ms |")
    print("|---|---|")
    net, _, _ = _network(4)
    init = _initial(4, net.d)
    args = (net, law14, LEADER, init, 10.0)
    with tempfile.TemporaryDirectory() as tmp:
        cache = SimulationCache(tmp)
        t_cold, _ = _best(lambda: cache.simulate(*args), 1)
        t_memo, _ = _best(lambda: cache.simulate(*args), 5)
        t_disk, _ = _best(lambda: SimulationCache(tmp).simulate(*args), 5)
    for name, t in (("integration (miss)", t_cold), ("memo", t_memo), ("disk", t_disk)):
        print(f"| {name} | {t * 1e3:.3g} |")


if __name__ == "__main__":
    main()
