"""A second paper as data plus checks: the machinery runs on ``tests/fixtures/toypaper`` unchanged.

The toy paper is a folder holding its text (``toy.txt``), its description (``paper.toml``, read
by :func:`paper_repro.paper.load_paper`), its outline, quote table and sentence classes, and a
package of check modules (``toypaper_checks``) built like :mod:`paper_repro.checks`.  Nothing
of ``paper_repro`` names it: every test below runs the ordinary machinery inside
:func:`paper_repro.paper.using` and checks

* the quotes are verbatim in the toy text, the table's sections are the toy outline's;
* the sentence map tiles the toy text and gives every unit one class;
* the claims are collected from the toy checks package and the status rules applied (the
  chain rule lowers the claims resting on a corrected misprint, summaries take their weakest
  part);
* the Markdown ledger, ``claims.json`` and the site are built for the toy paper, and name
  nothing of this repository's paper;
* outside :func:`~paper_repro.paper.using` everything is this paper's again.
"""

from __future__ import annotations

import dataclasses
import json
import re
import sys
from pathlib import Path

import pytest

from paper_repro import outline
from paper_repro.ledger import (
    check_module_names,
    collect_claims,
    ledger_dict,
    ledger_markdown,
    load_ledger,
    write_ledger,
)
from paper_repro.paper import PAPER, Paper, current, load_paper, using
from paper_repro.quotes import missing_quotes, paper_text, quote_table
from paper_repro.sentences import NARRATIVE_CLASSES, pre_references, sentence_map

TOY_DIR = Path(__file__).resolve().parents[1] / "fixtures" / "toypaper"
CHECKS = "toypaper_checks"


@pytest.fixture
def toy(monkeypatch) -> Paper:
    """The toy paper, its checks package importable for the test (and forgotten after it)."""
    monkeypatch.syspath_prepend(str(TOY_DIR))
    yield load_paper(TOY_DIR)
    for name in [m for m in sys.modules if m == CHECKS or m.startswith(CHECKS + ".")]:
        del sys.modules[name]


@pytest.fixture
def toy_claims(toy):
    with using(toy):
        return collect_claims()


def test_the_toy_paper_is_data_plus_checks():
    # no machinery in the folder: text, TOML data and one package of check modules
    files = sorted(
        p.relative_to(TOY_DIR).as_posix()
        for p in TOY_DIR.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    )
    assert files == [
        "outline.toml",
        "paper.toml",
        "quotes.toml",
        "sentence_classes.toml",
        "toy.txt",
        f"{CHECKS}/__init__.py",
        f"{CHECKS}/_common.py",
        f"{CHECKS}/identity.py",
        f"{CHECKS}/instances.py",
    ]


def test_the_description_is_read_and_the_default_is_this_paper(toy):
    assert toy.name == "toy-odd-sums" and toy.checks == CHECKS
    assert toy.data_dir == TOY_DIR and toy.root == TOY_DIR
    assert toy.text_path() == TOY_DIR / "toy.txt" and toy.splits_path is None
    assert current() is PAPER
    with using(toy):
        assert current() is toy
        with using(PAPER):
            assert current() is PAPER
        assert current() is toy
    assert current() is PAPER
    with pytest.raises(TypeError, match="Paper"), using("toy"):  # type: ignore[arg-type]
        pass


def test_a_bad_description_is_refused(tmp_path):
    (tmp_path / "paper.toml").write_text('name = "x"\ntitle = "X"\ntext = "t.txt"\n')
    with pytest.raises(ValueError, match="missing keys"):
        load_paper(tmp_path)
    (tmp_path / "paper.toml").write_text(
        'name = "x"\ntitle = "X"\ntext = "t.txt"\nchecks = "c"\npages = 3\n'
    )
    with pytest.raises(ValueError, match="unknown keys"):
        load_paper(tmp_path)


def test_the_quotes_are_verbatim_in_the_toy_text(toy):
    text = paper_text(toy)
    assert text is not None and text.startswith("On the sum of the first odd numbers")
    table = quote_table(toy)
    assert (
        table.sections
        == outline.titles(toy)
        == {
            "abstract": "Abstract",
            "sect1": "1 Introduction",
            "sect2": "2 Results",
        }
    )
    quotes = {cid: q for cid, (_, q) in table.claims.items()}
    quotes |= {sid: e["quote"] for sid, e in table.summaries.items()}
    quotes |= {f"nc-{i}": n.quote for i, n in enumerate(table.not_checkable)}
    assert len(quotes) == 7
    assert missing_quotes(quotes, text) == []
    assert missing_quotes({"tampered": ("For $n = 10$ the sum equals $100$.",)}, text)
    # with using(), the default look-ups are the toy's; without, this paper's
    with using(toy):
        assert quote_table() is table and paper_text() == text
    assert quote_table() is not table and "toy-sum10" not in quote_table().claims


def test_the_sentence_map_partitions_the_toy_text(toy):
    with using(toy):
        smap = sentence_map()
    text = toy.read_text()
    pre = pre_references(text)
    assert smap.end == len(pre) < len(text)
    pos = 0
    for u in smap.units:  # the units tile the pre-References text, white space between
        assert pre[pos : u.sentence.start].strip() == ""
        assert pre[u.sentence.start : u.sentence.end] == u.sentence.text
        pos = u.sentence.end
    assert pre[pos:].strip() == ""
    c = smap.counts()
    assert c["total"] == len(smap.units) == 14
    assert c["judged"] + c["not_checkable"] + c["pending"] + sum(c["narrative"].values()) == 14
    assert (c["judged"], c["not_checkable"], c["pending"]) == (6, 1, 1)
    assert [k for k, _ in smap.sections] == ["abstract", "sect1", "sect2"]
    assert [u.sentence.section for u in smap.units] == ["abstract"] * 4 + ["sect1"] * 3 + [
        "sect2"
    ] * 7
    by_kind = {u.kind: u for u in smap.units}
    assert by_kind["not_checkable"].reason == "elegance has no measure"
    assert by_kind["pending"].test.startswith("compare 2 + 4")
    assert all(u.cls in NARRATIVE_CLASSES for u in smap.units if u.kind == "narrative")
    linked = {cid for u in smap.units for cid in u.claims}
    table = quote_table(toy)
    assert linked == set(table.claims) | set(table.summaries)


def test_the_toy_claims_are_collected_and_decided(toy, toy_claims):
    with using(toy):
        assert check_module_names() == ["identity", "instances"]
    status = {c.id: c.status for c in toy_claims}
    assert status == {
        # summaries first: the abstract comes first in the toy's outline
        "toy-abstract-identity": "reproduced_with_correction",
        "toy-abstract-instance": "refuted",
        "toy-induction-step": "reproduced_with_correction",
        # computed reproduced, lowered by the chain rule (rests on the corrected step)
        "toy-thm1-identity": "reproduced_with_correction",
        "toy-sum10": "refuted",
        "toy-squares-are-sums": "reproduced_with_correction",
    }
    assert list(status)[:2] == ["toy-abstract-identity", "toy-abstract-instance"]
    by_id = {c.id: c for c in toy_claims}
    assert "Chain rule: rests on toy-induction-step" in by_id["toy-thm1-identity"].notes
    assert by_id["toy-thm1-identity"].depends_on == ("toy-induction-step",)
    assert by_id["toy-sum10"].quote == ("For $n = 10$ the sum equals $101$.",)
    assert {c.section for c in toy_claims} == {"abstract", "sect2"}
    assert all(c.kind == "claim" and c.quote for c in toy_claims)


def test_the_toy_ledger_is_rendered_and_written(toy, toy_claims, tmp_path):
    with using(toy):
        md = ledger_markdown(toy_claims)
        d = ledger_dict(toy_claims)
    assert md.startswith("# Claims ledger")
    assert "6 claims of the paper:" in md and "| refuted | 2 |" in md
    for heading in ("## Abstract", "## 2 Results", "## Sentence map", "## Errata"):
        assert heading in md
    assert "- \u201cThe proof is elegant.\u201d \u2014 elegance has no measure" in md
    assert "## Decision margins" in md and "`toy-thm1-identity` | reproduced_with_correction" in md
    assert "every one of the paper's 14 sentences" in md.lower()
    # nothing of this repository's paper
    for word in ("sect4", "Lagrange", "Example 1", "Theorem 2"):
        assert word not in md
    assert d["sections"] == quote_table(toy).sections
    assert d["sentence_map"]["available"] is True and d["sentence_map"]["total"] == 14
    assert d["overlap_groups"] == {"available": True, "groups": [], "problems": []}
    assert [n["reason"] for n in d["not_checkable_sentences"]] == ["elegance has no measure"]

    written = dataclasses.replace(toy, root=tmp_path)  # the outputs go under tmp_path
    with using(written):
        j, m = write_ledger(toy_claims, written.outputs_dir)
        assert load_ledger() == json.loads(j.read_text(encoding="utf-8"))
    assert m.read_text(encoding="utf-8") == md
    assert j.parent == tmp_path / "figures"


def test_the_site_is_built_for_the_toy(toy, toy_claims, tmp_path):
    from paper_repro.site import SECTIONS, build_site, render_site, section_of

    paper = dataclasses.replace(toy, root=tmp_path)
    with using(paper):
        write_ledger(toy_claims, paper.outputs_dir)
        files = render_site()
        assert section_of({"id": "x", "paper_ref": "Sect. 2, Theorem 1"}).key == "sect2"
        assert section_of({"id": "x", "paper_ref": "?", "section": "1"}).key == "sect1"
        written = build_site(tmp_path / "site")
    assert "sect4-figs" in {s.key for s in SECTIONS}  # this paper's groups are unchanged
    assert {"index.html", "ledger.html", "paper.html", "errata.html"} <= set(files)
    assert not any(re.fullmatch(r"fig\d+\.html", name) for name in files)
    assert (tmp_path / "site" / "manifest.json") in written
    index = files["index.html"].decode("utf-8")
    assert "On the sum of the first odd numbers" in index and "Lagrange" not in index
    ledger = files["ledger.html"].decode("utf-8")
    assert 'id="section-sect2"' in ledger and 'id="section-abstract"' in ledger
    page = files["paper.html"].decode("utf-8")
    assert page.count('class="sent ') == 14
    assert 'href="ledger.html#claim-toy-sum10"' in page
    assert 'data-status="refuted"' in page


def test_the_toy_page_without_its_text_says_where_it_is_looked_for(toy, toy_claims, tmp_path):
    from paper_repro.site import render_site

    missing = dataclasses.replace(toy, root=tmp_path, text_file=str(tmp_path / "absent.txt"))
    with using(missing):
        write_ledger(toy_claims, missing.outputs_dir)
        page = render_site()["paper.html"].decode("utf-8")
    assert "not available" in page and "absent.txt" in page
    assert "LAGPROOF_PAPER_TEXT" not in page
