"""Tests of lagproof.models: the canonical arm and the scaled random leader network."""

import doctest

import numpy as np
import pytest

from lagproof import models
from lagproof.graphs import random_leader_graph
from lagproof.lmi import phi_blocks
from lagproof.models import (
    SCALED_BETA,
    SCALED_K1,
    SCALED_K2,
    random_scaled_network,
)


def test_docstring_examples():
    result = doctest.testmod(models)
    assert result.attempted >= 2 and result.failed == 0


@pytest.mark.parametrize(("N", "seed"), [(1, 0), (4, 4), (8, 8), (16, 3), (40, 11)])
def test_scaled_network_structure(N, seed):
    net = random_scaled_network(N, seed)
    H = net.H
    assert H.shape == (N, N) and net.N == N
    assert net.graph.report().has_spanning_tree
    # the scale is ||H||_inf and the scaled per-joint gains recover the base gains
    assert net.row_sum == np.abs(H).sum(axis=1).max() >= 1.0
    g = net.gains
    assert g.shared_per_joint and g.n == len(SCALED_K1)
    np.testing.assert_allclose(g.K1 * net.row_sum, np.tile(SCALED_K1, (N, 1)), rtol=1e-15)
    np.testing.assert_allclose(g.K2 * net.row_sum, np.tile(SCALED_K2, (N, 1)), rtol=1e-15)
    np.testing.assert_array_equal(g.beta, np.tile(SCALED_BETA, (N, 1)))
    # the point of the scaling: ||(K1 + K2)(H ⊗ I)||_inf = max(k1 + k2) for every graph
    KH = np.diag((g.K1 + g.K2).ravel()) @ np.kron(H, np.eye(g.n))
    assert np.abs(KH).sum(axis=1).max() == pytest.approx(max(np.add(SCALED_K1, SCALED_K2)))


@pytest.mark.parametrize(("N", "seed", "degree"), [(4, 4, 2.0), (8, 102, 3.0), (16, 16, 2.0)])
def test_scaled_network_rr_blocks_positive(N, seed, degree):
    """Φ(P = 0)'s (r, r) blocks β − sym((K1 + K2)H) are positive definite (what the
    tests and the benchmark rely on when they search for P)."""
    net = random_scaled_network(N, seed, degree=degree)
    for F in phi_blocks(np.zeros((N, N)), net.H, net.gains):
        assert np.linalg.eigvalsh(F[N:, N:]).min() > 0


def test_scaled_network_is_seeded_and_uses_the_leader_graph_recipe():
    a, b = random_scaled_network(16, 5), random_scaled_network(16, 5)
    assert a.graph == b.graph and np.array_equal(a.gains.K1, b.gains.K1)
    assert not np.array_equal(random_scaled_network(16, 6).H, a.H)
    # degree and pinning are passed to random_leader_graph as p = degree / N, n_pinned
    ref = random_leader_graph(16, 5, p=3.0 / 16, n_pinned=4)
    assert random_scaled_network(16, 5, degree=3.0, n_pinned=4).graph == ref
    assert a.graph == random_leader_graph(16, 5, p=2.0 / 16, n_pinned=2)
    # up to n_pinned agents are pinned (random_leader_graph's extra pins may coincide with
    # the tree's root); a large degree saturates p at 1
    assert len(a.graph.pinned) <= 2 < len(random_scaled_network(16, 5, n_pinned=16).graph.pinned)
    full = random_scaled_network(3, 1, degree=10.0).graph.adjacency
    assert np.array_equal(full > 0, ~np.eye(3, dtype=bool))


def test_scaled_network_custom_gains():
    net = random_scaled_network(5, 2, k1=[1.0], k2=[2.0], beta=[7.0])
    assert net.gains.n == 1
    np.testing.assert_allclose(net.gains.K1[:, 0], 1.0 / net.row_sum)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"N": 0, "seed": 1}, ValueError, "N must be >= 1"),
        ({"N": 2.0, "seed": 1}, TypeError, "N must be an integer"),
        ({"N": True, "seed": 1}, TypeError, "N must be an integer"),
        ({"N": 4, "seed": -1}, ValueError, "seed must be >= 0"),
        ({"N": 4, "seed": None}, TypeError, "seed must be an integer"),
        ({"N": 4, "seed": 1, "degree": 0.0}, ValueError, "degree must be positive"),
        ({"N": 4, "seed": 1, "degree": float("nan")}, ValueError, "degree must be positive"),
        ({"N": 4, "seed": 1, "degree": "2"}, TypeError, "degree must be a real"),
        ({"N": 4, "seed": 1, "n_pinned": 0}, ValueError, "n_pinned must be in"),
        ({"N": 4, "seed": 1, "n_pinned": 5}, ValueError, "n_pinned must be in"),
        ({"N": 4, "seed": 1, "n_pinned": 1.5}, TypeError, "n_pinned must be an integer"),
        ({"N": 4, "seed": 1, "k1": [0.1, -0.2]}, ValueError, "k1 must have finite positive"),
        ({"N": 4, "seed": 1, "k2": []}, ValueError, "k2 must be a non-empty vector"),
        ({"N": 4, "seed": 1, "beta": [[1.0]]}, ValueError, "beta must be a non-empty vector"),
        ({"N": 4, "seed": 1, "beta": [1.0]}, ValueError, "one entry per joint"),
    ],
)
def test_scaled_network_bad_inputs(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        random_scaled_network(**kwargs)


def test_numpy_integers_accepted():
    net = random_scaled_network(np.int64(6), np.int32(3), n_pinned=np.int64(2))
    assert net.graph == random_scaled_network(6, 3, n_pinned=2).graph
