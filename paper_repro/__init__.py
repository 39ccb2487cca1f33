"""Reproduction of the paper: its data, its figures and the claims ledger.

``python -m paper_repro`` regenerates ``figures/`` and the ledger;
``python -m paper_repro claims --json`` prints the ledger;
``python -m paper_repro fig2`` makes one figure.
"""

from pathlib import Path

#: Repository root (paths are built from the package location, never the working directory).
ROOT = Path(__file__).resolve().parent.parent
#: Where generated figures, their data and the ledger go.
FIGURES = ROOT / "figures"

__all__ = ["FIGURES", "ROOT"]
