"""The general decisions of lagproof.proofs.general as the paper's ledger records them: the
scope kinds (paper_repro.ledger) and the claims built from the steps (paper_repro.checks.proofs);
the library's own tests: tests/test_proofs_general.py."""

import dataclasses

import pytest

from lagproof.proofs import general as G
from lagproof.proofs import theorem1_steps, theorem2_steps
from paper_repro.ledger import SCOPE_KINDS, Claim


@pytest.fixture(scope="module")
def instance_steps():
    return {s.id: s for s in (*theorem1_steps(2, 2), *theorem2_steps(2, 2, 2))}


@pytest.mark.slow
def test_every_step_has_a_general_decision_and_scope(instance_steps):
    general = {g.id: g for g in G.general_steps()}
    assert set(general) == set(instance_steps)
    assert G.SCOPE_KINDS == SCOPE_KINDS
    for sid, st in instance_steps.items():
        sc = st.general_scope
        assert sc is not None and sc["kind"] in SCOPE_KINDS and sc["detail"].strip(), sid
        sizes = "N = 2, n = 2" + (", d = 2" if sid.startswith("thm2") else "")
        assert sc == G.scope_of(dataclasses.replace(st, general_scope=None), sizes), sid
    not_general = {sid for sid, g in general.items() if g.kind != G.GENERAL}
    # only these two are not decided for all sizes, and each says why
    assert not_general == {"thm2-eq14", "thm2-eq21-line8"}
    assert "Not an identity in N and n" in general["thm2-eq14"].detail
    assert "spectral theorem" in general["thm2-eq21-line8"].detail
    assert general["thm2-eq14"].verdict is None


@pytest.mark.slow
def test_claim_scope_field(instance_steps):
    from paper_repro.checks.proofs import _step_claim

    base = {"id": "x", "paper_ref": "r", "statement": "s", "status": "reproduced"}
    assert "scope" not in Claim(**base).to_dict()
    c = Claim(**base, scope={"kind": "general", "detail": "all N"})
    assert c.to_dict()["scope"] == {"kind": "general", "detail": "all N", "hypotheses": []}
    for bad in ({"kind": "some", "detail": "d"}, {"kind": "general", "detail": " "}, {"kind": 1}):
        with pytest.raises(ValueError, match="scope"):
            Claim(**base, scope=bad)
    for st in instance_steps.values():
        claim = _step_claim(st, ("tests/test_proofs_general.py",))
        assert claim.scope == dict(st.general_scope), st.id
