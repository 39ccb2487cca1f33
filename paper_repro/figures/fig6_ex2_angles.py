"""Fig. 6: "Joint angle tracking results of the system (23) for leader's joint angle q0(t)
with input control (14)".

Example 2, law (14) with adaptation (15), adaptive ``solve_ivp`` run; data
``fig6_ex2_angles.csv``.
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import write_tracking_figure
from paper_repro.runs import paper_run, prefetch

STEM = "fig6_ex2_angles"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    prefetch()  # cold cache: the other runs start in the background
    r = paper_run("example2")
    return write_tracking_figure(r, "q", outdir, STEM, "Fig. 6: joint angles, law (14), Example 2")
