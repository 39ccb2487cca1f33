"""Compare a freshly rebuilt output folder with the committed ``figures/``.

``python -m paper_repro check`` rebuilds every figure and the ledger into a
temporary folder and calls :func:`compare_outputs` on it and ``figures/``.
What is compared, and how:

* every file by its rule in :mod:`paper_repro.tolerances` (one table): CSV cell by cell,
  numbers within the column's declared tolerance and text exactly; any other data file
  byte for byte;
* ``.npz`` archives: array by array (names, dtypes, shapes, values; NaN equal to
  NaN), because ``numpy.savez`` stamps the archive members with the current time,
  so two identical saves differ in bytes;
* ``claims.json``: claim by claim with :func:`paper_repro.ledger.diff_ledgers` (statuses,
  text and structure exactly, numbers by :data:`paper_repro.tolerances.LEDGER_RULES`),
  ignoring the machine-specific part of the ``environment`` block (Python and package
  versions, platform) but not its ``source_sha256``: the committed files must have been
  produced by the code that is checked out; ``CLAIMS.md`` exactly (it holds no
  machine-specific content);
* ``.png`` and ``.pdf``: only that each exists and is not empty.  Their bytes
  depend on the rasteriser, FreeType and zlib builds and the fonts of the
  machine, not only on the code and the data, so a byte comparison would fail
  across machines for no reason; the data they plot is compared instead.

Hidden files (names starting with ``.``, e.g. staging folders) are ignored.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lagproof.tolerance import compare_csv
from paper_repro.ledger import diff_ledgers
from paper_repro.tolerances import IMAGE_SUFFIXES, column_rule, rule_for_file

__all__ = [
    "IMAGE_SUFFIXES",
    "LEDGER_FILES",
    "Difference",
    "compare_file",
    "compare_outputs",
]

#: The ledger's files.
LEDGER_FILES = ("claims.json", "CLAIMS.md")


@dataclass(frozen=True)
class Difference:
    """One way in which the committed folder differs from the rebuilt one.

    Parameters
    ----------
    name : str
        File name (relative to the compared folders).
    kind : str
        ``"missing"`` (rebuilt, not committed), ``"extra"`` (committed, not
        produced by the pipeline), ``"empty"`` (a committed image with no bytes)
        or ``"content"``.
    details : tuple of str
        What differs (for the ledger: one line per claim id).
    """

    name: str
    kind: str
    details: tuple[str, ...] = ()

    def __str__(self) -> str:
        head = {
            "missing": "missing (produced by the pipeline, not committed)",
            "extra": "extra (committed, not produced by the pipeline)",
            "empty": "empty file",
            "content": "differs",
        }.get(self.kind, self.kind)
        return "\n".join([f"{self.name}: {head}", *(f"    {d}" for d in self.details)])


def _first_text_difference(a: bytes, b: bytes) -> str:
    """Where two texts first differ, with the differing part of the line (not a prefix)."""
    la, lb = a.splitlines(), b.splitlines()
    for k, (x, y) in enumerate(zip(la, lb, strict=False), start=1):
        if x != y:
            i = next(
                (j for j, (p, q) in enumerate(zip(x, y, strict=False)) if p != q),
                min(len(x), len(y)),
            )
            lo = max(0, i - 20)
            return (
                f"line {k}, from character {i + 1}: committed {x[lo : i + 60]!r}, "
                f"rebuilt {y[lo : i + 60]!r} (tolerance: exact)"
            )
    return f"committed has {len(la)} lines, rebuilt {len(lb)} (tolerance: exact)"


def _npz_differences(expected: Path, actual: Path) -> list[str]:
    with np.load(expected, allow_pickle=False) as e, np.load(actual, allow_pickle=False) as a:
        out = [f"array {k!r} only in the rebuilt file" for k in sorted(set(a) - set(e))]
        out += [f"array {k!r} only in the committed file" for k in sorted(set(e) - set(a))]
        for k in sorted(set(a) & set(e)):
            x, y = e[k], a[k]
            if x.dtype != y.dtype or x.shape != y.shape:
                out.append(f"array {k!r}: committed {x.dtype}{x.shape}, rebuilt {y.dtype}{y.shape}")
            elif not np.array_equal(x, y, equal_nan=x.dtype.kind in "fc"):
                out.append(f"array {k!r}: values differ")
    return out


def compare_file(expected: Path, actual: Path, *, ledger_subset: bool = False) -> list[str]:
    """Compare one committed file with its rebuilt version.

    Parameters
    ----------
    expected : Path
        The committed file (must exist).
    actual : Path
        The rebuilt file (must exist).
    ledger_subset : bool
        For ``claims.json``: the rebuilt ledger comes from some check modules only
        (see :func:`paper_repro.ledger.diff_ledgers`).

    Returns
    -------
    list of str
        What differs, briefly; empty when the files agree (images: always empty).
    """
    expected, actual = Path(expected), Path(actual)
    suffix = actual.suffix.lower()
    if suffix in IMAGE_SUFFIXES:
        return []
    if actual.name == "claims.json":
        try:
            exp = json.loads(expected.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as err:
            return [f"committed ledger is not valid JSON: {err}"]
        act = json.loads(actual.read_text(encoding="utf-8"))
        if not isinstance(exp, dict):
            return ["committed ledger is not a JSON object"]
        return diff_ledgers(exp, act, subset=ledger_subset)
    if suffix == ".npz":
        try:
            return _npz_differences(expected, actual)
        except (OSError, ValueError) as err:  # not a readable archive
            return [f"cannot read as .npz: {err}"]
    a, b = expected.read_bytes(), actual.read_bytes()
    if a == b:
        return []
    rule = rule_for_file(actual.name)
    if suffix == ".csv" and rule is not None:
        try:
            ta, tb = a.decode("utf-8"), b.decode("utf-8")
        except UnicodeDecodeError:
            return [_first_text_difference(a, b)]
        return [str(m) for m in compare_csv(ta, tb, lambda col: column_rule(rule, col))]
    return [_first_text_difference(a, b)]


def _files(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")}


def compare_outputs(
    expected: Path,
    actual: Path,
    *,
    names: Iterable[str] | None = None,
    complete: bool = True,
    ledger_subset: bool = False,
) -> list[Difference]:
    """Compare the committed folder ``expected`` with the rebuilt folder ``actual``.

    Parameters
    ----------
    expected : Path
        The committed outputs (``figures/`` or a copy of it).
    actual : Path
        The rebuilt outputs.
    names : iterable of str, optional
        The files to compare (names in ``actual``); default: every file of ``actual``.
    complete : bool
        ``actual`` holds everything the pipeline produces, so a file of
        ``expected`` absent from ``actual`` is reported as ``"extra"``.  Use
        ``False`` when only some targets were rebuilt.
    ledger_subset : bool
        The rebuilt ledger comes from some check modules only: ``CLAIMS.md`` is not
        compared and claims absent from the rebuild are not reported.

    Returns
    -------
    list of Difference
        Sorted by file name; empty when ``expected`` matches ``actual``.

    Raises
    ------
    NotADirectoryError
        If ``expected`` or ``actual`` is not a folder.
    """
    expected, actual = Path(expected), Path(actual)
    for label, folder in (("expected", expected), ("actual", actual)):
        if not folder.is_dir():
            raise NotADirectoryError(f"{label}: {folder} is not a folder")
    rebuilt = _files(actual) if names is None else set(names)
    committed = _files(expected)
    out: list[Difference] = []
    for name in sorted(rebuilt):
        if ledger_subset and name == "CLAIMS.md":
            continue
        if name not in committed:
            out.append(Difference(name, "missing"))
        elif Path(name).suffix.lower() in IMAGE_SUFFIXES:
            if (expected / name).stat().st_size == 0:
                out.append(Difference(name, "empty"))
        else:
            details = compare_file(expected / name, actual / name, ledger_subset=ledger_subset)
            if details:
                out.append(Difference(name, "content", tuple(details)))
    if complete:
        out += [Difference(name, "extra") for name in sorted(committed - rebuilt)]
    return sorted(out, key=lambda d: d.name)
