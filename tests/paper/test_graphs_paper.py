"""The paper's printed H (Sect. 2, Fig. 1) and its ledger deciders (paper_repro.checks), on
lagproof.graphs (the library's own tests: tests/test_graphs.py)."""

from __future__ import annotations

import numpy as np

from lagproof.graphs import LeaderGraph
from paper_repro.data import H_PRINTED
from tests.test_graphs import ATOL


def test_printed_H_reconstruction():
    g = LeaderGraph.from_H(H_PRINTED)
    assert np.array_equal(g.H, H_PRINTED)
    assert g.pinned == (1, 2)
    # agent 2 receives from 4, 3 from 2, 4 from 1 and 3 (a_ij > 0: i receives from j)
    expected = [(0, 1, 1.0), (0, 2, 1.0), (1, 4, 1.0), (2, 3, 1.0), (3, 4, 1.0), (4, 2, 1.0)]
    assert g.edges() == expected
    rep = g.report()
    assert rep.has_spanning_tree and rep.positive_stable
    assert np.isclose(rep.min_real_part, np.linalg.eigvals(H_PRINTED).real.min(), atol=ATOL)


# ------------------------------------------- ledger deciders of Sect. 2 / Fig. 1
def test_fig1_edges_read_off_H_independently():
    from paper_repro.checks.graph_facts import _edges_from_printed_H

    is_LB, arrows = _edges_from_printed_H(H_PRINTED)
    assert is_LB
    g = LeaderGraph.from_H(H_PRINTED)
    assert {(j, i, w) for j, i, w in g.edges()} == arrows
    # the decider can fail: a positive off-diagonal entry or a negative row sum is not L + B
    assert not _edges_from_printed_H([[1, 1], [0, 1]])[0]
    assert not _edges_from_printed_H([[1, -2], [0, 1]])[0]
    # and a different H gives a different arrow set (agent 3 <- 1 instead of 3 <- 2)
    H2 = np.array(H_PRINTED, dtype=float)
    H2[2, 1], H2[2, 0] = 0.0, -1.0
    assert _edges_from_printed_H(H2)[1] != arrows


def test_sect2_lyapunov_inconclusive_search_is_not_a_refutation(monkeypatch):
    from paper_repro.checks import graph_facts as chk

    chk.lyapunov_counterexample.cache_clear()
    monkeypatch.setattr(chk, "LYAP_SEARCH_TRIES", 0)
    try:
        claim = chk._claim_sect2_lyapunov_form()
        # the sentence (a P > 0 with HP + PH^T > 0 exists) is certified for the printed H (an
        # instance of a general sentence: not_reproduced, never refuted); an inconclusive
        # search for the other form is reported, never turned into a verdict
        assert claim.status == "not_reproduced" and claim.scope["kind"] == "instances"
        assert "inconclusive" in claim.notes
    finally:
        chk.lyapunov_counterexample.cache_clear()
    monkeypatch.undo()
    claim = chk._claim_sect2_lyapunov_form()
    assert claim.status == "not_reproduced"
    assert "counterexample" in claim.notes and "thm2-eq19-line4" in claim.reason


def test_split_check_modules_build_one_claim_per_function():
    """graph_facts / theorem1_lmi / theorem2_threshold: each claim comes from its own
    function, the ids are distinct across the three modules and claims() lists them all."""
    from paper_repro.checks import graph_facts, theorem1_lmi, theorem2_threshold

    ids = []
    for mod in (graph_facts, theorem1_lmi, theorem2_threshold):
        made = [make().id for make in mod.CLAIMS]
        assert [c.id for c in mod.claims()] == made
        # one claim per function, named after its claim id
        assert [f.__name__ for f in mod.CLAIMS] == ["_claim_" + i.replace("-", "_") for i in made]
        ids += made
    assert len(ids) == len(set(ids))  # distinct across the three modules
