"""No fragile verdicts: the quantitative verdicts do not change under a 1e-12 perturbation.

Every float simulation input of the Examples (initial states, arm parameters, gains,
disturbance, leader, Γ, c1, c2: :data:`paper_repro.perturbation.PERTURBED_KEYS`) is perturbed by a
relative 1e-12 with alternating signs (:data:`paper_repro.perturbation.PERTURB_ENV`), the check
modules that decide quantitative claims are rerun in a fresh interpreter, and every status
must be what the unperturbed run gives.  The ledger's own record of how close each verdict
is to flipping (``decision_margin``, ``fragile``) is checked against the committed ledger.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from paper_repro import ROOT
from paper_repro.ledger import load_ledger
from paper_repro.perturbation import PERTURB_ENV

#: The check modules whose claims are quantitative (``quantitative=True``).
MODULES = ("simulation", "beyond")
_SCRIPT = """
import json, sys
from paper_repro.ledger import collect_claims
out = {c.id: [c.status, [r.status for r in c.readings]] for c in collect_claims(sys.argv[1:])}
print(json.dumps(out))
"""


def _start(perturb: str | None) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != PERTURB_ENV}
    if perturb is not None:
        env[PERTURB_ENV] = perturb
    return subprocess.Popen(
        [sys.executable, "-c", _SCRIPT, *MODULES],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
        cwd=ROOT,
    )


def _statuses(proc: subprocess.Popen) -> dict:
    out, _ = proc.communicate(timeout=1200)
    assert proc.returncode == 0, out[-2000:]
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.parametrize("delta", ["1e-12"])
def test_quantitative_verdicts_survive_a_1e12_perturbation(delta):
    # both runs at once (one per core): the perturbed one recomputes every simulation
    base_run, perturbed_run = _start(None), _start(delta)
    base, perturbed = _statuses(base_run), _statuses(perturbed_run)
    assert set(base) == set(perturbed)
    changed = {k: (base[k], perturbed[k]) for k in base if base[k] != perturbed[k]}
    assert changed == {}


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
