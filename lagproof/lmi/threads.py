"""Limit the OpenBLAS thread pools of numpy/scipy (shared machines)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

__all__ = ["blas_threads"]


@contextlib.contextmanager
def blas_threads(n: int = 1) -> Iterator[int]:
    """Temporarily limit the OpenBLAS thread pools loaded by numpy and scipy to ``n`` threads.

    On a shared 2-core machine multi-threaded OpenBLAS spins against other processes:
    a 2081 × 2081 Cholesky took 2.9 s with 2 threads versus 0.09 s with one.  Linux
    only (reads ``/proc/self/maps``); elsewhere a no-op.  Yields the number of pools set.
    """
    import ctypes
    import re

    pools = []
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        maps = ""
    for path in sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", maps))):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for suffix in ("64_", ""):
            get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
            put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
            if get is None or put is None:
                get = getattr(lib, f"openblas_get_num_threads{suffix}", None)
                put = getattr(lib, f"openblas_set_num_threads{suffix}", None)
            if get is not None and put is not None:
                pools.append((get(), put))
                put(int(n))
                break
    try:
        yield len(pools)
    finally:
        for old, put in pools:
            put(int(old))
