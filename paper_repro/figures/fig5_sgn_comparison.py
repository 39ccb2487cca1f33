"""Fig. 5: "Comparison of curves of y = sgn(x) and y = x² sgn(x)".

The two robust terms of laws (12) and (3); data ``fig5_sgn_comparison.csv``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from lagproof.plotting_sim import save_figure, write_csv

STEM = "fig5_sgn_comparison"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    x = np.linspace(-2.0, 2.0, 801)
    y_sgn, y_sq = np.sign(x), x**2 * np.sign(x)
    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    # draw sgn as a step (the jump at 0 is the discontinuity)
    ax.plot(x[x < 0], y_sgn[x < 0], color="tab:red", lw=1.5, label="$y = \\mathrm{sgn}(x)$")
    ax.plot(x[x > 0], y_sgn[x > 0], color="tab:red", lw=1.5)
    ax.plot([0], [0], "o", color="tab:red", ms=3)
    ax.plot(x, y_sq, color="tab:blue", lw=1.5, label="$y = x^2\\,\\mathrm{sgn}(x)$")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_ylim(-2.2, 2.2)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    ax.set_title("Fig. 5: sgn(x) and x² sgn(x)")
    fig.tight_layout()
    paths = save_figure(fig, outdir, STEM)
    paths.append(write_csv(Path(outdir) / f"{STEM}.csv", ["x", "sgn", "x2sgn"], [x, y_sgn, y_sq]))
    return paths
