"""Tests for lagproof.lmi: Φ of Theorem 1 both ways, its block structure, margins, Theorem 2.

Example 1's network, per-joint gains and P are those of scenarios/example1.toml and
example1_printed_P.toml (tests/_scenarios.py); the paper's gain readings, its Φ deciders and
Example 2's printed threshold: tests/paper/test_lmi_paper.py.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import block_diag, cho_solve

from lagproof.graphs import random_leader_graph
from lagproof.lmi import (
    Gains,
    blas_threads,
    lyapunov_matrix,
    maximise_margin,
    maximise_margin_barrier,
    phi,
    phi_block_permutation,
    phi_blocks,
    phi_from_matrices,
    phi_remark1,
    riccati_candidate,
    riccati_candidates,
    stacking_permutation,
    subspace_margin,
    theorem2_threshold,
)
from lagproof.models import random_scaled_network
from tests._scenarios import example_H, example_P, problem

#: Float tolerance for algebraic identities between matrices of size <= 64.
ATOL = 1e-10
#: Agreement required between two solves of the same SDP (Clarabel, default tolerances).
MARGIN_RTOL = 1e-6


def _clarabel_slack(t: float) -> float:
    """10x the gap tolerances maximise_margin passes to Clarabel (abs 1e-12, rel 1e-10)."""
    return 10 * (1e-12 + 1e-10 * abs(t))


def _assert_within_stated_gap(res, ref) -> None:
    """The barrier's ``t <= t* <= t + gap_bound`` brackets Clarabel's optimum ``ref.t``.

    ``t <= t*`` holds because every barrier iterate is strictly feasible; Clarabel's ``t``
    may exceed ``t*`` by its tolerance only, and fall short of it by its tolerance only
    when it reports "optimal" (an "optimal_inaccurate" answer can be lower).
    """
    slack = _clarabel_slack(ref.t)
    assert ref.t - res.t <= res.extra["gap_bound"] + slack
    if ref.status == "optimal":
        assert ref.t - res.t >= -slack


def _random_case(seed: int, N: int, n: int, shared: bool = False):
    rng = np.random.default_rng(seed)
    g = random_leader_graph(N, seed, p=0.3)
    X = rng.standard_normal((N, N))
    P = X @ X.T + N * np.eye(N)
    if shared:
        gains = Gains.shared(N, *(rng.uniform(0.1, 1.0, n) for _ in range(3)))
    else:
        gains = Gains(*(rng.uniform(0.1, 1.0, (N, n)) for _ in range(3)))
    return g.H, P, gains


def test_derived_phi_exact_identity_sympy():
    """V̇2 + ζᵀΦζ expands to 0 with symbolic ξ, r and rational data (N = 2, n = 2)."""
    N, n = 2, 2
    H = sp.Matrix([[2, -1], [0, 1]])
    P = sp.Matrix([[sp.Rational(3, 2), sp.Rational(-1, 3)], [sp.Rational(-1, 3), 1]])
    k1, k2, b = (sp.diag(*v) for v in ([1, 2, 3, 4], [sp.Rational(1, 2), 1, 2, 5], [3, 1, 2, 7]))
    xi = sp.Matrix(sp.symbols("x0:4"))
    r = sp.Matrix(sp.symbols("r0:4"))
    Hn, Pn = sp.kronecker_product(H, sp.eye(n)), sp.kronecker_product(P, sp.eye(n))
    dxi = r - k1 * Hn * xi
    eta = k2 * Hn * xi + r
    vdot = (xi.T * Pn * dxi + eta.T * ((k1 + k2) * Hn * dxi - b * eta))[0, 0]
    gains = Gains(
        np.array(np.diag(k1), dtype=float).reshape(N, n),
        np.array(np.diag(k2), dtype=float).reshape(N, n),
        np.array(np.diag(b), dtype=float).reshape(N, n),
    )
    F = phi_from_matrices(Pn, Hn, k1, k2, b, "derived", ops=_sympy_ops())
    zeta = xi.col_join(r)
    assert sp.expand(vdot + (zeta.T * F * zeta)[0, 0]) == 0
    Fnum = np.array(F, dtype=float)
    assert np.allclose(Fnum, phi(np.array(P, dtype=float), np.array(H, dtype=float), gains))


def _sympy_ops():
    from lagproof.lmi import MatrixOps

    return MatrixOps(
        mm=lambda a, b: a * b,
        T=lambda a: a.T,
        scale=lambda c, X: sp.nsimplify(c) * X,
        block=lambda a, b, c, d: sp.BlockMatrix([[a, b], [c, d]]).as_explicit(),
        half=sp.Rational(1, 2),
    )


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.integers(1, 3), st.booleans())
def test_printed_equals_derived_iff_symmetric_part_zero(seed, N, n, identity_H):
    # Φ_printed - Φ_derived = [[S, 0], [0, 0]], S = sym((K1(P⊗I) - (P⊗I)K1)(H⊗I)); so the
    # forms differ iff S != 0.  H = I makes S = 0 for any per-agent K1 and non-diagonal P.
    H, P, per_agent = _random_case(seed, N, n)
    if identity_H:
        H = np.eye(N)
    diff = phi(P, H, per_agent, "printed") - phi(P, H, per_agent, "derived")
    K1, Hn, Pn = per_agent.matrix("K1"), np.kron(H, np.eye(n)), np.kron(P, np.eye(n))
    X = (K1 @ Pn - Pn @ K1) @ Hn
    S = (X + X.T) / 2
    expected = np.zeros_like(diff)
    expected[: N * n, : N * n] = S
    assert np.allclose(diff, expected, atol=ATOL)
    assert (np.abs(S).max() > 1e-8) == (np.abs(diff).max() > 1e-8)
    # shared per-joint gains commute with P⊗I: S = 0 and the forms agree
    _, _, shared = _random_case(seed, N, n, shared=True)
    assert np.allclose(phi(P, H, shared, "printed"), phi(P, H, shared, "derived"), atol=ATOL)


def test_remark1_is_printed_form_with_scalar_gains():
    k, b = 0.3, 2.0
    gains = Gains.shared(4, [k, k], [k, k], [b, b])
    P = example_P()
    assert np.allclose(phi_remark1(P, example_H(), k, b, 2), phi(P, example_H(), gains, "printed"))
    assert np.allclose(phi_remark1(P, example_H(), k, b, 2), phi(P, example_H(), gains, "derived"))


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 10_000),
    st.integers(1, 6),
    st.integers(1, 3),
    st.sampled_from(["derived", "printed"]),
)
def test_block_split_is_a_permutation_similarity(seed, N, n, form):
    H, P, gains = _random_case(seed, N, n)
    S = phi_block_permutation(N, n)
    assert np.array_equal(S @ S.T, np.eye(2 * N * n))
    F = phi(P, H, gains, form)
    assert np.allclose(S @ F @ S.T, block_diag(*phi_blocks(P, H, gains, form)), atol=ATOL)
    Pi = stacking_permutation(N, n)
    assert np.array_equal(Pi @ np.kron(H, np.eye(n)) @ Pi.T, np.kron(np.eye(n), H))


def test_example1_margin_structured_equals_full():
    gains = problem().gains()
    full = maximise_margin(example_H(), gains, structured=False)
    blocks = maximise_margin(example_H(), gains, structured=True)
    assert full.status == blocks.status == "optimal"
    assert full.solver == "CLARABEL" and full.fallback == ""
    assert blocks.t == pytest.approx(full.t, rel=MARGIN_RTOL)
    assert blocks.lambda_min_phi == pytest.approx(blocks.t, rel=1e-5)


def test_random_graph_margin_structured_equals_full():
    H, _, gains = _random_case(3, 6, 2, shared=True)
    gains = Gains.shared(6, [0.1, 0.05], [0.12, 0.1], [2.4, 3.0])
    a = maximise_margin(H, gains, structured=False, lyapunov="PH")
    b = maximise_margin(H, gains, structured=True, lyapunov="PH")
    assert a.t == pytest.approx(b.t, rel=MARGIN_RTOL, abs=1e-9)


def test_margin_normalisations():
    gains = problem().gains()
    joint = maximise_margin(example_H(), gains, normalisation="joint")
    unit = maximise_margin(example_H(), gains, normalisation="unit")
    assert joint.feasible and joint.lambda_min_P >= joint.t * (1 - 1e-6)
    assert not unit.feasible and unit.t < 0  # P ⪰ I is too large for these gains
    assert "infeasible" in unit.message and "feasible" in joint.message


def test_solver_fallback_is_reported():
    gains = problem().gains()
    res = maximise_margin(example_H(), gains, solvers=("NO_SUCH_SOLVER", "SCS"))
    assert res.solver == "SCS"
    assert "NO_SUCH_SOLVER not installed" in res.fallback
    ref = maximise_margin(example_H(), gains)
    assert res.t == pytest.approx(ref.t, rel=1e-2)


def test_no_solver_reports_error():
    gains = problem().gains()
    res = maximise_margin(example_H(), gains, solvers=("NO_SUCH_SOLVER",))
    assert res.status == "solver_error" and not res.feasible and res.P is None
    assert "no solution" in res.message and "NO_SUCH_SOLVER not installed" in res.message


def test_lyapunov_forms_differ_for_nonsymmetric_P_H():
    P = example_P()
    a, b = lyapunov_matrix(P, example_H(), "PH"), lyapunov_matrix(P, example_H(), "HP")
    assert np.allclose(a, a.T) and np.allclose(b, b.T)
    assert not np.allclose(a, b)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"K1": [[1.0, -1.0]], "K2": [[1.0, 1.0]], "beta": [[1.0, 1.0]]}, "K1 must be positive"),
        ({"K1": [[1.0, 1.0]], "K2": [[1.0]], "beta": [[1.0, 1.0]]}, "K2 has shape"),
        ({"K1": [1.0, 1.0], "K2": [[1.0]], "beta": [[1.0]]}, "K1 must be an"),
        ({"K1": [[1.0]], "K2": [[1.0]], "beta": [[0.0]]}, "beta must be positive"),
    ],
)
def test_bad_gains(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Gains(**kwargs)


def test_bad_shapes():
    gains = problem().gains()
    with pytest.raises(ValueError, match="H must have shape"):
        phi(np.eye(4), np.eye(3), gains)
    with pytest.raises(ValueError, match="P must be symmetric"):
        phi(np.triu(np.ones((4, 4))), example_H(), gains)
    with pytest.raises(ValueError, match="form must be"):
        phi(np.eye(4), example_H(), gains, "other")
    with pytest.raises(ValueError, match="normalisation"):
        maximise_margin(example_H(), gains, normalisation="x")
    with pytest.raises(ValueError, match="epsilon"):
        theorem2_threshold(np.eye(4), example_H(), -1.0)
    with pytest.raises(ValueError, match="positive-definite"):
        theorem2_threshold(-np.eye(4), example_H(), 1.0)
    with pytest.raises(ValueError, match="k must be"):
        phi_remark1(np.eye(4), example_H(), -1.0, 1.0, 2)


def test_barrier_matches_clarabel_random_per_agent_gains():
    H, _, gains = _random_case(11, 7, 2)
    for lyap in ("PH", "HP", None):
        ref = maximise_margin(H, gains, lyapunov=lyap)
        res = maximise_margin_barrier(H, gains, lyapunov=lyap)
        assert res.t == pytest.approx(ref.t, rel=MARGIN_RTOL, abs=1e-10)
        assert res.status == "optimal" and res.extra["gap_bound"] <= 1e-7 * abs(res.t)
        _assert_within_stated_gap(res, ref)


def test_barrier_matches_clarabel_several_row_batches():
    # N = 16: the N(N+1)/2 = 136 rows of the Newton matrix are assembled in two batches
    H, _, gains = _random_case(12, 16, 1)
    ref = maximise_margin(H, gains, lyapunov="HP")
    res = maximise_margin_barrier(H, gains, lyapunov="HP")
    assert res.status == "optimal" and res.extra["gap_bound"] <= 1e-7 * abs(res.t)
    assert res.t == pytest.approx(ref.t, rel=MARGIN_RTOL, abs=1e-10)
    _assert_within_stated_gap(res, ref)


def _openblas_thread_getters():
    """Read the OpenBLAS thread counts directly (threadpoolctl is not installed)."""
    import ctypes
    import re
    import sys
    from pathlib import Path

    if not sys.platform.startswith("linux"):
        pytest.skip("blas_threads reads /proc/self/maps (Linux only)")
    getters = []
    maps = Path("/proc/self/maps").read_text()
    for path in sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", maps))):
        lib = ctypes.CDLL(path)
        for name in (
            "scipy_openblas_get_num_threads64_",
            "openblas_get_num_threads64_",
            "scipy_openblas_get_num_threads",
            "openblas_get_num_threads",
        ):
            if hasattr(lib, name):
                getters.append(getattr(lib, name))
                break
    return getters


def test_blas_threads_restores():
    import os

    getters = _openblas_thread_getters()
    assert getters, "numpy/scipy should have loaded OpenBLAS"
    before = [g() for g in getters]
    with blas_threads(2) as outer:
        assert outer == len(getters)
        # a pool may cap the request (SCS's bundled OpenBLAS stays at 1 here)
        mid = [g() for g in getters]
        assert all(1 <= v <= 2 for v in mid)
        if (os.cpu_count() or 1) > 1:
            assert any(v == 2 for v in mid), "restoring 1 -> 1 would prove nothing"
        with blas_threads(1):
            assert [g() for g in getters] == [1] * len(getters)
        # the inner context restores the outer setting, not a default
        assert [g() for g in getters] == mid
    assert [g() for g in getters] == before


def test_barrier_bad_input():
    gains = problem().gains()
    with pytest.raises(ValueError, match="H must have shape"):
        maximise_margin_barrier(np.eye(3), gains)
    with pytest.raises(ValueError, match="lyapunov"):
        maximise_margin_barrier(example_H(), gains, lyapunov="XX")


def test_barrier_budget_exhausted_is_reported():
    gains = problem().gains()
    res = maximise_margin_barrier(example_H(), gains, max_newton=5)
    assert res.status == "optimal_inaccurate"
    full = maximise_margin_barrier(example_H(), gains)
    assert full.status == "optimal" and full.extra["newton_steps"] > 5


def test_barrier_factors_the_newton_matrix_in_place():
    """One m × m buffer: the Cholesky factor is the buffer itself, also after a shift."""
    from lagproof.lmi.barrier import _factor

    rng = np.random.default_rng(3)
    B = rng.standard_normal((40, 6))
    singular = B @ B.T  # rank 6: numerically indefinite for Cholesky
    buf = np.zeros((40, 40), order="F")
    fills = []

    def fill(M=singular):
        fills.append(1)
        buf[...] = np.triu(M)  # only the upper triangle is read
        return buf

    pd = singular + np.eye(40)
    (c, lower), exact = _factor(lambda: fill(pd))
    assert exact and not lower and np.shares_memory(c, buf)
    x = cho_solve((c, lower), np.ones(40))
    np.testing.assert_allclose(pd @ x, np.ones(40), rtol=1e-10)
    fills.clear()
    (c, lower), exact = _factor(fill)
    assert not exact and np.shares_memory(c, buf) and len(fills) >= 2  # refilled per retry
    shift = float(np.diag(c.T @ c - singular).mean())  # U^T U = M + shift I
    assert shift > 0
    np.testing.assert_allclose(np.triu(c.T @ c), np.triu(singular + shift * np.eye(40)), atol=1e-9)


@pytest.mark.slow
def test_barrier_peak_memory_is_one_newton_matrix():
    """Peak traced memory of a solve: one Newton matrix plus O(N²), not a copy of it.

    Measured at N = 48 (tracemalloc sees numpy's buffers): 31.6 MB in all,
    the ``N(N+1)/2 + 1``-square Newton matrix being 11.1 MB; before the in-place
    factorisation it was 53.7 MB (a copy per factorisation, and the previous factor kept).
    """
    import tracemalloc

    N = 48
    H, _, gains = _random_case(13, N, 2)
    m = N * (N + 1) // 2
    newton = 8 * (m + 1) ** 2
    tracemalloc.start()
    try:
        res = maximise_margin_barrier(H, gains, lyapunov="PH")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert res.status in ("optimal", "optimal_inaccurate") and res.P is not None
    # 12 kB per N² covers the joint blocks, the iterates and the Schur batches (~9 kB
    # measured); a second Newton matrix would not fit
    assert peak <= newton + 12_000 * N**2 < 2 * newton + 9_000 * N**2, (peak, newton)


def _bench_case(N: int, seed: int | None = None, degree: float = 2.0):
    """Graph and gains of ``benchmarks/bench_lmi.py`` (Φ's (r, r) blocks are positive)."""
    net = random_scaled_network(N, N if seed is None else seed, degree=degree)
    return net.H, net.gains


def test_riccati_candidate_sets_the_schur_complement():
    # every returned CARE solution makes joint j's Schur complement of Φ^(j) exactly δ I
    # and is stabilising (scipy alone returned wrong X near the solvability boundary for
    # this graph: a non-positive-definite "solution" at delta ~ 0.06)
    H, gains = _bench_case(8, seed=102, degree=3.0)
    N = gains.N
    for j in range(gains.n):
        F0 = phi_blocks(np.zeros((N, N)), H, gains)[j]
        lam22 = np.linalg.eigvalsh(F0[N:, N:]).min()
        solved = 0
        for delta in lam22 / 10.0 ** np.arange(0.5, 9, 0.5):
            X = riccati_candidate(H, gains, j, delta)
            if X is None:
                continue
            solved += 1
            B = phi_blocks(X, H, gains)[j]
            S = B[:N, :N] - B[:N, N:] @ np.linalg.solve(B[N:, N:], B[N:, :N])
            assert np.allclose(S, delta * np.eye(N), atol=1e-8 * max(1.0, np.abs(X).max()))
            assert np.linalg.eigvalsh(B).min() > 0  # the block itself is then positive
        assert solved > 0, f"no stabilising CARE solution for joint {j}"


def test_riccati_candidates_margin_is_the_float_margin():
    H, gains = _bench_case(8)
    cands = list(riccati_candidates(H, gains, lyapunov="PH"))
    assert cands
    for label, P, m in cands:
        lam = min(np.linalg.eigvalsh(B).min() for B in phi_blocks(P, H, gains))
        lam = min(lam, np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(lyapunov_matrix(P, H)).min())
        assert m == pytest.approx(lam, rel=1e-9, abs=1e-12) and label.startswith("riccati")


def test_riccati_bad_input_and_unusable_forms():
    H, _, gains = _random_case(4, 5, 2)
    with pytest.raises(ValueError, match="joint"):
        riccati_candidate(H, gains, 2, 1e-3)
    with pytest.raises(ValueError, match="ratio"):
        list(riccati_candidates(H, gains, ratio=1.0))
    with pytest.raises(ValueError, match="H must have shape"):
        riccati_candidate(np.eye(3), gains, 0, 1e-3)
    # printed form with per-agent gains is not a Riccati inequality in P
    assert riccati_candidate(H, gains, 0, 1e-3, form="printed") is None
    assert list(riccati_candidates(H, gains, form="printed")) == []


def test_barrier_stop_at_is_a_phase_one():
    H, gains = _bench_case(8)
    full = maximise_margin_barrier(H, gains, lyapunov="PH")
    assert full.t > 0
    stop = 0.1 * full.t
    res = maximise_margin_barrier(H, gains, lyapunov="PH", stop_at=stop)
    assert res.status == "stopped" and stop <= res.t < full.t
    assert res.extra["newton_steps"] < full.extra["newton_steps"]
    # every iterate is strictly feasible with its t
    assert res.lambda_min_phi > res.t and res.lambda_min_P > res.t and res.lambda_min_Q > res.t
    # an unreachable stop level runs to the optimum as before
    same = maximise_margin_barrier(H, gains, lyapunov="PH", stop_at=2 * full.t)
    assert same.status == "optimal" and same.t == pytest.approx(full.t, rel=1e-12)


def test_subspace_margin_recovers_the_optimum_in_its_span():
    H, gains = _bench_case(8)
    opt = maximise_margin_barrier(H, gains, lyapunov="PH")
    rng = np.random.default_rng(1)
    X = rng.standard_normal((8, 8))
    # the optimum lies in span{P*, I, X Xᵀ}: the subspace margin must reach it
    P, t = subspace_margin(H, gains, [np.eye(8), X @ X.T, opt.P], lyapunov="PH")
    assert t == pytest.approx(opt.t, rel=1e-3)
    assert t <= opt.t * (1 + 1e-9)  # never above the true optimum
    lam = min(np.linalg.eigvalsh(B).min() for B in phi_blocks(P, H, gains))
    lam = min(lam, np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(lyapunov_matrix(P, H)).min())
    assert t == pytest.approx(lam, rel=1e-9)
    with pytest.raises(ValueError, match="basis"):
        subspace_margin(H, gains, [])
    with pytest.raises(ValueError, match="basis"):
        subspace_margin(H, gains, [np.eye(3)])


def test_riccati_span_candidate_for_per_agent_gains():
    # per-agent gains: each joint's maximal Riccati solution violates the other joint's
    # block, while their span (with I) contains a feasible P
    H, shared = _bench_case(8)
    rng = np.random.default_rng(0)
    gains = Gains(
        *(
            np.round(g * rng.uniform(0.7, 1.3, g.shape), 4)
            for g in (shared.K1, shared.K2, shared.beta)
        )
    )
    cands = list(riccati_candidates(H, gains, lyapunov="PH"))
    labels = [c[0] for c in cands]
    assert labels[-1].startswith("riccati-span") and len(cands) == gains.n + 1
    assert cands[-1][2] > 0 and cands[-1][2] >= max(c[2] for c in cands[:-1])
    assert len(list(riccati_candidates(H, gains, span=False))) == gains.n


@pytest.mark.parametrize("seed", [0, 3])
def test_central_margin_point_is_unique_and_near_optimal(seed):
    """The central point does not depend on where the solve starts (it is unique).

    Two starts (the identity, and the optimiser's own P, which lies on the optimal face
    far from the centre) must reach the same P up to the centring's round-off; the margin
    is at most ``share · t*`` below the optimum and positive; the decrement is at the
    round-off floor.
    """
    from lagproof.lmi import CENTRAL_SHARE, central_margin_point

    net = random_scaled_network(8, seed)
    H, gains = net.H, net.gains
    opt = maximise_margin_barrier(H, gains, lyapunov="PH", rtol=1e-9)
    a = central_margin_point(H, gains, lyapunov="PH")
    b = central_margin_point(H, gains, lyapunov="PH", P0=opt.P)
    assert a.status == b.status == "central"
    assert a.extra["mu"] == b.extra["mu"]
    scale = float(np.abs(a.P).max())
    assert np.abs(a.P - b.P).max() <= 1e-8 * scale
    assert (1 - CENTRAL_SHARE) * opt.t <= a.t <= opt.t
    # the optimiser's own P is far from the centre on these problems: the test can fail
    assert a.lambda_min_phi >= a.t - 1e-12 and a.extra["decrement"] < 1e-6


def test_central_margin_point_bad_share_and_infeasible():
    from lagproof.lmi import central_margin_point

    net = random_scaled_network(4, 1)
    with pytest.raises(ValueError, match="share must be in"):
        central_margin_point(net.H, net.gains, share=0.0)
    # no positive margin: nothing to give up, the phase-1 result is returned as it is
    weak = Gains.shared(4, [1.0, 1.0], [1.0, 1.0], [1e-3, 1e-3])
    res = central_margin_point(net.H, weak, lyapunov="PH")
    assert res.status != "central" and not res.t > 0
