"""The paper's outline is kept once (paper_repro/outline.toml) and every reader uses it."""

import pytest

from paper_repro import data, outline
from paper_repro.quotes import quote_table
from paper_repro.site import builder


def test_every_reader_takes_the_one_outline():
    keys = [p.key for p in outline.outline()]
    assert list(quote_table().sections) == keys
    assert quote_table().sections == outline.titles()
    site = [s.key for s in builder.SECTIONS]
    # the site adds its own groups (figures, choices, other) but keeps the paper's parts in order
    assert [k for k in site if k in keys] == keys
    assert set(site) - set(keys) == {"sect4-figs", "choices", "other"}
    assert set(data.SECTIONS) <= set(keys)
    assert {e.section for e in data.EXCERPTS.values()} <= set(data.SECTIONS)


def test_the_outline_keys_are_not_typed_elsewhere():
    # the keys of the outline occur in code only through outline.toml (quotes.toml and the
    # excerpts name them as data, the site builds its groups from outline())
    from pathlib import Path

    root = Path(outline.__file__).parent
    text = (root / "site" / "builder.py").read_text(encoding="utf-8")
    assert '"sect3.1"' not in text.split("_NUMBERED")[0]
    assert "[sections]" not in (root / "quotes.toml").read_text(encoding="utf-8").split("# ----")[1]


@pytest.mark.parametrize(
    ("data_", "match"),
    [
        ({}, "at least one"),
        ({"part": [{"key": "a", "title": "A"}, {"key": "a", "title": "B"}]}, "twice"),
        ({"part": [{"key": "A b", "title": "A"}]}, "slug"),
        ({"part": [{"key": "a", "title": ""}]}, "title"),
        ({"part": [{"key": "a", "title": "A", "starts": "x"}]}, "both"),
        ({"part": [{"key": "a", "title": "A", "cites": "("}]}, "regex"),
        ({"part": [{"key": "a", "title": "A", "pages": 3}]}, "unknown keys"),
        ({"parts": []}, "unknown top-level"),
    ],
)
def test_bad_outlines_are_refused_naming_the_part(data_, match):
    with pytest.raises(ValueError, match=match):
        outline.parse_outline(data_)
