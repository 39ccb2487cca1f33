"""Where lagproof keeps what it computes once per machine: runs (:mod:`lagproof.cache`) and
compiled kernels (:mod:`lagproof.kernels`).  A module of its own so that both can find the
folder without importing each other."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_ENV", "CHECKOUT_DIRNAME", "default_cache_dir"]

#: Environment variable naming the cache directory.
CACHE_ENV = "LAGPROOF_CACHE_DIR"
#: Name of the cache folder in a source checkout (listed in .gitignore).
CHECKOUT_DIRNAME = ".lagproof-cache"


def default_cache_dir() -> Path:
    """Where the cache lives: ``$LAGPROOF_CACHE_DIR``, else the checkout's ``.lagproof-cache``.

    Returns
    -------
    Path
        ``$LAGPROOF_CACHE_DIR`` if set and not empty; else ``.lagproof-cache`` in the
        source checkout holding this package (a folder with ``pyproject.toml``
        above ``lagproof/``); else ``$XDG_CACHE_HOME/lagproof`` (default
        ``~/.cache/lagproof``).  Never relative to the working directory.
    """
    env = os.environ.get(CACHE_ENV, "").strip()
    if env:
        return Path(env).expanduser().resolve()
    root = Path(__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file():
        return root / CHECKOUT_DIRNAME
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or str(Path.home() / ".cache")
    return Path(base).expanduser().resolve() / "lagproof"
