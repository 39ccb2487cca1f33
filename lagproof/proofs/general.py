"""Every displayed proof step of Theorems 1 and 2 decided for ALL N agents and n joints.

:mod:`lagproof.proofs.theorem1` / :mod:`~lagproof.proofs.theorem2` decide each step on
one concrete symbolic instance (``N = 2``, ``n = 2``, ``d = 2``).  Here the same printed
and corrected statements are decided

* in the block algebra of :mod:`lagproof.proofs.blockalgebra` (noncommutative block
  symbols ``K1, K2, K3, β, M, C, Y, Γ, Ξ, ...``, lifted ``P ⊗ I``, ``H ⊗ I``, transposes,
  the Kronecker rules) -- a zero normal form is a proof for every ``N`` and ``n``;
* or, for steps resting on the diagonal / Hadamard / ``sgn`` structure or on index
  sums (the Laplacian), by a per-component (one agent, one joint, symbolic ``N``)
  scalar statement proved with sympy, which covers every ``N`` and ``n`` because the
  stacked statement is a sum (or stack) of identical per-component statements.

:func:`general_steps` returns one :class:`GeneralStep` per step id of
``theorem1_steps()`` / ``theorem2_steps()`` with its ``scope``
(``{"kind": "general" | "instances" | "numeric", "detail": ...}``) and the general
verdict; :func:`lagproof.proofs.crosscheck.cross_check` compares it with the instance verdict;
:func:`corroborate_numeric` evaluates every block identity (and inequality) at random
data on a random leader graph with ``N = 64`` agents.

A printed line that fails in the block algebra is *also* shown to fail on a concrete
instance (the exact ``N = 2`` instance, and numerically at ``N = 64``): a nonzero
normal form alone is not taken as a proof of failure.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache
from typing import Any

from lagproof.proofs.core import StepCheck

# the names of general_core / general_numeric that were defined here before the split stay
# importable from here (noqa: those outside __all__ are re-exported, not used)
from lagproof.proofs.general_core import (
    GENERAL,
    INSTANCES,
    NUMERIC,
    NUMERIC_FAIL,  # noqa: F401
    NUMERIC_RTOL,
    NUMERIC_SEED,
    SCOPE_KINDS,
    GeneralStep,
    NumericCase,
    block_symbols,
    lemma_block_diagonal,  # noqa: F401
    lemma_hadamard_sgn,  # noqa: F401
    structural_hypotheses,  # noqa: F401
)
from lagproof.proofs.general_numeric import (
    RELATIONS,  # noqa: F401
    NumericResult,
    _run_case,
    numeric_env,
)
from lagproof.proofs.general_theorem1 import theorem1_general_steps
from lagproof.proofs.general_theorem2 import theorem2_general_steps

__all__ = [
    "GENERAL",
    "INSTANCES",
    "NUMERIC",
    "NUMERIC_RTOL",
    "SCOPE_KINDS",
    "GeneralStep",
    "NumericCase",
    "NumericResult",
    "attach_scopes",
    "block_symbols",
    "corroborate_numeric",
    "general_step",
    "general_steps",
    "numeric_env",
    "scope_of",
]

# ---------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------


@lru_cache(maxsize=1)
def general_steps() -> tuple[GeneralStep, ...]:
    """Every proof step of Theorems 1 and 2 (and Remarks 1-2) decided for all N and n.

    Returns
    -------
    tuple of GeneralStep
        In the order of ``theorem1_steps()`` then ``theorem2_steps()``.
    """
    steps: list[GeneralStep] = [*theorem1_general_steps(), *theorem2_general_steps()]
    ids = [s.id for s in steps]
    if len(set(ids)) != len(ids):
        raise RuntimeError("duplicate general step ids")
    return tuple(steps)


def general_step(step_id: str) -> GeneralStep:
    """The :class:`GeneralStep` of ``step_id``.

    Parameters
    ----------
    step_id : str
        Id of an instance step (e.g. ``"thm1-eq6-line2"``).

    Returns
    -------
    GeneralStep
        Its decision for all ``N`` and ``n`` (from :func:`general_steps`).

    Raises
    ------
    KeyError
        Unknown step id.
    """
    for s in general_steps():
        if s.id == step_id:
            return s
    raise KeyError(f"no general decision for step {step_id!r}")


def scope_of(step: StepCheck, sizes: str = "") -> dict[str, Any] | None:
    """The ``scope`` dict for an instance step, with the general verdict and the agreement.

    Parameters
    ----------
    step : StepCheck
        A step of ``theorem1_steps()`` / ``theorem2_steps()``.
    sizes : str
        The instance's sizes in words (e.g. ``"N = 2, n = 2"``).

    Returns
    -------
    dict or None
        ``{"kind", "detail", "hypotheses"}`` (:attr:`GeneralStep.scope`); None for a step
        id without a general decision.
    """
    try:
        g = general_step(step.id)
    except KeyError:
        return None
    detail = g.detail
    where = f" at {sizes}" if sizes else ""
    if g.printed is not None and not g.printed.holds and not step.printed.holds:
        # a nonzero normal form is confirmed as a genuine failure by the exact instance
        detail += f" The printed line also fails on the exact symbolic instance{where}."
    if g.verdict is None:
        detail += f" Not decided for all N, n; instance verdict{where}: {step.verdict}."
    elif g.verdict == step.verdict:
        detail += f" General verdict: {g.verdict} (agrees with the instance{where})."
    else:
        detail += f" General verdict: {g.verdict}; instance verdict{where}: {step.verdict}" + (
            " (the general part is consistent; the rest is decided on instances only)."
            if g.kind != GENERAL
            else " -- DISAGREEMENT."
        )
    return {**g.scope, "detail": detail}


def attach_scopes(steps: Sequence[StepCheck], sizes: str = "") -> tuple[StepCheck, ...]:
    """The steps with :attr:`StepCheck.general_scope` set from :func:`general_steps`.

    Parameters
    ----------
    steps : sequence of StepCheck
        Steps of ``theorem1_steps()`` / ``theorem2_steps()``.
    sizes : str
        The instance sizes in words, for the detail text.

    Returns
    -------
    tuple of StepCheck
        Copies of ``steps`` (same order) with ``general_scope`` from :func:`scope_of`
        (None for a step without a general decision).
    """
    return tuple(replace(s, general_scope=scope_of(s, sizes)) for s in steps)


# ---------------------------------------------------------------------------------------
# numeric corroboration
# ---------------------------------------------------------------------------------------


def corroborate_numeric(
    N: int = 64, n: int = 3, d: int = 2, seed: int = NUMERIC_SEED
) -> tuple[NumericResult, ...]:
    """Evaluate every block statement of :func:`general_steps` on :func:`numeric_env`.

    Parameters
    ----------
    N, n, d, seed
        Passed to :func:`numeric_env`.

    Returns
    -------
    tuple of NumericResult
        Identities hold within ``NUMERIC_RTOL`` relative to ``Σ|terms|``, printed
        failures exceed ``NUMERIC_FAIL``, inequalities' gaps are ``>= −NUMERIC_RTOL·Σ|terms|``.
    """
    base = numeric_env(N, n, d, seed)
    return tuple(_run_case(s.id, c, base) for s in general_steps() for c in s.numeric)
