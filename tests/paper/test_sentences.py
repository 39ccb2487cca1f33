r"""The sentence map: every unit of the paper outside the references in exactly one class.

* the splitter's rules on small synthetic strings (abbreviations, math, headings, captions,
  display equations) and the tiling of any text (no paper needed);
* the classification's errors (unclassified unit, stale entry, unused or ambiguous entry) on
  synthetic tables;
* the real paper: the units tile the pre-References text, each has one class, the known
  unjudged sentences are pending — *skipped* (saying so) when the paper's text is missing;
* the annotated page: every unit exactly once, judged units linked to their claims.
"""

from __future__ import annotations

import html
import json
import re

import pytest

from paper_repro.quotes import NotCheckable, QuoteTable, normalise, paper_text
from paper_repro.sentences import (
    NARRATIVE_CLASSES,
    ClassEntry,
    Sentence,
    SentenceMapError,
    load_classes,
    pre_references,
    sentence_map,
    sentence_map_summary,
    split_units,
)
from paper_repro.site.annotated import render_annotated_paper

SECTIONS = {"abstract": "Abstract", "sect1": "1 Intro", "sect4": "4", "sect4.ex1": "Ex 1"}


def _texts(text: str) -> list[str]:
    return [text[s:e] for s, e in split_units(text)]


def _assert_tiles(text: str, spans: list[tuple[int, int]]) -> None:
    pos = 0
    rebuilt = []
    for s, e in spans:
        assert s >= pos, "units overlap or are out of order"
        gap = text[pos:s]
        assert gap.strip() == "", f"non-white gap {gap!r}"
        rebuilt += [gap, text[s:e]]
        pos = e
    assert text[pos:].strip() == ""
    rebuilt.append(text[pos:])
    assert "".join(rebuilt) == text


# --------------------------------------------------------------------------- splitter


@pytest.mark.parametrize(
    "abbr", ["Fig. 2", "Figs. 2", "Eq. (3)", "Eqs. (3)", "Sect. 4", "Ref. [2]", "No. 5"]
)
def test_no_split_after_abbreviations(abbr):
    text = f"As shown in {abbr} The next words. Then a second sentence."
    assert _texts(text) == [f"As shown in {abbr} The next words.", "Then a second sentence."]


@pytest.mark.parametrize("abbr", ["et al.", "i.e.", "e.g.", "vs.", "J."])
def test_no_split_after_latin_and_initials(abbr):
    text = f"Nuño {abbr} [17] Introduced it. Next one."
    assert _texts(text) == [f"Nuño {abbr} [17] Introduced it.", "Next one."]


def test_split_before_upper_bracket_backslash_dollar():
    text = "One. Two. (Three) four. [Five] six. \\hat{f} seven. $x$ eight."
    want = ["One.", "Two.", "(Three) four.", "[Five] six.", "\\hat{f} seven.", "$x$ eight."]
    assert _texts(text) == want


def test_no_split_before_lower_case_or_without_space():
    assert _texts("It is 1.5 m. and so on.x Then.") == ["It is 1.5 m. and so on.x Then."]


def test_no_split_inside_math():
    text = (
        "Let $a = 1. B = 2$ hold, also $$x. Y$$ and \\[p. Q\\] and "
        "\\begin{aligned} u. V \\end{aligned} here. End."
    )
    assert _texts(text) == [text[: -len(" End.")], "End."]


def test_inline_math_ending_with_a_full_stop_ends_the_sentence():
    assert _texts("We have $x = 1.$ q_1 is next.") == ["We have $x = 1.$", "q_1 is next."]


def test_headings_captions_and_displays_are_units():
    text = (
        "A Title Of The Paper\n\n Abstract In this paper we work. It works.\n\n"
        "1 Introduction\n\nText continues\n\nFig. 1 A caption. Two sentences\n\n"
        "over a page break. Then\n\n$$x = 1. Y$$\n\nwhere x is one.\n\n"
        "Theorem 1 A statement.\n\n3.1 A subsection\n"
    )
    assert _texts(text) == [
        "A Title Of The Paper",
        "Abstract",
        "In this paper we work.",
        "It works.",
        "1 Introduction",
        "Text continues",
        "Fig. 1 A caption. Two sentences",
        "over a page break.",
        "Then",
        "$$x = 1. Y$$",
        "where x is one.",
        "Theorem 1 A statement.",
        "3.1 A subsection",
    ]
    _assert_tiles(text, split_units(text))


@pytest.mark.parametrize(
    "text",
    [
        "",
        "   \n\n  ",
        "No end",
        "A. B. C.\n\n\n\nD e. F!  G? (H) $$ a $$",
        "Fig. 3 x\n\n \n \n\nFig. 4 y\n\n$x$. Z",
    ],
)
def test_units_tile_any_text(text):
    _assert_tiles(text, split_units(text))


def test_pre_references_stops_at_the_heading():
    assert pre_references("Body. More.\n\n References\n\n1. A ref.") == "Body. More.\n\n"
    assert pre_references("No references here.") == "No references here."


def test_sentence_validates_its_span():
    with pytest.raises(ValueError, match="text length"):
        Sentence(0, "abstract", 0, 3, "ab")
    with pytest.raises(ValueError, match="outer white space"):
        Sentence(0, "abstract", 0, 3, " ab")


# --------------------------------------------------------------------------- classification

PAPER = (
    "Title Of It\n\nAbstract We study it. The law tracks the leader.\n\n"
    "1 Intro\n\nSmith et al. [3] did a thing before us. The law is robust to noise. "
    "It cannot be measured at all.\n\n4 Examples\n\nExample 1 Consider the arm.\n\n"
    " References\n\n1. Smith, J.: A paper."
)


def _table(**kw) -> QuoteTable:
    base = {
        "sections": SECTIONS,
        "claims": {"c-track": ("abstract", ("The law tracks the leader.",))},
        "not_checkable": (NotCheckable("sect1", ("It cannot be measured",), "No measure."),),
        "summaries": {
            "s-robust": {
                "section": "sect1",
                "quote": ("The law is robust",),
                "statement": "x",
                "depends_on": ("c-track",),
            }
        },
    }
    base.update(kw)
    return QuoteTable(**base)


CLASSES = (
    ClassEntry("Title Of It", "title"),
    ClassEntry("Abstract", "heading"),
    ClassEntry("We study it.", "outline"),
    ClassEntry("1 Intro", "heading"),
    ClassEntry("Smith et al. [3] did a thing", "citation"),
    ClassEntry("4 Examples", "heading"),
    ClassEntry("Example 1 Consider the arm.", "pending", test="simulate the arm"),
)


def test_synthetic_map_classes_counts_and_sections():
    smap = sentence_map(_table(), PAPER, CLASSES)
    got = [(u.sentence.section, u.kind, u.cls, u.claims) for u in smap.units]
    assert got == [
        ("abstract", "narrative", "title", ()),
        ("abstract", "narrative", "heading", ()),
        ("abstract", "narrative", "outline", ()),
        ("abstract", "judged", "judged", ("c-track",)),
        ("sect1", "narrative", "heading", ()),
        ("sect1", "narrative", "citation", ()),
        ("sect1", "judged", "judged", ("s-robust",)),
        ("sect1", "not_checkable", "not_checkable", ()),
        ("sect4", "narrative", "heading", ()),
        ("sect4.ex1", "pending", "pending", ()),
    ]
    assert smap.units[7].reason == "No measure."
    assert smap.units[9].test == "simulate the arm"
    counts = smap.counts()
    assert counts["total"] == 10 and counts["judged"] == 2 and counts["pending"] == 1
    assert counts["not_checkable"] == 1 and sum(counts["narrative"].values()) == 6
    assert list(counts["narrative"]) == list(NARRATIVE_CLASSES)
    d = smap.to_dict()
    assert json.loads(json.dumps(d)) == d == sentence_map(_table(), PAPER, CLASSES).to_dict()


def test_a_unit_without_class_is_named_with_the_fix():
    with pytest.raises(SentenceMapError) as exc:
        sentence_map(_table(), PAPER, CLASSES[:-1])
    msg = str(exc.value)
    assert "[sect4.ex1] 'Example 1 Consider the arm.' has no class" in msg
    assert "sentence_classes.toml" in msg and "pending" in msg


def test_a_stale_entry_is_an_error():
    stale = (*CLASSES, ClassEntry("The law tracks the leader.", "motivation"))
    with pytest.raises(SentenceMapError, match=r"is judged .* remove the stale entry"):
        sentence_map(_table(), PAPER, stale)
    stale = (*CLASSES, ClassEntry("It cannot be measured at all.", "motivation"))
    with pytest.raises(SentenceMapError, match=r"is not_checkable .* remove the stale entry"):
        sentence_map(_table(), PAPER, stale)


def test_an_unused_or_ambiguous_entry_is_an_error():
    unused = (*CLASSES, ClassEntry("A sentence that is not in the paper", "motivation"))
    with pytest.raises(SentenceMapError, match="matches no unit: fix the prefix"):
        sentence_map(_table(), PAPER, unused)
    short = (*CLASSES, ClassEntry("Smith", "citation"))
    with pytest.raises(SentenceMapError, match="'Smith' matches no unit"):
        sentence_map(_table(), PAPER, short)  # a short prefix must be the whole unit
    twice = (*CLASSES, ClassEntry("Smith et al. [3] did a thing before us.", "citation"))
    with pytest.raises(SentenceMapError, match="listed twice"):
        sentence_map(_table(), PAPER, twice)


def test_class_entries_are_validated():
    with pytest.raises(ValueError, match="neither 'pending' nor"):
        ClassEntry("x" * 30, "opinion")
    with pytest.raises(ValueError, match="needs `test`"):
        ClassEntry("x" * 30, "pending")
    with pytest.raises(ValueError, match="only for pending"):
        ClassEntry("x" * 30, "citation", test="t")


def test_a_quote_found_in_its_own_section_is_not_also_matched_elsewhere():
    text = "Abstract It can effi-\n\nciently remove it.\n\n1 Intro\n\nWe efficiently remove it."
    table = _table(
        claims={"c": ("abstract", ("ciently remove it.",))}, not_checkable=(), summaries={}
    )
    classes = (ClassEntry("Abstract", "heading"), ClassEntry("1 Intro", "heading"))
    with pytest.raises(SentenceMapError, match=r"'We efficiently remove it\.' has no class"):
        sentence_map(table, text, classes)


# --------------------------------------------------------------------------- the paper


@pytest.fixture(scope="module")
def paper() -> str:
    text = paper_text()
    if text is None:
        pytest.skip(
            "the paper's text is not available: set LAGPROOF_PAPER_TEXT or place it at "
            "../shared/paper/ (the sentence map of the paper is then not checked)"
        )
    return text


@pytest.fixture(scope="module")
def smap(paper):
    return sentence_map(text=paper)


def test_the_units_tile_the_pre_references_text(paper, smap):
    pre = pre_references(paper)
    assert smap.end == len(pre) < len(paper) and "References" in paper[len(pre) :][:40]
    spans = [(u.sentence.start, u.sentence.end) for u in smap.units]
    _assert_tiles(pre, spans)
    assert all(pre[s:e] == u.sentence.text for (s, e), u in zip(spans, smap.units, strict=True))


def test_every_unit_has_exactly_one_class(smap):
    c = smap.counts()
    assert (
        c["judged"] + c["not_checkable"] + c["pending"] + sum(c["narrative"].values())
        == (c["total"])
    )
    assert c["total"] == len(smap.units) > 150
    for u in smap.units:
        assert (u.kind == "narrative") == (u.cls in NARRATIVE_CLASSES)
        assert (u.kind == "judged") == bool(u.claims)


def test_sections_follow_the_headings(smap):
    first = {}
    for u in smap.units:
        first.setdefault(u.sentence.section, normalise(u.sentence.text))
    assert list(first) == [
        "abstract",
        "sect1",
        "sect2",
        "sect3",
        "sect3.1",
        "sect3.2",
        "sect4",
        "sect4.ex1",
        "sect4.ex2",
        "sect5",
    ]
    assert first["sect3.1"].startswith("3.1 Adaptive tracking control algorithm")
    assert first["sect4.ex2"].startswith("Example 2 Consider")


def _unit(smap, start: str):
    hits = [u for u in smap.units if normalise(u.sentence.text).startswith(start)]
    assert len(hits) == 1, (start, len(hits))
    return hits[0]


@pytest.mark.parametrize(
    ("start", "section"),
    [
        ("The condition $\\Phi > 0$ is only sufficient but not necessary.", "sect3.1"),
        ("What’s more, a more effective and robust backstepping", "sect3.1"),
        ("Two distributed tracking control algorithms are designed", "abstract"),
        ("In addition, the benefits of the proposed algorithms", "sect1"),
        ("The comparison of smooth curve", "sect4.ex1"),
        ("$x^2 \\text{sgn}(x)$ and non-smooth curve", "sect4.ex1"),
    ],
)
def test_known_unjudged_checkable_sentences_are_pending(smap, start, section):
    u = _unit(smap, start)
    assert u.kind == "pending" and u.sentence.section == section and u.test


def test_fhat_estimate_sentence_is_judged_or_pending(smap):
    # "\hat{f}_i is the estimate of f_i^*" ends the unit that eq3-gains-positive-diagonal-ex1
    # quotes, so it is judged (never narrative).
    u = _unit(smap, "where K_{1i} , K_{2i} , K_{3i}")
    assert "\\hat{f}_i is the estimate of f_i^*" in u.sentence.text
    assert u.kind in ("judged", "pending")


def test_judged_units_link_existing_claims_and_summaries(smap):
    from paper_repro.quotes import quote_table

    table = quote_table()
    known = set(table.claims) | set(table.summaries)
    linked = {cid for u in smap.units for cid in u.claims}
    assert linked <= known
    # every quote of the table lands on some unit
    assert linked == known


def test_the_classes_file_has_no_stale_entry(smap):
    # sentence_map raises on any stale/unused entry; the file is read once more here so a
    # broken file fails with its own message
    assert len(load_classes()) == sum(u.kind in ("narrative", "pending") for u in smap.units)


def test_the_summary_for_the_ledger(smap):
    s = sentence_map_summary()
    assert s["available"] is True
    assert {k: s[k] for k in smap.counts()} == smap.counts()
    assert len(s["pending_sentences"]) == s["pending"]
    assert all(p["test"] and p["section"] for p in s["pending_sentences"])


def test_the_summary_without_the_paper(monkeypatch):
    import paper_repro.sentences as sentences

    monkeypatch.setattr(sentences, "paper_text", lambda: None)
    s = sentences.sentence_map_summary()
    assert s["available"] is False and "LAGPROOF_PAPER_TEXT" in s["reason"]


# --------------------------------------------------------------------------- annotated page

LEDGER = {
    "claims": [
        {"id": "c-track", "status": "reproduced_with_correction"},
        {"id": "s-robust", "status": "refuted"},
    ]
}


def _spans(body: str) -> list[dict[str, str]]:
    return [
        dict(re.findall(r'([\w-]+)="([^"]*)"', m.group(1)))
        for m in re.finditer(r"<span ([^>]*class=\"sent [^>]*)>", body)
    ]


def test_the_page_has_every_unit_once_and_links_judged_ones():
    smap = sentence_map(_table(), PAPER, CLASSES)
    body = render_annotated_paper(smap, LEDGER)
    spans = _spans(body)
    assert [int(s["data-index"]) for s in spans] == list(range(len(smap.units)))
    for u in smap.units:
        assert body.count(html.escape(u.sentence.text, quote=False)) >= 1
    track = spans[3]
    assert "judged" in track["class"] and track["data-status"] == "reproduced_with_correction"
    assert 'href="ledger.html#claim-c-track"' in body
    assert 'href="ledger.html#claim-s-robust"' in body
    assert "No measure." in body and "simulate the arm" in body
    assert "Total" in body and ">10<" in body


def test_the_worst_status_is_shown():
    table = _table(
        claims={
            "c-track": ("abstract", ("The law tracks the leader.",)),
            "c-two": ("abstract", ("tracks the leader.",)),
        }
    )
    smap = sentence_map(table, PAPER, CLASSES)
    ledger = {"claims": [*LEDGER["claims"], {"id": "c-two", "status": "not_reproduced"}]}
    spans = _spans(render_annotated_paper(smap, ledger))
    assert spans[3]["data-status"] == "not_reproduced"


def test_the_real_page_has_every_unit_once(smap):
    ledger = json.loads(
        (__import__("paper_repro").ROOT / "figures" / "claims.json").read_text(encoding="utf-8")
    )
    body = render_annotated_paper(smap, ledger)
    spans = _spans(body)
    assert [int(s["data-index"]) for s in spans] == list(range(len(smap.units)))
    for u, s in zip(smap.units, spans, strict=True):
        assert u.kind in s["class"].split()
        for cid in u.claims:
            assert f'href="ledger.html#claim-{cid}"' in body
    assert body == render_annotated_paper(smap, ledger)


# --------------------------------------------------------------------------- the site page


@pytest.mark.slow  # two whole site builds (about 2 s here)
def test_the_site_has_the_paper_page_and_builds_without_the_text(tmp_path, monkeypatch):
    from paper_repro.site.builder import generated_pages, render_site
    from tests.paper._site_data import make_repo

    root = make_repo(tmp_path / "repo")
    assert "paper.html" in generated_pages(root)
    monkeypatch.setenv("LAGPROOF_PAPER_TEXT", str(tmp_path / "no-such-paper.txt"))
    files = render_site(root)
    page = files["paper.html"].decode("utf-8")
    assert "not available" in page and "LAGPROOF_PAPER_TEXT" in page
    assert 'href="paper.html"' in files["index.html"].decode("utf-8")  # in the navigation
    assert render_site(root)["paper.html"] == files["paper.html"]


def test_the_site_page_renders_the_map_deterministically(paper, tmp_path):
    from paper_repro.site.builder import _paper_body

    ledger = {"claims": [{"id": "sect5-track", "status": "reproduced"}]}
    body = _paper_body(ledger)
    assert body == _paper_body(ledger)
    assert body.count('class="sent ') == len(sentence_map(text=paper).units)
    assert 'href="ledger.html#claim-sect5-track"' in body
