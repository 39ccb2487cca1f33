"""Fig. 9 -- NOT FROM THE PAPER: robustness Monte Carlo of Example 1 (laws (3) and (12)).

Empirical CDFs over perturbed replicas of Example 1 (:mod:`paper_repro.checks.beyond`:
``MC_REPLICAS`` replicas per perturbation family plus the nominal one, horizon
``MC_HORIZON`` s, ZOH ``MC_SAMPLE`` s): (a) residual tracking error of law (3) per
perturbation family, (b) settling time of law (3) with the paper's and the synthesised
gains, (c) chattering index (torque total variation per second) of law (3) against law
(12) on the same draws.  Data ``fig9_robustness_mc.csv`` (one row per replica and variant).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import NullFormatter

from lagproof._atomic import atomic_write_text
from lagproof.plotting_sim import save_figure
from paper_repro.checks.beyond import FAMILIES, MC_HORIZON, MC_SAMPLE, montecarlo_ex1

STEM = "fig9_robustness_mc"
COLUMNS = (
    "variant",
    "group",
    "replica",
    "status",
    "residual_q",
    "settling_time",
    "chattering_tv",
    "chattering_hf",
    "peak_torque",
    "disturbance_scale",
    "disturbance_freq",
    "hold",
    "noise_q",
    "noise_dq",
    "model_error_max",
    "plant_error_max",
)


def _cdf(ax, values, **kw) -> None:
    v = np.sort(np.asarray([x for x in values if np.isfinite(x)], float))
    if v.size:
        ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", **kw)


def _csv(rows: list[dict]) -> str:
    def cell(x):
        return f"{x:.7g}" if isinstance(x, float) else str(x)

    lines = [",".join(COLUMNS)]
    lines += [",".join(cell(r[c]) for c in COLUMNS) for r in rows]
    return "\n".join(lines) + "\n"


def make(outdir: Path) -> list[Path]:
    """Write the figure (PNG, PDF) and its data (CSV) into ``outdir``."""
    rows = montecarlo_ex1().rows
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.0))
    ax = axes[0]
    colours = plt.cm.tab10(np.arange(len(FAMILIES)))
    for c, g in zip(colours, FAMILIES, strict=True):
        _cdf(
            ax,
            [r["residual_q"] for r in rows if r["variant"] == "eq3-paper" and r["group"] == g],
            color=c,
            label=g,
        )
    nom = next(r for r in rows if r["variant"] == "eq3-paper" and r["group"] == "nominal")
    ax.axvline(nom["residual_q"], color="k", ls=":", lw=1, label="nominal")
    ax.set_xscale("log")
    ax.set_xlabel("residual max|q_i - q0| over the last 10 % (rad)")
    ax.set_ylabel("share of replicas")
    ax.set_title("(a) law (3), paper gains, per perturbation")
    ax.legend(fontsize=7)
    ax = axes[1]
    for v, c in (("eq3-paper", "tab:blue"), ("eq3-synthesised", "tab:green")):
        _cdf(ax, [r["settling_time"] for r in rows if r["variant"] == v], color=c, label=v)
    ax.set_xlabel("settling time |q_i - q0| < 0.05 rad (s); unsettled replicas omitted")
    ax.set_title("(b) law (3): paper vs synthesised gains")
    ax.legend(fontsize=7)
    ax = axes[2]
    for v, c in (("eq3-paper", "tab:blue"), ("eq12-paper", "tab:red")):
        _cdf(ax, [r["chattering_tv"] for r in rows if r["variant"] == v], color=c, label=v)
    ax.set_xscale("log")
    ax.set_xlabel("torque total variation per second, last 5 s (N m/s)")
    ax.set_title("(c) chattering: law (3) vs law (12), same draws")
    ax.legend(fontsize=7)
    for a in axes:
        a.grid(alpha=0.3)
        a.xaxis.set_minor_formatter(NullFormatter())  # no overlapping minor labels
    fig.suptitle(
        "Fig. 9 (NOT FROM THE PAPER): Monte Carlo of Example 1, "
        f"{len({r['replica'] for r in rows})} replicas, {MC_HORIZON.held:g} s, "
        f"ZOH {MC_SAMPLE.held * 1e3:g} ms",
        fontsize=10,
    )
    fig.tight_layout()
    paths = save_figure(fig, outdir, STEM)
    paths.append(atomic_write_text(Path(outdir) / f"{STEM}.csv", _csv(rows)))
    return paths
