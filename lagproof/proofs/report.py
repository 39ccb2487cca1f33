"""Markdown/LaTeX renderings of decided proof steps and Lyapunov corroborations.

Used by the notebooks (``IPython.display.Markdown``) and by the ledger notes;
everything shown is computed by :mod:`lagproof.proofs`.
"""

from __future__ import annotations

from collections.abc import Sequence

from lagproof.proofs.core import (
    FOLLOWS,
    FOLLOWS_AFTER_CORRECTION,
    FOLLOWS_UNDER_ASSUMPTIONS,
    NETWORK_SCOPE,
    StepCheck,
)

__all__ = [
    "corroboration_markdown",
    "errors_markdown",
    "gaps_markdown",
    "step_markdown",
    "steps_table_markdown",
    "survival_markdown",
    "theorem_survives",
    "verdict_counts",
]

_BADGE = {
    FOLLOWS: "follows",
    FOLLOWS_AFTER_CORRECTION: "**follows after correction**",
    FOLLOWS_UNDER_ASSUMPTIONS: "**follows under unchecked assumptions**",
}
_PROVED = (FOLLOWS, FOLLOWS_AFTER_CORRECTION, FOLLOWS_UNDER_ASSUMPTIONS)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def step_markdown(step: StepCheck) -> str:
    """One step as Markdown: paper's line, derived line, verdict, residual, correction.

    Parameters
    ----------
    step : StepCheck
        A decided step.

    Returns
    -------
    str
        A heading and a bullet list: the paper's and the derived line (LaTeX), the
        verdict and its method, the printed line's residual when it fails, the
        correction when it fixes the step, unchecked assumptions, scope and notes.
    """
    verdict = _BADGE.get(step.verdict, f"**{step.verdict}**")
    lines = [
        f"#### `{step.id}` — {step.paper_ref}",
        "",
        step.statement,
        "",
        f"- paper: $${step.paper_line}$$",
        f"- derived: $${step.derived_line}$$",
        f"- verdict: {verdict} (decided by: {step.method})",
    ]
    if not step.printed.holds:
        lines.append(f"- residual of the printed line: $${step.residual_latex}$$")
    fixed = step.corrected is not None and step.corrected.holds and not step.printed.holds
    if step.correction and fixed:
        lines.append(f"- correction: {step.correction}")
    if step.unchecked:
        lines.append(f"- not checked (assumed): {step.unchecked}")
    if step.scope != NETWORK_SCOPE:
        lines.append(f"- decided on: {step.scope}")
    if step.notes:
        lines.append(f"- notes: {step.notes}")
    return "\n".join(lines) + "\n"


def steps_table_markdown(steps: Sequence[StepCheck]) -> str:
    """Summary table ``id | paper ref | verdict | correction``.

    Parameters
    ----------
    steps : sequence of StepCheck
        Decided steps (e.g. from :func:`~lagproof.proofs.theorem1.theorem1_steps`).

    Returns
    -------
    str
        A Markdown table, one row per step; the correction is shown only when the
        printed line fails and the corrected one follows.
    """
    rows = ["| step | paper ref | verdict | correction |", "|---|---|---|---|"]
    for s in steps:
        shown = not s.printed.holds and s.corrected is not None and s.corrected.holds
        corr = s.correction if shown else ""
        rows.append(f"| `{s.id}` | {_cell(s.paper_ref)} | {s.verdict} | {_cell(corr)} |")
    return "\n".join(rows) + "\n"


def verdict_counts(steps: Sequence[StepCheck]) -> dict[str, int]:
    """Number of steps per verdict.

    Parameters
    ----------
    steps : sequence of StepCheck
        Decided steps (e.g. from :func:`~lagproof.proofs.theorem1.theorem1_steps`).

    Returns
    -------
    dict of str to int
        Verdict -> count, sorted by verdict; verdicts with no step are absent.
    """
    out: dict[str, int] = {}
    for s in steps:
        out[s.verdict] = out.get(s.verdict, 0) + 1
    return dict(sorted(out.items()))


def corroboration_markdown(results: Sequence, digits: int = 3) -> str:
    """Table of :class:`~lagproof.proofs.corroborate.Corroboration` traces.

    Parameters
    ----------
    results : sequence of Corroboration
        The corroborated closed loops, each with its Lyapunov traces.
    digits : int
        Significant digits shown (few, so that notebook outputs are identical across
        machines even for the discontinuous law (3), whose trajectories are sensitive
        to rounding at the sign switches).

    Returns
    -------
    str
        A Markdown table, one row per (closed loop, Lyapunov function).

    Raises
    ------
    ValueError
        If ``digits < 1``.
    """
    if digits < 1:
        raise ValueError(f"digits must be >= 1, got {digits}")

    def g(x: float) -> str:
        return f"{x:.{digits}g}"

    rows = [
        "| example | law | function | V(0) | V(T) | max one-step increase | tol | non-increasing |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in results:
        for tr in c.traces:
            rows.append(
                f"| {c.example} (T = {c.t_final:g} s, h = {c.h:g} s) | {_cell(c.law)} | "
                f"{tr.name} | {g(tr.V0)} | {g(tr.V_end)} | {g(tr.max_increase)} | "
                f"{g(tr.tol)} | {tr.nonincreasing} |"
            )
    return "\n".join(rows) + "\n"


def errors_markdown(result, digits: int = 3) -> str:
    """Per-agent tracking errors ``‖q_i − q0‖`` at ``t = 0`` and ``t = T`` as a table.

    Parameters
    ----------
    result : Corroboration
        Anything with ``initial_errors`` and ``final_errors`` (one value per agent).
    digits : int
        Significant digits shown.

    Returns
    -------
    str
        A Markdown table, one row per agent (numbered from 1).
    """
    rows = ["| agent | at t = 0 | at t = T |", "|---|---|---|"]
    for i, (e0, e1) in enumerate(zip(result.initial_errors, result.final_errors, strict=True)):
        rows.append(f"| {i + 1} | {e0:.{digits}g} | {e1:.{digits}g} |")
    return "\n".join(rows) + "\n"


def theorem_survives(steps: Sequence[StepCheck], prefix: str) -> bool:
    """True when every step whose id starts with ``prefix`` was proved in some form.

    "Proved" includes "follows after correction" and "follows under unchecked
    assumptions" (see :func:`survival_markdown` for how the latter is reported).
    The remarks (ids ``rem…``) are excluded by choosing ``prefix="thm1"``/``"thm2"``.

    Parameters
    ----------
    steps : sequence of StepCheck
        Decided steps (e.g. from :func:`~lagproof.proofs.theorem1.theorem1_steps`).
    prefix : str
        Step id prefix selecting the theorem's steps.

    Returns
    -------
    bool
        Whether every selected step has a "proved" verdict.

    Raises
    ------
    ValueError
        If no step id starts with ``prefix``.
    """
    chosen = [s for s in steps if s.id.startswith(prefix)]
    if not chosen:
        raise ValueError(f"no step id starts with {prefix!r}")
    return all(s.verdict in _PROVED for s in chosen)


def survival_markdown(steps: Sequence[StepCheck], prefix: str, name: str) -> str:
    """One-paragraph verdict on a theorem from its decided steps.

    Parameters
    ----------
    steps : sequence of StepCheck
        Decided steps (e.g. from :func:`~lagproof.proofs.theorem1.theorem1_steps`).
    prefix : str
        Step id prefix selecting the theorem's steps (``"thm1"``, ``"thm2"``).
    name : str
        The theorem's name as shown (e.g. ``"Theorem 1"``).

    Returns
    -------
    str
        Markdown: the counts by verdict and whether (and under which unchecked
        hypotheses) the corrected theorem survives.
    """
    counts = verdict_counts([s for s in steps if s.id.startswith(prefix)])
    ok = theorem_survives(steps, prefix)
    fixed = counts.get(FOLLOWS_AFTER_CORRECTION, 0)
    assumed = [
        s.id for s in steps if s.id.startswith(prefix) and s.verdict == FOLLOWS_UNDER_ASSUMPTIONS
    ]
    text = ", ".join(f"{k}: {v}" for k, v in counts.items())
    if not ok:
        verdict = "some step does not follow even after correction"
    else:
        verdict = f"every displayed step follows, {fixed} of them only after the correction shown"
        if assumed:
            verdict += (
                "; the convergence conclusion ("
                + ", ".join(f"`{a}`" for a in assumed)
                + ") additionally rests on hypotheses that were not checked (listed with the "
                "step), so the theorem survives for the corrected statement only under them"
            )
        else:
            verdict += ", so the conclusion survives for the corrected statement"
    return f"**{name}** — steps by verdict ({text}); {verdict}.\n"


def gaps_markdown(results: Sequence, digits: int = 3) -> str:
    """Table of the pointwise bound gaps of (10) (:class:`~.corroborate.BoundGap`).

    Parameters
    ----------
    results : sequence of Corroboration
        Closed loops whose ``gaps`` hold the bound gaps along the trajectory.
    digits : int
        Significant digits shown.

    Returns
    -------
    str
        A Markdown table, one row per (closed loop, Φ reading).
    """
    rows = ["| law | Φ | min gap | max gap | bound holds |", "|---|---|---|---|---|"]
    for c in results:
        for gp in c.gaps:
            rows.append(
                f"| {_cell(c.law)} | {gp.name} | {gp.min_gap:.{digits}g} | "
                f"{gp.max_gap:.{digits}g} | {gp.holds} |"
            )
    return "\n".join(rows) + "\n"
