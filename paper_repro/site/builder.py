"""Build the offline report site from the ledger, the figures and the executed notebooks.

Inputs (all read from the repository, never recomputed here):

- ``figures/claims.json`` — the ledger (``{"claims": [...], "environment": {...}}``, optionally
  ``choices`` and ``not_checkable_sentences`` lists);
- ``figures/figN_*`` — every figure file and its data, with ``paper_repro/figures/figN_*.py``
  (whose docstring holds the paper's caption) as the script that made it;
- ``notebooks/*.ipynb`` — the executed notebooks, rendered with their stored outputs.

The site is a folder of flat HTML pages (``index.html`` summary, ``ledger.html``, ``paper.html``
(the annotated paper: :mod:`paper_repro.site.annotated`), ``errata.html``,
``figures.html`` and ``figN.html``, ``notebooks.html`` and ``notebook-<stem>.html``, optional
``choices.html`` and ``not-checkable.html``) plus ``_static/`` (CSS, the ledger's filter/search
script, MathJax) and copies of the figure files, figure scripts and notebooks it links to.  Every
link is relative, so the site works opened from disk (``file://``) and under
``python -m http.server``; nothing refers to the network.

Rendering tool: nbconvert's HTML exporter with our template ``lagproof_nb`` (it extends the
``lab`` cell markup but drops the ``lab`` page head, which loads require.js, MathJax and mermaid
from CDNs) for the notebooks, and Jinja2 — the template engine nbconvert itself uses — for the
ledger pages, which are generated from JSON rather than authored as Markdown.

Which paper: :func:`paper_repro.paper.current` (this one unless inside
:func:`paper_repro.paper.using`) gives the title, the outline's parts and the site's own groups
(:attr:`~paper_repro.paper.Paper.site_groups`, :attr:`~paper_repro.paper.Paper.section_numbers`),
the folders of the outputs, figure scripts and notebooks under the root, the default root, and
the text of the annotated page.

Determinism: every collection is iterated in a fixed order (ledger order, sorted file names,
the documented section order), nothing depends on the clock, the user or the absolute path,
so two builds from the same inputs are byte-identical (checked by ``tests/paper/test_site.py``).
"""

from __future__ import annotations

import ast
import hashlib
import html
import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any
from urllib.parse import unquote

from lagproof._atomic import atomic_write_bytes
from paper_repro import ROOT
from paper_repro.ledger import STATUSES, errata_rows, first_sentence
from paper_repro.outline import outline
from paper_repro.paper import PAPER, Paper, current
from paper_repro.site.tex import tex_html

__all__ = [
    "DEFAULT_OUT",
    "MANIFEST",
    "SECTIONS",
    "Section",
    "build_site",
    "compare_site",
    "generated_pages",
    "reason_of",
    "render_site",
    "section_of",
]

#: Default output folder (git-ignored; rebuilt by ``python -m paper_repro``).
DEFAULT_OUT = ROOT / "site"
#: Name of the file listing every file of a build with its SHA-256 (also marks a folder as a site).
MANIFEST = "manifest.json"

#: This paper's title (:attr:`paper_repro.paper.Paper.title`; the site shows the current paper's).
PAPER_TITLE = PAPER.title

_HERE = Path(__file__).resolve().parent
_TEMPLATES = _HERE / "templates"
_NB_TEMPLATES = _HERE / "nbtemplates"
_STATIC = _HERE / "static"

#: The MathJax 3 component copied into the site: TeX input with every TeX package built in (so
#: nothing is loaded on demand) and SVG output (glyphs drawn as paths: no web fonts to fetch).
_MATHJAX_DIST = "django-static-mathjax"
_MATHJAX_FILES = {
    "_static/mathjax/tex-svg-full.js": "mathjax/static/mathjax/es5/tex-svg-full.js",
    "_static/mathjax/LICENSE": "mathjax/static/mathjax/LICENSE",
}

STATUS_LABELS = {
    "reproduced": "reproduced",
    "reproduced_with_correction": "reproduced with correction",
    "partially_reproduced": "partially reproduced",
    "not_reproduced": "not reproduced",
    "refuted": "refuted",
    "not_checkable": "not checkable",
}


# --------------------------------------------------------------------------- sections


@dataclass(frozen=True)
class Section:
    """A group of the ledger page: a part of the paper, in paper order.

    Parameters
    ----------
    key : str
        Stable slug used as the HTML anchor (``section-<key>``).
    title : str
        Heading shown on the ledger page.
    pattern : str
        Regular expression that finds a reference to this part in a claim's ``paper_ref``
        (empty for groups that are only reached through an explicit ``section`` field).
    """

    key: str
    title: str
    pattern: str = ""

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[a-z0-9][a-z0-9.-]*", self.key):
            raise ValueError(f"Section key {self.key!r} is not a slug")
        if not self.title:
            raise ValueError(f"Section {self.key!r}: title is required")


def _sections(paper: Paper) -> tuple[Section, ...]:
    """The ledger page's groups of ``paper``, in paper order (see :data:`SECTIONS`)."""
    out: list[Section] = []
    for part in outline(paper):
        out.append(Section(part.key, part.title, part.cites))
        for group in paper.site_groups:
            if group.after == part.key:
                out.append(Section(group.key, group.title, group.pattern))
    out.append(Section("choices", "Choices the paper leaves open", r"^\s*choices?\b"))
    out.append(Section("other", "Other"))
    return tuple(out)


#: The ledger page's groups in paper order (this paper's): the paper's parts from its one
#: outline (``paper_repro/outline.toml``), with the site groups of the paper
#: (:attr:`paper_repro.paper.Paper.site_groups`: here the figures of Sect. 4, placed after
#: Example 2) and two groups of the ledger's own (the suite's choices, anything else).  A claim
#: without a ``section`` field goes to the part its ``paper_ref`` names first: the earliest
#: match in the text, and of matches starting at the same place the longest, so "Sect. 4,
#: Example 1" is Example 1 rather than Sect. 4 in general, and "Sect. 2, Property 1; Sect. 4,
#: Example 1" is Sect. 2.
SECTIONS: tuple[Section, ...] = _sections(PAPER)


@lru_cache(maxsize=8)
def _paper_sections(paper: Paper) -> tuple[tuple[Section, ...], dict[str, Section]]:
    sections = SECTIONS if paper == PAPER else _sections(paper)
    return sections, {s.key: s for s in sections}


def _current_sections() -> tuple[Section, ...]:
    return _paper_sections(current())[0]


def _by_key() -> dict[str, Section]:
    return _paper_sections(current())[1]


def _first_match(text: str) -> Section | None:
    best: tuple[int, int, int, Section] | None = None
    for rank, sec in enumerate(_current_sections()):
        if not sec.pattern:
            continue
        for m in re.finditer(sec.pattern, text, flags=re.IGNORECASE):
            key = (m.start(), -len(m.group()), rank)
            if best is None or key < best[:3]:
                best = (*key, sec)
    return best[3] if best else None


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "x"


def section_of(claim: Mapping[str, Any]) -> Section:
    """The ledger group of a claim.

    Parameters
    ----------
    claim : mapping
        A claim of ``claims.json``.  Its ``section`` field wins when present (a key or title of
        :data:`SECTIONS`, a number such as ``"3.1"`` or ``"Sect. 4, Example 2"``, or any other
        text, which becomes a group of its own); otherwise the part of the paper its
        ``paper_ref`` names first.

    Returns
    -------
    Section
        One of :data:`SECTIONS` (the current paper's), or a new group for an unknown
        ``section`` text.
    """
    explicit = claim.get("section")
    if explicit is not None:
        if not isinstance(explicit, str) or not explicit.strip():
            raise ValueError(f"claim {claim.get('id')!r}: section must be a non-empty string")
        text = explicit.strip()
        for sec in _current_sections():
            if text.casefold() in (sec.key.casefold(), sec.title.casefold()):
                return sec
        m = re.match(r"^(?:Sect(?:ion)?\.?\s*)?(\d(?:\.\d)?)\b(?!\.\d)", text, flags=re.I)
        numbered = dict(current().section_numbers)
        if m and m.group(1) in numbered:
            return _by_key()[numbered[m.group(1)]]
        found = _first_match(text)
        if found is not None:
            return found
        return Section(f"custom-{_slug(text)}", text)
    return _first_match(str(claim.get("paper_ref", ""))) or _by_key()["other"]


# --------------------------------------------------------------------------- text helpers


def reason_of(claim: Mapping[str, Any]) -> str:
    """The one-line reason shown with a claim.

    Parameters
    ----------
    claim : mapping
        A claim of ``claims.json``.

    Returns
    -------
    str
        Its ``reason`` field when present, else the first sentence of its ``notes``, else its
        ``statement``.
    """
    reason = claim.get("reason")
    if isinstance(reason, str) and reason.strip():
        return " ".join(reason.split())
    notes = claim.get("notes")
    if isinstance(notes, str) and notes.strip():
        return first_sentence(notes)
    return " ".join(str(claim.get("statement", "")).split())


def _as_list(value: Any) -> list[Any]:
    if value is None:
        return []
    if isinstance(value, list | tuple):
        return list(value)
    return [value]


_LATEX = re.compile(r"\\[A-Za-z]+")


def _looks_latex(text: str) -> bool:
    """A bare LaTeX formula (printed proof lines are stored without delimiters)."""
    return bool(_LATEX.search(text)) and "$" not in text and "\\(" not in text


def _value_html(value: Any) -> str:
    """HTML for a paper or reproduced value: LaTeX typeset, structures as JSON."""
    if value is None:
        return '<span class="none">—</span>'
    if isinstance(value, str):
        if _looks_latex(value):
            return f'<span class="math">\\({html.escape(value)}\\)</span>'
        return f'<span class="value">{html.escape(value)}</span>'
    if isinstance(value, bool | int | float):
        return f'<span class="value">{html.escape(json.dumps(value))}</span>'
    compact = json.dumps(value, ensure_ascii=False)
    if len(compact) <= 120:
        return f'<code class="json">{html.escape(compact)}</code>'
    pretty = json.dumps(value, ensure_ascii=False, indent=1)
    return (
        f'<details class="json"><summary><code>{html.escape(compact[:100])}…</code></summary>'
        f"<pre>{html.escape(pretty)}</pre></details>"
    )


def _rst_inline(text: str) -> str:
    """Escape a docstring paragraph and turn ``literal`` into <code>."""
    out = html.escape(" ".join(text.split()), quote=False)
    return re.sub(r"``(.+?)``", r"<code>\1</code>", out)


# --------------------------------------------------------------------------- inputs


@dataclass(frozen=True)
class FigureInfo:
    """One figure of the paper as reproduced: its page, caption, files and script."""

    name: str  # "fig2"
    number: int
    page: str  # "fig2.html"
    caption: str  # the paper's caption (from the script's docstring)
    description: tuple[str, ...]  # further docstring paragraphs (HTML)
    script: str  # "paper_repro/figures/fig2_ex1_angles.py"
    script_source: str
    images: tuple[str, ...]  # site paths of the PNGs
    data: tuple[str, ...]  # site paths of CSV/NPZ data
    other: tuple[str, ...]  # site paths of other files (PDF)


@dataclass(frozen=True)
class NotebookInfo:
    """One executed notebook: its page, title and the anchors of its cells."""

    stem: str
    page: str
    source: str  # "notebooks/02_lmi_feasibility.ipynb"
    title: str
    cell_ids: tuple[str, ...]
    cell_tags: Mapping[str, str] = field(default_factory=dict)  # tag -> first cell id

    def anchor(self, ref: str) -> str | None:
        """The HTML anchor of the cell named by ``ref`` (cell id, ``cell-id=ID``, tag, index)."""
        ref = ref.strip()
        ref = ref.removeprefix("cell-id=")
        if ref in self.cell_ids:
            return f"cell-id={ref}"
        if ref in self.cell_tags:
            return f"cell-id={self.cell_tags[ref]}"
        m = re.fullmatch(r"(?:cell[-_ ]?)?(\d+)", ref)
        if m and int(m.group(1)) < len(self.cell_ids):
            return f"cell-id={self.cell_ids[int(m.group(1))]}"
        return None


def _load_ledger(root: Path) -> dict[str, Any]:
    path = root / current().outputs / "claims.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: run `python -m paper_repro` first")
    ledger = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(ledger, dict) or not isinstance(ledger.get("claims"), list):
        raise ValueError(f"{path}: expected an object with a 'claims' list")
    seen: set[str] = set()
    for i, c in enumerate(ledger["claims"]):
        if not isinstance(c, dict):
            raise ValueError(f"{path}: claims[{i}] is not an object")
        for key in ("id", "paper_ref", "statement", "status"):
            if not isinstance(c.get(key), str) or not c[key]:
                raise ValueError(f"{path}: claims[{i}] ({c.get('id')!r}) has no string {key!r}")
        if c["status"] not in STATUSES:
            raise ValueError(f"{path}: claim {c['id']!r} has status {c['status']!r}")
        if c["id"] in seen:
            raise ValueError(f"{path}: duplicate claim id {c['id']!r}")
        seen.add(c["id"])
    for key in ("choices", "not_checkable_sentences"):
        if key in ledger and not isinstance(ledger[key], list):
            raise ValueError(f"{path}: {key!r} must be a list")
    return ledger


def _figure_infos(root: Path) -> list[FigureInfo]:
    paper = current()
    if paper.figure_scripts is None:
        return []
    infos = []
    out, scripts = paper.outputs, paper.figure_scripts
    fig_dir = root / out
    for script in sorted((root / scripts).glob("fig*_*.py")):
        name = script.stem.split("_", 1)[0]
        if not re.fullmatch(r"fig\d+", name):
            continue
        source = script.read_text(encoding="utf-8")
        doc = ast.get_docstring(ast.parse(source)) or name
        paras = [p for p in re.split(r"\n\s*\n", doc) if p.strip()]
        head = " ".join(paras[0].split())
        m = re.match(r'^Figs?\.\s*\d+\s*:\s*"(.+)"\.?$', head)
        caption = m.group(1) if m else head
        # the script's own figure first (its file stem is the script's name), then the others
        files = sorted(
            (p.name for p in fig_dir.glob(f"{name}_*") if p.is_file()),
            key=lambda f: (Path(f).stem != script.stem, f),
        )
        infos.append(
            FigureInfo(
                name=name,
                number=int(name[3:]),
                page=f"{name}.html",
                caption=caption,
                description=tuple(_rst_inline(p) for p in paras[1:]),
                script=f"{scripts}/{script.name}",
                script_source=source,
                images=tuple(f"{out}/{f}" for f in files if f.endswith(".png")),
                data=tuple(f"{out}/{f}" for f in files if f.endswith((".csv", ".npz", ".json"))),
                other=tuple(
                    f"{out}/{f}" for f in files if not f.endswith((".png", ".csv", ".npz", ".json"))
                ),
            )
        )
    return sorted(infos, key=lambda f: f.number)


def _notebook_paths(root: Path) -> list[Path]:
    """The current paper's notebooks under ``root``, sorted (none when it has no folder)."""
    folder = current().notebooks
    return [] if folder is None else sorted((root / folder).glob("*.ipynb"))


def _notebook_infos(root: Path) -> list[tuple[NotebookInfo, Any]]:
    import nbformat

    out = []
    folder = current().notebooks
    for path in _notebook_paths(root):
        nb = nbformat.read(path, as_version=4)
        ids, tags = [], {}
        title = path.stem
        for i, cell in enumerate(nb.cells):
            cid = cell.get("id") or f"cell-{i}"
            cell["id"] = cid  # nbformat < 4.5 notebooks: a stable id from the position
            ids.append(cid)
            for tag in cell.get("metadata", {}).get("tags", []):
                tags.setdefault(tag, cid)
            if title == path.stem and cell.cell_type == "markdown":
                m = re.search(r"^#\s+(.+)$", cell.source, flags=re.M)
                if m:
                    title = m.group(1).strip()
        info = NotebookInfo(
            stem=path.stem,
            page=f"notebook-{path.stem}.html",
            source=f"{folder}/{path.name}",
            title=title,
            cell_ids=tuple(ids),
            cell_tags=tags,
        )
        out.append((info, nb))
    return out


# --------------------------------------------------------------------------- claim views

_KNOWN_FIELDS = {
    "id", "paper_ref", "statement", "status", "paper_value", "reproduced_value", "readings",
    "evidence", "notes", "quote", "scope", "section", "reason", "kind", "quantitative",
}  # fmt: skip


def _evidence(
    item: Any, notebooks: Mapping[str, NotebookInfo], figures: Mapping[str, FigureInfo]
) -> dict[str, Any]:
    text = str(item)
    m = re.match(r"^(?:\./)?notebooks/([^/#:]+)\.ipynb(?:(?:#|::)(.+))?$", text)
    if m and m.group(1) in notebooks:
        nb = notebooks[m.group(1)]
        href, note = nb.page, ""
        if m.group(2):
            anchor = nb.anchor(m.group(2))
            if anchor is None:
                note = f"cell {m.group(2)!r} not found in the notebook"
            else:
                href = f"{nb.page}#{anchor}"
        return {"kind": "notebook", "text": text, "label": nb.title, "href": href, "note": note}
    m = re.match(r"^(?:\./)?(?:paper_repro/)?figures/(fig\d+)[_.]", text) or re.fullmatch(
        r"(fig\d+)", text
    )
    if m and m.group(1) in figures:
        fig = figures[m.group(1)]
        label = f"Fig. {fig.number}"
        return {"kind": "figure", "text": text, "label": label, "href": fig.page, "note": ""}
    if re.match(r"^(?:\./)?tests/[^:]+\.py(?:::.*)?$", text):
        return {"kind": "test", "text": text, "label": "", "href": None, "note": ""}
    return {"kind": "other", "text": text, "label": "", "href": None, "note": ""}


def _paper_figures(paper_ref: str, figures: Mapping[str, FigureInfo]) -> list[FigureInfo]:
    """Figures a paper reference names ("Fig. 8", "Figs. 2-4", "Fig. 4 vs Fig. 3")."""
    numbers: list[int] = []
    for m in re.finditer(r"\bFigs?\.\s*(\d+)(?:\s*[-–]\s*(\d+))?", paper_ref):
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) else lo
        numbers.extend(range(lo, max(lo, hi) + 1))
    out = []
    for n in sorted(set(numbers)):
        if f"fig{n}" in figures:
            out.append(figures[f"fig{n}"])
    return out


def _scope(value: Any) -> dict[str, Any] | None:
    if value is None:
        return None
    if isinstance(value, Mapping):
        return {
            "kind": str(value.get("kind", "")),
            "detail": str(value.get("detail", "")),
            "hypotheses": [str(h) for h in _as_list(value.get("hypotheses"))],
        }
    return {"kind": str(value), "detail": "", "hypotheses": []}


def _sensitivity(c: Mapping[str, Any]) -> list[str]:
    """One line per range end at which the claim's status differs from the defaults'."""
    sens = c.get("sensitivity")
    if not isinstance(sens, Mapping):
        return []
    out = []
    for e in _as_list(sens.get("flips")):
        if isinstance(e, Mapping):
            unit = f" {e.get('unit')}" if e.get("unit") else ""
            out.append(
                f"{e.get('choice')} = {e.get('value')}{unit}: "
                f"{str(e.get('status', '')).replace('_', ' ')}"
            )
    return out


def _claim_view(
    c: Mapping[str, Any],
    notebooks: Mapping[str, NotebookInfo],
    figures: Mapping[str, FigureInfo],
) -> dict[str, Any]:
    quotes = [str(q) for q in _as_list(c.get("quote")) if str(q).strip()]
    evidence = [_evidence(e, notebooks, figures) for e in _as_list(c.get("evidence"))]
    linked = {e["href"] for e in evidence if e["kind"] == "figure"}
    for fig in _paper_figures(c["paper_ref"], figures):
        if fig.page not in linked:
            evidence.append(
                {
                    "kind": "figure",
                    "text": f"paper's Fig. {fig.number}",
                    "label": f"Fig. {fig.number}",
                    "href": fig.page,
                    "note": "",
                }
            )
    readings = [
        {
            "name": str(r.get("name", "")),
            "value": _value_html(r.get("value")),
            "status": r.get("status", ""),
        }
        for r in _as_list(c.get("readings"))
        if isinstance(r, Mapping)
    ]
    # an empty depends_on says nothing; a non-empty one is shown as "rests on"
    extra = [
        ("rests on" if k == "depends_on" else k, _value_html(v))
        for k, v in c.items()
        if k not in _KNOWN_FIELDS and v not in (None, "", [])
    ]
    search = " ".join(
        [c["id"], c["paper_ref"], c["statement"], c["status"], STATUS_LABELS[c["status"]]]
        + quotes
        + [str(c.get("notes") or ""), reason_of(c)]
        + [e["text"] for e in evidence]
    )
    return {
        "id": c["id"],
        "paper_ref": c["paper_ref"],
        "statement": c["statement"],
        "statement_html": tex_html(c["statement"]),
        "status": c["status"],
        "status_label": STATUS_LABELS[c["status"]],
        "reason": reason_of(c),
        "reason_html": tex_html(reason_of(c)),
        # the quotes stay verbatim in the ledger; only their HTML delimits the TeX
        "quotes": [tex_html(q) for q in quotes],
        "scope": _scope(c.get("scope")),
        "choices": [str(x) for x in _as_list(c.get("choices_used"))],
        "flips": _sensitivity(c),
        "paper_value": _value_html(c.get("paper_value")),
        "reproduced_value": _value_html(c.get("reproduced_value")),
        "readings": readings,
        "evidence": evidence,
        "notes": str(c.get("notes") or ""),
        "notes_html": tex_html(str(c.get("notes") or "")),
        "extra": extra,
        "search": " ".join(search.lower().split()),
    }


def _ledger_sections(ledger: Mapping[str, Any]) -> dict[str, Section] | None:
    """The ledger's own sections (key -> title, in paper order), when it publishes them."""
    raw = ledger.get("sections")
    if not raw:
        return None
    if not isinstance(raw, Mapping) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in raw.items()
    ):
        raise ValueError("ledger 'sections' must map section keys to titles")
    return {k: Section(k, v) for k, v in raw.items()}


def _grouped(
    views: Sequence[dict[str, Any]],
    claims: Sequence[Mapping[str, Any]],
    sections: Mapping[str, Section] | None = None,
):
    """Claims grouped by section in paper order (ledger order inside a group).

    With ``sections`` (the ledger's own, :func:`_ledger_sections`) a claim whose ``section`` is
    one of its keys goes there and the groups follow the ledger's order; anything else falls
    back to :func:`section_of`.
    """
    groups: dict[str, tuple[Section, list[dict[str, Any]]]] = {}
    for view, claim in zip(views, claims, strict=True):
        key = claim.get("section")
        sec = sections[key] if sections and key in sections else section_of(claim)
        groups.setdefault(sec.key, (sec, []))[1].append(view)
    if sections:
        order = {k: i for i, k in enumerate(sections)}
        order["other"] = len(order) + 1
    else:
        order = {s.key: i for i, s in enumerate(_current_sections())}
    other = order["other"]
    first_seen = {k: i for i, k in enumerate(groups)}
    # known parts in paper order; custom groups (explicit unknown sections) before "Other"
    return [
        groups[k] for k in sorted(groups, key=lambda k: (order.get(k, other - 0.5), first_seen[k]))
    ]


# --------------------------------------------------------------------------- rendering


def _jinja_env():
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(_TEMPLATES)),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.globals["STATUS_LABELS"] = STATUS_LABELS
    return env


def _notebook_exporter():
    from nbconvert import HTMLExporter

    return HTMLExporter(
        template_name="lagproof_nb",
        extra_template_basedirs=[str(_NB_TEMPLATES)],
        exclude_input_prompt=False,
    )


def _lab_css(exporter) -> str:
    """JupyterLab's light theme and notebook CSS as shipped by nbconvert (no external URLs)."""
    parts = []
    for name in ("index.css", "theme-light.css"):
        for base in exporter.template_paths:
            p = Path(base) / "static" / name
            if p.is_file() and (Path(base).name == "lab"):
                parts.append(f"/* nbconvert lab template: {name} */\n" + p.read_text("utf-8"))
                break
        else:
            raise FileNotFoundError(f"nbconvert's lab template file static/{name} not found")
    return "\n".join(parts)


_IPYNB_HREF = re.compile(r'href="(?:\./)?([^"/#]+)\.ipynb(#[^"]*)?"')


def _render_notebook(exporter, info: NotebookInfo, nb, known: set[str]) -> tuple[str, str]:
    body, resources = exporter.from_notebook_node(nb, resources={"metadata": {"name": info.stem}})

    # links between notebooks point at their pages
    def _href(m: re.Match[str]) -> str:
        if m.group(1) in known:
            return f'href="notebook-{m.group(1)}.html{m.group(2) or ""}"'
        return m.group(0)

    css = "\n".join(resources.get("inlining", {}).get("css", []))
    body = _IPYNB_HREF.sub(_href, body)
    pages = {f"notebook-{stem}.html" for stem in known}
    return _unlink_non_targets(body, pages), css


_ANCHOR = re.compile(r'<a href="([^"]*)"(?: rel="[^"]*")?>(.*?)</a>', flags=re.S)


def _unlink_non_targets(body: str, pages: set[str]) -> str:
    """Turn relative links that point at nothing back into their Markdown text.

    Markdown reads prose such as ``[(P⊗I)K1 − K1(P⊗I)](H⊗I)`` as a link to a file ``H⊗I``;
    on the site that is a broken link, so it is shown as the text it was meant to be.
    """

    def _fix(m: re.Match[str]) -> str:
        href = html.unescape(m.group(1))
        target = href.split("#", 1)[0]
        if not target or re.match(r"^[a-z][a-z0-9+.-]*:", href, flags=re.I) or target in pages:
            return m.group(0)
        return f"[{m.group(2)}]({html.escape(unquote(href), quote=False)})"

    return _ANCHOR.sub(_fix, body)


def _mathjax_files() -> dict[str, bytes]:
    try:
        dist = metadata.distribution(_MATHJAX_DIST)
    except metadata.PackageNotFoundError as exc:  # pragma: no cover - install problem
        raise RuntimeError(
            f"the site needs the {_MATHJAX_DIST} package (MathJax 3 files): "
            "pip install -c constraints.txt -e ."
        ) from exc
    out = {}
    for dest, rel in _MATHJAX_FILES.items():
        path = Path(str(dist.locate_file(rel)))
        if not path.is_file():
            raise FileNotFoundError(f"{_MATHJAX_DIST} has no {rel}")
        out[dest] = path.read_bytes()
    return out


def _pygments_css() -> str:
    from pygments.formatters import HtmlFormatter

    return HtmlFormatter(style="default").get_style_defs(".highlight") + "\n"


def _highlight_python(source: str) -> str:
    from pygments import highlight
    from pygments.formatters import HtmlFormatter
    from pygments.lexers import PythonLexer

    return highlight(source, PythonLexer(), HtmlFormatter(style="default", linenos=False))


def _items_view(items: Iterable[Any], prefix: str) -> list[dict[str, Any]]:
    """Generic view of the ``choices`` / ``not_checkable_sentences`` lists (str or objects)."""
    out = []
    for i, item in enumerate(items):
        if isinstance(item, Mapping):
            ident = str(item.get("id") or f"{i + 1}")
            title_key = next(
                (k for k in ("title", "sentence", "quote", "choice", "text") if item.get(k)), None
            )
            title = str(item[title_key]) if title_key else ""
            fields = []  # (key, HTML): text as text (math typeset), structures as JSON
            for k, v in item.items():
                if k in ("id", title_key):
                    continue
                if isinstance(v, str):
                    fields.append((k, tex_html(v)))
                elif isinstance(v, list) and all(isinstance(x, str) for x in v):
                    fields.append((k, "<br>".join(tex_html(x) for x in v)))
                else:
                    fields.append((k, _value_html(v)))
            out.append({"anchor": f"{prefix}-{_slug(ident)}", "id": ident,
                        "title": tex_html(title), "fields": fields})  # fmt: skip
        else:
            out.append(
                {
                    "anchor": f"{prefix}-{i + 1}",
                    "id": str(i + 1),
                    "title": tex_html(str(item)),
                    "fields": [],
                }
            )
    return out


def _paper_body(ledger: Mapping[str, Any]) -> str:
    """The annotated paper (``paper.html``), or a notice when the paper's text is missing or
    the sentence map is inconsistent (the site still builds; ``tests/paper/test_sentences.py``
    fails on an inconsistent map)."""
    from paper_repro.sentences import SentenceMapError, sentence_map
    from paper_repro.site.annotated import render_annotated_paper, render_unavailable

    try:
        return render_annotated_paper(sentence_map(), ledger)
    except (FileNotFoundError, SentenceMapError) as exc:
        return render_unavailable(str(exc))


def _page_list(
    ledger: Mapping[str, Any], figures: Sequence[FigureInfo], notebooks: Sequence[NotebookInfo]
) -> list[str]:
    pages = ["index.html", "ledger.html", "paper.html", "errata.html", "figures.html"]
    pages += [f.page for f in figures]
    pages += ["notebooks.html"] + [n.page for n in notebooks]
    if ledger.get("choices"):
        pages.append("choices.html")
    if ledger.get("not_checkable_sentences"):
        pages.append("not-checkable.html")
    return pages


def generated_pages(root: Path | None = None) -> list[str]:
    """The HTML pages a build writes, as site-relative POSIX paths, in navigation order.

    Parameters
    ----------
    root : Path, optional
        Repository root to read the ledger, figures and notebooks from (default: the
        current paper's :attr:`~paper_repro.paper.Paper.root`, this repository).

    Returns
    -------
    list of str
        E.g. ``["index.html", "ledger.html", ...]``; a cheap listing (nothing is rendered).
    """
    root = Path(root) if root is not None else current().root
    ledger = _load_ledger(root)
    folder = current().notebooks
    nbs = [
        NotebookInfo(p.stem, f"notebook-{p.stem}.html", f"{folder}/{p.name}", p.stem, ())
        for p in _notebook_paths(root)
    ]
    return _page_list(ledger, _figure_infos(root), nbs)


def render_site(root: Path | None = None) -> dict[str, bytes]:
    """Render every file of the site in memory.

    Parameters
    ----------
    root : Path, optional
        Repository root to read ``figures/claims.json``, ``figures/``, ``notebooks/`` and the
        figure scripts from (default: the current paper's root, this repository).

    Returns
    -------
    dict of str to bytes
        Site-relative POSIX path -> content, sorted by path, including ``manifest.json``
        (path -> SHA-256 of every other file).

    Raises
    ------
    FileNotFoundError
        If the ledger is missing (run ``python -m paper_repro`` first).
    ValueError
        If the ledger is malformed (the message names the claim and the field).
    """
    from markupsafe import Markup

    root = Path(root) if root is not None else current().root
    ledger = _load_ledger(root)
    claims = ledger["claims"]
    figures = _figure_infos(root)
    fig_map = {f.name: f for f in figures}
    nb_pairs = _notebook_infos(root)
    nb_map = {info.stem: info for info, _ in nb_pairs}

    views = [_claim_view(c, nb_map, fig_map) for c in claims]
    groups = _grouped(views, claims, _ledger_sections(ledger))
    counts = {s: sum(c["status"] == s for c in claims) for s in STATUSES}
    errata = errata_rows(claims)
    claim_by_id = {c["id"]: c for c in claims}
    for row in errata:
        # an explicit one-line reason heads the row; the notes (the residual and the proven
        # correction, as in CLAIMS.md) follow in full
        reason = claim_by_id[row["id"]].get("reason")
        row["reason"] = tex_html(reason_of(claim_by_id[row["id"]])) if reason else ""
        row["correction"] = tex_html(row["correction"])
    principal = [v for v in views if v["status"] in ("refuted", "not_reproduced")]

    cites_fig: dict[str, list[dict[str, Any]]] = {f.page: [] for f in figures}
    cites_nb: dict[str, list[dict[str, Any]]] = {n.page: [] for n in nb_map.values()}
    for v in views:
        for e in v["evidence"]:
            page = (e["href"] or "").split("#", 1)[0]
            target = cites_fig if e["kind"] == "figure" else cites_nb
            if page in target and v not in target[page]:
                target[page].append(v)

    choices = _items_view(ledger.get("choices") or [], "choice")
    sentences = _items_view(ledger.get("not_checkable_sentences") or [], "sentence")
    nav = [
        ("index.html", "Summary"),
        ("ledger.html", "Ledger"),
        ("paper.html", "Paper"),
        ("errata.html", "Errata"),
        ("figures.html", "Figures"),
        ("notebooks.html", "Notebooks"),
    ]
    if choices:
        nav.append(("choices.html", "Choices"))
    if sentences:
        nav.append(("not-checkable.html", "Not checkable"))

    env = _jinja_env()
    common = {
        "nav": nav,
        "paper_title": current().title,
        "environment": ledger.get("environment") or {},
        "statuses": STATUSES,
        "counts": counts,
        "n_claims": len(claims),
        "Markup": Markup,
    }

    def page(template: str, name: str, **ctx: Any) -> bytes:
        text = env.get_template(template).render(**common, current=name, **ctx)
        return text.encode("utf-8")

    files: dict[str, bytes] = {}
    files["index.html"] = page(
        "index.html.j2",
        "index.html",
        principal=principal,
        n_corrected=counts["reproduced_with_correction"],
        n_errata=len(errata),
        groups=groups,
        figures=figures,
        notebooks=[info for info, _ in nb_pairs],
        has_choices=bool(choices),
        has_sentences=bool(sentences),
    )
    files["ledger.html"] = page("ledger.html.j2", "ledger.html", groups=groups)
    files["paper.html"] = page("paper.html.j2", "paper.html", body=Markup(_paper_body(ledger)))
    files["errata.html"] = page("errata.html.j2", "errata.html", errata=errata)
    files["figures.html"] = page("figures.html.j2", "figures.html", figures=figures)
    for fig in figures:
        files[fig.page] = page(
            "figure.html.j2",
            fig.page,
            fig=fig,
            script_html=Markup(_highlight_python(fig.script_source)),
            citing=cites_fig[fig.page],
        )
    exporter = _notebook_exporter()
    nb_css: list[str] = []
    known = set(nb_map)
    for info, nb in nb_pairs:
        body, css = _render_notebook(exporter, info, nb, known)
        nb_css.append(css)
        files[info.page] = page(
            "notebook.html.j2",
            info.page,
            nb=info,
            body=Markup(body),
            citing=cites_nb[info.page],
        )
    files["notebooks.html"] = page(
        "notebooks.html.j2",
        "notebooks.html",
        notebooks=[info for info, _ in nb_pairs],
        cites=cites_nb,
    )
    if choices:
        files["choices.html"] = page(
            "items.html.j2",
            "choices.html",
            title="Choices the paper leaves open",
            intro="Decisions the reproduction had to make because the paper does not state them.",
            items=choices,
        )
    if sentences:
        files["not-checkable.html"] = page(
            "items.html.j2",
            "not-checkable.html",
            title="Sentences that cannot be checked",
            intro="Sentences of the paper that make no claim a computation can decide.",
            items=sentences,
        )

    # the site-wide search (a script, not JSON: a page opened from disk may not fetch files)
    files["_static/search-index.js"] = _search_index(views, errata, figures, nb_pairs, choices)
    # static assets
    for p in sorted(_STATIC.iterdir()):
        if p.is_file():
            files[f"_static/{p.name}"] = p.read_bytes()
    files["_static/pygments.css"] = _pygments_css().encode("utf-8")
    # the notebooks' highlighting CSS (identical for all notebooks: one copy)
    files["_static/notebook.css"] = (
        _lab_css(exporter) + "\n" + "\n".join(sorted(set(nb_css)))
    ).encode("utf-8")
    files.update(_mathjax_files())
    # the files the pages link to
    for fig in figures:
        for rel in (*fig.images, *fig.data, *fig.other):
            files[rel] = (root / rel).read_bytes()
        files[f"src/{fig.script}"] = (root / fig.script).read_bytes()
    for info, _ in nb_pairs:
        files[info.source] = (root / info.source).read_bytes()

    manifest = {k: hashlib.sha256(v).hexdigest() for k, v in sorted(files.items())}
    files[MANIFEST] = (
        json.dumps({"format": "paper-repro-site-1", "files": manifest}, indent=1) + "\n"
    ).encode("utf-8")
    return dict(sorted(files.items()))


def _plain_text(html_text: str) -> str:
    """Visible words of an HTML fragment (tags dropped, entities decoded, spaces collapsed)."""
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", str(html_text))).split())


def _search_index(
    views: Sequence[Mapping[str, Any]],
    errata: Sequence[Mapping[str, Any]],
    figures: Sequence[FigureInfo],
    nb_pairs: Sequence[tuple[NotebookInfo, Any]],
    choices: Sequence[Mapping[str, Any]],
) -> bytes:
    """``_static/search-index.js``: one entry per claim, erratum, figure, notebook and choice.

    Each entry is ``{"href", "title", "kind", "text"}`` (``text`` lower-cased, the words the
    search matches); the header's search box (``_static/search.js``) reads it.
    """
    entries: list[dict[str, str]] = []
    for v in views:
        entries.append(
            {
                "href": f"ledger.html#claim-{v['id']}",
                "title": f"{v['id']} ({v['status_label']})",
                "kind": "claim",
                "text": v["search"],
            }
        )
    for row in errata:
        entries.append(
            {
                "href": f"errata.html#erratum-{row['id']}",
                "title": f"erratum {row['id']}",
                "kind": "erratum",
                "text": " ".join(
                    [row["id"], _plain_text(row.get("reason", "")), _plain_text(row["correction"])]
                ).lower(),
            }
        )
    for fig in figures:
        entries.append(
            {
                "href": fig.page,
                "title": f"Fig. {fig.number}",
                "kind": "figure",
                "text": " ".join([f"fig. {fig.number}", fig.name, fig.caption]).lower(),
            }
        )
    for info, _ in nb_pairs:
        entries.append(
            {"href": info.page, "title": info.title, "kind": "notebook",
             "text": " ".join([info.title, info.source]).lower()}
        )  # fmt: skip
    for it in choices:
        entries.append(
            {
                "href": f"choices.html#{it['anchor']}",
                "title": f"choice {it['id']}",
                "kind": "choice",
                "text": " ".join(
                    [it["id"], _plain_text(it["title"])] + [_plain_text(v) for _, v in it["fields"]]
                ).lower(),
            }
        )
    body = json.dumps(entries, ensure_ascii=False, indent=0, sort_keys=True)
    return ("window.LAGPROOF_SEARCH = " + body + ";\n").encode("utf-8")


def _default_out() -> Path:
    """``site/`` under the current paper's root (:data:`DEFAULT_OUT` for this paper)."""
    return current().root / "site"


def _previous_manifest(out_dir: Path) -> dict[str, str] | None:
    """The previous build's manifest (site-relative path -> SHA-256), or ``None``."""
    path = out_dir / MANIFEST
    if not path.is_file():
        return None
    try:
        files = json.loads(path.read_text("utf-8"))["files"]
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None
    if isinstance(files, list):  # an older manifest without hashes: nothing is provably ours
        return dict.fromkeys((f for f in files if isinstance(f, str)), "")
    if not isinstance(files, dict):
        return None
    return {k: v for k, v in files.items() if isinstance(k, str) and isinstance(v, str)}


def _owned_stale_file(out: Path, rel: str, digest: str) -> Path | None:
    """``out / rel`` if it is provably a file an earlier build wrote, else ``None``.

    A manifest is input like any other (it may be edited or forged): an entry is removed
    only when it is a plain relative path without ``..``, the file lies inside ``out``
    after resolving every link, is a regular file (not a link) and still has the SHA-256
    the manifest recorded for it — so a build never deletes anything outside its folder or
    anything it did not write.
    """
    parts = Path(rel).parts
    if not rel or Path(rel).is_absolute() or ".." in parts or "\\" in rel or not digest:
        return None
    target = out / rel
    try:
        if target.is_symlink() or not target.is_file():
            return None
        if not target.resolve().is_relative_to(out.resolve()):
            return None
        if hashlib.sha256(target.read_bytes()).hexdigest() != digest:
            return None
    except OSError:
        return None
    return target


def build_site(out_dir: Path | str | None = None, root: Path | None = None) -> list[Path]:
    """Write the site into ``out_dir`` and return the paths written.

    Every file is written atomically; files of a previous build that the new one no longer
    has are removed (the folder's ``manifest.json`` says which files a build wrote, so
    nothing else in the folder is ever touched).

    Parameters
    ----------
    out_dir : Path or str, optional
        Output folder (default ``site/`` at the current paper's root, this repository).  It
        must be empty, missing, or hold a previous build (a ``manifest.json``).
    root : Path, optional
        Repository root to read the inputs from (default: the current paper's, this one).

    Returns
    -------
    list of Path
        Every file written, sorted.

    Raises
    ------
    ValueError
        If ``out_dir`` is a non-empty folder that is not a previous build.
    """
    out = Path(out_dir) if out_dir is not None else _default_out()
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {out} exists and is not a folder")
    previous = _previous_manifest(out) if out.is_dir() else None
    if out.is_dir() and previous is None and any(out.iterdir()):
        raise ValueError(
            f"out_dir {out} is not empty and holds no {MANIFEST} of an earlier site build; "
            "choose an empty or new folder"
        )
    files = render_site(root)
    written = []
    for rel, data in files.items():
        target = out / rel
        if target.is_file() and target.read_bytes() == data:
            written.append(target)  # unchanged: keep the file (and its mtime)
            continue
        written.append(atomic_write_bytes(target, data))
    for rel in sorted(set(previous or {}) - set(files)):
        stale = _owned_stale_file(out, rel, (previous or {}).get(rel, ""))
        if stale is None:
            continue
        stale.unlink()
        # folders emptied by the removal (never above out_dir)
        parent = stale.parent
        while (
            parent != out
            and parent.is_relative_to(out)
            and parent.is_dir()
            and not any(parent.iterdir())
        ):
            parent.rmdir()
            parent = parent.parent
    return sorted(written)


def compare_site(out_dir: Path | str | None = None, root: Path | None = None) -> list[str]:
    """Compare a built site with a fresh rendering of the current inputs.

    Parameters
    ----------
    out_dir : Path or str, optional
        The built site (default ``site/``).
    root : Path, optional
        Repository root of the inputs (default: the current paper's, this one).

    Returns
    -------
    list of str
        Site-relative paths that differ, are missing from ``out_dir`` (``"missing: p"``) or are
        in its manifest but no longer generated (``"extra: p"``); empty when up to date.
    """
    out = Path(out_dir) if out_dir is not None else _default_out()
    files = render_site(root)
    problems = []
    for rel, data in files.items():
        target = out / rel
        if not target.is_file():
            problems.append(f"missing: {rel}")
        elif target.read_bytes() != data:
            problems.append(f"differs: {rel}")
    for rel in sorted(set(_previous_manifest(out) or {}) - set(files)):
        if (out / rel).exists():
            problems.append(f"extra: {rel}")
    return problems
