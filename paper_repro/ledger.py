"""The claims ledger: every claim of the paper, what was computed, and a computed status.

This module owns the ledger.  Claims are produced by *check modules* in
:mod:`paper_repro.checks`; each such module defines a function ``claims()``
returning a list of :class:`Claim`.  A status is never typed in: a check
module obtains it from a computation (usually through :func:`verdict`).

The ledger is serialised as ``{"claims": [...], "environment": {...}}``
(``python -m paper_repro claims --json``) and written to
``figures/claims.json`` and ``figures/CLAIMS.md`` by ``python -m paper_repro``.
The ``environment`` block (Python, package versions, git commit) describes the
machine that computed the ledger; :func:`diff_ledgers` ignores it when
``python -m paper_repro check`` compares a rebuilt ledger with the committed one.
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import platform
import re
import subprocess
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from lagproof._atomic import atomic_write_text

__all__ = [
    "MACHINE_SPECIFIC_KEYS",
    "SCOPE_KINDS",
    "STATUSES",
    "Claim",
    "Reading",
    "check_module_names",
    "collect_claims",
    "diff_ledgers",
    "environment",
    "errata_rows",
    "git_commit",
    "ledger_dict",
    "ledger_markdown",
    "verdict",
    "write_ledger",
]

#: Kinds of :attr:`Claim.scope`: decided for all sizes, on instances only, numerically.
SCOPE_KINDS = ("general", "instances", "numeric")

#: The statuses a claim can have, from best to worst for the paper.
STATUSES = (
    "reproduced",
    "reproduced_with_correction",
    "partially_reproduced",
    "not_reproduced",
    "refuted",
    "not_checkable",
)

_SLUG = re.compile(r"^[a-z0-9]+(?:[-_.][a-z0-9]+)*$")


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, sympy objects to JSON-friendly values."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _jsonable(value.tolist())
    return str(value)  # sympy expressions, Fractions: their exact string form


@dataclass(frozen=True)
class Reading:
    """One reading of an ambiguous claim: a name, the computed value, its status.

    Parameters
    ----------
    name : str
        Short name of the reading (e.g. ``"mismatched-kronecker"``).
    value : Any
        The value computed under this reading (made JSON-friendly on output).
    status : str
        One of :data:`STATUSES`, computed for this reading.

    Raises
    ------
    ValueError
        If ``status`` is not one of :data:`STATUSES`.
    """

    name: str
    value: Any
    status: str

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"Reading {self.name!r}: status {self.status!r} not in {STATUSES}")


@dataclass(frozen=True)
class Claim:
    """A claim of the paper together with what was computed and the computed verdict.

    Parameters
    ----------
    id : str
        Stable slug, e.g. ``"thm2-eq21-line3"``.
    paper_ref : str
        Where the claim is printed (section, equation, example or figure).
    statement : str
        The claim, in our words.
    status : str
        One of :data:`STATUSES`; must come from a computation.
    paper_value, reproduced_value : optional
        The printed value (typed in only as the value to compare against) and
        the value the code computed.
    readings : sequence of Reading
        Several computed readings when the paper is ambiguous.
    evidence : sequence of str
        Test node ids (``tests/test_x.py::test_y``) and notebook paths.
    notes : str
        Residuals, corrections, assumptions.
    scope : dict or None
        For claims about proof steps: for which sizes the claim was decided,
        ``{"kind": "general" | "instances" | "numeric", "detail": "..."}`` (see
        :mod:`lagproof.proofs.general`); serialised only when set.

    Raises
    ------
    ValueError
        If ``id`` is not a slug, ``status`` is not in :data:`STATUSES`, or
        ``paper_ref`` or ``statement`` is empty.
    """

    id: str
    paper_ref: str
    statement: str
    status: str
    paper_value: Any = None
    reproduced_value: Any = None
    readings: Sequence[Reading] = field(default_factory=tuple)
    evidence: Sequence[str] = field(default_factory=tuple)
    notes: str = ""
    scope: Mapping[str, str] | None = None

    def __post_init__(self) -> None:
        if not _SLUG.match(self.id):
            raise ValueError(f"claim id {self.id!r} is not a slug (lower-case, digits, - _ .)")
        if self.status not in STATUSES:
            raise ValueError(f"claim {self.id!r}: status {self.status!r} not in {STATUSES}")
        if not self.paper_ref or not self.statement:
            raise ValueError(f"claim {self.id!r}: paper_ref and statement are required")
        object.__setattr__(self, "readings", tuple(self.readings))
        object.__setattr__(self, "evidence", tuple(self.evidence))
        if self.scope is not None:
            sc = self.scope
            if not isinstance(sc, Mapping) or set(sc) != {"kind", "detail"}:
                raise ValueError(f"claim {self.id!r}: scope must be a dict with keys kind, detail")
            if sc["kind"] not in SCOPE_KINDS:
                raise ValueError(
                    f"claim {self.id!r}: scope kind {sc['kind']!r} not in {SCOPE_KINDS}"
                )
            if not isinstance(sc["detail"], str) or not sc["detail"].strip():
                raise ValueError(f"claim {self.id!r}: scope detail must be a non-empty string")
            object.__setattr__(self, "scope", {"kind": sc["kind"], "detail": sc["detail"]})

    def to_dict(self) -> dict[str, Any]:
        """The claim as a JSON-serialisable dictionary (numpy/sympy values converted).

        Returns
        -------
        dict
            Keys ``id``, ``paper_ref``, ``statement``, ``status``, ``paper_value``,
            ``reproduced_value``, ``readings`` (list of dicts), ``evidence``, ``notes``.
        """
        d = asdict(self)
        d["readings"] = [asdict(r) for r in self.readings]
        d["evidence"] = list(self.evidence)
        if self.scope is None:
            del d["scope"]  # only proof-step claims carry a scope
        return _jsonable(d)


def verdict(holds: bool, *, corrected: bool = False, partial: bool = False) -> str:
    """Map the boolean outcome of a check to a ledger status.

    Parameters
    ----------
    holds : bool
        Whether the computation confirmed the paper's claim (as printed, or
        after the correction when ``corrected``).
    corrected : bool
        The claim was checked in a corrected form (misprint fixed).
    partial : bool
        Only part of the claim could be confirmed.

    Returns
    -------
    str
        ``"reproduced"``, ``"reproduced_with_correction"`` or
        ``"partially_reproduced"`` when ``holds``; otherwise ``"refuted"``
        (``"not_reproduced"`` when ``partial``).
    """
    holds = bool(holds)
    if not holds:
        return "refuted" if not partial else "not_reproduced"
    if partial:
        return "partially_reproduced"
    return "reproduced_with_correction" if corrected else "reproduced"


def _check_modules() -> list[str]:
    from paper_repro import checks

    return sorted(
        f"{checks.__name__}.{m.name}"
        for m in pkgutil.iter_modules(checks.__path__)
        if not m.name.startswith("_")
    )


def check_module_names() -> list[str]:
    """Short names of the check modules, as accepted by ``--only``.

    Returns
    -------
    list of str
        Sorted module names under :mod:`paper_repro.checks` (e.g. ``"dynamics"``),
        without the package prefix; modules starting with ``_`` are not checks.
    """
    return [n.rsplit(".", 1)[1] for n in _check_modules()]


def collect_claims(only: Iterable[str] | None = None, progress: bool = False) -> list[Claim]:
    """Run every check module (or the ones named in ``only``) and gather their claims.

    Parameters
    ----------
    only : iterable of str, optional
        Short names of the check modules to run (see :func:`check_module_names`);
        ``None`` runs all of them.
    progress : bool
        Show a progress bar (on stderr) while the modules run.

    Returns
    -------
    list of Claim
        The claims in module order (modules sorted by name), each module's in the
        order its ``claims()`` returns them.

    Raises
    ------
    ValueError
        If two claims share an id, or ``only`` names an unknown module.
    """
    names = _check_modules()
    if only is not None:
        wanted = set(only)
        have = check_module_names()
        unknown = wanted - set(have)
        if unknown:
            raise ValueError(
                f"unknown check module(s) {sorted(unknown)}; choose from {', '.join(have)}"
            )
        names = [n for n in names if n.rsplit(".", 1)[1] in wanted]
    iterator: Iterable[str] = names
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(names, desc="claims", unit="module")
    out: list[Claim] = []
    for name in iterator:
        out.extend(importlib.import_module(name).claims())
    seen: set[str] = set()
    for c in out:
        if c.id in seen:
            raise ValueError(f"duplicate claim id {c.id!r}")
        seen.add(c.id)
    return out


_DISTRIBUTIONS = (
    "lagproof",
    "sympy",
    "numpy",
    "scipy",
    "cvxpy",
    "clarabel",
    "scs",
    "matplotlib",
    "networkx",
    "python-flint",
)


#: Top-level ledger keys that describe the machine, not the results: ignored by
#: :func:`diff_ledgers` (and hence by ``python -m paper_repro check``).
MACHINE_SPECIFIC_KEYS = ("environment",)


def git_commit(root: Path | None = None) -> str:
    """The commit checked out in ``root``, or ``"unknown"``; never raises.

    Parameters
    ----------
    root : Path, optional
        A folder inside the work tree; default: the repository root
        (:data:`paper_repro.ROOT`).

    Returns
    -------
    str
        The output of ``git rev-parse HEAD`` (40 hex digits), or ``"unknown"`` when
        git is missing, ``root`` is not in a git work tree, or git fails or hangs.
    """
    if root is None:
        from paper_repro import ROOT

        root = ROOT
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):  # no git, no such folder, timeout
        return "unknown"
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and re.fullmatch(r"[0-9a-f]{40,64}", commit) else "unknown"


def environment() -> dict[str, str]:
    """Versions of Python and of the packages the computations depend on, and the commit.

    Returns
    -------
    dict of str to str
        ``"python"``; the installed version (or ``"not installed"``) of
        ``lagproof`` and of each key dependency: sympy, numpy, scipy, cvxpy,
        clarabel, scs, matplotlib, networkx, python-flint; ``"platform"``; and
        ``"git_commit"`` (see :func:`git_commit`).
    """
    env = {"python": platform.python_version()}
    for dist in _DISTRIBUTIONS:
        try:
            env[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            env[dist] = "not installed"
    env["platform"] = platform.platform()
    env["git_commit"] = git_commit()
    return env


def ledger_dict(claims: Sequence[Claim]) -> dict[str, Any]:
    """The ledger as a JSON-serialisable dictionary.

    Parameters
    ----------
    claims : sequence of Claim
        The claims, in the order they are to appear.

    Returns
    -------
    dict
        ``{"claims": [claim.to_dict(), ...], "environment": environment()}``.
    """
    return {"claims": [c.to_dict() for c in claims], "environment": environment()}


def diff_ledgers(
    expected: Mapping[str, Any], actual: Mapping[str, Any], *, subset: bool = False
) -> list[str]:
    """Differences between two ledgers (as loaded from ``claims.json``), claim by claim.

    The keys in :data:`MACHINE_SPECIFIC_KEYS` (the ``environment`` block) are not
    compared.  Values are compared exactly as stored in JSON (no tolerance: the
    pipeline is deterministic on one machine, and the ledger stores what it printed).

    Parameters
    ----------
    expected : mapping
        The reference ledger (the committed ``figures/claims.json``).
    actual : mapping
        The rebuilt ledger.
    subset : bool
        ``actual`` comes from some check modules only (``--only``): claims of
        ``expected`` that ``actual`` lacks, and the claims' order, are not reported.

    Returns
    -------
    list of str
        One line per difference, e.g. ``"claim thm1-eq6-line1: status, notes differ"``,
        ``"claim x: not in the committed ledger"``; empty when the ledgers agree.
    """
    out: list[str] = []
    keys = (set(expected) | set(actual)) - set(MACHINE_SPECIFIC_KEYS)
    for key in sorted(keys - {"claims"}):
        if expected.get(key) != actual.get(key):
            out.append(f"top-level key {key!r} differs")

    def by_id(ledger: Mapping[str, Any], which: str) -> dict[str, Mapping[str, Any]]:
        claims = ledger.get("claims")
        if not isinstance(claims, list) or not all(
            isinstance(c, Mapping) and "id" in c for c in claims
        ):
            out.append(f"{which} ledger: 'claims' is not a list of claims with ids")
            return {}
        return {str(c["id"]): c for c in claims}

    exp, act = by_id(expected, "committed"), by_id(actual, "rebuilt")
    for cid, claim in act.items():
        if cid not in exp:
            out.append(f"claim {cid}: not in the committed ledger")
            continue
        fields = sorted(k for k in set(claim) | set(exp[cid]) if claim.get(k) != exp[cid].get(k))
        if fields:
            out.append(f"claim {cid}: {', '.join(fields)} differ")
    if not subset:
        out += [
            f"claim {cid}: in the committed ledger, not produced" for cid in exp if cid not in act
        ]
        common = [cid for cid in act if cid in exp]
        if common != [cid for cid in exp if cid in act]:
            out.append("claims are in a different order")
    return out


def _cell(value: Any, width: int = 60) -> str:
    if value is None:
        return ""
    text = value if isinstance(value, str) else json.dumps(_jsonable(value))
    text = text.replace("|", "\\|").replace("\n", " ")
    return text if len(text) <= width else text[: width - 1] + "…"


def errata_rows(claims: Sequence[Claim | Mapping[str, Any]]) -> list[dict[str, str]]:
    """The rows of the errata table (``CLAIMS.md`` and the report site share them).

    Parameters
    ----------
    claims : sequence of Claim or mapping
        Claims, or their dictionaries as in ``claims.json``.

    Returns
    -------
    list of dict
        In ledger order, one row per claim whose status is neither ``reproduced`` nor
        ``not_checkable``: ``id``, ``paper_ref``, ``status`` and ``correction`` (the claim's
        notes — residual and proven correction — or its statement when it has none).
    """
    rows = []
    for c in claims:
        d = c if isinstance(c, Mapping) else {k: getattr(c, k) for k in _ERRATA_FIELDS}
        if d["status"] in ("reproduced", "not_checkable"):
            continue
        rows.append(
            {
                "id": d["id"],
                "paper_ref": d["paper_ref"],
                "status": d["status"],
                "correction": d.get("notes") or d["statement"],
            }
        )
    return rows


_ERRATA_FIELDS = ("id", "paper_ref", "status", "notes", "statement")


def ledger_markdown(claims: Sequence[Claim]) -> str:
    """A readable Markdown table of the ledger, with a status summary and an errata list.

    Parameters
    ----------
    claims : sequence of Claim
        The claims, in the order of the table.

    Returns
    -------
    str
        The Markdown text of ``CLAIMS.md`` (no machine-specific content, so it is
        compared byte for byte by ``python -m paper_repro check``).
    """
    counts = {s: sum(c.status == s for c in claims) for s in STATUSES}
    lines = [
        "# Claims ledger",
        "",
        "Generated by `python -m paper_repro`; every status was computed by the check named in",
        "its evidence. Do not edit by hand.",
        "",
        "| status | count |",
        "|---|---|",
        *(f"| {s} | {n} |" for s, n in counts.items() if n),
        "",
        "| id | paper ref | status | paper value | reproduced value | statement |",
        "|---|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(
            f"| `{c.id}` | {_cell(c.paper_ref, 40)} | {c.status} | {_cell(c.paper_value)} "
            f"| {_cell(c.reproduced_value)} | {_cell(c.statement, 90)} |"
        )
    errata = errata_rows(claims)
    if errata:
        lines += [
            "",
            "## Errata summary",
            "",
            "Every claim whose computed status is not `reproduced`: what is wrong and the",
            "correction that was proven (from the claim's notes).",
            "",
            "| id | paper ref | status | residual / correction |",
            "|---|---|---|---|",
        ]
        for row in errata:
            lines.append(
                f"| `{row['id']}` | {_cell(row['paper_ref'], 60)} | {row['status']} "
                f"| {_cell(row['correction'], 400)} |"
            )
    return "\n".join(lines) + "\n"


def write_ledger(claims: Sequence[Claim], outdir: Path) -> tuple[Path, Path]:
    """Write ``claims.json`` and ``CLAIMS.md`` into ``outdir`` atomically.

    Parameters
    ----------
    claims : sequence of Claim
        The claims to write.
    outdir : Path
        The folder (created if missing).

    Returns
    -------
    tuple of Path
        The paths of ``claims.json`` and ``CLAIMS.md``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    j = atomic_write_text(outdir / "claims.json", json.dumps(ledger_dict(claims), indent=2) + "\n")
    m = atomic_write_text(outdir / "CLAIMS.md", ledger_markdown(claims))
    return j, m
