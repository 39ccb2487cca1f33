"""Subcommands of ``python -m lagproof`` beyond ``certify``: synthesize, montecarlo, simulate,
sweep.

``python -m lagproof synthesize SCENARIO.toml [--family scalar|per-joint] [--out RESULT.json]``
    Gains of law (3) maximising the certified joint margin of Theorem 1 at the
    scenario gains' controller scale (:func:`lagproof.synthesis.synthesize`); writes JSON
    with the best gains, their certified margin, the scenario (paper) gains' margin under
    the same normalisation and the exact certificate.  ``--simulate`` adds the closed-loop
    comparison when the scenario has the simulation sections.
``python -m lagproof montecarlo SCENARIO.toml --replicas R --horizon T [--law 3|12|14]
[--seed S] --out DIR``
    Robustness Monte Carlo (:func:`lagproof.robustness.monte_carlo`): ``DIR/replicas.parquet``
    (one row per replica, failures included) and ``DIR/summary.json``.
``python -m lagproof simulate SCENARIO.toml --out DIR [--law NAME] [--horizon T]``
    One closed-loop run (:mod:`lagproof.nominal`): ``DIR/trajectory.parquet``,
    ``DIR/metrics.json``, ``DIR/tracking.png``; exit 1 if the loop diverged.
``python -m lagproof sweep SPEC.toml --out DIR [--scheduler tcp://HOST:PORT] [--workers K]``
    A grid or seeded random sweep on Dask (:mod:`lagproof.sweep`).

Exit status, as for ``certify``: 0 proven / done, 1 not proven (synthesize) or some task
failed (sweep; the failures are rows of the results), 2 bad input (the message names the
key), 3 internal error.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

from lagproof._atomic import atomic_write_text
from lagproof.outputs import OutputPathError, output_dir, output_file

__all__ = ["closed_loop_lines", "register", "run"]


def register(sub: Any) -> None:
    """Add the subcommands ``synthesize``, ``montecarlo`` and ``sweep`` to the CLI.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers object of ``python -m lagproof``'s top-level parser (the return
        value of :meth:`argparse.ArgumentParser.add_subparsers`); one parser per
        subcommand is added to it, each documenting the exit statuses.
    """
    codes = (
        "exit status: 0 done / proven, 1 not proven (synthesize) or some task failed (sweep), "
        "2 bad input, 3 internal error"
    )
    s = sub.add_parser(
        "synthesize", help="gains maximising the certified margin", description=codes
    )
    s.add_argument("scenario", help="scenario TOML file (the certify format)")
    s.add_argument("--family", choices=("scalar", "per-joint"), default="per-joint")
    s.add_argument("--out", help="result JSON (default: SCENARIO.synthesis.json)")
    s.add_argument(
        "--box", type=float, default=4.0, help="factor bounding gains around the scenario's"
    )
    s.add_argument("--starts", type=int, default=4, help="pattern-search runs (local search)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument(
        "--simulate",
        action="store_true",
        help="also simulate law (3) with the scenario's and the synthesised gains",
    )
    s.add_argument(
        "--no-sampled-check",
        action="store_true",
        help="do not run the synthesised gains' sampled loop for 2 s beside the certificate",
    )
    m = sub.add_parser("montecarlo", help="robustness Monte Carlo of a scenario", description=codes)
    m.add_argument("scenario", help="scenario TOML with the simulation sections")
    m.add_argument("--replicas", type=int, required=True)
    m.add_argument("--horizon", type=float, required=True, help="seconds simulated")
    m.add_argument(
        "--law",
        help="a registered law (lagproof's 3, 12, 14, or a plugin's; see lagproof.laws); "
        "default: the scenario's [law]",
    )
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--chunk-size", type=int, default=500, help="replicas simulated together")
    m.add_argument(
        "--workers",
        type=int,
        help="processes the chunks run on (default: 2 when the estimate exceeds "
        f"{AUTO_WORKERS_SECONDS:g} s and the machine has 2 cores, else 1)",
    )
    m.add_argument("--out", required=True, help="output directory")
    r = sub.add_parser(
        "simulate",
        help="one closed-loop run of a scenario: trajectories, metrics, a plot",
        description="exit status: 0 done (tracking or not: see metrics.json), 1 the closed loop "
        "diverged, 2 bad input, 3 internal error",
    )
    r.add_argument("scenario", help="scenario TOML with the simulation sections")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument(
        "--law",
        help="a registered law (lagproof's 3, 12, 14, or a plugin's); default: the scenario's",
    )
    r.add_argument("--horizon", type=float, help="seconds (default: [simulation].horizon)")
    w = sub.add_parser("sweep", help="a grid / random sweep on Dask", description=codes)
    w.add_argument("spec", help="sweep spec TOML")
    w.add_argument("--out", required=True, help="output directory (resumable)")
    w.add_argument("--scheduler", help="tcp://HOST:PORT of an existing Dask scheduler")
    w.add_argument("--workers", type=int, default=2, help="local workers (default 2)")
    w.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run a subcommand registered by :func:`register` and map errors to exit statuses.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command line; ``args.command`` names the subcommand (``"synthesize"``,
        ``"montecarlo"`` or ``"sweep"``) and the other attributes are its options.

    Returns
    -------
    int
        Exit status: 0 done / proven, 1 not proven (``synthesize``) or some task failed
        (``sweep``), 2 bad input (the message, printed to stderr, names what is wrong),
        3 internal error.
    """
    cmd = {
        "synthesize": _synthesize,
        "montecarlo": _montecarlo,
        "simulate": _simulate,
        "sweep": _sweep,
    }[args.command]
    try:
        return cmd(args)
    except _BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        print(f"internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 3


#: ``montecarlo`` runs on two processes by default when its estimate exceeds this (s).
AUTO_WORKERS_SECONDS = 10.0


class _BadInput(Exception):
    """Raised for input errors (exit 2)."""


def _checked(validate: Any) -> Any:
    """Run an output-path validation (:mod:`lagproof.outputs`); its refusal is exit 2."""
    try:
        return validate()
    except OutputPathError as exc:
        raise _BadInput(str(exc)) from exc


def _load(path: str) -> Any:
    from lagproof.scenario import load_scenario

    try:
        return load_scenario(path, require_gains=False)
    except (ValueError, OSError) as exc:
        raise _BadInput(str(exc)) from exc
    except Exception as exc:  # malformed input that slipped past validation
        raise _BadInput(f"bad input ({type(exc).__name__}: {exc})") from exc


def _synthesize(args: argparse.Namespace) -> int:
    from lagproof.cost import require_affordable_synthesis
    from lagproof.synthesis import compare_closed_loop, margin_solves, synthesize

    sc = _load(args.scenario)
    if sc.problem is None:
        raise _BadInput(
            f"{Path(args.scenario).name}: missing section [gains] (nothing to synthesize)"
        )
    if not (args.box > 1 and math.isfinite(args.box)):
        raise _BadInput(f"--box must be a finite factor > 1, got {args.box}")
    if args.seed < 0:
        raise _BadInput(f"--seed must be >= 0, got {args.seed}")
    if args.starts < 1:
        raise _BadInput(f"--starts must be >= 1, got {args.starts}")
    setup = None
    if args.simulate:
        try:
            setup = sc.setup("3")
        except ValueError as exc:
            raise _BadInput(str(exc)) from exc
    prob = sc.problem
    target = _checked(
        lambda: output_file(
            args.out
            if args.out is not None
            else Path(args.scenario).with_suffix(".synthesis.json"),
            [args.scenario],
        )
    )
    print(
        f"scenario {sc.name}: N = {prob.N}, n = {prob.n}, family {args.family}, "
        f"Phi {prob.form}, Lyapunov {prob.lyapunov or 'none'}"
    )
    # cost before work: every margin solve is one structured solve (lagproof.cost)
    solves = margin_solves(args.family, args.starts)
    try:
        est = require_affordable_synthesis(prob.N, prob.n, solves, args.scenario)
    except ValueError as exc:
        raise _BadInput(str(exc)) from exc
    print(
        f"cost estimate (at most {solves} margin solves; the search is local and usually "
        f"stops earlier): {est.describe()}"
    )
    res = synthesize(prob, args.family, box=args.box, starts=args.starts, seed=args.seed)
    f = lambda x: "not proven" if x is None else f"{float(x):.6g}"  # noqa: E731
    print(f"normalisation: {res.normalisation}")
    print(f"scenario gains: certified joint margin {f(res.reference_certified)}")
    if res.split_problem is not None:
        print(f"scenario controller, best K1/K2 split: certified {f(res.split_certified)}")
    print(
        f"synthesised ({res.family}, sigma = {res.scale:.6g}, box x{res.box:g}): certified "
        f"{f(res.certified)} ({res.evaluations} margin solves)"
    )
    data = {"scenario": sc.name, **res.to_json()}
    if setup is not None:
        cl = compare_closed_loop(setup, {"scenario": prob.gains(), "synthesised": res.best.gains()})
        data["closed_loop"] = {
            k: v if isinstance(v, str) else {a: _r6(b) for a, b in v.__dict__.items()}
            for k, v in cl.items()
        }
        for line in closed_loop_lines(data["closed_loop"]):
            print(line)
    atomic_write_text(target, json.dumps(data, indent=1) + "\n")
    print(f"result written to {target}")
    if not res.proven:
        print("NOT PROVEN: the synthesised gains' margin could not be certified")
        return 1
    print(f"PROVEN: joint margin >= {float(res.certified):.6g} [exact certificate in the result]")
    from lagproof.nominal import CERTIFICATE_SCOPE, sampled_check

    print(CERTIFICATE_SCOPE)
    if setup is None:
        print(
            "sampled loop: not checked (--no-sampled-check)"
            if args.no_sampled_check
            else sampled_check(args.scenario, gains=res.best.gains()).message
        )
    return 0


#: Rows of the closed-loop comparison of ``synthesize --simulate``: metric, unit, label.
_CLOSED_LOOP_ROWS = (
    ("residual_q", "rad", "residual |q_i - q0|"),
    ("residual_dq", "rad/s", "residual |dq_i - dq0|"),
    ("settling_time", "s", "settling time"),
    ("chattering_tv", "N m/s", "chattering (TV)"),
    ("chattering_hf", "", "chattering (HF share)"),
    ("peak_torque", "N m", "peak torque"),
    ("peak_exact", "", "peak over every sample"),
)


def _cell(v: Any) -> str:
    """A table cell: yes/no, a number to 6 significant digits, or ``-``."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{v:.6g}" if isinstance(v, int | float) else "-"


def closed_loop_lines(closed_loop: dict[str, Any]) -> list[str]:
    """The closed-loop comparison as an aligned table: one row per metric, one column each.

    Parameters
    ----------
    closed_loop : dict
        Candidate name -> its metrics (a dict of :class:`lagproof.metrics.ClosedLoopMetrics`
        fields) or the message of a run that diverged (a string), as in the result JSON's
        ``closed_loop``.

    Returns
    -------
    list of str
        A title line, a header of candidate names, one line per metric with its unit
        (numbers to 6 significant digits, ``peak_exact`` as yes/no), then one line per
        candidate that diverged.
    """
    ran = {k: v for k, v in closed_loop.items() if isinstance(v, dict)}
    lines = ["closed loop, law (3) with each candidate's gains (sampled data):"]
    if ran:
        labels = [f"{what} [{unit}]" if unit else what for _, unit, what in _CLOSED_LOOP_ROWS]
        table = [[_cell(m.get(key)) for m in ran.values()] for key, _, _ in _CLOSED_LOOP_ROWS]
        left = max(map(len, labels))
        widths = [max(len(name), *(len(r[j]) for r in table)) for j, name in enumerate(ran)]
        head = "  ".join(f"{name:>{w}}" for name, w in zip(ran, widths, strict=True))
        lines.append(f"  {'':<{left}}  {head}")
        for label, row in zip(labels, table, strict=True):
            cells = "  ".join(f"{c:>{w}}" for c, w in zip(row, widths, strict=True))
            lines.append(f"  {label:<{left}}  {cells}")
    lines += [f"  {k}: {v}" for k, v in closed_loop.items() if not isinstance(v, dict)]
    return lines


def _r6(x: Any) -> Any:
    return float(f"{x:.6g}") if isinstance(x, float) else x


def _montecarlo(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from tqdm.auto import tqdm

    from lagproof.robustness import monte_carlo, write_montecarlo

    outdir = _checked(
        lambda: output_dir(args.out, [args.scenario], ("replicas.parquet", "summary.json"))
    )
    sc = _load(args.scenario)
    if args.replicas < 1:
        raise _BadInput(f"--replicas must be >= 1, got {args.replicas}")
    if args.chunk_size < 1:
        raise _BadInput(f"--chunk-size must be >= 1, got {args.chunk_size}")
    if args.workers is not None and args.workers < 1:
        raise _BadInput(f"--workers must be >= 1, got {args.workers}")
    try:
        settings = replace(sc.settings, horizon=float(args.horizon))
        setup = sc.setup(args.law, settings)
    except ValueError as exc:
        raise _BadInput(str(exc)) from exc
    eq = setup.law.equation
    from lagproof.cost import CostError, require_affordable_montecarlo

    def affordable(workers: int) -> Any:
        return require_affordable_montecarlo(
            args.scenario,
            replicas=args.replicas,
            N=sc.N,
            n=setup.n,
            horizon=settings.horizon,
            sample_period=settings.sample_period,
            chunk_size=min(args.chunk_size, -(-args.replicas // workers)),
            workers=workers,
            record_every=settings.record_every,
        )

    try:  # cost before work: refuse what would not fit the memory or the time bound
        if args.workers is None:  # spawning a worker costs ~2.5 s: only for long runs
            cores = min(2, os.cpu_count() or 1)
            one = affordable(1) if cores == 1 else None
            args.workers = 1
            if one is None:
                two = affordable(2)
                args.workers = 2 if two.seconds > AUTO_WORKERS_SECONDS else 1
        est = affordable(args.workers)
    except CostError as exc:
        raise _BadInput(str(exc)) from exc
    print(
        f"scenario {sc.name}: N = {sc.N}, law ({eq}), {args.replicas} replicas, "
        f"{args.horizon:g} s; {args.workers} worker(s); estimate {est.describe()}"
    )
    with tqdm(
        total=args.replicas,
        desc="replicas",
        unit="rep",
        file=sys.stderr,
        bar_format="{l_bar}{bar}| {n:.1f}/{total_fmt} [{elapsed}<{remaining}]",
    ) as bar:
        try:
            res = monte_carlo(
                setup,
                sc.perturbations,
                args.replicas,
                laws=[eq],
                seed=args.seed,
                chunk_size=args.chunk_size,
                progress=bar.update,
                workers=args.workers,
            )
        except ValueError as exc:
            raise _BadInput(str(exc)) from exc
    paths = write_montecarlo(res, outdir, sc.name)
    c = res.summary["laws"][eq]["counts"]
    print(
        f"law ({eq}): "
        + ", ".join(f"{k} {v}" for k, v in c.items())
        + f"; wall {res.summary['wall_seconds']:g} s, CPU {res.summary['cpu_seconds']:g} s"
    )
    for p in paths:
        print(f"wrote {p}")
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from lagproof.cost import CostError, require_affordable_montecarlo
    from lagproof.nominal import FILES, run_nominal, write_nominal

    outdir = _checked(lambda: output_dir(args.out, [args.scenario], FILES))
    sc = _load(args.scenario)
    try:
        settings = sc.settings
        if args.horizon is not None:
            if not (math.isfinite(args.horizon) and args.horizon > 0):
                raise ValueError(f"--horizon must be a positive number (s), got {args.horizon}")
            settings = replace(settings, horizon=float(args.horizon))
        setup = sc.setup(args.law, settings)
        setup.law.build(1).check(sc.N, setup.n, setup.d)
    except ValueError as exc:
        raise _BadInput(str(exc)) from exc
    try:  # cost before work: one replica of the Monte Carlo's engine
        est = require_affordable_montecarlo(
            args.scenario,
            "the run",
            replicas=1,
            N=sc.N,
            n=setup.n,
            horizon=settings.horizon,
            sample_period=settings.sample_period,
            chunk_size=1,
            workers=1,
            record_every=settings.record_every,
        )
    except CostError as exc:
        raise _BadInput(str(exc)) from exc
    print(
        f"scenario {sc.name}: N = {sc.N}, law ({setup.law.equation}), {settings.horizon:g} s at "
        f"{settings.sample_period:g} s ZOH; estimate {est.describe()}"
    )
    run = run_nominal(setup, sc.name)
    for p in write_nominal(run, outdir):
        print(f"wrote {p}")
    print(run.message)
    return 1 if run.status == "diverged" else 0


def _sweep(args: argparse.Namespace) -> int:
    from lagproof import sweep

    outdir = _checked(lambda: output_dir(args.out, [args.spec], sweep.OWNED))
    try:
        spec = sweep.load_spec(args.spec)
    except (ValueError, OSError) as exc:
        raise _BadInput(str(exc)) from exc
    if args.workers is not None and args.workers < 1:
        raise _BadInput(f"--workers must be >= 1, got {args.workers}")
    try:
        out = sweep.run_sweep(
            spec,
            outdir,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=not args.no_progress,
        )
    except (sweep.SweepResumeError, sweep.SchedulerError) as exc:
        raise _BadInput(str(exc)) from exc
    rejected = (
        f" ({out.rejected} recorded rows failed re-verification and were recomputed)"
        if out.rejected
        else ""
    )
    print(
        f"sweep {spec.name}: {out.done} done, {out.failed} failed, {out.skipped} already done"
        f"{rejected}; results in {out.path}"
    )
    return 1 if out.failed else 0
