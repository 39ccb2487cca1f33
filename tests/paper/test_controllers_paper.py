"""The paper's laws on its examples, decided by paper_repro.checks.simulation (the library's
own tests of lagproof.controllers: tests/test_controllers.py)."""

from __future__ import annotations

import numpy as np

from paper_repro.examples import example1, example2


def test_leader_position_used_only_by_pinned_agents():
    from paper_repro.checks.simulation import agents_using_leader

    for law_name, s in (("eq3", example1()), ("eq14", example2())):
        pinned = list(np.flatnonzero(np.asarray(s.network.graph.pinning) > 0))
        assert agents_using_leader(law_name, "q0") == pinned
        # the perturbation does reach every agent through the leader's velocity
        assert agents_using_leader(law_name, "dq0") == list(range(s.network.N))
