"""Validation of the paths a command writes, before any work (exit 2 on a bad one).

Every command that writes (``certify --out``, ``synthesize --out``, ``montecarlo --out``,
``sweep --out``) checks its target here first, so that a careless or hostile path never
costs a computation, never leaves a temporary file behind, and never overwrites or deletes
what the command does not own: an empty path, the root folder, a path equal to one of the
command's inputs, an existing file where a folder is needed (or the reverse), a symlink
loop, a folder the process cannot write, or a folder that already holds files the command
did not write are all refused with a message naming the path and the fix.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

__all__ = ["OutputPathError", "output_dir", "output_file"]


class OutputPathError(ValueError):
    """An output path that the command must not write (the message says why and the fix)."""


def _resolve(path: Path, flag: str) -> Path:
    try:
        return path.resolve()
    except (OSError, RuntimeError) as exc:  # a symlink loop (RuntimeError before 3.13)
        raise OutputPathError(
            f"{flag}: {path} cannot be resolved ({exc}); give another path"
        ) from exc


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _probe_writable(folder: Path, flag: str) -> None:
    """Create and remove a temporary file in ``folder`` (the only proof of writability)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".lagproof-probe-", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise OutputPathError(
            f"{flag}: cannot write in {folder} ({exc.strerror or exc}); choose a writable folder"
        ) from exc


def output_file(out: str | Path, inputs: Iterable[str | Path], flag: str = "--out") -> Path:
    """Validate a file the command will write (atomically) and return it.

    Parameters
    ----------
    out : str or Path
        The requested path.
    inputs : iterable of path-like
        The command's input files: the output must be none of them.
    flag : str
        The option's name, for messages.

    Returns
    -------
    Path

    Raises
    ------
    OutputPathError
        Empty, a folder, an input, in a missing or unwritable folder, or unresolvable.
    """
    if not str(out).strip():
        raise OutputPathError(f"{flag}: empty path; give a file name such as result.json")
    target = Path(out)
    resolved = _resolve(target, flag)
    if target.is_dir():
        raise OutputPathError(f"{flag}: {target} is a folder; give a file name such as result.json")
    for src in inputs:
        if _same(target, Path(src)) or resolved == _resolve(Path(src), "input"):
            raise OutputPathError(
                f"{flag}: {target} is the input {src}; writing it would destroy the input — "
                "give another file name"
            )
    if target.exists() and not target.is_file():
        raise OutputPathError(f"{flag}: {target} exists and is not a regular file")
    parent = resolved.parent
    if not parent.is_dir():
        raise OutputPathError(f"{flag}: folder {target.parent} does not exist; create it first")
    _probe_writable(parent, flag)
    return target


def output_dir(
    out: str | Path,
    inputs: Iterable[str | Path],
    owned: Iterable[str] | None,
    flag: str = "--out",
) -> Path:
    """Validate (and create) a folder the command writes its files into.

    Parameters
    ----------
    out : str or Path
        The requested folder.
    inputs : iterable of path-like
        The command's input files: none may be the folder or one of the files it writes.
    owned : iterable of str or None
        Names the command writes in the folder (``"name/"``: a sub-folder, else a file); an
        existing folder holding anything else (other than hidden names), an owned name of
        the wrong kind, or a symbolic link among owned or hidden names is refused.
        ``None``: the folder may hold other files (the command replaces only its own,
        staged).
    flag : str
        The option's name, for messages.

    Returns
    -------
    Path
        The folder (not created here: the command creates it when it writes).

    Raises
    ------
    OutputPathError
    """
    if not str(out).strip():
        raise OutputPathError(f"{flag}: empty path; give a folder name such as results/")
    folder = Path(out)
    resolved = _resolve(folder, flag)
    if resolved == Path(resolved.anchor):
        raise OutputPathError(f"{flag}: {folder} is the root folder; give a folder of its own")
    check_foreign = owned is not None
    kinds = {
        str(o).rstrip("/"): ("folder" if str(o).endswith("/") else "file") for o in owned or ()
    }
    owned = set(kinds)
    if folder.exists() and not folder.is_dir():
        raise OutputPathError(f"{flag}: {folder} exists and is not a folder; give a folder name")
    for src in inputs:
        s = _resolve(Path(src), "input")
        if s == resolved or (s.parent == resolved and s.name in owned):
            raise OutputPathError(
                f"{flag}: {folder} would overwrite the input {src}; give another folder"
            )
    if folder.is_dir():
        # a file the command replaces or deletes must not lead out of the folder
        links = sorted(
            p.name
            for p in folder.iterdir()
            if p.is_symlink() and (p.name in owned or p.name.startswith("."))
        )
        if links:
            raise OutputPathError(
                f"{flag}: {folder} has {', '.join(links)} as a symbolic link; the command writes "
                "and deletes there, so it must be a plain file or folder: remove the link"
            )
        for name, kind in kinds.items():
            p = folder / name
            if p.exists() and (p.is_dir() if kind == "file" else not p.is_dir()):
                raise OutputPathError(
                    f"{flag}: {p} is not a {kind} (the command writes a {kind} there); move it "
                    "away or give another folder"
                )
    if folder.is_dir() and check_foreign:
        foreign = sorted(
            p.name for p in folder.iterdir() if p.name not in owned and not p.name.startswith(".")
        )
        if foreign:
            shown = ", ".join(foreign[:5]) + (" …" if len(foreign) > 5 else "")
            raise OutputPathError(
                f"{flag}: {folder} holds files this command did not write ({shown}); give an "
                "empty or new folder, or one written by an earlier run of the same command"
            )
    # probe the folder or, when it does not exist yet, its nearest existing ancestor (the
    # command creates the folder only when it writes, so a refused run leaves nothing)
    probe = resolved
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputPathError(f"{flag}: {probe} is not a folder; {folder} cannot be created")
    _probe_writable(probe, flag)
    return folder
