"""Fig. 3: "The joint angle velocity tracking results of the system (22) for leader joint angle
velocity q̇0(t) with input control (3)".

Example 1, law (3), same run as Fig. 2; data ``fig3_ex1_velocities.csv``.
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import plot_tracking, save_figure, tracking_columns, write_csv
from paper_repro.examples import run_example1_batch

STEM = "fig3_ex1_velocities"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    r = run_example1_batch()[("eq3", "base")]
    fig = plot_tracking(r, "dq", title="Fig. 3: joint velocities, law (3), Example 1")
    paths = save_figure(fig, outdir, STEM)
    header, cols = tracking_columns(r, "dq")
    paths.append(write_csv(Path(outdir) / f"{STEM}.csv", header, cols))
    return paths
