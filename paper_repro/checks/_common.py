"""Helpers shared by the check modules (private: not a check module, no ``claims()``)."""

from __future__ import annotations

__all__ = ["NB_LMI", "sig"]

#: The notebook that displays the graph, Theorem 1 LMI and Theorem 2 threshold checks.
NB_LMI = "notebooks/02_lmi_feasibility.ipynb"


def sig(x: float, digits: int = 6) -> float:
    """``x`` rounded to ``digits`` significant digits (display rounding of ledger values).

    Parameters
    ----------
    x : float
    digits : int

    Returns
    -------
    float
    """
    return float(f"{x:.{digits}g}")
