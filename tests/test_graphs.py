"""Tests for lagproof.graphs: H = L + B, spanning trees, positive stability (Sect. 2).

Example 1's network is the one of scenarios/example1.toml (tests/_scenarios.py); the paper's
printed H and its ledger deciders: tests/paper/test_graphs_paper.py.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.graphs import (
    LeaderGraph,
    laplacian_matrix,
    leading_principal_minors,
    pinned_laplacian,
    random_leader_graph,
    unreachable_agents,
)
from tests._scenarios import example_H

#: Float tolerance for eigenvalue / matrix identities of small integer matrices.
ATOL = 1e-10


@st.composite
def adjacency_and_pinning(draw, max_n: int = 7):
    n = draw(st.integers(1, max_n))
    mask = draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))
    weights = draw(st.lists(st.sampled_from([0.5, 1.0, 2.0]), min_size=n * n, max_size=n * n))
    A = (np.array(mask, dtype=float) * np.array(weights)).reshape(n, n)
    np.fill_diagonal(A, 0.0)
    b = np.array(draw(st.lists(st.sampled_from([0.0, 0.0, 1.0]), min_size=n, max_size=n)))
    return A, b


@settings(max_examples=60, deadline=None)
@given(adjacency_and_pinning())
def test_laplacian_rows_sum_to_zero_and_H_rows_sum_to_pinning(ab):
    A, b = ab
    L = laplacian_matrix(A)
    assert np.allclose(L.sum(axis=1), 0.0, atol=ATOL)
    assert np.allclose(pinned_laplacian(A, b).sum(axis=1), b, atol=ATOL)


@settings(max_examples=80, deadline=None)
@given(adjacency_and_pinning())
def test_H_positive_stable_iff_spanning_tree(ab):
    A, b = ab
    g = LeaderGraph(A, b, require_spanning_tree=False)
    rep = g.report()
    assert rep.has_spanning_tree == (unreachable_agents(A, b) == ())
    assert rep.positive_stable == rep.has_spanning_tree
    # the exact decision agrees with the float spectrum
    assert (rep.min_real_part > ATOL) == rep.positive_stable


@settings(max_examples=40, deadline=None)
@given(adjacency_and_pinning())
def test_from_H_round_trip(ab):
    A, b = ab
    g = LeaderGraph(A, b, require_spanning_tree=False)
    if not g.report().has_spanning_tree:
        return
    g2 = LeaderGraph.from_H(g.H)
    assert g2 == g


def test_leading_minors_exact():
    M = np.array([[4.0, 2.0, 1.0], [2.0, 5.0, 3.0], [1.0, 3.0, 6.0]])
    minors = leading_principal_minors(M)
    assert [float(m) for m in minors] == [4.0, 16.0, 67.0]
    assert float(minors[-1]) == pytest.approx(np.linalg.det(M))


def test_leading_minors_zero_pivot_branch():
    M = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert leading_principal_minors(M) == (0, -1)


def test_constructors_agree():
    edges = [(2, 3), (4, 2), (1, 4), (3, 4)]
    g1 = LeaderGraph.from_edges(4, edges, pinned=[1, 2])
    G = nx.DiGraph()
    G.add_nodes_from(range(5))
    G.add_edges_from([(0, 1), (0, 2), *edges])
    g2 = LeaderGraph.from_networkx(G)
    g3 = LeaderGraph.from_adjacency(g1.adjacency, g1.pinning)
    assert g1 == g2 == g3 == LeaderGraph.from_H(example_H())
    assert LeaderGraph.from_networkx(g1.to_networkx()) == g1


def test_unreachable_agents_named():
    with pytest.raises(ValueError, match=r"cannot reach agent\(s\) 3, 4"):
        LeaderGraph.from_edges(4, [(1, 2), (3, 4), (4, 3)], pinned=[1])


@pytest.mark.parametrize(
    ("A", "b", "match"),
    [
        ([[0, 1], [1, 0], [0, 0]], [1, 0], "square"),
        ([[0, -1], [1, 0]], [1, 0], "negative weight a_12"),
        ([[1, 0], [1, 0]], [1, 0], "self-loop at agent 1"),
        ([[0, 0], [1, 0]], [1, 0, 0], "pinning must have shape"),
        ([[0, 0], [1, 0]], [-1, 0], "negative weight b_10"),
        ([[0, np.nan], [1, 0]], [1, 0], "non-finite"),
    ],
)
def test_bad_input(A, b, match):
    with pytest.raises(ValueError, match=match):
        LeaderGraph(np.array(A, dtype=float), np.array(b, dtype=float))


def test_bad_constructor_input():
    with pytest.raises(ValueError, match="positive off-diagonal"):
        LeaderGraph.from_H([[1, 1], [0, 1]])
    with pytest.raises(ValueError, match="negative sum"):
        LeaderGraph.from_H([[1, -2], [0, 1]])
    with pytest.raises(ValueError, match="pinned agent 5"):
        LeaderGraph.from_edges(2, [], pinned=[5])
    with pytest.raises(ValueError, match="self-loop"):
        LeaderGraph.from_edges(2, [(1, 1)], pinned=[1])
    G = nx.DiGraph([(1, 0)])
    with pytest.raises(ValueError, match="must not receive"):
        LeaderGraph.from_networkx(G)
    with pytest.raises(ValueError, match="nodes 0"):
        LeaderGraph.from_networkx(nx.DiGraph([(0, 2)]))


def test_immutable():
    g = LeaderGraph.from_H(example_H())
    with pytest.raises(ValueError):
        g.adjacency[0, 1] = 3.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_leader_graph_has_spanning_tree(seed):
    g = random_leader_graph(20, seed, p=0.05, n_pinned=2, weighted=True)
    rep = g.report()
    assert rep.has_spanning_tree and rep.positive_stable
    assert random_leader_graph(20, seed, p=0.05, n_pinned=2, weighted=True) == g


@pytest.mark.parametrize(
    ("edges", "pinned", "match"),
    [
        ([(1.7, 2)], [1], r"edges entry \(1\.7, 2\): agent id 1\.7 is not an integer"),
        ([(1, 2.5)], [1], r"agent id 2\.5 is not an integer"),
        ([(True, 2)], [1], "agent id True is not an integer"),
        ([(1, 2)], [1.7], r"pinned entry 1\.7: agent id 1\.7 is not an integer"),
        ([(1, 2), (1, 2, 3.0)], [1], r"edges entry \(1, 2, 3\.0\) duplicates edges entry \(1, 2\)"),
        ([(0, 1)], [1], r"edges entry \(0, 1\) pins agent 1, which is already pinned by pinned"),
        ([(0, 1), (0, 1, 2.0)], [], r"edges entry \(0, 1, 2\.0\) pins agent 1, which is already"),
        ([(1, 2)], [1, 1], "pinned agent 1 is given twice"),
        ([(1, 2, 0.0)], [1], r"weight 0\.0 must be finite and positive"),
        ([(1, 2, -1.0)], [1], r"weight -1\.0 must be finite and positive"),
        ([(1, 2, "x")], [1], "weight 'x' is not a number"),
        ([(1, 2)], {1: float("nan")}, "weight nan must be finite"),
    ],
)
def test_from_edges_rejects_ambiguous_entries(edges, pinned, match):
    with pytest.raises(ValueError, match=match):
        LeaderGraph.from_edges(2, edges, pinned=pinned)


def test_from_edges_integral_floats_accepted():
    # 2.0 is an exact agent id (e.g. from a TOML/JSON float); only non-integers are rejected
    g = LeaderGraph.from_edges(2, [(1.0, 2.0)], pinned=[np.int64(1)])
    assert g == LeaderGraph.from_edges(2, [(1, 2)], pinned=[1])
