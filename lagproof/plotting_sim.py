"""Plotting helpers for closed-loop runs (tracking curves, phase portraits, torque zooms).

The backend is left to the caller (``python -m paper_repro`` selects Agg; notebooks
use inline).  Figures are saved reproducibly: PNG without the
``Software`` entry, PDF without ``CreationDate``/``Producer``, written through
:func:`lagproof._atomic.atomic_path`.  Data files are CSV with a fixed number
format so that reruns are byte-identical.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from lagproof._atomic import atomic_path, atomic_write_text
from lagproof.simulate import SimulationResult

__all__ = [
    "AGENT_COLOURS",
    "csv_text",
    "decimate_indices",
    "plot_phase_portraits",
    "plot_torque_zoom",
    "plot_tracking",
    "save_figure",
    "tracking_columns",
    "write_csv",
    "write_tracking_figure",
]

#: One colour per follower (tab10), leader in black dashed.
AGENT_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")

_STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "svg.hashsalt": "lagproof",
}


def _colour(i: int) -> str:
    return AGENT_COLOURS[i % len(AGENT_COLOURS)]


def decimate_indices(result: SimulationResult, dt: float | None) -> np.ndarray:
    """Indices of ``result.t`` at spacing about ``dt`` (all samples if ``dt`` is None).

    Parameters
    ----------
    result : SimulationResult
        The run whose output times are decimated.
    dt : float or None
        Wanted spacing in seconds (rounded to a whole number of output samples, at
        least one); None keeps every sample.

    Returns
    -------
    ndarray of int
        Increasing indices into ``result.t``, starting at 0.
    """
    if dt is None:
        return np.arange(result.t.size)
    step = max(1, round(dt / float(np.median(np.diff(result.t)))))
    return np.arange(0, result.t.size, step)


def plot_tracking(
    result: SimulationResult,
    which: str = "q",
    *,
    dt: float | None = 0.05,
    title: str | None = None,
) -> plt.Figure:
    """One panel per joint: every follower's ``q_ij`` (or ``q̇_ij``) and the leader's.

    Parameters
    ----------
    result : SimulationResult
        The closed-loop run.
    which : {"q", "dq"}
        Plot positions ``q`` or velocities ``q̇``.
    dt : float, optional
        Plot spacing in seconds (decimation of the stored output).
    title : str, optional
        Title of the top panel.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, ``result.n`` panels stacked vertically (not closed).

    Raises
    ------
    ValueError
        ``which`` is neither ``"q"`` nor ``"dq"``.
    """
    if which not in ("q", "dq"):
        raise ValueError(f"which must be 'q' or 'dq', got {which!r}")
    idx = decimate_indices(result, dt)
    t = result.t[idx]
    x = (result.q if which == "q" else result.dq)[idx]
    x0 = (result.q0 if which == "q" else result.dq0)[idx]
    sym, unit = ("q", "rad") if which == "q" else (r"\dot q", "rad/s")
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(
            result.n, 1, figsize=(6.4, 2.1 * result.n), sharex=True, squeeze=False
        )
        for j, ax in enumerate(axes[:, 0]):
            for i in range(result.N):
                ax.plot(
                    t,
                    x[:, i, j],
                    color=_colour(i),
                    lw=1.0,
                    label=f"${sym}_{{{i + 1}{j + 1}}}$ (follower {i + 1})",
                )
            ax.plot(t, x0[:, j], "k--", lw=1.2, label=f"${sym}_{{0{j + 1}}}$ (leader)")
            ax.set_ylabel(f"joint {j + 1}: ${sym}$ [{unit}]")
            ax.legend(loc="upper right", ncol=3)
        axes[-1, 0].set_xlabel("time t [s]")
        if title:
            axes[0, 0].set_title(title)
        fig.tight_layout()
    return fig


def plot_torque_zoom(
    results: Sequence[tuple[str, SimulationResult]],
    agent: int = 0,
    joint: int = 0,
    span: float = 0.5,
) -> plt.Figure:
    """The applied torque ``τ_ij`` at every sample over the last ``span`` seconds.

    Uses ``tau_fine`` (full-rate record of a sampled-data run).

    Parameters
    ----------
    results : sequence of (str, SimulationResult)
        Labelled runs, drawn in order on the same axes.
    agent, joint : int
        0-based agent and joint of the torque ``τ_ij`` shown.
    span : float
        Length in seconds of the final window shown.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not closed).

    Raises
    ------
    ValueError
        A result has no full-rate torque record (run without ``fine_window``).
    """
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 2.4))
        for k, (label, r) in enumerate(results):
            if r.t_fine is None:
                raise ValueError(f"result {label!r} has no full-rate torque (fine_window)")
            w = r.t_fine >= r.t_fine[-1] - span
            ax.step(
                r.t_fine[w],
                r.tau_fine[w, agent, joint],
                where="post",
                lw=0.8,
                color=_colour(k),
                label=label,
            )
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"$\\tau_{{{agent + 1}{joint + 1}}}$ [N m]")
        ax.legend(loc="upper right")
        fig.tight_layout()
    return fig


def plot_phase_portraits(
    result: SimulationResult,
    windows: dict[str, tuple[float, float]],
    *,
    highlight: str = "late",
    dt: float | None = 0.02,
) -> plt.Figure:
    """``q_ij`` against ``q̇_ij`` per joint on ``windows["full"]``; ``windows[highlight]`` in purple.

    Parameters
    ----------
    result : SimulationResult
        The closed-loop run.
    windows : dict
        Needs a ``"full"`` window; ``highlight`` names the sub-window drawn in purple.
        Values are ``(t_start, t_final)`` in seconds.
    highlight : str
        Key of ``windows`` drawn in purple over the full window.
    dt : float, optional
        Plot spacing in seconds (see :func:`decimate_indices`).

    Returns
    -------
    matplotlib.figure.Figure
        One phase-plane panel per joint (not closed).

    Raises
    ------
    ValueError
        ``windows`` lacks ``"full"`` or ``highlight``.
    """
    if "full" not in windows or highlight not in windows:
        raise ValueError(f"windows must contain 'full' and {highlight!r}, got {sorted(windows)}")
    idx = decimate_indices(result, dt)
    t, q, dq = result.t[idx], result.q[idx], result.dq[idx]
    q0, dq0 = result.q0[idx], result.dq0[idx]
    lo, hi = windows["full"]
    late_lo, late_hi = windows[highlight]
    w = (t >= lo) & (t <= hi)
    wl = (t >= late_lo) & (t <= late_hi)
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(1, result.n, figsize=(3.3 * result.n, 3.2), squeeze=False)
        for j, ax in enumerate(axes[0]):
            for i in range(result.N):
                ax.plot(
                    q[w, i, j], dq[w, i, j], color=_colour(i), lw=0.7, label=f"follower {i + 1}"
                )
                ax.plot(q[wl, i, j], dq[wl, i, j], color="purple", lw=1.4)
            ax.plot(q0[w, j], dq0[w, j], "k--", lw=1.0, label="leader")
            ax.set_xlabel(f"$q_{{i{j + 1}}}$ [rad]")
            ax.set_ylabel(f"$\\dot q_{{i{j + 1}}}$ [rad/s]")
            ax.set_title(f"joint {j + 1}; purple: t in [{late_lo:g}, {late_hi:g}] s")
        axes[0, 0].legend(loc="lower left", fontsize=7)
        fig.tight_layout()
    return fig


def save_figure(fig: plt.Figure, outdir: Path, stem: str) -> list[Path]:
    """Save ``fig`` as ``stem.png`` and ``stem.pdf`` reproducibly and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; it is closed afterwards.
    outdir : path-like
        Output directory.
    stem : str
        File name without extension.

    Returns
    -------
    list of Path
        The PNG and PDF paths written (atomically, without volatile metadata).
    """
    outdir = Path(outdir)
    paths = []
    for ext, meta in (
        ("png", {"Software": None}),
        ("pdf", {"CreationDate": None, "Producer": None, "Creator": None}),
    ):
        target = outdir / f"{stem}.{ext}"
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=ext, dpi=150, metadata=meta)
        paths.append(target)
    plt.close(fig)
    return paths


def csv_text(header: Sequence[str], columns: Sequence[np.ndarray], fmt: str = "%.7g") -> str:
    """CSV text with a header line and a fixed number format (deterministic).

    Seven significant digits by default: what an integration at ``rtol = 1e-8`` (the
    library default) guarantees over a long run; more digits would store rounding noise
    that differs between machines.

    Parameters
    ----------
    header : sequence of str
        Column names, one per column.
    columns : sequence of array_like
        Equal-length 1-D columns (converted to float).
    fmt : str
        ``%``-format of every number.

    Returns
    -------
    str
        The CSV text, newline-terminated.

    Raises
    ------
    ValueError
        The number of header names differs from the number of columns.
    """
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    if data.shape[1] != len(header):
        raise ValueError(f"{len(header)} header names for {data.shape[1]} columns")
    rows = [",".join(fmt % v for v in row) for row in data]
    return ",".join(header) + "\n" + "\n".join(rows) + "\n"


def write_csv(path: Path, header: Sequence[str], columns: Sequence[np.ndarray]) -> Path:
    """Write :func:`csv_text` atomically to ``path``.

    Parameters
    ----------
    path : path-like
        Target file.
    header : sequence of str
        Column names.
    columns : sequence of array_like
        Equal-length 1-D columns.

    Returns
    -------
    Path
        The path written.
    """
    return atomic_write_text(path, csv_text(header, columns))


def tracking_columns(
    result: SimulationResult, which: str = "q", dt: float | None = 0.05
) -> tuple[list[str], list[np.ndarray]]:
    """Header and columns (t, leader, followers) of a tracking figure's data.

    Parameters
    ----------
    result : SimulationResult
        The closed-loop run.
    which : {"q", "dq"}
        Positions or velocities.
    dt : float or None
        Spacing in seconds (see :func:`decimate_indices`).

    Returns
    -------
    header : list of str
        ``t``, then per joint ``j`` the leader ``{which}0_j`` and followers ``{which}i_j``
        (1-based).
    columns : list of ndarray
        The matching columns.
    """
    idx = decimate_indices(result, dt)
    x = (result.q if which == "q" else result.dq)[idx]
    x0 = (result.q0 if which == "q" else result.dq0)[idx]
    header, cols = ["t"], [result.t[idx]]
    for j in range(result.n):
        header.append(f"{which}0_{j + 1}")
        cols.append(x0[:, j])
        for i in range(result.N):
            header.append(f"{which}{i + 1}_{j + 1}")
            cols.append(x[:, i, j])
    return header, cols


def write_tracking_figure(
    result: SimulationResult, which: str, outdir: Path, stem: str, title: str
) -> list[Path]:
    """:func:`plot_tracking` saved as ``stem.png``/``stem.pdf`` plus its data ``stem.csv``.

    The figure scripts of the paper's tracking plots (Figs. 2, 3, 6, 7) are this call.

    Parameters
    ----------
    result : SimulationResult
        The closed-loop run.
    which : {"q", "dq"}
        Positions or velocities.
    outdir : path-like
        Output directory.
    stem : str
        File name without extension.
    title : str
        Figure title.

    Returns
    -------
    list of Path
        The PNG, PDF and CSV paths written.
    """
    paths = save_figure(plot_tracking(result, which, title=title), outdir, stem)
    header, cols = tracking_columns(result, which)
    paths.append(write_csv(Path(outdir) / f"{stem}.csv", header, cols))
    return paths
