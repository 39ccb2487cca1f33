"""Drawing leader-follower graphs (Fig. 1) reproducibly.

Nodes are placed by breadth-first depth from the leader (leader on top), so the
layout is deterministic; arrows point in the direction information flows
(``j -> i`` when agent ``i`` receives from agent ``j``, i.e. ``a_ij > 0``).
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import FancyArrowPatch

from lagproof._atomic import atomic_path
from lagproof.graphs import LeaderGraph

__all__ = ["draw_leader_graph", "graph_layout", "save_figure_reproducibly"]


def graph_layout(graph: LeaderGraph) -> dict[int, tuple[float, float]]:
    """Positions of nodes ``0..N``: rows by BFS depth from the leader, sorted by label.

    Parameters
    ----------
    graph : LeaderGraph
        The graph (node 0 is the leader).

    Returns
    -------
    dict of int to (float, float)
        ``(x, y)`` of every node the leader reaches: ``y = -depth``, nodes of one
        depth centred on ``x = 0`` one unit apart.
    """
    depth = {0: 0}
    queue = deque([0])
    out_edges: dict[int, list[int]] = {k: [] for k in range(graph.N + 1)}
    for j, i, _ in graph.edges():
        out_edges[j].append(i)
    while queue:
        u = queue.popleft()
        for v in out_edges[u]:
            if v not in depth:
                depth[v] = depth[u] + 1
                queue.append(v)
    levels: dict[int, list[int]] = {}
    for node, d in sorted(depth.items()):
        levels.setdefault(d, []).append(node)
    pos = {}
    for d, nodes in levels.items():
        for k, node in enumerate(nodes):
            pos[node] = (k - (len(nodes) - 1) / 2, -float(d))
    return pos


def draw_leader_graph(graph: LeaderGraph, title: str | None = None) -> plt.Figure:
    """Draw ``graph``: leader as a black square, followers as circles, information arrows.

    Edge labels show weights when some weight differs from 1.

    Parameters
    ----------
    graph : LeaderGraph
        The graph to draw (the layout of :func:`graph_layout`).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not saved, not closed).
    """
    pos = graph_layout(graph)
    fig, ax = plt.subplots(figsize=(4.6, 3.8))
    edges = graph.edges()
    show_w = any(w != 1.0 for _, _, w in edges)
    pairs = {(j, i) for j, i, _ in edges}
    for j, i, w in edges:
        curved = (i, j) in pairs  # two-way link: bend both arrows apart
        arrow = FancyArrowPatch(
            pos[j],
            pos[i],
            arrowstyle="-|>",
            mutation_scale=14,
            lw=1.3,
            color="tab:red" if j == 0 else "0.25",
            shrinkA=14,
            shrinkB=14,
            connectionstyle="arc3,rad=0.25" if curved else "arc3,rad=0.0",
            zorder=1,
        )
        ax.add_patch(arrow)
        if show_w:
            mx, my = (np.array(pos[j]) + np.array(pos[i])) / 2
            ax.text(
                mx,
                my,
                f"{w:g}",
                fontsize=7,
                ha="center",
                va="center",
                bbox={"fc": "white", "ec": "none", "pad": 0.5},
            )
    for node, (x, y) in pos.items():
        if node == 0:
            ax.scatter([x], [y], s=520, marker="s", c="black", zorder=2)
            ax.text(x, y, "0", color="white", ha="center", va="center", fontsize=10, zorder=3)
            ax.text(x + 0.28, y, "leader", ha="left", va="center", fontsize=8)
        else:
            ax.scatter([x], [y], s=520, marker="o", c="tab:blue", zorder=2)
            ax.text(x, y, str(node), color="white", ha="center", va="center", fontsize=10, zorder=3)
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 0.8, max(xs) + 0.8)
    ax.set_ylim(min(ys) - 0.6, max(ys) + 0.6)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.plot([], [], color="tab:red", lw=1.3, label="leader → pinned follower ($b_{i0}>0$)")
    ax.plot([], [], color="0.25", lw=1.3, label="$j \\to i$: $i$ receives from $j$ ($a_{ij}>0$)")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.12), fontsize=7, frameon=False)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def save_figure_reproducibly(fig: plt.Figure, outdir: Path, stem: str) -> list[Path]:
    """Save ``fig`` as PNG and PDF without timestamps/software tags (byte-identical reruns).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; closed afterwards.
    outdir : Path
        Output folder (created if missing).
    stem : str
        File name without suffix.

    Returns
    -------
    list of Path
        ``outdir/stem.png`` and ``outdir/stem.pdf``, each written atomically.
    """
    paths = []
    for ext, meta in (
        ("png", {"Software": None}),
        ("pdf", {"CreationDate": None, "Producer": None, "Creator": None}),
    ):
        target = Path(outdir) / f"{stem}.{ext}"
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=ext, dpi=150, metadata=meta)
        paths.append(target)
    plt.close(fig)
    return paths
