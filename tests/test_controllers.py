"""Tests of lagproof.controllers: the laws (3), (11), (12), (14)+(15).

The closed loops are those of scenarios/example{1,2}.toml (tests/_scenarios.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.controllers import (
    Eq3FamilyLaw,
    Eq3Gains,
    Eq3Law,
    Eq11Law,
    Eq12Law,
    Eq14Gains,
    Eq14Law,
    GraphArrays,
    solve_batched,
)
from lagproof.graphs import LeaderGraph
from lagproof.leaders import LeaderSignals
from tests._scenarios import closed_loop, example_H

#: Round-off level for identities evaluated in floating point.
ATOL = 1e-9


def _state(setup, seed=0):
    rng = np.random.default_rng(seed)
    net, law = setup.network, setup.law
    N, n, d = net.N, net.n, net.d
    q, dq = rng.normal(size=(N, n)), rng.normal(size=(N, n))
    est = rng.normal(size=(N, law.n_estimates(n, d)))
    lead = LeaderSignals(rng.normal(size=n), rng.normal(size=n), rng.normal(size=n))
    return q, dq, est, lead


def _tau(setup, q, dq, est, lead):
    net = setup.network
    return setup.law.evaluate(0.0, q, dq, est, lead, net.graph, net.fast.terms(q, dq), net.fast)


def _depends_on_neighbour(setup, signal):
    q, dq, est, lead = _state(setup)
    i, j = 1, 3  # agent 2 receives from agent 4 (H_24 = -1)
    assert setup.network.graph.adjacency[i, j] > 0
    base = _tau(setup, q, dq, est, lead)[0][i]
    q2, dq2 = q.copy(), dq.copy()
    (q2 if signal == "q" else dq2)[j] += 0.1
    return np.max(np.abs(_tau(setup, q2, dq2, est, lead)[0][i] - base)) > ATOL


def test_eq3_uses_only_neighbour_positions():
    s = closed_loop("example1")
    assert _depends_on_neighbour(s, "q")
    assert not _depends_on_neighbour(s, "dq")
    info = s.law.information_needed
    assert info.neighbour_positions and not info.neighbour_velocities


def test_eq14_needs_neighbour_velocities():
    s = closed_loop("example2")
    assert _depends_on_neighbour(s, "q")
    assert _depends_on_neighbour(s, "dq")
    assert s.law.information_needed.neighbour_velocities
    assert not s.law.information_claimed.neighbour_velocities


def test_eq3_closed_loop_identity():
    """With the exact model, eq. (3) gives q̈ = q̈0 − βη − K3 η|η| + M⁻¹(f − f̂∘sgn(M⁻¹η))."""
    s = closed_loop("example1")
    q, dq, est, lead = _state(s, 1)
    net, g = s.network, s.law.gains
    terms = net.fast.terms(q, dq)
    tau, dest = _tau(s, q, dq, est, lead)
    f = net.disturbance(0.3)
    ddq = np.linalg.solve(terms.M, (tau + f - terms.Cdq - terms.G)[..., None])[..., 0]
    e = net.graph.H @ q - net.graph.pinning[:, None] * lead.q0
    eta = (g.K1 + g.K2) * e + dq - lead.dq0
    minv = lambda v: np.linalg.solve(terms.M, v[..., None])[..., 0]  # noqa: E731
    expected = (
        lead.ddq0 - g.beta * eta - g.K3 * eta * np.abs(eta) + minv(f - est * np.sign(minv(eta)))
    )
    np.testing.assert_allclose(ddq, expected, atol=ATOL)
    np.testing.assert_allclose(dest, g.gamma * np.abs(minv(eta)), atol=ATOL)


def test_eq14_closed_loop_identity():
    """Eq. (16): M ż + C z = −Y Θ̃ − z with ż = q̈ − v̇* under law (14)."""
    s = closed_loop("example2")
    q, dq, est, lead = _state(s, 2)
    net = s.network
    c1 = s.law.gains.c1
    terms = net.fast.terms(q, dq)
    tau, _ = _tau(s, q, dq, est, lead)
    ddq = np.linalg.solve(terms.M, (tau - terms.Cdq - terms.G)[..., None])[..., 0]
    H, b = net.graph.H, net.graph.pinning
    vstar = lead.dq0 - c1 * (H @ q - b[:, None] * lead.q0)
    dvstar = lead.ddq0 - c1 * (H @ dq - b[:, None] * lead.dq0)
    z = dq - vstar
    C = net.plant.C(q, dq)
    lhs = np.einsum("kij,kj->ki", terms.M, ddq - dvstar) + np.einsum("kij,kj->ki", C, z)
    Y = net.plant.Y(q, dq, vstar, dvstar)
    rhs = -np.einsum("kij,kj->ki", Y, net.plant.theta - est) - z
    np.testing.assert_allclose(lhs, rhs, atol=1e-8)


def test_eq3_keeps_discontinuous_fhat_term():
    """τ of eq. (3) jumps by 2 f̂ when a component of M⁻¹η changes sign (not smooth)."""
    s = closed_loop("example1")
    net, g = s.network, s.law.gains
    q, dq, est, lead = _state(s, 3)
    est = np.abs(est) + 0.5
    terms = net.fast.terms(q, dq)
    # choose q̇ so that η = ±δ M e_1 for agent 0, i.e. M⁻¹η = ±δ e_1
    e = net.graph.consensus_error(q, lead.q0)
    jumps = []
    for sign in (1.0, -1.0):
        eta = np.zeros_like(q)
        eta[0] = sign * 1e-9 * terms.M[0, :, 0]
        dq_s = eta - (g.K1 + g.K2) * e + lead.dq0
        terms_s = net.fast.terms(q, dq_s)
        jumps.append(s.law.evaluate(0.0, q, dq_s, est, lead, net.graph, terms_s, net.fast)[0][0])
    assert abs(jumps[0][0] - jumps[1][0]) == pytest.approx(2 * est[0, 0], rel=1e-6)
    assert s.law.discontinuous and Eq12Law(g).discontinuous
    assert not closed_loop("example2").law.discontinuous


def test_printed_coupling_hides_leader_from_isolated_pinned_agent():
    g = GraphArrays.from_H(example_H())
    rng = np.random.default_rng(4)
    q, q0 = rng.normal(size=(4, 2)), rng.normal(size=2)
    printed = g.printed_eq3_error(q, q0)
    compact = g.consensus_error(q, q0)
    # agent 1: pinned (b = 1) without neighbours -> printed term is identically zero
    assert g.pinning[0] == 1 and g.in_degree[0] == 0
    np.testing.assert_array_equal(printed[0], 0.0)
    np.testing.assert_allclose(compact[0], q[0] - q0)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 6))
def test_printed_graph_realises_printed_reading(seed, N):
    rng = np.random.default_rng(seed)
    A = rng.uniform(0, 1, size=(N, N)) * (rng.uniform(size=(N, N)) < 0.5)
    np.fill_diagonal(A, 0.0)
    b = rng.uniform(0, 2, size=N) * (rng.uniform(size=N) < 0.6)
    g = GraphArrays(A, b)
    q, q0 = rng.normal(size=(N, 3)), rng.normal(size=3)
    np.testing.assert_allclose(
        g.printed_eq3_graph().consensus_error(q, q0), g.printed_eq3_error(q, q0), atol=1e-12
    )
    # compact form = (H ⊗ I) ξ with ξ = q − 1 ⊗ q0
    np.testing.assert_allclose(g.consensus_error(q, q0), g.H @ (q - q0), atol=1e-12)


def test_graph_arrays_reuse_leader_graph():
    lg = LeaderGraph.from_H(example_H())
    g = GraphArrays.from_leader_graph(lg)
    assert g.leader_graph == lg
    np.testing.assert_array_equal(g.H, lg.H)
    np.testing.assert_array_equal(g.in_degree, lg.adjacency.sum(axis=1))
    with pytest.raises(ValueError, match="LeaderGraph"):
        GraphArrays.from_leader_graph(example_H())
    # the printed reading of eq. (3) needs a graph without a spanning tree (agent 1 loses q0)
    assert g.printed_eq3_graph().pinning[0] == 0


def test_from_H_roundtrip_and_errors():
    g = GraphArrays.from_H(example_H())
    np.testing.assert_array_equal(g.H, example_H())
    with pytest.raises(ValueError, match="H"):
        GraphArrays.from_H(np.array([[1.0, 1.0], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="pinning"):
        GraphArrays(np.zeros((2, 2)), np.array([1.0, -1.0]))
    with pytest.raises(ValueError, match="adjacency"):
        GraphArrays(np.eye(2), np.ones(2))


def _eq11_printed(k, beta, gamma, q, dq, fhat, lead, H, terms):
    """Eq. (11) typed from the paper, agent by agent, independent of the library's law.

    τ_i = C_i q̇_i + G_i + M_i q̈0 − M_i β{2k e_i + (q̇_i − q̇0)} − M_i k[η_i∘η_i∘sgn η_i]
    − f̂_i∘sgn(M_i⁻¹η_i), η_i = 2k e_i + (q̇_i − q̇0), e_i = Σ_j h_ij q_j − b_i0 q0 (compact
    form (H ⊗ I)ξ written with H only: b_i0 is the row sum of H).
    """
    N = q.shape[0]
    b = H.sum(axis=1)
    tau = np.empty_like(q)
    dfhat = np.empty_like(q)
    for i in range(N):
        e_i = sum(H[i, j] * q[j] for j in range(N)) - b[i] * lead.q0
        eta = 2 * k * e_i + (dq[i] - lead.dq0)
        M = terms.M[i]
        minv_eta = np.linalg.solve(M, eta)
        tau[i] = (
            terms.Cdq[i]
            + terms.G[i]
            + M @ lead.ddq0
            - M @ (beta * eta)
            - M @ (k * eta * eta * np.sign(eta))
            - fhat[i] * np.sign(minv_eta)
        )
        dfhat[i] = gamma * minv_eta * np.sign(minv_eta)  # W_i = (M⁻¹η)∘sgn(M⁻¹η)
    return tau, dfhat


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    k=st.floats(0.01, 3.0),
    beta=st.floats(0.1, 5.0),
    gamma=st.floats(0.1, 2.0),
)
def test_eq11_matches_printed_formula(seed, k, beta, gamma):
    s = closed_loop("example1")
    q, dq, est, lead = _state(s, seed)
    net = s.network
    terms = net.fast.terms(q, dq)
    tau, dest = Eq11Law(k=k, beta=beta, gamma=gamma).evaluate(
        0.0, q, dq, est, lead, net.graph, terms, net.fast
    )
    tau_ref, dest_ref = _eq11_printed(k, beta, gamma, q, dq, est, lead, example_H(), terms)
    np.testing.assert_allclose(tau, tau_ref, rtol=1e-10, atol=ATOL)
    np.testing.assert_allclose(dest, dest_ref, rtol=1e-10, atol=ATOL)


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"k": [0.3, 0.2]}, "k"),
        ({"beta": np.ones(2)}, "beta"),
        ({"gamma": np.array([0.8])}, "gamma"),
        ({"k": "0.3"}, "k"),
        ({"k": -0.3}, "K1"),
    ],
)
def test_eq11_rejects_non_scalar_gains(kw, name):
    with pytest.raises(ValueError, match=name):
        Eq11Law(**{"k": 0.3, "beta": 2.0, "gamma": 0.8, **kw})


def test_family_law_reproduces_eq3_and_eq12():
    s = closed_loop("example1")
    q, dq, est, lead = _state(s, 6)
    net, g = s.network, s.law.gains
    terms = net.fast.terms(q, dq)
    args = (0.0, q, dq, est, lead, net.graph, terms, net.fast)
    np.testing.assert_allclose(
        Eq3FamilyLaw(g, 2.0).evaluate(*args)[0], Eq3Law(g).evaluate(*args)[0], atol=1e-12
    )
    np.testing.assert_allclose(
        Eq3FamilyLaw(g, 0.0).evaluate(*args)[0], Eq12Law(g).evaluate(*args)[0], atol=1e-12
    )
    mixed = Eq3FamilyLaw(g, np.array([2.0, 0.0, 2.0, 0.0])).evaluate(*args)[0]
    np.testing.assert_allclose(mixed[1], Eq12Law(g).evaluate(*args)[0][1], atol=1e-12)
    with pytest.raises(ValueError, match="power"):
        Eq3FamilyLaw(g, -1.0)
    with pytest.raises(ValueError, match="power has 3"):
        Eq3FamilyLaw(g, np.ones(3)).check(4, 2, 5)


@pytest.mark.parametrize(
    "bad",
    [{"K1": -1.0}, {"K2": [0.1, 0.0]}, {"beta": np.nan}, {"gamma": 0.0}, {"coupling": "other"}],
)
def test_eq3_gains_validation(bad):
    kw = {"K1": 0.1, "K2": 0.1, "K3": 0.1, "beta": 1.0, "gamma": 0.8, **bad}
    with pytest.raises(ValueError, match=next(iter(bad))):
        Eq3Gains(**kw)


@pytest.mark.parametrize(
    "bad",
    [{"gamma": "0.8"}, {"gamma": None}, {"K1": None}, {"K3": "0.5"}, {"beta": ["a", "b"]}],
)
def test_eq3_gains_reject_non_numbers_naming_them(bad):
    kw = {"K1": 0.1, "K2": 0.1, "K3": 0.1, "beta": 1.0, "gamma": 0.8, **bad}
    with pytest.raises(TypeError, match=next(iter(bad))):
        Eq3Gains(**kw)


@pytest.mark.parametrize("bad", [{"c1": "0.73"}, {"c1": None}, {"c2": "1"}, {"Gamma": "8.5"}])
def test_eq14_gains_reject_non_numbers_naming_them(bad):
    kw = {"c1": 0.73, "Gamma": 8.5, **bad}
    with pytest.raises(TypeError, match=next(iter(bad))):
        Eq14Gains(**kw)


@pytest.mark.parametrize("n", [2, 3])
def test_solve_batched_matches_lapack(n):
    rng = np.random.default_rng(n)
    A = rng.normal(size=(7, n, n))
    M = A @ np.swapaxes(A, -1, -2) + n * np.eye(n)  # stacked SPD, like inertia matrices
    b = rng.normal(size=(7, n))
    x = solve_batched(M, b)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", M, x), b, atol=1e-12)
    np.testing.assert_allclose(x, np.linalg.solve(M, b[..., None])[..., 0], atol=1e-12)


def test_gain_shape_check():
    law = Eq3Law(Eq3Gains(K1=np.ones(3), K2=0.1, K3=0.1, beta=1.0, gamma=0.8))
    with pytest.raises(ValueError, match="K1 has shape"):
        law.check(4, 2, 5)


def test_eq14_gains_validation():
    with pytest.raises(ValueError, match="c1"):
        Eq14Gains(c1=0.0, Gamma=1.0)
    with pytest.raises(ValueError, match="positive definite"):
        Eq14Gains(c1=1.0, Gamma=-np.eye(5))
    with pytest.raises(ValueError, match="symmetric"):
        Eq14Gains(c1=1.0, Gamma=np.triu(np.ones((5, 5))))
    law = Eq14Law(Eq14Gains(c1=1.0, Gamma=np.eye(3)))
    with pytest.raises(ValueError, match="Gamma has shape"):
        law.check(4, 2, 5)


def test_eq14_matrix_gamma_equals_scalar():
    s = closed_loop("example2")
    q, dq, est, lead = _state(s, 7)
    net = s.network
    terms = net.fast.terms(q, dq)
    args = (0.0, q, dq, est, lead, net.graph, terms, net.fast)
    a = Eq14Law(Eq14Gains(c1=0.73, Gamma=8.5)).evaluate(*args)
    b = Eq14Law(Eq14Gains(c1=0.73, Gamma=8.5 * np.eye(5))).evaluate(*args)
    c = Eq14Law(Eq14Gains(c1=0.73, Gamma=np.broadcast_to(8.5 * np.eye(5), (4, 5, 5)))).evaluate(
        *args
    )
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)
    np.testing.assert_allclose(a[1], c[1], atol=1e-12)


def test_printed_adaptation_is_smooth_linear_damping():
    """Eq. (9) read as f̂ = γW turns −f̂∘sgn(M⁻¹η) into the smooth term −γ M⁻¹η."""
    rate = closed_loop("example1")
    printed = closed_loop("example1", adaptation="printed")
    assert rate.law.discontinuous and not printed.law.discontinuous
    assert Eq12Law(printed.law.gains).discontinuous  # the sgn(η) term stays
    q, dq, est, lead = _state(rate, 8)
    net, g = rate.network, rate.law.gains
    terms = net.fast.terms(q, dq)
    tau_p, dest_p = _tau(printed, q, dq, est, lead)
    e = net.graph.consensus_error(q, lead.q0)
    eta = (g.K1 + g.K2) * e + dq - lead.dq0
    minv_eta = np.linalg.solve(terms.M, eta[..., None])[..., 0]
    # same law with f̂ replaced by the smooth γ M⁻¹η term
    inner = lead.ddq0 - g.beta * eta - g.K3 * eta * np.abs(eta)
    expected = terms.Cdq + terms.G + np.einsum("kij,kj->ki", terms.M, inner) - g.gamma * minv_eta
    np.testing.assert_allclose(tau_p, expected, atol=ATOL)
    np.testing.assert_array_equal(dest_p, 0.0)
    with pytest.raises(ValueError, match="adaptation"):
        Eq3Gains(K1=0.1, K2=0.1, K3=0.1, beta=1.0, gamma=0.8, adaptation="x")
