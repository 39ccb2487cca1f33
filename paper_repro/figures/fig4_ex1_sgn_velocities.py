"""Fig. 4: "The joint angle velocity tracking results of the system (22) for leader joint angle
velocity q̇0(t) with input control (12)".

Example 1 under the sgn law (12), all parameters as for Fig. 3 (K3 = ``K3_DEFAULT``,
same sampling period).  An extra panel (``fig4_ex1_sgn_torque``) shows the applied
torque τ_11 at every sample over the last 0.5 s under (12) and under (3): the
chattering the paper describes, and that law (3) keeps a smaller part of it.
Data: ``fig4_ex1_sgn_velocities.csv`` and ``fig4_ex1_sgn_torque.csv``.
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import (
    plot_torque_zoom,
    plot_tracking,
    save_figure,
    tracking_columns,
    write_csv,
)
from paper_repro.runs import paper_run, prefetch

STEM = "fig4_ex1_sgn_velocities"
ZOOM_SPAN = 0.5


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF), the torque zoom and their data (CSV) into ``outdir``."""
    prefetch()  # cold cache: the other runs start in the background
    batch = paper_run("example1_batch")
    r12, r3 = batch[("eq12", "base")], batch[("eq3", "base")]
    fig = plot_tracking(r12, "dq", title="Fig. 4: joint velocities, law (12), Example 1")
    paths = save_figure(fig, outdir, STEM)
    header, cols = tracking_columns(r12, "dq")
    paths.append(write_csv(Path(outdir) / f"{STEM}.csv", header, cols))
    zoom = plot_torque_zoom([("law (12)", r12), ("law (3)", r3)], span=ZOOM_SPAN)
    paths += save_figure(zoom, outdir, "fig4_ex1_sgn_torque")
    w = r12.t_fine >= r12.t_fine[-1] - ZOOM_SPAN
    paths.append(
        write_csv(
            Path(outdir) / "fig4_ex1_sgn_torque.csv",
            ["t", "tau11_eq12", "tau11_eq3"],
            [r12.t_fine[w], r12.tau_fine[w, 0, 0], r3.tau_fine[w, 0, 0]],
        )
    )
    return paths
