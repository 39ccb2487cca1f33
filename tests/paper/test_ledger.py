"""Tests of the claims ledger (paper_repro.ledger) and its command line."""

import json
import re
import subprocess
import sys

import pytest

from paper_repro import ROOT
from paper_repro.ledger import (
    STATUSES,
    Claim,
    Reading,
    ledger_dict,
    ledger_markdown,
    verdict,
    write_ledger,
)


@pytest.fixture(scope="module")
def dynamics_ledger():
    out = subprocess.run(
        [sys.executable, "-m", "paper_repro", "claims", "--json", "--only", "dynamics"],
        capture_output=True,
        text=True,
        check=True,
        cwd="/",  # the pipeline must not depend on the working directory
    )
    return json.loads(out.stdout)


@pytest.mark.slow
def test_cli_json_shape(dynamics_ledger):
    assert set(dynamics_ledger) == {
        "status_rules",
        "sections",
        "claims",
        "choices",
        "observations",
        "not_checkable_sentences",
        "provenance",
        "sentence_map",
        "overlap_groups",
        "environment",
    }
    assert dynamics_ledger["environment"]["sympy"]
    keys = {
        "id",
        "paper_ref",
        "statement",
        "status",
        "paper_value",
        "reproduced_value",
        "readings",
        "evidence",
        "notes",
        "quote",
        "section",
        "reason",
        "depends_on",
        "kind",
        "quantitative",
        "corrections_used",
        "choices_used",
    }
    for c in dynamics_ledger["claims"]:
        assert set(c) == keys
        assert c["status"] in STATUSES
        assert c["evidence"], f"{c['id']} has no evidence"


@pytest.mark.slow
def test_evidence_points_at_existing_tests_and_notebooks(dynamics_ledger):
    for c in dynamics_ledger["claims"]:
        for ev in c["evidence"]:
            path, _, node = ev.partition("::")
            assert (ROOT / path).exists(), f"{c['id']}: {path} missing"
            if node:
                func = re.sub(r"\[.*\]$", "", node)
                assert f"def {func}(" in (ROOT / path).read_text(), f"{c['id']}: {ev} missing"


def test_claim_validation():
    with pytest.raises(ValueError, match="slug"):
        Claim(id="Bad Id", paper_ref="x", statement="y", status="reproduced")
    with pytest.raises(ValueError, match="status"):
        Claim(id="ok", paper_ref="x", statement="y", status="fine")
    with pytest.raises(ValueError, match="status"):
        Reading(name="r", value=1, status="maybe")


def test_verdict_mapping():
    assert verdict(True) == "reproduced"
    assert verdict(True, corrected=True) == "reproduced_with_correction"
    assert verdict(False) == "refuted"
    assert verdict(True, partial=True) == "partially_reproduced"
    assert verdict(False, partial=True) == "not_reproduced"


def test_write_ledger_atomic_and_readable(tmp_path):
    import numpy as np

    claims = [
        Claim(
            id="a-1",
            paper_ref="eq. (1)",
            statement="s",
            status="refuted",
            paper_value=0.5,
            reproduced_value=np.float64(0.25),
            notes="residual x",
            readings=[Reading("r1", np.array([1.0]), "refuted")],
        ),
        Claim(id="a-2", paper_ref="eq. (2)", statement="t", status="reproduced"),
    ]
    j, m = write_ledger(claims, tmp_path)
    data = json.loads(j.read_text())
    assert data["claims"][0]["reproduced_value"] == 0.25
    assert data["claims"][0]["readings"] == [{"name": "r1", "value": [1.0], "status": "refuted"}]
    text = m.read_text()
    assert "| `a-1` |" in text and "## Errata" in text and "residual x" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["CLAIMS.md", "claims.json"]
    assert j.stat().st_mode & 0o044 == 0o044, "ledger files must be readable by others"
    assert ledger_markdown(claims) == text
    assert ledger_dict(claims)["claims"][1]["status"] == "reproduced"


def test_failed_write_leaves_no_partial_file(tmp_path):
    from lagproof._atomic import atomic_path

    target = tmp_path / "fig.png"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_unknown_module_is_an_error():
    from paper_repro.ledger import collect_claims

    with pytest.raises(ValueError, match="unknown check module"):
        collect_claims(["nope"])


def test_decision_records_margin_and_fragility():
    from paper_repro.ledger import decision, decisions_of

    d = decision("x <= 0.25", 0.2, "<=", 0.25)
    assert d["holds"] and d["margin"] == pytest.approx(0.2) and not d["fragile"]
    d = decision("x > 0.5", 0.4, ">", 0.5)
    assert not d["holds"] and d["margin"] == pytest.approx(-0.2) and not d["fragile"]
    assert decision("x <= 1", 1 + 1e-9, "<=", 1.0)["fragile"]
    assert decisions_of({"a": [{"b": d}], "c": 1}) == [d]
    with pytest.raises(ValueError, match="relation"):
        decision("x", 1.0, "==", 1.0)
    with pytest.raises(ValueError, match="threshold"):
        decision("x", 1.0, "<", 0.0)


def test_every_evidence_of_the_committed_ledger_exists():
    """Each evidence id of figures/claims.json names a file that exists and, for a test node
    id, a test defined in it (moving a test must move its citation)."""
    committed = json.loads((ROOT / "figures" / "claims.json").read_text(encoding="utf-8"))
    missing = []
    for c in committed["claims"]:
        for ev in c.get("evidence", []):
            path, _, node = ev.partition("::")
            func = re.sub(r"\[.*\]$", "", node)
            f = ROOT / path
            if not f.exists() or (func and f"def {func}(" not in f.read_text(encoding="utf-8")):
                missing.append(f"{c['id']}: {ev}")
    assert not missing, "\n".join(missing)
