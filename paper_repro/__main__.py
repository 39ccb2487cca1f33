"""Command line of the reproduction.

Usage::

    python -m paper_repro [--outdir DIR]                   # every figure and the ledger
    python -m paper_repro fig1 fig8 [claims] [--outdir DIR]
    python -m paper_repro claims [--json] [--only MODULE ...] [--outdir DIR]
    python -m paper_repro check [TARGET ...] [--only MODULE ...] [--against DIR]
    python -m paper_repro site [--out DIR]                 # the report site only

Without arguments the figures and the ledger are made and then the report site is built
(``site/``, from the committed ledger, figures and notebooks; see :mod:`paper_repro.site`).

``check`` rebuilds into a temporary folder and compares with the committed
``figures/`` (see :mod:`paper_repro.check`); a full ``check`` also compares a built
``site/`` with a fresh rendering (or, where none was built, renders the site twice and
compares the two).  Exit codes: 0 done (``check``: identical),
1 (``check``: differences, listed), 2 usage error.

Outputs are staged: each run writes into a fresh hidden folder
``<outdir>/.paper_repro-staging-*`` and then renames a figure's files (PNG, PDF,
data) into place together, after all of them were written, so an interrupted or
failed run leaves the previous files; the staging folder is removed in every case,
also on SIGTERM.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

from paper_repro import FIGURES
from paper_repro.figures import figure_modules
from paper_repro.ledger import check_module_names, collect_claims, ledger_dict, write_ledger
from paper_repro.perturbation import PERTURB_ENV

__all__ = ["COMMANDS", "STAGING_PREFIX", "build", "main", "staging_folder", "terminate_cleanly"]

#: Prefix of the per-run staging folders (also in ``.gitignore``).
STAGING_PREFIX = ".paper_repro-staging-"
#: The second floating-point environment of ``check --second-environment``: another OpenBLAS
#: kernel and thread count (``matmul`` and ``eigvalsh`` results differ at the ulp level), and
#: the fragility perturbation (:mod:`paper_repro.perturbation`: every float simulation input
#: of the Examples moved by a relative 1e-12).  Its check then requires every status to be
#: unchanged (no verdict is closer to its threshold than 1e-12 of its inputs) and every
#: stored number to stay within its comparison rule (no stored digit depends on them).
SECOND_ENVIRONMENT = {
    "OPENBLAS_CORETYPE": "Prescott",
    "OPENBLAS_NUM_THREADS": "1",
    PERTURB_ENV: "1e-12",
}
#: Its simulation cache (git-ignored), so nothing computed under the first is reused.
SECOND_CACHE = ".lagproof-cache-fp2"
#: Prefix of the temporary folder ``check`` rebuilds into.
CHECK_PREFIX = "paper_repro-check-"


# --------------------------------------------------------------------------- staging


def _on_sigterm(signum: int, frame: object) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not cut the clean-up
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def terminate_cleanly() -> Iterator[None]:
    """Turn SIGTERM into ``SystemExit(143)`` while the block runs, so ``finally`` runs.

    Further SIGTERMs are ignored while the clean-up runs; the previous handler is
    restored afterwards.  Nested uses keep the outermost handler.  Outside the main
    thread (where handlers cannot be set) this does nothing.

    Yields
    ------
    None
    """
    previous = None
    try:
        if signal.getsignal(signal.SIGTERM) is not _on_sigterm:  # nested: already armed
            previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: cannot install handlers
        pass
    if previous is None:
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def staging_folder(outdir: Path) -> Iterator[Path]:
    """A fresh hidden folder inside ``outdir`` (same file system: renames are atomic).

    Parameters
    ----------
    outdir : Path
        The output folder (created if missing).

    Yields
    ------
    Path
        The staging folder; removed with everything in it when the block exits.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=outdir))
    try:
        yield stage
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _unchanged(stage: Path, files: Sequence[str], outdir: Path) -> bool:
    """Whether ``outdir`` already holds ``files`` as rebuilt in ``stage``, within their rules.

    Data files agree under :mod:`paper_repro.tolerances` (the ledger also by its source
    digest); images only need to exist (they plot the data just compared).  Then the
    committed unit stays as it is, so a reproduction on another machine, whose last digits
    differ within tolerance, leaves a clean checkout clean.
    """
    from paper_repro.check import compare_file
    from paper_repro.tolerances import IMAGE_SUFFIXES

    for name in files:
        old = outdir / name
        if not old.is_file() or old.stat().st_size == 0:
            return False
        if Path(name).suffix.lower() not in IMAGE_SUFFIXES and compare_file(old, stage / name):
            return False
    return True


def _publish(
    stage: Path, written: Sequence[Path], outdir: Path, force: bool = False
) -> tuple[list[Path], bool]:
    """Rename the files written into ``stage`` onto ``outdir``, after checking all exist.

    A unit (one figure's PNG, PDF and data, or the ledger's two files) is replaced as a
    whole, and only when it differs from what ``outdir`` holds beyond its comparison rule
    (:func:`_unchanged`); otherwise the files in ``outdir`` are kept.

    Returns
    -------
    paths : list of Path
        The unit's files in ``outdir``.
    replaced : bool
        Whether they were replaced.
    """
    files = sorted(p.name for p in stage.iterdir() if p.is_file() and not p.name.startswith("."))
    reported = sorted(Path(p).name for p in written)
    if any(Path(p).resolve().parent != stage.resolve() for p in written) or files != reported:
        raise RuntimeError(f"a figure script reported {reported} but wrote {files} into its folder")
    if not force and _unchanged(stage, files, outdir):
        return [outdir / name for name in files], False
    out = []
    for name in files:
        os.replace(stage / name, outdir / name)
        out.append(outdir / name)
    return out, True


def build(
    outdir: Path,
    figures: Sequence[str],
    claims: bool,
    only: Sequence[str] | None = None,
    *,
    echo: Callable[[str], None] | None = print,
    progress: bool = True,
    force: bool = False,
) -> list[Path]:
    """Make the named figures and (when ``claims``) the ledger in ``outdir``, staged.

    Parameters
    ----------
    outdir : Path
        Output folder (created if missing).
    figures : sequence of str
        Figure command names (``"fig1"``...), in the order to make them.
    claims : bool
        Also write ``claims.json`` and ``CLAIMS.md``.
    only : sequence of str, optional
        Check modules for the ledger (default: all).
    echo : callable or None
        Called with one line per file written and a final summary; ``None``: silent.
    progress : bool
        Show progress bars (on stderr).
    force : bool
        Replace every file, even where the existing one agrees within its rule (e.g. after
        a change of the storage format).

    Returns
    -------
    list of Path
        The files written, in ``outdir``.
    """
    from tqdm.auto import tqdm

    outdir = Path(outdir)
    figs = figure_modules()
    written: list[Path] = []
    side = _start_side_modules(figures, claims, only)
    with terminate_cleanly(), staging_folder(outdir) as stage, side as pending:
        for name in tqdm(figures, desc="figures", unit="fig", disable=not (figures and progress)):
            sub = stage / name
            sub.mkdir()
            paths, replaced = _publish(sub, figs[name].make(sub), outdir, force)
            written += paths
            if echo:
                for p in paths:
                    tqdm.write(
                        f"{'wrote' if replaced else 'unchanged (within tolerance)'} {_shown(p)}"
                    )
        if claims:
            done = pending.result() if pending is not None else None
            result = collect_claims(only, progress=progress, precomputed=done)
            sub = stage / "ledger"
            sub.mkdir()
            paths, replaced = _publish(sub, write_ledger(result, sub), outdir, force)
            written += paths
            if echo:
                for p in paths:
                    echo(f"{'wrote' if replaced else 'unchanged (within tolerance)'} {_shown(p)}")
                paper = [c for c in result if c.kind == "claim"]
                n_bad = sum(c.status in ("refuted", "not_reproduced") for c in paper)
                echo(
                    f"{len(paper)} claims of the paper (and {len(result) - len(paper)} "
                    f"choices/observations); {n_bad} refuted or not reproduced "
                    f"(see {_shown(outdir / 'CLAIMS.md')})"
                )
    return written


#: Check modules that use none of the figures' computations (symbolic proofs, LMIs, the
#: text): when the whole job runs on a machine with two cores, they run in a second process
#: while this one makes the figures and then the simulation-based modules, which reuse the
#: figures' runs in memory.  The ledger is the same either way (each module's claims are a
#: function of the code and the paper only).
SIDE_MODULES = ("dynamics", "graph_facts", "proofs", "text", "theorem1_lmi", "theorem2_threshold")


@contextlib.contextmanager
def _start_side_modules(
    figures: Sequence[str], claims: bool, only: Sequence[str] | None
) -> Iterator[Any]:
    """A future of :data:`SIDE_MODULES`' claims computed in a spawned process, or None."""
    if not (figures and claims and only is None) or (os.cpu_count() or 1) < 2:
        yield None
        return
    import concurrent.futures as cf
    import multiprocessing as mp

    from paper_repro.ledger import module_claims

    pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn"))
    try:
        yield pool.submit(module_claims, SIDE_MODULES)
    except BaseException:
        # an error or an interrupt here: do not wait for the side process, end it
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _shown(path: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


# --------------------------------------------------------------------------- arguments


def _add_common(parser: argparse.ArgumentParser, figs: Sequence[str]) -> None:
    parser.add_argument(
        "targets",
        nargs="*",
        metavar="TARGET",
        help=f"'claims' or figure names ({', '.join(figs)}); default: everything",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="MODULE",
        help=f"with 'claims' alone: run these check modules ({', '.join(check_module_names())})",
    )


def _resolve_targets(
    parser: argparse.ArgumentParser, args: argparse.Namespace, figs: Sequence[str]
) -> tuple[list[str], bool, bool]:
    """Validate targets and options; return (figures, claims wanted, everything wanted)."""
    targets = args.targets or ["all"]
    unknown = [t for t in targets if t not in figs and t not in ("claims", "all")]
    if unknown:
        parser.error(
            f"unknown target(s) {', '.join(unknown)}; choose from claims, {', '.join(figs)}"
        )
    everything = "all" in targets
    names = list(figs) if everything else [f for f in figs if f in targets]
    want_claims = everything or "claims" in targets
    used = [opt for opt in ("--json", "--only") if getattr(args, opt[2:], None)]
    if used and (names or not want_claims):
        parser.error(
            f"{' and '.join(used)} apply to the target 'claims' alone, "
            f"not with figure targets (got: {' '.join(targets)})"
        )
    if args.only:
        valid = check_module_names()
        bad = [m for m in args.only if m not in valid]
        if bad:
            parser.error(
                f"unknown check module(s) {', '.join(bad)}; choose from {', '.join(valid)}"
            )
    return names, want_claims, everything


def _same_folder(a: Path, b: Path) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, RuntimeError):
        return False


def _valid_outdir(
    parser: argparse.ArgumentParser, folder: Path, flag: str, owned: Sequence[str] | None = None
) -> None:
    """Exit 2 (usage error) for an output folder that cannot be written, before any work.

    ``owned``: the names the command writes there; a folder holding anything else is refused.
    """
    from lagproof.outputs import OutputPathError, output_dir

    try:
        output_dir(folder, [], owned, flag)
    except OutputPathError as exc:
        parser.error(str(exc))


def _make(argv: Sequence[str]) -> int:
    """The default command: make figures and/or the ledger (or print it with --json)."""
    figs = list(figure_modules())
    parser = argparse.ArgumentParser(
        prog="python -m paper_repro",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="commands: " + ", ".join(f"{k} ({v[1]})" for k, v in COMMANDS.items()),
    )
    _add_common(parser, figs)
    parser.add_argument("--json", action="store_true", help="with 'claims' alone: JSON on stdout")
    parser.add_argument(
        "--outdir", type=Path, default=FIGURES, help="output folder (default: figures/)"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="rewrite every file, also those that agree with the existing ones within their "
        "comparison rule (default: keep those, so a clean checkout stays clean)",
    )
    args = parser.parse_args(argv)
    names, want_claims, everything = _resolve_targets(parser, args, figs)
    if args.only and not args.json and _same_folder(args.outdir, FIGURES):
        parser.error(
            "--only builds a partial ledger, which is never written over the committed "
            "figures/claims.json: add --json (stdout) or --outdir DIR"
        )
    if not args.json:
        # the pipeline's own file names (those committed under figures/): nothing else in
        # --outdir is ever overwritten
        owned = [p.name for p in FIGURES.iterdir() if p.is_file()]
        _valid_outdir(parser, args.outdir, "--outdir", owned)
    if args.json:
        with terminate_cleanly():
            result = collect_claims(args.only, progress=False)
        json.dump(ledger_dict(result), sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    build(args.outdir, names, want_claims, args.only, force=args.force)
    if everything and Path(args.outdir).resolve() == FIGURES.resolve():
        # the site reads the committed locations, so only a run into figures/ updates it
        _build_site(None)
    return 0


def _build_site(out: Path | None) -> int:
    """Build the offline report site into ``out`` (default ``site/``)."""
    from paper_repro.site import DEFAULT_OUT, build_site

    out = Path(out) if out is not None else DEFAULT_OUT
    paths = build_site(out)
    print(
        f"wrote the site: {len(paths)} files in {_shown(out)} (open {_shown(out / 'index.html')})"
    )
    return 0


def _site(argv: Sequence[str]) -> int:
    """``site [--out DIR]``: build only the report site."""
    parser = argparse.ArgumentParser(
        prog="python -m paper_repro site",
        description="Build the offline report site from the committed ledger, figures and "
        "notebooks (no server or network needed to read it).",
    )
    parser.add_argument("--out", type=Path, metavar="DIR", help="output folder (default: site/)")
    args = parser.parse_args(argv)
    if args.out is not None:
        _valid_outdir(parser, args.out, "--out")
    try:
        return _build_site(args.out)
    except (ValueError, FileNotFoundError) as exc:
        parser.error(str(exc))
    return 2  # pragma: no cover (parser.error exits)


def _check_site() -> list[str]:
    """Compare ``site/`` with a fresh rendering, or render twice where none was built."""
    from paper_repro.site import DEFAULT_OUT, compare_site, render_site

    if (DEFAULT_OUT / "manifest.json").is_file():
        return [f"site/{d}" for d in compare_site(DEFAULT_OUT)]
    first, second = render_site(), render_site()
    if first != second:
        return [
            f"site: two renderings differ in {p}"
            for p in sorted(first)
            if first[p] != second.get(p)
        ]
    return []


def _check(argv: Sequence[str]) -> int:
    """``check``: rebuild into a temporary folder and compare with the committed outputs."""

    figs = list(figure_modules())
    parser = argparse.ArgumentParser(
        prog="python -m paper_repro check",
        description=(
            "Rebuild the figures' data and the ledger into a temporary folder and compare "
            "them with the committed ones, each by its comparison rule "
            "(paper_repro/tolerances.py): text, statuses and integers exactly, floats within "
            "a declared tolerance; claims.json claim by claim, its source digest exactly, the "
            "rest of its 'environment' block ignored; PNG/PDF must exist (their bytes depend "
            "on the machine's rasteriser and fonts). Each difference is printed with its "
            "location, both values, their difference and the tolerance. "
            "Exit 0 agree, 1 differences (listed), 2 usage error."
        ),
    )
    _add_common(parser, figs)
    parser.add_argument(
        "--against",
        type=Path,
        default=FIGURES,
        help="the committed folder to compare with (default: figures/)",
    )
    parser.add_argument(
        "--second-environment",
        action="store_true",
        help="also run the same check, concurrently, under the second floating-point "
        "environment ("
        + " ".join(f"{k}={v}" for k, v in SECOND_ENVIRONMENT.items())
        + ", with its own simulation cache); exit 0 only when both agree",
    )
    args = parser.parse_args(argv)
    names, want_claims, everything = _resolve_targets(parser, args, figs)
    if not args.against.is_dir():
        parser.error(f"--against: {args.against} is not a folder")
    second = None
    if args.second_environment:
        # the same command line without the flag, in a fresh interpreter: nothing computed
        # here (BLAS kernel, thread count, cache) reaches it
        rest = [a for a in argv if a != "--second-environment"]
        env = {**os.environ, **SECOND_ENVIRONMENT}
        env["LAGPROOF_CACHE_DIR"] = str(FIGURES.parent / SECOND_CACHE)
        env["TQDM_DISABLE"] = "1"  # its report is printed after ours: no progress bars in it
        # output to a file, not a pipe: a full pipe would stall the child until we read it
        log = tempfile.TemporaryFile(mode="w+", encoding="utf-8")  # noqa: SIM115 (outlives the child)
        second = subprocess.Popen(
            [sys.executable, "-m", "paper_repro", "check", *rest],
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            text=True,
        )
    try:
        written, diffs = _rebuild_and_compare(args, names, want_claims, everything)
    except BaseException:
        if second is not None:  # never leave the second check running
            second.kill()
            second.wait()
        raise
    code = _report_check(names, want_claims, written, diffs, args.against)
    if second is not None:
        second.wait()
        log.seek(0)
        out = log.read()
        log.close()
        label = ", ".join(f"{k}={v}" for k, v in SECOND_ENVIRONMENT.items())
        print(f"--- the same check under {label} ---")
        print(out.rstrip("\n"))
        code = max(code, second.returncode)
    return code


def _rebuild_and_compare(
    args: argparse.Namespace, names: Sequence[str], want_claims: bool, everything: bool
) -> tuple[list[Path], list]:
    """Rebuild into a temporary folder (removed in every case) and compare with --against."""
    from paper_repro.check import compare_outputs

    with terminate_cleanly():
        tmp = Path(tempfile.mkdtemp(prefix=CHECK_PREFIX))
        try:
            written = build(tmp, names, want_claims, args.only, echo=None)
            diffs = compare_outputs(
                args.against,
                tmp,
                names=[p.name for p in written],
                complete=everything,
                ledger_subset=args.only is not None,
            )
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        if everything and args.against.resolve() == FIGURES.resolve():
            diffs += _check_site()
    return written, diffs


def _report_check(
    names: Sequence[str], want_claims: bool, written: Sequence[Path], diffs: list, against: Path
) -> int:
    """Print what ``check`` compared and every difference; the exit code (0 or 1)."""
    what = f"{len(names)} figure(s)" + (" and the ledger" if want_claims else "")
    print(f"check: rebuilt {what} ({len(written)} files); compared with {_shown(against)}")
    if not diffs:
        n_img = sum(p.suffix.lower() in (".png", ".pdf") for p in written)
        note = (
            " (claims.json: source digest equal, rest of its environment block ignored)"
            if (want_claims)
            else ""
        )
        print(
            f"agree within their comparison rules (paper_repro/tolerances.py): "
            f"{len(written) - n_img} data files{note}; {n_img} PNG/PDF present"
        )
        return 0
    for d in diffs:
        print(d)
    print(f"{len(diffs)} file(s) differ")
    return 1


#: Subcommands: name -> (handler taking the remaining arguments, one-line help).
#: Anything else on the command line is the default command's targets.
COMMANDS: dict[str, tuple[Callable[[Sequence[str]], int], str]] = {
    "check": (_check, "rebuild into a temporary folder and compare with figures/"),
    "site": (_site, "build the offline report site (site/)"),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (usage errors exit 2 through :class:`SystemExit`).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in COMMANDS:
        return COMMANDS[argv[0]][0](argv[1:])
    return _make(argv)


if __name__ == "__main__":
    sys.exit(main())
