"""paper_repro.site.tex: every TeX fragment of a quote is delimited for MathJax."""

import re

import pytest

from paper_repro.quotes import quote_table
from paper_repro.site.tex import tex_html, tex_segments


def _braces_balanced(tex: str) -> bool:
    depth = 0
    for i, ch in enumerate(tex):
        if ch in "{}" and i and tex[i - 1] == "\\":
            continue
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if depth < 0:
            return False
    return depth == 0


@pytest.mark.parametrize(
    ("text", "kinds"),
    [
        ("no math here", ["text"]),
        ("a $x^2$ b", ["text", "math", "text"]),
        (r"the first term of \dot{V}_1 will be dealt", ["text", "math", "text"]),
        (r"&= \xi^T(P \otimes I_n)z, \end{aligned} \tag{19}", ["math"]),
    ],
)
def test_segments(text, kinds):
    assert [k for k, _ in tex_segments(text)] == kinds


def test_a_cut_display_is_closed_again_with_its_tag():
    ((kind, tex),) = tex_segments(r"&= \xi^T z, \end{aligned} \tag{19}")
    assert kind == "math" and tex.startswith(r"\[\begin{aligned}") and tex.endswith(r"\tag{19}\]")
    assert tex.count(r"\begin{aligned}") == tex.count(r"\end{aligned}") == 1


def test_the_tail_of_a_text_argument_is_reopened():
    ((_, tex),) = tex_segments(
        r"arguments of } Y_i \text{ are bounded then } Y_i \text{ is bounded."
    )
    body = tex[2:-2]
    assert _braces_balanced(body) and body.startswith(r"\begin{aligned}\text{arguments")


def test_unpaired_left_right_are_closed_or_dropped():
    ((_, display),) = tex_segments(r"- M \left\{ a + b")
    assert display.count(r"\left") == display.count(r"\right")
    inline = [t for k, t in tex_segments(r"so the term \left\{ x will") if k == "math"]
    assert inline and r"\left" not in inline[0]


def test_html_escapes_prose_and_keeps_math_delimited():
    out = tex_html(r"the gain holds a < b when the velocity \dot{q}_0 is small & more")
    assert "&lt;" in out and r"\(\dot{q}_0\)" in out and "&amp;" in out


def test_every_quote_of_the_ledger_leaves_no_command_outside_math():
    table = quote_table()
    for cid, (_, quotes) in table.claims.items():
        for q in quotes:
            for kind, piece in tex_segments(q):
                if kind == "text":
                    assert not re.search(r"\\[A-Za-z]{2,}", piece), (cid, piece)
                else:
                    assert _braces_balanced(piece.strip("$")), (cid, piece)
