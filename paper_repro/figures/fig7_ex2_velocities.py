"""Fig. 7: "Joint angle velocities tracking results of system the (23) for leader's joint angle
velocity q̇0(t) with input control (14)".

Example 2, same run as Fig. 6; data ``fig7_ex2_velocities.csv``.
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import plot_tracking, save_figure, tracking_columns, write_csv
from paper_repro.examples import run_example2

STEM = "fig7_ex2_velocities"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    r = run_example2()
    fig = plot_tracking(r, "dq", title="Fig. 7: joint velocities, law (14), Example 2")
    paths = save_figure(fig, outdir, STEM)
    header, cols = tracking_columns(r, "dq")
    paths.append(write_csv(Path(outdir) / f"{STEM}.csv", header, cols))
    return paths
