"""Fig. 2: "The joint angle tracking results of the system (22) for leader joint angle q0(t)
with input control (3)".

Example 1, law (3) (compact coupling reading, K3 = ``K3_DEFAULT``), sampled-data
run at ``SAMPLE_PERIOD``; data ``fig2_ex1_angles.csv`` (t, leader, followers).
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import write_tracking_figure
from paper_repro.runs import paper_run, prefetch

STEM = "fig2_ex1_angles"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    prefetch()  # cold cache: the other runs start in the background
    r = paper_run("example1_batch")[("eq3", "base")]
    return write_tracking_figure(r, "q", outdir, STEM, "Fig. 2: joint angles, law (3), Example 1")
