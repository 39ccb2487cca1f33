"""Fig. 7: "Joint angle velocities tracking results of system the (23) for leader's joint angle
velocity q̇0(t) with input control (14)".

Example 2, same run as Fig. 6; data ``fig7_ex2_velocities.csv``.
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import write_tracking_figure
from paper_repro.runs import paper_run, prefetch

STEM = "fig7_ex2_velocities"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    prefetch()  # cold cache: the other runs start in the background
    r = paper_run("example2")
    return write_tracking_figure(
        r, "dq", outdir, STEM, "Fig. 7: joint velocities, law (14), Example 2"
    )
