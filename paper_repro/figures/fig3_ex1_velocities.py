"""Fig. 3: "The joint angle velocity tracking results of the system (22) for leader joint angle
velocity q̇0(t) with input control (3)".

Example 1, law (3), same run as Fig. 2; data ``fig3_ex1_velocities.csv``.
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import write_tracking_figure
from paper_repro.runs import paper_run, prefetch

STEM = "fig3_ex1_velocities"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    prefetch()  # cold cache: the other runs start in the background
    r = paper_run("example1_batch")[("eq3", "base")]
    return write_tracking_figure(
        r, "dq", outdir, STEM, "Fig. 3: joint velocities, law (3), Example 1"
    )
