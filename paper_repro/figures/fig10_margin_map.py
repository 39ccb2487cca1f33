"""Fig. 10 -- NOT FROM THE PAPER: Theorem 1's certified margin over Remark 1's gain family.

The joint margin ``max{t : Φ(P) ⪰ tI, P ⪰ tI, PH + HᵀP ⪰ tI}`` on Example 1's graph for
``K1 = K2 = K3 = k``, scalar ``β`` (Remark 1) on a log grid
(:mod:`paper_repro.checks.beyond`: ``MAP_K`` x ``MAP_BETA``), every point decided
exactly (crosses: no certificate); marked: the paper's gains projected onto the family
(same controller scale σ), the line of equal σ through them, and the synthesised
per-joint gains projected likewise.  Data ``fig10_margin_map.csv``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import NullFormatter

from lagproof.plotting_sim import save_figure, write_csv
from lagproof.synthesis import GainFamily
from paper_repro.checks.beyond import margin_map_ex1, synthesis_ex1

STEM = "fig10_margin_map"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    mp = margin_map_ex1()
    syn = synthesis_ex1()
    fam = GainFamily("scalar", 4, 2)
    K, B = np.meshgrid(mp.xs, mp.ys)
    M = mp.margins
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    pos = np.where(M > 0, M, np.nan)
    pc = ax.pcolormesh(K, B, np.log10(pos), shading="nearest", cmap="viridis")
    fig.colorbar(pc, ax=ax, label="log10 joint margin t (feasible points)")
    proven = np.array(mp.proven, dtype=bool)
    ax.plot(K[~proven], B[~proven], "x", color="tab:red", ms=5, label="no certificate")
    rk, rb = mp.reference
    ax.plot(rk, rb, "*", color="white", mec="k", ms=14, label="paper's gains (projected)")
    kk = np.geomspace(mp.xs[0], mp.xs[-1], 50)
    ax.plot(kk, rk * rb / kk, "--", color="w", lw=1, label="equal controller scale σ")
    sk, sb = fam.coordinates(syn.best.gains())
    ax.plot(sk, sb, "o", color="tab:orange", mec="k", ms=9, label="synthesised (projected)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(mp.xs[0] / 1.2, mp.xs[-1] * 1.2)
    ax.set_ylim(mp.ys[0] / 1.2, mp.ys[-1] * 1.2)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_minor_formatter(NullFormatter())  # no overlapping minor labels
    ax.set_xlabel("k  (K1 = K2 = K3 = k)")
    ax.set_ylabel("β")
    ax.set_title("Fig. 10 (NOT FROM THE PAPER): certified margin, Remark 1 family", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    paths = save_figure(fig, outdir, STEM)
    paths.append(
        write_csv(
            Path(outdir) / f"{STEM}.csv",
            ["k", "beta", "margin", "proven"],
            [K.ravel(), B.ravel(), M.ravel(), proven.ravel().astype(float)],
        )
    )
    return paths
