"""The comparison rule of every artefact under ``figures/``: one table, one comment each.

``python -m paper_repro check`` and the publishing step of ``python -m paper_repro`` (which
rewrites a committed file only when it differs beyond its rule, so that a reproduction on
another machine leaves a clean checkout clean) read this table and nothing else.  A test
(``tests/test_tolerances.py``) asserts that every file the pipeline writes has a rule here,
and the tolerances are never loosened anywhere else.

How the float tolerances were obtained: the whole pipeline was run under two floating-point
environments of one machine (OpenBLAS' default Haswell kernel with 2 threads, and
``OPENBLAS_CORETYPE=Prescott`` with 1 thread) and on the committed files of a third
(AVX-512) machine; the largest observed difference of each artefact is quoted beside its
rule, and the rule is the computation's own error bound (integrator tolerance, storage
quantum), which is larger.  Exact rules: statuses, quotes, text, structure, integers from
the paper, and anything decided symbolically or in rational arithmetic.

Storage digits follow the same bounds: the trajectories are stored with
:data:`TRAJECTORY_DIGITS` significant digits (their integrator tolerance supports no more),
the ledger's numbers with 6 (:data:`paper_repro.checks.simulation.ROUND`).
"""

from __future__ import annotations

import fnmatch
import re

from lagproof.tolerance import EXACT, Rule

__all__ = [
    "IMAGE_SUFFIXES",
    "LEDGER_NUMBERS",
    "LEDGER_RULES",
    "RULES",
    "TRAJECTORY_DIGITS",
    "ledger_rule",
    "rule_for_file",
]

#: Significant digits of stored trajectories (rtol 1e-8 integration; a global error of
#: ~1e-7 relative is what the integrator guarantees over 120 s, so 7 digits, not 9).
TRAJECTORY_DIGITS = 7

#: Rendered figures: compared through the data they plot (their bytes depend on the
#: rasteriser and fonts); they must exist and be non-empty.
IMAGE_SUFFIXES = (".png", ".pdf")

#: Trajectories integrated adaptively (solve_ivp, rtol 1e-8, atol 1e-9): a global error of
#: 100 x the local tolerances bounds what another machine's rounding can move, and is
#: larger than one unit of the 7th stored digit.  Observed: <= 3e-9 absolute.
_ODE = Rule(
    "ode",
    rtol=1e-6,
    atol=1e-7,
    why="adaptive integration at rtol 1e-8, atol 1e-9: global error bound 100x the local "
    "tolerances; stored with 7 significant digits (observed across machines: <= 3e-9)",
)
#: Sampled-data runs (fixed-step RK4 under a 1 ms zero-order hold) of law (3): the x²sgn(x)
#: term is continuous, so rounding differences stay at the RK4 truncation level.
_SAMPLED = Rule(
    "sampled",
    rtol=1e-6,
    atol=1e-7,
    why="fixed-step RK4 under a 1 ms hold, continuous law: differences stay at the truncation "
    "level; stored with 7 significant digits",
)
#: Law (12) switches sgn(η): a rounding difference can flip one switch, which moves the torque
#: by the full switching amplitude for one hold period and the velocity by ~K3·h.
_SWITCHING = Rule(
    "switching",
    rtol=1e-3,
    atol=1e-3,
    why="law (12) switches sgn(η) every hold period: one flipped switch moves the velocity by "
    "~K3·h = 0.5e-3 and the torque sample by the switching amplitude; compared to 1e-3",
)
#: The margin map: each point is a barrier solve to a duality gap of ~1e-12 on a margin of
#: ~1e-2..1e-4, stored with 9 digits.
_MARGIN = Rule(
    "margin",
    rtol=1e-6,
    atol=1e-9,
    why="barrier interior point, duality gap <= 1e-10 per point (observed <= 1e-11)",
)
#: Monte Carlo rows: each replica is a sampled-data run (as above); its summary numbers
#: (residual, settling time on the 0.01 s output grid, chattering index, peak torque) are
#: stored with 9 digits and compared to 1e-6; the settling time is a grid time (exact
#: unless a crossing moves by a grid step, 0.05 s allowed).
_MONTE_CARLO = Rule(
    "monte-carlo",
    rtol=1e-6,
    atol=1e-7,
    why="per-replica sampled-data runs of a continuous law: truncation-level differences",
)
_SETTLING = Rule(
    "settling-time",
    rtol=0.0,
    atol=0.05,
    why="first time on the 0.01 s output grid after which the error stays below its threshold: "
    "a crossing can move by a few grid steps when the error grazes the threshold",
)

#: File pattern -> rule, or, for CSV, {column pattern: rule} (first match wins).
RULES: dict[str, Rule | dict[str, Rule]] = {
    "fig1_topology_*.csv": EXACT,  # integers of the printed H
    "fig5_sgn_comparison.csv": EXACT,  # x on a dyadic grid; sgn(x), x² sgn(x) are exact in IEEE
    "fig2_ex1_angles.csv": _SAMPLED,
    "fig3_ex1_velocities.csv": _SAMPLED,
    "fig4_ex1_sgn_velocities.csv": _SWITCHING,
    "fig4_ex1_sgn_torque.csv": _SWITCHING,
    "fig6_ex2_angles.csv": _ODE,
    "fig7_ex2_velocities.csv": _ODE,
    "fig8_ex2_phase.csv": _ODE,
    "fig9_robustness_mc.csv": {"settling_time": _SETTLING, "*": _MONTE_CARLO},
    "fig10_margin_map.csv": {"proven": EXACT, "*": _MARGIN},
    # the ledger: see LEDGER_RULES (numbers) and exact text
    "claims.json": EXACT,
    "CLAIMS.md": EXACT,  # text: statuses, quotes and rounded numbers must be identical
}

#: Numbers in the ledger are stored rounded to 6 significant digits from computations that
#: are ~1e-9 accurate: another machine can round the other way, one unit of the 6th digit
#: (<= 1e-5 relative).
LEDGER_NUMBERS = Rule(
    "ledger-6-digits",
    rtol=1e-5,
    atol=1e-12,
    why="ledger numbers are rounded to 6 significant digits from ~1e-9-accurate computations: "
    "one unit of the 6th digit (1e-5 relative)",
)
#: JSON path pattern (regular expression on the path) -> rule for numbers there.
LEDGER_RULES: tuple[tuple[str, Rule], ...] = (
    (r".*/settling_times_worst/.*", _SETTLING),
    (r".*", LEDGER_NUMBERS),
)


def ledger_rule(path: str) -> Rule:
    """The rule for a number at ``path`` in ``claims.json``.

    Parameters
    ----------
    path : str
        A JSON path as built by :func:`lagproof.tolerance.compare_json`.

    Returns
    -------
    Rule
    """
    for pattern, rule in LEDGER_RULES:
        if re.fullmatch(pattern, path):
            return rule
    return EXACT  # pragma: no cover (the last pattern matches everything)


def rule_for_file(name: str) -> Rule | dict[str, Rule] | None:
    """The rule of the artefact ``name`` (a file name under ``figures/``), or ``None``.

    Parameters
    ----------
    name : str

    Returns
    -------
    Rule, dict of column pattern to Rule, or None
        ``None`` for images and for files without a rule (a test forbids the latter).
    """
    for pattern, rule in RULES.items():
        if fnmatch.fnmatchcase(name, pattern):
            return rule
    return None


def column_rule(rule: Rule | dict[str, Rule], column: str) -> Rule:
    """The rule of one CSV column under a file rule.

    Parameters
    ----------
    rule : Rule or dict
    column : str

    Returns
    -------
    Rule
    """
    if isinstance(rule, Rule):
        return rule
    for pattern, r in rule.items():
        if fnmatch.fnmatchcase(column, pattern):
            return r
    return EXACT
