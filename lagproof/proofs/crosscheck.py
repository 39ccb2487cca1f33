"""Every general verdict (:mod:`lagproof.proofs.general`) against its symbolic instance.

Kept apart from :mod:`lagproof.proofs.general`, which the instance modules
(:mod:`lagproof.proofs.theorem1`, :mod:`lagproof.proofs.theorem2`) use for their scopes:
comparing needs all three, so it lives above them.
"""

from __future__ import annotations

from dataclasses import dataclass

from lagproof.proofs.core import FOLLOWS, FOLLOWS_AFTER_CORRECTION, FOLLOWS_UNDER_ASSUMPTIONS
from lagproof.proofs.general import GENERAL, general_step
from lagproof.proofs.theorem1 import theorem1_steps
from lagproof.proofs.theorem2 import theorem2_steps

__all__ = ["CrossCheck", "cross_check"]


@dataclass(frozen=True)
class CrossCheck:
    """General verdict against the instance verdict of one step.

    Attributes
    ----------
    id, kind : str
    general, instance : str or None
        The two verdicts (``general`` None when not decided for all sizes).
    agree : bool
        Equal verdicts (for ``kind == "general"``), or, for ``"instances"``, the
        general part does not contradict the instance.
    """

    id: str
    kind: str
    general: str | None
    instance: str
    agree: bool


_PROVED = (FOLLOWS, FOLLOWS_AFTER_CORRECTION, FOLLOWS_UNDER_ASSUMPTIONS)


def cross_check(N: int = 2, n: int = 2, d: int = 2) -> tuple[CrossCheck, ...]:
    """Compare every general verdict with the symbolic instance verdict of size (N, n, d).

    Parameters
    ----------
    N, n, d : int
        Size of the symbolic instances (``theorem1_steps(N, n)``,
        ``theorem2_steps(N, n, d)``): agents, joints, parameters per agent.

    Returns
    -------
    tuple of CrossCheck
        One per instance step; a step without a general decision has ``agree`` False.
    """
    out = []
    for st in (*theorem1_steps(N, n), *theorem2_steps(N, n, d)):
        try:
            g = general_step(st.id)
        except KeyError:
            out.append(CrossCheck(st.id, "missing", None, st.verdict, False))
            continue
        if g.kind == GENERAL:
            agree = g.verdict == st.verdict
        else:
            # the decided part must not contradict: a proved general part and a proved
            # instance, or no general decision at all
            agree = g.verdict is None or ((g.verdict in _PROVED) == (st.verdict in _PROVED))
        out.append(CrossCheck(st.id, g.kind, g.verdict, st.verdict, bool(agree)))
    return tuple(out)
