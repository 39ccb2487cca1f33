"""Machine-checked proof steps of Theorems 1 and 2 (Sect. 3 of the paper).

* :mod:`lagproof.proofs.core` -- step/decision records and the deciders
  (equalities by ``expand``/``cancel``, inequalities by case splits, sum-of-squares
  certificates and PSD tests).
* :mod:`lagproof.proofs.theorem1` -- every displayed step of the proof of
  Theorem 1 (eqs. (3)-(10)) and of Remarks 1-2.
* :mod:`lagproof.proofs.theorem2` -- every displayed step of the proof of
  Theorem 2 (eqs. (14)-(21)) and its gain conditions.
* :mod:`lagproof.proofs.blockalgebra` -- exact normal forms in the free algebra of
  block matrices (transposes, Kronecker rules, commuting diagonal gains).
* :mod:`lagproof.proofs.general` -- every step above decided for all N and n (block
  algebra or per-component scalar lemmas), its ``scope``, the cross-check against the
  instance verdicts and the numeric corroboration at N = 64.
* :mod:`lagproof.proofs.corroborate` -- fixed-step RK4 closed loops and the
  corrected Lyapunov functions along them (closed loops passed in as parameters).
* :mod:`lagproof.proofs.report` -- Markdown/LaTeX renderings for notebooks.
"""

from lagproof.proofs.core import (
    FOLLOWS,
    FOLLOWS_AFTER_CORRECTION,
    FOLLOWS_UNDER_ASSUMPTIONS,
    NOT_FOLLOWS,
    VERDICTS,
    Decision,
    StepCheck,
    decide_equal,
    decide_nonneg_cases,
    decide_psd_2x2,
    decide_shape,
    decide_sos,
    step_verdict,
)
from lagproof.proofs.corroborate import (
    Corroboration,
    Law3Setup,
    Law14Setup,
    LyapunovTrace,
    corroborate_law3,
    corroborate_law14,
    lyapunov_check,
    rk4,
)
from lagproof.proofs.crosscheck import CrossCheck, cross_check
from lagproof.proofs.general import (
    SCOPE_KINDS,
    GeneralStep,
    NumericResult,
    corroborate_numeric,
    general_steps,
)
from lagproof.proofs.report import corroboration_markdown, step_markdown, steps_table_markdown
from lagproof.proofs.theorem1 import theorem1_steps
from lagproof.proofs.theorem2 import (
    GainConditions,
    RayleighBracket,
    gain_conditions,
    rayleigh_bracket,
    theorem2_steps,
)

__all__ = [
    "FOLLOWS",
    "FOLLOWS_AFTER_CORRECTION",
    "FOLLOWS_UNDER_ASSUMPTIONS",
    "NOT_FOLLOWS",
    "SCOPE_KINDS",
    "VERDICTS",
    "Corroboration",
    "CrossCheck",
    "Decision",
    "GainConditions",
    "GeneralStep",
    "Law3Setup",
    "Law14Setup",
    "LyapunovTrace",
    "NumericResult",
    "RayleighBracket",
    "StepCheck",
    "corroborate_law3",
    "corroborate_law14",
    "corroborate_numeric",
    "corroboration_markdown",
    "cross_check",
    "decide_equal",
    "decide_nonneg_cases",
    "decide_psd_2x2",
    "decide_shape",
    "decide_sos",
    "gain_conditions",
    "general_steps",
    "lyapunov_check",
    "rayleigh_bracket",
    "rk4",
    "step_markdown",
    "step_verdict",
    "steps_table_markdown",
    "theorem1_steps",
    "theorem2_steps",
]
