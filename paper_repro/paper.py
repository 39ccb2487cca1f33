"""What a paper is to the reproduction machinery, and which paper the machinery is working on.

The machinery of :mod:`paper_repro` is written for a paper in general: the outline reader
(:mod:`paper_repro.outline`), the quote table (:mod:`paper_repro.quotes`), the sentence map
(:mod:`paper_repro.sentences`), the ledger (:mod:`paper_repro.ledger`, through its one
paper-facing module :mod:`paper_repro.ledger.paper`), the annotated page
(:mod:`paper_repro.site.annotated`) and the site (:mod:`paper_repro.site.builder`).  All it
needs to know about *one* paper is a :class:`Paper`: where its text is, the data files that
describe it (outline, quotes, sentence classes, overlap splits), the package of its check
modules, where its outputs go, and the few site conventions the outline does not hold.

:data:`PAPER` is this repository's paper.  The machinery asks :func:`current` which paper it is
working on: :data:`PAPER`, unless the call runs inside :func:`using`::

    from paper_repro.paper import load_paper, using
    from paper_repro.ledger import collect_claims, ledger_markdown

    toy = load_paper("tests/fixtures/toypaper")
    with using(toy):
        md = ledger_markdown(collect_claims())

so every existing call keeps its signature and its default behaviour, and a second paper is
data plus checks: a folder with a ``paper.toml`` (read by :func:`load_paper`), its
``outline.toml``, ``quotes.toml``, ``sentence_classes.toml`` (optionally
``overlap_splits.toml``) and an importable package of check modules.

What stays this paper's own and is not described here: its printed values
(:mod:`paper_repro.data`, :mod:`paper_repro.examples`), its check modules
(:mod:`paper_repro.checks`), its figure scripts (:mod:`paper_repro.figures`), the comparison
rules of its outputs (:mod:`paper_repro.tolerances`) and the command line
(:mod:`paper_repro.__main__`), which always runs :data:`PAPER`.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from paper_repro import ROOT

__all__ = ["PAPER", "PAPER_FILE", "Paper", "SiteGroup", "current", "load_paper", "using"]

#: The file describing a paper in its folder (read by :func:`load_paper`).
PAPER_FILE = "paper.toml"


@dataclass(frozen=True)
class SiteGroup:
    """A group of the site's ledger page that is not a part of the outline.

    Parameters
    ----------
    after : str
        Key of the outline part the group is placed after.
    key : str
        The group's slug (the HTML anchor ``section-<key>``).
    title : str
        The heading shown.
    pattern : str
        Regular expression that finds the group in a claim's ``paper_ref`` (empty: none).
    """

    after: str
    key: str
    title: str
    pattern: str = ""


@dataclass(frozen=True)
class Paper:
    """Everything the machinery needs to know about one paper.

    Relative paths are taken from :attr:`root` (outputs, figure scripts, notebooks, the text)
    or from :attr:`data_dir` (the data files).

    Parameters
    ----------
    name : str
        Short name (for messages).
    title : str
        The paper's title (the site shows it).
    root : Path
        The folder its outputs, figure scripts and notebooks are under (for this paper: the
        repository); the site's default root.
    data_dir : Path
        The folder holding the data files named below.
    text_file : str
        Where the paper's text is, relative to :attr:`root` (``..`` allowed) or absolute.
    checks : str
        Import name of the package whose public modules are the check modules (each defines
        ``claims()``); it must be importable.
    text_env : str or None
        Environment variable that, when set, names the text file instead of
        :attr:`text_file`; None: the text is always at :attr:`text_file`.
    outline_file, quotes_file, classes_file : str
        The outline (:mod:`paper_repro.outline`), the quote table
        (:mod:`paper_repro.quotes`) and the sentence classes (:mod:`paper_repro.sentences`),
        in :attr:`data_dir`.
    splits_file : str or None
        The declared overlap splits (:func:`paper_repro.sentences.load_splits`) in
        :attr:`data_dir`; None: the paper declares none.
    outputs : str
        Folder of the figures and the ledger, relative to :attr:`root`.
    figure_scripts : str or None
        Folder of the figure scripts ``figN_*.py`` (their docstrings hold the captions),
        relative to :attr:`root`; None: the paper has none.
    notebooks : str or None
        Folder of the executed notebooks, relative to :attr:`root`; None: none.
    site_groups : tuple of SiteGroup
        Groups of the site's ledger page beyond the outline's parts.
    section_numbers : tuple of (str, str)
        ``(number, part key)``: how a claim's explicit ``section`` text such as ``"3.1"`` or
        ``"Sect. 2"`` is read by the site (numbers not listed fall back to the parts' ``cites``
        patterns).
    source_packages : tuple of str
        Import names of the packages whose files make the outputs (hashed into the ledger's
        ``source_sha256``).
    """

    name: str
    title: str
    root: Path
    data_dir: Path
    text_file: str
    checks: str
    text_env: str | None = None
    outline_file: str = "outline.toml"
    quotes_file: str = "quotes.toml"
    classes_file: str = "sentence_classes.toml"
    splits_file: str | None = "overlap_splits.toml"
    outputs: str = "figures"
    figure_scripts: str | None = None
    notebooks: str | None = None
    site_groups: tuple[SiteGroup, ...] = field(default=())
    section_numbers: tuple[tuple[str, str], ...] = field(default=())
    source_packages: tuple[str, ...] = ("lagproof", "paper_repro")

    def __post_init__(self) -> None:
        for name in ("name", "title", "text_file", "checks"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name).strip():
                raise ValueError(f"Paper: {name} must be a non-empty string")
        object.__setattr__(self, "root", Path(self.root))
        object.__setattr__(self, "data_dir", Path(self.data_dir))
        object.__setattr__(self, "site_groups", tuple(self.site_groups))
        object.__setattr__(
            self, "section_numbers", tuple((str(n), str(k)) for n, k in self.section_numbers)
        )
        object.__setattr__(self, "source_packages", tuple(self.source_packages))
        if not all(isinstance(g, SiteGroup) for g in self.site_groups):
            raise TypeError(f"Paper {self.name!r}: site_groups must be SiteGroup instances")

    # ------------------------------------------------------------------ the data files

    @property
    def outline_path(self) -> Path:
        """The outline file (:attr:`data_dir` / :attr:`outline_file`)."""
        return self.data_dir / self.outline_file

    @property
    def quotes_path(self) -> Path:
        """The quote table (:attr:`data_dir` / :attr:`quotes_file`)."""
        return self.data_dir / self.quotes_file

    @property
    def classes_path(self) -> Path:
        """The sentence classes (:attr:`data_dir` / :attr:`classes_file`)."""
        return self.data_dir / self.classes_file

    @property
    def splits_path(self) -> Path | None:
        """The declared overlap splits, or None when the paper declares none."""
        return None if self.splits_file is None else self.data_dir / self.splits_file

    @property
    def outputs_dir(self) -> Path:
        """The folder of the figures and the ledger (:attr:`root` / :attr:`outputs`)."""
        return self.root / self.outputs

    # ------------------------------------------------------------------ the text

    def text_path(self) -> Path:
        """Where the paper's text is looked for.

        Returns
        -------
        Path
            ``$<text_env>`` when that variable is set, else :attr:`text_file` (from
            :attr:`root`, normalised); the file may not exist.
        """
        env = os.environ.get(self.text_env) if self.text_env else None
        if env:
            return Path(env)
        return Path(os.path.normpath(self.root / self.text_file))

    def find_text(self) -> Path | None:
        """The text file if it can be read, or the setting to report.

        Returns
        -------
        Path or None
            :meth:`text_path` when :attr:`text_env` is set (even to a missing file, so that a
            wrong setting is reported rather than silently ignored) or the file exists; else
            None.
        """
        path = self.text_path()
        if (self.text_env and os.environ.get(self.text_env)) or path.is_file():
            return path
        return None

    def text_help(self) -> str:
        """How to provide the text, for messages.

        Returns
        -------
        str
            ``"set <env> to the paper's text file or place it at <where>"`` (without the
            variable when the paper has none).
        """
        where = self.text_file
        if not Path(where).is_absolute():
            where = f"<repository>/{PurePosixPath(where)}"
        if self.text_env:
            return f"set {self.text_env} to the paper's text file or place it at {where}"
        return f"place the paper's text file at {where}"

    def text_folder(self) -> str:
        """The folder of :attr:`text_file` as written (``"../shared/paper/"`` here)."""
        return f"{PurePosixPath(self.text_file).parent}/"

    def read_text(self) -> str:
        """The paper's text (UTF-8), read from :meth:`text_path`.

        Returns
        -------
        str

        Raises
        ------
        FileNotFoundError
            If the file is not there; the message says where it was looked for and how to
            provide it (:meth:`text_help`).
        """
        path = self.text_path()
        if not path.is_file():
            raise FileNotFoundError(f"paper text not found at {path}: {self.text_help()}")
        return path.read_text(encoding="utf-8")


#: This repository's paper: its data files beside this module, its checks in
#: :mod:`paper_repro.checks`, its outputs in ``figures/``.
PAPER = Paper(
    name="lagrange-backstepping",
    title=(
        "Distributed adaptive tracking backstepping control in networked nonidentical "
        "Lagrange systems"
    ),
    root=ROOT,
    data_dir=Path(__file__).resolve().parent,
    text_file="../shared/paper/000_d0f68fcc0ce569bb.txt",
    text_env="LAGPROOF_PAPER_TEXT",
    checks="paper_repro.checks",
    figure_scripts="paper_repro/figures",
    notebooks="notebooks",
    site_groups=(
        SiteGroup(
            "sect4.ex2",
            "sect4-figs",
            "4 Figures",
            r"\bSect\.\s*4,\s*Figs?\.|^\s*Figs?\.\s*\d|\bFigures\b",
        ),
    ),
    section_numbers=(
        ("1", "sect1"),
        ("2", "sect2"),
        ("3", "sect3"),
        ("3.1", "sect3.1"),
        ("3.2", "sect3.2"),
        ("5", "sect5"),
    ),
)

_CURRENT: ContextVar[Paper | None] = ContextVar("paper_repro_paper", default=None)


def current() -> Paper:
    """The paper the machinery is working on.

    Returns
    -------
    Paper
        The innermost :func:`using`'s paper, else :data:`PAPER`.
    """
    paper = _CURRENT.get()
    return PAPER if paper is None else paper


@contextmanager
def using(paper: Paper) -> Iterator[Paper]:
    """Run the machinery on ``paper`` inside the block.

    Parameters
    ----------
    paper : Paper
        The paper every look-up of :func:`current` returns inside the block (nested blocks:
        the innermost).  Worker processes do not inherit it.

    Yields
    ------
    Paper
        ``paper``.

    Raises
    ------
    TypeError
        If ``paper`` is not a :class:`Paper`.
    """
    if not isinstance(paper, Paper):
        raise TypeError(f"using() takes a Paper, got {type(paper).__name__}")
    token = _CURRENT.set(paper)
    try:
        yield paper
    finally:
        _CURRENT.reset(token)


_TOML_KEYS = {
    "name",
    "title",
    "text",
    "text_env",
    "checks",
    "root",
    "outline",
    "quotes",
    "classes",
    "splits",
    "outputs",
    "figure_scripts",
    "notebooks",
    "site_group",
    "section_numbers",
    "source_packages",
}


def load_paper(folder: Path | str) -> Paper:
    """Read a paper's description from ``<folder>/paper.toml``.

    The file holds ``name``, ``title``, ``text`` (the text file, relative to the folder) and
    ``checks`` (the import name of the checks package, which must be importable), and
    optionally ``text_env``, ``root`` (relative to the folder; default: the folder),
    ``outline``, ``quotes``, ``classes``, ``splits`` (file names in the folder; ``splits = ""``
    for none), ``outputs``, ``figure_scripts``, ``notebooks`` (relative to ``root``),
    ``source_packages``, ``[section_numbers]`` (number → part key) and ``[[site_group]]``
    tables (the fields of :class:`SiteGroup`).

    Parameters
    ----------
    folder : Path or str
        The paper's folder.

    Returns
    -------
    Paper

    Raises
    ------
    ValueError
        On an unknown or missing key (the message names the file).
    """
    folder = Path(folder).resolve()
    where = folder / PAPER_FILE
    with where.open("rb") as fh:
        data: dict[str, Any] = tomllib.load(fh)
    unknown = set(data) - _TOML_KEYS
    if unknown:
        raise ValueError(f"{where}: unknown keys {sorted(unknown)}; allowed {sorted(_TOML_KEYS)}")
    missing = {"name", "title", "text", "checks"} - set(data)
    if missing:
        raise ValueError(f"{where}: missing keys {sorted(missing)}")
    opt: dict[str, Any] = {}
    for key, attr in (
        ("outline", "outline_file"),
        ("quotes", "quotes_file"),
        ("classes", "classes_file"),
        ("outputs", "outputs"),
        ("figure_scripts", "figure_scripts"),
        ("notebooks", "notebooks"),
        ("text_env", "text_env"),
    ):
        if key in data:
            opt[attr] = str(data[key])
    if "splits" in data:
        opt["splits_file"] = str(data["splits"]) or None
    if "source_packages" in data:
        opt["source_packages"] = tuple(str(p) for p in data["source_packages"])
    if "section_numbers" in data:
        opt["section_numbers"] = tuple(data["section_numbers"].items())
    if "site_group" in data:
        opt["site_groups"] = tuple(SiteGroup(**g) for g in data["site_group"])
    return Paper(
        name=str(data["name"]),
        title=str(data["title"]),
        root=(folder / data["root"]).resolve() if "root" in data else folder,
        data_dir=folder,
        text_file=str(folder / data["text"]),
        checks=str(data["checks"]),
        **opt,
    )
