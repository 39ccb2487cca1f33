"""Sweep results on disk: a task's row, the parquet files, resume checks (:mod:`lagproof.sweep`).

Holds the results table (one row per task: inputs, outputs, timings, worker, package
version, or the error of a failed task; :func:`_row`, :func:`_schema`), its atomic writer
(:func:`_write_table`), and what makes a folder resumable: :func:`read_results`, the
``sweep.json`` marker naming the spec (:func:`spec_digest`, :func:`_check_marker`), the
check of ``parts/`` (:func:`_check_parts`) and :func:`reverified`, which keeps a recorded
row only when it is consistent and its proof (a certify task's certificate of Theorem 1's
``Φ > 0``) re-checks exactly.  No equation of the paper is computed here.

Results are written incrementally -- ``DIR/parts/part-*.parquet``, one file per batch of
finished tasks, each written atomically -- and consolidated into ``DIR/results.parquet``.
Rerunning with the same ``DIR`` skips every task that already has a row (finished or
failed), so an interrupted sweep resumes and never duplicates a task.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lagproof.numbers import read_input
from lagproof.sweep_tasks import _certify_problem, _json_default

__all__ = [
    "MARKER_FORMAT",
    "OWNED",
    "SweepResumeError",
    "read_results",
    "reverified",
    "spec_digest",
]

_INPUT_COLS = ("task", "graph", "N", "p", "n_pinned", "graph_seed", "gains", "gain_scale", "law")


#: What a sweep writes in its output folder (``--out`` may hold nothing else).
OWNED = ("results.parquet", "parts/", "sweep.json")


#: A result placeholder: :func:`_row` of it gives a task's input columns (for re-checking).
_PLACEHOLDER = {
    "key": "",
    "ok": True,
    "outputs": "{}",
    "error": "",
    "wall_seconds": 0.0,
    "cpu_seconds": 0.0,
    "worker": "",
    "version": "",
    "finished": 0.0,
}


def _row(task: dict, res: dict) -> dict:
    inputs = {k: v for k, v in task.items() if k != "base"}
    row = {k: (None if task[k] is None else task[k]) for k in _INPUT_COLS}
    row = {k: (str(v) if k == "law" and v is not None else v) for k, v in row.items()}
    for k in ("p", "gain_scale"):
        row[k] = None if row[k] is None else float(row[k])
    out = json.loads(res["outputs"])
    return {
        "key": res["key"],
        **row,
        "status": "done" if res["ok"] else "failed",
        "inputs": json.dumps(inputs, sort_keys=True, default=_json_default),
        "outputs": res["outputs"],
        "result": None if not res["ok"] else str(out.get("status", "")),
        "error": res["error"],
        "wall_seconds": float(res["wall_seconds"]),
        "cpu_seconds": float(res["cpu_seconds"]),
        "worker": res["worker"],
        "version": res["version"],
        "finished": float(res["finished"]),
    }


def _schema() -> Any:
    import pyarrow as pa

    s, f, i = pa.string(), pa.float64(), pa.int64()
    return pa.schema(
        [
            ("key", s),
            ("task", s),
            ("graph", s),
            ("N", i),
            ("p", f),
            ("n_pinned", i),
            ("graph_seed", i),
            ("gains", s),
            ("gain_scale", f),
            ("law", s),
            ("status", s),
            ("inputs", s),
            ("outputs", s),
            ("result", s),
            ("error", s),
            ("wall_seconds", f),
            ("cpu_seconds", f),
            ("worker", s),
            ("version", s),
            ("finished", f),
        ]
    )


def _write_table(rows: Sequence[dict], target: Path) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from lagproof._atomic import atomic_path

    schema = _schema()
    table = pa.Table.from_pylist(list(rows), schema=schema)
    # a fresh temporary name (mkstemp, O_EXCL): never a path planted in the folder
    with atomic_path(target) as tmp:
        pq.write_table(table, tmp)
    return target


def reverified(row: dict, task: dict) -> bool:
    """Whether a recorded row may be kept on resume without recomputing it.

    Nothing read back is trusted: the row's input columns must be exactly those of the
    current spec's task with its key, its status columns must agree with its outputs,
    and a row that claims a proof is kept only when that proof re-checks exactly — a
    certify row's certificate against the task's own problem, with the margins, N and
    status the row reports; a synthesize row that claims a proof is always recomputed
    (its certificate is not stored).  Rows of simulation tasks (numbers that only a rerun
    could confirm) are kept when consistent.

    Parameters
    ----------
    row : dict
        A row as read from the folder.
    task : dict
        The task of the current spec with the row's key.

    Returns
    -------
    bool
        ``False``: the row is dropped and its task recomputed.
    """
    expected = _row(task, _PLACEHOLDER)
    if any(row.get(k) != expected[k] for k in ("task", *_INPUT_COLS[1:], "inputs")):
        return False
    try:
        out = json.loads(row.get("outputs") or "{}")
    except (TypeError, ValueError):
        return False
    if not isinstance(out, dict):
        return False
    claims_proof = bool(out.get("proven")) or row.get("result") == "proven"
    if row.get("status") == "failed":
        return out == {} and row.get("result") is None and bool(row.get("error"))
    if (
        row.get("status") != "done"
        or row.get("error")
        or row.get("result") != str(out.get("status", ""))
    ):
        return False
    kind = task.get("task")
    if kind == "synthesize":
        return not claims_proof
    if kind != "certify":
        return True
    if not claims_proof:
        # a certify row without a proof says so consistently; nothing to re-check
        return out.get("proven") is False and out.get("certificate") is None
    from lagproof.certify import Certificate, check_certificate
    from lagproof.certify.feasible import FEASIBILITY_ROUTES

    try:
        cert = Certificate.from_json(out["certificate"])
        ok = check_certificate(cert, expected=_certify_problem(task)).valid
    except Exception:  # a damaged or forged certificate is not a proof
        return False
    allowed = {
        "status",
        "proven",
        "route",
        "margin_lower_bound",
        "P_lower_bound",
        "N_agents",
        "certificate",
    }
    return (
        ok
        and set(out) == allowed
        and out["status"] == "proven"
        and out["proven"] is True
        and isinstance(out["route"], str)
        and out["route"].split("(", 1)[0] in FEASIBILITY_ROUTES
        and out["margin_lower_bound"] == float(cert.margin_lower_bound)
        and out["P_lower_bound"] == float(cert.P_lower_bound)
        and out["N_agents"] == cert.problem.N
    )


class SweepResumeError(ValueError):
    """A sweep folder that cannot be resumed (damaged, foreign or forged); says how to recover."""


#: Format of the folder's ``sweep.json`` (which spec the folder belongs to).
MARKER_FORMAT = "lagproof-sweep-1"


def spec_digest(keys: Sequence[str]) -> str:
    """SHA-256 of a spec's sorted task keys: which sweep a folder belongs to.

    Parameters
    ----------
    keys : sequence of str

    Returns
    -------
    str
    """
    return hashlib.sha256("\n".join(sorted(set(keys))).encode()).hexdigest()


def read_results(outdir: Path | str, keys: Sequence[str] | None = None) -> list[dict]:
    """Every row recorded in ``outdir`` (``results.parquet`` and part files), one per key.

    Parameters
    ----------
    outdir : path-like
        A sweep's output directory (may hold neither file yet).
    keys : sequence of str, optional
        The task keys of the current spec: a row with another key (or none) makes the
        folder foreign or damaged.

    Returns
    -------
    list of dict
        The rows (as from :func:`run_task`), the first found per ``key`` (consolidated
        results before part files), sorted by ``finished`` time; empty when nothing is
        recorded.

    Raises
    ------
    SweepResumeError
        A file that is not a readable results table of this format, a row without a key,
        or (with ``keys``) a row of another spec; the message names the file and the fix.
    """
    import pyarrow.parquet as pq

    outdir = Path(outdir)
    rows: dict[str, dict] = {}
    files = []
    if (outdir / "results.parquet").exists():
        files.append(outdir / "results.parquet")
    files += (
        sorted((outdir / "parts").glob("part-*.parquet")) if (outdir / "parts").exists() else []
    )
    want = set(_schema().names)
    allowed = None if keys is None else set(keys)
    for f in files:
        if f.is_symlink() or not f.is_file():
            raise SweepResumeError(f"{f}: not a regular file; remove it or use another --out")
        try:
            table = pq.read_table(f)
        except Exception as exc:  # pyarrow raises several types for damaged files
            raise SweepResumeError(
                f"{f}: not a readable results table ({type(exc).__name__}: {exc}); delete it "
                "to recompute the tasks it held, or use another --out"
            ) from exc
        if set(table.column_names) != want:
            raise SweepResumeError(
                f"{f}: columns {sorted(table.column_names)} are not those of a lagproof sweep; "
                "delete it or use another --out"
            )
        for r in table.to_pylist():
            key = r.get("key")
            if not isinstance(key, str) or not key:
                raise SweepResumeError(
                    f"{f}: a row without a task key (damaged or edited); delete the file to "
                    "recompute its tasks"
                )
            if allowed is not None and key not in allowed:
                raise SweepResumeError(
                    f"{f}: row {key} is not a task of this spec (a folder of another sweep); "
                    "use another --out"
                )
            rows.setdefault(key, r)
    return sorted(rows.values(), key=lambda r: r["finished"] or 0.0)


def _check_parts(parts: Path) -> None:
    """``parts/`` may hold only this format's part files (regular files, no links)."""
    if parts.is_symlink() or (parts.exists() and not parts.is_dir()):
        raise SweepResumeError(f"{parts} is not a plain folder; remove it or use another --out")
    if not parts.is_dir():
        return
    for p in parts.iterdir():
        if (
            p.is_symlink()
            or not p.is_file()
            or not (
                (p.name.startswith("part-") and p.name.endswith(".parquet"))
                or p.name.startswith(".")
            )
        ):
            raise SweepResumeError(
                f"{p}: not a part file of this sweep (links and other files are never read or "
                "deleted); remove it or use another --out"
            )


def _check_marker(outdir: Path, name: str, digest: str) -> None:
    """Refuse a folder of another spec; write the marker of this one (atomically)."""
    from lagproof._atomic import atomic_write_text

    marker = outdir / "sweep.json"
    if marker.exists() or marker.is_symlink():
        if marker.is_symlink() or not marker.is_file():
            raise SweepResumeError(f"{marker}: not a regular file; remove it or use another --out")
        try:
            d = json.loads(read_input(marker).decode("utf-8"))
            ok = isinstance(d, dict) and d.get("format") == MARKER_FORMAT
        except (ValueError, UnicodeDecodeError):
            ok = False
        if not ok:
            raise SweepResumeError(
                f"{marker}: not a lagproof sweep marker (damaged); use another --out"
            )
        if d.get("spec_sha256") != digest:
            raise SweepResumeError(
                f"{outdir} holds results of sweep {d.get('spec')!r}, another spec than "
                f"{name!r} (spec hash {str(d.get('spec_sha256'))[:12]} vs {digest[:12]}); "
                "use another --out"
            )
        return
    if (outdir / "results.parquet").exists() or any((outdir / "parts").glob("*.parquet")):
        raise SweepResumeError(
            f"{outdir} holds sweep results without a sweep.json marker (another or an older "
            "sweep); use another --out"
        )
    outdir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(
        marker,
        json.dumps({"format": MARKER_FORMAT, "spec": name, "spec_sha256": digest}, indent=1) + "\n",
    )
