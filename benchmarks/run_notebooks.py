"""Re-execute the notebooks in place (top to bottom, fresh kernel), for their stored outputs.

Run it under the second floating-point environment that CI compares them in, so that the
stored numbers are the ones strict nbval checks::

    OPENBLAS_CORETYPE=Prescott OPENBLAS_NUM_THREADS=1 LAGPROOF_CACHE_DIR=.lagproof-cache-fp2 \\
        .venv/bin/python benchmarks/run_notebooks.py [notebooks/NN_name.ipynb ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]


def strip(paths: list[Path]) -> None:
    """Remove the execution time stamps from stored notebooks."""
    for p in paths:
        nb = nbformat.read(p, as_version=4)
        for cell in nb.cells:
            cell.get("metadata", {}).pop("execution", None)
        nbformat.write(nb, p)


def main(paths: list[str]) -> None:
    nbs = [Path(p) for p in paths] or sorted((ROOT / "notebooks").glob("*.ipynb"))
    for p in nbs:
        nb = nbformat.read(p, as_version=4)
        NotebookClient(
            nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(p.parent)}}
        ).execute()
        for cell in nb.cells:  # wall-clock stamps: noise in a stored notebook
            cell.get("metadata", {}).pop("execution", None)
        nbformat.write(nb, p)
        print(f"executed {p.relative_to(ROOT) if p.is_absolute() else p}")


if __name__ == "__main__":
    main(sys.argv[1:])
