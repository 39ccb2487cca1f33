"""Sweep results on disk: a task's row, the parquet files, resume checks (:mod:`lagproof.sweep`).

Holds the results table (one row per task: inputs, outputs, timings, worker, package
version, or the error of a failed task; typed columns, :data:`RESULT_COLUMNS`, :func:`_row`,
:func:`_schema`; the schema metadata of :func:`file_metadata`), its atomic writer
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
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from lagproof.numbers import read_input
from lagproof.sweep_spec import PARAMETERS
from lagproof.sweep_tasks import _certify_problem

__all__ = [
    "MARKER_FORMAT",
    "OWNED",
    "RESULTS_FORMAT",
    "RESULT_COLUMNS",
    "SweepResumeError",
    "file_metadata",
    "read_results",
    "reverified",
    "spec_digest",
]

#: ``format`` in the schema metadata of every results file this version writes.
RESULTS_FORMAT = "lagproof-sweep-results-2"

_MED = " (simulate: the run's; montecarlo: the median over replicas)"

#: Columns of ``results.parquet`` (and of the part files), in order: name ->
#: (type, unit, meaning).  Types: ``str``, ``int`` (int64), ``float`` (float64), ``bool``,
#: ``float[][]`` (list<list<float64>>, agents x joints), ``gains`` (struct of K1, K2,
#: beta as list<list<string>>, exact ``"p/q"``).  Unit and meaning travel with the file
#: (field metadata).  A column a task kind does not fill is null in its rows; a failed
#: task fills none of the outputs.  Exact rationals are strings ``"p/q"`` (``*_exact``),
#: beside their nearest double.
RESULT_COLUMNS: dict[str, tuple[str, str, str]] = {
    "key": ("str", "", "task hash: SHA-256 (16 hex digits) of the task's inputs, base "
            "scenario included (the resume key)"),
    # inputs (the task's parameters, lagproof.sweep_spec.PARAMETERS)
    "task": ("str", "", "certify, synthesize, simulate or montecarlo"),
    "graph": ("str", "", "graph family: base, random, chain or ring"),
    "N": ("int", "agents", "agents of the task's graph (the base scenario's for graph = base)"),
    "p": ("float", "", "edge probability of a random graph (null: min(0.3, 3/N) or not random)"),
    "n_pinned": ("int", "agents", "agents pinned to the leader (random graphs)"),
    "graph_seed": ("int", "", "seed of the random graph (null: not random)"),
    "gains": ("str", "", "base (the base scenario's per-joint gains) or scaled (to the graph)"),
    "gain_scale": ("float", "", "factor on K1, K2 and beta of law (3)"),
    "law": ("str", "", "the law asked for (a registered name; null: the scenario's [law])"),
    "horizon": ("float", "s", "simulated time (simulate, montecarlo)"),
    "replicas": ("int", "replicas", "Monte Carlo replicas (montecarlo)"),
    "family": ("str", "", "synthesis gain family, scalar or per-joint (synthesize)"),
    "starts": ("int", "", "synthesis pattern-search starts (synthesize)"),
    "max_evals": ("int", "", "synthesis budget of margin solves (synthesize)"),
    "seed": ("int", "", "the task's seed (synthesize, simulate, montecarlo)"),
    "arms": ("str", "", "arm parameters: base (the base scenario's, repeated cyclically)"),
    # verdict
    "status": ("str", "", "done (outputs recorded) or failed (see error)"),
    "result": ("str", "", "the task's verdict: certify proven, infeasible or unknown; "
               "synthesize proven or not_proven; simulate ok, not_settled, diverged or "
               "failed; montecarlo done (null: failed)"),
    "error": ("str", "", "why the task failed (message and traceback tail; empty: done)"),
    # outputs
    "N_agents": ("int", "agents", "agents of the network the task ran"),
    "proven": ("bool", "", "certify: Theorem 1's Phi > 0 (and P > 0, Q > 0) proven exactly; "
               "synthesize: the best gains' joint margin certified exactly"),
    "route": ("str", "", "certify: the feasibility route whose candidate P was certified"),
    "margin_lower_bound": ("float", "", "certify: proven bound lambda_min(Phi(P)) > "
                           "margin_lower_bound (nearest double)"),
    "margin_lower_bound_exact": ("str", "", "certify: margin_lower_bound, exact rational p/q"),
    "P_lower_bound": ("float", "", "certify: proven bound lambda_min(P) > P_lower_bound "
                      "(nearest double)"),
    "P_lower_bound_exact": ("str", "", "certify: P_lower_bound, exact rational p/q"),
    "certificate": ("str", "", "certify: the exact certificate (lagproof-certificate-1 JSON; "
                    "python -m lagproof certify --check reads it; re-checked on resume)"),
    "reference_certified": ("float", "", "synthesize: certified joint margin of the task's "
                            "gains (nearest double)"),
    "reference_certified_exact": ("str", "", "synthesize: reference_certified, exact p/q"),
    "best_certified": ("float", "", "synthesize: certified joint margin of the best gains "
                       "(nearest double)"),
    "best_certified_exact": ("str", "", "synthesize: best_certified, exact p/q"),
    "ratio": ("float", "", "synthesize: best_certified / reference_certified"),
    "best_K1": ("float[][]", "", "synthesize: best K1 of law (3), agents x joints (doubles)"),
    "best_K2": ("float[][]", "", "synthesize: best K2 of law (3), agents x joints (doubles)"),
    "best_beta": ("float[][]", "", "synthesize: best beta of law (3), agents x joints "
                  "(doubles)"),
    "best_gains_exact": ("gains", "", "synthesize: best K1, K2, beta, agents x joints, exact "
                         "rationals p/q"),
    "law_used": ("str", "", "simulate, montecarlo: the law run (registered name, "
                 "lagproof.laws)"),
    "residual_q": ("float", "rad", "max |q_i - q0| over the final residual window" + _MED),
    "residual_dq": ("float", "rad/s", "simulate: max |dq_i/dt - dq0/dt| over the final "
                    "residual window"),
    "settling_time": ("float", "s", "worst settling time (inf: not settled)" + _MED),
    "chattering_tv": ("float", "N m/s", "mean torque total variation per second, final "
                      "window" + _MED),
    "chattering_hf": ("float", "", "simulate: mean share of torque energy above f_cut"),
    "peak_torque": ("float", "N m", "max |tau_ij| over the run" + _MED),
    "n_ok": ("int", "replicas", "montecarlo: replicas that settled"),
    "n_not_settled": ("int", "replicas", "montecarlo: replicas that did not settle"),
    "n_diverged": ("int", "replicas", "montecarlo: replicas that diverged"),
    "n_failed": ("int", "replicas", "montecarlo: replicas that failed"),
    # how it ran
    "wall_seconds": ("float", "s", "wall time of the task on its worker"),
    "cpu_seconds": ("float", "s", "CPU time of the task on its worker"),
    "worker": ("str", "", "host:pid of the worker process (empty: the worker died)"),
    "version": ("str", "", "lagproof version that ran the task"),
    "finished": ("str", "ISO 8601 UTC", "when the task finished, e.g. "
                 "2026-01-31T12:00:00.000000+00:00"),
}  # fmt: skip

_INPUT_COLS = tuple(PARAMETERS)
_COLS = tuple(RESULT_COLUMNS)
#: The verdict and the outputs of a task (null in a failed task's row).
_OUTPUT_COLS = ("result", *_COLS[_COLS.index("N_agents") : _COLS.index("wall_seconds")])
_METRICS = ("residual_q", "settling_time", "chattering_tv", "peak_torque")
#: The output columns each kind of task fills (every other output column is null).
_TASK_OUTPUTS = {
    "certify": {"result", "N_agents", "proven", "route", "certificate"}
    | {f"{m}{x}" for m in ("margin_lower_bound", "P_lower_bound") for x in ("", "_exact")},
    "synthesize": {"result", "N_agents", "proven", "ratio", "best_gains_exact"}
    | {f"{m}{x}" for m in ("reference_certified", "best_certified") for x in ("", "_exact")}
    | {"best_K1", "best_K2", "best_beta"},
    "simulate": {"result", "N_agents", "law_used", "residual_dq", "chattering_hf", *_METRICS},
    "montecarlo": {"result", "N_agents", "law_used", *_METRICS}
    | {"n_ok", "n_not_settled", "n_diverged", "n_failed"},
}


#: What a sweep writes in its output folder (``--out`` may hold nothing else).
OWNED = ("results.parquet", "parts/", "sweep.json")


#: A result placeholder: :func:`_row` of it gives a task's input columns (for re-checking).
_PLACEHOLDER = {
    "key": "",
    "ok": True,
    "outputs": {},
    "error": "",
    "wall_seconds": 0.0,
    "cpu_seconds": 0.0,
    "worker": "",
    "version": "",
    "finished": "",
}


def _inputs(task: Mapping) -> dict:
    """A task's input columns: its parameters, typed as :data:`RESULT_COLUMNS` says."""
    row = {k: task.get(k) for k in _INPUT_COLS}
    if row["law"] is not None:
        row["law"] = str(row["law"])
    for k in ("p", "gain_scale", "horizon"):
        row[k] = None if row[k] is None else float(row[k])
    return row


def _row(task: dict, res: dict) -> dict:
    """The results row of a task and its :func:`~lagproof.sweep_tasks.run_task` result."""
    out = dict(res["outputs"])
    verdict = out.pop("status", "")
    unknown = set(out) - set(_OUTPUT_COLS)
    if unknown:  # a task of this package wrote an output no column holds
        raise ValueError(f"task outputs {sorted(unknown)} are not result columns")
    return {
        "key": res["key"],
        **_inputs(task),
        "status": "done" if res["ok"] else "failed",
        "result": None if not res["ok"] else str(verdict),
        "error": res["error"],
        **{c: out.get(c) for c in _OUTPUT_COLS if c != "result"},
        "wall_seconds": float(res["wall_seconds"]),
        "cpu_seconds": float(res["cpu_seconds"]),
        "worker": res["worker"],
        "version": res["version"],
        "finished": res["finished"],
    }


def _arrow_type(kind: str) -> Any:
    import pyarrow as pa

    matrix = lambda t: pa.list_(pa.list_(t))  # noqa: E731
    return {
        "str": pa.string(),
        "int": pa.int64(),
        "float": pa.float64(),
        "bool": pa.bool_(),
        "float[][]": matrix(pa.float64()),
        "gains": pa.struct([(k, matrix(pa.string())) for k in ("K1", "K2", "beta")]),
    }[kind]


def _schema(metadata: Mapping[str, str] | None = None) -> Any:
    """The results table's schema: :data:`RESULT_COLUMNS`, each field with its unit/meaning."""
    import pyarrow as pa

    fields = [
        pa.field(name, _arrow_type(kind), metadata={"unit": unit, "description": what})
        for name, (kind, unit, what) in RESULT_COLUMNS.items()
    ]
    return pa.schema(fields, metadata=dict(metadata) if metadata else None)


def _package_version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return ""


def file_metadata(spec: str, digest: str) -> dict[str, str]:
    """The schema metadata of a results file: format, spec, versions, when written.

    Parameters
    ----------
    spec : str
        The sweep spec's name.
    digest : str
        :func:`spec_digest` of its task keys (as in ``sweep.json``).

    Returns
    -------
    dict of str
        ``format`` (:data:`RESULTS_FORMAT`), ``spec``, ``spec_sha256``,
        ``lagproof_version``, ``numpy_version``, ``pyarrow_version``, ``dask_version``,
        ``distributed_version`` (of the process writing the file; each row's ``version``
        is the lagproof of its worker) and ``written`` (ISO 8601 UTC).
    """
    from lagproof.sweep_tasks import _version, utc_now

    return {
        "format": RESULTS_FORMAT,
        "spec": spec,
        "spec_sha256": digest,
        "lagproof_version": _version(),
        **{f"{p}_version": _package_version(p) for p in ("numpy", "pyarrow", "dask")},
        "distributed_version": _package_version("distributed"),
        "written": utc_now(),
    }


def _write_table(rows: Sequence[dict], target: Path, spec: str, digest: str) -> Path:
    """Write ``rows`` (of :func:`_row`) atomically as a results file of ``spec``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from lagproof._atomic import atomic_path

    schema = _schema(file_metadata(spec, digest))
    table = pa.Table.from_pylist(list(rows), schema=schema)
    # a fresh temporary name (mkstemp, O_EXCL): never a path planted in the folder
    with atomic_path(target) as tmp:
        pq.write_table(table, tmp)
    return target


def reverified(row: dict, task: dict) -> bool:
    """Whether a recorded row may be kept on resume without recomputing it.

    Nothing read back is trusted: the row's input columns must be exactly those of the
    current spec's task with its key, its status columns must agree with its outputs,
    it may fill only the output columns of its kind of task, and a row that claims a
    proof is kept only when that proof re-checks exactly — a certify row's certificate
    against the task's own problem, with the margins (exact and double), N and verdict
    the row reports; a synthesize row that claims a proof is always recomputed (its
    certificate is not stored).  Rows of simulation tasks (numbers that only a rerun
    could confirm) are kept when consistent.

    Parameters
    ----------
    row : dict
        A row as read from the folder (:func:`read_results`).
    task : dict
        The task of the current spec with the row's key.

    Returns
    -------
    bool
        ``False``: the row is dropped and its task recomputed.
    """
    expected = _row(task, _PLACEHOLDER)
    if any(row.get(k) != expected[k] for k in _INPUT_COLS):
        return False
    outputs = {c: row.get(c) for c in _OUTPUT_COLS}
    if row.get("status") == "failed":
        return all(v is None for v in outputs.values()) and bool(row.get("error"))
    kind = task.get("task")
    if (
        row.get("status") != "done"
        or row.get("error")
        or not isinstance(row.get("result"), str)
        or any(v is not None for c, v in outputs.items() if c not in _TASK_OUTPUTS[kind])
    ):
        return False
    claims_proof = bool(row.get("proven")) or row.get("result") == "proven"
    if kind == "synthesize":
        return not claims_proof
    if kind != "certify":
        return True
    bounds = [f"{m}{x}" for m in ("margin_lower_bound", "P_lower_bound") for x in ("", "_exact")]
    if not claims_proof:
        # a certify row without a proof says so consistently: no certificate, no bounds
        return row.get("proven") is False and all(
            row.get(c) is None for c in ("certificate", *bounds)
        )
    from lagproof.certify import Certificate, check_certificate
    from lagproof.certify.feasible import FEASIBILITY_ROUTES
    from lagproof.numbers import load_json

    try:
        cert = Certificate.from_json(load_json(row["certificate"], "certificate"))
        ok = check_certificate(cert, expected=_certify_problem(task)).valid
    except Exception:  # a damaged or forged certificate is not a proof
        return False
    route = row.get("route")
    return (
        ok
        and row["result"] == "proven"
        and row["proven"] is True
        and isinstance(route, str)
        and route.split("(", 1)[0] in FEASIBILITY_ROUTES
        and row["margin_lower_bound"] == float(cert.margin_lower_bound)
        and row["margin_lower_bound_exact"] == str(cert.margin_lower_bound)
        and row["P_lower_bound"] == float(cert.P_lower_bound)
        and row["P_lower_bound_exact"] == str(cert.P_lower_bound)
        and row["N_agents"] == cert.problem.N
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

    Files of this format (:data:`RESULTS_FORMAT` in the schema metadata) must have
    exactly the columns and types of :data:`RESULT_COLUMNS`.  A file of the previous
    format (no ``format`` metadata; inputs and outputs in the JSON string columns
    ``inputs`` and ``outputs``, ``finished`` in UNIX seconds: lagproof before typed
    columns) is read too, its rows converted to this format (:func:`_from_legacy`), so a
    sweep interrupted before an upgrade resumes; :func:`reverified` then re-checks them
    like any other row, and the consolidated ``results.parquet`` is written in this
    format.

    Parameters
    ----------
    outdir : path-like
        A sweep's output directory (may hold neither file yet).
    keys : sequence of str, optional
        The task keys of the current spec: a row with another key (or none), or a file of
        this format written for another spec (``spec_sha256`` metadata), makes the
        folder foreign or damaged.

    Returns
    -------
    list of dict
        The rows (columns of :data:`RESULT_COLUMNS`), the first found per ``key``
        (consolidated results before part files), sorted by ``finished`` time; empty when
        nothing is recorded.

    Raises
    ------
    SweepResumeError
        A file that is not a readable results table of this or the previous format, a row
        without a key, or (with ``keys``) a row or file of another spec; the message names
        the file and the fix.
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
        for r in _table_rows(f, table, None if keys is None else spec_digest(keys)):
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
    return sorted(rows.values(), key=lambda r: r["finished"] or "")


def _table_rows(f: Path, table: Any, digest: str | None) -> list[dict]:
    """The rows of a results table read from ``f``, in this format's columns."""
    meta = {
        k.decode("utf-8", "replace"): v.decode("utf-8", "replace")
        for k, v in (table.schema.metadata or {}).items()
    }
    fix = "delete it to recompute the tasks it held, or use another --out"
    if "format" not in meta and set(table.column_names) == _LEGACY_COLUMNS:
        return [_from_legacy(r) for r in table.to_pylist()]
    if meta.get("format") != RESULTS_FORMAT:
        raise SweepResumeError(
            f"{f}: not a results table of a lagproof sweep (schema metadata format "
            f"{meta.get('format')!r}, expected {RESULTS_FORMAT!r}); {fix}"
        )
    want = _schema()
    if table.column_names != want.names:
        raise SweepResumeError(
            f"{f}: columns {sorted(table.column_names)} are not those of a lagproof sweep "
            f"({RESULTS_FORMAT}); {fix}"
        )
    for field in table.schema:
        if field.type != want.field(field.name).type:
            raise SweepResumeError(
                f"{f}: column {field.name} is {field.type}, not "
                f"{want.field(field.name).type} ({RESULTS_FORMAT}); {fix}"
            )
    if digest is not None and meta.get("spec_sha256") != digest:
        raise SweepResumeError(
            f"{f}: written for sweep {meta.get('spec')!r} (spec hash "
            f"{meta.get('spec_sha256', '')[:12]}), not this spec ({digest[:12]}); use another "
            "--out"
        )
    return table.to_pylist()


#: Columns of the previous format (JSON ``inputs``/``outputs``, ``finished`` UNIX seconds).
_LEGACY_COLUMNS = frozenset(
    {
        *("key", "task", "graph", "N", "p", "n_pinned", "graph_seed", "gains", "gain_scale"),
        *("law", "status", "inputs", "outputs", "result", "error", "wall_seconds"),
        *("cpu_seconds", "worker", "version", "finished"),
    }
)


def _typed(name: str, v: Any) -> Any:
    """``v`` if it fits column ``name``'s type (ints for floats are widened), else ValueError."""
    if v is None:
        return None
    kind = RESULT_COLUMNS[name][0]
    is_int = isinstance(v, int) and not isinstance(v, bool)
    if kind == "float" and (is_int or isinstance(v, float)):
        return float(v)
    ok = {
        "str": isinstance(v, str),
        "int": is_int and -(2**63) <= v < 2**63,
        "bool": isinstance(v, bool),
    }.get(kind, False)
    if not ok:
        raise ValueError(f"{name}: {type(v).__name__} for a {kind} column")
    return v


def _legacy_gains(blob: Any) -> dict:
    """``best_gains`` of the previous format (JSON of exact K1, K2, beta) as columns."""
    from fractions import Fraction

    g = json.loads(blob) if isinstance(blob, str) else blob
    if g is None:
        return {}
    names = ("K1", "K2", "beta")
    if not isinstance(g, dict) or not all(
        isinstance(g.get(k), list) and all(isinstance(r, list) for r in g[k]) for k in names
    ):
        raise ValueError("best_gains: not K1, K2, beta matrices")
    exact = {k: [[str(Fraction(str(x))) for x in r] for r in g[k]] for k in names}
    return {
        **{f"best_{k}": [[float(Fraction(x)) for x in r] for r in exact[k]] for k in names},
        "best_gains_exact": exact,
    }


def _from_legacy(r: dict) -> dict:
    """A row of the previous format in this format's columns.

    The JSON ``inputs`` give the input columns, the JSON ``outputs`` the output columns
    (a certify row's exact bounds are its certificate's), ``finished`` becomes ISO 8601
    UTC.  A row that does not convert (damaged JSON, a value of the wrong type) gets
    ``status = "unreadable"``: :func:`reverified` drops it and its task is recomputed.
    """
    from datetime import UTC, datetime

    row = dict.fromkeys(RESULT_COLUMNS)
    for k in ("key", "status", "result", "error", "worker", "version"):
        row[k] = r.get(k) if isinstance(r.get(k), str) else None
    for k in ("wall_seconds", "cpu_seconds"):
        row[k] = r.get(k) if isinstance(r.get(k), float) else math.nan
    t = r.get("finished")
    if isinstance(t, float) and math.isfinite(t) and 0 <= t < 2**40:
        row["finished"] = datetime.fromtimestamp(t, UTC).isoformat(timespec="microseconds")
    try:
        inputs, out = json.loads(r["inputs"]), json.loads(r["outputs"])
        if not isinstance(inputs, dict) or not isinstance(out, dict):
            raise ValueError("inputs/outputs are not JSON objects")
        cols = {k: _typed(k, v) for k, v in _inputs(inputs).items()}
        verdict = out.pop("status", None)
        if row["status"] == "done" and str(verdict if verdict is not None else "") != row["result"]:
            raise ValueError("result is not the outputs' status")
        if "law" in out:
            cols["law_used"] = out.pop("law")
        if "best_gains" in out:
            cols.update(_legacy_gains(out.pop("best_gains")))
        cert = out.pop("certificate", None)
        if cert is not None:
            if not isinstance(cert, dict):
                raise ValueError("certificate is not a JSON object")
            cols["certificate"] = json.dumps(cert, separators=(",", ":"))
            for b in ("margin_lower_bound", "P_lower_bound"):
                cols[f"{b}_exact"] = cert.get(b) if isinstance(cert.get(b), str) else None
        if set(out) - set(_OUTPUT_COLS):
            raise ValueError(f"outputs {sorted(set(out) - set(_OUTPUT_COLS))} are not columns")
        cols.update(out)
        for k in ("best_K1", "best_K2", "best_beta", "best_gains_exact"):
            cols.setdefault(k, None)
        row.update({k: v if k.startswith("best_") else _typed(k, v) for k, v in cols.items()})
    except (KeyError, TypeError, ValueError, ZeroDivisionError, RecursionError):
        row["status"] = "unreadable"
        for k in _OUTPUT_COLS:
            row[k] = None
    return row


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
