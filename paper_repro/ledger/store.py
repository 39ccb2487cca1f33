"""The ledger as files: its JSON form, writing and reading it, comparing two, and provenance.

- :func:`ledger_dict`: the ledger as a JSON-serialisable dictionary, as in ``claims.json``:
  ``{"status_rules": ..., "sections": ..., "claims": [...], "choices": [...],
  "observations": [...], "not_checkable_sentences": [...], "provenance": ...,
  "sentence_map": ..., "overlap_groups": ..., "environment": {...}}``;
- :func:`write_ledger` writes ``claims.json`` and ``CLAIMS.md``
  (:func:`paper_repro.ledger.render.ledger_markdown`) atomically; :func:`load_ledger` reads
  the committed ledger back, and :func:`verdict_table` shows some of its verdicts (for the
  notebooks);
- :func:`diff_ledgers`: the differences between two ledgers, claim by claim, numbers within
  :func:`paper_repro.tolerances.ledger_rule` (what ``python -m paper_repro check`` reports);
- :func:`environment` and :func:`source_digest`: the machine that computed the ledger (not
  compared: :data:`MACHINE_SPECIFIC_KEYS`) and the code that did (compared:
  :data:`PROVENANCE_KEY`).

Which packages are hashed, which distributions are recorded, and where the committed ledger
lives come from :mod:`paper_repro.ledger.paper`.
"""

from __future__ import annotations

import functools
import json
import platform
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from lagproof._atomic import atomic_write_text
from lagproof.tolerance import Rule, compare_json
from paper_repro.ledger import paper as _paper
from paper_repro.ledger.model import KINDS, STATUS_RULES, Claim
from paper_repro.ledger.render import _cell, ledger_markdown, provenance_table
from paper_repro.ledger.rules import decision_margins

__all__ = [
    "AGGREGATE_KEYS",
    "MACHINE_SPECIFIC_KEYS",
    "PROVENANCE_KEY",
    "SOURCE_SUFFIXES",
    "diff_ledgers",
    "environment",
    "ledger_dict",
    "load_ledger",
    "source_digest",
    "verdict_table",
    "write_ledger",
]

#: Top-level ledger keys that describe the machine, not the results: ignored by
#: :func:`diff_ledgers` (and hence by ``python -m paper_repro check``).
MACHINE_SPECIFIC_KEYS = ("environment",)
#: Top-level keys computed over every claim (a ``--only`` rebuild cannot reproduce them).
AGGREGATE_KEYS = ("provenance", "overlap_groups", "sentence_map")
#: The one key of the ``environment`` block that is compared: which source made the files.
PROVENANCE_KEY = "source_sha256"


#: What the source digest covers: every file of the two packages that can change an output.
SOURCE_SUFFIXES = (".py", ".toml", ".j2", ".json", ".css", ".js", ".html")


def source_digest(packages: Sequence[Path] | None = None) -> str:
    """SHA-256 of the source that computes the outputs (``lagproof/`` and ``paper_repro/``).

    The files are hashed in sorted order of their path relative to the package's parent,
    each as ``path NUL bytes NUL``; ``__pycache__`` and hidden files are skipped.  The digest
    is recorded in the ledger's ``environment`` block and checked by
    ``python -m paper_repro check``: the committed outputs must come from the checked-out
    code (a git commit cannot say that, since the files are committed after they are made).

    Parameters
    ----------
    packages : sequence of Path, optional
        Package folders (default: the installed ``lagproof`` and ``paper_repro``).

    Returns
    -------
    str
        64 hex digits.
    """
    import hashlib

    if packages is None:
        packages = _paper.source_packages()
    h = hashlib.sha256()
    for pkg in packages:
        pkg = Path(pkg)
        files = sorted(
            p
            for p in pkg.rglob("*")
            if p.is_file()
            and p.suffix in SOURCE_SUFFIXES
            and "__pycache__" not in p.parts
            and not any(part.startswith(".") for part in p.relative_to(pkg).parts)
        )
        for f in files:
            rel = f.relative_to(pkg.parent).as_posix()
            h.update(rel.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def environment() -> dict[str, str]:
    """Versions of Python and of the packages the computations depend on, and the source.

    Returns
    -------
    dict of str to str
        ``"python"``; the installed version (or ``"not installed"``) of
        ``lagproof`` and of each key dependency: sympy, numpy, scipy, cvxpy,
        clarabel, scs, matplotlib, networkx, python-flint; ``"platform"``; and
        ``"source_sha256"`` (see :func:`source_digest`): what really produced the files.
    """
    env = {"python": platform.python_version()}
    for dist in _paper.DISTRIBUTIONS:
        try:
            env[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            env[dist] = "not installed"
    env["platform"] = platform.platform()
    env["source_sha256"] = source_digest()
    return env


def ledger_dict(claims: Sequence[Claim]) -> dict[str, Any]:
    """The ledger as a JSON-serialisable dictionary.

    Parameters
    ----------
    claims : sequence of Claim
        Everything the check modules produced (claims, choices and observations).

    Returns
    -------
    dict
        ``status_rules``, ``sections`` (key → title, in the paper's order), ``claims`` (kind
        ``"claim"`` only: the paper's claims),
        ``choices``, ``observations``, ``not_checkable_sentences``, ``provenance``
        (:func:`provenance_table`), ``sentence_map``
        (:func:`paper_repro.sentences.sentence_map_summary`: every sentence of the paper in
        one class, the counts), ``overlap_groups``
        (:func:`paper_repro.sentences.overlap_summary`) and ``environment``.
    """
    table = _paper.quote_table()
    by_kind = {k: [c.to_dict() for c in claims if c.kind == k] for k in KINDS}
    margins = decision_margins([d for k in KINDS for d in by_kind[k]])
    for d in (d for k in KINDS for d in by_kind[k]):
        if d["id"] in margins:
            d["decision_margin"], d["fragile"] = margins[d["id"]]
    return {
        "status_rules": dict(STATUS_RULES),
        "sections": dict(table.sections),
        "claims": by_kind["claim"],
        "choices": by_kind["choice"],
        "observations": by_kind["observation"],
        "not_checkable_sentences": [n.to_dict() for n in table.not_checkable],
        "provenance": provenance_table(claims),
        "sentence_map": _paper.sentence_map_summary(),
        "overlap_groups": _paper.overlap_summary(by_kind["claim"]),
        "environment": environment(),
    }


def _claim_rule(claim: str, path: str) -> Rule:
    return _paper.ledger_rule(path, claim)


def diff_ledgers(
    expected: Mapping[str, Any],
    actual: Mapping[str, Any],
    *,
    subset: bool = False,
    provenance_optional: bool = True,
) -> list[str]:
    """Differences between two ledgers (as loaded from ``claims.json``), claim by claim.

    The keys in :data:`MACHINE_SPECIFIC_KEYS` (the ``environment`` block) are not
    compared, except its :data:`PROVENANCE_KEY`.  Statuses, ids, quotes and every string
    are compared exactly; numbers by :func:`paper_repro.tolerances.ledger_rule` (they are
    stored rounded to 6 significant digits, so another machine may round the other way).

    Parameters
    ----------
    expected : mapping
        The reference ledger (the committed ``figures/claims.json``).
    actual : mapping
        The rebuilt ledger.
    subset : bool
        ``actual`` comes from some check modules only (``--only``): claims of
        ``expected`` that ``actual`` lacks, and the claims' order, are not reported.
    provenance_optional : bool
        Compare ``environment.source_sha256`` only when ``expected`` has it (``False``:
        always; a committed ledger without it is then a difference).

    Returns
    -------
    list of str
        One line per difference, e.g. ``"claim thm1-eq6-line1: status, notes differ"``,
        ``"claim x: not in the committed ledger"``; empty when the ledgers agree.
    """
    out: list[str] = []
    keys = (set(expected) | set(actual)) - set(MACHINE_SPECIFIC_KEYS)
    # choices and observations are entries like claims: compared entry by entry below
    entry_lists = {"claims", "choices", "observations"}
    for key in sorted(keys - entry_lists):
        value = actual.get(key)
        if isinstance(value, Mapping) and value.get("available") is False:
            continue  # rebuilt without the paper's text: the map cannot be compared
        if subset and key in AGGREGATE_KEYS:
            continue  # built from some modules' claims only: compared in a full check
        if expected.get(key) != actual.get(key):
            out.append(f"top-level key {key!r} differs")
    if not provenance_optional or PROVENANCE_KEY in expected.get("environment", {}):
        got = expected.get("environment", {}).get(PROVENANCE_KEY, "missing")
        want = actual.get("environment", {}).get(PROVENANCE_KEY, "missing")
        if got != want:
            out.append(
                f"environment.{PROVENANCE_KEY}: the committed files were produced by other "
                f"code (committed {got[:12]}, checked-out code {want[:12]}): run "
                "python -m paper_repro and commit its outputs"
            )

    def by_id(ledger: Mapping[str, Any], which: str) -> dict[str, Mapping[str, Any]]:
        entries: dict[str, Mapping[str, Any]] = {}
        for part in sorted(entry_lists):
            claims = ledger.get(part, [] if part != "claims" else None)
            if not isinstance(claims, list) or not all(
                isinstance(c, Mapping) and "id" in c for c in claims
            ):
                out.append(f"{which} ledger: {part!r} is not a list of entries with ids")
                continue
            entries.update({str(c["id"]): c for c in claims})
        return entries

    exp, act = by_id(expected, "committed"), by_id(actual, "rebuilt")
    for cid, claim in act.items():
        if cid not in exp:
            out.append(f"claim {cid}: not in the committed ledger")
            continue
        fields = sorted(k for k in set(claim) | set(exp[cid]) if claim.get(k) != exp[cid].get(k))
        rules = functools.partial(_claim_rule, cid)
        found = {
            k: compare_json(exp[cid].get(k), claim.get(k), rules, k, _paper.rational_rule())
            for k in fields
        }
        bad = [k for k in fields if found[k]]
        if bad:
            out.append(f"claim {cid}: {', '.join(bad)} differ")
            out += [f"  {m}" for k in bad for m in found[k][:5]]
    if not subset:
        out += [
            f"claim {cid}: in the committed ledger, not produced" for cid in exp if cid not in act
        ]
        common = [cid for cid in act if cid in exp]
        if common != [cid for cid in exp if cid in act]:
            out.append("claims are in a different order")
    return out


def load_ledger(path: Path | str | None = None) -> dict[str, Any]:
    """The committed ledger (``figures/claims.json``) as written by :func:`write_ledger`.

    Parameters
    ----------
    path : Path or str, optional
        Default: ``figures/claims.json`` of this repository.

    Returns
    -------
    dict
        The parsed JSON (see :func:`ledger_dict`).
    """
    p = Path(path) if path is not None else _paper.ledger_path()
    return json.loads(p.read_text(encoding="utf-8"))


def verdict_table(ids: Sequence[str], ledger: Mapping[str, Any] | None = None) -> str:
    """A Markdown table of the ledger's verdicts for the claims a notebook discusses.

    Notebooks show these verdicts from the committed ledger rather than recomputing them, so
    what a reader sees there is what ``figures/CLAIMS.md`` and the report site say.

    Parameters
    ----------
    ids : sequence of str
        Claim ids, in the order to show (claims, choices or observations).
    ledger : mapping, optional
        A loaded ledger (default: :func:`load_ledger`).

    Returns
    -------
    str
        ``| claim | status | reason |`` rows.

    Raises
    ------
    KeyError
        If an id is not in the ledger (the message names it).
    """
    ledger = ledger if ledger is not None else load_ledger()
    entries = {
        c["id"]: c for part in ("claims", "choices", "observations") for c in ledger.get(part, [])
    }
    missing = [i for i in ids if i not in entries]
    if missing:
        raise KeyError(f"not in the ledger: {missing}")
    lines = ["| claim | status | reason |", "|---|---|---|"]
    for i in ids:
        c = entries[i]
        status = c["status"] if c.get("kind", "claim") == "claim" else c["kind"]
        lines.append(f"| `{i}` | {status} | {_cell(c.get('reason', ''), 200)} |")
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
