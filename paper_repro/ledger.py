"""The claims ledger: every claim of the paper, what was computed, and a computed status.

This module owns the ledger.  Claims are produced by *check modules* in
:mod:`paper_repro.checks`; each such module defines a function ``claims()``
returning a list of :class:`Claim`.  A status is never typed in: a check
module obtains it from a computation (usually through :func:`verdict`).

The ledger is serialised as ``{"claims": [...], "environment": {...}}``
(``python -m paper_repro claims --json``) and written to
``figures/claims.json`` and ``figures/CLAIMS.md`` by ``python -m paper_repro``.
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import platform
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from lagproof._atomic import atomic_write_text

__all__ = [
    "SCOPE_KINDS",
    "STATUSES",
    "Claim",
    "Reading",
    "collect_claims",
    "environment",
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
    """One reading of an ambiguous claim: a name, the computed value, its status."""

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


def collect_claims(only: Iterable[str] | None = None, progress: bool = False) -> list[Claim]:
    """Run every check module (or the ones named in ``only``) and gather their claims.

    Raises
    ------
    ValueError
        If two claims share an id, or ``only`` names an unknown module.
    """
    names = _check_modules()
    if only is not None:
        wanted = set(only)
        unknown = wanted - {n.rsplit(".", 1)[1] for n in names}
        if unknown:
            raise ValueError(f"unknown check module(s): {sorted(unknown)}; have {names}")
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


def environment() -> dict[str, str]:
    """Versions of Python and of the packages the computations depend on."""
    env = {"python": platform.python_version()}
    for dist in _DISTRIBUTIONS:
        try:
            env[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            env[dist] = "not installed"
    return env


def ledger_dict(claims: Sequence[Claim]) -> dict[str, Any]:
    """The ledger as a JSON-serialisable dictionary."""
    return {"claims": [c.to_dict() for c in claims], "environment": environment()}


def _cell(value: Any, width: int = 60) -> str:
    if value is None:
        return ""
    text = value if isinstance(value, str) else json.dumps(_jsonable(value))
    text = text.replace("|", "\\|").replace("\n", " ")
    return text if len(text) <= width else text[: width - 1] + "…"


def ledger_markdown(claims: Sequence[Claim]) -> str:
    """A readable Markdown table of the ledger, with a status summary and an errata list."""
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
    errata = [c for c in claims if c.status not in ("reproduced", "not_checkable")]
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
        for c in errata:
            lines.append(
                f"| `{c.id}` | {_cell(c.paper_ref, 60)} | {c.status} "
                f"| {_cell(c.notes or c.statement, 400)} |"
            )
    return "\n".join(lines) + "\n"


def write_ledger(claims: Sequence[Claim], outdir: Path) -> tuple[Path, Path]:
    """Write ``claims.json`` and ``CLAIMS.md`` into ``outdir`` atomically."""
    outdir.mkdir(parents=True, exist_ok=True)
    j = atomic_write_text(outdir / "claims.json", json.dumps(ledger_dict(claims), indent=2) + "\n")
    m = atomic_write_text(outdir / "CLAIMS.md", ledger_markdown(claims))
    return j, m
