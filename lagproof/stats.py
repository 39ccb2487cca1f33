"""Exact binomial confidence bounds for Monte Carlo verdicts (Clopper–Pearson).

A Monte Carlo of ``n`` independent replicas, ``k`` of which fail a criterion, says about
the failure probability ``p`` only what an exact binomial bound says: with confidence
``1 − α``, ``p ≤ upper(k, n)`` (one-sided), and ``p ≥ lower(k, n)``.  A claim "fails with
probability at most ``p_max``" is decided when one of the bounds is on one side of
``p_max``; otherwise more replicas are needed (:func:`replicas_to_decide`).

The bounds are quantiles of beta distributions (Clopper and Pearson, 1934); they are
computed with :func:`scipy.stats.beta.ppf` and rounded to 6 significant digits where
stored, which is far coarser than the quantile's error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BinomialDecision", "clopper_pearson", "decide_rate", "replicas_to_decide"]


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """One-sided Clopper–Pearson bounds ``(lower, upper)`` on a binomial probability.

    Parameters
    ----------
    k : int
        Events (e.g. failed replicas), ``0 <= k <= n``.
    n : int
        Trials, ``n >= 1``.
    confidence : float
        Confidence of each one-sided bound, in (0, 1).

    Returns
    -------
    tuple of float
        ``lower`` (0 when ``k = 0``) and ``upper`` (1 when ``k = n``): with the given
        confidence the probability is at least ``lower``, and at most ``upper``.

    Raises
    ------
    ValueError
        ``k``, ``n`` or ``confidence`` out of range.
    """
    from scipy.stats import beta

    if not (isinstance(n, int) and isinstance(k, int) and n >= 1 and 0 <= k <= n):
        raise ValueError(f"need integers 0 <= k <= n, n >= 1; got k={k!r}, n={n!r}")
    if not (0 < confidence < 1):
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    a = 1 - confidence
    lower = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    upper = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return lower, upper


def replicas_to_decide(p_max: float, confidence: float = 0.95) -> int:
    """Fewest replicas for which zero failures prove ``p < p_max`` at ``confidence``.

    The zero-failure upper bound is ``1 − (1 − confidence)^(1/n)``; it falls below
    ``p_max`` from ``n = ⌈ln(1 − confidence) / ln(1 − p_max)⌉`` on (59 for 5 % at 95 %).

    Parameters
    ----------
    p_max : float
        Tolerated failure probability, in (0, 1).
    confidence : float

    Returns
    -------
    int
    """
    if not (0 < p_max < 1 and 0 < confidence < 1):
        raise ValueError(f"need 0 < p_max, confidence < 1; got {p_max!r}, {confidence!r}")
    n = math.ceil(math.log(1 - confidence) / math.log(1 - p_max))
    # the closed form can land one off by rounding: settle it on the bound itself
    while clopper_pearson(0, n, confidence)[1] >= p_max:
        n += 1
    while n > 1 and clopper_pearson(0, n - 1, confidence)[1] < p_max:
        n -= 1
    return n


@dataclass(frozen=True)
class BinomialDecision:
    """Whether a failure probability is below ``p_max``, decided by exact bounds.

    Attributes
    ----------
    failures, replicas : int
    p_max, confidence : float
    lower, upper : float
        :func:`clopper_pearson` bounds on the failure probability.
    outcome : {"holds", "fails", "undecided"}
        ``holds``: ``upper < p_max``; ``fails``: ``lower > p_max``; otherwise undecided.
    message : str
    """

    failures: int
    replicas: int
    p_max: float
    confidence: float
    lower: float
    upper: float
    outcome: str
    message: str

    def to_dict(self) -> dict:
        """JSON form, bounds to 6 significant digits."""
        return {
            "failures": self.failures,
            "replicas": self.replicas,
            "p_max": self.p_max,
            "confidence": self.confidence,
            "failure_rate_lower": float(f"{self.lower:.6g}"),
            "failure_rate_upper": float(f"{self.upper:.6g}"),
            "outcome": self.outcome,
        }


def decide_rate(
    failures: int, replicas: int, p_max: float, confidence: float = 0.95
) -> BinomialDecision:
    """Decide "the failure probability is below ``p_max``" from a Monte Carlo's counts.

    Parameters
    ----------
    failures, replicas : int
    p_max : float
        Tolerated failure probability.
    confidence : float

    Returns
    -------
    BinomialDecision
    """
    lo, up = clopper_pearson(failures, replicas, confidence)
    outcome = "holds" if up < p_max else "fails" if lo > p_max else "undecided"
    pct = f"{confidence:.0%}"
    msg = {
        "holds": f"{failures}/{replicas} failed: failure rate < {up:.3g} (one-sided {pct} "
        "bound), "
        f"below {p_max:g}",
        "fails": f"{failures}/{replicas} failed: failure rate > {lo:.3g} (one-sided {pct} "
        "bound), "
        f"above {p_max:g}",
        "undecided": f"{failures}/{replicas} failed: failure rate in [{lo:.3g}, {up:.3g}] "
        f"(one-sided {pct} bounds each, together a {2 * confidence - 1:.0%} interval), which "
        f"contains {p_max:g}: undecided at {replicas} replicas (zero failures decide it from "
        f"{replicas_to_decide(p_max, confidence)} on; with failures, more are needed)",
    }[outcome]
    return BinomialDecision(failures, replicas, p_max, confidence, lo, up, outcome, msg)
