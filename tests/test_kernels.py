"""Tests of lagproof.kernels: the compiled plant step and law kernel against the numpy path.

The numpy path (``LAGPROOF_KERNELS=numpy``) is the reference implementation: the same
RK4 and the same law, written as array operations over all agents.  The kernels perform
the same IEEE operations in the same order, so they agree to the rounding of the
transcendental functions (here bit for bit on the 2-link arm; ``KERNEL_AGREEMENT``
allows for a libm that rounds ``sin``/``cos`` differently from numpy's).
"""

from __future__ import annotations

import numpy as np
import pytest

from lagproof.controllers import Eq3FamilyLaw, Eq3Gains, Eq3Law, Eq12Law, GraphArrays
from lagproof.dynamics import ArmParameters
from lagproof.kernels import KERNEL_ENV, law_kernel, plant_kernel
from lagproof.leaders import SinusoidLeader
from lagproof.models import planar_arm
from lagproof.simulate import FastPlant, InitialState, Network, SinusoidDisturbance, simulate

pytest.importorskip("numba")

#: Relative agreement of kernel and numpy path over a short closed-loop run: a few ulp of
#: sin/cos per stage, grown by the loop's sensitivity over 300 samples.
KERNEL_AGREEMENT = 1e-9


def _network(n: int, N: int, seed: int) -> tuple[Network, InitialState, SinusoidLeader]:
    rng = np.random.default_rng(seed)
    arm = planar_arm(n)
    params = [
        ArmParameters.uniform_rods(rng.uniform(0.8, 1.6, n), rng.uniform(0.8, 2.0, n))
        for _ in range(N)
    ]
    A = np.zeros((N, N))
    for i in range(N):  # a directed ring, agent 0 pinned
        A[i, (i - 1) % N] = 1.0
    b = np.zeros(N)
    b[0] = 1.0
    dist = SinusoidDisturbance(
        N=N,
        scale=0.6,
        amp=tuple(rng.uniform(0.1, 0.5, n)),
        freq=tuple(rng.uniform(0.5, 1.0, n)),
        phase_per_agent=tuple(rng.uniform(0, 0.05, n)),
        kind=tuple(rng.choice(["sin", "cos"], n)),
    )
    net = Network(FastPlant(arm.numeric(params)), GraphArrays(A, b), dist)
    leader = SinusoidLeader(amp=np.full(n, 0.2), freq=np.linspace(0.5, 0.9, n))
    q = rng.uniform(-0.3, 0.3, (N, n))
    dq = rng.uniform(-0.1, 0.1, (N, n))
    return net, InitialState(q, dq, np.zeros((N, n))), leader


def _law(kind: str, N: int, n: int):
    g = Eq3Gains(K1=0.3, K2=0.2, K3=0.5, beta=np.linspace(2.0, 3.0, n), gamma=0.4)
    if kind == "3":
        return Eq3Law(g)
    if kind == "12":
        return Eq12Law(g)
    return Eq3FamilyLaw(g, np.where(np.arange(N) % 2 == 0, 2.0, 0.0))


@pytest.mark.parametrize("n", [2, 3])
def test_terms_equal_the_lambdified_numpy_terms(n, monkeypatch):
    net, _, _ = _network(n, 5, seed=n)
    fast = net.fast
    assert fast.kernel is not None
    rng = np.random.default_rng(1)
    q, dq = rng.normal(size=(5, n)), rng.normal(size=(5, n))
    got = fast.terms(q, dq)
    monkeypatch.setenv(KERNEL_ENV, "numpy")
    ref = FastPlant(fast.numeric)
    assert ref.kernel is None
    want = ref.terms(q, dq)
    for a, b in ((got.M, want.M), (got.Cdq, want.Cdq), (got.G, want.G)):
        np.testing.assert_allclose(a, b, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize(("n", "law"), [(2, "3"), (2, "12"), (2, "family"), (3, "3"), (3, "12")])
def test_sampled_run_matches_the_numpy_path(n, law, monkeypatch):
    N = 4
    net, ini, leader = _network(n, N, seed=10 + n)
    run = simulate(net, _law(law, N, n), leader, ini, 0.3, substeps=2, record_every=10)
    monkeypatch.setenv(KERNEL_ENV, "numpy")
    assert plant_kernel(planar_arm(n)) is None and law_kernel("eq3_family") is None
    net2 = Network(FastPlant(net.fast.numeric), net.graph, net.disturbance)
    ref = simulate(net2, _law(law, N, n), leader, ini, 0.3, substeps=2, record_every=10)
    for a, b in ((run.q, ref.q), (run.dq, ref.dq), (run.estimates, ref.estimates)):
        scale = max(1.0, float(np.abs(b).max()))
        assert np.abs(a - b).max() <= KERNEL_AGREEMENT * scale
    if n == 2 and law != "12":  # smooth law, the same libm: bit for bit here
        np.testing.assert_allclose(run.tau, ref.tau, rtol=KERNEL_AGREEMENT, atol=1e-12)


def test_a_subclass_overriding_the_robust_term_runs_the_numpy_path():
    class Cubic(Eq3Law):
        def _robust(self, eta):
            return eta**3

    N, n = 3, 2
    net, ini, leader = _network(n, N, seed=3)
    law = Cubic(Eq3Gains(K1=0.3, K2=0.2, K3=0.5, beta=2.0, gamma=0.4))
    terms = net.fast.terms(ini.q, ini.dq)
    assert law._fused(ini.q, ini.dq, ini.est, leader.signals(0.0), terms) is None
    assert Eq3Law(law.gains)._fused(ini.q, ini.dq, ini.est, leader.signals(0.0), terms) is not None


@pytest.mark.parametrize("law", ["3", "12"])
def test_threads_split_the_agents_without_changing_a_bit(law, monkeypatch):
    """The kernels run row ranges on threads (lagproof.kernels.run_rows): every agent is
    computed alone, so any thread count gives the same bits (here 1, 2 and 3 threads)."""
    from lagproof.kernels import MIN_ROWS_PER_THREAD, THREADS_ENV

    N, n = 3 * MIN_ROWS_PER_THREAD + 5, 2
    net, ini, leader = _network(n, N, seed=7)
    runs = []
    for threads in ("1", "2", "3"):
        monkeypatch.setenv(THREADS_ENV, threads)
        runs.append(simulate(net, _law(law, N, n), leader, ini, 0.02, record_every=5))
    for other in runs[1:]:
        for k in ("q", "dq", "estimates", "tau"):
            np.testing.assert_array_equal(getattr(runs[0], k), getattr(other, k))


def test_a_bad_thread_setting_is_an_error_naming_it(monkeypatch):
    from lagproof.kernels import THREADS_ENV, kernel_threads

    monkeypatch.setenv(THREADS_ENV, "two")
    with pytest.raises(ValueError, match=THREADS_ENV):
        kernel_threads()
    monkeypatch.setenv(THREADS_ENV, "0")
    assert kernel_threads() == 1
