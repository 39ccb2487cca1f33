"""No fragile verdicts: the quantitative verdicts do not change under a 1e-12 perturbation.

Every float simulation input of the Examples (initial states, arm parameters, gains,
disturbance, leader, Γ, c1, c2: :data:`paper_repro.perturbation.PERTURBED_KEYS`) is perturbed by a
relative 1e-12 with alternating signs (:data:`paper_repro.perturbation.PERTURB_ENV`), the check
modules that decide quantitative claims are rerun in a fresh interpreter, and every status
must be what the unperturbed run gives.  The ledger's own record of how close each verdict
is to flipping (``decision_margin``, ``fragile``) is checked against the committed ledger.
"""

from __future__ import annotations

import numpy as np

from paper_repro.ledger import load_ledger
from paper_repro.perturbation import PERTURB_ENV


def test_the_second_environment_check_is_the_perturbation_test():
    """``check --second-environment`` (the README's test command) rebuilds every artefact
    with the inputs perturbed by 1e-12 and compares it with the committed files: every
    status exactly (no verdict flips), every number within its rule.  This test pins that
    wiring; the check itself runs once per CI run, not here (it is the 2-minute rebuild).
    """
    from paper_repro.__main__ import SECOND_ENVIRONMENT

    assert SECOND_ENVIRONMENT[PERTURB_ENV] == "1e-12"


def test_the_perturbation_moves_every_listed_input(monkeypatch):
    from paper_repro.perturbation import PERTURBED_KEYS, maybe_perturbed

    example = {k: np.array([0.5, -2.0, 3.0]) for k in PERTURBED_KEYS}
    example["H"] = np.array([1.0, 2.0])  # a printed matrix: never perturbed
    monkeypatch.delenv(PERTURB_ENV, raising=False)
    same = maybe_perturbed(example)
    assert all(np.array_equal(same[k], example[k]) for k in example)
    monkeypatch.setenv(PERTURB_ENV, "1e-12")
    moved = maybe_perturbed(example)
    for k in PERTURBED_KEYS:
        rel = np.abs(np.asarray(moved[k], float) / example[k] - 1)
        assert np.all((rel > 0.5e-12) & (rel < 2e-12)), k
    assert np.array_equal(moved["H"], example["H"])


def test_every_quantitative_claim_has_a_decision_margin_and_none_is_fragile():
    ledger = load_ledger()
    quantitative = [c for c in ledger["claims"] if c.get("quantitative")]
    assert quantitative
    missing = [c["id"] for c in quantitative if "decision_margin" not in c]
    assert missing == []
    # a fragile verdict (a comparison within the numerical error of its threshold) would be
    # undecided by the computation: the ledger must show none, or this test names it
    assert [c["id"] for c in ledger["claims"] if c.get("fragile")] == []
    assert all(c["decision_margin"] > 0 for c in quantitative)
