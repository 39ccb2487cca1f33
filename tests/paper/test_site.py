"""The report site without a browser: build, determinism, content, links, offline-ness.

The browser tests (``tests/test_site_browser.py``, marker ``browser``) open the same pages in
headless Chromium.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path
from typing import ClassVar
from urllib.parse import unquote, urlsplit

import pytest

from paper_repro import FIGURES, ROOT
from paper_repro.__main__ import main
from paper_repro.ledger import STATUSES, errata_rows
from paper_repro.site import (
    MANIFEST,
    SECTIONS,
    build_site,
    compare_site,
    generated_pages,
    reason_of,
    render_site,
    section_of,
)
from tests.paper._site_data import LEDGER, make_repo

LEDGER_JSON = json.loads((FIGURES / "claims.json").read_text(encoding="utf-8"))


class _Page(HTMLParser):
    """Collects ids, links and resource references of one HTML page."""

    RESOURCE: ClassVar[dict[str, str]] = {
        "script": "src",
        "img": "src",
        "iframe": "src",
        "source": "src",
        "video": "src",
        "audio": "src",
        "embed": "src",
        "object": "data",
    }

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.resources: list[str] = []
        self.claims: dict[str, str] = {}
        self.section_ids: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and "name" in a:
            self.ids.add(a["name"])
        if tag == "a" and "href" in a:
            self.links.append(a["href"])
        if tag == "link" and "href" in a:
            self.resources.append(a["href"])
        if tag in self.RESOURCE and self.RESOURCE[tag] in a:
            self.resources.append(a[self.RESOURCE[tag]])
        if tag == "article" and "claim" in a.get("class", "").split():
            self.claims[a["data-id"]] = a["data-status"]
        if tag == "section" and "ledger-section" in a.get("class", "").split():
            self.section_ids.append(a["id"])


def _parse(path: Path) -> _Page:
    p = _Page()
    p.feed(path.read_text(encoding="utf-8"))
    return p


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site of this repository, built once through the CLI."""
    out = tmp_path_factory.mktemp("site") / "site"
    assert main(["site", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory) -> tuple[Path, Path]:
    """A site built from the synthetic repository with every optional field."""
    base = tmp_path_factory.mktemp("synthetic")
    root = make_repo(base / "repo")
    out = base / "site"
    build_site(out, root=root)
    return root, out


# --------------------------------------------------------------------------- build


@pytest.mark.slow
def test_two_builds_are_byte_identical(site, tmp_path):
    other = tmp_path / "again"
    paths = build_site(other)
    files_a = sorted(p.relative_to(site).as_posix() for p in site.rglob("*") if p.is_file())
    files_b = sorted(p.relative_to(other).as_posix() for p in paths)
    assert files_a == files_b  # nothing excluded: the manifest and the copies compare too
    differing = [f for f in files_a if (site / f).read_bytes() != (other / f).read_bytes()]
    assert differing == []
    assert compare_site(site) == []


def test_manifest_lists_every_file_with_its_hash(site):
    import hashlib

    manifest = json.loads((site / MANIFEST).read_text())["files"]
    on_disk = {p.relative_to(site).as_posix() for p in site.rglob("*") if p.is_file()}
    assert set(manifest) == on_disk - {MANIFEST}
    for rel, digest in manifest.items():
        assert hashlib.sha256((site / rel).read_bytes()).hexdigest() == digest, rel


def test_generated_pages_are_the_html_pages(site):
    pages = generated_pages()
    html_files = sorted(p.relative_to(site).as_posix() for p in site.glob("*.html"))
    assert sorted(pages) == html_files
    assert pages[:2] == ["index.html", "ledger.html"]
    n_notebooks = len(list((ROOT / "notebooks").glob("*.ipynb")))
    assert sum(p.startswith("notebook-") for p in pages) == n_notebooks
    assert sum(re.fullmatch(r"fig\d+\.html", p) is not None for p in pages) == len(
        list((ROOT / "paper_repro" / "figures").glob("fig*_*.py"))
    )


@pytest.mark.slow  # two full builds with a cold nbconvert: ~2.3 s
def test_compare_site_reports_changes_and_rebuild_removes_stale_files(tmp_path):
    root = make_repo(tmp_path / "repo")
    out = tmp_path / "site"
    build_site(out, root=root)
    assert compare_site(out, root=root) == []
    (out / "ledger.html").write_text("edited", encoding="utf-8")
    (out / "errata.html").unlink()
    assert compare_site(out, root=root) == ["missing: errata.html", "differs: ledger.html"]
    # a figure disappears from the inputs: its page and files go on the next build
    for p in (root / "figures").glob("fig1_*"):
        p.unlink()
    (root / "paper_repro" / "figures" / "fig1_demo.py").unlink()
    assert "extra: fig1.html" in compare_site(out, root=root)
    build_site(out, root=root)
    assert not (out / "fig1.html").exists() and not (out / "figures").exists()
    assert compare_site(out, root=root) == []


def test_refuses_a_folder_that_is_not_a_site(tmp_path):
    (tmp_path / "precious.txt").write_text("keep me", encoding="utf-8")
    with pytest.raises(ValueError, match="not empty"):
        build_site(tmp_path, root=make_repo(tmp_path / "repo"))
    assert (tmp_path / "precious.txt").read_text() == "keep me"


def test_malformed_ledger_names_the_claim(tmp_path):
    root = make_repo(tmp_path / "repo")
    bad = json.loads(json.dumps(LEDGER))
    bad["claims"][1]["status"] = "maybe"
    (root / "figures" / "claims.json").write_text(json.dumps(bad), encoding="utf-8")
    with pytest.raises(ValueError, match=r"q-abstract.*maybe"):
        render_site(root)
    (root / "figures" / "claims.json").unlink()
    with pytest.raises(FileNotFoundError, match="python -m paper_repro"):
        render_site(root)


# --------------------------------------------------------------------------- offline


_EXTERNAL = re.compile(r"^(?:[a-z][a-z0-9+.-]*:|//)", re.I)


def test_no_page_loads_anything_from_outside(site):
    for page in sorted(site.glob("*.html")):
        parsed = _parse(page)
        external = [r for r in parsed.resources if _EXTERNAL.match(r) and not r.startswith("data:")]
        assert external == [], page.name
        text = page.read_text(encoding="utf-8")
        assert not re.search(r"""<(?:script|link|img)\b[^>]*\b(?:src|href)=["']?(?:https?:)?//""",
                             text), page.name  # fmt: skip
    for css in sorted((site / "_static").glob("*.css")):
        text = css.read_text(encoding="utf-8")
        assert "@import" not in text, css.name
        assert not re.search(r"url\(\s*['\"]?(?:https?:)?//", text), css.name
        assert "@font-face" not in text, css.name  # system fonts only; MathJax draws SVG paths


def test_mathjax_is_the_pinned_package_copy(site):
    from importlib import metadata

    dist = metadata.distribution("django-static-mathjax")
    shipped = Path(str(dist.locate_file("mathjax/static/mathjax/es5/tex-svg-full.js")))
    assert (site / "_static/mathjax/tex-svg-full.js").read_bytes() == shipped.read_bytes()
    for page in sorted(site.glob("*.html")):
        text = page.read_text(encoding="utf-8")
        assert '<script defer src="_static/mathjax/tex-svg-full.js"></script>' in text, page.name
        # the config is read before MathJax starts
        assert text.index("mathjax-config.js") < text.index("tex-svg-full.js"), page.name


def test_every_internal_link_resolves(site):
    pages = {p.name: _parse(p) for p in site.glob("*.html")}
    broken = []
    for name, parsed in sorted(pages.items()):
        for ref in parsed.links + parsed.resources:
            if _EXTERNAL.match(ref) or ref.startswith("data:"):
                continue
            parts = urlsplit(ref)
            target = unquote(parts.path) or name
            if not (site / target).is_file():
                broken.append(f"{name}: {ref} (no file)")
                continue
            if (
                parts.fragment
                and target.endswith(".html")
                # a browser tries the fragment as written, then percent-decoded (HTML spec)
                and parts.fragment not in pages[target].ids
                and unquote(parts.fragment) not in pages[target].ids
            ):
                broken.append(f"{name}: {ref} (no anchor)")
    assert broken == []


# --------------------------------------------------------------------------- content


def test_ledger_page_has_every_claim_with_its_status(site):
    parsed = _parse(site / "ledger.html")
    claims = LEDGER_JSON["claims"]
    assert parsed.claims == {c["id"]: c["status"] for c in claims}
    text = (site / "ledger.html").read_text(encoding="utf-8")
    for s in STATUSES:
        n = sum(c["status"] == s for c in claims)
        assert f'<option value="{s}">' in text and f"({n})</option>" in text
    # sections in paper order: the ledger's own when it publishes them
    ledger_sections = LEDGER_JSON.get("sections") or {}
    order = list(ledger_sections) or [s.key for s in SECTIONS]
    keys = [sid.removeprefix("section-") for sid in parsed.section_ids]
    known = [k for k in keys if k in order]
    assert known == sorted(known, key=order.index)
    # each claim sits in its section (the ledger's, else the one derived from it)
    for c in claims:
        key = c.get("section") if c.get("section") in ledger_sections else section_of(c).key
        block = text.split(f'id="section-{key}"', 1)[1].split('<section class="ledger-section"')[0]
        assert f'id="claim-{c["id"]}"' in block, (c["id"], key)


def test_summary_counts_and_principal_errata(site):
    import html as html_mod

    text = (site / "index.html").read_text(encoding="utf-8")
    claims = LEDGER_JSON["claims"]
    for s in STATUSES:
        n = sum(c["status"] == s for c in claims)
        if n:
            assert f'<a href="ledger.html?status={s}">{n}</a>' in text
    for c in claims:
        if c["status"] in ("refuted", "not_reproduced"):
            assert f'href="ledger.html#claim-{c["id"]}"' in text
            assert html_mod.escape(reason_of(c), quote=False) in text.replace("&#39;", "'")
    assert "python -m paper_repro site" in text


def test_errata_page_has_the_ledger_errata_rows(site):
    from paper_repro.ledger import Claim, Reading, ledger_markdown

    rows = errata_rows(LEDGER_JSON["claims"])
    assert rows and all(r["status"] not in ("reproduced", "not_checkable") for r in rows)
    text = (site / "errata.html").read_text(encoding="utf-8")
    ids = re.findall(r'<td><a href="ledger.html#claim-([^"]+)">', text)
    assert ids == [r["id"] for r in rows]
    # CLAIMS.md's errata table is built from the same rows (Claim objects or dicts alike)
    objs = [
        Claim(
            **{k: v for k, v in c.items() if k in Claim.__dataclass_fields__ and k != "readings"},
            readings=[Reading(**r) for r in c["readings"]],
        )
        for c in LEDGER_JSON["claims"]
    ]
    assert errata_rows(objs) == rows
    md = ledger_markdown(objs).split("## Errata", 1)[1]
    assert re.findall(r"^\| `([^`]+)` \|", md, flags=re.M) == [r["id"] for r in rows]


def test_figure_pages_have_caption_data_and_script(site):
    for script in sorted((ROOT / "paper_repro" / "figures").glob("fig*_*.py")):
        name = script.stem.split("_", 1)[0]
        text = (site / f"{name}.html").read_text(encoding="utf-8")
        assert f'href="src/paper_repro/figures/{script.name}"' in text
        assert (site / "src/paper_repro/figures" / script.name).read_bytes() == script.read_bytes()
        assert "Paper&#39;s caption" in text or "Paper's caption" in text
        for f in sorted(FIGURES.glob(f"{name}_*")):
            assert f'"figures/{f.name}"' in text, f.name
            assert (site / "figures" / f.name).read_bytes() == f.read_bytes()


def test_notebook_pages_have_every_cell_and_no_cdn(site):
    import nbformat

    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        text = (site / f"notebook-{path.stem}.html").read_text(encoding="utf-8")
        ids = re.findall(r'id="cell-id=([^"]+)"', text)
        assert ids == [c["id"] for c in nb.cells], path.name
        n_png = sum(
            "image/png" in o.get("data", {}) for c in nb.cells for o in c.get("outputs", [])
        )
        assert text.count('src="data:image/png;base64,') == n_png, path.name
        assert "require.js" not in text and "cdnjs" not in text and "mermaid" not in text


# --------------------------------------------------------------------------- optional fields


def test_optional_fields_are_rendered(synthetic):
    _root, out = synthetic
    raw = (out / "ledger.html").read_text(encoding="utf-8")
    # the math of quotes and reasons sits in <span class="math"> (paper_repro.site.tex)
    text = re.sub(r'<span class="math">(.*?)</span>', r"\1", raw, flags=re.S)
    # quotes (str and list), the scope, the explicit reason, math delimiters kept for MathJax
    assert r"if there exist $K_1 &gt; 0$ such that $\Phi &gt; 0$, then \(q_i \to q_0\)" in text
    assert "first $x^2$ sentence" in text and "second $$\\dot V \\le 0$$ sentence" in text
    assert "scope: corrected" in text and "with the proven sign correction" in text
    assert "Holds once the sign of eq. (8) is corrected." in text
    # a bare LaTeX paper value is typeset inline, a structure shown as JSON
    assert r'<span class="math">\(\Phi &gt; 0\)</span>' in raw
    assert '<code class="json">{&quot;lambda_min&quot;: 0.0061}</code>' in text
    # unknown fields are shown, not dropped
    assert "custom_field" in text
    # evidence: cell anchors by id and by index, a missing cell said plainly, the figure page
    assert 'href="notebook-01_demo.html#cell-id=cell-b"' in text
    assert 'href="notebook-01_demo.html#cell-id=cell-c"' in text
    assert (
        "cell &#39;no-such-cell&#39; not found" in text or "cell 'no-such-cell' not found" in text
    )
    assert 'href="fig1.html"' in text
    # explicit sections: "Abstract" first, "Sect. 4, Example 2", a custom group before "Other"
    sections = _parse(out / "ledger.html").section_ids
    assert sections == [
        "section-abstract",
        "section-sect3.1",
        "section-sect4.ex2",
        "section-custom-appendix-a-not-in-the-paper",
    ]
    choices = (out / "choices.html").read_text(encoding="utf-8")
    assert 'id="choice-k3"' in choices and "K3 = 0.5 I" in choices and "$K_3 &gt; 0$" in choices
    assert "The sampling period is 1 ms." in choices
    sentences = (out / "not-checkable.html").read_text(encoding="utf-8")
    assert "The method is efficient." in sentences
    index = (out / "index.html").read_text(encoding="utf-8")
    assert 'href="choices.html"' in index and 'href="not-checkable.html"' in index
    # the notebook page: the link to a notebook points at its page; the figure page lists data
    nb_page = (out / "notebook-01_demo.html").read_text(encoding="utf-8")
    assert 'href="notebook-01_demo.html"' in nb_page
    fig = (out / "fig1.html").read_text(encoding="utf-8")
    assert "A demo caption with $q_0(t)$" in fig and 'href="figures/fig1_demo.csv"' in fig


def test_absent_optional_pages_are_not_generated(site):
    has_choices = bool(LEDGER_JSON.get("choices"))
    assert (site / "choices.html").exists() == has_choices
    has_sentences = bool(LEDGER_JSON.get("not_checkable_sentences"))
    assert (site / "not-checkable.html").exists() == has_sentences


@pytest.mark.parametrize(
    ("paper_ref", "key"),
    [
        ("Sect. 4, Example 1, eq. (22), M_i", "sect4.ex1"),
        ("Sect. 4, Example 2, regressor Y_i", "sect4.ex2"),
        ("Sect. 2, Property 1; Sect. 4, Example 1, manipulator 1", "sect2"),
        ("Sect. 4, Example 1 ('Φ > 0 and Q > 0'), Sect. 2", "sect4.ex1"),
        ("Remark 1 (scalar gains K1 = K2 = K3 = k, scalar β)", "sect3.1"),
        ("Theorem 2, eq. (21)", "sect3.2"),
        ("Remark 3; Sect. 3.2 (before v_i*); Abstract", "sect3.1"),
        ("Abstract; Sect. 1; Remark 3", "abstract"),
        ("Sect. 4, Figs. 2-4 (time axis range not stated in the text)", "sect4-figs"),
        ("Sect. 4 (the network)", "sect4"),
        ("Sect. 5", "sect5"),
        ("Sect. 1, second paragraph", "sect1"),
        ("Reference [16]", "other"),
    ],
)
def test_section_from_paper_ref(paper_ref, key):
    assert section_of({"id": "x", "paper_ref": paper_ref}).key == key


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ("3.1", "sect3.1"),
        ("Sect. 3.2", "sect3.2"),
        ("4 Example 1", "sect4.ex1"),
        ("Figures", "sect4-figs"),
        ("choices", "choices"),
        ("5 Conclusions", "sect5"),
        ("Abstract", "abstract"),
    ],
)
def test_explicit_section_wins(section, key):
    claim = {"id": "x", "paper_ref": "Sect. 2, Property 1", "section": section}
    assert section_of(claim).key == key


def test_explicit_section_must_be_text():
    with pytest.raises(ValueError, match="section"):
        section_of({"id": "x", "paper_ref": "Sect. 2", "section": 3})


def test_reason_is_the_first_sentence_of_the_notes():
    assert reason_of({"reason": " Given  reason. ", "notes": "N."}) == "Given reason."
    notes = "See Sect. 4 and eq. (3), e.g. the gains. Then more. And more."
    assert reason_of({"notes": notes}) == "See Sect. 4 and eq. (3), e.g. the gains."
    assert reason_of({"notes": "", "statement": "The claim."}) == "The claim."
    assert reason_of({"notes": "No full stop"}) == "No full stop"


@pytest.mark.slow
def test_stale_file_removal_never_leaves_the_output_folder(tmp_path):
    """A forged manifest listing paths outside the site, or files the build did not write,
    deletes nothing of them (issue: '../victim', absolute paths, '../../README.md')."""
    import hashlib
    import json

    from paper_repro.site.builder import MANIFEST, build_site

    out = tmp_path / "site"
    build_site(out)
    victim_dir = tmp_path / "victimdir" / "sub"
    victim_dir.mkdir(parents=True)
    victim = victim_dir / "victim.txt"
    victim.write_text("keep me")
    absolute = tmp_path / "absolute.txt"
    absolute.write_text("keep me too")
    mine = out / "stale-but-edited.html"
    mine.write_text("edited by the user")
    ours = out / "stale-ours.html"
    ours.write_text("written by a build")
    link = out / "link.html"
    link.symlink_to(victim)
    digest = {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in (victim, absolute, ours)}
    manifest = json.loads((out / MANIFEST).read_text())
    manifest["files"].update(
        {
            "../victimdir/sub/victim.txt": digest[victim],
            str(absolute): digest[absolute],
            "stale-but-edited.html": "0" * 64,  # not the hash a build recorded
            "stale-ours.html": digest[ours],
            "link.html": digest[victim],
        }
    )
    (out / MANIFEST).write_text(json.dumps(manifest))
    build_site(out)
    assert victim.read_text() == "keep me" and absolute.read_text() == "keep me too"
    assert mine.exists() and link.is_symlink()
    assert not ours.exists()  # provably written by a build (hash recorded): removed


def test_the_main_environment_has_the_lexer_the_site_highlights_with():
    """The main job (no test extras) and the test environment render the same site: the
    IPython lexer nbconvert uses for notebook cells is a main dependency, not only a test one
    (without it '%matplotlib inline' was tokenised differently and check failed on 5 pages)."""
    import tomllib

    from pygments.lexers import get_lexer_by_name

    from paper_repro import ROOT

    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert "ipython" in deps
    from IPython.lib.lexers import IPython3Lexer  # what nbconvert imports

    assert IPython3Lexer().name and get_lexer_by_name("ipython3").name


def test_claim_views_carry_scope_hypotheses_choices_and_flips():
    """The ledger page shows what 'general' assumes and where a verdict flips (issue 17)."""
    from paper_repro.site.builder import _scope, _sensitivity

    claims = LEDGER_JSON["claims"]
    general = next(c for c in claims if (c.get("scope") or {}).get("kind") == "general")
    view = _scope(general["scope"])
    assert any("diagonal" in h for h in view["hypotheses"])
    flipped = [c for c in claims if (c.get("sensitivity") or {}).get("flips")]
    assert flipped, "some verdict flips inside a choice's range"
    lines = _sensitivity(flipped[0])
    assert lines and all("=" in line for line in lines)
    assert _sensitivity({"sensitivity": None}) == []
