"""Atomic file output: write to a temporary file in the target folder, then rename.

A failed run therefore never leaves a half-written figure, ledger or certificate.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "atomic_write_with"]


@contextlib.contextmanager
def atomic_path(target: Path | str) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    The temporary file keeps ``target``'s suffix so that writers which infer the
    format from the file name (``matplotlib.savefig``, ``numpy.savez``) work.
    On an exception the temporary file is removed and ``target`` is untouched.

    Parameters
    ----------
    target : Path or str
        The file to write; its folder is created if missing.

    Yields
    ------
    Path
        A fresh temporary file in ``target``'s folder (hidden, same suffix), to be
        written by the block; it is renamed onto ``target`` when the block exits
        normally, with permissions ``0666 & ~umask``.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}.", suffix=target.suffix)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates 0600 files; give the result the usual permissions (0666 & ~umask)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_bytes(target: Path | str, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically and return the path.

    Parameters
    ----------
    target : Path or str
        The file to write.
    data : bytes
        Its contents.

    Returns
    -------
    Path
        ``target``.
    """
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)


def atomic_write_text(target: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically and return the path.

    Parameters
    ----------
    target : Path or str
        The file to write.
    text : str
        Its contents, encoded as UTF-8.

    Returns
    -------
    Path
        ``target``.
    """
    return atomic_write_bytes(target, text.encode("utf-8"))


def atomic_write_with(target: Path | str, writer: Callable[[Path], object]) -> Path:
    """Call ``writer(tmp_path)`` and rename the result onto ``target``.

    Parameters
    ----------
    target : Path or str
        The file to write.
    writer : callable
        Called with the temporary path; must write the whole file there (its
        return value is ignored).

    Returns
    -------
    Path
        ``target``.
    """
    with atomic_path(target) as tmp:
        writer(tmp)
    return Path(target)
