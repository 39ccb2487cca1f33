"""Fig. 1: "The position communication topology graph of the leader and four followers
nonidentical two-link manipulators".

The paper's figure is not in the text; the graph is reconstructed from the printed
``H`` of Example 1 (``a_ij = -h_ij``, ``b_i0`` = row sum) and drawn with the leader
distinguished and arrows in the information direction.  Data:
``fig1_topology_edges.csv`` (sender, receiver, weight) and ``fig1_topology_H.csv``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lagproof._atomic import atomic_write_text
from lagproof.graphs import LeaderGraph
from lagproof.plotting_graph import draw_leader_graph, save_figure_reproducibly
from paper_repro.data import H_PRINTED

STEM = "fig1_topology"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (two CSV files) into ``outdir``."""
    outdir = Path(outdir)
    g = LeaderGraph.from_H(H_PRINTED)
    fig = draw_leader_graph(g, title="Fig. 1 (reconstructed from the printed H)")
    paths = save_figure_reproducibly(fig, outdir, STEM)
    edges = "sender,receiver,weight\n" + "".join(f"{j},{i},{w:g}\n" for j, i, w in g.edges())
    paths.append(atomic_write_text(outdir / f"{STEM}_edges.csv", edges))
    H = "\n".join(",".join(f"{x:g}" for x in row) for row in np.asarray(g.H)) + "\n"
    paths.append(atomic_write_text(outdir / f"{STEM}_H.csv", H))
    return paths
