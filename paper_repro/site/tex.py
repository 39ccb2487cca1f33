r"""Text with LaTeX as HTML that MathJax typesets completely: every TeX fragment delimited.

The paper's text carries its formulas in three ways, and the ledger quotes all three:
delimited (``$…$``, ``$$…$$``), as fragments of a display cut out of their ``$$`` (a proof
line such as ``&= \xi^T(P \otimes I_n)z \\``, or the tail of ``\end{aligned} \tag{19}``), and
bare inside prose (``the first term of \dot{V}_1 will be dealt``).  MathJax typesets only
what is delimited, so :func:`tex_html` delimits the other two:

* a segment that is a formula (no run of prose words outside ``\text{…}``) becomes one
  display, ``\[\begin{aligned} … \end{aligned} \tag{…}\]``, with the environments, braces and
  ``\left``/``\right`` pairs the cut left open closed again;
* in prose, every run that holds a TeX command (``\dot{q}_0``, ``\text{sgn}(\eta)``) becomes
  inline math, with braces balanced and unpaired ``\left``/``\right`` dropped.

Only the HTML changes: the stored quotes stay verbatim (the verbatim check reads those).
The report site's browser test fails on any TeX command left visible on any page.
"""

from __future__ import annotations

import html
import re

__all__ = ["tex_html", "tex_segments"]

#: Delimited math, kept as it is (MathJax reads these delimiters).
_DELIMITED = re.compile(r"\$\$.+?\$\$|\$[^$]+\$|\\\(.+?\\\)|\\\[.+?\\\]", re.S)
#: A TeX command.
_COMMAND = re.compile(r"\\[A-Za-z]+")
#: A brace group, two levels deep.
_GROUP = r"\{(?:[^{}]|\{(?:[^{}]|\{[^{}]*\})*\})*\}"
#: A run of TeX inside prose: words, commands, groups, scripts and brackets with no space.
_RUN = re.compile(
    r"(?:[A-Za-z0-9()\[\]*'|.,+\-=<>]|\\[A-Za-z]+|\\[{}|,;!]|" + _GROUP + r"|[_^])+"
)
#: Prose: three words of two or more letters in a row (outside ``\text{…}``).
_PROSE = re.compile(r"(?<![\\A-Za-z])[A-Za-z]{2,}[,.;:]?\s+[A-Za-z]{2,}[,.;:]?\s+[A-Za-z]{2,}")
_TEXT_ARG = re.compile(r"\\(?:text|mathrm|operatorname|textrm|mbox)\s*" + _GROUP)
_TAG = re.compile(r"\\tag\s*\{[^{}]*\}")
_ENV = re.compile(r"\\(begin|end)\s*\{([A-Za-z*]+)\}")


def tex_segments(text: str) -> list[tuple[str, str]]:
    r"""Split ``text`` into ``("math", tex)`` / ``("text", prose)`` pieces (see module).

    Parameters
    ----------
    text : str

    Returns
    -------
    list of (str, str)
        ``"math"`` pieces carry their delimiters (``\(…\)`` inline, ``\[…\]`` display);
        joined, the pieces' sources are ``text`` up to the delimiters added.
    """
    out: list[tuple[str, str]] = []
    pos = 0
    for m in _DELIMITED.finditer(text):
        out += _undelimited(text[pos : m.start()])
        out.append(("math", m.group()))
        pos = m.end()
    out += _undelimited(text[pos:])
    return [p for p in out if p[1]]


def tex_html(text: str) -> str:
    """``text`` as HTML: prose escaped, every TeX fragment delimited for MathJax.

    Parameters
    ----------
    text : str
        Plain text that may carry LaTeX (a quote of the paper, a reason, a correction).

    Returns
    -------
    str
        HTML (safe to insert unescaped).
    """
    parts = []
    for kind, piece in tex_segments(str(text)):
        if kind == "math":
            parts.append(f'<span class="math">{html.escape(piece, quote=False)}</span>')
        else:
            parts.append(html.escape(piece, quote=False))
    return "".join(parts)


def _undelimited(seg: str) -> list[tuple[str, str]]:
    if not _COMMAND.search(seg) and "&" not in seg:
        return [("text", seg)]
    if _is_formula(seg):
        lead = seg[: len(seg) - len(seg.lstrip())]
        trail = seg[len(seg.rstrip()) :]
        return [("text", lead), ("math", _display(seg.strip())), ("text", trail)]
    out: list[tuple[str, str]] = []
    pos = 0
    for m in _RUN.finditer(seg):
        run = m.group()
        if not _COMMAND.search(run):
            continue
        # punctuation that ends a sentence stays prose
        core = run.rstrip(".,;:")
        out.append(("text", seg[pos : m.start()]))
        out.append(("math", r"\(" + _inline(core) + r"\)"))
        pos = m.start() + len(core)
    out.append(("text", seg[pos:]))
    return out


def _is_formula(seg: str) -> bool:
    """No prose outside ``\\text{…}``: the segment is (a piece of) a displayed formula."""
    bare = _TEXT_ARG.sub(" ", seg)
    bare = re.sub(r"^[^{]*\}", " ", bare)  # the tail of a \text{…} the cut opened
    return not _PROSE.search(bare)


def _balance_braces(tex: str) -> str:
    depth, opened_before = 0, 0
    for i, ch in enumerate(tex):
        if ch == "{" and (i == 0 or tex[i - 1] != "\\"):
            depth += 1
        elif ch == "}" and (i == 0 or tex[i - 1] != "\\"):
            if depth == 0:
                opened_before += 1
            else:
                depth -= 1
    # a leading unmatched '}' closes a \text{ the cut removed
    return r"\text{" * opened_before + tex + "}" * depth


def _balance_left_right(tex: str, drop: bool) -> str:
    lefts = len(re.findall(r"\\left(?![A-Za-z])", tex))
    rights = len(re.findall(r"\\right(?![A-Za-z])", tex))
    if lefts == rights:
        return tex
    if drop:  # inline: the delimiters stay, unsized
        return re.sub(r"\\(?:left|right)(?![A-Za-z])", "", tex)
    if lefts > rights:
        return tex + r"\right." * (lefts - rights)
    return r"\left." * (rights - lefts) + tex


def _inline(tex: str) -> str:
    tex = _balance_braces(tex)
    tex = _ENV.sub("", tex)
    return _balance_left_right(tex, drop=True)


def _display(tex: str) -> str:
    tags = _TAG.findall(tex)
    tex = _TAG.sub("", tex)
    # environments the cut left open or closed (aligned is re-added around the whole)
    stack: list[str] = []
    missing_begin: list[str] = []
    for m in _ENV.finditer(tex):
        kind, env = m.groups()
        if kind == "begin":
            stack.append(env)
        elif stack and stack[-1] == env:
            stack.pop()
        else:
            missing_begin.append(env)
    for env in ("aligned", "align", "align*"):
        if env in missing_begin:
            tex = re.sub(r"\\end\s*\{" + re.escape(env) + r"\}", "", tex, count=1)
            missing_begin.remove(env)
    tex = "".join(rf"\begin{{{e}}}" for e in reversed(missing_begin)) + tex
    tex = tex + "".join(rf"\end{{{e}}}" for e in reversed(stack))
    tex = _balance_left_right(_balance_braces(tex), drop=False)
    body = tex.strip()
    if "aligned" not in body:
        body = r"\begin{aligned}" + body + r"\end{aligned}"
    return r"\[" + body + " " + " ".join(tags[:1]) + r"\]"
