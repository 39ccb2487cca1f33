"""The comparison rule of every artefact under ``figures/``: one table, one comment each.

``python -m paper_repro check`` and the publishing step of ``python -m paper_repro`` (which
rewrites a committed file only when it differs beyond its rule, so that a reproduction on
another machine leaves a clean checkout clean) read this table and nothing else.  A test
(``tests/paper/test_tolerances.py``) asserts that every file the pipeline writes has a rule here,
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
import os
import re

from lagproof.tolerance import EXACT, Rule

__all__ = [
    "IMAGE_SUFFIXES",
    "LEDGER_NUMBERS",
    "LEDGER_RULES",
    "PERTURBED_RATIONAL",
    "RULES",
    "TRAJECTORY_DIGITS",
    "ledger_rule",
    "rational_rule",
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
#: The K3 sweep of Example 1 (``ex1-k3-choice``, the suite's own choice, not a claim) runs
#: law (12) in its sliding mode for 120 s at four K3: its residual and torque TV are maxima and
#: sums over a chattering signal.  Under the fragility perturbation (a relative 1e-12 on the
#: inputs, ``check --second-environment``) they moved by up to 4.7 % (residual at K3 = 1) and
#: 0.1 % (TV): the sweep supports about one significant digit of the residual, and is
#: compared to 10 %.  Its statuses are compared exactly as everywhere.
_SWITCHING_LEDGER = Rule(
    "switching-sweep",
    rtol=0.1,
    atol=1e-6,
    why="law (12) sliding-mode residuals and TV over the K3 sweep: a 1e-12 input perturbation "
    "moved them by up to 4.7 %",
)
#: Exact rationals computed from the Examples' float inputs (e.g. max|Φ_printed − Φ_derived|
#: at the printed gains) are compared exactly, except in the perturbed second environment
#: of ``check --second-environment``, where the inputs themselves moved by 1e-12: there as
#: numbers, to 1e-9 (the perturbation times a condition number of up to 1e3).
PERTURBED_RATIONAL = Rule(
    "perturbed-rational",
    rtol=1e-9,
    atol=0.0,
    why="exact values of inputs perturbed by 1e-12 (the fragility environment only)",
)
#: ``claim id:JSON path`` pattern (regular expression) -> rule for numbers there.
LEDGER_RULES: tuple[tuple[str, Rule], ...] = (
    (r"ex1-k3-choice:.*", _SWITCHING_LEDGER),
    (r".*/settling_times_worst/.*", _SETTLING),
    (r".*", LEDGER_NUMBERS),
)


def ledger_rule(path: str, claim: str = "") -> Rule:
    """The rule for a number at ``path`` of claim ``claim`` in ``claims.json``.

    Parameters
    ----------
    path : str
        A JSON path as built by :func:`lagproof.tolerance.compare_json`.
    claim : str
        The claim's id (rules may be specific to one claim).

    Returns
    -------
    Rule
    """
    key = f"{claim}:{path}"
    for pattern, rule in LEDGER_RULES:
        if re.fullmatch(pattern, key):
            return rule
    return EXACT  # pragma: no cover (the last pattern matches everything)


def rational_rule() -> Rule | None:
    """:data:`PERTURBED_RATIONAL` when the fragility perturbation is active, else ``None``.

    Returns
    -------
    Rule or None
    """
    from paper_repro.perturbation import PERTURB_ENV

    return PERTURBED_RATIONAL if os.environ.get(PERTURB_ENV, "") else None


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
