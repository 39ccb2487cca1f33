"""Checks of the paper's Properties 1–3 of Euler–Lagrange systems (Sect. 2).

Every check returns a :class:`PropertyResult` (verdict, evidence, message); nothing
is printed.  Symbolic checks are proofs: an identity holds when the difference
reduces to the zero polynomial (:func:`lagproof.symbolic.trig_is_zero`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp
from scipy.optimize import minimize_scalar

from lagproof.dynamics import ArmParameters, PlanarArm, christoffel_C
from lagproof.symbolic import trig_is_zero

__all__ = [
    "PropertyResult",
    "alternative_coriolis",
    "check_positive_definite",
    "check_property1",
    "check_property2",
    "check_property3",
    "inertia_determinant_condition",
]

#: Grid resolution for the sampled part of Property 1 (the Coriolis bound).
_GRID = 721
#: Tolerance of the 1-D convex minimisation of λmax(M(cos q2)).
_XATOL = 1e-12


@dataclass(frozen=True)
class PropertyResult:
    """Outcome of a property check.

    Attributes
    ----------
    name : str
        Which property (``"property1"``, ``"property2"``...).
    holds : bool
        The verdict.
    evidence : dict
        Numbers or expressions backing the verdict.
    message : str
        One-line human-readable summary.
    rigorous : bool
        True when the verdict is a proof (symbolic, or convexity arguments in
        floating point); False when it rests on sampling.
    """

    name: str
    holds: bool
    evidence: dict[str, Any] = field(default_factory=dict)
    message: str = ""
    rigorous: bool = True


# ----------------------------------------------------------------------------- Property 2


def _Mdot(M: sp.Matrix, q, dq) -> sp.Matrix:
    return sum((M.diff(qi) * dqi for qi, dqi in zip(q, dq, strict=True)), sp.zeros(*M.shape))


def alternative_coriolis(arm: PlanarArm) -> sp.Matrix:
    """A valid factorisation ``C′`` with ``C′ q̇ = C q̇`` that is *not* the Christoffel one.

    ``C′_kj = Σ_i ∂M_kj/∂q_i q̇_i − ½ Σ_i ∂M_ij/∂q_k q̇_i``; it gives the same
    Coriolis torque, so Property 2 distinguishes factorisations, not torques.

    Parameters
    ----------
    arm : PlanarArm
        The symbolic arm.

    Returns
    -------
    sympy Matrix, shape (n, n)
        ``C′(q, q̇)``, each entry expanded.
    """
    q, dq, M = arm.q, arm.dq, arm.M
    n = arm.n
    Cp = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            Cp[k, j] = sp.expand(
                sum(M[k, j].diff(q[i]) * dq[i] for i in range(n))
                - sp.Rational(1, 2) * sum(M[i, j].diff(q[k]) * dq[i] for i in range(n))
            )
    return Cp


def check_property2(arm: PlanarArm, C: sp.Matrix | None = None) -> PropertyResult:
    """Property 2: ``Ṁ − 2C`` is skew-symmetric, proven symbolically.

    Parameters
    ----------
    arm : PlanarArm
        The symbolic arm (its ``M``, ``q``, ``q̇``).
    C : sympy.Matrix, optional
        The factorisation to test (default: the arm's Christoffel ``C``).

    Returns
    -------
    PropertyResult
        ``holds`` iff every entry of ``sym(Ṁ − 2C)`` is identically zero (a proof,
        :func:`lagproof.symbolic.trig_is_zero`); ``evidence`` holds the factored
        symmetric part and whether ``C q̇`` equals the Christoffel torque.
    """
    C = arm.C if C is None else C
    N = _Mdot(arm.M, arm.q, arm.dq) - 2 * C
    S = (N + N.T) / 2
    zero = all(trig_is_zero(S[i, j], arm.q) for i in range(arm.n) for j in range(i, arm.n))
    same_torque = all(trig_is_zero(e, arm.q) for e in (C - arm.C) * sp.Matrix(arm.dq))
    sym = S.applyfunc(sp.factor)
    return PropertyResult(
        name="property2",
        holds=bool(zero),
        evidence={"symmetric_part": sym, "same_coriolis_torque": bool(same_torque)},
        message=(
            f"n={arm.n}: sym(Ṁ − 2C) " + ("reduces to the zero matrix" if zero else f"= {sym}")
        ),
    )


# ----------------------------------------------------------------------------- Property 3


def check_property3(arm: PlanarArm) -> PropertyResult:
    """Property 3: ``Y Θ − (M ξ̇ + C ξ + G)`` reduces to zero for free ``ξ, ξ̇``.

    Parameters
    ----------
    arm : PlanarArm
        The symbolic arm.

    Returns
    -------
    PropertyResult
        ``holds`` iff every entry of the difference is identically zero (a proof);
        ``evidence`` holds ``d = dim Θ`` and the grouped parameters ``Θ``.
    """
    reg = arm.regressor()
    lhs = reg.Y * reg.theta
    rhs = arm.M * sp.Matrix(reg.dxi) + christoffel_C(arm.M, arm.q, arm.dq) * sp.Matrix(reg.xi)
    rhs = rhs + arm.G
    diff = (lhs - rhs).applyfunc(sp.expand)
    zero = all(trig_is_zero(e, arm.q) for e in diff)
    return PropertyResult(
        name="property3",
        holds=bool(zero),
        evidence={"d": reg.d, "theta": list(reg.theta)},
        message=f"n={arm.n}: YΘ − (Mξ̇ + Cξ + G) " + ("≡ 0" if zero else "≠ 0"),
    )


# ----------------------------------------------------------------------------- M ≻ 0


def inertia_determinant_condition(arm: PlanarArm) -> tuple[sp.Expr, sp.Expr]:
    """For ``n = 2``: ``det M`` in the grouped parameters and its worst case over ``q``.

    Parameters
    ----------
    arm : PlanarArm
        A two-link arm.

    Returns
    -------
    det : sympy expression
        ``det M_Θ(q)`` in ``Θ`` and ``q2``.
    condition : sympy expression
        ``min_q det M`` (attained at ``cos q2 = ±1``); ``M(q) ≻ 0 ∀q`` iff
        ``condition > 0`` and ``M_22 > 0``.

    Raises
    ------
    ValueError
        If ``arm.n != 2``.
    """
    if arm.n != 2:
        raise ValueError(f"the closed-form determinant condition is for n = 2, got n = {arm.n}")
    reg = arm.regressor()
    det = sp.expand(reg.M_theta.det())
    c = sp.Symbol("c", real=True)
    det_c = sp.expand(det.subs(sp.cos(arm.q[1]), c))
    if det_c.has(arm.q[1]):
        raise AssertionError("det M depends on q2 other than through cos q2")
    # det is a polynomial in c of degree <= 2 with non-positive leading coefficient (checked):
    # its minimum over [-1, 1] is at an endpoint.
    lead = sp.Poly(det_c, c).coeff_monomial(c**2)
    if lead != 0 and not (-lead).is_nonnegative:
        raise AssertionError(f"unexpected sign of the c**2 coefficient: {lead}")
    cond = sp.expand(det_c.subs(c, 1))
    if sp.expand(det_c.subs(c, -1) - cond) != 0:
        cond = sp.Min(cond, sp.expand(det_c.subs(c, -1)))
    return det, cond


def check_positive_definite(arm: PlanarArm, params: ArmParameters | None = None) -> PropertyResult:
    """``M(q) ≻ 0`` for all ``q`` (n = 2): symbolic for all physical parameters, and numerically.

    With physical parameters substituted, ``min_q det M`` expands to a polynomial
    with positive coefficients only, which proves positivity for every positive
    mass, length and inertia.  With ``params``, the condition is also evaluated.

    Parameters
    ----------
    arm : PlanarArm
        A two-link arm.
    params : ArmParameters, optional
        Physical parameters at which to evaluate ``min_q det M`` and ``M_22``.

    Returns
    -------
    PropertyResult
        ``holds`` iff all coefficients of ``min_q det M`` in the physical parameters
        are positive (and, with ``params``, both values are positive); ``evidence``
        holds ``det M``, the condition, its physical form and the values.

    Raises
    ------
    ValueError
        If ``arm.n != 2``.
    """
    det, cond = inertia_determinant_condition(arm)
    reg = arm.regressor()
    sub = dict(zip(reg.theta_symbols, reg.theta, strict=True))
    phys = sp.Poly(sp.expand(cond.subs(sub)), *[s for k, s in arm.parameters.items() if k != "g"])
    coeffs = phys.coeffs()
    all_positive = bool(coeffs) and all(c > 0 for c in coeffs)
    m22 = reg.M_theta[1, 1]
    evidence: dict[str, Any] = {
        "det_M": det,
        "min_det_condition": cond,
        "min_det_in_physical": phys.as_expr(),
        "physical_coefficients_positive": all_positive,
    }
    holds = all_positive
    if params is not None:
        th = arm.numeric(params).theta
        val = float(cond.subs(dict(zip(reg.theta_symbols, th, strict=True))))
        evidence["min_det_value"] = val
        evidence["M22_value"] = float(m22.subs(dict(zip(reg.theta_symbols, th, strict=True))))
        holds = holds and val > 0 and evidence["M22_value"] > 0
    return PropertyResult(
        name="positive_definite",
        holds=holds,
        evidence=evidence,
        message=f"M(q) ≻ 0 ∀q iff {cond} > 0 (and M22 = {m22} > 0)",
    )


# ----------------------------------------------------------------------------- Property 1


def _affine_in_cos_q2(arm: PlanarArm) -> bool:
    """Symbolic check that ``M`` depends on ``q`` only through ``cos q2``, affinely."""
    c = sp.Symbol("c", real=True)
    Mc = arm.M.subs(sp.cos(arm.q[1]), c)
    if Mc.has(*arm.q):
        return False
    return all(sp.Poly(e, c).degree() <= 1 for e in Mc)


def coriolis_bound(arm: PlanarArm, params: ArmParameters) -> float:
    """A proven constant ``k_c`` with ``‖C(q, q̇)‖₂ ≤ k_c ‖q̇‖`` for every ``q, q̇`` (Property 1).

    ``C`` is linear in ``q̇``: ``C_ij = Σ_k c_ijk(q) q̇_k`` with each ``c_ijk`` a polynomial in
    ``sin``/``cos`` of the angles, so ``|c_ijk| ≤ b_ijk``, the sum of the absolute values of its
    numerical coefficients.  Cauchy–Schwarz gives ``|C_ij| ≤ (Σ_k b_ijk²)^{1/2} ‖q̇‖`` and
    ``‖C‖₂ ≤ ‖C‖_F ≤ (Σ_ijk b_ijk²)^{1/2} ‖q̇‖``.

    Parameters
    ----------
    arm : PlanarArm
        Any planar arm (``C`` from the Christoffel symbols).
    params : ArmParameters
        Physical parameters substituted into ``C``.

    Returns
    -------
    float
        ``(Σ_ijk b_ijk²)^{1/2}``.

    Raises
    ------
    ValueError
        If an entry of ``C`` is not linear in ``q̇`` with coefficients that are polynomials in
        ``sin``/``cos`` (then the bound would not be proven).
    """
    values = params.as_dict()
    subs = {sym: values[name] for name, sym in arm.parameters.items() if name in values}
    total = 0.0
    for entry in arm.C:
        poly = sp.Poly(sp.expand(sp.sympify(entry).subs(subs)), *arm.dq)
        if poly.total_degree() > 1 or poly.coeff_monomial(1) != 0:
            raise ValueError(f"C entry {entry} is not linear in the joint velocities")
        for coeff in poly.coeffs():
            bound = 0.0
            for term in sp.Add.make_args(sp.expand(coeff)):
                number, rest = term.as_coeff_Mul()
                bare = rest.subs({a: 1 for a in rest.atoms(sp.sin, sp.cos)})
                if bare.free_symbols or not bare.is_number or abs(float(bare)) != 1.0:
                    raise ValueError(f"C coefficient {coeff} is not a trigonometric polynomial")
                bound += abs(float(number))
            total += bound**2
    return float(np.sqrt(total))


def check_property1(arm: PlanarArm, params: ArmParameters) -> PropertyResult:
    """Property 1 bounds for one manipulator, spectral norm ``‖·‖₂``.

    For ``n = 2`` the inertia matrix is affine in ``c = cos q2``:
    ``M(c) = M0 + c M1``.  Then

    * ``λmax(M(c)) = ‖M(c)‖₂`` is convex in ``c``: ``k_m = max(λmax(M(±1)))``
      exactly, and ``k_m̄ = min_c λmax(M(c))`` is found by 1-D convex
      minimisation with a subgradient lower bound (rigorous up to rounding);
    * ``λmin(M(c))`` is concave: ``inf_q λmin M = min(λmin(M(±1)))``.

    The Coriolis constant ``k_c = sup ‖C(q, q̇)‖₂ / ‖q̇‖`` is estimated on a
    grid of ``q2`` and unit ``q̇`` directions (a lower estimate of the sup),
    together with the Frobenius bound ``sup λmax(Gram)^{1/2}`` with
    ``Gram_ij = tr(C_iᵀ C_j)`` and ``C = Σ q̇_i C_i`` (an upper bound at each
    grid point).  These two are sampled, not proven; the constant that decides the
    property is the proven bound of :func:`coriolis_bound`.

    Parameters
    ----------
    arm : PlanarArm
        A two-link arm whose ``M`` is affine in ``cos q2``.
    params : ArmParameters
        The manipulator's physical parameters.

    Returns
    -------
    PropertyResult
        ``holds`` when the lower inertia bound and ``λmin(M)`` are positive and the
        other constants finite; ``evidence`` holds ``k_m``, ``k_mbar`` (and its
        lower bound), ``inf λmin(M)``, the proven ``k_c`` bound, and the sampled ``k_c``
        and Frobenius values that show how tight it is; ``rigorous`` is ``True``.

    Raises
    ------
    ValueError
        If ``arm.n != 2`` or ``M`` is not affine in ``cos q2``.
    """
    if arm.n != 2:
        raise ValueError(f"check_property1 has the closed-form route for n = 2 only, got {arm.n}")
    if not _affine_in_cos_q2(arm):
        raise ValueError("M(q) is not affine in cos q2; the closed-form route does not apply")
    num = arm.numeric(params)
    q_plus = np.array([0.0, 0.0])
    q_minus = np.array([0.0, np.pi])
    M1 = num.M(q_plus)
    Mm1 = num.M(q_minus)
    # M(c) = M0 + c*Mc, affine in c = cos q2 (proven symbolically above)
    M0 = (M1 + Mm1) / 2
    Mc = (M1 - Mm1) / 2

    def lmax(c: float) -> float:
        return float(np.linalg.eigvalsh(M0 + c * Mc)[-1])

    k_m = max(lmax(-1.0), lmax(1.0))
    res = minimize_scalar(lmax, bounds=(-1.0, 1.0), method="bounded", options={"xatol": _XATOL})
    c_star = float(res.x)
    w, V = np.linalg.eigh(M0 + c_star * Mc)
    slope = float(V[:, -1] @ Mc @ V[:, -1])  # derivative of the simple top eigenvalue
    # convexity: f(c) >= f(c*) + f'(c*)(c - c*) for every c in [-1, 1]
    k_mbar_lower = float(w[-1] + min(slope * (-1 - c_star), slope * (1 - c_star)))
    lam_min = min(float(np.linalg.eigvalsh(M)[0]) for M in (M1, Mm1))

    # Coriolis: sampled sup of ||C||_2/||dq|| and Frobenius bound
    q2 = np.linspace(0.0, 2 * np.pi, _GRID)
    phi = np.linspace(0.0, np.pi, _GRID)  # dq direction (sign does not matter)
    Q = np.stack([np.zeros_like(q2), q2], axis=-1)
    best = 0.0
    for ph in phi:
        dq = np.broadcast_to([np.cos(ph), np.sin(ph)], Q.shape)
        s = np.linalg.norm(num.C(Q, dq), ord=2, axis=(-2, -1)).max()
        best = max(best, float(s))
    Cs = [num.C(Q, np.broadcast_to(e, Q.shape)) for e in np.eye(2)]
    gram = np.stack(
        [np.stack([np.einsum("kij,kij->k", Cs[a], Cs[b]) for b in range(2)], -1) for a in range(2)],
        -2,
    )
    frob = float(np.sqrt(np.linalg.eigvalsh(gram)[:, -1].max()))
    k_c = coriolis_bound(arm, params)  # proven (the sampled values only show how tight it is)
    holds = k_mbar_lower > 0 and np.isfinite(k_m) and lam_min > 0 and np.isfinite(k_c)
    return PropertyResult(
        name="property1",
        holds=bool(holds),
        evidence={
            "norm": "spectral (induced 2-norm)",
            "k_m": k_m,
            "k_mbar": float(w[-1]),
            "k_mbar_lower_bound": k_mbar_lower,
            "argmin_cos_q2": c_star,
            "inf_lambda_min_M": lam_min,
            "k_c_sampled": best,
            "k_c_frobenius_bound": frob,
            "k_c_proven_bound": k_c,
        },
        message=(
            f"{k_mbar_lower:.6g} <= ||M(q)||_2 <= {k_m:.6g}; λmin(M) >= {lam_min:.6g}; "
            f"||C|| <= k_c||dq|| with k_c <= {k_c:.6g} (proven); sampled {best:.6g}, "
            f"Frobenius at the grid points {frob:.6g}"
        ),
        rigorous=True,
    )
