"""One script per figure.

Each module ``figN_<what>.py`` has a docstring naming the paper's figure and its
caption, and a function ``make(outdir: pathlib.Path) -> list[pathlib.Path]`` that
writes the figure (PNG and PDF) and the data behind it atomically and returns the
paths written.  The module name's prefix before the first ``_`` is the figure's
command name (``python -m paper_repro fig1``).
"""

import importlib
import pkgutil
from types import ModuleType

__all__ = ["figure_modules"]


def figure_modules() -> dict[str, ModuleType]:
    """Map figure command names (``"fig1"``...) to their modules, in numeric order."""
    mods = {}
    for m in pkgutil.iter_modules(__path__):
        if m.name.startswith("fig"):
            mods[m.name.split("_", 1)[0]] = importlib.import_module(f"{__name__}.{m.name}")
    return dict(sorted(mods.items(), key=lambda kv: int("".join(filter(str.isdigit, kv[0])) or 0)))
