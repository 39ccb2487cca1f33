"""Fig. 8: "Joint angle and velocity phase portraits of adaptive tracking controlled uncertain
system (23), t ∈ [2.25, 80] s. For circular portraits of purple, t ∈ [67.5, 80] s".

Example 2, same run as Figs. 6-7; windows from ``paper_repro.data.FIG8_WINDOWS``;
data ``fig8_ex2_phase.csv`` (t, leader and followers' q and q̇ on the full window).
"""

from __future__ import annotations

from pathlib import Path

from lagproof.plotting_sim import decimate_indices, plot_phase_portraits, save_figure, write_csv
from paper_repro.data import FIG8_WINDOWS
from paper_repro.runs import paper_run, prefetch

STEM = "fig8_ex2_phase"
DT = None  # every stored sample (0.01 s): the early transient oscillates too fast for 0.04 s


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    prefetch()  # cold cache: the other runs start in the background
    r = paper_run("example2")
    fig = plot_phase_portraits(r, FIG8_WINDOWS, dt=DT)
    paths = save_figure(fig, outdir, STEM)
    lo, hi = FIG8_WINDOWS["full"]
    idx = decimate_indices(r, DT)
    idx = idx[(r.t[idx] >= lo) & (r.t[idx] <= hi)]
    header, cols = ["t"], [r.t[idx]]
    for j in range(r.n):
        header += [f"q0_{j + 1}", f"dq0_{j + 1}"]
        cols += [r.q0[idx, j], r.dq0[idx, j]]
        for i in range(r.N):
            header += [f"q{i + 1}_{j + 1}", f"dq{i + 1}_{j + 1}"]
            cols += [r.q[idx, i, j], r.dq[idx, i, j]]
    paths.append(write_csv(Path(outdir) / f"{STEM}.csv", header, cols))
    return paths
