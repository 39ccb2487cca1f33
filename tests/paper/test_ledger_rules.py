"""The ledger's status rules (paper_repro.ledger docstring), enforced on the committed ledger.

``python -m paper_repro check`` guarantees that ``figures/claims.json`` is what the code
computes today, so these rules are checked on that file (fast) rather than on a rebuild.
The verbatim tests need the paper's text: they read ``$LAGPROOF_PAPER_TEXT`` or
``../shared/paper/`` and skip, saying so, when neither exists.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from paper_repro import FIGURES
from paper_repro.ledger import (
    KINDS,
    STATUS_RULES,
    STATUSES,
    Claim,
    apply_chain_rule,
    attach_quotes,
)
from paper_repro.quotes import (
    missing_quotes,
    normalise,
    paper_text,
    parse_quote_table,
    quote_table,
)

LEDGER = json.loads((FIGURES / "claims.json").read_text(encoding="utf-8"))
CLAIMS = LEDGER["claims"]
APART = LEDGER["choices"] + LEDGER["observations"]


def _quotes(c: dict) -> list[str]:
    return [c["quote"]] if isinstance(c["quote"], str) else list(c["quote"])


@pytest.fixture(scope="module")
def text() -> str:
    t = paper_text()
    if t is None:
        pytest.skip(
            "paper text not found: set LAGPROOF_PAPER_TEXT or provide "
            "../shared/paper/000_d0f68fcc0ce569bb.txt; verbatim checks did NOT run"
        )
    return t


def test_every_claim_quotes_the_paper_verbatim(text):
    quotes = {c["id"]: tuple(_quotes(c)) for c in CLAIMS}
    assert all(quotes.values()), [k for k, v in quotes.items() if not v]
    assert missing_quotes(quotes, text) == []


def test_not_checkable_sentences_are_verbatim_and_have_reasons(text):
    nc = LEDGER["not_checkable_sentences"]
    assert nc, "the ledger lists the sentences judged not checkable"
    quotes = {f"nc{i}": tuple(_quotes(n)) for i, n in enumerate(nc)}
    assert missing_quotes(quotes, text) == []
    assert all(n["reason"].strip() for n in nc)


def test_verbatim_check_can_fail(text):
    # a retyped formula (one space moved inside a LaTeX command) is not verbatim
    assert missing_quotes({"x": (r"\left[ \sum_{j=1}^N a_{ij}(q_i - q_j)",)}, text)
    assert not missing_quotes({"x": ("Property 2 The matrix",)}, text)


def test_statuses_and_kinds_are_known():
    assert all(c["status"] in STATUSES for c in CLAIMS + APART)
    assert all(c["kind"] == "claim" for c in CLAIMS)
    assert {c["kind"] for c in APART} <= set(KINDS) - {"claim"}


def test_claims_are_in_paper_order_with_one_line_reasons():
    table = quote_table()
    ranks = [table.section_rank(c["section"]) for c in CLAIMS]
    assert ranks == sorted(ranks)
    for c in CLAIMS:
        # one line, whole: the ledger never truncates a reason (a page may shorten it)
        assert c["reason"] and "\n" not in c["reason"], c["id"]
        assert not c["reason"].endswith(("…", "...")), c["id"]


def test_reproduced_rests_only_on_reproduced():
    status = {c["id"]: c["status"] for c in CLAIMS + APART}
    for c in CLAIMS:
        assert all(d in status for d in c["depends_on"]), c["id"]
        if c["status"] == "reproduced":
            bad = [d for d in c["depends_on"] if status[d] != "reproduced"]
            assert not bad, f"{c['id']} is reproduced but rests on {bad}"


def test_corrections_are_stated():
    for c in CLAIMS:
        if c["status"] == "reproduced_with_correction":
            assert "orrect" in c["notes"], f"{c['id']}: the notes must state the correction"


def test_partial_only_for_quantitative_statements():
    for c in CLAIMS:
        if c["status"] == "partially_reproduced":
            assert c["quantitative"], f"{c['id']} is partially_reproduced but not quantitative"


def test_not_checkable_says_what_is_missing():
    for c in CLAIMS:
        if c["status"] == "not_checkable":
            assert c["reason"].strip(), c["id"]


def test_same_quote_same_status():
    seen: dict[str, tuple[str, str]] = {}
    for c in CLAIMS:
        key = " ‖ ".join(normalise(q) for q in _quotes(c))
        if key in seen:
            other, st = seen[key]
            assert st == c["status"], f"{c['id']} ({c['status']}) and {other} ({st}) quote alike"
        seen[key] = (c["id"], c["status"])


def test_status_rules_are_published():
    assert LEDGER["status_rules"] == STATUS_RULES
    md = (FIGURES / "CLAIMS.md").read_text(encoding="utf-8")
    assert all(f"**{k}**" in md for k in STATUS_RULES)
    assert md.index("## Errata") > max(md.index(f"`{c['id']}`") for c in CLAIMS)


def _claim(cid: str, status: str, deps=(), notes="") -> Claim:
    return Claim(id=cid, paper_ref="x", statement="y", status=status, depends_on=deps, notes=notes)


def test_chain_rule_lowers_and_refuses():
    a = _claim("a", "reproduced_with_correction", notes="Correction: z.")
    b = _claim("b", "reproduced", ("a",))
    c = _claim("c", "reproduced", ("b",))
    out = {x.id: x for x in apply_chain_rule([c, b, a])}
    assert out["b"].status == out["c"].status == "reproduced_with_correction"
    assert "Chain rule" in out["c"].notes
    with pytest.raises(ValueError, match="must decide"):
        apply_chain_rule([_claim("r", "refuted"), _claim("s", "reproduced", ("r",))])
    with pytest.raises(ValueError, match="cyclic"):
        apply_chain_rule([_claim("p", "reproduced", ("q",)), _claim("q", "reproduced", ("p",))])
    with pytest.raises(ValueError, match="unknown"):
        apply_chain_rule([_claim("p", "reproduced", ("nope",))])


def test_attach_quotes_requires_a_quote_and_no_orphans():
    table = parse_quote_table(
        {"claims": {"b": {"section": "s1", "quote": "w"}}}, sections={"s1": "One", "s2": "Two"}
    )
    a = _claim("a", "reproduced")
    with pytest.raises(ValueError, match="no quote"):
        attach_quotes([a, _claim("b", "reproduced")], table)
    with pytest.raises(ValueError, match="no check module produced"):
        attach_quotes([replace(a, quote="v", section="s2")], table)
    out = attach_quotes([replace(a, quote="v", section="s2"), _claim("b", "refuted")], table)
    assert [c.id for c in out] == ["b", "a"] and out[0].quote == ("w",)
    choice = replace(_claim("k", "not_checkable"), kind="choice")
    assert attach_quotes([choice], table, strict=False)[0].quote == ()


def test_quote_table_rejects_bad_entries():
    with pytest.raises(ValueError, match="unknown section"):
        parse_quote_table({"claims": {"x": {"section": "t", "quote": "q"}}}, sections={"s": "S"})
    with pytest.raises(ValueError, match="reason"):
        parse_quote_table({"not_checkable": [{"section": "s", "quote": "q"}]}, sections={"s": "S"})
    with pytest.raises(ValueError, match=r"outline\.toml"):
        parse_quote_table({"sections": {"s": "S"}}, sections={"s": "S"})


def test_a_check_running_a_corrected_form_cannot_be_reproduced_without_declaring_it():
    """Provenance by construction (issue 17, item 1): no declaration anywhere.

    The "check" below runs a corrected form (the Lyapunov matrix of eq. (19) on a
    non-symmetric H) through a memoised helper shared by two claims, and calls
    ``verdict(True)`` without ``corrected=True`` and without ``depends_on``.  Both claims
    carry the correction and the provenance rule makes neither ``reproduced``; a claim
    built after them that computes nothing is charged with nothing.
    """
    import numpy as np

    from lagproof.lmi import lyapunov_matrix
    from lagproof.provenance import memo
    from paper_repro.ledger import apply_provenance_rule, claim_scope, verdict

    H = np.array([[2.0, -1.0], [0.0, 1.0]])

    @memo
    def shared() -> float:
        return float(np.linalg.eigvalsh(lyapunov_matrix(np.diag([1.0, 2.0]), H, "PH")).min())

    with claim_scope():
        a = Claim(id="a", paper_ref="x", statement="y", status=verdict(shared() > 0))
        b = Claim(id="b", paper_ref="x", statement="y", status=verdict(shared() > 0))
        c = Claim(id="c", paper_ref="x", statement="y", status=verdict(True))
    assert a.uses == b.uses == ("eq19-lyapunov-ph",) and c.uses == ()
    out = {x.id: x for x in apply_provenance_rule([a, b, c])}
    assert out["a"].status == out["b"].status == "reproduced_with_correction"
    assert "eq19-lyapunov-ph" in out["a"].notes and out["c"].status == "reproduced"
    # replace() keeps what was collected; the serialised claim names it
    assert replace(out["a"], notes="z").uses == ("eq19-lyapunov-ph",)
    assert out["a"].to_dict()["corrections_used"] == ["eq19-lyapunov-ph"]


def test_no_reproduced_claim_used_a_correction():
    """On the committed ledger: every reproduced claim's computation used no correction."""
    bad = [c["id"] for c in CLAIMS if c["status"] == "reproduced" and c["corrections_used"]]
    assert not bad, bad


def test_overlapping_quotes_form_groups_with_justified_splits(text):
    """Claims whose quotes overlap agree in status, or the difference is a declared split.

    The rule is checked on the committed ledger's groups (``overlap_groups``, rebuilt by
    ``python -m paper_repro``) and recomputed here from the paper's text.
    """
    from paper_repro.sentences import overlap_summary

    fresh = overlap_summary(CLAIMS, text=text)
    assert fresh == LEDGER["overlap_groups"]
    assert fresh["problems"] == [], fresh["problems"]
    assert fresh["groups"], "no overlapping quotes found: the locator is broken"


def test_overlap_rule_can_fail(text):
    from paper_repro.sentences import Split, overlap_summary

    group = next(g for g in LEDGER["overlap_groups"]["groups"] if g["splits"])
    a, b = group["splits"][0]["claims"]
    claims = [c for c in CLAIMS if c["id"] in (a, b)]
    # the same two claims without their declared split: an undeclared difference
    out = overlap_summary(claims, splits=(), text=text)
    assert any("declare the split" in p for p in out["problems"])
    # a printed-vs-corrected split where the printed claim is the better one
    flipped = [
        {**c, "status": "reproduced_with_correction" if c["id"] == b else "reproduced"}
        for c in claims
    ]
    bad = overlap_summary(flipped, splits=(Split((a, b), "printed-vs-corrected", "x"),), text=text)
    assert any("no better" in p for p in bad["problems"])


def test_different_parts_split_fails_when_one_quote_contains_the_other(text):
    from paper_repro.sentences import Split, overlap_summary

    real = next(c for c in CLAIMS if c["id"] == "thm2-threshold-exists")
    part = {**real, "id": "fake-part", "quote": real["quote"][:60], "status": "refuted"}
    split = Split((real["id"], "fake-part"), "different-parts", "x")
    out = overlap_summary([real, part], splits=(split,), text=text)
    assert any("contains the other" in p for p in out["problems"]), out


# ---------------------------------------------------------------- the suite's own choices
def _sens_claim(status: str, reads=("test-sens-limit",)) -> Claim:
    return Claim(
        id="x-claim",
        paper_ref="Sect. 0",
        statement="s",
        status=status,
        reason="r",
        uses=reads,
        reads=reads,
        quantitative=True,
    )


def test_sensitivity_rule_takes_the_weakest_status_over_the_range():
    from lagproof.provenance import Choice
    from paper_repro.ledger import apply_sensitivity_rule

    Choice("test-sens-limit", 0.25, (0.1, 0.5), "a test threshold", "of the amplitude")
    runs = {
        ("m", "test-sens-limit", 0.1): {"x-claim": "not_reproduced"},
        ("m", "test-sens-limit", 0.5): {"x-claim": "reproduced"},
    }
    (c,) = apply_sensitivity_rule([_sens_claim("partially_reproduced")], runs)
    assert c.status == "not_reproduced"
    assert "test-sens-limit = 0.1" in c.reason and c.sensitivity["at_defaults"] != c.status
    assert [e["status"] for e in c.sensitivity["flips"]] == ["not_reproduced", "reproduced"]
    # a refutation that an accepted value does not reproduce is not a refutation
    (r,) = apply_sensitivity_rule([_sens_claim("refuted")], runs)
    assert r.status == "not_reproduced"
    # no flip: status and reason stand
    same = {k: {"x-claim": "refuted"} for k in runs}
    (s,) = apply_sensitivity_rule([_sens_claim("refuted")], same)
    assert s.status == "refuted" and s.reason == "r" and s.sensitivity["flips"] == []
    # a claim that read no choice is left alone
    (n,) = apply_sensitivity_rule([_sens_claim("reproduced", reads=())], runs)
    assert n.sensitivity is None and n.status == "reproduced"


def test_every_claim_that_read_a_choice_shows_its_range_and_is_the_weakest():
    order = list(STATUSES)
    read = [c for c in CLAIMS + APART if c.get("sensitivity")]
    assert len(read) >= 10, "the tracking and robustness verdicts read the suite's thresholds"
    for c in read:
        sens = c["sensitivity"]
        statuses = [sens["at_defaults"], *(e["status"] for e in sens["ends"])]
        if c["status"] == "not_checkable":
            continue
        worst = max(statuses, key=order.index)
        if worst == "refuted" and any(s != "refuted" for s in statuses):
            worst = "not_reproduced"
        # the chain rule may lower it further, never raise it
        assert order.index(c["status"]) >= order.index(worst), c["id"]
        for e in sens["ends"]:
            assert e["choice"] in c["choices_used"], c["id"]


def test_the_suites_thresholds_are_choices_with_ranges():
    import paper_repro.checks.beyond
    import paper_repro.checks.simulation  # noqa: F401
    from lagproof.provenance import REGISTRY

    names = {n for n, v in REGISTRY.items() if v.kind == "choice"}
    for want in (
        "track-strict-limit",
        "track-qualitative-limit",
        "robust-residual-factor",
        "robust-failure-rate",
        "chatter-cutoff",
        "smooth-hf-share",
        "chatters-hf-share",
        "ex1-k3",
        "zoh-period",
        "ex1-horizon",
        "mc-horizon",
    ):
        assert want in names, want
    used = {n for c in CLAIMS + APART for n in c["choices_used"]}
    assert {"track-qualitative-limit", "robust-residual-factor", "ex1-k3"} <= used


def test_general_scopes_say_their_hypotheses():
    """A step decided 'for all sizes' names what that assumes (the diagonal gains above all)."""
    general = [c for c in CLAIMS if (c.get("scope") or {}).get("kind") == "general"]
    assert len(general) >= 20
    for c in general:
        hyp = c["scope"]["hypotheses"]
        assert hyp[0].startswith("all N >= 1"), c["id"]
        assert any(h.startswith("K1: diagonal, positive") for h in hyp), c["id"]
    # the theorem's wider class of gains is a claim of its own, not covered by "general"
    pd = next(c for c in CLAIMS if c["id"] == "thm1-pd-gains")
    assert pd["status"] == "not_reproduced"


def test_a_refutation_computed_on_a_corrected_form_does_not_refute_the_printed_sentence():
    """The provenance rule's second half: ``refuted`` from a corrected computation is
    ``not_reproduced`` unless a reading of the printed form is itself refuted."""
    from lagproof.provenance import record
    from paper_repro.ledger import Reading, apply_provenance_rule, claim_scope

    with claim_scope():
        record("eq9-rate-adaptation")
        only_corrected = Claim(id="a", paper_ref="x", statement="y", status="refuted")
    with claim_scope():
        record("eq9-rate-adaptation")
        printed_too = Claim(
            id="b",
            paper_ref="x",
            statement="y",
            status="refuted",
            readings=(Reading("printed form", 1.0, "refuted"), Reading("corrected", 2, "refuted")),
        )
    with claim_scope():
        plain = Claim(id="c", paper_ref="x", statement="y", status="refuted")
    out = {x.id: x for x in apply_provenance_rule([only_corrected, printed_too, plain])}
    assert out["a"].status == "not_reproduced" and "corrected form" in out["a"].reason
    assert out["b"].status == "refuted" and out["c"].status == "refuted"


def test_no_refuted_claim_rests_only_on_a_corrected_computation():
    """On the committed ledger: a refuted claim that used a correction refutes a printed
    reading too."""
    bad = [
        c["id"]
        for c in CLAIMS
        if c["status"] == "refuted"
        and c["corrections_used"]
        and not any(
            r["status"] == "refuted" and r["name"].lower().startswith(("printed", "as printed"))
            for r in c.get("readings") or []
        )
    ]
    assert not bad, bad
