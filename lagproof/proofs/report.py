"""Markdown/LaTeX renderings of decided proof steps and Lyapunov corroborations.

Used by the notebooks (``IPython.display.Markdown``) and by the ledger notes;
everything shown is computed by :mod:`lagproof.proofs`.
"""

from __future__ import annotations

from collections.abc import Sequence

from lagproof.proofs.core import FOLLOWS, FOLLOWS_AFTER_CORRECTION, StepCheck

__all__ = ["corroboration_markdown", "step_markdown", "steps_table_markdown", "verdict_counts"]

_BADGE = {FOLLOWS: "follows", FOLLOWS_AFTER_CORRECTION: "**follows after correction**"}


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def step_markdown(step: StepCheck) -> str:
    """One step as Markdown: paper's line, derived line, verdict, residual, correction."""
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
    if step.correction and step.verdict == FOLLOWS_AFTER_CORRECTION:
        lines.append(f"- correction: {step.correction}")
    if step.notes:
        lines.append(f"- notes: {step.notes}")
    return "\n".join(lines) + "\n"


def steps_table_markdown(steps: Sequence[StepCheck]) -> str:
    """Summary table ``id | paper ref | verdict | correction``."""
    rows = ["| step | paper ref | verdict | correction |", "|---|---|---|---|"]
    for s in steps:
        corr = s.correction if s.verdict == FOLLOWS_AFTER_CORRECTION else ""
        rows.append(f"| `{s.id}` | {_cell(s.paper_ref)} | {s.verdict} | {_cell(corr)} |")
    return "\n".join(rows) + "\n"


def verdict_counts(steps: Sequence[StepCheck]) -> dict[str, int]:
    """Number of steps per verdict."""
    out: dict[str, int] = {}
    for s in steps:
        out[s.verdict] = out.get(s.verdict, 0) + 1
    return dict(sorted(out.items()))


def corroboration_markdown(results: Sequence) -> str:
    """Table of :class:`~lagproof.proofs.corroborate.Corroboration` traces."""
    rows = [
        "| example | law | function | V(0) | V(T) | max one-step increase | tol | non-increasing |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in results:
        for tr in c.traces:
            rows.append(
                f"| {c.example} (T = {c.t_end:g} s, h = {c.h:g} s) | {_cell(c.law)} | "
                f"{tr.name} | {tr.V0:g} | {tr.V_end:g} | {tr.max_increase:.3e} | "
                f"{tr.tol:.3e} | {tr.nonincreasing} |"
            )
    return "\n".join(rows) + "\n"
