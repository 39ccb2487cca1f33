"""The joint margin of Theorem 1's LMI for given gains of law (3), and margin maps.

Holds the margin side of Sect. 3.1 and Remark 1: the gain families of law (3)
(:class:`GainFamily`: Remark 1's scalar gains, or per-joint gains), the controller scale
at which margins are compared (:func:`controller_scale`, :func:`rescale`), the margin of
one gain set -- in floating point (:func:`margin`) and exactly (:func:`certified_margin`,
rational ``P``) -- and 2-D margin/feasibility maps over two coordinates of a family
(:func:`margin_map`).  The search for the gains that maximise the margin, and the
closed-loop comparison of candidate gains, are :mod:`lagproof.synthesis` (which
re-exports this module's names).

The margin and its normalisation (stated once, used for every comparison)
---------------------------------------------------------------------------
``margin(K1, K2, β) = max { t : Φ(P) ⪰ tI, P ⪰ tI, Q(P) ⪰ tI }`` over symmetric ``P``
-- the library's ``"joint"`` normalisation of P (:func:`lagproof.lmi.maximise_margin`),
with the scenario's Φ form and Lyapunov matrix ``Q`` (``PH + HᵀP`` by default; no Q
term for ``lyapunov = None``).  This is what ``python -m lagproof certify`` certifies:
the certified margin is ``min(λ_min Φ, λ_min P, λ_min Q)`` bounds of the certificate.

That margin is *not* comparable across gain scales: the substitution
``(K1, K2, β, P) → (sK1, sK2, sβ, s²P)`` maps ``Φ → SΦS`` with
``S = diag(s^{3/2} I, s^{1/2} I)`` (a time scaling ``t → st`` of the closed loop), so
feasibility is invariant while the joint margin grows roughly like ``s³`` (measured on
Example 1).  Gains are therefore compared **at equal controller scale**:

``σ(K1, K2, β) = geometric mean of the entries of K1 + K2 and β`` (per joint, shared
gains; :func:`controller_scale`).  Law (3) uses the gains only through ``K1 + K2``,
``β`` (and ``K3``, which is not in Φ): the split ``K1 = θ (K1 + K2)`` is an *analysis*
choice (the Lyapunov function's ``r = ξ̇ + K1(H ⊗ I)ξ``), free for the same controller.

Families
--------
``"scalar"`` (Remark 1): ``K1 = K2 = K3 = k I``, ``β I`` -- coordinates ``(k, β)``,
the split fixed at ``θ = 1/2`` as Remark 1 prescribes.  ``"per-joint"``: diagonal
gains shared by all agents, ``K1 = I_N ⊗ diag(K1_j)`` etc. -- coordinates
``K1[j], K2[j], beta[j]``.  Margin/feasibility maps (:func:`margin_map`) are 2-D grids
over two coordinates of a family, the others held at the reference.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from lagproof.certify import (
    Certificate,
    ExactProblem,
    certify,
    certify_feasible,
)
from lagproof.lmi import Gains, maximise_margin_barrier
from lagproof.tolerance import grid_decimals

__all__ = [
    "FAMILIES",
    "NORMALISATION",
    "SEARCH_RTOL",
    "GainFamily",
    "MarginMap",
    "MarginPoint",
    "certified_margin",
    "controller_scale",
    "margin",
    "margin_map",
    "rescale",
]

#: Gain families of :class:`GainFamily`.
FAMILIES = ("scalar", "per-joint")
#: The normalisation every margin of this module and of :mod:`lagproof.synthesis` uses
#: (written into results).
NORMALISATION = (
    "joint margin t = max{t : Phi(P) >= tI, P >= tI, Q(P) >= tI} (Q per the scenario's "
    "Lyapunov form, omitted if none); gains compared at equal controller scale "
    "sigma = geometric mean of the entries of K1 + K2 and beta"
)
#: Relative accuracy of the inner margin during the search of :mod:`lagproof.synthesis`
#: (the final point is re-solved at the barrier's default 1e-7 before certification).
SEARCH_RTOL = 1e-5


@dataclass(frozen=True)
class GainFamily:
    """A parametrised family of diagonal gains of law (3), shared by all agents.

    Parameters
    ----------
    kind : {"scalar", "per-joint"}
        ``"scalar"``: Remark 1's ``K1 = K2 = K3 = k``, scalar ``β`` (coordinates
        ``("k", "beta")``); ``"per-joint"``: ``K1[j], K2[j], beta[j]`` per joint.
    N, n : int
        Agents and joints.
    """

    kind: str
    N: int
    n: int

    def __post_init__(self) -> None:
        if self.kind not in FAMILIES:
            raise ValueError(f"family must be one of {FAMILIES}, got {self.kind!r}")
        for name in ("N", "n"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")

    @property
    def names(self) -> tuple[str, ...]:
        """Coordinate names (``"K1[1]"`` is joint 1's ``K1`` entry, 1-based)."""
        if self.kind == "scalar":
            return ("k", "beta")
        return tuple(f"{g}[{j + 1}]" for g in ("K1", "K2", "beta") for j in range(self.n))

    def gains(self, x: Sequence[float]) -> Gains:
        """The gains at coordinates ``x`` (positive, in the order of :attr:`names`)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self.names),):
            raise ValueError(f"x must have {len(self.names)} entries {self.names}, got {x.shape}")
        if not np.all(np.isfinite(x)) or np.any(x <= 0):
            raise ValueError(f"gain coordinates must be positive and finite, got {x.tolist()}")
        n = self.n
        if self.kind == "scalar":
            k, b = x
            return Gains.shared(self.N, [k] * n, [k] * n, [b] * n, [k] * n)
        return Gains.shared(self.N, x[:n], x[n : 2 * n], x[2 * n :])

    def coordinates(self, gains: Gains) -> np.ndarray:
        """The family's coordinates closest to ``gains``: per-joint geometric means over agents.

        For ``"scalar"``: ``k = geomean((K1 + K2)/2)``, ``β = geomean(β)`` over all entries,
        which keeps the controller scale :func:`controller_scale` of ``gains``.
        """
        if gains.n != self.n or gains.N != self.N:
            raise ValueError(f"gains are N x n = {gains.N} x {gains.n}, family {self.N} x {self.n}")
        gm = lambda a: np.exp(np.log(a).mean(axis=0))  # noqa: E731  (per joint, over agents)
        if self.kind == "scalar":
            S = gains.K1 + gains.K2
            return np.array(
                [float(np.exp(np.log(S / 2).mean())), float(np.exp(np.log(gains.beta).mean()))]
            )
        return np.concatenate([gm(gains.K1), gm(gains.K2), gm(gains.beta)])


def controller_scale(gains: Gains) -> float:
    """``σ`` = geometric mean of the entries of ``K1 + K2`` and ``β`` (the module's scale).

    Law (3) sees the gains only through ``K1 + K2``, ``β`` (and ``K3``, not in Φ), and the
    time scaling ``t → st`` multiplies both by ``s``: ``σ`` scales by ``s``.

    Parameters
    ----------
    gains : Gains
        Diagonal gains of law (3); only ``K1``, ``K2`` and ``beta`` (positive entries)
        are read.

    Returns
    -------
    float
        ``σ = exp(½ (mean log(K1 + K2) + mean log β))``.
    """
    S = gains.K1 + gains.K2
    return float(np.exp(0.5 * (np.log(S).mean() + np.log(gains.beta).mean())))


def rescale(gains: Gains, sigma: float) -> Gains:
    """``gains`` multiplied by ``sigma / σ(gains)`` (the same shape at scale ``sigma``).

    Parameters
    ----------
    gains : Gains
        Diagonal gains of law (3); ``K3`` (when given) is scaled with the others.
    sigma : float
        Target controller scale (:func:`controller_scale`), positive and finite.

    Returns
    -------
    Gains
        ``c · gains`` with ``c = sigma / controller_scale(gains)``, so
        ``controller_scale`` of the result is ``sigma``.

    Raises
    ------
    ValueError
        If ``sigma`` is not positive and finite.
    """
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be positive and finite, got {sigma!r}")
    c = sigma / controller_scale(gains)
    K3 = None if gains.K3 is None else gains.K3 * c
    return Gains(gains.K1 * c, gains.K2 * c, gains.beta * c, K3)


def margin(
    H: Any,
    gains: Gains,
    form: str = "derived",
    lyapunov: str | None = "PH",
    rtol: float = SEARCH_RTOL,
) -> tuple[float, np.ndarray | None]:
    """The joint margin (module docstring) of ``gains`` in floating point, and its ``P``.

    One structured barrier solve (:func:`lagproof.lmi.maximise_margin_barrier`); float
    evidence only -- :func:`certified_margin` proves it.

    Parameters
    ----------
    H : (N, N) array_like
        ``H = L + B`` of the graph (Sect. 2).
    gains : Gains
        Diagonal gains of law (3).
    form : {"derived", "printed"}
        Which Φ of Theorem 1 (see :mod:`lagproof.lmi`).
    lyapunov : {"PH", "HP"} or None
        Also require the Lyapunov matrix ``Q(P) ⪰ tI`` (``None``: no Q term).
    rtol : float
        Relative accuracy of ``t`` (barrier gap bound); :data:`SEARCH_RTOL` by default.

    Returns
    -------
    t : float
        Maximal joint margin (``<= 0``: no P found, float evidence of infeasibility;
        ``-inf`` when the solver returned no finite value).
    P : (N, N) ndarray or None
        The margin-optimal ``P`` (``None`` when the solver returned none).
    """
    res = maximise_margin_barrier(np.asarray(H, float), gains, form, lyapunov, rtol=rtol)
    t = float("-inf") if res.t is None or not np.isfinite(res.t) else float(res.t)
    return t, res.P


def certified_margin(
    problem: ExactProblem, decimals: int | None = None
) -> tuple[Fraction | None, Any]:
    """Exact lower bound on the joint margin of ``problem``'s gains, and the certification.

    The margin-optimal float P (:func:`margin`, barrier at its default accuracy) is
    rounded to ``decimals`` places (default: the machine-independent grid of
    :func:`lagproof.tolerance.grid_decimals`) and certified with
    :func:`lagproof.certify.certify`;
    the proven joint margin is ``min`` of the certificate's bounds on ``λ_min Φ``,
    ``λ_min P`` and (if required) ``λ_min Q``.  When the optimum is not positive, the fast
    feasibility route (:func:`lagproof.certify.certify_feasible`) decides feasibility
    (margin ``None`` then means "not proven"; its refutations are in the result).
    This is the exact counterpart of Remark 1 (a feasible ``Φ > 0`` is found with LMI
    tools, giving gains and ``P > 0`` for Theorem 1).

    Parameters
    ----------
    problem : ExactProblem
        Theorem 1's exact data (rational ``H`` and gains, Φ form, Lyapunov form).
    decimals : int, optional
        Decimal places the float ``P`` is rounded to before exact certification
        (default: :func:`lagproof.tolerance.grid_decimals` of the float margin, so that the
        certified ``P`` is the same on every machine).

    Returns
    -------
    margin : Fraction or None
        Proven lower bound on the joint margin; ``None`` when nothing was proven.
    result : CertificationResult or FeasibilityResult
        The certification (margin route) or, when that did not prove, the feasibility
        result with its certificate or refutations.
    """
    res = maximise_margin_barrier(
        problem.H_float(), problem.gains(), problem.form, problem.lyapunov
    )
    if res.P is not None and res.t is not None and res.t > 0:
        d = grid_decimals(float(res.t)) if decimals is None else decimals
        out = certify(problem, res.P, decimals=d)
        if out.proven:
            return _joint(out.certificate), out
    fres = certify_feasible(problem, decimals=8 if decimals is None else decimals)
    return (_joint(fres.certificate) if fres.proven else None), fres


def _joint(cert: Certificate) -> Fraction:
    vals = [cert.margin_lower_bound, cert.P_lower_bound]
    if cert.problem.lyapunov is not None:
        vals.append(cert.Q_lower_bound)
    return min(vals)


# ------------------------------------------------------------------------ maps
@dataclass(frozen=True)
class MarginPoint:
    """One grid point of a :class:`MarginMap`.

    Attributes
    ----------
    x, y : float
        The point's values of the map's two axes (``MarginMap.axes``).
    margin : float
        Float joint margin (module docstring) at the point.
    feasible : bool
        Float evidence of feasibility, ``margin > 0``.
    proven : bool or None
        Exact feasibility of Theorem 1's LMI (:func:`lagproof.certify.certify_feasible`);
        ``None`` when the map was computed without ``exact``.
    """

    x: float
    y: float
    margin: float
    feasible: bool
    proven: bool | None


@dataclass(frozen=True, eq=False)
class MarginMap:
    """Joint margins (module docstring) over a 2-D grid of a gain family.

    Attributes
    ----------
    family : GainFamily
    axes : tuple of str
        The two coordinates varied (others at ``base``).
    xs, ys : ndarray
        Grid values.
    margins : ndarray (len(ys), len(xs))
        Float joint margin at ``(xs[i], ys[k])`` stored at ``[k, i]``.
    proven : ndarray of object or None
        Exact feasibility (``certify_feasible``) per point when requested.
    base : ndarray
        Coordinates of the other gains.
    reference : tuple of float or None
        The reference gains' coordinates on the two axes (e.g. the paper's), to mark.
    reference_margin : float or None
    seconds : float
    """

    family: GainFamily
    axes: tuple[str, str]
    xs: np.ndarray
    ys: np.ndarray
    margins: np.ndarray
    proven: np.ndarray | None
    base: np.ndarray
    reference: tuple[float, float] | None
    reference_margin: float | None
    seconds: float

    @property
    def feasible(self) -> np.ndarray:
        """Float evidence of feasibility (``margin > 0``) per point."""
        return self.margins > 0

    @property
    def feasible_share(self) -> float:
        """Share of grid points with a positive float margin."""
        return float(np.mean(self.feasible))

    def best(self) -> MarginPoint:
        """The grid point with the largest margin."""
        k, i = np.unravel_index(int(np.argmax(self.margins)), self.margins.shape)
        pr = None if self.proven is None else self.proven[k, i]
        m = float(self.margins[k, i])
        return MarginPoint(float(self.xs[i]), float(self.ys[k]), m, m > 0, pr)

    def points(self) -> list[MarginPoint]:
        """Every grid point (row-major in ``ys``)."""
        out = []
        for k, y in enumerate(self.ys):
            for i, x in enumerate(self.xs):
                m = float(self.margins[k, i])
                pr = None if self.proven is None else self.proven[k, i]
                out.append(MarginPoint(float(x), float(y), m, m > 0, pr))
        return out


def margin_map(
    H: Any,
    family: GainFamily,
    axes: tuple[str, str],
    xs: Sequence[float],
    ys: Sequence[float],
    base: Sequence[float] | None = None,
    reference: Gains | None = None,
    form: str = "derived",
    lyapunov: str | None = "PH",
    exact: bool = False,
    rtol: float = 1e-4,
) -> MarginMap:
    """Joint margin (and optionally exact feasibility) of a family over a 2-D grid.

    Parameters
    ----------
    H : (N, N) array
    family : GainFamily
    axes : (str, str)
        Two of ``family.names`` (e.g. ``("k", "beta")``, ``("K1[1]", "beta[1]")``).
    xs, ys : sequences of positive float
        Grid values of the two axes.
    base : sequence of float, optional
        Values of all coordinates (those on ``axes`` are overwritten); default the
        family coordinates of ``reference``.
    reference : Gains, optional
        Gains to mark (their coordinates, e.g. the paper's projected onto the family).
    form, lyapunov
        As in :func:`lagproof.lmi.maximise_margin`.
    exact : bool
        Also decide feasibility exactly per point (:func:`lagproof.certify.certify_feasible`;
        gains read as the floats they are).
    rtol : float
        Relative accuracy of each point's margin (barrier gap bound).

    Returns
    -------
    MarginMap
    """
    t0 = time.perf_counter()
    names = family.names
    for a in axes:
        if a not in names:
            raise ValueError(f"axes: {a!r} is not a coordinate of the family; choose from {names}")
    if len(axes) != 2 or axes[0] == axes[1]:
        raise ValueError(f"axes must name two different coordinates, got {axes!r}")
    xs, ys = (np.asarray(v, dtype=float) for v in (xs, ys))
    for name, v in (("xs", xs), ("ys", ys)):
        if v.ndim != 1 or v.size < 1 or np.any(~np.isfinite(v)) or np.any(v <= 0):
            raise ValueError(f"{name} must be a non-empty 1-D array of positive values")
    H = np.asarray(H, dtype=float)
    if base is None:
        if reference is None:
            raise ValueError("give base coordinates or reference gains")
        base = family.coordinates(reference)
    base = np.asarray(base, dtype=float)
    ia, ib = names.index(axes[0]), names.index(axes[1])
    M = np.empty((ys.size, xs.size))
    proven = np.empty((ys.size, xs.size), dtype=object) if exact else None
    for k, y in enumerate(ys):
        for i, x in enumerate(xs):
            c = base.copy()
            c[ia], c[ib] = x, y
            g = family.gains(c)
            M[k, i] = margin(H, g, form, lyapunov, rtol)[0]
            if exact:
                prob = ExactProblem.from_floats(H, g, form, lyapunov)
                proven[k, i] = certify_feasible(prob).proven
    ref = ref_m = None
    if reference is not None:
        rc = family.coordinates(reference)
        ref = (float(rc[ia]), float(rc[ib]))
        ref_m = margin(H, reference, form, lyapunov, rtol)[0]
    return MarginMap(
        family, tuple(axes), xs, ys, M, proven, base, ref, ref_m, time.perf_counter() - t0
    )
